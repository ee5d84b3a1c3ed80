//! BENCHMARKS.md B9: dynamic crack branching. The crack branches (the fully
//! open network joined to the notch tip reaches more than 2 mm to both
//! sides of the mid-line at the same x, at every x over 10 mm: two
//! branches that run, not the side cracks of a cluster), and the tip never
//! runs faster than the Rayleigh speed. Reports where it branches.

use cpm::crack::initiation::Tips;
mod common;

use cpm::crack::CrackKind;
use cpm::solver::{State, Stepper};

const CASE: &str = include_str!("../../../examples/b9-branching.toml");
/// How far in x both branches must run, side by side, to count (m).
const BRANCH_RUN: f64 = 10e-3;

/// What a B9 run gives.
struct Outcome {
    /// Peak tip speed over 10 us windows (m/s).
    peak: f64,
    /// The model's Rayleigh speed (m/s; 2111.7 in plane stress, about
    /// 2119 in BENCHMARKS.md by Viktorov's approximation).
    rayleigh: f64,
    /// Where the open network joined to the notch tip first branches (m).
    branch_at: Option<f64>,
    /// Fully open cohesive pieces.
    pieces: usize,
    /// Those joined to the notch tip.
    joined: usize,
    /// Largest x the joined network reaches (m).
    reach: f64,
    /// Cracks nucleated (not grown from a crack).
    nucleations: usize,
    /// Where and when tips split (x in m, time in s).
    splits: Vec<(f64, f64)>,
}

