//! BENCHMARKS.md B2: elastic waves and energy. A bar (plane stress, nu = 0,
//! 200 particles along) carries a velocity front at the bar speed; a free
//! body conserves energy over 10 transits and momentum to round-off; the
//! patch test gives the exact uniform strain.

mod common;

use cpm::solver::{deterministic_sum, State, Stepper};
use nalgebra::{Matrix2, Vector2};

/// Steel-like bar: c = sqrt(2e11 / 8000) = 5000 m/s; 0.2 m long, 201 x 5 particles.
fn bar(extra: &str) -> String {
    format!(
        r#"
name = "bar"
[geometry]
shape = "rectangle"
width = 0.2
height = 0.004
[discretization]
spacing = 0.001
[material]
density = 8000.0
youngs_modulus = 2e11
poisson_ratio = 0.0
plane = "stress"
{extra}
"#
    )
}

const C: f64 = 5000.0;
const L: f64 = 0.2;

#[test]
fn velocity_front_travels_at_the_bar_speed() {
    let text = bar(&format!(
        r#"
[[boundary]]
region = {{ edge = "left" }}
velocity = {{ x = 1.0 }}
[time]
end = {}
"#,
        0.75 * L / C
    ));
    let (_, model, plan) = common::model(&text);
    let n_along = model.particles.position.iter().filter(|p| p.y.abs() < 1e-12).count();
    assert!(n_along >= 200, "the bar must have 200 particles along, has {n_along}");
    // Centreline particles sorted by x.
    let mut line: Vec<usize> = (0..model.particles.len())
        .filter(|&i| (model.particles.position[i].y - 0.002).abs() < 1e-9)
        .collect();
    line.sort_by(|&a, &b| model.particles.position[a].x.total_cmp(&model.particles.position[b].x));
    let speed = common::front_speed(&model, plan.dt, &line, [0.3 * L / C, 0.7 * L / C], 0.5);
    let err = (speed - C).abs() / C;
    println!(
        "B2 front speed {speed:.2} m/s vs c = {C} m/s: relative error {err:.2e} (dt = {:.3e} s)",
        plan.dt
    );
    assert!(err < 0.01, "front speed {speed} m/s is {:.2} % off c", 100.0 * err);
}

/// Runs `steps` steps, returning the worst relative deviation of the total
/// energy from its initial value and the momentum drift relative to sum m|v|.
fn conservation(text: &str, end_steps: Option<u64>) -> (f64, f64, u64) {
    let (_, model, plan) = common::model(text);
    let mut state = State::initial(&model);
    let mut stepper = Stepper::new(&model, plan.dt);
    stepper.initialize(&mut state);
    let e0 = stepper.energy(&state).total;
    let p0 = stepper.momentum(&state);
    let mass = &model.particles.mass;
    let scale = deterministic_sum(mass.len(), |i| mass[i] * state.v[i].norm());
    let steps = end_steps.unwrap_or(plan.steps);
    let mut worst: f64 = 0.0;
    for k in 0..steps {
        stepper.step(&mut state);
        if k % 10 == 0 || k + 1 == steps {
            worst = worst.max((stepper.energy(&state).total - e0).abs() / e0);
        }
    }
    let dp = (stepper.momentum(&state) - p0).norm() / scale;
    (worst, dp, steps)
}

#[test]
fn free_bar_conserves_energy_over_ten_transits_and_momentum_to_round_off() {
    // Stretching and translating (centre away from the centre of mass), free.
    let text = bar(&format!(
        r#"
[initial_velocity]
kind = "linear"
axis = "x"
strain_rate = 10.0
center = [0.05, 0.0]
[time]
end = {}
"#,
        10.0 * L / C
    ));
    let (drift, dp, steps) = conservation(&text, None);
    println!("B2 free bar, 10 transits ({steps} steps): energy deviation {drift:.2e}, momentum drift {dp:.2e}");
    assert!(drift < 0.005, "energy drifted by {:.3} %", 100.0 * drift);
    assert!(dp < 1e-12, "momentum changed by {dp:e} of sum m|v|");
}

#[test]
fn breathing_ring_conserves_energy_and_momentum() {
    let (drift, dp, steps) = conservation(include_str!("../../../examples/breathing-ring.toml"), None);
    println!("B2 breathing ring (examples/breathing-ring.toml, {steps} steps): energy deviation {drift:.2e}, momentum drift {dp:.2e}");
    assert!(drift < 0.005, "energy drifted by {:.3} %", 100.0 * drift);
    assert!(dp < 1e-12, "momentum changed by {dp:e} of sum m|v|");
}

