//! Bad scenarios given to `cablesweep run`: each exits with code 2, prints one line
//! `error: invalid scenario field `<field>`: <reason>` on stderr (no panic, no backtrace), and
//! writes nothing (the output directory is not created). None of these needs `simulate`:
//! the CLI validates the scenario and builds the model before it creates the directory.

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

fn paper_toml() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper-tbar4.toml");
    std::fs::read_to_string(path).unwrap()
}

/// Runs `cablesweep run --out <tmp>/out <args>` and returns (exit code, stderr, out dir).
fn run(dir: &Path, args: &[&str]) -> (Option<i32>, String, PathBuf) {
    let out = dir.join("out");
    let o = Command::new(BIN)
        .arg("run")
        .arg("--out")
        .arg(&out)
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap();
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        out,
    )
}

/// Asserts exit code 2, one clear line naming `field`, no panic, nothing written.
fn assert_rejected(args: &[&str], field: &str) {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, out) = run(dir.path(), args);
    assert_eq!(code, Some(2), "args {args:?}: stderr: {stderr}");
    let expected = format!("error: invalid scenario field `{field}`: ");
    assert!(
        stderr.starts_with(&expected),
        "args {args:?}: expected {expected:?}…, got {stderr:?}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "one line: {stderr:?}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!stderr.contains("backtrace"), "{stderr}");
    assert!(!out.exists(), "args {args:?}: the output dir was created");
}

