//! Fields at particles for snapshots: quadrature-point quantities carried
//! to particles by the kernel-weighted average of MODEL.md eq. 14.

use super::vtk::Array;
use crate::dim::{Dim, Dimension};
use crate::solver::step::{determinant, green_lagrange};
use crate::solver::{State, Stepper};
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Cauchy stress, Green-Lagrange strain and strain energy density at a point.
type PointQuantity<const D: usize> = (SMatrix<f64, D, D>, SMatrix<f64, D, D>, f64);

/// Cauchy stress, Green-Lagrange strain and strain energy density at each
/// quadrature point, from the stepper's gradient (enriched part included).
fn point_quantities<const D: usize>(stepper: &Stepper<'_, D>, s: &State<D>) -> Vec<PointQuantity<D>>
where
    Dim: Dimension<D>,
{
    let model = stepper.model();
    let mat = model.material;
    (0..model.quadrature.len())
        .into_par_iter()
        .map(|q| {
            let h = stepper.gradient(s, q);
            let e = green_lagrange(&h);
            let keep = (1.0 - s.damage[q]) * model.stiffness_at(q);
            let pk2 = mat.stress(&e) * keep;
            let f = SMatrix::<f64, D, D>::identity() + h;
            // In 2D the closed form `ad - cb` (the snapshots' bits since they
            // were written); in 3D by elimination.
            let j = if D == 2 {
                f[(0, 0)] * f[(1, 1)] - f[(1, 0)] * f[(0, 1)]
            } else {
                determinant(&f)
            };
            let cauchy = f * pk2 * f.transpose() / j;
            (cauchy, e, keep * mat.energy_density(&e))
        })
        .collect()
}

/// A tensor as the 9 components (row by row) of a 3x3 one, zero-padded in 2D.
fn tensor9<const D: usize>(m: &SMatrix<f64, D, D>) -> [f64; 9] {
    std::array::from_fn(|k| {
        let (r, c) = (k / 3, k % 3);
        if r < D && c < D {
            m[(r, c)]
        } else {
            0.0
        }
    })
}

/// A vector as 3 components, zero-padded in 2D.
pub fn vec3<const D: usize>(v: &SVector<f64, D>) -> [f64; 3] {
    std::array::from_fn(|k| if k < D { v[k] } else { 0.0 })
}

/// The requested snapshot arrays (names from [`crate::case::FIELDS`]) of
/// the state `s` that `stepper` advances; fracture fields only with a
/// fracture model (`fragment` ids given).
pub fn particle_arrays<'a, const D: usize>(
    stepper: &Stepper<'_, D>,
    s: &State<D>,
    fields: &'a [String],
    fragment: Option<&[usize]>,
) -> Vec<Array<'a>>
where
    Dim: Dimension<D>,
{
    let model = stepper.model();
    let want = |n: &str| fields.iter().any(|f| f == n);
    let needs_points = ["stress", "strain", "strain_energy_density"].iter().any(|n| want(n));
    let averaged: Vec<PointQuantity<D>> = if needs_points {
        let pq = point_quantities(stepper, s);
        let t = &model.quadrature.by_particle;
        let w = &model.quadrature.kernel_by_particle;
        (0..model.particles.len())
            .into_par_iter()
            .map(|i| {
                let (mut sig, mut eps, mut en, mut wsum) = (SMatrix::zeros(), SMatrix::zeros(), 0.0, 0.0);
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
    let fracture = model.fracture.is_some();
    let cracks = &s.cracks;
    // The particle's own crack if it has one, else its first enrichment.
    let crack_of = |i: usize| {
        let c = if cracks.own[i] != crate::crack::NONE {
            cracks.own[i]
        } else {
            cracks.of_particle[i]
        };
        (c != crate::crack::NONE).then(|| &cracks.list[c as usize])
    };
    for name in fields {
        let values: Vec<f64> = match name.as_str() {
            "damage" if fracture => {
                let t = &model.quadrature.by_particle;
                let w = &model.quadrature.kernel_by_particle;
                (0..model.particles.len())
                    .map(|i| {
                        let (mut d, mut ws) = (0.0, 0.0);
                        for k in t.range(i) {
                            d += s.damage[t.index[k] as usize] * w[k];
                            ws += w[k];
                        }
                        d / ws
                    })
                    .collect()
            }
            "crack" if fracture => {
                // cracked (1 own crack, 0.5 cut by a neighbour's, 0 none), kind, normal
                let mut kind = Vec::new();
                let mut normal = Vec::new();
                let flag: Vec<f64> = (0..model.particles.len())
                    .map(|i| {
                        let c = crack_of(i);
                        kind.push(match c.map(|c| c.kind) {
                            None => 0.0,
                            Some(crate::crack::CrackKind::Nucleation) => 1.0,
                            Some(crate::crack::CrackKind::Propagation) => 2.0,
                            Some(crate::crack::CrackKind::Notch) => 3.0,
                            Some(crate::crack::CrackKind::Cut) => 4.0,
                        });
                        let n = c.map_or(SVector::zeros(), |c| c.normal);
                        normal.extend(vec3(&n));
                        match c {
                            None => 0.0,
                            Some(c) if c.is_primary() => 1.0,
                            Some(_) => 0.5,
                        }
                    })
                    .collect();
                out.push(Array {
                    name: "crack_kind",
                    components: 1,
                    values: kind,
                });
                out.push(Array {
                    name: "crack_normal",
                    components: 3,
                    values: normal,
                });
                out.push(Array {
                    name: "cracked",
                    components: 1,
                    values: flag,
                });
                continue;
            }
            "obscured" => match model.fracture.as_ref().and_then(|f| f.obscuration) {
                // 1 inside an obscuration zone (no nucleation possible), else 0.
                Some(z) => z
                    .covered(&cracks.zone_centres(), &model.particles.position, s.time)
                    .into_iter()
                    .map(|b| if b { 1.0 } else { 0.0 })
                    .collect(),
                None => continue,
            },
            "properties" => {
                // The sampled material properties (MODEL.md 6).
                out.push(Array {
                    name: "youngs_modulus",
                    components: 1,
                    values: model.youngs_modulus.clone(),
                });
                if let Some(f) = &model.fracture {
                    out.push(Array {
                        name: "strength",
                        components: 1,
                        values: f.strength.clone(),
                    });
                    out.push(Array {
                        name: "fracture_energy",
                        components: 1,
                        values: f.fracture_energy.clone(),
                    });
                    if !f.eps0.is_empty() {
                        out.push(Array {
                            name: "eps0",
                            components: 1,
                            values: f.eps0.clone(),
                        });
                    }
                }
                continue;
            }
            "fragment" => match fragment {
                Some(ids) => ids.iter().map(|&k| k as f64).collect(),
                None => continue,
            },
            "displacement" => s
                .cracks
                .displayed(&s.u, &model.particles.position)
                .iter()
                .flat_map(vec3)
                .collect(),
            "velocity" => s
                .cracks
                .displayed_velocity(&s.v, &model.particles.position)
                .iter()
                .flat_map(vec3)
                .collect(),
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

/// The values `final_state.png` colours the particles by, with their name
/// and unit; `None` for [`crate::case::PictureField::Fragment`] (coloured
/// by fragment id).
pub fn picture_values(
    stepper: &Stepper<'_, 2>,
    s: &State<2>,
    field: crate::case::PictureField,
) -> Option<(Vec<f64>, &'static str)> {
    use crate::case::PictureField;
    let model = stepper.model();
    let x = &model.particles.position;
    match field {
        PictureField::Fragment => None,
        PictureField::Displacement => Some((
            s.cracks.displayed(&s.u, x).iter().map(|u| u.norm()).collect(),
            "displacement (m)",
        )),
        PictureField::Velocity => Some((
            s.cracks.displayed_velocity(&s.v, x).iter().map(|v| v.norm()).collect(),
            "speed (m/s)",
        )),
        PictureField::Damage | PictureField::Stress => {
            let name = if field == PictureField::Damage {
                "damage"
            } else {
                "stress"
            };
            let fields = [name.to_string()];
            let arrays = particle_arrays(stepper, s, &fields, None);
            let a = arrays.into_iter().find(|a| a.name == name)?;
            if field == PictureField::Damage {
                Some((a.values, "damage"))
            } else {
                // The largest principal value of each 3x3 (plane) tensor.
                let v = a
                    .values
                    .chunks(9)
                    .map(|t| {
                        let (xx, xy, yy) = (t[0], t[1], t[4]);
                        0.5 * (xx + yy) + (0.25 * (xx - yy).powi(2) + xy * xy).sqrt()
                    })
                    .collect();
                Some((v, "largest principal stress (Pa)"))
            }
        }
    }
}

/// The values the 3D picture colours the particles by, with their name and
/// unit (the case reader refuses the fracture fields without fracture, so
/// `Fragment` and `Damage` cannot reach here; they get the displacement).
pub fn picture_values_3d(
    stepper: &Stepper<'_, 3>,
    s: &State<3>,
    field: crate::case::PictureField,
) -> (Vec<f64>, &'static str) {
    use crate::case::PictureField;
    match field {
        PictureField::Velocity => (s.v.iter().map(|v| v.norm()).collect(), "speed (m/s)"),
        PictureField::Stress => {
            let fields = ["stress".to_string()];
            let arrays = particle_arrays(stepper, s, &fields, None);
            let v = arrays
                .into_iter()
                .find(|a| a.name == "stress")
                .map(|a| {
                    a.values
                        .chunks(9)
                        .map(|t| crate::material::symmetric_eigenvalues(&nalgebra::Matrix3::from_row_slice(t)).max())
                        .collect()
                })
                .unwrap_or_default();
            (v, "largest principal stress (Pa)")
        }
        PictureField::Displacement | PictureField::Fragment | PictureField::Damage => {
            (s.u.iter().map(|u| u.norm()).collect(), "displacement (m)")
        }
    }
}
