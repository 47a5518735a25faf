//! `cablesweep design`: the smallest container holding a tension limit, found by a scan and a
//! bisection on a resolution grid (src/sweep/design/search.rs).
//!
//! - A fake backend with a known non-monotone peak-vs-container curve (a hump from the arrest
//!   snap, like the rigid arrest's 0 m → 23 N, 28 m → 2 790 N): the answer against the
//!   curve's own root, the non-interval flag, determinism across threads, shards, resume, the
//!   directory checked before any run, and bad arguments (exit 2, nothing written).
//! - The real engine: the paper case at d = 0.3, 0.5 and 0.9 mm, each answer re-run
//!   independently (holds at the answer, not 1 cm below), and the `max_tension_n` case against
//!   a brute-force scan of `platform_c.container_m`.

mod sweep_common;
use cablesweep::output::{Status, Summary};
use cablesweep::scenario::ValidScenario;
use cablesweep::sweep::design::{
    run_design, search_min_container, DesignMetric, DesignOptions, SearchParams, LIMIT_RTOL,
};
use cablesweep::sweep::{Backend, DeploymentResult, Shard, SweepError};
use cablesweep::{RunOptions, Scenario};
use rayon::prelude::*;
use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};
use sweep_common::*;

/// Payout needed by the fake, m (depends on the case through T̄).
fn hump_needed(s: &Scenario) -> f64 {
    20.0 + 100.0 / s.platform_c.tension_limit_n
}

/// The fake's peak tension for the fraction y = 1 − c/P of the payout the container lacks:
/// 23 N with no container (y = 1), a snap hump of up to ~440 N in between, 0 at y = 0
/// (floored at T̄ by the payout itself).
fn hump(y: f64) -> f64 {
    23.0 * y + 3000.0 * (1.0 - y) * y * y
}

fn hump_peak(s: &Scenario) -> f64 {
    let p = hump_needed(s);
    let c = s.platform_c.container_m;
    let tbar = s.platform_c.tension_limit_n;
    if c >= p {
        tbar
    } else {
        hump(1.0 - c / p).max(tbar)
    }
}

/// A backend whose peak follows `hump_peak`; counts its runs.
struct HumpBackend {
    runs: AtomicUsize,
}

impl HumpBackend {
    fn new() -> HumpBackend {
        HumpBackend {
            runs: AtomicUsize::new(0),
        }
    }
}

impl Backend for HumpBackend {
    fn name(&self) -> String {
        "hump".into()
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        self.runs.fetch_add(scenarios.len(), Ordering::Relaxed);
        scenarios
            .iter()
            .map(|s| {
                let p = hump_needed(s);
                let peak = hump_peak(s);
                DeploymentResult {
                    summary: Summary {
                        status: Status::Ok,
                        payout_c_m: s.platform_c.container_m.min(p),
                        container_emptied: s.platform_c.container_m < p,
                        max_tension_c_n: peak,
                        max_tension_n: peak,
                        max_tension_before_empty_n: s.platform_c.tension_limit_n,
                        ..Summary::default()
                    },
                    links: Vec::new(),
                }
            })
            .collect()
    }
}

/// The continuum boundary of the last feasible interval: the smallest y > 0 with
/// hump(y) = limit, by bisection on the formula (hump rises from 0 on (0, 1/3]).
fn hump_boundary_m(p: f64, limit: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0 / 3.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if hump(mid) > limit {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    p * (1.0 - 0.5 * (lo + hi))
}

fn grid_spec() -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        "design = \"grid\"",
        r#"
[[parameter]]
path = "platform_c.tension_limit_n"
grid = [2.0, 4.0, 8.0]
[[parameter]]
path = "environment.wind.speed_mps"
grid = [0.0, 20.0]
"#,
    ))
}

fn options(out: &Path, limit: Option<f64>, threads: usize) -> DesignOptions {
    DesignOptions {
        limit_n: limit,
        threads: Some(threads),
        ..DesignOptions::new(out)
    }
}

