//! Bodies in 3D: shapes, their faces, particle lattices and background
//! quadrature cells.
//!
//! A background cell is an axis-aligned box. A cell inside the body
//! integrates the cell-mean gradient over its six faces; a cell cut by the
//! body's surface is divided into [`VOXELS`]^3 voxels, the voxels whose
//! centres lie inside make up its part of the body, and its contour is the
//! exposed voxel faces (a closed surface, so the linear patch test holds
//! exactly; the normalisation by `G = oint (x - x_q) (x) n` in
//! [`crate::quadrature`] makes it exact to round-off). Neighbouring cells
//! compute shared faces from the same global voxel indices, so their
//! contributions cancel. A cut cell weighs its voxels' volume, so that
//! `sum_q V_q grad~ N_I = oint N_I n` holds over the voxelised body (the
//! equilibrium of the patch test); the weights then sum to the voxelised
//! volume, within a second-order error of the body's (the voxels' centres
//! decide; measured in the unit test below).

use super::lattice::{Cloud, Lattice, QuadratureRule};
use crate::stochastic::{uniform, STREAM_JITTER};
use nalgebra::SVector;
use std::f64::consts::PI;

/// A point or vector in 3D (m).
pub type P3 = SVector<f64, 3>;

/// Voxels along each side of a cut background cell.
pub const VOXELS: usize = 4;

/// A 3D body.
#[derive(Debug, Clone, PartialEq)]
pub enum Solid {
    /// Axis-aligned box from `origin` to `origin + size`.
    Box {
        /// Lower corner (m).
        origin: P3,
        /// Width, height, depth along x, y, z (m).
        size: P3,
    },
    /// Solid circular cylinder.
    Cylinder {
        /// Middle of the axis (m).
        center: P3,
        /// Radius (m).
        radius: f64,
        /// Length along the axis (m).
        length: f64,
        /// Axis: 0 = x, 1 = y, 2 = z.
        axis: usize,
    },
    /// Circular tube.
    Tube {
        /// Middle of the axis (m).
        center: P3,
        /// Inner radius (m).
        inner_radius: f64,
        /// Outer radius (m).
        outer_radius: f64,
        /// Length along the axis (m).
        length: f64,
        /// Axis: 0 = x, 1 = y, 2 = z.
        axis: usize,
    },
    /// Solid sphere.
    Sphere {
        /// Centre (m).
        center: P3,
        /// Radius (m).
        radius: f64,
    },
    /// Spherical shell.
    SphericalShell {
        /// Centre (m).
        center: P3,
        /// Inner radius (m).
        inner_radius: f64,
        /// Outer radius (m).
        outer_radius: f64,
    },
}

/// The distance from `p` to the axis through `c` along `axis`, and the axial offset.
fn axial(p: &P3, c: &P3, axis: usize) -> (f64, f64) {
    let d = p - c;
    let along = d[axis];
    let mut r2 = 0.0;
    for k in 0..3 {
        if k != axis {
            r2 += d[k] * d[k];
        }
    }
    (r2.sqrt(), along)
}

/// A box, or a curved body by its radii: around an axis (a cylinder is a
/// tube with no hole) or about a centre (a sphere is a shell with no hole).
enum Form {
    /// `Solid::Box`: lower corner and size (m).
    Box(P3, P3),
    /// A tube or cylinder: centre, inner and outer radius, length (m), axis.
    Prism(P3, f64, f64, f64, usize),
    /// A spherical shell or sphere: centre, inner and outer radius (m).
    Ball(P3, f64, f64),
}

impl Solid {
    /// The body as a box or by its radii.
    fn form(&self) -> Form {
        match *self {
            Solid::Box { origin, size } => Form::Box(origin, size),
            Solid::Cylinder {
                center,
                radius,
                length,
                axis,
            } => Form::Prism(center, 0.0, radius, length, axis),
            Solid::Tube {
                center,
                inner_radius,
                outer_radius,
                length,
                axis,
            } => Form::Prism(center, inner_radius, outer_radius, length, axis),
            Solid::Sphere { center, radius } => Form::Ball(center, 0.0, radius),
            Solid::SphericalShell {
                center,
                inner_radius,
                outer_radius,
            } => Form::Ball(center, inner_radius, outer_radius),
        }
    }

    /// Volume (m^3).
    pub fn volume(&self) -> f64 {
        match self.form() {
            Form::Box(_, size) => size.x * size.y * size.z,
            Form::Prism(_, ri, ro, length, _) => PI * (ro * ro - ri * ri) * length,
            Form::Ball(_, ri, ro) => 4.0 / 3.0 * PI * (ro.powi(3) - ri.powi(3)),
        }
    }

