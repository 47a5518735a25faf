//! The run's figures as PNG: `tension.png` (the paper's Fig. 4, tension at Ĉ against time,
//! several runs on one figure) and `snapshots.png` (Fig. 3, the cable at the snapshot times
//! with TP dashed and TC dotted, in a side view x–y and a plan view x–z).
//!
//! The font (DejaVu Sans) is embedded and registered with plotters' ab_glyph backend, so the
//! plots render on a machine without system fonts.

use super::records::{Run, SnapshotRow};
use crate::model::Model;
use crate::trajectory::Vec3;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{register_font, FontStyle};
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind,
};
use std::path::Path;
use std::sync::Once;

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");
pub(super) const FAMILY: &str = "sans-serif";

/// A plotting failure (message from plotters, with the file).
#[derive(Debug, Clone, PartialEq)]
pub struct PlotError(pub String);

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for PlotError {}

pub(super) fn perr<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError(format!("{e:?}"))
}

/// Draws a figure of `size` pixels on white and writes it to `path` as PNG. The buffer
/// starts white (a memset, where filling the area through plotters cost ~4 ms for the two
/// figures). Fast deflate with the Paeth filter on every row: the same pixels as plotters'
/// own settings (adaptive filter), in files ~20 % larger, encoded 5–6× faster (the adaptive
/// filter tries all five filters on each row and was most of the outputs' time; Sub and Up
/// were as fast as Paeth but made files 2–5× larger; the default deflate level made files 3×
/// smaller but cost ~30 ms more; issue 10).
pub(super) fn render_png(
    path: &Path,
    (w, h): (u32, u32),
    draw: impl FnOnce(&DrawingArea<Marked<BitMapBackend<'_>>, Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    use image::codecs::png::{CompressionType, FilterType, PngEncoder};
    use image::ImageEncoder;
    let mut buf = vec![255u8; w as usize * h as usize * 3];
    {
        let root = Marked(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
        draw(&root)?;
        root.present().map_err(perr)?;
    }
    let fail = |e: &dyn std::fmt::Display| PlotError(format!("{}: {e}", path.display()));
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    PngEncoder::new_with_quality(
        std::io::BufWriter::new(file),
        CompressionType::Fast,
        FilterType::Paeth,
    )
    .write_image(&buf, w, h, image::ColorType::Rgb8)
    .map_err(|e| fail(&e))
}

/// A combining macron or overline (T̄, P̄): drawn by [`Marked`] as a bar over its letter.
fn is_bar_mark(c: char) -> bool {
    matches!(c, '\u{0304}' | '\u{0305}')
}

/// A drawing backend that draws text as the inner one does, except a combining macron or
/// overline, which it draws as a bar over its base letter. plotters' ab_glyph path cannot:
/// it puts every glyph's bitmap at the pen position, ignoring the glyph's bearing, so the
/// mark (zero advance, drawn to the left of its origin) lands after its letter, and it does
/// no mark positioning, so the mark sits at lowercase height, inside a capital's top.
pub struct Marked<DB>(pub DB);

impl<DB: DrawingBackend> DrawingBackend for Marked<DB> {
    type ErrorType = DB::ErrorType;

    fn get_size(&self) -> (u32, u32) {
        self.0.get_size()
    }
    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.ensure_prepared()
    }
    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.present()
    }
    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_pixel(point, color)
    }
    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_line(from, to, style)
    }
    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_rect(upper_left, bottom_right, style, fill)
    }
    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_path(path, style)
    }
    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.draw_circle(center, radius, style, fill)
    }
    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        vert: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.fill_polygon(vert, style)
    }
    fn blit_bitmap(
        &mut self,
        pos: BackendCoord,
        (iw, ih): (u32, u32),
        src: &[u8],
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.0.blit_bitmap(pos, (iw, ih), src)
    }

    fn draw_text<TStyle: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &TStyle,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if !text.chars().any(is_bar_mark) {
            return self.0.draw_text(text, style, pos);
        }
        let font_err = |e| DrawingErrorKind::FontError(Box::new(e));
        let plain: String = text.chars().filter(|&c| !is_bar_mark(c)).collect();
        self.0.draw_text(&plain, style, pos)?;
        // The placement of `plain` as the default draw_text computes it.
        let ((min_x, min_y), (max_x, max_y)) = style.layout_box(&plain).map_err(font_err)?;
        let dx = match style.anchor().h_pos {
            HPos::Left => 0,
            HPos::Right => -(max_x - min_x),
            HPos::Center => -(max_x - min_x) / 2,
        };
        let dy = match style.anchor().v_pos {
            VPos::Top => 0,
            VPos::Center => -(max_y - min_y) / 2,
            VPos::Bottom => -(max_y - min_y),
        };
        let trans = style.transform();
        let (w, h) = self.get_size();
        let thick = ((style.size() * 0.06).round() as i32).max(1);
        let mut prefix = String::new();
        let mut last: Option<char> = None;
        for c in text.chars() {
            if !is_bar_mark(c) {
                if let Some(b) = last {
                    prefix.push(b);
                }
                last = Some(c);
                continue;
            }
            let Some(base) = last else { continue };
            // The base letter's ink alone (drawn at the pen position, as in the string).
            let (mut x0, mut x1, mut y0) = (i32::MAX, i32::MIN, i32::MAX);
            style
                .draw(&base.to_string(), (0, 0), |x, y, c| {
                    if c.alpha > 0.3 {
                        (x0, x1, y0) = (x0.min(x), x1.max(x), y0.min(y));
                    }
                    Ok::<(), ()>(())
                })
                .map_err(font_err)?
                .ok();
            if x0 > x1 {
                continue;
            }
            let pen = if prefix.is_empty() {
                0
            } else {
                style.layout_box(&prefix).map_err(font_err)?.1 .0
            };
            let color = style.color();
            let top = y0 - thick - (thick + 1) / 2;
            for y in top..top + thick {
                for x in pen + x0..=pen + x1 {
                    let (tx, ty) = trans.transform(x + dx - min_x, y + dy - min_y);
                    let (px, py) = (pos.0 + tx, pos.1 + ty);
                    if px >= 0 && px < w as i32 && py >= 0 && py < h as i32 {
                        self.0.draw_pixel((px, py), color)?;
                    }
                }
            }
        }
        Ok(())
    }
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

