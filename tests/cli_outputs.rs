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

/// The figures' sizes in pixels (src/output/plots.rs).
const TENSION_PNG: (u32, u32) = (1200, 700);
const SNAPSHOTS_PNG: (u32, u32) = (1400, 1100);

fn header(path: &Path) -> String {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .next()
        .unwrap_or("")
        .to_string()
}

/// An RGB picture decoded from a PNG file.
struct Picture {
    width: u32,
    height: u32,
    rgb: Vec<u8>,
}

impl Picture {
    fn read(path: &Path) -> Picture {
        let file = std::fs::File::open(path).unwrap();
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .unwrap_or_else(|e| panic!("{} is not a PNG: {e}", path.display()));
        let mut rgb = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut rgb).unwrap();
        assert_eq!(
            (info.color_type, info.bit_depth),
            (png::ColorType::Rgb, png::BitDepth::Eight),
            "{}",
            path.display()
        );
        rgb.truncate(info.buffer_size());
        Picture {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    fn at(&self, x: u32, y: u32) -> [u8; 3] {
        let i = 3 * (y * self.width + x) as usize;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }

    /// The share of pixels that are not the white background.
    fn ink(&self) -> f64 {
        let inked = self
            .rgb
            .chunks_exact(3)
            .filter(|p| p != &[255, 255, 255])
            .count();
        inked as f64 / (self.width * self.height) as f64
    }

    /// The rows of column `x` whose pixel passes `is`.
    fn rows_in_column(&self, x: u32, is: impl Fn([u8; 3]) -> bool) -> Vec<u32> {
        (0..self.height).filter(|&y| is(self.at(x, y))).collect()
    }
}

/// A figure as the writers make it: a PNG of the documented size, on white (every corner),
/// with something drawn (at least 1 % of the pixels, a frame with its labels alone is more)
/// yet mostly background (not a filled or garbled image: under 40 %).
fn assert_png(path: &Path, size: (u32, u32)) -> Picture {
    let pic = Picture::read(path);
    assert_eq!((pic.width, pic.height), size, "{}", path.display());
    for (x, y) in [
        (0, 0),
        (size.0 - 1, 0),
        (0, size.1 - 1),
        (size.0 - 1, size.1 - 1),
    ] {
        assert_eq!(
            pic.at(x, y),
            [255, 255, 255],
            "{} at ({x}, {y})",
            path.display()
        );
    }
    let ink = pic.ink();
    assert!(
        (0.01..0.4).contains(&ink),
        "{}: {:.1} % of the pixels drawn",
        path.display(),
        100.0 * ink
    );
    pic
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
    assert_png(&out.join("tension.png"), TENSION_PNG);
    assert_png(&out.join("snapshots.png"), SNAPSHOTS_PNG);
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
    assert_png(&dir.path().join("tension.png"), TENSION_PNG);
    assert_png(&dir.path().join("snapshots.png"), SNAPSHOTS_PNG);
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
    assert_png(&path, TENSION_PNG);
    if let Ok(keep) = std::env::var("CABLESWEEP_KEEP_PLOTS") {
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::copy(&path, Path::new(&keep).join("compare.png")).unwrap();
        write_run_outputs(Path::new(&keep), &model, &a).unwrap();
    }
}

/// A run whose tension at Ĉ is `level(t)` on a 5 ms grid to `t_end`, with no events.
fn stepped_run(t_end: f64, level: impl Fn(f64) -> f64) -> Run {
    let n = (t_end / 0.005).round() as usize;
    Run {
        summary: Summary {
            status: Status::Ok,
            t_end_s: t_end,
            ..Summary::default()
        },
        timeseries: (0..=n)
            .map(|i| {
                let t = i as f64 * 0.005;
                TimeseriesRow {
                    t_s: t,
                    tension_c_n: level(t),
                    payout_c_m: 0.0,
                    links_c: 0,
                    links_p: 0,
                    max_tension_n: level(t),
                    n_links: 1,
                    first_link_m: 1.0,
                    first_link_rate_mps: 0.0,
                    release_speed_mps: 0.0,
                    tip_drift_m: 0.0,
                    event: String::new(),
                    wind_seen_mps: None,
                }
            })
            .collect(),
        ..Run::default()
    }
}

/// The curves are drawn where their data are (issue 19 item 7: the plots were checked by
/// their byte count alone). Two runs over 0-4 s: the first (black, solid) at 10 N throughout,
/// the second (red, dashed) at 2 N to 1.3 s, 6 N to 2.6 s and 10 N after. Read back from the
/// pixels: the red curve is three flat levels, equally spaced (the axis is linear), its top
/// level on the black curve's row, and its zero (extrapolated from the levels) on the x axis,
/// a long dark horizontal line; its steps stand at 1.3 s and 2.6 s, so twice as far from the
/// axis' start as the first. Tolerances of 3 px: the strokes are 2 px wide, so a level is
/// read to a pixel or two (a step's column to 3 px plus a 6 px gap of the dashes, which may
/// hide its first columns); a curve in the wrong place, scaled or not drawn misses by tens of
/// pixels (1 N is ~40 px, 0.1 s ~28 px).
#[test]
fn tension_plot_draws_each_curve_where_its_data_are() {
    let flat = stepped_run(4.0, |_| 10.0);
    let stepped = stepped_run(4.0, |t| {
        if t < 1.3 {
            2.0
        } else if t < 2.6 {
            6.0
        } else {
            10.0
        }
    });
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("levels.png");
    plots::tension_plot(&path, &[("flat", &flat), ("stepped", &stepped)]).unwrap();
    if let Ok(keep) = std::env::var("CABLESWEEP_KEEP_PLOTS") {
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::copy(&path, Path::new(&keep).join("levels.png")).unwrap();
    }
    let pic = assert_png(&path, TENSION_PNG);
    let red = |p: [u8; 3]| p[0] > 150 && p[1] < 110 && p[2] < 110;
    let black = |p: [u8; 3]| p.iter().all(|&c| c < 60);
    // the x axis: the lowest row that is dark over most of the width; it starts at x0
    let axis_y = (0..pic.height)
        .rev()
        .find(|&y| {
            (0..pic.width).filter(|&x| black(pic.at(x, y))).count() > 3 * pic.width as usize / 4
        })
        .expect("an x axis");
    // (the axis' ends: where 50 dark pixels in a row start and end; the y labels share the row)
    let run_from =
        |x: u32, step: i64| (0..50).all(|i| black(pic.at((x as i64 + step * i) as u32, axis_y)));
    let x0 = (0..pic.width - 50).find(|&x| run_from(x, 1)).unwrap();
    let x1 = (50..pic.width).rev().find(|&x| run_from(x, -1)).unwrap();
    let x_of = |t: f64| x0 + ((x1 - x0) as f64 * t / 4.0).round() as u32;
    // the red curve's mean row over the columns of a time window (columns in a dash gap skipped)
    let red_row = |t_a: f64, t_b: f64| {
        let rows: Vec<u32> = (x_of(t_a)..x_of(t_b))
            .flat_map(|x| pic.rows_in_column(x, red))
            .collect();
        assert!(rows.len() > 50, "no red curve between {t_a} s and {t_b} s");
        let (lo, hi) = (rows.iter().min().unwrap(), rows.iter().max().unwrap());
        assert!(
            hi - lo <= 3,
            "the red curve is not flat between {t_a} s and {t_b} s: rows {lo}..{hi}"
        );
        rows.iter().sum::<u32>() as f64 / rows.len() as f64
    };
    let (r2, r6, r10) = (red_row(0.5, 1.2), red_row(1.4, 2.5), red_row(2.7, 3.9));
    let spacing = (r2 - r6, r6 - r10);
    assert!(
        spacing.0 > 50.0,
        "levels 2 N and 6 N {:.1} px apart",
        spacing.0
    );
    assert!(
        (spacing.0 - spacing.1).abs() <= 3.0,
        "2 → 6 N is {:.1} px, 6 → 10 N {:.1} px",
        spacing.0,
        spacing.1
    );
    let zero = r2 + 0.5 * spacing.0; // 2 N below 2 N: half the 4 N spacing
    assert!(
        (zero - axis_y as f64).abs() <= 3.0,
        "0 N at row {zero:.1}, the x axis at {axis_y}"
    );
    // the black curve: on the red curve's 10 N row, in the columns where the red one is at 6 N
    // (right of the legend's box)
    let black_rows: Vec<u32> = (x_of(1.5)..x_of(2.5))
        .flat_map(|x| pic.rows_in_column(x, black))
        .filter(|&y| (r10 - 30.0..r2).contains(&(y as f64))) // not the caption above
        .collect();
    assert!(black_rows.len() > 50, "no black curve");
    let black_row = black_rows.iter().sum::<u32>() as f64 / black_rows.len() as f64;
    assert!(
        (black_row - r10).abs() <= 3.0,
        "10 N: black at row {black_row:.1}, red at {r10:.1}"
    );
    // the steps: the column where the red curve leaves each level
    let step_after = |t_a: f64, row: f64| {
        (x_of(t_a)..x1)
            .find(|&x| {
                let rows = pic.rows_in_column(x, red);
                !rows.is_empty() && rows.iter().all(|&y| (y as f64 - row).abs() > 4.0)
            })
            .expect("a step")
    };
    let (s1, s2) = (step_after(0.5, r2), step_after(1.4, r6));
    for (got, t) in [(s1, 1.3), (s2, 2.6)] {
        assert!(
            (got as f64 - x_of(t) as f64).abs() <= 3.0 + 6.0,
            "the step at {t} s drawn at column {got}, expected {}",
            x_of(t)
        );
    }
}

/// The snapshots figure draws every snapshot time in both views, where it is: with the
/// synthetic run's cable from Ĉ(t) to P̄(t) at 1, 2 and 4 s, the 2 s cable (red, the second
/// run colour) and the 4 s one (blue, the third) each appear in the side view (upper half) and
/// the plan view (lower half), and in both the 4 s cable reaches further along x than the 2 s
/// one, by P̄'s travel between them (≈ 200 m: P̄ cruises at 100 m/s) scaled to the view: at
/// least a fifth of the view's drawn width (the views span ≈ 400 m); and the two cables' drawn
/// widths stand as their spans in x.
#[test]
fn snapshots_plot_draws_each_time_in_both_views_where_it_is() {
    use cablesweep::output::figure::RUN_COLOURS;
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let run = synthetic_run(&model, 4.0, 4.0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("snapshots.png");
    plots::snapshots_plot(&path, &model, &run).unwrap();
    if let Ok(keep) = std::env::var("CABLESWEEP_KEEP_PLOTS") {
        std::fs::create_dir_all(&keep).unwrap();
        std::fs::copy(&path, Path::new(&keep).join("snapshots.png")).unwrap();
    }
    let pic = assert_png(&path, SNAPSHOTS_PNG);
    let is = |c: plotters::style::RGBColor| {
        move |p: [u8; 3]| {
            p[0].abs_diff(c.0) <= 8 && p[1].abs_diff(c.1) <= 8 && p[2].abs_diff(c.2) <= 8
        }
    };
    // (the legend row above both views is left out: it holds a mark of every colour)
    let (top, mid) = (120, 120 + (pic.height - 120) / 2);
    let extent = |rows: std::ops::Range<u32>, colour| {
        let is = is(colour);
        let cols: Vec<u32> = (0..pic.width)
            .filter(|&x| rows.clone().any(|y| is(pic.at(x, y))))
            .collect();
        (cols.first().copied(), cols.last().copied())
    };
    for (view, rows) in [("side", top..mid), ("plan", mid..pic.height)] {
        let (red0, red1) = extent(rows.clone(), RUN_COLOURS[1]);
        let (blue0, blue1) = extent(rows.clone(), RUN_COLOURS[2]);
        let (Some(red0), Some(red1), Some(blue0), Some(blue1)) = (red0, red1, blue0, blue1) else {
            panic!("{view} view: a snapshot time is missing (2 s: {red0:?}, 4 s: {blue0:?})");
        };
        assert!(
            blue1 > red1 + (pic.width - 200) / 5,
            "{view} view: the 4 s cable ends at column {blue1}, the 2 s one at {red1}"
        );
        // Ĉ's ring to P̄'s star: the views share one x scale, so the two cables' drawn widths
        // stand as their spans in x (the synthetic cable sags in y and z only); 3 %: the ring
        // and the star add ~12 px to widths of 600-1000 px
        let span =
            |t: f64| model.track.eval(model.release_param(t).0).pos.x - model.c_path.eval(t).pos.x;
        let want = span(4.0) / span(2.0);
        let got = (blue1 - blue0) as f64 / (red1 - red0) as f64;
        assert!(
            (got / want - 1.0).abs() <= 0.03,
            "{view} view: widths {blue0}..{blue1} and {red0}..{red1} px, ratio {got:.3}, spans' {want:.3}"
        );
    }
}
