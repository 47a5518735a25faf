//! `report` of an adaptive sweep: subset simulation (`design = "subset"`: the estimate
//! P_f = Π p_i, its CoV and a table of the levels) or importance sampling (`design =
//! "importance"`: the FORM design point, the estimate and its CoV), recomputed from
//! `results.csv` by replaying its rows through the driver that chose them. The other report figures
//! (histograms, exceedance curves) are not drawn: the rows are conditional samples, not a
//! sample of the input distribution.

use super::files::remove_report_files;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::importance::ImportanceEstimate;
use crate::sweep::estimate::subset::Estimate;
use crate::sweep::plan::SweepSpec;
use crate::sweep::run::subset::{estimate_from_dir, DriverEstimate};
use crate::sweep::store::results::Manifest;
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// `report.json` of a subset sweep.
#[derive(Debug, Serialize)]
pub struct SubsetReport {
    pub sweep_name: String,
    pub metric: String,
    pub threshold: f64,
    pub level_probability: f64,
    pub samples_per_level: u64,
    /// P(metric > threshold).
    pub estimate: Estimate,
    /// P_f (1 ± 1.96 CoV), floored at 0: a normal-approximation 95 % interval.
    pub interval_95: [f64; 2],
    /// Plain Monte Carlo runs for the same CoV, (1 − P_f)/(P_f CoV²).
    pub monte_carlo_runs_for_same_cov: f64,
}

/// Writes `DIR/report.md` and `DIR/report.json` of a complete subset sweep.
pub fn report_subset(dir: &Path, spec: &SweepSpec) -> Result<PathBuf, SweepError> {
    let manifest = Manifest::read(dir)?;
    if !manifest.complete {
        return Err(SweepError::spec(
            "DIR",
            format!(
                "{} is incomplete ({} rows): finish it with sweep --resume",
                dir.display(),
                manifest.rows_done
            ),
        ));
    }
    let e = match estimate_from_dir(spec, dir)?.estimate() {
        DriverEstimate::Subset(e) => e,
        DriverEstimate::Importance(e) => return write_importance(dir, spec, e),
    };
    let s = spec.subset.as_ref().expect("a subset sweep has [subset]");
    let rep = SubsetReport {
        sweep_name: spec.name.clone(),
        metric: s.metric.clone(),
        threshold: s.threshold,
        level_probability: s.level_probability,
        samples_per_level: s.samples_per_level,
        interval_95: [
            (e.p_f * (1.0 - 1.96 * e.cov)).max(0.0),
            e.p_f * (1.0 + 1.96 * e.cov),
        ],
        monte_carlo_runs_for_same_cov: (1.0 - e.p_f) / (e.p_f * e.cov * e.cov),
        estimate: e,
    };
    remove_report_files(dir)?;
    let json = dir.join("report.json");
    let text = serde_json::to_string_pretty(&rep).expect("the report serialises") + "\n";
    std::fs::write(&json, text).map_err(io_err(&json))?;
    let path = dir.join("report.md");
    std::fs::write(&path, markdown(&rep)).map_err(io_err(&path))?;
    Ok(path)
}

/// `report.json` of an importance sweep.
#[derive(Debug, Serialize)]
pub struct ImportanceReport {
    pub sweep_name: String,
    pub metric: String,
    pub threshold: f64,
    /// P(metric > threshold).
    pub estimate: ImportanceEstimate,
    /// P_f (1 ± 1.96 CoV), floored at 0: a normal-approximation 95 % interval.
    pub interval_95: [f64; 2],
    /// Plain Monte Carlo runs for the same CoV, (1 − P_f)/(P_f CoV²).
    pub monte_carlo_runs_for_same_cov: f64,
}

fn write_importance(
    dir: &Path,
    spec: &SweepSpec,
    e: ImportanceEstimate,
) -> Result<PathBuf, SweepError> {
    let s = spec
        .importance
        .as_ref()
        .expect("an importance sweep has [importance]");
    let rep = ImportanceReport {
        sweep_name: spec.name.clone(),
        metric: s.metric.clone(),
        threshold: s.threshold,
        interval_95: [
            (e.p_f * (1.0 - 1.96 * e.cov)).max(0.0),
            e.p_f * (1.0 + 1.96 * e.cov),
        ],
        monte_carlo_runs_for_same_cov: (1.0 - e.p_f) / (e.p_f * e.cov * e.cov),
        estimate: e,
    };
    remove_report_files(dir)?;
    let json = dir.join("report.json");
    let text = serde_json::to_string_pretty(&rep).expect("the report serialises") + "\n";
    std::fs::write(&json, text).map_err(io_err(&json))?;
    let path = dir.join("report.md");
    std::fs::write(&path, importance_markdown(spec, &rep)).map_err(io_err(&path))?;
    Ok(path)
}

