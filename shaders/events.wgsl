// events.wgsl: mirrors src/events.rs (event_function, is_active, release_p, split_c,
// commit_growth, holding_tension, decide_payout, container_empty with
// src/dynamics/impulse.rs::arrest or the single-spring elastic arrest, disconnect_c,
// disconnect_p) on bank YB_Y of a deployment. The simulate kernel starts the elastic line at
// the emptying instead (elastic_line.wgsl); tip_position, release_p and disconnect_c hand
// the line to it.


fn link_length(d: u32, k: u32) -> Real {
    return link_data[soa(3u * k, d)];
}

fn set_link(d: u32, k: u32, length: Real, mass: Real, drag_length: Real) {
    link_data[soa(3u * k, d)] = length;
    link_data[soa(3u * k + 1u, d)] = mass;
    link_data[soa(3u * k + 2u, d)] = drag_length;
}

// Model::release_param(t).0
fn release_s(d: u32, t: Real) -> Real {
    let dep = deployments[d];
    return dep.release_s0 + profile_integral(dep.release_rate, t);
}

// Model::scheduled_length
fn scheduled_length(d: u32, k: u32) -> Real {
    let n_schedule = params[d].n_schedule;
    var rest = k;
    for (var i = 0u; i < n_schedule; i++) {
        let count = u32(params[d].schedule[2u * i]);
        if rest < count {
            return params[d].schedule[2u * i + 1u];
        }
        rest -= count;
    }
    return params[d].schedule[2u * (n_schedule - 1u) + 1u];
}

// State::payout_c
fn payout_c(d: u32) -> Real {
    let committed = sget(d, SR_PAYOUT_COMMITTED);
    if deployments[d].c_mode == C_PAYING {
        return committed + max(yget(YB_Y, 0u, d) - link_length(d, 0u), Real(0.0));
    }
    return committed;
}

// tip_position: Ĉ(t) + Σ L_n u_n from bank b (the elastic line: its last node)
fn tip_position(d: u32, t: Real, b: u32) -> Vec3 {
    if deployments[d].c_mode == C_ELASTIC_LINE {
        // the elastic line: its last node
        return yget3(b, Y_HEAD + Y_PER_LINK * (deployments[d].n_nodes - 1u), d);
    }
    var p = path_eval(deployments[d].c_path, t).pos;
    let n = deployments[d].n_links;
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        var len = link_length(d, k);
        if k == 0u {
            len = yget(b, 0u, d);
        }
        p += yget3(b, i, d) * len;
    }
    return p;
}

fn is_active(d: u32, kind: u32) -> bool {
    let dep = deployments[d];
    if kind == EV_RELEASE_P {
        return dep.tip_kind == TIP_TRACK && dep.p_connected != 0u;
    }
    if kind == EV_PAYOUT_START {
        return dep.c_mode == C_HOLDING && payout_c(d) < params[d].container;
    }
    return dep.c_mode == C_PAYING;
}

// event_function on bank b; tension_c is the evaluation's tension at Ĉ there
fn event_function(d: u32, kind: u32, t: Real, b: u32, tension_c: Real) -> Real {
    if kind == EV_RELEASE_P {
        let release = track_eval(deployments[d].track, release_s(d, t)).pos;
        return v3_norm(release - tip_position(d, t, b)) - scheduled_length(d, su_get(d, SU_RELEASED_P));
    }
    if kind == EV_SPLIT_C {
        return yget(b, 0u, d) - (link_length(d, 0u) + params[d].split_length);
    }
    if kind == EV_CONTAINER_EMPTY {
        return sget(d, SR_PAYOUT_COMMITTED) + yget(b, 0u, d) - link_length(d, 0u) - params[d].container;
    }
    if kind == EV_PAYOUT_STOP {
        return -yget(b, 1u, d);
    }
    return tension_c - deployments[d].tension_limit;
}

struct PointVel {
    pos: Vec3,
    vel: Vec3,
}

// kinematics of bank b: the tip's position and velocity
fn tip_kinematics(d: u32, t: Real, b: u32) -> PointVel {
    let c = path_eval(deployments[d].c_path, t);
    var p = c.pos;
    var v = c.d1;
    let n = deployments[d].n_links;
    let rate = yget(b, 1u, d);
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        let u = yget3(b, i, d);
        let w = yget3(b, i + 3u, d);
        var len = link_length(d, k);
        if k == 0u {
            len = yget(b, 0u, d);
        }
        p += u * len;
        v += w * len + select(v3_zero(), u * rate, k == 0u);
    }
    return PointVel(p, v);
}

