// simulate.wgsl: mirrors src/simulate.rs (Sim::run, locate, record_samples, apply_events,
// health) and the summary half of src/recorder.rs, one invocation per deployment. Each
// dispatch advances every unfinished deployment by at most `consts.steps_per_dispatch` step
// attempts; everything the driver needs between attempts is in the buffers, so the result does
// not depend on the chunking. The kernel defines SIMULATE: dynamics.wgsl then binds its group 1
// read_write, reads y / writes dy on the banks y_bank / dy_bank and notes the link tensions.
#import dynamics
#import integrate
#import events

struct SimConstants {
    n_samples: u32,
    max_events: u32,
    steps_per_dispatch: u32,
    max_steps: u32,
    // 1: record the output-grid series of every deployment (`series`)
    record_series: u32,
    // loop iterations one dispatch may spend (estimated): llvmpipe ends every loop of an
    // invocation after 65 535 iterations in all, so on a CPU adapter a dispatch stops at an
    // evaluation boundary before that (the driver's locals are saved, see save_driver)
    loop_budget: u32,
    // the estimated loop iterations of one evaluation: loop_cost_fixed + loop_cost_per_link · n
    loop_cost_fixed: u32,
    loop_cost_per_link: u32,
    rtol: Real,
    atol: Real,
    event_tol: Real,
    initial_step: Real,
    min_step: Real,
    max_step: Real,
    t_end: Real,
    max_tip_drift: Real,
    clearance_near_field: Real,
    // ROD_DRIFT_LIMIT or rtol, the larger (simulate.rs)
    rod_drift_limit: Real,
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
// per link (moved with the links at a split): LR_* slots, as the CPU's `Link` fields
@group(2) @binding(6) var<storage, read_write> link_records: array<Real>;
// with consts.record_series: SERIES_FIELDS per output-grid sample
@group(2) @binding(7) var<storage, read_write> series: array<Real>;

// event log entries: (kind, t, links after, tension at Ĉ)
const EVENT_FIELDS: u32 = 4u;
// link_records slots of link k: [soa(N_LR * k + slot, d)]
const LR_PEAK: u32 = 0u;
const LR_PEAK_S: u32 = 1u;
const LR_RELEASED_S: u32 = 2u;
const LR_ID: u32 = 3u;
const LR_ORIGIN: u32 = 4u; // 0 initial, 1 C, 2 P (state.rs Origin)
const LR_TENSION: u32 = 5u; // the link's tension in the last sample evaluation
const N_LR: u32 = 6u;
const ORIGIN_C: u32 = 1u;
const ORIGIN_P: u32 = 2u;
// series fields of one sample (TimeseriesRow without the event label)
const SERIES_FIELDS: u32 = 11u;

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
// the driver's locals between dispatches (save_driver / restore_driver)
const SR_DRIVER: u32 = 19u;
const N_SR_DRIVER: u32 = 37u;
// recorder.rs: the largest link tension before the emptying (the whole run when it never
// empties) and from it on (< 0: none recorded yet, the CPU's None)
const SR_MAX_TENSION_BEFORE_EMPTY: u32 = 56u;
const SR_MAX_TENSION_AFTER_EMPTY: u32 = 57u;
// the elastic arrest's probes (events.wgsl elastic_probe): T̄, and L̈ at T̄
const SR_ELASTIC_PROBE_TBAR: u32 = 58u;
const SR_ELASTIC_PROBE_LDDOT: u32 = 59u;
const N_SREAL: u32 = 60u;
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
const SU_NEXT_ID: u32 = 13u;
// 1: the dispatch stopped inside a pass; the driver's locals are saved
const SU_RESUME: u32 = 14u;
const SU_DRIVER: u32 = 15u;
const N_SU_DRIVER: u32 = 25u;
const N_SUINT: u32 = 40u;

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
const FAIL_LOCATE: u32 = 9u; // detail: the event kind; t, x: the final bracket
const FAIL_LOOP_LIMIT: u32 = 10u; // the driver's loop was ended by the implementation
const FAIL_ELASTIC_INERTIA: u32 = 11u; // x: M_eff
const FAIL_ELASTIC_COLLAPSE: u32 = 12u;
const SING_PERPENDICULAR: u32 = 100u;

// simulate.rs constants
const SPLIT_SLACK_M: Real = 1e-6;
const THREE_PASS_FAIL_RESIDUAL: Real = 1e-3;

// bank offsets of evaluate()'s y / dy accessors, and the largest link tension it noted
var<private> y_bank: u32;
var<private> dy_bank: u32;
var<private> sim_max_t: Real;
var<private> fail_code: u32;
// a sample evaluation: the link tensions go to LR_TENSION
var<private> sim_sampling: bool;

fn sim_note_tension(t: Real) {
    if is_finite(t) {
        sim_max_t = max(sim_max_t, t);
    }
}

// the final solve's tension in link j ≥ 1 (dynamics.wgsl calls it, see simulate.rs)
fn sim_note_link_tension(d: u32, j: u32, t: Real) {
    sim_note_tension(t);
    if sim_sampling && j < deployments[d].n_links {
        link_records[soa(N_LR * j + LR_TENSION, d)] = t;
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

// Recorder::event: the kind, its time, the links after it and the tension at Ĉ given
fn log_event(d: u32, kind: u32, t: Real, tension_c: Real) {
    let k = su_get(d, SU_EVENTS);
    if k < consts.max_events {
        event_log[soa(EVENT_FIELDS * k, d)] = Real(kind);
        event_log[soa(EVENT_FIELDS * k + 1u, d)] = t;
        event_log[soa(EVENT_FIELDS * k + 2u, d)] = Real(deployments[d].n_links);
        event_log[soa(EVENT_FIELDS * k + 3u, d)] = tension_c;
    }
    su_set(d, SU_EVENTS, k + 1u);
}

// a new link's record (events.rs new_link)
fn new_link_record(d: u32, k: u32, origin: u32, t: Real) {
    let id = su_get(d, SU_NEXT_ID);
    su_set(d, SU_NEXT_ID, id + 1u);
    link_records[soa(N_LR * k + LR_PEAK, d)] = Real(0.0);
    link_records[soa(N_LR * k + LR_PEAK_S, d)] = t;
    link_records[soa(N_LR * k + LR_RELEASED_S, d)] = t;
    link_records[soa(N_LR * k + LR_ID, d)] = Real(id);
    link_records[soa(N_LR * k + LR_ORIGIN, d)] = Real(origin);
    link_records[soa(N_LR * k + LR_TENSION, d)] = Real(0.0);
}

// split_c: the records of links 0…n−1 move up one slot
fn shift_link_records(d: u32, n: u32) {
    for (var j = 0u; j < n; j++) {
        let k = n - j;
        for (var s = 0u; s < N_LR; s++) {
            link_records[soa(N_LR * k + s, d)] = link_records[soa(N_LR * (k - 1u) + s, d)];
        }
    }
}

// ---- recorder.rs: the summary's running metrics of one sample ----

// distance from q to the segment [a, b] (recorder.rs segment_distance)
fn segment_distance(q: Vec3, a: Vec3, b: Vec3) -> Real {
    let ab = b - a;
    let len2 = v3_norm_squared(ab);
    var s = Real(0.0);
    if len2 > Real(0.0) {
        s = clamp(v3_dot(q - a, ab) / len2, Real(0.0), Real(1.0));
    }
    return v3_norm(a + ab * s - q);
}

// the length of link k in bank b (link 0: L from y)
fn bank_link_length(d: u32, b: u32, k: u32) -> Real {
    if k == 0u {
        return yget(b, 0u, d);
    }
    return link_length(d, k);
}

// Recorder::sample (observe, and the series row on the output grid) at (t, bank b) whose
// evaluation e was made with sim_sampling (the link tensions are in LR_TENSION)
fn record_sample(d: u32, t: Real, b: u32, e: Eval, grid: bool) {
    let dep = deployments[d];
    let n = dep.n_links;
    let tc = e.tension_c;
    if is_finite(tc) && tc > sget(d, SR_MAX_TENSION_C) {
        sset(d, SR_MAX_TENSION_C, tc);
        sset(d, SR_T_MAX_TENSION_C, t);
    }
    // the per-link peaks (link 0's tension is the tension at Ĉ); the emptying's own rows: the
    // "before" row is recorded before SR_CONTAINER_EMPTY is set, the "after" row after it, as
    // the CPU's Recorder::event sets `emptied` between them
    let emptied = sget(d, SR_CONTAINER_EMPTY) >= Real(0.0);
    for (var k = 0u; k < n; k++) {
        var tk = tc;
        if k > 0u {
            tk = link_records[soa(N_LR * k + LR_TENSION, d)];
        }
        if !is_finite(tk) {
            continue;
        }
        sset(d, SR_MAX_TENSION, max(sget(d, SR_MAX_TENSION), tk));
        if emptied {
            sset(d, SR_MAX_TENSION_AFTER_EMPTY, max(max(sget(d, SR_MAX_TENSION_AFTER_EMPTY), Real(0.0)), tk));
        } else {
            sset(d, SR_MAX_TENSION_BEFORE_EMPTY, max(sget(d, SR_MAX_TENSION_BEFORE_EMPTY), tk));
        }
        if tk > link_records[soa(N_LR * k + LR_PEAK, d)] {
            link_records[soa(N_LR * k + LR_PEAK, d)] = tk;
            link_records[soa(N_LR * k + LR_PEAK_S, d)] = t;
        }
    }
    // Clearances: the cable more than `clearance_near_field` of arc length away from each
    // platform's attachment; after disconnection from C the rod Ĉ→P_0 is not cable.
    let near = consts.clearance_near_field;
    let c = path_eval(dep.c_path, t).pos;
    let detached_c = dep.c_mode == C_DISCONNECTED;
    // segments k ≥ first for C …
    var first = select(0u, 1u, detached_c);
    if !detached_c {
        var arc = Real(0.0);
        while first < n && arc < near {
            arc += bank_link_length(d, b, first);
            first += 1u;
        }
    }
    // … and k < end for P
    var end = n;
    if dep.p_connected != 0u {
        var arc = Real(0.0);
        while end > 0u && arc < near {
            end -= 1u;
            arc += bank_link_length(d, b, end);
        }
    }
    let track_tip = dep.tip_kind == TIP_TRACK;
    var release = v3_zero();
    if track_tip {
        release = track_eval(dep.track, release_s(d, t)).pos;
    }
    let from_p = select(0u, 1u, detached_c);
    var best_c = REAL_MAX;
    var best_p = REAL_MAX;
    var a = c;
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        let bp = a + yget3(b, i, d) * bank_link_length(d, b, k);
        if k >= first {
            best_c = min(best_c, segment_distance(c, a, bp));
        }
        if track_tip && k >= from_p && k < end {
            best_p = min(best_p, segment_distance(release, a, bp));
        }
        a = bp;
    }
    sset(d, SR_MIN_CLEAR_C, min(sget(d, SR_MIN_CLEAR_C), best_c));
    if track_tip {
        sset(d, SR_MIN_CLEAR_P, min(sget(d, SR_MIN_CLEAR_P), best_p));
    }
    if !(grid && consts.record_series != 0u) {
        return;
    }
    // the TimeseriesRow of this grid sample
    let row = SERIES_FIELDS * su_get(d, SU_NEXT_SAMPLE);
    let l0 = yget(b, 0u, d);
    var payout = sget(d, SR_PAYOUT_COMMITTED);
    if dep.c_mode == C_PAYING {
        payout += l0 - link_length(d, 0u);
    }
    series[soa(row, d)] = t;
    series[soa(row + 1u, d)] = tc;
    series[soa(row + 2u, d)] = payout;
    series[soa(row + 3u, d)] = Real(su_get(d, SU_RELEASED_C));
    series[soa(row + 4u, d)] = Real(su_get(d, SU_RELEASED_P));
    series[soa(row + 5u, d)] = e.max_t;
    series[soa(row + 6u, d)] = Real(n);
    series[soa(row + 7u, d)] = l0;
    series[soa(row + 8u, d)] = yget(b, 1u, d);
    series[soa(row + 9u, d)] = e.release_speed;
    series[soa(row + 10u, d)] = e.tip_drift;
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
    // the elastic end element slackened by more than its own length: points pass through Ĉ
    if deployments[d].c_mode == C_ELASTIC && yget(YB_Y, 0u, d) < Real(1e-3) * deployments[d].elastic_rest_length_m {
        sim_fail(FAIL_ELASTIC_COLLAPSE, t, Real(0.0), 0u);
        return;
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
const P_ARREST_PROBE0: u32 = 24u; // the elastic arrest: L̈ at T̄ came back
const P_ARREST_PROBE1: u32 = 25u; // … and at T̄ + δ
const P_APPLY_PAYOUT: u32 = 26u;

var<private> pc: u32;
// the evaluation request and its result
var<private> rq_t: Real;
var<private> rq_yb: u32;
var<private> rq_fb: u32;
var<private> rq_counted: bool;
// a soft request (the stages and end of a trial step): a failure rejects the step instead of
// failing the run (Sim::run); its (code, detail) lands in rq_fail
var<private> rq_soft: bool;
var<private> rq_fail: vec2<u32>;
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
// Sim::stage_cap: stages of a breakpoint-landing step are evaluated at most here
var<private> m_cap: Real;
// a stage of the step failed (soft): m_result is not set
var<private> m_failed: bool;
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
// holding_tension's (or the elastic probes') saved (c_mode, solver)
var<private> hold_saved: vec2<u32>;

// it_e1 = ev, field by field: llvmpipe miscompiles a whole-struct copy between private
// variables in divergent control flow (it stores into the inactive lanes too; measured:
// deployments that ran alone agreed with the CPU, the same ones side by side did not)
fn keep_e1() {
    it_e1.status = ev.status;
    it_e1.solver = ev.solver;
    it_e1.tension_c = ev.tension_c;
    it_e1.turning = ev.turning;
    it_e1.residual = ev.residual;
    it_e1.release_speed = ev.release_speed;
    it_e1.tip_drift = ev.tip_drift;
    it_e1.tip_param = ev.tip_param;
    it_e1.max_t = ev.max_t;
}

fn request(t: Real, yb: u32, fb: u32, counted: bool, next: u32) -> bool {
    rq_t = t;
    rq_yb = yb;
    rq_fb = fb;
    rq_counted = counted;
    rq_soft = false;
    pc = next;
    return true;
}

fn request_soft(t: Real, yb: u32, fb: u32, next: u32) -> bool {
    request(t, yb, fb, true, next);
    rq_soft = true;
    rq_fail = vec2<u32>(FAIL_NONE, 0u);
    return true;
}

// the single call site of evaluate(): eval_counted (or the uncounted holding probe)
fn evaluate_request(d: u32) {
    y_bank = rq_yb * bank_slots();
    dy_bank = rq_fb * bank_slots();
    deployments[d].t = rq_t;
    sim_max_t = Real(0.0);
    sim_sampling = pc == P_SAMPLE_GOT || pc == P_APPLY_BEFORE || pc == P_APPLY_AFTER;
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
    // eval_counted
    var fail = vec2<u32>(FAIL_NONE, 0u);
    if ev.status != STATUS_OK {
        fail = vec2<u32>(FAIL_SINGULAR, ev.status);
    } else {
        su_inc(d, SU_RHS_EVALS);
        if ev.solver == USED_THREE_PASS {
            su_inc(d, SU_THREE_PASS);
        } else if ev.solver == USED_STABLE {
            su_inc(d, SU_STABLE);
        }
        sset(d, SR_MAX_TURNING, max(sget(d, SR_MAX_TURNING), ev.turning));
        sset(d, SR_MAX_RESIDUAL, max(sget(d, SR_MAX_RESIDUAL), ev.residual));
        if deployments[d].solver == SOLVER_THREE_PASS && ev.residual > THREE_PASS_FAIL_RESIDUAL {
            fail = vec2<u32>(FAIL_THREE_PASS, 0u);
        }
    }
    if fail.x == FAIL_NONE {
        return;
    }
    if rq_soft {
        rq_fail = fail;
    } else {
        sim_fail(fail.x, rq_t, ev.residual, fail.y);
    }
}

// a soft failure that fails the run after all (the step size would underflow)
fn fail_soft(t: Real) {
    sim_fail(rq_fail.x, t, ev.residual, rq_fail.y);
}

// a Merson step of size h into bank `out`, then phase `ret`; its stages at most at time cap
fn start_merson(h: Real, out: u32, ret: u32, cap: Real) {
    m_h = h;
    m_out = out;
    m_ret = ret;
    m_cap = cap;
    m_failed = false;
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
        log_event(d, EV_PAYOUT_START, t, deployments[d].tension_limit);
    } else if change == PAYOUT_STOPPED {
        log_event(d, REC_PAYOUT_FREEZE, t, sget(d, SR_E0_TENSION_C));
    }
}

// the end of a pass: the next step size (Sim::run's last lines); a step shortened to land on
// a breakpoint says nothing about the step size after it
fn end_of_pass(d: u32) -> bool {
    let h_next = max(it_h_try * step_factor(it_en), consts.min_step);
    if it_landing {
        sset(d, SR_H, max(h_next, min(sget(d, SR_H), consts.max_step)));
    } else {
        sset(d, SR_H, h_next);
    }
    pc = P_TOP;
    return false;
}

// Sim::run's rejection of a trial step with the new step size h_new
fn reject(d: u32, h_new: Real) -> bool {
    su_inc(d, SU_REJECTED);
    sset(d, SR_H, h_new);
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
                sset(d, SR_MAX_TENSION_AFTER_EMPTY, Real(-1.0));
                sset(d, SR_MIN_CLEAR_C, REAL_MAX);
                sset(d, SR_MIN_CLEAR_P, REAL_MAX);
                // disconnections scheduled at t = 0 happen before anything moves
                let p = params[d];
                if (p.flags & 1u) != 0u && p.disconnect_c == Real(0.0) {
                    disconnect_c(d);
                    log_event(d, REC_DISCONNECT_C, Real(0.0), Real(0.0));
                }
                if (p.flags & 2u) != 0u && p.disconnect_p == Real(0.0) {
                    disconnect_p(d);
                    log_event(d, REC_DISCONNECT_P, Real(0.0), Real(0.0));
                }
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
                log_payout_change(d, decide_payout(d, ev.tension_c, false), Real(0.0));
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
                var cap = REAL_MAX;
                if it_landing {
                    it_h_try = t_stop - t;
                    cap = t_stop - abs(t_stop) * Real(4.0) * REAL_EPSILON;
                }
                start_merson(it_h_try, YB_Y1, P_MAIN_STEP, cap);
            }
            case P_MERSON: {
                merson_stage_arg(d, m_h, m_stage);
                let ts = min(it_t + merson_stage_dt(m_h, m_stage), m_cap);
                let bank = merson_stage_bank(m_stage);
                // only the trial step's stages are soft (Sim::run); located sub-steps are not
                if m_ret == P_MAIN_STEP {
                    return request_soft(ts, YB_TMP, bank, P_MERSON_GOT);
                }
                return request(ts, YB_TMP, bank, true, P_MERSON_GOT);
            }
            case P_MERSON_GOT: {
                if rq_soft && rq_fail.x != FAIL_NONE {
                    m_failed = true;
                    pc = m_ret;
                } else if m_stage < 5u {
                    m_stage += 1u;
                    pc = P_MERSON;
                } else {
                    let r = merson_finish(d, m_h, m_out);
                    m_result.en = r.en;
                    m_result.drift = r.drift;
                    pc = m_ret;
                }
            }
            case P_MAIN_STEP: {
                // a trial step whose stages hit a singular configuration is rejected like an
                // inaccurate one; the run fails only if the step size underflows
                if m_failed {
                    if it_h_try * Real(0.25) < consts.min_step {
                        fail_soft(it_t);
                        return false;
                    }
                    return reject(d, it_h_try * Real(0.25));
                }
                it_en = m_result.en;
                it_drift = m_result.drift;
                let en = it_en;
                if en > Real(1.0) {
                    let h_new = it_h_try * step_factor(en);
                    if h_new < consts.min_step {
                        sim_fail(FAIL_UNDERFLOW, it_t, h_new, 0u);
                    }
                    return reject(d, h_new);
                }
                it_t1 = it_t + it_h_try;
                if it_landing {
                    it_t1 = it_t_stop;
                }
                return request_soft(it_t1, YB_Y1, FB_F1, P_MAIN_E1);
            }
            case P_MAIN_E1: {
                if rq_fail.x != FAIL_NONE {
                    if it_h_try * Real(0.25) < consts.min_step {
                        fail_soft(it_t1);
                        return false;
                    }
                    return reject(d, it_h_try * Real(0.25));
                }
                keep_e1();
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
                    if l_tb - l_ta > consts.event_tol {
                        sim_fail(FAIL_LOCATE, l_ta, l_tb, it_kind);
                        return false;
                    }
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
                    start_merson(tc - it_t, YB_YC, P_LOC_STEP, REAL_MAX);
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
                    start_merson(t_star - it_t, YB_Y1, P_STAR_STEP, REAL_MAX);
                } else {
                    start_samples(it_t, it_t1, YB_Y1, P_ACCEPT);
                }
            }
            case P_STAR_STEP: {
                it_drift = m_result.drift;
                return request(it_t1, YB_Y1, FB_F1, true, P_STAR_E1);
            }
            case P_STAR_E1: {
                keep_e1();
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
                record_sample(d, s_ts, s_b, ev, true);
                su_inc(d, SU_NEXT_SAMPLE);
                pc = P_SAMPLE;
            }
            // accept
            case P_ACCEPT: {
                su_inc(d, SU_STEPS);
                let t1 = it_t1;
                sset(d, SR_MAX_ROD_DRIFT, max(sget(d, SR_MAX_ROD_DRIFT), it_drift));
                if it_drift > consts.rod_drift_limit {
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
                // level check: holding while the tension at Ĉ is above T̄ (a crossing that the
                // edge-triggered event missed by rounding, or a jump at an event) decides now
                let dep = deployments[d];
                let above = dep.c_mode == C_HOLDING && it_e1.tension_c > dep.tension_limit * (Real(1.0) + Real(1e-9)) && payout_c(d) < params[d].container;
                if it_due == 0u && it_time_events == 0u && !above {
                    return end_of_pass(d);
                }
                // Sim::apply_events: the "before" row
                return request(t1, YB_Y, FB_FS, true, P_APPLY_BEFORE);
            }
            case P_APPLY_BEFORE: {
                let t = it_t1;
                record_sample(d, t, YB_Y, ev, false);
                let e0_tc = sget(d, SR_E0_TENSION_C);
                if (it_time_events & 1u) != 0u {
                    disconnect_c(d);
                    log_event(d, REC_DISCONNECT_C, t, e0_tc);
                }
                if (it_time_events & 2u) != 0u {
                    disconnect_p(d);
                    log_event(d, REC_DISCONNECT_P, t, e0_tc);
                }
                // only what is applied is recorded (a release due at the instant of
                // disconnection from P, say, is not)
                if (it_due & (1u << EV_RELEASE_P)) != 0u && is_active(d, EV_RELEASE_P) {
                    release_p(d);
                    if sim_failed() {
                        return false;
                    }
                    log_event(d, EV_RELEASE_P, t, e0_tc);
                }
                var split_done = false;
                if (it_due & (1u << EV_SPLIT_C)) != 0u && deployments[d].c_mode == C_PAYING {
                    split_c(d);
                    if sim_failed() {
                        return false;
                    }
                    split_done = true;
                    log_event(d, EV_SPLIT_C, t, e0_tc);
                }
                if (it_due & (1u << EV_CONTAINER_EMPTY)) != 0u && deployments[d].c_mode == C_PAYING {
                    // exhaustion coinciding with a split: split first, then arrest, up to a
                    // micrometre of cable (simulate.rs)
                    let due_split = yget(YB_Y, 0u, d) >= link_length(d, 0u) + params[d].split_length - SPLIT_SLACK_M;
                    if !split_done && due_split {
                        split_c(d);
                        if sim_failed() {
                            return false;
                        }
                        log_event(d, EV_SPLIT_C, t, e0_tc);
                    }
                    if deployments[d].axial_stiffness_n > Real(0.0) {
                        // the elastic arrest: the two probes of M_eff first
                        hold_saved = elastic_probe(d);
                        return request(t, YB_Y, FB_FS, false, P_ARREST_PROBE0);
                    }
                    let a = container_empty(d);
                    if sim_failed() {
                        return false;
                    }
                    sset(d, SR_CONTAINER_EMPTY, t);
                    sset(d, SR_ARREST_IMPULSE, sget(d, SR_ARREST_IMPULSE) + a.impulse_c);
                    sset(d, SR_ARREST_LOSS, sget(d, SR_ARREST_LOSS) + a.dissipated);
                    log_event(d, EV_CONTAINER_EMPTY, t, e0_tc);
                }
                pc = P_APPLY_PAYOUT;
            }
            case P_ARREST_PROBE0: {
                if ev.status != STATUS_OK {
                    elastic_probe_restore(d, hold_saved);
                    sim_fail(FAIL_SINGULAR, it_t1, Real(0.0), ev.status);
                    return false;
                }
                let t_bar = sget(d, SR_ELASTIC_PROBE_TBAR);
                sset(d, SR_ELASTIC_PROBE_LDDOT, info_out[d].lddot);
                deployments[d].tension_limit = t_bar + elastic_probe_delta(t_bar);
                return request(it_t1, YB_Y, FB_FS, false, P_ARREST_PROBE1);
            }
            case P_ARREST_PROBE1: {
                elastic_probe_restore(d, hold_saved);
                if ev.status != STATUS_OK {
                    sim_fail(FAIL_SINGULAR, it_t1, Real(0.0), ev.status);
                    return false;
                }
                let delta = elastic_probe_delta(deployments[d].tension_limit);
                let m_eff = -delta / (info_out[d].lddot - sget(d, SR_ELASTIC_PROBE_LDDOT));
                elastic_arrest(d, m_eff, it_t1);
                if sim_failed() {
                    return false;
                }
                // no impulse, nothing dissipated: the arrest sums stay as they are
                sset(d, SR_CONTAINER_EMPTY, it_t1);
                log_event(d, EV_CONTAINER_EMPTY, it_t1, sget(d, SR_E0_TENSION_C));
                pc = P_APPLY_PAYOUT;
            }
            case P_APPLY_PAYOUT: {
                let t = it_t1;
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
                let crossing = (it_due & (1u << EV_PAYOUT_START)) != 0u;
                log_payout_change(d, decide_payout(d, ev.tension_c, crossing), it_t1);
                pc = P_APPLY_DECIDED;
            }
            case P_APPLY_DECIDED: {
                // the "after" row
                return request(it_t1, YB_Y, FB_FS, true, P_APPLY_AFTER);
            }
            case P_APPLY_AFTER: {
                record_sample(d, it_t1, YB_Y, ev, false);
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

// ---- the driver's locals between dispatches ----
//
// A dispatch may stop at any evaluation boundary (loop_budget); these are all the locals an
// unfinished pass needs, saved at the end of main and restored at the start of the next.

var<private> dr_r: u32;
var<private> dr_u: u32;

fn put_r(d: u32, v: Real) {
    sset(d, SR_DRIVER + dr_r, v);
    dr_r += 1u;
}

fn get_r(d: u32) -> Real {
    let v = sget(d, SR_DRIVER + dr_r);
    dr_r += 1u;
    return v;
}

fn put_u(d: u32, v: u32) {
    su_set(d, SU_DRIVER + dr_u, v);
    dr_u += 1u;
}

fn get_u(d: u32) -> u32 {
    let v = su_get(d, SU_DRIVER + dr_u);
    dr_u += 1u;
    return v;
}

fn put_eval(d: u32, e: Eval) {
    put_u(d, e.status);
    put_u(d, e.solver);
    put_r(d, e.tension_c);
    put_r(d, e.turning);
    put_r(d, e.residual);
    put_r(d, e.release_speed);
    put_r(d, e.tip_drift);
    put_r(d, e.tip_param);
    put_r(d, e.max_t);
}

fn get_eval(d: u32) -> Eval {
    var e: Eval;
    e.status = get_u(d);
    e.solver = get_u(d);
    e.tension_c = get_r(d);
    e.turning = get_r(d);
    e.residual = get_r(d);
    e.release_speed = get_r(d);
    e.tip_drift = get_r(d);
    e.tip_param = get_r(d);
    e.max_t = get_r(d);
    return e;
}

// the same order in both
fn save_driver(d: u32) {
    dr_r = 0u;
    dr_u = 0u;
    put_u(d, pc);
    put_eval(d, ev);
    put_eval(d, it_e1);
    put_u(d, select(0u, 1u, rq_soft));
    put_u(d, rq_fail.x);
    put_u(d, rq_fail.y);
    put_r(d, it_t);
    put_r(d, it_t_stop);
    put_r(d, it_h_try);
    put_u(d, select(0u, 1u, it_landing));
    put_r(d, it_t1);
    put_r(d, it_en);
    put_r(d, it_drift);
    put_u(d, it_fired);
    put_r(d, it_fired_t0);
    put_r(d, it_fired_t1);
    put_r(d, it_fired_t2);
    put_r(d, it_fired_t3);
    put_r(d, it_fired_t4);
    put_u(d, it_kind);
    put_u(d, select(0u, 1u, it_at_breakpoint));
    put_u(d, it_time_events);
    put_u(d, it_due);
    put_r(d, m_h);
    put_u(d, m_out);
    put_u(d, m_ret);
    put_u(d, m_stage);
    put_r(d, m_result.en);
    put_r(d, m_result.drift);
    put_r(d, m_cap);
    put_u(d, select(0u, 1u, m_failed));
    put_r(d, l_ta);
    put_r(d, l_ga);
    put_r(d, l_tb);
    put_r(d, l_gb);
    put_r(d, l_tc);
    put_u(d, bitcast<u32>(l_side));
    put_u(d, l_iter);
    put_r(d, s_ta);
    put_r(d, s_tb);
    put_u(d, s_yb);
    put_u(d, s_ret);
    put_r(d, s_ts);
    put_u(d, s_b);
    put_u(d, hold_saved.x);
    put_u(d, hold_saved.y);
}

fn restore_driver(d: u32) {
    dr_r = 0u;
    dr_u = 0u;
    pc = get_u(d);
    ev = get_eval(d);
    it_e1 = get_eval(d);
    rq_soft = get_u(d) != 0u;
    rq_fail.x = get_u(d);
    rq_fail.y = get_u(d);
    it_t = get_r(d);
    it_t_stop = get_r(d);
    it_h_try = get_r(d);
    it_landing = get_u(d) != 0u;
    it_t1 = get_r(d);
    it_en = get_r(d);
    it_drift = get_r(d);
    it_fired = get_u(d);
    it_fired_t0 = get_r(d);
    it_fired_t1 = get_r(d);
    it_fired_t2 = get_r(d);
    it_fired_t3 = get_r(d);
    it_fired_t4 = get_r(d);
    it_kind = get_u(d);
    it_at_breakpoint = get_u(d) != 0u;
    it_time_events = get_u(d);
    it_due = get_u(d);
    m_h = get_r(d);
    m_out = get_u(d);
    m_ret = get_u(d);
    m_stage = get_u(d);
    m_result.en = get_r(d);
    m_result.drift = get_r(d);
    m_cap = get_r(d);
    m_failed = get_u(d) != 0u;
    l_ta = get_r(d);
    l_ga = get_r(d);
    l_tb = get_r(d);
    l_gb = get_r(d);
    l_tc = get_r(d);
    l_side = bitcast<i32>(get_u(d));
    l_iter = get_u(d);
    s_ta = get_r(d);
    s_tb = get_r(d);
    s_yb = get_u(d);
    s_ret = get_u(d);
    s_ts = get_r(d);
    s_b = get_u(d);
    hold_saved.x = get_u(d);
    hold_saved.y = get_u(d);
}

// 64 on a GPU, 1 on a CPU adapter (src/backend/gpu/simulate.rs GPU_WORKGROUP)
override WORKGROUP_SIZE: u32 = 64u;

@compute @workgroup_size(WORKGROUP_SIZE)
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
    if su_get(d, SU_RESUME) != 0u {
        restore_driver(d);
    } else if status == ST_NEW {
        pc = P_INIT;
    }
    // Passes (step attempts) are bounded by steps_per_dispatch; the estimated loop iterations
    // by loop_budget. `clean`: the loop ended by one of its own breaks, not by the
    // implementation.
    var passes = 0u;
    var spent = 0u;
    var clean = false;
    loop {
        if pc == P_TOP && (passes >= consts.steps_per_dispatch || !(sget(d, SR_T) < consts.t_end)) {
            clean = true;
            break;
        }
        let need = advance(d);
        if sim_failed() {
            clean = true;
            break;
        }
        if need {
            evaluate_request(d);
            let cost = consts.loop_cost_fixed + consts.loop_cost_per_link * deployments[d].n_links;
            spent += cost;
            if spent + cost > consts.loop_budget {
                clean = true;
                break;
            }
        } else {
            passes += 1u;
        }
    }
    if !clean {
        sim_fail(FAIL_LOOP_LIMIT, sget(d, SR_T), Real(0.0), pc);
    }
    su_set(d, SU_RESUME, 0u);
    if sim_failed() {
        su_set(d, SU_STATUS, ST_FAILED);
    } else if pc != P_TOP {
        save_driver(d);
        su_set(d, SU_RESUME, 1u);
    } else if !(sget(d, SR_T) < consts.t_end) {
        su_set(d, SU_STATUS, ST_OK);
    }

}
