//! The pictures a run and a sweep write (PNG and SVG, drawn with plotters
//! through [`super::plot`]): the final state coloured by fragment or by a
//! field with the crack pieces, a 3D body's view, the history of energies
//! and fracture, the cumulative fragment size distribution with its
//! Rayleigh and Weibull fits, and a sweep's mean size and count against
//! the varied parameter with the analytic laws.

use super::plot::{
    anchored_text, chart, label, legend, legend_origin, line, render, rgb, text, Drawn, Figure, Frame, HPos, Picture,
    PictureError, Rgb, VPos, BLACK, GREY, PALETTE, WHITE,
};
use crate::fragments::{FragmentSummary, Fragmentation};
use crate::model::Model;
use crate::solver::State;
use plotters::coord::Shift;
use plotters::prelude::*;

/// Marks (discs and crack pieces) above which a particle picture is
/// written as PNG only: an SVG of a million discs is no figure for a paper.
pub const SVG_MAX_MARKS: usize = 200_000;

/// Colour of fragment `id` (neighbouring ids differ).
fn fragment_colour(id: usize) -> Rgb {
    PALETTE[(id * 7) % PALETTE.len()]
}

/// Colour of `t` in [0, 1] on a blue-cyan-yellow-red scale.
fn heat(t: f64) -> Rgb {
    const STOPS: [Rgb; 5] = [
        [48, 18, 140],
        [33, 145, 220],
        [60, 200, 120],
        [250, 200, 40],
        [200, 30, 30],
    ];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (STOPS.len() - 1) as f64;
    let k = (x.floor() as usize).min(STOPS.len() - 2);
    let f = x - k as f64;
    let mix = |a: u8, b: u8| (a as f64 + (b as f64 - a as f64) * f).round() as u8;
    [
        mix(STOPS[k][0], STOPS[k + 1][0]),
        mix(STOPS[k][1], STOPS[k + 1][1]),
        mix(STOPS[k][2], STOPS[k + 1][2]),
    ]
}

/// The smallest and largest finite value of `v` (a unit range if they
/// coincide or there is none).
fn finite_range(v: &[f64]) -> (f64, f64) {
    let lo = v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::INFINITY, f64::min);
    let hi = v
        .iter()
        .copied()
        .filter(|x| x.is_finite())
        .fold(f64::NEG_INFINITY, f64::max);
    if !lo.is_finite() {
        (0.0, 1.0)
    } else if hi > lo {
        (lo, hi)
    } else {
        (lo, lo + 1.0)
    }
}

/// Margin around a particle drawing (pixels).
const MARGIN: f64 = 60.0;
/// Side of a particle drawing's square area (pixels).
const SIDE: u32 = 900;
/// Height of the colour bar's strip below a particle drawing (pixels).
const BAR_STRIP: u32 = 70;

/// Maps body coordinates into a `SIDE x SIDE` drawing: the points' frame,
/// scaled to fit inside the margin and centred.
#[derive(Debug, Clone, Copy)]
struct View {
    lo: (f64, f64),
    hi: (f64, f64),
    /// The frame's larger side (m).
    span: f64,
    /// Pixels per metre.
    scale: f64,
}

impl View {
    fn of(pos: impl Iterator<Item = (f64, f64)>) -> View {
        let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
        for p in pos {
            lo = (lo.0.min(p.0), lo.1.min(p.1));
            hi = (hi.0.max(p.0), hi.1.max(p.1));
        }
        let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-30);
        View {
            lo,
            hi,
            span,
            scale: (SIDE as f64 - 2.0 * MARGIN) / span,
        }
    }

    /// The pixel of `(x, y)`.
    fn px(&self, x: f64, y: f64) -> (f64, f64) {
        let s = SIDE as f64;
        (
            MARGIN + (x - self.lo.0) * self.scale + 0.5 * (s - 2.0 * MARGIN - (self.hi.0 - self.lo.0) * self.scale),
            s - MARGIN - (y - self.lo.1) * self.scale - 0.5 * (s - 2.0 * MARGIN - (self.hi.1 - self.lo.1) * self.scale),
        )
    }
}

fn round(p: (f64, f64)) -> (i32, i32) {
    (p.0.round() as i32, p.1.round() as i32)
}

/// A filled disc of radius `r` pixels (at least one pixel).
fn disc<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, p: (f64, f64), r: f64, colour: Rgb) -> Drawn<DB> {
    root.draw(&Circle::new(round(p), r.max(1.0), rgb(colour).filled()))
}

