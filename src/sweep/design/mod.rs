//! `cablesweep design`: over the cases of a sweep (typically a grid of T̄ × winds), the
//! smallest container that keeps a tension metric within a limit over the mission, found and
//! verified on the engine ([`search`]: scan, then bisection to `--resolution-m`).
//!
//! The output directory is created and checked (identity of a resumed run included) before any
//! deployment runs; `design.csv` grows case by case in case order, flushed after each chunk, so
//! a killed run loses at most a chunk and `--resume` finishes it with the same file. `--shard
//! K/N` takes cases K, K+N, … (the sweep's [`Shard`]).

pub mod plot;
pub mod quantile;
pub mod search;

use crate::sweep::backend::Backend;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::{fmt_f64, fmt_value};
use crate::sweep::plan::sampler::{build_scenario, Sampler};
use crate::sweep::plan::{Shard, SweepSpec};
use crate::sweep::run::lock::Lock;
use crate::sweep::run::run_dir::{check_out_dir, RunKind};
use crate::sweep::store::results::line_sample;
use rayon::prelude::*;
pub use search::{
    search_min_container, DesignMetric, Probe, SearchParams, SearchResult, LIMIT_RTOL,
};
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::{Path, PathBuf};

/// Default grid step of the answer, m.
pub const DEFAULT_RESOLUTION_M: f64 = 0.01;
/// Default intervals of the coarse scan.
pub const DEFAULT_SCAN_POINTS: u32 = 16;

#[derive(Debug, Clone)]
pub struct DesignOptions {
    pub out: PathBuf,
    /// Tension limit, N (overrides `[design_search] limit_n`); None: each case's T̄.
    pub limit_n: Option<f64>,
    /// A tension metric of the summary (default: `max_tension_n` for a limit in newtons,
    /// `max_tension_c_n` for T̄, the winch's set point).
    pub metric: Option<String>,
    pub resolution_m: f64,
    /// Intervals of the coarse scan between 0 and the payout needed.
    pub scan_points: u32,
    pub shard: Shard,
    /// Continue a partial design in `out` (a fresh start if there is none).
    pub resume: bool,
    pub threads: Option<usize>,
    pub progress: bool,
}

impl DesignOptions {
    pub fn new(out: impl Into<PathBuf>) -> DesignOptions {
        DesignOptions {
            out: out.into(),
            limit_n: None,
            metric: None,
            resolution_m: DEFAULT_RESOLUTION_M,
            scan_points: DEFAULT_SCAN_POINTS,
            shard: Shard::WHOLE,
            resume: false,
            threads: None,
            progress: false,
        }
    }
}

/// One row of `design.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignCase {
    pub case: u64,
    /// Applied parameter values of the case, in parameter order.
    pub values: Vec<toml::Value>,
    pub tension_limit_n: f64,
    /// The limit searched for (T̄ or the given limit).
    pub limit_n: f64,
    pub split_length_m: f64,
    pub result: SearchResult,
}

/// What a design run did.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignOutcome {
    /// The cases computed by this run (not those kept by a resume).
    pub cases: Vec<DesignCase>,
    pub resumed_cases: u64,
    pub complete: bool,
}

/// `design.json`: what produced `design.csv` (a resume must match it) and how far it got.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignManifest {
    pub cablesweep_version: String,
    pub sweep_hash: String,
    /// The limit in newtons, or null for each case's T̄.
    pub limit_n: Option<f64>,
    pub metric: String,
    pub resolution_m: f64,
    pub scan_points: u32,
    pub unlimited_container_m: f64,
    pub backend: String,
    pub precision: String,
    pub solver: String,
    pub shard: Option<String>,
    pub cases_expected: u64,
    pub cases_done: u64,
    pub complete: bool,
}

impl DesignManifest {
    /// The first identity field that differs from `other` (name, this value, other value).
    fn differs(&self, other: &DesignManifest) -> Option<(&'static str, String, String)> {
        let opt = |x: Option<f64>| x.map_or("T̄".to_string(), fmt_f64);
        let fields = [
            (
                "sweep file (hash)",
                self.sweep_hash.clone(),
                other.sweep_hash.clone(),
            ),
            ("--limit-n", opt(self.limit_n), opt(other.limit_n)),
            ("--metric", self.metric.clone(), other.metric.clone()),
            (
                "--resolution-m",
                fmt_f64(self.resolution_m),
                fmt_f64(other.resolution_m),
            ),
            (
                "--scan-points",
                self.scan_points.to_string(),
                other.scan_points.to_string(),
            ),
            (
                "design_search.unlimited_container_m",
                fmt_f64(self.unlimited_container_m),
                fmt_f64(other.unlimited_container_m),
            ),
            ("--backend", self.backend.clone(), other.backend.clone()),
            (
                "--precision",
                self.precision.clone(),
                other.precision.clone(),
            ),
            ("--solver", self.solver.clone(), other.solver.clone()),
            (
                "--shard",
                self.shard.clone().unwrap_or_else(|| "none".into()),
                other.shard.clone().unwrap_or_else(|| "none".into()),
            ),
        ];
        fields.into_iter().find(|(_, a, b)| a != b)
    }

