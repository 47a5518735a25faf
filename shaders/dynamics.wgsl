// dynamics.wgsl: mirrors src/dynamics/ (same names where WGSL allows): loads.rs (drag,
// add_bending), chain.rs (Tip::resolve, Tip::free_projection, turning_angle), pass.rs
// (choose_residual, pass → chain_pass), three_pass.rs (solve_three_pass), stable.rs (solve_stable,
// accelerations_from_tensions), rhs.rs (kinematics, evaluate, solve).
//
// One invocation is one deployment. Per-deployment data is structure-of-arrays: slot s of
// deployment d is at [s * n_deployments + d], so neighbouring invocations touch neighbouring
// words. The workspace (forces, tridiagonal rows) lives in a scratch buffer of the same layout;
// positions and velocities are streamed (only the tip's are kept), and the final solve writes
// dy directly. Requires trajectory.wgsl (group 0) before it.

const Y_HEAD: u32 = 2u;
const Y_PER_LINK: u32 = 6u;
// scratch slots per link: force xyz, then the tridiagonal row (sub, diag, sup, rhs)
const WS_PER_LINK: u32 = 7u;

// DeploymentCoeffs.tip_kind (model::TipMode)
const TIP_TRACK: u32 = 0u;
const TIP_FIXED: u32 = 1u;
const TIP_PATH: u32 = 2u;
const TIP_FREE: u32 = 3u;
// DeploymentCoeffs.solver (SolverChoice)
const SOLVER_THREE_PASS: u32 = 0u;
const SOLVER_STABLE: u32 = 1u;
const SOLVER_AUTO: u32 = 2u;
// DeploymentCoeffs.c_mode (state::CMode)
const C_HOLDING: u32 = 0u;
const C_PAYING: u32 = 1u;
const C_EXHAUSTED: u32 = 2u;
const C_DISCONNECTED: u32 = 3u;
// the container emptied with EA given: link 0 is the elastic end element (state.rs Elastic)
const C_ELASTIC: u32 = 4u;
// EvalInfo.status (chain::Singular reasons)
const STATUS_OK: u32 = 0u;
const STATUS_KINK: u32 = 1u;
const STATUS_SLOPE: u32 = 2u;
const STATUS_NONFINITE: u32 = 3u;
const STATUS_PIVOT: u32 = 4u;
// EvalInfo.solver (SolverUsed)
const USED_NONE: u32 = 0u;
const USED_THREE_PASS: u32 = 1u;
const USED_STABLE: u32 = 2u;

// rhs::AUTO_MAX_RESIDUAL
const AUTO_MAX_RESIDUAL: Real = 1e-9;
const REAL_MAX: Real = 3.4028234663852886e38; // f64: const REAL_MAX: Real = 1.7976931348623157e308;

// Model parameters and the discrete state of one deployment (layout.rs DeploymentCoeffs).
struct DeploymentCoeffs {
    c_path: u32,
    track: u32,
    release_rate: u32,
    tip_kind: u32,
    tip_path: u32,
    solver: u32,
    n_links: u32,
    c_mode: u32,
    p_connected: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    t: Real,
    tip_hint: Real,
    rho: Real,
    diameter: Real,
    drag_normal: Real,
    drag_tangential: Real,
    bending_stiffness: Real,
    bending_damping: Real,
    gravity: array<Real, 3>,
    air_density: Real,
    wind: array<Real, 3>,
    release_s0: Real,
    tension_limit: Real,
    three_pass_max_turning: Real,
    // EA (N); 0: absent, the rigid arrest (EA given is > 0)
    axial_stiffness_n: Real,
    // the elastic end element, set at the emptying (state.rs)
    elastic_rest_length_m: Real,
    elastic_stiffness_n_per_m: Real,
    pad_r: Real,
}

// rhs::Evaluation, plus the status of the solve
struct EvalInfo {
    status: u32,
    solver: u32,
    pad0: u32,
    pad1: u32,
    tension_c: Real,
    lddot: Real,
    turning: Real,
    residual: Real,
    release_speed: Real,
    tip_drift: Real,
    tip_param: Real,
    tip_force: array<Real, 3>,
}

struct Dims {
    n_deployments: u32,
    max_links: u32,
    pad0: u32,
    pad1: u32,
}

