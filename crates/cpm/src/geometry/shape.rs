//! Body shapes in 2D: membership, exact area, exact area of the part of an
//! axis-aligned cell inside the body, and boundary curves.

use nalgebra::Vector2;

/// A 2D point.
pub type P2 = Vector2<f64>;

/// The body's shape in the reference configuration (metres).
#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    /// Axis-aligned rectangle `[origin, origin + (width, height)]`.
    Rectangle {
        /// Lower-left corner.
        origin: P2,
        /// Extent along x.
        width: f64,
        /// Extent along y.
        height: f64,
    },
    /// Ring between two concentric circles.
    Annulus {
        /// Centre.
        center: P2,
        /// Inner radius (> 0).
        inner_radius: f64,
        /// Outer radius.
        outer_radius: f64,
    },
    /// Full disc.
    Disc {
        /// Centre.
        center: P2,
        /// Radius.
        radius: f64,
    },
    /// Simple polygon, optionally with polygonal holes.
    Polygon {
        /// Outer boundary, either orientation.
        vertices: Vec<P2>,
        /// Holes, each a simple polygon inside the outer one.
        holes: Vec<Vec<P2>>,
    },
}

/// Which named part of the boundary a curve is (for `region = { edge = ... }`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EdgeTag {
    /// Rectangle side x = x0.
    Left,
    /// Rectangle side x = x0 + width.
    Right,
    /// Rectangle side y = y0 + height.
    Top,
    /// Rectangle side y = y0.
    Bottom,
    /// Inner circle of an annulus, or a polygon's holes.
    Inner,
    /// Outer circle of an annulus or disc, or a polygon's outer boundary.
    Outer,
}

impl std::fmt::Display for EdgeTag {
    /// The case-file name (`left`, `outer`, ...).
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            EdgeTag::Left => "left",
            EdgeTag::Right => "right",
            EdgeTag::Top => "top",
            EdgeTag::Bottom => "bottom",
            EdgeTag::Inner => "inner",
            EdgeTag::Outer => "outer",
        })
    }
}

impl EdgeTag {
    /// Parses the case-file name.
    pub fn from_name(s: &str) -> Option<Self> {
        Some(match s {
            "left" => EdgeTag::Left,
            "right" => EdgeTag::Right,
            "top" => EdgeTag::Top,
            "bottom" => EdgeTag::Bottom,
            "inner" => EdgeTag::Inner,
            "outer" => EdgeTag::Outer,
            _ => return None,
        })
    }
}

/// A piece of the boundary.
#[derive(Debug, Clone, PartialEq)]
pub enum Curve {
    /// Straight segment from `a` to `b`; the body lies on its left when
    /// `body_left`, else on its right.
    Segment {
        /// Start.
        a: P2,
        /// End.
        b: P2,
        /// Side of the body.
        body_left: bool,
    },
    /// A full circle; the body is outside it when `hole`.
    Circle {
        /// Centre.
        center: P2,
        /// Radius.
        radius: f64,
        /// True for an inner (hole) circle.
        hole: bool,
    },
}

impl Curve {
    /// Distance from `p` to the curve.
    pub fn distance(&self, p: &P2) -> f64 {
        match self {
            Curve::Segment { a, b, .. } => segment_distance(p, a, b),
            Curve::Circle { center, radius, .. } => ((p - center).norm() - radius).abs(),
        }
    }

    /// Length of the curve.
    pub fn length(&self) -> f64 {
        match self {
            Curve::Segment { a, b, .. } => (b - a).norm(),
            Curve::Circle { radius, .. } => 2.0 * std::f64::consts::PI * radius,
        }
    }

    /// Point and outward unit normal at parameter `t` in `[0, 1)`.
    pub fn at(&self, t: f64) -> (P2, P2) {
        match self {
            Curve::Segment { a, b, body_left } => {
                let d = b - a;
                let left = P2::new(-d.y, d.x) / d.norm();
                let n = if *body_left { -left } else { left };
                (a + d * t, n)
            }
            Curve::Circle { center, radius, hole } => {
                let th = 2.0 * std::f64::consts::PI * t;
                let r = P2::new(th.cos(), th.sin());
                (center + r * *radius, if *hole { -r } else { r })
            }
        }
    }
}

/// Distance from `p` to segment `ab`.
pub fn segment_distance(p: &P2, a: &P2, b: &P2) -> f64 {
    let d = b - a;
    let l2 = d.norm_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(&d) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + d * t)).norm()
}

