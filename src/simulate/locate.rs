//! Event location on a step: Illinois on exact sub-steps from the step's start (Merson, and
//! Tsitouras' fallback), or on Tsitouras' dense output made exact by sub-steps.

use crate::dynamics::Evaluation;
use crate::events::{event_function, StateEvent};
use crate::failure::{FailCause, Failure};
use crate::integrate::tsit5_dense;
use crate::scenario::IntegratorChoice;
use crate::state::State;

use super::bracket::Bracket;
use super::Sim;

impl Sim<'_> {
    /// Locates the zero of event `kind` in (t0, t1] to within the event tolerance: Illinois
    /// iterations, each on an exact Merson sub-step from (t0, y0); returns the right end of the
    /// final bracket (the event has happened there).
    pub(super) fn locate_on_steps(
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
            return Err(FailCause::EventLocation {
                event: kind.kind().code(),
                t_hi_s: tb,
                tol_s: tol,
            }
            .at(ta));
        }
        Ok(tb)
    }

    /// Tsitouras: locates the zero of event `kind` in (t0, t1] on the step's dense output
    /// (Illinois, no sub-steps), then makes it exact: sub-steps from (t0, y0) until the exact
    /// trajectory has g ≥ 0 with its root (by the bracket's slope) within the tolerance below.
    /// The interpolant alone is not enough: its error moved the container's exhaustion off
    /// the 60th split it coincides with (issue 10). Falls back to [`Sim::locate_on_steps`].
    pub(super) fn locate_exact(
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
        self.locate_on_steps(kind, t0, y0, t1, g0, g1)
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
}
