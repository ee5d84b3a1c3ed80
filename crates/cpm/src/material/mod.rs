//! Constitutive models. The bulk is isotropic elasticity (St. Venant-Kirchhoff
//! in the total Lagrangian step); damage and cohesive laws join here.

pub mod damage;
pub mod elastic;

pub use elastic::Elastic;

use nalgebra::{SMatrix, SVector};

/// Eigen-decomposition of the symmetric part of a small tensor: values
/// (largest first in 2D and 3D), and unit eigenvectors as columns. In 2D and
/// 3D by closed forms (they run at every quadrature point of every step
/// under damage; the Jacobi iteration cost 30 % of the 2D step), else by
/// [`jacobi_eigen`].
pub fn symmetric_eigen<const D: usize>(e: &SMatrix<f64, D, D>) -> (SVector<f64, D>, SMatrix<f64, D, D>) {
    let sym = |r: usize, c: usize| 0.5 * (e[(r, c)] + e[(c, r)]);
    if D == 2 {
        let (l, v) = eigen_2d(e[(0, 0)], sym(0, 1), e[(1, 1)]);
        let vecs = SMatrix::<f64, D, D>::from_fn(|r, c| if c == 0 { v[r] } else { [-v[1], v[0]][r] });
        return (SVector::from_fn(|k, _| l[k]), vecs);
    }
    if D == 3 {
        let a = nalgebra::Matrix3::from_fn(sym);
        let (l, v) = eigen_3d(&a);
        return (SVector::from_fn(|k, _| l[k]), SMatrix::from_fn(|r, c| v[(r, c)]));
    }
    jacobi_eigen(e)
}

/// Eigenvalues of the symmetric part of a small tensor (closed forms in 2D and 3D).
pub fn symmetric_eigenvalues<const D: usize>(e: &SMatrix<f64, D, D>) -> SVector<f64, D> {
    if D == 2 {
        let (m, _, r) = mohr(e[(0, 0)], 0.5 * (e[(0, 1)] + e[(1, 0)]), e[(1, 1)]);
        return SVector::from_fn(|k, _| if k == 0 { m + r } else { m - r });
    }
    if D == 3 {
        let (l, _) = eigen_3d(&nalgebra::Matrix3::from_fn(|r, c| 0.5 * (e[(r, c)] + e[(c, r)])));
        return SVector::from_fn(|k, _| l[k]);
    }
    jacobi_eigen(e).0
}

/// Eigenvalues of a symmetric 3x3 matrix, largest first, by the
/// trigonometric solution of the characteristic cubic (Smith 1961; accurate
/// to about sqrt(eps) for a nearly repeated pair, which [`eigen_3d`]
/// refines): with
/// `q = tr A / 3`, `p = sqrt(|A - q I|^2 / 6)` and `r = det((A - q I) / p) / 2`,
/// `lambda = q + 2 p cos((acos r + 2 pi k) / 3)`.
fn eigenvalues_3d(a: &nalgebra::Matrix3<f64>) -> [f64; 3] {
    let off = a[(0, 1)] * a[(0, 1)] + a[(0, 2)] * a[(0, 2)] + a[(1, 2)] * a[(1, 2)];
    let q = a.trace() / 3.0;
    let d = [a[(0, 0)] - q, a[(1, 1)] - q, a[(2, 2)] - q];
    let p2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] + 2.0 * off;
    if p2 == 0.0 {
        return [q; 3];
    }
    if off == 0.0 {
        let mut l = [a[(0, 0)], a[(1, 1)], a[(2, 2)]];
        l.sort_by(|x, y| y.total_cmp(x));
        return l;
    }
    let p = (p2 / 6.0).sqrt();
    let b = (a - nalgebra::Matrix3::identity() * q) / p;
    let r = (0.5 * b.determinant()).clamp(-1.0, 1.0);
    let phi = r.acos() / 3.0;
    let l1 = q + 2.0 * p * phi.cos();
    let l3 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
    [l1, 3.0 * q - l1 - l3, l3]
}

/// The unit vector along the largest cross product of the rows of `m`
/// (a null vector of a rank-2 `m`); `None` when `m` has rank below 2.
fn null_vector(m: &nalgebra::Matrix3<f64>) -> Option<nalgebra::Vector3<f64>> {
    let rows = [m.row(0).transpose(), m.row(1).transpose(), m.row(2).transpose()];
    let c = [
        rows[0].cross(&rows[1]),
        rows[0].cross(&rows[2]),
        rows[1].cross(&rows[2]),
    ];
    let best = c.iter().max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))?;
    let n = best.norm();
    (n > 1e-300).then(|| best / n)
}

