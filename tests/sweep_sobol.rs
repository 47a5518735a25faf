//! Sobol sensitivity indices: `design = "saltelli"` writes SALib's row order, `report` writes
//! `sensitivity.csv`/`.png` whose intervals hold the Ishigami function's known indices, and
//! the design is deterministic over threads, shards and resume.

mod sweep_common;
use cablesweep::sweep::backend::analytic::AnalyticBackend;
use cablesweep::sweep::run::merge::merge;
use cablesweep::sweep::{run_sweep, Shard, SweepOptions, SweepSpec};
use std::collections::HashMap;
use std::path::Path;
use sweep_common::*;

fn ishigami(n: u64, second_order: bool) -> String {
    let x = |name: &str| {
        format!(
            "[[parameter]]\npath = \"{name}\"\ndistribution = \"uniform\"\nmin = -3.141592653589793\nmax = 3.141592653589793\n"
        )
    };
    format!(
        "design = \"saltelli\"\nsamples = {n}\nseed = 2026\nsecond_order = {second_order}\n\
         [base]\nkind = \"analytic\"\nfunction = \"ishigami\"\n{}{}{}",
        x("x1"),
        x("x2"),
        x("x3")
    )
}

fn parse(text: &str) -> Result<SweepSpec, cablesweep::sweep::SweepError> {
    SweepSpec::from_toml_str(text, Path::new("."))
}

fn run(spec: &SweepSpec, dir: &Path, threads: usize, shard: Shard) {
    let mut o = SweepOptions::new(dir.to_path_buf());
    o.threads = Some(threads);
    o.shard = shard;
    let out = run_sweep(spec, &AnalyticBackend, &o).unwrap();
    assert!(out.complete);
}

/// sensitivity.csv as (metric, parameter) → column → value.
fn sensitivity(dir: &Path) -> HashMap<(String, String), HashMap<String, f64>> {
    let mut r = csv::Reader::from_path(dir.join("sensitivity.csv")).unwrap();
    let h: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let mut out = HashMap::new();
    for rec in r.records() {
        let rec = rec.unwrap();
        let cells = h
            .iter()
            .zip(rec.iter())
            .skip(2)
            .filter(|(_, v)| !v.is_empty())
            .map(|(k, v)| (k.clone(), v.parse::<f64>().unwrap()))
            .collect();
        out.insert((rec[0].to_string(), rec[1].to_string()), cells);
    }
    out
}

#[test]
fn ishigami_indices_lie_in_their_bootstrap_intervals() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = parse(&ishigami(4096, true)).unwrap();
    // N·(2D + 2) rows with second order, D = 3.
    assert_eq!(spec.samples, 4096 * 8);
    run(&spec, tmp.path(), 2, Shard::WHOLE);
    cablesweep::sweep::report::report(tmp.path(), &[]).unwrap();
    let s = sensitivity(tmp.path());
    // The analytic indices of Ishigami (a = 7, b = 0.1; Ishigami & Homma 1990, Sobol' 2001):
    // V = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2, S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424,
    // 0.2437), and the only interaction S13 = ST1 − S1 = 0.2437.
    let truth = [
        ("x1", 0.3139, 0.5576),
        ("x2", 0.4424, 0.4424),
        ("x3", 0.0, 0.2437),
    ];
    for (p, s1, st) in truth {
        let c = &s[&("y".to_string(), p.to_string())];
        // The issue's acceptance: each true index inside its 95 % bootstrap interval. The
        // 5e-5 is the rounding of the 4-digit true values.
        for (name, want) in [("s1", s1), ("st", st)] {
            let (lo, hi) = (c[&format!("{name}_low")], c[&format!("{name}_high")]);
            assert!(
                lo - 5e-5 <= want && want <= hi + 5e-5,
                "{name}({p}) = {want} outside [{lo}, {hi}] (estimate {})",
                c[name]
            );
            // and the interval is informative: narrower than 0.1 at N = 4096 (bootstrap
            // spread of these estimators is ≈ 0.01–0.03 here).
            assert!(hi - lo < 0.1, "{name}({p}) interval [{lo}, {hi}] too wide");
        }
    }
    for (pair, want) in [("x1:x2", 0.0), ("x1:x3", 0.2437), ("x2:x3", 0.0)] {
        let c = &s[&("y".to_string(), pair.to_string())];
        let (lo, hi) = (c["s2_low"], c["s2_high"]);
        assert!(
            lo - 5e-5 <= want && want <= hi + 5e-5,
            "S2({pair}) = {want} outside [{lo}, {hi}] (estimate {})",
            c["s2"]
        );
    }
    let md = std::fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(md.contains("Sobol sensitivity indices"));
    assert!(tmp.path().join("sensitivity.png").exists());
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(tmp.path().join("report.json")).unwrap())
            .unwrap();
    assert_eq!(json["sensitivity"]["base_samples"], 4096);
}

