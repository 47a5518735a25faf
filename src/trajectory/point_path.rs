use super::{CubicSpline, Jet, Profile, Vec3};
use crate::scenario::PointPath;

/// A point's path in time (Ĉ, or a prescribed tip): position, velocity, acceleration.
#[derive(Debug, Clone, PartialEq)]
pub enum PathCurve {
    /// origin + a (cos α − 1) + b sin α + climb t, α̇ piecewise linear, α(0) = 0.
    Orbit {
        origin: Vec3,
        radius_a: Vec3,
        radius_b: Vec3,
        climb: Vec3,
        angular_rate: Profile,
    },
    Spline(CubicSpline),
    Fixed(Vec3),
}

impl PathCurve {
    pub fn new(path: &PointPath) -> Self {
        match path {
            PointPath::Orbit {
                origin_m,
                radius_a_m,
                radius_b_m,
                climb_mps,
                angular_rate_rad_s,
            } => PathCurve::Orbit {
                origin: Vec3::from(*origin_m),
                radius_a: Vec3::from(*radius_a_m),
                radius_b: Vec3::from(*radius_b_m),
                climb: Vec3::from(*climb_mps),
                angular_rate: Profile::new(angular_rate_rad_s),
            },
            PointPath::Spline { t_s, points_m } => PathCurve::Spline(CubicSpline::new(
                t_s.clone(),
                points_m.iter().map(|p| Vec3::from(*p)).collect(),
            )),
            PointPath::Fixed { point_m } => PathCurve::Fixed(Vec3::from(*point_m)),
        }
    }

    /// (position, velocity, acceleration) at time t.
    pub fn eval(&self, t: f64) -> Jet {
        match self {
            PathCurve::Orbit {
                origin,
                radius_a,
                radius_b,
                climb,
                angular_rate,
            } => {
                let alpha = angular_rate.integral(t);
                let (w, wdot) = angular_rate.rate(t);
                let (s, c) = alpha.sin_cos();
                Jet {
                    pos: origin + radius_a * (c - 1.0) + radius_b * s + climb * t,
                    d1: (radius_b * c - radius_a * s) * w + climb,
                    d2: (radius_b * c - radius_a * s) * wdot
                        - (radius_a * c + radius_b * s) * (w * w),
                }
            }
            PathCurve::Spline(sp) => {
                let (pos, d1, d2) = sp.eval(t);
                Jet { pos, d1, d2 }
            }
            PathCurve::Fixed(p) => Jet {
                pos: *p,
                d1: Vec3::zeros(),
                d2: Vec3::zeros(),
            },
        }
    }

    /// Times where the acceleration jumps (profile breakpoints, spline knots).
    pub fn breakpoints(&self, t_end: f64) -> Vec<f64> {
        match self {
            PathCurve::Orbit { angular_rate, .. } => angular_rate.breakpoints(t_end).collect(),
            PathCurve::Spline(sp) => sp
                .knot
                .iter()
                .copied()
                .filter(|&k| k > 0.0 && k < t_end)
                .collect(),
            PathCurve::Fixed(_) => vec![],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::PiecewiseLinear;

    #[test]
    fn paper_orbit_velocity_matches_the_printed_one() {
        // The paper prints v_3 = 30 α̇ cos α for Ĉ; with y and z swapped back this is ż.
        let path = PathCurve::new(&PointPath::Orbit {
            origin_m: [0.0; 3],
            radius_a_m: [30.0, 0.0, 0.0],
            radius_b_m: [0.0, 0.0, 30.0],
            climb_mps: [0.0, -4.0, 0.0],
            angular_rate_rad_s: PiecewiseLinear {
                t_s: vec![0.0, 2.0, 4.0],
                value: vec![0.0, std::f64::consts::PI, 0.0],
            },
        });
        let t = 1.3;
        let alpha = 0.25 * std::f64::consts::PI * t * t;
        let adot = 0.5 * std::f64::consts::PI * t;
        let j = path.eval(t);
        assert!((j.d1.z - 30.0 * adot * alpha.cos()).abs() < 1e-12);
        assert!((j.d1.y + 4.0).abs() < 1e-15);
        // a full turn in 4 s
        let end = path.eval(4.0).pos;
        assert!((end - Vec3::new(0.0, -16.0, 0.0)).norm() < 1e-10);
        // acceleration by finite differences of the velocity
        let h = 1e-6;
        let fd = (path.eval(t + h).d1 - path.eval(t - h).d1) / (2.0 * h);
        assert!((fd - j.d2).norm() < 1e-6);
    }
}
