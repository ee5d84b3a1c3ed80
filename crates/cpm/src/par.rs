//! Many ranks: the communicator (one rank, or MPI ranks with the `mpi`
//! feature), the partition of particles and quadrature points among the
//! ranks, the halo, and the exchanges and sums that keep every result
//! bitwise that of one rank.
//!
//! Particles and points are sorted along a Morton curve (model.rs), and
//! each rank owns one contiguous range of each, balanced by the stored
//! entries its passes stream. A rank computes the stress pass on its own
//! points and the force pass on its own particles with the same gather
//! code as one rank. Elastic runs then exchange the halo ([`Halo`]: the
//! ghosts' displacements and stresses) and sum energies by chunks, each
//! chunk by its owner ([`sum_over_ranks`]); runs with fracture gather every
//! rank's ranges to every rank ([`share`]) and run the crack passes on the
//! whole state, as one rank would. No sum is split across ranks in a new
//! order, so no result depends on the rank count.
//!
//! Every rank holds the whole model and whole-sized arrays (memory is not
//! distributed yet); docs/mpi.md says what is left.

use crate::dim::{Dim, Dimension};
use crate::model::Model;
use crate::quadrature::Rows;
use rayon::prelude::*;
use std::ops::Range;

/// The ranks a run is spread over.
pub trait Comm: std::fmt::Debug + Sync {
    /// This rank, `0..size`.
    fn rank(&self) -> usize;
    /// Number of ranks.
    fn size(&self) -> usize;
    /// On entry `data[displacement k .. + counts[k]]` holds rank k's block
    /// on rank k; on return every rank holds every block.
    fn all_gather_blocks(&self, data: &mut [f64], counts: &[usize]);
    /// Every rank sends `send[displacement k .. + send_counts[k]]` to rank
    /// k and receives rank k's into `recv[displacement k .. + recv_counts[k]]`.
    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]);
    /// Sums `data` over the ranks, in place. Exact where each entry is
    /// non-zero on at most one rank (its owner): x + 0 is x.
    fn sum_owned(&self, data: &mut [f64]);
    /// Bitwise OR of `flags` over the ranks (every rank gets it).
    fn any(&self, flags: u32) -> u32;
    /// Stops every rank with exit code `code` (after this rank's message
    /// is printed): no rank waits for one that failed.
    fn abort(&self, code: i32) -> !;
    /// Whether this rank writes the run's files and prints its console
    /// output (rank 0).
    fn is_root(&self) -> bool {
        self.rank() == 0
    }
    /// Ranks on this rank's node (sharing its cores).
    fn local_size(&self) -> usize {
        1
    }
}

/// One rank: every exchange is a no-op.
#[derive(Debug, Clone, Copy, Default)]
pub struct Serial;

impl Comm for Serial {
    fn rank(&self) -> usize {
        0
    }
    fn size(&self) -> usize {
        1
    }
    fn all_gather_blocks(&self, _data: &mut [f64], _counts: &[usize]) {}
    fn all_to_all(&self, send: &[f64], _send_counts: &[usize], recv: &mut [f64], _recv_counts: &[usize]) {
        recv.copy_from_slice(send);
    }
    fn sum_owned(&self, _data: &mut [f64]) {}
    fn any(&self, flags: u32) -> u32 {
        flags
    }
    fn abort(&self, code: i32) -> ! {
        std::process::exit(code)
    }
}

/// Ranks as threads of one process: the many-rank code paths (the halo,
/// the shared ranges, the sums over ranks, the stop flags) without MPI,
/// for tests that must run in the plain `cargo test`. Each collective
/// posts this rank's part in a slot, waits for every rank, reads, and
/// waits again before the slots are reused: the data move as MPI moves
/// them, so a rank count changes nothing but which rank computes what.
/// Made by [`Threads::run`].
#[derive(Debug)]
pub struct Threads {
    rank: usize,
    shared: std::sync::Arc<ThreadSlots>,
}

