//! The sweep command line through the binary: one meaning per argument (issue 9, item 4).

mod sweep_common;
use std::process::Command;

fn cablesweep(args: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_cablesweep"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Old code: `run --set environment.wind.speed_mps=2` on the paper scenario (whose wind is a
/// vector) exited 2, while a sweep accepted the same path.
#[test]
fn run_set_accepts_the_paths_a_sweep_accepts() {
    let (code, err) = cablesweep(&["run", "--check", "--set", "environment.wind.speed_mps=2"]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = cablesweep(&[
        "run",
        "--check",
        "--set",
        "environment.wind.azimuth_deg=90",
        "--set",
        "environment.wind.speed_mps=3",
    ]);
    assert_eq!(code, 0, "{err}");
}

/// Old code: `--threads 0` silently ran one thread; `--shard auto` did not exist.
#[test]
fn bad_arguments_exit_2_before_anything_is_written() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("s.sweep.toml");
    std::fs::write(
        &sweep,
        sweep_common::sweep_text("samples = 2", sweep_common::random_params()),
    )
    .unwrap();
    let out = tmp.path().join("out");
    let s = sweep.to_str().unwrap();
    let o = out.to_str().unwrap();
    for (args, needle) in [
        (vec!["--threads", "0"], "--threads"),
        (vec!["--shard", "auto"], "--shard"),
        (vec!["--shard", "2/2"], "--shard"),
        (vec!["--samples", "3"], "--samples"),
    ] {
        let mut all = vec!["sweep", s, "--out", o, "--backend", "cpu", "--quiet"];
        all.extend(args.iter());
        let (code, err) = cablesweep(&all);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
