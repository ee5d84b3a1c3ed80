//! The parts of a `dimension = 3` case: the solid's shape, its initial
//! velocity and its boundary conditions (`docs/case-format.md`, "3D cases").

use super::reader::{point_node, Reader, Table};
use super::tree::{self, Kind};
use super::{finite, positive, TimeFunction};
use crate::geometry::{Solid, P3};

/// `[initial_velocity]` of a 3D case.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidVelocity {
    /// At rest.
    None,
    /// The same velocity everywhere (m/s).
    Uniform([f64; 3]),
    /// Spherical: `v = strain_rate (X - center)`.
    Radial {
        /// 1/s.
        strain_rate: f64,
        /// m.
        center: [f64; 3],
    },
    /// `v = strain_rate` times the part of `X - center` normal to `axis`.
    Cylindrical {
        /// 1/s.
        strain_rate: f64,
        /// m.
        center: [f64; 3],
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
    },
    /// `v_axis = strain_rate (X_axis - center_axis)`, the other components 0.
    Linear {
        /// 1/s.
        strain_rate: f64,
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
        /// m.
        center: [f64; 3],
    },
}

impl SolidVelocity {
    /// The velocity at `x` (m/s).
    pub fn at(&self, x: &P3) -> P3 {
        match *self {
            SolidVelocity::None => P3::zeros(),
            SolidVelocity::Uniform(v) => P3::from(v),
            SolidVelocity::Radial { strain_rate, center } => (x - P3::from(center)) * strain_rate,
            SolidVelocity::Cylindrical {
                strain_rate,
                center,
                axis,
            } => {
                let mut d = x - P3::from(center);
                d[axis] = 0.0;
                d * strain_rate
            }
            SolidVelocity::Linear {
                strain_rate,
                axis,
                center,
            } => {
                let mut v = P3::zeros();
                v[axis] = strain_rate * (x[axis] - center[axis]);
                v
            }
        }
    }

    /// The strain rate of a radial, cylindrical or linear field (1/s).
    pub fn strain_rate(&self) -> Option<f64> {
        match *self {
            SolidVelocity::Radial { strain_rate, .. }
            | SolidVelocity::Cylindrical { strain_rate, .. }
            | SolidVelocity::Linear { strain_rate, .. } => Some(strain_rate),
            SolidVelocity::None | SolidVelocity::Uniform(_) => None,
        }
    }
}

/// Where a 3D boundary condition acts.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidRegion {
    /// A named face of the shape (`left` ... `front` of a box; `inner`,
    /// `outer`, `ends` of tubes, cylinders and shells).
    Face(String),
    /// An axis-aligned box `[[x0, y0, z0], [x1, y1, z1]]`.
    Box([f64; 3], [f64; 3]),
    /// A ball.
    Sphere {
        /// m.
        center: [f64; 3],
        /// m.
        radius: f64,
    },
}

impl std::fmt::Display for SolidRegion {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            SolidRegion::Face(name) => write!(f, "face {name}"),
            SolidRegion::Box(a, b) => write!(
                f,
                "box [{:e}, {:e}, {:e}] - [{:e}, {:e}, {:e}]",
                a[0], a[1], a[2], b[0], b[1], b[2]
            ),
            SolidRegion::Sphere { center, radius } => write!(
                f,
                "sphere centre [{:e}, {:e}, {:e}], radius {radius:e}",
                center[0], center[1], center[2]
            ),
        }
    }
}

/// What a 3D boundary condition prescribes.
#[derive(Debug, Clone, PartialEq)]
pub enum SolidLoad {
    /// Prescribed velocity components (m/s); `None` stays free.
    Velocity([Option<f64>; 3]),
    /// Nominal traction on the region's surface (Pa).
    Traction([f64; 3]),
    /// Pressure on the region's surface (Pa, positive pushes inward).
    Pressure(f64),
}

/// `[[boundary]]` of a 3D case.
#[derive(Debug, Clone, PartialEq)]
pub struct SolidBoundary {
    /// Where.
    pub region: SolidRegion,
    /// What.
    pub kind: SolidLoad,
    /// When.
    pub time_function: TimeFunction,
    /// Position in the case file.
    pub index: usize,
}

/// The body of a 3D case and what acts on it.
#[derive(Debug, Clone, PartialEq)]
pub struct SolidBody {
    /// The shape.
    pub shape: Solid,
    /// Velocity field at t = 0.
    pub initial_velocity: SolidVelocity,
    /// Boundary conditions.
    pub boundaries: Vec<SolidBoundary>,
}

