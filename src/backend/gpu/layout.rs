//! Packed coefficient layouts shared with the WGSL kernels (`shaders/trajectory.wgsl` declares
//! the same structs, field for field), and the packing of the CPU trajectory types into them.
//!
//! Every struct is `#[repr(C)]`: a header of four `u32` (16 bytes) and then fixed-size arrays
//! of the kernel's real type `R` (f32 or f64), so there is no padding in either precision and
//! the WGSL storage layout (align 4 or 8, size a multiple of it) is the Rust one. Vectors are
//! stored as three consecutive reals (WGSL's `vec3<f64>` would be 32-byte aligned).
//! `tests/gpu_shader_validate.rs` checks the sizes against naga's layouter.
//!
//! Trajectories live in pools (one storage buffer per struct kind) and refer to each other by
//! index: an orbit path names its angular-rate profile, a spline path or track its spline.

use bytemuck::{Pod, Zeroable};

use super::device::GpuError;
use super::shader::Precision;
use crate::trajectory::{CubicSpline, PathCurve, Profile, TrackCurve};

/// Breakpoints of a piecewise-linear profile.
pub const MAX_PROFILE_POINTS: usize = 16;
/// Knots of a cubic spline.
pub const MAX_SPLINE_KNOTS: usize = 64;
/// Sine terms per coordinate of a `sines` track.
pub const MAX_SINE_TERMS: usize = 8;

/// The kernel's real type on the host side.
pub trait GpuReal:
    Pod + Zeroable + Copy + Default + PartialEq + std::fmt::Debug + Send + Sync + WgslType + 'static
{
    const PRECISION: Precision;
    fn from_f64(x: f64) -> Self;
    fn to_f64(self) -> f64;
}

impl GpuReal for f32 {
    const PRECISION: Precision = Precision::F32;
    fn from_f64(x: f64) -> Self {
        x as f32
    }
    fn to_f64(self) -> f64 {
        self as f64
    }
}

impl GpuReal for f64 {
    const PRECISION: Precision = Precision::F64;
    fn from_f64(x: f64) -> Self {
        x
    }
    fn to_f64(self) -> f64 {
        self
    }
}

/// Reals as the kernel's bytes.
pub fn reals_to_bytes(precision: Precision, x: &[f64]) -> Vec<u8> {
    match precision {
        Precision::F64 => bytemuck::cast_slice(x).to_vec(),
        Precision::F32 => {
            let v: Vec<f32> = x.iter().map(|&a| a as f32).collect();
            bytemuck::cast_slice(&v).to_vec()
        }
    }
}

/// The kernel's bytes as reals (trailing bytes that do not make a whole real are dropped).
pub fn reals_from_bytes(precision: Precision, b: &[u8]) -> Vec<f64> {
    match precision {
        Precision::F64 => b
            .chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect(),
        Precision::F32 => b
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64)
            .collect(),
    }
}

fn cast_array<const N: usize, S: GpuReal>(a: &[f64; N]) -> [S; N] {
    std::array::from_fn(|i| S::from_f64(a[i]))
}

/// WGSL `ProfileCoeffs`: a [`Profile`] (rate through (t[i], value[i]), constant outside).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ProfileCoeffs<R> {
    pub n: u32,
    pub pad: [u32; 3],
    pub t: [R; MAX_PROFILE_POINTS],
    pub value: [R; MAX_PROFILE_POINTS],
}

/// WGSL `SplineCoeffs`: a [`CubicSpline`]; point and m as xyz triples.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SplineCoeffs<R> {
    pub n: u32,
    pub pad: [u32; 3],
    pub knot: [R; MAX_SPLINE_KNOTS],
    pub point: [R; 3 * MAX_SPLINE_KNOTS],
    pub m: [R; 3 * MAX_SPLINE_KNOTS],
}

/// `PathCoeffs::kind`
pub const PATH_FIXED: u32 = 0;
pub const PATH_ORBIT: u32 = 1;
pub const PATH_SPLINE: u32 = 2;