/// (x1, x2, x3) of every row.
fn inputs(dir: &Path) -> Vec<[f64; 3]> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            [2, 3, 4].map(|i| rec[i].parse::<f64>().unwrap())
        })
        .collect()
}

#[test]
fn rows_follow_salib_order() {
    let tmp = tempfile::tempdir().unwrap();
    for (second, block) in [(false, 5usize), (true, 8usize)] {
        let dir = tmp.path().join(format!("s{second}"));
        let spec = parse(&ishigami(16, second)).unwrap();
        assert_eq!(spec.samples, 16 * block as u64);
        run(&spec, &dir, 1, Shard::WHOLE);
        let rows = inputs(&dir);
        assert_eq!(rows.len(), 16 * block);
        for j in 0..16 {
            let r = &rows[j * block..(j + 1) * block];
            let (a, b) = (r[0], r[block - 1]);
            for i in 0..3 {
                // AB_i: A with column i from B.
                for c in 0..3 {
                    let want = if c == i { b[c] } else { a[c] };
                    assert_eq!(r[1 + i][c], want, "base {j}, AB_{i}, column {c}");
                }
                if second {
                    // BA_i: B with column i from A.
                    for c in 0..3 {
                        let want = if c == i { a[c] } else { b[c] };
                        assert_eq!(r[4 + i][c], want, "base {j}, BA_{i}, column {c}");
                    }
                }
            }
        }
        // The A points stratify like a Sobol sequence: the 16 A values of x1 fall one in
        // each sixteenth of (−π, π) (a (0, 4, 1)-net of the first dimension).
        let mut cells: Vec<usize> = (0..16)
            .map(|j| {
                (((rows[j * block][0] + std::f64::consts::PI) / std::f64::consts::TAU) * 16.0)
                    as usize
            })
            .collect();
        cells.sort();
        assert_eq!(cells, (0..16).collect::<Vec<_>>());
    }
}

#[test]
fn saltelli_is_deterministic_over_threads_shards_and_resume() {
    let tmp = tempfile::tempdir().unwrap();
    // The engine's base with the fake backend (saltelli over scenario parameters), and the
    // analytic base.
    let engine = sweep_text(
        "design = \"saltelli\"\nsamples = 9\nseed = 21\nsecond_order = true",
        random_params(),
    );
    for (name, text) in [("engine", engine), ("analytic", ishigami(13, false))] {
        let spec = parse(&text).unwrap();
        let base = tmp.path().join(name);
        let go = |dir: &str, threads: usize, shard: Shard| {
            let mut o = SweepOptions::new(base.join(dir));
            o.threads = Some(threads);
            o.shard = shard;
            if name == "engine" {
                run_sweep(&spec, &FakeBackend::new(), &o).unwrap();
            } else {
                run_sweep(&spec, &AnalyticBackend, &o).unwrap();
            }
        };
        go("t1", 1, Shard::WHOLE);
        go("t3", 3, Shard::WHOLE);
        let mut shards = Vec::new();
        for k in 0..3 {
            go(&format!("s{k}"), 2, Shard { k, n: 3 });
            shards.push(base.join(format!("s{k}")));
        }
        shards.reverse();
        merge(&shards, &base.join("merged")).unwrap();
        // A resume of a run cut after 7 rows.
        std::fs::create_dir_all(base.join("r")).unwrap();
        for f in ["manifest.json", "sweep.toml", "links.csv"] {
            std::fs::copy(base.join("t1").join(f), base.join("r").join(f)).unwrap();
        }
        let full = String::from_utf8(read(&base.join("t1/results.csv"))).unwrap();
        let cut: String = full.split_inclusive('\n').take(8).collect();
        std::fs::write(base.join("r/results.csv"), cut).unwrap();
        let mut o = SweepOptions::new(base.join("r"));
        o.resume = true;
        o.threads = Some(2);
        let out = if name == "engine" {
            run_sweep(&spec, &FakeBackend::new(), &o).unwrap()
        } else {
            run_sweep(&spec, &AnalyticBackend, &o).unwrap()
        };
        assert_eq!(out.resumed_rows, 7, "{name}");
        let reference = read(&base.join("t1/results.csv"));
        for dir in ["t3", "merged", "r"] {
            assert!(
                read(&base.join(dir).join("results.csv")) == reference,
                "{name}: {dir}/results.csv differs from t1"
            );
        }
    }
}