const AXES: [&str; 3] = ["x", "y", "z"];

fn axis(r: &mut Reader, t: &mut Table<'_>, key: &str) -> Option<usize> {
    t.choice(r, key, &AXES, None)
}

/// `[geometry]` of a 3D case.
pub(super) fn read_shape(r: &mut Reader, mut t: Table<'_>) -> Option<Solid> {
    const SHAPES: [&str; 5] = ["box", "cylinder", "tube", "sphere", "spherical_shell"];
    if t.has("notches") {
        t.key_error(
            r,
            "notches",
            "`notches` is a key of 2D cases (cracks are not available in 3D yet)",
            Some("remove it, or set dimension = 2".into()),
        );
    }
    let kind = t.choice(r, "shape", &SHAPES, None);
    let center = |r: &mut Reader, t: &mut Table<'_>| t.point::<3>(r, "center", Some([0.0; 3]), "m").map(P3::from);
    let radii = |r: &mut Reader, t: &mut Table<'_>| {
        let a = t.number(r, "inner_radius", None, "m", positive);
        let b = t.number(r, "outer_radius", None, "m", positive);
        if let (Some(a), Some(b)) = (a, b) {
            if a >= b {
                t.key_error(
                    r,
                    "outer_radius",
                    format!("expected outer_radius > inner_radius = {a}, found {b}"),
                    None,
                );
                return None;
            }
        }
        Some((a?, b?))
    };
    let shape = match kind {
        Some(0) => {
            let w = t.number(r, "width", None, "along x, m", positive);
            let h = t.number(r, "height", None, "along y, m", positive);
            let d = t.number(r, "depth", None, "along z, m", positive);
            let origin = t.point::<3>(r, "origin", Some([0.0; 3]), "lower corner, m");
            Some(Solid::Box {
                origin: P3::from(origin?),
                size: P3::new(w?, h?, d?),
            })
        }
        Some(1) => {
            let radius = t.number(r, "radius", None, "m", positive);
            let length = t.number(r, "length", None, "along the axis, m", positive);
            let c = center(r, &mut t);
            let a = axis(r, &mut t, "axis");
            Some(Solid::Cylinder {
                center: c?,
                radius: radius?,
                length: length?,
                axis: a?,
            })
        }
        Some(2) => {
            let rr = radii(r, &mut t);
            let length = t.number(r, "length", None, "along the axis, m", positive);
            let c = center(r, &mut t);
            let a = axis(r, &mut t, "axis");
            let (inner_radius, outer_radius) = rr?;
            Some(Solid::Tube {
                center: c?,
                inner_radius,
                outer_radius,
                length: length?,
                axis: a?,
            })
        }
        Some(3) => {
            let radius = t.number(r, "radius", None, "m", positive);
            let c = center(r, &mut t);
            Some(Solid::Sphere {
                center: c?,
                radius: radius?,
            })
        }
        Some(4) => {
            let rr = radii(r, &mut t);
            let c = center(r, &mut t);
            let (inner_radius, outer_radius) = rr?;
            Some(Solid::SphericalShell {
                center: c?,
                inner_radius,
                outer_radius,
            })
        }
        _ => None,
    };
    t.finish(r);
    shape
}

/// `[initial_velocity]` of a 3D case.
pub(super) fn read_velocity(r: &mut Reader, mut t: Table<'_>) -> Option<SolidVelocity> {
    let kind = t.choice(r, "kind", &["none", "uniform", "radial", "cylindrical", "linear"], None);
    let center = |r: &mut Reader, t: &mut Table<'_>| t.point::<3>(r, "center", Some([0.0; 3]), "m");
    let out = match kind? {
        0 => Some(SolidVelocity::None),
        1 => t.point::<3>(r, "velocity", None, "m/s").map(SolidVelocity::Uniform),
        2 => {
            if t.has("radius") {
                t.key_error(
                    r,
                    "radius",
                    "`radius` (one radial speed for a thin ring) is a key of 2D cases",
                    None,
                );
            }
            let rate = t.number(r, "strain_rate", None, "1/s", finite);
            let c = center(r, &mut t);
            Some(SolidVelocity::Radial {
                strain_rate: rate?,
                center: c?,
            })
        }
        3 => {
            let rate = t.number(r, "strain_rate", None, "1/s", finite);
            let c = center(r, &mut t);
            let a = axis(r, &mut t, "axis");
            Some(SolidVelocity::Cylindrical {
                strain_rate: rate?,
                center: c?,
                axis: a?,
            })
        }
        _ => {
            let rate = t.number(r, "strain_rate", None, "1/s", finite);
            let a = axis(r, &mut t, "axis");
            let c = center(r, &mut t);
            Some(SolidVelocity::Linear {
                strain_rate: rate?,
                axis: a?,
                center: c?,
            })
        }
    };
    t.finish(r);
    out
}

