//! Results are bitwise identical for 1 and 2 threads: the build (rows,
//! masses, critical step) and every step (gather passes, fixed-order
//! reductions), with prescribed velocities, tractions and a jittered cloud.

mod common;

use cpm::crack::CrackKind;
use cpm::run::plan;
use cpm::solver::State;
use cpm::{build, Case};

const CASE: &str = r#"
name = "determinism"
seed = 11
[geometry]
shape = "polygon"
vertices = [[0.0, 0.0], [0.2, 0.0], [0.2, 0.1], [0.1, 0.14], [0.0, 0.1]]
holes = [[[0.05, 0.03], [0.08, 0.03], [0.08, 0.06], [0.05, 0.06]]]
[discretization]
spacing = 0.002
lattice = "hexagonal"
jitter = 0.2
[material]
density = 2450.0
youngs_modulus = 32e9
poisson_ratio = 0.2
[initial_velocity]
kind = "uniform"
velocity = [1.0, -0.5]
[[boundary]]
region = { box = [[-0.001, -0.001], [0.001, 0.101]] }
velocity = { x = -2.0 }
time_function = { kind = "ramp", start = 0.0, duration = 2e-6 }
[[boundary]]
region = { box = [[0.15, 0.09], [0.21, 0.13]] }
traction = [1e6, 2e6]
[[boundary]]
region = { edge = "inner" }
pressure = 5e6
time_function = { kind = "step", start = 1e-6, duration = 3e-6 }
[time]
end = 10e-6
"#;

/// Everything that defines the state, as bits.
fn fingerprint(s: &State<2>) -> Vec<u64> {
    let mut bits: Vec<u64> = Vec::new();
    let c = &s.cracks;
    for v in
        s.u.iter()
            .chain(&s.v)
            .chain(&s.force)
            .chain(&c.u)
            .chain(&c.v)
            .chain(&c.force)
    {
        bits.extend(v.iter().map(|x| x.to_bits()));
    }
    for k in &c.list {
        bits.push(k.particle as u64);
        bits.extend(k.normal.iter().map(|x| x.to_bits()));
    }
    for p in &c.points {
        bits.push(p.delta_max.to_bits());
        bits.extend(p.jump.iter().map(|x| x.to_bits()));
    }
    bits.push(c.cohesive_work.to_bits());
    bits.extend(
        s.damage
            .iter()
            .chain(&s.kappa)
            .chain(&s.damage_work)
            .map(|x| x.to_bits()),
    );
    bits.push(s.external_work.to_bits());
    bits.push(s.initial_energy.to_bits());
    bits
}

/// What a run gives: the state's bits, the step's bits, the build's bits,
/// and what formed (nucleated and propagated cracks, cohesive points, the
/// largest damage), so that a fracture test can assert that it fractured.
struct Run {
    bits: Vec<u64>,
    dt: u64,
    build: Vec<u64>,
    cracks: usize,
    points: usize,
    max_damage: f64,
}

fn run_with(threads: usize, text: &str, sets: &[String]) -> Run {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let case = Case::from_text("determinism.toml", text, sets).unwrap_or_else(|e| panic!("{e}"));
        let model = build(&case).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            model.particles.len() > 4000,
            "the model must be large enough to split across threads"
        );
        let p = plan(&case, &model, threads);
        let (state, stepper) = common::run_to_end(&model, &p);
        let e = stepper.energy(&state);
        let build_bits: Vec<u64> = model
            .particles
            .mass
            .iter()
            .chain(&model.quadrature.values)
            .chain(model.quadrature.by_particle.grad.iter().flat_map(|g| g.iter()))
            .map(|x| x.to_bits())
            .collect();
        let mut fp = fingerprint(&state);
        fp.extend([e.kinetic, e.strain, e.total].map(f64::to_bits));
        let c = &state.cracks;
        Run {
            bits: fp,
            dt: p.dt.to_bits(),
            build: build_bits,
            cracks: c
                .list
                .iter()
                .filter(|k| matches!(k.kind, CrackKind::Nucleation | CrackKind::Propagation))
                .count(),
            points: c.points.len(),
            max_damage: state.damage.iter().copied().fold(0.0, f64::max),
        }
    })
}

/// Asserts that two runs are bitwise the same, and returns the first.
fn same_bits(a: Run, b: Run) -> Run {
    assert_eq!(
        a.bits.len(),
        b.bits.len(),
        "different numbers of cracks or cohesive points"
    );
    let first = a.bits.iter().zip(&b.bits).position(|(x, y)| x != y);
    assert!(
        first.is_none(),
        "states differ first at word {first:?} of {}",
        a.bits.len()
    );
    a
}

#[test]
fn one_and_two_threads_give_identical_bits() {
    let (a, b) = (run_with(1, CASE, &[]), run_with(2, CASE, &[]));
    assert_eq!(a.build, b.build, "the build differs between thread counts");
    assert_eq!(a.dt, b.dt, "the time step differs between thread counts");
    let a = same_bits(a, b);
    // The run did something: work was done by the loads (the external
    // work is the fifth word from the end of the fingerprint).
    assert!(f64::from_bits(a.bits[a.bits.len() - 5]) != 0.0);
}

#[test]
fn one_and_two_threads_give_identical_bits_with_cracks() {
    // The B3 strip, fine enough to split across threads, run until the crack is open.
    let text = include_str!("../../../examples/b3-cohesive-strip.toml");
    let sets = ["discretization.spacing=5e-5".to_string(), "time.end=5.4e-6".to_string()];
    let a = same_bits(run_with(1, text, &sets), run_with(2, text, &sets));
    println!("{} cracks, {} cohesive points", a.cracks, a.points);
    assert!(
        a.cracks > 0 && a.points > 0,
        "no crack formed: the test compared no fracture"
    );
}

