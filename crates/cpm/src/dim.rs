//! What differs between 2D and 3D, chosen at compile time.
//!
//! The numeric kernels (MLS, quadrature rows, the step, the time step) are
//! generic over `const D: usize`; what depends on the dimension beyond
//! vector sizes (the body's shape and its background cells) is reached
//! through [`Dimension`], implemented by [`Dim`] for `D = 2` and `D = 3`.
//! Code generic over `D` names the bound `Dim: Dimension<D>`; a 2D-only
//! function takes `Model<2>`, so a 3D run cannot reach it: generic code
//! calls it through [`Dimension::two`], which hands its arguments over as
//! their 2D types in 2D and is `None` in 3D.

use crate::geometry::cell::Cell;
use crate::geometry::solid::{Block, Solid};
use crate::geometry::{Cloud, Shape};
use crate::quadrature::Contour;
use nalgebra::SVector;

/// The implementor of [`Dimension`] for 2 and 3.
#[derive(Debug, Clone, Copy)]
pub struct Dim;

/// The dimension-specific parts of a model.
pub trait Dimension<const D: usize> {
    /// The body's shape (a plane shape in 2D, a solid in 3D).
    type Shape: Clone + std::fmt::Debug + Send + Sync;
    /// A background quadrature cell, which gives the contour of its part of the body.
    type Cell: Copy + std::fmt::Debug + Send + Sync;
    /// Whether `p` lies inside `shape` grown by `tol` (m).
    fn contains(shape: &Self::Shape, p: &SVector<f64, D>, tol: f64) -> bool;
    /// Area (2D, m^2) or volume (3D, m^3) of the body.
    fn measure(shape: &Self::Shape) -> f64;
    /// Bounding box (lower, upper corner).
    fn bbox(shape: &Self::Shape) -> (SVector<f64, D>, SVector<f64, D>);
    /// The contour rule (points with `n dGamma`) of a cell's part inside the body.
    fn contour(cell: &Self::Cell, shape: &Self::Shape) -> Contour<D>;
    /// The annulus a body is (centre in its plane, inner and outer radius),
    /// which gives fragments an arc length; `None` for other bodies and in 3D.
    fn annulus(shape: &Self::Shape) -> Option<([f64; 2], f64, f64)>;
    /// `x` as its 2D type: `Some(x)` in 2D, `None` in 3D. The way from
    /// generic code into a 2D-only function (the crack segments, the
    /// plane's stability scan): the 3D step has no path into it.
    fn two<'a, F: Family>(x: F::Of<'a, D>) -> Option<F::Of<'a, 2>>
    where
        Dim: Dimension<D> + Dimension<2>;
    /// A 2D value as the type of dimension `D`: `Some(x)` in 2D, `None` in 3D.
    fn of_two<'a, F: Family>(x: F::Of<'a, 2>) -> Option<F::Of<'a, D>>
    where
        Dim: Dimension<D> + Dimension<2>;
}

/// A family of types indexed by the dimension (the arguments of a 2D-only
/// function, say), for [`Dimension::two`].
pub trait Family {
    /// The member of dimension `D`.
    type Of<'a, const D: usize>
    where
        Dim: Dimension<D>;
}

/// The shape type of dimension `D`.
pub type ShapeOf<const D: usize> = <Dim as Dimension<D>>::Shape;

/// Particles and quadrature points of dimension `D`.
pub type CloudOf<const D: usize> = Cloud<SVector<f64, D>, <Dim as Dimension<D>>::Cell>;

impl Dimension<2> for Dim {
    type Shape = Shape;
    type Cell = Cell;
    fn two<'a, F: Family>(x: F::Of<'a, 2>) -> Option<F::Of<'a, 2>> {
        Some(x)
    }
    fn of_two<'a, F: Family>(x: F::Of<'a, 2>) -> Option<F::Of<'a, 2>> {
        Some(x)
    }
    fn contains(shape: &Shape, p: &SVector<f64, 2>, tol: f64) -> bool {
        shape.contains(p, tol)
    }
    fn measure(shape: &Shape) -> f64 {
        shape.area()
    }
    fn bbox(shape: &Shape) -> (SVector<f64, 2>, SVector<f64, 2>) {
        shape.bbox()
    }
    fn contour(cell: &Cell, shape: &Shape) -> Contour<2> {
        cell.contour(shape)
    }
    fn annulus(shape: &Shape) -> Option<([f64; 2], f64, f64)> {
        match *shape {
            Shape::Annulus {
                center,
                inner_radius,
                outer_radius,
            } => Some(([center.x, center.y], inner_radius, outer_radius)),
            _ => None,
        }
    }
}

impl Dimension<3> for Dim {
    type Shape = Solid;
    type Cell = Block;
    fn two<'a, F: Family>(_: F::Of<'a, 3>) -> Option<F::Of<'a, 2>> {
        None
    }
    fn of_two<'a, F: Family>(_: F::Of<'a, 2>) -> Option<F::Of<'a, 3>> {
        None
    }
    fn contains(shape: &Solid, p: &SVector<f64, 3>, tol: f64) -> bool {
        shape.contains(p, tol)
    }
    fn measure(shape: &Solid) -> f64 {
        shape.volume()
    }
    fn bbox(shape: &Solid) -> (SVector<f64, 3>, SVector<f64, 3>) {
        shape.bbox()
    }
    fn contour(cell: &Block, shape: &Solid) -> Contour<3> {
        cell.contour(shape)
    }
    fn annulus(_: &Solid) -> Option<([f64; 2], f64, f64)> {
        None
    }
}
