//! A whole run: plan, time loop, observation (history rows, snapshots,
//! summary). The binary adds the command line and the progress bar.

use crate::case::{Case, TimeStep};
use crate::crack::{Crack, CrackKind};
use crate::dim::{Dim, Dimension};
use crate::fragments::{identify, Fragmentation, Labels};
use crate::model::Model;
use crate::output::checkpoint::{Checkpoint, LoopState};
use crate::output::fields::{particle_arrays, vec3};
use crate::output::history::{FractureRow, History};
use crate::output::summary::{CrackSummary, Summary, SCHEMA_VERSION};
use crate::output::vtk::{pvd_bytes, vtp_lines_bytes, vtu_bytes, CellArray, PvdEntry};
use crate::output::{write_atomic, OutputError, Writer};
use crate::solver::profile::{Profile, Stage};
use crate::solver::{critical_time_step, CriticalStep, Schedule, State, Stepper};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Stored shape-function entries (per layout) processed per second per
/// thread, as the time estimate assumes for an elastic step: both gathers
/// walk every entry, so a step's cost follows the entries, not the
/// particles (a conservative figure from `docs/performance.md`).
pub const ASSUMED_ENTRY_RATE_ELASTIC: f64 = 1.0e8;

/// The same for a case with fracture (enriched gathers, damage, the crack
/// check, rebuilt enrichment rows, fragment counts): measured 3 to 4 times
/// slower per entry than the elastic step (`docs/performance.md`).
pub const ASSUMED_ENTRY_RATE_FRACTURE: f64 = 3.5e7;

/// An energy drift ([`crate::solver::Energy::drift`], the balance with
/// the integer-step kinetic energy) above this stops the run as a
/// blow-up: the books are off by more than half the energy in play.
pub const BLOW_UP_BALANCE: f64 = 0.5;

/// What a run will be, before it runs.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Plan {
    /// Particles.
    pub particles: usize,
    /// Quadrature points.
    pub quadrature_points: usize,
    /// Stored shape-function entries (per layout).
    pub row_entries: usize,
    /// Spacing used (m).
    pub spacing: f64,
    /// Critical-step estimate.
    pub critical: CriticalStep,
    /// Step used (s); with `[time] dt_until`, the step until then.
    pub dt: f64,
    /// The steps: `dt` throughout, or `dt` until `[time] dt_until` and the
    /// CFL step after.
    pub schedule: Schedule,
    /// Steps to the end time.
    pub steps: u64,
    /// Estimated memory of model and state (bytes); with fracture, the
    /// peak of a run that fragments ([`FRACTURE_PEAK_PER_MODEL`]).
    pub memory_bytes: usize,
    /// Estimated wall time of the time loop on `threads` threads (s).
    pub estimated_seconds: f64,
    /// Threads assumed.
    pub threads: usize,
    /// Snapshots that will be written.
    pub snapshots: usize,
    /// Things the user should know before running (printed by `cpm check`
    /// and `cpm run`).
    pub warnings: Vec<String>,
    /// Ways to run the same case cheaper (printed as hints).
    pub hints: Vec<String>,
    /// Why the case must not run as it is (`cpm check` and `cpm run`
    /// refuse it, exit 2): a run would blow up or mean nothing. Each
    /// starts with where its key is written ([`Case::place`]) and the key.
    pub errors: Vec<String>,
}

/// Memory per particle of model and state, measured on the default
/// quadrature at dilation 2 (`cpm check` of a 1e5-particle plate: 112.5 MB);
/// it scales with the support's area.
pub const BYTES_PER_PARTICLE_AT_DILATION_2: f64 = 1120.0;

/// Memory per particle of model and state in 3D at dilation 2 on the cubic
/// lattice (`cpm check` of a 30 x 30 x 30 mm box at 1 mm: 129.1 MB for
/// 29 791 particles, 61 row entries per point); it scales with the support's volume.
pub const BYTES_PER_PARTICLE_CUBIC_AT_DILATION_2: f64 = 4400.0;

/// The same on the face-centred cubic lattice (422.9 MB for 39 754
/// particles: 1.9 quadrature cells per particle, 75 entries per point).
pub const BYTES_PER_PARTICLE_FCC_AT_DILATION_2: f64 = 10700.0;

/// Peak memory of a run that fragments over the model and state that
/// [`plan`] counts: as the body cracks, nearly every particle is enriched,
/// and the enriched rows (crack-major and point-major, and the copy a
/// merge makes) come on top. Measured: the default model on a 1 282 739
/// particle disc, cracked all through (54 358 cracks, 1.23 M more
/// enrichments), peaked at 15.0 GB against the model's 5.45 GB.
pub const FRACTURE_PEAK_PER_MODEL: f64 = 2.75;

/// A rough size of a case before its model is built: particles from the
/// body's area (volume) and the spacing, bytes from
/// [`BYTES_PER_PARTICLE_AT_DILATION_2`] (in 3D
/// [`BYTES_PER_PARTICLE_CUBIC_AT_DILATION_2`] or [`BYTES_PER_PARTICLE_FCC_AT_DILATION_2`]),
/// times the quadrature points per cell (`cell_division` per direction)
/// and, with fracture, [`FRACTURE_PEAK_PER_MODEL`].
pub fn estimate_size(case: &Case) -> (f64, f64) {
    use crate::geometry::Lattice;
    let d = &case.discretization;
    let s = d.spacing;
    let per_particle = match d.lattice {
        Lattice::Hexagonal => 3f64.sqrt() / 2.0 * s * s,
        Lattice::Square | Lattice::Polar => s * s,
        Lattice::Cubic => s * s * s,
        Lattice::FaceCentredCubic => s * s * s / 2f64.sqrt(),
    };
    let particles = case.measure() / per_particle;
    let split = case.cell_division() as f64;
    let bytes = match d.lattice {
        Lattice::Cubic => {
            particles * BYTES_PER_PARTICLE_CUBIC_AT_DILATION_2 * (d.dilation / 2.0).powi(3) * split.powi(3)
        }
        Lattice::FaceCentredCubic => {
            particles * BYTES_PER_PARTICLE_FCC_AT_DILATION_2 * (d.dilation / 2.0).powi(3) * split.powi(3)
        }
        _ => particles * BYTES_PER_PARTICLE_AT_DILATION_2 * (d.dilation / 2.0).powi(2) * split.powi(2),
    };
    let peak = if case.fracture.is_some() {
        FRACTURE_PEAK_PER_MODEL
    } else {
        1.0
    };
    (particles, bytes * peak)
}

/// Memory available to a new process (bytes), from `/proc/meminfo`; `None`
/// where that cannot be read.
pub fn available_memory() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Output files whose presence marks a directory as holding a run.
pub const RUN_MARKERS: &[&str] = &["summary.json", "history.csv", "particles.pvd"];

/// The first run marker found in `dir`, if any.
pub fn holds_a_run(dir: &Path) -> Option<PathBuf> {
    RUN_MARKERS.iter().map(|m| dir.join(m)).find(|p| p.exists())
}

/// Fields of `summary.json` that depend on the machine, the threads or
/// the ranks, not on the results.
pub const MACHINE_FIELDS: &[&str] = &[
    "wall_seconds",
    "particle_steps_per_second",
    "threads",
    "ranks",
    "profile",
];

