//! `summary.json`: what the run was and where it ended.

use crate::dim::{Dim, Dimension};
use crate::solver::Energy;
use serde::Serialize;

/// Version of the summary layout; bump when keys change meaning.
pub const SCHEMA_VERSION: u32 = 2;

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
    /// Time step used (s); with `[time] dt_until`, the step until then.
    pub dt: f64,
    /// With `[time] dt_until`: the step after it (s).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub dt_after: Option<f64>,
    /// With `[time] dt_until` and fracture: the cracking events
    /// (nucleations and propagations) after the short step ended; more
    /// than none means the longer step took part in cracking.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cracks_after_dt_until: Option<usize>,
    /// Critical step estimate (s).
    pub dt_critical: f64,
    /// Worker threads (per rank).
    pub threads: usize,
    /// MPI ranks (1 without MPI).
    pub ranks: usize,
    /// Wall-clock time of the time loop (s).
    pub wall_seconds: f64,
    /// Particles times steps over wall time.
    pub particle_steps_per_second: f64,
    /// Final energies.
    pub energy: Energy,
    /// Final linear momentum (kg m/s per m).
    pub momentum: Vec<f64>,
    /// Crack statistics (present with fracture).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub cracks: Option<CrackSummary>,
    /// Fragment statistics of the final state (present with fracture).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fragments: Option<crate::fragments::FragmentSummary>,
    /// The analytic laws for the case's material and rate (with fracture
    /// and a strain-rate initial velocity).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub laws: Option<crate::laws::Comparison>,
    /// Time and bytes per stage of the time loop (this session's steps
    /// only after a resume; [`crate::solver::profile`]).
    pub profile: Vec<crate::solver::profile::StageProfile>,
}

/// Crack statistics of a run.
#[derive(Debug, Clone, Serialize)]
pub struct CrackSummary {
    /// Particles with a crack of their own: `notched + nucleations +
    /// propagations`.
    pub cracked_particles: usize,
    /// Of those, particles cracked by the case's notches at t = 0 (those
    /// whose support a notch cuts).
    pub notched: usize,
    /// Cracking events that nucleated a crack.
    pub nucleations: usize,
    /// Cracking events that propagated one.
    pub propagations: usize,
    /// Particles without a crack of their own, enriched because a crack
    /// segment cuts their support (not in `cracked_particles`).
    pub cut: usize,
    /// Cohesive points fully open.
    pub fully_open_segments: usize,
    /// Length integrated by the cohesive points (m).
    pub crack_length: f64,
    /// Length of the fully open cohesive pieces (m): the cracks that
    /// separate (`G_f x open_length` is what a clean fragmentation dissipates).
    pub open_length: f64,
    /// Cohesive energy dissipated at the fully open points (J, per metre of
    /// thickness in 2D): the sum of what each dissipated
    /// ([`crate::crack::CohesivePoint::dissipated`], its integrated work
    /// less what it stores).
    pub dissipated_open: f64,
    /// The same at the points not fully open: cracks that arrested or are
    /// still opening. `dissipated_open + dissipated_partly_open` is the
    /// cohesive dissipation (`energy.dissipated_cohesive`) up to the
    /// rounding of the sums.
    pub dissipated_partly_open: f64,
    /// What the cohesive law says the points dissipated, from each point's
    /// largest opening ([`crate::crack::cohesive::Law::dissipated`]): the
    /// integrated figure less the time integration's error (J per m in 2D).
    pub dissipated_by_law: f64,
    /// The cohesive dissipation over what the fully open length would
    /// dissipate, `sum_points dissipated / sum_open (G_f x length)`: 1 for
    /// clean cracks that all separated, more when arrested cracks kept what
    /// they dissipated (the 1D cohesive chain's `dissipated_over_open` is
    /// the same figure); `None` without a fully open point.
    pub dissipated_over_open: Option<f64>,
    /// Where tips split under tip branching (`[initiation]
    /// branching_speed`): `[x, y, time]` of each split (m, m, s), in order
    /// of time; empty without branching.
    pub branch_points: Vec<[f64; 3]>,
}

impl CrackSummary {
    /// Statistics of a crack state.
    pub fn of<const D: usize>(
        model: &crate::model::Model<D>,
        c: &crate::crack::Cracks<D>,
        law: &crate::crack::cohesive::Law,
    ) -> Self
    where
        Dim: Dimension<D>,
    {
        use crate::crack::CrackKind;
        // Over the points (fully open or not, or all): an empty sum is
        // -0 in Rust; the summary says 0.
        let sum = |open: Option<bool>, f: &dyn Fn(&crate::crack::CohesivePoint<D>) -> f64| -> f64 {
            c.points
                .iter()
                .filter(|p| open.is_none_or(|o| p.is_open(law) == o))
                .map(f)
                .sum::<f64>()
                + 0.0
        };
        let (open, partly) = (
            sum(Some(true), &|p| p.dissipated()),
            sum(Some(false), &|p| p.dissipated()),
        );
        let open_energy = sum(Some(true), &|p| p.weight * p.fracture_energy);
        // Particles enriched only because a crack segment cuts their support.
        let mut primary = vec![false; c.own.len()];
        let mut cut = vec![false; c.own.len()];
        for k in &c.list {
            let i = k.particle as usize;
            if k.is_primary() {
                primary[i] = true;
            } else {
                cut[i] = true;
            }
        }
        CrackSummary {
            cracked_particles: c.list.iter().filter(|k| k.is_primary()).count(),
            notched: c.list.iter().filter(|k| k.kind == CrackKind::Notch).count(),
            nucleations: c.list.iter().filter(|k| k.kind == CrackKind::Nucleation).count(),
            propagations: c.list.iter().filter(|k| k.kind == CrackKind::Propagation).count(),
            cut: (0..cut.len()).filter(|&i| cut[i] && !primary[i]).count(),
            fully_open_segments: c.fully_open(law),
            crack_length: sum(None, &|p| p.weight),
            open_length: sum(Some(true), &|p| p.weight),
            dissipated_open: open,
            dissipated_partly_open: partly,
            dissipated_by_law: sum(None, &|p| {
                p.weight * law.dissipated(p.strength, p.fracture_energy, p.delta_max)
            }),
            dissipated_over_open: (open_energy > 0.0).then(|| (open + partly) / open_energy),
            branch_points: crate::crack::initiation::branch_points(model, c)
                .into_iter()
                .map(|(p, t)| [p[0], p[1], t])
                .collect(),
        }
    }
}
