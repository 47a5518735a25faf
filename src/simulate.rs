//! The driver of one deployment: Kutta–Merson or Tsitouras steps with error control, every
//! event located by root finding on the step (Merson: Illinois on exact sub-steps from the
//! step's start; Tsitouras: Illinois on its dense output, then exact sub-steps until the exact
//! trajectory's root is within the tolerance), an exact final step onto the earliest event,
//! the discrete event handling, health checks and recording.

use crate::dynamics::elastic_line::{explicit_dense, explicit_step};
use crate::dynamics::rhs::Evaluation;
use crate::dynamics::{evaluate, Singular, SolverUsed, Workspace};
use crate::events::{
    container_empty, decide_payout, disconnect_c, disconnect_p, event_function, is_active,
    release_p, split_c, EventError, EventKind, PayoutChange, StateEvent,
};
use crate::extremes::{
    candidates, locate, Candidate, StepLog, StepPoints, MAX_PROBES_PER_CANDIDATE,
    MAX_PROBES_PER_STEP,
};
use crate::integrate::{
    error_norm, hermite, merson_step, step_factor, tsit5_dense, tsit5_finish, tsit5_stages, Stages,
    Tsit5Stages,
};
use crate::model::{Model, TipMode};
use crate::output::summary::{Outcome, RunEnd};
use crate::output::Run;
use crate::recorder::{values_of, Recorder};
use crate::scenario::{IntegratorChoice, Scenario, ScenarioError, SolverChoice};
use crate::state::{CMode, State};

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the scenario's `simulation.solver`.
    pub solver: Option<SolverChoice>,
    /// Record the time series and snapshots (sweeps keep only the summary and per-link records).
    pub record: bool,
    /// Show a progress bar on stderr.
    pub progress: bool,
    /// Take the extremes on the output grid and at the events alone, as the GPU kernel still
    /// does (for comparing the two backends; the default locates them on the dense output).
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

/// The fraction of the event tolerance a trial keeps inside the bracket (`Bracket::trial`).
/// The located time (the bracket's right end) then lies at most this far past the root in
/// the usual end, a secant on the root: small, because a located split overshoots by
/// L̇·that, which the payout counts (60 splits at L̇ ≤ 100 m/s: ≤ 6e−8 m, against the
/// micrometre `SPLIT_SLACK_M` allows when the last split coincides with the emptying; at tol/2
/// the paper example's 60th split was lost).
pub const LOCATE_MARGIN: f64 = 0.01;

/// The bracket of an event's root in Illinois iterations: g(ta) < 0 ≤ g(tb).
#[derive(Debug, Clone, Copy)]
struct Bracket {
    ta: f64,
    ga: f64,
    tb: f64,
    gb: f64,
    /// +1 / −1: the last trial replaced tb / ta (0 before the first).
    side: i8,
}

impl Bracket {
    fn new(ta: f64, ga: f64, tb: f64, gb: f64) -> Self {
        Bracket {
            ta,
            ga,
            tb,
            gb,
            side: 0,
        }
    }

    /// The next trial time (while tb − ta > tol): the secant root (bisection when it is not
    /// in the bracket, NaN included, or after 40 iterations), kept `LOCATE_MARGIN`·tol inside
    /// both ends. Without that margin a secant that hits the root to rounding (g(tb) = 0, e.g.
    /// T_C exactly T̄) leaves every later secant on tb, and the bracket shrinks by bisection
    /// alone: 12 iterations where 6 do, a count that follows the last bit of g (the cause of
    /// gpu_simulate's rhs_evals mismatch, issue 10). With it the trial just past the root
    /// closes the bracket at once. Where the margin is below the rounding of t (f32), the
    /// clamped trial would sit on an end: bisection then, as before.
    fn trial(&self, iter: usize, tol: f64) -> f64 {
        let (ta, tb) = (self.ta, self.tb);
        let mut tc = tb - self.gb * (tb - ta) / (self.gb - self.ga);
        if !(tc >= ta && tc <= tb) || iter >= 40 {
            tc = 0.5 * (ta + tb);
        }
        let margin = LOCATE_MARGIN * tol;
        tc = tc.max(ta + margin).min(tb - margin);
        if !(tc > ta && tc < tb) {
            tc = 0.5 * (ta + tb);
        }
        tc
    }

    /// The bracket after g(tc) = gc (Illinois: the end kept twice has its g halved).
    fn update(&mut self, tc: f64, gc: f64) {
        if gc >= 0.0 {
            (self.tb, self.gb) = (tc, gc);
            if self.side == 1 {
                self.ga *= 0.5;
            }
            self.side = 1;
        } else {
            (self.ta, self.ga) = (tc, gc);
            if self.side == -1 {
                self.gb *= 0.5;
            }
            self.side = -1;
        }
    }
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
        return Err(Singular("three-pass ill-conditioned (post-pass residual above 1e-3): use --solver stable or auto"));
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
}

/// One pass of the step loop: the trial step from (t, y) to t1 and what the stages after it
/// found (shaders/simulate.wgsl `DriverState`'s pass fields). Its buffers are kept between
/// passes, so a pass allocates nothing state-sized.
#[derive(Default)]
struct Pass {
    t: f64,
    /// The next breakpoint (or t_end) after t.
    t_stop: f64,
    h_try: f64,
    /// The trial step was shortened (or lengthened) to land on t_stop.
    landing: bool,
    t1: f64,
    /// Error norm of the trial step.
    en: f64,
    /// Rod-length drift of the step taken (projection's size).
    drift: f64,
    /// Evaluation at (t1, y1), and its observed values ([`values_of`]).
    e1: Evaluation,
    values1: Vec<f64>,
    /// The located state events: (kind, time).
    fired: Vec<(StateEvent, f64)>,
    /// The step ends on a breakpoint (so scheduled disconnections are due).
    at_breakpoint: bool,
    y: Vec<f64>,
    y1: Vec<f64>,
    err: Vec<f64>,
    f1: Vec<f64>,
}