/// The paper example with one line replaced, written to a file; rejected naming `field`.
fn assert_file_rejected(from: &str, to: &str, field: &str) {
    let text = paper_toml();
    assert!(text.contains(from), "the paper example has no {from:?}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(&path, text.replacen(from, to, 1)).unwrap();
    assert_rejected(&[path.to_str().unwrap()], field);
}

#[test]
fn negative_and_zero_lengths() {
    assert_rejected(&["--set", "cable.diameter_m=0"], "cable.diameter_m");
    assert_rejected(
        &["--set", "initial_cable.length_m=0"],
        "initial_cable.length_m",
    );
    assert_rejected(
        &["--set", "initial_cable.length_m=-1"],
        "initial_cable.length_m",
    );
    assert_rejected(
        &["--set", "platform_p.link_schedule.1.length_m=-4"],
        "platform_p.link_schedule.1.length_m",
    );
    assert_rejected(
        &["--set", "platform_c.split_length_m=0"],
        "platform_c.split_length_m",
    );
    assert_rejected(
        &["--set", "platform_c.container_m=-60"],
        "platform_c.container_m",
    );
    assert_rejected(&["--set", "simulation.t_end_s=0"], "simulation.t_end_s");
    assert_file_rejected(
        "linear_density_kg_m = 2.8e-4",
        "linear_density_kg_m = -2.8e-4",
        "cable.linear_density_kg_m",
    );
}

#[test]
fn nan_and_infinite_values() {
    assert_rejected(&["--set", "cable.diameter_m=nan"], "cable.diameter_m");
    assert_rejected(&["--set", "cable.drag_normal=inf"], "cable.drag_normal");
    assert_rejected(
        &["--set", "environment.wind.vector_mps=[20, nan, 20]"],
        "environment.wind.vector_mps.1",
    );
    assert_rejected(
        &["--set", "platform_c.tension_limit_n=-inf"],
        "platform_c.tension_limit_n",
    );
    assert_file_rejected(
        "gravity_mps2 = 9.81",
        "gravity_mps2 = nan",
        "environment.gravity_mps2",
    );
    assert_file_rejected("t_end_s = 4.0", "t_end_s = inf", "simulation.t_end_s");
}

#[test]
fn unknown_keys() {
    assert_file_rejected(
        "drag_normal = 1.2",
        "drag_normal = 1.2\ncolour = \"red\"",
        "cable.colour",
    );
    assert_file_rejected("[tip]", "[tpi]", "tpi");
    assert_rejected(
        &["--set", "platform_c.tension_limit=40"],
        "platform_c.tension_limit",
    );
    assert_rejected(
        &["--set", "platform_p.link_schedule.0.lenght_m=1"],
        "platform_p.link_schedule.0.lenght_m",
    );
    assert_rejected(&["--set", "tip.condition=sideways"], "tip.condition");
}

#[test]
fn bad_set_paths_and_values() {
    assert_rejected(
        &["--set", "platform_p.link_schedule.7.length_m=1"],
        "platform_p.link_schedule.7",
    );
    assert_rejected(
        &["--set", "platform_p.link_schedule.first.length_m=1"],
        "platform_p.link_schedule.first",
    );
    assert_rejected(&["--set", "cable.diameter_m=thick"], "cable.diameter_m");
    assert_rejected(&["--set", "cable.diameter_m.x=1"], "cable.diameter_m.x");
}

#[test]
fn set_without_equals_is_a_usage_error() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, out) = run(dir.path(), &["--set", "cable.diameter_m"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(stderr.starts_with("error: invalid --set"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn tension_limit_not_positive() {
    assert_rejected(
        &["--set", "platform_c.tension_limit_n=0"],
        "platform_c.tension_limit_n",
    );
    assert_rejected(
        &["--set", "platform_c.tension_limit_n=-4"],
        "platform_c.tension_limit_n",
    );
}

#[test]
fn inconsistent_initial_geometry() {
    // The polyline's first point must be Ĉ(0) = (0, 0, 0) on the paper's orbit.
    assert_rejected(
        &[
            "--set",
            "initial_cable={ kind = \"polyline\", points_m = [[1, 0, 0], [2, 0, 0]] }",
        ],
        "initial_cable.points_m.0",
    );
    // The tip (last point) must start on TP when it slides on TP.
    assert_rejected(
        &[
            "--set",
            "initial_cable={ kind = \"polyline\", points_m = [[0, 0, 0], [0, 5, 0]], velocities_mps = [[0, -4, 0], [0, -4, 0]] }",
        ],
        "initial_cable.points_m",
    );
    // Rods are inextensible: the velocities may not stretch a link.
    assert_rejected(
        &[
            "--set",
            "initial_cable={ kind = \"polyline\", points_m = [[0, 0, 0], [0, 0, 1]], velocities_mps = [[0, -4, 0], [0, -4, 5]] }",
            "--set",
            "tip.condition=\"free\"",
        ],
        "initial_cable.velocities_mps.1",
    );
}

#[test]
fn spline_shorter_than_the_mission() {
    // TP as a spline 20 m long, while P̄ travels 350 m in 4 s.
    assert_rejected(
        &[
            "--set",
            "platform_p.track={ kind = \"spline\", waypoints_m = [[0, 0, 0], [10, 0, 0], [20, 1, 0]] }",
        ],
        "platform_p.track.waypoints_m",
    );
    // Ĉ's path as a spline in time covering 1 s of the 4 s mission.
    assert_rejected(
        &[
            "--set",
            "platform_c.path={ kind = \"spline\", t_s = [0, 1], points_m = [[0, 0, 0], [1, 0, 0]] }",
        ],
        "platform_c.path.t_s",
    );
}

#[test]
fn syntax_error_names_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.toml");
    std::fs::write(
        &path,
        paper_toml().replacen("diameter_m = 5.0e-4", "diameter_m = 5.0e-4 +", 1),
    )
    .unwrap();
    let (code, stderr, out) = run(dir.path(), &[path.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: invalid scenario field `cable.diameter_m`"),
        "{stderr}"
    );
    assert!(stderr.contains("line "), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn missing_scenario_file_is_an_io_error() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    let (code, stderr, out) = run(dir.path(), &[missing.to_str().unwrap()]);
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.starts_with("error: cannot read"), "{stderr}");
    assert!(!out.exists());
}

/// `--backend gpu` without an adapter (this build has only the Vulkan backend of wgpu, so
/// `WGPU_BACKEND=gl` leaves none): exit code 1, one line naming the fix, nothing written.
#[test]
fn gpu_backend_without_an_adapter() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = Command::new(BIN)
        .args(["run", "--backend", "gpu", "--out"])
        .arg(&out)
        .env("WGPU_BACKEND", "gl")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.starts_with("error: --backend gpu: no GPU adapter"),
        "{stderr}"
    );
    assert!(stderr.contains("mesa-vulkan-drivers"), "{stderr}");
    assert!(stderr.contains("--backend cpu"), "{stderr}");
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn bad_flag_values_are_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        &["--solver", "fast"][..],
        &["--backend", "tpu"],
        &["--precision", "f16"],
    ] {
        let (code, _, out) = run(dir.path(), args);
        assert_eq!(code, Some(2), "{args:?}");
        assert!(!out.exists());
    }
}

/// The `--set` examples of docs/scenario.md and the shipped scenarios are valid (`--check`
/// validates and builds the model without writing anything).
#[test]
fn documented_examples_are_valid() {
    let dir = tempfile::tempdir().unwrap();
    let sets: &[&[&str]] = &[
        &["--set", "platform_c.tension_limit_n=40"],
        &["--set", "environment.wind.vector_mps=[20,0,0]"],
        &[
            "--set",
            "environment.wind={ speed_mps = 28.28, azimuth_deg = 45, elevation_deg = 0 }",
        ],
        &[
            "--set",
            "events.disconnect_p_s=3",
            "--set",
            "events.disconnect_c_s=3",
        ],
        &[
            "--set",
            "platform_c.container_m=77",
            "--set",
            "simulation.solver=stable",
        ],
        &["--set", "platform_p.link_schedule.1.length_m=2"],
    ];
    for args in sets {
        let mut a = vec!["--check"];
        a.extend_from_slice(args);
        let (code, stderr, out) = run(dir.path(), &a);
        assert_eq!(code, Some(0), "{args:?}: {stderr}");
        assert!(!out.exists());
    }
    let scenarios = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios");
    for entry in std::fs::read_dir(scenarios).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        // Sweep specs (`*.sweep.toml`) live beside the scenarios but are not scenarios.
        if !name.ends_with(".toml") || name.ends_with(".sweep.toml") {
            continue;
        }
        let (code, stderr, _) = run(dir.path(), &["--check", path.to_str().unwrap()]);
        assert_eq!(code, Some(0), "{}: {stderr}", path.display());
    }
}

