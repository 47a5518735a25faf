//! Host side of the dynamics.wgsl test kernel (`shaders/kernel_dynamics_parts.wgsl`): each
//! case is one deployment of the dynamics kernel's buffers, packed from a CPU model and
//! [`State`] by the backend's own `RhsBatch::pack`, with one function of dynamics.wgsl called
//! on it (`tests/gpu_dynamics_parts.rs`). f64 only. A test fixture: it uses only the backend's
//! public API.
//!
//! The op codes, sizes and the host's codes for tips, bases and residuals are defined here
//! once and given to the kernel as its `override` constants ([`overrides`]); the scratch
//! buffer's layout stays the kernel's own: the kernel loads the given forces and rod terms
//! through dynamics.wgsl's accessors before the call and reads every per-link result back
//! through them after it.
//!
//! Every output is NaN before the call: `part_out`, dy, the scratch (where the case gives no
//! force or rod term, the kernel loads NaN), so an output a function fails to write fails
//! the comparison.

use cablesweep::backend::gpu::codes::WS_PER_LINK;
use cablesweep::backend::gpu::dynamics::{y_slots, DeploymentInput, RhsBatch};
use cablesweep::backend::gpu::layout::{reals_from_bytes, reals_to_bytes, Dims, EvalInfo};
use cablesweep::backend::gpu::shader::DYNAMICS_PARTS_KERNEL;
use cablesweep::backend::gpu::{GpuContext, GpuError, Precision};
use cablesweep::dynamics::pass::Residual;
use cablesweep::dynamics::{Base, Tip};
use cablesweep::model::Model;
use cablesweep::state::State;
use cablesweep::trajectory::Vec3;

/// Reals per case in and out, the first of an op's own arguments (after the tip, the base and
/// the base acceleration), reals per link in (force, rod term) and out.
pub const DP_ARGS: usize = 32;
pub const DP_OUT: usize = 128;
pub const DP_ARG: usize = 18;
pub const DP_LINK_IN: usize = 4;
pub const DP_LINK_OUT: usize = 10;

/// The function a case calls (the kernel's header lists each one's arguments and results).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Op {
    Drag = 1,
    DragIn,
    ElasticTension,
    LinkData,
    TipResolve,
    TipFreeProjection,
    ChooseResidual,
    TipStep,
    IsFinite,
    Conditioning,
    ThreePass,
    StableWith,
    Stable,
    Solve,
    Kinematics,
    AddBending,
    WriteLinkUdd,
    SampleTurbulence,
}

const OPS: [(Op, &str); 18] = [
    (Op::Drag, "DP_OP_DRAG"),
    (Op::DragIn, "DP_OP_DRAG_IN"),
    (Op::ElasticTension, "DP_OP_ELASTIC_TENSION"),
    (Op::LinkData, "DP_OP_LINK_DATA"),
    (Op::TipResolve, "DP_OP_TIP_RESOLVE"),
    (Op::TipFreeProjection, "DP_OP_TIP_FREE_PROJECTION"),
    (Op::ChooseResidual, "DP_OP_CHOOSE_RESIDUAL"),
    (Op::TipStep, "DP_OP_TIP_STEP"),
    (Op::IsFinite, "DP_OP_IS_FINITE"),
    (Op::Conditioning, "DP_OP_CONDITIONING"),
    (Op::ThreePass, "DP_OP_THREE_PASS"),
    (Op::StableWith, "DP_OP_STABLE_WITH"),
    (Op::Stable, "DP_OP_STABLE"),
    (Op::Solve, "DP_OP_SOLVE"),
    (Op::Kinematics, "DP_OP_KINEMATICS"),
    (Op::AddBending, "DP_OP_ADD_BENDING"),
    (Op::WriteLinkUdd, "DP_OP_WRITE_LINK_UDD"),
    (Op::SampleTurbulence, "DP_OP_SAMPLE_TURBULENCE"),
];

/// The host's codes for the tip kinds, the base kinds and the open residuals (mapped to
/// dynamics.wgsl's own by the kernel; apart from them, so a missing mapping matches nothing).
pub fn tip_code(tip: &Tip) -> u32 {
    match tip {
        Tip::Track { .. } => 10,
        Tip::Prescribed { .. } => 11,
        Tip::Free => 12,
    }
}

pub fn base_code(base: &Base) -> u32 {
    match base {
        Base::TensionUnknown => 20,
        Base::Growing { .. } => 21,
    }
}

pub fn residual_code(r: Residual) -> u32 {
    match r {
        Residual::TrackTangent => 30,
        Residual::TrackNormal1 => 31,
        Residual::TrackNormal2 => 32,
        Residual::Rod => 33,
    }
}

