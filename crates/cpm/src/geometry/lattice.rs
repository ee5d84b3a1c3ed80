//! Particle lattices and background quadrature cells for each shape.

use super::cell::Cell;
use super::shape::{Shape, P2};
use crate::stochastic::{uniform, STREAM_JITTER};
use rayon::prelude::*;
use std::f64::consts::PI;

/// Arrangement of the particles.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lattice {
    /// Square grid; particles at the cell corners.
    Square,
    /// Staggered rows (triangular lattice).
    Hexagonal,
    /// Concentric circles with equal arc spacing on each (annulus and
    /// disc); in 3D, the same rings in every cross-section along the axis
    /// (tube, cylinder) or concentric spheres of nearly even points
    /// (sphere, spherical shell): particles on the curved surfaces.
    Polar,
    /// 3D: simple cubic grid.
    Cubic,
    /// 3D: face-centred cubic (nearest neighbours a spacing apart, sqrt 2
    /// times as many particles as the cubic lattice).
    FaceCentredCubic,
}

/// Quadrature rule in each background cell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum QuadratureRule {
    /// One point per cell, at the centroid of its part inside the body,
    /// carrying the cell-mean gradient `(1/A) oint N_I n` (smoothed, as in
    /// stabilised conforming integration): passes the patch test.
    CellCentre,
    /// One point per cell with the point value of the gradient there
    /// (cheaper rows; fails the patch test near boundaries and on irregular clouds).
    CentrePoint,
    /// 2 x 2 Gauss points per cell.
    Gauss2,
    /// 3 x 3 Gauss points per cell.
    Gauss3,
}

impl QuadratureRule {
    pub(crate) fn gauss(self) -> &'static [(f64, f64)] {
        const G1: [(f64, f64); 1] = [(0.0, 2.0)];
        const G2: [(f64, f64); 2] = [(-0.577_350_269_189_625_8, 1.0), (0.577_350_269_189_625_8, 1.0)];
        const G3: [(f64, f64); 3] = [
            (-0.774_596_669_241_483_4, 5.0 / 9.0),
            (0.0, 8.0 / 9.0),
            (0.774_596_669_241_483_4, 5.0 / 9.0),
        ];
        match self {
            QuadratureRule::CellCentre | QuadratureRule::CentrePoint => &G1,
            QuadratureRule::Gauss2 => &G2,
            QuadratureRule::Gauss3 => &G3,
        }
    }
}

/// Particles and quadrature points of a discretised body, with points of
/// type `V` and background cells of type `C`.
#[derive(Debug, Clone)]
pub struct Cloud<V, C> {
    /// Particle reference positions, in generation order.
    pub particles: Vec<V>,
    /// Quadrature point positions.
    pub points: Vec<V>,
    /// Quadrature weights (areas in 2D, m^2; volumes in 3D, m^3); they sum
    /// to the body's area or volume.
    pub weights: Vec<f64>,
    /// For [`QuadratureRule::CellCentre`]: the cell of each point (its
    /// gradient is the cell mean); empty for the other rules.
    pub cells: Vec<C>,
    /// Nominal particle spacing actually used (m).
    pub spacing: f64,
}

/// Generates particles and quadrature points; each background cell is
/// split into `division x division` quadrature cells.
///
/// `jitter` moves each particle by up to `jitter * spacing / 2` per
/// component (seeded); a moved particle that would leave the body stays put.
pub fn discretize(
    shape: &Shape,
    spacing: f64,
    lattice: Lattice,
    rule: QuadratureRule,
    division: usize,
    jitter: f64,
    seed: u64,
) -> Cloud<P2, Cell> {
    let mut cloud = match lattice {
        Lattice::Polar => polar(shape, spacing, rule, division),
        Lattice::Square | Lattice::Hexagonal => rows(shape, spacing, lattice, rule, division),
        // The case reader refuses a 3D lattice in a 2D case; the square grid stands in.
        Lattice::Cubic | Lattice::FaceCentredCubic => rows(shape, spacing, Lattice::Square, rule, division),
    };
    if jitter > 0.0 {
        let s = cloud.spacing;
        let tol = 1e-9 * s;
        for (k, p) in cloud.particles.iter_mut().enumerate() {
            let dx = (uniform(seed, STREAM_JITTER, k as u64, 0) - 0.5) * jitter * s;
            let dy = (uniform(seed, STREAM_JITTER, k as u64, 1) - 0.5) * jitter * s;
            let q = *p + P2::new(dx, dy);
            if shape.contains(&q, -tol) && shape.contains(&q, tol) {
                *p = q;
            }
        }
    }
    cloud
}

