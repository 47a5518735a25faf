//! The paper example's emptying, rigid and elastic: `cargo run --release --example
//! elastic_arrest [EA_N]` (EA default 900 N) draws `docs/figures/elastic-arrest.png`, the
//! tension at Ĉ around the emptying for the rigid arrest and the elastic one, and prints the
//! figures quoted in `docs/physics.md`: the peaks, Δv (L̇ just before the emptying, from the
//! timeseries) and the wave result Δv·√(EA·ρ).

use cablesweep::output::plots::register_fonts;
use cablesweep::{simulate, Run, RunOptions, Scenario};
use plotters::prelude::*;
use std::path::Path;

fn run(ea: Option<f64>) -> Run {
    let mut sc = Scenario::paper_example();
    sc.cable.axial_stiffness_n = ea;
    let model = cablesweep::Model::new(&sc).expect("valid model");
    let r = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
    r
}

/// The tension at Ĉ in [t0, t1], floored at `floor` for the log axis (slack → the floor).
fn window(r: &Run, t0: f64, t1: f64, floor: f64) -> Vec<(f64, f64)> {
    r.timeseries
        .iter()
        .filter(|x| x.t_s >= t0 && x.t_s <= t1 && x.tension_c_n.is_finite())
        .map(|x| (x.t_s, x.tension_c_n.max(floor)))
        .collect()
}

fn main() {
    let ea: f64 = std::env::args()
        .nth(1)
        .map(|a| a.parse().expect("EA in N"))
        .unwrap_or(900.0);
    let rho = Scenario::paper_example().cable.linear_density_kg_m;
    let rigid = run(None);
    let elastic = run(Some(ea));
    let t_empty = elastic
        .summary
        .container_empty_s
        .expect("the container empties");
    let before = elastic
        .timeseries
        .iter()
        .find(|x| x.event == "before:container_empty")
        .unwrap();
    let dv = before.first_link_rate_mps;
    let wave = dv * (ea * rho).sqrt();
    let (sr, se) = (&rigid.summary, &elastic.summary);
    println!("container empty at t = {t_empty:.6} s, Δv = L̇ before = {dv:.3} m/s");
    println!(
        "rigid:   before {:.3} N, after {:.1} N at t = {:.4} s, impulse {:.4} N·s",
        sr.max_tension_before_empty_n,
        sr.max_tension_after_empty_n.unwrap(),
        sr.t_max_tension_c_s,
        sr.arrest_impulse_n_s
    );
    println!(
        "elastic: before {:.3} N, after {:.2} N at t = {:.4} s (EA = {ea} N)",
        se.max_tension_before_empty_n,
        se.max_tension_after_empty_n.unwrap(),
        se.t_max_tension_c_s
    );
    println!("wave result Δv·√(EA·ρ) = {wave:.2} N");
    let stretch = elastic
        .timeseries
        .iter()
        .filter(|x| x.t_s >= t_empty)
        .map(|x| x.first_link_m)
        .fold(0.0, f64::max);
    let l_e = elastic
        .timeseries
        .iter()
        .find(|x| x.event == "after:container_empty")
        .unwrap()
        .first_link_m;
    println!("end element: L_e = {l_e:.6} m, longest {stretch:.3} m");
    // T_C = k·(L − L_e) on every stretched row: k (and so M_eff = EA·ρ/k) from the peak row
    let peak = elastic
        .timeseries
        .iter()
        .filter(|x| x.t_s >= t_empty)
        .max_by(|a, b| a.tension_c_n.total_cmp(&b.tension_c_n))
        .unwrap();
    let k = peak.tension_c_n / (peak.first_link_m - l_e);
    let m_eff = ea * rho / k;
    let (ell, c) = (m_eff / rho, (ea / rho).sqrt());
    println!(
        "k = {k:.3} N/m, M_eff = {m_eff:.5} kg, ℓ_eff = {ell:.2} m, c = {c:.0} m/s: quarter period (π/2)ℓ/c = {:.1} ms, wave transit 2ℓ/c = {:.1} ms; the peak {:.1} ms after the emptying",
        1e3 * std::f64::consts::FRAC_PI_2 * ell / c,
        2e3 * ell / c,
        1e3 * (peak.t_s - t_empty)
    );

    let (t0, t1, floor) = (t_empty - 0.05, t_empty + 0.35, 1.0);
    let path = Path::new("docs/figures/elastic-arrest.png");
    register_fonts();
    let (w, h) = (1200, 700);
    let mut buf = vec![0u8; w as usize * h as usize * 3];
    let root = BitMapBackend::with_buffer(&mut buf, (w, h)).into_drawing_area();
    root.fill(&WHITE).unwrap();
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("Paper example: tension at Ĉ around the emptying (t = {t_empty:.3} s)"),
            ("sans-serif", 26),
        )
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(t0..t1, (floor..3000.0).log_scale())
        .unwrap();
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("tension at Ĉ (N, log; slack drawn at 1 N)")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .unwrap();
    let red = RGBColor(200, 30, 30);
    let blue = RGBColor(30, 90, 200);
    chart
        .draw_series(LineSeries::new(
            window(&rigid, t0, t1, floor),
            red.stroke_width(2),
        ))
        .unwrap()
        .label(format!(
            "rigid arrest (the paper): peak {:.0} N, a model artefact",
            sr.max_tension_after_empty_n.unwrap()
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], red.stroke_width(2)));
    chart
        .draw_series(LineSeries::new(
            window(&elastic, t0, t1, floor),
            blue.stroke_width(2),
        ))
        .unwrap()
        .label(format!(
            "elastic arrest, EA = {ea} N: peak {:.1} N",
            se.max_tension_after_empty_n.unwrap()
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], blue.stroke_width(2)));
    let grey = RGBColor(90, 90, 90);
    chart
        .draw_series(DashedLineSeries::new(
            [(t0, wave), (t1, wave)],
            10,
            6,
            grey.stroke_width(1),
        ))
        .unwrap()
        .label(format!(
            "wave result Δv·√(EA·ρ) = {wave:.1} N (Δv = {dv:.1} m/s)"
        ))
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], grey.stroke_width(1)));
    chart
        .draw_series(DashedLineSeries::new(
            [(t_empty, floor), (t_empty, 3000.0)],
            4,
            4,
            BLACK.stroke_width(1),
        ))
        .unwrap();
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 18))
        .background_style(WHITE.mix(0.9))
        .border_style(BLACK)
        .draw()
        .unwrap();
    root.present().unwrap();
    drop(chart);
    drop(root);
    // what plotters' file backend did (its `bitmap_encoder` feature is off, Cargo.toml)
    image::save_buffer(path, &buf, w, h, image::ColorType::Rgb8).unwrap();
    println!("wrote {}", path.display());
}
