//! One identity per results table, a resume that checks what it keeps, a lock per directory,
//! honest progress, and arguments that mean one thing (issue 9, items 1–4). Each test names
//! the defect of the old code it catches.

mod sweep_common;
use cablesweep::scenario::ValidScenario;
use cablesweep::sweep::run::merge::merge;
use cablesweep::sweep::store::results::Manifest;
use cablesweep::sweep::{run_sweep, Backend, DeploymentResult, Shard, SweepError, SweepOptions};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Duration;
use sweep_common::*;

/// The fake engine under a chosen solver label and precision, counting deployments.
struct Labelled {
    solver: &'static str,
    precision: &'static str,
    delay: Duration,
    calls: AtomicUsize,
}

fn labelled(solver: &'static str) -> Labelled {
    Labelled {
        solver,
        precision: "f64",
        delay: Duration::ZERO,
        calls: AtomicUsize::new(0),
    }
}

impl Backend for Labelled {
    fn name(&self) -> String {
        "fake".into()
    }
    fn solver(&self) -> String {
        self.solver.into()
    }
    fn precision(&self) -> String {
        self.precision.into()
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| {
                self.calls.fetch_add(1, Ordering::Relaxed);
                std::thread::sleep(self.delay);
                fake_run(s)
            })
            .collect()
    }
}

fn the_spec(samples: u64) -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        &format!("samples = {samples}\nseed = 5"),
        random_params(),
    ))
}

fn opts(dir: &Path) -> SweepOptions {
    let mut o = SweepOptions::new(dir);
    o.threads = Some(2);
    o
}

fn resume_opts(dir: &Path) -> SweepOptions {
    let mut o = opts(dir);
    o.resume = true;
    o
}

/// Every file of a directory with its bytes (to show a refusal left it untouched).
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    std::fs::read_dir(dir)
        .map(|rd| {
            rd.map(|e| {
                let p = e.unwrap().path();
                let bytes = read(&p);
                (p, bytes)
            })
            .collect()
        })
        .unwrap_or_default()
}

fn spec_field(e: &SweepError) -> &str {
    assert_eq!(e.exit_code(), 2, "not a usage error: {e}");
    e.field().unwrap()
}

/// Old code: `--resume` with another solver exited 0 and mixed rows of both solvers.
#[test]
fn resume_with_another_solver_or_precision_is_refused_untouched() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("a");
    let mut o = opts(&dir);
    o.parquet = false;
    run_sweep(&the_spec(20), &labelled("three-pass"), &o).unwrap();
    let before = snapshot(&dir);
    let e = run_sweep(&the_spec(20), &labelled("stable"), &resume_opts(&dir)).unwrap_err();
    assert_eq!(spec_field(&e), "--solver");
    assert!(e.to_string().contains("three-pass") && e.to_string().contains("stable"));
    let mut f32 = labelled("three-pass");
    f32.precision = "f32";
    let e = run_sweep(&the_spec(20), &f32, &resume_opts(&dir)).unwrap_err();
    assert_eq!(spec_field(&e), "--precision");
    // Another base scenario is another sweep file.
    let other = spec(
        &sweep_text("samples = 20\nseed = 5", random_params())
            .replace("tension_limit_n = 4.0", "tension_limit_n = 5.0"),
    );
    assert_ne!(
        other.hash(),
        the_spec(20).hash(),
        "the base is not in the hash"
    );
    let e = run_sweep(&other, &labelled("three-pass"), &resume_opts(&dir)).unwrap_err();
    assert_eq!(spec_field(&e), "sweep file");
    assert_eq!(
        snapshot(&dir),
        before,
        "a refused resume changed the directory"
    );
}

/// Old code: merging shards run with different solvers exited 0.
#[test]
fn merge_of_shards_from_different_runs_is_refused_naming_the_shard() {
    let tmp = tempfile::tempdir().unwrap();
    let s = the_spec(12);
    let (a, b) = (tmp.path().join("s0"), tmp.path().join("s1"));
    let mut o = opts(&a);
    o.shard = Shard { k: 0, n: 2 };
    run_sweep(&s, &labelled("three-pass"), &o).unwrap();
    o.out = b.clone();
    o.shard = Shard { k: 1, n: 2 };
    run_sweep(&s, &labelled("stable"), &o).unwrap();
    let out = tmp.path().join("merged");
    let e = merge(&[a.clone(), b.clone()], &out).unwrap_err();
    assert_eq!(spec_field(&e), "--solver");
    assert!(e.to_string().contains(&b.display().to_string()), "{e}");
    assert!(!out.exists(), "a refused merge created its output");
}

