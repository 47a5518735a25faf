//! The simulate kernel's `DriverState` (shaders/simulate.wgsl) and its `Eval`, declared here
//! once: everything the kernel's driver needs between two evaluations, saved whole in the
//! `driver` buffer (group 2, binding 8) when a dispatch stops inside a pass and restored whole
//! by the next. The host only sizes and zeroes that buffer; the WGSL declarations are
//! generated from these ([`DriverState::fields`], `definitions::generated_codes`), and
//! `tests/gpu_driver_layout.rs` compares [`DriverState::members`] and [`DriverEval::members`]
//! with what naga makes of them (every member's name, offset and size, and the struct's size,
//! in both precisions).

use super::layout::{wgsl_fields, GpuReal, WgslType};

/// (member name, byte offset, byte size), in declaration order.
pub type Member = (&'static str, usize, usize);

/// Declares a `#[repr(C)]` struct generic over the kernel's real type and its
/// `members()` list from the same field list, so the two cannot disagree.
macro_rules! host_struct {
    ($(#[$m:meta])* pub struct $name:ident<R> { $($(#[$fm:meta])* pub $f:ident: $t:ty,)* }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct $name<R> {
            $($(#[$fm])* pub $f: $t,)*
        }

        impl<R: GpuReal> $name<R> {
            /// The members as laid out in memory (see [`Member`]).
            pub fn members() -> Vec<Member> {
                let x = Self::default();
                let base = &x as *const Self as usize;
                vec![$((
                    stringify!($f),
                    &x.$f as *const $t as usize - base,
                    std::mem::size_of::<$t>(),
                ),)*]
            }

            /// The WGSL declaration's members, (name, type).
            pub fn fields() -> Vec<(String, String)> {
                let mut out = Vec::new();
                $( out.extend(wgsl_fields(
                    stringify!($f),
                    <$t as WgslType>::wgsl(),
                    std::mem::size_of::<$t>(),
                )); )*
                out
            }
        }
    };
}

/// WGSL `vec2<u32>`: 8-byte aligned (so a struct holding one is too, in both precisions).
#[repr(C, align(8))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vec2U32(pub [u32; 2]);

impl WgslType for Vec2U32 {
    fn wgsl() -> String {
        "vec2<u32>".into()
    }
}

impl<R> WgslType for DriverEval<R> {
    fn wgsl() -> String {
        "Eval".into()
    }
}

host_struct! {
    /// WGSL `Eval`: one evaluation's result as the driver keeps it.
    pub struct DriverEval<R> {
        pub status: u32,
        pub solver: u32,
        pub tension_c: R,
        pub turning: R,
        pub residual: R,
        pub release_speed: R,
        pub tip_drift: R,
        pub tip_param: R,
        /// max(0, finite link tensions): the recorder's max_t
        pub max_t: R,
    }
}

host_struct! {
    /// WGSL `DriverState`: the phase, the pass (src/simulate.rs `Pass`), the step in
    /// progress (either integrator), locate's bracket and record_samples' range in progress,
    /// Tsitouras' stage sets (`Sim::ts`, `Sim::ts_sub`, `Sim::sub_end`), and the last
    /// evaluations.
    pub struct DriverState<R> {
        /// a soft request's failure (code, detail): the stages and end of a trial step reject the
        /// step instead of failing the run (Sim::trial_step)
        pub rq_fail: Vec2U32,
        /// holding_tension's (or the elastic probes') saved (c_mode, solver)
        pub hold_saved: Vec2U32,
        /// the phase to run next (P_*)
        pub pc: u32,
        /// 1: the evaluation requested is soft (see rq_fail)
        pub rq_soft: u32,
        /// ---- the pass (src/simulate/phase.rs `DriverState`) ---- 1: the trial step lands on t_stop
        pub landing: u32,
        /// 1: the step taken ends on a breakpoint (scheduled disconnections are due)
        pub at_breakpoint: u32,
        /// bit k: state event k was located in (t, t1], at fired_tk
        pub fired: u32,
        /// the state event being scanned or located
        pub kind: u32,
        /// bit 0: disconnect_c due, bit 1: disconnect_p due (apply_events)
        pub time_events: u32,
        /// bit k: state event k due at t1 (apply_events)
        pub due: u32,
        /// ---- the Merson step in progress: from (t, YB_Y, FB_F0), size m_h, into bank m_out, then
        /// phase m_ret; m_failed: a stage failed (soft) and m_en, m_drift are not set ----
        pub m_out: u32,
        pub m_ret: u32,
        pub m_stage: u32,
        pub m_failed: u32,
        /// ---- locate (Illinois): the bracket's side kept last, iterations ----
        pub l_side: i32,
        pub l_iter: u32,
        /// ---- record_samples of (s_ta, s_tb] ending in bank s_yb, then phase s_ret; the sample's
        /// time s_ts and bank s_b ----
        pub s_yb: u32,
        pub s_ret: u32,
        pub s_b: u32,
        /// ---- Tsitouras: the stage set (0/1, see integrate.wgsl ts5_bank) holding Sim::ts (the
        /// other is Sim::ts_sub); 1: Sim::sub_end is set (the last exact sub-step ended at sub_tc,
        /// its state in YB_YC, its stages in the other set) ----
        pub ts_cur: u32,
        pub sub_valid: u32,
        /// the dy bank of f1 (FB_F1, or Tsitouras' k7 of the step taken: FSAL)
        pub f1_bank: u32,
        /// locate_dense: exact sub-steps made
        pub l_sub: u32,
        /// explicit, so that the host twin has no implicit padding before the reals
        pub pad: u32,
        /// ---- locate_extremes: the probes left to the step, the last candidate's position in
        /// the CPU's order + 1 (0: none yet), the candidate being located (its quantity, its
        /// sense: 0 max, 1 min), its probes made and allowed, its points, the best (0: none) ----
        pub x_budget: u32,
        pub x_last_pos: u32,
        pub x_i: u32,
        pub x_j: u32,
        pub x_used: u32,
        pub x_max: u32,
        pub x_np: u32,
        pub x_best: u32,
        pub t: R,
        /// the next breakpoint (or t_end) after t
        pub t_stop: R,
        pub h_try: R,
        pub t1: R,
        /// the trial step's error norm, and the rod drift of the step taken
        pub en: R,
        pub drift: R,
        /// the located time of each fired state event (scalars: no dynamically indexed array)
        pub fired_t0: R,
        pub fired_t1: R,
        pub fired_t2: R,
        pub fired_t3: R,
        pub fired_t4: R,
        pub m_h: R,
        pub m_en: R,
        pub m_drift: R,
        /// Sim::stage_cap: stages of a breakpoint-landing step are evaluated at most here
        pub m_cap: R,
        /// Sim::scan_events' g of the event being located at t and t1 (the CPU's `dr.g0`,
        /// `dr.g1`): locate_dense's fallback slope and locate_exact's fallback bracket
        pub g0: R,
        pub g1: R,
        pub l_ta: R,
        pub l_ga: R,
        pub l_tb: R,
        pub l_gb: R,
        pub l_tc: R,
        pub s_ta: R,
        pub s_tb: R,
        pub s_ts: R,
        /// Tsitouras: the size of the step in ts_cur (its start is t), Sim::sub_end's (time,
        /// drift), locate_dense's slope of g
        pub ts_h: R,
        pub sub_tc: R,
        pub sub_drift: R,
        pub l_slope: R,
        /// locate_extremes: the end of the step whose hints are logged (`Counters::log`: the
        /// evaluations inside (t, x_end)), the last candidate's excess, the candidate's hint,
        /// the probe's time
        pub x_end: R,
        pub x_last_excess: R,
        pub x_hint: R,
        pub x_tp: R,
        /// the probe's clearance of the candidate's kind (to Ĉ or to P̄)
        pub x_clear: R,
        /// the last evaluation's result
        pub ev: DriverEval<R>,
        /// the evaluation at (t1, y1)
        pub e1: DriverEval<R>,
    }
}

/// Bytes of one deployment's `DriverState` in a precision.
pub fn driver_state_bytes(precision: super::layout::Precision) -> usize {
    match precision {
        super::layout::Precision::F64 => std::mem::size_of::<DriverState<f64>>(),
        super::layout::Precision::F32 => std::mem::size_of::<DriverState<f32>>(),
    }
}

// The sizes by hand as well (the u32 header of 34 words, 34 reals, two `Eval`s of two u32 and
// 7 reals): no implicit padding in f64; in f32 the sum is a multiple of the struct's 8-byte
// alignment (its vec2<u32>), as WGSL rounds it.
const _: () = {
    use std::mem::size_of;
    assert!(size_of::<DriverEval<f64>>() == 8 + 8 * 7);
    assert!(size_of::<DriverEval<f32>>() == 8 + 4 * 7);
    assert!(size_of::<DriverState<f64>>() == 136 + 8 * 34 + 2 * 64);
    assert!(size_of::<DriverState<f32>>() == 136 + 4 * 34 + 2 * 36);
};
