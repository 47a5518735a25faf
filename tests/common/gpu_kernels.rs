//! Host-side drivers of the math, trajectory, wind and dynamics test kernels
//! (`shaders/kernel_math.wgsl`, `kernel_trajectory.wgsl`, `kernel_wind.wgsl`,
//! `kernel_dynamics.wgsl`): pack inputs, dispatch, unpack outputs (in f64 whatever the kernel
//! precision). Test fixtures (tests/gpu_math.rs, gpu_trajectory.rs, gpu_wind.rs,
//! gpu_dynamics.rs), not the engine's: they use only the backend's public API.

use cablesweep::backend::gpu::codes::{
    STATUS_KINK, STATUS_NONFINITE, STATUS_OK, STATUS_PIVOT, STATUS_SLOPE, USED_STABLE,
    USED_THREE_PASS, WS_PER_LINK,
};
use cablesweep::backend::gpu::dynamics::{y_slots, RhsBatch};
use cablesweep::backend::gpu::layout::{
    reals_from_bytes, reals_to_bytes, Dims, EvalInfo, TrajectoryPool,
};
use cablesweep::backend::gpu::shader::{
    DYNAMICS_KERNEL, MATH_KERNEL, TRAJECTORY_KERNEL, WIND_KERNEL,
};
use cablesweep::backend::gpu::wind::{WindCoeffs, WindPool};
use cablesweep::backend::gpu::{GpuContext, GpuError, Precision};
use cablesweep::dynamics::SolverUsed;
use cablesweep::state::{Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::Vec3;
use cablesweep::wind::WindField;

const WORKGROUP: u32 = 64;

fn groups_for(n: usize) -> u32 {
    (n as u32).div_ceil(WORKGROUP)
}

/// `kernel_math.wgsl` over `args` = (x, y): per argument [sin x, cos x, atan2(y, x), sqrt |x|].
/// In f32 the arguments are first rounded to f32.
pub fn eval_math(
    ctx: &GpuContext,
    precision: Precision,
    args: &[(f64, f64)],
) -> Result<Vec<[f64; 4]>, GpuError> {
    let pipeline = ctx.compute_pipeline("math", MATH_KERNEL, precision, "main")?;
    let flat: Vec<f64> = args.iter().flat_map(|&(x, y)| [x, y]).collect();
    let input = ctx.storage_buffer("math_input", &reals_to_bytes(precision, &flat), false);
    let output = ctx.output_buffer("math_output", (4 * args.len() * precision.bytes()) as u64);
    let bytes = ctx.dispatch_and_read(
        &pipeline,
        &[("math_input", &input), ("math_output", &output)],
        groups_for(args.len()),
        &output,
    )?;
    let out = reals_from_bytes(precision, &bytes);
    Ok((0..args.len())
        .map(|i| [out[4 * i], out[4 * i + 1], out[4 * i + 2], out[4 * i + 3]])
        .collect())
}

/// What a trajectory query asks (`kernel_trajectory.wgsl`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum TrajectoryQuery {
    /// `profile_rate` and `profile_integral` of profile `index` at t:
    /// out = [rate, d rate/dt, integral].
    Profile { index: u32, t: f64 },
    /// `path_eval` of path `index` at t: out = [pos, d1, d2].
    Path { index: u32, t: f64 },
    /// `track_eval` of track `index` at s: out = [pos, d1, d2].
    Track { index: u32, s: f64 },
    /// `track_frame(d1)`: out = [nt, np1, np2].
    Frame { d1: [f64; 3] },
    /// `track_project` of track `index`: out = [s, distance].
    Project {
        index: u32,
        point: [f64; 3],
        hint: f64,
    },
}

/// Reals per query in and out.
pub const QUERY_IN: usize = 8;
pub const QUERY_OUT: usize = 9;

impl TrajectoryQuery {
    fn pack(&self) -> ([u32; 2], [f64; QUERY_IN]) {
        let mut r = [0.0; QUERY_IN];
        let head = match *self {
            TrajectoryQuery::Profile { index, t } => {
                r[0] = t;
                [0, index]
            }
            TrajectoryQuery::Path { index, t } => {
                r[0] = t;
                [1, index]
            }
            TrajectoryQuery::Track { index, s } => {
                r[0] = s;
                [2, index]
            }
            TrajectoryQuery::Frame { d1 } => {
                r[1..4].copy_from_slice(&d1);
                [3, 0]
            }
            TrajectoryQuery::Project { index, point, hint } => {
                r[0] = hint;
                r[1..4].copy_from_slice(&point);
                [4, index]
            }
        };
        (head, r)
    }
}

