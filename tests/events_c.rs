//! Events at platform C (§C): the split is impulse-free and conserves mass; exhaustion that
//! coincides with a split splits first; the arrest is the mass-weighted velocity projection
//! (a perfectly inelastic impact); the payout decision starts/stops exactly at T̄, checked
//! against hand-solved configurations and an analytic pendulum.

use cablesweep::dynamics::rhs::kinematics;
use cablesweep::dynamics::Workspace;
use cablesweep::events::{container_empty, decide_payout, split_c, PayoutChange};
use cablesweep::output::Run;
use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
use cablesweep::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{track_frame, TrackCurve, Vec3};
use cablesweep::{simulate, Model, RunOptions, Scenario};

const G: f64 = 9.81;

fn run(sc: &Scenario) -> Run {
    let model = Model::new(sc).unwrap();
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(run.summary.status, "ok", "{}", run.summary.reason);
    run
}

/// A scenario whose initial cable is the polyline `pts` (at rest), the tip `tip`, Ĉ on `c`.
fn polyline(pts: &[Vec3], tip: TipCondition, c: PointPath) -> Scenario {
    let mut sc = Scenario::paper_example();
    sc.platform_c.path = c;
    sc.tip = tip;
    let vc = match &sc.platform_c.path {
        PointPath::Orbit { climb_mps, .. } => Vec3::from(*climb_mps), // α̇(0) = 0
        _ => Vec3::zeros(),
    };
    // a rigid translation with Ĉ is consistent with every rod and with Ĉ's velocity; a tip
    // on TP instead slides along n_t keeping its rod's length
    let mut vels = vec![vc; pts.len()];
    if sc.tip == TipCondition::Track {
        let n = pts.len() - 1;
        let track = TrackCurve::new(&sc.platform_p.track);
        let (nt, _, _) = track_frame(&track.eval(pts[n].x).d1);
        let u = (pts[n] - pts[n - 1]).normalize();
        vels[n] = nt * (vc.dot(&u) / nt.dot(&u));
    }
    sc.initial_cable = InitialCable::Polyline {
        points_m: pts.iter().map(|p| (*p).into()).collect(),
        velocities_mps: Some(vels.iter().map(|v| (*v).into()).collect()),
    };
    sc
}

/// Writes point velocities into the state's u̇ entries, with L̇ for the first link:
/// u̇_k = (v_k − v_{k−1} − [k = 0] L̇ u_0)/L_k. The velocities must respect the rods.
fn set_velocities(state: &mut State, v_c: Vec3, ldot: f64, vels: &[Vec3], ws: &Workspace) {
    state.y[1] = ldot;
    let mut prev = v_c;
    for (k, v) in vels.iter().enumerate() {
        let mut dv = v - prev;
        if k == 0 {
            dv -= ws.u[0] * ldot;
        }
        assert!(dv.dot(&ws.u[k]).abs() < 1e-12 * (1.0 + dv.norm()));
        let w = dv / ws.len[k];
        let i = Y_HEAD + Y_PER_LINK * k;
        state.y[i + 3..i + 6].copy_from_slice(w.as_slice());
        prev = *v;
    }
}

/// Velocities v_k = v_{k−1} + ω_k × d_k (+ L̇ u_0 on the first link) for arbitrary ω_k; with
/// `track` the tip's is instead the rod-preserving one along n_t.
fn rod_velocities(ws: &Workspace, v_c: Vec3, ldot: f64, seed: f64, nt: Option<Vec3>) -> Vec<Vec3> {
    let n = ws.u.len();
    let mut out = Vec::with_capacity(n);
    let mut prev = v_c;
    for k in 0..n {
        let d = ws.u[k] * ws.len[k];
        let v = match nt {
            Some(nt) if k == n - 1 => {
                let u = ws.u[k];
                nt * ((prev + if k == 0 { u * ldot } else { Vec3::zeros() }).dot(&u) / nt.dot(&u))
            }
            _ => {
                let kf = k as f64 + seed;
                let omega = Vec3::new(
                    2.0 * kf.sin(),
                    1.5 * (1.3 * kf).cos(),
                    2.5 * (0.7 * kf).sin(),
                );
                prev + omega.cross(&d)
                    + if k == 0 {
                        ws.u[0] * ldot
                    } else {
                        Vec3::zeros()
                    }
            }
        };
        out.push(v);
        prev = v;
    }
    out
}