    /// Bounding box (lower, upper corner).
    pub fn bbox(&self) -> (P3, P3) {
        match self.form() {
            Form::Box(origin, size) => (origin, origin + size),
            Form::Prism(center, _, r, length, axis) => {
                let mut e = P3::repeat(r);
                e[axis] = 0.5 * length;
                (center - e, center + e)
            }
            Form::Ball(center, _, r) => (center - P3::repeat(r), center + P3::repeat(r)),
        }
    }

    /// Whether `p` is inside the body grown by `tol` (shrunk for `tol < 0`).
    pub fn contains(&self, p: &P3, tol: f64) -> bool {
        match self.form() {
            Form::Box(origin, size) => (0..3).all(|k| p[k] >= origin[k] - tol && p[k] <= origin[k] + size[k] + tol),
            Form::Prism(center, ri, ro, length, axis) => {
                let (r, a) = axial(p, &center, axis);
                r >= ri - tol && r <= ro + tol && a.abs() <= 0.5 * length + tol
            }
            Form::Ball(center, ri, ro) => {
                let r = (p - center).norm();
                r >= ri - tol && r <= ro + tol
            }
        }
    }

    /// Names of the faces that boundary regions may select.
    pub fn face_names(&self) -> &'static [&'static str] {
        match self {
            Solid::Box { .. } => &["left", "right", "bottom", "top", "back", "front"],
            Solid::Cylinder { .. } => &["outer", "ends"],
            Solid::Tube { .. } => &["inner", "outer", "ends"],
            Solid::Sphere { .. } => &["outer"],
            Solid::SphericalShell { .. } => &["inner", "outer"],
        }
    }

    /// Distance from `p` to the named face (`None` if the shape has no such face).
    pub fn face_distance(&self, face: &str, p: &P3) -> Option<f64> {
        match *self {
            Solid::Box { origin, size } => {
                let (k, at) = match face {
                    "left" => (0, origin.x),
                    "right" => (0, origin.x + size.x),
                    "bottom" => (1, origin.y),
                    "top" => (1, origin.y + size.y),
                    "back" => (2, origin.z),
                    "front" => (2, origin.z + size.z),
                    _ => return None,
                };
                Some((p[k] - at).abs())
            }
            Solid::Cylinder {
                center,
                radius,
                length,
                axis,
            } => {
                let (r, a) = axial(p, &center, axis);
                match face {
                    "outer" => Some((r - radius).abs()),
                    "ends" => Some((a.abs() - 0.5 * length).abs()),
                    _ => None,
                }
            }
            Solid::Tube {
                center,
                inner_radius,
                outer_radius,
                length,
                axis,
            } => {
                let (r, a) = axial(p, &center, axis);
                match face {
                    "inner" => Some((r - inner_radius).abs()),
                    "outer" => Some((r - outer_radius).abs()),
                    "ends" => Some((a.abs() - 0.5 * length).abs()),
                    _ => None,
                }
            }
            Solid::Sphere { center, radius } => match face {
                "outer" => Some(((p - center).norm() - radius).abs()),
                _ => None,
            },
            Solid::SphericalShell {
                center,
                inner_radius,
                outer_radius,
            } => {
                let r = (p - center).norm();
                match face {
                    "inner" => Some((r - inner_radius).abs()),
                    "outer" => Some((r - outer_radius).abs()),
                    _ => None,
                }
            }
        }
    }

    /// The smallest extent of the body (m): the thickness of a wall, else the
    /// smallest side or diameter.
    pub fn smallest_extent(&self) -> f64 {
        match *self {
            Solid::Box { size, .. } => size.min(),
            Solid::Cylinder { radius, length, .. } => (2.0 * radius).min(length),
            Solid::Tube {
                inner_radius,
                outer_radius,
                length,
                ..
            } => (outer_radius - inner_radius).min(length),
            Solid::Sphere { radius, .. } => 2.0 * radius,
            Solid::SphericalShell {
                inner_radius,
                outer_radius,
                ..
            } => outer_radius - inner_radius,
        }
    }
}

/// A point of a body's surface quadrature.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfacePoint {
    /// The face it lies on (a name of [`Solid::face_names`]).
    pub face: &'static str,
    /// Position (m).
    pub position: P3,
    /// Outward unit normal.
    pub normal: P3,
    /// Area weight (m^2).
    pub weight: f64,
}

/// Gauss points of a tensor rule on `[a0, a1] x [b0, b1]` split into
/// `na x nb` pieces: `(a, b, weight)`.
fn patch(a0: f64, a1: f64, na: usize, b0: f64, b1: f64, nb: usize) -> Vec<(f64, f64, f64)> {
    let (da, db) = ((a1 - a0) / na as f64, (b1 - b0) / nb as f64);
    let mut out = Vec::with_capacity(4 * na * nb);
    for i in 0..na {
        for j in 0..nb {
            for (s, ws) in GAUSS2 {
                for (t, wt) in GAUSS2 {
                    out.push((a0 + (i as f64 + s) * da, b0 + (j as f64 + t) * db, ws * wt * da * db));
                }
            }
        }
    }
    out
}