    pub fn read(path: &Path) -> Result<DesignManifest, SweepError> {
        let text = std::fs::read_to_string(path).map_err(io_err(path))?;
        serde_json::from_str(&text)
            .map_err(|e| SweepError::other(format!("{}: {e}", path.display())))
    }

    /// Written atomically (temporary file + rename).
    fn write(&self, path: &Path) -> Result<(), SweepError> {
        let tmp = path.with_extension("json.tmp");
        let text = serde_json::to_string_pretty(self).expect("serialisable");
        std::fs::write(&tmp, text + "\n").map_err(io_err(&tmp))?;
        std::fs::rename(&tmp, path).map_err(io_err(path))
    }
}

fn finite_positive(x: f64, field: &str) -> Result<f64, SweepError> {
    if x.is_finite() && x > 0.0 {
        Ok(x)
    } else {
        Err(SweepError::spec(
            field,
            format!("{} is not a finite number > 0", fmt_f64(x)),
        ))
    }
}

/// The checked options: (limit in N or None for T̄, metric).
pub fn check_options(
    spec: &SweepSpec,
    options: &DesignOptions,
) -> Result<(Option<f64>, DesignMetric), SweepError> {
    if let Some(l) = options.limit_n {
        finite_positive(l, "--limit-n")?;
    }
    finite_positive(options.resolution_m, "--resolution-m")?;
    if options.scan_points == 0 {
        return Err(SweepError::spec("--scan-points", "must be at least 1"));
    }
    if options.threads == Some(0) {
        return Err(SweepError::spec("--threads", "must be at least 1"));
    }
    let limit = options
        .limit_n
        .or(spec.design_search.as_ref().and_then(|d| d.limit_n));
    let metric = match &options.metric {
        None if limit.is_some() => DesignMetric::MaxTension,
        None => DesignMetric::MaxTensionC,
        Some(name) => DesignMetric::parse(name).ok_or_else(|| {
            let names: Vec<&str> = DesignMetric::ALL.iter().map(|m| m.name()).collect();
            SweepError::spec(
                "--metric",
                format!(
                    "unknown metric `{name}` (expected one of {})",
                    names.join(", ")
                ),
            )
        })?,
    };
    Ok((limit, metric))
}

/// The columns of `design.csv`.
fn header(spec: &SweepSpec) -> Vec<String> {
    let mut h = vec!["case".to_string()];
    h.extend(spec.parameters.iter().map(|p| p.path.clone()));
    h.extend(
        [
            "tension_limit_n",
            "limit_n",
            "metric",
            "split_length_m",
            "min_container_m",
            "min_container_links",
            "peak_at_min_n",
            "peak_below_min_n",
            "peak_at_links_n",
            "feasible_interval",
            "lowest_feasible_m",
            "max_tension_at_min_n",
            "container_empty_at_min_s",
            "unlimited_payout_c_m",
            "unlimited_peak_n",
            "runs",
            "status",
            "reason",
            "note",
        ]
        .map(String::from),
    );
    h
}

fn csv_line(fields: &[String]) -> String {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(fields).expect("in-memory write");
    String::from_utf8(w.into_inner().expect("in-memory write")).expect("utf-8")
}

