//! Whole-run physics checks without drag, payout or releases (issue 2, "Proof"):
//! energy conservation of a bent, moving chain (with and without bending stiffness), energy
//! decay with bending damping, the simple pendulum's exact (elliptic) period and tension, and
//! the conical pendulum's tension m g / cos β and rotation rate.
//!
//! Every expected value is derived here from mechanics, never copied from an engine run.

use cablesweep::dynamics::rhs::kinematics;
use cablesweep::dynamics::{evaluate, Workspace};
use cablesweep::integrate::{error_norm, merson_step, step_factor, Stages};
use cablesweep::model::TipMode;
use cablesweep::scenario::{InitialCable, PointPath, SolverChoice, TipCondition};
use cablesweep::state::State;
use cablesweep::trajectory::Vec3;
use cablesweep::trajectory::{track_frame, TrackCurve};
use cablesweep::{simulate, Model, RunOptions, Scenario};

const G: f64 = 9.81;

/// The paper example stripped of everything that exchanges energy with the cable: no air, Ĉ
/// fixed at the origin, free tip, no payout (container 0, huge T̄).
fn conservative_scenario(points: &[Vec3], vels: &[Vec3]) -> Scenario {
    let mut sc = Scenario::paper_example();
    sc.environment.air_density_kg_m3 = 0.0;
    sc.environment.gravity_mps2 = G;
    sc.platform_c.path = PointPath::Fixed {
        point_m: points[0].into(),
    };
    sc.platform_c.container_m = 0.0;
    sc.platform_c.tension_limit_n = 1e9;
    sc.tip = TipCondition::Free;
    sc.initial_cable = InitialCable::Polyline {
        points_m: points.iter().map(|p| (*p).into()).collect(),
        velocities_mps: Some(vels.iter().map(|v| (*v).into()).collect()),
    };
    sc.events = Default::default();
    sc
}

/// A bent, twisted 10-link chain hanging from Ĉ = 0 with unequal links, and point velocities
/// built link by link as v_k = v_{k−1} + ω_k × (L_k u_k) (ω_k arbitrary), so every rod keeps
/// its length: (v_k − v_{k−1})·u_k = 0 exactly, and v_Ĉ = 0.
fn bent_chain() -> (Vec<Vec3>, Vec<Vec3>) {
    let n = 10;
    let mut pts = vec![Vec3::zeros()];
    let mut vels = vec![Vec3::zeros()];
    for k in 0..n {
        let kf = k as f64;
        let len = 0.6 + 0.05 * kf;
        let a = -1.2 + 0.3 * kf; // heading in the vertical n1–n2 plane
        let b = 0.3 * (1.3 * kf).sin(); // out of plane
        let u = Vec3::new(b.cos() * a.cos(), b.cos() * a.sin(), b.sin());
        let omega = Vec3::new(0.4 * kf.cos(), 0.7 - 0.1 * kf, 0.5 * (2.0 * kf).sin());
        let p = pts[k] + u * len;
        let v = vels[k] + omega.cross(&(u * len));
        pts.push(p);
        vels.push(v);
    }
    (pts, vels)
}

/// The joints' bending energy Σ_j EI/L̄_j (1 − u_j·u_{j+1}), L̄_j the mean length of the two
/// links at joint j: the potential whose gradient is the engine's bending couple (a joint of
/// angle θ stores EI/L̄ (1 − cos θ) ≈ EI θ²/(2 L̄)).
fn bending_energy(model: &Model, u: &[Vec3], len: &[f64]) -> f64 {
    (0..u.len().saturating_sub(1))
        .map(|j| {
            model.bending_stiffness / (0.5 * (len[j] + len[j + 1])) * (1.0 - u[j].dot(&u[j + 1]))
        })
        .sum()
}

/// Kinetic, gravitational and bending energy of the state (t, y), from the engine's
/// kinematics (positions and velocities of the point masses; mass of link k at its end).
fn energies(model: &Model, state: &State, t: f64, y: &[f64], ws: &mut Workspace) -> [f64; 3] {
    kinematics(model, &state.modes, t, y, ws);
    let n = state.modes.n_links();
    let ke: f64 = (0..n)
        .map(|k| 0.5 * ws.mass[k] * ws.vel[k].norm_squared())
        .sum();
    // gravity is model.gravity = −g n2: potential −m g·p
    let pe: f64 = (0..n)
        .map(|k| -ws.mass[k] * model.gravity.dot(&ws.pos[k]))
        .sum();
    let eb = bending_energy(model, &ws.u, &ws.len);
    [ke, pe, eb]
}

