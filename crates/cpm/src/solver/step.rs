//! One explicit step, in three passes:
//!
//! 1. kick + drift (per particle): `v += dt/2 a`, `u += dt v`, then prescribed velocities;
//! 2. strain and stress (per quadrature point): `F = I + sum_I u_I (x) grad N_I`,
//!    `E = (F^T F - I)/2`, `S = (1 - D) C : E`, `P = F S`; on one rank each
//!    point also adds its `P_q V_q grad N_I(X_q)` into its block's force
//!    buffer (`super::scatter`), so that its row is read once per step;
//! 3. internal force + kick (per particle): `f_I = -sum_q P_q V_q grad N_I(X_q)`
//!    (from the buffer, or gathered where two blocks reach the particle),
//!    `v += dt/2 f/m`, then loads and prescribed velocities.
//!
//! Results are bitwise identical for any thread count: each particle's
//! force is summed in ascending point order whichever way it is computed,
//! and every reduction runs over fixed chunks combined in order.

use super::profile::{bytes_of, Profile, Stage};
use super::scatter::Scatter;
use super::state::Schedule;
use super::state::{Energy, State};
use super::{deterministic_sum, deterministic_vector_sum};
use crate::crack::enrichment::Enrichment;
use crate::crack::initiation::{apply_rules, candidates, Candidate, Tips};
use crate::crack::rules::EnrichedMass;
use crate::crack::{insert, seed_notches, InsertArgs};
use crate::dim::{Dim, Dimension};
use crate::material::damage::Mazars;
use crate::model::Model;
use crate::par::{exchange, share, sum_over_ranks, vector_sum_over_ranks, Comm, Halo, Partition, Serial};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;
use std::ops::Range;
use std::time::Instant;

/// The communicator of a stepper on one rank.
static SERIAL: Serial = Serial;

/// Particles or points per parallel task: large enough to amortise scheduling.
const MIN_LEN: usize = 512;
/// The largest `|m_c| / m_I` a coupled block ever takes
/// ([`EnrichedMass::Block`]): the block's condition number `(1 + L) /
/// (1 - L)` stays below 66 however short the step.
const BLOCK_CAP: f64 = 0.97;

/// Every rank's crack candidates, in rank order (the ranks' particle
/// ranges ascend: particle order, as one rank finds them), and the bytes
/// received.
fn gather_candidates<const D: usize>(comm: &dyn Comm, mine: &[Candidate<D>]) -> (Vec<Candidate<D>>, usize) {
    let (n, rank) = (comm.size(), comm.rank());
    let mut counts = vec![0.0; n];
    counts[rank] = mine.len() as f64;
    comm.all_gather_blocks(&mut counts, &vec![1; n]);
    let per = Candidate::<D>::FLAT;
    let counts: Vec<usize> = counts.iter().map(|&c| c as usize * per).collect();
    let before: usize = counts[..rank].iter().sum();
    let mut all = vec![0.0; counts.iter().sum()];
    let mut own = Vec::with_capacity(mine.len() * per);
    for c in mine {
        c.write_flat(&mut own);
    }
    all[before..before + own.len()].copy_from_slice(&own);
    comm.all_gather_blocks(&mut all, &counts);
    let bytes = (all.len() - own.len()) * 8;
    (all.chunks(per).map(Candidate::read_flat).collect(), bytes)
}

/// `bytes` times the fraction `own / all` (a rank's share of a pass's arrays).
fn share_of(bytes: usize, own: usize, all: usize) -> usize {
    if own == all {
        bytes
    } else {
        (bytes as u128 * own as u128 / all.max(1) as u128) as usize
    }
}

/// Scratch arrays of the step, derived from the State (never checkpointed).
#[derive(Debug, Clone)]
pub struct Workspace<const D: usize> {
    /// First Piola-Kirchhoff stress at each quadrature point (Pa).
    pub pk1: Vec<SMatrix<f64, D, D>>,
    /// Per cohesive point: jump, traction and updated largest opening,
    /// evaluated in parallel before the (ordered, serial) force scatter.
    pub cohesive: Vec<(SVector<f64, D>, SVector<f64, D>, f64)>,
    /// Per cohesive point: the work its traction did in the step, summed
    /// in point order.
    pub cohesive_work: Vec<f64>,
}

/// How stress is computed from the displacement gradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kinematics {
    /// Total Lagrangian: Green-Lagrange strain, `P = F S`.
    Finite,
    /// Small strain, `sigma = C : sym(grad u)` (the stiffness operator).
    Linear,
}

/// Displacement gradient `H = sum_I u_I (x) grad N_I` at point `q`.
#[inline(always)]
pub fn displacement_gradient<const D: usize>(model: &Model<D>, u: &[SVector<f64, D>], q: usize) -> SMatrix<f64, D, D>
where
    Dim: Dimension<D>,
{
    let (index, grad) = model.quadrature.rows.row(q);
    let mut h = SMatrix::<f64, D, D>::zeros();
    for (&i, g) in index.iter().zip(grad) {
        let ui = &u[i as usize];
        for b in 0..D {
            for a in 0..D {
                h[(a, b)] += ui[a] * g[b];
            }
        }
    }
    h
}

/// Green-Lagrange strain from the displacement gradient.
#[inline]
pub fn green_lagrange<const D: usize>(h: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
    (h + h.transpose() + h.transpose() * h) * 0.5
}

/// The enriched degrees of freedom and their rows, for the strain gather.
pub type Enriched<'a, const D: usize> = Option<(&'a Enrichment<D>, &'a [SVector<f64, D>])>;

/// A point's strain energy, `V_q (1 - D) s W(E)` (`s` the stiffness factor
/// of a sampled Young's modulus): the one expression the stress passes
/// store and [`Stepper::strain_energy_recomputed`] sums.
#[inline]
pub fn point_energy(weight: f64, damage: f64, scale: f64, density: f64) -> f64 {
    weight * (1.0 - damage) * scale * density
}

/// `Some(chunk)` for each `chunk`-long piece of an optional slice, `None`
/// as many times (`pieces`) without one: lets one pass fill whichever
/// outputs were asked for.
fn optional_chunks<T: Send>(
    slice: Option<&mut [T]>,
    chunk: usize,
    pieces: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut [T]>> {
    match slice {
        Some(s) => rayon::iter::Either::Left(s.par_chunks_mut(chunk).map(Some)),
        None => rayon::iter::Either::Right((0..pieces).into_par_iter().map(|_| None)),
    }
}

/// The blocks of a stress pass: points per block, the first particle of
/// each block's buffer, and the buffers (with a fused force scatter).
type Blocks<'a, const D: usize> = (usize, &'a [usize], Option<&'a mut [Vec<SVector<f64, D>>]>);

/// The blocks of a pass: the scatter's, or `MIN_LEN` points each and no
/// buffers without one.
fn blocks_of<const D: usize>(scatter: Option<&mut Scatter<D>>) -> Blocks<'_, D> {
    match scatter {
        Some(sc) => {
            let chunk = sc.chunk();
            let (starts, buffers) = sc.parts();
            (chunk, starts, Some(buffers))
        }
        None => (MIN_LEN, &[], None),
    }
}

/// Per block, `Some(buffer)` zeroed for its scatter, or `None` (`pieces` times).
fn block_buffers<const D: usize>(
    buffers: Option<&mut [Vec<SVector<f64, D>>]>,
    pieces: usize,
) -> impl IndexedParallelIterator<Item = Option<&mut Vec<SVector<f64, D>>>> {
    match buffers {
        Some(b) => rayon::iter::Either::Left(b.par_iter_mut().map(|b| {
            b.fill(SVector::zeros());
            Some(b)
        })),
        None => rayon::iter::Either::Right((0..pieces).into_par_iter().map(|_| None)),
    }
}

/// Pass 2: stress at every quadrature point, and where given the Cauchy
/// stress (for the crack check) and each point's strain energy
/// ([`point_energy`], finite kinematics only; the history rows read it
/// instead of a second gather).
pub fn stress_pass<const D: usize>(
    model: &Model<D>,
    u: &[SVector<f64, D>],
    enriched: Enriched<'_, D>,
    damage: &[f64],
    pk1: &mut [SMatrix<f64, D, D>],
    cauchy: Option<&mut [SMatrix<f64, D, D>]>,
    energy: Option<&mut [f64]>,
    kin: Kinematics,
) where
    Dim: Dimension<D>,
{
    let all = 0..pk1.len();
    stress_pass_on(model, u, enriched, damage, pk1, cauchy, energy, kin, all);
}

/// [`stress_pass`] on the points `points` only (a rank's own; the arrays
/// are whole, and entries outside the range are left as they are).
pub fn stress_pass_on<const D: usize>(
    model: &Model<D>,
    u: &[SVector<f64, D>],
    enriched: Enriched<'_, D>,
    damage: &[f64],
    pk1: &mut [SMatrix<f64, D, D>],
    cauchy: Option<&mut [SMatrix<f64, D, D>]>,
    energy: Option<&mut [f64]>,
    kin: Kinematics,
    points: Range<usize>,
) where
    Dim: Dimension<D>,
{
    let outputs = (pk1, cauchy, energy);
    stress_pass_scattering(model, u, enriched, damage, outputs, kin, points, None);
}

/// The outputs of a stress pass: the stress, and where asked for the
/// Cauchy stress and the point energies.
type StressOutputs<'a, const D: usize> = (
    &'a mut [SMatrix<f64, D, D>],
    Option<&'a mut [SMatrix<f64, D, D>]>,
    Option<&'a mut [f64]>,
);

/// [`stress_pass_on`], and with `scatter` (all points, `points` the whole
/// range) each point's internal forces added into its block's buffer.
fn stress_pass_scattering<const D: usize>(
    model: &Model<D>,
    u: &[SVector<f64, D>],
    enriched: Enriched<'_, D>,
    damage: &[f64],
    (pk1, cauchy, energy): StressOutputs<'_, D>,
    kin: Kinematics,
    points: Range<usize>,
    scatter: Option<&mut Scatter<D>>,
) where
    Dim: Dimension<D>,
{
    let mat = model.material;
    let quadrature = &model.quadrature;
    let weights = &quadrature.weight;
    let (first, n) = (points.start, points.len());
    debug_assert!(scatter.is_none() || points == (0..pk1.len()));
    let (chunk, starts, buffers) = blocks_of(scatter);
    let pieces = n.div_ceil(chunk);
    pk1[points.clone()]
        .par_chunks_mut(chunk)
        .zip(optional_chunks(cauchy.map(|c| &mut c[points.clone()]), chunk, pieces))
        .zip(optional_chunks(energy.map(|e| &mut e[points.clone()]), chunk, pieces))
        .zip(block_buffers(buffers, pieces))
        .enumerate()
        .for_each(|(b, (((pk1, mut cauchy), mut energy), mut buffer))| {
            for (j, p) in pk1.iter_mut().enumerate() {
                let q = first + b * chunk + j;
                let mut h = displacement_gradient(model, u, q);
                if let Some((e, ue)) = enriched {
                    h += e.gradient(ue, q);
                }
                let scale = model.stiffness_at(q);
                let keep = (1.0 - damage[q]) * scale;
                let f = match kin {
                    Kinematics::Finite => {
                        let f = SMatrix::<f64, D, D>::identity() + h;
                        let e = green_lagrange(&h);
                        *p = f * mat.stress(&e) * keep;
                        if let Some(en) = energy.as_deref_mut() {
                            en[j] = point_energy(weights[q], damage[q], scale, mat.energy_density(&e));
                        }
                        f
                    }
                    Kinematics::Linear => {
                        *p = mat.stress(&((h + h.transpose()) * 0.5)) * keep;
                        SMatrix::identity()
                    }
                };
                if let Some(c) = cauchy.as_deref_mut() {
                    c[j] = *p * f.transpose() / determinant(&f);
                }
                if let Some(buffer) = buffer.as_deref_mut() {
                    super::scatter::add(buffer, starts[b], quadrature, q, p);
                }
            }
        });
}

/// Internal force of particle `i`, `sum_q P_q V_q grad N_I(X_q)` (the
/// particle-major gather).
#[inline]
pub fn internal_force<const D: usize>(model: &Model<D>, pk1: &[SMatrix<f64, D, D>], i: usize) -> SVector<f64, D>
where
    Dim: Dimension<D>,
{
    super::scatter::gather(&model.quadrature, pk1, i)
}

/// Advances a State by explicit central differences, with the steps of a
/// [`Schedule`] (kick-drift-kick: each step is whole with its own length,
/// so the length may change between steps).
#[derive(Debug, Clone)]
pub struct Stepper<'m, const D: usize>
where
    Dim: Dimension<D>,
{
    model: &'m Model<D>,
    /// Length of the current (or last) step (s).
    pub dt: f64,
    /// The steps of the run.
    schedule: Schedule,
    work: Workspace<D>,
    /// Cauchy stress per point (filled only for the Rankine check).
    cauchy: Vec<SMatrix<f64, D, D>>,
    /// Green-Lagrange strain per point (filled only for the stability check).
    strain: Vec<SMatrix<f64, D, D>>,
    /// Whether the stress pass fills `cauchy` (Rankine) / `strain`
    /// (stability). The stability criterion needs damage, whose fused pass
    /// zips both buffers: they exist under damage either way.
    wants: (bool, bool),
    /// Enrichment rows of the current cracks.
    enrichment: Enrichment<D>,
    /// Crack tips and flanks of the current cracks (crack-tip rule only).
    tips: Option<Tips<D>>,
    /// Quadrature points whose bulk damage no longer grows: those with a
    /// particle enriched by a crack (not a notch) in their row. Once a
    /// crack has formed, it carries the further softening there.
    frozen: Vec<bool>,
    /// Strain energy of each point at the last stress pass, and the time
    /// of the state that pass saw: [`Stepper::energy`] sums these instead
    /// of gathering the gradients again (a history row on most steps
    /// otherwise costs a second stress pass).
    point_energies: Vec<f64>,
    energy_of: Option<u64>,
    /// Whether the plain stress pass keeps the point energies (the damage
    /// pass computes them anyway and always keeps them).
    keep_energies: bool,
    /// Per particle, a bit per component whose velocity is prescribed
    /// (the staggered kinetic energy takes no acceleration there).
    driven: Vec<u8>,
    /// Time and bytes per stage of the steps taken.
    profile: Profile,
    /// The ranks the passes are spread over (one by default).
    comm: &'m dyn Comm,
    /// The particles and points each rank computes.
    partition: Partition,
    /// Elastic runs on many ranks: the ghosts exchanged instead of whole
    /// ranges (each rank's arrays are valid on its own entries and its
    /// ghosts only, until [`Stepper::gather`]).
    halo: Option<Halo>,
    /// The external work's terms of a step (prescribed components, loads).
    work_terms: Vec<f64>,
    /// On one rank, the internal forces scattered by the stress pass (its
    /// blocks, for the thread count it was built for).
    scatter: Option<(usize, Scatter<D>)>,
    /// Under [`EnrichedMass::Block`], the largest `|m_c| / m_I` a coupled
    /// block takes ([`Stepper::bound_block_mass`]); 0 keeps the lumped
    /// masses.
    block_limit: f64,
}

/// The accelerations `[[m, m_c], [m_c, m]]^-1 [f, g]` of a particle and its
/// enrichment coupled by the block enriched mass (`|m_c| < m`).
fn block_accelerations<const D: usize>(
    m: f64,
    mc: f64,
    f: &SVector<f64, D>,
    g: &SVector<f64, D>,
) -> (SVector<f64, D>, SVector<f64, D>) {
    let det = m * m - mc * mc;
    ((f * m - g * mc) / det, (g * m - f * mc) / det)
}

/// Determinant of a small square matrix (Gaussian elimination, partial pivoting).
pub fn determinant<const D: usize>(m: &SMatrix<f64, D, D>) -> f64 {
    let mut a = *m;
    let mut det = 1.0;
    for k in 0..D {
        let mut p = k;
        for i in k + 1..D {
            if a[(i, k)].abs() > a[(p, k)].abs() {
                p = i;
            }
        }
        if a[(p, k)] == 0.0 {
            return 0.0;
        }
        if p != k {
            a.swap_rows(p, k);
            det = -det;
        }
        det *= a[(k, k)];
        for i in k + 1..D {
            let f = a[(i, k)] / a[(k, k)];
            for j in k..D {
                a[(i, j)] -= f * a[(k, j)];
            }
        }
    }
    det
}