/// Signed area of a closed polygon (positive when counter-clockwise).
pub fn signed_area(v: &[P2]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a.x * b.y - b.x * a.y
        })
        .sum::<f64>()
        * 0.5
}

/// Point in polygon by the crossing rule (boundary points count either way).
pub fn polygon_contains(v: &[P2], p: &P2) -> bool {
    let n = v.len();
    let mut inside = false;
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (v[i], v[j]);
        if (a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x {
            inside = !inside;
        }
        j = i;
    }
    inside
}

/// Whether two segments properly intersect (share a point other than a
/// common endpoint of adjacent edges).
pub fn segments_cross(a: &P2, b: &P2, c: &P2, d: &P2) -> bool {
    let orient = |p: &P2, q: &P2, r: &P2| (q - p).perp(&(r - p));
    let (o1, o2, o3, o4) = (orient(a, b, c), orient(a, b, d), orient(c, d, a), orient(c, d, b));
    (o1 * o2 < 0.0) && (o3 * o4 < 0.0)
}

/// Whether a closed polygon has two non-adjacent edges that cross.
pub fn self_intersects(v: &[P2]) -> bool {
    let n = v.len();
    for i in 0..n {
        for j in i + 1..n {
            if j == i + 1 || (i == 0 && j == n - 1) {
                continue;
            }
            if segments_cross(&v[i], &v[(i + 1) % n], &v[j], &v[(j + 1) % n]) {
                return true;
            }
        }
    }
    false
}

/// Area of the polygon `v` clipped to the axis-aligned box `[x0,x1] x [y0,y1]`
/// (Sutherland-Hodgman; exact, valid for non-convex `v`), as a positive number.
fn polygon_box_area(v: &[P2], x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let mut poly: Vec<P2> = v.to_vec();
    // (axis, bound, keep_greater)
    for (axis, bound, keep_ge) in [(0, x0, true), (0, x1, false), (1, y0, true), (1, y1, false)] {
        if poly.is_empty() {
            break;
        }
        let inside = |p: &P2| if keep_ge { p[axis] >= bound } else { p[axis] <= bound };
        let mut out = Vec::with_capacity(poly.len() + 4);
        let n = poly.len();
        for i in 0..n {
            let cur = poly[i];
            let prev = poly[(i + n - 1) % n];
            let (ci, pi) = (inside(&cur), inside(&prev));
            if ci != pi {
                let t = (bound - prev[axis]) / (cur[axis] - prev[axis]);
                let mut x = prev + (cur - prev) * t;
                x[axis] = bound;
                out.push(x);
            }
            if ci {
                out.push(cur);
            }
        }
        poly = out;
    }
    if poly.len() < 3 {
        0.0
    } else {
        signed_area(&poly).abs()
    }
}

/// Exact area of the disc `|p - c| <= r` inside the box `[x0,x1] x [y0,y1]`.
///
/// Integrates the chord length `L(x)` of the box column at `x` exactly:
/// between the breakpoints where the circle crosses `y = y0, y1`, `L` is
/// `a + b s(x)` with `s = sqrt(r^2 - x^2)`, whose primitive is known.
pub fn disc_box_area(c: &P2, r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    let (x0, x1, y0, y1) = (x0 - c.x, x1 - c.x, y0 - c.y, y1 - c.y);
    let lo = x0.max(-r);
    let hi = x1.min(r);
    if hi <= lo || y1 <= -r || y0 >= r {
        return 0.0;
    }
    let s = |x: f64| (r * r - x * x).max(0.0).sqrt();
    // Primitive of s(x).
    let big_s = |x: f64| 0.5 * (x * s(x) + r * r * (x / r).clamp(-1.0, 1.0).asin());
    let mut cuts = vec![lo, hi];
    for y in [y0, y1] {
        if y.abs() < r {
            let xc = (r * r - y * y).sqrt();
            for x in [-xc, xc] {
                if x > lo && x < hi {
                    cuts.push(x);
                }
            }
        }
    }
    cuts.sort_by(f64::total_cmp);
    let mut area = 0.0;
    for w in cuts.windows(2) {
        let (a, b) = (w[0], w[1]);
        if b <= a {
            continue;
        }
        let m = s(0.5 * (a + b));
        // Upper limit: min(y1, s); lower: max(y0, -s). Each is either a constant or +-s.
        let (up_const, up_s) = if y1 < m { (y1, 0.0) } else { (0.0, 1.0) };
        let (lo_const, lo_s) = if y0 > -m { (y0, 0.0) } else { (0.0, -1.0) };
        if up_const + up_s * m <= lo_const + lo_s * m {
            continue;
        }
        let width = b - a;
        let int_s = big_s(b) - big_s(a);
        area += (up_const - lo_const) * width + (up_s - lo_s) * int_s;
    }
    area
}

