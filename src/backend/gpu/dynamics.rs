//! Host side of the state-derivative kernel (`shaders/dynamics.wgsl`): packs a batch of
//! deployments (model, discrete state, t, y) structure-of-arrays, dispatches one invocation
//! per deployment, and unpacks dy and the evaluation info.
//!
//! Layout: slot s of deployment d at `[s * n_deployments + d]`, for y / dy (slots
//! `Y_HEAD + Y_PER_LINK * max_links`), the link data (length, mass, drag length: 3 per link)
//! and the kernel's scratch (`WS_PER_LINK` per link).

use super::codes::{
    SOLVER_AUTO, SOLVER_STABLE, SOLVER_THREE_PASS, STATUS_KINK, STATUS_NONFINITE, STATUS_OK,
    STATUS_PIVOT, STATUS_SLOPE, USED_STABLE, USED_THREE_PASS,
};
use super::device::{GpuContext, GpuError};
use super::layout::{
    reals_from_bytes, reals_to_bytes, DeploymentCoeffs, Dims, EvalInfo, TrajectoryPool, TIP_FIXED,
    TIP_FREE, TIP_PATH, TIP_TRACK,
};
use super::shader::{Precision, DYNAMICS_KERNEL};
use crate::dynamics::SolverUsed;
use crate::model::{Model, TipMode};
use crate::scenario::SolverChoice;
use crate::state::{State, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{PathCurve, Vec3};

/// Scratch reals per link (dynamics.wgsl `WS_PER_LINK`).
pub const WS_PER_LINK: usize = 8;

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

/// Why an evaluation failed (chain::Singular's reasons).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GpuStatus {
    Ok,
    RightAngleKink,
    ZeroSlope,
    NonFinite,
    ZeroPivot,
    Unknown(u32),
}

/// rhs::Evaluation as the kernel reports it, with the solve status.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpuEvaluation {
    pub status: GpuStatus,
    pub solver: Option<SolverUsed>,
    pub tension_c: f64,
    pub lddot: f64,
    pub turning: f64,
    pub residual: f64,
    pub release_speed: f64,
    pub tip_drift: f64,
    pub tip_param: f64,
    pub tip_force: Vec3,
}

impl From<EvalInfo<f64>> for GpuEvaluation {
    fn from(e: EvalInfo<f64>) -> Self {
        GpuEvaluation {
            status: match e.status {
                STATUS_OK => GpuStatus::Ok,
                STATUS_KINK => GpuStatus::RightAngleKink,
                STATUS_SLOPE => GpuStatus::ZeroSlope,
                STATUS_NONFINITE => GpuStatus::NonFinite,
                STATUS_PIVOT => GpuStatus::ZeroPivot,
                s => GpuStatus::Unknown(s),
            },
            solver: match e.solver {
                USED_THREE_PASS => Some(SolverUsed::ThreePass),
                USED_STABLE => Some(SolverUsed::Stable),
                _ => None,
            },
            tension_c: e.tension_c,
            lddot: e.lddot,
            turning: e.turning,
            residual: e.residual,
            release_speed: e.release_speed,
            tip_drift: e.tip_drift,
            tip_param: e.tip_param,
            tip_force: Vec3::from(e.tip_force),
        }
    }
}

/// dy per deployment (length `Y_HEAD + Y_PER_LINK * n_links`) and its evaluation.
#[derive(Debug, Clone, Default)]
pub struct RhsOutput {
    pub dy: Vec<Vec<f64>>,
    pub info: Vec<GpuEvaluation>,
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

fn cast_bytes<T: bytemuck::Pod>(v: &[T]) -> Vec<u8> {
    bytemuck::cast_slice(v).to_vec()
}

/// Evaluates dy/dt for every deployment of `batch` on the device.
pub fn eval_rhs(
    ctx: &GpuContext,
    precision: Precision,
    batch: &RhsBatch,
) -> Result<RhsOutput, GpuError> {
    let n = batch.n_deployments();
    if n == 0 {
        return Ok(RhsOutput::default());
    }
    let pipeline = ctx.compute_pipeline("dynamics", DYNAMICS_KERNEL, precision, "main")?;
    let pool_bytes = batch.pool.to_bytes(precision);
    let pool: Vec<wgpu::Buffer> = pool_bytes
        .iter()
        .zip(["profiles", "splines", "paths", "tracks"])
        .map(|(b, l)| ctx.storage_buffer(l, b, false))
        .collect();
    let dims = Dims {
        n_deployments: n as u32,
        max_links: batch.max_links as u32,
        pad: [0; 2],
    };
    let deployments = match precision {
        Precision::F64 => cast_bytes(&batch.deployments),
        Precision::F32 => cast_bytes(
            &batch
                .deployments
                .iter()
                .map(|c| c.cast::<f32>())
                .collect::<Vec<_>>(),
        ),
    };
    let real = precision.bytes() as u64;
    let ys = y_slots(batch.max_links) as u64;
    let dims_buf = ctx.uniform_buffer("dims", bytemuck::bytes_of(&dims));
    let dep_buf = ctx.storage_buffer("deployments", &deployments, false);
    let link_buf = ctx.storage_buffer(
        "link_data",
        &reals_to_bytes(precision, &batch.link_data),
        false,
    );
    let y_buf = ctx.storage_buffer("y", &reals_to_bytes(precision, &batch.y), false);
    let dy_buf = ctx.output_buffer("dy", ys * n as u64 * real);
    let ws_buf = ctx.output_buffer(
        "ws",
        (WS_PER_LINK * batch.max_links) as u64 * n as u64 * real,
    );
    let info_size = match precision {
        Precision::F64 => std::mem::size_of::<EvalInfo<f64>>(),
        Precision::F32 => std::mem::size_of::<EvalInfo<f32>>(),
    };
    let info_buf = ctx.output_buffer("info", (info_size * n) as u64);
    let winds_buf = ctx.storage_buffer("winds", &batch.winds.to_bytes(precision), false);
    let pool_refs: Vec<&wgpu::Buffer> = pool.iter().collect();
    let out = ctx.dispatch_and_read_many(
        &pipeline,
        &[
            &pool_refs,
            &[
                &dims_buf, &dep_buf, &link_buf, &y_buf, &dy_buf, &ws_buf, &info_buf, &winds_buf,
            ],
        ],
        (n as u32).div_ceil(64),
        &[&dy_buf, &info_buf],
    )?;
    let dy_soa = reals_from_bytes(precision, &out[0]);
    let info: Vec<GpuEvaluation> = match precision {
        Precision::F64 => {
            bytemuck::pod_collect_to_vec::<u8, EvalInfo<f64>>(&out[1][..info_size * n])
                .iter()
                .map(|e| GpuEvaluation::from(*e))
                .collect()
        }
        Precision::F32 => {
            bytemuck::pod_collect_to_vec::<u8, EvalInfo<f32>>(&out[1][..info_size * n])
                .iter()
                .map(|e| GpuEvaluation::from(e.to_f64()))
                .collect()
        }
    };
    let dy = (0..n)
        .map(|d| {
            let len = Y_HEAD + Y_PER_LINK * batch.deployments[d].n_links as usize;
            (0..len).map(|s| dy_soa[s * n + d]).collect()
        })
        .collect();
    Ok(RhsOutput { dy, info })
}
