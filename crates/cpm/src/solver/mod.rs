//! The explicit step: forces, lumped masses, the stable time step and the
//! central-difference integrator.

pub mod profile;
pub mod scatter;
pub mod state;
pub mod step;
pub mod timestep;

pub use state::{Energy, Schedule, State};
pub use step::{Stepper, Workspace};
pub use timestep::{critical_time_step, CriticalStep};

use crate::par::{chunk_sums, CHUNK};

/// Sum of `f(i)` for `i in 0..n`, bitwise the same for any thread count:
/// fixed chunks are summed in parallel, then the chunk sums in order.
pub fn deterministic_sum<F>(n: usize, f: F) -> f64
where
    F: Fn(usize) -> f64 + Sync,
{
    chunk_sums::<f64, _>(n, 0..n.div_ceil(CHUNK), f).iter().sum()
}

/// Vector sum of `f(i)`, deterministic like [`deterministic_sum`].
pub fn deterministic_vector_sum<const D: usize, F>(n: usize, f: F) -> nalgebra::SVector<f64, D>
where
    F: Fn(usize) -> nalgebra::SVector<f64, D> + Sync,
{
    chunk_sums::<nalgebra::SVector<f64, D>, _>(n, 0..n.div_ceil(CHUNK), f)
        .iter()
        .sum()
}
