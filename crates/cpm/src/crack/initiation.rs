//! Crack initiation and the cracking rules (MODEL.md 4.2, 4.4).

use super::obscuration::Zones;
use super::{CrackKind, Cracks, NONE};
use crate::case::Criterion;
use crate::model::Model;
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Kernel-weighted non-local average of a point field at particle `i`
/// (MODEL.md eq. 14).
pub fn nonlocal<const D: usize>(model: &Model<D>, field: &[SMatrix<f64, D, D>], i: usize) -> SMatrix<f64, D, D> {
    let t = &model.quadrature.by_particle;
    let w = &model.quadrature.kernel_by_particle;
    let mut acc = SMatrix::<f64, D, D>::zeros();
    let mut wsum = 0.0;
    for k in t.range(i) {
        acc += field[t.index[k] as usize] * w[k];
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

/// A particle whose criterion is met: index, crack normal, and the
/// traction on the crack plane (Pa) for the cohesive law's start.
pub type Candidate<const D: usize> = (usize, SVector<f64, D>, SVector<f64, D>);

/// Angles scanned for the minimum of `det Q(n)` (then refined).
const SCAN: usize = 90;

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
pub fn candidates<const D: usize>(
    model: &Model<D>,
    criterion: Criterion,
    strength: &[f64],
    cauchy: &[SMatrix<f64, D, D>],
    strain: &[SMatrix<f64, D, D>],
    kappa: &mut [f64],
    cracks: &Cracks<D>,
) -> Vec<Candidate<D>> {
    let fracture = model
        .fracture
        .as_ref()
        .expect("a crack criterion needs a fracture model");
    let mazars = match fracture.damage {
        crate::case::Damage::Mazars { a, b, eps0, .. } => Some(crate::material::damage::Mazars { a, b, eps0 }),
        crate::case::Damage::None => None,
    };
    kappa
        .par_iter_mut()
        .enumerate()
        .with_min_len(512)
        .filter_map(|(i, k)| {
            if !cracks.can_crack(i) {
                return None;
            }
            let sigma = nonlocal(model, cauchy, i);
            match criterion {
                Criterion::Rankine => {
                    let (s1, n) = principal(&sigma);
                    let n = canonical(n);
                    (s1 >= strength[i]).then(|| (i, n, sigma * n))
                }
                Criterion::Stability => {
                    assert!(D == 2, "the stability scan is implemented in 2D");
                    let m = crate::material::damage::Mazars {
                        eps0: fracture.eps0[i],
                        ..mazars?
                    };
                    let e = nonlocal(model, strain, i);
                    let hist = *k;
                    let eff = m.effective(&e);
                    *k = hist.max(eff.0);
                    // Undamaged (below the threshold) the tangent is elastic: stable.
                    if hist.max(eff.0) <= m.eps0 {
                        return None;
                    }
                    let lift = |n: &SVector<f64, 2>| SVector::<f64, D>::from_fn(|c, _| n[c]);
                    let (d, n2) = min_det(|n| {
                        super::super::solver::step::determinant(&m.acoustic_with(
                            &model.material,
                            &e,
                            eff,
                            hist,
                            &lift(n),
                        ))
                    });
                    let n = canonical(lift(&n2));
                    (d <= 0.0).then(|| (i, n, sigma * n))
                }
            }
        })
        .collect()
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
pub fn apply_rules<const D: usize>(
    model: &Model<D>,
    cracks: &Cracks<D>,
    candidates: Vec<Candidate<D>>,
    t: f64,
) -> Vec<Accepted<D>> {
    let zones = model.fracture.as_ref().and_then(|f| f.obscuration);
    let mut centres = None;
    let mut accepted: Vec<Accepted<D>> = Vec::new();
    let mut near = Vec::new();
    let tol = 0.5 * model.spacing;
    for cand in candidates {
        let (i, n) = (cand.0, cand.1);
        let x = model.particles.position[i];
        let h = model.particles.support[i];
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
            let new_here = accepted.iter().find(|a| a.0 .0 == j);
            let line = if c != NONE {
                let k = &cracks.list[c as usize];
                Some((k.point, k.normal))
            } else {
                new_here.map(|a| (a.2, a.0 .1))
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
        let kind = if neighbour_cracked {
            CrackKind::Propagation
        } else {
            CrackKind::Nucleation
        };
        if kind == CrackKind::Nucleation {
            if let Some(z) = &zones {
                let c = centres.get_or_insert_with(|| Zones::centres(cracks));
                if z.covers(c, &x, t) {
                    continue;
                }
            }
        }
        match snap {
            Some((_, p, m)) => {
                let point = x - m * (x - p).dot(&m);
                accepted.push(((i, m, cand.2), kind, point));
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
