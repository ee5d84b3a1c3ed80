//! The case description: what a run simulates, read from TOML with every
//! value checked and every problem reported with file, line and key.

pub mod diagnostic;
pub mod reader;
pub mod tree;

pub use diagnostic::{CaseErrors, Diagnostic, Source, Span};

pub use crate::crack::cohesive::{Cohesive, CohesiveLaw};
pub use crate::crack::obscuration::{Obscuration, WaveSpeed};
use crate::crack::rules::EnrichedMass;
pub use crate::crack::rules::{Criterion, Propagation};
use crate::geometry::{EdgeTag, Lattice, Notch, QuadratureRule, Shape, P2};
pub use crate::material::damage::Damage;
pub use crate::material::elastic::{Material, Plane};
use crate::stochastic::Distribution;
use reader::{finite, non_negative, point_node, positive, Reader, Table};
use tree::{Input, Kind};

/// A material property given as a number or as a distribution table
/// `{ distribution = "uniform" | "normal" | "lognormal" | "weibull", ... }`.
fn property(r: &mut Reader, t: &mut Table<'_>, key: &str, what: &str) -> Option<Distribution> {
    let path = t.key_path(key);
    let Some(node) = t.get(key) else {
        r.error(
            &path,
            t.span,
            format!("missing key `{key}`: expected a number or a distribution table ({what})"),
            None,
        );
        return None;
    };
    if !matches!(node.kind, Kind::Table(_)) {
        let x = t.opt_number(r, key, what, positive)?;
        return Some(Distribution::Constant(x));
    }
    let mut d = Table::open(r, &path, node)?;
    let kind = d.choice(r, "distribution", &["uniform", "normal", "lognormal", "weibull"], None);
    let out = match kind? {
        0 => {
            let min = d.number(r, "min", None, what, positive);
            let max = d.number(r, "max", None, what, positive);
            match (min, max) {
                (Some(a), Some(b)) if b >= a => Some(Distribution::Uniform { min: a, max: b }),
                (Some(_), Some(b)) => {
                    r.error(
                        &format!("{path}.max"),
                        d.span,
                        format!("expected max >= min, found {b}"),
                        None,
                    );
                    None
                }
                _ => None,
            }
        }
        k @ (1 | 2) => {
            let mean = d.number(r, "mean", None, what, positive);
            let std = d.number(r, "std", None, "standard deviation", non_negative);
            let min = d.number(
                r,
                "min",
                Some(if k == 1 { f64::MIN } else { 0.0 }),
                "lower truncation",
                finite,
            );
            let max = d.number(r, "max", Some(f64::MAX), "upper truncation", finite);
            let (mean, std, min, max) = (mean?, std?, min?, max?);
            if k == 1 {
                Some(Distribution::Normal { mean, std, min, max })
            } else {
                Some(Distribution::LogNormal { mean, std, min, max })
            }
        }
        _ => {
            let modulus = d.number(r, "modulus", None, "Weibull modulus m", positive);
            let scale = d.number(r, "scale", None, what, positive);
            let reference_volume = d.opt_number(r, "reference_volume", "m^2 (2D)", positive);
            Some(Distribution::Weibull {
                modulus: modulus?,
                scale: scale?,
                reference_volume,
            })
        }
    };
    d.finish(r);
    out
}

pub mod solid;

pub use solid::{SolidBody, SolidBoundary, SolidLoad, SolidRegion, SolidVelocity};

/// The built-in default case (`cpm run` without a case file).
pub const DEFAULT_CASE: &str = include_str!("default.toml");

/// A validated case.
#[derive(Debug, Clone)]
pub struct Case {
    /// Name (used for the default output directory).
    pub name: String,
    /// Spatial dimension (2 or 3).
    pub dimension: usize,
    /// Seed of every random stream.
    pub seed: u64,
    /// The body, its initial velocity and boundary conditions, per dimension.
    pub body: Body,
    /// Particles and quadrature.
    pub discretization: Discretization,
    /// Bulk material.
    pub material: Material,
    /// Time span and step.
    pub time: Time,
    /// What is written and when.
    pub output: Output,
    /// Fracture: damage, initiation, cohesive cracks, fragments (present
    /// when the case has a `[cohesive]` table).
    pub fracture: Option<Fracture>,
    /// Where the case came from (name, text, `--set` overrides), so that a
    /// checkpoint can rebuild it.
    pub source: CaseSource,
    /// Keys accepted but not used (a model switched off), as warnings.
    pub notes: Vec<String>,
}

/// The body of a case and what acts on it, per dimension.
#[derive(Debug, Clone)]
pub enum Body {
    /// `dimension = 2`.
    Plane(PlaneBody),
    /// `dimension = 3`.
    Solid(SolidBody),
}

/// The body of a 2D case and what acts on it.
#[derive(Debug, Clone)]
pub struct PlaneBody {
    /// Body shape and notches.
    pub geometry: Geometry,
    /// Velocity field at t = 0.
    pub initial_velocity: InitialVelocity,
    /// Boundary conditions.
    pub boundaries: Vec<Boundary>,
}

impl Case {
    /// The 2D body, `None` for a 3D case.
    pub fn plane(&self) -> Option<&PlaneBody> {
        match &self.body {
            Body::Plane(p) => Some(p),
            Body::Solid(_) => None,
        }
    }

    /// The 3D body, `None` for a 2D case.
    pub fn solid(&self) -> Option<&SolidBody> {
        match &self.body {
            Body::Solid(s) => Some(s),
            Body::Plane(_) => None,
        }
    }

    /// The strain rate of a radial, cylindrical or linear initial velocity (1/s).
    pub fn strain_rate(&self) -> Option<f64> {
        match &self.body {
            Body::Plane(p) => p.initial_velocity.strain_rate(),
            Body::Solid(s) => s.initial_velocity.strain_rate(),
        }
    }

    /// Area (2D, m^2) or volume (3D, m^3) of the body.
    pub fn measure(&self) -> f64 {
        match &self.body {
            Body::Plane(p) => p.geometry.shape.area(),
            Body::Solid(s) => s.shape.volume(),
        }
    }
}

/// The input a case was read from.
#[derive(Debug, Clone, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct CaseSource {
    /// File name (or `<built-in default case>`).
    pub name: String,
    /// Full text.
    pub text: String,
    /// `key.path=value` overrides, in order.
    pub sets: Vec<String>,
}

/// A line along which the strength is scaled (to place a crack).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeakLine {
    /// One end (m).
    pub from: [f64; 2],
    /// Other end (m).
    pub to: [f64; 2],
    /// Strength factor for particles within half a spacing of the line.
    pub factor: f64,
}

/// `[initiation]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Initiation {
    /// Criterion.
    pub criterion: Criterion,
    /// How cracks grow.
    pub propagation: Propagation,
    /// Lines of scaled strength.
    pub weak_lines: Vec<WeakLine>,
    /// Tip branching under the crack-tip rule, if on.
    pub branching: Option<BranchingRule>,
    /// Least length of a crack segment (m), centred on the particle that
    /// cracks; `None`: the diameter of its support.
    pub segment_length: Option<f64>,
}

/// `[initiation] branching_speed` and `branch_angles`: a tip that runs at
/// `speed` times the Rayleigh speed splits in two (Eshelby's energy
/// argument; docs/decisions.md).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BranchingRule {
    /// Tip speed at which a tip splits, over the Rayleigh speed.
    pub speed: f64,
    /// Least and largest angle of a branch to the tip's direction (degrees).
    pub angles: [f64; 2],
}

/// `[fragments]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fragments {
    /// Pieces with fewer particles count as debris.
    pub min_particles: usize,
}

/// The fracture model of a case.
#[derive(Debug, Clone, PartialEq)]
pub struct Fracture {
    /// Bulk damage.
    pub damage: Damage,
    /// Crack initiation (none: only notches are cracks).
    pub initiation: Option<Initiation>,
    /// Cohesive law.
    pub cohesive: Cohesive,
    /// Obscuration zones (none: off).
    pub obscuration: Option<Obscuration>,
    /// Fragment identification.
    pub fragments: Fragments,
}

/// `[geometry]`.
#[derive(Debug, Clone)]
pub struct Geometry {
    /// The body.
    pub shape: Shape,
    /// Initial traction-free cracks.
    pub notches: Vec<Notch>,
}

