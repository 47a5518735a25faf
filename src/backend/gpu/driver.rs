//! Host twin of the simulate kernel's `DriverState` (shaders/simulate.wgsl): everything the
//! driver needs between two evaluations, saved whole in the `driver` buffer (group 2,
//! binding 8) when a dispatch stops inside a pass and restored whole by the next. The host
//! only sizes and zeroes that buffer, but the layout is declared here member by member so
//! that a change on either side alone fails `tests/gpu_driver_layout.rs`, which compares
//! [`DriverState::members`] and [`DriverEval::members`] with the WGSL declarations by naga
//! reflection (every member's name, offset and size, and the struct's size, in both
//! precisions). Member docs are in the WGSL declaration.

use super::layout::GpuReal;

/// (member name, byte offset, byte size), in declaration order.
pub type Member = (&'static str, usize, usize);

/// Declares a `#[repr(C)]` struct generic over the kernel's real type and its
/// `members()` list from the same field list, so the two cannot disagree.
macro_rules! host_struct {
    ($(#[$m:meta])* pub struct $name:ident<R> { $(pub $f:ident: $t:ty,)* }) => {
        $(#[$m])*
        #[repr(C)]
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct $name<R> {
            $(pub $f: $t,)*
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
        }
    };
}

/// WGSL `vec2<u32>`: 8-byte aligned (so a struct holding one is too, in both precisions).
#[repr(C, align(8))]
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Vec2U32(pub [u32; 2]);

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
        pub max_t: R,
    }
}

host_struct! {
    /// WGSL `DriverState`: the phase, the pass (src/simulate.rs `Pass`), the step in
    /// progress (either integrator), locate's bracket and record_samples' range in progress,
    /// Tsitouras' stage sets (`Sim::ts`, `Sim::ts_sub`, `Sim::sub_end`), and the last
    /// evaluations.
    pub struct DriverState<R> {
        pub rq_fail: Vec2U32,
        pub hold_saved: Vec2U32,
        pub pc: u32,
        pub rq_soft: u32,
        pub landing: u32,
        pub at_breakpoint: u32,
        pub fired: u32,
        pub kind: u32,
        pub time_events: u32,
        pub due: u32,
        pub m_out: u32,
        pub m_ret: u32,
        pub m_stage: u32,
        pub m_failed: u32,
        pub l_side: i32,
        pub l_iter: u32,
        pub s_yb: u32,
        pub s_ret: u32,
        pub s_b: u32,
        pub ts_cur: u32,
        pub sub_valid: u32,
        pub f1_bank: u32,
        pub l_sub: u32,
        pub pad: u32,
        pub t: R,
        pub t_stop: R,
        pub h_try: R,
        pub t1: R,
        pub en: R,
        pub drift: R,
        pub fired_t0: R,
        pub fired_t1: R,
        pub fired_t2: R,
        pub fired_t3: R,
        pub fired_t4: R,
        pub m_h: R,
        pub m_en: R,
        pub m_drift: R,
        pub m_cap: R,
        pub l_ta: R,
        pub l_ga: R,
        pub l_tb: R,
        pub l_gb: R,
        pub l_tc: R,
        pub s_ta: R,
        pub s_tb: R,
        pub s_ts: R,
        pub ts_h: R,
        pub sub_tc: R,
        pub sub_drift: R,
        pub l_slope: R,
        pub ev: DriverEval<R>,
        pub e1: DriverEval<R>,
    }
}

/// Bytes of one deployment's `DriverState` in a precision.
pub fn driver_state_bytes(precision: super::shader::Precision) -> usize {
    match precision {
        super::shader::Precision::F64 => std::mem::size_of::<DriverState<f64>>(),
        super::shader::Precision::F32 => std::mem::size_of::<DriverState<f32>>(),
    }
}

// The sizes by hand as well (the u32 header of 26 words, 27 reals, two `Eval`s of two u32 and
// 7 reals): no implicit padding in f64; in f32 the 284 bytes round up to the struct's 8-byte
// alignment (its vec2<u32>), as WGSL rounds them.
const _: () = {
    use std::mem::size_of;
    assert!(size_of::<DriverEval<f64>>() == 8 + 8 * 7);
    assert!(size_of::<DriverEval<f32>>() == 8 + 4 * 7);
    assert!(size_of::<DriverState<f64>>() == 104 + 8 * 27 + 2 * 64);
    assert!(size_of::<DriverState<f32>>() == (104 + 4 * 27 + 2 * 36) + 4);
};
