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
use crate::dim::{Dim, Dimension};
use crate::mls::{self, MlsRow};
use crate::model::Model;
use nalgebra::SVector;
use rayon::prelude::*;

/// Derived enrichment rows.
#[derive(Debug, Clone, Default)]
pub struct Enrichment<const D: usize> {
    /// Number of cracks these rows were built for.
    pub cracks: usize,
    /// Point-major rows of the earlier cracks.
    pub point: PointRows<D>,
    /// Point-major rows of the later cracks: a point's entries are those
    /// of `point` then those of `recent` (cracks ascending). New cracks
    /// are merged into `recent` alone until it holds an eighth of
    /// `point`'s entries, then both into `point`: an insertion copies a
    /// small part of the rows, not all of them.
    pub recent: PointRows<D>,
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
    /// The jump rows by crack (`len = cracks + 1` offsets): for each
    /// enrichment, its cohesive points and coefficients in point order, so
    /// that the cohesive forces are gathered per crack in parallel, in the
    /// order a scatter over the points would add them.
    pub jump_by_crack_offsets: Vec<u32>,
    /// Cohesive point of each crack-major jump entry.
    pub jump_by_crack_point: Vec<u32>,
    /// Of each crack-major jump entry, its cohesive point's weight times
    /// its jump coefficient: the factor of the point's traction in the
    /// crack's cohesive force.
    pub jump_by_crack_coef: Vec<f64>,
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

/// Equal rows: the point-major entries of each point the same, however
/// they are split between `point` and `recent`, and all else the same.
impl<const D: usize> PartialEq for Enrichment<D> {
    fn eq(&self, o: &Self) -> bool {
        let points = self.point.offsets.len().max(self.recent.offsets.len());
        let point_major = points == o.point.offsets.len().max(o.recent.offsets.len())
            && (0..points.saturating_sub(1)).all(|q| self.point_entries(q).eq(o.point_entries(q)));
        point_major
            && self.cracks == o.cracks
            && self.crack_offsets == o.crack_offsets
            && self.crack_point == o.crack_point
            && self.crack_grad == o.crack_grad
            && self.jump_offsets == o.jump_offsets
            && self.jump_crack == o.jump_crack
            && self.jump_coef == o.jump_coef
            && self.jump_by_crack_offsets == o.jump_by_crack_offsets
            && self.jump_by_crack_point == o.jump_by_crack_point
            && self.jump_by_crack_coef == o.jump_by_crack_coef
            && self.momentum_mass == o.momentum_mass
            && self.mls_offsets == o.mls_offsets
            && self.mls_particle == o.mls_particle
            && self.mls_value == o.mls_value
    }
}

/// Enrichment entries grouped by quadrature point, cracks ascending within
/// a point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointRows<const D: usize> {
    /// Offsets (`len = points + 1`), empty when there are no entries.
    pub offsets: Vec<u32>,
    /// Crack of each entry.
    pub crack: Vec<u32>,
    /// `psi grad N` of each entry.
    pub grad: Vec<SVector<f64, D>>,
}

