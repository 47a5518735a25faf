//! The codes and slot numbers the kernels share with the host: the single source of every
//! WGSL `const` of these names (`shaders/*.wgsl` repeat them, and `tests/gpu_layout.rs`
//! checks every repetition against this file by naga reflection, in both directions, through
//! the table [`super::layout::SHARED_CONSTANTS`]).
//!
//! Slots index the per-deployment driver stores of the simulate kernel (`sreal`, `suint`,
//! `link_records`), structure-of-arrays: slot s of deployment d at `[s * n + d]`.

pub use super::dynamics::WS_PER_LINK;
pub use super::layout::{
    MAX_PROFILE_POINTS, MAX_SINE_TERMS, MAX_SPLINE_KNOTS, PATH_FIXED, PATH_ORBIT, PATH_SPLINE,
    TIP_FIXED, TIP_FREE, TIP_PATH, TIP_TRACK, TRACK_SINES, TRACK_SPLINE,
};
pub use crate::dynamics::rhs::AUTO_MAX_RESIDUAL;
pub use crate::events::CROSSING_MARGIN;
pub use crate::state::{Y_HEAD, Y_PER_LINK};

// ---- dynamics.wgsl: DeploymentCoeffs::solver, ::c_mode; EvalInfo::status, ::solver ----
pub const SOLVER_THREE_PASS: u32 = 0;
pub const SOLVER_STABLE: u32 = 1;
pub const SOLVER_AUTO: u32 = 2;
pub const C_HOLDING: u32 = 0;
pub const C_PAYING: u32 = 1;
pub const C_EXHAUSTED: u32 = 2;
pub const C_DISCONNECTED: u32 = 3;
pub const C_ELASTIC: u32 = 4;
pub const STATUS_OK: u32 = 0;
pub const STATUS_KINK: u32 = 1;
pub const STATUS_SLOPE: u32 = 2;
pub const STATUS_NONFINITE: u32 = 3;
pub const STATUS_PIVOT: u32 = 4;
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
pub const N_FBANKS: usize = 5;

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
pub const N_LR: usize = 6;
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
pub const N_SREAL: usize = 23;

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
pub const N_SUINT: usize = 15;

// ---- simulate.wgsl: SU_STATUS ----
pub const ST_NEW: u32 = 0;
pub const ST_RUNNING: u32 = 1;
pub const ST_OK: u32 = 2;
pub const ST_FAILED: u32 = 3;

// ---- simulate.wgsl: SU_REASON (and its detail, SU_FAIL_DETAIL), see failure::FailReason ----
pub const FAIL_NONE: u32 = 0;
/// detail: the EvalInfo status, or SING_*
pub const FAIL_SINGULAR: u32 = 1;
pub const FAIL_CAPACITY: u32 = 2;
/// x: h
pub const FAIL_UNDERFLOW: u32 = 3;
pub const FAIL_MAX_STEPS: u32 = 4;
pub const FAIL_NONFINITE: u32 = 5;
/// x: the drift
pub const FAIL_ROD_DRIFT: u32 = 6;
/// x: the drift
pub const FAIL_TIP_DRIFT: u32 = 7;
pub const FAIL_THREE_PASS: u32 = 8;
/// detail: the event kind; t, x: the final bracket
pub const FAIL_LOCATE: u32 = 9;
/// detail: the driver phase
pub const FAIL_LOOP_LIMIT: u32 = 10;
/// x: M_eff
pub const FAIL_ELASTIC_INERTIA: u32 = 11;
pub const FAIL_ELASTIC_COLLAPSE: u32 = 12;
/// A FAIL_SINGULAR detail beyond the EvalInfo statuses: a released link ⟂ TP (Eq. 42).
pub const SING_PERPENDICULAR: u32 = 100;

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
pub const STAGE_OP_NEVER: u32 = u32::MAX;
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
    assert!(SR_ELASTIC_PROBE_LDDOT < N_SREAL);
    assert!(SU_RESUME < N_SUINT);
    assert!(LR_TENSION < N_LR);
    assert!(REC_PAYOUT_FREEZE == N_STATE_EVENTS);
};
