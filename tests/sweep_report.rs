//! `cablesweep report`: every figure of `report.json` recomputed here from the stored records
//! by independent code (Wilson in closed form, Clopper–Pearson from exact binomial tails by
//! bisection, the Weibull risk from `links.parquet`); `--weibull`/`--strength` relabel without
//! re-running; a grid gets a table per point; bad arguments exit 2 and write nothing; a
//! resumed sweep's links file is byte-identical.

mod sweep_common;
use cablesweep::output::{LinkRecord, Status, Summary};
use cablesweep::scenario::ValidScenario;
use cablesweep::state::Origin;
use cablesweep::sweep::{run_sweep, Backend, DeploymentResult, SweepOptions};
use cablesweep::Scenario;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
use sweep_common::{read, spec, sweep_text};

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

/// The two-sided 95 % normal quantile Φ⁻¹(0.975) (published value).
const Z95: f64 = 1.959963984540054;

/// A fake with a known arrest: the container empties below 5 m, and then the peak after the
/// emptying is 20 + 40 (5 − container) N (20–220 N, decades above the T̄ + 0.5 N before it).
/// Three links: the deployment's peak over 1 m, half of it over 0.5 m, and the arrest peak
/// (or 0.8 of the deployment's) over 2 m.
fn arrest_run(s: &Scenario) -> DeploymentResult {
    let tbar = s.platform_c.tension_limit_n;
    let c = s.platform_c.container_m;
    let emptied = c < 5.0;
    let before = tbar + 0.5;
    let after = emptied.then_some(20.0 + 40.0 * (5.0 - c));
    let link = |id: u64, origin, length_m: f64, peak: f64| LinkRecord {
        link_id: id,
        origin,
        released_s: 0.1 * id as f64,
        length_m,
        peak_tension_n: peak,
        peak_tension_s: 0.5,
        slack_s: 0.0,
    };
    DeploymentResult {
        summary: Summary {
            status: Status::Ok,
            t_end_s: s.simulation.t_end_s,
            container_empty_s: emptied.then_some(0.5),
            container_emptied: emptied,
            max_tension_before_empty_n: before,
            max_tension_after_empty_n: after,
            max_tension_n: after.map_or(before, |a| a.max(before)),
            ..Summary::default()
        },
        links: vec![
            link(0, Origin::Initial, 1.0, before),
            link(1, Origin::C, 0.5, 0.5 * before),
            link(2, Origin::P, 2.0, after.unwrap_or(0.8 * before)),
        ],
    }
}

struct ArrestFake;

impl Backend for ArrestFake {
    fn name(&self) -> String {
        "fake".into()
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios.iter().map(|s| arrest_run(s)).collect()
    }
}

const PARAMS: &str = r#"
[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "uniform"
min = 2.0
max = 6.0
[[parameter]]
path = "platform_c.container_m"
distribution = "uniform"
min = 0.0
max = 10.0
"#;

fn mc_sweep(samples: u64) -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        &format!("name = \"report test\"\nsamples = {samples}\nseed = 11\n[reliability]\nstrength_n = [5.0, 30.0, 100.0]\nweibull = {{ scale_n = 50.0, modulus = 3.0, reference_length_m = 1.0 }}"),
        PARAMS,
    ))
}

fn run_into(dir: &Path, spec: &cablesweep::sweep::SweepSpec) {
    let mut o = SweepOptions::new(dir);
    o.threads = Some(2);
    run_sweep(spec, &ArrestFake, &o).unwrap();
}

fn report_cli(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(BIN)
        .arg("report")
        .arg(dir)
        .args(args)
        .output()
        .unwrap()
}

fn json(dir: &Path) -> Value {
    serde_json::from_slice(&read(&dir.join("report.json"))).unwrap()
}

fn f(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// (emptied, before, after, max) of every ok row of results.csv, read by header.
fn rows(dir: &Path) -> Vec<(bool, f64, Option<f64>, f64)> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (is, ie, ib, ia, im) = (
        c("status"),
        c("container_emptied"),
        c("max_tension_before_empty_n"),
        c("max_tension_after_empty_n"),
        c("max_tension_n"),
    );
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| &x[is] == "ok")
        .map(|x| {
            (
                x[ie].parse().unwrap(),
                x[ib].parse().unwrap(),
                x[ia].parse().ok(),
                x[im].parse().unwrap(),
            )
        })
        .collect()
}

