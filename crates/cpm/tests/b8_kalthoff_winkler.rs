//! BENCHMARKS.md B8: Kalthoff-Winkler. The crack leaves the notch tip at
//! 60 to 75 degrees to the notch direction (experiment about 70), measured
//! from the cracked particles near the tip.

use cpm::crack::CrackKind;
mod common;

use nalgebra::Vector2;

const CASE: &str = include_str!("../../../examples/b8-kalthoff-winkler.toml");

/// Direction (degrees from +x, in [0, 180)) of the line through `tip` that
/// best fits `points` (largest eigenvector of sum r r^T, r = X - tip).
fn fitted_angle(tip: Vector2<f64>, points: &[Vector2<f64>]) -> f64 {
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let r = p - tip;
        sxx += r.x * r.x;
        sxy += r.x * r.y;
        syy += r.y * r.y;
    }
    let theta = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    theta.to_degrees().rem_euclid(180.0)
}

#[test]
fn crack_leaves_the_notch_tip_at_sixty_to_seventy_five_degrees() {
    // Sensitivity studies rerun with overrides of the example, e.g.
    // CPM_B8_SET="discretization.spacing=0.5e-3;initiation.propagation=tip".
    let sets = common::sets_from_env("CPM_B8_SET");
    let case = cpm::Case::from_text("b8.toml", CASE, &sets).unwrap_or_else(|e| panic!("{e}"));
    let model = cpm::build(&case).unwrap_or_else(|e| panic!("{e}"));
    let plan = cpm::run::plan(&case, &model, 1);
    let (s, st) = common::run_to_end(&model, &plan);
    let tip = Vector2::new(0.05, 0.025);
    let near: Vec<Vector2<f64>> = s
        .cracks
        .list
        .iter()
        .filter(|c| matches!(c.kind, CrackKind::Nucleation | CrackKind::Propagation))
        .map(|c| c.point)
        .filter(|p| (p - tip).norm() < 0.03 && p.y > tip.y - 0.002)
        .collect();
    let first = s
        .cracks
        .list
        .iter()
        .filter(|c| matches!(c.kind, CrackKind::Nucleation | CrackKind::Propagation))
        .map(|c| c.time)
        .fold(f64::INFINITY, f64::min);
    let e = st.energy(&s);
    let angle = fitted_angle(tip, &near);
    println!(
        "B8 {sets:?}: crack angle {angle:.1} deg from {} cracked particles within 30 mm of the tip; first crack at {:.1} us; balance error {:.1e}",
        near.len(),
        first * 1e6,
        e.balance_error
    );
    assert!(near.len() >= 5, "no crack from the tip ({} particles)", near.len());
    assert!((60.0..=75.0).contains(&angle), "crack angle {angle:.1} deg");
    // 2.3e-6 measured.
    assert!(e.balance_error < 1e-4, "energy balance error {:.3e}", e.balance_error);
}
