//! The one figure helper every PNG of cablesweep is drawn through (the run's figures, the
//! envelope, the sweep report's figures, `design.png`): the canvas (a white RGB buffer, the
//! embedded font, the [`Marked`] text backend), the axes' style, the legends (in a corner, or
//! in a row outside the plot, where it can hide no data), the plotting frame in pixels (what
//! the figure tests check pixels against) and the PNG encoding.
//!
//! The font (DejaVu Sans) is embedded and registered with plotters' ab_glyph backend, so the
//! figures render on a machine without system fonts.

mod marked;

pub use marked::Marked;

use plotters::chart::MeshStyle;
use plotters::coord::ranged1d::ValueFormatter;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use std::ops::Range;
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../../assets/DejaVuSans.ttf");
/// The family the embedded font is registered under.
pub const FAMILY: &str = "sans-serif";

/// The backend, drawing area and linear chart every figure draws on.
pub type Backend<'a> = Marked<BitMapBackend<'a>>;
pub type Area<'a> = DrawingArea<Backend<'a>, Shift>;
pub type Chart<'a, 'b> = ChartContext<'a, Backend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// A plotting failure (message from plotters, with the file).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

/// A plotters error as a [`PlotError`].
pub fn perr<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// Registers the embedded font once (idempotent).
pub fn register_fonts() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        for style in [FontStyle::Normal, FontStyle::Bold] {
            if register_font(FAMILY, style, FONT).is_err() {
                panic!("embedded DejaVu Sans is not a valid font");
            }
        }
    });
}

/// The run figures' colours: black first, as the paper's figures.
pub const RUN_COLOURS: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(180, 100, 0),
    RGBColor(130, 40, 160),
];

/// The sweep figures' categorical colours (matplotlib's tab10, distinct in print and for
/// the common colour-vision deficiencies).
pub const CATEGORY_COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// `c` at opacity `alpha` over white, as an opaque colour (a band, and its legend swatch).
pub fn tint(c: RGBColor, alpha: f64) -> RGBColor {
    let f = |v: u8| (v as f64 * alpha + 255.0 * (1.0 - alpha)).round() as u8;
    RGBColor(f(c.0), f(c.1), f(c.2))
}

/// The `i`-th colour of `palette`, cycling.
pub fn pick(palette: &[RGBColor], i: usize) -> RGBColor {
    palette[i % palette.len()]
}

/// Draws a figure of `size` pixels on white into an RGB buffer (fonts registered first).
/// The buffer starts white by a memset, where filling the area through plotters cost ~4 ms
/// for the run's two figures.
pub fn render_rgb(
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<Vec<u8>, PlotError> {
    let mut buf = Vec::new();
    render_rgb_into(&mut buf, size, draw)?;
    Ok(buf)
}

/// [`render_rgb`] into `buf` (resized and whitened first): a buffer kept between figures
/// keeps its pages, where a fresh one page-faults every one of them again.
fn render_rgb_into(
    buf: &mut Vec<u8>,
    (w, h): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    register_fonts();
    let len = w as usize * h as usize * 3;
    if buf.capacity() < len {
        // a larger figure: a fresh buffer (growing the old one would copy its bytes)
        *buf = Vec::with_capacity(len);
    }
    buf.clear();
    buf.resize(len, 255);
    let root = Marked(BitMapBackend::with_buffer(buf, (w, h))).into_drawing_area();
    draw(&root)?;
    root.present().map_err(perr)
}

thread_local! {
    /// The RGB buffer [`render_png`] draws into, kept for the thread's next figure: a run
    /// writes three (≈ 1 Mpx each), and a fresh buffer's first touch was half of the
    /// process's page faults (≈ 1 700 of 3 400, perf `page-faults`).
    static FIGURE_BUFFER: std::cell::RefCell<Vec<u8>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Draws a figure of `size` pixels and writes it to `path` as PNG: fast deflate with the
/// Paeth filter on every row, the same pixels as plotters' own settings (adaptive filter) in
/// files ~20 % larger, encoded 5–6× faster (the adaptive filter tries all five filters on
/// each row and was most of the outputs' time; Sub and Up were as fast as Paeth but made
/// files 2–5× larger; the default deflate level made files 3× smaller but cost ~30 ms more;
/// issue 10).
pub fn render_png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    FIGURE_BUFFER.with(|cell| {
        // a figure drawn inside another's closure (none is) gets a buffer of its own
        match cell.try_borrow_mut() {
            Ok(mut buf) => encode_png(path, (w, h), &mut buf, draw),
            Err(_) => encode_png(path, (w, h), &mut Vec::new(), draw),
        }
    })
}

fn encode_png(
    path: &Path,
    (w, h): (u32, u32),
    buf: &mut Vec<u8>,
    draw: impl FnOnce(&Area<'_>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let fail = |e: &dyn std::fmt::Display| PlotError(format!("{}: {e}", path.display()));
    render_rgb_into(buf, (w, h), draw).map_err(|e| fail(&e))?;
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    // The png crate directly (what image's PngEncoder wrapped, with the same settings and
    // so the same bytes): image and its codecs were ~20 CPU-s of the cold build.
    let mut out = std::io::BufWriter::new(file);
    let mut encoder = png::Encoder::new(&mut out, w, h);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    encoder.set_compression(png::Compression::Fast);
    encoder.set_filter(png::FilterType::Paeth);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::NonAdaptive);
    let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
    writer.write_image_data(buf).map_err(|e| fail(&e))?;
    writer.finish().map_err(|e| fail(&e))?;
    std::io::Write::flush(&mut out).map_err(|e| fail(&e))
}

/// The axes of a chart: caption, axis names, font sizes and the label areas (px).
#[derive(Debug, Clone)]
pub struct Axes<'s> {
    pub caption: Option<String>,
    pub caption_px: u32,
    pub x_desc: &'s str,
    pub y_desc: &'s str,
    pub label_px: u32,
    pub desc_px: u32,
    pub margin: u32,
    pub x_area: u32,
    pub y_area: u32,
}