/// The files of run directory `a` that differ from `b`'s, or that one of
/// them lacks (named so), compared as the same results must compare:
/// `summary.json` without its [`MACHINE_FIELDS`], `report.md` without its
/// wall-time line, every other file byte for byte (`checkpoint.bin` left
/// out). A file that cannot be read is named as differing.
pub fn run_differences(a: &Path, b: &Path) -> Vec<String> {
    let names = |d: &Path| -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .map(|r| {
                r.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| n != "checkpoint.bin")
                    .collect()
            })
            .unwrap_or_default();
        v.sort();
        v
    };
    let summary = |p: &Path| -> Option<serde_json::Value> {
        let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(p).ok()?).ok()?;
        for k in MACHINE_FIELDS {
            v.as_object_mut()?.remove(*k);
        }
        Some(v)
    };
    let report = |p: &Path| -> Option<Vec<String>> {
        let text = std::fs::read_to_string(p).ok()?;
        Some(
            text.lines()
                .filter(|l| !l.contains("wall time"))
                .map(String::from)
                .collect(),
        )
    };
    let (na, nb) = (names(a), names(b));
    let mut out: Vec<String> = na
        .iter()
        .filter(|f| !nb.contains(f))
        .chain(nb.iter().filter(|f| !na.contains(f)))
        .map(|f| format!("{f} (in one only)"))
        .collect();
    for f in na.iter().filter(|f| nb.contains(f)) {
        let (x, y) = (a.join(f), b.join(f));
        let same = match f.as_str() {
            "summary.json" => summary(&x).is_some_and(|s| Some(s) == summary(&y)),
            "report.md" => report(&x).is_some_and(|r| Some(r) == report(&y)),
            _ => std::fs::read(&x)
                .ok()
                .is_some_and(|r| Some(r) == std::fs::read(&y).ok()),
        };
        if !same {
            out.push(f.clone());
        }
    }
    out
}

/// Warns when the loading outruns the step: under an initial strain rate,
/// the stress rise per step `E eps_dot dt` should stay below a sixth of the
/// strength scatter, or cracks nucleate in bunches and the fragment count
/// depends on dt (BENCHMARKS.md B5; docs/fracture.md measured it on the ring).
fn resolution_warnings(case: &Case, dt: f64) -> Vec<String> {
    use crate::stochastic::Distribution;
    let Some(f) = &case.fracture else { return Vec::new() };
    let Some(rate) = case.strain_rate().map(f64::abs) else {
        return Vec::new();
    };
    let scatter = match f.cohesive.strength_distribution {
        Distribution::Constant(_) => return Vec::new(),
        Distribution::Uniform { min, max } => 0.5 * (max - min),
        Distribution::Normal { std, .. } | Distribution::LogNormal { std, .. } => std,
        Distribution::Weibull { modulus, scale, .. } => 1.28 * scale / modulus,
    };
    let rise = case.material.youngs_modulus * rate * dt;
    let mut warnings = Vec::new();
    // The short step must last while cracks nucleate: under a uniform
    // stretch they do so around t_c = sigma_c / (E eps_dot) (the B5 rings:
    // all events before 1.14 t_c).
    if let (Some((until, _)), Some(t_c)) = (case.time.until, t_c(case)) {
        if until < 1.5 * t_c {
            warnings.push(format!(
                "[time] dt_until = {until:.3e} s is less than 1.5 t_c = {:.3e} s (t_c = sigma_c / (E eps_dot)): cracks may still nucleate after it, at the longer CFL step; check that crack_events.csv ends before dt_until, or set it later",
                1.5 * t_c
            ));
        }
    }
    // A step set exactly at the limit (dt = scatter / (6 E eps_dot)) passes.
    if rise > scatter / 6.0 * (1.0 + 1e-9) {
        let limit = dt * scatter / 6.0 / rise;
        let fix = match case.time.step {
            TimeStep::Cfl(c) => format!(
                "set [time] cfl <= {:.2e} (or dt <= {limit:.3e} s)",
                c * scatter / 6.0 / rise
            ),
            TimeStep::Fixed(_) => format!("set [time] dt <= {limit:.3e} s"),
        };
        warnings.push(format!(
            "the stress rises by {rise:.3e} Pa per step under the initial strain rate {rate:.3e} /s, more than a sixth of the strength scatter ({scatter:.3e} Pa): \
             cracks will nucleate in bunches and the fragment count depends on dt; {fix}"
        ));
    }
    warnings
}

/// Whether time `t` has reached an event due at `next` of a series every
/// `every` s (a relative 1e-12 of the interval absorbs the sum's rounding).
fn reached(t: f64, next: f64, every: f64) -> bool {
    t >= next - 1e-12 * every
}

/// Moves the series' next event past `t`.
fn advance_past(next: &mut f64, t: f64, every: f64) {
    while *next <= t + 1e-12 * every {
        *next += every;
    }
}

/// Steps of `dt` to the first one at or past `t` (at least one).
fn steps_to(t: f64, dt: f64) -> u64 {
    ((t / dt) * (1.0 - 1e-12)).ceil().max(1.0) as u64
}

/// The CFL step `step` shortened so that whole steps span `span` exactly:
/// (step, count).
fn whole_steps(span: f64, step: f64) -> (f64, u64) {
    let n = ((span / step).ceil() as u64).max(1);
    (span / n as f64, n)
}

/// The schedule of a fixed step `dt` until `until`, then `cfl_step`
/// shortened to reach `end` in whole steps; and the step count.
fn phased(end: f64, dt: f64, until: f64, cfl_step: f64) -> (Schedule, u64) {
    let first_steps = steps_to(until, dt);
    let rest = end - first_steps as f64 * dt;
    if rest <= 0.0 {
        return (Schedule::uniform(dt), steps_to(end, dt));
    }
    let (then, more) = whole_steps(rest, cfl_step);
    (
        Schedule {
            first: dt,
            first_steps,
            then,
        },
        first_steps + more,
    )
}

