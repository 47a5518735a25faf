// elastic_line.wgsl: mirrors src/dynamics/elastic_line.rs (same names where WGSL allows): the
// elastic lumped-mass line from the container's emptying on (issue 17): segment_tension,
// axial, evaluate (elastic_line_evaluate, called by dynamics.wgsl's evaluate in the
// C_ELASTIC_LINE mode), slack_links (line_observe_slack), from_rigid, release_p
// (line_release_p), stable_step, explicit_step (simulate.wgsl's P_EXPLICIT_STAGE with
// line_kick_drift and hold_tip) and explicit_dense. Simulate kernel only.
//
// Storage: the nodes reuse the per-link y slots (node j, the end of segment j, at
// y[Y_HEAD + Y_PER_LINK j ..]: position, velocity), so DeploymentCoeffs.n_nodes is bounded by
// simulation.max_links within the buffers' capacity (line_capacity; FAIL_LINE_CAPACITY
// beyond it). Per node,
// `line_nodes` holds [(3j + 0) n + d] L₀, (3j + 1) mass, (3j + 2) drag length; per link,
// LR_FIRST_SEG its first segment; SR_LINE_STABLE_STEP the explicit scheme's step. The
// scratch slots per node during an evaluation: force xyz (0–2; the turbulence first), the
// segment's direction (3–5), tension (6) and length (7).

const WSL_DIR: u32 = 3u;
const WSL_TENSION: u32 = 6u;
const WSL_LEN: u32 = 7u;

fn line_rest(d: u32, j: u32) -> Real {
    return line_nodes[soa(3u * j, d)];
}

fn line_mass(d: u32, j: u32) -> Real {
    return line_nodes[soa(3u * j + 1u, d)];
}

fn line_drag_len(d: u32, j: u32) -> Real {
    return line_nodes[soa(3u * j + 2u, d)];
}

fn set_line_node(d: u32, j: u32, rest: Real, mass: Real, drag_len: Real) {
    line_nodes[soa(3u * j, d)] = rest;
    line_nodes[soa(3u * j + 1u, d)] = mass;
    line_nodes[soa(3u * j + 2u, d)] = drag_len;
}

fn line_active(d: u32) -> bool {
    return deployments[d].c_mode == C_ELASTIC_LINE;
}

// the segments of link k: line_first_seg(d, k) .. line_seg_end(d, k)
fn line_first_seg(d: u32, k: u32) -> u32 {
    return u32(link_records[soa(N_LR * k + LR_FIRST_SEG, d)]);
}

fn line_seg_end(d: u32, k: u32) -> u32 {
    if k + 1u < deployments[d].n_links {
        return line_first_seg(d, k + 1u);
    }
    return deployments[d].n_nodes;
}

// segments_for: the fewest segments of at most max_segment_m (to SEGMENT_LENGTH_SLACK); the
// ceiling by conversion (no f64 ceil)
fn segments_for(len: Real, max_segment_m: Real) -> u32 {
    let q = (len / max_segment_m) * (Real(1.0) - SEGMENT_LENGTH_SLACK);
    var n = u32(max(q, Real(0.0)));
    if Real(n) < q {
        n += 1u;
    }
    return max(n, 1u);
}

// segment_tension: EA·ε + c·ε̇, tension only (Kelvin–Voigt)
fn segment_tension(ea: Real, damping: Real, rest: Real, len: Real, rate: Real) -> Real {
    let strain = len / rest - Real(1.0);
    if strain <= Real(0.0) {
        return Real(0.0);
    }
    return max(ea * strain + damping * rate / rest, Real(0.0));
}

// axial's damping of a segment of rest length `rest`: the cable's own plus 2ζ·L₀·√(EA·ρ)
fn line_damping(d: u32, rest: Real) -> Real {
    let dep = deployments[d];
    let ea = dep.axial_stiffness_n;
    return params[d].axial_damping_ns + Real(2.0) * params[d].elastic_segment_damping * rest * sqrt(ea * dep.rho);
}

