//! The internal forces scattered by the stress pass, bitwise the forces of
//! the particle-major gather.
//!
//! The gather `f_I = sum_q P_q V_q grad N_I(X_q)` reads a second copy of
//! the shape-function rows (particle-major) after the stress pass has
//! streamed the first. Fused, the stress pass adds each point's
//! `P_q V_q grad N_I(X_q)` to its particles while the point's row is in
//! cache, and the rows are streamed once per step instead of twice.
//!
//! The points are cut into contiguous blocks, one per task; each block adds
//! into its own buffer over the particles its rows reach, in ascending
//! point order. A particle whose points all lie in one block gets there
//! exactly the sum of the gather (the particle-major rows hold its points
//! in ascending order too, and each term is the same product); a particle
//! reached from two blocks (near a cut) is gathered as before. So the
//! forces do not depend on the blocks, hence not on the thread count.

//!
//! The enriched forces `sum_q P_q psi_c V_q grad N_I(X_q)` of an enrichment
//! `c` of particle `I` are scattered the same way, into a second buffer per
//! block over the enrichments whose particle the block holds whole (their
//! points are that particle's points): each term is the particle's
//! standard term with the sign, added in ascending point order, as the
//! crack-major gather adds it.

use crate::crack::enrichment::{decode, Enrichment};
use crate::quadrature::Quadrature;
use nalgebra::{SMatrix, SVector};

/// `owner` of a particle whose points lie in more than one block.
const SHARED: u32 = u32::MAX;

/// Blocks of points, their force buffers, and which block holds each
/// particle's whole force.
#[derive(Debug, Clone, Default)]
pub struct Scatter<const D: usize> {
    /// Points per block (the last may hold fewer).
    chunk: usize,
    /// Per block, the first particle of its buffer.
    first: Vec<usize>,
    /// Per block, the forces of the particles `first..first + len`.
    buffers: Vec<Vec<SVector<f64, D>>>,
    /// Per particle, the block whose buffer holds its whole force, or
    /// [`SHARED`].
    owner: Vec<u32>,
    /// Entries of the particle-major rows of the shared particles (the
    /// entries the force pass still gathers).
    shared_entries: usize,
    /// Per enrichment, the block whose enriched buffer holds its whole
    /// force and its place in that buffer, or [`SHARED`] (its particle is
    /// shared).
    crack_owner: Vec<(u32, u32)>,
    /// The particle of each enrichment placed so far.
    crack_particle: Vec<u32>,
    /// Per block, the enriched forces of the enrichments it holds.
    enriched: Vec<Vec<SVector<f64, D>>>,
}

/// One block's part of a stress pass's scatter: the first particle of its
/// force buffer, that buffer, its enriched buffer, and where each
/// enrichment's force goes.
pub struct Block<'a, const D: usize> {
    /// The first particle of `forces`.
    pub first: usize,
    /// The forces of the particles `first..first + len`.
    pub forces: &'a mut [SVector<f64, D>],
    /// The enriched forces of the block's enrichments.
    pub enriched: &'a mut [SVector<f64, D>],
    /// Per enrichment, its block and place (shared by all blocks).
    pub crack_owner: &'a [(u32, u32)],
}

impl<const D: usize> Scatter<D> {
    /// Blocks of about `points / blocks` points (at least one point each)
    /// over the quadrature `q` of `particles` particles.
    pub fn new(q: &Quadrature<D>, particles: usize, blocks: usize) -> Self {
        let points = q.len();
        let chunk = points.div_ceil(blocks.max(1)).max(1);
        let count = points.div_ceil(chunk);
        let rows = &q.rows;
        let mut first = Vec::with_capacity(count);
        let mut buffers = Vec::with_capacity(count);
        for b in 0..count {
            let entries = rows.offsets[b * chunk]..rows.offsets[((b + 1) * chunk).min(points)];
            let reached = &rows.index[entries];
            let lo = reached.iter().min().map_or(0, |&i| i as usize);
            let hi = reached.iter().max().map_or(0, |&i| i as usize + 1);
            first.push(lo);
            buffers.push(vec![SVector::zeros(); hi.saturating_sub(lo)]);
        }
        let mut shared_entries = 0;
        let owner = (0..particles)
            .map(|i| {
                let (index, _) = q.by_particle.row(i);
                match (index.first(), index.last()) {
                    (Some(&a), Some(&z)) if a as usize / chunk == z as usize / chunk => (a as usize / chunk) as u32,
                    _ => {
                        shared_entries += index.len();
                        SHARED
                    }
                }
            })
            .collect();
        let enriched = vec![Vec::new(); count];
        Scatter {
            chunk,
            first,
            buffers,
            owner,
            shared_entries,
            crack_owner: Vec::new(),
            crack_particle: Vec::new(),
            enriched,
        }
    }

