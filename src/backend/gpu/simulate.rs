//! Host side of the simulate kernel (`shaders/{integrate,events,simulate}.wgsl`): whole
//! deployments, one GPU invocation each, mirroring [`crate::simulate::simulate`].
//!
//! Buffers (every per-deployment array structure-of-arrays, slot s of deployment d at
//! `[s * n + d]`):
//! - group 0: the trajectory pools (`layout::TrajectoryPool`);
//! - group 1 (dynamics.wgsl): `Dims`, the `DeploymentCoeffs` (model parameters and the discrete
//!   state: n_links, c_mode, p_connected, tip_hint, t), the link data (length, mass, drag length
//!   per link), the y store (4 banks: y, stage argument, y1, located trial), the dy store
//!   (Kutta–Merson 5 banks: k1 = f0, k2/k5, k3, k4, f1; Tsitouras 15: f0, the scratch
//!   derivative, f1 and two sets of k2…k7, see integrate.wgsl `ts5_bank`), the solver scratch
//!   and the evaluation info;
//! - group 2 (simulate.wgsl): `SimConstants` (uniform, shared), `SimParams` (per deployment:
//!   container, split length, disconnections, link schedule, breakpoints, link capacity), the
//!   output grid, the real and u32 driver state (time, step, counters, summary maxima, status
//!   and failure reason), the event log, the per-link records, the series, the saved
//!   `DriverState`, the elastic line's nodes and the phase trace.
//!
//! Each buffer is bound by its name (`bindings.rs` `TRAJECTORY`, `DYNAMICS`, `SIMULATE`).
//!
//! The host loops: each dispatch advances every unfinished deployment by at most
//! `steps_per_dispatch` step attempts; the driver's whole state stays in the buffers, so the
//! result does not depend on the chunking. Batches are sized to the adapter's binding limits.
//!
//! Links are stored in order from Ĉ; a split at C shifts the links by one slot (O(n), like one
//! evaluation, once per split) instead of a ring buffer, because dynamics.wgsl indexes links
//! directly.

use crate::failure::{FailCause, FailKind, FailLimits, FailReason, UnknownFailCode};
use std::time::Instant;

use bytemuck::{Pod, Zeroable};

use super::device::{GpuContext, Pipeline};
use super::driver::driver_state_bytes;
use super::dynamics::{DeploymentInput, RhsBatch};
use super::error::GpuError;
use super::kernel_params::{cast_constants, cast_params, SimConstants, SimParams};
use super::layout::Precision;
use super::layout::{reals_from_bytes, reals_to_bytes, DeploymentCoeffs, Dims, EvalInfo};
use super::shader::SIMULATE_KERNEL;
use crate::events::EventKind;
use crate::model::Model;
use crate::output::summary::{Outcome, RunEnd, SampledMetrics, SummaryBuilder};
use crate::output::{EnvelopeRow, EventRecord, LinkRecord, Run, Summary, TimeseriesRow};
use crate::scenario::IntegratorChoice;
use crate::simulate::phase::Phase;
use crate::simulate::trace::PhaseRecord;
use crate::state::{State, Y_HEAD, Y_PER_LINK};

// the slots and codes shared with the WGSL (one definition, checked by tests/gpu_layout.rs)
use super::codes::*;
pub use super::codes::{
    EVENT_FIELDS, MAX_BREAKPOINTS, MAX_SCHEDULE, N_FBANKS, N_LR, N_SREAL, N_SUINT, N_YBANKS,
    SERIES_FIELDS,
};

/// Invocations per workgroup (simulate.wgsl `WORKGROUP_SIZE`) on a GPU. On a CPU adapter
/// (lavapipe) it is 1: llvmpipe runs a workgroup's invocations as the lanes of SIMD loops
/// whose 65 535-iteration guard (see [`LLVMPIPE_LOOP_BUDGET`]) counts the whole group, so
/// deployments out of phase side by side would exhaust it unpredictably — which is what made
/// results depend on the neighbours before the budget was understood.
/// tests/gpu_simulate.rs `results_do_not_depend_on_the_neighbours` guards it.
const GPU_WORKGROUP: usize = 64;

/// llvmpipe (lavapipe) ends every loop of a shader invocation once 65 535 loop iterations
/// have run in all (gallivm's LP_MAX_TGSI_LOOP_ITERATIONS, a hang guard shared by every loop),
/// silently: the driver's loop would stop mid-step with garbage in the step being taken. On a
/// CPU adapter a dispatch therefore stops at an evaluation boundary well before that (the
/// kernel estimates an evaluation with its driver work at `LOOP_COST_FIXED` +
/// `LOOP_COST_PER_LINK` · links + `LOOP_COST_PER_NODE` · the elastic line's nodes, each link
/// and node with the wind's own loops on top) and the next one resumes there; should the
/// estimate fall short, the guard probe fails the deployment with a reason rather than letting
/// it go on with garbage.
pub const LLVMPIPE_LOOP_BUDGET: u32 = 50_000;
/// Measured on lavapipe: a one-link deployment was cut after ≈ 140 evaluations (≈ 470
/// iterations each: trajectories, projections, the fifth root); per link a few tens.
pub const LOOP_COST_FIXED: u32 = 1_000;
/// Measured with the guard probe below on the paper example in f32 (Tsitouras, ≈ 130–193
/// links late in the run): cut at 64, whole at 96 and 128 (3 119 and 4 269 dispatches, 82
/// and 98 s on lavapipe).
pub const LOOP_COST_PER_LINK: u32 = 128;
/// Per node of the elastic line (the kernel's evaluation of a line costs fixed + per link ·
/// links + per node · nodes). Measured with the guard probe below on the vertical drop of
/// `a_cut_by_the_llvmpipe_loop_guard_is_never_silent` (10 links, ≈ 30 nodes): cut at 128,
/// whole at 160 (with 64 per link); 256 leaves 60 % above that. On a GPU the budget is unbounded and
/// neither estimate is used.
pub const LOOP_COST_PER_NODE: u32 = 256;
/// A dispatch ends with a loop of this many iterations: llvmpipe's guard, once tripped, ends
/// every later loop at its first back-edge, so a count below this after it means some loop
/// of the dispatch was cut (also an evaluation's inner one, which the driver loop's own
/// budget break would hide: at 80 per node, before the probe, the drop's tension at Ĉ came
/// out 0.3 % off with status ok) and the deployment fails with `FAIL_LOOP_LIMIT`.
pub const GUARD_PROBE_ITERATIONS: u32 = 2;