/// The colour bar below a particle drawing: `name` above it, `lo` and `hi`
/// at its ends; blue at x = 250, red at x = 650, rows 920 to 934.
fn colour_bar<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, name: &str, lo: f64, hi: f64) -> Drawn<DB> {
    let (x0, x1, y0, y1) = (250, 650, SIDE as i32 + 20, SIDE as i32 + 34);
    for x in x0..=x1 {
        let t = (x - x0) as f64 / (x1 - x0) as f64;
        root.draw(&Rectangle::new([(x, y0), (x + 1, y1)], rgb(heat(t)).filled()))?;
    }
    anchored_text(
        root,
        ((x0 + x1) / 2, y0 - 20),
        name,
        (14.0, BLACK),
        (HPos::Center, VPos::Top),
    )?;
    anchored_text(
        root,
        (x0 - 8, (y0 + y1) / 2),
        &label(lo),
        (14.0, BLACK),
        (HPos::Right, VPos::Center),
    )?;
    text(root, x1 + 8, y0 - 2, &label(hi), 14.0, BLACK)
}

/// The title, the line below it and a scale bar of a particle drawing.
fn titles_and_scale<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    sub: &str,
    view: &View,
) -> Drawn<DB> {
    text(root, 20, 12, title, 22.0, BLACK)?;
    text(root, 20, 40, sub, 15.0, BLACK)?;
    let bar = 0.2 * view.span;
    let (x0, y0) = (20, SIDE as i32 - 25);
    line(root, (x0, y0), (x0 + (bar * view.scale).round() as i32, y0), 2, BLACK)?;
    text(root, x0, y0 - 20, &format!("{} m", label(bar)), 14.0, BLACK)
}

/// A crack piece as drawn: its ends (m, displaced with its particle), its
/// colour and width; black fully open, grey opening.
type Piece = ((f64, f64), (f64, f64), Rgb, u32);

/// The final state of a 2D run (see [`final_state`]).
struct FinalState<'a> {
    pos: Vec<(f64, f64)>,
    colours: Vec<Rgb>,
    pieces: Vec<Piece>,
    driven: Vec<usize>,
    notches: Vec<((f64, f64), (f64, f64))>,
    bar: Option<(&'a str, f64, f64)>,
    view: View,
    spacing: f64,
    ring: bool,
    title: &'a str,
    sub: String,
}

impl FinalState<'_> {
    /// Particles and crack pieces through `to_px` with disc radius `r`;
    /// with `clip`, only what falls inside that square (pixels).
    fn particles_and_pieces<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
        to_px: &dyn Fn(f64, f64) -> (f64, f64),
        r: f64,
        clip: Option<(f64, f64)>,
    ) -> Drawn<DB> {
        let inside =
            |p: (f64, f64)| clip.is_none_or(|(a, b)| p.0 >= a + r && p.0 <= b - r && p.1 >= a + r && p.1 <= b - r);
        for (i, p) in self.pos.iter().enumerate() {
            let q = to_px(p.0, p.1);
            if inside(q) {
                disc(root, q, r, self.colours[i])?;
            }
        }
        for &(a, b, colour, width) in &self.pieces {
            let (pa, pb) = (to_px(a.0, a.1), to_px(b.0, b.1));
            if inside(pa) && inside(pb) {
                line(root, round(pa), round(pb), width, colour)?;
            }
        }
        Ok(())
    }
}

impl Figure for FinalState<'_> {
    fn size(&self) -> (u32, u32) {
        (SIDE, if self.bar.is_some() { SIDE + BAR_STRIP } else { SIDE })
    }

    fn with_svg(&self) -> bool {
        self.pos.len() + self.pieces.len() <= SVG_MAX_MARKS
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let view = self.view;
        let r = (0.45 * self.spacing * view.scale).clamp(0.6, 6.0);
        self.particles_and_pieces(root, &|x, y| view.px(x, y), r, None)?;
        // Particles a boundary condition drives: ringed (a black dot).
        for &i in &self.driven {
            disc(root, view.px(self.pos[i].0, self.pos[i].1), 0.5 * r, BLACK)?;
        }
        // Notches, in the reference configuration: red.
        for &(a, b) in &self.notches {
            line(
                root,
                round(view.px(a.0, a.1)),
                round(view.px(b.0, b.1)),
                2,
                [220, 20, 20],
            )?;
        }
        if let Some((name, lo, hi)) = self.bar {
            colour_bar(root, name, lo, hi)?;
        }
        // A thin ring is hard to read whole: its top arc magnified in the middle.
        if self.ring {
            let top = self.pos.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
            let cx = 0.5 * (view.lo.0 + view.hi.0);
            let half = view.span / 24.0;
            let (box_lo, box_hi) = (250.0, 650.0);
            let zoom = (box_hi - box_lo) / (2.0 * half);
            let window = (cx - half, top + 0.4 * half);
            let inset = |x: f64, y: f64| (box_lo + (x - window.0) * zoom, box_lo + (window.1 - y) * zoom);
            let corners = [(box_lo as i32, box_lo as i32), (box_hi as i32, box_hi as i32)];
            root.draw(&Rectangle::new(corners, rgb(WHITE).filled()))?;
            let ri = (0.45 * self.spacing * zoom).clamp(0.6, 8.0);
            self.particles_and_pieces(root, &inset, ri, Some((box_lo, box_hi)))?;
            root.draw(&Rectangle::new(corners, rgb(BLACK)))?;
            let caption = format!("top arc, x{:.0} ({} m wide)", zoom / view.scale, label(2.0 * half));
            text(root, box_lo as i32, box_hi as i32 + 6, &caption, 14.0, BLACK)?;
        }
        titles_and_scale(root, self.title, &self.sub, &view)
    }
}

