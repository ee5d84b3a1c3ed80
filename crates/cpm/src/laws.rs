//! Analytic laws of dynamic fragmentation under a constant strain rate
//! (BENCHMARKS.md B5, MODEL.md 5): Grady's energy balance, Glenn and
//! Chudnovsky's, Zhou-Molinari-Ramesh's fit of cohesive simulations, and
//! Mott's obscuration estimate for a Weibull flaw population.
//!
//! Symbols: `c = sqrt(E/rho)`, `s0 = E G_c / sigma_c^2`, `t0 = s0 / c`,
//! `eps_dot0 = c sigma_c^3 / (E^2 G_c)`, `e = eps_dot / eps_dot0`; sizes are
//! 1D spacings between cracks (the arc length of a ring's fragments).

/// The material and rate of a fragmentation problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Problem {
    /// Young's modulus E (Pa).
    pub youngs_modulus: f64,
    /// Density rho (kg/m^3).
    pub density: f64,
    /// Cohesive strength sigma_c (Pa).
    pub strength: f64,
    /// Fracture energy G_c (J/m^2).
    pub fracture_energy: f64,
    /// Strain rate (1/s).
    pub strain_rate: f64,
}

impl Problem {
    /// The problem of a case with fracture (nominal E, rho, sigma_c, G_f)
    /// at `strain_rate`; `None` without fracture.
    pub fn of_case(case: &crate::Case, strain_rate: f64) -> Option<Self> {
        let f = case.fracture.as_ref()?;
        Some(Problem {
            youngs_modulus: case.material.youngs_modulus,
            density: case.material.density,
            strength: f.cohesive.strength,
            fracture_energy: f.cohesive.fracture_energy,
            strain_rate,
        })
    }

    /// `t_c = sigma_c / (E eps_dot)`: when a uniform stretch reaches the
    /// strength (s).
    pub fn t_c(&self) -> f64 {
        self.strength / (self.youngs_modulus * self.strain_rate)
    }

    /// Bar speed `sqrt(E/rho)` (m/s).
    pub fn bar_speed(&self) -> f64 {
        (self.youngs_modulus / self.density).sqrt()
    }

    /// Characteristic size `s0 = E G_c / sigma_c^2` (m).
    pub fn s0(&self) -> f64 {
        self.youngs_modulus * self.fracture_energy / (self.strength * self.strength)
    }

    /// Characteristic strain rate `eps_dot0 = c sigma_c^3 / (E^2 G_c)` (1/s).
    pub fn eps_dot0(&self) -> f64 {
        self.bar_speed() * self.strength.powi(3) / (self.youngs_modulus.powi(2) * self.fracture_energy)
    }

    /// Normalised rate `e = eps_dot / eps_dot0`.
    pub fn normalised_rate(&self) -> f64 {
        self.strain_rate / self.eps_dot0()
    }

    /// Grady (1982): `s = (24 G_c / (rho eps_dot^2))^(1/3)` (m).
    pub fn grady(&self) -> f64 {
        (24.0 * self.fracture_energy / (self.density * self.strain_rate.powi(2))).cbrt()
    }

    /// Glenn and Chudnovsky (1986): `s0 (4/e) sinh(asinh(1.5 e) / 3)` (m).
    pub fn glenn_chudnovsky(&self) -> f64 {
        let e = self.normalised_rate();
        self.s0() * 4.0 / e * ((1.5 * e).asinh() / 3.0).sinh()
    }

    /// Zhou, Molinari and Ramesh (2006): `s0 4.5 / (1 + 4.5 e^(2/3))` (m).
    pub fn zhou_molinari_ramesh(&self) -> f64 {
        let e = self.normalised_rate();
        self.s0() * 4.5 / (1.0 + 4.5 * e.powf(2.0 / 3.0))
    }
}

/// Mott's obscuration estimate in 1D (the Poisson form of Denoual and
/// Hild; a point is free when no flaw in its past cone has activated, since
/// a zone grows at the same speed as the cone): flaws of a Weibull population,
/// `lambda(t) = (E eps_dot t / scale)^m / l0` per unit length with a strength
/// below the stress `E eps_dot t` (`l0` the length of body over which one
/// flaw of strength `scale` is expected), nucleate cracks where no
/// obscuration zone (half-width `k c (t - t_i)`) covers them. As a Poisson
/// process the density of cracks is
/// `N = (lambda_1 m / (m + 1)) a^(-m/(m+1)) Gamma(m/(m+1))`, with
/// `lambda_1 = (E eps_dot / scale)^m / l0` and `a = 2 k c lambda_1 / (m + 1)`;
/// the mean spacing `1/N` is returned (m).
pub fn mott_obscuration(
    youngs_modulus: f64,
    strain_rate: f64,
    modulus: f64,
    scale: f64,
    flaw_length: f64,
    zone_speed: f64,
) -> f64 {
    let m = modulus;
    let lambda1 = (youngs_modulus * strain_rate / scale).powf(m) / flaw_length;
    let a = 2.0 * zone_speed * lambda1 / (m + 1.0);
    let n = lambda1 * m / (m + 1.0) * a.powf(-m / (m + 1.0)) * gamma(m / (m + 1.0));
    1.0 / n
}

