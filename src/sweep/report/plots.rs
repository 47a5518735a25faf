//! The report's figures (PNG, drawn through [`crate::output::figure`]): the running estimate
//! with its interval as a band (`convergence.png`), the peak-tension histograms (one panel
//! per metric on a shared axis, so no histogram hides under another) and the exceedance
//! curves (log tension axis where the values span decades, the strengths marked), and a
//! heatmap with its colour bar.

use crate::output::figure::{
    legend, legend_row, perr, render_png, tint, Area, Axes, Frame, Mark, PlotError,
    CATEGORY_COLOURS, FAMILY,
};
use crate::sweep::error::SweepError;
use crate::sweep::estimate::stats::wilson;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::collections::BTreeMap;
use std::path::Path;

pub const PALETTE: [RGBColor; 8] = CATEGORY_COLOURS;

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5 - lo.abs() * 0.05, hi + 0.5 + hi.abs() * 0.05)
    }
}

/// One running estimate with its interval: (x, estimate, low, high) per point.
pub struct EstimateBand<'a> {
    pub label: &'a str,
    pub band_label: &'a str,
    pub points: &'a [(f64, f64, f64, f64)],
}

/// The estimate as a line over its interval as a shaded band (`convergence.png`), the legend
/// in a row under the title. Returns the plot's frame.
pub fn band_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    est: &EstimateBand<'_>,
) -> Result<Frame, SweepError> {
    let pts = est.points;
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, e, lo, hi) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        for y in [e, lo, hi].into_iter().filter(|y| y.is_finite()) {
            y0 = y0.min(y);
            y1 = y1.max(y);
        }
    }
    let (x0, x1) = padded(x0, x1);
    let (y0, y1) = padded(y0, y1);
    let color = PALETTE[0];
    let mut frame = None;
    render_png(path, (900, 560), |root| {
        let root = root.titled(title, (FAMILY, 22)).map_err(perr)?;
        let (w, _) = root.dim_in_pixel();
        let entries = [
            (est.label.to_string(), Mark::Line(color, 2)),
            (est.band_label.to_string(), Mark::Swatch(tint(color, 0.25))),
        ];
        let (h, _) = legend_row(&root, (80, 2), w as i32 - 100, &entries, 14)?;
        let (_, plot) = root.split_vertically(h + 4);
        let mut chart = Axes::new(x_label, y_label).linear(&plot, x0..x1, y0..y1)?;
        let band: Vec<(f64, f64)> = pts
            .iter()
            .map(|p| (p.0, p.3))
            .chain(pts.iter().rev().map(|p| (p.0, p.2)))
            .filter(|p| p.1.is_finite())
            .collect();
        chart
            .draw_series(std::iter::once(Polygon::new(
                band,
                tint(color, 0.25).filled(),
            )))
            .map_err(perr)?;
        chart
            .draw_series(LineSeries::new(
                pts.iter().map(|p| (p.0, p.1)),
                color.stroke_width(2),
            ))
            .map_err(perr)?;
        frame = Some(Frame::of(&chart));
        Ok(())
    })?;
    Ok(frame.expect("drawn"))
}

/// The tension axis of a figure: log where the positive values span more than a decade.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TensionAxis {
    pub lo: f64,
    pub hi: f64,
    pub log: bool,
}

impl TensionAxis {
    /// Covers the values and the strengths.
    pub fn new<'a>(values: impl Iterator<Item = &'a f64>, strengths: &'a [f64]) -> TensionAxis {
        let (mut lo, mut hi, mut lo_pos) = (f64::INFINITY, f64::NEG_INFINITY, f64::INFINITY);
        for &v in values.chain(strengths.iter()).filter(|v| v.is_finite()) {
            lo = lo.min(v);
            hi = hi.max(v);
            if v > 0.0 {
                lo_pos = lo_pos.min(v);
            }
        }
        if hi.partial_cmp(&lo) != Some(std::cmp::Ordering::Greater) {
            let (lo, hi) = padded(lo, hi);
            return TensionAxis { lo, hi, log: false };
        }
        if lo_pos.is_finite() && hi / lo_pos > 10.0 {
            // Values ≤ 0 (a slack fibre) sit at the left edge of a log axis.
            TensionAxis {
                lo: lo_pos / 1.1,
                hi: hi * 1.1,
                log: true,
            }
        } else {
            let (lo, hi) = padded(lo.min(0.0).max(lo), hi);
            TensionAxis { lo, hi, log: false }
        }
    }

    /// `n + 1` points from lo to hi, geometric on a log axis.
    pub fn points(&self, n: usize) -> Vec<f64> {
        (0..=n)
            .map(|i| {
                let f = i as f64 / n as f64;
                if self.log {
                    self.lo * (self.hi / self.lo).powf(f)
                } else {
                    self.lo + (self.hi - self.lo) * f
                }
            })
            .collect()
    }

    fn clamp(&self, v: f64) -> f64 {
        v.clamp(self.lo, self.hi)
    }
}

