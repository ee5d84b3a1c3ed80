//! BENCHMARKS.md B3 and B4: one straight cohesive crack across a strip
//! dissipates `G_f x H`, at three spacings and for both laws; afterwards the
//! strip is two fragments, and (B4, on a stably softening variant) the
//! halves carry no stress, and (on a free variant) they keep their
//! velocities as free bodies. Also: a line pieced from two offset collinear
//! cracks measures its opening at every cohesive point.

mod common;

use cpm::fragments::identify;

const CASE: &str = include_str!("../../../examples/b3-cohesive-strip.toml");
const G_F: f64 = 100.0;
const H: f64 = 0.002;

struct Outcome {
    ratio: f64,
    balance: f64,
    fragments: usize,
    strain_left: f64,
    cracked: usize,
}

fn run(law: &str, spacing: f64) -> Outcome {
    let case = cpm::Case::from_text(
        "b3.toml",
        CASE,
        &[
            format!("cohesive.law={law}"),
            format!("discretization.spacing={spacing}"),
        ],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let (s, st, peak) = common::run_tracking_peak(&model, &plan, |st, s| st.energy(s).strain);
    let e = st.energy(&s);
    Outcome {
        ratio: e.dissipated_cohesive / (G_F * H),
        balance: e.balance_error,
        fragments: identify(&model, &s).fragments.len(),
        strain_left: e.strain / peak,
        cracked: s.cracks.list.iter().filter(|c| c.is_primary()).count(),
    }
}

#[test]
fn one_crack_dissipates_the_fracture_energy_at_three_spacings_for_both_laws() {
    let mut failures = Vec::new();
    for law in ["linear", "exponential"] {
        for spacing in [2e-4, 1e-4, 5e-5] {
            let o = run(law, spacing);
            println!(
                "B3 {law:11} spacing {spacing:.0e}: dissipated / (G_f H) = {:.4}, balance error {:.1e}, {} cracked particles, {} fragments, strain energy left {:.1} % of peak",
                o.ratio,
                o.balance,
                o.cracked,
                o.fragments,
                100.0 * o.strain_left
            );
            if (o.ratio - 1.0).abs() > 0.05 {
                failures.push(format!("{law} at {spacing}: ratio {:.4}", o.ratio));
            }
            if o.balance > 0.02 {
                failures.push(format!("{law} at {spacing}: balance error {:.3}", o.balance));
            }
            // B4, first part: the strip is two pieces.
            if o.fragments != 2 {
                failures.push(format!("{law} at {spacing}: {} fragments", o.fragments));
            }
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

const B4: &str = include_str!("../../../examples/b4-separated-halves.toml");

/// Mass-weighted rigid-body fit `v = V + w e_z x (x - X)` of particle
/// velocities: the mean velocity and the RMS deviation from the fit.
fn rigid_fit(x: &[[f64; 2]], v: &[[f64; 2]], m: &[f64]) -> ([f64; 2], f64) {
    let mt: f64 = m.iter().sum();
    let c = |k: usize, a: &[[f64; 2]]| a.iter().zip(m).map(|(p, w)| p[k] * w).sum::<f64>() / mt;
    let (xc, vc) = ([c(0, x), c(1, x)], [c(0, v), c(1, v)]);
    // w minimises sum m |v - vc - w (-(y - yc), x - xc)|^2.
    let (mut num, mut den) = (0.0, 0.0);
    for ((p, q), w) in x.iter().zip(v).zip(m) {
        let r = [p[0] - xc[0], p[1] - xc[1]];
        num += w * (-r[1] * (q[0] - vc[0]) + r[0] * (q[1] - vc[1]));
        den += w * (r[0] * r[0] + r[1] * r[1]);
    }
    let om = if den > 0.0 { num / den } else { 0.0 };
    let mut sq = 0.0;
    for ((p, q), w) in x.iter().zip(v).zip(m) {
        let r = [p[0] - xc[0], p[1] - xc[1]];
        let d = [q[0] - vc[0] + om * r[1], q[1] - vc[1] - om * r[0]];
        sq += w * (d[0] * d[0] + d[1] * d[1]);
    }
    (vc, (sq / mt).sqrt())
}

/// What B4 measures after the B4 strip has split.
struct Separation {
    fragments: usize,
    open: bool,
    strain_left: f64,
    balance: f64,
    /// Per fragment: mass-weighted mean velocity and RMS deviation from a
    /// rigid-body fit over its speed.
    rigid: Vec<([f64; 2], f64)>,
}

fn separate(spacing: f64) -> Separation {
    let case = cpm::Case::from_text("b4.toml", B4, &[format!("discretization.spacing={spacing}")])
        .unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let (s, st, peak) = common::run_tracking_peak(&model, &plan, |st, s| st.energy(s).strain - s.cracks.recoverable());
    let e = st.energy(&s);
    let bulk = e.strain - s.cracks.recoverable();
    let frag = identify(&model, &s);
    let x = &model.particles.position;
    let shown = s.cracks.displayed(&s.u, x);
    let vel = s.cracks.displayed_velocity(&s.v, x);
    let rigid = (0..frag.fragments.len())
        .map(|f| {
            let members: Vec<usize> = (0..x.len()).filter(|&i| frag.of_particle[i] == f).collect();
            let xs: Vec<[f64; 2]> = members
                .iter()
                .map(|&i| [x[i].x + shown[i].x, x[i].y + shown[i].y])
                .collect();
            let vs: Vec<[f64; 2]> = members.iter().map(|&i| [vel[i].x, vel[i].y]).collect();
            let ms: Vec<f64> = members.iter().map(|&i| model.particles.mass[i]).collect();
            let (vc, rms) = rigid_fit(&xs, &vs, &ms);
            (vc, rms / vc[0].hypot(vc[1]))
        })
        .collect();
    let o = Separation {
        fragments: frag.fragments.len(),
        open: s.cracks.points.iter().all(|p| p.traction.norm() == 0.0),
        strain_left: bulk / peak,
        balance: e.balance_error,
        rigid,
    };
    println!(
        "B4 spacing {spacing:.2e}: {} fragments, crack fully open: {}, strain energy left {:.2e} of its peak ({bulk:.3e} of {peak:.3e} J/m), energy balance error {:.1e}, per fragment (mean velocity m/s, RMS deviation from a rigid-body fit / speed): {:?}",
        o.fragments, o.open, o.strain_left, o.balance, o.rigid
    );
    o
}

/// B4 on `examples/b4-separated-halves.toml` (its crack softens stably;
/// B3's releases 16 G_f H within ns and the halves ring): once the crack is
/// fully open the strip is two fragments and their strain energy is below
/// 1 % of its peak. Measured 1.8e-3 at 2.5e-4 m.
#[test]
fn b4_separated_halves_carry_no_strain_energy() {
    for spacing in [5e-4, 2.5e-4] {
        let o = separate(spacing);
        assert_eq!(o.fragments, 2, "the strip is two pieces");
        assert!(o.open, "every cohesive point is fully open");
        assert!(
            o.strain_left < 0.01,
            "strain energy left {:.3e} of its peak",
            o.strain_left
        );
        // 6.4e-11 and 1.6e-11 measured (the balance of the energy the step
        // conserves; 0.02 was the bound before it).
        assert!(o.balance < 1e-8, "balance error {:.3e}", o.balance);
    }
}

/// B4's last part read strictly: every particle of each half moves with a
/// rigid-body field (RMS deviation of its particle velocities from a
/// rigid-body fit below 1 % of its speed). The halves here are dragged by
/// their ends; the free-body reading is tested on free halves below.
#[test]
#[ignore = "fails, and cannot hold without damping (a reading stricter than B4's: the fragments' own velocities stay constant, b4_free_halves_keep_their_velocities): the crack's onset stops the halves' stretching abruptly and each half rings in its fundamental mode with a velocity amplitude of about (2/pi) V whatever the rates (measured RMS deviation 0.50 and 0.58 of the speed, mean velocities 0.53 and 0.51 m/s against the ends' 1 m/s); see docs/fracture.md"]
fn b4_separated_halves_move_as_rigid_bodies() {
    let o = separate(2.5e-4);
    for (vc, spread) in &o.rigid {
        assert!(
            *spread < 0.01,
            "rigid-body deviation {spread:.3e} of the speed at {vc:?}"
        );
    }
}

/// The snapshot fields see the enriched strain: after the strip has split,
/// the strain energy density carried to the particles, integrated with
/// their volumes, matches the solver's strain energy (a field built from
/// the standard degrees of freedom alone would count the opening as strain,
/// orders of magnitude more).
#[test]
fn snapshot_strain_energy_matches_the_solver_across_an_open_crack() {
    let case = cpm::Case::from_text("b3.toml", CASE, &["discretization.spacing=2e-4".into()])
        .unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let (s, st) = common::run_to_end(&model, &plan);
    assert_eq!(identify(&model, &s).fragments.len(), 2, "the strip has split");
    let fields = ["strain_energy_density".to_string()];
    let arrays = cpm::output::fields::particle_arrays(&st, &s, &fields, None);
    let w = &arrays[0].values;
    let from_fields: f64 = w.iter().zip(&model.particles.volume).map(|(w, v)| w * v).sum();
    let e = st.energy(&s);
    let bulk = e.strain - s.cracks.recoverable();
    println!("B3 split strip: strain energy from the snapshot field {from_fields:.4e} J/m, solver {bulk:.4e} J/m");
    assert!(
        from_fields < 2.0 * bulk && from_fields > 0.5 * bulk,
        "snapshot field {from_fields:e} vs solver {bulk:e}"
    );
}

/// B4's "velocities of free rigid bodies" on halves that are free: the B3
/// strip with no boundary conditions, stretched by its initial velocity
/// alone (2180 /s, ends at +-10.9 m/s), with a line at half the strength
/// so that it cracks (at 0.25 us) before the release waves from the free
/// ends reach the middle; G_f = 100 J/m^2, so the halves fly apart at about
/// 2.6 m/s. After the crack is fully open nothing may change a half's
/// momentum: its mean velocity, as `fragments.csv` reports it, must stay
/// constant.
const B4_FREE: &str = r#"
name = "b4-free-halves"
[geometry]
shape = "rectangle"
width = 0.01
height = 0.002
[discretization]
spacing = 1e-4
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.0
plane = "stress"
[initial_velocity]
kind = "linear"
axis = "x"
strain_rate = 2180.0
center = [0.005, 0.0]
[cohesive]
law = "linear"
strength = 300e6
fracture_energy = 100.0
[initiation]
criterion = "rankine"
weak_lines = [{ from = [0.005, -0.001], to = [0.005, 0.003], factor = 0.5 }]
[time]
end = 4e-6
"#;

/// Per half, once the crack is fully open: its mean reported velocity
/// (x) and the relative spread (max - min over the mean) of the velocity
/// sampled every 4 steps to the end; and the number of samples. Checks on
/// the way that the halves' kinetic energies add up to the body's.
fn free_halves() -> (Vec<(f64, f64)>, usize) {
    let (_, model, plan) = common::model(B4_FREE);
    let mut s = cpm::solver::State::initial(&model);
    let mut st = cpm::solver::Stepper::new(&model, plan.dt);
    st.initialize(&mut s);
    let mut track: Vec<Vec<f64>> = vec![Vec::new(); 2];
    for k in 0..plan.steps {
        st.step(&mut s);
        let open = !s.cracks.points.is_empty() && s.cracks.points.iter().all(|p| p.traction.norm() == 0.0);
        if k % 4 != 0 || !open {
            continue;
        }
        let f = identify(&model, &s);
        assert_eq!(f.fragments.len(), 2, "the strip splits into two halves only");
        let (kf, ke) = (
            f.fragments.iter().map(|f| f.kinetic).sum::<f64>(),
            st.energy(&s).kinetic,
        );
        assert!(
            (kf - ke).abs() <= 1e-12 * ke,
            "fragments' kinetic energy {kf:e} vs the body's {ke:e}"
        );
        for (h, fr) in f.fragments.iter().enumerate() {
            track[h].push(fr.velocity[0]);
        }
    }
    let halves = track
        .iter()
        .map(|v| {
            let mean = v.iter().sum::<f64>() / v.len() as f64;
            let (lo, hi) = v.iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            (mean, (hi - lo) / mean.abs())
        })
        .collect();
    (halves, track[0].len())
}

/// B4, free halves: once the crack is open each half keeps its velocity
/// (relative spread below 1 %; measured 9e-15 and 7e-15 over 3.5 us, seven
/// transits of a half, while the momentum of the standard degrees of
/// freedom alone on each side swings by +-12 % with the halves' ringing).
/// Fails when a fragment's velocity is taken from each particle's own side
/// with its whole mass (4.6 % and 7.4 %: each enriched particle lends the
/// half of its mass that moves with its other side to the wrong fragment).
#[test]
fn b4_free_halves_keep_their_velocities() {
    let (halves, samples) = free_halves();
    println!(
        "B4 free halves, {samples} samples after the crack opened (mean velocity m/s, relative spread): {halves:?}"
    );
    assert!(samples > 100, "the halves separate early ({samples} samples)");
    assert!(
        halves[0].0 < -1.0 && halves[1].0 > 1.0,
        "the halves fly apart: {halves:?}"
    );
    for (v, spread) in halves {
        assert!(spread < 0.01, "half at {v:.4} m/s: relative spread {spread:.3e}");
    }
}

/// A straight line pieced from two cracks that are collinear but not
/// exactly (the second 0.04 spacings off the first's line and turned by
/// 0.3 degrees, as a crack continued from a tip along a ray is): the
/// cohesive points measure a uniform opening `delta` of the line as
/// `delta` wherever every particle of their row is enriched. The particles
/// that the second crack's segment cuts but that already carry the first
/// crack's line are not enriched again, so the first crack's points near
/// the second must take the second's enrichments into their jump (before
/// 2026-12-15 they did not, and a ring 6 spacings thick stayed in one piece
/// under the crack-tip rule).
#[test]
fn a_line_of_two_offset_collinear_cracks_opens_uniformly() {
    let case = cpm::Case::from_text("b3.toml", CASE, &[]).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let mut s = cpm::solver::State::initial(&model);
    let near = |x: f64, y: f64| common::nearest(&model, x, y);
    let (sp, h) = (model.spacing, model.particles.support[0]);
    let first = near(0.005, 0.0006);
    let crack = |cracks: &mut cpm::crack::Cracks<2>, i: usize, offset: f64, angle: f64| {
        let x = model.particles.position[i] + nalgebra::Vector2::new(offset, 0.0);
        let n = nalgebra::Vector2::new(angle.cos(), angle.sin());
        cpm::crack::insert(
            &model,
            cracks,
            i,
            x,
            n,
            0.0,
            cpm::crack::CrackKind::Nucleation,
            300e6,
            100.0,
            nalgebra::Vector2::zeros(),
        );
    };
    crack(&mut s.cracks, first, 0.0, 0.0);
    let of_first = s.cracks.list.len();
    // The first particle up the line that the first crack left unenriched.
    let second = (1..)
        .map(|k| near(0.005, 0.0006 + k as f64 * sp))
        .find(|&i| s.cracks.can_crack(i))
        .expect("room up the line");
    println!(
        "second crack {:.2} support radii up the line",
        (model.particles.position[second].y - 0.0006) / h
    );
    crack(&mut s.cracks, second, 0.04 * sp, 0.3f64.to_radians());
    let (mut checked, mut mixed, mut worst) = (0, 0, 0.0f64);
    for (p, row, error) in rigid_opening(&model, &s.cracks) {
        checked += 1;
        // A point of the first crack whose row holds the second's enrichments.
        if (s.cracks.points[p].crack as usize) < of_first
            && row.iter().any(|&j| s.cracks.of_particle[j] as usize >= of_first)
        {
            mixed += 1;
        }
        worst = worst.max(error);
    }
    println!("two collinear cracks: {checked} fully enriched cohesive points ({mixed} of the first crack reaching the second's enrichments), worst relative error of the measured opening {worst:.1e}");
    assert!(mixed > 0, "the configuration tests nothing");
    assert!(worst < 1e-9, "opening measured with relative error {worst:e}");
}

/// A rigid opening `delta` along x of cracks with normals along x (each
/// enrichment `u~ = delta / 2` on its normal's side) measured at the
/// cohesive points whose rows hold only enriched particles: per such point,
/// its index, the particles of its row, and the relative error of the
/// measured jump.
fn rigid_opening(model: &cpm::Model<2>, cracks: &cpm::crack::Cracks<2>) -> Vec<(usize, Vec<usize>, f64)> {
    let e = cpm::crack::enrichment::Enrichment::build(model, cracks);
    let delta = 1e-7;
    let ue: Vec<_> = cracks
        .list
        .iter()
        .map(|c| nalgebra::Vector2::new(0.5 * delta * c.normal.x.signum(), 0.0))
        .collect();
    (0..cracks.points.len())
        .filter_map(|p| {
            let row: Vec<usize> = (e.mls_offsets[p] as usize..e.mls_offsets[p + 1] as usize)
                .map(|k| e.mls_particle[k] as usize)
                .collect();
            row.iter().all(|&j| cracks.of_particle[j] != cpm::crack::NONE).then(|| {
                let j = e.jump(&ue, p);
                (p, row, ((j.x - delta).abs() + j.y.abs()) / delta)
            })
        })
        .collect()
}

/// The notched glass strip (examples/notched-glass-strip.toml: a sudden
/// pull at +-0.5 m/s; the crack runs from the notch tip and splits it)
/// with the step at `cfl` of the critical one: the balance error and the
/// crack summary.
fn notched_glass(cfl: f64) -> (f64, cpm::output::summary::CrackSummary, f64, usize) {
    let text = include_str!("../../../examples/notched-glass-strip.toml");
    let case = cpm::Case::from_text("glass.toml", text, &[format!("time.cfl={cfl}")]).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let (s, st) = common::run_to_end(&model, &plan);
    let e = st.energy(&s);
    let law = &model.fracture.as_ref().expect("fracture").law;
    let c = cpm::output::summary::CrackSummary::of(&model, &s.cracks, law);
    println!(
        "notched glass strip, cfl {cfl}: balance error {:.2e}, cohesive dissipation {:.6e} J/m (fully open {:.6e}, partly open {:.6e}; by the law from the openings {:.6e}), {} fragments",
        e.balance_error,
        e.dissipated_cohesive,
        c.dissipated_open,
        c.dissipated_partly_open,
        c.dissipated_by_law,
        identify(&model, &s).fragments.len()
    );
    (
        e.balance_error,
        c,
        e.dissipated_cohesive,
        identify(&model, &s).fragments.len(),
    )
}

/// Cracks born beside a notch tip lie where the notch particles'
/// enrichment already opens the body (their supports reach past the tip):
/// a cohesive point's work counts from the jump it is born on, and from the
/// traction that acted (none in the half kick before its birth). Before,
/// the first step booked the whole opening as work against the born
/// traction: 2.4e-3 J/m of spurious dissipation and a balance error of
/// 1.5e-2 (the issue's "1.2e-2 to 2.9e-2": the same offset over the
/// changing energies). Now the error is the explicit step's own, second
/// order in the step at the cohesive law's kink (figures at the asserts
/// below). Asserted: the error below 1e-5 at the default step (cfl 0.4)
/// and 1e-6 at cfl 0.1, falling at least 8-fold; the dissipation split
/// into fully and partly open parts sums to the total to round-off; the
/// strip splits in two.
#[test]
fn a_notched_strip_under_a_sudden_pull_balances_its_energy_and_splits_its_dissipation_exactly() {
    let (coarse, c, total, pieces) = notched_glass(0.4);
    let parts = c.dissipated_open + c.dissipated_partly_open;
    assert!(
        (parts - total).abs() <= 1e-12 * total,
        "fully open {:e} + partly open {:e} = {parts:e}, total {total:e}",
        c.dissipated_open,
        c.dissipated_partly_open
    );
    assert_eq!(pieces, 2, "the strip splits in two");
    // The balance of the energy the step conserves (the staggered kinetic
    // energy): 6.0e-7 measured at the default step (5.2e-4 with the kinetic
    // energy of the integer-step velocities: mutation-checked); 6.2e-5 when
    // a newborn point's first increment uses the born traction that did
    // not act, 1.0e-3 when its work counts from a zero jump (both
    // mutation-checked).
    assert!(coarse < 1e-5, "balance error {coarse:.2e} at the default step");
    let (fine, _, _, _) = notched_glass(0.1);
    // 3.6e-8 measured: what is left is the cohesive work's trapezoid at
    // the law's kinks, second order in the step.
    assert!(fine < 1e-6, "balance error {fine:.2e} at cfl 0.1");
    assert!(
        coarse / fine > 8.0,
        "not second order: {coarse:.2e} at cfl 0.4, {fine:.2e} at 0.1"
    );
}

/// `[initiation] segment_length`: a crack segment longer than the support
/// enriches every particle whose support it cuts, over its whole length
/// (and none beyond), and the enriched particles then open it uniformly:
/// the jump of a rigid separation is measured exactly at every cohesive
/// point whose row is fully enriched, over at least the segment's length.
#[test]
fn a_segment_length_longer_than_the_support_is_cut_and_opens_over_its_length() {
    let length = 1.2e-3;
    for key in [None, Some(length)] {
        let sets: Vec<String> = key.iter().map(|l| format!("initiation.segment_length={l}")).collect();
        let case = cpm::Case::from_text("b3.toml", CASE, &sets).unwrap_or_else(|e| panic!("{e}"));
        let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
        let mut s = cpm::solver::State::initial(&model);
        let i = common::nearest(&model, 0.005, 0.001);
        let x = model.particles.position[i];
        let h = model.particles.support[i];
        let half = key.map_or(h, |l| 0.5 * l);
        assert!(
            half > 2.0 * h || key.is_none(),
            "the test needs a segment longer than the support"
        );
        let n = nalgebra::Vector2::new(1.0, 0.0);
        cpm::crack::insert(
            &model,
            &mut s.cracks,
            i,
            x,
            n,
            0.0,
            cpm::crack::CrackKind::Nucleation,
            300e6,
            100.0,
            nalgebra::Vector2::zeros(),
        );
        // Enriched exactly where the segment [x - half, x + half] (along y) cuts the support.
        let mut wrong = 0;
        for j in 0..model.particles.len() {
            let r = model.particles.position[j] - x;
            let along = r.y.clamp(-half, half);
            let d = (r - nalgebra::Vector2::new(0.0, along)).norm();
            let cut = d < model.particles.support[j] * (1.0 - 1e-9);
            if cut != (s.cracks.of_particle[j] != cpm::crack::NONE) {
                wrong += 1;
            }
        }
        let (mut covered, mut worst) = (0.0, 0.0f64);
        for (p, _, error) in rigid_opening(&model, &s.cracks) {
            covered += s.cracks.points[p].weight;
            worst = worst.max(error);
        }
        println!(
            "segment half length {:.2} support radii: {} enriched, {wrong} wrong; opens uniformly over {:.3} mm (worst error {worst:.1e})",
            half / h,
            s.cracks.list.len(),
            covered * 1e3
        );
        assert_eq!(
            wrong, 0,
            "enriched where the segment does not cut the support, or not where it does"
        );
        assert!(worst < 1e-9, "opening measured with relative error {worst:e}");
        assert!(
            covered >= 2.0 * half,
            "a rigid opening over {covered} m only, segment {} m",
            2.0 * half
        );
    }
}