/// WGSL `PathCoeffs`: a [`PathCurve`]. Fixed: the point in `origin`. Orbit: the four vectors
/// and `profile`, the index of its angular rate. Spline: `spline`, an index into the splines.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PathCoeffs<R> {
    pub kind: u32,
    pub profile: u32,
    pub spline: u32,
    pub pad: u32,
    pub origin: [R; 3],
    pub radius_a: [R; 3],
    pub radius_b: [R; 3],
    pub climb: [R; 3],
}

/// `TrackCoeffs::kind`
pub const TRACK_SINES: u32 = 0;
pub const TRACK_SPLINE: u32 = 1;

/// WGSL `TrackCoeffs`: a [`TrackCurve`]. Sines: (amplitude, wavenumber, phase) triples.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrackCoeffs<R> {
    pub kind: u32,
    pub spline: u32,
    pub n_y: u32,
    pub n_z: u32,
    pub y_terms: [R; 3 * MAX_SINE_TERMS],
    pub z_terms: [R; 3 * MAX_SINE_TERMS],
}

// SAFETY: repr(C), a 16-byte u32 header followed by arrays of R ∈ {f32, f64} (alignment ≤ 8
// divides 16, and every size below is a multiple of 8): no padding bytes, every bit pattern
// valid. The sizes are asserted below.
macro_rules! pod {
    ($($t:ident),*) => {$(
        unsafe impl<R: GpuReal> Zeroable for $t<R> {}
        unsafe impl<R: GpuReal> Pod for $t<R> {}
    )*};
}
pod!(ProfileCoeffs, SplineCoeffs, PathCoeffs, TrackCoeffs);

const _: () = {
    use std::mem::size_of;
    assert!(size_of::<ProfileCoeffs<f64>>() == 16 + 8 * 2 * MAX_PROFILE_POINTS);
    assert!(size_of::<ProfileCoeffs<f32>>() == 16 + 4 * 2 * MAX_PROFILE_POINTS);
    assert!(size_of::<SplineCoeffs<f64>>() == 16 + 8 * 7 * MAX_SPLINE_KNOTS);
    assert!(size_of::<SplineCoeffs<f32>>() == 16 + 4 * 7 * MAX_SPLINE_KNOTS);
    assert!(size_of::<PathCoeffs<f64>>() == 16 + 8 * 12);
    assert!(size_of::<PathCoeffs<f32>>() == 16 + 4 * 12);
    assert!(size_of::<TrackCoeffs<f64>>() == 16 + 8 * 6 * MAX_SINE_TERMS);
    assert!(size_of::<TrackCoeffs<f32>>() == 16 + 4 * 6 * MAX_SINE_TERMS);
};

impl ProfileCoeffs<f64> {
    pub fn pack(p: &Profile) -> Result<Self, GpuError> {
        let n = p.t.len();
        if n == 0 || n > MAX_PROFILE_POINTS || p.value.len() != n {
            return Err(GpuError::Layout(format!(
                "a profile has {n} breakpoints; the kernel takes 1 to {MAX_PROFILE_POINTS}"
            )));
        }
        let mut c = ProfileCoeffs::zeroed();
        c.n = n as u32;
        c.t[..n].copy_from_slice(&p.t);
        c.value[..n].copy_from_slice(&p.value);
        Ok(c)
    }
    pub fn cast<S: GpuReal>(&self) -> ProfileCoeffs<S> {
        ProfileCoeffs {
            n: self.n,
            pad: self.pad,
            t: cast_array(&self.t),
            value: cast_array(&self.value),
        }
    }
}

impl SplineCoeffs<f64> {
    pub fn pack(s: &CubicSpline) -> Result<Self, GpuError> {
        let n = s.knot.len();
        if !(2..=MAX_SPLINE_KNOTS).contains(&n) {
            return Err(GpuError::Layout(format!(
                "a spline has {n} knots; the kernel takes 2 to {MAX_SPLINE_KNOTS}"
            )));
        }
        let mut c = SplineCoeffs::zeroed();
        c.n = n as u32;
        c.knot[..n].copy_from_slice(&s.knot);
        for i in 0..n {
            c.point[3 * i..3 * i + 3].copy_from_slice(s.point[i].as_slice());
            c.m[3 * i..3 * i + 3].copy_from_slice(s.m[i].as_slice());
        }
        Ok(c)
    }
    pub fn cast<S: GpuReal>(&self) -> SplineCoeffs<S> {
        SplineCoeffs {
            n: self.n,
            pad: self.pad,
            knot: cast_array(&self.knot),
            point: cast_array(&self.point),
            m: cast_array(&self.m),
        }
    }
}

