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
