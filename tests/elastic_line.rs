//! The elastic line from the emptying on (issue 17, items 1–2 and their acceptance): the
//! d'Alembert results of a straight bar stopped at one end (free and held far end), energy
//! without damping, convergence under subdivision, slack as a state (the vertical drop runs
//! to its end), and the paper example's first peak and window maximum against an independent
//! lumped-mass line written here.
//!
//! Every expected value is derived here from mechanics (or computed by the oracle below from
//! the same starting state), never copied from an engine run.

use cablesweep::dynamics::elastic_line::{self, segments_for};
use cablesweep::dynamics::{evaluate, Workspace};
use cablesweep::integrate::{error_norm, merson_step, step_factor, Stages};
use cablesweep::model::TipMode;
use cablesweep::output::Run;
use cablesweep::scenario::{InitialCable, PointPath, SolverChoice, TipCondition};
use cablesweep::simulate::simulate_to_state;
use cablesweep::state::{CMode, State};
use cablesweep::trajectory::{track_frame, PathCurve, Vec3};
use cablesweep::{Model, RunOptions, Scenario};

const G: f64 = 9.81;
const RHO: f64 = 2.8e-4;

/// Links below link 0 (1 m each) in the hanging cable; link 0 grows from 1 m to 6 m.
const TAIL_LINKS: usize = 9;
const CONTAINER_M: f64 = 5.0;

/// A straight cable hanging from a fixed Ĉ along n2 (free tip, no air), paid out along its own
/// axis under its weight (T̄ ≪ the weight: it falls almost freely) until its 5 m container
/// empties at ≈ 1.0 s with Δv ≈ 9.9 m/s; no splits (split length beyond the container).
fn hanging(ea: f64, t_end: f64) -> Scenario {
    let mut sc = Scenario::paper_example();
    sc.name = "hanging cable, elastic line".into();
    sc.cable.axial_stiffness_n = Some(ea);
    sc.environment.air_density_kg_m3 = 0.0;
    sc.environment.wind.vector_mps = Some([0.0; 3]);
    sc.platform_c.path = PointPath::Fixed { point_m: [0.0; 3] };
    sc.platform_c.container_m = CONTAINER_M;
    sc.platform_c.split_length_m = 100.0;
    sc.platform_c.tension_limit_n = 1e-3;
    sc.tip = TipCondition::Free;
    let pts: Vec<[f64; 3]> = (0..=TAIL_LINKS + 1)
        .map(|k| [0.0, -(k as f64), 0.0])
        .collect();
    sc.initial_cable = InitialCable::Polyline {
        velocities_mps: Some(vec![[0.0; 3]; pts.len()]),
        points_m: pts,
    };
    sc.simulation.t_end_s = t_end;
    sc.simulation.output_interval_s = 1e-4;
    sc.simulation.snapshot_times_s = vec![];
    sc
}

fn run(sc: &Scenario) -> (Run, State) {
    let model = Model::new(sc).unwrap();
    simulate_to_state(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    )
}

/// Whether a row's event tag ("before:a+b") names `event` ("before:b"), alone or with others.
fn is_event(tag: &str, event: &str) -> bool {
    match (tag.split_once(':'), event.split_once(':')) {
        (Some((side, kinds)), Some((want_side, want))) => {
            side == want_side && kinds.split('+').any(|k| k == want)
        }
        _ => tag == event,
    }
}

/// (index of the before:container_empty row, its time, Δv = L̇ just before the emptying).
fn emptying(run: &Run) -> (usize, f64, f64) {
    let i = run
        .timeseries
        .iter()
        .position(|r| is_event(&r.event, "before:container_empty"))
        .expect("the container empties");
    let r = &run.timeseries[i];
    (i, r.t_s, r.first_link_rate_mps)
}

/// The tension at Ĉ after the emptying: (τ = t − t_e, T_C) on the output grid.
fn after(run: &Run) -> Vec<(f64, f64)> {
    let (i, te, _) = emptying(run);
    run.timeseries[i..]
        .iter()
        .filter(|r| r.t_s > te)
        .map(|r| (r.t_s - te, r.tension_c_n))
        .collect()
}

