//! Parameter sweeps over seeds (MODEL.md 6, "Ensembles"): the Cartesian
//! product of `--vary key=v1,v2,...` values times `seeds` seeds, each run in
//! its own subdirectory. A run is finished when its `summary.json` exists
//! (written last, by rename); a rerun of the same sweep skips finished runs
//! and redoes the others from the start, so an interrupted sweep loses at
//! most the runs in progress. `sweep.csv` and `sweep_summary.csv` are
//! rebuilt from the summaries after every run.

use crate::case::{Case, CaseErrors};
use crate::output::{write_atomic, OutputError};
use crate::run::{plan, run_from, RunError};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

/// File in a sweep directory that records what the sweep is.
pub const MANIFEST: &str = "sweep.json";

/// A sweep definition.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Sweep {
    /// Case file name (for messages).
    pub case_name: String,
    /// Case text.
    pub case_text: String,
    /// `--set` overrides applied to every run.
    pub sets: Vec<String>,
    /// Varied keys and their values (as `--set` values).
    pub vary: Vec<(String, Vec<String>)>,
    /// Seeds per parameter point: the case's seed plus 0, 1, ...
    pub seeds: u64,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// Parameter point index (row-major over `vary`).
    pub point: usize,
    /// The varied values of the point.
    pub values: Vec<String>,
    /// Seed.
    pub seed: u64,
    /// Subdirectory name.
    pub dir: String,
    /// Overrides of this run (the sweep's, the point's, the seed).
    pub sets: Vec<String>,
}

/// Why a sweep could not run.
#[derive(Debug, thiserror::Error)]
pub enum SweepError {
    /// Bad `--vary` argument.
    #[error("--vary {arg}: {why}")]
    Vary {
        /// The argument.
        arg: String,
        /// What is wrong.
        why: String,
    },
    /// A run's case is invalid.
    #[error("the sweep's run {dir} ({sets}) is not a valid case:\n{source}")]
    Case {
        /// Run directory.
        dir: String,
        /// Its overrides.
        sets: String,
        /// The errors.
        source: CaseErrors,
    },
    /// The directory holds another sweep.
    #[error(
        "{0} holds a different sweep (its {MANIFEST} differs); choose another --out, or pass --force to start it over"
    )]
    Different(PathBuf),
    /// The directory holds a single run's results.
    #[error("{0} holds a run's results, not a sweep; choose another --out")]
    NotASweep(PathBuf),
    /// Writing failed.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The sweep could not start on rank 0 (which says why).
    #[error("the sweep could not start on rank 0 (its message says why)")]
    OnRoot,
    /// Stopped by a signal.
    #[error("stopped with {finished} of {total} runs finished; rerun the same command to do the rest")]
    Interrupted {
        /// Finished runs.
        finished: usize,
        /// All runs.
        total: usize,
    },
}

/// Splits `s` at `sep` outside brackets, braces and quotes.
fn split_outside(s: &str, sep: char) -> Vec<String> {
    let mut out = Vec::new();
    let (mut depth, mut quote, mut cur) = (0i32, false, String::new());
    for ch in s.chars() {
        match ch {
            '"' => quote = !quote,
            '[' | '{' if !quote => depth += 1,
            ']' | '}' if !quote => depth -= 1,
            c if c == sep && !quote && depth == 0 => {
                out.push(std::mem::take(&mut cur).trim().to_string());
                continue;
            }
            _ => {}
        }
        cur.push(ch);
    }
    out.push(cur.trim().to_string());
    out
}