/// The workgroup size used on this adapter.
pub fn workgroup_size(ctx: &GpuContext) -> usize {
    if ctx.report.is_cpu {
        1
    } else {
        GPU_WORKGROUP
    }
}

/// Options of a GPU batch.
#[derive(Debug, Clone)]
pub struct GpuSimOptions {
    pub precision: Precision,
    /// Step attempts per deployment per dispatch (bounds a dispatch's duration).
    pub steps_per_dispatch: u32,
    /// Link capacity of the buffers; `None`: the largest `simulation.max_links` of the batch.
    /// A deployment needing more fails with "link capacity exceeded".
    pub link_capacity: Option<usize>,
    /// Events kept per deployment (all are counted).
    pub max_events: usize,
    /// Deployments per batch at most (`None`: as many as the binding limits allow).
    pub max_batch: Option<usize>,
    /// Loop iterations one dispatch may spend at most (simulate.wgsl `loop_budget`; `None`:
    /// unbounded on a GPU, [`LLVMPIPE_LOOP_BUDGET`] on a CPU adapter). A small one ends a
    /// dispatch after every evaluation (tests: the driver's state across dispatches).
    pub loop_budget: Option<u32>,
    /// The estimated loop iterations of an evaluation per node of the elastic line (`None`:
    /// [`LOOP_COST_PER_NODE`]). Tests: an estimate too low makes llvmpipe's guard cut a
    /// dispatch, which must fail the deployment, never pass unseen.
    pub loop_cost_per_node: Option<u32>,
    pub progress: bool,
    /// Record, for every deployment of the batch, the output-grid time series
    /// (`timeseries.csv` rows without the event rows) and the per-link records (`links.csv`).
    /// Sweeps keep the per-link records (Weibull strength model); the series are for `run`.
    pub record_series: bool,
    /// Take the extremes on the output grid and at the events alone, as the CPU's
    /// `RunOptions::sampled_extremes` (tests: the kernel's driver without the probes); by
    /// default they are located on every step's interpolant, as the CPU locates them.
    pub sampled_extremes: bool,
    /// Phase records kept per deployment (0: none): the driver's record at the entry of each
    /// phase, as the CPU's `simulate_traced` gives it ([`GpuRun::phase_trace`]; tests: the
    /// two drivers compared phase by phase).
    pub trace_capacity: usize,
}

impl Default for GpuSimOptions {
    fn default() -> Self {
        GpuSimOptions {
            precision: Precision::F64,
            steps_per_dispatch: 64,
            link_capacity: None,
            max_events: 512,
            max_batch: None,
            loop_budget: None,
            loop_cost_per_node: None,
            progress: false,
            record_series: false,
            sampled_extremes: false,
            trace_capacity: 0,
        }
    }
}

/// One recorded event.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuEvent {
    pub t_s: f64,
    pub kind: EventKind,
    /// Links after the event.
    pub n_links: u32,
    /// The tension at Ĉ recorded with the event (as the CPU's `EventRecord`).
    pub tension_c_n: f64,
}

/// What the kernel produced for one deployment.
#[derive(Debug, Clone, Default)]
pub struct GpuRun {
    /// The CPU's `Summary` fields; `wall_s` is the batch's wall time shared equally.
    pub summary: Summary,
    /// The first `max_events` events (`summary.events` counts all of them).
    pub events: Vec<GpuEvent>,
    /// Dispatches of the batch this deployment ran in.
    pub dispatches: u32,
    /// With `record_series`: the output-grid samples (no event rows; fields the kernel does
    /// not track are NaN), else empty.
    pub timeseries: Vec<TimeseriesRow>,
    /// Per-link records (peak tension and its time) as in `links.csv`.
    pub links: Vec<LinkRecord>,
    /// Per link in chain order, its tension's range over the run and from the emptying on,
    /// as in `envelope.csv`.
    pub envelope: Vec<EnvelopeRow>,
    /// With [`GpuSimOptions::trace_capacity`]: the first records of the phases entered, and
    /// how many were entered (more than the records: the capacity was too small).
    pub phase_trace: Vec<PhaseRecord>,
    pub phases_entered: usize,
}

impl GpuRun {
    /// As the CPU's [`Run`] (no snapshots: the kernel keeps no positions).
    pub fn into_run(self) -> Run {
        Run {
            summary: self.summary,
            timeseries: self.timeseries,
            snapshots: Vec::new(),
            links: self.links,
            envelope: self.envelope,
            events: self
                .events
                .into_iter()
                .map(|e| EventRecord {
                    t_s: e.t_s,
                    kind: e.kind.name().to_string(),
                    n_links: e.n_links,
                    tension_c_n: e.tension_c_n,
                })
                .collect(),
            // the kernel keeps no positions: the replay shows the tracks and series alone
            replay: Default::default(),
        }
    }
}

/// Bytes of device memory per deployment for a link capacity (all buffers of a batch but the
/// shared trajectory pools and output grid, and the optional series: `SERIES_FIELDS` reals
/// per output sample), for a Kutta–Merson batch.
pub fn memory_per_deployment(
    precision: Precision,
    link_capacity: usize,
    max_events: usize,
) -> usize {
    memory_per_deployment_of(
        precision,
        IntegratorChoice::Merson,
        link_capacity,
        max_events,
    )
}

