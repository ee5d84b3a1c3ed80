//! `cpm`: the command line of the cracking particles method.
//!
//! Exit codes: 0 success; 2 bad input (case file or command line); 1 a
//! failure while running; 3 stopped by SIGINT/SIGTERM after writing a
//! checkpoint (`cpm resume DIR` continues).

use clap::{Parser, Subcommand};
use cpm::dim::{Dim, Dimension};
use cpm::par::{Comm, Serial};
use cpm::run::{default_out_dir, plan, Plan, Progress, RunDimension};
use cpm::Case;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::path::PathBuf;
use std::process::ExitCode;

/// Whether this process prints (rank 0 of an MPI run, or the only one).
static PRINTS: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(true);

fn prints() -> bool {
    PRINTS.load(std::sync::atomic::Ordering::Relaxed)
}

/// The ranks of this run (one without `mpirun`), set once at start.
static COMM: std::sync::OnceLock<&'static dyn Comm> = std::sync::OnceLock::new();

fn comm() -> &'static dyn Comm {
    COMM.get().copied().unwrap_or(&Serial)
}

/// `println!` that ignores a closed stdout (`cpm run | head` must not
/// panic), on the rank that prints.
macro_rules! say {
    ($($t:tt)*) => {{
        use std::io::Write;
        if prints() {
            let _ = writeln!(std::io::stdout(), $($t)*);
        }
    }};
}

/// `eprintln!` on the rank that prints.
macro_rules! tell {
    ($($t:tt)*) => {{
        if prints() {
            eprintln!($($t)*);
        }
    }};
}

#[derive(Parser)]
#[command(
    name = "cpm",
    version,
    about = "Cracking particles method: meshfree dynamic fracture and fragmentation"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct CaseArgs {
    /// Case file (TOML); the built-in default case when left out.
    case: Option<PathBuf>,
    /// Override a case key: `--set material.density=2450` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Go on although the case may not fit in memory, or the output
    /// directory holds another run's results (they are overwritten).
    #[arg(long)]
    force: bool,
}

