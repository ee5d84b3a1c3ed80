//! The stable time step from the largest eigenvalue of `M^-1 K`.

use super::deterministic_sum;
use super::step::{internal_force, stress_pass, Kinematics};
use crate::dim::{Dim, Dimension};
use crate::model::Model;
use crate::stochastic::{uniform, STREAM_POWER_ITERATION};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Result of the eigenvalue estimate.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct CriticalStep {
    /// `2 / sqrt(lambda_max)` (s).
    pub dt_critical: f64,
    /// Largest eigenvalue of `M^-1 K` found (1/s^2).
    pub lambda_max: f64,
    /// Power iterations used.
    pub iterations: usize,
    /// Relative change of the estimate in the last iteration.
    pub last_change: f64,
    /// The simple estimate `spacing / c_d` for comparison (s).
    pub spacing_over_wave_speed: f64,
    /// The bulk estimate before the fracture limits (s).
    pub dt_bulk: f64,
    /// The limit from the cohesive contact penalty (s; infinite without fracture).
    pub dt_penalty: f64,
}

/// Power iteration (Rayleigh quotient in the mass inner product) on the
/// linearised stiffness at the reference state. Stops when the estimate
/// changes by less than `tol` relative, or after `max_iter`.
pub fn critical_time_step<const D: usize>(model: &Model<D>, max_iter: usize, tol: f64) -> CriticalStep
where
    Dim: Dimension<D>,
{
    let n = model.particles.len();
    let mass = &model.particles.mass;
    let damage = vec![0.0; model.quadrature.len()];
    let mut pk1 = vec![SMatrix::<f64, D, D>::zeros(); model.quadrature.len()];
    let mut x: Vec<SVector<f64, D>> = (0..n)
        .map(|i| {
            SVector::from_fn(|k, _| uniform(model.seed, STREAM_POWER_ITERATION, model.particles.id[i], k as u64) - 0.5)
        })
        .collect();
    let mut kx = vec![SVector::<f64, D>::zeros(); n];
    let mut lambda = 0.0;
    let mut change = f64::INFINITY;
    let mut iterations = 0;
    for it in 0..max_iter {
        iterations = it + 1;
        stress_pass(model, &x, None, &damage, &mut pk1, None, None, Kinematics::Linear);
        kx.par_iter_mut()
            .enumerate()
            .for_each(|(i, f)| *f = internal_force(model, &pk1, i));
        let xkx = deterministic_sum(n, |i| x[i].dot(&kx[i]));
        let xmx = deterministic_sum(n, |i| mass[i] * x[i].norm_squared());
        let new = xkx / xmx;
        change = ((new - lambda) / new).abs();
        lambda = new;
        // x <- M^-1 K x, normalised in the mass norm.
        let y: Vec<SVector<f64, D>> = (0..n).map(|i| kx[i] / mass[i]).collect();
        let norm = deterministic_sum(n, |i| mass[i] * y[i].norm_squared()).sqrt();
        if norm.is_nan() || norm <= 0.0 {
            break;
        }
        x = y.into_iter().map(|v| v / norm).collect();
        if change < tol {
            break;
        }
    }
    let dt_bulk = 2.0 / lambda.sqrt();
    // With cracks: an enriched particle whose support lies on one side of
    // its k crack lines has k + 1 degrees of freedom with the same
    // stiffness and lumped mass, which multiplies the eigenvalue by k + 1
    // (dt / sqrt(1 + k), k the enrichments a particle may hold); the contact penalty k adds at most
    // about k 4 h / m_I (Gershgorin over the cohesive points on a line).
    let (dt_critical, dt_penalty) = match &model.fracture {
        None => (dt_bulk, f64::INFINITY),
        Some(f) => {
            let worst = (0..n)
                .map(|i| 4.0 * model.particles.support[i] / mass[i])
                .fold(0.0, f64::max);
            let dt_pen = 2.0 / (f.law.penalty * worst).sqrt();
            ((dt_bulk / ((1 + f.enrichments) as f64).sqrt()).min(dt_pen), dt_pen)
        }
    };
    CriticalStep {
        dt_critical,
        dt_bulk,
        dt_penalty,
        lambda_max: lambda,
        iterations,
        last_change: change,
        spacing_over_wave_speed: model.spacing / model.material.dilatational_speed(),
    }
}
