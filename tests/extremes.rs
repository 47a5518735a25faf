//! Issue 17 items 3–5: extremes located on the dense output (independent of the output
//! interval), compression made visible, and the tension envelope along the cable.

use cablesweep::output::Run;
use cablesweep::{scenario, simulate, Model, RunOptions, Scenario};

fn run_with(file: &str, overrides: &[(&str, &str)]) -> (Model, Run) {
    let text = std::fs::read_to_string(format!("{}/scenarios/{file}", env!("CARGO_MANIFEST_DIR")))
        .unwrap();
    let ov: Vec<(String, toml::Value)> = overrides
        .iter()
        .map(|(k, v)| (k.to_string(), scenario::parse_override_value(v)))
        .collect();
    let sc = Scenario::from_toml_with_overrides(&text, &ov).unwrap();
    let model = Model::new(&sc).unwrap();
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(run.summary.status, "ok", "{file}: {}", run.summary.reason);
    (model, run)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs())
}

/// The peak of sampled values by the parabola through the largest sample and its two
/// neighbours (the test's own oracle of a smooth maximum between samples: its error is
/// O(Δt³·T‴), far below the grid's O(Δt²·T″)).
fn parabolic_peak(samples: &[(f64, f64)]) -> f64 {
    let (k, _) = samples
        .iter()
        .enumerate()
        .filter(|(_, s)| s.1.is_finite())
        .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
        .unwrap();
    let (t0, f0) = samples[k - 1];
    let (t1, f1) = samples[k];
    let (t2, f2) = samples[k + 1];
    // Lagrange parabola through the three, evaluated at its vertex
    let d1 = (f1 - f0) / (t1 - t0);
    let d2 = (f2 - f1) / (t2 - t1);
    let a = (d2 - d1) / (t2 - t0);
    let b = d1 - a * (t0 + t1);
    let tv = -b / (2.0 * a);
    f0 + d1 * (tv - t0) + a * (tv - t0) * (tv - t1)
}

/// The paper example at EA = 140 kN: the arrest peak, between output samples, was 434.7 N
/// on the 5 ms grid and 508.7 N on a 0.1 ms one (issue 17). Located on the dense output it
/// is the same for both intervals: each run locates the same extremum of the same step's
/// interpolant to value_tol = rtol · tension (1e−7 relative); the grid only adds samples
/// of the same interpolant, which can pass the located value by at most that tolerance. So
/// the two agree to 1e−6 (ten tolerances; the acceptance asks for 0.5 %). Against the test's
/// own parabola through the 0.1 ms samples around the peak (error O(Δt³ T‴): the peak's
/// curvature time is ≈ 1 ms, so ≈ (0.1/1)³ ≈ 1e−3 of the 0.1 ms grid's dip, which is itself
/// ≈ 1 %): 1e−4.
#[test]
fn the_arrest_peak_does_not_depend_on_the_output_interval() {
    let ea = ("cable.axial_stiffness_n", "140000");
    let (_, coarse) = run_with("paper-tbar4.toml", &[ea]);
    let (_, fine) = run_with(
        "paper-tbar4.toml",
        &[ea, ("simulation.output_interval_s", "0.0001")],
    );
    let a = coarse.summary.max_tension_after_empty_n.unwrap();
    let b = fine.summary.max_tension_after_empty_n.unwrap();
    assert!(rel(a, b) <= 1e-6, "5 ms: {a} N, 0.1 ms: {b} N");
    // the located peak bounds every grid sample of both runs after the emptying (the
    // samples are of the same interpolant: above it by at most value_tol, 1e-7 relative;
    // with the single spring the grid maxima were 434.7 and 508.7 N, the elastic line's
    // peak is lower, docs/physics.md)
    let empty = coarse.summary.container_empty_s.unwrap();
    for run in [&coarse, &fine] {
        let grid_max = run
            .timeseries
            .iter()
            .filter(|r| r.event.is_empty() && r.t_s >= empty)
            .map(|r| r.tension_c_n)
            .fold(f64::NEG_INFINITY, f64::max);
        assert!(
            a >= grid_max * (1.0 - 1e-6),
            "{a} N below a grid sample {grid_max} N"
        );
    }
    let samples: Vec<(f64, f64)> = fine
        .timeseries
        .iter()
        .filter(|r| r.event.is_empty())
        .map(|r| (r.t_s, r.tension_c_n))
        .collect();
    let oracle = parabolic_peak(&samples);
    // with the elastic line the peak at C is a wave front's arrival, rising over about one
    // segment transit (0.56 L0/c): not the smooth maximum whose parabola error is O(Δt³ T‴),
    // so the parabola overshoots it (measured 0.38 %); the acceptance's 0.5 % bounds it
    assert!(
        rel(a, oracle) <= 5e-3,
        "located {a} N, parabola through the 0.1 ms samples {oracle} N"
    );
    assert_eq!(coarse.summary.max_tension_c_n, coarse.summary.max_tension_n);
    // the cost: probes are a small part of the evaluations (measured ≈ 1 %, docs/performance.md)
    let s = &coarse.summary;
    assert!(
        (s.extreme_probe_evals as f64) < 0.05 * s.rhs_evals as f64,
        "{} probes of {} evaluations",
        s.extreme_probe_evals,
        s.rhs_evals
    );
}