fn capacity_ok(d: u32) -> bool {
    if deployments[d].n_links + 1u > params[d].max_links || deployments[d].n_links + 1u > dims.max_links {
        sim_fail(FAIL_CAPACITY, sget(d, SR_T), Real(params[d].max_links), 0u);
        return false;
    }
    return true;
}

// §B: a new link from the tip to P̄ with the velocity of Eq. 40 projected on the track.
fn release_p(d: u32) {
    if !capacity_ok(d) {
        return;
    }
    if deployments[d].c_mode == C_ELASTIC_LINE {
        line_release_p(d);
        return;
    }
    let t = sget(d, SR_T);
    let kin = tip_kinematics(d, t, YB_Y);
    let s = release_s(d, t);
    let jet = track_eval(deployments[d].track, s);
    let released = su_get(d, SU_RELEASED_P);
    let len = scheduled_length(d, released);
    let u = v3_normalize(jet.pos - kin.pos);
    let nt = track_frame(jet.d1).nt;
    let y_dot = v3_dot(nt, u);
    if abs(y_dot) < Real(1e-12) {
        sim_fail(FAIL_SINGULAR, t, Real(0.0), SING_PERPENDICULAR);
        return;
    }
    let v_new = nt * (v3_dot(kin.vel, u) / y_dot);
    let w = (v_new - kin.vel) / len;
    let n = deployments[d].n_links;
    set_link(d, n, len, deployments[d].rho * len, len);
    new_link_record(d, n, ORIGIN_P, t);
    let i = Y_HEAD + Y_PER_LINK * n;
    yset3(YB_Y, i, d, u);
    yset3(YB_Y, i + 3u, d, w);
    deployments[d].n_links = n + 1u;
    su_set(d, SU_RELEASED_P, released + 1u);
    deployments[d].tip_hint = s;
}

// §C, Eqs. 53–59: the growing first link splits; the new first link (split length) is
// prepended (links shifted by one slot), both keep u and ω.
fn split_c(d: u32) {
    if !capacity_ok(d) {
        return;
    }
    let p = params[d];
    let rho = deployments[d].rho;
    let l = yget(YB_Y, 0u, d);
    let paid = l - link_length(d, 0u);
    let old_len = l - p.split_length;
    set_link(d, 0u, old_len, rho * old_len, old_len);
    let n = deployments[d].n_links;
    for (var j = 0u; j < n; j++) {
        let k = n - j; // move link k − 1 to k
        set_link(d, k, link_data[soa(3u * (k - 1u), d)], link_data[soa(3u * (k - 1u) + 1u, d)], link_data[soa(3u * (k - 1u) + 2u, d)]);
        for (var s = 0u; s < Y_PER_LINK; s++) {
            yset(YB_Y, Y_HEAD + Y_PER_LINK * k + s, d, yget(YB_Y, Y_HEAD + Y_PER_LINK * (k - 1u) + s, d));
        }
    }
    set_link(d, 0u, p.split_length, rho * p.split_length, p.split_length);
    shift_link_records(d, n);
    new_link_record(d, 0u, ORIGIN_C, sget(d, SR_T));
    yset(YB_Y, 0u, d, p.split_length);
    deployments[d].n_links = n + 1u;
    sset(d, SR_PAYOUT_COMMITTED, sget(d, SR_PAYOUT_COMMITTED) + paid);
    su_set(d, SU_RELEASED_C, su_get(d, SU_RELEASED_C) + 1u);
}

fn commit_growth(d: u32) {
    let l = yget(YB_Y, 0u, d);
    sset(d, SR_PAYOUT_COMMITTED, sget(d, SR_PAYOUT_COMMITTED) + l - link_length(d, 0u));
    set_link(d, 0u, l, deployments[d].rho * l, l);
}