const PALETTE: [RGBColor; 6] = [
    RGBColor(0, 0, 0),
    RGBColor(200, 30, 30),
    RGBColor(30, 90, 200),
    RGBColor(20, 140, 60),
    RGBColor(180, 100, 0),
    RGBColor(130, 40, 160),
];

fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Events worth a marker on the tension plot: payout start, container empty, disconnections.
fn tension_markers(run: &Run) -> Vec<(f64, String)> {
    let s = &run.summary;
    let mut out = vec![];
    if let Some(t) = s.payout_start_s {
        out.push((t, "payout starts".to_string()));
    }
    if let Some(t) = s.container_empty_s {
        out.push((t, "container empty".to_string()));
    }
    for e in &run.events {
        match e.kind.as_str() {
            "disconnect_c" => out.push((e.t_s, "disconnection from C".to_string())),
            "disconnect_p" => out.push((e.t_s, "disconnection from P".to_string())),
            k if k.contains("disconnect") => out.push((e.t_s, k.replace('_', " "))),
            _ => {}
        }
    }
    out
}

/// The paper's Fig. 4: tension at Ĉ against time, one curve per run (the first solid, the
/// others dashed), with vertical dashed markers at payout start, container empty and
/// disconnections. Non-finite tensions (an arrest impulse) are skipped; an isolated spike is
/// cut off the axis and its value written on the figure.
pub fn tension_plot(path: &Path, runs: &[(&str, &Run)]) -> Result<(), PlotError> {
    register_fonts();
    render_png(path, (1200, 700), |root| {
        let curves: Vec<Vec<(f64, f64)>> = runs
            .iter()
            .map(|(_, r)| {
                r.timeseries
                    .iter()
                    .filter(|row| row.t_s.is_finite() && row.tension_c_n.is_finite())
                    .map(|row| (row.t_s, row.tension_c_n))
                    .collect()
            })
            .collect();
        let t_max = runs
            .iter()
            .map(|(_, r)| r.summary.t_end_s)
            .chain(curves.iter().flatten().map(|p| p.0))
            .filter(|t| t.is_finite())
            .fold(0.0_f64, f64::max);
        let t_max = if t_max > 0.0 { t_max } else { 1.0 };
        let y_peak = curves.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::max);
        // An arrest makes a spike of a few samples that would flatten every other feature: clip
        // the axis at twice the 99th percentile when the peak is far above it, and say so.
        let mut sorted: Vec<f64> = curves.iter().flatten().map(|p| p.1).collect();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let q99 = sorted
            .get((sorted.len() as f64 * 0.99) as usize)
            .copied()
            .unwrap_or(0.0);
        let clipped = q99 > 0.0 && y_peak > 4.0 * q99;
        let y_max = if clipped { 2.0 * q99 } else { y_peak };
        let y_min = curves.iter().flatten().map(|p| p.1).fold(0.0_f64, f64::min);
        // An isolated spike (the arrest when the container empties) would flatten the rest of
        // the curve: above 3× the 98th percentile the axis is cut at 1.5× it, and the peak is
        // written on the figure instead.
        let mut sorted: Vec<f64> = curves.iter().flatten().map(|p| p.1).collect();
        sorted.sort_by(f64::total_cmp);
        let p98 = sorted
            .get((sorted.len().saturating_sub(1) as f64 * 0.98) as usize)
            .copied()
            .unwrap_or(0.0);
        let clipped = p98 > 0.0 && y_max > 3.0 * p98;
        let y_hi = if clipped {
            1.8 * p98
        } else if y_max > 0.0 {
            y_max * 1.3
        } else {
            1.0
        };
        let y_lo = if y_min < 0.0 { y_min * 1.08 } else { 0.0 };
        let curves: Vec<Vec<(f64, f64)>> = curves
            .into_iter()
            .map(|c| c.into_iter().map(|(t, y)| (t, y.min(y_hi))).collect())
            .collect();

        // Event labels start below the legend (one line per run).
        let base = 0.05 * (runs.len() + 1) as f64;
        let mut chart = ChartBuilder::on(root)
            .caption("Cable tension at Ĉ", (FAMILY, 28))
            .margin(20)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..t_max, y_lo..y_hi)
            .map_err(perr)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("tension at Ĉ (N)")
            .label_style((FAMILY, 18))
            .axis_desc_style((FAMILY, 20))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(perr)?;

        // (time, text, run, with a vertical line)
        let mut notes: Vec<(f64, String, usize, bool)> = vec![];
        for (i, ((label, run), pts)) in runs.iter().zip(&curves).enumerate() {
            let c = color(i);
            let style = ShapeStyle {
                color: c.to_rgba(),
                filled: false,
                stroke_width: 2,
            };
            let anno = if i == 0 {
                chart
                    .draw_series(LineSeries::new(pts.iter().copied(), style))
                    .map_err(perr)?
            } else {
                chart
                    .draw_series(DashedLineSeries::new(pts.iter().copied(), 10, 6, style))
                    .map_err(perr)?
            };
            anno.label(label.to_string())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));

            for (t, what) in tension_markers(run) {
                if t.is_finite() {
                    notes.push((t, format!(" {what} ({t:.3} s)"), i, true));
                }
            }
            if clipped {
                let peak = run
                    .timeseries
                    .iter()
                    .filter(|r| r.tension_c_n.is_finite() && r.t_s.is_finite())
                    .max_by(|a, b| a.tension_c_n.total_cmp(&b.tension_c_n));
                if let Some(r) = peak.filter(|r| r.tension_c_n > y_hi) {
                    let text =
                        format!("↑ off scale: peak {:.1} N at {:.3} s", r.tension_c_n, r.t_s);
                    notes.push((r.t_s, text, i, false));
                }
            }
        }
        // Each note once (the same event in several runs is labelled by the first), stacked in
        // rows below the legend; notes far apart in time share a row.
        let mut placed: Vec<(f64, String, usize)> = vec![];
        for (t, text, i, line) in notes {
            if placed.iter().any(|(_, p, _)| *p == text) {
                continue;
            }
            let c = color(i);
            if line {
                let thin = ShapeStyle {
                    color: c.mix(0.6),
                    filled: false,
                    stroke_width: 1,
                };
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(t, y_lo), (t, y_hi)],
                        4,
                        4,
                        thin,
                    ))
                    .map_err(perr)?;
            }
            let mut row = 0;
            while placed
                .iter()
                .any(|(pt, _, r)| *r == row && (pt - t).abs() < 0.3 * t_max)
            {
                row += 1;
            }
            let y_text = y_hi - (y_hi - y_lo) * (base + 0.05 * row as f64);
            chart
                .draw_series(std::iter::once(Text::new(
                    text.clone(),
                    (t, y_text),
                    (FAMILY, 15).into_font().color(&c),
                )))
                .map_err(perr)?;
            placed.push((t, text, row));
        }
        if clipped {
            let (t_peak, _) = curves
                .iter()
                .flatten()
                .copied()
                .fold((0.0, f64::MIN), |a, p| if p.1 > a.1 { p } else { a });
            chart
                .draw_series(std::iter::once(Text::new(
                    format!(" ↑ off scale: peak {y_peak:.1} N at {t_peak:.3} s"),
                    (t_peak, y_hi * 0.97),
                    (FAMILY, 16).into_font().color(&BLACK),
                )))
                .map_err(perr)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FAMILY, 18))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(perr)?;
        Ok(())
    })
}