/// `[discretization]`.
#[derive(Debug, Clone)]
pub struct Discretization {
    /// Nominal particle spacing (m).
    pub spacing: f64,
    /// Support radius over spacing.
    pub dilation: f64,
    /// Particle arrangement.
    pub lattice: Lattice,
    /// Random displacement of particles, as a fraction of the spacing.
    pub jitter: f64,
    /// Quadrature rule per background cell.
    pub quadrature: QuadratureRule,
    /// Each background cell is split into `n x n` quadrature cells; `None`
    /// takes the default of [`Case::cell_division`].
    pub cell_division: Option<usize>,
    /// The mass of the enriched degrees of freedom.
    pub enriched_mass: EnrichedMass,
}

/// `[initial_velocity]`.
#[derive(Debug, Clone, PartialEq)]
pub enum InitialVelocity {
    /// At rest.
    None,
    /// The same velocity everywhere (m/s).
    Uniform([f64; 2]),
    /// `v = strain_rate (X - center)`, or with a `radius` the same radial
    /// speed `strain_rate radius` everywhere (pure hoop stretching of a thin
    /// ring, without the radial stretching of a uniform dilation).
    Radial {
        /// 1/s.
        strain_rate: f64,
        /// m.
        center: [f64; 2],
        /// Radius whose speed every particle gets (m), if any.
        radius: Option<f64>,
    },
    /// `v_axis = strain_rate (X_axis - center_axis)`, the other component 0.
    Linear {
        /// 1/s.
        strain_rate: f64,
        /// 0 for x, 1 for y.
        axis: usize,
        /// m.
        center: [f64; 2],
    },
}

impl InitialVelocity {
    /// The strain rate of a radial or linear field (1/s), `None` otherwise.
    pub fn strain_rate(&self) -> Option<f64> {
        match self {
            InitialVelocity::Radial { strain_rate, .. } | InitialVelocity::Linear { strain_rate, .. } => {
                Some(*strain_rate)
            }
            InitialVelocity::None | InitialVelocity::Uniform(_) => None,
        }
    }

    /// The velocity at `x` (m/s).
    pub fn at(&self, x: &P2) -> P2 {
        match self {
            InitialVelocity::None => P2::zeros(),
            InitialVelocity::Uniform(v) => P2::new(v[0], v[1]),
            InitialVelocity::Radial {
                strain_rate,
                center,
                radius,
            } => {
                let d = x - P2::new(center[0], center[1]);
                match radius {
                    Some(r) if d.norm() > 0.0 => d * (*strain_rate * r / d.norm()),
                    _ => d * *strain_rate,
                }
            }
            InitialVelocity::Linear {
                strain_rate,
                axis,
                center,
            } => {
                let mut v = P2::zeros();
                v[*axis] = strain_rate * (x[*axis] - center[*axis]);
                v
            }
        }
    }
}

/// Where a boundary condition acts.
#[derive(Debug, Clone, PartialEq)]
pub enum Region {
    /// A named part of the boundary.
    Edge(EdgeTag),
    /// An axis-aligned box `[[x0, y0], [x1, y1]]`.
    Box([f64; 2], [f64; 2]),
    /// A disc.
    Circle {
        /// m.
        center: [f64; 2],
        /// m.
        radius: f64,
    },
}

impl Region {
    /// Whether a box or disc holds `p` (an edge is found along the
    /// boundary, not by position: false).
    pub fn contains(&self, p: &P2) -> bool {
        match self {
            Region::Box(a, b) => p.x >= a[0] && p.x <= b[0] && p.y >= a[1] && p.y <= b[1],
            Region::Circle { center, radius } => (p - P2::new(center[0], center[1])).norm() <= *radius,
            Region::Edge(_) => false,
        }
    }
}

impl std::fmt::Display for Region {
    /// In the case file's words: `edge top`, `box [x0, y0] - [x1, y1]`,
    /// `circle centre [x, y], radius r`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Region::Edge(tag) => write!(f, "edge {tag}"),
            Region::Box(a, b) => write!(f, "box [{:e}, {:e}] - [{:e}, {:e}]", a[0], a[1], b[0], b[1]),
            Region::Circle { center, radius } => {
                write!(f, "circle centre [{:e}, {:e}], radius {radius:e}", center[0], center[1])
            }
        }
    }
}

/// What a boundary condition prescribes.
#[derive(Debug, Clone, PartialEq)]
pub enum BoundaryKind {
    /// Prescribed velocity components (m/s); `None` stays free.
    Velocity([Option<f64>; 2]),
    /// Nominal traction on the region's boundary (Pa).
    Traction([f64; 2]),
    /// Pressure on the region's boundary (Pa, positive pushes inward).
    Pressure(f64),
}

/// Time dependence of a boundary condition's magnitude.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeFunction {
    /// Always 1.
    Constant,
    /// 1 in `[start, start + duration)` (duration infinite if not given), else 0.
    Step {
        /// s.
        start: f64,
        /// s.
        duration: f64,
    },
    /// 0 before `start`, rising linearly to 1 over `duration`, then 1.
    Ramp {
        /// s.
        start: f64,
        /// s.
        duration: f64,
    },
}

impl TimeFunction {
    /// The factor at time `t`.
    pub fn at(&self, t: f64) -> f64 {
        match *self {
            TimeFunction::Constant => 1.0,
            TimeFunction::Step { start, duration } => {
                if t >= start && t < start + duration {
                    1.0
                } else {
                    0.0
                }
            }
            TimeFunction::Ramp { start, duration } => ((t - start) / duration).clamp(0.0, 1.0),
        }
    }
}

/// `[[boundary]]`.
#[derive(Debug, Clone, PartialEq)]
pub struct Boundary {
    /// Where.
    pub region: Region,
    /// What.
    pub kind: BoundaryKind,
    /// When.
    pub time_function: TimeFunction,
    /// Position in the case file, for messages about it later.
    pub index: usize,
}

/// Time step choice.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TimeStep {
    /// `dt = cfl * dt_critical`.
    Cfl(f64),
    /// A fixed step (s).
    Fixed(f64),
}

/// `[time]`.
#[derive(Debug, Clone, Copy)]
pub struct Time {
    /// End time (s).
    pub end: f64,
    /// Step choice.
    pub step: TimeStep,
    /// Whether `cfl` or `dt` was given (else the default applies).
    pub explicit_step: bool,
    /// `dt_until` (s) and the CFL factor after it: the fixed `dt` only
    /// until then, the CFL step from there (a short step while cracks
    /// nucleate, docs/case-format.md).
    pub until: Option<(f64, f64)>,
}

/// Fields that can be written to the particle snapshots.
pub const FIELDS: &[&str] = &[
    "displacement",
    "velocity",
    "stress",
    "strain",
    "strain_energy_density",
    "volume",
    "mass",
    "damage",
    "crack",
    "fragment",
    "obscured",
    "properties",
];

/// Default CFL factor with fracture: the explicit extrinsic cohesive law
/// dissipates G_f to within 5 % only at about half the elastic default
/// (docs/decisions.md, B3).
pub const DEFAULT_CFL_FRACTURE: f64 = 0.4;

/// Default CFL factor (validated by the energy benchmark, BENCHMARKS.md B2).
pub const DEFAULT_CFL: f64 = 0.8;

/// What `final_state.png` colours the particles by (`[output]
/// picture_field`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PictureField {
    /// The fragment each particle belongs to (debris grey).
    Fragment,
    /// Bulk damage (kernel average of the points').
    Damage,
    /// The largest principal Cauchy stress (kernel average), Pa.
    Stress,
    /// Speed of the particle on its own side, m/s.
    Velocity,
    /// Displacement magnitude, m.
    Displacement,
}

/// The names of [`PictureField`] in case files, in order.
pub const PICTURE_FIELDS: [&str; 5] = ["fragment", "damage", "stress", "velocity", "displacement"];

/// `[output]`.
#[derive(Debug, Clone)]
pub struct Output {
    /// What the final-state picture shows; `None` takes the default of
    /// [`Case::picture_field`].
    pub picture_field: Option<PictureField>,
    /// Simulated seconds between snapshots; 0: the final state only.
    pub interval: f64,
    /// Simulated seconds between history rows.
    pub history_interval: f64,
    /// Snapshot fields (names from [`FIELDS`]).
    pub fields: Vec<String>,
    /// Output directory; default `runs/<name>`.
    pub directory: Option<String>,
    /// Simulated seconds between checkpoints (0: none by simulated time).
    pub checkpoint_interval: f64,
    /// Wall-clock seconds between checkpoints (0: none by wall time).
    pub checkpoint_wall_interval: f64,
}