/// Computes the step and the plan of a run (builds the critical step estimate).
pub fn plan<const D: usize>(case: &Case, model: &Model<D>, threads: usize) -> Plan
where
    Dim: Dimension<D> + RunDimension<D>,
{
    let critical = critical_time_step(model, 300, 1e-4);
    let end = case.time.end;
    // With a CFL factor the step is shortened so that whole steps reach the
    // end time exactly; a fixed step is kept as given (the run ends at the
    // first step at or past the end time); with `dt_until`, the fixed step
    // to the first step at or past it, then the CFL step.
    let (dt, schedule, steps) = match (case.time.step, case.time.until) {
        (TimeStep::Fixed(dt), Some((until, cfl))) => {
            let (schedule, steps) = phased(end, dt, until, cfl * critical.dt_critical);
            (dt, schedule, steps)
        }
        (TimeStep::Fixed(dt), None) => (dt, Schedule::uniform(dt), steps_to(end, dt)),
        (TimeStep::Cfl(c), _) => {
            let (dt, steps) = whole_steps(end, c * critical.dt_critical);
            (dt, Schedule::uniform(dt), steps)
        }
    };
    let n = model.particles.len();
    let nq = model.quadrature.len();
    let nnz = model.quadrature.rows.index.len();
    // Per entry: index 4 + grad 8 D, twice (two layouts), + N and kernel
    // 16; per particle 8 vectors and 4 scalars, and the stress pass's
    // force buffers; per point 2 tensors and a scalar.
    // With fracture, the peak of a run that fragments (FRACTURE_PEAK_PER_MODEL).
    let scatter = crate::solver::scatter::Scatter::<D>::bytes_per_particle();
    let model_bytes = nnz * (2 * (4 + 8 * D) + 16) + n * (64 * D + 4 * 8 + scatter) + nq * (16 * D * D + 8);
    let memory_bytes = if model.fracture.is_some() {
        (model_bytes as f64 * FRACTURE_PEAK_PER_MODEL) as usize
    } else {
        model_bytes
    };
    let snapshots = if case.output.interval > 0.0 {
        (case.time.end / case.output.interval).floor() as usize + 2
    } else {
        1
    };
    Plan {
        particles: n,
        quadrature_points: nq,
        row_entries: nnz,
        spacing: model.spacing,
        critical,
        dt,
        schedule,
        steps,
        memory_bytes,
        estimated_seconds: steps as f64 * nnz as f64
            / (if model.fracture.is_some() {
                ASSUMED_ENTRY_RATE_FRACTURE
            } else {
                ASSUMED_ENTRY_RATE_ELASTIC
            } * threads as f64),
        threads,
        snapshots,
        warnings: resolution_warnings(case, dt)
            .into_iter()
            .chain(case.notes.iter().cloned())
            .chain(Dim::case_warnings(case, model))
            .collect(),
        hints: step_hints(case, &critical, dt, steps),
        errors: case_errors(case, model, &critical, dt),
    }
}

/// Why the case must not run: a fixed step above the critical one (the
/// explicit step is unstable), notches that cut the body apart at t = 0.
fn case_errors<const D: usize>(case: &Case, model: &Model<D>, critical: &CriticalStep, dt: f64) -> Vec<String>
where
    Dim: Dimension<D>,
{
    let mut errors = Vec::new();
    if let TimeStep::Fixed(_) = case.time.step {
        if dt > critical.dt_critical {
            errors.push(format!(
                "{}: `time.dt`: [time] dt = {dt:.4e} s is above the critical step {:.4e} s (the largest stable explicit step, from a power iteration{}): the run would blow up within a few steps; set dt <= {:.4e} s, or [time] cfl = {} instead of dt",
                case.place("time.dt"),
                critical.dt_critical,
                if model.fracture.is_some() { ", divided by sqrt 2 for the enriched degrees of freedom" } else { "" },
                critical.dt_critical,
                if model.fracture.is_some() { crate::case::DEFAULT_CFL_FRACTURE } else { crate::case::DEFAULT_CFL },
            ));
        }
    }
    if !model.notches.is_empty() && model.fracture.is_some() {
        let mut s = State::initial(model);
        crate::crack::seed_notches(model, &mut s.cracks);
        let pieces = identify(model, &s).fragments.len();
        if pieces > 1 {
            errors.push(format!(
                "{}: `geometry.notches`: the notches of [geometry] cut the body into {pieces} pieces at t = 0: nothing holds them together; shorten the notches so that they end inside the body",
                case.place("geometry.notches")
            ));
        }
    }
    errors
}

/// What the user should know before running: notches that run outside
/// the body, a cohesive length below the spacing, a velocity boundary
/// whose initial shock exceeds the strength.
fn plane_warnings(case: &Case, model: &Model<2>) -> Vec<String> {
    let mut warnings = Vec::new();
    let h = model.spacing;
    for (k, n) in model.notches.iter().enumerate() {
        let samples = 200;
        let outside = (0..=samples)
            .filter(|&i| {
                let p = n.from + (n.to - n.from) * (i as f64 / samples as f64);
                !model.shape.contains(&p, 1e-9 * (1.0 + n.from.norm()))
            })
            .count() as f64
            / (samples + 1) as f64;
        let length = (n.to - n.from).norm();
        if outside * length > 2.0 * h {
            warnings.push(format!(
                "notch {} of [geometry] (from [{:e}, {:e}] to [{:e}, {:e}]) runs outside the body over {:.0} % of its length ({:.3e} m, more than two spacings): check its ends",
                k + 1,
                n.from.x,
                n.from.y,
                n.to.x,
                n.to.y,
                100.0 * outside,
                outside * length
            ));
        }
    }
    let Some(f) = &case.fracture else { return warnings };
    let e = case.material.youngs_modulus;
    let (sigma, g) = (f.cohesive.strength, f.cohesive.fracture_energy);
    let cohesive_length = e * g / (sigma * sigma);
    if cohesive_length < h {
        warnings.push(format!(
            "the cohesive length E G_f / sigma_c^2 = {cohesive_length:.3e} m is shorter than the particle spacing {h:.3e} m: a crack's cohesive zone is not resolved and the dissipation and fragment count depend on the spacing; refine [discretization] spacing below {cohesive_length:.3e} m"
        ));
    }
    // The thickness of a ring, for the two warnings about rings below.
    let thickness = <Dim as Dimension<2>>::annulus(&model.shape).map(|(_, inner, outer)| outer - inner);
    // A ring thinner than the cohesive length whose crack segments do not
    // span its thickness (docs/fragmentation.md, "Convergence of the
    // default case").
    if let (Some(t), Some(fr)) = (thickness, &model.fracture) {
        let segment = 2.0 * fr.segment_half_length(model.particles.max_support());
        if fr.criterion.is_some() && !fr.grows_from_tips() && t < cohesive_length && t > segment {
            warnings.push(format!(
                "the ring is {t:.3e} m thick ({:.1} spacings), thinner than the cohesive length {cohesive_length:.3e} m and longer than a crack segment ({segment:.3e} m): its cracks must grow through the thickness particle by particle, and the fragment count then falls as the spacing shrinks (the default ring without segment_length: 205, 180, 88 fragments at 4, 5.7, 8 spacings thick); set [initiation] segment_length to about 2.5 times the thickness, {:.3e} m (docs/case-format.md)",
                t / h,
                2.5 * t
            ));
        }
    }
    // A radial initial velocity `v = eps_dot (X - center)` also stretches
    // a ring across its thickness: until the release waves from its two
    // faces meet at mid-thickness (T / (2 c_d)) the radial stress there
    // rises with the hoop stress, at the biaxial rate 2 (lambda + mu)
    // eps_dot (docs/fragmentation.md, "B7 at converged spacings").
    if let (
        Some(t),
        Some(crate::case::InitialVelocity::Radial {
            strain_rate,
            radius: None,
            ..
        }),
    ) = (thickness, case.plane().map(|p| &p.initial_velocity))
    {
        let m = &model.material;
        let release = t / (2.0 * m.dilatational_speed());
        let radial = 2.0 * (m.lambda + m.mu) * strain_rate.abs() * release;
        if radial > sigma {
            warnings.push(format!(
                "the radial initial velocity v = strain_rate (X - center) stretches the ring across its thickness too: until the release waves of its faces meet ({release:.3e} s) the radial stress at mid-thickness rises with the hoop stress, to about 2 (lambda + mu) strain_rate T / (2 c_d) = {radial:.3e} Pa, above the strength {sigma:.3e} Pa: cracks along the ring (normal to the radius) form once the spacing resolves the thickness, which the 1D references (ZMR, the cohesive chain) do not have; `initial_velocity.radius` (the ring's mean radius) gives hoop stretching alone"
            ));
        }
    }
    // The jump between a prescribed velocity at the first step and the
    // initial velocity there starts a stress wave of rho c |dv|.
    let c = (e / case.material.density).sqrt();
    let shock = model
        .prescribed
        .iter()
        .map(|p| {
            let tf = &model.time_functions[p.time_function];
            let v0 = model.initial_velocity[p.particle as usize][p.component as usize];
            (p.velocity * tf.at(0.0) - v0).abs()
        })
        .fold(0.0, f64::max);
    let stress = case.material.density * c * shock;
    if stress > sigma {
        warnings.push(format!(
            "a velocity boundary condition jumps by {shock:.3e} m/s at t = 0 (against the initial velocity): its stress wave rho c dv = {stress:.3e} Pa exceeds the strength {sigma:.3e} Pa, so the particles it drives tear off at once; ramp it up with a time_function or start the body with a matching [initial_velocity]"
        ));
    }
    warnings
}

