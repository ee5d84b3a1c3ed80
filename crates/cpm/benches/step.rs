//! Criterion benchmarks of one explicit step at about 1e4, 1e5 and 1e6
//! particles (2D and 3D, dilation 2, default quadrature) on 1 and 2 threads, one
//! step of the built-in default case while it fragments (damage, stability
//! criterion, cohesive cracks, 2 x 2 quadrature cells), and a STREAM-like
//! triad for the machine's memory bandwidth. Results and the bandwidth
//! floor are discussed in `docs/performance.md`.

use cpm::dim::{Dim, Dimension};
use cpm::model::Model;
use cpm::solver::{State, Stepper};
use cpm::{build, Case};
use criterion::measurement::WallTime;
use criterion::{criterion_group, criterion_main, BenchmarkGroup, BenchmarkId, Criterion, Throughput};
use rayon::prelude::*;
use std::time::Duration;

/// A square plate of side 1 m with `n` particles along a side, expanding radially.
fn plate(n: usize) -> Case {
    let text = format!(
        r#"
name = "bench"
[geometry]
shape = "rectangle"
width = 1.0
height = 1.0
[discretization]
spacing = {}
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.3
[initial_velocity]
kind = "radial"
strain_rate = 1e3
center = [0.5, 0.5]
[time]
end = 1e-3
"#,
        1.0 / (n - 1) as f64
    );
    Case::from_text("bench.toml", &text, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// A rayon pool of `threads` workers.
fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("pool")
}

/// A group with the sampling every benchmark here uses.
fn group<'a>(c: &'a mut Criterion, name: &str) -> BenchmarkGroup<'a, WallTime> {
    let mut group = c.benchmark_group(name);
    group
        .sample_size(10)
        .warm_up_time(Duration::from_secs(1))
        .measurement_time(Duration::from_secs(4));
    group
}

/// Benchmarks one step of `model` with step `dt` on 1 and 2 threads, from
/// the state first advanced to `from` s, as the run loop takes it between
/// history rows (no point energies kept).
fn bench_steps<const D: usize>(group: &mut BenchmarkGroup<'_, WallTime>, model: &Model<D>, dt: f64, from: f64)
where
    Dim: Dimension<D>,
{
    let n = model.particles.len();
    group.throughput(Throughput::Elements(n as u64));
    for threads in [1usize, 2] {
        let pool = pool(threads);
        let mut state = State::initial(model);
        let mut stepper = Stepper::new(model, dt);
        stepper.keep_energies(false);
        pool.install(|| {
            stepper.initialize(&mut state);
            while state.time < from {
                stepper.step(&mut state);
            }
        });
        group.bench_with_input(BenchmarkId::new(format!("{threads}-thread"), n), &n, |b, _| {
            b.iter(|| pool.install(|| stepper.step(&mut state)))
        });
    }
}

fn step(c: &mut Criterion) {
    let mut group = group(c, "step");
    for side in [100usize, 317, 1000] {
        let model = build(&plate(side)).unwrap_or_else(|e| panic!("{e}"));
        // Half the simple estimate of the critical step: stable, and no
        // eigenvalue search needed here.
        let dt = 0.5 * model.spacing / model.material.dilatational_speed();
        bench_steps(&mut group, &model, dt, 0.0);
    }
    group.finish();
}

/// A cube of side 1 m with `n` particles along an edge (cubic lattice),
/// expanding radially.
fn cube(n: usize) -> Case {
    let text = format!(
        r#"
name = "bench3d"
dimension = 3
[geometry]
shape = "box"
width = 1.0
height = 1.0
depth = 1.0
[discretization]
spacing = {}
lattice = "cubic"
[material]
density = 2750.0
youngs_modulus = 275e9
poisson_ratio = 0.3
[initial_velocity]
kind = "radial"
strain_rate = 1e3
center = [0.5, 0.5, 0.5]
[time]
end = 1e-3
"#,
        1.0 / (n - 1) as f64
    );
    Case::from_text("bench3d.toml", &text, &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// The 3D elastic step at 22^3, 47^3 and 100^3 particles (the last takes
/// minutes to build and about 5 GB).
fn step_3d(c: &mut Criterion) {
    let mut group = group(c, "step_3d");
    for side in [22usize, 47, 100] {
        let model = cpm::model::build_solid(&cube(side)).unwrap_or_else(|e| panic!("{e}"));
        let dt = 0.5 * model.spacing / model.material.dilatational_speed();
        bench_steps(&mut group, &model, dt, 0.0);
    }
    group.finish();
}

/// `a = b + s c` over arrays far larger than the caches (3 x 128 MiB).
fn triad(c: &mut Criterion) {
    let n = 1 << 24;
    let mut a = vec![0.0f64; n];
    let b = vec![1.0f64; n];
    let cc = vec![2.0f64; n];
    let mut group = group(c, "triad");
    // Bytes the program asks for: two reads and one write of 8 bytes
    // (write-allocate traffic not counted, as in STREAM).
    group.throughput(Throughput::Bytes(24 * n as u64));
    for threads in [1usize, 2] {
        let pool = pool(threads);
        group.bench_function(BenchmarkId::new(format!("{threads}-thread"), n), |bench| {
            bench.iter(|| {
                pool.install(|| {
                    a.par_chunks_mut(1 << 16).enumerate().for_each(|(k, chunk)| {
                        let off = k << 16;
                        for (i, x) in chunk.iter_mut().enumerate() {
                            *x = b[off + i] + 3.0 * cc[off + i];
                        }
                    })
                })
            })
        });
    }
    group.finish();
}

/// One step of the default case (9232 particles, 42 422 points) from the
/// state at t = 1.2e-7 s (11 t_c: nearly every particle enriched, the
/// cracks opening), as the run loop takes it between history rows; the
/// case's first (rise-rule) step throughout.
fn fracture_step(c: &mut Criterion) {
    let mut group = group(c, "fracture_step");
    let case = Case::default_case(&[]).unwrap_or_else(|e| panic!("{e}"));
    let model = build(&case).unwrap_or_else(|e| panic!("{e}"));
    let dt = cpm::run::plan(&case, &model, 1).dt;
    bench_steps(&mut group, &model, dt, 1.2e-7);
    group.finish();
}

criterion_group!(benches, step, step_3d, fracture_step, triad);
criterion_main!(benches);