/// The Gamma function for `x > 0` (Lanczos, g = 7, relative error ~1e-15).
pub fn gamma(x: f64) -> f64 {
    const G: f64 = 7.0;
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return std::f64::consts::PI / ((std::f64::consts::PI * x).sin() * gamma(1.0 - x));
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + G + 0.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    (2.0 * std::f64::consts::PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Levy & Molinari's ceramic of BENCHMARKS.md B5 at `rate`.
    pub(crate) fn ceramic(rate: f64) -> Problem {
        Problem {
            youngs_modulus: 275e9,
            density: 2750.0,
            strength: 300e6,
            fracture_energy: 100.0,
            strain_rate: rate,
        }
    }

    /// The table of BENCHMARKS.md B5 (values given to 2-3 digits).
    #[test]
    fn the_laws_reproduce_the_benchmark_table() {
        let p = ceramic(1e5);
        assert!((p.s0() - 0.306e-3).abs() < 0.001e-3, "s0 {}", p.s0());
        assert!((p.eps_dot0() - 3.57e4).abs() < 0.01e4, "eps_dot0 {}", p.eps_dot0());
        // rate, ZMR s_bar, GC s_bar, Grady s_bar
        let rows = [
            (1e4, 1.54, 1.95, 6.74),
            (3e4, 0.90, 1.71, 3.24),
            (1e5, 0.45, 1.11, 1.45),
            (3e5, 0.23, 0.62, 0.70),
            (1e6, 0.106, 0.30, 0.31),
        ];
        for (rate, zmr, gc, grady) in rows {
            let p = ceramic(rate);
            let s0 = p.s0();
            for (name, got, want) in [
                ("ZMR", p.zhou_molinari_ramesh() / s0, zmr),
                ("GC", p.glenn_chudnovsky() / s0, gc),
                ("Grady", p.grady() / s0, grady),
            ] {
                assert!(
                    (got - want).abs() < 0.012 * want + 0.003,
                    "{name} at {rate}: {got} vs {want}"
                );
            }
        }
    }

    /// The chain beside a ring: the default case's ring gives one over its
    /// mean circumference with the case's seed, strength distribution and
    /// zones, stretched as a ring; another law or a shape that is not a
    /// ring gives none.
    #[test]
    fn the_ring_chain_is_the_rings_and_only_a_rings() {
        let case = crate::Case::default_case(&[]).expect("the default case");
        let model = crate::build(&case).expect("its model");
        let chain = ring_chain(&case, &model).expect("a ring with the linear law");
        let (_, ri, ro) = <crate::dim::Dim as crate::dim::Dimension<2>>::annulus(&model.shape).expect("a ring");
        assert!((chain.length - std::f64::consts::PI * (ri + ro)).abs() < 1e-15);
        assert!((chain.area - (ro - ri)).abs() < 1e-18);
        assert_eq!(chain.seed, case.seed);
        let f = case.fracture.as_ref().expect("fracture");
        assert_eq!(chain.strength, f.cohesive.strength_distribution);
        assert_eq!(
            chain.problem,
            Problem::of_case(&case, case.strain_rate().expect("a rate")).expect("a problem")
        );
        assert!(chain.zones.is_some(), "the default case's obscuration zones");
        assert_eq!(chain.stretch, crate::chain::Stretch::Ring);
        let other = crate::Case::default_case(&["cohesive.law=exponential".into()]).expect("valid");
        assert!(ring_chain(&other, &crate::build(&other).expect("model")).is_none());
        let strip = crate::Case::from_text(
            "strip.toml",
            include_str!("../../../examples/b3-cohesive-strip.toml"),
            &[],
        )
        .expect("the B3 strip");
        assert!(ring_chain(&strip, &crate::build(&strip).expect("model")).is_none());
    }

    #[test]
    fn gamma_matches_known_values() {
        assert!((gamma(1.0) - 1.0).abs() < 1e-13);
        assert!((gamma(5.0) - 24.0).abs() < 1e-11);
        assert!((gamma(0.5) - std::f64::consts::PI.sqrt()).abs() < 1e-13);
        // Python math.gamma(10/11).
        assert!((gamma(10.0 / 11.0) - 1.061_403_737_912_156_6).abs() < 1e-13);
    }

    /// The closed form against a direct integration of the Poisson process.
    #[test]
    fn mott_estimate_matches_the_integrated_process() {
        let (e, rate, m, scale, l0, kc) = (275e9, 1e5, 10.0, 300e6, 1e-4, 0.5 * 1e4);
        let closed = mott_obscuration(e, rate, m, scale, l0, kc);
        // N = int lambda'(t) exp(-int_0^t lambda'(s) 2 kc (t - s) ds) dt.
        let lambda1 = (e * rate / scale).powf(m) / l0;
        let t_end = 3.0 * scale / (e * rate);
        let steps = 200_000;
        let dt = t_end / steps as f64;
        // `cover` = int_0^t lambda'(s) 2 kc (t - s) ds, whose rate is
        // 2 kc int_0^t lambda'(s) ds = 2 kc lambda1 t^m (midpoint rule).
        let (mut n, mut cover) = (0.0, 0.0_f64);
        for k in 0..steps {
            let t = (k as f64 + 0.5) * dt;
            n += lambda1 * m * t.powf(m - 1.0) * (-cover).exp() * dt;
            cover += 2.0 * kc * lambda1 * t.powf(m) * dt;
        }
        let integrated = 1.0 / n;
        assert!(
            (closed - integrated).abs() < 2e-3 * integrated,
            "{closed} vs {integrated}"
        );
    }
}

/// The laws' predictions for a case, beside the simulated result
/// (`summary.json` key `laws`).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Comparison {
    /// Strain rate of the initial velocity (1/s).
    pub strain_rate: f64,
    /// Normalised rate `e`.
    pub normalised_rate: f64,
    /// `s0` (m).
    pub s0: f64,
    /// Grady's size (m).
    pub grady: f64,
    /// Glenn-Chudnovsky's size (m).
    pub glenn_chudnovsky: f64,
    /// Zhou-Molinari-Ramesh's size (m).
    pub zhou_molinari_ramesh: f64,
    /// Where a law's prediction lies outside its range of validity here.
    pub notes: Vec<String>,
    /// Mott's obscuration estimate (m): for a ring with Weibull strength and
    /// `[obscuration]`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mott: Option<f64>,
    /// For a ring: the mean circumference, over which the laws' sizes give
    /// fragment counts (m).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
    /// The simulated mean size the laws compare with (m): the mean arc
    /// length for a ring, else the mean equivalent diameter.
    pub simulated_mean_size: f64,
    /// What the 1D cohesive chain ([`crate::chain`]) gives at the same
    /// time, for a ring with the linear law (unless too costly to run).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub chain: Option<ChainCount>,
}

