//! SIGKILL at random points — while rows are computed, while `results.parquet` is written,
//! while `merge` runs — then `--resume` (or the merge again): the tables are byte-identical
//! to an uninterrupted run every time; and a second sweep into a directory is refused while
//! the first runs. The child is this test binary (the ignored `child_kill_process`).

mod sweep_common;
use cablesweep::sweep::run::merge::merge;
use cablesweep::sweep::{run_sweep, Shard, SweepOptions};
use rand::{Rng, SeedableRng};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};
use sweep_common::*;

/// Big enough that the Parquet conversion and the merge take some milliseconds.
const SAMPLES: u64 = 4000;

fn the_spec() -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        &format!("samples = {SAMPLES}\nseed = 77"),
        random_params(),
    ))
}

fn opts(dir: &Path) -> SweepOptions {
    let mut o = SweepOptions::new(dir);
    o.threads = Some(2);
    o
}

/// The child: `sweep` into $KILL_OUT (with $KILL_DELAY_US per deployment), or `merge` of
/// $KILL_SHARDS (`:`-separated) into $KILL_OUT. Ignored, and a no-op without the variables.
#[test]
#[ignore]
fn child_kill_process() {
    let (Ok(mode), Ok(out)) = (std::env::var("KILL_MODE"), std::env::var("KILL_OUT")) else {
        return;
    };
    if mode == "merge" {
        let shards: Vec<PathBuf> = std::env::var("KILL_SHARDS")
            .unwrap()
            .split(':')
            .map(PathBuf::from)
            .collect();
        merge(&shards, Path::new(&out)).unwrap();
    } else {
        let delay: u64 = std::env::var("KILL_DELAY_US").unwrap().parse().unwrap();
        let backend = FakeBackend {
            delay: Duration::from_micros(delay),
            batch: 1,
        };
        let mut o = opts(Path::new(&out));
        o.resume = true;
        run_sweep(&the_spec(), &backend, &o).unwrap();
    }
}

fn spawn(mode: &str, out: &Path, extra: &[(&str, String)]) -> Child {
    let mut c = Command::new(std::env::current_exe().unwrap());
    c.args([
        "--exact",
        "child_kill_process",
        "--ignored",
        "--nocapture",
        "--test-threads",
        "1",
    ])
    .env("KILL_MODE", mode)
    .env("KILL_OUT", out)
    .stdout(Stdio::null())
    .stderr(Stdio::null());
    for (k, v) in extra {
        c.env(k, v);
    }
    c.spawn().unwrap()
}

fn len(p: &Path) -> u64 {
    std::fs::metadata(p).map(|m| m.len()).unwrap_or(0)
}

/// Waits until `ready` holds (or the child ends), then SIGKILLs it. Returns whether it was
/// still running when killed.
fn kill_when(child: &mut Child, ready: impl Fn() -> bool) -> bool {
    let t0 = Instant::now();
    while !ready() {
        if child.try_wait().unwrap().is_some() {
            return false;
        }
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the child made no progress"
        );
        std::thread::sleep(Duration::from_micros(100));
    }
    let running = child.try_wait().unwrap().is_none();
    let _ = child.kill();
    child.wait().unwrap();
    running
}

fn assert_same_tables(dir: &Path, clean: &Path, what: &str) {
    for f in ["results.csv", "results.parquet"] {
        assert!(
            read(&dir.join(f)) == read(&clean.join(f)),
            "{what}: {f} differs"
        );
    }
    for t in [
        "results.parquet.tmp",
        "results.csv.tmp",
        "manifest.json.tmp",
        "sweep.lock",
    ] {
        assert!(!dir.join(t).exists(), "{what}: {t} left behind");
    }
}

