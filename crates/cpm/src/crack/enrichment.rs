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
    /// With `b` sparse (an insertion's entries) `a` is copied in runs
    /// between the points `b` holds; else points are filled in parallel
    /// blocks, each writing its own part of the rows.
    fn merged(a: &Self, b: &Self, nq: usize) -> Self {
        let offsets: Vec<u32> = (0..=nq)
            .map(|i| a.offsets.get(i).copied().unwrap_or(0) + b.offsets.get(i).copied().unwrap_or(0))
            .collect();
        if SPARSE_MERGE * b.len() < nq {
            return Self::merged_sparse(a, b, nq, offsets);
        }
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

    /// [`PointRows::merged`] for a sparse `b`, given the merged `offsets`:
    /// the runs of `a`'s entries up to each point of `b`, then that point's
    /// entries of `b`.
    fn merged_sparse(a: &Self, b: &Self, nq: usize, offsets: Vec<u32>) -> Self {
        let total = offsets[nq] as usize;
        let (mut crack, mut grad) = (Vec::with_capacity(total), Vec::with_capacity(total));
        let end_of_a = |p: usize| a.offsets.get(p + 1).copied().unwrap_or(0) as usize;
        let mut from = 0;
        for p in 0..nq {
            let r = b.range(p);
            if r.is_empty() {
                continue;
            }
            let upto = end_of_a(p);
            crack.extend_from_slice(&a.crack[from..upto]);
            grad.extend_from_slice(&a.grad[from..upto]);
            crack.extend_from_slice(&b.crack[r.clone()]);
            grad.extend_from_slice(&b.grad[r]);
            from = upto;
        }
        crack.extend_from_slice(&a.crack[from..]);
        grad.extend_from_slice(&a.grad[from..]);
        PointRows { offsets, crack, grad }
    }
}

/// [`PointRows::merged`] copies in runs when the second rows hold fewer
/// than one entry in this many points.
const SPARSE_MERGE: usize = 8;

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

#[cfg(test)]
mod tests {
    use super::{offsets_by_key, Enrichment, PointRows};
    use crate::crack::{insert, CrackKind, Cracks};
    use crate::mls::{self, MlsRow};
    use crate::model::Model;
    use nalgebra::{Matrix2, Vector2};

    use crate::crack::test_plate::{nearest, origin, plate, DENSITY};

    /// The particle nearest to `(x, y)` among those that can crack.
    fn nearest_free(model: &Model<2>, cracks: &Cracks<2>, x: f64, y: f64) -> usize {
        nearest(model, Vector2::new(x, y), |i| cracks.can_crack(i))
    }

    /// Cracks at the given offsets from the plate's origin (m) with normals
    /// at the given angles (degrees), each through the free particle
    /// nearest its place, inserted one after the other; after each, `each`
    /// sees the cracks so far.
    fn crack_plate(model: &Model<2>, at: &[(f64, f64, f64)], mut each: impl FnMut(&Cracks<2>)) -> Cracks<2> {
        let o = origin(model);
        let mut cracks = Cracks::<2>::new(model.particles.len());
        for (k, &(x, y, deg)) in at.iter().enumerate() {
            let i = nearest_free(model, &cracks, o.x + x, o.y + y);
            let a = deg.to_radians();
            insert(
                model,
                &mut cracks,
                i,
                model.particles.position[i],
                Vector2::new(a.cos(), a.sin()),
                k as f64,
                CrackKind::Nucleation,
                300e6,
                100.0,
                Vector2::zeros(),
            );
            each(&cracks);
        }
        cracks
    }

    /// A vertical crack pieced from three particles up one line, an
    /// inclined one and a horizontal one apart from it.
    const CRACKS: [(f64, f64, f64); 5] = [
        (1.0e-3, 0.5e-3, 0.0),
        (1.0e-3, 0.2e-3, 0.0),
        (1.0e-3, 0.8e-3, 0.0),
        (0.4e-3, 0.5e-3, 30.0),
        (1.6e-3, 0.45e-3, 90.0),
    ];

    /// Sixteen cracks along the plate at scattered heights and angles.
    fn scattered() -> Vec<(f64, f64, f64)> {
        (0..16)
            .map(|k| {
                let k = k as f64;
                (0.15e-3 + 0.11e-3 * k, 0.2e-3 + 0.6e-3 * (0.37 * k).fract(), 17.0 * k)
            })
            .collect()
    }

