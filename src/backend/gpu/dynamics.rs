//! Host side of the state-derivative kernel (`shaders/dynamics.wgsl`): packs a batch of
//! deployments (model, discrete state, t, y) structure-of-arrays, as the simulate kernel and
//! the test kernels (tests/common/) read it.
//!
//! Layout: slot s of deployment d at `[s * n_deployments + d]`, for y / dy (slots
//! `Y_HEAD + Y_PER_LINK * max_links`), the link data (length, mass, drag length: 3 per link)
//! and the kernel's scratch (`WS_PER_LINK` per link).

use super::codes::{SOLVER_AUTO, SOLVER_STABLE, SOLVER_THREE_PASS};
use super::error::GpuError;
use super::layout::{DeploymentCoeffs, TrajectoryPool, TIP_FIXED, TIP_FREE, TIP_PATH, TIP_TRACK};
use crate::model::{Model, TipMode};
use crate::scenario::SolverChoice;
use crate::state::{State, Y_HEAD, Y_PER_LINK};
use crate::trajectory::PathCurve;

/// One deployment to evaluate: dy/dt at (t, y) in the discrete state `state` (its y unread).
#[derive(Debug, Clone, Copy)]
pub struct DeploymentInput<'a> {
    pub model: &'a Model,
    pub state: &'a State,
    pub t: f64,
    pub y: &'a [f64],
}

/// A packed batch (f64; cast to the kernel precision on upload).
#[derive(Debug, Clone, Default)]
pub struct RhsBatch {
    pub pool: TrajectoryPool,
    /// The wind fields (group 1, binding 7; entry 0 for a constant wind).
    pub winds: super::wind::WindPool,
    pub deployments: Vec<DeploymentCoeffs<f64>>,
    /// SoA, 3 slots per link
    pub link_data: Vec<f64>,
    /// SoA, `y_slots()` slots
    pub y: Vec<f64>,
    pub max_links: usize,
}

pub fn y_slots(max_links: usize) -> usize {
    Y_HEAD + Y_PER_LINK * max_links
}

impl RhsBatch {
    pub fn n_deployments(&self) -> usize {
        self.deployments.len()
    }

    /// Packs `inputs`, every one with at most `max_links` links. Deployments that share a
    /// `&Model` share its trajectories in the pool.
    pub fn pack(inputs: &[DeploymentInput], max_links: usize) -> Result<RhsBatch, GpuError> {
        let n = inputs.len();
        let mut b = RhsBatch {
            max_links,
            link_data: vec![0.0; 3 * max_links * n],
            y: vec![0.0; y_slots(max_links) * n],
            ..Default::default()
        };
        let mut packed: Vec<(*const Model, [u32; 6])> = vec![];
        for (d, inp) in inputs.iter().enumerate() {
            let (m, st) = (inp.model, inp.state);
            let links = st.modes.n_links();
            if links == 0 || links > max_links {
                return Err(GpuError::Layout(format!(
                    "deployment {d} has {links} links; the batch takes 1 to {max_links}"
                )));
            }
            if inp.y.len() < Y_HEAD + Y_PER_LINK * links {
                return Err(GpuError::Layout(format!("deployment {d}: y is too short")));
            }
            let key = m as *const Model;
            let ix = match packed.iter().find(|(k, _)| *k == key) {
                Some((_, ix)) => *ix,
                None => {
                    let c_path = b.pool.push_path(&m.c_path)?;
                    let track = b.pool.push_track(&m.track)?;
                    let release_rate = b.pool.push_profile(&m.release_rate)?;
                    let (tip_kind, tip_path) = match &m.tip {
                        TipMode::Track => (TIP_TRACK, 0),
                        // the point as a fixed path: the elastic line holds its tip node there
                        TipMode::Fixed(p) => (TIP_FIXED, b.pool.push_path(&PathCurve::Fixed(*p))?),
                        TipMode::Path(p) => (TIP_PATH, b.pool.push_path(p)?),
                        TipMode::Free => (TIP_FREE, 0),
                    };
                    let wind_field = b.winds.push(&m.wind_field)?;
                    let ix = [c_path, track, release_rate, tip_kind, tip_path, wind_field];
                    packed.push((key, ix));
                    ix
                }
            };
            let [c_path, track, release_rate, tip_kind, tip_path, wind_field] = ix;
            b.deployments.push(DeploymentCoeffs {
                c_path,
                track,
                release_rate,
                tip_kind,
                tip_path,
                solver: match m.solver {
                    SolverChoice::ThreePass => SOLVER_THREE_PASS,
                    SolverChoice::Stable => SOLVER_STABLE,
                    SolverChoice::Auto => SOLVER_AUTO,
                },
                n_links: links as u32,
                c_mode: super::codes::c_mode_code(st.modes.c_mode)
                    .map_err(|e| GpuError::Layout(format!("deployment {d}: {e}")))?,
                p_connected: st.modes.p_connected as u32,
                wind_field,
                n_nodes: 0,
                line_c_cut: 0,
                t: inp.t,
                tip_hint: st.modes.tip_hint,
                rho: m.rho,
                diameter: m.diameter,
                drag_normal: m.drag_normal,
                drag_tangential: m.drag_tangential,
                bending_stiffness: m.bending_stiffness,
                bending_damping: m.bending_damping,
                gravity: [m.gravity.x, m.gravity.y, m.gravity.z],
                air_density: m.air_density,
                wind: [m.wind.x, m.wind.y, m.wind.z],
                release_s0: m.release_s0,
                tension_limit: m.tension_limit,
                three_pass_max_turning: m.sim.three_pass_max_turning_rad,
                axial_stiffness_n: m.axial_stiffness_n.unwrap_or(0.0),
                elastic_rest_length_m: st.modes.elastic_rest_length_m,
                elastic_stiffness_n_per_m: st.modes.elastic_stiffness_n_per_m,
                pad_r: 0.0,
            });
            for (k, l) in st.modes.links.iter().enumerate() {
                b.link_data[(3 * k) * n + d] = l.length;
                b.link_data[(3 * k + 1) * n + d] = l.mass;
                b.link_data[(3 * k + 2) * n + d] = l.drag_length;
            }
            for (s, &v) in inp.y[..Y_HEAD + Y_PER_LINK * links].iter().enumerate() {
                b.y[s * n + d] = v;
            }
        }
        Ok(b)
    }
}
