//! The minimal-container search of `cablesweep design` for one scenario, on the engine.
//!
//! The peak tension is not monotone in the container: a container that empties while the
//! payout is fast arrests it with a snap far above any limit (paper case: 28 m → 2 790 N),
//! while no container at all gives 23 N, and one that empties while the payout coasts to its
//! end holds T̄. So nothing is assumed about the curve between the runs:
//!
//! 1. a run with the "unlimited" container gives the payout needed `P` (it must not empty);
//!    if it does not hold the limit no container does (a container ≥ `P` never empties);
//! 2. a coarse scan of `scan_intervals + 1` containers evenly spaced on the resolution grid
//!    `k·resolution_m` from 0 to the first grid point ≥ `P`, run in parallel;
//! 3. bisection, on the resolution grid, of the interval between the last scanned container
//!    that violates the limit and the next one (which holds): the answer is a grid point that
//!    holds the limit whose neighbour one resolution step below does not — both were run.
//!
//! The answer is therefore the lower end of the last feasible interval, the one that reaches
//! the unlimited container: every scanned container above it holds the limit. A scanned
//! container below the last violating one that also holds the limit means the feasible set is
//! not an interval (`feasible_interval = false`, `lowest_feasible_m`); a violating window
//! narrower than the scan spacing can be missed (raise `--scan-points`). The set of runs depends
//! only on the scenario and the options, never on the thread count.

use crate::output::Summary;
use crate::scenario::{Scenario, ScenarioError, ValidScenario};
use crate::sweep::backend::{Backend, DeploymentResult};
use crate::sweep::plan::columns::fmt_f64;
use rayon::prelude::*;

/// The tension metrics of the summary a limit can apply to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DesignMetric {
    /// Largest tension in any link over the mission.
    MaxTension,
    /// Largest tension at Ĉ (the winch).
    MaxTensionC,
    /// Largest tension in any link before the container empties (the whole run if it never does).
    MaxTensionBeforeEmpty,
    /// Largest tension in any link from the emptying on (0 when it never empties: nothing to hold).
    MaxTensionAfterEmpty,
}

impl DesignMetric {
    pub const ALL: [DesignMetric; 4] = [
        DesignMetric::MaxTension,
        DesignMetric::MaxTensionC,
        DesignMetric::MaxTensionBeforeEmpty,
        DesignMetric::MaxTensionAfterEmpty,
    ];

    /// The summary field's (and results column's) name.
    pub fn name(self) -> &'static str {
        match self {
            DesignMetric::MaxTension => "max_tension_n",
            DesignMetric::MaxTensionC => "max_tension_c_n",
            DesignMetric::MaxTensionBeforeEmpty => "max_tension_before_empty_n",
            DesignMetric::MaxTensionAfterEmpty => "max_tension_after_empty_n",
        }
    }

    /// What the metric measures, in words.
    pub fn meaning(self) -> &'static str {
        match self {
            DesignMetric::MaxTension => "any link, the whole mission",
            DesignMetric::MaxTensionC => "the tension at Ĉ, the winch, alone",
            DesignMetric::MaxTensionBeforeEmpty => "any link, before the container empties",
            DesignMetric::MaxTensionAfterEmpty => "any link, from the emptying on",
        }
    }

    pub fn parse(name: &str) -> Option<DesignMetric> {
        Self::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The metric of a run.
    pub fn value(self, s: &Summary) -> f64 {
        match self {
            DesignMetric::MaxTension => s.max_tension_n,
            DesignMetric::MaxTensionC => s.max_tension_c_n,
            DesignMetric::MaxTensionBeforeEmpty => s.max_tension_before_empty_n,
            DesignMetric::MaxTensionAfterEmpty => s.max_tension_after_empty_n.unwrap_or(0.0),
        }
    }
}

/// A limit holds when the metric is at most `limit·(1 + LIMIT_RTOL)`: a payout holding T̄ keeps
/// the tension at Ĉ at T̄ only to the engine's integration tolerance (relative 1e-6 by default;
/// the paper case's unlimited run peaks at T̄ + 4e-13 N), so a finer excess is not resolved.
pub const LIMIT_RTOL: f64 = 1e-6;

/// What to search for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchParams {
    pub limit_n: f64,
    pub metric: DesignMetric,
    /// Grid step of the answer, m.
    pub resolution_m: f64,
    /// Intervals of the coarse scan between 0 and the payout needed.
    pub scan_intervals: u32,
    /// The container of the "unlimited" run, m.
    pub unlimited_container_m: f64,
}