// decide_payout, split at holding_tension's evaluation (simulate.wgsl makes it): whether
// the decision is open, the probe it evaluates, and the decision from the holding tension.
fn payout_undecided(d: u32) -> bool {
    let mode = deployments[d].c_mode;
    if mode == C_HOLDING {
        return true;
    }
    if mode == C_PAYING {
        return yget(YB_Y, 1u, d) <= Real(0.0);
    }
    return false;
}

// holding_tension's probe: C holding, L̇ = 0, the stable solver, in bank YB_YC; returns the
// (c_mode, solver) to restore after the evaluation
fn holding_probe(d: u32) -> vec2<u32> {
    copy_ybank(YB_Y, YB_YC, d);
    yset(YB_YC, 1u, d, Real(0.0));
    let saved = vec2<u32>(deployments[d].c_mode, deployments[d].solver);
    deployments[d].c_mode = C_HOLDING;
    deployments[d].solver = SOLVER_STABLE;
    return saved;
}

fn holding_restore(d: u32, saved: vec2<u32>) {
    deployments[d].c_mode = saved.x;
    deployments[d].solver = saved.y;
}

fn decide_payout(d: u32, ht: Real, crossing: bool) -> u32 {
    let mode = deployments[d].c_mode;
    var limit = deployments[d].tension_limit;
    if crossing {
        limit = limit * (Real(1.0) - CROSSING_MARGIN);
    }
    let pay = ht > limit && (mode == C_PAYING || payout_c(d) < params[d].container);
    if mode == C_HOLDING && pay {
        deployments[d].c_mode = C_PAYING;
        yset(YB_Y, 1u, d, Real(0.0));
        return PAYOUT_STARTED;
    }
    if mode == C_PAYING && !pay {
        commit_growth(d);
        yset(YB_Y, 1u, d, Real(0.0));
        deployments[d].c_mode = C_HOLDING;
        return PAYOUT_STOPPED;
    }
    return PAYOUT_NONE;
}

struct ArrestOut {
    impulse_c: Real,
    dissipated: Real,
}

// impulse.rs::arrest: the velocity-level stable solve (no loads, rod_0 = −L̇, base at rest),
// through dynamics.wgsl's solve_stable on a probe bank whose link_rod gives exactly those rows
// (u̇ = 0 but on link 0, where L|u̇_0|² = L̇); the velocity jumps come back as
// dy's u̇-slots, (Δv_k − Δv_{k−1})/L_k.
fn arrest(d: u32) -> ArrestOut {
    var out: ArrestOut;
    let t = sget(d, SR_T);
    let dep = deployments[d];
    let n = dep.n_links;
    let kin = tip_kinematics(d, t, YB_Y);
    let l0 = yget(YB_Y, 0u, d);
    let ldot = yget(YB_Y, 1u, d);
    // probe: u as in y, u̇ zero but |u̇_0|² = L̇/L
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        yset3(YB_YC, i, d, yget3(YB_Y, i, d));
        yset3(YB_YC, i + 3u, d, v3_zero());
        set_ws_force(d, k, v3_zero());
    }
    yset(YB_YC, 0u, d, l0);
    yset(YB_YC, 1u, d, Real(0.0));
    yset(YB_YC, Y_HEAD + 3u, d, real_sqrt(max(ldot, Real(0.0)) / l0));
    var tip: Tip;
    tip.kind = TIPC_FREE;
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        let fr = track_frame(track_project_jet(dep.track, kin.pos, dep.tip_hint).jet.d1);
        tip.kind = TIPC_TRACK;
        tip.nt = fr.nt;
        tip.np1 = fr.np1;
        tip.np2 = fr.np2;
        tip.b1 = -v3_dot(kin.vel, fr.np1);
        tip.b2 = -v3_dot(kin.vel, fr.np2);
    } else if dep.tip_kind == TIP_FIXED || dep.tip_kind == TIP_PATH {
        tip.kind = TIPC_PRESCRIBED;
        var v = v3_zero();
        if dep.tip_kind == TIP_PATH {
            v = path_eval(dep.tip_path, t).d1;
        }
        tip.accel = v - kin.vel;
    }
    y_bank = YB_YC * bank_slots();
    dy_bank = FB_FS * bank_slots();
    let sol = solve_stable(d, n, Base(BASE_TENSION_UNKNOWN, Real(0.0)), v3_zero(), tip);
    if sol.status != STATUS_OK {
        sim_fail(FAIL_SINGULAR, t, Real(0.0), sol.status);
        return out;
    }
    out.impulse_c = sol.tension0;
    var dv_prev = v3_zero();
    var dissipated = Real(0.0);
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        var len = link_length(d, k);
        if k == 0u {
            len = l0;
        }
        let jump = Vec3(fget(FB_FS, i + 3u, d), fget(FB_FS, i + 4u, d), fget(FB_FS, i + 5u, d));
        let dv = dv_prev + jump * len;
        var mass = link_data[soa(3u * k + 1u, d)];
        if k == 0u && dep.c_mode != C_DISCONNECTED {
            mass = dep.rho * l0;
        }
        dissipated += Real(0.5) * mass * v3_norm_squared(dv);
        let u = yget3(YB_Y, i, d);
        var w = yget3(YB_Y, i + 3u, d) + jump;
        if k == 0u {
            w += u * (ldot / l0);
        }
        w = w - u * v3_dot(w, u);
        yset3(YB_Y, i + 3u, d, w);
        dv_prev = dv;
    }
    yset(YB_Y, 1u, d, Real(0.0));
    out.dissipated = dissipated;
    return out;
}

