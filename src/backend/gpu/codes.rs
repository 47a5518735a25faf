//! The codes and slot numbers the kernels share with the host: the single source of every
//! WGSL `const` of these names, generated into every composed kernel through the table
//! [`super::definitions::SHARED_CONSTANTS`] (`definitions::generated_codes`; no `.wgsl` file writes
//! one, `tests/gpu_definitions.rs` lists any that does, `tests/gpu_layout.rs` reads the
//! values back by naga reflection). Every enum that crosses the boundary maps to its codes
//! here, and back with an error for a code that is none.
//!
//! Slots index the per-deployment driver stores of the simulate kernel (`sreal`, `suint`,
//! `link_records`), structure-of-arrays: slot s of deployment d at `[s * n + d]`.

pub use super::layout::{
    MAX_PROFILE_POINTS, MAX_SINE_TERMS, MAX_SPLINE_KNOTS, PATH_FIXED, PATH_ORBIT, PATH_SPLINE,
    TIP_FIXED, TIP_FREE, TIP_PATH, TIP_TRACK, TRACK_SINES, TRACK_SPLINE,
};
pub use super::wind::{
    MAX_GUSTS, WIND_GUST_REALS, WIND_MODE_REALS, WIND_PROFILE_LOG, WIND_PROFILE_NONE,
    WIND_PROFILE_POWER,
};
use super::GpuError;

/// Scratch reals per link (dynamics.wgsl's workspace `ws`; src/backend/gpu/dynamics.rs sizes it).
pub const WS_PER_LINK: usize = 8;
pub use crate::dynamics::elastic_line::{SEGMENT_LENGTH_SLACK, STABLE_STEP_SAFETY};
pub use crate::dynamics::rhs::AUTO_MAX_RESIDUAL;
pub use crate::events::CROSSING_MARGIN;
pub use crate::failure::{
    FAIL_CAPACITY, FAIL_ELASTIC_COLLAPSE, FAIL_ELASTIC_INERTIA, FAIL_LINE_CAPACITY, FAIL_LOCATE,
    FAIL_LOOP_LIMIT, FAIL_MAX_STEPS, FAIL_NONE, FAIL_NONFINITE, FAIL_ROD_DRIFT, FAIL_SINGULAR,
    FAIL_THREE_PASS, FAIL_TIP_DRIFT, FAIL_UNDERFLOW, SING_PERPENDICULAR, SING_SEGMENT_COLLAPSED,
    STATUS_KINK, STATUS_NONFINITE, STATUS_OK, STATUS_PIVOT, STATUS_SLOPE,
};
use crate::integrate::tsit5;
use crate::simulate::phase::Phase;
pub use crate::simulate::{LOCATE_MARGIN, SPLIT_SLACK_M, THREE_PASS_FAIL_RESIDUAL};
use crate::state::{CMode, Origin};
pub use crate::state::{Y_HEAD, Y_PER_LINK};
pub use crate::wind::TURBULENCE_MODES;

// ---- dynamics.wgsl: DeploymentCoeffs::solver, ::c_mode; EvalInfo::solver (EvalInfo::status:
// `STATUS_*`, owned by crate::failure) ----
pub const SOLVER_THREE_PASS: u32 = 0;
pub const SOLVER_STABLE: u32 = 1;
pub const SOLVER_AUTO: u32 = 2;
pub const C_HOLDING: u32 = 0;
pub const C_PAYING: u32 = 1;
pub const C_EXHAUSTED: u32 = 2;
pub const C_DISCONNECTED: u32 = 3;
pub const C_ELASTIC: u32 = 4;
/// The elastic line from the emptying on (elastic_line.wgsl; `DeploymentCoeffs::n_nodes`).
pub const C_ELASTIC_LINE: u32 = 5;
pub const USED_NONE: u32 = 0;
pub const USED_THREE_PASS: u32 = 1;
pub const USED_STABLE: u32 = 2;