fn ke(ws: &Workspace) -> f64 {
    (0..ws.mass.len())
        .map(|k| 0.5 * ws.mass[k] * ws.vel[k].norm_squared())
        .sum()
}

/// A sagging 5-link cable from Ĉ to the TP point at x = 12.
fn chain_to_track(sc_track: &Scenario, c: Vec3) -> Vec<Vec3> {
    let track = TrackCurve::new(&sc_track.platform_p.track);
    let tip = track.eval(12.0).pos;
    (0..=5)
        .map(|k| {
            let f = k as f64 / 5.0;
            let sag = if k == 0 || k == 5 {
                Vec3::zeros()
            } else {
                Vec3::new(
                    0.3 * f,
                    -1.5 * (std::f64::consts::PI * f).sin(),
                    0.4 * (5.0 * f).sin(),
                )
            };
            c + (tip - c) * f + sag
        })
        .collect()
}

#[test]
fn split_is_impulse_free_and_conserves_mass() {
    // Ĉ on the paper's orbit (moving), a bent 4-link cable, link 0 growing at L̇ = 7 m/s
    let base = Scenario::paper_example();
    let c0 = Vec3::zeros();
    let pts = vec![
        c0,
        Vec3::new(0.8, -0.5, 0.3),
        Vec3::new(1.9, -0.9, 0.1),
        Vec3::new(2.5, -1.6, -0.4),
        Vec3::new(3.6, -1.8, -0.2),
    ];
    let sc = polyline(&pts, TipCondition::Free, base.platform_c.path.clone());
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    let mut ws = Workspace::default();
    state.modes.c_mode = CMode::Paying;
    let nominal = state.modes.links[0].length;
    state.y[0] = nominal + model.split_length; // the split is due
    state.t = 0.3; // Ĉ moving and accelerating
    kinematics(&model, &state.modes, state.t, &state.y.clone(), &mut ws);
    let v_c = model.c_path.eval(state.t).d1;
    let vels = rod_velocities(&ws, v_c, 7.0, 0.4, None);
    set_velocities(&mut state, v_c, 7.0, &vels, &ws);
    kinematics(&model, &state.modes, state.t, &state.y.clone(), &mut ws);
    let (pos0, vel0, mass0) = (ws.pos.clone(), ws.vel.clone(), ws.mass.clone());
    let n = pos0.len();
    split_c(&model, &mut state).unwrap();
    kinematics(&model, &state.modes, state.t, &state.y.clone(), &mut ws);
    assert_eq!(ws.pos.len(), n + 1);
    let vscale = vel0.iter().map(|v| v.norm()).fold(0.0, f64::max);
    // the old points keep position and velocity (1e−12 relative: only the first link's
    // length is rewritten, u and u̇ are copied)
    for k in 0..n {
        assert!((ws.pos[k + 1] - pos0[k]).norm() <= 1e-12 * (1.0 + pos0[k].norm()));
        assert!(
            (ws.vel[k + 1] - vel0[k]).norm() <= 1e-12 * vscale,
            "point {k}: Δv = {:e}",
            (ws.vel[k + 1] - vel0[k]).norm()
        );
    }
    // the new point: on the old first rod at the split length from Ĉ, moving with the rod
    // (v_Ĉ + s u̇ + L̇ u), the new first link still growing at the same L̇
    let c = model.c_path.eval(state.t);
    let (u, w) = (ws.u[0], ws.w[0]);
    let s = model.split_length;
    assert_eq!(ws.len[0], s);
    assert_eq!(state.y[1], 7.0);
    assert!((ws.pos[0] - (c.pos + u * s)).norm() <= 1e-12 * (1.0 + c.pos.norm()));
    assert!((ws.vel[0] - (c.d1 + w * s + u * 7.0)).norm() <= 1e-12 * vscale);
    // the old first link is now fixed at its nominal length
    assert!((state.modes.links[1].length - nominal).abs() <= 1e-12);
    // mass: ρ L split into ρ s + ρ (L − s); total unchanged (round-off)
    let (m0, m1): (f64, f64) = (mass0.iter().sum(), ws.mass.iter().sum());
    assert!((m0 - m1).abs() <= 1e-14 * m0, "mass {m0} → {m1}");
    assert!((ws.mass[0] - model.rho * s).abs() <= 1e-15);
}

