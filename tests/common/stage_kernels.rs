//! Host side of the stage test kernels (`shaders/kernel_integrate.wgsl`,
//! `kernel_events.wgsl`): each case is one deployment of the simulate kernel's buffers, set
//! from a CPU model and [`State`] exactly as `simulate::run_chunk` sets them (plus the
//! state's counters), with extra banks given by the case, one function called on it, and
//! every buffer read back. f64 only: the point is per-stage f64 parity with the Rust
//! functions (`tests/gpu_stages.rs`). A test fixture, not the engine's: it uses only the
//! backend's public API.
//!
//! Outputs are poisoned before the call: `stage_out` is NaN, and so is every bank of the y
//! and dy stores that the case does not fill.

use cablesweep::backend::gpu::codes::origin_code;
use cablesweep::backend::gpu::codes::*;
use cablesweep::backend::gpu::driver::driver_state_bytes;
use cablesweep::backend::gpu::dynamics::{DeploymentInput, RhsBatch};
use cablesweep::backend::gpu::layout::{
    reals_from_bytes, reals_to_bytes, DeploymentCoeffs, Dims, EvalInfo,
};
use cablesweep::backend::gpu::shader::{STAGE_EVENTS_KERNEL, STAGE_INTEGRATE_KERNEL};
use cablesweep::backend::gpu::simulate::{BatchSettings, GpuSimOptions};
use cablesweep::backend::gpu::{simulate_params, GpuContext, GpuError, Kernel, Precision};
use cablesweep::model::Model;
use cablesweep::state::State;

/// Which test kernel runs the cases.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageKernel {
    Integrate,
    Events,
}

impl StageKernel {
    fn kernel(self) -> &'static Kernel {
        match self {
            StageKernel::Integrate => STAGE_INTEGRATE_KERNEL,
            StageKernel::Events => STAGE_EVENTS_KERNEL,
        }
    }
}

/// One call: `op` (a `STAGE_OP_*` / `STAGE_EV_*` code) with its u32 arguments (a, b, c) and
/// real arguments on the deployment (model, state); `y_banks` / `f_banks` fill banks of the y
/// and dy stores (bank 0 of y is the state's y unless given).
#[derive(Debug, Clone)]
pub struct StageCase<'a> {
    pub model: &'a Model,
    pub state: &'a State,
    pub op: u32,
    pub ints: [u32; 3],
    pub args: [f64; STAGE_ARGS],
    pub y_banks: Vec<(usize, Vec<f64>)>,
    pub f_banks: Vec<(usize, Vec<f64>)>,
}

impl<'a> StageCase<'a> {
    pub fn new(model: &'a Model, state: &'a State, op: u32) -> Self {
        StageCase {
            model,
            state,
            op,
            ints: [0; 3],
            args: [0.0; STAGE_ARGS],
            y_banks: vec![],
            f_banks: vec![],
        }
    }
}

/// Everything the call left in the buffers, for one case.
#[derive(Debug, Clone)]
pub struct StageResult {
    pub out: [f64; STAGE_OUT],
    /// The deployment's coefficients (discrete state: n_links, c_mode, solver, …).
    pub deployment: DeploymentCoeffs<f64>,
    /// Banks of the y store and of the dy store, each `bank_slots` long.
    pub y_banks: Vec<Vec<f64>>,
    pub f_banks: Vec<Vec<f64>>,
    /// (length, mass, drag length) per link slot.
    pub links: Vec<[f64; 3]>,
    /// Per link slot, the `N_LR` record slots.
    pub records: Vec<[f64; N_LR]>,
    pub sreal: Vec<f64>,
    pub suint: Vec<u32>,
}