// ---- events.wgsl: the event kinds, in the order they are applied on one instant ----
pub const EV_RELEASE_P: u32 = 0;
pub const EV_SPLIT_C: u32 = 1;
pub const EV_CONTAINER_EMPTY: u32 = 2;
pub const EV_PAYOUT_STOP: u32 = 3;
pub const EV_PAYOUT_START: u32 = 4;
pub const N_STATE_EVENTS: u32 = 5;
/// Recorded kinds beyond the state events.
pub const REC_PAYOUT_FREEZE: u32 = 5;
pub const REC_DISCONNECT_C: u32 = 6;
pub const REC_DISCONNECT_P: u32 = 7;
/// What a payout decision did (`events::PayoutChange`).
pub const PAYOUT_NONE: u32 = 0;
pub const PAYOUT_STARTED: u32 = 1;
pub const PAYOUT_STOPPED: u32 = 2;

// ---- integrate.wgsl: banks of the y store and of the dy store ----
pub const N_YBANKS: usize = 4;
/// Kutta–Merson's dy banks: f0, k2/k5, k3, k4, f1.
pub const N_FBANKS: usize = 5;
/// Tsitouras' dy banks: f0 (k1, shared by both stage sets), the scratch derivative, two sets
/// of k2…k7 (the trial step's and the exact sub-step's of event location, swapped as the
/// CPU swaps `Sim::ts` and `Sim::ts_sub`) and f1.
pub const N_FBANKS_TSIT5: usize = 15;

// ---- simulate.wgsl: SimConstants::integrator (`scenario::IntegratorChoice`) ----
pub const INTEGRATOR_MERSON: u32 = 0;
pub const INTEGRATOR_TSIT5: u32 = 1;

/// The dy banks a batch of this integrator uses (the host sizes the dy store by it).
pub fn n_fbanks(integrator: u32) -> usize {
    if integrator == INTEGRATOR_TSIT5 {
        N_FBANKS_TSIT5
    } else {
        N_FBANKS
    }
}

// ---- integrate.wgsl: the Tsitouras 5(4) tableau (src/integrate.rs `tsit5`, the one
// definition): nodes c₂…c₆ (c₇ = 1), stage rows a_ij, solution weights b_j (FSAL: the seventh
// row), error weights b_j − b̂_j (BT), dense-output polynomials b_i(θ) = Σ_j R_ij θ^(j+1) ----
pub const TS5_C2: f64 = tsit5::C[0];
pub const TS5_C3: f64 = tsit5::C[1];
pub const TS5_C4: f64 = tsit5::C[2];
pub const TS5_C5: f64 = tsit5::C[3];
pub const TS5_C6: f64 = tsit5::C[4];
pub const TS5_A21: f64 = tsit5::A[0][0];
pub const TS5_A31: f64 = tsit5::A[1][0];
pub const TS5_A32: f64 = tsit5::A[1][1];
pub const TS5_A41: f64 = tsit5::A[2][0];
pub const TS5_A42: f64 = tsit5::A[2][1];
pub const TS5_A43: f64 = tsit5::A[2][2];
pub const TS5_A51: f64 = tsit5::A[3][0];
pub const TS5_A52: f64 = tsit5::A[3][1];
pub const TS5_A53: f64 = tsit5::A[3][2];
pub const TS5_A54: f64 = tsit5::A[3][3];
pub const TS5_A61: f64 = tsit5::A[4][0];
pub const TS5_A62: f64 = tsit5::A[4][1];
pub const TS5_A63: f64 = tsit5::A[4][2];
pub const TS5_A64: f64 = tsit5::A[4][3];
pub const TS5_A65: f64 = tsit5::A[4][4];
pub const TS5_B1: f64 = tsit5::A[5][0];
pub const TS5_B2: f64 = tsit5::A[5][1];
pub const TS5_B3: f64 = tsit5::A[5][2];
pub const TS5_B4: f64 = tsit5::A[5][3];
pub const TS5_B5: f64 = tsit5::A[5][4];
pub const TS5_B6: f64 = tsit5::A[5][5];
pub const TS5_BT1: f64 = tsit5::BTILDE[0];
pub const TS5_BT2: f64 = tsit5::BTILDE[1];
pub const TS5_BT3: f64 = tsit5::BTILDE[2];
pub const TS5_BT4: f64 = tsit5::BTILDE[3];
pub const TS5_BT5: f64 = tsit5::BTILDE[4];
pub const TS5_BT6: f64 = tsit5::BTILDE[5];
pub const TS5_BT7: f64 = tsit5::BTILDE[6];
pub const TS5_R10: f64 = tsit5::R[0][0];
pub const TS5_R11: f64 = tsit5::R[0][1];
pub const TS5_R12: f64 = tsit5::R[0][2];
pub const TS5_R13: f64 = tsit5::R[0][3];
pub const TS5_R20: f64 = tsit5::R[1][0];
pub const TS5_R21: f64 = tsit5::R[1][1];
pub const TS5_R22: f64 = tsit5::R[1][2];
pub const TS5_R23: f64 = tsit5::R[1][3];
pub const TS5_R30: f64 = tsit5::R[2][0];
pub const TS5_R31: f64 = tsit5::R[2][1];
pub const TS5_R32: f64 = tsit5::R[2][2];
pub const TS5_R33: f64 = tsit5::R[2][3];
pub const TS5_R40: f64 = tsit5::R[3][0];
pub const TS5_R41: f64 = tsit5::R[3][1];
pub const TS5_R42: f64 = tsit5::R[3][2];
pub const TS5_R43: f64 = tsit5::R[3][3];
pub const TS5_R50: f64 = tsit5::R[4][0];
pub const TS5_R51: f64 = tsit5::R[4][1];
pub const TS5_R52: f64 = tsit5::R[4][2];
pub const TS5_R53: f64 = tsit5::R[4][3];
pub const TS5_R60: f64 = tsit5::R[5][0];
pub const TS5_R61: f64 = tsit5::R[5][1];
pub const TS5_R62: f64 = tsit5::R[5][2];
pub const TS5_R63: f64 = tsit5::R[5][3];
pub const TS5_R70: f64 = tsit5::R[6][0];
pub const TS5_R71: f64 = tsit5::R[6][1];
pub const TS5_R72: f64 = tsit5::R[6][2];
pub const TS5_R73: f64 = tsit5::R[6][3];

