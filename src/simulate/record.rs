//! The recording phases and their helpers: the output-grid samples on a step's interpolant,
//! the rows of the current state, and the interior extremes of a step.

use crate::dynamics::elastic_line::explicit_dense;
use crate::dynamics::Evaluation;
use crate::extremes::{
    candidates, locate, StepPoints, MAX_PROBES_PER_CANDIDATE, MAX_PROBES_PER_STEP,
};
use crate::failure::Failure;
use crate::integrate::{hermite, tsit5_dense};
use crate::recorder::values_of;
use crate::scenario::IntegratorChoice;
use crate::state::State;

use super::phase::{DriverState, Phase};
use super::Sim;

impl Sim<'_> {
    /// The output-grid samples in (t, t1] from the step's interpolant.
    pub(super) fn record_samples(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        // f0 is lent out while the samples are recorded (they do not read it)
        let f0 = std::mem::take(&mut self.f0);
        let dense = self.integrator == IntegratorChoice::Tsit5;
        let recorded = self.record_interpolated(dr.t, &dr.y, &f0, dr.t1, &dr.y1, &dr.f1, dense);
        self.f0 = f0;
        recorded?;
        Ok(Phase::LocateExtremes)
    }

    /// The extremes of the step's recorded numbers in (t, t1] ([`Sim::extremes_of_step`]).
    pub(super) fn locate_extremes(&mut self, dr: &mut DriverState) -> Result<Phase, Failure> {
        let f0 = std::mem::take(&mut self.f0);
        let dense = self.integrator == IntegratorChoice::Tsit5;
        let located = self.extremes_of_step(dr, &f0, dense);
        self.f0 = f0;
        located?;
        Ok(Phase::Accept)
    }

    /// Records the samples of (ta, tb] from the interpolant of the step: Merson's cubic
    /// Hermite, or Tsitouras' dense output of the step in `self.ts` (`dense`).
    #[allow(clippy::too_many_arguments)]
    pub(super) fn record_interpolated(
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
    pub(super) fn record_now(&mut self, label: &str) -> Result<Evaluation, Failure> {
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

    /// The observed values at the current state from the evaluation just made there
    /// (`self.e0`, whose kinematics and tensions are in the workspace).
    pub(super) fn note_values0(&mut self) {
        let (model, modes, t) = (self.model, &self.state.modes, self.state.t);
        values_of(model, modes, t, &self.e0, &self.ws, &mut self.values0);
    }

    /// The extremes of the step just taken, (dr.t, dr.t1]: its end observed (exact), and
    /// every interior extremum that the step's evaluations suggest and that would change a
    /// recorded number located on the step's interpolant (Merson's cubic Hermite from
    /// (y, f0) to (y1, f1), or Tsitouras' dense output: `dense`), each probe one evaluation
    /// ([`crate::extremes`]).
    fn extremes_of_step(
        &mut self,
        dr: &DriverState,
        f0: &[f64],
        dense: bool,
    ) -> Result<(), Failure> {
        if self.sampled_extremes {
            return Ok(());
        }
        let n = self.state.modes.n_links();
        self.rec
            .observe_values(&self.state.modes, dr.t1, &dr.values1);
        let sim = &self.model.sim;
        let (rtol, atol, time_tol) = (sim.rtol, sim.atol, sim.event_time_tol_s);
        let tension_scale = self.model.tension_limit.abs();
        // a tolerance in the quantity's own units: rtol of its size at the step's ends
        // (tensions: at least of T̄), as the integration resolves it
        let (v0, v1) = (&self.values0, &dr.values1);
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
                (dr.t, v0),
                (dr.t1, v1),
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
        let mut pts = StepPoints::new(dr.t, &self.values0, dr.t1, &dr.values1);
        let (mut y, mut dy) = (vec![0.0; dr.y.len()], vec![0.0; dr.y.len()]);
        self.counters.logging = false;
        let mut budget = MAX_PROBES_PER_STEP;
        let mut result = Ok(());
        for (c, &value_tol) in cands.iter().zip(&tols) {
            if budget == 0 {
                break;
            }
            let mut probe = |tp: f64| -> Result<Vec<f64>, Failure> {
                if dense {
                    tsit5_dense(&self.ts, &dr.y, tp, &mut y);
                } else if self.state.modes.line.is_some() {
                    explicit_dense(dr.t, &dr.y, dr.t1, &dr.y1, tp, &mut y);
                } else {
                    hermite(dr.t, &dr.y, f0, dr.t1, &dr.y1, &dr.f1, tp, &mut y);
                }
                // only the rigid links are rods: the line's nodes keep their states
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
}
