//! Background cells as regions with a boundary: the contour rule that the
//! cell-mean (smoothed) gradient integrates, `grad~ N_I = (1/A) oint N_I n dGamma`.
//!
//! A contour rule is a list of points with vector weights `n dGamma`
//! (outward normal times length). Cells that share an edge build it from the
//! same end points, so the shared edge's contributions cancel to round-off
//! and the cell gradients integrate `grad N_I` consistently over the body.

use super::shape::{Curve, Shape, P2};

/// Gauss-Legendre points and weights on `[0, 1]`.
const GAUSS2: [(f64, f64); 2] = [(0.211_324_865_405_187_1, 0.5), (0.788_675_134_594_812_9, 0.5)];
const GAUSS3: [(f64, f64); 3] = [
    (0.112_701_665_379_258_3, 5.0 / 18.0),
    (0.5, 8.0 / 18.0),
    (0.887_298_334_620_741_7, 5.0 / 18.0),
];

/// A background cell.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell {
    /// Axis-aligned rectangle; `full` when entirely inside the body.
    Rect {
        /// Left.
        x0: f64,
        /// Right.
        x1: f64,
        /// Bottom.
        y0: f64,
        /// Top.
        y1: f64,
        /// Entirely inside the body.
        full: bool,
    },
    /// Annular sector (polar lattice), never cut.
    Sector {
        /// Centre of the rings.
        center: P2,
        /// Inner radius (0 for a wedge at the centre).
        ra: f64,
        /// Outer radius.
        rb: f64,
        /// Start angle.
        th0: f64,
        /// End angle.
        th1: f64,
        /// Sector angle of the band inside (0 if none): the inner arc is
        /// split at its multiples so the neighbour's arc pieces coincide.
        inner_step: f64,
        /// Sector angle of the band outside (0 if none).
        outer_step: f64,
    },
}

/// Largest arc angle integrated by one 3-point Gauss rule (rad).
const MAX_ARC: f64 = 0.05;

/// One contour point: position and `n dGamma`.
pub type ContourPoint = (P2, P2);

fn push_segment(a: P2, b: P2, normal: P2, t0: f64, t1: f64, out: &mut Vec<ContourPoint>) {
    let len = (b - a).norm() * (t1 - t0);
    for (t, w) in GAUSS2 {
        let s = t0 + (t1 - t0) * t;
        out.push((a + (b - a) * s, normal * (w * len)));
    }
}

/// Arc of radius `r` about `c` from `th0` to `th1`, split at the multiples
/// of `step` (if > 0), normal `sign` times radial.
fn push_arc(c: P2, r: f64, th0: f64, th1: f64, step: f64, sign: f64, out: &mut Vec<ContourPoint>) {
    let mut cuts = vec![th0];
    if step > 0.0 {
        let k0 = (th0 / step).floor() as i64 + 1;
        let mut k = k0;
        loop {
            let th = k as f64 * step;
            if th >= th1 - 1e-12 * step {
                break;
            }
            if th > th0 + 1e-12 * step {
                cuts.push(th);
            }
            k += 1;
        }
    }
    cuts.push(th1);
    for w in cuts.windows(2) {
        // Pieces of at most MAX_ARC so that the rule integrates the linear
        // functions of the patch test (x (x) n) to round-off (3-point Gauss
        // error ~ dtheta^7 / 2e6); both neighbours split the same way.
        let pieces = ((w[1] - w[0]) / MAX_ARC).ceil().max(1.0) as usize;
        for k in 0..pieces {
            let a = w[0] + (w[1] - w[0]) * (k as f64 / pieces as f64);
            let b = w[0] + (w[1] - w[0]) * ((k + 1) as f64 / pieces as f64);
            for (t, gw) in GAUSS3 {
                let th = a + (b - a) * t;
                let radial = P2::new(th.cos(), th.sin());
                out.push((c + radial * r, radial * (sign * gw * r * (b - a))));
            }
        }
    }
}

