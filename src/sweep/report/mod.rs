//! `cablesweep report DIR [--strength …] [--weibull …]`: from a sweep directory's stored
//! records (nothing is re-run), `report.md` and `report.json` (every figure of the report) and
//! the PNG plots. The parameters are checked, and every figure computed, before anything is
//! written; the report's earlier files are removed first, so no figure computed under other
//! parameters than the ones the report states stays beside it.

pub mod convergence;
pub mod data;
pub mod files;
pub mod markdown;
pub mod plots;
pub mod scatter;
pub mod sensitivity;
pub mod subset;

use crate::output::labels::plain_label;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::reliability::WeibullStrength;
use crate::sweep::plan::SweepSpec;
pub use data::ReportOptions;
use data::{compute, Report};
use files::remove_report_files;
use markdown::markdown;
use plots::{exceedance_plot, heatmap, tension_histogram, ExceedanceCurve};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Checks `--strength` values: finite and ≥ 0, N.
pub fn check_strengths(strengths: &[f64]) -> Result<(), SweepError> {
    for &s in strengths {
        if !(s.is_finite() && s >= 0.0) {
            return Err(SweepError::spec(
                "--strength",
                format!("a strength must be a finite number of newtons ≥ 0, got {s}"),
            ));
        }
    }
    Ok(())
}

/// Parses `--weibull scale_n=…,modulus=…,reference_length_m=…` (all three, each finite > 0).
pub fn parse_weibull(text: &str) -> Result<WeibullStrength, SweepError> {
    const KEYS: [&str; 3] = ["scale_n", "modulus", "reference_length_m"];
    let mut got: [Option<f64>; 3] = [None; 3];
    for part in text.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (key, value) = part.split_once('=').ok_or_else(|| {
            SweepError::spec(
                "--weibull",
                format!(
                    "`{part}` is not KEY=VALUE (expected scale_n=…,modulus=…,reference_length_m=…)"
                ),
            )
        })?;
        let key = key.trim();
        let i = KEYS.iter().position(|k| *k == key).ok_or_else(|| {
            SweepError::spec(
                "--weibull",
                format!("unknown part `{key}` (expected scale_n, modulus, reference_length_m)"),
            )
        })?;
        let field = format!("--weibull.{key}");
        if got[i].is_some() {
            return Err(SweepError::spec(field, "given twice"));
        }
        let v: f64 = value
            .trim()
            .parse()
            .map_err(|_| SweepError::spec(&field, format!("`{}` is not a number", value.trim())))?;
        if !(v.is_finite() && v > 0.0) {
            return Err(SweepError::spec(
                field,
                format!("must be a finite number > 0, got {v}"),
            ));
        }
        got[i] = Some(v);
    }
    let get = |i: usize| {
        got[i].ok_or_else(|| {
            SweepError::spec(
                format!("--weibull.{}", KEYS[i]),
                "missing (give scale_n=…,modulus=…,reference_length_m=…)",
            )
        })
    };
    Ok(WeibullStrength {
        scale_n: get(0)?,
        modulus: get(1)?,
        reference_length_m: get(2)?,
    })
}

/// Writes `DIR/report.md` with the sweep file's strengths (or `strengths`) and its Weibull
/// model; returns the report's path.
pub fn report(dir: &Path, strengths: &[f64]) -> Result<PathBuf, SweepError> {
    report_with(
        dir,
        &ReportOptions {
            strengths: strengths.to_vec(),
            weibull: None,
        },
    )
}

/// Writes `DIR/report.md`, `DIR/report.json` and the plots under `options`.
pub fn report_with(dir: &Path, options: &ReportOptions) -> Result<PathBuf, SweepError> {
    check_strengths(&options.strengths)?;
    check_sweep_dir(dir)?;
    if let Some(spec) = subset_spec(dir)? {
        let path = subset::report_subset(dir, &spec)?;
        write_html(dir)?;
        return Ok(path);
    }
    let mut rep = compute(dir, options)?;
    remove_report_files(dir)?;
    rep.figures = figures(dir, &rep)?;
    if let Some((data, left_out)) = scatter::read(
        dir,
        &spec_of(dir)?,
        &rep.parameters.metric,
        &rep.parameters.strength_n,
    )? {
        let name = "scatter_matrix.png";
        scatter::plot(&dir.join(name), &data)?;
        rep.figures.push(name.into());
        rep.scatter_matrix = Some(data.summary(left_out));
    }
    if let Some(c) = &rep.convergence {
        let name = "convergence.png";
        convergence::plot(&dir.join(name), c, rep.parameters.confidence)?;
        rep.figures.push(name.into());
    }
    if let Some(s) = &rep.sensitivity {
        sensitivity::write_csv(&dir.join("sensitivity.csv"), s)?;
        if sensitivity::write_plot(&dir.join("sensitivity.png"), s)?.is_some() {
            rep.figures.push("sensitivity.png".into());
        }
    }
    let json = dir.join("report.json");
    let text = serde_json::to_string_pretty(&rep).expect("the report serialises") + "\n";
    std::fs::write(&json, text).map_err(io_err(&json))?;
    let path = dir.join("report.md");
    std::fs::write(&path, markdown(&rep)).map_err(io_err(&path))?;
    write_html(dir)?;
    Ok(path)
}

/// `report.html` from the `report.md` just written (`crate::output::report_html`).
fn write_html(dir: &Path) -> Result<(), SweepError> {
    crate::output::report_html::write_from_markdown(dir)
        .map(|_| ())
        .map_err(io_err(&dir.join("report.html")))
}