/// The Wilson score interval, closed form.
fn wilson_ref(k: u64, n: u64, z: f64) -> [f64; 2] {
    let (k, n) = (k as f64, n as f64);
    let p = k / n;
    let d = 1.0 + z * z / n;
    let c = (p + z * z / (2.0 * n)) / d;
    let h = z / d * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt();
    [(c - h).max(0.0), (c + h).min(1.0)]
}

/// P(X ≤ k) for X ~ Binomial(n, p), by summing the pmf (recurrence from (1 − p)^n).
fn binom_cdf(k: u64, n: u64, p: f64) -> f64 {
    if p >= 1.0 {
        return if k >= n { 1.0 } else { 0.0 };
    }
    let mut pmf = (1.0 - p).powi(n as i32);
    let mut sum = pmf;
    for i in 0..k {
        pmf *= (n - i) as f64 / (i + 1) as f64 * p / (1.0 - p);
        sum += pmf;
    }
    sum.min(1.0)
}

/// Root of a decreasing g on [0, 1] by bisection to 1e-15.
fn bisect(g: impl Fn(f64) -> f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    while hi - lo > 1e-15 {
        let m = 0.5 * (lo + hi);
        if g(m) > 0.0 {
            lo = m;
        } else {
            hi = m;
        }
    }
    0.5 * (lo + hi)
}

/// Clopper–Pearson from its definition: P(X ≥ k | lo) = α/2, P(X ≤ k | hi) = α/2.
fn cp_ref(k: u64, n: u64, conf: f64) -> [f64; 2] {
    let a = (1.0 - conf) / 2.0;
    let lo = if k == 0 {
        0.0
    } else {
        // P(X ≥ k | p) = 1 − P(X ≤ k − 1) rises with p.
        bisect(|p| a - (1.0 - binom_cdf(k - 1, n, p)))
    };
    let hi = if k == n {
        1.0
    } else {
        bisect(|p| binom_cdf(k, n, p) - a)
    };
    [lo, hi]
}

#[test]
fn the_reference_intervals_match_published_values() {
    // k = 5, n = 20, 95 % (Newcombe 1998 table; Clopper–Pearson tables): Wilson
    // [0.1119, 0.4687], exact [0.0866, 0.4910], to the 4 decimals published.
    let w = wilson_ref(5, 20, Z95);
    assert!(
        (w[0] - 0.1119).abs() < 6e-5 && (w[1] - 0.4687).abs() < 6e-5,
        "{w:?}"
    );
    let c = cp_ref(5, 20, 0.95);
    assert!(
        (c[0] - 0.0866).abs() < 6e-5 && (c[1] - 0.4910).abs() < 6e-5,
        "{c:?}"
    );
    // k = 0: the upper bound is 1 − (α/2)^(1/n) exactly.
    let c0 = cp_ref(0, 10, 0.95);
    assert!((c0[1] - (1.0 - 0.025f64.powf(0.1))).abs() < 1e-12);
}

/// `p` (a report.json proportion) against k/n and the reference intervals. Wilson: the same
/// closed form, so only rounding differs (1e-12); Clopper–Pearson: the crate inverts the
/// incomplete beta (continued fraction, ~1e-14) by bisection to 1e-16, the reference sums
/// binomial tails by bisection to 1e-15: 1e-9 covers both with a wide margin.
fn check_proportion(p: &Value, k: u64, n: u64, what: &str) {
    assert_eq!(p["k"].as_u64(), Some(k), "{what}: {p}");
    assert_eq!(p["n"].as_u64(), Some(n), "{what}: {p}");
    assert!(
        (f(&p["estimate"]) - k as f64 / n as f64).abs() < 1e-15,
        "{what}"
    );
    let w = wilson_ref(k, n, Z95);
    let c = cp_ref(k, n, 0.95);
    for i in 0..2 {
        assert!(
            (f(&p["wilson"][i]) - w[i]).abs() < 1e-12,
            "{what}: {p} vs {w:?}"
        );
        assert!(
            (f(&p["clopper_pearson"][i]) - c[i]).abs() < 1e-9,
            "{what}: {p} vs {c:?}"
        );
    }
}