    /// A fresh MLS row at `x`: the shape-function value of each particle.
    fn shape_values(model: &Model<2>, x: &Vector2<f64>) -> Vec<(usize, f64)> {
        let mut cand = Vec::new();
        model.cells.query(x, model.particles.max_support(), &mut cand);
        let mut row = MlsRow::default();
        mls::evaluate(
            x,
            &cand,
            &model.particles.position,
            &model.particles.support,
            model.spacing,
            &mut row,
        )
        .expect("an MLS row inside the plate");
        row.neighbours
            .iter()
            .zip(&row.values)
            .map(|(&j, &v)| (j as usize, v))
            .collect()
    }

    fn shape_value(model: &Model<2>, x: &Vector2<f64>, particle: usize) -> f64 {
        shape_values(model, x)
            .into_iter()
            .find(|&(j, _)| j == particle)
            .map_or(0.0, |(_, v)| v)
    }

    /// Checks the jump of crack `c`'s translation `a` at every cohesive
    /// point: `N_i(x)` of a fresh MLS row times the sign's jump across the
    /// point's line (2 with the line's orientation for a collinear
    /// enrichment, else the sign's difference just above and below).
    /// Returns the points with a nonzero jump and those whose row holds
    /// the enrichment of another line passing within a spacing (a
    /// crossing or near-parallel line).
    fn jumps_of_one_crack(
        model: &Model<2>,
        cracks: &Cracks<2>,
        e: &Enrichment<2>,
        c: usize,
        a: &Vector2<f64>,
    ) -> (usize, usize) {
        let crack = &cracks.list[c];
        let i = crack.particle as usize;
        let mut u = vec![Vector2::zeros(); cracks.list.len()];
        u[c] = *a;
        let (mut nonzero, mut crossing) = (0, 0);
        let eps = 1e-6 * model.spacing;
        for (p, pt) in cracks.points.iter().enumerate() {
            let n = cracks.list[pt.crack as usize].normal;
            let collinear = crack.collinear(&pt.position, &n, 0.5 * model.spacing);
            let sign_jump = if collinear {
                2.0 * crack.normal.dot(&n).signum()
            } else {
                crack.psi(&(pt.position + n * eps)) - crack.psi(&(pt.position - n * eps))
            };
            let ni = shape_value(model, &pt.position, i);
            let expected = a * (ni * sign_jump);
            let j = e.jump(&u, p);
            assert!(
                (j - expected).norm() < 1e-12 * a.norm(),
                "crack {c}, cohesive point {p}: jump {j} against {expected}"
            );
            let in_row = ni != 0.0;
            nonzero += usize::from(expected.norm() > 1e-3 * a.norm());
            // A line through the row's particles that is not the point's
            // own, within a spacing of the point (a difference of signs
            // taken farther off would see it).
            let near = ((pt.position - crack.point).dot(&crack.normal)).abs() < model.spacing;
            crossing += usize::from(!collinear && in_row && near);
        }
        (nonzero, crossing)
    }