/// Old code: the duplicate message named the wrong shard (the missing index), and `merge
/// --out` onto an input overwrote it.
#[test]
fn merge_names_the_duplicate_shard_and_refuses_an_input_as_output() {
    let tmp = tempfile::tempdir().unwrap();
    let s = the_spec(12);
    let dirs: Vec<PathBuf> = (0..3).map(|k| tmp.path().join(format!("s{k}"))).collect();
    for (k, d) in dirs.iter().enumerate() {
        let mut o = opts(d);
        o.shard = Shard { k: k as u64, n: 3 };
        run_sweep(&s, &labelled("auto"), &o).unwrap();
    }
    let e = merge(
        &[dirs[0].clone(), dirs[2].clone(), dirs[2].clone()],
        &tmp.path().join("m"),
    )
    .unwrap_err();
    assert!(e.to_string().contains("shard 2/3 is given twice"), "{e}");
    let e = merge(&[dirs[0].clone(), dirs[2].clone()], &tmp.path().join("m")).unwrap_err();
    assert!(e.to_string().contains("missing: 1/3"), "{e}");
    let before = snapshot(&dirs[1]);
    let e = merge(&dirs, &dirs[1]).unwrap_err();
    assert_eq!(spec_field(&e), "--out");
    assert_eq!(snapshot(&dirs[1]), before);
    // The shard mismatch of a resume: no Rust debug format (`Some("0/3")`).
    let e = run_sweep(&s, &labelled("auto"), &resume_opts(&dirs[0])).unwrap_err();
    assert_eq!(spec_field(&e), "--shard");
    let msg = e.to_string();
    assert!(
        msg.contains("shard 0/3") && msg.contains("the whole sweep"),
        "{msg}"
    );
    assert!(!msg.contains("Some(") && !msg.contains("None"), "{msg}");
}

/// Old code: a kept row whose value did not parse made `--resume` recompute everything and
/// fail (exit 1) in the Parquet conversion, leaving `results.parquet.tmp` and a stale
/// manifest — every later resume failing the same way.
#[test]
fn corrupted_kept_rows_are_recomputed_and_the_table_is_byte_identical() {
    let tmp = tempfile::tempdir().unwrap();
    let clean = tmp.path().join("clean");
    run_sweep(&the_spec(30), &labelled("auto"), &opts(&clean)).unwrap();
    let dir = tmp.path().join("bad");
    run_sweep(&the_spec(30), &labelled("auto"), &opts(&dir)).unwrap();
    let csv = dir.join("results.csv");
    let text = String::from_utf8(read(&csv)).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    // Row of sample 4: a metric that does not parse; sample 9: an input column not drawn by
    // this sweep; sample 12: deleted; sample 20: duplicated.
    assert!(lines[5].contains(",0.0,"));
    lines[5] = lines[5].replacen(",0.0,", ",0.0x,", 1);
    lines[10] = {
        let mut f: Vec<&str> = lines[10].split(',').collect();
        f[2] = "1.5";
        f.join(",")
    };
    let dup = lines[21].clone();
    lines.insert(22, dup);
    lines.remove(13);
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let backend = labelled("auto");
    let r = run_sweep(&the_spec(30), &backend, &resume_opts(&dir)).unwrap();
    assert!(r.complete);
    // The three damaged samples, and nothing else, were recomputed.
    assert_eq!(backend.calls.load(Ordering::Relaxed), 3);
    assert!(
        read(&csv) == read(&clean.join("results.csv")),
        "results.csv differs"
    );
    assert!(
        read(&dir.join("results.parquet")) == read(&clean.join("results.parquet")),
        "results.parquet differs"
    );
    // The rows kept beyond the first recomputed one keep their per-link records, in order
    // (the fake records one link per deployment, so a lost or misplaced one shows).
    assert!(
        read(&dir.join("links.csv")) == read(&clean.join("links.csv")),
        "links.csv differs"
    );
    let m = Manifest::read(&dir).unwrap();
    let c = Manifest::read(&clean).unwrap();
    assert_eq!(
        (m.ok, m.failed, m.invalid, m.rows_done),
        (c.ok, c.failed, c.invalid, 30)
    );
    for t in ["results.parquet.tmp", "manifest.json.tmp", "sweep.lock"] {
        assert!(!dir.join(t).exists(), "{t} left behind");
    }
}