/// [`memory_per_deployment`] for an integrator (Tsitouras keeps 15 dy banks, Merson 5).
pub fn memory_per_deployment_of(
    precision: Precision,
    integrator: IntegratorChoice,
    link_capacity: usize,
    max_events: usize,
) -> usize {
    let r = precision.bytes();
    let ys = Y_HEAD + Y_PER_LINK * link_capacity;
    let reals = (N_YBANKS + n_fbanks(integrator_code(integrator))) * ys
        + (3 + WS_PER_LINK + N_LR) * link_capacity
        + N_SREAL
        + EVENT_FIELDS * max_events;
    let fixed = match precision {
        Precision::F64 => {
            std::mem::size_of::<DeploymentCoeffs<f64>>()
                + std::mem::size_of::<EvalInfo<f64>>()
                + std::mem::size_of::<SimParams<f64>>()
        }
        Precision::F32 => {
            std::mem::size_of::<DeploymentCoeffs<f32>>()
                + std::mem::size_of::<EvalInfo<f32>>()
                + std::mem::size_of::<SimParams<f32>>()
        }
    };
    reals * r + 4 * N_SUINT + driver_state_bytes(precision) + fixed
}

fn layout_err(msg: String) -> GpuError {
    GpuError::Layout(msg)
}

/// The sample times of the run (the one grid of both backends, `output::records::sample_grid`).
pub fn sample_times(model: &Model) -> Vec<f64> {
    crate::output::records::sample_grid(model)
        .into_iter()
        .map(|s| s.0)
        .collect()
}

/// The integration tolerances a precision can honour: (rtol, atol, event time tolerance,
/// minimum step). f64 takes the scenario's. f32 rounds at ε = 1.2e−7, so its error estimates
/// are noise below rtol ≈ 1e−4 (the f64 default 1e−6 would shrink the steps without end),
/// components near zero round at ~1e−7 of the O(1) terms (atol ≥ 1e−5), and t itself is
/// resolved only to ε·t_end (event tolerance ≥ 16 ε t_end, minimum step ≥ 2 ε t_end).
pub fn effective_tolerances(model: &Model, precision: Precision) -> (f64, f64, f64, f64) {
    let s = &model.sim;
    match precision {
        Precision::F64 => (s.rtol, s.atol, s.event_time_tol_s, s.min_step_s),
        Precision::F32 => {
            let eps = f32::EPSILON as f64;
            let t_scale = s.t_end_s.max(1.0);
            (
                s.rtol.max(F32_RTOL_FLOOR),
                s.atol.max(F32_ATOL_FLOOR),
                s.event_time_tol_s.max(16.0 * eps * t_scale),
                s.min_step_s.max(2.0 * eps * t_scale),
            )
        }
    }
}

/// f32 tolerance floors (see [`effective_tolerances`]).
pub const F32_RTOL_FLOOR: f64 = 1e-4;
pub const F32_ATOL_FLOOR: f64 = 1e-5;

/// The kernel's code of an integrator (`SimConstants::integrator`).
pub fn integrator_code(i: IntegratorChoice) -> u32 {
    match i {
        IntegratorChoice::Merson => INTEGRATOR_MERSON,
        IntegratorChoice::Tsit5 => INTEGRATOR_TSIT5,
    }
}

pub(super) fn constants(
    model: &Model,
    n_samples: usize,
    opts: &GpuSimOptions,
) -> SimConstants<f64> {
    let s = &model.sim;
    let (rtol, atol, event_tol, min_step) = effective_tolerances(model, opts.precision);
    SimConstants {
        n_samples: n_samples as u32,
        max_events: opts.max_events as u32,
        steps_per_dispatch: opts.steps_per_dispatch.max(1),
        max_steps: s.max_steps.min(u32::MAX as u64) as u32,
        record_series: u32::from(opts.record_series),
        loop_budget: u32::MAX,
        loop_cost_fixed: LOOP_COST_FIXED,
        loop_cost_per_link: LOOP_COST_PER_LINK,
        loop_cost_per_node: LOOP_COST_PER_NODE,
        integrator: integrator_code(s.integrator),
        guard_probe: GUARD_PROBE_ITERATIONS,
        locate_extremes: u32::from(!opts.sampled_extremes),
        trace_capacity: opts.trace_capacity as u32,
        pad: 0,
        rtol,
        atol,
        event_tol,
        initial_step: s.initial_step_s,
        min_step,
        max_step: s.max_step_s,
        t_end: s.t_end_s,
        max_tip_drift: s.max_tip_drift_m,
        clearance_near_field: s.clearance_near_field_m,
        rod_drift_limit: crate::simulate::ROD_DRIFT_LIMIT.max(rtol),
    }
}

pub(super) fn params(model: &Model, d: usize) -> Result<SimParams<f64>, GpuError> {
    if model.schedule.is_empty() || model.schedule.len() > MAX_SCHEDULE {
        return Err(layout_err(format!(
            "deployment {d}: a link schedule of {} entries; the kernel takes 1 to {MAX_SCHEDULE}",
            model.schedule.len()
        )));
    }
    if model.breakpoints.len() > MAX_BREAKPOINTS {
        return Err(layout_err(format!(
            "deployment {d}: {} breakpoints; the kernel takes at most {MAX_BREAKPOINTS}",
            model.breakpoints.len()
        )));
    }
    let mut p = SimParams::<f64>::zeroed();
    p.max_links = model.sim.max_links.min(u32::MAX as usize) as u32;
    p.n_schedule = model.schedule.len() as u32;
    p.n_breakpoints = model.breakpoints.len() as u32;
    p.container = model.container;
    p.split_length = model.split_length;
    p.axial_damping_ns = model.axial_damping_ns;
    p.elastic_segment_m = model.elastic_segment_m;
    p.elastic_segment_damping = model.elastic_segment_damping;
    if let Some(t) = model.disconnect_c {
        p.flags |= 1;
        p.disconnect_c = t;
    }
    if let Some(t) = model.disconnect_p {
        p.flags |= 2;
        p.disconnect_p = t;
    }
    for (i, &(count, len)) in model.schedule.iter().enumerate() {
        p.schedule[2 * i] = count as f64;
        p.schedule[2 * i + 1] = len;
    }
    p.breakpoints[..model.breakpoints.len()].copy_from_slice(&model.breakpoints);
    Ok(p)
}

/// What every deployment of one kernel batch shares: the uniform `SimConstants` and the
/// sample grid, both built from the model's `[simulation]` settings. Equality is derived, so
/// a setting the uniform gains is compared without a list to update.
#[derive(Debug, Clone, PartialEq)]
pub struct BatchSettings {
    pub constants: SimConstants<f64>,
    pub samples: Vec<f64>,
}

