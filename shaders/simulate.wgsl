// simulate.wgsl: mirrors src/simulate.rs (Sim::run, locate, record_samples, apply_events,
// health) and the summary half of src/recorder.rs, one invocation per deployment. Each
// dispatch advances every unfinished deployment by at most `consts.steps_per_dispatch` step
// attempts; everything the driver needs between attempts is in the buffers, so the result does
// not depend on the chunking. Needs prelude, math, trajectory, dynamics (composed with its
// group-1 bindings read_write and its y/dy accessors offset by y_bank/dy_bank, see
// src/backend/gpu/simulate.rs), integrate and events before it.

struct SimConstants {
    n_samples: u32,
    max_events: u32,
    steps_per_dispatch: u32,
    max_steps: u32,
    rtol: Real,
    atol: Real,
    event_tol: Real,
    initial_step: Real,
    min_step: Real,
    max_step: Real,
    t_end: Real,
    max_tip_drift: Real,
}

const MAX_SCHEDULE: u32 = 4u;
const MAX_BREAKPOINTS: u32 = 16u;

// the per-deployment model data evaluate() does not already take (layout in simulate.rs)
struct SimParams {
    max_links: u32,
    n_schedule: u32,
    n_breakpoints: u32,
    // bit 0: disconnect_c set, bit 1: disconnect_p set
    flags: u32,
    container: Real,
    split_length: Real,
    disconnect_c: Real,
    disconnect_p: Real,
    // (count, length) pairs
    schedule: array<Real, 8>,
    breakpoints: array<Real, 16>,
}

@group(2) @binding(0) var<uniform> consts: SimConstants;
@group(2) @binding(1) var<storage, read> params: array<SimParams>;
@group(2) @binding(2) var<storage, read> sample_times: array<Real>;
@group(2) @binding(3) var<storage, read_write> sreal: array<Real>;
@group(2) @binding(4) var<storage, read_write> suint: array<u32>;
@group(2) @binding(5) var<storage, read_write> event_log: array<Real>;

// real state slots (SoA: [slot * n + d])
const SR_T: u32 = 0u;
const SR_H: u32 = 1u;
const SR_PAYOUT_COMMITTED: u32 = 2u;
const SR_E0_TENSION_C: u32 = 3u;
const SR_MAX_TIP_DRIFT: u32 = 4u;
const SR_MAX_ROD_DRIFT: u32 = 5u;
const SR_PAYOUT_START: u32 = 6u;
const SR_CONTAINER_EMPTY: u32 = 7u;
const SR_ARREST_IMPULSE: u32 = 8u;
const SR_ARREST_LOSS: u32 = 9u;
const SR_MAX_TENSION_C: u32 = 10u;
const SR_T_MAX_TENSION_C: u32 = 11u;
const SR_MAX_TENSION: u32 = 12u;
const SR_MIN_CLEAR_C: u32 = 13u;
const SR_MIN_CLEAR_P: u32 = 14u;
const SR_MAX_TURNING: u32 = 15u;
const SR_MAX_RESIDUAL: u32 = 16u;
const SR_FAIL_T: u32 = 17u;
const SR_FAIL_X: u32 = 18u;
const N_SREAL: u32 = 19u;
// u32 state slots
const SU_STATUS: u32 = 0u;
const SU_REASON: u32 = 1u;
const SU_STEPS: u32 = 2u;
const SU_REJECTED: u32 = 3u;
const SU_RHS_EVALS: u32 = 4u;
const SU_THREE_PASS: u32 = 5u;
const SU_STABLE: u32 = 6u;
const SU_NEGATIVE_V: u32 = 7u;
const SU_RELEASED_P: u32 = 8u;
const SU_RELEASED_C: u32 = 9u;
const SU_NEXT_SAMPLE: u32 = 10u;
const SU_EVENTS: u32 = 11u;
const SU_FAIL_DETAIL: u32 = 12u;
const N_SUINT: u32 = 13u;