/// The hanging bar stopped at Ĉ with a free far end. In the bar, u_tt = c²u_xx + g (x down,
/// c² = EA/ρ) with u_t(0, τ) = 0 from the stop; writing u = w + Δvτ + gτ²/2 (the free fall it
/// was in), w solves the homogeneous wave equation with w_t(0, τ) = −(Δv + gτ), so
/// w = f(τ − x/c), f' = −(Δv + gτ), and T(0, τ) = EA·u_x = Z·(Δv + gτ) with Z = EA/c = √(EA·ρ),
/// until the front, inverted at the free end, returns at 2ℓ/c and unloads C. Plus the
/// tension T̄ the line starts with.
#[test]
fn bar_stopped_at_one_end_free_far_end_follows_dalembert() {
    for ea in [900.0, 3_000.0, 14_000.0] {
        let (r, _) = run(&hanging(ea, 1.2));
        assert_eq!(r.summary.status, "ok", "EA = {ea}: {}", r.summary.reason);
        let (_, _, dv) = emptying(&r);
        let ell = CONTAINER_M + 1.0 + TAIL_LINKS as f64;
        let (z, c) = ((ea * RHO).sqrt(), (ea / RHO).sqrt());
        let round_trip = 2.0 * ell / c;
        let t_bar = 1e-3;
        let expected = |tau: f64| t_bar + z * (dv + G * tau);
        let (mut worst, mut unloaded_max) = (0.0_f64, 0.0_f64);
        for (tau, tc) in after(&r) {
            // the plateau, away from the front's rise (a few segment transits, L/c ≤ 0.6 ms
            // ≤ 0.04 round trips) and from the returning front, which the segment damping
            // spreads ahead of 2ℓ/c (from ≈ 0.7 round trips at these 15 segments, a spread
            // that shrinks with L: the subdivision test)
            if tau > 0.05 * round_trip && tau < 0.65 * round_trip {
                worst = worst.max((tc - expected(tau)).abs() / expected(tau));
            }
            // unloaded: the reflected front has cancelled the impact (the cable rebounds, C
            // slack)
            if tau > 1.1 * round_trip && tau < 1.5 * round_trip {
                unloaded_max = unloaded_max.max(tc);
            }
        }
        eprintln!(
            "EA = {ea} N: Δv = {dv:.4} m/s, Z·Δv = {:.4} N, plateau worst rel err {worst:.2e}, after unloading ≤ {unloaded_max:.3e} N",
            z * dv
        );
        // 2 %, the tolerance: the lumped line's dispersion at the front decays as
        // √(L/cτ) and the segment damping leaves < 1 % (docs/physics.md); W/ZΔv ≤ 1 %
        assert!(worst < 0.02, "EA = {ea} N: plateau off by {worst:.3e}");
        assert!(
            unloaded_max < 0.02 * z * dv,
            "EA = {ea} N: {unloaded_max} N after the unloading"
        );
    }
}

/// Subdivision converges: the plateau's mean deviation from d'Alembert shrinks as the
/// segments shorten (1, 0.5, 0.25 m) and the first peak in the first 10 ms settles.
#[test]
fn the_bar_converges_under_subdivision() {
    let ea = 3_000.0;
    let ell = CONTAINER_M + 1.0 + TAIL_LINKS as f64;
    let (z, c) = ((ea * RHO).sqrt(), (ea / RHO).sqrt());
    let round_trip = 2.0 * ell / c;
    let mut errors = vec![];
    let mut peaks = vec![];
    for seg in [1.0, 0.5, 0.25] {
        let mut sc = hanging(ea, 1.03);
        sc.cable.elastic_segment_length_m = Some(seg);
        let (r, _) = run(&sc);
        assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
        let (_, _, dv) = emptying(&r);
        let expected = |tau: f64| 1e-3 + z * (dv + G * tau);
        let window: Vec<(f64, f64)> = after(&r)
            .into_iter()
            .filter(|&(tau, _)| tau > 0.05 * round_trip && tau < 0.95 * round_trip)
            .collect();
        let mean = window
            .iter()
            .map(|&(tau, tc)| (tc - expected(tau)).abs() / expected(tau))
            .sum::<f64>()
            / window.len() as f64;
        let peak = after(&r)
            .iter()
            .filter(|x| x.0 <= 0.01)
            .map(|x| x.1)
            .fold(0.0, f64::max);
        eprintln!("segment {seg} m: mean plateau error {mean:.3e}, peak {peak:.4} N");
        errors.push(mean);
        peaks.push(peak);
    }
    // each halving must cut the error (the front and the returning front are spread over a
    // length ∝ √(L ℓ) and more, so the mean error falls at least as √L: 1/√2 per halving,
    // asked with a margin to 0.85)
    for w in errors.windows(2) {
        assert!(w[1] < 0.85 * w[0], "errors {errors:?}");
    }
    // and the peak settles: the last two agree to 1 %, the first two to 3 %
    let rel = |a: f64, b: f64| (a - b).abs() / b;
    assert!(rel(peaks[1], peaks[2]) < 0.01, "peaks {peaks:?}");
    assert!(rel(peaks[0], peaks[2]) < 0.03, "peaks {peaks:?}");
}

