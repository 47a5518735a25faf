use super::{CubicSpline, Jet, Vec3};
use crate::scenario::Track;

/// TP as a curve r(s) with r'(s), r''(s). For `sines`, s = x and r = (x, f(x), g(x)) (Eq. 22);
/// for `spline`, s is the cumulative chord length through the waypoints.
#[derive(Debug, Clone, PartialEq)]
pub enum TrackCurve {
    /// y = Σ a sin(k x + φ), z = Σ a sin(k x + φ): (amplitude, wavenumber, phase) triples.
    Sines {
        y_terms: Vec<[f64; 3]>,
        z_terms: Vec<[f64; 3]>,
    },
    Spline(CubicSpline),
}

fn sines(terms: &[[f64; 3]], x: f64) -> (f64, f64, f64) {
    let mut f = (0.0, 0.0, 0.0);
    for &[a, k, ph] in terms {
        let (s, c) = (k * x + ph).sin_cos();
        f.0 += a * s;
        f.1 += a * k * c;
        f.2 -= a * k * k * s;
    }
    f
}

impl TrackCurve {
    pub fn new(track: &Track) -> Self {
        match track {
            Track::Sines { y_terms, z_terms } => {
                let conv = |v: &Vec<crate::scenario::SineTerm>| {
                    v.iter()
                        .map(|t| {
                            [
                                t.amplitude_m,
                                2.0 * std::f64::consts::PI / t.period_m,
                                t.phase_rad,
                            ]
                        })
                        .collect()
                };
                TrackCurve::Sines {
                    y_terms: conv(y_terms),
                    z_terms: conv(z_terms),
                }
            }
            Track::Spline { waypoints_m } => {
                let pts: Vec<Vec3> = waypoints_m.iter().map(|p| Vec3::from(*p)).collect();
                let mut knot = vec![0.0];
                for w in pts.windows(2) {
                    knot.push(knot.last().unwrap() + (w[1] - w[0]).norm());
                }
                TrackCurve::Spline(CubicSpline::new(knot, pts))
            }
        }
    }

    pub fn eval(&self, s: f64) -> Jet {
        match self {
            TrackCurve::Sines { y_terms, z_terms } => {
                let y = sines(y_terms, s);
                let z = sines(z_terms, s);
                Jet {
                    pos: Vec3::new(s, y.0, z.0),
                    d1: Vec3::new(1.0, y.1, z.1),
                    d2: Vec3::new(0.0, y.2, z.2),
                }
            }
            TrackCurve::Spline(sp) => {
                let (pos, d1, d2) = sp.eval(s);
                Jet { pos, d1, d2 }
            }
        }
    }

    /// The parameter range on which the curve is defined by data (splines); unbounded for sines.
    pub fn parameter_range(&self) -> (f64, f64) {
        match self {
            TrackCurve::Sines { .. } => (f64::NEG_INFINITY, f64::INFINITY),
            TrackCurve::Spline(sp) => (sp.first_knot(), sp.last_knot()),
        }
    }

    /// The parameter of the point of TP nearest `p`, by Newton's method on
    /// (r(s) − p)·r'(s) = 0 from `hint`. Returns (s, distance).
    pub fn project(&self, p: &Vec3, hint: f64) -> (f64, f64) {
        let (s, dist, _) = self.project_jet(p, hint);
        (s, dist)
    }

    /// [`TrackCurve::project`] and the curve's jet at the parameter found (the evaluation the
    /// distance is measured from: a caller needing r, r', r'' there need not make it again).
    pub fn project_jet(&self, p: &Vec3, hint: f64) -> (f64, f64, Jet) {
        let mut s = hint;
        // the last jet evaluated, at `at`: reused at the end when the last Newton step left s
        // unchanged (a step below half an ulp of s, the usual end), or none was taken
        let mut last: Option<(f64, Jet)> = None;
        for _ in 0..20 {
            let j = self.eval(s);
            last = Some((s, j));
            let d = j.pos - p;
            let g = d.dot(&j.d1);
            let dg = j.d1.norm_squared() + d.dot(&j.d2);
            if dg <= 0.0 {
                break;
            }
            let step = g / dg;
            s -= step;
            if step.abs() <= 1e-15 * (1.0 + s.abs()) {
                break;
            }
        }
        let jet = match last {
            Some((at, j)) if at.to_bits() == s.to_bits() => j,
            _ => self.eval(s),
        };
        let dist = (jet.pos - p).norm();
        (s, dist, jet)
    }
}