impl BatchSettings {
    pub fn of(model: &Model, opts: &GpuSimOptions) -> BatchSettings {
        let samples = sample_times(model);
        BatchSettings {
            constants: constants(model, samples.len(), opts),
            samples,
        }
    }
}

/// Whether two models may share one kernel batch (sweeps group their batches by it).
pub fn same_settings(a: &Model, b: &Model) -> bool {
    let opts = GpuSimOptions::default();
    BatchSettings::of(a, &opts) == BatchSettings::of(b, &opts)
}

fn bytes_of_pods<T: Pod>(v: &[T]) -> Vec<u8> {
    bytemuck::cast_slice(v).to_vec()
}

/// Simulates every model on the device; the runs come back in order. Deployments that fail
/// in the kernel have status "failed" and a reason, as on the CPU; a packing or device error
/// fails the whole call.
pub fn simulate_batch(
    ctx: &GpuContext,
    models: &[&Model],
    opts: &GpuSimOptions,
) -> Result<Vec<GpuRun>, GpuError> {
    if models.is_empty() {
        return Ok(vec![]);
    }
    if let Some(m) = models.iter().find(|m| !same_settings(models[0], m)) {
        return Err(layout_err(format!(
            "the deployments of one GPU batch must share the [simulation] settings but max_links and solver (integrator, tolerances, grid; {} differs)",
            m.scenario.name
        )));
    }
    let capacity = opts
        .link_capacity
        .unwrap_or_else(|| models.iter().map(|m| m.sim.max_links).max().unwrap_or(1))
        .max(1);
    let limits = ctx.device.limits();
    let real = opts.precision.bytes() as u64;
    let ys = (Y_HEAD + Y_PER_LINK * capacity) as u64;
    // the largest per-deployment buffer is the dy store
    let fbanks = n_fbanks(integrator_code(models[0].sim.integrator)) as u64;
    let largest = fbanks * ys * real;
    let binding = limits
        .max_storage_buffer_binding_size
        .min(limits.max_buffer_size);
    let by_limits = (binding / largest).max(1) as usize;
    let workgroup = workgroup_size(ctx);
    let by_dispatch = limits.max_compute_workgroups_per_dimension as usize * workgroup;
    let batch = by_limits
        .min(by_dispatch)
        .min(opts.max_batch.unwrap_or(usize::MAX))
        .max(1);
    if largest > binding {
        return Err(layout_err(format!(
            "one deployment at link capacity {capacity} needs {largest} bytes in one binding; the adapter allows {binding}"
        )));
    }
    let pipeline = ctx.compute_pipeline_with(
        "simulate",
        SIMULATE_KERNEL,
        opts.precision,
        "main",
        &[("WORKGROUP_SIZE", workgroup as f64)],
    )?;
    let mut out = Vec::with_capacity(models.len());
    for chunk in models.chunks(batch) {
        out.extend(run_chunk(ctx, &pipeline, chunk, capacity, opts)?);
    }
    Ok(out)
}