/// A rigid link is its nominal length only to the rod drift (≈ 1e−9 m at the emptying): a 1 m
/// link makes two 0.5 m segments, not three of 0.33 m (the first version of the line cut many
/// of the paper example's links in three, shortening the stable step by a third); a link
/// really longer than a whole number of segments gets one more.
#[test]
fn a_link_long_by_its_rod_drift_makes_whole_segments() {
    assert_eq!(segments_for(1.0 + 2.4e-9, 0.5), 2);
    assert_eq!(segments_for(4.0 * (1.0 + 1e-9), 0.5), 8);
    assert_eq!(segments_for(1.0, 0.5), 2);
    assert_eq!(segments_for(1.001, 0.5), 3);
    assert_eq!(segments_for(0.1, 0.5), 1);
}

/// The vertical drop with a free end (issue 17: "elastic end element collapsed at t = 1.28 s"
/// on the single spring): the cable stops at C, rebounds, hangs slack and falls back; it must
/// run to its end with status ok, the tension at Ĉ never negative, and the slack recorded.
#[test]
fn vertical_drop_with_a_free_end_runs_to_its_end() {
    for ea in [900.0, 3_000.0, 14_000.0] {
        let (r, state) = run(&hanging(ea, 2.0));
        let s = &r.summary;
        assert_eq!(s.status, "ok", "EA = {ea}: {}", s.reason);
        assert!(s.container_emptied);
        assert_eq!(state.modes.c_mode, CMode::ElasticLine);
        assert!((state.t - 2.0).abs() < 1e-9, "ended at {}", state.t);
        assert!(r.timeseries.iter().all(|x| x.tension_c_n >= 0.0));
        // the rebound leaves link 0 (at C) slack for a while: after the front's return at
        // 2ℓ/c ≈ 17 ms (900 N) the cable moves up at ≈ Δv ≈ 9.9 m/s and gravity takes
        // ≈ 2Δv/g ≈ 2 s to bring it back, more than the run's remaining ≈ 1 s
        let slack0 = r.links.iter().find(|l| l.link_id == 0).unwrap().slack_s;
        eprintln!("EA = {ea} N: link 0 slack for {slack0:.4} s");
        assert!(slack0 > 0.5, "EA = {ea} N: link 0 slack {slack0} s");
    }
}

/// Integrates the line of `state` from its time to `t_end` with the engine's right-hand side
/// and Kutta–Merson steps under error control (rtol, atol), calling `each` after every step.
fn integrate_line(
    model: &Model,
    state: &State,
    rtol: f64,
    atol: f64,
    t_end: f64,
    mut each: impl FnMut(f64, &[f64], f64),
) {
    let mut ws = Workspace::default();
    let modes = state.modes.clone();
    let mut rhs = |tt: f64, yy: &[f64], dy: &mut [f64]| {
        let e = evaluate(model, &modes, tt, yy, dy, &mut ws, SolverChoice::Stable)?;
        Ok::<f64, cablesweep::dynamics::Singular>(e.tension_c)
    };
    let n = state.y.len();
    let mut y = state.y.clone();
    let mut f0 = vec![0.0; n];
    let mut tc = rhs(state.t, &y, &mut f0).unwrap();
    let (mut y1, mut err) = (vec![0.0; n], vec![0.0; n]);
    let mut stages = Stages::default();
    let (mut t, mut h) = (state.t, 1e-6_f64);
    each(t, &y, tc);
    let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| rhs(tt, yy, dy).map(|_| ());
    while t < t_end {
        let h_try = h.min(t_end - t);
        merson_step(&mut f, t, &y, &f0, h_try, &mut y1, &mut err, &mut stages).unwrap();
        let en = error_norm(&err, &y, &y1, rtol, atol);
        h = h_try * step_factor(en);
        if en > 1.0 {
            continue;
        }
        t = if h_try == t_end - t { t_end } else { t + h_try };
        y.copy_from_slice(&y1);
        let mut f1 = vec![0.0; n];
        let e = evaluate(
            model,
            &modes,
            t,
            &y,
            &mut f1,
            &mut Workspace::default(),
            SolverChoice::Stable,
        )
        .unwrap();
        tc = e.tension_c;
        f0.copy_from_slice(&f1);
        each(t, &y, tc);
    }
}