/// Draws `draw` on a chart with the tension axis `x` (linear or log) and y in `y`.
fn with_tension_chart<F>(
    root: &Area<'_>,
    title: Option<&str>,
    x: TensionAxis,
    y: (f64, f64),
    y_label: &str,
    draw: F,
) -> Result<(), PlotError>
where
    F: FnOnce(&mut dyn FnMut(TensionDraw) -> Result<(), PlotError>) -> Result<(), PlotError>,
{
    let counts = y_label == "deployments";
    let mut axes = Axes::new("tension (N)", y_label).areas(14, 45, 65);
    if let Some(t) = title {
        axes = axes.caption(t, 20);
    }
    macro_rules! body {
        ($chart:expr, $log:expr) => {{
            let mut chart = $chart;
            axes.mesh(&mut chart)
                // plotters labels a log axis at the powers of ten only: 1-2-5 ticks below.
                .x_label_formatter(&|v: &f64| if $log { String::new() } else { nice(*v) })
                .y_label_formatter(&|v: &f64| {
                    // Counts are whole deployments.
                    if counts && v.fract() != 0.0 {
                        String::new()
                    } else {
                        nice(*v)
                    }
                })
                .draw()
                .map_err(perr)?;
            if $log {
                let ticks = log_ticks(x.lo, x.hi);
                let grid = RGBColor(200, 200, 200);
                chart
                    .draw_series(
                        ticks.iter().map(|&t| {
                            PathElement::new(vec![(t, y.0), (t, y.1)], grid.stroke_width(1))
                        }),
                    )
                    .map_err(perr)?;
                let font = (FAMILY, 14).into_font().color(&BLACK);
                // backend pixels, relative to the area the labels are drawn on (a panel)
                let (bx, by) = root.get_base_pixel();
                for &t in &ticks {
                    let (px, py) = chart.backend_coord(&(t, y.0));
                    let (px, py) = (px - bx, py - by);
                    let label = format!("{t}");
                    let (w, _) = root.estimate_text_size(&label, &font).map_err(perr)?;
                    root.draw(&Text::new(label, (px - w as i32 / 2, py + 6), font.clone()))
                        .map_err(perr)?;
                }
            }
            let mut labelled = false;
            draw(&mut |d: TensionDraw| {
                match d {
                    TensionDraw::Line(pts, color, label, width) => {
                        let s = chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(width)))
                            .map_err(perr)?;
                        if let Some(label) = label {
                            labelled = true;
                            s.label(label).legend(move |(x, y)| {
                                PathElement::new(
                                    vec![(x, y), (x + 18, y)],
                                    color.stroke_width(width),
                                )
                            });
                        }
                    }
                    TensionDraw::Band(pts, color) => {
                        chart
                            .draw_series(std::iter::once(Polygon::new(pts, color.mix(0.2))))
                            .map_err(perr)?;
                    }
                    TensionDraw::Bars(bars, color) => {
                        chart
                            .draw_series(bars.into_iter().map(|(a, b, h)| {
                                Rectangle::new([(a, 0.0), (b, h)], tint(color, 0.35).filled())
                            }))
                            .map_err(perr)?;
                    }
                    TensionDraw::Dots(pts, color) => {
                        chart
                            .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, color.filled())))
                            .map_err(perr)?;
                    }
                    TensionDraw::Strength(s) => {
                        let c = RGBColor(90, 90, 90);
                        chart
                            .draw_series(DashedLineSeries::new(
                                [(s, y.0), (s, y.1)],
                                6,
                                4,
                                c.stroke_width(1),
                            ))
                            .map_err(perr)?;
                        chart
                            .draw_series(std::iter::once(Text::new(
                                format!("{s} N"),
                                (s, y.1),
                                (FAMILY, 13).into_font().color(&c),
                            )))
                            .map_err(perr)?;
                    }
                }
                Ok(())
            })?;
            if labelled {
                legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
            }
        }};
    }
    let mut b = axes.builder(root);
    if x.log {
        body!(
            b.build_cartesian_2d((x.lo..x.hi).log_scale(), y.0..y.1)
                .map_err(perr)?,
            true
        )
    } else {
        body!(
            b.build_cartesian_2d(x.lo..x.hi, y.0..y.1).map_err(perr)?,
            false
        )
    }
    Ok(())
}

