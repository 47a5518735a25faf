//! Semantic validation: every error names the dotted field and the reason.

use super::schema::*;
use super::ScenarioError;

type R = Result<(), ScenarioError>;

fn finite(field: &str, x: f64) -> R {
    if x.is_finite() {
        Ok(())
    } else {
        Err(ScenarioError::new(
            field,
            format!("must be a finite number, got {x}"),
        ))
    }
}

fn positive(field: &str, x: f64) -> R {
    finite(field, x)?;
    if x > 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::new(field, format!("must be > 0, got {x}")))
    }
}

fn non_negative(field: &str, x: f64) -> R {
    finite(field, x)?;
    if x >= 0.0 {
        Ok(())
    } else {
        Err(ScenarioError::new(field, format!("must be ≥ 0, got {x}")))
    }
}

fn finite_vec(field: &str, v: &[f64]) -> R {
    for (i, x) in v.iter().enumerate() {
        finite(&format!("{field}.{i}"), *x)?;
    }
    Ok(())
}

fn piecewise(field: &str, p: &PiecewiseLinear) -> R {
    if p.t_s.is_empty() {
        return Err(ScenarioError::new(
            format!("{field}.t_s"),
            "needs at least one breakpoint",
        ));
    }
    if p.t_s.len() != p.value.len() {
        return Err(ScenarioError::new(
            format!("{field}.value"),
            format!("has {} entries but t_s has {}", p.value.len(), p.t_s.len()),
        ));
    }
    finite_vec(&format!("{field}.t_s"), &p.t_s)?;
    finite_vec(&format!("{field}.value"), &p.value)?;
    if p.t_s.windows(2).any(|w| w[1] <= w[0]) {
        return Err(ScenarioError::new(
            format!("{field}.t_s"),
            "must be strictly increasing",
        ));
    }
    Ok(())
}

fn point_path(field: &str, p: &PointPath, t_end: f64) -> R {
    match p {
        PointPath::Orbit {
            origin_m,
            radius_a_m,
            radius_b_m,
            climb_mps,
            angular_rate_rad_s,
        } => {
            finite_vec(&format!("{field}.origin_m"), origin_m)?;
            finite_vec(&format!("{field}.radius_a_m"), radius_a_m)?;
            finite_vec(&format!("{field}.radius_b_m"), radius_b_m)?;
            finite_vec(&format!("{field}.climb_mps"), climb_mps)?;
            piecewise(&format!("{field}.angular_rate_rad_s"), angular_rate_rad_s)
        }
        PointPath::Spline { t_s, points_m } => {
            if t_s.len() < 2 {
                return Err(ScenarioError::new(
                    format!("{field}.t_s"),
                    "needs at least 2 knots",
                ));
            }
            if t_s.len() != points_m.len() {
                return Err(ScenarioError::new(
                    format!("{field}.points_m"),
                    format!("has {} points but t_s has {}", points_m.len(), t_s.len()),
                ));
            }
            finite_vec(&format!("{field}.t_s"), t_s)?;
            for (i, q) in points_m.iter().enumerate() {
                finite_vec(&format!("{field}.points_m.{i}"), q)?;
            }
            if t_s.windows(2).any(|w| w[1] <= w[0]) {
                return Err(ScenarioError::new(
                    format!("{field}.t_s"),
                    "must be strictly increasing",
                ));
            }
            if t_s[0] > 0.0 || *t_s.last().unwrap() < t_end {
                return Err(ScenarioError::new(
                    format!("{field}.t_s"),
                    format!(
                        "the spline covers [{}, {}] s but the mission needs [0, {t_end}] s",
                        t_s[0],
                        t_s.last().unwrap()
                    ),
                ));
            }
            Ok(())
        }
        PointPath::Fixed { point_m } => finite_vec(&format!("{field}.point_m"), point_m),
    }
}

/// The output grid k·Δt over [0, t_end] is built before the run (both backends sample on it,
/// the GPU kernel from a buffer) and every row is kept in memory: more than
/// [`MAX_OUTPUT_ROWS`] rows are refused before anything is allocated.
fn output_grid(t_end_s: f64, interval_s: f64) -> R {
    let rows = (t_end_s / interval_s).floor() + 1.0;
    if rows > MAX_OUTPUT_ROWS as f64 {
        return Err(ScenarioError::new(
            "simulation.output_interval_s",
            format!(
                "{interval_s} s over simulation.t_end_s = {t_end_s} s gives {rows:.3e} output rows, more than the limit of {MAX_OUTPUT_ROWS}: raise output_interval_s to at least {:.3e} s, or shorten t_end_s",
                t_end_s / (MAX_OUTPUT_ROWS - 1) as f64
            ),
        ));
    }
    Ok(())
}

