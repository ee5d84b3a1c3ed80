//! Isotropic linear elasticity in tensor form (no Voigt notation), valid for
//! any dimension: `S = lambda tr(E) I + 2 mu E`.

use crate::stochastic::Distribution;
use nalgebra::SMatrix;

/// 2D kinematic assumption.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plane {
    /// Plane strain (default).
    Strain,
    /// Plane stress.
    Stress,
}

/// `[material]`.
#[derive(Debug, Clone)]
pub struct Material {
    /// Mass density (kg/m^3).
    pub density: f64,
    /// Nominal Young's modulus (Pa): the mean (Weibull: the scale).
    pub youngs_modulus: f64,
    /// Young's modulus per particle (a quadrature point takes its nearest
    /// particle's).
    pub youngs_modulus_distribution: Distribution,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
    /// Plane strain or plane stress.
    pub plane: Plane,
}

/// Isotropic elastic constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Elastic {
    /// First Lamé constant as used in the model's dimension (Pa); for plane
    /// stress the reduced `2 lambda mu / (lambda + 2 mu)`.
    pub lambda: f64,
    /// Shear modulus (Pa).
    pub mu: f64,
    /// Mass density (kg/m^3).
    pub density: f64,
    /// Young's modulus (Pa).
    pub youngs_modulus: f64,
    /// Poisson's ratio.
    pub poisson_ratio: f64,
}

impl Elastic {
    /// Constants of a case's material for a `dimension`-D model.
    pub fn new(m: &Material, dimension: usize) -> Self {
        let mut c = Elastic::isotropic(m.youngs_modulus, m.poisson_ratio, m.density);
        if dimension == 2 && m.plane == Plane::Stress {
            c.lambda = 2.0 * c.lambda * c.mu / (c.lambda + 2.0 * c.mu);
        }
        c
    }

    /// The constants of a 3D (or plane-strain) body from Young's modulus
    /// (Pa), Poisson's ratio and the density (kg/m^3).
    pub fn isotropic(youngs_modulus: f64, poisson_ratio: f64, density: f64) -> Self {
        let (e, nu) = (youngs_modulus, poisson_ratio);
        Elastic {
            lambda: e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
            mu: e / (2.0 * (1.0 + nu)),
            density,
            youngs_modulus: e,
            poisson_ratio: nu,
        }
    }

    /// Stress from strain: `lambda tr(E) I + 2 mu E` (2nd Piola-Kirchhoff
    /// from Green-Lagrange, or Cauchy from small strain).
    #[inline]
    pub fn stress<const D: usize>(&self, e: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
        let mut s = e * (2.0 * self.mu);
        let tr = self.lambda * e.trace();
        for k in 0..D {
            s[(k, k)] += tr;
        }
        s
    }

    /// Strain energy density `S : E / 2` (J/m^3).
    #[inline]
    pub fn energy_density<const D: usize>(&self, e: &SMatrix<f64, D, D>) -> f64 {
        0.5 * self.lambda * e.trace().powi(2) + self.mu * e.component_mul(e).sum()
    }

    /// Dilatational (P-wave) speed of the model, `sqrt((lambda + 2 mu)/rho)` (m/s).
    pub fn dilatational_speed(&self) -> f64 {
        ((self.lambda + 2.0 * self.mu) / self.density).sqrt()
    }

    /// Bar speed `sqrt(E/rho)` (m/s).
    pub fn bar_speed(&self) -> f64 {
        (self.youngs_modulus / self.density).sqrt()
    }

    /// Shear wave speed `sqrt(mu/rho)` (m/s).
    pub fn shear_speed(&self) -> f64 {
        (self.mu / self.density).sqrt()
    }

    /// Rayleigh (surface wave) speed of the model (m/s): the root `c < c_s`
    /// of `(2 - c^2/c_s^2)^2 = 4 sqrt(1 - c^2/c_s^2) sqrt(1 - c^2/c_d^2)`,
    /// found by bisection.
    pub fn rayleigh_speed(&self) -> f64 {
        let k2 = (self.shear_speed() / self.dilatational_speed()).powi(2);
        let f = |x: f64| (2.0 - x * x).powi(2) - 4.0 * (1.0 - x * x).sqrt() * (1.0 - x * x * k2).sqrt();
        // f < 0 just above 0 and f(1) = 1 > 0.
        let (mut lo, mut hi) = (1e-3, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if f(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi) * self.shear_speed()
    }
}

#[cfg(test)]
mod tests {
    use super::{Elastic, Material, Plane};
    use crate::stochastic::Distribution;
    use nalgebra::{Matrix2, Matrix3};

    fn material(plane: Plane) -> Material {
        Material {
            density: 2500.0,
            youngs_modulus: 70e9,
            youngs_modulus_distribution: Distribution::Constant(70e9),
            poisson_ratio: 0.25,
            plane,
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1.0)
    }