/// What the rank threads of [`Threads`] share.
#[derive(Debug)]
struct ThreadSlots {
    size: usize,
    barrier: std::sync::Barrier,
    slots: std::sync::Mutex<Vec<Vec<f64>>>,
}

impl Threads {
    /// Runs `f` on `size` ranks, each a thread of its own with its
    /// communicator, and returns their results in rank order. A panic on
    /// one rank is a panic of the call (the others may then wait in a
    /// collective forever: tests only).
    pub fn run<R: Send>(size: usize, f: impl Fn(&dyn Comm) -> R + Sync) -> Vec<R> {
        assert!(size >= 1, "at least one rank");
        let shared = std::sync::Arc::new(ThreadSlots {
            size,
            barrier: std::sync::Barrier::new(size),
            slots: std::sync::Mutex::new(vec![Vec::new(); size]),
        });
        std::thread::scope(|scope| {
            let handles: Vec<_> = (0..size)
                .map(|rank| {
                    let comm = Threads {
                        rank,
                        shared: shared.clone(),
                    };
                    let f = &f;
                    scope.spawn(move || f(&comm))
                })
                .collect();
            handles
                .into_iter()
                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
                .collect()
        })
    }

    /// Posts `mine`, waits for every rank's, calls `read` on all of them
    /// in rank order, and waits until every rank has read.
    fn collective<T>(&self, mine: Vec<f64>, read: impl FnOnce(&[Vec<f64>]) -> T) -> T {
        let s = &self.shared;
        s.slots.lock().expect("the slots")[self.rank] = mine;
        s.barrier.wait();
        let out = read(&s.slots.lock().expect("the slots"));
        s.barrier.wait();
        out
    }
}

/// The offsets of consecutive blocks of `counts` entries.
fn displacements(counts: &[usize]) -> Vec<usize> {
    counts
        .iter()
        .scan(0, |acc, &c| {
            let d = *acc;
            *acc += c;
            Some(d)
        })
        .collect()
}

impl Comm for Threads {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.shared.size
    }
    fn all_gather_blocks(&self, data: &mut [f64], counts: &[usize]) {
        let at = displacements(counts);
        let own = data[at[self.rank]..at[self.rank] + counts[self.rank]].to_vec();
        self.collective(own, |all| {
            for (k, block) in all.iter().enumerate() {
                data[at[k]..at[k] + counts[k]].copy_from_slice(block);
            }
        });
    }
    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]) {
        // Posted: this rank's counts for every rank, then its blocks.
        let size = self.shared.size;
        let mut mine: Vec<f64> = send_counts.iter().map(|&c| c as f64).collect();
        mine.extend_from_slice(send);
        let into = displacements(recv_counts);
        self.collective(mine, |all| {
            for (k, theirs) in all.iter().enumerate() {
                let counts: Vec<usize> = theirs[..size].iter().map(|&c| c as usize).collect();
                assert_eq!(
                    counts[self.rank], recv_counts[k],
                    "rank {k} sends what rank {} expects",
                    self.rank
                );
                let at = size + displacements(&counts)[self.rank];
                recv[into[k]..into[k] + recv_counts[k]].copy_from_slice(&theirs[at..at + recv_counts[k]]);
            }
        });
    }
    fn sum_owned(&self, data: &mut [f64]) {
        self.collective(data.to_vec(), |all| {
            for (j, x) in data.iter_mut().enumerate() {
                *x = all.iter().map(|v| v[j]).sum();
            }
        });
    }
    fn any(&self, flags: u32) -> u32 {
        self.collective(vec![f64::from(flags)], |all| {
            all.iter().fold(0, |acc, v| acc | v[0] as u32)
        })
    }
    fn abort(&self, code: i32) -> ! {
        panic!("rank {} aborts with exit code {code}", self.rank)
    }
}

