//! Whole runs of the paper example (`scenarios/paper-*.toml`): the tip stays on TP, the payout
//! logic at C (tension capped at T̄ while paying, never above it before the container is empty,
//! no payout at T̄ = 40 N), consistent link and length bookkeeping, the planar case stays in
//! its plane, and disconnection.

use cablesweep::output::{Run, TimeseriesRow};
use cablesweep::state::Origin;
use cablesweep::{scenario, simulate, Model, RunOptions, Scenario};
use std::sync::OnceLock;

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

/// The full paper example, T̄ = 4 N, 0–4 s (about 1 s of wall time in release).
fn tbar4() -> &'static (Model, Run) {
    static RUN: OnceLock<(Model, Run)> = OnceLock::new();
    RUN.get_or_init(|| run_with("paper-tbar4.toml", &[]))
}

fn count(run: &Run, kind: &str) -> usize {
    run.events.iter().filter(|e| e.kind == kind).count()
}

/// A relative slack for "equals T̄": the paying mode imposes T̄ as the base force, so only
/// round-off separates the two.
const ROUND: f64 = 1e-12;

#[test]
fn tip_stays_on_tp() {
    let (_, run) = tbar4();
    // The bound. The tip is integrated, not projected: only integration error
    // (rtol 1e−7 on ~300 m of cable) and the releases (new tip = P̄ up to |ġ|·1e−9 s ≈ 1e−7 m)
    // move it off TP.
    assert!(
        run.summary.max_tip_drift_m <= 1e-6,
        "{}",
        run.summary.max_tip_drift_m
    );
    for r in &run.timeseries {
        assert!(r.tip_drift_m <= 1e-6, "t = {}: {}", r.t_s, r.tip_drift_m);
    }
}

/// Mode of C at each row, reconstructed from the event list: rows strictly between events
/// are unambiguous; at an event time the before-row has the old mode, the after-row the new.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Holding,
    Paying,
    Empty,
}

fn modes(run: &Run) -> Vec<Mode> {
    let changes: Vec<(f64, Mode)> = run
        .events
        .iter()
        .filter_map(|e| match e.kind.as_str() {
            "payout_start" => Some((e.t_s, Mode::Paying)),
            "payout_freeze" => Some((e.t_s, Mode::Holding)),
            "container_empty" => Some((e.t_s, Mode::Empty)),
            _ => None,
        })
        .collect();
    run.timeseries
        .iter()
        .map(|r: &TimeseriesRow| {
            let mut m = Mode::Holding;
            for &(t, to) in &changes {
                let applied = r.t_s > t || (r.t_s == t && !r.event.starts_with("before:"));
                if applied {
                    m = to;
                }
            }
            m
        })
        .collect()
}

#[test]
fn payout_caps_the_tension_at_tbar() {
    let (model, run) = tbar4();
    let tbar = model.tension_limit;
    let s = &run.summary;
    let t_start = s.payout_start_s.expect("payout from C starts at T̄ = 4 N");
    let t_empty = s.container_empty_s.expect("the container empties by 4 s");
    assert!(t_start < t_empty);
    let modes = modes(run);
    let mut paying_rows = 0;
    for (r, &m) in run.timeseries.iter().zip(&modes) {
        match m {
            // holding: the tension is a constraint force, and payout starts as soon as it
            // would exceed T̄ (located to 1e−9 s; |dT/dt| < 1e3 N/s here gives < 1e−6 N)
            Mode::Holding => assert!(
                r.tension_c_n <= tbar + 1e-6,
                "t = {} {}: holding at {} N > T̄",
                r.t_s,
                r.event,
                r.tension_c_n
            ),
            Mode::Paying => {
                paying_rows += 1;
                assert!(
                    (r.tension_c_n - tbar).abs() <= ROUND * tbar,
                    "t = {} {}: paying at {} N ≠ T̄",
                    r.t_s,
                    r.event,
                    r.tension_c_n
                );
            }
            Mode::Empty => {
                // L fixed for good: no growth, no more payout or splits
                assert_eq!(r.first_link_rate_mps, 0.0, "t = {}", r.t_s);
                assert_eq!(r.links_c, s.links_c);
                assert!((r.payout_c_m - model.container).abs() <= 1e-9);
            }
        }
        if r.t_s < t_start {
            assert_eq!(r.payout_c_m, 0.0);
            assert_eq!(r.links_c, 0);
        }
    }
    assert!(paying_rows > 100, "only {paying_rows} rows while paying");
    // the arrest makes the tension jump above T̄ (the paper's "jump in tension")
    let after = run
        .timeseries
        .iter()
        .find(|r| r.t_s == t_empty && r.event.starts_with("after:"))
        .unwrap();
    assert!(after.tension_c_n > tbar, "{}", after.tension_c_n);
    assert!(s.arrest_impulse_n_s > 0.0);
    assert!(s.arrest_energy_loss_j >= 0.0);
    assert!(s.max_tension_c_n >= after.tension_c_n);
}

