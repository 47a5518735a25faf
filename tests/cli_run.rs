//! `cablesweep run` on the embedded paper example, cut short at 0.3 s: exit code 0, every
//! output file with its columns, summary.json with the keys at top level.

use cablesweep::output::{tables, RUN_FILES};
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

fn header(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().next().unwrap_or("").to_string()
}

#[test]
fn default_scenario_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "simulation.t_end_s=0.3"])
        .args(["--set", "simulation.snapshot_times_s=[0.1, 0.3]"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "stderr: {stderr}");
    for f in RUN_FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    for (f, cols) in [
        ("timeseries.csv", tables::TIMESERIES_COLUMNS),
        ("snapshots.csv", tables::SNAPSHOT_COLUMNS),
        ("links.csv", tables::LINK_COLUMNS),
        ("events.csv", tables::EVENT_COLUMNS),
    ] {
        assert_eq!(header(&out.join(f)), cols.join(","), "{f}");
    }
    for c in [
        "t_s",
        "tension_c_n",
        "payout_c_m",
        "links_c",
        "links_p",
        "max_tension_n",
    ] {
        assert!(tables::TIMESERIES_COLUMNS.contains(&c), "{c}");
    }
    let ts = std::fs::read_to_string(out.join("timeseries.csv")).unwrap();
    // 0.3 s at an output interval of 5 ms: at least 61 grid rows.
    assert!(ts.lines().count() > 61, "{} rows", ts.lines().count());
    let snaps = std::fs::read_to_string(out.join("snapshots.csv")).unwrap();
    assert!(snaps.lines().count() > 2 * 2, "two snapshots of ≥ 2 points");

    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "status",
        "reason",
        "t_end_s",
        "payout_start_s",
        "container_empty_s",
        "payout_c_m",
        "links_c",
        "links_p",
        "max_tension_c_n",
        "t_max_tension_c_s",
        "max_tension_n",
        "arrest_impulse_n_s",
        "arrest_energy_loss_j",
        "payout_p_m",
        "min_clearance_p_m",
        "min_clearance_c_m",
        "max_tip_drift_m",
        "steps",
        "rhs_evals",
        "wall_s",
    ] {
        assert!(s.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(s["status"], "ok", "{s}");
    assert!((s["t_end_s"].as_f64().unwrap() - 0.3).abs() < 1e-9, "{s}");
    // the figures decode at their sizes (their pixels: tests/cli_outputs.rs)
    for (png, size) in [
        ("tension.png", (1200, 700)),
        ("snapshots.png", (1400, 1100)),
    ] {
        let file = std::fs::File::open(out.join(png)).unwrap();
        let reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap_or_else(|e| panic!("{png}: {e}"));
        assert_eq!(reader.info().size(), size, "{png}");
    }
}

#[test]
fn human_summary_on_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--out"])
        .arg(&out)
        .args(["--set", "simulation.t_end_s=0.1", "--backend", "cpu"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(stdout.contains("status: ok"), "{stdout}");
    assert!(stdout.contains(&out.display().to_string()), "{stdout}");
}

/// A run that fails numerically (here: the link capacity is exceeded) still writes all its
/// outputs, with status "failed" and the reason, and exits with code 3.
#[test]
fn failed_run_writes_outputs_and_exits_3() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "simulation.max_links=5"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(3), "stderr: {stderr}");
    assert!(stderr.starts_with("error: run failed: "), "{stderr}");
    for f in RUN_FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(s["status"], "failed", "{s}");
    assert!(s["reason"].as_str().unwrap().contains("max_links"), "{s}");
}