/// What became of a trial step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Trial {
    Accepted,
    /// Inaccurate or singular: `Sim::h` was reduced, the state is unchanged.
    Rejected,
}

use crate::failure::{FailKind, Failure};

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
        .map_err(|s| {
            Failure::new(
                FailKind::Singular,
                t,
                format!("singular configuration at t = {t:.9} s: {}", s.0),
            )
        })
    }

    /// A step from (t, y, f0) of size h into (y1, err), projected onto the rods; the
    /// projection's size is the rod-length drift of the step. A Tsitouras step also leaves
    /// f(t + h, y1) (FSAL) in `self.ts.last()` and its evaluation in `self.last_eval`.
    fn step(
        &mut self,
        t: f64,
        y: &[f64],
        h: f64,
        y1: &mut [f64],
        err: &mut [f64],
    ) -> Result<f64, Failure> {
        let (model, state, solver, cap) = (self.model, &self.state, self.solver, self.stage_cap);
        let (ws, counters, last) = (&mut self.ws, &mut self.counters, &mut self.last_eval);
        let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| {
            eval_counted(model, state, ws, solver, counters, tt.min(cap), yy, dy).map(|e| *last = e)
        };
        let singular = |s: Singular| {
            Failure::new(
                FailKind::Singular,
                t,
                format!("singular configuration near t = {t:.9} s: {}", s.0),
            )
        };
        if state.modes.line.is_some() {
            // the elastic line: its explicit scheme at the stable step (issue 17)
            let (rtol, atol) = (model.sim.rtol, model.sim.atol);
            return explicit_step(
                model,
                &state.modes,
                &mut f,
                t,
                y,
                &self.f0,
                h,
                y1,
                err,
                rtol,
                atol,
            )
            .map(|()| 0.0)
            .map_err(singular);
        }
        let n_links = self.state.modes.rigid_links();
        if self.integrator == IntegratorChoice::Merson {
            merson_step(&mut f, t, y, &self.f0, h, y1, err, &mut self.stages).map_err(singular)?;
            return Ok(State::project_links(y1, n_links));
        }
        let ts = &mut self.ts;
        ts.k[0].clear();
        ts.k[0].extend_from_slice(&self.f0);
        tsit5_stages(&mut f, t, y, h, y1, ts).map_err(singular)?;
        let drift = State::project_links(y1, n_links);
        tsit5_finish(&mut f, y1, err, ts).map_err(singular)?;
        Ok(drift)
    }

    /// An exact Tsitouras sub-step from (t0, y0, f0) to tc without its final stage (event
    /// location needs the state only) into `self.sub_y`, projected; remembered in `sub_end`
    /// so that the final step onto the event can reuse it.
    fn sub_step(&mut self, t0: f64, y0: &[f64], tc: f64) -> Result<f64, Failure> {
        let (model, state, solver) = (self.model, &self.state, self.solver);
        let (ws, counters) = (&mut self.ws, &mut self.counters);
        let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| {
            eval_counted(model, state, ws, solver, counters, tt, yy, dy).map(|_| ())
        };
        let ts = &mut self.ts_sub;
        ts.k[0].clear();
        ts.k[0].extend_from_slice(&self.f0);
        self.sub_y.resize(y0.len(), 0.0);
        self.sub_end = None;
        tsit5_stages(&mut f, t0, y0, tc - t0, &mut self.sub_y, ts).map_err(|s| {
            Failure::new(
                FailKind::Singular,
                t0,
                format!("singular configuration near t = {t0:.9} s: {}", s.0),
            )
        })?;
        let drift = State::project_links(&mut self.sub_y, self.state.modes.rigid_links());
        self.sub_end = Some((tc, drift));
        Ok(drift)
    }

    /// The final step from (t, y) onto an event at t_star into (y1, f1): a Tsitouras step
    /// reuses the last sub-step of location when it ended there (only its k7 is new).
    #[allow(clippy::too_many_arguments)]
    fn step_onto(
        &mut self,
        t: f64,
        y: &[f64],
        t_star: f64,
        y1: &mut [f64],
        err: &mut [f64],
        f1: &mut [f64],
    ) -> Result<(f64, Evaluation), Failure> {
        if self.integrator == IntegratorChoice::Merson {
            let drift = self.step(t, y, t_star - t, y1, err)?;
            let e1 = self.eval(t_star, y1, f1)?;
            return Ok((drift, e1));
        }
        let drift = match self.sub_end {
            Some((te, drift)) if te == t_star && self.ts_sub.t == t => {
                std::mem::swap(&mut self.ts, &mut self.ts_sub);
                y1.copy_from_slice(&self.sub_y);
                let (model, state, solver) = (self.model, &self.state, self.solver);
                let (ws, counters, last) = (&mut self.ws, &mut self.counters, &mut self.last_eval);
                let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| {
                    eval_counted(model, state, ws, solver, counters, tt, yy, dy).map(|e| *last = e)
                };
                tsit5_finish(&mut f, y1, err, &mut self.ts).map_err(|s| {
                    Failure::new(
                        FailKind::Singular,
                        t_star,
                        format!("singular configuration at t = {t_star:.9} s: {}", s.0),
                    )
                })?;
                drift
            }
            _ => self.step(t, y, t_star - t, y1, err)?,
        };
        self.sub_end = None;
        f1.copy_from_slice(self.ts.last());
        Ok((drift, self.last_eval))
    }

    /// Records the samples of (ta, tb] from the interpolant of the step: Merson's cubic
    /// Hermite, or Tsitouras' dense output of the step in `self.ts` (`dense`).
    #[allow(clippy::too_many_arguments)]
    fn record_samples(
        &mut self,
        ta: f64,
        ya: &[f64],
        fa: &[f64],
        tb: f64,
        yb: &[f64],
        fb: &[f64],
        dense: bool,
    ) -> Result<(), Failure> {
        let pending = self.rec.pending_count(tb);
        if pending == 0 {
            return Ok(());
        }
        let (mut y, mut dy) = (
            std::mem::take(&mut self.scratch_y),
            std::mem::take(&mut self.scratch_dy),
        );
        y.resize(ya.len(), 0.0);
        dy.resize(ya.len(), 0.0);
        let mut result = Ok(());
        for i in 0..pending {
            let (ts, snapshot) = self.rec.pending_sample(i);
            if ts >= tb {
                y.copy_from_slice(yb);
            } else {
                if dense {
                    tsit5_dense(&self.ts, ya, ts, &mut y);
                } else if self.state.modes.line.is_some() {
                    explicit_dense(ta, ya, tb, yb, ts, &mut y);
                } else {
                    hermite(ta, ya, fa, tb, yb, fb, ts, &mut y);
                }
                State::project_links(&mut y, self.state.modes.rigid_links());
            }
            let e = match self.eval(ts, &y, &mut dy) {
                Ok(e) => e,
                Err(f) => {
                    result = Err(f);
                    break;
                }
            };
            self.rec
                .sample(self.model, &self.state, ts, &y, &e, &self.ws, "", snapshot);
        }
        (self.scratch_y, self.scratch_dy) = (y, dy);
        result?;
        self.rec.mark_sampled(pending);
        Ok(())
    }

    /// Records the current state (an event's before/after row).
    fn record_now(&mut self, label: &str) -> Result<Evaluation, Failure> {
        let t = self.state.t;
        let (mut y, mut dy) = (
            std::mem::take(&mut self.scratch_y),
            std::mem::take(&mut self.scratch_dy),
        );
        y.clear();
        y.extend_from_slice(&self.state.y);
        dy.resize(y.len(), 0.0);
        let e = self.eval(t, &y, &mut dy);
        if let Ok(e) = &e {
            self.rec
                .sample(self.model, &self.state, t, &y, e, &self.ws, label, false);
        }
        (self.scratch_y, self.scratch_dy) = (y, dy);
        e
    }

    /// Locates the zero of event `kind` in (t0, t1] to within the event tolerance: Illinois
    /// iterations, each on an exact Merson sub-step from (t0, y0); returns the right end of the
    /// final bracket (the event has happened there).
    fn locate(
        &mut self,
        kind: StateEvent,
        t0: f64,
        y0: &[f64],
        t1: f64,
        g0: f64,
        g1: f64,
    ) -> Result<f64, Failure> {
        let tol = self.model.sim.event_time_tol_s;
        let mut br = Bracket::new(t0, g0, t1, g1);
        let mut yc = vec![0.0; y0.len()];
        let mut err = vec![0.0; y0.len()];
        let mut dy = vec![0.0; y0.len()];
        for iter in 0..200 {
            if br.tb - br.ta <= tol {
                break;
            }
            let tc = br.trial(iter, tol);
            if self.integrator == IntegratorChoice::Merson {
                self.step(t0, y0, tc - t0, &mut yc, &mut err)?;
            } else {
                self.sub_step(t0, y0, tc)?;
                yc.copy_from_slice(&self.sub_y);
            }
            let ec = if kind == StateEvent::PayoutStart {
                self.eval(tc, &yc, &mut dy)?
            } else {
                Evaluation::default()
            };
            let gc = event_function(self.model, &self.state, kind, tc, &yc, &ec);
            br.update(tc, gc);
        }
        let (ta, tb) = (br.ta, br.tb);
        if tb - ta > tol {
            return Err(Failure::new(
                FailKind::EventLocation,
                ta,
                format!(
                    "event {} not located to {tol:e} s within [{ta:.12}, {tb:.12}] s",
                    kind.name()
                ),
            ));
        }
        Ok(tb)
    }

    /// Tsitouras: locates the zero of event `kind` in (t0, t1] on the step's dense output
    /// (Illinois, no sub-steps), then makes it exact: sub-steps from (t0, y0) until the exact
    /// trajectory has g ≥ 0 with its root (by the bracket's slope) within the tolerance below.
    /// The interpolant alone is not enough: its error moved the container's exhaustion off
    /// the 60th split it coincides with (issue 10). Falls back to [`Self::locate`].
    fn locate_dense(
        &mut self,
        kind: StateEvent,
        t0: f64,
        y0: &[f64],
        t1: f64,
        g0: f64,
        g1: f64,
    ) -> Result<f64, Failure> {
        let tol = self.model.sim.event_time_tol_s;
        let mut yc = std::mem::take(&mut self.scratch_y);
        let mut dy = std::mem::take(&mut self.scratch_dy);
        yc.resize(y0.len(), 0.0);
        dy.resize(y0.len(), 0.0);
        let found = self.locate_on_dense(kind, t0, y0, t1, g0, g1, &mut yc, &mut dy);
        (self.scratch_y, self.scratch_dy) = (yc, dy);
        let (ta, ga, tb, gb) = found?;
        let slope = if gb > ga && tb > ta {
            (gb - ga) / (tb - ta)
        } else {
            (g1 - g0) / (t1 - t0)
        };
        let mut tc = tb;
        for _ in 0..6 {
            self.sub_step(t0, y0, tc)?;
            let gc = self.exact_g(kind, tc)?;
            if gc >= 0.0 && gc <= slope * tol {
                return Ok(tc);
            }
            // the root by the slope, aimed a quarter tolerance past it (g ≥ 0 there)
            let next = (tc - gc / slope + 0.25 * tol).min(t1);
            if next.partial_cmp(&t0) != Some(std::cmp::Ordering::Greater) || next == tc {
                break;
            }
            tc = next;
        }
        self.locate(kind, t0, y0, t1, g0, g1)
    }

    /// Illinois on the dense output of the step in `self.ts`: the final bracket [ta, tb] with
    /// g(ta) < 0 ≤ g(tb), width ≤ the event tolerance.
    #[allow(clippy::too_many_arguments)]
    fn locate_on_dense(
        &mut self,
        kind: StateEvent,
        t0: f64,
        y0: &[f64],
        t1: f64,
        g0: f64,
        g1: f64,
        yc: &mut [f64],
        dy: &mut [f64],
    ) -> Result<(f64, f64, f64, f64), Failure> {
        let tol = self.model.sim.event_time_tol_s;
        let mut br = Bracket::new(t0, g0, t1, g1);
        for iter in 0..200 {
            if br.tb - br.ta <= tol {
                break;
            }
            let tc = br.trial(iter, tol);
            tsit5_dense(&self.ts, y0, tc, yc);
            State::project_links(yc, self.state.modes.rigid_links());
            let ec = if kind == StateEvent::PayoutStart {
                self.eval(tc, yc, dy)?
            } else {
                Evaluation::default()
            };
            let gc = event_function(self.model, &self.state, kind, tc, yc, &ec);
            br.update(tc, gc);
        }
        Ok((br.ta, br.ga, br.tb, br.gb))
    }

    /// The event function on the last exact sub-step's state (`self.sub_y` at tc).
    fn exact_g(&mut self, kind: StateEvent, tc: f64) -> Result<f64, Failure> {
        let y = std::mem::take(&mut self.sub_y);
        let mut dy = std::mem::take(&mut self.scratch_dy);
        dy.resize(y.len(), 0.0);
        let ec = if kind == StateEvent::PayoutStart {
            self.eval(tc, &y, &mut dy)
        } else {
            Ok(Evaluation::default())
        };
        let g = ec.map(|ec| event_function(self.model, &self.state, kind, tc, &y, &ec));
        (self.sub_y, self.scratch_dy) = (y, dy);
        g
    }

    /// The driver: [`Sim::start`], then passes of [`Sim::trial_step`], [`Sim::scan_events`]
    /// (each crossing placed by [`Sim::locate`]), [`Sim::step_to_event`],
    /// [`Sim::record_samples`], [`Sim::accept`], [`Sim::apply_events`] (with
    /// [`Sim::decide_payout`] and [`Sim::after_events`]) and [`Sim::next_step_size`] until
    /// t_end. shaders/simulate.wgsl runs the same stages as
    /// phases of the same names (`P_START`, `P_TRIAL_STEP`, …), so the two read side by side.
    fn run(&mut self) -> Result<(), Failure> {
        self.start()?;
        let mut pass = Pass::default();
        while self.state.t < self.model.sim.t_end_s {
            if self.trial_step(&mut pass)? == Trial::Rejected {
                continue;
            }
            self.scan_events(&mut pass)?;
            self.step_to_event(&mut pass)?;
            // f0 is lent out while the samples are recorded (they do not read it)
            let f0 = std::mem::take(&mut self.f0);
            let dense = self.integrator == IntegratorChoice::Tsit5;
            let recorded = self
                .record_samples(pass.t, &pass.y, &f0, pass.t1, &pass.y1, &pass.f1, dense)
                .and_then(|()| self.locate_extremes(&pass, &f0, dense));
            self.f0 = f0;
            recorded?;
            self.accept(&pass)?;
            self.apply_events(&pass)?;
            self.next_step_size(&pass);
        }
        Ok(())
    }

    /// Before the first step: disconnections scheduled at t = 0, the payout decision at t = 0,
    /// the first derivative and the samples at t ≤ 0.
    fn start(&mut self) -> Result<(), Failure> {
        let model = self.model;
        let sim = &model.sim;
        // disconnections scheduled at t = 0 happen before anything moves
        if model.disconnect_c == Some(0.0) {
            disconnect_c(model, &mut self.state);
            self.rec
                .event(0.0, EventKind::DisconnectC, &self.state, 0.0);
        }
        if model.disconnect_p == Some(0.0) {
            disconnect_p(&mut self.state);
            self.rec
                .event(0.0, EventKind::DisconnectP, &self.state, 0.0);
        }
        // payout decision at t = 0
        if let PayoutChange::Started = decide_payout(model, &mut self.state, &mut self.ws, false)
            .map_err(|s| {
                Failure::new(
                    FailKind::Singular,
                    0.0,
                    format!("singular configuration at t = 0: {}", s.0),
                )
            })?
        {
            self.payout_start = Some(0.0);
            self.rec.event(
                0.0,
                EventKind::PayoutStart,
                &self.state,
                model.tension_limit,
            );
        }
        let mut f0 = vec![0.0; self.state.y.len()];
        let y = self.state.y.clone();
        self.e0 = self.eval(0.0, &y, &mut f0)?;
        self.note_values0();
        let recorded = self.record_samples(-1.0, &y, &f0, 0.0, &y, &f0, false);
        self.f0 = f0;
        recorded?;
        self.h = sim.initial_step_s.min(sim.max_step_s);
        Ok(())
    }

    /// A trial step from the current state (t, y) to t1, landing on the next breakpoint (or
    /// t_end) when it is within reach, with its error norm and the evaluation at t1; an
    /// inaccurate or singular trial step is rejected with a smaller h.
    fn trial_step(&mut self, pass: &mut Pass) -> Result<Trial, Failure> {
        let model = self.model;
        let sim = &model.sim;
        let t = self.state.t;
        if self.steps + self.rejected >= sim.max_steps {
            return Err(Failure::new(
                FailKind::StepLimit,
                t,
                format!(
                    "step limit simulation.max_steps = {} reached",
                    sim.max_steps
                ),
            ));
        }
        pass.t = t;
        self.counters.log.clear();
        pass.y.clear();
        pass.y.extend_from_slice(&self.state.y);
        let n = pass.y.len();
        pass.y1.resize(n, 0.0);
        pass.err.resize(n, 0.0);
        pass.f1.resize(n, 0.0);
        pass.t_stop = model
            .breakpoints
            .iter()
            .copied()
            .find(|&b| b > t)
            .unwrap_or(sim.t_end_s)
            .min(sim.t_end_s);
        let t_stop = pass.t_stop;
        pass.h_try = self.h.min(sim.max_step_s);
        pass.landing = t + pass.h_try >= t_stop - 1e-12 * (1.0 + t_stop.abs());
        if pass.landing {
            pass.h_try = t_stop - t;
            self.stage_cap = t_stop - t_stop.abs() * 4.0 * f64::EPSILON;
        }
        let h_try = pass.h_try;
        // a trial step whose stages hit a singular configuration is rejected like an
        // inaccurate one; the run fails only if the step size underflows
        let trial = self.step(t, &pass.y, h_try, &mut pass.y1, &mut pass.err);
        self.stage_cap = f64::INFINITY;
        // both integrators take the max norm, so that rtol bounds each component alike
        // (docs/scenario.md)
        (pass.drift, pass.en) = match trial {
            Ok(d) => (
                d,
                error_norm(&pass.err, &pass.y, &pass.y1, sim.rtol, sim.atol),
            ),
            Err(reason) if h_try * 0.25 < sim.min_step_s => return Err(reason),
            Err(_) => (0.0, f64::NAN),
        };
        let en = pass.en;
        if en.is_nan() || en > 1.0 {
            self.rejected += 1;
            self.h = if en.is_nan() {
                h_try * 0.25
            } else {
                h_try * step_factor(en)
            };
            if self.h < sim.min_step_s {
                return Err(Failure::new(
                    FailKind::StepUnderflow,
                    t,
                    format!("step size underflow at t = {t:.9} s (h = {:e} s)", self.h),
                ));
            }
            return Ok(Trial::Rejected);
        }
        pass.t1 = if pass.landing { t_stop } else { t + h_try };
        // Tsitouras' last stage is f(t1, y1) (FSAL), except on a breakpoint, where the
        // stages saw the piece left of it and the next step needs the right one
        let fsal = self.integrator == IntegratorChoice::Tsit5 && !pass.landing;
        if fsal {
            pass.f1.copy_from_slice(self.ts.last());
        }
        let evaluated = if fsal {
            Ok(self.last_eval)
        } else {
            self.eval(pass.t1, &pass.y1, &mut pass.f1)
        };
        pass.e1 = match evaluated {
            Ok(e) => e,
            Err(reason) => {
                self.rejected += 1;
                self.h = h_try * 0.25;
                if self.h < sim.min_step_s {
                    return Err(reason);
                }
                return Ok(Trial::Rejected);
            }
        };
        // the workspace holds the evaluation at (t1, y1) (FSAL's k7, or the one just made)
        values_of(
            model,
            &self.state.modes,
            pass.t1,
            &pass.e1,
            &self.ws,
            &mut pass.values1,
        );
        Ok(Trial::Accepted)
    }

    /// The state events whose event function crosses zero upwards in (t, t1], each located
    /// by [`Sim::locate`].
    fn scan_events(&mut self, pass: &mut Pass) -> Result<(), Failure> {
        let model = self.model;
        pass.fired.clear();
        for kind in StateEvent::ALL {
            if !is_active(model, &self.state, kind) {
                continue;
            }
            let g0 = event_function(model, &self.state, kind, pass.t, &pass.y, &self.e0);
            let g1 = event_function(model, &self.state, kind, pass.t1, &pass.y1, &pass.e1);
            if g0 < 0.0 && g1 >= 0.0 {
                let (t, t1) = (pass.t, pass.t1);
                let tk = match self.integrator {
                    IntegratorChoice::Merson => self.locate(kind, t, &pass.y, t1, g0, g1)?,
                    IntegratorChoice::Tsit5 => self.locate_dense(kind, t, &pass.y, t1, g0, g1)?,
                };
                pass.fired.push((kind, tk));
            }
        }
        Ok(())
    }

    /// The step shortened to the earliest located event, if one fired before t1 (exact
    /// sub-step from the step's start, new evaluation at the event).
    fn step_to_event(&mut self, pass: &mut Pass) -> Result<(), Failure> {
        pass.at_breakpoint = pass.landing;
        if let Some(t_star) = pass.fired.iter().map(|f| f.1).reduce(f64::min) {
            if t_star < pass.t1 {
                (pass.drift, pass.e1) = self.step_onto(
                    pass.t,
                    &pass.y,
                    t_star,
                    &mut pass.y1,
                    &mut pass.err,
                    &mut pass.f1,
                )?;
                pass.t1 = t_star;
                pass.at_breakpoint = false;
                // the workspace holds the evaluation at the event (step_onto's last)
                values_of(
                    self.model,
                    &self.state.modes,
                    t_star,
                    &pass.e1,
                    &self.ws,
                    &mut pass.values1,
                );
            }
        }
        Ok(())
    }

    /// The step is taken: the rod-drift health check, the state moves to (t1, y1), then the
    /// other health checks on the evaluation at t1. (Maxima are taken on the output grid and
    /// at events, as issue 3 specifies, so that they do not depend on where the accepted
    /// steps fell.)
    fn accept(&mut self, pass: &Pass) -> Result<(), Failure> {
        let sim = &self.model.sim;
        let (drift, t1) = (pass.drift, pass.t1);
        self.steps += 1;
        self.max_rod_drift = self.max_rod_drift.max(drift);
        let rod_limit = ROD_DRIFT_LIMIT.max(sim.rtol);
        if drift > rod_limit {
            return Err(Failure::new(
                FailKind::RodDrift,
                t1,
                format!(
                    "health check: rod-length drift {drift:.3e} in one step at t = {t1:.9} s (limit {rod_limit:e})"
                ),
            ));
        }
        if self.state.modes.line.is_some() {
            // slack is a state of the elastic line, not a failure: counted per link
            self.rec
                .observe_slack(self.model, &self.state, t1 - pass.t, t1, &pass.y1);
        }
        self.state.t = t1;
        self.state.y.copy_from_slice(&pass.y1);
        self.f0.copy_from_slice(&pass.f1);
        self.e0 = pass.e1;
        self.values0.clone_from(&pass.values1);
        self.health(&pass.e1)?;
        if let Some(pb) = &self.progress {
            pb.set_position((t1 * 1000.0) as u64);
        }
        Ok(())
    }

    /// The step size of the next pass from this pass's error norm.
    fn next_step_size(&mut self, pass: &Pass) {
        let sim = &self.model.sim;
        let h_next = (pass.h_try * step_factor(pass.en)).max(sim.min_step_s);
        // a step shortened to land on a breakpoint says nothing about the step size after it
        self.h = if pass.landing {
            h_next.max(self.h.min(sim.max_step_s))
        } else {
            h_next
        };
        if let Some(line) = &self.state.modes.line {
            // the elastic line's explicit scheme: one step is at most its stable step
            self.h = self.h.min(line.stable_step_s);
        }
    }

    fn health(&mut self, e: &Evaluation) -> Result<(), Failure> {
        let model = self.model;
        if self.state.y.iter().any(|v| !v.is_finite()) {
            return Err(Failure::new(
                FailKind::NonFinite,
                self.state.t,
                format!("non-finite state at t = {:.9} s", self.state.t),
            ));
        }
        if e.release_speed < 0.0 {
            self.negative_v_steps += 1;
        }
        if model.tip == TipMode::Track && self.state.modes.p_connected {
            self.max_tip_drift = self.max_tip_drift.max(e.tip_drift);
            self.state.modes.tip_hint = e.tip_param;
            if e.tip_drift > model.sim.max_tip_drift_m {
                return Err(Failure::new(
                    FailKind::TipDrift,
                    self.state.t,
                    format!(
                        "health check: the tip left TP by {:.3e} m at t = {:.9} s (limit simulation.max_tip_drift_m = {:e})",
                        e.tip_drift, self.state.t, model.sim.max_tip_drift_m
                    ),
                ));
            }
        }
        Ok(())
    }

    /// The discrete events at the accepted step's end t: the located state events due at t,
    /// the disconnections scheduled at a breakpoint t, and the level check; then the payout
    /// decision, the rows before and after, and the new derivative at t. Nothing when none is
    /// due.
    fn apply_events(&mut self, pass: &Pass) -> Result<(), Failure> {
        let model = self.model;
        let t = self.state.t;
        let tol = model.sim.event_time_tol_s;
        let mut due: Vec<StateEvent> = pass
            .fired
            .iter()
            .filter(|f| f.1 <= t + tol)
            .map(|f| f.0)
            .collect();
        due.sort();
        // the disconnections scheduled at this breakpoint
        let mut time_events: Vec<EventKind> = vec![];
        if pass.at_breakpoint {
            if model.disconnect_c == Some(t) && self.state.modes.c_mode != CMode::Disconnected {
                time_events.push(EventKind::DisconnectC);
            }
            if model.disconnect_p == Some(t) && self.state.modes.p_connected {
                time_events.push(EventKind::DisconnectP);
            }
        }
        // level check: holding while the tension at Ĉ is above T̄ (a crossing that the
        // edge-triggered event missed by rounding, or a jump at an event) decides now
        let above = self.state.modes.c_mode == CMode::Holding
            && self.e0.tension_c > model.tension_limit * (1.0 + 1e-9)
            && self.state.payout_c() < model.container;
        if due.is_empty() && time_events.is_empty() && !above {
            return Ok(());
        }
        let names: Vec<&str> = due
            .iter()
            .map(|k| k.name())
            .chain(time_events.iter().map(|k| k.name()))
            .collect();
        let label = if names.is_empty() {
            "payout_check".to_string()
        } else {
            names.join("+")
        };
        self.record_now(&format!("before:{label}"))?;
        let fail = |e: EventError| match e {
            EventError::Capacity(c) => Failure::new(
                FailKind::LinkCapacity,
                t,
                format!("link capacity exceeded at t = {t:.9} s (simulation.max_links = {c})"),
            ),
            EventError::Singular(s) => Failure::new(
                FailKind::Singular,
                t,
                format!("singular configuration at t = {t:.9} s: {s}"),
            ),
        };
        for &kind in &time_events {
            if kind == EventKind::DisconnectC {
                disconnect_c(model, &mut self.state);
            } else {
                disconnect_p(&mut self.state);
            }
            self.rec.event(t, kind, &self.state, self.e0.tension_c);
        }
        let mut split_done = false;
        for &kind in &due {
            // only what is applied is recorded (a release due at the instant of disconnection
            // from P, say, is not)
            let applied = match kind {
                StateEvent::ReleaseP if is_active(model, &self.state, kind) => {
                    release_p(model, &mut self.state, &mut self.ws).map_err(fail)?;
                    true
                }
                StateEvent::SplitC if self.state.modes.c_mode == CMode::Paying => {
                    split_c(model, &mut self.state).map_err(fail)?;
                    split_done = true;
                    true
                }
                StateEvent::ContainerEmpty if self.state.modes.c_mode == CMode::Paying => {
                    // exhaustion coinciding with a split: split first, then arrest, even when
                    // the two roots fall apart (each located split overshoots by ≤ L̇·tol, which
                    // the payout counts: ~1e−9 m per split), up to a micrometre of cable
                    let due_split = self.state.y[0]
                        >= self.state.modes.links[0].length + model.split_length - SPLIT_SLACK_M;
                    if !split_done && due_split {
                        split_c(model, &mut self.state).map_err(fail)?;
                        self.rec
                            .event(t, EventKind::SplitC, &self.state, self.e0.tension_c);
                    }
                    let a = container_empty(model, &mut self.state, &mut self.ws).map_err(fail)?;
                    if self.state.modes.line.is_some() {
                        // the line's explicit scheme takes the one-step path (Merson's: exact
                        // sub-steps to locate events, no FSAL) from here on
                        self.integrator = IntegratorChoice::Merson;
                    }
                    self.container_empty_at = Some(t);
                    self.arrest_impulse += a.impulse_c;
                    self.arrest_loss += a.dissipated;
                    true
                }
                // PayoutStop / PayoutStart: recorded by the payout decision below
                _ => false,
            };
            if applied {
                self.rec
                    .event(t, kind.kind(), &self.state, self.e0.tension_c);
            }
        }
        self.decide_payout(due.contains(&StateEvent::PayoutStart))?;
        self.after_events(&label)
    }

    /// The "after" row of the events at t and, as the state changed size or mode, the new
    /// derivative at t.
    fn after_events(&mut self, label: &str) -> Result<(), Failure> {
        let t = self.state.t;
        self.record_now(&format!("after:{label}"))?;
        let y = self.state.y.clone();
        let mut f0 = vec![0.0; y.len()];
        self.e0 = self.eval(t, &y, &mut f0)?;
        self.f0 = f0;
        self.note_values0();
        Ok(())
    }

    /// The observed values at the current state from the evaluation just made there
    /// (`self.e0`, whose kinematics and tensions are in the workspace).
    fn note_values0(&mut self) {
        let (model, modes, t) = (self.model, &self.state.modes, self.state.t);
        values_of(model, modes, t, &self.e0, &self.ws, &mut self.values0);
    }

    /// The extremes of the step just taken, (pass.t, pass.t1]: its end observed (exact), and
    /// every interior extremum that the step's evaluations suggest and that would change a
    /// recorded number located on the step's interpolant (Merson's cubic Hermite from
    /// (y, f0) to (y1, f1), or Tsitouras' dense output: `dense`), each probe one evaluation
    /// ([`crate::extremes`]).
    fn locate_extremes(&mut self, pass: &Pass, f0: &[f64], dense: bool) -> Result<(), Failure> {
        if self.sampled_extremes {
            return Ok(());
        }
        let n = self.state.modes.n_links();
        self.rec
            .observe_values(&self.state.modes, pass.t1, &pass.values1);
        let sim = &self.model.sim;
        let (rtol, atol, time_tol) = (sim.rtol, sim.atol, sim.event_time_tol_s);
        let tension_scale = self.model.tension_limit.abs();
        // a tolerance in the quantity's own units: rtol of its size at the step's ends
        // (tensions: at least of T̄), as the integration resolves it
        let (v0, v1) = (&self.values0, &pass.values1);
        let value_tol = |i: usize| {
            let ends = v0[i].abs().max(v1[i].abs());
            let scale = if i <= n {
                ends.max(tension_scale)
            } else {
                ends
            };
            rtol * scale + atol
        };
        let mut cands = std::mem::take(&mut self.candidates);
        {
            let (rec, modes) = (&self.rec, &self.state.modes);
            candidates(
                n,
                (pass.t, v0),
                (pass.t1, v1),
                &self.counters.log,
                |i, s| rec.running(modes, i, s),
                value_tol,
                &mut cands,
            );
        }
        if cands.is_empty() {
            self.candidates = cands;
            return Ok(());
        }
        let tols: Vec<f64> = cands.iter().map(|c| value_tol(c.index)).collect();
        let mut pts = StepPoints::new(pass.t, &self.values0, pass.t1, &pass.values1);
        let (mut y, mut dy) = (vec![0.0; pass.y.len()], vec![0.0; pass.y.len()]);
        self.counters.logging = false;
        let mut budget = MAX_PROBES_PER_STEP;
        let mut result = Ok(());
        for (c, &value_tol) in cands.iter().zip(&tols) {
            if budget == 0 {
                break;
            }
            let mut probe = |tp: f64| -> Result<Vec<f64>, Failure> {
                if dense {
                    tsit5_dense(&self.ts, &pass.y, tp, &mut y);
                } else if self.state.modes.line.is_some() {
                    explicit_dense(pass.t, &pass.y, pass.t1, &pass.y1, tp, &mut y);
                } else {
                    hermite(pass.t, &pass.y, f0, pass.t1, &pass.y1, &pass.f1, tp, &mut y);
                }
                State::project_links(&mut y, self.state.modes.rigid_links());
                let e = self.eval(tp, &y, &mut dy)?;
                self.counters.extreme_probes += 1;
                let mut v = Vec::with_capacity(n + crate::extremes::EXTRA_VALUES);
                values_of(self.model, &self.state.modes, tp, &e, &self.ws, &mut v);
                self.rec.observe_values(&self.state.modes, tp, &v);
                Ok(v)
            };
            let max = MAX_PROBES_PER_CANDIDATE.min(budget);
            match locate(c, &mut pts, &mut probe, value_tol, time_tol, max) {
                Ok(used) => budget -= used,
                Err(f) => {
                    result = Err(f);
                    break;
                }
            }
        }
        self.counters.logging = !self.sampled_extremes;
        self.candidates = cands;
        result
    }

    /// The payout decision after the events at t (`crossing`: the payout-start crossing was
    /// just located), recorded when it changes the mode.
    fn decide_payout(&mut self, crossing: bool) -> Result<(), Failure> {
        let model = self.model;
        let t = self.state.t;
        match decide_payout(model, &mut self.state, &mut self.ws, crossing).map_err(|s| {
            Failure::new(
                FailKind::Singular,
                t,
                format!("singular configuration at t = {t:.9} s: {}", s.0),
            )
        })? {
            PayoutChange::Started => {
                self.payout_start.get_or_insert(t);
                self.rec
                    .event(t, EventKind::PayoutStart, &self.state, model.tension_limit);
            }
            PayoutChange::Stopped => {
                self.rec
                    .event(t, EventKind::PayoutFreeze, &self.state, self.e0.tension_c)
            }
            PayoutChange::None => {}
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

#[cfg(test)]
mod tests {
    use super::{Bracket, LOCATE_MARGIN};

    /// Illinois on g over (ta, tb] until the bracket is ≤ tol, as `Sim::locate` runs it:
    /// (right end, iterations).
    fn illinois(g: impl Fn(f64) -> f64, ta: f64, tb: f64, tol: f64) -> (f64, usize) {
        let mut br = Bracket::new(ta, g(ta), tb, g(tb));
        let mut iters = 0;
        while br.tb - br.ta > tol && iters < 200 {
            let tc = br.trial(iters, tol);
            br.update(tc, g(tc));
            iters += 1;
        }
        assert!(br.tb - br.ta <= tol, "bracket [{}, {}]", br.ta, br.tb);
        (br.tb, iters)
    }

    /// A secant that lands on the root exactly (a linear g: the first secant is exact,
    /// g(tc) = 0) closes the bracket with one more trial. Without the margin (the old rule)
    /// every later secant fell on tb and bisection took 29 iterations from a unit bracket to
    /// 1e−9.
    #[test]
    fn a_secant_on_the_root_closes_the_bracket_at_once() {
        let tol = 1e-9;
        let (t, iters) = illinois(|t| t - 0.25, 0.0, 1.0, tol);
        // the root is in the final bracket, whose right end is returned: within the margin
        // of it (the trial past a root on which a secant landed)
        assert!(t >= 0.25 && t - 0.25 <= LOCATE_MARGIN * tol, "t = {t}");
        assert!(iters <= 2, "{iters} iterations");
    }

    /// A root at rounding distance from the right end (g(tb) is a last-bit value) is found
    /// as fast: the trial a margin to the left of tb decides.
    #[test]
    fn a_root_at_the_bracket_end_takes_two_trials() {
        let tol = 1e-9;
        let root = 1.0 - 1e-16;
        let (t, iters) = illinois(|t| (t - root) * 3.0, 0.0, 1.0, tol);
        assert!(t >= root && t - root <= LOCATE_MARGIN * tol, "t = {t}");
        assert!(iters <= 3, "{iters} iterations");
    }

    /// A smooth nonlinear g still converges superlinearly (the margin only acts near the
    /// ends): the root of t³ + t − 1 on (0, 1], ≈ 0.6823278, within the tolerance.
    #[test]
    fn a_nonlinear_root_is_located_within_the_tolerance() {
        let tol = 1e-9;
        let root = 0.682_327_803_828_019_3; // real root of t³ + t − 1 (Cardano)
        let (t, iters) = illinois(|t| t * t * t + t - 1.0, 0.0, 1.0, tol);
        assert!(t >= root - 1e-15 && t - root <= tol, "t = {t}");
        assert!(iters <= 12, "{iters} iterations");
    }
}