/// MPI ranks (the `mpi` feature): `MPI_COMM_WORLD`.
#[cfg(feature = "mpi")]
pub struct Mpi {
    rank: usize,
    size: usize,
    local_size: usize,
}

#[cfg(feature = "mpi")]
impl std::fmt::Debug for Mpi {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Mpi(rank {} of {})", self.rank, self.size)
    }
}

#[cfg(feature = "mpi")]
impl Mpi {
    /// The world of an initialised MPI universe.
    pub fn world(universe: &mpi::environment::Universe) -> Self {
        use mpi::traits::*;
        let world = universe.world();
        let local_size = world.split_shared(world.rank()).size() as usize;
        Mpi {
            rank: world.rank() as usize,
            size: world.size() as usize,
            local_size,
        }
    }
}

/// MPI, initialised for this process (the `mpi` feature); dropping it
/// finalises MPI.
#[cfg(feature = "mpi")]
pub struct Universe(mpi::environment::Universe);

#[cfg(feature = "mpi")]
impl Universe {
    /// Initialises MPI (threads may run, only the main thread calls MPI);
    /// `None` if it was initialised before.
    pub fn init() -> Option<Self> {
        mpi::initialize_with_threading(mpi::Threading::Funneled).map(|(u, _)| Universe(u))
    }

    /// The world communicator.
    pub fn world(&self) -> Mpi {
        Mpi::world(&self.0)
    }
}

/// The world communicator (a handle made per call: MPI's handles are not
/// `Sync`, the world is there from initialisation to the end).
#[cfg(feature = "mpi")]
fn world() -> mpi::topology::SimpleCommunicator {
    mpi::topology::SimpleCommunicator::world()
}

#[cfg(feature = "mpi")]
impl Comm for Mpi {
    fn rank(&self) -> usize {
        self.rank
    }
    fn size(&self) -> usize {
        self.size
    }
    fn all_gather_blocks(&self, data: &mut [f64], counts: &[usize]) {
        use mpi::datatype::PartitionMut;
        use mpi::traits::*;
        let displs: Vec<mpi::Count> = displacements(counts).iter().map(|&d| d as mpi::Count).collect();
        let own = displs[self.rank] as usize..displs[self.rank] as usize + counts[self.rank];
        let send = data[own].to_vec();
        let counts: Vec<mpi::Count> = counts.iter().map(|&c| c as mpi::Count).collect();
        let mut part = PartitionMut::new(data, &counts[..], &displs[..]);
        world().all_gather_varcount_into(&send[..], &mut part);
    }
    fn all_to_all(&self, send: &[f64], send_counts: &[usize], recv: &mut [f64], recv_counts: &[usize]) {
        use mpi::datatype::{Partition as Part, PartitionMut};
        use mpi::traits::*;
        let displs = |c: &[usize]| -> Vec<mpi::Count> { displacements(c).iter().map(|&d| d as mpi::Count).collect() };
        let (sd, rd) = (displs(send_counts), displs(recv_counts));
        let sc: Vec<mpi::Count> = send_counts.iter().map(|&c| c as mpi::Count).collect();
        let rc: Vec<mpi::Count> = recv_counts.iter().map(|&c| c as mpi::Count).collect();
        let out = Part::new(send, &sc[..], &sd[..]);
        let mut into = PartitionMut::new(recv, &rc[..], &rd[..]);
        world().all_to_all_varcount_into(&out, &mut into);
    }
    fn sum_owned(&self, data: &mut [f64]) {
        use mpi::collective::SystemOperation;
        use mpi::traits::*;
        let send = data.to_vec();
        world().all_reduce_into(&send[..], data, SystemOperation::sum());
    }
    fn any(&self, flags: u32) -> u32 {
        use mpi::collective::SystemOperation;
        use mpi::traits::*;
        let mut out = 0u32;
        world().all_reduce_into(&flags, &mut out, SystemOperation::bitwise_or());
        out
    }
    fn abort(&self, code: i32) -> ! {
        use mpi::traits::*;
        world().abort(code)
    }
    fn local_size(&self) -> usize {
        self.local_size
    }
}

