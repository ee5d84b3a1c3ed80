//! The 1D cohesive chain beside a ring run, free and breaking only where
//! the ring cracked (the interface nearest to each event of the run's
//! `crack_events.csv`, nucleations and propagations): the fragment counts
//! of both every 2 t_c to the case's end (docs/fragmentation.md, "Where
//! the 10 % goes").
//!
//! Usage: `cargo run --release -p cpm --example chain_at_sites -- CASE RUN_DIR [KEY=VALUE ...]`
//! with the case file and `--set` overrides the run had.

use std::process::ExitCode;

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("chain_at_sites: {e}");
            ExitCode::from(2)
        }
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [case_path, dir, sets @ ..] = args.as_slice() else {
        return Err("usage: chain_at_sites CASE RUN_DIR [KEY=VALUE ...]".into());
    };
    let text = std::fs::read_to_string(case_path).map_err(|e| format!("{case_path}: {e}"))?;
    let case = cpm::Case::from_text(case_path, &text, sets).map_err(|e| e.to_string())?;
    let model = cpm::build(&case).map_err(|e| e.to_string())?;
    let mut chain = cpm::laws::ring_chain(&case, &model)
        .ok_or("the case is not a ring with the linear cohesive law under a strain-rate initial velocity")?;
    let (centre, _, _) =
        <cpm::dim::Dim as cpm::dim::Dimension<2>>::annulus(&model.shape).ok_or("the case's shape is not an annulus")?;
    let radius = chain.length / std::f64::consts::TAU;
    let events = format!("{dir}/crack_events.csv");
    let table = std::fs::read_to_string(&events).map_err(|e| format!("{events}: {e}"))?;
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().ok_or(format!("{events}: empty"))?.split(',').collect();
    let column = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or(format!("{events}: no column `{name}`"))
    };
    let (cx, cy) = (column("x")?, column("y")?);
    let mut arcs = Vec::new();
    for (k, line) in lines.enumerate() {
        let fields: Vec<&str> = line.split(',').collect();
        let value = |c: usize| {
            fields.get(c).and_then(|v| v.parse::<f64>().ok()).ok_or(format!(
                "{events}, row {}: `{line}` has no number in column {}",
                k + 2,
                c + 1
            ))
        };
        let (x, y) = (value(cx)? - centre[0], value(cy)? - centre[1]);
        arcs.push(y.atan2(x) * radius);
    }
    let t_c = chain.problem.t_c();
    let times: Vec<f64> = (1..)
        .map(|k| 2.0 * k as f64 * t_c)
        .take_while(|t| *t <= case.time.end * (1.0 + 1e-9))
        .collect();
    let free = chain.run(&times);
    chain.only_at(&arcs);
    let sites = chain.sites.as_ref().map_or(0, |s| s.iter().filter(|x| **x).count());
    let at_sites = chain.run(&times);
    println!(
        "{} crack events, {sites} of the chain's {} interfaces may break; t_c = {t_c:.4e} s",
        arcs.len(),
        chain.elements
    );
    println!("t / t_c, free chain N, chain at the ring's sites N");
    for (a, b) in free.iter().zip(&at_sites) {
        println!("{:.0}, {}, {}", a.time / t_c, a.fragments(), b.fragments());
    }
    Ok(())
}
