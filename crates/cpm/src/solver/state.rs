//! The State: where the body is now. It is what a checkpoint saves.

use crate::crack::Cracks;
use crate::dim::{Dim, Dimension};
use crate::model::Model;
use nalgebra::SVector;

/// Energy ledger (J per m of thickness in 2D).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct Energy {
    /// Kinetic energy.
    pub kinetic: f64,
    /// Strain energy.
    pub strain: f64,
    /// Work done by tractions, pressures and prescribed velocities.
    pub external_work: f64,
    /// Energy dissipated (damage, cohesive cracks).
    pub dissipated: f64,
    /// Of which by cohesive tractions.
    pub dissipated_cohesive: f64,
    /// Of which by bulk damage.
    pub dissipated_damage: f64,
    /// `kinetic + strain + dissipated`.
    pub total: f64,
    /// `|kinetic + strain + dissipated - kinetic0 - strain0 - external_work| / max(...)`.
    pub balance_error: f64,
}

/// Kinematic and material state at one time.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State<const D: usize> {
    /// Simulated time (s).
    pub time: f64,
    /// Steps taken.
    pub step: u64,
    /// Particle displacements `u_I` (m).
    pub u: Vec<SVector<f64, D>>,
    /// Particle velocities (m/s).
    pub v: Vec<SVector<f64, D>>,
    /// Net nodal force `f_ext - f_int` at `time` (N per m in 2D).
    pub force: Vec<SVector<f64, D>>,
    /// Damage per quadrature point (0 while the bulk is elastic).
    pub damage: Vec<f64>,
    /// Damage history (largest effective strain) per quadrature point.
    pub kappa: Vec<f64>,
    /// Energy dissipated by damage at each quadrature point (J per m).
    pub damage_work: Vec<f64>,
    /// Undamaged energy density at each point at the last step (J/m^3),
    /// for the trapezoidal rule of the damage dissipation `int Y dD`.
    pub damage_driving: Vec<f64>,
    /// History of the non-local effective strain per particle (stability check).
    pub kappa_particle: Vec<f64>,
    /// Work done on the body so far (J per m).
    pub external_work: f64,
    /// Kinetic + strain energy at t = 0 (J per m).
    pub initial_energy: f64,
    /// Cracks, their enriched degrees of freedom and cohesive points.
    pub cracks: Cracks<D>,
}

impl<const D: usize> State<D> {
    /// The state at t = 0: undeformed, moving with the model's initial
    /// velocity. Forces and the initial energy are filled in by
    /// [`crate::solver::Stepper::initialize`].
    pub fn initial(model: &Model<D>) -> Self
    where
        Dim: Dimension<D>,
    {
        let n = model.particles.len();
        State {
            time: 0.0,
            step: 0,
            u: vec![SVector::zeros(); n],
            v: model.initial_velocity.clone(),
            force: vec![SVector::zeros(); n],
            damage: vec![0.0; model.quadrature.len()],
            kappa: vec![0.0; model.quadrature.len()],
            damage_work: vec![0.0; model.quadrature.len()],
            damage_driving: vec![0.0; model.quadrature.len()],
            kappa_particle: vec![0.0; n],
            external_work: 0.0,
            initial_energy: 0.0,
            cracks: Cracks::new(n),
        }
    }
}