/// Runs `queries` against the packed `pool` on the device; QUERY_OUT reals per query.
pub fn eval_trajectories(
    ctx: &GpuContext,
    precision: Precision,
    pool: &TrajectoryPool,
    queries: &[TrajectoryQuery],
) -> Result<Vec<[f64; QUERY_OUT]>, GpuError> {
    let pipeline = ctx.compute_pipeline("trajectory", TRAJECTORY_KERNEL, precision, "main")?;
    let pool_buffers = ctx.trajectory_buffers(pool, precision);
    let mut heads = Vec::with_capacity(2 * queries.len());
    let mut reals = Vec::with_capacity(QUERY_IN * queries.len());
    for q in queries {
        let (h, r) = q.pack();
        heads.extend_from_slice(&h);
        reals.extend_from_slice(&r);
    }
    let head_buf = ctx.storage_buffer("query_head", bytemuck::cast_slice(&heads), false);
    let arg_buf = ctx.storage_buffer("query_args", &reals_to_bytes(precision, &reals), false);
    let output = ctx.output_buffer(
        "query_out",
        (QUERY_OUT * queries.len() * precision.bytes()) as u64,
    );
    let mut buffers: Vec<(&str, &wgpu::Buffer)> =
        pool_buffers.iter().map(|(n, b)| (*n, b)).collect();
    buffers.extend([
        ("query_head", &head_buf),
        ("query_args", &arg_buf),
        ("query_out", &output),
    ]);
    let out = ctx.dispatch_and_read(&pipeline, &buffers, groups_for(queries.len()), &output)?;
    let out = reals_from_bytes(precision, &out);
    Ok((0..queries.len())
        .map(|i| {
            let mut o = [0.0; QUERY_OUT];
            o.copy_from_slice(&out[QUERY_OUT * i..QUERY_OUT * (i + 1)]);
            o
        })
        .collect())
}

/// The wind at `(field, t, x)` queries on the device (the test kernel `kernel_wind.wgsl`):
/// `fields` are the deployments' fields, a query names one by its index there.
pub fn eval_wind(
    ctx: &GpuContext,
    precision: Precision,
    fields: &[&WindField],
    queries: &[(usize, f64, [f64; 3])],
) -> Result<Vec<[f64; 3]>, GpuError> {
    let pipeline = ctx.compute_pipeline("wind", WIND_KERNEL, precision, "main")?;
    let mut pool = WindPool { fields: vec![] };
    for f in fields {
        pool.fields.push(WindCoeffs::pack(f)?);
    }
    if pool.fields.is_empty() || queries.is_empty() {
        return Ok(vec![]);
    }
    let index: Vec<u32> = queries.iter().map(|q| q.0 as u32).collect();
    let args: Vec<f64> = queries
        .iter()
        .flat_map(|q| [q.1, q.2[0], q.2[1], q.2[2]])
        .collect();
    let winds = ctx.storage_buffer("winds", &pool.to_bytes(precision), false);
    let index_buf = ctx.storage_buffer("wind_query_field", bytemuck::cast_slice(&index), false);
    let args_buf = ctx.storage_buffer("wind_query_args", &reals_to_bytes(precision, &args), false);
    let output = ctx.output_buffer(
        "wind_query_out",
        (3 * queries.len() * precision.bytes()) as u64,
    );
    let out = ctx.dispatch_and_read(
        &pipeline,
        &[
            ("winds", &winds),
            ("wind_query_field", &index_buf),
            ("wind_query_args", &args_buf),
            ("wind_query_out", &output),
        ],
        (queries.len() as u32).div_ceil(64),
        &output,
    )?;
    let out = reals_from_bytes(precision, &out);
    Ok((0..queries.len())
        .map(|i| [out[3 * i], out[3 * i + 1], out[3 * i + 2]])
        .collect())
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
    let pool = ctx.trajectory_buffers(&batch.pool, precision);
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
    let mut buffers: Vec<(&str, &wgpu::Buffer)> = pool.iter().map(|(n, b)| (*n, b)).collect();
    buffers.extend([
        ("dims", &dims_buf),
        ("deployments", &dep_buf),
        ("link_data", &link_buf),
        ("y_in", &y_buf),
        ("dy_out", &dy_buf),
        ("ws", &ws_buf),
        ("info_out", &info_buf),
        ("winds", &winds_buf),
    ]);
    let out = ctx.dispatch_and_read_many(
        &pipeline,
        &buffers,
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