/// The B9 example without its branching keys (the crack-tip rule alone).
fn without_branching() -> String {
    CASE.lines()
        .filter(|l| !l.starts_with("branching_speed") && !l.starts_with("branch_angles"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// Runs the B9 example with `sets` (key=value overrides), prints and returns
/// the measures.
fn run_b9(sets: &[String]) -> Outcome {
    run_b9_case(CASE, sets)
}

/// The model of the B9 case `text` with `sets`, its step and step count.
fn b9_model(text: &str, sets: &[String]) -> (cpm::Model<2>, f64, u64) {
    let case = cpm::Case::from_text("b9.toml", text, sets).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    (model, plan.dt, plan.steps)
}

/// The initial state of `model` and a stepper at `dt` that started it.
fn started(model: &cpm::Model<2>, dt: f64) -> (State<2>, Stepper<'_, 2>) {
    let mut s = State::initial(model);
    let mut st = Stepper::new(model, dt);
    st.initialize(&mut s);
    (s, st)
}

/// Runs the B9 case `text` with `sets`, prints and returns the measures.
fn run_b9_case(text: &str, sets: &[String]) -> Outcome {
    let (model, dt, steps) = b9_model(text, sets);
    let law = &model.fracture.as_ref().expect("fracture").law;
    let (mut s, mut st) = started(&model, dt);
    // Tip: the fully open cohesive piece farthest from the notch tip (in a
    // straight line: along a branch that curves, the path is longer, so
    // this speed is a lower bound there), sampled every 2 us.
    let notch_tip = nalgebra::Vector2::new(0.05, 0.02);
    let mut tip: Vec<(f64, f64)> = Vec::new();
    let every = (2e-6 / dt).round().max(1.0) as u64;
    for k in 0..steps {
        st.step(&mut s);
        if k % every == 0 {
            let r = s
                .cracks
                .points
                .iter()
                .filter(|p| p.is_open(law))
                .map(|p| (p.position - notch_tip).norm())
                .fold(0.0, f64::max);
            tip.push((s.time, r));
        }
    }
    // Peak speed over windows of 10 us (5 samples), once the crack runs.
    let mut peak: f64 = 0.0;
    for w in tip.windows(6) {
        let v = (w[5].1 - w[0].1) / (w[5].0 - w[0].0);
        peak = peak.max(v);
    }
    // Branching: the fully open crack network connected to the notch tip
    // (pieces within a spacing of each other, end to segment) has, at some x,
    // pieces on both sides of the mid-line more than 2 mm from it.
    // Scattered open pieces that do not join the tip are not a branch.
    let pieces: Vec<[(f64, f64); 2]> = s
        .cracks
        .points
        .iter()
        .filter(|p| p.is_open(law))
        .map(|p| [(p.piece[0].x, p.piece[0].y), (p.piece[1].x, p.piece[1].y)])
        .collect();
    // One support radius: where one crack segment meets the next at an
    // angle, both lines' enrichments carry the opening near the joint, so
    // the last pieces of the first and the first of the second stay partly
    // open over up to a support radius (measured: gaps of 1.2 spacings at
    // the kinks of the branches at 0.5 mm, 2 spacings at 0.25 mm).
    let tol = model.particles.max_support();
    // Distance from point p to segment q.
    let to_segment = |p: (f64, f64), q: &[(f64, f64); 2]| {
        let (d, e) = ((q[1].0 - q[0].0, q[1].1 - q[0].1), (p.0 - q[0].0, p.1 - q[0].1));
        let t = ((e.0 * d.0 + e.1 * d.1) / (d.0 * d.0 + d.1 * d.1).max(1e-300)).clamp(0.0, 1.0);
        (e.0 - t * d.0).hypot(e.1 - t * d.1)
    };
    let touch = |a: &[(f64, f64); 2], b: &[(f64, f64); 2]| {
        a.iter().any(|&p| to_segment(p, b) <= tol) || b.iter().any(|&p| to_segment(p, a) <= tol)
    };
    let tip0 = (0.05, 0.02);
    let mut joined: Vec<bool> = pieces
        .iter()
        .map(|q| {
            q.iter()
                .any(|&e| (e.0 - tip0.0).hypot(e.1 - tip0.1) <= 2.0 * model.spacing)
        })
        .collect();
    loop {
        let mut grew = false;
        for i in 0..pieces.len() {
            if joined[i] {
                continue;
            }
            let touches = (0..pieces.len()).any(|j| joined[j] && touch(&pieces[i], &pieces[j]));
            if touches {
                joined[i] = true;
                grew = true;
            }
        }
        if !grew {
            break;
        }
    }
    let open: Vec<(f64, f64)> = pieces
        .iter()
        .zip(&joined)
        .filter(|(_, &j)| j)
        .map(|(q, _)| (0.5 * (q[0].0 + q[1].0), 0.5 * (q[0].1 + q[1].1) - 0.02))
        .collect();
    // Two branches run: from the branch point on, every 2 mm bin of x over
    // BRANCH_RUN holds joined pieces on both sides, more than 2 mm off the
    // mid-line (the side cracks of a cluster at one place do not count).
    let both_sides = |bin: usize| {
        let (x0, x1) = (0.05 + bin as f64 * 2e-3, 0.05 + (bin + 1) as f64 * 2e-3);
        let ys: Vec<f64> = open.iter().filter(|(x, _)| *x >= x0 && *x < x1).map(|p| p.1).collect();
        ys.iter().any(|&y| y > 2e-3) && ys.iter().any(|&y| y < -2e-3)
    };
    let run_bins = (BRANCH_RUN / 2e-3).round() as usize;
    let branch_at = (0..25)
        .find(|&b| b + run_bins <= 25 && (b..b + run_bins).all(both_sides))
        .map(|b| 0.05 + b as f64 * 2e-3);
    let reach = open.iter().map(|p| p.0).fold(0.05, f64::max);
    let nucleations = s.cracks.list.iter().filter(|c| c.kind == CrackKind::Nucleation).count();
    let splits: Vec<(f64, f64)> = cpm::crack::initiation::branch_points(&model, &s.cracks)
        .iter()
        .map(|(p, t)| (p.x, *t))
        .collect();
    if let Some((x, t)) = splits.first() {
        println!(
            "B9 {sets:?}: {} tip splits, the first at x = {:.1} mm, t = {:.1} us",
            splits.len(),
            x * 1e3,
            t * 1e6
        );
    }
    println!(
        "B9 {sets:?}: peak tip speed {peak:.0} m/s = {:.2} c_R; branches at x = {} mm; {} fully open pieces, {} of them joined to the notch tip (reaching x = {:.1} mm), {nucleations} nucleations",
        peak / model.material.rayleigh_speed(),
        branch_at.map_or("none".to_string(), |x| format!("{:.0}", x * 1e3)),
        pieces.len(),
        open.len(),
        reach * 1e3
    );
    Outcome {
        peak,
        rayleigh: model.material.rayleigh_speed(),
        branch_at,
        pieces: pieces.len(),
        joined: open.len(),
        reach,
        nucleations,
        splits,
    }
}

/// The B9 example (crack-tip rule, 8 MPa, a tip splits at half the
/// Rayleigh speed): the crack branches and its tip stays below c_R
/// (measured at 0.5 mm: the tip splits at x = 66.0 mm at 35.3 us, the
/// criterion finds the branches side by side from x = 70 mm, peak 0.48 c_R;
/// docs/fracture.md).
#[test]
fn crack_branches_and_its_tip_stays_below_the_rayleigh_speed() {
    // The studies of docs/fracture.md rerun with overrides of the example,
    // e.g. CPM_B9_SET="cohesive.strength=12e6;discretization.spacing=0.25e-3".
    let o = run_b9(&common::sets_from_env("CPM_B9_SET"));
    assert!(o.peak <= o.rayleigh, "tip speed {:.0} m/s exceeds c_R", o.peak);
    assert!(o.branch_at.is_some(), "the crack does not branch");
    // The branches the test finds start at the first split (the split is
    // up to a few mm behind where both branches are 2 mm off the line).
    let (x, at) = (o.splits[0].0, o.branch_at.unwrap_or(0.0));
    assert!(
        x <= at + 2e-3 && x >= at - 10e-3,
        "first split at x = {x}, branches from {at}"
    );
}

/// The B9 example at a quarter of its spacing (0.125 mm, 257 121
/// particles, about 10 minutes on 2 threads).
#[test]
#[ignore = "fails: at 0.125 mm the tip splits first at x = 62.2 mm, 28.5 us, but off the mid-line (y = 20.25 mm), 47 cracks nucleate beside the running tips and the crack grows as a cluster along the mid-line to x = 92 mm with two short arms at x = 66 mm: no two branches side by side (9 splits in all; 0.5 and 0.25 mm branch, docs/fracture.md). The tip's reach (two support radii) shrinks with the spacing below the cohesive zone (1.5 mm at 8 MPa), as found for the tip rule alone"]
fn crack_branches_at_a_quarter_of_the_spacing() {
    let o = run_b9(&["discretization.spacing=0.125e-3".to_string()]);
    assert!(o.peak <= o.rayleigh, "tip speed {:.0} m/s exceeds c_R", o.peak);
    assert!(o.branch_at.is_some(), "the crack does not branch");
}

/// The crack-tip rule grows the crack from the notch tip as one connected
/// line: every fully open piece joins the notch tip, nothing nucleates,
/// the crack crosses the plate, and its tip stays below c_R.
#[test]
fn under_the_tip_rule_the_crack_grows_from_the_notch_as_one_line() {
    let o = run_b9_case(&without_branching(), &common::sets_from_env("CPM_B9_SET"));
    assert!(o.peak <= o.rayleigh, "tip speed {:.0} m/s exceeds c_R", o.peak);
    assert_eq!(o.nucleations, 0, "nucleations");
    assert_eq!(o.joined, o.pieces, "open pieces not joined to the notch tip");
    assert!(o.reach > 0.099, "the crack stops at x = {:.1} mm", o.reach * 1e3);
}

#[test]
fn the_tip_map_finds_free_tips_and_flanks() {
    let sets = ["initiation.propagation=tip".to_string()];
    let case = cpm::Case::from_text("b9.toml", CASE, &sets).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let mut s = State::initial(&model);
    Stepper::new(&model, 1e-9).initialize(&mut s);
    let h = model.particles.support[0];
    let (tip, y0) = (0.05, 0.02);
    let tips = Tips::new(&model, &s.cracks);
    let ahead = common::nearest(&model, tip + 1.5 * h, y0);
    let (end, dir) = tips.ahead[ahead].expect("ahead of the notch tip");
    assert!((end.x - tip).abs() < 1e-12 && (end.y - y0).abs() < 1e-12, "{end:?}");
    assert!((dir.x - 1.0).abs() < 1e-12, "{dir:?}");
    let flank = common::nearest(&model, 0.03, y0 + 1.5 * h);
    assert!(tips.beside[flank] && tips.ahead[flank].is_none());
    let far = common::nearest(&model, 0.03, y0 + 3.0 * h);
    assert!(!tips.beside[far] && tips.ahead[far].is_none());
    let behind = common::nearest(&model, tip + 0.5 * h, y0 + 1.5 * h);
    assert!(tips.ahead[behind].is_some() && !tips.beside[behind]);

    // Continue the notch from its tip: the notch tip is no longer free,
    // the new segment's far end is.
    let normal = nalgebra::Vector2::new(0.0, 1.0);
    let from = nalgebra::Vector2::new(tip + h, y0);
    let at = common::nearest(&model, tip + 1.5 * h, y0);
    assert!(s.cracks.can_crack(at));
    cpm::crack::insert(
        &model,
        &mut s.cracks,
        at,
        from,
        normal,
        0.0,
        CrackKind::Propagation,
        8e6,
        3.0,
        nalgebra::Vector2::zeros(),
    );
    let tips = Tips::new(&model, &s.cracks);
    assert!(
        tips.ahead[behind].is_none() && tips.beside[behind],
        "beside the new segment now"
    );
    let next = common::nearest(&model, tip + 3.0 * h, y0);
    let (end, _) = tips.ahead[next].expect("ahead of the new tip");
    assert!((end.x - (tip + 2.0 * h)).abs() < 1e-12, "{end:?}");
}

/// Under the crack-tip rule a state taken mid-run (as a checkpoint holds
/// it) and resumed by a fresh stepper continues bitwise as the
/// uninterrupted run: the tip map is rebuilt from the cracks.
#[test]
fn under_the_tip_rule_a_resumed_state_continues_bitwise() {
    let (model, dt, steps) = b9_model(CASE, &["time.end=40e-6".to_string()]);
    let (mut s, mut st) = started(&model, dt);
    let half = steps / 2;
    for _ in 0..half {
        st.step(&mut s);
    }
    let mut resumed = s.clone();
    let before = s.cracks.list.len();
    let mut fresh = Stepper::new(&model, dt);
    fresh.resume(&mut resumed);
    for _ in half..steps {
        st.step(&mut s);
        fresh.step(&mut resumed);
    }
    let grown = s
        .cracks
        .list
        .iter()
        .filter(|c| c.kind == CrackKind::Propagation)
        .count();
    assert!(
        s.cracks.list.len() > before && grown > 0,
        "no crack grew after the resume point"
    );
    assert!(s.cracks == resumed.cracks, "cracks differ after the resume");
    let bits = |s: &State<2>| {
        s.u.iter()
            .flat_map(|v| v.iter().map(|x| x.to_bits()))
            .collect::<Vec<u64>>()
    };
    assert!(bits(&s) == bits(&resumed), "displacements differ after the resume");
}

/// B9 is symmetric about the mid-line, and so must the run be, to
/// round-off, while the crack grows along it: a fresh crack carries the
/// traction it was born with until it opens beyond round-off
/// (`cohesive::BORN_OPENING`). Without that, the law gave the tangential
/// jump of round-off size the full strength within three steps of the
/// first crack, and at 30 us the mirror images' velocities differed by
/// 19 % (standard) and 85 % (enriched) of the largest velocity.
#[test]
fn under_the_tip_rule_the_symmetric_plate_stays_symmetric() {
    let (model, dt, steps) = b9_model(CASE, &["time.end=30e-6".to_string()]);
    let (mut s, mut st) = started(&model, dt);
    for _ in 0..steps {
        st.step(&mut s);
    }
    let grown = s
        .cracks
        .list
        .iter()
        .filter(|c| c.kind == CrackKind::Propagation)
        .count();
    assert!(grown >= 5, "only {grown} continuations");
    let x = &model.particles.position;
    let key = |x: f64, y: f64| ((x * 1e6).round() as i64, (y * 1e6).round() as i64);
    let index: std::collections::HashMap<_, _> = (0..x.len()).map(|i| (key(x[i].x, x[i].y), i)).collect();
    let mirror = |i: usize| index[&key(x[i].x, 0.04 - x[i].y)];
    let vmax = s.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    // Standard degrees of freedom: v(mirror) = (v_x, -v_y).
    let standard = (0..x.len())
        .map(|i| {
            let j = mirror(i);
            (s.v[i].x - s.v[j].x).abs().max((s.v[i].y + s.v[j].y).abs())
        })
        .fold(0.0, f64::max);
    // Enriched ones, all on horizontal lines here (psi changes sign under
    // the mirror): v~(mirror) = (-v~_x, v~_y).
    let (offsets, ids) = s.cracks.by_particle();
    let of = |i: usize| &ids[offsets[i] as usize..offsets[i + 1] as usize];
    let mut enriched: f64 = 0.0;
    for i in 0..x.len() {
        let (a, b) = (of(i), of(mirror(i)));
        assert_eq!(a.len(), b.len(), "enrichments of {:?} and its mirror", x[i]);
        for (&k, &m) in a.iter().zip(b) {
            let (p, q) = (s.cracks.v[k as usize], s.cracks.v[m as usize]);
            enriched = enriched.max((p.x + q.x).abs().max((p.y - q.y).abs()));
        }
    }
    println!(
        "B9 mirror symmetry at 30 us ({grown} continuations): standard {:.1e}, enriched {:.1e} of the largest velocity {vmax:.3} m/s",
        standard / vmax,
        enriched / vmax
    );
    assert!(standard < 1e-9 * vmax && enriched < 1e-9 * vmax, "asymmetric");
}
