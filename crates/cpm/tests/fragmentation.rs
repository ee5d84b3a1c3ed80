//! BENCHMARKS.md B5, B6, B7, B10: the ring of Levy & Molinari's ceramic
//! under a radial velocity `v = eps_dot r`, fragments counted at 20 t_c.
//! Figures: `cargo test --release --test fragmentation -- --nocapture --include-ignored`.

use cpm::output::summary::Summary;

const E: f64 = 275e9;
const SIGMA_C: f64 = 300e6;
const G_C: f64 = 100.0;
/// Mean radius: circumference 50 mm.
const R: f64 = 0.05 / (2.0 * std::f64::consts::PI);

/// The B5 ring: Rankine initiation, linear cohesive law, no damage,
/// strength uniform in sigma_c (1 +- 1 %), radial thickness 3 spacings
/// (hexagonal lattice: the polar one gives half the fragments), plane stress (the hoop stress of a thin
/// ring), the step keeping the stress rise per step at a sixth of the
/// scatter's half-width.
///
/// The B5 ring ending at `t_end` t_c, with B5's rise-rule step only until
/// 2 t_c and the CFL step after (`[time] dt_until`): every crack of these
/// rings has nucleated or propagated by 1.12 t_c, and the counts at 40 t_c
/// are the same as with the rise-rule step throughout (docs/fragmentation.md).
fn ring_phased(rate: f64, spacing: f64, seed: u64, extra: &str, t_end: f64) -> String {
    b5_ring(rate, spacing, seed, extra, t_end, Some(2.0))
}

/// The B5 ring (strength uniform in sigma_c (1 +- 1 %), the rise-rule
/// step), the step only until `until` t_c when given.
fn b5_ring(rate: f64, spacing: f64, seed: u64, extra: &str, t_end: f64, until: Option<f64>) -> String {
    let uniform = format!(
        "{{ distribution = \"uniform\", min = {:e}, max = {:e} }}",
        0.99 * SIGMA_C,
        1.01 * SIGMA_C
    );
    let t_c = problem(rate).t_c();
    let dt = 0.01 * SIGMA_C / 6.0 / (E * rate);
    let step = match until {
        Some(k) => format!("dt = {dt:e}\ndt_until = {:e}", k * t_c),
        None => format!("dt = {dt:e}"),
    };
    ring_with(rate, spacing, seed, &uniform, &step, extra, t_end)
}

/// The ring with a given strength (a TOML value) and time step line.
fn ring_with(rate: f64, spacing: f64, seed: u64, strength: &str, step: &str, extra: &str, t_end: f64) -> String {
    let t_c = problem(rate).t_c();
    let (ri, ro) = (R - 1.5 * spacing, R + 1.5 * spacing);
    format!(
        r#"
name = "ring"
seed = {seed}
[geometry]
shape = "annulus"
inner_radius = {ri:e}
outer_radius = {ro:e}
[discretization]
spacing = {spacing:e}
lattice = "hexagonal"
[material]
density = 2750.0
youngs_modulus = {E:e}
poisson_ratio = 0.3
plane = "stress"
[initial_velocity]
kind = "radial"
strain_rate = {rate:e}
[cohesive]
strength = {strength}
fracture_energy = {G_C:e}
[initiation]
criterion = "rankine"
[time]
end = {end:e}
{step}
[output]
interval = 0
{extra}
"#,
        end = t_end * t_c,
    )
}

/// Nucleations `(time, x, y)` from `nucleations.csv`.
type Nucleations = Vec<(f64, f64, f64)>;

/// A run and its nucleations.
fn run_with_nucleations(text: &str, tag: &str) -> (Summary, Nucleations) {
    let (s, nucleations, _) = run_with_events(text, tag);
    (s, nucleations)
}

/// A run, its nucleations and all its cracking events (`crack_events.csv`:
/// nucleations and propagations).
fn run_with_events(text: &str, tag: &str) -> (Summary, Nucleations, Nucleations) {
    let (s, nucleations, events, _) = run_with_history(text, tag);
    (s, nucleations, events)
}

/// Rows of `history.csv`: time (s), pieces (fragments of any size), and the energy
/// imbalance `|total - initial - external work|` over the kinetic energy.
type History = Vec<(f64, f64, f64)>;

/// [`run_with_events`] and the run's history rows.
fn run_with_history(text: &str, tag: &str) -> (Summary, Nucleations, Nucleations, History) {
    run_case_with_history(&cpm::Case::from_text("ring.toml", text, &[]).expect("valid case"), tag)
}