/// (mean P_f, its normal 95 % interval, max P_f) from links.parquet, computed here.
fn weibull_ref(dir: &Path, scale: f64, m: f64, lref: f64) -> (f64, [f64; 2], f64, u64) {
    use parquet::file::reader::SerializedFileReader;
    use parquet::record::RowAccessor;
    let reader = SerializedFileReader::try_from(dir.join("links.parquet").as_path()).unwrap();
    let mut risk = std::collections::BTreeMap::<u64, f64>::new();
    let mut lengths = std::collections::BTreeMap::<u64, Vec<f64>>::new();
    for row in reader {
        let row = row.unwrap();
        let (s, len, t) = (
            row.get_ulong(0).unwrap(),
            row.get_double(4).unwrap(),
            row.get_double(5).unwrap(),
        );
        *risk.entry(s).or_default() += len / lref * (t.max(0.0) / scale).powf(m);
        lengths.entry(s).or_default().push(len);
    }
    // The stored records are the fake's: three links of 1, 0.5 and 2 m per sample.
    assert!(
        lengths.values().all(|l| l == &[1.0, 0.5, 2.0]),
        "{lengths:?}"
    );
    let pf: Vec<f64> = risk.values().map(|r| 1.0 - (-r).exp()).collect();
    let n = pf.len() as f64;
    let mean = pf.iter().sum::<f64>() / n;
    let sd = (pf.iter().map(|p| (p - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let h = Z95 * sd / n.sqrt();
    let max = pf.iter().copied().fold(0.0, f64::max);
    (
        mean,
        [(mean - h).max(0.0), (mean + h).min(1.0)],
        max,
        pf.len() as u64,
    )
}

/// Every figure of report.json against this file's own computation.
fn check_report(dir: &Path, strengths: &[f64], w: (f64, f64, f64)) {
    let j = json(dir);
    let rows = rows(dir);
    let n = rows.len() as u64;
    let emptied = rows.iter().filter(|r| r.0).count() as u64;
    check_proportion(&j["p_container_empty"], emptied, n, "p_container_empty");
    let strengths_json: Vec<f64> = j["parameters"]["strength_n"]
        .as_array()
        .unwrap()
        .iter()
        .map(f)
        .collect();
    assert_eq!(strengths_json, strengths);
    type Pick = fn(&(bool, f64, Option<f64>, f64)) -> Option<f64>;
    let metrics: [(&str, Pick); 3] = [
        ("max_tension_n", |r| Some(r.3)),
        ("max_tension_before_empty_n", |r| Some(r.1)),
        ("max_tension_after_empty_n", |r| r.2),
    ];
    for (name, pick) in metrics {
        let e = j["metrics"][name]["exceedance"].as_array().unwrap();
        assert_eq!(e.len(), strengths.len(), "{name}");
        for (entry, &s) in e.iter().zip(strengths) {
            assert_eq!(f(&entry["strength_n"]), s);
            // A deployment without the value (no emptying) cannot exceed.
            let k = rows
                .iter()
                .filter(|r| pick(r).is_some_and(|v| v > s))
                .count() as u64;
            check_proportion(entry, k, n, &format!("{name} > {s}"));
        }
        // The distribution over the values present: the mean and max, by hand.
        let vals: Vec<f64> = rows.iter().filter_map(pick).collect();
        let d = &j["metrics"][name]["distribution"];
        let mean = vals.iter().sum::<f64>() / vals.len() as f64;
        // Summation order differs: 1e-12 relative.
        assert!((f(&d["mean_n"]) - mean).abs() < 1e-12 * mean, "{name}");
        assert_eq!(
            f(&d["max_n"]),
            vals.iter().copied().fold(f64::MIN, f64::max)
        );
        assert_eq!(d["n"].as_u64(), Some(vals.len() as u64));
    }
    let (mean, interval, max, count) = weibull_ref(dir, w.0, w.1, w.2);
    let wj = &j["weibull"];
    assert_eq!(
        (
            f(&wj["scale_n"]),
            f(&wj["modulus"]),
            f(&wj["reference_length_m"])
        ),
        w
    );
    assert_eq!(wj["n"].as_u64(), Some(count));
    assert_eq!(count, n, "every ok row has its links");
    // Sums of 3 terms per sample and of n samples in another order: 1e-12 relative.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
    assert!(close(f(&wj["mean_pf"]), mean), "{wj} vs {mean}");
    assert!(close(f(&wj["max_pf"]), max), "{wj} vs {max}");
    for i in 0..2 {
        // The interval's half-width is z·s/√n: the same 1e-12, relative to P_f.
        assert!((f(&wj["interval"][i]) - interval[i]).abs() < 1e-12 * mean.max(1e-300));
    }
}

#[test]
fn report_json_figures_are_recomputed_independently() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    run_into(&dir, &mc_sweep(60));
    let out = report_cli(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    check_report(&dir, &[5.0, 30.0, 100.0], (50.0, 3.0, 1.0));
    let j = json(&dir);
    // The rigid arrest: emptied runs and no cable.axial_stiffness_n, said in words.
    assert_eq!(j["axial_stiffness_n"], Value::Null);
    assert_eq!(j["rigid_arrest"]["sets_peaks"], Value::Bool(true));
    let md = String::from_utf8(read(&dir.join("report.md"))).unwrap();
    assert!(
        md.contains("artefact of the rigid model") && md.contains("cable.axial_stiffness_n"),
        "{md}"
    );
    assert!(
        md.contains("σ₀ = 50 N, m = 3, L_ref = 1 m (sweep file)"),
        "{md}"
    );
    sweep_common::check_report_figures(&dir);
}

/// Bytes and modification times of the stored records (what a re-run would rewrite).
fn stored(dir: &Path) -> Vec<(PathBuf, Vec<u8>, std::time::SystemTime)> {
    [
        "results.csv",
        "results.parquet",
        "links.csv",
        "links.parquet",
        "manifest.json",
        "sweep.toml",
    ]
    .iter()
    .map(|n| {
        let p = dir.join(n);
        let t = std::fs::metadata(&p).unwrap().modified().unwrap();
        (p.clone(), read(&p), t)
    })
    .collect()
}

#[test]
fn weibull_and_strength_relabel_without_rerunning() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    run_into(&dir, &mc_sweep(40));
    assert!(report_cli(&dir, &[]).status.success());
    let before = stored(&dir);
    let runs = |d: &Path| {
        serde_json::from_slice::<Value>(&read(&d.join("manifest.json"))).unwrap()["runs"].clone()
    };
    let runs0 = runs(&dir);
    let out = report_cli(
        &dir,
        &[
            "--weibull",
            "scale_n=80,modulus=2,reference_length_m=0.5",
            "--strength",
            "40,7",
        ],
    );
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Nothing re-ran: the stored records and the manifest's run count are untouched.
    assert_eq!(stored(&dir), before);
    assert_eq!(runs(&dir), runs0);
    check_report(&dir, &[7.0, 40.0], (80.0, 2.0, 0.5));
    let j = json(&dir);
    assert_eq!(j["parameters"]["weibull_source"], "command line");
    assert_eq!(j["parameters"]["strength_source"], "command line");
    assert_eq!(j["weibull"]["computed_from"], "links.csv");
    let md = String::from_utf8(read(&dir.join("report.md"))).unwrap();
    assert!(
        md.contains("σ₀ = 80 N, m = 2, L_ref = 0.5 m (command line)"),
        "{md}"
    );
    assert!(!md.contains("σ₀ = 50 N"), "{md}");
    assert!(
        md.contains("| 7.000000 |") && md.contains("| 40.000000 |"),
        "{md}"
    );
    assert!(
        !md.contains("| 5.000000 |") && !md.contains("| 100.000000 |"),
        "{md}"
    );
    // And back: the sweep file's parameters again.
    assert!(report_cli(&dir, &[]).status.success());
    check_report(&dir, &[5.0, 30.0, 100.0], (50.0, 3.0, 1.0));
}

/// Names, sizes and modification times of everything in `dir`.
fn listing(dir: &Path) -> Vec<(String, u64, std::time::SystemTime)> {
    let mut v: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let m = e.metadata().unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                m.len(),
                m.modified().unwrap(),
            )
        })
        .collect();
    v.sort();
    v
}

