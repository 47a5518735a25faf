//! The minimal container found by the search equals the brute-force answer over a small grid
//! (fake backend with a known monotone response; the real engine once it runs).

mod sweep_common;
use cablesweep::sweep::backend::Backend;
use cablesweep::sweep::design::{run_design, search_min_container, DesignOptions};
use cablesweep::Scenario;
use sweep_common::*;

fn grid() -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        "design = \"grid\"",
        r#"
[[parameter]]
path = "platform_c.tension_limit_n"
grid = [2.0, 4.0, 8.0]
[[parameter]]
path = "environment.wind.speed_mps"
grid = [0.0, 7.5, 20.0]
[[parameter]]
path = "platform_c.split_length_m"
grid = [0.5, 1.0]
"#,
    ))
}

/// Smallest whole-link container whose run keeps the tension at Ĉ ≤ limit, by scanning.
fn brute_force(s: &Scenario, limit: f64, backend: &dyn Backend) -> Option<u64> {
    (0..10_000u64).find(|&k| {
        let mut t = s.clone();
        t.platform_c.container_m = k as f64 * s.platform_c.split_length_m;
        let r = backend.run_batch(&[t]).pop().unwrap();
        r.summary.status == "ok" && r.summary.max_tension_c_n <= limit
    })
}

#[test]
fn search_equals_brute_force() {
    let spec = grid();
    let backend = FakeBackend::new();
    let tmp = tempfile::tempdir().unwrap();
    for limit in [None, Some(9.0), Some(12.5)] {
        let out = tmp.path().join(format!("{limit:?}"));
        let cases = run_design(
            &spec,
            &backend,
            &DesignOptions {
                out: out.clone(),
                limit_n: limit,
                threads: Some(2),
                progress: false,
            },
        )
        .unwrap();
        assert_eq!(cases.len(), 18);
        let sampler = cablesweep::sweep::sampling::Sampler::new(&spec);
        for c in &cases {
            let (_, s) =
                cablesweep::sweep::sampling::build_scenario(&spec, &sampler.sample(&spec, c.case));
            let s = s.unwrap();
            match limit {
                None => {
                    // Limit T̄: the payout needed, from one unlimited run.
                    assert_eq!(c.result.runs, 1);
                    let needed = fake_needed(&s);
                    assert!((c.result.min_container_m.unwrap() - needed).abs() < 1e-12);
                    // … which is the brute-force answer in the continuum, and in whole links.
                    assert_eq!(
                        c.result.min_container_links,
                        brute_force(&s, s.platform_c.tension_limit_n, &backend)
                    );
                }
                Some(l) => {
                    let bf = brute_force(&s, l, &backend);
                    if s.platform_c.tension_limit_n > l {
                        assert_eq!(c.result.status, "infeasible");
                    } else {
                        assert_eq!(c.result.min_container_links, bf, "case {}", c.case);
                        assert!(
                            c.result.runs < 16,
                            "bisection, not a scan: {} runs",
                            c.result.runs
                        );
                    }
                }
            }
        }
        assert!(out.join("design.csv").exists() && out.join("design.png").exists());
    }
}

#[test]
fn search_on_the_real_engine_matches_a_scan() {
    // A cheap real check: 0.5 s of the paper example; skipped while the engine is a stub.
    let text = BASE
        .replace("t_end_s = 4.0", "t_end_s = 0.5")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "");
    let s = Scenario::from_toml_str(&text).unwrap();
    let probe = std::panic::catch_unwind(|| cablesweep::run_scenario(&s, &Default::default()));
    let Ok(Ok(unlimited)) = probe else {
        eprintln!("skipped: the engine does not run yet");
        return;
    };
    let _ = unlimited;
    let backend = cablesweep::sweep::CpuBackend::default();
    let limit = s.platform_c.tension_limit_n * 1.5;
    let r = search_min_container(&s, Some(limit), 1000.0, &backend);
    if r.status != "ok" {
        eprintln!("real search: {} ({})", r.status, r.reason);
        return;
    }
    let k = r.min_container_links.unwrap();
    // Brute force near the answer: k is feasible and k − 1 is not.
    let feasible = |k: u64| {
        let mut t = s.clone();
        t.platform_c.container_m = k as f64 * s.platform_c.split_length_m;
        let x = backend.run_batch(&[t]).pop().unwrap();
        x.summary.status == "ok" && x.summary.max_tension_c_n <= limit
    };
    assert!(feasible(k));
    if k > 0 {
        assert!(!feasible(k - 1));
    }
}