impl<'s> Axes<'s> {
    /// The sweep figures' defaults (900 × 560 px figures).
    pub fn new(x_desc: &'s str, y_desc: &'s str) -> Axes<'s> {
        Axes {
            caption: None,
            caption_px: 22,
            x_desc,
            y_desc,
            label_px: 14,
            desc_px: 15,
            margin: 12,
            x_area: 45,
            y_area: 65,
        }
    }

    pub fn caption(mut self, text: impl Into<String>, px: u32) -> Self {
        self.caption = Some(text.into());
        self.caption_px = px;
        self
    }

    /// Font sizes of the tick labels and the axis names.
    pub fn fonts(mut self, label_px: u32, desc_px: u32) -> Self {
        self.label_px = label_px;
        self.desc_px = desc_px;
        self
    }

    /// Margin and the label areas below (x) and left (y).
    pub fn areas(mut self, margin: u32, x_area: u32, y_area: u32) -> Self {
        self.margin = margin;
        self.x_area = x_area;
        self.y_area = y_area;
        self
    }

    /// A chart builder on `area` with this caption, margin and label areas (for the
    /// coordinate systems of its own a figure builds: log, segmented).
    pub fn builder<'a, 'b>(&self, area: &'a Area<'b>) -> ChartBuilder<'a, 'b, Backend<'b>> {
        let mut b = ChartBuilder::on(area);
        if let Some(c) = &self.caption {
            b.caption(c, (FAMILY, self.caption_px));
        }
        b.margin(self.margin)
            .x_label_area_size(self.x_area)
            .y_label_area_size(self.y_area);
        b
    }

    /// The mesh of `chart` in the figures' style (light grid, the fonts above), to be drawn
    /// (`.draw()`) after any formatter of its own.
    pub fn mesh<'c, 'a, 'b, XT, YT, X, Y>(
        &self,
        chart: &'c mut ChartContext<'a, Backend<'b>, Cartesian2d<X, Y>>,
    ) -> MeshStyle<'a, 'c, X, Y, Backend<'b>>
    where
        X: Ranged<ValueType = XT> + ValueFormatter<XT>,
        Y: Ranged<ValueType = YT> + ValueFormatter<YT>,
    {
        let mut m = chart.configure_mesh();
        m.x_desc(self.x_desc)
            .y_desc(self.y_desc)
            .label_style((FAMILY, self.label_px))
            .axis_desc_style((FAMILY, self.desc_px))
            .light_line_style(RGBColor(235, 235, 235));
        m
    }

    /// A linear chart over `x` × `y` on `area`, its mesh drawn.
    pub fn linear<'a, 'b>(
        &self,
        area: &'a Area<'b>,
        x: Range<f64>,
        y: Range<f64>,
    ) -> Result<Chart<'a, 'b>, PlotError> {
        let mut chart = self.builder(area).build_cartesian_2d(x, y).map_err(perr)?;
        self.mesh(&mut chart).draw().map_err(perr)?;
        Ok(chart)
    }
}

