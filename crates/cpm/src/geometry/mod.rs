//! Shapes, notches and particle generation.

pub mod cell;
pub mod lattice;
pub mod shape;
pub mod solid;

pub use lattice::{discretize, Cloud, Lattice, QuadratureRule};
pub use shape::{Curve, EdgeTag, Shape, P2};
pub use solid::{discretize_solid, Cloud3, Solid, P3};

/// A straight line cut that exists at t = 0 as a traction-free crack.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Notch {
    /// One end (m).
    pub from: P2,
    /// The other end (m).
    pub to: P2,
}