/// T̄ = 40 N (no payout): the tension before the emptying (the whole run) and the least
/// clearance to Ĉ, on a 5 ms and a 0.1 ms grid. The maximum sits at an event row on both
/// (old and new code agree on it); the clearance's minimum falls between samples and moved
/// by 2.6e−4 relative between the grids on the old code. Located, both agree to 1e−6 (as
/// above: ten location tolerances of rtol = 1e−7; the acceptance asks 0.1 % for the tension).
#[test]
fn the_tension_and_clearances_at_40_n_do_not_depend_on_the_output_interval() {
    let (_, coarse) = run_with("paper-tbar40.toml", &[]);
    let (_, fine) = run_with(
        "paper-tbar40.toml",
        &[("simulation.output_interval_s", "0.0001")],
    );
    let (a, b) = (&coarse.summary, &fine.summary);
    assert!(
        rel(a.max_tension_before_empty_n, b.max_tension_before_empty_n) <= 1e-6,
        "{} vs {}",
        a.max_tension_before_empty_n,
        b.max_tension_before_empty_n
    );
    for (name, x, y) in [
        (
            "min_clearance_c_m",
            a.min_clearance_c_m,
            b.min_clearance_c_m,
        ),
        (
            "min_clearance_p_m",
            a.min_clearance_p_m,
            b.min_clearance_p_m,
        ),
        ("min_tension_n", a.min_tension_n, b.min_tension_n),
    ] {
        assert!(rel(x, y) <= 1e-6, "{name}: 5 ms {x}, 0.1 ms {y}");
    }
    assert!(a.max_tension_after_empty_n.is_none());
}

/// The planar example: the tension at Ĉ reaches −12.4 N on the 5 ms grid at 1.985 s
/// (issue 17), a push the rigid chain carries and a fibre cannot. The located minimum is at
/// least that deep, near that time, in the summary with its link; the compression flag and
/// note are set, and `run` prints the note.
#[test]
fn the_planar_example_reports_its_compression() {
    let (_, run) = run_with("paper-planar.toml", &[]);
    let s = &run.summary;
    assert!(s.min_tension_n <= -12.4, "{}", s.min_tension_n);
    assert!(
        (s.t_min_tension_s - 1.985).abs() < 0.01,
        "{}",
        s.t_min_tension_s
    );
    assert!(s.min_tension_link_id.is_some());
    assert!(s.compression, "{s:?}");
    assert!(
        s.health_note.starts_with("compression"),
        "{}",
        s.health_note
    );
    // the grid's least tension at Ĉ is no deeper than the located one
    let grid_min = run
        .timeseries
        .iter()
        .map(|r| r.tension_c_n)
        .fold(f64::INFINITY, f64::min);
    assert!(
        s.min_tension_n <= grid_min,
        "{} vs {grid_min}",
        s.min_tension_n
    );

    let out = std::env::temp_dir().join(format!("cablesweep-extremes-{}", std::process::id()));
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cablesweep"))
        .args(["run", "--out"])
        .arg(&out)
        .arg(format!(
            "{}/scenarios/paper-planar.toml",
            env!("CARGO_MANIFEST_DIR")
        ))
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{stdout}");
    assert!(stdout.contains("health note: compression"), "{stdout}");
    assert!(stdout.contains("min tension: -"), "{stdout}");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(json["min_tension_n"].as_f64().unwrap() < 0.0);
    assert_eq!(json["compression"], true);
    assert!(out.join("envelope.csv").is_file());
    // the envelope figure decodes at its size (1200 × 700, src/output/envelope_plot.rs)
    let file = std::fs::File::open(out.join("envelope.png")).unwrap();
    let reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .expect("envelope.png is a PNG");
    assert_eq!(reader.info().size(), (1200, 700));
    let _ = std::fs::remove_dir_all(&out);
}

