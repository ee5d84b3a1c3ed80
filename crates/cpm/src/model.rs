//! The Model: what the body is (particles, quadrature, material, loads),
//! built once from a case and immutable during the run.

use crate::case::{
    BoundaryKind, Case, Criterion, Damage, Fracture, PlaneBody, Region, SolidBody, SolidLoad, SolidRegion,
    TimeFunction, WeakLine,
};
use crate::crack::cohesive::Law;
use crate::dim::{CloudOf, Dim, Dimension, ShapeOf};
use crate::geometry::{discretize, Notch, P2};
use crate::material::Elastic;
use crate::mls::{self, MlsRow};
use crate::neighbours::{morton_key, CellList};
use crate::quadrature::{ContourFn, Quadrature, QuadratureError};
use nalgebra::SVector;

/// Enrichments (crack lines) a particle may hold. A particle cracks only
/// while it holds none; the enrichment code handles more than one (a
/// particle cut by two cracks), but 2 measured no better without
/// branching: B9 still did not branch (tip 0.91 c_R, cleaner path), the
/// B5 ring gave 197 fragments instead of 190, B8's angle moved from 65.6
/// to 61.6 degrees, and the step shrinks by sqrt(2/3). See docs/fracture.md.
pub const MAX_ENRICHMENTS: usize = 1;

/// Enrichments a particle may hold under tip branching: near a branch
/// point a particle is cut by the crack that arrived and by both branches
/// (with fewer, the branch inserted second lacks its jump where the first
/// took the particle, and the two grow unlike; docs/fracture.md, B9).
pub const ENRICHMENTS_WITH_BRANCHING: usize = 3;

/// Particle data (structure of arrays), sorted along a Morton curve for locality.
#[derive(Debug, Clone)]
pub struct Particles<const D: usize> {
    /// Reference positions `X_I` (m).
    pub position: Vec<SVector<f64, D>>,
    /// Volumes `V_I = sum_q V_q N_I(X_q)` (m^2 in 2D).
    pub volume: Vec<f64>,
    /// Row-sum lumped masses `rho V_I` (kg per m of thickness in 2D).
    pub mass: Vec<f64>,
    /// Support radii `h_I` (m), fixed at build ([`Particles::max_support`]
    /// is found from them then).
    pub support: Vec<f64>,
    /// Global id: the generation index, independent of sorting (random streams use it).
    pub id: Vec<u64>,
    /// The largest of `support`, found once (insertions ask for it).
    largest_support: f64,
}

impl<const D: usize> Particles<D> {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The largest support radius (m): the reach of any particle.
    pub fn max_support(&self) -> f64 {
        self.largest_support
    }
}

/// A prescribed velocity component of one particle.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prescribed {
    /// Particle index.
    pub particle: u32,
    /// Component (0 = x, 1 = y).
    pub component: u8,
    /// Velocity at time-function factor 1 (m/s).
    pub velocity: f64,
    /// Index into [`Model::time_functions`].
    pub time_function: usize,
}

/// A nodal force from a traction or pressure, `int_Gamma N_I t dGamma`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NodalLoad<const D: usize> {
    /// Particle index.
    pub particle: u32,
    /// Force at time-function factor 1 (N per m of thickness in 2D).
    pub force: SVector<f64, D>,
    /// Index into [`Model::time_functions`].
    pub time_function: usize,
}

/// The discretised body.
#[derive(Debug, Clone)]
pub struct Model<const D: usize>
where
    Dim: Dimension<D>,
{
    /// Case name.
    pub name: String,
    /// Seed of the random streams.
    pub seed: u64,
    /// Particles.
    pub particles: Particles<D>,
    /// Quadrature points and stored shape-function rows.
    pub quadrature: Quadrature<D>,
    /// Bulk material (nominal constants).
    pub material: Elastic,
    /// Young's modulus per particle (Pa).
    pub youngs_modulus: Vec<f64>,
    /// Stiffness factor `E_q / E` per quadrature point, from its nearest
    /// particle; empty when E is the same everywhere.
    pub stiffness: Vec<f64>,
    /// Time functions referenced by loads and prescriptions.
    pub time_functions: Vec<TimeFunction>,
    /// Prescribed velocity components, unique per (particle, component), sorted.
    pub prescribed: Vec<Prescribed>,
    /// Nodal loads from tractions and pressures.
    pub loads: Vec<NodalLoad<D>>,
    /// Initial traction-free cracks (the fracture stage turns them into cracks).
    pub notches: Vec<Notch>,
    /// Nominal particle spacing used (m).
    pub spacing: f64,
    /// Area (2D, m^2) or volume (3D, m^3) of the body.
    pub measure: f64,
    /// Initial particle velocities (m/s).
    pub initial_velocity: Vec<SVector<f64, D>>,
    /// The body's shape.
    pub shape: ShapeOf<D>,
    /// Cell list of the particles (cell = largest support radius), for
    /// searches during the run.
    pub cells: CellList<D>,
    /// The fracture model, if the case has one.
    pub fracture: Option<FractureModel>,
}