/// Splits `key=v1,v2,...` (commas inside brackets, braces or quotes do not
/// split). Keys varied together are joined by `&`, and so are their values:
/// `cohesive.strength.modulus&damage.eps0.modulus=5&5,40&40`.
pub fn parse_vary(arg: &str) -> Result<(String, Vec<String>), SweepError> {
    let bad = |why: &str| SweepError::Vary {
        arg: arg.to_string(),
        why: why.to_string(),
    };
    let (key, list) = arg
        .split_once('=')
        .ok_or_else(|| bad("expected KEY=V1,V2,... (e.g. initial_velocity.strain_rate=1e4,1e5)"))?;
    let key = key.trim();
    if key.is_empty() {
        return Err(bad("the key before `=` is empty"));
    }
    let values = split_outside(list, ',');
    if values.iter().any(String::is_empty) {
        return Err(bad("an empty value in the list"));
    }
    let keys: Vec<&str> = key.split('&').map(str::trim).collect();
    if keys.iter().any(|k| k.is_empty()) {
        return Err(bad("an empty key in the `&` list"));
    }
    if keys.contains(&"seed") {
        return Err(bad("vary the seed with --seeds N"));
    }
    for v in &values {
        let parts = split_outside(v, '&');
        if parts.len() != keys.len() || parts.iter().any(String::is_empty) {
            return Err(bad(&format!(
                "value `{v}` has {} `&`-separated parts for {} keys",
                parts.len(),
                keys.len()
            )));
        }
    }
    Ok((keys.join("&"), values))
}

impl Sweep {
    /// The case's own seed (the first seed of every point).
    fn base_seed(&self) -> Result<u64, SweepError> {
        Ok(self.case(&self.sets, "the sweep")?.seed)
    }

    fn case(&self, sets: &[String], dir: &str) -> Result<Case, SweepError> {
        Case::from_text(&self.case_name, &self.case_text, sets).map_err(|source| SweepError::Case {
            dir: dir.to_string(),
            sets: sets.join(" "),
            source,
        })
    }

    /// Every run, point-major then seed.
    pub fn runs(&self) -> Result<Vec<RunSpec>, SweepError> {
        let base = self.base_seed()?;
        let mut points: Vec<Vec<String>> = vec![Vec::new()];
        for (_, values) in &self.vary {
            points = points
                .into_iter()
                .flat_map(|p| {
                    values.iter().map(move |v| {
                        let mut q = p.clone();
                        q.push(v.clone());
                        q
                    })
                })
                .collect();
        }
        let mut out = Vec::new();
        for (k, values) in points.into_iter().enumerate() {
            for s in 0..self.seeds {
                let seed = base + s;
                let mut sets = self.sets.clone();
                for ((key, _), v) in self.vary.iter().zip(&values) {
                    for (k, x) in key.split('&').zip(split_outside(v, '&')) {
                        sets.push(format!("{k}={x}"));
                    }
                }
                sets.push(format!("seed={seed}"));
                out.push(RunSpec {
                    point: k,
                    values: values.clone(),
                    seed,
                    dir: format!("point{k:03}-seed{seed}"),
                    sets,
                });
            }
        }
        Ok(out)
    }

    /// Validates every run's case (all errors of the first bad run).
    pub fn validate(&self) -> Result<Vec<(RunSpec, Case)>, SweepError> {
        self.runs()?
            .into_iter()
            .map(|r| {
                let c = self.case(&r.sets, &r.dir)?;
                Ok((r, c))
            })
            .collect()
    }
}

/// What happened to each run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Finished earlier (skipped now).
    Skipped,
    /// Finished now.
    Finished,
    /// Failed (the rest went on).
    Failed(String),
    /// Not started or stopped by a signal.
    Unfinished,
}

/// Runs the sweep into `out`, `jobs` runs at a time; `report` is called
/// after each run. Stops starting runs when `stop` is set.
pub fn execute(
    sweep: &Sweep,
    out: &Path,
    jobs: usize,
    force: bool,
    stop: Option<&AtomicBool>,
    report: &(dyn Fn(&RunSpec, &Outcome, usize, usize) + Sync),
) -> Result<Vec<(RunSpec, Outcome)>, SweepError> {
    execute_on_ranks(sweep, out, jobs, force, stop, report, &crate::par::Serial)
}

