//! Issue 22's sweep-side defects: answers and directories that misled.
//!
//! - `design` takes the directory's lock (two `--resume` at once wrote case 0 twice) and refuses
//!   a sweep's directory (it overwrote the sweep's `sweep.toml`); `sweep` refuses a design's.
//! - `design` says what its answer holds: the metric in words, the fibre's own peak where the
//!   metric is one tension only, an answer whose container empties at once, 0 m also holding.
//! - `report` of a saltelli sweep counts only the independent A and B rows; of one shard, says
//!   it is a shard and counts its rows.
//! - a sweep `fixed` value of the wrong type names `.value`; `--max-p-empty` answers on the
//!   design's resolution grid; `report` of a directory that is no sweep says so.

mod sweep_common;
use cablesweep::output::{Status, Summary};
use cablesweep::scenario::ValidScenario;
use cablesweep::sweep::design::{headline, run_design, DesignMetric, DesignOptions};
use cablesweep::sweep::run::lock::Lock;
use cablesweep::sweep::{run_sweep, Backend, DeploymentResult, Shard, SweepOptions, SweepSpec};
use cablesweep::Scenario;
use serde_json::Value;
use std::path::Path;
use std::process::Command;
use sweep_common::*;

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

/// Payout needed (m) of the design fake.
fn needed(s: &Scenario) -> f64 {
    20.0 + 100.0 / s.platform_c.tension_limit_n
}

/// The design fake: short of the payout needed the container empties at t = 4c/P with a snap
/// hump at Ĉ (23 N at 0 m, up to ~440 N, T̄ once the container suffices); every link but Ĉ's
/// peaks 3 N above the tension at Ĉ; before the emptying the tension is T̄·c/P.
struct DesignFake;

impl Backend for DesignFake {
    fn name(&self) -> String {
        "design fake".into()
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| {
                let (p, c, tbar) = (
                    needed(s),
                    s.platform_c.container_m,
                    s.platform_c.tension_limit_n,
                );
                let y = (1.0 - c / p).max(0.0);
                let at_c = (23.0 * y + 3000.0 * (1.0 - y) * y * y).max(tbar);
                DeploymentResult {
                    summary: Summary {
                        status: Status::Ok,
                        payout_c_m: c.min(p),
                        container_emptied: c < p,
                        container_empty_s: (c < p).then_some(4.0 * c / p),
                        max_tension_c_n: at_c,
                        max_tension_n: at_c + 3.0,
                        max_tension_before_empty_n: tbar * (c / p).min(1.0),
                        ..Summary::default()
                    },
                    links: Vec::new(),
                }
            })
            .collect()
    }
}

fn one_case_grid() -> SweepSpec {
    spec(&sweep_text(
        "design = \"grid\"",
        "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = [4.0]\n",
    ))
}

fn design_options(out: &Path, limit: Option<f64>, metric: &str) -> DesignOptions {
    DesignOptions {
        limit_n: limit,
        metric: Some(metric.to_string()),
        threads: Some(2),
        ..DesignOptions::new(out)
    }
}

/// Old code: `design` took no lock, so a second writer (here: the lock held by this test
/// process, alive) went on and wrote the same cases.
#[test]
fn design_refuses_a_directory_in_use() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("d");
    std::fs::create_dir_all(&out).unwrap();
    let _held = Lock::acquire(&out, "design").unwrap();
    let err = run_design(
        &one_case_grid(),
        &DesignFake,
        &design_options(&out, None, "max_tension_c_n"),
    )
    .unwrap_err();
    assert_eq!(err.exit_code(), 2, "{err}");
    assert!(err.to_string().contains("is in use by a `design`"), "{err}");
    assert!(!out.join("design.csv").exists(), "a row was written");
}

/// Old code: `design --out <a finished sweep's dir>` exited 0 and replaced its sweep.toml
/// (then `report` read the sweep's rows as the design's grid). Now refused both ways.
#[test]
fn design_and_sweep_refuse_each_others_directories() {
    let tmp = tempfile::tempdir().unwrap();
    let swept = tmp.path().join("swept");
    let mc = spec(&sweep_text("samples = 4\nseed = 3", random_params()));
    run_sweep(&mc, &FakeBackend::new(), &SweepOptions::new(&swept)).unwrap();
    let before = read(&swept.join("sweep.toml"));
    let err = run_design(
        &one_case_grid(),
        &DesignFake,
        &design_options(&swept, None, "max_tension_c_n"),
    )
    .unwrap_err();
    assert_eq!(err.exit_code(), 2, "{err}");
    assert!(err.to_string().contains("holds a `sweep`"), "{err}");
    assert_eq!(
        read(&swept.join("sweep.toml")),
        before,
        "sweep.toml overwritten"
    );
    assert!(!swept.join("design.csv").exists());

    let designed = tmp.path().join("designed");
    run_design(
        &one_case_grid(),
        &DesignFake,
        &design_options(&designed, None, "max_tension_c_n"),
    )
    .unwrap();
    let err = run_sweep(&mc, &FakeBackend::new(), &SweepOptions::new(&designed)).unwrap_err();
    assert_eq!(err.exit_code(), 2, "{err}");
    assert!(err.to_string().contains("holds a `design`"), "{err}");
    assert!(!designed.join("results.csv").exists());
}

