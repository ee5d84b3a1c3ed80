//! Cohesive tractions on crack segments (MODEL.md 4.3): effective opening
//! `delta = sqrt(beta^2 |[[u]]_t|^2 + <[[u]]_n>^2)`, linear or exponential
//! softening, unloading to the origin, a normal penalty on closing.

use crate::stochastic::Distribution;
use nalgebra::SVector;

/// Cohesive softening law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CohesiveLaw {
    /// Linear (Camacho-Ortiz).
    Linear,
    /// Exponential.
    Exponential,
}

/// `[cohesive]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cohesive {
    /// Softening law.
    pub law: CohesiveLaw,
    /// Nominal cohesive strength sigma_c (Pa): the mean (Weibull: the scale)
    /// of `strength_distribution`.
    pub strength: f64,
    /// Strength per particle (the Rankine threshold and the cohesive
    /// strength of its crack).
    pub strength_distribution: Distribution,
    /// Nominal fracture energy G_f (J/m^2): the mean (Weibull: the scale).
    pub fracture_energy: f64,
    /// Fracture energy per particle (that of its crack).
    pub fracture_energy_distribution: Distribution,
    /// Weight of the tangential opening in the effective opening.
    pub beta: f64,
    /// Normal penalty on closing cracks (Pa/m).
    pub contact_penalty: f64,
}

/// Remaining energy fraction at which an exponential segment counts as
/// fully open (`delta_open = (G_f / sigma_c) ln 1000`).
pub const EXPONENTIAL_OPEN_FRACTION: f64 = 1e-3;

/// Fraction of the full-separation opening below which a new crack (no
/// opening beyond it yet) carries the traction it was born with: at zero
/// opening the law's traction has the full strength in the direction of
/// the jump, so a jump of round-off size would set it (a tangential
/// traction of the strength on a crack born under pure tension, which
/// breaks a symmetric problem's symmetry within steps; docs/decisions.md).
pub const BORN_OPENING: f64 = 1e-6;

/// A cohesive law with its derived constants. The strength of a segment
/// is that of the particle that cracked (its initiation threshold, so the
/// law starts where the bulk left off); `params.strength` is the nominal one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// Case parameters.
    pub params: Cohesive,
    /// Opening at which a segment of nominal strength is fully open (m).
    pub delta_open: f64,
    /// Normal contact penalty (Pa/m).
    pub penalty: f64,
}

impl Law {
    /// The law of a case; a zero `contact_penalty` takes `default_penalty`.
    pub fn new(p: &Cohesive, default_penalty: f64) -> Self {
        let penalty = if p.contact_penalty > 0.0 {
            p.contact_penalty
        } else {
            default_penalty
        };
        let mut law = Law {
            params: *p,
            delta_open: 0.0,
            penalty,
        };
        law.delta_open = law.opening(p.strength, p.fracture_energy);
        law
    }

    /// Opening at which a segment of strength `sigma` and fracture energy
    /// `g` is fully open (m).
    pub fn opening(&self, sigma: f64, g: f64) -> f64 {
        match self.params.law {
            CohesiveLaw::Linear => 2.0 * g / sigma,
            CohesiveLaw::Exponential => g / sigma * (1.0 / EXPONENTIAL_OPEN_FRACTION).ln(),
        }
    }

    /// Effective traction on the softening envelope at `delta` for a
    /// segment of strength `sigma` and fracture energy `g` (Pa).
    pub fn envelope(&self, sigma: f64, g: f64, delta: f64) -> f64 {
        self.envelope_opening_at(sigma, g, self.opening(sigma, g), delta)
    }

    /// [`Law::envelope`] given the full-separation opening `open`
    /// ([`Law::opening`] of `sigma` and `g`), for a caller that keeps it.
    pub fn envelope_opening_at(&self, sigma: f64, g: f64, open: f64, delta: f64) -> f64 {
        match self.params.law {
            CohesiveLaw::Linear => (sigma * (1.0 - delta / open)).max(0.0),
            CohesiveLaw::Exponential => {
                if delta >= open {
                    0.0
                } else {
                    sigma * (-sigma * delta / g).exp()
                }
            }
        }
    }