/// Integrates the model's equations with the engine's Merson step and rod projection (the
/// driver's scheme) from the initial state to t_end, calling `each` after every accepted step.
/// (The driver's `simulate` does not expose velocities, which energy needs.) The state is
/// augmented by one last entry, W = ∫ P dt, the work of the forces from outside the cable,
/// integrated by the same steps: P = T·v_tip (the tip's thrust T = ρv²n_t, tip on TP only)
/// minus T_0 u_0·v_Ĉ (the platform's pull through the first rod; a massless rigid rod passes
/// it on to P_0 unchanged as (v_0 − v_Ĉ)·u_0 = 0). The tip's constraint force does no work
/// in every mode used here, and is deliberately not taken from the engine (its F·v_tip would
/// absorb a spurious tangential component): free, no force; fixed, v_tip = 0; on TP, which
/// does not move, only forces normal to TP are ideal, and those are workless.
fn integrate(
    model: &Model,
    solver: SolverChoice,
    rtol: f64,
    atol: f64,
    t_end: f64,
    mut each: impl FnMut(f64, &[f64], &State, &mut Workspace),
) -> usize {
    let state = State::initial(model);
    let mut ws = Workspace::default();
    let mut ws_f = Workspace::default();
    let n = state.y.len();
    let on_track = model.tip == TipMode::Track;
    assert!(
        !matches!(model.tip, TipMode::Path(_)),
        "a tip on a moving path does work: give it from the prescribed motion"
    );
    let mut rhs = |tt: f64, yy: &[f64], dy: &mut [f64]| {
        let e = evaluate(
            model,
            &state.modes,
            tt,
            &yy[..n],
            &mut dy[..n],
            &mut ws_f,
            solver,
        )?;
        // after an evaluation the kinematics are in the per-link arrays (`evaluate` leaves the
        // AoS copies ws.u, ws.vel… to `kinematics`)
        let (a, tip) = (&ws_f.arrays, state.modes.n_links() - 1);
        let v_tip = Vec3::new(a.vx[tip], a.vy[tip], a.vz[tip]);
        let u_0 = Vec3::new(a.ux[0], a.uy[0], a.uz[0]);
        let thrust = if on_track {
            let nt = model.track.eval(e.tip_param).d1.normalize();
            model.rho * e.release_speed * e.release_speed * nt.dot(&v_tip)
        } else {
            0.0
        };
        let v_c = model.c_path.eval(tt).d1;
        dy[n] = thrust - e.tension_c * u_0.dot(&v_c);
        Ok::<(), cablesweep::dynamics::Singular>(())
    };
    let mut y = state.y.clone();
    y.push(0.0);
    let mut f0 = vec![0.0; n + 1];
    rhs(0.0, &y, &mut f0).unwrap();
    let (mut y1, mut err, mut f1) = (vec![0.0; n + 1], vec![0.0; n + 1], vec![0.0; n + 1]);
    let mut stages = Stages::default();
    let (mut t, mut h, mut steps) = (0.0_f64, 1e-4_f64, 0usize);
    each(0.0, &y, &state, &mut ws);
    while t < t_end {
        let h_try = h.min(t_end - t).min(0.01);
        merson_step(&mut rhs, t, &y, &f0, h_try, &mut y1, &mut err, &mut stages).unwrap();
        State::project_links(&mut y1, state.modes.n_links());
        let en = error_norm(&err, &y, &y1, rtol, atol);
        h = h_try * step_factor(en);
        if en > 1.0 {
            continue;
        }
        t = if h_try == t_end - t { t_end } else { t + h_try };
        y.copy_from_slice(&y1);
        rhs(t, &y, &mut f1).unwrap();
        f0.copy_from_slice(&f1);
        steps += 1;
        each(t, &y, &state, &mut ws);
    }
    steps
}

