//! The output writers on a synthetic run (no simulation needed): every file of `RUN_FILES`
//! is written, the CSVs carry their header even when empty, `summary.json` has the Summary's
//! keys at top level, and the PNGs are real images.

use cablesweep::output::{
    plots, tables, write_run_outputs, EventRecord, LinkRecord, Run, SnapshotRow, Status, Summary,
    TimeseriesRow, RUN_FILES,
};
use cablesweep::state::Origin;
use cablesweep::{Model, Scenario};
use std::path::Path;

/// A plausible-looking run of the paper example: tension rising to T̄ with a jump when the
/// container empties, and a sagging cable from Ĉ to P̄ at the snapshot times.
fn synthetic_run(model: &Model, t_end: f64, t_bar: f64) -> Run {
    let mut timeseries = vec![];
    let n = (t_end / 0.005).round() as usize;
    let t_empty = 2.8;
    for i in 0..=n {
        let t = i as f64 * 0.005;
        let free = 1.5 * t * t + 0.5 * (3.0 * t).sin().abs();
        let tension = if t < t_empty { free.min(t_bar) } else { free };
        timeseries.push(TimeseriesRow {
            t_s: t,
            tension_c_n: tension,
            payout_c_m: 0.0,
            links_c: 0,
            links_p: (t * 40.0) as u32,
            max_tension_n: tension,
            n_links: 1 + (t * 40.0) as u32,
            first_link_m: 1.0,
            first_link_rate_mps: 0.0,
            release_speed_mps: 0.0,
            tip_drift_m: 0.0,
            event: String::new(),
            wind_seen_mps: None,
        });
    }
    let mut snapshots = vec![];
    for &t in &[1.0, 2.0, 4.0] {
        if t > t_end {
            continue;
        }
        let c = model.c_path.eval(t).pos;
        let p = model.track.eval(model.release_param(t).0).pos;
        let m = 60;
        for k in 0..=m {
            let f = k as f64 / m as f64;
            let q = c + (p - c) * f;
            let sag = 8.0 * f * (1.0 - f);
            let origin = if f < 0.3 { "c" } else { "p" };
            snapshots.push(SnapshotRow {
                t_s: t,
                point: k as u32,
                link_id: k as i64 - 1,
                origin: origin.to_string(),
                x_m: q.x,
                y_m: q.y - sag,
                z_m: q.z + sag,
            });
        }
    }
    Run {
        summary: Summary {
            status: Status::Ok,
            t_end_s: t_end,
            payout_start_s: Some(0.9),
            container_empty_s: Some(t_empty).filter(|&t| t < t_end),
            ..Summary::default()
        },
        timeseries,
        snapshots,
        links: vec![LinkRecord {
            link_id: 0,
            origin: Origin::Initial,
            released_s: 0.0,
            length_m: 1.0,
            peak_tension_n: 4.0,
            peak_tension_s: 1.0,
            slack_s: 0.0,
        }],
        events: vec![EventRecord {
            t_s: t_empty,
            kind: "container_empty".into(),
            n_links: 100,
            tension_c_n: 4.0,
        }],
        replay: Default::default(),
        envelope: vec![],
    }
}

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap();
    assert!(
        bytes.len() > 5_000,
        "{} is {} bytes",
        path.display(),
        bytes.len()
    );
    assert_eq!(&bytes[1..4], b"PNG", "{} is not a PNG", path.display());
}

#[test]
fn writes_every_file_with_its_columns() {
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let run = synthetic_run(&model, 4.0, 4.0);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/out");
    write_run_outputs(&out, &model, &run).unwrap();
    for f in RUN_FILES {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    assert_eq!(
        header(&out.join("timeseries.csv")),
        tables::TIMESERIES_COLUMNS.join(",")
    );
    assert_eq!(
        header(&out.join("snapshots.csv")),
        tables::SNAPSHOT_COLUMNS.join(",")
    );
    assert_eq!(
        header(&out.join("links.csv")),
        tables::LINK_COLUMNS.join(",")
    );
    assert_eq!(
        header(&out.join("events.csv")),
        tables::EVENT_COLUMNS.join(",")
    );
    // a run without an envelope (the GPU's) still has envelope.csv's columns
    assert_eq!(
        header(&out.join("envelope.csv")),
        tables::ENVELOPE_COLUMNS.join(",")
    );
    let links = std::fs::read_to_string(out.join("links.csv")).unwrap();
    assert!(
        links.lines().nth(1).unwrap().starts_with("0,initial,"),
        "{links}"
    );

    let summary: serde_json::Value =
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
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    assert_eq!(summary["status"], "ok");
    assert_png(&out.join("tension.png"));
    assert_png(&out.join("snapshots.png"));
}

#[test]
fn empty_tables_keep_their_headers() {
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let run = Run::default();
    let dir = tempfile::tempdir().unwrap();
    write_run_outputs(dir.path(), &model, &run).unwrap();
    for (f, cols) in [
        ("timeseries.csv", tables::TIMESERIES_COLUMNS),
        ("snapshots.csv", tables::SNAPSHOT_COLUMNS),
        ("links.csv", tables::LINK_COLUMNS),
        ("events.csv", tables::EVENT_COLUMNS),
    ] {
        assert_eq!(
            std::fs::read_to_string(dir.path().join(f)).unwrap(),
            format!("{}\n", cols.join(","))
        );
    }
    assert_png(&dir.path().join("tension.png"));
    assert_png(&dir.path().join("snapshots.png"));
}

#[test]
fn tension_plot_compares_two_runs() {
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let a = synthetic_run(&model, 4.0, 4.0);
    let mut b = synthetic_run(&model, 4.0, 40.0);
    b.summary.payout_start_s = None;
    b.summary.container_empty_s = None;
    b.events.clear();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("compare.png");
    plots::tension_plot(&path, &[("T̄ = 4 N", &a), ("T̄ = 40 N", &b)]).unwrap();
    assert_png(&path);
    if let Ok(keep) = std::env::var("CABLESWEEP_KEEP_PLOTS") {
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::copy(&path, Path::new(&keep).join("compare.png")).unwrap();
        write_run_outputs(Path::new(&keep), &model, &a).unwrap();
    }
}
