//! Fragments (MODEL.md 8): particles `I`, `J` within each other's support
//! are linked unless the segment `X_I X_J` crosses a fully open crack piece
//! (or a notch) or both ends are fully damaged; fragments are the connected
//! components (union-find), measured in the current configuration.

use crate::crack::CrackKind;
use crate::dim::{Dim, Dimension};
use crate::model::Model;
use crate::solver::State;
use nalgebra::SVector;

/// Damage above which a particle's material counts as broken for connectivity.
pub const BROKEN_DAMAGE: f64 = 0.999;

/// One fragment.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Fragment {
    /// Fragment id (0-based, by smallest particle index).
    pub id: usize,
    /// Particles.
    pub particles: usize,
    /// Mass (kg per m in 2D): its particles' masses, an enriched particle
    /// beside one of its open cracks counting half on each side (see
    /// `sides`: the split under which a free fragment's momentum is
    /// conserved).
    pub mass: f64,
    /// Area (m^2): its particles' volumes.
    pub area: f64,
    /// Centroid of that mass, current configuration (m).
    pub centroid: [f64; 2],
    /// Velocity of the centre of mass (m/s): constant for a free fragment.
    pub velocity: [f64; 2],
    /// Kinetic energy (J per m); the fragments' add up to the body's.
    pub kinetic: f64,
    /// Equivalent size `sqrt(4 A / pi)` (m).
    pub size: f64,
    /// For an annulus body: angular span (reference configuration) times
    /// the mean radius (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arc_length: Option<f64>,
}

/// Angular span of a set of angles in `[-pi, pi]`: the full turn less the
/// largest gap between neighbours (0 for fewer than two).
fn angular_span(mut angles: Vec<f64>) -> f64 {
    use std::f64::consts::TAU;
    if angles.len() < 2 {
        return 0.0;
    }
    angles.sort_by(f64::total_cmp);
    let mut gap = angles[0] + TAU - angles[angles.len() - 1];
    for w in angles.windows(2) {
        gap = gap.max(w[1] - w[0]);
    }
    TAU - gap
}

/// The fragments of a state, and the fragment id of every particle.
#[derive(Debug, Clone, PartialEq)]
pub struct Fragmentation {
    /// Fragments in id order.
    pub fragments: Vec<Fragment>,
    /// Fragment of each particle.
    pub of_particle: Vec<usize>,
}

fn find(parent: &mut [usize], mut i: usize) -> usize {
    while parent[i] != i {
        parent[i] = parent[parent[i]];
        i = parent[i];
    }
    i
}

fn union(parent: &mut [usize], a: usize, b: usize) {
    let (ra, rb) = (find(parent, a), find(parent, b));
    if ra != rb {
        // The smaller index becomes the root: ids do not depend on visiting order.
        let (lo, hi) = if ra < rb { (ra, rb) } else { (rb, ra) };
        parent[hi] = lo;
    }
}

/// Whether the link `pq` is cut by the crack piece `ab`: `p` and `q` lie on
/// different sides of the piece's line (a point on the line counts on the
/// side its normal points to, as the enrichment's sign does) and the link
/// meets the line within the piece (ends included, with a round-off margin).
fn cuts(p: [f64; 2], q: [f64; 2], a: [f64; 2], b: [f64; 2]) -> bool {
    let t = [b[0] - a[0], b[1] - a[1]];
    // Canonical normal (largest component positive) and a round-off band
    // around the line, so that pieces of one line classify a particle on
    // it the same way.
    let mut n = [-t[1], t[0]];
    let big = if n[0].abs() >= n[1].abs() { n[0] } else { n[1] };
    if big < 0.0 {
        n = [-n[0], -n[1]];
    }
    let band = 1e-9 * (t[0] * t[0] + t[1] * t[1]);
    let side = |x: [f64; 2]| (x[0] - a[0]) * n[0] + (x[1] - a[1]) * n[1] >= -band;
    if side(p) == side(q) {
        return false;
    }
    let (dp, dq) = (
        (p[0] - a[0]) * n[0] + (p[1] - a[1]) * n[1],
        (q[0] - a[0]) * n[0] + (q[1] - a[1]) * n[1],
    );
    let w = if dp == dq { 0.0 } else { dp / (dp - dq) };
    let x = [p[0] + w * (q[0] - p[0]), p[1] + w * (q[1] - p[1])];
    let len2 = t[0] * t[0] + t[1] * t[1];
    let s = ((x[0] - a[0]) * t[0] + (x[1] - a[1]) * t[1]) / len2;
    (-1e-9..=1.0 + 1e-9).contains(&s)
}

/// The pieces that a notch cuts links with: it cuts links a spacing beyond
/// its ends too (its ends usually sit on the boundary; see
/// `CohesivePoint::reach`), split into pieces of at most a spacing so that
/// the search around each stays local.
fn notch_pieces<const D: usize>(model: &Model<D>) -> Vec<([f64; 2], [f64; 2])>
where
    Dim: Dimension<D>,
{
    let mut out = Vec::new();
    for n in &model.notches {
        let t = (n.to - n.from).normalize() * model.spacing;
        let (a, b) = (n.from - t, n.to + t);
        let k = ((b - a).norm() / model.spacing).ceil().max(1.0) as usize;
        for j in 0..k {
            let (p, q) = (
                a + (b - a) * (j as f64 / k as f64),
                a + (b - a) * ((j + 1) as f64 / k as f64),
            );
            out.push(([p.x, p.y], [q.x, q.y]));
        }
    }
    out
}

/// The inertia of the particles by fragment: `(fragment, mass, position,
/// velocity)` of each particle's sides. The lumped enriched mass equals the
/// standard one (`m_I`), so the kinetic energy of an enriched particle is
/// `m_I/2 |v_I + v~_I|^2 / 2 + m_I/2 |v_I - v~_I|^2 / 2`: half its mass
/// moves with each side of its crack line, and that half belongs to the
/// fragment on that side (the nearest particle across the line within its
/// support; its own fragment when there is none). Split this way, a free
/// fragment's momentum is constant once its cracks are open, and the
/// fragments' kinetic energies add up to the body's; a particle's own side
/// alone with its whole mass (as the snapshots show it) would lend each
/// fragment the other side's share. A particle with more than one
/// enrichment (made only under tip branching, near branch points) moves
/// with its own side whole.
fn sides<const D: usize>(
    model: &Model<D>,
    state: &State<D>,
    of_particle: &[usize],
) -> Vec<(usize, f64, SVector<f64, D>, SVector<f64, D>)>
where
    Dim: Dimension<D>,
{
    let pos = &model.particles.position;
    let cracks = &state.cracks;
    let (offsets, ids) = cracks.by_particle();
    // A particle on a crack line (to round-off) is on neither side.
    let tol = 1e-6 * model.spacing;
    let mut out = Vec::with_capacity(pos.len());
    let mut near = Vec::new();
    for i in 0..pos.len() {
        let m = model.particles.mass[i];
        let (x, v) = (pos[i] + state.u[i], state.v[i]);
        let own = &ids[offsets[i] as usize..offsets[i + 1] as usize];
        if own.len() != 1 {
            // Unenriched, or several lines: its own side whole.
            let (mut xs, mut vs) = (x, v);
            for &k in own {
                let s = cracks.list[k as usize].psi(&pos[i]);
                xs += cracks.u[k as usize] * s;
                vs += cracks.v[k as usize] * s;
            }
            out.push((of_particle[i], m, xs, vs));
            continue;
        }
        let k = own[0] as usize;
        let c = &cracks.list[k];
        let side = |j: usize| {
            let d = (pos[j] - c.point).dot(&c.normal);
            if d > tol {
                1.0
            } else if d < -tol {
                -1.0
            } else {
                0.0
            }
        };
        model
            .cells
            .query_unsorted(&pos[i], model.particles.support[i], &mut near);
        // Side s goes to the particle's own fragment when the particle is
        // on it, else to the nearest particle on it (lowest index on ties).
        let fragment_of = |s: f64| {
            if side(i) == s {
                return of_particle[i];
            }
            near.iter()
                .map(|&j| j as usize)
                .filter(|&j| side(j) == s)
                .min_by(|&a, &b| {
                    (pos[a] - pos[i])
                        .norm()
                        .total_cmp(&(pos[b] - pos[i]).norm())
                        .then(a.cmp(&b))
                })
                .map_or(of_particle[i], |j| of_particle[j])
        };
        // psi is +1 on the normal's side.
        let (du, dv) = (cracks.u[k], cracks.v[k]);
        out.push((fragment_of(1.0), 0.5 * m, x + du, v + dv));
        out.push((fragment_of(-1.0), 0.5 * m, x - du, v - dv));
    }
    out
}

