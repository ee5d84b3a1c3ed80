//! Fixed-radius neighbour search with a uniform cell list.

use nalgebra::SVector;

/// A uniform grid of cells holding point indices, for fixed-radius queries.
///
/// Points are bucketed once; a query visits the cells overlapping the
/// query ball and returns the indices it finds in ascending order, so the
/// result does not depend on how the grid was filled.
#[derive(Debug, Clone)]
pub struct CellList<const D: usize> {
    origin: SVector<f64, D>,
    cell: f64,
    dims: [usize; D],
    /// `starts[c]..starts[c+1]` indexes `items` for cell `c`.
    starts: Vec<usize>,
    items: Vec<u32>,
}

impl<const D: usize> CellList<D> {
    /// Buckets `points` into cells of edge `cell_size` (> 0).
    pub fn new(points: &[SVector<f64, D>], cell_size: f64) -> Self {
        assert!(cell_size > 0.0 && cell_size.is_finite());
        let mut lo = SVector::<f64, D>::repeat(f64::INFINITY);
        let mut hi = SVector::<f64, D>::repeat(f64::NEG_INFINITY);
        for p in points {
            lo = lo.inf(p);
            hi = hi.sup(p);
        }
        if points.is_empty() {
            lo = SVector::zeros();
            hi = SVector::zeros();
        }
        let mut dims = [1usize; D];
        for k in 0..D {
            dims[k] = (((hi[k] - lo[k]) / cell_size).floor() as usize + 1).max(1);
        }
        let ncells: usize = dims.iter().product();
        let mut list = CellList {
            origin: lo,
            cell: cell_size,
            dims,
            starts: vec![0; ncells + 1],
            items: vec![0; points.len()],
        };
        let ids: Vec<usize> = points.iter().map(|p| list.cell_of(p)).collect();
        for &c in &ids {
            list.starts[c + 1] += 1;
        }
        for c in 0..ncells {
            list.starts[c + 1] += list.starts[c];
        }
        let mut fill = list.starts.clone();
        for (i, &c) in ids.iter().enumerate() {
            list.items[fill[c]] = i as u32;
            fill[c] += 1;
        }
        list
    }

    fn coord(&self, x: f64, k: usize) -> isize {
        ((x - self.origin[k]) / self.cell).floor() as isize
    }

    fn cell_of(&self, p: &SVector<f64, D>) -> usize {
        let mut idx = 0;
        for k in (0..D).rev() {
            let c = self.coord(p[k], k).clamp(0, self.dims[k] as isize - 1) as usize;
            idx = idx * self.dims[k] + c;
        }
        idx
    }

    /// Indices of all points within `radius` of `x` (inclusive), plus
    /// possibly some slightly farther (callers filter by their own radius),
    /// sorted ascending.
    pub fn query(&self, x: &SVector<f64, D>, radius: f64, out: &mut Vec<u32>) {
        self.query_unsorted(x, radius, out);
        out.sort_unstable();
    }

    /// As [`CellList::query`], in cell order (cheaper when order does not matter).
    pub fn query_unsorted(&self, x: &SVector<f64, D>, radius: f64, out: &mut Vec<u32>) {
        out.clear();
        let mut lo = [0usize; D];
        let mut hi = [0usize; D];
        for k in 0..D {
            let a = self.coord(x[k] - radius, k);
            let b = self.coord(x[k] + radius, k);
            if b < 0 || a >= self.dims[k] as isize {
                return;
            }
            lo[k] = a.max(0) as usize;
            hi[k] = b.min(self.dims[k] as isize - 1) as usize;
        }
        let mut cur = lo;
        loop {
            let mut idx = 0;
            for k in (0..D).rev() {
                idx = idx * self.dims[k] + cur[k];
            }
            out.extend_from_slice(&self.items[self.starts[idx]..self.starts[idx + 1]]);
            // odometer increment
            let mut k = 0;
            loop {
                if k == D {
                    return;
                }
                if cur[k] < hi[k] {
                    cur[k] += 1;
                    break;
                }
                cur[k] = lo[k];
                k += 1;
            }
        }
    }
}

/// Spatial sort key: Morton (Z-order) code of the point's cell in a grid of
/// edge `cell` anchored at `origin`, used to order particles for locality.
pub fn morton_key<const D: usize>(p: &SVector<f64, D>, origin: &SVector<f64, D>, cell: f64) -> u64 {
    let bits = 63 / D.max(1);
    let mut key = 0u64;
    let coords: Vec<u64> = (0..D)
        .map(|k| (((p[k] - origin[k]) / cell).floor().max(0.0) as u64).min((1 << bits) - 1))
        .collect();
    for b in (0..bits).rev() {
        for c in &coords {
            key = (key << 1) | ((c >> b) & 1);
        }
    }
    key
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector2;

    #[test]
    fn query_finds_exactly_the_brute_force_neighbours() {
        let pts: Vec<Vector2<f64>> = (0..400)
            .map(|i| {
                let a = i as f64 * 0.618_033_988_7;
                Vector2::new(a.fract() * 3.0, (a * 7.3).fract() * 2.0)
            })
            .collect();
        let cl = CellList::new(&pts, 0.3);
        let mut out = Vec::new();
        for q in &pts[..50] {
            cl.query(q, 0.3, &mut out);
            let found: Vec<u32> = out
                .iter()
                .copied()
                .filter(|&j| (pts[j as usize] - q).norm() <= 0.3)
                .collect();
            let brute: Vec<u32> = (0..pts.len() as u32)
                .filter(|&j| (pts[j as usize] - q).norm() <= 0.3)
                .collect();
            assert_eq!(found, brute);
        }
    }
}