impl Shape {
    /// Area of the body.
    pub fn area(&self) -> f64 {
        use std::f64::consts::PI;
        match self {
            Shape::Rectangle { width, height, .. } => width * height,
            Shape::Annulus {
                inner_radius,
                outer_radius,
                ..
            } => PI * (outer_radius.powi(2) - inner_radius.powi(2)),
            Shape::Disc { radius, .. } => PI * radius * radius,
            Shape::Polygon { vertices, holes } => {
                signed_area(vertices).abs() - holes.iter().map(|h| signed_area(h).abs()).sum::<f64>()
            }
        }
    }

    /// Axis-aligned bounding box `(min, max)`.
    pub fn bbox(&self) -> (P2, P2) {
        match self {
            Shape::Rectangle { origin, width, height } => (*origin, origin + P2::new(*width, *height)),
            Shape::Annulus {
                center,
                outer_radius: r,
                ..
            }
            | Shape::Disc { center, radius: r, .. } => (center - P2::repeat(*r), center + P2::repeat(*r)),
            Shape::Polygon { vertices, .. } => {
                let mut lo = P2::repeat(f64::INFINITY);
                let mut hi = P2::repeat(f64::NEG_INFINITY);
                for v in vertices {
                    lo = lo.inf(v);
                    hi = hi.sup(v);
                }
                (lo, hi)
            }
        }
    }

    /// Whether `p` is in the closed body, with boundary tolerance `tol`
    /// (points within `tol` outside still count).
    pub fn contains(&self, p: &P2, tol: f64) -> bool {
        match self {
            Shape::Rectangle { origin, width, height } => {
                p.x >= origin.x - tol
                    && p.x <= origin.x + width + tol
                    && p.y >= origin.y - tol
                    && p.y <= origin.y + height + tol
            }
            Shape::Annulus {
                center,
                inner_radius,
                outer_radius,
            } => {
                let r = (p - center).norm();
                r >= inner_radius - tol && r <= outer_radius + tol
            }
            Shape::Disc { center, radius } => (p - center).norm() <= radius + tol,
            Shape::Polygon { .. } => {
                let inside = self.polygon_inside(p);
                inside || self.boundary().iter().any(|(c, _)| c.distance(p) <= tol)
            }
        }
    }

    fn polygon_inside(&self, p: &P2) -> bool {
        match self {
            Shape::Polygon { vertices, holes } => {
                polygon_contains(vertices, p) && !holes.iter().any(|h| polygon_contains(h, p))
            }
            _ => false,
        }
    }

    /// Exact area of the part of the box `[x0,x1] x [y0,y1]` inside the body.
    pub fn box_area(&self, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
        match self {
            Shape::Rectangle { origin, width, height } => {
                let w = (x1.min(origin.x + width) - x0.max(origin.x)).max(0.0);
                let h = (y1.min(origin.y + height) - y0.max(origin.y)).max(0.0);
                w * h
            }
            Shape::Annulus {
                center,
                inner_radius,
                outer_radius,
            } => (disc_box_area(center, *outer_radius, x0, x1, y0, y1)
                - disc_box_area(center, *inner_radius, x0, x1, y0, y1))
            .max(0.0),
            Shape::Disc { center, radius } => disc_box_area(center, *radius, x0, x1, y0, y1),
            Shape::Polygon { vertices, holes } => (polygon_box_area(vertices, x0, x1, y0, y1)
                - holes.iter().map(|h| polygon_box_area(h, x0, x1, y0, y1)).sum::<f64>())
            .max(0.0),
        }
    }

