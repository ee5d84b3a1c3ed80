//! The one-dimensional cohesive chain: the reference model behind the
//! Zhou-Molinari-Ramesh law (and the peer code of BENCHMARKS.md B5).
//!
//! A periodic bar of length `L` (a ring's circumference, unrolled) made of
//! `n` linear bar elements, with a cohesive interface at every element
//! boundary. An interface is rigid until the stress across it reaches its
//! strength (extrinsic insertion); from then on it carries the linear
//! cohesive traction `sigma_c (1 - delta / delta_c)`, `delta_c = 2 G_c /
//! sigma_c`, unloads towards the origin below its largest opening, and
//! resists closing by a penalty. The strain of an element is the gradient
//! of its (periodic) displacement plus a uniform stretch `U / L`: `U`
//! grows at the constant rate `eps_dot L` ([`Stretch::Constant`], the
//! strip of ZMR and of the peer code), or is the circumference's growth of
//! a thin ring expanding from `eps_dot R` and slowed by its mean hoop
//! stress, `d2U/dt2 = -2 pi <sigma> / (rho R)` ([`Stretch::Ring`], B5's
//! ring). Lumped masses, explicit time integration (velocity first, then
//! displacement: the central difference scheme).
//!
//! It is what ZMR's law was fitted to, at no cost (a few seconds for the
//! B5 ring at 1e6 /s), so it answers what an ideal cohesive model gives at
//! a given time: the count at 20 t_c reproduces the peer figures of B5 at
//! 1e5 and 3e5 /s, while at 1e6 /s no interface is fully open before
//! about 23 t_c (docs/fragmentation.md).

use crate::crack::cohesive::Law;
use crate::crack::cohesive::{Cohesive, CohesiveLaw};
use crate::crack::obscuration::Zones;
use crate::laws::Problem;
use crate::stochastic::{Distribution, STREAM_STRENGTH};

/// How the chain is stretched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stretch {
    /// At the constant rate, as a strip whose ends are pulled apart.
    Constant,
    /// As a thin ring expanding freely from the rate: its radial velocity
    /// falls under the mean hoop stress.
    Ring,
}

/// A periodic chain of bar elements with cohesive interfaces.
#[derive(Debug, Clone, PartialEq)]
pub struct Chain {
    /// Material and strain rate.
    pub problem: Problem,
    /// Length of the bar, its period (m).
    pub length: f64,
    /// Number of elements (and of interfaces).
    pub elements: usize,
    /// Strength of each interface, drawn from the strength stream of
    /// `seed` with the interface index as id (Pa).
    pub strength: Distribution,
    /// Seed of the strengths.
    pub seed: u64,
    /// Cross-section of the bar: an element's volume for the strength
    /// distribution's size scaling is `area * length / elements` (m^2; the
    /// ring's thickness in 2D, per metre out of plane).
    pub area: f64,
    /// Time step (s).
    pub dt: f64,
    /// Obscuration zones (MODEL.md 5): an interface inserted at `t_j`
    /// forbids insertions closer than `min(speed (t - t_j), max_radius)`
    /// (`None`: no zones).
    pub zones: Option<Zones>,
    /// Constant rate or a freely expanding ring.
    pub stretch: Stretch,
    /// The interfaces that may break (`None`: all). [`Chain::only_at`]
    /// sets it from positions, e.g. where a 2D run nucleated its cracks.
    pub sites: Option<Vec<bool>>,
}

/// The state of the chain at one time.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Sample {
    /// Time (s).
    pub time: f64,
    /// Interfaces that reached their strength and were inserted.
    pub inserted: usize,
    /// Insertions refused because an obscuration zone covered them (each
    /// interface counted once).
    pub obscured: usize,
    /// Interfaces fully open (largest opening at least `delta_c`): the
    /// fragment count of the periodic bar (one piece until two are open).
    pub open: usize,
    /// Cohesive dissipation per unit cross-section (J/m^2): `G_c
    /// min(delta_max / delta_c, 1)` summed over the interfaces (the linear
    /// law unloading to the origin dissipates that share of `G_c`).
    pub dissipated: f64,
    /// Rate of the uniform stretch `dU/dt`: how fast the period (a ring's
    /// circumference) grows (m/s).
    pub stretch_rate: f64,
}