/// The final state: particles at their deformed positions coloured by
/// fragment (debris grey) or, with `field` (values per particle and their
/// name), by that field with a colour bar; fully open crack pieces black,
/// others grey; notches red, particles with a prescribed velocity or a
/// load marked. Without cracks the displacements are magnified so that the
/// largest is 5 % of the body, as the title says.
pub fn final_state(
    model: &Model<2>,
    s: &State<2>,
    frag: &Fragmentation,
    min_particles: usize,
    field: Option<&(Vec<f64>, &str)>,
    title: &str,
) -> Result<Picture, PictureError> {
    let shown = s.cracks.displayed(&s.u, &model.particles.position);
    let body = View::of(model.particles.position.iter().map(|x| (x.x, x.y))).span;
    let umax = shown.iter().map(|u| u.norm()).fold(0.0, f64::max);
    let magnify = if model.fracture.is_none() && umax > 0.0 && umax < 0.05 * body {
        0.05 * body / umax
    } else {
        1.0
    };
    let pos: Vec<(f64, f64)> = model
        .particles
        .position
        .iter()
        .zip(&shown)
        .map(|(x, u)| (x.x + magnify * u.x, x.y + magnify * u.y))
        .collect();
    let big: Vec<bool> = frag.fragments.iter().map(|f| f.particles >= min_particles).collect();
    let range = field.map(|(v, _)| finite_range(v));
    let colours: Vec<Rgb> = (0..pos.len())
        .map(|i| match (field, range) {
            (Some((v, _)), Some((lo, hi))) => heat((v[i] - lo) / (hi - lo)),
            _ => {
                let k = frag.of_particle[i];
                if big[k] {
                    fragment_colour(k)
                } else {
                    GREY
                }
            }
        })
        .collect();
    let mut pieces = Vec::new();
    if let Some(f) = &model.fracture {
        for p in &s.cracks.points {
            // Each piece moves with the particle that owns its line.
            let owner = s.cracks.list[p.crack as usize].particle as usize;
            let u = shown[owner];
            let [a, b] = p.piece;
            let ends = ((a.x + u.x, a.y + u.y), (b.x + u.x, b.y + u.y));
            if p.is_open(&f.law) {
                pieces.push((ends.0, ends.1, BLACK, 2));
            } else if p.delta_max > 0.0 {
                pieces.push((ends.0, ends.1, [110, 110, 110], 1));
            }
        }
    }
    let driven: std::collections::BTreeSet<usize> = model
        .prescribed
        .iter()
        .map(|p| p.particle as usize)
        .chain(model.loads.iter().map(|l| l.particle as usize))
        .collect();
    let n = big.iter().filter(|b| **b).count();
    let shown_by = match field {
        Some((_, name)) => format!("coloured by {name}"),
        None => format!("{n} fragments (>= {min_particles} particles)"),
    };
    let sub = if model.fracture.is_some() {
        format!(
            "t = {} s, {shown_by}; black: fully open crack pieces, grey: opening",
            label(s.time)
        )
    } else if magnify > 1.0 {
        format!(
            "t = {} s, {shown_by}; displacements x {}",
            label(s.time),
            label(magnify)
        )
    } else {
        format!("t = {} s, {shown_by}", label(s.time))
    };
    let figure = FinalState {
        view: View::of(pos.iter().copied()),
        pos,
        colours,
        pieces,
        driven: driven.into_iter().collect(),
        notches: model
            .notches
            .iter()
            .map(|n| ((n.from.x, n.from.y), (n.to.x, n.to.y)))
            .collect(),
        bar: field.zip(range).map(|((_, name), (lo, hi))| (*name, lo, hi)),
        spacing: model.spacing,
        ring: matches!(model.shape, crate::geometry::Shape::Annulus { .. }),
        title,
        sub,
    };
    render(&figure)
}

/// A 3D body's final state (see [`solid_view`]).
struct SolidView<'a> {
    /// (horizontal, vertical) of each particle, drawn in this order.
    view: Vec<(f64, f64)>,
    colours: Vec<Rgb>,
    frame: View,
    spacing: f64,
    bar: (&'a str, f64, f64),
    title: &'a str,
    sub: String,
}

impl Figure for SolidView<'_> {
    fn size(&self) -> (u32, u32) {
        (SIDE, SIDE + BAR_STRIP)
    }

    fn with_svg(&self) -> bool {
        self.view.len() <= SVG_MAX_MARKS
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let r = (0.45 * self.spacing * self.frame.scale).clamp(0.6, 6.0);
        for (p, c) in self.view.iter().zip(&self.colours) {
            disc(root, self.frame.px(p.0, p.1), r, *c)?;
        }
        colour_bar(root, self.bar.0, self.bar.1, self.bar.2)?;
        titles_and_scale(root, self.title, &self.sub, &self.frame)
    }
}