#[test]
fn the_answer_is_the_boundary_of_the_last_feasible_interval() {
    let spec = grid_spec();
    let tmp = tempfile::tempdir().unwrap();
    let res = 0.01;
    for limit in [None, Some(10.0), Some(30.0)] {
        let backend = HumpBackend::new();
        let out = tmp.path().join(format!("{limit:?}"));
        let outcome = run_design(&spec, &backend, &options(&out, limit, 2)).unwrap();
        assert_eq!(outcome.cases.len(), 6);
        for c in &outcome.cases {
            let r = &c.result;
            assert_eq!(r.status, "ok", "{}", r.reason);
            let tbar = c.tension_limit_n;
            let l = limit.unwrap_or(tbar);
            let p = 20.0 + 100.0 / tbar;
            let answer = r.min_container_m.unwrap();
            // On the grid (k·res to rounding) …
            assert!(((answer / res).round() * res - answer).abs() < 1e-9);
            // … at or above the continuum boundary and less than a step above it. With limit
            // T̄ the boundary is where the hump falls to T̄; the tolerance LIMIT_RTOL moves it by
            // at most P·(T̄·1e-6)/23 ≪ 1e-9 m of the grid (hump'(0) = 23 N).
            let boundary = hump_boundary_m(p, l * (1.0 + LIMIT_RTOL));
            assert!(
                answer >= boundary - 1e-9 && answer - res < boundary,
                "case {}: {answer} vs boundary {boundary}",
                c.case
            );
            // The search's own verification runs: the answer holds, a step below does not.
            let tol = l * (1.0 + LIMIT_RTOL);
            assert!(r.peak_at_min_n.unwrap() <= tol);
            assert!(r.peak_below_min_n.unwrap() > tol);
            // 23 N at 0 m holds a 30 N limit: the feasible set is [0, a] ∪ [answer, ∞).
            let not_interval = l >= 23.0;
            assert_eq!(r.feasible_interval, Some(!not_interval), "limit {l}");
            if not_interval {
                assert_eq!(r.lowest_feasible_m, Some(0.0));
                assert!(r.note.contains("not an interval"), "{}", r.note);
            }
            // Whole links: the answer rounded up to split_length_m (1 m), checked by a run.
            assert_eq!(r.min_container_links, Some((answer - 1e-9).ceil() as u64));
            // unlimited + 17 scan points + bisection of a ≤ 7 m interval to 1 cm (10) + links.
            assert!(r.runs <= 1 + 17 + 10 + 1, "{} runs", r.runs);
        }
        let csv = std::fs::read_to_string(out.join("design.csv")).unwrap();
        assert!(csv
            .lines()
            .next()
            .unwrap()
            .contains("min_container_m,min_container_links"));
        assert!(out.join("design.png").exists() && out.join("design.json").exists());
    }
}

#[test]
fn design_csv_is_identical_across_threads_and_shards() {
    let spec = grid_spec();
    let tmp = tempfile::tempdir().unwrap();
    let backend = HumpBackend::new();
    let read = |d: &str| std::fs::read_to_string(tmp.path().join(d).join("design.csv")).unwrap();
    run_design(
        &spec,
        &backend,
        &options(&tmp.path().join("t1"), Some(30.0), 1),
    )
    .unwrap();
    run_design(
        &spec,
        &backend,
        &options(&tmp.path().join("t2"), Some(30.0), 2),
    )
    .unwrap();
    assert_eq!(read("t1"), read("t2"));
    let mut rows: Vec<String> = Vec::new();
    for k in 0..2 {
        let o = DesignOptions {
            shard: Shard { k, n: 2 },
            ..options(&tmp.path().join(format!("s{k}")), Some(30.0), 2)
        };
        let outcome = run_design(&spec, &backend, &o).unwrap();
        assert!(outcome.cases.iter().all(|c| c.case % 2 == k));
        rows.extend(read(&format!("s{k}")).lines().skip(1).map(String::from));
    }
    rows.sort_by_key(|l| l.split(',').next().unwrap().parse::<u64>().unwrap());
    let whole: Vec<String> = read("t1").lines().skip(1).map(String::from).collect();
    assert_eq!(rows, whole);
}

