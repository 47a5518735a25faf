//! `design.png`: the minimal container against T̄, one curve per combination of the other grid
//! axes. Where several cases share a curve and a T̄ (replicates, random parameters) the curve
//! is their median with a min–max band; a random T̄ is binned (12 equal bins) first, so the
//! figure never zig-zags between draws. Where a smaller container also holds (the feasible
//! set is no interval) it is marked, with the gap between; `--max-p-empty`'s answers are
//! drawn as their own curve, the quantiles of `--quantiles` as bands (`super::quantile`).

use super::search::DesignMetric;
use crate::output::figure::{
    legend_row, perr, pick, render_png, tint, Axes, Frame, Mark, CATEGORY_COLOURS, FAMILY,
};
use crate::output::labels::{plain_label, plain_name_and_unit};
use crate::sweep::error::SweepError;
use crate::sweep::plan::{ParamKind, SweepSpec};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::path::Path;

const MAX_DISTINCT_X: usize = 12;

/// One curve: (x, median, min, max) by x.
pub type Band = Vec<(f64, f64, f64, f64)>;

fn median(sorted: &[f64]) -> f64 {
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
    }
}

/// Median and range of the y of each x (binned when there are many distinct x).
pub fn bands(points: &[(f64, f64)]) -> Band {
    let mut xs: Vec<f64> = points.iter().map(|p| p.0).collect();
    xs.sort_by(f64::total_cmp);
    xs.dedup();
    let key: Box<dyn Fn(f64) -> f64> = if xs.len() > MAX_DISTINCT_X {
        let (lo, hi) = (xs[0], xs[xs.len() - 1]);
        let w = (hi - lo) / MAX_DISTINCT_X as f64;
        Box::new(move |x| {
            let b = (((x - lo) / w).floor() as usize).min(MAX_DISTINCT_X - 1);
            lo + (b as f64 + 0.5) * w
        })
    } else {
        Box::new(|x| x)
    };
    let mut by_x: BTreeMap<u64, (f64, Vec<f64>)> = BTreeMap::new();
    for &(x, y) in points {
        let k = key(x);
        // order by value: the bits of a non-negative f64 sort as the number
        by_x.entry((k.max(0.0)).to_bits())
            .or_insert_with(|| (k, Vec::new()))
            .1
            .push(y);
    }
    by_x.into_values()
        .map(|(x, mut ys)| {
            ys.sort_by(f64::total_cmp);
            (x, median(&ys), ys[0], ys[ys.len() - 1])
        })
        .collect()
}

/// The answers of `--max-p-empty`: the label and (T̄, container) per case.
pub type PEmptyCurve = (String, Vec<(f64, f64)>);

/// Reads `design.csv` and draws `design.png` (with `p_empty`'s answers over it, if any).
pub fn plot_design(
    spec: &SweepSpec,
    csv_path: &Path,
    png: &Path,
    limit: Option<f64>,
    metric: DesignMetric,
    p_empty: Option<&PEmptyCurve>,
) -> Result<(), SweepError> {
    let err = |e: csv::Error| SweepError::other(format!("{}: {e}", csv_path.display()));
    let mut reader = csv::Reader::from_path(csv_path).map_err(err)?;
    let headers = reader.headers().map_err(err)?.clone();
    let col = |name: &str| headers.iter().position(|h| h == name);
    let low_col = col("lowest_feasible_m");
    let (Some(x_col), Some(y_col)) = (col("tension_limit_n"), col("min_container_m")) else {
        return Err(SweepError::other(format!(
            "{}: no tension_limit_n / min_container_m column",
            csv_path.display()
        )));
    };
    // The other grid axes name the curves.
    let label_cols: Vec<(String, usize)> = spec
        .parameters
        .iter()
        .filter(|p| p.path != "platform_c.tension_limit_n" && matches!(p.kind, ParamKind::Grid(_)))
        .filter_map(|p| col(&p.path).map(|c| (plain_label(&p.path), c)))
        .collect();
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    // Smaller containers that also hold (a feasible set that is no interval: 0 m under a
    // limit above the no-container peak): marked, so the curve is not read as the minimum.
    let mut also: Vec<(f64, f64, f64)> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(err)?;
        let num = |c: usize| rec.get(c).and_then(|s| s.parse::<f64>().ok());
        let (Some(x), Some(y)) = (num(x_col), num(y_col)) else {
            continue;
        };
        if let Some(low) = low_col.and_then(num).filter(|&l| l < y) {
            also.push((x, low, y));
        }
        let label = label_cols
            .iter()
            .map(|(n, c)| format!("{n} = {}", rec.get(*c).unwrap_or("")))
            .collect::<Vec<_>>()
            .join(", ");
        match series.iter_mut().find(|s| s.0 == label) {
            Some(s) => s.1.push((x, y)),
            None => series.push((label, vec![(x, y)])),
        }
    }
    let curves: Vec<(String, Band)> = series.iter().map(|(l, p)| (l.clone(), bands(p))).collect();
    let (words, _) = plain_name_and_unit(metric.name());
    let title = match limit {
        None => format!("smallest container from which {words} ≤ T̄ holds"),
        Some(l) => format!("smallest container from which {words} ≤ {l} N holds"),
    };
    let banded = curves.iter().any(|c| c.1.iter().any(|b| b.3 > b.2));
    band_plot(
        png,
        &DesignFigure {
            title: &title,
            subtitle: metric.meaning(),
            x_label: &plain_label("platform_c.tension_limit_n"),
            y_label: if banded {
                "smallest container (m): median, band min–max"
            } else {
                "smallest container (m)"
            },
            curves: &curves,
            also: &also,
            p_empty,
        },
    )?;
    Ok(())
}