impl<'m, const D: usize> Stepper<'m, D>
where
    Dim: Dimension<D>,
{
    /// A stepper for `model` with step `dt`.
    pub fn new(model: &'m Model<D>, dt: f64) -> Self
    where
        Dim: Dimension<D>,
    {
        Self::scheduled(model, Schedule::uniform(dt))
    }

    /// A stepper for `model` taking the steps of `schedule`.
    pub fn scheduled(model: &'m Model<D>, schedule: Schedule) -> Self
    where
        Dim: Dimension<D>,
    {
        let dt = schedule.first;
        // The Cauchy stress is stored at every point for the Rankine check
        // only; the stability check computes it where it is met.
        let checks = model
            .fracture
            .as_ref()
            .is_some_and(|f| f.criterion == Some(crate::crack::rules::Criterion::Rankine));
        let stability = model
            .fracture
            .as_ref()
            .is_some_and(|f| f.criterion == Some(crate::crack::rules::Criterion::Stability));
        let damage = model
            .fracture
            .as_ref()
            .is_some_and(|f| matches!(f.damage, crate::material::damage::Damage::Mazars { .. }));
        let buffer = |on: bool| {
            if on {
                vec![SMatrix::zeros(); model.quadrature.len()]
            } else {
                Vec::new()
            }
        };
        let mut driven = vec![0u8; model.particles.len()];
        for p in &model.prescribed {
            driven[p.particle as usize] |= 1 << p.component;
        }
        Stepper {
            model,
            dt,
            schedule,
            driven,
            work: Workspace {
                pk1: vec![SMatrix::zeros(); model.quadrature.len()],
                cohesive: Vec::new(),
                cohesive_work: Vec::new(),
            },
            cauchy: buffer(checks || damage),
            strain: buffer(stability || damage),
            wants: (checks, stability),
            enrichment: Enrichment::default(),
            tips: None,
            frozen: Vec::new(),
            point_energies: vec![0.0; model.quadrature.len()],
            energy_of: None,
            keep_energies: true,
            profile: Profile::default(),
            comm: &SERIAL,
            partition: Partition::whole(model),
            halo: None,
            work_terms: Vec::new(),
            scatter: None,
            block_limit: 0.0,
        }
    }

    /// Bounds the coupling of [`EnrichedMass::Block`] so that the steps of
    /// the schedule stay stable where the lumped masses' critical step is
    /// `dt_critical`: a block `[[m, m_c], [m_c, m]]` with `|m_c| <= L m` is
    /// at least `(1 - L)` times its lumped diagonal, so the highest
    /// frequency grows at most by `1 / sqrt(1 - L)` and a step `dt` stays
    /// below the critical one while `L <= 1 - (dt / dt_critical)^2` (0.84
    /// at the fracture default `cfl = 0.4`), capped at [`BLOCK_CAP`].
    /// Without the call, or with a step at or above `dt_critical`, the
    /// lumped masses are kept.
    pub fn bound_block_mass(&mut self, dt_critical: f64) {
        let dt = self.schedule.first.max(self.schedule.then);
        let ratio = dt / dt_critical;
        // A NaN or infinite ratio (no critical step) keeps the lumped masses.
        self.block_limit = if ratio < 1.0 {
            (1.0 - ratio * ratio).min(BLOCK_CAP)
        } else {
            0.0
        };
    }

    /// Spreads the stress and force passes over the ranks of `comm`, each
    /// rank computing its range of `partition` and the ranges then
    /// exchanged (crate::par): the states of every rank stay bitwise
    /// those of one rank. Call before [`Stepper::initialize`] or
    /// [`Stepper::resume`].
    pub fn distribute(&mut self, comm: &'m dyn Comm, partition: Partition)
    where
        Dim: Dimension<D>,
    {
        assert_eq!(partition.ranks(), comm.size(), "one range per rank");
        // Without fracture nothing but the two passes reads other ranks'
        // entries: exchange the halo only. With fracture the crack passes
        // read the whole state: exchange whole ranges.
        self.halo =
            (comm.size() > 1 && self.model.fracture.is_none()).then(|| Halo::new(self.model, &partition, comm.rank()));
        if self.halo.is_some() {
            // Each rank sums its own entries: whole chunks only (par.rs).
            let aligned = |r: &Range<usize>, n: usize| r.start % crate::par::CHUNK == 0 || r.start == n;
            let (n, m) = (self.model.particles.len(), self.model.quadrature.len());
            assert!(
                partition.particles.iter().all(|r| aligned(r, n)) && partition.points.iter().all(|r| aligned(r, m)),
                "ranges of an elastic run on many ranks start at multiples of the reduction chunk"
            );
        }
        self.comm = comm;
        self.partition = partition;
    }

    /// Makes every rank's arrays whole (after halo exchanges only the
    /// rank's own entries and ghosts are): before a snapshot, a
    /// checkpoint or the final report. A no-op on one rank or with
    /// fracture (the arrays are whole after every step then).
    pub fn gather(&mut self, s: &mut State<D>)
    where
        Dim: Dimension<D>,
    {
        if self.halo.is_none() {
            return;
        }
        let since = Instant::now();
        let (comm, part) = (self.comm, &self.partition);
        let mut bytes = share(comm, &mut s.u, &part.particles)
            + share(comm, &mut s.v, &part.particles)
            + share(comm, &mut s.force, &part.particles)
            + share(comm, &mut self.work.pk1, &part.points);
        if self.energy_of.is_some() {
            bytes += share(comm, &mut self.point_energies, &part.points);
        }
        self.profile.add(Stage::Exchange, since, bytes);
    }

    /// The halo exchange of `u` (after the drift) or of the stresses
    /// (after the stress pass).
    fn halo_exchange(&mut self, s: &mut State<D>, stresses: bool)
    where
        Dim: Dimension<D>,
    {
        let Some(h) = &self.halo else {
            return;
        };
        let since = Instant::now();
        let bytes = if stresses {
            exchange(self.comm, &mut self.work.pk1, &h.points)
        } else {
            exchange(self.comm, &mut s.u, &h.particles)
        };
        self.profile.add(Stage::Exchange, since, bytes);
    }

    /// Sum of `f` over the particles (`particles`) or the points,
    /// bitwise the one-rank [`deterministic_sum`] on any rank count.
    fn sum(&self, particles: bool, f: impl Fn(usize) -> f64 + Sync) -> f64 {
        let (n, ranges) = self.entities(particles);
        if self.halo.is_some() {
            sum_over_ranks(self.comm, n, ranges, f)
        } else {
            deterministic_sum(n, f)
        }
    }

    /// Two sums in one pass: each component bitwise [`Stepper::sum`] of
    /// that component of `f`.
    fn sum2(&self, particles: bool, f: impl Fn(usize) -> SVector<f64, 2> + Sync) -> SVector<f64, 2> {
        let (n, ranges) = self.entities(particles);
        if self.halo.is_some() {
            vector_sum_over_ranks(self.comm, n, ranges, f)
        } else {
            deterministic_vector_sum(n, f)
        }
    }

    /// How many particles (`particles`) or points, and the ranks' ranges of them.
    fn entities(&self, particles: bool) -> (usize, &[Range<usize>]) {
        if particles {
            (self.model.particles.len(), &self.partition.particles)
        } else {
            (self.model.quadrature.len(), &self.partition.points)
        }
    }

    /// The range of points this rank computes.
    fn own_points(&self) -> Range<usize> {
        self.partition.points[self.comm.rank()].clone()
    }

    /// The range of particles this rank computes.
    fn own_particles(&self) -> Range<usize> {
        self.partition.particles[self.comm.rank()].clone()
    }

    /// Rebuilds the rows derived from the cracks.
    fn rebuild(&mut self, cracks: &crate::crack::Cracks<D>)
    where
        Dim: Dimension<D>,
    {
        let before = self.enrichment.cracks;
        self.enrichment.update(self.model, cracks);
        let tip_rule = self.model.fracture.as_ref().is_some_and(|f| f.grows_from_tips());
        self.tips = tip_rule.then(|| Tips::new(self.model, cracks));
        // Points only ever freeze, and only the points of the cracks added
        // since the last rebuild (appended, as the enrichment assumes) can
        // freeze now: flag those, or all when the rows were rebuilt anew.
        let n = self.model.quadrature.len();
        let from = if self.frozen.len() != n || before > cracks.list.len() {
            self.frozen = vec![false; n];
            0
        } else {
            before
        };
        let e = &self.enrichment;
        for (c, crack) in cracks.list.iter().enumerate().skip(from) {
            if crack.kind != crate::crack::CrackKind::Notch {
                for k in e.crack_offsets[c] as usize..e.crack_offsets[c + 1] as usize {
                    self.frozen[e.crack_point[k] as usize] = true;
                }
            }
        }
    }

    /// Whether the next stress passes keep each point's strain energy for
    /// [`Stepper::energy`] (default on). Off, an elastic step writes 8 bytes
    /// less per point and `energy` gathers the gradients again: the run loop
    /// turns it on only for the steps that end on a history row.
    pub fn keep_energies(&mut self, on: bool)
    where
        Dim: Dimension<D>,
    {
        self.keep_energies = on;
    }

    /// Time and bytes per stage of the steps taken so far.
    pub fn profile(&self) -> &Profile
    where
        Dim: Dimension<D>,
    {
        &self.profile
    }

    /// The counters, for the run loop's own stages (history, fragments, output).
    pub fn profile_mut(&mut self) -> &mut Profile
    where
        Dim: Dimension<D>,
    {
        &mut self.profile
    }

    /// The model.
    pub fn model(&self) -> &'m Model<D>
    where
        Dim: Dimension<D>,
    {
        self.model
    }

    /// The enrichment rows in use.
    pub fn enrichment(&self) -> &Enrichment<D>
    where
        Dim: Dimension<D>,
    {
        &self.enrichment
    }

    fn prescribed_velocity(&self, k: usize, t: f64) -> f64
    where
        Dim: Dimension<D>,
    {
        let p = &self.model.prescribed[k];
        p.velocity * self.model.time_functions[p.time_function].at(t)
    }

    /// Completes a fresh [`State::initial`]: cracks the notches, applies
    /// prescribed velocities at t = 0, computes the forces at t = 0 and
    /// records the initial energy.
    pub fn initialize(&mut self, s: &mut State<D>)
    where
        Dim: Dimension<D>,
    {
        if s.step == 0 && s.cracks.list.is_empty() && self.model.fracture.is_some() {
            seed_notches(self.model, &mut s.cracks);
        }
        self.rebuild(&s.cracks);
        for k in 0..self.model.prescribed.len() {
            let p = self.model.prescribed[k];
            s.v[p.particle as usize][p.component as usize] = self.prescribed_velocity(k, s.time);
        }
        self.compute_forces(s, false);
        let e = self.energy(s);
        s.initial_energy = self.staggered_kinetic(s) + e.strain;
    }

    /// Prepares a State read from a checkpoint: rebuilds the enrichment
    /// rows (derived from the cracks). The State carries its forces, so the
    /// next step continues bitwise as if never interrupted.
    pub fn resume(&mut self, s: &mut State<D>)
    where
        Dim: Dimension<D>,
    {
        self.rebuild(&s.cracks);
    }

    /// Pass 2 on the state's displacements; with `update`, the damage
    /// histories advance (once per step) and the dissipation is booked.
    fn stresses(&mut self, s: &mut State<D>, update: bool)
    where
        Dim: Dimension<D>,
    {
        let since = Instant::now();
        // On many ranks, this rank's share of the points' bytes.
        let bytes = share_of(
            self.stress_bytes(s, update),
            self.own_points().len(),
            self.model.quadrature.len(),
        );
        self.stresses_untimed(s, update);
        self.profile.add(Stage::Stress, since, bytes);
        self.share_points(s, update);
    }

    /// Bytes the stress pass streams: the rows, the displacements, and the
    /// point arrays it reads or writes (written ones twice).
    fn stress_bytes(&self, s: &State<D>, update: bool) -> usize
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        let q = &model.quadrature;
        let mut b = bytes_of(&q.rows.offsets)
            + bytes_of(&q.rows.index)
            + bytes_of(&q.rows.grad)
            + bytes_of(&s.u)
            + bytes_of(&s.damage)
            + 2 * bytes_of(&self.work.pk1)
            + bytes_of(&model.stiffness);
        if let Some((_, sc)) = &self.scatter {
            b += 2 * sc.buffer_bytes() + bytes_of(&q.weight);
        }
        if !s.cracks.list.is_empty() {
            let e = &self.enrichment;
            b += e.point_bytes() + bytes_of(&s.cracks.u);
        }
        if self.wants.0 {
            b += 2 * bytes_of(&self.cauchy);
        }
        let damage = update
            && model
                .fracture
                .as_ref()
                .is_some_and(|f| matches!(f.damage, crate::material::damage::Damage::Mazars { .. }));
        if damage {
            let f = model.fracture.as_ref().map_or(0, |f| bytes_of(&f.point_eps0));
            b += 2
                * (bytes_of(&s.kappa) + bytes_of(&s.damage_work) + bytes_of(&s.damage_driving) + bytes_of(&s.damage))
                + 2 * bytes_of(&self.point_energies)
                + bytes_of(&self.frozen)
                + bytes_of(&q.weight)
                + f;
            if self.wants.1 {
                b += 2 * bytes_of(&self.strain);
            }
        } else if self.keep_energies {
            b += 2 * bytes_of(&self.point_energies) + bytes_of(&q.weight);
        }
        b
    }

    fn stresses_untimed(&mut self, s: &mut State<D>, update: bool)
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        let enriched = (!s.cracks.list.is_empty()).then_some((&self.enrichment, s.cracks.u.as_slice()));
        let points = self.own_points();
        let cauchy = self.wants.0.then_some(self.cauchy.as_mut_slice());
        let mazars = match model.fracture.as_ref().map(|f| f.damage) {
            Some(crate::material::damage::Damage::Mazars { a, b, eps0, .. }) if update => Some(Mazars { a, b, eps0 }),
            _ => None,
        };
        let point_eps0 = model.fracture.as_ref().map_or(&[][..], |f| f.point_eps0.as_slice());
        let frozen = &self.frozen;
        let scatter = self.scatter.as_mut().map(|(_, sc)| sc);
        let Some(law) = mazars else {
            let energies = self.keep_energies.then_some(self.point_energies.as_mut_slice());
            let outputs = (self.work.pk1.as_mut_slice(), cauchy, energies);
            stress_pass_scattering(
                model,
                &s.u,
                enriched,
                &s.damage,
                outputs,
                Kinematics::Finite,
                points,
                scatter,
            );
            self.energy_of = self.keep_energies.then_some(s.time.to_bits());
            return;
        };
        let mat = model.material;
        let quadrature = &model.quadrature;
        let weights = &quadrature.weight;
        let u = &s.u;
        // One pass: strain, damage update, stress, (for the crack check)
        // the Cauchy stress and the strain, and with the scatter the
        // internal forces.
        let (want_cauchy, want_strain) = self.wants;
        let first = points.start;
        let r = points;
        let (chunk, starts, buffers) = blocks_of(scatter);
        let pieces = r.len().div_ceil(chunk);
        self.work.pk1[r.clone()]
            .par_chunks_mut(chunk)
            .zip(self.cauchy[r.clone()].par_chunks_mut(chunk))
            .zip(self.strain[r.clone()].par_chunks_mut(chunk))
            .zip(s.damage[r.clone()].par_chunks_mut(chunk))
            .zip(s.kappa[r.clone()].par_chunks_mut(chunk))
            .zip(s.damage_work[r.clone()].par_chunks_mut(chunk))
            .zip(s.damage_driving[r.clone()].par_chunks_mut(chunk))
            .zip(self.point_energies[r.clone()].par_chunks_mut(chunk))
            .zip(block_buffers(buffers, pieces))
            .enumerate()
            .for_each(
                |(b, ((((((((pk1, cauchy), strain), damage), kappa), work), driving), energies), mut buffer))| {
                    for j in 0..pk1.len() {
                        let q = first + b * chunk + j;
                        let mut h = displacement_gradient(model, u, q);
                        if let Some((en, ue)) = enriched {
                            h += en.gradient(ue, q);
                        }
                        let e = green_lagrange(&h);
                        let law = Mazars {
                            eps0: point_eps0[q],
                            ..law
                        };
                        let eff = law.equivalent(&e);
                        let scale = model.stiffness_at(q);
                        let density = mat.energy_density(&e);
                        let y = density * scale;
                        let (d, k, w, y_old) = (&mut damage[j], &mut kappa[j], &mut work[j], &mut driving[j]);
                        if eff > *k && !frozen[q] {
                            *k = eff;
                            let dn = law.damage(eff);
                            if dn > *d {
                                // Dissipation int Y dD, Y the undamaged energy density (trapezoidal).
                                *w += weights[q] * 0.5 * (y + *y_old) * (dn - *d);
                                *d = dn;
                            }
                        }
                        *y_old = y;
                        energies[j] = point_energy(weights[q], *d, scale, density);
                        let f = SMatrix::<f64, D, D>::identity() + h;
                        let p = f * mat.stress(&e) * ((1.0 - *d) * scale);
                        pk1[j] = p;
                        if want_cauchy {
                            cauchy[j] = p * f.transpose() / determinant(&f);
                        }
                        if want_strain {
                            strain[j] = e;
                        }
                        if let Some(buffer) = buffer.as_deref_mut() {
                            super::scatter::add(buffer, starts[b], quadrature, q, &p);
                        }
                    }
                },
            );
        self.energy_of = Some(s.time.to_bits());
    }

    /// After a stress pass on many ranks: every rank's points' results
    /// (those the pass wrote) to every rank.
    fn share_points(&mut self, s: &mut State<D>, update: bool)
    where
        Dim: Dimension<D>,
    {
        if self.comm.size() == 1 {
            return;
        }
        if self.halo.is_some() {
            self.halo_exchange(s, true);
            return;
        }
        let since = Instant::now();
        let damage = update
            && self
                .model
                .fracture
                .as_ref()
                .is_some_and(|f| matches!(f.damage, crate::material::damage::Damage::Mazars { .. }));
        let (want_cauchy, want_strain) = self.wants;
        let (comm, ranges) = (self.comm, &self.partition.points);
        let mut bytes = share(comm, &mut self.work.pk1, ranges);
        if want_cauchy {
            bytes += share(comm, &mut self.cauchy, ranges);
        }
        if damage {
            if want_strain {
                bytes += share(comm, &mut self.strain, ranges);
            }
            for a in [&mut s.damage, &mut s.kappa, &mut s.damage_work, &mut s.damage_driving] {
                bytes += share(comm, a, ranges);
            }
        }
        if damage || self.keep_energies {
            bytes += share(comm, &mut self.point_energies, ranges);
        }
        self.profile.add(Stage::Exchange, since, bytes);
    }

    /// Internal, cohesive and external forces at the state's time into
    /// `force` (and the enriched forces); with `kick`, also the second half
    /// kick `v += dt/2 f/m`. Cohesive histories advance only when `kick`.
    fn compute_forces(&mut self, s: &mut State<D>, kick: bool)
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        self.halo_exchange(s, false);
        if self.comm.size() == 1 {
            // One block per worker: the forces do not depend on the blocks.
            let blocks = rayon::current_num_threads();
            if self.scatter.as_ref().is_none_or(|(b, _)| *b != blocks) {
                let sc = Scatter::new(&model.quadrature, model.particles.len(), blocks);
                self.scatter = Some((blocks, sc));
            }
        } else {
            self.scatter = None;
        }
        self.stresses(s, kick);
        let mass = &model.particles.mass;
        let half = if kick { 0.5 * self.dt } else { 0.0 };
        let since = Instant::now();
        let pk1 = &self.work.pk1;
        let own = self.own_particles();
        let first = own.start;
        let scatter = self.scatter.as_ref().map(|(_, sc)| sc);
        s.force[own.clone()]
            .par_iter_mut()
            .zip(s.v[own.clone()].par_iter_mut())
            .zip(mass[own].par_iter())
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(j, ((f, v), &m))| {
                let i = first + j;
                *f = -match scatter {
                    Some(sc) => sc.force(&model.quadrature, pk1, i),
                    None => internal_force(model, pk1, i),
                };
                *v += *f * (half / m);
            });
        let t = &model.quadrature.by_particle;
        let rows = match scatter {
            // The buffers, the owners, and the rows of the shared particles.
            Some(sc) => {
                let shared = sc.shared_entries();
                sc.buffer_bytes()
                    + std::mem::size_of::<u32>() * mass.len()
                    + shared * (std::mem::size_of::<u32>() + std::mem::size_of::<SVector<f64, D>>())
                    + bytes_of(pk1) * shared / t.index.len().max(1)
            }
            None => bytes_of(&t.offsets) + bytes_of(&t.index) + bytes_of(&t.grad) + bytes_of(pk1),
        };
        let bytes = rows + 2 * bytes_of(&s.force) + 2 * bytes_of(&s.v) + bytes_of(mass);
        let bytes = share_of(bytes, self.own_particles().len(), mass.len());
        self.profile.add(Stage::Forces, since, bytes);
        if self.comm.size() > 1 && self.halo.is_none() {
            let t = Instant::now();
            let (comm, ranges) = (self.comm, &self.partition.particles);
            let bytes = share(comm, &mut s.force, ranges) + share(comm, &mut s.v, ranges);
            self.profile.add(Stage::Exchange, t, bytes);
        }
        let owned = self.own_particles();
        let whole = self.halo.is_none();
        for l in &model.loads {
            let i = l.particle as usize;
            if !whole && !owned.contains(&i) {
                continue;
            }
            let f = l.force * model.time_functions[l.time_function].at(s.time);
            s.force[i] += f;
            s.v[i] += f * (half / mass[i]);
        }
        if s.cracks.list.is_empty() {
            return;
        }
        let e = &self.enrichment;
        let c = &mut s.cracks;
        // The cohesive law at every point in parallel (each point reads
        // only its own history); with `kick`, the histories advance and the
        // work increments are summed in point order.
        let since = Instant::now();
        let per_point = &mut self.work.cohesive;
        let fracture = model.fracture.as_ref();
        if let Some(fr) = fracture {
            per_point.resize(c.points.len(), (SVector::zeros(), SVector::zeros(), 0.0));
            let (points, list, ue) = (&c.points, &c.list, &c.u);
            per_point
                .par_iter_mut()
                .with_min_len(MIN_LEN)
                .enumerate()
                .for_each(|(p, out)| {
                    let jump = e.jump(ue, p);
                    let pt = &points[p];
                    let n = list[pt.crack as usize].normal;
                    let mut dmax = pt.delta_max;
                    // Until it opens (beyond round-off), a new crack carries
                    // the traction it was born with (its last traction then).
                    let t = fr.law.traction_since_birth(
                        pt.strength,
                        pt.fracture_energy,
                        &jump,
                        &n,
                        &mut dmax,
                        &pt.traction,
                    );
                    *out = (jump, t, dmax);
                });
            if kick {
                let increments = &mut self.work.cohesive_work;
                increments.resize(c.points.len(), 0.0);
                c.points
                    .par_iter_mut()
                    .zip(increments.par_iter_mut())
                    .zip(per_point.par_iter())
                    .with_min_len(MIN_LEN)
                    .for_each(|((q, dw), &(jump, t, dmax))| {
                        // Trapezoidal in the tractions that acted: a point born at
                        // the end of the last step did not act in its first half kick.
                        let before = if q.acted { q.traction } else { SVector::zeros() };
                        *dw = q.weight * 0.5 * (t + before).dot(&(jump - q.jump));
                        q.work += *dw;
                        q.acted = true;
                        q.delta_max = dmax;
                        q.jump = jump;
                        q.traction = t;
                    });
                let mut work = 0.0;
                for dw in increments.iter() {
                    work += dw;
                }
                c.cohesive_work += work;
            }
        }
        let bytes = 2 * bytes_of(&c.points)
            + bytes_of(&c.u)
            + 2 * bytes_of(&self.work.cohesive)
            + if kick {
                2 * bytes_of(&self.work.cohesive_work)
            } else {
                0
            }
            + bytes_of(&e.jump_offsets)
            + bytes_of(&e.jump_crack)
            + bytes_of(&e.jump_coef);
        self.profile.add(Stage::Cohesive, since, bytes);
        // Per enrichment, in parallel: the enriched internal force
        // -sum_q P_q psi V_q grad N_I, the cohesive tractions in point order
        // (as a scatter over the points would add them), and with `kick`
        // the half kick.
        let since = Instant::now();
        let per_point = fracture.map(|_| self.work.cohesive.as_slice());
        let list = &c.list;
        // On many ranks each computes a range of the cracks, balanced by
        // their entries (the same cut on every rank), then they exchange.
        let (ranks, rank) = (self.comm.size(), self.comm.rank());
        let cuts = (ranks > 1).then(|| {
            crate::par::balanced(list.len(), ranks, 1, |k| {
                (e.crack_offsets[k + 1] - e.crack_offsets[k]) as usize
                    + (e.jump_by_crack_offsets[k + 1] - e.jump_by_crack_offsets[k]) as usize
                    + 1
            })
        });
        let own = cuts.as_ref().map_or(0..list.len(), |r| r[rank].clone());
        let first = own.start;
        c.force[own.clone()]
            .par_iter_mut()
            .zip(c.v[own.clone()].par_iter_mut())
            .enumerate()
            .for_each(|(j, (f, v))| {
                let k = first + j;
                let mut acc = SVector::<f64, D>::zeros();
                for j in e.crack_offsets[k] as usize..e.crack_offsets[k + 1] as usize {
                    acc += pk1[e.crack_point[j] as usize] * e.crack_grad[j];
                }
                *f = -acc;
                if let Some(law) = per_point {
                    for j in e.jump_by_crack_offsets[k] as usize..e.jump_by_crack_offsets[k + 1] as usize {
                        *f -= law[e.jump_by_crack_point[j] as usize].1 * e.jump_by_crack_coef[j];
                    }
                }
                if kick {
                    *v += *f * (half / mass[list[k].particle as usize]);
                }
            });
        let bytes = bytes_of(&e.crack_offsets)
            + bytes_of(&e.crack_point)
            + bytes_of(&e.crack_grad)
            + bytes_of(&e.jump_by_crack_offsets)
            + bytes_of(&e.jump_by_crack_point)
            + bytes_of(&e.jump_by_crack_coef)
            + 2 * bytes_of(&c.force)
            + if kick { 2 * bytes_of(&c.v) } else { 0 };
        let bytes = share_of(bytes, own.len(), list.len());
        self.profile.add(Stage::Enriched, since, bytes);
        if let Some(cuts) = cuts {
            let since = Instant::now();
            let mut bytes = crate::par::share(self.comm, &mut c.force, &cuts);
            if kick {
                bytes += crate::par::share(self.comm, &mut c.v, &cuts);
            }
            self.profile.add(Stage::Exchange, since, bytes);
        }
        if kick {
            self.block_kick(s, half);
        }
    }

    /// The coupling mass `m_c` of enrichment `k` where
    /// [`EnrichedMass::Block`] couples it with its particle: the particle
    /// holds that enrichment only and none of its components is
    /// prescribed; `m_c` is clamped to `block_limit m_I` in size
    /// ([`Stepper::bound_block_mass`]: a crack leaving little of the
    /// support's weight on its far side would else make the block near
    /// singular and its frequency unbounded). `None`: the lumped masses.
    fn coupling(&self, s: &State<D>, k: usize) -> Option<f64> {
        let fr = self.model.fracture.as_ref()?;
        if fr.enriched_mass != EnrichedMass::Block || self.block_limit <= 0.0 {
            return None;
        }
        let i = s.cracks.list[k].particle as usize;
        let mc = *self.enrichment.momentum_mass.get(k)?;
        let m = self.model.particles.mass[i];
        let limit = self.block_limit * m;
        (s.cracks.count[i] == 1 && self.driven[i] == 0).then_some(mc.clamp(-limit, limit))
    }

    /// Under the block mass, turns the lumped half kicks `half f / m` just
    /// given to each coupled particle and enrichment into the block's
    /// `half M^-1 [f, f~]` (in enrichment order; every rank holds all the
    /// forces and velocities here, so all compute the same).
    fn block_kick(&self, s: &mut State<D>, half: f64) {
        if half == 0.0 || self.block_limit <= 0.0 || s.cracks.list.is_empty() {
            return;
        }
        let mass = &self.model.particles.mass;
        for k in 0..s.cracks.list.len() {
            if let Some(mc) = self.coupling(s, k) {
                let i = s.cracks.list[k].particle as usize;
                let (m, f, g) = (mass[i], s.force[i], s.cracks.force[k]);
                let (a, b) = block_accelerations(m, mc, &f, &g);
                s.v[i] += (a - f / m) * half;
                s.cracks.v[k] += (b - g / m) * half;
            }
        }
    }

    /// One step, of the schedule's length at the state's step.
    pub fn step(&mut self, s: &mut State<D>)
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        let mass = &model.particles.mass;
        let tfs = &model.time_functions;
        self.dt = self.schedule.dt(s.step);
        let (dt, half) = (self.dt, 0.5 * self.dt);
        let (t0, th) = (s.time, s.time + half);
        let t1 = self.schedule.time(s.step + 1);

        // Pass 1: kick + drift (of the rank's own particles when only
        // the halo is exchanged, else of all; with cracks only the latter).
        self.block_kick(s, half);
        let since = Instant::now();
        let whole = self.halo.is_none();
        let own = if whole { 0..mass.len() } else { self.own_particles() };
        s.v[own.clone()]
            .par_iter_mut()
            .zip(s.u[own.clone()].par_iter_mut())
            .zip(s.force[own.clone()].par_iter())
            .zip(mass[own.clone()].par_iter())
            .with_min_len(MIN_LEN)
            .for_each(|(((v, u), f), &m)| {
                *v += f * (half / m);
                *u += *v * dt;
            });
        let c = &mut s.cracks;
        c.v.par_iter_mut()
            .zip(c.u.par_iter_mut())
            .zip(c.force.par_iter())
            .zip(c.list.par_iter())
            .with_min_len(MIN_LEN)
            .for_each(|(((v, u), f), crack)| {
                *v += f * (half / mass[crack.particle as usize]);
                *u += *v * dt;
            });
        // Prescribed velocities at t + dt/2; the reaction of the first half
        // kick enters the external work (trapezoidal rule on dt v_half . g).
        // The work's terms are summed in this order at the end of the step
        // (on many ranks each by its particle's owner, the others adding 0).
        let (np, nl) = (model.prescribed.len(), model.loads.len());
        // (A buffer kept between steps: no allocation on the step's path.)
        let mut terms = std::mem::take(&mut self.work_terms);
        terms.clear();
        terms.resize(2 * np + nl, 0.0);
        for k in 0..np {
            let p = model.prescribed[k];
            let (i, c) = (p.particle as usize, p.component as usize);
            if !own.contains(&i) {
                continue;
            }
            let vbc = self.prescribed_velocity(k, th);
            let v_free = s.v[i][c];
            let v_n = v_free - half * s.force[i][c] / mass[i];
            let reaction = mass[i] * (vbc - v_n) / half - s.force[i][c];
            s.u[i][c] += dt * (vbc - v_free);
            s.v[i][c] = vbc;
            terms[k] = half * vbc * reaction;
        }
        for (j, l) in model.loads.iter().enumerate() {
            if !own.contains(&(l.particle as usize)) {
                continue;
            }
            let factor = 0.5 * (tfs[l.time_function].at(t0) + tfs[l.time_function].at(t1));
            terms[np + j] = dt * factor * l.force.dot(&s.v[l.particle as usize]);
        }
        let c = &s.cracks;
        let bytes = 2 * (bytes_of(&s.v) + bytes_of(&s.u) + bytes_of(&c.v) + bytes_of(&c.u))
            + bytes_of(&s.force)
            + bytes_of(&c.force)
            + bytes_of(mass);
        let bytes = share_of(bytes, own.len(), mass.len());
        self.profile.add(Stage::KickDrift, since, bytes);

        // Passes 2 and 3 at the new time.
        s.time = t1;
        self.compute_forces(s, true);
        for k in 0..np {
            let p = model.prescribed[k];
            let (i, c) = (p.particle as usize, p.component as usize);
            if !own.contains(&i) {
                continue;
            }
            let v_half = self.prescribed_velocity(k, th);
            let vbc = self.prescribed_velocity(k, t1);
            let reaction = mass[i] * (vbc - v_half) / half - s.force[i][c];
            s.v[i][c] = vbc;
            terms[np + nl + k] = half * v_half * reaction;
        }
        if !whole {
            self.comm.sum_owned(&mut terms);
        }
        let mut work = 0.0;
        for t in &terms {
            work += t;
        }
        s.external_work += work;
        self.work_terms = terms;
        s.step += 1;

        // Crack check on the new stresses.
        if let Some(fr) = &model.fracture {
            if let Some(criterion) = fr.criterion {
                let since = Instant::now();
                // The Cauchy stress at a point: stored by the stress pass
                // (Rankine reads it everywhere), else from the point's
                // stress and gradient, as that pass would have stored it.
                let (stored, pk1, u, en) = (
                    self.wants.0.then_some(self.cauchy.as_slice()),
                    &self.work.pk1,
                    &s.u,
                    (!s.cracks.list.is_empty()).then_some((&self.enrichment, s.cracks.u.as_slice())),
                );
                let cauchy_at = |q: usize| match stored {
                    Some(c) => c[q],
                    None => {
                        let mut h = displacement_gradient(model, u, q);
                        if let Some((e, ue)) = en {
                            h += e.gradient(ue, q);
                        }
                        let f = SMatrix::<f64, D, D>::identity() + h;
                        pk1[q] * f.transpose() / determinant(&f)
                    }
                };
                // On many ranks each checks its own particles; the
                // candidates are gathered in particle order.
                let own = self.own_particles();
                let found = candidates(
                    model,
                    criterion,
                    &fr.strength,
                    cauchy_at,
                    &self.strain,
                    &mut s.kappa_particle,
                    &s.cracks,
                    self.tips.as_ref(),
                    own,
                );
                let t = &model.quadrature.by_particle;
                let mut bytes = bytes_of(&t.offsets)
                    + bytes_of(&t.index)
                    + bytes_of(&model.quadrature.kernel_by_particle)
                    + if self.wants.0 { bytes_of(&self.cauchy) } else { 0 }
                    + 2 * bytes_of(&s.kappa_particle);
                if self.wants.1 {
                    bytes += bytes_of(&self.strain);
                }
                let bytes = share_of(bytes, self.own_particles().len(), model.particles.len());
                self.profile.add(Stage::CrackCheck, since, bytes);
                let found = if self.comm.size() > 1 {
                    let since = Instant::now();
                    let ranges = &self.partition.particles;
                    let mut bytes = share(self.comm, &mut s.kappa_particle, ranges);
                    let (found, b) = gather_candidates(self.comm, &found);
                    bytes += b;
                    self.profile.add(Stage::Exchange, since, bytes);
                    found
                } else {
                    found
                };
                let since = Instant::now();
                if !found.is_empty() {
                    let accepted = apply_rules(model, &s.cracks, found, s.time);
                    if !accepted.is_empty() {
                        let born_from = s.cracks.points.len();
                        for (c, kind, point) in accepted {
                            let (i, n, traction) = (c.particle, c.normal, c.traction);
                            // An earlier crack of this step may have cut its support.
                            if s.cracks.can_crack(i) {
                                // The law starts from the stress on the plane, at most the strength.
                                // (For the stability criterion the bulk may already
                                // have softened: start from the traction then.)
                                let sc = fr.strength[i].min(traction.norm()).max(0.1 * fr.strength[i]);
                                let t = traction * (sc / traction.norm().max(sc));
                                // Crack segments are 2D; a 3D model has no
                                // fracture (the case reader refuses it).
                                if let Some((model, cracks, [point, n, t])) =
                                    Dim::two::<InsertArgs>((model, &mut s.cracks, [point, n, t]))
                                {
                                    insert(model, cracks, i, point, n, s.time, kind, sc, fr.fracture_energy[i], t);
                                }
                            }
                        }
                        self.rebuild(&s.cracks);
                        // A new point may lie where the enrichments of
                        // cracks already there open the body (the support
                        // of a notch tip's or a crack's particle reaches
                        // past its end): its work counts from the jump it
                        // is born on, not from zero.
                        let c = &mut s.cracks;
                        for p in born_from..c.points.len() {
                            c.points[p].jump = self.enrichment.jump(&c.u, p);
                        }
                    }
                    // What the rebuild wrote: the point-major rows it
                    // merged, the jump rows and their crack-major copy
                    // (redone at every insertion).
                    let e = &self.enrichment;
                    let bytes = e.point_bytes_written()
                        + bytes_of(&e.jump_offsets)
                        + bytes_of(&e.jump_crack)
                        + bytes_of(&e.jump_coef)
                        + bytes_of(&e.jump_by_crack_point)
                        + bytes_of(&e.jump_by_crack_coef);
                    self.profile.add(Stage::Insertion, since, bytes);
                }
            }
        }
    }

    /// Displacement gradient at point `q`, enriched part included (the
    /// state's cracks must be those of the current enrichment rows).
    #[inline]
    pub fn gradient(&self, s: &State<D>, q: usize) -> SMatrix<f64, D, D>
    where
        Dim: Dimension<D>,
    {
        let mut h = displacement_gradient(self.model, &s.u, q);
        if !s.cracks.list.is_empty() {
            h += self.enrichment.gradient(&s.cracks.u, q);
        }
        h
    }

    /// Energies of the state (the bulk part from the last stress pass when
    /// it saw this state, else by [`Stepper::strain_energy_recomputed`]).
    /// The strain energy includes the recoverable part of the cohesive
    /// tractions; `dissipated` is the rest of the cohesive work.
    pub fn energy(&self, s: &State<D>) -> Energy
    where
        Dim: Dimension<D>,
    {
        let c = &s.cracks;
        let (kinetic, staggered) = self.kinetic_energies(s);
        let (bulk, dissipated_damage) = if self.keeps_energies_of(s) {
            let sums = self.sum2(false, |k| SVector::from([self.point_energies[k], s.damage_work[k]]));
            (sums[0], sums[1])
        } else {
            (self.strain_energy_recomputed(s), self.sum(false, |k| s.damage_work[k]))
        };
        let recoverable = c.recoverable();
        let strain = bulk + recoverable;
        let dissipated_cohesive = c.cohesive_work - recoverable;
        let dissipated = dissipated_damage + dissipated_cohesive;
        let total = kinetic + strain + dissipated;
        let scale = [kinetic, strain, s.initial_energy, s.external_work.abs(), dissipated]
            .into_iter()
            .fold(0.0, f64::max);
        let imbalance = (staggered + strain + dissipated - s.initial_energy - s.external_work).abs();
        Energy {
            kinetic,
            strain,
            external_work: s.external_work,
            dissipated,
            dissipated_cohesive,
            dissipated_damage,
            total,
            balance_error: if scale > 0.0 { imbalance / scale } else { 0.0 },
            drift: if scale > 0.0 {
                (total - s.initial_energy - s.external_work).abs() / scale
            } else {
                0.0
            },
        }
    }

    /// The kinetic energy the central-difference step conserves with the
    /// strain energy: `1/2 v(n - 1/2) . M v(n + 1/2)`, the half-step
    /// velocities on either side of the state (`v(n) -+ dt/2 a(n)`, with
    /// the steps before and after it; a prescribed component has no
    /// acceleration of its own). For a linear elastic body the step keeps
    /// it plus the strain energy exactly, where `1/2 v(n) . M v(n)`
    /// oscillates by `O((omega dt)^2)` with the waves; the energy balance
    /// ([`Energy::balance_error`]) is taken with it (docs/decisions.md).
    pub fn staggered_kinetic(&self, s: &State<D>) -> f64
    where
        Dim: Dimension<D>,
    {
        self.kinetic_energies(s).1
    }

    /// The kinetic energy `1/2 v . M v` and [`Stepper::staggered_kinetic`]
    /// in one pass over the particles and one over the enrichments (each
    /// summed in the order it would be alone).
    fn kinetic_energies(&self, s: &State<D>) -> (f64, f64)
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        let mass = &model.particles.mass;
        let n = s.step;
        let after = self.schedule.dt(n);
        let before = if n == 0 { after } else { self.schedule.dt(n - 1) };
        let product = |m: f64, v: &SVector<f64, D>, f: &SVector<f64, D>, driven: u8| {
            let mut e = 0.0;
            for c in 0..D {
                let a = if driven >> c & 1 == 1 { 0.0 } else { f[c] / m };
                e += (v[c] - 0.5 * before * a) * (v[c] + 0.5 * after * a);
            }
            0.5 * m * e
        };
        let both = |m: f64, v: &SVector<f64, D>, f: &SVector<f64, D>, driven: u8| {
            SVector::from([0.5 * m * v.norm_squared(), product(m, v, f, driven)])
        };
        let standard = self.sum2(true, |i| both(mass[i], &s.v[i], &s.force[i], self.driven[i]));
        let c = &s.cracks;
        // Sums of f64 start from -0.0.
        let enriched = (0..c.list.len()).fold(SVector::from([-0.0, -0.0]), |acc, k| {
            acc + both(mass[c.list[k].particle as usize], &c.v[k], &c.force[k], 0)
        });
        // Under the block mass, each coupled pair's block forms less the
        // lumped ones summed above: `m_c v . v~`, and the staggered form
        // with the block's accelerations.
        let coupled = (0..c.list.len()).fold(SVector::from([-0.0, -0.0]), |acc, k| {
            let Some(mc) = self.coupling(s, k) else {
                return acc;
            };
            let i = c.list[k].particle as usize;
            let (m, v, w, f, g) = (mass[i], &s.v[i], &c.v[k], &s.force[i], &c.force[k]);
            let (a, b) = block_accelerations(m, mc, f, g);
            let (lo, hi) = (0.5 * before, 0.5 * after);
            let block = 0.5
                * (m * (v - a * lo).dot(&(v + a * hi))
                    + m * (w - b * lo).dot(&(w + b * hi))
                    + mc * ((v - a * lo).dot(&(w + b * hi)) + (w - b * lo).dot(&(v + a * hi))));
            acc + SVector::from([mc * v.dot(w), block - product(m, v, f, 0) - product(m, w, g, 0)])
        });
        let sum = standard + enriched + coupled;
        (sum[0], sum[1])
    }

    /// The bulk strain energy the last stress pass kept for this state, or
    /// `None` when that pass did not keep its point energies
    /// ([`Stepper::keep_energies`]) or saw another state.
    pub fn stored_strain_energy(&self, s: &State<D>) -> Option<f64>
    where
        Dim: Dimension<D>,
    {
        self.keeps_energies_of(s)
            .then(|| self.sum(false, |k| self.point_energies[k]))
    }

    /// Whether the last stress pass kept its point energies for this state.
    fn keeps_energies_of(&self, s: &State<D>) -> bool
    where
        Dim: Dimension<D>,
    {
        self.energy_of == Some(s.time.to_bits())
    }

    /// Bulk strain energy of the state by a pass over the points that
    /// gathers the gradients again (what [`Stepper::energy`] does when the
    /// last stress pass was not on this state: after a resume, or before
    /// any pass).
    pub fn strain_energy_recomputed(&self, s: &State<D>) -> f64
    where
        Dim: Dimension<D>,
    {
        let model = self.model;
        let q = &model.quadrature;
        self.sum(false, |k| {
            let e = green_lagrange(&self.gradient(s, k));
            point_energy(
                q.weight[k],
                s.damage[k],
                model.stiffness_at(k),
                model.material.energy_density(&e),
            )
        })
    }

    /// Linear momentum of the velocity field, `int rho v dV = sum_I m_I v_I
    /// + sum_c m_c v~_c` with the enriched degrees of freedom's momentum
    /// coefficients `m_c = int rho psi_c N_I dV` (kg m/s per m in 2D). The
    /// lumped scheme conserves the first sum exactly (the gradients sum to
    /// zero); the second is what the lumping of the enriched mass leaves out
    /// of that balance (see [`Stepper::standard_momentum`]).
    pub fn momentum(&self, s: &State<D>) -> SVector<f64, D>
    where
        Dim: Dimension<D>,
    {
        let m = &self.enrichment.momentum_mass;
        let enriched = (0..s.cracks.v.len().min(m.len())).fold(SVector::zeros(), |acc, k| acc + s.cracks.v[k] * m[k]);
        self.standard_momentum(s) + enriched
    }

    /// `sum_I m_I v_I` over the standard degrees of freedom (kg m/s per m in
    /// 2D): conserved to round-off without external forces.
    pub fn standard_momentum(&self, s: &State<D>) -> SVector<f64, D>
    where
        Dim: Dimension<D>,
    {
        let mass = &self.model.particles.mass;
        if self.halo.is_some() {
            return vector_sum_over_ranks(self.comm, mass.len(), &self.partition.particles, |i| s.v[i] * mass[i]);
        }
        deterministic_vector_sum(mass.len(), |i| s.v[i] * mass[i])
    }
}