impl<const D: usize> Model<D>
where
    Dim: Dimension<D>,
{
    /// Stiffness factor `E_q / E` of quadrature point `q`.
    #[inline]
    pub fn stiffness_at(&self, q: usize) -> f64 {
        self.stiffness.get(q).copied().unwrap_or(1.0)
    }
}

/// The fracture model of a run.
#[derive(Debug, Clone)]
pub struct FractureModel {
    /// Cohesive law.
    pub law: Law,
    /// Initiation criterion (none: only notches).
    pub criterion: Option<Criterion>,
    /// How cracks grow.
    pub propagation: crate::case::Propagation,
    /// Bulk damage.
    pub damage: Damage,
    /// Strength per particle (Pa): the Rankine threshold.
    pub strength: Vec<f64>,
    /// Fracture energy per particle (J/m^2): that of its crack.
    pub fracture_energy: Vec<f64>,
    /// Damage threshold strain per particle (empty without damage).
    pub eps0: Vec<f64>,
    /// Damage threshold strain per quadrature point, from its nearest
    /// particle (empty without damage).
    pub point_eps0: Vec<f64>,
    /// Obscuration zones, if on.
    pub obscuration: Option<crate::crack::obscuration::Zones>,
    /// Fragments with fewer particles are debris.
    pub min_particles: usize,
    /// Tip branching under the crack-tip rule, if on.
    pub branching: Option<Branching>,
    /// Least half length of a crack segment (m); 0: a segment spans the
    /// support of its particle (see [`FractureModel::segment_half_length`]).
    pub min_segment_half_length: f64,
    /// Enrichments (crack lines) a particle may hold: [`MAX_ENRICHMENTS`],
    /// or [`ENRICHMENTS_WITH_BRANCHING`] with branching.
    pub enrichments: usize,
    /// The mass of the enriched degrees of freedom.
    pub enriched_mass: crate::crack::rules::EnrichedMass,
}

/// When and how a running tip splits in two under the crack-tip rule
/// (`[initiation] branching_speed`, `branch_angles`): when it runs at
/// `speed` or faster and a particle ahead of it reaches its strength, it
/// is continued by two cracks instead of one, one on either side at
/// `min_angle` to `max_angle` from its direction, the pair whose lower
/// normal stress over strength is highest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Branching {
    /// Tip speed at which a tip splits (m/s).
    pub speed: f64,
    /// Least angle of a branch to the tip's direction (rad).
    pub min_angle: f64,
    /// Largest angle of a branch to the tip's direction (rad).
    pub max_angle: f64,
}

impl FractureModel {
    /// Half length of the crack segment of a particle of support radius
    /// `support` (m): the support, or `[initiation] segment_length / 2`
    /// where that is longer.
    pub fn segment_half_length(&self, support: f64) -> f64 {
        support.max(self.min_segment_half_length)
    }

    /// Whether cracks grow by the crack-tip rule (`[initiation] propagation
    /// = "tip"` with a criterion): the stepper then keeps a map of the tips.
    pub fn grows_from_tips(&self) -> bool {
        self.criterion.is_some() && self.propagation == crate::case::Propagation::Tip
    }
}