/// Stroke widths: the first curve (max_tension_n, the others' maximum) wide, so that it
/// still shows where another curve runs on it.
fn width(i: usize) -> u32 {
    if i == 0 {
        5
    } else {
        2
    }
}

/// A tick label: at most 6 decimals, no float noise.
fn nice(v: f64) -> String {
    format!("{}", (v * 1e6).round() / 1e6)
}

/// The 1-2-5 ticks (×10^k) inside [lo, hi] (lo > 0).
fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in [1.0, 2.0, 5.0] {
            // Rounded to the decade's digits, so labels print as 0.2, not 0.20000000000000001.
            let t = format!("{:.12e}", m * decade)
                .parse::<f64>()
                .unwrap_or(m * decade);
            if t >= lo && t <= hi {
                out.push(t);
            }
        }
        decade *= 10.0;
    }
    out
}

/// One drawing command on a tension chart.
pub enum TensionDraw {
    /// A curve, its legend label and its stroke width (px).
    Line(Vec<(f64, f64)>, RGBColor, Option<String>, u32),
    Band(Vec<(f64, f64)>, RGBColor),
    /// (from, to, height) bars.
    Bars(Vec<(f64, f64, f64)>, RGBColor),
    Dots(Vec<(f64, f64)>, RGBColor),
    /// A strength: a dashed vertical line, labelled.
    Strength(f64),
}

/// The histograms of several tension metrics, one panel each, stacked on one tension axis
/// (log where they span decades) with the same bins and count scale, the strengths marked:
/// metrics that share most values (the peak at Ĉ is often the peak of the whole cable) each
/// stay in sight, where bars drawn over each other hid one under the others.
pub fn tension_histogram(
    path: &Path,
    title: &str,
    series: &[(String, Vec<f64>)],
    strengths: &[f64],
) -> Result<TensionAxis, SweepError> {
    let axis = TensionAxis::new(series.iter().flat_map(|s| s.1.iter()), strengths);
    let edges = axis.points(40);
    let counts: Vec<Vec<f64>> = series
        .iter()
        .map(|(_, v)| {
            let mut c = vec![0.0; edges.len() - 1];
            for &x in v {
                let x = axis.clamp(x);
                let b = edges.partition_point(|&e| e <= x).clamp(1, edges.len() - 1) - 1;
                c[b] += 1.0;
            }
            c
        })
        .collect();
    let top = counts
        .iter()
        .flatten()
        .copied()
        .fold(1.0, f64::max)
        .max(1.0)
        * 1.12;
    let panels = series.len().max(1) as u32;
    render_png(path, (900, 60 + 210 * panels), |root| {
        let root = root.titled(title, (FAMILY, 22)).map_err(perr)?;
        let areas = root.split_evenly((panels as usize, 1));
        for (i, (((label, _), c), area)) in series.iter().zip(&counts).zip(&areas).enumerate() {
            let color = PALETTE[i % PALETTE.len()];
            with_tension_chart(area, Some(label), axis, (0.0, top), "deployments", |d| {
                let bars = c
                    .iter()
                    .enumerate()
                    .filter(|(_, &h)| h > 0.0)
                    .map(|(b, &h)| (edges[b], edges[b + 1], h))
                    .collect();
                d(TensionDraw::Bars(bars, color))?;
                // The outline as a step line.
                let mut step = vec![(edges[0], 0.0)];
                for (b, &h) in c.iter().enumerate() {
                    step.push((edges[b], h));
                    step.push((edges[b + 1], h));
                }
                step.push((edges[edges.len() - 1], 0.0));
                d(TensionDraw::Line(step, color, None, 2))?;
                for &s in strengths {
                    d(TensionDraw::Strength(s))?;
                }
                Ok(())
            })?;
        }
        Ok(())
    })?;
    Ok(axis)
}

/// A metric's exceedance curve: its finite values (sorted) out of `n` deployments (the
/// others count as not exceeding), and the estimates tabulated at the strengths.
pub struct ExceedanceCurve {
    pub label: String,
    pub sorted: Vec<f64>,
    pub n: u64,
    pub at_strengths: Vec<(f64, f64)>,
}

