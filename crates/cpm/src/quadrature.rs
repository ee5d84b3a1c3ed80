//! Quadrature points with their stored shape-function rows, in two layouts:
//! point-major (for the strain gather) and particle-major (for the force
//! gather), so that each pass of the step reads its data in order and
//! writes only its own entries.

use crate::mls::{self, MlsError, MlsRow};
use crate::neighbours::CellList;
use nalgebra::SVector;
use rayon::prelude::*;

/// A compressed sparse row table: row `r` holds entries
/// `offsets[r]..offsets[r+1]` of `index` and `grad`.
#[derive(Debug, Clone, Default)]
pub struct Rows<const D: usize> {
    /// Row starts, `len = rows + 1`.
    pub offsets: Vec<usize>,
    /// Column index of each entry.
    pub index: Vec<u32>,
    /// Vector of each entry.
    pub grad: Vec<SVector<f64, D>>,
}

impl<const D: usize> Rows<D> {
    /// Number of rows.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Whether there are no rows.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Entry range of row `r`.
    #[inline]
    pub fn range(&self, r: usize) -> std::ops::Range<usize> {
        self.offsets[r]..self.offsets[r + 1]
    }

    /// Row `r`'s indices and vectors, as slices of equal length (the
    /// gathers iterate them together, with no bounds check per entry).
    #[inline]
    pub fn row(&self, r: usize) -> (&[u32], &[SVector<f64, D>]) {
        let range = self.range(r);
        (&self.index[range.clone()], &self.grad[range])
    }
}

/// The quadrature points of the body and everything stored at them.
#[derive(Debug, Clone)]
pub struct Quadrature<const D: usize> {
    /// Reference positions (m).
    pub position: Vec<SVector<f64, D>>,
    /// Weights (m^2 in 2D).
    pub weight: Vec<f64>,
    /// Point-major rows: particle `I` and `grad N_I(X_q)`.
    pub rows: Rows<D>,
    /// `N_I(X_q)`, aligned with `rows`.
    pub values: Vec<f64>,
    /// Particle-major rows: point `q` and `V_q grad N_I(X_q)`, for the force gather.
    pub by_particle: Rows<D>,
    /// Kernel weight `w(X_I - X_q, h_I)`, aligned with `by_particle` (non-local averages).
    pub kernel_by_particle: Vec<f64>,
}

/// A point where shape functions could not be built.
#[derive(Debug, Clone, thiserror::Error)]
#[error("shape functions at quadrature point {point} ({position}): {source}")]
pub struct QuadratureError {
    /// Index of the point.
    pub point: usize,
    /// Its position, formatted.
    pub position: String,
    /// Why.
    pub source: MlsError,
}

/// A contour rule of a cell: points with `n dGamma` (see [`crate::geometry::cell`]).
pub type Contour<const D: usize> = Vec<(SVector<f64, D>, SVector<f64, D>)>;

/// Gives the contour rule of point `q`'s cell, for cell-mean gradients.
pub type ContourFn<'a, const D: usize> = &'a (dyn Fn(usize) -> Contour<D> + Sync);

/// Shape functions at one point: the value row at the point and, with a
/// contour, gradients replaced by the cell mean
/// `G^-T oint N_I n dGamma` with `G = oint (x - x_q) (x) n dGamma`
/// (`G = A I` for an exact contour; the normalisation keeps
/// `sum_I (X_I - x_q) (x) grad~ N_I = I` exact on curved contours), and the
/// gradients' sum removed in proportion to `N_I(x_q)` so that
/// `sum_I grad~ N_I = 0` holds to round-off.
fn point_row<const D: usize>(
    x: &SVector<f64, D>,
    contour: Option<Contour<D>>,
    cells: &CellList<D>,
    hmax: f64,
    particles: &[SVector<f64, D>],
    support: &[f64],
    scale: f64,
    cand: &mut Vec<u32>,
) -> Result<MlsRow<D>, MlsError> {
    cells.query(x, hmax, cand);
    let mut row = MlsRow::default();
    mls::evaluate(x, cand, particles, support, scale, &mut row)?;
    let Some(contour) = contour else {
        return Ok(row);
    };
    // Union of the neighbours of the contour points, with sum N_I n w.
    let mut acc: std::collections::BTreeMap<u32, SVector<f64, D>> = std::collections::BTreeMap::new();
    let mut g = nalgebra::SMatrix::<f64, D, D>::zeros();
    let mut sub = MlsRow::default();
    for (xb, nw) in &contour {
        cells.query(xb, hmax, cand);
        mls::evaluate(xb, cand, particles, support, scale, &mut sub)?;
        for (k, &i) in sub.neighbours.iter().enumerate() {
            *acc.entry(i).or_insert_with(SVector::zeros) += nw * sub.values[k];
        }
        g += (xb - x) * nw.transpose();
    }
    let ginv_t = g
        .try_inverse()
        .ok_or(MlsError::Singular { pivot_ratio: 0.0 })?
        .transpose();
    let mut out = MlsRow::default();
    for (i, v) in acc {
        let (value, weight) = match row.neighbours.binary_search(&i) {
            Ok(k) => (row.values[k], row.weights[k]),
            Err(_) => (0.0, 0.0),
        };
        out.neighbours.push(i);
        out.values.push(value);
        out.weights.push(weight);
        out.gradients.push(ginv_t * v);
    }
    let sum: SVector<f64, D> = out.gradients.iter().sum();
    for (grad, value) in out.gradients.iter_mut().zip(&out.values) {
        *grad -= sum * *value;
    }
    Ok(out)
}

