//! `summary.json`: what the run was and where it ended.

use crate::solver::Energy;
use serde::Serialize;

/// Version of the summary layout; bump when keys change meaning.
pub const SCHEMA_VERSION: u32 = 1;

/// The run summary (energies in J per metre of thickness in 2D).
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    /// Layout version.
    pub schema_version: u32,
    /// Case name.
    pub case: String,
    /// Spatial dimension.
    pub dimension: usize,
    /// Particle count.
    pub particles: usize,
    /// Quadrature point count.
    pub quadrature_points: usize,
    /// Steps taken.
    pub steps: u64,
    /// Final simulated time (s).
    pub time: f64,
    /// Time step used (s).
    pub dt: f64,
    /// Critical step estimate (s).
    pub dt_critical: f64,
    /// Worker threads.
    pub threads: usize,
    /// Wall-clock time of the time loop (s).
    pub wall_seconds: f64,
    /// Particles times steps over wall time.
    pub particle_steps_per_second: f64,
    /// Final energies.
    pub energy: Energy,
    /// Final linear momentum (kg m/s per m).
    pub momentum: [f64; 2],
}