#[test]
fn one_and_two_threads_give_identical_bits_under_the_crack_tip_rule() {
    // B9 under the crack-tip rule until the crack has grown about 10 mm from the notch (x = 61 mm at 29.7 us).
    let text = include_str!("../../../examples/b9-branching.toml");
    let sets = [
        "initiation.propagation=tip".to_string(),
        "cohesive.strength=8e6".to_string(),
        "time.end=30e-6".to_string(),
    ];
    let a = same_bits(run_with(1, text, &sets), run_with(2, text, &sets));
    println!("{} cracks, {} cohesive points", a.cracks, a.points);
    assert!(
        a.cracks > 0 && a.points > 0,
        "no crack formed: the test compared no fracture"
    );
}

#[test]
fn one_and_two_threads_give_identical_bits_with_damage_the_stability_criterion_and_random_strengths() {
    let text = include_str!("../../../examples/strip-damage-stability.toml");
    let a = same_bits(run_with(1, text, &[]), run_with(2, text, &[]));
    println!(
        "{} cracks, {} cohesive points, largest damage {:.3}",
        a.cracks, a.points, a.max_damage
    );
    assert!(
        a.cracks > 0 && a.points > 0,
        "no crack formed: the test compared no fracture"
    );
    assert!(a.max_damage > 0.0, "no damage grew: the test compared no damage");
}

/// Fragments of the default case (the paper's model on the ring: damage,
/// stability cracks, obscuration, Weibull strength) with `threads` threads
/// and `seed`: the fragment of every particle and each fragment's mass bits.
fn ring_fragments(threads: usize, seed: u64) -> (Vec<usize>, Vec<u64>) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let sets = [format!("seed={seed}"), "discretization.spacing=0.04e-3".into()];
        let case = Case::default_case(&sets).unwrap_or_else(|e| panic!("{e}"));
        let model = build(&case).unwrap_or_else(|e| panic!("{e}"));
        let p = plan(&case, &model, threads);
        let (state, _) = common::run_to_end(&model, &p);
        let f = cpm::fragments::identify(&model, &state);
        let masses = f.fragments.iter().map(|x| x.mass.to_bits()).collect();
        (f.of_particle, masses)
    })
}

#[test]
fn the_same_seed_gives_the_same_fragments_for_any_thread_count_and_another_seed_others() {
    let (ids1, m1) = ring_fragments(1, 1);
    let (ids2, m2) = ring_fragments(2, 1);
    println!("default ring, seed 1: {} fragments", m1.len());
    assert!(m1.len() > 10, "the ring fragments: {} pieces", m1.len());
    assert_eq!(ids1, ids2, "fragment ids differ between 1 and 2 threads");
    assert_eq!(m1, m2, "fragment masses differ between 1 and 2 threads");
    let (ids3, m3) = ring_fragments(2, 2);
    println!("default ring, seed 2: {} fragments", m3.len());
    assert!(ids3 != ids1, "another seed gives the same fragments");
}

/// A 3D run's bits (masses, rows, critical step, and u, v, force after 150
/// steps) on `threads` threads: a jittered tube on the face-centred
/// lattice, expanding, with one end driven along its axis.
fn tube_bits(threads: usize) -> Vec<u64> {
    use cpm::geometry::{Lattice, Solid, P3};
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool");
    pool.install(|| {
        let solid = Solid::Tube {
            center: P3::new(0.01, 0.0, -0.02),
            inner_radius: 0.008,
            outer_radius: 0.0095,
            length: 0.008,
            axis: 2,
        };
        let material = cpm::material::Elastic::isotropic(275e9, 0.25, 2750.0);
        let mut model = common::solid_model(solid, 0.5e-3, Lattice::FaceCentredCubic, 0.2, material);
        assert!(model.particles.len() > 4000, "{} particles", model.particles.len());
        let axis = P3::new(0.01, 0.0, -0.02);
        model.initial_velocity = model
            .particles
            .position
            .iter()
            .map(|x| {
                let mut d = x - axis;
                d.z = 0.0;
                d * 1e3
            })
            .collect();
        model.time_functions = vec![cpm::case::TimeFunction::Constant];
        model.prescribed = (0..model.particles.len() as u32)
            .filter(|&i| model.particles.position[i as usize].z < -0.024 + 1e-3)
            .map(|particle| cpm::model::Prescribed {
                particle,
                component: 2,
                velocity: -1.0,
                time_function: 0,
            })
            .collect();
        assert!(!model.prescribed.is_empty());
        let dt = 0.4 * cpm::solver::critical_time_step(&model, 300, 1e-4).dt_critical;
        let mut s = State::initial(&model);
        let mut st = cpm::solver::Stepper::new(&model, dt);
        st.initialize(&mut s);
        for _ in 0..150 {
            st.step(&mut s);
        }
        let e = st.energy(&s);
        model
            .particles
            .mass
            .iter()
            .chain(&model.quadrature.values)
            .chain(model.quadrature.by_particle.grad.iter().flat_map(|g| g.iter()))
            .chain(s.u.iter().chain(&s.v).chain(&s.force).flat_map(|v| v.iter()))
            .chain(&[dt, e.kinetic, e.strain, e.total])
            .map(|x| x.to_bits())
            .collect()
    })
}

#[test]
fn one_and_two_threads_give_identical_bits_in_3d() {
    let (a, b) = (tube_bits(1), tube_bits(2));
    assert_eq!(a.len(), b.len());
    let first = a.iter().zip(&b).position(|(x, y)| x != y);
    assert!(
        first.is_none(),
        "3D: 1 and 2 threads differ from value {first:?} of {}",
        a.len()
    );
}
