//! One explicit step, in three gather passes (each writes only its own entries):
//!
//! 1. kick + drift (per particle): `v += dt/2 a`, `u += dt v`, then prescribed velocities;
//! 2. strain and stress (per quadrature point): `F = I + sum_I u_I (x) grad N_I`,
//!    `E = (F^T F - I)/2`, `S = (1 - D) C : E`, `P = F S`;
//! 3. internal force + kick (per particle): `f_I = -sum_q P_q V_q grad N_I(X_q)`,
//!    `v += dt/2 f/m`, then loads and prescribed velocities.
//!
//! Results are bitwise identical for any thread count: no pass scatters,
//! and every reduction runs over fixed chunks combined in order.

use super::state::{Energy, State};
use super::{deterministic_sum, deterministic_vector_sum};
use crate::model::Model;
use nalgebra::{SMatrix, SVector};
use rayon::prelude::*;

/// Particles or points per parallel task: large enough to amortise scheduling.
const MIN_LEN: usize = 512;

/// Scratch arrays of the step, derived from the State (never checkpointed).
#[derive(Debug, Clone)]
pub struct Workspace<const D: usize> {
    /// First Piola-Kirchhoff stress at each quadrature point (Pa).
    pub pk1: Vec<SMatrix<f64, D, D>>,
}

/// How stress is computed from the displacement gradient.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kinematics {
    /// Total Lagrangian: Green-Lagrange strain, `P = F S`.
    Finite,
    /// Small strain, `sigma = C : sym(grad u)` (the stiffness operator).
    Linear,
}

/// Displacement gradient `H = sum_I u_I (x) grad N_I` at point `q`.
#[inline]
pub fn displacement_gradient<const D: usize>(model: &Model<D>, u: &[SVector<f64, D>], q: usize) -> SMatrix<f64, D, D> {
    let rows = &model.quadrature.rows;
    let mut h = SMatrix::<f64, D, D>::zeros();
    for e in rows.range(q) {
        let ui = &u[rows.index[e] as usize];
        let g = &rows.grad[e];
        for b in 0..D {
            for a in 0..D {
                h[(a, b)] += ui[a] * g[b];
            }
        }
    }
    h
}

/// Green-Lagrange strain from the displacement gradient.
#[inline]
pub fn green_lagrange<const D: usize>(h: &SMatrix<f64, D, D>) -> SMatrix<f64, D, D> {
    (h + h.transpose() + h.transpose() * h) * 0.5
}

/// Pass 2: stress at every quadrature point.
pub fn stress_pass<const D: usize>(
    model: &Model<D>,
    u: &[SVector<f64, D>],
    damage: &[f64],
    pk1: &mut [SMatrix<f64, D, D>],
    kin: Kinematics,
) {
    let mat = model.material;
    pk1.par_iter_mut().with_min_len(MIN_LEN).enumerate().for_each(|(q, p)| {
        let h = displacement_gradient(model, u, q);
        let keep = 1.0 - damage[q];
        *p = match kin {
            Kinematics::Finite => {
                let s = mat.stress(&green_lagrange(&h)) * keep;
                (SMatrix::<f64, D, D>::identity() + h) * s
            }
            Kinematics::Linear => mat.stress(&((h + h.transpose()) * 0.5)) * keep,
        };
    });
}

/// Internal force of particle `i`, `sum_q P_q V_q grad N_I(X_q)`.
#[inline]
pub fn internal_force<const D: usize>(model: &Model<D>, pk1: &[SMatrix<f64, D, D>], i: usize) -> SVector<f64, D> {
    let t = &model.quadrature.by_particle;
    let mut f = SVector::<f64, D>::zeros();
    for e in t.range(i) {
        f += pk1[t.index[e] as usize] * t.grad[e];
    }
    f
}

/// Advances a State by explicit central differences with a fixed step.
#[derive(Debug, Clone)]
pub struct Stepper<'m, const D: usize> {
    model: &'m Model<D>,
    /// Time step (s).
    pub dt: f64,
    work: Workspace<D>,
}

impl<'m, const D: usize> Stepper<'m, D> {
    /// A stepper for `model` with step `dt`.
    pub fn new(model: &'m Model<D>, dt: f64) -> Self {
        Stepper {
            model,
            dt,
            work: Workspace {
                pk1: vec![SMatrix::zeros(); model.quadrature.len()],
            },
        }
    }