/// [`execute`] spread over the ranks of `comm`: rank r runs the runs r,
/// r + ranks, ... (each on its own threads, `jobs` at a time); rank 0
/// prepares the directory and writes the tables, which are those of one
/// rank (they are read from the runs' summaries). Every rank returns every
/// run's outcome (those of other ranks' runs read from their directories).
pub fn execute_on_ranks(
    sweep: &Sweep,
    out: &Path,
    jobs: usize,
    force: bool,
    stop: Option<&AtomicBool>,
    report: &(dyn Fn(&RunSpec, &Outcome, usize, usize) + Sync),
    comm: &dyn crate::par::Comm,
) -> Result<Vec<(RunSpec, Outcome)>, SweepError> {
    let runs = sweep.validate()?;
    let (rank, ranks, root) = (comm.rank(), comm.size(), comm.is_root());
    let prepared = if root { prepare(sweep, out, force) } else { Ok(()) };
    if ranks > 1 && comm.any(u32::from(prepared.is_err())) != 0 {
        prepared?;
        return Err(SweepError::OnRoot);
    }
    prepared?;
    let total = runs.len();
    let mine: Vec<usize> = (rank..total).step_by(ranks).collect();
    let done = Mutex::new(0usize);
    let results: Mutex<Vec<(usize, Outcome)>> = Mutex::new(Vec::new());
    let specs: Vec<RunSpec> = runs.iter().map(|r| r.0.clone()).collect();
    let one = |k: usize| {
        let (spec, case) = &runs[k];
        let dir = out.join(&spec.dir);
        let outcome = if dir.join("summary.json").is_file() {
            Outcome::Skipped
        } else if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            Outcome::Unfinished
        } else {
            run_one(case, &dir, stop)
        };
        let n = {
            let mut d = done.lock().unwrap_or_else(|e| e.into_inner());
            *d += 1;
            *d
        };
        if outcome != Outcome::Unfinished && root {
            // Tables after every run, so that a stopped sweep shows what it has.
            let _ = write_tables(sweep, &specs, out);
        }
        report(spec, &outcome, n, mine.len());
        results.lock().unwrap_or_else(|e| e.into_inner()).push((k, outcome));
    };
    // Each job runs its case on the global pool (deterministic for any
    // thread count); `jobs` only bounds how many run at once.
    let next = Mutex::new(0usize);
    std::thread::scope(|s| {
        for _ in 0..jobs.max(1) {
            s.spawn(|| loop {
                let k = {
                    let mut n = next.lock().unwrap_or_else(|e| e.into_inner());
                    let k = *n;
                    *n += 1;
                    k
                };
                let Some(&k) = mine.get(k) else {
                    break;
                };
                one(k);
            });
        }
    });
    let mut results = results.into_inner().unwrap_or_else(|e| e.into_inner());
    if ranks > 1 {
        // Every rank's runs are over (or stopped): their directories tell.
        comm.any(0);
        for k in (0..total).filter(|k| k % ranks != rank) {
            results.push((k, Outcome::of_directory(&out.join(&specs[k].dir))));
        }
    }
    if root {
        write_tables(sweep, &specs, out)?;
    }
    results.sort_by_key(|r| r.0);
    let results: Vec<(RunSpec, Outcome)> = results.into_iter().map(|(k, o)| (specs[k].clone(), o)).collect();
    let finished = results
        .iter()
        .filter(|r| matches!(r.1, Outcome::Skipped | Outcome::Finished))
        .count();
    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) && finished < total {
        return Err(SweepError::Interrupted { finished, total });
    }
    Ok(results)
}

/// Creates the sweep directory or checks that it holds this sweep.
fn prepare(sweep: &Sweep, out: &Path, force: bool) -> Result<(), SweepError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| OutputError { path, source }
    };
    let manifest = out.join(MANIFEST);
    if out.join("summary.json").is_file() || out.join("history.csv").is_file() {
        return Err(SweepError::NotASweep(out.to_path_buf()));
    }
    if manifest.is_file() {
        let text = std::fs::read_to_string(&manifest).map_err(io(&manifest))?;
        let same = serde_json::from_str::<Sweep>(&text).is_ok_and(|s| &s == sweep);
        if !same {
            if !force {
                return Err(SweepError::Different(out.to_path_buf()));
            }
            for r in sweep.runs()? {
                let d = out.join(&r.dir);
                if d.is_dir() {
                    std::fs::remove_dir_all(&d).map_err(io(&d))?;
                }
            }
        }
    }
    std::fs::create_dir_all(out).map_err(io(out))?;
    let json = serde_json::to_vec_pretty(sweep).map_err(|e| OutputError {
        path: manifest.clone(),
        source: std::io::Error::other(e),
    })?;
    write_atomic(&manifest, &json)?;
    Ok(())
}