/// Fragment labels of the particles, kept up to date along a run.
///
/// The links (pairs of particles within each other's support) are found
/// once. A link once cut stays cut: cohesive points only ever open more
/// (`delta_max` only grows), notches stay, and damage only grows. So each
/// [`Labels::update`] tests only the links near the pieces opened since the
/// last one, then joins the uncut links (union-find). The labels are those
/// of a labelling from scratch: they depend on the set of cut links alone,
/// and a fragment's id is the rank of its smallest particle.
#[derive(Debug, Clone)]
pub struct Labels {
    /// Links of particle `i` to particles `j > i`: `partners[offsets[i]..offsets[i + 1]]`.
    offsets: Vec<u32>,
    partners: Vec<u32>,
    /// Whether each link is cut by an open piece.
    cut: Vec<bool>,
    /// Cohesive points whose pieces have been applied (they were open).
    applied: Vec<bool>,
    /// Whether the notches' pieces have been applied.
    notches_applied: bool,
    /// Fragment of each particle, from the last update.
    of_particle: Vec<usize>,
    /// Number of fragments, from the last update.
    count: usize,
}

impl Labels {
    /// The links of `model`'s particles, none cut yet.
    pub fn new<const D: usize>(model: &Model<D>) -> Self
    where
        Dim: Dimension<D>,
    {
        let n = model.particles.len();
        let pos = &model.particles.position;
        let support = &model.particles.support;
        let hmax = model.particles.max_support();
        let mut offsets = Vec::with_capacity(n + 1);
        let mut partners = Vec::new();
        let mut near = Vec::new();
        offsets.push(0);
        for i in 0..n {
            model.cells.query_unsorted(&pos[i], hmax, &mut near);
            partners.extend(near.iter().filter(|&&j| {
                j as usize > i && (pos[j as usize] - pos[i]).norm() < support[i].min(support[j as usize])
            }));
            offsets.push(u32::try_from(partners.len()).expect("fewer than 2^32 links"));
        }
        let cut = vec![false; partners.len()];
        Labels {
            offsets,
            partners,
            cut,
            applied: Vec::new(),
            notches_applied: false,
            of_particle: Vec::new(),
            count: 0,
        }
    }

    /// Cuts the links that the pieces opened since the last update cut,
    /// and labels the particles. Returns the number of fragments.
    pub fn update<const D: usize>(&mut self, model: &Model<D>, state: &State<D>) -> usize
    where
        Dim: Dimension<D>,
    {
        let n = model.particles.len();
        assert_eq!(self.offsets.len(), n + 1, "labels of another model");
        let pos = &model.particles.position;
        let hmax = model.particles.max_support();
        let points = &state.cracks.points;
        assert!(self.applied.len() <= points.len(), "labels of a later state");
        self.applied.resize(points.len(), false);
        let mut fresh = Vec::new();
        if let Some(f) = &model.fracture {
            for (k, p) in points.iter().enumerate() {
                if !self.applied[k] && p.is_open(&f.law) {
                    self.applied[k] = true;
                    fresh.push(([p.reach[0][0], p.reach[0][1]], [p.reach[1][0], p.reach[1][1]]));
                }
            }
            if !self.notches_applied && state.cracks.list.iter().any(|c| c.kind == CrackKind::Notch) {
                self.notches_applied = true;
                fresh.extend(notch_pieces(model));
            }
        }
        // A link cut by a piece meets it: both its ends lie within a link's
        // length (below hmax) of a point of the piece, so within
        // hmax + half its length of its midpoint (a piece's length is
        // added in full, for round-off).
        let mut near = Vec::new();
        for &(a, b) in &fresh {
            let mid = SVector::<f64, D>::from_fn(|k, _| if k < 2 { 0.5 * (a[k] + b[k]) } else { 0.0 });
            let len = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt();
            model.cells.query_unsorted(&mid, hmax + len, &mut near);
            for &i in &near {
                let i = i as usize;
                let p = [pos[i][0], pos[i][1]];
                for l in self.offsets[i] as usize..self.offsets[i + 1] as usize {
                    if !self.cut[l] {
                        let j = self.partners[l] as usize;
                        self.cut[l] = cuts(p, [pos[j][0], pos[j][1]], a, b);
                    }
                }
            }
        }
        // A particle's material is broken when all its points are fully damaged.
        let broken: Vec<bool> = (0..n)
            .map(|i| {
                let t = &model.quadrature.by_particle;
                let r = t.range(i);
                !r.is_empty() && r.clone().all(|k| state.damage[t.index[k] as usize] >= BROKEN_DAMAGE)
            })
            .collect();
        let mut parent: Vec<usize> = (0..n).collect();
        for i in 0..n {
            for l in self.offsets[i] as usize..self.offsets[i + 1] as usize {
                let j = self.partners[l] as usize;
                if !(self.cut[l] || broken[i] && broken[j]) {
                    union(&mut parent, i, j);
                }
            }
        }
        let mut id_of_root = vec![usize::MAX; n];
        self.of_particle.resize(n, 0);
        let mut count = 0;
        for i in 0..n {
            let r = find(&mut parent, i);
            if id_of_root[r] == usize::MAX {
                id_of_root[r] = count;
                count += 1;
            }
            self.of_particle[i] = id_of_root[r];
        }
        self.count = count;
        count
    }

    /// Fragment of each particle, from the last update.
    pub fn of_particle(&self) -> &[usize] {
        &self.of_particle
    }

    /// Updates the labels and measures the fragments of `state`.
    pub fn fragmentation<const D: usize>(&mut self, model: &Model<D>, state: &State<D>) -> Fragmentation
    where
        Dim: Dimension<D>,
    {
        self.update(model, state);
        measure(model, state, self.of_particle.clone(), self.count)
    }
}

/// Identifies the fragments of a state (labelling from scratch).
pub fn identify<const D: usize>(model: &Model<D>, state: &State<D>) -> Fragmentation
where
    Dim: Dimension<D>,
{
    Labels::new(model).fragmentation(model, state)
}