/// P̄ starts ahead of Ĉ on TP and moves on along increasing s (docs/scenario.md,
/// `platform_p`): a negative ds/dt would run it back towards Ĉ, against the cable it pays
/// out, which the release model (links released as P̄ moves away) does not describe.
fn release_rate_not_negative(p: &PiecewiseLinear) -> R {
    match p.value.iter().position(|&v| v < 0.0) {
        Some(i) => Err(ScenarioError::new(
            format!("platform_p.release_rate_mps.value.{i}"),
            format!(
                "must be ≥ 0, got {}: P̄ moves along TP in the direction of increasing s, away from Ĉ (a profile is linear between breakpoints, so a value ≥ 0 at each keeps it ≥ 0 throughout)",
                p.value[i]
            ),
        )),
        None => Ok(()),
    }
}

/// Most rows of the output grid (`simulation.t_end_s / output_interval_s + 1`): a million
/// `timeseries.csv` rows are ≈ 100 MB in memory and 150 MB on disk.
pub const MAX_OUTPUT_ROWS: u64 = 1_000_000;

impl Scenario {
    /// The snapshot times after `simulation.t_end_s` (they are skipped; `run` says so).
    pub fn snapshots_after_end(&self) -> Vec<f64> {
        let t_end = self.simulation.t_end_s;
        self.simulation
            .snapshot_times_s
            .iter()
            .copied()
            .filter(|&t| t > t_end)
            .collect()
    }