/// The legend of `chart`'s labelled series in a box at `position` (fonts `font_px`).
pub fn legend<'a, 'b: 'a, X: Ranged, Y: Ranged>(
    chart: &mut ChartContext<'a, Backend<'b>, Cartesian2d<X, Y>>,
    position: SeriesLabelPosition,
    font_px: u32,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(position)
        .label_font((FAMILY, font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(perr)
}

/// How a legend entry outside the plot shows its series.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mark {
    /// A line of this width (px).
    Line(RGBColor, u32),
    /// A filled box (a bar, a band).
    Swatch(RGBColor),
    /// A filled dot of this radius (px).
    Dot(RGBColor, u32),
    /// A cross of this half-size (px).
    Cross(RGBColor, u32),
    /// A hollow diamond of this half-size (px).
    Diamond(RGBColor, u32),
    /// The eight-pointed star of [`star_strokes`] (P̄ on the snapshots).
    Star(RGBColor),
    /// A hollow circle of this radius (px), stroke 2.
    Ring(RGBColor, u32),
    /// A dashed line as [`DashedLineSeries`] draws it with these dash and gap lengths (px).
    Dashed(RGBColor, u32, u32),
    /// Dots of this radius every `gap` px, as [`DottedLineSeries`] draws them.
    Dotted(RGBColor, u32, u32),
    /// Two lines, heavy above light (px widths): the links' origins.
    Pair(RGBColor, u32, u32),
}

/// The strokes (pixel offsets, stroke 2) of the star marking P̄, in the plot and its legend.
pub fn star_strokes() -> [Vec<(i32, i32)>; 4] {
    [
        vec![(-7, 0), (7, 0)],
        vec![(0, -7), (0, 7)],
        vec![(-5, -5), (5, 5)],
        vec![(-5, 5), (5, -5)],
    ]
}

impl Mark {
    /// Draws the mark centred at `(x, y)` (backend pixels).
    pub fn draw(&self, area: &Area<'_>, (x, y): (i32, i32)) -> Result<(), PlotError> {
        match *self {
            Mark::Line(c, w) => area
                .draw(&PathElement::new(
                    vec![(x - 12, y), (x + 12, y)],
                    c.stroke_width(w),
                ))
                .map_err(perr),
            Mark::Swatch(c) => area
                .draw(&Rectangle::new(
                    [(x - 8, y - 6), (x + 8, y + 6)],
                    c.filled(),
                ))
                .map_err(perr),
            Mark::Dot(c, r) => area.draw(&Circle::new((x, y), r, c.filled())).map_err(perr),
            Mark::Cross(c, r) => {
                let r = r as i32;
                area.draw(&PathElement::new(
                    vec![(x - r, y - r), (x + r, y + r)],
                    c.stroke_width(2),
                ))
                .map_err(perr)?;
                area.draw(&PathElement::new(
                    vec![(x - r, y + r), (x + r, y - r)],
                    c.stroke_width(2),
                ))
                .map_err(perr)
            }
            Mark::Diamond(c, r) => {
                let r = r as i32;
                area.draw(&PathElement::new(
                    vec![(x, y - r), (x + r, y), (x, y + r), (x - r, y), (x, y - r)],
                    c.stroke_width(2),
                ))
                .map_err(perr)
            }
            Mark::Star(c) => {
                for s in star_strokes() {
                    let pts: Vec<_> = s.into_iter().map(|(dx, dy)| (x + dx, y + dy)).collect();
                    area.draw(&PathElement::new(pts, c.stroke_width(2)))
                        .map_err(perr)?;
                }
                Ok(())
            }
            Mark::Ring(c, r) => area
                .draw(&Circle::new((x, y), r, c.stroke_width(2)))
                .map_err(perr),
            Mark::Dashed(c, dash, gap) => {
                let mut a = x - 12;
                while a < x + 12 {
                    let b = (a + dash as i32).min(x + 12);
                    area.draw(&PathElement::new(vec![(a, y), (b, y)], c.stroke_width(1)))
                        .map_err(perr)?;
                    a = b + gap as i32;
                }
                Ok(())
            }
            Mark::Dotted(c, r, gap) => {
                let mut a = x - 12;
                while a <= x + 12 {
                    area.draw(&Circle::new((a, y), r, c.filled()))
                        .map_err(perr)?;
                    a += gap as i32;
                }
                Ok(())
            }
            Mark::Pair(c, heavy, light) => {
                area.draw(&PathElement::new(
                    vec![(x - 12, y - 3), (x + 12, y - 3)],
                    c.stroke_width(heavy),
                ))
                .map_err(perr)?;
                area.draw(&PathElement::new(
                    vec![(x - 12, y + 4), (x + 12, y + 4)],
                    c.stroke_width(light),
                ))
                .map_err(perr)
            }
        }
    }
}

