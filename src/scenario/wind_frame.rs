//! The wind-aligned frame (e1 along the mean wind, e2 "up", e3 = e1 × e2) in which the
//! scenario gives the turbulence's σ components and the gusts' amplitudes: part of reading
//! the scenario, so the validator can tell a mean wind that defines no frame.

use super::Vec3;

/// Orthonormal, right-handed: e1 = V̂ (the mean wind at the reference height), e2 = the part
/// of n2 (vertical) normal to e1, normalised, e3 = e1 × e2. For a horizontal mean wind along
/// n1 this is (n1, n2, n3); along n3 it is (n3, n2, −n1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindFrame {
    pub e1: Vec3,
    pub e2: Vec3,
    pub e3: Vec3,
}

/// The smallest horizontal part |V_h|/|V| of a mean wind that carries turbulence or gusts
/// (sin 1°): a vertical mean wind leaves "up" across the wind undefined.
pub const MIN_HORIZONTAL_FRACTION: f64 = 0.017_452_406_437_283_51;

impl WindFrame {
    /// The frame of mean wind `v` (None: zero, or within 1° of vertical).
    pub fn of_mean(v: Vec3) -> Option<WindFrame> {
        let speed = v.norm();
        if speed.is_nan() || speed <= 0.0 {
            return None;
        }
        let e1 = v / speed;
        let n2 = Vec3::new(0.0, 1.0, 0.0);
        let up = n2 - e1 * e1.dot(&n2);
        if up.norm() < MIN_HORIZONTAL_FRACTION {
            return None;
        }
        let e2 = up.normalize();
        let e3 = e1.cross(&e2);
        Some(WindFrame { e1, e2, e3 })
    }

    /// The n-frame vector of wind-frame components c = (c1, c2, c3).
    pub fn to_n(&self, c: [f64; 3]) -> Vec3 {
        self.e1 * c[0] + self.e2 * c[1] + self.e3 * c[2]
    }
}