/// The paper example with a small container, shortened.
fn small_container(container: f64, t_end: f64) -> Run {
    let mut sc = Scenario::paper_example();
    sc.platform_c.container_m = container;
    sc.simulation.t_end_s = t_end;
    run(&sc)
}

#[test]
fn exhaustion_at_a_split_splits_first() {
    // 5 m with 1 m splits: the container empties exactly when the 5th split is due
    let r = small_container(5.0, 1.4);
    let s = &r.summary;
    let t_empty = s.container_empty_s.expect("empties by 1.4 s");
    // precondition: no freeze, so the growth is a whole number of splits when it empties
    assert!(!r.events.iter().any(|e| e.kind == "payout_freeze"));
    let kinds: Vec<&str> = r
        .events
        .iter()
        .filter(|e| e.t_s == t_empty)
        .map(|e| e.kind.as_str())
        .filter(|k| *k != "release_p")
        .collect();
    assert_eq!(kinds, ["split_c", "container_empty"], "at t = {t_empty}");
    assert_eq!(s.links_c, 5);
    assert_eq!(r.events.iter().filter(|e| e.kind == "split_c").count(), 5);
    // the empty event is located to 1e−9 s and fires once crossed: the payout overshoots the
    // capacity by at most L̇·1e−9 s (L̇ < 1e3 m/s: 1e−6 m)
    assert!(
        s.payout_c_m >= 5.0 - 1e-12 && s.payout_c_m - 5.0 <= 1e-6,
        "{}",
        s.payout_c_m
    );
    // the new first link keeps the split length (up to the split's location error, 1e−9 s
    // at L̇ < 1e3 m/s: 1e−6 m), and nothing grows afterwards
    for row in r
        .timeseries
        .iter()
        .filter(|x| x.t_s > t_empty || (x.t_s == t_empty && x.event.starts_with("after:")))
    {
        assert_eq!(row.first_link_rate_mps, 0.0);
        assert!(
            (row.first_link_m - 1.0).abs() <= 1e-6,
            "{}",
            row.first_link_m
        );
        assert_eq!(row.links_c, 5);
    }
}

#[test]
fn exhaustion_between_splits() {
    // 5.5 m: five splits, then the first link stops at 1.5 m
    let r = small_container(5.5, 1.4);
    let s = &r.summary;
    let t_empty = s.container_empty_s.expect("empties by 1.4 s");
    assert_eq!(s.links_c, 5);
    assert!(!r
        .events
        .iter()
        .any(|e| e.kind == "split_c" && e.t_s == t_empty));
    // located to 1e−9 s at L̇ < 1e3 m/s: 1e−6 m
    assert!((s.payout_c_m - 5.5).abs() <= 1e-6, "{}", s.payout_c_m);
    let after = r.timeseries.iter().find(|x| x.t_s > t_empty).unwrap();
    assert!(
        (after.first_link_m - 1.5).abs() <= 1e-6,
        "{}",
        after.first_link_m
    );
    assert_eq!(after.first_link_rate_mps, 0.0);
    assert!(s.arrest_impulse_n_s > 0.0 && s.arrest_energy_loss_j >= 0.0);
}