/// Runs the chain for 2 s and returns (max |ΔE| / (m g ℓ), KE range / (m g ℓ), E series).
fn energy_drift(model: &Model, solver: SolverChoice) -> (f64, f64, Vec<f64>) {
    let ell: f64 = model
        .initial_points
        .windows(2)
        .map(|w| (w[1] - w[0]).norm())
        .sum();
    let mgl = model.rho * ell * G * ell;
    let mut e0 = None;
    let (mut worst, mut ke_min, mut ke_max) = (0.0_f64, f64::INFINITY, 0.0_f64);
    let mut series = vec![];
    integrate(model, solver, 1e-11, 1e-13, 2.0, |t, y, st, ws| {
        let [ke, pe, eb] = energies(model, st, t, y, ws);
        let e = ke + pe + eb - y[y.len() - 1]; // minus the work from outside
        let e0 = *e0.get_or_insert(e);
        worst = worst.max((e - e0).abs() / mgl);
        ke_min = ke_min.min(ke);
        ke_max = ke_max.max(ke);
        series.push(e / mgl);
    });
    (worst, (ke_max - ke_min) / mgl, series)
}

/// The bound: |ΔE| ≤ 1e−8 m g ℓ over 2 s. With rtol = 1e−11 the integrator's global
/// error is ≲ 1e−9 of the state, so the bound leaves room for round-off and the rod
/// re-projection, while a non-conservative right-hand side (a wrong Coriolis/centripetal term,
/// a mis-signed tension, the tip's or Ĉ's constraint doing work) gives ΔE of order m g ℓ.
const ENERGY_TOL: f64 = 1e-8;

#[test]
fn chain_energy_is_conserved_stable_and_three_pass() {
    let (pts, vels) = bent_chain();
    let model = Model::new(&conservative_scenario(&pts, &vels)).unwrap();
    for solver in [SolverChoice::Stable, SolverChoice::ThreePass] {
        let (drift, ke_swing, _) = energy_drift(&model, solver);
        // the test is not vacuous: kinetic and potential energy trade a sizeable amount
        assert!(ke_swing > 0.05, "{solver:?}: KE swing only {ke_swing}");
        assert!(
            drift <= ENERGY_TOL,
            "{solver:?}: |ΔE| = {drift:e} m g ℓ over 2 s"
        );
    }
}

#[test]
fn chain_energy_with_bending_stiffness_is_conserved() {
    let (pts, vels) = bent_chain();
    let mut sc = conservative_scenario(&pts, &vels);
    // EI chosen so the initial bending energy is ~10 % of m g ℓ (checked below)
    sc.cable.bending_stiffness_n_m2 = 0.02;
    let model = Model::new(&sc).unwrap();
    let state = State::initial(&model);
    let mut ws = Workspace::default();
    let ell: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mgl = model.rho * ell * G * ell;
    let [_, _, eb0] = energies(&model, &state, 0.0, &state.y, &mut ws);
    assert!(
        eb0 > 0.02 * mgl,
        "bending energy too small to matter: {eb0}"
    );
    let (drift, ke_swing, _) = energy_drift(&model, SolverChoice::Stable);
    assert!(ke_swing > 0.05, "KE swing only {ke_swing}");
    assert!(drift <= ENERGY_TOL, "|ΔE| = {drift:e} m g ℓ with EI > 0");
}

#[test]
fn bending_damping_only_dissipates() {
    let (pts, vels) = bent_chain();
    let mut sc = conservative_scenario(&pts, &vels);
    sc.cable.bending_stiffness_n_m2 = 0.02;
    sc.cable.bending_damping_n_m2_s = 0.002;
    let model = Model::new(&sc).unwrap();
    let (_, _, series) = energy_drift(&model, SolverChoice::Stable);
    // Rayleigh damping removes energy at a rate ≥ 0 at every instant: E never rises by more
    // than the conservative case's integration noise (ENERGY_TOL over the whole run) ...
    for w in series.windows(2) {
        assert!(
            w[1] <= w[0] + ENERGY_TOL,
            "energy rose: {} -> {}",
            w[0],
            w[1]
        );
    }
    // ... and it does remove a measurable amount (a damping term with the wrong sign, or none,
    // fails here or above)
    let lost = series[0] - series.last().unwrap();
    assert!(lost > 1e-3, "damping removed only {lost:e} m g ℓ");
}