/// The picture of a 3D body's final state, its particles coloured by
/// `values` (named `name`): a tube unrolled (arc length at the mean radius
/// against the axial position, outer particles in front), a spherical shell
/// as a map (longitude against latitude, times the mean radius), any other
/// body seen along -z (orthographic, the nearest particles in front); in
/// the reference configuration.
pub fn solid_view(
    model: &Model<3>,
    s: &State<3>,
    values: &[f64],
    name: &str,
    title: &str,
) -> Result<Picture, PictureError> {
    use crate::geometry::Solid;
    // (horizontal, vertical, depth) of each particle; larger depth in front.
    let (view, axes): (Vec<(f64, f64, f64)>, &str) = match model.shape {
        Solid::Tube {
            center,
            inner_radius,
            outer_radius,
            axis,
            ..
        } => {
            let (i, j) = ((axis + 1) % 3, (axis + 2) % 3);
            let r = 0.5 * (inner_radius + outer_radius);
            let v = model
                .particles
                .position
                .iter()
                .map(|x| {
                    let d = x - center;
                    (d[j].atan2(d[i]) * r, d[axis], (d[i] * d[i] + d[j] * d[j]).sqrt())
                })
                .collect();
            (
                v,
                "unrolled: arc length at the mean radius (m) against the axial position (m)",
            )
        }
        Solid::SphericalShell {
            center,
            inner_radius,
            outer_radius,
        } => {
            let r = 0.5 * (inner_radius + outer_radius);
            let v = model
                .particles
                .position
                .iter()
                .map(|x| {
                    let d = x - center;
                    let rho = d.norm();
                    (d.y.atan2(d.x) * r, (d.z / rho).clamp(-1.0, 1.0).asin() * r, rho)
                })
                .collect();
            (v, "map: longitude against latitude, times the mean radius (m)")
        }
        _ => (
            model.particles.position.iter().map(|x| (x.x, x.y, x.z)).collect(),
            "seen along -z: x (m) against y (m)",
        ),
    };
    let mut order: Vec<usize> = (0..view.len()).collect();
    order.sort_by(|&a, &b| view[a].2.total_cmp(&view[b].2).then(a.cmp(&b)));
    let (vlo, vhi) = finite_range(values);
    let figure = SolidView {
        frame: View::of(view.iter().map(|p| (p.0, p.1))),
        view: order.iter().map(|&i| (view[i].0, view[i].1)).collect(),
        colours: order
            .iter()
            .map(|&i| heat((values.get(i).copied().unwrap_or(vlo) - vlo) / (vhi - vlo)))
            .collect(),
        spacing: model.spacing,
        bar: (name, vlo, vhi),
        title,
        sub: format!("t = {} s, coloured by {name}; {axes}", label(s.time)),
    };
    render(&figure)
}

/// Why a size distribution cannot be fitted with meaning: fewer than 20
/// fragments, or one holding most of the mass; `None` when it can.
pub fn too_few_for_a_fit(f: &FragmentSummary) -> Option<String> {
    if f.count_min_particles < 20 {
        Some(format!(
            "only {} fragments: too few for a meaningful size distribution or fit (at least about 20)",
            f.count_min_particles
        ))
    } else if f.largest_mass_fraction > 0.5 {
        Some(format!(
            "one fragment holds {:.0} % of the mass: the body has not fragmented, a size distribution means little",
            100.0 * f.largest_mass_fraction
        ))
    } else {
        None
    }
}

/// A curve with its colour and legend text.
type Labelled<'a> = (Rgb, &'a str, Vec<(f64, f64)>);

/// Draws `pts` as a line in `colour` on a chart, leaving out the points
/// the chart cannot show (`keep` false: off a log axis, not finite).
fn curve<DB, X, Y>(
    c: &mut super::plot::Chart<'_, DB, X, Y>,
    pts: &[(f64, f64)],
    colour: Rgb,
    keep: impl Fn(f64, f64) -> bool,
) -> Drawn<DB>
where
    DB: DrawingBackend,
    X: plotters::coord::ranged1d::Ranged<ValueType = f64>,
    Y: plotters::coord::ranged1d::Ranged<ValueType = f64>,
{
    let shown: Vec<(f64, f64)> = pts.iter().copied().filter(|p| keep(p.0, p.1)).collect();
    c.draw_series(LineSeries::new(shown, rgb(colour).stroke_width(2)))?;
    Ok(())
}

fn finite(x: f64, y: f64) -> bool {
    x.is_finite() && y.is_finite()
}

fn positive(x: f64, y: f64) -> bool {
    finite(x, y) && x > 0.0 && y > 0.0
}

/// The cumulative size distribution (see [`size_distribution`]).
struct Sizes<'a> {
    /// (size, mass) of each fragment, by size.
    xs: Vec<(f64, f64)>,
    fits: crate::fragments::SizeFits,
    what: &'a str,
    title: &'a str,
    warning: Option<String>,
}