#[derive(Subcommand)]
enum Command {
    /// Run a case and write its outputs.
    Run {
        #[command(flatten)]
        args: CaseArgs,
        /// Output directory (default: `[output] directory`, else `runs/<name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Keep `checkpoint.bin` after the run finishes (removed by default).
        #[arg(long)]
        keep_checkpoint: bool,
        /// Print the time and bytes per stage of the step (always in
        /// `summary.json`, `profile`).
        #[arg(long)]
        profile: bool,
    },
    /// Validate a case and print what the run will be, without running it.
    Check {
        #[command(flatten)]
        args: CaseArgs,
        /// Also print the decomposition a run on this many MPI ranks would
        /// use (particles, points and ghosts per rank, bytes per step).
        #[arg(long)]
        ranks: Option<usize>,
    },
    /// Continue a run from the latest checkpoint in its output directory.
    Resume {
        /// The run's output directory (holding checkpoint.bin).
        dir: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Keep `checkpoint.bin` after the run finishes (removed by default).
        #[arg(long)]
        keep_checkpoint: bool,
        /// Print the time and bytes per stage of the step.
        #[arg(long)]
        profile: bool,
    },
    /// Run a case over the Cartesian product of varied keys and seeds;
    /// rerunning the same command skips the runs already finished.
    Sweep {
        #[command(flatten)]
        args: CaseArgs,
        /// A key and its values: `--vary initial_velocity.strain_rate=1e4,1e5` (repeatable).
        #[arg(long, value_name = "KEY=V1,V2,...")]
        vary: Vec<String>,
        /// Seeds per parameter point: the case's seed, seed + 1, ...
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Sweep directory (default: `sweeps/<name>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Runs at a time (default: all cores for cases under 20 000
        /// particles, else 1; each run uses all threads either way).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Print the built-in default case (a starting point for your own).
    DefaultCase,
}

/// A failure with its exit code.
enum Failure {
    /// Bad input: exit 2.
    Input(String),
    /// Failure while running: exit 1.
    Run(String),
    /// Stopped by SIGINT / SIGTERM after writing a checkpoint: exit 3.
    Interrupted(String),
}

fn set_threads(threads: Option<usize>) -> Result<(), Failure> {
    // Ranks sharing a node share its cores.
    let local = comm().local_size();
    let threads = threads
        .or_else(|| (local > 1).then(|| (std::thread::available_parallelism().map_or(1, |n| n.get()) / local).max(1)));
    if let Some(n) = threads {
        if n == 0 {
            return Err(Failure::Input("error: --threads must be at least 1".into()));
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build_global()
            .map_err(|e| Failure::Run(format!("error: cannot start {n} threads: {e}")))?;
    }
    Ok(())
}

fn load(args: &CaseArgs) -> Result<Case, Failure> {
    set_threads(args.threads)?;
    let result = match &args.case {
        None => Case::default_case(&args.set),
        Some(path) => {
            let text = std::fs::read(path)
                .map_err(|e| Failure::Input(format!("error: cannot read case file {}: {e}", path.display())))?;
            let text = String::from_utf8(text)
                .map_err(|_| Failure::Input(format!("error: case file {} is not UTF-8 text", path.display())))?;
            Case::from_text(&path.display().to_string(), &text, &args.set)
        }
    };
    result.map_err(|e| Failure::Input(e.to_string()))
}

/// Refuses a case that will not fit in the machine's memory (before
/// building anything), unless `--force`.
fn guard_memory(case: &Case, force: bool) -> Result<(), Failure> {
    let (particles, bytes) = cpm::run::estimate_size(case);
    match cpm::run::available_memory() {
        Some(avail) if bytes > avail && !force => Err(Failure::Input(format!(
            "error: case `{}` needs about {} for about {:.3e} particles, but {} of memory is available; \
             coarsen [discretization] spacing, or pass --force to try anyway",
            case.name,
            human_bytes(bytes as usize),
            particles,
            human_bytes(avail as usize)
        ))),
        _ => {
            // With --force, ask for the memory first: a clean error now
            // rather than an abort half-way through the build.
            let mut probe: Vec<u8> = Vec::new();
            probe.try_reserve_exact(bytes as usize).map_err(|_| {
                Failure::Input(format!(
                    "error: case `{}` needs about {} for about {:.3e} particles, and that much memory cannot be allocated on this machine; coarsen [discretization] spacing",
                    case.name,
                    human_bytes(bytes as usize),
                    particles
                ))
            })?;
            Ok(())
        }
    }
}

/// Builds a case's model in its dimension.
trait Build<const D: usize>
where
    Dim: Dimension<D>,
{
    fn build(case: &Case) -> Result<cpm::Model<D>, cpm::model::BuildError>;
}

impl Build<2> for Dim {
    fn build(case: &Case) -> Result<cpm::Model<2>, cpm::model::BuildError> {
        cpm::build(case)
    }
}

impl Build<3> for Dim {
    fn build(case: &Case) -> Result<cpm::Model<3>, cpm::model::BuildError> {
        cpm::model::build_solid(case)
    }
}

fn build<const D: usize>(case: &Case) -> Result<cpm::Model<D>, Failure>
where
    Dim: Dimension<D> + Build<D>,
{
    <Dim as Build<D>>::build(case).map_err(|e| {
        Failure::Input(match e.key() {
            Some(key) => format!("error: {}: `{key}`: {e}", case.place(&key)),
            None => format!("error: cannot discretise case `{}`: {e}", case.name),
        })
    })
}

/// `cpm run` of a case in its dimension `D` (`Ok`: the output directory,
/// whether to keep the checkpoint, whether to print the profile), or `cpm
/// check` (`Err`: the ranks whose decomposition it prints, when more than one).
fn check_or_run<const D: usize>(
    case: &Case,
    args: &CaseArgs,
    run: Result<(PathBuf, bool, bool), usize>,
) -> Result<(), Failure>
where
    Dim: Dimension<D> + Build<D> + RunDimension<D>,
{
    let model = build::<D>(case)?;
    let p = plan(case, &model, rayon::current_num_threads());
    match run {
        Err(ranks) => {
            print_plan(case, &p, &default_out_dir(case));
            if ranks > 1 {
                let part = cpm::par::Partition::new(&model, ranks);
                print_decomposition(&part.loads(&model), rayon::current_num_threads());
            }
            refuse(&p, args.force)?;
            say!("ok: the case is valid");
            Ok(())
        }
        Ok((out, keep_checkpoint, profile)) => {
            print_plan(case, &p, &out);
            refuse(&p, args.force)?;
            execute(case, &model, &p, &out, None, keep_checkpoint, profile)
        }
    }
}

/// `cpm resume` of a run in its dimension `D`.
fn resume<const D: usize>(
    case: &Case,
    dir: &std::path::Path,
    keep_checkpoint: bool,
    profile: bool,
) -> Result<(), Failure>
where
    Dim: Dimension<D> + Build<D> + RunDimension<D>,
{
    let ck = cpm::output::checkpoint::Checkpoint::<D>::read(dir).map_err(|e| Failure::Input(format!("error: {e}")))?;
    let model = build::<D>(case)?;
    let p = plan(case, &model, rayon::current_num_threads());
    if p.dt.to_bits() != ck.dt.to_bits() || p.steps != ck.steps {
        return Err(Failure::Run(format!(
            "error: the checkpoint in {} was written with dt = {:e} s and {} steps, the case now gives dt = {:e} s and {} steps (another cpm version?); rerun it instead",
            dir.display(), ck.dt, ck.steps, p.dt, p.steps
        )));
    }
    say!(
        "resuming            {} at step {} of {} (t = {:.4e} s)",
        case.name,
        ck.state.step,
        p.steps,
        ck.state.time
    );
    execute(case, &model, &p, dir, Some(ck), keep_checkpoint, profile)
}

fn human_bytes(b: usize) -> String {
    let b = b as f64;
    if b > 1e12 {
        format!("{:.2} TB", b / 1e12)
    } else if b > 1e9 {
        format!("{:.2} GB", b / 1e9)
    } else if b > 1e6 {
        format!("{:.1} MB", b / 1e6)
    } else {
        format!("{:.0} kB", b / 1e3)
    }
}

fn print_plan(case: &Case, p: &Plan, out: &std::path::Path) {
    say!("case                 {}", case.name);
    say!("particles            {}", p.particles);
    say!(
        "quadrature points    {} ({} stored shape-function entries)",
        p.quadrature_points,
        p.row_entries
    );
    say!(
        "spacing              {:.4e} m (support radius {:.4e} m)",
        p.spacing,
        p.spacing * case.discretization.dilation
    );
    say!(
        "dt critical          {:.4e} s (power iteration, {} iterations, last change {:.1e}; spacing/c_d = {:.4e} s)",
        p.critical.dt_critical,
        p.critical.iterations,
        p.critical.last_change,
        p.critical.spacing_over_wave_speed
    );
    if p.schedule.is_uniform() {
        say!("dt                   {:.4e} s", p.dt);
    } else {
        let s = p.schedule;
        say!(
            "dt                   {:.4e} s for {} steps (to t = {:.4e} s), then {:.4e} s",
            s.first,
            s.first_steps,
            s.switch_time(),
            s.then
        );
    }
    say!("steps                {} to t = {:.4e} s", p.steps, case.time.end);
    say!("snapshots            {}", p.snapshots);
    say!("memory (estimate)    {}", human_bytes(p.memory_bytes));
    say!(
        "time (estimate)      {:.1} s on {} thread(s)",
        p.estimated_seconds,
        p.threads
    );
    say!("output directory     {}", out.display());
    for w in &p.warnings {
        tell!("warning: {w}");
    }
    for h in &p.hints {
        tell!("hint: {h}");
    }
}

/// Refuses a case the plan found unfit to run (exit 2), naming every
/// reason; with `--force` it only warns and runs (to see it fail).
fn refuse(p: &cpm::run::Plan, force: bool) -> Result<(), Failure> {
    if p.errors.is_empty() {
        return Ok(());
    }
    if force {
        for e in &p.errors {
            tell!("warning: {e} (running anyway: --force)");
        }
        return Ok(());
    }
    let what: Vec<String> = p.errors.iter().map(|e| format!("error: {e}")).collect();
    Err(Failure::Input(format!(
        "{}\n(pass --force to run it anyway)",
        what.join("\n")
    )))
}

fn main_inner(cli: Cli) -> Result<(), Failure> {
    match cli.command {
        Command::DefaultCase => {
            {
                use std::io::Write;
                let _ = write!(std::io::stdout(), "{}", cpm::case::DEFAULT_CASE);
            }
            Ok(())
        }
        Command::Check { args, ranks } => {
            if ranks == Some(0) {
                return Err(Failure::Input("error: --ranks must be at least 1".into()));
            }
            let case = load(&args)?;
            guard_memory(&case, args.force)?;
            let ranks = ranks.unwrap_or(comm().size());
            if case.dimension == 3 {
                check_or_run::<3>(&case, &args, Err(ranks))
            } else {
                check_or_run::<2>(&case, &args, Err(ranks))
            }
        }
        Command::Run {
            args,
            out,
            keep_checkpoint,
            profile,
        } => {
            let case = load(&args)?;
            let out = out.unwrap_or_else(|| default_out_dir(&case));
            let held = cpm::run::holds_a_run(&out);
            // Every rank looks before any writes (rank 0 writes once all have).
            let held_anywhere = comm().any(u32::from(held.is_some())) != 0;
            if let Some(marker) = held.or_else(|| held_anywhere.then(|| out.clone())) {
                if !args.force {
                    return Err(Failure::Input(format!(
                        "error: {} holds another run's results ({}); choose another --out, or pass --force to overwrite them",
                        out.display(),
                        marker.display()
                    )));
                }
            }
            guard_memory(&case, args.force)?;
            let run = Ok((out, keep_checkpoint, profile));
            if case.dimension == 3 {
                check_or_run::<3>(&case, &args, run)
            } else {
                check_or_run::<2>(&case, &args, run)
            }
        }
        Command::Sweep {
            args,
            vary,
            seeds,
            out,
            jobs,
        } => sweep(args, vary, seeds, out, jobs),
        Command::Resume {
            dir,
            threads,
            keep_checkpoint,
            profile,
        } => {
            set_threads(threads)?;
            if dir.join("summary.json").exists() {
                say!(
                    "the run in {} is finished (its summary.json is written): nothing to resume; rerun it with `cpm run CASE --force` to start it again",
                    dir.display()
                );
                return Ok(());
            }
            let source = cpm::output::checkpoint::Checkpoint::<2>::read_source(&dir)
                .map_err(|e| Failure::Input(format!("error: {e}")))?;
            let case =
                Case::from_text(&source.name, &source.text, &source.sets).map_err(|e| Failure::Input(e.to_string()))?;
            if case.dimension == 3 {
                resume::<3>(&case, &dir, keep_checkpoint, profile)
            } else {
                resume::<2>(&case, &dir, keep_checkpoint, profile)
            }
        }
    }
}

/// `cpm sweep`.
fn sweep(
    args: CaseArgs,
    vary: Vec<String>,
    seeds: u64,
    out: Option<PathBuf>,
    jobs: Option<usize>,
) -> Result<(), Failure> {
    use cpm::sweep::{parse_vary, Outcome, Sweep};
    let case = load(&args)?;
    if seeds == 0 {
        return Err(Failure::Input("error: --seeds must be at least 1".into()));
    }
    let vary = vary
        .iter()
        .map(|v| parse_vary(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| Failure::Input(format!("error: {e}")))?;
    let sw = Sweep {
        case_name: case.source.name.clone(),
        case_text: case.source.text.clone(),
        sets: args.set.clone(),
        vary,
        seeds,
    };
    let out = out.unwrap_or_else(|| PathBuf::from("sweeps").join(&case.name));
    let (particles, _) = cpm::run::estimate_size(&case);
    let jobs = jobs.unwrap_or(if particles < 2e4 {
        rayon::current_num_threads()
    } else {
        1
    });
    if jobs == 0 {
        return Err(Failure::Input("error: --jobs must be at least 1".into()));
    }
    guard_memory(&case, args.force)?;
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(sig, std::sync::Arc::clone(&stop));
    }
    say!(
        "sweep                {} into {} ({} at a time)",
        case.name,
        out.display(),
        jobs
    );
    let report = |r: &cpm::sweep::RunSpec, o: &Outcome, n: usize, total: usize| {
        let what = match o {
            Outcome::Skipped => "already finished".to_string(),
            Outcome::Finished => "finished".to_string(),
            Outcome::Failed(e) => format!("FAILED: {e}"),
            Outcome::Unfinished => "not run (stopping)".to_string(),
        };
        let c = comm();
        if c.size() > 1 {
            // Each rank reports its own runs.
            use std::io::Write;
            let _ = writeln!(
                std::io::stdout(),
                "rank {}: [{n}/{total}] {:<22} {what}",
                c.rank(),
                r.dir
            );
        } else {
            say!("[{n}/{total}] {:<22} {what}", r.dir);
        }
    };
    let results = cpm::sweep::execute_on_ranks(&sw, &out, jobs, args.force, Some(&stop), &report, comm());
    let results = results.map_err(|e| match e {
        cpm::sweep::SweepError::Interrupted { .. } => Failure::Interrupted(format!("stopped: {e}")),
        cpm::sweep::SweepError::Output(e) => Failure::Run(format!("error: {e}")),
        e => Failure::Input(format!("error: {e}")),
    })?;
    let failed = results.iter().filter(|r| matches!(r.1, Outcome::Failed(_))).count();
    say!(
        "outputs              {}/{{sweep.csv, sweep_summary.csv, sweep.png, report.md}}",
        out.display()
    );
    if failed > 0 {
        return Err(Failure::Run(format!(
            "error: {failed} of {} runs failed (see failed.txt in their directories); the others are in sweep.csv",
            results.len()
        )));
    }
    Ok(())
}

/// The per-stage table of `--profile`: time, share, bytes per step and
/// bandwidth of each stage, and the time per particle-step.
fn print_profile(s: &cpm::output::summary::Summary) {
    let steps = s
        .profile
        .iter()
        .find(|r| r.stage == "kick_drift")
        .map_or(0, |r| r.calls);
    say!(
        "profile              stage                calls   time (s)  share   MB per call   GB/s   ns per particle-step"
    );
    for r in &s.profile {
        let per_call = if r.calls > 0 {
            r.bytes / r.calls as f64 / 1e6
        } else {
            0.0
        };
        let ns = if steps > 0 {
            1e9 * r.seconds / (steps as f64 * s.particles as f64)
        } else {
            0.0
        };
        let (mb, gbs) = if r.bytes > 0.0 {
            (format!("{per_call:11.2}"), format!("{:6.2}", r.gigabytes_per_second))
        } else {
            (format!("{:>11}", "-"), format!("{:>6}", "-"))
        };
        say!(
            "                     {:<20} {:>6} {:>10.3} {:>5.1} % {mb}   {gbs}   {ns:.1}",
            r.stage,
            r.calls,
            r.seconds,
            100.0 * r.share
        );
    }
}

/// Runs (or resumes) with the progress bar and prints the outcome.
fn execute<const D: usize>(
    case: &Case,
    model: &cpm::Model<D>,
    p: &Plan,
    out: &std::path::Path,
    resume: Option<cpm::output::checkpoint::Checkpoint<D>>,
    keep_checkpoint: bool,
    profile: bool,
) -> Result<(), Failure>
where
    Dim: Dimension<D> + RunDimension<D>,
{
    let resumed_at = resume.as_ref().map(|ck| ck.state.step);
    let bar = ProgressBar::with_draw_target(Some(p.steps), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:30} t = {msg} [{elapsed_precise} elapsed, ETA {eta}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut on_progress = |pr: &Progress| {
        bar.set_position(pr.step);
        bar.set_message(format!(
            "{:.3e} / {:.3e} s, {:.2e} particle-steps/s",
            pr.time, pr.end, pr.particle_steps_per_second
        ));
    };
    // SIGINT / SIGTERM: finish the step, write a checkpoint, stop.
    let stop = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        let _ = signal_hook::flag::register(sig, std::sync::Arc::clone(&stop));
    }
    let comm = comm();
    if comm.size() > 1 {
        let part = cpm::par::Partition::new(model, comm.size());
        print_decomposition(&part.loads(model), rayon::current_num_threads());
    }
    let go = || cpm::run::run_on_ranks(case, model, p, out, resume, Some(&stop), &mut on_progress, comm);
    // Without MPI, the run itself on a worker of the pool: its parallel
    // passes then start from inside the pool, with no wake-up of a worker
    // and sleep of this thread for each (on one thread, all of it runs on
    // that worker). Under MPI the calls stay on the main thread.
    let result = if COMM.get().is_none() {
        rayon::scope(|_| go())
    } else {
        go()
    };
    bar.finish_and_clear();
    let s = result.map_err(|e| match e {
        cpm::run::RunError::Interrupted { .. } => Failure::Interrupted(format!("stopped: {e}")),
        e => Failure::Run(format!("error: run `{}` failed: {e}", case.name)),
    })?;
    match resumed_at {
        None => say!(
            "done                 {} steps in {:.2} s: {:.3e} particle-steps/s on {}",
            s.steps,
            s.wall_seconds,
            s.particle_steps_per_second,
            workers(&s)
        ),
        Some(from) => say!(
            "done                 steps {} to {} ({} run now) in {:.2} s: {:.3e} particle-steps/s on {}",
            from,
            s.steps,
            s.steps - from,
            s.wall_seconds,
            s.particle_steps_per_second,
            workers(&s)
        ),
    }
    if profile {
        print_profile(&s);
    }
    // A finished run needs no checkpoint: it cannot be resumed (the rank
    // that writes removes it).
    let ck = out.join(cpm::output::checkpoint::FILE);
    if !keep_checkpoint && comm.is_root() && ck.exists() {
        std::fs::remove_file(&ck)
            .map_err(|e| Failure::Run(format!("error: could not remove {}: {e}", ck.display())))?;
    }
    say!(
        "{:<21}kinetic {:.6e}, strain {:.6e}, external work {:.6e}, total {:.6e}, balance error {:.2e}",
        if s.dimension == 3 { "energy (J)" } else { "energy (J/m)" },
        s.energy.kinetic,
        s.energy.strain,
        s.energy.external_work,
        s.energy.total,
        s.energy.balance_error
    );
    let per = if s.dimension == 3 { "" } else { "/m" };
    let comps: Vec<String> = s.momentum.iter().map(|m| format!("{m:.6e}")).collect();
    say!("{:<21}[{}]", format!("momentum (kg m/s{per})"), comps.join(", "));
    if let (Some(c), Some(f)) = (&s.cracks, &s.fragments) {
        say!(
            "cracks               {} cracked particles ({} by the notches, {} nucleations, {} propagations) and {} more enriched where a crack cuts their support; {:.4e} m of crack, {} of its pieces fully open",
            c.cracked_particles, c.notched, c.nucleations, c.propagations, c.cut, c.crack_length, c.fully_open_segments
        );
        if !c.branch_points.is_empty() {
            let at: Vec<String> = c
                .branch_points
                .iter()
                .map(|b| format!("({:.4e}, {:.4e}) m at {:.4e} s", b[0], b[1], b[2]))
                .collect();
            say!("branch points        {}: {}", at.len(), at.join(", "));
        }
        say!(
            "fragments            {} ({} with at least the minimum particles), mean equivalent diameter {:.4e} m, median {:.4e} m, largest {:.1} % of the mass",
            f.count,
            f.count_min_particles,
            f.mean_equivalent_diameter,
            f.median_equivalent_diameter,
            100.0 * f.largest_mass_fraction
        );
        if let (Some(a), Some(m)) = (&f.mean_arc_length, &f.median_arc_length) {
            say!("ring                 mean arc length {a:.4e} m, median {m:.4e} m");
        }
        if let Some(l) = &s.laws {
            print_laws(l, f.count_min_particles);
        }
        let split = s.cracks.as_ref().map_or(String::new(), |c| {
            format!(
                " (fully open cracks {:.6e}, partly open {:.6e})",
                c.dissipated_open, c.dissipated_partly_open
            )
        });
        if let Some(r) = s.cracks.as_ref().and_then(|c| c.dissipated_over_open) {
            let chain = s
                .laws
                .as_ref()
                .and_then(|l| l.chain.as_ref())
                .map_or(String::new(), |c| {
                    format!(" (1D cohesive chain {:.3})", c.dissipated_over_open)
                });
            say!("dissipated / (G_f x fully open length) {r:.3}{chain}");
        }
        say!(
            "dissipated (J/m)     cohesive {:.6e}{split}, damage {:.6e}",
            s.energy.dissipated_cohesive,
            s.energy.dissipated_damage
        );
    }
    say!(
        "outputs              {}/{{particles.pvd, history.csv, summary.json, report.md, final_state.png}}",
        out.display()
    );
    if let Some(n) = s.cracks_after_dt_until.filter(|n| *n > 0) {
        tell!(
            "warning: {n} cracking events came after [time] dt_until = {:.3e} s, at the longer step of {:.3e} s: \
             the short step did not last while cracks formed; set dt_until later (crack_events.csv has their times)",
            p.schedule.switch_time(),
            p.schedule.then
        );
    }
    Ok(())
}

/// The simulated mean size and count beside the analytic laws.
fn print_laws(l: &cpm::laws::Comparison, count: usize) {
    say!(
        "laws                 strain rate {:.3e} /s, e = {:.3}, s0 = {:.4e} m; mean size (count{})",
        l.strain_rate,
        l.normalised_rate,
        l.s0,
        if l.length.is_some() { " over the ring" } else { "" }
    );
    say!(
        "  simulated          {:.4e} m ({count}; {})",
        l.simulated_mean_size,
        if l.length.is_some() {
            "mean arc length"
        } else {
            "mean equivalent diameter"
        }
    );
    for (name, s) in l.sizes() {
        let n = l.count(s).map_or(String::new(), |n| format!(" ({n:.0})"));
        say!("  {name:<18} {s:.4e} m{n}");
    }
    if let Some(c) = &l.chain {
        say!(
            "  1D cohesive chain  {:.4e} m ({}) at the same time ({} interfaces, {} inserted; dissipated {:.3} x G_c per open one)",
            c.mean_arc_length,
            c.fragments,
            c.elements,
            c.inserted,
            c.dissipated_over_open
        );
    }
    for n in &l.notes {
        say!("  note: {n}");
    }
}

/// "N thread(s)", and " x R ranks" on more than one.
fn workers(s: &cpm::output::summary::Summary) -> String {
    if s.ranks > 1 {
        format!("{} thread(s) x {} ranks", s.threads, s.ranks)
    } else {
        format!("{} thread(s)", s.threads)
    }
}

/// The ranks' table of `cpm check --ranks` and of a run on many ranks.
fn print_decomposition(loads: &[cpm::par::RankLoad], threads: usize) {
    let mean = loads.iter().map(|l| l.entries).sum::<usize>() as f64 / loads.len() as f64;
    let max = loads.iter().map(|l| l.entries).max().unwrap_or(0) as f64;
    say!(
        "ranks                {} ({} thread(s) each): load imbalance (largest over mean stored entries) {:.3}",
        loads.len(),
        threads,
        if mean > 0.0 { max / mean } else { 1.0 }
    );
    say!("  rank  particles     points    entries  ghost particles  ghost points  halo per step  exchanged per step");
    for (k, l) in loads.iter().enumerate() {
        say!(
            "  {k:>4} {:>10} {:>10} {:>10} {:>16} {:>13} {:>14} {:>19}",
            l.particles,
            l.points,
            l.entries,
            l.ghost_particles,
            l.ghost_points,
            human_bytes(l.halo_bytes),
            human_bytes(l.exchanged_bytes)
        );
    }
    say!(
        "  (halo: the ghosts' displacements and stresses, what an elastic run exchanges per step; with fracture a run exchanges whole ranges, the last column: docs/mpi.md)"
    );
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    #[cfg(feature = "mpi")]
    let universe = cpm::par::Universe::init();
    #[cfg(feature = "mpi")]
    if let Some(u) = &universe {
        let world: &'static cpm::par::Mpi = Box::leak(Box::new(u.world()));
        let _ = COMM.set(world);
    }
    let comm = comm();
    PRINTS.store(comm.is_root(), std::sync::atomic::Ordering::Relaxed);
    let code = match main_inner(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            tell!("{msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(msg)) => {
            tell!("{msg}");
            if comm.size() > 1 && comm.is_root() {
                // The other ranks may be waiting for this one (a file it
                // could not write): stop them all.
                use std::io::Write;
                let _ = std::io::stderr().flush();
                comm.abort(1);
            }
            ExitCode::from(1)
        }
        Err(Failure::Interrupted(msg)) => {
            tell!("{msg}");
            ExitCode::from(3)
        }
    };
    #[cfg(feature = "mpi")]
    drop(universe);
    code
}
