// dynamics.wgsl: mirrors src/dynamics/ (same names where WGSL allows): loads.rs (drag,
// add_bending_arrays), chain.rs (Tip::resolve, Tip::free_projection), pass.rs
// (choose_residual, tip_step), three_pass.rs (three_pass_arrays: the affine sweep as the
// three-term recurrence, the conditioning estimate), stable.rs (stable_arrays), soa.rs
// (newton), rhs.rs (kinematics, evaluate, solve_arrays). Formulas are written with the CPU's
// operations in the CPU's order (reciprocals included), so the two differ by the kernel's own
// rounding (fma, sqrt) and not by reordering.
//
// One invocation is one deployment. Per-deployment data is structure-of-arrays: slot s of
// deployment d is at [s * n_deployments + d], so neighbouring invocations touch neighbouring
// words. The workspace (forces, rod terms, the tension pieces or the tridiagonal rows) lives in
// a scratch buffer of the same layout; positions and velocities are streamed (only the tip's
// are kept), and the solve writes dy directly. docs/performance.md "GPU memory traffic" counts
// the words each sweep moves.
//
// With SIMULATE (the simulate kernel) the group-1 bindings are read_write (the driver updates
// the discrete state, the link data and y between evaluations), y and dy are read and written
// on the integrator's banks y_bank / dy_bank (integrate.wgsl), and every link tension of the
// accepted solve is noted by sim_note_link_tension (simulate.wgsl: the recorder's max_t and,
// in sample evaluations, the per-link peaks).
#import trajectory
#import wind

// scratch slots per link: force xyz, the rod term −L|u̇|², then either the tension pieces
// (T(0), ∂T/∂τ) of the three-pass or the tridiagonal row (sub, diag, sup, rhs) of the stable
// path (the stable path runs after a rejected three-pass and overwrites them)
const WS_ROD: u32 = 3u;
const WS_T0: u32 = 4u;
const WS_TS: u32 = 5u;
const WS_TRI: u32 = 4u;

// the codes of DeploymentCoeffs.solver (SOLVER_*), .c_mode (C_*), EvalInfo.status (STATUS_*)
// and .solver (USED_*): generated from src/backend/gpu/codes.rs

// structs DeploymentCoeffs (the model parameters and discrete state of one deployment),
// EvalInfo (rhs::Evaluation and the status of the solve) and Dims: generated from their Rust
// twins (src/backend/gpu/layout.rs)


#import bindings_dynamics

fn soa(slot: u32, d: u32) -> u32 {
    return slot * dims.n_deployments + d;
}

fn y_at(d: u32, slot: u32) -> Real {
#ifdef SIMULATE
    return y_in[soa(y_bank + slot, d)];
#else
    return y_in[soa(slot, d)];
#endif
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
#ifdef SIMULATE
    dy_out[soa(dy_bank + slot, d)] = v;
#else
    dy_out[soa(slot, d)] = v;
#endif
}

fn set_dy3(d: u32, slot: u32, v: Vec3) {
    set_dy(d, slot, v.x);
    set_dy(d, slot + 1u, v.y);
    set_dy(d, slot + 2u, v.z);
}

// The per-deployment coefficients the per-link loops need, read from `deployments[d]` once
// per evaluation (evaluate) and passed by value, so no loop re-reads the struct.
struct Coeffs {
    // link 0's mass and drag length are frozen: disconnected, or the elastic end element (it
    // stretches, it gains no cable)
    link0_frozen: bool,
    rho: Real,
    wind: Vec3,
    // ½ ρ_air d, C_n, π C_t (loads.rs drag)
    drag_q: Real,
    drag_normal: Real,
    drag_tangential_pi: Real,
}

fn coeffs_of(dep: DeploymentCoeffs) -> Coeffs {
    return Coeffs(
        dep.c_mode == C_DISCONNECTED || dep.c_mode == C_ELASTIC,
        dep.rho,
        a3(dep.wind),
        Real(0.5) * dep.air_density * dep.diameter,
        dep.drag_normal,
        REAL_PI * dep.drag_tangential,
    );
}

