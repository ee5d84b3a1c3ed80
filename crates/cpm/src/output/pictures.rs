//! The pictures a run and a sweep write (PNG, drawn on [`Canvas`]): the
//! final state coloured by fragment with the crack pieces, the cumulative
//! fragment size distribution with its Rayleigh and Weibull fits, and a
//! sweep's mean size and count against the varied parameter with the
//! analytic laws.

use super::canvas::{label, Axes, Canvas, Rgb, BLACK, GREY, PALETTE, WHITE};
use crate::fragments::{FragmentSummary, Fragmentation};
use crate::model::Model;
use crate::solver::State;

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

/// The final state: particles at their deformed positions coloured by
/// fragment (debris grey) or, with `field` (values per particle and their
/// name), by that field with a colour bar; fully open crack pieces black,
/// others grey; notches red, particles with a prescribed velocity or a
/// load ringed. Without cracks the displacements are magnified so that the
/// largest is 5 % of the body, as the title says.
pub fn final_state(
    model: &Model<2>,
    s: &State<2>,
    frag: &Fragmentation,
    min_particles: usize,
    field: Option<&(Vec<f64>, &str)>,
    title: &str,
) -> Vec<u8> {
    let (w, h) = (900usize, 900usize);
    // With a field, a colour bar below the square drawing area.
    let mut c = Canvas::new(w, if field.is_some() { h + 70 } else { h }, WHITE);
    let shown = s.cracks.displayed(&s.u, &model.particles.position);
    let (mut blo, mut bhi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for x in &model.particles.position {
        blo = (blo.0.min(x.x), blo.1.min(x.y));
        bhi = (bhi.0.max(x.x), bhi.1.max(x.y));
    }
    let body = (bhi.0 - blo.0).max(bhi.1 - blo.1).max(1e-30);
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
    let (lo, hi, span, scale) = frame(pos.iter().copied(), w, h);
    let to_px = |x: f64, y: f64| to_pixels(x, y, lo, hi, scale, w, h);
    let r = (0.45 * model.spacing * scale).clamp(0.6, 6.0);
    let big: Vec<bool> = frag.fragments.iter().map(|f| f.particles >= min_particles).collect();
    let range = field.map(|(v, _)| {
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
        (lo, if hi > lo { hi } else { lo + 1.0 })
    });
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
    draw_particles_and_cracks(&mut c, model, s, &colours, &pos, &shown, &to_px, r, None);
    // Particles a boundary condition drives: ringed in black.
    let driven: std::collections::BTreeSet<usize> = model
        .prescribed
        .iter()
        .map(|p| p.particle as usize)
        .chain(model.loads.iter().map(|l| l.particle as usize))
        .collect();
    for &i in &driven {
        let (x, y) = to_px(pos[i].0, pos[i].1);
        c.disc(x, y, (0.5 * r).max(1.0), BLACK);
    }
    // Notches, in the reference configuration: red.
    for n in &model.notches {
        let (ax, ay) = to_px(n.from.x, n.from.y);
        let (bx, by) = to_px(n.to.x, n.to.y);
        c.line(ax, ay, bx, by, 2.0, [220, 20, 20]);
    }
    if let (Some((_, name)), Some((lo, hi))) = (field, range) {
        colour_bar(&mut c, h as f64, name, lo, hi);
    }
    // A thin ring is hard to read whole: magnify its top arc in the middle.
    if matches!(model.shape, crate::geometry::Shape::Annulus { .. }) {
        let top = pos.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let cx = 0.5 * (lo.0 + hi.0);
        let half = span / 24.0;
        let (box_lo, box_hi) = (250.0, 650.0);
        let zoom = (box_hi - box_lo) / (2.0 * half);
        let window = (cx - half, top - 1.6 * half, cx + half, top + 0.4 * half);
        let inset = |x: f64, y: f64| (box_lo + (x - window.0) * zoom, box_lo + (window.3 - y) * zoom);
        c.rect(box_lo, box_lo, box_hi, box_hi, WHITE);
        let ri = (0.45 * model.spacing * zoom).clamp(0.6, 8.0);
        draw_particles_and_cracks(
            &mut c,
            model,
            s,
            &colours,
            &pos,
            &shown,
            &inset,
            ri,
            Some((box_lo, box_hi)),
        );
        for (a, b, cc, d) in [
            (box_lo, box_lo, box_hi, box_lo),
            (box_lo, box_hi, box_hi, box_hi),
            (box_lo, box_lo, box_lo, box_hi),
            (box_hi, box_lo, box_hi, box_hi),
        ] {
            c.line(a, b, cc, d, 1.0, BLACK);
        }
        c.text(
            box_lo,
            box_hi + 6.0,
            &format!("top arc, x{:.0} ({} m wide)", zoom / scale, label(2.0 * half)),
            1,
            BLACK,
        );
    }
    c.text(20.0, 16.0, title, 2, BLACK);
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
    c.text(20.0, 40.0, &sub, 1, BLACK);
    let bar = 0.2 * span;
    let (x0, y0) = (20.0, h as f64 - 25.0);
    c.line(x0, y0, x0 + bar * scale, y0, 2.0, BLACK);
    c.text(x0, y0 - 14.0, &format!("{} m", label(bar)), 1, BLACK);
    c.png()
}

/// Margin around a drawing (pixels).
const MARGIN: f64 = 60.0;

/// The square frame of the points `pos` in a `w x h` drawing: their lower
/// and upper corners, the larger side (m) and the pixels per metre.
fn frame(pos: impl Iterator<Item = (f64, f64)>, w: usize, h: usize) -> ((f64, f64), (f64, f64), f64, f64) {
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for p in pos {
        lo = (lo.0.min(p.0), lo.1.min(p.1));
        hi = (hi.0.max(p.0), hi.1.max(p.1));
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-30);
    (lo, hi, span, (w.min(h) as f64 - 2.0 * MARGIN) / span)
}

/// The pixel of `(x, y)` in the frame `lo..hi` at `scale`, centred in the drawing.
fn to_pixels(x: f64, y: f64, lo: (f64, f64), hi: (f64, f64), scale: f64, w: usize, h: usize) -> (f64, f64) {
    (
        MARGIN + (x - lo.0) * scale + 0.5 * (w as f64 - 2.0 * MARGIN - (hi.0 - lo.0) * scale),
        h as f64 - MARGIN - (y - lo.1) * scale - 0.5 * (h as f64 - 2.0 * MARGIN - (hi.1 - lo.1) * scale),
    )
}

/// A colour bar below a drawing of height `h` (pixels), labelled at its ends.
fn colour_bar(c: &mut Canvas, h: f64, name: &str, lo: f64, hi: f64) {
    let (x0, x1, y0, y1) = (250.0, 650.0, h + 20.0, h + 34.0);
    for k in 0..=400 {
        let t = k as f64 / 400.0;
        let x = x0 + t * (x1 - x0);
        c.line(x, y0, x, y1, 1.5, heat(t));
    }
    let tw = |t: &str| Canvas::text_width(t, 1) as f64;
    c.text(0.5 * (x0 + x1) - 0.5 * tw(name), y0 - 14.0, name, 1, BLACK);
    c.text(x0 - tw(&label(lo)) - 8.0, y0 + 3.0, &label(lo), 1, BLACK);
    c.text(x1 + 8.0, y0 + 3.0, &label(hi), 1, BLACK);
}

/// The picture of a 3D body's final state, its particles coloured by
/// `values` (named `name`): a tube unrolled (arc length at the mean radius
/// against the axial position, outer particles in front), a spherical shell
/// as a map (longitude against latitude, times the mean radius), any other
/// body seen along -z (orthographic, the nearest particles in front); in
/// the reference configuration.
pub fn solid_view(model: &Model<3>, s: &State<3>, values: &[f64], name: &str, title: &str) -> Vec<u8> {
    use crate::geometry::Solid;
    let (w, h) = (900usize, 900usize);
    let mut c = Canvas::new(w, h + 70, WHITE);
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
    let (lo, hi, span, scale) = frame(view.iter().map(|p| (p.0, p.1)), w, h);
    let to_px = |x: f64, y: f64| to_pixels(x, y, lo, hi, scale, w, h);
    let finite = || values.iter().copied().filter(|x| x.is_finite());
    let vlo = finite().fold(f64::INFINITY, f64::min);
    let vhi = finite().fold(f64::NEG_INFINITY, f64::max);
    let (vlo, vhi) = if vhi > vlo { (vlo, vhi) } else { (vlo, vlo + 1.0) };
    let r = (0.45 * model.spacing * scale).clamp(0.6, 6.0);
    for &i in &order {
        let (x, y) = to_px(view[i].0, view[i].1);
        c.disc(
            x,
            y,
            r,
            heat((values.get(i).copied().unwrap_or(vlo) - vlo) / (vhi - vlo)),
        );
    }
    colour_bar(&mut c, h as f64, name, vlo, vhi);
    c.text(20.0, 16.0, title, 2, BLACK);
    c.text(
        20.0,
        40.0,
        &format!("t = {} s, coloured by {name}; {axes}", label(s.time)),
        1,
        BLACK,
    );
    let bar = 0.2 * span;
    let (x0, y0) = (20.0, h as f64 - 25.0);
    c.line(x0, y0, x0 + bar * scale, y0, 2.0, BLACK);
    c.text(x0, y0 - 14.0, &format!("{} m", label(bar)), 1, BLACK);
    c.png()
}

/// Particles (in their `colours`) and crack pieces through the map
/// `to_px`; with `clip`, only what falls in that square (pixels).
#[allow(clippy::too_many_arguments)]
fn draw_particles_and_cracks(
    c: &mut Canvas,
    model: &Model<2>,
    s: &State<2>,
    colours: &[Rgb],
    pos: &[(f64, f64)],
    shown: &[nalgebra::Vector2<f64>],
    to_px: &dyn Fn(f64, f64) -> (f64, f64),
    r: f64,
    clip: Option<(f64, f64)>,
) {
    let inside = |x: f64, y: f64| clip.is_none_or(|(a, b)| x >= a + r && x <= b - r && y >= a + r && y <= b - r);
    for (i, p) in pos.iter().enumerate() {
        let (x, y) = to_px(p.0, p.1);
        if inside(x, y) {
            c.disc(x, y, r, colours[i]);
        }
    }
    if let Some(f) = &model.fracture {
        for p in &s.cracks.points {
            // Each piece moves with the particle that owns its line.
            let owner = s.cracks.list[p.crack as usize].particle as usize;
            let u = shown[owner];
            let [a, b] = p.piece;
            let (ax, ay) = to_px(a.x + u.x, a.y + u.y);
            let (bx, by) = to_px(b.x + u.x, b.y + u.y);
            if !(inside(ax, ay) && inside(bx, by)) {
                continue;
            }
            if p.is_open(&f.law) {
                c.line(ax, ay, bx, by, 1.5, BLACK);
            } else if p.delta_max > 0.0 {
                c.line(ax, ay, bx, by, 1.0, [110, 110, 110]);
            }
        }
    }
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

/// The cumulative distribution of fragment sizes (arc lengths for a ring)
/// on a logarithmic size axis, by number and by mass, with the Rayleigh
/// and Weibull fits (of the number distribution) and, with too few
/// fragments, a warning in the picture; `None` without at least 3
/// fragments.
pub fn size_distribution(f: &FragmentSummary, title: &str) -> Option<Vec<u8>> {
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
    let n = xs.len() as f64;
    let mass: f64 = xs.iter().map(|x| x.1).sum();
    let what = if f.arc_lengths.is_some() {
        "fragment arc length (m)"
    } else {
        "fragment equivalent diameter (m)"
    };
    let mut c = Canvas::new(800, 600, WHITE);
    let (lo, hi) = (xs[0].0 / 1.5, xs[xs.len() - 1].0 * 1.5);
    let ax = Axes {
        frame: [90.0, 70.0, 770.0, 470.0],
        x: (lo, hi),
        y: (0.0, 1.0),
        log_x: true,
        log_y: false,
    };
    ax.draw(&mut c, title, what, "cumulative fraction");
    let grid: Vec<f64> = (0..=200).map(|k| lo * (hi / lo).powf(k as f64 / 200.0)).collect();
    let ray: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.rayleigh(s))).collect();
    let wei: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.weibull(s))).collect();
    ax.curve(&mut c, &ray, 2.0, PALETTE[3]);
    ax.curve(&mut c, &wei, 2.0, PALETTE[2]);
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
    ax.curve(&mut c, &by_number, 2.0, PALETTE[0]);
    ax.curve(&mut c, &by_mass, 2.0, PALETTE[1]);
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
    let legend = [
        (PALETTE[0], e.as_str()),
        (PALETTE[1], "simulated, by mass"),
        (PALETTE[3], r.as_str()),
        (PALETTE[2], w.as_str()),
    ];
    ax.legend_below(&mut c, &legend);
    if let Some(warning) = too_few_for_a_fit(f) {
        c.text(90.0, 44.0, &format!("warning: {warning}"), 1, [200, 0, 0]);
    }
    Some(c.png())
}