/// The size distribution's plot area.
const SIZES_FRAME: Frame = Frame {
    left: 100,
    top: 100,
    right: 770,
    bottom: 470,
};

impl Figure for Sizes<'_> {
    fn size(&self) -> (u32, u32) {
        (800, 660)
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let xs = &self.xs;
        let n = xs.len() as f64;
        let mass: f64 = xs.iter().map(|x| x.1).sum();
        let (lo, hi) = (xs[0].0 / 1.5, xs[xs.len() - 1].0 * 1.5);
        let mut c = chart(
            root,
            SIZES_FRAME,
            (lo..hi).log_scale(),
            0.0..1.0,
            self.title,
            self.what,
            "cumulative fraction",
        )?;
        let grid: Vec<f64> = (0..=200).map(|k| lo * (hi / lo).powf(k as f64 / 200.0)).collect();
        let fits = &self.fits;
        let ray: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.rayleigh(s))).collect();
        let wei: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.weibull(s))).collect();
        curve(&mut c, &ray, PALETTE[3], positive)?;
        curve(&mut c, &wei, PALETTE[2], positive)?;
        let (mut by_number, mut by_mass) = (vec![(lo, 0.0)], vec![(lo, 0.0)]);
        let mut acc = 0.0;
        for (i, &(x, m)) in xs.iter().enumerate() {
            by_number.push((x, i as f64 / n));
            by_number.push((x, (i + 1) as f64 / n));
            by_mass.push((x, acc / mass));
            acc += m;
            by_mass.push((x, acc / mass));
        }
        by_number.push((hi, 1.0));
        by_mass.push((hi, 1.0));
        curve(&mut c, &by_number, PALETTE[0], finite)?;
        curve(&mut c, &by_mass, PALETTE[1], finite)?;
        let e = format!("simulated, by number ({} fragments)", xs.len());
        let r = format!(
            "Rayleigh sigma {} m (KS {:.3})",
            label(fits.rayleigh_sigma),
            fits.rayleigh_ks
        );
        let w = format!(
            "Weibull shape {:.2}, scale {} m (KS {:.3})",
            fits.weibull_shape,
            label(fits.weibull_scale),
            fits.weibull_ks
        );
        let (x0, y0) = legend_origin(SIZES_FRAME);
        legend(
            root,
            x0,
            y0,
            &[
                (PALETTE[0], e.as_str()),
                (PALETTE[1], "simulated, by mass"),
                (PALETTE[3], r.as_str()),
                (PALETTE[2], w.as_str()),
            ],
        )?;
        if let Some(warning) = &self.warning {
            text(
                root,
                SIZES_FRAME.left,
                30,
                &format!("warning: {warning}"),
                16.0,
                WARNING,
            )?;
        }
        Ok(())
    }
}

/// The colour of a warning in a picture.
pub const WARNING: Rgb = [200, 0, 0];

/// The cumulative distribution of fragment sizes (arc lengths for a ring)
/// on a logarithmic size axis, by number and by mass, with the Rayleigh
/// and Weibull fits (of the number distribution) and, with too few
/// fragments, a warning in the picture; `None` without at least 3
/// fragments.
pub fn size_distribution(f: &FragmentSummary, title: &str) -> Option<Result<Picture, PictureError>> {
    let fits = f.size_fits?;
    let sizes: Vec<f64> = f.arc_lengths.clone().unwrap_or_else(|| f.sizes.clone());
    let mut xs: Vec<(f64, f64)> = sizes
        .iter()
        .zip(&f.masses)
        .filter(|(x, _)| **x > 0.0)
        .map(|(x, m)| (*x, *m))
        .collect();
    xs.sort_by(|a, b| a.0.total_cmp(&b.0));
    if xs.is_empty() {
        return None;
    }
    let what = if f.arc_lengths.is_some() {
        "fragment arc length (m)"
    } else {
        "fragment equivalent diameter (m)"
    };
    Some(render(&Sizes {
        xs,
        fits,
        what,
        title,
        warning: too_few_for_a_fit(f),
    }))
}

/// The history of a run (see [`history`]).
struct History<'a> {
    energies: Vec<Labelled<'a>>,
    /// Fragments and cracked particles, with fracture.
    fracture: Option<[Labelled<'a>; 2]>,
    t_end: f64,
    title: &'a str,
}

/// The energy panel's plot area in `history.png`.
const ENERGY_FRAME: Frame = Frame {
    left: 110,
    top: 60,
    right: 960,
    bottom: 360,
};
/// The fracture panel's plot area in `history.png`.
const FRACTURE_FRAME: Frame = Frame {
    left: 110,
    top: 560,
    right: 960,
    bottom: 790,
};