/// `cablesweep compare` runs each scenario into its own sub-directory and draws one
/// tension figure; an invalid scenario among them stops it before anything is written.
#[test]
fn compare_writes_one_figure_and_each_run() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cmp");
    let o = Command::new(BIN)
        .args(["compare", "--quiet", "--out"])
        .arg(&out)
        .arg(root.join("paper-tbar4.toml"))
        .arg(root.join("paper-tbar40.toml"))
        .args(["--set", "simulation.t_end_s=0.2"])
        .args(["--set", "simulation.snapshot_times_s=[0.2]"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(out.join("tension.png").is_file());
    for stem in ["paper-tbar4", "paper-tbar40"] {
        for f in RUN_FILES {
            assert!(out.join(stem).join(f).is_file(), "{stem}/{f} missing");
        }
    }

    let bad = dir.path().join("bad");
    let o = Command::new(BIN)
        .args(["compare", "--quiet", "--out"])
        .arg(&bad)
        .arg(root.join("paper-tbar4.toml"))
        .arg(root.join("paper-tbar40.toml"))
        .args(["--set", "platform_c.tension_limit_n=0"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!bad.exists());
}

/// Issue 22, defect 10: snapshot times after t_end were dropped without a word. They are
/// still skipped (a shortened run needs no other change) but `run` names them on stderr.
#[test]
fn snapshots_after_t_end_are_named() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--backend", "cpu", "--out"])
        .arg(&out)
        .args(["--set", "simulation.t_end_s=0.05"])
        .args(["--set", "simulation.snapshot_times_s=[0.05, 2, 4]"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains(
            "note: simulation.snapshot_times_s 2 s, 4 s after t_end_s = 0.05 s: no snapshot taken there"
        ),
        "{stderr}"
    );
    // the one at t_end is taken
    let snaps = std::fs::read_to_string(out.join("snapshots.csv")).unwrap();
    assert!(
        snaps.lines().skip(1).all(|l| l.starts_with("0.05,")),
        "{snaps}"
    );
    assert!(snaps.lines().count() > 1, "{snaps}");
}

/// Issue 22, defect 10: a clearance with no cable to measure (summary.json's null) was
/// printed as "NaN m". 0.05 s into the paper example the cable is ≈ 1 m long, inside the
/// 5 m near field of both platforms.
#[test]
fn an_unmeasured_clearance_is_said_in_words() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--backend", "cpu", "--out"])
        .arg(&out)
        .args(["--set", "simulation.t_end_s=0.05"])
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert_eq!(o.status.code(), Some(0), "{stdout}");
    assert!(!stdout.contains("NaN"), "{stdout}");
    assert!(
        stdout.contains("min clearance: P̄ n/a (no cable beyond 5 m of it along the cable), Ĉ n/a"),
        "{stdout}"
    );
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(s["min_clearance_p_m"].is_null(), "{s}");
}

/// Issue 22, defect 7: `compare a/x.toml b/x.toml` wrote both runs into `x/`, the second
/// over the first. Files sharing a stem get their parent directory in the name; the same
/// file twice is refused (exit 2, nothing written).
#[test]
fn compare_keeps_files_of_one_stem_apart() {
    let base = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-tbar4.toml"),
    )
    .unwrap();
    let dir = tempfile::tempdir().unwrap();
    for (sub, wind) in [("a", "[20.0, 0.0, 20.0]"), ("b", "[0.0, 0.0, 0.0]")] {
        std::fs::create_dir(dir.path().join(sub)).unwrap();
        let text = base.replacen(
            "vector_mps = [20.0, 0.0, 20.0]",
            &format!("vector_mps = {wind}"),
            1,
        );
        std::fs::write(dir.path().join(sub).join("x.toml"), text).unwrap();
    }
    let out = dir.path().join("cmp");
    let o = Command::new(BIN)
        .args(["compare", "--quiet", "--out"])
        .arg(&out)
        .arg(dir.path().join("a/x.toml"))
        .arg(dir.path().join("b/x.toml"))
        .args(["--set", "simulation.t_end_s=0.1"])
        .args(["--set", "simulation.snapshot_times_s=[]"])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let limit = |sub: &str| {
        let text = std::fs::read_to_string(out.join(sub).join("summary.json")).unwrap();
        serde_json::from_str::<serde_json::Value>(&text).unwrap()
    };
    // each run in its own directory, with its own wind (the paper's, still air)
    assert!(out.join("a-x").is_dir() && out.join("b-x").is_dir());
    assert!(!out.join("x").exists());
    let (a, b) = (limit("a-x"), limit("b-x"));
    assert_ne!(a["max_tension_c_n"], b["max_tension_c_n"], "{a} {b}");

    let twice = dir.path().join("twice");
    let o = Command::new(BIN)
        .args(["compare", "--quiet", "--out"])
        .arg(&twice)
        .arg(dir.path().join("a/x.toml"))
        .arg(dir.path().join("a/../a/x.toml"))
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("is given twice"), "{stderr}");
    assert!(!twice.exists());
}
