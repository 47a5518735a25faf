//! The compiled, read-only model of one deployment: the scenario with its trajectories turned
//! into evaluable data and its geometry checked. Algorithms are functions of (model, state).

use crate::scenario::{
    InitialCable, Scenario, ScenarioError, Simulation, SolverChoice, TipCondition, ValidScenario,
};
use crate::trajectory::{track_frame, PathCurve, Profile, TrackCurve, Vec3};

/// The elastic line's longest segment when the scenario gives none, m. The paper example's
/// first peak at Ĉ (EA = 900 N) is 3.4 % above T̄ + Δv√(EAρ) at 1 m segments, 1.8 % at 0.5 m
/// and 1.4 % at 0.25 m (tests/elastic_line.rs, docs/physics.md): 0.5 m keeps it within the
/// 3 % the issue asks, its window maximum within 0.5 % of the converged line.
pub const DEFAULT_ELASTIC_SEGMENT_M: f64 = 0.5;

/// The elastic line's segment damping ratio when the scenario gives none: enough to take
/// the lumped line's front overshoot (9 % undamped) below 1 % (docs/physics.md).
pub const DEFAULT_ELASTIC_SEGMENT_DAMPING: f64 = 0.25;

/// How the tip P_N2 is held.
#[derive(Debug, Clone, PartialEq)]
pub enum TipMode {
    /// Sliding on TP (the paper).
    Track,
    Fixed(Vec3),
    Path(PathCurve),
    Free,
}

#[derive(Debug, Clone)]
pub struct Model {
    pub scenario: Scenario,
    // cable
    pub rho: f64,
    pub diameter: f64,
    pub drag_normal: f64,
    pub drag_tangential: f64,
    pub bending_stiffness: f64,
    pub bending_damping: f64,
    /// EA (N): Some selects the elastic line from the emptying on, None the rigid arrest.
    pub axial_stiffness_n: Option<f64>,
    /// Kelvin–Voigt axial damping of the elastic line, N·s (0: none).
    pub axial_damping_ns: f64,
    /// The elastic line's longest segment, m.
    pub elastic_segment_m: f64,
    /// The elastic line's segment damping ratio ζ (of one segment's critical damping).
    pub elastic_segment_damping: f64,
    // environment
    pub gravity: Vec3,
    pub air_density: f64,
    /// The mean wind at the reference height (the whole wind when `wind_field` is constant).
    pub wind: Vec3,
    /// The wind as a function of position and time (mean × profile, turbulence, gusts).
    pub wind_field: crate::wind::WindField,
    // platform P
    pub track: TrackCurve,
    pub release_rate: Profile,
    /// TP parameter of P̄ at t = 0.
    pub release_s0: f64,
    /// (count, length); the last block's count is u32::MAX (repeats).
    pub schedule: Vec<(u32, f64)>,
    // platform C
    pub c_path: PathCurve,
    pub container: f64,
    pub split_length: f64,
    pub tension_limit: f64,
    // tip, events
    pub tip: TipMode,
    pub disconnect_p: Option<f64>,
    pub disconnect_c: Option<f64>,
    pub sim: Simulation,
    pub solver: SolverChoice,
    /// Sorted times the integrator must land on (profile breakpoints, disconnections).
    pub breakpoints: Vec<f64>,
    /// Initial cable: points P_{-1} = Ĉ(0), P_0, …, P_tip and their velocities.
    pub initial_points: Vec<Vec3>,
    pub initial_velocities: Vec<Vec3>,
}

impl Model {
    /// Validates `scenario` and builds its model.
    pub fn new(scenario: &Scenario) -> Result<Model, ScenarioError> {
        Model::build(scenario.clone().validated()?.into_inner())
    }

    /// The model of a scenario already validated (no second validation).
    pub fn from_valid(scenario: &ValidScenario) -> Result<Model, ScenarioError> {
        Model::build((**scenario).clone())
    }