/// Entries per chunk of a deterministic reduction (the ranks' ranges are
/// cut at multiples of it, so that each chunk is one rank's: below).
pub(crate) const CHUNK: usize = 2048;

/// The sums of the chunks `chunks` of `f(i)`, `i in 0..n`, each summed in
/// index order (in parallel over the chunks).
pub(crate) fn chunk_sums<T, F>(n: usize, chunks: std::ops::Range<usize>, f: F) -> Vec<T>
where
    T: std::iter::Sum<T> + Send,
    F: Fn(usize) -> T + Sync,
{
    chunks
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum())
        .collect()
}

/// Which contiguous range of particles and of quadrature points each rank owns.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Partition {
    /// Particles of rank k: `particles[k]`.
    pub particles: Vec<Range<usize>>,
    /// Quadrature points of rank k: `points[k]`.
    pub points: Vec<Range<usize>>,
}

/// What one rank holds and would exchange (`cpm check`).
#[derive(Debug, Clone, PartialEq)]
pub struct RankLoad {
    /// Particles it owns.
    pub particles: usize,
    /// Quadrature points it owns.
    pub points: usize,
    /// Shape-function entries its stress and force passes stream.
    pub entries: usize,
    /// Particles of other ranks in its points' supports (the displacement halo).
    pub ghost_particles: usize,
    /// Points of other ranks whose stress its particles gather (the stress halo).
    pub ghost_points: usize,
    /// Bytes the halo exchange brings it per step: the ghosts'
    /// displacements and stresses (what an elastic run exchanges).
    pub halo_bytes: usize,
    /// Bytes the exchange of whole ranges brings it per step: every other
    /// rank's stresses, forces and velocities (what a run with fracture
    /// exchanges, at least).
    pub exchanged_bytes: usize,
}

/// Cuts `0..n` into `parts` contiguous ranges of about equal `cost` (the
/// cost of item i is `cost(i)`), each cut at the nearest multiple of
/// `align`; cuts depend only on the costs.
pub fn balanced(n: usize, parts: usize, align: usize, cost: impl Fn(usize) -> usize) -> Vec<Range<usize>> {
    let total: usize = (0..n).map(&cost).sum();
    let mut out = Vec::with_capacity(parts);
    let (mut start, mut acc, mut i) = (0, 0usize, 0);
    for k in 1..=parts {
        // Smallest i with acc(i) >= k/parts of the total.
        let target = (total as u128 * k as u128).div_ceil(parts as u128) as usize;
        while i < n && acc < target {
            acc += cost(i);
            i += 1;
        }
        let end = if k == parts {
            n
        } else {
            ((i + align / 2) / align * align).clamp(start, n)
        };
        out.push(start..end);
        start = end;
    }
    out
}

impl Partition {
    /// One range for a single rank.
    pub fn whole<const D: usize>(model: &Model<D>) -> Self
    where
        Dim: Dimension<D>,
    {
        Partition {
            particles: std::iter::once(0..model.particles.len()).collect(),
            points: std::iter::once(0..model.quadrature.len()).collect(),
        }
    }

    /// Ranges for `ranks` ranks, balanced by stored entries: the stress
    /// pass streams a point's row, the force pass a particle's column.
    /// Without fracture (the halo exchange: each rank sums its own
    /// entries) the cuts fall on multiples of the reduction chunk, so that
    /// a rank's sums are whole chunks of the one-rank sum ([`CHUNK`]).
    pub fn new<const D: usize>(model: &Model<D>, ranks: usize) -> Self
    where
        Dim: Dimension<D>,
    {
        let q = &model.quadrature;
        let rows = &q.rows;
        let cols = &q.by_particle;
        let align = if model.fracture.is_none() { CHUNK } else { 1 };
        Partition {
            particles: balanced(model.particles.len(), ranks.max(1), align, |i| cols.range(i).len() + 1),
            points: balanced(q.len(), ranks.max(1), align, |p| rows.range(p).len() + 1),
        }
    }