/// Integrates the line of `state` from its time to `t_end` with the engine's own scheme for
/// the line (`elastic_line::explicit_step` at the line's stable step, one evaluation per
/// step), calling `each` after every step.
fn integrate_explicit(
    model: &Model,
    state: &State,
    t_end: f64,
    mut each: impl FnMut(f64, &[f64], f64),
) {
    let mut ws = Workspace::default();
    let modes = state.modes.clone();
    let h_s = modes.line.as_ref().unwrap().stable_step_s;
    let n = state.y.len();
    let mut y = state.y.clone();
    let mut f0 = vec![0.0; n];
    let mut tc = evaluate(
        model,
        &modes,
        state.t,
        &y,
        &mut f0,
        &mut ws,
        SolverChoice::Stable,
    )
    .unwrap()
    .tension_c;
    let (mut y1, mut err) = (vec![0.0; n], vec![0.0; n]);
    let mut t = state.t;
    each(t, &y, tc);
    let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| {
        evaluate(
            model,
            &modes,
            tt,
            yy,
            dy,
            &mut Workspace::default(),
            SolverChoice::Stable,
        )
        .map(|_| ())
    };
    while t < t_end {
        let h = h_s.min(t_end - t);
        elastic_line::explicit_step(
            model, &modes, &mut f, t, &y, &f0, h, &mut y1, &mut err, 1e-6, 1e-8,
        )
        .unwrap();
        t = if h == t_end - t { t_end } else { t + h };
        y.copy_from_slice(&y1);
        tc = evaluate(model, &modes, t, &y, &mut f0, &mut ws, SolverChoice::Stable)
            .unwrap()
            .tension_c;
        each(t, &y, tc);
    }
}

/// A straight bar of `n` 1 m links along −n2 from a fixed Ĉ, every point moving at Δv along
/// it, no gravity or air, the far end free or on a path at Δv (held: in the bar's frame a
/// fixed end); the elastic line built from it at t = 0 as the engine builds it at an emptying
/// (link 0 paying out at L̇ = Δv).
fn bar(ea: f64, dv: f64, n: usize, held: bool, zeta: Option<f64>) -> (Model, State) {
    let ell = n as f64;
    let mut sc = hanging(ea, 1.0);
    sc.environment.gravity_mps2 = 0.0;
    sc.cable.elastic_segment_damping_ratio = zeta;
    let pts: Vec<[f64; 3]> = (0..=n).map(|k| [0.0, -(k as f64), 0.0]).collect();
    sc.initial_cable = InitialCable::Polyline {
        velocities_mps: Some(vec![[0.0; 3]; pts.len()]),
        points_m: pts,
    };
    let mut model = Model::new(&sc).unwrap();
    if held {
        // the far end on a path at Δv (set on the model: a rigid initial cable could not
        // start with its ends parting)
        model.tip = TipMode::Path(PathCurve::new(&PointPath::Spline {
            t_s: vec![0.0, 10.0],
            points_m: vec![[0.0, -ell, 0.0], [0.0, -ell - 10.0 * dv, 0.0]],
        }));
    }
    let mut state = State::initial(&model);
    let pos: Vec<Vec3> = (1..=n).map(|k| Vec3::new(0.0, -(k as f64), 0.0)).collect();
    let vel = vec![Vec3::new(0.0, -dv, 0.0); n];
    let (line, y) = elastic_line::from_rigid(
        &model,
        &state.modes.links,
        0.0,
        1.0,
        dv,
        (Vec3::zeros(), Vec3::zeros()),
        &pos,
        &vel,
        &vec![0.0; n],
    );
    state.modes.c_mode = CMode::ElasticLine;
    state.modes.line = Some(line);
    state.y = y;
    (model, state)
}

/// Held far end (a tip on a path at Δv: in the bar's frame a fixed end): the front reflects
/// there with the same sign, so the far end carries 2·ZΔv from ℓ/c on (d'Alembert: the
/// reflected wave adds ZΔv to the incident one), and when that wave is back at C, C (which
/// holds its velocity too) doubles it again on top of what it carried: 3·ZΔv from 2ℓ/c.
/// Within 3 %, the plateau ZΔv at C before within 2 %.
#[test]
fn held_far_end_doubles_the_front() {
    held_far_end(false);
}

/// The same with the engine's explicit scheme for the line (the driver's, at the stable step).
#[test]
fn held_far_end_doubles_the_front_with_the_engines_scheme() {
    held_far_end(true);
}

fn held_far_end(engine_scheme: bool) {
    let (ea, dv, n) = (3_000.0, 10.0, 20);
    let (model, state) = bar(ea, dv, n, true, None);
    let (z, c) = ((ea * RHO).sqrt(), (ea / RHO).sqrt());
    let round_trip = 2.0 * n as f64 / c;
    let line = state.modes.line.clone().unwrap();
    let last = line.n_nodes() - 1;
    let (mut plateau, mut far, mut back) = (0.0_f64, 0.0_f64, 0.0_f64);
    let zdv = z * dv;
    let mut each = |t: f64, y: &[f64], tc: f64| {
        let tau = t / round_trip;
        // the far end's tension from its segment's stretch (the damper carries nothing on
        // a plateau, where the strain is steady)
        let node = |j: usize| Vec3::new(y[2 + 6 * j], y[3 + 6 * j], y[4 + 6 * j]);
        let t_far = ea * ((node(last) - node(last - 1)).norm() / line.rest_m[last] - 1.0);
        // the windows keep clear of every front's arrival: the segment damping spreads a
        // front over ≈ ±0.1 round trips after one transit, ±0.25 after three (at these 20
        // segments; see the free-end test)
        if tau > 0.05 && tau < 0.65 {
            plateau = plateau.max((tc - zdv).abs() / zdv);
        }
        if tau > 0.75 && tau < 1.25 {
            far = far.max((t_far - 2.0 * zdv).abs() / (2.0 * zdv));
        }
        if tau > 1.3 && tau < 1.6 {
            back = back.max((tc - 3.0 * zdv).abs() / (3.0 * zdv));
        }
    };
    if engine_scheme {
        integrate_explicit(&model, &state, 1.9 * round_trip, &mut each);
    } else {
        integrate_line(&model, &state, 1e-8, 1e-10, 1.9 * round_trip, &mut each);
    }
    eprintln!("held far end: plateau err {plateau:.2e}, far end 2ZΔv err {far:.2e}, C 3ZΔv err {back:.2e}");
    assert!(plateau < 0.02, "plateau off by {plateau:.3e}");
    assert!(far < 0.03, "far end off 2ZΔv by {far:.3e}");
    assert!(back < 0.03, "C off 3ZΔv by {back:.3e}");
}