    /// Checks everything that can be checked without simulating. Geometry that needs the
    /// trajectories (initial placement, spline coverage of TP) is checked when the model is
    /// built (`Model::new`), with the same kind of error.
    pub fn validate(&self) -> R {
        let c = &self.cable;
        positive("cable.linear_density_kg_m", c.linear_density_kg_m)?;
        positive("cable.diameter_m", c.diameter_m)?;
        non_negative("cable.drag_normal", c.drag_normal)?;
        non_negative("cable.drag_tangential", c.drag_tangential)?;
        non_negative("cable.bending_stiffness_n_m2", c.bending_stiffness_n_m2)?;
        non_negative("cable.bending_damping_n_m2_s", c.bending_damping_n_m2_s)?;
        if let Some(ea) = c.axial_stiffness_n {
            positive("cable.axial_stiffness_n", ea)?;
        }
        for (field, value, check) in [
            (
                "cable.axial_damping_ns",
                c.axial_damping_ns,
                non_negative as fn(&str, f64) -> R,
            ),
            (
                "cable.elastic_segment_length_m",
                c.elastic_segment_length_m,
                positive,
            ),
            (
                "cable.elastic_segment_damping_ratio",
                c.elastic_segment_damping_ratio,
                non_negative,
            ),
        ] {
            if let Some(x) = value {
                check(field, x)?;
                if c.axial_stiffness_n.is_none() {
                    return Err(ScenarioError::new(
                        field,
                        "applies to the elastic line only: give cable.axial_stiffness_n too",
                    ));
                }
            }
        }

        let e = &self.environment;
        non_negative("environment.gravity_mps2", e.gravity_mps2)?;
        non_negative("environment.air_density_kg_m3", e.air_density_kg_m3)?;
        let w = &e.wind;
        let polar = w.speed_mps.is_some() || w.azimuth_deg.is_some() || w.elevation_deg.is_some();
        match (&w.vector_mps, polar) {
            (Some(v), false) => finite_vec("environment.wind.vector_mps", v)?,
            (None, true) => {
                let s = w.speed_mps.ok_or_else(|| {
                    ScenarioError::new(
                        "environment.wind.speed_mps",
                        "required with azimuth/elevation",
                    )
                })?;
                non_negative("environment.wind.speed_mps", s)?;
                finite("environment.wind.azimuth_deg", w.azimuth_deg.unwrap_or(0.0))?;
                finite(
                    "environment.wind.elevation_deg",
                    w.elevation_deg.unwrap_or(0.0),
                )?;
            }
            (Some(_), true) => {
                return Err(ScenarioError::new(
                    "environment.wind",
                    "give either vector_mps or speed_mps (+ azimuth_deg, elevation_deg), not both",
                ))
            }
            (None, false) => {
                return Err(ScenarioError::new(
                    "environment.wind",
                    "give vector_mps, or speed_mps with azimuth_deg and elevation_deg",
                ))
            }
        }

        validate_wind_field(w)?;

        let s = &self.simulation;
        positive("simulation.t_end_s", s.t_end_s)?;
        positive("simulation.output_interval_s", s.output_interval_s)?;
        positive("simulation.rtol", s.rtol)?;
        positive("simulation.atol", s.atol)?;
        positive("simulation.event_time_tol_s", s.event_time_tol_s)?;
        positive("simulation.initial_step_s", s.initial_step_s)?;
        positive("simulation.min_step_s", s.min_step_s)?;
        positive("simulation.max_step_s", s.max_step_s)?;
        positive(
            "simulation.three_pass_max_turning_rad",
            s.three_pass_max_turning_rad,
        )?;
        positive("simulation.max_tip_drift_m", s.max_tip_drift_m)?;
        non_negative(
            "simulation.clearance_near_field_m",
            s.clearance_near_field_m,
        )?;
        if s.min_step_s > s.max_step_s {
            return Err(ScenarioError::new(
                "simulation.min_step_s",
                "must not exceed max_step_s",
            ));
        }
        if s.max_links < 1 {
            return Err(ScenarioError::new("simulation.max_links", "must be ≥ 1"));
        }
        if s.max_steps < 1 {
            return Err(ScenarioError::new("simulation.max_steps", "must be ≥ 1"));
        }
        output_grid(s.t_end_s, s.output_interval_s)?;
        for (i, t) in s.snapshot_times_s.iter().enumerate() {
            let f = format!("simulation.snapshot_times_s.{i}");
            // times after t_end_s are skipped with a note (`Scenario::snapshots_after_end`),
            // so shortening a run needs no other change
            non_negative(&f, *t)?;
        }

        let p = &self.platform_p;
        match &p.track {
            Track::Sines { y_terms, z_terms } => {
                for (name, terms) in [("y_terms", y_terms), ("z_terms", z_terms)] {
                    for (i, term) in terms.iter().enumerate() {
                        let f = format!("platform_p.track.{name}.{i}");
                        finite(&format!("{f}.amplitude_m"), term.amplitude_m)?;
                        positive(&format!("{f}.period_m"), term.period_m)?;
                        finite(&format!("{f}.phase_rad"), term.phase_rad)?;
                    }
                }
            }
            Track::Spline { waypoints_m } => {
                if waypoints_m.len() < 2 {
                    return Err(ScenarioError::new(
                        "platform_p.track.waypoints_m",
                        "needs at least 2 waypoints",
                    ));
                }
                for (i, q) in waypoints_m.iter().enumerate() {
                    finite_vec(&format!("platform_p.track.waypoints_m.{i}"), q)?;
                }
                for (i, w) in waypoints_m.windows(2).enumerate() {
                    let d = ((w[1][0] - w[0][0]).powi(2)
                        + (w[1][1] - w[0][1]).powi(2)
                        + (w[1][2] - w[0][2]).powi(2))
                    .sqrt();
                    if d <= 0.0 {
                        return Err(ScenarioError::new(
                            format!("platform_p.track.waypoints_m.{}", i + 1),
                            "repeats the previous waypoint",
                        ));
                    }
                }
            }
        }
        piecewise("platform_p.release_rate_mps", &p.release_rate_mps)?;
        release_rate_not_negative(&p.release_rate_mps)?;
        if p.link_schedule.is_empty() {
            return Err(ScenarioError::new(
                "platform_p.link_schedule",
                "needs at least one block",
            ));
        }
        for (i, b) in p.link_schedule.iter().enumerate() {
            let f = format!("platform_p.link_schedule.{i}");
            positive(&format!("{f}.length_m"), b.length_m)?;
            let last = i + 1 == p.link_schedule.len();
            match (b.count, last) {
                (Some(0), _) => {
                    return Err(ScenarioError::new(format!("{f}.count"), "must be ≥ 1"));
                }
                (None, false) => {
                    return Err(ScenarioError::new(
                        format!("{f}.count"),
                        "required on every block but the last",
                    ));
                }
                _ => {}
            }
        }

        let pc = &self.platform_c;
        point_path("platform_c.path", &pc.path, s.t_end_s)?;
        non_negative("platform_c.container_m", pc.container_m)?;
        positive("platform_c.split_length_m", pc.split_length_m)?;
        positive("platform_c.tension_limit_n", pc.tension_limit_n)?;

        match &self.initial_cable {
            InitialCable::SingleLink { length_m } => positive("initial_cable.length_m", *length_m)?,
            InitialCable::Polyline {
                points_m,
                velocities_mps,
            } => {
                if points_m.len() < 2 {
                    return Err(ScenarioError::new(
                        "initial_cable.points_m",
                        "needs at least 2 points (one link)",
                    ));
                }
                for (i, q) in points_m.iter().enumerate() {
                    finite_vec(&format!("initial_cable.points_m.{i}"), q)?;
                }
                if let Some(v) = velocities_mps {
                    if v.len() != points_m.len() {
                        return Err(ScenarioError::new(
                            "initial_cable.velocities_mps",
                            format!(
                                "has {} entries but points_m has {}",
                                v.len(),
                                points_m.len()
                            ),
                        ));
                    }
                    for (i, q) in v.iter().enumerate() {
                        finite_vec(&format!("initial_cable.velocities_mps.{i}"), q)?;
                    }
                }
                if points_m.len() - 1 > s.max_links {
                    return Err(ScenarioError::new(
                        "initial_cable.points_m",
                        format!(
                            "{} links exceed simulation.max_links = {}",
                            points_m.len() - 1,
                            s.max_links
                        ),
                    ));
                }
            }
        }
        if let TipCondition::Path { path } = &self.tip {
            point_path("tip.path", path, s.t_end_s)?;
        }
        if let Some(t) = self.events.disconnect_p_s {
            non_negative("events.disconnect_p_s", t)?;
        }
        if let Some(t) = self.events.disconnect_c_s {
            non_negative("events.disconnect_c_s", t)?;
        }
        Ok(())
    }
}