    /// The enriched field of one crack `c`, `N_i(X) psi_c(X) a` for its
    /// particle `i` and a translation `a` of its degrees of freedom, seen
    /// through the rows: its gradient at every quadrature point (`a psi
    /// grad N_i` from the point's own shape-function row, away from the
    /// crack's line), its jump at every cohesive point (`N_i(x)`
    /// times the sign's jump across the point's line), and its momentum
    /// coefficient `int rho psi N_i dV` (a sum over the points with fresh
    /// shape functions).
    #[test]
    fn one_cracks_translation_has_the_gradient_jump_and_momentum_of_its_shape_function() {
        let model = plate();
        let cracks = crack_plate(&model, &CRACKS, |_| {});
        let e = Enrichment::build(&model, &cracks);
        let q = &model.quadrature;
        let a = Vector2::new(2.0e-6, -0.7e-6);
        let off_line = 1e-4 * model.spacing;
        let (mut gradients, mut jumps, mut nonzero) = (0, 0, 0);
        for (c, crack) in cracks.list.iter().enumerate() {
            let i = crack.particle as usize;
            let mut u = vec![Vector2::zeros(); cracks.list.len()];
            u[c] = a;
            let mut momentum = 0.0;
            for qi in 0..q.len() {
                let x = q.position[qi];
                let psi = crack.psi(&x);
                momentum += DENSITY * q.weight[qi] * psi * shape_value(&model, &x, i);
                let h = e.gradient(&u, qi);
                if (x - crack.point).dot(&crack.normal).abs() < off_line {
                    continue;
                }
                // The point's stored gradient of N_i (the mean over its
                // cell: smoothed, so not a difference of point values).
                let grad = q
                    .rows
                    .range(qi)
                    .find(|&r| q.rows.index[r] as usize == i)
                    .map_or(Vector2::zeros(), |r| q.rows.grad[r]);
                let expected: Matrix2<f64> = a * (psi * grad).transpose();
                let scale = a.norm() / model.spacing;
                assert!(
                    (h - expected).norm() < 1e-5 * scale,
                    "crack {c}, point {qi}: gradient {h} against {expected}"
                );
                gradients += 1;
                nonzero += usize::from(expected.norm() > 1e-3 * scale);
            }
            assert!(
                (e.momentum_mass[c] - momentum).abs() < 1e-9 * model.particles.mass[i],
                "crack {c}: momentum coefficient {} against {momentum}",
                e.momentum_mass[c]
            );
            jumps += jumps_of_one_crack(&model, &cracks, &e, c, &a).0;
        }
        assert!(
            nonzero > 100 && jumps > 20,
            "the configuration tests little: {nonzero} nonzero gradients of {gradients}, {jumps} jumps"
        );
    }

    /// Among crossing and near-parallel cracks (the scattered sixteen),
    /// each enrichment's jump at every cohesive point is still `N_i(x)`
    /// times the sign's jump across the point's line, for the collinear
    /// and for the crossing enrichments of a point's row.
    #[test]
    fn jumps_across_crossing_cracks_are_the_signs_jumps() {
        let model = plate();
        let cracks = crack_plate(&model, &scattered(), |_| {});
        let e = Enrichment::build(&model, &cracks);
        let a = Vector2::new(1.0e-6, 0.4e-6);
        let (mut nonzero, mut crossing) = (0, 0);
        for c in 0..cracks.list.len() {
            let (n, x) = jumps_of_one_crack(&model, &cracks, &e, c, &a);
            nonzero += n;
            crossing += x;
        }
        assert!(
            nonzero > 200 && crossing > 0,
            "the configuration tests little: {nonzero} nonzero jumps, {crossing} rows with another line near"
        );
    }

    /// Rows brought up to date one crack at a time equal rows built at
    /// once, with the later cracks' entries both kept apart in `recent` and
    /// merged into `point` along the way; a shorter crack list rebuilds
    /// them; the bytes written are those of the block that changed.
    #[test]
    fn rows_updated_crack_by_crack_equal_rows_built_at_once() {
        let model = plate();
        let at = scattered();
        let mut e = Enrichment::default();
        let (mut kept_apart, mut merged) = (0, 0);
        let mut previous = Vec::new();
        let cracks = crack_plate(&model, &at, |cracks| {
            e.update(&model, cracks);
            let built = Enrichment::build(&model, cracks);
            assert!(e == built, "after {} cracks", cracks.list.len());
            // An update with nothing new keeps the rows as they are, split
            // and all (it does not rebuild them).
            let entries = |e: &Enrichment<2>| {
                (
                    e.point.crack.clone(),
                    e.point.grad.clone(),
                    e.recent.crack.clone(),
                    e.recent.grad.clone(),
                )
            };
            let before = entries(&e);
            e.update(&model, cracks);
            assert!(entries(&e) == before, "a second update changed the rows");
            assert_eq!(e.cracks, cracks.list.len());
            if e.recent.is_empty() {
                merged += 1;
                assert_eq!(e.point_bytes_written(), e.point.bytes());
            } else {
                kept_apart += 1;
                assert!(8 * e.recent.len() <= e.point.len(), "recent holds at most an eighth");
                assert_eq!(e.point_bytes_written(), e.recent.bytes());
            }
            assert_eq!(e.point_bytes(), e.point.bytes() + e.recent.bytes());
            for qi in 0..model.quadrature.len() {
                let ids: Vec<u32> = e.point_entries(qi).map(|(c, _)| c).collect();
                assert!(ids.windows(2).all(|w| w[0] < w[1]), "point {qi}: cracks {ids:?}");
            }
            previous.push(cracks.clone());
        });
        assert!(
            kept_apart > 0 && merged > 1,
            "both ways taken: {kept_apart} apart, {merged} merged"
        );
        assert_eq!(cracks.list.iter().filter(|c| c.is_primary()).count(), 16);
        // Fewer cracks than the rows were built for: rebuilt from scratch.
        let fewer = &previous[5];
        e.update(&model, fewer);
        assert!(e == Enrichment::build(&model, fewer));
        assert_eq!(e.cracks, fewer.list.len());
        // No cracks at all: no rows.
        e.update(&model, &Cracks::new(model.particles.len()));
        assert!(e == Enrichment::default());
    }