fn ws_slot(d: u32, j: u32, s: u32) -> Real {
    return ws[soa(WS_PER_LINK * j + s, d)];
}

fn set_ws_slot(d: u32, j: u32, s: u32, v: Real) {
    ws[soa(WS_PER_LINK * j + s, d)] = v;
}

fn ws_dir(d: u32, j: u32) -> Vec3 {
    return Vec3(ws_slot(d, j, WSL_DIR), ws_slot(d, j, WSL_DIR + 1u), ws_slot(d, j, WSL_DIR + 2u));
}

// the turbulence at the nodes (Stations::place on the rest lengths, Stations::sample): into
// the force slots; slot 3 holds each node's arc length until its span is known
fn line_sample_turbulence(d: u32, wf: u32, m: u32, t: Real) {
    let spacing = winds[wf].station_spacing_m;
    var a = wind_turbulence_at(wf, y_u(d, 0u), t);
    set_ws_force(d, 0u, a);
    var s = Real(0.0);
    var last_s = Real(0.0);
    var last = 0u;
    for (var k = 1u; k < m; k++) {
        s += line_rest(d, k);
        set_ws_slot(d, k, 3u, s);
        if s - last_s >= spacing || k == m - 1u {
            let b = wind_turbulence_at(wf, y_u(d, k), t);
            set_ws_force(d, k, b);
            let span = s - last_s;
            let db = b - a;
            for (var j = last + 1u; j < k; j++) {
                let w = (ws_slot(d, j, 3u) - last_s) / span;
                set_ws_force(d, j, a + db * w);
            }
            a = b;
            last = k;
            last_s = s;
        }
    }
}

// ė of segment j (its direction's rate), from the nodes and the direction in the scratch
fn line_seg_rate(d: u32, j: u32, c_vel: Vec3) -> Vec3 {
    var prev_v = c_vel;
    if j > 0u {
        prev_v = y_w(d, j - 1u);
    }
    let dv = y_w(d, j) - prev_v;
    let e = ws_dir(d, j);
    let rate = v3_dot(dv, e);
    return (dv - e * rate) / ws_slot(d, j, WSL_LEN);
}

// loads.rs add_bending on the segments (its operations in its order)
fn line_add_bending(d: u32, dep: DeploymentCoeffs, m: u32, c_vel: Vec3, first_joint: u32) {
    let ei = dep.bending_stiffness;
    let damping = dep.bending_damping;
    if ei == Real(0.0) && damping == Real(0.0) {
        return;
    }
    for (var j = first_joint; j + 1u < m; j++) {
        let ua = ws_dir(d, j);
        let ub = ws_dir(d, j + 1u);
        let len_a = ws_slot(d, j, WSL_LEN);
        let len_b = ws_slot(d, j + 1u, WSL_LEN);
        let ell = Real(0.5) * (len_a + len_b);
        let cos_ab = v3_dot(ua, ub);
        let rate = v3_dot(line_seg_rate(d, j, c_vel), ub) + v3_dot(ua, line_seg_rate(d, j + 1u, c_vel));
        let k = (ei - damping * rate) / ell;
        let ga = (ub - ua * cos_ab) * k;
        let gb = (ua - ub * cos_ab) * k;
        set_ws_force(d, j, ws_force(d, j) + ga / len_a);
        if j > 0u {
            set_ws_force(d, j - 1u, ws_force(d, j - 1u) - ga / len_a);
        }
        set_ws_force(d, j + 1u, ws_force(d, j + 1u) + gb / len_b);
        set_ws_force(d, j, ws_force(d, j) - gb / len_b);
    }
}