/// One run of the search.
#[derive(Debug, Clone, PartialEq)]
pub struct Probe {
    pub container_m: f64,
    /// The metric, N (None when the run failed).
    pub value_n: Option<f64>,
    pub holds: bool,
    /// The largest tension in any link, N (None when the run failed): what the fibre sees
    /// whatever the metric.
    pub max_tension_n: Option<f64>,
    /// When the container emptied, s (None: it never did, or the run failed).
    pub container_empty_s: Option<f64>,
}

/// The answer for one scenario.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct SearchResult {
    /// "ok", "infeasible" (not even the unlimited container holds the limit) or "failed".
    pub status: String,
    pub reason: String,
    /// The smallest container of the last feasible interval, on the resolution grid, m.
    pub min_container_m: Option<f64>,
    /// The fewest whole links of `split_length_m`, at least `min_container_m`, that hold the
    /// limit (checked by a run).
    pub min_container_links: Option<u64>,
    /// Cable paid out with the unlimited container, m.
    pub unlimited_payout_c_m: f64,
    /// The metric of the unlimited run, N.
    pub unlimited_peak_n: Option<f64>,
    /// The metric at `min_container_m` (holds the limit), N.
    pub peak_at_min_n: Option<f64>,
    /// The metric one resolution step below `min_container_m` (violates the limit; None when
    /// the answer is 0, or the run failed), N.
    pub peak_below_min_n: Option<f64>,
    /// The metric at `min_container_links` whole links, N.
    pub peak_at_links_n: Option<f64>,
    /// False when a scanned container below the answer's violating neighbour holds the limit.
    pub feasible_interval: Option<bool>,
    /// The smallest container seen to hold the limit, m.
    pub lowest_feasible_m: Option<f64>,
    /// The largest tension in any link at `min_container_m`, N (what the fibre sees there,
    /// whatever the metric held).
    pub max_tension_at_min_n: Option<f64>,
    /// When the container of `min_container_m` empties, s (None: it never does).
    pub container_empty_at_min_s: Option<f64>,
    /// What the reader should know (a non-interval feasible set, a failed run, …).
    pub note: String,
    /// Deployments run.
    pub runs: u32,
    /// Every run, in container order.
    pub probes: Vec<Probe>,
}

/// Runs `containers` (in parallel where the backend allows), results in order. A container
/// the scenario rejects (negative or not finite) is a failed run, not a probe.
fn run_all(backend: &dyn Backend, base: &Scenario, containers: &[f64]) -> Vec<DeploymentResult> {
    let built: Vec<Result<ValidScenario, ScenarioError>> = containers
        .iter()
        .map(|&c| {
            let mut s = base.clone();
            s.platform_c.container_m = c;
            s.validated()
        })
        .collect();
    let scenarios: Vec<ValidScenario> = built.iter().filter_map(|b| b.clone().ok()).collect();
    let batch = backend.batch_size().max(1);
    let chunks: Vec<&[ValidScenario]> = scenarios.chunks(batch).collect();
    let run = |chunk: &&[ValidScenario]| {
        let mut r = backend.run_batch(chunk);
        r.resize_with(chunk.len(), || {
            DeploymentResult::failed(
                crate::failure::FailKind::Backend,
                "backend returned too few results",
            )
        });
        r
    };
    let results: Vec<Vec<DeploymentResult>> = if backend.max_workers() > 1 {
        chunks.par_iter().map(run).collect()
    } else {
        chunks.iter().map(run).collect()
    };
    let mut ran = results.into_iter().flatten();
    built
        .into_iter()
        .map(|b| match b {
            Ok(_) => ran.next().unwrap_or_else(|| {
                DeploymentResult::failed(
                    crate::failure::FailKind::Backend,
                    "backend returned too few results",
                )
            }),
            Err(e) => DeploymentResult::failed(
                crate::failure::FailKind::InvalidModel,
                format!("invalid model: {e}"),
            ),
        })
        .collect()
}

/// The search's runs so far, keyed by grid index.
struct Runs<'a> {
    backend: &'a dyn Backend,
    base: &'a Scenario,
    params: SearchParams,
    done: std::collections::BTreeMap<u64, Probe>,
    failures: Vec<String>,
    count: u32,
}

/// Grid point k of the resolution grid k·R, m: k / (1/R) where 1/R is a whole number (1 cm:
/// 5623 / 100 = 56.23, not the 56.230000000000004 of 5623 × 0.01).
pub fn grid_point(k: u64, resolution_m: f64) -> f64 {
    let inv = 1.0 / resolution_m;
    if (inv - inv.round()).abs() < 1e-9 * inv {
        k as f64 / inv.round()
    } else {
        k as f64 * resolution_m
    }
}