/// P(metric > T) against T for each curve, with its Wilson band at `confidence`, the
/// strengths marked and the tabulated estimates as dots.
pub fn exceedance_plot(
    path: &Path,
    title: &str,
    curves: &[ExceedanceCurve],
    strengths: &[f64],
    confidence: f64,
) -> Result<TensionAxis, SweepError> {
    let axis = TensionAxis::new(curves.iter().flat_map(|c| c.sorted.iter()), strengths);
    let ts = axis.points(240);
    render_png(path, (900, 560), |root| {
        with_tension_chart(
            root,
            Some(title),
            axis,
            (0.0, 1.05),
            "P(metric > tension)",
            |d| {
                for (i, c) in curves.iter().enumerate() {
                    let color = PALETTE[i % PALETTE.len()];
                    let (mut est, mut lo, mut hi) = (vec![], vec![], vec![]);
                    for &t in &ts {
                        let k = (c.sorted.len() - c.sorted.partition_point(|&v| v <= t)) as u64;
                        let w = wilson(k, c.n, confidence);
                        est.push((t, k as f64 / c.n.max(1) as f64));
                        lo.push((t, w.lo));
                        hi.push((t, w.hi));
                    }
                    let band: Vec<(f64, f64)> =
                        hi.into_iter().chain(lo.into_iter().rev()).collect();
                    d(TensionDraw::Band(band, color))?;
                    d(TensionDraw::Line(
                        est,
                        color,
                        Some(c.label.clone()),
                        width(i),
                    ))?;
                    let dots = c
                        .at_strengths
                        .iter()
                        .map(|&(s, p)| (axis.clamp(s), p))
                        .collect();
                    d(TensionDraw::Dots(dots, color))?;
                }
                for &s in strengths {
                    d(TensionDraw::Strength(s))?;
                }
                Ok(())
            },
        )
    })?;
    Ok(axis)
}

fn ramp(t: f64) -> RGBColor {
    // A blue → yellow ramp (viridis-like endpoints).
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * t) as u8;
    RGBColor(lerp(68.0, 253.0), lerp(1.0, 231.0), lerp(84.0, 37.0))
}

/// Heatmap of `cells[(ix, iy)]` over categorical axes, with a colour bar of `metric`.
pub fn heatmap(
    path: &Path,
    title: &str,
    metric: &str,
    x: (&str, &[String]),
    y: (&str, &[String]),
    cells: &BTreeMap<(usize, usize), f64>,
) -> Result<(), SweepError> {
    let lo = cells.values().copied().fold(f64::INFINITY, f64::min);
    let hi = cells.values().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi > lo { (lo, hi) } else { padded(lo, hi) };
    render_png(path, (1000, 600), |root| {
        let (main, bar) = root.split_horizontally(860);
        let (nx, ny) = (x.1.len(), y.1.len());
        let xs = x.1.to_vec();
        let ys = y.1.to_vec();
        let longest = ys.iter().map(|s| s.chars().count()).max().unwrap_or(4) as u32;
        let axes = Axes::new(x.0, y.0).caption(title, 20).fonts(13, 15).areas(
            12,
            45,
            30 + 8 * longest.min(30),
        );
        let mut chart = axes
            .builder(&main)
            .build_cartesian_2d(
                (0..nx.saturating_sub(1)).into_segmented(),
                (0..ny.saturating_sub(1)).into_segmented(),
            )
            .map_err(perr)?;
        let label = |names: &[String], v: &SegmentValue<usize>| match v {
            SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
            _ => String::new(),
        };
        axes.mesh(&mut chart)
            .disable_mesh()
            .x_labels(nx + 1)
            .y_labels(ny + 1)
            .x_label_formatter(&|v| label(&xs, v))
            .y_label_formatter(&|v| label(&ys, v))
            .draw()
            .map_err(perr)?;
        let span = hi - lo;
        chart
            .draw_series(cells.iter().map(|(&(ix, iy), &v)| {
                Rectangle::new(
                    [
                        (SegmentValue::Exact(ix), SegmentValue::Exact(iy)),
                        (SegmentValue::Exact(ix + 1), SegmentValue::Exact(iy + 1)),
                    ],
                    ramp((v - lo) / span).filled(),
                )
            }))
            .map_err(perr)?;
        // The value in each cell, dark on the light end of the ramp and light on the dark end.
        let value_font = |v: f64| {
            let t = (v - lo) / span;
            let c = if t.is_finite() && t > 0.55 {
                BLACK
            } else {
                WHITE
            };
            (FAMILY, 14)
                .into_font()
                .color(&c)
                .pos(Pos::new(HPos::Center, VPos::Center))
        };
        chart
            .draw_series(cells.iter().map(|(&(ix, iy), &v)| {
                Text::new(
                    nice_value(v),
                    (SegmentValue::CenterOf(ix), SegmentValue::CenterOf(iy)),
                    value_font(v),
                )
            }))
            .map_err(perr)?;
        // The colour bar: the ramp against the metric's values.
        let mut cb = ChartBuilder::on(&bar)
            .margin_top(50)
            .margin_bottom(57)
            .margin_right(10)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(perr)?;
        cb.configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(metric)
            .label_style((FAMILY, 12))
            .draw()
            .map_err(perr)?;
        let steps = 100;
        cb.draw_series((0..steps).map(|i| {
            let (a, b) = (i as f64 / steps as f64, (i + 1) as f64 / steps as f64);
            Rectangle::new(
                [(0.0, lo + a * span), (1.0, lo + b * span)],
                ramp((a + b) / 2.0).filled(),
            )
        }))
        .map_err(perr)?;
        Ok(())
    })?;
    Ok(())
}