    /// The boundary curves with their tags.
    pub fn boundary(&self) -> Vec<(Curve, EdgeTag)> {
        match self {
            Shape::Rectangle { origin, width, height } => {
                let (a, b) = (*origin, origin + P2::new(*width, 0.0));
                let (c, d) = (origin + P2::new(*width, *height), origin + P2::new(0.0, *height));
                let seg = |a: P2, b: P2| Curve::Segment { a, b, body_left: true };
                vec![
                    (seg(a, b), EdgeTag::Bottom),
                    (seg(b, c), EdgeTag::Right),
                    (seg(c, d), EdgeTag::Top),
                    (seg(d, a), EdgeTag::Left),
                ]
            }
            Shape::Annulus {
                center,
                inner_radius,
                outer_radius,
            } => vec![
                (
                    Curve::Circle {
                        center: *center,
                        radius: *outer_radius,
                        hole: false,
                    },
                    EdgeTag::Outer,
                ),
                (
                    Curve::Circle {
                        center: *center,
                        radius: *inner_radius,
                        hole: true,
                    },
                    EdgeTag::Inner,
                ),
            ],
            Shape::Disc { center, radius } => {
                vec![(
                    Curve::Circle {
                        center: *center,
                        radius: *radius,
                        hole: false,
                    },
                    EdgeTag::Outer,
                )]
            }
            Shape::Polygon { vertices, holes } => {
                let mut out = Vec::new();
                let ring = |v: &[P2], tag: EdgeTag, out: &mut Vec<(Curve, EdgeTag)>| {
                    let ccw = signed_area(v) > 0.0;
                    // Outer ring: body on the left when CCW. Hole: body outside, on the right when CCW.
                    let body_left = if tag == EdgeTag::Outer { ccw } else { !ccw };
                    for i in 0..v.len() {
                        out.push((
                            Curve::Segment {
                                a: v[i],
                                b: v[(i + 1) % v.len()],
                                body_left,
                            },
                            tag,
                        ));
                    }
                };
                ring(vertices, EdgeTag::Outer, &mut out);
                for h in holes {
                    ring(h, EdgeTag::Inner, &mut out);
                }
                out
            }
        }
    }

    /// Smallest extent of the body in any direction that matters for
    /// resolution (rectangle side, ring thickness, disc radius, polygon
    /// bounding-box side).
    pub fn smallest_extent(&self) -> f64 {
        match self {
            Shape::Rectangle { width, height, .. } => width.min(*height),
            Shape::Annulus {
                inner_radius,
                outer_radius,
                ..
            } => outer_radius - inner_radius,
            Shape::Disc { radius, .. } => 2.0 * radius,
            Shape::Polygon { .. } => {
                let (lo, hi) = self.bbox();
                (hi.x - lo.x).min(hi.y - lo.y)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn disc_area_from_boxes_sums_to_pi_r_squared() {
        let c = P2::new(0.1, -0.2);
        let r = 1.3;
        let n = 17;
        let h = 2.0 * r / n as f64;
        let mut total = 0.0;
        for i in 0..n + 2 {
            for j in 0..n + 2 {
                let x0 = c.x - r - h * 0.5 + i as f64 * h;
                let y0 = c.y - r - h * 0.5 + j as f64 * h;
                total += disc_box_area(&c, r, x0, x0 + h, y0, y0 + h);
            }
        }
        let exact = std::f64::consts::PI * r * r;
        assert!((total - exact).abs() < 1e-13 * exact, "{total} vs {exact}");
    }

    #[test]
    fn disc_box_area_matches_quarter_and_full_cases() {
        let c = P2::zeros();
        let q = disc_box_area(&c, 1.0, 0.0, 2.0, 0.0, 2.0);
        assert!((q - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
        let inner = disc_box_area(&c, 1.0, -0.5, 0.5, -0.5, 0.5);
        assert!((inner - 1.0).abs() < 1e-15);
    }

    #[test]
    fn polygon_with_hole_box_area_is_exact() {
        let sq = |a: f64, b: f64| vec![P2::new(a, a), P2::new(b, a), P2::new(b, b), P2::new(a, b)];
        let s = Shape::Polygon {
            vertices: sq(0.0, 2.0),
            holes: vec![sq(0.5, 1.5)],
        };
        assert!((s.box_area(-1.0, 3.0, -1.0, 3.0) - 3.0).abs() < 1e-14);
        assert!((s.box_area(0.0, 1.0, 0.0, 1.0) - 0.75).abs() < 1e-14);
        assert!(!s.contains(&P2::new(1.0, 1.0), 0.0));
        assert!(s.contains(&P2::new(0.2, 1.0), 0.0));
    }

    #[test]
    fn self_intersection_is_detected() {
        let bow = vec![
            P2::new(0.0, 0.0),
            P2::new(1.0, 1.0),
            P2::new(1.0, 0.0),
            P2::new(0.0, 1.0),
        ];
        assert!(self_intersects(&bow));
        let sq = vec![
            P2::new(0.0, 0.0),
            P2::new(1.0, 0.0),
            P2::new(1.0, 1.0),
            P2::new(0.0, 1.0),
        ];
        assert!(!self_intersects(&sq));
    }
}