#[test]
fn failed_rows_make_a_metric_undefined() {
    let tmp = tempfile::tempdir().unwrap();
    // The fake fails above 45 m/s of wind: a Weibull(25, 2) speed exceeds it with
    // probability e^(−3.24) = 0.04, so among the 80 speeds of 40 base samples (A and B) some do.
    let text = sweep_text(
        "design = \"saltelli\"\nsamples = 40\nseed = 21\nsecond_order = true\n\
         [sensitivity]\nmetrics = [\"max_tension_n\"]",
        random_params(),
    );
    let spec = parse(&text).unwrap();
    let o = SweepOptions::new(tmp.path().to_path_buf());
    let out = run_sweep(&spec, &FakeBackend::new(), &o).unwrap();
    assert!(out.manifest.failed > 0, "the case needs failed rows");
    cablesweep::sweep::report::report(tmp.path(), &[]).unwrap();
    let md = std::fs::read_to_string(tmp.path().join("report.md")).unwrap();
    assert!(md.contains("Undefined:"), "{md}");
    let s = sensitivity(tmp.path());
    let key = (
        "max_tension_n".to_string(),
        "environment.wind.speed_mps".to_string(),
    );
    assert!(s[&key].is_empty(), "an undefined metric has empty cells");
}

#[test]
fn bad_saltelli_input_names_the_field() {
    let field = |text: &str| parse(text).unwrap_err().field().unwrap().to_string();
    // D = 0: only fixed parameters.
    let fixed_only = "design = \"saltelli\"\nsamples = 8\n[base]\nkind = \"analytic\"\nfunction = \"linear\"\nbeta = 1\ncoefficients = { u = 1.0 }\n[[parameter]]\npath = \"u\"\ndistribution = \"fixed\"\nvalue = 1.0\n";
    assert_eq!(field(fixed_only), "parameter");
    assert_eq!(field(&ishigami(1, false)), "samples");
    assert_eq!(
        field(&ishigami(8, false).replace("samples = 8", "samples = 0")),
        "samples"
    );
    assert_eq!(
        field(&format!(
            "{}\n[sensitivity]\nmetrics = [\"z\"]\n",
            ishigami(8, false)
        )),
        "sensitivity.metrics.0"
    );
    assert_eq!(
        field(&format!(
            "{}\n[sensitivity]\nconfidence = 1.5\n",
            ishigami(8, false)
        )),
        "sensitivity.confidence"
    );
    assert_eq!(
        field(&ishigami(8, false).replace("saltelli", "monte-carlo")),
        "second_order"
    );
    // --samples cuts whole base samples only (5 rows each without second order).
    let spec = parse(&ishigami(8, false)).unwrap();
    assert!(spec.clone().with_samples(20).is_ok());
    assert_eq!(
        spec.with_samples(21).unwrap_err().field().unwrap(),
        "samples"
    );
}