impl PathCoeffs<f64> {
    pub fn cast<S: GpuReal>(&self) -> PathCoeffs<S> {
        PathCoeffs {
            kind: self.kind,
            profile: self.profile,
            spline: self.spline,
            pad: self.pad,
            origin: cast_array(&self.origin),
            radius_a: cast_array(&self.radius_a),
            radius_b: cast_array(&self.radius_b),
            climb: cast_array(&self.climb),
        }
    }
}

impl TrackCoeffs<f64> {
    pub fn cast<S: GpuReal>(&self) -> TrackCoeffs<S> {
        TrackCoeffs {
            kind: self.kind,
            spline: self.spline,
            n_y: self.n_y,
            n_z: self.n_z,
            y_terms: cast_array(&self.y_terms),
            z_terms: cast_array(&self.z_terms),
        }
    }
}

fn index(len: usize) -> u32 {
    len as u32
}

/// The four trajectory pools (kernel bindings 0–3 of group 0, in this order), kept in f64 and
/// cast to the kernel precision by [`TrajectoryPool::to_bytes`].
#[derive(Debug, Clone, Default)]
pub struct TrajectoryPool {
    pub profiles: Vec<ProfileCoeffs<f64>>,
    pub splines: Vec<SplineCoeffs<f64>>,
    pub paths: Vec<PathCoeffs<f64>>,
    pub tracks: Vec<TrackCoeffs<f64>>,
}

impl TrajectoryPool {
    pub fn push_profile(&mut self, p: &Profile) -> Result<u32, GpuError> {
        let c = ProfileCoeffs::pack(p)?;
        self.profiles.push(c);
        Ok(index(self.profiles.len() - 1))
    }

    pub fn push_spline(&mut self, s: &CubicSpline) -> Result<u32, GpuError> {
        let c = SplineCoeffs::pack(s)?;
        self.splines.push(c);
        Ok(index(self.splines.len() - 1))
    }

    pub fn push_path(&mut self, p: &PathCurve) -> Result<u32, GpuError> {
        let mut c = PathCoeffs::<f64>::zeroed();
        match p {
            PathCurve::Fixed(point) => {
                c.kind = PATH_FIXED;
                c.origin.copy_from_slice(point.as_slice());
            }
            PathCurve::Orbit {
                origin,
                radius_a,
                radius_b,
                climb,
                angular_rate,
            } => {
                c.kind = PATH_ORBIT;
                c.profile = self.push_profile(angular_rate)?;
                c.origin.copy_from_slice(origin.as_slice());
                c.radius_a.copy_from_slice(radius_a.as_slice());
                c.radius_b.copy_from_slice(radius_b.as_slice());
                c.climb.copy_from_slice(climb.as_slice());
            }
            PathCurve::Spline(sp) => {
                c.kind = PATH_SPLINE;
                c.spline = self.push_spline(sp)?;
            }
        }
        self.paths.push(c);
        Ok(index(self.paths.len() - 1))
    }

    pub fn push_track(&mut self, t: &TrackCurve) -> Result<u32, GpuError> {
        let mut c = TrackCoeffs::<f64>::zeroed();
        match t {
            TrackCurve::Sines { y_terms, z_terms } => {
                if y_terms.len() > MAX_SINE_TERMS || z_terms.len() > MAX_SINE_TERMS {
                    return Err(GpuError::Layout(format!(
                        "a sines track has {} + {} terms; the kernel takes at most {MAX_SINE_TERMS} per coordinate",
                        y_terms.len(),
                        z_terms.len()
                    )));
                }
                c.kind = TRACK_SINES;
                c.n_y = y_terms.len() as u32;
                c.n_z = z_terms.len() as u32;
                for (i, term) in y_terms.iter().enumerate() {
                    c.y_terms[3 * i..3 * i + 3].copy_from_slice(term);
                }
                for (i, term) in z_terms.iter().enumerate() {
                    c.z_terms[3 * i..3 * i + 3].copy_from_slice(term);
                }
            }
            TrackCurve::Spline(sp) => {
                c.kind = TRACK_SPLINE;
                c.spline = self.push_spline(sp)?;
            }
        }
        self.tracks.push(c);
        Ok(index(self.tracks.len() - 1))
    }