impl Case {
    /// Quadrature cells per background cell and direction: as given, else 2
    /// for a case that can crack and 1 otherwise. One point per cell with
    /// the cell-mean gradient gives 3 strain constraints per cell, while a
    /// region where every particle is enriched has 4 degrees of freedom per
    /// cell: the enriched body then has spurious zero-energy modes
    /// (docs/decisions.md). Split cells remove them.
    pub fn cell_division(&self) -> usize {
        self.discretization
            .cell_division
            .unwrap_or(if self.fracture.is_some() { 2 } else { 1 })
    }

    /// What `final_state.png` shows: as given, else the fragments of a case
    /// with fracture and the displacement of an elastic one.
    pub fn picture_field(&self) -> PictureField {
        self.output.picture_field.unwrap_or(if self.fracture.is_some() {
            PictureField::Fragment
        } else {
            PictureField::Displacement
        })
    }

    /// Reads a case from text; `file` names it in messages; `sets` are
    /// `key.path=value` overrides applied before reading.
    pub fn from_text(file: &str, text: &str, sets: &[String]) -> Result<Case, CaseErrors> {
        let mut input = Input::parse(file, text)?;
        input.apply_overrides(sets)?;
        let mut r = Reader::default();
        let case = read_case(&mut r, &input.root);
        if r.diagnostics.is_empty() {
            if let Some(mut case) = case {
                case.notes = r.notes;
                case.source = CaseSource {
                    name: file.to_string(),
                    text: text.to_string(),
                    sets: sets.to_vec(),
                };
                return Ok(case);
            }
        }
        let mut diagnostics = r.diagnostics;
        diagnostics.sort_by_key(|d| (d.span.source, d.span.start));
        Err(CaseErrors {
            sources: input.sources,
            diagnostics,
        })
    }

    /// Where the key `path` (dotted, array elements by index:
    /// `boundary.0.region`) is written: `file:line:column` of its value in
    /// the case text, or `--set` with the override that set it; the file
    /// name alone when the case does not write it (a default).
    pub fn place(&self, path: &str) -> String {
        let mut input = match Input::parse(&self.source.name, &self.source.text) {
            Ok(i) => i,
            Err(_) => return self.source.name.clone(),
        };
        if input.apply_overrides(&self.source.sets).is_err() {
            return self.source.name.clone();
        }
        let mut node = &input.root;
        for part in path.split('.') {
            let next = match &node.kind {
                tree::Kind::Table(entries) => entries.iter().find(|e| e.key == part).map(|e| &e.value),
                tree::Kind::Array(items) => part.parse::<usize>().ok().and_then(|i| items.get(i)),
                _ => None,
            };
            match next {
                Some(n) => node = n,
                None => return self.source.name.clone(),
            }
        }
        match input.sources.get(node.span.source) {
            Some(src) if node.span.source == 0 => {
                let (line, col) = diagnostic::line_col(&src.text, node.span.start);
                format!("{}:{line}:{col}", src.name)
            }
            Some(src) => format!("--set {}", src.text),
            None => self.source.name.clone(),
        }
    }

    /// The built-in default case.
    pub fn default_case(sets: &[String]) -> Result<Case, CaseErrors> {
        Case::from_text("<built-in default case>", DEFAULT_CASE, sets)
    }

    /// Support radius (m).
    pub fn support_radius(&self) -> f64 {
        self.discretization.dilation * self.discretization.spacing
    }
}

fn read_case(r: &mut Reader, root: &tree::Node) -> Option<Case> {
    let mut top = Table::open(r, "", root)?;
    let name = top.string(r, "name", None, "the case's name");
    if let Some(n) = &name {
        if n.trim().is_empty() || n.contains(['/', '\\']) {
            let span = top.get("name").map_or(top.span, |n| n.span);
            r.error("name", span, "expected a non-empty name without path separators", None);
        }
    }
    let dimension = top.unsigned(r, "dimension", Some(2), "2 or 3");
    if let Some(d) = dimension {
        if d != 2 && d != 3 {
            let span = top.get("dimension").map_or(top.span, |n| n.span);
            r.error("dimension", span, format!("expected 2 or 3, found {d}"), None);
        }
    }
    let three = dimension == Some(3);
    let seed = top.unsigned(r, "seed", Some(0), "a non-negative integer");
    let body = if three {
        let shape = top
            .required_table(r, "geometry", "the body's shape")
            .and_then(|t| solid::read_shape(r, t));
        let initial_velocity = match top.table(r, "initial_velocity") {
            Some(t) => solid::read_velocity(r, t),
            None => Some(SolidVelocity::None),
        };
        let mut boundaries = Vec::new();
        for (i, t) in top.tables(r, "boundary").into_iter().enumerate() {
            let tf = |r: &mut Reader, t: &mut Table<'_>| match t.table(r, "time_function") {
                Some(tt) => read_time_function(r, tt),
                None => Some(TimeFunction::Constant),
            };
            if let Some(b) = solid::read_boundary(r, t, i, shape.as_ref(), tf) {
                boundaries.push(b);
            }
        }
        match (shape, initial_velocity) {
            (Some(shape), Some(initial_velocity)) => Some(Body::Solid(SolidBody {
                shape,
                initial_velocity,
                boundaries,
            })),
            _ => None,
        }
    } else {
        None
    };
    let geometry = if three {
        None
    } else {
        top.required_table(r, "geometry", "the body's shape")
            .and_then(|t| read_geometry(r, t))
    };
    let discretization = top
        .required_table(r, "discretization", "particle spacing and lattice")
        .and_then(|t| {
            let solid = match &body {
                Some(Body::Solid(b)) => Some(&b.shape),
                _ => None,
            };
            read_discretization(r, t, geometry.as_ref(), solid, if three { 3 } else { 2 })
        });
    if let (Some(Body::Solid(b)), Some(d)) = (&body, &discretization) {
        let ext = b.shape.smallest_extent();
        if 2.0 * d.spacing > ext * (1.0 + 1e-9) {
            let span = top.get("discretization").map_or(top.span, |n| n.span);
            r.error(
                "discretization.spacing",
                span,
                format!("expected a spacing of at most {:.4e} m (2 spacings across the body's smallest extent {ext:.4e} m), found {}", ext / 2.0, d.spacing),
                None,
            );
        }
    }
    let material = top
        .required_table(r, "material", "density and elastic constants")
        .and_then(|t| read_material(r, t, three));
    let initial_velocity = if three {
        None
    } else {
        match top.table(r, "initial_velocity") {
            Some(t) => read_initial_velocity(r, t),
            None => Some(InitialVelocity::None),
        }
    };
    let mut boundaries = Vec::new();
    if !three {
        for (i, t) in top.tables(r, "boundary").into_iter().enumerate() {
            if let Some(b) = read_boundary(r, t, i, geometry.as_ref()) {
                boundaries.push(b);
            }
        }
    }
    let time = top
        .required_table(r, "time", "end time and time step")
        .and_then(|t| read_time(r, t));
    let output = match top.table(r, "output") {
        Some(t) => read_output(r, t, time.as_ref()),
        None => time.map(|t| Output {
            picture_field: None,
            interval: 0.0,
            history_interval: t.end / 2000.0,
            fields: FIELDS.iter().map(|s| s.to_string()).collect(),
            directory: None,
            checkpoint_interval: 0.0,
            checkpoint_wall_interval: 0.0,
        }),
    };
    if three {
        for key in ["cohesive", "damage", "initiation", "obscuration", "fragments"] {
            if top.has(key) {
                top.key_error(
                    r,
                    key,
                    format!("[{key}] is not available in 3D cases yet (fracture is 2D; issue 19 brings the 3D elastic solver)"),
                    Some("remove it, or set dimension = 2".into()),
                );
            }
        }
    }
    let fracture = if three { Some(None) } else { read_fracture(r, &mut top) };
    if let (Some(o), Some(None)) = (&output, &fracture) {
        if matches!(o.picture_field, Some(PictureField::Fragment | PictureField::Damage)) {
            let span = top.get("output").map_or(top.span, |n| n.span);
            r.error(
                "output.picture_field",
                span,
                "picture_field = \"fragment\" or \"damage\" needs fracture (a [cohesive] table)",
                Some("use \"stress\", \"velocity\" or \"displacement\"".into()),
            );
        }
    }
    top.finish(r);
    let time = time.map(|mut t| {
        let default_cfl = if matches!(fracture, Some(Some(_))) {
            DEFAULT_CFL_FRACTURE
        } else {
            DEFAULT_CFL
        };
        if !t.explicit_step {
            t.step = TimeStep::Cfl(default_cfl);
        }
        if let Some((_, cfl)) = &mut t.until {
            if cfl.is_nan() {
                *cfl = default_cfl;
            }
        }
        t
    });
    Some(Case {
        name: name?,
        dimension: dimension? as usize,
        seed: seed?,
        body: if three {
            body?
        } else {
            Body::Plane(PlaneBody {
                geometry: geometry?,
                initial_velocity: initial_velocity?,
                boundaries,
            })
        },
        discretization: discretization?,
        material: material?,
        time: time?,
        output: output?,
        fracture: fracture?,
        source: CaseSource::default(),
        notes: Vec::new(),
    })
}