/// Without damping (no segment damping, no Kelvin–Voigt) and without gravity's work being
/// lost, the line's energy (kinetic + strain) is conserved through the stop, the front's
/// return, slack and the rebound, to 10·rtol of the kinetic energy it starts with.
#[test]
fn energy_is_conserved_without_damping() {
    let (ea, dv, n) = (3_000.0, 10.0, 20);
    let rtol = 1e-8;
    let (model, state) = bar(ea, dv, n, false, Some(0.0));
    let c = (ea / RHO).sqrt();
    let round_trip = 2.0 * n as f64 / c;
    let e0 = elastic_line::energy(&model, &state.modes, 0.0, &state.y);
    let kinetic = 0.5 * RHO * n as f64 * dv * dv;
    assert!((e0 - kinetic).abs() < 1e-12 * kinetic, "{e0} vs {kinetic}");
    let mut worst = 0.0_f64;
    let mut slack_seen = false;
    let mut slack = vec![];
    integrate_line(&model, &state, rtol, 1e-12, 3.0 * round_trip, |t, y, _| {
        let e = elastic_line::energy(&model, &state.modes, t, y);
        worst = worst.max((e - e0).abs() / kinetic);
        elastic_line::slack_links(&model, &state.modes, t, y, &mut slack);
        slack_seen |= slack[0];
    });
    eprintln!("energy: worst drift {worst:.2e} of the initial kinetic energy");
    assert!(slack_seen, "the bar never went slack at C");
    assert!(worst < 10.0 * rtol, "energy drift {worst:.3e}");
}

/// The engine's explicit scheme on the same undamped bar: kick–drift is symplectic, so the
/// energy does not drift; what it shows is the scheme's O((ωh)²) oscillation of the energy
/// in the modes the front excites near the CFL (its shadow energy is the conserved one).
/// Bounded: the worst deviation over three round trips (stop, return, slack, rebound) and
/// the mean over the last round trip against the first's.
#[test]
fn energy_is_bounded_with_the_engines_scheme() {
    let (ea, dv, n) = (3_000.0, 10.0, 20);
    let (model, state) = bar(ea, dv, n, false, Some(0.0));
    let c = (ea / RHO).sqrt();
    let round_trip = 2.0 * n as f64 / c;
    let e0 = elastic_line::energy(&model, &state.modes, 0.0, &state.y);
    let kinetic = 0.5 * RHO * n as f64 * dv * dv;
    let mut worst = 0.0_f64;
    let (mut first, mut last) = ((0.0, 0), (0.0, 0));
    integrate_explicit(&model, &state, 3.0 * round_trip, |t, y, _| {
        let e = (elastic_line::energy(&model, &state.modes, t, y) - e0) / kinetic;
        worst = worst.max(e.abs());
        if t < round_trip {
            first = (first.0 + e, first.1 + 1);
        } else if t > 2.0 * round_trip {
            last = (last.0 + e, last.1 + 1);
        }
    });
    let drift = last.0 / last.1 as f64 - first.0 / first.1 as f64;
    eprintln!("explicit scheme energy: worst {worst:.2e}, mean drift {drift:.2e} of the initial kinetic energy");
    // the staggered velocity (kicked at the step's start) against the drifted positions:
    // ½(ω h)² of the energy in the modes near ω_max, which the front's stop fills with a few
    // % of the kinetic energy (measured 2.0e−2 at h = 0.9·L/c); an unstable or non-symplectic
    // scheme (explicit Euler: a growth (1 + ω²h²)^½ per step) is off by orders more
    assert!(worst < 0.05, "energy deviation {worst:.3e}");
    // no drift: the last round trip's mean within 1 % of the first's (measured 1.6e−3; the
    // slack kinks at C are where the scheme is not symplectic)
    assert!(drift.abs() < 0.01, "energy drift {drift:.3e}");
}

