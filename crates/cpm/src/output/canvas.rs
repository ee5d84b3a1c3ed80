//! A small raster canvas for the run's pictures: discs, thick lines,
//! rectangles and text in an embedded 8x8 bitmap font (no system font
//! library), encoded as PNG; and plot axes (linear or logarithmic) on it.

/// An RGB colour.
pub type Rgb = [u8; 3];

/// Black.
pub const BLACK: Rgb = [0, 0, 0];
/// White.
pub const WHITE: Rgb = [255, 255, 255];
/// Mid grey.
pub const GREY: Rgb = [150, 150, 150];
/// Light grey (grid).
pub const LIGHT: Rgb = [225, 225, 225];

/// A palette of distinguishable colours (Tableau 10).
pub const PALETTE: [Rgb; 10] = [
    [31, 119, 180],
    [255, 127, 14],
    [44, 160, 44],
    [214, 39, 40],
    [148, 103, 189],
    [140, 86, 75],
    [227, 119, 194],
    [127, 127, 127],
    [188, 189, 34],
    [23, 190, 207],
];

/// Width, height and RGB pixels of an 8-bit RGB PNG such as
/// [`Canvas::png`] writes (for checks of the pictures); `None` when it is
/// not one.
pub fn decode_png(bytes: &[u8]) -> Option<(usize, usize, Vec<Rgb>)> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().ok()?;
    let mut buf = vec![0; reader.output_buffer_size()?];
    let info = reader.next_frame(&mut buf).ok()?;
    if info.color_type != png::ColorType::Rgb || info.bit_depth != png::BitDepth::Eight {
        return None;
    }
    let px = buf[..info.buffer_size()]
        .chunks(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    Some((info.width as usize, info.height as usize, px))
}

/// Pixel rows of the text font.
const GLYPH: usize = 8;

/// An RGB raster, origin at the top left.
#[derive(Debug, Clone)]
pub struct Canvas {
    /// Width (pixels).
    pub width: usize,
    /// Height (pixels).
    pub height: usize,
    px: Vec<Rgb>,
}

impl Canvas {
    /// A canvas filled with `background`.
    pub fn new(width: usize, height: usize, background: Rgb) -> Self {
        Canvas {
            width,
            height,
            px: vec![background; width * height],
        }
    }

    /// Blends `c` into pixel `(x, y)` with opacity `a` (outside: ignored).
    pub fn blend(&mut self, x: i64, y: i64, c: Rgb, a: f64) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height || a <= 0.0 {
            return;
        }
        let p = &mut self.px[y as usize * self.width + x as usize];
        let a = a.min(1.0);
        for k in 0..3 {
            p[k] = (p[k] as f64 * (1.0 - a) + c[k] as f64 * a).round() as u8;
        }
    }

    /// A filled disc of radius `r` (pixels, anti-aliased edge).
    pub fn disc(&mut self, cx: f64, cy: f64, r: f64, c: Rgb) {
        let r = r.max(0.5);
        let (x0, x1) = ((cx - r - 1.0).floor() as i64, (cx + r + 1.0).ceil() as i64);
        let (y0, y1) = ((cy - r - 1.0).floor() as i64, (cy + r + 1.0).ceil() as i64);
        for y in y0..=y1 {
            for x in x0..=x1 {
                let d = ((x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2)).sqrt();
                self.blend(x, y, c, r + 0.5 - d);
            }
        }
    }

    /// A line of width `w` (pixels) from `(x0, y0)` to `(x1, y1)`.
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, w: f64, c: Rgb) {
        let (dx, dy) = (x1 - x0, y1 - y0);
        let len = (dx * dx + dy * dy).sqrt();
        let h = 0.5 * w.max(1.0);
        let (bx0, bx1) = (
            (x0.min(x1) - h - 1.0).floor() as i64,
            (x0.max(x1) + h + 1.0).ceil() as i64,
        );
        let (by0, by1) = (
            (y0.min(y1) - h - 1.0).floor() as i64,
            (y0.max(y1) + h + 1.0).ceil() as i64,
        );
        if !(bx1 - bx0 < 8192 && by1 - by0 < 8192) {
            return;
        }
        for y in by0..=by1 {
            for x in bx0..=bx1 {
                let (px, py) = (x as f64 + 0.5 - x0, y as f64 + 0.5 - y0);
                let t = if len > 0.0 {
                    ((px * dx + py * dy) / (len * len)).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                let d = ((px - t * dx).powi(2) + (py - t * dy).powi(2)).sqrt();
                self.blend(x, y, c, h + 0.5 - d);
            }
        }
    }

    /// A filled axis-aligned rectangle.
    pub fn rect(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, c: Rgb) {
        for y in y0.round() as i64..y1.round() as i64 {
            for x in x0.round() as i64..x1.round() as i64 {
                self.blend(x, y, c, 1.0);
            }
        }
    }

    /// Width of `s` in pixels at `scale`.
    pub fn text_width(s: &str, scale: usize) -> usize {
        s.chars().count() * GLYPH * scale
    }

    /// Text with its top-left corner at `(x, y)`; non-ASCII shows as `?`.
    pub fn text(&mut self, x: f64, y: f64, s: &str, scale: usize, c: Rgb) {
        let (x, y) = (x.round() as i64, y.round() as i64);
        for (k, ch) in s.chars().enumerate() {
            let code = if ch.is_ascii() { ch as usize } else { '?' as usize };
            let glyph = font8x8::legacy::BASIC_LEGACY[code];
            for (row, bits) in glyph.iter().enumerate() {
                for col in 0..GLYPH {
                    if bits >> col & 1 == 1 {
                        for sy in 0..scale {
                            for sx in 0..scale {
                                self.blend(
                                    x + ((k * GLYPH + col) * scale + sx) as i64,
                                    y + (row * scale + sy) as i64,
                                    c,
                                    1.0,
                                );
                            }
                        }
                    }
                }
            }
        }
    }

    /// The picture as PNG bytes.
    pub fn png(&self) -> Vec<u8> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            let data: Vec<u8> = self.px.iter().flatten().copied().collect();
            // Writing into memory cannot fail but for a bad header, which
            // the sizes here rule out.
            if let Ok(mut w) = enc.write_header() {
                let _ = w.write_image_data(&data);
            }
        }
        out
    }
}