    /// Energy a segment of strength `sigma` and fracture energy `g` has
    /// dissipated per unit length once its largest effective opening is
    /// `delta_max` (J/m^2): the work along the envelope less what unloading
    /// to the origin gives back, `int_0^dmax T d(delta) - T(dmax) dmax / 2`
    /// (`sigma dmax / 2` for the linear law, up to `g`). The effective
    /// opening is the tractions' work conjugate, so this holds in mixed mode.
    pub fn dissipated(&self, sigma: f64, g: f64, delta_max: f64) -> f64 {
        let open = self.opening(sigma, g);
        let d = delta_max.clamp(0.0, open);
        let along = match self.params.law {
            CohesiveLaw::Linear => sigma * d - 0.5 * sigma * d * d / open,
            CohesiveLaw::Exponential => g * (1.0 - (-sigma * d / g).exp()),
        };
        if delta_max >= open {
            along
        } else {
            along - 0.5 * self.envelope(sigma, g, d) * d
        }
    }

    /// The normal jump `[[u]]_n`, the tangential jump `[[u]]_t` and the
    /// effective opening `sqrt(beta^2 |[[u]]_t|^2 + <[[u]]_n>^2)` (m) of
    /// `jump` across a segment of unit normal `n`.
    fn parts<const D: usize>(&self, jump: &SVector<f64, D>, n: &SVector<f64, D>) -> (f64, SVector<f64, D>, f64) {
        let beta = self.params.beta;
        let jn = jump.dot(n);
        let jt = jump - n * jn;
        let open_n = jn.max(0.0);
        (jn, jt, (beta * beta * jt.norm_squared() + open_n * open_n).sqrt())
    }

    /// Effective opening `sqrt(beta^2 |[[u]]_t|^2 + <[[u]]_n>^2)` of `jump`
    /// across a segment of unit normal `n` (m).
    pub fn effective_opening<const D: usize>(&self, jump: &SVector<f64, D>, n: &SVector<f64, D>) -> f64 {
        self.parts(jump, n).2
    }

    /// Whether both openings, `delta` and the largest `delta_max`, are
    /// below [`BORN_OPENING`] of the full-separation opening of a segment
    /// of strength `sigma` and fracture energy `g`.
    fn unopened(&self, sigma: f64, g: f64, delta: f64, delta_max: f64) -> bool {
        let tiny = BORN_OPENING * self.opening(sigma, g);
        delta_max < tiny && delta < tiny
    }

    /// Whether a segment of strength `sigma` and fracture energy `g` with
    /// largest opening `delta_max` and current `jump` still carries the
    /// traction it was born with: both openings below [`BORN_OPENING`] of
    /// its full-separation opening.
    pub fn carries_born_traction<const D: usize>(
        &self,
        sigma: f64,
        g: f64,
        jump: &SVector<f64, D>,
        n: &SVector<f64, D>,
        delta_max: f64,
    ) -> bool {
        self.unopened(sigma, g, self.effective_opening(jump, n), delta_max)
    }

    /// The traction of a crack segment born carrying `born`: `born` while
    /// it [carries it](Law::carries_born_traction) (the history
    /// `delta_max` unchanged), else [`Law::traction`].
    #[allow(clippy::too_many_arguments)]
    pub fn traction_since_birth<const D: usize>(
        &self,
        sigma: f64,
        g: f64,
        jump: &SVector<f64, D>,
        n: &SVector<f64, D>,
        delta_max: &mut f64,
        born: &SVector<f64, D>,
    ) -> SVector<f64, D> {
        let parts = self.parts(jump, n);
        if self.unopened(sigma, g, parts.2, *delta_max) {
            *born
        } else {
            self.traction_of(sigma, g, parts, n, delta_max)
        }
    }

    /// Traction vector for the jump `jump` across a segment of unit normal
    /// `n`, strength `sigma` and fracture energy `g`, updating the history
    /// `delta_max`. Returns the traction the faces carry (it resists opening).
    pub fn traction<const D: usize>(
        &self,
        sigma: f64,
        g: f64,
        jump: &SVector<f64, D>,
        n: &SVector<f64, D>,
        delta_max: &mut f64,
    ) -> SVector<f64, D> {
        self.traction_of(sigma, g, self.parts(jump, n), n, delta_max)
    }