/// The markdown of an importance report.
pub fn importance_markdown(spec: &SweepSpec, r: &ImportanceReport) -> String {
    let e = &r.estimate;
    let mut m = String::new();
    let _ = writeln!(m, "# Importance sampling: {}\n", r.sweep_name);
    let _ = writeln!(
        m,
        "P({} > {}) = **{:.4e}**, CoV {:.3}, 95 % interval [{:.4e}, {:.4e}] (normal approximation), \
         from {} samples ({} above the threshold) around the FORM design point.{}\n",
        r.metric,
        r.threshold,
        e.p_f,
        e.cov,
        r.interval_95[0],
        r.interval_95[1],
        e.samples,
        e.failures,
        if e.stopped_on_target {
            " Stopped on the target CoV (a stopped estimate is biased by about +CoV², relative)."
        } else {
            ""
        }
    );
    let _ = writeln!(
        m,
        "{} deployments: {} for FORM ({} HL-RF iterations), {} samples; plain Monte Carlo would need {:.3e} for the same CoV.\n",
        e.runs, e.form_runs, e.form_iterations, e.samples, r.monte_carlo_runs_for_same_cov
    );
    let _ = writeln!(
        m,
        "FORM: β = {:.4}, Φ(−β) = {:.4e}.\n\n| parameter | design point u* (standard normal) |\n|---|---|",
        e.beta_form, e.p_form
    );
    let names = spec
        .parameters
        .iter()
        .filter(|p| matches!(&p.kind, crate::sweep::plan::ParamKind::Dist(d) if d.is_random()));
    for (p, u) in names.zip(&e.design_point) {
        let _ = writeln!(m, "| {} | {:.6} |", p.path, u);
    }
    m
}

fn opt(x: Option<f64>) -> String {
    x.map_or("—".into(), |v| format!("{v:.6}"))
}

/// The markdown of a subset report.
pub fn markdown(r: &SubsetReport) -> String {
    let e = &r.estimate;
    let mut m = String::new();
    let _ = writeln!(m, "# Subset simulation: {}\n", r.sweep_name);
    let _ = writeln!(
        m,
        "P({} > {}) = **{:.4e}**, CoV {:.3} (Au & Beck 2001's per-level CoVs, combined as the mean of the uncorrelated sum and the correlated bound), \
         95 % interval [{:.4e}, {:.4e}] (normal approximation).\n",
        r.metric, r.threshold, e.p_f, e.cov, r.interval_95[0], r.interval_95[1]
    );
    let _ = writeln!(
        m,
        "{} deployments in {} levels of {} (p = {}); plain Monte Carlo would need {:.3e} for the same CoV.{}\n",
        e.runs,
        e.levels.len(),
        r.samples_per_level,
        r.level_probability,
        r.monte_carlo_runs_for_same_cov,
        if e.converged {
            ""
        } else {
            " **max_levels stopped it before a level had n·p points above the threshold: the last p_i rests on fewer points (its CoV above; 0 points give P_f = 0 with an infinite CoV).**"
        }
    );
    let _ = writeln!(
        m,
        "| level | replica | conditioning b_i | next threshold | runs | failures | p_i | γ_i | CoV of p_i | acceptance | aCS scale λ (start → end) |\n|---|---|---|---|---|---|---|---|---|---|---|"
    );
    for l in &e.levels {
        let _ = writeln!(
            m,
            "| {} | {} | {} | {} | {} | {} | {:.4} | {:.3} | {:.3} | {} | {} |",
            l.level,
            l.replica,
            opt(l.conditioning),
            opt(l.next_threshold),
            l.runs,
            l.failures,
            l.p,
            l.gamma,
            l.cov,
            l.acceptance.map_or("—".into(), |a| format!("{a:.3}")),
            match (l.scale_start, l.scale_end) {
                (Some(a), Some(b)) => format!("{a:.3} → {b:.3}"),
                _ => "—".into(),
            }
        );
    }
    m
}
