//! `cablesweep design`: over the cases of a sweep (typically a grid of T̄ × winds), the
//! minimal container capacity that keeps the tension at Ĉ within a limit over the mission.
//!
//! With the limit equal to T̄, one run with an unlimited container gives it directly: the
//! container pays out exactly while the tension would exceed T̄, so the payout needed is the
//! answer. For a limit above T̄ the answer is searched by bisection in whole links of
//! `split_length_m`, assuming (as the physics suggests) that more container never raises the
//! peak tension at Ĉ.

use super::backend::{Backend, DeploymentResult};
use super::results::{fmt_f64, fmt_value};
use super::sampling::{build_scenario, Sampler};
use super::spec::SweepSpec;
use super::{io_err, SweepError};
use crate::scenario::Scenario;
use rayon::prelude::*;
use std::path::PathBuf;

#[derive(Debug, Clone)]
pub struct DesignOptions {
    pub out: PathBuf,
    /// Tension limit at Ĉ, N (overrides `[design_search] limit_n`); None: each case's T̄.
    pub limit_n: Option<f64>,
    pub threads: Option<usize>,
    pub progress: bool,
}

/// The answer for one scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchResult {
    /// "ok", "infeasible" (no container keeps the tension within the limit) or "failed".
    pub status: String,
    pub reason: String,
    pub min_container_m: Option<f64>,
    /// The answer in whole links of `split_length_m` (bisection), or payout / split rounded up.
    pub min_container_links: Option<u64>,
    /// Cable paid out with the unlimited container, m.
    pub unlimited_payout_c_m: f64,
    /// Peak tension at Ĉ with the answer's container, N.
    pub max_tension_c_n: Option<f64>,
    /// Deployments run.
    pub runs: u32,
}

fn run_with(backend: &dyn Backend, base: &Scenario, container_m: f64) -> DeploymentResult {
    let mut s = base.clone();
    s.platform_c.container_m = container_m;
    backend
        .run_batch(std::slice::from_ref(&s))
        .pop()
        .unwrap_or_else(|| DeploymentResult::failed("backend returned no result"))
}