/// The snapshots of `run` grouped by time, each sorted by point index.
pub fn snapshot_groups(rows: &[SnapshotRow]) -> Vec<(f64, Vec<&SnapshotRow>)> {
    let mut groups: Vec<(f64, Vec<&SnapshotRow>)> = vec![];
    for r in rows {
        match groups.last_mut() {
            Some((t, g)) if *t == r.t_s => g.push(r),
            _ => groups.push((r.t_s, vec![r])),
        }
    }
    for (_, g) in &mut groups {
        g.sort_by_key(|r| r.point);
    }
    groups
}

/// Stroke width of a link by origin: from C heavy, from P light, the initial cable between.
fn origin_width(origin: &str) -> u32 {
    match origin {
        "c" | "C" => 4,
        "p" | "P" => 1,
        _ => 2,
    }
}

/// The paper's Fig. 3: the cable at each snapshot time (one colour per time; links from C
/// heavy, from P light), TP dashed, TC dotted, P̄ as a star and Ĉ as a circle at each snapshot
/// time. Top panel: side view (n1 across, n2 up); bottom: plan view (n1 across, n3 up).
pub fn snapshots_plot(path: &Path, model: &Model, run: &Run) -> Result<(), PlotError> {
    register_fonts();
    render_png(path, (1400, 1100), |root| {
        let root = root
            .titled("Snapshots of the cable", (FAMILY, 28))
            .map_err(perr)?;
        let panels = root.split_evenly((2, 1));

        // Curves in 3D.
        let t_end = if run.summary.t_end_s > 0.0 {
            run.summary.t_end_s
        } else {
            model.sim.t_end_s
        };
        let n = 600;
        let (s0, _) = model.release_param(0.0);
        let (s1, _) = model.release_param(t_end.max(model.sim.t_end_s));
        let (lo, hi) = model.track.parameter_range();
        let (s0, s1) = (s0.max(lo), s1.min(hi));
        let tp: Vec<Vec3> = (0..=n)
            .map(|i| model.track.eval(s0 + (s1 - s0) * i as f64 / n as f64).pos)
            .collect();
        let tc: Vec<Vec3> = (0..=n)
            .map(|i| {
                model
                    .c_path
                    .eval(model.sim.t_end_s * i as f64 / n as f64)
                    .pos
            })
            .collect();
        let groups = snapshot_groups(&run.snapshots);
        let cable: Vec<(f64, Vec<(Vec3, &str)>)> = groups
            .iter()
            .map(|(t, g)| {
                (
                    *t,
                    g.iter()
                        .map(|r| (Vec3::new(r.x_m, r.y_m, r.z_m), r.origin.as_str()))
                        .collect(),
                )
            })
            .collect();
        let markers: Vec<(f64, Vec3, Vec3)> = groups
            .iter()
            .map(|(t, _)| {
                (
                    *t,
                    model.track.eval(model.release_param(*t).0).pos,
                    model.c_path.eval(*t).pos,
                )
            })
            .collect();

        for (panel, (axis, name)) in panels
            .iter()
            .zip([(1usize, "y (m), n2 up"), (2, "z (m), n3")])
        {
            let view = |p: &Vec3| (p.x, p[axis]);
            draw_view(
                panel,
                name,
                axis == 1,
                &tp.iter().map(view).collect::<Vec<_>>(),
                &tc.iter().map(view).collect::<Vec<_>>(),
                &cable
                    .iter()
                    .map(|(t, pts)| (*t, pts.iter().map(|(p, o)| (view(p), *o)).collect()))
                    .collect::<Vec<_>>(),
                &markers
                    .iter()
                    .map(|(t, p, c)| (*t, view(p), view(c)))
                    .collect::<Vec<_>>(),
            )?;
        }
        Ok(())
    })
}

