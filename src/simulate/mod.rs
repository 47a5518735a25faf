//! The driver of one deployment: Kutta–Merson or Tsitouras steps with error control, every
//! event located by root finding on the step (Merson: Illinois on exact sub-steps from the
//! step's start; Tsitouras: Illinois on its dense output, then exact sub-steps until the exact
//! trajectory's root is within the tolerance), an exact final step onto the earliest event,
//! the discrete event handling, health checks and recording.
//!
//! The driver is a phase machine ([`phase`]): a [`phase::DriverState`] (the pass in progress
//! and the phase to run next) and one `Sim` method per [`phase::Phase`], each running its
//! phase and naming the next; [`Sim::run`] runs phases until [`phase::Phase::Done`].
//! shaders/simulate.wgsl's `advance` is the same machine on the GPU: the phase `Sim::x` is its
//! function `sim_x` and its code `P_X` (generated from [`phase::Phase`]), split further only
//! where the kernel must return to its single evaluate() call site for an evaluation.
//!
//! The phases' helpers: [`step`] (the integrator steps), [`locate`] (event location),
//! [`record`] (samples, event rows, extremes), [`bracket`] (the Illinois bracket).

mod apply;
mod bracket;
mod locate;
mod pass;
pub mod phase;
mod record;
mod step;
pub mod trace;

pub use bracket::LOCATE_MARGIN;

use crate::dynamics::{evaluate, Evaluation, Singular, SolverUsed, Workspace};
use crate::extremes::{Candidate, StepLog};
use crate::failure::{FailCause, Failure};
use crate::integrate::{Stages, Tsit5Stages};
use crate::model::Model;
use crate::output::summary::{Outcome, RunEnd};
use crate::output::Run;
use crate::recorder::{values_of, Recorder};
use crate::scenario::{IntegratorChoice, Scenario, ScenarioError, SolverChoice};
use crate::state::State;
use phase::{DriverState, Phase};

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the scenario's `simulation.solver`.
    pub solver: Option<SolverChoice>,
    /// Record the time series and snapshots (sweeps keep only the summary and per-link records).
    pub record: bool,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Take the extremes on the output grid and at the events alone (the kernel's
    /// `GpuSimOptions::sampled_extremes`); the default locates them on the dense output.
    pub sampled_extremes: bool,
}

/// Builds the model and simulates.
pub fn run_scenario(scenario: &Scenario, options: &RunOptions) -> Result<Run, ScenarioError> {
    let model = Model::new(scenario)?;
    Ok(simulate(&model, options))
}

/// Simulates one deployment. Never panics on numerical failure: the summary then has status
/// [`Status::Failed`] and a reason, with everything recorded up to the failure.
pub fn simulate(model: &Model, options: &RunOptions) -> Run {
    simulate_to_state(model, options).0
}

/// [`simulate`], also handing back the driver's record at the entry of every phase it ran
/// ([`trace`]; the kernel's twin is `GpuSimOptions::trace_capacity`).
pub fn simulate_traced(model: &Model, options: &RunOptions) -> (Run, Vec<trace::PhaseRecord>) {
    let started = std::time::Instant::now();
    let mut sim = Sim::new(model, options);
    sim.trace = Some(vec![]);
    let outcome = sim.run();
    let trace = sim.trace.take().unwrap_or_default();
    let mut run = sim.finish(outcome);
    run.summary.wall_s = started.elapsed().as_secs_f64();
    (run, trace)
}

/// [`simulate`], also handing back the state at the run's end (tests start independent
/// models from it, e.g. the elastic line just after the emptying).
pub fn simulate_to_state(model: &Model, options: &RunOptions) -> (Run, State) {
    let started = std::time::Instant::now();
    let mut sim = Sim::new(model, options);
    let outcome = sim.run();
    let state = sim.state.clone();
    let mut run = sim.finish(outcome);
    run.summary.wall_s = started.elapsed().as_secs_f64();
    (run, state)
}

#[derive(Default)]
struct Counters {
    rhs_evals: u64,
    three_pass: u64,
    stable: u64,
    max_turning: f64,
    max_residual: f64,
    /// Evaluations that probed the dense output for an interior extreme.
    extreme_probes: u64,
    /// The evaluations of the current step attempt with their values: where interior
    /// extremes may be (`crate::extremes`). Not filled while probing.
    log: StepLog,
    logging: bool,
    scratch: Vec<f64>,
}