// State::elastic_tension: k·max(0, L − L_e), a slack fibre carries nothing
fn elastic_tension(dep: DeploymentCoeffs, l: Real) -> Real {
    return dep.elastic_stiffness_n_per_m * max(l - dep.elastic_rest_length_m, Real(0.0));
}

// kinematics(): length and mass of link k (link 0: the live length y[0])
fn link_len(d: u32, k: u32) -> Real {
    if k == 0u {
        return y_at(d, 0u);
    }
    return link_data[soa(3u * k, d)];
}

fn link_mass(d: u32, co: Coeffs, k: u32) -> Real {
    if k == 0u && !co.link0_frozen {
        return co.rho * y_at(d, 0u);
    }
    return link_data[soa(3u * k + 1u, d)];
}

fn link_drag_len(d: u32, co: Coeffs, k: u32) -> Real {
    if k == 0u && !co.link0_frozen {
        return y_at(d, 0u);
    }
    return link_data[soa(3u * k + 2u, d)];
}

// the known part of (a_n − a_{n−1})·u_n, −L|u̇|², stored by kinematics
fn ws_rod(d: u32, k: u32) -> Real {
    return ws[soa(WS_PER_LINK * k + WS_ROD, d)];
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
    return ws[soa(WS_PER_LINK * k + WS_TRI + e, d)];
}

fn set_tri(d: u32, k: u32, e: u32, v: Real) {
    ws[soa(WS_PER_LINK * k + WS_TRI + e, d)] = v;
}

// ---- loads.rs ----

// drag(): D = ½ ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t), w = V_wind − v
fn drag(co: Coeffs, u: Vec3, len: Real, v: Vec3) -> Vec3 {
    let w = co.wind - v;
    // |w_t| = |w·u| since |u| = 1 (loads.rs: the same arithmetic, also when the integrated u
    // has drifted off unit length)
    let along = v3_dot(w, u);
    let w_t = u * along;
    let w_n = w - w_t;
    let q = co.drag_q * len;
    return (w_n * (co.drag_normal * v3_norm(w_n)) + w_t * (co.drag_tangential_pi * abs(along))) * q;
}

// drag_in(): drag() in the wind `wind` at P_n (a wind field that is not constant)
fn drag_in(co: Coeffs, wind: Vec3, u: Vec3, len: Real, v: Vec3) -> Vec3 {
    let w = wind - v;
    let along = v3_dot(w, u);
    let w_t = u * along;
    let w_n = w - w_t;
    let q = co.drag_q * len;
    return (w_n * (co.drag_normal * v3_norm(w_n)) + w_t * (co.drag_tangential_pi * abs(along))) * q;
}

// rhs.rs sample_wind's turbulence (stations.rs Stations::place and ::sample): the field at
// the stations — P_0, the tip, and every end at least station_spacing_m of nominal arc length
// (links 1… only) past the previous one — linear in arc length between them, into the
// scratch slots WS_T0… of each link (free until the solve). Slot WS_T0 + 3 holds each end's
// arc length until its span is known.
const WS_WIND: u32 = 4u;
fn sample_turbulence(d: u32, wf: u32, n: u32, c_pos: Vec3, t: Real) {
    let spacing = winds[wf].station_spacing_m;
    var p = c_pos;
    var s = Real(0.0);
    var last_s = Real(0.0);
    var last = 0u;
    for (var k = 0u; k < n; k++) {
        p += y_u(d, k) * link_len(d, k);
        if k == 0u {
            set_ws_wind(d, 0u, wind_turbulence_at(wf, p, t));
            continue;
        }
        s += link_data[soa(3u * k, d)];
        ws[soa(WS_PER_LINK * k + WS_WIND + 3u, d)] = s;
        if s - last_s >= spacing || k == n - 1u {
            let b = wind_turbulence_at(wf, p, t);
            set_ws_wind(d, k, b);
            let a = ws_wind(d, last);
            let span = s - last_s;
            for (var j = last + 1u; j < k; j++) {
                let weight = (ws[soa(WS_PER_LINK * j + WS_WIND + 3u, d)] - last_s) / span;
                set_ws_wind(d, j, a + (b - a) * weight);
            }
            last = k;
            last_s = s;
        }
    }
}