/// Old code: `--limit-n 30 --metric max_tension_c_n` answered the lower end of the last
/// feasible interval with nothing at the answer to say that 0 m holds too (23 N with no
/// container) or that the fibre peaks above the limit there (the metric is Ĉ's tension alone).
#[test]
fn design_says_what_its_answer_holds() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = one_case_grid();
    let out = tmp.path().join("c30");
    let o = run_design(
        &spec,
        &DesignFake,
        &design_options(&out, Some(30.0), "max_tension_c_n"),
    )
    .unwrap();
    let c = &o.cases[0];
    let r = &c.result;
    let answer = r.min_container_m.unwrap();
    assert!(answer > 0.0 && r.lowest_feasible_m == Some(0.0), "{r:?}");
    // the fibre at the answer: the fake's Ĉ tension there plus 3 N, above the 30 N limit
    let fibre = r.max_tension_at_min_n.unwrap();
    assert!(
        (fibre - (r.peak_at_min_n.unwrap() + 3.0)).abs() < 1e-9,
        "{r:?}"
    );
    assert!(
        r.note
            .contains(&format!("the fibre peaks at {fibre:?} N there")),
        "{}",
        r.note
    );
    let line = headline(&spec, c, DesignMetric::MaxTensionC);
    assert!(
        line.contains("max_tension_c_n ≤ 30.0 N (the tension at Ĉ, the winch, alone)"),
        "{line}"
    );
    assert!(line.contains("0.0 m also holds: no container"), "{line}");
    // design.csv has the fibre's peak and the emptying at the answer
    let csv = std::fs::read_to_string(out.join("design.csv")).unwrap();
    assert!(csv
        .lines()
        .next()
        .unwrap()
        .contains("max_tension_at_min_n,container_empty_at_min_s"));

    // --metric max_tension_before_empty_n --limit-n 8: 0 m "holds" only because the container
    // is empty from the start; the note says so.
    let out = tmp.path().join("before8");
    let o = run_design(
        &spec,
        &DesignFake,
        &design_options(&out, Some(8.0), "max_tension_before_empty_n"),
    )
    .unwrap();
    let r = &o.cases[0].result;
    assert_eq!(r.min_container_m, Some(0.0), "{r:?}");
    assert_eq!(r.container_empty_at_min_s, Some(0.0));
    assert!(
        r.note
            .contains("0.0 m empties the container at t = 0.0000 s, at once"),
        "{}",
        r.note
    );
    assert!(r.note.contains("says nothing of the arrest"), "{}", r.note);
}

fn report(dir: &Path) -> Value {
    let o = Command::new(BIN).arg("report").arg(dir).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    serde_json::from_slice(&read(&dir.join("report.json"))).unwrap()
}

/// (sample, emptied) of the ok rows of results.csv, by header.
fn ok_rows(dir: &Path) -> Vec<(u64, bool)> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (i, s, e) = (c("sample"), c("status"), c("container_emptied"));
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| &x[s] == "ok")
        .map(|x| (x[i].parse().unwrap(), x[e].parse().unwrap()))
        .collect()
}

/// Old code: P(container empties) of a saltelli sweep was over all N·(D+2) rows, as if they
/// were independent draws. Here N = 8 base samples of D = 5 random inputs: 56 rows, of which
/// the 16 A (k = 0) and B (k = 6) rows of each block of 7 are the independent ones.
#[test]
fn report_of_a_saltelli_sweep_counts_the_independent_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let sal = spec(&sweep_text(
        "design = \"saltelli\"\nsamples = 8\nseed = 3",
        random_params(),
    ));
    run_sweep(&sal, &FakeBackend::new(), &SweepOptions::new(&dir)).unwrap();
    let rows = ok_rows(&dir);
    let indep: Vec<&(u64, bool)> = rows
        .iter()
        .filter(|r| r.0 % 7 == 0 || r.0 % 7 == 6)
        .collect();
    assert!(rows.len() > indep.len() && indep.len() <= 16);
    let j = report(&dir);
    assert_eq!(j["deployments"]["ok"], rows.len() as u64);
    assert_eq!(j["deployments"]["independent_ok"], indep.len() as u64);
    let p = &j["p_container_empty"];
    assert_eq!(p["n"], indep.len() as u64, "{p}");
    assert_eq!(p["k"], indep.iter().filter(|r| r.1).count() as u64, "{p}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("**Independent rows:** a saltelli design"),
        "{md}"
    );
}

