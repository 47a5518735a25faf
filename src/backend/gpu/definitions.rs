//! Every definition the WGSL kernels share with Rust, as tables read from the Rust items
//! (constants and codes, struct layouts member by member), and the WGSL text generated from
//! them into every composed kernel (`#import codes`, [`generated_codes`]). It sits above the
//! modules whose items it lists (layout, driver, wind, the simulate kernel's parameters) and
//! below the shader composition, so that no module of the backend imports back up.

use bytemuck::Zeroable;

use super::layout::{
    wgsl_fields, wgsl_of, DeploymentCoeffs, Dims, EvalInfo, GpuReal, PathCoeffs, ProfileCoeffs,
    SplineCoeffs, TrackCoeffs,
};

/// A constant shared with the WGSL, generated there (`definitions::generated_codes`;
/// `tests/gpu_layout.rs` reads its value back from every kernel).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedConst {
    pub name: &'static str,
    /// The Rust value (integers exactly).
    pub value: f64,
    /// A `Real` constant (compared after rounding to the kernel precision), else a `u32`.
    pub real: bool,
}

macro_rules! shared_consts {
    (ints: $($i:ident),* ; reals: $($r:ident),* $(,)?) => {
        &[
            $(SharedConst { name: stringify!($i), value: super::codes::$i as f64, real: false },)*
            $(SharedConst { name: stringify!($r), value: super::codes::$r, real: true },)*
        ]
    };
}

