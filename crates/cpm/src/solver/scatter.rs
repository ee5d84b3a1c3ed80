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
        Scatter {
            chunk,
            first,
            buffers,
            owner,
            shared_entries,
        }
    }

    /// Number of blocks.
    pub fn blocks(&self) -> usize {
        self.buffers.len()
    }

    /// Points per block.
    pub fn chunk(&self) -> usize {
        self.chunk
    }

    /// Per block, the first particle of its buffer, and the buffers (for
    /// the stress pass to fill, one block per task).
    pub fn parts(&mut self) -> (&[usize], &mut [Vec<SVector<f64, D>>]) {
        (&self.first, &mut self.buffers)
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

/// Adds point `point`'s `P V grad N_I` to the particles of its row, in a
/// block's `buffer` that starts at particle `first` (the same product as
/// the particle-major rows store: `grad N_I * V`, then `P` times it).
#[inline(always)]
pub fn add<const D: usize>(
    buffer: &mut [SVector<f64, D>],
    first: usize,
    q: &Quadrature<D>,
    point: usize,
    p: &SMatrix<f64, D, D>,
) {
    let (index, grad) = q.rows.row(point);
    let w = q.weight[point];
    for (&i, g) in index.iter().zip(grad) {
        buffer[i as usize - first] += p * (g * w);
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
        let (first, buffers) = sc.parts();
        for (b, buffer) in buffers.iter_mut().enumerate() {
            buffer.fill(SVector::zeros());
            for point in b * chunk..((b + 1) * chunk).min(q.len()) {
                add(buffer, first[b], q, point, &pk1[point]);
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
}