fn run_chunk(
    ctx: &GpuContext,
    pipeline: &Pipeline,
    models: &[&Model],
    capacity: usize,
    opts: &GpuSimOptions,
) -> Result<Vec<GpuRun>, GpuError> {
    let started = Instant::now();
    let precision = opts.precision;
    let n = models.len();
    let states: Vec<State> = models.iter().map(|m| State::initial(m)).collect();
    for (d, s) in states.iter().enumerate() {
        if s.n_links() > capacity {
            return Err(layout_err(format!(
                "deployment {d} starts with {} links, above the link capacity {capacity}",
                s.n_links()
            )));
        }
    }
    let inputs: Vec<DeploymentInput> = models
        .iter()
        .zip(&states)
        .map(|(m, s)| DeploymentInput {
            model: m,
            state: s,
            t: 0.0,
            y: &s.y,
        })
        .collect();
    let packed = RhsBatch::pack(&inputs, capacity)?;
    let samples = sample_times(models[0]);
    let mut consts = constants(models[0], samples.len(), opts);
    if ctx.report.is_cpu {
        consts.loop_budget = LLVMPIPE_LOOP_BUDGET;
    }
    if let Some(budget) = opts.loop_budget {
        consts.loop_budget = consts.loop_budget.min(budget);
    }
    // each link and node evaluates the wind: the batch's costliest field on top of each
    // (tests/gpu_wind.rs' turbulent deployment, 64 modes: cut by the guard without this term,
    // whole with a quarter of it)
    let wind_cost = packed
        .winds
        .fields
        .iter()
        .map(|w| w.loop_cost())
        .max()
        .unwrap_or(0);
    consts.loop_cost_per_link += wind_cost;
    consts.loop_cost_per_node += wind_cost;
    if let Some(cost) = opts.loop_cost_per_node {
        consts.loop_cost_per_node = cost;
    }
    let params: Vec<SimParams<f64>> = models
        .iter()
        .enumerate()
        .map(|(d, m)| params(m, d))
        .collect::<Result<_, _>>()?;
    let (dep_bytes, consts_bytes, params_bytes) = match precision {
        Precision::F64 => (
            bytes_of_pods(&packed.deployments),
            bytemuck::bytes_of(&consts).to_vec(),
            bytes_of_pods(&params),
        ),
        Precision::F32 => (
            bytes_of_pods(
                &packed
                    .deployments
                    .iter()
                    .map(|c| c.cast::<f32>())
                    .collect::<Vec<_>>(),
            ),
            bytemuck::bytes_of(&cast_constants::<f32>(&consts)).to_vec(),
            bytes_of_pods(&params.iter().map(cast_params::<f32>).collect::<Vec<_>>()),
        ),
    };
    let real = precision.bytes() as u64;
    let ys = Y_HEAD + Y_PER_LINK * capacity;
    let nn = n as u64;
    // the y store: bank 0 is the packed initial y (same SoA layout), the others zero
    let mut y_store = packed.y.clone();
    y_store.resize(N_YBANKS * ys * n, 0.0);
    let pool = ctx.trajectory_buffers(&packed.pool, precision);
    let dims = Dims {
        n_deployments: n as u32,
        max_links: capacity as u32,
        pad: [0; 2],
    };
    let info_size = match precision {
        Precision::F64 => std::mem::size_of::<EvalInfo<f64>>(),
        Precision::F32 => std::mem::size_of::<EvalInfo<f32>>(),
    } as u64;
    let dims_buf = ctx.uniform_buffer("dims", bytemuck::bytes_of(&dims));
    let dep_buf = ctx.storage_buffer("deployments", &dep_bytes, true);
    let link_buf = ctx.storage_buffer(
        "link_data",
        &reals_to_bytes(precision, &packed.link_data),
        true,
    );
    let y_buf = ctx.storage_buffer("y_store", &reals_to_bytes(precision, &y_store), true);
    drop(y_store);
    let dy_buf = ctx.output_buffer(
        "dy_store",
        (n_fbanks(consts.integrator) * ys) as u64 * nn * real,
    );
    let ws_buf = ctx.output_buffer("ws", (WS_PER_LINK * capacity) as u64 * nn * real);
    // the elastic line's per-node data (rest length, mass, drag length), as link_data per link
    let line_nodes_buf = ctx.output_buffer("line_nodes", (3 * capacity) as u64 * nn * real);
    let info_buf = ctx.output_buffer("info", info_size * nn);
    let consts_buf = ctx.uniform_buffer("sim_constants", &consts_bytes);
    let params_buf = ctx.storage_buffer("sim_params", &params_bytes, false);
    let samples_buf =
        ctx.storage_buffer("sample_times", &reals_to_bytes(precision, &samples), false);
    let sreal_buf = ctx.output_buffer("sreal", N_SREAL as u64 * nn * real);
    let mut suint = vec![0u32; N_SUINT * n];
    for (d, s) in states.iter().enumerate() {
        suint[SU_NEXT_ID * n + d] = s.modes.next_id as u32;
    }
    let suint_buf = ctx.storage_buffer("suint", bytemuck::cast_slice(&suint), true);
    let events_buf = ctx.output_buffer(
        "event_log",
        (EVENT_FIELDS * opts.max_events.max(1)) as u64 * nn * real,
    );
    // the per-link records: [ (N_LR k + slot) n + d ]
    let mut records = vec![0.0; N_LR * capacity * n];
    let big = real_max(precision);
    for (d, s) in states.iter().enumerate() {
        for (k, l) in s.modes.links.iter().enumerate() {
            let mut set = |slot: usize, v: f64| records[(N_LR * k + slot) * n + d] = v;
            // no tension observed yet: 0 at the release (recorder.rs `peaks`)
            set(LR_PEAK, 0.0);
            set(LR_PEAK_S, l.released_s);
            // LinkExtremes::default(): maxima −∞, minima +∞ (the precision's largest), no time
            for (slot, v) in [
                (LR_MAX, -big),
                (LR_MIN, big),
                (LR_MAX_AFTER_EMPTY, -big),
                (LR_MIN_AFTER_EMPTY, big),
            ] {
                set(slot, v);
                set(slot + 1, -1.0);
            }
            set(LR_RELEASED_S, l.released_s);
            set(LR_ID, l.id as f64);
            set(LR_ORIGIN, origin_code(l.origin) as f64);
        }
    }
    let records_buf =
        ctx.storage_buffer("link_records", &reals_to_bytes(precision, &records), true);
    drop(records);
    let series_reals = if opts.record_series {
        SERIES_FIELDS * samples.len().max(1)
    } else {
        1
    };
    let series_buf = ctx.output_buffer("series", series_reals as u64 * nn * real);
    let driver_buf = ctx.output_buffer("driver", driver_state_bytes(precision) as u64 * nn);
    // NaN before the kernel writes: a field the kernel leaves unwritten fails a comparison.
    // The kernel indexes it in u32 (trace_phase), and it is one binding.
    let trace_reals = opts
        .trace_capacity
        .saturating_mul(TRACE_FIELDS)
        .saturating_mul(n)
        .max(1);
    let trace_limit =
        (ctx.device.limits().max_storage_buffer_binding_size / real).min(u32::MAX as u64) as usize;
    if trace_reals > trace_limit {
        return Err(layout_err(format!(
            "a phase trace of {} records for each of {n} deployments needs {trace_reals} reals in one binding; the adapter allows {trace_limit}",
            opts.trace_capacity
        )));
    }
    let trace_buf = ctx.storage_buffer(
        "phase_trace",
        &reals_to_bytes(precision, &vec![f64::NAN; trace_reals]),
        true,
    );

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
    ]);
    let bind_groups = ctx.bind_named(pipeline, &buffers)?;
    let workgroups = n.div_ceil(workgroup_size(ctx)) as u32;
    let progress = opts.progress.then(|| {
        let pb = indicatif::ProgressBar::new(n as u64);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} GPU: {pos}/{len} deployments done [{elapsed_precise}] {msg}",
            )
            .unwrap(),
        );
        pb
    });
    // every dispatch makes ≥ 1 evaluation (or, Tsitouras, one step of Illinois on the dense
    // output) for each running deployment, and a step attempt takes at most 7 (the stages) + 2
    // (f1, events) + per state event 200 (dense Illinois) + 6 × 6 (exact sub-steps) + 200 × 6
    // (event location on sub-steps) + the samples
    let per_attempt = 9 + N_STATE_EVENTS as u64 * (200 + 36 + 1200) + samples.len() as u64;
    let max_dispatches = consts.max_steps as u64 * per_attempt + 2;
    let mut dispatches = 0u32;
    loop {
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let mut encoder = ctx.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pipeline.set_in(&mut pass, &bind_groups);
            pass.dispatch_workgroups(workgroups, 1, 1);
        }
        ctx.queue.submit([encoder.finish()]);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(GpuError::Device {
                stage: "simulate dispatch".into(),
                message: err.to_string(),
            });
        }
        dispatches += 1;
        // SU_STATUS is slot 0: the first n words
        let status = read_buffer(ctx, &suint_buf, 0, 4 * nn)?;
        let status: Vec<u32> = bytemuck::pod_collect_to_vec(&status);
        let done = status
            .iter()
            .filter(|&&s| s == ST_OK || s == ST_FAILED)
            .count();
        if let Some(pb) = &progress {
            pb.set_position(done as u64);
            pb.set_message(format!("{dispatches} dispatches"));
        }
        if done == n {
            break;
        }
        if dispatches as u64 > max_dispatches {
            return Err(GpuError::Device {
                stage: "simulate".into(),
                message: format!(
                    "{} deployments still running after {dispatches} dispatches",
                    n - done
                ),
            });
        }
    }
    if let Some(pb) = &progress {
        pb.finish_and_clear();
    }
    let sreal = reals_from_bytes(
        precision,
        &read_buffer(ctx, &sreal_buf, 0, sreal_buf.size())?,
    );
    let suint: Vec<u32> =
        bytemuck::pod_collect_to_vec(&read_buffer(ctx, &suint_buf, 0, suint_buf.size())?);
    let log = reals_from_bytes(
        precision,
        &read_buffer(ctx, &events_buf, 0, events_buf.size())?,
    );
    let records = reals_from_bytes(
        precision,
        &read_buffer(ctx, &records_buf, 0, records_buf.size())?,
    );
    let series = if opts.record_series {
        reals_from_bytes(
            precision,
            &read_buffer(ctx, &series_buf, 0, series_buf.size())?,
        )
    } else {
        vec![]
    };
    // the final discrete state: n_links, c_mode; link 0's nominal length; y[0]
    let deps = read_deployments(ctx, &dep_buf, precision, n)?;
    // link data: [(3k + slot) n + d], slot 0 the nominal length
    let link_data = reals_from_bytes(precision, &read_buffer(ctx, &link_buf, 0, link_buf.size())?);
    let link0 = &link_data[..n];
    let y0 = reals_from_bytes(precision, &read_buffer(ctx, &y_buf, 0, nn * real)?);
    let trace = if opts.trace_capacity > 0 {
        reals_from_bytes(
            precision,
            &read_buffer(ctx, &trace_buf, 0, trace_buf.size())?,
        )
    } else {
        vec![]
    };
    let wall = started.elapsed().as_secs_f64() / n as f64;
    let mut runs = Vec::with_capacity(n);
    for d in 0..n {
        let r = |s: usize| sreal[s * n + d];
        let u = |s: usize| suint[s * n + d];
        let model = models[d];
        let status = u(SU_STATUS);
        let outcome = if status == ST_OK {
            Outcome::Completed
        } else {
            let (kind, reason) = match failure_reason(
                u(SU_REASON),
                u(SU_FAIL_DETAIL),
                r(SR_FAIL_T),
                r(SR_FAIL_X),
                model,
                capacity,
                &consts,
            ) {
                Ok(reason) => (reason.kind(), reason.to_string()),
                // a kernel out of step with this host: this deployment fails, the rest go on
                Err(unknown) => (FailKind::Unknown, unknown.to_string()),
            };
            Outcome::Failed {
                kind,
                t_s: Some(r(SR_FAIL_T)),
                reason,
            }
        };
        let (n_links, c_mode) = deps[d];
        // the kernel's "none yet" sentinels: a negative time, tension or link id; a least
        // value (clearance, tension) ≥ 1e38 (f32 has no room for +∞ arithmetic on every adapter)
        let time = |v: f64| (v >= 0.0).then_some(v);
        let least = |v: f64| if v < 1e38 { v } else { f64::INFINITY };
        let link_id = |v: f64| (v >= 0.0).then_some(v as u64);
        let builder = SummaryBuilder::from_metrics(SampledMetrics {
            max_tension_c_n: r(SR_MAX_TENSION_C),
            t_max_tension_c_s: r(SR_T_MAX_TENSION_C),
            max_tension_n: r(SR_MAX_TENSION),
            t_max_tension_s: time(r(SR_T_MAX_TENSION)).unwrap_or(f64::NAN),
            max_tension_link_id: link_id(r(SR_MAX_TENSION_LINK)),
            min_tension_n: least(r(SR_MIN_TENSION)),
            t_min_tension_s: time(r(SR_T_MIN_TENSION)).unwrap_or(f64::NAN),
            min_tension_link_id: link_id(r(SR_MIN_TENSION_LINK)),
            max_tension_before_empty_n: r(SR_MAX_TENSION_BEFORE_EMPTY),
            max_tension_after_empty_n: time(r(SR_MAX_TENSION_AFTER_EMPTY)),
            min_clearance_p_m: least(r(SR_MIN_CLEAR_P)),
            min_clearance_c_m: least(r(SR_MIN_CLEAR_C)),
        });
        let end = RunEnd {
            t_s: r(SR_T),
            payout_start_s: time(r(SR_PAYOUT_START)),
            container_empty_s: time(r(SR_CONTAINER_EMPTY)),
            c_mode: c_mode_of(c_mode).map_err(|e| layout_err(format!("deployment {d}: {e}")))?,
            payout_committed_m: r(SR_PAYOUT_COMMITTED),
            link0_live_m: y0[d],
            link0_nominal_m: link0[d],
            released_c: u(SU_RELEASED_C),
            released_p: u(SU_RELEASED_P),
            n_links,
            events: u(SU_EVENTS),
            arrest_impulse_n_s: r(SR_ARREST_IMPULSE),
            arrest_energy_loss_j: r(SR_ARREST_LOSS),
            max_tip_drift_m: r(SR_MAX_TIP_DRIFT),
            max_rod_drift: r(SR_MAX_ROD_DRIFT),
            steps: u(SU_STEPS) as u64,
            rejected_steps: u(SU_REJECTED) as u64,
            rhs_evals: u(SU_RHS_EVALS) as u64,
            extreme_probe_evals: u(SU_EXTREME_PROBES) as u64,
            three_pass_solves: u(SU_THREE_PASS) as u64,
            stable_solves: u(SU_STABLE) as u64,
            max_turning_rad: r(SR_MAX_TURNING),
            max_three_pass_residual: r(SR_MAX_RESIDUAL),
            negative_release_speed_steps: u(SU_NEGATIVE_V) as u64,
        };
        let mut s = builder.finish(model, &end, outcome);
        s.wall_s = wall;
        let kept = (s.events as usize).min(opts.max_events);
        let ev = |k: usize, f: usize| log[(EVENT_FIELDS * k + f) * n + d];
        let events = (0..kept)
            .map(|k| {
                let code = ev(k, 0) as u32;
                Ok(GpuEvent {
                    kind: EventKind::from_code(code).ok_or_else(|| {
                        layout_err(format!(
                            "deployment {d}: event log code {code} is no event kind"
                        ))
                    })?,
                    t_s: ev(k, 1),
                    n_links: ev(k, 2) as u32,
                    tension_c_n: ev(k, 3),
                })
            })
            .collect::<Result<_, GpuError>>()?;
        let mut links =
            link_records_of(&records, &link_data, n, d, n_links as usize, y0[d], c_mode)?;
        s.max_tension_arc_m = max_tension_arc(&links, s.max_tension_link_id);
        let envelope = envelope_of(&records, &links, n, d, real_max(opts.precision));
        links.sort_by_key(|r| r.link_id);
        let timeseries = if opts.record_series {
            series_of(&series, n, d, samples.len())
        } else {
            vec![]
        };
        let phases_entered = u(SU_TRACE_N) as usize;
        let phase_trace = (0..phases_entered.min(opts.trace_capacity))
            .map(|k| {
                let base = (d * opts.trace_capacity + k) * TRACE_FIELDS;
                phase_record(&trace[base..base + TRACE_FIELDS])
            })
            .collect::<Result<Vec<_>, GpuError>>()?;
        runs.push(GpuRun {
            summary: s,
            events,
            dispatches,
            timeseries,
            links,
            envelope,
            phase_trace,
            phases_entered,
        });
    }
    Ok(runs)
}