// ---- simulate.wgsl: per-deployment tables, the event log, link records, series ----
pub const MAX_SCHEDULE: usize = 4;
pub const MAX_BREAKPOINTS: usize = 16;
pub const EVENT_FIELDS: usize = 4;
pub const LR_PEAK: usize = 0;
pub const LR_PEAK_S: usize = 1;
pub const LR_RELEASED_S: usize = 2;
pub const LR_ID: usize = 3;
/// 0 initial, 1 C, 2 P (`state::Origin`)
pub const LR_ORIGIN: usize = 4;
/// The link's tension in the last sample evaluation.
pub const LR_TENSION: usize = 5;
/// The elastic line: the link's first segment (`ElasticLine::first_seg`).
pub const LR_FIRST_SEG: usize = 6;
/// The elastic line: the time the link spent slack, s (`Recorder::observe_slack`).
pub const LR_SLACK_S: usize = 7;
/// The link's extremes over the run and from the emptying on, (value, time) each
/// (`extremes::LinkExtremes`: envelope.csv; none: ∓REAL_MAX, time −1).
pub const LR_MAX: usize = 8;
pub const LR_MAX_S: usize = 9;
pub const LR_MIN: usize = 10;
pub const LR_MIN_S: usize = 11;
pub const LR_MAX_AFTER_EMPTY: usize = 12;
pub const LR_MAX_AFTER_EMPTY_S: usize = 13;
pub const LR_MIN_AFTER_EMPTY: usize = 14;
pub const LR_MIN_AFTER_EMPTY_S: usize = 15;
/// The located extremes (`crate::extremes`, simulate.wgsl `sim_locate_extremes`): the link's
/// tension at the step's start and end (`Sim::values0`, `DriverState::values1`), the best
/// hint of each sense among the step's evaluations (value signed by the sense, time:
/// `LR_HINT + 2·sense`, `+ 1`), and each sense's candidate excess (`Candidate::excess`; ≤ 0:
/// none) at `LR_CAND + sense`.
pub const LR_V0: usize = 16;
pub const LR_V1: usize = 17;
pub const LR_HINT: usize = 18;
pub const LR_CAND: usize = 22;
pub const N_LR: usize = 24;
pub const ORIGIN_INITIAL: u32 = 0;
pub const ORIGIN_C: u32 = 1;
pub const ORIGIN_P: u32 = 2;
pub const SERIES_FIELDS: usize = 11;

