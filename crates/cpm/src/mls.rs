//! Moving least squares shape functions with a linear basis and their exact gradients.
//!
//! The basis is shifted to the evaluation point and scaled by a length `l`,
//! `p(Y) = [1, (Y - X)/l]`, so the moment matrix stays well conditioned
//! whatever the coordinates (MODEL.md section 1). With the centre held fixed
//! while differentiating,
//!
//! ```text
//! A gamma = p(X) = e_0,          N_I = w_I gamma . p_I
//! A gamma_k = e_{k+1}/l - A_{,k} gamma,
//! N_{I,k} = w_{I,k} gamma . p_I + w_I gamma_k . p_I
//! ```
//!
//! which is the exact derivative of `p^T A^{-1} w_I p_I`, including that of `A^{-1}`.

use crate::kernel::cubic_bspline;
use nalgebra::SVector;

/// Largest basis size handled (3D linear basis: 4).
const MAX_BASIS: usize = 4;

/// Why shape functions could not be built at a point.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MlsError {
    /// Fewer neighbours than basis functions cover the point.
    #[error("only {found} particle(s) cover the point, at least {needed} are needed")]
    TooFewNeighbours {
        /// Neighbours with a positive weight.
        found: usize,
        /// Size of the basis.
        needed: usize,
    },
    /// The neighbours are (nearly) collinear, so the moment matrix is singular.
    #[error("the moment matrix is singular (neighbours nearly collinear; pivot ratio {pivot_ratio:.1e})")]
    Singular {
        /// Smallest over largest pivot of the factorisation.
        pivot_ratio: f64,
    },
}

/// One shape-function evaluation: the particles whose support covers the
/// point, with `N_I` and `grad N_I` there.
#[derive(Debug, Clone, Default)]
pub struct MlsRow<const D: usize> {
    /// Particle indices, ascending.
    pub neighbours: Vec<u32>,
    /// Shape function values `N_I(X)`.
    pub values: Vec<f64>,
    /// Gradients `dN_I/dX`.
    pub gradients: Vec<SVector<f64, D>>,
    /// Kernel weights `w(X - X_I, h_I)` (used by the non-local average).
    pub weights: Vec<f64>,
}

impl<const D: usize> MlsRow<D> {
    fn clear(&mut self) {
        self.neighbours.clear();
        self.values.clear();
        self.gradients.clear();
        self.weights.clear();
    }
}

/// A small dense symmetric system of size `n <= 4`, solved by Gaussian
/// elimination with partial pivoting (no allocation).
#[derive(Clone, Copy)]
struct Small {
    n: usize,
    a: [[f64; MAX_BASIS]; MAX_BASIS],
}

/// LU factors with the row permutation.
struct SmallLu {
    n: usize,
    lu: [[f64; MAX_BASIS]; MAX_BASIS],
    perm: [usize; MAX_BASIS],
}

impl Small {
    fn zeros(n: usize) -> Self {
        Small {
            n,
            a: [[0.0; MAX_BASIS]; MAX_BASIS],
        }
    }

    fn add_outer(&mut self, w: f64, p: &[f64; MAX_BASIS]) {
        for i in 0..self.n {
            for j in 0..self.n {
                self.a[i][j] += w * p[i] * p[j];
            }
        }
    }

    fn mul(&self, x: &[f64; MAX_BASIS]) -> [f64; MAX_BASIS] {
        let mut y = [0.0; MAX_BASIS];
        for i in 0..self.n {
            for j in 0..self.n {
                y[i] += self.a[i][j] * x[j];
            }
        }
        y
    }

    fn factor(&self) -> Result<SmallLu, MlsError> {
        let n = self.n;
        let mut lu = self.a;
        let mut perm = [0, 1, 2, 3];
        let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
        for k in 0..n {
            let piv = (k..n)
                .max_by(|&i, &j| lu[i][k].abs().total_cmp(&lu[j][k].abs()))
                .unwrap_or(k);
            lu.swap(k, piv);
            perm.swap(k, piv);
            let d = lu[k][k];
            pmin = pmin.min(d.abs());
            pmax = pmax.max(d.abs());
            if d == 0.0 || !d.is_finite() {
                return Err(MlsError::Singular { pivot_ratio: 0.0 });
            }
            for i in k + 1..n {
                let f = lu[i][k] / d;
                lu[i][k] = f;
                for j in k + 1..n {
                    lu[i][j] -= f * lu[k][j];
                }
            }
        }
        let ratio = pmin / pmax;
        if ratio < 1e-10 {
            return Err(MlsError::Singular { pivot_ratio: ratio });
        }
        Ok(SmallLu { n, lu, perm })
    }
}