/// Unit vectors `e_i`, `e_j` normal to `axis`, right-handed with it.
fn across(axis: usize) -> (P3, P3) {
    let mut ei = P3::zeros();
    let mut ej = P3::zeros();
    ei[(axis + 1) % 3] = 1.0;
    ej[(axis + 2) % 3] = 1.0;
    (ei, ej)
}

impl Solid {
    /// A quadrature of the body's surface, face by face: 2 x 2 Gauss points
    /// on pieces of about `spacing` (in angle at the larger radius), exact
    /// for the area of every face.
    pub fn surface(&self, spacing: f64) -> Vec<SurfacePoint> {
        let pieces = |len: f64| ((len / spacing).ceil() as usize).max(1);
        let mut out = Vec::new();
        let mut push = |face: &'static str, position: P3, normal: P3, weight: f64| {
            out.push(SurfacePoint {
                face,
                position,
                normal,
                weight,
            })
        };
        // A side of a cylinder of radius r, outward sign `sign` (radial).
        let lateral = |face,
                       c: P3,
                       r: f64,
                       length: f64,
                       axis: usize,
                       sign: f64,
                       push: &mut dyn FnMut(&'static str, P3, P3, f64)| {
            let (ei, ej) = across(axis);
            let mut ea = P3::zeros();
            ea[axis] = 1.0;
            let n_t = pieces(2.0 * PI * r).max(8);
            for (t, z, w) in patch(0.0, 2.0 * PI, n_t, -0.5 * length, 0.5 * length, pieces(length)) {
                let radial = ei * t.cos() + ej * t.sin();
                push(face, c + radial * r + ea * z, radial * sign, w * r);
            }
        };
        let ends =
            |c: P3, r0: f64, r1: f64, length: f64, axis: usize, push: &mut dyn FnMut(&'static str, P3, P3, f64)| {
                let (ei, ej) = across(axis);
                for side in [-1.0, 1.0] {
                    let mut n = P3::zeros();
                    n[axis] = side;
                    let n_t = pieces(2.0 * PI * r1).max(8);
                    for (rr, t, w) in patch(r0, r1, pieces(r1 - r0), 0.0, 2.0 * PI, n_t) {
                        push(
                            "ends",
                            c + (ei * t.cos() + ej * t.sin()) * rr + n * (0.5 * length),
                            n,
                            w * rr,
                        );
                    }
                }
            };
        let sphere = |face, c: P3, r: f64, sign: f64, push: &mut dyn FnMut(&'static str, P3, P3, f64)| {
            let n_p = pieces(PI * r).max(4);
            let n_t = pieces(2.0 * PI * r).max(8);
            for (p, t, w) in patch(0.0, PI, n_p, 0.0, 2.0 * PI, n_t) {
                let radial = P3::new(p.sin() * t.cos(), p.sin() * t.sin(), p.cos());
                push(face, c + radial * r, radial * sign, w * r * r * p.sin());
            }
        };
        match *self {
            Solid::Box { origin, size } => {
                let names = ["left", "right", "bottom", "top", "back", "front"];
                for k in 0..3 {
                    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
                    for (side, name) in [(-1.0, names[2 * k]), (1.0, names[2 * k + 1])] {
                        let mut n = P3::zeros();
                        n[k] = side;
                        for (a, b, w) in patch(0.0, size[i], pieces(size[i]), 0.0, size[j], pieces(size[j])) {
                            let mut x = origin;
                            x[k] += if side > 0.0 { size[k] } else { 0.0 };
                            x[i] += a;
                            x[j] += b;
                            push(name, x, n, w);
                        }
                    }
                }
            }
            Solid::Cylinder {
                center,
                radius,
                length,
                axis,
            } => {
                lateral("outer", center, radius, length, axis, 1.0, &mut push);
                ends(center, 0.0, radius, length, axis, &mut push);
            }
            Solid::Tube {
                center,
                inner_radius,
                outer_radius,
                length,
                axis,
            } => {
                lateral("outer", center, outer_radius, length, axis, 1.0, &mut push);
                lateral("inner", center, inner_radius, length, axis, -1.0, &mut push);
                ends(center, inner_radius, outer_radius, length, axis, &mut push);
            }
            Solid::Sphere { center, radius } => sphere("outer", center, radius, 1.0, &mut push),
            Solid::SphericalShell {
                center,
                inner_radius,
                outer_radius,
            } => {
                sphere("outer", center, outer_radius, 1.0, &mut push);
                sphere("inner", center, inner_radius, -1.0, &mut push);
            }
        }
        out
    }
}

