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

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    /// A 5 x 4 mm glass plate at 1 mm spacing, plane strain, with `extra`
    /// tables appended.
    fn plate(extra: &str) -> Model<2> {
        let text = format!(
            r#"
name = "plate"
[geometry]
shape = "rectangle"
width = 5e-3
height = 4e-3
[discretization]
spacing = 1e-3
[material]
density = 2500.0
youngs_modulus = 70e9
poisson_ratio = 0.25
plane = "strain"
[time]
end = 1e-6
{extra}
"#
        );
        let case = crate::case::Case::from_text("plate.toml", &text, &[]).expect("a valid case");
        crate::model::build(&case).expect("a model")
    }

    /// The largest eigenvalue of `M^-1 K`, from `M^-1/2 K M^-1/2`
    /// assembled column by column with the step's own stress and force
    /// passes and solved densely.
    fn dense_lambda_max(model: &Model<2>) -> f64 {
        let n = model.particles.len();
        let mass = &model.particles.mass;
        let damage = vec![0.0; model.quadrature.len()];
        let mut pk1 = vec![SMatrix::<f64, 2, 2>::zeros(); model.quadrature.len()];
        let mut k = DMatrix::<f64>::zeros(2 * n, 2 * n);
        for col in 0..2 * n {
            let mut x = vec![SVector::<f64, 2>::zeros(); n];
            x[col / 2][col % 2] = 1.0;
            stress_pass(model, &x, None, &damage, &mut pk1, None, None, Kinematics::Linear);
            for i in 0..n {
                let f = internal_force(model, &pk1, i);
                for c in 0..2 {
                    k[(2 * i + c, col)] = f[c] / (mass[i] * mass[col / 2]).sqrt();
                }
            }
        }
        let sym = (&k + k.transpose()) * 0.5;
        sym.symmetric_eigenvalues().max()
    }

    #[test]
    fn the_power_iteration_finds_the_largest_eigenvalue_of_the_stiffness() {
        let m = plate("");
        let exact = dense_lambda_max(&m);
        let c = critical_time_step(&m, 2000, 1e-13);
        assert!(
            (c.lambda_max - exact).abs() < 1e-6 * exact,
            "power iteration {:e}, dense {exact:e}",
            c.lambda_max
        );
        assert!(c.iterations < 2000 && c.last_change < 1e-13, "{c:?}");
        assert_eq!(c.dt_bulk, 2.0 / c.lambda_max.sqrt());
        assert_eq!(c.dt_critical, c.dt_bulk, "no fracture, no other limit");
        assert_eq!(c.dt_penalty, f64::INFINITY);
        // Plane strain: c_d = sqrt(E (1 - nu) / (rho (1 + nu) (1 - 2 nu))).
        let c_d = (70e9_f64 * 0.75 / (2500.0 * 1.25 * 0.5)).sqrt();
        assert!((c.spacing_over_wave_speed - 1e-3 / c_d).abs() < 1e-12 * 1e-3 / c_d);
        // The explicit step is stable below 2 / omega_max and the simple
        // estimate is of the same order.
        assert!(c.dt_critical > 0.2 * c.spacing_over_wave_speed && c.dt_critical < 2.0 * c.spacing_over_wave_speed);
    }

    #[test]
    fn the_power_iteration_stops_at_its_iteration_limit_or_its_tolerance() {
        let m = plate("");
        let few = critical_time_step(&m, 3, 0.0);
        assert_eq!(few.iterations, 3);
        assert!(few.last_change > 0.0 && few.last_change.is_finite(), "{few:?}");
        let loose = critical_time_step(&m, 2000, 1e-2);
        assert!(
            loose.iterations > 1 && loose.iterations < 2000 && loose.last_change < 1e-2,
            "{loose:?}"
        );
        let first = critical_time_step(&m, 1, 0.0);
        assert_eq!(
            first.last_change, 1.0,
            "the first estimate changes from zero by all of itself"
        );
        // The first estimate is the Rayleigh quotient x.Kx / x.Mx of the
        // start vector, components uniform in [-0.5, 0.5) from the
        // particles' ids (a random start, so that no mode is missed).
        let n = m.particles.len();
        let x: Vec<SVector<f64, 2>> = (0..n)
            .map(|i| {
                SVector::from_fn(|k, _| uniform(m.seed, STREAM_POWER_ITERATION, m.particles.id[i], k as u64) - 0.5)
            })
            .collect();
        assert!(
            x.iter().any(|v| v.x < -0.1) && x.iter().any(|v| v.y > 0.1),
            "a start of both signs"
        );
        let damage = vec![0.0; m.quadrature.len()];
        let mut pk1 = vec![SMatrix::<f64, 2, 2>::zeros(); m.quadrature.len()];
        stress_pass(&m, &x, None, &damage, &mut pk1, None, None, Kinematics::Linear);
        let xkx: f64 = (0..n).map(|i| x[i].dot(&internal_force(&m, &pk1, i))).sum();
        let xmx: f64 = (0..n).map(|i| m.particles.mass[i] * x[i].norm_squared()).sum();
        assert!(
            (first.lambda_max - xkx / xmx).abs() < 1e-12 * first.lambda_max,
            "first estimate {:e}, Rayleigh quotient of the start {:e}",
            first.lambda_max,
            xkx / xmx
        );
        assert!(
            first.lambda_max < few.lambda_max,
            "the iteration climbs towards the largest eigenvalue"
        );
    }

    #[test]
    fn with_fracture_the_step_shrinks_for_the_enrichments_and_the_contact_penalty() {
        let cohesive = "[cohesive]\nstrength = 40e6\nfracture_energy = 8.0\n";
        for (penalty, limited) in [(7e12, false), (7e18, true)] {
            let m = plate(&format!("{cohesive}contact_penalty = {penalty:e}\n"));
            let f = m.fracture.as_ref().expect("a fracture model");
            let c = critical_time_step(&m, 2000, 1e-13);
            // The bulk limit of this model's own stiffness (2 x 2 cells).
            let exact = dense_lambda_max(&m);
            assert!((c.lambda_max - exact).abs() < 1e-6 * exact, "{c:?}, dense {exact:e}");
            // Gershgorin over a crack line: k 4 h / m_I at most.
            let worst = (0..m.particles.len())
                .map(|i| 4.0 * m.particles.support[i] / m.particles.mass[i])
                .fold(0.0, f64::max);
            let dt_penalty = 2.0 / (penalty * worst).sqrt();
            assert!((c.dt_penalty - dt_penalty).abs() < 1e-12 * dt_penalty, "{c:?}");
            let enriched = c.dt_bulk / ((1 + f.enrichments) as f64).sqrt();
            let expected = if limited { dt_penalty } else { enriched };
            assert!(limited == (dt_penalty < enriched), "penalty {penalty:e}: {c:?}");
            assert_eq!(c.dt_critical, expected, "penalty {penalty:e}");
        }
    }
}
