//! The work-precision diagram of docs/performance.md ("Integrators"):
//! `cargo run --release --example work_precision` runs the paper example (T̄ = 4 N: payout
//! start, container empty) and its T̄ = 40 N variant (the peak tension at Ĉ) with each
//! integrator × rtol 1e−5…1e−9 (atol = rtol/100, the defaults' ratio), measures the errors
//! against a reference at rtol 1e−12 (Tsitouras, event tolerance 1e−12 s), and writes
//! `docs/figures/work-precision.png` and the table (markdown) on stdout.
//! CPU time: the simulation alone (no output files), the least of `WP_REPEATS` (default 3) runs
//! on the calling thread.

use cablesweep::output::plots::register_fonts;
use cablesweep::scenario::parse_override_value;
use cablesweep::{simulate, Model, Run, RunOptions, Scenario};
use plotters::prelude::*;
use std::time::Instant;

fn model(file: &str, overrides: &[(&str, String)]) -> Model {
    let text = std::fs::read_to_string(file).expect("scenario file");
    let ov: Vec<(String, toml::Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), parse_override_value(v)))
        .collect();
    let sc = Scenario::from_toml_with_overrides(&text, &ov).expect("valid scenario");
    Model::new(&sc).expect("valid model")
}

/// The least CPU time of `repeats` runs, and the run.
fn timed(m: &Model, repeats: usize) -> (f64, Run) {
    let opts = RunOptions {
        record: true,
        ..Default::default()
    };
    let mut best = f64::INFINITY;
    let mut run = None;
    for _ in 0..repeats.max(1) {
        let t0 = Instant::now();
        let r = simulate(m, &opts);
        best = best.min(t0.elapsed().as_secs_f64());
        assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
        run = Some(r);
    }
    (best, run.unwrap())
}

struct Point {
    integrator: &'static str,
    rtol: f64,
    evals: u64,
    steps: u64,
    rejected: u64,
    cpu_s: f64,
    /// |Δ payout start| s, |Δ container empty| s, |Δ peak| / peak at T̄ = 40 N.
    err: [f64; 3],
}

fn cfg(integrator: &str, rtol: f64, event_tol: f64) -> Vec<(&'static str, String)> {
    vec![
        ("simulation.integrator", format!("\"{integrator}\"")),
        ("simulation.rtol", format!("{rtol:e}")),
        ("simulation.atol", format!("{:e}", rtol * 1e-2)),
        ("simulation.event_time_tol_s", format!("{event_tol:e}")),
    ]
}