    /// Equality holds across the split of the point-major entries between
    /// `point` and `recent`, and fails when any entry differs.
    #[test]
    fn equal_rows_are_equal_however_the_point_major_entries_are_split() {
        let model = plate();
        let mut e = Enrichment::default();
        let mut split = None;
        crack_plate(&model, &scattered(), |cracks| {
            e.update(&model, cracks);
            if !e.recent.is_empty() {
                split = Some(e.clone());
            }
        });
        let split = split.expect("an update that kept the later cracks apart");
        let nq = model.quadrature.len();
        let mut joined = split.clone();
        joined.point = PointRows::merged(&split.point, &split.recent, nq);
        joined.recent = PointRows::default();
        assert!(split == joined);
        assert!(joined == split);
        let mut other = joined.clone();
        let k = other.point.grad.len() - 1;
        other.point.grad[k].x += 1.0;
        assert!(split != other, "a point-major entry differs");
        let mut other = split.clone();
        other.jump_coef[0] *= 2.0;
        assert!(split != other, "a jump coefficient differs");
        let mut other = split.clone();
        other.momentum_mass[0] += 1.0;
        assert!(split != other, "a momentum coefficient differs");
        let mut other = split.clone();
        other.cracks += 1;
        assert!(split != other, "the crack count differs");
    }

    /// The crack-major jump rows hold each cohesive point's entries of
    /// that crack, in point order, with the point's weight times its jump
    /// coefficient; the crack-major force rows hold each crack's points
    /// with `psi V_q grad N`, and the point-major rows the same divided by
    /// the point's weight.
    #[test]
    fn crack_major_rows_are_the_point_major_rows_regrouped() {
        let model = plate();
        let cracks = crack_plate(&model, &CRACKS, |_| {});
        let e = Enrichment::build(&model, &cracks);
        let nc = cracks.list.len();
        assert_eq!(e.jump_by_crack_offsets.len(), nc + 1);
        let mut by_point = Vec::new();
        for p in 0..cracks.points.len() {
            for k in e.jump_offsets[p] as usize..e.jump_offsets[p + 1] as usize {
                by_point.push((e.jump_crack[k], p as u32, cracks.points[p].weight * e.jump_coef[k]));
            }
        }
        let mut by_crack = Vec::new();
        for c in 0..nc {
            for k in e.jump_by_crack_offsets[c] as usize..e.jump_by_crack_offsets[c + 1] as usize {
                by_crack.push((c as u32, e.jump_by_crack_point[k], e.jump_by_crack_coef[k]));
            }
        }
        by_point.sort_by_key(|&(c, p, _)| (c, p));
        assert!(by_point.len() > 50, "{} jump entries", by_point.len());
        assert_eq!(by_crack, by_point);
        let q = &model.quadrature;
        let mut from_cracks = 0;
        for c in 0..nc {
            for k in e.crack_offsets[c] as usize..e.crack_offsets[c + 1] as usize {
                let qi = e.crack_point[k] as usize;
                let (_, g) = e
                    .point_entries(qi)
                    .find(|&(cc, _)| cc as usize == c)
                    .expect("the point-major entry of a crack-major one");
                assert!((g * q.weight[qi] - e.crack_grad[k]).norm() <= 1e-12 * e.crack_grad[k].norm());
                from_cracks += 1;
            }
        }
        let point_major: usize = (0..q.len()).map(|qi| e.point_entries(qi).count()).sum();
        assert_eq!(from_cracks, point_major);
    }

