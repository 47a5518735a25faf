//! The Sobol indices of a saltelli sweep in `report`: each `[sensitivity]` metric read from
//! `results.csv` (a boolean as 0/1), the indices of `estimate::sensitivity`, `sensitivity.csv`
//! and the bar chart `sensitivity.png`. A metric with a row that has no value (a failed or
//! invalid deployment, or an absent value) is undefined: said per metric, never estimated
//! from the remaining rows (a missing row breaks the A/B/AB pairing of its base sample).

use super::plots::PALETTE;
use crate::output::figure::{legend_row, perr, render_png, Axes, Frame, Mark, FAMILY};
use crate::output::labels::plain_label;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::sensitivity::{analyze, resamples, Estimate, Settings};
use crate::sweep::plan::columns::fmt_f64;
use crate::sweep::plan::{ParamKind, SweepSpec};
use plotters::prelude::*;
use serde::Serialize;
use std::path::Path;

/// One second-order index.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairIndex {
    pub a: String,
    pub b: String,
    pub s2: Estimate,
}

/// The indices of one metric (or why there are none).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricIndices {
    pub metric: String,
    /// Why the indices are undefined (None: they are given).
    pub undefined: Option<String>,
    /// The output was constant over [A; B]: all indices 0.
    pub constant: bool,
    pub s1: Vec<Estimate>,
    pub st: Vec<Estimate>,
    pub s2: Vec<PairIndex>,
}

/// `report.json`'s `sensitivity`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SensitivityReport {
    pub base_samples: u64,
    pub rows: u64,
    pub second_order: bool,
    pub resamples: usize,
    pub confidence: f64,
    pub estimators: String,
    /// The random parameters (the dimensions), in sweep order.
    pub parameters: Vec<String>,
    pub metrics: Vec<MetricIndices>,
}

/// The random parameters of a sweep (the Saltelli dimensions), in order.
pub fn dimension_names(spec: &SweepSpec) -> Vec<String> {
    spec.parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .map(|p| p.path.clone())
        .collect()
}

/// Reads one metric's column over every row in sample order: None for a row without a
/// value (not ok, empty or not a number).
fn read_column(dir: &Path, metric: &str) -> Result<Vec<Option<f64>>, SweepError> {
    let path = dir.join("results.csv");
    let perr = |e: csv::Error| SweepError::other(format!("{}: {e}", path.display()));
    let mut r = csv::Reader::from_path(&path).map_err(perr)?;
    let head = r.headers().map_err(perr)?.clone();
    let col = |n: &str| head.iter().position(|h| h == n);
    let i = col(metric).ok_or_else(|| {
        SweepError::spec(
            "sensitivity.metrics",
            format!("`{metric}` is not a column of {}", path.display()),
        )
    })?;
    let i_status = col("status").ok_or_else(|| SweepError::other("results.csv: no status"))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(perr)?;
        let cell = rec.get(i).unwrap_or("");
        let v = match cell {
            "true" => Some(1.0),
            "false" => Some(0.0),
            s => s.parse::<f64>().ok().filter(|v| v.is_finite()),
        };
        out.push(v.filter(|_| rec.get(i_status) == Some("ok")));
    }
    Ok(out)
}