fn main() {
    let repeats: usize = std::env::var("WP_REPEATS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(3);
    let (t4, t40) = ("scenarios/paper-tbar4.toml", "scenarios/paper-tbar40.toml");
    let reference = cfg("tsit5", 1e-12, 1e-12);
    let (_, r4) = timed(&model(t4, &reference), 1);
    let (_, r40) = timed(&model(t40, &reference), 1);
    let ref_start = r4.summary.payout_start_s.expect("payout starts");
    let ref_empty = r4.summary.container_empty_s.expect("container empties");
    let ref_peak = r40.summary.max_tension_c_n;
    eprintln!("reference: payout {ref_start} s, empty {ref_empty} s, T40 peak {ref_peak} N");
    let mut points = vec![];
    for integrator in ["merson", "tsit5"] {
        for rtol in [1e-5, 1e-6, 1e-7, 1e-8, 1e-9] {
            let c = cfg(integrator, rtol, 1e-9);
            let (cpu4, a) = timed(&model(t4, &c), repeats);
            let (_, b) = timed(&model(t40, &c), 1);
            let s = &a.summary;
            let p = Point {
                integrator,
                rtol,
                evals: s.rhs_evals,
                steps: s.steps,
                rejected: s.rejected_steps,
                cpu_s: cpu4,
                err: [
                    (s.payout_start_s.unwrap() - ref_start).abs(),
                    (s.container_empty_s.unwrap() - ref_empty).abs(),
                    (b.summary.max_tension_c_n - ref_peak).abs() / ref_peak,
                ],
            };
            assert_eq!(s.links_c, r4.summary.links_c, "link count from C");
            assert_eq!(s.links_p, r4.summary.links_p, "link count from P");
            eprintln!("{integrator} {rtol:e}: {} evals {:.3} s", p.evals, p.cpu_s);
            points.push(p);
        }
    }
    println!("| integrator | rtol | RHS evals | steps/rejected | CPU s (T̄ = 4 N) | payout start err s | container empty err s | T̄ = 40 N peak err (rel.) |");
    println!("|---|---|---|---|---|---|---|---|");
    for p in &points {
        println!(
            "| {} | {:.0e} | {} | {}/{} | {:.3} | {:.1e} | {:.1e} | {:.1e} |",
            p.integrator,
            p.rtol,
            p.evals,
            p.steps,
            p.rejected,
            p.cpu_s,
            p.err[0],
            p.err[1],
            p.err[2]
        );
    }
    plot(&points).expect("plot");
}

fn plot(points: &[Point]) -> Result<(), Box<dyn std::error::Error>> {
    register_fonts();
    let path = "docs/figures/work-precision.png";
    let (w, h) = (1500, 900);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
    root.fill(&WHITE)?;
    let panels = root.split_evenly((2, 3));
    let titles = [
        "payout start, error s",
        "container empty, error s",
        "T̄ = 40 N peak, relative error",
    ];
    let colours = [RGBColor(200, 30, 30), RGBColor(30, 90, 200)];
    for (k, panel) in panels.iter().enumerate() {
        let (row, col) = (k / 3, k % 3);
        // x: RHS evaluations (top row) or CPU seconds (bottom row)
        let x_of = |p: &Point| {
            if row == 0 {
                p.evals as f64
            } else {
                p.cpu_s
            }
        };
        // exact agreement (error 0) is drawn at the axis floor, 1e−13
        let y_of = |p: &Point| p.err[col].max(1e-13);
        let (x0, x1) = points
            .iter()
            .map(x_of)
            .fold((f64::INFINITY, 0.0f64), |(a, b), x| (a.min(x), b.max(x)));
        let (y0, y1) = points
            .iter()
            .map(y_of)
            .fold((f64::INFINITY, 0.0f64), |(a, b), y| (a.min(y), b.max(y)));
        let mut chart = ChartBuilder::on(panel)
            .caption(titles[col], ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(
                (x0 * 0.8..x1 * 1.25).log_scale(),
                (y0 * 0.5..y1 * 2.0).log_scale(),
            )?;
        chart
            .configure_mesh()
            .x_desc(if row == 0 { "RHS evaluations" } else { "CPU s" })
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .x_label_formatter(&|v| {
                if row == 0 {
                    format!("{v:.0}")
                } else {
                    format!("{v:.2}")
                }
            })
            .label_style(("sans-serif", 14))
            .draw()?;
        for (i, name) in ["merson", "tsit5"].iter().enumerate() {
            let pts: Vec<(f64, f64)> = points
                .iter()
                .filter(|p| p.integrator == *name)
                .map(|p| (x_of(p), y_of(p)))
                .collect();
            let c = colours[i];
            chart
                .draw_series(LineSeries::new(pts.clone(), c.stroke_width(2)))?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c));
            chart.draw_series(pts.iter().map(|&p| Circle::new(p, 4, c.filled())))?;
        }
        chart
            .configure_series_labels()
            .background_style(WHITE)
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()?;
    }
    root.present()?;
    drop(panels);
    drop(root);
    // what plotters' file backend did (its `bitmap_encoder` feature is off, Cargo.toml)
    image::save_buffer(path, &buf, w, h, image::ColorType::Rgb8)?;
    eprintln!("wrote {path}");
    Ok(())
}