/// A step (fixed, or a small `cfl`) much shorter than the CFL step of
/// fracture under an initial strain rate, to the end: the short step is
/// needed only while cracks nucleate (about t_c = sigma_c / (E eps_dot)),
/// and `[time] dt_until` would keep it only until then (docs/decisions.md).
fn step_hints(case: &Case, critical: &CriticalStep, dt: f64, steps: u64) -> Vec<String> {
    let (None, Some(t_c)) = (case.time.until, t_c(case)) else {
        return Vec::new();
    };
    let cfl = crate::case::DEFAULT_CFL_FRACTURE * critical.dt_critical;
    let until = 2.0 * t_c;
    if case.time.end <= 2.0 * until || cfl <= 3.0 * dt {
        return Vec::new();
    }
    let (_, fewer) = phased(case.time.end, dt, until, cfl);
    let (what, keys) = match case.time.step {
        TimeStep::Fixed(_) => ("the fixed step".to_string(), format!("`[time] dt_until = {until:.3e}`")),
        TimeStep::Cfl(c) => (
            format!("the step (cfl = {c})"),
            format!("`[time] dt = {dt:.4e}` with `dt_until = {until:.3e}` in place of `cfl`"),
        ),
    };
    vec![format!(
        "{what} is {:.0} times shorter than the CFL step; cracks nucleate near t_c = {t_c:.3e} s: \
         {keys} (2 t_c) would take {fewer} steps instead of {steps} (docs/case-format.md)",
        cfl / dt
    )]
}

/// t_c = sigma_c / (E |eps_dot|) of a fracture case under an initial
/// strain rate: when a uniform stretch reaches the strength (s).
fn t_c(case: &Case) -> Option<f64> {
    let rate = case.strain_rate().map(f64::abs).filter(|r| *r > 0.0)?;
    crate::laws::Problem::of_case(case, rate).map(|p| p.t_c())
}

/// Progress of the time loop, for a progress display.
#[derive(Debug, Clone, Copy)]
pub struct Progress {
    /// Simulated time (s).
    pub time: f64,
    /// End time (s).
    pub end: f64,
    /// Steps taken.
    pub step: u64,
    /// Steps in all.
    pub steps: u64,
    /// Particle-steps per second so far.
    pub particle_steps_per_second: f64,
}

/// Why a run stopped early.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// A file could not be written.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// Stopped on request (a signal): a checkpoint was written.
    #[error("interrupted at step {step} (t = {time:e} s); a checkpoint is in {dir}: continue with `cpm resume {dir}`")]
    Interrupted {
        /// Step.
        step: u64,
        /// Time (s).
        time: f64,
        /// The run directory.
        dir: String,
    },
    /// The solution blew up.
    #[error("the solution blew up at step {step} (t = {time:e} s; energy drift {balance_error:.2e}), fastest at particle {particle} at {position:?} m; the time step is probably too large (dt = {dt:e} s, critical {dt_critical:e} s) or a parameter is unphysical")]
    NonFinite {
        /// Energy balance error when detected.
        balance_error: f64,
        /// Step.
        step: u64,
        /// Time (s).
        time: f64,
        /// Particle index.
        particle: usize,
        /// Its reference position.
        position: Vec<f64>,
        /// Step used.
        dt: f64,
        /// Critical step.
        dt_critical: f64,
    },
}

/// What a run does differently in 2D and 3D.
pub trait RunDimension<const D: usize>
where
    Dim: Dimension<D>,
{
    /// Warnings about a case that need its built model.
    fn case_warnings(case: &Case, model: &Model<D>) -> Vec<String>;
    /// A snapshot's crack lines (VTP), `nucleations.csv` and
    /// `crack_events.csv` (a 3D model has no fracture: the case reader refuses it).
    fn crack_files(model: &Model<D>, s: &State<D>) -> (Vec<u8>, String, String);
    /// The pictures and `report.md` of a finished run (`frag`: the last
    /// snapshot's fragments, with fracture).
    fn report(
        case: &Case,
        stepper: &Stepper<D>,
        s: &State<D>,
        frag: Option<Fragmentation>,
        summary: &Summary,
        out: &Path,
    ) -> Result<(), OutputError>;
}

impl RunDimension<2> for Dim {
    fn case_warnings(case: &Case, model: &Model<2>) -> Vec<String> {
        plane_warnings(case, model)
    }
    fn crack_files(model: &Model<2>, s: &State<2>) -> (Vec<u8>, String, String) {
        (
            crack_lines(model, s),
            nucleations_csv(model, s),
            crack_events_csv(model, s),
        )
    }
    fn report(
        case: &Case,
        stepper: &Stepper<2>,
        s: &State<2>,
        frag: Option<Fragmentation>,
        summary: &Summary,
        out: &Path,
    ) -> Result<(), OutputError> {
        let model = stepper.model();
        let frag = frag.unwrap_or_else(|| identify(model, s));
        let field = crate::output::fields::picture_values(stepper, s, case.picture_field());
        let min = model.fracture.as_ref().map(|f| f.min_particles);
        let picture =
            crate::output::pictures::final_state(model, s, &frag, min.unwrap_or(1), field.as_ref(), &summary.case);
        crate::output::report::write(picture, min, summary, out)
    }
}

impl RunDimension<3> for Dim {
    fn case_warnings(_: &Case, _: &Model<3>) -> Vec<String> {
        Vec::new()
    }
    fn crack_files(_: &Model<3>, _: &State<3>) -> (Vec<u8>, String, String) {
        (vtp_lines_bytes(&[], &[]), String::new(), String::new())
    }
    fn report(
        case: &Case,
        stepper: &Stepper<3>,
        s: &State<3>,
        _: Option<Fragmentation>,
        summary: &Summary,
        out: &Path,
    ) -> Result<(), OutputError> {
        let model = stepper.model();
        let (values, name) = crate::output::fields::picture_values_3d(stepper, s, case.picture_field());
        let picture = crate::output::pictures::solid_view(model, s, &values, name, &summary.case);
        crate::output::report::write(picture, None, summary, out)
    }
}

/// Output directory of a case: `[output] directory`, else `runs/<name>`.
pub fn default_out_dir(case: &Case) -> PathBuf {
    match &case.output.directory {
        Some(d) => PathBuf::from(d),
        None => Path::new("runs").join(&case.name),
    }
}