// ---- simulate.wgsl: the real driver slots (`sreal`) ----
pub const SR_T: usize = 0;
pub const SR_H: usize = 1;
pub const SR_PAYOUT_COMMITTED: usize = 2;
pub const SR_E0_TENSION_C: usize = 3;
pub const SR_MAX_TIP_DRIFT: usize = 4;
pub const SR_MAX_ROD_DRIFT: usize = 5;
pub const SR_PAYOUT_START: usize = 6;
pub const SR_CONTAINER_EMPTY: usize = 7;
pub const SR_ARREST_IMPULSE: usize = 8;
pub const SR_ARREST_LOSS: usize = 9;
pub const SR_MAX_TENSION_C: usize = 10;
pub const SR_T_MAX_TENSION_C: usize = 11;
pub const SR_MAX_TENSION: usize = 12;
pub const SR_MIN_CLEAR_C: usize = 13;
pub const SR_MIN_CLEAR_P: usize = 14;
pub const SR_MAX_TURNING: usize = 15;
pub const SR_MAX_RESIDUAL: usize = 16;
pub const SR_FAIL_T: usize = 17;
pub const SR_FAIL_X: usize = 18;
// (the driver's saved locals are a `DriverState` in a buffer of their own: super::driver)
pub const SR_MAX_TENSION_BEFORE_EMPTY: usize = 19;
pub const SR_MAX_TENSION_AFTER_EMPTY: usize = 20;
pub const SR_ELASTIC_PROBE_TBAR: usize = 21;
pub const SR_ELASTIC_PROBE_LDDOT: usize = 22;
/// The elastic line's stable step (`ElasticLine::stable_step_s`), s.
pub const SR_LINE_STABLE_STEP: usize = 23;
/// The largest link tension's time and link id, the least tension with its time and link id
/// (`SummaryBuilder::observe_link_tension`; −1: none yet, the least tension REAL_MAX).
pub const SR_T_MAX_TENSION: usize = 24;
pub const SR_MAX_TENSION_LINK: usize = 25;
pub const SR_MIN_TENSION: usize = 26;
pub const SR_T_MIN_TENSION: usize = 27;
pub const SR_MIN_TENSION_LINK: usize = 28;
/// The located extremes' quantities after the links (`extremes::EXTRA_VALUES`: the tension
/// at Ĉ, the clearances to Ĉ and to P̄), extra e at the step's start `SR_X_V0 + e` and end
/// `SR_X_V1 + e`, its best hint (signed by its sense) and time at `SR_X_HINT + 2e`, `+ 1`, its
/// candidate excess at `SR_X_CAND + e`; the points of the candidate being located (time,
/// signed value) at `SR_X_POINTS + 2p`, `+ 1`, p < `MAX_STEP_POINTS`.
pub const SR_X_V0: usize = 29;
pub const SR_X_V1: usize = 32;
pub const SR_X_HINT: usize = 35;
pub const SR_X_CAND: usize = 41;
pub const SR_X_POINTS: usize = 44;
/// A candidate's points: the step's two ends and its probes.
pub const MAX_STEP_POINTS: usize = 2 + crate::extremes::MAX_PROBES_PER_CANDIDATE;
pub const N_SREAL: usize = SR_X_POINTS + 2 * MAX_STEP_POINTS;
/// `extremes::EXTRA_VALUES`, `MAX_PROBES_PER_CANDIDATE`, `MAX_PROBES_PER_STEP`, `GOLDEN`,
/// `VERTEX_AT_BEST` for the kernel.
pub const EXTRA_VALUES: usize = crate::extremes::EXTRA_VALUES;
pub const MAX_PROBES_PER_CANDIDATE: usize = crate::extremes::MAX_PROBES_PER_CANDIDATE;
pub const MAX_PROBES_PER_STEP: usize = crate::extremes::MAX_PROBES_PER_STEP;
pub const GOLDEN: f64 = crate::extremes::GOLDEN;
pub const VERTEX_AT_BEST: f64 = crate::extremes::VERTEX_AT_BEST;

// ---- simulate.wgsl: the u32 driver slots (`suint`) ----
pub const SU_STATUS: usize = 0;
pub const SU_REASON: usize = 1;
pub const SU_STEPS: usize = 2;
pub const SU_REJECTED: usize = 3;
pub const SU_RHS_EVALS: usize = 4;
pub const SU_THREE_PASS: usize = 5;
pub const SU_STABLE: usize = 6;
pub const SU_NEGATIVE_V: usize = 7;
pub const SU_RELEASED_P: usize = 8;
pub const SU_RELEASED_C: usize = 9;
pub const SU_NEXT_SAMPLE: usize = 10;
pub const SU_EVENTS: usize = 11;
pub const SU_FAIL_DETAIL: usize = 12;
pub const SU_NEXT_ID: usize = 13;
pub const SU_RESUME: usize = 14;
/// The evaluations of located extremes (`RunEnd::extreme_probe_evals`).
pub const SU_EXTREME_PROBES: usize = 15;
/// The phases entered while tracing (`trace_phase`; records beyond the capacity are dropped).
pub const SU_TRACE_N: usize = 16;
pub const N_SUINT: usize = 17;