    /// The model.
    pub fn model(&self) -> &'m Model<D> {
        self.model
    }

    fn prescribed_velocity(&self, k: usize, t: f64) -> f64 {
        let p = &self.model.prescribed[k];
        p.velocity * self.model.time_functions[p.time_function].at(t)
    }

    /// Completes a fresh [`State::initial`]: applies prescribed velocities at
    /// t = 0, computes the forces at t = 0 and records the initial energy.
    pub fn initialize(&mut self, s: &mut State<D>) {
        for k in 0..self.model.prescribed.len() {
            let p = self.model.prescribed[k];
            s.v[p.particle as usize][p.component as usize] = self.prescribed_velocity(k, s.time);
        }
        self.compute_forces(s);
        let e = self.energy(s);
        s.initial_energy = e.kinetic + e.strain;
    }

    /// `force = f_ext(t) - f_int(u)` without touching velocities.
    fn compute_forces(&mut self, s: &mut State<D>) {
        let model = self.model;
        stress_pass(model, &s.u, &s.damage, &mut self.work.pk1, Kinematics::Finite);
        let pk1 = &self.work.pk1;
        s.force
            .par_iter_mut()
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, f)| *f = -internal_force(model, pk1, i));
        for l in &model.loads {
            s.force[l.particle as usize] += l.force * model.time_functions[l.time_function].at(s.time);
        }
    }

    /// One step of `dt`.
    pub fn step(&mut self, s: &mut State<D>) {
        let model = self.model;
        let mass = &model.particles.mass;
        let tfs = &model.time_functions;
        let (dt, half) = (self.dt, 0.5 * self.dt);
        let (t0, th) = (s.time, s.time + half);
        let t1 = (s.step + 1) as f64 * dt;

        // Pass 1: kick + drift.
        s.v.par_iter_mut()
            .zip(s.u.par_iter_mut())
            .zip(s.force.par_iter())
            .zip(mass.par_iter())
            .with_min_len(MIN_LEN)
            .for_each(|(((v, u), f), &m)| {
                *v += f * (half / m);
                *u += *v * dt;
            });
        // Prescribed velocities at t + dt/2; the reaction of the first half
        // kick enters the external work (trapezoidal rule on dt v_half . g).
        let mut work = 0.0;
        for k in 0..model.prescribed.len() {
            let p = model.prescribed[k];
            let (i, c) = (p.particle as usize, p.component as usize);
            let vbc = self.prescribed_velocity(k, th);
            let v_free = s.v[i][c];
            let v_n = v_free - half * s.force[i][c] / mass[i];
            let reaction = mass[i] * (vbc - v_n) / half - s.force[i][c];
            s.u[i][c] += dt * (vbc - v_free);
            s.v[i][c] = vbc;
            work += half * vbc * reaction;
        }
        for l in &model.loads {
            let factor = 0.5 * (tfs[l.time_function].at(t0) + tfs[l.time_function].at(t1));
            work += dt * factor * l.force.dot(&s.v[l.particle as usize]);
        }

        // Pass 2: stress.
        stress_pass(model, &s.u, &s.damage, &mut self.work.pk1, Kinematics::Finite);

        // Pass 3: internal force + second half kick.
        let pk1 = &self.work.pk1;
        s.force
            .par_iter_mut()
            .zip(s.v.par_iter_mut())
            .zip(mass.par_iter())
            .with_min_len(MIN_LEN)
            .enumerate()
            .for_each(|(i, ((f, v), &m))| {
                *f = -internal_force(model, pk1, i);
                *v += *f * (half / m);
            });
        for l in &model.loads {
            let i = l.particle as usize;
            let f = l.force * tfs[l.time_function].at(t1);
            s.force[i] += f;
            s.v[i] += f * (half / mass[i]);
        }
        for k in 0..model.prescribed.len() {
            let p = model.prescribed[k];
            let (i, c) = (p.particle as usize, p.component as usize);
            let v_half = self.prescribed_velocity(k, th);
            let vbc = self.prescribed_velocity(k, t1);
            let reaction = mass[i] * (vbc - v_half) / half - s.force[i][c];
            s.v[i][c] = vbc;
            work += half * v_half * reaction;
        }
        s.external_work += work;
        s.time = t1;
        s.step += 1;
    }

    /// Energies of the state (an extra pass over the quadrature points).
    pub fn energy(&self, s: &State<D>) -> Energy {
        let model = self.model;
        let mass = &model.particles.mass;
        let kinetic = deterministic_sum(mass.len(), |i| 0.5 * mass[i] * s.v[i].norm_squared());
        let q = &model.quadrature;
        let strain = deterministic_sum(q.len(), |k| {
            let e = green_lagrange(&displacement_gradient(model, &s.u, k));
            q.weight[k] * (1.0 - s.damage[k]) * model.material.energy_density(&e)
        });
        let total = kinetic + strain + s.dissipated;
        let scale = [kinetic, strain, s.initial_energy, s.external_work.abs(), s.dissipated]
            .into_iter()
            .fold(0.0, f64::max);
        let imbalance = (total - s.initial_energy - s.external_work).abs();
        Energy {
            kinetic,
            strain,
            external_work: s.external_work,
            dissipated: s.dissipated,
            total,
            balance_error: if scale > 0.0 { imbalance / scale } else { 0.0 },
        }
    }

    /// Linear momentum `sum_I m_I v_I` (kg m/s per m in 2D).
    pub fn momentum(&self, s: &State<D>) -> SVector<f64, D> {
        let mass = &self.model.particles.mass;
        deterministic_vector_sum(mass.len(), |i| s.v[i] * mass[i])
    }
}