type Pt = (f64, f64);

#[allow(clippy::too_many_arguments)]
fn draw_view(
    area: &DrawingArea<Marked<BitMapBackend>, Shift>,
    y_name: &str,
    legend: bool,
    tp: &[Pt],
    tc: &[Pt],
    cable: &[(f64, Vec<(Pt, &str)>)],
    markers: &[(f64, Pt, Pt)],
) -> Result<(), PlotError> {
    let all = tp
        .iter()
        .chain(tc)
        .chain(cable.iter().flat_map(|(_, v)| v.iter().map(|(p, _)| p)))
        .filter(|p| p.0.is_finite() && p.1.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in all {
        x0 = x0.min(p.0);
        x1 = x1.max(p.0);
        y0 = y0.min(p.1);
        y1 = y1.max(p.1);
    }
    if x0 > x1 {
        (x0, x1, y0, y1) = (-1.0, 1.0, -1.0, 1.0);
    }
    let pad = |a: f64, b: f64| {
        let d = (b - a).max(1e-6) * 0.05;
        (a - d, b + d)
    };
    let (x0, x1) = pad(x0, x1);
    let (y0, y1) = pad(y0, y1);

    let mut chart = ChartBuilder::on(area)
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(perr)?;
    chart
        .configure_mesh()
        .x_desc("x (m)")
        .y_desc(y_name)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .light_line_style(RGBColor(238, 238, 238))
        .draw()
        .map_err(perr)?;

    let grey = ShapeStyle {
        color: RGBColor(90, 90, 90).to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    chart
        .draw_series(DashedLineSeries::new(tp.iter().copied(), 8, 6, grey))
        .map_err(perr)?
        .label("TP (dashed)")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 10, y)], grey));
    chart
        .draw_series(DottedLineSeries::new(tc.iter().copied(), 0, 5, |c| {
            Circle::new(c, 1, RGBColor(90, 90, 90).filled())
        }))
        .map_err(perr)?
        .label("TC (dotted)")
        .legend(|(x, y)| Circle::new((x + 6, y), 1, RGBColor(90, 90, 90).filled()));

    for (i, (t, pts)) in cable.iter().enumerate() {
        let c = color(i);
        // Runs of consecutive links with the same origin, drawn as one polyline each.
        let mut k = 1;
        let mut first = true;
        while k < pts.len() {
            let origin = pts[k].1;
            let mut line = vec![pts[k - 1].0, pts[k].0];
            k += 1;
            while k < pts.len() && pts[k].1 == origin {
                line.push(pts[k].0);
                k += 1;
            }
            let style = ShapeStyle {
                color: c.to_rgba(),
                filled: false,
                stroke_width: origin_width(origin),
            };
            let anno = chart
                .draw_series(LineSeries::new(line, style))
                .map_err(perr)?;
            if first {
                let s2 = ShapeStyle {
                    stroke_width: 2,
                    ..style
                };
                anno.label(format!("t = {t} s"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], s2));
                first = false;
            }
        }
    }
    for (i, (_, p_bar, c_hat)) in markers.iter().enumerate() {
        let c = color(i);
        let s = ShapeStyle {
            color: c.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        chart
            .draw_series(std::iter::once(
                EmptyElement::at(*p_bar)
                    + PathElement::new(vec![(-7, 0), (7, 0)], s)
                    + PathElement::new(vec![(0, -7), (0, 7)], s)
                    + PathElement::new(vec![(-5, -5), (5, 5)], s)
                    + PathElement::new(vec![(-5, 5), (5, -5)], s),
            ))
            .map_err(perr)?;
        chart
            .draw_series(std::iter::once(Circle::new(*c_hat, 6, s)))
            .map_err(perr)?;
    }
    if legend {
        let heavy = ShapeStyle {
            color: BLACK.to_rgba(),
            filled: false,
            stroke_width: 4,
        };
        let light = ShapeStyle {
            stroke_width: 1,
            ..heavy
        };
        // Legend-only entries (drawn outside the plotted range).
        chart
            .draw_series(std::iter::empty::<Circle<Pt, i32>>())
            .map_err(perr)?
            .label("from C (heavy) / from P (light)")
            .legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, -3), (12, -3)], heavy)
                    + PathElement::new(vec![(0, 4), (12, 4)], light)
            });
        let s = ShapeStyle {
            color: BLACK.to_rgba(),
            filled: false,
            stroke_width: 2,
        };
        chart
            .draw_series(std::iter::empty::<Circle<Pt, i32>>())
            .map_err(perr)?
            .label("P̄ (star), Ĉ (circle)")
            .legend(move |(x, y)| {
                EmptyElement::at((x + 6, y))
                    + PathElement::new(vec![(-5, 0), (5, 0)], s)
                    + PathElement::new(vec![(0, -5), (0, 5)], s)
                    + Circle::new((16, 0), 4, s)
            });
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .label_font((FAMILY, 16))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(perr)?;
    }
    Ok(())
}

