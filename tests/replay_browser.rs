//! `replay.html` and `report.html` in a real headless browser (Debian's `chromium`, driven by
//! `--dump-dom` and `--screenshot`; WebGL on its software rasteriser SwiftShader): each page
//! loads offline without an error in its console (a Content-Security-Policy blocks any
//! request and the page reports the block), and a screenshot of the replay at a snapshot time
//! shows the cable where `snapshots.csv` has it — and not where it was at another snapshot.
//!
//! Without a browser the tests are skipped with a note, unless CABLESWEEP_REQUIRE_BROWSER=1
//! (`.ci/run` sets it after installing chromium): then a missing browser fails them.
//! CABLESWEEP_CHROMIUM names the browser binary (default: the first of chromium,
//! chromium-browser, google-chrome on PATH).

mod sweep_common;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_cablesweep");
/// The drawing's size (the page's `size=` parameter) and the browser window's.
const W: u32 = 1000;
const H: u32 = 700;

fn browser() -> Option<PathBuf> {
    let required = std::env::var("CABLESWEEP_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    let found = std::env::var_os("CABLESWEEP_CHROMIUM")
        .map(PathBuf::from)
        .or_else(|| {
            let path = std::env::var_os("PATH")?;
            ["chromium", "chromium-browser", "google-chrome"]
                .iter()
                .flat_map(|name| std::env::split_paths(&path).map(move |d| d.join(name)))
                .find(|p| p.is_file())
        });
    match found {
        Some(b) => Some(b),
        None if required => panic!(
            "CABLESWEEP_REQUIRE_BROWSER=1 but no browser: install chromium \
             (apt-get install chromium) or set CABLESWEEP_CHROMIUM"
        ),
        None => {
            // straight to stderr, past the test harness's capture: a plain `cargo test`
            // shows why the browser tests did nothing
            use std::io::Write;
            let _ = writeln!(
                std::io::stderr(),
                "replay_browser: skipped, no chromium on PATH (apt-get install chromium, or \
                 set CABLESWEEP_CHROMIUM); CABLESWEEP_REQUIRE_BROWSER=1 makes this a failure"
            );
            None
        }
    }
}

/// Runs the browser headless on `url` with `mode` (`--dump-dom` or `--screenshot=…`); returns
/// its stdout (through a file: the dumped DOM, megabytes, would fill a pipe nobody reads
/// while we wait). Killed after 120 s (a hung browser fails the test instead of hanging it).
fn chromium(browser: &Path, profile: &Path, mode: &str, url: &str) -> String {
    let stdout_path = profile.with_extension("stdout");
    let stdout = std::fs::File::create(&stdout_path).unwrap();
    let mut child = Command::new(browser)
        .args([
            "--headless",
            // root in CI containers; the page is local and the CSP blocks every request
            "--no-sandbox",
            "--use-angle=swiftshader",
            "--enable-unsafe-swiftshader",
            "--force-device-scale-factor=1",
            "--hide-scrollbars",
            "--no-first-run",
            "--disable-extensions",
            "--disable-background-networking",
            &format!("--window-size={W},{H}"),
            // virtual time: the page's module loading and first render finish before the dump
            "--virtual-time-budget=15000",
            &format!("--user-data-dir={}", profile.display()),
            mode,
            url,
        ])
        .stdout(stdout)
        .stderr(Stdio::null())
        .spawn()
        .expect("the browser starts");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait on the browser").is_some() {
            break;
        }
        if start.elapsed() > Duration::from_secs(120) {
            let _ = child.kill();
            panic!(
                "{} did not finish {mode} on {url} in 120 s",
                browser.display()
            );
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    String::from_utf8_lossy(&std::fs::read(&stdout_path).unwrap()).into_owned()
}

/// The JSON text of `<pre id="ID" …>` in a dumped DOM (entities decoded).
fn probe(dom: &str, id: &str) -> Value {
    let open = format!("<pre id=\"{id}\"");
    let a = dom
        .find(&open)
        .unwrap_or_else(|| panic!("no #{id} in the page: {}", &dom[..dom.len().min(2000)]));
    let a = a + dom[a..].find('>').unwrap() + 1;
    let b = a + dom[a..].find("</pre>").unwrap();
    let text = dom[a..b]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("#{id} is no JSON ({e}): {text}"))
}