/// The kernel's `override` constants.
pub fn overrides() -> Vec<(&'static str, f64)> {
    let mut v: Vec<(&'static str, f64)> = vec![
        ("DP_ARGS", DP_ARGS as f64),
        ("DP_OUT", DP_OUT as f64),
        ("DP_ARG", DP_ARG as f64),
        ("DP_LINK_IN", DP_LINK_IN as f64),
        ("DP_LINK_OUT", DP_LINK_OUT as f64),
        (
            "DP_TIP_TRACK",
            tip_code(&Tip::Track {
                nt: Vec3::zeros(),
                np1: Vec3::zeros(),
                np2: Vec3::zeros(),
                b1: 0.0,
                b2: 0.0,
            }) as f64,
        ),
        (
            "DP_TIP_PRESCRIBED",
            tip_code(&Tip::Prescribed {
                accel: Vec3::zeros(),
            }) as f64,
        ),
        ("DP_TIP_FREE", tip_code(&Tip::Free) as f64),
        (
            "DP_BASE_TENSION_UNKNOWN",
            base_code(&Base::TensionUnknown) as f64,
        ),
        (
            "DP_BASE_GROWING",
            base_code(&Base::Growing { tension: 0.0 }) as f64,
        ),
        (
            "DP_RES_TRACK_TANGENT",
            residual_code(Residual::TrackTangent) as f64,
        ),
        (
            "DP_RES_TRACK_NORMAL1",
            residual_code(Residual::TrackNormal1) as f64,
        ),
        (
            "DP_RES_TRACK_NORMAL2",
            residual_code(Residual::TrackNormal2) as f64,
        ),
        ("DP_RES_ROD", residual_code(Residual::Rod) as f64),
    ];
    v.extend(OPS.iter().map(|&(op, name)| (name, op as u32 as f64)));
    v
}

/// One call of `op` on the deployment (model, state at state.t with state.y).
#[derive(Debug, Clone)]
pub struct PartCase<'a> {
    pub model: &'a Model,
    pub state: &'a State,
    pub op: Op,
    /// (a, b, c) of the kernel's header; `set_tip` / `set_base` fill a and b.
    pub ints: [u32; 3],
    pub args: [f64; DP_ARGS],
    /// Per link: the known force and the rod term the scratch holds before the call (none:
    /// NaN).
    pub force: Vec<Vec3>,
    pub rod: Vec<f64>,
}

impl<'a> PartCase<'a> {
    pub fn new(model: &'a Model, state: &'a State, op: Op) -> Self {
        PartCase {
            model,
            state,
            op,
            ints: [0; 3],
            args: [0.0; DP_ARGS],
            force: vec![],
            rod: vec![],
        }
    }

    pub fn set_tip(&mut self, tip: &Tip) {
        self.ints[0] = tip_code(tip);
        match *tip {
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            } => {
                self.set3(0, nt);
                self.set3(3, np1);
                self.set3(6, np2);
                self.args[9] = b1;
                self.args[10] = b2;
            }
            Tip::Prescribed { accel } => self.set3(11, accel),
            Tip::Free => {}
        }
    }

    pub fn set_base(&mut self, base: &Base, base_accel: Vec3) {
        self.ints[1] = base_code(base);
        if let Base::Growing { tension } = *base {
            self.args[14] = tension;
        }
        self.set3(15, base_accel);
    }

    /// args[DP_ARG + i..+3] = v
    pub fn arg3(&mut self, i: usize, v: Vec3) {
        self.set3(DP_ARG + i, v);
    }

    pub fn arg(&mut self, i: usize, v: f64) {
        self.args[DP_ARG + i] = v;
    }

    fn set3(&mut self, i: usize, v: Vec3) {
        self.args[i..i + 3].copy_from_slice(v.as_slice());
    }
}

/// One link's scratch after the call, read through dynamics.wgsl's accessors.
#[derive(Debug, Clone, Copy)]
pub struct LinkOut {
    pub force: Vec3,
    pub rod: f64,
    /// The three-pass's value and sensitivity of T_k (ws_t0, ws_ts).
    pub p: f64,
    pub q: f64,
    /// The stable path's solution in the tridiagonal row's rhs: T_k (row 0: L̈ when growing).
    pub tension: f64,
    /// The turbulence at the link's end (ws_wind).
    pub wind: Vec3,
}

/// Everything a case left behind.
#[derive(Debug, Clone)]
pub struct PartResult {
    pub out: [f64; DP_OUT],
    /// dy of the deployment, `Y_HEAD + Y_PER_LINK * n_links` slots.
    pub dy: Vec<f64>,
    pub links: Vec<LinkOut>,
}