#[test]
fn chain_with_both_ends_fixed_conserves_energy() {
    // The same chain with its tip held fixed (end condition "fixed": all three tip directions
    // prescribed): the tip's constraint force does no work either. The point before the tip
    // gets a velocity meeting both its rods: v·u_{N−1} = v_{N−2}·u_{N−1}, v·u_N = 0 (v_N = 0).
    let (pts, mut vels) = bent_chain();
    let n = pts.len() - 1;
    let (ua, ub) = (
        (pts[n - 1] - pts[n - 2]).normalize(),
        (pts[n] - pts[n - 1]).normalize(),
    );
    let target = vels[n - 2].dot(&ua);
    // x = α ua + β ub + γ ua×ub with x·ua = target, x·ub = 0
    let c = ua.dot(&ub);
    let det = 1.0 - c * c;
    let (alpha, beta) = (target / det, -c * target / det);
    vels[n - 1] = ua * alpha + ub * beta + ua.cross(&ub) * 1.3;
    vels[n] = Vec3::zeros();
    let mut sc = conservative_scenario(&pts, &vels);
    sc.tip = TipCondition::Fixed;
    let model = Model::new(&sc).unwrap();
    for solver in [SolverChoice::Stable, SolverChoice::ThreePass] {
        let (drift, ke_swing, _) = energy_drift(&model, solver);
        // held at both ends the chain swings less, but still 1e6 × the tolerance
        assert!(ke_swing > 0.005, "{solver:?}: KE swing only {ke_swing}");
        assert!(drift <= ENERGY_TOL, "{solver:?}: |ΔE| = {drift:e} m g ℓ");
    }
}

/// Complete elliptic integral of the first kind K(k) by the arithmetic–geometric mean.
fn ellip_k(k: f64) -> f64 {
    let (mut a, mut b) = (1.0_f64, (1.0 - k * k).sqrt());
    for _ in 0..40 {
        let (a1, b1) = (0.5 * (a + b), (a * b).sqrt());
        a = a1;
        b = b1;
    }
    std::f64::consts::PI / (2.0 * a)
}

fn pendulum_scenario(len: f64, tip: Vec3, v_tip: Vec3, t_end: f64, snaps: Vec<f64>) -> Model {
    let mut sc = conservative_scenario(&[Vec3::zeros(), tip], &[Vec3::zeros(), v_tip]);
    let s = &mut sc.simulation;
    s.t_end_s = t_end;
    s.rtol = 1e-11;
    s.atol = 1e-13;
    s.max_step_s = 2e-3;
    s.snapshot_times_s = snaps;
    let m = Model::new(&sc).unwrap();
    assert!((m.initial_points[1].norm() - len).abs() < 1e-12);
    m
}

#[test]
fn simple_pendulum_period_and_tension() {
    // One link L = 2 m from a fixed Ĉ, released at rest at θ0 = 0.5 rad: a simple pendulum
    // (the link's mass is lumped at its end). Exact period T = 4√(L/g) K(sin(θ0/2)).
    let (len, th0) = (2.0_f64, 0.5_f64);
    let period = 4.0 * (len / G).sqrt() * ellip_k((th0 / 2.0).sin());
    // the finite-amplitude series T0(1 + θ0²/16 + 11θ0⁴/3072) agrees to its next term
    // (173/737280 θ0⁶ ≈ 4e−6), so K is right and the correction is really exercised:
    let t0 = 2.0 * std::f64::consts::PI * (len / G).sqrt();
    let series = t0 * (1.0 + th0 * th0 / 16.0 + 11.0 * th0.powi(4) / 3072.0);
    assert!((period / series - 1.0).abs() < 1e-5);
    assert!(period / t0 - 1.0 > 0.015);
    // snapshots at quarter periods (bottom, x = 0) and full periods (turning points)
    let snaps: Vec<f64> = (1..=6).map(|j| j as f64 * period / 4.0).collect();
    let tip = Vec3::new(len * th0.sin(), -len * th0.cos(), 0.0);
    let model = pendulum_scenario(len, tip, Vec3::zeros(), 1.55 * period, snaps.clone());
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(run.summary.status, "ok", "{}", run.summary.reason);
    let m = model.rho * len;
    let vmax = (2.0 * G * len * (1.0 - th0.cos())).sqrt();
    for (j, &ts) in snaps.iter().enumerate() {
        let p = run
            .snapshots
            .iter()
            .find(|r| (r.t_s - ts).abs() < 1e-9 && r.point == 1)
            .expect("snapshot row");
        let ts = p.t_s; // a snapshot on the output grid takes the grid's time
        let expect_x = match (j + 1) % 4 {
            0 => len * th0.sin(),  // back at the start
            2 => -len * th0.sin(), // the other turning point
            _ => 0.0,              // the bottom
        };
        // At the bottom the tip moves at v_max, so |x| ≤ 1e−9 m pins the period to
        // 1e−9/v_max ≈ 7e−10 s per quarter (the integration is at rtol 1e−11); at the
        // turning points x is insensitive to timing, 1e−9 m checks the amplitude (energy).
        assert!(
            (p.x_m - expect_x).abs() <= 1e-9,
            "t = {ts}: x = {} expected {expect_x} (v_max {vmax})",
            p.x_m
        );
        assert!(p.z_m.abs() <= 1e-12, "left the swing plane: z = {}", p.z_m);
        // tension from energy: T = m g (3 cos θ − 2 cos θ0), cos θ = −y/L; the snapshot time
        // is also a time-series row (same sample). 1e−8 relative: the positions are good to
        // ~1e−10 m, and T is an algebraic function of them.
        let row = run.timeseries.iter().find(|r| r.t_s == ts).unwrap();
        let cos = -p.y_m / len;
        let expect_t = m * G * (3.0 * cos - 2.0 * th0.cos());
        assert!(
            (row.tension_c_n - expect_t).abs() <= 1e-8 * expect_t,
            "t = {ts}: tension {} expected {expect_t}",
            row.tension_c_n
        );
    }
}