#[test]
fn resume_finishes_a_cut_design_with_the_same_file() {
    let spec = grid_spec();
    let tmp = tempfile::tempdir().unwrap();
    let backend = HumpBackend::new();
    let full = tmp.path().join("full");
    run_design(&spec, &backend, &options(&full, Some(10.0), 1)).unwrap();
    let expected = std::fs::read_to_string(full.join("design.csv")).unwrap();
    // Cut after three rows and half of the fourth, as a kill would.
    let cut = tmp.path().join("cut");
    std::fs::create_dir_all(&cut).unwrap();
    std::fs::copy(full.join("design.json"), cut.join("design.json")).unwrap();
    let lines: Vec<&str> = expected.split_inclusive('\n').collect();
    let partial = format!("{}{}", lines[..4].concat(), &lines[4][..10]);
    std::fs::write(cut.join("design.csv"), partial).unwrap();
    // Without --resume an existing design is refused, before any run.
    let before = backend.runs.load(Ordering::Relaxed);
    let e = run_design(&spec, &backend, &options(&cut, Some(10.0), 1)).unwrap_err();
    assert_eq!(e.field(), Some("--out"), "{e}");
    // Another metric is another design: refused, nothing run.
    let other = DesignOptions {
        metric: Some("max_tension_c_n".into()),
        resume: true,
        ..options(&cut, Some(10.0), 1)
    };
    let e = run_design(&spec, &backend, &other).unwrap_err();
    assert_eq!(e.field(), Some("--metric"), "{e}");
    assert_eq!(backend.runs.load(Ordering::Relaxed), before);
    let resumed = DesignOptions {
        resume: true,
        ..options(&cut, Some(10.0), 2)
    };
    let outcome = run_design(&spec, &backend, &resumed).unwrap();
    assert_eq!(outcome.resumed_cases, 3);
    assert_eq!(outcome.cases.len(), 3);
    assert_eq!(
        std::fs::read_to_string(cut.join("design.csv")).unwrap(),
        expected
    );
    assert!(cut.join("design.png").exists());
}

#[test]
fn an_unwritable_output_directory_fails_before_any_run() {
    let spec = grid_spec();
    let tmp = tempfile::tempdir().unwrap();
    // A path under a regular file cannot be created (whoever runs the test, root included).
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let backend = HumpBackend::new();
    let e = run_design(&spec, &backend, &options(&file.join("out"), None, 2)).unwrap_err();
    assert!(matches!(e, SweepError::Io { .. }), "{e}");
    assert_eq!(backend.runs.load(Ordering::Relaxed), 0);
}

/// `cablesweep design` with bad arguments: exit 2, one line naming the argument, nothing
/// written, no deployment (each answers at once).
#[test]
fn bad_arguments_exit_2_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("s.sweep.toml");
    std::fs::write(
        &sweep,
        sweep_text(
            "design = \"grid\"",
            "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = [4.0]\n",
        ),
    )
    .unwrap();
    let cases: [(&[&str], &str); 8] = [
        (&["--limit-n", "0"], "--limit-n"),
        (&["--limit-n=-3"], "--limit-n"),
        (&["--limit-n", "NaN"], "--limit-n"),
        (&["--limit-n", "inf"], "--limit-n"),
        (&["--resolution-m", "0"], "--resolution-m"),
        (&["--resolution-m=-0.01"], "--resolution-m"),
        (&["--metric", "max_tension"], "--metric"),
        (&["--scan-points", "0"], "--scan-points"),
    ];
    for (args, field) in cases {
        let out = tmp.path().join("out");
        let o = Command::new(env!("CARGO_BIN_EXE_cablesweep"))
            .arg("design")
            .arg(&sweep)
            .arg("--out")
            .arg(&out)
            .args(["--backend", "cpu", "--quiet"])
            .args(args)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {stderr}");
        assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
        assert!(
            stderr.starts_with(&format!("error: invalid sweep field `{field}`: ")),
            "{args:?}: {stderr}"
        );
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}

#[test]
fn bands_take_median_and_range_per_abscissa() {
    use cablesweep::sweep::design::plot::bands;
    let b = bands(&[(1.0, 2.0), (2.0, 5.0), (1.0, 4.0), (1.0, 3.0)]);
    assert_eq!(b, vec![(1.0, 3.0, 2.0, 4.0), (2.0, 5.0, 5.0, 5.0)]);
    // A random abscissa (100 distinct values) is binned into 12 bands, not 100 points.
    let pts: Vec<(f64, f64)> = (0..100).map(|i| (i as f64, (i % 7) as f64)).collect();
    assert_eq!(bands(&pts).len(), 12);
}

// ---- the real engine -------------------------------------------------------------------