impl Figure for History<'_> {
    fn size(&self) -> (u32, u32) {
        (1000, if self.fracture.is_some() { 900 } else { 520 })
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        let ys = self.energies.iter().flat_map(|c| c.2.iter().map(|p| p.1));
        let (ylo, yhi) = ys.fold((0.0f64, 0.0f64), |a, y| (a.0.min(y), a.1.max(y)));
        let yhi = if yhi > ylo { yhi * 1.05 } else { ylo + 1.0 };
        let t_end = self.t_end.max(1e-300);
        let title = format!("{}: energies", self.title);
        let mut c = chart(
            root,
            ENERGY_FRAME,
            0.0..t_end,
            ylo..yhi,
            &title,
            "time (s)",
            "energy (J per m)",
        )?;
        for (colour, _, pts) in &self.energies {
            curve(&mut c, pts, *colour, finite)?;
        }
        let entries: Vec<(Rgb, &str)> = self.energies.iter().map(|c| (c.0, c.1)).collect();
        let (x0, y0) = legend_origin(ENERGY_FRAME);
        legend(root, x0, y0, &entries)?;
        if let Some(series) = &self.fracture {
            let top = series.iter().flat_map(|s| s.2.iter().map(|p| p.1)).fold(1.0, f64::max);
            let mut c = chart(
                root,
                FRACTURE_FRAME,
                0.0..t_end,
                0.0..top * 1.05,
                "fracture",
                "time (s)",
                "count",
            )?;
            for (colour, _, pts) in series {
                curve(&mut c, pts, *colour, finite)?;
            }
            let entries: Vec<(Rgb, &str)> = series.iter().map(|c| (c.0, c.1)).collect();
            let (x0, y0) = legend_origin(FRACTURE_FRAME);
            legend(root, x0, y0, &entries)?;
        }
        Ok(())
    }
}

/// `history.png` from the text of `history.csv`: the energies against
/// time and, with fracture, the fragments and cracked particles; `None`
/// with fewer than two rows.
pub fn history(csv: &str, fracture: bool, title: &str) -> Option<Result<Picture, PictureError>> {
    let mut lines = csv.lines();
    let head: Vec<&str> = lines.next()?.split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|x| x.parse().unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
        })
        .filter(|r| r.len() == head.len())
        .collect();
    if rows.len() < 2 {
        return None;
    }
    let col = |name: &str| head.iter().position(|h| *h == name);
    let series = |name: &str| -> Vec<(f64, f64)> {
        match (col("time"), col(name)) {
            (Some(t), Some(k)) => rows.iter().map(|r| (r[t], r[k])).filter(|p| p.1.is_finite()).collect(),
            _ => Vec::new(),
        }
    };
    let t_end = rows
        .iter()
        .filter_map(|r| col("time").map(|t| r[t]))
        .fold(0.0, f64::max);
    let energies = ["kinetic", "strain", "dissipated", "external_work", "total"];
    let figure = History {
        energies: energies
            .iter()
            .enumerate()
            .map(|(k, n)| (PALETTE[k], *n, series(n)))
            .collect(),
        fracture: fracture.then(|| {
            [
                (PALETTE[0], "fragments (pieces of any size)", series("fragments")),
                (PALETTE[3], "cracked particles", series("cracked_particles")),
            ]
        }),
        t_end,
        title,
    };
    Some(render(&figure))
}

/// One series of a sweep plot: points `(x, mean, low, high)`.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// Points.
    pub points: Vec<(f64, f64, f64, f64)>,
}

/// A law drawn as a curve.
pub struct Curve {
    /// Legend text.
    pub name: String,
    /// Points `(x, y)`.
    pub points: Vec<(f64, f64)>,
}

fn range(vals: impl Iterator<Item = f64>, log: bool) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && (!log || *v > 0.0)) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    if log {
        if hi <= lo * 1.0001 {
            (lo / 2.0, hi * 2.0)
        } else {
            (lo / 1.3, hi * 1.3)
        }
    } else if hi <= lo {
        (lo - 1.0, hi + 1.0)
    } else {
        let pad = 0.08 * (hi - lo);
        (lo - pad, hi + pad)
    }
}

/// The laws' colours: none a series', nor black (axes and text).
const LAW_COLOURS: [Rgb; 5] = [PALETTE[3], PALETTE[4], PALETTE[5], PALETTE[6], [0, 0, 128]];
/// The simulated series' colours (palette indices).
const SERIES_COLOURS: [usize; 6] = [0, 1, 2, 9, 8, 7];

/// One panel of the sweep picture (see [`sweep`]).
struct Panel<'a> {
    frame: Frame,
    title: &'a str,
    y_title: &'a str,
    series: &'a [Series],
    laws: &'a [Curve],
}