    /// Number of ranks.
    pub fn ranks(&self) -> usize {
        self.particles.len()
    }

    /// What each rank owns, its ghosts and the bytes it would exchange.
    pub fn loads<const D: usize>(&self, model: &Model<D>) -> Vec<RankLoad>
    where
        Dim: Dimension<D>,
    {
        let q = &model.quadrature;
        let (rows, cols) = (&q.rows, &q.by_particle);
        let (n, m) = (model.particles.len(), q.len());
        let per_point = D * D * 8;
        let per_particle = 2 * D * 8;
        (0..self.ranks())
            .map(|k| {
                let (pr, qr) = (self.particles[k].clone(), self.points[k].clone());
                let ghost_particles = ghosts(rows, qr.clone(), &pr);
                let ghost_points = ghosts(cols, pr.clone(), &qr);
                let entries = qr.clone().map(|p| rows.range(p).len()).sum::<usize>()
                    + pr.clone().map(|i| cols.range(i).len()).sum::<usize>();
                RankLoad {
                    particles: pr.len(),
                    points: qr.len(),
                    entries,
                    ghost_particles: ghost_particles.len(),
                    ghost_points: ghost_points.len(),
                    halo_bytes: ghost_particles.len() * D * 8 + ghost_points.len() * per_point,
                    exchanged_bytes: (m - qr.len()) * per_point + (n - pr.len()) * per_particle,
                }
            })
            .collect()
    }
}

/// The columns that the rows `of` of `rows` reference outside `own`,
/// sorted, each once: a rank's ghosts (the particles its points' rows read,
/// or the points its particles' columns gather).
fn ghosts<const D: usize>(rows: &Rows<D>, of: Range<usize>, own: &Range<usize>) -> Vec<u32> {
    let mut v: Vec<u32> = of
        .flat_map(|r| rows.range(r).map(|e| rows.index[e]))
        .filter(|&i| !own.contains(&(i as usize)))
        .collect();
    v.sort_unstable();
    v.dedup();
    v
}

/// Which entries a rank sends to and receives from each rank in a halo exchange.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Exchange {
    /// `send[k]`: this rank's entries that rank k needs, in index order.
    pub send: Vec<Vec<u32>>,
    /// `recv[k]`: rank k's entries that this rank needs, in index order.
    pub recv: Vec<Vec<u32>>,
}

/// The halo of one rank: the ghost particles whose displacements its
/// points' rows read, and the ghost points whose stresses its particles'
/// columns gather.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Halo {
    /// Displacements, after the drift.
    pub particles: Exchange,
    /// First Piola-Kirchhoff stresses, after the stress pass.
    pub points: Exchange,
}

impl Halo {
    /// Rank `rank`'s halo under `part` (every rank computes every rank's
    /// needs from the model: no message is needed to set it up).
    pub fn new<const D: usize>(model: &Model<D>, part: &Partition, rank: usize) -> Self
    where
        Dim: Dimension<D>,
    {
        let q = &model.quadrature;
        let (rows, cols) = (&q.rows, &q.by_particle);
        let ranks = part.ranks();
        // needs[k]: what rank k reads of other ranks, sorted.
        let particle_needs: Vec<Vec<u32>> = (0..ranks)
            .map(|k| ghosts(rows, part.points[k].clone(), &part.particles[k]))
            .collect();
        let point_needs: Vec<Vec<u32>> = (0..ranks)
            .map(|k| ghosts(cols, part.particles[k].clone(), &part.points[k]))
            .collect();
        let exchange = |needs: &[Vec<u32>], owned: &[Range<usize>]| Exchange {
            send: (0..ranks)
                .map(|k| {
                    needs[k]
                        .iter()
                        .copied()
                        .filter(|&i| owned[rank].contains(&(i as usize)))
                        .collect()
                })
                .collect(),
            recv: (0..ranks)
                .map(|k| {
                    needs[rank]
                        .iter()
                        .copied()
                        .filter(|&i| owned[k].contains(&(i as usize)))
                        .collect()
                })
                .collect(),
        };
        Halo {
            particles: exchange(&particle_needs, &part.particles),
            points: exchange(&point_needs, &part.points),
        }
    }
}