/// The first grid point at or above `x_m` (a container that holds a payout of `x_m`).
pub fn grid_ceil(x_m: f64, resolution_m: f64) -> f64 {
    grid_point(
        (x_m / resolution_m - 1e-9).ceil().max(0.0) as u64,
        resolution_m,
    )
}

impl Runs<'_> {
    fn container(&self, k: u64) -> f64 {
        grid_point(k, self.params.resolution_m)
    }

    fn probe(&self, r: &DeploymentResult, container_m: f64) -> Probe {
        let ok = r.summary.status.is_ok();
        let value_n = ok.then(|| self.params.metric.value(&r.summary));
        Probe {
            container_m,
            value_n,
            holds: value_n.is_some_and(|v| v <= self.params.limit_n * (1.0 + LIMIT_RTOL)),
            max_tension_n: ok.then_some(r.summary.max_tension_n),
            container_empty_s: r.summary.container_empty_s.filter(|_| ok),
        }
    }

    /// Runs the grid points not run yet (in parallel).
    fn run(&mut self, ks: &[u64]) {
        let todo: Vec<u64> = ks
            .iter()
            .copied()
            .filter(|k| !self.done.contains_key(k))
            .collect();
        let containers: Vec<f64> = todo.iter().map(|&k| self.container(k)).collect();
        let results = run_all(self.backend, self.base, &containers);
        self.count += todo.len() as u32;
        for ((k, c), r) in todo.into_iter().zip(containers).zip(results) {
            if !r.summary.status.is_ok() {
                self.failures
                    .push(format!("{} m: {}", fmt_f64(c), r.summary.reason));
            }
            let p = self.probe(&r, c);
            self.done.insert(k, p);
        }
    }

    fn get(&self, k: u64) -> &Probe {
        &self.done[&k]
    }
}

/// The minimal container for `base` (see the module comment).
pub fn search_min_container(
    base: &Scenario,
    params: &SearchParams,
    backend: &dyn Backend,
) -> SearchResult {
    let split = base.platform_c.split_length_m;
    let mut out = SearchResult {
        status: "failed".into(),
        ..SearchResult::default()
    };
    let u = run_all(backend, base, &[params.unlimited_container_m]).remove(0);
    let mut runs = Runs {
        backend,
        base,
        params: *params,
        done: Default::default(),
        failures: Vec::new(),
        count: 1,
    };
    out.unlimited_payout_c_m = u.summary.payout_c_m;
    let up = runs.probe(&u, params.unlimited_container_m);
    out.unlimited_peak_n = up.value_n;
    if !u.summary.status.is_ok() {
        out.reason = format!("unlimited-container run: {}", u.summary.reason);
    } else if u.summary.container_emptied {
        out.reason = format!(
            "the \"unlimited\" container ({} m) empties: raise design_search.unlimited_container_m",
            fmt_f64(params.unlimited_container_m)
        );
    } else if !up.holds {
        out.status = "infeasible".into();
        out.reason = format!(
            "even an unlimited container gives {} = {} N > {} N",
            params.metric.name(),
            fmt_f64(up.value_n.unwrap_or(f64::NAN)),
            fmt_f64(params.limit_n)
        );
    } else {
        search_grid(&mut runs, u.summary.payout_c_m, &up, split, &mut out);
    }
    if !runs.failures.is_empty() {
        let n = runs.failures.len();
        let first = &runs.failures[0];
        let more = if n > 1 {
            format!(" (+{} more)", n - 1)
        } else {
            String::new()
        };
        push_note(
            &mut out.note,
            &format!("failed runs count as violating: {first}{more}"),
        );
    }
    out.runs = runs.count;
    out.probes = runs.done.into_values().collect();
    out
}

fn push_note(note: &mut String, s: &str) {
    if !note.is_empty() {
        note.push_str("; ");
    }
    note.push_str(s);
}