#[test]
fn arrest_of_a_single_link_removes_the_radial_velocity() {
    // One link from a fixed Ĉ, free tip: the inelastic impact removes exactly the radial
    // component, J = m L̇ and ½ m L̇² is dissipated; the tangential motion survives.
    let pts = [Vec3::zeros(), Vec3::new(1.2, -0.9, 0.4)];
    let sc = polyline(
        &pts,
        TipCondition::Free,
        PointPath::Fixed { point_m: [0.0; 3] },
    );
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    let mut ws = Workspace::default();
    state.modes.c_mode = CMode::Paying;
    state.modes.links[0].length = state.y[0] - 0.3;
    kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
    let ldot = 6.0;
    let vels = rod_velocities(&ws, Vec3::zeros(), ldot, 0.9, None);
    set_velocities(&mut state, Vec3::zeros(), ldot, &vels, &ws);
    kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
    let (v0, m, u) = (ws.vel[0], ws.mass[0], ws.u[0]);
    let a = container_empty(&model, &mut state, &mut ws).unwrap();
    kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
    // round-off only: 1e−12 relative
    assert!(
        (a.impulse_c - m * ldot).abs() <= 1e-12 * m * ldot,
        "J = {}",
        a.impulse_c
    );
    assert!((a.dissipated - 0.5 * m * ldot * ldot).abs() <= 1e-12 * a.kinetic_energy_before);
    let expect = v0 - u * v0.dot(&u);
    assert!((ws.vel[0] - expect).norm() <= 1e-12 * v0.norm());
    assert_eq!(state.y[1], 0.0);
    assert_eq!(state.modes.c_mode, CMode::Exhausted);
    assert!((state.modes.links[0].length - state.y[0]).abs() == 0.0);
    assert!((state.modes.payout_committed - 0.3).abs() <= 1e-12);
}

#[test]
fn arrest_of_a_straight_chain_moving_out_stops_it() {
    // Five collinear links all moving out along the line at L̇ with Ĉ fixed and free tip: the
    // whole chain stops, J = (Σ m) L̇, all kinetic energy dissipated.
    let dir = Vec3::new(0.6, -0.7, 0.2).normalize();
    let pts: Vec<Vec3> = (0..=5).map(|k| dir * (0.7 * k as f64)).collect();
    let sc = polyline(
        &pts,
        TipCondition::Free,
        PointPath::Fixed { point_m: [0.0; 3] },
    );
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    let mut ws = Workspace::default();
    state.modes.c_mode = CMode::Paying;
    let ldot = 4.0;
    state.y[1] = ldot;
    kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
    let m_tot: f64 = ws.mass.iter().sum();
    let a = container_empty(&model, &mut state, &mut ws).unwrap();
    kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
    assert!(
        (a.impulse_c - m_tot * ldot).abs() <= 1e-12 * m_tot * ldot,
        "J = {}",
        a.impulse_c
    );
    assert!(
        (a.kinetic_energy_before - 0.5 * m_tot * ldot * ldot).abs()
            <= 1e-12 * a.kinetic_energy_before
    );
    assert!(ke(&ws) <= 1e-24 + 1e-12 * a.kinetic_energy_before);
    assert!((a.dissipated - a.kinetic_energy_before).abs() <= 1e-12 * a.kinetic_energy_before);
}

