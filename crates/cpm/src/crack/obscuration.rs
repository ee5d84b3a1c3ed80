//! Mott's obscuration zones (MODEL.md 5): a crack nucleated at `X_I` at
//! time `t_I` releases the stress around it with a wave; inside the disc of
//! radius `R_I(t) = min(k c (t - t_I), R_max)` no new crack may nucleate
//! (propagation of existing cracks is not blocked).
//!
//! The zones are the nucleation records of the crack list, so they need no
//! state of their own and restart with the cracks.

use super::{CrackKind, Cracks};
use crate::case::{Obscuration, WaveSpeed};
use crate::material::Elastic;
use nalgebra::SVector;
use rayon::prelude::*;

/// The zone law of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Zones {
    /// `k c`: growth speed of a zone's radius (m/s).
    pub speed: f64,
    /// Cap on the radius (m; infinite without one).
    pub max_radius: f64,
}

impl Zones {
    /// The zones of a case's `[obscuration]` for `material` (nominal constants).
    pub fn new(o: &Obscuration, material: &Elastic) -> Self {
        let c = match o.wave_speed {
            WaveSpeed::Bar => material.bar_speed(),
            WaveSpeed::Dilatational => material.dilatational_speed(),
            WaveSpeed::Value(c) => c,
        };
        Zones {
            speed: o.speed_factor * c,
            max_radius: o.max_radius.unwrap_or(f64::INFINITY),
        }
    }

    /// Radius of a zone of age `age` (s).
    #[inline]
    pub fn radius(&self, age: f64) -> f64 {
        (self.speed * age.max(0.0)).min(self.max_radius)
    }

    /// Centres and birth times of the zones: the nucleations so far.
    pub fn centres<const D: usize>(cracks: &Cracks<D>) -> Vec<(SVector<f64, D>, f64)> {
        cracks
            .list
            .iter()
            .filter(|c| c.kind == CrackKind::Nucleation)
            .map(|c| (c.point, c.time))
            .collect()
    }

    /// Whether `x` lies inside one of the zones `centres` at time `t`.
    pub fn covers<const D: usize>(&self, centres: &[(SVector<f64, D>, f64)], x: &SVector<f64, D>, t: f64) -> bool {
        centres.iter().any(|(c, t0)| {
            let r = self.radius(t - t0);
            (x - c).norm_squared() < r * r
        })
    }

    /// Per particle at `positions`: inside a zone at time `t`.
    pub fn covered<const D: usize>(&self, cracks: &Cracks<D>, positions: &[SVector<f64, D>], t: f64) -> Vec<bool> {
        let centres = Self::centres(cracks);
        positions
            .par_iter()
            .with_min_len(256)
            .map(|x| self.covers(&centres, x, t))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn a_zone_grows_at_k_c_up_to_its_cap() {
        let z = Zones {
            speed: 0.5 * 1e4,
            max_radius: 1e-3,
        };
        let centres = vec![(Vector2::new(0.0, 0.0), 1e-7)];
        // At t = 2e-7 the radius is 0.5 mm.
        assert!(z.covers(&centres, &Vector2::new(0.49e-3, 0.0), 2e-7));
        assert!(!z.covers(&centres, &Vector2::new(0.51e-3, 0.0), 2e-7));
        // Before its birth, nothing.
        assert!(!z.covers(&centres, &Vector2::new(1e-9, 0.0), 0.5e-7));
        // Capped.
        assert!(!z.covers(&centres, &Vector2::new(1.01e-3, 0.0), 1.0));
        assert!(z.covers(&centres, &Vector2::new(0.99e-3, 0.0), 1.0));
    }
}
