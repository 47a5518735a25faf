//! The driver's phases and the state it carries between them.
//!
//! One pass of the step loop is [`Phase::TrialStep`] (rejected: again, with a smaller step),
//! [`Phase::ScanEvents`] (each crossing placed by [`Phase::Locate`] or [`Phase::LocateDense`]),
//! [`Phase::StepToEvent`], [`Phase::RecordSamples`], [`Phase::LocateExtremes`],
//! [`Phase::Accept`], [`Phase::ApplyEvents`] (with [`Phase::DecidePayout`] and
//! [`Phase::AfterEvents`] when an event is due) and [`Phase::NextStepSize`]; [`Phase::Start`]
//! comes before the first pass and [`Phase::Done`] after the last (t = t_end).
//!
//! shaders/simulate.wgsl's `advance` runs the same phases: the phase `Sim::x` is the kernel's
//! function `sim_x`, run by its `case P_X` (the codes generated from [`Phase::ALL`] by
//! `backend::gpu::codes`). Because the kernel has one evaluate() call site, a kernel phase that
//! needs an evaluation returns to it and continues in a phase `P_X_GOT` (`P_X_DONE`: after an
//! integrator step it started), named after the phase it continues.

use crate::dynamics::Evaluation;
use crate::events::{EventKind, StateEvent};
use crate::failure::Failure;

use super::Sim;

/// The driver's phases, in the order one pass runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// [`Sim::start`]: before the first step.
    Start,
    /// [`Sim::trial_step`]: a trial step with its error norm; rejected or accepted.
    TrialStep,
    /// [`Sim::scan_events`]: the next state event crossing zero upwards on the step.
    ScanEvents,
    /// [`Sim::locate`]: Merson: the crossing located by Illinois on exact sub-steps.
    Locate,
    /// [`Sim::locate_dense`]: Tsitouras: the crossing located on the dense output, then made
    /// exact by sub-steps.
    LocateDense,
    /// [`Sim::step_to_event`]: the step shortened to the earliest located event.
    StepToEvent,
    /// [`Sim::record_samples`]: the output-grid samples on the step.
    RecordSamples,
    /// [`Sim::locate_extremes`]: the interior extremes of the step's recorded numbers.
    LocateExtremes,
    /// [`Sim::accept`]: the step is taken; health checks.
    Accept,
    /// [`Sim::apply_events`]: the discrete events due at the step's end.
    ApplyEvents,
    /// [`Sim::decide_payout`]: the payout decision after the events.
    DecidePayout,
    /// [`Sim::after_events`]: the "after" row and the new derivative.
    AfterEvents,
    /// [`Sim::next_step_size`]: the step size of the next pass.
    NextStepSize,
    /// t = t_end: nothing more to run.
    Done,
}

impl Phase {
    /// Every phase, in declaration order (the kernel's codes `P_*` are their indices).
    pub const ALL: [Phase; 14] = [
        Phase::Start,
        Phase::TrialStep,
        Phase::ScanEvents,
        Phase::Locate,
        Phase::LocateDense,
        Phase::StepToEvent,
        Phase::RecordSamples,
        Phase::LocateExtremes,
        Phase::Accept,
        Phase::ApplyEvents,
        Phase::DecidePayout,
        Phase::AfterEvents,
        Phase::NextStepSize,
        Phase::Done,
    ];

    /// The name of the `Sim` method that runs this phase (the kernel's function is `sim_`
    /// followed by it, its code `P_` followed by it in capitals).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Start => "start",
            Phase::TrialStep => "trial_step",
            Phase::ScanEvents => "scan_events",
            Phase::Locate => "locate",
            Phase::LocateDense => "locate_dense",
            Phase::StepToEvent => "step_to_event",
            Phase::RecordSamples => "record_samples",
            Phase::LocateExtremes => "locate_extremes",
            Phase::Accept => "accept",
            Phase::ApplyEvents => "apply_events",
            Phase::DecidePayout => "decide_payout",
            Phase::AfterEvents => "after_events",
            Phase::NextStepSize => "next_step_size",
            Phase::Done => "done",
        }
    }
}

/// Everything the driver carries from one phase to the next: the phase to run and the pass
/// in progress, the trial step from (t, y) to t1 and what the phases after it found
/// (shaders/simulate.wgsl `DriverState`). Its buffers are kept between passes, so a pass
/// allocates nothing state-sized.
pub(super) struct DriverState {
    pub phase: Phase,
    pub t: f64,
    /// The next breakpoint (or t_end) after t.
    pub t_stop: f64,
    pub h_try: f64,
    /// The trial step was shortened (or lengthened) to land on t_stop.
    pub landing: bool,
    pub t1: f64,
    /// Error norm of the trial step.
    pub en: f64,
    /// Rod-length drift of the step taken (projection's size).
    pub drift: f64,
    /// Evaluation at (t1, y1), and its observed values ([`crate::recorder::values_of`]).
    pub e1: Evaluation,
    pub values1: Vec<f64>,
    /// [`Sim::scan_events`]' cursor: the index in [`StateEvent::ALL`] of the next event to
    /// scan; while one is located, the one being located.
    pub kind: usize,
    /// The event function of the crossing being located at t and t1.
    pub g0: f64,
    pub g1: f64,
    /// The located state events: (kind, time).
    pub fired: Vec<(StateEvent, f64)>,
    /// The step ends on a breakpoint (so scheduled disconnections are due).
    pub at_breakpoint: bool,
    /// [`Sim::apply_events`]: the state events due at t1 (sorted), the scheduled
    /// disconnections, and the label of the event rows.
    pub due: Vec<StateEvent>,
    pub time_events: Vec<EventKind>,
    pub label: String,
    pub y: Vec<f64>,
    pub y1: Vec<f64>,
    pub err: Vec<f64>,
    pub f1: Vec<f64>,
}

impl Default for DriverState {
    fn default() -> Self {
        DriverState {
            phase: Phase::Start,
            t: 0.0,
            t_stop: 0.0,
            h_try: 0.0,
            landing: false,
            t1: 0.0,
            en: 0.0,
            drift: 0.0,
            e1: Evaluation::default(),
            values1: vec![],
            kind: 0,
            g0: 0.0,
            g1: 0.0,
            fired: vec![],
            at_breakpoint: false,
            due: vec![],
            time_events: vec![],
            label: String::new(),
            y: vec![],
            y1: vec![],
            err: vec![],
            f1: vec![],
        }
    }
}

impl Sim<'_> {
    /// Runs the phase `dr.phase`; returns the phase to run next.
    pub(super) fn advance(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        match dr.phase {
            Phase::Start => self.start(),
            Phase::TrialStep => self.trial_step(dr),
            Phase::ScanEvents => Ok(self.scan_events(dr)),
            Phase::Locate => self.locate(dr),
            Phase::LocateDense => self.locate_dense(dr),
            Phase::StepToEvent => self.step_to_event(dr),
            Phase::RecordSamples => self.record_samples(dr),
            Phase::LocateExtremes => self.locate_extremes(dr),
            Phase::Accept => self.accept(dr),
            Phase::ApplyEvents => self.apply_events(dr),
            Phase::DecidePayout => self.decide_payout(dr),
            Phase::AfterEvents => self.after_events(dr),
            Phase::NextStepSize => Ok(self.next_step_size(dr)),
            Phase::Done => Ok(Phase::Done),
        }
    }

    /// The phase that starts the next pass: a trial step while t < t_end.
    pub(super) fn next_pass(&self) -> Phase {
        if self.state.t < self.model.sim.t_end_s {
            Phase::TrialStep
        } else {
            Phase::Done
        }
    }
}
