//! The scenario schema. Field names carry SI units; every table rejects unknown keys.
//! See `docs/scenario.md` for the reference with the paper example.

use serde::{Deserialize, Serialize};

pub type Vec3Array = [f64; 3];

/// One deployment scenario (read-only model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    #[serde(default)]
    pub name: String,
    pub cable: Cable,
    pub environment: Environment,
    pub platform_p: PlatformP,
    pub platform_c: PlatformC,
    #[serde(default)]
    pub initial_cable: InitialCable,
    #[serde(default)]
    pub tip: TipCondition,
    #[serde(default)]
    pub events: Events,
    pub simulation: Simulation,
}

/// Cable properties (paper: ρ; drag model of the issue; comment 6 couples).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cable {
    /// ρ, mass per unit length.
    pub linear_density_kg_m: f64,
    pub diameter_m: f64,
    /// C_n, normal drag coefficient.
    pub drag_normal: f64,
    /// C_t, tangential drag coefficient (multiplied by π in the drag law).
    pub drag_tangential: f64,
    /// EI; 0 disables the bending couples (paper comment 6).
    #[serde(default)]
    pub bending_stiffness_n_m2: f64,
    /// Bending damping coefficient (couple per rate of bending); 0 disables.
    #[serde(default)]
    pub bending_damping_n_m2_s: f64,
    /// EA, the axial stiffness (N). Absent: the paper's rigid arrest when the container
    /// empties; present: from the emptying on the cable is an elastic lumped-mass line
    /// (docs/physics.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_stiffness_n: Option<f64>,
    /// Kelvin–Voigt axial damping c of the elastic line, N·s (tension EA·ε + c·ε̇); absent:
    /// 0. Needs `axial_stiffness_n`. docs/physics.md gives a typical value for coated fibre.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub axial_damping_ns: Option<f64>,
    /// The longest segment of the elastic line, m: each link is split into the fewest equal
    /// segments no longer than this (absent: 0.5 m). Needs `axial_stiffness_n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_segment_length_m: Option<f64>,
    /// The elastic line's segment damping ζ, a fraction of one segment's critical axial
    /// damping (a Kelvin–Voigt c = 2ζ·L₀·√(EA·ρ) per segment, added to `axial_damping_ns`);
    /// absent: 0.25. Numerical: it takes out the lumped line's ringing at the wave front
    /// (a 9 % overshoot undamped, whatever the segment count) and vanishes with L₀
    /// (docs/physics.md). Needs `axial_stiffness_n`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elastic_segment_damping_ratio: Option<f64>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Environment {
    /// Gravity acts along −n2 (n2 is vertical).
    pub gravity_mps2: f64,
    pub air_density_kg_m3: f64,
    pub wind: Wind,
}

/// Constant wind, either as a vector or as speed + direction (give exactly one form).
/// Direction: azimuth in the horizontal n1–n3 plane from n1 towards n3, elevation towards +n2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Wind {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub vector_mps: Option<Vec3Array>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speed_mps: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub azimuth_deg: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub elevation_deg: Option<f64>,
    /// Shear: the mean wind above is the wind at the reference height.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub profile: Option<WindProfile>,
    /// Frozen turbulence carried by the mean wind.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub turbulence: Option<WindTurbulence>,
    /// Discrete gusts carried by the mean wind.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub gusts: Vec<WindGust>,
}

/// `environment.wind.profile.law`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WindProfileLaw {
    /// V(h) = V_ref (h/h_ref)^exponent.
    Power,
    /// V(h) = V_ref ln(h/z0)/ln(h_ref/z0), z0 = roughness_length_m.
    Log,
}

/// The mean wind's variation with height h = y − ground_height_m (n2 up).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindProfile {
    pub law: WindProfileLaw,
    /// Power law: α (e.g. 1/7 over open terrain).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub exponent: Option<f64>,
    /// Log law: z0, m (e.g. 0.03 m over open grassland).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub roughness_length_m: Option<f64>,
    /// The n2 coordinate at which the wind equals the mean wind given, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_height_m: Option<f64>,
    /// The n2 coordinate of the ground, m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub ground_height_m: Option<f64>,
}

/// `environment.wind.turbulence.model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TurbulenceModel {
    /// Isotropic von Kármán (src/wind/turbulence.rs).
    VonKarman,
}