    /// The four pools as the kernel's bytes; an empty pool becomes one zeroed element (a
    /// binding cannot be empty).
    pub fn to_bytes(&self, precision: Precision) -> [Vec<u8>; 4] {
        match precision {
            Precision::F32 => self.bytes_as::<f32>(),
            Precision::F64 => self.bytes_as::<f64>(),
        }
    }

    fn bytes_as<S: GpuReal>(&self) -> [Vec<u8>; 4] {
        fn pool<T: Pod>(v: Vec<T>) -> Vec<u8> {
            if v.is_empty() {
                return vec![0u8; std::mem::size_of::<T>()];
            }
            bytemuck::cast_slice(&v).to_vec()
        }
        [
            pool(self.profiles.iter().map(|c| c.cast::<S>()).collect()),
            pool(self.splines.iter().map(|c| c.cast::<S>()).collect()),
            pool(self.paths.iter().map(|c| c.cast::<S>()).collect()),
            pool(self.tracks.iter().map(|c| c.cast::<S>()).collect()),
        ]
    }
}

/// `DeploymentCoeffs::tip_kind` (model::TipMode)
pub const TIP_TRACK: u32 = 0;
pub const TIP_FIXED: u32 = 1;
pub const TIP_PATH: u32 = 2;
pub const TIP_FREE: u32 = 3;

/// WGSL `DeploymentCoeffs` (dynamics.wgsl): one deployment's model parameters, pool indices
/// of its trajectories, its discrete state and its time.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeploymentCoeffs<R> {
    pub c_path: u32,
    pub track: u32,
    pub release_rate: u32,
    pub tip_kind: u32,
    pub tip_path: u32,
    /// 0 three-pass, 1 stable, 2 auto
    pub solver: u32,
    pub n_links: u32,
    /// 0 holding, 1 paying, 2 exhausted, 3 disconnected, 4 elastic, 5 the elastic line
    pub c_mode: u32,
    pub p_connected: u32,
    /// The deployment's entry in the wind pool (`wind.rs`); 0: the wind is `wind`, constant.
    pub wind_field: u32,
    /// The elastic line's node count (C_ELASTIC_LINE; y then holds the nodes).
    pub n_nodes: u32,
    /// The elastic line's first segment carries nothing (disconnected from C).
    pub line_c_cut: u32,
    pub t: R,
    pub tip_hint: R,
    pub rho: R,
    pub diameter: R,
    pub drag_normal: R,
    pub drag_tangential: R,
    pub bending_stiffness: R,
    pub bending_damping: R,
    pub gravity: [R; 3],
    pub air_density: R,
    pub wind: [R; 3],
    pub release_s0: R,
    pub tension_limit: R,
    pub three_pass_max_turning: R,
    /// EA (N); 0 when absent (the rigid arrest): a given EA is > 0.
    pub axial_stiffness_n: R,
    /// The elastic end element (`State`), set at the emptying.
    pub elastic_rest_length_m: R,
    pub elastic_stiffness_n_per_m: R,
    pub pad_r: R,
}

/// WGSL `EvalInfo` (dynamics.wgsl): rhs::Evaluation of one deployment and the solve status.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EvalInfo<R> {
    /// 0 ok, 1 right-angle kink, 2 three-pass slope 0, 3 non-finite base force, 4 zero pivot
    pub status: u32,
    /// 0 none, 1 three-pass, 2 stable
    pub solver: u32,
    pub pad: [u32; 2],
    pub tension_c: R,
    pub lddot: R,
    pub turning: R,
    pub residual: R,
    pub release_speed: R,
    pub tip_drift: R,
    pub tip_param: R,
    pub tip_force: [R; 3],
}

/// WGSL `Dims` (dynamics.wgsl, a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Dims {
    pub n_deployments: u32,
    pub max_links: u32,
    pub pad: [u32; 2],
}

// SAFETY: as above: 48 (or 16) bytes of u32 then reals; 22 and 10 reals, even counts.
pod!(DeploymentCoeffs, EvalInfo);

