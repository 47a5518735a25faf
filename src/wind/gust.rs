//! Discrete gusts: the "1 − cosine" shape of the aircraft gust standards (e.g. CS-25.341,
//! MIL-F-8785C §3.7.3), frozen and carried by the mean wind.

use crate::trajectory::Vec3;

/// One 1 − cos gust: v = ½ A (1 − cos(2π ξ/ℓ)) for 0 < ξ < ℓ, else 0, where
/// ξ = U (t − t_start) − e1·x is how far the gust's front has passed the point x (the front
/// crosses the plane e1·x = 0 through the frame's origin at t_start). Peak A at ξ = ℓ/2; a
/// point sees it for ℓ/U seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gust {
    /// A in the n-frame (the scenario's wind-frame components, rotated).
    pub amplitude: Vec3,
    pub length_m: f64,
    pub start_s: f64,
    /// The mean wind's direction e1 and speed U at the reference height.
    pub direction: Vec3,
    pub speed_mps: f64,
}

impl Gust {
    /// How far the front has passed `x` at time `t` (m).
    pub fn penetration(&self, x: &Vec3, t: f64) -> f64 {
        self.speed_mps * (t - self.start_s) - self.direction.dot(x)
    }

    /// The shape factor ½ (1 − cos(2π ξ/ℓ)) in [0, 1], as sin²(π ξ/ℓ) (the same function,
    /// without the cancellation of 1 − cos near the gust's ends).
    pub fn shape(&self, xi: f64) -> f64 {
        if xi <= 0.0 || xi >= self.length_m {
            return 0.0;
        }
        let s = (std::f64::consts::PI * xi / self.length_m).sin();
        s * s
    }

    #[inline(always)]
    pub fn velocity(&self, x: &Vec3, t: f64) -> Vec3 {
        self.amplitude * self.shape(self.penetration(x, t))
    }
}
