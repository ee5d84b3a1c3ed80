//! Bulk damage (MODEL.md 4.1) and the loss-of-stability criterion (4.2)
//! on a strip stretched by its end velocities: the damage dissipation
//! closes the energy balance, and the criterion cracks the strip with
//! normals along the load.

mod common;

use cpm::crack::CrackKind;
use cpm::solver::{State, Stepper};

fn strip(nu: f64, initiation: &str) -> String {
    format!(
        r#"
name = "strip"
[geometry]
shape = "rectangle"
width = 0.01
height = 0.002
[discretization]
spacing = 1e-4
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = {nu}
plane = "stress"
[[boundary]]
region = {{ edge = "left" }}
velocity = {{ x = -1.0 }}
[[boundary]]
region = {{ edge = "right" }}
velocity = {{ x = 1.0 }}
[initial_velocity]
kind = "linear"
axis = "x"
strain_rate = 200.0
center = [0.005, 0.0]
[damage]
model = "mazars"
A = 1.0
B = 3000.0
eps0 = 0.9e-3
[cohesive]
strength = 300e6
fracture_energy = 100.0
{initiation}
[time]
end = 8e-6
"#
    )
}

fn run(text: &str) -> (cpm::solver::Energy, State<2>) {
    let (_, model, plan) = common::model(text);
    let mut s = State::initial(&model);
    let mut st = Stepper::new(&model, plan.dt);
    st.initialize(&mut s);
    for _ in 0..plan.steps {
        st.step(&mut s);
    }
    (st.energy(&s), s)
}

#[test]
fn damage_dissipation_closes_the_energy_balance() {
    let (e, s) = run(&strip(0.2, ""));
    let damaged = s.damage.iter().filter(|&&d| d > 0.0).count();
    println!(
        "damage only: dissipated {:.4e} J/m by damage at {damaged} points, balance error {:.2e}",
        e.dissipated_damage, e.balance_error
    );
    assert!(damaged > 0 && e.dissipated_damage > 0.0, "the strip did not damage");
    // 2.2e-3 measured at the default step (2.4e-3 before the balance took
    // the energy the step conserves); 9.3e-3, 2.2e-3, 5.4e-4, 1.3e-4 at cfl
    // 0.8, 0.4, 0.2, 0.1: the damage dissipation's trapezoid in the
    // undamaged energy over steps where the damage jumps, second order in
    // the step (docs/fracture.md, "Damage and stability").
    assert!(e.balance_error < 0.005, "balance error {:.3e}", e.balance_error);
    let (fine, _) = run(&format!("{}\ncfl = 0.1\n", strip(0.2, "")));
    println!("damage only at cfl 0.1: balance error {:.2e}", fine.balance_error);
    assert!(
        fine.balance_error < 2e-4,
        "balance error {:.3e} at cfl 0.1",
        fine.balance_error
    );
    assert!(
        e.balance_error / fine.balance_error > 8.0,
        "not second order: {:.2e} at the default step, {:.2e} at cfl 0.1",
        e.balance_error,
        fine.balance_error
    );
}

#[test]
fn loss_of_stability_cracks_the_strip_normal_to_the_load() {
    // nu = 0: uniaxial stress and strain, so the acoustic tensor first
    // loses definiteness for the normal along the load. (With nu > 0 the
    // scalar-damage tangent localises on inclined planes: 24 degrees at
    // nu = 0.2 here; see docs/fracture.md.)
    let (e, s) = run(&strip(0.0, "[initiation]\ncriterion = \"stability\""));
    let first = s
        .cracks
        .list
        .iter()
        .find(|c| matches!(c.kind, CrackKind::Nucleation))
        .expect("no crack nucleated");
    println!(
        "stability: {} cracked particles, first at t = {:.2} us with normal {:?}; dissipated {:.3e} (cohesive) + {:.3e} (damage) J/m; balance error {:.2e}",
        s.cracks.list.iter().filter(|c| c.is_primary()).count(),
        first.time * 1e6,
        first.normal.as_slice(),
        e.dissipated_cohesive,
        e.dissipated_damage,
        e.balance_error
    );
    assert!(
        first.normal.x.abs() > 0.99,
        "the first crack's normal {:?} is not along the load",
        first.normal
    );
    assert!(e.dissipated_cohesive > 0.0 && e.dissipated_damage > 0.0);
    // 4.9e-6 measured.
    assert!(e.balance_error < 1e-4, "balance error {:.3e}", e.balance_error);
}

