//! Crack initiation and the cracking rules (MODEL.md 4.2, 4.4).

use super::rules::Criterion;
use super::{lift, tangent_of, CrackKind, Cracks, NONE};
use crate::dim::{Dim, Dimension, Family};
use crate::material::damage::Tangent;
use crate::model::Model;
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Kernel-weighted non-local average of a point field at particle `i`
/// (MODEL.md eq. 14).
pub fn nonlocal<const D: usize>(model: &Model<D>, field: &[SMatrix<f64, D, D>], i: usize) -> SMatrix<f64, D, D>
where
    Dim: Dimension<D>,
{
    nonlocal_of(model, |q| field[q], i)
}

/// [`nonlocal`] of a point field given by its value at each point.
#[inline]
pub fn nonlocal_of<const D: usize, F: Fn(usize) -> SMatrix<f64, D, D>>(
    model: &Model<D>,
    field: F,
    i: usize,
) -> SMatrix<f64, D, D>
where
    Dim: Dimension<D>,
{
    let t = &model.quadrature.by_particle;
    let w = &model.quadrature.kernel_by_particle;
    let mut acc = SMatrix::<f64, D, D>::zeros();
    let mut wsum = 0.0;
    for k in t.range(i) {
        acc += field(t.index[k] as usize) * w[k];
        wsum += w[k];
    }
    acc / wsum
}

/// Largest eigenvalue of a symmetric tensor and its unit eigenvector.
pub fn principal<const D: usize>(s: &SMatrix<f64, D, D>) -> (f64, SVector<f64, D>) {
    let (vals, vecs) = crate::material::symmetric_eigen(s);
    let k = vals.imax();
    (vals[k], vecs.column(k).into_owned())
}

/// A normal with its largest component positive, so that collinear cracks
/// found independently agree on their sides.
pub fn canonical<const D: usize>(n: SVector<f64, D>) -> SVector<f64, D> {
    let k = n.iamax();
    if n[k] < 0.0 {
        -n
    } else {
        n
    }
}

/// A particle whose criterion is met.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate<const D: usize> {
    /// The particle.
    pub particle: usize,
    /// Crack normal.
    pub normal: SVector<f64, D>,
    /// Traction on the crack plane (Pa), for the cohesive law's start.
    pub traction: SVector<f64, D>,
    /// Under the crack-tip rule, the point its line passes through, whose
    /// segment then starts at the tip it grows from.
    pub from_tip: Option<SVector<f64, D>>,
    /// Under tip branching, a particle ahead of a tip that runs at the
    /// branching speed: the tip, and whether the particle's normal stress
    /// across the ray reaches its strength (a candidate below it may only
    /// be one of the two branches).
    pub fast_tip: Option<(Tip<D>, bool)>,
}

impl<const D: usize> Candidate<D> {
    /// Doubles per candidate in [`Candidate::write_flat`].
    pub const FLAT: usize = 4 + 5 * D;

    /// The candidate as `FLAT` doubles (for an exchange between ranks;
    /// [`Candidate::read_flat`] gives it back bit for bit).
    pub fn write_flat(&self, out: &mut Vec<f64>) {
        out.push(self.particle as f64);
        out.extend_from_slice(self.normal.as_slice());
        out.extend_from_slice(self.traction.as_slice());
        out.push(f64::from(u8::from(self.from_tip.is_some())));
        out.extend_from_slice(self.from_tip.unwrap_or_else(SVector::zeros).as_slice());
        out.push(f64::from(u8::from(self.fast_tip.is_some())));
        let ((end, dir), meets) = self.fast_tip.unwrap_or(((SVector::zeros(), SVector::zeros()), false));
        out.extend_from_slice(end.as_slice());
        out.extend_from_slice(dir.as_slice());
        out.push(f64::from(u8::from(meets)));
    }

    /// A candidate from `FLAT` doubles written by [`Candidate::write_flat`].
    pub fn read_flat(x: &[f64]) -> Self {
        let v = |k: usize| SVector::<f64, D>::from_column_slice(&x[k..k + D]);
        let (n, t, f, g) = (1, 1 + D, 1 + 2 * D, 2 + 3 * D);
        Candidate {
            particle: x[0] as usize,
            normal: v(n),
            traction: v(t),
            from_tip: (x[f] != 0.0).then(|| v(f + 1)),
            fast_tip: (x[g] != 0.0).then(|| ((v(g + 1), v(g + 1 + D)), x[g + 1 + 2 * D] != 0.0)),
        }
    }
}

/// The reach of a crack tip, in support radii of the particle that may
/// continue it: beyond one radius, since every particle closer to a
/// segment is cut by it and holds its enrichment.
pub const TIP_REACH: f64 = 2.0;

/// A crack tip: where it is, and the unit direction it would grow in.
pub type Tip<const D: usize> = (SVector<f64, D>, SVector<f64, D>);

/// Where the particles stand to the cracks, for the crack-tip rule
/// ([`super::rules::Propagation::Tip`]); derived from the cracks, rebuilt with them.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tips<const D: usize> {
    /// Per particle: the nearest free crack tip within [`TIP_REACH`]
    /// support radii that it lies ahead of (tip, outward direction).
    pub ahead: Vec<Option<Tip<D>>>,
    /// Per particle: it lies beside a crack or notch (its foot on the
    /// segment falls inside it, closer than [`TIP_REACH`] support radii).
    pub beside: Vec<bool>,
    /// Per particle ahead of a tip: that tip's speed (m/s) over its last
    /// [`SPEED_LINKS`] continuations, where it has that many since the
    /// notch, its nucleation or its last branch (else `None`).
    pub speed: Vec<Option<f64>>,
}

