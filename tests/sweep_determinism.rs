//! Determinism: the same sweep with 1 and 2 threads, other batch sizes, and as shards
//! 0/3, 1/3, 2/3 merged, gives byte-identical results.csv — for every design.

mod sweep_common;
use cablesweep::scenario::ValidScenario;
use cablesweep::sweep::run::merge::merge;
use cablesweep::sweep::{run_sweep, Shard, SweepOptions};
use std::time::Duration;
use sweep_common::*;

fn designs() -> Vec<(String, String)> {
    let grid = r#"
[[parameter]]
path = "platform_c.tension_limit_n"
grid = { start = 2.0, stop = 40.0, num = 5 }

[[parameter]]
path = "environment.wind.speed_mps"
grid = [0.0, 10.0, 28.28, 50.0]

[[parameter]]
path = "environment.wind.azimuth_deg"
distribution = "normal"
mean = 45.0
std = 10.0
"#;
    vec![
        (
            "monte-carlo".into(),
            sweep_text(
                "design = \"monte-carlo\"\nsamples = 47\nseed = 11",
                random_params(),
            ),
        ),
        (
            "latin-hypercube".into(),
            sweep_text(
                "design = \"latin-hypercube\"\nsamples = 31\nseed = 12",
                random_params(),
            ),
        ),
        (
            "sobol".into(),
            sweep_text(
                "design = \"sobol\"\nsamples = 33\nseed = 13",
                random_params(),
            ),
        ),
        (
            "grid".into(),
            sweep_text("design = \"grid\"\nreplicates = 2\nseed = 14", grid),
        ),
    ]
}

#[test]
fn threads_batches_and_shards_give_identical_results() {
    let tmp = tempfile::tempdir().unwrap();
    for (name, text) in designs() {
        let spec = spec(&text);
        let base = tmp.path().join(&name);
        let run = |dir: &str, threads: usize, batch: usize, shard: Shard| {
            let mut o = SweepOptions::new(base.join(dir));
            o.threads = Some(threads);
            o.shard = shard;
            let backend = FakeBackend {
                delay: Duration::ZERO,
                batch,
            };
            let out = run_sweep(&spec, &backend, &o).unwrap();
            assert!(out.complete);
            out
        };
        let one = run("t1", 1, 1, Shard::WHOLE);
        assert_eq!(one.manifest.rows_done, spec.samples);
        run("t2", 2, 1, Shard::WHOLE);
        run("t2b5", 2, 5, Shard::WHOLE);
        let mut shards = Vec::new();
        for k in 0..3 {
            run(&format!("s{k}"), 2, 1 + k as usize, Shard { k, n: 3 });
            shards.push(base.join(format!("s{k}")));
        }
        // Merge in a shuffled order.
        shards.swap(0, 2);
        merge(&shards, &base.join("merged")).unwrap();

        let reference = read(&base.join("t1/results.csv"));
        let lines = String::from_utf8(reference.clone())
            .unwrap()
            .lines()
            .count() as u64;
        assert_eq!(
            lines,
            spec.samples + 1,
            "{name}: one row per deployment plus the header"
        );
        for dir in ["t2", "t2b5", "merged"] {
            assert!(
                read(&base.join(dir).join("results.csv")) == reference,
                "{name}: {dir}/results.csv differs from t1"
            );
        }
        // Parquet holds the same rows.
        let parquet = std::fs::File::open(base.join("merged/results.parquet")).unwrap();
        let reader = parquet::file::serialized_reader::SerializedFileReader::new(parquet).unwrap();
        use parquet::file::reader::FileReader;
        assert_eq!(
            reader.metadata().file_metadata().num_rows() as u64,
            spec.samples,
            "{name}"
        );
    }
}

#[test]
fn rows_are_in_sample_order_with_the_expected_columns() {
    let tmp = tempfile::tempdir().unwrap();
    let text = sweep_text("samples = 20\nseed = 5", random_params());
    let spec = spec(&text);
    let mut o = SweepOptions::new(tmp.path().join("a"));
    o.threads = Some(2);
    run_sweep(&spec, &FakeBackend::new(), &o).unwrap();
    let mut r = csv::Reader::from_path(tmp.path().join("a/results.csv")).unwrap();
    let headers: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    for col in [
        "sample",
        "seed",
        "environment.wind.speed_mps",
        "platform_p.track.y_terms.0.amplitude_m",
        "status",
        "reason",
        "max_tension_c_n",
        "container_empty_s",
        "payout_c_m",
        "links_c",
        "links_p",
        "max_tension_n",
        "arrest_impulse_n_s",
        "min_clearance_p_m",
    ] {
        assert!(headers.iter().any(|h| h == col), "missing column {col}");
    }
    assert!(
        !headers.iter().any(|h| h.contains("wall")),
        "no wall-clock columns"
    );
    let i_amp = headers
        .iter()
        .position(|h| h == "platform_p.track.y_terms.0.amplitude_m")
        .unwrap();
    let i_split = headers
        .iter()
        .position(|h| h == "platform_c.split_length_m")
        .unwrap();
    for (i, rec) in r.records().enumerate() {
        let rec = rec.unwrap();
        assert_eq!(rec[0].parse::<u64>().unwrap(), i as u64);
        // `add` perturbation of the base amplitude 35 m with std 2.
        let amp: f64 = rec[i_amp].parse().unwrap();
        assert!((amp - 35.0).abs() < 10.0, "amplitude {amp}");
        assert!(["0.5", "1.0", "2.0"].contains(&&rec[i_split]));
    }
    let m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/manifest.json")).unwrap())
            .unwrap();
    for key in [
        "backend",
        "precision",
        "solver",
        "cablesweep_version",
        "sweep_hash",
        "wall_s",
    ] {
        assert!(m.get(key).is_some(), "manifest lacks {key}");
    }
}