/// One evaluation, counted.
#[allow(clippy::too_many_arguments)]
fn eval_counted(
    model: &Model,
    state: &State,
    ws: &mut Workspace,
    solver: SolverChoice,
    c: &mut Counters,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
) -> Result<Evaluation, Singular> {
    let e = evaluate(model, &state.modes, t, y, dy, ws, solver)?;
    c.rhs_evals += 1;
    match e.solver {
        Some(SolverUsed::ThreePass) => c.three_pass += 1,
        Some(SolverUsed::Stable) => c.stable += 1,
        None => {}
    }
    c.max_turning = c.max_turning.max(e.turning);
    c.max_residual = c.max_residual.max(e.residual);
    if c.logging {
        values_of(model, &state.modes, t, &e, ws, &mut c.scratch);
        c.log.push(t, &c.scratch);
    }
    if solver == SolverChoice::ThreePass && e.residual > THREE_PASS_FAIL_RESIDUAL {
        return Err(Singular::ThreePassIllConditioned);
    }
    Ok(e)
}

/// Health check: |u| may leave 1 by at most this (or rtol, if larger) in one accepted step
/// before re-projection (the step's own error is ~rtol; a larger drift means the rods are not
/// being held).
pub const ROD_DRIFT_LIMIT: f64 = 1e-6;

/// A container that empties within this much cable of a split splits first (a remainder
/// shorter than a micrometre is no link).
pub const SPLIT_SLACK_M: f64 = 1e-6;

/// With `--solver three-pass`, a post-pass residual above this fails the run (health check).
pub const THREE_PASS_FAIL_RESIDUAL: f64 = 1e-3;

struct Sim<'m> {
    model: &'m Model,
    state: State,
    ws: Workspace,
    stages: Stages,
    integrator: IntegratorChoice,
    /// Tsitouras: the stages of the trial (then accepted) step, for its dense output.
    ts: Tsit5Stages,
    /// Tsitouras: the stages of the last exact sub-step of event location, its end time and
    /// projected state (reused as the final step onto the event when it ends there).
    ts_sub: Tsit5Stages,
    sub_y: Vec<f64>,
    sub_end: Option<(f64, f64)>,
    /// The evaluation of the last right-hand side a Tsitouras step computed (its k7).
    last_eval: Evaluation,
    solver: SolverChoice,

    counters: Counters,
    rec: Recorder,
    f0: Vec<f64>,
    /// Scratch of the sample and event rows (a state and its derivative), kept between calls
    /// so that recording allocates nothing per step.
    scratch_y: Vec<f64>,
    scratch_dy: Vec<f64>,
    e0: Evaluation,
    steps: u64,
    rejected: u64,
    negative_v_steps: u64,
    max_tip_drift: f64,
    max_rod_drift: f64,
    payout_start: Option<f64>,
    container_empty_at: Option<f64>,
    arrest_impulse: f64,
    arrest_loss: f64,
    progress: Option<indicatif::ProgressBar>,
    /// Stages of a step that lands on a breakpoint are evaluated at most here, just left of
    /// it, so the step sees the piece it belongs to (profiles jump in slope at breakpoints).
    stage_cap: f64,
    /// The step size the next trial step tries (before the landing on a breakpoint).
    h: f64,
    /// The observed values ([`values_of`]) at the current state (t, y): the start of the
    /// next step, against which interior extremes are found.
    values0: Vec<f64>,
    candidates: Vec<Candidate>,
    /// [`RunOptions::sampled_extremes`]: no step ends observed, nothing located.
    sampled_extremes: bool,
    /// [`simulate_traced`]: the record of every phase entered.
    trace: Option<Vec<trace::PhaseRecord>>,
}