#[cfg(test)]
mod tests {
    use super::{determinant, green_lagrange, point_energy, share_of, State, Stepper};
    use crate::crack::test_plate::{crack_at, nearest, origin, plate, plate_case, plate_with};
    use crate::crack::CrackKind;
    use nalgebra::{Matrix2, Matrix3, SVector, Vector2};

    /// Elimination with row swaps against the cofactor expansion: a zero
    /// first pivot (a swap, one sign change), a zero below the diagonal
    /// (a pivot that must not be taken), a negative determinant, a 3 x 3
    /// needing two swaps and a singular matrix.
    #[test]
    fn the_determinant_is_the_cofactor_expansion_with_any_pivots() {
        let cofactor2 = |m: &Matrix2<f64>| m[(0, 0)] * m[(1, 1)] - m[(0, 1)] * m[(1, 0)];
        for m in [
            Matrix2::new(0.0, 2.0, 3.0, 4.0),
            Matrix2::new(1.0, 2.0, 0.0, 3.0),
            Matrix2::new(2.0, 7.0, 5.0, 3.0),
            Matrix2::new(-1.5, 0.25, 4.0, 0.5),
        ] {
            let d = determinant(&m);
            assert!((d - cofactor2(&m)).abs() <= 1e-14 * d.abs().max(1.0), "{m}: {d}");
        }
        let cofactor3 = |m: &Matrix3<f64>| {
            m[(0, 0)] * (m[(1, 1)] * m[(2, 2)] - m[(1, 2)] * m[(2, 1)])
                - m[(0, 1)] * (m[(1, 0)] * m[(2, 2)] - m[(1, 2)] * m[(2, 0)])
                + m[(0, 2)] * (m[(1, 0)] * m[(2, 1)] - m[(1, 1)] * m[(2, 0)])
        };
        for m in [
            Matrix3::new(0.0, 1.0, 2.0, 0.5, 0.0, 3.0, 4.0, 1.0, 0.0),
            Matrix3::new(2.0, -1.0, 0.5, 1.0, 3.0, -2.0, 0.25, 4.0, 1.0),
            Matrix3::new(1.0, 2.0, 3.0, 0.0, 0.0, 5.0, 0.0, 7.0, 1.0),
        ] {
            let d = determinant(&m);
            assert!((d - cofactor3(&m)).abs() <= 1e-13 * d.abs().max(1.0), "{m}: {d}");
        }
        assert_eq!(
            determinant(&Matrix3::new(1.0, 2.0, 3.0, 2.0, 4.0, 6.0, 0.0, 1.0, 1.0)),
            0.0
        );
        assert_eq!(determinant(&Matrix2::new(0.0, 1.0, 0.0, 2.0)), 0.0);
    }