/// The Sobol indices of a complete saltelli sweep in `dir` (None for other designs).
pub fn compute(dir: &Path, spec: &SweepSpec) -> Result<Option<SensitivityReport>, SweepError> {
    let (Some(design), Some(sens)) = (spec.saltelli, spec.sensitivity.as_ref()) else {
        return Ok(None);
    };
    let names = dimension_names(spec);
    let settings = Settings {
        dims: design.dims,
        second_order: design.second_order,
        resamples: sens.resamples,
        confidence: sens.confidence,
        seed: spec.seed,
    };
    let boot = resamples(design.base_samples as usize, &settings);
    let mut metrics = Vec::new();
    for m in &sens.metrics {
        let col = read_column(dir, m)?;
        if col.len() as u64 != spec.samples {
            return Err(SweepError::other(format!(
                "{}: {} rows, but the saltelli design has {} ({} base samples × {})",
                dir.join("results.csv").display(),
                col.len(),
                spec.samples,
                design.base_samples,
                design.block()
            )));
        }
        let missing = col.iter().filter(|v| v.is_none()).count();
        if missing > 0 {
            metrics.push(MetricIndices {
                metric: m.clone(),
                undefined: Some(format!(
                    "{missing} of {} rows have no value of `{m}` (failed or invalid deployments, or no value): Sobol indices need every row of every base sample",
                    col.len()
                )),
                constant: false,
                s1: Vec::new(),
                st: Vec::new(),
                s2: Vec::new(),
            });
            continue;
        }
        let y: Vec<f64> = col.into_iter().map(|v| v.unwrap_or(f64::NAN)).collect();
        let ix = analyze(&y, &settings, &boot);
        if ix.constant {
            eprintln!(
                "warning: `{m}` is constant over the A and B samples: its Sobol indices are 0"
            );
        }
        metrics.push(MetricIndices {
            metric: m.clone(),
            undefined: None,
            constant: ix.constant,
            s1: ix.s1,
            st: ix.st,
            s2: ix
                .s2
                .into_iter()
                .map(|(a, b, e)| PairIndex {
                    a: names[a].clone(),
                    b: names[b].clone(),
                    s2: e,
                })
                .collect(),
        });
    }
    Ok(Some(SensitivityReport {
        base_samples: design.base_samples,
        rows: spec.samples,
        second_order: design.second_order,
        resamples: sens.resamples,
        confidence: sens.confidence,
        estimators: "SALib 1.6 analyze.sobol: Y standardised, S1 Saltelli 2010, ST Jansen 1999, \
                     S2 V_jk − S1_j − S1_k, variances ddof 0; percentile bootstrap over base samples"
            .into(),
        parameters: names,
        metrics,
    }))
}

/// `sensitivity.csv`: `metric, parameter, s1, s1_low, s1_high, st, st_low, st_high` per
/// parameter, then (second order) `s2, s2_low, s2_high` rows whose parameter is `a:b`; an
/// undefined metric's rows have empty numbers.
pub fn write_csv(path: &Path, rep: &SensitivityReport) -> Result<(), SweepError> {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let mut header = vec![
        "metric",
        "parameter",
        "s1",
        "s1_low",
        "s1_high",
        "st",
        "st_low",
        "st_high",
    ];
    if rep.second_order {
        header.extend(["s2", "s2_low", "s2_high"]);
    }
    let wr = |w: &mut csv::Writer<Vec<u8>>, rec: Vec<String>| {
        w.write_record(&rec).expect("in-memory write")
    };
    wr(&mut w, header.iter().map(|s| s.to_string()).collect());
    let e3 = |e: Option<&Estimate>| match e {
        Some(e) => vec![fmt_f64(e.value), fmt_f64(e.low), fmt_f64(e.high)],
        None => vec![String::new(); 3],
    };
    let blank = || vec![String::new(); 3];
    for m in &rep.metrics {
        for (i, p) in rep.parameters.iter().enumerate() {
            let mut rec = vec![m.metric.clone(), p.clone()];
            rec.extend(e3(m.s1.get(i)));
            rec.extend(e3(m.st.get(i)));
            if rep.second_order {
                rec.extend(blank());
            }
            wr(&mut w, rec);
        }
        if rep.second_order {
            let d = rep.parameters.len();
            let mut k = 0;
            for a in 0..d {
                for b in a + 1..d {
                    let mut rec = vec![
                        m.metric.clone(),
                        format!("{}:{}", rep.parameters[a], rep.parameters[b]),
                    ];
                    rec.extend(blank());
                    rec.extend(blank());
                    rec.extend(e3(m.s2.get(k).map(|p| &p.s2)));
                    k += 1;
                    wr(&mut w, rec);
                }
            }
        }
    }
    let bytes = w.into_inner().expect("in-memory write");
    std::fs::write(path, bytes).map_err(io_err(path))
}

