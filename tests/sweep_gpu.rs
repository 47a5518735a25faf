//! The GPU sweep backend against the CPU one: a small sweep (0.15 s of the paper example,
//! wind and T̄ varied) through `cablesweep sweep --backend gpu --precision f64` and
//! `--backend cpu` gives the same rows, and the manifest records the backend; results do not
//! depend on the batch a deployment came in.
//!
//! Skips without an adapter (`CABLESWEEP_REQUIRE_GPU=1` makes that a failure).

mod sweep_common;

use cablesweep::backend::gpu::{gpu_or_skip, Precision};
use cablesweep::sweep::plan::columns::{ColKind, METRIC_COLUMNS, WEIBULL_RISK_COLUMN};
use cablesweep::sweep::{Backend, GpuBackend};
use std::collections::HashMap;
use std::path::Path;
use sweep_common::*;

/// lavapipe runs a dispatch on all cores: the tests of this file take the adapter in turn.
static ADAPTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ADAPTER.lock().unwrap_or_else(|e| e.into_inner())
}

fn short_base() -> String {
    BASE.replace("t_end_s = 4.0", "t_end_s = 0.15")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "")
}

fn sweep_file(samples: u64) -> String {
    format!(
        "samples = {samples}\nseed = 11\n[base]\ninline = '''\n{}\n'''\n[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 30.0\n[[parameter]]\npath = \"platform_c.tension_limit_n\"\ndistribution = \"uniform\"\nmin = 4.0\nmax = 40.0\n[reliability]\nweibull = {{ scale_n = 10.0, modulus = 5.0, reference_length_m = 1.0 }}\n",
        short_base()
    )
}

/// Columns that legitimately differ between the engines: the step bookkeeping (the last-bit
/// differences move accepted steps, so the counts differ by a few). `wall_s` is not a column
/// (results.csv holds no wall-clock field).
const DIFFERING: &[&str] = &[
    "steps",
    "rejected_steps",
    "rhs_evals",
    "three_pass_solves",
    "stable_solves",
    "negative_release_speed_steps",
    // the probes of located extremes: the kernel does not share one candidate's points with
    // the next (shaders/simulate.wgsl, "the quantities of the located extremes"), so it may
    // probe where the CPU did not; the located values are compared
    "extreme_probe_evals",
];

type Rows = Vec<HashMap<String, String>>;

fn read_rows(path: &Path) -> Rows {
    let mut r = csv::Reader::from_path(path).unwrap();
    let names: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            names
                .iter()
                .cloned()
                .zip(rec.iter().map(String::from))
                .collect()
        })
        .collect()
}