#[test]
fn bad_report_arguments_exit_2_naming_the_field_and_write_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    run_into(&dir, &mc_sweep(8));
    let cases: &[(&[&str], &str)] = &[
        (
            &["--weibull", "scale_n=12,modulus=8"],
            "--weibull.reference_length_m",
        ),
        (
            &["--weibull", "modulus=8,reference_length_m=1"],
            "--weibull.scale_n",
        ),
        (
            &["--weibull", "scale_n=-1,modulus=8,reference_length_m=1"],
            "--weibull.scale_n",
        ),
        (
            &["--weibull", "scale_n=12,modulus=0,reference_length_m=1"],
            "--weibull.modulus",
        ),
        (
            &["--weibull", "scale_n=12,modulus=NaN,reference_length_m=1"],
            "--weibull.modulus",
        ),
        (
            &["--weibull", "scale_n=12,modulus=8,reference_length_m=inf"],
            "--weibull.reference_length_m",
        ),
        (
            &["--weibull", "scale_n=12,modulus=8,reference_length_m=x"],
            "--weibull.reference_length_m",
        ),
        (
            &["--weibull", "scale=12,modulus=8,reference_length_m=1"],
            "--weibull",
        ),
        (&["--strength", "-5"], "--strength"),
        (&["--strength=5,-6"], "--strength"),
        (&["--strength", "nan"], "--strength"),
        (&["--strength", "5,NaN"], "--strength"),
    ];
    let before = listing(&dir);
    for (args, field) in cases {
        let out = report_cli(&dir, args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("`{field}`")), "{args:?}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert_eq!(listing(&dir), before, "{args:?} wrote something");
    }
    assert!(!dir.join("report.json").exists());
}