struct Snapshots<'a> {
    dir: &'a Path,
    entries: Vec<PvdEntry>,
    fields: &'a [String],
    /// `fragments.csv` so far (rows of every snapshot).
    fragments_csv: String,
    /// The last fragmentation written.
    last: Option<Fragmentation>,
    /// Fragment labels, kept up to date by the history rows and the
    /// snapshots (built at the first use, with fracture).
    labels: Option<Labels>,
    /// Whether this rank writes the files (else it only keeps the record).
    writes: bool,
    /// The files of the run (snapshots and checkpoints) on their way to the disk.
    writer: Writer,
}

impl Snapshots<'_> {
    /// Writes `bytes` to `file` in the run's directory, on the rank that
    /// writes, after the files given before.
    fn put(&mut self, file: &str, bytes: Vec<u8>) -> Result<(), OutputError> {
        if self.writes {
            self.writer.put(self.dir.join(file), bytes)?;
        }
        Ok(())
    }
}

/// Crack pieces as VTP lines with opening, traction and damage (opening
/// history over the full-separation opening, capped at 1).
fn crack_lines(model: &Model<2>, s: &State<2>) -> Vec<u8> {
    let c = &s.cracks;
    let Some(f) = &model.fracture else {
        return vtp_lines_bytes(&[], &[]);
    };
    let lines: Vec<([f64; 3], [f64; 3])> = c
        .points
        .iter()
        .map(|p| {
            let [a, b] = p.piece;
            ([a.x, a.y, 0.0], [b.x, b.y, 0.0])
        })
        .collect();
    let opening: Vec<f64> = c.points.iter().map(|p| p.jump.norm()).collect();
    let traction: Vec<f64> = c.points.iter().map(|p| p.traction.norm()).collect();
    let damage: Vec<f64> = c
        .points
        .iter()
        .map(|p| (p.delta_max / p.open_at(&f.law)).min(1.0))
        .collect();
    vtp_lines_bytes(
        &lines,
        &[
            CellArray {
                name: "opening",
                values: opening,
            },
            CellArray {
                name: "traction",
                values: traction,
            },
            CellArray {
                name: "damage",
                values: damage,
            },
        ],
    )
}

/// Every nucleation so far: time, particle id, position, normal, and
/// whether it opened an obscuration zone.
fn nucleations_csv(model: &Model<2>, s: &State<2>) -> String {
    let zones = model.fracture.as_ref().is_some_and(|f| f.obscuration.is_some());
    events_csv(model, s, "time,particle,x,y,normal_x,normal_y,opened_zone\n", &|c| {
        (c.kind == CrackKind::Nucleation).then(|| format!(",{}", u8::from(zones)))
    })
}

/// Every cracking event so far (the particles that cracked: nucleations
/// and propagations, in order): time, particle id, kind, a point of its
/// line, normal.
fn crack_events_csv(model: &Model<2>, s: &State<2>) -> String {
    let kind = |c: &Crack<2>| match c.kind {
        CrackKind::Nucleation => Some("nucleation"),
        CrackKind::Propagation => Some("propagation"),
        CrackKind::Notch | CrackKind::Cut => None,
    };
    events_csv(model, s, "time,particle,x,y,normal_x,normal_y,kind\n", &|c| {
        kind(c).map(|k| format!(",{k}"))
    })
}

/// The rows of the cracks `last` keeps (it gives the row's last column):
/// time, particle id, point, normal, then that column.
fn events_csv(model: &Model<2>, s: &State<2>, header: &str, last: &dyn Fn(&Crack<2>) -> Option<String>) -> String {
    use std::fmt::Write;
    let mut out = String::from(header);
    for c in &s.cracks.list {
        if let Some(tail) = last(c) {
            let _ = writeln!(
                out,
                "{:e},{},{:e},{:e},{:e},{:e}{tail}",
                c.time, model.particles.id[c.particle as usize], c.point.x, c.point.y, c.normal.x, c.normal.y,
            );
        }
    }
    out
}

impl Snapshots<'_> {
    fn write<const D: usize>(&mut self, stepper: &Stepper<'_, D>, s: &State<D>) -> Result<(), OutputError>
    where
        Dim: Dimension<D> + RunDimension<D>,
    {
        let model = stepper.model();
        let file = format!(
            "particles_{:06}.vtu",
            self.entries.iter().filter(|e| e.part == 0).count()
        );
        let shown = s.cracks.displayed(&s.u, &model.particles.position);
        let points: Vec<[f64; 3]> = model
            .particles
            .position
            .iter()
            .zip(&shown)
            .map(|(x, u)| vec3(&(x + u)))
            .collect();
        let index = self.entries.iter().filter(|e| e.part == 0).count();
        let frag = model.fracture.as_ref().map(|_| {
            self.labels
                .get_or_insert_with(|| Labels::new(model))
                .fragmentation(model, s)
        });
        let arrays = particle_arrays(stepper, s, self.fields, frag.as_ref().map(|f| f.of_particle.as_slice()));
        self.put(&file, vtu_bytes(&points, &arrays))?;
        self.entries.push(PvdEntry {
            time: s.time,
            part: 0,
            file,
        });
        if let Some(f) = frag {
            let cracks = format!("cracks_{index:06}.vtp");
            let (lines, nucleations, events) = Dim::crack_files(model, s);
            self.put(&cracks, lines)?;
            self.entries.push(PvdEntry {
                time: s.time,
                part: 1,
                file: cracks,
            });
            if self.fragments_csv.is_empty() {
                self.fragments_csv = f.csv(s.time);
            } else {
                self.fragments_csv
                    .push_str(f.csv(s.time).split_once('\n').map_or("", |x| x.1));
            }
            self.put("fragments.csv", self.fragments_csv.clone().into_bytes())?;
            self.put("nucleations.csv", nucleations.into_bytes())?;
            self.put("crack_events.csv", events.into_bytes())?;
            self.last = Some(f);
        }
        if !self.writes {
            return Ok(());
        }
        // The collection after the files it names.
        self.put("particles.pvd", pvd_bytes(&self.entries))
    }
}