fn cablesweep(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_cablesweep"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn gpu_sweep_matches_the_cpu_sweep() {
    let _turn = serial();
    if gpu_or_skip().is_none() {
        return;
    }
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("short.sweep.toml");
    std::fs::write(&sweep, sweep_file(6)).unwrap();
    let s = sweep.to_str().unwrap();
    let dir = |n: &str| tmp.path().join(n).to_str().unwrap().to_string();
    let t0 = std::time::Instant::now();
    let g = cablesweep(&[
        "sweep",
        s,
        "--out",
        &dir("gpu"),
        "--quiet",
        "--backend",
        "gpu",
        "--precision",
        "f64",
    ]);
    eprintln!(
        "6 deployments on the GPU: {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    assert!(g.status.success(), "{}", String::from_utf8_lossy(&g.stderr));
    let c = cablesweep(&[
        "sweep",
        s,
        "--out",
        &dir("cpu"),
        "--quiet",
        "--backend",
        "cpu",
    ]);
    assert!(c.status.success(), "{}", String::from_utf8_lossy(&c.stderr));

    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(tmp.path().join("gpu/manifest.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(manifest["backend"], "gpu");
    assert_eq!(manifest["precision"], "f64");
    assert_eq!(manifest["threads"], 1, "the GPU backend runs on one worker");
    assert_eq!(manifest["ok"], 6, "{manifest}");

    let gpu = read_rows(&tmp.path().join("gpu/results.csv"));
    let cpu = read_rows(&tmp.path().join("cpu/results.csv"));
    assert_eq!(gpu.len(), 6);
    assert_eq!(cpu.len(), 6);
    assert!(cpu.iter().all(|r| !r[WEIBULL_RISK_COLUMN].is_empty()));
    // The kernel and the CPU run the same algorithm in f64 and differ in the last bits, which
    // moves accepted steps: real metrics agree to 100 × rtol relative (rtol = 1e-6, the
    // scenario's simulation.rtol). Values near zero (payout before it starts, the arrest of a
    // deployment without one, the rounding-level drifts and residuals) are compared against
    // the floor 100 × atol (atol = 1e-8) instead, as tests/gpu_simulate.rs does.
    let (rtol, floor) = (100.0 * 1e-6, 100.0 * 1e-8);
    let kind: HashMap<&str, ColKind> = METRIC_COLUMNS.iter().copied().collect();
    for (c, g) in cpu.iter().zip(&gpu) {
        let sample = &c["sample"];
        for (name, cv) in c {
            let gv = &g[name];
            if DIFFERING.contains(&name.as_str()) {
                continue;
            }
            if name == WEIBULL_RISK_COLUMN {
                // Σ (L/L_ref)(T/σ₀)^m: relative errors of the peak tensions times m (= 5)
                let (a, b): (f64, f64) = (cv.parse().unwrap(), gv.parse().unwrap());
                let err = (a - b).abs() / a.abs().max(b.abs()).max(floor / rtol);
                assert!(err <= 5.0 * rtol, "sample {sample} risk: cpu {a} gpu {b}");
                continue;
            }
            match kind.get(name.as_str()) {
                Some(ColKind::F64) if !cv.is_empty() && !gv.is_empty() => {
                    let (a, b): (f64, f64) = (cv.parse().unwrap(), gv.parse().unwrap());
                    if a.is_nan() || b.is_nan() {
                        assert!(
                            a.is_nan() && b.is_nan(),
                            "sample {sample} {name}: {a} vs {b}"
                        );
                        continue;
                    }
                    let err = (a - b).abs() / a.abs().max(b.abs()).max(floor / rtol);
                    assert!(
                        err <= rtol,
                        "sample {sample} {name}: cpu {a} gpu {b} (rel {err:e})"
                    );
                }
                // sample, seed, parameters, status, reason, the integer counts (links, events),
                // and optional times present on one side only
                _ => assert_eq!(cv, gv, "sample {sample} column {name}"),
            }
        }
    }
}

/// A deployment's result does not depend on its batch: alone, or with others (and with a
/// deployment of other `[simulation]` settings, which goes to another kernel call).
#[test]
fn results_do_not_depend_on_the_batch() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    let base: cablesweep::Scenario = toml::from_str(&short_base()).unwrap();
    let mut a = base.clone();
    a.simulation.t_end_s = 0.1;
    let mut b = a.clone();
    b.platform_c.tension_limit_n = 20.0;
    let mut other = a.clone();
    other.simulation.t_end_s = 0.05;
    let gpu = GpuBackend::new(ctx, Precision::F64, None);
    assert_eq!(gpu.name(), "gpu");
    assert_eq!(gpu.precision(), "f64");
    assert_eq!(gpu.max_workers(), 1);
    assert!(gpu.batch_size() >= 256);
    let valid = |s: &cablesweep::Scenario| s.clone().validated().unwrap();
    let together = gpu.run_batch(&[valid(&a), valid(&other), valid(&b)]);
    let alone = gpu.run_batch(&[valid(&b)]);
    assert_eq!(together.len(), 3);
    let strip = |r: &cablesweep::sweep::DeploymentResult| {
        let mut s = r.summary.clone();
        s.wall_s = 0.0;
        // NaN (a clearance not applicable) compares unequal to itself
        s.min_clearance_c_m = s.min_clearance_c_m.to_bits() as f64;
        s.min_clearance_p_m = s.min_clearance_p_m.to_bits() as f64;
        // and so do the located extremes the kernel does not track yet (issue 17 item 3)
        s.t_max_tension_s = s.t_max_tension_s.to_bits() as f64;
        s.max_tension_arc_m = s.max_tension_arc_m.to_bits() as f64;
        s.min_tension_n = s.min_tension_n.to_bits() as f64;
        s.t_min_tension_s = s.t_min_tension_s.to_bits() as f64;
        (s, r.links.clone())
    };
    assert_eq!(strip(&together[2]), strip(&alone[0]));
    assert_eq!(
        together[0].summary.status, "ok",
        "{}",
        together[0].summary.reason
    );
    assert!((together[1].summary.t_end_s - 0.05).abs() < 1e-9);
}

/// The peaks kept apart through the sweep backends (issue 11): a straight cable hanging from a
/// fixed Ĉ, paid out along its axis until its 5 m container empties at ≈ 1.0 s (as in
/// tests/elastic_arrest.rs), rigid and with EA = 900 N and 14 kN, in one GPU batch: the
/// summary fields behind `container_emptied`, `max_tension_before_empty_n` and
/// `max_tension_after_empty_n` agree with the CPU backend's to 100 × rtol (as above).
#[test]
fn the_peaks_kept_apart_agree_on_emptying_deployments() {
    use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    let hanging = |ea: Option<f64>| {
        let mut sc = cablesweep::Scenario::paper_example();
        sc.cable.axial_stiffness_n = ea;
        sc.environment.air_density_kg_m3 = 0.0;
        sc.environment.wind.vector_mps = Some([0.0; 3]);
        sc.platform_c.path = PointPath::Fixed { point_m: [0.0; 3] };
        sc.platform_c.container_m = 5.0;
        sc.platform_c.split_length_m = 100.0;
        sc.platform_c.tension_limit_n = 1e-3;
        sc.tip = TipCondition::Free;
        let pts: Vec<[f64; 3]> = (0..=10).map(|k| [0.0, -(k as f64), 0.0]).collect();
        sc.initial_cable = InitialCable::Polyline {
            velocities_mps: Some(vec![[0.0; 3]; pts.len()]),
            points_m: pts,
        };
        sc.simulation.t_end_s = 1.1;
        sc.simulation.output_interval_s = 1e-3;
        sc.simulation.snapshot_times_s.clear();
        sc
    };
    let scenarios =
        [hanging(None), hanging(Some(900.0)), hanging(Some(14e3))].map(|s| s.validated().unwrap());
    let gpu = GpuBackend::new(ctx, Precision::F64, None).run_batch(&scenarios);
    // the CPU with its extremes located, as the kernel's
    let options = cablesweep::RunOptions::default();
    let cpu: Vec<cablesweep::Run> = scenarios
        .iter()
        .map(|s| cablesweep::simulate(&cablesweep::Model::from_valid(s).unwrap(), &options))
        .collect();
    let (rtol, floor) = (100.0 * 1e-6, 100.0 * 1e-8);
    let close = |a: f64, b: f64| (a - b).abs() / a.abs().max(b.abs()).max(floor / rtol) <= rtol;
    for (i, (c, g)) in cpu.iter().zip(&gpu).enumerate() {
        let (c, g) = (&c.summary, &g.summary);
        assert_eq!(c.status, "ok", "{i}: {}", c.reason);
        assert_eq!(g.status, "ok", "{i}: {}", g.reason);
        assert!(c.container_emptied && g.container_emptied, "{i}");
        assert!(
            close(c.max_tension_before_empty_n, g.max_tension_before_empty_n),
            "{i}: before {} vs {}",
            c.max_tension_before_empty_n,
            g.max_tension_before_empty_n
        );
        let (a, b) = (
            c.max_tension_after_empty_n.unwrap(),
            g.max_tension_after_empty_n.unwrap(),
        );
        assert!(close(a, b), "{i}: after {a} vs {b}");
        // after the emptying the cable hangs from Ĉ (rigid: its weight, 0.04 N) or is struck
        // (the elastic line, on both backends: the wave's peak): far above the paying-out
        // tension T̄ = 1 mN before it
        assert!(a > 10.0 * c.max_tension_before_empty_n, "{i}: {a}");
        eprintln!(
            "{i}: before {} / {} N, after {a} / {b} N",
            c.max_tension_before_empty_n, g.max_tension_before_empty_n
        );
    }
}