/// A curve with its colour and legend text.
type Labelled<'a> = (Rgb, &'a str, Vec<(f64, f64)>);

/// `history.png` from the text of `history.csv`: the energies against
/// time and, with fracture, the fragments and cracked particles; `None`
/// with fewer than two rows.
pub fn history(csv: &str, fracture: bool, title: &str) -> Option<Vec<u8>> {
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
    let (w, height) = (1000usize, if fracture { 900usize } else { 520 });
    let mut c = Canvas::new(w, height, WHITE);
    let energies = ["kinetic", "strain", "dissipated", "external_work", "total"];
    let curves: Vec<Labelled> = energies
        .iter()
        .enumerate()
        .map(|(k, n)| (PALETTE[k], *n, series(n)))
        .collect();
    let ys = curves.iter().flat_map(|c| c.2.iter().map(|p| p.1));
    let (ylo, yhi) = ys.fold((0.0f64, 0.0f64), |a, y| (a.0.min(y), a.1.max(y)));
    let ax = Axes {
        frame: [100.0, 60.0, 960.0, 380.0],
        x: (0.0, t_end.max(1e-300)),
        y: (ylo, if yhi > ylo { yhi * 1.05 } else { ylo + 1.0 }),
        log_x: false,
        log_y: false,
    };
    ax.draw(&mut c, &format!("{title}: energies"), "time (s)", "energy (J per m)");
    for (colour, _, pts) in &curves {
        ax.curve(&mut c, pts, 2.0, *colour);
    }
    let legend: Vec<(Rgb, &str)> = curves.iter().map(|c| (c.0, c.1)).collect();
    ax.legend_below(&mut c, &legend);
    if fracture {
        let pieces = series("fragments");
        let cracked = series("cracked_particles");
        let top = pieces.iter().chain(&cracked).map(|p| p.1).fold(1.0, f64::max);
        let ax2 = Axes {
            frame: [100.0, 560.0, 960.0, 800.0],
            x: (0.0, t_end.max(1e-300)),
            y: (0.0, top * 1.05),
            log_x: false,
            log_y: false,
        };
        ax2.draw(&mut c, "fracture", "time (s)", "count");
        ax2.curve(&mut c, &pieces, 2.0, PALETTE[0]);
        ax2.curve(&mut c, &cracked, 2.0, PALETTE[3]);
        ax2.legend_below(
            &mut c,
            &[
                (PALETTE[0], "fragments (pieces of any size)"),
                (PALETTE[3], "cracked particles"),
            ],
        );
    }
    Some(c.png())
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

/// Panel with simulated series (markers and error bars) and law curves.
/// The laws' colours: none a series', nor black (axes and text).
const LAW_COLOURS: [Rgb; 5] = [PALETTE[3], PALETTE[4], PALETTE[5], PALETTE[6], [0, 0, 128]];

#[allow(clippy::too_many_arguments)]
fn panel(
    c: &mut Canvas,
    frame: [f64; 4],
    title: &str,
    x_title: &str,
    y_title: &str,
    series: &[Series],
    laws: &[Curve],
    log: bool,
) {
    let xr = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().map(|p| p.0))
            .chain(laws.iter().flat_map(|l| l.points.iter().map(|p| p.0))),
        log,
    );
    let yr = range(
        series
            .iter()
            .flat_map(|s| s.points.iter().flat_map(|p| [p.1, p.2, p.3]))
            .chain(laws.iter().flat_map(|l| l.points.iter().map(|p| p.1))),
        log,
    );
    let ax = Axes {
        frame,
        x: xr,
        y: yr,
        log_x: log,
        log_y: log,
    };
    ax.draw(c, title, x_title, y_title);
    let mut legend: Vec<(Rgb, String)> = Vec::new();
    // Laws and simulated series in disjoint colours, each law its own.
    const LAWS: [Rgb; 5] = LAW_COLOURS;
    const SERIES: [usize; 6] = [0, 1, 2, 9, 8, 7];
    for (k, l) in laws.iter().enumerate() {
        let colour = LAWS[k % LAWS.len()];
        ax.curve(c, &l.points, 2.0, colour);
        legend.push((colour, l.name.clone()));
    }
    for (k, s) in series.iter().enumerate() {
        let colour = PALETTE[SERIES[k % SERIES.len()]];
        ax.markers(c, &s.points, colour);
        legend.push((colour, s.name.clone()));
    }
    let entries: Vec<(Rgb, &str)> = legend.iter().map(|(c, s)| (*c, s.as_str())).collect();
    // Below the axes: no curve runs across it.
    ax.legend_below(c, &entries);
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
) -> Vec<u8> {
    let mut c = Canvas::new(1400, 720, WHITE);
    panel(
        &mut c,
        [100.0, 80.0, 660.0, 540.0],
        "Mean fragment size",
        x_title,
        "mean size (m)",
        size,
        size_laws,
        log,
    );
    panel(
        &mut c,
        [800.0, 80.0, 1360.0, 540.0],
        "Fragment count",
        x_title,
        "fragments",
        count,
        count_laws,
        log,
    );
    c.png()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Decodes a PNG into its width and RGB pixels.
    fn pixels(png: &[u8]) -> (usize, Vec<Rgb>) {
        let (w, _, px) = super::super::canvas::decode_png(png).expect("an RGB PNG");
        (w, px)
    }

    #[test]
    fn the_history_picture_has_a_fracture_panel_only_with_fracture() {
        let csv = "time,kinetic,strain,external_work,dissipated,total,balance_error,momentum_x,momentum_y,step,dissipated_cohesive,dissipated_damage,cracked_particles,fragments\n\
                   0,1,0,0,0,1,0,0,0,0,0,0,0,1\n1e-6,0.5,0.4,0,0.1,1,0,0,0,10,0.1,0,5,2\n2e-6,0.2,0.6,0,0.2,1,0,0,0,20,0.2,0,9,3\n";
        let (w, px) = pixels(&history(csv, true, "t").expect("a picture"));
        assert_eq!((w, px.len() / w), (1000, 900));
        // The kinetic energy's colour in the energy panel, the fragments'
        // in the fracture panel.
        assert!(px[..380 * w].contains(&PALETTE[0]) && px[560 * w..800 * w].contains(&PALETTE[0]));
        let (w, px) = pixels(&history(csv, false, "t").expect("a picture"));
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
        let red = |png: &[u8]| pixels(png).1.contains(&[200, 0, 0]);
        let few = fragments(5);
        assert!(too_few_for_a_fit(&few).is_some());
        assert!(
            red(&size_distribution(&few, "t").expect("a picture")),
            "no warning in the picture"
        );
        let many = fragments(40);
        assert!(too_few_for_a_fit(&many).is_none());
        assert!(
            !red(&size_distribution(&many, "t").expect("a picture")),
            "a warning with 40 fragments"
        );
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
        let (w, px) = pixels(&sweep("x", &series, &series, &laws, &laws, true));
        assert_eq!((w, px.len() / w), (1400, 720));
        let at = |x: usize, y: usize| px[y * w + x];
        for (k, colour) in LAW_COLOURS.iter().enumerate() {
            assert!(!LAW_COLOURS[..k].contains(colour), "law {k} shares a colour");
            // Drawn inside the left panel's frame.
            let inside = (80..540)
                .flat_map(|y| (100..660).map(move |x| (x, y)))
                .filter(|&(x, y)| at(x, y) == *colour)
                .count();
            assert!(inside > 50, "law {k}: {inside} pixels of its colour in the frame");
            // Below the frame only as its legend swatch.
            let stray = (541..720)
                .flat_map(|y| (0..1400).map(move |x| (x, y)))
                .filter(|&(x, y)| at(x, y) == *colour && !(100..=125).contains(&x) && !(800..=825).contains(&x))
                .count();
            assert_eq!(
                stray, 0,
                "law {k}: {stray} pixels below the frame outside the legend swatches"
            );
        }
    }
}
