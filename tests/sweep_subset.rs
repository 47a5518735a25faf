//! Subset simulation through the sweep machinery (issue 12, items 3–5): a linear limit state
//! in standard-normal space, where P_f = Φ(−β) is known, on a test backend that evaluates the
//! closed form of the sampled parameters instead of the engine.

mod sweep_common;

use cablesweep::output::{Status, Summary};
use cablesweep::scenario::ValidScenario;
use cablesweep::sweep::estimate::subset::phi;
use cablesweep::sweep::{run_sweep, Backend, DeploymentResult, SweepOptions, SweepSpec};
use cablesweep::Scenario;
use std::path::Path;
use std::process::Command;

/// g = (Δy + Δz + w_y)/√3 of three standard-normal inputs: N(0, 1), so P(g > β) = Φ(−β).
struct Linear {
    batch: usize,
}

fn linear_g(s: &Scenario) -> f64 {
    let (dy, dz) = match &s.platform_p.track {
        cablesweep::scenario::Track::Sines {
            y_terms, z_terms, ..
        } => (y_terms[0].amplitude_m - 35.0, z_terms[0].amplitude_m - 7.0),
        _ => unreachable!("the paper's sines track"),
    };
    let wy = s.environment.wind.velocity()[1];
    (dy + dz + wy) / 3f64.sqrt()
}

impl Backend for Linear {
    fn name(&self) -> String {
        "linear".into()
    }
    fn batch_size(&self) -> usize {
        self.batch
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| DeploymentResult {
                summary: Summary {
                    status: Status::Ok,
                    max_tension_n: linear_g(s),
                    ..Summary::default()
                },
                links: Vec::new(),
            })
            .collect()
    }
}

/// Three standard-normal inputs, a choice (a latent dimension the limit state ignores) and a
/// fixed parameter (not a dimension).
const PARAMS: &str = r#"
[[parameter]]
path = "platform_p.track.y_terms.0.amplitude_m"
distribution = "normal"
mean = 0.0
std = 1.0
mode = "add"

[[parameter]]
path = "platform_p.track.z_terms.0.amplitude_m"
distribution = "normal"
mean = 0.0
std = 1.0
mode = "add"

[[parameter]]
path = "environment.wind.vector_mps.1"
distribution = "normal"
mean = 0.0
std = 1.0

[[parameter]]
path = "platform_c.split_length_m"
distribution = "choice"
values = [0.5, 1.0, 2.0]

[[parameter]]
path = "cable.drag_normal"
distribution = "fixed"
value = 1.1
"#;

fn subset_text(beta: f64, n: u64, seed: u64) -> String {
    sweep_common::sweep_text(
        &format!(
            "design = \"subset\"\nseed = {seed}\n[subset]\nmetric = \"max_tension_n\"\nthreshold = {beta:?}\nlevel_probability = 0.1\nsamples_per_level = {n}"
        ),
        PARAMS,
    )
}

fn spec(text: &str) -> SweepSpec {
    SweepSpec::from_toml_str(text, Path::new(".")).unwrap()
}

fn run(spec: &SweepSpec, dir: &Path, threads: usize, batch: usize) {
    let mut o = SweepOptions::new(dir);
    o.threads = Some(threads);
    o.parquet = false;
    run_sweep(spec, &Linear { batch }, &o).unwrap();
}