/// A compact number label: `1e-4`, `2.5e3`, `0.5`, `12`.
pub fn label(x: f64) -> String {
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if (1e-2..1e4).contains(&a) {
        let s = format!("{x:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        return s.to_string();
    }
    let e = a.log10().floor() as i32;
    let m = x / 10f64.powi(e);
    if (m.round() - m).abs() < 1e-9 {
        format!("{}e{e}", m.round())
    } else {
        format!("{m:.1}e{e}")
    }
}

/// Plot axes: a pixel box and data ranges, each linear or logarithmic.
#[derive(Debug, Clone, Copy)]
pub struct Axes {
    /// Left, top, right, bottom of the plot area (pixels).
    pub frame: [f64; 4],
    /// Data range along x.
    pub x: (f64, f64),
    /// Data range along y.
    pub y: (f64, f64),
    /// Logarithmic x.
    pub log_x: bool,
    /// Logarithmic y.
    pub log_y: bool,
}

fn to_unit(v: f64, (lo, hi): (f64, f64), log: bool) -> f64 {
    if log {
        (v.ln() - lo.ln()) / (hi.ln() - lo.ln())
    } else {
        (v - lo) / (hi - lo)
    }
}

/// Tick positions over a range: decades (log) or 1-2-5 steps (linear).
fn ticks((lo, hi): (f64, f64), log: bool) -> Vec<f64> {
    if log {
        let (a, b) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        let mut t: Vec<f64> = (a..=b)
            .map(|e| 10f64.powi(e))
            .filter(|v| *v >= lo * 0.999 && *v <= hi * 1.001)
            .collect();
        if t.len() < 2 {
            t = (a..=b)
                .flat_map(|e| [1.0, 2.0, 5.0].map(|m| m * 10f64.powi(e)))
                .filter(|v| *v >= lo * 0.999 && *v <= hi * 1.001)
                .collect();
        }
        t
    } else {
        let span = hi - lo;
        if span.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return vec![lo];
        }
        let raw = span / 5.0;
        let e = 10f64.powf(raw.log10().floor());
        let step = [1.0, 2.0, 5.0, 10.0]
            .into_iter()
            .map(|m| m * e)
            .find(|s| *s >= raw)
            .unwrap_or(10.0 * e);
        let first = (lo / step).ceil() as i64;
        let last = (hi / step).floor() as i64;
        (first..=last).map(|k| k as f64 * step).collect()
    }
}

impl Axes {
    /// Pixel position of a data point.
    pub fn at(&self, x: f64, y: f64) -> (f64, f64) {
        let [l, t, r, b] = self.frame;
        (
            l + (r - l) * to_unit(x, self.x, self.log_x),
            b - (b - t) * to_unit(y, self.y, self.log_y),
        )
    }

    /// Whether a data point can be drawn (positive on log axes).
    pub fn shows(&self, x: f64, y: f64) -> bool {
        x.is_finite() && y.is_finite() && (!self.log_x || x > 0.0) && (!self.log_y || y > 0.0)
    }