// ---- simulate.wgsl: a phase record (`phase_trace`, crate::simulate::trace::PhaseRecord) ----
pub const TR_PHASE: usize = 0;
pub const TR_T: usize = 1;
pub const TR_H: usize = 2;
pub const TR_STEPS: usize = 3;
pub const TR_REJECTED: usize = 4;
pub const TR_N_LINKS: usize = 5;
pub const TR_C_MODE: usize = 6;
pub const TR_PAYOUT_COMMITTED: usize = 7;
pub const TR_EVENTS: usize = 8;
pub const TR_T1: usize = 9;
pub const TR_H_TRY: usize = 10;
pub const TR_T_STOP: usize = 11;
pub const TR_LANDING: usize = 12;
pub const TR_EN: usize = 13;
pub const TR_DRIFT: usize = 14;
pub const TR_KIND: usize = 15;
/// N_STATE_EVENTS slots: the located time of state event k, or −1 (not located on the step).
pub const TR_FIRED_T: usize = 16;
pub const TR_DUE: usize = TR_FIRED_T + N_STATE_EVENTS as usize;
pub const TR_TIME_EVENTS: usize = TR_DUE + 1;
pub const TR_AT_BREAKPOINT: usize = TR_DUE + 2;
pub const TR_E1_TENSION_C: usize = TR_DUE + 3;
pub const TRACE_FIELDS: usize = TR_DUE + 4;

// ---- simulate.wgsl: SU_STATUS ----
pub const ST_NEW: u32 = 0;
pub const ST_RUNNING: u32 = 1;
pub const ST_OK: u32 = 2;
pub const ST_FAILED: u32 = 3;

// ---- simulate.wgsl: SU_REASON (and its detail, SU_FAIL_DETAIL): `FAIL_*`, `SING_*`, owned by
// crate::failure (re-exported above) ----

// ---- the stage test kernels (kernel_integrate.wgsl, kernel_events.wgsl) ----
/// Real arguments and results per case.
pub const STAGE_ARGS: usize = 8;
pub const STAGE_OUT: usize = 16;
pub const STAGE_OP_COPY_YBANK: u32 = 1;
pub const STAGE_OP_COPY_FBANK: u32 = 2;
pub const STAGE_OP_PROJECT_LINKS: u32 = 3;
pub const STAGE_OP_ERROR_NORM: u32 = 4;
pub const STAGE_OP_FIFTH_ROOT: u32 = 5;
pub const STAGE_OP_STEP_FACTOR: u32 = 6;
pub const STAGE_OP_STAGE_DT: u32 = 7;
pub const STAGE_OP_STAGE_ARG: u32 = 8;
pub const STAGE_OP_MERSON_FINISH: u32 = 9;
pub const STAGE_OP_HERMITE: u32 = 10;
pub const STAGE_OP_Y_LEN: u32 = 11;
pub const STAGE_OP_TS5_STAGE_TIME: u32 = 12;
pub const STAGE_OP_TS5_STAGE_ARG: u32 = 13;
pub const STAGE_OP_TS5_SOLUTION: u32 = 14;
pub const STAGE_OP_TS5_ERROR_NORM: u32 = 15;
pub const STAGE_OP_TS5_DENSE: u32 = 16;
pub const STAGE_OP_TS5_BANK: u32 = 17;
pub const STAGE_EV_LINK_LENGTH: u32 = 101;
pub const STAGE_EV_SET_LINK: u32 = 102;
pub const STAGE_EV_RELEASE_S: u32 = 103;
pub const STAGE_EV_SCHEDULED_LENGTH: u32 = 104;
pub const STAGE_EV_PAYOUT_C: u32 = 105;
pub const STAGE_EV_TIP_POSITION: u32 = 106;
pub const STAGE_EV_IS_ACTIVE: u32 = 107;
pub const STAGE_EV_EVENT_FUNCTION: u32 = 108;
pub const STAGE_EV_TIP_KINEMATICS: u32 = 109;
pub const STAGE_EV_CAPACITY_OK: u32 = 110;
pub const STAGE_EV_RELEASE_P: u32 = 111;
pub const STAGE_EV_SPLIT_C: u32 = 112;
pub const STAGE_EV_COMMIT_GROWTH: u32 = 113;
pub const STAGE_EV_PAYOUT_UNDECIDED: u32 = 114;
pub const STAGE_EV_HOLDING_PROBE: u32 = 115;
pub const STAGE_EV_DECIDE_PAYOUT: u32 = 116;
pub const STAGE_EV_ARREST: u32 = 117;
pub const STAGE_EV_CONTAINER_EMPTY: u32 = 118;
pub const STAGE_EV_ELASTIC_PROBE_DELTA: u32 = 119;
pub const STAGE_EV_ELASTIC_PROBE: u32 = 120;
pub const STAGE_EV_ELASTIC_ARREST: u32 = 121;
pub const STAGE_EV_DISCONNECT_C: u32 = 122;
pub const STAGE_EV_DISCONNECT_P: u32 = 123;

