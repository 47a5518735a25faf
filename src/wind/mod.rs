//! The wind a deployment sees: the mean wind (the scenario's vector, at the reference height)
//! times a shear profile of height, plus frozen von Kármán turbulence and discrete 1 − cos
//! gusts, both carried by the mean wind (Taylor). [`WindField`] is built from the scenario
//! once and is read-only; the wind is a function of (field, position, time).
//!
//! Frames: the turbulence's σ components and the gusts' amplitudes are given in the wind
//! frame ([`WindFrame`]: along the mean wind, "up" across it, e1 × e2); the field returns
//! n-frame vectors. docs/scenario.md has the mapping.

pub mod gust;
pub mod profile;
pub mod stations;
pub mod sweep;
pub mod turbulence;

pub use gust::Gust;
pub use profile::ShearProfile;
pub use stations::Stations;
pub use turbulence::{Mode, Turbulence, TURBULENCE_MODES};

use crate::scenario::{Wind, WindFrame, WindProfileLaw};
use crate::trajectory::Vec3;

/// The compiled wind of one deployment.
#[derive(Debug, Clone, PartialEq)]
pub struct WindField {
    /// The mean wind at the reference height (the scenario's vector).
    pub mean: Vec3,
    pub profile: Option<ShearProfile>,
    pub turbulence: Option<Turbulence>,
    pub gusts: Vec<Gust>,
}

impl WindField {
    /// The field of a validated scenario's wind.
    pub fn new(wind: &Wind) -> WindField {
        let mean = Vec3::from(wind.velocity());
        let frame = WindFrame::of_mean(mean);
        let profile = wind.profile.as_ref().map(|p| {
            let reference_height_m = p.reference_height_m.unwrap_or(0.0);
            let ground_height_m = p.ground_height_m.unwrap_or(0.0);
            match p.law {
                WindProfileLaw::Power => ShearProfile::Power {
                    exponent: p.exponent.unwrap_or(0.0),
                    reference_height_m,
                    ground_height_m,
                },
                WindProfileLaw::Log => ShearProfile::Log {
                    roughness_length_m: p.roughness_length_m.unwrap_or(0.0),
                    reference_height_m,
                    ground_height_m,
                },
            }
        });
        // validation guarantees a frame wherever turbulence or gusts are given
        let turbulence = wind.turbulence.as_ref().zip(frame).map(|(t, f)| {
            Turbulence::new(
                t.sigma(mean.norm()),
                t.length_scale_m,
                t.seed,
                &f,
                mean,
                t.station_spacing_m.unwrap_or(0.5 * t.length_scale_m),
            )
        });
        let gusts = match frame {
            Some(f) => wind
                .gusts
                .iter()
                .map(|g| Gust {
                    amplitude: f.to_n(g.amplitude_mps),
                    length_m: g.length_m,
                    start_s: g.start_s,
                    direction: f.e1,
                    speed_mps: mean.norm(),
                })
                .collect(),
            None => vec![],
        };
        WindField {
            mean,
            profile,
            turbulence,
            gusts,
        }
    }

    /// One vector everywhere and always (today's wind): the drag takes the old path.
    pub fn is_constant(&self) -> bool {
        self.profile.is_none() && self.turbulence.is_none() && self.gusts.is_empty()
    }

    /// The mean wind at `x` (the profile's factor at its height).
    #[inline(always)]
    pub fn mean_at(&self, x: &Vec3) -> Vec3 {
        match &self.profile {
            Some(p) => self.mean * p.factor(x.y),
            None => self.mean,
        }
    }

    /// The gusts' sum at (x, t).
    #[inline(always)]
    pub fn gusts_at(&self, x: &Vec3, t: f64) -> Vec3 {
        let mut v = Vec3::zeros();
        for g in &self.gusts {
            v += g.velocity(x, t);
        }
        v
    }

    /// The turbulence u′ at (x, t) (zero without turbulence).
    #[inline(always)]
    pub fn turbulence_at(&self, x: &Vec3, t: f64) -> Vec3 {
        match &self.turbulence {
            Some(turb) => turb.velocity(x, t),
            None => Vec3::zeros(),
        }
    }

    /// The wind at (x, t): mean × profile + gusts + turbulence.
    pub fn velocity(&self, x: &Vec3, t: f64) -> Vec3 {
        self.mean_at(x) + self.gusts_at(x, t) + self.turbulence_at(x, t)
    }
}