// SU_STATUS
const ST_NEW: u32 = 0u;
const ST_RUNNING: u32 = 1u;
const ST_OK: u32 = 2u;
const ST_FAILED: u32 = 3u;
// SU_REASON
const FAIL_NONE: u32 = 0u;
const FAIL_SINGULAR: u32 = 1u; // detail: EvalInfo status, or SING_*
const FAIL_CAPACITY: u32 = 2u;
const FAIL_UNDERFLOW: u32 = 3u; // x: h
const FAIL_MAX_STEPS: u32 = 4u;
const FAIL_NONFINITE: u32 = 5u;
const FAIL_ROD_DRIFT: u32 = 6u; // x: drift
const FAIL_TIP_DRIFT: u32 = 7u; // x: drift
const FAIL_THREE_PASS: u32 = 8u;
const SING_PERPENDICULAR: u32 = 100u;

// simulate.rs constants
const ROD_DRIFT_LIMIT: Real = 1e-6;
const THREE_PASS_FAIL_RESIDUAL: Real = 1e-3;

// bank offsets of evaluate()'s y / dy accessors, and the largest link tension it noted
var<private> y_bank: u32;
var<private> dy_bank: u32;
var<private> sim_max_t: Real;
var<private> fail_code: u32;

fn sim_note_tension(t: Real) {
    if is_finite(t) {
        sim_max_t = max(sim_max_t, t);
    }
}

fn sget(d: u32, s: u32) -> Real {
    return sreal[soa(s, d)];
}

fn sset(d: u32, s: u32, v: Real) {
    sreal[soa(s, d)] = v;
}

fn su_get(d: u32, s: u32) -> u32 {
    return suint[soa(s, d)];
}

fn su_set(d: u32, s: u32, v: u32) {
    suint[soa(s, d)] = v;
}

fn su_inc(d: u32, s: u32) {
    suint[soa(s, d)] = suint[soa(s, d)] + 1u;
}

fn sim_failed() -> bool {
    return fail_code != FAIL_NONE;
}

// the first failure wins; recorded with its time and one number
var<private> fail_d: u32;

fn sim_fail(code: u32, t: Real, x: Real, detail: u32) {
    if fail_code != FAIL_NONE {
        return;
    }
    fail_code = code;
    su_set(fail_d, SU_REASON, code);
    su_set(fail_d, SU_FAIL_DETAIL, detail);
    sset(fail_d, SR_FAIL_T, t);
    sset(fail_d, SR_FAIL_X, x);
}

struct Eval {
    status: u32,
    solver: u32,
    tension_c: Real,
    turning: Real,
    residual: Real,
    release_speed: Real,
    tip_drift: Real,
    tip_param: Real,
    // max(0, finite link tensions): the recorder's max_t
    max_t: Real,
}

fn log_event(d: u32, kind: u32, t: Real) {
    let k = su_get(d, SU_EVENTS);
    if k < consts.max_events {
        event_log[soa(2u * k, d)] = Real(kind);
        event_log[soa(2u * k + 1u, d)] = t;
    }
    su_set(d, SU_EVENTS, k + 1u);
}

// ---- recorder.rs: the summary's running metrics of one sample ----