// the slot budgets hold: every slot lies inside its table
const _: () = {
    assert!(SR_FAIL_X < SR_MAX_TENSION_BEFORE_EMPTY);
    assert!(SR_MIN_TENSION_LINK < SR_X_V0);
    assert!(SR_X_V0 + crate::extremes::EXTRA_VALUES == SR_X_V1);
    assert!(SR_X_V1 + crate::extremes::EXTRA_VALUES == SR_X_HINT);
    assert!(SR_X_HINT + 2 * crate::extremes::EXTRA_VALUES == SR_X_CAND);
    assert!(SR_X_CAND + crate::extremes::EXTRA_VALUES == SR_X_POINTS);
    assert!(SU_EXTREME_PROBES < N_SUINT);
    assert!(LR_SLACK_S < LR_MAX && LR_MIN_AFTER_EMPTY_S < LR_V0);
    assert!(LR_HINT + 4 == LR_CAND && LR_CAND + 2 == N_LR);
    assert!(REC_PAYOUT_FREEZE == N_STATE_EVENTS);
};

// ---- the maps between the Rust enums and their codes: each code decodes, or is an error ----

fn unknown(what: &str, code: u32) -> GpuError {
    GpuError::Layout(format!(
        "the kernel returned {what} code {code}, which is none"
    ))
}

/// The kernel code of a container mode (`DeploymentCoeffs::c_mode`). The elastic line's
/// state (its nodes, `Modes::line`) is not packed: the kernel starts the line itself at the
/// emptying, so a deployment handed over in that mode is an error, not a default.
pub fn c_mode_code(m: CMode) -> Result<u32, GpuError> {
    Ok(match m {
        CMode::Holding => C_HOLDING,
        CMode::Paying => C_PAYING,
        CMode::Exhausted => C_EXHAUSTED,
        CMode::Disconnected => C_DISCONNECTED,
        CMode::Elastic => C_ELASTIC,
        CMode::ElasticLine => {
            return Err(GpuError::Layout(
                "a state already on the elastic line cannot be packed (the kernel starts the line at the emptying)".into(),
            ))
        }
    })
}

/// The container mode of a kernel code ([`c_mode_code`]'s inverse).
pub fn c_mode_of(code: u32) -> Result<CMode, GpuError> {
    Ok(match code {
        C_HOLDING => CMode::Holding,
        C_PAYING => CMode::Paying,
        C_EXHAUSTED => CMode::Exhausted,
        C_DISCONNECTED => CMode::Disconnected,
        C_ELASTIC => CMode::Elastic,
        C_ELASTIC_LINE => CMode::ElasticLine,
        _ => return Err(unknown("a container mode", code)),
    })
}

/// The kernel code of a link's origin (`LR_ORIGIN`).
pub fn origin_code(o: Origin) -> u32 {
    match o {
        Origin::Initial => ORIGIN_INITIAL,
        Origin::C => ORIGIN_C,
        Origin::P => ORIGIN_P,
    }
}

