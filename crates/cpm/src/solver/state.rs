//! The State: where the body is now (what a checkpoint saves), and the
//! Schedule of the steps that take it on.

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
    /// `|K + strain + dissipated - K0 - strain0 - external_work| / max(...)`
    /// with `K` the staggered kinetic energy the step conserves
    /// ([`super::Stepper::staggered_kinetic`]), not `kinetic`.
    pub balance_error: f64,
    /// The same balance with `kinetic`: it grows with an unstable step,
    /// where the staggered kinetic energy keeps the balance (the step
    /// conserves it even then, for a linear body): what a blow-up is
    /// detected by. Not written out.
    #[serde(skip)]
    pub drift: f64,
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

/// The steps of a run: `first` for the first `first_steps` steps, then
/// `then` (`[time] dt_until`: a short step while cracks nucleate, the
/// CFL step after). A uniform schedule has `first_steps = u64::MAX`.
/// Times are computed from the step count, never summed, so a uniform
/// schedule gives `t = step dt` exactly, as before schedules existed.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Schedule {
    /// Step of the first phase (s).
    pub first: f64,
    /// Steps of the first phase.
    pub first_steps: u64,
    /// Step after the first phase (s).
    pub then: f64,
}

impl Schedule {
    /// The same step throughout.
    pub fn uniform(dt: f64) -> Self {
        Schedule {
            first: dt,
            first_steps: u64::MAX,
            then: dt,
        }
    }

    /// The step from step `n` to step `n + 1` (s).
    #[inline]
    pub fn dt(&self, n: u64) -> f64 {
        if n < self.first_steps {
            self.first
        } else {
            self.then
        }
    }

    /// The time at step `n` (s).
    #[inline]
    pub fn time(&self, n: u64) -> f64 {
        if n <= self.first_steps {
            n as f64 * self.first
        } else {
            self.first_steps as f64 * self.first + (n - self.first_steps) as f64 * self.then
        }
    }

    /// When the first phase ends (s).
    pub fn switch_time(&self) -> f64 {
        self.time(self.first_steps)
    }

    /// Whether the step changes during the run.
    pub fn is_uniform(&self) -> bool {
        self.first_steps == u64::MAX || self.first.to_bits() == self.then.to_bits()
    }
}

#[cfg(test)]
mod tests {
    use super::Schedule;

    #[test]
    fn a_schedule_switches_its_step_after_the_first_phase() {
        let u = Schedule::uniform(0.1);
        assert_eq!(u.time(7), 7.0 * 0.1);
        assert_eq!(u.dt(1_000_000), 0.1);
        assert!(u.is_uniform());
        let s = Schedule {
            first: 1.0,
            first_steps: 3,
            then: 10.0,
        };
        assert_eq!([s.dt(0), s.dt(2), s.dt(3), s.dt(4)], [1.0, 1.0, 10.0, 10.0]);
        assert_eq!([s.time(0), s.time(3), s.time(4), s.time(6)], [0.0, 3.0, 13.0, 33.0]);
        // Each step's length is the difference of the times.
        for n in 0..8 {
            assert_eq!(s.time(n + 1) - s.time(n), s.dt(n));
        }
        assert!(!s.is_uniform());
        assert_eq!(s.switch_time(), 3.0);
        // A first step other than 1: the first phase's time is its steps
        // times its step.
        let h = Schedule {
            first: 0.5,
            first_steps: 4,
            then: 2.0,
        };
        assert_eq!([h.time(4), h.time(5), h.time(7)], [2.0, 4.0, 8.0]);
        assert_eq!(h.switch_time(), 2.0);
        // The same step in both phases is uniform.
        assert!(Schedule { then: 0.5, ..h }.is_uniform());
        assert_eq!(u.switch_time(), u64::MAX as f64 * 0.1);
    }
}