/// Why a model could not be built from a valid case.
#[derive(Debug, Clone, thiserror::Error)]
pub enum BuildError {
    /// MLS failed at a quadrature point.
    #[error("{0}; increase [discretization] dilation or refine the spacing")]
    Quadrature(#[from] QuadratureError),
    /// MLS failed at a boundary point.
    #[error("shape functions at boundary point [{}] of [[boundary]] number {}: {source}", position.iter().map(|c| format!("{c:e}")).collect::<Vec<_>>().join(", "), boundary + 1)]
    BoundaryPoint {
        /// Boundary entry (0-based).
        boundary: usize,
        /// Where.
        position: Vec<f64>,
        /// Why.
        source: mls::MlsError,
    },
    /// A particle got a non-positive lumped mass.
    #[error("particle at [{}] has a non-positive lumped volume {volume:e} (m^2 in 2D, m^3 in 3D); the lattice is too coarse for the geometry there (refine [discretization] spacing)", position.iter().map(|c| format!("{c:e}")).collect::<Vec<_>>().join(", "))]
    NonPositiveMass {
        /// Where.
        position: Vec<f64>,
        /// Its volume.
        volume: f64,
    },
    /// A case of another dimension than the model built.
    #[error("a dimension = {found} case cannot be built as a 2D model")]
    Dimension {
        /// The case's dimension.
        found: usize,
    },
    /// A boundary region selects nothing.
    #[error("[[boundary]] number {} (region {region}) selects no {what}; check the region against the geometry", boundary + 1)]
    EmptyRegion {
        /// Boundary entry (0-based).
        boundary: usize,
        /// The region, formatted.
        region: String,
        /// "particle" or "boundary".
        what: &'static str,
    },
}

impl BuildError {
    /// The case key the error is about, where one is (for the error's
    /// place in the case file, [`crate::Case::place`]).
    pub fn key(&self) -> Option<String> {
        match self {
            BuildError::EmptyRegion { boundary, .. } => Some(format!("boundary.{boundary}.region")),
            _ => None,
        }
    }
}

/// The nearest particle of every quadrature point (the lower index on a
/// tie): a point takes its material properties.
fn nearest_particles<const D: usize>(q: &Quadrature<D>, position: &[SVector<f64, D>]) -> Vec<u32> {
    (0..q.len())
        .map(|k| {
            let x = q.position[k];
            q.rows
                .range(k)
                .map(|r| q.rows.index[r])
                .min_by(|&a, &b| {
                    let (da, db) = (
                        (position[a as usize] - x).norm_squared(),
                        (position[b as usize] - x).norm_squared(),
                    );
                    da.total_cmp(&db).then(a.cmp(&b))
                })
                .unwrap_or(0)
        })
        .collect()
}

/// Samples `d` for every particle from `stream`.
fn sample(d: &crate::stochastic::Distribution, seed: u64, stream: u64, id: &[u64], volume: &[f64]) -> Vec<f64> {
    id.iter()
        .zip(volume)
        .map(|(&i, &v)| d.sample(seed, stream, i, v))
        .collect()
}

/// The discretised body without loads or fracture: particles and
/// quadrature points sorted along a Morton curve of cells of one support
/// radius (`dilation` times the spacing), shape-function rows, lumped
/// volumes and masses.
pub fn assemble<const D: usize>(
    name: &str,
    seed: u64,
    shape: ShapeOf<D>,
    cloud: CloudOf<D>,
    dilation: f64,
    material: Elastic,
) -> Result<Model<D>, BuildError>
where
    Dim: Dimension<D>,
{
    let spacing = cloud.spacing;
    let h = dilation * spacing;
    let (lo, _) = Dim::bbox(&shape);
    let origin = lo - SVector::<f64, D>::repeat(h);
    let mut order: Vec<usize> = (0..cloud.particles.len()).collect();
    order.sort_by_key(|&i| (morton_key(&cloud.particles[i], &origin, h), i));
    let position: Vec<SVector<f64, D>> = order.iter().map(|&i| cloud.particles[i]).collect();
    let id: Vec<u64> = order.iter().map(|&i| i as u64).collect();
    let mut qorder: Vec<usize> = (0..cloud.points.len()).collect();
    qorder.sort_by_key(|&i| (morton_key(&cloud.points[i], &origin, h), i));
    let qpos: Vec<SVector<f64, D>> = qorder.iter().map(|&i| cloud.points[i]).collect();
    let qw: Vec<f64> = qorder.iter().map(|&i| cloud.weights[i]).collect();
    let qcells: Vec<<Dim as Dimension<D>>::Cell> = if cloud.cells.is_empty() {
        Vec::new()
    } else {
        qorder.iter().map(|&i| cloud.cells[i]).collect()
    };
    let contour = |q: usize| Dim::contour(&qcells[q], &shape);

    let support = vec![h; position.len()];
    let quadrature = Quadrature::build(
        qpos,
        qw,
        &position,
        &support,
        spacing,
        (!qcells.is_empty()).then_some(&contour as ContourFn<'_, D>),
    )?;
    let volume = quadrature.lumped_volumes(position.len());
    if let Some(i) = volume.iter().position(|&v| v <= 0.0 || !v.is_finite()) {
        return Err(BuildError::NonPositiveMass {
            position: position[i].iter().copied().collect(),
            volume: volume[i],
        });
    }
    let mass: Vec<f64> = volume.iter().map(|v| v * material.density).collect();
    let cells = CellList::new(&position, h);
    let n = position.len();
    Ok(Model {
        name: name.to_string(),
        seed,
        particles: Particles {
            position,
            volume,
            mass,
            largest_support: support.iter().cloned().fold(0.0, f64::max),
            support,
            id,
        },
        quadrature,
        material,
        youngs_modulus: vec![material.youngs_modulus; n],
        stiffness: Vec::new(),
        time_functions: Vec::new(),
        prescribed: Vec::new(),
        loads: Vec::new(),
        notches: Vec::new(),
        spacing,
        measure: Dim::measure(&shape),
        initial_velocity: vec![SVector::zeros(); n],
        shape,
        cells,
        fracture: None,
    })
}

fn varies(d: &crate::stochastic::Distribution) -> bool {
    !matches!(d, crate::stochastic::Distribution::Constant(_))
}

/// Young's modulus per particle from its distribution, the stiffness factor
/// per quadrature point (empty when E is uniform), and the nearest particle
/// of each point (computed when E varies or `need_nearest`).
fn youngs_modulus_field<const D: usize>(
    model: &Model<D>,
    e_dist: &crate::stochastic::Distribution,
    seed: u64,
    need_nearest: bool,
) -> (Vec<f64>, Vec<f64>, Vec<u32>)
where
    Dim: Dimension<D>,
{
    let p = &model.particles;
    let youngs_modulus = sample(e_dist, seed, crate::stochastic::STREAM_YOUNGS_MODULUS, &p.id, &p.volume);
    let nearest = if varies(e_dist) || need_nearest {
        nearest_particles(&model.quadrature, &p.position)
    } else {
        Vec::new()
    };
    let stiffness: Vec<f64> = if varies(e_dist) {
        nearest
            .iter()
            .map(|&i| youngs_modulus[i as usize] / model.material.youngs_modulus)
            .collect()
    } else {
        Vec::new()
    };
    (youngs_modulus, stiffness, nearest)
}

/// Prescribes the given velocity components on the `selected` particles
/// (a later boundary overrides an earlier one's component).
fn prescribe(
    prescribed: &mut Vec<Prescribed>,
    selected: Vec<u32>,
    comps: &[Option<f64>],
    time_function: usize,
    boundary: usize,
    region: String,
) -> Result<(), BuildError> {
    if selected.is_empty() {
        return Err(BuildError::EmptyRegion {
            boundary,
            region,
            what: "particle",
        });
    }
    for i in selected {
        for (k, c) in comps.iter().enumerate() {
            if let Some(v) = c {
                prescribed.retain(|p| !(p.particle == i && p.component as usize == k));
                prescribed.push(Prescribed {
                    particle: i,
                    component: k as u8,
                    velocity: *v,
                    time_function,
                });
            }
        }
    }
    Ok(())
}

/// Nodal forces `int_Gamma N_I t dGamma` from boundary points `(x, t, w)`
/// (position, traction, weight), summed per particle in point order.
fn surface_loads<const D: usize>(
    model: &Model<D>,
    points: &[(SVector<f64, D>, SVector<f64, D>, f64)],
    time_function: usize,
    boundary: usize,
    region: String,
) -> Result<Vec<NodalLoad<D>>, BuildError>
where
    Dim: Dimension<D>,
{
    let p = &model.particles;
    let h = p.max_support();
    let mut acc: std::collections::BTreeMap<u32, SVector<f64, D>> = Default::default();
    let mut row = MlsRow::default();
    let mut cand = Vec::new();
    for (x, traction, w) in points {
        model.cells.query(x, h, &mut cand);
        mls::evaluate(x, &cand, &p.position, &p.support, model.spacing, &mut row).map_err(|source| {
            BuildError::BoundaryPoint {
                boundary,
                position: x.iter().copied().collect(),
                source,
            }
        })?;
        for (j, &i) in row.neighbours.iter().enumerate() {
            *acc.entry(i).or_insert_with(SVector::zeros) += traction * (row.values[j] * w);
        }
    }
    if acc.is_empty() {
        return Err(BuildError::EmptyRegion {
            boundary,
            region,
            what: "boundary",
        });
    }
    Ok(acc
        .into_iter()
        .map(|(particle, force)| NodalLoad {
            particle,
            force,
            time_function,
        })
        .collect())
}

/// What one `[[boundary]]` entry does, found on the particles or the
/// boundary of either dimension and applied by [`apply_boundaries`].
enum Action<'a, const D: usize> {
    /// Velocity components (`None`: free) prescribed on the selected particles.
    Prescribe(Vec<u32>, &'a [Option<f64>]),
    /// Boundary points `(x, t, w)` (position, traction, weight) of a traction or pressure.
    Load(Vec<(SVector<f64, D>, SVector<f64, D>, f64)>),
}

/// One `[[boundary]]` entry, ready to apply.
struct BoundaryEntry<'a, const D: usize> {
    /// Its place in the case file (0-based).
    index: usize,
    /// When it acts.
    time_function: TimeFunction,
    /// Its region, formatted for messages.
    region: String,
    /// What it does.
    action: Action<'a, D>,
}

impl<'a, const D: usize> BoundaryEntry<'a, D> {
    /// The entry of `[[boundary]]` number `index` (0-based), its region
    /// formatted for messages.
    fn new(index: usize, time_function: TimeFunction, region: &dyn std::fmt::Display, action: Action<'a, D>) -> Self {
        BoundaryEntry {
            index,
            time_function,
            region: region.to_string(),
            action,
        }
    }
}

/// Applies the boundary entries in order: their time functions, the
/// prescribed components (a later entry overrides an earlier one's) and
/// the nodal loads.
fn apply_boundaries<const D: usize>(model: &mut Model<D>, entries: Vec<BoundaryEntry<'_, D>>) -> Result<(), BuildError>
where
    Dim: Dimension<D>,
{
    let mut prescribed = Vec::new();
    let mut loads = Vec::new();
    for e in entries {
        let tf = model.time_functions.len();
        model.time_functions.push(e.time_function);
        match e.action {
            Action::Prescribe(selected, comps) => prescribe(&mut prescribed, selected, comps, tf, e.index, e.region)?,
            Action::Load(points) => loads.extend(surface_loads(model, &points, tf, e.index, e.region)?),
        }
    }
    prescribed.sort_by_key(|p: &Prescribed| (p.particle, p.component));
    model.prescribed = prescribed;
    model.loads = loads;
    Ok(())
}

/// The boundary entries of a 2D body: particles within half a spacing of
/// an edge (or in a box or disc), and two Gauss points on each piece (of
/// about a spacing) of the boundary curves for tractions and pressures.
fn plane_boundaries<'a>(model: &Model<2>, body: &'a PlaneBody) -> Vec<BoundaryEntry<'a, 2>> {
    let spacing = model.spacing;
    let position = &model.particles.position;
    let boundary = body.geometry.shape.boundary();
    let tol = 0.5 * spacing * (1.0 + 1e-9);
    body.boundaries
        .iter()
        .map(|b| {
            let action = match &b.kind {
                BoundaryKind::Velocity(comps) => Action::Prescribe(
                    (0..position.len() as u32)
                        .filter(|&i| {
                            let p = &position[i as usize];
                            match &b.region {
                                Region::Edge(tag) => boundary.iter().any(|(c, t)| t == tag && c.distance(p) <= tol),
                                r => r.contains(p),
                            }
                        })
                        .collect(),
                    comps,
                ),
                BoundaryKind::Traction(_) | BoundaryKind::Pressure(_) => {
                    let mut points = Vec::new();
                    for (curve, tag) in &boundary {
                        let pieces = (curve.length() / spacing).ceil().max(1.0) as usize;
                        let dl = curve.length() / pieces as f64;
                        for k in 0..pieces {
                            for g in [-0.577_350_269_189_625_8, 0.577_350_269_189_625_8] {
                                let t = (k as f64 + 0.5 + 0.5 * g) / pieces as f64;
                                let (p, n) = curve.at(t);
                                let inside = match &b.region {
                                    Region::Edge(want) => want == tag,
                                    r => r.contains(&p),
                                };
                                if !inside {
                                    continue;
                                }
                                let traction = match &b.kind {
                                    BoundaryKind::Traction(t) => P2::new(t[0], t[1]),
                                    BoundaryKind::Pressure(pr) => -n * *pr,
                                    BoundaryKind::Velocity(_) => unreachable!(),
                                };
                                points.push((p, traction, 0.5 * dl));
                            }
                        }
                    }
                    Action::Load(points)
                }
            };
            BoundaryEntry::new(b.index, b.time_function, &b.region, action)
        })
        .collect()
}