/// A cell's value in four significant figures (1266.7, 80.96, 0.5012).
fn nice_value(v: f64) -> String {
    if !v.is_finite() {
        return format!("{v}");
    }
    let digits = if v == 0.0 {
        0
    } else {
        (3 - v.abs().log10().floor() as i32).clamp(0, 6) as usize
    };
    format!("{v:.digits$}")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::testing::{decode, figure_path, has_colour_near};

    fn rgb(c: RGBColor) -> [u8; 3] {
        [c.0, c.1, c.2]
    }

    /// The interval is a shaded band: its tint fills the space between the estimate and the
    /// bounds (main drew three lines with white between them).
    #[test]
    fn the_interval_is_a_band() {
        let points: Vec<(f64, f64, f64, f64)> = (1..=20)
            .map(|k| {
                let x = k as f64 * 10.0;
                (
                    x,
                    0.5,
                    0.5 - 2.0 / (k as f64).sqrt() * 0.2,
                    0.5 + 2.0 / (k as f64).sqrt() * 0.2,
                )
            })
            .collect();
        let (_dir, path) = figure_path("convergence.png");
        let frame = band_plot(
            &path,
            "running estimate",
            "rows",
            "probability",
            &EstimateBand {
                label: "estimate",
                band_label: "95 % interval",
                points: &points,
            },
        )
        .unwrap();
        let img = decode(&path);
        let band = rgb(tint(PALETTE[0], 0.25));
        for &(x, e, lo, hi) in &points[2..19] {
            // half-way between the estimate and each bound: the band's tint (±2 per channel:
            // an opaque fill, no blending)
            for y in [0.5 * (e + hi), 0.5 * (e + lo)] {
                assert!(
                    has_colour_near(&img, frame.px(x, y), 0, band, 2),
                    "no band at ({x}, {y})"
                );
            }
            // the estimate on it
            assert!(has_colour_near(
                &img,
                frame.px(x, e),
                1,
                rgb(PALETTE[0]),
                30
            ));
        }
        // outside the interval: no band
        let (x, _, _, hi) = points[10];
        assert!(!has_colour_near(&img, frame.px(x, hi + 0.05), 0, band, 2));
    }

    /// Two metrics with the same values: each has its own panel with its colour's bars (drawn
    /// on one axis, the second hid the first entirely).
    #[test]
    fn no_histogram_hides_under_another() {
        let values: Vec<f64> = (0..200).map(|k| 3.0 + (k % 37) as f64 * 0.1).collect();
        let series = vec![
            ("max_tension_n".to_string(), values.clone()),
            ("max_tension_c_n".to_string(), values),
        ];
        let (_dir, path) = figure_path("hist.png");
        tension_histogram(&path, "peaks", &series, &[]).unwrap();
        let img = decode(&path);
        // the panels split the height evenly under the 60 px title: count each colour's
        // bar pixels per half
        let (w, h) = img.dimensions();
        let count = |c: [u8; 3], rows: std::ops::Range<u32>| {
            rows.flat_map(|y| (0..w).map(move |x| (x, y)))
                .filter(|&(x, y)| {
                    img.get_pixel(x, y)
                        .0
                        .iter()
                        .zip(c)
                        .all(|(a, b)| a.abs_diff(b) <= 2)
                })
                .count()
        };
        let mid = 60 + (h - 60) / 2;
        for (i, rows) in [(0usize, 0..mid), (1, mid..h)] {
            let bars = rgb(tint(PALETTE[i], 0.35));
            let other = rgb(tint(PALETTE[1 - i], 0.35));
            assert!(
                count(bars, rows.clone()) > 2000,
                "panel {i}: no bars of its colour"
            );
            assert_eq!(count(other, rows), 0, "panel {i}: the other metric's bars");
        }
    }
}
