//! `--shard K/N` of a subset simulation (issue 12, determinism): the shards share a work area
//! beside their directories and claim chunks of each round, so K shards run one after another
//! or at once, merged, give the unsharded `results.csv` and report byte for byte; a killed
//! shard's chunks (a stale claim, a lost rows file) are redone, and a cut shard resumes.
//! The analytic base y = (u1 + u2 + u3)/√3 of three standard normals: P(y > β) = Φ(−β).

use cablesweep::sweep::backend::analytic::AnalyticBackend;
use cablesweep::sweep::estimate::subset::phi;
use cablesweep::sweep::{run_sweep, Shard, SweepOptions, SweepSpec};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};

const SWEEP: &str = r#"
design = "subset"
seed = 5
[base]
kind = "analytic"
function = "linear"
beta = 0.0
coefficients = { u1 = -1.0, u2 = -1.0, u3 = -1.0 }
[subset]
metric = "y"
threshold = 3.0
level_probability = 0.1
samples_per_level = 300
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

fn sweep_file(dir: &Path) -> PathBuf {
    let p = dir.join("subset.sweep.toml");
    std::fs::write(&p, SWEEP).unwrap();
    p
}

/// `cablesweep sweep FILE --out OUT [args]`, not yet waited for.
fn spawn(file: &Path, out: &Path, args: &[&str], env: &[(&str, &str)]) -> Child {
    bin()
        .arg("sweep")
        .arg(file)
        .arg("--out")
        .arg(out)
        .args(["--quiet"])
        .args(args)
        .envs(env.iter().copied())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}

fn ok(o: Output) -> String {
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert!(o.status.success(), "{err}");
    err
}

fn sweep(file: &Path, out: &Path, args: &[&str], env: &[(&str, &str)]) -> String {
    ok(spawn(file, out, args, env).wait_with_output().unwrap())
}

/// `merge parent/shard-* --out parent/all`, then `report` of it.
fn merge(parent: &Path, n: u64) -> PathBuf {
    let all = parent.join("all");
    let mut c = bin();
    c.arg("merge");
    for k in 0..n {
        c.arg(parent.join(format!("shard-{k}")));
    }
    ok(c.arg("--out").arg(&all).output().unwrap());
    ok(bin().arg("report").arg(&all).output().unwrap());
    all
}

/// The unsharded run and its report.
fn whole(tmp: &Path) -> PathBuf {
    let file = sweep_file(tmp);
    let dir = tmp.join("whole");
    sweep(&file, &dir, &["--threads", "2"], &[]);
    ok(bin().arg("report").arg(&dir).output().unwrap());
    dir
}

fn assert_same(a: &Path, b: &Path, what: &str) {
    for f in ["results.csv", "results.parquet", "report.json", "report.md"] {
        assert!(
            std::fs::read(a.join(f)).unwrap() == std::fs::read(b.join(f)).unwrap(),
            "{what}: {f} differs from the unsharded run's"
        );
    }
}

fn work_area(parent: &Path) -> PathBuf {
    let found: Vec<PathBuf> = std::fs::read_dir(parent)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("subset-work-")
        })
        .collect();
    assert_eq!(found.len(), 1, "one work area in {}", parent.display());
    found[0].clone()
}

/// The chunk files of the work area by first row.
fn chunks(work: &Path) -> Vec<u64> {
    let mut v: Vec<u64> = std::fs::read_dir(work.join("rows"))
        .unwrap()
        .filter_map(|e| {
            let name = e.unwrap().file_name().to_string_lossy().to_string();
            name.strip_suffix(".csv")?.parse().ok()
        })
        .collect();
    v.sort();
    v
}