/// Reads `[damage]`, `[initiation]`, `[cohesive]`, `[fragments]`; `Some(None)`
/// when the case has no fracture, `None` on errors.
fn read_fracture(r: &mut Reader, top: &mut Table<'_>) -> Option<Option<Fracture>> {
    let before = r.diagnostics.len();
    let damage = match top.table(r, "damage") {
        None => Some(Damage::None),
        Some(mut t) => {
            let d = match t.choice(r, "model", &["none", "mazars"], None) {
                Some(0) => {
                    t.unused_because(r, "[damage] model = \"none\" switches damage off");
                    Some(Damage::None)
                }
                Some(_) => {
                    let a = t.number(r, "A", None, "Mazars residual parameter, in [0, 1]", |x| {
                        if (0.0..=1.0).contains(&x) {
                            Ok(())
                        } else {
                            Err("a number in [0, 1]")
                        }
                    });
                    let b = t.number(r, "B", None, "Mazars exponent", positive);
                    let eps0 = property(r, &mut t, "eps0", "damage threshold strain");
                    // Not `?` here: that would leave the tables after this one unread.
                    match (a, b, eps0) {
                        (Some(a), Some(b), Some(e)) => Some(Damage::Mazars {
                            a,
                            b,
                            eps0: e.nominal(),
                            eps0_distribution: e,
                        }),
                        _ => None,
                    }
                }
                None => None,
            };
            t.finish(r);
            d
        }
    };
    let initiation = match top.table(r, "initiation") {
        None => Some(None),
        Some(mut t) => {
            let criterion = t
                .choice(r, "criterion", &["stability", "rankine"], None)
                .map(|i| [Criterion::Stability, Criterion::Rankine][i]);
            let propagation = t
                .choice(r, "propagation", &["neighbour", "tip"], Some(0))
                .map(|i| [Propagation::Neighbour, Propagation::Tip][i]);
            if let (Some(Criterion::Stability), Some(Propagation::Tip)) = (criterion, propagation) {
                t.key_error(
                    r,
                    "propagation",
                    "propagation = \"tip\" compares the normal stress across the ray from the tip with the strength: it needs criterion = \"rankine\"",
                    Some("use criterion = \"rankine\", or propagation = \"neighbour\"".into()),
                );
            }
            let speed = t.opt_number(r, "branching_speed", "tip speed over the Rayleigh speed", |x| {
                if x > 0.0 && x < 1.0 {
                    Ok(())
                } else {
                    Err("a fraction of the Rayleigh speed in (0, 1)")
                }
            });
            let angles = t.point::<2>(r, "branch_angles", Some([30.0, 40.0]), "degrees");
            let branching = match (speed, angles) {
                (Some(speed), Some(a)) => {
                    if !(a[0] > 0.0 && a[0] < a[1] && a[1] < 90.0) {
                        t.key_error(
                            r,
                            "branch_angles",
                            format!("expected [least, largest] angles in degrees with 0 < least < largest < 90, found [{}, {}]", a[0], a[1]),
                            None,
                        );
                    }
                    if propagation != Some(Propagation::Tip) {
                        t.key_error(
                            r,
                            "branching_speed",
                            "a tip splits under the crack-tip rule only: branching_speed needs propagation = \"tip\"",
                            Some("add propagation = \"tip\", or remove branching_speed".into()),
                        );
                    }
                    Some(BranchingRule { speed, angles: a })
                }
                _ => {
                    if t.has("branch_angles") && !t.has("branching_speed") {
                        t.key_error(
                            r,
                            "branch_angles",
                            "branch_angles has no effect without branching_speed",
                            Some(
                                "add branching_speed = ... (a fraction of the Rayleigh speed), or remove branch_angles"
                                    .into(),
                            ),
                        );
                    }
                    None
                }
            };
            let segment_length = t.opt_number(r, "segment_length", "least crack segment length (m)", |x| {
                if x > 0.0 && x.is_finite() {
                    Ok(())
                } else {
                    Err("a length > 0 (m)")
                }
            });
            if segment_length.is_some() && propagation == Some(Propagation::Tip) {
                t.key_error(
                    r,
                    "segment_length",
                    "under the crack-tip rule a segment starts at the tip it grows from and spans the support: segment_length applies to propagation = \"neighbour\" only",
                    Some("remove segment_length, or use propagation = \"neighbour\"".into()),
                );
            }
            let mut weak_lines = Vec::new();
            for mut w in t.tables(r, "weak_lines") {
                let from = w.point::<2>(r, "from", None, "m");
                let to = w.point::<2>(r, "to", None, "m");
                let factor = w.number(r, "factor", None, "strength factor in (0, 1]", |x| {
                    if x > 0.0 && x <= 1.0 {
                        Ok(())
                    } else {
                        Err("a number in (0, 1]")
                    }
                });
                w.finish(r);
                if let (Some(from), Some(to), Some(factor)) = (from, to, factor) {
                    weak_lines.push(WeakLine { from, to, factor });
                }
            }
            t.finish(r);
            criterion.zip(propagation).map(|(criterion, propagation)| {
                Some(Initiation {
                    criterion,
                    propagation,
                    weak_lines,
                    branching,
                    segment_length,
                })
            })
        }
    };
    let fragments = match top.table(r, "fragments") {
        None => Some(Fragments { min_particles: 2 }),
        Some(mut t) => {
            let m = t.unsigned(r, "min_particles", Some(2), "particles").map(|m| Fragments {
                min_particles: m.max(1) as usize,
            });
            t.finish(r);
            m
        }
    };
    let obscuration = match top.table(r, "obscuration") {
        None => Some(None),
        Some(mut t) => {
            let enabled = t.boolean(r, "enabled", true);
            if !enabled {
                t.unused_because(r, "[obscuration] enabled = false switches the zones off");
            }
            let k = if enabled {
                t.number(
                    r,
                    "speed_factor",
                    None,
                    "k, zone speed over the wave speed (Denoual-Hild: 0.38)",
                    positive,
                )
            } else {
                Some(1.0)
            };
            let path = t.key_path("wave_speed");
            let c = match t.get("wave_speed").filter(|_| enabled) {
                None => Some(WaveSpeed::Bar),
                Some(n) => match &n.kind {
                    Kind::Str(s) if s == "bar" => Some(WaveSpeed::Bar),
                    Kind::Str(s) if s == "dilatational" => Some(WaveSpeed::Dilatational),
                    Kind::Str(s) => {
                        r.error(
                            &path,
                            n.span,
                            format!("expected \"bar\" | \"dilatational\" | a speed in m/s, found \"{s}\""),
                            crate::case::reader::suggest(s, ["bar", "dilatational"].into_iter())
                                .map(|c| format!("did you mean \"{c}\"?")),
                        );
                        None
                    }
                    _ => t
                        .opt_number(r, "wave_speed", "\"bar\" | \"dilatational\" | a speed in m/s", positive)
                        .map(WaveSpeed::Value),
                },
            };
            let max_radius = if enabled {
                t.opt_number(r, "max_radius", "m", positive)
            } else {
                None
            };
            let bad_radius = enabled && t.has("max_radius") && max_radius.is_none();
            t.finish(r);
            match (k, c) {
                (Some(speed_factor), Some(wave_speed)) if !bad_radius => Some(enabled.then_some(Obscuration {
                    speed_factor,
                    wave_speed,
                    max_radius,
                })),
                _ => None,
            }
        }
    };
    let cohesive = match top.table(r, "cohesive") {
        None => {
            let needs = ["damage", "initiation", "obscuration"].into_iter().find(|k| top.has(k));
            if let Some(k) = needs {
                let span = top.get(k).map_or(top.span, |n| n.span);
                r.error(
                    k,
                    span,
                    format!("[{k}] needs a [cohesive] table (strength and fracture energy of the cracks)"),
                    None,
                );
            }
            return if r.diagnostics.len() > before { None } else { Some(None) };
        }
        Some(mut t) => {
            let law = t
                .choice(r, "law", &["linear", "exponential"], Some(0))
                .map(|i| [CohesiveLaw::Linear, CohesiveLaw::Exponential][i]);
            let strength_distribution = property(r, &mut t, "strength", "cohesive strength sigma_c, Pa");
            let strength = strength_distribution.map(|d| d.nominal());
            let fracture_energy_distribution = property(r, &mut t, "fracture_energy", "G_f, J/m^2");
            let fracture_energy = fracture_energy_distribution.map(|d| d.nominal());
            let beta = t.number(r, "beta", Some(1.0), "tangential weight", non_negative);
            let contact_penalty = t.number(r, "contact_penalty", Some(0.0), "Pa/m, 0 for a default", non_negative);
            t.finish(r);
            Some(Cohesive {
                law: law?,
                strength: strength?,
                strength_distribution: strength_distribution?,
                fracture_energy: fracture_energy?,
                fracture_energy_distribution: fracture_energy_distribution?,
                beta: beta?,
                contact_penalty: contact_penalty?,
            })
        }
    };
    if let (Some(Damage::None), Some(Some(init))) = (&damage, &initiation) {
        if init.criterion == Criterion::Stability {
            let span = top.get("initiation").map_or(top.span, |n| n.span);
            r.error(
                "initiation.criterion",
                span,
                "criterion = \"stability\" needs a softening bulk: add [damage] with model = \"mazars\"",
                Some("or use criterion = \"rankine\"".into()),
            );
            return None;
        }
    }
    if let (Some(Some(_)), Some(None)) = (&obscuration, &initiation) {
        let span = top.get("obscuration").map_or(top.span, |n| n.span);
        r.error(
            "obscuration",
            span,
            "[obscuration] blocks crack nucleations, but the case has no [initiation]: nothing nucleates",
            Some("add [initiation] with a criterion, or remove [obscuration]".into()),
        );
        return None;
    }
    Some(Some(Fracture {
        damage: damage?,
        initiation: initiation?,
        cohesive: cohesive?,
        obscuration: obscuration?,
        fragments: fragments?,
    }))
}

