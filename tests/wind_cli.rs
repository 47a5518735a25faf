//! The wind's scenario fields and the `cablesweep wind` command: bad input exits 2 naming the
//! field and writes nothing (for `run` and for `wind`); the command writes the field itself.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

const TURB: &str = "environment.wind.turbulence";

fn paper_path() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-tbar4.toml")
}

/// Asserts exit code 2, one line naming `field`, no panic, and that `written` does not exist.
fn assert_invalid(o: std::process::Output, field: &str, written: &Path) {
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    let expected = format!("error: invalid scenario field `{field}`: ");
    assert!(
        stderr.starts_with(&expected),
        "expected {expected:?}…, got {stderr:?}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!written.exists(), "{} was written", written.display());
}

/// `run` and `wind` with one `--set`, both rejected naming `field`.
fn assert_rejected(set: &str, field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", set])
        .output()
        .unwrap();
    assert_invalid(o, field, &out);
    let csv = dir.path().join("wind.csv");
    let o = Command::new(BIN)
        .arg("wind")
        .arg(paper_path())
        .args(["--point", "0,0,0", "--dt", "0.1", "--t-end", "1", "--out"])
        .arg(&csv)
        .args(["--set", set])
        .output()
        .unwrap();
    assert_invalid(o, field, &csv);
}

fn turbulence(sigma: &str, l: &str, model: &str) -> String {
    format!("{TURB}={{ model = \"{model}\", sigma_mps = {sigma}, length_scale_m = {l}, seed = 3 }}")
}

#[test]
fn bad_turbulence_is_rejected_naming_the_field() {
    assert_rejected(
        &turbulence("[2.0, -1.0, 1.0]", "100.0", "von_karman"),
        &format!("{TURB}.sigma_mps.1"),
    );
    assert_rejected(
        &turbulence("[nan, 1.0, 1.0]", "100.0", "von_karman"),
        &format!("{TURB}.sigma_mps.0"),
    );
    assert_rejected(
        &turbulence("[2.0, 1.0, 1.0]", "0.0", "von_karman"),
        &format!("{TURB}.length_scale_m"),
    );
    assert_rejected(
        &turbulence("[2.0, 1.0, 1.0]", "-5.0", "von_karman"),
        &format!("{TURB}.length_scale_m"),
    );
    assert_rejected(
        &turbulence("[2.0, 1.0, 1.0]", "nan", "von_karman"),
        &format!("{TURB}.length_scale_m"),
    );
    assert_rejected(
        &turbulence("[2.0, 1.0, 1.0]", "100.0", "dryden_typo"),
        &format!("{TURB}.model"),
    );
    // σ as an intensity: each ≥ 0, and exactly one of the two forms
    assert_rejected(
        &format!("{TURB}={{ model = \"von_karman\", intensity = [0.15, -0.1, 0.1], length_scale_m = 100.0 }}"),
        &format!("{TURB}.intensity.1"),
    );
    assert_rejected(
        &format!("{TURB}={{ model = \"von_karman\", sigma_mps = [2.0, 1.0, 1.0], intensity = [0.15, 0.1, 0.1], length_scale_m = 100.0 }}"),
        &format!("{TURB}.intensity"),
    );
    assert_rejected(
        &format!("{TURB}={{ model = \"von_karman\", length_scale_m = 100.0 }}"),
        &format!("{TURB}.sigma_mps"),
    );
    // turbulence needs a mean wind to carry it
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "environment.wind.vector_mps=[0.0, 0.0, 0.0]"])
        .args([
            "--set",
            &turbulence("[2.0, 1.0, 1.0]", "100.0", "von_karman"),
        ])
        .output()
        .unwrap();
    assert_invalid(o, TURB, &out);
}

#[test]
fn bad_profiles_and_gusts_are_rejected_naming_the_field() {
    assert_rejected(
        "environment.wind.profile={ law = \"power\", exponent = 0.14, ground_height_m = -50.0 }",
        "environment.wind.profile.reference_height_m",
    );
    assert_rejected(
        "environment.wind.profile={ law = \"log\", reference_height_m = 0.0, ground_height_m = -50.0 }",
        "environment.wind.profile.roughness_length_m",
    );
    assert_rejected(
        "environment.wind.profile={ law = \"cubic\", exponent = 0.14, reference_height_m = 0.0, ground_height_m = -50.0 }",
        "environment.wind.profile.law",
    );
    assert_rejected(
        "environment.wind.gusts=[{ shape = \"one_minus_cosine\", amplitude_mps = [5.0, 0.0, 0.0], length_m = 0.0 }]",
        "environment.wind.gusts.0.length_m",
    );
    assert_rejected(
        "environment.wind.gusts=[{ shape = \"one_minus_cosine\", amplitude_mps = [5.0, nan, 0.0], length_m = 30.0 }]",
        "environment.wind.gusts.0.amplitude_mps.1",
    );
}

#[test]
fn the_wind_command_writes_the_field_at_every_point_and_time() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("wind.csv");
    // a gust only: its values are known in closed form. Mean (20, 0, 20): U = 20√2 along
    // e1 = (1, 0, 1)/√2; amplitude 4 along e1; front at x = 0 at t = 0.5 s; ℓ = 56.57 m.
    let o = Command::new(BIN)
        .arg("wind")
        .arg(paper_path())
        .args(["--point", "0,0,0", "--point", "10,5,-10"])
        .args(["--dt", "0.25", "--t-end", "2", "--out"])
        .arg(&csv)
        .args([
            "--set",
            "environment.wind.gusts=[{ shape = \"one_minus_cosine\", amplitude_mps = [4.0, 0.0, 0.0], length_m = 56.568542494923804, start_s = 0.5 }]",
        ])
        .output()
        .unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("t_s,point,u_mps,v_mps,w_mps"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 9 * 2, "t = 0, 0.25, …, 2 at two points");
    let u = 20.0 * 2f64.sqrt();
    for r in &rows {
        let (t, p) = (r[0], r[1] as usize);
        // point 1's e1·x = (10 − 10)/√2 = 0: both points see the gust at the same time
        assert!(p < 2);
        let xi = u * (t - 0.5);
        let ell = 56.568542494923804;
        let shape = if xi > 0.0 && xi < ell {
            0.5 * (1.0 - (std::f64::consts::TAU * xi / ell).cos())
        } else {
            0.0
        };
        let along = 4.0 * shape / 2f64.sqrt();
        // 1e-12 m/s: the same formula up to rounding in a different order
        assert!((r[2] - (20.0 + along)).abs() < 1e-12, "{r:?}");
        assert!(r[3].abs() < 1e-12, "{r:?}");
        assert!((r[4] - (20.0 + along)).abs() < 1e-12, "{r:?}");
    }
    // the peak: ξ = ℓ/2 at t = 0.5 + 1 s (ℓ/(2U) = 1 s)
    let peak = rows.iter().find(|r| r[0] == 1.5 && r[1] == 0.0).unwrap();
    assert!((peak[2] - (20.0 + 4.0 / 2f64.sqrt())).abs() < 1e-12);
}