/// The fragments of the labels `of_particle` (`count` of them): masses,
/// centroids, velocities and sizes.
fn measure<const D: usize>(model: &Model<D>, state: &State<D>, of_particle: Vec<usize>, count: usize) -> Fragmentation
where
    Dim: Dimension<D>,
{
    let n = model.particles.len();
    let mut acc = vec![(0usize, 0.0, 0.0, [0.0; 2], [0.0; 2], 0.0); count];
    for i in 0..n {
        let a = &mut acc[of_particle[i]];
        a.0 += 1;
        a.2 += model.particles.volume[i];
    }
    for (f, m, x, v) in sides(model, state, &of_particle) {
        let a = &mut acc[f];
        a.1 += m;
        for k in 0..2 {
            a.3[k] += m * x[k];
            a.4[k] += m * v[k];
        }
        a.5 += 0.5 * m * v.norm_squared();
    }
    let arcs: Option<Vec<f64>> = Dim::annulus(&model.shape).map(|(center, inner_radius, outer_radius)| {
        let mut angles = vec![Vec::new(); count];
        for i in 0..n {
            let x = &model.particles.position[i];
            angles[of_particle[i]].push((x[1] - center[1]).atan2(x[0] - center[0]));
        }
        let r = 0.5 * (inner_radius + outer_radius);
        angles.into_iter().map(|a| angular_span(a) * r).collect()
    });
    let fragments = acc
        .into_iter()
        .enumerate()
        .map(|(id, (np, m, area, c, p, ke))| Fragment {
            id,
            particles: np,
            mass: m,
            area,
            centroid: [c[0] / m, c[1] / m],
            velocity: [p[0] / m, p[1] / m],
            kinetic: ke,
            size: (4.0 * area / std::f64::consts::PI).sqrt(),
            arc_length: arcs.as_ref().map(|a| a[id]),
        })
        .collect();
    Fragmentation { fragments, of_particle }
}

/// Summary statistics of a fragmentation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FragmentSummary {
    /// All pieces.
    pub count: usize,
    /// Pieces with at least `min_particles` particles.
    pub count_min_particles: usize,
    /// Mean equivalent diameter of those pieces, `sqrt(4 A / pi)` of a
    /// piece of area `A` (m).
    pub mean_equivalent_diameter: f64,
    /// Median equivalent diameter of those pieces (m).
    pub median_equivalent_diameter: f64,
    /// Mass of the largest piece over the total.
    pub largest_mass_fraction: f64,
    /// Equivalent diameters of the pieces with at least `min_particles`, in id order (m).
    pub sizes: Vec<f64>,
    /// Their masses (kg per m in 2D).
    pub masses: Vec<f64>,
    /// For an annulus: mean arc length of those pieces (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_arc_length: Option<f64>,
    /// For an annulus: median arc length of those pieces (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub median_arc_length: Option<f64>,
    /// For an annulus: their arc lengths (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arc_lengths: Option<Vec<f64>>,
    /// Rayleigh and Weibull fits of the sizes (arc lengths for an
    /// annulus), with at least 3 pieces.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub size_fits: Option<SizeFits>,
}

/// Maximum-likelihood fits of a size sample and their Kolmogorov-Smirnov
/// distances to the empirical distribution.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct SizeFits {
    /// Rayleigh `F = 1 - exp(-s^2 / (2 sigma^2))`: sigma (m).
    pub rayleigh_sigma: f64,
    /// KS distance of the Rayleigh fit.
    pub rayleigh_ks: f64,
    /// Weibull `F = 1 - exp(-(s/scale)^shape)`: shape.
    pub weibull_shape: f64,
    /// Weibull scale (m).
    pub weibull_scale: f64,
    /// KS distance of the Weibull fit.
    pub weibull_ks: f64,
}

impl SizeFits {
    /// Rayleigh CDF of the fit.
    pub fn rayleigh(&self, s: f64) -> f64 {
        1.0 - (-s * s / (2.0 * self.rayleigh_sigma.powi(2))).exp()
    }

    /// Weibull CDF of the fit.
    pub fn weibull(&self, s: f64) -> f64 {
        1.0 - (-(s / self.weibull_scale).powf(self.weibull_shape)).exp()
    }

    /// Fits of positive sizes (`None` with fewer than 3).
    pub fn of(sizes: &[f64]) -> Option<Self> {
        let mut xs: Vec<f64> = sizes.iter().copied().filter(|x| *x > 0.0 && x.is_finite()).collect();
        if xs.len() < 3 {
            return None;
        }
        xs.sort_by(f64::total_cmp);
        let n = xs.len() as f64;
        let rayleigh_sigma = (xs.iter().map(|x| x * x).sum::<f64>() / (2.0 * n)).sqrt();
        // Weibull shape k solves sum x^k ln x / sum x^k - 1/k - mean ln x = 0
        // (increasing in k); sizes scaled by the largest for range.
        let top = xs[xs.len() - 1];
        let ln: Vec<f64> = xs.iter().map(|x| (x / top).ln()).collect();
        let mean_ln = ln.iter().sum::<f64>() / n;
        let g = |k: f64| {
            let (mut a, mut b) = (0.0, 0.0);
            for l in &ln {
                let w = (k * l).exp();
                a += w * l;
                b += w;
            }
            a / b - 1.0 / k - mean_ln
        };
        let (mut lo, mut hi) = (0.01_f64, 100.0_f64);
        for _ in 0..200 {
            let mid = (lo * hi).sqrt();
            if g(mid) > 0.0 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        let k = (lo * hi).sqrt();
        let scale = top * (ln.iter().map(|l| (k * l).exp()).sum::<f64>() / n).powf(1.0 / k);
        let mut f = SizeFits {
            rayleigh_sigma,
            rayleigh_ks: 0.0,
            weibull_shape: k,
            weibull_scale: scale,
            weibull_ks: 0.0,
        };
        let ks = |cdf: &dyn Fn(f64) -> f64| {
            xs.iter()
                .enumerate()
                .map(|(i, &x)| {
                    let c = cdf(x);
                    (c - i as f64 / n).abs().max((c - (i + 1) as f64 / n).abs())
                })
                .fold(0.0, f64::max)
        };
        f.rayleigh_ks = ks(&|s| f.rayleigh(s));
        f.weibull_ks = ks(&|s| f.weibull(s));
        Some(f)
    }
}

/// Median of a sample (0 for none).
fn median(x: &[f64]) -> f64 {
    let mut x = x.to_vec();
    x.sort_by(f64::total_cmp);
    match x.len() {
        0 => 0.0,
        k if k % 2 == 1 => x[k / 2],
        k => 0.5 * (x[k / 2 - 1] + x[k / 2]),
    }
}

impl Fragmentation {
    /// Statistics, counting pieces of at least `min_particles` for the sizes.
    pub fn summary(&self, min_particles: usize) -> FragmentSummary {
        let kept: Vec<&Fragment> = self.fragments.iter().filter(|f| f.particles >= min_particles).collect();
        let in_order: Vec<f64> = kept.iter().map(|f| f.size).collect();
        let masses: Vec<f64> = kept.iter().map(|f| f.mass).collect();
        let arc_lengths: Option<Vec<f64>> = kept.iter().map(|f| f.arc_length).collect();
        let mut sizes = in_order.clone();
        sizes.sort_by(f64::total_cmp);
        let size_fits = SizeFits::of(arc_lengths.as_deref().unwrap_or(&in_order));
        let mean = |x: &[f64]| {
            if x.is_empty() {
                0.0
            } else {
                x.iter().sum::<f64>() / x.len() as f64
            }
        };
        let total: f64 = self.fragments.iter().map(|f| f.mass).sum();
        let largest = self.fragments.iter().map(|f| f.mass).fold(0.0, f64::max);
        FragmentSummary {
            count: self.fragments.len(),
            count_min_particles: sizes.len(),
            mean_equivalent_diameter: mean(&sizes),
            median_equivalent_diameter: median(&sizes),
            largest_mass_fraction: if total > 0.0 { largest / total } else { 0.0 },
            sizes: in_order,
            masses,
            size_fits,
            mean_arc_length: arc_lengths.as_deref().map(mean),
            median_arc_length: arc_lengths.as_deref().map(median),
            arc_lengths,
        }
    }

