//! Constitutive models. The bulk is isotropic elasticity (St. Venant-Kirchhoff
//! in the total Lagrangian step); damage and cohesive laws join here.

pub mod damage;
pub mod elastic;

pub use elastic::Elastic;

use nalgebra::{SMatrix, SVector};

/// Eigen-decomposition of the symmetric part of a small tensor by cyclic
/// Jacobi rotations (exact in one rotation in 2D): values, and unit
/// eigenvectors as columns.
pub fn symmetric_eigen<const D: usize>(e: &SMatrix<f64, D, D>) -> (SVector<f64, D>, SMatrix<f64, D, D>) {
    let mut a = (e + e.transpose()) * 0.5;
    let mut v = SMatrix::<f64, D, D>::identity();
    for _ in 0..12 {
        let mut off = 0.0;
        for p in 0..D {
            for q in p + 1..D {
                off += a[(p, q)] * a[(p, q)];
            }
        }
        if off <= 1e-32 * (a.norm_squared() + 1e-300) {
            break;
        }
        for p in 0..D {
            for q in p + 1..D {
                if a[(p, q)] == 0.0 {
                    continue;
                }
                let theta = 0.5 * (2.0 * a[(p, q)]).atan2(a[(q, q)] - a[(p, p)]);
                let (sn, c) = theta.sin_cos();
                let mut r = SMatrix::<f64, D, D>::identity();
                r[(p, p)] = c;
                r[(q, q)] = c;
                r[(p, q)] = sn;
                r[(q, p)] = -sn;
                a = r.transpose() * a * r;
                v *= r;
            }
        }
    }
    (SVector::from_fn(|k, _| a[(k, k)]), v)
}