    fn build(sc: Scenario) -> Result<Model, ScenarioError> {
        let track = TrackCurve::new(&sc.platform_p.track);
        let release_rate = Profile::new(&sc.platform_p.release_rate_mps);
        let c_path = PathCurve::new(&sc.platform_c.path);
        let tip = match &sc.tip {
            TipCondition::Track => TipMode::Track,
            TipCondition::Fixed => TipMode::Fixed(Vec3::zeros()),
            TipCondition::Path { path } => TipMode::Path(PathCurve::new(path)),
            TipCondition::Free => TipMode::Free,
        };
        let schedule = sc
            .platform_p
            .link_schedule
            .iter()
            .map(|b| (b.count.unwrap_or(u32::MAX), b.length_m))
            .collect();
        let t_end = sc.simulation.t_end_s;
        let mut breakpoints: Vec<f64> = release_rate.breakpoints(t_end).collect();
        breakpoints.extend(c_path.breakpoints(t_end));
        if let TipMode::Path(p) = &tip {
            breakpoints.extend(p.breakpoints(t_end));
        }
        breakpoints.extend(sc.events.disconnect_p_s.filter(|&t| t > 0.0 && t < t_end));
        breakpoints.extend(sc.events.disconnect_c_s.filter(|&t| t > 0.0 && t < t_end));
        breakpoints.sort_by(|a, b| a.partial_cmp(b).unwrap());
        breakpoints.dedup();

        let c = &sc.cable;
        let e = &sc.environment;
        let mut model = Model {
            rho: c.linear_density_kg_m,
            diameter: c.diameter_m,
            drag_normal: c.drag_normal,
            drag_tangential: c.drag_tangential,
            bending_stiffness: c.bending_stiffness_n_m2,
            bending_damping: c.bending_damping_n_m2_s,
            axial_stiffness_n: c.axial_stiffness_n,
            axial_damping_ns: c.axial_damping_ns.unwrap_or(0.0),
            elastic_segment_m: c
                .elastic_segment_length_m
                .unwrap_or(DEFAULT_ELASTIC_SEGMENT_M),
            elastic_segment_damping: c
                .elastic_segment_damping_ratio
                .unwrap_or(DEFAULT_ELASTIC_SEGMENT_DAMPING),
            gravity: Vec3::new(0.0, -e.gravity_mps2, 0.0),
            air_density: e.air_density_kg_m3,
            wind: Vec3::from(e.wind.velocity()),
            wind_field: crate::wind::WindField::new(&e.wind),
            track,
            release_rate,
            release_s0: 0.0,
            schedule,
            c_path,
            container: sc.platform_c.container_m,
            split_length: sc.platform_c.split_length_m,
            tension_limit: sc.platform_c.tension_limit_n,
            tip,
            disconnect_p: sc.events.disconnect_p_s,
            disconnect_c: sc.events.disconnect_c_s,
            solver: sc.simulation.solver,
            sim: sc.simulation.clone(),
            breakpoints,
            initial_points: vec![],
            initial_velocities: vec![],
            scenario: sc,
        };
        model.place_initial_cable()?;
        model.check_track_covers_mission()?;
        check_path_speed(
            "platform_c.path",
            "Ĉ",
            &model.c_path,
            &model.breakpoints,
            t_end,
        )?;
        if let TipMode::Path(p) = &model.tip {
            check_path_speed("tip.path", "the tip", p, &model.breakpoints, t_end)?;
        }
        Ok(model)
    }

    /// P̄'s TP parameter at time t: s0 + ∫ rate.
    pub fn release_param(&self, t: f64) -> (f64, f64) {
        (
            self.release_s0 + self.release_rate.integral(t),
            self.release_rate.rate(t).0,
        )
    }

    /// Length of the k-th link released from P (k = 0 is the first released).
    pub fn scheduled_length(&self, k: u32) -> f64 {
        let mut rest = k;
        for &(count, len) in &self.schedule {
            if rest < count {
                return len;
            }
            rest -= count;
        }
        self.schedule.last().unwrap().1
    }