/// Continuations over which a tip's speed is measured.
pub const SPEED_LINKS: usize = 3;

impl<const D: usize> Tips<D> {
    /// The tips and flanks of the primary cracks and the notches. An end
    /// of a segment is free (a tip) if it lies in the body and no other
    /// segment passes within half a spacing of it: a crack continued from
    /// a tip no longer grows there, nor one that has reached the boundary.
    pub fn new(model: &Model<D>, cracks: &Cracks<D>) -> Self
    where
        Dim: Dimension<D>,
    {
        let n = model.particles.len();
        let h_max = model.particles.max_support();
        let tol = 0.5 * model.spacing;
        let of_crack = |k: usize| segment_of(model, &cracks.list[k]);
        let notches: Vec<Segment<D>> = model
            .notches
            .iter()
            .filter_map(|notch| {
                let (a, b) = (lift::<D>(notch.from), lift::<D>(notch.to));
                let len = (b - a).norm();
                (len > 0.0).then(|| (0.5 * (a + b), (b - a) / len, 0.5 * len))
            })
            .collect();
        let p2 = |x: &SVector<f64, D>| crate::geometry::P2::new(x[0], x[1]);
        let distance = |x: &SVector<f64, D>, s: &Segment<D>| {
            let [plus, minus] = ends_of(s);
            crate::geometry::shape::segment_distance(&p2(x), &p2(&minus), &p2(&plus))
        };
        // Segments in order: the notches (Err), then the primary cracks (Ok).
        let segments: Vec<(Result<usize, usize>, Segment<D>)> = notches
            .iter()
            .enumerate()
            .map(|(k, s)| (Err(k), *s))
            .chain((0..cracks.list.len()).filter_map(|k| of_crack(k).map(|s| (Ok(k), s))))
            .collect();
        // The primary cracks with an end within `tol` of `x`, but `not`.
        let mut close2 = Vec::new();
        let mut ending_at = |x: &SVector<f64, D>, not: usize| -> Vec<usize> {
            model.cells.query(x, 2.0 * h_max + tol, &mut close2);
            let mut found: Vec<usize> = close2
                .iter()
                .filter_map(|&j| {
                    let own = cracks.own[j as usize];
                    (own != NONE && own as usize != not).then_some(own as usize)
                })
                .filter(|&k| of_crack(k).is_some_and(|s| ends_of(&s).iter().any(|e| (e - x).norm() < tol)))
                .collect();
            found.sort_unstable();
            found.dedup();
            found
        };
        // The speed of the tip at `end` of crack `k`: back along the cracks
        // it continued, each ending where the next starts, stopping at a
        // branch point (two younger cracks from one end) or a crack that
        // continued none.
        let mut speed_of = |k: usize, end: SVector<f64, D>| -> Option<f64> {
            let mut chain = vec![k];
            let mut at = end;
            while chain.len() <= SPEED_LINKS {
                let cur = *chain.last().expect("a crack");
                let s = of_crack(cur).expect("a primary crack");
                let start = ends_of(&s).into_iter().find(|e| (e - at).norm() >= tol)?;
                let t = cracks.list[cur].time;
                let from = ending_at(&start, cur);
                let parent = from
                    .iter()
                    .copied()
                    .filter(|&p| cracks.list[p].time < t)
                    .max_by(|&a, &b| cracks.list[a].time.total_cmp(&cracks.list[b].time).then(a.cmp(&b)))?;
                let siblings = from
                    .iter()
                    .filter(|&&p| p != parent && cracks.list[p].time > cracks.list[parent].time)
                    .count();
                chain.push(parent);
                if siblings > 0 && chain.len() <= SPEED_LINKS {
                    return None;
                }
                at = start;
            }
            let length: f64 = chain[..SPEED_LINKS]
                .iter()
                .map(|&c| 2.0 * model.particles.support[cracks.list[c].particle as usize])
                .sum();
            let dt = cracks.list[chain[0]].time - cracks.list[chain[SPEED_LINKS]].time;
            (dt > 0.0).then(|| length / dt)
        };
        let branching = model.fracture.as_ref().is_some_and(|f| f.branching.is_some());
        let mut speed: Vec<Option<f64>> = vec![None; n];
        let mut ahead: Vec<Option<Tip<D>>> = vec![None; n];
        let mut nearest = vec![f64::INFINITY; n];
        let mut beside = vec![false; n];
        let (mut near, mut close) = (Vec::new(), Vec::new());
        for &(id, seg) in &segments {
            let (c, t, half) = seg;
            for (end, dir) in [(c + t * half, t), (c - t * half, -t)] {
                // Another segment through this end: a notch, or the crack
                // of a particle within reach (a crack's centre lies within
                // a support radius of its particle).
                let on_notch = notches
                    .iter()
                    .enumerate()
                    .any(|(k, s)| id != Err(k) && distance(&end, s) < tol);
                model.cells.query(&end, 2.0 * h_max + tol, &mut close);
                let on_crack = close.iter().any(|&j| {
                    let own = cracks.own[j as usize];
                    own != NONE
                        && id != Ok(own as usize)
                        && of_crack(own as usize).is_some_and(|s| distance(&end, &s) < tol)
                });
                // An end outside the body: the crack has reached the boundary.
                let inside = Dim::contains(&model.shape, &end, 0.0);
                if on_notch || on_crack || !inside {
                    continue;
                }
                let v = match id {
                    Ok(k) if branching => speed_of(k, end),
                    _ => None,
                };
                model.cells.query(&end, TIP_REACH * h_max, &mut near);
                for &i in &near {
                    let i = i as usize;
                    let r = model.particles.position[i] - end;
                    let d = r.norm();
                    if d <= TIP_REACH * model.particles.support[i] && r.dot(&dir) > 0.0 && d < nearest[i] {
                        ahead[i] = Some((end, dir));
                        speed[i] = v;
                        nearest[i] = d;
                    }
                }
            }
            model.cells.query(&c, half + TIP_REACH * h_max, &mut near);
            for &i in &near {
                let i = i as usize;
                let r = model.particles.position[i] - c;
                let along = r.dot(&t);
                if along.abs() < half && (r - t * along).norm() < TIP_REACH * model.particles.support[i] {
                    beside[i] = true;
                }
            }
        }
        Tips { ahead, beside, speed }
    }
}