@group(1) @binding(0) var<uniform> dims: Dims;
@group(1) @binding(1) var<storage, read> deployments: array<DeploymentCoeffs>;
// per link k: [(3k + 0) * n + d] length, (3k + 1) mass, (3k + 2) drag_length
@group(1) @binding(2) var<storage, read> link_data: array<Real>;
@group(1) @binding(3) var<storage, read> y_in: array<Real>;
@group(1) @binding(4) var<storage, read_write> dy_out: array<Real>;
@group(1) @binding(5) var<storage, read_write> ws: array<Real>;
@group(1) @binding(6) var<storage, read_write> info_out: array<EvalInfo>;

fn soa(slot: u32, d: u32) -> u32 {
    return slot * dims.n_deployments + d;
}

fn y_at(d: u32, slot: u32) -> Real {
    return y_in[soa(slot, d)];
}

fn y_u(d: u32, k: u32) -> Vec3 {
    let i = Y_HEAD + Y_PER_LINK * k;
    return Vec3(y_at(d, i), y_at(d, i + 1u), y_at(d, i + 2u));
}

fn y_w(d: u32, k: u32) -> Vec3 {
    let i = Y_HEAD + Y_PER_LINK * k + 3u;
    return Vec3(y_at(d, i), y_at(d, i + 1u), y_at(d, i + 2u));
}

fn set_dy(d: u32, slot: u32, v: Real) {
    dy_out[soa(slot, d)] = v;
}

fn set_dy3(d: u32, slot: u32, v: Vec3) {
    set_dy(d, slot, v.x);
    set_dy(d, slot + 1u, v.y);
    set_dy(d, slot + 2u, v.z);
}

// link 0's mass and drag length are frozen: disconnected, or the elastic end element (it
// stretches, it gains no cable)
fn link0_frozen(d: u32) -> bool {
    let mode = deployments[d].c_mode;
    return mode == C_DISCONNECTED || mode == C_ELASTIC;
}

// State::elastic_tension: k·max(0, L − L_e), a slack fibre carries nothing
fn elastic_tension(d: u32, l: Real) -> Real {
    let dep = deployments[d];
    return dep.elastic_stiffness_n_per_m * max(l - dep.elastic_rest_length_m, Real(0.0));
}

// kinematics(): length and mass of link k (link 0: the live length y[0])
fn link_len(d: u32, k: u32) -> Real {
    if k == 0u {
        return y_at(d, 0u);
    }
    return link_data[soa(3u * k, d)];
}

fn link_mass(d: u32, k: u32) -> Real {
    if k == 0u && !link0_frozen(d) {
        return deployments[d].rho * y_at(d, 0u);
    }
    return link_data[soa(3u * k + 1u, d)];
}

fn link_drag_len(d: u32, k: u32) -> Real {
    if k == 0u && !link0_frozen(d) {
        return y_at(d, 0u);
    }
    return link_data[soa(3u * k + 2u, d)];
}

// the known part of (a_n − a_{n−1})·u_n: −L|u̇|²
fn link_rod(d: u32, k: u32) -> Real {
    return -link_len(d, k) * v3_norm_squared(y_w(d, k));
}

fn ws_force(d: u32, k: u32) -> Vec3 {
    let i = WS_PER_LINK * k;
    return Vec3(ws[soa(i, d)], ws[soa(i + 1u, d)], ws[soa(i + 2u, d)]);
}

fn set_ws_force(d: u32, k: u32, f: Vec3) {
    let i = WS_PER_LINK * k;
    ws[soa(i, d)] = f.x;
    ws[soa(i + 1u, d)] = f.y;
    ws[soa(i + 2u, d)] = f.z;
}

// tridiagonal row k, entry e (0 sub, 1 diag, 2 sup, 3 rhs)
fn tri(d: u32, k: u32, e: u32) -> Real {
    return ws[soa(WS_PER_LINK * k + 3u + e, d)];
}

fn set_tri(d: u32, k: u32, e: u32, v: Real) {
    ws[soa(WS_PER_LINK * k + 3u + e, d)] = v;
}

// ---- loads.rs ----

