//! The integrator steps the phases take: a whole step, an exact sub-step of event location,
//! and the final step onto an event.

use crate::dynamics::elastic_line::explicit_step;
use crate::dynamics::Evaluation;
use crate::dynamics::Singular;
use crate::failure::{FailCause, Failure};
use crate::integrate::{merson_step, tsit5_finish, tsit5_stages};
use crate::scenario::IntegratorChoice;
use crate::state::State;

use super::{eval_counted, Sim};

impl Sim<'_> {
    /// A step from (t, y, f0) of size h into (y1, err), projected onto the rods; the
    /// projection's size is the rod-length drift of the step. A Tsitouras step also leaves
    /// f(t + h, y1) (FSAL) in `self.ts.last()` and its evaluation in `self.last_eval`.
    pub(super) fn step(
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
        let singular = |s: Singular| FailCause::SingularInStep(s).at(t);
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
    pub(super) fn sub_step(&mut self, t0: f64, y0: &[f64], tc: f64) -> Result<f64, Failure> {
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
        tsit5_stages(&mut f, t0, y0, tc - t0, &mut self.sub_y, ts)
            .map_err(|s| FailCause::SingularInStep(s).at(t0))?;
        let drift = State::project_links(&mut self.sub_y, self.state.modes.rigid_links());
        self.sub_end = Some((tc, drift));
        Ok(drift)
    }

    /// The final step from (t, y) onto an event at t_star into (y1, f1): a Tsitouras step
    /// reuses the last sub-step of location when it ended there (only its k7 is new).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn step_onto(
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
                tsit5_finish(&mut f, y1, err, &mut self.ts)
                    .map_err(|s| FailCause::Singular(s).at(t_star))?;
                drift
            }
            _ => self.step(t, y, t_star - t, y1, err)?,
        };
        self.sub_end = None;
        f1.copy_from_slice(self.ts.last());
        Ok((drift, self.last_eval))
    }
}
