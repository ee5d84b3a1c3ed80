//! Mott's obscuration zones (MODEL.md 5): a crack nucleated at `X_I` at
//! time `t_I` releases the stress around it with a wave; inside the disc of
//! radius `R_I(t) = min(k c (t - t_I), R_max)` no new crack may nucleate
//! (propagation of existing cracks is not blocked).
//!
//! The zones are the nucleation records of the crack list, so they need no
//! state of their own and restart with the cracks.

use crate::material::Elastic;
use nalgebra::SVector;
use rayon::prelude::*;

/// Wave speed of the obscuration zones.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum WaveSpeed {
    /// Bar speed `sqrt(E/rho)` (nominal E).
    Bar,
    /// Dilatational speed of the 2D material.
    Dilatational,
    /// A given speed (m/s).
    Value(f64),
}

/// `[obscuration]` (MODEL.md 5): a nucleation at time `t_I` forbids new
/// nucleations within `min(k c (t - t_I), max_radius)` of it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Obscuration {
    /// `k`: zone growth speed over the wave speed.
    pub speed_factor: f64,
    /// `c`.
    pub wave_speed: WaveSpeed,
    /// Cap on the zone radius (m).
    pub max_radius: Option<f64>,
}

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

    /// Whether `x` lies inside one of the zones `centres` at time `t`.
    pub fn covers<const D: usize>(&self, centres: &[(SVector<f64, D>, f64)], x: &SVector<f64, D>, t: f64) -> bool {
        centres.iter().any(|(c, t0)| {
            let r = self.radius(t - t0);
            (x - c).norm_squared() < r * r
        })
    }

    /// Per particle at `positions`: inside one of the zones `centres`
    /// ([`super::Cracks::zone_centres`]) at time `t`.
    pub fn covered<const D: usize>(
        &self,
        centres: &[(SVector<f64, D>, f64)],
        positions: &[SVector<f64, D>],
        t: f64,
    ) -> Vec<bool> {
        positions
            .par_iter()
            .with_min_len(256)
            .map(|x| self.covers(centres, x, t))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::crack::{CrackKind, Cracks};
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

    #[test]
    fn a_zone_is_the_open_disc_about_its_own_centre() {
        // Exactly representable: radius 512 m at age 0.5 s.
        let z = Zones {
            speed: 1024.0,
            max_radius: f64::INFINITY,
        };
        let centres = vec![(Vector2::new(1000.0, -2000.0), 1.0)];
        let at = |dx: f64, dy: f64| z.covers(&centres, &Vector2::new(1000.0 + dx, -2000.0 + dy), 1.5);
        assert!(at(511.0, 0.0) && at(0.0, -511.0), "inside, off the origin");
        // On the edge a crack may nucleate: the zone is open.
        assert!(!at(512.0, 0.0) && !at(0.0, 512.0));
        // Far from the centre, though near the mirror point -c: not covered.
        assert!(!z.covers(&centres, &Vector2::new(-1000.0, 2000.0), 1.5));
    }

    #[test]
    fn the_zones_are_the_nucleations_and_only_they() {
        let mut cracks = Cracks::<2>::new(4);
        for (k, kind) in [
            CrackKind::Notch,
            CrackKind::Nucleation,
            CrackKind::Propagation,
            CrackKind::Cut,
            CrackKind::Nucleation,
        ]
        .into_iter()
        .enumerate()
        {
            cracks.list.push(crate::crack::Crack {
                particle: k as u32 % 4,
                point: Vector2::new(k as f64, 0.0),
                normal: Vector2::new(1.0, 0.0),
                time: 1e-9 * k as f64,
                kind,
                extent: [-1.0, 1.0],
            });
        }
        let c = cracks.zone_centres();
        assert_eq!(c, vec![(Vector2::new(1.0, 0.0), 1e-9), (Vector2::new(4.0, 0.0), 4e-9)]);
        // Per position: inside the zone of a nucleation, not of the notch,
        // the propagation or the cut (radius 0.5 m at t = 1 ms + 1 ns).
        let z = Zones {
            speed: 500.0,
            max_radius: f64::INFINITY,
        };
        let at: Vec<Vector2<f64>> = [0.0, 1.2, 2.0, 3.0, 4.3, 6.0]
            .iter()
            .map(|&x| Vector2::new(x, 0.0))
            .collect();
        assert_eq!(
            z.covered(&cracks.zone_centres(), &at, 1e-3 + 1e-9),
            vec![false, true, false, false, true, false]
        );
    }
}
