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

// ------------------------------------------------------------ step control (issue 19 item 7)

/// The error norm is the max over components of |err| / (atol + rtol·max(|y0|, |y1|)) (Hairer's
/// mixed scale, in the max norm): hand-computed values, with one component where only |y1|
/// makes the scale (a norm scaled by |y0| alone would give 1 000 there) and one exactly at the
/// boundary. Compared to 1e-15 relative: each component is one division of exact inputs.
#[test]
fn error_norm_is_the_mixed_max_norm() {
    use cablesweep::integrate::error_norm;
    let (rtol, atol) = (1e-3, 1e-6);
    let y0 = [1.0, 0.0, 0.0, -4.0];
    let y1 = [1.0, -3.0, 10.0, 2.0];
    // scales: 1.001e-3, 3.001e-3, 1.0001e-2, 4.001e-3
    let err = [1e-6, -2e-6, 1e-3, 4.001e-3];
    let want: f64 = [
        1e-6 / 1.001e-3,
        2e-6 / 3.001e-3,
        1e-3 / 1.0001e-2,
        4.001e-3 / (atol + rtol * 4.0),
    ]
    .into_iter()
    .fold(0.0, f64::max);
    let got = error_norm(&err, &y0, &y1, rtol, atol);
    assert!((got - want).abs() <= 1e-15 * want, "{got} vs {want}");
    assert!(
        (got - 1.0).abs() < 1e-12,
        "the last component sits on the boundary: {got}"
    );
    // the third component alone: scaled by |y1| = 10, not by |y0| = 0
    let third = error_norm(&err[2..3], &y0[2..3], &y1[2..3], rtol, atol);
    assert!((third - 1e-3 / 1.0001e-2).abs() < 1e-15, "{third}");
    // nothing to measure → no error
    assert_eq!(error_norm(&[], &[], &[], rtol, atol), 0.0);
}

/// A NaN or infinite error anywhere rejects the step: the norm is +∞ whatever the other
/// components are (a NaN must not be lost by `max`, which ignores NaN operands).
#[test]
fn error_norm_of_a_nan_or_infinite_error_is_infinite() {
    use cablesweep::integrate::error_norm;
    let y = [1.0; 3];
    for bad in [f64::NAN, f64::INFINITY, -f64::INFINITY] {
        for at in 0..3 {
            let mut err = [1e-9; 3];
            err[at] = bad;
            let en = error_norm(&err, &y, &y, 1e-6, 1e-8);
            assert_eq!(en, f64::INFINITY, "err[{at}] = {bad}: {en}");
        }
    }
}

/// The step factor 0.9·en^(−1/5) limited to [0.2, 5]: exact values where en^(−1/5) is exact
/// (en = 1 → 0.9; en = 32 → 0.45; en = 1/32 → 1.8), the limits at both ends, the limit for a
/// zero or infinite norm (from a NaN error, see above), and monotone in between.
#[test]
fn step_factor_is_the_limited_fifth_root() {
    use cablesweep::integrate::step_factor;
    // powf of exact powers of two is exact to an ulp or two: 4 ulps of slack
    let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * b;
    assert!(close(step_factor(1.0), 0.9), "{}", step_factor(1.0));
    assert!(close(step_factor(32.0), 0.45), "{}", step_factor(32.0));
    assert!(
        close(step_factor(1.0 / 32.0), 1.8),
        "{}",
        step_factor(1.0 / 32.0)
    );
    // growth limited to 5 (reached below en = (0.9/5)^5 ≈ 1.9e-4), shrinking to 0.2
    assert_eq!(step_factor(0.0), 5.0);
    assert_eq!(step_factor(1e-6), 5.0);
    assert_eq!(step_factor(1e6), 0.2);
    assert_eq!(step_factor(f64::INFINITY), 0.2);
    let mut last = f64::INFINITY;
    for k in -40..=40 {
        let f = step_factor(10f64.powf(k as f64 / 8.0));
        assert!(
            (0.2..=5.0).contains(&f) && f <= last,
            "not monotone at 1e{k}/8: {f}"
        );
        last = f;
    }
}

/// The norm is taken in four lanes plus a remainder (src/integrate.rs): whatever the length
/// (0 to 13, so every lane and every remainder length occurs) and wherever the worst component
/// or a NaN sits, the result is the plain max over components (computed here in one loop) or
/// +∞. Exact: max is exact, and each ratio is the same two operations on the same inputs.
#[test]
fn error_norm_finds_the_worst_component_in_any_lane() {
    use cablesweep::integrate::error_norm;
    let (rtol, atol) = (1e-6, 1e-8);
    let plain = |err: &[f64], y0: &[f64], y1: &[f64]| {
        let mut m = 0.0f64;
        for i in 0..err.len() {
            m = m.max(err[i].abs() / (atol + rtol * y0[i].abs().max(y1[i].abs())));
        }
        m
    };
    for n in 0..=13usize {
        let y0: Vec<f64> = (0..n).map(|i| (i as f64 - 5.0) * 0.7).collect();
        let y1: Vec<f64> = (0..n).map(|i| 3.0 - i as f64 * 0.4).collect();
        for worst in 0..n {
            let err: Vec<f64> = (0..n)
                .map(|i| {
                    if i == worst {
                        -3e-6
                    } else {
                        1e-9 * (i as f64 + 1.0)
                    }
                })
                .collect();
            let want = plain(&err, &y0, &y1);
            assert!(want > 0.1, "the chosen component dominates");
            assert_eq!(
                error_norm(&err, &y0, &y1, rtol, atol),
                want,
                "n={n} worst={worst}"
            );
            let mut bad = err.clone();
            bad[worst] = f64::NAN;
            assert_eq!(
                error_norm(&bad, &y0, &y1, rtol, atol),
                f64::INFINITY,
                "n={n}: NaN at {worst}"
            );
        }
    }
}
