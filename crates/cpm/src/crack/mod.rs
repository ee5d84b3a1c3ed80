//! Cracks of the cracking particles method (MODEL.md 3, 4.3, 4.4).
//!
//! A cracked particle owns one straight segment through it with a frozen
//! normal, spanning its support (or `[initiation] segment_length`, where
//! that is longer). Every particle whose support the segment
//! cuts (its own included) is enriched with the sign of that segment's line,
//! `N_J(X) psi(X) u~_J`, `psi = sign((X - X_I) . n_I)`: the enriched
//! particles around a crack then form a partition of unity there, so the
//! two sides can separate completely (MODEL.md 10, the second cure of
//! "coupling across an open crack"; measured by B3/B4). A particle holds at
//! most one enrichment. Cohesive tractions act on the union of the
//! segments, integrated once: each new segment adds only the part of its
//! line that collinear earlier segments do not cover, so a straight crack
//! dissipates `G_f x length` however many particles it crosses.

pub mod cohesive;
pub mod enrichment;
pub mod initiation;
pub mod obscuration;
pub mod rules;

use crate::dim::{Dim, Dimension};
use crate::model::Model;
use nalgebra::SVector;

/// "No crack" in [`Cracks::of_particle`].
pub const NONE: u32 = u32::MAX;

/// Two normals count as parallel above this |cos| (20 degrees).
pub const PARALLEL_COS: f64 = 0.94;

pub use crate::model::{ENRICHMENTS_WITH_BRANCHING, MAX_ENRICHMENTS};

/// How a crack came to be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum CrackKind {
    /// From a notch of the case, traction-free from t = 0.
    Notch,
    /// A new crack away from existing ones.
    Nucleation,
    /// A particle next to the tip of an existing crack.
    Propagation,
    /// Not cracked itself: enriched because a crack segment cuts its support.
    Cut,
}

/// One enriched particle and the crack line it is enriched with.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Crack<const D: usize> {
    /// The particle.
    pub particle: u32,
    /// A point on the crack line (the cracked particle's reference position).
    pub point: SVector<f64, D>,
    /// Unit normal (frozen).
    pub normal: SVector<f64, D>,
    /// Time of cracking (s).
    pub time: f64,
    /// Nucleation, propagation, notch, or cut by another's segment.
    pub kind: CrackKind,
    /// For a cracked particle: the interval of its line, as parameters
    /// along its tangent `(-n_y, n_x)` from `point`, where its enrichment
    /// makes the displacement jump (m).
    pub extent: [f64; 2],
}

impl<const D: usize> Crack<D> {
    /// Whether the particle cracked itself (not [`CrackKind::Cut`]).
    pub fn is_primary(&self) -> bool {
        self.kind != CrackKind::Cut
    }
}

impl<const D: usize> Crack<D> {
    /// The sign enrichment at `x`.
    #[inline]
    pub fn psi(&self, x: &SVector<f64, D>) -> f64 {
        if (x - self.point).dot(&self.normal) >= 0.0 {
            1.0
        } else {
            -1.0
        }
    }

    /// Whether `other` lies on this crack's line: near-parallel normal and
    /// closer than `tol` to the line.
    pub fn collinear(&self, x: &SVector<f64, D>, normal: &SVector<f64, D>, tol: f64) -> bool {
        self.normal.dot(normal).abs() > PARALLEL_COS && (x - self.point).dot(&self.normal).abs() < tol
    }
}

/// A cohesive integration point on a crack.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct CohesivePoint<const D: usize> {
    /// Owning crack (index into [`Cracks::list`]).
    pub crack: u32,
    /// Reference position (m).
    pub position: SVector<f64, D>,
    /// The piece of crack line it stands for: its ends (m).
    pub piece: [SVector<f64, D>; 2],
    /// The piece as it cuts links between particles: where the piece
    /// ends on the body's boundary it reaches a spacing beyond it, so that
    /// a link along a curved boundary (whose chord leaves the body) is cut
    /// too (m).
    pub reach: [SVector<f64, D>; 2],
    /// Length it integrates (m).
    pub weight: f64,
    /// Cohesive strength (Pa): the strength of the particle that cracked.
    pub strength: f64,
    /// Fracture energy (J/m^2): that of the particle that cracked.
    pub fracture_energy: f64,
    /// Largest effective opening so far (m).
    pub delta_max: f64,
    /// Displacement jump at the last step (m).
    pub jump: SVector<f64, D>,
    /// Traction at the last step (Pa).
    pub traction: SVector<f64, D>,
    /// Work done on this point's traction so far, `weight x int t . d[[u]]`
    /// (J per m in 2D): its share of [`Cracks::cohesive_work`].
    #[serde(default)]
    pub work: f64,
    /// Whether its traction acted in the last half kick: false for a point
    /// born at the end of the last step (the step's first half kick used
    /// the forces computed before it), so that its first work increment is
    /// that of the traction that acted, `(0 + t) / 2`, not `(t_born + t) / 2`.
    #[serde(default = "acted_by_default")]
    pub acted: bool,
}

/// Points read from a checkpoint without [`CohesivePoint::acted`] had
/// acted (a checkpoint is written between steps, after the kicks).
fn acted_by_default() -> bool {
    true
}

impl<const D: usize> CohesivePoint<D> {
    /// Energy stored in this point's traction, recoverable on unloading
    /// (J per m in 2D).
    pub fn recoverable(&self) -> f64 {
        0.5 * self.weight * self.traction.dot(&self.jump)
    }

    /// Energy this point has dissipated: its work less what it stores
    /// (J per m in 2D). Summed over the points, the cohesive dissipation.
    pub fn dissipated(&self) -> f64 {
        self.work - self.recoverable()
    }

    /// Opening at which this point is fully open under `law`.
    pub fn open_at(&self, law: &cohesive::Law) -> f64 {
        law.opening(self.strength, self.fracture_energy)
    }

    /// Whether this point is fully open under `law`.
    pub fn is_open(&self, law: &cohesive::Law) -> bool {
        self.delta_max >= self.open_at(law)
    }
}

/// The crack part of the State.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct Cracks<const D: usize> {
    /// Enrichments (cracked particles and the particles their segments
    /// cut) in order of appearance.
    pub list: Vec<Crack<D>>,
    /// First enrichment of each particle, or [`NONE`].
    pub of_particle: Vec<u32>,
    /// The particle's own crack (it cracked), or [`NONE`].
    pub own: Vec<u32>,
    /// Enrichments per particle.
    pub count: Vec<u8>,
    /// Enriched displacement `u~` per crack (m).
    pub u: Vec<SVector<f64, D>>,
    /// Enriched velocity per crack (m/s).
    pub v: Vec<SVector<f64, D>>,
    /// Net enriched force per crack (N per m in 2D).
    pub force: Vec<SVector<f64, D>>,
    /// Cohesive points.
    pub points: Vec<CohesivePoint<D>>,
    /// Work done on the cohesive tractions so far (J per m).
    pub cohesive_work: f64,
}

impl<const D: usize> Cracks<D> {
    /// Centres and birth times of the obscuration zones: the nucleations
    /// so far ([`obscuration::Zones`]).
    pub fn zone_centres(&self) -> Vec<(SVector<f64, D>, f64)> {
        self.list
            .iter()
            .filter(|c| c.kind == CrackKind::Nucleation)
            .map(|c| (c.point, c.time))
            .collect()
    }