#[test]
fn kill_minus_nine_anywhere_then_resume_is_byte_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = tmp.path().join("clean");
    run_sweep(&the_spec(), &FakeBackend::new(), &opts(&clean)).unwrap();
    let full_csv = len(&clean.join("results.csv"));
    let mut in_parquet = 0;
    let mut in_rows = 0;
    for seed in 0..16u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let dir = tmp.path().join(format!("k{seed}"));
        let csv = dir.join("results.csv");
        let pq_tmp = dir.join("results.parquet.tmp");
        let mut child = spawn("sweep", &dir, &[("KILL_DELAY_US", "20".into())]);
        // Seeds 0–5: during the Parquet write; the others at a random fraction of the rows
        // (seed 6: before any row).
        let killed = if seed < 6 {
            let wait = Duration::from_micros(rng.gen_range(0..3000));
            kill_when(&mut child, || {
                pq_tmp.exists() && {
                    std::thread::sleep(wait);
                    true
                }
            })
        } else {
            let at = if seed == 6 {
                0
            } else {
                rng.gen_range(1..full_csv)
            };
            kill_when(&mut child, || len(&csv) >= at)
        };
        if killed && seed < 6 && !dir.join("results.parquet").exists() {
            in_parquet += 1;
        } else if killed && len(&csv) < full_csv {
            in_rows += 1;
        }
        let mut o = opts(&dir);
        o.resume = true;
        run_sweep(&the_spec(), &FakeBackend::new(), &o).unwrap();
        assert_same_tables(&dir, &clean, &format!("seed {seed}"));
    }
    // Kills that landed where intended (the machine's load moves a few).
    assert!(
        in_parquet >= 2,
        "only {in_parquet} kills during the Parquet write"
    );
    assert!(in_rows >= 5, "only {in_rows} kills while rows were written");
}

#[test]
fn kill_minus_nine_during_merge_then_merge_again_is_byte_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = tmp.path().join("clean");
    run_sweep(&the_spec(), &FakeBackend::new(), &opts(&clean)).unwrap();
    let shards: Vec<PathBuf> = (0..2)
        .map(|k| {
            let d = tmp.path().join(format!("s{k}"));
            let mut o = opts(&d);
            o.shard = Shard { k, n: 2 };
            run_sweep(&the_spec(), &FakeBackend::new(), &o).unwrap();
            d
        })
        .collect();
    let list = shards
        .iter()
        .map(|d| d.display().to_string())
        .collect::<Vec<_>>()
        .join(":");
    let full_csv = len(&clean.join("results.csv"));
    let mut during = 0;
    for seed in 0..6u64 {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(100 + seed);
        let out = tmp.path().join(format!("m{seed}"));
        let part = out.join("results.csv.tmp");
        let pq_tmp = out.join("results.parquet.tmp");
        let mut child = spawn("merge", &out, &[("KILL_SHARDS", list.clone())]);
        let at = rng.gen_range(0..full_csv);
        let killed = if seed % 2 == 0 {
            kill_when(&mut child, || len(&part) >= at)
        } else {
            kill_when(&mut child, || pq_tmp.exists())
        };
        if killed && !out.join("manifest.json").exists() {
            during += 1;
        }
        merge(&shards, &out).unwrap();
        assert_same_tables(&out, &clean, &format!("merge seed {seed}"));
    }
    assert!(during >= 3, "only {during} kills landed during the merge");
}

#[test]
fn a_second_sweep_is_refused_while_the_first_runs_then_resumes_after_a_kill() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    let mut child = spawn("sweep", &dir, &[("KILL_DELAY_US", "2000".into())]);
    let lock = dir.join("sweep.lock");
    let t0 = Instant::now();
    // Until the manifest shows progress (it is rewritten every 0.5 s while rows land).
    let progress = || {
        cablesweep::sweep::store::results::Manifest::read(&dir)
            .map(|m| (m.rows_done, m.wall_s))
            .unwrap_or((0, 0.0))
    };
    while !(lock.exists() && progress().0 > 0) {
        assert!(child.try_wait().unwrap().is_none(), "the child ended early");
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the child made no progress"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    let mut o = opts(&dir);
    o.resume = true;
    let e = run_sweep(&the_spec(), &FakeBackend::new(), &o).unwrap_err();
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("in use by"), "{e}");
    assert!(
        child.try_wait().unwrap().is_none(),
        "refused only because it had ended"
    );
    let _ = child.kill();
    child.wait().unwrap();
    let (_, wall_killed) = progress();
    assert!(
        wall_killed >= 0.4,
        "the killed run's manifest shows {wall_killed} s"
    );
    // The dead child's lock is taken over; the killed run's time stays in the total.
    let r = run_sweep(&the_spec(), &FakeBackend::new(), &o).unwrap();
    assert!(r.complete && r.resumed_rows > 0);
    assert!(
        r.manifest.wall_s >= wall_killed,
        "{} < {wall_killed}",
        r.manifest.wall_s
    );
    assert_eq!(r.manifest.runs, 2);
    let clean = tmp.path().join("clean");
    run_sweep(&the_spec(), &FakeBackend::new(), &opts(&clean)).unwrap();
    assert_same_tables(&dir, &clean, "after the refused second sweep");
}
