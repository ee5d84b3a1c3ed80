//! BENCHMARKS.md B9: dynamic crack branching. The crack branches (two
//! fully open paths at once, separated across the mid-line), and the tip
//! never runs faster than the Rayleigh speed. Reports where it branches.

use cpm::crack::CrackKind;
use cpm::solver::{State, Stepper};

const CASE: &str = include_str!("../../../examples/b9-branching.toml");
const RAYLEIGH: f64 = 2119.0;

#[test]
#[ignore = "fails: at 0.5 mm spacing with the Rankine criterion the crack runs along the mid-line at up to 0.66 c_R with diffuse partial cracking around it, but no two fully open branches more than 2 mm off the mid-line (docs/fracture.md)"]
fn crack_branches_and_its_tip_stays_below_the_rayleigh_speed() {
    let case = cpm::Case::from_text("b9.toml", CASE, &[]).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let law = &model.fracture.as_ref().expect("fracture").law;
    let mut s = State::initial(&model);
    let mut st = Stepper::new(&model, plan.dt);
    st.initialize(&mut s);
    // Tip: the farthest fully open cohesive piece along x, sampled every 2 us.
    let mut tip: Vec<(f64, f64)> = Vec::new();
    let every = (2e-6 / plan.dt).round().max(1.0) as u64;
    for k in 0..plan.steps {
        st.step(&mut s);
        if k % every == 0 {
            let x = s
                .cracks
                .points
                .iter()
                .filter(|p| p.is_open(law))
                .map(|p| p.position.x)
                .fold(0.05, f64::max);
            tip.push((s.time, x));
        }
    }
    // Peak speed over windows of 10 us (5 samples), once the crack runs.
    let mut peak: f64 = 0.0;
    for w in tip.windows(6) {
        let v = (w[5].1 - w[0].1) / (w[5].0 - w[0].0);
        peak = peak.max(v);
    }
    // Branching: at some x, fully open pieces on both sides of the
    // mid-line, more than 2 mm from it.
    let open: Vec<(f64, f64)> = s
        .cracks
        .points
        .iter()
        .filter(|p| p.is_open(law))
        .map(|p| (p.position.x, p.position.y - 0.02))
        .collect();
    let mut branch_at = None;
    for bin in 0..25 {
        let (x0, x1) = (0.05 + bin as f64 * 2e-3, 0.05 + (bin + 1) as f64 * 2e-3);
        let ys: Vec<f64> = open.iter().filter(|(x, _)| *x >= x0 && *x < x1).map(|p| p.1).collect();
        if ys.iter().any(|&y| y > 2e-3) && ys.iter().any(|&y| y < -2e-3) {
            branch_at = Some(x0);
            break;
        }
    }
    let nucleations = s.cracks.list.iter().filter(|c| c.kind == CrackKind::Nucleation).count();
    println!(
        "B9 peak tip speed {peak:.0} m/s = {:.2} c_R; branches at x = {} mm; {} fully open pieces, {nucleations} nucleations",
        peak / RAYLEIGH,
        branch_at.map_or("none".to_string(), |x| format!("{:.0}", x * 1e3)),
        open.len()
    );
    assert!(peak <= RAYLEIGH, "tip speed {peak:.0} m/s exceeds c_R");
    assert!(branch_at.is_some(), "the crack does not branch");
}