/// A crack segment: centre, unit tangent, half length.
type Segment<const D: usize> = (SVector<f64, D>, SVector<f64, D>, f64);

/// The segment of a primary crack: along its line, a support radius of
/// its particle either side of its point; `None` for a notch's or a cut
/// particle's enrichment.
fn segment_of<const D: usize>(model: &Model<D>, c: &super::Crack<D>) -> Option<Segment<D>>
where
    Dim: Dimension<D>,
{
    matches!(c.kind, CrackKind::Nucleation | CrackKind::Propagation).then(|| {
        (
            c.point,
            tangent_of(&c.normal),
            model.particles.support[c.particle as usize],
        )
    })
}

/// The two ends of a segment.
fn ends_of<const D: usize>(s: &Segment<D>) -> [SVector<f64, D>; 2] {
    [s.0 + s.1 * s.2, s.0 - s.1 * s.2]
}

/// How far above zero, in units of the squared tangent scale, the
/// closed-form minimum of `det Q(n)` must lie for the scan to be skipped
/// (round-off of either is below 1e-12 of it).
const STABLE_MARGIN: f64 = 1e-6;

/// Angles scanned for the minimum of `det Q(n)` (then refined).
const SCAN: usize = 90;

/// Two tensors of dimension `D` (the strain and the effective strain's
/// gradient), for [`Dimension::two`].
struct Tensors;

impl Family for Tensors {
    type Of<'a, const D: usize>
        = [SMatrix<f64, D, D>; 2]
    where
        Dim: Dimension<D>;
}

/// A vector of dimension `D`, for [`Dimension::of_two`].
struct Vector;

impl Family for Vector {
    type Of<'a, const D: usize>
        = SVector<f64, D>
    where
        Dim: Dimension<D>;
}

/// The least stable normal of the loading tangent `tangent` at strain `e`
/// where the plane's stability is lost (`min_n det Q(n) <= 0`), else
/// `None`. The closed form's minimum first: clearly positive, no normal
/// of the scan can reach zero (the scan samples what the closed form
/// minimises exactly), so the verdict is the scan's without it.
fn unstable_normal(tangent: &Tangent<2>, e: &SMatrix<f64, 2, 2>) -> Option<SVector<f64, 2>> {
    let (least, _) = tangent.least_stable(e);
    if least > STABLE_MARGIN * (tangent.diagonal + tangent.along).powi(2) {
        return None;
    }
    let (d, n) = min_det(|n| super::super::solver::step::determinant(&tangent.acoustic(n)));
    (d <= 0.0).then_some(n)
}

/// `min_n det Q(n)` over unit normals in 2D and its minimiser.
fn min_det<F: Fn(&SVector<f64, 2>) -> f64>(det: F) -> (f64, SVector<f64, 2>) {
    let at = |th: f64| SVector::<f64, 2>::new(th.cos(), th.sin());
    let pi = std::f64::consts::PI;
    let (mut best, mut th_best) = (f64::INFINITY, 0.0);
    for k in 0..SCAN {
        let th = pi * k as f64 / SCAN as f64;
        let v = det(&at(th));
        if v < best {
            best = v;
            th_best = th;
        }
    }
    // Golden-section refinement on the bracketing interval.
    let (mut a, mut b) = (th_best - pi / SCAN as f64, th_best + pi / SCAN as f64);
    let g = 0.618_033_988_749_894_8;
    for _ in 0..30 {
        let (c, d) = (b - g * (b - a), a + g * (b - a));
        if det(&at(c)) < det(&at(d)) {
            b = d;
        } else {
            a = c;
        }
    }
    let th = 0.5 * (a + b);
    let v = det(&at(th));
    if v < best {
        (v, at(th))
    } else {
        (best, at(th_best))
    }
}

