// simulate.wgsl: mirrors src/simulate/ (the driver's phases, `advance` below) and the summary
// half of src/recorder.rs, one invocation per deployment. Each
// dispatch advances every unfinished deployment by at most `consts.steps_per_dispatch` step
// attempts; everything the driver needs between attempts is in the buffers, so the result does
// not depend on the chunking. The kernel defines SIMULATE: dynamics.wgsl then binds its group 1
// read_write, reads y / writes dy on the banks y_bank / dy_bank and notes the link tensions.
#import dynamics
#import integrate
#import events
#import elastic_line
#import extremes

// structs SimConstants and SimParams (the per-deployment model data evaluate() does not
// already take): generated from their Rust twins (src/backend/gpu/simulate.rs)

#import bindings_simulate

// the slots of sreal (SR_*), suint (SU_*), link_records (LR_*: link k's slot s at
// [soa(N_LR * k + s, d)]) and series (SERIES_FIELDS per sample), the status, failure and event
// codes, the tolerances: generated from src/backend/gpu/codes.rs (shader.rs generated_codes)

// bank offsets of evaluate()'s y / dy accessors, and the largest link tension it noted
var<private> y_bank: u32;
var<private> dy_bank: u32;
var<private> sim_max_t: Real;
var<private> fail_code: u32;
// the link tensions go to LR_TENSION (a sample evaluation; every evaluation where the
// extremes are located: they are the values of crate::recorder::values_of)
var<private> sim_sampling: bool;

fn sim_note_tension(t: Real) {
    if is_finite(t) {
        sim_max_t = max(sim_max_t, t);
    }
}

// the final solve's tension in link j ≥ 1 (dynamics.wgsl calls it)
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

// struct Eval: generated from its Rust twin (layout::shared_structs)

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
    link_records[soa(N_LR * k + LR_SLACK_S, d)] = Real(0.0);
    for (var e = LR_MAX; e <= LR_MIN_AFTER_EMPTY_S; e += 2u) {
        // LinkExtremes::default(): maxima −∞, minima +∞, no time
        link_records[soa(N_LR * k + e, d)] = select(REAL_MAX, -REAL_MAX, ((e - LR_MAX) & 2u) == 0u);
        link_records[soa(N_LR * k + e + 1u, d)] = Real(-1.0);
    }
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

// the length of link k in bank b (link 0: L from y; the elastic line: its segments', c Ĉ)
fn bank_link_length(d: u32, b: u32, k: u32, c: Vec3) -> Real {
    if line_active(d) {
        return line_link_length(d, b, k, c);
    }
    if k == 0u {
        return yget(b, 0u, d);
    }
    return link_length(d, k);
}

