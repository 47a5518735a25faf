//! The two integrators on the paper example: Tsitouras 5(4) (FSAL, dense output, events
//! located on the interpolant then made exact) against Kutta–Merson and a tight reference.
//! (The tableau's convergence orders are tested in src/integrate.rs.)

use cablesweep::output::Run;
use cablesweep::{scenario, simulate, Model, RunOptions, Scenario};
use std::sync::OnceLock;

fn run_with(file: &str, overrides: &[(&str, &str)]) -> Run {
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
    run
}

fn tbar4(integrator: &str) -> &'static Run {
    static MERSON: OnceLock<Run> = OnceLock::new();
    static TSIT5: OnceLock<Run> = OnceLock::new();
    let cell = if integrator == "merson" {
        &MERSON
    } else {
        &TSIT5
    };
    cell.get_or_init(|| {
        run_with(
            "paper-tbar4.toml",
            &[("simulation.integrator", &format!("\"{integrator}\""))],
        )
    })
}

#[test]
fn tsit5_agrees_with_merson_on_events_and_link_counts() {
    let (m, t) = (&tbar4("merson").summary, &tbar4("tsit5").summary);
    // both at the default rtol 1e−6: each method's event times are within ~1e−8 s of a
    // reference (docs/performance.md), so 1e−6 s (the bound) has a factor 50 of room
    let start = (t.payout_start_s.unwrap() - m.payout_start_s.unwrap()).abs();
    assert!(start <= 1e-6, "payout start differs by {start:e} s");
    let empty = (t.container_empty_s.unwrap() - m.container_empty_s.unwrap()).abs();
    assert!(empty <= 1e-6, "container empty differs by {empty:e} s");
    assert_eq!(t.links_c, m.links_c, "links from C");
    assert_eq!(t.links_p, m.links_p, "links from P");
    assert_eq!(t.n_links_end, m.n_links_end);
    // FSAL: fewer evaluations than Merson's five per step (a regression guard, not a
    // measurement: the prototype needed 0.53× at this rtol)
    assert!(
        t.rhs_evals < m.rhs_evals,
        "tsit5 {} vs merson {} evaluations",
        t.rhs_evals,
        m.rhs_evals
    );
}

/// The 60th split at C coincides with the container emptying (60 m in 1 m links). Located on
/// the interpolant alone, the two roots fell apart and the arrest came before the last split
/// (the prototype's T̄ = 4 N peak was 39 % low): the exact final step onto the event keeps the
/// split first, at the same instant, and the peak with it.
#[test]
fn tsit5_splits_at_exhaustion_first_and_keeps_the_arrest_peak() {
    let run = tbar4("tsit5");
    let t_empty = run.summary.container_empty_s.unwrap();
    let i_empty = run
        .events
        .iter()
        .position(|e| e.kind == "container_empty")
        .unwrap();
    let i_split = run
        .events
        .iter()
        .rposition(|e| e.kind == "split_c")
        .unwrap();
    assert!(i_split < i_empty, "the split must come first");
    assert_eq!(
        run.events[i_split].t_s, t_empty,
        "the last split at exhaustion"
    );
    assert_eq!(run.summary.links_c, 60, "60 m in 1 m links");
    // the arrest's peak from the two integrators: the same physics, sampled at the same
    // event instants to ~1e−8 s; 1e−4 relative is far inside the 39 % failure and well
    // outside either method's error at rtol 1e−6
    let (pm, pt) = (
        tbar4("merson").summary.max_tension_c_n,
        run.summary.max_tension_c_n,
    );
    assert!(
        (pt - pm).abs() <= 1e-4 * pm,
        "T̄ = 4 N peak: tsit5 {pt} N, merson {pm} N"
    );
}

/// The T̄ = 40 N peak (no payout) at the default rtol 1e−6 of both integrators, within 1e−7
/// relative of a tight reference (Tsitouras at rtol 1e−10, atol 1e−12: its own error there is
/// ~1e−11, far below the bound). Both measured ~1e−8 (docs/performance.md); an RMS error
/// norm at the same rtol gave 2.4e−7 for Tsitouras, and fails this test.
#[test]
fn tbar40_peak_matches_a_tight_reference() {
    let reference = run_with(
        "paper-tbar40.toml",
        &[
            ("simulation.integrator", "\"tsit5\""),
            ("simulation.rtol", "1e-10"),
            ("simulation.atol", "1e-12"),
        ],
    )
    .summary
    .max_tension_c_n;
    for integrator in ["merson", "tsit5"] {
        let peak = run_with(
            "paper-tbar40.toml",
            &[("simulation.integrator", &format!("\"{integrator}\""))],
        )
        .summary
        .max_tension_c_n;
        let rel = (peak - reference).abs() / reference;
        assert!(
            rel <= 1e-7,
            "{integrator}: peak {peak} N vs {reference} N ({rel:e})"
        );
    }
}

/// An unknown integrator is bad input: exit 2, one line naming the field, nothing written.
#[test]
fn unknown_integrator_is_rejected() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_cablesweep"))
        .args(["run", "--quiet", "--out"])
        .arg(&out)
        .args(["--set", "simulation.integrator=rk4"])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {stderr}");
    assert_eq!(stderr.trim().lines().count(), 1, "stderr: {stderr}");
    assert!(
        stderr.contains("`simulation.integrator`"),
        "stderr: {stderr}"
    );
    assert!(!out.exists(), "nothing may be written");
}