/// The paper example with cable diameter `d_m`, cut at 3 s: at d = 0.3, 0.5 and 0.9 mm the
/// payout ends by 2.7 s and the tension only falls after it (0.23 → 0.20 N at Ĉ from 2.75 to
/// 4 s with an unlimited container), so every emptying, snap and peak of the 4 s mission lies
/// inside it, at three quarters of the cost.
fn paper_short(d_m: f64) -> Scenario {
    let text = BASE
        .replace("t_end_s = 4.0", "t_end_s = 3.0")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "")
        .replace("diameter_m = 5.0e-4", &format!("diameter_m = {d_m:e}"));
    let s = Scenario::from_toml_str(&text).unwrap();
    assert_eq!(s.cable.diameter_m, d_m);
    s
}

/// The metric of an independent engine run (not through the search's backend), or a failure.
fn engine_metric(s: &Scenario, container_m: f64, metric: DesignMetric) -> f64 {
    let mut t = s.clone();
    t.platform_c.container_m = container_m;
    let options = RunOptions {
        solver: None,
        record: false,
        progress: false,
        ..Default::default()
    };
    let run = cablesweep::run_scenario(&t, &options).expect("a valid scenario");
    assert_eq!(
        run.summary.status,
        Status::Ok,
        "{} m: {}",
        container_m,
        run.summary.reason
    );
    metric.value(&run.summary)
}

fn params(limit_n: f64, metric: DesignMetric) -> SearchParams {
    SearchParams {
        limit_n,
        metric,
        resolution_m: 0.01,
        // 8 coarse intervals (the CLI default is 16): fewer runs, one more bisection step;
        // the brute-force test below checks the coarser scan still finds the boundary.
        scan_intervals: 8,
        unlimited_container_m: 1000.0,
    }
}

#[test]
fn real_design_holds_at_the_answer_and_not_a_centimetre_below() {
    let backend = cablesweep::sweep::CpuBackend::default();
    let found: Vec<(f64, _)> = [3.0e-4, 5.0e-4, 9.0e-4]
        .par_iter()
        .map(|&d| {
            let s = paper_short(d);
            let tbar = s.platform_c.tension_limit_n;
            (
                d,
                search_min_container(&s, &params(tbar, DesignMetric::MaxTensionC), &backend),
            )
        })
        .collect();
    let checks: Vec<(f64, f64, f64, f64, f64)> = found
        .par_iter()
        .map(|(d, r)| {
            assert_eq!(r.status, "ok", "d = {d}: {}", r.reason);
            let s = paper_short(*d);
            let c = r.min_container_m.unwrap();
            let m = DesignMetric::MaxTensionC;
            (
                *d,
                c,
                r.unlimited_payout_c_m,
                engine_metric(&s, c, m),
                engine_metric(&s, c - 0.01, m),
            )
        })
        .collect();
    for (d, c, payout, at, below) in checks {
        eprintln!("d = {d}: {c} m (payout {payout} m): {at} N, 1 cm below {below} N");
        // The limit T̄ = 4 N with the engine's tolerance (LIMIT_RTOL, see its comment).
        let tol = 4.0 * (1.0 + LIMIT_RTOL);
        assert!(at <= tol, "d = {d}: {at} N at {c} m");
        assert!(below > tol, "d = {d}: {below} N at {c} − 1 cm");
        // The container may empty while the payout coasts to its end and still hold T̄: the
        // answer lies below the unlimited payout, never rounded up to it.
        assert!(c < payout, "d = {d}: {c} m ≥ payout {payout} m");
    }
    // d = 0.9 mm: whole links of 1 m now follow from the exact answer, not from the payout
    // rounded up (which asked one link more than needed).
    let (_, r09) = &found[2];
    let links = r09.min_container_links.unwrap();
    assert!(
        (links as f64) < r09.unlimited_payout_c_m.ceil(),
        "{links} links"
    );
    assert!(r09.peak_at_links_n.unwrap() <= 4.0 * (1.0 + LIMIT_RTOL));
}