impl Sample {
    /// Fragments of the bar: the open interfaces (a periodic bar with one
    /// open interface is still one piece).
    pub fn fragments(&self) -> usize {
        self.open.max(1)
    }
}

impl Chain {
    /// The chain for `problem` over `length`, with elements an eighth of
    /// the Zhou-Molinari-Ramesh size (finer does not change the count at
    /// 1e6 /s by more than 1.5 %: docs/fragmentation.md) and the time step
    /// the smaller of a tenth of an element's transit and the step that
    /// keeps the stress rise per step at a sixth of 1 % of the strength.
    pub fn new(problem: Problem, length: f64, strength: Distribution, seed: u64, area: f64) -> Chain {
        let elements = ((8.0 * length / problem.zhou_molinari_ramesh()).ceil() as usize).max(16);
        let h = length / elements as f64;
        let rise = 0.01 * problem.strength / 6.0 / (problem.youngs_modulus * problem.strain_rate);
        Chain {
            problem,
            length,
            elements,
            strength,
            seed,
            area,
            dt: (0.1 * h / problem.bar_speed()).min(rise),
            zones: None,
            stretch: Stretch::Constant,
            sites: None,
        }
    }

    /// Lets only the interfaces nearest to `positions` (m along the chain,
    /// taken modulo its length) break.
    pub fn only_at(&mut self, positions: &[f64]) {
        let n = self.elements;
        let mut sites = vec![false; n];
        for x in positions {
            let k = (x.rem_euclid(self.length) / self.length * n as f64).round() as usize % n;
            sites[k] = true;
        }
        self.sites = Some(sites);
    }

    /// Element-steps a run to `end` takes (its cost).
    pub fn cost(&self, end: f64) -> f64 {
        (end / self.dt).ceil() * self.elements as f64
    }

    /// Runs the chain and samples it at each of `times` (ascending, s): the
    /// state at the first step at or after each.
    pub fn run(&self, times: &[f64]) -> Vec<Sample> {
        let n = self.elements;
        let p = &self.problem;
        let h = self.length / n as f64;
        let (e, rate, dt, g) = (p.youngs_modulus, p.strain_rate, self.dt, p.fracture_energy);
        let m = 0.5 * p.density * h;
        // The project's linear law (envelope, full opening, dissipation),
        // with a penalty as stiff as an element.
        let law = Law::new(
            &Cohesive {
                law: CohesiveLaw::Linear,
                strength: p.strength,
                strength_distribution: self.strength,
                fracture_energy: g,
                fracture_energy_distribution: Distribution::Constant(g),
                beta: 0.0,
                contact_penalty: e / h,
            },
            e / h,
        );
        let strength: Vec<f64> = (0..n)
            .map(|i| {
                self.strength
                    .sample(self.seed, STREAM_STRENGTH, i as u64, self.area * h)
            })
            .collect();
        let delta_c: Vec<f64> = strength.iter().map(|s| law.opening(*s, g)).collect();
        // Element i runs from interface i (its end a) to interface i + 1
        // (its end b); interface 0 joins the last element's end b to the
        // first element's end a across the period.
        let (mut ua, mut ub) = (vec![0.0; n], vec![0.0; n]);
        let (mut va, mut vb) = (vec![0.0; n], vec![0.0; n]);
        // The uniform stretch U and its rate.
        let (mut stretch, mut stretch_rate) = (0.0, rate * self.length);
        let radius = self.length / std::f64::consts::TAU;
        let (mut aa, mut ab) = (vec![0.0; n], vec![0.0; n]);
        let mut intact = vec![true; n];
        let mut sigma = vec![0.0; n];
        // Insertion time of each inserted interface; whether a zone ever
        // refused it.
        let mut born = vec![f64::INFINITY; n];
        let mut refused = vec![false; n];
        let mut delta_max = vec![0.0_f64; n];
        let mut out = Vec::with_capacity(times.len());
        let mut next = 0;
        let mut t = 0.0;
        let mut step: u64 = 0;
        while next < times.len() {
            if t >= times[next] {
                let mut s = Sample {
                    time: t,
                    inserted: intact.iter().filter(|x| !**x).count(),
                    obscured: refused.iter().filter(|x| **x).count(),
                    open: 0,
                    dissipated: 0.0,
                    stretch_rate,
                };
                for i in 0..n {
                    if delta_max[i] >= delta_c[i] {
                        s.open += 1;
                    }
                    s.dissipated += law.dissipated(strength[i], g, delta_max[i]);
                }
                while next < times.len() && t >= times[next] {
                    out.push(s);
                    next += 1;
                }
                continue;
            }
            // Each element's stress, once per step.
            let uniform = stretch / self.length;
            for k in 0..n {
                sigma[k] = e * ((ub[k] - ua[k]) / h + uniform);
            }
            for i in 0..n {
                let j = if i == 0 { n - 1 } else { i - 1 };
                let opening = ua[i] - ub[j];
                // Forces of the elements on the interface's two ends.
                let fa = sigma[i];
                let fb = -sigma[j];
                if intact[i] && 0.5 * (fa - fb) >= strength[i] && self.sites.as_ref().is_none_or(|s| s[i]) {
                    if self.zones.is_some_and(|z| covered(&born, i, h, &z, t)) {
                        refused[i] = true;
                    } else {
                        intact[i] = false;
                        born[i] = t;
                    }
                }
                if intact[i] {
                    let acc = (fa + fb) / (2.0 * m);
                    aa[i] = acc;
                    ab[j] = acc;
                } else {
                    delta_max[i] = delta_max[i].max(opening);
                    // Unlike a crack segment of the 2D model (whose bulk
                    // still carries the stress at zero jump), a fresh
                    // interface carries its strength at zero opening.
                    let traction = if opening < 0.0 {
                        law.penalty * opening
                    } else {
                        let envelope = law.envelope_opening_at(strength[i], g, delta_c[i], delta_max[i]);
                        if opening >= delta_max[i] || delta_max[i] <= 0.0 {
                            envelope
                        } else {
                            envelope * opening / delta_max[i]
                        }
                    };
                    aa[i] = (fa - traction) / m;
                    ab[j] = (fb + traction) / m;
                }
            }
            if self.stretch == Stretch::Ring {
                let mean = sigma.iter().sum::<f64>() / n as f64;
                stretch_rate -= std::f64::consts::TAU * mean / (p.density * radius) * dt;
            }
            stretch += stretch_rate * dt;
            for i in 0..n {
                va[i] += aa[i] * dt;
                vb[i] += ab[i] * dt;
                ua[i] += va[i] * dt;
                ub[i] += vb[i] * dt;
            }
            step += 1;
            t = step as f64 * dt;
        }
        out
    }
}

