//! The built-in default case (the paper's full model on the 0.1 mm ring at
//! 1e5 /s) converges under refinement: counted at 40 t_c at spacings of
//! 0.025, 0.0175 and 0.0125 mm (4, 5.7 and 8 spacings across the ring),
//! the two finest counts lie within 10 % of each other (issue 18, item 1;
//! docs/fragmentation.md, "Convergence of the default case"). With its
//! `[initiation] segment_length = 0.25e-3` (a segment spans the ring's
//! thickness from any particle) and its `[time] dt_until` (the rise-rule
//! step to 2 t_c, then the CFL step) the counts are 222, 234 and 233
//! (2026-12-17; the finest two 0.4 % apart; 223, 235 and 229 with its
//! earlier `cfl = 0.05` to the end); with 0.1e-3 they were 205, 208 and
//! 181, without the key 205, 180 and 88. About 100 s on 2 threads.

/// 40 t_c of the default case (t_c = 10.9 ns).
const END: f64 = 4.4e-7;

/// Fragment count, nucleations, and the chain's and ZMR's counts of the
/// default case at `spacing` counted at 40 t_c.
fn count(spacing: f64, extra: &[String]) -> (usize, usize, f64, f64) {
    let mut sets = vec![
        format!("discretization.spacing={spacing:e}"),
        format!("time.end={END:e}"),
        "output.interval=0".to_string(),
    ];
    sets.extend_from_slice(extra);
    let case = cpm::Case::default_case(&sets).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, rayon::current_num_threads());
    let dir = std::env::temp_dir().join(format!("cpm-default-converges-{}-{spacing:e}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = cpm::run::run(&case, &model, &plan, &dir, &mut |_| {}).unwrap_or_else(|e| panic!("{e}"));
    let _ = std::fs::remove_dir_all(&dir);
    let f = s.fragments.as_ref().expect("fragments");
    let c = s.cracks.as_ref().expect("cracks");
    let l = s.laws.as_ref().expect("laws");
    let ring = 2.0 * std::f64::consts::PI * 7.958e-3;
    let chain = l.chain.as_ref().map_or(f64::NAN, |ch| ch.fragments as f64);
    (
        f.count_min_particles,
        c.nucleations,
        chain,
        ring / l.zhou_molinari_ramesh,
    )
}

#[test]
fn the_default_case_counted_at_40_tc_converges_with_spacing() {
    let spacings = [0.025e-3, 0.0175e-3, 0.0125e-3];
    let mut counts = Vec::new();
    for h in spacings {
        let (n, nucleations, chain, zmr) = count(h, &[]);
        println!(
            "default case at {:.4} mm, 40 t_c: N = {n}, {nucleations} nucleations; 1D cohesive chain {chain:.0}, ZMR {zmr:.0}",
            h * 1e3
        );
        counts.push(n as f64);
    }
    let change = (counts[2] - counts[1]).abs() / counts[1];
    println!("two finest differ by {:.1} %", 100.0 * change);
    assert!(
        change < 0.10,
        "the default case's count changes by {:.1} % between the two finest spacings (N = {counts:?})",
        100.0 * change
    );
}