/// The strain energy the history rows read from the last stress pass is
/// bitwise the energy a second gather of the gradients gives, with damage
/// and cracks (the Mazars pass) and without damage (the plain pass, the
/// Rankine criterion), at every 50th step while the strip cracks; the
/// steps in between do not keep their energies (as in a run between
/// history rows; the Mazars pass keeps them anyway), and what `energy`
/// reports then is the recomputation; and
/// the enrichment rows the stepper updated crack by crack are those a fresh
/// build gives.
#[test]
fn stored_energies_and_updated_enrichment_rows_match_a_recomputation() {
    let stability = strip(0.0, "[initiation]\ncriterion = \"stability\"");
    let no_damage = strip(0.0, "[initiation]\ncriterion = \"rankine\"").replace(
        "model = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 0.9e-3",
        "model = \"none\"",
    );
    for (tag, text) in [("mazars", stability), ("none", no_damage)] {
        let (_, model, plan) = common::model(&text);
        let mut s = State::initial(&model);
        let mut st = Stepper::new(&model, plan.dt);
        st.initialize(&mut s);
        let (mut checked, mut with_cracks) = (0, 0);
        for k in 0..=plan.steps {
            let due = |k: u64| k % 50 == 0 || k == plan.steps;
            if due(k) {
                // The stored energies, never a second recomputation.
                let stored = st
                    .stored_strain_energy(&s)
                    .unwrap_or_else(|| panic!("{tag}, step {k}: the last stress pass kept no energies"));
                let again = st.strain_energy_recomputed(&s);
                assert_eq!(
                    stored.to_bits(),
                    again.to_bits(),
                    "{tag}, step {k}: {stored:e} vs {again:e}"
                );
                assert_eq!(
                    st.energy(&s).strain.to_bits(),
                    (stored + s.cracks.recoverable()).to_bits()
                );
                checked += 1;
                with_cracks += usize::from(!s.cracks.list.is_empty());
            } else if k % 50 == 25 {
                // The plain pass keeps nothing when told not to and `energy`
                // gathers again; the Mazars pass always keeps them.
                assert_eq!(
                    st.stored_strain_energy(&s).is_some(),
                    tag == "mazars",
                    "{tag}, step {k}: energies kept or not kept against the rule"
                );
                let e = st.energy(&s).strain;
                assert_eq!(
                    e.to_bits(),
                    (st.strain_energy_recomputed(&s) + s.cracks.recoverable()).to_bits()
                );
            }
            if k < plan.steps {
                st.keep_energies(due(k + 1));
                st.step(&mut s);
            }
        }
        println!(
            "{tag}: {checked} states checked, {with_cracks} with cracks, {} enrichments",
            s.cracks.list.len()
        );
        assert!(with_cracks > 0, "{tag}: the strip never cracked");
        // The rows updated crack by crack are those built in one go.
        assert!(
            *st.enrichment() == cpm::crack::enrichment::Enrichment::build(&model, &s.cracks),
            "{tag}: the incrementally updated enrichment rows differ from a fresh build"
        );
        transposes_agree(&model, &s.cracks, st.enrichment(), tag);
    }
}

/// The enrichment's transposed rows hold, in order, what the rows they are
/// gathered in place of hold: each point's enriched gradients are the
/// crack-major entries at that point in crack order (divided by the
/// point's weight), and each crack's cohesive factors are the jump entries
/// of that crack in point order (times the point's weight). Those orders
/// make the parallel gathers bitwise the serial scatters they replaced.
fn transposes_agree(
    model: &cpm::Model<2>,
    cracks: &cpm::crack::Cracks<2>,
    e: &cpm::crack::enrichment::Enrichment<2>,
    tag: &str,
) {
    let nq = model.quadrature.len();
    let mut point_rows = vec![Vec::new(); nq];
    for c in 0..cracks.list.len() {
        for k in e.crack_offsets[c] as usize..e.crack_offsets[c + 1] as usize {
            let q = e.crack_point[k] as usize;
            point_rows[q].push((
                c as u32,
                (e.crack_grad[k] / model.quadrature.weight[q]).map(f64::to_bits),
            ));
        }
    }
    for (q, row) in point_rows.iter().enumerate() {
        let held: Vec<_> = e.point_entries(q).map(|(c, g)| (c, g.map(f64::to_bits))).collect();
        assert_eq!(&held, row, "{tag}: point {q}'s enriched row");
    }
    let mut crack_rows = vec![Vec::new(); cracks.list.len()];
    for (p, pt) in cracks.points.iter().enumerate() {
        for j in e.jump_offsets[p] as usize..e.jump_offsets[p + 1] as usize {
            crack_rows[e.jump_crack[j] as usize].push((p as u32, (pt.weight * e.jump_coef[j]).to_bits()));
        }
    }
    let mut entries = 0;
    for (c, row) in crack_rows.iter().enumerate() {
        let range = e.jump_by_crack_offsets[c] as usize..e.jump_by_crack_offsets[c + 1] as usize;
        let held: Vec<_> = range
            .map(|j| (e.jump_by_crack_point[j], e.jump_by_crack_coef[j].to_bits()))
            .collect();
        assert_eq!(&held, row, "{tag}: crack {c}'s cohesive row");
        entries += row.len();
    }
    assert!(entries > 0, "{tag}: no cohesive entries to check");
}

/// Two radial notches through a thin ring make two fragments, for notches
/// that end exactly on the curved boundaries and for notches that overshoot.
#[test]
fn radial_notches_split_a_ring_into_two_fragments() {
    for (r0, r1) in [(7.8e-3, 8.1e-3), (7.7e-3, 8.2e-3)] {
        let text = format!(
            r#"
name = "ring"
[geometry]
shape = "annulus"
inner_radius = 7.8e-3
outer_radius = 8.1e-3
notches = [{{ from = [{r0}, 0.0], to = [{r1}, 0.0] }}, {{ from = [-{r0}, 0.0], to = [-{r1}, 0.0] }}]
[discretization]
spacing = 0.075e-3
lattice = "polar"
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.3
[cohesive]
strength = 300e6
fracture_energy = 100.0
[time]
end = 1e-9
"#
        );
        let (_, model, _) = common::model(&text);
        let mut s = State::initial(&model);
        let mut st = Stepper::new(&model, 1e-10);
        st.initialize(&mut s);
        let f = cpm::fragments::identify(&model, &s);
        let sizes: Vec<usize> = f.fragments.iter().map(|x| x.particles).collect();
        println!("ring with notches [{r0}, {r1}]: fragments {sizes:?}");
        assert_eq!(f.fragments.len(), 2, "notches from {r0} to {r1}: {sizes:?}");
    }
}