/// A legend in one row (wrapping to more rows when it is wider than `width`) starting at
/// `(x, y)` of `area`, outside any plot, so that it hides no data; returns the height it took
/// (px) and the centre of each entry's mark.
pub fn legend_row(
    area: &Area<'_>,
    (x, y): (i32, i32),
    width: i32,
    entries: &[(String, Mark)],
    font_px: u32,
) -> Result<(i32, Vec<(i32, i32)>), PlotError> {
    let font = (FAMILY, font_px).into_font().color(&BLACK);
    let line = font_px as i32 + 8;
    let (mut cx, mut cy) = (x, y);
    let mut centres = Vec::with_capacity(entries.len());
    for (text, mark) in entries {
        let (tw, _) = area.estimate_text_size(text, &font).map_err(perr)?;
        let w = 30 + tw as i32 + 22;
        if cx > x && cx + w > x + width {
            (cx, cy) = (x, cy + line);
        }
        mark.draw(area, (cx + 12, cy + line / 2))?;
        centres.push((cx + 12, cy + line / 2));
        area.draw(&Text::new(text.clone(), (cx + 30, cy + 4), font.clone()))
            .map_err(perr)?;
        cx += w;
    }
    Ok((cy + line - y, centres))
}

/// A linear chart's plotting frame in backend pixels with its axis ranges: where a figure
/// put a value, for the tests that check a figure's pixels.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The pixels of (x.0, y.0) and (x.1, y.1).
    pub lo_px: (i32, i32),
    pub hi_px: (i32, i32),
    pub x: (f64, f64),
    pub y: (f64, f64),
}

impl Frame {
    pub fn of(chart: &Chart<'_, '_>) -> Frame {
        let (x, y) = (chart.x_range(), chart.y_range());
        Frame {
            lo_px: chart.backend_coord(&(x.start, y.start)),
            hi_px: chart.backend_coord(&(x.end, y.end)),
            x: (x.start, x.end),
            y: (y.start, y.end),
        }
    }

    /// The pixel of `(x, y)` (±1 px of plotters' rounding).
    pub fn px(&self, x: f64, y: f64) -> (i32, i32) {
        let f = |v: f64, (a, b): (f64, f64), (p, q): (i32, i32)| {
            (p as f64 + (v - a) / (b - a) * (q - p) as f64).round() as i32
        };
        (
            f(x, self.x, (self.lo_px.0, self.hi_px.0)),
            f(y, self.y, (self.lo_px.1, self.hi_px.1)),
        )
    }

    /// Metres per pixel across and up (the aspect of a map-like view).
    pub fn scale(&self) -> (f64, f64) {
        (
            (self.x.1 - self.x.0) / (self.hi_px.0 - self.lo_px.0) as f64,
            (self.y.1 - self.y.0) / (self.lo_px.1 - self.hi_px.1) as f64,
        )
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Reading a figure back for the tests: the decoded PNG and its pixels.

    /// Where a test writes its figure `name`: a fresh temporary directory (kept alive by the
    /// returned guard), or `$CABLESWEEP_KEEP_FIGURES/name` when that is set, to look at.
    pub fn figure_path(name: &str) -> (Option<tempfile::TempDir>, std::path::PathBuf) {
        match std::env::var_os("CABLESWEEP_KEEP_FIGURES") {
            Some(d) => {
                std::fs::create_dir_all(&d).unwrap();
                (None, std::path::Path::new(&d).join(name))
            }
            None => {
                let t = tempfile::tempdir().unwrap();
                let p = t.path().join(name);
                (Some(t), p)
            }
        }
    }

    /// The decoded RGB image of a PNG file.
    pub fn decode(path: &std::path::Path) -> image::RgbImage {
        image::open(path).expect("a PNG").to_rgb8()
    }

    /// Whether some pixel within `r` px of `(x, y)` is within `tol` of `colour` per channel.
    pub fn has_colour_near(
        img: &image::RgbImage,
        (x, y): (i32, i32),
        r: i32,
        colour: [u8; 3],
        tol: u8,
    ) -> bool {
        (-r..=r).any(|dy| {
            (-r..=r).any(|dx| {
                let (px, py) = (x + dx, y + dy);
                px >= 0
                    && py >= 0
                    && (px as u32) < img.width()
                    && (py as u32) < img.height()
                    && img
                        .get_pixel(px as u32, py as u32)
                        .0
                        .iter()
                        .zip(colour)
                        .all(|(a, b)| a.abs_diff(b) <= tol)
            })
        })
    }
}
