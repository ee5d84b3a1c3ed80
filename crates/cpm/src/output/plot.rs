//! Drawing the run's pictures with `plotters`: one drawing, rendered twice,
//! to a PNG (the bitmap backend into memory, encoded by `png`) and to an
//! SVG (for papers); text in Noto Sans, shipped inside the binary by the
//! `ttf-noto-sans` crate and registered with plotters' `ab_glyph` font
//! backend, so no system font library is needed. Also the colours, the
//! number labels and the plot axes the pictures share.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::Pos;
pub use plotters::style::text_anchor::{HPos, VPos};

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

/// The plotters colour of `c`.
pub fn rgb(c: Rgb) -> RGBColor {
    RGBColor(c[0], c[1], c[2])
}

/// Plotters' error of the backend `DB`.
pub type PlotError<DB> = DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>;
/// A drawing's result.
pub type Drawn<DB> = Result<(), PlotError<DB>>;
/// A chart on `DB` with the coordinates `X` and `Y`.
pub type Chart<'a, DB, X, Y> = ChartContext<'a, DB, Cartesian2d<X, Y>>;

/// A picture: drawn once per backend.
pub trait Figure {
    /// Width and height (pixels).
    fn size(&self) -> (u32, u32);
    /// Whether the SVG is worth writing (a drawing of a million particles
    /// is not: its SVG would hold a million discs).
    fn with_svg(&self) -> bool {
        true
    }
    /// Draws the picture on `root` (its top left corner at the origin).
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB>;
}

/// A rendered picture.
#[derive(Debug, Clone)]
pub struct Picture {
    /// PNG bytes (8-bit RGB).
    pub png: Vec<u8>,
    /// The same drawing as SVG text, unless the figure declined.
    pub svg: Option<String>,
}

/// A picture that could not be drawn (plotters' message).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw the picture: {0}")]
pub struct PictureError(pub String);

/// The font family every text is drawn in.
const FAMILY: &str = "sans-serif";

/// Registers Noto Sans as the sans-serif family (once per process).
fn register_font() -> Result<(), PictureError> {
    static REGISTERED: std::sync::OnceLock<bool> = std::sync::OnceLock::new();
    let ok = *REGISTERED
        .get_or_init(|| plotters::style::register_font(FAMILY, FontStyle::Normal, ttf_noto_sans::REGULAR).is_ok());
    if ok {
        Ok(())
    } else {
        Err(PictureError("the shipped Noto Sans font does not load".into()))
    }
}

/// Renders `f` to PNG and (if it wants one) SVG.
pub fn render(f: &impl Figure) -> Result<Picture, PictureError> {
    register_font()?;
    let (w, h) = f.size();
    let failed = |e: String| PictureError(e);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    {
        let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
        root.fill(&WHITE_RGB).map_err(|e| failed(e.to_string()))?;
        f.draw(&root).map_err(|e| failed(e.to_string()))?;
        root.present().map_err(|e| failed(e.to_string()))?;
    }
    let svg = if f.with_svg() {
        let mut s = String::new();
        {
            let root = SVGBackend::with_string(&mut s, (w, h)).into_drawing_area();
            root.fill(&WHITE_RGB).map_err(|e| failed(e.to_string()))?;
            f.draw(&root).map_err(|e| failed(e.to_string()))?;
            root.present().map_err(|e| failed(e.to_string()))?;
        }
        Some(s)
    } else {
        None
    };
    let mut png = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut png, w, h);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        let mut writer = enc.write_header().map_err(|e| failed(e.to_string()))?;
        writer.write_image_data(&buf).map_err(|e| failed(e.to_string()))?;
    }
    Ok(Picture { png, svg })
}

/// Writes a picture: the PNG to `png`, the SVG beside it (the same name
/// with `.svg`; a stale one removed when the figure has none). A drawing
/// that failed is an error naming the PNG.
pub fn write_picture(png: &std::path::Path, picture: Result<Picture, PictureError>) -> Result<(), super::OutputError> {
    let err = |path: &std::path::Path, source| super::OutputError {
        path: path.to_path_buf(),
        source,
    };
    let picture = picture.map_err(|e| err(png, std::io::Error::other(e.to_string())))?;
    super::write_atomic(png, &picture.png)?;
    let svg = png.with_extension("svg");
    match &picture.svg {
        Some(text) => super::write_atomic(&svg, text.as_bytes()),
        None => match std::fs::remove_file(&svg) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => Err(err(&svg, e)),
            _ => Ok(()),
        },
    }
}

const WHITE_RGB: RGBColor = RGBColor(255, 255, 255);

/// Width, height and RGB pixels of an 8-bit RGB PNG such as [`render`]
/// writes (for checks of the pictures); `None` when it is not one.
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

/// Text of `px` pixels in `colour`, anchored at its top left.
pub fn font(px: f64, colour: Rgb) -> TextStyle<'static> {
    (FAMILY, px).into_font().color(&rgb(colour))
}

/// Draws `s` with its top left corner at `(x, y)`.
pub fn text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x: i32,
    y: i32,
    s: &str,
    px: f64,
    colour: Rgb,
) -> Drawn<DB> {
    anchored_text(root, (x, y), s, (px, colour), (HPos::Left, VPos::Top))
}