/// Eigen-decomposition of a symmetric 3x3 matrix: values largest first, unit
/// eigenvectors as columns (a right-handed basis). The eigenvector of the
/// most separated eigenvalue comes from a cross product of the rows of
/// `A - lambda I`; the other two from the 2x2 problem in the plane normal
/// to it (Eberly's method), so that repeated eigenvalues need no special case.
fn eigen_3d(a: &nalgebra::Matrix3<f64>) -> ([f64; 3], nalgebra::Matrix3<f64>) {
    use nalgebra::{Matrix3, Vector3};
    let l = eigenvalues_3d(a);
    if l[0] == l[2] {
        return (l, Matrix3::identity());
    }
    // Which eigenvalue stands apart decides the method's first vector; the
    // cubic's values are good enough for that.
    // The most separated eigenvalue: the largest or the smallest.
    let first = if l[0] - l[1] >= l[1] - l[2] { 0 } else { 2 };
    let v0 = null_vector(&(a - Matrix3::identity() * l[first])).unwrap_or_else(Vector3::x);
    // An orthonormal basis (u, w) of the plane normal to v0.
    let u = if v0.x.abs() > v0.y.abs() {
        Vector3::new(-v0.z, 0.0, v0.x) / (v0.x * v0.x + v0.z * v0.z).sqrt()
    } else {
        Vector3::new(0.0, v0.z, -v0.y) / (v0.y * v0.y + v0.z * v0.z).sqrt()
    };
    let w = v0.cross(&u);
    let (m00, m01, m11) = (u.dot(&(a * u)), u.dot(&(a * w)), w.dot(&(a * w)));
    // The other two eigenvectors in that plane, from its 2x2 problem:
    // `e` belongs to the larger of the two, its normal to the smaller.
    let (_, e) = eigen_2d(m00, m01, m11);
    let (v_hi, v_lo) = ((u * e[0] + w * e[1]).normalize(), (u * (-e[1]) + w * e[0]).normalize());
    // The values from the vectors (Rayleigh quotients; the pair's from its
    // 2x2 problem), which the cubic's acos gives only to sqrt(eps) when two
    // are close.
    let (pair, _) = eigen_2d(m00, m01, m11);
    let l0 = v0.dot(&(a * v0));
    let (cols, vals) = if first == 0 {
        ([v0, v_hi, v_lo], [l0, pair[0], pair[1]])
    } else {
        ([v_hi, v_lo, v0], [pair[0], pair[1], l0])
    };
    let mut v = Matrix3::from_columns(&cols);
    if v.determinant() < 0.0 {
        v.set_column(2, &(-v.column(2)));
    }
    (vals, v)
}

/// Mohr's circle of `[[a, b], [b, c]]`: centre `m`, half-difference `h =
/// (a - c)/2` and radius `r`; the eigenvalues are `m +- r`.
fn mohr(a: f64, b: f64, c: f64) -> (f64, f64, f64) {
    let (m, h) = (0.5 * (a + c), 0.5 * (a - c));
    (m, h, (h * h + b * b).sqrt())
}

/// `[[a, b], [b, c]]`: eigenvalues (larger first) and the unit eigenvector
/// of the larger, `(h + r, b)` or `(b, r - h)` ([`mohr`]), whichever avoids
/// cancellation.
fn eigen_2d(a: f64, b: f64, c: f64) -> ([f64; 2], [f64; 2]) {
    let (m, h, r) = mohr(a, b, c);
    let v = if r == 0.0 {
        [1.0, 0.0]
    } else if h >= 0.0 {
        [h + r, b]
    } else {
        [b, r - h]
    };
    let n = (v[0] * v[0] + v[1] * v[1]).sqrt();
    ([m + r, m - r], [v[0] / n, v[1] / n])
}