/// The minimal container for `base` and a tension limit (None: its T̄).
pub fn search_min_container(
    base: &Scenario,
    limit_n: Option<f64>,
    unlimited_container_m: f64,
    backend: &dyn Backend,
) -> SearchResult {
    let split = base.platform_c.split_length_m;
    let mut runs = 0u32;
    let mut run = |c: f64| {
        runs += 1;
        run_with(backend, base, c)
    };
    let u = run(unlimited_container_m);
    let mut out = SearchResult {
        status: "ok".into(),
        reason: String::new(),
        min_container_m: None,
        min_container_links: None,
        unlimited_payout_c_m: u.summary.payout_c_m,
        max_tension_c_n: None,
        runs: 0,
    };
    if u.summary.status != "ok" {
        out.status = "failed".into();
        out.reason = format!("unlimited-container run: {}", u.summary.reason);
    } else if u.summary.container_empty_s.is_some() {
        out.status = "failed".into();
        out.reason = format!("the \"unlimited\" container ({unlimited_container_m} m) empties: raise design_search.unlimited_container_m");
    } else {
        let links_needed = (u.summary.payout_c_m / split - 1e-9).ceil().max(0.0) as u64;
        match limit_n {
            None => {
                out.min_container_m = Some(u.summary.payout_c_m);
                out.min_container_links = Some(links_needed);
                out.max_tension_c_n = Some(u.summary.max_tension_c_n);
            }
            Some(limit) => {
                let feasible = |r: &DeploymentResult| {
                    r.summary.status == "ok" && r.summary.max_tension_c_n <= limit
                };
                if !feasible(&u) {
                    out.status = "infeasible".into();
                    out.reason = format!(
                        "even an unlimited container gives {} N at Ĉ > {limit} N",
                        fmt_f64(u.summary.max_tension_c_n)
                    );
                } else {
                    // hi: a feasible whole-link container (the payout needed, rounded up).
                    let mut hi = links_needed;
                    let mut hi_tension = None;
                    for extra in 0..4 {
                        let r = run((links_needed + extra) as f64 * split);
                        if feasible(&r) {
                            hi = links_needed + extra;
                            hi_tension = Some(r.summary.max_tension_c_n);
                            break;
                        }
                    }
                    match hi_tension {
                        None => {
                            out.status = "failed".into();
                            out.reason =
                                "no whole-link container near the payout needed is feasible".into();
                        }
                        Some(t_hi) => {
                            let mut best = (hi, t_hi);
                            if hi > 0 {
                                let r0 = run(0.0);
                                if feasible(&r0) {
                                    best = (0, r0.summary.max_tension_c_n);
                                } else {
                                    let mut lo = 0u64;
                                    while hi - lo > 1 {
                                        let mid = lo + (hi - lo) / 2;
                                        let r = run(mid as f64 * split);
                                        if feasible(&r) {
                                            hi = mid;
                                            best = (mid, r.summary.max_tension_c_n);
                                        } else {
                                            lo = mid;
                                        }
                                    }
                                }
                            }
                            out.min_container_links = Some(best.0);
                            out.min_container_m = Some(best.0 as f64 * split);
                            out.max_tension_c_n = Some(best.1);
                        }
                    }
                }
            }
        }
    }
    out.runs = runs;
    out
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

/// Runs the search over every case of the sweep; writes `design.csv` and `design.png` to
/// `options.out`.
pub fn run_design(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &DesignOptions,
) -> Result<Vec<DesignCase>, SweepError> {
    let limit = options
        .limit_n
        .or(spec.design_search.as_ref().and_then(|d| d.limit_n));
    let unlimited = spec
        .design_search
        .as_ref()
        .map_or(10_000.0, |d| d.unlimited_container_m);
    let sampler = Sampler::new(spec);
    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        // at most the backend's concurrent calls (the GPU backend: one)
        let cap = backend.max_workers().max(1);
        let threads = match options.threads {
            Some(t) => Some(t.max(1).min(cap)),
            None => (cap < usize::MAX).then_some(cap),
        };
        if let Some(t) = threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| SweepError::other(format!("thread pool: {e}")))?
    };
    let progress = if options.progress {
        indicatif::ProgressBar::new(spec.samples)
    } else {
        indicatif::ProgressBar::hidden()
    };
    let cases: Vec<DesignCase> = pool.install(|| {
        (0..spec.samples)
            .into_par_iter()
            .map(|i| {
                let sample = sampler.sample(spec, i);
                let (values, scenario) = build_scenario(spec, &sample);
                let case = match scenario {
                    Ok(s) => DesignCase {
                        case: i,
                        values,
                        tension_limit_n: s.platform_c.tension_limit_n,
                        limit_n: limit.unwrap_or(s.platform_c.tension_limit_n),
                        split_length_m: s.platform_c.split_length_m,
                        result: search_min_container(&s, limit, unlimited, backend),
                    },
                    Err(e) => DesignCase {
                        case: i,
                        values,
                        tension_limit_n: f64::NAN,
                        limit_n: limit.unwrap_or(f64::NAN),
                        split_length_m: f64::NAN,
                        result: SearchResult {
                            status: "invalid".into(),
                            reason: e,
                            min_container_m: None,
                            min_container_links: None,
                            unlimited_payout_c_m: f64::NAN,
                            max_tension_c_n: None,
                            runs: 0,
                        },
                    },
                };
                progress.inc(1);
                case
            })
            .collect()
    });
    progress.finish_and_clear();

    let out = &options.out;
    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let path = out.join("design.csv");
    let mut w = csv::Writer::from_path(&path)
        .map_err(|e| SweepError::other(format!("{}: {e}", path.display())))?;
    let mut header = vec!["case".to_string()];
    header.extend(spec.parameters.iter().map(|p| p.path.clone()));
    header.extend(
        [
            "tension_limit_n",
            "limit_n",
            "split_length_m",
            "min_container_m",
            "min_container_links",
            "unlimited_payout_c_m",
            "max_tension_c_n",
            "runs",
            "status",
            "reason",
        ]
        .map(String::from),
    );
    let csv_err = |e: csv::Error| SweepError::other(format!("{}: {e}", path.display()));
    w.write_record(&header).map_err(csv_err)?;
    for c in &cases {
        let mut rec = vec![c.case.to_string()];
        rec.extend(c.values.iter().map(fmt_value));
        let opt = |x: Option<f64>| x.map(fmt_f64).unwrap_or_default();
        rec.extend([
            fmt_f64(c.tension_limit_n),
            fmt_f64(c.limit_n),
            fmt_f64(c.split_length_m),
            opt(c.result.min_container_m),
            c.result
                .min_container_links
                .map(|k| k.to_string())
                .unwrap_or_default(),
            fmt_f64(c.result.unlimited_payout_c_m),
            opt(c.result.max_tension_c_n),
            c.result.runs.to_string(),
            c.result.status.clone(),
            c.result.reason.replace(['\n', '\r'], " "),
        ]);
        w.write_record(&rec).map_err(csv_err)?;
    }
    w.flush().map_err(io_err(&path))?;
    std::fs::write(out.join("sweep.toml"), &spec.resolved_text).map_err(io_err(out))?;

    // Plot: minimal container vs T̄, one curve per combination of the other parameters.
    let tbar_param = spec
        .parameters
        .iter()
        .position(|p| p.path == "platform_c.tension_limit_n");
    let mut series: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
    for c in &cases {
        let Some(m) = c.result.min_container_m else {
            continue;
        };
        let label = spec
            .parameters
            .iter()
            .zip(&c.values)
            .enumerate()
            .filter(|(i, (p, _))| {
                Some(*i) != tbar_param && matches!(p.kind, super::spec::ParamKind::Grid(_))
            })
            .map(|(_, (p, v))| {
                format!(
                    "{}={}",
                    p.path.rsplit('.').next().unwrap_or(&p.path),
                    fmt_value(v)
                )
            })
            .collect::<Vec<_>>()
            .join(", ");
        match series.iter_mut().find(|s| s.0 == label) {
            Some(s) => s.1.push((c.tension_limit_n, m)),
            None => series.push((label, vec![(c.tension_limit_n, m)])),
        }
    }
    for s in &mut series {
        s.1.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let title = match limit {
        None => "minimal container for tension at Ĉ <= T̄".to_string(),
        Some(l) => format!("minimal container for tension at Ĉ <= {l} N"),
    };
    super::report::line_plot(
        &out.join("design.png"),
        &title,
        "T̄ (N)",
        "minimal container (m)",
        &series,
    )?;
    Ok(cases)
}