impl Outcome {
    /// The outcome of another rank's run, from its directory: finished
    /// (`summary.json`), failed (`failed.txt`, with its message) or not.
    fn of_directory(dir: &Path) -> Self {
        if dir.join("summary.json").is_file() {
            Outcome::Finished
        } else if let Ok(e) = std::fs::read_to_string(dir.join("failed.txt")) {
            Outcome::Failed(e)
        } else {
            Outcome::Unfinished
        }
    }
}

/// One run from the start (a leftover of an unfinished run is replaced).
fn run_one(case: &Case, dir: &Path, stop: Option<&AtomicBool>) -> Outcome {
    let result = (|| -> Result<(), String> {
        if dir.exists() {
            std::fs::remove_dir_all(dir).map_err(|e| format!("cannot clear {}: {e}", dir.display()))?;
        }
        let run = if case.dimension == 3 {
            let model = crate::model::build_solid(case).map_err(|e| e.to_string())?;
            let p = plan(case, &model, rayon::current_num_threads());
            run_from(case, &model, &p, dir, None, stop, &mut |_| {})
        } else {
            let model = crate::model::build(case).map_err(|e| e.to_string())?;
            let p = plan(case, &model, rayon::current_num_threads());
            run_from(case, &model, &p, dir, None, stop, &mut |_| {})
        };
        match run {
            Ok(_) => Ok(()),
            Err(RunError::Interrupted { .. }) => Err(String::new()),
            Err(e) => Err(e.to_string()),
        }
    })();
    match result {
        Ok(()) => Outcome::Finished,
        Err(e) if e.is_empty() => Outcome::Unfinished,
        Err(e) => {
            let _ = std::fs::create_dir_all(dir);
            let _ = write_atomic(&dir.join("failed.txt"), e.as_bytes());
            Outcome::Failed(e)
        }
    }
}

/// Figures of one finished run, read from its `summary.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunFigures {
    /// Fragments with at least the minimum particles.
    pub fragments: f64,
    /// All pieces.
    pub pieces: f64,
    /// Mean arc length of the fragments of a ring (NaN for other bodies) (m).
    pub mean_arc_length: f64,
    /// Median arc length of the fragments of a ring (NaN for other bodies) (m).
    pub median_arc_length: f64,
    /// Mean equivalent diameter `sqrt(4 A / pi)` (m).
    pub mean_equivalent_diameter: f64,
    /// Median equivalent diameter (m).
    pub median_equivalent_diameter: f64,
    /// Nucleations.
    pub nucleations: f64,
    /// Kinetic energy (J/m).
    pub kinetic: f64,
    /// Strain energy (J/m).
    pub strain: f64,
    /// Cohesive dissipation (J/m).
    pub dissipated_cohesive: f64,
    /// Damage dissipation (J/m).
    pub dissipated_damage: f64,
    /// Energy balance error.
    pub balance_error: f64,
    /// Crack length (m).
    pub crack_length: f64,
    /// Fully open crack length (m).
    pub open_length: f64,
    /// Cohesive dissipation at the fully open points (J/m).
    pub dissipated_open: f64,
    /// Cohesive dissipation at the other points (J/m).
    pub dissipated_partly_open: f64,
    /// ZMR size for the run's rate, if it has one (m).
    pub zhou_molinari_ramesh: f64,
    /// Mean arc length of the 1D cohesive chain's fragments at the run's
    /// time, if computed (m).
    pub chain_mean_arc_length: f64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// The laws' sizes: Glenn-Chudnovsky, Grady, Mott (NaN when absent) (m).
    pub other_laws: [f64; 3],
    /// Ring circumference, NaN for other bodies (m).
    pub length: f64,
}

