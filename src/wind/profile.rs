//! Shear: the mean wind's factor as a function of height (n2), 1 at the reference height.

/// A power or log law of the height above the ground h = y − y_ground, normalised at the
/// reference height: power (h/h_ref)^α, log ln(h/z0)/ln(h_ref/z0). At and below the ground
/// (log: below z0 above it) the factor is 0: no mean wind inside the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ShearProfile {
    Power {
        exponent: f64,
        reference_height_m: f64,
        ground_height_m: f64,
    },
    Log {
        roughness_length_m: f64,
        reference_height_m: f64,
        ground_height_m: f64,
    },
}

impl ShearProfile {
    /// The factor on the reference mean wind at n2 coordinate `y`.
    pub fn factor(&self, y: f64) -> f64 {
        match *self {
            ShearProfile::Power {
                exponent,
                reference_height_m,
                ground_height_m,
            } => {
                let h = y - ground_height_m;
                if h <= 0.0 {
                    return 0.0;
                }
                (h / (reference_height_m - ground_height_m)).powf(exponent)
            }
            ShearProfile::Log {
                roughness_length_m,
                reference_height_m,
                ground_height_m,
            } => {
                let h = y - ground_height_m;
                if h <= roughness_length_m {
                    return 0.0;
                }
                (h / roughness_length_m).ln()
                    / ((reference_height_m - ground_height_m) / roughness_length_m).ln()
            }
        }
    }
}