/// Old code: the report of shard 0/3 of a 24-sample sweep presented its 8 rows as "24
/// samples" with no word of the shard.
#[test]
fn report_of_one_shard_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("shard0");
    let mc = spec(&sweep_text("samples = 24\nseed = 3", random_params()));
    let mut o = SweepOptions::new(&dir);
    o.shard = Shard { k: 0, n: 3 };
    run_sweep(&mc, &FakeBackend::new(), &o).unwrap();
    let j = report(&dir);
    assert_eq!(j["sweep"]["shard"], "0/3");
    assert_eq!(j["sweep"]["rows"], 8);
    assert_eq!(j["sweep"]["rows_expected"], 8);
    assert_eq!(j["sweep"]["complete"], true);
    assert_eq!(j["p_container_empty"]["n"], ok_rows(&dir).len() as u64);
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    assert!(
        md.contains("**One shard:** this directory is shard 0/3 of the sweep: 8 of its 24 samples (samples 0, 0 + 3, 0 + 2·3, …)"),
        "{md}"
    );
    assert!(!md.contains("Incomplete"), "{md}");
}

/// Old code: a `fixed` value of the wrong type was blamed on `parameter.0.path`.
#[test]
fn a_fixed_value_of_the_wrong_type_names_the_value() {
    let text = sweep_text(
        "samples = 2",
        "[[parameter]]\npath = \"environment.wind.vector_mps\"\ndistribution = \"fixed\"\nvalue = 5.0\n",
    );
    let err = SweepSpec::from_toml_str(&text, Path::new(".")).unwrap_err();
    let msg = err.to_string();
    assert!(msg.starts_with("invalid sweep field `parameter.0.value`: the value `5.0` does not fit `environment.wind.vector_mps`"), "{msg}");
    // a path the schema lacks is still the path's fault
    let text = sweep_text(
        "samples = 2",
        "[[parameter]]\npath = \"environment.wind.vector_mpz\"\ndistribution = \"fixed\"\nvalue = 5.0\n",
    );
    let msg = SweepSpec::from_toml_str(&text, Path::new("."))
        .unwrap_err()
        .to_string();
    assert!(
        msg.starts_with("invalid sweep field `parameter.0.path`"),
        "{msg}"
    );
}

/// Old code: `--max-p-empty` gave the engine's payout (76.13796068307617 m) as the container,
/// at a design resolution of 1 cm. It is the first grid point at or above it.
#[test]
fn the_p_empty_container_is_on_the_resolution_grid() {
    let text = sweep_text(
        "design = \"grid\"\nreplicates = 40\nseed = 5",
        "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = [3.0]\n\n\
         [[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 20.0\n",
    );
    let spec = SweepSpec::from_toml_str(&text, Path::new(".")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let mut o = DesignOptions::new(tmp.path());
    o.resolution_m = 0.01;
    run_design(&spec, &FakeBackend::new(), &o).unwrap();
    let t = cablesweep::sweep::design::quantile::case_tables(
        &spec,
        &tmp.path().join("design.csv"),
        &[],
        Some(0.2),
        0.95,
    )
    .unwrap();
    let c = t[0].p_empty.unwrap().1.unwrap();
    // the fake's payouts 5 + 2·wind + 10/3 are not on the grid; the answer is, and it is at
    // most one step above the largest payout it covers
    assert!(((c * 100.0).round() - c * 100.0).abs() < 1e-9, "{c}");
    assert!(
        format!("{c}").split('.').nth(1).map_or(0, str::len) <= 2,
        "{c}"
    );
}

/// Old code: `report /tmp` said "/tmp/manifest.json: No such file or directory" (exit 1).
#[test]
fn report_of_a_directory_that_is_no_sweep_says_so() {
    let tmp = tempfile::tempdir().unwrap();
    let o = Command::new(BIN)
        .arg("report")
        .arg(tmp.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("is not a sweep directory"), "{err}");
    assert!(!tmp.path().join("report.md").exists());
    // and `sweep --out <a file>` says what is wrong with it
    let file = tmp.path().join("a-file");
    std::fs::write(&file, "x").unwrap();
    let sweep = tmp.path().join("s.sweep.toml");
    std::fs::write(&sweep, sweep_text("samples = 2", random_params())).unwrap();
    let o = Command::new(BIN)
        .args([
            "sweep",
            sweep.to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--out",
        ])
        .arg(&file)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("exists and is not a directory"), "{err}");
}
