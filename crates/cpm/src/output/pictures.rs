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

/// The final state: particles at their deformed positions coloured by
/// fragment (debris grey), fully open crack pieces black, others grey.
pub fn final_state(model: &Model<2>, s: &State<2>, frag: &Fragmentation, min_particles: usize, title: &str) -> Vec<u8> {
    let (w, h) = (900usize, 900usize);
    let mut c = Canvas::new(w, h, WHITE);
    let shown = s.cracks.displayed(&s.u, &model.particles.position);
    let pos: Vec<(f64, f64)> = model
        .particles
        .position
        .iter()
        .zip(&shown)
        .map(|(x, u)| (x.x + u.x, x.y + u.y))
        .collect();
    let (mut lo, mut hi) = ((f64::INFINITY, f64::INFINITY), (f64::NEG_INFINITY, f64::NEG_INFINITY));
    for p in &pos {
        lo = (lo.0.min(p.0), lo.1.min(p.1));
        hi = (hi.0.max(p.0), hi.1.max(p.1));
    }
    let margin = 60.0;
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(1e-30);
    let scale = (w.min(h) as f64 - 2.0 * margin) / span;
    let to_px = |x: f64, y: f64| {
        (
            margin + (x - lo.0) * scale + 0.5 * (w as f64 - 2.0 * margin - (hi.0 - lo.0) * scale),
            h as f64 - margin - (y - lo.1) * scale - 0.5 * (h as f64 - 2.0 * margin - (hi.1 - lo.1) * scale),
        )
    };
    let r = (0.45 * model.spacing * scale).clamp(0.6, 6.0);
    let big: Vec<bool> = frag.fragments.iter().map(|f| f.particles >= min_particles).collect();
    draw_particles_and_cracks(&mut c, model, s, frag, &big, &pos, &shown, &to_px, r, None);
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
            frag,
            &big,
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
    let sub = format!(
        "t = {} s, {} fragments (>= {} particles), black: fully open crack pieces, grey: opening",
        label(s.time),
        n,
        min_particles
    );
    c.text(20.0, 40.0, &sub, 1, BLACK);
    let bar = 0.2 * span;
    let (x0, y0) = (20.0, h as f64 - 25.0);
    c.line(x0, y0, x0 + bar * scale, y0, 2.0, BLACK);
    c.text(x0, y0 - 14.0, &format!("{} m", label(bar)), 1, BLACK);
    c.png()
}

/// Particles (coloured by fragment, debris grey) and crack pieces through
/// the map `to_px`; with `clip`, only what falls in that square (pixels).
#[allow(clippy::too_many_arguments)]
fn draw_particles_and_cracks(
    c: &mut Canvas,
    model: &Model<2>,
    s: &State<2>,
    frag: &Fragmentation,
    big: &[bool],
    pos: &[(f64, f64)],
    shown: &[nalgebra::Vector2<f64>],
    to_px: &dyn Fn(f64, f64) -> (f64, f64),
    r: f64,
    clip: Option<(f64, f64)>,
) {
    let inside = |x: f64, y: f64| clip.is_none_or(|(a, b)| x >= a + r && x <= b - r && y >= a + r && y <= b - r);
    for (i, p) in pos.iter().enumerate() {
        let k = frag.of_particle[i];
        let colour = if big[k] { fragment_colour(k) } else { GREY };
        let (x, y) = to_px(p.0, p.1);
        if inside(x, y) {
            c.disc(x, y, r, colour);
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

/// The cumulative distribution of fragment sizes (arc lengths for a ring)
/// with the Rayleigh and Weibull fits; `None` without at least 3 fragments.
pub fn size_distribution(f: &FragmentSummary, title: &str) -> Option<Vec<u8>> {
    let fits = f.size_fits?;
    let mut xs: Vec<f64> = f.arc_lengths.clone().unwrap_or_else(|| f.sizes.clone());
    xs.retain(|x| *x > 0.0);
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    let what = if f.arc_lengths.is_some() {
        "fragment arc length (m)"
    } else {
        "fragment equivalent size (m)"
    };
    let mut c = Canvas::new(800, 560, WHITE);
    let top = xs[xs.len() - 1] * 1.15;
    let ax = Axes {
        frame: [90.0, 70.0, 770.0, 500.0],
        x: (0.0, top),
        y: (0.0, 1.0),
        log_x: false,
        log_y: false,
    };
    ax.draw(&mut c, title, what, "cumulative fraction of fragments");
    let grid: Vec<f64> = (0..=200).map(|k| top * k as f64 / 200.0).collect();
    let ray: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.rayleigh(s))).collect();
    let wei: Vec<(f64, f64)> = grid.iter().map(|&s| (s, fits.weibull(s))).collect();
    ax.curve(&mut c, &ray, 2.0, PALETTE[3]);
    ax.curve(&mut c, &wei, 2.0, PALETTE[2]);
    let mut steps = vec![(0.0, 0.0)];
    for (i, &x) in xs.iter().enumerate() {
        steps.push((x, i as f64 / n));
        steps.push((x, (i + 1) as f64 / n));
    }
    steps.push((top, 1.0));
    ax.curve(&mut c, &steps, 2.0, PALETTE[0]);
    let e = format!("simulated ({} fragments)", xs.len());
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
        (PALETTE[3], r.as_str()),
        (PALETTE[2], w.as_str()),
    ];
    let mut ax2 = ax;
    // Legend at the bottom right, away from the curves' top.
    ax2.frame[1] = 330.0;
    ax2.legend(&mut c, &legend);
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
        let mut reader = png::Decoder::new(std::io::Cursor::new(png)).read_info().expect("a PNG");
        let mut buf = vec![0; reader.output_buffer_size().expect("a size")];
        let info = reader.next_frame(&mut buf).expect("a frame");
        let px = buf[..info.buffer_size()]
            .chunks(3)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        (info.width as usize, px)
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