    /// Merging puts each point's entries of the first rows before those of
    /// the second, over more points than one parallel block holds (and
    /// with points that have no entries in either).
    #[test]
    fn merged_rows_hold_each_points_entries_of_both_in_order() {
        let nq = 3000;
        let mut seed = 11u64;
        let mut next = |k: u64| {
            seed = seed.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (seed >> 33) % k
        };
        let mut rows = |tag: f64| {
            let counts: Vec<u32> = (0..nq).map(|_| next(4) as u32).collect();
            let mut offsets = vec![0u32];
            let (mut crack, mut grad) = (Vec::new(), Vec::new());
            for (q, &n) in counts.iter().enumerate() {
                for k in 0..n {
                    crack.push(next(1000) as u32);
                    grad.push(Vector2::new(q as f64, tag + k as f64));
                }
                offsets.push(crack.len() as u32);
            }
            PointRows::<2> { offsets, crack, grad }
        };
        let (a, b) = (rows(0.0), rows(100.0));
        // Each point's entries of `first` then `second`, in `m`.
        let holds_both = |m: &PointRows<2>, first: &PointRows<2>, second: &PointRows<2>| {
            assert_eq!(m.len(), first.len() + second.len());
            for q in 0..nq {
                let expected: Vec<(u32, Vector2<f64>)> = [first, second]
                    .iter()
                    .flat_map(|r| r.range(q).map(move |k| (r.crack[k], r.grad[k])))
                    .collect();
                let got: Vec<(u32, Vector2<f64>)> = m.range(q).map(|k| (m.crack[k], m.grad[k])).collect();
                assert_eq!(got, expected, "point {q}");
            }
        };
        holds_both(&PointRows::merged(&a, &b, nq), &a, &b);
        // With empty rows on either side, the other's entries.
        assert_eq!(PointRows::merged(&PointRows::default(), &b, nq), b);
        assert_eq!(PointRows::merged(&a, &PointRows::default(), nq), a);
        // A sparse second (entries at a few points, the first and the last
        // among them) goes by runs, to the same rows.
        let mut sparse = PointRows::<2> {
            offsets: vec![0u32; nq + 1],
            crack: Vec::new(),
            grad: Vec::new(),
        };
        for q in 0..nq {
            if q == 0 || q == nq - 1 || next(97) == 0 {
                for k in 0..=next(3) {
                    sparse.crack.push(next(1000) as u32);
                    sparse.grad.push(Vector2::new(q as f64, 200.0 + k as f64));
                }
            }
            sparse.offsets[q + 1] = sparse.crack.len() as u32;
        }
        assert!(super::SPARSE_MERGE * sparse.len() < nq && sparse.len() > 2);
        let offsets: Vec<u32> = (0..=nq).map(|i| a.offsets[i] + sparse.offsets[i]).collect();
        let runs = PointRows::merged(&a, &sparse, nq);
        assert_eq!(runs, PointRows::merged_sparse(&a, &sparse, nq, offsets.clone()));
        holds_both(&runs, &a, &sparse);
        assert_eq!(runs.offsets, offsets);
        assert_eq!(
            PointRows::merged_sparse(&PointRows::default(), &sparse, nq, sparse.offsets.clone()),
            sparse
        );
    }

    #[test]
    fn offsets_by_key_and_empty_rows() {
        assert_eq!(offsets_by_key(&[2, 0, 2, 3, 0, 2], 5), vec![0, 2, 2, 5, 6, 6]);
        assert_eq!(offsets_by_key(&[], 2), vec![0, 0, 0]);
        let rows = PointRows::<2>::default();
        assert_eq!(rows.range(3), 0..0);
        assert!(rows.is_empty());
        assert_eq!((rows.len(), rows.bytes()), (0, 0));
        let rows = PointRows::<2> {
            offsets: vec![0, 0, 2, 3],
            crack: vec![4, 7, 1],
            grad: vec![Vector2::zeros(); 3],
        };
        assert_eq!((rows.range(0), rows.range(1), rows.range(2)), (0..0, 0..2, 2..3));
        assert_eq!(rows.len(), 3);
        assert!(!rows.is_empty());
        assert_eq!(rows.bytes(), 4 * 4 + 3 * 4 + 3 * 16);
    }
}
