//! Isotropic linear elasticity in tensor form (no Voigt notation), valid for
//! any dimension: `S = lambda tr(E) I + 2 mu E`.

use crate::case::{Material, Plane};
use nalgebra::SMatrix;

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
        let (e, nu) = (m.youngs_modulus, m.poisson_ratio);
        let mu = e / (2.0 * (1.0 + nu));
        let lambda3 = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
        let lambda = if dimension == 2 && m.plane == Plane::Stress {
            2.0 * lambda3 * mu / (lambda3 + 2.0 * mu)
        } else {
            lambda3
        };
        Elastic {
            lambda,
            mu,
            density: m.density,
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
}