/// Parameters in (0, 1) where segment `a + t (b - a)` crosses the curve.
fn crossings(a: &P2, b: &P2, curve: &Curve, out: &mut Vec<f64>) {
    let d = b - a;
    match curve {
        Curve::Segment { a: p, b: q, .. } => {
            let e = q - p;
            let den = d.perp(&e);
            if den == 0.0 {
                return;
            }
            let t = (p - a).perp(&e) / den;
            let u = (p - a).perp(&d) / den;
            if t > 0.0 && t < 1.0 && (0.0..=1.0).contains(&u) {
                out.push(t);
            }
        }
        Curve::Circle { center, radius, .. } => {
            let f = a - center;
            let (qa, qb, qc) = (d.dot(&d), 2.0 * f.dot(&d), f.dot(&f) - radius * radius);
            let disc = qb * qb - 4.0 * qa * qc;
            if disc <= 0.0 {
                return;
            }
            let s = disc.sqrt();
            for t in [(-qb - s) / (2.0 * qa), (-qb + s) / (2.0 * qa)] {
                if t > 0.0 && t < 1.0 {
                    out.push(t);
                }
            }
        }
    }
}

fn strictly_inside_box(p: &P2, x0: f64, x1: f64, y0: f64, y1: f64, tol: f64) -> bool {
    p.x > x0 + tol && p.x < x1 - tol && p.y > y0 + tol && p.y < y1 - tol
}