// elastic_line::evaluate: dy/dt of the line at (dep.t, y on y_bank) into dy_bank; the
// Evaluation to info_out[d]; each link's largest segment tension noted (sim_note_link_tension:
// the recorder's per-link values, link 0's included)
fn elastic_line_evaluate(d: u32) {
    let dep = deployments[d];
    let co = coeffs_of(dep);
    let m = dep.n_nodes;
    let t = dep.t;
    let c = path_eval(dep.c_path, t);
    let cut = dep.line_c_cut != 0u;
    var info: EvalInfo;
    info.status = STATUS_OK;
    info.solver = USED_NONE;
    // the wind field's turbulence at the nodes first (into the force slots)
    let wf = dep.wind_field;
    let turbulent = wf != 0u && winds[wf].n_modes > 0u;
    if turbulent {
        line_sample_turbulence(d, wf, m, t);
    }
    // segments: direction, length, tension
    let ea = dep.axial_stiffness_n;
    var prev_x = c.pos;
    var prev_v = c.d1;
    for (var j = 0u; j < m; j++) {
        let x = y_u(d, j);
        let v = y_w(d, j);
        let dx = x - prev_x;
        let len = v3_norm(dx);
        if !(len > Real(0.0)) {
            info.status = SING_SEGMENT_COLLAPSED;
            info_out[d] = info;
            return;
        }
        let e = dx / len;
        let rate = v3_dot(v - prev_v, e);
        var tension = Real(0.0);
        if !(j == 0u && cut) {
            let rest = line_rest(d, j);
            tension = segment_tension(ea, line_damping(d, rest), rest, len, rate);
        }
        set_ws_slot(d, j, WSL_DIR, e.x);
        set_ws_slot(d, j, WSL_DIR + 1u, e.y);
        set_ws_slot(d, j, WSL_DIR + 2u, e.z);
        set_ws_slot(d, j, WSL_TENSION, tension);
        set_ws_slot(d, j, WSL_LEN, len);
        prev_x = x;
        prev_v = v;
    }
    // forces on the nodes: the two segments' tensions, gravity, drag
    let gravity = a3(dep.gravity);
    for (var j = 0u; j < m; j++) {
        let x = y_u(d, j);
        let v = y_w(d, j);
        let e = ws_dir(d, j);
        var drag_j: Vec3;
        if wf == 0u {
            drag_j = drag(co, e, line_drag_len(d, j), v);
        } else {
            var turb = v3_zero();
            if turbulent {
                turb = ws_force(d, j);
            }
            let wind = wind_mean_at(wf, x) + wind_gusts_at(wf, x, t) + turb;
            drag_j = drag_in(co, wind, e, line_drag_len(d, j), v);
        }
        var f = -e * ws_slot(d, j, WSL_TENSION) + gravity * line_mass(d, j) + drag_j;
        if j + 1u < m {
            f += ws_dir(d, j + 1u) * ws_slot(d, j + 1u, WSL_TENSION);
        }
        set_ws_force(d, j, f);
    }
    line_add_bending(d, dep, m, c.d1, select(0u, 1u, cut));
    // the tip
    let tip = m - 1u;
    let x_tip = y_u(d, tip);
    let v_tip = y_w(d, tip);
    let m_tip = line_mass(d, tip);
    var tip_a = v3_zero();
    var held = false;
    var tip_force = v3_zero();
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        let proj = track_project_jet(dep.track, x_tip, dep.tip_hint);
        let s = proj.s;
        let jet = proj.jet;
        let fr = track_frame(jet.d1);
        let sdot = v3_dot(v_tip, jet.d1) / v3_norm_squared(jet.d1);
        let s_rel = dep.release_s0 + profile_integral(dep.release_rate, t);
        let rate = profile_rate(dep.release_rate, t).x;
        let v_release = track_eval(dep.track, s_rel).d1 * rate;
        let v = v3_dot(v_release - v_tip, fr.nt);
        set_ws_force(d, tip, ws_force(d, tip) + fr.nt * (dep.rho * v * v)); // Eq. 3
        let f = ws_force(d, tip);
        // along n_t from the forces, the normal parts are the curvature's (Eqs. 24–25)
        tip_a = fr.nt * (v3_dot(f, fr.nt) / m_tip) + fr.np1 * (sdot * sdot * v3_dot(jet.d2, fr.np1)) + fr.np2 * (sdot * sdot * v3_dot(jet.d2, fr.np2));
        info.release_speed = v;
        info.tip_drift = proj.dist;
        info.tip_param = s;
        tip_force = tip_a * m_tip - f;
        held = true;
    } else if dep.tip_kind == TIP_FIXED || dep.tip_kind == TIP_PATH {
        if dep.tip_kind == TIP_PATH {
            tip_a = path_eval(dep.tip_path, t).d2;
        }
        // the force that holds a prescribed tip on its path
        tip_force = tip_a * m_tip - ws_force(d, tip);
        held = true;
    }
    // derivatives
    for (var j = 0u; j < m; j++) {
        let i = Y_HEAD + Y_PER_LINK * j;
        var a = ws_force(d, j) / line_mass(d, j);
        if held && j == tip {
            a = tip_a;
        }
        set_dy3(d, i, y_w(d, j));
        set_dy3(d, i + 3u, a);
    }
    set_dy(d, 0u, Real(0.0));
    set_dy(d, 1u, Real(0.0));
    info.tension_c = ws_slot(d, 0u, WSL_TENSION);
    // fill_links: each link's largest segment tension
    let n = dep.n_links;
    for (var k = 0u; k < n; k++) {
        var tk = Real(0.0);
        let end = line_seg_end(d, k);
        for (var j = line_first_seg(d, k); j < end; j++) {
            tk = max(tk, ws_slot(d, j, WSL_TENSION));
        }
        sim_note_link_tension(d, k, tk);
    }
    info.tip_force = array<Real, 3>(tip_force.x, tip_force.y, tip_force.z);
    info_out[d] = info;
}