    /// `E = (F^T F - I) / 2` with `F = I + H`, for a gradient that is
    /// neither symmetric nor small.
    #[test]
    fn the_green_lagrange_strain_is_half_of_the_right_cauchy_green_less_one() {
        let h = Matrix2::new(0.3, -0.2, 0.7, 0.1);
        let f = Matrix2::identity() + h;
        let expected = (f.transpose() * f - Matrix2::identity()) * 0.5;
        assert!((green_lagrange(&h) - expected).abs().max() < 1e-15);
    }

    #[test]
    fn a_point_energy_is_volume_times_intact_fraction_times_stiffness_times_density() {
        assert_eq!(point_energy(2.0, 0.25, 3.0, 5.0), 22.5);
        assert_eq!(point_energy(2.0, 1.0, 3.0, 5.0), 0.0);
    }

    /// A rank's share of a pass's bytes: the whole when it owns all, else
    /// rounded down, without overflow for large arrays.
    #[test]
    fn a_share_of_bytes_is_proportional_to_what_a_rank_owns() {
        assert_eq!(share_of(1000, 3, 10), 300);
        assert_eq!(share_of(7, 1, 3), 2);
        assert_eq!(share_of(7, 2, 3), 4);
        assert_eq!(share_of(1000, 0, 10), 0);
        assert_eq!(share_of(1000, 10, 10), 1000);
        assert_eq!(share_of(1000, 0, 0), 1000);
        assert_eq!(share_of(usize::MAX / 2, 1, 2), usize::MAX / 4);
    }

    /// MLS reproduces a linear displacement field: at every point the
    /// gathered gradient is the field's (a non-symmetric one, so that a
    /// transposed gather fails).
    #[test]
    fn the_displacement_gradient_of_a_linear_field_is_exact_at_every_point() {
        let model = plate();
        let a = Matrix2::new(1e-3, 4e-4, -2e-4, 3e-3);
        let u: Vec<_> = model.particles.position.iter().map(|x| a * x).collect();
        let stepper = Stepper::new(&model, 1e-9);
        let mut s = State::initial(&model);
        s.u = u;
        for q in 0..model.quadrature.len() {
            let h = stepper.gradient(&s, q);
            assert!((h - a).abs().max() < 1e-11, "point {q}: {h}");
        }
    }

    /// A crack with normal x through the particle nearest the plate's
    /// middle (a nucleation, with the enrichments of the supports it cuts).
    fn crack_the_middle(model: &crate::model::Model<2>, cracks: &mut crate::crack::Cracks<2>) {
        let p = nearest(model, origin(model) + Vector2::new(1e-3, 5e-4), |_| true);
        crack_at(
            model,
            cracks,
            p,
            model.particles.position[p],
            Vector2::new(1.0, 0.0),
            CrackKind::Nucleation,
        );
    }

    /// The plate with one crack across it and every enriched degree of
    /// freedom given its own displacement, velocity and force; particles
    /// moving with their own velocities and forces.
    fn moving_cracked_plate() -> (crate::model::Model<2>, State<2>) {
        let model = plate_with(
            "",
            "criterion = \"rankine\"",
            "[[boundary]]\nregion = { edge = \"left\" }\nvelocity = { x = 0.5 }\n\
             [[boundary]]\nregion = { edge = \"bottom\" }\nvelocity = { y = -0.2 }\n",
        );
        // Prescribed components along x and along y.
        assert!(model.prescribed.iter().any(|p| p.component == 0));
        assert!(model.prescribed.iter().any(|p| p.component == 1));
        let mut s = State::initial(&model);
        crack_the_middle(&model, &mut s.cracks);
        assert!(!s.cracks.list.is_empty());
        for (i, x) in model.particles.position.iter().enumerate() {
            s.v[i] = Vector2::new(2.0 + 1e3 * x[1], -1.0 + 5e2 * x[0]);
            s.force[i] = Vector2::new(30.0 * (i % 7) as f64, -20.0 * (i % 5) as f64);
        }
        for k in 0..s.cracks.v.len() {
            s.cracks.v[k] = Vector2::new(0.3 + 0.1 * k as f64, -0.2);
            s.cracks.force[k] = Vector2::new(-10.0, 20.0 * (k + 1) as f64);
            s.cracks.u[k] = Vector2::new(1e-7 * (k % 3) as f64, -2e-7);
        }
        (model, s)
    }