/// Statistics reported per run, in column order (wall time apart).
const STATS: [&str; 18] = [
    "fragments",
    "pieces",
    "mean_arc_length",
    "median_arc_length",
    "mean_equivalent_diameter",
    "median_equivalent_diameter",
    "nucleations",
    "kinetic",
    "strain",
    "dissipated_cohesive",
    "dissipated_damage",
    "balance_error",
    "crack_length",
    "open_length",
    "dissipated_open",
    "dissipated_partly_open",
    "zhou_molinari_ramesh",
    "chain_mean_arc_length",
];

impl RunFigures {
    /// Reads a run directory's `summary.json`; `None` when unfinished.
    pub fn read(dir: &Path) -> Option<Self> {
        let text = std::fs::read_to_string(dir.join("summary.json")).ok()?;
        let v: serde_json::Value = serde_json::from_str(&text).ok()?;
        let num = |path: &[&str]| {
            let mut x = &v;
            for p in path {
                x = x.get(p)?;
            }
            x.as_f64()
        };
        let nan = f64::NAN;
        Some(RunFigures {
            fragments: num(&["fragments", "count_min_particles"]).unwrap_or(nan),
            pieces: num(&["fragments", "count"]).unwrap_or(nan),
            mean_arc_length: num(&["fragments", "mean_arc_length"]).unwrap_or(nan),
            median_arc_length: num(&["fragments", "median_arc_length"]).unwrap_or(nan),
            mean_equivalent_diameter: num(&["fragments", "mean_equivalent_diameter"]).unwrap_or(nan),
            median_equivalent_diameter: num(&["fragments", "median_equivalent_diameter"]).unwrap_or(nan),
            nucleations: num(&["cracks", "nucleations"]).unwrap_or(nan),
            kinetic: num(&["energy", "kinetic"]).unwrap_or(nan),
            strain: num(&["energy", "strain"]).unwrap_or(nan),
            dissipated_cohesive: num(&["energy", "dissipated_cohesive"]).unwrap_or(nan),
            dissipated_damage: num(&["energy", "dissipated_damage"]).unwrap_or(nan),
            balance_error: num(&["energy", "balance_error"]).unwrap_or(nan),
            crack_length: num(&["cracks", "crack_length"]).unwrap_or(nan),
            open_length: num(&["cracks", "open_length"]).unwrap_or(nan),
            dissipated_open: num(&["cracks", "dissipated_open"]).unwrap_or(nan),
            dissipated_partly_open: num(&["cracks", "dissipated_partly_open"]).unwrap_or(nan),
            zhou_molinari_ramesh: num(&["laws", "zhou_molinari_ramesh"]).unwrap_or(nan),
            chain_mean_arc_length: num(&["laws", "chain", "mean_arc_length"]).unwrap_or(nan),
            wall_seconds: num(&["wall_seconds"]).unwrap_or(nan),
            other_laws: [
                num(&["laws", "glenn_chudnovsky"]).unwrap_or(nan),
                num(&["laws", "grady"]).unwrap_or(nan),
                num(&["laws", "mott"]).unwrap_or(nan),
            ],
            length: num(&["laws", "length"]).unwrap_or(nan),
        })
    }

    /// The statistics in [`STATS`] order.
    pub fn stats(&self) -> [f64; 18] {
        [
            self.fragments,
            self.pieces,
            self.mean_arc_length,
            self.median_arc_length,
            self.mean_equivalent_diameter,
            self.median_equivalent_diameter,
            self.nucleations,
            self.kinetic,
            self.strain,
            self.dissipated_cohesive,
            self.dissipated_damage,
            self.balance_error,
            self.crack_length,
            self.open_length,
            self.dissipated_open,
            self.dissipated_partly_open,
            self.zhou_molinari_ramesh,
            self.chain_mean_arc_length,
        ]
    }

    /// The size the laws compare with: the mean arc length of a ring's
    /// fragments, else their mean equivalent diameter (m).
    pub fn size_for_laws(&self) -> f64 {
        if self.mean_arc_length.is_finite() {
            self.mean_arc_length
        } else {
            self.mean_equivalent_diameter
        }
    }
}

