//! BENCHMARKS.md B1: MLS consistency on random clouds. Partition of unity,
//! linear reproduction and gradient consistency hold to 1e-12 relative at
//! random points inside, near an edge and near a corner, for dilations 1.5
//! to 3, on a jittered lattice far from the origin.

mod common;

use cpm::mls::{evaluate, MlsRow};
use cpm::stochastic::uniform;
use nalgebra::Vector2;

const TOL: f64 = 1e-12;

struct Cloud {
    pts: Vec<Vector2<f64>>,
    origin: Vector2<f64>,
    spacing: f64,
    size: f64,
}

/// A 21 x 21 lattice of spacing 0.05 jittered by +-0.3 spacings, placed
/// far from the origin so that an unshifted basis would lose digits.
fn cloud(seed: u64) -> Cloud {
    let spacing = 0.05;
    let n = 21;
    let origin = Vector2::new(120.0, -45.0);
    let mut pts = Vec::new();
    for j in 0..n {
        for i in 0..n {
            let k = (j * n + i) as u64;
            let jx = (uniform(seed, 1, k, 0) - 0.5) * 0.6 * spacing;
            let jy = (uniform(seed, 1, k, 1) - 0.5) * 0.6 * spacing;
            // Keep the hull: no jitter out of the square.
            let x = (i as f64 * spacing + jx).clamp(0.0, (n - 1) as f64 * spacing);
            let y = (j as f64 * spacing + jy).clamp(0.0, (n - 1) as f64 * spacing);
            pts.push(origin + Vector2::new(x, y));
        }
    }
    Cloud {
        pts,
        origin,
        spacing,
        size: (n - 1) as f64 * spacing,
    }
}

/// Worst relative errors of the four identities at `x`.
fn errors(c: &Cloud, x: &Vector2<f64>, dilation: f64) -> [f64; 4] {
    common::mls_errors(&c.pts, c.spacing, dilation, x)
}

fn check(label: &str, points: &[Vector2<f64>], dilations: &[f64]) {
    let mut worst = [0.0f64; 4];
    for seed in 1..=3 {
        let c = cloud(seed);
        for &d in dilations {
            for p in points {
                let x = c.origin + p * c.size;
                let e = errors(&c, &x, d);
                for k in 0..4 {
                    worst[k] = worst[k].max(e[k]);
                }
            }
        }
    }
    println!(
        "B1 {label}: |sum N - 1| = {:.1e}, |sum N (X_I - X)|/h = {:.1e}, |sum grad N| h = {:.1e}, |sum grad N (x) (X_I - X) - I| = {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
    let names = [
        "partition of unity",
        "linear reproduction",
        "sum of gradients",
        "gradient of linear field",
    ];
    for k in 0..4 {
        assert!(worst[k] < TOL, "{label}: {} off by {:e}", names[k], worst[k]);
    }
}

const DILATIONS: [f64; 4] = [1.5, 2.0, 2.5, 3.0];

/// Random points in the unit square (scaled to the cloud) from a stream.
fn random_points(stream: u64, n: u64, lo: [f64; 2], hi: [f64; 2]) -> Vec<Vector2<f64>> {
    (0..n)
        .map(|k| {
            Vector2::new(
                lo[0] + (hi[0] - lo[0]) * uniform(99, stream, k, 0),
                lo[1] + (hi[1] - lo[1]) * uniform(99, stream, k, 1),
            )
        })
        .collect()
}

#[test]
fn mls_is_consistent_inside_the_cloud() {
    check("inside", &random_points(1, 200, [0.2, 0.2], [0.8, 0.8]), &DILATIONS);
}

#[test]
fn mls_is_consistent_near_an_edge() {
    // Within a quarter spacing of the bottom edge.
    check("edge", &random_points(2, 100, [0.2, 0.0], [0.8, 0.0125]), &DILATIONS);
}

#[test]
fn mls_is_consistent_near_a_corner() {
    // Within a quarter spacing of the lower-left corner, corner included.
    let mut pts = random_points(3, 50, [0.0, 0.0], [0.0125, 0.0125]);
    pts.push(Vector2::zeros());
    check("corner", &pts, &DILATIONS);
}

#[test]
fn gradients_match_finite_differences_of_the_values() {
    let c = cloud(5);
    let h = 2.0 * c.spacing;
    let support = vec![h; c.pts.len()];
    let all: Vec<u32> = (0..c.pts.len() as u32).collect();
    let x = c.origin + Vector2::new(0.37, 0.52) * c.size;
    let eps = 1e-5 * c.spacing;
    let value_at = |y: &Vector2<f64>| {
        let mut r = MlsRow::<2>::default();
        evaluate(y, &all, &c.pts, &support, c.spacing, &mut r).unwrap();
        r
    };
    let r0 = value_at(&x);
    let mut worst: f64 = 0.0;
    for k in 0..2 {
        let mut dx = Vector2::zeros();
        dx[k] = eps;
        let (rp, rm) = (value_at(&(x + dx)), value_at(&(x - dx)));
        for (j, &i) in r0.neighbours.iter().enumerate() {
            let find = |r: &MlsRow<2>| r.neighbours.iter().position(|&n| n == i).map_or(0.0, |p| r.values[p]);
            let fd = (find(&rp) - find(&rm)) / (2.0 * eps);
            worst = worst.max((fd - r0.gradients[j][k]).abs() * c.spacing);
        }
    }
    println!("B1 exact gradient vs central difference: {worst:.1e} (relative to 1/spacing)");
    // Central differences at eps = 1e-5 spacing, 120 m from the origin:
    // truncation ~1e-11, round-off in x +- eps ~2e-8.
    assert!(worst < 1e-6, "gradient differs from finite difference by {worst:e}");
}