    /// The kinetic energies and momenta of a moving cracked plate against
    /// sums written out here: `1/2 m v.v` and the staggered
    /// `1/2 m (v - dt_before a / 2).(v + dt_after a / 2)` (no acceleration
    /// along a prescribed component; the enriched degrees of freedom with
    /// their particle's mass), after the step changes, and the momentum
    /// with the enriched momentum masses.
    #[test]
    fn kinetic_energies_and_momenta_are_the_sums_over_every_degree_of_freedom() {
        let (model, mut s) = moving_cracked_plate();
        let mass = &model.particles.mass;
        let schedule = super::Schedule {
            first: 2e-9,
            first_steps: 3,
            then: 5e-9,
        };
        let mut stepper = Stepper::scheduled(&model, schedule);
        stepper.rebuild(&s.cracks);
        let mut driven = vec![[false; 2]; model.particles.len()];
        for p in &model.prescribed {
            driven[p.particle as usize][p.component as usize] = true;
        }
        for step in [0u64, 2, 3, 4] {
            s.step = step;
            let after = schedule.dt(step);
            let before = if step == 0 { after } else { schedule.dt(step - 1) };
            let staggered = |m: f64, v: &Vector2<f64>, f: &Vector2<f64>, fixed: [bool; 2]| {
                (0..2)
                    .map(|c| {
                        let a = if fixed[c] { 0.0 } else { f[c] / m };
                        0.5 * m * (v[c] - 0.5 * before * a) * (v[c] + 0.5 * after * a)
                    })
                    .sum::<f64>()
            };
            let (mut kinetic, mut stag) = (0.0, 0.0);
            for i in 0..model.particles.len() {
                kinetic += 0.5 * mass[i] * s.v[i].norm_squared();
                stag += staggered(mass[i], &s.v[i], &s.force[i], driven[i]);
            }
            for (k, crack) in s.cracks.list.iter().enumerate() {
                let m = mass[crack.particle as usize];
                kinetic += 0.5 * m * s.cracks.v[k].norm_squared();
                stag += staggered(m, &s.cracks.v[k], &s.cracks.force[k], [false; 2]);
            }
            let (k, st) = stepper.kinetic_energies(&s);
            assert!(
                (k - kinetic).abs() <= 1e-12 * kinetic,
                "step {step}: {k} against {kinetic}"
            );
            assert!((st - stag).abs() <= 1e-12 * stag, "step {step}: {st} against {stag}");
            assert!((stepper.staggered_kinetic(&s) - st).abs() <= 1e-12 * st);
            assert!((st - k).abs() > 1e-6 * k, "step {step}: the forces must matter");
        }
        let mut standard = SVector::<f64, 2>::zeros();
        for i in 0..model.particles.len() {
            standard += s.v[i] * mass[i];
        }
        let m = &stepper.enrichment.momentum_mass;
        assert_eq!(m.len(), s.cracks.v.len());
        let mut enriched = SVector::<f64, 2>::zeros();
        for k in 0..m.len() {
            enriched += s.cracks.v[k] * m[k];
        }
        assert!(enriched.norm() > 1e-9 * standard.norm(), "{enriched}");
        assert!((stepper.standard_momentum(&s) - standard).norm() <= 1e-12 * standard.norm());
        let total = standard + enriched;
        assert!((stepper.momentum(&s) - total).norm() <= 1e-12 * total.norm());
    }

    /// The energy account of a state with made-up histories: the strain
    /// energy is the bulk's plus what the cohesive tractions store, the
    /// dissipation the damage work plus the cohesive work less that, the
    /// balance and drift relative to the largest of the terms; the same
    /// from the kept point energies as recomputed.
    /// A body at rest, unstrained, with no work: every term is zero, and so
    /// are the balance error and the drift (not 0 / 0).
    #[test]
    fn the_energy_account_of_a_body_at_rest_is_zero() {
        let model = plate();
        let stepper = Stepper::new(&model, 1e-9);
        let mut s = State::initial(&model);
        s.v.iter_mut().for_each(|v| *v = Vector2::zeros());
        let e = stepper.energy(&s);
        assert_eq!((e.kinetic, e.strain, e.dissipated, e.total), (0.0, 0.0, 0.0, 0.0));
        assert_eq!((e.balance_error, e.drift), (0.0, 0.0));
    }

    #[test]
    fn the_energy_account_adds_bulk_cohesive_and_damage_terms() {
        let (model, mut s) = moving_cracked_plate();
        let mut stepper = Stepper::new(&model, 1e-9);
        stepper.rebuild(&s.cracks);
        // The enriched displacements open the crack: the strain gathers
        // them (a pass that left them out would disagree below).
        assert!(s.cracks.u.iter().any(|u| u.norm() > 0.0));
        let a = Matrix2::new(1e-3, 4e-4, -2e-4, 3e-3);
        for (i, x) in model.particles.position.iter().enumerate() {
            s.u[i] = a * x;
        }
        for (k, w) in s.damage_work.iter_mut().enumerate() {
            *w = 1e-6 * (k % 3) as f64;
        }
        for (k, p) in s.cracks.points.iter_mut().enumerate() {
            p.jump = Vector2::new(1e-7, 2e-8 * k as f64);
            p.traction = Vector2::new(1e8, -3e7);
        }
        s.cracks.cohesive_work = 5.0 * s.cracks.recoverable();
        s.initial_energy = 3.0;
        s.external_work = -0.5;
        let recomputed = stepper.energy(&s);
        let bulk = stepper.strain_energy_recomputed(&s);
        assert!(bulk > 0.0);
        let (kinetic, staggered) = stepper.kinetic_energies(&s);
        let recoverable = s.cracks.recoverable();
        assert!(recoverable > 0.0);
        let damage: f64 = s.damage_work.iter().sum();
        let strain = bulk + recoverable;
        let cohesive = 4.0 * recoverable;
        let dissipated = damage + cohesive;
        let scale = [kinetic, strain, 3.0, 0.5, dissipated].into_iter().fold(0.0, f64::max);
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
        // A stress pass without a damage update keeps the same point
        // energies: the account read from them is the recomputed one.
        assert!(!stepper.keeps_energies_of(&s));
        assert_eq!(stepper.stored_strain_energy(&s), None);
        stepper.keep_energies(false);
        stepper.stresses(&mut s, false);
        assert!(!stepper.keeps_energies_of(&s));
        assert_eq!(stepper.stored_strain_energy(&s), None);
        stepper.keep_energies(true);
        stepper.stresses(&mut s, false);
        assert!(stepper.keeps_energies_of(&s));
        let stored = stepper.stored_strain_energy(&s).expect("kept");
        assert!((stored - bulk).abs() <= 1e-12 * bulk, "{stored} against {bulk}");
        // Another state (another time) is not the one the pass saw.
        let mut later = s.clone();
        later.time += 1e-9;
        assert_eq!(stepper.stored_strain_energy(&later), None);
        let kept = stepper.energy(&s);
        for e in [recomputed, kept] {
            assert!(close(e.kinetic, kinetic));
            assert!(close(e.strain, strain), "{} against {strain}", e.strain);
            assert!(close(e.dissipated_cohesive, cohesive));
            assert!(close(e.dissipated_damage, damage));
            assert!(close(e.dissipated, dissipated));
            assert!(close(e.total, kinetic + strain + dissipated));
            assert_eq!(e.external_work, -0.5);
            let balance = (staggered + strain + dissipated - 3.0 + 0.5).abs() / scale;
            assert!(close(e.balance_error, balance), "{} against {balance}", e.balance_error);
            let drift = (kinetic + strain + dissipated - 3.0 + 0.5).abs() / scale;
            assert!(close(e.drift, drift));
        }
    }

    /// A Mazars plate's stress pass, point by point against the law: the
    /// damage grows only while the equivalent strain exceeds its history
    /// (loading, unloading, reloading), its work is the trapezoid of the
    /// undamaged energy density over the damage increment, a frozen point
    /// keeps its damage, and a pass without the update reads the damage it
    /// is given.
    #[test]
    fn a_mazars_stress_pass_follows_the_law_point_by_point() {
        // Sampled moduli and thresholds (each point its own), and a crack
        // opened by enriched displacements (its points frozen).
        for criterion in ["stability", "rankine"] {
            let model = plate_case(
                "",
                &format!("criterion = \"{criterion}\""),
                "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\n\
                 eps0 = { distribution = \"uniform\", min = 0.9e-3, max = 1.1e-3 }\n",
                &[
                    "seed=3",
                    "material.youngs_modulus={ distribution = \"uniform\", min = 2.5e11, max = 3.0e11 }",
                ],
            );
            let Some(crate::material::damage::Damage::Mazars { a, b, .. }) = model.fracture.as_ref().map(|f| f.damage)
            else {
                panic!("a Mazars model");
            };
            let eps0 = &model.fracture.as_ref().expect("fracture").point_eps0;
            assert!(eps0.iter().any(|&e| e != eps0[0]));
            assert!(model.stiffness.iter().any(|&k| k != model.stiffness[0]));
            let mut stepper = Stepper::new(&model, 1e-9);
            let mut s = State::initial(&model);
            crack_the_middle(&model, &mut s.cracks);
            for (k, u) in s.cracks.u.iter_mut().enumerate() {
                *u = Vector2::new(2e-8 * (k % 3) as f64, -1e-8);
            }
            stepper.rebuild(&s.cracks);
            let cracked = stepper.frozen.clone();
            assert!(cracked.iter().any(|&f| f));
            let frozen = (0..model.quadrature.len())
                .find(|&q| !cracked[q])
                .expect("a point off the crack");
            let grad = Matrix2::new(2e-3, 3e-4, -1e-4, -5e-4);
            let n = model.quadrature.len();
            // (displacement scale, damage update, point frozen from this pass on)
            let passes = [
                (1.0, true, false),
                (0.5, true, false),
                (1.5, true, false),
                (2.0, true, true),
                (3.0, false, true),
            ];
            let (mut d, mut kappa, mut work, mut y_old) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            for (pass, &(scale_u, update, freeze)) in passes.iter().enumerate() {
                if freeze {
                    stepper.frozen[frozen] = true;
                }
                for (i, x) in model.particles.position.iter().enumerate() {
                    s.u[i] = grad * x * scale_u;
                }
                stepper.stresses(&mut s, update);
                let mut grown = 0;
                for q in 0..n {
                    let h = stepper.gradient(&s, q);
                    let e = green_lagrange(&h);
                    let law = crate::material::damage::Mazars { a, b, eps0: eps0[q] };
                    let density = model.material.energy_density(&e);
                    let stiff = model.stiffness_at(q);
                    let y = density * stiff;
                    if update {
                        let eff = law.equivalent(&e);
                        if eff > kappa[q] && !cracked[q] && !(freeze && q == frozen) {
                            kappa[q] = eff;
                            let dn = law.damage(eff);
                            if dn > d[q] {
                                work[q] += model.quadrature.weight[q] * 0.5 * (y + y_old[q]) * (dn - d[q]);
                                d[q] = dn;
                                grown += 1;
                            }
                        }
                        y_old[q] = y;
                    }
                    let close = |x: f64, r: f64| (x - r).abs() <= 1e-12 * r.abs().max(1e-30);
                    assert!(
                        close(s.damage[q], d[q]),
                        "pass {pass}, point {q}: {} against {}",
                        s.damage[q],
                        d[q]
                    );
                    assert!(close(s.kappa[q], kappa[q]), "pass {pass}, point {q}");
                    assert!(
                        close(s.damage_work[q], work[q]),
                        "pass {pass}, point {q}: {} against {}",
                        s.damage_work[q],
                        work[q]
                    );
                    assert!(close(s.damage_driving[q], y_old[q]), "pass {pass}, point {q}");
                    let f = Matrix2::identity() + h;
                    let p = f * model.material.stress(&e) * ((1.0 - d[q]) * stiff);
                    assert!(
                        (stepper.work.pk1[q] - p).abs().max() <= 1e-12 * p.abs().max(),
                        "pass {pass}, point {q}"
                    );
                    if criterion == "rankine" {
                        // The crack check's Cauchy stress, `P F^T / det F`.
                        let c = p * f.transpose() / f.determinant();
                        assert!(
                            (stepper.cauchy[q] - c).abs().max() <= 1e-9 * c.abs().max(),
                            "pass {pass}, point {q}"
                        );
                    }
                    if update {
                        if criterion == "stability" {
                            assert!((stepper.strain[q] - e).abs().max() <= 1e-15, "pass {pass}, point {q}");
                        }
                        let energy = super::point_energy(model.quadrature.weight[q], d[q], stiff, density);
                        assert!(close(stepper.point_energies[q], energy), "pass {pass}, point {q}");
                    }
                }
                // Loading and reloading grow the damage everywhere but at the
                // frozen points; unloading and a pass without update nowhere.
                let free = cracked.iter().filter(|&&f| !f).count();
                let expected = match pass {
                    0 | 2 => free,
                    3 => free - 1,
                    _ => 0,
                };
                assert_eq!(grown, expected, "pass {pass}");
                assert!((0..n).all(|q| cracked[q] == (s.damage[q] == 0.0) && s.damage[q] < 1.0));
            }
        }
    }

    /// The stress pass without damage update, point by point: the first
    /// Piola-Kirchhoff stress of the Green-Lagrange strain scaled by the
    /// intact fraction, the Cauchy stress `P F^T / det F`, the point
    /// energies, and with linear kinematics the small-strain stress; on
    /// a range of points only, the rest left as it was.
    #[test]
    fn a_stress_pass_gives_each_point_its_stress_cauchy_stress_and_energy() {
        use super::{stress_pass, stress_pass_on, Kinematics};
        let model = plate();
        let grad = Matrix2::new(2e-2, 3e-3, -1e-2, -5e-3);
        let u: Vec<_> = model.particles.position.iter().map(|x| grad * x).collect();
        let n = model.quadrature.len();
        let damage: Vec<f64> = (0..n).map(|q| 0.1 * (q % 5) as f64).collect();
        let mut pk1 = vec![Matrix2::zeros(); n];
        let mut cauchy = vec![Matrix2::zeros(); n];
        let mut energy = vec![0.0; n];
        stress_pass(
            &model,
            &u,
            None,
            &damage,
            &mut pk1,
            Some(&mut cauchy),
            Some(&mut energy),
            Kinematics::Finite,
        );
        let f = Matrix2::identity() + grad;
        let e = green_lagrange(&grad);
        let (s, w) = (model.material.stress(&e), model.material.energy_density(&e));
        for q in 0..n {
            let keep = (1.0 - damage[q]) * model.stiffness_at(q);
            let p = f * s * keep;
            let tol = 1e-9 * p.abs().max();
            assert!((pk1[q] - p).abs().max() <= tol, "point {q}: {} against {p}", pk1[q]);
            let c = p * f.transpose() / f.determinant();
            assert!((cauchy[q] - c).abs().max() <= tol, "point {q}");
            let en = model.quadrature.weight[q] * keep * w;
            assert!((energy[q] - en).abs() <= 1e-9 * en.abs(), "point {q}");
        }
        let mut linear = vec![Matrix2::repeat(7.0); n];
        let part = n / 4..n / 2;
        stress_pass_on(
            &model,
            &u,
            None,
            &damage,
            &mut linear,
            None,
            None,
            Kinematics::Linear,
            part.clone(),
        );
        let small = model.material.stress(&((grad + grad.transpose()) * 0.5));
        for q in 0..n {
            if part.contains(&q) {
                let p = small * (1.0 - damage[q]) * model.stiffness_at(q);
                assert!((linear[q] - p).abs().max() <= 1e-9 * p.abs().max(), "point {q}");
            } else {
                assert_eq!(linear[q], Matrix2::repeat(7.0), "point {q} outside the range");
            }
        }
    }

    /// `initialize`: the prescribed components take their velocity times
    /// the time function at t = 0 (a ramp not yet started: at rest; part
    /// way up later), the forces are those of the state, and the initial
    /// energy is the staggered kinetic energy plus the strain energy;
    /// the crack points freeze (not a notch's) after a rebuild.
    #[test]
    fn initialize_applies_the_prescribed_velocities_and_books_the_initial_energy() {
        let model = plate_with(
            "",
            "criterion = \"rankine\"",
            "[[boundary]]\nregion = { edge = \"left\" }\nvelocity = { x = 0.8 }\n\
             time_function = { kind = \"ramp\", start = 1e-8, duration = 4e-8 }\n",
        );
        let mut s = State::initial(&model);
        let grad = Matrix2::new(1e-3, 0.0, 2e-4, -3e-4);
        for (i, x) in model.particles.position.iter().enumerate() {
            s.u[i] = grad * x;
            s.v[i] = Vector2::new(1.0, -0.5 + x[0] * 100.0);
        }
        let mut stepper = Stepper::new(&model, 1e-9);
        stepper.initialize(&mut s);
        assert!(!model.prescribed.is_empty());
        for (k, p) in model.prescribed.iter().enumerate() {
            assert_eq!(p.component, 0);
            assert_eq!(s.v[p.particle as usize][0], 0.0, "particle {}", p.particle);
            assert!((stepper.prescribed_velocity(k, 2e-8) - 0.8 * 0.25).abs() < 1e-12);
            assert!((stepper.prescribed_velocity(k, 1e-7) - 0.8).abs() < 1e-12);
        }
        let free = (0..model.particles.len())
            .find(|&i| s.v[i][0] == 1.0)
            .expect("a free particle");
        assert!(s.force.iter().any(|f| f.norm() > 0.0));
        for i in [0, free, model.particles.len() - 1] {
            let fi = super::internal_force(&model, &stepper.work.pk1, i);
            // No loads or cracks: the force is minus the internal force.
            assert!(
                (s.force[i] + fi).norm() <= 1e-12 * fi.norm(),
                "particle {i}: {} against {fi}",
                s.force[i]
            );
        }
        let strain = stepper.energy(&s).strain;
        assert!(strain > 0.0);
        let expected = stepper.staggered_kinetic(&s) + strain;
        assert!(
            (s.initial_energy - expected).abs() <= 1e-12 * expected,
            "{} against {expected}",
            s.initial_energy
        );
        assert!(stepper.frozen.iter().all(|&f| !f));
        crack_the_middle(&model, &mut s.cracks);
        stepper.rebuild(&s.cracks);
        let e = &stepper.enrichment;
        let frozen: Vec<usize> = (0..model.quadrature.len()).filter(|&q| stepper.frozen[q]).collect();
        // Every enrichment the crack made (its particle's and those whose
        // supports it cuts) freezes the points of its rows.
        assert!(s.cracks.list.len() > 1);
        let mut points: Vec<usize> = (e.crack_offsets[0] as usize..e.crack_offsets[s.cracks.list.len()] as usize)
            .map(|k| e.crack_point[k] as usize)
            .collect();
        points.sort_unstable();
        points.dedup();
        assert!(!frozen.is_empty());
        assert_eq!(frozen, points);
    }