/// Checks the arrest of a bent chain with the tip on TP: constraints after, the energy
/// balance, and that Δv is M-orthogonal to every admissible velocity (the KKT condition of
/// min ½ΔvᵀMΔv: the impulses do no work on motions the constraints allow).
fn check_track_arrest(c_path: PointPath, t: f64, c_at_rest: bool) {
    let base = Scenario::paper_example();
    let c_pos = match &c_path {
        PointPath::Fixed { point_m } => Vec3::from(*point_m),
        _ => Vec3::zeros(),
    };
    let pts = chain_to_track(&base, c_pos);
    let sc = polyline(&pts, TipCondition::Track, c_path);
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    let mut ws = Workspace::default();
    state.modes.c_mode = CMode::Paying;
    state.modes.links[0].length = state.y[0] - 0.25;
    state.t = t;
    kinematics(&model, &state.modes, t, &state.y.clone(), &mut ws);
    let n = ws.u.len();
    let tip_s = model.track.project(&ws.pos[n - 1], 12.0).0;
    let (nt, np1, np2) = track_frame(&model.track.eval(tip_s).d1);
    let c = model.c_path.eval(t);
    let ldot = 9.0;
    let vels = rod_velocities(&ws, c.d1, ldot, 1.7, Some(nt));
    set_velocities(&mut state, c.d1, ldot, &vels, &ws);
    kinematics(&model, &state.modes, t, &state.y.clone(), &mut ws);
    let (vel0, mass, u, len) = (
        ws.vel.clone(),
        ws.mass.clone(),
        ws.u.clone(),
        ws.len.clone(),
    );
    let ke0 = ke(&ws);
    let a = container_empty(&model, &mut state, &mut ws).unwrap();
    kinematics(&model, &state.modes, t, &state.y.clone(), &mut ws);
    let vel1 = ws.vel.clone();
    let vscale = vel0.iter().map(|v| v.norm()).fold(0.0, f64::max);
    // constraints after: L̇ = 0, every rod (the first from Ĉ) inextensible, tip along TP;
    // 1e−12 of the velocity scale (round-off of an O(n) solve)
    assert_eq!(state.y[1], 0.0);
    let mut prev = c.d1;
    for k in 0..n {
        assert!(
            (vel1[k] - prev).dot(&u[k]).abs() <= 1e-12 * vscale,
            "rod {k}"
        );
        prev = vel1[k];
    }
    let vt = vel1[n - 1];
    assert!(
        vt.dot(&np1).abs() <= 1e-12 * vscale,
        "v·n_p1 = {:e}",
        vt.dot(&np1)
    );
    assert!(
        vt.dot(&np2).abs() <= 1e-12 * vscale,
        "v·n_p2 = {:e}",
        vt.dot(&np2)
    );
    // energy bookkeeping: reported KE matches ours; dissipated = ½ΔvᵀMΔv ≥ 0
    let dv: Vec<Vec3> = (0..n).map(|k| vel1[k] - vel0[k]).collect();
    let diss: f64 = (0..n).map(|k| 0.5 * mass[k] * dv[k].norm_squared()).sum();
    assert!((a.kinetic_energy_before - ke0).abs() <= 1e-12 * ke0);
    assert!((a.kinetic_energy_after - ke(&ws)).abs() <= 1e-12 * ke0);
    assert!((a.dissipated - diss).abs() <= 1e-12 * ke0);
    assert!(a.dissipated > 0.0 && a.impulse_c > 0.0, "{a:?}");
    if c_at_rest {
        assert!(
            (a.dissipated - (a.kinetic_energy_before - a.kinetic_energy_after)).abs()
                <= 1e-12 * ke0
        );
    }
    // KKT: for admissible δv (δv_Ĉ = 0, rods, L̇ = 0, tip along n_t): Σ m Δv·δv = 0
    let dv_norm = (2.0 * diss).sqrt();
    for seed in [0.2, 3.1, 5.5] {
        let mut dws = Workspace {
            u: u.clone(),
            len: len.clone(),
            ..Default::default()
        };
        dws.mass = mass.clone();
        let dvs = rod_velocities(&dws, Vec3::zeros(), 0.0, seed, Some(nt));
        let work: f64 = (0..n).map(|k| mass[k] * dv[k].dot(&dvs[k])).sum();
        let dvs_norm = (0..n)
            .map(|k| mass[k] * dvs[k].norm_squared())
            .sum::<f64>()
            .sqrt();
        assert!(
            work.abs() <= 1e-12 * dv_norm * dvs_norm,
            "impulses do work {work:e} on an admissible motion"
        );
    }
}

#[test]
fn arrest_with_tip_on_tp_is_the_mass_weighted_projection() {
    check_track_arrest(
        PointPath::Fixed {
            point_m: [0.0, -3.0, 1.0],
        },
        0.0,
        true,
    );
}

#[test]
fn arrest_with_moving_c_is_the_mass_weighted_projection() {
    let base = Scenario::paper_example();
    check_track_arrest(base.platform_c.path.clone(), 0.0, false);
}

/// One link of length L hanging from a fixed Ĉ, free tip, moving horizontally at `v` at the
/// bottom: the tension needed to hold L is m (g + v²/L).
fn hanging(tbar: f64, v: f64, container: f64) -> (Model, State, f64) {
    let len = 1.5;
    let pts = [Vec3::zeros(), Vec3::new(0.0, -len, 0.0)];
    let mut sc = polyline(
        &pts,
        TipCondition::Free,
        PointPath::Fixed { point_m: [0.0; 3] },
    );
    sc.platform_c.tension_limit_n = tbar;
    sc.platform_c.container_m = container;
    sc.environment.air_density_kg_m3 = 0.0;
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    let i = Y_HEAD + 3;
    state.y[i] = v / len; // u̇ = (v/L) n1 ⊥ u = −n2
    let m = model.rho * len;
    let hold = m * (G + v * v / len);
    (model, state, hold)
}

