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
    let mut s = cpm::solver::State::initial(model);
    let mut st = cpm::solver::Stepper::new(model, plan.dt);
    st.initialize(&mut s);
    for _ in 0..plan.steps {
        st.step(&mut s);
    }
    (s, st)
}