impl Panel<'_> {
    /// The x and y ranges of what the panel shows.
    fn ranges(&self, log: bool) -> ((f64, f64), (f64, f64)) {
        let xs = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(self.laws.iter().flat_map(|l| l.points.iter().map(|p| p.0)));
        let ys = self
            .series
            .iter()
            .flat_map(|s| s.points.iter().flat_map(|p| [p.1, p.2, p.3]))
            .chain(self.laws.iter().flat_map(|l| l.points.iter().map(|p| p.1)));
        (range(xs, log), range(ys, log))
    }

    /// Laws as curves, each its own colour, simulated series as markers with
    /// their intervals, and the legend below the frame (no curve runs across it).
    fn draw_on<DB, X, Y>(
        &self,
        root: &DrawingArea<DB, Shift>,
        x: X,
        y: Y,
        x_title: &str,
        keep: fn(f64, f64) -> bool,
    ) -> Drawn<DB>
    where
        DB: DrawingBackend,
        X: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        Y: plotters::coord::ranged1d::AsRangedCoord<Value = f64>,
        X::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
        Y::CoordDescType: plotters::coord::ranged1d::ValueFormatter<f64>,
    {
        let mut c = chart(root, self.frame, x, y, self.title, x_title, self.y_title)?;
        let mut entries: Vec<(Rgb, &str)> = Vec::new();
        for (k, l) in self.laws.iter().enumerate() {
            let colour = LAW_COLOURS[k % LAW_COLOURS.len()];
            curve(&mut c, &l.points, colour, keep)?;
            entries.push((colour, &l.name));
        }
        for (k, s) in self.series.iter().enumerate() {
            let colour = PALETTE[SERIES_COLOURS[k % SERIES_COLOURS.len()]];
            let style = rgb(colour).stroke_width(2);
            for &(px, py, lo, hi) in s.points.iter().filter(|p| keep(p.0, p.1)) {
                if keep(px, lo) && keep(px, hi) {
                    c.draw_series(std::iter::once(ErrorBar::new_vertical(px, lo, py, hi, style, 10)))?;
                }
                c.draw_series(std::iter::once(Circle::new((px, py), 4.5, rgb(colour).filled())))?;
            }
            entries.push((colour, &s.name));
        }
        let (x0, y0) = legend_origin(self.frame);
        legend(root, x0, y0, &entries)
    }
}

/// The sweep picture (see [`sweep`]).
struct Sweep<'a> {
    panels: [Panel<'a>; 2],
    x_title: &'a str,
    log: bool,
}

/// The sweep picture's two plot areas: mean size, fragment count.
const SWEEP_FRAMES: [Frame; 2] = [
    Frame {
        left: 100,
        top: 80,
        right: 660,
        bottom: 500,
    },
    Frame {
        left: 800,
        top: 80,
        right: 1360,
        bottom: 500,
    },
];

impl Figure for Sweep<'_> {
    fn size(&self) -> (u32, u32) {
        let rows = self
            .panels
            .iter()
            .map(|p| p.series.len() + p.laws.len())
            .max()
            .unwrap_or(0);
        (
            1400,
            (SWEEP_FRAMES[0].bottom + 60 + super::plot::LEGEND_ROW * rows as i32 + 10).max(720) as u32,
        )
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
        for p in &self.panels {
            let ((x0, x1), (y0, y1)) = p.ranges(self.log);
            if self.log {
                p.draw_on(root, (x0..x1).log_scale(), (y0..y1).log_scale(), self.x_title, positive)?;
            } else {
                p.draw_on(root, x0..x1, y0..y1, self.x_title, finite)?;
            }
        }
        Ok(())
    }
}