/// Refuses (exit 2) a `DIR` that is no sweep's directory, saying what it is instead of
/// naming the first file it lacks.
fn check_sweep_dir(dir: &Path) -> Result<(), SweepError> {
    if !dir.is_dir() {
        return Err(SweepError::spec(
            "DIR",
            format!("{} is not a directory", dir.display()),
        ));
    }
    let has = |f: &str| dir.join(f).is_file();
    if has("manifest.json") && has("sweep.toml") {
        return Ok(());
    }
    let reason = if has("design.json") || has("design.csv") {
        format!(
            "{} holds a `design` (design.csv, design.png), not a sweep: `report` reads the --out of a `sweep` or `merge`",
            dir.display()
        )
    } else {
        format!(
            "{} is not a sweep directory (no manifest.json and sweep.toml): give the --out of a `sweep` or `merge`",
            dir.display()
        )
    };
    Err(SweepError::spec("DIR", reason))
}

/// The sweep file of `dir`.
fn spec_of(dir: &Path) -> Result<SweepSpec, SweepError> {
    let path = dir.join("sweep.toml");
    let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
    SweepSpec::from_toml_str(&text, Path::new("."))
}

/// The sweep of `dir` if it is a subset simulation (its report is of another kind).
fn subset_spec(dir: &Path) -> Result<Option<SweepSpec>, SweepError> {
    let path = dir.join("sweep.toml");
    let Ok(text) = std::fs::read_to_string(&path) else {
        return Ok(None); // `compute` reports the missing file
    };
    let spec = SweepSpec::from_toml_str(&text, Path::new("."))?;
    Ok(spec.design.is_adaptive().then_some(spec))
}

/// Draws the report's figures; returns their file names.
fn figures(dir: &Path, rep: &Report) -> Result<Vec<String>, SweepError> {
    let mut out = Vec::new();
    let strengths = &rep.parameters.strength_n;
    let n_ok = rep.deployments.independent_ok;
    // Distributions only where the samples are one (a grid is not a distribution).
    if rep.grid.is_none() && n_ok > 0 {
        let series: Vec<(String, Vec<f64>)> = rep
            .metric_order
            .iter()
            .map(|m| (plain_label(m), rep.metrics[m].sorted.clone()))
            .filter(|s| !s.1.is_empty())
            .collect();
        if !series.is_empty() {
            let name = "peak_tension_hist.png";
            tension_histogram(
                &dir.join(name),
                &format!("peak tensions: {n_ok} ok deployments"),
                &series,
                strengths,
            )?;
            out.push(name.to_string());
            let curves: Vec<ExceedanceCurve> = rep
                .metric_order
                .iter()
                .map(|m| {
                    let r = &rep.metrics[m];
                    ExceedanceCurve {
                        label: plain_label(m),
                        sorted: r.sorted.clone(),
                        n: n_ok,
                        at_strengths: r
                            .exceedance
                            .iter()
                            .flatten()
                            .map(|e| (e.strength_n, e.estimate))
                            .collect(),
                    }
                })
                .collect();
            let name = "exceedance.png";
            exceedance_plot(
                &dir.join(name),
                &format!(
                    "P(metric > tension), {} % Wilson bands",
                    rep.parameters.confidence * 100.0
                ),
                &curves,
                strengths,
                rep.parameters.confidence,
            )?;
            out.push(name.to_string());
        }
    }
    if let Some(h) = &rep.heatmap {
        let cells: BTreeMap<(usize, usize), f64> = h
            .mean
            .iter()
            .enumerate()
            .flat_map(|(j, row)| {
                row.iter()
                    .enumerate()
                    .filter_map(move |(i, v)| v.map(|v| ((i, j), v)))
            })
            .collect();
        if !cells.is_empty() {
            let name = "heatmap.png";
            let (metric, x, y) = (plain_label(&h.metric), plain_label(&h.x), plain_label(&h.y));
            heatmap(
                &dir.join(name),
                &format!("mean {metric}"),
                &metric,
                (&x, &h.x_values),
                (&y, &h.y_values),
                &cells,
            )?;
            out.push(name.to_string());
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weibull_argument_parts_are_named() {
        let w = parse_weibull("scale_n=12, modulus=8,reference_length_m=0.5").unwrap();
        assert_eq!(
            (w.scale_n, w.modulus, w.reference_length_m),
            (12.0, 8.0, 0.5)
        );
        let field = |t: &str| parse_weibull(t).unwrap_err().field().unwrap().to_string();
        assert_eq!(
            field("scale_n=12,modulus=8"),
            "--weibull.reference_length_m"
        );
        assert_eq!(
            field("scale_n=0,modulus=8,reference_length_m=1"),
            "--weibull.scale_n"
        );
        assert_eq!(
            field("scale_n=1,modulus=NaN,reference_length_m=1"),
            "--weibull.modulus"
        );
        assert_eq!(
            field("scale_n=1,modulus=-2,reference_length_m=1"),
            "--weibull.modulus"
        );
        assert_eq!(field("scale=1"), "--weibull");
        assert_eq!(field(""), "--weibull.scale_n");
        assert!(check_strengths(&[0.0, 5.0]).is_ok());
        assert!(check_strengths(&[-1.0]).is_err() && check_strengths(&[f64::NAN]).is_err());
    }
}