impl<const D: usize> Quadrature<D> {
    /// Builds the rows of every point. `support` is `h_I` per particle,
    /// `scale` the MLS basis length; with `contour`, each point carries the
    /// mean gradient over its cell.
    pub fn build(
        position: Vec<SVector<f64, D>>,
        weight: Vec<f64>,
        particles: &[SVector<f64, D>],
        support: &[f64],
        scale: f64,
        contour: Option<ContourFn<'_, D>>,
    ) -> Result<Self, QuadratureError> {
        let hmax = support.iter().cloned().fold(0.0, f64::max);
        let cells = CellList::new(particles, hmax);
        let evaluated: Vec<Result<MlsRow<D>, QuadratureError>> = position
            .par_iter()
            .enumerate()
            .map_init(Vec::new, |cand, (q, x)| {
                point_row(x, contour.map(|c| c(q)), &cells, hmax, particles, support, scale, cand).map_err(|source| {
                    QuadratureError {
                        point: q,
                        position: format!(
                            "[{}]",
                            x.iter().map(|c| format!("{c:e}")).collect::<Vec<_>>().join(", ")
                        ),
                        source,
                    }
                })
            })
            .collect();
        let mut rows = Rows {
            offsets: vec![0],
            ..Default::default()
        };
        let mut values = Vec::new();
        let mut kernel = Vec::new();
        for r in evaluated {
            let r = r?;
            rows.index.extend_from_slice(&r.neighbours);
            rows.grad.extend_from_slice(&r.gradients);
            values.extend_from_slice(&r.values);
            kernel.extend_from_slice(&r.weights);
            rows.offsets.push(rows.index.len());
        }
        // Transpose: entries of particle I in ascending q (a counting sort).
        let n = particles.len();
        let mut counts = vec![0usize; n + 1];
        for &i in &rows.index {
            counts[i as usize + 1] += 1;
        }
        for i in 0..n {
            counts[i + 1] += counts[i];
        }
        let nnz = rows.index.len();
        let mut by_particle = Rows {
            offsets: counts.clone(),
            index: vec![0; nnz],
            grad: vec![SVector::zeros(); nnz],
        };
        let mut kernel_by_particle = vec![0.0; nnz];
        let mut fill = counts;
        for q in 0..position.len() {
            for e in rows.range(q) {
                let i = rows.index[e] as usize;
                let k = fill[i];
                by_particle.index[k] = q as u32;
                by_particle.grad[k] = rows.grad[e] * weight[q];
                kernel_by_particle[k] = kernel[e];
                fill[i] += 1;
            }
        }
        Ok(Quadrature {
            position,
            weight,
            rows,
            values,
            by_particle,
            kernel_by_particle,
        })
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.position.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// Row-sum lumped integral of each shape function, `sum_q V_q N_I(X_q)`
    /// (m^2 in 2D): the particle volumes, and with the density the lumped masses.
    pub fn lumped_volumes(&self, particles: usize) -> Vec<f64> {
        let mut vol = vec![0.0; particles];
        for q in 0..self.len() {
            for e in self.rows.range(q) {
                vol[self.rows.index[e] as usize] += self.weight[q] * self.values[e];
            }
        }
        vol
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    /// A 5 x 5 lattice of particles of spacing 1 and the 4 x 4 cell centres
    /// as points of weight 1.
    fn small() -> (Vec<Vector2<f64>>, Quadrature<2>) {
        let particles: Vec<Vector2<f64>> = (0..25).map(|k| Vector2::new((k % 5) as f64, (k / 5) as f64)).collect();
        let points: Vec<Vector2<f64>> = (0..16)
            .map(|k| Vector2::new((k % 4) as f64 + 0.5, (k / 4) as f64 + 0.5))
            .collect();
        let support = vec![2.0; particles.len()];
        let q = Quadrature::build(points, vec![1.0; 16], &particles, &support, 1.0, None).expect("rows");
        (particles, q)
    }

    #[test]
    fn rows_count_their_points_and_particles_and_hold_the_same_entries_both_ways() {
        let (particles, q) = small();
        assert_eq!(q.len(), 16);
        assert!(!q.is_empty());
        assert_eq!(q.rows.len(), 16);
        assert!(!q.rows.is_empty());
        assert_eq!(q.by_particle.len(), particles.len());
        assert!(Rows::<2>::default().is_empty());
        assert_eq!(Rows::<2>::default().len(), 0);
        let none = Quadrature::build(Vec::new(), Vec::new(), &particles, &[2.0; 25], 1.0, None).expect("no points");
        assert!(none.is_empty() && none.rows.is_empty());
        assert_eq!(none.len(), 0);
        // Every point-major entry appears once particle-major, times the weight.
        let mut seen = 0;
        for p in 0..q.len() {
            for e in q.rows.range(p) {
                let i = q.rows.index[e] as usize;
                let k = q
                    .by_particle
                    .range(i)
                    .find(|&k| q.by_particle.index[k] as usize == p)
                    .expect("transposed");
                assert_eq!(q.by_particle.grad[k], q.rows.grad[e] * q.weight[p]);
                seen += 1;
            }
        }
        assert_eq!(seen, q.by_particle.index.len());
        // Partition of unity at every point; the lumped volumes add up to the
        // points' weights.
        for p in 0..q.len() {
            let sum: f64 = q.rows.range(p).map(|e| q.values[e]).sum();
            assert!((sum - 1.0).abs() < 1e-12, "point {p}: sum N = {sum}");
        }
        let total: f64 = q.lumped_volumes(particles.len()).iter().sum();
        assert!((total - 16.0).abs() < 1e-12, "{total}");
    }
}