#[test]
fn link_and_length_bookkeeping() {
    let (model, run) = tbar4();
    let s = &run.summary;
    let split = model.split_length;
    // links_c counts the splits, links_p the releases; the initial link is in neither
    assert_eq!(s.links_c as usize, count(run, "split_c"));
    assert_eq!(s.links_p as usize, count(run, "release_p"));
    assert_eq!(s.n_links_end, 1 + s.links_c + s.links_p);
    // 60 m container, 1 m splits: it empties exactly at the 60th split
    assert!((s.payout_c_m - model.container).abs() <= 1e-9);
    assert_eq!(s.links_c as f64, model.container / split);
    // per row: every split is preceded by one split length of growth; the growth after the
    // last split is less than one split length (no freeze in this run)
    assert_eq!(count(run, "payout_freeze"), 0);
    for w in run.timeseries.windows(2) {
        // 1e−6 m: a split located to 1e−9 s at L̇ < 1e3 m/s (the exact accounting is
        // `cable_length_is_accounted_exactly`)
        assert!(w[1].payout_c_m >= w[0].payout_c_m - 1e-6, "payout shrank");
        assert!(w[1].links_c >= w[0].links_c && w[1].links_p >= w[0].links_p);
    }
    for r in &run.timeseries {
        let extra = r.payout_c_m - r.links_c as f64 * split;
        // the split is located to 1e−9 s at L̇ < 1e3 m/s: the split link may be 1e−6 m short
        assert!(
            (-1e-6..split + 1e-6).contains(&extra),
            "t = {} {}: payout {} with {} links from C",
            r.t_s,
            r.event,
            r.payout_c_m,
            r.links_c
        );
    }
    // lengths: 50 × 1 m then 4 m from P; all links from C are one split length (± the event
    // location, as above)
    let n_p = s.links_p as f64;
    assert!((s.payout_p_m - (50.0 + 4.0 * (n_p - 50.0))).abs() <= 1e-9);
    for l in run.links.iter().filter(|l| l.origin == Origin::C) {
        assert!((l.length_m - split).abs() <= 1e-6, "{l:?}");
    }
    // conservation of cable, to the event tolerance: Σ lengths = 1 m + from C + from P
    let total: f64 = run.links.iter().map(|l| l.length_m).sum();
    let (c, p) = (s.payout_c_m, s.payout_p_m);
    assert!(
        (total - (1.0 + c + p)).abs() <= 1e-6 * s.links_c as f64,
        "Σ L = {total}, 1 + {c} + {p}"
    );
}

#[test]
fn cable_length_is_accounted_exactly() {
    // An identity, independent of where the events were located: the cable in the links is
    // the initial 1 m plus what C paid out plus what P released, and C's payout never
    // decreases. 1e−9 m on ~440 m is 2e−12 relative: round-off only.
    let (_, run) = tbar4();
    let s = &run.summary;
    let total: f64 = run.links.iter().map(|l| l.length_m).sum();
    let (c, p) = (s.payout_c_m, s.payout_p_m);
    assert!(
        (total - (1.0 + c + p)).abs() <= 1e-9,
        "Σ L − (1 + payout_c + payout_p) = {:e} m",
        total - (1.0 + c + p)
    );
    for w in run.timeseries.windows(2) {
        assert!(
            w[1].payout_c_m >= w[0].payout_c_m - 1e-12,
            "t = {} {} → {}: payout_c_m {} → {}",
            w[0].t_s,
            w[0].event,
            w[1].event,
            w[0].payout_c_m,
            w[1].payout_c_m
        );
    }
}

#[test]
fn exhaustion_coincides_with_the_last_split_which_comes_first() {
    let (_, run) = tbar4();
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
    assert!(i_split < i_empty, "split must come first");
    assert_eq!(
        run.events[i_split].t_s, t_empty,
        "the last split is at exhaustion"
    );
}

