//! `envelope.png`: the range graph of the tension along the cable, as offshore-cable
//! engineers draw it: per link its largest and least tension against the arc length from Ĉ
//! (steps over each link's extent, from envelope.csv), over the whole run (black, the band
//! between shaded) and from the container's emptying on (red), a zero line (below it the
//! rigid chain pushes) and the overall maximum marked.

use super::figure::{legend, perr, render_png, Axes, PlotError, FAMILY};
use super::records::{EnvelopeRow, Run};
use crate::model::Model;
use plotters::prelude::*;
use std::path::Path;

/// The step curve of one column of the envelope: (arc, value) at both ends of each link,
/// broken (None) where the value is not finite.
fn steps(rows: &[EnvelopeRow], value: impl Fn(&EnvelopeRow) -> f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = vec![];
    let mut cur: Vec<(f64, f64)> = vec![];
    for r in rows {
        let v = value(r);
        if v.is_finite() && r.arc_start_m.is_finite() && r.arc_end_m.is_finite() {
            cur.push((r.arc_start_m, v));
            cur.push((r.arc_end_m, v));
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// Draws `envelope.png` of `run` (a figure saying so where the backend kept no envelope).
pub fn envelope_plot(path: &Path, model: &Model, run: &Run) -> Result<(), PlotError> {
    let rows = &run.envelope;
    render_png(path, (1200, 700), |root| {
        let caption = format!(
            "Tension along the cable: range over the run (T̄ = {} N)",
            model.tension_limit
        );
        let values = rows
            .iter()
            .flat_map(|r| {
                [
                    r.max_tension_n,
                    r.min_tension_n,
                    r.max_tension_after_empty_n,
                    r.min_tension_after_empty_n,
                ]
            })
            .filter(|v| v.is_finite());
        let (lo, hi) = values.fold((0.0_f64, 0.0_f64), |(a, b), v| (a.min(v), b.max(v)));
        let arc_end = rows
            .iter()
            .map(|r| r.arc_end_m)
            .filter(|a| a.is_finite())
            .fold(0.0_f64, f64::max);
        let x_hi = if arc_end > 0.0 { arc_end } else { 1.0 };
        let span = if hi > lo { hi - lo } else { 1.0 };
        // room above for the legend
        let (y_lo, y_hi) = (lo - 0.05 * span, hi + 0.3 * span);
        let decimals = if span >= 20.0 {
            0
        } else if span >= 2.0 {
            1
        } else {
            3
        };
        let y_fmt = move |v: &f64| format!("{v:.decimals$}");
        let axes = Axes::new(
            "arc length from Ĉ along the cable at the end of the run (m)",
            "tension (N)",
        )
        .caption(caption, 26)
        .fonts(18, 20)
        .areas(20, 50, 80);
        let mut chart = axes
            .builder(root)
            .build_cartesian_2d(0.0..x_hi, y_lo..y_hi)
            .map_err(perr)?;
        axes.mesh(&mut chart)
            .y_label_formatter(&y_fmt)
            .draw()
            .map_err(perr)?;
        if rows.is_empty() {
            chart
                .draw_series(std::iter::once(Text::new(
                    "no envelope: this backend does not track the tension per link over time",
                    (0.05 * x_hi, 0.5 * (y_lo + y_hi)),
                    (FAMILY, 20).into_font(),
                )))
                .map_err(perr)?;
            return Ok(());
        }
        // zero: below it the rigid chain pushes (a fibre cannot)
        chart
            .draw_series(LineSeries::new(
                vec![(0.0, 0.0), (x_hi, 0.0)],
                ShapeStyle {
                    color: RGBColor(120, 120, 120).to_rgba(),
                    filled: false,
                    stroke_width: 1,
                },
            ))
            .map_err(perr)?;
        // the band between the run's least and largest tension, per link
        let band = RGBColor(200, 200, 200).mix(0.5);
        chart
            .draw_series(rows.iter().filter_map(|r| {
                let ok = [r.min_tension_n, r.max_tension_n, r.arc_start_m, r.arc_end_m]
                    .iter()
                    .all(|v| v.is_finite());
                ok.then(|| {
                    Rectangle::new(
                        [
                            (r.arc_start_m, r.min_tension_n),
                            (r.arc_end_m, r.max_tension_n),
                        ],
                        band.filled(),
                    )
                })
            }))
            .map_err(perr)?;
        let black = BLACK.to_rgba();
        let red = RGBColor(200, 30, 30).to_rgba();
        // the run's curves wide beneath, the window's narrow on top: both show where they meet
        let solid = |color: RGBAColor| ShapeStyle {
            color,
            filled: false,
            stroke_width: if color == black { 4 } else { 2 },
        };
        type Column = fn(&EnvelopeRow) -> f64;
        let curves: [(&str, Column, RGBAColor, bool); 4] = [
            (
                "largest tension over the run",
                |r| r.max_tension_n,
                black,
                false,
            ),
            (
                "least tension over the run",
                |r| r.min_tension_n,
                black,
                true,
            ),
            (
                "largest tension from the emptying on",
                |r| r.max_tension_after_empty_n,
                red,
                false,
            ),
            (
                "least tension from the emptying on",
                |r| r.min_tension_after_empty_n,
                red,
                true,
            ),
        ];
        for (label, column, color, dashed) in curves {
            let parts = steps(rows, column);
            let style = solid(color);
            for (k, part) in parts.iter().enumerate() {
                let anno = if dashed {
                    chart
                        .draw_series(DashedLineSeries::new(part.iter().copied(), 8, 5, style))
                        .map_err(perr)?
                } else {
                    chart
                        .draw_series(LineSeries::new(part.iter().copied(), style))
                        .map_err(perr)?
                };
                if k == 0 {
                    anno.label(label).legend(move |(x, y)| {
                        // a dashed entry as two dashes
                        let (a, b) = if dashed { (9, 15) } else { (24, 0) };
                        EmptyElement::at((x, y))
                            + PathElement::new(vec![(0, 0), (a, 0)], style)
                            + PathElement::new(vec![(b, 0), (24, 0)], style)
                    });
                }
            }
        }
        // the overall maximum: its link's middle
        let s = &run.summary;
        if s.max_tension_arc_m.is_finite() && s.max_tension_n.is_finite() {
            let (x, y) = (s.max_tension_arc_m, s.max_tension_n);
            chart
                .draw_series(std::iter::once(Circle::new((x, y), 5, black.filled())))
                .map_err(perr)?;
            let link = s
                .max_tension_link_id
                .map_or(String::new(), |k| format!(", link {k}"));
            let text = format!(
                " max {:.1} N at {:.2} m{link}, t = {:.3} s",
                y, x, s.t_max_tension_s
            );
            // the label to the left of the mark when the mark is in the right half
            let at = if x > 0.6 * x_hi { x - 0.35 * x_hi } else { x };
            chart
                .draw_series(std::iter::once(Text::new(
                    text,
                    (at, y + 0.04 * span),
                    (FAMILY, 16).into_font(),
                )))
                .map_err(perr)?;
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 17)?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Origin;

    fn row(a: f64, b: f64, max: f64) -> EnvelopeRow {
        EnvelopeRow {
            link_id: 0,
            origin: Origin::Initial,
            arc_start_m: a,
            arc_end_m: b,
            max_tension_n: max,
            t_max_tension_s: 0.0,
            min_tension_n: 0.0,
            t_min_tension_s: 0.0,
            max_tension_after_empty_n: f64::NAN,
            t_max_tension_after_empty_s: f64::NAN,
            min_tension_after_empty_n: f64::NAN,
            t_min_tension_after_empty_s: f64::NAN,
        }
    }

    /// Each link is a flat step over its extent; a NaN breaks the curve.
    #[test]
    fn steps_follow_the_links_and_break_at_nan() {
        let rows = [
            row(0.0, 1.0, 3.0),
            row(1.0, 2.5, 4.0),
            row(2.5, 3.0, f64::NAN),
            row(3.0, 4.0, 1.0),
        ];
        let s = steps(&rows, |r| r.max_tension_n);
        assert_eq!(
            s,
            vec![
                vec![(0.0, 3.0), (1.0, 3.0), (1.0, 4.0), (2.5, 4.0)],
                vec![(3.0, 1.0), (4.0, 1.0)]
            ]
        );
        assert!(steps(&rows, |r| r.max_tension_after_empty_n).is_empty());
    }
}