    fn place_initial_cable(&mut self) -> Result<(), ScenarioError> {
        let c0 = self.c_path.eval(0.0);
        let tip_on_track = self.tip == TipMode::Track;
        match self.scenario.initial_cable.clone() {
            InitialCable::SingleLink { length_m } => {
                // P̄ ahead of the TP point nearest Ĉ(0), at chord distance length_m.
                let (mut s, _) = self.track.project(&c0.pos, c0.pos.x);
                let (_, s_max) = self.track.parameter_range();
                let step = length_m / 32.0;
                let dist = |s: f64| (self.track.eval(s).pos - c0.pos).norm();
                let mut guard = 0;
                while dist(s + step) < length_m {
                    s += step;
                    guard += 1;
                    if s > s_max || guard > 1_000_000 {
                        return Err(ScenarioError::new(
                            "initial_cable.length_m",
                            "TP never gets this far from Ĉ(0): no place for P̄",
                        ));
                    }
                }
                let (mut lo, mut hi) = (s, s + step);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if dist(mid) < length_m {
                        lo = mid
                    } else {
                        hi = mid
                    }
                }
                self.release_s0 = 0.5 * (lo + hi);
                let tip = self.track.eval(self.release_s0);
                // Tip velocity from Eqs. 62–63 in vector form: v_tip ∥ n_t and the rod keeps
                // its length, so v_tip = (v^Ĉ·u / n_t·u) n_t.
                let u = (tip.pos - c0.pos).normalize();
                let v_tip = match &self.tip {
                    TipMode::Track => {
                        let (nt, _, _) = track_frame(&tip.d1);
                        let y = nt.dot(&u);
                        if y.abs() < 1e-9 {
                            return Err(ScenarioError::new(
                                "initial_cable.length_m",
                                "the initial link is perpendicular to TP: the tip velocity (Eq. 62) is undefined",
                            ));
                        }
                        nt * (c0.d1.dot(&u) / y)
                    }
                    _ => c0.d1,
                };
                if let TipMode::Fixed(p) = &mut self.tip {
                    *p = tip.pos;
                    if c0.d1.dot(&u).abs() > 1e-12 {
                        return Err(ScenarioError::new(
                            "tip.condition",
                            "a fixed tip needs Ĉ(0) to move perpendicular to the initial link",
                        ));
                    }
                }
                self.initial_points = vec![c0.pos, tip.pos];
                self.initial_velocities = vec![c0.d1, v_tip];
            }
            InitialCable::Polyline {
                points_m,
                velocities_mps,
            } => {
                let pts: Vec<Vec3> = points_m.iter().map(|p| Vec3::from(*p)).collect();
                let vels: Vec<Vec3> = match &velocities_mps {
                    Some(v) => v.iter().map(|p| Vec3::from(*p)).collect(),
                    None => vec![Vec3::zeros(); pts.len()],
                };
                let scale = pts.iter().map(|p| p.norm()).fold(1.0, f64::max);
                if (pts[0] - c0.pos).norm() > 1e-9 * scale {
                    return Err(ScenarioError::new(
                        "initial_cable.points_m.0",
                        format!("must be Ĉ(0) = {:?}", c0.pos.as_slice()),
                    ));
                }
                if velocities_mps.is_none() && c0.d1.norm() > 1e-9 {
                    return Err(ScenarioError::new(
                        "initial_cable.velocities_mps",
                        format!(
                            "is required here: its default (every point at rest) needs Ĉ at rest at t = 0, but Ĉ moves at {:?} m/s",
                            c0.d1.as_slice()
                        ),
                    ));
                }
                if (vels[0] - c0.d1).norm() > 1e-9 * (1.0 + c0.d1.norm()) {
                    return Err(ScenarioError::new(
                        "initial_cable.velocities_mps.0",
                        format!("must be Ĉ's velocity at t = 0, {:?}", c0.d1.as_slice()),
                    ));
                }
                let vscale = vels.iter().map(|v| v.norm()).fold(1.0, f64::max);
                for i in 1..pts.len() {
                    let d = pts[i] - pts[i - 1];
                    if d.norm() <= 1e-9 * scale {
                        return Err(ScenarioError::new(
                            format!("initial_cable.points_m.{i}"),
                            "repeats the previous point (zero-length link)",
                        ));
                    }
                    let rate = (vels[i] - vels[i - 1]).dot(&d.normalize());
                    if rate.abs() > 1e-9 * vscale {
                        return Err(ScenarioError::new(
                            format!("initial_cable.velocities_mps.{i}"),
                            format!(
                                "stretches link {} at {rate:e} m/s: rods are inextensible",
                                i - 1
                            ),
                        ));
                    }
                }
                let tip = *pts.last().unwrap();
                let vt = *vels.last().unwrap();
                if tip_on_track {
                    let (s, d) = self.track.project(&tip, tip.x);
                    if d > 1e-9 * scale {
                        return Err(ScenarioError::new(
                            "initial_cable.points_m",
                            format!("the last point is {d:e} m off TP; the tip must start on TP"),
                        ));
                    }
                    self.release_s0 = s;
                    let (nt, _, _) = track_frame(&self.track.eval(s).d1);
                    if (vt - nt * vt.dot(&nt)).norm() > 1e-9 * vscale {
                        return Err(ScenarioError::new(
                            "initial_cable.velocities_mps",
                            "the tip's velocity must be tangent to TP",
                        ));
                    }
                }
                match &mut self.tip {
                    TipMode::Fixed(p) => {
                        *p = tip;
                        if vt.norm() > 1e-12 {
                            return Err(ScenarioError::new(
                                "initial_cable.velocities_mps",
                                "a fixed tip must start at rest",
                            ));
                        }
                    }
                    TipMode::Path(path) => {
                        let j = path.eval(0.0);
                        if (j.pos - tip).norm() > 1e-9 * scale || (j.d1 - vt).norm() > 1e-9 * vscale
                        {
                            return Err(ScenarioError::new(
                                "tip.path",
                                "must start at the initial tip point with its velocity",
                            ));
                        }
                    }
                    _ => {}
                }
                self.initial_points = pts;
                self.initial_velocities = vels;
            }
        }
        Ok(())
    }

    fn check_track_covers_mission(&self) -> Result<(), ScenarioError> {
        if self.tip != TipMode::Track {
            return Ok(());
        }
        let (s_min, s_max) = self.track.parameter_range();
        let t_end = self.sim.t_end_s;
        let s_end = self.release_param(t_end).0;
        if s_end > s_max || s_end < s_min {
            return Err(ScenarioError::new(
                "platform_p.track.waypoints_m",
                format!(
                    "TP is shorter than the mission: P̄ reaches s = {s_end:.3} m by t = {t_end} s, the spline spans [{s_min:.3}, {s_max:.3}] m"
                ),
            ));
        }
        Ok(())
    }
}