/// Old code: no lock: a second sweep into the same directory ran beside the first.
#[test]
fn a_live_lock_refuses_and_a_stale_one_is_taken_over() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    std::fs::create_dir_all(&dir).unwrap();
    let lock = cablesweep::sweep::run::lock::Lock::acquire(&dir, "sweep").unwrap();
    let e = run_sweep(&the_spec(5), &labelled("auto"), &opts(&dir)).unwrap_err();
    assert_eq!(spec_field(&e), "--out");
    assert!(
        e.to_string()
            .contains(&format!("pid {}", std::process::id())),
        "{e}"
    );
    assert!(!dir.join("results.csv").exists());
    drop(lock);
    // A lock whose holder has exited (a real pid, now gone).
    let mut child = std::process::Command::new("true").spawn().unwrap();
    let pid = child.id();
    child.wait().unwrap();
    let holder = cablesweep::sweep::run::lock::Holder {
        pid,
        host: cablesweep::sweep::run::lock::host_name(),
        proc_start_ticks: Some(1),
        started_unix_s: 0.0,
        command: "sweep".into(),
    };
    std::fs::write(
        dir.join("sweep.lock"),
        serde_json::to_string(&holder).unwrap() + "\n",
    )
    .unwrap();
    let r = run_sweep(&the_spec(5), &labelled("auto"), &opts(&dir)).unwrap();
    assert!(r.complete);
    assert!(!dir.join("sweep.lock").exists());
}