/// Runs a case on a built model into `out`, calling `progress` now and then.
pub fn run<const D: usize>(
    case: &Case,
    model: &Model<D>,
    plan: &Plan,
    out: &Path,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, RunError>
where
    Dim: Dimension<D> + RunDimension<D>,
{
    run_from(case, model, plan, out, None, None, progress)
}

/// Runs a case, from the start or from a checkpoint (`resume`), writing
/// checkpoints as `[output] checkpoint_interval` and
/// `checkpoint_wall_interval` ask. A resumed run appends to `history.csv`
/// and the PVD series exactly where the checkpoint left them.
pub fn run_from<const D: usize>(
    case: &Case,
    model: &Model<D>,
    plan: &Plan,
    out: &Path,
    resume: Option<Checkpoint<D>>,
    stop: Option<&std::sync::atomic::AtomicBool>,
    progress: &mut dyn FnMut(&Progress),
) -> Result<Summary, RunError>
where
    Dim: Dimension<D> + RunDimension<D>,
{
    run_on_ranks(case, model, plan, out, resume, stop, progress, &crate::par::Serial)
}

/// [`run_from`] on the ranks of `comm` (crate::par): every rank steps the
/// whole state, computing its share of the stress and force passes; rank
/// 0 writes the files. A stop asked on any rank (`stop`, or its wall-clock
/// checkpoint interval) checkpoints at the same step on all. An error on
/// the writing rank returns there only: the caller stops the others
/// ([`crate::par::Comm::abort`]).
pub fn run_on_ranks<const D: usize>(
    case: &Case,
    model: &Model<D>,
    plan: &Plan,
    out: &Path,
    resume: Option<Checkpoint<D>>,
    stop: Option<&std::sync::atomic::AtomicBool>,
    progress: &mut dyn FnMut(&Progress),
    comm: &dyn crate::par::Comm,
) -> Result<Summary, RunError>
where
    Dim: Dimension<D> + RunDimension<D>,
{
    let mut run = TimeLoop::start(case, model, plan, out, resume, comm)?;
    let hist_every = case.output.history_interval;
    let ck_wall = case.output.checkpoint_wall_interval;
    let started = Instant::now();
    let mut last_report = Instant::now();
    let mut last_checkpoint = Instant::now();
    let steps_at_start = run.state.step;
    loop {
        let t = run.state.time;
        let last = run.state.step >= plan.steps;
        if reached(t, run.next_history, hist_every) || last {
            if let Err(e) = run.record() {
                // Keep the blown-up state for inspection (best effort).
                if matches!(e, RunError::NonFinite { .. }) {
                    let _ = run.snaps.write(&run.stepper, &run.state);
                }
                return Err(e);
            }
            advance_past(&mut run.next_history, t, hist_every);
        }
        run.observe(last)?;
        if last {
            break;
        }
        run.step();
        let by_time = reached(run.state.time, run.next_checkpoint, case.output.checkpoint_interval);
        let by_wall = ck_wall > 0.0 && last_checkpoint.elapsed().as_secs_f64() >= ck_wall;
        let stopping = stop.is_some_and(|s| s.load(std::sync::atomic::Ordering::Relaxed));
        // Every rank stops (or checkpoints) at the same step as the first that asks.
        let (by_wall, stopping) = if comm.size() > 1 {
            let f = comm.any(u32::from(by_wall) | (u32::from(stopping) << 1));
            (f & 1 != 0, f & 2 != 0)
        } else {
            (by_wall, stopping)
        };
        if (by_time || by_wall || stopping) && run.state.step < plan.steps {
            run.checkpoint()?;
            last_checkpoint = Instant::now();
            if stopping {
                // Everything written, the checkpoint last, before saying so.
                run.snaps.writer.finish()?;
                return Err(RunError::Interrupted {
                    step: run.state.step,
                    time: run.state.time,
                    dir: out.display().to_string(),
                });
            }
        }
        if last_report.elapsed().as_millis() >= 100 {
            last_report = Instant::now();
            let wall = started.elapsed().as_secs_f64();
            progress(&Progress {
                time: run.state.time,
                end: case.time.end,
                step: run.state.step,
                steps: plan.steps,
                particle_steps_per_second: (run.state.step - steps_at_start) as f64 * model.particles.len() as f64
                    / wall.max(1e-9),
            });
        }
    }
    run.finish(comm, started, steps_at_start)
}

/// The time loop of a run between its steps: the stepper and the state,
/// the files on their way and when the next ones are due. Its stages, in
/// the order of a step: a history row ([`TimeLoop::record`]), the
/// snapshot ([`TimeLoop::observe`]), the step, a checkpoint, and at the
/// end the summary and the report ([`TimeLoop::finish`]).
struct TimeLoop<'a, const D: usize>
where
    Dim: Dimension<D>,
{
    case: &'a Case,
    model: &'a Model<D>,
    plan: &'a Plan,
    out: &'a Path,
    stepper: Stepper<'a, D>,
    state: State<D>,
    history: History,
    snaps: Snapshots<'a>,
    /// Time of the next history row (s).
    next_history: f64,
    /// Time of the next snapshot (s).
    next_snapshot: f64,
    /// Simulated time of the next checkpoint by simulated time (s).
    next_checkpoint: f64,
    /// The fragment count of the history: (cracks, fully open pieces), count, time counted.
    fragment_cache: ((usize, usize), usize, f64),
    /// Cracks seen by the history rows, and how many of them are primary.
    primaries: (usize, usize),
    /// The run loop's own stages (the step's are the stepper's).
    around: Profile,
}

impl<'a, const D: usize> TimeLoop<'a, D>
where
    Dim: Dimension<D> + RunDimension<D>,
{
    /// The loop at its first step, or where a checkpoint left it: the
    /// output directory made (on the writing rank), the stepper on its
    /// share of the ranks, the initial or resumed state, the history file
    /// created or cut back to the checkpoint's rows.
    fn start(
        case: &'a Case,
        model: &'a Model<D>,
        plan: &'a Plan,
        out: &'a Path,
        resume: Option<Checkpoint<D>>,
        comm: &'a dyn crate::par::Comm,
    ) -> Result<Self, RunError> {
        let writes = comm.is_root();
        if writes {
            std::fs::create_dir_all(out).map_err(|source| OutputError {
                path: out.to_path_buf(),
                source,
            })?;
        }
        let mut stepper = Stepper::scheduled(model, plan.schedule);
        stepper.bound_block_mass(plan.critical.dt_critical);
        if comm.size() > 1 {
            stepper.distribute(comm, crate::par::Partition::new(model, comm.size()));
        }
        let path = out.join("history.csv");
        let (state, history, lp) = match resume {
            None => {
                let mut state = State::initial(model);
                stepper.initialize(&mut state);
                let history = if writes {
                    History::create(&path, D)?
                } else {
                    History::counting(&path, D, None)
                };
                let (snap_every, ck_every) = (case.output.interval, case.output.checkpoint_interval);
                let lp = LoopState {
                    next_history: 0.0,
                    next_snapshot: if snap_every > 0.0 { 0.0 } else { f64::INFINITY },
                    next_checkpoint: if ck_every > 0.0 { ck_every } else { f64::INFINITY },
                    entries: Vec::new(),
                    fragments_csv: String::new(),
                    fragment_cache: ((usize::MAX, usize::MAX), 1, f64::NEG_INFINITY),
                    history_bytes: 0,
                };
                (state, history, lp)
            }
            Some(ck) => {
                let mut state = ck.state;
                stepper.resume(&mut state);
                let history = if writes {
                    History::resume(&path, ck.run.history_bytes)?
                } else {
                    History::counting(&path, D, Some(ck.run.history_bytes))
                };
                (state, history, ck.run)
            }
        };
        let snaps = Snapshots {
            dir: out,
            entries: lp.entries,
            fields: &case.output.fields,
            fragments_csv: lp.fragments_csv,
            last: None,
            labels: None,
            writes,
            writer: Writer::new(),
        };
        Ok(TimeLoop {
            case,
            model,
            plan,
            out,
            stepper,
            state,
            history,
            snaps,
            next_history: lp.next_history,
            next_snapshot: lp.next_snapshot,
            next_checkpoint: lp.next_checkpoint,
            fragment_cache: lp.fragment_cache,
            primaries: (0, 0),
            around: Profile::default(),
        })
    }

    /// A history row: energies, momentum, cracked particles and fragments
    /// (recounted when pieces have changed); a blow-up (non-finite
    /// energies or a balance error past [`BLOW_UP_BALANCE`]) is an error
    /// naming the particle moving fastest.
    fn record(&mut self) -> Result<(), RunError> {
        let (model, plan) = (self.model, self.plan);
        let since = Instant::now();
        let mut identifying = 0.0;
        let state = &mut self.state;
        let e = self.stepper.energy(state);
        let p = self.stepper.momentum(state);
        let finite = e.kinetic.is_finite() && e.strain.is_finite();
        if !finite || e.drift > BLOW_UP_BALANCE {
            self.stepper.gather(state);
            // The particle moving fastest (or first non-finite) names the place.
            let particle = (0..model.particles.len())
                .map(|i| (i, state.v[i].norm()))
                .max_by(|a, b| match (a.1.is_finite(), b.1.is_finite()) {
                    (true, true) => a.1.total_cmp(&b.1),
                    (false, true) => std::cmp::Ordering::Greater,
                    (true, false) => std::cmp::Ordering::Less,
                    (false, false) => b.0.cmp(&a.0),
                })
                .map_or(0, |(i, _)| i);
            let x = model.particles.position[particle];
            return Err(RunError::NonFinite {
                balance_error: e.drift,
                step: state.step,
                time: state.time,
                particle,
                position: x.iter().copied().collect(),
                dt: self.stepper.dt,
                dt_critical: plan.critical.dt_critical,
            });
        }
        let fr = match &model.fracture {
            None => FractureRow {
                cracked_particles: 0,
                fragments: 1,
            },
            Some(f) => {
                // Pieces change only when cracks appear or open fully: recount
                // only then, and at most every end/100 s of simulated time
                // or at the last row (an update of the labels tests only the
                // links near newly opened pieces, but joins every link).
                let key = (state.cracks.list.len(), state.cracks.fully_open(&f.law));
                let cache = &mut self.fragment_cache;
                let due = state.time >= cache.2 + 0.01 * self.case.time.end || state.step >= plan.steps;
                if cache.0 != key && due {
                    let start = Instant::now();
                    let count = if key.0 == 0 {
                        1
                    } else {
                        self.snaps
                            .labels
                            .get_or_insert_with(|| Labels::new(model))
                            .update(model, state)
                    };
                    *cache = (key, count, state.time);
                    // The history stage's time is its own: it started before.
                    identifying = start.elapsed().as_secs_f64();
                    self.around.add(Stage::Fragments, start, 0);
                }
                // The list only grows: count the primary cracks added since.
                let (list, primaries) = (&state.cracks.list, &mut self.primaries);
                if primaries.0 > list.len() {
                    *primaries = (0, 0);
                }
                primaries.1 += list[primaries.0..].iter().filter(|c| c.is_primary()).count();
                primaries.0 = list.len();
                FractureRow {
                    cracked_particles: primaries.1,
                    fragments: cache.1,
                }
            }
        };
        self.history.row(state.time, state.step, &e, p.as_slice(), fr)?;
        self.around
            .add_seconds(Stage::History, since.elapsed().as_secs_f64() - identifying, 0);
        Ok(())
    }

    /// The snapshot due now, or the last one if none was written at the
    /// end; the arrays made whole on every rank first.
    fn observe(&mut self, last: bool) -> Result<(), RunError> {
        let t = self.state.time;
        let snap_every = self.case.output.interval;
        let since = Instant::now();
        let snapshot = reached(t, self.next_snapshot, snap_every) || (last && snap_every == 0.0);
        if snapshot || last {
            // Whole arrays on every rank for the files (and the report).
            self.stepper.gather(&mut self.state);
        }
        if snapshot {
            self.snaps.write(&self.stepper, &self.state)?;
            advance_past(&mut self.next_snapshot, t, snap_every);
            self.around.add(Stage::Output, since, 0);
        } else if last && self.snaps.entries.last().is_none_or(|e| e.time < t) {
            self.snaps.write(&self.stepper, &self.state)?;
            self.around.add(Stage::Output, since, 0);
        }
        Ok(())
    }

    /// One step; the stress pass keeps the point energies when a history
    /// row (or the last step) follows, so that `energy` needs no second
    /// gather.
    fn step(&mut self) {
        let step = self.state.step;
        let t_next = self.plan.schedule.time(step + 1);
        self.stepper.keep_energies(
            step + 1 >= self.plan.steps || reached(t_next, self.next_history, self.case.output.history_interval),
        );
        self.stepper.step(&mut self.state);
    }

    /// A checkpoint of the loop as it stands, written after the files
    /// given before it (by the writing rank).
    fn checkpoint(&mut self) -> Result<(), RunError> {
        self.stepper.gather(&mut self.state);
        advance_past(
            &mut self.next_checkpoint,
            self.state.time,
            self.case.output.checkpoint_interval,
        );
        let ck = Checkpoint {
            source: self.case.source.clone(),
            dt: self.plan.dt,
            steps: self.plan.steps,
            run: LoopState {
                next_history: self.next_history,
                next_snapshot: self.next_snapshot,
                next_checkpoint: self.next_checkpoint,
                entries: self.snaps.entries.clone(),
                fragments_csv: self.snaps.fragments_csv.clone(),
                fragment_cache: self.fragment_cache,
                history_bytes: self.history.bytes(),
            },
            state: self.state.clone(),
        };
        let since = Instant::now();
        if self.snaps.writes {
            let path = self.out.join(crate::output::checkpoint::FILE);
            let bytes = ck.bytes(&path)?;
            self.snaps.writer.put(path, bytes)?;
        }
        self.around.add(Stage::Output, since, 0);
        Ok(())
    }

    /// The end of the run: the files written, then the report and last
    /// the summary (its presence marks a finished run).
    fn finish(
        mut self,
        comm: &dyn crate::par::Comm,
        started: Instant,
        steps_at_start: u64,
    ) -> Result<Summary, RunError> {
        let (case, model, plan, state) = (self.case, self.model, self.plan, &self.state);
        // The run's time includes the wait for its files.
        let since = Instant::now();
        self.snaps.writer.finish()?;
        self.around.extend(Stage::Output, since);
        let wall = started.elapsed().as_secs_f64();
        let mut profile = self.stepper.profile().clone();
        profile.merge(&self.around);
        let energy = self.stepper.energy(state);
        let p = self.stepper.momentum(state);
        let fragments = model
            .fracture
            .as_ref()
            .and_then(|f| self.snaps.last.as_ref().map(|x| x.summary(f.min_particles)));
        let n = model.particles.len();
        let summary = Summary {
            laws: fragments
                .as_ref()
                .and_then(|f| crate::laws::Comparison::of(case, model, f, state.time)),
            schema_version: SCHEMA_VERSION,
            case: case.name.clone(),
            dimension: D,
            particles: n,
            quadrature_points: model.quadrature.len(),
            steps: state.step,
            time: state.time,
            dt: plan.dt,
            dt_after: (!plan.schedule.is_uniform()).then_some(plan.schedule.then),
            cracks_after_dt_until: (!plan.schedule.is_uniform() && model.fracture.is_some()).then(|| {
                let switch = plan.schedule.switch_time();
                state
                    .cracks
                    .list
                    .iter()
                    .filter(|c| matches!(c.kind, CrackKind::Nucleation | CrackKind::Propagation) && c.time > switch)
                    .count()
            }),
            dt_critical: plan.critical.dt_critical,
            threads: rayon::current_num_threads(),
            ranks: comm.size(),
            wall_seconds: wall,
            particle_steps_per_second: (state.step - steps_at_start) as f64 * n as f64 / wall.max(1e-9),
            energy,
            momentum: p.iter().copied().collect(),
            cracks: model
                .fracture
                .as_ref()
                .map(|f| CrackSummary::of(model, &state.cracks, &f.law)),
            fragments,
            profile: profile.rows(),
        };
        let json = serde_json::to_vec_pretty(&summary).map_err(|e| OutputError {
            path: self.out.join("summary.json"),
            source: std::io::Error::other(e),
        })?;
        if self.snaps.writes {
            Dim::report(case, &self.stepper, state, self.snaps.last.take(), &summary, self.out)?;
            // The summary last: its presence marks a finished run.
            write_atomic(&self.out.join("summary.json"), &json)?;
        }
        Ok(summary)
    }
}

/// B15's criterion without MPI: runs on 2 and 3 ranks, each a thread of
/// this process ([`crate::par::Threads`]), give every output file of one
/// rank's run, bit for bit. The many-rank code paths (the halo, the shared
/// ranges, the sums over ranks, the candidates' gather, the owners' loads
/// and work terms, the stop flags) then run in the plain test suite.
#[cfg(test)]
mod ranks_as_threads {
    use super::{plan, run_differences, run_on_ranks, RunDimension, Summary};
    use crate::dim::{Dim, Dimension};
    use crate::par::{Comm, Serial, Threads};
    use crate::{Case, Model};
    use std::path::Path;

    /// An example case (or the built-in default, `None`) with the tables
    /// `more` added at its end and `sets`.
    fn case(file: Option<&str>, more: &str, sets: &[&str]) -> Case {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        match file {
            None => Case::default_case(&sets),
            Some(f) => {
                let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples").join(f);
                let text = std::fs::read_to_string(&path).expect("an example") + more;
                Case::from_text(&path.display().to_string(), &text, &sets)
            }
        }
        .expect("a valid case")
    }

    /// Bytes a run's profile counts in its exchange stage (0 without one).
    fn exchanged(s: &Summary) -> f64 {
        s.profile
            .iter()
            .find(|r| r.stage == "exchange")
            .map_or(0.0, |r| r.bytes)
    }

    /// Runs `model` on one rank and on 2 and 3 thread ranks and asserts
    /// that every output is the same and that each rank of a many-rank
    /// run exchanged data (the work was spread, not repeated whole on
    /// every rank); returns the one-rank summary and each rank count's
    /// summaries.
    fn same_on_ranks<const D: usize>(name: &str, case: &Case, model: &Model<D>) -> (Summary, Vec<Vec<Summary>>)
    where
        Dim: Dimension<D> + RunDimension<D>,
    {
        let root = std::env::temp_dir().join(format!("cpm-ranks-as-threads-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let p = plan(case, model, rayon::current_num_threads());
        let go = |comm: &dyn Comm, dir: &Path| {
            run_on_ranks(case, model, &p, dir, None, None, &mut |_| {}, comm).expect("a run")
        };
        let one = root.join("ranks-1");
        let single = go(&Serial, &one);
        assert_eq!(exchanged(&single), 0.0, "{name}: one rank exchanges nothing");
        let mut many = Vec::new();
        for n in [2, 3] {
            let dir = root.join(format!("ranks-{n}"));
            let summaries = Threads::run(n, |comm| go(comm, &dir));
            let d = run_differences(&one, &dir);
            assert!(d.is_empty(), "{name}: {n} ranks differ from one in {d:?}");
            for (k, s) in summaries.iter().enumerate() {
                assert!(s.ranks == n && exchanged(s) > 0.0, "{name}: rank {k} of {n}");
            }
            many.push(summaries);
        }
        let _ = std::fs::remove_dir_all(&root);
        (single, many)
    }

    /// Elastic: the halo of displacements and stresses, the sums by
    /// chunks over ranks, the prescribed velocities' and the loads' work
    /// terms from their owners; in 2D and 3D. The bars are widened so that
    /// each rank holds several of the sums' chunks (2048 entries): the
    /// order in which a rank's chunks join the others' is then tested too.
    /// The 2D bar is pulled at its right end by a ramped traction as well.
    #[test]
    fn elastic_bars_give_the_same_bits_on_2_and_3_ranks() {
        // What an elastic run exchanges is the halo: each rank far less
        // than the whole ranges a run with fracture exchanges every step.
        fn halo_only<const D: usize>(model: &Model<D>, many: &[Vec<Summary>])
        where
            Dim: Dimension<D>,
        {
            for summaries in many {
                let loads = crate::par::Partition::new(model, summaries.len()).loads(model);
                for (s, load) in summaries.iter().zip(&loads) {
                    let whole = s.steps as f64 * load.exchanged_bytes as f64;
                    assert!(exchanged(s) < 0.5 * whole, "{} against {whole}", exchanged(s));
                }
            }
        }
        let pull = "[[boundary]]\nregion = { edge = \"right\" }\ntraction = [2e6, 1e6]\n\
                    time_function = { kind = \"ramp\", start = 0.0, duration = 4e-6 }\n";
        let c = case(Some("bar-wave.toml"), pull, &["time.end=10e-6", "geometry.height=0.06"]);
        let model = crate::build(&c).expect("a model");
        let (s, many) = same_on_ranks("bar", &c, &model);
        assert!(
            s.energy.external_work != 0.0,
            "the comparison must cover the external work"
        );
        halo_only(&model, &many);
        let c = case(
            Some("bar-wave-3d.toml"),
            "",
            &["time.end=4e-6", "geometry.height=0.012", "geometry.depth=0.012"],
        );
        let model = crate::model::build_solid(&c).expect("a model");
        let (s, many) = same_on_ranks("bar-3d", &c, &model);
        assert!(
            s.energy.external_work != 0.0,
            "the comparison must cover the external work"
        );
        halo_only(&model, &many);
    }

    /// The paper's model (damage, the stability criterion, cohesive
    /// cracks, zones, Weibull strength) while its cracks form, open and
    /// make fragments: the shared ranges, the candidates' gather.
    #[test]
    fn the_default_case_gives_the_same_bits_on_2_and_3_ranks() {
        let c = case(None, "", &["time.end=8e-8"]);
        let (s, _) = same_on_ranks("default", &c, &crate::build(&c).expect("a model"));
        let cracked = s.cracks.as_ref().map_or(0, |k| k.cracked_particles);
        let fragments = s.fragments.as_ref().map_or(0, |f| f.count);
        assert!(
            cracked > 100 && fragments > 10,
            "the comparison must cover fracture: {cracked}, {fragments}"
        );
    }

    /// B9's plate, coarse (the crack-tip rule, traction loads on the
    /// owners' particles).
    #[test]
    fn the_b9_plate_gives_the_same_bits_on_2_and_3_ranks() {
        let c = case(
            Some("b9-branching.toml"),
            "",
            &["discretization.spacing=1e-3", "time.end=40e-6"],
        );
        let (s, _) = same_on_ranks("b9", &c, &crate::build(&c).expect("a model"));
        let cracked = s.cracks.as_ref().map_or(0, |k| k.cracked_particles);
        assert!(cracked > 10, "the comparison must cover crack growth: {cracked}");
    }
}
