//! The command line: exit codes, error messages that name the key and the
//! line, and the outputs of a run of the built-in default case.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn cpm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_cpm"))
        .args(args)
        .output()
        .expect("cpm runs")
}

fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("cpm-cli-test-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The `summary.json` of the run in `dir`.
fn summary_of(dir: &Path) -> serde_json::Value {
    serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap()
}

/// The built-in case with `from` replaced by `to`, written to a file; returns
/// the path and the 1-based line of the replacement.
fn broken_case(dir: &Path, from: &str, to: &str) -> (PathBuf, usize) {
    let text = cpm::case::DEFAULT_CASE;
    let line = text
        .lines()
        .position(|l| l.contains(from))
        .expect("pattern in the default case")
        + 1;
    let path = dir.join("case.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    (path, line)
}

/// Width, height and RGB pixels of a PNG file.
fn picture(path: &Path) -> (usize, usize, Vec<[u8; 3]>) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    cpm::output::plot::decode_png(&bytes).unwrap_or_else(|| panic!("{}: not an RGB PNG", path.display()))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn misspelt_key_exits_2_naming_key_line_and_suggestion() {
    let d = temp_dir("misspelt");
    let (path, line) = broken_case(&d, "density = 2750.0", "densty = 2750.0");
    let o = cpm(&["check", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains(&format!(
            "case.toml:{line}:1: `material.densty`: unknown key `densty` in [material]"
        )),
        "{e}"
    );
    assert!(e.contains("did you mean `density`?"), "{e}");
}

#[test]
fn wrong_type_exits_2_naming_key_and_line() {
    let d = temp_dir("type");
    let (path, line) = broken_case(&d, "density = 2750.0", "density = \"heavy\"");
    let o = cpm(&["run", path.to_str().unwrap(), "--out", d.join("out").to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains(&format!(
            "case.toml:{line}:12: `material.density`: expected a number (kg/m^3), found a string"
        )),
        "{e}"
    );
    assert!(
        !d.join("out").exists(),
        "a rejected case must not start writing outputs"
    );
}

#[test]
fn negative_density_exits_2_naming_key_line_and_underlining_the_value() {
    let d = temp_dir("negative");
    let (path, line) = broken_case(&d, "density = 2750.0", "density = -2750.0");
    let o = cpm(&["check", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    assert!(
        e.contains(&format!(
            "case.toml:{line}:11: `material.density`: expected a number > 0 (kg/m^3), found -2750"
        )),
        "{e}"
    );
    assert!(e.contains(&format!("{line} | density = -2750.0")), "{e}");
    assert!(e.contains("^^^^^^^"), "the value is underlined: {e}");
}

#[test]
fn several_errors_are_all_reported() {
    let d = temp_dir("several");
    let text = cpm::case::DEFAULT_CASE
        .replacen("density = 2750.0", "density = -1.0", 1)
        .replacen("poisson_ratio = 0.3", "poisson_ratio = 0.5", 1)
        .replacen("lattice = \"hexagonal\"", "lattice = \"hexagnal\"", 1);
    let path = d.join("case.toml");
    std::fs::write(&path, text).unwrap();
    let o = cpm(&["check", path.to_str().unwrap()]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(2), "{e}");
    for key in [
        "`material.density`",
        "`material.poisson_ratio`",
        "`discretization.lattice`",
        "did you mean \"hexagonal\"?",
        "3 errors in the case",
    ] {
        assert!(e.contains(key), "missing {key} in: {e}");
    }
}

#[test]
fn bad_command_line_and_missing_file_exit_2() {
    let o = cpm(&["check", "--set", "material.density"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("expected `key.path=value`"), "{}", stderr(&o));
    let o = cpm(&["check", "--set", "material.density=-3"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--set:1:18: `material.density`"), "{}", stderr(&o));
    let o = cpm(&["check", "/nonexistent/case.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("cannot read case file /nonexistent/case.toml"),
        "{}",
        stderr(&o)
    );
    let o = cpm(&["frobnicate"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn a_blow_up_exits_1_naming_step_and_cause() {
    let d = temp_dir("blowup");
    let ring = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/breathing-ring.toml");
    // Ten times the critical step: refused before the run, run with --force.
    let mut args = vec![
        "run",
        ring.to_str().unwrap(),
        "--set",
        "time.dt=3e-7",
        "--set",
        "time.end=3e-5",
        "--set",
        "output.interval=0",
        "--out",
        d.to_str().unwrap(),
    ];
    let o = cpm(&args);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("is above the critical step"), "{}", stderr(&o));
    args.push("--force");
    let o = cpm(&args);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("blew up at step"), "{e}");
    assert!(e.contains("time step is probably too large"), "{e}");
    // The blown-up state is kept for inspection.
    let pvd = std::fs::read_to_string(d.join("particles.pvd")).unwrap();
    assert_eq!(pvd.matches("<DataSet").count(), 1, "no last snapshot: {pvd}");
}

#[test]
fn check_prints_the_plan_without_running() {
    let o = cpm(&["check"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout);
    for line in [
        "particles            9232\n",
        "dt critical",
        "steps",
        "memory (estimate)",
        "time (estimate)",
        "ok: the case is valid",
    ] {
        assert!(out.contains(line), "missing {line:?} in {out}");
    }
}

/// `--profile` of a fracture run: every stage of the step and of the loop
/// ran as often as the run says (steps, history rows, snapshots), their
/// shares sum to one, and the console prints each with its bandwidth.
fn profile_adds_up(summary: &serde_json::Value, d: &Path, said: &str) {
    let rows = summary["profile"].as_array().expect("summary.json has profile");
    let stage = |name: &str| rows.iter().find(|r| r["stage"] == name);
    let calls = |name: &str| stage(name).map_or(0, |r| r["calls"].as_u64().unwrap());
    let steps = summary["steps"].as_u64().unwrap();
    assert_eq!(calls("kick_drift"), steps);
    // The forces at t = 0 take a stress pass and a force pass too.
    assert_eq!(calls("stress_damage"), steps + 1);
    assert_eq!(calls("forces"), steps + 1);
    assert_eq!(calls("crack_check"), steps);
    let cracking = calls("enriched_forces");
    assert!(cracking > 0 && cracking < steps, "{cracking} steps with cracks");
    assert_eq!(calls("cohesive"), cracking);
    let insertions = calls("insertion_rebuild");
    assert!(insertions > 0 && insertions < cracking, "{insertions} insertions");
    let history = std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert_eq!(calls("history"), history.lines().count() as u64 - 1);
    let fragments = calls("fragments");
    assert!(
        fragments > 0 && fragments < calls("history"),
        "{fragments} fragment counts"
    );
    let pvd = std::fs::read_to_string(d.join("particles.pvd")).unwrap();
    assert_eq!(calls("output"), pvd.matches("part=\"0\"").count() as u64);
    let share: f64 = rows.iter().map(|r| r["share"].as_f64().unwrap()).sum();
    assert!((share - 1.0).abs() < 1e-9, "shares sum to {share}");
    let wall = summary["wall_seconds"].as_f64().unwrap();
    let seconds: f64 = rows.iter().map(|r| r["seconds"].as_f64().unwrap()).sum();
    // The stages cover the loop; the forces at t = 0 (one stress and one
    // force pass, counted above) are computed before the loop's clock starts.
    let per_pass = |name: &str| stage(name).unwrap()["seconds"].as_f64().unwrap() / (steps + 1) as f64;
    let first = per_pass("stress_damage") + per_pass("forces");
    assert!(
        seconds <= wall + 10.0 * first && seconds > 0.9 * wall,
        "stages {seconds} s of a {wall} s loop"
    );
    // Bytes per call: the stress pass streams more than the kick, and
    // each stage's bandwidth is its bytes over its time.
    let per_call = |name: &str| {
        let r = stage(name).unwrap();
        r["bytes"].as_f64().unwrap() / r["calls"].as_f64().unwrap()
    };
    assert!(per_call("stress_damage") > 5.0 * per_call("kick_drift"));
    for r in rows {
        let (b, t) = (r["bytes"].as_f64().unwrap(), r["seconds"].as_f64().unwrap());
        let gbs = r["gigabytes_per_second"].as_f64().unwrap();
        assert!((gbs - b / t / 1e9).abs() <= 1e-9 * gbs.max(1.0), "{r}");
        assert!(
            said.contains(r["stage"].as_str().unwrap()),
            "--profile does not print {r}"
        );
    }
}

#[test]
fn default_run_writes_summary_history_and_snapshots() {
    let d = temp_dir("default");
    let o = cpm(&["run", "--out", d.to_str().unwrap(), "--profile"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary: serde_json::Value = summary_of(&d);
    for key in [
        "schema_version",
        "case",
        "dimension",
        "particles",
        "quadrature_points",
        "steps",
        "time",
        "dt",
        "dt_critical",
        "threads",
        "wall_seconds",
        "particle_steps_per_second",
        "energy",
        "momentum",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    for key in [
        "kinetic",
        "strain",
        "external_work",
        "dissipated",
        "total",
        "balance_error",
    ] {
        assert!(summary["energy"].get(key).is_some(), "summary.json energy lacks {key}");
    }
    assert_eq!(summary["particles"], 9232);
    // 1.9e-7 measured: 1e-12 until the step lengthens at 2 t_c, where the
    // conserved energy of the central-difference step jumps once.
    assert!(summary["energy"]["balance_error"].as_f64().unwrap() < 1e-5);
    // The default case fragments, and says so beside the laws.
    let n = summary["fragments"]["count_min_particles"].as_u64().unwrap();
    assert!(n > 10, "{n} fragments");
    assert!(summary["cracks"]["nucleations"].as_u64().unwrap() > 10);
    assert!(summary["laws"]["zhou_molinari_ramesh"].as_f64().unwrap() > 0.0);
    assert!(summary["laws"]["mott"].as_f64().unwrap() > 0.0);
    // The 1D cohesive chain beside them, at the run's time.
    assert!(summary["laws"]["chain"]["fragments"].as_u64().unwrap() > 10);
    assert_eq!(summary["fragments"]["arc_lengths"].as_array().unwrap().len() as u64, n);
    let said = String::from_utf8_lossy(&o.stdout);
    profile_adds_up(&summary, &d, &said);
    for w in [
        "fragments",
        "Zhou-Molinari-Ramesh",
        "Glenn-Chudnovsky",
        "Grady",
        "Mott (obscuration)",
        "1D cohesive chain",
    ] {
        assert!(said.contains(w), "cpm run does not print {w}: {said}");
    }
    for f in [
        "final_state.png",
        "fragment_sizes.png",
        "report.md",
        "nucleations.csv",
        "crack_events.csv",
        "fragments.csv",
    ] {
        assert!(d.join(f).is_file(), "{f} missing");
    }
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(
        report.contains("](final_state.png)") && report.contains("| Zhou-Molinari-Ramesh |"),
        "{report}"
    );
    let nucleations = std::fs::read_to_string(d.join("nucleations.csv")).unwrap();
    assert_eq!(
        nucleations.lines().count() as u64 - 1,
        summary["cracks"]["nucleations"].as_u64().unwrap()
    );
    assert!(
        nucleations.lines().nth(1).unwrap().ends_with(",1"),
        "obscuration opens zones"
    );
    let history = std::fs::read_to_string(d.join("history.csv")).unwrap();
    let header = history.lines().next().unwrap();
    assert!(
        header.starts_with("time,kinetic,strain,external_work,dissipated,total,balance_error,momentum_x,momentum_y"),
        "{header}"
    );
    // A row every end/2000 s (t = 0 and the last step included): about
    // every second step of the rise-rule phase (dt = 6.67e-11 s against
    // 1.1e-10 s), every step of the CFL phase (its steps are longer).
    let every = summary["time"].as_f64().unwrap() / 2000.0;
    let dt_max = summary["dt_after"].as_f64().unwrap();
    let steps = summary["steps"].as_u64().unwrap();
    let rows: Vec<(f64, u64)> = history
        .lines()
        .skip(1)
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (f[0].parse().unwrap(), f[9].parse().unwrap())
        })
        .collect();
    assert_eq!(
        (rows[0].1, rows.last().unwrap().1),
        (0, steps),
        "history's first and last steps"
    );
    for w in rows.windows(2) {
        let ((t0, s0), (t1, s1)) = (w[0], w[1]);
        assert!(s1 > s0 && t1 - t0 < every + dt_max, "history rows {w:?} too far apart");
        if s1 - s0 > 1 {
            assert!(t1 - t0 >= 0.999 * every, "history rows {w:?} closer than the interval");
        }
    }
    let gaps = rows.windows(2).filter(|w| w[1].1 - w[0].1 > 1).count();
    assert!(
        gaps > 100 && rows.len() > 500,
        "{} rows, {gaps} skipping steps",
        rows.len()
    );
    let pvd = std::fs::read_to_string(d.join("particles.pvd")).unwrap();
    let files: Vec<&str> = pvd
        .split("file=\"")
        .skip(1)
        .map(|s| s.split('"').next().unwrap())
        .collect();
    assert_eq!(
        files.len(),
        22,
        "snapshots and crack files every 22 ns over 220 ns: {pvd}"
    );
    for f in files {
        assert!(d.join(f).is_file(), "{f} listed but missing");
    }
    assert!(!std::fs::read_dir(&d)
        .unwrap()
        .any(|e| e.unwrap().file_name().to_string_lossy().ends_with(".tmp")));
}

#[test]
fn every_example_is_a_valid_case() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let o = cpm(&["check", path.to_str().unwrap()]);
            assert_eq!(o.status.code(), Some(0), "{}: {}", path.display(), stderr(&o));
            n += 1;
        }
    }
    assert!(n >= 1, "no examples found in {}", dir.display());
}

#[test]
fn check_warns_when_the_step_does_not_resolve_the_loading() {
    let ring = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/b5-ring-1e5.toml");
    // The example's step resolves the loading; five times that does not.
    let o = cpm(&["check", ring.to_str().unwrap(), "--set", "time.dt=1e-10"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: the stress rises by"), "{}", stderr(&o));
    let o = cpm(&["check", ring.to_str().unwrap()]);
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    // The example's short step lasts to 2 t_c (t_c = 10.9 ns); ending it at
    // 1.1 t_c, while cracks still nucleate, is warned about.
    let o = cpm(&["check", ring.to_str().unwrap(), "--set", "time.dt_until=1.2e-8"]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("warning: [time] dt_until = 1.200e-8 s is less than 1.5 t_c"),
        "{}",
        stderr(&o)
    );
    // The short step to the end: a hint that dt_until would do it cheaper.
    let o = cpm(&["check", ring.to_str().unwrap()]);
    assert!(!stderr(&o).contains("hint"), "{}", stderr(&o));
    let text = std::fs::read_to_string(&ring).unwrap();
    assert!(text.contains("dt_until = 2.2e-8\n"), "the example takes dt_until");
    let path = temp_dir("no-dt-until").join("ring.toml");
    std::fs::write(&path, text.replace("dt_until = 2.2e-8\n", "")).unwrap();
    let o = cpm(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("hint: the fixed step is 11 times shorter than the CFL step")
            && stderr(&o).contains("instead of 12102"),
        "{}",
        stderr(&o)
    );
    // A small cfl to the end is hinted at too: the default case as it was
    // before it took dt_until (3298 steps of cfl 0.05 to 20 t_c).
    let o = cpm(&["default-case"]);
    let text = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(
        text.contains("dt = 6.67e-11\ndt_until = 2.2e-8\n"),
        "the default case takes dt_until"
    );
    let path = temp_dir("small-cfl").join("default.toml");
    std::fs::write(
        &path,
        text.replace("dt = 6.67e-11\ndt_until = 2.2e-8\n", "cfl = 0.05\n"),
    )
    .unwrap();
    let o = cpm(&["check", path.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("hint: the step (cfl = 0.05) is 8 times shorter than the CFL step")
            && stderr(&o).contains("`[time] dt = 6.6707e-11` with `dt_until = 2.182e-8` in place of `cfl`")
            && stderr(&o).contains("instead of 3298"),
        "{}",
        stderr(&o)
    );
    let o = cpm(&["check"]);
    assert!(!stderr(&o).contains("hint"), "{}", stderr(&o));
}

/// A run whose `dt_until` ends before its cracks have formed says so after
/// the run and counts them in `summary.json`; one that ends after them
/// counts none and says nothing.
#[test]
fn a_run_warns_when_cracks_form_after_dt_until() {
    let ring = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/b5-ring-1e5.toml");
    // t_c = 10.9 ns; the ring's cracks form at 0.9-1.05 t_c.
    for (until, late) in [("0.8e-8", true), ("1.6e-8", false)] {
        let dir = temp_dir(&format!("dt-until-{until}"));
        let o = cpm(&[
            "run",
            ring.to_str().unwrap(),
            "--set",
            "time.end=2e-8",
            "--set",
            &format!("time.dt_until={until}"),
            "--set",
            "output.interval=0",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
        let v: serde_json::Value = summary_of(&dir);
        let n = v["cracks_after_dt_until"]
            .as_u64()
            .expect("cracks_after_dt_until in summary.json");
        let warned = stderr(&o).contains("cracking events came after [time] dt_until");
        assert_eq!(
            (n > 0, warned),
            (late, late),
            "dt_until {until}: {n} events after it; {}",
            stderr(&o)
        );
        println!("dt_until {until}: {n} cracking events after it");
    }
}

/// The corpus of bad case files: each states on its first line
/// (`# expect: ...`) the message it must produce; each must exit 2 with it.
#[test]
fn every_bad_case_exits_2_with_its_message() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/bad_cases");
    let mut n = 0;
    let mut failures = Vec::new();
    let mut entries: Vec<PathBuf> = std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().path()).collect();
    entries.sort();
    for path in entries {
        if path.extension().is_none_or(|e| e != "toml") {
            continue;
        }
        let text = std::fs::read_to_string(&path).unwrap();
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .expect("first line states the expected message");
        let o = cpm(&["check", path.to_str().unwrap()]);
        let e = stderr(&o);
        // Every refusal says where: the file, line and column of the key.
        let file = path.file_name().unwrap().to_string_lossy();
        let placed = e.lines().filter(|l| l.starts_with("error: ")).all(|l| {
            l.split_once(&format!("{file}:")).is_some_and(|(_, rest)| {
                let mut it = rest.splitn(3, ':');
                let (line, col) = (it.next().unwrap_or(""), it.next().unwrap_or(""));
                !line.is_empty() && line.parse::<usize>().is_ok() && col.parse::<usize>().is_ok()
            })
        });
        if o.status.code() != Some(2) || !e.contains(expect) || !placed {
            failures.push(format!(
                "{}: exit {:?}, expected {expect:?} with its file:line:column in:\n{e}",
                path.display(),
                o.status.code()
            ));
        }
        n += 1;
    }
    assert!(n >= 20, "only {n} bad cases");
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_run_refuses_a_directory_holding_another_run_unless_forced() {
    let d = temp_dir("rundir");
    let out = d.to_str().unwrap();
    let short = ["--set", "time.end=1e-8", "--set", "time.dt_until=5e-9"];
    let first = cpm(&[&["run", "--out", out][..], &short[..]].concat());
    assert_eq!(first.status.code(), Some(0), "{}", stderr(&first));
    let again = cpm(&[&["run", "--out", out][..], &short[..]].concat());
    assert_eq!(again.status.code(), Some(2));
    assert!(
        stderr(&again).contains("holds another run's results"),
        "{}",
        stderr(&again)
    );
    let forced = cpm(&[&["run", "--out", out, "--force"][..], &short[..]].concat());
    assert_eq!(forced.status.code(), Some(0), "{}", stderr(&forced));
}

#[test]
fn a_case_that_cannot_fit_in_memory_is_refused_before_building() {
    // 5e9 particles: terabytes.
    let o = cpm(&["check", "--set", "discretization.spacing=1e-7"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("needs about") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
}

/// A run killed with SIGKILL and resumed from its checkpoint ends with the
/// same outputs, bit for bit, as an uninterrupted run: history, fragments,
/// PVD, the last snapshots, and the summary but for its wall-clock fields.
/// Cracks, damage (stability criterion) and random strengths are active.
#[test]
fn a_killed_run_resumes_to_bitwise_the_same_outputs() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/strip-damage-stability.toml");
    let sets = ["output.checkpoint_interval=2e-7"];
    let mut args: Vec<String> = vec!["run".into(), case.to_str().unwrap().into()];
    for s in sets {
        args.push("--set".into());
        args.push(s.into());
    }
    let reference = temp_dir("resume-reference");
    let mut a = args.clone();
    a.extend(["--out".into(), reference.to_str().unwrap().into()]);
    let o = Command::new(env!("CARGO_BIN_EXE_cpm")).args(&a).output().unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let summary = |d: &Path| {
        let mut v: serde_json::Value = summary_of(d);
        for k in cpm::run::MACHINE_FIELDS {
            v.as_object_mut().unwrap().remove(*k);
        }
        v
    };
    let mut killed = 0;
    // Kill points by simulated time: before cracking, just after the first
    // cracks (about 4.5 us), and late.
    for (k, target) in [1.0e-6, 4.7e-6, 5.6e-6].into_iter().enumerate() {
        let dir = temp_dir(&format!("resume-{k}"));
        let mut b = args.clone();
        b.extend(["--out".into(), dir.to_str().unwrap().into()]);
        let mut child = Command::new(env!("CARGO_BIN_EXE_cpm"))
            .args(&b)
            .stdout(std::process::Stdio::null())
            .spawn()
            .unwrap();
        // Wait for a checkpoint at or past the target time, then SIGKILL.
        let t0 = std::time::Instant::now();
        loop {
            let at = cpm::output::checkpoint::Checkpoint::<2>::read(&dir)
                .map(|c| c.state.time)
                .unwrap_or(0.0);
            if at >= target || t0.elapsed().as_secs() > 120 || child.try_wait().unwrap().is_some() {
                break;
            }
            std::thread::sleep(std::time::Duration::from_millis(5));
        }
        let finished = child.try_wait().unwrap().is_some();
        child.kill().unwrap_or(());
        child.wait().unwrap();
        if finished {
            println!("kill point {k}: the run had finished before the kill");
            continue;
        }
        killed += 1;
        let o = cpm(&["resume", dir.to_str().unwrap()]);
        assert_eq!(o.status.code(), Some(0), "resume {k}: {}", stderr(&o));
        let said = String::from_utf8_lossy(&o.stdout);
        println!("kill point {k}: {}", said.lines().next().unwrap_or(""));
        assert_eq!(summary(&reference), summary(&dir), "kill point {k}: summary differs");
        let mut files = vec![
            "history.csv".to_string(),
            "fragments.csv".into(),
            "particles.pvd".into(),
        ];
        for e in std::fs::read_dir(&reference).unwrap() {
            let name = e.unwrap().file_name().to_string_lossy().into_owned();
            if name.ends_with(".vtu") || name.ends_with(".vtp") {
                files.push(name);
            }
        }
        for f in files {
            let (x, y) = (
                std::fs::read(reference.join(&f)).unwrap(),
                std::fs::read(dir.join(&f)).unwrap(),
            );
            assert!(x == y, "kill point {k}: {f} differs");
        }
    }
    assert!(killed >= 1, "no run was killed before it finished");

    // SIGTERM: the run writes a checkpoint, exits 3 and says how to resume.
    let dir = temp_dir("resume-term");
    let mut b = args.clone();
    b.extend(["--out".into(), dir.to_str().unwrap().into()]);
    let child = Command::new(env!("CARGO_BIN_EXE_cpm"))
        .args(&b)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    while cpm::output::checkpoint::Checkpoint::<2>::read(&dir)
        .map(|c| c.state.time)
        .unwrap_or(0.0)
        < 3e-6
        && t0.elapsed().as_secs() < 120
    {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = Command::new("kill").args(["-TERM", &child.id().to_string()]).status();
    let o = child.wait_with_output().unwrap();
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "SIGTERM: {e}");
    assert!(e.contains("interrupted at step") && e.contains("cpm resume"), "{e}");
    let o = cpm(&["resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "resume after SIGTERM: {}", stderr(&o));
    assert_eq!(summary(&reference), summary(&dir), "after SIGTERM: summary differs");
    // The speed is over the steps run after the resume, and said so; the
    // finished run's checkpoint is removed (the reference kept none either);
    // a second resume says that the run is finished.
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains(" run now) in "), "{said}");
    assert!(
        !dir.join("checkpoint.bin").exists(),
        "a finished run kept its checkpoint"
    );
    assert!(
        !reference.join("checkpoint.bin").exists(),
        "a finished run kept its checkpoint"
    );
    let o = cpm(&["resume", dir.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(
        String::from_utf8_lossy(&o.stdout).contains("is finished"),
        "{}",
        String::from_utf8_lossy(&o.stdout)
    );
    for f in ["history.csv", "fragments.csv", "particles.pvd"] {
        assert!(
            std::fs::read(reference.join(f)).unwrap() == std::fs::read(dir.join(f)).unwrap(),
            "after SIGTERM: {f} differs"
        );
    }
}

#[test]
fn resume_without_a_usable_checkpoint_exits_2() {
    let d = temp_dir("no-checkpoint");
    let o = cpm(&["resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("cannot read checkpoint"), "{}", stderr(&o));
    std::fs::write(d.join("checkpoint.bin"), b"not a checkpoint at all").unwrap();
    let o = cpm(&["resume", d.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("is not a usable checkpoint: no checkpoint magic number"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn an_unwritable_output_directory_fails_with_the_path_and_no_panic() {
    let o = cpm(&["run", "--set", "time.end=1e-7", "--out", "/proc/cpm-cannot-write-here"]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(e.contains("cannot write /proc/cpm-cannot-write-here"), "{e}");
    assert!(!e.contains("panicked"), "{e}");
}

fn sweep_case() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/cases/ring-sweep.toml")
}

/// `sweep.csv` without its last column (the wall time).
fn sweep_rows(dir: &Path) -> Vec<String> {
    std::fs::read_to_string(dir.join("sweep.csv"))
        .unwrap()
        .lines()
        .map(|l| l.rsplit_once(',').map_or(l, |x| x.0).to_string())
        .collect()
}

/// A sweep of a 3D case runs each point as a 3D run: a row per run in
/// `sweep.csv`, energies that follow the varied density, and a 3D summary
/// in each run's directory.
#[test]
fn a_sweep_runs_3d_cases() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/bar-wave-3d.toml");
    let dir = temp_dir("sweep-3d");
    let o = cpm(&[
        "sweep",
        case.to_str().unwrap(),
        "--vary",
        "material.density=2000,2500",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let rows: Vec<Vec<&str>> = csv.lines().skip(1).map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2, "{csv}");
    let col = |name: &str| head.iter().position(|h| *h == name).unwrap();
    assert!(rows.iter().all(|r| r[col("status")] == "finished"), "{csv}");
    let kinetic: Vec<f64> = rows.iter().map(|r| r[col("kinetic")].parse().unwrap()).collect();
    assert!(kinetic.iter().all(|k| *k > 0.0) && kinetic[0] != kinetic[1], "{csv}");
    let run = summary_of(&dir.join("point001-seed0"));
    assert_eq!(run["dimension"], 3);
    assert!(dir.join("sweep.png").exists() && dir.join("sweep.svg").exists());
}

#[test]
fn a_sweep_runs_the_product_of_values_and_seeds_and_skips_finished_runs() {
    let dir = temp_dir("sweep");
    let case = sweep_case();
    let args = [
        "sweep",
        case.to_str().unwrap(),
        "--vary",
        "initial_velocity.strain_rate=5e4,1e5",
        "--vary",
        "cohesive.fracture_energy=80,100",
        "--seeds",
        "2",
        "--out",
        dir.to_str().unwrap(),
    ];
    let o = cpm(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let rows = sweep_rows(&dir);
    assert_eq!(rows.len(), 1 + 8, "{rows:?}");
    assert!(rows[0].starts_with("point,initial_velocity.strain_rate,cohesive.fracture_energy,seed,status,fragments"));
    assert!(rows[1..].iter().all(|r| r.contains(",finished,")), "{rows:?}");
    // Seeds differ: at every point the second seed is another realization,
    // so the run's figures (fragments to dissipated_partly_open, the 14
    // columns after status) are not those of the first seed.
    let figures = |r: &str| r.split(',').skip(5).take(14).map(str::to_string).collect::<Vec<_>>();
    for k in (1..9).step_by(2) {
        assert_ne!(
            figures(&rows[k]),
            figures(&rows[k + 1]),
            "seeds 1 and 2 of a point give the same run"
        );
    }
    let summary = std::fs::read_to_string(dir.join("sweep_summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 1 + 4, "{summary}");
    assert!(summary.lines().nth(1).unwrap().starts_with("0,5e4,80,2,"), "{summary}");
    let png = std::fs::read(dir.join("sweep.png")).unwrap();
    assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n", "sweep.png is a PNG");
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        report.contains("](sweep.png)") && report.contains("| 5e4 | 80 | 2 |"),
        "{report}"
    );
    // Rerun: nothing to do.
    let o = cpm(&args);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert_eq!(said.matches("already finished").count(), 8, "{said}");
    assert_eq!(sweep_rows(&dir), rows);
    // Another sweep into the same directory is refused.
    let mut other = args.to_vec();
    other[5] = "cohesive.fracture_energy=90";
    let o = cpm(&other);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("holds a different sweep"), "{}", stderr(&o));
}

#[test]
fn a_failing_run_is_recorded_and_the_rest_of_the_sweep_goes_on() {
    let dir = temp_dir("sweep-fail");
    let case = dir.join("fixed-step.toml");
    let text = std::fs::read_to_string(sweep_case()).unwrap();
    std::fs::write(&case, text.replace("cfl = 0.05", "dt = 1e-10")).unwrap();
    let dir = dir.join("sweep");
    // A fixed step 4 times the critical one blows up.
    let o = cpm(&[
        "sweep",
        case.to_str().unwrap(),
        "--vary",
        "time.dt=1e-10,5e-8",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(stderr(&o).contains("1 of 2 runs failed"), "{}", stderr(&o));
    let rows = sweep_rows(&dir);
    assert!(
        rows[1].contains(",finished,") && rows[2].contains(",failed"),
        "{rows:?}"
    );
    assert!(dir.join("point001-seed1/failed.txt").is_file());
}

#[test]
fn bad_vary_arguments_exit_2() {
    let case = sweep_case();
    for (vary, msg) in [
        ("nokey", "expected KEY=V1,V2"),
        ("material.density=2750,,1", "an empty value"),
        ("material.densty=1,2", "material.densty"),
        ("material.density=1,-2", "material.density"),
    ] {
        let dir = temp_dir("sweep-bad");
        let o = cpm(&[
            "sweep",
            case.to_str().unwrap(),
            "--vary",
            vary,
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(2), "{vary}: {}", stderr(&o));
        assert!(stderr(&o).contains(msg), "{vary}: {}", stderr(&o));
    }
}

/// A sweep killed with SIGKILL mid-way and rerun redoes only the unfinished
/// runs and ends with the same `sweep.csv` (wall times aside) as an
/// uninterrupted sweep.
#[test]
fn a_killed_sweep_reruns_to_the_same_table() {
    let case = sweep_case();
    let args = |dir: &Path| -> Vec<String> {
        [
            "sweep",
            case.to_str().unwrap(),
            "--vary",
            "initial_velocity.strain_rate=6e4,8e4,1e5",
            "--seeds",
            "3",
            "--jobs",
            "1",
            "--out",
            dir.to_str().unwrap(),
        ]
        .map(String::from)
        .to_vec()
    };
    let reference = temp_dir("sweep-reference");
    let o = Command::new(env!("CARGO_BIN_EXE_cpm"))
        .args(args(&reference))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let dir = temp_dir("sweep-killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_cpm"))
        .args(args(&dir))
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    let finished =
        |d: &Path| std::fs::read_to_string(d.join("sweep.csv")).map_or(0, |t| t.matches(",finished,").count());
    while finished(&dir) < 3 && t0.elapsed().as_secs() < 120 && child.try_wait().unwrap().is_none() {
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let done_before = child.try_wait().unwrap().is_some();
    child.kill().unwrap_or(());
    child.wait().unwrap();
    assert!(!done_before, "the sweep finished before the kill");
    let before = finished(&dir);
    assert!(before < 9, "killed after every run finished");
    let o = Command::new(env!("CARGO_BIN_EXE_cpm"))
        .args(args(&dir))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    println!("killed with {before} of 9 runs finished; the rerun said:\n{said}");
    assert_eq!(said.matches("already finished").count(), before, "{said}");
    assert_eq!(sweep_rows(&reference), sweep_rows(&dir));
}

/// A full disk (writes to /dev/full fail with ENOSPC) stops the run with
/// exit 1 and a message naming the file and the cause, never a panic.
#[test]
fn a_full_disk_fails_with_the_file_and_the_cause() {
    if !Path::new("/dev/full").exists() {
        println!("no /dev/full on this system: skipped");
        return;
    }
    let d = temp_dir("disk-full");
    std::os::unix::fs::symlink("/dev/full", d.join("history.csv")).unwrap();
    let ring = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/breathing-ring.toml");
    let o = cpm(&[
        "run",
        ring.to_str().unwrap(),
        "--set",
        "time.end=1e-7",
        "--force",
        "--out",
        d.to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{e}");
    assert!(
        e.contains("history.csv") && e.contains("No space left on device"),
        "{e}"
    );
    assert!(!e.contains("panicked"), "{e}");
}

/// Under tip branching `cpm run` reports where the tip split: on the
/// console, in `summary.json` (`cracks.branch_points`) and in `report.md`
/// (the B9 example to 40 us: one split, at x = 66 mm, 35.3 us).
#[test]
fn a_run_reports_where_the_tip_splits() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/b9-branching.toml");
    let d = temp_dir("branch");
    let o = cpm(&[
        "run",
        case.to_str().unwrap(),
        "--set",
        "time.end=40e-6",
        "--out",
        d.to_str().unwrap(),
        "--force",
    ]);
    let out = String::from_utf8_lossy(&o.stdout).to_string();
    assert!(o.status.success(), "{out}\n{}", stderr(&o));
    assert!(
        out.contains("branch points        1: (6.6000e-2, 2.0000e-2) m"),
        "{out}"
    );
    let summary: serde_json::Value = summary_of(&d);
    let points = summary["cracks"]["branch_points"].as_array().expect("branch_points");
    assert_eq!(points.len(), 1);
    let x = points[0][0].as_f64().unwrap();
    let t = points[0][2].as_f64().unwrap();
    assert!((x - 0.066).abs() < 1e-9 && (t - 3.53e-5).abs() < 1e-7, "{x} {t}");
    let report = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(report.contains("Tips split"), "{report}");
}

/// `cpm check` warns, with the figures and a hint, about cases that would
/// run but mean little: a velocity boundary whose initial shock exceeds the
/// strength, a cohesive length below the spacing, a notch running outside
/// the body; switching a model off from the command line works on any case
/// and names the keys left unused.
#[test]
fn check_warns_about_shocks_unresolved_cohesive_zones_stray_notches_and_unused_keys() {
    let glass = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/notched-glass-strip.toml");
    let glass = glass.to_str().unwrap();
    let warned = |args: &[&str], what: &str| {
        let o = cpm(args);
        assert_eq!(o.status.code(), Some(0), "{args:?}: {}", stderr(&o));
        let e = stderr(&o);
        assert!(e.contains(what), "{args:?}: no warning {what:?} in:\n{e}");
    };
    let quiet = cpm(&["check", glass]);
    assert_eq!(quiet.status.code(), Some(0), "{}", stderr(&quiet));
    assert!(!stderr(&quiet).contains("warning"), "{}", stderr(&quiet));
    warned(
        &[
            "check",
            glass,
            "--set",
            "boundary.0.velocity.x=-5",
            "--set",
            "boundary.1.velocity.x=5",
        ],
        "its stress wave rho c dv = 6.614e7 Pa exceeds the strength 4.000e7 Pa",
    );
    warned(
        &["check", glass, "--set", "cohesive.strength=100e6"],
        "the cohesive length E G_f / sigma_c^2 = 5.600e-5 m is shorter than the particle spacing 1.250e-4 m",
    );
    warned(
        &[
            "check",
            glass,
            "--set",
            "geometry.notches=[{ from = [0.01, -0.004], to = [0.01, 0.001] }]",
        ],
        "runs outside the body over 80 % of its length",
    );
    warned(
        &[
            "check",
            "--set",
            "damage.model=none",
            "--set",
            "initiation.criterion=rankine",
        ],
        "`damage.A`, `damage.B`, `damage.eps0` not used: [damage] model = \"none\" switches damage off",
    );
    // The default ring is quiet at every spacing with its segment_length,
    // and warned about without it where a segment is shorter than the
    // thickness (8 spacings at 0.0125 mm).
    for spacing in ["0.025e-3", "0.0125e-3"] {
        let o = cpm(&["check", "--set", &format!("discretization.spacing={spacing}")]);
        assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    }
    let mut without = String::new();
    for line in cpm::case::DEFAULT_CASE
        .lines()
        .filter(|l| !l.starts_with("segment_length"))
    {
        without.push_str(line);
        without.push('\n');
    }
    let path = temp_dir("ring-without-segment-length").join("ring.toml");
    std::fs::write(&path, &without).unwrap();
    let ring = path.to_str().unwrap();
    let o = cpm(&["check", ring]);
    assert!(!stderr(&o).contains("warning"), "4 spacings thick: {}", stderr(&o));
    warned(
        &["check", ring, "--set", "discretization.spacing=0.0125e-3"],
        "the ring is 1.000e-4 m thick (8.0 spacings), thinner than the cohesive length 3.056e-4 m and longer than a crack segment (5.000e-5 m)",
    );
    // At 3e5 /s the default ring's radial stretching reaches the strength
    // before its faces' release waves meet (at 1e5 /s, above, it stays at
    // 187 MPa); with a radius (hoop stretching alone) it is quiet.
    warned(
        &["check", "--set", "initial_velocity.strain_rate=3e5"],
        "the radial stress at mid-thickness rises with the hoop stress, to about 2 (lambda + mu) strain_rate T / (2 c_d) = 5.621e8 Pa, above the strength 3.000e8 Pa",
    );
    let o = cpm(&[
        "check",
        "--set",
        "initial_velocity.strain_rate=3e5",
        "--set",
        "initial_velocity.radius=7.958e-3",
    ]);
    assert!(!stderr(&o).contains("warning"), "hoop stretching alone: {}", stderr(&o));
    warned(
        &["check", "--set", "obscuration.enabled=false"],
        "`obscuration.speed_factor`, `obscuration.wave_speed` not used",
    );
}

/// A run of the notched glass strip names the parts of its crack count so
/// that they add up, and prints an empty dissipation as 0, not -0.
#[test]
fn a_run_names_its_cracked_particles_and_prints_zero_as_zero() {
    let glass = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/notched-glass-strip.toml");
    let dir = temp_dir("glass-counts");
    let o = cpm(&[
        "run",
        glass.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--force",
        "--set",
        "output.picture_field=stress",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(!said.contains("-0.0"), "{said}");
    let c = &summary_of(&dir)["cracks"];
    let n = |k: &str| c[k].as_u64().unwrap_or_else(|| panic!("cracks.{k} in {c}"));
    assert_eq!(
        n("cracked_particles"),
        n("notched") + n("nucleations") + n("propagations"),
        "{c}"
    );
    assert!(n("notched") > 0 && n("cut") > 0, "{c}");
    // The history's last row counts the same cracked particles.
    let history = std::fs::read_to_string(dir.join("history.csv")).unwrap();
    let header: Vec<&str> = history.lines().next().unwrap().split(',').collect();
    let column = header
        .iter()
        .position(|h| *h == "cracked_particles")
        .expect("the column");
    let last: Vec<&str> = history.lines().last().unwrap().split(',').collect();
    assert_eq!(
        last[column].parse::<u64>().ok(),
        Some(n("cracked_particles")),
        "{history}"
    );
    let line = format!(
        "cracks               {} cracked particles ({} by the notches, {} nucleations, {} propagations) and {} more enriched",
        n("cracked_particles"),
        n("notched"),
        n("nucleations"),
        n("propagations"),
        n("cut")
    );
    assert!(said.contains(&line), "{line:?} not in:\n{said}");
    assert_eq!(c["dissipated_partly_open"].as_f64(), Some(0.0), "{c}");
    fn negative_zeros(v: &serde_json::Value, at: &str, out: &mut Vec<String>) {
        match v {
            serde_json::Value::Number(x) if x.as_f64().is_some_and(|f| f == 0.0 && f.is_sign_negative()) => {
                out.push(at.to_string())
            }
            serde_json::Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| negative_zeros(x, &format!("{at}[{i}]"), out)),
            serde_json::Value::Object(o) => o.iter().for_each(|(k, x)| negative_zeros(x, &format!("{at}.{k}"), out)),
            _ => {}
        }
    }
    let mut found = Vec::new();
    negative_zeros(&summary_of(&dir), "", &mut found);
    assert!(found.is_empty(), "summary.json has -0 at {found:?}");
    // The pictures: the final state coloured by the stress with its colour
    // bar below (blue at the low end, red at the high end), the history
    // with its fracture panel; two fragments are too few for a size fit,
    // and the report says so.
    let (w, h, px) = picture(&dir.join("final_state.png"));
    assert_eq!((w, h), (900, 970));
    let bar = |x: usize| px[(900 + 27) * w + x];
    assert!(
        bar(252)[2] > 100 && bar(252)[0] < 80,
        "low end of the colour bar {:?}",
        bar(252)
    );
    assert!(
        bar(648)[0] > 150 && bar(648)[2] < 80,
        "high end of the colour bar {:?}",
        bar(648)
    );
    let (w, h, _) = picture(&dir.join("history.png"));
    assert_eq!((w, h), (1000, 900));
    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(report.contains("](history.png)"), "{report}");
    assert!(
        report.contains("only 2 fragments: too few for a meaningful size distribution"),
        "{report}"
    );
}

/// A 3D run (the bar of examples/bar-wave-3d.toml): `cpm run` writes 3D
/// snapshots, a history with `momentum_z`, a summary of dimension 3 and the
/// pictures; a copy of the run directory put back to its last checkpoint
/// (its summary removed, as a killed run has none) resumes to bitwise the
/// same history, snapshots and summary (wall-clock fields aside).
#[test]
fn a_3d_run_writes_its_outputs_and_resumes_to_the_same_bits() {
    let case = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../examples/bar-wave-3d.toml");
    let a = temp_dir("3d-run");
    let o = cpm(&[
        "run",
        case.to_str().unwrap(),
        "--set",
        "output.checkpoint_interval=1.2e-5",
        "--keep-checkpoint",
        "--force",
        "--out",
        a.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let s = summary_of(&a);
    assert_eq!(s["dimension"], 3);
    assert_eq!(s["momentum"].as_array().map(|m| m.len()), Some(3));
    let history = std::fs::read_to_string(a.join("history.csv")).unwrap();
    assert!(
        history.lines().next().unwrap().contains("momentum_y,momentum_z,step"),
        "{history}"
    );
    for f in ["final_state.png", "history.png", "report.md", "particles_000006.vtu"] {
        assert!(a.join(f).exists(), "{f} missing");
    }
    let ck = cpm::output::checkpoint::Checkpoint::<3>::read(&a).expect("a 3D checkpoint");
    assert!(ck.state.step > 0 && ck.state.step < s["steps"].as_u64().unwrap());
    // The copy, put back to the checkpoint.
    let b = temp_dir("3d-resumed");
    for e in std::fs::read_dir(&a).unwrap() {
        let e = e.unwrap();
        std::fs::copy(e.path(), b.join(e.file_name())).unwrap();
    }
    std::fs::remove_file(b.join("summary.json")).unwrap();
    let o = cpm(&["resume", b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let strip = |d: &Path| {
        let mut v = summary_of(d);
        for k in cpm::run::MACHINE_FIELDS {
            v.as_object_mut().unwrap().remove(*k);
        }
        v
    };
    assert_eq!(strip(&a), strip(&b), "the resumed summary differs");
    let mut compared = 0;
    for e in std::fs::read_dir(&a).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".vtu") || name == "history.csv" || name == "particles.pvd" {
            assert!(
                std::fs::read(a.join(&name)).unwrap() == std::fs::read(b.join(&name)).unwrap(),
                "{name} differs after the resume"
            );
            compared += 1;
        }
    }
    assert!(compared >= 9, "{compared} files compared");
}

/// `cpm check --ranks N` prints the decomposition: a row per rank whose
/// particles add up to the case's.
#[test]
fn check_prints_the_decomposition_of_a_rank_count() {
    let o = cpm(&["check", "--ranks", "3"]);
    let said = format!("{}{}", String::from_utf8_lossy(&o.stdout), stderr(&o));
    assert_eq!(o.status.code(), Some(0), "{said}");
    let particles: usize = said
        .lines()
        .find_map(|l| l.strip_prefix("particles"))
        .and_then(|r| r.trim().parse().ok())
        .expect("particles line");
    let rows: Vec<Vec<usize>> = said
        .lines()
        .skip_while(|l| !l.trim_start().starts_with("rank  particles"))
        .skip(1)
        .take_while(|l| l.trim_start().chars().next().is_some_and(|c| c.is_ascii_digit()))
        .map(|l| l.split_whitespace().take(6).map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 3, "{said}");
    assert_eq!(rows.iter().map(|r| r[1]).sum::<usize>(), particles, "{said}");
    assert!(
        rows.iter().all(|r| r[4] > 0 && r[5] > 0),
        "every rank has ghosts: {said}"
    );
}