/// Old code: `manifest.json` said `rows_done 0` until the very end.
#[test]
fn the_manifest_follows_the_rows_as_they_land() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    let mut backend = labelled("auto");
    backend.delay = Duration::from_millis(10);
    let spec = the_spec(150); // ~0.75 s on 2 threads
    std::thread::scope(|s| {
        let h = s.spawn(|| run_sweep(&spec, &backend, &opts(&dir)).unwrap());
        let mut seen = None;
        while !h.is_finished() {
            if let Ok(m) = Manifest::read(&dir) {
                if !m.complete && m.rows_done > 0 {
                    seen = Some((m.rows_done, m.wall_s));
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let (rows, wall) = seen.expect("the manifest showed no progress before the end");
        assert!(rows < 150 && wall > 0.0, "rows {rows}, wall {wall}");
    });
}

/// Old code: `--samples 10` on a 4-sample Monte Carlo file gave 10 rows, and a Latin
/// hypercube re-stratified (rows not the first N of the full run).
#[test]
fn samples_means_the_first_rows_of_the_design() {
    let e = the_spec(4).with_samples(10).unwrap_err();
    assert_eq!(spec_field(&e), "samples");
    let lhs = spec(&sweep_text(
        "design = \"latin-hypercube\"\nsamples = 8\nseed = 1",
        random_params(),
    ));
    let e = lhs.clone().with_samples(3).unwrap_err();
    assert!(e.to_string().contains("Latin hypercube"), "{e}");
    assert!(lhs.with_samples(8).is_ok());
    let tmp = tempfile::tempdir().unwrap();
    for design in ["monte-carlo", "sobol"] {
        let text = sweep_text(
            &format!("design = \"{design}\"\nsamples = 16\nseed = 2"),
            random_params(),
        );
        let (full, part) = (
            tmp.path().join(design),
            tmp.path().join(format!("{design}5")),
        );
        run_sweep(&spec(&text), &labelled("auto"), &opts(&full)).unwrap();
        run_sweep(
            &spec(&text).with_samples(5).unwrap(),
            &labelled("auto"),
            &opts(&part),
        )
        .unwrap();
        let full = String::from_utf8(read(&full.join("results.csv"))).unwrap();
        let part = String::from_utf8(read(&part.join("results.csv"))).unwrap();
        let first: Vec<&str> = full.lines().take(6).collect();
        assert_eq!(part.lines().collect::<Vec<_>>(), first, "{design}");
    }
}

/// Old code: `--threads 0` silently ran one thread.
#[test]
fn zero_threads_is_an_error() {
    let tmp = tempfile::tempdir().unwrap();
    let mut o = opts(&tmp.path().join("d"));
    o.threads = Some(0);
    let e = run_sweep(&the_spec(3), &labelled("auto"), &o).unwrap_err();
    assert_eq!(spec_field(&e), "--threads");
    assert!(!tmp.path().join("d").exists());
}

/// Old code: a misspelt `[reliability] metric` was found only by `report`, after the sweep.
#[test]
fn report_settings_are_checked_when_the_sweep_is_read() {
    let text = sweep_text(
        "samples = 3\n[reliability]\nmetric = \"max_tenson_n\"",
        random_params(),
    );
    let e = cablesweep::sweep::SweepSpec::from_toml_str(&text, Path::new(".")).unwrap_err();
    assert_eq!(spec_field(&e), "reliability.metric");
    let text = sweep_text(
        "samples = 3\n[report]\nheatmap_metric = \"status\"",
        random_params(),
    );
    let e = cablesweep::sweep::SweepSpec::from_toml_str(&text, Path::new(".")).unwrap_err();
    assert_eq!(spec_field(&e), "report.heatmap_metric");
    let ok = sweep_text(
        "samples = 3\n[reliability]\nmetric = \"max_tension_c_n\"",
        random_params(),
    );
    assert!(cablesweep::sweep::SweepSpec::from_toml_str(&ok, Path::new(".")).is_ok());
}

/// Old code: a sweep whose every row was "invalid" exited 0.
#[test]
fn an_all_invalid_sweep_is_an_error_saying_why() {
    let tmp = tempfile::tempdir().unwrap();
    let text = sweep_text(
        "samples = 4",
        "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ndistribution = \"uniform\"\nmin = -3.0\nmax = -1.0\n",
    );
    let backend = labelled("auto");
    let e = run_sweep(&spec(&text), &backend, &opts(&tmp.path().join("d"))).unwrap_err();
    assert_eq!(spec_field(&e), "parameter");
    assert!(e.to_string().contains("all 4 rows"), "{e}");
    assert!(e.to_string().contains("tension_limit_n"), "{e}");
    assert_eq!(backend.calls.load(Ordering::Relaxed), 0);
}

/// `--shard auto` from a Slurm array or a Kubernetes Indexed Job.
#[test]
fn shard_auto_reads_slurm_and_kubernetes_variables() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |k: &str| {
            pairs
                .iter()
                .find(|(n, _)| *n == k)
                .map(|(_, v)| v.to_string())
        }
    };
    let shard = |pairs| Shard::from_env(env(pairs)).map(|(s, _)| (s.k, s.n));
    assert_eq!(
        shard(&[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "4")
        ])
        .unwrap(),
        (3, 4)
    );
    assert_eq!(
        shard(&[
            ("SLURM_ARRAY_TASK_ID", "5"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "8")
        ])
        .unwrap(),
        (4, 8)
    );
    assert_eq!(
        shard(&[("JOB_COMPLETION_INDEX", "2"), ("CABLESWEEP_SHARDS", "3")]).unwrap(),
        (2, 3)
    );
    for bad in [
        &[("JOB_COMPLETION_INDEX", "2")][..],
        &[("SLURM_ARRAY_TASK_ID", "3")],
        &[
            ("SLURM_ARRAY_TASK_ID", "3"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_ARRAY_TASK_MIN", "1"),
            ("SLURM_ARRAY_TASK_MAX", "5"),
        ],
        &[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        &[],
    ] {
        let e = Shard::from_env(env(bad)).unwrap_err();
        assert_eq!(spec_field(&e), "--shard", "{bad:?}");
    }
}

/// Old code: a full disk was noticed only after every row had been computed. Needs root to
/// mount a small tmpfs; skipped (with a message) where that is refused.
#[test]
fn a_full_disk_stops_the_sweep_at_the_first_failed_write() {
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("small");
    std::fs::create_dir_all(&mnt).unwrap();
    let mounted = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=64k", "tmpfs"])
        .arg(&mnt)
        .status()
        .is_ok_and(|s| s.success());
    if !mounted {
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
        return;
    }
    let mut backend = labelled("auto");
    backend.delay = Duration::from_millis(1);
    let samples = 3000; // ≈ 1 MB of rows: far more than 64 kB
    let r = run_sweep(&the_spec(samples), &backend, &opts(&mnt.join("d")));
    let calls = backend.calls.load(Ordering::Relaxed);
    let _ = std::process::Command::new("umount").arg(&mnt).status();
    let e = r.unwrap_err();
    assert_eq!(e.exit_code(), 1);
    assert!(e.to_string().contains("results.csv"), "{e}");
    // 64 kB holds ≈ 200 rows; the writer stops the workers at once (a window of in-flight
    // rows may finish), so far fewer than all samples are computed.
    assert!(
        calls < 1000,
        "{calls} of {samples} deployments ran after the disk filled"
    );
}