/// A background quadrature cell in 3D: an axis-aligned box, given by the
/// global indices of its voxels (so that neighbours compute shared faces
/// identically).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Block {
    /// Lower corner of the background grid (m).
    pub origin: P3,
    /// Edge of a cell (m).
    pub edge: P3,
    /// Cell index along each axis.
    pub index: [usize; 3],
    /// Entirely inside the body.
    pub full: bool,
}

/// Gauss-Legendre points and weights on `[0, 1]`.
const GAUSS2: [(f64, f64); 2] = [(0.211_324_865_405_187_1, 0.5), (0.788_675_134_594_812_9, 0.5)];

impl Block {
    /// The corner of voxel `v` (global voxel index: cell index times
    /// [`VOXELS`] plus the voxel's; may be negative for a neighbour's).
    fn voxel_corner(&self, v: [i64; 3]) -> P3 {
        P3::from_fn(|k, _| self.origin[k] + v[k] as f64 * self.edge[k] / VOXELS as f64)
    }

    /// Global index of this cell's voxel `(a, b, c)` offset by `d`.
    fn voxel(&self, a: usize, b: usize, c: usize, d: [i64; 3]) -> [i64; 3] {
        let n = VOXELS as i64;
        [
            self.index[0] as i64 * n + a as i64 + d[0],
            self.index[1] as i64 * n + b as i64 + d[1],
            self.index[2] as i64 * n + c as i64 + d[2],
        ]
    }

    /// Whether the voxel of global index `g` is inside `solid` (by its
    /// centre, computed the same way by every cell that asks).
    fn voxel_inside(&self, solid: &Solid, g: [i64; 3]) -> bool {
        let lo = self.voxel_corner(g);
        let hi = self.voxel_corner([g[0] + 1, g[1] + 1, g[2] + 1]);
        solid.contains(&((lo + hi) * 0.5), 0.0)
    }

    /// The voxels of the cell inside `solid`, as a `VOXELS^3` mask in x-fastest order.
    fn inside_voxels(&self, solid: &Solid) -> Vec<bool> {
        let n = VOXELS;
        let mut mask = vec![false; n * n * n];
        for c in 0..n {
            for b in 0..n {
                for a in 0..n {
                    mask[a + n * (b + n * c)] = self.voxel_inside(solid, self.voxel(a, b, c, [0; 3]));
                }
            }
        }
        mask
    }

    /// Volume and centroid of the cell's part inside the body (voxelised for cut cells).
    pub fn inside(&self, solid: &Solid) -> (f64, P3) {
        self.inside_of(&self.inside_voxels(solid))
    }

    /// [`Block::inside`] from the cell's voxel mask.
    fn inside_of(&self, mask: &[bool]) -> (f64, P3) {
        let lo = self.voxel_corner(self.voxel(0, 0, 0, [0; 3]));
        if self.full {
            return (self.edge.x * self.edge.y * self.edge.z, lo + self.edge * 0.5);
        }
        let n = VOXELS;
        let vox = self.edge / n as f64;
        let mut sum = P3::zeros();
        let mut count = 0usize;
        for c in 0..n {
            for b in 0..n {
                for a in 0..n {
                    if mask[a + n * (b + n * c)] {
                        sum += lo
                            + P3::new(
                                (a as f64 + 0.5) * vox.x,
                                (b as f64 + 0.5) * vox.y,
                                (c as f64 + 0.5) * vox.z,
                            );
                        count += 1;
                    }
                }
            }
        }
        let v = count as f64 * vox.x * vox.y * vox.z;
        (
            v,
            if count > 0 {
                sum / count as f64
            } else {
                lo + self.edge * 0.5
            },
        )
    }