    /// Central differences written out here (the kick, the drift, the
    /// prescribed components at the half and the whole step with their
    /// reactions' work, the loads' trapezoidal work, the forces at the new
    /// time and the second half kick) against [`Stepper::step`] on an
    /// elastic plate with a notch (its enriched degrees of freedom kicked
    /// and drifted too), a ramped velocity on one edge, a ramped traction
    /// on another, an initial stretch and a step that changes after the
    /// third step.
    #[test]
    fn a_step_is_kick_drift_kick_with_the_prescribed_components_and_their_work() {
        // No [initiation]: only the notch cracks.
        let model = plate_case(
            "notches = [{ from = [0.001, 0.00105], to = [0.001, 0.0005] }]",
            "",
            r#"[initial_velocity]
kind = "linear"
axis = "x"
strain_rate = 1000.0
center = [0.001, 0.0]
[[boundary]]
region = { edge = "left" }
velocity = { x = -0.5 }
time_function = { kind = "ramp", start = 0.0, duration = 1e-7 }
[[boundary]]
region = { edge = "right" }
traction = [1e6, -4e5]
time_function = { kind = "ramp", start = 0.0, duration = 5e-8 }
"#,
            &[],
        );
        assert!(!model.prescribed.is_empty() && !model.loads.is_empty());
        let schedule = super::Schedule {
            first: 4e-9,
            first_steps: 3,
            then: 6e-9,
        };
        let mut stepper = Stepper::scheduled(&model, schedule);
        let mut s = State::initial(&model);
        stepper.initialize(&mut s);
        // The notch's enriched degrees of freedom (traction-free).
        assert!(!s.cracks.list.is_empty() && s.cracks.points.is_empty());
        let mut r = s.clone();
        let mass = &model.particles.mass;
        let tf = |k: usize, t: f64| model.time_functions[k].at(t);
        let n = model.quadrature.len();
        let mut pk1 = vec![Matrix2::zeros(); n];
        for step in 0..8u64 {
            stepper.step(&mut s);
            let dt = schedule.dt(step);
            let half = 0.5 * dt;
            let (t0, th, t1) = (r.time, r.time + half, schedule.time(step + 1));
            let mut work = Vec::new();
            for i in 0..mass.len() {
                r.v[i] += r.force[i] * (half / mass[i]);
                r.u[i] += r.v[i] * dt;
            }
            let c = &mut r.cracks;
            for k in 0..c.list.len() {
                let m = mass[c.list[k].particle as usize];
                c.v[k] += c.force[k] * (half / m);
                c.u[k] += c.v[k] * dt;
            }
            for p in &model.prescribed {
                let (i, c) = (p.particle as usize, p.component as usize);
                let vbc = p.velocity * tf(p.time_function, th);
                let v_n = r.v[i][c] - half * r.force[i][c] / mass[i];
                let reaction = mass[i] * (vbc - v_n) / half - r.force[i][c];
                r.u[i][c] += dt * (vbc - r.v[i][c]);
                r.v[i][c] = vbc;
                work.push(half * vbc * reaction);
            }
            for l in &model.loads {
                let factor = 0.5 * (tf(l.time_function, t0) + tf(l.time_function, t1));
                work.push(dt * factor * l.force.dot(&r.v[l.particle as usize]));
            }
            r.time = t1;
            let en = Some((stepper.enrichment(), r.cracks.u.as_slice()));
            super::stress_pass(
                &model,
                &r.u,
                en,
                &r.damage,
                &mut pk1,
                None,
                None,
                super::Kinematics::Finite,
            );
            let e = stepper.enrichment();
            let c = &mut r.cracks;
            for k in 0..c.list.len() {
                let mut f = Vector2::zeros();
                for j in e.crack_offsets[k] as usize..e.crack_offsets[k + 1] as usize {
                    f -= pk1[e.crack_point[j] as usize] * e.crack_grad[j];
                }
                c.force[k] = f;
                c.v[k] += f * (half / mass[c.list[k].particle as usize]);
            }
            for i in 0..mass.len() {
                r.force[i] = -super::internal_force(&model, &pk1, i);
            }
            for l in &model.loads {
                r.force[l.particle as usize] += l.force * tf(l.time_function, t1);
            }
            for i in 0..mass.len() {
                r.v[i] += r.force[i] * (half / mass[i]);
            }
            for p in &model.prescribed {
                let (i, c) = (p.particle as usize, p.component as usize);
                let v_half = p.velocity * tf(p.time_function, th);
                let vbc = p.velocity * tf(p.time_function, t1);
                let reaction = mass[i] * (vbc - v_half) / half - r.force[i][c];
                r.v[i][c] = vbc;
                work.push(half * v_half * reaction);
            }
            r.external_work += work.iter().sum::<f64>();
            r.step += 1;
            assert_eq!(s.step, r.step);
            assert_eq!(s.time, r.time, "step {step}");
            let scale = |a: &[Vector2<f64>]| a.iter().map(|x| x.abs().max()).fold(0.0, f64::max);
            let (us, vs, fs) = (scale(&r.u), scale(&r.v), scale(&r.force));
            for i in 0..mass.len() {
                assert!(
                    (s.u[i] - r.u[i]).abs().max() <= 1e-12 * us,
                    "step {step}, particle {i}: u"
                );
                assert!(
                    (s.v[i] - r.v[i]).abs().max() <= 1e-12 * vs,
                    "step {step}, particle {i}: v"
                );
                assert!(
                    (s.force[i] - r.force[i]).abs().max() <= 1e-10 * fs,
                    "step {step}, particle {i}: force"
                );
            }
            let (cu, cv, cf) = (scale(&r.cracks.u), scale(&r.cracks.v), scale(&r.cracks.force));
            // The notch opens from the second step on.
            assert!(step < 2 || (cu > 0.0 && cv > 0.0 && cf > 0.0), "step {step}");
            for k in 0..r.cracks.list.len() {
                assert!(
                    (s.cracks.u[k] - r.cracks.u[k]).abs().max() <= 1e-12 * cu,
                    "step {step}, enrichment {k}: u"
                );
                assert!(
                    (s.cracks.v[k] - r.cracks.v[k]).abs().max() <= 1e-12 * cv,
                    "step {step}, enrichment {k}: v"
                );
                assert!(
                    (s.cracks.force[k] - r.cracks.force[k]).abs().max() <= 1e-10 * cf,
                    "step {step}, enrichment {k}: force"
                );
            }
            // The kick-drift stage streams what the table of
            // docs/performance.md counts: 88 bytes per particle (v, u read
            // and written, force, mass), 80 per enrichment (no mass).
            let (calls, _, bytes) = stepper.profile().of(super::Stage::KickDrift);
            assert_eq!(calls, step + 1);
            let per_step = 88 * mass.len() + 80 * r.cracks.list.len();
            assert_eq!(bytes, ((step + 1) as usize * per_step) as f64, "step {step}");
            assert!(r.external_work != 0.0);
            assert!(
                (s.external_work - r.external_work).abs() <= 1e-12 * r.external_work.abs(),
                "step {step}: {} against {}",
                s.external_work,
                r.external_work
            );
        }
    }

    /// `compute_forces` on an opened crack, against the sums written out:
    /// the standard forces (minus the internal force) and their half
    /// kick; at every cohesive point the jump, the law's traction and,
    /// with the kick, the histories and the trapezoidal work in point
    /// order; the enriched forces (minus the stress through the enriched
    /// gradients, minus the tractions through the jump coefficients) and
    /// their half kick. Without the kick nothing moves and no history
    /// advances.
    #[test]
    fn compute_forces_gathers_the_internal_cohesive_and_enriched_forces() {
        let (model, mut s) = moving_cracked_plate();
        let dt = 2e-9;
        let mut stepper = Stepper::new(&model, dt);
        stepper.rebuild(&s.cracks);
        let a = Matrix2::new(1e-3, 4e-4, -2e-4, 3e-3);
        for (i, x) in model.particles.position.iter().enumerate() {
            s.u[i] = a * x;
        }
        let law = model.fracture.as_ref().expect("fracture").law;
        for kick in [false, true] {
            // Half of the points have acted before, with a traction.
            for (p, q) in s.cracks.points.iter_mut().enumerate() {
                q.acted = p % 2 == 0;
                q.traction = Vector2::new(1e6 * (p % 3) as f64, 0.0);
                q.jump = Vector2::new(1e-9, 0.0);
                q.work = 1e-3;
            }
            s.cracks.cohesive_work = 0.25;
            let before = s.clone();
            stepper.compute_forces(&mut s, kick);
            let half = if kick { 0.5 * dt } else { 0.0 };
            let pk1 = &stepper.work.pk1;
            let mass = &model.particles.mass;
            for i in 0..mass.len() {
                let f = -super::internal_force(&model, pk1, i);
                assert!((s.force[i] - f).norm() <= 1e-12 * f.norm().max(1e-30), "particle {i}");
                let v = before.v[i] + f * (half / mass[i]);
                assert!((s.v[i] - v).norm() <= 1e-12 * v.norm(), "particle {i}");
            }
            let e = &stepper.enrichment;
            let c = &s.cracks;
            assert!(!c.points.is_empty());
            let mut tractions = Vec::new();
            let mut work = 0.0;
            let mut opened = 0;
            for (p, old) in before.cracks.points.iter().enumerate() {
                let jump = e.jump(&before.cracks.u, p);
                let n = before.cracks.list[old.crack as usize].normal;
                let mut dmax = old.delta_max;
                let t =
                    law.traction_since_birth(old.strength, old.fracture_energy, &jump, &n, &mut dmax, &old.traction);
                tractions.push(t);
                let new = &c.points[p];
                if kick {
                    let acted = if old.acted { old.traction } else { Vector2::zeros() };
                    let dw = old.weight * 0.5 * (t + acted).dot(&(jump - old.jump));
                    work += dw;
                    assert_eq!(new.jump, jump, "point {p}");
                    assert_eq!(new.traction, t, "point {p}");
                    assert_eq!(new.delta_max, dmax, "point {p}");
                    assert!(new.acted);
                    assert!(
                        (new.work - (old.work + dw)).abs() <= 1e-12 * dw.abs().max(old.work),
                        "point {p}"
                    );
                    opened += usize::from(dmax > 0.0);
                } else {
                    assert_eq!(new.jump, old.jump);
                    assert_eq!(new.traction, old.traction);
                    assert_eq!(new.delta_max, old.delta_max);
                    assert_eq!(new.acted, old.acted);
                    assert_eq!(new.work, old.work);
                }
            }
            if kick {
                assert!(opened > 0 && work != 0.0);
                assert!(
                    (c.cohesive_work - (0.25 + work)).abs() <= 1e-12 * work.abs(),
                    "{} against {}",
                    c.cohesive_work,
                    0.25 + work
                );
            } else {
                assert_eq!(c.cohesive_work, 0.25);
            }
            for k in 0..c.list.len() {
                let mut f = Vector2::zeros();
                for j in e.crack_offsets[k] as usize..e.crack_offsets[k + 1] as usize {
                    f -= pk1[e.crack_point[j] as usize] * e.crack_grad[j];
                }
                for j in e.jump_by_crack_offsets[k] as usize..e.jump_by_crack_offsets[k + 1] as usize {
                    f -= tractions[e.jump_by_crack_point[j] as usize] * e.jump_by_crack_coef[j];
                }
                assert!(
                    (c.force[k] - f).norm() <= 1e-12 * f.norm().max(1e-30),
                    "enrichment {k}: {} against {f}",
                    c.force[k]
                );
                let v = before.cracks.v[k] + f * (half / mass[c.list[k].particle as usize]);
                assert!((c.v[k] - v).norm() <= 1e-12 * v.norm().max(1e-30), "enrichment {k}");
            }
            assert!(c.force.iter().any(|f| f.norm() > 0.0));
        }
    }

    /// The bytes the profile gives the stress, force, cohesive and
    /// enriched passes of one `compute_forces` with the kick (one block,
    /// one thread), counted here as docs/performance.md counts them: per
    /// stored entry a 4-byte index and a 16-byte gradient, per point an
    /// 8-byte row offset, the damage read, the stress `P` (32 bytes) and
    /// the Cauchy stress (Rankine) written (counted twice), the point
    /// energies written and the weights read; per particle the
    /// displacement read, the scatter's buffer written and read, the
    /// owners (4 bytes), force and velocity written, the mass read; the
    /// enriched rows and the crack arrays by what they hold.
    #[test]
    fn the_profile_counts_the_bytes_each_pass_streams() {
        use crate::solver::profile::bytes_of;
        for threads in [1, 2] {
            let (model, mut s) = moving_cracked_plate();
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool");
            pool.install(|| {
                let mut stepper = Stepper::new(&model, 1e-9);
                stepper.rebuild(&s.cracks);
                stepper.compute_forces(&mut s, true);
                let (n, nq) = (model.particles.len(), model.quadrature.len());
                let entries = model.quadrature.rows.index.len();
                assert_eq!(model.quadrature.by_particle.index.len(), entries);
                // Uniform E: no stiffness factors; no damage.
                assert!(model.stiffness.is_empty() && !s.cracks.list.is_empty());
                let (blocks, sc) = stepper.scatter.as_ref().expect("a scatter on one rank");
                assert_eq!(*blocks, threads);
                // One block: a buffer over every particle, none shared.
                // Two: each block's buffer over the particles it reaches,
                // the shared particles' rows (index, gradient, P) gathered.
                let (buffers, shared) = (sc.buffer_bytes(), sc.shared_entries());
                if threads == 1 {
                    assert_eq!((buffers, shared), (16 * n, 0));
                } else {
                    assert!(buffers > 16 * n && shared > 0);
                }
                let e = &stepper.enrichment;
                let c = &s.cracks;
                let stress = 8 * (nq + 1)
                    + 20 * entries
                    + 16 * n
                    + 8 * nq
                    + 2 * 32 * nq
                    + 2 * buffers
                    + 8 * nq
                    + e.point_bytes()
                    + 16 * c.u.len()
                    + 2 * 32 * nq
                    + 2 * 8 * nq
                    + 8 * nq;
                let forces =
                    buffers + 4 * n + shared * (4 + 16) + 32 * nq * shared / entries + 2 * 16 * n + 2 * 16 * n + 8 * n;
                let cohesive = 2 * bytes_of(&c.points)
                    + 16 * c.u.len()
                    + 2 * (16 + 16 + 8) * c.points.len()
                    + 2 * 8 * c.points.len()
                    + bytes_of(&e.jump_offsets)
                    + bytes_of(&e.jump_crack)
                    + bytes_of(&e.jump_coef);
                let enriched = bytes_of(&e.crack_offsets)
                    + bytes_of(&e.crack_point)
                    + bytes_of(&e.crack_grad)
                    + bytes_of(&e.jump_by_crack_offsets)
                    + bytes_of(&e.jump_by_crack_point)
                    + bytes_of(&e.jump_by_crack_coef)
                    + 2 * 16 * c.list.len()
                    + 2 * 16 * c.list.len();
                let p = stepper.profile();
                for (stage, bytes) in [
                    (super::Stage::Stress, stress),
                    (super::Stage::Forces, forces),
                    (super::Stage::Cohesive, cohesive),
                    (super::Stage::Enriched, enriched),
                ] {
                    let (calls, _, counted) = p.of(stage);
                    assert_eq!(
                        (calls, counted),
                        (1, bytes as f64),
                        "{} on {threads} threads",
                        stage.name()
                    );
                }
                // One rank exchanges nothing.
                assert_eq!(p.of(super::Stage::Exchange).0, 0);
                // Without the kick the cohesive work and the enriched
                // velocities are not touched.
                stepper.compute_forces(&mut s, false);
                let p = stepper.profile();
                let (_, _, cohesive_twice) = p.of(super::Stage::Cohesive);
                let (_, _, enriched_twice) = p.of(super::Stage::Enriched);
                assert_eq!(cohesive_twice, (2 * cohesive - 2 * 8 * s.cracks.points.len()) as f64);
                assert_eq!(enriched_twice, (2 * enriched - 2 * 16 * s.cracks.list.len()) as f64);
                assert_eq!(p.of(super::Stage::Exchange).0, 0);
            });
        }
    }