/// One record of `phase_trace` (TRACE_FIELDS reals, `TR_*`) as the CPU's [`PhaseRecord`];
/// a phase or mode code the host does not know is an error.
fn phase_record(r: &[f64]) -> Result<PhaseRecord, GpuError> {
    let code = |slot: usize| r[slot] as u32;
    // the driver's own phases come first among the kernel's codes (codes::kernel_phases)
    let phase = Phase::ALL
        .get(code(TR_PHASE) as usize)
        .copied()
        .ok_or_else(|| layout_err(format!("phase code {} is not a driver phase", r[TR_PHASE])))?;
    let mut fired = [None; N_STATE_EVENTS as usize];
    for (k, f) in fired.iter_mut().enumerate() {
        let t = r[TR_FIRED_T + k];
        *f = (t >= 0.0).then_some(t);
    }
    Ok(PhaseRecord {
        phase,
        t: r[TR_T],
        h: r[TR_H],
        steps: r[TR_STEPS] as u64,
        rejected: r[TR_REJECTED] as u64,
        n_links: r[TR_N_LINKS] as usize,
        c_mode: c_mode_of(code(TR_C_MODE))?,
        payout_committed_m: r[TR_PAYOUT_COMMITTED],
        events: r[TR_EVENTS] as usize,
        t1: r[TR_T1],
        h_try: r[TR_H_TRY],
        t_stop: r[TR_T_STOP],
        landing: r[TR_LANDING] != 0.0,
        en: r[TR_EN],
        drift: r[TR_DRIFT],
        kind: r[TR_KIND] as usize,
        fired,
        due: code(TR_DUE),
        time_events: code(TR_TIME_EVENTS),
        at_breakpoint: r[TR_AT_BREAKPOINT] != 0.0,
        e1_tension_c_n: r[TR_E1_TENSION_C],
    })
}