#[test]
fn linear_limit_state_gives_phi_of_minus_beta_with_few_runs() {
    // (β, the largest ratio of subset runs to plain Monte Carlo runs for the same CoV that
    // Au & Beck's cost model allows at p = 0.1, n = 1000: N_T ≈ n(1 + 0.9(m − 1)) over
    // m ≈ log10(1/P_f) + 1 levels against δ² ≈ Σ 9(1 + γ)/n, γ ≈ 1–3, versus
    // N_MC = (1 − P)/(P δ²). It gives ≈ 0.2 at β = 3, ≈ 0.015 at β = 4 and ≈ 0.001 at
    // β = 4.75, so the issue's < 1 % holds from P_f ≈ 1e−5 down, not at 1e−3 (the bounds
    // below are twice the model's figure, or 1 %).
    for (beta, max_ratio) in [(3.0, 0.4), (4.0, 0.03), (4.75, 0.01)] {
        let tmp = tempfile::tempdir().unwrap();
        let spec = spec(&subset_text(beta, 1000, 7));
        run(&spec, tmp.path(), 2, 16);
        cablesweep::sweep::report::report(tmp.path(), &[]).unwrap();
        let rep: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(tmp.path().join("report.json")).unwrap())
                .unwrap();
        let p = rep["estimate"]["p_f"].as_f64().unwrap();
        let cov = rep["estimate"]["cov"].as_f64().unwrap();
        let runs = rep["estimate"]["runs"].as_u64().unwrap() as f64;
        let truth = phi(-beta);
        // Within 3 estimated CoVs: the estimator's own error bar (its O(1/n) bias is far
        // below it at n = 1000).
        assert!(
            (p - truth).abs() < 3.0 * cov * p,
            "β {beta}: P_f {p:.4e} vs Φ(−β) = {truth:.4e}, CoV {cov:.3}"
        );
        let mc_runs = (1.0 - truth) / (truth * cov * cov);
        let ratio = runs / mc_runs;
        assert!(
            ratio < max_ratio,
            "β {beta}: {runs} runs vs {mc_runs:.0} for Monte Carlo: ratio {ratio:.4}"
        );
        let md = std::fs::read_to_string(tmp.path().join("report.md")).unwrap();
        assert!(md.contains("| level |") && md.contains("CoV"), "{md}");
        eprintln!("β {beta}: P_f {p:.4e} (Φ(−β) {truth:.4e}), CoV {cov:.3}, {runs} runs, ratio {ratio:.5}");
    }
}

#[test]
fn threads_batches_and_resume_give_identical_results() {
    let spec = spec(&subset_text(3.0, 200, 3));
    let a = tempfile::tempdir().unwrap();
    let b = tempfile::tempdir().unwrap();
    run(&spec, a.path(), 1, 1);
    run(&spec, b.path(), 4, 7);
    let bytes = |d: &Path| std::fs::read(d.join("results.csv")).unwrap();
    let full = bytes(a.path());
    assert_eq!(
        full,
        bytes(b.path()),
        "thread count / batch size changed results.csv"
    );
    let lines = full.iter().filter(|&&c| c == b'\n').count();
    assert!(lines > 200 + 180, "more than one level: {lines} lines");

    // A killed run: the file cut inside a round (and inside a line), the manifest incomplete.
    // Level 0 (the first 200 rows) is one round: a cut inside it keeps nothing, a cut in a
    // later level keeps the whole rounds before it.
    let level0_end = full
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .nth(200)
        .unwrap()
        .0;
    for cut in [full.len() / 3, full.len() * 2 / 3 + 5, full.len() * 9 / 10] {
        let c = tempfile::tempdir().unwrap();
        run(&spec, c.path(), 2, 3);
        std::fs::write(c.path().join("results.csv"), &full[..cut]).unwrap();
        let mut o = SweepOptions::new(c.path());
        o.resume = true;
        o.parquet = false;
        let out = run_sweep(&spec, &Linear { batch: 5 }, &o).unwrap();
        assert_eq!(
            out.resumed_rows > 0,
            cut > level0_end,
            "cut {cut}: {} kept",
            out.resumed_rows
        );
        assert_eq!(
            bytes(c.path()),
            full,
            "cut {cut}: resume changed results.csv"
        );
    }
    // A resume of a complete run recomputes nothing.
    let mut o = SweepOptions::new(a.path());
    o.resume = true;
    o.parquet = false;
    let out = run_sweep(&spec, &Linear { batch: 1 }, &o).unwrap();
    assert_eq!(out.new_rows, 0);
    assert_eq!(bytes(a.path()), full);
}