    /// `fragments.csv` text.
    pub fn csv(&self, time: f64) -> String {
        let mut s = String::from(
            "time,id,particles,mass,area,centroid_x,centroid_y,velocity_x,velocity_y,kinetic,size,arc_length\n",
        );
        for f in &self.fragments {
            s.push_str(&format!(
                "{:.9e},{},{},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{:.9e},{}\n",
                time,
                f.id,
                f.particles,
                f.mass,
                f.area,
                f.centroid[0],
                f.centroid[1],
                f.velocity[0],
                f.velocity[1],
                f.kinetic,
                f.size,
                f.arc_length.map_or(String::new(), |a| format!("{a:.9e}"))
            ));
        }
        s
    }
}

#[cfg(test)]
mod fit_tests {
    use super::SizeFits;

    /// Quantiles of known distributions are fitted back.
    #[test]
    fn fits_recover_rayleigh_and_weibull_samples() {
        let n = 2000;
        let u = |i: usize| (i as f64 + 0.5) / n as f64;
        let ray: Vec<f64> = (0..n).map(|i| 2e-4 * (-2.0 * (1.0 - u(i)).ln()).sqrt()).collect();
        let f = SizeFits::of(&ray).expect("fits");
        assert!((f.rayleigh_sigma / 2e-4 - 1.0).abs() < 0.01, "{f:?}");
        assert!(f.rayleigh_ks < 0.01, "{f:?}");
        // A Rayleigh law is a Weibull of shape 2, scale sigma sqrt(2).
        assert!((f.weibull_shape - 2.0).abs() < 0.05, "{f:?}");
        assert!((f.weibull_scale / (2e-4 * 2f64.sqrt()) - 1.0).abs() < 0.01, "{f:?}");
        let wei: Vec<f64> = (0..n).map(|i| 3e-4 * (-(1.0 - u(i)).ln()).powf(1.0 / 5.0)).collect();
        let g = SizeFits::of(&wei).expect("fits");
        assert!(
            (g.weibull_shape - 5.0).abs() < 0.1 && (g.weibull_scale / 3e-4 - 1.0).abs() < 0.01,
            "{g:?}"
        );
        assert!(g.rayleigh_ks > 0.1, "a shape-5 sample is not Rayleigh: {g:?}");
        assert!(SizeFits::of(&[1.0, 2.0]).is_none());
    }

    /// The KS distance takes the empirical distribution's step on both
    /// sides of each point: four equal sizes and one ten times larger put
    /// the Rayleigh fit's largest gap just below the step's top at the
    /// fourth, `0.8 - F(1) = exp(-1 / (2 sigma^2)) - 0.2` with `2 sigma^2 =
    /// 104 / 5`; three sizes are enough for a fit.
    #[test]
    fn the_ks_distance_counts_the_top_of_each_step() {
        let f = SizeFits::of(&[1.0, 10.0, 1.0, 1.0, 1.0]).expect("five sizes");
        let two_sigma2: f64 = 104.0 / 5.0;
        assert!((f.rayleigh_sigma - (two_sigma2 / 2.0).sqrt()).abs() < 1e-12, "{f:?}");
        let ks = (-1.0 / two_sigma2).exp() - 0.2;
        assert!((f.rayleigh_ks - ks).abs() < 1e-12, "KS {} against {ks}", f.rayleigh_ks);
        assert!(SizeFits::of(&[1.0, 2.0, 3.0]).is_some());
    }
}

#[cfg(test)]
mod cut_tests {
    use super::cuts;

    /// A slanted piece from (1, 2) to (4, 6): tangent (3, 4), length 5,
    /// canonical normal (4, -3) (its largest component positive).
    const A: [f64; 2] = [1.0, 2.0];
    const B: [f64; 2] = [4.0, 6.0];

    /// The point at `s` along the piece, offset `d` along the unit normal.
    fn at(s: f64, d: f64) -> [f64; 2] {
        let n = [0.8, -0.6];
        [A[0] + s * (B[0] - A[0]) + d * n[0], A[1] + s * (B[1] - A[1]) + d * n[1]]
    }

    /// Both orders of the piece's ends and of the link's ends.
    fn cut(p: [f64; 2], q: [f64; 2]) -> bool {
        let all = [cuts(p, q, A, B), cuts(q, p, A, B), cuts(p, q, B, A), cuts(q, p, B, A)];
        assert!(
            all.iter().all(|&c| c == all[0]),
            "order matters: {all:?} for {p:?}-{q:?}"
        );
        all[0]
    }

    #[test]
    fn a_link_is_cut_where_it_crosses_the_piece_ends_included() {
        for s in [0.0, 0.1, 0.5, 0.93, 1.0] {
            assert!(cut(at(s, 0.3), at(s, -0.2)), "a link across the piece at s = {s}");
            // Slanted across it, meeting it at s.
            assert!(
                cut(at(s - 0.2, 0.1), at(s + 0.6, -0.3)),
                "a slanted link meeting at s = {s}"
            );
        }
        // Beyond the ends the line is no crack.
        for s in [-0.05, 1.05, 2.0, -1.0] {
            assert!(!cut(at(s, 0.3), at(s, -0.2)), "a link across the line at s = {s}");
        }
        // Crossing the line beyond an end though both ends lie beside the piece.
        assert!(!cut(at(0.9, 0.1), at(1.5, -0.2)), "meets the line at s = 1.1");
        assert!(
            cut(at(0.5, 0.2), at(1.1, -0.1)),
            "meets the line at s = 0.5 + 2/3 x 0.6 = 0.9"
        );
    }