/// The 1D cohesive chain's result at a run's time: a ring's circumference
/// unrolled into a periodic bar of the case's material, strain rate,
/// strength distribution, obscuration zones and seed, cohesive interfaces
/// at every eighth of the ZMR size, expanding freely as the ring does
/// ([`crate::chain::Stretch::Ring`]). No bulk damage.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ChainCount {
    /// Time of the count (s).
    pub time: f64,
    /// Elements (interfaces) of the chain.
    pub elements: usize,
    /// Fragments: fully open interfaces (at least 1).
    pub fragments: usize,
    /// Mean arc length of its fragments, its length over the fragments (m).
    pub mean_arc_length: f64,
    /// Interfaces that reached their strength.
    pub inserted: usize,
    /// Cohesive dissipation over `G_c` times the open interfaces.
    pub dissipated_over_open: f64,
}

/// The most element-steps a chain run beside a simulation may take (a few
/// seconds).
const CHAIN_COST_LIMIT: f64 = 2e9;

/// What `chain` gives at `time`, or `None` when it would cost more than
/// [`CHAIN_COST_LIMIT`].
fn chain_count(chain: &crate::chain::Chain, time: f64) -> Option<ChainCount> {
    if time <= 0.0 || chain.cost(time) > CHAIN_COST_LIMIT {
        return None;
    }
    let s = chain.run(&[time]).pop()?;
    Some(ChainCount {
        time,
        elements: chain.elements,
        fragments: s.fragments(),
        mean_arc_length: chain.length / s.fragments() as f64,
        inserted: s.inserted,
        dissipated_over_open: s.dissipated / (chain.problem.fracture_energy * s.open.max(1) as f64),
    })
}

impl Comparison {
    /// The laws' sizes by name, in the order they are reported (Mott only
    /// when it applies) (m).
    pub fn sizes(&self) -> Vec<(&'static str, f64)> {
        let mut v = vec![
            ("Zhou-Molinari-Ramesh", self.zhou_molinari_ramesh),
            ("Glenn-Chudnovsky", self.glenn_chudnovsky),
            ("Grady", self.grady),
        ];
        if let Some(m) = self.mott {
            v.push(("Mott (obscuration)", m));
        }
        v
    }

