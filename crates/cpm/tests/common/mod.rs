//! Helpers shared by the validation tests.
#![allow(dead_code)]

use cpm::run::{plan, Plan};
use cpm::{build, Case, Model};

/// Reads a case from TOML text, panicking with the rendered errors.
pub fn case(text: &str) -> Case {
    match Case::from_text("test.toml", text, &[]) {
        Ok(c) => c,
        Err(e) => panic!("{e}"),
    }
}

/// Case overrides from the environment variable `var`, as
/// `key=value;key=value` (for the studies the docs rerun through a test).
pub fn sets_from_env(var: &str) -> Vec<String> {
    std::env::var(var)
        .map(|v| v.split(';').filter(|s| !s.is_empty()).map(str::to_string).collect())
        .unwrap_or_default()
}

/// Builds the model and the plan of a case.
pub fn model(text: &str) -> (Case, Model<2>, Plan) {
    let c = case(text);
    let m = build(&c).unwrap_or_else(|e| panic!("{e}"));
    let p = plan(&c, &m, 1);
    (c, m, p)
}

/// A fresh state of `model`, initialised and stepped to the end of `plan`,
/// with its stepper.
pub fn run_to_end<'m>(model: &'m Model<2>, plan: &Plan) -> (cpm::solver::State<2>, cpm::solver::Stepper<'m, 2>) {
    let (s, st, _) = run_tracking_peak(model, plan, |_, _| 0.0);
    (s, st)
}

/// As [`run_to_end`], also returning the largest value of `f` sampled
/// every 20 steps (a peak energy, say).
pub fn run_tracking_peak<'m>(
    model: &'m Model<2>,
    plan: &Plan,
    f: impl Fn(&cpm::solver::Stepper<'m, 2>, &cpm::solver::State<2>) -> f64,
) -> (cpm::solver::State<2>, cpm::solver::Stepper<'m, 2>, f64) {
    let mut s = cpm::solver::State::initial(model);
    let mut st = cpm::solver::Stepper::scheduled(model, plan.schedule);
    st.initialize(&mut s);
    let mut peak = f64::NEG_INFINITY;
    for k in 0..plan.steps {
        st.step(&mut s);
        if k % 20 == 0 {
            peak = peak.max(f(&st, &s));
        }
    }
    (s, st, peak)
}

/// The particle nearest to `(x, y)`.
pub fn nearest(model: &cpm::Model<2>, x: f64, y: f64) -> usize {
    let p = nalgebra::Vector2::new(x, y);
    (0..model.particles.len())
        .min_by(|&a, &b| {
            let (da, db) = (
                (model.particles.position[a] - p).norm(),
                (model.particles.position[b] - p).norm(),
            );
            da.total_cmp(&db)
        })
        .expect("particles")
}
