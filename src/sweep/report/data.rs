//! The figures of `cablesweep report`, computed from a sweep directory's stored records
//! (`results.csv`, `links.csv`) without running anything: the `Report` that `report.json`
//! holds and `report.md` renders.

use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate;
use crate::sweep::estimate::reliability::{
    failure_probability, link_risk, mean_probability, quantile_sorted, WeibullStrength,
};
use crate::sweep::estimate::stats::{clopper_pearson, wilson};
use crate::sweep::plan::analytic::VALUE_COLUMN;
use crate::sweep::plan::columns::fmt_value;
use crate::sweep::plan::columns::WEIBULL_RISK_COLUMN;
use crate::sweep::plan::{lookup, Design, Distribution, Mode, ParamKind, SweepSpec};
use crate::sweep::store::links::{self, read_links};
use crate::sweep::store::results::Manifest;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The three tension metrics the report always gives, with what they mean.
pub const TENSION_METRICS: &[(&str, &str)] = &[
    (
        "max_tension_n",
        "the largest tension in any link over the whole mission",
    ),
    (
        "max_tension_before_empty_n",
        "the largest tension in any link before the container empties (the whole mission when it never empties): the tension the deployment itself sets",
    ),
    (
        "max_tension_after_empty_n",
        "the largest tension in any link from the container's emptying on (the arrest and after); a deployment that never empties has none and counts as not exceeding",
    ),
];

/// The scenario field of the fibre's axial stiffness EA (N); absent: the rigid arrest.
pub const EA_PATH: &str = "cable.axial_stiffness_n";

/// What the report is computed under (the command line over the sweep file).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReportOptions {
    /// Strengths, N (empty: the sweep file's, else quantiles of the metric).
    pub strengths: Vec<f64>,
    /// The Weibull strength model (None: the sweep file's, if any).
    pub weibull: Option<WeibullStrength>,
}

/// A binomial proportion k/n with its intervals.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Proportion {
    pub k: u64,
    pub n: u64,
    pub estimate: f64,
    /// Standard error √(p(1 − p)/n) and coefficient of variation SE/p of the estimate.
    pub se: f64,
    pub cov: f64,
    pub wilson: [f64; 2],
    pub clopper_pearson: [f64; 2],
}

impl Proportion {
    pub fn new(k: u64, n: u64, confidence: f64) -> Proportion {
        let w = wilson(k, n, confidence);
        let c = clopper_pearson(k, n, confidence);
        let (se, cov) = estimate::convergence::proportion_se_cov(k, n);
        Proportion {
            k,
            n,
            se,
            cov,
            estimate: if n == 0 {
                f64::NAN
            } else {
                k as f64 / n as f64
            },
            wilson: [w.lo, w.hi],
            clopper_pearson: [c.lo, c.hi],
        }
    }
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ExceedanceEntry {
    pub strength_n: f64,
    pub k: u64,
    pub n: u64,
    pub estimate: f64,
    pub se: f64,
    pub cov: f64,
    pub wilson: [f64; 2],
    pub clopper_pearson: [f64; 2],
}

/// The Weibull strength model's parameters as the report states them.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WeibullParams {
    pub scale_n: f64,
    pub modulus: f64,
    pub reference_length_m: f64,
}

impl From<WeibullStrength> for WeibullParams {
    fn from(w: WeibullStrength) -> Self {
        WeibullParams {
            scale_n: w.scale_n,
            modulus: w.modulus,
            reference_length_m: w.reference_length_m,
        }
    }
}

/// Sample statistics of a metric's values, N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DistributionStats {
    pub n: u64,
    pub mean_n: f64,
    /// Standard error s/√n and coefficient of variation SE/|mean| of the mean.
    pub mean_se_n: f64,
    pub mean_cov: f64,
    pub std_n: f64,
    pub min_n: f64,
    pub q05_n: f64,
    pub q25_n: f64,
    pub median_n: f64,
    pub q75_n: f64,
    pub q95_n: f64,
    pub q99_n: f64,
    pub max_n: f64,
}