fn p2(a: [f64; 2]) -> P2 {
    P2::new(a[0], a[1])
}

fn read_polygon(r: &mut Reader, path: &str, n: &tree::Node, what: &str) -> Option<Vec<P2>> {
    let Kind::Array(items) = &n.kind else {
        r.error(
            path,
            n.span,
            format!(
                "expected an array of [x, y] points ({what}), found {}",
                n.kind.type_name()
            ),
            None,
        );
        return None;
    };
    let mut pts = Vec::new();
    let mut ok = true;
    for (i, x) in items.iter().enumerate() {
        match point_node::<2>(r, &format!("{path}.{i}"), x, "a vertex") {
            Some(p) => pts.push(p2(p)),
            None => ok = false,
        }
    }
    if !ok {
        return None;
    }
    if pts.len() < 3 {
        r.error(
            path,
            n.span,
            format!("expected at least 3 vertices ({what}), found {}", pts.len()),
            None,
        );
        return None;
    }
    if crate::geometry::shape::self_intersects(&pts) {
        r.error(
            path,
            n.span,
            format!("the polygon ({what}) intersects itself"),
            Some("list the vertices in order around the boundary".into()),
        );
        return None;
    }
    if shape_area_is_zero(&pts) {
        r.error(path, n.span, format!("the polygon ({what}) has zero area"), None);
        return None;
    }
    Some(pts)
}

fn shape_area_is_zero(pts: &[P2]) -> bool {
    let a = crate::geometry::shape::signed_area(pts).abs();
    let (mut lo, mut hi) = (P2::repeat(f64::INFINITY), P2::repeat(f64::NEG_INFINITY));
    for p in pts {
        lo = lo.inf(p);
        hi = hi.sup(p);
    }
    let d = hi - lo;
    a <= 1e-12 * d.norm_squared()
}