const _: () = {
    use std::mem::size_of;
    assert!(size_of::<DeploymentCoeffs<f64>>() == 48 + 8 * 22);
    assert!(size_of::<DeploymentCoeffs<f32>>() == 48 + 4 * 22);
    assert!(size_of::<EvalInfo<f64>>() == 16 + 8 * 10);
    assert!(size_of::<EvalInfo<f32>>() == 16 + 4 * 10);
};

impl DeploymentCoeffs<f64> {
    pub fn cast<S: GpuReal>(&self) -> DeploymentCoeffs<S> {
        let c = |x: f64| S::from_f64(x);
        DeploymentCoeffs {
            c_path: self.c_path,
            track: self.track,
            release_rate: self.release_rate,
            tip_kind: self.tip_kind,
            tip_path: self.tip_path,
            solver: self.solver,
            n_links: self.n_links,
            c_mode: self.c_mode,
            p_connected: self.p_connected,
            wind_field: self.wind_field,
            n_nodes: self.n_nodes,
            line_c_cut: self.line_c_cut,
            t: c(self.t),
            tip_hint: c(self.tip_hint),
            rho: c(self.rho),
            diameter: c(self.diameter),
            drag_normal: c(self.drag_normal),
            drag_tangential: c(self.drag_tangential),
            bending_stiffness: c(self.bending_stiffness),
            bending_damping: c(self.bending_damping),
            gravity: cast_array(&self.gravity),
            air_density: c(self.air_density),
            wind: cast_array(&self.wind),
            release_s0: c(self.release_s0),
            tension_limit: c(self.tension_limit),
            three_pass_max_turning: c(self.three_pass_max_turning),
            axial_stiffness_n: c(self.axial_stiffness_n),
            elastic_rest_length_m: c(self.elastic_rest_length_m),
            elastic_stiffness_n_per_m: c(self.elastic_stiffness_n_per_m),
            pad_r: c(self.pad_r),
        }
    }
}

impl<R: GpuReal> EvalInfo<R> {
    pub fn to_f64(&self) -> EvalInfo<f64> {
        EvalInfo {
            status: self.status,
            solver: self.solver,
            pad: self.pad,
            tension_c: self.tension_c.to_f64(),
            lddot: self.lddot.to_f64(),
            turning: self.turning.to_f64(),
            residual: self.residual.to_f64(),
            release_speed: self.release_speed.to_f64(),
            tip_drift: self.tip_drift.to_f64(),
            tip_param: self.tip_param.to_f64(),
            tip_force: self.tip_force.map(|x| x.to_f64()),
        }
    }
}

// ---- the reflection tables: every constant and struct shared with the WGSL ----

/// A constant shared with the WGSL, generated there (`shader::generated_codes`;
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
    /// (`shader::generated_codes`).
    pub fields: Vec<(String, String)>,
}

/// A Rust type with a WGSL twin: its name there (the generated struct declarations).
pub trait WgslType {
    fn wgsl() -> String;
}

impl WgslType for u32 {
    fn wgsl() -> String {
        "u32".into()
    }
}

impl WgslType for i32 {
    fn wgsl() -> String {
        "i32".into()
    }
}

/// The kernel's real type is the alias `Real` (prelude.wgsl).
impl WgslType for f32 {
    fn wgsl() -> String {
        "Real".into()
    }
}

impl WgslType for f64 {
    fn wgsl() -> String {
        "Real".into()
    }
}

impl<T: WgslType, const N: usize> WgslType for [T; N] {
    fn wgsl() -> String {
        format!("array<{}, {N}>", T::wgsl())
    }
}

/// The WGSL type of a value's Rust type.
pub fn wgsl_of<T: WgslType>(_: &T) -> String {
    T::wgsl()
}

/// The WGSL members of a Rust member (as [`shared_member`] names them): (name, type).
pub fn wgsl_fields(name: &str, ty: String, size: usize) -> Vec<(String, String)> {
    if name == "pad" && size > 4 {
        return (0..size / 4)
            .map(|i| (format!("pad{i}"), "u32".to_string()))
            .collect();
    }
    vec![(name.to_string(), ty)]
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
    use super::simulate::{SimConstants, SimParams};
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
