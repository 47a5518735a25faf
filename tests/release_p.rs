//! Release of a link at P (§B): impulse-free, the new tip on TP with a velocity tangent to TP
//! (Eqs. 40–43; a sign error in Eq. 43 breaks the n_p2 constraint), no other velocity changed;
//! and in whole runs of the paper example, the chord criterion |P̄ − P_N2| = L_next at each
//! release and the link-length schedule (50 × 1 m, then 4 m).

use cablesweep::dynamics::rhs::kinematics;
use cablesweep::dynamics::Workspace;
use cablesweep::events::release_p;
use cablesweep::output::Status;
use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
use cablesweep::state::{Origin, State};
use cablesweep::trajectory::{track_frame, TrackCurve, Vec3};
use cablesweep::{simulate, Model, RunOptions, Scenario};

/// The paper example with Ĉ fixed at `c` and an initial polyline of `n` sagging, twisted links
/// from Ĉ to the TP point at parameter s_tip, moving: v_k = v_{k−1} + ω_k × (L_k u_k) (rods
/// keep their lengths) and the tip's velocity along n_t with (v_N − v_{N−1})·u_N = 0.
fn chain_on_track(c: Vec3, s_tip: f64, n: usize, seed: f64) -> Scenario {
    let mut sc = Scenario::paper_example();
    let track = TrackCurve::new(&sc.platform_p.track);
    let jet = track.eval(s_tip);
    let tip = jet.pos;
    let (nt, _, _) = track_frame(&jet.d1);
    let mut pts = vec![c];
    let mut vels = vec![Vec3::zeros()];
    for k in 1..=n {
        let f = k as f64 / n as f64;
        let p = if k == n {
            tip
        } else {
            c + (tip - c) * f
                + Vec3::new(
                    0.2 * (seed * k as f64).cos(),
                    -0.8 * (std::f64::consts::PI * f).sin(),
                    0.5 * (2.0 * std::f64::consts::PI * f + seed).sin(),
                )
        };
        let d = p - pts[k - 1];
        let v = if k == n {
            let u = d.normalize();
            nt * (vels[k - 1].dot(&u) / nt.dot(&u))
        } else {
            let kf = k as f64 + seed;
            let omega = Vec3::new(
                3.0 * kf.sin(),
                2.0 * (1.7 * kf).cos(),
                4.0 * (0.3 * kf).sin(),
            );
            vels[k - 1] + omega.cross(&d)
        };
        pts.push(p);
        vels.push(v);
    }
    sc.platform_c.path = PointPath::Fixed { point_m: c.into() };
    sc.initial_cable = InitialCable::Polyline {
        points_m: pts.iter().map(|p| (*p).into()).collect(),
        velocities_mps: Some(vels.iter().map(|v| (*v).into()).collect()),
    };
    sc.tip = TipCondition::Track;
    sc
}

#[test]
fn release_keeps_velocities_and_puts_the_new_tip_on_tp() {
    for (i, &(s_tip, n, seed)) in [(10.0, 6, 0.3), (25.0, 4, 1.1), (6.0, 9, 2.7)]
        .iter()
        .enumerate()
    {
        let sc = chain_on_track(Vec3::new(0.0, -2.0, 1.0), s_tip, n, seed);
        let model = Model::new(&sc).unwrap();
        let mut state = State::initial(&model);
        let mut ws = Workspace::default();
        kinematics(&model, &state.modes, 0.0, &state.y.clone(), &mut ws);
        let (pos0, vel0) = (ws.pos.clone(), ws.vel.clone());
        let tip = pos0[n - 1];
        let l_next = model.scheduled_length(state.modes.released_p);
        // the instant t* of the chord criterion |P̄(t*) − tip| = L_next (bisection; Ĉ fixed,
        // so the cable's positions do not depend on t)
        let chord = |t: f64| (model.track.eval(model.release_param(t).0).pos - tip).norm();
        let (mut lo, mut hi) = (0.0, 1.0);
        assert!(chord(lo) < l_next && chord(hi) > l_next);
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if chord(mid) < l_next {
                lo = mid
            } else {
                hi = mid
            }
        }
        state.t = hi;
        release_p(&model, &mut state, &mut ws).unwrap();
        assert_eq!(state.modes.n_links(), n + 1);
        let new = state.modes.links.last().unwrap();
        assert_eq!(new.origin, Origin::P);
        assert_eq!(new.length, l_next, "length from the schedule");
        assert_eq!(state.modes.released_p, 1);
        kinematics(&model, &state.modes, state.t, &state.y.clone(), &mut ws);
        let vscale = vel0.iter().map(|v| v.norm()).fold(0.0, f64::max);
        // no other point moves or changes velocity: the release is impulse-free. 1e−12
        // relative: the old links' y entries are untouched, so only round-off could differ.
        for k in 0..n {
            assert!((ws.pos[k] - pos0[k]).norm() <= 1e-12 * (1.0 + pos0[k].norm()));
            assert!(
                (ws.vel[k] - vel0[k]).norm() <= 1e-12 * vscale,
                "case {i}: point {k} velocity changed by {:e}",
                (ws.vel[k] - vel0[k]).norm()
            );
        }
        // the new tip is P̄(t*) (to the bisection's resolution × speed, ~1e−14 m) ...
        let s_rel = model.release_param(state.t).0;
        let jet = model.track.eval(s_rel);
        assert!((ws.pos[n] - jet.pos).norm() <= 1e-10, "new tip off P̄");
        // ... moving along TP: v·n_p1 = v·n_p2 = 0 to 1e−12 |v| (Eq. 1; a flipped sign in
        // Eq. 43 leaves v·n_p2 = 2 v_3 cφ-sized errors, of order |v|)
        let (_, np1, np2) = track_frame(&jet.d1);
        let v = ws.vel[n];
        assert!(v.norm() > 1.0, "case {i}: new tip nearly at rest");
        assert!(
            v.dot(&np1).abs() <= 1e-12 * v.norm(),
            "case {i}: v·n_p1 = {:e}",
            v.dot(&np1)
        );
        assert!(
            v.dot(&np2).abs() <= 1e-12 * v.norm(),
            "case {i}: v·n_p2 = {:e}",
            v.dot(&np2)
        );
        // and the new rod keeps its length: (v_new − v_old_tip)·u_new = 0
        let u_new = (ws.pos[n] - ws.pos[n - 1]) / l_next;
        assert!((v - ws.vel[n - 1]).dot(&u_new).abs() <= 1e-12 * vscale);
    }
}

