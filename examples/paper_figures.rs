//! Regenerates the figures and numbers of `docs/paper-comparison.md`:
//! `cargo run --release --example paper_figures` writes `docs/figures/*.png` and prints the
//! comparison table (markdown) on stdout.

use cablesweep::output::plots::{snapshots_plot, tension_plot};
use cablesweep::scenario::parse_override_value;
use cablesweep::{simulate, Model, Run, RunOptions, Scenario};
use std::path::Path;

fn run(file: &str, overrides: &[(&str, &str)]) -> (Model, Run) {
    let text = std::fs::read_to_string(file).expect("scenario file");
    let ov: Vec<(String, toml::Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), parse_override_value(v)))
        .collect();
    let sc = Scenario::from_toml_with_overrides(&text, &ov).expect("valid scenario");
    let model = Model::new(&sc).expect("valid model");
    let r = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(r.summary.status, "ok", "{file}: {}", r.summary.reason);
    (model, r)
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| format!("{v:.3} s"))
        .unwrap_or_else(|| "never".into())
}

fn main() {
    let dir = Path::new("docs/figures");
    std::fs::create_dir_all(dir).unwrap();
    let (m4, r4) = run("scenarios/paper-tbar4.toml", &[]);
    let (_, r40) = run("scenarios/paper-tbar40.toml", &[]);
    let (md, rd) = run("scenarios/paper-disconnect.toml", &[]);
    let (mp, rp) = run("scenarios/paper-planar.toml", &[]);
    let (_, runl) = run(
        "scenarios/paper-tbar4.toml",
        &[("platform_c.container_m", "1e6")],
    );
    tension_plot(
        &dir.join("fig4-tension.png"),
        &[("T̄ = 4 N", &r4), ("T̄ = 40 N", &r40)],
    )
    .unwrap();
    snapshots_plot(&dir.join("fig3-snapshots.png"), &m4, &r4).unwrap();
    tension_plot(
        &dir.join("fig7-tension-disconnect.png"),
        &[("disconnection at 3 s", &rd)],
    )
    .unwrap();
    snapshots_plot(&dir.join("fig6-snapshots-disconnect.png"), &md, &rd).unwrap();
    snapshots_plot(&dir.join("planar-snapshots.png"), &mp, &rp).unwrap();
    let max_z = rp.snapshots.iter().map(|s| s.z_m.abs()).fold(0.0, f64::max);
    let after_disc = rd
        .timeseries
        .iter()
        .filter(|r| r.t_s > 3.0 + 1e-9)
        .map(|r| r.tension_c_n.abs())
        .fold(0.0, f64::max);
    let s4 = &r4.summary;
    let s40 = &r40.summary;
    println!("| quantity | paper | cablesweep |");
    println!("|---|---|---|");
    println!(
        "| payout from C starts (T̄ = 4 N) | not stated | {} |",
        opt(s4.payout_start_s)
    );
    println!(
        "| container (60 m) empty (T̄ = 4 N) | ≈ 2.8 s | {} |",
        opt(s4.container_empty_s)
    );
    println!("| links from C at 4 s | 60 | {} |", s4.links_c);
    println!(
        "| links from P at 4 s | 112 (50 × 1 m + 62 × 4 m) | {} ({} m) |",
        s4.links_p, s4.payout_p_m
    );
    println!("| links at 4 s | 172 | {} |", s4.n_links_end);
    println!(
        "| payout from C with T̄ = 40 N | none | {} |",
        opt(s40.payout_start_s)
    );
    println!(
        "| peak tension at Ĉ, T̄ = 40 N | below 15 N | {:.2} N at {:.3} s |",
        s40.max_tension_c_n, s40.t_max_tension_c_s
    );
    println!("| peak tension at Ĉ, T̄ = 4 N (after the arrest) | jump at container empty | {:.1} N at {:.3} s |", s4.max_tension_c_n, s4.t_max_tension_c_s);
    println!(
        "| arrest impulse / energy dissipated | not stated | {:.3} N·s / {:.2} J |",
        s4.arrest_impulse_n_s, s4.arrest_energy_loss_j
    );
    println!("| cable needed from C to hold 4 N to 4 s (unlimited container) | 77 m | {:.2} m ({} whole 1 m links) |", runl.summary.payout_c_m, runl.summary.payout_c_m.ceil());
    println!("| tension at Ĉ after disconnection at 3 s | drops to 0 | max {after_disc:.1e} N after 3 s |");
    println!("| planar case: max \\|z\\| of any point (q̄ ≡ 0) | 0 | {max_z:.1e} m |");
    println!(
        "| steps / RHS evaluations (T̄ = 4 N) | not stated | {} / {} |",
        s4.steps, s4.rhs_evals
    );
    println!(
        "| max tip distance from TP | no drift | {:.1e} m |",
        s4.max_tip_drift_m
    );
}