/// The fastest a prescribed point (Ĉ, a tip on a path) may move: the speed of sound in air at
/// 20 °C. The drag law (docs/physics.md) is incompressible, and a path beyond it is a typo in
/// its knots (1 000 m in 1 ms is 10⁶ m/s), which the run would otherwise meet only as
/// thousands of links paid out at once ("link capacity exceeded").
pub const MAX_PATH_SPEED_MPS: f64 = 343.0;

/// Samples per interval between breakpoints in [`check_path_speed`]: a cubic spline segment's
/// speed has at most two maxima inside, and an orbit's varies slowly, so 64 evenly spaced
/// samples (and both ends) find a bad maximum to a few per cent.
const SPEED_SAMPLES: usize = 64;

/// Refuses a point path that moves faster than [`MAX_PATH_SPEED_MPS`] in [0, t_end], naming
/// the speed and when.
fn check_path_speed(
    field: &str,
    who: &str,
    path: &PathCurve,
    breakpoints: &[f64],
    t_end: f64,
) -> Result<(), ScenarioError> {
    let mut knots: Vec<f64> = std::iter::once(0.0)
        .chain(
            breakpoints
                .iter()
                .copied()
                .filter(|&t| t > 0.0 && t < t_end),
        )
        .chain(std::iter::once(t_end))
        .collect();
    if let PathCurve::Spline(sp) = path {
        knots.extend(sp.knot.iter().copied().filter(|&k| k > 0.0 && k < t_end));
    }
    knots.sort_by(f64::total_cmp);
    knots.dedup();
    let mut fastest = (0.0_f64, 0.0_f64);
    for w in knots.windows(2) {
        for i in 0..=SPEED_SAMPLES {
            let t = w[0] + (w[1] - w[0]) * i as f64 / SPEED_SAMPLES as f64;
            let v = path.eval(t).d1.norm();
            if v > fastest.0 || v.is_nan() {
                fastest = (v, t);
            }
        }
    }
    if fastest.0 > MAX_PATH_SPEED_MPS || fastest.0.is_nan() {
        return Err(ScenarioError::new(
            field,
            format!(
                "{who} moves at {:.4e} m/s at t = {:.6} s, faster than sound in air ({MAX_PATH_SPEED_MPS} m/s), beyond the drag law and any platform: check the path's points and times",
                fastest.0, fastest.1
            ),
        ));
    }
    Ok(())
}