/// Square and hexagonal lattices with a rectangular background grid.
fn rows(shape: &Shape, spacing: f64, lattice: Lattice, rule: QuadratureRule, division: usize) -> Cloud<P2, Cell> {
    let (lo, hi) = shape.bbox();
    let ext = hi - lo;
    let row_factor = if lattice == Lattice::Hexagonal {
        3f64.sqrt() / 2.0
    } else {
        1.0
    };
    // A rectangle is fitted exactly (spacing adjusted so both sides are
    // whole multiples); other shapes keep the spacing on their bounding box.
    let (nx, ny, sx, sy) = if matches!(shape, Shape::Rectangle { .. }) {
        let nx = ((ext.x / spacing).round() as usize).max(2);
        let ny = ((ext.y / (spacing * row_factor)).round() as usize).max(2);
        (nx, ny, ext.x / nx as f64, ext.y / ny as f64)
    } else {
        let sy = spacing * row_factor;
        let nx = ((ext.x / spacing).ceil() as usize).max(2);
        let ny = ((ext.y / sy).ceil() as usize).max(2);
        (nx, ny, spacing, sy)
    };
    let tol = 1e-9 * spacing;
    let mut particles = Vec::new();
    for j in 0..=ny {
        let y = lo.y + j as f64 * sy;
        let odd = lattice == Lattice::Hexagonal && j % 2 == 1;
        let count = if odd { nx } else { nx + 1 };
        for i in 0..count {
            let x = lo.x + (i as f64 + if odd { 0.5 } else { 0.0 }) * sx;
            let p = P2::new(x, y);
            if shape.contains(&p, tol) {
                particles.push(p);
            }
        }
    }
    let k = division as f64;
    // Rows of cells in parallel (the exact areas of cells cut by a curved
    // boundary cost most), joined in row order.
    let by_row: Vec<(Vec<P2>, Vec<f64>, Vec<Cell>)> = (0..ny * division)
        .into_par_iter()
        .map(|j| {
            let (mut points, mut weights, mut cells) = (Vec::new(), Vec::new(), Vec::new());
            for i in 0..nx * division {
                // Both neighbours of an edge compute its coordinates the same way.
                let (x0, x1) = (lo.x + i as f64 * sx / k, lo.x + (i + 1) as f64 * sx / k);
                let (y0, y1) = (lo.y + j as f64 * sy / k, lo.y + (j + 1) as f64 * sy / k);
                cell_points(shape, rule, x0, x1, y0, y1, &mut points, &mut weights, &mut cells);
            }
            (points, weights, cells)
        })
        .collect();
    let (mut points, mut weights, mut cells) = (Vec::new(), Vec::new(), Vec::new());
    for (p, w, c) in by_row {
        points.extend(p);
        weights.extend(w);
        cells.extend(c);
    }
    Cloud {
        particles,
        points,
        weights,
        cells,
        spacing: sx.max(sy / row_factor),
    }
}