#[test]
fn rows_record_level_chain_and_parent() {
    let spec = spec(&subset_text(3.0, 100, 9));
    let tmp = tempfile::tempdir().unwrap();
    run(&spec, tmp.path(), 2, 4);
    let mut r = csv::Reader::from_path(tmp.path().join("results.csv")).unwrap();
    let head = r.headers().unwrap().clone();
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (level, parent, state, g) = (
        col("level"),
        col("parent"),
        col("state"),
        col("max_tension_n"),
    );
    let rows: Vec<csv::StringRecord> = r.records().map(Result::unwrap).collect();
    let gv = |i: usize| rows[i][g].parse::<f64>().unwrap();
    for (i, row) in rows.iter().enumerate() {
        let lv: u32 = row[level].parse().unwrap();
        if lv == 0 {
            assert!(row[parent].is_empty() && row[state] == i.to_string());
            continue;
        }
        let from: usize = row[parent].parse().unwrap();
        assert!(from < i, "row {i}: parent {from} after it");
        let st: usize = row[state].parse().unwrap();
        // The chain moves to the candidate or stays; it stays only when the candidate fell
        // below the level's threshold b, which the state it came from is at or above.
        assert!(st == i || st == from, "row {i}: state {st}, parent {from}");
        if st == from {
            assert!(gv(i) < gv(from), "row {i} rejected above its parent");
        }
    }
    // The same stream seed for every step of a (level, chain).
    let (chain, seed) = (col("chain"), col("seed"));
    let mut seeds = std::collections::BTreeMap::new();
    for row in &rows {
        let key = (row[level].to_string(), row[chain].to_string());
        let s = seeds.entry(key).or_insert_with(|| row[seed].to_string());
        assert_eq!(*s, row[seed].to_string());
    }
}

#[test]
fn cutting_is_refused() {
    // (`--shard` runs: tests/sweep_subset_shard.rs.)
    let spec = spec(&subset_text(3.0, 100, 1));
    assert_eq!(spec.with_samples(10).unwrap_err().field(), Some("samples"));
}

#[test]
fn bad_subset_input_exits_2_naming_the_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let good = subset_text(3.0, 100, 1);
    let no_random = sweep_common::sweep_text(
        "design = \"subset\"\n[subset]\nmetric = \"max_tension_n\"\nthreshold = 1.0\nsamples_per_level = 100",
        "[[parameter]]\npath = \"cable.drag_normal\"\ndistribution = \"fixed\"\nvalue = 1.1\n",
    );
    let cases: Vec<(String, &str)> = vec![
        (
            good.replace("level_probability = 0.1", "level_probability = 0.6"),
            "subset.level_probability",
        ),
        (
            good.replace("level_probability = 0.1", "level_probability = 0.0"),
            "subset.level_probability",
        ),
        (
            good.replace("samples_per_level = 100", "samples_per_level = 105"),
            "subset.samples_per_level",
        ),
        (
            good.replace("samples_per_level = 100", "samples_per_level = 5"),
            "subset.samples_per_level",
        ),
        (
            good.replace("threshold = 3.0", "threshold = nan"),
            "subset.threshold",
        ),
        (
            good.replace("metric = \"max_tension_n\"", "metric = \"max_tenson_n\""),
            "subset.metric",
        ),
        (
            good.replace("metric = \"max_tension_n\"", "metric = \"level\""),
            "subset.metric",
        ),
        (
            good.replace(
                "samples_per_level = 100",
                "samples_per_level = 100\nwobble = 1",
            ),
            "subset.wobble",
        ),
        (
            good.replace("design = \"subset\"", "design = \"subset\"\nsamples = 10"),
            "samples",
        ),
        (
            good.replace(
                "design = \"subset\"",
                "design = \"monte-carlo\"\nsamples = 10",
            ),
            "subset",
        ),
        (no_random, "parameter"),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let path = tmp.path().join(format!("s{i}.toml"));
        std::fs::write(&path, text).unwrap();
        let out = tmp.path().join(format!("o{i}"));
        let o = Command::new(env!("CARGO_BIN_EXE_cablesweep"))
            .args([
                "sweep",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--backend", "cpu", "--quiet"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(&format!("`{field}`")), "case {i}: {err}");
        assert_eq!(err.lines().count(), 1, "case {i}: {err}");
        assert!(!out.exists(), "case {i} wrote {}", out.display());
    }
}