/// Brings the ghost entries of `data` from their owners (`ex`); returns
/// the bytes received.
pub fn exchange<T: bytemuck::Pod>(comm: &dyn Comm, data: &mut [T], ex: &Exchange) -> usize {
    let per = std::mem::size_of::<T>() / 8;
    let send_counts: Vec<usize> = ex.send.iter().map(|v| v.len() * per).collect();
    let recv_counts: Vec<usize> = ex.recv.iter().map(|v| v.len() * per).collect();
    let mut send = Vec::with_capacity(send_counts.iter().sum());
    for i in ex.send.iter().flatten() {
        send.extend_from_slice(bytemuck::cast_slice::<T, f64>(std::slice::from_ref(&data[*i as usize])));
    }
    let mut recv = vec![0.0; recv_counts.iter().sum()];
    comm.all_to_all(&send, &send_counts, &mut recv, &recv_counts);
    for (j, i) in ex.recv.iter().flatten().enumerate() {
        data[*i as usize] = bytemuck::cast_slice::<f64, T>(&recv[j * per..(j + 1) * per])[0];
    }
    recv.len() * 8
}

/// [`crate::solver::deterministic_sum`] of `f` over `0..n`, each rank
/// summing the chunks of its range `own` (cut at chunk multiples): the
/// chunk sums gathered and added in order, bitwise the one-rank sum.
pub fn sum_over_ranks<F>(comm: &dyn Comm, n: usize, ranges: &[Range<usize>], f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    gathered_chunk_sums(comm, n, ranges, |c| chunk_sums::<f64, _>(n, c, &f), 1, |x| x[0])
        .iter()
        .sum()
}

/// The vector form of [`sum_over_ranks`].
pub fn vector_sum_over_ranks<const D: usize, F>(
    comm: &dyn Comm,
    n: usize,
    ranges: &[Range<usize>],
    f: F,
) -> nalgebra::SVector<f64, D>
where
    F: Fn(usize) -> nalgebra::SVector<f64, D> + Sync,
{
    gathered_chunk_sums(
        comm,
        n,
        ranges,
        |c| chunk_sums::<nalgebra::SVector<f64, D>, _>(n, c, &f),
        D,
        nalgebra::SVector::<f64, D>::from_column_slice,
    )
    .iter()
    .sum()
}

/// Every chunk's sum, in order, each computed by the rank whose range holds it.
fn gathered_chunk_sums<T>(
    comm: &dyn Comm,
    n: usize,
    ranges: &[Range<usize>],
    sums: impl Fn(Range<usize>) -> Vec<T>,
    per: usize,
    read: impl Fn(&[f64]) -> T,
) -> Vec<T>
where
    T: bytemuck::Pod,
{
    let chunks = n.div_ceil(CHUNK);
    let of = |r: &Range<usize>| {
        if r.is_empty() {
            0..0
        } else {
            r.start / CHUNK..r.end.div_ceil(CHUNK).min(chunks)
        }
    };
    let mut all = vec![0.0; chunks * per];
    let own = of(&ranges[comm.rank()]);
    let mine = sums(own.clone());
    all[own.start * per..own.end * per].copy_from_slice(bytemuck::cast_slice(&mine));
    let counts: Vec<usize> = ranges.iter().map(|r| of(r).len() * per).collect();
    comm.all_gather_blocks(&mut all, &counts);
    all.chunks(per).map(read).collect()
}