#[test]
fn no_payout_at_tbar_40_and_payout_starts_where_4_n_is_crossed() {
    let (_, r40) = run_with("paper-tbar40.toml", &[("simulation.t_end_s", "2.5")]);
    let (m4, r4) = tbar4();
    assert_eq!(r40.summary.payout_start_s, None);
    assert_eq!(r40.summary.links_c, 0);
    assert_eq!(r40.summary.payout_c_m, 0.0);
    assert_eq!(count(&r40, "payout_start"), 0);
    for r in &r40.timeseries {
        assert!(
            r.tension_c_n <= 40.0 + 1e-6,
            "t = {}: {}",
            r.t_s,
            r.tension_c_n
        );
    }
    // Before payout starts the two runs are the same motion: their grid rows agree (1e−9
    // relative: identical steps, so in practice bit for bit). The 40 N run's tension crosses
    // 4 N between the grid rows that bracket the 4 N run's payout start.
    let t_start = r4.summary.payout_start_s.unwrap();
    let grid = |run: &'static Run| run.timeseries.iter().filter(|r| r.event.is_empty());
    let r40: &'static Run = Box::leak(Box::new(r40)); // one leaked run per test process
    for (a, b) in grid(r40).zip(grid(r4)).take_while(|(a, _)| a.t_s < t_start) {
        assert_eq!(a.t_s, b.t_s);
        assert!((a.tension_c_n - b.tension_c_n).abs() <= 1e-9 * (1e-3 + b.tension_c_n.abs()));
    }
    let before = grid(r40).rfind(|r| r.t_s < t_start).unwrap();
    let after = grid(r40).find(|r| r.t_s > t_start).unwrap();
    let tbar = m4.tension_limit;
    assert!(
        before.tension_c_n < tbar && after.tension_c_n > tbar,
        "{} N at {} s, {} N at {} s",
        before.tension_c_n,
        before.t_s,
        after.tension_c_n,
        after.t_s
    );
}

#[test]
fn planar_case_stays_in_its_plane() {
    let snaps: Vec<String> = (1..=8).map(|k| format!("{}", k as f64 * 0.25)).collect();
    let snaps = format!("[{}]", snaps.join(", "));
    let (_, run) = run_with(
        "paper-planar.toml",
        &[
            ("simulation.t_end_s", "2.0"),
            ("simulation.snapshot_times_s", &snaps),
        ],
    );
    assert!(run.summary.payout_start_s.is_some(), "payout exercised too");
    assert!(run.summary.links_c > 0);
    assert_eq!(
        run.snapshots.iter().filter(|r| r.point == 0).count(),
        8,
        "8 snapshots"
    );
    // Nothing acts along n3 (no side wind, TP and Ĉ in the n1–n2 plane) and the initial
    // cable lies in that plane, so q̄ ≡ 0: every z is 0 up to round-off (exactly 0 in
    // practice, since every z term is a product with a zero). 1e−12 m.
    for r in &run.snapshots {
        assert!(
            r.z_m.abs() <= 1e-12,
            "t = {} point {}: z = {}",
            r.t_s,
            r.point,
            r.z_m
        );
    }
}

#[test]
fn disconnection_at_3_s() {
    let (model, run) = run_with("paper-disconnect.toml", &[("simulation.t_end_s", "3.5")]);
    check_disconnection(&model, &run, 3.0);
}

#[test]
fn disconnection_while_paying_out() {
    // the same at 1 s, while C is paying out (the growth so far must be kept)
    let (model, run) = run_with(
        "paper-disconnect.toml",
        &[
            ("simulation.t_end_s", "1.5"),
            ("events.disconnect_p_s", "1.0"),
            ("events.disconnect_c_s", "1.0"),
        ],
    );
    let s = &run.summary;
    assert!(s.payout_start_s.unwrap() < 1.0 && s.container_empty_s.is_none());
    check_disconnection(&model, &run, 1.0);
}

fn check_disconnection(model: &Model, run: &Run, t_d: f64) {
    assert_eq!(count(run, "disconnect_c"), 1);
    assert_eq!(count(run, "disconnect_p"), 1);
    let at = |r: &TimeseriesRow| r.t_s > t_d || (r.t_s == t_d && r.event.starts_with("after:"));
    let last_before = run.timeseries.iter().rev().find(|r| !at(r)).unwrap();
    let mut n_after = 0;
    for r in run.timeseries.iter().filter(|r| at(r)) {
        n_after += 1;
        // comment 3: the first rod carries no force after t_Ĉ
        assert_eq!(r.tension_c_n, 0.0, "t = {}", r.t_s);
        // comment 2: no more releases from P; and nothing more from C
        assert_eq!(r.links_p, last_before.links_p, "t = {}", r.t_s);
        assert_eq!(r.links_c, last_before.links_c, "t = {}", r.t_s);
        assert!(
            (r.payout_c_m - last_before.payout_c_m).abs() <= 1e-9,
            "t = {}: payout {} after {}",
            r.t_s,
            r.payout_c_m,
            last_before.payout_c_m
        );
        // the cable still moves under its loads: finite tensions everywhere
        assert!(r.max_tension_n.is_finite());
    }
    assert!(n_after > 50, "rows after the disconnection: {n_after}");
    assert_eq!(run.summary.links_p, last_before.links_p);
    assert!(model.disconnect_c == Some(t_d));
}

