//! `design.png`: the minimal container against T̄, one curve per combination of the other grid
//! axes. Where several cases share a curve and a T̄ (replicates, random parameters) the curve
//! is their median with a min–max band; a random T̄ is binned (12 equal bins) first, so the
//! figure never zig-zags between draws.

use super::search::DesignMetric;
use crate::output::labels::plain_label;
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

/// Reads `design.csv` and draws `design.png`.
pub fn plot_design(
    spec: &SweepSpec,
    csv_path: &Path,
    png: &Path,
    limit: Option<f64>,
    metric: DesignMetric,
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
    let mut also: Vec<(f64, f64)> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(err)?;
        let num = |c: usize| rec.get(c).and_then(|s| s.parse::<f64>().ok());
        let (Some(x), Some(y)) = (num(x_col), num(y_col)) else {
            continue;
        };
        if let Some(low) = low_col.and_then(num).filter(|&l| l < y) {
            also.push((x, low));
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
    let title = match limit {
        None => format!(
            "container from which {} ≤ T-bar holds ({})",
            metric.name(),
            metric.meaning()
        ),
        Some(l) => format!(
            "container from which {} ≤ {l} N holds ({})",
            metric.name(),
            metric.meaning()
        ),
    };
    // (the plot font draws T̄'s combining macron beside the T, so the axis is named in words)
    band_plot(
        png,
        &title,
        &plain_label("platform_c.tension_limit_n"),
        if curves.iter().any(|c| c.1.iter().any(|b| b.3 > b.2)) {
            "container, min_container_m (m): median, band min–max"
        } else {
            "container, min_container_m (m)"
        },
        &curves,
        &also,
    )
}

fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> SweepError + '_ {
    move |e| SweepError::other(format!("{}: {e}", path.display()))
}

/// Median lines with markers and shaded min–max bands, one colour per curve; `also`: points
/// drawn as hollow black diamonds, "a smaller container also holds".
pub fn band_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[(String, Band)],
    also: &[(f64, f64)],
) -> Result<(), SweepError> {
    crate::output::plots::register_fonts();
    let all = curves
        .iter()
        .flat_map(|c| c.1.iter().copied())
        .chain(also.iter().map(|&(x, y)| (x, y, y, y)));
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
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(perr(path))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(perr(path))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(perr(path))?;
    for (i, (label, band)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        if band.iter().any(|b| b.3 > b.2) {
            let mut poly: Vec<(f64, f64)> = band.iter().map(|b| (b.0, b.3)).collect();
            poly.extend(band.iter().rev().map(|b| (b.0, b.2)));
            chart
                .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.2).filled())))
                .map_err(perr(path))?;
        }
        chart
            .draw_series(LineSeries::new(
                band.iter().map(|b| (b.0, b.1)),
                color.stroke_width(2),
            ))
            .map_err(perr(path))?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        chart
            .draw_series(
                band.iter()
                    .map(|b| Circle::new((b.0, b.1), 3, color.filled())),
            )
            .map_err(perr(path))?;
    }
    if !also.is_empty() {
        let outline = |r: i32| vec![(0, -r), (r, 0), (0, r), (-r, 0), (0, -r)];
        chart
            .draw_series(also.iter().map(|&p| {
                EmptyElement::at(p) + PathElement::new(outline(6), BLACK.stroke_width(2))
            }))
            .map_err(perr(path))?
            .label("a smaller container also holds (feasible set not an interval)")
            .legend(move |(x, y)| {
                EmptyElement::at((x + 9, y)) + PathElement::new(outline(5), BLACK.stroke_width(2))
            });
    }
    if curves.iter().any(|c| !c.0.is_empty()) || !also.is_empty() {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(perr(path))?;
    }
    root.present().map_err(perr(path))?;
    Ok(())
}
