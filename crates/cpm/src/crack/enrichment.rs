//! The enrichment rows: derived from the cracks and the model's stored
//! shape-function rows, rebuilt whenever a crack appears (never saved).
//!
//! - point-major: for each quadrature point, the cracks of its particles
//!   with `psi_c(X_q) grad N_I(X_q)` (strain gather);
//! - crack-major: for each crack, its points with `psi_c(X_q) V_q grad N_I(X_q)`
//!   (enriched force gather);
//! - cohesive rows: for each cohesive point, the jump coefficients
//!   `N_J(x) (psi_J(x + e n) - psi_J(x - e n))` so that `[[u]] = sum c_J u~_J`.

use super::Cracks;
use crate::mls::{self, MlsRow};
use crate::model::Model;
use nalgebra::SVector;

/// Derived enrichment rows.
#[derive(Debug, Clone, Default)]
pub struct Enrichment<const D: usize> {
    /// Number of cracks these rows were built for.
    pub cracks: usize,
    /// Point-major offsets (`len = points + 1`), empty when there are no cracks.
    pub point_offsets: Vec<u32>,
    /// Crack of each point-major entry.
    pub point_crack: Vec<u32>,
    /// `psi grad N` of each point-major entry.
    pub point_grad: Vec<SVector<f64, D>>,
    /// Crack-major offsets (`len = cracks + 1`).
    pub crack_offsets: Vec<u32>,
    /// Point of each crack-major entry.
    pub crack_point: Vec<u32>,
    /// `psi V_q grad N` of each crack-major entry.
    pub crack_grad: Vec<SVector<f64, D>>,
    /// Cohesive-point offsets (`len = cohesive points + 1`).
    pub jump_offsets: Vec<u32>,
    /// Crack of each jump entry.
    pub jump_crack: Vec<u32>,
    /// Jump coefficient of each entry.
    pub jump_coef: Vec<f64>,
    /// Momentum coefficient of each enrichment, `int rho psi N_I dV` over
    /// the quadrature points (kg per m in 2D): the enriched degrees of
    /// freedom's share of the body's momentum is `sum_c m_c v~_c`.
    pub momentum_mass: Vec<f64>,
}

impl<const D: usize> Enrichment<D> {
    /// Builds the rows for the current cracks.
    pub fn build(model: &Model<D>, cracks: &Cracks<D>) -> Self {
        let nc = cracks.list.len();
        let mut e = Enrichment {
            cracks: nc,
            ..Default::default()
        };
        if nc == 0 {
            return e;
        }
        let q = &model.quadrature;
        let t = &q.by_particle;
        // Crack-major: the particle's particle-major row with signs.
        e.crack_offsets.push(0);
        let mut per_point = vec![0u32; q.len() + 1];
        for c in &cracks.list {
            let i = c.particle as usize;
            let mut psi_volume = 0.0;
            for k in t.range(i) {
                let qi = t.index[k];
                let psi = c.psi(&q.position[qi as usize]);
                e.crack_point.push(qi);
                e.crack_grad.push(t.grad[k] * psi);
                per_point[qi as usize + 1] += 1;
                let row = q.rows.range(qi as usize);
                if let Some(at) = row.clone().find(|&r| q.rows.index[r] as usize == i) {
                    psi_volume += psi * q.weight[qi as usize] * q.values[at];
                }
            }
            e.crack_offsets.push(e.crack_point.len() as u32);
            // Row-sum masses: m_I = rho V_I, so rho = m_I / V_I.
            e.momentum_mass
                .push(psi_volume * model.particles.mass[i] / model.particles.volume[i]);
        }
        // Point-major by counting sort (cracks ascending within a point).
        for i in 0..q.len() {
            per_point[i + 1] += per_point[i];
        }
        let total = e.crack_point.len();
        e.point_crack = vec![0; total];
        e.point_grad = vec![SVector::zeros(); total];
        let mut fill = per_point.clone();
        for c in 0..nc {
            for k in e.crack_offsets[c] as usize..e.crack_offsets[c + 1] as usize {
                let qi = e.crack_point[k] as usize;
                let at = fill[qi] as usize;
                e.point_crack[at] = c as u32;
                e.point_grad[at] = e.crack_grad[k] / q.weight[qi];
                fill[qi] += 1;
            }
        }
        e.point_offsets = per_point;
        // Jump coefficients at cohesive points.
        e.jump_offsets.push(0);
        let eps = 1e-6 * model.spacing;
        let mut row = MlsRow::default();
        let mut cand = Vec::new();
        let hmax = model.particles.support.iter().cloned().fold(0.0, f64::max);
        let (offsets, ids) = cracks.by_particle();
        for p in &cracks.points {
            let n = cracks.list[p.crack as usize].normal;
            model.cells.query(&p.position, hmax, &mut cand);
            if mls::evaluate(
                &p.position,
                &cand,
                &model.particles.position,
                &model.particles.support,
                model.spacing,
                &mut row,
            )
            .is_ok()
            {
                for (k, &j) in row.neighbours.iter().enumerate() {
                    for &c in &ids[offsets[j as usize] as usize..offsets[j as usize + 1] as usize] {
                        let crack = &cracks.list[c as usize];
                        let dpsi = crack.psi(&(p.position + n * eps)) - crack.psi(&(p.position - n * eps));
                        if dpsi != 0.0 {
                            e.jump_crack.push(c);
                            e.jump_coef.push(row.values[k] * dpsi);
                        }
                    }
                }
            }
            e.jump_offsets.push(e.jump_crack.len() as u32);
        }
        e
    }

    /// Enriched part of the displacement gradient at point `q`.
    #[inline]
    pub fn gradient(&self, u: &[SVector<f64, D>], q: usize) -> nalgebra::SMatrix<f64, D, D> {
        let mut h = nalgebra::SMatrix::<f64, D, D>::zeros();
        if self.point_offsets.is_empty() {
            return h;
        }
        for k in self.point_offsets[q] as usize..self.point_offsets[q + 1] as usize {
            h += u[self.point_crack[k] as usize] * self.point_grad[k].transpose();
        }
        h
    }

    /// Displacement jump at cohesive point `p`.
    #[inline]
    pub fn jump(&self, u: &[SVector<f64, D>], p: usize) -> SVector<f64, D> {
        let mut j = SVector::<f64, D>::zeros();
        for k in self.jump_offsets[p] as usize..self.jump_offsets[p + 1] as usize {
            j += u[self.jump_crack[k] as usize] * self.jump_coef[k];
        }
        j
    }
}