#[test]
fn payout_starts_iff_holding_needs_more_than_tbar() {
    let mut ws = Workspace::default();
    for v in [0.0, 2.5] {
        // 1e−6 relative margins around the hand-solved holding tension
        let hold = hanging(1.0, v, 10.0).2;
        let (model, mut st, _) = hanging(hold * (1.0 - 1e-6), v, 10.0);
        assert_eq!(
            decide_payout(&model, &mut st, &mut ws, false).unwrap(),
            PayoutChange::Started
        );
        assert_eq!(st.modes.c_mode, CMode::Paying);
        assert_eq!(st.y[1], 0.0);
        let (model, mut st, _) = hanging(hold * (1.0 + 1e-6), v, 10.0);
        assert_eq!(
            decide_payout(&model, &mut st, &mut ws, false).unwrap(),
            PayoutChange::None
        );
        assert_eq!(st.modes.c_mode, CMode::Holding);
        // an empty container never starts
        let (model, mut st, _) = hanging(hold * 0.5, v, 0.0);
        assert_eq!(
            decide_payout(&model, &mut st, &mut ws, false).unwrap(),
            PayoutChange::None
        );
        // paying with L̇ = 0: freeze iff holding needs at most T̄
        for (factor, expect) in [
            (1.0 + 1e-6, PayoutChange::Stopped),
            (1.0 - 1e-6, PayoutChange::None),
        ] {
            let (model, mut st, _) = hanging(hold * factor, v, 10.0);
            st.modes.c_mode = CMode::Paying;
            st.modes.links[0].length = st.y[0] - 0.2;
            assert_eq!(
                decide_payout(&model, &mut st, &mut ws, false).unwrap(),
                expect,
                "v {v} factor {factor}"
            );
            if expect == PayoutChange::Stopped {
                assert_eq!(st.modes.c_mode, CMode::Holding);
                assert_eq!(
                    st.modes.links[0].length, st.y[0],
                    "frozen length becomes nominal"
                );
                assert!((st.modes.payout_committed - 0.2).abs() <= 1e-12);
            }
        }
    }
}