// Recorder::sample at (t, bank b) whose evaluation is e
fn record_sample(d: u32, t: Real, b: u32, e: Eval) {
    let tc = e.tension_c;
    if is_finite(tc) && tc > sget(d, SR_MAX_TENSION_C) {
        sset(d, SR_MAX_TENSION_C, tc);
        sset(d, SR_T_MAX_TENSION_C, t);
    }
    sset(d, SR_MAX_TENSION, max(sget(d, SR_MAX_TENSION), e.max_t));
    // clearances: least distance from Ĉ / P̄ to the segments not attached to that platform
    let dep = deployments[d];
    let n = dep.n_links;
    let c = path_eval(dep.c_path, t).pos;
    let track_tip = dep.tip_kind == TIP_TRACK;
    var release = v3_zero();
    if track_tip {
        release = track_eval(dep.track, release_s(d, t)).pos;
    }
    var best_c = REAL_MAX;
    var best_p = REAL_MAX;
    var a = c;
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        var len = link_length(d, k);
        if k == 0u {
            len = yget(b, 0u, d);
        }
        let bp = a + yget3(b, i, d) * len;
        let ab = bp - a;
        let ab2 = v3_norm_squared(ab);
        if !(k == 0u && dep.c_mode != C_DISCONNECTED) {
            let s = clamp(v3_dot(c - a, ab) / ab2, Real(0.0), Real(1.0));
            best_c = min(best_c, v3_norm(a + ab * s - c));
        }
        if track_tip && !(k + 1u == n && dep.p_connected != 0u) {
            let s = clamp(v3_dot(release - a, ab) / ab2, Real(0.0), Real(1.0));
            best_p = min(best_p, v3_norm(a + ab * s - release));
        }
        a = bp;
    }
    sset(d, SR_MIN_CLEAR_C, min(sget(d, SR_MIN_CLEAR_C), best_c));
    if track_tip {
        sset(d, SR_MIN_CLEAR_P, min(sget(d, SR_MIN_CLEAR_P), best_p));
    }
}

// ---- simulate.rs ----

// Sim::health at the accepted state with its evaluation e
fn health(d: u32, e: Eval) {
    let t = sget(d, SR_T);
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        if !is_finite(yget(YB_Y, i, d)) {
            sim_fail(FAIL_NONFINITE, t, Real(0.0), 0u);
            return;
        }
    }
    if e.release_speed < Real(0.0) {
        su_inc(d, SU_NEGATIVE_V);
    }
    let dep = deployments[d];
    if dep.tip_kind == TIP_TRACK && dep.p_connected != 0u {
        sset(d, SR_MAX_TIP_DRIFT, max(sget(d, SR_MAX_TIP_DRIFT), e.tip_drift));
        deployments[d].tip_hint = e.tip_param;
        if e.tip_drift > consts.max_tip_drift {
            sim_fail(FAIL_TIP_DRIFT, t, e.tip_drift, 0u);
        }
    }
}


// ---- the driver as a state machine around one evaluate() call site ----
//
// Mesa (and GPU compilers generally) inline every function, so each call site of evaluate()
// would be a full copy of the chain solvers. The driver of Sim::run is therefore written as
// phases: `advance` runs from the current phase until it needs an evaluation (it fills the
// request and returns true) or until one pass of Sim::run's loop is over (false, at P_TOP);
// `main` makes the evaluations. A dispatch ends only at P_TOP, where everything the driver
// needs is in the buffers.

const P_TOP: u32 = 0u;
const P_INIT: u32 = 1u;
const P_INIT_HOLD: u32 = 2u;
const P_INIT_F0: u32 = 3u;
const P_INIT_DONE: u32 = 4u;
const P_MERSON: u32 = 5u; // request k_{m_stage}
const P_MERSON_GOT: u32 = 6u;
const P_MAIN_STEP: u32 = 7u;
const P_MAIN_E1: u32 = 8u;
const P_SCAN: u32 = 9u;
const P_LOC_ITER: u32 = 10u;
const P_LOC_STEP: u32 = 11u;
const P_LOC_EVAL: u32 = 12u;
const P_AFTER_SCAN: u32 = 13u;
const P_STAR_STEP: u32 = 14u;
const P_STAR_E1: u32 = 15u;
const P_SAMPLE: u32 = 16u;
const P_SAMPLE_GOT: u32 = 17u;
const P_ACCEPT: u32 = 18u;
const P_APPLY_BEFORE: u32 = 19u;
const P_APPLY_HOLD: u32 = 20u;
const P_APPLY_DECIDED: u32 = 21u;
const P_APPLY_AFTER: u32 = 22u;
const P_APPLY_F0: u32 = 23u;