fn record(c: &DesignCase, metric: DesignMetric) -> Vec<String> {
    let opt = |x: Option<f64>| x.map(fmt_f64).unwrap_or_default();
    let r = &c.result;
    let mut rec = vec![c.case.to_string()];
    rec.extend(c.values.iter().map(fmt_value));
    rec.extend([
        fmt_f64(c.tension_limit_n),
        fmt_f64(c.limit_n),
        metric.name().to_string(),
        fmt_f64(c.split_length_m),
        opt(r.min_container_m),
        r.min_container_links
            .map(|k| k.to_string())
            .unwrap_or_default(),
        opt(r.peak_at_min_n),
        opt(r.peak_below_min_n),
        opt(r.peak_at_links_n),
        r.feasible_interval
            .map(|b| b.to_string())
            .unwrap_or_default(),
        opt(r.lowest_feasible_m),
        opt(r.max_tension_at_min_n),
        opt(r.container_empty_at_min_s),
        fmt_f64(r.unlimited_payout_c_m),
        opt(r.unlimited_peak_n),
        r.runs.to_string(),
        r.status.clone(),
        r.reason.replace(['\n', '\r'], " "),
        r.note.replace(['\n', '\r'], " "),
    ]);
    rec
}

/// The answer of one case in one line (what `design` prints per case): the container, the
/// metric it holds and what that metric measures, the smaller containers that also hold
/// (0 m among them) and the case's notes, so no answer reads as more than it is.
pub fn headline(spec: &SweepSpec, c: &DesignCase, metric: DesignMetric) -> String {
    let r = &c.result;
    let params: Vec<String> = spec
        .parameters
        .iter()
        .zip(&c.values)
        .map(|(p, v)| format!("{} = {}", p.path, fmt_value(v)))
        .collect();
    let mut line = format!("case {} ({})", c.case, params.join(", "));
    match (r.status.as_str(), r.min_container_m) {
        ("ok", Some(m)) => {
            line += &format!(
                ": {} m — every container tried from it up holds {} ≤ {} N ({})",
                fmt_f64(m),
                metric.name(),
                fmt_f64(c.limit_n),
                metric.meaning()
            );
            if let Some(low) = r.lowest_feasible_m.filter(|&l| l < m) {
                line += &format!(
                    "; {} m also holds{} (the feasible set is not an interval)",
                    fmt_f64(low),
                    if low == 0.0 {
                        ": no container, the payout stops as it starts"
                    } else {
                        ""
                    }
                );
            }
        }
        (status, _) => line += &format!(": {status}: {}", r.reason),
    }
    if !r.note.is_empty() {
        line += &format!(". Note: {}", r.note);
    }
    line
}

/// The rows of a partial `design.csv` that are this shard's first cases: (rows, bytes kept).
fn kept_rows(path: &Path, header: &str, shard: Shard) -> Result<(u64, u64), SweepError> {
    let data = std::fs::read(path).map_err(io_err(path))?;
    let text = String::from_utf8_lossy(&data);
    let body = text.strip_prefix(header).ok_or_else(|| {
        SweepError::other(format!(
            "{}: its header differs from this design's columns; cannot resume",
            path.display()
        ))
    })?;
    let (mut rows, mut offset) = (0u64, 0usize);
    while let Some(nl) = body[offset..].find('\n') {
        let line = &body[offset..offset + nl];
        if line_sample(line) != Some(shard.index(rows)) {
            return Err(SweepError::other(format!(
                "{}: row {} is not case {}; cannot resume",
                path.display(),
                rows + 1,
                shard.index(rows)
            )));
        }
        rows += 1;
        offset += nl + 1;
    }
    Ok((rows, (header.len() + offset) as u64))
}

fn design_case(
    spec: &SweepSpec,
    sampler: &Sampler,
    backend: &dyn Backend,
    index: u64,
    limit: Option<f64>,
    params: SearchParams,
) -> DesignCase {
    let sample = sampler.sample(spec, index);
    let (values, scenario) = build_scenario(spec, &sample);
    match scenario {
        Ok(s) => {
            let limit_n = limit.unwrap_or(s.platform_c.tension_limit_n);
            let params = SearchParams { limit_n, ..params };
            DesignCase {
                case: index,
                values,
                tension_limit_n: s.platform_c.tension_limit_n,
                limit_n,
                split_length_m: s.platform_c.split_length_m,
                result: search_min_container(&s, &params, backend),
            }
        }
        Err(e) => DesignCase {
            case: index,
            values,
            tension_limit_n: f64::NAN,
            limit_n: limit.unwrap_or(f64::NAN),
            split_length_m: f64::NAN,
            result: SearchResult {
                status: "invalid".into(),
                reason: e,
                unlimited_payout_c_m: f64::NAN,
                ..SearchResult::default()
            },
        },
    }
}

