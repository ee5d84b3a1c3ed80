//! B15: the same bits on any number of MPI ranks (BENCHMARKS.md). Runs
//! the `cpm` binary under `mpirun` (OpenMPI: as root and with more ranks
//! than cores, by the environment variables below), so it is built only
//! with the `mpi` feature: `cargo test --release -p cpm-cli --features mpi
//! --test b15_ranks` (.ci/run does).
#![cfg(feature = "mpi")]

use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Output, Stdio};
use std::time::{Duration, Instant};

const CPM: &str = env!("CARGO_BIN_EXE_cpm");

fn examples() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cpm-b15-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `mpirun -n ranks cpm args...` (ranks = 0: `cpm` without mpirun).
fn command(ranks: usize, args: &[&str]) -> Command {
    let mut c = if ranks == 0 {
        Command::new(CPM)
    } else {
        let mut c = Command::new("mpirun");
        c.args(["-n", &ranks.to_string(), CPM]);
        c
    };
    c.args(args)
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_rmaps_base_oversubscribe", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none");
    c
}

fn run(ranks: usize, args: &[&str]) -> Output {
    command(ranks, args)
        .output()
        .unwrap_or_else(|e| panic!("cannot start mpirun (install OpenMPI: docs/mpi.md): {e}"))
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A run's summary without the fields that depend on the machine, the
/// threads or the ranks.
fn summary(dir: &Path) -> serde_json::Value {
    let mut v: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    for k in cpm::run::MACHINE_FIELDS {
        v.as_object_mut().unwrap().remove(*k);
    }
    v
}

/// Runs `case` (with `sets`) on one rank and on each of `ranks` (ranks,
/// threads per rank), and asserts that every output is the same; returns
/// the one-rank summary.
fn same_on_ranks(name: &str, case: Option<&Path>, sets: &[&str], ranks: &[(usize, usize)]) -> serde_json::Value {
    let root = temp_dir(name);
    let go = |ranks: usize, threads: usize, dir: &Path| {
        let mut args: Vec<String> = vec!["run".into()];
        if let Some(c) = case {
            args.push(c.to_str().unwrap().into());
        }
        for s in sets {
            args.extend(["--set".into(), (*s).into()]);
        }
        args.extend([
            "--out".into(),
            dir.to_str().unwrap().into(),
            "--threads".into(),
            threads.to_string(),
        ]);
        let a = strs(&args);
        let t = Instant::now();
        let o = run(ranks, &a);
        assert_eq!(o.status.code(), Some(0), "{name} on {ranks} rank(s): {}", text(&o));
        println!(
            "{name}: {} rank(s) x {threads} thread(s): {:.1} s",
            ranks.max(1),
            t.elapsed().as_secs_f64()
        );
    };
    let one = root.join("ranks-1");
    go(0, 1, &one);
    for &(n, threads) in ranks {
        let dir = root.join(format!("ranks-{n}-threads-{threads}"));
        go(n, threads, &dir);
        let d = cpm::run::run_differences(&one, &dir);
        assert!(
            d.is_empty(),
            "{name}: {n} ranks x {threads} threads differ from one rank in {d:?}"
        );
        let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
        assert_eq!(s["ranks"], n, "{name}: summary.json's ranks");
    }
    summary(&one)
}

/// The cracked particles and fragments of a summary (0, 0 without fracture).
fn fracture_of(s: &serde_json::Value) -> (u64, u64) {
    (
        s["cracks"]["cracked_particles"].as_u64().unwrap_or(0),
        s["fragments"]["count"].as_u64().unwrap_or(0),
    )
}

/// The built-in default case (the paper's model: damage, stability
/// criterion, cohesive cracks, obscuration, Weibull strength) on 1, 2 and
/// 3 ranks and on 2 ranks of 2 threads.
#[test]
fn the_default_case_gives_the_same_bits_on_1_2_and_3_ranks() {
    let s = same_on_ranks("default", None, &[], &[(2, 1), (3, 1), (2, 2)]);
    let (cracked, fragments) = fracture_of(&s);
    println!("default case: {cracked} cracked particles, {fragments} fragments");
    assert!(
        cracked > 100 && fragments > 10,
        "the comparison must cover fracture: {s}"
    );
}

/// B5's example (cohesive ring, Rankine, Weibull strength, obscuration)
/// while its cracks form and open.
#[test]
fn the_b5_ring_gives_the_same_bits_on_1_2_and_3_ranks() {
    let case = examples().join("b5-ring-1e5.toml");
    let s = same_on_ranks("b5", Some(&case), &["time.end=8e-8"], &[(2, 1), (3, 1)]);
    let (cracked, fragments) = fracture_of(&s);
    println!("B5 ring: {cracked} cracked particles, {fragments} fragments");
    assert!(cracked > 50, "the comparison must cover fracture: {s}");
}

/// B9's example (a crack running from a notch and branching: the tip rule).
#[test]
fn the_b9_plate_gives_the_same_bits_on_1_2_and_3_ranks() {
    let case = examples().join("b9-branching.toml");
    let s = same_on_ranks("b9", Some(&case), &[], &[(2, 1), (3, 1)]);
    let (cracked, _) = fracture_of(&s);
    println!("B9 plate: {cracked} cracked particles");
    assert!(cracked > 20, "the comparison must cover crack growth: {s}");
}

/// Elastic cases exchange only the halo (ghost displacements and
/// stresses) and sum energies by chunks over ranks: the 2D and 3D bars
/// (prescribed velocities: the external work's terms from their owners).
#[test]
fn elastic_bars_give_the_same_bits_on_1_2_and_3_ranks() {
    for name in ["bar-wave", "bar-wave-3d"] {
        let case = examples().join(format!("{name}.toml"));
        let s = same_on_ranks(name, Some(&case), &[], &[(2, 1), (3, 1)]);
        assert!(
            s["energy"]["external_work"].as_f64().is_some_and(|w| w != 0.0),
            "{name}: the comparison must cover the external work: {s}"
        );
    }
}

/// A 3D case (the breathing shell, elastic).
#[test]
fn a_3d_shell_gives_the_same_bits_on_1_2_and_3_ranks() {
    let case = examples().join("breathing-shell.toml");
    same_on_ranks("shell", Some(&case), &[], &[(2, 1), (3, 1)]);
}

/// The processes whose parent is `pid` (from /proc).
fn children(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for e in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) else {
            continue;
        };
        // pid (comm) state ppid ...: the name may hold spaces, so after the last ')'.
        let parent = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|x| x.parse::<u32>().ok());
        if parent == Some(pid) {
            out.push(p);
        }
    }
    out
}