#[test]
fn failed_deployments_are_rows_and_the_sweep_goes_on() {
    let tmp = tempfile::tempdir().unwrap();
    // Wind above 45 m/s fails in the fake; T̄ ≤ 0 is an invalid scenario.
    let text = sweep_text(
        "design = \"grid\"",
        r#"
[[parameter]]
path = "environment.wind.speed_mps"
grid = [10.0, 50.0]
[[parameter]]
path = "platform_c.tension_limit_n"
grid = [-1.0, 4.0]
"#,
    );
    let spec = spec(&text);
    let out = run_sweep(
        &spec,
        &FakeBackend::new(),
        &SweepOptions::new(tmp.path().join("f")),
    )
    .unwrap();
    assert_eq!(
        (out.manifest.ok, out.manifest.failed, out.manifest.invalid),
        (1, 1, 2)
    );
    let text = std::fs::read_to_string(tmp.path().join("f/results.csv")).unwrap();
    assert!(text.contains("invalid"), "{text}");
    assert!(
        text.contains("tension_limit_n"),
        "the invalid row names the field: {text}"
    );
    let report = cablesweep::sweep::report::report(&tmp.path().join("f"), &[]).unwrap();
    let md = std::fs::read_to_string(report).unwrap();
    assert!(
        md.contains("| failed | 1 |") && md.contains("| invalid | 2 |"),
        "{md}"
    );
}

#[test]
fn an_existing_result_needs_resume_and_a_matching_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let a = spec(&sweep_text("samples = 5\nseed = 1", random_params()));
    let b = spec(&sweep_text("samples = 5\nseed = 2", random_params()));
    let dir = tmp.path().join("x");
    run_sweep(&a, &FakeBackend::new(), &SweepOptions::new(&dir)).unwrap();
    let e = run_sweep(&a, &FakeBackend::new(), &SweepOptions::new(&dir)).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    let mut o = SweepOptions::new(&dir);
    o.resume = true;
    let again = run_sweep(&a, &FakeBackend::new(), &o).unwrap();
    assert_eq!(again.new_rows, 0);
    assert!(
        run_sweep(&b, &FakeBackend::new(), &o).is_err(),
        "a different sweep must not resume here"
    );
}

/// Sample 0 is slow: the other worker runs at most a bounded window ahead (then waits), and
/// the rows still come out in order and identical.
#[test]
fn a_slow_sample_holds_back_a_bounded_window() {
    struct SlowFirst(std::sync::atomic::AtomicU64, std::sync::atomic::AtomicU64);
    impl cablesweep::sweep::Backend for SlowFirst {
        fn name(&self) -> String {
            "fake".into()
        }
        fn run_batch(&self, s: &[ValidScenario]) -> Vec<cablesweep::sweep::DeploymentResult> {
            let r: Vec<_> = s.iter().map(|s| fake_run(s)).collect();
            // The base T̄ of sample 0 is the only one of exactly 4.0 (see the grid below).
            if s[0].platform_c.tension_limit_n == 4.0 {
                std::thread::sleep(Duration::from_millis(400));
                let ahead = self.0.load(std::sync::atomic::Ordering::Relaxed);
                self.1.store(ahead, std::sync::atomic::Ordering::Relaxed);
            } else {
                self.0.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
            }
            r
        }
    }
    let text = sweep_text(
        "design = \"grid\"",
        "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = { start = 4.0, stop = 400.0, num = 2000 }\n",
    );
    let spec = spec(&text);
    let tmp = tempfile::tempdir().unwrap();
    let mut o = SweepOptions::new(tmp.path().join("slow"));
    o.threads = Some(2);
    let backend = SlowFirst(Default::default(), Default::default());
    let out = run_sweep(&spec, &backend, &o).unwrap();
    assert!(out.complete);
    // While sample 0 ran, the other worker got ahead, but by no more than the window (256).
    let ahead = backend.1.load(std::sync::atomic::Ordering::Relaxed);
    assert!((1..=256).contains(&ahead), "ran {ahead} samples ahead");
    let mut o = SweepOptions::new(tmp.path().join("fast"));
    o.threads = Some(1);
    run_sweep(&spec, &FakeBackend::new(), &o).unwrap();
    assert!(
        read(&tmp.path().join("slow/results.csv")) == read(&tmp.path().join("fast/results.csv"))
    );
}