/// Runs the search over the cases of the sweep (this shard's); writes `design.csv`,
/// `design.json`, `sweep.toml` and, when complete, `design.png` to `options.out`.
pub fn run_design(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &DesignOptions,
) -> Result<DesignOutcome, SweepError> {
    let (limit, metric) = check_options(spec, options)?;
    let unlimited = spec
        .design_search
        .as_ref()
        .map_or(10_000.0, |d| d.unlimited_container_m);
    let params = SearchParams {
        limit_n: f64::NAN,
        metric,
        resolution_m: options.resolution_m,
        scan_intervals: options.scan_points,
        unlimited_container_m: unlimited,
    };
    let shard = options.shard;
    let expected = shard.len(spec.samples);
    let mut manifest = DesignManifest {
        cablesweep_version: env!("CARGO_PKG_VERSION").to_string(),
        sweep_hash: spec.hash(),
        limit_n: limit,
        metric: metric.name().to_string(),
        resolution_m: options.resolution_m,
        scan_points: options.scan_points,
        unlimited_container_m: unlimited,
        backend: backend.name(),
        precision: backend.precision(),
        solver: backend.solver(),
        shard: shard.label(),
        cases_expected: expected,
        cases_done: 0,
        complete: false,
    };

    // Everything that can fail on the directory fails here, before any deployment runs: a
    // directory of a sweep is refused, and the directory is locked (one writer, as a sweep's:
    // two designs resuming at once would write each case twice).
    let out = &options.out;
    check_out_dir(out, RunKind::Design)?;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let _lock = Lock::acquire(out, "design")?;
    let csv_path = out.join("design.csv");
    let json_path = out.join("design.json");
    let head = csv_line(&header(spec));
    let done = if csv_path.exists() {
        if !options.resume {
            return Err(SweepError::spec(
                "--out",
                format!(
                    "{} already holds a design: pass --resume to continue it, or choose another --out",
                    out.display()
                ),
            ));
        }
        let old = DesignManifest::read(&json_path)?;
        if let Some((field, was, now)) = old.differs(&manifest) {
            return Err(SweepError::spec(
                field,
                format!(
                    "{} holds a design with {field} = {was}, not {now}; cannot resume",
                    out.display()
                ),
            ));
        }
        let (rows, keep) = kept_rows(&csv_path, &head, shard)?;
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&csv_path)
            .map_err(io_err(&csv_path))?;
        f.set_len(keep).map_err(io_err(&csv_path))?;
        rows
    } else {
        std::fs::write(&csv_path, &head).map_err(io_err(&csv_path))?;
        0
    };
    manifest.cases_done = done;
    manifest.complete = done == expected;
    manifest.write(&json_path)?;
    let toml_path = out.join("sweep.toml");
    std::fs::write(&toml_path, &spec.resolved_text).map_err(io_err(&toml_path))?;
    let mut file = std::fs::OpenOptions::new()
        .append(true)
        .open(&csv_path)
        .map_err(io_err(&csv_path))?;

    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        // at most the backend's concurrent calls (the GPU backend: one)
        let cap = backend.max_workers().max(1);
        let threads = match options.threads {
            Some(t) => Some(t.min(cap)),
            None => (cap < usize::MAX).then_some(cap),
        };
        if let Some(t) = threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| SweepError::other(format!("thread pool: {e}")))?
    };
    let progress = if options.progress {
        let pb = indicatif::ProgressBar::new(expected);
        pb.set_position(done);
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let sampler = Sampler::new(spec);
    // Cases per flush: enough to keep the pool busy; the rows do not depend on it.
    let chunk = (2 * pool.current_num_threads()).max(1) as u64;
    let mut cases = Vec::new();
    let mut pos = done;
    while pos < expected {
        let end = (pos + chunk).min(expected);
        let batch: Vec<DesignCase> = pool.install(|| {
            (pos..end)
                .into_par_iter()
                .map(|p| {
                    let c = design_case(spec, &sampler, backend, shard.index(p), limit, params);
                    progress.inc(1);
                    c
                })
                .collect()
        });
        let text: String = batch.iter().map(|c| csv_line(&record(c, metric))).collect();
        file.write_all(text.as_bytes())
            .and_then(|_| file.flush())
            .map_err(io_err(&csv_path))?;
        pos = end;
        manifest.cases_done = pos;
        manifest.complete = pos == expected;
        manifest.write(&json_path)?;
        cases.extend(batch);
    }
    progress.finish_and_clear();
    file.sync_all().map_err(io_err(&csv_path))?;
    plot::plot_design(
        spec,
        &csv_path,
        &out.join("design.png"),
        limit,
        metric,
        None,
    )?;
    Ok(DesignOutcome {
        cases,
        resumed_cases: done,
        complete: true,
    })
}