#[test]
fn after_both_disconnections_the_free_cable_falls_at_g() {
    // Disconnected from P and C at 1 s, without air: no force reaches the cable but gravity
    // (the first rod carries none, the tip has no constraint or thrust), so its centre of
    // mass falls at exactly g. Mass of link k at its end point: ρ L_k, the first link's
    // frozen at ρ L(t_Ĉ). The second difference of the centre of mass over equal intervals
    // of a parabola is exact: c(t+h) − 2c(t) + c(t−h) = g h².
    let h = 0.1;
    let times = [1.1, 1.2, 1.3, 1.4];
    let snaps = format!("{:?}", times);
    let (model, run) = run_with(
        "paper-disconnect.toml",
        &[
            ("simulation.t_end_s", "1.45"),
            ("events.disconnect_p_s", "1.0"),
            ("events.disconnect_c_s", "1.0"),
            ("environment.air_density_kg_m3", "0.0"),
            ("simulation.rtol", "1e-10"),
            ("simulation.atol", "1e-12"),
            ("simulation.snapshot_times_s", &snaps),
        ],
    );
    let l0 = run
        .timeseries
        .iter()
        .find(|r| r.t_s == 1.0 && r.event.starts_with("after:"))
        .unwrap()
        .first_link_m;
    // the link ending at snapshot point 1 is the first (at Ĉ): its mass is frozen
    let first_id = run.snapshots.iter().find(|r| r.point == 1).unwrap().link_id;
    let len_of = |id: i64| {
        let l = run.links.iter().find(|l| l.link_id as i64 == id).unwrap();
        if id == first_id {
            l0
        } else {
            l.length_m
        }
    };
    let com: Vec<[f64; 3]> = times
        .iter()
        .map(|&t| {
            let pts: Vec<_> = run
                .snapshots
                .iter()
                .filter(|r| (r.t_s - t).abs() < 1e-9 && r.point > 0)
                .collect();
            assert!(pts.len() > 50);
            let mut c = [0.0; 3];
            let mut m = 0.0;
            for p in pts {
                let mk = model.rho * len_of(p.link_id);
                m += mk;
                c[0] += mk * p.x_m;
                c[1] += mk * p.y_m;
                c[2] += mk * p.z_m;
            }
            c.map(|x| x / m)
        })
        .collect();
    let g = 9.81;
    for i in 1..times.len() - 1 {
        for (axis, expect) in [(0, 0.0), (1, -g * h * h), (2, 0.0)] {
            let d2 = com[i + 1][axis] - 2.0 * com[i][axis] + com[i - 1][axis];
            // Positions are good to ≲1e−8 m at rtol 1e−10 on ~150 m of cable (seen: 1e−12 m).
            // A spurious force of 1e−7 of the cable's weight would already show as 1e−8 m.
            assert!(
                (d2 - expect).abs() <= 1e-8,
                "axis {axis} at {}: second difference {d2}, expected {expect}",
                times[i]
            );
        }
    }
}

/// Issue 11 item 5: at t = 0 the profiles take their right-hand slope (ẍ of P̄ = 100 m/s², α̈
/// of Ĉ = π/2 rad/s²), so the first trial step sees the same smooth right-hand side as its
/// stages and is accepted. With slope 0 at t = 0 the FSAL derivative at t = 0 disagreed with
/// the stages and the run began with a cascade of rejections (13 in the paper run). A run
/// stopped at the end of the first trial step (t_end = initial_step_s, before any breakpoint)
/// counts exactly that step.
#[test]
fn the_first_step_is_accepted() {
    let (model, run) = run_with("paper-tbar4.toml", &[("simulation.t_end_s", "1e-4")]);
    assert_eq!(model.sim.initial_step_s, 1e-4, "the default initial step");
    assert_eq!(
        run.summary.rejected_steps, 0,
        "rejections before the first accepted step"
    );
    assert_eq!(run.summary.steps, 1);
}

