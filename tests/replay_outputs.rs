//! What the replay pages hold, read back here without a browser (the browser test is
//! tests/replay_browser.rs): `run`'s frames at the snapshot times are `snapshots.csv`'s points;
//! `compare` puts every run in one page; `sweep --replay SAMPLE` re-runs the very deployment
//! of the sweep's row; a sample outside the sweep exits 2 and writes nothing.

mod sweep_common;
use serde_json::Value;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");

fn cablesweep(args: &[&str]) -> (i32, String) {
    let out = Command::new(BIN).args(args).output().unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The page's data block, parsed.
fn replay_data(page: &Path) -> Value {
    let html = std::fs::read_to_string(page).unwrap();
    let open = "<script type=\"application/json\" id=\"replay-data\">";
    let a = html.find(open).expect("a data block") + open.len();
    let b = a + html[a..].find("</script>").unwrap();
    serde_json::from_str(&html[a..b]).unwrap()
}

/// Standard base64 → little-endian f32, decoded here independently of the writer.
fn f32s(b64: &str) -> Vec<f32> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    };
    let mut bytes = Vec::new();
    for chunk in b64.as_bytes().chunks(4) {
        let pad = chunk.iter().filter(|&&c| c == b'=').count();
        let n = chunk
            .iter()
            .map(|&c| if c == b'=' { 0 } else { u32::from(val(c)) })
            .fold(0u32, |acc, v| (acc << 6) | v);
        bytes.extend_from_slice(&n.to_be_bytes()[1..4 - pad]);
    }
    bytes
        .chunks(4)
        .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
        .collect()
}

/// (t, x, y, z) of every row of snapshots.csv.
fn snapshots(dir: &Path) -> Vec<[f64; 4]> {
    let mut r = csv::Reader::from_path(dir.join("snapshots.csv")).unwrap();
    r.records()
        .map(|x| {
            let x = x.unwrap();
            [&x[0], &x[4], &x[5], &x[6]].map(|v| v.parse().unwrap())
        })
        .collect()
}

/// The paper example to 1.2 s with a snapshot off the output grid (0.3337 s): the frame at
/// each snapshot time holds exactly snapshots.csv's points (to f32 rounding: 6e-8 relative),
/// and frames come 20 ms apart elsewhere.
#[test]
fn the_frames_at_snapshot_times_are_the_snapshots() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let (code, err) = cablesweep(&[
        "run",
        "scenarios/paper-tbar4.toml",
        "--quiet",
        "--out",
        dir.to_str().unwrap(),
        "--set",
        "simulation.t_end_s=1.2",
        "--set",
        "simulation.snapshot_times_s=[0.3337, 1.0]",
    ]);
    assert_eq!(code, 0, "{err}");
    let data = replay_data(&dir.join("replay.html"));
    let run = &data["runs"][0];
    let frames = &run["frames"];
    let t: Vec<f64> = frames["t_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let start: Vec<usize> = frames["start"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let xyz = f32s(frames["xyz_m"].as_str().unwrap());
    let tension = f32s(frames["tension_n"].as_str().unwrap());
    assert_eq!(start.len(), t.len() + 1);
    assert_eq!(xyz.len(), 3 * start[t.len()]);
    assert_eq!(tension.len(), start[t.len()]);
    // 0 to 1.2 s every 20 ms (61 frames) and the off-grid snapshot
    assert_eq!(t.len(), 62, "{t:?}");
    assert!(t.contains(&0.3337));
    let snaps = snapshots(&dir);
    for ts in [0.3337, 1.0] {
        let i = t
            .iter()
            .position(|&x| (x - ts).abs() < 1e-12)
            .expect("a frame at the snapshot");
        let want: Vec<_> = snaps.iter().filter(|r| (r[0] - ts).abs() < 1e-12).collect();
        assert_eq!(start[i + 1] - start[i], want.len(), "points at {ts}");
        for (k, w) in want.iter().enumerate() {
            for c in 0..3 {
                let got = f64::from(xyz[3 * (start[i] + k) + c]);
                assert!(
                    (got - w[c + 1]).abs() <= 6e-8 * w[c + 1].abs().max(1.0),
                    "t {ts} point {k} axis {c}: {got} vs {}",
                    w[c + 1]
                );
            }
        }
        // the tension at Ĉ (point 0) is T̄ = 4 N while paying out (payout starts at 0.77 s)
        if ts == 1.0 {
            let tc = f64::from(tension[start[i]]);
            assert!((tc - 4.0).abs() < 1e-3, "tension at Ĉ {tc}");
        }
    }
}