// ---- the per-link view for the recorder (fill_links' pos and len) on bank b ----

// link k's end node
fn line_link_end(d: u32, b: u32, k: u32) -> Vec3 {
    return yget3(b, Y_HEAD + Y_PER_LINK * (line_seg_end(d, k) - 1u), d);
}

// link k's stretched length: its segments' lengths (c: Ĉ's position)
fn line_link_length(d: u32, b: u32, k: u32, c: Vec3) -> Real {
    let first = line_first_seg(d, k);
    var prev = c;
    if first > 0u {
        prev = yget3(b, Y_HEAD + Y_PER_LINK * (first - 1u), d);
    }
    var len = Real(0.0);
    let end = line_seg_end(d, k);
    for (var j = first; j < end; j++) {
        let x = yget3(b, Y_HEAD + Y_PER_LINK * j, d);
        len += v3_norm(x - prev);
        prev = x;
    }
    return len;
}

// slack_links at (t, bank b) and Recorder::observe_slack: every link with a slack segment
// has been slack for the step h
fn line_observe_slack(d: u32, h: Real, t: Real, b: u32) {
    let dep = deployments[d];
    let c = path_eval(dep.c_path, t);
    let ea = dep.axial_stiffness_n;
    let cut = dep.line_c_cut != 0u;
    var prev_x = c.pos;
    var prev_v = c.d1;
    for (var k = 0u; k < dep.n_links; k++) {
        var slack = false;
        let end = line_seg_end(d, k);
        for (var j = line_first_seg(d, k); j < end; j++) {
            let i = Y_HEAD + Y_PER_LINK * j;
            let x = yget3(b, i, d);
            let v = yget3(b, i + 3u, d);
            let dx = x - prev_x;
            let len = v3_norm(dx);
            let rate = v3_dot(v - prev_v, dx / len);
            let rest = line_rest(d, j);
            if !(j == 0u && cut) && segment_tension(ea, line_damping(d, rest), rest, len, rate) == Real(0.0) {
                slack = true;
            }
            prev_x = x;
            prev_v = v;
        }
        if slack {
            let slot = soa(N_LR * k + LR_SLACK_S, d);
            link_records[slot] = link_records[slot] + h;
        }
    }
}