#[test]
fn bad_axial_stiffness() {
    // EA is optional; present, it must be finite and > 0
    for bad in ["0", "-900", "nan", "inf", "-inf"] {
        let arg = format!("cable.axial_stiffness_n={bad}");
        assert_rejected(&["--set", &arg], "cable.axial_stiffness_n");
    }
    assert_file_rejected(
        "drag_tangential = 0.01",
        "drag_tangential = 0.01\naxial_stiffness_n = -1.0",
        "cable.axial_stiffness_n",
    );
}

/// Issue 22, defect 1: the output grid (t_end / output_interval + 1 rows) was built up front,
/// so `t_end_s = 1e9` took gigabytes before running. Beyond 1 000 000 rows it is refused,
/// naming the field, before anything is allocated. The binary runs under a 2 GB address-space
/// limit: the old code aborts there (an allocation failure, not exit 2) instead of eating the
/// machine's memory, and the new one exits 2 at once.
#[test]
fn an_output_grid_beyond_the_row_limit_is_refused() {
    for set in [
        "simulation.t_end_s=1e9",
        "simulation.t_end_s=1e6",
        "simulation.output_interval_s=1e-9",
    ] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let o = Command::new("sh")
            .arg("-c")
            .arg(format!(
                "ulimit -v 2000000; exec \"$0\" run --quiet --out \"$1\" --set {set}"
            ))
            .arg(BIN)
            .arg(&out)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{set}: {stderr}");
        assert!(
            stderr.starts_with("error: invalid scenario field `simulation.output_interval_s`: "),
            "{set}: {stderr}"
        );
        assert!(stderr.contains("1000000"), "the limit is stated: {stderr}");
        assert!(!out.exists(), "{set}: the output dir was created");
    }
    // 4 s / 5 µs + 1 = 800 001 rows: within the limit (checked, not run)
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, _) = run(
        dir.path(),
        &["--check", "--set", "simulation.output_interval_s=5e-6"],
    );
    assert_eq!(code, Some(0), "{stderr}");
}