/// Frozen homogeneous turbulence (src/wind/turbulence.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindTurbulence {
    pub model: TurbulenceModel,
    /// σ along the mean wind, "up" across it, and lateral (the wind frame, docs/scenario.md),
    /// m/s; or `intensity` (one of the two).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sigma_mps: Option<Vec3Array>,
    /// σ / |V| per component (V the mean wind at the reference height), so that a sweep over
    /// the wind speed keeps the terrain's turbulence intensity; or `sigma_mps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub intensity: Option<Vec3Array>,
    /// L, the integral length scale of the along-wind component (the others: L/2), m.
    pub length_scale_m: f64,
    /// The realisation (a sweep draws it per sample unless it sets this path).
    #[serde(default)]
    pub seed: u64,
    /// Arc length between the cable's turbulence stations (linear between), m; default L/2.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub station_spacing_m: Option<f64>,
}

impl WindTurbulence {
    /// σ per component (m/s) for a mean wind of speed `mean_speed_mps` at the reference
    /// height: `sigma_mps`, or `intensity` × the speed (validation gives exactly one).
    pub fn sigma(&self, mean_speed_mps: f64) -> Vec3Array {
        match (self.sigma_mps, self.intensity) {
            (Some(s), _) => s,
            (None, Some(i)) => i.map(|i| i * mean_speed_mps),
            (None, None) => [0.0; 3],
        }
    }
}

/// `environment.wind.gusts[].shape`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GustShape {
    /// ½ A (1 − cos(2π ξ/ℓ)) over 0 < ξ < ℓ.
    OneMinusCosine,
}

/// One discrete gust travelling with the mean wind (src/wind/gust.rs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindGust {
    pub shape: GustShape,
    /// Peak velocity, in the wind frame (along, up, lateral), m/s.
    pub amplitude_mps: Vec3Array,
    /// ℓ, the gust's whole length along the mean wind (the peak at ℓ/2), m.
    pub length_m: f64,
    /// When the gust's front crosses the plane through the origin normal to the mean wind, s.
    #[serde(default)]
    pub start_s: f64,
}

impl Wind {
    /// The wind velocity vector (validated scenarios have exactly one form).
    pub fn velocity(&self) -> Vec3Array {
        if let Some(v) = self.vector_mps {
            return v;
        }
        let speed = self.speed_mps.unwrap_or(0.0);
        let az = self.azimuth_deg.unwrap_or(0.0).to_radians();
        let el = self.elevation_deg.unwrap_or(0.0).to_radians();
        [
            speed * el.cos() * az.cos(),
            speed * el.sin(),
            speed * el.cos() * az.sin(),
        ]
    }
}

/// A piecewise-linear function of time through (t_s[i], value[i]); constant before the first
/// and after the last breakpoint. Its breakpoints are integration breakpoints.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PiecewiseLinear {
    pub t_s: Vec<f64>,
    pub value: Vec<f64>,
}

/// One term a·sin(2π x / period + phase) of a sum of sines.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SineTerm {
    pub amplitude_m: f64,
    pub period_m: f64,
    #[serde(default)]
    pub phase_rad: f64,
}

/// Trajectory TP of the release point P̄ (and of the tip sliding on it).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Track {
    /// The paper's family: y = f(x), z = g(x) with f, g sums of sines; parameter s = x.
    Sines {
        #[serde(default)]
        y_terms: Vec<SineTerm>,
        #[serde(default)]
        z_terms: Vec<SineTerm>,
    },
    /// A natural cubic spline through waypoints; parameter s = cumulative chord length (m),
    /// which equals the arc length at the waypoints up to the chord–arc difference.
    Spline { waypoints_m: Vec<Vec3Array> },
}

/// Platform P: releases cable passively along TP.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformP {
    pub track: Track,
    /// ds/dt of P̄ along TP's parameter (for `sines`, ẋ), m/s, piecewise linear in time.
    pub release_rate_mps: PiecewiseLinear,
    /// Lengths of successive links released from P; the last entry repeats forever.
    pub link_schedule: Vec<LinkBlock>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LinkBlock {
    /// Number of links of this length; omitted on the last block (repeats forever).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub count: Option<u32>,
    pub length_m: f64,
}

/// A path of a point in time (Ĉ, or a prescribed tip).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum PointPath {
    /// origin + radius_a·(cos α − 1) + radius_b·sin α + climb·t, with α̇ piecewise linear.
    /// The paper: radius_a = (30,0,0), radius_b = (0,0,30), climb = (0,−4,0).
    Orbit {
        #[serde(default)]
        origin_m: Vec3Array,
        radius_a_m: Vec3Array,
        radius_b_m: Vec3Array,
        #[serde(default)]
        climb_mps: Vec3Array,
        angular_rate_rad_s: PiecewiseLinear,
    },
    /// A natural cubic spline through (t_s[i], points_m[i]).
    Spline {
        t_s: Vec<f64>,
        points_m: Vec<Vec3Array>,
    },
    /// A point at rest.
    Fixed { point_m: Vec3Array },
}