/// The headline figures of the default scenario (paper-tbar4.toml) as the README and docs
/// quote them, each to the precision it is quoted with (issue 19 item 7: a tolerance from the
/// figure's own rounding, not from the engine's output), beside the paper's where it gives one
/// (its text, /work/shared/seed; docs/paper-comparison.md says why ours differ):
/// - payout from C starts at 0.769 s (paper: not stated) and the 60 m container is empty at
///   1.994 s (paper: "the last of the 60 links of C is deployed at t = 2.8 s"): ± 0.5 ms, the
///   last quoted digit;
/// - at 4 s, 60 links from C (the paper's 60 exactly), 132 from P (paper 112) and 193 in all
///   (paper 172): link counts are integers, exact;
/// - the whole 60 m container paid out, to 1e-9 m (a sum of link lengths: the container's
///   length by construction, so only rounding);
/// - the cable needed from C to hold 4 N to 4 s with an unlimited container, 80.96 m (the
///   paper's 77 m): ± 5 mm, the quoted centimetre;
/// - the smallest container that holds 4 N at Ĉ, 80.87 m (`design`, README and docs/sweeps.md,
///   resolution 1 cm): 80.87 m holds max_tension_c_n ≤ 4 N (to the design's LIMIT_RTOL) and
///   80.86 m does not;
/// - with the fibre's EA = 900 N, the first peak at Ĉ after the emptying 41.55 N, 3.8 ms after
///   it (docs/physics.md): ± 0.005 N, the quoted digits, and ± 0.1 ms, the output grid the
///   time was read from there (the run's maximum is located between samples; so it is that
///   first peak); within 1 % of d'Alembert's T̄ + Δv√(EAρ) ≈ 41.36 N at the quoted Δv = 74.43 m/s
///   (the 0.45 % above it is Ĉ's acceleration on its orbit and the chain's rising tension,
///   which d'Alembert leaves out: docs/physics.md).
#[test]
fn headline_figures_are_the_documented_ones() {
    use cablesweep::sweep::design::search::LIMIT_RTOL;
    let (_, run) = tbar4();
    let s = &run.summary;
    let close = |name: &str, got: f64, want: f64, tol: f64| {
        assert!(
            (got - want).abs() <= tol,
            "{name}: {got} against the documented {want} (± {tol})"
        );
    };
    close("payout start (s)", s.payout_start_s.unwrap(), 0.769, 5e-4);
    close(
        "container empty (s)",
        s.container_empty_s.unwrap(),
        1.994,
        5e-4,
    );
    assert_eq!((s.links_c, s.links_p, s.n_links_end), (60, 132, 193));
    close("payout from C (m)", s.payout_c_m, 60.0, 1e-9);

    let (_, unlimited) = run_with("paper-tbar4.toml", &[("platform_c.container_m", "5000.0")]);
    assert_eq!(unlimited.summary.container_empty_s, None);
    close(
        "cable needed from C to hold 4 N to 4 s (m)",
        unlimited.summary.payout_c_m,
        80.96,
        5e-3,
    );

    let limit = 4.0 * (1.0 + LIMIT_RTOL);
    let peak_c = |container: &str| {
        run_with("paper-tbar4.toml", &[("platform_c.container_m", container)])
            .1
            .summary
            .max_tension_c_n
    };
    let (at, below) = (peak_c("80.87"), peak_c("80.86"));
    assert!(at <= limit, "80.87 m does not hold 4 N at Ĉ: {at} N");
    assert!(below > limit, "80.86 m holds 4 N at Ĉ too: {below} N");

    let (model, elastic) = run_with("paper-tbar4.toml", &[("cable.axial_stiffness_n", "900.0")]);
    let e = &elastic.summary;
    let emptied = e.container_empty_s.unwrap();
    close("EA = 900 N: peak at Ĉ (N)", e.max_tension_c_n, 41.55, 5e-3);
    close(
        "EA = 900 N: the peak after the emptying (ms)",
        (e.t_max_tension_c_s - emptied) * 1e3,
        3.8,
        0.1,
    );
    let d_alembert = 4.0 + 74.43 * (900.0 * model.rho).sqrt();
    assert!(
        (e.max_tension_c_n - d_alembert).abs() <= 0.01 * d_alembert,
        "{} N against d'Alembert's {d_alembert} N",
        e.max_tension_c_n
    );
}
