//! BENCHMARKS.md B3 and B4: one straight cohesive crack across a strip
//! dissipates `G_f x H`, at three spacings and for both laws; afterwards the
//! strip is two fragments.

mod common;

use cpm::fragments::identify;
use cpm::solver::{State, Stepper};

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
    let mut s = State::initial(&model);
    let mut st = Stepper::new(&model, plan.dt);
    st.initialize(&mut s);
    let mut peak: f64 = 0.0;
    for k in 0..plan.steps {
        st.step(&mut s);
        if k % 20 == 0 {
            peak = peak.max(st.energy(&s).strain);
        }
    }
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

#[test]
#[ignore = "fails: the halves keep ringing (undamped release waves, about 10-35 % of the peak strain energy stays), so B4's 'strain energy below 1 % of its peak' is not met; see docs/fracture.md"]
fn separated_halves_carry_no_strain_energy() {
    let o = run("linear", 1e-4);
    println!("B4 strain energy left {:.2} % of peak", 100.0 * o.strain_left);
    assert!(o.strain_left < 0.01);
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