#[test]
fn shards_in_turn_or_at_once_merge_to_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = whole(tmp.path());
    let file = sweep_file(tmp.path());
    let rows = std::fs::read_to_string(whole.join("results.csv"))
        .unwrap()
        .lines()
        .count()
        - 1;
    // Level 0 and at least two conditional levels of 300 − 30 new rows.
    assert!(rows >= 300 + 2 * 270, "{rows} rows");
    // The analytic truth, as a check that the rows are a subset simulation at all: within 3
    // estimated CoVs (the estimator's own error bar; its O(1/n) bias is far below it).
    let rep: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(whole.join("report.json")).unwrap()).unwrap();
    let (p, cov) = (
        rep["estimate"]["p_f"].as_f64().unwrap(),
        rep["estimate"]["cov"].as_f64().unwrap(),
    );
    assert!((p - phi(-3.0)).abs() < 3.0 * cov * p, "P_f {p}, CoV {cov}");

    for n in [2u64, 3] {
        // One after another: the first shard runs every chunk, the others only read.
        let seq = tmp.path().join(format!("seq{n}"));
        std::fs::create_dir(&seq).unwrap();
        let spec = SweepSpec::from_toml_str(SWEEP, Path::new(".")).unwrap();
        for k in 0..n {
            let mut o = SweepOptions::new(seq.join(format!("shard-{k}")));
            o.shard = Shard { k, n };
            o.threads = Some(1 + k as usize % 2);
            let out = run_sweep(&spec, &AnalyticBackend, &o).unwrap();
            assert_eq!(
                out.new_rows,
                if k == 0 { rows as u64 } else { 0 },
                "shard {k}/{n} ran {} rows",
                out.new_rows
            );
            assert_eq!(out.manifest.rows_done, Shard { k, n }.len(rows as u64));
        }
        assert_same(&merge(&seq, n), &whole, &format!("{n} shards in turn"));
        // A shard alone is not a simulation to report on.
        let o = bin()
            .arg("report")
            .arg(seq.join("shard-0"))
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(
            err.contains("`DIR`") && err.contains("merge the shards"),
            "{err}"
        );

        // At once: n processes (with different thread counts) share the rounds.
        let par = tmp.path().join(format!("par{n}"));
        std::fs::create_dir(&par).unwrap();
        let children: Vec<Child> = (0..n)
            .map(|k| {
                let shard = format!("{k}/{n}");
                let threads = (1 + k % 2).to_string();
                let args = ["--shard", shard.as_str(), "--threads", threads.as_str()];
                spawn(&file, &par.join(format!("shard-{k}")), &args, &[])
            })
            .collect();
        for c in children {
            ok(c.wait_with_output().unwrap());
        }
        assert_same(&merge(&par, n), &whole, &format!("{n} shards at once"));
        assert!(std::fs::read_dir(work_area(&par).join("claims"))
            .unwrap()
            .next()
            .is_none());
    }
}

/// A claim file as `Lock` writes it.
fn claim_text(pid: u32, host: &str) -> String {
    format!(
        "{{\"pid\":{pid},\"host\":\"{host}\",\"proc_start_ticks\":null,\"started_unix_s\":0.0,\"command\":\"subset chunk\"}}\n"
    )
}

fn this_host() -> String {
    cablesweep::sweep::run::lock::host_name()
}

/// The pid of a process that has ended.
fn dead_pid() -> u32 {
    let mut c = Command::new("true").spawn().unwrap();
    let pid = c.id();
    c.wait().unwrap();
    pid
}

#[test]
fn a_killed_shards_claims_and_lost_chunks_are_redone() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = whole(tmp.path());
    let file = sweep_file(tmp.path());
    let parent = tmp.path().join("p");
    std::fs::create_dir(&parent).unwrap();
    sweep(&file, &parent.join("shard-0"), &["--shard", "0/2"], &[]);
    let work = work_area(&parent);
    let all = chunks(&work);
    assert!(all.len() > 3 * 30, "{} chunks", all.len());
    // Lost chunks as a killed shard leaves them: one in level 0 claimed by a dead process
    // of this host, one later claimed by a process on a host no pid check reaches (it
    // never beats), one unclaimed, one with an empty claim; one whose file a machine's
    // crash tore (cut mid-line); and one claimed by a foreign process that beats for 2 s
    // and then dies. The second shard must run all six, and wait for the beating one.
    let lost = [
        all[1],
        all[all.len() / 2],
        all[all.len() - 1],
        all[all.len() / 3],
        all[all.len() * 2 / 3],
    ];
    for c in lost {
        std::fs::remove_file(work.join("rows").join(format!("{c}.csv"))).unwrap();
    }
    let torn = work.join("rows").join(format!("{}.csv", all[0]));
    let text = std::fs::read(&torn).unwrap();
    assert!(
        text.iter().filter(|&&b| b == b'\n').count() > 1,
        "a chunk of rows"
    );
    std::fs::write(&torn, &text[..text.len() / 2 + 1]).unwrap();
    let claim = |c: u64| work.join("claims").join(format!("{c}.claim"));
    std::fs::write(claim(lost[0]), claim_text(dead_pid(), &this_host())).unwrap();
    std::fs::write(claim(lost[1]), claim_text(1, "a-host-far-away")).unwrap();
    // An empty claim, as an unsynced one may be after a machine's crash.
    std::fs::write(claim(lost[4]), "").unwrap();
    let beating = claim(lost[3]);
    std::fs::write(&beating, claim_text(2, "another-host")).unwrap();
    let t = std::time::Instant::now();
    let beat = std::thread::spawn(move || {
        while t.elapsed().as_secs_f64() < 2.0 {
            std::thread::sleep(std::time::Duration::from_millis(50));
            let f = std::fs::File::options().write(true).open(&beating).unwrap();
            f.set_modified(std::time::SystemTime::now()).unwrap();
        }
    });
    let err = sweep(
        &file,
        &parent.join("shard-1"),
        &["--shard", "1/2"],
        &[("CABLESWEEP_CLAIM_STALE_S", "0.5")],
    );
    beat.join().unwrap();
    assert!(err.contains("no longer running"), "{err}");
    assert!(err.contains("no heartbeat"), "{err}");
    assert!(err.contains("torn chunk"), "{err}");
    assert!(err.contains("unreadable claim"), "{err}");
    // A claim is trusted while it beats (2 s), then for its 0.5 s stale time only (the
    // upper bound allows a loaded machine).
    let waited = t.elapsed().as_secs_f64();
    assert!((2.0..30.0).contains(&waited), "waited {waited} s");
    assert_eq!(chunks(&work), all);
    assert_same(&merge(&parent, 2), &whole, "after lost chunks");
}