impl Cell {
    /// The contour rule of the cell's part inside the body.
    pub fn contour(&self, shape: &Shape) -> Vec<ContourPoint> {
        let mut out = Vec::new();
        match *self {
            Cell::Rect { x0, x1, y0, y1, full } => {
                let edges = [
                    (P2::new(x0, y0), P2::new(x1, y0), P2::new(0.0, -1.0)),
                    (P2::new(x0, y1), P2::new(x1, y1), P2::new(0.0, 1.0)),
                    (P2::new(x0, y0), P2::new(x0, y1), P2::new(-1.0, 0.0)),
                    (P2::new(x1, y0), P2::new(x1, y1), P2::new(1.0, 0.0)),
                ];
                if full {
                    for (a, b, n) in edges {
                        push_segment(a, b, n, 0.0, 1.0, &mut out);
                    }
                    return out;
                }
                let boundary = shape.boundary();
                let size = (x1 - x0).max(y1 - y0);
                // Cell edges: the pieces inside the body.
                for (a, b, n) in edges {
                    let mut ts = vec![0.0, 1.0];
                    for (c, _) in &boundary {
                        crossings(&a, &b, c, &mut ts);
                    }
                    ts.sort_by(f64::total_cmp);
                    for w in ts.windows(2) {
                        if w[1] <= w[0] {
                            continue;
                        }
                        let mid = a + (b - a) * (0.5 * (w[0] + w[1])) - n * (1e-9 * size);
                        if shape.contains(&mid, 0.0) {
                            push_segment(a, b, n, w[0], w[1], &mut out);
                        }
                    }
                }
                // Body boundary: the pieces strictly inside the cell.
                let tol = 1e-12 * size;
                for (c, _) in &boundary {
                    match c {
                        Curve::Segment { a, b, .. } => {
                            let (_, n) = c.at(0.5);
                            let mut ts = vec![0.0, 1.0];
                            for (p, q) in [
                                (P2::new(x0, y0), P2::new(x1, y0)),
                                (P2::new(x0, y1), P2::new(x1, y1)),
                                (P2::new(x0, y0), P2::new(x0, y1)),
                                (P2::new(x1, y0), P2::new(x1, y1)),
                            ] {
                                crossings(
                                    a,
                                    b,
                                    &Curve::Segment {
                                        a: p,
                                        b: q,
                                        body_left: true,
                                    },
                                    &mut ts,
                                );
                            }
                            ts.sort_by(f64::total_cmp);
                            for w in ts.windows(2) {
                                let mid = a + (b - a) * (0.5 * (w[0] + w[1]));
                                if w[1] > w[0] && strictly_inside_box(&mid, x0, x1, y0, y1, tol) {
                                    push_segment(*a, *b, n, w[0], w[1], &mut out);
                                }
                            }
                        }
                        Curve::Circle { center, radius, hole } => {
                            let mut ths = vec![0.0, 2.0 * std::f64::consts::PI];
                            for (v, horizontal) in [(x0, false), (x1, false), (y0, true), (y1, true)] {
                                let off = if horizontal { v - center.y } else { v - center.x };
                                if off.abs() < *radius {
                                    let base = (off / radius).acos();
                                    for th in [base, -base] {
                                        // acos gives the angle from the axis of the coordinate.
                                        let ang = if horizontal {
                                            std::f64::consts::FRAC_PI_2 - th
                                        } else {
                                            th
                                        };
                                        ths.push(ang.rem_euclid(2.0 * std::f64::consts::PI));
                                    }
                                }
                            }
                            ths.sort_by(f64::total_cmp);
                            let sign = if *hole { -1.0 } else { 1.0 };
                            for w in ths.windows(2) {
                                let m = 0.5 * (w[0] + w[1]);
                                let mid = center + P2::new(m.cos(), m.sin()) * *radius;
                                if w[1] > w[0] && strictly_inside_box(&mid, x0, x1, y0, y1, tol) {
                                    push_arc(*center, *radius, w[0], w[1], 0.0, sign, &mut out);
                                }
                            }
                        }
                    }
                }
            }
            Cell::Sector {
                center,
                ra,
                rb,
                th0,
                th1,
                inner_step,
                outer_step,
            } => {
                push_arc(center, rb, th0, th1, outer_step, 1.0, &mut out);
                if ra > 0.0 {
                    push_arc(center, ra, th0, th1, inner_step, -1.0, &mut out);
                }
                let (u0, u1) = (P2::new(th0.cos(), th0.sin()), P2::new(th1.cos(), th1.sin()));
                push_segment(
                    center + u0 * ra,
                    center + u0 * rb,
                    P2::new(u0.y, -u0.x),
                    0.0,
                    1.0,
                    &mut out,
                );
                push_segment(
                    center + u1 * ra,
                    center + u1 * rb,
                    P2::new(-u1.y, u1.x),
                    0.0,
                    1.0,
                    &mut out,
                );
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The contour must enclose the cell's inside area: (1/2) oint x . n = A
    /// and oint n = 0 (to the 3-point Gauss error on arcs, ~1e-10 of the
    /// cell size here).
    fn check(cell: Cell, shape: &Shape, area: f64, size: f64) {
        let c = cell.contour(shape);
        let enclosed: f64 = c.iter().map(|(x, nw)| 0.5 * x.dot(nw)).sum();
        let closure: P2 = c.iter().map(|(_, nw)| *nw).sum();
        assert!(
            (enclosed - area).abs() < 1e-9 * area.max(1e-300),
            "{cell:?}: contour area {enclosed} vs {area}"
        );
        assert!(closure.norm() < 1e-8 * size, "{cell:?}: open contour {closure:?}");
    }

    #[test]
    fn cut_cells_contours_enclose_their_inside_area() {
        let disc = Shape::Disc {
            center: P2::new(0.03, -0.01),
            radius: 1.0,
        };
        let ring = Shape::Annulus {
            center: P2::zeros(),
            inner_radius: 0.4,
            outer_radius: 1.0,
        };
        let poly = Shape::Polygon {
            vertices: vec![
                P2::new(0.0, 0.0),
                P2::new(1.0, 0.1),
                P2::new(0.8, 0.9),
                P2::new(0.1, 0.7),
            ],
            holes: vec![],
        };
        let h = 0.13;
        for shape in [&disc, &ring, &poly] {
            for i in -9..9 {
                for j in -9..9 {
                    let (x0, y0) = (i as f64 * h, j as f64 * h);
                    let (x1, y1) = (x0 + h, y0 + h);
                    let a = shape.box_area(x0, x1, y0, y1);
                    if a > 1e-10 * h * h && a < h * h * (1.0 - 1e-12) {
                        check(
                            Cell::Rect {
                                x0,
                                x1,
                                y0,
                                y1,
                                full: false,
                            },
                            shape,
                            a,
                            h,
                        );
                    }
                }
            }
        }
    }
}