/// Two-sided 95 % Student t quantile for `dof` degrees of freedom.
pub fn t95(dof: usize) -> f64 {
    const T: [f64; 30] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160, 2.145, 2.131,
        2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
    ];
    match dof {
        0 => f64::NAN,
        d if d <= 30 => T[d - 1],
        _ => 1.96,
    }
}

/// Mean, sample standard deviation and 95 % interval of the mean.
pub fn mean_interval(xs: &[f64]) -> (f64, f64, f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, f64::NAN, f64::NAN, f64::NAN);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let std = var.sqrt();
    let half = t95(n - 1) * std / (n as f64).sqrt();
    (mean, std, mean - half, mean + half)
}

/// Per parameter point: its values and the figures of its finished runs.
pub type PointFigures = Vec<(Vec<String>, Vec<RunFigures>)>;

/// Reads the finished runs of `specs` under `out`, by parameter point.
pub fn collect(specs: &[RunSpec], out: &Path) -> PointFigures {
    let mut points: PointFigures = Vec::new();
    for r in specs {
        if points.len() <= r.point {
            points.push((r.values.clone(), Vec::new()));
        }
        if let Some(f) = RunFigures::read(&out.join(&r.dir)) {
            points[r.point].1.push(f);
        }
    }
    points
}

/// Rewrites `sweep.csv` and `sweep_summary.csv` from the run directories.
pub fn write_tables(sweep: &Sweep, specs: &[RunSpec], out: &Path) -> Result<(), OutputError> {
    let keys: Vec<&str> = sweep.vary.iter().map(|v| v.0.as_str()).collect();
    let g = |x: f64| format!("{x:.9e}");
    let mut rows = String::new();
    let _ = write!(rows, "point,");
    for k in &keys {
        let _ = write!(rows, "{k},");
    }
    let _ = writeln!(rows, "seed,status,{},wall_seconds", STATS.join(","));
    for r in specs {
        let dir = out.join(&r.dir);
        let _ = write!(rows, "{},", r.point);
        for v in &r.values {
            let _ = write!(rows, "{},", csv_field(v));
        }
        let _ = write!(rows, "{},", r.seed);
        match RunFigures::read(&dir) {
            Some(f) => {
                let stats: Vec<String> = f.stats().iter().map(|&x| g(x)).collect();
                let _ = writeln!(rows, "finished,{},{}", stats.join(","), g(f.wall_seconds));
            }
            None => {
                let status = if dir.join("failed.txt").is_file() {
                    "failed"
                } else {
                    "unfinished"
                };
                let _ = writeln!(rows, "{status}{}", ",".repeat(STATS.len() + 1));
            }
        }
    }
    write_atomic(&out.join("sweep.csv"), rows.as_bytes())?;

    let mut sum = String::from("point,");
    for k in &keys {
        let _ = write!(sum, "{k},");
    }
    let _ = write!(sum, "runs");
    for s in STATS {
        let _ = write!(sum, ",{s}_mean,{s}_std,{s}_ci95_low,{s}_ci95_high");
    }
    sum.push('\n');
    for (k, (values, figs)) in collect(specs, out).iter().enumerate() {
        let _ = write!(sum, "{k},");
        for v in values {
            let _ = write!(sum, "{},", csv_field(v));
        }
        let _ = write!(sum, "{}", figs.len());
        for i in 0..STATS.len() {
            let xs: Vec<f64> = figs.iter().map(|f| f.stats()[i]).collect();
            let (m, s, lo, hi) = mean_interval(&xs);
            let _ = write!(sum, ",{},{},{},{}", g(m), g(s), g(lo), g(hi));
        }
        sum.push('\n');
    }
    write_atomic(&out.join("sweep_summary.csv"), sum.as_bytes())?;
    write_report(sweep, specs, out)
}

/// A figure read from a run.
type Stat = dyn Fn(&RunFigures) -> f64;

/// Picture of a sweep.
pub const SWEEP_PNG: &str = "sweep.png";

