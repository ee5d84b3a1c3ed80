//! Reproducible per-particle random numbers from counter-based streams.
//!
//! A value depends only on `(seed, stream, id, draw)`: the case's seed,
//! what it is for (a stream constant per property), the particle's global
//! id and the draw index. No generator state is carried, so the values are
//! the same for any thread count, partitioning or restart.

/// Stream of the lattice jitter.
pub const STREAM_JITTER: u64 = 0x6a69_7474_6572; // "jitter"
/// Stream of the power-iteration start vector.
pub const STREAM_POWER_ITERATION: u64 = 0x0070_6f77_6572; // "power"

#[inline]
fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// 64 random bits for `(seed, stream, id, draw)`.
#[inline]
pub fn bits(seed: u64, stream: u64, id: u64, draw: u64) -> u64 {
    let mut h = splitmix64(seed ^ 0x243f_6a88_85a3_08d3);
    h = splitmix64(h ^ stream);
    h = splitmix64(h ^ id);
    splitmix64(h ^ draw)
}

/// A uniform number in `[0, 1)` with 53 random bits.
#[inline]
pub fn uniform(seed: u64, stream: u64, id: u64, draw: u64) -> f64 {
    (bits(seed, stream, id, draw) >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn uniform_has_the_mean_and_variance_of_u01() {
        let n = 200_000;
        let xs: Vec<f64> = (0..n).map(|i| uniform(7, 1, i, 0)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        // Standard error of the mean: sqrt(1/12/n) = 6.5e-4.
        assert!((mean - 0.5).abs() < 3e-3, "mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 2e-3, "variance {var}");
        assert!(xs.iter().all(|&x| (0.0..1.0).contains(&x)));
    }

    #[test]
    fn streams_and_seeds_differ() {
        assert_ne!(bits(1, 2, 3, 0), bits(2, 2, 3, 0));
        assert_ne!(bits(1, 2, 3, 0), bits(1, 3, 3, 0));
        assert_eq!(bits(1, 2, 3, 4), bits(1, 2, 3, 4));
    }
}