// ---- the paper example against an independent lumped-mass line ----

/// An independent elastic lumped-mass line (MoorDyn-style), written from the physics, not
/// from the engine's module: nodes with positions and velocities, the tip on TP as a bead
/// with its parameter s as state, tension-only Kelvin–Voigt segments, gravity, the drag law
/// of docs/physics.md, the ρv² thrust, releases at P by the chord rule; classical RK4 at a
/// fixed step. Only the geometry (Ĉ's path, TP, the schedule) is read from the model.
struct Oracle<'m> {
    model: &'m Model,
    ea: f64,
    zeta: f64,
    seg: f64,
    rest: Vec<f64>,
    mass: Vec<f64>,
    drag_len: Vec<f64>,
    /// Free nodes (all but the tip): x, v; then the tip's s, ṡ.
    y: Vec<f64>,
    released_p: u32,
}

impl<'m> Oracle<'m> {
    /// From the engine's line (its nodes' positions and velocities, rest lengths, masses),
    /// each segment cut into `q` (positions and velocities interpolated linearly, which is
    /// the rigid motion the line started from).
    fn from_engine(model: &'m Model, state: &State, q: usize, seg: f64) -> Self {
        let line = state.modes.line.as_ref().unwrap();
        let m = line.n_nodes();
        let node = |j: usize| {
            let i = 2 + 6 * j;
            let y = &state.y;
            (
                Vec3::new(y[i], y[i + 1], y[i + 2]),
                Vec3::new(y[i + 3], y[i + 4], y[i + 5]),
            )
        };
        let cj = model.c_path.eval(state.t);
        let (mut xa, mut va) = (cj.pos, cj.d1);
        let mut o = Oracle {
            model,
            ea: model.axial_stiffness_n.unwrap(),
            zeta: model.elastic_segment_damping,
            seg,
            rest: vec![],
            mass: vec![],
            drag_len: vec![],
            y: vec![],
            released_p: state.modes.released_p,
        };
        for j in 0..m {
            let (xb, vb) = node(j);
            for i in 1..=q {
                let f = i as f64 / q as f64;
                if !(j == m - 1 && i == q) {
                    let (x, v) = (xa + (xb - xa) * f, va + (vb - va) * f);
                    o.y.extend_from_slice(x.as_slice());
                    o.y.extend_from_slice(v.as_slice());
                }
                o.rest.push(line.rest_m[j] / q as f64);
                o.mass.push(line.mass_kg[j] / q as f64);
                o.drag_len.push(line.drag_len_m[j] / q as f64);
            }
            (xa, va) = (xb, vb);
        }
        let (xt, vt) = node(m - 1);
        let (s, _) = model.track.project(&xt, state.modes.tip_hint);
        let d1 = model.track.eval(s).d1;
        o.y.push(s);
        o.y.push(vt.dot(&d1) / d1.norm_squared());
        o
    }

    fn n_free(&self) -> usize {
        self.rest.len() - 1
    }

    fn tip(&self, y: &[f64]) -> (Vec3, Vec3) {
        let k = 6 * self.n_free();
        let j = self.model.track.eval(y[k]);
        (j.pos, j.d1 * y[k + 1])
    }

    fn node(&self, y: &[f64], j: usize) -> (Vec3, Vec3) {
        if j == self.n_free() {
            return self.tip(y);
        }
        let i = 6 * j;
        (
            Vec3::new(y[i], y[i + 1], y[i + 2]),
            Vec3::new(y[i + 3], y[i + 4], y[i + 5]),
        )
    }

    /// Segment tensions and directions at (t, y).
    fn tensions(&self, t: f64, y: &[f64]) -> (Vec<f64>, Vec<Vec3>) {
        let c = self.model.c_path.eval(t);
        let (mut xa, mut va) = (c.pos, c.d1);
        let z = (self.ea * self.model.rho).sqrt();
        let mut ts = Vec::with_capacity(self.rest.len());
        let mut es = Vec::with_capacity(self.rest.len());
        for j in 0..self.rest.len() {
            let (xb, vb) = self.node(y, j);
            let d = xb - xa;
            let l = d.norm();
            let e = d / l;
            let l0 = self.rest[j];
            let damping = self.model.axial_damping_ns + 2.0 * self.zeta * l0 * z;
            let strain = (l - l0) / l0;
            let rate = (vb - va).dot(&e) / l0;
            let tension = if strain > 0.0 {
                (self.ea * strain + damping * rate).max(0.0)
            } else {
                0.0
            };
            ts.push(tension);
            es.push(e);
            (xa, va) = (xb, vb);
        }
        (ts, es)
    }