/// Where along the cable the largest tension was: its link's middle at the end, the links in
/// chain order (as `Sim::run` takes it from the envelope; NaN where there is no such link).
fn max_tension_arc(chain: &[LinkRecord], link_id: Option<u64>) -> f64 {
    let mut arc = 0.0;
    for r in chain {
        if Some(r.link_id) == link_id {
            return arc + 0.5 * r.length_m;
        }
        arc += r.length_m;
    }
    f64::NAN
}

/// The largest finite real of the kernel's precision (its ±∞ of an extreme not yet seen).
fn real_max(precision: Precision) -> f64 {
    match precision {
        Precision::F64 => f64::MAX,
        Precision::F32 => f32::MAX as f64,
    }
}

/// The `envelope.csv` rows of deployment d from its links in chain order (`chain`, as
/// `Recorder::finish_links`): the arc lengths from Ĉ, the extremes of the run and from the
/// emptying on (NaN where none was seen).
fn envelope_of(
    records: &[f64],
    chain: &[LinkRecord],
    n: usize,
    d: usize,
    big: f64,
) -> Vec<EnvelopeRow> {
    let rec = |k: usize, slot: usize| records[(N_LR * k + slot) * n + d];
    let seen = |k: usize, slot: usize| {
        let v = rec(k, slot);
        if v.is_finite() && v.abs() < big {
            (v, rec(k, slot + 1))
        } else {
            (f64::NAN, f64::NAN)
        }
    };
    let mut arc = 0.0;
    chain
        .iter()
        .enumerate()
        .map(|(k, l)| {
            let (max, min) = (seen(k, LR_MAX), seen(k, LR_MIN));
            let (max_a, min_a) = (seen(k, LR_MAX_AFTER_EMPTY), seen(k, LR_MIN_AFTER_EMPTY));
            let row = EnvelopeRow {
                link_id: l.link_id,
                origin: l.origin,
                arc_start_m: arc,
                arc_end_m: arc + l.length_m,
                max_tension_n: max.0,
                t_max_tension_s: max.1,
                min_tension_n: min.0,
                t_min_tension_s: min.1,
                max_tension_after_empty_n: max_a.0,
                t_max_tension_after_empty_s: max_a.1,
                min_tension_after_empty_n: min_a.0,
                t_min_tension_after_empty_s: min_a.1,
            };
            arc += l.length_m;
            row
        })
        .collect()
}

