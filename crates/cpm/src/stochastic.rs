//! Reproducible per-particle random numbers from counter-based streams.
//!
//! A value depends only on `(seed, stream, id, draw)`: the case's seed,
//! what it is for (a stream constant per property), the particle's global
//! id and the draw index. No generator state is carried, so the values are
//! the same for any thread count, partitioning or restart.

/// Stream of the lattice jitter.
pub const STREAM_JITTER: u64 = 0x6a69_7474_6572; // "jitter"
/// Stream of the particle strengths.
pub const STREAM_STRENGTH: u64 = 0x7374_7265_6e67; // "streng"
/// Stream of the damage thresholds `eps0`.
pub const STREAM_EPS0: u64 = 0x0065_7073_3030; // "eps00"
/// Stream of the fracture energies.
pub const STREAM_FRACTURE_ENERGY: u64 = 0x0067_665f_6365; // "gf_ce"
/// Stream of the Young's moduli.
pub const STREAM_YOUNGS_MODULUS: u64 = 0x796f_756e_6773; // "youngs"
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

/// A distribution of a material property over particles (MODEL.md 6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Distribution {
    /// The same value everywhere.
    Constant(f64),
    /// Uniform on `[min, max]`.
    Uniform {
        /// Lower end.
        min: f64,
        /// Upper end.
        max: f64,
    },
    /// Normal, truncated to `[min, max]` (by redrawing).
    Normal {
        /// Mean.
        mean: f64,
        /// Standard deviation.
        std: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Lognormal with the given mean and standard deviation of the value,
    /// truncated to `[min, max]`.
    LogNormal {
        /// Mean of the value.
        mean: f64,
        /// Standard deviation of the value.
        std: f64,
        /// Lower bound.
        min: f64,
        /// Upper bound.
        max: f64,
    },
    /// Weibull `x = scale (-(V0/V) ln(1 - U))^(1/m)`; without a reference
    /// volume, `V0/V = 1`.
    Weibull {
        /// Modulus m.
        modulus: f64,
        /// Scale.
        scale: f64,
        /// Reference volume V0 (m^2 in 2D), if volume scaling applies.
        reference_volume: Option<f64>,
    },
}

/// Standard normal quantile (Acklam's rational approximation, relative
/// error below 1.2e-9).
pub fn normal_quantile(p: f64) -> f64 {
    const A: [f64; 6] = [
        -3.969_683_028_665_376e1,
        2.209_460_984_245_205e2,
        -2.759_285_104_469_687e2,
        1.383_577_518_672_69e2,
        -3.066_479_806_614_716e1,
        2.506_628_277_459_239,
    ];
    const B: [f64; 5] = [
        -5.447_609_879_822_406e1,
        1.615_858_368_580_409e2,
        -1.556_989_798_598_866e2,
        6.680_131_188_771_972e1,
        -1.328_068_155_288_572e1,
    ];
    const C: [f64; 6] = [
        -7.784_894_002_430_293e-3,
        -3.223_964_580_411_365e-1,
        -2.400_758_277_161_838,
        -2.549_732_539_343_734,
        4.374_664_141_464_968,
        2.938_163_982_698_783,
    ];
    const D: [f64; 4] = [
        7.784_695_709_041_462e-3,
        3.224_671_290_700_398e-1,
        2.445_134_137_142_996,
        3.754_408_661_907_416,
    ];
    let p = p.clamp(1e-300, 1.0 - 1e-16);
    let lo = 0.024_25;
    if p < lo {
        let q = (-2.0 * p.ln()).sqrt();
        (((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    } else if p <= 1.0 - lo {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    } else {
        let q = (-2.0 * (1.0 - p).ln()).sqrt();
        -(((((C[0] * q + C[1]) * q + C[2]) * q + C[3]) * q + C[4]) * q + C[5])
            / ((((D[0] * q + D[1]) * q + D[2]) * q + D[3]) * q + 1.0)
    }
}

impl Distribution {
    /// The value of particle `id` (volume `volume`) from stream `stream` of `seed`.
    pub fn sample(&self, seed: u64, stream: u64, id: u64, volume: f64) -> f64 {
        let u = |k: u64| uniform(seed, stream, id, k);
        match *self {
            Distribution::Constant(x) => x,
            Distribution::Uniform { min, max } => min + (max - min) * u(0),
            Distribution::Normal { mean, std, min, max } => (0..1000)
                .map(|k| mean + std * normal_quantile(u(k)))
                .find(|x| (min..=max).contains(x))
                .unwrap_or(mean.clamp(min, max)),
            Distribution::LogNormal { mean, std, min, max } => {
                let s2 = (1.0 + (std / mean).powi(2)).ln();
                let mu = mean.ln() - 0.5 * s2;
                (0..1000)
                    .map(|k| (mu + s2.sqrt() * normal_quantile(u(k))).exp())
                    .find(|x| (min..=max).contains(x))
                    .unwrap_or(mean.clamp(min, max))
            }
            Distribution::Weibull {
                modulus,
                scale,
                reference_volume,
            } => {
                let ratio = reference_volume.map_or(1.0, |v0| v0 / volume);
                scale * (-ratio * (1.0 - u(0)).ln()).powf(1.0 / modulus)
            }
        }
    }

    /// The mean (or the scale for Weibull), a nominal value for messages and laws.
    pub fn nominal(&self) -> f64 {
        match *self {
            Distribution::Constant(x) => x,
            Distribution::Uniform { min, max } => 0.5 * (min + max),
            Distribution::Normal { mean, .. } | Distribution::LogNormal { mean, .. } => mean,
            Distribution::Weibull { scale, .. } => scale,
        }
    }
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
    fn distributions_have_their_moments() {
        let n = 100_000u64;
        let mean_of = |d: Distribution| (0..n).map(|i| d.sample(3, STREAM_STRENGTH, i, 1.0)).sum::<f64>() / n as f64;
        let m = mean_of(Distribution::Uniform { min: 2.0, max: 4.0 });
        assert!((m - 3.0).abs() < 0.01, "uniform mean {m}");
        let m = mean_of(Distribution::Normal {
            mean: 5.0,
            std: 1.0,
            min: -1e9,
            max: 1e9,
        });
        assert!((m - 5.0).abs() < 0.01, "normal mean {m}");
        let m = mean_of(Distribution::LogNormal {
            mean: 5.0,
            std: 1.0,
            min: 0.0,
            max: 1e9,
        });
        assert!((m - 5.0).abs() < 0.02, "lognormal mean {m}");
        // Weibull mean = scale Gamma(1 + 1/m); m = 2: sqrt(pi)/2.
        let m = mean_of(Distribution::Weibull {
            modulus: 2.0,
            scale: 1.0,
            reference_volume: None,
        });
        assert!((m - 0.886_226_925_452_758).abs() < 0.005, "weibull mean {m}");
        assert!((normal_quantile(0.975) - 1.959_963_984_540_054).abs() < 1e-8);
    }

    #[test]
    fn streams_and_seeds_differ() {
        assert_ne!(bits(1, 2, 3, 0), bits(2, 2, 3, 0));
        assert_ne!(bits(1, 2, 3, 0), bits(1, 3, 3, 0));
        assert_eq!(bits(1, 2, 3, 4), bits(1, 2, 3, 4));
    }
}