/// Runs every case once (one invocation each) on the device.
pub fn run_parts(ctx: &GpuContext, cases: &[PartCase]) -> Result<Vec<PartResult>, GpuError> {
    let precision = Precision::F64;
    let n = cases.len();
    if n == 0 {
        return Ok(vec![]);
    }
    let pipeline = ctx.compute_pipeline_with(
        DYNAMICS_PARTS_KERNEL.name,
        DYNAMICS_PARTS_KERNEL,
        precision,
        DYNAMICS_PARTS_KERNEL.entry,
        &overrides(),
    )?;
    let capacity = cases.iter().map(|c| c.state.n_links()).max().unwrap_or(1);
    let inputs: Vec<DeploymentInput> = cases
        .iter()
        .map(|c| DeploymentInput {
            model: c.model,
            state: c.state,
            t: c.state.t,
            y: &c.state.y,
        })
        .collect();
    let packed = RhsBatch::pack(&inputs, capacity)?;
    let ys = y_slots(capacity);
    let mut ops = vec![0u32; 4 * n];
    let mut args = vec![0.0; DP_ARGS * n];
    let mut links_in = vec![f64::NAN; DP_LINK_IN * capacity * n];
    for (d, c) in cases.iter().enumerate() {
        ops[4 * d] = c.op as u32;
        ops[4 * d + 1..4 * d + 4].copy_from_slice(&c.ints);
        args[DP_ARGS * d..DP_ARGS * (d + 1)].copy_from_slice(&c.args);
        for (k, f) in c.force.iter().enumerate() {
            links_in[(d * capacity + k) * DP_LINK_IN..][..3].copy_from_slice(f.as_slice());
        }
        for (k, r) in c.rod.iter().enumerate() {
            links_in[(d * capacity + k) * DP_LINK_IN + 3] = *r;
        }
    }
    let pool = ctx.trajectory_buffers(&packed.pool, precision);
    let dims = Dims {
        n_deployments: n as u32,
        max_links: capacity as u32,
        pad: [0; 2],
    };
    let bytes = |v: &[f64]| reals_to_bytes(precision, v);
    let nan = |len: usize| bytes(&vec![f64::NAN; len]);
    let dims_buf = ctx.uniform_buffer("dims", bytemuck::bytes_of(&dims));
    let dep_buf = ctx.storage_buffer(
        "deployments",
        bytemuck::cast_slice(&packed.deployments),
        false,
    );
    let link_buf = ctx.storage_buffer("link_data", &bytes(&packed.link_data), false);
    let y_buf = ctx.storage_buffer("y", &bytes(&packed.y), false);
    let dy_buf = ctx.storage_buffer("dy", &nan(ys * n), true);
    let ws_buf = ctx.storage_buffer("ws", &nan(WS_PER_LINK * capacity * n), true);
    let info_buf = ctx.output_buffer("info", (std::mem::size_of::<EvalInfo<f64>>() * n) as u64);
    let winds_buf = ctx.storage_buffer("winds", &packed.winds.to_bytes(precision), false);
    let op_buf = ctx.storage_buffer("part_op", bytemuck::cast_slice(&ops), false);
    let args_buf = ctx.storage_buffer("part_args", &bytes(&args), false);
    let out_buf = ctx.storage_buffer("part_out", &nan(DP_OUT * n), true);
    let links_in_buf = ctx.storage_buffer("part_links_in", &bytes(&links_in), false);
    let links_out_buf =
        ctx.storage_buffer("part_links_out", &nan(DP_LINK_OUT * capacity * n), true);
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
        ("part_op", &op_buf),
        ("part_args", &args_buf),
        ("part_out", &out_buf),
        ("part_links_in", &links_in_buf),
        ("part_links_out", &links_out_buf),
    ]);
    let back = ctx.dispatch_and_read_many(
        &pipeline,
        &buffers,
        n as u32,
        &[&out_buf, &dy_buf, &links_out_buf],
    )?;
    let reals: Vec<Vec<f64>> = back
        .iter()
        .map(|b| reals_from_bytes(precision, b))
        .collect();
    let (out, dy, lo) = (&reals[0], &reals[1], &reals[2]);
    Ok(cases
        .iter()
        .enumerate()
        .map(|(d, c)| {
            let links = c.state.n_links();
            let len = y_slots(links);
            PartResult {
                out: std::array::from_fn(|i| out[DP_OUT * d + i]),
                dy: (0..len).map(|s| dy[s * n + d]).collect(),
                links: (0..links)
                    .map(|k| {
                        let r = &lo[(d * capacity + k) * DP_LINK_OUT..][..DP_LINK_OUT];
                        LinkOut {
                            force: Vec3::new(r[0], r[1], r[2]),
                            rod: r[3],
                            p: r[4],
                            q: r[5],
                            tension: r[6],
                            wind: Vec3::new(r[7], r[8], r[9]),
                        }
                    })
                    .collect(),
            }
        })
        .collect())
}