/// Whether interface `i` lies in the zone of an interface inserted before
/// `t` (zones of half-width `min(speed (t - t_j), max_radius)`, interfaces
/// `h` apart on a periodic chain).
fn covered(born: &[f64], i: usize, h: f64, zones: &Zones, t: f64) -> bool {
    let n = born.len();
    let width = |age: f64| (zones.speed * age).min(zones.max_radius);
    let reach = ((width(t) / h).floor().min(n as f64) as usize).min(n / 2);
    (1..=reach).any(|d| {
        [(i + d) % n, (i + n - d) % n]
            .iter()
            .any(|&j| born[j] < t && width(t - born[j]) > d as f64 * h)
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::laws::tests::ceramic;

    /// B5's chain: 50 mm, strength uniform in 300 MPa +- 1 %.
    fn b5_chain(rate: f64, seed: u64) -> Chain {
        let strength = Distribution::Uniform { min: 297e6, max: 303e6 };
        Chain::new(ceramic(rate), 50e-3, strength, seed, 1.0)
    }

    /// The chain reproduces ZMR (its count at 20 t_c at 1e5 and 3e5 /s, at
    /// 40 t_c at 1e6 /s, within 5 %, as the peer code of B5 does), and
    /// shows why B5 at 1e6 /s cannot be counted at 20 t_c: no interface is
    /// fully open by then. It also dissipates far more than `G_c` per open
    /// interface: B5's dissipation criterion (within 10 % of G_c x crack
    /// length) is not met by the reference model itself when "crack length"
    /// is the fully open length.
    #[test]
    fn the_chain_reproduces_zmr_and_opens_late_at_high_rate() {
        for (rate, count_at) in [(1e5, 20.0), (3e5, 20.0), (1e6, 40.0)] {
            let chain = b5_chain(rate, 1);
            let p = chain.problem;
            let tc = p.t_c();
            let s = chain.run(&[20.0 * tc, count_at * tc]);
            let zmr = chain.length / p.zhou_molinari_ramesh();
            let n = s[1].fragments() as f64;
            let ratio = s[1].dissipated / (p.fracture_energy * s[1].open as f64);
            println!(
                "chain {rate:.0e} /s ({} elements, dt {:.3e} s): {} open at 20 t_c; at {count_at} t_c N = {n} (ZMR {zmr:.1}, {:.3}), {} inserted, dissipated / (G_c x open) {ratio:.3}",
                chain.elements,
                chain.dt,
                s[0].open,
                n / zmr,
                s[1].inserted
            );
            assert!((n / zmr - 1.0).abs() < 0.05, "{rate}: N = {n}, ZMR {zmr}");
            assert!(ratio > 1.5, "{rate}: dissipated / (G_c x open) = {ratio}");
            if rate == 1e6 {
                assert_eq!(s[0].open, 0, "fully open interfaces at 20 t_c, 1e6 /s");
            }
        }
    }

    /// Below its strength the chain stretches as one uniform elastic bar:
    /// the first interface inserted is the weakest, within a step's stress
    /// rise of the time `E eps_dot t` reaches its strength.
    #[test]
    fn the_chain_first_breaks_at_its_weakest_interface_strength() {
        let chain = b5_chain(1e5, 3);
        let p = chain.problem;
        let tc = p.t_c();
        let times: Vec<f64> = (0..=200).map(|k| 0.98 * tc + k as f64 * 0.0002 * tc).collect();
        let s = chain.run(&times);
        let first = s.iter().position(|x| x.inserted > 0).expect("an insertion by 1.02 t_c");
        let weakest = (0..chain.elements)
            .map(|i| chain.strength.sample(chain.seed, STREAM_STRENGTH, i as u64, 1.0))
            .fold(f64::INFINITY, f64::min);
        let (stress, rise) = (
            p.youngs_modulus * p.strain_rate * s[first].time,
            p.youngs_modulus * p.strain_rate * chain.dt,
        );
        assert!(
            stress >= weakest && stress - weakest <= 2.0 * rise,
            "first insertion at stress {stress} against the weakest strength {weakest}"
        );
        assert!(s[first - 1].inserted == 0);
    }

    /// The chain with obscuration zones at `k` times the bar speed.
    fn zoned(rate: f64, strength: Distribution, k: f64) -> Chain {
        let mut chain = Chain::new(ceramic(rate), 50e-3, strength, 1, 1.0);
        chain.zones = (k > 0.0).then_some(Zones {
            speed: k * chain.problem.bar_speed(),
            max_radius: f64::INFINITY,
        });
        chain
    }

    /// A zone covers what lies strictly inside `speed (t - t_j)`, on both
    /// sides and across the period.
    #[test]
    fn a_zone_covers_its_half_width_on_both_sides() {
        let mut born = vec![f64::INFINITY; 10];
        born[1] = 1.0;
        let free = Zones {
            speed: 1.0,
            max_radius: f64::INFINITY,
        };
        // At t = 3 the zone of interface 1 has half-width 2 (speed 1, h 1).
        for (i, inside) in [(0, true), (2, true), (3, false), (9, false), (8, false)] {
            assert_eq!(covered(&born, i, 1.0, &free, 3.0), inside, "interface {i}");
        }
        assert!(covered(&born, 9, 1.0, &free, 3.5), "across the period");
        assert!(
            !covered(&born, 0, 1.0, &free, 1.0),
            "an interface inserted now covers nothing"
        );
        let capped = Zones {
            speed: 1.0,
            max_radius: 1.5,
        };
        assert!(covered(&born, 2, 1.0, &capped, 9.0) && !covered(&born, 3, 1.0, &capped, 9.0));
    }

    /// B6 in the reference model: with the strength uniform in +- 1 % (B5's
    /// scatter) every interface reaches its strength within 0.02 t_c, when
    /// a zone, even at 3 times the bar speed, is 7 um wide against 17 um
    /// between interfaces: zones refuse nothing and the count is the same.
    /// With Weibull strength (m = 10, 1e4 /s) nucleations spread over
    /// time, zones refuse insertions, more as k grows, and the count still
    /// does not change by more than a fragment or two (as in the ring,
    /// docs/fragmentation.md B6).
    #[test]
    fn zones_refuse_nothing_at_one_percent_scatter_and_do_not_change_the_count() {
        let uniform = Distribution::Uniform { min: 297e6, max: 303e6 };
        let weibull = Distribution::Weibull {
            modulus: 10.0,
            scale: 300e6,
            reference_volume: None,
        };
        for (label, rate, strength) in [("uniform +- 1 %", 1e5, uniform), ("Weibull m = 10", 1e4, weibull)] {
            let mut rows = Vec::new();
            for k in [0.0, 0.38, 0.5, 1.0, 3.0] {
                let chain = zoned(rate, strength, k);
                let s = chain.run(&[20.0 * chain.problem.t_c()]).remove(0);
                println!(
                    "chain {label}, {rate:.0e} /s, k = {k}: {} inserted, {} refused by zones, N = {} at 20 t_c",
                    s.inserted,
                    s.obscured,
                    s.fragments()
                );
                rows.push((k, s));
            }
            let free = rows[0].1;
            for w in rows.windows(2) {
                assert!(w[1].1.inserted <= w[0].1.inserted, "{label}: insertions grow with k");
            }
            for (k, s) in &rows[1..] {
                let change = (s.fragments() as f64 / free.fragments() as f64 - 1.0).abs();
                assert!(
                    change < 0.03,
                    "{label}, k = {k}: N {} against {}",
                    s.fragments(),
                    free.fragments()
                );
                if label.starts_with("uniform") {
                    assert_eq!(s.obscured, 0, "{label}, k = {k}");
                    assert_eq!(s.inserted, free.inserted, "{label}, k = {k}");
                } else if *k >= 1.0 {
                    assert!(s.obscured > 0 && s.inserted < free.inserted, "{label}, k = {k}: {s:?}");
                }
            }
        }
    }

    /// The chain as B5's ring, expanding freely: its circumference's
    /// growth slows under the hoop stress, but little (`sigma_c^2 / (E rho
    /// eps_dot^2 R^2)` = 0.02 % of its rate per t_c at 1e5 /s while the
    /// cracks carry sigma_c; measured 0.1 % by 20 t_c), and the fragment
    /// count is the strip's to 1 % at every rate: B5's ring and the peer's
    /// strip are the same problem.
    #[test]
    fn the_ring_chain_slows_but_breaks_as_the_strip() {
        for (rate, at) in [(1e5, 20.0), (3e5, 20.0), (1e6, 40.0)] {
            let strip = b5_chain(rate, 1);
            let ring = Chain {
                stretch: Stretch::Ring,
                ..strip.clone()
            };
            let tc = strip.problem.t_c();
            let (a, b) = (strip.run(&[at * tc]).remove(0), ring.run(&[at * tc]).remove(0));
            let slowed = 1.0 - b.stretch_rate / a.stretch_rate;
            println!(
                "chain {rate:.0e} /s at {at} t_c: strip N = {}, ring N = {}, the ring's circumference grows {:.1} % slower than the strip's",
                a.fragments(),
                b.fragments(),
                100.0 * slowed
            );
            assert!(slowed > 0.0, "{rate}: the ring does not slow");
            let change = (b.fragments() as f64 / a.fragments() as f64 - 1.0).abs();
            assert!(
                change < 0.01,
                "{rate}: ring {} against strip {}",
                b.fragments(),
                a.fragments()
            );
        }
    }

    /// Restricted to a set of sites, only those break: 50 sites spread over
    /// the 50 mm at 1e5 /s (fewer than ZMR's 362) all insert and all open,
    /// one fragment each.
    #[test]
    fn only_the_given_sites_break() {
        let mut chain = b5_chain(1e5, 1);
        let sites: Vec<f64> = (0..50).map(|k| (k as f64 + 0.5) * 1e-3 - 0.025).collect();
        chain.only_at(&sites);
        assert_eq!(chain.sites.as_ref().map(|s| s.iter().filter(|x| **x).count()), Some(50));
        let s = chain.run(&[20.0 * chain.problem.t_c()]).remove(0);
        assert_eq!((s.inserted, s.open), (50, 50), "{s:?}");
    }
}