/// The `links.csv` records of deployment d in chain order (as `Recorder::finish_links`: link
/// 0's length is L while C holds or pays; the caller sorts them by id).
fn link_records_of(
    records: &[f64],
    link_data: &[f64],
    n: usize,
    d: usize,
    n_links: usize,
    y0: f64,
    c_mode: u32,
) -> Result<Vec<LinkRecord>, GpuError> {
    let rec = |k: usize, slot: usize| records[(N_LR * k + slot) * n + d];
    let out: Vec<LinkRecord> = (0..n_links)
        .map(|k| -> Result<LinkRecord, GpuError> {
            Ok(LinkRecord {
                link_id: rec(k, LR_ID) as u64,
                origin: origin_of(rec(k, LR_ORIGIN) as u32)
                    .map_err(|e| layout_err(format!("deployment {d}, link {k}: {e}")))?,
                released_s: rec(k, LR_RELEASED_S),
                length_m: if k == 0 && c_mode != C_DISCONNECTED {
                    y0
                } else {
                    link_data[3 * k * n + d]
                },
                peak_tension_n: rec(k, LR_PEAK),
                peak_tension_s: rec(k, LR_PEAK_S),
                slack_s: rec(k, LR_SLACK_S),
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(out)
}

/// The output-grid series of deployment d (`record_series`).
fn series_of(series: &[f64], n: usize, d: usize, n_samples: usize) -> Vec<TimeseriesRow> {
    let v = |k: usize, f: usize| series[(SERIES_FIELDS * k + f) * n + d];
    (0..n_samples)
        .map(|k| TimeseriesRow {
            t_s: v(k, 0),
            tension_c_n: v(k, 1),
            payout_c_m: v(k, 2),
            links_c: v(k, 3) as u32,
            links_p: v(k, 4) as u32,
            max_tension_n: v(k, 5),
            n_links: v(k, 6) as u32,
            first_link_m: v(k, 7),
            first_link_rate_mps: v(k, 8),
            release_speed_mps: v(k, 9),
            tip_drift_m: v(k, 10),
            event: String::new(),
            // the kernel does not record the cable's points: no wind columns
            wind_seen_mps: None,
        })
        .collect()
}

/// The failure the kernel reported, typed (its codes are `codes::FAIL_*`); an error for codes
/// this build does not know.
fn failure_reason(
    code: u32,
    detail: u32,
    t: f64,
    x: f64,
    model: &Model,
    capacity: usize,
    consts: &SimConstants<f64>,
) -> Result<FailReason, UnknownFailCode> {
    let limits = FailLimits {
        max_links: model.sim.max_links.min(capacity),
        max_steps: model.sim.max_steps,
        rod_drift_limit: consts.rod_drift_limit,
        max_tip_drift_m: model.sim.max_tip_drift_m,
        event_time_tol_s: consts.event_tol,
    };
    Ok(FailReason {
        cause: FailCause::from_code(code, detail, x, &limits)?,
        t_s: t,
    })
}

/// (n_links, c_mode) per deployment from the deployments buffer.
fn read_deployments(
    ctx: &GpuContext,
    buf: &wgpu::Buffer,
    precision: Precision,
    n: usize,
) -> Result<Vec<(u32, u32)>, GpuError> {
    let bytes = read_buffer(ctx, buf, 0, buf.size())?;
    Ok(match precision {
        Precision::F64 => bytemuck::pod_collect_to_vec::<u8, DeploymentCoeffs<f64>>(
            &bytes[..n * std::mem::size_of::<DeploymentCoeffs<f64>>()],
        )
        .iter()
        .map(|c| (c.n_links, c.c_mode))
        .collect(),
        Precision::F32 => bytemuck::pod_collect_to_vec::<u8, DeploymentCoeffs<f32>>(
            &bytes[..n * std::mem::size_of::<DeploymentCoeffs<f32>>()],
        )
        .iter()
        .map(|c| (c.n_links, c.c_mode))
        .collect(),
    })
}

/// Copies `size` bytes of `buf` from `offset` back to the host.
pub(super) fn read_buffer(
    ctx: &GpuContext,
    buf: &wgpu::Buffer,
    offset: u64,
    size: u64,
) -> Result<Vec<u8>, GpuError> {
    let dev_err = |message: String| GpuError::Device {
        stage: "simulate readback".into(),
        message,
    };
    let size = size.div_ceil(4) * 4;
    let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("simulate readback"),
        size,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = ctx.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buf, offset, &staging, 0, size);
    ctx.queue.submit([encoder.finish()]);
    let (tx, rx) = std::sync::mpsc::channel();
    staging.slice(..).map_async(wgpu::MapMode::Read, move |r| {
        let _ = tx.send(r);
    });
    ctx.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map_err(|e| dev_err(e.to_string()))?;
    rx.recv()
        .map_err(|e| dev_err(e.to_string()))?
        .map_err(|e| dev_err(e.to_string()))?;
    let bytes = staging
        .slice(..)
        .get_mapped_range()
        .map_err(|e| dev_err(e.to_string()))?
        .to_vec();
    staging.unmap();
    Ok(bytes)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// A batch shares what its uniform and sample grid hold, nothing else: a different rtol
    /// or snapshot splits it, a different T̄ or max_links (per deployment) does not.
    #[test]
    fn batches_share_exactly_the_uniform_settings() {
        let base = Scenario::paper_example();
        let m = |f: &dyn Fn(&mut Scenario)| {
            let mut sc = base.clone();
            f(&mut sc);
            Model::new(&sc).unwrap()
        };
        let a = m(&|_| {});
        assert!(same_settings(
            &a,
            &m(&|s| s.platform_c.tension_limit_n = 40.0)
        ));
        assert!(same_settings(&a, &m(&|s| s.simulation.max_links = 300)));
        assert!(!same_settings(&a, &m(&|s| s.simulation.rtol = 1e-7)));
        assert!(!same_settings(
            &a,
            &m(&|s| s.simulation.snapshot_times_s.push(0.123))
        ));
        assert!(!same_settings(&a, &m(&|s| s.simulation.max_step_s *= 0.5)));
        // the integrator is a batch-uniform setting: a sweep never mixes the two in a batch
        let other = match a.sim.integrator {
            IntegratorChoice::Tsit5 => IntegratorChoice::Merson,
            IntegratorChoice::Merson => IntegratorChoice::Tsit5,
        };
        assert!(!same_settings(&a, &m(&|s| s.simulation.integrator = other)));
    }
}