/// `sweep.png` (mean size and count against the first varied key, one
/// series per combination of the others, laws as curves) and `report.md`.
fn write_report(sweep: &Sweep, specs: &[RunSpec], out: &Path) -> Result<(), OutputError> {
    use crate::output::pictures::{Curve, Series};
    let points = collect(specs, out);
    let Some((x_key, _)) = sweep.vary.first() else {
        return Ok(());
    };
    // Tied keys: the first one's values make the axis.
    let x_key = x_key.split('&').next().unwrap_or(x_key).to_string();
    let xs: Vec<Option<f64>> = points
        .iter()
        .map(|(v, _)| split_outside(&v[0], '&')[0].parse::<f64>().ok())
        .collect();
    let numeric = xs.iter().all(Option::is_some);
    let log = numeric && xs.iter().all(|x| x.is_some_and(|x| x > 0.0));
    let x_of = |k: usize| if numeric { xs[k].unwrap_or(k as f64) } else { k as f64 };
    let mut groups: Vec<(String, Vec<usize>)> = Vec::new();
    for (k, (values, _)) in points.iter().enumerate() {
        let key = sweep
            .vary
            .iter()
            .skip(1)
            .zip(values.iter().skip(1))
            .map(|((name, _), v)| {
                // Tied keys: the first one, by its last component.
                let first = name.split('&').next().unwrap_or(name);
                let short = first.rsplit('.').next().unwrap_or(first);
                format!("{short} = {}", split_outside(v, '&')[0])
            })
            .collect::<Vec<_>>()
            .join(", ");
        match groups.iter_mut().find(|g| g.0 == key) {
            Some(g) => g.1.push(k),
            None => groups.push((key, vec![k])),
        }
    }
    let stat = |k: usize, f: &dyn Fn(&RunFigures) -> f64| {
        let v: Vec<f64> = points[k].1.iter().map(f).collect();
        let (m, _, lo, hi) = mean_interval(&v);
        (
            x_of(k),
            m,
            if lo.is_finite() { lo } else { m },
            if hi.is_finite() { hi } else { m },
        )
    };
    let series = |f: &dyn Fn(&RunFigures) -> f64| -> Vec<Series> {
        groups
            .iter()
            .map(|(name, ks)| Series {
                name: if name.is_empty() {
                    "simulated (95 % interval)".into()
                } else {
                    name.clone()
                },
                points: ks
                    .iter()
                    .filter(|&&k| !points[k].1.is_empty())
                    .map(|&k| stat(k, f))
                    .collect(),
            })
            .collect()
    };
    let size = series(&|r: &RunFigures| r.size_for_laws());
    let count = series(&|r: &RunFigures| r.fragments);
    // Laws along the first group (the other keys at their first values).
    let first = groups.first().map(|g| g.1.clone()).unwrap_or_default();
    let law = |f: &dyn Fn(&RunFigures) -> f64| -> Vec<(f64, f64)> {
        let mut v: Vec<(f64, f64)> = first
            .iter()
            .filter_map(|&k| points[k].1.first().map(|r| (x_of(k), f(r))))
            .filter(|p| p.1.is_finite())
            .collect();
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        v
    };
    let names: [(&str, &Stat); 5] = [
        ("Zhou-Molinari-Ramesh", &|r| r.zhou_molinari_ramesh),
        ("1D cohesive chain", &|r| r.chain_mean_arc_length),
        ("Glenn-Chudnovsky", &|r| r.other_laws[0]),
        ("Grady", &|r| r.other_laws[1]),
        ("Mott (obscuration)", &|r| r.other_laws[2]),
    ];
    let mut size_laws = Vec::new();
    let mut count_laws = Vec::new();
    for (name, f) in names {
        let pts = law(f);
        if pts.is_empty() {
            continue;
        }
        let counts = law(&|r: &RunFigures| r.length / f(r));
        size_laws.push(Curve {
            name: name.into(),
            points: pts,
        });
        if !counts.is_empty() {
            count_laws.push(Curve {
                name: name.into(),
                points: counts,
            });
        }
    }
    let x_title = if numeric {
        x_key.clone()
    } else {
        format!("{x_key} (point index)")
    };
    let picture = crate::output::pictures::sweep(&x_title, &size, &count, &size_laws, &count_laws, log);
    crate::output::plot::write_picture(&out.join(SWEEP_PNG), picture)?;

    let g = |x: f64| if x.is_finite() { format!("{x:.4e}") } else { "-".into() };
    let mut r = String::new();
    let _ = writeln!(r, "# Sweep of `{}`\n", sweep.case_name);
    let _ = writeln!(
        r,
        "{} seed(s) per point; overrides: {}. Tables: `sweep.csv` (one row per run), `sweep_summary.csv` (per point: mean, standard deviation, 95 % interval).\n",
        sweep.seeds,
        if sweep.sets.is_empty() { "none".to_string() } else { format!("`{}`", sweep.sets.join("`, `")) }
    );
    let _ = writeln!(r, "![sweep]({SWEEP_PNG})\n");
    let ring = points
        .iter()
        .flat_map(|p| p.1.iter())
        .any(|r| r.mean_arc_length.is_finite());
    let size_name = if ring {
        "mean arc length (m)"
    } else {
        "mean equivalent diameter (m)"
    };
    let mut head: Vec<&str> = sweep.vary.iter().map(|v| v.0.as_str()).collect();
    head.extend([
        "runs",
        "fragments (mean +- std)",
        "95 % interval",
        size_name,
        "95 % interval (m)",
        "nucleations",
        "ZMR size (m)",
        "1D chain mean arc length (m)",
    ]);
    let rows: Vec<Vec<String>> = points
        .iter()
        .map(|(values, figs)| {
            let pick = |f: &dyn Fn(&RunFigures) -> f64| mean_interval(&figs.iter().map(f).collect::<Vec<_>>());
            let (n, ns, nlo, nhi) = pick(&|r| r.fragments);
            let (s, _, slo, shi) = pick(&|r| r.size_for_laws());
            let (nu, _, _, _) = pick(&|r| r.nucleations);
            let (z, _, _, _) = pick(&|r| r.zhou_molinari_ramesh);
            let (ch, _, _, _) = pick(&|r| r.chain_mean_arc_length);
            let mut row = values.clone();
            row.extend([
                figs.len().to_string(),
                format!("{n:.1} +- {ns:.1}"),
                format!("[{nlo:.1}, {nhi:.1}]"),
                g(s),
                format!("[{}, {}]", g(slo), g(shi)),
                format!("{nu:.1}"),
                g(z),
                g(ch),
            ]);
            row
        })
        .collect();
    crate::output::report::table(&mut r, &head, &rows);
    write_atomic(&out.join("report.md"), r.as_bytes())
}