// ---- the explicit scheme ----

// stable_step: the largest step of kick–drift, Gershgorin's bounds on M⁻¹K and M⁻¹C
fn line_stable_step(d: u32) -> Real {
    let dep = deployments[d];
    let m = dep.n_nodes;
    let cut = dep.line_c_cut != 0u;
    let ea = dep.axial_stiffness_n;
    var w2 = Real(0.0);
    var dd = Real(0.0);
    for (var j = 0u; j < m; j++) {
        let mass = line_mass(d, j);
        let rest = line_rest(d, j);
        var ka = Real(0.0);
        var ca = Real(0.0);
        if !(j == 0u && cut) {
            ka = ea / rest;
            ca = line_damping(d, rest) / rest;
        }
        var kb = Real(0.0);
        var cb = Real(0.0);
        if j + 1u < m {
            let rest_b = line_rest(d, j + 1u);
            kb = ea / rest_b;
            cb = line_damping(d, rest_b) / rest_b;
        }
        let bend = Real(16.0) / (mass * (rest * rest * rest));
        w2 = max(w2, Real(2.0) * (ka + kb) / mass + dep.bending_stiffness * bend);
        dd = max(dd, Real(2.0) * (ca + cb) / mass + dep.bending_damping * bend);
    }
    if w2 <= Real(0.0) {
        return REAL_MAX;
    }
    return STABLE_STEP_SAFETY * (sqrt(dd * dd + Real(4.0) * w2) - dd) / w2;
}

// the number of equal sub-steps of explicit_step for a step h
fn line_sub_steps(h: Real, h_s: Real) -> u32 {
    let q = (h / h_s) * (Real(1.0) - Real(1e-12));
    var n = u32(max(q, Real(0.0)));
    if Real(n) < q {
        n += 1u;
    }
    return max(n, 1u);
}

// one kick–drift sub-step of size h on bank `out` with the derivative in bank fb
fn line_kick_drift(d: u32, h: Real, out: u32, fb: u32) {
    let m = deployments[d].n_nodes;
    for (var j = 0u; j < m; j++) {
        let k = Y_HEAD + Y_PER_LINK * j;
        for (var c = 0u; c < 3u; c++) {
            yset(out, k + 3u + c, d, yget(out, k + 3u + c, d) + h * fget(fb, k + 3u + c, d));
            yset(out, k + c, d, yget(out, k + c, d) + h * yget(out, k + 3u + c, d));
        }
    }
}

// hold_tip: the tip's condition at time t imposed on the last node of bank b
fn hold_tip(d: u32, t: Real, b: u32) {
    let dep = deployments[d];
    let i = Y_HEAD + Y_PER_LINK * (dep.n_nodes - 1u);
    var x = yget3(b, i, d);
    var v = yget3(b, i + 3u, d);
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        let jet = track_project_jet(dep.track, x, dep.tip_hint).jet;
        let nt = track_frame(jet.d1).nt;
        x = jet.pos;
        v = nt * v3_dot(v, nt);
    } else if dep.tip_kind == TIP_PATH || dep.tip_kind == TIP_FIXED {
        // the fixed point is packed as a fixed path; one call site of path_eval for both
        let jet = path_eval(dep.tip_path, t);
        x = jet.pos;
        v = select(v3_zero(), jet.d1, dep.tip_kind == TIP_PATH);
    } else {
        return;
    }
    yset3(b, i, d, x);
    yset3(b, i + 3u, d, v);
}

// explicit_step's error norm: the step's ratio to the stable step, (0.9h/h_s)⁵ capped below
// 1, on y[0] (error_norm of an err vector that is zero elsewhere)
fn line_error_norm(d: u32, h: Real, y1: u32) -> Real {
    let x = Real(0.9) * h / sget(d, SR_LINE_STABLE_STEP);
    let x2 = x * x;
    let x4 = x2 * x2;
    let en = min(x4 * x, Real(0.99));
    let scale = consts.atol + consts.rtol * max(abs(yget(YB_Y, 0u, d)), abs(yget(y1, 0u, d)));
    return en * scale / scale;
}

