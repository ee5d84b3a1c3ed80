//! Fields at particles for snapshots: quadrature-point quantities carried
//! to particles by the kernel-weighted average of MODEL.md eq. 14.

use super::vtk::Array;
use crate::model::Model;
use crate::solver::step::{displacement_gradient, green_lagrange};
use crate::solver::State;
use nalgebra::{Matrix2, Vector2};
use rayon::prelude::*;

/// Cauchy stress, Green-Lagrange strain and strain energy density at each
/// quadrature point of a 2D model.
fn point_quantities(model: &Model<2>, s: &State<2>) -> Vec<(Matrix2<f64>, Matrix2<f64>, f64)> {
    let mat = model.material;
    (0..model.quadrature.len())
        .into_par_iter()
        .map(|q| {
            let h = displacement_gradient(model, &s.u, q);
            let e = green_lagrange(&h);
            let keep = 1.0 - s.damage[q];
            let pk2 = mat.stress(&e) * keep;
            let f = Matrix2::identity() + h;
            let j = f.determinant();
            let cauchy = f * pk2 * f.transpose() / j;
            (cauchy, e, keep * mat.energy_density(&e))
        })
        .collect()
}

fn tensor9(m: &Matrix2<f64>) -> [f64; 9] {
    [m[(0, 0)], m[(0, 1)], 0.0, m[(1, 0)], m[(1, 1)], 0.0, 0.0, 0.0, 0.0]
}

fn vec3(v: &Vector2<f64>) -> [f64; 3] {
    [v.x, v.y, 0.0]
}

/// The requested snapshot arrays (names from [`crate::case::FIELDS`]).
pub fn particle_arrays<'a>(model: &Model<2>, s: &State<2>, fields: &'a [String]) -> Vec<Array<'a>> {
    let want = |n: &str| fields.iter().any(|f| f == n);
    let needs_points = ["stress", "strain", "strain_energy_density"].iter().any(|n| want(n));
    let averaged: Vec<(Matrix2<f64>, Matrix2<f64>, f64)> = if needs_points {
        let pq = point_quantities(model, s);
        let t = &model.quadrature.by_particle;
        let w = &model.quadrature.kernel_by_particle;
        (0..model.particles.len())
            .into_par_iter()
            .map(|i| {
                let (mut sig, mut eps, mut en, mut wsum) = (Matrix2::zeros(), Matrix2::zeros(), 0.0, 0.0);
                for e in t.range(i) {
                    let (a, b, c) = &pq[t.index[e] as usize];
                    sig += a * w[e];
                    eps += b * w[e];
                    en += c * w[e];
                    wsum += w[e];
                }
                (sig / wsum, eps / wsum, en / wsum)
            })
            .collect()
    } else {
        Vec::new()
    };
    let mut out = Vec::new();
    for name in fields {
        let values: Vec<f64> = match name.as_str() {
            "displacement" => s.u.iter().flat_map(vec3).collect(),
            "velocity" => s.v.iter().flat_map(vec3).collect(),
            "stress" => averaged.iter().flat_map(|x| tensor9(&x.0)).collect(),
            "strain" => averaged.iter().flat_map(|x| tensor9(&x.1)).collect(),
            "strain_energy_density" => averaged.iter().map(|x| x.2).collect(),
            "volume" => model.particles.volume.clone(),
            "mass" => model.particles.mass.clone(),
            _ => continue,
        };
        let components = values.len() / model.particles.len().max(1);
        out.push(Array {
            name: name.as_str(),
            components,
            values,
        });
    }
    out
}