    #[test]
    fn uniaxial_stress_and_shear_give_youngs_modulus_and_the_shear_modulus() {
        let (e, nu, eps) = (70e9, 0.25, 1e-3);
        // 3D: the strain of uniaxial stress gives sigma_xx = E eps alone.
        let c3 = Elastic::new(&material(Plane::Stress), 3);
        let s = c3.stress(&Matrix3::from_diagonal(&[eps, -nu * eps, -nu * eps].into()));
        assert!(
            close(s[(0, 0)], e * eps) && s[(1, 1)].abs() < 1e-6 && s[(2, 2)].abs() < 1e-6,
            "{s}"
        );
        assert_eq!(
            c3,
            Elastic::isotropic(e, nu, 2500.0),
            "plane stress means nothing in 3D"
        );
        // Plane stress: the same in 2D.
        let ps = Elastic::new(&material(Plane::Stress), 2);
        let s = ps.stress(&Matrix2::from_diagonal(&[eps, -nu * eps].into()));
        assert!(close(s[(0, 0)], e * eps) && s[(1, 1)].abs() < 1e-6, "{s}");
        // Plane strain: no transverse strain, sigma_yy = nu / (1 - nu) sigma_xx.
        let pe = Elastic::new(&material(Plane::Strain), 2);
        let s = pe.stress(&Matrix2::from_diagonal(&[eps, 0.0].into()));
        let m = e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
        assert!(
            close(s[(0, 0)], m * eps) && close(s[(1, 1)], nu / (1.0 - nu) * m * eps),
            "{s}"
        );
        // Shear: sigma_xy = 2 mu e_xy with mu = E / (2 (1 + nu)) in every case.
        for c in [ps, pe] {
            let s = c.stress(&Matrix2::new(0.0, eps, eps, 0.0));
            assert!(close(s[(0, 1)], e / (1.0 + nu) * eps) && close(s[(1, 0)], s[(0, 1)]) && s[(0, 0)] == 0.0);
        }
    }

    #[test]
    fn the_energy_density_is_half_stress_times_strain() {
        let c = Elastic::new(&material(Plane::Strain), 2);
        let strains = [
            Matrix2::new(1e-3, 2e-4, 2e-4, -5e-4),
            Matrix2::new(-3e-4, -1e-4, -1e-4, 7e-4),
        ];
        for e in strains {
            let w = c.energy_density(&e);
            let half = 0.5 * c.stress(&e).component_mul(&e).sum();
            assert!(close(w, half) && w > 0.0, "{w} against {half}");
        }
        let c3 = Elastic::new(&material(Plane::Strain), 3);
        let e = Matrix3::new(1e-3, 1e-4, 0.0, 1e-4, -2e-4, 3e-4, 0.0, 3e-4, 5e-4);
        assert!(close(
            c3.energy_density(&e),
            0.5 * c3.stress(&e).component_mul(&e).sum()
        ));
    }

    #[test]
    fn wave_speeds_follow_from_the_constants() {
        let (e, nu, rho) = (70e9_f64, 0.25, 2500.0);
        let pe = Elastic::new(&material(Plane::Strain), 2);
        let ps = Elastic::new(&material(Plane::Stress), 2);
        assert!(close(pe.bar_speed(), (e / rho).sqrt()) && close(ps.bar_speed(), pe.bar_speed()));
        assert!(close(pe.shear_speed(), (e / (2.0 * (1.0 + nu)) / rho).sqrt()));
        assert!(close(ps.shear_speed(), pe.shear_speed()));
        // Plane strain (and 3D): E (1 - nu) / ((1 + nu) (1 - 2 nu)); plane
        // stress: the plate modulus E / (1 - nu^2).
        assert!(close(
            pe.dilatational_speed(),
            (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu)) / rho).sqrt()
        ));
        assert!(close(ps.dilatational_speed(), (e / (1.0 - nu * nu) / rho).sqrt()));
    }

    fn elastic(e: f64, nu: f64) -> Elastic {
        let mu = e / (2.0 * (1.0 + nu));
        let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        Elastic {
            lambda,
            mu,
            density: 2450.0,
            youngs_modulus: e,
            poisson_ratio: nu,
        }
    }

    #[test]
    fn rayleigh_speed_solves_the_rayleigh_equation() {
        // nu = 1/4 (lambda = mu): c_R / c_s = sqrt(2 - 2/sqrt(3)), the textbook root.
        let m = elastic(32e9, 0.25);
        let exact = (2.0 - 2.0 / 3f64.sqrt()).sqrt();
        assert!((m.rayleigh_speed() / m.shear_speed() - exact).abs() < 1e-12);
        // B9's glass in plane stress (c_d^2 / c_s^2 = 2.5): 2111.66 m/s
        // (checked by hand: (2 - x^2)^2 = 4 sqrt(1 - x^2) sqrt(1 - 0.4 x^2)
        // at x = 0.90518); BENCHMARKS.md's "about 2119" is Viktorov's
        // approximation (0.862 + 1.14 nu) / (1 + nu) c_s.
        let mut b9 = elastic(32e9, 0.2);
        b9.lambda = 2.0 * b9.lambda * b9.mu / (b9.lambda + 2.0 * b9.mu);
        let c = b9.rayleigh_speed();
        assert!((c - 2111.66).abs() < 0.05, "{c}");
        let viktorov = (0.862 + 1.14 * 0.2) / 1.2 * b9.shear_speed();
        assert!((c / viktorov - 1.0).abs() < 0.005, "{c} against {viktorov}");
    }
}