#[test]
fn a_grid_gets_a_table_per_point_not_a_distribution() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("g");
    let s = spec(&sweep_text(
        "design = \"grid\"\nreplicates = 2\n[reliability]\nstrength_n = [5.0, 50.0]",
        r#"
[[parameter]]
path = "platform_c.container_m"
grid = [2.0, 8.0]
[[parameter]]
path = "platform_c.tension_limit_n"
grid = [3.0, 5.0]
"#,
    ));
    run_into(&dir, &s);
    let out = report_cli(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = json(&dir);
    let pts = j["grid"]["points"].as_array().unwrap();
    assert_eq!(pts.len(), 4);
    for p in pts {
        assert_eq!(p["n"].as_u64(), Some(2), "{p}");
        let c: f64 = p["values"][0].as_str().unwrap().parse().unwrap();
        let t: f64 = p["values"][1].as_str().unwrap().parse().unwrap();
        // The fake's answer at this point (both replicates alike).
        let (emptied, peak) = if c < 5.0 {
            (2, 20.0 + 40.0 * (5.0 - c))
        } else {
            (0, t + 0.5)
        };
        assert_eq!(p["container_emptied"].as_u64(), Some(emptied), "{p}");
        let m = &p["metrics"]["max_tension_n"];
        assert_eq!((f(&m["min_n"]), f(&m["max_n"])), (peak, peak), "{p}");
        let exceed: Vec<u64> = [5.0, 50.0]
            .iter()
            .map(|&s| 2 * u64::from(peak > s))
            .collect();
        assert_eq!(m["exceedances"], serde_json::json!(exceed), "{p}");
    }
    for m in ["max_tension_n", "max_tension_before_empty_n"] {
        assert_eq!(j["metrics"][m]["distribution"], Value::Null);
        assert_eq!(j["metrics"][m]["exceedance"], Value::Null);
    }
    let md = String::from_utf8(read(&dir.join("report.md"))).unwrap();
    assert!(md.contains("## Per grid point"), "{md}");
    assert!(
        !md.contains("## Peak tensions") && !md.contains("P(metric > strength)"),
        "{md}"
    );
    assert!(!dir.join("peak_tension_hist.png").exists());
    // the ramp drawn at both ends (the cells and the colour bar; ±3 per channel: the bar's
    // end steps sit 0.5 % inside the ramp), at the figure's size
    let heat = dir.join("heatmap.png");
    assert_eq!(sweep_common::png_size(&heat), (1000, 600));
    for end in [[68, 1, 84], [253, 231, 37]] {
        let n = sweep_common::pixels_of(&heat, end, 3);
        assert!(n > 200, "{end:?}: {n} pixels");
    }
}