/// Every constant shared with the WGSL, taken from the Rust items of the same name
/// ([`super::codes`]).
pub const SHARED_CONSTANTS: &[SharedConst] = shared_consts!(
    ints: Y_HEAD, Y_PER_LINK, WS_PER_LINK,
    TIP_TRACK, TIP_FIXED, TIP_PATH, TIP_FREE,
    SOLVER_THREE_PASS, SOLVER_STABLE, SOLVER_AUTO,
    C_HOLDING, C_PAYING, C_EXHAUSTED, C_DISCONNECTED, C_ELASTIC, C_ELASTIC_LINE,
    STATUS_OK, STATUS_KINK, STATUS_SLOPE, STATUS_NONFINITE, STATUS_PIVOT, SING_SEGMENT_COLLAPSED,
    USED_NONE, USED_THREE_PASS, USED_STABLE,
    EV_RELEASE_P, EV_SPLIT_C, EV_CONTAINER_EMPTY, EV_PAYOUT_STOP, EV_PAYOUT_START,
    N_STATE_EVENTS, REC_PAYOUT_FREEZE, REC_DISCONNECT_C, REC_DISCONNECT_P,
    PAYOUT_NONE, PAYOUT_STARTED, PAYOUT_STOPPED,
    N_YBANKS, N_FBANKS, N_FBANKS_TSIT5, INTEGRATOR_MERSON, INTEGRATOR_TSIT5,
    MAX_SCHEDULE, MAX_BREAKPOINTS, EVENT_FIELDS,
    LR_PEAK, LR_PEAK_S, LR_RELEASED_S, LR_ID, LR_ORIGIN, LR_TENSION, LR_FIRST_SEG, LR_SLACK_S,
    LR_MAX, LR_MAX_S, LR_MIN, LR_MIN_S, LR_MAX_AFTER_EMPTY, LR_MAX_AFTER_EMPTY_S, LR_MIN_AFTER_EMPTY,
    LR_MIN_AFTER_EMPTY_S, LR_V0, LR_V1, LR_HINT, LR_CAND, N_LR,
    ORIGIN_INITIAL, ORIGIN_C, ORIGIN_P, SERIES_FIELDS,
    SR_T, SR_H, SR_PAYOUT_COMMITTED, SR_E0_TENSION_C, SR_MAX_TIP_DRIFT, SR_MAX_ROD_DRIFT,
    SR_PAYOUT_START, SR_CONTAINER_EMPTY, SR_ARREST_IMPULSE, SR_ARREST_LOSS, SR_MAX_TENSION_C,
    SR_T_MAX_TENSION_C, SR_MAX_TENSION, SR_MIN_CLEAR_C, SR_MIN_CLEAR_P, SR_MAX_TURNING,
    SR_MAX_RESIDUAL, SR_FAIL_T, SR_FAIL_X,
    SR_MAX_TENSION_BEFORE_EMPTY, SR_MAX_TENSION_AFTER_EMPTY, SR_ELASTIC_PROBE_TBAR,
    SR_ELASTIC_PROBE_LDDOT, SR_LINE_STABLE_STEP, SR_T_MAX_TENSION, SR_MAX_TENSION_LINK,
    SR_MIN_TENSION, SR_T_MIN_TENSION, SR_MIN_TENSION_LINK, SR_X_V0, SR_X_V1, SR_X_HINT,
    SR_X_CAND, SR_X_POINTS, MAX_STEP_POINTS, N_SREAL, EXTRA_VALUES, MAX_PROBES_PER_CANDIDATE, MAX_PROBES_PER_STEP,
    SU_STATUS, SU_REASON, SU_STEPS, SU_REJECTED, SU_RHS_EVALS, SU_THREE_PASS, SU_STABLE,
    SU_NEGATIVE_V, SU_RELEASED_P, SU_RELEASED_C, SU_NEXT_SAMPLE, SU_EVENTS, SU_FAIL_DETAIL,
    SU_NEXT_ID, SU_RESUME, SU_EXTREME_PROBES, SU_TRACE_N, N_SUINT,
    TR_PHASE, TR_T, TR_H, TR_STEPS, TR_REJECTED, TR_N_LINKS, TR_C_MODE, TR_PAYOUT_COMMITTED,
    TR_EVENTS, TR_T1, TR_H_TRY, TR_T_STOP, TR_LANDING, TR_EN, TR_DRIFT, TR_KIND, TR_FIRED_T,
    TR_DUE, TR_TIME_EVENTS, TR_AT_BREAKPOINT, TR_E1_TENSION_C, TRACE_FIELDS,
    ST_NEW, ST_RUNNING, ST_OK, ST_FAILED,
    FAIL_NONE, FAIL_SINGULAR, FAIL_CAPACITY, FAIL_UNDERFLOW, FAIL_MAX_STEPS, FAIL_NONFINITE,
    FAIL_ROD_DRIFT, FAIL_TIP_DRIFT, FAIL_THREE_PASS, FAIL_LOCATE, FAIL_LOOP_LIMIT,
    FAIL_ELASTIC_INERTIA, FAIL_ELASTIC_COLLAPSE, FAIL_LINE_CAPACITY, SING_PERPENDICULAR,
    MAX_PROFILE_POINTS, MAX_SPLINE_KNOTS, MAX_SINE_TERMS,
    TURBULENCE_MODES, MAX_GUSTS, WIND_MODE_REALS, WIND_GUST_REALS,
    WIND_PROFILE_NONE, WIND_PROFILE_POWER, WIND_PROFILE_LOG,
    PATH_FIXED, PATH_ORBIT, PATH_SPLINE, TRACK_SINES, TRACK_SPLINE,
    STAGE_ARGS, STAGE_OUT, STAGE_OP_COPY_YBANK, STAGE_OP_COPY_FBANK, STAGE_OP_PROJECT_LINKS,
    STAGE_OP_ERROR_NORM, STAGE_OP_FIFTH_ROOT, STAGE_OP_STEP_FACTOR, STAGE_OP_STAGE_DT,
    STAGE_OP_STAGE_ARG, STAGE_OP_MERSON_FINISH, STAGE_OP_HERMITE, STAGE_OP_Y_LEN,
    STAGE_OP_TS5_STAGE_TIME, STAGE_OP_TS5_STAGE_ARG, STAGE_OP_TS5_SOLUTION, STAGE_OP_TS5_ERROR_NORM,
    STAGE_OP_TS5_DENSE, STAGE_OP_TS5_BANK,
    STAGE_EV_LINK_LENGTH, STAGE_EV_SET_LINK, STAGE_EV_RELEASE_S, STAGE_EV_SCHEDULED_LENGTH,
    STAGE_EV_PAYOUT_C, STAGE_EV_TIP_POSITION, STAGE_EV_IS_ACTIVE, STAGE_EV_EVENT_FUNCTION,
    STAGE_EV_TIP_KINEMATICS, STAGE_EV_CAPACITY_OK, STAGE_EV_RELEASE_P, STAGE_EV_SPLIT_C,
    STAGE_EV_COMMIT_GROWTH, STAGE_EV_PAYOUT_UNDECIDED, STAGE_EV_HOLDING_PROBE,
    STAGE_EV_DECIDE_PAYOUT, STAGE_EV_ARREST, STAGE_EV_CONTAINER_EMPTY,
    STAGE_EV_ELASTIC_PROBE_DELTA, STAGE_EV_ELASTIC_PROBE, STAGE_EV_ELASTIC_ARREST,
    STAGE_EV_DISCONNECT_C, STAGE_EV_DISCONNECT_P;
    reals: AUTO_MAX_RESIDUAL, CROSSING_MARGIN, SEGMENT_LENGTH_SLACK, STABLE_STEP_SAFETY, LOCATE_MARGIN, SPLIT_SLACK_M, THREE_PASS_FAIL_RESIDUAL, GOLDEN, VERTEX_AT_BEST,
    TS5_C2, TS5_C3, TS5_C4, TS5_C5, TS5_C6, TS5_A21, TS5_A31, TS5_A32, TS5_A41, TS5_A42,
    TS5_A43, TS5_A51, TS5_A52, TS5_A53, TS5_A54, TS5_A61, TS5_A62, TS5_A63, TS5_A64, TS5_A65,
    TS5_B1, TS5_B2, TS5_B3, TS5_B4, TS5_B5, TS5_B6, TS5_BT1, TS5_BT2, TS5_BT3, TS5_BT4, TS5_BT5,
    TS5_BT6, TS5_BT7, TS5_R10, TS5_R11, TS5_R12, TS5_R13, TS5_R20, TS5_R21, TS5_R22, TS5_R23,
    TS5_R30, TS5_R31, TS5_R32, TS5_R33, TS5_R40, TS5_R41, TS5_R42, TS5_R43, TS5_R50, TS5_R51,
    TS5_R52, TS5_R53, TS5_R60, TS5_R61, TS5_R62, TS5_R63, TS5_R70, TS5_R71, TS5_R72, TS5_R73,
);

