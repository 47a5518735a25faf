//! The run's figures as PNG: `tension.png` (the paper's Fig. 4, tension at Ĉ against time,
//! several runs on one figure), `snapshots.png` (Fig. 3, the cable at the snapshot times
//! with TP dashed and TC dotted, in a side view x–y and a plan view x–z, at equal aspect or
//! with the exaggeration written on the panel) and `wind.png`. Drawn through
//! [`super::figure`].

use super::figure::{
    legend, legend_row, perr, pick, render_png, star_strokes, Area, Axes, Frame, Mark, FAMILY,
    RUN_COLOURS,
};
pub use super::figure::{register_fonts, Marked, PlotError};
use super::records::{Run, SnapshotRow};
use crate::model::Model;
use crate::trajectory::Vec3;
use plotters::prelude::*;
use std::path::Path;

fn color(i: usize) -> RGBColor {
    pick(&RUN_COLOURS, i)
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

/// A text on the tension plot: at time `t`, in the colour of run `run`, with a vertical line
/// (an event) or without (a peak cut off the axis).
#[derive(Debug, Clone, PartialEq)]
struct TensionNote {
    t: f64,
    text: String,
    run: usize,
    line: bool,
}

/// Every text of the tension plot whose axis ends at `y_hi`: each run's events, and each
/// run's peak above `y_hi` as one "off scale" note (in `compare` too: one per run, in its
/// colour, never a second one for the figure); each text once (the same event in several
/// runs is labelled by the first).
fn tension_notes(runs: &[(&str, &Run)], y_hi: f64) -> Vec<TensionNote> {
    let mut notes: Vec<TensionNote> = vec![];
    let mut push = |n: TensionNote| {
        if !notes.iter().any(|m| m.text == n.text) {
            notes.push(n);
        }
    };
    for (i, (_, run)) in runs.iter().enumerate() {
        for (t, what) in tension_markers(run) {
            if t.is_finite() {
                push(TensionNote {
                    t,
                    text: format!(" {what} ({t:.3} s)"),
                    run: i,
                    line: true,
                });
            }
        }
        let peak = run
            .timeseries
            .iter()
            .filter(|r| r.tension_c_n.is_finite() && r.t_s.is_finite())
            .max_by(|a, b| a.tension_c_n.total_cmp(&b.tension_c_n));
        if let Some(r) = peak.filter(|r| r.tension_c_n > y_hi) {
            push(TensionNote {
                t: r.t_s,
                text: format!(
                    " ↑ off scale: peak {:.1} N at {:.3} s",
                    r.tension_c_n, r.t_s
                ),
                run: i,
                line: false,
            });
        }
    }
    notes
}

/// The paper's Fig. 4: tension at Ĉ against time, one curve per run (the first solid, the
/// others dashed), with vertical dashed markers at payout start, container empty and
/// disconnections. Non-finite tensions (an arrest impulse) are skipped; an isolated spike is
/// cut off the axis and its value written on the figure.
pub fn tension_plot(path: &Path, runs: &[(&str, &Run)]) -> Result<(), PlotError> {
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
        let mut chart = Axes::new("t (s)", "tension at Ĉ (N)")
            .caption("Cable tension at Ĉ", 28)
            .fonts(18, 20)
            .areas(20, 50, 70)
            .linear(root, 0.0..t_max, y_lo..y_hi)?;

        for (i, ((label, _), pts)) in runs.iter().zip(&curves).enumerate() {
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
        }
        // Stacked in rows below the legend; notes far apart in time share a row.
        let mut placed: Vec<(f64, String, usize)> = vec![];
        for TensionNote {
            t,
            text,
            run: i,
            line,
        } in tension_notes(runs, y_hi)
        {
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
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 18)?;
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
/// time. Top panel: side view (n1 across, n2 up); bottom: plan view (n1 across, n3 up). Each
/// view at equal aspect (a metre as long up as across), unless the cable would then be a flat
/// line: then the vertical scale is exaggerated by a 1-2-5 factor written on the panel. The
/// legend sits in a row under the title, outside both views, its marks drawn as plotted.
pub fn snapshots_plot(path: &Path, model: &Model, run: &Run) -> Result<(), PlotError> {
    render_png(path, (1400, 1100), |root| {
        let root = root
            .titled("Snapshots of the cable", (FAMILY, 28))
            .map_err(perr)?;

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

        let (w, _) = root.dim_in_pixel();
        let times: Vec<f64> = cable.iter().map(|c| c.0).collect();
        let (legend_h, _) =
            legend_row(&root, (80, 4), w as i32 - 100, &snapshot_legend(&times), 16)?;
        let (_, views) = root.split_vertically(legend_h + 8);
        let panels = views.split_evenly((2, 1));
        for (panel, (axis, view_name, y_name)) in panels.iter().zip([
            (1usize, "side view", "y (m), n2 up"),
            (2, "plan view", "z (m), n3"),
        ]) {
            let view = |p: &Vec3| (p.x, p[axis]);
            draw_view(
                panel,
                view_name,
                y_name,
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

const GREY: RGBColor = RGBColor(90, 90, 90);
/// Ĉ's circle on the snapshots (px).
const C_RADIUS: u32 = 6;

/// The snapshot legend: the tracks, the links' origins, the markers, one line per time.
fn snapshot_legend(times: &[f64]) -> Vec<(String, Mark)> {
    let mut entries = vec![
        ("TP (dashed)".to_string(), Mark::Dashed(GREY, 8, 6)),
        ("TC (dotted)".to_string(), Mark::Dotted(GREY, 1, 5)),
        (
            "from C (heavy) / from P (light)".to_string(),
            Mark::Pair(BLACK, origin_width("c"), origin_width("p")),
        ),
        ("P̄ (star)".to_string(), Mark::Star(BLACK)),
        ("Ĉ (circle)".to_string(), Mark::Ring(BLACK, C_RADIUS)),
    ];
    for (i, t) in times.iter().enumerate() {
        entries.push((format!("t = {t} s"), Mark::Line(color(i), 2)));
    }
    entries
}

type Pt = (f64, f64);

/// A tick label in metres: no float noise and never "−0".
fn metres(v: f64) -> String {
    let r = (v * 1e6).round() / 1e6;
    format!("{}", r + 0.0)
}

/// The largest of 1, 2, 5, 10, 20, … not above `x` (1 below 1).
fn one_two_five_below(x: f64) -> f64 {
    if !(x.is_finite() && x >= 1.0) {
        return 1.0;
    }
    let decade = 10f64.powf(x.log10().floor());
    [5.0, 2.0, 1.0]
        .into_iter()
        .map(|m| m * decade)
        .find(|&v| v <= x)
        .unwrap_or(decade)
}

/// The ranges of a map-like view of the points' bounding box `(x0, x1, y0, y1)` in a plot of
/// `w × h` px: equal metres per pixel across and up (the shorter side widened about its
/// centre), unless the content would then fill less than a fifth of the height: then the
/// vertical scale is exaggerated by the 1-2-5 factor that fills it most, at most 80 %. A
/// planar view (no extent up) is centred on its line. Returns (x range, y range, factor).
pub(crate) fn view_ranges(
    (x0, x1, y0, y1): (f64, f64, f64, f64),
    (w, h): (f64, f64),
) -> ((f64, f64), (f64, f64), f64) {
    let dx = (x1 - x0).max(1e-6) * 1.1;
    let dy = (y1 - y0).max(0.0) * 1.1;
    let (xc, yc) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let per_px = (dx / w).max(dy / h);
    let mut factor = 1.0;
    let planar = dy <= 1e-9 * dx;
    if !planar && dy / (per_px * h) < 0.2 {
        factor = one_two_five_below(0.8 * per_px * h / dy).max(1.0);
    }
    let (half_x, half_y) = (0.5 * per_px * w, 0.5 * per_px * h / factor);
    (
        (xc - half_x, xc + half_x),
        (yc - half_y, yc + half_y),
        factor,
    )
}

/// One view of the snapshots on `area`: its frame and its vertical exaggeration.
#[allow(clippy::too_many_arguments)]
fn draw_view(
    area: &Area<'_>,
    view_name: &str,
    y_name: &str,
    tp: &[Pt],
    tc: &[Pt],
    cable: &[(f64, Vec<(Pt, &str)>)],
    markers: &[(f64, Pt, Pt)],
) -> Result<(Frame, f64), PlotError> {
    let all = tp
        .iter()
        .chain(tc)
        .chain(cable.iter().flat_map(|(_, v)| v.iter().map(|(p, _)| p)))
        .chain(markers.iter().flat_map(|(_, p, c)| [p, c]))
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
    let axes = |caption: String| {
        Axes::new("x (m)", y_name)
            .caption(caption, 18)
            .fonts(16, 18)
            .areas(15, 45, 75)
    };
    // The plot's size in pixels: the same caption and label areas on a provisional range.
    let probe = axes(format!("{view_name}, equal aspect"))
        .builder(area)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)
        .map_err(perr)?;
    let (px, py) = probe.plotting_area().get_pixel_range();
    let size = ((px.end - px.start) as f64, (py.end - py.start) as f64);
    let ((x0, x1), (y0, y1), factor) = view_ranges((x0, x1, y0, y1), size);
    let caption = if factor > 1.0 {
        format!("{view_name}, vertical scale exaggerated ×{factor}")
    } else {
        format!("{view_name}, equal aspect")
    };
    let axes = axes(caption);
    let mut chart = axes
        .builder(area)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(perr)?;
    axes.mesh(&mut chart)
        .x_label_formatter(&|v| metres(*v))
        .y_label_formatter(&|v| metres(*v))
        .draw()
        .map_err(perr)?;

    let grey = ShapeStyle {
        color: GREY.to_rgba(),
        filled: false,
        stroke_width: 1,
    };
    chart
        .draw_series(DashedLineSeries::new(tp.iter().copied(), 8, 6, grey))
        .map_err(perr)?;
    chart
        .draw_series(DottedLineSeries::new(tc.iter().copied(), 0, 5, |c| {
            Circle::new(c, 1, GREY.filled())
        }))
        .map_err(perr)?;

    for (i, (_, pts)) in cable.iter().enumerate() {
        let c = color(i);
        // Runs of consecutive links with the same origin, drawn as one polyline each.
        let mut k = 1;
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
            chart
                .draw_series(LineSeries::new(line, style))
                .map_err(perr)?;
        }
    }
    for (i, (_, p_bar, c_hat)) in markers.iter().enumerate() {
        let s = color(i).stroke_width(2);
        let [a, b, c, d] = star_strokes();
        let star = EmptyElement::at(*p_bar)
            + PathElement::new(a, s)
            + PathElement::new(b, s)
            + PathElement::new(c, s)
            + PathElement::new(d, s);
        chart.draw_series(std::iter::once(star)).map_err(perr)?;
        chart
            .draw_series(std::iter::once(Circle::new(*c_hat, C_RADIUS, s)))
            .map_err(perr)?;
    }
    Ok((Frame::of(&chart), factor))
}

/// `wind.png` (a wind that is not constant): the wind seen at Ĉ, at mid-cable and at the
/// tip against time, one panel each, its n1, n2, n3 components (timeseries.csv's columns).
/// A point whose wind is NaN (a position the GPU's series does not hold) draws no line, and
/// its panel says so.
pub fn wind_plot(path: &Path, run: &Run) -> Result<(), PlotError> {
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
            let mut chart = Axes::new("t (s)", "wind (m/s)")
                .caption(caption, 22)
                .fonts(15, 16)
                .areas(12, 40, 70)
                .linear(area, 0.0..t_max, lo..hi)?;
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
            legend(&mut chart, SeriesLabelPosition::UpperRight, 15)?;
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::render_rgb;
    use crate::output::records::TimeseriesRow;

    fn ts(t_s: f64, tension_c_n: f64) -> TimeseriesRow {
        TimeseriesRow {
            t_s,
            tension_c_n,
            payout_c_m: 0.0,
            links_c: 0,
            links_p: 0,
            max_tension_n: tension_c_n,
            n_links: 1,
            first_link_m: 1.0,
            first_link_rate_mps: 0.0,
            release_speed_mps: 0.0,
            tip_drift_m: 0.0,
            event: String::new(),
            wind_seen_mps: None,
        }
    }

    /// A run whose tension at Ĉ is 4 N but for one spike of `peak` at 2 s.
    fn spiky(peak: f64) -> Run {
        let mut run = Run {
            timeseries: (0..=400)
                .map(|k| {
                    let t = k as f64 * 0.01;
                    ts(t, if k == 200 { peak } else { 4.0 })
                })
                .collect(),
            ..Run::default()
        };
        run.summary.t_end_s = 4.0;
        run
    }

    /// One "off scale" note per run whose peak is cut off the axis, never a second one for
    /// the same peak (main drew a per-run note and a figure-wide one over each other).
    #[test]
    fn an_off_scale_peak_is_noted_once_per_run() {
        let a = spiky(1266.7);
        let off = |notes: &[TensionNote]| {
            notes
                .iter()
                .filter(|n| n.text.contains("off scale"))
                .map(|n| (n.run, n.text.clone()))
                .collect::<Vec<_>>()
        };
        let one = off(&tension_notes(&[("a", &a)], 7.2));
        assert_eq!(
            one,
            vec![(0, " ↑ off scale: peak 1266.7 N at 2.000 s".into())]
        );
        // compare: each run its own note, in its colour
        let b = spiky(900.0);
        let two = off(&tension_notes(&[("a", &a), ("b", &b)], 7.2));
        assert_eq!(two.len(), 2);
        assert_eq!((two[0].0, two[1].0), (0, 1));
        // a peak on the axis: no note
        assert!(off(&tension_notes(&[("a", &a)], 2000.0)).is_empty());
    }

    /// Equal aspect where the content is not flat: the same metres per pixel across and up.
    #[test]
    fn a_view_is_at_equal_aspect() {
        let (x, y, factor) = view_ranges((-60.0, 350.0, -16.0, 35.0), (1200.0, 400.0));
        assert_eq!(factor, 1.0);
        let (sx, sy) = ((x.1 - x.0) / 1200.0, (y.1 - y.0) / 400.0);
        assert!((sx / sy - 1.0).abs() < 1e-12, "{sx} m/px across, {sy} up");
        // everything inside
        assert!(x.0 < -60.0 && x.1 > 350.0 && y.0 < -16.0 && y.1 > 35.0);
        // a tall content widens the x range instead
        let (x, y, factor) = view_ranges((0.0, 10.0, 0.0, 100.0), (1200.0, 400.0));
        assert_eq!(factor, 1.0);
        assert!(((x.1 - x.0) / 1200.0 / ((y.1 - y.0) / 400.0) - 1.0).abs() < 1e-12);
    }

    /// A nearly flat view is exaggerated by a 1-2-5 factor, stated: the metres per pixel up
    /// are the ones across divided by it.
    #[test]
    fn a_flat_view_states_its_exaggeration() {
        let (x, y, factor) = view_ranges((0.0, 400.0, -1.0, 1.0), (1200.0, 400.0));
        // equal aspect: 2.2 m of content in 147 m of height (1.5 %); ×50 fills 73 %
        assert_eq!(factor, 50.0);
        let (sx, sy) = ((x.1 - x.0) / 1200.0, (y.1 - y.0) / 400.0);
        assert!((sx / sy - factor).abs() < 1e-9);
        assert!(y.0 < -1.0 && y.1 > 1.0);
    }

    /// The planar case (no extent up): centred on its line at equal aspect, ticks never "−0".
    #[test]
    fn a_planar_view_has_a_real_axis() {
        let (x, y, factor) = view_ranges((-60.0, 350.0, 0.0, 0.0), (1200.0, 400.0));
        assert_eq!(factor, 1.0);
        assert!((y.0 + y.1).abs() < 1e-9 && y.1 > 50.0, "{y:?}");
        assert!(((x.1 - x.0) / 1200.0 / ((y.1 - y.0) / 400.0) - 1.0).abs() < 1e-12);
        assert_eq!(metres(-0.0), "0");
        assert_eq!(metres(-1e-9), "0");
        assert_eq!(metres(-12.5), "-12.5");
    }

    /// The ink (dark pixels) of a 17 × 17 window around `at`.
    fn ink(buf: &[u8], w: u32, at: (i32, i32)) -> Vec<bool> {
        let mut out = vec![];
        for dy in -8..=8 {
            for dx in -8..=8 {
                let (x, y) = ((at.0 + dx) as u32, (at.1 + dy) as u32);
                let i = ((y * w + x) * 3) as usize;
                out.push(buf[i] < 128 && buf[i + 1] < 128 && buf[i + 2] < 128);
            }
        }
        out
    }

    /// The legend's P̄ and Ĉ marks are the plotted ones, pixel for pixel (main's legend drew
    /// a plus for the star and a smaller circle).
    #[test]
    fn the_legend_marks_are_drawn_as_plotted() {
        let (w, h) = (900u32, 500u32);
        let mut centres = vec![];
        let mut plotted = vec![];
        let buf = render_rgb((w, h), |root| {
            let (lh, c) = legend_row(root, (20, 4), 860, &snapshot_legend(&[1.0]), 16)?;
            centres = c;
            let (_, area) = root.split_vertically(lh + 40);
            let line = [((0.0, 0.0), "c"), ((100.0, 20.0), "c")];
            let (frame, _) = draw_view(
                &area,
                "side view",
                "y (m)",
                &[(0.0, 0.0), (100.0, 40.0)],
                &[(0.0, 0.0), (-50.0, 10.0)],
                &[(1.0, line.to_vec())],
                &[(1.0, (80.0, -10.0), (-30.0, 35.0))],
            )?;
            plotted = vec![frame.px(80.0, -10.0), frame.px(-30.0, 35.0)];
            Ok(())
        })
        .unwrap();
        // entries: TP, TC, origins, P̄, Ĉ, t = 1 s; the run's marks are black (colour 0)
        for (legend_at, plot_at) in [(centres[3], plotted[0]), (centres[4], plotted[1])] {
            let (a, b) = (ink(&buf, w, legend_at), ink(&buf, w, plot_at));
            let same = a.iter().zip(&b).filter(|(p, q)| p == q).count();
            // ±1 px of rounding of the plotted position: at least 90 % of the window alike
            let shifted = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .map(|(dx, dy)| {
                    let b = ink(&buf, w, (plot_at.0 + dx, plot_at.1 + dy));
                    a.iter().zip(&b).filter(|(p, q)| p == q).count()
                })
                .max()
                .unwrap()
                .max(same);
            assert!(
                shifted * 10 >= a.len() * 9,
                "legend mark at {legend_at:?} and plotted at {plot_at:?} differ: {shifted}/{}",
                a.len()
            );
            assert!(
                a.iter().filter(|&&p| p).count() > 10,
                "no ink in the legend mark"
            );
        }
    }
}