/// `sensitivity.png`: per metric a panel of S1 and ST bars per parameter with their
/// bootstrap intervals (undefined metrics are left out), the parameters and metrics in plain
/// words, the legend in a row under the title, outside every panel, so it hides no bar.
/// Returns whether it drew, and each panel's frame.
pub fn write_plot(path: &Path, rep: &SensitivityReport) -> Result<Option<Vec<Frame>>, SweepError> {
    let shown: Vec<&MetricIndices> = rep
        .metrics
        .iter()
        .filter(|m| m.undefined.is_none())
        .collect();
    if shown.is_empty() {
        return Ok(None);
    }
    let d = rep.parameters.len();
    let names: Vec<String> = rep.parameters.iter().map(|p| plain_label(p)).collect();
    // The parameter names under their bar pairs, in two staggered rows, the figure as wide
    // as they need (≈ 7 px per character at 13 px).
    let longest = names.iter().map(|p| p.chars().count()).max().unwrap_or(0) as u32;
    let group_px = (7 * longest / 2 + 16).max(110);
    // room on the right for the last name, centred under the last pair
    let right_px = (7 * longest / 2).saturating_sub(group_px / 2) + 10;
    let w = (80 + right_px + group_px * d.max(1) as u32).max(900);
    let legend_px = 34;
    let h = 320 * shown.len() as u32 + 40 + legend_px;
    let mut frames = Vec::new();
    render_png(path, (w, h), |root| {
        let root = root
            .titled(
                &format!(
                    "Sobol indices ({} base samples, {} % bootstrap intervals)",
                    rep.base_samples,
                    rep.confidence * 100.0
                ),
                (FAMILY, 20),
            )
            .map_err(perr)?;
        let entries = [
            ("S1, first order".to_string(), Mark::Swatch(PALETTE[0])),
            ("ST, total".to_string(), Mark::Swatch(PALETTE[1])),
            ("bootstrap interval".to_string(), Mark::Line(BLACK, 2)),
        ];
        legend_row(&root, (80, 2), w as i32 - 100, &entries, 14)?;
        let (_, panels_area) = root.split_vertically(legend_px as i32);
        let panels = panels_area.split_evenly((shown.len(), 1));
        let name_style =
            TextStyle::from((FAMILY, 13).into_font()).pos(plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Center,
                plotters::style::text_anchor::VPos::Top,
            ));
        for (panel, m) in panels.iter().zip(&shown) {
            let hi =
                m.s1.iter()
                    .chain(&m.st)
                    .map(|e| e.high.max(e.value))
                    .fold(1.0f64, f64::max);
            let lo =
                m.s1.iter()
                    .chain(&m.st)
                    .map(|e| e.low.min(e.value))
                    .fold(0.0f64, f64::min);
            let axes = Axes::new("", "index")
                .caption(plain_label(&m.metric), 18)
                .fonts(13, 15)
                .areas(10, 44, 50);
            let mut chart = axes
                .builder(panel)
                .margin_right(right_px)
                .build_cartesian_2d(-0.5f64..d as f64 - 0.5, lo - 0.05..hi + 0.05)
                .map_err(perr)?;
            axes.mesh(&mut chart)
                .x_labels(0)
                .disable_x_mesh()
                .draw()
                .map_err(perr)?;
            for (i, name) in names.iter().enumerate() {
                let (px, py) = chart.backend_coord(&(i as f64, lo - 0.05));
                // relative to the titled area the names are drawn on
                let (px, py) = (px - root.get_base_pixel().0, py - root.get_base_pixel().1);
                let row = if i % 2 == 0 { 4 } else { 22 };
                root.draw(&Text::new(name.clone(), (px, py + row), name_style.clone()))
                    .map_err(perr)?;
            }
            for (k, values) in [&m.s1, &m.st].into_iter().enumerate() {
                let color = PALETTE[k];
                let off = if k == 0 { -0.2 } else { 0.2 };
                chart
                    .draw_series(values.iter().enumerate().map(|(i, e)| {
                        let x = i as f64 + off;
                        Rectangle::new([(x - 0.17, 0.0), (x + 0.17, e.value)], color.filled())
                    }))
                    .map_err(perr)?;
                chart
                    .draw_series(values.iter().enumerate().map(|(i, e)| {
                        let x = i as f64 + off;
                        PathElement::new(vec![(x, e.low), (x, e.high)], BLACK.stroke_width(2))
                    }))
                    .map_err(perr)?;
            }
            frames.push(Frame::of(&chart));
        }
        Ok(())
    })?;
    Ok(Some(frames))
}