/// Fills every rank's range of `data` from its owner (`ranges[k]` is rank
/// k's), in place (the values travel as doubles). Returns the bytes received.
pub fn share<T: bytemuck::Pod>(comm: &dyn Comm, data: &mut [T], ranges: &[Range<usize>]) -> usize {
    if comm.size() == 1 {
        return 0;
    }
    let per = std::mem::size_of::<T>() / 8;
    let own = ranges[comm.rank()].len();
    let received = (data.len() - own) * std::mem::size_of::<T>();
    let flat: &mut [f64] = bytemuck::cast_slice_mut(data);
    let counts: Vec<usize> = ranges.iter().map(|r| r.len() * per).collect();
    comm.all_gather_blocks(flat, &counts);
    received
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The thread ranks' collectives move the data as MPI's do: blocks of
    /// uneven sizes gathered in place, personal blocks exchanged (some
    /// empty), sums and ORs over the ranks; results in rank order.
    #[test]
    fn thread_ranks_gather_exchange_sum_and_or() {
        let out = Threads::run(3, |comm| {
            let r = comm.rank();
            assert_eq!(comm.size(), 3);
            // Rank r's block: r + 1 values 10 r + j.
            let counts = [1, 2, 3];
            let at = displacements(&counts);
            let mut data = vec![-1.0; 6];
            for j in 0..counts[r] {
                data[at[r] + j] = (10 * r + j) as f64;
            }
            comm.all_gather_blocks(&mut data, &counts);
            // To rank k, rank r sends r + k values 100 r + 10 k + j.
            let send_counts: Vec<usize> = (0..3).map(|k| r + k).collect();
            let send: Vec<f64> = (0..3)
                .flat_map(|k| (0..r + k).map(move |j| (100 * r + 10 * k + j) as f64))
                .collect();
            let recv_counts: Vec<usize> = (0..3).map(|k| k + r).collect();
            let mut recv = vec![0.0; recv_counts.iter().sum()];
            comm.all_to_all(&send, &send_counts, &mut recv, &recv_counts);
            let mut owned = vec![0.0; 3];
            owned[r] = 0.5 + r as f64;
            comm.sum_owned(&mut owned);
            (data, recv, owned, comm.any(1 << r))
        });
        for (r, (data, recv, owned, any)) in out.iter().enumerate() {
            assert_eq!(data, &vec![0.0, 10.0, 11.0, 20.0, 21.0, 22.0], "rank {r}");
            let want: Vec<f64> = (0..3)
                .flat_map(|k| (0..k + r).map(move |j| (100 * k + 10 * r + j) as f64))
                .collect();
            assert_eq!(recv, &want, "rank {r}");
            assert_eq!(owned, &vec![0.5, 1.5, 2.5]);
            assert_eq!(*any, 7);
        }
        assert_eq!(Threads::run(1, |comm| comm.any(4)), vec![4]);
    }

    #[test]
    fn balanced_ranges_cover_everything_in_order_with_equal_cost() {
        let r = balanced(10, 3, 1, |_| 1);
        assert_eq!(r, vec![0..4, 4..7, 7..10]);
        // Cut at multiples of 4: the nearest to 4 and 7.
        let r = balanced(10, 3, 4, |_| 1);
        assert_eq!(r, vec![0..4, 4..8, 8..10]);
        let r = balanced(10, 1, 1, |_| 1);
        assert_eq!(r.len(), 1);
        assert_eq!(r[0], 0..10);
        // Uneven costs: the heavy items split evenly.
        let r = balanced(6, 2, 1, |i| if i < 2 { 10 } else { 1 });
        assert_eq!(r, vec![0..2, 2..6]);
        // More ranks than items: empty ranges at the end, still a cover.
        let r = balanced(2, 4, 1, |_| 1);
        assert_eq!(r.iter().map(|r| r.len()).sum::<usize>(), 2);
        assert_eq!(r.last().map(|r| r.end), Some(2));
        for w in r.windows(2) {
            assert_eq!(w[0].end, w[1].start);
        }
    }
}
