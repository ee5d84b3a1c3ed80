//! Bulk scalar damage (MODEL.md 4.1): Mazars-type softening driven by the
//! positive principal strains, and its tangent for the stability analysis.

use super::Elastic;
use crate::stochastic::Distribution;
use nalgebra::{SMatrix, SVector};

/// `[damage]`: bulk scalar damage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Damage {
    /// Elastic bulk.
    None,
    /// Mazars-type exponential softening (MODEL.md 4.1).
    Mazars {
        /// Residual parameter.
        a: f64,
        /// Exponent.
        b: f64,
        /// Nominal damage threshold strain (the mean; Weibull: the scale).
        eps0: f64,
        /// Threshold strain per particle.
        eps0_distribution: Distribution,
    },
}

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

impl Tangent<2> {
    /// The least stable normal in closed form (docs/fracture.md, "The
    /// stability criterion in closed form"): `min_n det Q(n)` and a normal
    /// that attains it, given the strain `e` the tangent was formed at.
    ///
    /// With `A = along n (x) n + diagonal I` and, while loading,
    /// `Q = A - (sigma0 n) (x) (dd n)`: `det Q = det A (1 - b . A^-1 a)`
    /// with `det A = diagonal (diagonal + along)` independent of `n`, so the
    /// least stable normal maximises `F(n) = b . a - r (b . n)(a . n)`,
    /// `r = along / (diagonal + along)`, and `det Q = (diagonal + along)
    /// (diagonal - F)`. `sigma0` and `dd` are coaxial with the strain
    /// (Mazars), so in its principal frame `F` is a quadratic in `x = n_1^2`
    /// on [0, 1]: its maximum is at an end or at the vertex. Of the two
    /// mirror normals `(+-sqrt(x), sqrt(1 - x))` it returns the one with
    /// the `+` sign; both are equally critical.
    pub fn least_stable(&self, e: &SMatrix<f64, 2, 2>) -> (f64, SVector<f64, 2>) {
        let (_, vecs) = super::symmetric_eigen(e);
        let (v1, v2) = (vecs.column(0).into_owned(), vecs.column(1).into_owned());
        let scale = self.diagonal + self.along;
        let Some((sigma0, dd)) = &self.loading else {
            // Unloading: Q = A, positive definite; every normal alike.
            return (self.diagonal * scale, v1);
        };
        let (s1, s2) = (v1.dot(&(sigma0 * v1)), v2.dot(&(sigma0 * v2)));
        let (g1, g2) = (v1.dot(&(dd * v1)), v2.dot(&(dd * v2)));
        let r = self.along / scale;
        // F(x) = c0 + c1 x + c2 x^2, x = (n . v1)^2.
        let c2 = -r * (g1 - g2) * (s1 - s2);
        let c1 = (g1 * s1 - g2 * s2) - r * (g2 * (s1 - s2) + s2 * (g1 - g2));
        let c0 = g2 * s2 * (1.0 - r);
        let f = |x: f64| c0 + x * (c1 + x * c2);
        let mut best = if f(1.0) > f(0.0) { 1.0 } else { 0.0 };
        if c2 < 0.0 {
            let vertex = -c1 / (2.0 * c2);
            if vertex > 0.0 && vertex < 1.0 && f(vertex) > f(best) {
                best = vertex;
            }
        }
        let n = v1 * best.sqrt() + v2 * (1.0 - best).sqrt();
        (scale * (self.diagonal - f(best)), n)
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

    /// The closed form against a fine scan of `det Q(n)` over 20 000
    /// normals, on random loading strain states of Mazars softening with
    /// Poisson coupling: the same minimum (to 1e-6 of the tangent's scale
    /// squared) and a normal within a degree of one of the two mirror
    /// minimisers; and the same verdict (stable or not) in every state.
    #[test]
    fn the_least_stable_normal_in_closed_form_is_that_of_a_fine_scan() {
        let (e_mod, nu) = (275e9, 0.3);
        let mu = e_mod / (2.0 * (1.0 + nu));
        let lambda3 = e_mod * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let mat = Elastic {
            lambda: 2.0 * lambda3 * mu / (lambda3 + 2.0 * mu),
            mu,
            density: 2750.0,
            youngs_modulus: e_mod,
            poisson_ratio: nu,
        };
        let m = Mazars {
            a: 1.0,
            b: 3000.0,
            eps0: 1.09e-3,
        };
        let mut seed = 12345u64;
        let mut uniform = || {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let (mut unstable, mut inclined) = (0, 0);
        for _ in 0..300 {
            // Principal strains from -0.5 to 3 eps0, either order, rotated.
            let (a, b) = (m.eps0 * (3.5 * uniform() - 0.5), m.eps0 * (3.5 * uniform() - 0.5));
            let th = std::f64::consts::PI * uniform();
            let (c, s) = (th.cos(), th.sin());
            let rot = Matrix2::new(c, -s, s, c);
            let e = rot * Matrix2::new(a, 0.0, 0.0, b) * rot.transpose();
            let eff = m.effective(&e);
            // Loading from a history just below the current effective strain.
            let t = m.tangent(&mat, &e, eff, 0.99 * eff.0);
            let (det, n) = t.least_stable(&e);
            let scan = 20_000;
            let (mut best, mut th_best) = (f64::INFINITY, 0.0);
            for k in 0..scan {
                let th = std::f64::consts::PI * k as f64 / scan as f64;
                let v = t.acoustic(&nalgebra::Vector2::new(th.cos(), th.sin())).determinant();
                if v < best {
                    best = v;
                    th_best = th;
                }
            }
            let unit = (t.diagonal + t.along).powi(2);
            assert!(
                (det - best).abs() <= 1e-6 * unit,
                "strains {a:e}, {b:e}: closed form {det:e}, scan {best:e}"
            );
            assert!(
                (t.acoustic(&n).determinant() - det).abs() <= 1e-9 * unit,
                "the normal does not attain the minimum"
            );
            assert_eq!(det <= 0.0, best <= 0.0, "strains {a:e}, {b:e}: verdicts differ");
            // Within a degree of the scan's normal or of its mirror about
            // the first principal direction (the same x = (n . v1)^2).
            let ns = nalgebra::Vector2::new(th_best.cos(), th_best.sin());
            let vecs = super::super::symmetric_eigen(&e).1;
            let v1 = vecs.column(0).into_owned();
            // Of the two mirror normals, the documented one: `+` on both
            // principal directions (the choice sets the crack's direction).
            let v2 = vecs.column(1).into_owned();
            assert!(
                n.dot(&v1) >= 0.0 && n.dot(&v2) >= 0.0,
                "not the documented mirror: {n:?}"
            );
            let mirror = v1 * (2.0 * ns.dot(&v1)) - ns;
            let angle = |u: &nalgebra::Vector2<f64>| u.dot(&n).abs().min(1.0).acos().to_degrees();
            // A flat minimum (the loading part vanishing) leaves the normal free.
            if (best - t.diagonal * (t.diagonal + t.along)).abs() > 1e-6 * unit {
                assert!(
                    angle(&ns).min(angle(&mirror)) < 1.0,
                    "strains {a:e}, {b:e}: closed-form normal {n:?}, scan {ns:?}"
                );
            }
            if det <= 0.0 {
                unstable += 1;
                let off = n.dot(&v1).abs().min(1.0).acos().to_degrees();
                if off > 5.0 {
                    inclined += 1;
                }
            }
        }
        println!("{unstable} of 300 states unstable, {inclined} of them with normals inclined by over 5 degrees");
        assert!(
            unstable > 30 && inclined > 10,
            "{unstable} unstable, {inclined} inclined: the states do not test the vertex"
        );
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

    /// With a residual parameter `a < 1` the `(1 - a) eps0 / kappa` term
    /// counts (with `a = 1` it vanishes): the damage against its closed
    /// form, the slope against a central difference, and the cap.
    #[test]
    fn damage_with_a_residual_term_its_slope_and_its_cap() {
        let m = Mazars {
            a: 0.9,
            b: 2000.0,
            eps0: 1e-4,
        };
        for k in [1.2e-4f64, 5e-4, 2e-3] {
            let closed = 1.0 - 0.1 * 1e-4 / k - 0.9 * (-2000.0 * (k - 1e-4)).exp();
            assert!((m.damage(k) - closed).abs() < 1e-15, "damage at {k}");
            let h = 1e-10;
            let fd = (m.damage(k + h) - m.damage(k - h)) / (2.0 * h);
            assert!(
                (fd - m.slope(k)).abs() < 1e-6 * m.slope(k),
                "slope at {k}: {fd} against {}",
                m.slope(k)
            );
        }
        // At the threshold itself: no damage and no slope.
        assert_eq!(m.damage(1e-4), 0.0);
        assert_eq!(m.slope(1e-4), 0.0);
        // Far past it the damage is capped and the slope is zero.
        assert_eq!(m.damage(1e4 * 1e-4), MAX_DAMAGE);
        assert_eq!(m.slope(1e4 * 1e-4), 0.0);
        assert!(m.slope(2e-3) > 0.0);
    }

    /// The derivative of the effective strain is its gradient: a central
    /// difference along symmetric perturbations, with both principal
    /// strains positive, one, and none (zero derivative).
    #[test]
    fn the_effective_strain_derivative_is_its_gradient() {
        let m = law();
        for e in [
            Matrix2::new(3e-4, 1e-4, 1e-4, 2e-4),
            Matrix2::new(1e-4, 2e-5, 2e-5, -3e-4),
            Matrix2::new(-1e-4, 1e-5, 1e-5, -2e-4),
        ] {
            let (eff, d) = m.effective(&e);
            for (i, j) in [(0, 0), (1, 1), (0, 1)] {
                let mut de = Matrix2::zeros();
                de[(i, j)] = 1.0;
                de[(j, i)] = 1.0;
                let h = 1e-9;
                let fd = (m.equivalent(&(e + de * h)) - m.equivalent(&(e - de * h))) / (2.0 * h);
                let analytic = d.component_mul(&de).sum();
                assert!(
                    (fd - analytic).abs() < 1e-6,
                    "{e} along ({i}, {j}): {fd} against {analytic}"
                );
            }
            if eff == 0.0 {
                assert_eq!(d, Matrix2::zeros());
            }
        }
    }

    /// The tangent's parts: while loading (effective strain at or above the
    /// history) the damaged moduli of the effective strain and the loading
    /// term; unloading (history above it) the secant at the history and no
    /// loading term; the acoustic tensor from them, as its formula says.
    #[test]
    fn the_tangent_loads_at_the_effective_strain_and_unloads_at_the_history() {
        let mat = Elastic {
            lambda: 0.5e9,
            mu: 1e9,
            density: 1.0,
            youngs_modulus: 2.5e9,
            poisson_ratio: 0.25,
        };
        let m = Mazars {
            a: 0.9,
            b: 2000.0,
            eps0: 1e-4,
        };
        let e = Matrix2::new(3e-4, 5e-5, 5e-5, 1e-4);
        let eff = m.effective(&e);
        let loading = m.tangent(&mat, &e, eff, 0.5 * eff.0);
        let d = m.damage(eff.0);
        assert!(d > 0.1);
        assert!((loading.along - (1.0 - d) * 1.5e9).abs() < 1e-6);
        assert!((loading.diagonal - (1.0 - d) * 1e9).abs() < 1e-6);
        let (sigma0, dd) = loading.loading.expect("loading");
        assert_eq!(sigma0, mat.stress(&e));
        assert_eq!(dd, eff.1 * m.slope(eff.0));
        let n = nalgebra::Vector2::new(0.8, 0.6);
        let q = (n * n.transpose()) * loading.along + Matrix2::identity() * loading.diagonal
            - (sigma0 * n) * (dd * n).transpose();
        assert!((loading.acoustic(&n) - q).norm() < 1e-6 * q.norm());
        assert_eq!(m.acoustic(&mat, &e, 0.5 * eff.0, &n), loading.acoustic(&n));
        // Unloading from a larger history.
        let kappa = 2.0 * eff.0;
        let unloading = m.tangent(&mat, &e, eff, kappa);
        let dk = m.damage(kappa);
        assert!(unloading.loading.is_none());
        assert!((unloading.along - (1.0 - dk) * 1.5e9).abs() < 1e-6);
        assert!((unloading.diagonal - (1.0 - dk) * 1e9).abs() < 1e-6);
        // At the history itself it loads; at zero strain it does not.
        assert!(m.tangent(&mat, &e, eff, eff.0).loading.is_some());
        let zero = Matrix2::zeros();
        assert!(m.tangent(&mat, &zero, m.effective(&zero), 0.0).loading.is_none());
    }
}