/// Patch test ([`common::patch_test_error`]) on a 2D body: particles within a
/// support radius of the boundary carry the linear field.
fn patch_test(
    geometry: &str,
    lattice: &str,
    jitter: f64,
    quadrature: &str,
    distance_to_boundary: fn(&Vector2<f64>) -> f64,
) -> f64 {
    let text = format!(
        r#"
name = "patch"
seed = 3
[geometry]
{geometry}
[discretization]
spacing = 0.05
lattice = "{lattice}"
jitter = {jitter}
quadrature = "{quadrature}"
[material]
density = 1000.0
youngs_modulus = 1e9
poisson_ratio = 0.25
[time]
end = 1e-3
"#
    );
    let (_, model, _) = common::model(&text);
    let g = Matrix2::new(1e-3, 2e-4, -5e-4, 3e-4);
    let h = model.particles.support[0];
    let fixed: Vec<bool> = model
        .particles
        .position
        .iter()
        .map(|p| distance_to_boundary(p) < h)
        .collect();
    common::patch_test_error(&model, &g, &fixed)
}

const SQUARE: &str = "shape = \"rectangle\"\nwidth = 1.0\nheight = 1.0";
const DISC: &str = "shape = \"disc\"\nradius = 0.5\ncenter = [0.5, 0.5]";

fn to_square_edge(p: &Vector2<f64>) -> f64 {
    p.x.min(p.y).min(1.0 - p.x).min(1.0 - p.y)
}

fn to_circle(p: &Vector2<f64>) -> f64 {
    0.5 - (p - Vector2::new(0.5, 0.5)).norm()
}

#[test]
fn patch_test_gives_the_exact_uniform_strain_with_the_default_quadrature() {
    let err = patch_test(SQUARE, "square", 0.0, "cell_centre", to_square_edge);
    println!("B2 patch test, square lattice, cell_centre (cell-mean gradient): max relative strain error {err:.2e}");
    assert!(err < 1e-6, "strain error {err:e}");
}

#[test]
fn patch_test_is_exact_on_irregular_clouds_and_curved_boundaries_with_cell_mean_gradients() {
    for (geometry, lattice, jitter, dist) in [
        (SQUARE, "hexagonal", 0.0, to_square_edge as fn(&Vector2<f64>) -> f64),
        (SQUARE, "square", 0.3, to_square_edge),
        (DISC, "square", 0.0, to_circle),
        (DISC, "polar", 0.0, to_circle),
    ] {
        let err = patch_test(geometry, lattice, jitter, "cell_centre", dist);
        let shape = if geometry == SQUARE { "square" } else { "disc" };
        println!("B2 patch test, {shape} body, {lattice} lattice, jitter {jitter}, cell_centre: max relative strain error {err:.2e}");
        assert!(err < 1e-6, "{shape}/{lattice}/{jitter}: strain error {err:e}");
    }
}

/// Point-value gradients do not integrate grad N_I consistently, which is
/// why the default rule carries the cell-mean gradient (docs/validation.md,
/// docs/decisions.md). Asserted: every point rule fails the patch test
/// (strain error above 1e-4, where the default is at round-off); on the
/// regular lattice more Gauss points shrink the error (gauss3 < gauss2 <
/// centre_point) and keep it below 1 %; jitter makes each rule worse.
#[test]
fn patch_test_point_rules_are_inconsistent_and_more_points_shrink_the_error() {
    let mut err = std::collections::HashMap::new();
    for (lattice, jitter, rule) in [
        ("square", 0.0, "centre_point"),
        ("square", 0.0, "gauss2"),
        ("square", 0.0, "gauss3"),
        ("square", 0.3, "centre_point"),
        ("square", 0.3, "gauss3"),
    ] {
        let e = patch_test(SQUARE, lattice, jitter, rule, to_square_edge);
        println!("B2 patch test, {lattice} lattice, jitter {jitter}, {rule}: max relative strain error {e:.2e}");
        assert!(
            e > 1e-4,
            "{lattice}/{jitter}/{rule}: strain error {e:e}: a point rule passes the patch test"
        );
        err.insert((rule, jitter > 0.0), e);
    }
    let at = |rule: &'static str, jittered: bool| err[&(rule, jittered)];
    assert!(
        at("gauss3", false) < at("gauss2", false) && at("gauss2", false) < at("centre_point", false),
        "more Gauss points do not shrink the error: {err:?}"
    );
    assert!(at("centre_point", false) < 1e-2, "{err:?}");
    for rule in ["centre_point", "gauss3"] {
        assert!(
            at(rule, true) > at(rule, false),
            "{rule}: jitter does not make it worse: {err:?}"
        );
    }
}