/// Runs every case once (one invocation each) on the device.
pub fn run_stage_cases(
    ctx: &GpuContext,
    kernel: StageKernel,
    cases: &[StageCase],
) -> Result<Vec<StageResult>, GpuError> {
    let precision = Precision::F64;
    let n = cases.len();
    if n == 0 {
        return Ok(vec![]);
    }
    let kernel = kernel.kernel();
    let pipeline = ctx.compute_pipeline(kernel.name, kernel, precision, kernel.entry)?;
    // room for one more link than the largest state (release_p, split_c)
    let capacity = cases
        .iter()
        .map(|c| {
            c.state
                .n_links()
                .max(c.model.sim.max_links.min(c.state.modes.n_links() + 1))
        })
        .max()
        .unwrap_or(1)
        .max(1);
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
    let ys = Y_HEAD + Y_PER_LINK * capacity;
    let soa = |slot: usize, d: usize| slot * n + d;

    let mut y_store = vec![f64::NAN; N_YBANKS * ys * n];
    // room for either integrator's banks (Tsitouras has the more)
    let mut f_store = vec![f64::NAN; N_FBANKS_TSIT5 * ys * n];
    for (d, c) in cases.iter().enumerate() {
        let fill = |store: &mut Vec<f64>, bank: usize, v: &[f64]| {
            for (s, &x) in v.iter().enumerate() {
                store[soa(bank * ys + s, d)] = x;
            }
        };
        fill(&mut y_store, 0, &c.state.y);
        for (b, v) in &c.y_banks {
            fill(&mut y_store, *b, v);
        }
        for (b, v) in &c.f_banks {
            fill(&mut f_store, *b, v);
        }
    }
    let BatchSettings {
        constants: consts,
        samples,
    } = BatchSettings::of(
        cases[0].model,
        &GpuSimOptions {
            precision,
            ..Default::default()
        },
    );
    let sim_params = cases
        .iter()
        .enumerate()
        .map(|(d, c)| simulate_params(c.model, d))
        .collect::<Result<Vec<_>, _>>()?;
    let mut sreal = vec![0.0; N_SREAL * n];
    let mut suint = vec![0u32; N_SUINT * n];
    let mut records = vec![0.0; N_LR * capacity * n];
    let mut ops = vec![0u32; 4 * n];
    let mut args = vec![0.0; STAGE_ARGS * n];
    for (d, c) in cases.iter().enumerate() {
        let s = c.state;
        sreal[soa(SR_T, d)] = s.t;
        sreal[soa(SR_PAYOUT_COMMITTED, d)] = s.modes.payout_committed;
        suint[soa(SU_STATUS, d)] = ST_RUNNING;
        suint[soa(SU_RELEASED_P, d)] = s.modes.released_p;
        suint[soa(SU_RELEASED_C, d)] = s.modes.released_c;
        suint[soa(SU_NEXT_ID, d)] = s.modes.next_id as u32;
        for (k, l) in s.modes.links.iter().enumerate() {
            let mut set = |slot: usize, v: f64| records[soa(N_LR * k + slot, d)] = v;
            // per-link peaks are the recorder's (not part of a State): none yet
            set(LR_PEAK, 0.0);
            set(LR_PEAK_S, 0.0);
            set(LR_RELEASED_S, l.released_s);
            set(LR_ID, l.id as f64);
            set(LR_ORIGIN, origin_code(l.origin) as f64);
        }
        ops[4 * d] = c.op;
        ops[4 * d + 1..4 * d + 4].copy_from_slice(&c.ints);
        args[STAGE_ARGS * d..STAGE_ARGS * (d + 1)].copy_from_slice(&c.args);
    }

    let pool = ctx.trajectory_buffers(&packed.pool, precision);
    let dims = Dims {
        n_deployments: n as u32,
        max_links: capacity as u32,
        pad: [0; 2],
    };
    let real = precision.bytes() as u64;
    let nn = n as u64;
    let bytes = |v: &[f64]| reals_to_bytes(precision, v);
    let dims_buf = ctx.uniform_buffer("dims", bytemuck::bytes_of(&dims));
    let dep_buf = ctx.storage_buffer(
        "deployments",
        bytemuck::cast_slice(&packed.deployments),
        true,
    );
    let link_buf = ctx.storage_buffer("link_data", &bytes(&packed.link_data), true);
    let y_buf = ctx.storage_buffer("y_store", &bytes(&y_store), true);
    let dy_buf = ctx.storage_buffer("dy_store", &bytes(&f_store), true);
    let ws_buf = ctx.output_buffer("ws", (WS_PER_LINK * capacity) as u64 * nn * real);
    let info_buf = ctx.output_buffer("info", std::mem::size_of::<EvalInfo<f64>>() as u64 * nn);
    let consts_buf = ctx.uniform_buffer("sim_constants", bytemuck::bytes_of(&consts));
    let params_buf = ctx.storage_buffer("sim_params", bytemuck::cast_slice(&sim_params), false);
    let samples_buf = ctx.storage_buffer("sample_times", &bytes(&samples), false);
    let sreal_buf = ctx.storage_buffer("sreal", &bytes(&sreal), true);
    let suint_buf = ctx.storage_buffer("suint", bytemuck::cast_slice(&suint), true);
    let events_buf = ctx.output_buffer("event_log", EVENT_FIELDS as u64 * nn * real);
    let records_buf = ctx.storage_buffer("link_records", &bytes(&records), true);
    let series_buf = ctx.output_buffer("series", real);
    // the simulate kernel's driver state, elastic-line nodes and phase trace (bound, unused)
    let driver_buf = ctx.output_buffer("driver", driver_state_bytes(precision) as u64 * nn);
    let line_nodes_buf = ctx.output_buffer("line_nodes", (3 * capacity) as u64 * nn * real);
    let trace_buf = ctx.output_buffer("phase_trace", real);
    let op_buf = ctx.storage_buffer("stage_op", bytemuck::cast_slice(&ops), false);
    let args_buf = ctx.storage_buffer("stage_args", &bytes(&args), false);
    let out_buf = ctx.storage_buffer("stage_out", &bytes(&vec![f64::NAN; STAGE_OUT * n]), true);
    let winds_buf = ctx.storage_buffer("winds", &packed.winds.to_bytes(precision), false);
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
        ("consts", &consts_buf),
        ("params", &params_buf),
        ("sample_times", &samples_buf),
        ("sreal", &sreal_buf),
        ("suint", &suint_buf),
        ("event_log", &events_buf),
        ("link_records", &records_buf),
        ("series", &series_buf),
        ("driver", &driver_buf),
        ("line_nodes", &line_nodes_buf),
        ("phase_trace", &trace_buf),
        ("stage_op", &op_buf),
        ("stage_args", &args_buf),
        ("stage_out", &out_buf),
    ]);
    let back = ctx.dispatch_and_read_many(
        &pipeline,
        &buffers,
        n as u32,
        &[
            &out_buf,
            &y_buf,
            &dy_buf,
            &link_buf,
            &records_buf,
            &sreal_buf,
            &suint_buf,
            &dep_buf,
        ],
    )?;
    let reals: Vec<Vec<f64>> = back[..6]
        .iter()
        .map(|b| reals_from_bytes(precision, b))
        .collect();
    let (out, y_back, f_back, link_back, rec_back, sreal_back) = (
        &reals[0], &reals[1], &reals[2], &reals[3], &reals[4], &reals[5],
    );
    let suint_back: Vec<u32> = bytemuck::pod_collect_to_vec(&back[6]);
    let deps: Vec<DeploymentCoeffs<f64>> =
        bytemuck::pod_collect_to_vec(&back[7][..n * std::mem::size_of::<DeploymentCoeffs<f64>>()]);
    Ok((0..n)
        .map(|d| {
            let banks = |store: &[f64], count: usize| -> Vec<Vec<f64>> {
                (0..count)
                    .map(|b| (0..ys).map(|s| store[soa(b * ys + s, d)]).collect())
                    .collect()
            };
            StageResult {
                out: std::array::from_fn(|i| out[STAGE_OUT * d + i]),
                deployment: deps[d],
                y_banks: banks(y_back, N_YBANKS),
                f_banks: banks(f_back, N_FBANKS_TSIT5),
                links: (0..capacity)
                    .map(|k| std::array::from_fn(|j| link_back[soa(3 * k + j, d)]))
                    .collect(),
                records: (0..capacity)
                    .map(|k| std::array::from_fn(|j| rec_back[soa(N_LR * k + j, d)]))
                    .collect(),
                sreal: (0..N_SREAL).map(|s| sreal_back[soa(s, d)]).collect(),
                suint: (0..N_SUINT).map(|s| suint_back[soa(s, d)]).collect(),
            }
        })
        .collect())
}