#[test]
fn conical_pendulum_tension_and_rate() {
    // Tip on a horizontal circle: θ̇-free steady state with ω² = g/(L cos β); the rod's
    // tension balances gravity along the vertical: T cos β = m g.
    let (len, beta) = (2.0_f64, 0.6_f64);
    let omega = (G / (len * beta.cos())).sqrt();
    let r = len * beta.sin();
    let tip = Vec3::new(r, -len * beta.cos(), 0.0);
    let v_tip = Vec3::new(0.0, 0.0, omega * r); // (v − v_Ĉ)·u = 0
    let snaps: Vec<f64> = (1..=12).map(|j| j as f64 * 0.25).collect();
    let model = pendulum_scenario(len, tip, v_tip, 3.0, snaps.clone());
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(run.summary.status, "ok", "{}", run.summary.reason);
    let m = model.rho * len;
    let expect_t = m * G / beta.cos();
    // 1e−8 relative: the steady state is neutrally stable, so integration errors (rtol
    // 1e−11) stay small perturbations of the circle over ~2.6 revolutions.
    for row in &run.timeseries {
        assert!(
            (row.tension_c_n - expect_t).abs() <= 1e-8 * expect_t,
            "t = {}: tension {} expected {expect_t}",
            row.t_s,
            row.tension_c_n
        );
    }
    // position on the circle: (r cos ωt, −L cos β, r sin ωt); 1e−8 m ≈ rtol × revolutions × r.
    for &ts in &snaps {
        let p = run
            .snapshots
            .iter()
            .find(|s| (s.t_s - ts).abs() < 1e-9 && s.point == 1)
            .unwrap();
        let ts = p.t_s; // a snapshot on the output grid takes the grid's time
        let expect = Vec3::new(
            r * (omega * ts).cos(),
            -len * beta.cos(),
            r * (omega * ts).sin(),
        );
        let got = Vec3::new(p.x_m, p.y_m, p.z_m);
        assert!(
            (got - expect).norm() <= 1e-8,
            "t = {ts}: tip at {got:?} expected {expect:?}"
        );
    }
}