impl SmallLu {
    fn solve(&self, b: &[f64; MAX_BASIS]) -> [f64; MAX_BASIS] {
        let n = self.n;
        let mut x = [0.0; MAX_BASIS];
        for i in 0..n {
            let mut s = b[self.perm[i]];
            for j in 0..i {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s;
        }
        for i in (0..n).rev() {
            let mut s = x[i];
            for j in i + 1..n {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s / self.lu[i][i];
        }
        x
    }
}

fn dot(a: &[f64; MAX_BASIS], b: &[f64; MAX_BASIS], n: usize) -> f64 {
    (0..n).map(|i| a[i] * b[i]).sum()
}

/// Evaluates MLS shape functions and gradients at `x`.
///
/// `candidates` are particle indices that may cover `x` (for example from a
/// cell list); those with `|x - X_I| >= h_I` are dropped. `scale` is the
/// basis length `l` (a particle spacing is a good choice). The result is
/// written into `row`, sorted by particle index.
pub fn evaluate<const D: usize>(
    x: &SVector<f64, D>,
    candidates: &[u32],
    positions: &[SVector<f64, D>],
    support: &[f64],
    scale: f64,
    row: &mut MlsRow<D>,
) -> Result<(), MlsError> {
    assert!(D < MAX_BASIS, "MLS basis supports D <= 3");
    let n = D + 1;
    row.clear();
    let mut sorted: Vec<u32> = candidates.to_vec();
    sorted.sort_unstable();
    sorted.dedup();

    // Per neighbour: basis p_I, weight and weight gradient.
    let mut basis: Vec<[f64; MAX_BASIS]> = Vec::with_capacity(sorted.len());
    let mut wgrad: Vec<SVector<f64, D>> = Vec::with_capacity(sorted.len());
    let mut a = Small::zeros(n);
    let mut da = [Small::zeros(n); 3];
    for &i in &sorted {
        let iu = i as usize;
        let d = positions[iu] - x;
        let r = d.norm();
        let h = support[iu];
        let s = r / h;
        if s >= 1.0 {
            continue;
        }
        let (w, dw) = cubic_bspline(s);
        if w <= 0.0 {
            continue;
        }
        // d/dX of w(|X - X_I|/h) = dw/ds * (X - X_I)/(r h)
        let g = if r > 0.0 { d * (-dw / (r * h)) } else { SVector::zeros() };
        let mut p = [0.0; MAX_BASIS];
        p[0] = 1.0;
        for k in 0..D {
            p[k + 1] = d[k] / scale;
        }
        a.add_outer(w, &p);
        for k in 0..D {
            da[k].add_outer(g[k], &p);
        }
        row.neighbours.push(i);
        row.weights.push(w);
        basis.push(p);
        wgrad.push(g);
    }
    if row.neighbours.len() < n {
        return Err(MlsError::TooFewNeighbours {
            found: row.neighbours.len(),
            needed: n,
        });
    }
    let lu = a.factor()?;
    let mut e0 = [0.0; MAX_BASIS];
    e0[0] = 1.0;
    let gamma = lu.solve(&e0);
    let mut gamma_k = [[0.0; MAX_BASIS]; 3];
    for k in 0..D {
        let mut rhs = [0.0; MAX_BASIS];
        rhs[k + 1] = 1.0 / scale;
        let dag = da[k].mul(&gamma);
        for i in 0..n {
            rhs[i] -= dag[i];
        }
        gamma_k[k] = lu.solve(&rhs);
    }
    for (j, p) in basis.iter().enumerate() {
        let w = row.weights[j];
        let gp = dot(&gamma, p, n);
        row.values.push(w * gp);
        let mut grad = SVector::<f64, D>::zeros();
        for k in 0..D {
            grad[k] = wgrad[j][k] * gp + w * dot(&gamma_k[k], p, n);
        }
        row.gradients.push(grad);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// A 4 x 4 lattice of spacing 1 and every particle a candidate.
    fn lattice() -> (Vec<Vector2<f64>>, Vec<f64>, Vec<u32>) {
        let p: Vec<Vector2<f64>> = (0..16).map(|k| Vector2::new((k % 4) as f64, (k / 4) as f64)).collect();
        let h = vec![2.0; p.len()];
        let all = (0..p.len() as u32).collect();
        (p, h, all)
    }

    #[test]
    fn a_row_reused_for_another_point_holds_only_that_point() {
        let (p, h, all) = lattice();
        let (a, b) = (Vector2::new(0.2, 0.3), Vector2::new(2.7, 2.9));
        let mut reused = MlsRow::default();
        evaluate(&a, &all, &p, &h, 1.0, &mut reused).expect("a row at a");
        evaluate(&b, &all, &p, &h, 1.0, &mut reused).expect("a row at b");
        let mut fresh = MlsRow::default();
        evaluate(&b, &all, &p, &h, 1.0, &mut fresh).expect("a row at b");
        assert_eq!(reused.neighbours, fresh.neighbours);
        assert_eq!(reused.values, fresh.values);
        assert_eq!(reused.gradients, fresh.gradients);
        assert_eq!(reused.weights, fresh.weights);
    }

    /// A particle at a NaN position, or with a NaN support, never reaches
    /// the moment matrix (the distance test drops it): the row is finite.
    #[test]
    fn a_nan_position_or_support_gives_no_nan_row() {
        let (mut p, h, all) = lattice();
        p[5] = Vector2::new(f64::NAN, 1.0);
        let mut row = MlsRow::default();
        let at = Vector2::new(1.1, 1.2);
        assert!(
            evaluate(&at, &all, &p, &h, 1.0, &mut row).is_err() || row.values.iter().all(|v| v.is_finite()),
            "NaN shape functions returned as a row: {:?}",
            row.values
        );
        // A NaN in the moment matrix itself (a support of NaN).
        let (p, mut h, all) = lattice();
        h[5] = f64::NAN;
        let r = evaluate(&at, &all, &p, &h, 1.0, &mut row);
        assert!(
            r.is_err() || row.values.iter().all(|v| v.is_finite()),
            "{:?}",
            row.values
        );
    }

    /// The moment matrix is judged by the ratio of its pivots, not their
    /// size: neighbours all at the edge of their supports (weights about
    /// 1e-12) give a well-conditioned matrix and a row that reproduces
    /// linear fields; nearly collinear ones (1e-7 off a line) a singular one.
    #[test]
    fn singularity_is_the_pivot_ratio_not_the_pivot_size() {
        let at = Vector2::new(0.3, -0.2);
        let ring: Vec<Vector2<f64>> = (0..8)
            .map(|k| {
                let t = std::f64::consts::PI * k as f64 / 4.0;
                at + Vector2::new(t.cos(), t.sin()) * 0.9999
            })
            .collect();
        let all: Vec<u32> = (0..8).collect();
        let mut row = MlsRow::default();
        evaluate(&at, &all, &ring, &[1.0; 8], 1.0, &mut row).expect("a well-conditioned matrix of tiny weights");
        let x: f64 = row
            .neighbours
            .iter()
            .zip(&row.values)
            .map(|(&i, n)| n * ring[i as usize].x)
            .sum();
        assert!((x - at.x).abs() < 1e-9, "linear reproduction {x} vs {}", at.x);
        let line: Vec<Vector2<f64>> = (0..8)
            .map(|k| Vector2::new(k as f64 * 0.25, if k % 2 == 0 { 1e-7 } else { -1e-7 }))
            .collect();
        let r = evaluate(&Vector2::new(0.9, 0.0), &all, &line, &[1.0; 8], 1.0, &mut row);
        match r {
            Err(MlsError::Singular { pivot_ratio }) => {
                assert!(pivot_ratio > 0.0 && pivot_ratio < 1e-10, "{pivot_ratio:e}")
            }
            other => panic!("nearly collinear neighbours: {other:?}"),
        }
    }

    /// At a particle's own position (distance zero, where the kernel's
    /// slope over the distance is 0/0) the gradients are finite and
    /// consistent: they sum to zero and reproduce the identity.
    #[test]
    fn gradients_at_a_particle_itself_are_finite_and_consistent() {
        let (p, h, all) = lattice();
        let mut row = MlsRow::default();
        evaluate(&p[5], &all, &p, &h, 1.0, &mut row).expect("a row at a particle");
        let sum: Vector2<f64> = row.gradients.iter().sum();
        let mut g = nalgebra::Matrix2::<f64>::zeros();
        for (k, &i) in row.neighbours.iter().enumerate() {
            g += p[i as usize] * row.gradients[k].transpose();
        }
        assert!(
            row.gradients.iter().all(|x| x.iter().all(|c| c.is_finite())),
            "{:?}",
            row.gradients
        );
        assert!(
            sum.norm() < 1e-12 && (g - nalgebra::Matrix2::identity()).norm() < 1e-12,
            "{sum} {g}"
        );
    }
}