    /// On many ranks (two threads as ranks) the force pass of a run with
    /// fracture gathers each particle's row (the one-rank scatter is not
    /// used), each rank counting its share of the bytes, and the exchanges
    /// bring each rank what the others computed: the points' stresses
    /// (and Cauchy stresses and energies where kept), the particles'
    /// forces and velocities, and the enriched forces and velocities of
    /// the cracks in the others' share (cut by their entries).
    #[test]
    fn on_two_ranks_the_profile_counts_the_gathered_and_exchanged_bytes() {
        use crate::par::{balanced, Partition, Threads};
        use crate::solver::profile::bytes_of;
        let (model, s0) = moving_cracked_plate();
        let part = Partition::new(&model, 2);
        let (n, nq) = (model.particles.len(), model.quadrature.len());
        Threads::run(2, |comm| {
            let r = comm.rank();
            let mut s = s0.clone();
            let mut stepper = Stepper::new(&model, 1e-9);
            stepper.distribute(comm, part.clone());
            stepper.rebuild(&s.cracks);
            stepper.compute_forces(&mut s, true);
            assert!(stepper.scatter.is_none() && stepper.halo.is_none());
            let (own_n, own_q) = (part.particles[r].len(), part.points[r].len());
            assert!(own_n < n && own_q < nq);
            let t = &model.quadrature.by_particle;
            let rows = bytes_of(&t.offsets) + bytes_of(&t.index) + bytes_of(&t.grad) + 32 * nq;
            let forces = share_of(rows + 2 * 16 * n + 2 * 16 * n + 8 * n, own_n, n);
            let e = &stepper.enrichment;
            let cracks = s.cracks.list.len();
            let cuts = balanced(cracks, 2, 1, |k| {
                (e.crack_offsets[k + 1] - e.crack_offsets[k]) as usize
                    + (e.jump_by_crack_offsets[k + 1] - e.jump_by_crack_offsets[k]) as usize
                    + 1
            });
            assert!(cuts.iter().all(|c| !c.is_empty()), "both ranks hold cracks: {cuts:?}");
            let others_q = nq - own_q;
            let points = 32 * others_q
                + if stepper.wants.0 { 32 * others_q } else { 0 }
                + if stepper.keep_energies { 8 * others_q } else { 0 };
            let exchanged = points + 2 * 16 * (n - own_n) + 2 * 16 * (cracks - cuts[r].len());
            let p = stepper.profile();
            assert_eq!(
                p.of(super::Stage::Forces).2,
                forces as f64,
                "rank {r}: the forces' bytes"
            );
            let (calls, _, bytes) = p.of(super::Stage::Exchange);
            assert_eq!((calls, bytes), (3, exchanged as f64), "rank {r}: the exchanges");
        });
    }

    /// On two and three ranks (threads) each rank computes the enriched
    /// forces of a range of the cracks cut by their work, the entries each
    /// crack streams (its points' gradients and its cohesive points'
    /// coefficients) and one for the crack itself: the enriched stage's
    /// bytes are the rank's share by that cut, and the exchange brings the
    /// other ranks' enriched forces and velocities. The plate holds a crack
    /// across its middle and a short inclined one near a corner, whose
    /// supports the boundary clips, so that the cut by work is not the
    /// cut by count.
    #[test]
    fn on_many_ranks_the_cracks_are_cut_by_the_entries_they_stream() {
        use crate::par::{balanced, Partition, Threads};
        use crate::solver::profile::bytes_of;
        let (model, mut s0) = moving_cracked_plate();
        let corner = nearest(&model, origin(&model) + Vector2::new(1.5e-4, 1.5e-4), |_| true);
        crack_at(
            &model,
            &mut s0.cracks,
            corner,
            model.particles.position[corner],
            Vector2::new(0.6, 0.8),
            CrackKind::Nucleation,
        );
        let cracks = s0.cracks.list.len();
        s0.cracks.v.resize(cracks, Vector2::new(0.1, 0.2));
        s0.cracks.force.resize(cracks, Vector2::new(1.0, -3.0));
        s0.cracks.u.resize(cracks, Vector2::new(2e-8, 1e-8));
        let mut one = Stepper::new(&model, 1e-9);
        one.rebuild(&s0.cracks);
        let mut s1 = s0.clone();
        one.compute_forces(&mut s1, true);
        let e = &one.enrichment;
        // A crack's work with each of its three terms (its points' entries,
        // its cohesive entries, itself) counted or not.
        let work = |terms: [usize; 3]| {
            move |k: usize| {
                terms[0] * (e.crack_offsets[k + 1] - e.crack_offsets[k]) as usize
                    + terms[1] * (e.jump_by_crack_offsets[k + 1] - e.jump_by_crack_offsets[k]) as usize
                    + terms[2]
            }
        };
        let stage = bytes_of(&e.crack_offsets)
            + bytes_of(&e.crack_point)
            + bytes_of(&e.crack_grad)
            + bytes_of(&e.jump_by_crack_offsets)
            + bytes_of(&e.jump_by_crack_point)
            + bytes_of(&e.jump_by_crack_coef)
            + 2 * 16 * cracks
            + 2 * 16 * cracks;
        // Each entry term moves a cut at some rank count: the test can
        // tell. (The crack's own unit, a floor for a crack without entries,
        // moves none here: these cracks stream 20-68 entries each.)
        let mut moved = [false; 3];
        for ranks in 2..=6 {
            let cuts = balanced(cracks, ranks, 1, work([1, 1, 1]));
            for (t, m) in moved.iter_mut().enumerate() {
                let mut terms = [1; 3];
                terms[t] = 0;
                *m |= cuts != balanced(cracks, ranks, 1, work(terms));
            }
            let part = Partition::new(&model, ranks);
            let got = Threads::run(ranks, |comm| {
                let mut s = s0.clone();
                let mut stepper = Stepper::new(&model, 1e-9);
                stepper.distribute(comm, part.clone());
                stepper.rebuild(&s.cracks);
                stepper.compute_forces(&mut s, true);
                let p = stepper.profile();
                let kept = (stepper.wants.0, stepper.keep_energies);
                (
                    p.of(super::Stage::Enriched).2,
                    p.of(super::Stage::Exchange),
                    s.cracks.force,
                    s.cracks.v,
                    kept,
                )
            });
            for (r, (enriched, exchange, force, v, (cauchy, energies))) in got.into_iter().enumerate() {
                assert!(!cuts[r].is_empty(), "{ranks} ranks: rank {r} holds cracks ({cuts:?})");
                assert_eq!(
                    enriched,
                    share_of(stage, cuts[r].len(), cracks) as f64,
                    "{ranks} ranks, rank {r}"
                );
                let (n, nq) = (model.particles.len(), model.quadrature.len());
                let (own_n, own_q) = (part.particles[r].len(), part.points[r].len());
                let others_q = nq - own_q;
                let points =
                    32 * others_q + if cauchy { 32 * others_q } else { 0 } + if energies { 8 * others_q } else { 0 };
                let exchanged = points + 2 * 16 * (n - own_n) + 2 * 16 * (cracks - cuts[r].len());
                assert_eq!(
                    (exchange.0, exchange.2),
                    (3, exchanged as f64),
                    "{ranks} ranks, rank {r}"
                );
                assert_eq!(
                    (force, v),
                    (s1.cracks.force.clone(), s1.cracks.v.clone()),
                    "{ranks} ranks, rank {r}"
                );
            }
        }
        assert_eq!(moved, [true, true, false], "the terms that move a cut");
    }

