//! The phases of the discrete events at an accepted step's end: which are due, their
//! application with the "before" row, the payout decision, the "after" row and the new
//! derivative.

use crate::events::{container_empty, decide_payout, disconnect_c, disconnect_p, is_active};
use crate::events::{release_p, split_c, EventError, EventKind, PayoutChange, StateEvent};
use crate::failure::{FailCause, Failure};
use crate::scenario::IntegratorChoice;
use crate::state::CMode;

use super::phase::{DriverState, Phase};
use super::{Sim, SPLIT_SLACK_M};

impl Sim<'_> {
    /// The discrete events at the accepted step's end t: the located state events due at t,
    /// the disconnections scheduled at a breakpoint t, and the level check. Nothing due: on
    /// to the next step size; else the "before" row, the events applied, and on to the payout
    /// decision and the "after" row.
    pub(super) fn apply_events(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let model = self.model;
        let t = self.state.t;
        let tol = model.sim.event_time_tol_s;
        let (due, time_events) = (&mut dr.due, &mut dr.time_events);
        due.clear();
        due.extend(dr.fired.iter().filter(|f| f.1 <= t + tol).map(|f| f.0));
        due.sort();
        // the disconnections scheduled at this breakpoint
        time_events.clear();
        if dr.at_breakpoint {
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
            return Ok(Phase::NextStepSize);
        }
        let names: Vec<&str> = due
            .iter()
            .map(|k| k.name())
            .chain(time_events.iter().map(|k| k.name()))
            .collect();
        dr.label = if names.is_empty() {
            "payout_check".to_string()
        } else {
            names.join("+")
        };
        self.record_now(&format!("before:{}", dr.label))?;
        let fail = |e: EventError| match e {
            EventError::Capacity(max_links) => FailCause::LinkCapacity { max_links }.at(t),
            EventError::Singular(s) => FailCause::Singular(s).at(t),
            EventError::ElasticInertia(m_eff_kg) => FailCause::ElasticInertia { m_eff_kg }.at(t),
        };
        for &kind in &dr.time_events {
            if kind == EventKind::DisconnectC {
                disconnect_c(model, &mut self.state);
            } else {
                disconnect_p(&mut self.state);
            }
            self.rec.event(t, kind, &self.state, self.e0.tension_c);
        }
        let mut split_done = false;
        for &kind in &dr.due {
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
        Ok(Phase::DecidePayout)
    }

    /// The "after" row of the events at t and, as the state changed size or mode, the new
    /// derivative at t.
    pub(super) fn after_events(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let t = self.state.t;
        self.record_now(&format!("after:{}", dr.label))?;
        let y = self.state.y.clone();
        let mut f0 = vec![0.0; y.len()];
        self.e0 = self.eval(t, &y, &mut f0)?;
        self.f0 = f0;
        self.note_values0();
        Ok(Phase::NextStepSize)
    }

    /// The payout decision after the events at t (with the payout-start crossing when it was
    /// just located), recorded when it changes the mode.
    pub(super) fn decide_payout(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let crossing = dr.due.contains(&StateEvent::PayoutStart);
        let model = self.model;
        let t = self.state.t;
        match decide_payout(model, &mut self.state, &mut self.ws, crossing)
            .map_err(|s| FailCause::Singular(s).at(t))?
        {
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
        Ok(Phase::AfterEvents)
    }
}