/// The tip frame on TP (Eq. 23): n_t along r', n_p2 = n_t × n_2 normalised (the paper's
/// (−sφ, 0, cφ)), n_p1 = n_p2 × n_t; a track along ±n_2 falls back to n_1 as reference.
pub fn track_frame(d1: &Vec3) -> (Vec3, Vec3, Vec3) {
    let nt = d1.normalize();
    let reference = if nt.y.abs() < 0.9 {
        Vec3::y()
    } else {
        Vec3::x()
    };
    let np2 = nt.cross(&reference).normalize();
    let np1 = np2.cross(&nt);
    (nt, np1, np2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::SineTerm;

    #[test]
    fn frame_matches_paper_angles() {
        // Eq. 22–23 with tan φ = z', tan θ = y' cos φ
        let (yp, zp) = (0.3_f64, -0.2_f64);
        let phi = zp.atan();
        let theta = (yp * phi.cos()).atan();
        let (nt, np1, np2) = track_frame(&Vec3::new(1.0, yp, zp));
        let (st, ct, sp, cp) = (theta.sin(), theta.cos(), phi.sin(), phi.cos());
        assert!((nt - Vec3::new(ct * cp, st, ct * sp)).norm() < 1e-15);
        assert!((np1 - Vec3::new(-st * cp, ct, -st * sp)).norm() < 1e-15);
        assert!((np2 - Vec3::new(-sp, 0.0, cp)).norm() < 1e-15);
    }

    #[test]
    fn projection_finds_the_nearest_point() {
        let tc = TrackCurve::new(&Track::Sines {
            y_terms: vec![SineTerm {
                amplitude_m: 35.0,
                period_m: 700.0,
                phase_rad: 0.0,
            }],
            z_terms: vec![SineTerm {
                amplitude_m: 7.0,
                period_m: 700.0,
                phase_rad: 0.0,
            }],
        });
        let on = tc.eval(123.0);
        let (_, np1, _) = track_frame(&on.d1);
        let (s, d) = tc.project(&(on.pos + np1 * 1e-3), 120.0);
        assert!((s - 123.0).abs() < 1e-6 && (d - 1e-3).abs() < 1e-9);
    }

    /// The jet `project_jet` hands back (reused from Newton's last iteration where that left s
    /// unchanged) is the curve's jet at the parameter found, bit for bit, and the distance is
    /// measured from it; from hints near and far, on and off the curve.
    #[test]
    fn project_jet_is_the_jet_at_the_parameter_found() {
        let tc = TrackCurve::new(&Track::Sines {
            y_terms: vec![SineTerm {
                amplitude_m: 35.0,
                period_m: 700.0,
                phase_rad: 0.3,
            }],
            z_terms: vec![SineTerm {
                amplitude_m: 7.0,
                period_m: 310.0,
                phase_rad: 0.0,
            }],
        });
        let bits = |v: &Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        for (target, off, hint) in [(123.0, 1e-3, 120.0), (40.0, 0.0, 40.0), (500.0, 2.0, 470.0)] {
            let on = tc.eval(target);
            let (_, np1, _) = track_frame(&on.d1);
            let p = on.pos + np1 * off;
            let (s, d, jet) = tc.project_jet(&p, hint);
            let want = tc.eval(s);
            assert_eq!(bits(&jet.pos), bits(&want.pos), "{target}");
            assert_eq!(bits(&jet.d1), bits(&want.d1), "{target}");
            assert_eq!(bits(&jet.d2), bits(&want.d2), "{target}");
            assert_eq!(d.to_bits(), (want.pos - p).norm().to_bits(), "{target}");
            assert_eq!((s, d), tc.project(&p, hint));
        }
    }
}