// the rigid arrest (no EA)
fn container_empty(d: u32) -> ArrestOut {
    let a = arrest(d);
    if sim_failed() {
        return a;
    }
    commit_growth(d);
    deployments[d].c_mode = C_EXHAUSTED;
    return a;
}

// ---- the elastic arrest (events.rs elastic_arrest, effective_inertia) ----
//
// M_eff from two paying-mode solves (the stable path) at T̄ and T̄ + δ: L̈ is affine in the
// base tension, L̈(T) = L̈(T̄) − (T − T̄)/M_eff. The driver makes the two evaluations
// (simulate.wgsl P_ARREST_*) between elastic_probe and elastic_probe_restore; T̄ waits in
// SR_ELASTIC_PROBE_TBAR, L̈(T̄) in SR_ELASTIC_PROBE_LDDOT.

// δ: exactly affine, so δ only sets the rounding
fn elastic_probe_delta(t_bar: Real) -> Real {
    return max(t_bar, Real(1.0));
}

// the first probe (C pays out, as at the emptying): the stable solver; returns the
// (c_mode, solver) to restore
fn elastic_probe(d: u32) -> vec2<u32> {
    let saved = vec2<u32>(deployments[d].c_mode, deployments[d].solver);
    sset(d, SR_ELASTIC_PROBE_TBAR, deployments[d].tension_limit);
    deployments[d].c_mode = C_PAYING;
    deployments[d].solver = SOLVER_STABLE;
    return saved;
}

fn elastic_probe_restore(d: u32, saved: vec2<u32>) {
    deployments[d].c_mode = saved.x;
    deployments[d].solver = saved.y;
    deployments[d].tension_limit = sget(d, SR_ELASTIC_PROBE_TBAR);
}

// no impulse; link 0 becomes the elastic end element of rest length L_e = L (mass and drag
// length frozen by commit_growth) and stiffness k = EA·ρ/M_eff
fn elastic_arrest(d: u32, m_eff: Real, t: Real) {
    if !(is_finite(m_eff) && m_eff > Real(0.0)) {
        sim_fail(FAIL_ELASTIC_INERTIA, t, m_eff, 0u);
        return;
    }
    commit_growth(d);
    let dep = deployments[d];
    deployments[d].elastic_rest_length_m = yget(YB_Y, 0u, d);
    deployments[d].elastic_stiffness_n_per_m = dep.axial_stiffness_n * dep.rho / m_eff;
    deployments[d].c_mode = C_ELASTIC;
}

fn disconnect_c(d: u32) {
    if deployments[d].c_mode == C_ELASTIC_LINE {
        // the elastic line: its first segment (Ĉ to node 0) carries nothing from now on
        deployments[d].line_c_cut = 1u;
        return;
    }
    if deployments[d].c_mode == C_PAYING {
        commit_growth(d);
    }
    let l = yget(YB_Y, 0u, d);
    link_data[soa(1u, d)] = deployments[d].rho * l;
    link_data[soa(2u, d)] = l;
    deployments[d].c_mode = C_DISCONNECTED;
}

fn disconnect_p(d: u32) {
    deployments[d].p_connected = 0u;
}