    /// Places the enrichments of `particles` (the particle of each, in
    /// order): those appended since the last call go to the block holding
    /// their particle whole, if one does; a list that is not the last one
    /// extended places all anew.
    pub fn place_cracks(&mut self, particles: &[u32]) {
        if !particles.starts_with(&self.crack_particle) {
            self.crack_owner.clear();
            self.crack_particle.clear();
            self.enriched.iter_mut().for_each(Vec::clear);
        }
        for &i in &particles[self.crack_particle.len()..] {
            let b = self.owner[i as usize];
            if b == SHARED {
                self.crack_owner.push((SHARED, 0));
            } else {
                let buffer = &mut self.enriched[b as usize];
                self.crack_owner.push((b, buffer.len() as u32));
                buffer.push(SVector::zeros());
            }
            self.crack_particle.push(i);
        }
    }

    /// The blocks' parts, for the stress pass to fill, one block per task.
    pub fn parts(&mut self) -> Vec<Block<'_, D>> {
        let owner = self.crack_owner.as_slice();
        self.first
            .iter()
            .zip(self.buffers.iter_mut())
            .zip(self.enriched.iter_mut())
            .map(|((&first, forces), enriched)| Block {
                first,
                forces,
                enriched,
                crack_owner: owner,
            })
            .collect()
    }

    /// The scattered `sum_q P_q psi_c V_q grad N_I(X_q)` of enrichment
    /// `c`, or `None` where its particle is shared (gather it).
    #[inline]
    pub fn enriched_force(&self, c: usize) -> Option<SVector<f64, D>> {
        match self.crack_owner.get(c) {
            Some(&(b, at)) if b != SHARED => Some(self.enriched[b as usize][at as usize]),
            _ => None,
        }
    }

    /// Crack-major entries still gathered (of the enrichments of shared
    /// particles), of the enrichments placed.
    pub fn shared_crack_entries(&self, q: &Quadrature<D>) -> usize {
        self.crack_owner
            .iter()
            .zip(&self.crack_particle)
            .filter(|((b, _), _)| *b == SHARED)
            .map(|(_, &i)| q.by_particle.range(i as usize).len())
            .sum()
    }

    /// Bytes of the enriched buffers (each written when zeroed and when
    /// added to, read once by the enriched force pass).
    pub fn enriched_bytes(&self) -> usize {
        self.enriched.iter().map(|b| std::mem::size_of_val(b.as_slice())).sum()
    }

    /// Number of blocks.
    pub fn blocks(&self) -> usize {
        self.buffers.len()
    }

    /// Points per block.
    pub fn chunk(&self) -> usize {
        self.chunk
    }

    /// Entries of the particle-major rows that the force pass still
    /// gathers (those of particles reached from two blocks).
    pub fn shared_entries(&self) -> usize {
        self.shared_entries
    }

    /// Bytes of the buffers (each written when zeroed and when added to,
    /// read once by the force pass).
    pub fn buffer_bytes(&self) -> usize {
        self.buffers.iter().map(|b| std::mem::size_of_val(b.as_slice())).sum()
    }

    /// Bytes the scatter keeps per particle beside the model (buffers and
    /// owners), for memory estimates.
    pub fn bytes_per_particle() -> usize {
        std::mem::size_of::<SVector<f64, D>>() + std::mem::size_of::<u32>()
    }

    /// The internal force `sum_q P_q V_q grad N_I(X_q)` of particle `i`:
    /// from its block's buffer, or gathered from `pk1` where it is shared.
    #[inline]
    pub fn force(&self, q: &Quadrature<D>, pk1: &[SMatrix<f64, D, D>], i: usize) -> SVector<f64, D> {
        let b = self.owner[i];
        if b == SHARED {
            gather(q, pk1, i)
        } else {
            let b = b as usize;
            self.buffers[b][i - self.first[b]]
        }
    }
}

