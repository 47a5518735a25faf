//! `design = "importance"` through the sweep machinery (issue 21 item 4): FORM then
//! importance sampling on the analytic base y = (u1 + u2 + u3)/√3 of three standard normals,
//! P(y > 3.5) = Φ(−3.5); unsharded, sharded (at once, merged), resumed from a cut and
//! stopped on a target CoV, the files byte for byte; bad `[importance]` input exits 2 naming
//! the field.

use cablesweep::sweep::estimate::subset::phi;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const SWEEP: &str = r#"
design = "importance"
seed = 5
[base]
kind = "analytic"
function = "linear"
beta = 0.0
coefficients = { u1 = -1.0, u2 = -1.0, u3 = -1.0 }
[importance]
metric = "y"
threshold = 3.5
samples = 1000
[[parameter]]
path = "u1"
distribution = "normal"
mean = 0.0
std = 1.0
[[parameter]]
path = "u2"
distribution = "normal"
mean = 0.0
std = 1.0
[[parameter]]
path = "u3"
distribution = "normal"
mean = 0.0
std = 1.0
"#;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_cablesweep"))
}

fn ok(o: Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("is.sweep.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn sweep(file: &Path, out: &Path, args: &[&str]) -> Command {
    let mut c = bin();
    c.arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .arg("--quiet")
        .args(args);
    c
}

fn report(dir: &Path) -> serde_json::Value {
    ok(bin().arg("report").arg(dir).output().unwrap());
    serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap()
}

fn same(a: &Path, b: &Path, what: &str) {
    for f in ["results.csv", "results.parquet", "report.json", "report.md"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{what}: {f} differs from the unsharded run's"
        );
    }
}

#[test]
fn importance_sweep_estimates_phi_and_shards_resume_and_stop_identically() {
    let tmp = tempfile::tempdir().unwrap();
    let f = file(tmp.path(), SWEEP);
    let whole = tmp.path().join("whole");
    ok(sweep(&f, &whole, &["--threads", "2"]).output().unwrap());
    let rep = report(&whole);
    let e = &rep["estimate"];
    let (p, cov) = (e["p_f"].as_f64().unwrap(), e["cov"].as_f64().unwrap());
    // FORM is exact on a linear limit state (forward differences of a linear function):
    // β = 3.5 to rounding; then 1000 samples give CoV ≈ 0.06 (module comment's formula:
    // e^{β²}Φ(−2β)/Φ(−β)² − 1 = 3.4 per sample), and P̂ within 3 of them of Φ(−3.5).
    assert!((e["beta_form"].as_f64().unwrap() - 3.5).abs() < 1e-9);
    assert!((0.04..0.08).contains(&cov), "CoV {cov}");
    assert!(
        (p - phi(-3.5)).abs() < 3.0 * cov * p,
        "{p} vs {}",
        phi(-3.5)
    );
    assert_eq!(e["runs"].as_u64().unwrap(), 1008);
    let md = std::fs::read_to_string(whole.join("report.md")).unwrap();
    assert!(
        md.contains("Importance sampling") && md.contains("| u1 |"),
        "{md}"
    );

    // Two shards at once, merged: the unsharded files.
    let par = tmp.path().join("par");
    std::fs::create_dir(&par).unwrap();
    let kids: Vec<_> = (0..2)
        .map(|k| {
            sweep(
                &f,
                &par.join(format!("shard-{k}")),
                &["--shard", &format!("{k}/2")],
            )
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap()
        })
        .collect();
    for k in kids {
        ok(k.wait_with_output().unwrap());
    }
    let all = par.join("all");
    ok(bin()
        .arg("merge")
        .arg(par.join("shard-0"))
        .arg(par.join("shard-1"))
        .arg("--out")
        .arg(&all)
        .output()
        .unwrap());
    report(&all);
    same(&whole, &all, "2 shards at once");

    // A cut file resumed: the same bytes.
    let full = std::fs::read(whole.join("results.csv")).unwrap();
    let cut = tmp.path().join("cut");
    ok(sweep(&f, &cut, &[]).output().unwrap());
    std::fs::write(cut.join("results.csv"), &full[..full.len() * 2 / 3 + 3]).unwrap();
    ok(sweep(&f, &cut, &["--resume"]).output().unwrap());
    report(&cut);
    same(&whole, &cut, "resumed");

    // A target CoV: stopped after the first round of 250 at or below it, the rows a prefix
    // of the full run's, and the report replays the same stop.
    let stop = tmp.path().join("stop");
    let msg = ok(sweep(&f, &stop, &["--target-cov", "0.1"]).output().unwrap());
    let rep = report(&stop);
    let e = &rep["estimate"];
    assert!(e["stopped_on_target"].as_bool().unwrap(), "{msg}");
    assert!(e["cov"].as_f64().unwrap() <= 0.1);
    let n = e["samples"].as_u64().unwrap();
    assert!(n < 1000 && n.is_multiple_of(250), "{n} samples");
    let rows = std::fs::read(stop.join("results.csv")).unwrap();
    assert!(
        full.starts_with(&rows),
        "the stopped rows are a prefix of the full run's"
    );
    // `--target` may repeat the design's event but not change it.
    let o = sweep(
        &f,
        &tmp.path().join("bad"),
        &["--target-cov", "0.1", "--target", "y>3"],
    )
    .output()
    .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("`--target`"));
}

#[test]
fn bad_importance_input_exits_2_naming_the_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let cases: Vec<(String, &str)> = vec![
        (
            SWEEP.replace("samples = 1000", "samples = 0"),
            "importance.samples",
        ),
        (SWEEP.replace("samples = 1000\n", ""), "importance.samples"),
        (
            SWEEP.replace("threshold = 3.5", "threshold = nan"),
            "importance.threshold",
        ),
        (
            SWEEP.replace("metric = \"y\"", "metric = \"z\""),
            "importance.metric",
        ),
        (
            SWEEP.replace("metric = \"y\"", "metric = \"level\""),
            "importance.metric",
        ),
        (
            SWEEP.replace("samples = 1000", "samples = 1000\nform_step = -0.1"),
            "importance.form_step",
        ),
        (
            SWEEP.replace("samples = 1000", "samples = 1000\nmax_form_iterations = 0"),
            "importance.max_form_iterations",
        ),
        (
            SWEEP.replace("samples = 1000", "samples = 1000\nwobble = 1"),
            "importance.wobble",
        ),
        (
            SWEEP.replace(
                "design = \"importance\"",
                "design = \"importance\"\nsamples = 9",
            ),
            "samples",
        ),
        (
            SWEEP.replace(
                "design = \"importance\"",
                "design = \"monte-carlo\"\nsamples = 9",
            ),
            "importance",
        ),
        (
            // A [subset] table in an importance sweep: refused before [importance] is missed.
            SWEEP.replace("[importance]", "[subset]"),
            "subset",
        ),
    ];
    for (i, (text, field)) in cases.iter().enumerate() {
        let f = tmp.path().join(format!("s{i}.toml"));
        std::fs::write(&f, text).unwrap();
        let out = tmp.path().join(format!("o{i}"));
        let o = sweep(&f, &out, &[]).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(&format!("`{field}`")), "case {i}: {err}");
        assert_eq!(err.lines().count(), 1, "case {i}: {err}");
        assert!(!out.exists(), "case {i} wrote {}", out.display());
    }
}