/// Particles whose criterion is met, in particle order. Rankine: the
/// non-local maximum principal stress reaches the particle's strength.
/// Stability: `min_n det Q(n) <= 0` for the acoustic tensor of the damage
/// tangent at the non-local strain (advancing each particle's history).
/// With `tips` (the crack-tip rule), a particle ahead of a free tip meets
/// it when the non-local normal stress across the ray from the tip through
/// it reaches its strength (its crack lies along the ray, from the tip),
/// and a particle beside a crack does not crack. `cauchy` gives the Cauchy
/// stress at a point (stored, or computed when asked: the stability
/// criterion needs it only where it is met).
#[allow(clippy::too_many_arguments)]
pub fn candidates<const D: usize, C: Fn(usize) -> SMatrix<f64, D, D> + Sync>(
    model: &Model<D>,
    criterion: Criterion,
    strength: &[f64],
    cauchy: C,
    strain: &[SMatrix<f64, D, D>],
    kappa: &mut [f64],
    cracks: &Cracks<D>,
    tips: Option<&Tips<D>>,
    particles: std::ops::Range<usize>,
) -> Vec<Candidate<D>>
where
    Dim: Dimension<D>,
{
    let fracture = model
        .fracture
        .as_ref()
        .expect("a crack criterion needs a fracture model");
    let mazars = match fracture.damage {
        crate::material::damage::Damage::Mazars { a, b, eps0, .. } => {
            Some(crate::material::damage::Mazars { a, b, eps0 })
        }
        crate::material::damage::Damage::None => None,
    };
    let first = particles.start;
    kappa[particles]
        .par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .filter_map(|(j, k)| {
            let i = first + j;
            if !cracks.can_crack(i) {
                return None;
            }
            let stress = || nonlocal_of(model, &cauchy, i);
            let found = |sigma: SMatrix<f64, D, D>, normal: SVector<f64, D>, from_tip| Candidate {
                particle: i,
                normal,
                traction: sigma * normal,
                from_tip,
                fast_tip: None,
            };
            if let Some(tips) = tips {
                if let Some((end, dir)) = tips.ahead[i] {
                    let sigma = stress();
                    let ray = (model.particles.position[i] - end).normalize();
                    let n = canonical(tangent_of(&ray));
                    let h = model.particles.support[i];
                    let meets = n.dot(&(sigma * n)) >= strength[i];
                    let fast = fracture.branching.zip(tips.speed[i]).is_some_and(|(b, v)| v >= b.speed);
                    return if fast {
                        Some(Candidate {
                            fast_tip: Some(((end, dir), meets)),
                            ..found(sigma, n, Some(end + ray * h))
                        })
                    } else {
                        meets.then(|| found(sigma, n, Some(end + ray * h)))
                    };
                }
                if tips.beside[i] {
                    return None;
                }
            }
            match criterion {
                Criterion::Rankine => {
                    let sigma = stress();
                    let (s1, n) = principal(&sigma);
                    (s1 >= strength[i]).then(|| found(sigma, canonical(n), None))
                }
                Criterion::Stability => {
                    let m = crate::material::damage::Mazars {
                        eps0: fracture.eps0[i],
                        ..mazars?
                    };
                    let e = nonlocal(model, strain, i);
                    let hist = *k;
                    let eff = m.effective(&e);
                    *k = hist.max(eff.0);
                    // Undamaged (below the threshold) the tangent is elastic:
                    // stable; unloading it is the secant: stable.
                    if hist.max(eff.0) <= m.eps0 {
                        return None;
                    }
                    // The scan is over the plane's normals: 2D (a 3D
                    // model has no fracture: the case reader refuses it).
                    let [e2, deff2] = Dim::two::<Tensors>([e, eff.1])?;
                    let tangent = m.tangent(&model.material, &e2, (eff.0, deff2), hist);
                    tangent.loading?;
                    let n2 = unstable_normal(&tangent, &e2)?;
                    Some(found(stress(), canonical(Dim::of_two::<Vector>(n2)?), None))
                }
            }
        })
        .collect()
}

/// Where tips split under tip branching, in order of time: the tip and
/// the time of each pair of continuations that start at the same tip in
/// the same step (derived from the cracks, so a resumed run reports the
/// same). Empty without branching.
pub fn branch_points<const D: usize>(model: &Model<D>, cracks: &Cracks<D>) -> Vec<(SVector<f64, D>, f64)>
where
    Dim: Dimension<D>,
{
    if model.fracture.as_ref().is_none_or(|f| f.branching.is_none()) {
        return Vec::new();
    }
    let tol = 0.5 * model.spacing;
    let ends = |c: &super::Crack<D>| ends_of(&segment_of(model, c).expect("a primary crack"));
    let grown: Vec<&super::Crack<D>> = cracks
        .list
        .iter()
        .filter(|c| c.kind == CrackKind::Propagation)
        .collect();
    let mut out: Vec<(SVector<f64, D>, f64)> = Vec::new();
    for (a, ca) in grown.iter().enumerate() {
        for cb in &grown[a + 1..] {
            if cb.time != ca.time {
                continue;
            }
            for ea in ends(ca) {
                let shared = ends(cb).iter().any(|eb| (eb - ea).norm() < tol);
                if shared && !out.iter().any(|(p, t)| *t == ca.time && (p - ea).norm() < tol) {
                    out.push((ea, ca.time));
                }
            }
        }
    }
    out.sort_by(|x, y| {
        x.1.total_cmp(&y.1)
            .then(x.0[0].total_cmp(&y.0[0]))
            .then(x.0[1].total_cmp(&y.0[1]))
    });
    out
}

/// Whether a particle accepted before lies within `c`'s support.
fn crowded<const D: usize>(model: &Model<D>, accepted: &[Accepted<D>], c: &Candidate<D>) -> bool
where
    Dim: Dimension<D>,
{
    let x = model.particles.position[c.particle];
    let h = model.particles.support[c.particle];
    accepted
        .iter()
        .any(|a| (model.particles.position[a.0.particle] - x).norm() < h)
}