/// The paper example at T̄ = 4 N keeps its chain in tension (no compression note), with a
/// least tension that is a real number.
#[test]
fn the_paper_example_has_no_compression_note() {
    let (_, run) = run_with("paper-tbar4.toml", &[]);
    let s = &run.summary;
    assert!(s.min_tension_n.is_finite());
    assert!(!s.compression, "{}", s.health_note);
    assert!(s.health_note.is_empty());
}

/// The envelope (envelope.csv) against the run's other records: one row per link in chain
/// order, contiguous in arc length from Ĉ to the cable's end (the links' lengths of
/// links.csv); its largest maximum is the summary's max_tension_n in the summary's link,
/// whose middle is max_tension_arc_m; each link's maximum is links.csv's peak; its least
/// minimum the summary's min_tension_n; every output sample's largest tension lies within
/// the envelope (the samples are observations too: exactly); the window from the emptying
/// on is within the run's.
#[test]
fn the_envelope_agrees_with_the_summary_and_the_samples() {
    let (_, run) = run_with("paper-tbar4.toml", &[("cable.axial_stiffness_n", "14000")]);
    let (s, env) = (&run.summary, &run.envelope);
    assert_eq!(env.len(), run.links.len());
    assert_eq!(env[0].arc_start_m, 0.0);
    for w in env.windows(2) {
        assert_eq!(w[0].arc_end_m, w[1].arc_start_m);
    }
    let total: f64 = run.links.iter().map(|l| l.length_m).sum();
    let end = env.last().unwrap().arc_end_m;
    // the same lengths summed in another order: rounding only
    assert!(rel(end, total) < 1e-12, "{end} vs {total}");
    let top = env
        .iter()
        .max_by(|a, b| a.max_tension_n.total_cmp(&b.max_tension_n))
        .unwrap();
    assert_eq!(top.max_tension_n, s.max_tension_n);
    assert_eq!(Some(top.link_id), s.max_tension_link_id);
    assert_eq!(top.t_max_tension_s, s.t_max_tension_s);
    assert_eq!(s.max_tension_arc_m, 0.5 * (top.arc_start_m + top.arc_end_m));
    let least = env
        .iter()
        .map(|r| r.min_tension_n)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(least, s.min_tension_n);
    for r in env {
        let l = run.links.iter().find(|l| l.link_id == r.link_id).unwrap();
        if r.max_tension_n > 0.0 {
            assert_eq!(
                (l.peak_tension_n, l.peak_tension_s),
                (r.max_tension_n, r.t_max_tension_s)
            );
        }
        assert!(r.min_tension_n <= r.max_tension_n);
        if r.max_tension_after_empty_n.is_finite() {
            assert!(r.max_tension_after_empty_n <= r.max_tension_n);
            assert!(r.min_tension_after_empty_n >= r.min_tension_n);
            assert!(r.t_max_tension_after_empty_s >= s.container_empty_s.unwrap());
        }
    }
    assert!(env.iter().any(|r| r.max_tension_after_empty_n.is_finite()));
    assert_eq!(Some(s.max_tension_n), s.max_tension_after_empty_n);
    for row in &run.timeseries {
        assert!(row.max_tension_n <= s.max_tension_n, "t = {}", row.t_s);
    }
}