    fn rhs(&self, t: f64, y: &[f64], dy: &mut [f64]) -> f64 {
        let m = self.model;
        let (ts, es) = self.tensions(t, y);
        let nodes = self.rest.len();
        let force = |j: usize, v: Vec3| {
            let mut f = es[j] * -ts[j] + m.gravity * self.mass[j];
            if j + 1 < nodes {
                f += es[j + 1] * ts[j + 1];
            }
            // drag: ½ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t), w the air's velocity
            // relative to the node split along the segment ending there
            let w = m.wind - v;
            let wt = es[j] * w.dot(&es[j]);
            let wn = w - wt;
            f + (wn * (m.drag_normal * wn.norm())
                + wt * (std::f64::consts::PI * m.drag_tangential * wt.norm()))
                * (0.5 * m.air_density * m.diameter * self.drag_len[j])
        };
        for j in 0..self.n_free() {
            let (_, v) = self.node(y, j);
            let a = force(j, v) / self.mass[j];
            let i = 6 * j;
            dy[i..i + 3].copy_from_slice(&y[i + 3..i + 6]);
            dy[i + 3..i + 6].copy_from_slice(a.as_slice());
        }
        // the tip, a bead on TP at r(s): m(r' s̈ + r'' ṡ²) = F + N, N ⊥ r', so
        // s̈ = (F·r' − m ṡ² r'·r'')/(m |r'|²); F includes the thrust ρ v² n_t (Eq. 3)
        let k = 6 * self.n_free();
        let (s, sdot) = (y[k], y[k + 1]);
        let jet = m.track.eval(s);
        let v_tip = jet.d1 * sdot;
        let nt = jet.d1.normalize();
        let (s_rel, rate) = m.release_param(t);
        let v_rel = (m.track.eval(s_rel).d1 * rate - v_tip).dot(&nt);
        let f = force(nodes - 1, v_tip) + nt * (m.rho * v_rel * v_rel);
        let mt = self.mass[nodes - 1];
        dy[k] = sdot;
        dy[k + 1] = (f.dot(&jet.d1) - mt * sdot * sdot * jet.d1.dot(&jet.d2))
            / (mt * jet.d1.norm_squared());
        ts[0]
    }

    /// The chord rule of §B after a step: a new link from the tip to P̄ when the chord reaches
    /// the scheduled length; the new tip moves along TP with the tip's velocity component
    /// along the chord (Eq. 40 projected), its segments stretched to the tip segment's tension.
    fn release(&mut self, t: f64) {
        let m = self.model;
        let (s_rel, _) = m.release_param(t);
        let jet = m.track.eval(s_rel);
        let (x_tip, v_tip) = self.tip(&self.y);
        let len = m.scheduled_length(self.released_p);
        let chord = jet.pos - x_tip;
        if chord.norm() < len {
            return;
        }
        let (ts, _) = self.tensions(t, &self.y);
        let tip_tension = *ts.last().unwrap();
        let u = chord / chord.norm();
        let (nt, _, _) = track_frame(&jet.d1);
        let v_new = nt * (v_tip.dot(&u) / nt.dot(&u));
        let k = 6 * self.n_free();
        self.y.truncate(k);
        self.y.extend_from_slice(x_tip.as_slice());
        self.y.extend_from_slice(v_tip.as_slice());
        let q = segments_for(chord.norm(), self.seg);
        for i in 1..=q {
            let f = i as f64 / q as f64;
            if i < q {
                self.y.extend_from_slice((x_tip + chord * f).as_slice());
                self.y
                    .extend_from_slice((v_tip + (v_new - v_tip) * f).as_slice());
            }
            self.rest
                .push(chord.norm() / q as f64 / (1.0 + tip_tension / self.ea));
            self.mass.push(m.rho * len / q as f64);
            self.drag_len.push(len / q as f64);
        }
        self.y.push(s_rel);
        self.y.push(v_new.dot(&jet.d1) / jet.d1.norm_squared());
        self.released_p += 1;
    }