impl DistributionStats {
    fn of(sorted: &[f64]) -> Option<DistributionStats> {
        if sorted.is_empty() {
            return None;
        }
        let n = sorted.len() as f64;
        let mean = sorted.iter().sum::<f64>() / n;
        let sd =
            (sorted.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let q = |p| quantile_sorted(sorted, p);
        let (mean_se_n, mean_cov) =
            estimate::convergence::mean_se_cov(mean, sd, sorted.len() as u64);
        Some(DistributionStats {
            n: sorted.len() as u64,
            mean_n: mean,
            mean_se_n,
            mean_cov,
            std_n: sd,
            min_n: q(0.0),
            q05_n: q(0.05),
            q25_n: q(0.25),
            median_n: q(0.5),
            q75_n: q(0.75),
            q95_n: q(0.95),
            q99_n: q(0.99),
            max_n: q(1.0),
        })
    }
}

/// One tension metric over the ok deployments.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricReport {
    pub meaning: String,
    /// Ok deployments with a value (for `max_tension_after_empty_n`: those that emptied).
    pub n_values: u64,
    /// Over the values (None on a grid design, or without values).
    pub distribution: Option<DistributionStats>,
    /// P(metric > strength) over all ok deployments (None on a grid design).
    pub exceedance: Option<Vec<ExceedanceEntry>>,
    #[serde(skip)]
    pub sorted: Vec<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RigidArrest {
    /// Emptied deployments present and no EA: the rigid arrest sets the peaks.
    pub sets_peaks: bool,
    pub emptied: u64,
    /// Emptied deployments whose peak after the emptying exceeds the peak before it.
    pub peak_after_empty_above_before: u64,
    pub statement: String,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct WeibullReport {
    pub scale_n: f64,
    pub modulus: f64,
    pub reference_length_m: f64,
    /// "command line" or "sweep file".
    pub source: String,
    /// "links.csv" (recomputed from the per-link peaks) or "weibull_risk column".
    pub computed_from: String,
    /// Ok deployments with link records.
    pub n: u64,
    pub ok_without_link_records: u64,
    pub mean_pf: f64,
    pub interval: [f64; 2],
    pub max_pf: f64,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PointMetric {
    pub n: u64,
    pub mean_n: f64,
    pub min_n: f64,
    pub max_n: f64,
    /// Deployments of this point above each strength (in `parameters.strength_n` order).
    pub exceedances: Vec<u64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridPoint {
    /// The grid axes' values, in axis order (as in results.csv).
    pub values: Vec<String>,
    /// Ok deployments at the point (replicates).
    pub n: u64,
    pub container_emptied: u64,
    pub metrics: BTreeMap<String, PointMetric>,
    pub mean_pf: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GridReport {
    pub axes: Vec<String>,
    pub points: Vec<GridPoint>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeatmapReport {
    pub x: String,
    pub y: String,
    pub metric: String,
    pub x_values: Vec<String>,
    pub y_values: Vec<String>,
    /// Mean of the metric per cell, `[y][x]` (null: no ok deployment there).
    pub mean: Vec<Vec<Option<f64>>>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepInfo {
    pub name: String,
    pub design: String,
    pub samples: u64,
    pub seed: u64,
    pub backend: String,
    pub precision: String,
    pub solver: String,
    pub sweep_hash: String,
    pub rows: u64,
    /// The shard (`K/N`) whose directory this is; None for a whole (or merged) sweep.
    pub shard: Option<String>,
    /// The rows this directory is to hold (a shard's share of `samples`).
    pub rows_expected: u64,
    pub complete: bool,
    pub wall_s: f64,
    pub runs: u32,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Parameters {
    pub confidence: f64,
    /// The sweep's `[reliability] metric`.
    pub metric: String,
    pub strength_n: Vec<f64>,
    /// "command line", "sweep file" or "quantiles of <metric>".
    pub strength_source: String,
    pub weibull: Option<WeibullParams>,
    pub weibull_source: Option<String>,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Deployments {
    pub by_status: BTreeMap<String, u64>,
    pub failure_reasons: BTreeMap<String, u64>,
    pub ok: u64,
    /// The ok deployments that are independent draws, over which P(container empties), the
    /// distributions and the exceedance intervals are taken: all of them, except in a
    /// saltelli design, whose AB_i (and BA_i) rows recombine the A and B rows' columns.
    pub independent_ok: u64,
    /// How the independent rows were chosen (None: every row is one).
    pub independence: Option<String>,
    /// Completed deployments whose rigid chain carried compression beyond the tolerance
    /// (the `compression` column; outside the model's validity, issue 17 item 4).
    pub compression: u64,
}

/// Everything the report states.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    pub sweep: SweepInfo,
    pub parameters: Parameters,
    pub deployments: Deployments,
    /// The scenario's EA, N: a number, "swept" (a sweep parameter) or null (rigid arrest).
    pub axial_stiffness_n: serde_json::Value,
    pub p_container_empty: Proportion,
    pub rigid_arrest: RigidArrest,
    pub metrics: BTreeMap<String, MetricReport>,
    /// The metrics in the report's order (the three tension metrics, then the sweep's own).
    pub metric_order: Vec<String>,
    pub weibull: Option<WeibullReport>,
    pub grid: Option<GridReport>,
    pub heatmap: Option<HeatmapReport>,
    /// The figures written beside report.md.
    pub figures: Vec<String>,
    /// Sobol indices (a saltelli design; `super::sensitivity`).
    pub sensitivity: Option<super::sensitivity::SensitivityReport>,
    /// The running estimate (a monte-carlo or sobol design; `super::convergence`).
    pub convergence: Option<super::convergence::ConvergenceReport>,
    /// The inputs against the outcomes (`scatter_matrix.png`; `super::scatter`).
    pub scatter_matrix: Option<super::scatter::ScatterSummary>,
}

struct Row {
    sample: u64,
    emptied: Option<bool>,
    metrics: Vec<Option<f64>>,
    risk: Option<f64>,
    grid: Vec<String>,
    heat: Option<(String, String, Option<f64>)>,
}

fn parse_f64(s: Option<&str>) -> Option<f64> {
    s.and_then(|s| s.parse::<f64>().ok())
        .filter(|v| v.is_finite())
}

/// A numeric cell of an ok row: empty (absent: e.g. the after-emptying peak of a run that
/// never empties) or a number; anything else is a damaged row, which the report refuses
/// rather than silently dropping (`sweep --resume` recomputes such a row).
fn checked_cell(
    rec: &csv::StringRecord,
    i: usize,
    names: &csv::StringRecord,
    csv_path: &Path,
    row: u64,
) -> Result<(), SweepError> {
    match rec.get(i) {
        None | Some("") => Ok(()),
        Some(s) if s.parse::<f64>().is_ok() => Ok(()),
        Some(s) => Err(SweepError::other(format!(
            "{}: row {row} (an ok row), column `{}`: `{s}` is not a number: the results are damaged; `cablesweep sweep … --resume` recomputes such rows",
            csv_path.display(),
            names.get(i).unwrap_or("?")
        ))),
    }
}

/// The EA the sweep gives its deployments: its value (from the base scenario, or a parameter
/// fixed to it, as the shipped reliability study does), "swept" when a parameter varies it,
/// null when absent (the rigid arrest).
fn axial_stiffness(spec: &SweepSpec) -> serde_json::Value {
    let value = |v: &toml::Value| -> serde_json::Value {
        match v {
            toml::Value::Float(x) => (*x).into(),
            toml::Value::Integer(i) => (*i).into(),
            other => other.to_string().into(),
        }
    };
    if let Some(p) = spec.parameters.iter().find(|p| p.path == EA_PATH) {
        return match (&p.kind, p.mode) {
            (ParamKind::Dist(Distribution::Fixed(v)), Mode::Set) => value(v),
            _ => "swept".into(),
        };
    }
    lookup(&spec.base_tree, EA_PATH).map_or(serde_json::Value::Null, value)
}

/// Computes the report of a sweep directory under `options`.
pub fn compute(dir: &Path, options: &ReportOptions) -> Result<Report, SweepError> {
    let manifest = Manifest::read(dir)?;
    let sweep_path = dir.join("sweep.toml");
    let text = std::fs::read_to_string(&sweep_path).map_err(io_err(&sweep_path))?;
    let spec = SweepSpec::from_toml_str(&text, Path::new("."))?.with_samples(manifest.samples)?;
    let rel = spec.reliability.clone();
    // An analytic base has one metric, its value.
    let default_metric = match spec.analytic {
        Some(_) => VALUE_COLUMN,
        None => "max_tension_n",
    };
    let metric = rel
        .as_ref()
        .map_or(default_metric.to_string(), |r| r.metric.clone());
    let confidence = rel.as_ref().map_or(0.95, |r| r.confidence);
    let is_grid = spec.design == Design::Grid;

    let csv_path = dir.join("results.csv");
    let perr = |e: csv::Error| SweepError::other(format!("{}: {e}", csv_path.display()));
    let mut reader = csv::Reader::from_path(&csv_path).map_err(perr)?;
    let head = reader.headers().map_err(perr)?.clone();
    let col = |name: &str| head.iter().position(|h| h == name);
    let need = |name: &str, field: &str| {
        col(name).ok_or_else(|| {
            SweepError::spec(
                field,
                format!("`{name}` is not a column of {}", csv_path.display()),
            )
        })
    };
    let mut metric_order: Vec<String> = TENSION_METRICS
        .iter()
        .map(|m| m.0.to_string())
        .filter(|m| col(m).is_some())
        .collect();
    need(&metric, "reliability.metric")?;
    if !metric_order.contains(&metric) {
        metric_order.push(metric.clone());
    }
    let i_metrics: Vec<usize> = metric_order.iter().map(|m| col(m).unwrap()).collect();
    let i_fail_kind = col("fail_kind");
    let (i_sample, i_status, i_reason) = (
        need("sample", "results")?,
        need("status", "results")?,
        need("reason", "results")?,
    );
    let i_emptied = col("container_emptied");
    let i_compression = col("compression");
    let i_risk = col(WEIBULL_RISK_COLUMN);
    let axes = spec.grid_axes();
    let i_axes: Vec<usize> = axes.iter().filter_map(|a| col(a.0)).collect();

    // The heatmap: two grid axes and a metric.
    let hx = spec
        .report
        .heatmap_x
        .clone()
        .or(axes.first().map(|a| a.0.to_string()));
    let hy = spec
        .report
        .heatmap_y
        .clone()
        .or(axes.get(1).map(|a| a.0.to_string()));
    let hmetric = spec
        .report
        .heatmap_metric
        .clone()
        .unwrap_or("payout_c_m".into());
    let axis_values = |name: &str| {
        axes.iter()
            .find(|a| a.0 == name)
            .map(|a| a.1.iter().map(fmt_value).collect::<Vec<_>>())
    };
    let heat = match (&hx, &hy) {
        (Some(x), Some(y)) if x != y => match (axis_values(x), axis_values(y), col(x), col(y)) {
            (Some(ax), Some(ay), Some(ix), Some(iy)) => Some((
                x.clone(),
                y.clone(),
                ax,
                ay,
                ix,
                iy,
                need(&hmetric, "report.heatmap_metric")?,
            )),
            _ => None,
        },
        _ => None,
    };

    let mut by_status: BTreeMap<String, u64> = BTreeMap::new();
    let mut compression = 0u64;
    let mut reasons: BTreeMap<String, u64> = BTreeMap::new();
    let mut rows: Vec<Row> = Vec::new();
    let mut n_rows = 0u64;
    for rec in reader.records() {
        let rec = rec.map_err(perr)?;
        n_rows += 1;
        let status = rec.get(i_status).unwrap_or("").to_string();
        *by_status.entry(status.clone()).or_default() += 1;
        if status != "ok" {
            // failures group by their stable kind (the message holds the time, so it would
            // make one group per failure); invalid rows, which have none, by their reason
            let reason: String = match i_fail_kind.and_then(|i| rec.get(i)) {
                Some(kind) if !kind.is_empty() => kind.to_string(),
                _ => rec.get(i_reason).unwrap_or("").chars().take(120).collect(),
            };
            *reasons.entry(reason).or_default() += 1;
            continue;
        }
        if i_compression.and_then(|i| rec.get(i)) == Some("true") {
            compression += 1;
        }
        let sample = rec
            .get(i_sample)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| {
                SweepError::other(format!(
                    "{}: row {n_rows}: no sample index",
                    csv_path.display()
                ))
            })?;
        for &i in i_metrics.iter().chain(i_risk.iter()) {
            checked_cell(&rec, i, &head, &csv_path, n_rows)?;
        }
        rows.push(Row {
            sample,
            emptied: i_emptied
                .and_then(|i| rec.get(i))
                .and_then(|s| s.parse().ok()),
            metrics: i_metrics.iter().map(|&i| parse_f64(rec.get(i))).collect(),
            risk: i_risk.and_then(|i| parse_f64(rec.get(i))),
            grid: i_axes
                .iter()
                .map(|&i| rec.get(i).unwrap_or("").to_string())
                .collect(),
            heat: heat.as_ref().map(|h| {
                (
                    rec.get(h.4).unwrap_or("").to_string(),
                    rec.get(h.5).unwrap_or("").to_string(),
                    parse_f64(rec.get(h.6)),
                )
            }),
        });
    }
    let all_ok = rows.len() as u64;
    // A saltelli design's rows are N blocks A, AB_1…AB_D, [BA_1…BA_D,] B: only the A and B
    // rows are independent draws of the inputs (each AB_i shares all but one column with its
    // A), so the proportions and their intervals are taken over those 2N alone.
    let independence = spec.saltelli.map(|sal| {
        let block = sal.block();
        rows.retain(|r| {
            let k = r.sample % block;
            k == 0 || k == block - 1
        });
        format!(
            "a saltelli design: only its A and B rows are independent draws (each AB_i row is its A row with one column from B), so P(container empties), the distributions and the exceedances are over the {} ok A and B rows of the {all_ok} ok rows; the Sobol indices use them all",
            rows.len()
        )
    });
    let n_ok = rows.len() as u64;

    // Strengths: the command line's, the sweep file's, else quantiles of the metric.
    let mi = metric_order.iter().position(|m| *m == metric).unwrap();
    let mut metric_sorted: Vec<f64> = rows.iter().filter_map(|r| r.metrics[mi]).collect();
    metric_sorted.sort_by(f64::total_cmp);
    let (mut strengths, strength_source) = if !options.strengths.is_empty() {
        (options.strengths.clone(), "command line".to_string())
    } else if let Some(r) = rel.as_ref().filter(|r| !r.strength_n.is_empty()) {
        (r.strength_n.clone(), "sweep file".to_string())
    } else if !metric_sorted.is_empty() {
        (
            [0.5, 0.9, 0.99]
                .iter()
                .map(|&p| quantile_sorted(&metric_sorted, p))
                .collect(),
            format!("quantiles 50/90/99 % of {metric}"),
        )
    } else {
        (Vec::new(), "none".to_string())
    };
    strengths.sort_by(f64::total_cmp);
    strengths.dedup();

    let (weibull, weibull_source) = match (options.weibull, rel.as_ref().and_then(|r| r.weibull)) {
        (Some(w), _) => (Some(w), Some("command line".to_string())),
        (None, Some(w)) => (Some(w), Some("sweep file".to_string())),
        (None, None) => (None, None),
    };

    // The container's emptying and the arrest.
    let emptied = rows.iter().filter(|r| r.emptied == Some(true)).count() as u64;
    let with_flag = rows.iter().filter(|r| r.emptied.is_some()).count() as u64;
    let p_container_empty = Proportion::new(emptied, with_flag, confidence);
    let ea = axial_stiffness(&spec);
    let i_before = metric_order
        .iter()
        .position(|m| m == "max_tension_before_empty_n");
    let i_after = metric_order
        .iter()
        .position(|m| m == "max_tension_after_empty_n");
    let above = match (i_before, i_after) {
        (Some(b), Some(a)) => rows
            .iter()
            .filter(|r| matches!((r.metrics[b], r.metrics[a]), (Some(x), Some(y)) if y > x))
            .count() as u64,
        _ => 0,
    };
    let mut after_sorted: Vec<f64> = i_after
        .map(|a| rows.iter().filter_map(|r| r.metrics[a]).collect())
        .unwrap_or_default();
    after_sorted.sort_by(f64::total_cmp);
    let rigid_arrest = arrest_statement(&ea, emptied, n_ok, above, &after_sorted);

    // The metrics.
    let mut metrics = BTreeMap::new();
    for (j, name) in metric_order.iter().enumerate() {
        let mut sorted: Vec<f64> = rows.iter().filter_map(|r| r.metrics[j]).collect();
        sorted.sort_by(f64::total_cmp);
        // Every ok deployment counts (a missing value cannot exceed a strength), so the
        // three metrics share the denominator n and compare directly.
        let exceed = (!is_grid).then(|| {
            strengths
                .iter()
                .map(|&s| {
                    let k = (sorted.len() - sorted.partition_point(|&v| v <= s)) as u64;
                    let p = Proportion::new(k, n_ok, confidence);
                    ExceedanceEntry {
                        strength_n: s,
                        k,
                        n: n_ok,
                        estimate: p.estimate,
                        se: p.se,
                        cov: p.cov,
                        wilson: p.wilson,
                        clopper_pearson: p.clopper_pearson,
                    }
                })
                .collect()
        });
        let meaning = TENSION_METRICS.iter().find(|m| m.0 == name).map_or_else(
            || "the sweep's `[reliability] metric`".to_string(),
            |m| m.1.to_string(),
        );
        metrics.insert(
            name.clone(),
            MetricReport {
                meaning,
                n_values: sorted.len() as u64,
                distribution: if is_grid {
                    None
                } else {
                    DistributionStats::of(&sorted)
                },
                exceedance: exceed,
                sorted,
            },
        );
    }

    // The Weibull strength model: recomputed from the stored per-link peaks; the runner's
    // weibull_risk column only where no links are stored and the parameters are its own.
    let links = if weibull.is_some() {
        read_links(dir)?
    } else {
        None
    };
    let mut risks: BTreeMap<u64, f64> = BTreeMap::new();
    let weibull_report = match weibull {
        None => None,
        Some(w) => {
            let from_links = links.is_some();
            if !from_links && weibull_source.as_deref() != Some("sweep file") {
                return Err(SweepError::other(format!(
                    "{}: no per-link records (links.csv), so the Weibull model cannot be recomputed under --weibull; rerun the sweep",
                    dir.display()
                )));
            }
            let mut missing = 0u64;
            for r in &rows {
                let risk = match &links {
                    Some(l) => l.get(&r.sample).map(|ls| {
                        ls.iter()
                            .map(|x| link_risk(x.length_m, x.peak_tension_n, &w))
                            .sum()
                    }),
                    None => r.risk,
                };
                match risk {
                    Some(x) => {
                        risks.insert(r.sample, x);
                    }
                    None => missing += 1,
                }
            }
            let pf: Vec<f64> = risks.values().map(|&x| failure_probability(x)).collect();
            let m = mean_probability(&pf, confidence);
            Some(WeibullReport {
                scale_n: w.scale_n,
                modulus: w.modulus,
                reference_length_m: w.reference_length_m,
                source: weibull_source.clone().unwrap_or_default(),
                computed_from: if from_links {
                    links::LINKS_CSV.to_string()
                } else {
                    format!("{WEIBULL_RISK_COLUMN} column")
                },
                n: m.n,
                ok_without_link_records: missing,
                mean_pf: m.mean,
                interval: [m.interval.lo, m.interval.hi],
                max_pf: pf.iter().copied().fold(f64::NAN, f64::max),
            })
        }
    };

    let grid = is_grid.then(|| grid_report(&spec, &rows, &metric_order, &strengths, &risks));
    let heatmap = heat.map(|(x, y, ax, ay, ..)| {
        let mut cells: BTreeMap<(usize, usize), (f64, u64)> = BTreeMap::new();
        for r in &rows {
            if let Some((xv, yv, Some(m))) = &r.heat {
                if let (Some(px), Some(py)) = (
                    ax.iter().position(|a| a == xv),
                    ay.iter().position(|a| a == yv),
                ) {
                    let c = cells.entry((px, py)).or_insert((0.0, 0));
                    c.0 += m;
                    c.1 += 1;
                }
            }
        }
        let mean = (0..ay.len())
            .map(|j| {
                (0..ax.len())
                    .map(|i| cells.get(&(i, j)).map(|(s, c)| s / *c as f64))
                    .collect()
            })
            .collect();
        HeatmapReport {
            x,
            y,
            metric: hmetric.clone(),
            x_values: ax,
            y_values: ay,
            mean,
        }
    });

    let mut rep = Report {
        sweep: SweepInfo {
            name: spec.name.clone(),
            design: spec.design.name().to_string(),
            samples: manifest.samples,
            seed: spec.seed,
            backend: manifest.backend.clone(),
            precision: manifest.precision.clone(),
            solver: manifest.solver.clone(),
            sweep_hash: manifest.sweep_hash.clone(),
            rows: n_rows,
            shard: manifest.shard.clone(),
            rows_expected: manifest.rows_expected,
            complete: manifest.complete && n_rows == manifest.rows_expected,
            wall_s: manifest.wall_s,
            runs: manifest.runs,
        },
        parameters: Parameters {
            confidence,
            metric,
            strength_n: strengths,
            strength_source,
            weibull: weibull.map(WeibullParams::from),
            weibull_source,
        },
        deployments: Deployments {
            by_status,
            failure_reasons: reasons,
            ok: all_ok,
            independent_ok: n_ok,
            independence,
            compression,
        },
        axial_stiffness_n: ea,
        p_container_empty,
        rigid_arrest,
        metrics,
        metric_order,
        weibull: weibull_report,
        grid,
        heatmap,
        figures: Vec::new(),
        sensitivity: super::sensitivity::compute(dir, &spec)?,
        convergence: None,
        scatter_matrix: None,
    };
    let m = &rep.parameters.metric;
    let exceeded = rep.metrics.get(m).and_then(|r| {
        r.exceedance
            .iter()
            .flatten()
            .filter(|e| e.k > 0)
            .map(|e| e.strength_n)
            .next_back()
    });
    rep.convergence = super::convergence::compute(
        dir,
        &spec,
        &manifest,
        m,
        exceeded,
        rep.parameters.confidence,
    )?;
    Ok(rep)
}

/// Whether the rigid arrest sets the peaks, in words.
fn arrest_statement(
    ea: &serde_json::Value,
    emptied: u64,
    n_ok: u64,
    above: u64,
    after_sorted: &[f64],
) -> RigidArrest {
    let sets_peaks = emptied > 0 && ea.is_null();
    let statement = if emptied == 0 {
        "No ok deployment emptied the container: every peak is the deployment's own (max_tension_n = max_tension_before_empty_n).".to_string()
    } else if sets_peaks {
        format!(
            "{emptied} of the {n_ok} ok deployments emptied the container. The scenario gives no `{EA_PATH}`, so the engine arrests the payout rigidly: the links are inextensible and the emptying is a velocity jump (an impulse, `arrest_impulse_n_s`); the tensions right after it (max_tension_after_empty_n: median {:.4} N, max {:.4} N; above the peak before the emptying in {above} of these {emptied}) are those of an inextensible chain stopped at once, which no property of the fibre limits. They are an artefact of the rigid model: a real fibre's snap is bounded by its axial stiffness, about Δv·√(EA·ρ). So here max_tension_n, its exceedance probabilities and the Weibull risk measure mostly whether the container empties (p_container_empty); max_tension_before_empty_n is the tension the deployment itself sets. Set `{EA_PATH}` for a physical arrest.",
            quantile_sorted(after_sorted, 0.5),
            quantile_sorted(after_sorted, 1.0),
        )
    } else {
        format!(
            "{emptied} of the {n_ok} ok deployments emptied the container; the scenario sets `{EA_PATH}` = {ea} N, so the arrest is elastic (its peak follows Δv·√(EA·ρ)) and max_tension_after_empty_n is a physical snap."
        )
    };
    RigidArrest {
        sets_peaks,
        emptied,
        peak_after_empty_above_before: above,
        statement,
    }
}

/// One entry per grid point (in sample order), replicates pooled.
fn grid_report(
    spec: &SweepSpec,
    rows: &[Row],
    metric_order: &[String],
    strengths: &[f64],
    risks: &BTreeMap<u64, f64>,
) -> GridReport {
    let mut points: Vec<GridPoint> = Vec::new();
    let mut index: BTreeMap<Vec<String>, usize> = BTreeMap::new();
    let mut pf_sums: Vec<(f64, u64)> = Vec::new();
    for r in rows {
        let i = *index.entry(r.grid.clone()).or_insert_with(|| {
            points.push(GridPoint {
                values: r.grid.clone(),
                n: 0,
                container_emptied: 0,
                metrics: BTreeMap::new(),
                mean_pf: None,
            });
            pf_sums.push((0.0, 0));
            points.len() - 1
        });
        let p = &mut points[i];
        p.n += 1;
        p.container_emptied += u64::from(r.emptied == Some(true));
        for (j, name) in metric_order.iter().enumerate() {
            let m = p.metrics.entry(name.clone()).or_insert(PointMetric {
                n: 0,
                mean_n: 0.0,
                min_n: f64::INFINITY,
                max_n: f64::NEG_INFINITY,
                exceedances: vec![0; strengths.len()],
            });
            if let Some(v) = r.metrics[j] {
                m.n += 1;
                m.mean_n += v;
                m.min_n = m.min_n.min(v);
                m.max_n = m.max_n.max(v);
                for (e, &s) in m.exceedances.iter_mut().zip(strengths) {
                    *e += u64::from(v > s);
                }
            }
        }
        if let Some(&x) = risks.get(&r.sample) {
            pf_sums[i].0 += failure_probability(x);
            pf_sums[i].1 += 1;
        }
    }
    for (p, (s, c)) in points.iter_mut().zip(pf_sums) {
        for m in p.metrics.values_mut() {
            if m.n > 0 {
                m.mean_n /= m.n as f64;
            } else {
                (m.mean_n, m.min_n, m.max_n) = (f64::NAN, f64::NAN, f64::NAN);
            }
        }
        p.mean_pf = (c > 0).then(|| s / c as f64);
    }
    GridReport {
        axes: spec.grid_axes().iter().map(|a| a.0.to_string()).collect(),
        points,
    }
}