impl<const D: usize> Block<'_, D> {
    /// Zeroes the block's buffers.
    pub fn zero(&mut self) {
        self.forces.fill(SVector::zeros());
        self.enriched.fill(SVector::zeros());
    }
}

/// Adds point `point`'s `P V grad N_I` to the particles of its row, in its
/// block's force buffer (the same product as the particle-major rows
/// store: `grad N_I * V`, then `P` times it).
#[inline(always)]
pub fn add<const D: usize>(block: &mut Block<'_, D>, q: &Quadrature<D>, point: usize, p: &SMatrix<f64, D, D>) {
    let (index, grad) = q.rows.row(point);
    let w = q.weight[point];
    let first = block.first;
    for (&i, g) in index.iter().zip(grad) {
        block.forces[i as usize - first] += p * (g * w);
    }
}

/// Adds point `point`'s `P psi_c V grad N_I` to the enrichments of its
/// row that the block holds (the same product as [`add`] with the sign:
/// the crack-major gather's term).
#[inline(always)]
pub fn add_enriched<const D: usize>(
    block: &mut Block<'_, D>,
    e: &Enrichment<D>,
    q: &Quadrature<D>,
    point: usize,
    p: &SMatrix<f64, D, D>,
) {
    let w = q.weight[point];
    for rows in [&e.point, &e.recent] {
        for k in rows.range(point) {
            let (c, psi) = decode(rows.code[k]);
            let (b, at) = block.crack_owner[c];
            if b != SHARED {
                let g = q.rows.grad[rows.entry[k] as usize];
                block.enriched[at as usize] += p * ((g * w) * psi);
            }
        }
    }
}