fn paper_run(t_end: f64, snapshots: Vec<f64>) -> (Model, cablesweep::Run) {
    let mut sc = Scenario::paper_example();
    sc.simulation.t_end_s = t_end;
    sc.simulation.snapshot_times_s = snapshots;
    let model = Model::new(&sc).unwrap();
    let run = simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    );
    assert_eq!(run.summary.status, Status::Ok, "{}", run.summary.reason);
    (model, run)
}

#[test]
fn paper_releases_follow_the_chord_criterion_and_the_schedule() {
    // 1.6 s covers the switch from 1 m to 4 m links (the 51st release, near 0.9 s).
    let t_end = 1.6;
    let (_, first) = paper_run(t_end, vec![]);
    let times: Vec<f64> = first
        .events
        .iter()
        .filter(|e| e.kind == "release_p")
        .map(|e| e.t_s)
        .collect();
    assert!(times.len() > 55, "only {} releases", times.len());
    assert_eq!(times.len() as u32, first.summary.links_p);
    // The same run again with a snapshot at every release time: the driver records a sample
    // at an event time from the state just before the event (the step's end), and sampling
    // does not change the steps, so the snapshot shows the old tip at the release instant.
    let (model, run) = paper_run(t_end, times.clone());
    assert_eq!(run.summary.links_p, first.summary.links_p);
    let tol = model.sim.event_time_tol_s;
    for (k, &te) in times.iter().enumerate() {
        let pts: Vec<_> = run.snapshots.iter().filter(|r| r.t_s == te).collect();
        if pts.is_empty() {
            continue; // merged with an output-grid time within 1e−12 s: not exactly t_e
        }
        let tip = pts.iter().max_by_key(|r| r.point).unwrap();
        let tip = Vec3::new(tip.x_m, tip.y_m, tip.z_m);
        let release = model.track.eval(model.release_param(te).0).pos;
        let l_next = if k < 50 { 1.0 } else { 4.0 };
        let g = (release - tip).norm() - l_next;
        // The event is located to a bracket of width ≤ tol and the right end (where g ≥ 0)
        // is taken, so 0 ≤ g ≤ |ġ| tol with |ġ| ≤ |v_P̄| + |v_tip| < 500 m/s here.
        assert!(
            (-1e-12..=500.0 * tol).contains(&g),
            "release {k} at t = {te}: |P̄ − tip| − L_next = {g:e} m"
        );
    }
    // per-link records: the k-th link from P has the k-th scheduled length, released at the
    // k-th release time
    let mut from_p: Vec<_> = run.links.iter().filter(|l| l.origin == Origin::P).collect();
    from_p.sort_by_key(|l| l.link_id);
    assert_eq!(from_p.len(), times.len());
    for (k, l) in from_p.iter().enumerate() {
        assert_eq!(l.length_m, if k < 50 { 1.0 } else { 4.0 }, "link {k}");
        assert_eq!(l.released_s, times[k]);
    }
    let n = times.len() as f64;
    assert!((run.summary.payout_p_m - (50.0 + 4.0 * (n - 50.0))).abs() <= 1e-9);
    // right after every release the new tip is on TP: the timeseries' after-rows
    for r in run
        .timeseries
        .iter()
        .filter(|r| r.event.starts_with("after:") && r.event.contains("release_p"))
    {
        // P̄ is on TP exactly; the new tip is P̄ up to |ġ| tol ≈ 5e−7 m along the chord
        assert!(
            r.tip_drift_m <= 1e-6,
            "t = {}: tip {} m off TP",
            r.t_s,
            r.tip_drift_m
        );
    }
}
