//! Resume: a sweep killed with SIGKILL part-way and resumed gives a byte-identical
//! results.csv. The child is this test binary itself (running the ignored test
//! `child_sweep_process`), so the test needs no subcommand wiring; `resume_after_sigkill_bin`
//! does the same through `cablesweep sweep SWEEP.toml --out DIR` when the binary has it.

mod sweep_common;
use cablesweep::sweep::{run_sweep, SweepOptions};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use sweep_common::*;

const SAMPLES: u64 = 400;

fn the_sweep() -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        &format!("samples = {SAMPLES}\nseed = 99"),
        random_params(),
    ))
}

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path)
        .map(|t| t.matches('\n').count().saturating_sub(1))
        .unwrap_or(0)
}

/// The child: runs the sweep slowly (5 ms per deployment on 2 threads, ~1 s in all) into
/// $SWEEP_CHILD_OUT. Ignored, and a no-op without the variable.
#[test]
#[ignore]
fn child_sweep_process() {
    let Ok(out) = std::env::var("SWEEP_CHILD_OUT") else {
        return;
    };
    let backend = FakeBackend {
        delay: Duration::from_millis(5),
        batch: 1,
    };
    let mut o = SweepOptions::new(out);
    o.threads = Some(2);
    run_sweep(&the_sweep(), &backend, &o).unwrap();
}

#[test]
fn resume_after_sigkill() {
    let tmp = tempfile::tempdir().unwrap();
    let killed = tmp.path().join("killed");
    let mut child = Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "child_sweep_process",
            "--ignored",
            "--nocapture",
            "--test-threads",
            "1",
        ])
        .env("SWEEP_CHILD_OUT", &killed)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let csv = killed.join("results.csv");
    let t0 = Instant::now();
    while rows(&csv) < 60 {
        assert!(
            t0.elapsed() < Duration::from_secs(60),
            "child made no progress"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "child ended before it was killed"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().unwrap(); // SIGKILL
    child.wait().unwrap();
    let partial = rows(&csv);
    assert!(
        partial < SAMPLES as usize,
        "killed after completion ({partial} rows)"
    );
    let m = cablesweep::sweep::store::results::Manifest::read(&killed).unwrap();
    assert!(!m.complete);
    // A torn last line (as a kill in mid-write could leave) is dropped on resume.
    use std::io::Write;
    std::fs::OpenOptions::new()
        .append(true)
        .open(&csv)
        .unwrap()
        .write_all(format!("{partial},123,4.5").as_bytes())
        .unwrap();

    let mut o = SweepOptions::new(&killed);
    o.resume = true;
    o.threads = Some(2);
    let resumed = run_sweep(&the_sweep(), &FakeBackend::new(), &o).unwrap();
    assert!(resumed.complete);
    assert_eq!(resumed.resumed_rows as usize, partial);
    assert_eq!(resumed.manifest.runs, 2);

    let clean = tmp.path().join("clean");
    run_sweep(
        &the_sweep(),
        &FakeBackend::new(),
        &SweepOptions::new(&clean),
    )
    .unwrap();
    assert!(
        read(&csv) == read(&clean.join("results.csv")),
        "resumed results.csv differs"
    );
    assert_eq!(
        (
            resumed.manifest.ok,
            resumed.manifest.failed,
            resumed.manifest.invalid
        ),
        {
            let c = cablesweep::sweep::store::results::Manifest::read(&clean).unwrap();
            (c.ok, c.failed, c.invalid)
        }
    );
}

/// The same through the binary, on the real engine.
#[test]
fn resume_after_sigkill_bin() {
    let bin = env!("CARGO_BIN_EXE_cablesweep");
    let help = Command::new(bin)
        .args(["sweep", "--help"])
        .output()
        .unwrap();
    // `sweep` is wired: a help text without --resume is a regression, not a skip
    assert!(
        String::from_utf8_lossy(&help.stdout).contains("--resume"),
        "`cablesweep sweep --help` lacks --resume: {}",
        String::from_utf8_lossy(&help.stdout)
    );
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("tiny.sweep.toml");
    std::fs::write(&sweep, tiny_real_sweep()).unwrap();
    let killed = tmp.path().join("killed");
    let mut child = Command::new(bin)
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&killed)
        .args(["--threads", "1", "--quiet"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let csv = killed.join("results.csv");
    let t0 = Instant::now();
    while rows(&csv) < 3 {
        assert!(
            t0.elapsed() < Duration::from_secs(300),
            "child made no progress"
        );
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    let _ = child.kill(); // SIGKILL
    child.wait().unwrap();
    let partial = rows(&csv);
    assert!(partial < 30, "the child finished before it was killed");
    let status = Command::new(bin)
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&killed)
        .args(["--resume", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());
    let clean = tmp.path().join("clean");
    let status = Command::new(bin)
        .arg("sweep")
        .arg(&sweep)
        .arg("--out")
        .arg(&clean)
        .args(["--threads", "2", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());
    assert!(
        read(&csv) == read(&clean.join("results.csv")),
        "resumed results.csv differs"
    );
}

/// A few short real deployments (1 s of the paper example, winds varied).
pub fn tiny_real_sweep() -> String {
    let base = BASE
        .replace("t_end_s = 4.0", "t_end_s = 1.0")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "");
    format!(
        "samples = 30\nseed = 4\n[base]\ninline = '''\n{base}\n'''\n[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 30.0\n"
    )
}
