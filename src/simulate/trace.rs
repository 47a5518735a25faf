//! The phase trace: the driver's record at the entry of every phase it runs, the same on
//! both backends (shaders/simulate.wgsl `trace_phase` writes it from the kernel's driver), so
//! that a test can compare the two machines phase by phase, not only their final outputs, and
//! a disagreement shows the first phase where they part.
//!
//! A record holds what a phase reads: the state's scalars (time, the step size carried
//! between passes, the counts, the discrete state), and the pass in progress (the trial step,
//! its error norm and drift, the scan's cursor, the located and due events, the evaluation at
//! t1). The pass fields are those of the [`DriverState`]: meaningful from the trial step on,
//! within one pass.

use crate::events::{EventKind, StateEvent};
use crate::state::CMode;

use super::phase::{DriverState, Phase};
use super::Sim;

/// The driver at the entry of one phase.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseRecord {
    pub phase: Phase,
    /// The state: its time, the step size the next trial step starts from (`Sim::h`), the
    /// accepted and rejected steps so far, the links, C's mode, the committed payout, the
    /// event rows written so far.
    pub t: f64,
    pub h: f64,
    pub steps: u64,
    pub rejected: u64,
    pub n_links: usize,
    pub c_mode: CMode,
    pub payout_committed_m: f64,
    pub events: usize,
    /// The pass ([`DriverState`]): the trial step from t to t1, its size, whether it lands on
    /// t_stop, its error norm, the drift of the step taken.
    pub t1: f64,
    pub h_try: f64,
    pub t_stop: f64,
    pub landing: bool,
    pub en: f64,
    pub drift: f64,
    /// The scan's cursor (an index of [`StateEvent::ALL`]).
    pub kind: usize,
    /// The located time of each state event located on the step (by [`StateEvent::ALL`]).
    pub fired: [Option<f64>; StateEvent::ALL.len()],
    /// Bit k: `StateEvent::ALL[k]` is due at t1; the scheduled disconnections due (bit 0 C,
    /// bit 1 P); the step ends on a breakpoint.
    pub due: u32,
    pub time_events: u32,
    pub at_breakpoint: bool,
    /// The tension at Ĉ of the evaluation at (t1, y1).
    pub e1_tension_c_n: f64,
}

/// The bits of the scheduled disconnections in [`PhaseRecord::time_events`].
pub fn time_event_bits(kinds: &[EventKind]) -> u32 {
    kinds
        .iter()
        .map(|k| match k {
            EventKind::DisconnectC => 1,
            EventKind::DisconnectP => 2,
            _ => 0,
        })
        .fold(0, |a, b| a | b)
}

fn event_index(e: StateEvent) -> usize {
    StateEvent::ALL
        .iter()
        .position(|&k| k == e)
        .expect("every state event is in StateEvent::ALL")
}

impl Sim<'_> {
    /// The record of `dr` entering `dr.phase`.
    pub(super) fn phase_record(&self, dr: &DriverState) -> PhaseRecord {
        let mut fired = [None; StateEvent::ALL.len()];
        for &(e, t) in &dr.fired {
            fired[event_index(e)] = Some(t);
        }
        PhaseRecord {
            phase: dr.phase,
            t: self.state.t,
            h: self.h,
            steps: self.steps,
            rejected: self.rejected,
            n_links: self.state.modes.n_links(),
            c_mode: self.state.modes.c_mode,
            payout_committed_m: self.state.modes.payout_committed,
            events: self.rec.run.events.len(),
            t1: dr.t1,
            h_try: dr.h_try,
            t_stop: dr.t_stop,
            landing: dr.landing,
            en: dr.en,
            drift: dr.drift,
            kind: dr.kind,
            fired,
            due: dr
                .due
                .iter()
                .map(|&e| 1 << event_index(e))
                .fold(0, |a, b| a | b),
            time_events: time_event_bits(&dr.time_events),
            at_breakpoint: dr.at_breakpoint,
            e1_tension_c_n: dr.e1.tension_c,
        }
    }
}