/// Draws `s` in the font `(pixels, colour)` with the point `anchor` of
/// its box (left, centre or right; top, centre or bottom) at `at`.
pub fn anchored_text<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    at: (i32, i32),
    s: &str,
    (px, colour): (f64, Rgb),
    anchor: (HPos, VPos),
) -> Drawn<DB> {
    let style = font(px, colour).pos(Pos::new(anchor.0, anchor.1));
    root.draw(&Text::new(s.to_string(), at, style))
}

/// A straight line of `width` pixels.
pub fn line<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    a: (i32, i32),
    b: (i32, i32),
    width: u32,
    colour: Rgb,
) -> Drawn<DB> {
    root.draw(&PathElement::new(vec![a, b], rgb(colour).stroke_width(width)))
}

/// Rows of a legend (pixels).
pub const LEGEND_ROW: i32 = 18;

/// A legend of `(colour, text)` entries, its top left corner at `(x0, y0)`:
/// for each, a swatch from `x0 + 4` to `x0 + 24` and the text after it.
pub fn legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    x0: i32,
    y0: i32,
    entries: &[(Rgb, &str)],
) -> Drawn<DB> {
    for (k, (colour, s)) in entries.iter().enumerate() {
        let y = y0 + LEGEND_ROW * k as i32;
        line(root, (x0 + 4, y + 8), (x0 + 24, y + 8), 3, *colour)?;
        text(root, x0 + 30, y, s, 14.0, BLACK)?;
    }
    Ok(())
}

/// The plot area of a chart: left, top, right, bottom (pixels).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Frame {
    /// Left edge.
    pub left: i32,
    /// Top edge.
    pub top: i32,
    /// Right edge.
    pub right: i32,
    /// Bottom edge.
    pub bottom: i32,
}

/// Pixels left of a chart's frame for the tick labels and the y title.
const Y_LABELS: i32 = 80;
/// Pixels below a chart's frame for the tick labels and the x title.
const X_LABELS: i32 = 46;

/// A chart whose plot area is exactly `frame`: axes `x` and `y` (linear
/// ranges or `log_scale()` ones), a light grid, tick labels by [`label`],
/// the axis titles, and `title` above the frame. The legend, if any, goes
/// below the frame, at `frame.bottom + X_LABELS + 6` (clear of every curve).
pub fn chart<'a, DB, X, Y>(
    root: &'a DrawingArea<DB, Shift>,
    frame: Frame,
    x: X,
    y: Y,
    title: &str,
    x_title: &str,
    y_title: &str,
) -> Result<Chart<'a, DB, X::CoordDescType, Y::CoordDescType>, PlotError<DB>>
where
    DB: DrawingBackend,
    X: AsRangedCoord<Value = f64>,
    Y: AsRangedCoord<Value = f64>,
    X::CoordDescType: ValueFormatter<f64>,
    Y::CoordDescType: ValueFormatter<f64>,
{
    text(root, frame.left, frame.top - 30, title, 20.0, BLACK)?;
    let (w, h) = root.dim_in_pixel();
    let mut c = ChartBuilder::on(root)
        .margin_left(frame.left - Y_LABELS)
        .margin_top(frame.top)
        .margin_right(w as i32 - frame.right)
        .margin_bottom(h as i32 - frame.bottom - X_LABELS)
        .set_label_area_size(LabelAreaPosition::Left, Y_LABELS)
        .set_label_area_size(LabelAreaPosition::Bottom, X_LABELS)
        .build_cartesian_2d(x, y)?;
    c.configure_mesh()
        .x_desc(x_title)
        .y_desc(y_title)
        .x_label_formatter(&|v| label(*v))
        .y_label_formatter(&|v| label(*v))
        .label_style(font(13.0, BLACK))
        .axis_desc_style(font(14.0, BLACK))
        .bold_line_style(rgb(LIGHT))
        .light_line_style(rgb([242, 242, 242]))
        .axis_style(rgb(BLACK))
        .draw()?;
    Ok(c)
}

/// Where a chart's legend goes: below its frame and x title.
pub fn legend_origin(frame: Frame) -> (i32, i32) {
    (frame.left, frame.bottom + X_LABELS + 6)
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dot;
    impl Figure for Dot {
        fn size(&self) -> (u32, u32) {
            (40, 20)
        }
        fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Drawn<DB> {
            root.draw(&Circle::new((10, 10), 5.0, rgb(BLACK).filled()))?;
            text(root, 20, 2, "A", 14.0, BLACK)
        }
    }

    #[test]
    fn a_picture_renders_to_png_and_svg_with_its_size_and_drawn_pixels() {
        let p = render(&Dot).expect("drawn");
        let (w, h, px) = decode_png(&p.png).expect("an RGB PNG");
        assert_eq!((w, h), (40, 20));
        assert_eq!(px[10 * 40 + 10], BLACK, "disc centre");
        assert_eq!(px[0], WHITE);
        let glyph = (0..20)
            .flat_map(|y| (20..40).map(move |x| y * 40 + x))
            .filter(|&i| px[i][0] < 128)
            .count();
        assert!(glyph > 5, "the letter drawn: {glyph} dark pixels");
        let svg = p.svg.expect("an SVG");
        assert!(
            svg.starts_with("<svg") && svg.contains("<circle") && svg.contains("\nA\n</text>"),
            "{svg}"
        );
    }

    #[test]
    fn labels() {
        assert_eq!(label(1e-4), "1e-4");
        assert_eq!(label(2.5e5), "2.5e5");
        assert_eq!(label(0.5), "0.5");
        assert_eq!(label(0.0), "0");
    }
}