    /// The fragment count a size means over a ring's circumference.
    pub fn count(&self, size: f64) -> Option<f64> {
        self.length.map(|l| l / size)
    }

    /// The laws for a case with fracture and a strain-rate initial velocity,
    /// with the simulated statistics `fragments` at `time` (s); `None`
    /// otherwise.
    pub fn of<const D: usize>(
        case: &crate::Case,
        model: &crate::Model<D>,
        fragments: &crate::fragments::FragmentSummary,
        time: f64,
    ) -> Option<Self>
    where
        crate::dim::Dim: crate::dim::Dimension<D>,
    {
        let f = case.fracture.as_ref()?;
        let strain_rate = case.strain_rate().filter(|r| *r > 0.0)?;
        let p = Problem::of_case(case, strain_rate)?;
        let ring = <crate::dim::Dim as crate::dim::Dimension<D>>::annulus(&model.shape)
            .map(|(_, inner, outer)| (inner, outer));
        // The laws are for a uniform one-dimensional stretch: a ring
        // expanding radially, or a body stretched along one axis.
        let uniform_stretch = match case.plane()?.initial_velocity {
            crate::case::InitialVelocity::Radial { .. } => ring.is_some(),
            crate::case::InitialVelocity::Linear { .. } => true,
            _ => false,
        };
        if !uniform_stretch {
            return None;
        }
        let mott = match (
            ring,
            f.cohesive.strength_distribution,
            model.fracture.as_ref()?.obscuration,
        ) {
            (
                Some((ri, ro)),
                crate::stochastic::Distribution::Weibull {
                    modulus,
                    scale,
                    reference_volume,
                },
                Some(zones),
            ) => {
                let v0 = reference_volume.unwrap_or(model.measure / model.particles.len() as f64);
                Some(mott_obscuration(
                    p.youngs_modulus,
                    strain_rate,
                    modulus,
                    scale,
                    v0 / (ro - ri),
                    zones.speed,
                ))
            }
            _ => None,
        };
        let mut notes = Vec::new();
        let e = p.normalised_rate();
        if e < 1.0 {
            notes.push(format!(
                "Grady's energy balance is the high-rate limit (e >> 1); at e = {e:.3} it overestimates the size"
            ));
        }
        if let Some(m) = mott {
            let zmr = p.zhou_molinari_ramesh();
            if m < 0.5 * zmr {
                notes.push(format!(
                    "Mott's obscuration estimate ({m:.3e} m) is {:.1} times smaller than ZMR's: zones of this size are closer than the cracks the cohesive release waves leave, so they do not set the spacing (BENCHMARKS.md B6; docs/fragmentation.md): outside its range here",
                    zmr / m
                ));
            }
        }
        Some(Comparison {
            notes,
            strain_rate,
            normalised_rate: p.normalised_rate(),
            s0: p.s0(),
            grady: p.grady(),
            glenn_chudnovsky: p.glenn_chudnovsky(),
            zhou_molinari_ramesh: p.zhou_molinari_ramesh(),
            mott,
            length: ring.map(|(ri, ro)| std::f64::consts::PI * (ri + ro)),
            simulated_mean_size: fragments.mean_arc_length.unwrap_or(fragments.mean_equivalent_diameter),
            chain: ring_chain(case, model).and_then(|chain| chain_count(&chain, time)),
        })
    }
}

/// The 1D cohesive chain beside a ring case (the case's problem at its
/// strain rate, the ring's mean circumference, its strength distribution,
/// seed and obscuration zones, freely expanding as a ring); `None` unless
/// the case is a ring with fracture, the linear law and a strain-rate
/// initial velocity.
pub fn ring_chain<const D: usize>(case: &crate::Case, model: &crate::Model<D>) -> Option<crate::chain::Chain>
where
    crate::dim::Dim: crate::dim::Dimension<D>,
{
    let f = case.fracture.as_ref()?;
    let p = Problem::of_case(case, case.strain_rate().filter(|r| *r > 0.0)?)?;
    let (_, ri, ro) = <crate::dim::Dim as crate::dim::Dimension<D>>::annulus(&model.shape)?;
    if f.cohesive.law != crate::crack::cohesive::CohesiveLaw::Linear {
        return None;
    }
    let length = std::f64::consts::PI * (ri + ro);
    let mut chain = crate::chain::Chain::new(p, length, f.cohesive.strength_distribution, case.seed, ro - ri);
    chain.zones = model.fracture.as_ref().and_then(|x| x.obscuration);
    chain.stretch = crate::chain::Stretch::Ring;
    Some(chain)
}