    #[test]
    fn a_link_on_one_side_is_not_cut_and_the_line_counts_on_the_normals_side() {
        assert!(!cut(at(0.5, 0.3), at(0.4, 0.1)));
        assert!(!cut(at(0.5, -0.3), at(0.6, -0.1)));
        assert!(!cut(at(0.2, 0.3), at(0.8, 0.3)), "parallel to the piece");
        // A particle on the line (to round-off) is on the normal's side,
        // whichever way the piece runs.
        assert!(!cut(at(0.5, 0.0), at(0.5, 0.2)));
        assert!(cut(at(0.5, 0.0), at(0.5, -0.2)));
        assert!(!cut(at(0.5, 1e-12), at(0.5, 0.2)));
        // The band is 1e-9 of the piece's length (5e-9 here) either side.
        assert!(cut(at(0.5, -4.7e-9), at(0.5, -0.2)), "within the band");
        assert!(!cut(at(0.5, -5.3e-9), at(0.5, -0.2)), "beyond the band");
        assert!(
            cut(at(0.5, -1e-12), at(0.5, -0.2)),
            "within the band: on the normal's side"
        );
        assert!(
            !cut(at(0.5, -1e-6), at(0.5, -0.2)),
            "beyond the band: on the other side"
        );
        // Both on the line.
        assert!(!cut(at(0.2, 0.0), at(0.7, 0.0)));
    }
}

#[cfg(test)]
mod tests {
    use super::{angular_span, identify, median, sides, Fragment, Fragmentation, Labels, SizeFits, BROKEN_DAMAGE};
    use crate::crack::test_plate::{crack_at, nearest, origin, plate, plate_with};
    use crate::crack::{insert, seed_notches, CrackKind};
    use crate::solver::State;
    use nalgebra::Vector2;
    use std::f64::consts::{PI, TAU};

    /// The angular span is the full turn less the largest gap between
    /// neighbouring angles, the gap across -pi / pi included.
    #[test]
    fn angular_span_is_the_turn_less_the_largest_gap() {
        assert_eq!(angular_span(vec![]), 0.0);
        assert_eq!(angular_span(vec![1.0]), 0.0);
        assert!((angular_span(vec![0.5, 0.1]) - 0.4).abs() < 1e-15);
        assert!((angular_span(vec![0.1, 0.5, 0.3, -0.2]) - 0.7).abs() < 1e-15);
        // Across the cut at pi: 3.0 and -3.0 are 2 pi - 6 apart.
        assert!((angular_span(vec![3.0, -3.0]) - (TAU - 6.0)).abs() < 1e-15);
        assert!((angular_span(vec![-3.0, 3.0, 2.9]) - (TAU - 5.9)).abs() < 1e-14);
        // Spread around the turn: four quarter gaps, the span three quarters.
        let q = [-PI, -0.5 * PI, 0.0, 0.5 * PI];
        assert!((angular_span(q.to_vec()) - 1.5 * PI).abs() < 1e-14);
    }

