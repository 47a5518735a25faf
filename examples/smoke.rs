use cablesweep::*;
fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).cloned().filter(|p| !p.is_empty());
    let text = match &path {
        Some(p) => std::fs::read_to_string(p).unwrap(),
        None => scenario::PAPER_EXAMPLE_TOML.to_string(),
    };
    let overrides: Vec<(String, toml::Value)> = args
        .iter()
        .skip(2)
        .map(|a| {
            let (k, v) = a.split_once('=').unwrap();
            (k.to_string(), scenario::parse_override_value(v))
        })
        .collect();
    let sc = Scenario::from_toml_with_overrides(&text, &overrides).unwrap();
    let model = Model::new(&sc).unwrap();
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    println!("{}", serde_json::to_string_pretty(&run.summary).unwrap());
    for e in run.events.iter().filter(|e| e.kind != "release_p").take(40) {
        println!(
            "{:.6} {} n={} T={:.4}",
            e.t_s, e.kind, e.n_links, e.tension_c_n
        );
    }
    for r in run.timeseries.iter().step_by(40) {
        println!(
            "{:.3} Tc={:.4} payout={:.3} lc={} lp={} maxT={:.3} drift={:.2e} v={:.2}",
            r.t_s,
            r.tension_c_n,
            r.payout_c_m,
            r.links_c,
            r.links_p,
            r.max_tension_n,
            r.tip_drift_m,
            r.release_speed_mps
        );
    }
}
