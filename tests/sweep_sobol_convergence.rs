//! Estimates that stop when converged: `--target-cov C --target 'METRIC>X'` keeps the
//! first rows of the design up to the first 128-row check where CoV(P) ≤ C — a prefix,
//! byte-identical to a `--samples` run of that many rows, whatever the thread count, and
//! the same after a resume.

use cablesweep::sweep::backend::analytic::AnalyticBackend;
use cablesweep::sweep::estimate::convergence::{parse_target, CHECK_EVERY};
use cablesweep::sweep::{run_sweep, Shard, SweepOptions, SweepSpec};
use std::path::Path;

/// y = u1 with u1 ~ N(0, 1) (β = 0, a = (−1)): P(y > 1.5) = 1 − Φ(1.5) = 0.0668072.
fn text(design: &str) -> String {
    format!(
        r#"design = "{design}"
samples = 20000
seed = 8
[base]
kind = "analytic"
function = "linear"
beta = 0.0
coefficients = {{ u1 = -1.0 }}
[[parameter]]
path = "u1"
distribution = "normal"
mean = 0.0
std = 1.0
"#
    )
}

const P_TRUE: f64 = 0.066_807_201_268_858_1;

fn spec(design: &str) -> SweepSpec {
    SweepSpec::from_toml_str(&text(design), Path::new(".")).unwrap()
}

fn opts(dir: &Path, threads: usize) -> SweepOptions {
    let mut o = SweepOptions::new(dir);
    o.threads = Some(threads);
    o.stop = Some(parse_target("y>1.5", 0.1).unwrap());
    o
}

fn ys(dir: &Path) -> Vec<f64> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    r.records()
        .map(|rec| rec.unwrap()[5].parse::<f64>().unwrap())
        .collect()
}

fn cov_of(ys: &[f64]) -> f64 {
    let n = ys.len() as f64;
    let p = ys.iter().filter(|&&y| y > 1.5).count() as f64 / n;
    (p * (1.0 - p) / n).sqrt() / p
}