    /// Frame, grid, tick labels, axis titles and a title.
    pub fn draw(&self, c: &mut Canvas, title: &str, x_title: &str, y_title: &str) {
        let [l, t, r, b] = self.frame;
        for v in ticks(self.x, self.log_x) {
            let (px, _) = self.at(v, self.y.0.max(f64::MIN_POSITIVE));
            c.line(px, t, px, b, 1.0, LIGHT);
            let s = label(v);
            c.text(px - Canvas::text_width(&s, 1) as f64 / 2.0, b + 6.0, &s, 1, BLACK);
        }
        for v in ticks(self.y, self.log_y) {
            let (_, py) = self.at(self.x.0.max(f64::MIN_POSITIVE), v);
            c.line(l, py, r, py, 1.0, LIGHT);
            let s = label(v);
            c.text(l - 6.0 - Canvas::text_width(&s, 1) as f64, py - 4.0, &s, 1, BLACK);
        }
        for (a, bb, cc, d) in [(l, t, r, t), (l, b, r, b), (l, t, l, b), (r, t, r, b)] {
            c.line(a, bb, cc, d, 1.0, BLACK);
        }
        c.text(l, t - 30.0, title, 2, BLACK);
        c.text(l, t - 12.0, y_title, 1, BLACK);
        let w = Canvas::text_width(x_title, 1) as f64;
        c.text(0.5 * (l + r) - 0.5 * w, b + 22.0, x_title, 1, BLACK);
    }

    /// A polyline through data points (points off a log axis are skipped).
    pub fn curve(&self, c: &mut Canvas, pts: &[(f64, f64)], w: f64, colour: Rgb) {
        let shown: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| self.shows(p.0, p.1))
            .map(|p| self.at(p.0, p.1))
            .collect();
        for s in shown.windows(2) {
            c.line(s[0].0, s[0].1, s[1].0, s[1].1, w, colour);
        }
    }

    /// Markers with vertical error bars `(x, y, low, high)`.
    pub fn markers(&self, c: &mut Canvas, pts: &[(f64, f64, f64, f64)], colour: Rgb) {
        for &(x, y, lo, hi) in pts {
            if !self.shows(x, y) {
                continue;
            }
            let (px, py) = self.at(x, y);
            if self.shows(x, lo) && self.shows(x, hi) {
                let (_, plo) = self.at(x, lo);
                let (_, phi) = self.at(x, hi);
                c.line(px, plo, px, phi, 1.5, colour);
                c.line(px - 4.0, plo, px + 4.0, plo, 1.5, colour);
                c.line(px - 4.0, phi, px + 4.0, phi, 1.5, colour);
            }
            c.disc(px, py, 4.0, colour);
        }
    }

    /// A legend of `(colour, text)` entries at the top right inside the frame.
    pub fn legend(&self, c: &mut Canvas, entries: &[(Rgb, &str)]) {
        let [_, t, r, _] = self.frame;
        let w = entries.iter().map(|e| Canvas::text_width(e.1, 1)).max().unwrap_or(0) as f64 + 30.0;
        Axes::legend_at(c, entries, r - w - 8.0, t + 8.0);
    }

    /// The legend below the frame, clear of the curves (under the x title).
    pub fn legend_below(&self, c: &mut Canvas, entries: &[(Rgb, &str)]) {
        let [l, _, _, b] = self.frame;
        Axes::legend_at(c, entries, l, b + 44.0);
    }

    /// A legend box with its top left corner at `(x0, y0)`.
    fn legend_at(c: &mut Canvas, entries: &[(Rgb, &str)], x0: f64, y0: f64) {
        let w = entries.iter().map(|e| Canvas::text_width(e.1, 1)).max().unwrap_or(0) as f64 + 30.0;
        c.rect(x0, y0, x0 + w, y0 + 14.0 * entries.len() as f64 + 6.0, WHITE);
        for (k, (colour, s)) in entries.iter().enumerate() {
            let y = y0 + 6.0 + 14.0 * k as f64;
            c.line(x0 + 4.0, y + 4.0, x0 + 20.0, y + 4.0, 2.5, *colour);
            c.text(x0 + 26.0, y, s, 1, BLACK);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_picture_encodes_as_png_with_its_size_and_drawn_pixels() {
        let mut c = Canvas::new(40, 20, WHITE);
        c.disc(10.0, 10.0, 5.0, BLACK);
        c.text(20.0, 2.0, "A", 1, BLACK);
        assert_eq!(c.px[10 * 40 + 10], BLACK, "disc centre");
        assert_eq!(c.px[0], WHITE);
        assert!(c.px[2 * 40 + 20..10 * 40].contains(&BLACK), "glyph drawn");
        let png = c.png();
        assert_eq!(&png[..8], b"\x89PNG\r\n\x1a\n");
        // IHDR width and height, big-endian.
        assert_eq!(&png[16..24], &[0, 0, 0, 40, 0, 0, 0, 20]);
    }

    #[test]
    fn labels_and_ticks() {
        assert_eq!(label(1e-4), "1e-4");
        assert_eq!(label(2.5e5), "2.5e5");
        assert_eq!(label(0.5), "0.5");
        assert_eq!(ticks((1e4, 1e6), true), vec![1e4, 1e5, 1e6]);
        assert_eq!(
            ticks((0.0, 1.0), false),
            vec![0.0, 0.2, 0.4, 0.6000000000000001, 0.8, 1.0]
        );
    }
}