    /// The enrichments of particle `i`, in order: the `count[i]` entries
    /// of the list from `of_particle[i]` on that belong to it (none without
    /// one; no scan of the whole list, which grows with every crack).
    pub fn of_particle_list(&self, i: usize) -> impl Iterator<Item = &Crack<D>> + '_ {
        let first = self.of_particle[i];
        let start = if first == NONE { self.list.len() } else { first as usize };
        self.list[start..]
            .iter()
            .filter(move |c| c.particle as usize == i)
            .take(self.count[i] as usize)
    }

    /// No cracks in a body of `n` particles.
    pub fn new(n: usize) -> Self {
        Cracks {
            of_particle: vec![NONE; n],
            own: vec![NONE; n],
            count: vec![0; n],
            ..Default::default()
        }
    }

    /// Energy stored in the cohesive tractions, recoverable on unloading (J per m).
    pub fn recoverable(&self) -> f64 {
        self.points.iter().map(CohesivePoint::recoverable).sum()
    }

    /// The enrichments of every particle, as offsets (`len = particles + 1`)
    /// into a list of enrichment indices.
    pub fn by_particle(&self) -> (Vec<u32>, Vec<u32>) {
        let n = self.of_particle.len();
        let mut offsets = vec![0u32; n + 1];
        for c in &self.list {
            offsets[c.particle as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut ids = vec![0u32; self.list.len()];
        for (k, c) in self.list.iter().enumerate() {
            ids[fill[c.particle as usize] as usize] = k as u32;
            fill[c.particle as usize] += 1;
        }
        (offsets, ids)
    }

    /// Displacements of the particles as shown in snapshots: each degree of
    /// freedom plus its enrichments on the particle's own side,
    /// `u_I + sum psi(X_I) u~_I` (the coefficient of the side it sits on).
    pub fn displayed(&self, u: &[SVector<f64, D>], x: &[SVector<f64, D>]) -> Vec<SVector<f64, D>> {
        own_side(u, &self.u, &self.list, x)
    }

    /// Velocities of the particles on their own side, `v_I + sum psi(X_I) v~_I`
    /// (as [`Cracks::displayed`] for the displacements).
    pub fn displayed_velocity(&self, v: &[SVector<f64, D>], x: &[SVector<f64, D>]) -> Vec<SVector<f64, D>> {
        own_side(v, &self.v, &self.list, x)
    }

    /// Whether particle `i` may still crack: no crack cuts it (its own or
    /// another's).
    pub fn can_crack(&self, i: usize) -> bool {
        self.own[i] == NONE && self.count[i] == 0
    }

    /// Cohesive points whose opening reached full separation under `law`.
    pub fn fully_open(&self, law: &cohesive::Law) -> usize {
        self.points.iter().filter(|p| p.is_open(law)).count()
    }
}

/// `a_I + sum psi(X_I) e_I` over the enrichments of each particle.
fn own_side<const D: usize>(
    a: &[SVector<f64, D>],
    e: &[SVector<f64, D>],
    list: &[Crack<D>],
    x: &[SVector<f64, D>],
) -> Vec<SVector<f64, D>> {
    let mut out = a.to_vec();
    for (k, c) in list.iter().enumerate() {
        let i = c.particle as usize;
        out[i] += e[k] * c.psi(&x[i]);
    }
    out
}

/// Parameter intervals of `[lo, hi]` not covered by `covered`.
fn uncovered(lo: f64, hi: f64, mut covered: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    covered.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut out = Vec::new();
    let mut at = lo;
    for (a, b) in covered {
        if a > at {
            out.push((at, a.min(hi)));
        }
        at = at.max(b);
        if at >= hi {
            break;
        }
    }
    if at < hi {
        out.push((at, hi));
    }
    out.into_iter().filter(|(a, b)| b > a).collect()
}

fn tangent_of<const D: usize>(normal: &SVector<f64, D>) -> SVector<f64, D> {
    let mut t = SVector::<f64, D>::zeros();
    t[0] = -normal[1];
    t[1] = normal[0];
    t
}

/// The arguments of [`insert`] that depend on the dimension: the model,
/// the cracks, and the point, normal and initial traction.
pub struct InsertArgs;

impl crate::dim::Family for InsertArgs {
    type Of<'a, const D: usize>
        = (&'a Model<D>, &'a mut Cracks<D>, [SVector<f64, D>; 3])
    where
        Dim: Dimension<D>;
}

/// Adds a crack at `particle` with unit `normal` at `time`, its line
/// through `point` (the particle's position, or its projection on the line
/// of the crack it continues): enriches the particle and every particle
/// whose support its segment `[x - h t, x + h t]` cuts (`x = point`, `h`
/// the [segment half length](crate::model::FractureModel::segment_half_length):
/// the particle's support radius unless `[initiation] segment_length` is
/// longer), and places cohesive points (carrying `initial_traction` until the
/// crack opens; cohesive strength `strength`, fracture energy
/// `fracture_energy`) on the part of the line where the enrichment makes the
/// displacement jump (the chords of the enriched supports) that collinear
/// earlier cracks do not already cover.
///
/// 2D: generic code reaches it through [`Dimension::two`] with
/// [`InsertArgs`].
pub fn insert(
    model: &Model<2>,
    cracks: &mut Cracks<2>,
    particle: usize,
    point: SVector<f64, 2>,
    normal: SVector<f64, 2>,
    time: f64,
    kind: CrackKind,
    strength: f64,
    fracture_energy: f64,
    initial_traction: SVector<f64, 2>,
) {
    assert!(
        cracks.can_crack(particle),
        "a particle cracks once, and only while no crack cuts it"
    );
    let x = point;
    let h = model.particles.support[particle];
    let id = cracks.list.len() as u32;
    let capacity = model.fracture.as_ref().map_or(MAX_ENRICHMENTS, |f| f.enrichments);
    let tangent = tangent_of(&normal);
    // Enrich the particle and the supports its segment cuts; the jump then
    // spans the union of their chords on the line.
    let first = cracks.list.len();
    enrich(
        cracks,
        particle,
        Crack {
            particle: particle as u32,
            point: x,
            normal,
            time,
            kind,
            extent: [0.0, 0.0],
        },
    );
    cracks.own[particle] = id;
    let tol = 0.5 * model.spacing;
    let mut near = Vec::new();
    let hs = model.fracture.as_ref().map_or(h, |f| f.segment_half_length(h));
    model.cells.query(&x, hs + model.particles.max_support(), &mut near);
    for &j in &near {
        let j = j as usize;
        // A particle already enriched with this line (a collinear crack)
        // or with no room left is not enriched again.
        if j == particle || cracks.count[j] as usize >= capacity {
            continue;
        }
        let same_line = cracks.of_particle_list(j).any(|c| c.collinear(&x, &normal, tol));
        if same_line {
            continue;
        }
        let r = model.particles.position[j] - x;
        let along = r.dot(&tangent).clamp(-hs, hs);
        if cuts_support((r - tangent * along).norm(), model.particles.support[j]) {
            enrich(
                cracks,
                j,
                Crack {
                    particle: j as u32,
                    point: x,
                    normal,
                    time,
                    kind: CrackKind::Cut,
                    extent: [0.0, 0.0],
                },
            );
        }
    }
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for c in &cracks.list[first..] {
        let r = model.particles.position[c.particle as usize] - x;
        let (s, d, hj) = (
            r.dot(&tangent),
            r.dot(&normal).abs(),
            model.particles.support[c.particle as usize],
        );
        if d < hj {
            let half = (hj * hj - d * d).sqrt();
            lo = lo.min(s - half);
            hi = hi.max(s + half);
        }
    }
    cracks.list[first].extent = [lo, hi];
    // Parts of that chord which collinear earlier cracks already integrate.
    // Only a primary crack (a particle's own) whose jump overlaps [lo, hi]
    // counts ([`uncovered`] ignores the others), and such a crack lies near:
    // its extent spans at most its segment and two supports either side of
    // its point, its line is within `tol` of `x` and at most
    // `acos(PARALLEL_COS)` off this one, and its point within three
    // supports of its particle (a tip's continuation). So its particle is
    // within `reach` of `x` (twice the bound, to spare round-off), found
    // without a scan of the whole list, which grows with every crack.
    let h_max = model.particles.max_support();
    let hs_max = model.fracture.as_ref().map_or(h_max, |f| f.segment_half_length(h_max));
    let reach = 2.0 * (lo.abs().max(hi.abs()) + hs_max + 2.0 * h_max + tol) / PARALLEL_COS + 3.0 * h_max;
    model.cells.query(&x, reach, &mut near);
    let covered: Vec<(f64, f64)> = near
        .iter()
        .map(|&j| cracks.own[j as usize])
        .filter(|&k| k != NONE && (k as usize) < first)
        .map(|k| &cracks.list[k as usize])
        .filter(|c| matches!(c.kind, CrackKind::Nucleation | CrackKind::Propagation) && c.collinear(&x, &normal, tol))
        .map(|c| {
            let tc = tangent_of(&c.normal);
            let (a, b) = (
                (c.point + tc * c.extent[0] - x).dot(&tangent),
                (c.point + tc * c.extent[1] - x).dot(&tangent),
            );
            (a.min(b), a.max(b))
        })
        .collect();
    let inside = |u: f64| {
        let p = x + tangent * u;
        Dim::contains(&model.shape, &p, 0.0)
    };
    for (a0, b0) in uncovered(lo, hi, covered) {
        for (a, b) in inside_intervals(&inside, a0, b0, 0.25 * model.spacing) {
            let pieces = ((b - a) / model.spacing).ceil().max(1.0) as usize;
            let len = (b - a) / pieces as f64;
            // Ends clipped by the boundary (not the jump's own extent).
            let tiny = 1e-9 * model.spacing;
            let (out_a, out_b) = (a > a0 + tiny, b < b0 - tiny);
            for k in 0..pieces {
                for (half, g) in [(0.0, -0.577_350_269_189_625_8), (0.5, 0.577_350_269_189_625_8)] {
                    let u = a + len * (k as f64 + 0.5 + 0.5 * g);
                    let u0 = a + len * (k as f64 + half);
                    let u1 = u0 + 0.5 * len;
                    let r0 = if out_a && k == 0 && half == 0.0 {
                        u0 - model.spacing
                    } else {
                        u0
                    };
                    let r1 = if out_b && k + 1 == pieces && half == 0.5 {
                        u1 + model.spacing
                    } else {
                        u1
                    };
                    cracks.points.push(CohesivePoint {
                        crack: id,
                        position: x + tangent * u,
                        piece: [x + tangent * u0, x + tangent * u1],
                        reach: [x + tangent * r0, x + tangent * r1],
                        weight: 0.5 * len,
                        strength,
                        fracture_energy,
                        delta_max: 0.0,
                        jump: SVector::zeros(),
                        traction: initial_traction,
                        work: 0.0,
                        acted: false,
                    });
                }
            }
        }
    }
}

/// The parts of `[a, b]` where `inside` holds, found by sampling at `step`
/// and bisecting each change to round-off.
fn inside_intervals(inside: &dyn Fn(f64) -> bool, a: f64, b: f64, step: f64) -> Vec<(f64, f64)> {
    let n = ((b - a) / step).ceil().max(1.0) as usize;
    let at = |k: usize| a + (b - a) * (k as f64 / n as f64);
    let edge = |mut lo: f64, mut hi: f64| {
        // inside(lo) != inside(hi): bisect to the change.
        let want = inside(lo);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if inside(mid) == want {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let mut out = Vec::new();
    let mut start = inside(a).then_some(a);
    for k in 1..=n {
        let (u0, u1) = (at(k - 1), at(k));
        match (inside(u0), inside(u1)) {
            (false, true) => start = Some(edge(u0, u1)),
            (true, false) => {
                if let Some(s0) = start.take() {
                    out.push((s0, edge(u0, u1)));
                }
            }
            _ => {}
        }
    }
    if let Some(s0) = start {
        out.push((s0, b));
    }
    out.into_iter().filter(|(p, q)| q > p).collect()
}

/// Whether a line at `distance` from a particle cuts its support of
/// radius `support`. A support that only touches the line (one support
/// radius away, to round-off) is not cut: its shape function vanishes
/// there, and an enrichment by the sign would repeat its standard degree
/// of freedom (the same function, a stiffer spurious mode).
fn cuts_support(distance: f64, support: f64) -> bool {
    distance < support * (1.0 - 1e-9)
}

fn enrich<const D: usize>(cracks: &mut Cracks<D>, particle: usize, c: Crack<D>) {
    if cracks.of_particle[particle] == NONE {
        cracks.of_particle[particle] = cracks.list.len() as u32;
    }
    cracks.count[particle] += 1;
    cracks.list.push(c);
    cracks.u.push(SVector::zeros());
    cracks.v.push(SVector::zeros());
    cracks.force.push(SVector::zeros());
}

/// A point of the 2D geometry in the model's `D` dimensions (zero beyond the plane).
pub(crate) fn lift<const D: usize>(p: crate::geometry::P2) -> SVector<f64, D> {
    SVector::from_fn(|k, _| if k < 2 { p[k] } else { 0.0 })
}

/// Enriches the particles along the case's notches (traction-free): every
/// particle whose support the notch cuts (closer than its support radius to
/// the notch line, projection on the notch), with the notch's line as its
/// crack line, so the faces separate completely (as a Heaviside enrichment).
pub fn seed_notches<const D: usize>(model: &Model<D>, cracks: &mut Cracks<D>)
where
    Dim: Dimension<D>,
{
    for notch in &model.notches {
        let d = notch.to - notch.from;
        let len = d.norm();
        let t = lift(d / len);
        let mut n = SVector::<f64, D>::zeros();
        n[0] = -t[1];
        n[1] = t[0];
        let from = lift(notch.from);
        for i in 0..model.particles.len() {
            if cracks.of_particle[i] != NONE {
                continue;
            }
            let r = model.particles.position[i] - from;
            let along = r.dot(&t);
            if along >= 0.0 && along <= len && cuts_support(r.dot(&n).abs(), model.particles.support[i]) {
                enrich(
                    cracks,
                    i,
                    Crack {
                        particle: i as u32,
                        point: from,
                        normal: n,
                        time: 0.0,
                        kind: CrackKind::Notch,
                        extent: [0.0, 0.0],
                    },
                );
            }
        }
    }
}

/// The plate the crack modules' unit tests crack.
#[cfg(test)]
pub(crate) mod test_plate {
    use crate::model::Model;
    use nalgebra::Vector2;

    /// Density of the plate's material (kg/m^3).
    pub const DENSITY: f64 = 2750.0;

    /// A 2 x 1 mm plate of the B3 material at 0.1 mm spacing (support
    /// radius 0.2 mm), Rankine: cracks from any particle, no tip rule, no
    /// zones.
    pub fn plate() -> Model<2> {
        plate_with("", "criterion = \"rankine\"", "")
    }

    /// The plate with other keys: `geometry` lines added to that table,
    /// `initiation` the `[initiation]` table's lines (its criterion
    /// included), `tables` (more tables) at the end.
    pub fn plate_with(geometry: &str, initiation: &str, tables: &str) -> Model<2> {
        plate_case(geometry, initiation, tables, &[])
    }

    /// [`plate_with`] with the overrides `sets` (`key.path=value`, as
    /// `--set` takes them); an empty `initiation` leaves the
    /// `[initiation]` table out (only notches crack).
    pub fn plate_case(geometry: &str, initiation: &str, tables: &str, sets: &[&str]) -> Model<2> {
        shaped_plate(
            &format!("shape = \"rectangle\"\nwidth = 0.002\nheight = 0.001\n{geometry}"),
            initiation,
            tables,
            sets,
        )
    }

    /// [`plate_case`] of another shape: `geometry` the whole
    /// `[geometry]` table's lines.
    pub fn shaped_plate(geometry: &str, initiation: &str, tables: &str, sets: &[&str]) -> Model<2> {
        let initiation = if initiation.is_empty() {
            String::new()
        } else {
            format!("[initiation]\n{initiation}")
        };
        let text = format!(
            r#"
name = "plate"
[geometry]
{geometry}
[discretization]
spacing = 1e-4
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.25
plane = "stress"
[cohesive]
strength = 300e6
fracture_energy = 100.0
{initiation}
[time]
end = 1e-7
{tables}
"#
        );
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        let case = crate::Case::from_text("plate.toml", &text, &sets).expect("a valid case");
        crate::build(&case).expect("a model")
    }

    /// Inserts a crack of `particle` at `point` with `normal`, strength
    /// 100 MPa, 10 J/m^2 and no born traction, at t = 0.
    pub fn crack_at(
        model: &Model<2>,
        cracks: &mut super::Cracks<2>,
        particle: usize,
        point: Vector2<f64>,
        normal: Vector2<f64>,
        kind: super::CrackKind,
    ) {
        super::insert(
            model,
            cracks,
            particle,
            point,
            normal,
            0.0,
            kind,
            1e8,
            10.0,
            Vector2::zeros(),
        );
    }

    /// The corner of the plate's particles with the smallest coordinates.
    pub fn origin(model: &Model<2>) -> Vector2<f64> {
        model
            .particles
            .position
            .iter()
            .fold(Vector2::repeat(f64::INFINITY), |m, x| m.inf(x))
    }

    /// The particle nearest to `p` among those `keep` takes.
    pub fn nearest(model: &Model<2>, p: Vector2<f64>, keep: impl Fn(usize) -> bool) -> usize {
        (0..model.particles.len())
            .filter(|&i| keep(i))
            .min_by(|&a, &b| {
                let d = |i: usize| (model.particles.position[i] - p).norm();
                d(a).total_cmp(&d(b))
            })
            .expect("a particle")
    }
}

#[cfg(test)]
mod tests {
    use super::{enrich, uncovered, Crack, CrackKind, Cracks};
    use nalgebra::Vector2;

    /// What `insert` relies on when it looks for covering cracks near the
    /// new one only: intervals that miss `[lo, hi]` change nothing, nor
    /// does the order the intervals come in.
    #[test]
    fn uncovered_ignores_intervals_outside_and_their_order() {
        let mut seed = 7u64;
        let mut u = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let (lo, hi) = (-1.0 + 0.5 * u(), 0.5 + 0.5 * u());
            let all: Vec<(f64, f64)> = (0..(u() * 8.0) as usize)
                .map(|_| {
                    let a = -4.0 + 8.0 * u();
                    (a, a + 2.0 * u())
                })
                .collect();
            let near: Vec<(f64, f64)> = all.iter().copied().filter(|&(a, b)| b >= lo && a <= hi).collect();
            let mut reversed = all.clone();
            reversed.reverse();
            let expected = uncovered(lo, hi, all.clone());
            assert_eq!(uncovered(lo, hi, near), expected, "{lo} {hi} {all:?}");
            assert_eq!(uncovered(lo, hi, reversed), expected, "{lo} {hi} {all:?}");
        }
    }

    /// A particle's enrichments found from its first are those a scan of
    /// the whole list finds, in the same order, with other particles'
    /// enrichments in between.
    #[test]
    fn a_particles_enrichments_are_found_from_its_first() {
        let mut cracks = Cracks::<2>::new(4);
        let crack = |particle: u32, time: f64| Crack {
            particle,
            point: Vector2::new(time, 0.0),
            normal: Vector2::new(1.0, 0.0),
            time,
            kind: CrackKind::Cut,
            extent: [0.0, 0.0],
        };
        for (k, &p) in [2u32, 0, 2, 1, 0, 2].iter().enumerate() {
            enrich(&mut cracks, p as usize, crack(p, k as f64));
        }
        for i in 0..4 {
            let scan: Vec<f64> = cracks
                .list
                .iter()
                .filter(|c| c.particle as usize == i)
                .map(|c| c.time)
                .collect();
            let found: Vec<f64> = cracks.of_particle_list(i).map(|c| c.time).collect();
            assert_eq!(found, scan, "particle {i}");
        }
        assert_eq!(cracks.of_particle_list(3).count(), 0);
    }

    /// The sign enrichment: +1 on the normal's side of the line (and on
    /// it), -1 on the other, whatever the point on the line.
    #[test]
    fn psi_is_the_side_of_the_line() {
        let c = Crack {
            particle: 0,
            point: Vector2::new(1.0, 2.0),
            normal: Vector2::new(0.6, 0.8),
            time: 0.0,
            kind: CrackKind::Nucleation,
            extent: [0.0, 0.0],
        };
        let along = Vector2::new(-0.8, 0.6);
        for s in [-3.0, 0.0, 5.0] {
            let on = c.point + along * s;
            assert_eq!(c.psi(&on), 1.0, "on the line at {s}");
            assert_eq!(c.psi(&(on + c.normal * 1e-9)), 1.0);
            assert_eq!(c.psi(&(on - c.normal * 1e-9)), -1.0);
        }
        // Far from the origin, on the side the normal points to.
        assert_eq!(c.psi(&Vector2::new(1.7, 2.1)), 1.0);
        assert_eq!(c.psi(&Vector2::new(0.3, 2.0)), -1.0);
    }

    /// Collinear: a normal within 20 degrees (|cos| above 0.94, either
    /// sign) and a point closer than `tol` to the line, wherever along it.
    #[test]
    fn collinear_is_a_near_parallel_normal_near_the_line() {
        let c = Crack {
            particle: 0,
            point: Vector2::new(1.0, 2.0),
            normal: Vector2::new(1.0, 0.0),
            time: 0.0,
            kind: CrackKind::Nucleation,
            extent: [0.0, 0.0],
        };
        let unit = |deg: f64| Vector2::new(deg.to_radians().cos(), deg.to_radians().sin());
        let (tol, x) = (0.1, Vector2::new(1.05, -7.0));
        assert!(c.collinear(&x, &unit(0.0), tol));
        assert!(c.collinear(&x, &unit(195.0), tol), "the opposite normal");
        assert!(c.collinear(&Vector2::new(0.95, 9.0), &unit(19.0), tol));
        assert!(!c.collinear(&x, &unit(21.0), tol), "21 degrees off");
        assert!(!c.collinear(&Vector2::new(1.15, 2.0), &unit(0.0), tol), "beyond tol");
        assert!(
            !c.collinear(&Vector2::new(0.85, 2.0), &unit(0.0), tol),
            "beyond tol, behind"
        );
        assert!(!c.collinear(&Vector2::new(1.15, 2.0), &unit(90.0), tol));
    }

    /// A cohesive point's energies: it stores `w t . [[u]] / 2`, has
    /// dissipated its work less that, is fully open at the law's opening
    /// for its own strength and fracture energy (the linear law: `2 G /
    /// sigma`); the cracks' recoverable energy is the points' sum. A point
    /// read without `work` and `acted` (an older checkpoint) has done no
    /// work and had acted.
    #[test]
    fn a_cohesive_points_energies_and_opening() {
        use super::{cohesive::Law, CohesivePoint};
        let p = CohesivePoint::<2> {
            crack: 0,
            position: Vector2::zeros(),
            piece: [Vector2::zeros(); 2],
            reach: [Vector2::zeros(); 2],
            weight: 2e-5,
            strength: 200e6,
            fracture_energy: 50.0,
            delta_max: 0.0,
            jump: Vector2::new(1e-7, 3e-7),
            traction: Vector2::new(4e7, 1e8),
            work: 5e-3,
            acted: false,
        };
        let stored = 0.5 * 2e-5 * (4e7 * 1e-7 + 1e8 * 3e-7);
        assert!((p.recoverable() - stored).abs() < 1e-12 * stored);
        assert!((p.dissipated() - (5e-3 - stored)).abs() < 1e-12 * 5e-3);
        // The plate's linear law (300 MPa, 100 J/m^2: not the point's).
        let law: Law = super::test_plate::plate().fracture.expect("fracture").law;
        let open = 2.0 * 50.0 / 200e6;
        assert!((p.open_at(&law) - open).abs() < 1e-12 * open);
        assert!(!p.is_open(&law));
        assert!(CohesivePoint { delta_max: open, ..p }.is_open(&law));
        assert!(!CohesivePoint {
            delta_max: 0.999 * open,
            ..p
        }
        .is_open(&law));
        let mut cracks = Cracks::<2>::new(1);
        cracks.points = vec![p, CohesivePoint { weight: 1e-5, ..p }];
        assert!((cracks.recoverable() - 1.5 * stored).abs() < 1e-12 * stored);
        assert_eq!(cracks.fully_open(&law), 0);
        cracks.points.extend([CohesivePoint { delta_max: open, ..p }; 2]);
        assert_eq!(cracks.fully_open(&law), 2);
        let mut json = serde_json::to_value(p).expect("json");
        let fields = json.as_object_mut().expect("an object");
        fields.remove("work");
        fields.remove("acted");
        let old: CohesivePoint<2> = serde_json::from_value(json).expect("an older point");
        assert!(old.acted && old.work == 0.0);
    }

    /// Every particle's enrichments as offsets and ids, in list order;
    /// the shown displacement and velocity add each enrichment's value
    /// with the sign of the particle's own side.
    #[test]
    fn enrichments_by_particle_and_the_shown_fields() {
        let mut cracks = Cracks::<2>::new(4);
        let crack = |particle: u32, normal: Vector2<f64>| Crack {
            particle,
            point: Vector2::new(0.5, 0.0),
            normal,
            time: 0.0,
            kind: CrackKind::Cut,
            extent: [0.0, 0.0],
        };
        let (right, up) = (Vector2::new(1.0, 0.0), Vector2::new(0.0, 1.0));
        for (p, n) in [(2u32, right), (0, right), (2, up), (1, right), (0, up), (2, right)] {
            enrich(&mut cracks, p as usize, crack(p, n));
        }
        let (offsets, ids) = cracks.by_particle();
        assert_eq!(offsets, vec![0, 2, 3, 6, 6]);
        assert_eq!(ids, vec![1, 4, 3, 0, 2, 5]);
        // Particles at x = 0, 1, 2, 3 on y = -1: particle 0 left of the
        // vertical line, the others right of it, all below the horizontal.
        let x: Vec<Vector2<f64>> = (0..4).map(|i| Vector2::new(f64::from(i), -1.0)).collect();
        cracks.u = (0..6).map(|k| Vector2::new(f64::from(k + 1), 0.0)).collect();
        cracks.v = (0..6).map(|k| Vector2::new(0.0, 10.0 * f64::from(k + 1))).collect();
        let base = vec![Vector2::new(100.0, 100.0); 4];
        let shown = cracks.displayed(&base, &x);
        // 0: -u1 (left) - u4 (below); 1: +u3; 2: +u0 - u2 + u5; 3: none.
        let expect = [100.0 - 2.0 - 5.0, 100.0 + 4.0, 100.0 + 1.0 - 3.0 + 6.0, 100.0];
        for i in 0..4 {
            assert_eq!(shown[i], Vector2::new(expect[i], 100.0), "particle {i}");
        }
        let shown_v = cracks.displayed_velocity(&base, &x);
        for i in 0..4 {
            assert_eq!(
                shown_v[i],
                Vector2::new(100.0, 10.0 * (expect[i] - 100.0) + 100.0),
                "particle {i}"
            );
        }
    }

    /// The parts of an interval inside the body: sampled, each change
    /// bisected to round-off; the interval's own ends kept where inside.
    #[test]
    fn inside_intervals_finds_the_parts_and_their_ends() {
        use super::inside_intervals;
        let two = |u: f64| (0.3..=0.7).contains(&u) || (0.9..=1.2).contains(&u);
        let got = inside_intervals(&two, 0.0, 1.0, 0.25);
        assert_eq!(got.len(), 2, "{got:?}");
        for (g, e) in got.iter().zip([(0.3, 0.7), (0.9, 1.0)]) {
            assert!((g.0 - e.0).abs() < 1e-12 && (g.1 - e.1).abs() < 1e-12, "{got:?}");
        }
        assert_eq!(got[1].1, 1.0);
        let got = inside_intervals(&two, 0.5, 1.1, 0.05);
        assert_eq!(got[0].0, 0.5);
        assert!(
            (got[0].1 - 0.7).abs() < 1e-12 && (got[1].0 - 0.9).abs() < 1e-12 && got[1].1 == 1.1,
            "{got:?}"
        );
        assert!(inside_intervals(&two, 1.3, 2.0, 0.1).is_empty());
        assert_eq!(inside_intervals(&|_| true, -1.0, 2.0, 0.5), vec![(-1.0, 2.0)]);
        // A part narrower than the step between two samples is missed;
        // one spanning a sample is found.
        let narrow = |u: f64| (0.41..=0.44).contains(&u);
        assert!(inside_intervals(&narrow, 0.0, 1.0, 0.1).is_empty());
        let got = inside_intervals(&narrow, 0.0, 1.0, 0.02);
        assert!(
            got.len() == 1 && (got[0].0 - 0.41).abs() < 1e-12 && (got[0].1 - 0.44).abs() < 1e-12,
            "{got:?}"
        );
        // The samples span the interval's length, wherever it lies.
        let below = |u: f64| (-0.59..=-0.56).contains(&u);
        let got = inside_intervals(&below, -1.0, 0.0, 0.02);
        assert!(
            got.len() == 1 && (got[0].0 + 0.59).abs() < 1e-12 && (got[0].1 + 0.56).abs() < 1e-12,
            "{got:?}"
        );
    }

    /// In a body with holes a crack's chord is split where it crosses one
    /// (no cohesive point in a hole, points on both sides of it), and an
    /// end that a hole's edge clips, even by a twentieth of a spacing,
    /// reaches a spacing beyond its piece (for the fragments' links
    /// across the edge); an end inside the body does not.
    #[test]
    fn a_chord_across_holes_is_split_and_its_clipped_ends_reach_beyond() {
        use super::test_plate::{crack_at, nearest, shaped_plate};
        use crate::dim::{Dim, Dimension};
        // A 2 x 2 mm plate (particles at the nodes of a 0.1 mm grid), a
        // slot across the chord's lower part (y = 0.15-0.25 mm) and a hole
        // whose edge (y = 0.995 mm) lies just inside the chord's upper end
        // (1 mm: the particle two spacings above, a support beyond it).
        let model = shaped_plate(
            "shape = \"polygon\"\nvertices = [[0.0, 0.0], [0.002, 0.0], [0.002, 0.002], [0.0, 0.002]]\n\
             holes = [[[0.00095, 0.00015], [0.00115, 0.00015], [0.00115, 0.00025], [0.00095, 0.00025]], \
             [[0.00095, 0.000995], [0.00115, 0.000995], [0.00115, 0.0013], [0.00095, 0.0013]]]",
            "criterion = \"rankine\"",
            "",
            &[],
        );
        let h = model.spacing;
        let at = Vector2::new(1e-3, 0.5e-3);
        let p = nearest(&model, at, |_| true);
        let x = model.particles.position[p];
        assert!((x - at).norm() < 1e-12, "a lattice particle at {x}");
        let mut cracks = Cracks::<2>::new(model.particles.len());
        crack_at(&model, &mut cracks, p, x, Vector2::new(1.0, 0.0), CrackKind::Nucleation);
        // The chord runs along +y from the particle (tangent (0, 1)).
        let [lo, hi] = cracks.list[0].extent;
        let edge = 0.995e-3 - x.y;
        assert!(
            lo < 0.15e-3 - x.y && hi > edge && hi - edge < 0.1 * h,
            "the chord [{lo}, {hi}] must cross the slot and end just inside the hole"
        );
        let points: Vec<_> = cracks.points.iter().filter(|q| q.crack == 0).collect();
        for q in &points {
            assert!(
                Dim::contains(&model.shape, &q.position, 0.0),
                "a cohesive point in a hole: {}",
                q.position
            );
        }
        let below = points.iter().filter(|q| q.position.y < 0.15e-3).count();
        let above = points.iter().filter(|q| q.position.y > 0.25e-3).count();
        assert!(
            below > 0 && above > 0 && below + above == points.len(),
            "{below} {above}"
        );
        // The piece ending at the hole's edge reaches a spacing beyond it.
        let top = points
            .iter()
            .max_by(|a, b| a.piece[1].y.total_cmp(&b.piece[1].y))
            .expect("points");
        assert!((top.piece[1].y - 0.995e-3).abs() < 1e-15, "{}", top.piece[1]);
        assert!(
            (top.reach[1] - top.piece[1] - Vector2::new(0.0, h)).norm() < 1e-15,
            "{:?}",
            top.reach
        );
        // The part below the slot starts inside the body: its first piece
        // reaches no further than itself.
        let bottom = points
            .iter()
            .min_by(|a, b| a.piece[0].y.total_cmp(&b.piece[0].y))
            .expect("points");
        assert!((bottom.piece[0].y - (x.y + lo)).abs() < 1e-15 && bottom.reach[0] == bottom.piece[0]);
    }

    /// A notch enriches every particle whose support it cuts (closer than
    /// the support radius to the notch line, its foot on the notch) with
    /// the notch's line; a particle already enriched is not enriched
    /// again by a second notch.
    #[test]
    fn a_notch_enriches_the_supports_it_cuts() {
        use super::{seed_notches, test_plate::plate_with};
        let model = plate_with(
            "notches = [{ from = [0.0, 0.0005], to = [0.001, 0.0005] }, { from = [0.0005, 0.0], to = [0.0005, 0.0003] }]",
            "criterion = \"rankine\"",
            "",
        );
        let mut cracks = Cracks::<2>::new(model.particles.len());
        assert!((0..model.particles.len()).all(|i| cracks.can_crack(i)));
        seed_notches(&model, &mut cracks);
        let o = super::test_plate::origin(&model);
        let h = model.particles.support[0];
        let mut first = 0;
        for (i, x) in model.particles.position.iter().enumerate() {
            let r = x - o;
            let cut = (0.0..=1e-3).contains(&r.x) && (r.y - 5e-4).abs() < 0.99 * h;
            let cut2 = (0.0..=3e-4).contains(&r.y) && (r.x - 5e-4).abs() < 0.99 * h;
            let list: Vec<&Crack<2>> = cracks.of_particle_list(i).collect();
            assert_eq!(list.len(), usize::from(cut || cut2), "particle {i} at {r:?}");
            // A particle a notch cuts (not its own crack) may not crack.
            assert_eq!(cracks.can_crack(i), list.is_empty(), "particle {i}");
            if let Some(c) = list.first() {
                assert_eq!(c.kind, CrackKind::Notch);
                if cut {
                    first += 1;
                    assert_eq!(
                        (c.point - o, c.normal),
                        (Vector2::new(0.0, 5e-4), Vector2::new(0.0, 1.0)),
                        "{i}"
                    );
                } else {
                    assert_eq!(c.point - o, Vector2::new(5e-4, 0.0), "{i}");
                    assert!(
                        (c.normal - Vector2::new(-1.0, 0.0)).norm() < 1e-15,
                        "{i}: {:?}",
                        c.normal
                    );
                }
            }
        }
        // 11 columns x 3 rows: the rows at y = 0.3 and 0.7 mm, whose
        // supports only touch the notch line (a support radius from it,
        // to round-off), are left out, as `insert` leaves them out.
        assert_eq!(first, 11 * 3);
    }

    /// A crack enriches exactly the particles whose supports its segment
    /// cuts (closer to the segment than their support radius; a support
    /// that only touches it, as the rows a support above and below do
    /// here, is left out), each with the crack's line; its cohesive points
    /// cover the union of their chords in pieces of at most a spacing,
    /// two Gauss points each; a collinear continuation adds points only
    /// where the first crack's do not reach, and does not enrich again a
    /// particle that holds its line (with room for more enrichments); a
    /// particle with no room left is not enriched.
    #[test]
    fn a_crack_enriches_the_supports_it_cuts_and_integrates_their_chords() {
        use super::{
            insert,
            test_plate::{nearest, origin, plate},
        };
        use crate::geometry::{shape::segment_distance, P2};
        let mut model = plate();
        model.fracture.as_mut().expect("fracture").enrichments = 3;
        let n = model.particles.len();
        let o = origin(&model);
        let at = |x: f64, y: f64| nearest(&model, o + Vector2::new(x, y), |_| true);
        let (pos, h) = (&model.particles.position, model.particles.support[0]);
        let (a, b) = (at(1.0e-3, 0.5e-3), at(1.4e-3, 0.5e-3));
        let (xa, xb) = (pos[a], pos[b]);
        let normal = Vector2::new(0.0, 1.0);
        let tangent = Vector2::new(-1.0, 0.0);
        let traction = Vector2::new(0.0, 123.0);
        let mut cracks = Cracks::<2>::new(n);
        insert(
            &model,
            &mut cracks,
            a,
            xa,
            normal,
            1e-9,
            CrackKind::Nucleation,
            250e6,
            80.0,
            traction,
        );
        let p2 = |v: Vector2<f64>| P2::new(v.x, v.y);
        let cut_by = |c: Vector2<f64>, j: usize| {
            segment_distance(&p2(pos[j]), &p2(c - tangent * h), &p2(c + tangent * h)) < h * (1.0 - 1e-6)
        };
        let mut lo_hi = (f64::INFINITY, f64::NEG_INFINITY);
        for j in 0..n {
            let list: Vec<&Crack<2>> = cracks.of_particle_list(j).collect();
            let expect = j == a || cut_by(xa, j);
            assert_eq!(list.len(), usize::from(expect), "particle {j} at {:?}", pos[j] - o);
            if let Some(c) = list.first() {
                let kind = if j == a { CrackKind::Nucleation } else { CrackKind::Cut };
                assert_eq!((c.point, c.normal, c.time, c.kind), (xa, normal, 1e-9, kind), "{j}");
                let (s, d) = ((pos[j] - xa).dot(&tangent), (pos[j] - xa).dot(&normal).abs());
                let half = (h * h - d * d).sqrt();
                lo_hi = (lo_hi.0.min(s - half), lo_hi.1.max(s + half));
            }
        }
        assert_eq!(cracks.own[a], 0);
        assert!((0..n).filter(|&j| j != a).all(|j| cracks.own[j] == super::NONE));
        // The rows 0.2 mm above and below only touch the segment.
        let touching = at(1.0e-3, 0.7e-3);
        assert!(cracks.can_crack(touching) && !cracks.can_crack(at(1.0e-3, 0.6e-3)));
        // Chords: particles up to 0.3 mm along the line, a support each.
        let ext = cracks.list[0].extent;
        assert!(
            (ext[0] - lo_hi.0).abs() < 1e-15 && (ext[1] - lo_hi.1).abs() < 1e-15,
            "{ext:?}"
        );
        assert!(
            (ext[0] + 0.5e-3).abs() < 1e-12 && (ext[1] - 0.5e-3).abs() < 1e-12,
            "{ext:?}"
        );
        let points = cracks.points.clone();
        assert_eq!(points.len(), 20);
        let g = 0.5 / 3f64.sqrt();
        for (k, p) in points.iter().enumerate() {
            let (piece, second) = ((k / 2) as f64, k % 2 == 1);
            let u = -0.5e-3 + 1e-4 * (piece + 0.5 + if second { g } else { -g });
            assert!((p.position - (xa + tangent * u)).norm() < 1e-15, "point {k}");
            assert!((p.weight - 0.5e-4).abs() < 1e-18, "point {k}");
            let u0 = -0.5e-3 + 1e-4 * (piece + if second { 0.5 } else { 0.0 });
            assert!((p.piece[0] - (xa + tangent * u0)).norm() < 1e-15, "point {k}");
            assert!(
                (p.piece[1] - (xa + tangent * (u0 + 0.5e-4))).norm() < 1e-15,
                "point {k}"
            );
            assert_eq!(p.reach, p.piece, "inside the body: the piece");
            assert_eq!(
                (p.crack, p.strength, p.fracture_energy, p.traction),
                (0, 250e6, 80.0, traction)
            );
            assert!(p.delta_max == 0.0 && p.work == 0.0 && !p.acted && p.jump == Vector2::zeros());
        }
        // The continuation, collinear, 0.4 mm on: its chords reach 0.5 mm
        // either side of it, the first's cover up to 0.1 mm beyond it.
        assert!(cracks.can_crack(b));
        insert(
            &model,
            &mut cracks,
            b,
            xb,
            normal,
            2e-9,
            CrackKind::Propagation,
            250e6,
            80.0,
            traction,
        );
        let new: Vec<_> = cracks.points[20..].iter().collect();
        // 0.4 mm in pieces of at most a spacing (here 5 of 0.08 mm: the
        // length in spacings is 4 to round-off, and rounds up).
        assert!(new.len() % 2 == 0 && new.len() >= 8, "{}", new.len());
        assert!(new.iter().all(|p| p.weight <= 0.5e-4 * (1.0 + 1e-12)));
        let weight: f64 = new.iter().map(|p| p.weight).sum();
        assert!((weight - 0.4e-3).abs() < 1e-15, "{weight}");
        let along = |p: &&super::CohesivePoint<2>| (p.position - xa).dot(&tangent);
        assert!(new
            .iter()
            .all(|p| along(p) < -0.5e-3 && along(p) > -0.9e-3 && p.crack == cracks.own[b]));
        for j in 0..n {
            let count = cracks.of_particle_list(j).count();
            let both = (j == a || cut_by(xa, j)) && (j == b || cut_by(xb, j));
            let either = j == a || j == b || cut_by(xa, j) || cut_by(xb, j);
            assert_eq!(
                count,
                usize::from(either),
                "particle {j}: one enrichment of the line{}",
                if both { " (cut by both)" } else { "" }
            );
        }
        // A crossing crack at a third particle: those it cuts that hold a
        // line get a second enrichment, up to the capacity; with the
        // capacity at one, none.
        let c = at(1.2e-3, 0.7e-3);
        assert!(cracks.can_crack(c));
        let vertical = Vector2::new(1.0, 0.0);
        let cross = |model: &crate::model::Model<2>, mut cracks: Cracks<2>| {
            let x = model.particles.position[c];
            insert(
                model,
                &mut cracks,
                c,
                x,
                vertical,
                3e-9,
                CrackKind::Nucleation,
                250e6,
                80.0,
                traction,
            );
            cracks
        };
        let crossed = cross(&model, cracks.clone());
        assert!((0..n).any(|j| crossed.of_particle_list(j).count() == 2));
        model.fracture.as_mut().expect("fracture").enrichments = 1;
        let full = cross(&model, cracks);
        assert!((0..n).all(|j| full.of_particle_list(j).count() <= 1));
    }

    /// Where the chords leave the body the cohesive points stop at its
    /// boundary (found to round-off), and the piece at the boundary
    /// reaches a spacing beyond it (to cut links along it); elsewhere a
    /// piece's reach is the piece.
    #[test]
    fn cohesive_points_stop_at_the_boundary_and_reach_beyond_it() {
        use super::{
            insert,
            test_plate::{nearest, origin, plate},
        };
        let model = plate();
        let o = origin(&model);
        let a = nearest(&model, o + Vector2::new(1.0e-3, 0.2e-3), |_| true);
        let xa = model.particles.position[a];
        let mut cracks = Cracks::<2>::new(model.particles.len());
        insert(
            &model,
            &mut cracks,
            a,
            xa,
            Vector2::new(1.0, 0.0),
            0.0,
            CrackKind::Nucleation,
            300e6,
            100.0,
            Vector2::zeros(),
        );
        // Chords from y = -0.3 mm (below the plate) to 0.7 mm: the points
        // cover 0 to 0.7 mm, in pieces of at most a spacing.
        let p = &cracks.points;
        assert!(p.len() % 2 == 0 && p.len() >= 14, "{}", p.len());
        assert!(p.iter().all(|q| q.weight <= 0.5e-4 * (1.0 + 1e-9)));
        let y = |v: Vector2<f64>| v.y - o.y;
        assert!(y(p[0].piece[0]).abs() < 1e-12, "{}", y(p[0].piece[0]));
        assert!((y(p[p.len() - 1].piece[1]) - 0.7e-3).abs() < 1e-12);
        let total: f64 = p.iter().map(|q| q.weight).sum();
        assert!((total - 0.7e-3).abs() < 1e-12, "{total}");
        assert!((y(p[0].reach[0]) + 1e-4).abs() < 1e-12, "a spacing below the edge");
        assert_eq!(p[0].reach[1], p[0].piece[1]);
        assert!(p[1..].iter().all(|q| q.reach == q.piece));
        // The same at the top edge (y = 1 mm), the other end of a chord
        // from 0.3 to 1.3 mm.
        let b = nearest(&model, o + Vector2::new(1.5e-3, 0.8e-3), |_| true);
        let xb = model.particles.position[b];
        let n = cracks.points.len();
        insert(
            &model,
            &mut cracks,
            b,
            xb,
            Vector2::new(1.0, 0.0),
            0.0,
            CrackKind::Nucleation,
            300e6,
            100.0,
            Vector2::zeros(),
        );
        let p = &cracks.points[n..];
        let last = p.len() - 1;
        assert!(p.len() % 2 == 0 && p.len() >= 14, "{}", p.len());
        assert!((y(p[0].piece[0]) - 0.3e-3).abs() < 1e-12 && (y(p[last].piece[1]) - 1e-3).abs() < 1e-12);
        let total: f64 = p.iter().map(|q| q.weight).sum();
        assert!((total - 0.7e-3).abs() < 1e-12, "{total}");
        assert!((y(p[last].reach[1]) - 1.1e-3).abs() < 1e-12, "a spacing above the edge");
        assert_eq!(p[last].reach[0], p[last].piece[0]);
        assert!(p[..last].iter().all(|q| q.reach == q.piece));
    }

    /// A continuation towards the first crack's start (the -tangent side)
    /// keeps only the part of its chord beyond the first's extent: crack
    /// A at x = 1.4 mm spans 0.9-1.9 mm, B at 1.0 mm spans 0.5-1.5 mm and
    /// gets points on 0.5-0.9 mm only.
    #[test]
    fn a_continuation_behind_a_crack_keeps_what_it_does_not_cover() {
        use super::test_plate::{crack_at, nearest, origin, plate};
        let model = plate();
        let o = origin(&model);
        let at = |x: f64| nearest(&model, o + Vector2::new(x, 0.5e-3), |_| true);
        let (a, b) = (at(1.4e-3), at(1.0e-3));
        let pos = &model.particles.position;
        let n = Vector2::new(0.0, 1.0);
        let mut cracks = Cracks::<2>::new(model.particles.len());
        crack_at(&model, &mut cracks, a, pos[a], n, CrackKind::Nucleation);
        let first = cracks.points.len();
        crack_at(&model, &mut cracks, b, pos[b], n, CrackKind::Propagation);
        let new = &cracks.points[first..];
        let weight: f64 = new.iter().map(|p| p.weight).sum();
        assert!((weight - 0.4e-3).abs() < 1e-15, "{weight}");
        let x = |p: &super::CohesivePoint<2>| p.position.x - o.x;
        assert!(
            new.iter().all(|p| x(p) > 0.5e-3 && x(p) < 0.9e-3),
            "{:?}",
            new.iter().map(x).collect::<Vec<_>>()
        );
    }

    /// A covering crack is found however far its particle lies from the
    /// new crack, within the bound: crack A of the particle at x = 0.4 mm
    /// with its point at 1.0 mm (three supports on, as a tip's
    /// continuation may be) spans 0.2-1.5 mm; B at 1.9 mm, 1.5 mm from A's
    /// particle, spans 1.4-2.0 mm (the body's edge) and keeps 1.5-2.0 mm.
    #[test]
    fn a_covering_crack_is_found_three_supports_from_its_particle() {
        use super::test_plate::{crack_at, nearest, origin, plate};
        let model = plate();
        let o = origin(&model);
        let at = |x: f64| nearest(&model, o + Vector2::new(x, 0.5e-3), |_| true);
        let (a, b) = (at(0.4e-3), at(1.9e-3));
        let pos = &model.particles.position;
        let n = Vector2::new(0.0, 1.0);
        let mut cracks = Cracks::<2>::new(model.particles.len());
        let xa = pos[a] + Vector2::new(0.6e-3, 0.0);
        crack_at(&model, &mut cracks, a, xa, n, CrackKind::Propagation);
        let first = cracks.points.len();
        let x = |p: &super::CohesivePoint<2>| p.position.x - o.x;
        let span = |p: &[super::CohesivePoint<2>]| p.iter().map(|p| p.weight).sum::<f64>();
        assert!(
            (span(&cracks.points) - 1.3e-3).abs() < 1e-15,
            "{}",
            span(&cracks.points)
        );
        assert!(cracks.can_crack(b));
        crack_at(&model, &mut cracks, b, pos[b], n, CrackKind::Propagation);
        let new = &cracks.points[first..];
        assert!((span(new) - 0.5e-3).abs() < 1e-15, "{}", span(new));
        assert!(new.iter().all(|p| x(p) > 1.5e-3 && x(p) < 2.0e-3));
    }

    /// A plane point lifted to 3D lies in the plane z = 0.
    #[test]
    fn lift_puts_a_plane_point_at_z_zero() {
        use super::lift;
        use nalgebra::Vector3;
        assert_eq!(lift::<3>(Vector2::new(1.0, 2.0)), Vector3::new(1.0, 2.0, 0.0));
        assert_eq!(lift::<2>(Vector2::new(1.0, 2.0)), Vector2::new(1.0, 2.0));
    }

    #[test]
    fn uncovered_parts_of_a_segment() {
        assert_eq!(uncovered(-1.0, 1.0, vec![]), vec![(-1.0, 1.0)]);
        assert_eq!(uncovered(-1.0, 1.0, vec![(-3.0, 0.0)]), vec![(0.0, 1.0)]);
        assert_eq!(
            uncovered(-1.0, 1.0, vec![(-0.5, 0.0), (0.5, 2.0)]),
            vec![(-1.0, -0.5), (0.0, 0.5)]
        );
        assert!(uncovered(-1.0, 1.0, vec![(-2.0, 2.0)]).is_empty());
    }

    /// A crack whose line lies between two rows: its extent is the union
    /// of its enriched particles' chords, `s +- sqrt(h^2 - d^2)`, so it
    /// reaches `0.3 + sqrt(0.2^2 - 0.05^2)` mm either side (the rows 0.05
    /// mm off the line hold the farthest chords), not a whole support
    /// beyond the last particle.
    #[test]
    fn a_crack_between_rows_spans_its_supports_chords() {
        use super::test_plate::{crack_at, nearest, origin, plate};
        let model = plate();
        let o = origin(&model);
        let a = nearest(&model, o + Vector2::new(1.0e-3, 0.5e-3), |_| true);
        let x = model.particles.position[a] + Vector2::new(0.0, 0.05e-3);
        let h = model.particles.support[0];
        let mut cracks = Cracks::<2>::new(model.particles.len());
        crack_at(&model, &mut cracks, a, x, Vector2::new(0.0, 1.0), CrackKind::Nucleation);
        let half = 0.3e-3 + (h * h - 0.05e-3 * 0.05e-3).sqrt();
        let ext = cracks.list[0].extent;
        assert!(
            (ext[0] + half).abs() < 1e-12 && (ext[1] - half).abs() < 1e-12,
            "{ext:?}, expected +-{half}"
        );
        let weight: f64 = cracks.points.iter().map(|p| p.weight).sum();
        assert!((weight - 2.0 * half).abs() < 1e-15, "{weight}");
    }

    /// Two parallel cracks two spacings apart are different lines (the
    /// collinearity tolerance is half a spacing): the row between them,
    /// cut by both, holds both enrichments, and the second crack keeps all
    /// its cohesive points (the first covers none of its chord).
    #[test]
    fn a_parallel_crack_two_spacings_away_is_another_line() {
        use super::test_plate::{crack_at, nearest, origin, plate};
        let mut model = plate();
        model.fracture.as_mut().expect("fracture").enrichments = 3;
        let o = origin(&model);
        let at = |y: f64| nearest(&model, o + Vector2::new(1.0e-3, y), |_| true);
        let (a, b, mid) = (at(0.4e-3), at(0.6e-3), at(0.5e-3));
        let pos = &model.particles.position;
        let n = Vector2::new(0.0, 1.0);
        let mut cracks = Cracks::<2>::new(model.particles.len());
        crack_at(&model, &mut cracks, a, pos[a], n, CrackKind::Nucleation);
        let first = cracks.points.len();
        assert!(cracks.can_crack(b), "a support away: only touched by the first");
        crack_at(&model, &mut cracks, b, pos[b], n, CrackKind::Nucleation);
        assert_eq!(cracks.of_particle_list(mid).count(), 2);
        assert_eq!(cracks.points.len(), 2 * first);
    }
}
