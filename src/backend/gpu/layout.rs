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

use super::error::GpuError;
use crate::trajectory::{CubicSpline, PathCurve, Profile, TrackCurve};

/// Floating-point precision of a kernel build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    pub fn bytes(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}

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