    /// RK4 at step `dt` from t0 to t1; returns the largest tension at Ĉ seen at the steps.
    fn run(&mut self, t0: f64, t1: f64, dt: f64) -> f64 {
        let mut t = t0;
        let mut peak = 0.0_f64;
        while t < t1 - 1e-12 {
            let h = dt.min(t1 - t);
            let n = self.y.len();
            let (mut k1, mut k2, mut k3, mut k4) =
                (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
            let tc = self.rhs(t, &self.y, &mut k1);
            peak = peak.max(tc);
            let stage = |k: &[f64], a: f64| -> Vec<f64> {
                self.y.iter().zip(k).map(|(y, k)| y + a * k).collect()
            };
            let y2 = stage(&k1, 0.5 * h);
            self.rhs(t + 0.5 * h, &y2, &mut k2);
            let y3 = stage(&k2, 0.5 * h);
            self.rhs(t + 0.5 * h, &y3, &mut k3);
            let y4 = stage(&k3, h);
            self.rhs(t + h, &y4, &mut k4);
            for i in 0..n {
                self.y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            t += h;
            self.release(t);
        }
        let mut dy = vec![0.0; self.y.len()];
        peak.max(self.rhs(t, &self.y.clone(), &mut dy))
    }
}

/// The paper example with EA = 900 N, 3 kN and 14 kN (issue 17's acceptance): the first peak
/// at Ĉ within 3 % of T̄ + Δv√(EAρ), reached within 10 ms of the emptying; the maximum over a
/// window after it within 5 % of the independent line above, started from the engine's line
/// 1 µs after the emptying and cut twice as fine (0.25 m). The window is 3·2ℓ/c (ℓ = 231 m)
/// for 14 kN (0.20 s) and one round trip 2ℓ/c for 900 N and 3 kN (0.26 s, 0.14 s): their
/// 3·2ℓ/c (0.77 s, 0.42 s) would triple the oracle's cost (≈ a minute more in the test
/// profile); one round trip holds the front, its decay and the first return.
#[test]
fn paper_example_first_peak_and_window_against_an_independent_line() {
    let ell = 231.0;
    for (ea, trips) in [(900.0, 1.0), (3_000.0, 1.0), (14_000.0, 3.0)] {
        let mut sc = Scenario::paper_example();
        sc.cable.axial_stiffness_n = Some(ea);
        sc.simulation.snapshot_times_s.clear();
        sc.simulation.output_interval_s = 1e-4;
        // the emptying is at 1.994 s (docs/physics.md); find it, then run the window
        sc.simulation.t_end_s = 2.0;
        let (probe, _) = run(&sc);
        let (_, te, dv) = emptying(&probe);
        let c = (ea / RHO).sqrt();
        let window = trips * 2.0 * ell / c;
        sc.simulation.t_end_s = te + window;
        let (r, _) = run(&sc);
        assert_eq!(r.summary.status, "ok", "EA = {ea}: {}", r.summary.reason);
        let series = after(&r);
        let t_bar = sc.platform_c.tension_limit_n;
        let wave = t_bar + dv * (ea * RHO).sqrt();
        let (peak_tau, first_peak) =
            series
                .iter()
                .filter(|x| x.0 <= 0.01)
                .fold(
                    (0.0, 0.0_f64),
                    |acc, &(tau, tc)| if tc > acc.1 { (tau, tc) } else { acc },
                );
        let engine_max = series.iter().map(|x| x.1).fold(0.0, f64::max);
        // the oracle from the engine's line 1 µs after the emptying
        sc.simulation.t_end_s = te + 1e-6;
        let (_, start) = run(&sc);
        assert_eq!(start.modes.c_mode, CMode::ElasticLine);
        let model = Model::new(&sc).unwrap();
        let seg = model.elastic_segment_m / 2.0;
        let mut oracle = Oracle::from_engine(&model, &start, 2, seg);
        // RK4 is stable to Δt ≤ 2.8/ω_max, ω_max ≤ 2c/L at segments of L; 0.5·L/c resolves
        // the front (and the segment damping, ζ ≤ 1) with margin
        let dt = 0.5 * seg / c;
        let oracle_max = oracle.run(start.t, te + window, dt);
        let rel_first = (first_peak - wave) / wave;
        let rel_max = (engine_max - oracle_max) / oracle_max;
        eprintln!(
            "EA = {ea} N: engine {} rhs evals, {} steps",
            r.summary.rhs_evals, r.summary.steps
        );
        eprintln!(
            "EA = {ea} N: Δv = {dv:.3} m/s, T̄ + ZΔv = {wave:.3} N; first peak {first_peak:.3} N at {:.2} ms ({rel_first:+.2e}); window max engine {engine_max:.3} N, oracle {oracle_max:.3} N ({rel_max:+.2e})",
            peak_tau * 1e3
        );
        // 3 %: the issue's; the line's front reaches the d'Alembert value within a few
        // segment transits (≤ 0.6 ms) and the segment damping leaves < 1 % overshoot
        assert!(
            rel_first.abs() < 0.03,
            "EA = {ea}: first peak {first_peak} vs {wave}"
        );
        assert!(peak_tau <= 0.01, "EA = {ea}: first peak at {peak_tau} s");
        // 5 %: the issue's; the engine's 1 m segments against the oracle's 0.5 m (the
        // subdivision test puts their peak within 3 % of each other) and the engine's
        // maximum on its 0.1 ms grid (the front's rise is ≥ L/c = 0.14 ms at 14 kN)
        assert!(
            rel_max.abs() < 0.05,
            "EA = {ea}: window max {engine_max} vs oracle {oracle_max}"
        );
    }
}