    /// [`Law::traction`] from the jump's [parts](Law::parts).
    fn traction_of<const D: usize>(
        &self,
        sigma: f64,
        g: f64,
        (jn, jt, delta): (f64, SVector<f64, D>, f64),
        n: &SVector<f64, D>,
        delta_max: &mut f64,
    ) -> SVector<f64, D> {
        let open = self.opening(sigma, g);
        let beta = self.params.beta;
        let open_n = jn.max(0.0);
        let mut t = SVector::<f64, D>::zeros();
        if delta > 0.0 && *delta_max < open {
            let teff = if delta >= *delta_max {
                *delta_max = delta;
                self.envelope(sigma, g, delta)
            } else {
                self.envelope(sigma, g, *delta_max) * delta / *delta_max
            };
            t = (jt * (beta * beta) + n * open_n) * (teff / delta);
        } else if delta > *delta_max {
            *delta_max = delta;
        }
        if jn < 0.0 {
            t += n * (self.penalty * jn);
        }
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    fn law(kind: CohesiveLaw) -> Law {
        law_with(kind, 1.0, 0.0)
    }

    fn law_with(kind: CohesiveLaw, beta: f64, contact_penalty: f64) -> Law {
        Law::new(
            &Cohesive {
                law: kind,
                strength: 3e6,
                strength_distribution: crate::stochastic::Distribution::Constant(3e6),
                fracture_energy: 100.0,
                fracture_energy_distribution: crate::stochastic::Distribution::Constant(100.0),
                beta,
                contact_penalty,
            },
            1e15,
        )
    }

    /// Work of the traction over a monotonic opening to full separation is G_f.
    #[test]
    fn monotonic_opening_dissipates_the_fracture_energy() {
        for kind in [CohesiveLaw::Linear, CohesiveLaw::Exponential] {
            let l = law(kind);
            let n = Vector2::new(0.0, 1.0);
            let steps = 200_000;
            let (mut work, mut dmax, mut t_old, mut j_old) = (0.0, 0.0, Vector2::zeros(), Vector2::zeros());
            for k in 1..=steps {
                let j = n * (l.delta_open * k as f64 / steps as f64);
                let t = l.traction(3e6, 100.0, &j, &n, &mut dmax);
                work += 0.5 * (t + t_old).dot(&(j - j_old));
                t_old = t;
                j_old = j;
            }
            let expected = match kind {
                CohesiveLaw::Linear => 100.0,
                CohesiveLaw::Exponential => 100.0 * (1.0 - EXPONENTIAL_OPEN_FRACTION),
            };
            assert!((work - expected).abs() < 1e-3 * expected, "{kind:?}: {work}");
        }
    }

    /// Opening to a part of the full opening, then closing to the origin,
    /// dissipates what `dissipated` says, for both laws, in mode I and in
    /// mixed mode; opening past full separation dissipates the law's total.
    #[test]
    fn dissipation_after_unloading_is_that_of_the_largest_opening() {
        for kind in [CohesiveLaw::Linear, CohesiveLaw::Exponential] {
            let l = law(kind);
            let n = Vector2::new(0.0, 1.0);
            for (frac, dir) in [
                (0.3, Vector2::new(0.0, 1.0)),
                (0.7, Vector2::new(0.6, 0.8)),
                (1.5, Vector2::new(0.0, 1.0)),
            ] {
                let steps = 200_000;
                let peak = dir * (l.delta_open * frac);
                let (mut work, mut dmax, mut t_old, mut j_old) = (0.0, 0.0, Vector2::zeros(), Vector2::zeros());
                for k in 1..=2 * steps {
                    let s = if k <= steps { k } else { 2 * steps - k } as f64 / steps as f64;
                    let j = peak * s;
                    let t = l.traction(3e6, 100.0, &j, &n, &mut dmax);
                    work += 0.5 * (t + t_old).dot(&(j - j_old));
                    t_old = t;
                    j_old = j;
                }
                let expected = l.dissipated(3e6, 100.0, dmax);
                assert!(
                    (work - expected).abs() < 1e-4 * 100.0,
                    "{kind:?} to {frac} of the opening along {dir:?}: work {work}, dissipated {expected}"
                );
                if frac > 1.0 {
                    assert!((expected - l.dissipated(3e6, 100.0, l.delta_open)).abs() < 1e-12);
                }
            }
        }
        let lin = law(CohesiveLaw::Linear);
        assert!((lin.dissipated(3e6, 100.0, 0.25 * lin.delta_open) - 25.0).abs() < 1e-9);
        assert!((lin.dissipated(3e6, 100.0, 2.0 * lin.delta_open) - 100.0).abs() < 1e-9);
    }

    #[test]
    fn unloading_returns_to_the_origin_and_closing_is_penalised() {
        let l = law(CohesiveLaw::Linear);
        let n = Vector2::new(1.0, 0.0);
        let mut dmax = 0.0;
        let t1 = l.traction(3e6, 100.0, &(n * (0.5 * l.delta_open)), &n, &mut dmax);
        let t2 = l.traction(3e6, 100.0, &(n * (0.25 * l.delta_open)), &n, &mut dmax);
        assert!(
            (t2.x - 0.5 * t1.x).abs() < 1e-9 * t1.x,
            "unloading is linear to the origin"
        );
        let t3 = l.traction(3e6, 100.0, &(n * (-1e-6)), &n, &mut dmax);
        assert!(t3.x < 0.0, "closing is resisted");
    }

    #[test]
    fn a_fresh_crack_carries_its_born_traction_until_it_opens_beyond_round_off() {
        let l = law(CohesiveLaw::Linear);
        let (sigma, g) = (3e6, 100.0);
        let open = l.opening(sigma, g);
        let n = Vector2::new(0.0, 1.0);
        // A tangential jump of round-off size: the law alone would put the
        // whole strength along it.
        let noise = Vector2::new(1e-22, 0.0);
        assert!(l.carries_born_traction(sigma, g, &noise, &n, 0.0));
        let mut dmax = 0.0;
        let t = l.traction(sigma, g, &noise, &n, &mut dmax);
        assert!((t.x - sigma).abs() < 1e-6 * sigma && t.y.abs() < 1e-9, "{t:?}");
        // Opened beyond BORN_OPENING, or once opened so far: the law.
        let opened = Vector2::new(0.0, 2.0 * BORN_OPENING * open);
        assert!(!l.carries_born_traction(sigma, g, &opened, &n, 0.0));
        assert!(!l.carries_born_traction(sigma, g, &noise, &n, 2.0 * BORN_OPENING * open));
    }

    /// The effective opening and the traction in mixed mode with a
    /// tangential weight `beta` other than 1 (with `beta = 1` the weight's
    /// square, `beta * beta`, cannot be told from `beta / beta` or `beta`):
    /// `delta = sqrt(beta^2 |j_t|^2 + <j_n>^2)` and
    /// `t = T(delta) / delta (beta^2 j_t + <j_n> n)`, for both laws.
    #[test]
    fn mixed_mode_opening_and_traction_weigh_the_tangential_jump_by_beta_squared() {
        for kind in [CohesiveLaw::Linear, CohesiveLaw::Exponential] {
            let beta = 0.5;
            let l = law_with(kind, beta, 0.0);
            let (sigma, g) = (3e6, 100.0);
            let n = Vector2::new(0.6, 0.8);
            let tangent = Vector2::new(-0.8, 0.6);
            let (jn, jt) = (0.1 * l.delta_open, 0.3 * l.delta_open);
            let jump = n * jn + tangent * jt;
            let delta = (beta * beta * jt * jt + jn * jn).sqrt();
            assert!((l.effective_opening(&jump, &n) - delta).abs() < 1e-15 * l.delta_open);
            let mut dmax = 0.0;
            let t = l.traction(sigma, g, &jump, &n, &mut dmax);
            assert_eq!(dmax, l.effective_opening(&jump, &n), "the history takes the opening");
            let teff = l.envelope(sigma, g, delta);
            let expected = (tangent * (beta * beta * jt) + n * jn) * (teff / delta);
            assert!(
                (t - expected).norm() < 1e-9 * sigma,
                "{kind:?}: {t:?} against {expected:?}"
            );
            // The linear envelope at this opening, from its closed form.
            if kind == CohesiveLaw::Linear {
                assert!((teff - sigma * (1.0 - delta / l.delta_open)).abs() < 1e-6);
            }
            // A closing normal jump with the same tangential one: the tangential
            // traction on the effective opening of the tangential part alone,
            // and the penalty on the normal part.
            let closing = n * (-jn) + tangent * jt;
            let mut dmax2 = 0.0;
            let t2 = l.traction(sigma, g, &closing, &n, &mut dmax2);
            let d2 = beta * jt;
            assert!((dmax2 - d2).abs() < 1e-15 * l.delta_open);
            let expected2 = tangent * (beta * beta * jt * l.envelope(sigma, g, d2) / d2) + n * (-1e15 * jn);
            assert!(
                (t2 - expected2).norm() < 1e-9 * expected2.norm(),
                "{kind:?}: {t2:?} against {expected2:?}"
            );
        }
    }

    /// A case's own contact penalty is the one used; zero takes the default.
    #[test]
    fn closing_is_penalised_by_the_case_penalty_or_the_default() {
        let n = Vector2::new(0.0, 1.0);
        let jump = n * (-2e-9);
        for (given, used) in [(0.0, 1e15), (4e14, 4e14)] {
            let l = law_with(CohesiveLaw::Linear, 1.0, given);
            assert_eq!(l.penalty, used);
            let mut dmax = 0.0;
            let t = l.traction(3e6, 100.0, &jump, &n, &mut dmax);
            assert!((t.y - used * -2e-9).abs() < 1e-9 * used * 2e-9, "{t:?}");
            assert_eq!(t.x, 0.0);
            assert_eq!(dmax, 0.0, "a closing jump does not open the crack");
        }
    }

    /// Past full separation the traction is zero and the history keeps
    /// growing with the opening (the largest opening is what the crack
    /// pictures and the fragment links read); back at a smaller opening the
    /// traction stays zero.
    #[test]
    fn a_fully_open_segment_carries_nothing_and_remembers_its_largest_opening() {
        for kind in [CohesiveLaw::Linear, CohesiveLaw::Exponential] {
            let l = law(kind);
            let n = Vector2::new(1.0, 0.0);
            let mut dmax = 0.0;
            for (frac, expected_max) in [(0.5, 0.5), (1.5, 1.5), (3.0, 3.0), (0.2, 3.0)] {
                let t = l.traction(3e6, 100.0, &(n * (frac * l.delta_open)), &n, &mut dmax);
                assert!(
                    (dmax - expected_max * l.delta_open).abs() < 1e-12 * l.delta_open,
                    "{kind:?} at {frac}: {dmax}"
                );
                if frac > 1.0 || expected_max > 1.0 {
                    assert_eq!(t, Vector2::zeros(), "{kind:?} at {frac}");
                } else {
                    assert!(t.x > 0.0);
                }
            }
        }
    }

    /// `traction_since_birth`: the born traction while the segment has not
    /// opened beyond [`BORN_OPENING`] (its history untouched), the law's
    /// traction once it has, and the law's traction from then on even if
    /// the jump falls back below it.
    #[test]
    fn the_traction_since_birth_is_the_born_one_until_the_segment_opens() {
        let l = law(CohesiveLaw::Linear);
        let (sigma, g) = (3e6, 100.0);
        let n = Vector2::new(0.0, 1.0);
        let born = Vector2::new(0.0, 2.5e6);
        let mut dmax = 0.0;
        let tiny = Vector2::new(3e-22, 1e-22);
        assert_eq!(l.traction_since_birth(sigma, g, &tiny, &n, &mut dmax, &born), born);
        assert_eq!(dmax, 0.0);
        let opened = n * (0.1 * l.delta_open);
        let t = l.traction_since_birth(sigma, g, &opened, &n, &mut dmax, &born);
        let mut dmax_law = 0.0;
        assert_eq!(t, l.traction(sigma, g, &opened, &n, &mut dmax_law));
        assert_eq!(dmax, dmax_law);
        let t_back = l.traction_since_birth(sigma, g, &tiny, &n, &mut dmax, &born);
        assert!(t_back != born && t_back.norm() < 1e-6 * sigma, "{t_back:?}");
        assert!(!l.carries_born_traction(sigma, g, &tiny, &n, dmax));
    }
}
