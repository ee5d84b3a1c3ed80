//! # cpm — the cracking particles method
//!
//! A meshfree Element-Free Galerkin simulator of dynamic fracture and
//! fragmentation of brittle solids. The flow of one run:
//!
//! ```text
//! case.toml --parse+validate--> Case            (case)
//! Case --build--> Model (immutable)             (model: geometry, neighbours, mls, quadrature)
//! Model + State --step--> State                 (solver)
//! State --observe--> history, snapshots, summary (output, run)
//! ```
//!
//! Physics: `MODEL.md` of the project; the validation ladder: `BENCHMARKS.md`.

#![warn(missing_docs)]

pub mod case;
pub mod chain;
pub mod crack;
pub mod dim;
pub mod fragments;
pub mod geometry;
pub mod kernel;
pub mod laws;
pub mod material;
pub mod mls;
pub mod model;
pub mod neighbours;
pub mod output;
pub mod par;
pub mod quadrature;
pub mod run;
pub mod solver;
pub mod stochastic;
pub mod sweep;

pub use case::Case;
pub use model::{build, Model};