/// The two branches of a fast tip: among its candidates (those ahead of
/// it, whatever their stress), one on each side at `min_angle` to
/// `max_angle` from its direction with a tensile normal stress, a support
/// radius apart, neither particle cut by the other's segment (from the
/// tip along its ray, two support radii long: it could not crack then),
/// and not crowded by a particle accepted before: the pair whose lower
/// normal stress over strength is highest (the first found on a tie, in
/// the candidates' order). `None` when there is no such pair.
fn branch_pair<const D: usize>(
    model: &Model<D>,
    candidates: &[Candidate<D>],
    (end, dir): Tip<D>,
    b: &crate::model::Branching,
    accepted: &[Accepted<D>],
) -> Option<(Candidate<D>, Candidate<D>)>
where
    Dim: Dimension<D>,
{
    let strength = &model.fracture.as_ref().expect("a fracture model").strength;
    let (pos, support) = (&model.particles.position, &model.particles.support);
    let ratio = |c: &Candidate<D>| c.traction.dot(&c.normal) / strength[c.particle];
    let side = |sign: f64| -> Vec<&Candidate<D>> {
        candidates
            .iter()
            .filter(|c| c.fast_tip.is_some_and(|((e, _), _)| e == end))
            .filter(|c| {
                let r = pos[c.particle] - end;
                let cross = dir[0] * r[1] - dir[1] * r[0];
                let angle = cross.abs().atan2(r.dot(&dir));
                cross * sign > 0.0 && angle >= b.min_angle && angle <= b.max_angle && ratio(c) > 0.0
            })
            .filter(|c| !crowded(model, accepted, c))
            .collect()
    };
    // Distance from x to c's segment.
    let off_segment = |c: &Candidate<D>, x: &SVector<f64, D>| {
        let ray = (pos[c.particle] - end).normalize();
        let along = (x - end).dot(&ray).clamp(0.0, 2.0 * support[c.particle]);
        (x - end - ray * along).norm()
    };
    let fits = |u: &Candidate<D>, d: &Candidate<D>| {
        let (pu, pd) = (pos[u.particle], pos[d.particle]);
        let (hu, hd) = (support[u.particle], support[d.particle]);
        (pu - pd).norm() >= hu.max(hd) && off_segment(u, &pd) >= hd && off_segment(d, &pu) >= hu
    };
    let (ups, downs) = (side(1.0), side(-1.0));
    let mut pair: Option<(&Candidate<D>, &Candidate<D>)> = None;
    let score = |u: &Candidate<D>, d: &Candidate<D>| ratio(u).min(ratio(d));
    for &u in &ups {
        for &d in &downs {
            if fits(u, d) && pair.is_none_or(|(pu, pd)| score(u, d) > score(pu, pd)) {
                pair = Some((u, d));
            }
        }
    }
    pair.map(|(u, d)| (*u, *d))
}

/// A candidate accepted by the rules: the candidate, its kind, and the
/// point its crack line passes through.
pub type Accepted<const D: usize> = (Candidate<D>, CrackKind, SVector<f64, D>);

/// Applies the cracking rules to the candidates, in order, and returns the
/// accepted ones with their kind and line. A candidate is refused when it
/// lies on the line of a cracked neighbour with a near-parallel normal
/// (closer than half a spacing): that crack already crosses its support.
/// A candidate within a support radius of such a line continues that crack
/// on its line (the nearest one), so that a crack grows as one straight
/// line instead of a staggered set of parallel pieces. It propagates a
/// crack when a cracked particle is within its support, else nucleates,
/// unless it lies in an obscuration zone at time `t` (MODEL.md 5).
///
/// Under the crack-tip rule ([`super::rules::Propagation::Tip`]) the candidates from a
/// tip go first, the most overstressed first, and propagate their tip
/// unless a particle accepted before them in this step lies within their
/// support; the others nucleate (no snapping, no propagation by
/// neighbourhood).
pub fn apply_rules<const D: usize>(
    model: &Model<D>,
    cracks: &Cracks<D>,
    mut candidates: Vec<Candidate<D>>,
    t: f64,
) -> Vec<Accepted<D>>
where
    Dim: Dimension<D>,
{
    let zones = model.fracture.as_ref().and_then(|f| f.obscuration);
    let tip_rule = model.fracture.as_ref().is_some_and(|f| f.grows_from_tips());
    if tip_rule {
        let strength = &model.fracture.as_ref().expect("a fracture model").strength;
        let excess = |c: &Candidate<D>| {
            c.from_tip
                .map_or(f64::NEG_INFINITY, |_| c.traction.dot(&c.normal) / strength[c.particle])
        };
        candidates.sort_by(|a, b| excess(b).total_cmp(&excess(a)).then(a.particle.cmp(&b.particle)));
    }
    let branching = model.fracture.as_ref().and_then(|f| f.branching);
    let mut centres = None;
    let mut accepted: Vec<Accepted<D>> = Vec::new();
    // The first accepted entry of each particle, for the entries indexed
    // so far (a lookup per neighbour, not a scan of what was accepted).
    let mut first_accepted: std::collections::HashMap<usize, usize> = std::collections::HashMap::new();
    let mut indexed = 0;
    let mut near = Vec::new();
    let tol = 0.5 * model.spacing;
    // Fast tips already split or continued in this step.
    let mut done: Vec<SVector<f64, D>> = Vec::new();
    for cand in candidates.iter() {
        let (i, n) = (cand.particle, cand.normal);
        let x = model.particles.position[i];
        let h = model.particles.support[i];
        if let Some(point) = cand.from_tip {
            if let Some(((end, dir), meets)) = cand.fast_tip {
                if !meets || done.contains(&end) {
                    continue;
                }
                done.push(end);
                let b = branching.expect("a fast tip needs branching");
                match branch_pair(model, &candidates, (end, dir), &b, &accepted) {
                    Some((up, down)) => {
                        for c in [up, down] {
                            accepted.push((c, CrackKind::Propagation, c.from_tip.expect("from a tip")));
                        }
                    }
                    None => {
                        if !crowded(model, &accepted, cand) {
                            accepted.push((*cand, CrackKind::Propagation, point));
                        }
                    }
                }
                continue;
            }
            if !crowded(model, &accepted, cand) {
                accepted.push((*cand, CrackKind::Propagation, point));
            }
            continue;
        }
        let cand = *cand;
        for (k, a) in accepted.iter().enumerate().skip(indexed) {
            first_accepted.entry(a.0.particle).or_insert(k);
        }
        indexed = accepted.len();
        model.cells.query(&x, h, &mut near);
        let mut neighbour_cracked = false;
        let mut covered = false;
        // The nearest near-parallel line within the support: (distance, point, normal).
        let mut snap: Option<(f64, SVector<f64, D>, SVector<f64, D>)> = None;
        for &j in &near {
            let j = j as usize;
            if j == i || (model.particles.position[j] - x).norm() >= h {
                continue;
            }
            let c = cracks.of_particle[j];
            let new_here = first_accepted.get(&j).map(|&k| &accepted[k]);
            let line = if c != NONE {
                let k = &cracks.list[c as usize];
                Some((k.point, k.normal))
            } else {
                new_here.map(|a| (a.2, a.0.normal))
            };
            if let Some((p, m)) = line {
                neighbour_cracked = true;
                if m.dot(&n).abs() > super::PARALLEL_COS {
                    let d = (x - p).dot(&m).abs();
                    if d < tol {
                        covered = true;
                        break;
                    }
                    if d < h && snap.is_none_or(|s| d < s.0) {
                        snap = Some((d, p, m));
                    }
                }
            }
        }
        if covered {
            continue;
        }
        let kind = if neighbour_cracked && !tip_rule {
            CrackKind::Propagation
        } else {
            CrackKind::Nucleation
        };
        if kind == CrackKind::Nucleation {
            if let Some(z) = &zones {
                let c = centres.get_or_insert_with(|| cracks.zone_centres());
                if z.covers(c, &x, t) {
                    continue;
                }
            }
        }
        match snap.filter(|_| !tip_rule) {
            Some((_, p, m)) => {
                let point = x - m * (x - p).dot(&m);
                accepted.push((Candidate { normal: m, ..cand }, kind, point));
            }
            None => accepted.push((cand, kind, x)),
        }
    }
    accepted
}