fn read_geometry(r: &mut Reader, mut t: Table<'_>) -> Option<Geometry> {
    let shape_kind = t.choice(r, "shape", &["rectangle", "annulus", "disc", "polygon"], None);
    let shape = match shape_kind {
        Some(0) => {
            let width = t.number(r, "width", None, "m", positive);
            let height = t.number(r, "height", None, "m", positive);
            let origin = t.point::<2>(r, "origin", Some([0.0, 0.0]), "lower-left corner, m");
            Some(Shape::Rectangle {
                origin: p2(origin?),
                width: width?,
                height: height?,
            })
        }
        Some(1) => {
            let inner = t.number(r, "inner_radius", None, "m", positive);
            let outer = t.number(r, "outer_radius", None, "m", positive);
            let center = t.point::<2>(r, "center", Some([0.0, 0.0]), "m");
            if let (Some(a), Some(b)) = (inner, outer) {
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
            Some(Shape::Annulus {
                center: p2(center?),
                inner_radius: inner?,
                outer_radius: outer?,
            })
        }
        Some(2) => {
            let radius = t.number(r, "radius", None, "m", positive);
            let center = t.point::<2>(r, "center", Some([0.0, 0.0]), "m");
            Some(Shape::Disc {
                center: p2(center?),
                radius: radius?,
            })
        }
        Some(3) => {
            let path = t.key_path("vertices");
            let vertices = match t.get("vertices") {
                Some(n) => read_polygon(r, &path, n, "outer boundary"),
                None => {
                    r.error(
                        &path,
                        t.span,
                        "missing key `vertices` in [geometry]: expected an array of [x, y] points",
                        None,
                    );
                    None
                }
            };
            let mut holes = Vec::new();
            let mut holes_ok = true;
            if let Some(n) = t.get("holes") {
                let hp = t.key_path("holes");
                match &n.kind {
                    Kind::Array(items) => {
                        for (i, h) in items.iter().enumerate() {
                            match read_polygon(r, &format!("{hp}.{i}"), h, "a hole") {
                                Some(pts) => {
                                    if let Some(outer) = &vertices {
                                        if !pts.iter().all(|p| crate::geometry::shape::polygon_contains(outer, p)) {
                                            r.error(
                                                &format!("{hp}.{i}"),
                                                h.span,
                                                "the hole is not inside the outer boundary",
                                                None,
                                            );
                                            holes_ok = false;
                                        }
                                    }
                                    holes.push(pts)
                                }
                                None => holes_ok = false,
                            }
                        }
                    }
                    other => {
                        r.error(
                            &hp,
                            n.span,
                            format!("expected an array of polygons, found {}", other.type_name()),
                            None,
                        );
                        holes_ok = false;
                    }
                }
            }
            if !holes_ok {
                return None;
            }
            vertices.map(|v| Shape::Polygon { vertices: v, holes })
        }
        _ => None,
    };
    let mut notches = Vec::new();
    for (i, mut nt) in t.tables(r, "notches").into_iter().enumerate() {
        let from = nt.point::<2>(r, "from", None, "notch end, m");
        let to = nt.point::<2>(r, "to", None, "notch end, m");
        let span = nt.span;
        nt.finish(r);
        let (Some(from), Some(to)) = (from, to) else { continue };
        let (a, b) = (p2(from), p2(to));
        let path = format!("geometry.notches.{i}");
        if (b - a).norm() == 0.0 {
            r.error(&path, span, "the notch has zero length (from == to)", None);
            continue;
        }
        if let Some(s) = &shape {
            let inside = (0..=16).any(|k| s.contains(&(a + (b - a) * (k as f64 / 16.0)), 0.0));
            if !inside {
                r.error(
                    &path,
                    span,
                    format!(
                        "the notch from [{:e}, {:e}] to [{:e}, {:e}] lies entirely outside the body",
                        from[0], from[1], to[0], to[1]
                    ),
                    None,
                );
            }
        }
        notches.push(Notch { from: a, to: b });
    }
    t.finish(r);
    Some(Geometry { shape: shape?, notches })
}

fn read_discretization(
    r: &mut Reader,
    mut t: Table<'_>,
    geometry: Option<&Geometry>,
    solid: Option<&crate::geometry::Solid>,
    dimension: usize,
) -> Option<Discretization> {
    let curved = solid.is_some_and(|s| !matches!(s, crate::geometry::Solid::Box { .. }));
    let spacing = t.number(r, "spacing", None, "particle spacing, m", positive);
    let dilation = t.number(r, "dilation", Some(2.0), "support radius / spacing", |x| {
        if (1.2..=6.0).contains(&x) {
            Ok(())
        } else {
            Err("a number in [1.2, 6] (a linear MLS basis needs a support of more than one spacing)")
        }
    });
    let lattice = if dimension == 3 {
        // Curved bodies default to the face-centred lattice (the cubic one
        // needs a dilation of 2.5 there, below).
        t.choice(
            r,
            "lattice",
            &["cubic", "face_centred_cubic", "polar"],
            Some(usize::from(curved)),
        )
        .map(|i| [Lattice::Cubic, Lattice::FaceCentredCubic, Lattice::Polar][i])
    } else {
        t.choice(r, "lattice", &["square", "hexagonal", "polar"], Some(0))
            .map(|i| [Lattice::Square, Lattice::Hexagonal, Lattice::Polar][i])
    };
    let jitter = t.number(r, "jitter", Some(0.0), "fraction of the spacing", |x| {
        if (0.0..0.5).contains(&x) {
            Ok(())
        } else {
            Err("a number in [0, 0.5)")
        }
    });
    let quadrature = t
        .choice(
            r,
            "quadrature",
            &["cell_centre", "centre_point", "gauss2", "gauss3"],
            Some(0),
        )
        .map(|i| {
            [
                QuadratureRule::CellCentre,
                QuadratureRule::CentrePoint,
                QuadratureRule::Gauss2,
                QuadratureRule::Gauss3,
            ][i]
        });
    let cell_division = if !t.has("cell_division") {
        Some(None)
    } else {
        t.unsigned(
            r,
            "cell_division",
            None,
            "quadrature cells per background cell and direction",
        )
        .and_then(|n| {
            if (1..=4).contains(&n) {
                Some(Some(n as usize))
            } else {
                t.key_error(
                    r,
                    "cell_division",
                    format!("expected an integer in [1, 4], found {n}"),
                    None,
                );
                None
            }
        })
    };
    if let (Some(s), Some(g)) = (spacing, geometry) {
        let ext = g.shape.smallest_extent();
        let need = if matches!(g.shape, Shape::Annulus { .. }) {
            1.0
        } else {
            2.0
        };
        if s * need > ext * (1.0 + 1e-9) {
            t.key_error(
                r,
                "spacing",
                format!("expected a spacing of at most {:.4e} m ({need} spacing(s) across the body's smallest extent {ext:.4e} m), found {s}", ext / need),
                None,
            );
        }
    }
    // Rings too thin for their lattice: the MLS moment matrix of points
    // whose neighbours lie on one row is singular (measured on the default
    // ring: hexagonal fails at 1.6 spacings across and builds at 1.8).
    if let (Some(s), Some(g), Some(lat)) = (spacing, geometry, lattice) {
        if let Shape::Annulus {
            inner_radius,
            outer_radius,
            ..
        } = g.shape
        {
            let across = (outer_radius - inner_radius) / s;
            if lat == Lattice::Hexagonal && across < 1.8 {
                t.key_error(
                    r,
                    "spacing",
                    format!(
                        "the ring is {across:.2} spacings thick: on the hexagonal lattice a ring needs at least 1.8 (two rows of particles) for its shape functions, found spacing = {s}"
                    ),
                    Some(format!(
                        "set spacing <= {:.4e} m, or lattice = \"polar\"",
                        (outer_radius - inner_radius) / 1.8
                    )),
                );
            }
        }
    }
    // Measured at dilation 2 on the cubic lattice: spheres, cylinders, tubes
    // (3 to 10 spacings thick) and shells fail to build (a singular moment
    // matrix where the surface is tangent to a grid plane and too few
    // particles lie off it); all build at 2.5.
    if let (true, Some(Lattice::Cubic), Some(d)) = (curved, lattice, dilation) {
        if d < 2.5 {
            t.key_error(
                r,
                "lattice",
                format!("the cubic lattice at dilation {d} cannot discretise a curved body: where its surface is tangent to a grid plane too few particles lie off that plane for the shape functions (measured at dilation 2 on spheres, cylinders, tubes and shells; all build from 2.5)"),
                Some("use lattice = \"face_centred_cubic\" (the default for curved bodies), or dilation = 2.5".into()),
            );
        }
    }
    if dimension == 3 && lattice == Some(Lattice::Polar) && solid.is_some() && !curved {
        t.key_error(
            r,
            "lattice",
            "the polar lattice needs a curved body: shape = \"tube\", \"cylinder\", \"sphere\" or \"spherical_shell\"",
            Some("use \"cubic\" or \"face_centred_cubic\" for a box".into()),
        );
    }
    if let (Some(Lattice::Polar), Some(g)) = (lattice, geometry) {
        if !matches!(g.shape, Shape::Annulus { .. } | Shape::Disc { .. }) {
            t.key_error(
                r,
                "lattice",
                "the polar lattice needs shape = \"annulus\" or \"disc\"",
                Some("use \"square\" or \"hexagonal\"".into()),
            );
        }
    }
    let enriched_mass = t
        .choice(r, "enriched_mass", &["lumped", "block"], Some(0))
        .map(|i| [EnrichedMass::Lumped, EnrichedMass::Block][i]);
    t.finish(r);
    Some(Discretization {
        spacing: spacing?,
        dilation: dilation?,
        lattice: lattice?,
        jitter: jitter?,
        quadrature: quadrature?,
        cell_division: cell_division?,
        enriched_mass: enriched_mass?,
    })
}

fn read_material(r: &mut Reader, mut t: Table<'_>, three: bool) -> Option<Material> {
    let density = t.number(r, "density", None, "kg/m^3", positive);
    let e = property(r, &mut t, "youngs_modulus", "Pa");
    let nu = t.number(r, "poisson_ratio", None, "0 <= nu < 0.5", |x| {
        if (0.0..0.5).contains(&x) {
            Ok(())
        } else {
            Err("a number in [0, 0.5)")
        }
    });
    let plane = if three {
        if t.has("plane") {
            t.key_error(
                r,
                "plane",
                "`plane` (plane strain or plane stress) is a key of 2D cases: a dimension = 3 body has neither",
                Some("remove it".into()),
            );
        }
        Some(Plane::Strain)
    } else {
        t.choice(r, "plane", &["strain", "stress"], Some(0))
            .map(|i| [Plane::Strain, Plane::Stress][i])
    };
    t.finish(r);
    Some(Material {
        density: density?,
        youngs_modulus: e?.nominal(),
        youngs_modulus_distribution: e?,
        poisson_ratio: nu?,
        plane: plane?,
    })
}

fn read_initial_velocity(r: &mut Reader, mut t: Table<'_>) -> Option<InitialVelocity> {
    let kind = t.choice(r, "kind", &["none", "uniform", "radial", "linear"], None);
    let out = match kind? {
        0 => Some(InitialVelocity::None),
        1 => t.point::<2>(r, "velocity", None, "m/s").map(InitialVelocity::Uniform),
        2 => {
            let rate = t.number(r, "strain_rate", None, "1/s", finite);
            let center = t.point::<2>(r, "center", Some([0.0, 0.0]), "m");
            let radius = t.opt_number(
                r,
                "radius",
                "m: every particle gets the radial speed strain_rate x radius",
                positive,
            );
            let bad = t.has("radius") && radius.is_none();
            match (rate, center, bad) {
                (Some(strain_rate), Some(center), false) => Some(InitialVelocity::Radial {
                    strain_rate,
                    center,
                    radius,
                }),
                _ => None,
            }
        }
        _ => {
            let rate = t.number(r, "strain_rate", None, "1/s", finite);
            let axis = t.choice(r, "axis", &["x", "y"], None);
            let center = t.point::<2>(r, "center", Some([0.0, 0.0]), "m");
            Some(InitialVelocity::Linear {
                strain_rate: rate?,
                axis: axis?,
                center: center?,
            })
        }
    };
    t.finish(r);
    out
}

fn read_region(r: &mut Reader, path: &str, n: &tree::Node, geometry: Option<&Geometry>) -> Option<Region> {
    let mut t = Table::open(r, path, n)?;
    let Some(kind) = t.exactly_one(r, path, n.span, &["edge", "box", "circle"], false) else {
        t.finish(r);
        return None;
    };
    let region = match kind {
        "edge" => {
            let idx = t.choice(r, "edge", &["left", "right", "top", "bottom", "inner", "outer"], None);
            let tag = idx.and_then(|i| EdgeTag::from_name(["left", "right", "top", "bottom", "inner", "outer"][i]));
            if let (Some(tag), Some(g)) = (tag, geometry) {
                let ok = match &g.shape {
                    Shape::Rectangle { .. } => {
                        matches!(tag, EdgeTag::Left | EdgeTag::Right | EdgeTag::Top | EdgeTag::Bottom)
                    }
                    Shape::Annulus { .. } => matches!(tag, EdgeTag::Inner | EdgeTag::Outer),
                    Shape::Disc { .. } => tag == EdgeTag::Outer,
                    Shape::Polygon { holes, .. } => {
                        tag == EdgeTag::Outer || (tag == EdgeTag::Inner && !holes.is_empty())
                    }
                };
                if !ok {
                    let span = t.get("edge").map_or(n.span, |x| x.span);
                    r.error(&format!("{path}.edge"), span, format!("this shape has no edge `{tag}`"), Some("rectangles have left/right/top/bottom; annuli inner/outer; discs outer; polygons outer (and inner with holes); use `box` or `circle` for other parts".into()));
                    return None;
                }
            }
            tag.map(Region::Edge)
        }
        "box" => {
            let bp = format!("{path}.box");
            let node = t.get("box")?;
            let Kind::Array(items) = &node.kind else {
                r.error(&bp, node.span, "expected [[x0, y0], [x1, y1]]", None);
                return None;
            };
            if items.len() != 2 {
                r.error(&bp, node.span, "expected [[x0, y0], [x1, y1]]", None);
                return None;
            }
            let a = point_node::<2>(r, &bp, &items[0], "lower corner, m")?;
            let b = point_node::<2>(r, &bp, &items[1], "upper corner, m")?;
            if !(b[0] > a[0] && b[1] > a[1]) {
                r.error(&bp, node.span, "expected x1 > x0 and y1 > y0", None);
                return None;
            }
            Some(Region::Box(a, b))
        }
        _ => {
            let cn = t.get("circle")?;
            let mut c = Table::open(r, &format!("{path}.circle"), cn)?;
            let center = c.point::<2>(r, "center", None, "m");
            let radius = c.number(r, "radius", None, "m", positive);
            c.finish(r);
            Some(Region::Circle {
                center: center?,
                radius: radius?,
            })
        }
    };
    t.finish(r);
    region
}

fn read_time_function(r: &mut Reader, mut t: Table<'_>) -> Option<TimeFunction> {
    let kind = t.choice(r, "kind", &["constant", "step", "ramp"], None);
    let out = match kind? {
        0 => Some(TimeFunction::Constant),
        1 => {
            let start = t.number(r, "start", Some(0.0), "s", non_negative);
            let duration = t.number(r, "duration", Some(f64::INFINITY), "s", positive);
            Some(TimeFunction::Step {
                start: start?,
                duration: duration?,
            })
        }
        _ => {
            let start = t.number(r, "start", Some(0.0), "s", non_negative);
            let duration = t.number(r, "duration", None, "s", positive);
            Some(TimeFunction::Ramp {
                start: start?,
                duration: duration?,
            })
        }
    };
    t.finish(r);
    out
}

/// The `velocity = { x = ..., y = ... (, z = ...) }` table of a boundary at
/// `path`: the components of a `D`-dimensional case, at least one given (a
/// `z` in 2D is named as a 3D key).
pub(super) fn velocity_components<const D: usize>(
    r: &mut Reader,
    t: &mut Table<'_>,
    path: &str,
) -> Option<[Option<f64>; D]> {
    const AXES: [&str; 3] = ["x", "y", "z"];
    let vp = format!("{path}.velocity");
    let mut v = t.get("velocity").and_then(|n| Table::open(r, &vp, n))?;
    let c: [Option<f64>; D] = std::array::from_fn(|k| v.opt_number(r, AXES[k], "m/s", finite));
    if D == 2 && v.has("z") {
        v.key_error(
            r,
            "z",
            "`z` is a velocity component of 3D cases (dimension = 3); a 2D case has `x` and `y`",
            None,
        );
    }
    let any = AXES[..D].iter().any(|a| v.has(a));
    let span = v.span;
    v.finish(r);
    if !any {
        let names: Vec<String> = AXES[..D].iter().map(|a| format!("`{a}`")).collect();
        r.error(
            &vp,
            span,
            format!("expected at least one of {}", names.join(", ")),
            None,
        );
        return None;
    }
    Some(c)
}

fn read_boundary(r: &mut Reader, mut t: Table<'_>, index: usize, geometry: Option<&Geometry>) -> Option<Boundary> {
    let path = t.key_path("");
    let path = path.trim_end_matches('.').to_string();
    let region = match t.get("region") {
        Some(n) => read_region(r, &format!("{path}.region"), n, geometry),
        None => {
            r.error(
                &format!("{path}.region"),
                t.span,
                "missing key `region`: expected { edge = ... } or { box = ... } or { circle = ... }",
                None,
            );
            None
        }
    };
    let kind = match t.exactly_one(r, &path, t.span, &["velocity", "traction", "pressure"], false) {
        None => None,
        Some("velocity") => velocity_components::<2>(r, &mut t, &path).map(BoundaryKind::Velocity),
        Some("traction") => t.point::<2>(r, "traction", None, "Pa").map(BoundaryKind::Traction),
        Some(_) => t.number(r, "pressure", None, "Pa", finite).map(BoundaryKind::Pressure),
    };
    let tf = match t.table(r, "time_function") {
        Some(tt) => read_time_function(r, tt),
        None => Some(TimeFunction::Constant),
    };
    t.finish(r);
    Some(Boundary {
        region: region?,
        kind: kind?,
        time_function: tf?,
        index,
    })
}

fn read_time(r: &mut Reader, mut t: Table<'_>) -> Option<Time> {
    let end = t.number(r, "end", None, "end time, s", positive);
    let cfl_check = |x: f64| {
        if x > 0.0 && x <= 1.0 {
            Ok(())
        } else {
            Err("a number in (0, 1]")
        }
    };
    let phased = t.has("dt_until");
    let step = match (t.has("cfl"), t.has("dt")) {
        (_, false) if phased => {
            t.key_error(
                r,
                "dt_until",
                "`dt_until` ends the fixed step `dt`, which is not given",
                Some("add `dt = ...` (s), the step until `dt_until`".into()),
            );
            None
        }
        (true, true) if !phased => {
            t.get("cfl");
            t.key_error(
                r,
                "dt",
                "give `cfl` or `dt`, not both",
                Some("or add `dt_until`: `dt` until then, `cfl` after".into()),
            );
            None
        }
        (_, true) => t.number(r, "dt", None, "s", positive).map(TimeStep::Fixed),
        _ => t
            .number(r, "cfl", Some(DEFAULT_CFL), "fraction of the critical step", cfl_check)
            .map(TimeStep::Cfl),
    };
    // With `dt_until`, `cfl` is the factor after it (NaN: the case's default).
    let until = if phased {
        let at = t.number(r, "dt_until", None, "s", positive);
        let cfl = t.opt_number(r, "cfl", "fraction of the critical step after `dt_until`", cfl_check);
        match (at, end) {
            (Some(at), Some(end)) if at >= end => {
                t.key_error(
                    r,
                    "dt_until",
                    format!("{at:e} s is not before the end time {end:e} s"),
                    Some("a time in (0, end)".into()),
                );
                None
            }
            (Some(at), _) => Some(Some((at, cfl.unwrap_or(f64::NAN)))),
            (None, _) => None,
        }
    } else {
        Some(None)
    };
    let explicit_step = t.has("cfl") || t.has("dt");
    t.finish(r);
    Some(Time {
        end: end?,
        step: step?,
        explicit_step,
        until: until?,
    })
}

fn read_output(r: &mut Reader, mut t: Table<'_>, time: Option<&Time>) -> Option<Output> {
    let interval = t.number(
        r,
        "interval",
        Some(0.0),
        "s between snapshots, 0 for the final state only",
        non_negative,
    );
    let default_hist = time.map(|t| t.end / 2000.0);
    let history_interval = match default_hist {
        Some(d) => t.number(r, "history_interval", Some(d), "s between history rows", positive),
        None => t.opt_number(r, "history_interval", "s between history rows", positive),
    };
    let fields = match t.strings(r, "fields") {
        None => Some(FIELDS.iter().map(|s| s.to_string()).collect()),
        Some(list) => {
            let mut ok = true;
            for (f, span) in &list {
                if !FIELDS.contains(&f.as_str()) {
                    ok = false;
                    r.error(
                        &t.key_path("fields"),
                        *span,
                        format!("unknown field \"{f}\""),
                        Some(match reader::suggest(f, FIELDS.iter().copied()) {
                            Some(s) => format!("did you mean \"{s}\"?"),
                            None => format!("expected some of: {}", FIELDS.join(", ")),
                        }),
                    );
                }
            }
            ok.then(|| list.into_iter().map(|(f, _)| f).collect())
        }
    };
    let directory = t
        .string(r, "directory", Some(""), "a directory path")
        .filter(|s| !s.is_empty());
    let picture_field = if t.has("picture_field") {
        t.choice(r, "picture_field", &PICTURE_FIELDS, None).map(|i| {
            Some(
                [
                    PictureField::Fragment,
                    PictureField::Damage,
                    PictureField::Stress,
                    PictureField::Velocity,
                    PictureField::Displacement,
                ][i],
            )
        })
    } else {
        Some(None)
    };
    let checkpoint_interval = t.number(
        r,
        "checkpoint_interval",
        Some(0.0),
        "simulated s between checkpoints, 0 for none",
        non_negative,
    );
    let checkpoint_wall_interval = t.number(
        r,
        "checkpoint_wall_interval",
        Some(0.0),
        "wall-clock s between checkpoints, 0 for none",
        non_negative,
    );
    t.finish(r);
    Some(Output {
        picture_field: picture_field?,
        interval: interval?,
        history_interval: history_interval?,
        fields: fields?,
        directory,
        checkpoint_interval: checkpoint_interval?,
        checkpoint_wall_interval: checkpoint_wall_interval?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_case_is_valid() {
        let c = Case::default_case(&[]).expect("the built-in case must be valid");
        assert_eq!(c.dimension, 2);
    }

    fn errors(text: &str) -> String {
        Case::from_text("t.toml", text, &[]).expect_err("must fail").to_string()
    }

    #[test]
    fn a_misspelt_key_is_named_with_line_and_suggestion() {
        let text = DEFAULT_CASE.replace("density", "densty");
        let msg = errors(&text);
        assert!(msg.contains("unknown key `densty` in [material]"), "{msg}");
        assert!(msg.contains("did you mean `density`?"), "{msg}");
        let line = DEFAULT_CASE.lines().position(|l| l.starts_with("density")).unwrap() + 1;
        assert!(msg.contains(&format!("t.toml:{line}:")), "{msg}");
    }

    /// `[discretization] enriched_mass`: lumped by default, `block` read,
    /// anything else refused with the key and the choices named.
    #[test]
    fn the_enriched_mass_is_lumped_unless_the_block_is_asked_for() {
        let read = |sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            Case::from_text("t.toml", DEFAULT_CASE, &sets)
        };
        let mass = |sets: &[&str]| {
            read(sets)
                .unwrap_or_else(|e| panic!("{e}"))
                .discretization
                .enriched_mass
        };
        assert_eq!(mass(&[]), EnrichedMass::Lumped);
        assert_eq!(mass(&["discretization.enriched_mass=lumped"]), EnrichedMass::Lumped);
        assert_eq!(mass(&["discretization.enriched_mass=block"]), EnrichedMass::Block);
        let msg = read(&["discretization.enriched_mass=consistent"])
            .expect_err("must fail")
            .to_string();
        assert!(msg.contains("`discretization.enriched_mass`"), "{msg}");
        assert!(msg.contains("lumped") && msg.contains("block"), "{msg}");
    }

    #[test]
    fn several_errors_are_all_reported() {
        let text = DEFAULT_CASE
            .replace("density = ", "density = -")
            .replace("poisson_ratio = ", "poisson_ratio = 0.7 + 0 * ");
        let text = text.replace("poisson_ratio = 0.7 + 0 * ", "poisson_ratio = 0.7 #");
        let msg = errors(&text);
        assert!(msg.contains("`material.density`"), "{msg}");
        assert!(msg.contains("`material.poisson_ratio`"), "{msg}");
        assert!(msg.contains("2 errors"), "{msg}");
    }

    #[test]
    fn the_crack_tip_rule_is_read_and_needs_rankine() {
        let ring = include_str!("../../../../examples/breathing-ring.toml");
        let with =
            |init: &str| format!("{ring}\n[cohesive]\nstrength = 3e8\nfracture_energy = 100.0\n[initiation]\n{init}\n");
        let propagation = |text: &str| {
            let case = Case::from_text("t.toml", text, &[]).unwrap_or_else(|e| panic!("{e}"));
            case.fracture.and_then(|f| f.initiation).map(|i| i.propagation)
        };
        assert_eq!(
            propagation(&with("criterion = \"rankine\"")),
            Some(Propagation::Neighbour)
        );
        assert_eq!(
            propagation(&with("criterion = \"rankine\"\npropagation = \"tip\"")),
            Some(Propagation::Tip)
        );
        let msg = errors(&with("criterion = \"rankine\"\npropagation = \"tips\""));
        assert!(
            msg.contains("initiation.propagation") && msg.contains("\"neighbour\" | \"tip\""),
            "{msg}"
        );
        let damage = "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 1e-3\n";
        let msg = errors(&format!(
            "{}{damage}",
            with("criterion = \"stability\"\npropagation = \"tip\"")
        ));
        assert!(
            msg.contains("initiation.propagation") && msg.contains("needs criterion = \"rankine\""),
            "{msg}"
        );
        assert!(
            msg.contains("1 error") || !msg.contains("errors"),
            "only the rule's error: {msg}"
        );
    }

    #[test]
    fn dt_until_ends_the_fixed_step_and_takes_the_cfl_after() {
        let ring = include_str!("../../../../examples/breathing-ring.toml");
        let fracture = format!(
            "{ring}\n[cohesive]\nstrength = 3e8\nfracture_energy = 100.0\n[initiation]\ncriterion = \"rankine\"\n"
        );
        let read = |text: &str, sets: &[&str]| {
            let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
            Case::from_text("t.toml", text, &sets)
                .unwrap_or_else(|e| panic!("{e}"))
                .time
        };
        let t = read(&fracture, &["time.dt=1e-9", "time.dt_until=2e-6"]);
        assert_eq!(t.step, TimeStep::Fixed(1e-9));
        assert_eq!(
            t.until,
            Some((2e-6, DEFAULT_CFL_FRACTURE)),
            "the fracture default after dt_until"
        );
        let t = read(ring, &["time.dt=1e-9", "time.dt_until=2e-6"]);
        assert_eq!(t.until, Some((2e-6, DEFAULT_CFL)), "the elastic default after dt_until");
        let t = read(&fracture, &["time.dt=1e-9", "time.dt_until=2e-6", "time.cfl=0.3"]);
        assert_eq!(t.until, Some((2e-6, 0.3)));
        assert_eq!(read(&fracture, &["time.dt=1e-9"]).until, None);
    }

    #[test]
    fn stability_without_damage_is_refused() {
        let ring = include_str!("../../../../examples/breathing-ring.toml");
        let text = format!(
            "{ring}\n[cohesive]\nstrength = 3e8\nfracture_energy = 100.0\n[initiation]\ncriterion = \"stability\"\n"
        );
        let msg = errors(&text);
        assert!(msg.contains("needs a softening bulk"), "{msg}");
        let ok = format!(
            "{ring}\n[cohesive]\nstrength = 3e8\nfracture_energy = 100.0\n[initiation]\ncriterion = \"rankine\"\n"
        );
        let case = Case::from_text("t.toml", &ok, &[]).unwrap();
        assert_eq!(
            case.time.step,
            TimeStep::Cfl(DEFAULT_CFL_FRACTURE),
            "fracture cases default to the fracture CFL"
        );
    }

    #[test]
    fn overrides_replace_values_and_are_checked() {
        let c = Case::default_case(&["material.density=1234".into()]).unwrap();
        assert_eq!(c.material.density, 1234.0);
        let c = Case::default_case(&["material.plane=stress".into()]).unwrap();
        assert_eq!(c.material.plane, Plane::Stress);
        let e = Case::default_case(&["material.density=-1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--set:1:18"), "{e}");
        let e = Case::default_case(&["material.densty=1".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("did you mean `density`?"), "{e}");
    }
}