fn file_url(path: &Path, fragment: &str) -> String {
    format!(
        "file://{}#{fragment}",
        path.canonicalize().unwrap().display()
    )
}

/// The snapshot points at time t, from `snapshots.csv` (read by header).
fn snapshot(dir: &Path, t: f64) -> Vec<[f64; 3]> {
    let mut r = csv::Reader::from_path(dir.join("snapshots.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let c = |n: &str| h.iter().position(|x| x == n).unwrap();
    let (it, ix, iy, iz) = (c("t_s"), c("x_m"), c("y_m"), c("z_m"));
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| (x[it].parse::<f64>().unwrap() - t).abs() < 1e-9)
        .map(|x| {
            [
                x[ix].parse().unwrap(),
                x[iy].parse().unwrap(),
                x[iz].parse().unwrap(),
            ]
        })
        .collect()
}

/// Screen position (px, y down) of p under the column-major view-projection `m`; None behind
/// the camera.
fn project(m: &[f64], p: [f64; 3]) -> Option<(f64, f64)> {
    let row = |i: usize| m[i] * p[0] + m[4 + i] * p[1] + m[8 + i] * p[2] + m[12 + i];
    let w = row(3);
    if w <= 0.0 {
        return None;
    }
    let (x, y) = (row(0) / w, row(1) / w);
    Some(((x + 1.0) / 2.0 * W as f64, (1.0 - y) / 2.0 * H as f64))
}

/// RGB distance from c to the colour map (the polyline through its stops).
fn colormap_distance(c: [f64; 3], stops: &[[f64; 3]]) -> f64 {
    stops
        .windows(2)
        .map(|w| {
            let d: Vec<f64> = (0..3).map(|k| w[1][k] - w[0][k]).collect();
            let len2: f64 = d.iter().map(|x| x * x).sum();
            let s = ((0..3).map(|k| (c[k] - w[0][k]) * d[k]).sum::<f64>() / len2).clamp(0.0, 1.0);
            (0..3)
                .map(|k| (c[k] - w[0][k] - s * d[k]).powi(2))
                .sum::<f64>()
                .sqrt()
        })
        .fold(f64::INFINITY, f64::min)
}

/// A pixel of a colour-map colour within `r` px of (x, y)?
fn cable_near(img: &image::RgbaImage, (x, y): (f64, f64), r: i64, stops: &[[f64; 3]]) -> bool {
    // The cable is 4 px wide in colour-map colours drawn without lighting: a pixel within 1 px
    // of its centreline is covered by it and has a map colour up to 8-bit rounding and the
    // sRGB round trip (≲ 3); 24 leaves room for antialiased edges while the background
    // (21, 24, 30), the grid (52, 58, 70) and the grey or lavender tracks stay ≥ 60 away.
    const TOLERANCE: f64 = 24.0;
    let (cx, cy) = (x.round() as i64, y.round() as i64);
    (-r..=r).any(|dy| {
        (-r..=r).any(|dx| {
            let (px, py) = (cx + dx, cy + dy);
            if px < 0 || py < 0 || px >= img.width() as i64 || py >= img.height() as i64 {
                return false;
            }
            let p = img.get_pixel(px as u32, py as u32).0;
            let c = [p[0] as f64, p[1] as f64, p[2] as f64];
            colormap_distance(c, stops) <= TOLERANCE
        })
    })
}

fn occluded(probe: &Value, (x, y): (f64, f64), margin: f64) -> bool {
    probe["occluders"].as_array().unwrap().iter().any(|r| {
        let r: Vec<f64> = r
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        x >= r[0] - margin && x <= r[2] + margin && y >= r[1] - margin && y <= r[3] + margin
    })
}

/// Distance from q to the segment [a, b] on screen.
fn seg_dist(q: (f64, f64), a: (f64, f64), b: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let s = if len2 > 0.0 {
        (((q.0 - a.0) * dx + (q.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + s * dx - q.0).powi(2) + (a.1 + s * dy - q.1).powi(2)).sqrt()
}

/// The paper example to 2.5 s with snapshots at 1.0 and 1.5 s (the cable between them has
/// moved tens of metres: P̄ runs at 100 m/s).
#[test]
fn the_replay_shows_the_cable_where_snapshots_csv_has_it() {
    let Some(browser) = browser() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("run");
    let out = Command::new(BIN)
        .args(["run", "scenarios/paper-tbar4.toml", "--quiet", "--out"])
        .arg(&dir)
        .args([
            "--set",
            "simulation.t_end_s=2.5",
            "--set",
            "simulation.snapshot_times_s=[1.0, 1.5]",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let page = dir.join("replay.html");
    let size = std::fs::metadata(&page).unwrap().len();
    // three.js (0.75 MB) and 2.5 s of frames: well under the "few MB" the page may take
    assert!(size < 3_000_000, "replay.html is {size} bytes");
    let profile = tmp.path().join("profile");

    for (t_show, t_other) in [(1.5, 1.0), (1.0, 1.5)] {
        let url = file_url(&page, &format!("t={t_show}&size={W}x{H}"));
        let p = probe(
            &chromium(&browser, &profile, "--dump-dom", &url),
            "replay-probe",
        );
        assert_eq!(p["ready"], true, "{p}");
        assert_eq!(
            p["errors"].as_array().unwrap().len(),
            0,
            "console errors: {}",
            p["errors"]
        );
        assert_eq!(p["t_s"].as_f64(), Some(t_show), "{p}");
        // the frame shown is the snapshot itself (snapshot frames are pinned)
        assert_eq!(p["runs"][0]["frame_t_s"].as_f64(), Some(t_show), "{p}");
        assert_eq!(
            (p["width"].as_u64(), p["height"].as_u64()),
            (Some(W as u64), Some(H as u64))
        );
        let m: Vec<f64> = p["view_projection"]
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let stops: Vec<[f64; 3]> = p["colormap"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| {
                let c = c.as_array().unwrap();
                [0, 1, 2].map(|k| c[k].as_f64().unwrap())
            })
            .collect();

        let shot = tmp.path().join(format!("shot-{t_show}.png"));
        chromium(
            &browser,
            &profile,
            &format!("--screenshot={}", shot.display()),
            &url,
        );
        let img = image::open(&shot).expect("the screenshot").to_rgba8();
        assert_eq!((img.width(), img.height()), (W, H));

        // the platforms' markers (white) cover the cable's ends: points within 14 px of them
        // are not judged
        let markers: Vec<(f64, f64)> = p["markers"]
            .as_array()
            .unwrap()
            .iter()
            .filter_map(|v| {
                let v = v.as_array().unwrap();
                project(&m, [0, 1, 2].map(|k| v[k].as_f64().unwrap()))
            })
            .collect();
        let judged = |q: (f64, f64)| {
            q.0 > 4.0
                && q.1 > 4.0
                && q.0 < W as f64 - 4.0
                && q.1 < H as f64 - 4.0
                && !occluded(&p, q, 4.0)
                && markers
                    .iter()
                    .all(|mk| ((mk.0 - q.0).powi(2) + (mk.1 - q.1).powi(2)).sqrt() > 14.0)
        };

        // where snapshots.csv has the cable at t_show, the screenshot has cable colours
        let shown: Vec<(f64, f64)> = snapshot(&dir, t_show)
            .into_iter()
            .filter_map(|q| project(&m, q))
            .collect();
        assert!(
            shown.len() > 40,
            "{} snapshot points at {t_show}",
            shown.len()
        );
        let on: Vec<_> = shown.iter().copied().filter(|&q| judged(q)).collect();
        let hits = on
            .iter()
            .filter(|&&q| cable_near(&img, q, 1, &stops))
            .count();
        eprintln!(
            "t = {t_show} s: {hits} of {} judged snapshot points show cable colours",
            on.len()
        );
        assert!(
            on.len() >= 20,
            "only {} points of the cable at {t_show} s judged",
            on.len()
        );
        // all but a few: a track drawn over the cable may hide a pixel or two
        assert!(
            hits as f64 >= 0.95 * on.len() as f64,
            "t = {t_show} s: {hits} of {} snapshot points show the cable ({})",
            on.len(),
            shot.display()
        );

        // where the cable was at t_other, away from the cable at t_show, no cable is drawn
        let away: Vec<(f64, f64)> = snapshot(&dir, t_other)
            .into_iter()
            .filter_map(|q| project(&m, q))
            .filter(|&q| judged(q))
            .filter(|&q| shown.windows(2).all(|s| seg_dist(q, s[0], s[1]) > 12.0))
            .collect();
        assert!(
            away.len() >= 10,
            "only {} points of the cable at {t_other} s away from it at {t_show} s",
            away.len()
        );
        let false_hits = away
            .iter()
            .filter(|&&q| cable_near(&img, q, 1, &stops))
            .count();
        eprintln!("t = {t_show} s: {false_hits} of {} points of the cable at {t_other} s show cable colours", away.len());
        assert!(
            false_hits as f64 <= 0.05 * away.len() as f64,
            "t = {t_show} s: {false_hits} of {} points of the cable at {t_other} s show cable colours",
            away.len()
        );
    }
}

/// `report.html` of a small fake sweep: no console error, every figure of `report.md`
/// decoded from its data: URI, every table of it an HTML table.
#[test]
fn the_report_page_holds_every_figure_and_table() {
    let Some(browser) = browser() else { return };
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("sweep");
    let spec = sweep_common::spec(&sweep_common::sweep_text(
        "name = \"browser test\"\nsamples = 24\nseed = 5\n[reliability]\nstrength_n = [5.0]",
        sweep_common::random_params(),
    ));
    let mut o = cablesweep::sweep::SweepOptions::new(&dir);
    o.threads = Some(1);
    o.progress = false;
    cablesweep::sweep::run_sweep(&spec, &sweep_common::FakeBackend::new(), &o).unwrap();
    cablesweep::sweep::report::report(&dir, &[]).unwrap();
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let figures = md
        .lines()
        .filter(|l| l.trim_start().starts_with("!["))
        .count();
    let tables = md
        .lines()
        .filter(|l| {
            let t = l.trim();
            t.starts_with("|-") || t.starts_with("|:-") || t.starts_with("| -")
        })
        .count();
    assert!(
        figures >= 2 && tables >= 2,
        "{figures} figures, {tables} tables in report.md"
    );
    let html = std::fs::read_to_string(dir.join("report.html")).unwrap();
    // self-contained: no reference to the PNG files beside it
    assert!(!html.contains("src=\"peak_tension_hist.png\""));

    let url = file_url(&dir.join("report.html"), "");
    let profile = tmp.path().join("profile");
    let p = probe(
        &chromium(&browser, &profile, "--dump-dom", &url),
        "report-probe",
    );
    assert_eq!(p["ready"], true, "{p}");
    assert_eq!(
        p["errors"].as_array().unwrap().len(),
        0,
        "errors: {}",
        p["errors"]
    );
    assert_eq!(p["images"].as_u64(), Some(figures as u64), "{p}");
    assert_eq!(p["decoded"].as_u64(), Some(figures as u64), "{p}");
    assert_eq!(p["tables"].as_u64(), Some(tables as u64), "{p}");
}