/// The report.md section.
pub fn markdown(rep: &SensitivityReport) -> String {
    let mut s = String::new();
    s.push_str("## Sobol sensitivity indices\n\n");
    s.push_str(&format!(
        "Saltelli design: {} base samples, {} rows{}; {}; {} resamples, {} % intervals. \
         Table: `sensitivity.csv`.\n\n",
        rep.base_samples,
        rep.rows,
        if rep.second_order {
            " (with second order)"
        } else {
            ""
        },
        rep.estimators,
        rep.resamples,
        rep.confidence * 100.0
    ));
    let iv = |e: &Estimate| format!("{:.4} [{:.4}, {:.4}]", e.value, e.low, e.high);
    for m in &rep.metrics {
        s.push_str(&format!("### `{}`\n\n", m.metric));
        if let Some(why) = &m.undefined {
            s.push_str(&format!("Undefined: {why}.\n\n"));
            continue;
        }
        if m.constant {
            s.push_str("The output is constant over the A and B samples: every index is 0.\n\n");
        }
        s.push_str("| parameter | S1 | ST |\n|---|---|---|\n");
        for (i, p) in rep.parameters.iter().enumerate() {
            s.push_str(&format!(
                "| `{p}` | {} | {} |\n",
                iv(&m.s1[i]),
                iv(&m.st[i])
            ));
        }
        s.push('\n');
        if !m.s2.is_empty() {
            s.push_str("| pair | S2 |\n|---|---|\n");
            for p in &m.s2 {
                s.push_str(&format!("| `{}` × `{}` | {} |\n", p.a, p.b, iv(&p.s2)));
            }
            s.push('\n');
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::testing::{decode, figure_path, has_colour_near};

    /// Every bar shows its colour along its height: the legend lies outside the panels (main's
    /// legend box sat at the panel's middle right, over the last parameter's bars).
    #[test]
    fn the_legend_hides_no_bar() {
        let e = |v: f64| Estimate {
            value: v,
            low: v - 0.05,
            high: v + 0.05,
        };
        let rep = SensitivityReport {
            base_samples: 256,
            rows: 1280,
            second_order: false,
            resamples: 100,
            confidence: 0.95,
            estimators: "test".into(),
            parameters: vec!["x1".into(), "x2".into(), "x3".into()],
            metrics: vec![MetricIndices {
                metric: "y".into(),
                undefined: None,
                constant: false,
                s1: vec![e(0.3), e(0.45), e(0.6)],
                st: vec![e(0.55), e(0.45), e(0.7)],
                s2: vec![],
            }],
        };
        let (_dir, path) = figure_path("sensitivity.png");
        let frames = write_plot(&path, &rep).unwrap().unwrap();
        let img = decode(&path);
        let f = &frames[0];
        let m = &rep.metrics[0];
        for (k, values) in [&m.s1, &m.st].into_iter().enumerate() {
            let c = PALETTE[k];
            let off = if k == 0 { -0.2 } else { 0.2 };
            for (i, est) in values.iter().enumerate() {
                // beside the interval's line (the bar's centre), at a quarter and at
                // three quarters of the bar's height: the bar's colour, exactly
                let x = i as f64 + off + 0.1;
                for y in [0.25 * est.value, 0.75 * est.value] {
                    assert!(
                        has_colour_near(&img, f.px(x, y), 0, [c.0, c.1, c.2], 0),
                        "bar {k} of x{} hidden at {y}",
                        i + 1
                    );
                }
            }
        }
    }
}
