//! Cohesive tractions on crack segments (MODEL.md 4.3): effective opening
//! `delta = sqrt(beta^2 |[[u]]_t|^2 + <[[u]]_n>^2)`, linear or exponential
//! softening, unloading to the origin, a normal penalty on closing.

use crate::case::{Cohesive, CohesiveLaw};
use nalgebra::SVector;

/// Remaining energy fraction at which an exponential segment counts as
/// fully open (`delta_open = (G_f / sigma_c) ln 1000`).
pub const EXPONENTIAL_OPEN_FRACTION: f64 = 1e-3;

/// A cohesive law with its derived constants.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Law {
    /// Case parameters.
    pub params: Cohesive,
    /// Opening at which the segment is fully open (m).
    pub delta_open: f64,
    /// Normal contact penalty (Pa/m).
    pub penalty: f64,
}

impl Law {
    /// The law of a case; a zero `contact_penalty` takes `10 sigma_c / delta_c`.
    pub fn new(p: &Cohesive) -> Self {
        let delta_c = 2.0 * p.fracture_energy / p.strength;
        let delta_open = match p.law {
            CohesiveLaw::Linear => delta_c,
            CohesiveLaw::Exponential => p.fracture_energy / p.strength * (1.0 / EXPONENTIAL_OPEN_FRACTION).ln(),
        };
        let penalty = if p.contact_penalty > 0.0 { p.contact_penalty } else { 10.0 * p.strength / delta_c };
        Law { params: *p, delta_open, penalty }
    }

    /// Effective traction on the softening envelope at `delta` (Pa).
    pub fn envelope(&self, delta: f64) -> f64 {
        let p = &self.params;
        match p.law {
            CohesiveLaw::Linear => (p.strength * (1.0 - delta / self.delta_open)).max(0.0),
            CohesiveLaw::Exponential => {
                if delta >= self.delta_open {
                    0.0
                } else {
                    p.strength * (-p.strength * delta / p.fracture_energy).exp()
                }
            }
        }
    }

    /// Traction vector for the jump `jump` across a segment of unit normal
    /// `n`, updating the history `delta_max`. Returns the traction the
    /// faces carry (it resists opening).
    pub fn traction<const D: usize>(&self, jump: &SVector<f64, D>, n: &SVector<f64, D>, delta_max: &mut f64) -> SVector<f64, D> {
        let beta = self.params.beta;
        let jn = jump.dot(n);
        let jt = jump - n * jn;
        let open_n = jn.max(0.0);
        let delta = (beta * beta * jt.norm_squared() + open_n * open_n).sqrt();
        let mut t = SVector::<f64, D>::zeros();
        if delta > 0.0 && *delta_max < self.delta_open {
            let teff = if delta >= *delta_max {
                *delta_max = delta;
                self.envelope(delta)
            } else {
                self.envelope(*delta_max) * delta / *delta_max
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
        Law::new(&Cohesive { law: kind, strength: 3e6, fracture_energy: 100.0, beta: 1.0, contact_penalty: 0.0 })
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
                let t = l.traction(&j, &n, &mut dmax);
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

    #[test]
    fn unloading_returns_to_the_origin_and_closing_is_penalised() {
        let l = law(CohesiveLaw::Linear);
        let n = Vector2::new(1.0, 0.0);
        let mut dmax = 0.0;
        let t1 = l.traction(&(n * (0.5 * l.delta_open)), &n, &mut dmax);
        let t2 = l.traction(&(n * (0.25 * l.delta_open)), &n, &mut dmax);
        assert!((t2.x - 0.5 * t1.x).abs() < 1e-9 * t1.x, "unloading is linear to the origin");
        let t3 = l.traction(&(n * (-1e-6)), &n, &mut dmax);
        assert!(t3.x < 0.0, "closing is resisted");
    }
}
