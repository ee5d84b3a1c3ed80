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
    /// bit, with and without a tip and a fast tip (a true meets flag
    /// beside a zero tip and direction, a false one beside nonzero ones,
    /// so that the flag read from a neighbouring slot is seen).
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
                fast_tip: Some(((v(0.0, 0.0), v(0.0, 0.0)), true)),
            },
            Candidate {
                particle: 0,
                normal: v(0.0, 1.0),
                traction: v(-0.0, 5.0),
                from_tip: Some(v(0.0, 0.0)),
                fast_tip: Some(((v(-1.0, 2.0), v(0.6, -0.8)), false)),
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

        /// With obscuration zones (k = 0.38, bar speed 10 km/s: 0.76 mm at
        /// 0.2 us) a nucleation inside the zone of an earlier one is
        /// refused, one outside it is not, and a propagation inside it is
        /// not (zones forbid nucleations only).
        #[test]
        fn a_zone_refuses_nucleations_only() {
            let model = crate::crack::test_plate::plate_with(
                "",
                "criterion = \"rankine\"",
                "[obscuration]\nspeed_factor = 0.38",
            );
            let a = at(&model, 0.6e-3, 0.5e-3);
            let cracks = cracked(&model, a);
            let t = 2e-7;
            let inside = at(&model, 1.1e-3, 0.5e-3);
            let outside = at(&model, 1.5e-3, 0.5e-3);
            let beside = at(&model, 0.7e-3, 0.5e-3);
            assert!(apply_rules(&model, &cracks, vec![candidate(inside, 0.0)], t).is_empty());
            let (c, kind, _) = one(&apply_rules(&model, &cracks, vec![candidate(outside, 0.0)], t));
            assert_eq!((c.particle, kind), (outside, CrackKind::Nucleation));
            let (c, kind, _) = one(&apply_rules(&model, &cracks, vec![candidate(beside, 0.0)], t));
            assert_eq!((c.particle, kind), (beside, CrackKind::Propagation));
            // Before the zone has grown to it, the nucleation inside is taken.
            let (c, kind, _) = one(&apply_rules(&model, &cracks, vec![candidate(inside, 0.0)], 1e-8));
            assert_eq!((c.particle, kind), (inside, CrackKind::Nucleation));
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

    /// The crack-tip rule's cracking rules and tip branching, on the
    /// plate with `propagation = "tip"` and a branching speed: the
    /// candidates carry their tip as `candidates` gives them.
    mod tip_rule {
        use super::super::{apply_rules, branch_pair, Accepted, Candidate};
        use crate::crack::test_plate::{nearest, origin, plate_with};
        use crate::crack::{CrackKind, Cracks};
        use crate::model::{Branching, Model};
        use nalgebra::Vector2;

        fn model() -> Model<2> {
            plate_with(
                "",
                "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5\nbranch_angles = [30.0, 40.0]",
                "",
            )
        }

        /// The particle `(i, j)` spacings from the one nearest the plate's
        /// middle (1, 0.5 mm), and that particle's position.
        fn lattice(model: &Model<2>, i: i32, j: i32) -> usize {
            let x = origin(model) + Vector2::new(1e-3 + f64::from(i) * 1e-4, 0.5e-3 + f64::from(j) * 1e-4);
            let p = nearest(model, x, |_| true);
            assert!(
                (model.particles.position[p] - x).norm() < 1e-9,
                "a lattice particle at ({i}, {j})"
            );
            p
        }

        /// A candidate from the tip at `end` (towards +x) at particle `p`,
        /// its normal stress `ratio` times its strength, its crack from
        /// the tip through `p` (its normal canonical, as `candidates`
        /// gives it); `fast` marks a fast tip, with whether it meets its
        /// strength.
        fn from_tip(model: &Model<2>, p: usize, end: Vector2<f64>, ratio: f64, fast: bool) -> Candidate<2> {
            let x = model.particles.position[p];
            let ray = (x - end).normalize();
            let normal = super::super::canonical(Vector2::new(-ray.y, ray.x));
            let strength = model.fracture.as_ref().expect("fracture").strength[p];
            Candidate {
                particle: p,
                normal,
                traction: normal * (ratio * strength),
                from_tip: Some(end + ray * model.particles.support[p]),
                fast_tip: fast.then_some(((end, Vector2::new(1.0, 0.0)), ratio >= 1.0)),
            }
        }

        fn particles(accepted: &[Accepted<2>]) -> Vec<(usize, CrackKind)> {
            accepted.iter().map(|a| (a.0.particle, a.1)).collect()
        }

        /// The continuations go first, the most overstressed (normal
        /// stress over the particle's own strength) first, and crowd out
        /// a later one within their support; a candidate that is not from
        /// a tip comes after them (here covered by the accepted line).
        #[test]
        fn the_most_overstressed_continuation_goes_first() {
            let mut model = model();
            let end = model.particles.position[lattice(&model, 0, 0)];
            let (a, b) = (lattice(&model, 1, 0), lattice(&model, 1, 1));
            // a: 1.3 of 400 MPa (520 MPa); b: 1.4 of 200 MPa (280 MPa):
            // b first by the ratio, a by the stress (or its remainder).
            let strength = &mut model.fracture.as_mut().expect("fracture").strength;
            (strength[a], strength[b]) = (400e6, 200e6);
            let cracks = Cracks::<2>::new(model.particles.len());
            let (ca, cb) = (
                from_tip(&model, a, end, 1.3, false),
                from_tip(&model, b, end, 1.4, false),
            );
            let accepted = apply_rules(&model, &cracks, vec![ca, cb], 0.0);
            assert_eq!(particles(&accepted), vec![(b, CrackKind::Propagation)]);
            assert_eq!(accepted[0].2, cb.from_tip.expect("from a tip"));
            // A candidate on b's line, not from a tip, listed first: it
            // comes after b, on b's line, and is covered.
            let c = lattice(&model, 2, 2);
            let on_line = Candidate {
                from_tip: None,
                ..from_tip(&model, c, end, 1.5, false)
            };
            let along = (model.particles.position[c] - cb.from_tip.expect("a point")).dot(&cb.normal);
            assert!(along.abs() < 0.5 * model.spacing, "{along}");
            let accepted = apply_rules(&model, &cracks, vec![on_line, cb], 0.0);
            assert_eq!(particles(&accepted), vec![(b, CrackKind::Propagation)]);
            // Under the tip rule a candidate away from any tip nucleates,
            // even with a cracked neighbour (b, 0.14 mm off; no snapping,
            // no propagation by neighbourhood).
            let far = lattice(&model, 0, 2);
            let alone = Candidate {
                from_tip: None,
                ..from_tip(&model, far, end, 1.5, false)
            };
            let accepted = apply_rules(&model, &cracks, vec![cb, alone], 0.0);
            assert_eq!(
                particles(&accepted),
                vec![(b, CrackKind::Propagation), (far, CrackKind::Nucleation)]
            );
            assert_eq!(accepted[1].2, model.particles.position[far]);
        }

        /// A fast tip whose candidates do not meet their strength does
        /// not crack; one that does splits into the symmetric pair at
        /// +-33.7 degrees (the pair's own stress need only be tensile),
        /// and no other candidate of that tip cracks in the same step.
        #[test]
        fn a_fast_tip_splits_into_a_symmetric_pair_once() {
            let model = model();
            let end = model.particles.position[lattice(&model, 0, 0)];
            let cracks = Cracks::<2>::new(model.particles.len());
            let (ahead, up, down) = (lattice(&model, 2, 0), lattice(&model, 3, 2), lattice(&model, 3, -2));
            let weak = vec![from_tip(&model, ahead, end, 0.9, true)];
            assert!(apply_rules(&model, &cracks, weak, 0.0).is_empty());
            let cands = vec![
                from_tip(&model, up, end, 0.7, true),
                from_tip(&model, ahead, end, 1.2, true),
                from_tip(&model, down, end, 0.6, true),
            ];
            let accepted = apply_rules(&model, &cracks, cands.clone(), 0.0);
            assert_eq!(
                particles(&accepted),
                vec![(up, CrackKind::Propagation), (down, CrackKind::Propagation)]
            );
            assert_eq!(accepted[0].2, cands[0].from_tip.expect("a point"));
            assert_eq!(accepted[1].2, cands[2].from_tip.expect("a point"));
            // Without a partner below, the fast tip continues alone, and
            // its other candidate (above, also over its strength, beyond
            // its support) does not crack in this step.
            let one_side = vec![
                from_tip(&model, up, end, 1.1, true),
                from_tip(&model, ahead, end, 1.2, true),
            ];
            let accepted = apply_rules(&model, &cracks, one_side, 0.0);
            assert_eq!(particles(&accepted), vec![(ahead, CrackKind::Propagation)]);
        }

        /// Where tips split: the shared end of two continuations grown in
        /// the same step, in order of time, then x, from the cracks (one
        /// point for three continuations of one tip); two
        /// continuations of one tip in different steps are no split;
        /// without branching in the model, none.
        #[test]
        fn branch_points_are_the_shared_ends_of_simultaneous_continuations() {
            use crate::crack::insert;
            let model = model();
            let mut cracks = Cracks::<2>::new(model.particles.len());
            let grow = |cracks: &mut Cracks<2>, tip: (i32, i32), to: (i32, i32), t: f64| {
                let end = model.particles.position[lattice(&model, tip.0, tip.1)];
                let p = lattice(&model, to.0, to.1);
                let k = from_tip(&model, p, end, 1.0, false);
                insert(
                    &model,
                    cracks,
                    p,
                    k.from_tip.expect("a point"),
                    k.normal,
                    t,
                    CrackKind::Propagation,
                    300e6,
                    100.0,
                    Vector2::zeros(),
                );
                end
            };
            // Two splits in one step, ordered by x: one towards -x (its
            // tip the other end of its segments: the normals are
            // canonical) and one towards +x; a split in an earlier step
            // (listed first), and two continuations of one tip in
            // different steps (no split).
            let left = grow(&mut cracks, (-3, 0), (-6, 2), 2e-8);
            grow(&mut cracks, (-3, 0), (-6, -2), 2e-8);
            let right = grow(&mut cracks, (2, 0), (5, 2), 2e-8);
            grow(&mut cracks, (2, 0), (5, -2), 2e-8);
            let first = grow(&mut cracks, (6, 4), (9, 4), 1e-8);
            grow(&mut cracks, (6, 4), (3, 4), 1e-8);
            grow(&mut cracks, (6, -4), (9, -4), 1e-8);
            grow(&mut cracks, (6, -4), (3, -4), 1.5e-8);
            // A third continuation of the left tip in the same step (listed
            // as `insert` would list it; inserting it would assert, the
            // other two cutting its particle): still one split there.
            let third = lattice(&model, -6, 0);
            let k = from_tip(&model, third, left, 1.0, false);
            cracks.list.push(crate::crack::Crack {
                particle: third as u32,
                point: k.from_tip.expect("a point"),
                normal: k.normal,
                time: 2e-8,
                kind: CrackKind::Propagation,
                extent: [0.0, 0.0],
            });
            let got = super::super::branch_points(&model, &cracks);
            assert_eq!(got.len(), 3, "{got:?}");
            assert_eq!((got[0].1, got[1].1, got[2].1), (1e-8, 2e-8, 2e-8));
            for (k, at) in [first, left, right].iter().enumerate() {
                assert!((got[k].0 - at).norm() < 1e-12, "split {k}: {got:?}");
            }
            // The same cracks in a model without branching: none.
            let plain = plate_with("", "criterion = \"rankine\"\npropagation = \"tip\"", "");
            assert!(super::super::branch_points(&plain, &cracks).is_empty());
        }

        fn branching() -> Branching {
            Branching {
                speed: 1000.0,
                min_angle: 30f64.to_radians(),
                max_angle: 40f64.to_radians(),
            }
        }

        /// Of the pairs in the band, the one with the best lower ratio
        /// (normal stress over the particle's own strength); a candidate
        /// outside the band (45 degrees) or compressive is never taken, nor
        /// one of another tip; the sides are the tip's left and right.
        #[test]
        fn the_branch_pair_is_the_best_in_the_band() {
            let mut model = model();
            // (4, 3) half as strong: by stress alone it would lose.
            let weak = lattice(&model, 4, 3);
            model.fracture.as_mut().expect("fracture").strength[weak] = 150e6;
            let end = model.particles.position[lattice(&model, 0, 0)];
            let other = model.particles.position[lattice(&model, 0, 4)];
            let dir = Vector2::new(1.0, 0.0);
            let c = |i: i32, j: i32, ratio: f64| from_tip(&model, lattice(&model, i, j), end, ratio, true);
            let (up1, up2, down1) = (c(3, 2, 0.9), c(4, 3, 1.1), c(3, -2, 1.0));
            let steep = c(2, 2, 2.0);
            let pressed = c(4, -3, -1.0);
            let elsewhere = Candidate {
                fast_tip: Some(((other, dir), true)),
                ..c(4, -3, 3.0)
            };
            let cands = vec![steep, up1, pressed, up2, down1, elsewhere];
            let (u, d) = branch_pair(&model, &cands, (end, dir), &branching(), &[]).expect("a pair");
            assert_eq!((u.particle, d.particle), (up2.particle, down1.particle));
            // With down1 compressive the compressive (4, -3) is no partner
            // either, and the other tip's candidate is not this tip's.
            let cands = vec![
                steep,
                up1,
                pressed,
                up2,
                Candidate {
                    traction: -down1.traction,
                    ..down1
                },
                elsewhere,
            ];
            assert!(branch_pair(&model, &cands, (end, dir), &branching(), &[]).is_none());
            // Mirrored (the tip towards -x): the sides swap, the same pair.
            let back = -dir;
            let mirror = |k: &Candidate<2>| Candidate {
                fast_tip: Some(((end, back), true)),
                ..*k
            };
            let cands: Vec<Candidate<2>> = [up1, up2, down1].iter().map(mirror).collect();
            assert!(
                branch_pair(&model, &cands, (end, back), &branching(), &[]).is_none(),
                "behind the tip"
            );
            // A tip towards +y: (-2, 3) on its left, (2, 3) on its right.
            let north = Vector2::new(0.0, 1.0);
            let toward = |k: Candidate<2>| Candidate {
                fast_tip: Some(((end, north), true)),
                ..k
            };
            let (left, right) = (toward(c(-2, 3, 1.0)), toward(c(2, 3, 1.0)));
            let (u, d) = branch_pair(&model, &[right, left], (end, north), &branching(), &[]).expect("a pair");
            assert_eq!((u.particle, d.particle), (left.particle, right.particle));
        }

        /// A pair where one particle lies within a support of the other's
        /// segment does not fit; a
        /// candidate crowded by a particle accepted before is no branch.
        #[test]
        fn a_branch_pair_must_fit_and_not_be_crowded() {
            let model = model();
            let end = model.particles.position[lattice(&model, 0, 0)];
            let dir = Vector2::new(1.0, 0.0);
            let wide = Branching {
                min_angle: 10f64.to_radians(),
                max_angle: 80f64.to_radians(),
                ..branching()
            };
            let c = |i: i32, j: i32, ratio: f64| from_tip(&model, lattice(&model, i, j), end, ratio, true);
            // (2, 2) and (2, -2) at 45 degrees, 0.4 mm apart: they fit.
            let (u, d) = branch_pair(&model, &[c(2, 2, 1.0), c(2, -2, 1.0)], (end, dir), &wide, &[]).expect("a pair");
            assert_eq!(
                (u.particle, d.particle),
                (lattice(&model, 2, 2), lattice(&model, 2, -2))
            );
            // (3, 1) and (1, -1): 0.28 mm apart, but (1, -1) lies 0.13 mm
            // (less than a support) from (3, 1)'s segment (the ray at 18.4
            // degrees, 0.4 mm long): no fit.
            assert!(branch_pair(&model, &[c(3, 1, 1.0), c(1, -1, 1.0)], (end, dir), &wide, &[]).is_none());
            // (2, -1) lies 0.16 mm from it, its foot 0.16 mm along the
            // segment: no fit either.
            assert!(branch_pair(&model, &[c(3, 1, 1.0), c(2, -1, 1.0)], (end, dir), &wide, &[]).is_none());
            // A partner without normal stress is none.
            assert!(branch_pair(&model, &[c(2, 2, 1.0), c(2, -2, 0.0)], (end, dir), &wide, &[]).is_none());
            // (1, 3) and (1, -3) fit; crowded by an accepted particle next
            // to (1, 3), the pair is refused.
            let (up, down) = (c(1, 3, 1.0), c(1, -3, 1.0));
            assert!(branch_pair(&model, &[up, down], (end, dir), &wide, &[]).is_some());
            let next = c(1, 4, 1.0);
            let accepted = [(next, CrackKind::Propagation, next.from_tip.expect("a point"))];
            assert!(branch_pair(&model, &[up, down], (end, dir), &wide, &accepted).is_none());
        }

        /// A partner is judged against the other's segment (from the tip,
        /// two of that particle's support radii long), not its whole ray:
        /// with supports that differ, a partner near the ray beyond a
        /// short segment fits.
        #[test]
        fn a_branch_pair_is_judged_on_the_segments_not_the_rays() {
            let mut model = model();
            let end = model.particles.position[lattice(&model, 0, 0)];
            let dir = Vector2::new(1.0, 0.0);
            let (u, d) = (lattice(&model, 3, 2), lattice(&model, 3, -2));
            // (3, 2) and (3, -2) at 33.7 degrees either side, 0.4 mm apart:
            // (3, -2) lies 0.333 mm from (3, 2)'s ray (its foot 0.139 mm
            // along it) and 0.353 mm from its segment when that is 0.02 mm
            // long; a support of 0.343 mm for (3, -2) lies between.
            model.particles.support[u] = 0.01e-3;
            model.particles.support[d] = 0.343e-3;
            let pair = |model: &Model<2>| {
                let c = |p: usize| from_tip(model, p, end, 1.0, true);
                branch_pair(model, &[c(u), c(d)], (end, dir), &branching(), &[])
            };
            let (got_u, got_d) = pair(&model).expect("a pair: beyond the segment");
            assert_eq!((got_u.particle, got_d.particle), (u, d));
            // A support of 0.36 mm for (3, -2): within it of the segment too.
            model.particles.support[d] = 0.36e-3;
            assert!(pair(&model).is_none());
        }

        /// The partners' distance is measured between them wherever the
        /// body lies: on a plate centred on the origin, two partners
        /// opposite each other across it (their positions summing to zero)
        /// fit.
        #[test]
        fn a_branch_pair_across_the_origin_fits() {
            let model = plate_with(
                "origin = [-0.001, -0.0005]",
                "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5\nbranch_angles = [30.0, 40.0]",
                "",
            );
            let pos = &model.particles.position;
            let (u, d) = (
                nearest(&model, Vector2::new(0.0, 0.2e-3), |_| true),
                nearest(&model, Vector2::new(0.0, -0.2e-3), |_| true),
            );
            assert!((pos[u] + pos[d]).norm() < 1e-15, "{} {}", pos[u], pos[d]);
            // The tip where both lie 35 degrees off +x, on either side: 0.35
            // mm from it (within two supports, 0.4 mm), 0.4 mm apart, each
            // 0.33 mm from the other's segment.
            let end = Vector2::new(-pos[u].y / 35f64.to_radians().tan(), 0.0);
            let c = |p: usize| from_tip(&model, p, end, 1.0, true);
            let (got_u, got_d) =
                branch_pair(&model, &[c(d), c(u)], (end, Vector2::new(1.0, 0.0)), &branching(), &[]).expect("a pair");
            assert_eq!((got_u.particle, got_d.particle), (u, d));
        }
    }

    /// Which particles meet the criterion, under uniform point fields.
    mod candidates {
        use super::super::{candidates, Tips};
        use crate::crack::rules::Criterion;
        use crate::crack::test_plate::{nearest, origin, plate, plate_with};
        use crate::crack::Cracks;
        use crate::model::Model;
        use nalgebra::{Matrix2, Vector2};

        fn middle(model: &Model<2>) -> usize {
            nearest(model, origin(model) + Vector2::new(1e-3, 0.5e-3), |_| true)
        }

        /// Rankine: every particle of the range whose non-local principal
        /// stress reaches its own strength, with the principal normal
        /// (canonical) and its traction; a cracked one never.
        #[test]
        fn rankine_takes_the_particles_at_their_strength() {
            let model = plate();
            let n = model.particles.len();
            let sigma = Matrix2::new(250e6, 0.0, 0.0, -50e6);
            let mut strength = vec![300e6; n];
            let (a, b, c) = (3, n / 2, n - 4);
            (strength[a], strength[b], strength[c]) = (250e6, 240e6, 100e6);
            let mut cracks = Cracks::<2>::new(n);
            let mut kappa = vec![0.0; n];
            let found = candidates(
                &model,
                Criterion::Rankine,
                &strength,
                |_| sigma,
                &[],
                &mut kappa,
                &cracks,
                None,
                0..n,
            );
            let got: Vec<usize> = found.iter().map(|k| k.particle).collect();
            assert_eq!(got, vec![a, b, c]);
            for k in &found {
                assert_eq!(k.normal, Vector2::new(1.0, 0.0));
                assert!(
                    (k.traction - Vector2::new(250e6, 0.0)).norm() < 1e-6 * 250e6,
                    "{:?}",
                    k.traction
                );
                assert!(k.from_tip.is_none() && k.fast_tip.is_none());
            }
            // Only the range asked for; a cracked particle is no candidate.
            let from_four = |cracks: &Cracks<2>, kappa: &mut [f64]| -> Vec<usize> {
                let found = candidates(
                    &model,
                    Criterion::Rankine,
                    &strength,
                    |_| sigma,
                    &[],
                    kappa,
                    cracks,
                    None,
                    4..n,
                );
                found.iter().map(|k| k.particle).collect()
            };
            assert_eq!(from_four(&cracks, &mut kappa), vec![b, c]);
            let x = model.particles.position[b];
            crate::crack::insert(
                &model,
                &mut cracks,
                b,
                x,
                Vector2::new(1.0, 0.0),
                0.0,
                crate::crack::CrackKind::Nucleation,
                300e6,
                100.0,
                Vector2::zeros(),
            );
            assert_eq!(from_four(&cracks, &mut kappa), vec![c]);
        }

        /// Under the tip rule a particle ahead of a tip meets the
        /// criterion by the normal stress across the ray from the tip
        /// (here the x axis: the y stress), its crack from the tip through
        /// it; ahead of a fast tip it is a candidate whatever its stress,
        /// flagged whether it meets; beside a crack it is none, whatever
        /// its principal stress.
        #[test]
        fn ahead_of_a_tip_the_stress_across_the_ray_decides() {
            let model = plate_with(
                "",
                "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5",
                "",
            );
            let n = model.particles.len();
            let strength = vec![300e6; n];
            let cracks = Cracks::<2>::new(n);
            let mut kappa = vec![0.0; n];
            let i = middle(&model);
            let (x, h) = (model.particles.position[i], model.particles.support[i]);
            let end = x - Vector2::new(0.15e-3, 0.0);
            let mut tips = Tips::<2> {
                ahead: vec![None; n],
                beside: vec![false; n],
                speed: vec![None; n],
            };
            tips.ahead[i] = Some((end, Vector2::new(1.0, 0.0)));
            let run = |sigma: Matrix2<f64>, tips: &Tips<2>, kappa: &mut [f64]| {
                candidates(
                    &model,
                    Criterion::Rankine,
                    &strength,
                    |_| sigma,
                    &[],
                    kappa,
                    &cracks,
                    Some(tips),
                    i..i + 1,
                )
            };
            let across = Matrix2::new(0.0, 0.0, 0.0, 320e6);
            let along = Matrix2::new(320e6, 0.0, 0.0, 0.0);
            let k = run(across, &tips, &mut kappa);
            assert_eq!(k.len(), 1);
            assert_eq!(k[0].normal, Vector2::new(0.0, 1.0));
            assert_eq!(k[0].from_tip, Some(end + Vector2::new(h, 0.0)));
            assert!((k[0].traction - Vector2::new(0.0, 320e6)).norm() < 1e-6 * 320e6);
            assert!(k[0].fast_tip.is_none());
            // Along the ray the Rankine stress is met, the tip's is not.
            assert!(run(along, &tips, &mut kappa).is_empty());
            // A fast tip (speed at the branching speed): a candidate either way.
            let fast = model
                .fracture
                .as_ref()
                .and_then(|f| f.branching)
                .expect("branching")
                .speed;
            tips.speed[i] = Some(fast);
            for (sigma, meets) in [(across, true), (along, false)] {
                let k = run(sigma, &tips, &mut kappa);
                assert_eq!(k.len(), 1);
                assert_eq!(k[0].fast_tip, Some(((end, Vector2::new(1.0, 0.0)), meets)));
                assert_eq!(k[0].from_tip, Some(end + Vector2::new(h, 0.0)));
            }
            tips.speed[i] = Some(0.99 * fast);
            assert!(run(along, &tips, &mut kappa).is_empty(), "below the branching speed");
            // Beside a crack, not ahead of a tip: none.
            tips.ahead[i] = None;
            assert_eq!(run(along, &tips, &mut kappa).len(), 1, "off the tips, Rankine");
            tips.beside[i] = true;
            assert!(run(along, &tips, &mut kappa).is_empty());
        }

        /// Stability (Mazars, eps0 = 1.09e-3): below the threshold no
        /// candidate and the history takes the effective strain; loading
        /// beyond it in uniaxial stress the particle loses stability with
        /// a normal 20-35 degrees off the load, its traction the stress's;
        /// unloading from a larger history it is stable, the history kept.
        #[test]
        fn stability_is_lost_loading_past_the_peak_only() {
            let model = plate_with(
                "",
                "criterion = \"stability\"",
                "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 1.09e-3",
            );
            let n = model.particles.len();
            let nq = model.quadrature.len();
            let strength = vec![300e6; n];
            let cracks = Cracks::<2>::new(n);
            let i = middle(&model);
            let uniaxial = |e: f64| Matrix2::new(e, 0.0, 0.0, -0.25 * e);
            let sigma = Matrix2::new(100e6, 0.0, 0.0, 0.0);
            let run = |e: f64, kappa: &mut [f64]| {
                let strain = vec![uniaxial(e); nq];
                candidates(
                    &model,
                    Criterion::Stability,
                    &strength,
                    |_| sigma,
                    &strain,
                    kappa,
                    &cracks,
                    None,
                    i..i + 1,
                )
            };
            let mut kappa = vec![0.0; n];
            assert!(run(0.9e-3, &mut kappa).is_empty());
            assert!((kappa[i] - 0.9e-3).abs() < 1e-15, "{}", kappa[i]);
            assert_eq!(kappa[i + 1], 0.0, "only the range's histories");
            let k = run(1.3e-3, &mut kappa);
            assert_eq!(k.len(), 1, "unstable past the peak");
            assert!((kappa[i] - 1.3e-3).abs() < 1e-15, "{}", kappa[i]);
            let tilt = k[0].normal.x.abs().min(1.0).acos().to_degrees();
            assert!(tilt > 20.0 && tilt < 35.0, "{tilt} degrees off the load");
            assert!((k[0].traction - sigma * k[0].normal).norm() < 1e-6 * 100e6);
            // Unloading to 1.2e-3 from 1.3e-3: the secant, stable.
            assert!(run(1.2e-3, &mut kappa).is_empty());
            assert!((kappa[i] - 1.3e-3).abs() < 1e-15, "{}", kappa[i]);
            // The particle's own threshold (sampled eps0), not the case's:
            // at 1.5e-3 the same loading to 1.3e-3 is below it.
            let mut model = model;
            model.fracture.as_mut().expect("fracture").eps0[i] = 1.5e-3;
            let strain = vec![uniaxial(1.3e-3); nq];
            let mut kappa = vec![0.0; n];
            let k = candidates(
                &model,
                Criterion::Stability,
                &strength,
                |_| sigma,
                &strain,
                &mut kappa,
                &cracks,
                None,
                i..i + 1,
            );
            assert!(k.is_empty(), "below the particle's own threshold");
        }
    }

    /// The stability search: the least `det Q(n)` over the plane's normals.
    mod stability {
        use super::super::{min_det, unstable_normal, SCAN};
        use crate::material::damage::Tangent;
        use crate::solver::step::determinant;
        use nalgebra::{Matrix2, Vector2};
        use std::f64::consts::PI;

        fn at(th: f64) -> Vector2<f64> {
            Vector2::new(th.cos(), th.sin())
        }

        /// The least of `f` over `k` normals evenly spread over half a turn.
        fn fine_scan<F: Fn(&Vector2<f64>) -> f64>(f: F, k: usize) -> (f64, Vector2<f64>) {
            (0..k)
                .map(|j| at(PI * j as f64 / k as f64))
                .map(|n| (f(&n), n))
                .fold((f64::INFINITY, Vector2::zeros()), |b, x| if x.0 < b.0 { x } else { b })
        }

        /// The angle between two normals as lines (n and -n alike), rad.
        fn line_angle(a: &Vector2<f64>, b: &Vector2<f64>) -> f64 {
            a.dot(b).abs().min(1.0).acos()
        }

        /// A minimum between two scanned angles is refined to it: the
        /// normal within 1e-7 rad, the value below every scanned one.
        /// Also next to the scan's ends (the bracket crosses 0 and pi).
        #[test]
        fn the_minimum_between_scan_angles_is_refined() {
            for deg in [37.3_f64, 0.31, 179.6, 90.0 + 0.5 * 180.0 / SCAN as f64] {
                let m = at(deg.to_radians());
                // det(n) = 2 - 3 (n . m)^2: least (-1) at n = m, period pi.
                let f = |n: &Vector2<f64>| 2.0 - 3.0 * n.dot(&m).powi(2);
                let (v, n) = min_det(f);
                assert!(line_angle(&n, &m) < 1e-7, "{deg} deg: found {n:?}");
                assert!((v - f(&n)).abs() < 1e-15 && (v + 1.0).abs() < 1e-13, "{deg} deg: {v}");
                let scanned = (0..SCAN)
                    .map(|k| f(&at(PI * k as f64 / SCAN as f64)))
                    .fold(f64::INFINITY, f64::min);
                assert!(v < scanned - 1e-6, "{deg} deg: {v} against the scan's {scanned}");
            }
        }

        /// Where the refinement finds worse than the scan (a minimum on a
        /// scanned angle too narrow for the bracketing search), the scan's
        /// minimum is kept, with its normal.
        #[test]
        fn a_scanned_minimum_is_kept_where_the_refinement_misses_it() {
            let th0 = PI * 10.0 / SCAN as f64;
            let f = |n: &Vector2<f64>| {
                let th = n.y.atan2(n.x);
                if (th - th0).abs() < 1e-12 {
                    -1.0
                } else {
                    0.5 + 0.1 * (th - th0).abs()
                }
            };
            let (v, n) = min_det(f);
            assert_eq!(v, -1.0);
            assert!(line_angle(&n, &at(th0)) < 1e-14, "{n:?}");
        }

        /// An elastic (or unloading) tangent is stable: no normal.
        #[test]
        fn an_elastic_tangent_is_stable() {
            let t = Tangent::<2> {
                along: 2.0,
                diagonal: 1.0,
                loading: None,
            };
            assert_eq!(unstable_normal(&t, &Matrix2::new(1e-3, 2e-4, 2e-4, -3e-4)), None);
        }

        /// A loading tangent, coaxial with its strain at 23 degrees
        /// (softening `s1` along it): stable below the critical softening
        /// (between 2.5 and 2.7 here, from the closed form), unstable above
        /// it with `det Q(n) <= 0` at the normal found, that of a fine scan
        /// of `det Q` (either of the two mirror minimisers about the
        /// principal direction, within 1e-4 rad), inclined about 30 degrees
        /// to the principal direction, not along it.
        #[test]
        fn a_softening_tangent_loses_stability_at_the_scan_minimum() {
            let phi = 23.0_f64.to_radians();
            let (c, s) = (phi.cos(), phi.sin());
            let r = Matrix2::new(c, -s, s, c);
            let frame = |a: f64, b: f64| r * Matrix2::new(a, 0.0, 0.0, b) * r.transpose();
            let e = frame(1e-3, -3e-4);
            let v1 = at(phi);
            for (s1, unstable) in [(2.0, false), (2.5, false), (2.7, true), (10.0, true)] {
                let t = Tangent::<2> {
                    along: 2.0,
                    diagonal: 1.0,
                    loading: Some((frame(s1, 0.3), frame(1.0, -0.2))),
                };
                let det = |n: &Vector2<f64>| determinant(&t.acoustic(n));
                match unstable_normal(&t, &e) {
                    None => assert!(!unstable, "{s1}: found stable"),
                    Some(n) => {
                        assert!(unstable, "{s1}: found unstable at {n:?}");
                        let (fine, m) = fine_scan(det, 200_000);
                        let mirror = v1 * (2.0 * m.dot(&v1)) - m;
                        assert!(
                            det(&n) <= 0.0 && det(&n) <= fine + 1e-9,
                            "{s1}: {} against {fine}",
                            det(&n)
                        );
                        let off = line_angle(&n, &m).min(line_angle(&n, &mirror));
                        assert!(off < 1e-4, "{s1}: {n:?} against the fine scan's {m:?}");
                        let tilt = line_angle(&n, &v1).to_degrees();
                        assert!(
                            tilt > 25.0 && tilt < 35.0,
                            "{s1}: {tilt} degrees off the principal direction"
                        );
                    }
                }
            }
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