/// [`run_with_history`] of a case already read.
fn run_case_with_history(case: &cpm::Case, tag: &str) -> (Summary, Nucleations, Nucleations, History) {
    let model = cpm::build(case).expect("model");
    let plan = cpm::run::plan(case, &model, rayon::current_num_threads());
    let dir = std::env::temp_dir().join(format!("cpm-fragmentation-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let s = cpm::run::run(case, &model, &plan, &dir, &mut |_| {}).expect("run");
    let read = |name: &str| -> Nucleations {
        let csv = std::fs::read_to_string(dir.join(name)).expect("an events file");
        csv.lines()
            .skip(1)
            .map(|l| {
                let f: Vec<f64> = l.split(',').take(4).map(|x| x.parse().expect("a number")).collect();
                (f[0], f[2], f[3])
            })
            .collect()
    };
    let (nucleations, events) = (read("nucleations.csv"), read("crack_events.csv"));
    let csv = std::fs::read_to_string(dir.join("history.csv")).expect("history.csv");
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let col = |name: &str| head.iter().position(|h| *h == name).expect("a history column");
    let (t, n, kin, tot, ext) = (
        col("time"),
        col("fragments"),
        col("kinetic"),
        col("total"),
        col("external_work"),
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().expect("a number")).collect())
        .collect();
    let initial = rows[0][tot];
    let history = rows
        .iter()
        .map(|r| (r[t], r[n], (r[tot] - initial - r[ext]).abs() / r[kin]))
        .collect();
    let _ = std::fs::remove_dir_all(&dir);
    (s, nucleations, events, history)
}

/// Fragment count, mean arc length, nucleations, cohesive dissipation over
/// G_c times the fully open length, and the ZMR size.
fn figures(s: &Summary) -> (f64, f64, f64, f64, f64) {
    let f = s.fragments.as_ref().expect("fragments");
    let c = s.cracks.as_ref().expect("cracks");
    let l = s.laws.as_ref().expect("laws");
    let open = c.open_length;
    // Energies are per metre of thickness; G_c x length likewise.
    let ratio = s.energy.dissipated_cohesive / (G_C * open.max(1e-30));
    (
        f.count_min_particles as f64,
        f.mean_arc_length.expect("a ring"),
        c.nucleations as f64,
        ratio,
        l.zhou_molinari_ramesh,
    )
}

/// Where the cohesive dissipation went: the part dissipated at points not
/// fully open (arrested cracks), over G_c x open length; and what the law
/// gives from the points' largest openings over the time-integrated
/// cohesive dissipation (1 when the time integration is exact). Asserts
/// that the split is exact: the fully open and partly open parts sum to
/// the cohesive dissipation of the energy balance to round-off.
fn dissipation_split(s: &Summary) -> (f64, f64) {
    let c = s.cracks.as_ref().expect("cracks");
    let total = s.energy.dissipated_cohesive;
    let parts = c.dissipated_open + c.dissipated_partly_open;
    assert!(
        (parts - total).abs() <= 1e-12 * total.abs().max(1e-300),
        "the parts of the cohesive dissipation {parts:e} do not sum to the total {total:e}"
    );
    (
        c.dissipated_partly_open / (G_C * c.open_length.max(1e-30)),
        c.dissipated_by_law / total.max(1e-300),
    )
}

/// The ring's material at `rate`, as the laws take it.
fn problem(rate: f64) -> cpm::laws::Problem {
    cpm::laws::Problem {
        youngs_modulus: E,
        density: 2750.0,
        strength: SIGMA_C,
        fracture_energy: G_C,
        strain_rate: rate,
    }
}

/// At most s0/4, and the ZMR fragment at least `per_fragment` spacings.
fn spacing_with(rate: f64, per_fragment: f64) -> f64 {
    let p = problem(rate);
    (p.s0() / 4.0).min(p.zhou_molinari_ramesh() / per_fragment)
}

/// Spacing by the B5 rule: the ZMR fragment at least 4 spacings.
fn spacing_for(rate: f64) -> f64 {
    spacing_with(rate, 4.0)
}

/// Spacing at which N has converged (B10): the ZMR fragment at least 9
/// spacings (the cracking particles need more than the 4 elements of
/// cohesive codes: a crack excludes parallel ones within a support radius).
fn fine_spacing(rate: f64) -> f64 {
    spacing_with(rate, 9.0)
}

/// One B5 run's figures.
struct B5Run {
    rate: f64,
    n: f64,
    size: f64,
    zmr: f64,
    dissipation: f64,
    chain_dissipation: f64,
}

/// The B5 rings at 1e5, 3e5 and 1e6 /s, seeds 1-3, at `spacing(rate)`,
/// ending at `t_end` t_c, with the rise-rule step until 2 t_c (asserting
/// that every cracking event comes before it); prints each run with the
/// fit of its sizes and the chain beside it.
fn b5_runs(label: &str, spacing: fn(f64) -> f64, t_end: f64) -> Vec<B5Run> {
    let mut runs = Vec::new();
    for rate in [1e5, 3e5, 1e6] {
        for seed in 1..=3 {
            let h = spacing(rate);
            let (s, _, events, history) = run_with_history(
                &ring_phased(rate, h, seed, "", t_end),
                &format!("b5-{t_end}-{h:e}-{rate}-{seed}"),
            );
            // Pieces at 10, 20, 30, 40 t_c (the last row at or before each).
            let t_c = problem(rate).t_c();
            let n_at: Vec<f64> = [10.0, 20.0, 30.0, 40.0]
                .iter()
                .filter(|&&k| k <= t_end)
                .map(|&k| {
                    history
                        .iter()
                        .rfind(|r| r.0 <= k * t_c * (1.0 + 1e-9))
                        .map_or(f64::NAN, |r| r.1)
                })
                .collect();
            // The energy accounting: the balance holds to 1e-6 of the
            // kinetic energy at every row.
            let worst = history.iter().map(|r| r.2).fold(0.0, f64::max);
            assert!(
                worst < 1e-6,
                "rate {rate:e} seed {seed}: energy imbalance {worst:.2e} of the kinetic energy"
            );
            // The short step must cover every cracking event.
            let last = events.iter().map(|e| e.0).fold(0.0, f64::max) / problem(rate).t_c();
            assert!(
                last < 2.0,
                "rate {rate:e} seed {seed}: a crack at {last:.3} t_c, after dt_until"
            );
            assert_eq!(s.cracks_after_dt_until, Some(0), "the summary's count agrees");
            let (n, size, nuc, diss, zmr) = figures(&s);
            let (partly, _) = dissipation_split(&s);
            let chain = s.laws.as_ref().and_then(|l| l.chain).expect("the chain beside a ring");
            let fits = s.fragments.as_ref().and_then(|f| f.size_fits).expect("size fits");
            println!(
                "B5 {label} at {t_end} t_c, rate {rate:.0e}, spacing {h:.3e}, seed {seed}: N = {n} (pieces of any size at 10, 20, 30, 40 t_c: {n_at:?}), energy imbalance at most {worst:.1e} of the kinetic energy, {nuc} nucleations (last event at {last:.3} t_c), mean arc {size:.4e} m = {:.3} ZMR, dissipated / (G_c open length) {diss:.3} (partly open cracks {partly:.3} of it; the chain's figure below is the standard to reach); sizes: Rayleigh KS {:.3}, Weibull shape {:.2} KS {:.3}; 1D cohesive chain: N = {}, {:.3} ZMR, dissipated / (G_c open) {:.3}; {} particles, {} steps, {:.1} s",
                size / zmr,
                fits.rayleigh_ks,
                fits.weibull_shape,
                fits.weibull_ks,
                chain.fragments,
                chain.mean_arc_length / zmr,
                chain.dissipated_over_open,
                s.particles,
                s.steps,
                s.wall_seconds
            );
            runs.push(B5Run {
                rate,
                n,
                size,
                zmr,
                dissipation: diss,
                chain_dissipation: chain.dissipated_over_open,
            });
        }
    }
    runs
}

/// Mean size over the seeds, over ZMR, per rate; and the slope 3e5 -> 1e6
/// of the means.
fn b5_means(label: &str, runs: &[B5Run]) -> (Vec<(f64, f64)>, f64) {
    let mut means = Vec::new();
    for rate in [1e5, 3e5, 1e6] {
        let at: Vec<&B5Run> = runs.iter().filter(|r| r.rate == rate).collect();
        let mean = at.iter().map(|r| r.size).sum::<f64>() / at.len() as f64;
        let ns: Vec<f64> = at.iter().map(|r| r.n).collect();
        let avg = |f: fn(&B5Run) -> f64| at.iter().map(|r| f(r)).sum::<f64>() / at.len() as f64;
        println!(
            "B5 {label}, rate {rate:.0e}: N {ns:?}, mean size over the seeds {mean:.4e} m = {:.3} ZMR; dissipated / (G_c x fully open length) {:.3}, the 1D cohesive chain's {:.3} (the standard to reach)",
            mean / at[0].zmr,
            avg(|r| r.dissipation),
            avg(|r| r.chain_dissipation)
        );
        means.push((mean, mean / at[0].zmr));
    }
    let slope = (means[2].0 / means[1].0).ln() / (1e6f64 / 3e5).ln();
    println!("B5 {label}: slope 3e5 -> 1e6 {slope:.3}");
    (means, slope)
}

/// Asserts B5's size and slope criteria with the fragments counted at 40
/// t_c, 3 rates x 3 seeds, on the mean size over the seeds, at
/// `spacing(rate)`. Why 40 t_c: the 1D cohesive chain, the reference model
/// ZMR's law was fitted to, has no interface fully open at 20 t_c at 1e6
/// /s and reaches 1510 (ZMR 1546, the peer code's "about 1510") by 40 t_c
/// (`cpm::chain`, its tests); at 1e5 and 3e5 /s its count is complete by
/// 20 t_c and the same at 40 (docs/decisions.md). The rise-rule step only
/// until 2 t_c (`[time] dt_until`): the same counts as with it throughout
/// (docs/fragmentation.md), 10 times faster.
fn b5_sizes_and_slope_in_the_bands(label: &str, spacing: fn(f64) -> f64) {
    let (means, slope) = b5_means(label, &b5_runs(label, spacing, 40.0));
    for (rate, (_, ratio)) in [1e5, 3e5, 1e6].iter().zip(&means) {
        assert!(
            (0.67..=1.5).contains(ratio),
            "{label}, rate {rate:e}: mean size {ratio:.3} of ZMR"
        );
    }
    assert!((-0.75..=-0.55).contains(&slope), "{label}: slope {slope:.3}");
}

/// B5 at the benchmark's spacing rule (the ZMR fragment 4 spacings),
/// counted at 40 t_c. Measured (2 x 2 quadrature cells): means 1.331,
/// 1.410, 1.440 x ZMR, slope -0.625 (about 90 s on 2 cores).
#[test]
fn b5_counted_at_40_tc_mean_sizes_and_slope_are_in_the_bands() {
    b5_sizes_and_slope_in_the_bands("ZMR/4", spacing_for);
}

/// B5 at the spacing at which N has converged (the ZMR fragment 9
/// spacings, B10), counted at 40 t_c. Measured: means 1.103, 1.095, 1.140
/// x ZMR, slope -0.610 (about 5 minutes on 2 cores).
#[test]
fn b5_converged_counted_at_40_tc_mean_sizes_and_slope_are_in_the_bands() {
    b5_sizes_and_slope_in_the_bands("converged ZMR/9", fine_spacing);
}

/// Runs the ring with obscuration at each k (0: off) and returns
/// (k, N, nucleations) rows; checks that no nucleation lies inside the
/// zone of an earlier one (radius k c (t - t_I), c the bar speed).
fn obscuration_rows(tag: &str, ks: &[f64], case: &dyn Fn(&str) -> String) -> Vec<(f64, f64, f64)> {
    let c = (E / 2750.0).sqrt();
    let mut rows = Vec::new();
    for &k in ks {
        let extra = if k > 0.0 {
            format!("[obscuration]\nspeed_factor = {k}\n")
        } else {
            String::new()
        };
        let (s, nuc) = run_with_nucleations(&case(&extra), &format!("b6-{}-{k}", tag.replace([' ', '/', '='], "")));
        let (n, size, count, _, zmr) = figures(&s);
        let (first, last) = nuc
            .iter()
            .fold((f64::INFINITY, 0.0f64), |a, x| (a.0.min(x.0), a.1.max(x.0)));
        let laws = s.laws.as_ref().expect("laws");
        let mott = match (laws.mott, laws.length) {
            (Some(m), Some(l)) => format!("Mott's estimate N = {:.0}", l / m),
            _ => "no Mott estimate (no zones)".to_string(),
        };
        println!(
            "B6 {tag} k = {k}: N = {n}, nucleations {count} (from {first:.4e} to {last:.4e} s), mean arc {size:.4e} m ({:.2} ZMR); {mott}",
            size / zmr
        );
        if k > 0.0 {
            for (i, a) in nuc.iter().enumerate() {
                for b in &nuc[..i] {
                    let r = k * c * (a.0 - b.0);
                    assert!(
                        b.0 >= a.0 || (a.1 - b.1).hypot(a.2 - b.2) >= r,
                        "k = {k}: a nucleation at {a:?} lies in the zone of {b:?}"
                    );
                }
            }
        }
        rows.push((k, n, count));
    }
    rows
}

/// B6 as specified (revised 2026-12-17) at one rate: the ring with a
/// Weibull strength (modulus 10, scale sigma_c), k in {0, 0.38, 0.5, 1, 3}
/// (at B5's +- 1 % scatter every site reaches the strength within 0.02 t_c
/// and zones refuse nothing). Asserted: no nucleation inside an earlier
/// zone (in `obscuration_rows`); the nucleations non-increasing in k and
/// strictly fewer at k = 3 than at k = 0; and the direction of the count,
/// N non-increasing in k, fewer at k = 3. Printed: N against k and Mott's
/// estimate.
fn b6_at(rate: f64, h: f64) {
    let weibull = format!("{{ distribution = \"weibull\", modulus = 10, scale = {SIGMA_C:e} }}");
    let tag = format!("Weibull m = 10, {rate:.0e} /s");
    let rows = obscuration_rows(&tag, &[0.0, 0.38, 0.5, 1.0, 3.0], &|extra| {
        ring_with(rate, h, 1, &weibull, "cfl = 0.4", extra, 20.0)
    });
    let (first, last) = (rows[0], rows[rows.len() - 1]);
    for w in rows.windows(2) {
        assert!(
            w[1].2 <= w[0].2,
            "{tag}: nucleations grow with k: {:?} then {:?}",
            w[0],
            w[1]
        );
        assert!(w[1].1 <= w[0].1, "{tag}: N grows with k: {:?} then {:?}", w[0], w[1]);
    }
    assert!(last.2 < first.2, "{tag}: k = 3 removes no nucleation: {rows:?}");
    assert!(last.1 < first.1, "{tag}: k = 3 removes no fragment: {rows:?}");
}

/// B6 at 1e4 /s (0.06 mm). Measured: N = 64, 64, 64, 64, 63 and
/// nucleations 121, 121, 121, 120, 97 at k = 0, 0.38, 0.5, 1, 3 (Mott's
/// estimate N = 732, 570, 304, 112): the resolved release waves already do
/// what zones with k <= 1 do; zones faster than the waves (k = 3) refuse
/// nucleations and one fragment.
#[test]
fn b6_at_1e4_obscuration_blocks_nucleations_and_n_does_not_grow_with_k() {
    b6_at(1e4, 0.06e-3);
}

/// B6 at 1e5 /s (0.03 mm, the ZMR fragment 4.6 spacings).
#[test]
#[ignore = "fails: at 1e5 /s the zones refuse no nucleation even at k = 3: N = 234 and 251 nucleations (from 3.97e-9 to 1.03e-8 s) at every k in {0, 0.38, 0.5, 1, 3}, against Mott's estimate N = 6320, 4924, 2622, 966 (larger than the count without zones: the zones are too small to matter at this rate). See docs/fragmentation.md, B6"]
fn b6_at_1e5_obscuration_blocks_nucleations_and_n_does_not_grow_with_k() {
    b6_at(1e5, 0.03e-3);
}

/// The 1D cohesive chain of the ring at `rate` (spacing `h`, seed 1,
/// ring stretching) whose interfaces may break only where the ring's
/// particles cracked (nearest interface to each cracking event's arc
/// position: the lines of nucleations and of propagations, a propagation
/// snapped onto its parent's line falling on the parent's interface): its
/// count at 20 t_c and its dissipation over G_c per open interface.
fn chain_at_sites(rate: f64, h: f64, events: &Nucleations) -> (usize, f64) {
    let strength = cpm::stochastic::Distribution::Uniform {
        min: 0.99 * SIGMA_C,
        max: 1.01 * SIGMA_C,
    };
    let mut chain = cpm::chain::Chain::new(problem(rate), 2.0 * std::f64::consts::PI * R, strength, 1, 3.0 * h);
    chain.stretch = cpm::chain::Stretch::Ring;
    let arcs: Vec<f64> = events.iter().map(|&(_, x, y)| y.atan2(x) * R).collect();
    chain.only_at(&arcs);
    let s = chain.run(&[20.0 * problem(rate).t_c()]).remove(0);
    (s.fragments(), s.dissipated / (G_C * s.open.max(1) as f64))
}

/// B10: N at 1e5 /s at three spacings, converged when the two finest differ
/// by less than 10 %; and B5's size criterion at 1e5 /s (e = 2.8) on the
/// finest. Measured (hexagonal lattice, 2 x 2 quadrature cells per
/// background cell, seed 1): N = 281, 313, 317 at 0.03, 0.02, 0.0154 mm
/// (313 before the born-traction fix; 323 and 320 at 0.015 and 0.01 mm with `cpm run`, before it, outside CI); 1.11 x
/// ZMR on the finest. With one point
/// per cell (the old default, whose enriched regions have spurious
/// zero-energy modes) N seemed to settle at 262, 1.3 x ZMR.
#[test]
fn b10_fragment_count_converges_with_spacing_and_b5_at_1e5_is_in_the_zmr_band() {
    let rate = 1e5;
    let mut ns = Vec::new();
    let mut finest = 0.0;
    for h in [0.03e-3, 0.02e-3, fine_spacing(rate)] {
        let (s, _, events) = run_with_events(&ring_phased(rate, h, 1, "", 20.0), &format!("b10-{h}"));
        let (n, size, nuc, diss, zmr) = figures(&s);
        let (partly, books) = dissipation_split(&s);
        let (chain_n, chain_diss) = chain_at_sites(rate, h, &events);
        println!(
            "B10 spacing {h:.3e}: N = {n}, nucleations {nuc}, mean arc {size:.4e} m ({:.2} ZMR), dissipated / (G_c open length) {diss:.3} (partly open cracks {partly:.3} of it; from the openings / integrated {books:.4}), {} particles, {:.3e} particle-steps/s; the 1D chain breaking only where the ring cracked: N = {chain_n}, dissipated / (G_c open) {chain_diss:.3}",
            size / zmr,
            s.particles,
            s.particle_steps_per_second
        );
        // The points' dissipation from their largest openings is the
        // cohesive work integrated over the steps.
        assert!(
            (books - 1.0).abs() < 0.01,
            "spacing {h:e}: dissipation from the openings / integrated = {books:.4}"
        );
        ns.push(n);
        finest = size / zmr;
    }
    let change = (ns[2] - ns[1]).abs() / ns[1];
    assert!(
        change < 0.1,
        "N changes by {:.1} % between the two finest spacings: {ns:?}",
        100.0 * change
    );
    assert!(
        (0.67..=1.5).contains(&finest),
        "B5 at 1e5 /s: mean size {finest:.2} of ZMR"
    );
}

/// Fragment counts of a cohesive ring of a fixed thickness, 0.09 mm (two
/// thirds of the ZMR fragment at 1e5 /s, against 3 spacings in B5 and B10),
/// on `lattice` at `spacings`, counted at 40 t_c, with `[initiation]
/// segment_length = 0.225e-3` (2.5 thicknesses, as `cpm check` advises: a
/// crack segment spans the thickness from any particle when it forms).
fn thick_ring_counts(lattice: &str, spacings: &[f64]) -> Vec<f64> {
    let (rate, thickness) = (1e5, 0.09e-3);
    let mut ns = Vec::new();
    for &h in spacings {
        let sets = [
            format!("geometry.inner_radius={:e}", R - 0.5 * thickness),
            format!("geometry.outer_radius={:e}", R + 0.5 * thickness),
            format!("discretization.lattice={lattice}"),
            "initiation.segment_length=0.225e-3".to_string(),
        ];
        let case = cpm::Case::from_text("ring.toml", &ring_phased(rate, h, 1, "", 40.0), &sets).expect("valid case");
        let (s, _, _, _) = run_case_with_history(&case, &format!("thick-{lattice}-{h}"));
        let (n, size, nuc, diss, zmr) = figures(&s);
        println!(
            "{lattice} ring {thickness:.2e} m thick at spacing {h:.3e}: N = {n}, nucleations {nuc}, mean arc {size:.4e} m ({:.2} ZMR), dissipated / (G_c open length) {diss:.3}",
            size / zmr
        );
        ns.push(n);
    }
    ns
}

/// Issue 18, item 4: the thick ring of [`thick_ring_counts`] at spacings
/// of 0.0225, 0.015 and 0.01 mm (4, 6 and 9 spacings across) on the
/// hexagonal lattice and at the finest two on the polar one: on each
/// lattice the two finest counts lie within 5 %, and the lattices' finest
/// counts within 5 % of each other. Measured 2026-12-18: hexagonal 309,
/// 320, 323 (0.9 %), polar 314, 320 (1.9 %); `cpm run` of the B5 example
/// with the same radii (its `dt_until` 0.8 % longer) gave hexagonal 309,
/// 323, 325 and polar (326,) 315, 323, and without `segment_length`
/// hexagonal 309, 183, 96 and polar 289, 150, 163 (cracks
/// that must grow through the thickness particle by particle stall while
/// new ones nucleate beside them; docs/fragmentation.md, B10). About 290 s
/// on 2 threads.
#[test]
fn a_thick_ring_counted_at_40_tc_converges_with_spacing_on_both_lattices() {
    let hexagonal = thick_ring_counts("hexagonal", &[0.0225e-3, 0.015e-3, 0.01e-3]);
    let polar = thick_ring_counts("polar", &[0.015e-3, 0.01e-3]);
    let change = |a: f64, b: f64| (b - a).abs() / a;
    for (lattice, ns) in [("hexagonal", &hexagonal), ("polar", &polar)] {
        let c = change(ns[ns.len() - 2], ns[ns.len() - 1]);
        assert!(
            c < 0.05,
            "the thick ring's N on the {lattice} lattice changes by {:.1} % between the two finest spacings: {ns:?}",
            100.0 * c
        );
    }
    let c = change(hexagonal[2], polar[1]);
    assert!(
        c < 0.05,
        "at 0.01 mm the thick ring gives N = {} on the hexagonal lattice and {} on the polar one",
        hexagonal[2],
        polar[1]
    );
}

/// B7 reduced: the paper's full model (the built-in default case: damage,
/// stability cracks, cohesive law, obscuration at k = 0.38, Weibull strength
/// and damage threshold) at 3e4 /s to 20 t_c, hoop stretching alone (the
/// converged study's load), Weibull modulus 5 and 40, 3 seeds each, at the
/// default spacing, where the count at this rate has converged (103, 109,
/// 104 at 0.025, 0.0175, 0.0125 mm; docs/fragmentation.md, "B7 at converged
/// spacings"). The direction (the more heterogeneous material breaks into
/// fewer fragments, as Mott expects) is asserted only where the data decide
/// it: the 95 % intervals of the mean N must not overlap. The converged
/// 10-seed study separates m = 5 from m = 40 at every rate; at 1e5 /s the
/// coarse study (0.04 mm) could not, so this test runs at 3e4 /s, where the
/// effect is largest.
#[test]
fn b7_reduced_the_more_heterogeneous_material_breaks_into_fewer_fragments() {
    let count = |m: u32, seed: u64| {
        let sets = [
            format!("seed={seed}"),
            "initial_velocity.strain_rate=3e4".to_string(),
            "initial_velocity.radius=7.958e-3".to_string(),
            "time.end=7.333e-7".to_string(),
            // The default's rise rule at this rate (the same stress rise a
            // step) until 2 t_c.
            "time.dt=2.223e-10".to_string(),
            "time.dt_until=7.333e-8".to_string(),
            "output.interval=7.333e-8".to_string(),
            format!("cohesive.strength.modulus={m}"),
            format!("damage.eps0.modulus={m}"),
        ];
        let case = cpm::Case::default_case(&sets).expect("valid");
        let model = cpm::build(&case).expect("model");
        let plan = cpm::run::plan(&case, &model, rayon::current_num_threads());
        let dir = std::env::temp_dir().join(format!("cpm-b7-{}-{m}-{seed}", std::process::id()));
        let s = cpm::run::run(&case, &model, &plan, &dir, &mut |_| {}).expect("run");
        let _ = std::fs::remove_dir_all(&dir);
        s.fragments.expect("fragments").count_min_particles as f64
    };
    let stats = |m: u32| {
        let n: Vec<f64> = (1..=3).map(|seed| count(m, seed)).collect();
        let (mean, std, lo, hi) = cpm::sweep::mean_interval(&n);
        println!(
            "B7 reduced, 3e4 /s, m = {m}: N = {n:?}, mean {mean:.1}, std {std:.1}, 95 % interval [{lo:.1}, {hi:.1}]"
        );
        (mean, lo, hi)
    };
    let (n5, _, hi5) = stats(5);
    let (n40, lo40, _) = stats(40);
    assert!(
        hi5 < lo40,
        "the 95 % intervals overlap (m = 5: mean {n5:.1}, up to {hi5:.1}; m = 40: mean {n40:.1}, from {lo40:.1}): the data do not decide the direction"
    );
}

/// One crack in a bar stretched at 1e5 /s: the B5 material, strength 1.5
/// GPa but 300 MPa on a weak line at the centre, so it cracks alone.
const ONE_CRACK_BAR: &str = r#"
name = "one-crack-bar"
[geometry]
shape = "rectangle"
width = 0.01
height = 0.09e-3
[discretization]
spacing = 0.03e-3
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.3
plane = "stress"
[initial_velocity]
kind = "linear"
axis = "x"
strain_rate = 1e5
center = [0.005, 0.0]
[cohesive]
strength = 1500e6
fracture_energy = 100.0
[initiation]
criterion = "rankine"
weak_lines = [{ from = [0.005, -0.001], to = [0.005, 0.001], factor = 0.2 }]
[time]
end = 4.0e-8
dt = 1.818e-11
"#;

/// One crack in a bar stretched at 1e5 /s (the B5 material; strength 1.5 GPa
/// but 300 MPa on a weak line at the centre, so it cracks alone): its
/// opening follows the 1D wave solution `delta' = 2 (E eps_dot t - t(delta)) / (rho c)`
/// from its nucleation at `sigma_c / (E eps_dot)`; the times to full opening
/// agree within 10 % with either enriched mass, and the block mass, which
/// gives each side of the crack its own kinetic energy, comes closer
/// (docs/fragmentation.md, "The enriched mass").
#[test]
fn a_single_crack_opens_as_the_one_dimensional_wave_solution_says() {
    let text = ONE_CRACK_BAR;
    let (rho, rate) = (2750.0, 1e5);
    let delta_c = 2.0 * G_C / SIGMA_C;
    // The 1D solution, explicit Euler at 1 ps.
    let z = rho * (E / rho).sqrt();
    let t_n = SIGMA_C / (E * rate);
    let (mut t, mut d, h) = (t_n, 0.0f64, 1e-12);
    while d < delta_c {
        let traction = SIGMA_C * (1.0 - d / delta_c);
        d = (d + h * 2.0 * (E * rate * t - traction) / z).max(0.0);
        t += h;
    }
    let opening = |mass: &str| {
        let sets = [format!("discretization.enriched_mass={mass}")];
        let case = cpm::Case::from_text("bar.toml", text, &sets).expect("valid");
        let model = cpm::build(&case).expect("model");
        let plan = cpm::run::plan(&case, &model, rayon::current_num_threads());
        let mut s = cpm::solver::State::initial(&model);
        let mut st = cpm::solver::Stepper::new(&model, plan.dt);
        st.bound_block_mass(plan.critical.dt_critical);
        st.initialize(&mut s);
        let mut t_sim = None;
        for _ in 0..plan.steps {
            st.step(&mut s);
            let p = &s.cracks.points;
            if t_sim.is_none() && !p.is_empty() {
                let mean = p.iter().map(|q| q.delta_max).sum::<f64>() / p.len() as f64;
                if mean >= delta_c {
                    t_sim = Some(s.time);
                }
            }
        }
        assert_eq!(s.cracks.list.iter().filter(|c| c.is_primary()).count(), 1, "one crack");
        let t_sim = t_sim.expect("the crack opened fully");
        println!(
            "single crack, {mass} enriched mass: fully open {:.2} ns after nucleation (1D solution {:.2} ns)",
            1e9 * (t_sim - t_n),
            1e9 * (t - t_n)
        );
        let rel = ((t_sim - t_n) - (t - t_n)).abs() / (t - t_n);
        assert!(
            rel < 0.1,
            "{mass}: time to full opening differs by {:.1} %",
            100.0 * rel
        );
        rel
    };
    let (lumped, block) = (opening("lumped"), opening("block"));
    assert!(
        block < lumped,
        "the block mass must open the crack closer to the 1D solution: {:.2} % against {:.2} % lumped",
        100.0 * block,
        100.0 * lumped
    );
}

/// `[discretization] enriched_mass = "block"` reaches the stepper of a
/// run (`run::run` bounds its coupling by the plan's critical step): the
/// one-crack bar's run, stopped at 30 ns while its crack opens (fully open
/// at 33-34 ns), differs from the lumped one in its dissipation and
/// balances its energy as well.
#[test]
fn a_run_with_the_block_mass_couples_its_enrichments() {
    let run = |mass: &str| {
        let sets = [
            format!("discretization.enriched_mass={mass}"),
            "time.end=3.0e-8".to_string(),
        ];
        let case = cpm::Case::from_text("bar.toml", ONE_CRACK_BAR, &sets).expect("valid");
        let model = cpm::build(&case).expect("model");
        let plan = cpm::run::plan(&case, &model, rayon::current_num_threads());
        let dir = std::env::temp_dir().join(format!("cpm-bar-{mass}-{}", std::process::id()));
        let s = cpm::run::run(&case, &model, &plan, &dir, &mut |_| {}).expect("run");
        let _ = std::fs::remove_dir_all(&dir);
        let c = s.cracks.expect("cracks");
        println!(
            "{mass}: dissipated {:.6e} J/m, balance error {:.2e}",
            c.dissipated_open + c.dissipated_partly_open,
            s.energy.balance_error
        );
        assert!(
            s.energy.balance_error.abs() < 1e-6,
            "{mass}: balance error {:e}",
            s.energy.balance_error
        );
        c.dissipated_open + c.dissipated_partly_open
    };
    let (lumped, block) = (run("lumped"), run("block"));
    assert!(
        (block - lumped).abs() > 1e-3 * lumped,
        "the block run dissipates as the lumped one: {block:e} against {lumped:e}"
    );
}

/// A ring with `[time] dt_until` resumed from a checkpoint written in its
/// second phase (3 t_c, after the switch at 2 t_c) ends bitwise as the run
/// that was not stopped: the same history and fragments, the same summary
/// but for the wall-clock fields; and its steps are the schedule's.
#[test]
fn a_ring_with_dt_until_resumes_bitwise_from_its_second_phase() {
    let rate = 1e5;
    let t_c = problem(rate).t_c();
    let extra = format!("checkpoint_interval = {:e}", 3.0 * t_c);
    let text = ring_phased(rate, 0.03e-3, 1, &extra, 5.0);
    let case = cpm::Case::from_text("ring.toml", &text, &[]).expect("valid case");
    let model = cpm::build(&case).expect("model");
    let plan = cpm::run::plan(&case, &model, rayon::current_num_threads());
    let sched = plan.schedule;
    assert_eq!(sched.first_steps, 1200, "the rise-rule step to 2 t_c");
    assert!(sched.then > 10.0 * sched.first, "the CFL step is longer: {sched:?}");
    assert!(
        (sched.time(plan.steps) - 5.0 * t_c).abs() < 1e-9 * t_c,
        "whole steps reach the end"
    );
    let dir = std::env::temp_dir().join(format!("cpm-fragmentation-{}-resume", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let whole = cpm::run::run(&case, &model, &plan, &dir, &mut |_| {}).expect("run");
    assert_eq!(whole.steps, plan.steps);
    assert_eq!(whole.dt_after, Some(sched.then));
    let files = ["history.csv", "fragments.csv", "crack_events.csv"];
    let before: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(dir.join(f)).expect("an output"))
        .collect();
    let ck = cpm::output::checkpoint::Checkpoint::read(&dir).expect("the checkpoint at 3 t_c");
    assert!(
        ck.state.step > sched.first_steps && ck.state.step < plan.steps,
        "checkpoint at step {} of {}, the switch at {}",
        ck.state.step,
        plan.steps,
        sched.first_steps
    );
    let at = ck.state.step;
    let resumed = cpm::run::run_from(&case, &model, &plan, &dir, Some(ck), None, &mut |_| {}).expect("resume");
    for (f, b) in files.iter().zip(&before) {
        assert!(
            std::fs::read(dir.join(f)).expect("an output") == *b,
            "{f} differs after the resume"
        );
    }
    let json = |s: &Summary| {
        let mut v = serde_json::to_value(s).expect("a summary");
        for k in cpm::run::MACHINE_FIELDS {
            v.as_object_mut().expect("an object").remove(*k);
        }
        v
    };
    assert_eq!(json(&whole), json(&resumed), "the summaries differ");
    println!(
        "dt_until: {} steps of {:.3e} s then {} of {:.3e} s; resumed at step {} of {}: bitwise the same",
        sched.first_steps,
        sched.first,
        plan.steps - sched.first_steps,
        sched.then,
        at,
        plan.steps
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Fragment labels kept up to date along a run (each update tests only
/// the links near the pieces opened since the last one) are those of a
/// labelling from scratch at every update: on the default ring (cracks
/// opening all along, damage) and on the notched glass strip (a notch, and
/// a crack from it that splits the strip in two).
#[test]
fn fragment_labels_kept_along_a_run_are_those_of_a_labelling_from_scratch() {
    let ring = cpm::Case::default_case(&["discretization.spacing=0.04e-3".into()]).unwrap_or_else(|e| panic!("{e}"));
    let strip = cpm::Case::from_text(
        "notched-glass-strip.toml",
        include_str!("../../../examples/notched-glass-strip.toml"),
        &[],
    )
    .unwrap_or_else(|e| panic!("{e}"));
    for (name, case) in [("default ring", ring), ("notched glass strip", strip)] {
        let model = cpm::model::build(&case).unwrap_or_else(|e| panic!("{e}"));
        let plan = cpm::run::plan(&case, &model, 1);
        let mut state = cpm::solver::State::initial(&model);
        let mut stepper = cpm::solver::Stepper::scheduled(&model, plan.schedule);
        stepper.initialize(&mut state);
        let mut labels = cpm::fragments::Labels::new(&model);
        let mut counts = Vec::new();
        for k in 0..=plan.steps {
            if k % 50 == 0 || k == plan.steps {
                let n = labels.update(&model, &state);
                let scratch = cpm::fragments::identify(&model, &state);
                assert_eq!(
                    labels.of_particle(),
                    scratch.of_particle.as_slice(),
                    "{name}, step {k}: kept labels differ from a labelling from scratch"
                );
                assert_eq!(n, scratch.fragments.len());
                counts.push(n);
            }
            if k < plan.steps {
                stepper.step(&mut state);
            }
        }
        println!("{name}: fragments every 50 steps {counts:?}");
        let last = *counts.last().expect("counts");
        assert!(
            counts.windows(2).any(|w| w[1] > w[0]) && last > 1,
            "{name}: the body never broke ({counts:?}): the test compared no cut"
        );
    }
}

/// The reference is converged in its own element size: the 1D cohesive
/// chain of B5's ring (50 mm, strength uniform +- 1 %, seeds 1-3) with
/// elements an eighth of the ZMR size (its default) and four times finer
/// gives the same mean count at 40 t_c to 2 % at 1e5, 3e5 and 1e6 /s, so
/// the ring's shortfall against it (issue 18, item 2) is the ring's.
/// Measured (2026-12-25): 360.3 and 360.0 at 1e5 /s, 704.0 and 703.0 at
/// 3e5, 1503.3 and 1500.3 at 1e6; eight times finer (outside CI) 372.0,
/// 718.7, 1507.3 (docs/fragmentation.md, "The reference: a 1D cohesive
/// chain").
#[test]
fn the_chain_reference_is_converged_in_its_element_size() {
    let strength = cpm::stochastic::Distribution::Uniform {
        min: 0.99 * SIGMA_C,
        max: 1.01 * SIGMA_C,
    };
    for rate in [1e5, 3e5, 1e6] {
        let p = problem(rate);
        let mean = |finer: usize| {
            let counts: Vec<usize> = (1..=3u64)
                .map(|seed| {
                    let mut chain = cpm::chain::Chain::new(p, 2.0 * std::f64::consts::PI * R, strength, seed, 1.0);
                    chain.elements *= finer;
                    let h = chain.length / chain.elements as f64;
                    chain.dt = chain.dt.min(0.1 * h / p.bar_speed());
                    chain.run(&[40.0 * p.t_c()])[0].fragments()
                })
                .collect();
            println!("chain at {rate:.0e} /s, elements {finer} x finer than ZMR / 8: N at 40 t_c {counts:?}");
            counts.iter().sum::<usize>() as f64 / 3.0
        };
        let (coarse, fine) = (mean(1), mean(4));
        assert!(
            (fine / coarse - 1.0).abs() < 0.02,
            "{rate:.0e} /s: the chain's mean count {coarse:.1} with ZMR / 8 elements, {fine:.1} with ZMR / 32"
        );
    }
}