// Recorder::observe_values: one evaluation's values at t into the running extremes: the link
// tensions in slot `slot` of the link records (LR_TENSION: the evaluation just made; LR_V1:
// the step's end), the tension at Ĉ tc, the clearances (recorder.rs `clearances`)
fn observe_values(d: u32, t: Real, slot: u32, tc: Real, clear: vec2<Real>) {
    let n = deployments[d].n_links;
    if is_finite(tc) && tc > sget(d, SR_MAX_TENSION_C) {
        sset(d, SR_MAX_TENSION_C, tc);
        sset(d, SR_T_MAX_TENSION_C, t);
    }
    // the per-link peaks (link 0's tension is the tension at Ĉ); the emptying's own rows: the
    // "before" row is recorded before SR_CONTAINER_EMPTY is set, the "after" row after it, as
    // the CPU's Recorder::event sets `emptied` between them
    let emptied = sget(d, SR_CONTAINER_EMPTY) >= Real(0.0);
    for (var k = 0u; k < n; k++) {
        let tk = link_records[soa(N_LR * k + slot, d)];
        if !is_finite(tk) {
            continue;
        }
        // SummaryBuilder::observe_link_tension: the first of equal extremes kept
        let id = link_records[soa(N_LR * k + LR_ID, d)];
        if tk > sget(d, SR_MAX_TENSION) {
            sset(d, SR_MAX_TENSION, tk);
            sset(d, SR_T_MAX_TENSION, t);
            sset(d, SR_MAX_TENSION_LINK, id);
        }
        if tk < sget(d, SR_MIN_TENSION) {
            sset(d, SR_MIN_TENSION, tk);
            sset(d, SR_T_MIN_TENSION, t);
            sset(d, SR_MIN_TENSION_LINK, id);
        }
        // LinkExtremes::observe (the envelope), of the run and from the emptying on
        for (var w = 0u; w < select(1u, 2u, emptied); w++) {
            let e = N_LR * k + LR_MAX + 4u * w;
            if tk > link_records[soa(e, d)] {
                link_records[soa(e, d)] = tk;
                link_records[soa(e + 1u, d)] = t;
            }
            if tk < link_records[soa(e + 2u, d)] {
                link_records[soa(e + 2u, d)] = tk;
                link_records[soa(e + 3u, d)] = t;
            }
        }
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
    sset(d, SR_MIN_CLEAR_C, min(sget(d, SR_MIN_CLEAR_C), clear.x));
    if clear.y < REAL_MAX {
        sset(d, SR_MIN_CLEAR_P, min(sget(d, SR_MIN_CLEAR_P), clear.y));
    }
}

// recorder.rs `clearances` of the cable in bank b at t: the least distances of Ĉ and of P̄
// to the cable more than `clearance_near_field` of arc length away from each platform's
// attachment (after disconnection from C the rod Ĉ→P_0 is not cable); REAL_MAX where there is
// none (the CPU's +∞)
fn clearances(d: u32, t: Real, b: u32) -> vec2<Real> {
    let dep = deployments[d];
    let n = dep.n_links;
    let line = line_active(d);
    let near = consts.clearance_near_field;
    let c = path_eval(dep.c_path, t).pos;
    let detached_c = dep.c_mode == C_DISCONNECTED;
    // segments k ≥ first for C …
    var first = select(0u, 1u, detached_c);
    if !detached_c {
        var arc = Real(0.0);
        while first < n && arc < near {
            arc += bank_link_length(d, b, first, c);
            first += 1u;
        }
    }
    // … and k < end for P
    var end = n;
    if dep.p_connected != 0u {
        var arc = Real(0.0);
        while end > 0u && arc < near {
            end -= 1u;
            arc += bank_link_length(d, b, end, c);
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
        var bp: Vec3;
        if line {
            bp = line_link_end(d, b, k);
        } else {
            bp = a + yget3(b, i, d) * bank_link_length(d, b, k, c);
        }
        if k >= first {
            best_c = min(best_c, segment_distance(c, a, bp));
        }
        if track_tip && k >= from_p && k < end {
            best_p = min(best_p, segment_distance(release, a, bp));
        }
        a = bp;
    }
    return vec2<Real>(best_c, best_p);
}

// Recorder::sample (observe, and the series row on the output grid) at (t, bank b) whose
// evaluation e was made with sim_sampling (the link tensions are in LR_TENSION), its
// clearances `clear`
fn record_sample(d: u32, t: Real, b: u32, e: Eval, grid: bool, clear: vec2<Real>) {
    let dep = deployments[d];
    let n = dep.n_links;
    let tc = e.tension_c;
    let line = line_active(d);
    let c = path_eval(dep.c_path, t).pos;
    observe_values(d, t, LR_TENSION, tc, clear);
    if !(grid && consts.record_series != 0u) {
        return;
    }
    // the TimeseriesRow of this grid sample
    let row = SERIES_FIELDS * su_get(d, SU_NEXT_SAMPLE);
    var l0 = yget(b, 0u, d);
    if line {
        l0 = line_link_length(d, b, 0u, c);
    }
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

// ---- src/extremes.rs: the quantities of the located extremes ----
//
// The CPU logs every counted evaluation of a step attempt (Counters::log) and `candidates`
// reads of the log only each quantity's best value inside (t, t1) per sense, with its time:
// the kernel keeps those bests as the evaluations come (log_values; LR_HINT, SR_X_HINT),
// cleared at each trial step. One difference: the CPU's `locate` shares every value of
// every probe with the next candidate, whose bracket may then be made already; the kernel
// keeps a candidate's own points (its values at the step's ends and at its probes), so it
// may probe where the CPU did not. Both stop at the same tolerance on the same interpolant.
// Quantity i of n links: the link tensions i < n (senses 0 max, 1 min), then the extras
// e = i − n: the tension at Ĉ (max), the clearances to Ĉ and to P̄ (min).

fn x_senses(i: u32, n: u32) -> u32 {
    return select(1u, 2u, i < n);
}

// the sign of sense j of quantity i (extremes::senses)
fn x_sense(i: u32, j: u32, n: u32) -> Real {
    if i < n {
        return select(Real(1.0), Real(-1.0), j == 1u);
    }
    return select(Real(-1.0), Real(1.0), i == n);
}

// the place of (i, j) in the CPU's candidate order before sorting
fn x_pos(i: u32, j: u32, n: u32) -> u32 {
    if i < n {
        return 2u * i + j;
    }
    return 2u * n + (i - n);
}

// a signed value as the CPU's `val` takes it: not finite (NaN, none) is below everything
fn x_signed(x: Real) -> Real {
    return select(-REAL_MAX, x, is_finite(x) && abs(x) < REAL_MAX);
}

// quantity i at the step's start (LR_V0, SR_X_V0) or end (LR_V1, SR_X_V1)
fn x_value(d: u32, i: u32, n: u32, slot: u32, sr: u32) -> Real {
    if i < n {
        return link_records[soa(N_LR * i + slot, d)];
    }
    return sget(d, sr + i - n);
}

// (value signed by the sense, time) of the best hint
fn x_hint(d: u32, i: u32, j: u32, n: u32) -> vec2<Real> {
    if i < n {
        return vec2<Real>(link_records[soa(N_LR * i + LR_HINT + 2u * j, d)], link_records[soa(N_LR * i + LR_HINT + 2u * j + 1u, d)]);
    }
    let e = i - n;
    return vec2<Real>(sget(d, SR_X_HINT + 2u * e), sget(d, SR_X_HINT + 2u * e + 1u));
}

fn x_set_hint(d: u32, i: u32, j: u32, n: u32, h: vec2<Real>) {
    if i < n {
        link_records[soa(N_LR * i + LR_HINT + 2u * j, d)] = h.x;
        link_records[soa(N_LR * i + LR_HINT + 2u * j + 1u, d)] = h.y;
    } else {
        let e = i - n;
        sset(d, SR_X_HINT + 2u * e, h.x);
        sset(d, SR_X_HINT + 2u * e + 1u, h.y);
    }
}

fn x_cand(d: u32, i: u32, j: u32, n: u32) -> Real {
    if i < n {
        return link_records[soa(N_LR * i + LR_CAND + j, d)];
    }
    return sget(d, SR_X_CAND + i - n);
}

fn x_set_cand(d: u32, i: u32, j: u32, n: u32, c: Real) {
    if i < n {
        link_records[soa(N_LR * i + LR_CAND + j, d)] = c;
    } else {
        sset(d, SR_X_CAND + i - n, c);
    }
}

// Recorder::running: what an interior value must pass to change a recorded number (signed):
// a link's maximum of the window (the run, or from the emptying on), the run's least tension
// for any link's minimum, the tension at Ĉ's maximum, the clearances' minima
fn x_running(d: u32, i: u32, j: u32, n: u32) -> Real {
    if i < n && j == 1u {
        return -sget(d, SR_MIN_TENSION);
    }
    if i < n {
        // LinkExtremes::running: the envelope's maximum of the window
        if sget(d, SR_CONTAINER_EMPTY) >= Real(0.0) {
            return link_records[soa(N_LR * i + LR_MAX_AFTER_EMPTY, d)];
        }
        return link_records[soa(N_LR * i + LR_MAX, d)];
    }
    if i == n {
        return sget(d, SR_MAX_TENSION_C);
    }
    if i == n + 1u {
        return -sget(d, SR_MIN_CLEAR_C);
    }
    return -sget(d, SR_MIN_CLEAR_P);
}

// extremes_of_step's value_tol: rtol of the quantity's size at the step's ends (tensions: at
// least of T̄) + atol
fn x_value_tol(d: u32, i: u32, n: u32) -> Real {
    let a = x_value(d, i, n, LR_V0, SR_X_V0);
    let b = x_value(d, i, n, LR_V1, SR_X_V1);
    var ends = Real(0.0);
    if is_finite(a) && abs(a) < REAL_MAX {
        ends = abs(a);
    }
    if is_finite(b) && abs(b) < REAL_MAX {
        ends = max(ends, abs(b));
    }
    if i <= n {
        ends = max(ends, abs(deployments[d].tension_limit));
    }
    return consts.rtol * ends + consts.atol;
}

// a candidate's point p: (time, signed value)
fn x_point(d: u32, p: u32) -> vec2<Real> {
    return vec2<Real>(sget(d, SR_X_POINTS + 2u * p), sget(d, SR_X_POINTS + 2u * p + 1u));
}

fn x_set_point(d: u32, p: u32, v: vec2<Real>) {
    sset(d, SR_X_POINTS + 2u * p, v.x);
    sset(d, SR_X_POINTS + 2u * p + 1u, v.y);
}

// Counters::log.clear(), for the hints at or after t_from (all of them: t_from < 0)
fn clear_hints(d: u32, t_from: Real) {
    if consts.locate_extremes == 0u {
        return;
    }
    let n = deployments[d].n_links;
    for (var i = 0u; i < n + EXTRA_VALUES; i++) {
        for (var j = 0u; j < x_senses(i, n); j++) {
            if x_hint(d, i, j, n).y >= t_from {
                x_set_hint(d, i, j, n, vec2<Real>(-REAL_MAX, Real(-1.0)));
            }
        }
    }
}

// Counters::log.push of the evaluation just made at t inside (t, x_end) (values_of: its link
// tensions in LR_TENSION, tc, the clearances cl), kept as each quantity's best per sense
// (`candidates`' bests: the first of equal ones, finite values only)
fn log_values(d: u32, t: Real, tc: Real, cl: vec2<Real>) {
    let n = deployments[d].n_links;
    for (var k = 0u; k < n; k++) {
        let x = link_records[soa(N_LR * k + LR_TENSION, d)];
        if !is_finite(x) {
            continue;
        }
        if x > link_records[soa(N_LR * k + LR_HINT, d)] {
            link_records[soa(N_LR * k + LR_HINT, d)] = x;
            link_records[soa(N_LR * k + LR_HINT + 1u, d)] = t;
        }
        if -x > link_records[soa(N_LR * k + LR_HINT + 2u, d)] {
            link_records[soa(N_LR * k + LR_HINT + 2u, d)] = -x;
            link_records[soa(N_LR * k + LR_HINT + 3u, d)] = t;
        }
    }
    var extra = array<Real, EXTRA_VALUES>(tc, -cl.x, -cl.y);
    for (var e = 0u; e < EXTRA_VALUES; e++) {
        let x = extra[e];
        if is_finite(x) && abs(x) < REAL_MAX && x > sget(d, SR_X_HINT + 2u * e) {
            sset(d, SR_X_HINT + 2u * e, x);
            sset(d, SR_X_HINT + 2u * e + 1u, t);
        }
    }
}

// values_of of the evaluation just made (its link tensions in LR_TENSION, the tension at Ĉ
// tc) kept in link slot `slot` and at `sr`: the step's start (Sim::values0: LR_V0, SR_X_V0)
// or end (DriverState::values1: LR_V1, SR_X_V1); the clearances there are taken from the
// banks when the step's extremes are located (sim_locate_extremes)
fn note_values(d: u32, tc: Real, slot: u32, sr: u32) {
    if consts.locate_extremes == 0u {
        return;
    }
    for (var k = 0u; k < deployments[d].n_links; k++) {
        link_records[soa(N_LR * k + slot, d)] = link_records[soa(N_LR * k + LR_TENSION, d)];
    }
    sset(d, sr, tc);
}

// ---- src/simulate/ ----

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
// The CPU driver's phase machine (src/simulate/phase.rs), transliterated: the CPU phase
// `Sim::x` is the function `sim_x` here, run by `advance`'s `case P_X` (the codes generated
// from `Phase::ALL`, src/backend/gpu/codes.rs kernel_phases). Mesa (and GPU compilers
// generally) inline every function, so each call site of evaluate() would be a full copy of
// the chain solvers: the kernel has one, in `main`. A phase that needs an evaluation fills
// the request, names its continuation (`P_X_GOT`: the evaluation came back; `P_X_DONE`: an
// integrator step it started is over; `P_MERSON_STAGE`, `P_TSIT5_STAGE`: that step's stages,
// the CPU's Sim::step / Sim::sub_step) and returns EVALUATE; `advance` then returns to `main`,
// which evaluates and calls it again. One pass of the CPU's loop ends at P_TRIAL_STEP
// (END_PASS), where a dispatch may end with everything the driver needs in the buffers; one
// stopped at an evaluation boundary (loop_budget) saves DriverState.

// the evaluation request (consumed by `evaluate_request` within the dispatch that makes it)
var<private> rq_t: Real;
var<private> rq_yb: u32;
var<private> rq_fb: u32;
var<private> rq_counted: bool;
// no evaluation: a phase of a loop that makes none yields, so that a dispatch may end between
// its iterations (request_none)
var<private> rq_none: bool;

// Everything the driver needs between two evaluations, so everything a dispatch that stops
// at an evaluation boundary (loop_budget) leaves for the next: restored whole from
// `driver[d]` at the start of `main`, saved whole at its end. Its host twin, with the layout
// checked member by member against this declaration, is src/backend/gpu/driver.rs
// `DriverState` (host-shareable: the flags are u32, as bool is not).
// struct DriverState: generated from its Rust twin (layout::shared_structs)

var<private> dr: DriverState;

fn fired_t(k: u32) -> Real {
    switch k {
        case 0u: {
            return dr.fired_t0;
        }
        case 1u: {
            return dr.fired_t1;
        }
        case 2u: {
            return dr.fired_t2;
        }
        case 3u: {
            return dr.fired_t3;
        }
        default: {
            return dr.fired_t4;
        }
    }
}

fn set_fired_t(k: u32, v: Real) {
    switch k {
        case 0u: {
            dr.fired_t0 = v;
        }
        case 1u: {
            dr.fired_t1 = v;
        }
        case 2u: {
            dr.fired_t2 = v;
        }
        case 3u: {
            dr.fired_t3 = v;
        }
        default: {
            dr.fired_t4 = v;
        }
    }
}
// the located time of state event k on the step, or −1 (PhaseRecord::fired)
fn fired_or_none(k: u32) -> Real {
    if (dr.fired & (1u << k)) != 0u {
        return fired_t(k);
    }
    return Real(-1.0);
}

// Sim::phase_record (src/simulate/trace.rs): with consts.trace_capacity, the driver's record
// at the entry of phase `code` (one of Phase::ALL), TRACE_FIELDS reals at the TR_* slots, for
// the tests that compare the two drivers phase by phase; records beyond the capacity are
// counted, not kept. No loop: llvmpipe's hang guard counts every loop iteration.
fn trace_phase(d: u32, code: u32) {
    let k = su_get(d, SU_TRACE_N);
    su_set(d, SU_TRACE_N, k + 1u);
    if k >= consts.trace_capacity {
        return;
    }
    let base = (d * consts.trace_capacity + k) * TRACE_FIELDS;
    phase_trace[base + TR_PHASE] = Real(code);
    phase_trace[base + TR_T] = sget(d, SR_T);
    phase_trace[base + TR_H] = sget(d, SR_H);
    phase_trace[base + TR_STEPS] = Real(su_get(d, SU_STEPS));
    phase_trace[base + TR_REJECTED] = Real(su_get(d, SU_REJECTED));
    phase_trace[base + TR_N_LINKS] = Real(deployments[d].n_links);
    phase_trace[base + TR_C_MODE] = Real(deployments[d].c_mode);
    phase_trace[base + TR_PAYOUT_COMMITTED] = sget(d, SR_PAYOUT_COMMITTED);
    phase_trace[base + TR_EVENTS] = Real(su_get(d, SU_EVENTS));
    phase_trace[base + TR_T1] = dr.t1;
    phase_trace[base + TR_H_TRY] = dr.h_try;
    phase_trace[base + TR_T_STOP] = dr.t_stop;
    phase_trace[base + TR_LANDING] = Real(dr.landing);
    phase_trace[base + TR_EN] = dr.en;
    phase_trace[base + TR_DRIFT] = dr.drift;
    phase_trace[base + TR_KIND] = Real(dr.kind);
    phase_trace[base + TR_FIRED_T] = fired_or_none(0u);
    phase_trace[base + TR_FIRED_T + 1u] = fired_or_none(1u);
    phase_trace[base + TR_FIRED_T + 2u] = fired_or_none(2u);
    phase_trace[base + TR_FIRED_T + 3u] = fired_or_none(3u);
    phase_trace[base + TR_FIRED_T + 4u] = fired_or_none(4u);
    phase_trace[base + TR_DUE] = Real(dr.due);
    phase_trace[base + TR_TIME_EVENTS] = Real(dr.time_events);
    phase_trace[base + TR_AT_BREAKPOINT] = Real(dr.at_breakpoint);
    phase_trace[base + TR_E1_TENSION_C] = dr.e1.tension_c;
}

// dr.e1 = dr.ev, field by field: llvmpipe miscompiles a whole-struct copy between private
// variables in divergent control flow (it stores into the inactive lanes too; measured:
// deployments that ran alone agreed with the CPU, the same ones side by side did not)
fn keep_e1() {
    dr.e1.status = dr.ev.status;
    dr.e1.solver = dr.ev.solver;
    dr.e1.tension_c = dr.ev.tension_c;
    dr.e1.turning = dr.ev.turning;
    dr.e1.residual = dr.ev.residual;
    dr.e1.release_speed = dr.ev.release_speed;
    dr.e1.tip_drift = dr.ev.tip_drift;
    dr.e1.tip_param = dr.ev.tip_param;
    dr.e1.max_t = dr.ev.max_t;
}

fn request(t: Real, yb: u32, fb: u32, counted: bool, next: u32) -> u32 {
    rq_none = false;
    rq_t = t;
    rq_yb = yb;
    rq_fb = fb;
    rq_counted = counted;
    dr.rq_soft = 0u;
    dr.pc = next;
    return EVALUATE;
}

fn request_none(next: u32) -> u32 {
    rq_none = true;
    dr.pc = next;
    return EVALUATE;
}

fn request_soft(t: Real, yb: u32, fb: u32, next: u32) -> u32 {
    request(t, yb, fb, true, next);
    dr.rq_soft = 1u;
    dr.rq_fail = vec2<u32>(FAIL_NONE, 0u);
    return EVALUATE;
}

// the single call site of evaluate(): eval_counted (or the uncounted holding probe)
fn evaluate_request(d: u32) {
    y_bank = rq_yb * bank_slots();
    dy_bank = rq_fb * bank_slots();
    deployments[d].t = rq_t;
    sim_max_t = Real(0.0);
    // (and the rigid solve that starts the elastic line: its link tensions)
    sim_sampling = consts.locate_extremes != 0u || dr.pc == P_RECORD_SAMPLES_GOT || dr.pc == P_APPLY_EVENTS_GOT || dr.pc == P_AFTER_EVENTS_GOT || dr.pc == P_LINE_START_GOT;
    evaluate(d);
    let i = info_out[d];
    if sim_sampling && !line_active(d) {
        // the rigid chain's link 0 carries the tension at Ĉ (values_of)
        link_records[soa(LR_TENSION, d)] = i.tension_c;
    }
    dr.ev.status = i.status;
    dr.ev.solver = i.solver;
    dr.ev.tension_c = i.tension_c;
    dr.ev.turning = i.turning;
    dr.ev.residual = i.residual;
    dr.ev.release_speed = i.release_speed;
    dr.ev.tip_drift = i.tip_drift;
    dr.ev.tip_param = i.tip_param;
    sim_note_tension(i.tension_c);
    dr.ev.max_t = sim_max_t;
    if !rq_counted {
        return;
    }
    // eval_counted
    var fail = vec2<u32>(FAIL_NONE, 0u);
    if dr.ev.status != STATUS_OK {
        fail = vec2<u32>(FAIL_SINGULAR, dr.ev.status);
    } else {
        su_inc(d, SU_RHS_EVALS);
        if dr.ev.solver == USED_THREE_PASS {
            su_inc(d, SU_THREE_PASS);
        } else if dr.ev.solver == USED_STABLE {
            su_inc(d, SU_STABLE);
        }
        sset(d, SR_MAX_TURNING, max(sget(d, SR_MAX_TURNING), dr.ev.turning));
        sset(d, SR_MAX_RESIDUAL, max(sget(d, SR_MAX_RESIDUAL), dr.ev.residual));
        if deployments[d].solver == SOLVER_THREE_PASS && dr.ev.residual > THREE_PASS_FAIL_RESIDUAL {
            fail = vec2<u32>(FAIL_THREE_PASS, 0u);
        }
    }
    if fail.x == FAIL_NONE {
        observe_evaluation(d);
        return;
    }
    if dr.rq_soft != 0u {
        dr.rq_fail = fail;
    } else {
        sim_fail(fail.x, rq_t, dr.ev.residual, fail.y);
    }
}

// values_of of a counted evaluation just made, at its one call site (Mesa inlines every call:
// one copy of the clearances' loops): the hints of located extremes (Counters::log: every
// counted evaluation but their probes), and the observation of a sample, an event's row or
// a probe (Recorder::sample, Recorder::observe_values)
fn observe_evaluation(d: u32) {
    let sample = dr.pc == P_RECORD_SAMPLES_GOT || dr.pc == P_APPLY_EVENTS_GOT || dr.pc == P_AFTER_EVENTS_GOT || dr.pc == P_LOCATE_EXTREMES_GOT;
    let log = consts.locate_extremes != 0u && dr.pc != P_LOCATE_EXTREMES_GOT && rq_t > dr.t && rq_t < dr.x_end;
    if !sample && !log {
        return;
    }
    let clear = clearances(d, rq_t, rq_yb);
    if log {
        log_values(d, rq_t, dr.ev.tension_c, clear);
    }
    if sample {
        record_sample(d, rq_t, rq_yb, dr.ev, dr.pc == P_RECORD_SAMPLES_GOT, clear);
    }
    // a probe's clearance, for its continuation (a dispatch may end between the two)
    dr.x_clear = select(clear.y, clear.x, dr.x_i == deployments[d].n_links + 1u);
}

// a soft failure that fails the run after all (the step size would underflow)
fn fail_soft(t: Real) {
    sim_fail(dr.rq_fail.x, t, dr.ev.residual, dr.rq_fail.y);
}

// the integrator of the deployment running (fail_d): the batch's, Merson's one-step path
// once the elastic line runs (src/simulate/apply.rs: its explicit scheme has no FSAL)
fn is_tsit5() -> bool {
    return consts.integrator == INTEGRATOR_TSIT5 && !line_active(fail_d);
}

// A step of the batch's integrator of size h from (t, YB_Y, FB_F0) into bank `out`, then phase
// `ret`; its stages at most at time cap. Tsitouras into YB_YC is an exact sub-step of event
// location (Sim::sub_step: k2…k6 in the other stage set, no k7, remembered as Sim::sub_end),
// else a whole step (Sim::step: k2…k7 in the current set).
fn start_step(h: Real, out: u32, ret: u32, cap: Real) {
    dr.m_h = h;
    dr.m_out = out;
    dr.m_ret = ret;
    dr.m_cap = cap;
    dr.m_failed = 0u;
    dr.m_stage = 2u;
    if line_active(fail_d) {
        // the elastic line: its explicit scheme (Sim::step, explicit_step)
        dr.m_stage = 0u;
        dr.pc = P_EXPLICIT_STAGE;
    } else if is_tsit5() {
        if out == YB_YC {
            dr.sub_valid = 0u;
        }
        dr.pc = P_TSIT5_STAGE;
    } else {
        dr.pc = P_MERSON_STAGE;
    }
}

// the stage set the Tsitouras step in progress writes
fn ts5_step_set() -> u32 {
    return select(dr.ts_cur, 1u - dr.ts_cur, dr.m_out == YB_YC);
}

// the state event being located has happened at tk (Sim::scan_events pushes it)
fn located(tk: Real) {
    set_fired_t(dr.kind, tk);
    dr.fired |= 1u << dr.kind;
    dr.kind += 1u;
    dr.pc = P_SCAN_EVENTS;
}

// one Illinois update of the bracket [l_ta, l_tb] with g(l_tc) = gc (Sim::locate_on_steps' loop body)
fn illinois_update(gc: Real) {
    if gc >= Real(0.0) {
        dr.l_tb = dr.l_tc;
        dr.l_gb = gc;
        if dr.l_side == 1 {
            dr.l_ga *= Real(0.5);
        }
        dr.l_side = 1;
    } else {
        dr.l_ta = dr.l_tc;
        dr.l_ga = gc;
        if dr.l_side == -1 {
            dr.l_gb *= Real(0.5);
        }
        dr.l_side = -1;
    }
    dr.l_iter += 1u;
}

// src/simulate/bracket.rs Bracket::trial (the same name): the next Illinois point in [l_ta, l_tb], the
// secant root (bisection when it is not in the bracket or after 40 iterations), kept
// LOCATE_MARGIN·tol inside both ends (a secant on the root to rounding would leave the
// bracket to bisection); bisection where that sits on an end (the
// margin below the rounding of t). Both locates use it, on exact sub-steps and on the dense
// output, as the CPU's `locate` and `locate_on_dense` do.
fn bracket_trial() -> Real {
    var tc = dr.l_tb - dr.l_gb * (dr.l_tb - dr.l_ta) / (dr.l_gb - dr.l_ga);
    if !(tc >= dr.l_ta && tc <= dr.l_tb) || dr.l_iter >= 40u {
        tc = Real(0.5) * (dr.l_ta + dr.l_tb);
    }
    let margin = LOCATE_MARGIN * consts.event_tol;
    tc = min(max(tc, dr.l_ta + margin), dr.l_tb - margin);
    if !(tc > dr.l_ta && tc < dr.l_tb) {
        tc = Real(0.5) * (dr.l_ta + dr.l_tb);
    }
    return tc;
}

// `entry`: P_RECORD_SAMPLES where the pass enters the phase, P_RECORD_SAMPLES_NEXT where
// another phase records (Sim::start: the samples at t ≤ 0)
fn start_samples(ta: Real, tb: Real, yb: u32, ret: u32, entry: u32) {
    dr.s_ta = ta;
    dr.s_tb = tb;
    dr.s_yb = yb;
    dr.s_ret = ret;
    dr.pc = entry;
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

// Sim::next_step_size: the end of a pass, the next step size from the pass's error norm; a
// step shortened to land on a breakpoint says nothing about the step size after it
fn sim_next_step_size(d: u32) -> u32 {
    // a phase of the CPU's machine that the kernel runs inline, from accept and after_events
    if consts.trace_capacity != 0u {
        trace_phase(d, P_NEXT_STEP_SIZE);
    }
    let h_next = max(dr.h_try * step_factor(dr.en), consts.min_step);
    if dr.landing != 0u {
        sset(d, SR_H, max(h_next, min(sget(d, SR_H), consts.max_step)));
    } else {
        sset(d, SR_H, h_next);
    }
    if line_active(d) {
        // the elastic line's explicit scheme: one step is at most its stable step
        sset(d, SR_H, min(sget(d, SR_H), sget(d, SR_LINE_STABLE_STEP)));
    }
    dr.pc = P_TRIAL_STEP;
    return END_PASS;
}

// Sim::run's rejection of a trial step with the new step size h_new
fn reject_trial(d: u32, h_new: Real) -> u32 {
    su_inc(d, SU_REJECTED);
    sset(d, SR_H, h_new);
    dr.pc = P_TRIAL_STEP;
    return END_PASS;
}

// what a phase function asks of `advance`: run the phase now in dr.pc, return to `main` for
// the evaluation requested, or end the pass (next_step_size, a rejected trial step, a failure)
const NEXT_PHASE: u32 = 0u;
const EVALUATE: u32 = 1u;
const END_PASS: u32 = 2u;

// Sim::start: before the first step
fn sim_start(d: u32) -> u32 {
    deployments[d].t = Real(0.0);
    sset(d, SR_T, Real(0.0));
    sset(d, SR_PAYOUT_START, Real(-1.0));
    sset(d, SR_CONTAINER_EMPTY, Real(-1.0));
    sset(d, SR_MAX_TENSION_AFTER_EMPTY, Real(-1.0));
    sset(d, SR_MIN_CLEAR_C, REAL_MAX);
    sset(d, SR_MIN_CLEAR_P, REAL_MAX);
    sset(d, SR_T_MAX_TENSION, Real(-1.0));
    sset(d, SR_MAX_TENSION_LINK, Real(-1.0));
    sset(d, SR_MIN_TENSION, REAL_MAX);
    sset(d, SR_T_MIN_TENSION, Real(-1.0));
    sset(d, SR_MIN_TENSION_LINK, Real(-1.0));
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
        dr.hold_saved = holding_probe(d);
        return request(Real(0.0), YB_YC, FB_FS, false, P_START_HOLD_GOT);
    }
    return request(Real(0.0), YB_Y, FB_F0, true, P_START_F0_GOT);
}

fn sim_start_hold_got(d: u32) -> u32 {
    holding_restore(d, dr.hold_saved);
    if dr.ev.status != STATUS_OK {
        sim_fail(FAIL_SINGULAR, Real(0.0), Real(0.0), dr.ev.status);
        return END_PASS;
    }
    log_payout_change(d, decide_payout(d, dr.ev.tension_c, false), Real(0.0));
    return request(Real(0.0), YB_Y, FB_F0, true, P_START_F0_GOT);
}

fn sim_start_f0_got(d: u32) -> u32 {
    sset(d, SR_E0_TENSION_C, dr.ev.tension_c);
    note_values(d, dr.ev.tension_c, LR_V0, SR_X_V0);
    // record_samples(−1, y, f0, 0, y, f0): the samples at t ≤ 0 are y itself
    start_samples(Real(-1.0), Real(0.0), YB_Y, P_START_DONE, P_RECORD_SAMPLES_NEXT);
    return NEXT_PHASE;
}

fn sim_start_done(d: u32) -> u32 {
    sset(d, SR_H, min(consts.initial_step, consts.max_step));
    su_set(d, SU_STATUS, ST_RUNNING);
    dr.pc = P_TRIAL_STEP;
    return END_PASS;
}

// Sim::trial_step: from (t, y) to t1, landing on the next breakpoint in reach
fn sim_trial_step(d: u32) -> u32 {
    let t = sget(d, SR_T);
    dr.t = t;
    if su_get(d, SU_STEPS) + su_get(d, SU_REJECTED) >= consts.max_steps {
        sim_fail(FAIL_MAX_STEPS, t, Real(0.0), 0u);
        return END_PASS;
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
    dr.t_stop = t_stop;
    dr.h_try = min(sget(d, SR_H), consts.max_step);
    dr.landing = select(0u, 1u, t + dr.h_try >= t_stop - Real(1e-12) * (Real(1.0) + abs(t_stop)));
    var cap = REAL_MAX;
    if dr.landing != 0u {
        dr.h_try = t_stop - t;
        cap = t_stop - abs(t_stop) * Real(4.0) * REAL_EPSILON;
    }
    // a sub-step of an earlier pass is never the final step onto an event
    dr.sub_valid = 0u;
    // Counters::log.clear(): the hints of this step's evaluations inside (t, t + h)
    dr.x_end = t + dr.h_try;
    if dr.landing != 0u {
        dr.x_end = t_stop;
    }
    clear_hints(d, Real(-1.0));
    start_step(dr.h_try, YB_Y1, P_TRIAL_STEP_DONE, cap);
    return NEXT_PHASE;
}

// Sim::step: a Merson stage (integrate.wgsl)
fn sim_merson_stage(d: u32) -> u32 {
    merson_stage_arg(d, dr.m_h, dr.m_stage);
    let ts = min(dr.t + merson_stage_dt(dr.m_h, dr.m_stage), dr.m_cap);
    let bank = merson_stage_bank(dr.m_stage);
    // only the trial step's stages are soft (Sim::run); located sub-steps are not
    if dr.m_ret == P_TRIAL_STEP_DONE {
        return request_soft(ts, YB_TMP, bank, P_MERSON_STAGE_GOT);
    }
    return request(ts, YB_TMP, bank, true, P_MERSON_STAGE_GOT);
}

fn sim_merson_stage_got(d: u32) -> u32 {
    if dr.rq_soft != 0u && dr.rq_fail.x != FAIL_NONE {
        dr.m_failed = 1u;
        dr.pc = dr.m_ret;
    } else if dr.m_stage < 5u {
        dr.m_stage += 1u;
        dr.pc = P_MERSON_STAGE;
    } else {
        let r = merson_finish(d, dr.m_h, dr.m_out);
        dr.m_en = r.en;
        dr.m_drift = r.drift;
        dr.pc = dr.m_ret;
    }
    return NEXT_PHASE;
}

// Sim::step / Sim::sub_step: a Tsitouras stage (integrate.wgsl); k7's argument is
// the projected solution in m_out
fn sim_tsit5_stage(d: u32) -> u32 {
    let ks = ts5_step_set();
    let st = dr.m_stage;
    var yb = dr.m_out;
    if st <= 6u {
        ts5_stage_arg(d, dr.m_h, ks, st);
        yb = YB_TMP;
    }
    let ts = min(ts5_stage_time(dr.t, dr.m_h, st), dr.m_cap);
    // only the trial step's stages are soft (Sim::trial_step)
    if dr.m_ret == P_TRIAL_STEP_DONE {
        return request_soft(ts, yb, ts5_bank(ks, st), P_TSIT5_STAGE_GOT);
    }
    return request(ts, yb, ts5_bank(ks, st), true, P_TSIT5_STAGE_GOT);
}

fn sim_tsit5_stage_got(d: u32) -> u32 {
    if dr.rq_soft != 0u && dr.rq_fail.x != FAIL_NONE {
        dr.m_failed = 1u;
        dr.pc = dr.m_ret;
    } else if dr.m_stage < 6u {
        dr.m_stage += 1u;
        dr.pc = P_TSIT5_STAGE;
    } else if dr.m_stage == 6u {
        dr.m_drift = ts5_solution(d, dr.m_h, ts5_step_set(), dr.m_out);
        if dr.m_out == YB_YC {
            // Sim::sub_step: the state only, remembered for Sim::step_onto
            dr.sub_valid = 1u;
            dr.sub_tc = dr.l_tc;
            dr.sub_drift = dr.m_drift;
            dr.pc = dr.m_ret;
        } else {
            dr.m_stage = 7u;
            dr.pc = P_TSIT5_STAGE;
        }
    } else {
        // tsit5_finish: k7 = f(t + h, y1) is in; the trial step's error norm
        if dr.m_ret == P_TRIAL_STEP_DONE {
            dr.m_en = ts5_error_norm(d, dr.m_h, ts5_step_set(), dr.m_out);
        }
        dr.ts_h = dr.m_h;
        dr.pc = dr.m_ret;
    }
    return NEXT_PHASE;
}

// Sim::step on the elastic line: explicit_step's sub-step m_stage (kick–drift with its
// derivative: f0, then the evaluation of the sub-step before, in FB_K3), the tip held after
// each; a trial step's sub-step evaluations are soft (Sim::trial_step)
fn sim_explicit_stage(d: u32) -> u32 {
    let h = dr.m_h;
    let subs = line_sub_steps(h, sget(d, SR_LINE_STABLE_STEP));
    let i = dr.m_stage;
    var fb = FB_K3;
    if i == 0u {
        copy_ybank(YB_Y, dr.m_out, d);
        fb = FB_F0;
    }
    line_kick_drift(d, h / Real(subs), dr.m_out, fb);
    var t_next = dr.t + h;
    if i + 1u < subs {
        t_next = dr.t + h * Real(i + 1u) / Real(subs);
    }
    hold_tip(d, t_next, dr.m_out);
    if i + 1u < subs {
        dr.m_stage = i + 1u;
        let ts = min(t_next, dr.m_cap);
        if dr.m_ret == P_TRIAL_STEP_DONE {
            return request_soft(ts, dr.m_out, FB_K3, P_EXPLICIT_STAGE_GOT);
        }
        return request(ts, dr.m_out, FB_K3, true, P_EXPLICIT_STAGE_GOT);
    }
    dr.m_en = line_error_norm(d, h, dr.m_out);
    dr.m_drift = Real(0.0);
    dr.pc = dr.m_ret;
    return NEXT_PHASE;
}

fn sim_explicit_stage_got(d: u32) -> u32 {
    if dr.rq_soft != 0u && dr.rq_fail.x != FAIL_NONE {
        dr.m_failed = 1u;
        dr.pc = dr.m_ret;
    } else {
        dr.pc = P_EXPLICIT_STAGE;
    }
    return NEXT_PHASE;
}

fn sim_trial_step_done(d: u32) -> u32 {
    // a trial step whose stages hit a singular configuration is rejected like an
    // inaccurate one; the run fails only if the step size underflows
    if dr.m_failed != 0u {
        if dr.h_try * Real(0.25) < consts.min_step {
            fail_soft(dr.t);
            return END_PASS;
        }
        return reject_trial(d, dr.h_try * Real(0.25));
    }
    dr.en = dr.m_en;
    dr.drift = dr.m_drift;
    let en = dr.en;
    if en > Real(1.0) {
        let h_new = dr.h_try * step_factor(en);
        if h_new < consts.min_step {
            sim_fail(FAIL_UNDERFLOW, dr.t, h_new, 0u);
        }
        return reject_trial(d, h_new);
    }
    dr.t1 = dr.t + dr.h_try;
    if dr.landing != 0u {
        dr.t1 = dr.t_stop;
    }
    // Tsitouras' last stage is f(t1, y1) (FSAL), except on a breakpoint, where the
    // stages saw the piece left of it and the next step needs the right one
    if is_tsit5() && dr.landing == 0u {
        dr.f1_bank = ts5_bank(dr.ts_cur, 7u);
        // dr.ev is still k7's evaluation
        keep_e1();
        note_values(d, dr.e1.tension_c, LR_V1, SR_X_V1);
        dr.fired = 0u;
        dr.kind = 0u;
        dr.pc = P_SCAN_EVENTS;
    } else {
        dr.f1_bank = FB_F1;
        return request_soft(dr.t1, YB_Y1, FB_F1, P_TRIAL_STEP_GOT);
    }
    return NEXT_PHASE;
}

fn sim_trial_step_got(d: u32) -> u32 {
    if dr.rq_fail.x != FAIL_NONE {
        if dr.h_try * Real(0.25) < consts.min_step {
            fail_soft(dr.t1);
            return END_PASS;
        }
        return reject_trial(d, dr.h_try * Real(0.25));
    }
    keep_e1();
    note_values(d, dr.e1.tension_c, LR_V1, SR_X_V1);
    dr.fired = 0u;
    dr.kind = 0u;
    dr.pc = P_SCAN_EVENTS;
    return NEXT_PHASE;
}

// Sim::scan_events: the state events crossing zero upwards in (t, t1]
fn sim_scan_events(d: u32) -> u32 {
    var found = false;
    loop {
        if dr.kind >= N_STATE_EVENTS {
            break;
        }
        if is_active(d, dr.kind) {
            // g at the pass's two ends from one call site: lavapipe inlines every call, and
            // each site of event_function is another copy of the trajectories and the tip in
            // its compile (whose time grows faster than the kernel's size)
            var g0 = Real(0.0);
            var g1 = Real(0.0);
            for (var end = 0u; end < 2u; end += 1u) {
                let at_t1 = end == 1u;
                let g = event_function(d, dr.kind, select(dr.t, dr.t1, at_t1), select(YB_Y, YB_Y1, at_t1), select(sget(d, SR_E0_TENSION_C), dr.e1.tension_c, at_t1));
                if at_t1 {
                    g1 = g;
                } else {
                    g0 = g;
                }
            }
            if g0 < Real(0.0) && g1 >= Real(0.0) {
                dr.g0 = g0;
                dr.g1 = g1;
                dr.l_ta = dr.t;
                dr.l_ga = g0;
                dr.l_tb = dr.t1;
                dr.l_gb = g1;
                dr.l_side = 0;
                dr.l_iter = 0u;
                found = true;
                break;
            }
        }
        dr.kind += 1u;
    }
    if found && is_tsit5() {
        dr.pc = P_LOCATE_DENSE;
    } else if found {
        dr.pc = P_LOCATE;
    } else {
        dr.pc = P_STEP_TO_EVENT;
    }
    return NEXT_PHASE;
}

// Sim::locate (Sim::locate_on_steps): Illinois iterations, each on an exact sub-step from (t, y) (Merson's,
// or Tsitouras' k2…k6 when locate_dense falls back to it)
fn sim_locate(d: u32) -> u32 {
    if dr.l_iter >= 200u || dr.l_tb - dr.l_ta <= consts.event_tol {
        if dr.l_tb - dr.l_ta > consts.event_tol {
            sim_fail(FAIL_LOCATE, dr.l_ta, dr.l_tb, dr.kind);
            return END_PASS;
        }
        located(dr.l_tb);
    } else {
        dr.l_tc = bracket_trial();
        start_step(dr.l_tc - dr.t, YB_YC, P_LOCATE_STEP_DONE, REAL_MAX);
    }
    return NEXT_PHASE;
}

fn sim_locate_step_done(d: u32) -> u32 {
    if dr.kind == EV_PAYOUT_START {
        return request(dr.l_tc, YB_YC, FB_FS, true, P_LOCATE_GOT);
    }
    dr.ev.tension_c = Real(0.0);
    dr.pc = P_LOCATE_GOT;
    return NEXT_PHASE;
}

fn sim_locate_got(d: u32, gc: Real) -> u32 {
    illinois_update(gc);
    dr.pc = P_LOCATE_NEXT;
    return NEXT_PHASE;
}

// Sim::locate_dense (Sim::locate_on_dense, then Sim::locate_exact): Illinois on the trial step's dense output (no sub-steps)
fn sim_locate_dense(d: u32) -> u32 {
    if dr.l_iter >= 200u || dr.l_tb - dr.l_ta <= consts.event_tol {
        // Sim::locate_exact: the bracket's slope (else the step's), then exact
        // sub-steps from the bracket's right end
        if dr.l_gb > dr.l_ga && dr.l_tb > dr.l_ta {
            dr.l_slope = (dr.l_gb - dr.l_ga) / (dr.l_tb - dr.l_ta);
        } else {
            dr.l_slope = (dr.g1 - dr.g0) / (dr.t1 - dr.t);
        }
        dr.l_tc = dr.l_tb;
        dr.l_sub = 0u;
        start_step(dr.l_tc - dr.t, YB_YC, P_LOCATE_EXACT_STEP_DONE, REAL_MAX);
    } else {
        dr.l_tc = bracket_trial();
        ts5_dense(d, dr.ts_cur, dr.t, dr.ts_h, dr.l_tc, YB_TMP);
        project_links(YB_TMP, d);
        if dr.kind == EV_PAYOUT_START {
            return request(dr.l_tc, YB_TMP, FB_FS, true, P_LOCATE_DENSE_GOT);
        }
        dr.ev.tension_c = Real(0.0);
        return request_none(P_LOCATE_DENSE_GOT);
    }
    return NEXT_PHASE;
}

fn sim_locate_dense_got(d: u32, gc: Real) -> u32 {
    illinois_update(gc);
    dr.pc = P_LOCATE_DENSE_NEXT;
    return NEXT_PHASE;
}

fn sim_locate_exact_step_done(d: u32) -> u32 {
    if dr.kind == EV_PAYOUT_START {
        return request(dr.l_tc, YB_YC, FB_FS, true, P_LOCATE_EXACT_GOT);
    }
    dr.ev.tension_c = Real(0.0);
    dr.pc = P_LOCATE_EXACT_GOT;
    return NEXT_PHASE;
}

// the exact trajectory's g at l_tc: located when g ≥ 0 with its root within the
// tolerance below, else the next sub-step aimed a quarter tolerance past the root
// by the slope; after six, or when the aim stalls, Illinois on sub-steps
fn sim_locate_exact_got(d: u32, gc: Real) -> u32 {
    if gc >= Real(0.0) && gc <= dr.l_slope * consts.event_tol {
        located(dr.l_tc);
    } else {
        let next = min(dr.l_tc - gc / dr.l_slope + Real(0.25) * consts.event_tol, dr.t1);
        dr.l_sub += 1u;
        if !(next > dr.t) || next == dr.l_tc || dr.l_sub >= 6u {
            dr.l_ta = dr.t;
            dr.l_ga = dr.g0;
            dr.l_tb = dr.t1;
            dr.l_gb = dr.g1;
            dr.l_side = 0;
            dr.l_iter = 0u;
            dr.pc = P_LOCATE_NEXT;
        } else {
            dr.l_tc = next;
            start_step(dr.l_tc - dr.t, YB_YC, P_LOCATE_EXACT_STEP_DONE, REAL_MAX);
        }
    }
    return NEXT_PHASE;
}

// Sim::step_to_event: the step shortened to the earliest located event
fn sim_step_to_event(d: u32) -> u32 {
    dr.at_breakpoint = dr.landing;
    var t_star = REAL_MAX;
    for (var k = 0u; k < N_STATE_EVENTS; k++) {
        if (dr.fired & (1u << k)) != 0u {
            t_star = min(t_star, fired_t(k));
        }
    }
    if dr.fired != 0u && t_star < dr.t1 {
        dr.t1 = t_star;
        // the log's entries in (t, t*) stay hints, those at t* and beyond are not
        dr.x_end = t_star;
        clear_hints(d, t_star);
        if is_tsit5() && dr.sub_valid != 0u && dr.sub_tc == t_star {
            // Sim::step_onto: the last sub-step of location ended there, its stages
            // become the step's (the sets swap) and only k7 is new
            dr.ts_cur = 1u - dr.ts_cur;
            copy_ybank(YB_YC, YB_Y1, d);
            dr.m_h = dr.sub_tc - dr.t;
            dr.m_out = YB_Y1;
            dr.m_ret = P_STEP_TO_EVENT_DONE;
            dr.m_cap = REAL_MAX;
            dr.m_failed = 0u;
            dr.m_drift = dr.sub_drift;
            dr.m_stage = 7u;
            dr.pc = P_TSIT5_STAGE;
        } else {
            start_step(t_star - dr.t, YB_Y1, P_STEP_TO_EVENT_DONE, REAL_MAX);
        }
        dr.sub_valid = 0u;
    } else {
        start_samples(dr.t, dr.t1, YB_Y1, P_LOCATE_EXTREMES, P_RECORD_SAMPLES);
    }
    return NEXT_PHASE;
}

fn sim_step_to_event_done(d: u32) -> u32 {
    dr.drift = dr.m_drift;
    if !is_tsit5() {
        return request(dr.t1, YB_Y1, FB_F1, true, P_STEP_TO_EVENT_GOT);
    }
    // Tsitouras: f1 is the step's k7, e1 its evaluation (still in dr.ev)
    dr.f1_bank = ts5_bank(dr.ts_cur, 7u);
    keep_e1();
    note_values(d, dr.e1.tension_c, LR_V1, SR_X_V1);
    dr.at_breakpoint = 0u;
    start_samples(dr.t, dr.t1, YB_Y1, P_LOCATE_EXTREMES, P_RECORD_SAMPLES);
    return NEXT_PHASE;
}

fn sim_step_to_event_got(d: u32) -> u32 {
    keep_e1();
    note_values(d, dr.e1.tension_c, LR_V1, SR_X_V1);
    dr.at_breakpoint = 0u;
    start_samples(dr.t, dr.t1, YB_Y1, P_LOCATE_EXTREMES, P_RECORD_SAMPLES);
    return NEXT_PHASE;
}

// Sim::record_samples: the samples of (ta, tb] from the step's interpolant: Merson's
// cubic Hermite, Tsitouras' dense output (not for the samples at t ≤ 0 of start)
fn sim_record_samples(d: u32) -> u32 {
    let k = su_get(d, SU_NEXT_SAMPLE);
    if k >= consts.n_samples || sample_times[k] > dr.s_tb {
        dr.pc = dr.s_ret;
    } else {
        dr.s_ts = sample_times[k];
        dr.s_b = dr.s_yb;
        if dr.s_ts < dr.s_tb {
            if is_tsit5() && dr.s_ret == P_LOCATE_EXTREMES {
                ts5_dense(d, dr.ts_cur, dr.t, dr.ts_h, dr.s_ts, YB_TMP);
            } else if line_active(d) {
                explicit_dense(d, dr.s_ta, dr.s_tb, dr.s_ts);
            } else {
                hermite(d, dr.s_ta, dr.s_tb, dr.s_ts);
            }
            project_links(YB_TMP, d);
            dr.s_b = YB_TMP;
        }
        return request(dr.s_ts, dr.s_b, FB_FS, true, P_RECORD_SAMPLES_GOT);
    }
    return NEXT_PHASE;
}

fn sim_record_samples_got(d: u32) -> u32 {
    // (recorded by observe_evaluation)
    su_inc(d, SU_NEXT_SAMPLE);
    dr.pc = P_RECORD_SAMPLES_NEXT;
    return NEXT_PHASE;
}

// Sim::locate_extremes (extremes_of_step): the step's end observed (exact), then every interior
// extremum that the step's evaluations suggest and that would change a recorded number,
// located on the step's interpolant (extremes.rs `candidates`, `locate`), largest excess first
fn sim_locate_extremes(d: u32) -> u32 {
    dr.pc = P_ACCEPT;
    if consts.locate_extremes == 0u {
        // RunOptions::sampled_extremes: the output grid and the events alone
        return NEXT_PHASE;
    }
    let n = deployments[d].n_links;
    // the clearances at the step's ends, from its banks (values_of: y at t, y1 at t1)
    for (var end = 0u; end < 2u; end++) {
        let cl = clearances(d, select(dr.t, dr.t1, end == 1u), select(YB_Y, YB_Y1, end == 1u));
        let sr = select(SR_X_V0, SR_X_V1, end == 1u);
        sset(d, sr + 1u, cl.x);
        sset(d, sr + 2u, cl.y);
    }
    let v1 = vec2<Real>(sget(d, SR_X_V1 + 1u), sget(d, SR_X_V1 + 2u));
    observe_values(d, dr.t1, LR_V1, sget(d, SR_X_V1), v1);
    // extremes::candidates: the quantities whose best hint passes both ends and the running
    // extreme by more than the location's tolerance; their excess kept for the order
    var any = false;
    for (var i = 0u; i < n + EXTRA_VALUES; i++) {
        for (var j = 0u; j < x_senses(i, n); j++) {
            let s = x_sense(i, j, n);
            let best = x_hint(d, i, j, n).x;
            let end = max(x_signed(s * x_value(d, i, n, LR_V0, SR_X_V0)), x_signed(s * x_value(d, i, n, LR_V1, SR_X_V1)));
            let margin = x_value_tol(d, i, n);
            var excess = Real(-1.0);
            if best > -REAL_MAX && best > end + margin {
                let ends = max(end, x_running(d, i, j, n));
                if best > ends + margin {
                    excess = best - ends;
                    any = true;
                }
            }
            x_set_cand(d, i, j, n, excess);
        }
    }
    dr.x_budget = MAX_PROBES_PER_STEP;
    dr.x_last_excess = REAL_MAX;
    dr.x_last_pos = 0u;
    if any {
        dr.pc = P_LOCATE_EXTREMES_NEXT;
    }
    return NEXT_PHASE;
}

// the next candidate in the CPU's order (excess descending, the first of equals first) while
// probes are left; its points are the step's ends, its first probe at its hint
fn sim_locate_extremes_next(d: u32) -> u32 {
    dr.pc = P_ACCEPT;
    if dr.x_budget == 0u {
        return NEXT_PHASE;
    }
    let n = deployments[d].n_links;
    var found = false;
    var best = Real(-1.0);
    var pos = 0u;
    for (var i = 0u; i < n + EXTRA_VALUES; i++) {
        for (var j = 0u; j < x_senses(i, n); j++) {
            let c = x_cand(d, i, j, n);
            let p = x_pos(i, j, n) + 1u;
            let after = c < dr.x_last_excess || (c == dr.x_last_excess && p > dr.x_last_pos);
            if c > Real(0.0) && after && c > best {
                found = true;
                best = c;
                pos = p;
                dr.x_i = i;
                dr.x_j = j;
            }
        }
    }
    if !found {
        return NEXT_PHASE;
    }
    dr.x_last_excess = best;
    dr.x_last_pos = pos;
    let i = dr.x_i;
    let s = x_sense(i, dr.x_j, n);
    dr.x_hint = x_hint(d, i, dr.x_j, n).y;
    dr.x_used = 0u;
    dr.x_max = min(MAX_PROBES_PER_CANDIDATE, dr.x_budget);
    x_set_point(d, 0u, vec2<Real>(dr.t, x_signed(s * x_value(d, i, n, LR_V0, SR_X_V0))));
    x_set_point(d, 1u, vec2<Real>(dr.t1, x_signed(s * x_value(d, i, n, LR_V1, SR_X_V1))));
    dr.x_np = 2u;
    dr.x_best = 0u;
    return x_probe(d, dr.x_hint);
}

// a probe of locate's at tp: the state on the step's interpolant (as record_samples), one
// counted evaluation, not logged
fn x_probe(d: u32, tp: Real) -> u32 {
    dr.x_tp = tp;
    if is_tsit5() {
        ts5_dense(d, dr.ts_cur, dr.t, dr.ts_h, tp, YB_TMP);
    } else if line_active(d) {
        explicit_dense(d, dr.t, dr.t1, tp);
    } else {
        hermite(d, dr.t, dr.t1, tp);
    }
    // only the rigid links are rods: the line's nodes keep their states
    project_links(YB_TMP, d);
    return request(tp, YB_TMP, FB_FS, true, P_LOCATE_EXTREMES_GOT);
}

// the probe's evaluation is in: observed (Recorder::observe_values), inserted among the
// candidate's points; then locate's next parabolic (or golden-section) step
fn sim_locate_extremes_got(d: u32) -> u32 {
    let tp = dr.x_tp;
    // (observed by observe_evaluation)
    su_inc(d, SU_EXTREME_PROBES);
    dr.x_used += 1u;
    dr.x_budget -= 1u;
    let n = deployments[d].n_links;
    let i = dr.x_i;
    var x = dr.x_clear;
    if i < n {
        x = link_records[soa(N_LR * i + LR_TENSION, d)];
    } else if i == n {
        x = dr.ev.tension_c;
    }
    let v = x_signed(x_sense(i, dr.x_j, n) * x);
    let had_best = dr.x_best != 0u;
    var before = Real(0.0);
    if had_best {
        before = x_point(d, dr.x_best).y;
    }
    // StepPoints::insert: before the first point at or after tp
    var at = 0u;
    while at < dr.x_np && x_point(d, at).x < tp {
        at += 1u;
    }
    for (var p = dr.x_np; p > at; p--) {
        x_set_point(d, p, x_point(d, p - 1u));
    }
    x_set_point(d, at, vec2<Real>(tp, v));
    dr.x_np += 1u;
    if !had_best {
        let ends = max(x_point(d, 0u).y, x_point(d, dr.x_np - 1u).y);
        if v <= ends {
            // the hint was the stage's error, not an extremum of the trajectory
            dr.pc = P_LOCATE_EXTREMES_NEXT;
            return NEXT_PHASE;
        }
        dr.x_best = at;
    } else {
        if at <= dr.x_best {
            dr.x_best += 1u;
        }
        if v > before {
            dr.x_best = at;
        }
    }
    return x_locate_step(d);
}

// extremes::locate's loop: a parabolic step on the bracket around the best point (golden
// section where the vertex falls outside it) until the parabola promises no more than the
// tolerance, the bracket is narrower than the event tolerance, or the probes are spent
fn x_locate_step(d: u32) -> u32 {
    dr.pc = P_LOCATE_EXTREMES_NEXT;
    if dr.x_used >= dr.x_max {
        return NEXT_PHASE;
    }
    let b = dr.x_best;
    let l = x_point(d, b - 1u);
    let m = x_point(d, b);
    let r = x_point(d, b + 1u);
    if r.x - l.x <= consts.event_tol {
        return NEXT_PHASE;
    }
    let vx = parabola_vertex(l, m, r);
    var tv: Real;
    if vx.ok && vx.t > l.x && vx.t < r.x {
        let tol = x_value_tol(d, dr.x_i, deployments[d].n_links);
        if parabola_at(l, m, r, vx.t) - m.y <= tol || abs(vx.t - m.x) <= VERTEX_AT_BEST * (r.x - l.x) {
            return NEXT_PHASE;
        }
        tv = vx.t;
    } else if r.x - m.x > m.x - l.x {
        tv = m.x + GOLDEN * (r.x - m.x);
    } else {
        tv = m.x - GOLDEN * (m.x - l.x);
    }
    return x_probe(d, tv);
}

// Sim::accept: the step is taken
fn sim_accept(d: u32) -> u32 {
    su_inc(d, SU_STEPS);
    let t1 = dr.t1;
    sset(d, SR_MAX_ROD_DRIFT, max(sget(d, SR_MAX_ROD_DRIFT), dr.drift));
    if dr.drift > consts.rod_drift_limit {
        sim_fail(FAIL_ROD_DRIFT, t1, dr.drift, 0u);
        return END_PASS;
    }
    if line_active(d) {
        // slack is a state of the elastic line, not a failure: counted per link
        line_observe_slack(d, t1 - dr.t, t1, YB_Y1);
    }
    sset(d, SR_T, t1);
    deployments[d].t = t1;
    copy_ybank(YB_Y1, YB_Y, d);
    copy_fbank(dr.f1_bank, FB_F0, d);
    sset(d, SR_E0_TENSION_C, dr.e1.tension_c);
    // values0 = values1
    if consts.locate_extremes != 0u {
        for (var k = 0u; k < deployments[d].n_links; k++) {
            link_records[soa(N_LR * k + LR_V0, d)] = link_records[soa(N_LR * k + LR_V1, d)];
        }
        for (var e = 0u; e < EXTRA_VALUES; e++) {
            sset(d, SR_X_V0 + e, sget(d, SR_X_V1 + e));
        }
    }
    health(d, dr.e1);
    if sim_failed() {
        return END_PASS;
    }
    dr.pc = P_APPLY_EVENTS;
    return NEXT_PHASE;
}

// Sim::apply_events: the discrete events at t1, if any is due
fn sim_apply_events(d: u32) -> u32 {
    let t1 = dr.t1;
    dr.due = 0u;
    for (var k = 0u; k < N_STATE_EVENTS; k++) {
        if (dr.fired & (1u << k)) != 0u && fired_t(k) <= t1 + consts.event_tol {
            dr.due |= 1u << k;
        }
    }
    dr.time_events = 0u;
    if dr.at_breakpoint != 0u {
        let p = params[d];
        if (p.flags & 1u) != 0u && p.disconnect_c == t1 && deployments[d].c_mode != C_DISCONNECTED {
            dr.time_events |= 1u;
        }
        if (p.flags & 2u) != 0u && p.disconnect_p == t1 && deployments[d].p_connected != 0u {
            dr.time_events |= 2u;
        }
    }
    // level check: holding while the tension at Ĉ is above T̄ (a crossing that the
    // edge-triggered event missed by rounding, or a jump at an event) decides now
    let dep = deployments[d];
    let above = dep.c_mode == C_HOLDING && dr.e1.tension_c > dep.tension_limit * (Real(1.0) + Real(1e-9)) && payout_c(d) < params[d].container;
    if dr.due == 0u && dr.time_events == 0u && !above {
        return sim_next_step_size(d);
    }
    // the "before" row
    return request(t1, YB_Y, FB_FS, true, P_APPLY_EVENTS_GOT);
}

fn sim_apply_events_got(d: u32) -> u32 {
    let t = dr.t1;
    // (the "before" row recorded by observe_evaluation)
    let e0_tc = sget(d, SR_E0_TENSION_C);
    if (dr.time_events & 1u) != 0u {
        disconnect_c(d);
        log_event(d, REC_DISCONNECT_C, t, e0_tc);
    }
    if (dr.time_events & 2u) != 0u {
        disconnect_p(d);
        log_event(d, REC_DISCONNECT_P, t, e0_tc);
    }
    // only what is applied is recorded (a release due at the instant of
    // disconnection from P, say, is not)
    if (dr.due & (1u << EV_RELEASE_P)) != 0u && is_active(d, EV_RELEASE_P) {
        release_p(d);
        if sim_failed() {
            return END_PASS;
        }
        log_event(d, EV_RELEASE_P, t, e0_tc);
    }
    var split_done = false;
    if (dr.due & (1u << EV_SPLIT_C)) != 0u && deployments[d].c_mode == C_PAYING {
        split_c(d);
        if sim_failed() {
            return END_PASS;
        }
        split_done = true;
        log_event(d, EV_SPLIT_C, t, e0_tc);
    }
    if (dr.due & (1u << EV_CONTAINER_EMPTY)) != 0u && deployments[d].c_mode == C_PAYING {
        // exhaustion coinciding with a split: split first, then arrest, up to a
        // micrometre of cable (src/simulate/apply.rs)
        let due_split = yget(YB_Y, 0u, d) >= link_length(d, 0u) + params[d].split_length - SPLIT_SLACK_M;
        if !split_done && due_split {
            split_c(d);
            if sim_failed() {
                return END_PASS;
            }
            log_event(d, EV_SPLIT_C, t, e0_tc);
        }
        if deployments[d].axial_stiffness_n > Real(0.0) {
            // events::start_elastic_line: the paying-mode solve (the stable path, uncounted)
            // gives the link tensions that start the line
            dr.hold_saved = vec2<u32>(deployments[d].c_mode, deployments[d].solver);
            deployments[d].solver = SOLVER_STABLE;
            return request(t, YB_Y, FB_FS, false, P_LINE_START_GOT);
        }
        let a = container_empty(d);
        if sim_failed() {
            return END_PASS;
        }
        sset(d, SR_CONTAINER_EMPTY, t);
        sset(d, SR_ARREST_IMPULSE, sget(d, SR_ARREST_IMPULSE) + a.impulse_c);
        sset(d, SR_ARREST_LOSS, sget(d, SR_ARREST_LOSS) + a.dissipated);
        log_event(d, EV_CONTAINER_EMPTY, t, e0_tc);
    }
    dr.pc = P_DECIDE_PAYOUT;
    return NEXT_PHASE;
}

// events::start_elastic_line with the rigid solve in: the line from the chain (no impulse,
// nothing dissipated: the arrest sums stay as they are)
fn sim_line_start_got(d: u32) -> u32 {
    deployments[d].solver = dr.hold_saved.y;
    if dr.ev.status != STATUS_OK {
        sim_fail(FAIL_SINGULAR, dr.t1, Real(0.0), dr.ev.status);
        return END_PASS;
    }
    copy_ybank(YB_Y, YB_YC, d);
    line_from_rigid(d, dr.t1, dr.ev.tension_c);
    if sim_failed() {
        return END_PASS;
    }
    sset(d, SR_CONTAINER_EMPTY, dr.t1);
    log_event(d, EV_CONTAINER_EMPTY, dr.t1, sget(d, SR_E0_TENSION_C));
    dr.pc = P_DECIDE_PAYOUT;
    return NEXT_PHASE;
}

// Sim::decide_payout: after the events, if the payout is undecided
fn sim_decide_payout(d: u32) -> u32 {
    let t = dr.t1;
    if payout_undecided(d) {
        dr.hold_saved = holding_probe(d);
        return request(t, YB_YC, FB_FS, false, P_DECIDE_PAYOUT_GOT);
    }
    dr.pc = P_AFTER_EVENTS;
    return NEXT_PHASE;
}

fn sim_decide_payout_got(d: u32) -> u32 {
    holding_restore(d, dr.hold_saved);
    if dr.ev.status != STATUS_OK {
        sim_fail(FAIL_SINGULAR, dr.t1, Real(0.0), dr.ev.status);
        return END_PASS;
    }
    let crossing = (dr.due & (1u << EV_PAYOUT_START)) != 0u;
    log_payout_change(d, decide_payout(d, dr.ev.tension_c, crossing), dr.t1);
    dr.pc = P_AFTER_EVENTS;
    return NEXT_PHASE;
}

// Sim::after_events: the "after" row and the new derivative at t1
fn sim_after_events(d: u32) -> u32 {
    // the "after" row
    return request(dr.t1, YB_Y, FB_FS, true, P_AFTER_EVENTS_GOT);
}

fn sim_after_events_got(d: u32) -> u32 {
    // (the "after" row recorded by observe_evaluation)
    // the state changed size or mode: new derivative at t
    return request(dr.t1, YB_Y, FB_F0, true, P_AFTER_EVENTS_F0_GOT);
}

fn sim_after_events_f0_got(d: u32) -> u32 {
    sset(d, SR_E0_TENSION_C, dr.ev.tension_c);
    note_values(d, dr.ev.tension_c, LR_V0, SR_X_V0);
    return sim_next_step_size(d);
}

// Runs phases until an evaluation is needed (true) or the pass is over (false).
fn advance(d: u32) -> bool {
    loop {
        if sim_failed() {
            return false;
        }
        if consts.trace_capacity != 0u && dr.pc < P_FIRST_CONTINUATION {
            trace_phase(d, dr.pc);
        }
        // g at the bracket's trial point for the three phases that read it, from one call site
        // (see sim_scan_events): the exact sub-step's state (YB_YC), or the dense output's
        // (YB_TMP), with the evaluation there
        var gc = Real(0.0);
        let dense = dr.pc == P_LOCATE_DENSE_GOT;
        if dr.pc == P_LOCATE_GOT || dense || dr.pc == P_LOCATE_EXACT_GOT {
            gc = event_function(d, dr.kind, dr.l_tc, select(YB_YC, YB_TMP, dense), dr.ev.tension_c);
        }
        var next = END_PASS;
        switch dr.pc {
            case P_START: {
                next = sim_start(d);
            }
            case P_START_HOLD_GOT: {
                next = sim_start_hold_got(d);
            }
            case P_START_F0_GOT: {
                next = sim_start_f0_got(d);
            }
            case P_START_DONE: {
                next = sim_start_done(d);
            }
            case P_TRIAL_STEP: {
                next = sim_trial_step(d);
            }
            case P_MERSON_STAGE: {
                next = sim_merson_stage(d);
            }
            case P_MERSON_STAGE_GOT: {
                next = sim_merson_stage_got(d);
            }
            case P_TSIT5_STAGE: {
                next = sim_tsit5_stage(d);
            }
            case P_TSIT5_STAGE_GOT: {
                next = sim_tsit5_stage_got(d);
            }
            case P_EXPLICIT_STAGE: {
                next = sim_explicit_stage(d);
            }
            case P_EXPLICIT_STAGE_GOT: {
                next = sim_explicit_stage_got(d);
            }
            case P_TRIAL_STEP_DONE: {
                next = sim_trial_step_done(d);
            }
            case P_TRIAL_STEP_GOT: {
                next = sim_trial_step_got(d);
            }
            case P_SCAN_EVENTS: {
                next = sim_scan_events(d);
            }
            case P_LOCATE, P_LOCATE_NEXT: {
                next = sim_locate(d);
            }
            case P_LOCATE_STEP_DONE: {
                next = sim_locate_step_done(d);
            }
            case P_LOCATE_GOT: {
                next = sim_locate_got(d, gc);
            }
            case P_LOCATE_DENSE, P_LOCATE_DENSE_NEXT: {
                next = sim_locate_dense(d);
            }
            case P_LOCATE_DENSE_GOT: {
                next = sim_locate_dense_got(d, gc);
            }
            case P_LOCATE_EXACT_STEP_DONE: {
                next = sim_locate_exact_step_done(d);
            }
            case P_LOCATE_EXACT_GOT: {
                next = sim_locate_exact_got(d, gc);
            }
            case P_STEP_TO_EVENT: {
                next = sim_step_to_event(d);
            }
            case P_STEP_TO_EVENT_DONE: {
                next = sim_step_to_event_done(d);
            }
            case P_STEP_TO_EVENT_GOT: {
                next = sim_step_to_event_got(d);
            }
            case P_RECORD_SAMPLES, P_RECORD_SAMPLES_NEXT: {
                next = sim_record_samples(d);
            }
            case P_RECORD_SAMPLES_GOT: {
                next = sim_record_samples_got(d);
            }
            case P_LOCATE_EXTREMES: {
                next = sim_locate_extremes(d);
            }
            case P_LOCATE_EXTREMES_NEXT: {
                next = sim_locate_extremes_next(d);
            }
            case P_LOCATE_EXTREMES_GOT: {
                next = sim_locate_extremes_got(d);
            }
            case P_ACCEPT: {
                next = sim_accept(d);
            }
            case P_APPLY_EVENTS: {
                next = sim_apply_events(d);
            }
            case P_APPLY_EVENTS_GOT: {
                next = sim_apply_events_got(d);
            }
            case P_LINE_START_GOT: {
                next = sim_line_start_got(d);
            }
            case P_DECIDE_PAYOUT: {
                next = sim_decide_payout(d);
            }
            case P_DECIDE_PAYOUT_GOT: {
                next = sim_decide_payout_got(d);
            }
            case P_AFTER_EVENTS: {
                next = sim_after_events(d);
            }
            case P_AFTER_EVENTS_GOT: {
                next = sim_after_events_got(d);
            }
            case P_AFTER_EVENTS_F0_GOT: {
                next = sim_after_events_f0_got(d);
            }
            default: {}
        }
        if next != NEXT_PHASE {
            return next == EVALUATE;
        }
    }
    return false;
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
    dr.pc = P_TRIAL_STEP;
    if su_get(d, SU_RESUME) != 0u {
        dr = driver[d];
    } else if status == ST_NEW {
        dr.pc = P_START;
    }
    // Passes (step attempts) are bounded by steps_per_dispatch; the estimated loop iterations
    // by loop_budget. `clean`: the loop ended by one of its own breaks, not by the
    // implementation.
    var passes = 0u;
    var spent = 0u;
    var clean = false;
    loop {
        if dr.pc == P_TRIAL_STEP && (passes >= consts.steps_per_dispatch || !(sget(d, SR_T) < consts.t_end)) {
            clean = true;
            break;
        }
        let need = advance(d);
        if sim_failed() {
            clean = true;
            break;
        }
        if need {
            // an evaluation's estimated loop iterations; a phase that yields without one (an
            // Illinois step on Tsitouras' dense output: the interpolation over y, the
            // projection, the event function, ≈ 8 per link against evaluate()'s 64) an eighth
            let cost = consts.loop_cost_fixed + consts.loop_cost_per_link * deployments[d].n_links + consts.loop_cost_per_node * deployments[d].n_nodes;
            if rq_none {
                spent += cost / 8u;
            } else {
                evaluate_request(d);
                spent += cost;
            }
            if spent + cost > consts.loop_budget {
                clean = true;
                break;
            }
        } else {
            passes += 1u;
        }
    }
    // llvmpipe's hang guard, once tripped, ends every loop at its first back-edge: this one
    // then stops short of guard_probe (GUARD_PROBE_ITERATIONS), which shows a cut that the
    // loop above could not see (an evaluation's inner loop, then its own budget break)
    var probe = 0u;
    loop {
        probe += 1u;
        if probe >= consts.guard_probe {
            break;
        }
    }
    if !clean || probe < consts.guard_probe {
        sim_fail(FAIL_LOOP_LIMIT, sget(d, SR_T), Real(0.0), dr.pc);
    }
    su_set(d, SU_RESUME, 0u);
    if sim_failed() {
        su_set(d, SU_STATUS, ST_FAILED);
    } else if dr.pc != P_TRIAL_STEP {
        driver[d] = dr;
        su_set(d, SU_RESUME, 1u);
    } else if !(sget(d, SR_T) < consts.t_end) {
        su_set(d, SU_STATUS, ST_OK);
    }

}
