//! Trajectory families, as data (coefficients) evaluated analytically with their first and
//! second derivatives, so that the WGSL kernel can evaluate the same families
//! (`shaders/trajectory.wgsl`).

mod piecewise;
mod point_path;
mod spline;
mod track;

pub use piecewise::Profile;
pub use point_path::PathCurve;
pub use spline::CubicSpline;
pub use track::{track_frame, TrackCurve};

pub use crate::scenario::Vec3;

/// Position and its first two derivatives with respect to the curve's parameter (time for a
/// path, the track parameter s for TP).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet {
    pub pos: Vec3,
    pub d1: Vec3,
    pub d2: Vec3,
}