/// Platform C: pays cable out of a finite container when the tension at Ĉ exceeds T̄.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlatformC {
    pub path: PointPath,
    /// Cable in the container beyond the initial cable, m.
    pub container_m: f64,
    /// Length of each link split off at Ĉ while paying out, m.
    pub split_length_m: f64,
    /// T̄, the tension above which the container pays out, N.
    pub tension_limit_n: f64,
}

/// The cable at t = 0.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum InitialCable {
    /// The paper's one link from Ĉ(0) to P̄(0), P̄ placed on TP at this chord distance ahead
    /// of the TP point nearest Ĉ(0); tip velocity from Eqs. 62–63 (corrected).
    SingleLink { length_m: f64 },
    /// A polyline of links; the first point must be Ĉ(0). Velocities of the points (after the
    /// first) are optional, at rest otherwise; they must respect the rods and the tip condition.
    Polyline {
        points_m: Vec<Vec3Array>,
        #[serde(default, skip_serializing_if = "Option::is_none")]
        velocities_mps: Option<Vec<Vec3Array>>,
    },
}

impl Default for InitialCable {
    fn default() -> Self {
        InitialCable::SingleLink { length_m: 1.0 }
    }
}

/// The end condition at the tip P_N2.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(tag = "condition", rename_all = "snake_case", deny_unknown_fields)]
pub enum TipCondition {
    /// Sliding on TP with thrust T = ρv²n_t (the paper).
    #[default]
    Track,
    /// Fixed at its initial position.
    Fixed,
    /// Moves on a prescribed path in time (its initial point must match the initial tip).
    Path { path: PointPath },
    /// No constraint at the tip.
    Free,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct Events {
    /// t_P̄: disconnection from P (comment 2).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disconnect_p_s: Option<f64>,
    /// t_Ĉ: disconnection from C (comment 3).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub disconnect_c_s: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverChoice {
    ThreePass,
    Stable,
    #[default]
    Auto,
}

/// The time integrator (`simulation.integrator`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum IntegratorChoice {
    /// Kutta–Merson, the paper's: RK4 with Merson's error estimate (max norm), cubic Hermite
    /// output, events located on exact sub-steps.
    Merson,
    /// Tsitouras 5(4): FSAL, the same max error norm, its own dense output for output samples and
    /// event location, an exact final step onto every event. The default: within the paper
    /// outputs' tolerances at rtol 1e-6 for 0.66× Merson's evaluations (docs/performance.md,
    /// "Integrators").
    #[default]
    Tsit5,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Simulation {
    pub t_end_s: f64,
    #[serde(default = "default_output_interval")]
    pub output_interval_s: f64,
    #[serde(default)]
    pub snapshot_times_s: Vec<f64>,
    #[serde(default = "default_rtol")]
    pub rtol: f64,
    #[serde(default = "default_atol")]
    pub atol: f64,
    #[serde(default = "default_event_tol")]
    pub event_time_tol_s: f64,
    #[serde(default = "default_initial_step")]
    pub initial_step_s: f64,
    #[serde(default = "default_min_step")]
    pub min_step_s: f64,
    #[serde(default = "default_max_step")]
    pub max_step_s: f64,
    /// Link capacity: a run needing more links fails with a reason.
    #[serde(default = "default_max_links")]
    pub max_links: usize,
    #[serde(default)]
    pub solver: SolverChoice,
    #[serde(default)]
    pub integrator: IntegratorChoice,
    /// Auto solver: the three-pass is used while the cable's total turning angle Θ is at
    /// most this, and its post-pass residual is small; the stable path otherwise.
    #[serde(default = "default_theta_max")]
    pub three_pass_max_turning_rad: f64,
    /// Health check: a run whose tip leaves TP by more than this fails.
    #[serde(default = "default_tip_drift_limit")]
    pub max_tip_drift_m: f64,
    #[serde(default = "default_max_steps")]
    pub max_steps: u64,
    /// The clearances between the cable and each platform's release point ignore the cable
    /// within this arc length of that platform's attachment (trivially close), m.
    #[serde(default = "default_clearance_near_field")]
    pub clearance_near_field_m: f64,
}

fn default_output_interval() -> f64 {
    0.005
}
fn default_rtol() -> f64 {
    1e-6
}
fn default_atol() -> f64 {
    1e-8
}
fn default_event_tol() -> f64 {
    1e-9
}
fn default_initial_step() -> f64 {
    1e-4
}
fn default_min_step() -> f64 {
    1e-12
}
fn default_max_step() -> f64 {
    0.01
}
fn default_max_links() -> usize {
    512
}
fn default_theta_max() -> f64 {
    5.0
}
fn default_tip_drift_limit() -> f64 {
    1e-3
}
fn default_clearance_near_field() -> f64 {
    5.0
}
fn default_max_steps() -> u64 {
    2_000_000
}