    /// The median of an odd sample is its middle value, of an even one
    /// the mean of its middle two, whatever the order; 0 for none.
    #[test]
    fn median_of_odd_even_and_empty_samples() {
        assert_eq!(median(&[]), 0.0);
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&[5.0]), 5.0);
        assert_eq!(median(&[9.0, 1.0]), 5.0);
    }

    /// The fits of a small sample: Rayleigh's sigma from the second
    /// moment, the Weibull shape solving its likelihood equation and the
    /// scale from it, each KS distance the largest gap between the fitted
    /// and the empirical distribution at the sample's points (both sides
    /// of each step); sizes that are not positive and finite are left out.
    #[test]
    fn size_fits_of_a_small_sample() {
        assert!(SizeFits::of(&[1.0, 2.0, 0.0, -1.0, f64::NAN, f64::INFINITY]).is_none());
        let xs = [3.0e-4, 1.0e-4, 2.0e-4, 5.0e-4, 0.0, -1.0];
        let f = SizeFits::of(&xs).expect("four sizes");
        let kept = [1.0e-4, 2.0e-4, 3.0e-4, 5.0e-4];
        let n = kept.len() as f64;
        let sigma = (kept.iter().map(|x| x * x).sum::<f64>() / (2.0 * n)).sqrt();
        assert!((f.rayleigh_sigma - sigma).abs() < 1e-15 * sigma, "{f:?}");
        let k = f.weibull_shape;
        let (sxk, sxkl) = kept
            .iter()
            .fold((0.0, 0.0), |(a, b), x: &f64| (a + x.powf(k), b + x.powf(k) * x.ln()));
        let mean_ln = kept.iter().map(|x| x.ln()).sum::<f64>() / n;
        let residual = sxkl / sxk - 1.0 / k - mean_ln;
        assert!(
            residual.abs() < 1e-9,
            "the likelihood equation: {residual:e} at k = {k}"
        );
        assert!(
            (f.weibull_scale - (sxk / n).powf(1.0 / k)).abs() < 1e-12 * f.weibull_scale,
            "{f:?}"
        );
        // The CDFs: at sigma, 1 - e^(-1/2); at the scale, 1 - e^(-1).
        assert!((f.rayleigh(sigma) - (1.0 - (-0.5f64).exp())).abs() < 1e-15);
        assert!((f.weibull(f.weibull_scale) - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
        assert!((f.weibull(0.5 * f.weibull_scale) - (1.0 - (-(0.5f64.powf(k))).exp())).abs() < 1e-15);
        let ks = |cdf: &dyn Fn(f64) -> f64| {
            let mut d = 0.0f64;
            for (i, &x) in kept.iter().enumerate() {
                d = d
                    .max((cdf(x) - i as f64 / n).abs())
                    .max((cdf(x) - (i + 1) as f64 / n).abs());
            }
            d
        };
        assert!((f.rayleigh_ks - ks(&|s| f.rayleigh(s))).abs() < 1e-15, "{f:?}");
        assert!((f.weibull_ks - ks(&|s| f.weibull(s))).abs() < 1e-15, "{f:?}");
        assert!(f.rayleigh_ks > 0.0 && f.weibull_ks > 0.0);
    }

    fn fragment(id: usize, particles: usize, mass: f64, size: f64, arc: Option<f64>) -> Fragment {
        Fragment {
            id,
            particles,
            mass,
            area: 0.0,
            centroid: [0.0; 2],
            velocity: [0.0; 2],
            kinetic: 0.0,
            size,
            arc_length: arc,
        }
    }

    /// The summary counts every piece, measures those with at least
    /// `min_particles` (sizes in id order, their mean and median, their
    /// masses), gives the largest piece's share of all the mass, and fits
    /// the arc lengths where there are arcs, else the sizes.
    #[test]
    fn the_summary_counts_measures_and_fits_the_pieces_kept() {
        let pieces = Fragmentation {
            fragments: vec![
                fragment(0, 10, 4.0, 3e-4, None),
                fragment(1, 2, 1.0, 1e-4, None),
                fragment(2, 5, 2.0, 1e-4, None),
                fragment(3, 7, 3.0, 2e-4, None),
            ],
            of_particle: vec![],
        };
        let s = pieces.summary(5);
        assert_eq!((s.count, s.count_min_particles), (4, 3));
        assert_eq!(s.sizes, vec![3e-4, 1e-4, 2e-4]);
        assert_eq!(s.masses, vec![4.0, 2.0, 3.0]);
        assert!((s.mean_equivalent_diameter - 2e-4).abs() < 1e-18);
        assert_eq!(s.median_equivalent_diameter, 2e-4);
        assert_eq!(s.largest_mass_fraction, 0.4);
        assert_eq!(s.size_fits, SizeFits::of(&[3e-4, 1e-4, 2e-4]));
        assert!(s.size_fits.is_some());
        assert!(s.mean_arc_length.is_none() && s.median_arc_length.is_none() && s.arc_lengths.is_none());
        // Two kept: no fits; none kept: zeros.
        assert!(pieces.summary(7).size_fits.is_none());
        let none = pieces.summary(11);
        assert_eq!((none.count, none.count_min_particles), (4, 0));
        assert_eq!(
            (none.mean_equivalent_diameter, none.median_equivalent_diameter),
            (0.0, 0.0)
        );
        // With arcs, the fits are of the arc lengths.
        let ring = Fragmentation {
            fragments: vec![
                fragment(0, 10, 1.0, 3e-4, Some(1e-3)),
                fragment(1, 10, 1.0, 1e-4, Some(2e-3)),
                fragment(2, 10, 2.0, 1e-4, Some(6e-3)),
            ],
            of_particle: vec![],
        };
        let r = ring.summary(1);
        assert_eq!(r.arc_lengths, Some(vec![1e-3, 2e-3, 6e-3]));
        assert!((r.mean_arc_length.expect("arcs") - 3e-3).abs() < 1e-18);
        assert_eq!(r.median_arc_length, Some(2e-3));
        assert_eq!(r.size_fits, SizeFits::of(&[1e-3, 2e-3, 6e-3]));
        assert_eq!(r.largest_mass_fraction, 0.5);
        let empty = Fragmentation {
            fragments: vec![],
            of_particle: vec![],
        };
        assert_eq!(empty.summary(1).largest_mass_fraction, 0.0);
    }

    /// `fragments.csv`: a header and a row per fragment, the arc length
    /// left empty where there is none.
    #[test]
    fn the_csv_has_a_row_per_fragment() {
        let mut a = fragment(0, 3, 2.0, 1.5e-4, None);
        a.area = 1e-8;
        a.centroid = [1e-3, -2e-3];
        a.velocity = [0.5, -0.25];
        a.kinetic = 0.3125;
        let b = fragment(1, 1, 1.0, 1e-4, Some(2e-3));
        let csv = Fragmentation {
            fragments: vec![a, b],
            of_particle: vec![],
        }
        .csv(1.5e-6);
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(
            lines,
            vec![
                "time,id,particles,mass,area,centroid_x,centroid_y,velocity_x,velocity_y,kinetic,size,arc_length",
                "1.500000000e-6,0,3,2.000000000e0,1.000000000e-8,1.000000000e-3,-2.000000000e-3,5.000000000e-1,-2.500000000e-1,3.125000000e-1,1.500000000e-4,",
                "1.500000000e-6,1,1,1.000000000e0,0.000000000e0,0.000000000e0,0.000000000e0,0.000000000e0,0.000000000e0,0.000000000e0,1.000000000e-4,2.000000000e-3",
            ]
        );
    }

    /// An uncracked plate is one fragment: all its particles, mass and
    /// area, the centroid of its displaced particles, its momentum and
    /// kinetic energy, its equivalent diameter, no arc length (not an
    /// annulus).
    #[test]
    fn an_uncracked_plate_is_one_fragment() {
        let model = plate();
        let mut state = State::initial(&model);
        let n = model.particles.len();
        for i in 0..n {
            state.v[i] = Vector2::new(1.0 + i as f64 * 1e-3, -2.0);
            state.u[i] = Vector2::new(1e-6, 0.0);
        }
        let f = identify(&model, &state);
        assert_eq!(f.fragments.len(), 1);
        assert!(f.of_particle.iter().all(|&k| k == 0) && f.of_particle.len() == n);
        let p = &f.fragments[0];
        let m = &model.particles.mass;
        let mass: f64 = m.iter().sum();
        let area: f64 = model.particles.volume.iter().sum();
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-30);
        assert!(
            p.id == 0 && p.particles == n && close(p.mass, mass) && close(p.area, area),
            "{p:?}"
        );
        let cx: f64 = (0..n)
            .map(|i| m[i] * (model.particles.position[i].x + 1e-6))
            .sum::<f64>()
            / mass;
        let cy: f64 = (0..n).map(|i| m[i] * model.particles.position[i].y).sum::<f64>() / mass;
        assert!(close(p.centroid[0], cx) && close(p.centroid[1], cy), "{p:?}");
        let vx: f64 = (0..n).map(|i| m[i] * state.v[i].x).sum::<f64>() / mass;
        assert!(close(p.velocity[0], vx) && close(p.velocity[1], -2.0), "{p:?}");
        let ke: f64 = (0..n).map(|i| 0.5 * m[i] * state.v[i].norm_squared()).sum();
        assert!(close(p.kinetic, ke), "{p:?}");
        assert!(
            close(p.size, (4.0 * area / PI).sqrt()) && p.arc_length.is_none(),
            "{p:?}"
        );
    }

    /// An update cuts every link that an open piece crosses, wherever the
    /// piece lies in the grid of cells that finds the links near it: the
    /// cut flags after an inclined crack (30 degrees, five particles
    /// across the plate) opens equal a test of every link against every
    /// open piece.
    #[test]
    fn an_update_cuts_every_link_an_open_piece_crosses() {
        let model = plate();
        let o = origin(&model);
        let mut state = State::initial(&model);
        let law = model.fracture.as_ref().expect("fracture").law;
        let mut labels = Labels::new(&model);
        assert_eq!(labels.update(&model, &state), 1);
        let (c, t) = (o + Vector2::new(1.0e-3, 0.5e-3), Vector2::new(PI / 6.0, 0.0));
        let (t, normal) = (Vector2::new(t.x.cos(), t.x.sin()), Vector2::new(-t.x.sin(), t.x.cos()));
        // Cracks particle `p` on the line through `c` along `t`.
        let crack_on_line = |state: &mut State<2>, p: usize| {
            let x = model.particles.position[p];
            let on_line = x - normal * normal.dot(&(x - c));
            let (time, kind, strength, energy) = (0.0, CrackKind::Nucleation, 3e8, 100.0);
            let born = Vector2::zeros();
            insert(
                &model,
                &mut state.cracks,
                p,
                on_line,
                normal,
                time,
                kind,
                strength,
                energy,
                born,
            );
        };
        let mut inserted = 0;
        for s in [-0.8e-3, -0.4e-3, 0.0, 0.4e-3, 0.8e-3] {
            let p = nearest(&model, c + t * s, |i| state.cracks.can_crack(i));
            crack_on_line(&mut state, p);
            inserted += 1;
        }
        assert_eq!(inserted, 5);
        for p in state.cracks.points.iter_mut() {
            p.delta_max = 2.0 * p.open_at(&law);
        }
        labels.update(&model, &state);
        let pos = |i: usize| [model.particles.position[i].x, model.particles.position[i].y];
        let pieces: Vec<([f64; 2], [f64; 2])> = state
            .cracks
            .points
            .iter()
            .map(|p| ([p.reach[0].x, p.reach[0].y], [p.reach[1].x, p.reach[1].y]))
            .collect();
        let mut cut = 0;
        for i in 0..model.particles.len() {
            for l in labels.offsets[i] as usize..labels.offsets[i + 1] as usize {
                let j = labels.partners[l] as usize;
                let crossed = pieces.iter().any(|&(a, b)| super::cuts(pos(i), pos(j), a, b));
                assert_eq!(labels.cut[l], crossed, "the link {i}-{j}");
                cut += usize::from(crossed);
            }
        }
        assert!(cut > 50, "{cut} links cut");
        // A piece of any length: one point's piece stretched to 1.6 mm
        // along its crack, the only one open, cuts the links it crosses
        // four supports from its midpoint as well as beside it.
        let mut state = State::initial(&model);
        crack_on_line(&mut state, nearest(&model, c, |_| true));
        let long = &mut state.cracks.points[0];
        long.reach = [c - t * 0.8e-3, c + t * 0.8e-3];
        long.delta_max = 2.0 * long.open_at(&law);
        let (a, b) = ([long.reach[0].x, long.reach[0].y], [long.reach[1].x, long.reach[1].y]);
        let mut labels = Labels::new(&model);
        labels.update(&model, &state);
        let (mut cut, mut far) = (0, 0);
        for i in 0..model.particles.len() {
            for l in labels.offsets[i] as usize..labels.offsets[i + 1] as usize {
                let j = labels.partners[l] as usize;
                let crossed = super::cuts(pos(i), pos(j), a, b);
                assert_eq!(labels.cut[l], crossed, "the link {i}-{j} and the long piece");
                cut += usize::from(crossed);
                far += usize::from(crossed && (model.particles.position[i] - c).norm() > 4.0 * 0.2e-3);
            }
        }
        assert!(
            cut > 40 && far > 0,
            "{cut} links cut, {far} of them far from the midpoint"
        );
    }

    /// Three cracks along x = 1 mm, fully open, cut the plate in two; the
    /// labels updated as the pieces open equal a labelling from scratch at
    /// each stage; the halves' masses and kinetic energies add up to the
    /// plate's; the fragments are numbered by their smallest particle.
    #[test]
    fn open_cracks_across_the_plate_make_two_fragments() {
        let model = plate();
        let o = origin(&model);
        let mut state = State::initial(&model);
        let n = model.particles.len();
        for i in 0..n {
            let x = model.particles.position[i].x - o.x;
            state.v[i] = Vector2::new(if x > 1e-3 { 1.0 } else { -1.0 }, 0.5);
        }
        let law = model.fracture.as_ref().expect("fracture").law;
        let mut labels = Labels::new(&model);
        assert_eq!(labels.update(&model, &state), 1);
        for y in [0.2e-3, 0.6e-3, 1.0e-3] {
            let p = nearest(&model, o + Vector2::new(1.0e-3, y), |_| true);
            assert!(state.cracks.can_crack(p));
            let x = model.particles.position[p];
            let t = Vector2::zeros();
            insert(
                &model,
                &mut state.cracks,
                p,
                x,
                Vector2::new(1.0, 0.0),
                0.0,
                CrackKind::Nucleation,
                3e8,
                100.0,
                t,
            );
        }
        // Shut: one fragment.
        assert_eq!(labels.update(&model, &state), 1);
        let open = |state: &mut State<2>, lo: f64, hi: f64| {
            for p in state.cracks.points.iter_mut() {
                let y = p.position.y - o.y;
                if (lo..hi).contains(&y) {
                    p.delta_max = 2.0 * p.open_at(&law);
                }
            }
        };
        // Open below y = 0.8 mm: still joined above.
        open(&mut state, -1.0, 0.8e-3);
        assert_eq!(labels.update(&model, &state), 1);
        assert_eq!(labels.of_particle(), identify(&model, &state).of_particle.as_slice());
        open(&mut state, 0.8e-3, 1.0);
        assert_eq!(labels.update(&model, &state), 2);
        let f = labels.fragmentation(&model, &state);
        assert_eq!(f, identify(&model, &state));
        let x = |i: usize| model.particles.position[i].x - o.x;
        for i in 0..n {
            if x(i) < 0.95e-3 || x(i) > 1.05e-3 {
                assert_eq!(
                    f.of_particle[i],
                    usize::from(x(i) > 1e-3),
                    "particle {i} at x = {}",
                    x(i)
                );
            }
        }
        let mass: f64 = model.particles.mass.iter().sum();
        let ke: f64 = (0..n)
            .map(|i| 0.5 * model.particles.mass[i] * state.v[i].norm_squared())
            .sum();
        let (m0, m1) = (f.fragments[0].mass, f.fragments[1].mass);
        assert!(
            ((m0 + m1) - mass).abs() < 1e-12 * mass && (m0 - m1).abs() < 1e-12 * mass,
            "{m0} {m1}"
        );
        let k: f64 = f.fragments.iter().map(|p| p.kinetic).sum();
        assert!((k - ke).abs() < 1e-12 * ke, "{k} {ke}");
        // Each enriched particle (the columns within a support of the
        // line) lends half its mass, with its velocity, to the far side
        // (the enriched degrees of freedom are at rest here).
        let mut p = [[0.0; 2]; 2];
        for i in 0..n {
            let m = model.particles.mass[i];
            let share = if state.cracks.of_particle_list(i).count() > 0 {
                [0.5, 0.5]
            } else if x(i) > 1e-3 {
                [0.0, 1.0]
            } else {
                [1.0, 0.0]
            };
            for side in 0..2 {
                for k in 0..2 {
                    p[side][k] += share[side] * m * state.v[i][k];
                }
            }
        }
        for side in 0..2 {
            let f = &f.fragments[side];
            for k in 0..2 {
                let v = p[side][k] / f.mass;
                assert!(
                    (f.velocity[k] - v).abs() < 1e-12,
                    "fragment {side}: {:?}, expected {v} along {k}",
                    f.velocity
                );
            }
        }
    }

    /// A notch cuts the links across it and a spacing beyond its ends:
    /// a notch from below the plate to y = 0.55 mm at x = 1.05 mm cuts the
    /// horizontal links across it up to y = 0.6 mm, not above 0.65 mm; a
    /// notch through the whole height makes two fragments.
    #[test]
    fn a_notch_cuts_the_links_across_it_and_a_spacing_beyond() {
        // Either way round: the notch's ends are alike.
        for line in [
            "from = [0.00105, -0.00005], to = [0.00105, 0.00055]",
            "from = [0.00105, 0.00055], to = [0.00105, -0.00005]",
        ] {
            let part = plate_with(&format!("notches = [{{ {line} }}]"), "criterion = \"rankine\"", "");
            let o = origin(&part);
            let mut state = State::initial(&part);
            seed_notches(&part, &mut state.cracks);
            let mut labels = Labels::new(&part);
            assert_eq!(labels.update(&part, &state), 1);
            let mut rows = 0;
            for row in 0..=10 {
                let y = row as f64 * 1e-4;
                let i = nearest(&part, o + Vector2::new(1.0e-3, y), |_| true);
                let j = nearest(&part, o + Vector2::new(1.1e-3, y), |_| true);
                let (a, b) = (i.min(j), i.max(j));
                let l = (labels.offsets[a] as usize..labels.offsets[a + 1] as usize)
                    .find(|&l| labels.partners[l] as usize == b)
                    .expect("a link");
                assert_eq!(labels.cut[l], y < 0.65e-3, "{line}: the link across at y = {y}");
                rows += usize::from(labels.cut[l]);
            }
            assert_eq!(rows, 7, "{line}");
        }
        let through = plate_with(
            "notches = [{ from = [0.00105, -0.00005], to = [0.00105, 0.00105] }]",
            "criterion = \"rankine\"",
            "",
        );
        let mut state = State::initial(&through);
        assert_eq!(identify(&through, &state).fragments.len(), 1, "no notch seeded, no cut");
        seed_notches(&through, &mut state.cracks);
        assert_eq!(identify(&through, &state).fragments.len(), 2);
    }

    /// Links between two broken particles (every point at least
    /// `BROKEN_DAMAGE`) are cut: all broken, every particle is a fragment;
    /// one broken, or all just below, the plate holds.
    #[test]
    fn links_between_broken_particles_are_cut() {
        let model = plate();
        let n = model.particles.len();
        let mut state = State::initial(&model);
        state.damage.iter_mut().for_each(|d| *d = BROKEN_DAMAGE);
        assert_eq!(identify(&model, &state).fragments.len(), n);
        state.damage.iter_mut().for_each(|d| *d = 0.99 * BROKEN_DAMAGE);
        assert_eq!(identify(&model, &state).fragments.len(), 1);
        // One particle broken: its links to unbroken ones hold.
        let t = &model.quadrature.by_particle;
        let mut one = State::initial(&model);
        for k in t.range(n / 2) {
            one.damage[t.index[k] as usize] = 1.0;
        }
        assert_eq!(identify(&model, &one).fragments.len(), 1);
    }

    /// What `sides` makes of each particle, with every displacement and
    /// velocity, standard and enriched, nonzero: an unenriched particle
    /// whole at `x + u`, `v`; a particle with one enrichment as two halves
    /// at `x +- u~`, `v +- v~`, the `+` half to the particle's own fragment
    /// if it lies on the normal's side, else to the nearest particle in its
    /// support on that side (the lowest index on ties), and the `-` half
    /// likewise; a particle with two enrichments (crossing cracks, with
    /// branching on) whole at `x + u + sum psi u~`, `v + sum psi v~`.
    #[test]
    fn sides_of_particles_with_none_one_and_two_enrichments() {
        let initiation = "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5";
        let model = plate_with("", initiation, "");
        let o = origin(&model);
        let pos = &model.particles.position;
        let mut state = State::initial(&model);
        for (at, normal) in [((1.0e-3, 0.5e-3), (1.0, 0.0)), ((1.1e-3, 0.5e-3), (0.0, 1.0))] {
            let p = nearest(&model, o + Vector2::new(at.0, at.1), |i| state.cracks.can_crack(i));
            let n = Vector2::new(normal.0, normal.1);
            crack_at(&model, &mut state.cracks, p, pos[p], n, CrackKind::Nucleation);
        }
        let n = model.particles.len();
        for i in 0..n {
            let t = i as f64;
            state.u[i] = Vector2::new(1e-7 * (0.3 * t).sin(), 2e-7 + 1e-9 * t);
            state.v[i] = Vector2::new(0.3 + 1e-3 * t, -0.1 * (0.7 * t).cos());
        }
        let c = &mut state.cracks;
        for k in 0..c.list.len() {
            let t = k as f64;
            c.u[k] = Vector2::new(3e-7 + 1e-9 * t, -1e-7 * (0.9 * t).cos());
            c.v[k] = Vector2::new(0.2 + 1e-2 * (1.3 * t).sin(), 0.05 - 1e-3 * t);
        }
        // Labels that name the particles, so that each half's fragment
        // names the particle it went to.
        let of_particle: Vec<usize> = (0..n).collect();
        let out = sides(&model, &state, &of_particle);
        let c = &state.cracks;
        let (offsets, ids) = c.by_particle();
        let (mut at, mut counts, mut counts_by_way) = (0, [0usize; 3], [0usize; 3]);
        for i in 0..n {
            let own: Vec<usize> = ids[offsets[i] as usize..offsets[i + 1] as usize]
                .iter()
                .map(|&k| k as usize)
                .collect();
            let (x, v, m) = (pos[i] + state.u[i], state.v[i], model.particles.mass[i]);
            counts[own.len().min(2)] += 1;
            if own.len() == 1 {
                let k = own[0];
                let crack = &c.list[k];
                let side = |j: usize| (pos[j] - crack.point).dot(&crack.normal);
                let tol = 1e-6 * model.spacing;
                let dist = |j: usize| (pos[j] - pos[i]).norm();
                // Half `s` went to `j`: the particle itself on that side,
                // else the nearest in its support on that side (by a scan
                // of all), else (none in the support) a particle on that
                // side beyond it that the cell list offered, or itself.
                let check = |s: f64, j: usize| {
                    if side(i) * s > tol {
                        return j == i;
                    }
                    let h = model.particles.support[i];
                    let nearest = (0..n)
                        .filter(|&j| dist(j) <= h && side(j) * s > tol)
                        .min_by(|&a, &b| dist(a).total_cmp(&dist(b)).then(a.cmp(&b)));
                    match nearest {
                        Some(w) => j == w,
                        None => j == i || (side(j) * s > tol && dist(j) > h),
                    }
                };
                let (plus, minus) = (out[at], out[at + 1]);
                at += 2;
                assert_eq!(
                    (plus.1, plus.2, plus.3),
                    (0.5 * m, x + c.u[k], v + c.v[k]),
                    "particle {i}'s + half"
                );
                assert_eq!(
                    (minus.1, minus.2, minus.3),
                    (0.5 * m, x - c.u[k], v - c.v[k]),
                    "particle {i}'s - half"
                );
                assert!(
                    check(1.0, plus.0) && check(-1.0, minus.0),
                    "particle {i}'s halves went to {} and {}",
                    plus.0,
                    minus.0
                );
                counts_by_way[usize::from(plus.0 != i) + usize::from(minus.0 != i)] += 1;
            } else {
                let (mut xs, mut vs) = (x, v);
                for &k in &own {
                    let psi = c.list[k].psi(&pos[i]);
                    xs += c.u[k] * psi;
                    vs += c.v[k] * psi;
                }
                assert_eq!(out[at], (i, m, xs, vs), "particle {i} with {} enrichments", own.len());
                at += 1;
            }
        }
        assert_eq!(at, out.len());
        assert!(
            counts[1] > 10 && counts[2] > 0,
            "particles with none, one and two or more enrichments: {counts:?}"
        );
        assert!(
            counts_by_way[1] > 0,
            "once-enriched particles with one half elsewhere: {counts_by_way:?}"
        );
    }

    /// On an annulus a fragment's arc length is its angular span about the
    /// ring's centre times the mean radius: the whole ring, centred away
    /// from the origin, spans its mean circumference less the gap between
    /// neighbouring particles (under a spacing at the inner radius).
    #[test]
    fn an_uncracked_ring_spans_its_mean_circumference() {
        let text = r#"
name = "ring"
[geometry]
shape = "annulus"
center = [5e-3, -3e-3]
inner_radius = 0.8e-3
outer_radius = 1.0e-3
[discretization]
spacing = 0.1e-3
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.25
plane = "stress"
[time]
end = 1e-7
"#;
        let case = crate::Case::from_text("ring.toml", text, &[]).expect("a valid case");
        let model: crate::Model<2> = crate::build(&case).expect("a model");
        let f = identify(&model, &State::initial(&model));
        assert_eq!(f.fragments.len(), 1);
        let arc = f.fragments[0].arc_length.expect("an annulus has arc lengths");
        let (r, gap) = (0.9e-3, 0.1e-3 * 0.9 / 0.8);
        let circumference = TAU * r;
        assert!(
            arc < circumference && arc > circumference - gap,
            "arc {arc:e} m against the mean circumference {circumference:e} m"
        );
    }
}
