//! Host-side drivers of the math and trajectory test kernels (`shaders/kernel_math.wgsl`,
//! `kernel_trajectory.wgsl`): pack inputs, dispatch, unpack outputs (in f64 whatever the
//! kernel precision). Test fixtures (tests/gpu_math.rs, gpu_trajectory.rs), not the engine's:
//! they use only the backend's public device and layout API.

use cablesweep::backend::gpu::layout::{reals_from_bytes, reals_to_bytes, TrajectoryPool};
use cablesweep::backend::gpu::shader::{MATH_KERNEL, TRAJECTORY_KERNEL};
use cablesweep::backend::gpu::{GpuContext, GpuError, Precision};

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
        &[&[&input, &output]],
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
    let bytes = pool.to_bytes(precision);
    let pool_buffers: Vec<wgpu::Buffer> = bytes
        .iter()
        .zip(["profiles", "splines", "paths", "tracks"])
        .map(|(b, label)| ctx.storage_buffer(label, b, false))
        .collect();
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
    let pool_refs: Vec<&wgpu::Buffer> = pool_buffers.iter().collect();
    let out = ctx.dispatch_and_read(
        &pipeline,
        &[&pool_refs, &[&head_buf, &arg_buf, &output]],
        groups_for(queries.len()),
        &output,
    )?;
    let out = reals_from_bytes(precision, &out);
    Ok((0..queries.len())
        .map(|i| {
            let mut o = [0.0; QUERY_OUT];
            o.copy_from_slice(&out[QUERY_OUT * i..QUERY_OUT * (i + 1)]);
            o
        })
        .collect())
}