// explicit_dense: linear between (ta, YB_Y) and (tb, YB_Y1) into YB_TMP
fn explicit_dense(d: u32, ta: Real, tb: Real, t: Real) {
    let s = (t - ta) / (tb - ta);
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        let a = yget(YB_Y, i, d);
        yset(YB_TMP, i, d, a + s * (yget(YB_Y1, i, d) - a));
    }
}

// ---- the line's start and growth ----

// the nodes the line may have: simulation.max_links (a link's slots per node), within the
// buffers (so that a deployment's result does not depend on its batch's capacity)
fn line_capacity(d: u32) -> u32 {
    return min(params[d].max_links, dims.max_links);
}

fn line_fail_capacity(d: u32, t: Real, nodes: u32) {
    sim_fail(FAIL_LINE_CAPACITY, t, Real(line_capacity(d)), nodes);
}

// from_rigid at the emptying (events::start_elastic_line): the rigid chain in bank YB_YC (a
// copy of y), its link tensions from the paying-mode solve just made (link 0: tension_c, the
// others in LR_TENSION), into the line's nodes in YB_Y; then commit_growth and the mode.
fn line_from_rigid(d: u32, t: Real, tension_c: Real) {
    let dep = deployments[d];
    let n = dep.n_links;
    let ea = dep.axial_stiffness_n;
    let max_seg = params[d].elastic_segment_m;
    let y0_len = yget(YB_YC, 0u, d);
    let ldot = yget(YB_YC, 1u, d);
    let c = path_eval(dep.c_path, t);
    var xa = c.pos;
    var va = c.d1;
    var j = 0u;
    for (var k = 0u; k < n; k++) {
        // the rigid kinematics: the end of link k and its velocity
        let i = Y_HEAD + Y_PER_LINK * k;
        let u_k = yget3(YB_YC, i, d);
        let w_k = yget3(YB_YC, i + 3u, d);
        var len_k = link_length(d, k);
        if k == 0u {
            len_k = y0_len;
        }
        let xb = xa + u_k * len_k;
        let vb = va + w_k * len_k + select(v3_zero(), u_k * ldot, k == 0u);
        let chord = xb - xa;
        let len = v3_norm(chord);
        let u = chord / len;
        var mass = link_data[soa(3u * k + 1u, d)];
        var drag_len = link_data[soa(3u * k + 2u, d)];
        if k == 0u {
            mass = dep.rho * y0_len;
            drag_len = y0_len;
        }
        var tension = tension_c;
        if k > 0u {
            tension = link_records[soa(N_LR * k + LR_TENSION, d)];
        }
        let pieces = segments_for(len, max_seg);
        if j + pieces > line_capacity(d) {
            line_fail_capacity(d, t, j + pieces);
            return;
        }
        let stretch = Real(1.0) + max(tension, Real(0.0)) / ea;
        link_records[soa(N_LR * k + LR_FIRST_SEG, d)] = Real(j);
        // the link's rigid motion: v(s) = v_a + (v_b − v_a)·s/L, except link 0, whose
        // material leaves the container at L̇ (v(s) = v_Ĉ + L̇u + s·u̇)
        var w = (vb - va) / len;
        var base_v = va;
        if k == 0u {
            w = (vb - va - u * ldot) / len;
            base_v = va + u * ldot;
        }
        for (var p = 1u; p <= pieces; p++) {
            let s = len * Real(p) / Real(pieces);
            var x = xa + u * s;
            var v = base_v + w * s;
            if p == pieces {
                x = xb;
                v = vb;
            }
            let yi = Y_HEAD + Y_PER_LINK * j;
            yset3(YB_Y, yi, d, x);
            yset3(YB_Y, yi + 3u, d, v);
            set_line_node(d, j, len / Real(pieces) / stretch, mass / Real(pieces), drag_len / Real(pieces));
            j += 1u;
        }
        xa = xb;
        va = vb;
    }
    yset(YB_Y, 0u, d, y0_len);
    yset(YB_Y, 1u, d, Real(0.0));
    commit_growth(d);
    deployments[d].c_mode = C_ELASTIC_LINE;
    deployments[d].n_nodes = j;
    deployments[d].line_c_cut = 0u;
    sset(d, SR_LINE_STABLE_STEP, line_stable_step(d));
}