#[test]
fn real_design_of_max_tension_n_matches_a_brute_force_scan() {
    let s = paper_short(5.0e-4);
    let metric = DesignMetric::MaxTension;
    let backend = cablesweep::sweep::CpuBackend::default();
    // Brute force: every 2 m from 0 to the first even metre above the payout (≈ 81 m).
    let step = 2.0;
    let grid: Vec<f64> = (0..=41).map(|i| i as f64 * step).collect();
    let peaks: Vec<f64> = grid
        .par_iter()
        .map(|&c| engine_metric(&s, c, metric))
        .collect();
    for limit in [10.0, 30.0] {
        let r = search_min_container(&s, &params(limit, metric), &backend);
        assert_eq!(r.status, "ok", "{}", r.reason);
        let tol = limit * (1.0 + LIMIT_RTOL);
        let holds: Vec<bool> = peaks.iter().map(|&p| p <= tol).collect();
        assert!(*holds.last().unwrap(), "the scan's top must hold");
        let last_bad = holds
            .iter()
            .rposition(|h| !h)
            .expect("some container violates");
        let c = r.min_container_m.unwrap();
        eprintln!(
            "limit {limit} N: {c} m in {} runs; brute force: last violating {} m",
            r.runs, grid[last_bad]
        );
        // The answer lies in the brute force's last violating interval.
        assert!(
            c > grid[last_bad] && c <= grid[last_bad] + step,
            "limit {limit}: {c} m vs brute force ({}, {}] m",
            grid[last_bad],
            grid[last_bad] + step
        );
        // Both see the same shape: a container below the violating range that holds.
        let bf_interval = !holds[..last_bad].iter().any(|&h| h);
        assert_eq!(
            r.feasible_interval,
            Some(bf_interval),
            "limit {limit}: {}",
            r.note
        );
        // Verified independently: holds at the answer, not a centimetre below.
        assert!(engine_metric(&s, c, metric) <= tol);
        assert!(engine_metric(&s, c - 0.01, metric) > tol);
    }
}

/// A backend whose metric is `peak(container)`, with a payout needed of `payout_m`.
struct CurveBackend<F: Fn(f64) -> f64 + Sync> {
    payout_m: f64,
    peak: F,
}

impl<F: Fn(f64) -> f64 + Sync> Backend for CurveBackend<F> {
    fn name(&self) -> String {
        "curve".into()
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| {
                let c = s.platform_c.container_m;
                let peak = (self.peak)(c);
                DeploymentResult {
                    summary: Summary {
                        status: Status::Ok,
                        payout_c_m: c.min(self.payout_m),
                        container_emptied: c < self.payout_m,
                        max_tension_c_n: peak,
                        max_tension_n: peak,
                        ..Summary::default()
                    },
                    links: Vec::new(),
                }
            })
            .collect()
    }
}

#[test]
fn whole_links_step_past_a_violating_window() {
    // Holds from 49.3 m on, except a notch at exactly 50 m (as the engine's T̄ = 3 N side-wind
    // case: 105.98 m holds, 106 m does not); the payout needed is 50.5 m.
    let backend = CurveBackend {
        payout_m: 50.5,
        peak: |c: f64| {
            if (c - 50.0).abs() < 0.005 || c < 49.3 {
                100.0
            } else {
                4.0
            }
        },
    };
    let s = Scenario::from_toml_str(BASE).unwrap();
    assert_eq!(s.platform_c.split_length_m, 1.0);
    let p = SearchParams {
        limit_n: 4.0,
        metric: DesignMetric::MaxTensionC,
        resolution_m: 0.01,
        scan_intervals: 16,
        unlimited_container_m: 1000.0,
    };
    let r = search_min_container(&s, &p, &backend);
    assert_eq!(r.status, "ok", "{}", r.reason);
    // 49.3 m is 4930 grid steps exactly (the grid point is 4930/100, not 4930 × 0.01).
    assert_eq!(r.min_container_m, Some(49.3));
    // 50 links (50 m) violate; 51 links hold the payout needed, so never empty.
    assert_eq!(r.min_container_links, Some(51));
    assert_eq!(r.peak_at_links_n, Some(4.0));
    assert!(r.note.contains("50 whole links"), "{}", r.note);
    // The scan never landed on the notch: the feasible set looks like an interval.
    assert_eq!(r.feasible_interval, Some(true));
}

/// `design --shard auto` takes its shard from the Slurm / Kubernetes variables as `sweep` does
/// (the old code parsed "auto" as K/N and refused it). Without those variables it is a usage
/// error naming `--shard` and the variables, before any run (nothing written).
#[test]
fn design_shard_auto_reads_the_scheduler_variables() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    let o = Command::new(env!("CARGO_BIN_EXE_cablesweep"))
        .args([
            "design",
            "scenarios/container-vs-tension.sweep.toml",
            "--shard",
            "auto",
            "--out",
        ])
        .arg(&out)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.contains("--shard") && err.contains("SLURM_ARRAY_TASK_ID"),
        "{err}"
    );
    assert!(!out.exists());
}