/// `wind.png` (a wind that is not constant): the wind seen at Ĉ, at mid-cable and at the
/// tip against time, one panel each, its n1, n2, n3 components (timeseries.csv's columns).
/// A point whose wind is NaN (a position the GPU's series does not hold) draws no line, and
/// its panel says so.
pub fn wind_plot(path: &Path, run: &Run) -> Result<(), PlotError> {
    register_fonts();
    let rows: Vec<(f64, [f64; 9])> = run
        .timeseries
        .iter()
        .filter_map(|r| r.wind_seen_mps.map(|w| (r.t_s, w)))
        .filter(|(t, _)| t.is_finite())
        .collect();
    let finite = |w: &[f64; 9], p: usize| w[3 * p..3 * p + 3].iter().all(|x| x.is_finite());
    let t_max = rows.iter().map(|r| r.0).fold(0.0_f64, f64::max).max(1e-9);
    let mut values = vec![];
    for (_, w) in &rows {
        for p in (0..3).filter(|&p| finite(w, p)) {
            values.extend_from_slice(&w[3 * p..3 * p + 3]);
        }
    }
    let lo = values.iter().copied().fold(0.0_f64, f64::min);
    let hi = values.iter().copied().fold(0.0_f64, f64::max);
    let pad = 0.08 * (hi - lo).max(1e-9);
    let (lo, hi) = (lo - pad, hi + pad);
    render_png(path, (1200, 1000), |root| {
        let panels = root.split_evenly((3, 1));
        for (p, (area, title)) in panels
            .iter()
            .zip(["at Ĉ", "at mid-cable", "at the tip"])
            .enumerate()
        {
            let known = rows.iter().any(|(_, w)| finite(w, p));
            let caption = if known {
                format!("Wind {title}")
            } else {
                format!("Wind {title} (not recorded: the position is not in this run's series)")
            };
            let mut chart = ChartBuilder::on(area)
                .caption(caption, (FAMILY, 22))
                .margin(12)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t_max, lo..hi)
                .map_err(perr)?;
            chart
                .configure_mesh()
                .x_desc("t (s)")
                .y_desc("wind (m/s)")
                .label_style((FAMILY, 15))
                .axis_desc_style((FAMILY, 16))
                .light_line_style(RGBColor(235, 235, 235))
                .draw()
                .map_err(perr)?;
            for (c, name) in ["n1", "n2", "n3"].iter().enumerate() {
                let style = ShapeStyle {
                    color: color(c).to_rgba(),
                    filled: false,
                    stroke_width: 2,
                };
                chart
                    .draw_series(LineSeries::new(
                        rows.iter()
                            .filter(|(_, w)| finite(w, p))
                            .map(|(t, w)| (*t, w[3 * p + c])),
                        style,
                    ))
                    .map_err(perr)?
                    .label(format!("along {name}"))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .label_font((FAMILY, 15))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(perr)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The inked pixels (dark enough) of `text` drawn at 40 px into a 100 × 70 bitmap.
    fn ink(text: &str) -> Vec<(u32, u32)> {
        register_fonts();
        let (w, h) = (100u32, 70u32);
        let mut buf = vec![255u8; (w * h * 3) as usize];
        {
            let root = Marked(BitMapBackend::with_buffer(&mut buf, (w, h))).into_drawing_area();
            root.draw_text(text, &(FAMILY, 40).into_font().color(&BLACK), (20, 15))
                .unwrap();
            root.present().unwrap();
        }
        (0..h)
            .flat_map(|y| (0..w).map(move |x| (x, y)))
            .filter(|&(x, y)| buf[((y * w + x) * 3) as usize] < 128)
            .collect()
    }

    #[test]
    fn a_combining_macron_is_drawn_over_its_letter() {
        let t = ink("T x");
        let tbar = ink("T\u{304} x");
        let (x0, x1) = (
            t.iter().filter(|p| p.0 < 50).map(|p| p.0).min().unwrap(),
            t.iter().filter(|p| p.0 < 50).map(|p| p.0).max().unwrap(),
        );
        let top = t.iter().map(|p| p.1).min().unwrap();
        // The macron: the ink of T̄ above the T's own top row, and nothing else changed.
        let bar: Vec<_> = tbar.iter().filter(|p| p.1 < top).collect();
        assert!(
            bar.len() > 10,
            "no macron above the T: {} pixels",
            bar.len()
        );
        assert_eq!(
            tbar.iter().filter(|p| p.1 >= top).collect::<Vec<_>>(),
            t.iter().collect::<Vec<_>>()
        );
        // Over the T (±1 px of anti-aliasing): plotters alone draws it after the T and
        // inside its top bar.
        let (b0, b1) = (
            bar.iter().map(|p| p.0).min().unwrap(),
            bar.iter().map(|p| p.0).max().unwrap(),
        );
        assert!(
            b0 + 1 >= x0 && b1 <= x1 + 1,
            "macron {b0}..{b1}, T {x0}..{x1}"
        );
        assert!(
            b1 - b0 + 2 >= (x1 - x0) * 3 / 4,
            "macron {b0}..{b1}, T {x0}..{x1}"
        );
    }
}