#[cfg(test)]
mod tests {
    use super::principal;
    use nalgebra::{Matrix2, Matrix3};

    /// Candidates travel between ranks as doubles and come back bit for
    /// bit, with and without a tip and a fast tip.
    #[test]
    fn a_candidate_round_trips_through_doubles() {
        use super::Candidate;
        use nalgebra::Vector2;
        let v = |a: f64, b: f64| Vector2::new(a, b);
        let cases = [
            Candidate {
                particle: 12345,
                normal: v(0.6, -0.8),
                traction: v(1.0e8 / 3.0, -2.5e7),
                from_tip: None,
                fast_tip: None,
            },
            Candidate {
                particle: 7,
                normal: v(-1.0, 0.0),
                traction: v(0.1, 0.2),
                from_tip: Some(v(1e-3, -2e-3)),
                fast_tip: Some(((v(3.0, 4.0), v(0.0, 1.0)), true)),
            },
            Candidate {
                particle: 0,
                normal: v(0.0, 1.0),
                traction: v(-0.0, 5.0),
                from_tip: Some(v(0.0, 0.0)),
                fast_tip: Some(((v(-1.0, 2.0), v(1.0, 0.0)), false)),
            },
        ];
        for c in cases {
            let mut flat = Vec::new();
            c.write_flat(&mut flat);
            assert_eq!(flat.len(), Candidate::<2>::FLAT);
            let back = Candidate::<2>::read_flat(&flat);
            assert_eq!(back.particle, c.particle);
            assert_eq!(back.from_tip, c.from_tip);
            assert_eq!(back.fast_tip, c.fast_tip);
            for (a, b) in [(back.normal, c.normal), (back.traction, c.traction)] {
                assert!(a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits()));
            }
        }
    }

    mod rules {
        use super::super::{apply_rules, Accepted, Candidate};
        use crate::crack::{insert, CrackKind, Cracks};
        use crate::model::Model;
        use nalgebra::Vector2;

        use crate::crack::test_plate::{nearest, origin, plate};

        /// The particle nearest to `(x, y)` (m, from the plate's corner).
        fn at(model: &Model<2>, x: f64, y: f64) -> usize {
            nearest(model, origin(model) + Vector2::new(x, y), |_| true)
        }

        fn unit(deg: f64) -> Vector2<f64> {
            let a = deg.to_radians();
            Vector2::new(a.cos(), a.sin())
        }

        fn candidate(particle: usize, deg: f64) -> Candidate<2> {
            Candidate {
                particle,
                normal: unit(deg),
                traction: Vector2::new(1e8, 0.0),
                from_tip: None,
                fast_tip: None,
            }
        }

        /// The plate with one crack of normal `x` (a vertical line) at
        /// particle `a` (the plate's middle).
        fn cracked(model: &Model<2>, a: usize) -> Cracks<2> {
            let mut cracks = Cracks::<2>::new(model.particles.len());
            let x = model.particles.position[a];
            insert(
                model,
                &mut cracks,
                a,
                x,
                unit(0.0),
                0.0,
                CrackKind::Nucleation,
                300e6,
                100.0,
                Vector2::zeros(),
            );
            cracks
        }

        fn one(accepted: &[Accepted<2>]) -> Accepted<2> {
            assert_eq!(accepted.len(), 1, "one accepted: {accepted:?}");
            accepted[0]
        }

        #[test]
        fn a_lone_candidate_nucleates_where_it_stands_with_its_own_normal() {
            let model = plate();
            let cracks = Cracks::<2>::new(model.particles.len());
            let i = at(&model, 1e-3, 0.5e-3);
            let (c, kind, point) = one(&apply_rules(&model, &cracks, vec![candidate(i, 20.0)], 0.0));
            assert_eq!((c.particle, kind), (i, CrackKind::Nucleation));
            assert_eq!(c.normal, unit(20.0));
            assert_eq!(point, model.particles.position[i]);
        }

        #[test]
        fn a_candidate_on_a_parallel_line_within_half_a_spacing_is_covered() {
            let model = plate();
            let a = at(&model, 1e-3, 0.5e-3);
            let cracks = cracked(&model, a);
            let (xa, h) = (model.particles.position[a], model.particles.support[a]);
            // On the line one spacing up, and 10 degrees off it (cos 0.985).
            let b = at(&model, 1e-3, 0.6e-3);
            let xb = model.particles.position[b];
            assert!((xb.x - xa.x).abs() < 0.5 * model.spacing && (xb - xa).norm() < h);
            assert!(apply_rules(&model, &cracks, vec![candidate(b, 10.0)], 0.0).is_empty());
            // Across the line (60 degrees: not parallel) it is not covered:
            // a propagation at itself, with its own normal.
            let (c, kind, point) = one(&apply_rules(&model, &cracks, vec![candidate(b, 60.0)], 0.0));
            assert_eq!(
                (c.particle, kind, c.normal, point),
                (b, CrackKind::Propagation, unit(60.0), xb)
            );
        }

        #[test]
        fn a_candidate_a_spacing_off_a_parallel_line_is_snapped_onto_it() {
            let model = plate();
            let a = at(&model, 1e-3, 0.5e-3);
            let cracks = cracked(&model, a);
            let (xa, h) = (model.particles.position[a], model.particles.support[a]);
            let c = at(&model, 1.1e-3, 0.6e-3);
            let xc = model.particles.position[c];
            let d = (xc.x - xa.x).abs();
            assert!(
                d > 0.5 * model.spacing && (xc - xa).norm() < h,
                "the premise: d = {d:e}"
            );
            let (got, kind, point) = one(&apply_rules(&model, &cracks, vec![candidate(c, -15.0)], 0.0));
            // The line's normal, its own point projected onto the line.
            assert_eq!((got.particle, kind), (c, CrackKind::Propagation));
            assert_eq!(got.normal, unit(0.0));
            assert!(
                (point.x - xa.x).abs() < 1e-15 && (point.y - xc.y).abs() < 1e-15,
                "{point:?}"
            );
        }

        #[test]
        fn the_nearer_of_two_parallel_lines_is_the_one_snapped_to() {
            let model = plate();
            let cracks = Cracks::<2>::new(model.particles.len());
            let h = model.particles.support[0];
            // In one step p1 and p2 (beyond each other's support) nucleate
            // lines with normals at 0 and -15 degrees; c, within both
            // supports, is 1 spacing from p1's line and 0.71 from p2's (both
            // parallel to its own normal within 20 degrees): it continues p2's.
            let (p1, p2, c) = (
                at(&model, 1e-3, 0.5e-3),
                at(&model, 1.2e-3, 0.6e-3),
                at(&model, 1.1e-3, 0.5e-3),
            );
            let x = |i: usize| model.particles.position[i];
            let m = unit(-15.0);
            let (d1, d2) = ((x(c).x - x(p1).x).abs(), (x(c) - x(p2)).dot(&m).abs());
            assert!((x(p2) - x(p1)).norm() >= 1.1 * h && (x(c) - x(p1)).norm() < h && (x(c) - x(p2)).norm() < h);
            assert!(0.5 * model.spacing < d2 && d2 < d1, "the premise: {d2:e} < {d1:e}");
            for cands in [
                vec![candidate(p1, 0.0), candidate(p2, -15.0), candidate(c, 0.0)],
                vec![candidate(p2, -15.0), candidate(p1, 0.0), candidate(c, 0.0)],
            ] {
                let accepted = apply_rules(&model, &cracks, cands, 0.0);
                assert_eq!(accepted.len(), 3, "{accepted:?}");
                assert!(accepted[..2].iter().all(|a| a.1 == CrackKind::Nucleation));
                let (got, kind, point) = accepted[2];
                assert_eq!((got.particle, kind, got.normal), (c, CrackKind::Propagation, m));
                assert!(
                    (point - (x(c) - m * (x(c) - x(p2)).dot(&m))).norm() < 1e-15,
                    "{point:?}"
                );
            }
        }

        #[test]
        fn a_parallel_line_a_support_away_is_not_snapped_to() {
            let model = plate();
            let a = at(&model, 1e-3, 0.5e-3);
            let mut cracks = Cracks::<2>::new(model.particles.len());
            let (xa, m) = (model.particles.position[a], unit(10.0));
            insert(
                &model,
                &mut cracks,
                a,
                xa,
                m,
                0.0,
                CrackKind::Nucleation,
                300e6,
                100.0,
                Vector2::zeros(),
            );
            // c's neighbour j is cut by a's line (so c continues it), but
            // the line itself is farther from c than its support.
            let (c, j) = (at(&model, 1.2e-3, 0.6e-3), at(&model, 1.1e-3, 0.6e-3));
            let (xc, h) = (model.particles.position[c], model.particles.support[c]);
            assert!(cracks.of_particle[j] != crate::crack::NONE && (model.particles.position[j] - xc).norm() < h);
            assert!((xc - xa).dot(&m).abs() > 1.05 * h, "the premise");
            let (got, kind, point) = one(&apply_rules(&model, &cracks, vec![candidate(c, 0.0)], 0.0));
            assert_eq!(
                (got.particle, kind, got.normal, point),
                (c, CrackKind::Propagation, unit(0.0), xc)
            );
        }

        #[test]
        fn the_nonlocal_average_is_the_kernel_weighted_mean_of_the_points() {
            use super::super::nonlocal_of;
            use nalgebra::Matrix2;
            let model = plate();
            let i = at(&model, 1e-3, 0.5e-3);
            // A uniform field is its own average (to round-off).
            let t = Matrix2::new(3e8, -1e7, -1e7, 2e8);
            let avg = nonlocal_of(&model, |_| t, i);
            assert!((avg - t).norm() < 1e-12 * t.norm(), "{avg}");
            // A field growing with the point index: the explicit weighted mean.
            let (index, _) = model.quadrature.by_particle.row(i);
            let range = model.quadrature.by_particle.range(i);
            let w = &model.quadrature.kernel_by_particle[range];
            let f = |q: usize| Matrix2::identity() * (q as f64);
            let want = index.iter().zip(w).map(|(&q, &w)| q as f64 * w).sum::<f64>() / w.iter().sum::<f64>();
            let got = nonlocal_of(&model, f, i);
            assert!(
                (got[(0, 0)] - want).abs() < 1e-12 * want && got[(0, 1)] == 0.0,
                "{got} against {want}"
            );
        }

        #[test]
        fn a_normal_is_made_canonical_by_its_largest_component() {
            use super::super::canonical;
            for (n, want) in [
                (Vector2::new(-0.8, 0.6), Vector2::new(0.8, -0.6)),
                (Vector2::new(0.6, -0.8), Vector2::new(-0.6, 0.8)),
                (Vector2::new(0.8, -0.6), Vector2::new(0.8, -0.6)),
                (Vector2::new(-0.6, 0.8), Vector2::new(-0.6, 0.8)),
            ] {
                assert_eq!(canonical(n), want, "{n:?}");
            }
        }

        #[test]
        fn a_candidate_is_crowded_by_an_accepted_particle_within_its_support() {
            use super::super::crowded;
            let model = plate();
            let c = candidate(at(&model, 1e-3, 0.5e-3), 0.0);
            let h = model.particles.support[c.particle];
            let near = candidate(at(&model, 1.1e-3, 0.6e-3), 0.0);
            let far = candidate(at(&model, 1.3e-3, 0.5e-3), 0.0);
            let x = |k: &Candidate<2>| model.particles.position[k.particle];
            assert!((x(&near) - x(&c)).norm() < h && (x(&far) - x(&c)).norm() > h);
            let accepted = |list: &[Candidate<2>]| -> Vec<Accepted<2>> {
                list.iter().map(|k| (*k, CrackKind::Nucleation, x(k))).collect()
            };
            assert!(!crowded(&model, &accepted(&[]), &c));
            assert!(!crowded(&model, &accepted(&[far]), &c));
            assert!(crowded(&model, &accepted(&[far, near]), &c));
        }

        #[test]
        fn a_candidate_beyond_the_support_of_every_cracked_particle_nucleates() {
            let model = plate();
            let a = at(&model, 1e-3, 0.5e-3);
            let cracks = cracked(&model, a);
            let h = model.particles.support[a];
            // Farther than two supports from the segment: no particle within
            // its support is enriched.
            let c = at(&model, 1.5e-3, 0.5e-3);
            assert!((model.particles.position[c] - model.particles.position[a]).norm() >= 2.0 * h);
            let (got, kind, point) = one(&apply_rules(&model, &cracks, vec![candidate(c, 0.0)], 0.0));
            assert_eq!(
                (got.particle, kind, point),
                (c, CrackKind::Nucleation, model.particles.position[c])
            );
        }

        #[test]
        fn a_candidate_sees_the_lines_accepted_before_it_in_the_same_step() {
            let model = plate();
            let cracks = Cracks::<2>::new(model.particles.len());
            let (p, q, r) = (
                at(&model, 1e-3, 0.5e-3),
                at(&model, 1e-3, 0.6e-3),
                at(&model, 1.1e-3, 0.6e-3),
            );
            let cands = vec![candidate(p, 0.0), candidate(q, 5.0), candidate(r, 5.0)];
            let accepted = apply_rules(&model, &cracks, cands, 0.0);
            // p nucleates; q is on p's new line (covered); r, a spacing to
            // the side, continues p's line.
            assert_eq!(accepted.len(), 2, "{accepted:?}");
            assert_eq!((accepted[0].0.particle, accepted[0].1), (p, CrackKind::Nucleation));
            let (got, kind, point) = accepted[1];
            let (xp, xr) = (model.particles.position[p], model.particles.position[r]);
            assert_eq!((got.particle, kind, got.normal), (r, CrackKind::Propagation, unit(0.0)));
            assert!((point.x - xp.x).abs() < 1e-15 && (point.y - xr.y).abs() < 1e-15);
        }
    }

    #[test]
    fn principal_value_and_direction() {
        let th: f64 = 0.3;
        let (c, s) = (th.cos(), th.sin());
        let r = Matrix2::new(c, -s, s, c);
        let m = r * Matrix2::new(5.0, 0.0, 0.0, -2.0) * r.transpose();
        let (l, n) = principal(&m);
        assert!((l - 5.0).abs() < 1e-12);
        assert!((n.dot(&r.column(0)).abs() - 1.0).abs() < 1e-12);
        let m3 = Matrix3::new(2.0, 1.0, 0.0, 1.0, 3.0, 1.0, 0.0, 1.0, 4.0);
        let (l3, n3) = principal(&m3);
        assert!(((m3 * n3) - n3 * l3).norm() < 1e-10);
        // The largest root of det(M - l I) = -l^3 + 9 l^2 - 24 l + 18.
        let p = |l: f64| -l * l * l + 9.0 * l * l - 24.0 * l + 18.0;
        assert!(p(l3).abs() < 1e-9 && l3 > 4.0, "{l3}");
    }
}