var<private> pc: u32;
// the evaluation request and its result
var<private> rq_t: Real;
var<private> rq_yb: u32;
var<private> rq_fb: u32;
var<private> rq_counted: bool;
var<private> ev: Eval;
// one pass of the loop (Sim::run's locals)
var<private> it_t: Real;
var<private> it_t_stop: Real;
var<private> it_h_try: Real;
var<private> it_landing: bool;
var<private> it_t1: Real;
var<private> it_en: Real;
var<private> it_drift: Real;
var<private> it_e1: Eval;
var<private> it_fired: u32;
// the located time of each fired state event (scalars: no dynamically indexed private array)
var<private> it_fired_t0: Real;
var<private> it_fired_t1: Real;
var<private> it_fired_t2: Real;
var<private> it_fired_t3: Real;
var<private> it_fired_t4: Real;

fn fired_t(k: u32) -> Real {
    switch k {
        case 0u: {
            return it_fired_t0;
        }
        case 1u: {
            return it_fired_t1;
        }
        case 2u: {
            return it_fired_t2;
        }
        case 3u: {
            return it_fired_t3;
        }
        default: {
            return it_fired_t4;
        }
    }
}

fn set_fired_t(k: u32, v: Real) {
    switch k {
        case 0u: {
            it_fired_t0 = v;
        }
        case 1u: {
            it_fired_t1 = v;
        }
        case 2u: {
            it_fired_t2 = v;
        }
        case 3u: {
            it_fired_t3 = v;
        }
        default: {
            it_fired_t4 = v;
        }
    }
}
var<private> it_kind: u32;
var<private> it_at_breakpoint: bool;
var<private> it_time_events: u32;
var<private> it_due: u32;
// the Merson step in progress: from (it_t, YB_Y, FB_F0), size m_h, into m_out, then m_ret
var<private> m_h: Real;
var<private> m_out: u32;
var<private> m_ret: u32;
var<private> m_stage: u32;
var<private> m_result: StepOut;
// locate (Illinois)
var<private> l_ta: Real;
var<private> l_ga: Real;
var<private> l_tb: Real;
var<private> l_gb: Real;
var<private> l_tc: Real;
var<private> l_side: i32;
var<private> l_iter: u32;
// record_samples of (s_ta, s_tb] ending in bank s_yb, then s_ret
var<private> s_ta: Real;
var<private> s_tb: Real;
var<private> s_yb: u32;
var<private> s_ret: u32;
var<private> s_ts: Real;
var<private> s_b: u32;
// holding_tension's saved (c_mode, solver)
var<private> hold_saved: vec2<u32>;

fn request(t: Real, yb: u32, fb: u32, counted: bool, next: u32) -> bool {
    rq_t = t;
    rq_yb = yb;
    rq_fb = fb;
    rq_counted = counted;
    pc = next;
    return true;
}

// the single call site of evaluate(): eval_counted (or the uncounted holding probe)
fn evaluate_request(d: u32) {
    y_bank = rq_yb * bank_slots();
    dy_bank = rq_fb * bank_slots();
    deployments[d].t = rq_t;
    sim_max_t = Real(0.0);
    evaluate(d);
    let i = info_out[d];
    ev.status = i.status;
    ev.solver = i.solver;
    ev.tension_c = i.tension_c;
    ev.turning = i.turning;
    ev.residual = i.residual;
    ev.release_speed = i.release_speed;
    ev.tip_drift = i.tip_drift;
    ev.tip_param = i.tip_param;
    sim_note_tension(i.tension_c);
    ev.max_t = sim_max_t;
    if !rq_counted {
        return;
    }
    if ev.status != STATUS_OK {
        sim_fail(FAIL_SINGULAR, rq_t, Real(0.0), ev.status);
        return;
    }
    su_inc(d, SU_RHS_EVALS);
    if ev.solver == USED_THREE_PASS {
        su_inc(d, SU_THREE_PASS);
    } else if ev.solver == USED_STABLE {
        su_inc(d, SU_STABLE);
    }
    sset(d, SR_MAX_TURNING, max(sget(d, SR_MAX_TURNING), ev.turning));
    sset(d, SR_MAX_RESIDUAL, max(sget(d, SR_MAX_RESIDUAL), ev.residual));
    if deployments[d].solver == SOLVER_THREE_PASS && ev.residual > THREE_PASS_FAIL_RESIDUAL {
        sim_fail(FAIL_THREE_PASS, rq_t, ev.residual, 0u);
    }
}