/// Quadrature points of one rectangular cell: Gauss points of the full cell
/// when it is inside the body; otherwise the Gauss points that fall inside,
/// rescaled to the exact inside area (or one point at the inside centroid).
fn cell_points(
    shape: &Shape,
    rule: QuadratureRule,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
    points: &mut Vec<P2>,
    weights: &mut Vec<f64>,
    cells: &mut Vec<Cell>,
) {
    let full = (x1 - x0) * (y1 - y0);
    let area = shape.box_area(x0, x1, y0, y1);
    if area <= 1e-14 * full {
        return;
    }
    if rule == QuadratureRule::CellCentre {
        cells.push(Cell::Rect {
            x0,
            x1,
            y0,
            y1,
            full: area >= full * (1.0 - 1e-12),
        });
    }
    let g = rule.gauss();
    let (cx, cy, hx, hy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0), 0.5 * (y1 - y0));
    let tol = 1e-12 * (x1 - x0);
    let is_full = area >= full * (1.0 - 1e-12);
    let mut pts = Vec::new();
    let one_point = matches!(rule, QuadratureRule::CellCentre | QuadratureRule::CentrePoint);
    if !one_point || is_full {
        for &(a, wa) in g {
            for &(b, wb) in g {
                let p = P2::new(cx + a * hx, cy + b * hy);
                if is_full || shape.contains(&p, tol) {
                    pts.push((p, wa * wb * hx * hy));
                }
            }
        }
    }
    if is_full {
        for (p, w) in pts {
            points.push(p);
            weights.push(w);
        }
        return;
    }
    if pts.len() < g.len() * g.len() / 2 + 1 {
        // Too few Gauss points inside: one point at the centroid of the inside part.
        pts = vec![(inside_centroid(shape, x0, x1, y0, y1), 1.0)];
    }
    let sum: f64 = pts.iter().map(|(_, w)| w).sum();
    for (p, w) in pts {
        points.push(p);
        weights.push(w * area / sum);
    }
}

/// Centroid of the part of the cell inside the body, by sampling (the
/// weight is exact; only the point's position is approximate).
fn inside_centroid(shape: &Shape, x0: f64, x1: f64, y0: f64, y1: f64) -> P2 {
    for n in [8usize, 64] {
        let mut sum = P2::zeros();
        let mut count = 0usize;
        for i in 0..n {
            for j in 0..n {
                let p = P2::new(
                    x0 + (i as f64 + 0.5) / n as f64 * (x1 - x0),
                    y0 + (j as f64 + 0.5) / n as f64 * (y1 - y0),
                );
                if shape.contains(&p, 0.0) {
                    sum += p;
                    count += 1;
                }
            }
        }
        if count > 0 {
            return sum / count as f64;
        }
    }
    P2::new(0.5 * (x0 + x1), 0.5 * (y0 + y1))
}