    /// On two ranks (threads) a stress pass with Mazars damage and its
    /// update shares, beside the stresses, every point's damage, kappa,
    /// damage work and driving force, the strain the stability criterion
    /// reads and the point energies; without the update only the stresses
    /// (the damage and energies stay as they were). The exchange's bytes
    /// are those received from the other rank, 8 bytes a value.
    #[test]
    fn on_two_ranks_a_mazars_pass_shares_its_damage_histories() {
        use crate::par::{Partition, Threads};
        let model = plate_case(
            "",
            "criterion = \"stability\"",
            "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 2e-4\n",
            &[],
        );
        let part = Partition::new(&model, 2);
        let nq = model.quadrature.len();
        Threads::run(2, |comm| {
            let r = comm.rank();
            let mut s = State::initial(&model);
            for (i, x) in model.particles.position.iter().enumerate() {
                s.u[i] = Vector2::new(3e-4 * x[0], -1e-4 * x[1]);
            }
            let mut stepper = Stepper::new(&model, 1e-9);
            stepper.distribute(comm, part.clone());
            stepper.rebuild(&s.cracks);
            assert!(stepper.halo.is_none());
            assert_eq!(
                stepper.wants,
                (false, true),
                "the stability criterion keeps the strain only"
            );
            let others = nq - part.points[r].len();
            let energies = |st: &Stepper<2>| if st.keep_energies { 8 * others } else { 0 };
            stepper.stresses(&mut s, true);
            let shared = 32 * others + 32 * others + 4 * 8 * others + 8 * others;
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Exchange);
            assert_eq!((calls, bytes), (1, shared as f64), "rank {r}: with the update");
            assert!(s.damage.iter().any(|&d| d > 0.0), "rank {r}: the strain damages");
            stepper.stresses(&mut s, false);
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Exchange);
            let without = 32 * others + energies(&stepper);
            assert_eq!((calls, bytes), (2, (shared + without) as f64), "rank {r}: without");
        });
    }

    /// Every rank's crack candidates reach every rank in rank order
    /// (particle order, as one rank finds them), whole (a tip and its flag
    /// too), with the bytes received from the others; none is one rank's
    /// own list.
    #[test]
    fn candidates_are_gathered_in_rank_order_with_their_bytes() {
        use super::{gather_candidates, Candidate};
        use crate::par::{Serial, Threads};
        let cand = |r: usize, k: usize| Candidate::<2> {
            particle: 10 * r + k,
            normal: Vector2::new(1.0, r as f64),
            traction: Vector2::new(k as f64, -1.0),
            from_tip: (k == 1).then(|| Vector2::new(0.5, r as f64)),
            fast_tip: (k == 2).then(|| ((Vector2::new(1.0, 2.0), Vector2::new(0.0, 1.0)), r == 2)),
        };
        let out = Threads::run(3, |comm| {
            let r = comm.rank();
            let mine: Vec<Candidate<2>> = (0..=r).map(|k| cand(r, k)).collect();
            gather_candidates(comm, &mine)
        });
        let all: Vec<Candidate<2>> = (0..3).flat_map(|r| (0..=r).map(move |k| cand(r, k))).collect();
        for (r, (got, bytes)) in out.iter().enumerate() {
            assert_eq!(got, &all, "rank {r}");
            assert_eq!(*bytes, (6 - (r + 1)) * Candidate::<2>::FLAT * 8, "rank {r}");
        }
        let (got, bytes) = gather_candidates(&Serial, &all[..2]);
        assert_eq!((got.as_slice(), bytes), (&all[..2], 0));
    }

    /// On two ranks (threads) an elastic force pass exchanges the halo
    /// only (the ghost particles' displacements, the ghost points'
    /// stresses) and a gather brings the rest of the displacements,
    /// velocities, forces and stresses (and point energies where they are
    /// kept): the profile counts exactly those bytes.
    #[test]
    fn on_two_ranks_an_elastic_pass_exchanges_its_halo_and_a_gather_the_rest() {
        use crate::par::{Partition, Threads};
        let text = "name = \"elastic\"\n[geometry]\nshape = \"rectangle\"\nwidth = 0.002\nheight = 0.001\n\
                    [discretization]\nspacing = 2e-5\n[material]\ndensity = 2750.0\nyoungs_modulus = 275e9\n\
                    poisson_ratio = 0.25\n[time]\nend = 1e-7\n";
        let case = crate::Case::from_text("elastic.toml", text, &[]).expect("a case");
        let model = crate::build(&case).expect("a model");
        let part = Partition::new(&model, 2);
        let (n, nq) = (model.particles.len(), model.quadrature.len());
        assert!(model.fracture.is_none() && n > 2 * crate::par::CHUNK);
        Threads::run(2, |comm| {
            let r = comm.rank();
            let mut s = State::initial(&model);
            for (i, x) in model.particles.position.iter().enumerate() {
                s.u[i] = Vector2::new(1e-9 * x[1], -2e-9 * x[0]);
            }
            let mut stepper = Stepper::new(&model, 1e-9);
            stepper.distribute(comm, part.clone());
            stepper.compute_forces(&mut s, false);
            let h = stepper.halo.as_ref().expect("a halo");
            let ghosts = |e: &crate::par::Exchange| e.recv.iter().map(Vec::len).sum::<usize>();
            let halo = 16 * ghosts(&h.particles) + 32 * ghosts(&h.points);
            assert!(halo > 0);
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Exchange);
            assert_eq!((calls, bytes), (2, halo as f64), "rank {r}: the halo");
            // The sums over the ranks' own particles and points: bitwise the one-rank sums.
            let f = |i: usize| (i as f64 * 0.37).sin() + 1e-3 * i as f64;
            for (particles, len) in [(true, n), (false, nq)] {
                let (got, one) = (stepper.sum(particles, f), super::deterministic_sum(len, f));
                assert_eq!(got.to_bits(), one.to_bits(), "rank {r}: the sum over {len}");
            }
            stepper.gather(&mut s);
            let (others, others_q) = (n - part.particles[r].len(), nq - part.points[r].len());
            let energies = if stepper.energy_of.is_some() { 8 * others_q } else { 0 };
            let whole = 3 * 16 * others + 32 * others_q + energies;
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Exchange);
            assert_eq!((calls, bytes), (3, (halo + whole) as f64), "rank {r}");
        });
    }

    /// The stress pass's bytes with Mazars damage and sampled moduli (the
    /// stability criterion: the strain kept, not the Cauchy stress), as
    /// docs/performance.md counts them: with the damage update the four
    /// damage histories (8 bytes each per point) and the point energies
    /// written, the frozen flags (a byte per point), weights and
    /// thresholds read, the strain written; without it only the point
    /// energies; the stiffness factors read by both.
    #[test]
    fn the_profile_counts_the_damage_pass_bytes() {
        let model = plate_case(
            "",
            "criterion = \"stability\"",
            "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 2e-4\n",
            &["material.youngs_modulus={ distribution = \"uniform\", min = 2.5e11, max = 3.0e11 }"],
        );
        let mut s = State::initial(&model);
        crack_the_middle(&model, &mut s.cracks);
        let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("a pool");
        pool.install(|| {
            let mut stepper = Stepper::new(&model, 1e-9);
            stepper.rebuild(&s.cracks);
            let (n, nq) = (model.particles.len(), model.quadrature.len());
            assert_eq!(model.stiffness.len(), nq);
            let entries = model.quadrature.rows.index.len();
            let common = |e: &crate::crack::enrichment::Enrichment<2>, cracks: usize| {
                8 * (nq + 1)
                    + 20 * entries
                    + 16 * n
                    + 8 * nq
                    + 2 * 32 * nq
                    + 8 * nq
                    + 2 * 16 * n
                    + 8 * nq
                    + e.point_bytes()
                    + 16 * cracks
            };
            stepper.compute_forces(&mut s, true);
            let with_update = common(&stepper.enrichment, s.cracks.u.len())
                + 2 * 4 * 8 * nq
                + 2 * 8 * nq
                + nq
                + 8 * nq
                + 8 * nq
                + 2 * 32 * nq;
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Stress);
            assert_eq!((calls, bytes), (1, with_update as f64));
            stepper.compute_forces(&mut s, false);
            let without = common(&stepper.enrichment, s.cracks.u.len()) + 2 * 8 * nq + 8 * nq;
            let (calls, _, bytes) = stepper.profile().of(super::Stage::Stress);
            assert_eq!((calls, bytes), (2, (with_update + without) as f64));
        });
    }

    /// A step's crack check and insertion against the same written out:
    /// a stepper without a criterion steps the same state; then the
    /// candidates of its stresses (each point's Cauchy stress
    /// `P F^T / det F` from its first Piola-Kirchhoff stress and its
    /// deformation gradient, the enriched part included), the rules, and
    /// each accepted crack inserted (unless an earlier one of the step
    /// cut its particle) with the stress on its plane as its traction,
    /// scaled to its start between a tenth of the strength and the
    /// strength; the rows rebuilt; every new cohesive point born on the
    /// jump the older cracks' enrichment gives it; the crack check's and
    /// the insertion's bytes. Rankine (the stress pass stores the Cauchy
    /// stress) and the stability criterion with Mazars damage (the check
    /// computes it), on the plate cracked across its middle and opened,
    /// stretched more towards its right end, driven at its left edge.
    #[test]
    fn a_step_inserts_the_cracks_its_check_finds_and_rebuilds_the_rows() {
        use crate::crack::initiation::{apply_rules, candidates};
        use crate::solver::profile::bytes_of;
        for (name, damage) in [
            ("rankine", ""),
            (
                "stability",
                "[damage]\nmodel = \"mazars\"\nA = 1.0\nB = 3000.0\neps0 = 2e-4\n",
            ),
        ] {
            let model = plate_case(
                "",
                &format!("criterion = \"{name}\""),
                &format!("{damage}[[boundary]]\nregion = {{ edge = \"left\" }}\nvelocity = {{ x = -0.5 }}\n"),
                &[],
            );
            // Prescribed velocities and no loads.
            assert!(!model.prescribed.is_empty() && model.loads.is_empty());
            let mut quiet = model.clone();
            quiet.fracture.as_mut().expect("fracture").criterion = None;
            let fr = model.fracture.as_ref().expect("fracture");
            let criterion = fr.criterion.expect("a criterion");
            let dt = 1e-10;
            let mut s = State::initial(&model);
            crack_the_middle(&model, &mut s.cracks);
            let o = origin(&model);
            for (i, x) in model.particles.position.iter().enumerate() {
                let (dx, dy) = (x[0] - o[0], x[1] - o[1]);
                s.u[i] = Vector2::new(1.2 * dx * dx, 2e-4 * dy + 3e-4 * dx * dy * 1e3);
                s.v[i] = Vector2::new(0.1, -0.05);
            }
            for u in s.cracks.u.iter_mut() {
                *u = Vector2::new(3e-8, 1e-8);
            }
            let start = s.clone();
            let mut a = Stepper::new(&model, dt);
            let mut b = Stepper::new(&quiet, dt);
            a.rebuild(&s.cracks);
            b.rebuild(&s.cracks);
            a.compute_forces(&mut s, false);
            let mut r = s.clone();
            b.compute_forces(&mut r, false);
            a.step(&mut s);
            b.step(&mut r);
            // The check written out on the quiet step's state.
            let n = model.particles.len();
            let cauchy = |q: usize| {
                let f = Matrix2::identity() + b.gradient(&r, q);
                b.work.pk1[q] * f.transpose() / super::determinant(&f)
            };
            // The Green-Lagrange strain of every point (the quiet stepper
            // does not keep it).
            let strain: Vec<Matrix2<f64>> = (0..model.quadrature.len())
                .map(|q| green_lagrange(&b.gradient(&r, q)))
                .collect();
            let mut kappa = r.kappa_particle.clone();
            let found = candidates(
                &model,
                criterion,
                &fr.strength,
                cauchy,
                &strain,
                &mut kappa,
                &r.cracks,
                None,
                0..n,
            );
            let accepted = apply_rules(&model, &r.cracks, found.clone(), r.time);
            let (mut inserted, mut refused, mut clamped) = (0, 0, [0; 3]);
            let born_from = r.cracks.points.len();
            for (c, kind, point) in accepted {
                let i = c.particle;
                if !r.cracks.can_crack(i) {
                    refused += 1;
                    continue;
                }
                let (strength, t) = (fr.strength[i], c.traction.norm());
                let start = if t >= strength {
                    clamped[0] += 1;
                    strength
                } else if t <= 0.1 * strength {
                    clamped[1] += 1;
                    0.1 * strength
                } else {
                    clamped[2] += 1;
                    t
                };
                crate::crack::insert(
                    &model,
                    &mut r.cracks,
                    i,
                    point,
                    c.normal,
                    r.time,
                    kind,
                    start,
                    fr.fracture_energy[i],
                    c.traction * (start / t.max(start)),
                );
                inserted += 1;
            }
            b.rebuild(&r.cracks);
            let mut born_open = 0;
            for p in born_from..r.cracks.points.len() {
                r.cracks.points[p].jump = b.enrichment.jump(&r.cracks.u, p);
                born_open += usize::from(r.cracks.points[p].jump != Vector2::zeros());
            }
            println!(
                "{name}: {} candidates, {inserted} inserted ({clamped:?} at the strength, a tenth of it, between), {refused} refused, {born_open} of {} new points born open",
                found.len(),
                r.cracks.points.len() - born_from
            );
            assert!(
                inserted > 0 && born_open > 0,
                "{name}: the step must crack next to the open crack"
            );
            assert_eq!(kappa, s.kappa_particle, "{name}");
            assert!(s.cracks == r.cracks, "{name}: the cracks inserted");
            assert!(a.enrichment() == b.enrichment(), "{name}: the rows rebuilt");
            assert_eq!(a.frozen, b.frozen);
            assert_eq!((s.u.clone(), s.v.clone()), (r.u.clone(), r.v.clone()));
            // The stages' bytes: the particles' point lists and kernel
            // weights, the Cauchy stress (Rankine) or the strain
            // (stability) read, the particles' kappa read and written;
            // the rows written by the insertion.
            let t = &model.quadrature.by_particle;
            let check = bytes_of(&t.offsets)
                + bytes_of(&t.index)
                + bytes_of(&model.quadrature.kernel_by_particle)
                + 2 * bytes_of(&s.kappa_particle)
                + if criterion == crate::crack::rules::Criterion::Rankine {
                    bytes_of(&a.cauchy)
                } else {
                    bytes_of(&a.strain)
                };
            let (calls, _, bytes) = a.profile().of(super::Stage::CrackCheck);
            assert_eq!((calls, bytes), (1, check as f64), "{name}");
            let e = a.enrichment();
            let insertion = e.point_bytes_written()
                + bytes_of(&e.jump_offsets)
                + bytes_of(&e.jump_crack)
                + bytes_of(&e.jump_coef)
                + bytes_of(&e.jump_by_crack_point)
                + bytes_of(&e.jump_by_crack_coef);
            let (calls, _, bytes) = a.profile().of(super::Stage::Insertion);
            assert_eq!((calls, bytes), (1, insertion as f64), "{name}");
            // One rank gathers no candidates from others.
            assert_eq!(a.profile().of(super::Stage::Exchange).0, 0, "{name}");
            // On two ranks (threads) the same step: the same cracks and
            // motion, and one exchange more than the quiet step's, which
            // brings the other rank's particles' kappa and the candidates
            // it found; beside it the step's stress pass shares the
            // Cauchy stress (Rankine) or the strain (stability) that the
            // quiet one does not keep.
            let part = crate::par::Partition::new(&model, 2);
            let runs = crate::par::Threads::run(2, |comm| {
                let exchange = |st: &Stepper<2>| st.profile().of(super::Stage::Exchange);
                let (mut sa, mut sb) = (start.clone(), start.clone());
                let mut a2 = Stepper::new(&model, dt);
                let mut b2 = Stepper::new(&quiet, dt);
                for (st, s) in [(&mut a2, &sa), (&mut b2, &sb)] {
                    st.distribute(comm, part.clone());
                    st.rebuild(&s.cracks);
                }
                a2.compute_forces(&mut sa, false);
                b2.compute_forces(&mut sb, false);
                let (a0, b0) = (exchange(&a2), exchange(&b2));
                a2.step(&mut sa);
                b2.step(&mut sb);
                let (a1, b1) = (exchange(&a2), exchange(&b2));
                ((a1.0 - a0.0, a1.2 - a0.2), (b1.0 - b0.0, b1.2 - b0.2), sa)
            });
            let nq = model.quadrature.len();
            for (rank, (checked, quiet_step, sa)) in runs.into_iter().enumerate() {
                let own = &part.particles[rank];
                let others = found.iter().filter(|c| !own.contains(&c.particle)).count();
                let points = 32 * (nq - part.points[rank].len());
                let gathered = 8 * (n - own.len()) + super::Candidate::<2>::FLAT * 8 * others;
                assert!(others > 0, "{name}, rank {rank}: the other rank finds candidates");
                assert_eq!(
                    checked,
                    (quiet_step.0 + 1, quiet_step.1 + (points + gathered) as f64),
                    "{name}, rank {rank}: the exchanges of a step that checks"
                );
                assert!(sa.cracks == s.cracks, "{name}, rank {rank}: the cracks inserted");
                assert_eq!((&sa.u, &sa.v), (&s.u, &s.v), "{name}, rank {rank}");
            }
        }
    }

    /// A stepper resumed on a cracked state (as from a checkpoint) holds
    /// the enrichment and frozen points that a rebuild gives, and steps on
    /// as the stepper that cracked it; its profile takes what the run
    /// loop adds.
    #[test]
    fn a_resumed_stepper_has_the_rebuilt_enrichment_and_steps_the_same() {
        let (model, mut s) = moving_cracked_plate();
        let mut first = Stepper::new(&model, 1e-9);
        first.rebuild(&s.cracks);
        first.compute_forces(&mut s, false);
        let mut resumed = Stepper::new(&model, 1e-9);
        let mut r = s.clone();
        resumed.resume(&mut r);
        assert!(first.enrichment() == resumed.enrichment());
        assert!(!resumed.enrichment().crack_point.is_empty());
        assert_eq!(first.frozen, resumed.frozen);
        first.step(&mut s);
        resumed.step(&mut r);
        assert_eq!(s.u, r.u);
        assert_eq!(s.v, r.v);
        assert_eq!(s.cracks.v, r.cracks.v);
        resumed.profile_mut().add_seconds(super::Stage::History, 0.5, 10);
        assert_eq!(resumed.profile().of(super::Stage::History), (1, 0.5, 10.0));
    }

    /// The block enriched mass on a free cracked plate: unbounded it is
    /// the lumped one; bounded for `dt = 0.4 dt_critical` its coupling is
    /// `m_c` clamped to `0.84 m` (particles with one enrichment only); a
    /// half kick moves each coupled pair by the block's inverse,
    /// `[[m, m_c], [m_c, m]] [dv, dv~] = half [f, f~]`, and every other
    /// degree of freedom by `half f / m`; stepped, it conserves the block's
    /// momentum `sum m v + sum m_c v~` (the lumped masses' alone drifts)
    /// and balances its energy.
    #[test]
    fn a_block_mass_kicks_each_coupled_pair_by_its_inverse_and_conserves_its_momentum() {
        // Branching lets a particle hold more than one enrichment.
        let model = plate_case(
            "",
            "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5",
            "",
            &["discretization.enriched_mass=block"],
        );
        let mass = &model.particles.mass;
        let mut s = State::initial(&model);
        crack_the_middle(&model, &mut s.cracks);
        // A second crack, across the first: the particles both cut hold
        // two enrichments and keep the lumped masses.
        let p = nearest(&model, origin(&model) + Vector2::new(1.05e-3, 5.5e-4), |j| {
            s.cracks.count[j] == 0
        });
        let at = model.particles.position[p];
        crack_at(
            &model,
            &mut s.cracks,
            p,
            at,
            Vector2::new(0.0, 1.0),
            CrackKind::Nucleation,
        );
        for (i, x) in model.particles.position.iter().enumerate() {
            s.v[i] = Vector2::new(0.2 + 1e2 * x[1], -0.1 + 5e1 * x[0]);
            s.force[i] = Vector2::new(3.0 * (i % 7) as f64, -2.0 * (i % 5) as f64);
        }
        for k in 0..s.cracks.v.len() {
            s.cracks.v[k] = Vector2::new(0.03 * (k % 4) as f64, -0.02);
            s.cracks.force[k] = Vector2::new(-1.0, 2.0 * (k % 3) as f64);
        }
        let dt = 1e-9;
        let mut stepper = Stepper::new(&model, dt);
        stepper.rebuild(&s.cracks);
        let n = s.cracks.list.len();
        assert!((0..n).all(|k| stepper.coupling(&s, k).is_none()));
        // A step at the critical one, or no critical step: lumped; a short
        // step: the cap.
        for (critical, limit) in [(dt, 0.0), (0.0, 0.0), (f64::NAN, 0.0), (dt / 0.1, 0.97)] {
            stepper.bound_block_mass(critical);
            assert_eq!(stepper.block_limit, limit, "dt_critical {critical:e}");
        }
        stepper.bound_block_mass(dt);
        assert!((0..n).all(|k| stepper.coupling(&s, k).is_none()));
        stepper.bound_block_mass(dt / 0.4);
        assert!((stepper.block_limit - 0.84).abs() < 1e-12, "{}", stepper.block_limit);
        let mc: Vec<Option<f64>> = (0..n).map(|k| stepper.coupling(&s, k)).collect();
        let (mut coupled, mut clamped) = (0, 0);
        for (k, c) in mc.iter().enumerate() {
            let i = s.cracks.list[k].particle as usize;
            let full = stepper.enrichment.momentum_mass[k];
            match c {
                Some(c) => {
                    coupled += 1;
                    assert_eq!(s.cracks.count[i], 1);
                    assert!(c.abs() <= 0.84 * mass[i] * (1.0 + 1e-15));
                    if full.abs() > 0.84 * mass[i] {
                        clamped += 1;
                        assert_eq!(*c, 0.84 * mass[i] * full.signum());
                    } else {
                        assert_eq!(*c, full);
                    }
                }
                None => assert!(s.cracks.count[i] > 1, "enrichment {k}"),
            }
        }
        assert!(coupled > 0 && coupled < n, "{coupled} of {n} coupled");
        assert!(clamped > 0 && clamped < coupled, "{clamped} of {coupled} clamped");
        // The kinetic energies against sums written out: `1/2 m v.v` over
        // every degree of freedom plus `m_c v . v~` per coupled pair; the
        // staggered `1/2 (v - dt a / 2) . M (v + dt a / 2)` with `a = M^-1 f`,
        // the block's inverse taken by nalgebra.
        let (mut kinetic, mut stag) = (0.0, 0.0);
        let half_form = |m: f64, v: &Vector2<f64>, a: &Vector2<f64>, w: &Vector2<f64>, b: &Vector2<f64>| {
            0.5 * m * (v - a * (0.5 * dt)).dot(&(w + b * (0.5 * dt)))
        };
        for i in 0..mass.len() {
            kinetic += 0.5 * mass[i] * s.v[i].norm_squared();
        }
        for (k, c) in mc.iter().enumerate() {
            let i = s.cracks.list[k].particle as usize;
            let (m, v, w, f, g) = (mass[i], s.v[i], s.cracks.v[k], s.force[i], s.cracks.force[k]);
            kinetic += 0.5 * m * w.norm_squared();
            match c {
                None => stag += half_form(m, &w, &(g / m), &w, &(g / m)),
                Some(c) => {
                    kinetic += c * v.dot(&w);
                    let inv = Matrix2::new(m, *c, *c, m).try_inverse().expect("a regular block");
                    let (mut a, mut b) = (Vector2::zeros(), Vector2::zeros());
                    for d in 0..2 {
                        let x = inv * Vector2::new(f[d], g[d]);
                        (a[d], b[d]) = (x[0], x[1]);
                    }
                    stag += half_form(m, &v, &a, &v, &a)
                        + half_form(m, &w, &b, &w, &b)
                        + half_form(*c, &v, &a, &w, &b)
                        + half_form(*c, &w, &b, &v, &a);
                }
            }
        }
        let coupled_particle: Vec<bool> = {
            let mut c = vec![false; mass.len()];
            for (k, x) in mc.iter().enumerate() {
                c[s.cracks.list[k].particle as usize] |= x.is_some();
            }
            c
        };
        for i in 0..mass.len() {
            if !coupled_particle[i] {
                let a = s.force[i] / mass[i];
                stag += half_form(mass[i], &s.v[i], &a, &s.v[i], &a);
            }
        }
        let (k, st) = stepper.kinetic_energies(&s);
        assert!((k - kinetic).abs() <= 1e-12 * kinetic, "{k} against {kinetic}");
        assert!((st - stag).abs() <= 1e-12 * stag, "{st} against {stag}");
        // The lumped masses' forms differ (the block must matter here).
        let lumped_kinetic = kinetic
            - mc.iter().enumerate().fold(0.0, |e, (k, c)| {
                e + c.map_or(0.0, |c| c * s.v[s.cracks.list[k].particle as usize].dot(&s.cracks.v[k]))
            });
        assert!(
            (k - lumped_kinetic).abs() > 1e-9 * kinetic,
            "{k} against lumped {lumped_kinetic}"
        );
        // The lumped half kick, then the block's correction.
        let half = 0.5 * dt;
        let mut k1 = s.clone();
        k1.v.iter_mut()
            .zip(&k1.force)
            .zip(mass)
            .for_each(|((v, f), m)| *v += f * (half / m));
        for k in 0..n {
            let m = mass[s.cracks.list[k].particle as usize];
            let g = k1.cracks.force[k];
            k1.cracks.v[k] += g * (half / m);
        }
        let lumped = k1.clone();
        stepper.block_kick(&mut k1, half);
        let mut pairs = vec![None; mass.len()];
        for (k, c) in mc.iter().enumerate() {
            if let Some(c) = c {
                pairs[s.cracks.list[k].particle as usize] = Some((k, *c));
            }
        }
        let mut moved = 0;
        for i in 0..mass.len() {
            let dv = k1.v[i] - s.v[i];
            match pairs[i] {
                None => assert_eq!(k1.v[i], lumped.v[i], "particle {i}"),
                Some((k, c)) => {
                    let dw = k1.cracks.v[k] - s.cracks.v[k];
                    let (f, g) = (s.force[i] * half, s.cracks.force[k] * half);
                    let scale = f.norm() + g.norm();
                    assert!((dv * mass[i] + dw * c - f).norm() <= 1e-12 * scale, "particle {i}");
                    assert!((dv * c + dw * mass[i] - g).norm() <= 1e-12 * scale, "particle {i}");
                    if (k1.v[i] - lumped.v[i]).norm() > 0.1 * dv.norm() {
                        moved += 1;
                    }
                }
            }
        }
        // The block differs from the lumped kick but where the crack halves
        // the support (`m_c` near 0).
        assert!(2 * moved > coupled, "{moved} of {coupled} moved by a tenth");
        for k in 0..n {
            if mc[k].is_none() {
                assert_eq!(k1.cracks.v[k], lumped.cracks.v[k], "enrichment {k}");
            }
        }
        // Stepped from the forces of its state.
        let block_momentum = |stepper: &Stepper<2>, s: &State<2>| {
            (0..n).fold(stepper.standard_momentum(s), |p, k| match stepper.coupling(s, k) {
                Some(c) => p + s.cracks.v[k] * c,
                None => p,
            })
        };
        stepper.initialize(&mut s);
        let (p0, q0) = (block_momentum(&stepper, &s), stepper.standard_momentum(&s));
        for _ in 0..40 {
            stepper.step(&mut s);
        }
        assert_eq!(s.cracks.list.len(), n, "no crack inserted");
        let (p1, q1) = (block_momentum(&stepper, &s), stepper.standard_momentum(&s));
        let scale = (0..mass.len()).map(|i| mass[i] * s.v[i].norm()).sum::<f64>();
        assert!((p1 - p0).norm() <= 1e-13 * scale, "{p0} -> {p1} (scale {scale:e})");
        assert!((q1 - q0).norm() > 1e-9 * scale, "{q0} -> {q1}: the block must act");
        let e = stepper.energy(&s);
        assert!(e.balance_error.abs() < 1e-6, "balance error {:e}", e.balance_error);
    }
}