/// Name prefixes (and whole names) of the shared constants: a WGSL constant that matches one
/// but is not in [`SHARED_CONSTANTS`] fails `tests/gpu_layout.rs` (the WGSL-only codes —
/// banks `YB_`/`FB_`, phases `P_`, `RES_`, `TIPC_`, `BASE_` — match none).
pub const SHARED_PREFIXES: &[&str] = &[
    "SR_",
    "TR_",
    "TRACE_",
    "SU_",
    "LR_",
    "EV_",
    "REC_",
    "FAIL_",
    "SING_",
    "PATH_",
    "TRACK_",
    "TIP_",
    "C_",
    "ST_",
    "SOLVER_",
    "STATUS_",
    "USED_",
    "ORIGIN_",
    "N_",
    "MAX_",
    "Y_HEAD",
    "Y_PER_LINK",
    "WS_PER_LINK",
    "EVENT_FIELDS",
    "SERIES_FIELDS",
    "STAGE_",
    "PAYOUT_",
    "INTEGRATOR_",
    "TS5_",
    "TURBULENCE_",
    "WIND_",
];

/// One member of a shared struct: byte offset and size in the kernel precision.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SharedMember {
    pub name: String,
    pub offset: usize,
    pub size: usize,
}

/// A struct shared with the WGSL (the same name there), as Rust lays it out.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SharedStruct {
    pub name: &'static str,
    pub size: usize,
    pub members: Vec<SharedMember>,
    /// Its WGSL declaration's members, (name, type): the generated declaration
    /// (`definitions::generated_codes`).
    pub fields: Vec<(String, String)>,
}

/// A Rust `pad: [u32; k]` is WGSL's `pad0` … `pad{k−1}` (WGSL has no arrays of u32 that
/// pack like Rust's within a struct of this kind); every other member keeps its name.
fn shared_member(name: &str, offset: usize, size: usize) -> Vec<SharedMember> {
    if name == "pad" && size > 4 {
        return (0..size / 4)
            .map(|i| SharedMember {
                name: format!("pad{i}"),
                offset: offset + 4 * i,
                size: 4,
            })
            .collect();
    }
    vec![SharedMember {
        name: name.to_string(),
        offset,
        size,
    }]
}

macro_rules! shared_struct {
    ($name:ident, $t:ty; $($f:ident),* $(,)?) => {{
        let z: $t = Zeroable::zeroed();
        // a pattern without `..`: a field added to the Rust struct but not listed here fails
        // the build
        let $name { $($f: _),* } = z;
        let mut members = Vec::new();
        let mut fields = Vec::new();
        $( members.extend(shared_member(
            stringify!($f),
            std::mem::offset_of!($t, $f),
            std::mem::size_of_val(&z.$f),
        ));
        fields.extend(wgsl_fields(
            stringify!($f),
            wgsl_of(&z.$f),
            std::mem::size_of_val(&z.$f),
        )); )*
        SharedStruct { name: stringify!($name), size: std::mem::size_of::<$t>(), members, fields }
    }};
}