#[test]
fn a_resumed_sweep_writes_the_same_links() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = mc_sweep(30);
    let whole = tmp.path().join("whole");
    run_into(&whole, &spec);
    let links = String::from_utf8(read(&whole.join("links.csv"))).unwrap();
    assert_eq!(links.lines().count(), 1 + 3 * 30);

    // A kill after the links of samples 0–12 were written but the results only of 0–9 (and
    // a torn row 10): the state the writer's order (links first) leaves.
    let cut = tmp.path().join("cut");
    run_into(&cut, &spec);
    let results = String::from_utf8(read(&cut.join("results.csv"))).unwrap();
    let keep: Vec<&str> = results.lines().take(11).collect();
    let torn = &results.lines().nth(11).unwrap()[..20];
    std::fs::write(cut.join("results.csv"), keep.join("\n") + "\n" + torn).unwrap();
    let link_lines: Vec<&str> = links.lines().take(1 + 3 * 13).collect();
    std::fs::write(cut.join("links.csv"), link_lines.join("\n") + "\n13,0,ini").unwrap();
    std::fs::remove_file(cut.join("links.parquet")).unwrap();
    let mut o = SweepOptions::new(&cut);
    o.resume = true;
    o.threads = Some(2);
    let outcome = run_sweep(&spec, &ArrestFake, &o).unwrap();
    assert_eq!(outcome.resumed_rows, 10);
    assert_eq!(read(&cut.join("links.csv")), read(&whole.join("links.csv")));
    assert_eq!(
        read(&cut.join("links.parquet")),
        read(&whole.join("links.parquet"))
    );
}

#[test]
fn merged_shards_give_the_links_of_one_run() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = mc_sweep(13);
    let whole = tmp.path().join("whole");
    run_into(&whole, &spec);
    let mut shards = Vec::new();
    for k in 0..3 {
        let d = tmp.path().join(format!("shard-{k}"));
        let mut o = SweepOptions::new(&d);
        o.shard = cablesweep::sweep::Shard { k, n: 3 };
        run_sweep(&spec, &ArrestFake, &o).unwrap();
        shards.push(d);
    }
    // Given out of order: merge sorts them by shard.
    shards.reverse();
    let all = tmp.path().join("all");
    cablesweep::sweep::run::merge::merge(&shards, &all).unwrap();
    for f in ["links.csv", "links.parquet"] {
        assert_eq!(read(&all.join(f)), read(&whole.join(f)), "{f}");
    }
}

/// With `cable.axial_stiffness_n` in the sweep (as the shipped reliability study sets it), the
/// report does not call the after-emptying peaks an artefact: it names the EA and the elastic
/// arrest instead. Fails if the EA is not found among the parameters (sets_peaks would be true).
#[test]
fn with_ea_the_report_calls_the_arrest_elastic() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    let params = format!(
        "{PARAMS}\n[[parameter]]\npath = \"cable.axial_stiffness_n\"\ndistribution = \"fixed\"\nvalue = 900.0\n"
    );
    let s = spec(&sweep_text(
        "name = \"report test, EA\"\nsamples = 40\nseed = 11\n[reliability]\nstrength_n = [5.0, 30.0]",
        &params,
    ));
    run_into(&dir, &s);
    let out = report_cli(&dir, &[]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j = json(&dir);
    assert_eq!(f(&j["axial_stiffness_n"]), 900.0);
    assert_eq!(j["rigid_arrest"]["sets_peaks"], Value::Bool(false));
    // the fake empties whenever container < 5 m, drawn uniform on [0, 10]: some of 40 do
    assert!(j["rigid_arrest"]["emptied"].as_u64().unwrap() > 0);
    let md = String::from_utf8(read(&dir.join("report.md"))).unwrap();
    assert!(
        md.contains("the arrest is elastic") && !md.contains("artefact of the rigid model"),
        "{md}"
    );
}

/// Old code: `report` on a directory whose ok row had a metric that does not parse exited 0
/// and silently left the row out of every figure. Now it refuses, naming the row and column,
/// and writes no report.
#[test]
fn a_damaged_ok_row_is_refused_not_dropped() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("s");
    run_into(&dir, &mc_sweep(10));
    let csv = dir.join("results.csv");
    let text = String::from_utf8(read(&csv)).unwrap();
    let head: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = head.iter().position(|h| *h == "max_tension_n").unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = lines[3].split(',').map(String::from).collect();
    assert_eq!(
        cells[head.iter().position(|h| *h == "status").unwrap()],
        "ok"
    );
    cells[col] = "4.5x".into();
    lines[3] = cells.join(",");
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let out = report_cli(&dir, &[]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("row 3") && err.contains("max_tension_n") && err.contains("4.5x"),
        "{err}"
    );
    assert!(!dir.join("report.md").exists() && !dir.join("report.json").exists());
}