/// The boundary entries of a 3D body: particles within half a spacing of
/// a face (or in a box or sphere), and the points of the body's surface
/// quadrature for tractions and pressures.
fn solid_boundaries<'a>(model: &Model<3>, body: &'a SolidBody) -> Vec<BoundaryEntry<'a, 3>> {
    let tol = 0.5 * model.spacing * (1.0 + 1e-9);
    let surface = body.shape.surface(model.spacing);
    body.boundaries
        .iter()
        .map(|b| {
            let in_region = |p: &SVector<f64, 3>| match &b.region {
                SolidRegion::Face(name) => body.shape.face_distance(name, p).is_some_and(|d| d <= tol),
                SolidRegion::Box(lo, hi) => (0..3).all(|k| p[k] >= lo[k] && p[k] <= hi[k]),
                SolidRegion::Sphere { center, radius } => (p - SVector::<f64, 3>::from(*center)).norm() <= *radius,
            };
            let action = match &b.kind {
                SolidLoad::Velocity(comps) => Action::Prescribe(
                    (0..model.particles.len() as u32)
                        .filter(|&i| in_region(&model.particles.position[i as usize]))
                        .collect(),
                    comps,
                ),
                SolidLoad::Traction(_) | SolidLoad::Pressure(_) => Action::Load(
                    surface
                        .iter()
                        .filter(|s| match &b.region {
                            SolidRegion::Face(name) => s.face == name,
                            _ => in_region(&s.position),
                        })
                        .map(|s| {
                            let t = match &b.kind {
                                SolidLoad::Traction(t) => SVector::<f64, 3>::from(*t),
                                SolidLoad::Pressure(p) => -s.normal * *p,
                                SolidLoad::Velocity(_) => unreachable!(),
                            };
                            (s.position, t, s.weight)
                        })
                        .collect(),
                ),
            };
            BoundaryEntry::new(b.index, b.time_function, &b.region, action)
        })
        .collect()
}