/// Eigen-decomposition of the symmetric part of a small tensor by cyclic
/// Jacobi rotations: values, and unit eigenvectors as columns.
pub fn jacobi_eigen<const D: usize>(e: &SMatrix<f64, D, D>) -> (SVector<f64, D>, SMatrix<f64, D, D>) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix2, Matrix3, Vector3};

    /// Tensors with the awkward cases: diagonal both ways, isotropic,
    /// shear only, a tiny deviator on a large mean, and a spread of others.
    fn samples() -> Vec<Matrix2<f64>> {
        let mut m = vec![
            Matrix2::new(3e-4, 0.0, 0.0, -1e-4),
            Matrix2::new(-1e-4, 0.0, 0.0, 3e-4),
            Matrix2::new(2.0, 0.0, 0.0, 2.0),
            Matrix2::new(0.0, 5e8, 5e8, 0.0),
            Matrix2::new(1.0, 1e-12, 1e-12, 1.0 + 1e-13),
            Matrix2::zeros(),
        ];
        for k in 0..50 {
            let t = k as f64;
            m.push(Matrix2::new(
                (1.3 * t).sin(),
                (0.7 * t).cos(),
                (0.7 * t).cos() + 0.1 * (t).sin(),
                (2.1 * t).sin() * 3.0,
            ));
        }
        m
    }

    #[test]
    fn closed_form_2d_matches_jacobi_and_reconstructs_the_tensor() {
        for a in samples() {
            let sym = (a + a.transpose()) * 0.5;
            let (l, v) = symmetric_eigen(&a);
            let scale = sym.norm().max(1e-300);
            let back = v * Matrix2::from_diagonal(&l) * v.transpose();
            assert!((back - sym).norm() <= 1e-14 * scale, "{a}: {back}");
            assert!((v.transpose() * v - Matrix2::identity()).norm() < 1e-14, "{v}");
            assert!(l[0] >= l[1]);
            let (lj, vj) = jacobi_eigen(&a);
            // The reference itself: Jacobi's vectors rebuild the tensor.
            let jb = vj * Matrix2::from_diagonal(&lj) * vj.transpose();
            assert!((jb - sym).norm() <= 1e-13 * scale, "{a}: {jb}");
            let (hi, lo) = (lj.max(), lj.min());
            assert!((l[0] - hi).abs() <= 1e-14 * scale && (l[1] - lo).abs() <= 1e-14 * scale);
            assert_eq!(symmetric_eigenvalues(&a), l);
        }
    }

    /// Symmetric 3x3 tensors: diagonal, isotropic, two equal eigenvalues
    /// both ways, rank one, pure shear, a tiny deviator on a large mean, and
    /// a spread of others.
    fn samples_3d() -> Vec<Matrix3<f64>> {
        let mut m = vec![
            Matrix3::new(3e-4, 0.0, 0.0, 0.0, -1e-4, 0.0, 0.0, 0.0, 2e-4),
            Matrix3::identity() * 2.0,
            Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 3.0),
            Matrix3::new(2.0, 1.0, 0.0, 1.0, 2.0, 0.0, 0.0, 0.0, 1.0),
            Matrix3::new(1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0, 1.0),
            Matrix3::new(0.0, 5e8, 0.0, 5e8, 0.0, 0.0, 0.0, 0.0, 0.0),
            Matrix3::identity() + Matrix3::new(0.0, 1e-12, 0.0, 1e-12, 1e-13, 0.0, 0.0, 0.0, -1e-13),
            Matrix3::zeros(),
            // A separated eigenvector along x.
            Matrix3::new(1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.1),
        ];
        // Nearly repeated pairs, on top and at the bottom, in a rotated
        // basis: the vector that the method takes first must be the
        // separated one's.
        let (c, s) = (0.6f64, 0.8f64);
        let r = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0) * Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c);
        for d in [[1.0 + 1e-9, 1.0, 0.5], [2.0, 1.0 + 1e-9, 1.0]] {
            m.push(r * Matrix3::from_diagonal(&Vector3::from(d)) * r.transpose());
        }
        for k in 0..200 {
            let t = k as f64;
            let b = Matrix3::from_fn(|r, c| ((1.3 + r as f64) * t + 0.7 * c as f64).sin() * (1.0 + (0.1 * t).cos()));
            m.push((b + b.transpose()) * 0.5);
        }
        m
    }

    #[test]
    fn closed_form_3d_matches_jacobi_and_reconstructs_the_tensor() {
        let mut worst = (0.0f64, 0.0f64);
        for a in samples_3d() {
            let scale = a.norm().max(1e-300);
            let (l, v) = symmetric_eigen(&a);
            let back = v * Matrix3::from_diagonal(&l) * v.transpose();
            worst.0 = worst.0.max((back - a).norm() / scale);
            assert!((back - a).norm() <= 1e-12 * scale, "{a}: {back}");
            assert!((v.transpose() * v - Matrix3::identity()).norm() < 1e-12, "{a}: {v}");
            assert!(v.determinant() > 0.0, "a right-handed basis: {v}");
            assert!(l[0] >= l[1] && l[1] >= l[2], "{l}");
            let (lj, vj) = jacobi_eigen(&a);
            let jb = vj * Matrix3::from_diagonal(&lj) * vj.transpose();
            assert!((jb - a).norm() <= 1e-12 * scale, "{a}: {jb}");
            let mut lj: Vec<f64> = lj.iter().copied().collect();
            lj.sort_by(|x, y| y.total_cmp(x));
            for k in 0..3 {
                worst.1 = worst.1.max((l[k] - lj[k]).abs() / scale);
                assert!((l[k] - lj[k]).abs() <= 1e-12 * scale, "{a}: {l} vs {lj:?}");
            }
            assert_eq!(symmetric_eigenvalues(&a), l);
            // The cubic alone: to about sqrt(eps) (a nearly repeated pair).
            let cubic = eigenvalues_3d(&((a + a.transpose()) * 0.5));
            for k in 0..3 {
                assert!((cubic[k] - lj[k]).abs() <= 1e-7 * scale, "{a}: {cubic:?} vs {lj:?}");
            }
        }
        println!(
            "3x3 closed form: reconstruction {:.1e}, against Jacobi {:.1e}",
            worst.0, worst.1
        );
    }

    #[test]
    fn jacobi_handles_three_dimensions() {
        let a = Matrix3::new(4.0, 1.0, 0.5, 1.0, 3.0, 0.2, 0.5, 0.2, 1.0);
        let (l, v) = symmetric_eigen(&a);
        let back = v * Matrix3::from_diagonal(&l) * v.transpose();
        assert!((back - a).norm() < 1e-12);
        assert!((l.sum() - a.trace()).abs() < 1e-12);
    }
}