/// The profile, the turbulence and the gusts of `environment.wind` (the mean's form is
/// checked above).
fn validate_wind_field(w: &Wind) -> R {
    const P: &str = "environment.wind";
    if let Some(p) = &w.profile {
        let href = p.reference_height_m.ok_or_else(|| {
            ScenarioError::new(
                format!("{P}.profile.reference_height_m"),
                "required: the mean wind given is the wind at this height (n2)",
            )
        })?;
        finite(&format!("{P}.profile.reference_height_m"), href)?;
        let ground = p.ground_height_m.ok_or_else(|| {
            ScenarioError::new(
                format!("{P}.profile.ground_height_m"),
                "required: the height of the ground (n2) the law is written from",
            )
        })?;
        finite(&format!("{P}.profile.ground_height_m"), ground)?;
        if href <= ground {
            return Err(ScenarioError::new(
                format!("{P}.profile.reference_height_m"),
                format!("must be above the ground ({ground} m), got {href}"),
            ));
        }
        match p.law {
            WindProfileLaw::Power => {
                let a = p.exponent.ok_or_else(|| {
                    ScenarioError::new(
                        format!("{P}.profile.exponent"),
                        "required by law = \"power\"",
                    )
                })?;
                non_negative(&format!("{P}.profile.exponent"), a)?;
                if p.roughness_length_m.is_some() {
                    return Err(ScenarioError::new(
                        format!("{P}.profile.roughness_length_m"),
                        "belongs to law = \"log\", not \"power\"",
                    ));
                }
            }
            WindProfileLaw::Log => {
                let z0 = p.roughness_length_m.ok_or_else(|| {
                    ScenarioError::new(
                        format!("{P}.profile.roughness_length_m"),
                        "required by law = \"log\"",
                    )
                })?;
                positive(&format!("{P}.profile.roughness_length_m"), z0)?;
                if z0 >= href - ground {
                    return Err(ScenarioError::new(
                        format!("{P}.profile.roughness_length_m"),
                        format!(
                            "must be below the reference height above ground ({} m), got {z0}",
                            href - ground
                        ),
                    ));
                }
                if p.exponent.is_some() {
                    return Err(ScenarioError::new(
                        format!("{P}.profile.exponent"),
                        "belongs to law = \"power\", not \"log\"",
                    ));
                }
            }
        }
    }
    let carried = w.turbulence.is_some() || !w.gusts.is_empty();
    if carried && super::WindFrame::of_mean(super::Vec3::from(w.velocity())).is_none() {
        let what = if w.turbulence.is_some() {
            "turbulence"
        } else {
            "gusts"
        };
        return Err(ScenarioError::new(
            format!("{P}.{what}"),
            "needs a mean wind that is not zero and not within 1° of vertical: the mean wind carries the frozen field and sets its frame",
        ));
    }
    if let Some(t) = &w.turbulence {
        let (key, values) = match (t.sigma_mps, t.intensity) {
            (Some(s), None) => ("sigma_mps", s),
            (None, Some(i)) => ("intensity", i),
            (Some(_), Some(_)) => {
                return Err(ScenarioError::new(
                    format!("{P}.turbulence.intensity"),
                    "give sigma_mps or intensity, not both",
                ))
            }
            (None, None) => {
                return Err(ScenarioError::new(
                    format!("{P}.turbulence.sigma_mps"),
                    "is required (or intensity = [I1, I2, I3], σ = I·|V|)",
                ))
            }
        };
        for (i, s) in values.iter().enumerate() {
            non_negative(&format!("{P}.turbulence.{key}.{i}"), *s)?;
        }
        positive(&format!("{P}.turbulence.length_scale_m"), t.length_scale_m)?;
        if let Some(h) = t.station_spacing_m {
            positive(&format!("{P}.turbulence.station_spacing_m"), h)?;
        }
    }
    for (i, g) in w.gusts.iter().enumerate() {
        finite_vec(&format!("{P}.gusts.{i}.amplitude_mps"), &g.amplitude_mps)?;
        positive(&format!("{P}.gusts.{i}.length_m"), g.length_m)?;
        finite(&format!("{P}.gusts.{i}.start_s"), g.start_s)?;
    }
    Ok(())
}