fn read_region(r: &mut Reader, path: &str, n: &tree::Node, shape: Option<&Solid>) -> Option<SolidRegion> {
    let mut t = Table::open(r, path, n)?;
    const KINDS: [&str; 3] = ["face", "box", "sphere"];
    for (key, instead) in [("edge", "face"), ("circle", "sphere")] {
        if t.has(key) {
            t.key_error(
                r,
                key,
                format!("`{key}` is a region of 2D cases; a dimension = 3 case uses `{instead}`"),
                None,
            );
        }
    }
    let quiet = t.has("edge") || t.has("circle");
    let Some(kind) = t.exactly_one(r, path, n.span, &KINDS, quiet) else {
        t.finish(r);
        return None;
    };
    let region = match kind {
        "face" => {
            let all = [
                "left", "right", "bottom", "top", "back", "front", "inner", "outer", "ends",
            ];
            let i = t.choice(r, "face", &all, None)?;
            let name = all[i];
            if let Some(s) = shape {
                if !s.face_names().contains(&name) {
                    let span = t.get("face").map_or(n.span, |x| x.span);
                    r.error(
                        &format!("{path}.face"),
                        span,
                        format!("this shape has no face `{name}`"),
                        Some(format!("its faces: {}", s.face_names().join(", "))),
                    );
                    return None;
                }
            }
            Some(SolidRegion::Face(name.to_string()))
        }
        "box" => {
            let bp = format!("{path}.box");
            let node = t.get("box")?;
            let items = match &node.kind {
                Kind::Array(items) if items.len() == 2 => items,
                _ => {
                    r.error(&bp, node.span, "expected [[x0, y0, z0], [x1, y1, z1]]", None);
                    return None;
                }
            };
            let a = point_node::<3>(r, &bp, &items[0], "lower corner, m")?;
            let b = point_node::<3>(r, &bp, &items[1], "upper corner, m")?;
            if !(0..3).all(|k| b[k] > a[k]) {
                r.error(&bp, node.span, "expected x1 > x0, y1 > y0 and z1 > z0", None);
                return None;
            }
            Some(SolidRegion::Box(a, b))
        }
        _ => {
            let sn = t.get("sphere")?;
            let mut c = Table::open(r, &format!("{path}.sphere"), sn)?;
            let center = c.point::<3>(r, "center", None, "m");
            let radius = c.number(r, "radius", None, "m", positive);
            c.finish(r);
            Some(SolidRegion::Sphere {
                center: center?,
                radius: radius?,
            })
        }
    };
    t.finish(r);
    region
}

/// `[[boundary]]` of a 3D case: a region and one of `velocity`,
/// `traction`, `pressure`.
pub(super) fn read_boundary(
    r: &mut Reader,
    mut t: Table<'_>,
    index: usize,
    shape: Option<&Solid>,
    time_function: impl FnOnce(&mut Reader, &mut Table<'_>) -> Option<TimeFunction>,
) -> Option<SolidBoundary> {
    let path = t.key_path("");
    let path = path.trim_end_matches('.').to_string();
    let region = match t.get("region") {
        Some(n) => read_region(r, &format!("{path}.region"), n, shape),
        None => {
            r.error(
                &format!("{path}.region"),
                t.span,
                "missing key `region`: expected { face = ... } or { box = ... } or { sphere = ... }",
                None,
            );
            None
        }
    };
    let kind = match t.exactly_one(r, &path, t.span, &["velocity", "traction", "pressure"], false) {
        None => None,
        Some("velocity") => super::velocity_components::<3>(r, &mut t, &path).map(SolidLoad::Velocity),
        Some("traction") => t.point::<3>(r, "traction", None, "Pa").map(SolidLoad::Traction),
        Some(_) => t.number(r, "pressure", None, "Pa", finite).map(SolidLoad::Pressure),
    };
    let tf = time_function(r, &mut t);
    t.finish(r);
    Some(SolidBoundary {
        region: region?,
        kind: kind?,
        time_function: tf?,
        index,
    })
}