impl<'m> Sim<'m> {
    fn new(model: &'m Model, options: &RunOptions) -> Self {
        let state = State::initial(model);
        let progress = options.progress.then(|| {
            let pb = indicatif::ProgressBar::new((model.sim.t_end_s * 1000.0).ceil() as u64);
            pb.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} simulated {pos}/{len} ms [{elapsed_precise}] {msg}",
                )
                .unwrap(),
            );
            pb
        });
        Sim {
            model,
            f0: vec![0.0; state.y.len()],
            scratch_y: vec![],
            scratch_dy: vec![],
            state,
            ws: Workspace::default(),
            stages: Stages::default(),
            integrator: model.sim.integrator,
            ts: Tsit5Stages::default(),
            ts_sub: Tsit5Stages::default(),
            sub_y: vec![],
            sub_end: None,
            last_eval: Evaluation::default(),
            solver: options.solver.unwrap_or(model.solver),
            counters: Counters {
                logging: !options.sampled_extremes,
                ..Counters::default()
            },
            sampled_extremes: options.sampled_extremes,
            rec: Recorder::new(model, options.record),
            e0: Evaluation::default(),
            steps: 0,
            rejected: 0,
            negative_v_steps: 0,
            max_tip_drift: 0.0,
            max_rod_drift: 0.0,
            payout_start: None,
            container_empty_at: None,
            arrest_impulse: 0.0,
            arrest_loss: 0.0,
            progress,
            stage_cap: f64::INFINITY,
            h: 0.0,
            values0: vec![],
            candidates: vec![],
            trace: None,
        }
    }

    fn eval(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<Evaluation, Failure> {
        eval_counted(
            self.model,
            &self.state,
            &mut self.ws,
            self.solver,
            &mut self.counters,
            t,
            y,
            dy,
        )
        .map_err(|s| FailCause::Singular(s).at(t))
    }

    /// A step from (t, y, f0) of size h into (y1, err), projected onto the rods; the
    /// projection's size is the rod-length drift of the step. A Tsitouras step also leaves
    /// f(t + h, y1) (FSAL) in `self.ts.last()` and its evaluation in `self.last_eval`.
    /// The driver: phases from [`Phase::Start`] until [`Phase::Done`], each naming the next
    /// ([`Sim::advance`]).
    fn run(&mut self) -> Result<(), Failure> {
        let mut dr = DriverState::default();
        while dr.phase != Phase::Done {
            if self.trace.is_some() {
                let record = self.phase_record(&dr);
                if let Some(t) = self.trace.as_mut() {
                    t.push(record);
                }
            }
            dr.phase = self.advance(&mut dr)?;
        }
        Ok(())
    }

    fn finish(mut self, outcome: Result<(), Failure>) -> Run {
        if let Some(pb) = &self.progress {
            pb.finish_and_clear();
        }
        self.rec.finish_links(&self.state);
        self.rec.run.replay.finish();
        let mut run = std::mem::take(&mut self.rec.run);
        let outcome = match outcome {
            Ok(()) => Outcome::Completed,
            Err(f) => Outcome::Failed {
                kind: f.kind,
                t_s: f.t_s,
                reason: f.message,
            },
        };
        let st = &self.state;
        let end = RunEnd {
            t_s: st.t,
            payout_start_s: self.payout_start,
            container_empty_s: self.container_empty_at,
            c_mode: st.modes.c_mode,
            payout_committed_m: st.modes.payout_committed,
            link0_live_m: st.y[0],
            link0_nominal_m: st.modes.links[0].length,
            released_c: st.modes.released_c,
            released_p: st.modes.released_p,
            n_links: st.modes.n_links() as u32,
            events: run.events.len() as u32,
            arrest_impulse_n_s: self.arrest_impulse,
            arrest_energy_loss_j: self.arrest_loss,
            max_tip_drift_m: self.max_tip_drift,
            max_rod_drift: self.max_rod_drift,
            steps: self.steps,
            rejected_steps: self.rejected,
            rhs_evals: self.counters.rhs_evals,
            extreme_probe_evals: self.counters.extreme_probes,
            three_pass_solves: self.counters.three_pass,
            stable_solves: self.counters.stable,
            max_turning_rad: self.counters.max_turning,
            max_three_pass_residual: self.counters.max_residual,
            negative_release_speed_steps: self.negative_v_steps,
        };
        run.summary = self.rec.summary.finish(self.model, &end, outcome);
        // where along the cable the largest tension was: its link's middle at the end
        run.summary.max_tension_arc_m = run
            .envelope
            .iter()
            .find(|r| Some(r.link_id) == run.summary.max_tension_link_id)
            .map_or(f64::NAN, |r| 0.5 * (r.arc_start_m + r.arc_end_m));
        run
    }
}