/// Steps 2 and 3 once the unlimited run holds the limit.
fn search_grid(
    runs: &mut Runs,
    payout_m: f64,
    unlimited: &Probe,
    split: f64,
    out: &mut SearchResult,
) {
    let unlimited_value_n = unlimited.value_n;
    let res = runs.params.resolution_m;
    // The first grid point at or above the payout needed (a container that never empties).
    let top = (payout_m / res - 1e-9).ceil().max(0.0) as u64;
    let n = u64::from(runs.params.scan_intervals.max(1));
    let mut scan: Vec<u64> = (0..=n).map(|i| (i * top + n / 2) / n).collect();
    scan.dedup();
    runs.run(&scan);
    if !runs.get(top).holds {
        out.reason = format!(
            "a {} m container (the payout needed, {} m, on the grid) does not hold the limit though the unlimited one does",
            fmt_f64(runs.container(top)),
            fmt_f64(payout_m)
        );
        return;
    }
    let last_bad = scan.iter().rposition(|&k| !runs.get(k).holds);
    let answer = match last_bad {
        None => 0,
        Some(j) => {
            let (mut lo, mut hi) = (scan[j], scan[j + 1]);
            while hi - lo > 1 {
                let mid = lo + (hi - lo) / 2;
                runs.run(&[mid]);
                if runs.get(mid).holds {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            hi
        }
    };
    let below_bad = last_bad.map_or(0, |j| scan[j]);
    let lowest = runs
        .done
        .iter()
        .find(|(_, p)| p.holds)
        .map(|(&k, _)| k)
        .unwrap_or(answer);
    out.feasible_interval = Some(lowest >= below_bad);
    out.lowest_feasible_m = Some(runs.container(lowest));
    if lowest < below_bad {
        push_note(
            &mut out.note,
            &format!(
                "the feasible set is not an interval: {} m holds the limit, {} m does not",
                fmt_f64(runs.container(lowest)),
                fmt_f64(runs.container(below_bad))
            ),
        );
    }
    let c = runs.container(answer);
    out.min_container_m = Some(c);
    out.peak_at_min_n = runs.get(answer).value_n;
    out.max_tension_at_min_n = runs.get(answer).max_tension_n;
    out.container_empty_at_min_s = runs.get(answer).container_empty_s;
    answer_notes(runs, answer, out);
    if answer > 0 {
        out.peak_below_min_n = runs.get(answer - 1).value_n;
    }
    // Whole links: the first count of `split` at or above the answer that holds, each run (one
    // may land in a violating window the scan did not see); a count holding the payout
    // needed never empties, so it is the unlimited run.
    let first = (c / split - 1e-9).ceil().max(0.0) as u64;
    let mut links = first;
    let p = loop {
        let links_m = links as f64 * split;
        let p = if (links_m - c).abs() <= 1e-9 * split {
            runs.get(answer).clone()
        } else if links_m >= payout_m {
            Probe {
                container_m: links_m,
                value_n: unlimited_value_n,
                holds: true,
                max_tension_n: unlimited.max_tension_n,
                container_empty_s: None,
            }
        } else {
            let r = run_all(runs.backend, runs.base, &[links_m]).remove(0);
            runs.count += 1;
            runs.probe(&r, links_m)
        };
        if p.holds {
            break p;
        }
        links += 1;
    };
    out.min_container_links = Some(links);
    out.peak_at_links_n = p.value_n;
    if links > first {
        push_note(
            &mut out.note,
            &format!(
                "{first} whole links ({} m) do not hold the limit, {links} do",
                fmt_f64(first as f64 * split)
            ),
        );
    }
    out.status = "ok".into();
}

/// What the answer means, where it is easy to misread (issue 22): the metric held is one
/// tension (the winch's alone, or the time before the emptying alone) while the fibre peaks
/// higher elsewhere; the answer's container empties at once, so a before-emptying metric
/// holds trivially. (Smaller containers that also hold have their own note.)
fn answer_notes(runs: &Runs, answer: u64, out: &mut SearchResult) {
    let p = &runs.params;
    let at = runs.get(answer);
    let answer_m = runs.container(answer);
    let limit = p.limit_n;
    if p.metric != DesignMetric::MaxTension {
        if let Some(peak) = at.max_tension_n.filter(|&t| t > limit * (1.0 + LIMIT_RTOL)) {
            push_note(
                &mut out.note,
                &format!(
                    "{} m holds {} ≤ {} N ({}) only: the fibre peaks at {} N there (max_tension_n; --metric max_tension_n holds every link)",
                    fmt_f64(answer_m),
                    p.metric.name(),
                    fmt_f64(limit),
                    p.metric.meaning(),
                    fmt_f64(peak)
                ),
            );
        }
    }
    if let Some(t) = at.container_empty_s {
        let what = if p.metric == DesignMetric::MaxTensionBeforeEmpty {
            format!(
                ": {} covers only the time before it, so this answer says nothing of the arrest (max_tension_after_empty_n)",
                p.metric.name()
            )
        } else {
            String::new()
        };
        push_note(
            &mut out.note,
            &format!(
                "{} m empties the container at t = {t:.4} s{}{what}",
                fmt_f64(answer_m),
                if answer_m <= runs.base.platform_c.split_length_m {
                    ", at once (less than one link of cable)"
                } else {
                    ""
                }
            ),
        );
    }
}