    /// The contour rule of the cell's part inside the body: points with `n dA`.
    ///
    /// Faces between voxels of the cell cancel and are left out; a voxel
    /// face on the body's (voxelised) surface is kept. A side of the cell is
    /// integrated as one face when its voxel layers on both sides (this
    /// cell's and the neighbour's) are all inside, else voxel by voxel: the
    /// neighbour decides the same way, so shared sides cancel exactly.
    pub fn contour(&self, solid: &Solid) -> Vec<(P3, P3)> {
        let n = VOXELS;
        let mask = if self.full {
            vec![true; n * n * n]
        } else {
            self.inside_voxels(solid)
        };
        let at = |a: usize, b: usize, c: usize| mask[a + n * (b + n * c)];
        let mut out = Vec::new();
        // Inner voxel faces on the surface.
        for c in 0..n {
            for b in 0..n {
                for a in 0..n {
                    if !at(a, b, c) {
                        continue;
                    }
                    let lo = self.voxel_corner(self.voxel(a, b, c, [0; 3]));
                    let hi = self.voxel_corner(self.voxel(a, b, c, [1; 3]));
                    let v = [a, b, c];
                    for k in 0..3 {
                        for side in [-1i64, 1] {
                            let o = v[k] as i64 + side;
                            if o < 0 || o >= n as i64 {
                                continue; // on the cell's side: below
                            }
                            let mut w = v;
                            w[k] = o as usize;
                            if !at(w[0], w[1], w[2]) {
                                let x = if side < 0 { lo[k] } else { hi[k] };
                                push_face(k, x, side as f64, &lo, &hi, &MIDPOINT, &mut out);
                            }
                        }
                    }
                }
            }
        }
        // The cell's six sides.
        for k in 0..3 {
            let (i, j) = ((k + 1) % 3, (k + 2) % 3);
            for side in [-1i64, 1] {
                let layer = if side < 0 { 0 } else { n - 1 };
                let voxel_of = |p: usize, q: usize| {
                    let mut v = [0usize; 3];
                    v[k] = layer;
                    v[i] = p;
                    v[j] = q;
                    v
                };
                let mut whole = true;
                for p in 0..n {
                    for q in 0..n {
                        let v = voxel_of(p, q);
                        let mut d = [0i64; 3];
                        d[k] = side;
                        if !at(v[0], v[1], v[2]) || !self.voxel_inside(solid, self.voxel(v[0], v[1], v[2], d)) {
                            whole = false;
                        }
                    }
                }
                if whole {
                    let lo = self.voxel_corner(self.voxel(0, 0, 0, [0; 3]));
                    let hi = self.voxel_corner(self.voxel(n - 1, n - 1, n - 1, [1; 3]));
                    let x = if side < 0 { lo[k] } else { hi[k] };
                    push_face(k, x, side as f64, &lo, &hi, &GAUSS2, &mut out);
                    continue;
                }
                for p in 0..n {
                    for q in 0..n {
                        let v = voxel_of(p, q);
                        if !at(v[0], v[1], v[2]) {
                            continue;
                        }
                        let lo = self.voxel_corner(self.voxel(v[0], v[1], v[2], [0; 3]));
                        let hi = self.voxel_corner(self.voxel(v[0], v[1], v[2], [1; 3]));
                        let x = if side < 0 { lo[k] } else { hi[k] };
                        push_face(k, x, side as f64, &lo, &hi, &MIDPOINT, &mut out);
                    }
                }
            }
        }
        out
    }
}

/// The midpoint rule on `[0, 1]`, for voxel faces (the build evaluates
/// shape functions at every contour point; cut cells have many).
const MIDPOINT: [(f64, f64); 1] = [(0.5, 1.0)];

/// A face normal to axis `k` at coordinate `at`, spanning `lo..hi` in the
/// other two axes, with outward sign `side`, integrated by the tensor rule
/// `rule` (2 x 2 Gauss points on a whole cell side, the midpoint on a voxel face).
fn push_face(k: usize, at: f64, side: f64, lo: &P3, hi: &P3, rule: &[(f64, f64)], out: &mut Vec<(P3, P3)>) {
    let (i, j) = ((k + 1) % 3, (k + 2) % 3);
    let area = (hi[i] - lo[i]) * (hi[j] - lo[j]);
    let mut n = P3::zeros();
    n[k] = side;
    for &(s, ws) in rule {
        for &(t, wt) in rule {
            let mut p = P3::zeros();
            p[k] = at;
            p[i] = lo[i] + s * (hi[i] - lo[i]);
            p[j] = lo[j] + t * (hi[j] - lo[j]);
            out.push((p, n * (ws * wt * area)));
        }
    }
}

/// Particles and quadrature points of a 3D body.
pub type Cloud3 = Cloud<P3, Block>;

/// Particles on the curved surfaces of a tube, cylinder, sphere or
/// spherical shell (`lattice = "polar"`): layers a fitted step apart
/// through the thickness (the inner and outer surfaces among them), on
/// each layer points about `spacing` apart: rings of equal arc spacing in
/// every cross-section (the axial step fitted to the length) for a tube or
/// cylinder, a Fibonacci spiral of nearly even points (one per
/// `sqrt(3)/2 spacing^2` of area) on each sphere; a solid body's centre
/// line or centre a particle too.
fn polar_particles(solid: &Solid, spacing: f64) -> Vec<P3> {
    let layers = |r_in: f64, r_out: f64| -> Vec<f64> {
        let n = (((r_out - r_in) / spacing).round() as usize).max(1);
        (0..=n).map(|i| r_in + (r_out - r_in) * i as f64 / n as f64).collect()
    };
    let mut out = Vec::new();
    match solid.form() {
        Form::Box(..) => {}
        Form::Prism(center, inner_radius, outer_radius, length, axis) => {
            let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
            let rings = layers(inner_radius, outer_radius);
            let na = ((length / spacing).round() as usize).max(1);
            for a in 0..=na {
                let along = -0.5 * length + length * a as f64 / na as f64;
                for &r in &rings {
                    let n = if r == 0.0 {
                        1
                    } else {
                        ((2.0 * PI * r / spacing).round() as usize).max(6)
                    };
                    for k in 0..n {
                        let th = 2.0 * PI * k as f64 / n as f64;
                        let mut p = center;
                        p[axis] += along;
                        p[i] += r * th.cos();
                        p[j] += r * th.sin();
                        out.push(p);
                    }
                }
            }
        }
        Form::Ball(center, inner_radius, outer_radius) => {
            let golden = PI * (3.0 - 5f64.sqrt());
            for r in layers(inner_radius, outer_radius) {
                if r == 0.0 {
                    out.push(center);
                    continue;
                }
                let n = ((4.0 * PI * r * r / (0.75f64.sqrt() * spacing * spacing)).round() as usize).max(12);
                for k in 0..n {
                    let z = 1.0 - (2.0 * k as f64 + 1.0) / n as f64;
                    let rho = (1.0 - z * z).sqrt();
                    let th = golden * k as f64;
                    out.push(center + P3::new(rho * th.cos(), rho * th.sin(), z) * r);
                }
            }
        }
    }
    out
}