/// The origin of a kernel code ([`origin_code`]'s inverse).
pub fn origin_of(code: u32) -> Result<Origin, GpuError> {
    Ok(match code {
        ORIGIN_INITIAL => Origin::Initial,
        ORIGIN_C => Origin::C,
        ORIGIN_P => Origin::P,
        _ => return Err(unknown("a link origin", code)),
    })
}

// ---- simulate.wgsl: the driver's phase codes (`DriverState::pc`, `P_*`) ----

/// The kernel driver's continuations of the CPU driver's phases, after [`Phase::ALL`] in
/// code order. The kernel has one evaluate() call site, so a phase that needs an evaluation
/// returns to it and goes on in a continuation named after it: `_GOT` (the evaluation came
/// back), `_DONE` (an integrator step the phase started is over), `_NEXT` (the next round of
/// the phase's own loop, so that the phase's code marks its entry alone: the phase trace,
/// `crate::simulate::trace`). `None`: the stages of such a step (`Sim::step`,
/// `Sim::sub_step`), which several phases start.
pub const KERNEL_CONTINUATIONS: &[(&str, Option<Phase>)] = &[
    ("START_HOLD_GOT", Some(Phase::Start)),
    ("START_F0_GOT", Some(Phase::Start)),
    ("START_DONE", Some(Phase::Start)),
    ("TRIAL_STEP_DONE", Some(Phase::TrialStep)),
    ("TRIAL_STEP_GOT", Some(Phase::TrialStep)),
    ("MERSON_STAGE", None),
    ("MERSON_STAGE_GOT", None),
    ("TSIT5_STAGE", None),
    ("TSIT5_STAGE_GOT", None),
    ("EXPLICIT_STAGE", None),
    ("EXPLICIT_STAGE_GOT", None),
    ("LOCATE_NEXT", Some(Phase::Locate)),
    ("LOCATE_STEP_DONE", Some(Phase::Locate)),
    ("LOCATE_GOT", Some(Phase::Locate)),
    ("LOCATE_DENSE_NEXT", Some(Phase::LocateDense)),
    ("LOCATE_DENSE_GOT", Some(Phase::LocateDense)),
    ("LOCATE_EXACT_STEP_DONE", Some(Phase::LocateDense)),
    ("LOCATE_EXACT_GOT", Some(Phase::LocateDense)),
    ("STEP_TO_EVENT_DONE", Some(Phase::StepToEvent)),
    ("STEP_TO_EVENT_GOT", Some(Phase::StepToEvent)),
    ("RECORD_SAMPLES_NEXT", Some(Phase::RecordSamples)),
    ("RECORD_SAMPLES_GOT", Some(Phase::RecordSamples)),
    ("LOCATE_EXTREMES_NEXT", Some(Phase::LocateExtremes)),
    ("LOCATE_EXTREMES_GOT", Some(Phase::LocateExtremes)),
    ("APPLY_EVENTS_GOT", Some(Phase::ApplyEvents)),
    ("LINE_START_GOT", Some(Phase::ApplyEvents)),
    ("DECIDE_PAYOUT_GOT", Some(Phase::DecidePayout)),
    ("AFTER_EVENTS_GOT", Some(Phase::AfterEvents)),
    ("AFTER_EVENTS_F0_GOT", Some(Phase::AfterEvents)),
];

/// A phase of the kernel's driver: its code's name (`P_` + this) and the CPU phase it runs or
/// continues (see [`KERNEL_CONTINUATIONS`]).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct KernelPhase {
    pub name: String,
    pub of: Option<Phase>,
}

/// Every kernel phase, its code the index: the CPU's phases ([`Phase::ALL`], `P_START`,
/// `P_TRIAL_STEP`, …), then their continuations.
pub fn kernel_phases() -> Vec<KernelPhase> {
    let own = Phase::ALL.iter().map(|&p| KernelPhase {
        name: p.name().to_uppercase(),
        of: Some(p),
    });
    let continued = KERNEL_CONTINUATIONS.iter().map(|&(name, of)| KernelPhase {
        name: name.to_string(),
        of,
    });
    own.chain(continued).collect()
}

/// The kernel phase of a code (`DriverState::pc`, a loop-guard failure's detail).
pub fn kernel_phase(code: u32) -> Result<KernelPhase, GpuError> {
    kernel_phases()
        .into_iter()
        .nth(code as usize)
        .ok_or_else(|| unknown("a driver phase", code))
}