/// What `design.png` shows.
pub struct DesignFigure<'a> {
    pub title: &'a str,
    /// A line under the title (what the metric measures).
    pub subtitle: &'a str,
    pub x_label: &'a str,
    pub y_label: &'a str,
    /// Median lines with markers and shaded bands (min–max, or a quantile's interval).
    pub curves: &'a [(String, Band)],
    /// (T̄, the smallest container that holds, the container from which every larger one
    /// holds) where the two differ: the feasible set is no interval.
    pub also: &'a [(f64, f64, f64)],
    /// `--max-p-empty`'s answers.
    pub p_empty: Option<&'a PEmptyCurve>,
}

/// The colour of `--max-p-empty`'s answers (none of the curves' palette).
pub const P_EMPTY_COLOUR: RGBColor = RGBColor(170, 0, 120);
/// The colour of the marks of a feasible set that is no interval.
pub const GAP_COLOUR: RGBColor = RGBColor(0, 0, 0);

/// Draws `design.png`: the curves with their bands, hollow diamonds at the smaller containers
/// that also hold with a dashed line over the gap up to the curve, `--max-p-empty`'s answers
/// as filled squares on a line; the legend in rows under the title, outside the plot.
/// Returns the plot's frame.
pub fn band_plot(path: &Path, fig: &DesignFigure<'_>) -> Result<Frame, SweepError> {
    let all = fig
        .curves
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .chain(fig.also.iter().map(|&(x, lo, hi)| (x, lo, lo, hi)))
        .chain(
            fig.p_empty
                .iter()
                .flat_map(|p| p.1.iter().map(|&(x, y)| (x, y, y, y))),
        );
    let (mut x0, mut x1, mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY, 0.0f64, 1.0f64);
    for (x, _, lo, hi) in all {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(lo);
        y1 = y1.max(hi);
    }
    if x0 >= x1 || !x0.is_finite() {
        // one abscissa (or none): a unit window around it
        (x0, x1) = if x0.is_finite() {
            (x0 - 1.0, x0 + 1.0)
        } else {
            (0.0, 1.0)
        };
    }
    let pad = 0.05 * (x1 - x0);
    let (x0, x1) = (x0 - pad, x1 + pad);
    let y1 = y1 * 1.05;
    // room below 0 m, so a mark there (no container) is drawn whole
    let y0 = y0 - 0.04 * (y1 - y0);
    let colour = |i: usize| pick(&CATEGORY_COLOURS, i);
    let mut entries: Vec<(String, Mark)> = fig
        .curves
        .iter()
        .enumerate()
        .filter(|(_, c)| !c.0.is_empty())
        .map(|(i, c)| (c.0.clone(), Mark::Line(colour(i), 2)))
        .collect();
    if !fig.also.is_empty() {
        entries.push((
            "a smaller container also holds (feasible set not an interval; dashed: the gap, where some container fails)".into(),
            Mark::Diamond(GAP_COLOUR, 5),
        ));
    }
    if let Some((label, _)) = fig.p_empty {
        entries.push((label.clone(), Mark::Swatch(P_EMPTY_COLOUR)));
    }
    let mut frame = None;
    render_png(path, (900, 600), |root| {
        let root = root.titled(fig.title, (FAMILY, 21)).map_err(perr)?;
        let (w, _) = root.dim_in_pixel();
        root.draw(&Text::new(
            fig.subtitle.to_string(),
            (80, 0),
            (FAMILY, 14).into_font().color(&RGBColor(70, 70, 70)),
        ))
        .map_err(perr)?;
        let (h, _) = legend_row(&root, (80, 22), w as i32 - 100, &entries, 13)?;
        let (_, plot) = root.split_vertically(h + 26);
        let mut chart = Axes::new(fig.x_label, fig.y_label).linear(&plot, x0..x1, y0..y1)?;
        for (i, (_, band)) in fig.curves.iter().enumerate() {
            let color = colour(i);
            if band.iter().any(|b| b.3 > b.2) {
                let mut poly: Vec<(f64, f64)> = band.iter().map(|b| (b.0, b.3)).collect();
                poly.extend(band.iter().rev().map(|b| (b.0, b.2)));
                chart
                    .draw_series(std::iter::once(Polygon::new(
                        poly,
                        tint(color, 0.2).filled(),
                    )))
                    .map_err(perr)?;
            }
        }
        for (i, (_, band)) in fig.curves.iter().enumerate() {
            let color = colour(i);
            chart
                .draw_series(LineSeries::new(
                    band.iter().map(|b| (b.0, b.1)),
                    color.stroke_width(2),
                ))
                .map_err(perr)?;
            chart
                .draw_series(
                    band.iter()
                        .map(|b| Circle::new((b.0, b.1), 3, color.filled())),
                )
                .map_err(perr)?;
        }
        let outline = |r: i32| vec![(0, -r), (r, 0), (0, r), (-r, 0), (0, -r)];
        for &(x, low, high) in fig.also {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x, low), (x, high)],
                    5,
                    4,
                    GAP_COLOUR.stroke_width(1),
                ))
                .map_err(perr)?;
            chart
                .draw_series(std::iter::once(
                    EmptyElement::at((x, low))
                        + PathElement::new(outline(6), GAP_COLOUR.stroke_width(2)),
                ))
                .map_err(perr)?;
        }
        if let Some((_, pts)) = fig.p_empty {
            chart
                .draw_series(LineSeries::new(
                    pts.iter().copied(),
                    P_EMPTY_COLOUR.stroke_width(2),
                ))
                .map_err(perr)?;
            chart
                .draw_series(pts.iter().map(|&p| {
                    EmptyElement::at(p)
                        + Rectangle::new([(-5, -5), (5, 5)], P_EMPTY_COLOUR.filled())
                }))
                .map_err(perr)?;
        }
        frame = Some(Frame::of(&chart));
        Ok(())
    })?;
    Ok(frame.expect("drawn"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::testing::{decode, figure_path, has_colour_near};

    /// The figure shows the `--max-p-empty` answers (filled squares in their colour), the
    /// smaller containers of a feasible set that is no interval (black diamonds) with the gap
    /// dashed up to the curve, and the quantile bands shaded.
    #[test]
    fn design_png_marks_the_gap_the_p_empty_answers_and_the_bands() {
        let curves = vec![(
            "quantile 0.9".to_string(),
            vec![
                (2.0, 80.0, 70.0, 90.0),
                (4.0, 60.0, 50.0, 72.0),
                (8.0, 40.0, 30.0, 52.0),
            ],
        )];
        let also = [(8.0, 0.0, 40.0)];
        let p_empty = (
            "--max-p-empty".to_string(),
            vec![(2.0, 95.0), (4.0, 75.0), (8.0, 55.0)],
        );
        let (_dir, path) = figure_path("design.png");
        let frame = band_plot(
            &path,
            &DesignFigure {
                title: "t",
                subtitle: "s",
                x_label: "x",
                y_label: "y",
                curves: &curves,
                also: &also,
                p_empty: Some(&p_empty),
            },
        )
        .unwrap();
        let img = decode(&path);
        let c = P_EMPTY_COLOUR;
        for &(x, y) in &p_empty.1 {
            // a 10 px square: its colour at its centre, exactly
            assert!(has_colour_near(&img, frame.px(x, y), 0, [c.0, c.1, c.2], 0));
        }
        // the diamond's outline, 6 px from its centre, and the dashed gap above it
        let (x, y) = frame.px(8.0, 0.0);
        assert!(has_colour_near(&img, (x, y - 6), 1, [0, 0, 0], 60));
        let (_, top) = frame.px(8.0, 40.0);
        let dark = (top + 8..y - 8)
            .filter(|&yy| has_colour_near(&img, (x, yy), 0, [0, 0, 0], 90))
            .count();
        assert!(
            dark > 5,
            "no dashed gap between 0 m and 40 m: {dark} dark pixels"
        );
        // the band between median and the interval's ends
        let band = tint(pick(&CATEGORY_COLOURS, 0), 0.2);
        assert!(has_colour_near(
            &img,
            frame.px(4.0, 66.0),
            0,
            [band.0, band.1, band.2],
            2
        ));
        assert!(has_colour_near(
            &img,
            frame.px(4.0, 54.0),
            0,
            [band.0, band.1, band.2],
            2
        ));
    }
}