fn start_merson(h: Real, out: u32, ret: u32) {
    m_h = h;
    m_out = out;
    m_ret = ret;
    m_stage = 2u;
    pc = P_MERSON;
}

fn start_samples(ta: Real, tb: Real, yb: u32, ret: u32) {
    s_ta = ta;
    s_tb = tb;
    s_yb = yb;
    s_ret = ret;
    pc = P_SAMPLE;
}

fn log_payout_change(d: u32, change: u32, t: Real) {
    if change == PAYOUT_STARTED {
        if sget(d, SR_PAYOUT_START) < Real(0.0) {
            sset(d, SR_PAYOUT_START, t);
        }
        log_event(d, EV_PAYOUT_START, t);
    } else if change == PAYOUT_STOPPED {
        log_event(d, REC_PAYOUT_FREEZE, t);
    }
}

// the end of a pass: the next step size (Sim::run's last line)
fn end_of_pass(d: u32) -> bool {
    sset(d, SR_H, max(it_h_try * step_factor(it_en), consts.min_step));
    pc = P_TOP;
    return false;
}

// Runs phases until an evaluation is needed (true) or the pass is over (false).
fn advance(d: u32) -> bool {
    loop {
        if sim_failed() {
            return false;
        }
        switch pc {
            // ---- Sim::run before the loop ----
            case P_INIT: {
                deployments[d].t = Real(0.0);
                sset(d, SR_T, Real(0.0));
                sset(d, SR_PAYOUT_START, Real(-1.0));
                sset(d, SR_CONTAINER_EMPTY, Real(-1.0));
                sset(d, SR_MIN_CLEAR_C, REAL_MAX);
                sset(d, SR_MIN_CLEAR_P, REAL_MAX);
                if payout_undecided(d) {
                    hold_saved = holding_probe(d);
                    return request(Real(0.0), YB_YC, FB_FS, false, P_INIT_HOLD);
                }
                return request(Real(0.0), YB_Y, FB_F0, true, P_INIT_F0);
            }
            case P_INIT_HOLD: {
                holding_restore(d, hold_saved);
                if ev.status != STATUS_OK {
                    sim_fail(FAIL_SINGULAR, Real(0.0), Real(0.0), ev.status);
                    return false;
                }
                log_payout_change(d, decide_payout(d, ev.tension_c), Real(0.0));
                return request(Real(0.0), YB_Y, FB_F0, true, P_INIT_F0);
            }
            case P_INIT_F0: {
                sset(d, SR_E0_TENSION_C, ev.tension_c);
                // record_samples(−1, y, f0, 0, y, f0): the samples at t ≤ 0 are y itself
                start_samples(Real(-1.0), Real(0.0), YB_Y, P_INIT_DONE);
            }
            case P_INIT_DONE: {
                sset(d, SR_H, min(consts.initial_step, consts.max_step));
                su_set(d, SU_STATUS, ST_RUNNING);
                pc = P_TOP;
                return false;
            }
            // ---- one pass of the loop ----
            case P_TOP: {
                let t = sget(d, SR_T);
                it_t = t;
                if su_get(d, SU_STEPS) + su_get(d, SU_REJECTED) >= consts.max_steps {
                    sim_fail(FAIL_MAX_STEPS, t, Real(0.0), 0u);
                    return false;
                }
                var t_stop = consts.t_end;
                let n_breakpoints = params[d].n_breakpoints;
                for (var i = 0u; i < n_breakpoints; i++) {
                    let b = params[d].breakpoints[i];
                    if b > t {
                        t_stop = b;
                        break;
                    }
                }
                t_stop = min(t_stop, consts.t_end);
                it_t_stop = t_stop;
                it_h_try = min(sget(d, SR_H), consts.max_step);
                it_landing = t + it_h_try >= t_stop - Real(1e-12) * (Real(1.0) + abs(t_stop));
                if it_landing {
                    it_h_try = t_stop - t;
                }
                start_merson(it_h_try, YB_Y1, P_MAIN_STEP);
            }
            case P_MERSON: {
                merson_stage_arg(d, m_h, m_stage);
                return request(it_t + merson_stage_dt(m_h, m_stage), YB_TMP, merson_stage_bank(m_stage), true, P_MERSON_GOT);
            }
            case P_MERSON_GOT: {
                if m_stage < 5u {
                    m_stage += 1u;
                    pc = P_MERSON;
                } else {
                    m_result = merson_finish(d, m_h, m_out);
                    pc = m_ret;
                }
            }
            case P_MAIN_STEP: {
                it_en = m_result.en;
                it_drift = m_result.drift;
                let en = it_en;
                if !(en == en) || en > Real(1.0) {
                    su_inc(d, SU_REJECTED);
                    let h_new = it_h_try * step_factor(en);
                    sset(d, SR_H, h_new);
                    if h_new < consts.min_step {
                        sim_fail(FAIL_UNDERFLOW, it_t, h_new, 0u);
                    }
                    pc = P_TOP;
                    return false;
                }
                it_t1 = it_t + it_h_try;
                if it_landing {
                    it_t1 = it_t_stop;
                }
                return request(it_t1, YB_Y1, FB_F1, true, P_MAIN_E1);
            }
            case P_MAIN_E1: {
                it_e1 = ev;
                it_fired = 0u;
                it_kind = 0u;
                pc = P_SCAN;
            }
            // state events in (t, t1]
            case P_SCAN: {
                var found = false;
                loop {
                    if it_kind >= N_STATE_EVENTS {
                        break;
                    }
                    if is_active(d, it_kind) {
                        let g0 = event_function(d, it_kind, it_t, YB_Y, sget(d, SR_E0_TENSION_C));
                        let g1 = event_function(d, it_kind, it_t1, YB_Y1, it_e1.tension_c);
                        if g0 < Real(0.0) && g1 >= Real(0.0) {
                            l_ta = it_t;
                            l_ga = g0;
                            l_tb = it_t1;
                            l_gb = g1;
                            l_side = 0;
                            l_iter = 0u;
                            found = true;
                            break;
                        }
                    }
                    it_kind += 1u;
                }
                if found {
                    pc = P_LOC_ITER;
                } else {
                    pc = P_AFTER_SCAN;
                }
            }
            // Sim::locate: Illinois iterations, each on an exact Merson sub-step from (t, y)
            case P_LOC_ITER: {
                if l_iter >= 200u || l_tb - l_ta <= consts.event_tol {
                    set_fired_t(it_kind, l_tb);
                    it_fired |= 1u << it_kind;
                    it_kind += 1u;
                    pc = P_SCAN;
                } else {
                    var tc = l_tb - l_gb * (l_tb - l_ta) / (l_gb - l_ga);
                    if !(tc > l_ta && tc < l_tb) || l_iter >= 40u {
                        tc = Real(0.5) * (l_ta + l_tb);
                    }
                    l_tc = tc;
                    start_merson(tc - it_t, YB_YC, P_LOC_STEP);
                }
            }
            case P_LOC_STEP: {
                if it_kind == EV_PAYOUT_START {
                    return request(l_tc, YB_YC, FB_FS, true, P_LOC_EVAL);
                }
                ev.tension_c = Real(0.0);
                pc = P_LOC_EVAL;
            }
            case P_LOC_EVAL: {
                let gc = event_function(d, it_kind, l_tc, YB_YC, ev.tension_c);
                if gc >= Real(0.0) {
                    l_tb = l_tc;
                    l_gb = gc;
                    if l_side == 1 {
                        l_ga *= Real(0.5);
                    }
                    l_side = 1;
                } else {
                    l_ta = l_tc;
                    l_ga = gc;
                    if l_side == -1 {
                        l_gb *= Real(0.5);
                    }
                    l_side = -1;
                }
                l_iter += 1u;
                pc = P_LOC_ITER;
            }
            case P_AFTER_SCAN: {
                it_at_breakpoint = it_landing;
                var t_star = REAL_MAX;
                for (var k = 0u; k < N_STATE_EVENTS; k++) {
                    if (it_fired & (1u << k)) != 0u {
                        t_star = min(t_star, fired_t(k));
                    }
                }
                if it_fired != 0u && t_star < it_t1 {
                    it_t1 = t_star;
                    start_merson(t_star - it_t, YB_Y1, P_STAR_STEP);
                } else {
                    start_samples(it_t, it_t1, YB_Y1, P_ACCEPT);
                }
            }
            case P_STAR_STEP: {
                it_drift = m_result.drift;
                return request(it_t1, YB_Y1, FB_F1, true, P_STAR_E1);
            }
            case P_STAR_E1: {
                it_e1 = ev;
                it_at_breakpoint = false;
                start_samples(it_t, it_t1, YB_Y1, P_ACCEPT);
            }
            // Sim::record_samples: the samples of (ta, tb] from the step's Hermite interpolant
            case P_SAMPLE: {
                let k = su_get(d, SU_NEXT_SAMPLE);
                if k >= consts.n_samples || sample_times[k] > s_tb {
                    pc = s_ret;
                } else {
                    s_ts = sample_times[k];
                    s_b = s_yb;
                    if s_ts < s_tb {
                        hermite(d, s_ta, s_tb, s_ts);
                        project_links(YB_TMP, d);
                        s_b = YB_TMP;
                    }
                    return request(s_ts, s_b, FB_FS, true, P_SAMPLE_GOT);
                }
            }
            case P_SAMPLE_GOT: {
                record_sample(d, s_ts, s_b, ev);
                su_inc(d, SU_NEXT_SAMPLE);
                pc = P_SAMPLE;
            }
            // accept
            case P_ACCEPT: {
                su_inc(d, SU_STEPS);
                let t1 = it_t1;
                sset(d, SR_MAX_ROD_DRIFT, max(sget(d, SR_MAX_ROD_DRIFT), it_drift));
                if it_drift > ROD_DRIFT_LIMIT {
                    sim_fail(FAIL_ROD_DRIFT, t1, it_drift, 0u);
                    return false;
                }
                sset(d, SR_T, t1);
                deployments[d].t = t1;
                copy_ybank(YB_Y1, YB_Y, d);
                copy_fbank(FB_F1, FB_F0, d);
                sset(d, SR_E0_TENSION_C, it_e1.tension_c);
                health(d, it_e1);
                if sim_failed() {
                    return false;
                }
                // discrete events at t1
                it_due = 0u;
                for (var k = 0u; k < N_STATE_EVENTS; k++) {
                    if (it_fired & (1u << k)) != 0u && fired_t(k) <= t1 + consts.event_tol {
                        it_due |= 1u << k;
                    }
                }
                it_time_events = 0u;
                if it_at_breakpoint {
                    let p = params[d];
                    if (p.flags & 1u) != 0u && p.disconnect_c == t1 && deployments[d].c_mode != C_DISCONNECTED {
                        it_time_events |= 1u;
                    }
                    if (p.flags & 2u) != 0u && p.disconnect_p == t1 && deployments[d].p_connected != 0u {
                        it_time_events |= 2u;
                    }
                }
                if it_due == 0u && it_time_events == 0u {
                    return end_of_pass(d);
                }
                // Sim::apply_events: the "before" row
                return request(t1, YB_Y, FB_FS, true, P_APPLY_BEFORE);
            }
            case P_APPLY_BEFORE: {
                let t = it_t1;
                record_sample(d, t, YB_Y, ev);
                if (it_time_events & 1u) != 0u {
                    disconnect_c(d);
                    log_event(d, REC_DISCONNECT_C, t);
                }
                if (it_time_events & 2u) != 0u {
                    disconnect_p(d);
                    log_event(d, REC_DISCONNECT_P, t);
                }
                if (it_due & (1u << EV_RELEASE_P)) != 0u {
                    if is_active(d, EV_RELEASE_P) {
                        release_p(d);
                        if sim_failed() {
                            return false;
                        }
                    }
                    log_event(d, EV_RELEASE_P, t);
                }
                if (it_due & (1u << EV_SPLIT_C)) != 0u {
                    if deployments[d].c_mode == C_PAYING {
                        split_c(d);
                        if sim_failed() {
                            return false;
                        }
                    }
                    log_event(d, EV_SPLIT_C, t);
                }
                if (it_due & (1u << EV_CONTAINER_EMPTY)) != 0u {
                    if deployments[d].c_mode == C_PAYING {
                        let a = container_empty(d);
                        if sim_failed() {
                            return false;
                        }
                        sset(d, SR_CONTAINER_EMPTY, t);
                        sset(d, SR_ARREST_IMPULSE, sget(d, SR_ARREST_IMPULSE) + a.impulse_c);
                        sset(d, SR_ARREST_LOSS, sget(d, SR_ARREST_LOSS) + a.dissipated);
                    }
                    log_event(d, EV_CONTAINER_EMPTY, t);
                }
                if payout_undecided(d) {
                    hold_saved = holding_probe(d);
                    return request(t, YB_YC, FB_FS, false, P_APPLY_HOLD);
                }
                pc = P_APPLY_DECIDED;
            }
            case P_APPLY_HOLD: {
                holding_restore(d, hold_saved);
                if ev.status != STATUS_OK {
                    sim_fail(FAIL_SINGULAR, it_t1, Real(0.0), ev.status);
                    return false;
                }
                log_payout_change(d, decide_payout(d, ev.tension_c), it_t1);
                pc = P_APPLY_DECIDED;
            }
            case P_APPLY_DECIDED: {
                // the "after" row
                return request(it_t1, YB_Y, FB_FS, true, P_APPLY_AFTER);
            }
            case P_APPLY_AFTER: {
                record_sample(d, it_t1, YB_Y, ev);
                // the state changed size or mode: new derivative at t
                return request(it_t1, YB_Y, FB_F0, true, P_APPLY_F0);
            }
            case P_APPLY_F0: {
                sset(d, SR_E0_TENSION_C, ev.tension_c);
                return end_of_pass(d);
            }
            default: {
                return false;
            }
        }
    }
    return false;
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let d = gid.x;
    if d >= dims.n_deployments {
        return;
    }
    fail_d = d;
    fail_code = FAIL_NONE;
    let status = su_get(d, SU_STATUS);
    if status == ST_OK || status == ST_FAILED {
        return;
    }
    pc = P_TOP;
    if status == ST_NEW {
        pc = P_INIT;
    }
    var passes = 0u;
    loop {
        if pc == P_TOP && (passes >= consts.steps_per_dispatch || !(sget(d, SR_T) < consts.t_end)) {
            break;
        }
        let need = advance(d);
        if sim_failed() {
            break;
        }
        if need {
            evaluate_request(d);
        } else {
            passes += 1u;
        }
    }
    if sim_failed() {
        su_set(d, SU_STATUS, ST_FAILED);
    } else if !(sget(d, SR_T) < consts.t_end) {
        su_set(d, SU_STATUS, ST_OK);
    }
}