/// Generates particles and quadrature points of a 3D body (`polar`: see
/// `polar_particles`; the background cells as for `cubic`). `cubic`:
/// particles at the nodes of a grid of `spacing`; `face_centred_cubic`:
/// the nodes of a grid of `spacing / sqrt 2` whose index sum is even
/// (nearest neighbours `spacing` apart, sqrt 2 times as many particles).
/// Background cells are the grid's cells, each split into `division^3`.
/// Along the axes normal to flat faces (a box's, a cylinder's or tube's
/// ends) the grid is fitted to the body (its step adjusted so that the faces
/// lie on grid planes); along the others it keeps `spacing` from the
/// bounding box's lower corner.
pub fn discretize_solid(
    solid: &Solid,
    spacing: f64,
    lattice: Lattice,
    rule: QuadratureRule,
    division: usize,
    jitter: f64,
    seed: u64,
) -> Cloud3 {
    let (lo, hi) = solid.bbox();
    let ext = hi - lo;
    let fcc = lattice == Lattice::FaceCentredCubic;
    let grid = if fcc { spacing / 2f64.sqrt() } else { spacing };
    // Flat faces lie on grid planes: a box's six, a cylinder's or tube's two ends.
    let fitted = |k: usize| match *solid {
        Solid::Box { .. } => true,
        Solid::Cylinder { axis, .. } | Solid::Tube { axis, .. } => k == axis,
        Solid::Sphere { .. } | Solid::SphericalShell { .. } => false,
    };
    let n: [usize; 3] = std::array::from_fn(|k| {
        let m = ext[k] / grid;
        let m = if fitted(k) { m.round() } else { m.ceil() } as usize;
        // An even count keeps the face-centred lattice symmetric on a box.
        if fcc && m % 2 == 1 {
            m + 1
        } else {
            m.max(2)
        }
    });
    let step = P3::from_fn(|k, _| if fitted(k) { ext[k] / n[k] as f64 } else { grid });
    let tol = 1e-9 * spacing;
    let mut particles = Vec::new();
    if lattice == Lattice::Polar {
        particles = polar_particles(solid, spacing);
    } else {
        for c in 0..=n[2] {
            for b in 0..=n[1] {
                for a in 0..=n[0] {
                    if fcc && (a + b + c) % 2 == 1 {
                        continue;
                    }
                    let p = lo + P3::new(a as f64 * step.x, b as f64 * step.y, c as f64 * step.z);
                    if solid.contains(&p, tol) {
                        particles.push(p);
                    }
                }
            }
        }
    }
    if jitter > 0.0 {
        for (k, p) in particles.iter_mut().enumerate() {
            let d = P3::from_fn(|c, _| (uniform(seed, STREAM_JITTER, k as u64, c as u64) - 0.5) * jitter * grid);
            let q = *p + d;
            if solid.contains(&q, -tol) {
                *p = q;
            }
        }
    }
    let cell_edge = step / division as f64;
    let mut points = Vec::new();
    let mut weights = Vec::new();
    let mut cells = Vec::new();
    let m = [n[0] * division, n[1] * division, n[2] * division];
    for c in 0..m[2] {
        for b in 0..m[1] {
            for a in 0..m[0] {
                let mut block = Block {
                    origin: lo,
                    edge: cell_edge,
                    index: [a, b, c],
                    full: false,
                };
                let corner = |d: [usize; 3]| {
                    lo + P3::new(
                        (a + d[0]) as f64 * cell_edge.x,
                        (b + d[1]) as f64 * cell_edge.y,
                        (c + d[2]) as f64 * cell_edge.z,
                    )
                };
                // Convex pieces aside, a cell is full when its corners and
                // voxel centres are all inside: the shapes here have no
                // feature smaller than a cell that could slip between them.
                let corners_in = (0..8).all(|i| solid.contains(&corner([i & 1, (i >> 1) & 1, (i >> 2) & 1]), tol));
                let mask = block.inside_voxels(solid);
                block.full = corners_in && mask.iter().all(|&v| v);
                let (v, centroid) = block.inside_of(&mask);
                if v <= 0.0 {
                    continue;
                }
                match rule {
                    QuadratureRule::CellCentre | QuadratureRule::CentrePoint => {
                        points.push(centroid);
                        weights.push(v);
                        if rule == QuadratureRule::CellCentre {
                            cells.push(block);
                        }
                    }
                    QuadratureRule::Gauss2 | QuadratureRule::Gauss3 => {
                        let g = rule.gauss();
                        let cl = corner([0, 0, 0]);
                        let start = points.len();
                        for &(x, wx) in g {
                            for &(y, wy) in g {
                                for &(z, wz) in g {
                                    let p = cl
                                        + P3::new(
                                            0.5 * (x + 1.0) * cell_edge.x,
                                            0.5 * (y + 1.0) * cell_edge.y,
                                            0.5 * (z + 1.0) * cell_edge.z,
                                        );
                                    if block.full || solid.contains(&p, 0.0) {
                                        points.push(p);
                                        weights.push(wx * wy * wz / 8.0 * cell_edge.x * cell_edge.y * cell_edge.z);
                                    }
                                }
                            }
                        }
                        if !block.full {
                            if points.len() == start {
                                points.push(centroid);
                                weights.push(v);
                            } else {
                                let s: f64 = weights[start..].iter().sum();
                                for w in &mut weights[start..] {
                                    *w *= v / s;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    Cloud3 {
        particles,
        points,
        weights,
        cells,
        spacing,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shapes() -> Vec<Solid> {
        let c = P3::new(0.1, -0.2, 0.3);
        vec![
            Solid::Box {
                origin: c,
                size: P3::new(1.0, 0.5, 0.25),
            },
            Solid::Cylinder {
                center: c,
                radius: 0.3,
                length: 0.8,
                axis: 1,
            },
            Solid::Tube {
                center: c,
                inner_radius: 0.3,
                outer_radius: 0.5,
                length: 0.6,
                axis: 2,
            },
            Solid::Sphere { center: c, radius: 0.4 },
            Solid::SphericalShell {
                center: c,
                inner_radius: 0.35,
                outer_radius: 0.5,
            },
        ]
    }

    /// Largest relative volume error of the voxelised curved bodies below
    /// (measured 3.1e-3: the cylinder on the cubic lattice, 6 cells per radius).
    const VOLUME_ERROR: f64 = 5e-3;

    #[test]
    fn weights_sum_to_the_volume_and_contours_close() {
        for s in shapes() {
            for lattice in [Lattice::Cubic, Lattice::FaceCentredCubic] {
                let cloud = discretize_solid(&s, 0.05, lattice, QuadratureRule::CellCentre, 1, 0.0, 1);
                let sum: f64 = cloud.weights.iter().sum();
                let err = ((sum - s.volume()) / s.volume()).abs();
                println!("{s:?} {lattice:?}: voxelised volume {err:.2e} off");
                // Exact for the box; second order in the voxel for curved
                // surfaces (at most VOLUME_ERROR measured at this spacing).
                let bound = if matches!(s, Solid::Box { .. }) {
                    1e-12
                } else {
                    VOLUME_ERROR
                };
                assert!(err < bound, "{s:?} {lattice:?}: {sum} vs {}", s.volume());
                assert!(cloud.particles.iter().all(|p| s.contains(p, 1e-9)));
                // Every contour is closed: oint n dA = 0, and oint x (x) n dA = V I
                // for the voxelised volume.
                for cell in cloud.cells.iter().step_by(7) {
                    let c = cell.contour(&s);
                    let n: P3 = c.iter().map(|(_, n)| n).sum();
                    let (v, _) = cell.inside(&s);
                    assert!(n.norm() < 1e-12 * v.powf(2.0 / 3.0), "{cell:?}: {n}");
                    let g: nalgebra::Matrix3<f64> = c.iter().map(|(x, n)| x * n.transpose()).sum();
                    assert!((g - nalgebra::Matrix3::identity() * v).norm() < 1e-9 * v, "{cell:?}");
                }
            }
        }
    }

    #[test]
    fn the_polar_lattice_puts_particles_on_the_curved_surfaces_about_a_spacing_apart() {
        let h = 0.05;
        for s in shapes().into_iter().filter(|s| !matches!(s, Solid::Box { .. })) {
            let cloud = discretize_solid(&s, h, Lattice::Polar, QuadratureRule::CellCentre, 1, 0.0, 1);
            let p = &cloud.particles;
            assert!(p.iter().all(|x| s.contains(x, 1e-9)), "{s:?}: a particle outside");
            // The distance from the centre (line) of each particle.
            let (center, axis) = match s {
                Solid::Tube { center, axis, .. } | Solid::Cylinder { center, axis, .. } => (center, Some(axis)),
                Solid::Sphere { center, .. } | Solid::SphericalShell { center, .. } => (center, None),
                Solid::Box { .. } => unreachable!(),
            };
            let radius = |x: &P3| {
                let mut d = x - center;
                if let Some(a) = axis {
                    d[a] = 0.0;
                }
                d.norm()
            };
            let (r_in, r_out) = match s {
                Solid::Tube {
                    inner_radius,
                    outer_radius,
                    ..
                }
                | Solid::SphericalShell {
                    inner_radius,
                    outer_radius,
                    ..
                } => (inner_radius, outer_radius),
                Solid::Cylinder { radius, .. } | Solid::Sphere { radius, .. } => (0.0, radius),
                Solid::Box { .. } => unreachable!(),
            };
            let on = |r: f64| p.iter().filter(|x| (radius(x) - r).abs() < 1e-12).count();
            assert!(
                on(r_out) > 12 && on(r_in) >= 1,
                "{s:?}: {} on the outer, {} on the inner surface",
                on(r_out),
                on(r_in)
            );
            // Nearest neighbours about a spacing apart, none much closer.
            let nearest: Vec<f64> = p
                .iter()
                .enumerate()
                .map(|(i, x)| {
                    p.iter()
                        .enumerate()
                        .filter(|(j, _)| *j != i)
                        .map(|(_, y)| (x - y).norm())
                        .fold(f64::INFINITY, f64::min)
                })
                .collect();
            let lo = nearest.iter().copied().fold(f64::INFINITY, f64::min);
            let mean = nearest.iter().sum::<f64>() / nearest.len() as f64;
            println!(
                "{s:?}: {} particles, nearest neighbour {lo:.4} to mean {mean:.4}",
                p.len()
            );
            assert!(
                lo > 0.5 * h && (0.8 * h..1.2 * h).contains(&mean),
                "{s:?}: nearest {lo}, mean {mean}"
            );
        }
    }

    #[test]
    fn the_face_centred_lattice_is_denser_and_its_neighbours_a_spacing_apart() {
        let s = Solid::Box {
            origin: P3::zeros(),
            size: P3::repeat(1.0),
        };
        let cubic = discretize_solid(&s, 0.1, Lattice::Cubic, QuadratureRule::CellCentre, 1, 0.0, 1);
        let fcc = discretize_solid(
            &s,
            0.1,
            Lattice::FaceCentredCubic,
            QuadratureRule::CellCentre,
            1,
            0.0,
            1,
        );
        assert_eq!(cubic.particles.len(), 11 * 11 * 11);
        let ratio = fcc.particles.len() as f64 / cubic.particles.len() as f64;
        assert!((ratio - 2f64.sqrt()).abs() < 0.15, "{ratio}");
        let p = fcc.particles[fcc.particles.len() / 2];
        let nearest = fcc
            .particles
            .iter()
            .filter(|q| **q != p)
            .map(|q| (q - p).norm())
            .fold(f64::INFINITY, f64::min);
        assert!((nearest - 0.1).abs() < 0.01, "{nearest}");
    }

    #[test]
    fn the_surface_quadrature_integrates_each_face_and_closes() {
        for s in shapes() {
            let pts = s.surface(0.05);
            // oint n dA = 0 and oint x (x) n dA = V I (divergence theorem).
            let n: P3 = pts.iter().map(|p| p.normal * p.weight).sum();
            let g: nalgebra::Matrix3<f64> = pts.iter().map(|p| p.position * (p.normal * p.weight).transpose()).sum();
            let v = s.volume();
            assert!(n.norm() < 1e-12 * v.powf(2.0 / 3.0), "{s:?}: {n}");
            // Exact but for the 2-point Gauss rule on sin(phi) cos(phi)^2 of
            // spheres (measured 1.2e-6 of V on the sphere here).
            assert!(
                (g - nalgebra::Matrix3::identity() * v).norm() < 1e-5 * v,
                "{s:?}: {g} vs {v}"
            );
            for p in &pts {
                assert!(s.face_distance(p.face, &p.position).unwrap() < 1e-12, "{s:?}: {p:?}");
            }
        }
    }

    #[test]
    fn faces_are_named_per_shape() {
        let s = &shapes()[2];
        let p = P3::new(0.1 + 0.5, -0.2, 0.3);
        assert!(s.face_distance("outer", &p).unwrap() < 1e-12);
        assert!(s.face_distance("left", &p).is_none());
        assert_eq!(s.face_names(), &["inner", "outer", "ends"]);
    }
}