/// Every struct shared with the WGSL, laid out for the real type `R`, member by member
/// (`std::mem::offset_of!` on the `#[repr(C)]` Rust structs).
pub fn shared_structs<R: GpuReal>() -> Vec<SharedStruct> {
    use super::driver::{DriverEval, DriverState};
    use super::kernel_params::{SimConstants, SimParams};
    use super::wind::WindCoeffs;
    // the driver's saved state lists its members from its own declaration (driver.rs)
    let driver_state = SharedStruct {
        name: "DriverState",
        size: std::mem::size_of::<DriverState<R>>(),
        members: DriverState::<R>::members()
            .into_iter()
            .flat_map(|(name, offset, size)| shared_member(name, offset, size))
            .collect(),
        fields: DriverState::<R>::fields(),
    };
    let eval = SharedStruct {
        name: "Eval",
        size: std::mem::size_of::<DriverEval<R>>(),
        members: DriverEval::<R>::members()
            .into_iter()
            .flat_map(|(name, offset, size)| shared_member(name, offset, size))
            .collect(),
        fields: DriverEval::<R>::fields(),
    };
    vec![
        driver_state,
        eval,
        shared_struct!(ProfileCoeffs, ProfileCoeffs<R>; n, pad, t, value),
        shared_struct!(SplineCoeffs, SplineCoeffs<R>; n, pad, knot, point, m),
        shared_struct!(PathCoeffs, PathCoeffs<R>;
            kind, profile, spline, pad, origin, radius_a, radius_b, climb),
        shared_struct!(TrackCoeffs, TrackCoeffs<R>; kind, spline, n_y, n_z, y_terms, z_terms),
        shared_struct!(DeploymentCoeffs, DeploymentCoeffs<R>;
            c_path, track, release_rate, tip_kind, tip_path, solver, n_links, c_mode,
            p_connected, wind_field, n_nodes, line_c_cut, t, tip_hint, rho, diameter, drag_normal, drag_tangential,
            bending_stiffness, bending_damping, gravity, air_density, wind, release_s0,
            tension_limit, three_pass_max_turning, axial_stiffness_n, elastic_rest_length_m,
            elastic_stiffness_n_per_m, pad_r),
        shared_struct!(EvalInfo, EvalInfo<R>;
            status, solver, pad, tension_c, lddot, turning, residual, release_speed, tip_drift,
            tip_param, tip_force),
        shared_struct!(Dims, Dims; n_deployments, max_links, pad),
        shared_struct!(WindCoeffs, WindCoeffs<R>;
            n_modes, n_gusts, profile, pad, mean, profile_param, reference_height_m,
            ground_height_m, station_spacing_m, gust_speed, gusts, modes),
        shared_struct!(SimConstants, SimConstants<R>;
            n_samples, max_events, steps_per_dispatch, max_steps, record_series, loop_budget,
            loop_cost_fixed, loop_cost_per_link, loop_cost_per_node, integrator, guard_probe, locate_extremes, trace_capacity, pad, rtol, atol, event_tol, initial_step, min_step,
            max_step, t_end, max_tip_drift, clearance_near_field, rod_drift_limit),
        shared_struct!(SimParams, SimParams<R>;
            max_links, n_schedule, n_breakpoints, flags, container, split_length, disconnect_c,
            disconnect_p, axial_damping_ns, elastic_segment_m, elastic_segment_damping, pad_r,
            schedule, breakpoints),
    ]
}

/// The WGSL definitions generated from Rust, one module every kernel imports (through
/// prelude.wgsl, after `Real`): every shared constant of [`SHARED_CONSTANTS`]
/// (`u32` codes, slots and sizes; `Real` tolerances and tableaux, written with the shortest
/// decimal that reads back as the same f64), every shared struct of
/// [`shared_structs`] (members as Rust declares them) and the driver's phase codes
/// ([`super::codes::kernel_phases`]). No `.wgsl` file declares one of these by hand
/// (`tests/gpu_layout.rs` lists any that does).
pub fn generated_codes() -> &'static str {
    static CODES: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    CODES.get_or_init(|| {
        use std::fmt::Write;
        let mut out = String::from(
            "// generated from Rust by src/backend/gpu/shader.rs generated_codes(): not a file\n",
        );
        for c in SHARED_CONSTANTS {
            if c.real {
                // {:?} is the shortest decimal that parses back to the same f64
                writeln!(out, "const {}: Real = {:?};", c.name, c.value).unwrap();
            } else {
                writeln!(out, "const {}: u32 = {}u;", c.name, c.value as u32).unwrap();
            }
        }
        for st in shared_structs::<f64>() {
            writeln!(out, "struct {} {{", st.name).unwrap();
            for (name, ty) in &st.fields {
                writeln!(out, "    {name}: {ty},").unwrap();
            }
            out.push_str("}\n");
        }
        out.push_str("// the driver's phases (DriverState::pc): codes::kernel_phases\n");
        for (code, p) in super::codes::kernel_phases().iter().enumerate() {
            writeln!(out, "const P_{}: u32 = {code}u;", p.name).unwrap();
        }
        // the driver's own phases (Phase::ALL) come first: the codes below this one
        writeln!(
            out,
            "const P_FIRST_CONTINUATION: u32 = {}u;",
            crate::simulate::phase::Phase::ALL.len()
        )
        .unwrap();
        out
    })
}