// drag(): D = ½ ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t), w = V_wind − v
fn drag(d: u32, u: Vec3, len: Real, v: Vec3) -> Vec3 {
    let dep = deployments[d];
    let w = a3(dep.wind) - v;
    // |w_t| = |w·u| since |u| = 1 (loads.rs: the same arithmetic, also when the integrated u
    // has drifted off unit length)
    let along = v3_dot(w, u);
    let w_t = u * along;
    let w_n = w - w_t;
    let q = Real(0.5) * dep.air_density * dep.diameter * len;
    return (w_n * (dep.drag_normal * v3_norm(w_n)) + w_t * (REAL_PI * dep.drag_tangential * abs(along))) * q;
}

// add_bending() on the forces in the scratch buffer
fn add_bending(d: u32, n: u32) {
    let ei = deployments[d].bending_stiffness;
    let damping = deployments[d].bending_damping;
    if ei == Real(0.0) && damping == Real(0.0) {
        return;
    }
    // no couple at the joint of the fictitious rod Ĉ→P_0 after disconnection (loads.rs)
    let first_joint = select(0u, 1u, deployments[d].c_mode == C_DISCONNECTED);
    for (var j = first_joint; j + 1u < n; j++) {
        let ua = y_u(d, j);
        let ub = y_u(d, j + 1u);
        let len_a = link_len(d, j);
        let len_b = link_len(d, j + 1u);
        let ell = Real(0.5) * (len_a + len_b);
        let cos_ab = v3_dot(ua, ub);
        let rate = v3_dot(y_w(d, j), ub) + v3_dot(ua, y_w(d, j + 1u));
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

// ---- chain.rs ----

const BASE_TENSION_UNKNOWN: u32 = 0u;
const BASE_GROWING: u32 = 1u;

struct Base {
    kind: u32,
    tension: Real,
}

const TIPC_TRACK: u32 = 0u;
const TIPC_PRESCRIBED: u32 = 1u;
const TIPC_FREE: u32 = 2u;

// chain::Tip
struct Tip {
    kind: u32,
    nt: Vec3,
    np1: Vec3,
    np2: Vec3,
    b1: Real,
    b2: Real,
    accel: Vec3,
}

struct Resolved {
    a: Vec3,
    force: Vec3,
}

// Tip::resolve
fn tip_resolve(tip: Tip, g: Vec3, m: Real) -> Resolved {
    if tip.kind == TIPC_TRACK {
        let a = tip.nt * (v3_dot(g, tip.nt) / m) + tip.np1 * tip.b1 + tip.np2 * tip.b2;
        return Resolved(a, a * m - g);
    }
    if tip.kind == TIPC_PRESCRIBED {
        return Resolved(tip.accel, tip.accel * m - g);
    }
    return Resolved(g / m, v3_zero());
}

// Tip::free_projection: (uᵀPu, (Pf)·u, b·u)
fn tip_free_projection(tip: Tip, u: Vec3, f: Vec3) -> Vec3 {
    if tip.kind == TIPC_TRACK {
        let ut = v3_dot(u, tip.nt);
        return Vec3(ut * ut, v3_dot(f, tip.nt) * ut, tip.b1 * v3_dot(u, tip.np1) + tip.b2 * v3_dot(u, tip.np2));
    }
    if tip.kind == TIPC_PRESCRIBED {
        return Vec3(Real(0.0), Real(0.0), v3_dot(tip.accel, u));
    }
    return Vec3(Real(1.0), v3_dot(f, u), Real(0.0));
}

// turning_angle: Σ |u_{n+1} − u_n|
fn turning_angle(d: u32, n: u32) -> Real {
    var acc = Real(0.0);
    for (var k = 0u; k + 1u < n; k++) {
        acc += v3_norm(y_u(d, k + 1u) - y_u(d, k));
    }
    return acc;
}

// What one solve produced besides dy (chain::ChainSolution's scalars).
struct Solution {
    status: u32,
    solver: u32,
    tension0: Real,
    lddot: Real,
    residual: Real,
    tip_force: Vec3,
}

// Writes dy for link k from its acceleration a and the previous point's a_prev (evaluate()).
fn write_link_dy(d: u32, k: u32, a: Vec3, a_prev: Vec3, growing: bool, ldot: Real, lddot: Real) {
    let i = Y_HEAD + Y_PER_LINK * k;
    let u = y_u(d, k);
    let w = y_w(d, k);
    var rel = a - a_prev;
    if k == 0u && growing {
        rel -= u * lddot + w * (Real(2.0) * ldot);
    }
    let udd = rel / link_len(d, k);
    set_dy3(d, i, w);
    set_dy3(d, i + 3u, udd);
}

// ---- pass.rs ----

const RES_TRACK_TANGENT: u32 = 0u;
const RES_TRACK_NORMAL1: u32 = 1u;
const RES_TRACK_NORMAL2: u32 = 2u;
const RES_ROD: u32 = 3u;

fn choose_residual(tip: Tip, u_tip: Vec3) -> u32 {
    if tip.kind != TIPC_TRACK {
        return RES_ROD;
    }
    let t = abs(v3_dot(u_tip, tip.nt));
    let p1 = abs(v3_dot(u_tip, tip.np1));
    let p2 = abs(v3_dot(u_tip, tip.np2));
    if t >= p1 && t >= p2 {
        return RES_TRACK_TANGENT;
    }
    if p1 >= p2 {
        return RES_TRACK_NORMAL1;
    }
    return RES_TRACK_NORMAL2;
}

struct PassOut {
    d: Real,
    status: u32,
    tension0: Real,
    lddot: Real,
    tip_force: Vec3,
}

// pass() (a WGSL keyword, hence chain_pass): one forward sweep for τ; returns D(τ). With `write`, the accelerations go to dy.
fn chain_pass(d: u32, n: u32, base: Base, base_accel: Vec3, tip: Tip, residual: u32, tau: Real, write: bool) -> PassOut {
    var out: PassOut;
    out.status = STATUS_OK;
    var t_prev = tau;
    var lddot = Real(0.0);
    if base.kind == BASE_GROWING {
        t_prev = base.tension;
        lddot = tau;
    }
    let growing = base.kind == BASE_GROWING;
    let ldot = select(Real(0.0), y_at(d, 1u), growing);
    out.tension0 = t_prev;
    out.lddot = lddot;
    var a_prev = base_accel;
    for (var k = 0u; k + 1u < n; k++) {
        let u = y_u(d, k);
        let u_next = y_u(d, k + 1u);
        let m = link_mass(d, k);
        let f = ws_force(d, k);
        let rod = link_rod(d, k) + select(Real(0.0), lddot, k == 0u);
        let kink = v3_dot(u, u_next);
        if kink == Real(0.0) {
            out.status = STATUS_KINK;
            return out;
        }
        let t_next = (t_prev - v3_dot(f, u) + m * (v3_dot(a_prev, u) + rod)) / kink;
        let a = (u_next * t_next - u * t_prev + f) / m;
        if write {
            write_link_dy(d, k, a, a_prev, growing, ldot, lddot);
        }
        a_prev = a;
        t_prev = t_next;
    }
    // the tip
    let k = n - 1u;
    let u = y_u(d, k);
    let m = link_mass(d, k);
    let f = ws_force(d, k);
    let rod = link_rod(d, k) + select(Real(0.0), lddot, n == 1u);
    let g = f - u * t_prev;
    var a: Vec3;
    var dd: Real;
    if residual == RES_TRACK_TANGENT && tip.kind == TIPC_TRACK {
        let yy = v3_dot(u, tip.nt);
        let a_t = (v3_dot(a_prev, u) + rod - tip.b1 * v3_dot(u, tip.np1) - tip.b2 * v3_dot(u, tip.np2)) / yy;
        a = tip.nt * a_t + tip.np1 * tip.b1 + tip.np2 * tip.b2;
        dd = m * a_t - v3_dot(g, tip.nt);
    } else if (residual == RES_TRACK_NORMAL1 || residual == RES_TRACK_NORMAL2) && tip.kind == TIPC_TRACK {
        var e_open = tip.np2;
        var b_open = tip.b2;
        var e_imp = tip.np1;
        var b_imp = tip.b1;
        if residual == RES_TRACK_NORMAL1 {
            e_open = tip.np1;
            b_open = tip.b1;
            e_imp = tip.np2;
            b_imp = tip.b2;
        }
        let f_imp = m * b_imp - v3_dot(g, e_imp);
        let r = m * (v3_dot(a_prev, u) + rod) - v3_dot(g, u);
        let f_open = (r - f_imp * v3_dot(u, e_imp)) / v3_dot(u, e_open);
        a = (g + e_open * f_open + e_imp * f_imp) / m;
        dd = v3_dot(a, e_open) - b_open;
    } else {
        a = tip_resolve(tip, g, m).a;
        dd = v3_dot(a - a_prev, u) - rod;
    }
    if write {
        write_link_dy(d, k, a, a_prev, growing, ldot, lddot);
    }
    if n == 1u {
        out.tension0 = t_prev;
    }
    out.tip_force = a * m - g;
    out.d = dd;
    return out;
}

fn is_finite(x: Real) -> bool {
    return x == x && abs(x) <= REAL_MAX;
}

// ---- three_pass.rs ----

fn solve_three_pass(d: u32, n: u32, base: Base, base_accel: Vec3, tip: Tip) -> Solution {
    var sol: Solution;
    sol.solver = USED_NONE;
    let residual = choose_residual(tip, y_u(d, n - 1u));
    // Guesses: 0 and a physical scale of the answer (three_pass.rs): T̄ + Σ|f_n|₁, over m_0
    // for L̈, so the secant interpolates rather than extrapolating.
    var load = Real(0.0);
    for (var k = 0u; k < n; k++) {
        let f = ws_force(d, k);
        load += abs(f.x) + abs(f.y) + abs(f.z);
    }
    var scale = load;
    if base.kind != BASE_TENSION_UNKNOWN {
        scale = (abs(base.tension) + load) / link_mass(d, 0u);
    }
    scale = select(scale, Real(1e-12), scale < Real(1e-12));
    let tau1 = Real(0.0);
    let tau2 = scale;
    let p1 = chain_pass(d, n, base, base_accel, tip, residual, tau1, false);
    if p1.status != STATUS_OK {
        sol.status = p1.status;
        return sol;
    }
    let p2 = chain_pass(d, n, base, base_accel, tip, residual, tau2, false);
    if p2.status != STATUS_OK {
        sol.status = p2.status;
        return sol;
    }
    let d1 = p1.d;
    let d2 = p2.d;
    if d2 == d1 {
        sol.status = STATUS_SLOPE;
        return sol;
    }
    let tau = (tau1 * d2 - tau2 * d1) / (d2 - d1);
    if !is_finite(tau) {
        // the CPU makes the final pass, then fails; nothing it wrote is used
        sol.status = STATUS_NONFINITE;
        return sol;
    }
    let p = chain_pass(d, n, base, base_accel, tip, residual, tau, true);
    if p.status != STATUS_OK {
        sol.status = p.status;
        return sol;
    }
    sol.status = STATUS_OK;
    sol.solver = USED_THREE_PASS;
    sol.residual = abs(p.d) / (abs(d1) + abs(d2));
    sol.tension0 = p.tension0;
    sol.lddot = p.lddot;
    sol.tip_force = p.tip_force;
    return sol;
}

// ---- stable.rs ----

fn solve_stable(d: u32, n: u32, base: Base, base_accel: Vec3, tip: Tip) -> Solution {
    var sol: Solution;
    sol.solver = USED_NONE;
    for (var k = 0u; k < n; k++) {
        let u = y_u(d, k);
        let m = link_mass(d, k);
        let f = ws_force(d, k);
        var sub = Real(0.0);
        var diag = Real(0.0);
        var sup = Real(0.0);
        var rhs = link_rod(d, k);
        if k + 1u < n {
            diag -= Real(1.0) / m;
            sup = v3_dot(y_u(d, k + 1u), u) / m;
            rhs -= v3_dot(f, u) / m;
        } else {
            let fp = tip_free_projection(tip, u, f);
            diag -= fp.x / m;
            rhs -= fp.y / m + fp.z;
        }
        if k > 0u {
            let mp = link_mass(d, k - 1u);
            sub = v3_dot(y_u(d, k - 1u), u) / mp;
            diag -= Real(1.0) / mp;
            rhs += v3_dot(ws_force(d, k - 1u), u) / mp;
        } else {
            rhs += v3_dot(base_accel, u);
        }
        set_tri(d, k, 0u, sub);
        set_tri(d, k, 1u, diag);
        set_tri(d, k, 2u, sup);
        set_tri(d, k, 3u, rhs);
    }
    if base.kind == BASE_GROWING {
        set_tri(d, 0u, 3u, tri(d, 0u, 3u) - tri(d, 0u, 1u) * base.tension);
        set_tri(d, 0u, 1u, Real(-1.0));
        if n > 1u {
            set_tri(d, 1u, 3u, tri(d, 1u, 3u) - tri(d, 1u, 0u) * base.tension);
            set_tri(d, 1u, 0u, Real(0.0));
        }
    }
    // Thomas
    for (var k = 1u; k < n; k++) {
        let piv = tri(d, k - 1u, 1u);
        if piv == Real(0.0) {
            sol.status = STATUS_PIVOT;
            return sol;
        }
        let w = tri(d, k, 0u) / piv;
        set_tri(d, k, 1u, tri(d, k, 1u) - w * tri(d, k - 1u, 2u));
        set_tri(d, k, 3u, tri(d, k, 3u) - w * tri(d, k - 1u, 3u));
    }
    if tri(d, n - 1u, 1u) == Real(0.0) {
        sol.status = STATUS_PIVOT;
        return sol;
    }
    set_tri(d, n - 1u, 3u, tri(d, n - 1u, 3u) / tri(d, n - 1u, 1u));
    for (var j = 1u; j < n; j++) {
        let k = n - 1u - j;
        set_tri(d, k, 3u, (tri(d, k, 3u) - tri(d, k, 2u) * tri(d, k + 1u, 3u)) / tri(d, k, 1u));
    }
    // the tensions are in the rhs slots; T_0 and L̈ for a growing first link
    var lddot = Real(0.0);
    var t0 = tri(d, 0u, 3u);
    let growing = base.kind == BASE_GROWING;
    if growing {
        lddot = t0;
        t0 = base.tension;
    }
    let ldot = select(Real(0.0), y_at(d, 1u), growing);
    // accelerations_from_tensions, written to dy
    var a_prev = base_accel;
    var t_k = t0;
    for (var k = 0u; k < n; k++) {
        let u = y_u(d, k);
        var pull = v3_zero();
        var t_next = Real(0.0);
        if k + 1u < n {
            t_next = tri(d, k + 1u, 3u);
            pull = y_u(d, k + 1u) * t_next;
        }
        let g = pull - u * t_k + ws_force(d, k);
        var a: Vec3;
        if k + 1u < n {
            a = g / link_mass(d, k);
        } else {
            let r = tip_resolve(tip, g, link_mass(d, k));
            a = r.a;
            sol.tip_force = r.force;
        }
        write_link_dy(d, k, a, a_prev, growing, ldot, lddot);
        a_prev = a;
        t_k = t_next;
    }
    sol.status = STATUS_OK;
    sol.solver = USED_STABLE;
    sol.tension0 = t0;
    sol.lddot = lddot;
    sol.residual = Real(0.0);
    return sol;
}

// ---- rhs.rs ----

// rhs::solve: the requested algorithm; auto = three-pass while Θ ≤ θ_max and its residual is
// small, else the stable path (keeping the three-pass residual when it was tried).
fn solve(d: u32, n: u32, base: Base, base_accel: Vec3, tip: Tip, turning: Real) -> Solution {
    let choice = deployments[d].solver;
    if choice == SOLVER_THREE_PASS {
        return solve_three_pass(d, n, base, base_accel, tip);
    }
    if choice == SOLVER_STABLE {
        return solve_stable(d, n, base, base_accel, tip);
    }
    // Θ first: a long folded cable costs one (stable) solve
    if turning > deployments[d].three_pass_max_turning {
        return solve_stable(d, n, base, base_accel, tip);
    }
    let tried = true;
    var worst_residual = Real(0.0);
    if tried {
        let s = solve_three_pass(d, n, base, base_accel, tip);
        if s.status == STATUS_OK {
            if s.residual <= AUTO_MAX_RESIDUAL {
                return s;
            }
            worst_residual = s.residual;
        }
    }
    var s = solve_stable(d, n, base, base_accel, tip);
    if tried && s.status == STATUS_OK {
        s.residual = worst_residual;
    }
    return s;
}

struct Kinematics {
    c: Jet,
    tip_pos: Vec3,
    tip_vel: Vec3,
}

// kinematics() streamed: positions and velocities from Ĉ outwards; the known forces (gravity,
// drag) go to the scratch buffer, the tip's position and velocity are returned.
fn kinematics(d: u32, n: u32, t: Real) -> Kinematics {
    let dep = deployments[d];
    let c = path_eval(dep.c_path, t);
    var p = c.pos;
    var v = c.d1;
    let growing_rate = y_at(d, 1u);
    let gravity = a3(dep.gravity);
    for (var k = 0u; k < n; k++) {
        let u = y_u(d, k);
        let w = y_w(d, k);
        let len = link_len(d, k);
        p += u * len;
        v += w * len + select(v3_zero(), u * growing_rate, k == 0u);
        // after disconnection from C the free end's drag is split along link 1 (rhs.rs)
        var along = u;
        if k == 0u && dep.c_mode == C_DISCONNECTED && n > 1u {
            along = y_u(d, 1u);
        }
        set_ws_force(d, k, gravity * link_mass(d, k) + drag(d, along, link_drag_len(d, k), v));
    }
    return Kinematics(c, p, v);
}

// evaluate(): dy/dt at (t, y) for deployment d; the Evaluation goes to info_out[d].
fn evaluate(d: u32) {
    let dep = deployments[d];
    let n = dep.n_links;
    let t = dep.t;
    let kin = kinematics(d, n, t);
    var base = Base(BASE_TENSION_UNKNOWN, Real(0.0));
    if dep.c_mode == C_PAYING {
        base = Base(BASE_GROWING, dep.tension_limit);
    } else if dep.c_mode == C_DISCONNECTED {
        base = Base(BASE_GROWING, Real(0.0));
    } else if dep.c_mode == C_ELASTIC {
        base = Base(BASE_GROWING, elastic_tension(d, y_at(d, 0u)));
    }
    add_bending(d, n);

    var info: EvalInfo;
    var tip: Tip;
    tip.kind = TIPC_FREE;
    let tip_k = n - 1u;
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        let proj = track_project(dep.track, kin.tip_pos, dep.tip_hint);
        let s = proj.x;
        let jet = track_eval(dep.track, s);
        let fr = track_frame(jet.d1);
        let v_tip = kin.tip_vel;
        let sdot = v3_dot(v_tip, jet.d1) / v3_norm_squared(jet.d1);
        let b1 = sdot * sdot * v3_dot(jet.d2, fr.np1);
        let b2 = sdot * sdot * v3_dot(jet.d2, fr.np2);
        // model.release_param(t)
        let s_rel = dep.release_s0 + profile_integral(dep.release_rate, t);
        let rate = profile_rate(dep.release_rate, t).x;
        let v_release = track_eval(dep.track, s_rel).d1 * rate;
        let v = v3_dot(v_release - v_tip, fr.nt);
        set_ws_force(d, tip_k, ws_force(d, tip_k) + fr.nt * (dep.rho * v * v));
        info.release_speed = v;
        info.tip_drift = proj.y;
        info.tip_param = s;
        tip.kind = TIPC_TRACK;
        tip.nt = fr.nt;
        tip.np1 = fr.np1;
        tip.np2 = fr.np2;
        tip.b1 = b1;
        tip.b2 = b2;
    } else if dep.tip_kind == TIP_FIXED || dep.tip_kind == TIP_PATH {
        tip.kind = TIPC_PRESCRIBED;
        tip.accel = v3_zero();
        if dep.tip_kind == TIP_PATH {
            tip.accel = path_eval(dep.tip_path, t).d2;
        }
    }

    let turning = turning_angle(d, n);
    let sol = solve(d, n, base, kin.c.d2, tip, turning);
    info.status = sol.status;
    info.solver = sol.solver;
    if sol.status == STATUS_OK {
        let growing = base.kind == BASE_GROWING;
        set_dy(d, 0u, select(Real(0.0), y_at(d, 1u), growing));
        set_dy(d, 1u, select(Real(0.0), sol.lddot, growing));
    }
    info.tension_c = sol.tension0;
    info.lddot = sol.lddot;
    info.turning = turning;
    info.residual = sol.residual;
    info.tip_force = array<Real, 3>(sol.tip_force.x, sol.tip_force.y, sol.tip_force.z);
    info_out[d] = info;
}