fn csv_field(v: &str) -> String {
    if v.contains([',', '"', '\n']) {
        format!("\"{}\"", v.replace('"', "\"\""))
    } else {
        v.to_string()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vary_lists_split_outside_brackets() {
        let (k, v) = parse_vary("a.b=1e4, 3e4,[1,2],{ x = 1, y = 2 },\"p,q\"").expect("valid");
        assert_eq!(k, "a.b");
        assert_eq!(v, vec!["1e4", "3e4", "[1,2]", "{ x = 1, y = 2 }", "\"p,q\""]);
        assert!(parse_vary("novalue").is_err());
        assert!(parse_vary("=1,2").is_err());
        assert!(parse_vary("a=1,,2").is_err());
        assert!(parse_vary("seed=1,2").is_err());
        let (k, v) = parse_vary("a.m&b.m=5&5,40&{ x = 1 }").expect("tied keys");
        assert_eq!(
            (k.as_str(), v),
            ("a.m&b.m", vec!["5&5".to_string(), "40&{ x = 1 }".to_string()])
        );
        assert!(parse_vary("a&b=1,2&3").is_err(), "a value with too few parts");
    }

    #[test]
    fn interval_of_known_samples() {
        let (m, s, lo, hi) = mean_interval(&[1.0, 2.0, 3.0]);
        assert_eq!(m, 2.0);
        assert!((s - 1.0).abs() < 1e-15);
        // t(0.975, 2) = 4.303: half width 4.303 / sqrt(3).
        assert!((hi - m - 4.303 / 3f64.sqrt()).abs() < 1e-12 && (m - lo - (hi - m)).abs() < 1e-12);
    }
}