/// The sweep picture: mean size and fragment count against the varied
/// parameter (log-log when all values are positive), 95 % intervals over
/// seeds as error bars, the laws as curves.
pub fn sweep(
    x_title: &str,
    size: &[Series],
    count: &[Series],
    size_laws: &[Curve],
    count_laws: &[Curve],
    log: bool,
) -> Result<Picture, PictureError> {
    render(&Sweep {
        panels: [
            Panel {
                frame: SWEEP_FRAMES[0],
                title: "Mean fragment size",
                y_title: "mean size (m)",
                series: size,
                laws: size_laws,
            },
            Panel {
                frame: SWEEP_FRAMES[1],
                title: "Fragment count",
                y_title: "fragments",
                series: count,
                laws: count_laws,
            },
        ],
        x_title,
        log,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Width and RGB pixels of a picture's PNG, and its SVG.
    fn pixels(p: Result<Picture, PictureError>) -> (usize, Vec<Rgb>, String) {
        let p = p.expect("drawn");
        let (w, _, px) = super::super::plot::decode_png(&p.png).expect("an RGB PNG");
        (w, px, p.svg.expect("an SVG"))
    }

    /// How many pixels of `px` (width `w`) in rows `ys` and columns `xs` pass `f`.
    fn count(
        px: &[Rgb],
        w: usize,
        ys: std::ops::Range<usize>,
        xs: std::ops::Range<usize>,
        f: impl Fn(Rgb) -> bool,
    ) -> usize {
        ys.flat_map(|y| xs.clone().map(move |x| y * w + x))
            .filter(|&i| f(px[i]))
            .count()
    }

    #[test]
    fn the_history_picture_has_a_fracture_panel_only_with_fracture() {
        let csv = "time,kinetic,strain,external_work,dissipated,total,balance_error,momentum_x,momentum_y,step,dissipated_cohesive,dissipated_damage,cracked_particles,fragments\n\
                   0,1,0,0,0,1,0,0,0,0,0,0,0,1\n1e-6,0.5,0.4,0,0.1,1,0,0,0,10,0.1,0,5,2\n2e-6,0.2,0.6,0,0.2,1,0,0,0,20,0.2,0,9,3\n";
        let (w, px, svg) = pixels(history(csv, true, "t").expect("a picture"));
        assert_eq!((w, px.len() / w), (1000, 900));
        // The kinetic energy's colour in the energy panel, the fragments'
        // in the fracture panel.
        let blue = |c: Rgb| c == PALETTE[0];
        let (e, f) = (ENERGY_FRAME, FRACTURE_FRAME);
        let x = e.left as usize..e.right as usize;
        assert!(count(&px, w, e.top as usize..e.bottom as usize, x.clone(), blue) > 100);
        assert!(count(&px, w, f.top as usize..f.bottom as usize, x, blue) > 100);
        assert!(
            svg.contains("t: energies") && svg.contains("cracked particles"),
            "{svg}"
        );
        let (w, px, _) = pixels(history(csv, false, "t").expect("a picture"));
        assert_eq!((w, px.len() / w), (1000, 520));
        assert!(
            history("time,kinetic\n0,1\n", false, "t").is_none(),
            "one row is no history"
        );
    }

    #[test]
    fn the_size_picture_warns_when_there_are_too_few_fragments() {
        let fragments = |n: usize| {
            let sizes: Vec<f64> = (1..=n).map(|k| 1e-4 * (1.0 + 0.1 * k as f64)).collect();
            FragmentSummary {
                count: n,
                count_min_particles: n,
                mean_equivalent_diameter: 1e-4,
                median_equivalent_diameter: 1e-4,
                largest_mass_fraction: 1.0 / n as f64,
                masses: sizes.iter().map(|s| s * s).collect(),
                size_fits: crate::fragments::SizeFits::of(&sizes),
                sizes,
                mean_arc_length: None,
                median_arc_length: None,
                arc_lengths: None,
            }
        };
        // Red text in the strip above the title.
        let red = |p: Result<Picture, PictureError>| {
            let (w, px, _) = pixels(p);
            count(&px, w, 26..52, 100..770, |c| c[0] > 150 && c[1] < 60 && c[2] < 60)
        };
        let few = fragments(5);
        assert!(too_few_for_a_fit(&few).is_some());
        let n = red(size_distribution(&few, "t").expect("a picture"));
        assert!(n > 50, "no warning in the picture ({n} red pixels)");
        let many = fragments(40);
        assert!(too_few_for_a_fit(&many).is_none());
        let n = red(size_distribution(&many, "t").expect("a picture"));
        assert_eq!(n, 0, "a warning with 40 fragments");
    }

    #[test]
    fn the_sweep_picture_gives_each_law_its_colour_and_keeps_the_legend_off_the_curves() {
        let laws: Vec<Curve> = (0..5)
            .map(|k| Curve {
                name: format!("law {k}"),
                points: vec![(1.0, 1.0 + k as f64), (10.0, 30.0 + k as f64)],
            })
            .collect();
        let series = vec![Series {
            name: "simulated".into(),
            points: vec![(1.0, 2.0, 1.5, 2.5), (10.0, 3.0, 2.5, 3.5)],
        }];
        for log in [true, false] {
            let (w, px, svg) = pixels(sweep("x", &series, &series, &laws, &laws, log));
            assert_eq!(w, 1400);
            let h = px.len() / w;
            assert!(svg.contains("law 4") && svg.contains("Fragment count"));
            let f = SWEEP_FRAMES[0];
            for (k, colour) in LAW_COLOURS.iter().enumerate() {
                assert!(!LAW_COLOURS[..k].contains(colour), "law {k} shares a colour");
                let is = |c: Rgb| c == *colour;
                // Drawn inside the left panel's frame.
                let inside = count(
                    &px,
                    w,
                    f.top as usize..f.bottom as usize,
                    f.left as usize..f.right as usize,
                    is,
                );
                assert!(inside > 50, "law {k}: {inside} pixels of its colour in the frame");
                // Below the frames only as its legend swatch.
                let swatch = |x: usize| {
                    SWEEP_FRAMES
                        .iter()
                        .any(|f| (f.left as usize + 2..=f.left as usize + 26).contains(&x))
                };
                let below = f.bottom as usize + 3;
                let stray = (below..h)
                    .flat_map(|y| (0..w).map(move |x| (x, y)))
                    .filter(|&(x, y)| is(px[y * w + x]) && !swatch(x))
                    .count();
                // ... and there it is (the legend lies below the frame).
                let swatches = (below..h)
                    .flat_map(|y| (0..w).map(move |x| (x, y)))
                    .filter(|&(x, y)| is(px[y * w + x]) && swatch(x))
                    .count();
                assert!(swatches > 20, "law {k} (log {log}): no legend swatch below the frame");
                assert_eq!(
                    stray, 0,
                    "law {k} (log {log}): {stray} pixels below the frame outside the legend swatches"
                );
            }
        }
    }
}