/// compare: one page with both runs, each with its own frames and label.
#[test]
fn compare_writes_every_run_into_one_replay() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("cmp");
    let (code, err) = cablesweep(&[
        "compare",
        "scenarios/paper-tbar4.toml",
        "scenarios/paper-tbar40.toml",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
        "--set",
        "simulation.t_end_s=0.3",
        "--set",
        "simulation.snapshot_times_s=[0.2]",
    ]);
    assert_eq!(code, 0, "{err}");
    let data = replay_data(&out.join("replay.html"));
    let runs = data["runs"].as_array().unwrap();
    assert_eq!(runs.len(), 2);
    let labels: Vec<&str> = runs.iter().map(|r| r["label"].as_str().unwrap()).collect();
    assert!(
        labels[0].contains("4 N") && labels[1].contains("40 N"),
        "{labels:?}"
    );
    for (r, limit) in runs.iter().zip([4.0, 40.0]) {
        assert_eq!(r["tension_limit_n"].as_f64(), Some(limit));
        // 0 to 0.3 s every 20 ms
        assert_eq!(r["frames"]["t_s"].as_array().unwrap().len(), 16);
    }
    // and each run's own page beside its outputs
    assert!(out.join("paper-tbar4/replay.html").is_file());
    assert!(out.join("paper-tbar40/replay.html").is_file());
}

/// `sweep --replay 1` re-runs sample 1: its summary is the sweep's row for sample 1 (the same
/// scenario on the same engine: equal to the last digit).
#[test]
fn sweep_replay_reruns_the_rows_deployment() {
    let tmp = tempfile::tempdir().unwrap();
    let sweep = tmp.path().join("s.sweep.toml");
    // the paper example to 0.6 s (snapshot times within it), under random winds and T̄
    let base = sweep_common::BASE
        .replace("t_end_s = 4.0", "t_end_s = 0.6")
        .replace(
            "snapshot_times_s = [1.0, 2.0, 4.0]",
            "snapshot_times_s = [0.5]",
        );
    assert_ne!(base, sweep_common::BASE);
    let text = format!(
        "samples = 3\nseed = 9\n[base]\ninline = '''\n{base}\n'''\n\n{}\n",
        sweep_common::random_params()
    );
    std::fs::write(&sweep, text).unwrap();
    let (s, out) = (sweep.to_str().unwrap(), tmp.path().join("out"));
    let o = out.to_str().unwrap();
    let (code, err) = cablesweep(&["sweep", s, "--out", o, "--backend", "cpu", "--quiet"]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = cablesweep(&[
        "sweep",
        s,
        "--out",
        o,
        "--backend",
        "cpu",
        "--quiet",
        "--replay",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    let sample = out.join("sample-1");
    assert!(sample.join("replay.html").is_file());
    let summary: Value =
        serde_json::from_slice(&std::fs::read(sample.join("summary.json")).unwrap()).unwrap();
    let mut r = csv::Reader::from_path(out.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .unwrap_or_else(|| panic!("no column {n}"))
    };
    let row = r
        .records()
        .map(|x| x.unwrap())
        .find(|x| &x[col("sample")] == "1")
        .expect("the row of sample 1");
    for key in ["max_tension_n", "max_tension_c_n", "payout_c_m", "links_p"] {
        let stored: f64 = row[col(key)].parse().unwrap();
        let rerun = summary[key].as_f64().unwrap();
        assert_eq!(stored, rerun, "{key}");
    }
    assert_eq!(&row[col("status")], summary["status"].as_str().unwrap());

    // a sample outside the sweep: exit 2 naming --replay, nothing written
    let (code, err) = cablesweep(&[
        "sweep",
        s,
        "--out",
        o,
        "--backend",
        "cpu",
        "--quiet",
        "--replay",
        "3",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--replay") && err.contains("3 samples"),
        "{err}"
    );
    assert!(!out.join("sample-3").exists());
}
