//! Bulk scalar damage (MODEL.md 4.1): Mazars-type softening driven by the
//! positive principal strains, and its tangent for the stability analysis.

use super::Elastic;
use nalgebra::{SMatrix, SVector};

/// Damage is capped below 1 so the bulk keeps a trace of stiffness.
pub const MAX_DAMAGE: f64 = 0.9999;

/// Mazars parameters.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mazars {
    /// Residual parameter.
    pub a: f64,
    /// Exponent.
    pub b: f64,
    /// Threshold strain.
    pub eps0: f64,
}

impl Mazars {
    /// Effective strain `sqrt(sum <eps_j>_+^2)` and its derivative
    /// `sum (<eps_j>_+ / eps~) p_j (x) p_j` (zero when `eps~ = 0`).
    pub fn effective<const D: usize>(&self, e: &SMatrix<f64, D, D>) -> (f64, SMatrix<f64, D, D>) {
        let (vals, vecs) = super::symmetric_eigen(e);
        let eff = (0..D).map(|k| vals[k].max(0.0).powi(2)).sum::<f64>().sqrt();
        let mut d = SMatrix::<f64, D, D>::zeros();
        if eff > 0.0 {
            for k in 0..D {
                if vals[k] > 0.0 {
                    let p = vecs.column(k);
                    d += p * p.transpose() * (vals[k] / eff);
                }
            }
        }
        (eff, d)
    }

    /// Effective strain alone (what the damage update needs at every point
    /// and step; [`Mazars::effective`] adds the derivative).
    pub fn equivalent<const D: usize>(&self, e: &SMatrix<f64, D, D>) -> f64 {
        let vals = super::symmetric_eigenvalues(e);
        (0..D).map(|k| vals[k].max(0.0).powi(2)).sum::<f64>().sqrt()
    }

    /// Damage for the history variable `kappa`.
    pub fn damage(&self, kappa: f64) -> f64 {
        if kappa <= self.eps0 {
            return 0.0;
        }
        let d = 1.0 - (1.0 - self.a) * self.eps0 / kappa - self.a * (-self.b * (kappa - self.eps0)).exp();
        d.clamp(0.0, MAX_DAMAGE)
    }

    /// `dD/dkappa` (0 below the threshold or at the cap).
    pub fn slope(&self, kappa: f64) -> f64 {
        if kappa <= self.eps0 || self.damage(kappa) >= MAX_DAMAGE {
            return 0.0;
        }
        (1.0 - self.a) * self.eps0 / (kappa * kappa) + self.a * self.b * (-self.b * (kappa - self.eps0)).exp()
    }

    /// Acoustic tensor `Q(n) = n . C_t . n` of the tangent
    /// `C_t = (1 - D) C - (C : eps) (x) dD/deps` at strain `e`, history
    /// `kappa` (loading when `eps~(e) >= kappa`).
    pub fn acoustic<const D: usize>(
        &self,
        mat: &Elastic,
        e: &SMatrix<f64, D, D>,
        kappa: f64,
        n: &SVector<f64, D>,
    ) -> SMatrix<f64, D, D> {
        self.tangent(mat, e, self.effective(e), kappa).acoustic(n)
    }

    /// The normal-independent parts of the tangent at strain `e` (with its
    /// effective strain and derivative) and history `kappa`: a scan over
    /// normals evaluates them once.
    pub fn tangent<const D: usize>(
        &self,
        mat: &Elastic,
        e: &SMatrix<f64, D, D>,
        (eff, deff): (f64, SMatrix<f64, D, D>),
        kappa: f64,
    ) -> Tangent<D> {
        let k = kappa.max(eff);
        let d = self.damage(k);
        Tangent {
            along: (1.0 - d) * (mat.lambda + mat.mu),
            diagonal: (1.0 - d) * mat.mu,
            loading: (eff >= kappa && eff > 0.0).then(|| (mat.stress(e), deff * self.slope(k))),
        }
    }
}

/// The damage tangent `C_t = (1 - D) C - (C : eps) (x) dD/deps` in the
/// parts its acoustic tensor needs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tangent<const D: usize> {
    /// `(1 - D)(lambda + mu)`, the factor of `n (x) n`.
    pub along: f64,
    /// `(1 - D) mu`, the factor of the identity.
    pub diagonal: f64,
    /// While loading: the undamaged stress `C : eps` and `dD/deps`.
    pub loading: Option<(SMatrix<f64, D, D>, SMatrix<f64, D, D>)>,
}

impl<const D: usize> Tangent<D> {
    /// Acoustic tensor `Q(n) = n . C_t . n`. Unloading it is the secant
    /// `(1 - D)((lambda + mu) n (x) n + mu I)`, positive definite for
    /// `D < 1`: only a loading point can lose stability.
    #[inline]
    pub fn acoustic(&self, n: &SVector<f64, D>) -> SMatrix<f64, D, D> {
        let mut q = (n * n.transpose()) * self.along;
        for i in 0..D {
            q[(i, i)] += self.diagonal;
        }
        if let Some((sigma0, dd)) = &self.loading {
            q -= (sigma0 * n) * (dd * n).transpose();
        }
        q
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Matrix2;

    fn law() -> Mazars {
        Mazars {
            a: 1.0,
            b: 5000.0,
            eps0: 1e-4,
        }
    }

    #[test]
    fn damage_grows_from_the_threshold_and_its_slope_matches() {
        let m = law();
        assert_eq!(m.damage(0.5e-4), 0.0);
        for k in [1.5e-4, 3e-4, 6e-4] {
            let h = 1e-9;
            let fd = (m.damage(k + h) - m.damage(k - h)) / (2.0 * h);
            assert!((fd - m.slope(k)).abs() < 1e-6 * m.slope(k), "slope at {k}");
            assert!(m.damage(k) > 0.0 && m.damage(k) < 1.0);
        }
    }

    #[test]
    fn effective_strain_uses_positive_principal_strains() {
        let m = law();
        let (eff, _) = m.effective(&Matrix2::new(3e-4, 0.0, 0.0, -1e-4));
        assert!((eff - 3e-4).abs() < 1e-18);
        let (eff2, _) = m.effective(&Matrix2::new(1e-4, 1e-4, 1e-4, 1e-4));
        assert!((eff2 - 2e-4).abs() < 1e-16, "{eff2}");
        for e in [
            Matrix2::new(3e-4, 0.0, 0.0, -1e-4),
            Matrix2::new(1e-4, 2e-5, 2e-5, -3e-4),
        ] {
            assert_eq!(m.equivalent(&e), m.effective(&e).0);
        }
    }

    #[test]
    fn uniaxial_softening_loses_stability_normal_to_the_load() {
        let mat = Elastic {
            lambda: 0.0,
            mu: 1e9,
            density: 1.0,
            youngs_modulus: 2e9,
            poisson_ratio: 0.0,
        };
        let m = law();
        // Before the threshold the acoustic tensor is positive definite.
        let e = Matrix2::new(0.5e-4, 0.0, 0.0, 0.0);
        let nx = nalgebra::Vector2::new(1.0, 0.0);
        assert!(m.acoustic(&mat, &e, 0.0, &nx).determinant() > 0.0);
        // Deep in softening, along x: det Q(x) < 0.
        let e = Matrix2::new(4e-4, 0.0, 0.0, 0.0);
        assert!(m.acoustic(&mat, &e, 4e-4, &nx).determinant() < 0.0);
    }
}
