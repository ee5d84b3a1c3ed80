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
#[derive(Debug, Clone, Default, PartialEq)]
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
    /// Shape-function rows of the cohesive points (`len = points + 1`
    /// offsets; particles and values), kept across updates.
    pub mls_offsets: Vec<u32>,
    /// Particle of each cohesive-point row entry.
    pub mls_particle: Vec<u32>,
    /// `N_J(x)` of each cohesive-point row entry.
    pub mls_value: Vec<f64>,
}

impl<const D: usize> Enrichment<D> {
    /// Builds the rows for the current cracks.
    pub fn build(model: &Model<D>, cracks: &Cracks<D>) -> Self {
        let mut e = Enrichment::default();
        e.update(model, cracks);
        e
    }

    /// Brings the rows up to the current cracks, assuming cracks and
    /// cohesive points were only appended since the last update (as
    /// [`super::insert`] does; a shorter list rebuilds from scratch). The
    /// rows of the earlier cracks and the shape-function rows of the
    /// earlier cohesive points are kept; the point-major rows and the jump
    /// coefficients (new enrichments reach old points) are redone. The
    /// result is bitwise that of [`Enrichment::build`].
    pub fn update(&mut self, model: &Model<D>, cracks: &Cracks<D>) {
        let nc = cracks.list.len();
        if nc < self.cracks || cracks.points.len() + 1 < self.mls_offsets.len() {
            *self = Enrichment::default();
        }
        if nc == 0 {
            return;
        }
        let q = &model.quadrature;
        let t = &q.by_particle;
        // Crack-major: the particle's particle-major row with signs.
        if self.crack_offsets.is_empty() {
            self.crack_offsets.push(0);
        }
        for c in &cracks.list[self.cracks..] {
            let i = c.particle as usize;
            let mut psi_volume = 0.0;
            for k in t.range(i) {
                let qi = t.index[k];
                let psi = c.psi(&q.position[qi as usize]);
                self.crack_point.push(qi);
                self.crack_grad.push(t.grad[k] * psi);
                let row = q.rows.range(qi as usize);
                if let Some(at) = row.clone().find(|&r| q.rows.index[r] as usize == i) {
                    psi_volume += psi * q.weight[qi as usize] * q.values[at];
                }
            }
            self.crack_offsets.push(self.crack_point.len() as u32);
            // Row-sum masses: m_I = rho V_I, so rho = m_I / V_I.
            self.momentum_mass
                .push(psi_volume * model.particles.mass[i] / model.particles.volume[i]);
        }
        self.cracks = nc;
        // Point-major by counting sort (cracks ascending within a point).
        let mut per_point = vec![0u32; q.len() + 1];
        for &qi in &self.crack_point {
            per_point[qi as usize + 1] += 1;
        }
        for i in 0..q.len() {
            per_point[i + 1] += per_point[i];
        }
        let total = self.crack_point.len();
        self.point_crack = vec![0; total];
        self.point_grad = vec![SVector::zeros(); total];
        let mut fill = per_point.clone();
        for c in 0..nc {
            for k in self.crack_offsets[c] as usize..self.crack_offsets[c + 1] as usize {
                let qi = self.crack_point[k] as usize;
                let at = fill[qi] as usize;
                self.point_crack[at] = c as u32;
                self.point_grad[at] = self.crack_grad[k] / q.weight[qi];
                fill[qi] += 1;
            }
        }
        self.point_offsets = per_point;
        // Shape-function rows of the new cohesive points (the points do not move).
        if self.mls_offsets.is_empty() {
            self.mls_offsets.push(0);
        }
        let mut row = MlsRow::default();
        let mut cand = Vec::new();
        let hmax = model.particles.max_support();
        for p in &cracks.points[self.mls_offsets.len() - 1..] {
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
                self.mls_particle.extend_from_slice(&row.neighbours);
                self.mls_value.extend_from_slice(&row.values);
            }
            self.mls_offsets.push(self.mls_particle.len() as u32);
        }
        // Jump coefficients at every cohesive point.
        self.jump_offsets.clear();
        self.jump_crack.clear();
        self.jump_coef.clear();
        self.jump_offsets.push(0);
        let eps = 1e-6 * model.spacing;
        let tol = 0.5 * model.spacing;
        let (offsets, ids) = cracks.by_particle();
        for (p, pt) in cracks.points.iter().enumerate() {
            let n = cracks.list[pt.crack as usize].normal;
            let (above, below) = (pt.position + n * eps, pt.position - n * eps);
            for k in self.mls_offsets[p] as usize..self.mls_offsets[p + 1] as usize {
                let j = self.mls_particle[k] as usize;
                for &c in &ids[offsets[j] as usize..offsets[j + 1] as usize] {
                    let crack = &cracks.list[c as usize];
                    // An enrichment with a line collinear to the point's
                    // (near-parallel, within half a spacing) is the same
                    // crack line, as `insert` treats it: particles enriched
                    // with it are not enriched again, and the point's piece
                    // may be the only one there, so it jumps across the
                    // point whatever the small offset.
                    let dpsi = if crack.collinear(&pt.position, &n, tol) {
                        2.0 * crack.normal.dot(&n).signum()
                    } else {
                        crack.psi(&above) - crack.psi(&below)
                    };
                    if dpsi != 0.0 {
                        self.jump_crack.push(c);
                        self.jump_coef.push(self.mls_value[k] * dpsi);
                    }
                }
            }
            self.jump_offsets.push(self.jump_crack.len() as u32);
        }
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