/// Polar lattice: particles on concentric circles with equal arc spacing,
/// background cells are annular sectors (exact areas).
fn polar(shape: &Shape, spacing: f64, rule: QuadratureRule, division: usize) -> Cloud<P2, Cell> {
    let (center, r_in, r_out) = match shape {
        Shape::Annulus {
            center,
            inner_radius,
            outer_radius,
        } => (*center, *inner_radius, *outer_radius),
        Shape::Disc { center, radius } => (*center, 0.0, *radius),
        _ => unreachable!("validated: polar lattice only for annulus and disc"),
    };
    let nr = (((r_out - r_in) / spacing).round() as usize).max(1);
    let dr = (r_out - r_in) / nr as f64;
    let mut particles = Vec::new();
    let on_circle = |r: f64| ((2.0 * PI * r / spacing).round() as usize).max(6);
    for i in 0..=nr {
        let r = r_in + i as f64 * dr;
        if r == 0.0 {
            particles.push(center);
            continue;
        }
        let n = on_circle(r);
        for k in 0..n {
            let th = 2.0 * PI * k as f64 / n as f64;
            particles.push(center + P2::new(th.cos(), th.sin()) * r);
        }
    }
    let g = rule.gauss();
    let mut points = Vec::new();
    let mut weights = Vec::new();
    let mut cells = Vec::new();
    // Quadrature bands: each particle band split into `division` bands of
    // `division` times its sectors.
    let radius = |i: usize| r_in + i as f64 * dr / division as f64;
    let sectors = |i: usize| {
        let b = i / division;
        let (ra, rb) = (r_in + b as f64 * dr, r_in + (b + 1) as f64 * dr);
        division * ((PI * (ra + rb) / spacing).round() as usize).max(if ra == 0.0 { 4 } else { 6 })
    };
    let nr = nr * division;
    for i in 0..nr {
        let (ra, rb) = (radius(i), radius(i + 1));
        let m = sectors(i);
        let dth = 2.0 * PI / m as f64;
        let inner_step = if i > 0 { 2.0 * PI / sectors(i - 1) as f64 } else { 0.0 };
        let outer_step = if i + 1 < nr {
            2.0 * PI / sectors(i + 1) as f64
        } else {
            0.0
        };
        for k in 0..m {
            let th0 = k as f64 * dth;
            let th1 = (k + 1) as f64 * dth;
            if matches!(rule, QuadratureRule::CellCentre | QuadratureRule::CentrePoint) {
                let rc =
                    (2.0 / 3.0) * (rb.powi(3) - ra.powi(3)) / (rb * rb - ra * ra) * (0.5 * dth).sin() / (0.5 * dth);
                let th = th0 + 0.5 * dth;
                points.push(center + P2::new(th.cos(), th.sin()) * rc);
                weights.push(0.5 * dth * (rb * rb - ra * ra));
                if rule == QuadratureRule::CellCentre {
                    cells.push(Cell::Sector {
                        center,
                        ra,
                        rb,
                        th0,
                        th1,
                        inner_step,
                        outer_step,
                    });
                }
                continue;
            }
            for &(a, wa) in g {
                let r = 0.5 * (ra + rb) + 0.5 * a * (rb - ra);
                for &(b, wb) in g {
                    let th = th0 + 0.5 * dth * (1.0 + b);
                    points.push(center + P2::new(th.cos(), th.sin()) * r);
                    weights.push(wa * wb * 0.25 * (rb - ra) * dth * r);
                }
            }
        }
    }
    Cloud {
        particles,
        points,
        weights,
        cells,
        spacing,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn check_total(shape: Shape, lattice: Lattice, rule: QuadratureRule) {
        for division in [1, 2, 3] {
            let c = discretize(&shape, 0.1, lattice, rule, division, 0.0, 1);
            let total: f64 = c.weights.iter().sum();
            let area = shape.area();
            assert!(
                (total - area).abs() <= 1e-12 * area,
                "{lattice:?} {rule:?} division {division}: {total} vs {area}"
            );
            assert!(c.particles.iter().all(|p| shape.contains(p, 1e-9)));
        }
    }

    #[test]
    fn quadrature_weights_sum_to_the_body_area() {
        let shapes = [
            Shape::Rectangle {
                origin: P2::new(-0.3, 0.2),
                width: 1.03,
                height: 0.51,
            },
            Shape::Disc {
                center: P2::new(0.1, 0.0),
                radius: 0.57,
            },
            Shape::Annulus {
                center: P2::zeros(),
                inner_radius: 0.31,
                outer_radius: 0.6,
            },
            Shape::Polygon {
                vertices: vec![
                    P2::new(0.0, 0.0),
                    P2::new(1.0, 0.0),
                    P2::new(1.2, 0.8),
                    P2::new(0.3, 0.5),
                ],
                holes: vec![vec![P2::new(0.4, 0.2), P2::new(0.6, 0.2), P2::new(0.6, 0.35)]],
            },
        ];
        for s in &shapes {
            for rule in [
                QuadratureRule::CellCentre,
                QuadratureRule::CentrePoint,
                QuadratureRule::Gauss2,
                QuadratureRule::Gauss3,
            ] {
                check_total(s.clone(), Lattice::Square, rule);
                check_total(s.clone(), Lattice::Hexagonal, rule);
                if matches!(s, Shape::Disc { .. } | Shape::Annulus { .. }) {
                    check_total(s.clone(), Lattice::Polar, rule);
                }
            }
        }
    }
}