#[test]
fn a_cut_shard_resumes_and_a_killed_one_is_finished_by_another() {
    let tmp = tempfile::tempdir().unwrap();
    let whole = whole(tmp.path());
    let file = sweep_file(tmp.path());
    // A shard killed at some point of its run (SIGKILL leaves its claims and a partial
    // results.csv): the other shard finishes the rounds alone, the killed one resumes.
    let parent = tmp.path().join("k");
    std::fs::create_dir(&parent).unwrap();
    let mut victim = spawn(&file, &parent.join("shard-0"), &["--shard", "0/2"], &[]);
    // Killed once it has written a chunk (or ended, on a machine fast enough).
    let t = std::time::Instant::now();
    while t.elapsed().as_secs() < 20 && victim.try_wait().unwrap().is_none() {
        let started = std::fs::read_dir(&parent).unwrap().any(|e| {
            let p = e.unwrap().path();
            p.join("rows")
                .read_dir()
                .is_ok_and(|mut d| d.next().is_some())
        });
        if started {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    let _ = victim.kill();
    let _ = victim.wait();
    sweep(&file, &parent.join("shard-1"), &["--shard", "1/2"], &[]);
    let again = spawn(&file, &parent.join("shard-0"), &["--shard", "0/2"], &[])
        .wait_with_output()
        .unwrap();
    // Without --resume a directory that holds rows is refused (if the kill came after
    // results.csv was created, as it does unless the machine is very slow).
    if parent.join("shard-0/results.csv").exists() {
        assert_eq!(again.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&again.stderr).contains("`--out`"));
    }
    sweep(
        &file,
        &parent.join("shard-0"),
        &["--shard", "0/2", "--resume"],
        &[],
    );
    assert_same(&merge(&parent, 2), &whole, "after a kill");

    // A cut: shard 1's file halved and marked incomplete; resumed, it is whole again.
    let s1 = parent.join("shard-1");
    let full = std::fs::read(s1.join("results.csv")).unwrap();
    std::fs::write(s1.join("results.csv"), &full[..full.len() / 2]).unwrap();
    let m = std::fs::read_to_string(s1.join("manifest.json")).unwrap();
    std::fs::write(
        s1.join("manifest.json"),
        m.replace("\"complete\": true", "\"complete\": false"),
    )
    .unwrap();
    sweep(&file, &s1, &["--shard", "1/2", "--resume"], &[]);
    assert_eq!(std::fs::read(s1.join("results.csv")).unwrap(), full);
    // A resume of a complete shard (its work area gone after the merge) redoes nothing.
    std::fs::remove_dir_all(work_area(&parent)).unwrap();
    let t = std::fs::metadata(s1.join("results.csv"))
        .unwrap()
        .modified()
        .unwrap();
    sweep(&file, &s1, &["--shard", "1/2", "--resume"], &[]);
    assert_eq!(
        std::fs::metadata(s1.join("results.csv"))
            .unwrap()
            .modified()
            .unwrap(),
        t
    );
}

/// (arguments, environment, the field the error names).
type Case<'a> = (&'a [&'a str], &'a [(&'a str, &'a str)], &'a str);

#[test]
fn bad_shard_input_exits_2_naming_the_field_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let file = sweep_file(tmp.path());
    let cases: [Case; 3] = [
        // A target CoV stops a subset sweep (tests/rare_events.rs), sharded or not, on its
        // own event only.
        (
            &["--shard", "0/2", "--target-cov", "0.05", "--target", "y>2"],
            &[],
            "--target",
        ),
        (
            &["--target-cov", "0.05", "--target", "u1>3"],
            &[],
            "--target",
        ),
        (
            &["--shard", "1/2"],
            &[("CABLESWEEP_CLAIM_STALE_S", "-1")],
            "CABLESWEEP_CLAIM_STALE_S",
        ),
    ];
    for (i, (args, env, field)) in cases.iter().enumerate() {
        let parent = tmp.path().join(format!("c{i}"));
        std::fs::create_dir(&parent).unwrap();
        let o = spawn(&file, &parent.join("shard"), args, env)
            .wait_with_output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "case {i}: {err}");
        assert!(err.contains(&format!("`{field}`")), "case {i}: {err}");
        assert_eq!(err.lines().count(), 1, "case {i}: {err}");
        assert!(
            std::fs::read_dir(&parent).unwrap().next().is_none(),
            "case {i} wrote into {}",
            parent.display()
        );
    }
}