impl<const D: usize> PointRows<D> {
    /// Entries of point `q`.
    #[inline]
    pub fn range(&self, q: usize) -> std::ops::Range<usize> {
        if self.offsets.is_empty() {
            0..0
        } else {
            self.offsets[q] as usize..self.offsets[q + 1] as usize
        }
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.crack.len()
    }

    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.crack.is_empty()
    }

    /// Bytes the rows hold.
    pub fn bytes(&self) -> usize {
        std::mem::size_of_val(self.offsets.as_slice())
            + std::mem::size_of_val(self.crack.as_slice())
            + std::mem::size_of_val(self.grad.as_slice())
    }

    /// The rows of the crack-major entries of `cracks` (each point's
    /// entries in crack order: a counting sort), over `nq` points.
    fn of_cracks(
        e_offsets: &[u32],
        e_point: &[u32],
        e_grad: &[SVector<f64, D>],
        cracks: std::ops::Range<usize>,
        q: &crate::quadrature::Quadrature<D>,
    ) -> Self {
        let nq = q.len();
        let (first, last) = (e_offsets[cracks.start] as usize, e_offsets[cracks.end] as usize);
        let offsets = offsets_by_key(&e_point[first..last], nq);
        let added = last - first;
        let (mut crack, mut grad) = (vec![0u32; added], vec![SVector::<f64, D>::zeros(); added]);
        let mut fill = offsets.clone();
        for c in cracks {
            for k in e_offsets[c] as usize..e_offsets[c + 1] as usize {
                let qi = e_point[k] as usize;
                let at = fill[qi] as usize;
                crack[at] = c as u32;
                grad[at] = e_grad[k] / q.weight[qi];
                fill[qi] += 1;
            }
        }
        PointRows { offsets, crack, grad }
    }

    /// Each point's entries of `a` then those of `b`, over `nq` points.
    /// Points are filled in parallel blocks, each writing its own part of
    /// the rows.
    fn merged(a: &Self, b: &Self, nq: usize) -> Self {
        let offsets: Vec<u32> = (0..=nq)
            .map(|i| a.offsets.get(i).copied().unwrap_or(0) + b.offsets.get(i).copied().unwrap_or(0))
            .collect();
        let total = offsets[nq] as usize;
        let mut crack_out = vec![0u32; total];
        let mut grad_out = vec![SVector::<f64, D>::zeros(); total];
        // Disjoint output blocks of BLOCK points each.
        const BLOCK: usize = 1024;
        let mut blocks = Vec::with_capacity(nq.div_ceil(BLOCK));
        let (mut rest_c, mut rest_g) = (crack_out.as_mut_slice(), grad_out.as_mut_slice());
        for start in (0..nq).step_by(BLOCK) {
            let end = (start + BLOCK).min(nq);
            let len = (offsets[end] - offsets[start]) as usize;
            let (hc, tc) = std::mem::take(&mut rest_c).split_at_mut(len);
            let (hg, tg) = std::mem::take(&mut rest_g).split_at_mut(len);
            blocks.push((start..end, hc, hg));
            rest_c = tc;
            rest_g = tg;
        }
        blocks.into_par_iter().for_each(|(points, out_c, out_g)| {
            let mut at = 0;
            for p in points {
                for rows in [a, b] {
                    let r = rows.range(p);
                    let len = r.len();
                    out_c[at..at + len].copy_from_slice(&rows.crack[r.clone()]);
                    out_g[at..at + len].copy_from_slice(&rows.grad[r]);
                    at += len;
                }
            }
        });
        PointRows {
            offsets,
            crack: crack_out,
            grad: grad_out,
        }
    }
}

/// Offsets (`len = n + 1`) of the entries grouped by key (each below `n`):
/// the first half of a counting sort.
fn offsets_by_key(keys: &[u32], n: usize) -> Vec<u32> {
    let mut offsets = vec![0u32; n + 1];
    for &k in keys {
        offsets[k as usize + 1] += 1;
    }
    for i in 0..n {
        offsets[i + 1] += offsets[i];
    }
    offsets
}

impl<const D: usize> Enrichment<D> {
    /// Builds the rows for the current cracks.
    pub fn build(model: &Model<D>, cracks: &Cracks<D>) -> Self
    where
        Dim: Dimension<D>,
    {
        let mut e = Enrichment::default();
        e.update(model, cracks);
        e
    }

