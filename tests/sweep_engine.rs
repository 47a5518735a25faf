//! End to end on the real engine: a few short deployments (0.3 s of the paper example with
//! varied winds) through the CPU backend, on 1 and 2 threads, and the design search.

mod sweep_common;
use cablesweep::sweep::{run_sweep, CpuBackend, SweepOptions};
use sweep_common::*;

fn short_base() -> String {
    BASE.replace("t_end_s = 4.0", "t_end_s = 0.3")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "")
}

fn tiny(samples: u64) -> cablesweep::sweep::SweepSpec {
    spec(&format!(
        "samples = {samples}\nseed = 4\n[base]\ninline = '''\n{}\n'''\n[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 30.0\n[[parameter]]\npath = \"environment.wind.azimuth_deg\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 90.0\n[reliability]\nweibull = {{ scale_n = 10.0, modulus = 5.0, reference_length_m = 1.0 }}\n",
        short_base()
    ))
}

#[test]
fn real_deployments_are_deterministic_across_threads() {
    let t0 = std::time::Instant::now();
    let spec = tiny(4);
    let tmp = tempfile::tempdir().unwrap();
    let mut a = SweepOptions::new(tmp.path().join("a"));
    a.threads = Some(1);
    let out = run_sweep(&spec, &CpuBackend::default(), &a).unwrap();
    eprintln!(
        "4 real deployments on 1 thread: {:.2} s",
        t0.elapsed().as_secs_f64()
    );
    let mut b = SweepOptions::new(tmp.path().join("b"));
    b.threads = Some(2);
    run_sweep(&spec, &CpuBackend::default(), &b).unwrap();
    let csv = std::fs::read_to_string(tmp.path().join("a/results.csv")).unwrap();
    eprintln!("{csv}");
    assert_eq!(out.manifest.ok, 4, "{csv}");
    assert!(read(&tmp.path().join("a/results.csv")) == read(&tmp.path().join("b/results.csv")));
}

/// Through the binary: shards 0/3, 1/3, 2/3 merged equal one unsharded run; report works.
#[test]
fn cli_shards_merge_and_report() {
    let bin = env!("CARGO_BIN_EXE_cablesweep");
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("tiny.sweep.toml");
    let text = format!(
        "samples = 7\nseed = 9\n[base]\ninline = '''\n{}\n'''\n[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 30.0\n",
        short_base()
    );
    std::fs::write(&sweep, text).unwrap();
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let s = sweep.to_str().unwrap();
    let dir = |name: &str| tmp.path().join(name).to_str().unwrap().to_string();
    run(&[
        "sweep",
        s,
        "--out",
        &dir("whole"),
        "--quiet",
        "--threads",
        "2",
    ]);
    for k in 0..3 {
        run(&[
            "sweep",
            s,
            "--out",
            &dir(&format!("s{k}")),
            "--shard",
            &format!("{k}/3"),
            "--quiet",
        ]);
    }
    run(&[
        "merge",
        &dir("s2"),
        &dir("s0"),
        &dir("s1"),
        "--out",
        &dir("merged"),
    ]);
    assert!(
        read(&tmp.path().join("whole/results.csv")) == read(&tmp.path().join("merged/results.csv"))
    );
    run(&["report", &dir("merged")]);
    assert!(tmp.path().join("merged/report.md").exists());
    // An incomplete set of shards is refused.
    let out = std::process::Command::new(bin)
        .args(["merge", &dir("s0"), &dir("s1"), "--out", &dir("bad")])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

/// Failures group by a stable kind, with the time in its own column. Old code: the reason
/// embedded the time (`link capacity exceeded at t = 0.2 s …`), so the report's "failures by
/// reason" had one line per failed deployment and no column held the kind or the time.
/// Three deployments overflow `simulation.max_links = 3` at different times (P̄'s speed
/// scaled by 0.9 / 1.0 / 1.1 moves the second release from P), three others do not.
#[test]
fn failures_have_a_stable_kind_and_their_own_time_column() {
    let bin = env!("CARGO_BIN_EXE_cablesweep");
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("fail.sweep.toml");
    let text = format!(
        "design = \"grid\"\n[base]\ninline = '''\n{}\n'''\n[[parameter]]\npath = \"simulation.max_links\"\ngrid = [3, 2048]\n[[parameter]]\npath = \"platform_p.release_rate_mps.value.1\"\ngrid = [0.9, 1.0, 1.1]\nmode = \"scale\"\n",
        short_base()
    );
    std::fs::write(&sweep, text).unwrap();
    let out_dir = tmp.path().join("out");
    let run = |args: &[&str]| {
        let out = std::process::Command::new(bin).args(args).output().unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    let (s, o) = (sweep.to_str().unwrap(), out_dir.to_str().unwrap());
    run(&["sweep", s, "--out", o, "--backend", "cpu", "--quiet"]);
    let mut reader = csv::Reader::from_path(out_dir.join("results.csv")).unwrap();
    let head = reader.headers().unwrap().clone();
    let col = |n: &str| head.iter().position(|h| h == n).unwrap();
    let (i_status, i_kind, i_t, i_reason) = (
        col("status"),
        col("fail_kind"),
        col("fail_t_s"),
        col("reason"),
    );
    let mut times = Vec::new();
    for rec in reader.records() {
        let rec = rec.unwrap();
        if rec[i_status] == *"ok" {
            assert_eq!(&rec[i_kind], "");
            assert_eq!(&rec[i_t], "");
            continue;
        }
        assert_eq!(&rec[i_kind], "link_capacity", "{}", &rec[i_reason]);
        let t: f64 = rec[i_t].parse().unwrap();
        // the message still says when, to the 1e-9 s it prints
        assert!(
            rec[i_reason].contains(&format!("at t = {t:.9} s")),
            "{}",
            &rec[i_reason]
        );
        times.push(t);
    }
    assert_eq!(times.len(), 3, "three deployments overflow");
    times.sort_by(f64::total_cmp);
    // distinct times (P̄'s speed differs by 10 %): the old per-message grouping gave 3 lines
    assert!(times.windows(2).all(|w| w[1] - w[0] > 1e-3), "{times:?}");
    run(&["report", o]);
    let md = std::fs::read_to_string(out_dir.join("report.md")).unwrap();
    assert!(md.contains("| link_capacity | 3 |"), "{md}");
}