/// Builds the 3D model of a `dimension = 3` case (elastic: the case
/// reader refuses fracture in 3D).
pub fn build_solid(case: &Case) -> Result<Model<3>, BuildError> {
    let Some(body) = case.solid() else {
        return Err(BuildError::Dimension { found: case.dimension });
    };
    let disc = &case.discretization;
    let cloud = crate::geometry::discretize_solid(
        &body.shape,
        disc.spacing,
        disc.lattice,
        disc.quadrature,
        case.cell_division(),
        disc.jitter,
        case.seed,
    );
    let material = Elastic::new(&case.material, 3);
    let mut model = assemble::<3>(
        &case.name,
        case.seed,
        body.shape.clone(),
        cloud,
        disc.dilation,
        material,
    )?;
    let (youngs_modulus, stiffness, _) =
        youngs_modulus_field(&model, &case.material.youngs_modulus_distribution, case.seed, false);
    model.youngs_modulus = youngs_modulus;
    model.stiffness = stiffness;
    model.initial_velocity = model
        .particles
        .position
        .iter()
        .map(|x| body.initial_velocity.at(x))
        .collect();
    let boundaries = solid_boundaries(&model, body);
    apply_boundaries(&mut model, boundaries)?;
    Ok(model)
}

/// Builds the 2D model of a case: the cloud and its rows
/// ([`assemble`]), the sampled Young's modulus, the initial velocities,
/// the boundary entries, the notches and the fracture model.
pub fn build(case: &Case) -> Result<Model<2>, BuildError> {
    let Some(body) = case.plane() else {
        return Err(BuildError::Dimension { found: case.dimension });
    };
    let disc = &case.discretization;
    let shape = &body.geometry.shape;
    let cloud = discretize(
        shape,
        disc.spacing,
        disc.lattice,
        disc.quadrature,
        case.cell_division(),
        disc.jitter,
        case.seed,
    );
    let material = Elastic::new(&case.material, 2);
    let mut model = assemble::<2>(&case.name, case.seed, shape.clone(), cloud, disc.dilation, material)?;
    // The damage thresholds of the points come from their nearest particles.
    let eps0_varies = case
        .fracture
        .as_ref()
        .is_some_and(|f| matches!(f.damage, Damage::Mazars { eps0_distribution: d, .. } if varies(&d)));
    let (youngs_modulus, stiffness, nearest) = youngs_modulus_field(
        &model,
        &case.material.youngs_modulus_distribution,
        case.seed,
        eps0_varies,
    );
    model.youngs_modulus = youngs_modulus;
    model.stiffness = stiffness;
    model.initial_velocity = model
        .particles
        .position
        .iter()
        .map(|x| body.initial_velocity.at(x))
        .collect();
    let boundaries = plane_boundaries(&model, body);
    apply_boundaries(&mut model, boundaries)?;
    model.notches = body.geometry.notches.clone();
    model.fracture = case
        .fracture
        .as_ref()
        .map(|f| fracture_model(f, case, &model, &nearest));
    Ok(model)
}

