//! The phases of one pass that are not event application or recording: the start, the trial
//! step and its error control, the scan for state events and their location, the step onto
//! the earliest event, the acceptance with its health checks, and the next step size.

use crate::dynamics::Evaluation;
use crate::events::{decide_payout, disconnect_c, disconnect_p, event_function, is_active};
use crate::events::{EventKind, PayoutChange, StateEvent};
use crate::failure::{FailCause, Failure};
use crate::integrate::{error_norm, step_factor};
use crate::model::TipMode;
use crate::recorder::values_of;
use crate::scenario::IntegratorChoice;

use super::phase::{DriverState, Phase};
use super::{Sim, ROD_DRIFT_LIMIT};

impl Sim<'_> {
    /// Before the first step: disconnections scheduled at t = 0, the payout decision at t = 0,
    /// the first derivative and the samples at t ≤ 0.
    pub(super) fn start(&mut self) -> Result<Phase, Failure> {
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
            .map_err(|s| FailCause::SingularAtStart(s).at(0.0))?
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
        let recorded = self.record_interpolated(-1.0, &y, &f0, 0.0, &y, &f0, false);
        self.f0 = f0;
        recorded?;
        self.h = sim.initial_step_s.min(sim.max_step_s);
        Ok(self.next_pass())
    }

    /// A trial step from the current state (t, y) to t1, landing on the next breakpoint (or
    /// t_end) when it is within reach, with its error norm and the evaluation at t1; an
    /// inaccurate or singular trial step is rejected with a smaller h.
    pub(super) fn trial_step(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let model = self.model;
        let sim = &model.sim;
        let t = self.state.t;
        if self.steps + self.rejected >= sim.max_steps {
            return Err(FailCause::StepLimit {
                max_steps: sim.max_steps,
            }
            .at(t));
        }
        dr.t = t;
        self.counters.log.clear();
        dr.y.clear();
        dr.y.extend_from_slice(&self.state.y);
        let n = dr.y.len();
        dr.y1.resize(n, 0.0);
        dr.err.resize(n, 0.0);
        dr.f1.resize(n, 0.0);
        dr.t_stop = model
            .breakpoints
            .iter()
            .copied()
            .find(|&b| b > t)
            .unwrap_or(sim.t_end_s)
            .min(sim.t_end_s);
        let t_stop = dr.t_stop;
        dr.h_try = self.h.min(sim.max_step_s);
        dr.landing = t + dr.h_try >= t_stop - 1e-12 * (1.0 + t_stop.abs());
        if dr.landing {
            dr.h_try = t_stop - t;
            self.stage_cap = t_stop - t_stop.abs() * 4.0 * f64::EPSILON;
        }
        let h_try = dr.h_try;
        // a trial step whose stages hit a singular configuration is rejected like an
        // inaccurate one; the run fails only if the step size underflows
        let trial = self.step(t, &dr.y, h_try, &mut dr.y1, &mut dr.err);
        self.stage_cap = f64::INFINITY;
        // both integrators take the max norm, so that rtol bounds each component alike
        // (docs/scenario.md)
        (dr.drift, dr.en) = match trial {
            Ok(d) => (d, error_norm(&dr.err, &dr.y, &dr.y1, sim.rtol, sim.atol)),
            Err(reason) if h_try * 0.25 < sim.min_step_s => return Err(reason),
            Err(_) => (0.0, f64::NAN),
        };
        let en = dr.en;
        if en.is_nan() || en > 1.0 {
            self.rejected += 1;
            self.h = if en.is_nan() {
                h_try * 0.25
            } else {
                h_try * step_factor(en)
            };
            if self.h < sim.min_step_s {
                return Err(FailCause::StepUnderflow { h_s: self.h }.at(t));
            }
            return Ok(Phase::TrialStep);
        }
        dr.t1 = if dr.landing { t_stop } else { t + h_try };
        // Tsitouras' last stage is f(t1, y1) (FSAL), except on a breakpoint, where the
        // stages saw the piece left of it and the next step needs the right one
        let fsal = self.integrator == IntegratorChoice::Tsit5 && !dr.landing;
        if fsal {
            dr.f1.copy_from_slice(self.ts.last());
        }
        let evaluated = if fsal {
            Ok(self.last_eval)
        } else {
            self.eval(dr.t1, &dr.y1, &mut dr.f1)
        };
        dr.e1 = match evaluated {
            Ok(e) => e,
            Err(reason) => {
                self.rejected += 1;
                self.h = h_try * 0.25;
                if self.h < sim.min_step_s {
                    return Err(reason);
                }
                return Ok(Phase::TrialStep);
            }
        };
        // the workspace holds the evaluation at (t1, y1) (FSAL's k7, or the one just made)
        values_of(
            model,
            &self.state.modes,
            dr.t1,
            &dr.e1,
            &self.ws,
            &mut dr.values1,
        );
        dr.fired.clear();
        dr.kind = 0;
        Ok(Phase::ScanEvents)
    }

    /// The next state event (from `dr.kind` on, in [`StateEvent::ALL`]'s order) whose event
    /// function crosses zero upwards in (t, t1]: located next ([`Sim::locate`] or
    /// [`Sim::locate_dense`]); none left: the step onto the earliest located one.
    pub(super) fn scan_events(&mut self, dr: &mut DriverState) -> Phase {
        let model = self.model;
        while let Some(&kind) = StateEvent::ALL.get(dr.kind) {
            if is_active(model, &self.state, kind) {
                let g0 = event_function(model, &self.state, kind, dr.t, &dr.y, &self.e0);
                let g1 = event_function(model, &self.state, kind, dr.t1, &dr.y1, &dr.e1);
                if g0 < 0.0 && g1 >= 0.0 {
                    (dr.g0, dr.g1) = (g0, g1);
                    return match self.integrator {
                        IntegratorChoice::Merson => Phase::Locate,
                        IntegratorChoice::Tsit5 => Phase::LocateDense,
                    };
                }
            }
            dr.kind += 1;
        }
        Phase::StepToEvent
    }

    /// Merson: the crossing of event `dr.kind` located on exact sub-steps
    /// ([`Sim::locate_on_steps`]); then the scan goes on.
    pub(super) fn locate(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let kind = StateEvent::ALL[dr.kind];
        let tk = self.locate_on_steps(kind, dr.t, &dr.y, dr.t1, dr.g0, dr.g1)?;
        dr.fired.push((kind, tk));
        dr.kind += 1;
        Ok(Phase::ScanEvents)
    }

    /// Tsitouras: the crossing of event `dr.kind` located on the dense output, then made exact
    /// ([`Sim::locate_exact`]); then the scan goes on.
    pub(super) fn locate_dense(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let kind = StateEvent::ALL[dr.kind];
        let tk = self.locate_exact(kind, dr.t, &dr.y, dr.t1, dr.g0, dr.g1)?;
        dr.fired.push((kind, tk));
        dr.kind += 1;
        Ok(Phase::ScanEvents)
    }

    /// The step shortened to the earliest located event, if one fired before t1 (exact
    /// sub-step from the step's start, new evaluation at the event).
    pub(super) fn step_to_event(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        dr.at_breakpoint = dr.landing;
        if let Some(t_star) = dr.fired.iter().map(|f| f.1).reduce(f64::min) {
            if t_star < dr.t1 {
                (dr.drift, dr.e1) =
                    self.step_onto(dr.t, &dr.y, t_star, &mut dr.y1, &mut dr.err, &mut dr.f1)?;
                dr.t1 = t_star;
                dr.at_breakpoint = false;
                // the workspace holds the evaluation at the event (step_onto's last)
                values_of(
                    self.model,
                    &self.state.modes,
                    t_star,
                    &dr.e1,
                    &self.ws,
                    &mut dr.values1,
                );
            }
        }
        Ok(Phase::RecordSamples)
    }

    /// The step is taken: the rod-drift health check, the state moves to (t1, y1), then the
    /// other health checks on the evaluation at t1. (Maxima are taken on the output grid and
    /// at events, as issue 3 specifies, so that they do not depend on where the accepted
    /// steps fell.)
    pub(super) fn accept(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let sim = &self.model.sim;
        let (drift, t1) = (dr.drift, dr.t1);
        self.steps += 1;
        self.max_rod_drift = self.max_rod_drift.max(drift);
        let rod_limit = ROD_DRIFT_LIMIT.max(sim.rtol);
        if drift > rod_limit {
            return Err(FailCause::RodDrift {
                drift,
                limit: rod_limit,
            }
            .at(t1));
        }
        if self.state.modes.line.is_some() {
            // slack is a state of the elastic line, not a failure: counted per link
            self.rec
                .observe_slack(self.model, &self.state, t1 - dr.t, t1, &dr.y1);
        }
        self.state.t = t1;
        // swapped, not copied: no phase after this one reads y1, f1 or values1, and the next
        // pass writes them whole before reading them (the step fills y1, the FSAL copy or the
        // evaluation f1, `values_of` values1)
        debug_assert_eq!(self.state.y.len(), dr.y1.len());
        std::mem::swap(&mut self.state.y, &mut dr.y1);
        std::mem::swap(&mut self.f0, &mut dr.f1);
        self.e0 = dr.e1;
        std::mem::swap(&mut self.values0, &mut dr.values1);
        self.health(&dr.e1)?;
        if let Some(pb) = &self.progress {
            pb.set_position((t1 * 1000.0) as u64);
        }
        Ok(Phase::ApplyEvents)
    }

    /// The step size of the next pass from this pass's error norm.
    pub(super) fn next_step_size(&mut self, dr: &mut DriverState) -> Phase {
        let sim = &self.model.sim;
        let h_next = (dr.h_try * step_factor(dr.en)).max(sim.min_step_s);
        // a step shortened to land on a breakpoint says nothing about the step size after it
        self.h = if dr.landing {
            h_next.max(self.h.min(sim.max_step_s))
        } else {
            h_next
        };
        if let Some(line) = &self.state.modes.line {
            // the elastic line's explicit scheme: one step is at most its stable step
            self.h = self.h.min(line.stable_step_s);
        }
        self.next_pass()
    }

    fn health(&mut self, e: &Evaluation) -> Result<(), Failure> {
        let model = self.model;
        if self.state.y.iter().any(|v| !v.is_finite()) {
            return Err(FailCause::NonFinite.at(self.state.t));
        }
        if e.release_speed < 0.0 {
            self.negative_v_steps += 1;
        }
        if model.tip == TipMode::Track && self.state.modes.p_connected {
            self.max_tip_drift = self.max_tip_drift.max(e.tip_drift);
            self.state.modes.tip_hint = e.tip_param;
            if e.tip_drift > model.sim.max_tip_drift_m {
                return Err(FailCause::TipDrift {
                    drift_m: e.tip_drift,
                    limit_m: model.sim.max_tip_drift_m,
                }
                .at(self.state.t));
            }
        }
        Ok(())
    }
}