/// Issue 22, defect 6: P̄ moves ahead along increasing s (docs/scenario.md); a negative
/// release rate ran P̄ backwards through 328 links to 7.5 kN with status ok.
#[test]
fn a_negative_release_rate_is_refused() {
    assert_rejected(
        &[
            "--set",
            "platform_p.release_rate_mps={ t_s = [0, 1], value = [0, -100] }",
        ],
        "platform_p.release_rate_mps.value.1",
    );
    assert_file_rejected(
        "value = [0.0, 100.0]",
        "value = [-5.0, 100.0]",
        "platform_p.release_rate_mps.value.0",
    );
    // zero is a rate (the paper starts from rest)
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, _) = run(
        dir.path(),
        &[
            "--check",
            "--set",
            "platform_p.release_rate_mps={ t_s = [0, 1], value = [0, 0] }",
        ],
    );
    assert_eq!(code, Some(0), "{stderr}");
}

/// Issue 22, defect 9: a Ĉ path through 1 000 m in 1 ms failed at run time as "link capacity
/// exceeded" (exit 3). It is refused before the run, naming the path and its speed.
#[test]
fn a_path_faster_than_sound_is_refused_naming_the_speed() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, out) = run(
        dir.path(),
        &[
            "--set",
            "platform_c.path={ kind = \"spline\", t_s = [0, 1, 1.001, 4], points_m = [[0, 0, 0], [0, -4, 0], [1000, -4, 0], [1000, -16, 0]] }",
        ],
    );
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: invalid scenario field `platform_c.path`: Ĉ moves at "),
        "{stderr}"
    );
    assert!(
        stderr.contains(" m/s at t = 1.0"),
        "the speed and when: {stderr}"
    );
    assert!(!stderr.contains("link capacity"), "{stderr}");
    assert!(!out.exists());
    // the paper's orbit peaks near 98 m/s: accepted
    let (code, stderr, _) = run(dir.path(), &["--check"]);
    assert_eq!(code, Some(0), "{stderr}");
}

/// Issue 22, defect 10: an integer beyond 64 bits in `--set` became the string
/// "99999999999999999999" and failed as a type mismatch; it is refused as a number TOML
/// cannot hold, naming the field.
#[test]
fn an_oversized_number_in_set_is_named_as_such() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, out) = run(
        dir.path(),
        &["--set", "simulation.max_links=99999999999999999999"],
    );
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: invalid scenario field `simulation.max_links`: `99999999999999999999` is not a number TOML can hold"),
        "{stderr}"
    );
    assert!(!out.exists());
    // words are still strings: the solver's name
    let (code, stderr, _) = run(
        dir.path(),
        &["--check", "--set", "simulation.solver=stable"],
    );
    assert_eq!(code, Some(0), "{stderr}");
}

/// Issue 22, defect 12: a polyline's default velocities (all at rest) can never start with the
/// paper's Ĉ, which moves at t = 0; the error says the field is required, not that its first
/// (absent) entry is wrong.
#[test]
fn a_polyline_without_velocities_under_a_moving_c_says_they_are_required() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stderr, _) = run(
        dir.path(),
        &[
            "--set",
            "initial_cable={ kind = \"polyline\", points_m = [[0, 0, 0], [0, 0, 1]] }",
        ],
    );
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.starts_with(
            "error: invalid scenario field `initial_cable.velocities_mps`: is required here"
        ),
        "{stderr}"
    );
}

/// Issue 22, defect 10: a file that is no TOML at all (prose with an `=` in it) had its words
/// reported as a field: "invalid scenario field `This is some text`". It is "not valid TOML",
/// with the line, and no field.
#[test]
fn text_that_is_not_toml_is_not_labelled_as_a_field() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("notes.md");
    std::fs::write(&path, "# Notes\nThis is some text = yes\n").unwrap();
    let (code, stderr, out) = run(dir.path(), &[path.to_str().unwrap()]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.starts_with("error: invalid scenario: not valid TOML: "),
        "{stderr}"
    );
    assert!(stderr.contains("line 2"), "{stderr}");
    assert!(!out.exists());
}