fn ws_wind(d: u32, k: u32) -> Vec3 {
    let i = WS_PER_LINK * k + WS_WIND;
    return Vec3(ws[soa(i, d)], ws[soa(i + 1u, d)], ws[soa(i + 2u, d)]);
}

fn set_ws_wind(d: u32, k: u32, v: Vec3) {
    let i = WS_PER_LINK * k + WS_WIND;
    ws[soa(i, d)] = v.x;
    ws[soa(i + 1u, d)] = v.y;
    ws[soa(i + 2u, d)] = v.z;
}

// add_bending() on the forces in the scratch buffer
fn add_bending(d: u32, dep: DeploymentCoeffs, n: u32) {
    let ei = dep.bending_stiffness;
    let damping = dep.bending_damping;
    if ei == Real(0.0) && damping == Real(0.0) {
        return;
    }
    // no couple at the joint of the fictitious rod Ĉ→P_0 after disconnection (loads.rs)
    let first_joint = select(0u, 1u, dep.c_mode == C_DISCONNECTED);
    for (var j = first_joint; j + 1u < n; j++) {
        let ua = y_u(d, j);
        let ub = y_u(d, j + 1u);
        let len_a = link_len(d, j);
        let len_b = link_len(d, j + 1u);
        let ell = Real(0.5) * (len_a + len_b);
        let cos_ab = v3_dot(ua, ub);
        let rate = v3_dot(y_w(d, j), ub) + v3_dot(ua, y_w(d, j + 1u));
        let k = (ei - damping * rate) / ell;
        // loads.rs add_bending_arrays, in its order
        let ga = (ub - ua * cos_ab) * k / len_a;
        let gb = (ua - ub * cos_ab) * k / len_b;
        set_ws_force(d, j, ws_force(d, j) + (ga - gb));
        if j > 0u {
            set_ws_force(d, j - 1u, ws_force(d, j - 1u) + -ga);
        }
        set_ws_force(d, j + 1u, ws_force(d, j + 1u) + gb);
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
    return Vec3(v3_dot(u, u), v3_dot(f, u), Real(0.0));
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

// Writes ü of link k (length len) from its acceleration a and the previous point's a_prev
// (evaluate(); u̇ = w was written by kinematics). A growing first link: ü = (a − a_prev − u L̈ −
// 2 L̇ u̇)/L (sheet §6).
fn write_link_udd(d: u32, k: u32, len: Real, a: Vec3, a_prev: Vec3, growing: bool, ldot: Real, lddot: Real) {
    var start = a_prev;
    if k == 0u && growing {
        start += y_u(d, 0u) * lddot + y_w(d, 0u) * (Real(2.0) * ldot);
    }
    set_dy3(d, Y_HEAD + Y_PER_LINK * k + 3u, (a - start) * (Real(1.0) / len));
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

struct TipOut {
    a: Vec3,
    d: Real,
}

// pass.rs tip_step: the tip link (n = N2; Eqs. 19–21, 24–30 in vector form, sheet §6), given
// g = f − u T (the force on it other than the constraint force), a_{N2−1} and its rod term:
// the tip's acceleration and the open residual D. Every line is linear in (g, a_prev, rod) plus
// the known accelerations (b1, b2, a prescribed tip's); `homogeneous` drops those, which maps
// the sensitivities (∂g/∂τ, ∂a_prev/∂τ, ∂rod/∂τ) to ∂a/∂τ and ∂D/∂τ.
fn tip_step(tip: Tip, residual: u32, u: Vec3, m: Real, g: Vec3, a_prev: Vec3, rod: Real, homogeneous: bool) -> TipOut {
    let b1 = select(tip.b1, Real(0.0), homogeneous);
    let b2 = select(tip.b2, Real(0.0), homogeneous);
    var a: Vec3;
    var dd: Real;
    if residual == RES_TRACK_TANGENT && tip.kind == TIPC_TRACK {
        let yy = v3_dot(u, tip.nt);
        let a_t = (v3_dot(a_prev, u) + rod - b1 * v3_dot(u, tip.np1) - b2 * v3_dot(u, tip.np2)) / yy;
        a = tip.nt * a_t + tip.np1 * b1 + tip.np2 * b2;
        dd = m * a_t - v3_dot(g, tip.nt);
    } else if (residual == RES_TRACK_NORMAL1 || residual == RES_TRACK_NORMAL2) && tip.kind == TIPC_TRACK {
        var e_open = tip.np2;
        var b_open = b2;
        var e_imp = tip.np1;
        var b_imp = b1;
        if residual == RES_TRACK_NORMAL1 {
            e_open = tip.np1;
            b_open = b1;
            e_imp = tip.np2;
            b_imp = b2;
        }
        let f_imp = m * b_imp - v3_dot(g, e_imp);
        let r = m * (v3_dot(a_prev, u) + rod) - v3_dot(g, u);
        let f_open = (r - f_imp * v3_dot(u, e_imp)) / v3_dot(u, e_open);
        a = (g + e_open * f_open + e_imp * f_imp) / m;
        dd = v3_dot(a, e_open) - b_open;
    } else {
        // Tip::resolve (a prescribed or free tip), the rod equation left open
        if tip.kind == TIPC_TRACK {
            a = tip.nt * (v3_dot(g, tip.nt) / m) + tip.np1 * b1 + tip.np2 * b2;
        } else if tip.kind == TIPC_PRESCRIBED {
            a = select(tip.accel, v3_zero(), homogeneous);
        } else {
            a = g / m;
        }
        dd = v3_dot(a - a_prev, u) - rod;
    }
    return TipOut(a, dd);
}

fn is_finite(x: Real) -> bool {
    return x == x && abs(x) <= REAL_MAX;
}

fn ws_t0(d: u32, k: u32) -> Real {
    return ws[soa(WS_PER_LINK * k + WS_T0, d)];
}

fn ws_ts(d: u32, k: u32) -> Real {
    return ws[soa(WS_PER_LINK * k + WS_TS, d)];
}

// ---- three_pass.rs ----

// three_pass_arrays' conditioning estimate: forward shooting loses the digits that cancel in
// T = p + τq, so n·ε·max(max|p|, |τ|·max|q|)/max|T| (at most 1) estimates the tensions'
// relative rounding error; `auto` switches to the stable path above AUTO_MAX_RESIDUAL.
fn conditioning(n: u32, max_p: Real, max_tau_q: Real, max_t: Real) -> Real {
    let before = max(max_p, max_tau_q);
    if before == Real(0.0) {
        return Real(0.0);
    }
    if max_t == Real(0.0) {
        return Real(1.0);
    }
    return min(Real(n) * REAL_EPSILON * before / max_t, Real(1.0));
}

// three_pass_arrays: the paper's three passes (§A, Eqs. 33–36; Eq. 52 for L̈) as one affine
// sweep and a final one. Every quantity of the forward pass is affine in the base unknown τ
// (T_0, or L̈ for a growing first link), so the sweep carries the tension's value at τ = 0 (p)
// and its sensitivity ∂/∂τ (q) side by side; the residual at the tip D(τ) = D_p + τ D_q gives
// τ* = −D_p/D_q, and the final sweep is T = p + τ* q, then Newton and ü. The forward sweep is
// the CPU's three-term recurrence in the tensions alone (three_pass.rs: the accelerations
// eliminated), T_{j+1} = α_j T_j + β_j T_{j−1} + γ_j with r_j = m_j/m_{j−1},
// α_j = (1 + r_j|u_j|²)/κ_j, β_j = −r_j κ_{j−1}/κ_j, γ_j = (r_j f_{j−1}·u_j − f_j·u_j + m_j rod_j)/κ_j,
// κ_j = u_j·u_{j+1}; the same operations in the same order as the CPU (divisions as products
// with reciprocals), so the two differ by the kernel's own rounding only (fma, sqrt).
fn solve_three_pass(d: u32, co: Coeffs, n: u32, base: Base, base_accel: Vec3, tip: Tip) -> Solution {
    var sol: Solution;
    sol.solver = USED_NONE;
    let growing = base.kind == BASE_GROWING;
    // T_0 and the known part of link 0's rod equation; τ is T_0 or L̈ (Eq. 36 / Eq. 52)
    let p0 = select(Real(0.0), base.tension, growing);
    let q0 = select(Real(1.0), Real(0.0), growing);
    let rod0_q = select(Real(0.0), Real(1.0), growing);
    // (p, q) of links j − 1 (a) and j (b), u_j; of link j − 1 only the scalars the recurrence
    // needs (κ_{j−1}, 1/m_{j−1}, f_{j−1}·u_j) are carried, so the loop holds 10 values
    var pa = p0;
    var qa = q0;
    var pb = p0;
    var qb = q0;
    var u = y_u(d, 0u);
    if n > 1u {
        // link 0: T_1 from T_0 and a^Ĉ (the only step that sees the base acceleration)
        let u1 = y_u(d, 1u);
        let kappa0 = v3_dot(u, u1);
        if kappa0 == Real(0.0) {
            sol.status = STATUS_KINK;
            return sol;
        }
        let ik = Real(1.0) / kappa0;
        let m0 = link_mass(d, co, 0u);
        let f0 = ws_force(d, 0u);
        let uu0 = v3_dot(u, u);
        pb = (p0 * uu0 - v3_dot(f0, u) + m0 * (v3_dot(base_accel, u) + ws_rod(d, 0u))) * ik;
        qb = (q0 * uu0 + m0 * rod0_q) * ik;
        ws[soa(WS_PER_LINK + WS_T0, d)] = pb;
        ws[soa(WS_PER_LINK + WS_TS, d)] = qb;
        var kappa_prev = kappa0;
        var inv_m_prev = Real(1.0) / m0;
        var fun_prev = v3_dot(f0, u1);
        u = u1;
        // the loop-carried chain: value and sensitivity
        for (var j = 1u; j + 1u < n; j++) {
            let u_next = y_u(d, j + 1u);
            let kappa = v3_dot(u, u_next);
            if kappa == Real(0.0) {
                sol.status = STATUS_KINK;
                return sol;
            }
            let m = link_mass(d, co, j);
            let f = ws_force(d, j);
            let ikj = Real(1.0) / kappa;
            let r = m * inv_m_prev;
            let alpha = ((Real(1.0) + r) * v3_dot(u, u)) * ikj;
            let beta = -(r * kappa_prev) * ikj;
            let gamma = (r * fun_prev - v3_dot(f, u) + m * ws_rod(d, j)) * ikj;
            let pn = alpha * pb + (beta * pa + gamma);
            let qn = alpha * qb + beta * qa;
            ws[soa(WS_PER_LINK * (j + 1u) + WS_T0, d)] = pn;
            ws[soa(WS_PER_LINK * (j + 1u) + WS_TS, d)] = qn;
            pa = pb;
            pb = pn;
            qa = qb;
            qb = qn;
            kappa_prev = kappa;
            inv_m_prev = Real(1.0) / m;
            fun_prev = v3_dot(f, u_next);
            u = u_next;
        }
    }
    // the tip (Eqs. 19–30): its tension and a_{N2−1}, both affine in τ
    let tip_k = n - 1u;
    var a_prev_p = base_accel;
    var a_prev_q = v3_zero();
    if n > 1u {
        // the link below the tip, read again
        let kb = n - 2u;
        let u_b = y_u(d, kb);
        let inv_m_b = Real(1.0) / link_mass(d, co, kb);
        a_prev_p = (u * pb - u_b * pa + ws_force(d, kb)) * inv_m_b;
        a_prev_q = (u * qb - u_b * qa) * inv_m_b;
    }
    let m_tip = link_mass(d, co, tip_k);
    let f_tip = ws_force(d, tip_k);
    let rod_tip_q = select(Real(0.0), rod0_q, n == 1u);
    let open = choose_residual(tip, u);
    let g_p = f_tip - u * pb;
    let g_q = v3_zero() - u * qb;
    let tp = tip_step(tip, open, u, m_tip, g_p, a_prev_p, ws_rod(d, tip_k), false);
    let tq = tip_step(tip, open, u, m_tip, g_q, a_prev_q, rod_tip_q, true);
    if tq.d == Real(0.0) {
        sol.status = STATUS_SLOPE;
        return sol;
    }
    let tau = -tp.d / tq.d;
    if !is_finite(tau) {
        sol.status = STATUS_NONFINITE;
        return sol;
    }
    // the final sweep: T = p + τ q, Newton a_k = (T_{k+1} u_{k+1} − T_k u_k + f_k)/m_k, ü;
    // the maxima of the conditioning estimate on the way
    let ldot = select(Real(0.0), y_at(d, 1u), growing);
    let lddot = select(Real(0.0), tau, growing);
    let t0 = p0 + tau * q0;
    var max_p = abs(p0);
    var max_q = abs(q0);
    var max_t = abs(t0);
    var t_k = t0;
    var a_prev = base_accel;
    var u_k = y_u(d, 0u);
    for (var k = 0u; k + 1u < n; k++) {
        let u_next = y_u(d, k + 1u);
        let p_next = ws_t0(d, k + 1u);
        let q_next = ws_ts(d, k + 1u);
        let t_next = p_next + tau * q_next;
        max_p = max(max_p, abs(p_next));
        max_q = max(max_q, abs(q_next));
        max_t = max(max_t, abs(t_next));
#ifdef SIMULATE
        sim_note_link_tension(d, k + 1u, t_next);
#endif
        let a_k = (u_next * t_next - u_k * t_k + ws_force(d, k)) * (Real(1.0) / link_mass(d, co, k));
        write_link_udd(d, k, link_len(d, k), a_k, a_prev, growing, ldot, lddot);
        a_prev = a_k;
        t_k = t_next;
        u_k = u_next;
    }
    // the tip's acceleration and constraint force, affine in τ as its tension is
    let a_tip = tp.a + tq.a * tau;
    write_link_udd(d, tip_k, link_len(d, tip_k), a_tip, a_prev, growing, ldot, lddot);
    sol.status = STATUS_OK;
    sol.solver = USED_THREE_PASS;
    sol.residual = conditioning(n, max_p, abs(tau) * max_q, max_t);
    sol.tension0 = t0;
    sol.lddot = lddot;
    // a free tip has no constraint force: 0, not the rounding of m a − g
    let force = (tp.a * m_tip - g_p) + (tq.a * m_tip - g_q) * tau;
    sol.tip_force = select(force, v3_zero(), tip.kind == TIPC_FREE);
    return sol;
}

// ---- stable.rs ----

fn solve_stable_with(d: u32, co: Coeffs, n: u32, base: Base, base_accel: Vec3, tip: Tip) -> Solution {
#ifdef SIMULATE
    // a three-pass tried before (auto) noted its tensions: only this solve's count
    sim_max_t = Real(0.0);
#endif
    var sol: Solution;
    sol.solver = USED_NONE;
    // stable.rs's rows, its operations in its order (1/m_k as a reciprocal)
    for (var k = 0u; k < n; k++) {
        let u = y_u(d, k);
        let inv_m = Real(1.0) / link_mass(d, co, k);
        let f = ws_force(d, k);
        var sub = Real(0.0);
        var diag: Real;
        var sup = Real(0.0);
        var rhs: Real;
        let uu = v3_dot(u, u);
        if k + 1u < n {
            diag = -(uu * inv_m);
            sup = v3_dot(u, y_u(d, k + 1u)) * inv_m;
            rhs = ws_rod(d, k) - v3_dot(f, u) * inv_m;
        } else {
            // the tip row: a·u = (−T uᵀPu + (Pf)·u)/m + b·u
            let fp = tip_free_projection(tip, u, f);
            diag = -fp.x * inv_m;
            rhs = ws_rod(d, k) - (fp.y * inv_m + fp.z);
        }
        if k > 0u {
            let u_prev = y_u(d, k - 1u);
            let inv_mp = Real(1.0) / link_mass(d, co, k - 1u);
            sub = v3_dot(u_prev, u) * inv_mp;
            diag -= uu * inv_mp;
            rhs += v3_dot(ws_force(d, k - 1u), u) * inv_mp;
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
    // Thomas with inverse pivots (stable.rs); the pivots' reciprocals are recomputed in the
    // back substitution (the same bits)
    if tri(d, 0u, 1u) == Real(0.0) {
        sol.status = STATUS_PIVOT;
        return sol;
    }
    for (var k = 1u; k < n; k++) {
        let w = tri(d, k, 0u) * (Real(1.0) / tri(d, k - 1u, 1u));
        set_tri(d, k, 1u, tri(d, k, 1u) - w * tri(d, k - 1u, 2u));
        set_tri(d, k, 3u, tri(d, k, 3u) - w * tri(d, k - 1u, 3u));
        if tri(d, k, 1u) == Real(0.0) {
            sol.status = STATUS_PIVOT;
            return sol;
        }
    }
    set_tri(d, n - 1u, 3u, tri(d, n - 1u, 3u) * (Real(1.0) / tri(d, n - 1u, 1u)));
    for (var j = 1u; j < n; j++) {
        let k = n - 1u - j;
        set_tri(d, k, 3u, (tri(d, k, 3u) - tri(d, k, 2u) * tri(d, k + 1u, 3u)) * (Real(1.0) / tri(d, k, 1u)));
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
#ifdef SIMULATE
            sim_note_link_tension(d, k + 1u, t_next);
#endif
        }
        let g = pull - u * t_k + ws_force(d, k);
        var a: Vec3;
        if k + 1u < n {
            a = g * (Real(1.0) / link_mass(d, co, k));
        } else {
            let r = tip_resolve(tip, g, link_mass(d, co, k));
            a = r.a;
            sol.tip_force = r.force;
        }
        write_link_udd(d, k, link_len(d, k), a, a_prev, growing, ldot, lddot);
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

// solve_stable for a caller outside evaluate (events.wgsl's arrest, on a probe bank): the rod
// terms −L|u̇|² from y first, as kinematics writes them, then the stable path.
fn solve_stable(d: u32, n: u32, base: Base, base_accel: Vec3, tip: Tip) -> Solution {
    for (var k = 0u; k < n; k++) {
        ws[soa(WS_PER_LINK * k + WS_ROD, d)] = -link_len(d, k) * v3_norm_squared(y_w(d, k));
    }
    return solve_stable_with(d, coeffs_of(deployments[d]), n, base, base_accel, tip);
}

// ---- rhs.rs ----

// rhs::solve_shaped: the requested algorithm; auto = three-pass while Θ ≤ θ_max and its residual is
// small, else the stable path (keeping the three-pass residual when it was tried).
fn solve(d: u32, co: Coeffs, choice: u32, theta_max: Real, n: u32, base: Base, base_accel: Vec3, tip: Tip, turning: Real) -> Solution {
    // rhs.rs solve_shaped's decisions, with each solver at one call site (lavapipe inlines
    // every call, and a site is a copy of the solver in its compile). Auto: Θ first (a long
    // folded cable costs one stable solve), else three-pass, and stable where it failed or
    // left a residual above the limit (reporting the three-pass's residual, 0 if it failed).
    let automatic = choice != SOLVER_THREE_PASS && choice != SOLVER_STABLE;
    let stable_only = choice == SOLVER_STABLE || (automatic && turning > theta_max);
    var worst_residual = Real(0.0);
    if !stable_only {
        let s3 = solve_three_pass(d, co, n, base, base_accel, tip);
        if !automatic {
            return s3;
        }
        if s3.status == STATUS_OK {
            if s3.residual <= AUTO_MAX_RESIDUAL {
                return s3;
            }
            worst_residual = s3.residual;
        }
    }
    var s = solve_stable_with(d, co, n, base, base_accel, tip);
    if !stable_only && s.status == STATUS_OK {
        s.residual = worst_residual;
    }
    return s;
}

struct Kinematics {
    c: Jet,
    tip_pos: Vec3,
    tip_vel: Vec3,
    // Θ = Σ|u_{n+1} − u_n| (chain.rs turning_angle), summed in the same order
    turning: Real,
}

// kinematics() streamed: positions and velocities from Ĉ outwards; the known forces (gravity,
// drag) and rod terms go to the scratch buffer and u̇ to dy, the tip's position and velocity
// and Θ are returned. The one sweep that reads u̇ (and the link data but the masses).
fn kinematics(d: u32, co: Coeffs, dep: DeploymentCoeffs, n: u32, t: Real) -> Kinematics {
    let c = path_eval(dep.c_path, t);
    var p = c.pos;
    var v = c.d1;
    let growing_rate = y_at(d, 1u);
    let gravity = a3(dep.gravity);
    // after disconnection from C the free end's drag is split along link 1 (rhs.rs)
    let split_drag = dep.c_mode == C_DISCONNECTED && n > 1u;
    var turning = Real(0.0);
    var u_prev = v3_zero();
    // a wind field: its turbulence at the stations first (the positions are a prefix sum)
    let wf = dep.wind_field;
    let turbulent = wf != 0u && winds[wf].n_modes > 0u;
    if turbulent {
        sample_turbulence(d, wf, n, c.pos, t);
    }
    for (var k = 0u; k < n; k++) {
        let u = y_u(d, k);
        let w = y_w(d, k);
        let len = link_len(d, k);
        if k > 0u {
            turning += v3_norm(u - u_prev);
        }
        p += u * len;
        v += w * len + select(v3_zero(), u * growing_rate, k == 0u);
        var along = u;
        if k == 0u && split_drag {
            along = y_u(d, 1u);
        }
        var drag_k: Vec3;
        if wf == 0u {
            drag_k = drag(co, along, link_drag_len(d, co, k), v);
        } else {
            // stations.rs sample: mean and gusts at P_k, plus the stations' turbulence
            var turb = v3_zero();
            if turbulent {
                turb = ws_wind(d, k);
            }
            let wind = wind_mean_at(wf, p) + wind_gusts_at(wf, p, t) + turb;
            drag_k = drag_in(co, wind, along, link_drag_len(d, co, k), v);
        }
        set_ws_force(d, k, gravity * link_mass(d, co, k) + drag_k);
        ws[soa(WS_PER_LINK * k + WS_ROD, d)] = -len * v3_norm_squared(w);
        set_dy3(d, Y_HEAD + Y_PER_LINK * k, w);
        u_prev = u;
    }
    return Kinematics(c, p, v, turning);
}

// evaluate(): dy/dt at (t, y) for deployment d; the Evaluation goes to info_out[d]. dy is
// defined only where info_out[d].status is STATUS_OK.
fn evaluate(d: u32) {
#ifdef SIMULATE
    if deployments[d].c_mode == C_ELASTIC_LINE {
        // no chain solve: the elastic line (elastic_line.wgsl)
        elastic_line_evaluate(d);
        return;
    }
#endif
    let dep = deployments[d];
    let co = coeffs_of(dep);
    let n = dep.n_links;
    let t = dep.t;
    let kin = kinematics(d, co, dep, n, t);
    var base = Base(BASE_TENSION_UNKNOWN, Real(0.0));
    if dep.c_mode == C_PAYING {
        base = Base(BASE_GROWING, dep.tension_limit);
    } else if dep.c_mode == C_DISCONNECTED {
        base = Base(BASE_GROWING, Real(0.0));
    } else if dep.c_mode == C_ELASTIC {
        base = Base(BASE_GROWING, elastic_tension(dep, y_at(d, 0u)));
    }
    add_bending(d, dep, n);

    var info: EvalInfo;
    var tip: Tip;
    tip.kind = TIPC_FREE;
    let tip_k = n - 1u;
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        let proj = track_project_jet(dep.track, kin.tip_pos, dep.tip_hint);
        let s = proj.s;
        let jet = proj.jet;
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
        info.tip_drift = proj.dist;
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

    let sol = solve(d, co, dep.solver, dep.three_pass_max_turning, n, base, kin.c.d2, tip, kin.turning);
    info.status = sol.status;
    info.solver = sol.solver;
    if sol.status == STATUS_OK {
        let growing = base.kind == BASE_GROWING;
        set_dy(d, 0u, select(Real(0.0), y_at(d, 1u), growing));
        set_dy(d, 1u, select(Real(0.0), sol.lddot, growing));
    }
    info.tension_c = sol.tension0;
    info.lddot = sol.lddot;
    info.turning = kin.turning;
    info.residual = sol.residual;
    info.tip_force = array<Real, 3>(sol.tip_force.x, sol.tip_force.y, sol.tip_force.z);
    info_out[d] = info;
}