#[test]
fn tip_sliding_on_a_fixed_track_exchanges_energy_only_with_the_thrust() {
    // Ĉ fixed, P̄ at rest (release rate 0), no air, a sagging 6-link cable whose tip slides on
    // the curved TP of the paper. TP does not move, so its normal forces F1 n_p1 + F2 n_p2 do
    // no work; the only power is the thrust's, T·v_tip = ρ v² n_t·v_tip (Eq. 3). So
    // E − ∫ T·v_tip dt is constant. Wrong curvature terms b1, b2 (Eqs. 24–25, the sheet's
    // corrected Z) make the normal forces work, and the tip leaves TP.
    let mut sc = Scenario::paper_example();
    let track = TrackCurve::new(&sc.platform_p.track);
    let c = Vec3::new(0.0, -2.0, 1.0);
    let jet = track.eval(8.0);
    let (nt, _, _) = track_frame(&jet.d1);
    let mut pts = vec![c];
    let mut vels = vec![Vec3::zeros()];
    let n = 6;
    for k in 1..=n {
        let f = k as f64 / n as f64;
        let p = if k == n {
            jet.pos
        } else {
            c + (jet.pos - c) * f
                + Vec3::new(
                    0.0,
                    -1.2 * (std::f64::consts::PI * f).sin(),
                    0.6 * (2.0 * f).sin(),
                )
        };
        let d = p - pts[k - 1];
        let v = if k == n {
            let u = d.normalize();
            nt * (vels[k - 1].dot(&u) / nt.dot(&u))
        } else {
            vels[k - 1] + Vec3::new(1.0 + k as f64 * 0.3, -0.5, 0.8).cross(&d)
        };
        pts.push(p);
        vels.push(v);
    }
    sc = {
        let mut s2 = conservative_scenario(&pts, &vels);
        s2.platform_p = sc.platform_p.clone();
        s2
    };
    sc.tip = TipCondition::Track;
    sc.platform_p.release_rate_mps.t_s = vec![0.0];
    sc.platform_p.release_rate_mps.value = vec![0.0];
    let model = Model::new(&sc).unwrap();
    let mut max_drift: f64 = 0.0;
    let mut w_end = 0.0;
    let ell: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mgl = model.rho * ell * G * ell;
    integrate(
        &model,
        SolverChoice::Stable,
        1e-11,
        1e-13,
        2.0,
        |t, y, st, ws| {
            kinematics(&model, &st.modes, t, y, ws);
            let tip = ws.pos[st.modes.n_links() - 1];
            max_drift = max_drift.max(model.track.project(&tip, tip.x).1);
            w_end = y[y.len() - 1];
        },
    );
    // the thrust really works (else the test would only repeat the free-tip case)
    assert!(w_end.abs() > 1e-4 * mgl, "thrust work only {w_end:e} J");
    // the tip is integrated, not projected: 1e−9 m is integration error at rtol 1e−11
    assert!(max_drift <= 1e-9, "tip left TP by {max_drift:e} m");
    for solver in [SolverChoice::Stable, SolverChoice::ThreePass] {
        let (drift, ke_swing, _) = energy_drift(&model, solver);
        assert!(ke_swing > 0.005, "{solver:?}: KE swing only {ke_swing}");
        assert!(
            drift <= ENERGY_TOL,
            "{solver:?}: |Δ(E − W)| = {drift:e} m g ℓ"
        );
    }
}

#[test]
fn moving_c_does_the_work_of_the_first_rod() {
    // Ĉ on the paper's orbit (30 m radius, accelerating α̇ = 0.5πt) drags the bent chain with
    // a free tip: E − ∫ (−T_0 u_0·v_Ĉ) dt is constant. A wrong a^Ĉ term in the recursion,
    // or a tension at Ĉ off its rod's, breaks this balance. The work is large here, so the
    // bound is ENERGY_TOL relative to max(m g ℓ, the largest |E|) (same integrator argument).
    let (pts, vels) = bent_chain();
    let base = Scenario::paper_example();
    let v_c = cablesweep::trajectory::PathCurve::new(&base.platform_c.path)
        .eval(0.0)
        .d1;
    let vels: Vec<Vec3> = vels.iter().map(|v| v + v_c).collect(); // + a translation
    let mut sc = conservative_scenario(&pts, &vels);
    sc.platform_c.path = base.platform_c.path.clone();
    let model = Model::new(&sc).unwrap();
    let ell: f64 = pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum();
    let mgl = model.rho * ell * G * ell;
    let (mut e_max, mut w_max, mut e0) = (0.0_f64, 0.0_f64, None);
    let mut worst = 0.0_f64;
    integrate(
        &model,
        SolverChoice::Stable,
        1e-11,
        1e-13,
        2.0,
        |t, y, st, ws| {
            let [ke, pe, eb] = energies(&model, st, t, y, ws);
            let w = y[y.len() - 1];
            let e = ke + pe + eb;
            let bal = e - w;
            let e0 = *e0.get_or_insert(bal);
            e_max = e_max.max(e.abs());
            w_max = w_max.max(w.abs());
            worst = worst.max((bal - e0).abs());
        },
    );
    assert!(w_max > 10.0 * mgl, "Ĉ did little work: {w_max:e} J");
    let scale = mgl.max(e_max);
    assert!(
        worst <= ENERGY_TOL * scale,
        "|Δ(E − W)| = {:e} of max(m g ℓ, |E|)",
        worst / scale
    );
}