    /// Brings the rows up to the current cracks, assuming cracks and
    /// cohesive points were only appended since the last update (as
    /// [`super::insert`] does; a shorter list rebuilds from scratch). The
    /// rows of the earlier cracks and the shape-function rows of the
    /// earlier cohesive points are kept, and so are the jump coefficients
    /// of the points that no new enrichment reaches; the point-major rows
    /// are merged anew. The result is bitwise that of [`Enrichment::build`].
    pub fn update(&mut self, model: &Model<D>, cracks: &Cracks<D>)
    where
        Dim: Dimension<D>,
    {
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
        let old = self.cracks;
        self.cracks = nc;
        self.merge_point_major(q, old);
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
        // Jump coefficients (in parallel, joined in point order). A point's
        // row depends only on the enrichments of the particles of its
        // shape-function row, and those only were appended: rows that reach
        // no particle enriched since the last update are kept as they were.
        let mut fresh = vec![false; model.particles.len()];
        for c in &cracks.list[old..] {
            fresh[c.particle as usize] = true;
        }
        let kept = self.jump_offsets.len().saturating_sub(1);
        let eps = 1e-6 * model.spacing;
        let tol = 0.5 * model.spacing;
        let (offsets, ids) = cracks.by_particle();
        let (mls_offsets, mls_particle, mls_value) = (&self.mls_offsets, &self.mls_particle, &self.mls_value);
        let rows: Vec<Option<Vec<(u32, f64)>>> = cracks
            .points
            .par_iter()
            .with_min_len(256)
            .enumerate()
            .map(|(p, pt)| {
                let reach = mls_offsets[p] as usize..mls_offsets[p + 1] as usize;
                if p < kept && !mls_particle[reach.clone()].iter().any(|&j| fresh[j as usize]) {
                    return None;
                }
                let n = cracks.list[pt.crack as usize].normal;
                let (above, below) = (pt.position + n * eps, pt.position - n * eps);
                let mut row = Vec::new();
                for k in reach {
                    let j = mls_particle[k] as usize;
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
                            row.push((c, mls_value[k] * dpsi));
                        }
                    }
                }
                Some(row)
            })
            .collect();
        let (old_offsets, old_crack, old_coef) = (
            std::mem::take(&mut self.jump_offsets),
            std::mem::take(&mut self.jump_crack),
            std::mem::take(&mut self.jump_coef),
        );
        self.jump_offsets.reserve(rows.len() + 1);
        self.jump_offsets.push(0);
        for (p, row) in rows.iter().enumerate() {
            match row {
                Some(row) => {
                    for &(c, coef) in row {
                        self.jump_crack.push(c);
                        self.jump_coef.push(coef);
                    }
                }
                None => {
                    let r = old_offsets[p] as usize..old_offsets[p + 1] as usize;
                    self.jump_crack.extend_from_slice(&old_crack[r.clone()]);
                    self.jump_coef.extend_from_slice(&old_coef[r]);
                }
            }
            self.jump_offsets.push(self.jump_crack.len() as u32);
        }
        // The same entries by crack, in point order (counting sort).
        let by_crack = offsets_by_key(&self.jump_crack, nc);
        let total = self.jump_crack.len();
        self.jump_by_crack_point = vec![0; total];
        self.jump_by_crack_coef = vec![0.0; total];
        let mut fill = by_crack.clone();
        for p in 0..cracks.points.len() {
            for j in self.jump_offsets[p] as usize..self.jump_offsets[p + 1] as usize {
                let c = self.jump_crack[j] as usize;
                let at = fill[c] as usize;
                self.jump_by_crack_point[at] = p as u32;
                self.jump_by_crack_coef[at] = cracks.points[p].weight * self.jump_coef[j];
                fill[c] += 1;
            }
        }
        self.jump_by_crack_offsets = by_crack;
    }

    /// Point-major rows: the entries of the cracks from `old` on, which
    /// only were appended, go into `recent` (after its own), and `recent`
    /// into `point` once it holds an eighth of `point`'s entries. Either
    /// way each point's entries, `point`'s then `recent`'s, are those of a
    /// counting sort of all entries by point, bitwise.
    fn merge_point_major(&mut self, q: &crate::quadrature::Quadrature<D>, old: usize) {
        let nq = q.len();
        let fresh = PointRows::of_cracks(
            &self.crack_offsets,
            &self.crack_point,
            &self.crack_grad,
            old..self.cracks,
            q,
        );
        self.recent = PointRows::merged(&self.recent, &fresh, nq);
        if 8 * self.recent.len() > self.point.len() {
            self.point = PointRows::merged(&self.point, &self.recent, nq);
            self.recent = PointRows::default();
        }
    }

    /// Point-major entries of point `q`: cracks ascending, with `psi grad N`.
    pub fn point_entries(&self, q: usize) -> impl Iterator<Item = (u32, &SVector<f64, D>)> + '_ {
        [&self.point, &self.recent]
            .into_iter()
            .flat_map(move |rows| rows.range(q).map(move |k| (rows.crack[k], &rows.grad[k])))
    }

    /// Bytes the point-major rows hold.
    pub fn point_bytes(&self) -> usize {
        self.point.bytes() + self.recent.bytes()
    }

    /// Bytes the last update wrote to the point-major rows: `recent`, or
    /// all of `point` when `recent` went into it.
    pub fn point_bytes_written(&self) -> usize {
        if self.recent.is_empty() {
            self.point.bytes()
        } else {
            self.recent.bytes()
        }
    }

    /// Enriched part of the displacement gradient at point `q`.
    #[inline]
    pub fn gradient(&self, u: &[SVector<f64, D>], q: usize) -> nalgebra::SMatrix<f64, D, D> {
        let mut h = nalgebra::SMatrix::<f64, D, D>::zeros();
        for rows in [&self.point, &self.recent] {
            for k in rows.range(q) {
                h += u[rows.crack[k] as usize] * rows.grad[k].transpose();
            }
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
