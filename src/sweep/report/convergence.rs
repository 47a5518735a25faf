//! `convergence.png` and the report's `convergence`: the running estimate of P(metric > X)
//! with its Wilson interval against the rows (in sample order) of a monte-carlo or sobol
//! sweep — the stopping rule's metric and threshold where `--target-cov` stopped the run,
//! else the report's metric at its largest strength that some row exceeds.

use super::plots::{band_plot, EstimateBand};
use crate::output::labels::exceedance_phrase;
use crate::sweep::error::SweepError;
use crate::sweep::estimate::convergence::{cell_value, running_curve, Stopped};
use crate::sweep::plan::{Design, SweepSpec};
use crate::sweep::store::results::Manifest;
use serde::Serialize;
use std::path::Path;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ConvergenceReport {
    pub metric: String,
    pub threshold: f64,
    /// Where `--target-cov` stopped the run (None: it ran all its rows).
    pub stopped: Option<Stopped>,
    /// (rows, estimate, Wilson low, Wilson high) at every 128 rows, powers of two and the end.
    pub points: Vec<(u64, f64, f64, f64)>,
}

/// (ok, value) of every row of `metric`, in sample order.
fn read_rows(dir: &Path, metric: &str) -> Result<Vec<(bool, Option<f64>)>, SweepError> {
    let path = dir.join("results.csv");
    let perr = |e: csv::Error| SweepError::other(format!("{}: {e}", path.display()));
    let mut r = csv::Reader::from_path(&path).map_err(perr)?;
    let head = r.headers().map_err(perr)?.clone();
    let col = |n: &str| head.iter().position(|h| h == n);
    let (Some(i), Some(i_status)) = (col(metric), col("status")) else {
        return Ok(Vec::new());
    };
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(perr)?;
        out.push((
            rec.get(i_status) == Some("ok"),
            rec.get(i).and_then(cell_value),
        ));
    }
    Ok(out)
}

/// The convergence of a monte-carlo or sobol sweep (None for other designs or no rows): of
/// the rule the run stopped by, else of P(`metric` > `exceeded`), the highest strength the
/// report's metric exceeds (None: no curve).
pub fn compute(
    dir: &Path,
    spec: &SweepSpec,
    manifest: &Manifest,
    metric: &str,
    exceeded: Option<f64>,
    confidence: f64,
) -> Result<Option<ConvergenceReport>, SweepError> {
    if !matches!(spec.design, Design::MonteCarlo | Design::Sobol) {
        return Ok(None);
    }
    let (metric, threshold) = match &manifest.stopped {
        Some(s) => (s.rule.metric.clone(), s.rule.threshold),
        None => match exceeded {
            Some(x) => (metric.to_string(), x),
            None => return Ok(None),
        },
    };
    let rows = read_rows(dir, &metric)?;
    let points = running_curve(&rows, threshold, confidence);
    if points.is_empty() {
        return Ok(None);
    }
    Ok(Some(ConvergenceReport {
        metric,
        threshold,
        stopped: manifest.stopped.clone(),
        points,
    }))
}

/// Draws `convergence.png`: the running estimate as a line over its Wilson interval as a band.
pub fn plot(path: &Path, c: &ConvergenceReport, confidence: f64) -> Result<(), SweepError> {
    let points: Vec<(f64, f64, f64, f64)> = c
        .points
        .iter()
        .map(|p| (p.0 as f64, p.1, p.2, p.3))
        .collect();
    band_plot(
        path,
        &format!(
            "running {} in sample order",
            exceedance_phrase(&c.metric, c.threshold)
        ),
        "rows (sample order)",
        "probability",
        &EstimateBand {
            label: "estimate",
            band_label: &format!("{} % Wilson interval", confidence * 100.0),
            points: &points,
        },
    )?;
    Ok(())
}

/// The report.md lines.
pub fn markdown(c: &ConvergenceReport) -> String {
    let last = c
        .points
        .last()
        .copied()
        .unwrap_or((0, f64::NAN, f64::NAN, f64::NAN));
    let mut s = format!(
        "## Convergence\n\nRunning P(`{}` > {}) over the rows in sample order: {:.6} [{:.6}, {:.6}] after {} rows (`convergence.png`).",
        c.metric, c.threshold, last.1, last.2, last.3, last.0
    );
    if let Some(st) = &c.stopped {
        s.push_str(&format!(
            " Stopped by `--target-cov {}` at {} rows (CoV {:.4}): the rows are the first {} of the design.",
            st.rule.target_cov, st.rows, st.cov, st.rows
        ));
    }
    s.push_str("\n\n![convergence](convergence.png)\n");
    s
}