// elastic_line::release_p (§B on the line): a new link from the tip to P̄, its nodes on the
// chord, the new tip with the velocity of Eq. 40 projected on the track, its segments
// pre-stretched to the old tip segment's tension
fn line_release_p(d: u32) {
    let t = sget(d, SR_T);
    let dep = deployments[d];
    let m = dep.n_nodes;
    let n = dep.n_links;
    let ea = dep.axial_stiffness_n;
    let rest_tip = line_rest(d, m - 1u);
    let it = Y_HEAD + Y_PER_LINK * (m - 1u);
    let x_tip = yget3(YB_Y, it, d);
    let v_tip = yget3(YB_Y, it + 3u, d);
    var x_prev: Vec3;
    var v_prev: Vec3;
    if m >= 2u {
        x_prev = yget3(YB_Y, it - Y_PER_LINK, d);
        v_prev = yget3(YB_Y, it - Y_PER_LINK + 3u, d);
    } else {
        let c = path_eval(dep.c_path, t);
        x_prev = c.pos;
        v_prev = c.d1;
    }
    let dx = x_tip - x_prev;
    let tip_tension = segment_tension(ea, line_damping(d, rest_tip), rest_tip, v3_norm(dx), v3_dot(v_tip - v_prev, dx) / v3_norm(dx));
    let s = release_s(d, t);
    let jet = track_eval(dep.track, s);
    let chord = jet.pos - x_tip;
    let len = v3_norm(chord);
    let u = chord / len;
    let nt = track_frame(jet.d1).nt;
    let y_dot = v3_dot(nt, u);
    if abs(y_dot) < Real(1e-12) {
        sim_fail(FAIL_SINGULAR, t, Real(0.0), SING_PERPENDICULAR);
        return;
    }
    let v_new = nt * (v3_dot(v_tip, u) / y_dot);
    let pieces = segments_for(len, params[d].elastic_segment_m);
    if m + pieces > line_capacity(d) {
        line_fail_capacity(d, t, m + pieces);
        return;
    }
    let released = su_get(d, SU_RELEASED_P);
    let link_len = scheduled_length(d, released);
    let link_mass = dep.rho * link_len;
    let stretch = Real(1.0) + tip_tension / ea;
    for (var p = 1u; p <= pieces; p++) {
        let f = Real(p) / Real(pieces);
        var x = x_tip + chord * f;
        if p == pieces {
            x = jet.pos;
        }
        let v = v_tip + (v_new - v_tip) * f;
        let j = m + p - 1u;
        let yi = Y_HEAD + Y_PER_LINK * j;
        yset3(YB_Y, yi, d, x);
        yset3(YB_Y, yi + 3u, d, v);
        set_line_node(d, j, len / Real(pieces) / stretch, link_mass / Real(pieces), link_len / Real(pieces));
    }
    set_link(d, n, link_len, link_mass, link_len);
    new_link_record(d, n, ORIGIN_P, t);
    link_records[soa(N_LR * n + LR_FIRST_SEG, d)] = Real(m);
    deployments[d].n_links = n + 1u;
    deployments[d].n_nodes = m + pieces;
    sset(d, SR_LINE_STABLE_STEP, line_stable_step(d));
    su_set(d, SU_RELEASED_P, released + 1u);
    deployments[d].tip_hint = s;
}