/// The fracture model of a 2D case: strengths, fracture energies and
/// damage thresholds sampled per particle (and per point from its
/// `nearest` particle), the weak lines, the cohesive law and the rules.
fn fracture_model(f: &Fracture, case: &Case, model: &Model<2>, nearest: &[u32]) -> FractureModel {
    use crate::stochastic::{STREAM_EPS0, STREAM_FRACTURE_ENERGY, STREAM_STRENGTH};
    let (id, volume) = (&model.particles.id, &model.particles.volume);
    let mut strength = sample(
        &f.cohesive.strength_distribution,
        case.seed,
        STREAM_STRENGTH,
        id,
        volume,
    );
    let fracture_energy = sample(
        &f.cohesive.fracture_energy_distribution,
        case.seed,
        STREAM_FRACTURE_ENERGY,
        id,
        volume,
    );
    let (eps0, point_eps0) = match &f.damage {
        Damage::Mazars {
            eps0_distribution: d, ..
        } => {
            let e = sample(d, case.seed, STREAM_EPS0, id, volume);
            let p = if nearest.is_empty() {
                vec![d.nominal(); model.quadrature.len()]
            } else {
                nearest.iter().map(|&i| e[i as usize]).collect()
            };
            (e, p)
        }
        Damage::None => (Vec::new(), Vec::new()),
    };
    if let Some(init) = &f.initiation {
        weaken(&mut strength, &init.weak_lines, model);
    }
    let material = &model.material;
    let branching = f.initiation.as_ref().and_then(|i| i.branching).map(|b| Branching {
        speed: b.speed * material.rayleigh_speed(),
        min_angle: b.angles[0].to_radians(),
        max_angle: b.angles[1].to_radians(),
    });
    FractureModel {
        // Default contact penalty: a tenth of the bulk's E / spacing,
        // so that closing cracks do not limit the time step.
        law: Law::new(&f.cohesive, 0.1 * case.material.youngs_modulus / model.spacing),
        criterion: f.initiation.as_ref().map(|i| i.criterion),
        propagation: f.initiation.as_ref().map_or(Default::default(), |i| i.propagation),
        min_segment_half_length: f
            .initiation
            .as_ref()
            .and_then(|i| i.segment_length)
            .map_or(0.0, |l| 0.5 * l),
        damage: f.damage,
        strength,
        fracture_energy,
        eps0,
        point_eps0,
        obscuration: f
            .obscuration
            .as_ref()
            .map(|o| crate::crack::obscuration::Zones::new(o, material)),
        min_particles: f.fragments.min_particles,
        branching,
        enrichments: if branching.is_some() {
            ENRICHMENTS_WITH_BRANCHING
        } else {
            MAX_ENRICHMENTS
        },
        enriched_mass: case.discretization.enriched_mass,
    }
}

/// Scales the strength of the particles within half a spacing of each
/// weak line by its factor (a particle near two lines gets both).
fn weaken(strength: &mut [f64], lines: &[WeakLine], model: &Model<2>) {
    for w in lines {
        let (a, b) = (P2::new(w.from[0], w.from[1]), P2::new(w.to[0], w.to[1]));
        for (i, p) in model.particles.position.iter().enumerate() {
            if crate::geometry::shape::segment_distance(p, &a, &b) <= 0.5 * model.spacing * (1.0 + 1e-9) {
                strength[i] *= w.factor;
            }
        }
    }
}