/// SIGKILL to `mpirun` and its ranks (OpenMPI gives each rank its own
/// process group: they are killed by pid); returns the ranks killed.
fn kill_job(child: &mut Child) -> Vec<u32> {
    let ranks = children(child.id());
    let mut kill = Command::new("kill");
    kill.arg("-KILL").arg(child.id().to_string());
    for r in &ranks {
        kill.arg(r.to_string());
    }
    let _ = kill.status();
    let _ = child.wait();
    ranks
}

/// `mpirun -n ranks cpm args...` started, its output into `log`.
fn spawn_logged(ranks: usize, args: &[&str], log: &Path) -> Child {
    let file = std::fs::File::create(log).unwrap();
    command(ranks, args)
        .stdout(file.try_clone().unwrap())
        .stderr(file)
        .spawn()
        .unwrap()
}

/// The job's exit status within `secs`, else the job killed and `None`
/// (a rank left waiting for another would otherwise hang the test).
fn finish_within(child: &mut Child, secs: u64) -> Option<ExitStatus> {
    let t0 = Instant::now();
    loop {
        if let Some(s) = child.try_wait().unwrap() {
            return Some(s);
        }
        if t0.elapsed().as_secs() > secs {
            kill_job(child);
            return None;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits (at most 120 s) until the run in `dir` has written `rows` history rows.
fn wait_for_rows(dir: &Path, rows: usize) {
    let t0 = Instant::now();
    while std::fs::read_to_string(dir.join("history.csv")).map_or(0, |h| h.lines().count()) < rows
        && t0.elapsed().as_secs() < 120
    {
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// A run killed with SIGKILL on 3 ranks (every process of the job) and
/// resumed on 2 ends with the outputs of an uninterrupted run on 1.
#[test]
fn a_run_killed_on_3_ranks_resumes_on_2_to_the_same_bits() {
    let case = examples().join("strip-damage-stability.toml");
    let root = temp_dir("kill");
    let (reference, dir) = (root.join("reference"), root.join("killed"));
    let sets = ["--set", "output.checkpoint_interval=2e-7"];
    let mut a = vec!["run", case.to_str().unwrap()];
    a.extend(sets);
    let mut r = a.clone();
    r.extend(["--out", reference.to_str().unwrap()]);
    let o = run(0, &r);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let mut k = a.clone();
    k.extend(["--out", dir.to_str().unwrap(), "--threads", "1"]);
    let mut child = command(3, &k)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // After the first cracks (about 4.5 us), before the end (8 us).
    let target = 4.7e-6;
    let t0 = Instant::now();
    loop {
        let at = cpm::output::checkpoint::Checkpoint::<2>::read(&dir)
            .map(|c| c.state.time)
            .unwrap_or(0.0);
        if at >= target || t0.elapsed().as_secs() > 300 || child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
    assert!(child.try_wait().unwrap().is_none(), "the run finished before the kill");
    let ranks = kill_job(&mut child);
    assert_eq!(ranks.len(), 3, "mpirun's children: {ranks:?}");
    let at = cpm::output::checkpoint::Checkpoint::<2>::read(&dir).unwrap().state.time;
    let o = run(2, &["resume", dir.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(o.status.code(), Some(0), "resume on 2 ranks: {}", text(&o));
    println!("killed on 3 ranks at t = {at:.3e} s, resumed on 2");
    let d = cpm::run::run_differences(&reference, &dir);
    assert!(d.is_empty(), "resumed on 2 ranks: differs from one rank in {d:?}");
}

/// An output directory that cannot be made: the rank that writes fails,
/// and every rank stops at once with exit 1 and the message (no rank
/// waits for it).
#[test]
fn a_failure_on_the_writing_rank_stops_every_rank_with_its_message() {
    let root = temp_dir("fail");
    let file = root.join("a-file");
    std::fs::write(&file, "not a directory").unwrap();
    let out = file.join("out");
    let log = root.join("said.txt");
    let t = Instant::now();
    let mut child = spawn_logged(
        3,
        &["run", "--set", "time.end=1e-7", "--out", out.to_str().unwrap()],
        &log,
    );
    let status = finish_within(&mut child, 30);
    let took = t.elapsed().as_secs_f64();
    let said = std::fs::read_to_string(&log).unwrap_or_default();
    let status = status.unwrap_or_else(|| panic!("the ranks did not stop within 30 s: {said}"));
    assert_eq!(status.code(), Some(1), "{said}");
    assert!(said.contains("cannot write") && said.contains("a-file"), "{said}");
    println!("stopped in {took:.1} s");
}

/// SIGTERM to the job: every rank stops at the same step, rank 0 writes
/// the checkpoint, and a resume on another rank count finishes the run
/// to the one-rank outputs.
#[test]
fn sigterm_checkpoints_every_rank_and_resumes_on_another_count() {
    let case = examples().join("strip-damage-stability.toml");
    let root = temp_dir("term");
    let (reference, dir) = (root.join("reference"), root.join("stopped"));
    let o = run(
        0,
        &["run", case.to_str().unwrap(), "--out", reference.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let log = root.join("said.txt");
    let args = [
        "run",
        case.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--threads",
        "1",
    ];
    let mut child = spawn_logged(2, &args, &log);
    // Once the run is stepping (its history has rows).
    wait_for_rows(&dir, 3);
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let status = finish_within(&mut child, 60);
    let said = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        status.is_some(),
        "the ranks did not stop within 60 s of the signal: {said}"
    );
    assert!(
        said.contains("interrupted at step") && said.contains("cpm resume"),
        "{said}"
    );
    assert!(dir.join("checkpoint.bin").is_file(), "no checkpoint: {said}");
    let o = run(3, &["resume", dir.to_str().unwrap(), "--threads", "1"]);
    assert_eq!(o.status.code(), Some(0), "resume on 3 ranks: {}", text(&o));
    let d = cpm::run::run_differences(&reference, &dir);
    assert!(d.is_empty(), "stopped on 2 ranks, resumed on 3: differs in {d:?}");
}

/// `sweep.csv` without its last column (the wall time).
fn sweep_rows(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("sweep.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |x| x.0).to_string())
        .collect()
}

/// The arguments as `&str`s.
fn strs(a: &[String]) -> Vec<&str> {
    a.iter().map(String::as_str).collect()
}

/// What [`sweep_on_one_and_three`] ran and saw.
struct Sweeps {
    /// `sweep.csv` of the sweep on one rank, without the wall times.
    rows: Vec<String>,
    /// The arguments of the sweep on three ranks.
    three: Vec<String>,
    /// What the sweep on three ranks said.
    said: String,
}

/// The sweep of `tests/cases/ring-sweep.toml` with `vary` (the arguments
/// after the case) run on one rank and on three into `name/one` and
/// `name/three`: both succeed, the table of one has `runs` finished rows
/// and the table of three is the same.
fn sweep_on_one_and_three(name: &str, vary: &[&str], runs: usize) -> Sweeps {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/ring-sweep.toml");
    let root = temp_dir(name);
    let args = |dir: &Path| -> Vec<String> {
        let mut a = vec!["sweep".to_string(), case.to_str().unwrap().to_string()];
        a.extend(vary.iter().map(|v| v.to_string()));
        a.extend(["--jobs", "1", "--out", dir.to_str().unwrap()].map(String::from));
        a
    };
    let (one, three) = (root.join("one"), root.join("three"));
    let o = run(0, &strs(&args(&one)));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let three_args = args(&three);
    let o = run(3, &strs(&three_args));
    let said = text(&o);
    assert_eq!(o.status.code(), Some(0), "{said}");
    let rows = sweep_rows(&one);
    assert_eq!(rows.len(), runs + 1, "{rows:?}");
    assert!(rows.iter().skip(1).all(|r| r.contains(",finished,")), "{rows:?}");
    assert_eq!(rows, sweep_rows(&three));
    Sweeps {
        rows,
        three: three_args,
        said,
    }
}

/// A sweep on 3 ranks (its 6 runs spread over them) writes the table of a
/// sweep on one, and its rerun skips every run.
#[test]
fn a_sweep_on_3_ranks_writes_the_table_of_one() {
    let vary = ["--vary", "initial_velocity.strain_rate=6e4,1e5", "--seeds", "3"];
    let s = sweep_on_one_and_three("sweep", &vary, 6);
    for r in 0..3 {
        assert_eq!(
            s.said.matches(&format!("rank {r}: [")).count(),
            2,
            "two runs per rank: {}",
            s.said
        );
    }
    let a = strs(&s.three);
    let o = run(2, &a);
    let said = text(&o);
    assert_eq!(o.status.code(), Some(0), "{said}");
    assert_eq!(said.matches("already finished").count(), 6, "{said}");
    let three = Path::new(a[a.len() - 1]);
    assert_eq!(s.rows, sweep_rows(three));
}

/// SIGTERM to one rank only (as a batch system may send it): every rank
/// stops at the same step, rank 0 writes the checkpoint, the ranks exit 3
/// and so does mpirun.
#[test]
fn sigterm_to_one_rank_stops_every_rank_with_exit_3() {
    let case = examples().join("strip-damage-stability.toml");
    let dir = temp_dir("term-one");
    let log = temp_dir("term-one-log").join("said.txt");
    let args = [
        "run",
        case.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--threads",
        "1",
    ];
    let mut child = spawn_logged(2, &args, &log);
    wait_for_rows(&dir, 3);
    let ranks = children(child.id());
    assert_eq!(ranks.len(), 2, "mpirun's children: {ranks:?}");
    let _ = Command::new("kill").args(["-TERM", &ranks[1].to_string()]).status();
    // A rank that stopped alone would leave the other waiting for ever.
    let status = finish_within(&mut child, 60);
    let said = std::fs::read_to_string(&log).unwrap_or_default();
    let status = status.unwrap_or_else(|| panic!("the ranks did not stop within 60 s of the signal: {said}"));
    assert_eq!(status.code(), Some(3), "{said}");
    assert!(said.contains("interrupted at step"), "{said}");
    assert!(dir.join("checkpoint.bin").is_file(), "no checkpoint: {said}");
}

/// Rank 0's run ends long before the others' (a tenth of their simulated
/// time): its tables then lack their rows, and only the tables rank 0
/// writes once every rank is done are those of a sweep on one rank.
#[test]
fn a_sweep_whose_rank_0_finishes_first_writes_every_row() {
    let vary = ["--vary", "time.end=2.2e-8,2.2e-7,2.2e-7"];
    sweep_on_one_and_three("sweep-uneven", &vary, 3);
}