/// Internal force of particle `i` by the particle-major gather,
/// `sum_q P_q V_q grad N_I(X_q)`.
#[inline]
pub fn gather<const D: usize>(q: &Quadrature<D>, pk1: &[SMatrix<f64, D, D>], i: usize) -> SVector<f64, D> {
    let (index, grad) = q.by_particle.row(i);
    let mut f = SVector::<f64, D>::zeros();
    for (&k, g) in index.iter().zip(grad) {
        f += pk1[k as usize] * g;
    }
    f
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Model;

    /// A small 2D plate (3 x 2 mm at 0.25 mm) and a 3D box (4 x 3 x 2 mm
    /// at 0.5 mm), the default quadrature.
    fn models() -> (Model<2>, Model<3>) {
        let material = "[material]\ndensity = 2500.0\nyoungs_modulus = 70e9\npoisson_ratio = 0.25\n";
        let plate = format!(
            "name = \"plate\"\n[geometry]\nshape = \"rectangle\"\nwidth = 3e-3\nheight = 2e-3\n\
             [discretization]\nspacing = 0.25e-3\n{material}plane = \"strain\"\n[time]\nend = 1e-6\n"
        );
        let cube = format!(
            "name = \"box\"\ndimension = 3\n[geometry]\nshape = \"box\"\nwidth = 4e-3\nheight = 3e-3\ndepth = 2e-3\n\
             [discretization]\nspacing = 0.5e-3\nlattice = \"cubic\"\n{material}[time]\nend = 1e-6\n"
        );
        let plate = crate::Case::from_text("plate.toml", &plate, &[]).expect("a valid case");
        let cube = crate::Case::from_text("box.toml", &cube, &[]).expect("a valid case");
        (
            crate::model::build(&plate).expect("a model"),
            crate::model::build_solid(&cube).expect("a model"),
        )
    }

    /// Stresses with all bits in play (no two alike, mixed signs and
    /// magnitudes), so that any change in the order of the sums shows.
    fn stresses<const D: usize>(points: usize) -> Vec<SMatrix<f64, D, D>> {
        (0..points)
            .map(|q| SMatrix::from_fn(|a, b| ((q * 7 + a * 3 + b) as f64 * 0.618).sin() * 10f64.powi((q % 5) as i32)))
            .collect()
    }

    /// The forces of `blocks` blocks, each filled point by point as the
    /// stress pass fills it, against the particle-major gather, bit for
    /// bit; returns the number of shared particles.
    fn check<const D: usize>(model: &Model<D>, blocks: usize) -> usize
    where
        crate::dim::Dim: crate::dim::Dimension<D>,
    {
        let q = &model.quadrature;
        let n = model.particles.len();
        let pk1 = stresses::<D>(q.len());
        let mut sc = Scatter::new(q, n, blocks);
        let chunk = sc.chunk();
        assert_eq!(sc.blocks(), q.len().div_ceil(chunk));
        for (b, mut block) in sc.parts().into_iter().enumerate() {
            block.zero();
            for point in b * chunk..((b + 1) * chunk).min(q.len()) {
                add(&mut block, q, point, &pk1[point]);
            }
        }
        for i in 0..n {
            let (want, got) = (gather(q, &pk1, i), sc.force(q, &pk1, i));
            let bits = |v: SVector<f64, D>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(got), bits(want), "particle {i}, {blocks} blocks");
        }
        // Each buffer spans exactly the particles its block's rows reach.
        for b in 0..sc.blocks() {
            let entries = q.rows.offsets[b * chunk]..q.rows.offsets[((b + 1) * chunk).min(q.len())];
            let reached = &q.rows.index[entries];
            let lo = *reached.iter().min().expect("a point reaches a particle") as usize;
            let hi = *reached.iter().max().expect("a point reaches a particle") as usize + 1;
            assert_eq!(
                (sc.first[b], sc.buffers[b].len()),
                (lo, hi - lo),
                "block {b} of {blocks}"
            );
        }
        let held: usize = sc.buffers.iter().map(|b| b.len()).sum();
        assert_eq!(sc.buffer_bytes(), held * std::mem::size_of::<SVector<f64, D>>());
        let shared = (0..n).filter(|&i| sc.owner[i] == SHARED).count();
        let entries: usize = (0..n)
            .filter(|&i| sc.owner[i] == SHARED)
            .map(|i| q.by_particle.row(i).0.len())
            .sum();
        assert_eq!(sc.shared_entries(), entries);
        shared
    }

    #[test]
    fn the_memory_estimate_counts_a_force_vector_and_an_owner_per_particle() {
        assert_eq!(Scatter::<2>::bytes_per_particle(), 2 * 8 + 4);
        assert_eq!(Scatter::<3>::bytes_per_particle(), 3 * 8 + 4);
    }

    #[test]
    fn scattered_forces_are_bitwise_the_gathered_ones_for_any_blocks() {
        let (plate, cube) = models();
        for blocks in [1, 2, 3, 7, 64, 10_000] {
            let shared = (check(&plate, blocks), check(&cube, blocks));
            if blocks == 1 {
                assert_eq!(shared, (0, 0), "one block reaches every particle alone");
            } else {
                // Each cut leaves particles reached from both sides: the
                // gather path is exercised as well as the buffers.
                assert!(shared.0 > 0 && shared.1 > 0, "{blocks} blocks: {shared:?} shared");
            }
            if blocks >= 10_000 {
                assert_eq!(
                    shared,
                    (plate.particles.len(), cube.particles.len()),
                    "one point per block"
                );
            }
        }
    }

    /// The plate of the crack tests (with branching on) with cracks that
    /// enrich most of its particles (several enrichments on some), and
    /// their rows.
    fn cracked_plate() -> (Model<2>, Enrichment<2>) {
        use crate::crack::test_plate::{crack_at, nearest, origin, plate_with};
        use crate::crack::{CrackKind, Cracks};
        use nalgebra::Vector2;
        // Branching lets a particle hold three enrichments.
        let initiation = "criterion = \"rankine\"\npropagation = \"tip\"\nbranching_speed = 0.5";
        let model = plate_with("", initiation, "");
        let o = origin(&model);
        let mut cracks = Cracks::<2>::new(model.particles.len());
        // Pairs of crossing cracks (normals 90 degrees apart, a spacing
        // apart) along the plate.
        for k in 0..12 {
            let k = k as f64;
            let at = o + Vector2::new(0.1e-3 + 0.15e-3 * k, 0.15e-3 + 0.7e-3 * (0.41 * k).fract());
            for (turn, shift) in [(0.0, 0.0), (90.0, 1e-4)] {
                let i = nearest(&model, at + Vector2::new(shift, 0.0), |i| cracks.can_crack(i));
                let a = (23.0 * k + turn).to_radians();
                let normal = Vector2::new(a.cos(), a.sin());
                crack_at(
                    &model,
                    &mut cracks,
                    i,
                    model.particles.position[i],
                    normal,
                    CrackKind::Nucleation,
                );
            }
        }
        let e = Enrichment::build(&model, &cracks);
        (model, e)
    }

    /// The enriched forces of `blocks` blocks, scattered point by point
    /// with the standard ones, against the crack-major gather, bit for bit;
    /// returns the enrichments scattered and those gathered.
    fn check_enriched(model: &Model<2>, e: &Enrichment<2>, blocks: usize) -> (usize, usize) {
        let q = &model.quadrature;
        let pk1 = stresses::<2>(q.len());
        let mut sc = Scatter::new(q, model.particles.len(), blocks);
        sc.place_cracks(&e.crack_particle);
        let chunk = sc.chunk();
        for (b, mut block) in sc.parts().into_iter().enumerate() {
            // Stale values from an earlier pass are zeroed.
            block.enriched.fill(SVector::repeat(1.0));
            block.zero();
            for point in b * chunk..((b + 1) * chunk).min(q.len()) {
                add(&mut block, q, point, &pk1[point]);
                add_enriched(&mut block, e, q, point, &pk1[point]);
            }
        }
        let (mut scattered, mut gathered) = (0, 0);
        let mut entries = 0;
        for c in 0..e.cracks {
            let want = e.gathered_force(q, &pk1, c);
            let bits = |v: SVector<f64, 2>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            match sc.enriched_force(c) {
                Some(got) => {
                    assert_eq!(bits(got), bits(want), "enrichment {c}, {blocks} blocks");
                    scattered += 1;
                }
                None => {
                    gathered += 1;
                    entries += q.by_particle.range(e.crack_particle[c] as usize).len();
                }
            }
            // Scattered exactly where the particle is held whole by a block.
            let whole = sc.owner[e.crack_particle[c] as usize] != SHARED;
            assert_eq!(sc.enriched_force(c).is_some(), whole, "enrichment {c}");
        }
        assert_eq!(sc.shared_crack_entries(q), entries);
        assert_eq!(sc.enriched_bytes(), scattered * std::mem::size_of::<SVector<f64, 2>>());
        (scattered, gathered)
    }

    #[test]
    fn scattered_enriched_forces_are_bitwise_the_gathered_ones_for_any_blocks() {
        let (model, e) = cracked_plate();
        let enriched: std::collections::HashSet<u32> = e.crack_particle.iter().copied().collect();
        assert!(
            e.cracks > 100 && enriched.len() < e.cracks,
            "{} enrichments on {} particles: few, or none with two",
            e.cracks,
            enriched.len()
        );
        for blocks in [1, 2, 3, 7, 64, 10_000] {
            let (scattered, gathered) = check_enriched(&model, &e, blocks);
            assert_eq!(scattered + gathered, e.cracks);
            if blocks == 1 {
                assert_eq!(gathered, 0, "one block holds every particle whole");
            } else if blocks <= 7 {
                assert!(
                    scattered > 0 && gathered > 0,
                    "{blocks} blocks: {scattered} scattered, {gathered} gathered"
                );
            } else if blocks >= 10_000 {
                assert_eq!(scattered, 0, "one point per block");
            }
        }
    }

    /// Enrichments placed as they come (the list extended) are placed as
    /// the whole list at once; a list that does not extend the last one
    /// (fewer, or others) is placed anew.
    #[test]
    fn enrichments_placed_as_they_come_are_placed_as_at_once() {
        let (model, e) = cracked_plate();
        let q = &model.quadrature;
        let all = &e.crack_particle;
        let mut once = Scatter::new(q, model.particles.len(), 3);
        once.place_cracks(all);
        let mut grown = Scatter::new(q, model.particles.len(), 3);
        for n in [0, 1, 40, 41, all.len()] {
            grown.place_cracks(&all[..n]);
        }
        let placed = |sc: &Scatter<2>| (sc.crack_owner.clone(), sc.crack_particle.clone(), sc.enriched_bytes());
        assert_eq!(placed(&grown), placed(&once));
        grown.place_cracks(&all[..30]);
        once = Scatter::new(q, model.particles.len(), 3);
        once.place_cracks(&all[..30]);
        assert_eq!(placed(&grown), placed(&once), "fewer enrichments");
        let mut other = all[..30].to_vec();
        other[5] = other[6];
        grown.place_cracks(&other);
        once = Scatter::new(q, model.particles.len(), 3);
        once.place_cracks(&other);
        assert_eq!(placed(&grown), placed(&once), "another particle at enrichment 5");
    }
}