/// ∫_0^φ dψ / √(1 − k² sin²ψ) (incomplete elliptic integral of the first kind), Simpson's
/// rule on a smooth integrand: 4000 intervals give ~1e−15.
fn ellip_f(phi: f64, k: f64) -> f64 {
    let n = 4000;
    let h = phi / n as f64;
    let f = |x: f64| 1.0 / (1.0 - k * k * x.sin().powi(2)).sqrt();
    let mut s = f(0.0) + f(phi);
    for i in 1..n {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[test]
fn pendulum_pays_out_at_tbar_and_freezes() {
    // A single link L = 2 m released at rest at θ0 = 1.5 rad from a fixed Ĉ, free tip, no
    // air; T̄ = f m g, f = 2.5. Holding needs T = m g (3 cos θ − 2 cos θ0), which first
    // exceeds T̄ at cos θ1 = (f + 2 cos θ0)/3 on the first down-swing; with
    // sin(θ/2) = k sin ψ, k = sin(θ0/2), that instant is t1 = √(L/g) [K(k) − F(ψ1, k)].
    // Paying out, L̈ = L θ̇² + g cos θ − T̄/(ρL) turns negative on the up-swing and L̇ returns
    // to 0: a freeze; the next down-swing pays out again.
    let (len, th0, f) = (2.0_f64, 1.5_f64, 2.5_f64);
    let pts = [
        Vec3::zeros(),
        Vec3::new(len * th0.sin(), -len * th0.cos(), 0.0),
    ];
    let mut sc = polyline(
        &pts,
        TipCondition::Free,
        PointPath::Fixed { point_m: [0.0; 3] },
    );
    sc.environment.air_density_kg_m3 = 0.0;
    let m = sc.cable.linear_density_kg_m * len;
    let tbar = f * m * G;
    sc.platform_c.tension_limit_n = tbar;
    sc.platform_c.container_m = 50.0;
    sc.platform_c.split_length_m = 20.0; // no split in this run
    sc.simulation.t_end_s = 3.0;
    sc.simulation.rtol = 1e-11;
    sc.simulation.atol = 1e-13;
    let r = run(&sc);
    let k = (th0 / 2.0).sin();
    let th1 = ((f + 2.0 * th0.cos()) / 3.0).acos();
    let psi1 = ((th1 / 2.0).sin() / k).asin();
    let t1 = (len / G).sqrt() * (ellip_f(std::f64::consts::FRAC_PI_2, k) - ellip_f(psi1, k));
    let starts: Vec<f64> = r
        .events
        .iter()
        .filter(|e| e.kind == "payout_start")
        .map(|e| e.t_s)
        .collect();
    let freezes: Vec<f64> = r
        .events
        .iter()
        .filter(|e| e.kind == "payout_freeze")
        .map(|e| e.t_s)
        .collect();
    assert!(
        freezes.len() >= 2 && starts.len() >= 2,
        "events: {:?}",
        r.events
    );
    // the first start: event location 1e−9 s plus the integration error of the swing (rtol
    // 1e−11): 1e−7 s
    assert!(
        (starts[0] - t1).abs() <= 1e-7,
        "payout starts at {} s, analytic {t1} s",
        starts[0]
    );
    let row = |t: f64, pre: &str| {
        r.timeseries
            .iter()
            .find(|x| x.t_s == t && x.event.starts_with(pre))
            .unwrap_or_else(|| panic!("no {pre} row at {t}"))
    };
    for &t in &freezes {
        // L̇ reached 0 (located to 1e−9 s at |L̈| < 1e2 m/s²) ...
        let b = row(t, "before:");
        assert!(
            b.first_link_rate_mps.abs() <= 1e-7,
            "L̇ = {}",
            b.first_link_rate_mps
        );
        // ... and holding the frozen length needs at most T̄ (the after-row is in holding)
        let a = row(t, "after:");
        assert!(
            a.tension_c_n <= tbar * (1.0 + 1e-12),
            "holding needs {} > T̄ {tbar}",
            a.tension_c_n
        );
        assert_eq!(a.first_link_rate_mps, 0.0);
    }
    for &t in starts.iter().filter(|&&t| t > 0.0) {
        // located where the holding tension crosses T̄ (right end of the bracket, so ≥ T̄);
        // |dT/dt| < 1 N/s here, so within 1e−9 N above it
        let b = row(t, "before:");
        assert!(
            b.tension_c_n >= tbar * (1.0 - 1e-12) && b.tension_c_n <= tbar + 1e-9,
            "payout started at holding tension {} (T̄ {tbar})",
            b.tension_c_n
        );
    }
    // never above T̄ (paying: = T̄; holding: below it until the located crossing)
    for x in &r.timeseries {
        assert!(
            x.tension_c_n <= tbar + 1e-9,
            "t = {}: {} > T̄",
            x.t_s,
            x.tension_c_n
        );
    }
    assert!(r.summary.payout_c_m > 0.0);
}

/// RK4 on the paying-out pendulum in polar form (θ from −n2 towards n1), tip mass ρL at the
/// end of the growing link pulled back by T̄:
///   L̈ = L θ̇² + g cos θ − T̄/(ρL),   L θ̈ + 2 L̇ θ̇ = −g sin θ.
fn paying_pendulum(mut s: [f64; 4], tbar_over_rho: f64, t: f64, h: f64) -> [f64; 4] {
    let f = |s: [f64; 4]| {
        let [l, ld, th, thd] = s;
        [
            ld,
            l * thd * thd + G * th.cos() - tbar_over_rho / l,
            thd,
            (-G * th.sin() - 2.0 * ld * thd) / l,
        ]
    };
    let n = (t / h).round() as usize;
    let h = t / n as f64;
    let add = |a: [f64; 4], b: [f64; 4], c: f64| [0, 1, 2, 3].map(|i| a[i] + c * b[i]);
    for _ in 0..n {
        let k1 = f(s);
        let k2 = f(add(s, k1, h / 2.0));
        let k3 = f(add(s, k2, h / 2.0));
        let k4 = f(add(s, k3, h));
        s = [0, 1, 2, 3].map(|i| s[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    s
}

#[test]
fn paying_out_pendulum_follows_its_equations_until_the_freeze() {
    // The pendulum of `pendulum_pays_out_at_tbar_and_freezes`: from the payout start (where
    // θ̇² = 2g/L (cos θ − cos θ0), L̇ = 0) the tip follows the polar equations above; L̇
    // returns to 0 at the freeze.
    let (len, th0, f) = (2.0_f64, 1.5_f64, 2.5_f64);
    let pts = [
        Vec3::zeros(),
        Vec3::new(len * th0.sin(), -len * th0.cos(), 0.0),
    ];
    let mut sc = polyline(
        &pts,
        TipCondition::Free,
        PointPath::Fixed { point_m: [0.0; 3] },
    );
    sc.environment.air_density_kg_m3 = 0.0;
    let rho = sc.cable.linear_density_kg_m;
    let tbar = f * rho * len * G;
    sc.platform_c.tension_limit_n = tbar;
    sc.platform_c.container_m = 50.0;
    sc.platform_c.split_length_m = 20.0;
    sc.simulation.t_end_s = 1.3;
    sc.simulation.rtol = 1e-11;
    sc.simulation.atol = 1e-13;
    let snaps = [0.75, 0.85, 0.95, 1.05];
    sc.simulation.snapshot_times_s = snaps.to_vec();
    let r = run(&sc);
    let t1 = r
        .events
        .iter()
        .find(|e| e.kind == "payout_start")
        .unwrap()
        .t_s;
    let t_f = r
        .events
        .iter()
        .find(|e| e.kind == "payout_freeze")
        .unwrap()
        .t_s;
    let th1 = ((f + 2.0 * th0.cos()) / 3.0).acos();
    let thd1 = -(2.0 * G / len * (th1.cos() - th0.cos())).sqrt(); // swinging down towards 0
    let s1 = [len, 0.0, th1, thd1];
    // RK4 at h = 1e−5 s: global error ~1e−15; the run is at rtol 1e−11, so 1e−8 m / m/s
    for &ts in &snaps {
        let [l, ld, th, _] = paying_pendulum(s1, tbar / rho, ts - t1, 1e-5);
        let p = r
            .snapshots
            .iter()
            .find(|x| (x.t_s - ts).abs() < 1e-9 && x.point == 1)
            .unwrap();
        let expect = Vec3::new(l * th.sin(), -l * th.cos(), 0.0);
        let got = Vec3::new(p.x_m, p.y_m, p.z_m);
        assert!(
            (got - expect).norm() <= 1e-8,
            "t = {ts}: tip {got:?}, polar ODE {expect:?}"
        );
        let row = r.timeseries.iter().find(|x| x.t_s == p.t_s).unwrap();
        assert!((row.first_link_m - l).abs() <= 1e-8);
        assert!(
            (row.first_link_rate_mps - ld).abs() <= 1e-8,
            "L̇ {} vs {ld}",
            row.first_link_rate_mps
        );
        assert!((row.tension_c_n - tbar).abs() <= 1e-12 * tbar);
    }
    // the freeze: L̇(t_f) = 0 on the ODE's trajectory; |L̈| ≈ 5 m/s² there, so 1e−8 m/s of
    // L̇ error is 2e−9 s: assert 1e−7 s
    let ld_at = |t: f64| paying_pendulum(s1, tbar / rho, t - t1, 1e-5)[1];
    let (mut a, mut b) = (t_f - 0.05, t_f + 0.05);
    assert!(ld_at(a) > 0.0 && ld_at(b) < 0.0);
    for _ in 0..60 {
        let m = 0.5 * (a + b);
        if ld_at(m) > 0.0 {
            a = m
        } else {
            b = m
        }
    }
    assert!(
        (t_f - a).abs() <= 1e-7,
        "freeze at {t_f} s, ODE L̇ = 0 at {a} s"
    );
}