#[test]
fn a_monte_carlo_sweep_stops_at_the_first_check_that_meets_the_target() {
    let tmp = tempfile::tempdir().unwrap();
    let s = spec("monte-carlo");
    let out = run_sweep(&s, &AnalyticBackend, &opts(&tmp.path().join("a"), 2)).unwrap();
    let st = out
        .manifest
        .stopped
        .clone()
        .expect("the target is reachable");
    let y = ys(&tmp.path().join("a"));
    assert_eq!(y.len() as u64, st.rows);
    assert_eq!(st.rows % CHECK_EVERY, 0, "checks fall every 128 rows");
    // Expected stop: n ≈ (1 − p)/(p CoV²) = 1397 rows; well short of the 20000.
    assert!(st.rows < 20000 / 4, "stopped at {}", st.rows);
    // The rule, recomputed from the rows here: met at the stop, not at the check before.
    assert!(cov_of(&y) <= 0.1);
    assert!(cov_of(&y[..(st.rows - CHECK_EVERY) as usize]) > 0.1);
    // The estimate agrees with the truth within 4 of its standard errors (CoV 0.1).
    assert!(
        (st.estimate - P_TRUE).abs() < 4.0 * 0.1 * st.estimate,
        "{} vs {P_TRUE}",
        st.estimate
    );
    // The rows are the design's first ones: the same bytes as a --samples run.
    let cut = s.clone().with_samples(st.rows).unwrap();
    let mut plain = SweepOptions::new(tmp.path().join("cut"));
    plain.threads = Some(1);
    run_sweep(&cut, &AnalyticBackend, &plain).unwrap();
    let read = |d: &str| std::fs::read(tmp.path().join(d).join("results.csv")).unwrap();
    assert!(read("a") == read("cut"));
    // Another thread count stops at the same row.
    run_sweep(&s, &AnalyticBackend, &opts(&tmp.path().join("t1"), 1)).unwrap();
    assert!(read("a") == read("t1"));

    // A resume of a run killed after 300 rows stops at the same row, byte for byte: the
    // directory as the killed run left it (its manifest still that of the whole sweep).
    let r = tmp.path().join("r");
    std::fs::create_dir_all(&r).unwrap();
    let full = String::from_utf8(read("a")).unwrap();
    let head: String = full.split_inclusive('\n').take(301).collect();
    std::fs::write(r.join("results.csv"), head).unwrap();
    std::fs::copy(tmp.path().join("a/sweep.toml"), r.join("sweep.toml")).unwrap();
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/manifest.json")).unwrap())
            .unwrap();
    let o = m.as_object_mut().unwrap();
    o.remove("stopped");
    o.insert("sweep_hash".into(), s.hash().into());
    o.insert("samples".into(), 20000.into());
    o.insert("rows_expected".into(), 20000.into());
    o.insert("rows_done".into(), 300.into());
    o.insert("complete".into(), false.into());
    std::fs::write(r.join("manifest.json"), m.to_string()).unwrap();
    let mut ro = opts(&r, 2);
    ro.resume = true;
    let resumed = run_sweep(&s, &AnalyticBackend, &ro).unwrap();
    assert_eq!(
        resumed.manifest.stopped.as_ref().map(|s| s.rows),
        Some(st.rows)
    );
    assert!(std::fs::read(r.join("results.csv")).unwrap() == read("a"));
    // Resuming the stopped directory under the same rule is a no-op; another rule is refused.
    let again = run_sweep(&s, &AnalyticBackend, &ro).unwrap();
    assert_eq!(again.new_rows, 0);
    ro.stop = Some(parse_target("y>1.5", 0.05).unwrap());
    let e = run_sweep(&s, &AnalyticBackend, &ro).unwrap_err();
    assert_eq!(e.field(), Some("--target-cov"));

    // The report gives SE and CoV beside the estimates and draws the running estimate.
    cablesweep::sweep::report::report(&tmp.path().join("a"), &[1.5]).unwrap();
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("a/report.json")).unwrap())
            .unwrap();
    let e = &json["metrics"]["y"]["exceedance"][0];
    // The report's P(y > 1.5) over the same rows is the stop's estimate, with its CoV.
    assert!((e["estimate"].as_f64().unwrap() - st.estimate).abs() < 1e-15);
    assert!((e["cov"].as_f64().unwrap() - st.cov).abs() < 1e-12);
    assert!(
        json["metrics"]["y"]["distribution"]["mean_se_n"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    assert!(tmp.path().join("a/convergence.png").exists());
    assert_eq!(
        json["convergence"]["stopped"]["rows"].as_u64(),
        Some(st.rows)
    );
}

#[test]
fn a_sobol_sweep_stops_too() {
    let tmp = tempfile::tempdir().unwrap();
    let out = run_sweep(&spec("sobol"), &AnalyticBackend, &opts(tmp.path(), 2)).unwrap();
    let st = out.manifest.stopped.expect("the target is reachable");
    assert_eq!(st.rows % CHECK_EVERY, 0);
    // The Sobol estimate is at least as close as Monte Carlo's: within 4 SE of the truth.
    assert!((st.estimate - P_TRUE).abs() < 4.0 * 0.1 * st.estimate);
}

#[test]
fn stopping_rules_that_cannot_hold_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    let field = |s: &SweepSpec, o: &SweepOptions| {
        run_sweep(s, &AnalyticBackend, o)
            .unwrap_err()
            .field()
            .unwrap()
            .to_string()
    };
    let dir = tmp.path().join("x");
    // A Latin hypercube's first rows are no Latin hypercube.
    assert_eq!(
        field(&spec("latin-hypercube"), &opts(&dir, 1)),
        "--target-cov"
    );
    // A shard cannot decide on a prefix of the whole sweep.
    let mut o = opts(&dir, 1);
    o.shard = Shard { k: 0, n: 2 };
    assert_eq!(field(&spec("monte-carlo"), &o), "--target-cov");
    let mut o = opts(&dir, 1);
    o.stop = Some(parse_target("z>1", 0.1).unwrap());
    assert_eq!(field(&spec("monte-carlo"), &o), "--target");
    assert!(!dir.exists(), "a refused run writes nothing");
}

#[test]
fn the_command_line_refuses_bad_targets_with_exit_2() {
    let tmp = tempfile::tempdir().unwrap();
    let file = tmp.path().join("s.toml");
    std::fs::write(&file, text("monte-carlo")).unwrap();
    for (args, field) in [
        (vec!["--target-cov", "0", "--target", "y>1"], "--target-cov"),
        (
            vec!["--target-cov", "-0.1", "--target", "y>1"],
            "--target-cov",
        ),
        (vec!["--target-cov", "0.1", "--target", "y>NaN"], "--target"),
        (vec!["--target-cov", "0.1", "--target", "y<1"], "--target"),
        // Only a subset or importance sweep has an event of its own to watch.
        (vec!["--target-cov", "0.1"], "--target"),
    ] {
        let out_dir = tmp.path().join("out");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_cablesweep"))
            .arg("sweep")
            .arg(&file)
            .arg("--out")
            .arg(&out_dir)
            .arg("--quiet")
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("`{field}`")), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(!out_dir.exists(), "{args:?} wrote {}", out_dir.display());
    }
}
