//! Making one run's [`Summary`], the same for both backends: the running metrics are folded
//! in as samples arrive (the CPU recorder calls the `observe_*` methods; the kernel keeps the
//! same maxima in its `SR_*` slots and hands them over with [`SummaryBuilder::from_metrics`]),
//! and [`SummaryBuilder::finish`] turns the end of the run into the summary's fields, so the
//! rules (payout at C while paying, "not applicable" clearances, the failure fields) are
//! written once.

use super::records::{Status, Summary};
use crate::failure::FailKind;
use crate::model::Model;
use crate::state::{payout_c_m, CMode};

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// It reached t_end.
    Completed,
    /// A numerical failure or health check ended it at `t_s` (when known).
    Failed {
        kind: FailKind,
        t_s: Option<f64>,
        reason: String,
    },
}

/// The running metrics: on the CPU taken on the samples, the accepted steps' ends and the
/// probes of located extremes; on the GPU on the samples alone.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledMetrics {
    pub max_tension_c_n: f64,
    pub t_max_tension_c_s: f64,
    pub max_tension_n: f64,
    /// When and in which link max_tension_n was (NaN / None: not tracked, or no tension).
    pub t_max_tension_s: f64,
    pub max_tension_link_id: Option<u64>,
    /// +∞ until a tension is seen; NaN: not tracked.
    pub min_tension_n: f64,
    pub t_min_tension_s: f64,
    pub min_tension_link_id: Option<u64>,
    pub max_tension_before_empty_n: f64,
    /// None until a sample after the container emptied.
    pub max_tension_after_empty_n: Option<f64>,
    /// +∞ until the cable beyond the near field was seen (then "not applicable": NaN).
    pub min_clearance_p_m: f64,
    pub min_clearance_c_m: f64,
}

impl Default for SampledMetrics {
    fn default() -> Self {
        SampledMetrics {
            max_tension_c_n: 0.0,
            t_max_tension_c_s: 0.0,
            max_tension_n: 0.0,
            t_max_tension_s: f64::NAN,
            max_tension_link_id: None,
            min_tension_n: f64::INFINITY,
            t_min_tension_s: f64::NAN,
            min_tension_link_id: None,
            max_tension_before_empty_n: 0.0,
            max_tension_after_empty_n: None,
            min_clearance_p_m: f64::INFINITY,
            min_clearance_c_m: f64::INFINITY,
        }
    }
}

/// The state of a run at its end, as either backend holds it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunEnd {
    pub t_s: f64,
    pub payout_start_s: Option<f64>,
    pub container_empty_s: Option<f64>,
    pub c_mode: CMode,
    /// Cable paid out at C in completed links and frozen growth, m.
    pub payout_committed_m: f64,
    /// Link 0's live length y[0] and its nominal length, m.
    pub link0_live_m: f64,
    pub link0_nominal_m: f64,
    pub released_c: u32,
    pub released_p: u32,
    pub n_links: u32,
    pub events: u32,
    pub arrest_impulse_n_s: f64,
    pub arrest_energy_loss_j: f64,
    pub max_tip_drift_m: f64,
    pub max_rod_drift: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    pub extreme_probe_evals: u64,
    pub three_pass_solves: u64,
    pub stable_solves: u64,
    pub max_turning_rad: f64,
    pub max_three_pass_residual: f64,
    pub negative_release_speed_steps: u64,
}

/// A push is a finding (`compression`, the health note) when it exceeds
/// max(`COMPRESSION_FLOOR_N`, `COMPRESSION_FRACTION_OF_TBAR` · T̄). Any push is outside the
/// rigid chain's validity in principle (the Euler load of a 1 m link of coated fibre,
/// EI ≈ 1e−6 N·m², is π²EI/L² ≈ 1e−5 N), and `min_tension_n` reports every one. The note is
/// for pushes that change the answer: measured against T̄, the tension the deployment is run
/// at (not against the largest tension, which an arrest peak would make hide everything). The
/// paper example's own start of payout pushes 0.044 N (1.1 % of T̄ = 4 N) in one link for a
/// moment (at 0.116 s); the planar example pushes 12.4 N (310 % of T̄) at Ĉ. 5 % of T̄ notes
/// the second and not the first. The floor sits above the tensions' rounding where T̄ = 0.
pub const COMPRESSION_FLOOR_N: f64 = 1e-6;
pub const COMPRESSION_FRACTION_OF_TBAR: f64 = 0.05;

/// The tolerance of [`is_compression`] for a deployment run at `tension_limit_n` (T̄).
pub fn compression_tolerance_n(tension_limit_n: f64) -> f64 {
    COMPRESSION_FLOOR_N.max(COMPRESSION_FRACTION_OF_TBAR * tension_limit_n.abs())
}

/// Whether the least tension is compression beyond the tolerance (NaN: not tracked, no).
pub fn is_compression(min_tension_n: f64, tension_limit_n: f64) -> bool {
    min_tension_n < -compression_tolerance_n(tension_limit_n)
}

/// Builds one run's summary (module docs).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SummaryBuilder {
    metrics: SampledMetrics,
    /// The container has emptied: tensions from now on count as after the emptying.
    emptied: bool,
}

impl SummaryBuilder {
    pub fn new() -> Self {
        Self::default()
    }

    /// The kernel's metrics, taken by the same rules on the same samples.
    pub fn from_metrics(metrics: SampledMetrics) -> Self {
        SummaryBuilder {
            metrics,
            emptied: metrics.max_tension_after_empty_n.is_some(),
        }
    }

    /// From now on a tension counts as after the emptying (the emptying's "after:" row on).
    pub fn mark_emptied(&mut self) {
        self.emptied = true;
    }

    /// The tension at Ĉ of a sample at time t (non-finite values are skipped).
    pub fn observe_tension_c(&mut self, t_s: f64, tension_c_n: f64) {
        let m = &mut self.metrics;
        if tension_c_n.is_finite() && tension_c_n > m.max_tension_c_n {
            m.max_tension_c_n = tension_c_n;
            m.t_max_tension_c_s = t_s;
        }
    }

    /// Whether tensions count as after the emptying.
    pub fn emptied(&self) -> bool {
        self.emptied
    }

    /// The tension of link `link_id` at t (non-finite values are skipped).
    pub fn observe_link_tension(&mut self, t_s: f64, link_id: u64, tension_n: f64) {
        if !tension_n.is_finite() {
            return;
        }
        let m = &mut self.metrics;
        if tension_n > m.max_tension_n {
            m.max_tension_n = tension_n;
            m.t_max_tension_s = t_s;
            m.max_tension_link_id = Some(link_id);
        }
        if tension_n < m.min_tension_n {
            m.min_tension_n = tension_n;
            m.t_min_tension_s = t_s;
            m.min_tension_link_id = Some(link_id);
        }
        if self.emptied {
            m.max_tension_after_empty_n =
                Some(m.max_tension_after_empty_n.unwrap_or(0.0).max(tension_n));
        } else {
            m.max_tension_before_empty_n = m.max_tension_before_empty_n.max(tension_n);
        }
    }

    /// The least distances of a sample between the cable and C / P̄ (+∞: none this sample).
    pub fn observe_clearances(&mut self, c_m: f64, p_m: f64) {
        let m = &mut self.metrics;
        m.min_clearance_c_m = m.min_clearance_c_m.min(c_m);
        m.min_clearance_p_m = m.min_clearance_p_m.min(p_m);
    }

    pub fn metrics(&self) -> &SampledMetrics {
        &self.metrics
    }

    /// The summary of a run that ended in `end` with `outcome` (`wall_s` left 0 for the
    /// caller, who timed it).
    pub fn finish(&self, model: &Model, end: &RunEnd, outcome: Outcome) -> Summary {
        let m = &self.metrics;
        let (status, fail_kind, fail_t_s, reason) = match outcome {
            Outcome::Completed => (Status::Ok, String::new(), None, String::new()),
            Outcome::Failed { kind, t_s, reason } => {
                (Status::Failed, kind.name().to_string(), t_s, reason)
            }
        };
        // no cable beyond the near field ever (or no P̄): not applicable, null in summary.json
        let applicable = |v: f64| if v.is_finite() { v } else { f64::NAN };
        let min_tension_n = applicable(m.min_tension_n);
        let compression = is_compression(min_tension_n, model.tension_limit);
        let health_note = if compression {
            format!(
                "compression: the rigid chain pushes with {:.4} N in link {} at t = {:.6} s \
                 (tolerance {:.3e} N): a fibre cannot carry it, the model is outside its validity there",
                -min_tension_n,
                m.min_tension_link_id.map_or("?".to_string(), |k| k.to_string()),
                m.t_min_tension_s,
                compression_tolerance_n(model.tension_limit)
            )
        } else {
            String::new()
        };
        Summary {
            status,
            reason,
            fail_kind,
            fail_t_s,
            t_end_s: end.t_s,
            payout_start_s: end.payout_start_s,
            container_empty_s: end.container_empty_s,
            payout_c_m: payout_c_m(
                end.c_mode,
                end.payout_committed_m,
                end.link0_live_m,
                end.link0_nominal_m,
            ),
            links_c: end.released_c,
            links_p: end.released_p,
            max_tension_c_n: m.max_tension_c_n,
            t_max_tension_c_s: m.t_max_tension_c_s,
            max_tension_n: m.max_tension_n,
            t_max_tension_s: m.t_max_tension_s,
            max_tension_link_id: m.max_tension_link_id,
            // the CPU's recorder sets it from the envelope
            max_tension_arc_m: f64::NAN,
            min_tension_n,
            t_min_tension_s: m.t_min_tension_s,
            min_tension_link_id: m.min_tension_link_id,
            compression,
            health_note,
            container_emptied: end.container_empty_s.is_some(),
            max_tension_before_empty_n: m.max_tension_before_empty_n,
            max_tension_after_empty_n: m.max_tension_after_empty_n,
            arrest_impulse_n_s: end.arrest_impulse_n_s,
            arrest_energy_loss_j: end.arrest_energy_loss_j,
            // the links released at P have their scheduled lengths
            payout_p_m: (0..end.released_p).map(|k| model.scheduled_length(k)).sum(),
            min_clearance_p_m: applicable(m.min_clearance_p_m),
            min_clearance_c_m: applicable(m.min_clearance_c_m),
            max_tip_drift_m: end.max_tip_drift_m,
            max_rod_drift: end.max_rod_drift,
            steps: end.steps,
            rejected_steps: end.rejected_steps,
            rhs_evals: end.rhs_evals,
            extreme_probe_evals: end.extreme_probe_evals,
            three_pass_solves: end.three_pass_solves,
            stable_solves: end.stable_solves,
            max_turning_rad: end.max_turning_rad,
            max_three_pass_residual: end.max_three_pass_residual,
            negative_release_speed_steps: end.negative_release_speed_steps,
            n_links_end: end.n_links,
            events: end.events,
            wall_s: 0.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tensions before and after the emptying go to their own maxima; the largest of all to
    /// max_tension_n; a NaN sample changes nothing.
    #[test]
    fn tensions_are_split_at_the_emptying() {
        let mut b = SummaryBuilder::new();
        b.observe_link_tension(0.1, 0, 3.0);
        b.observe_link_tension(0.2, 1, f64::NAN);
        b.observe_tension_c(0.5, 2.0);
        b.observe_tension_c(0.7, f64::INFINITY);
        assert_eq!(b.metrics().max_tension_after_empty_n, None);
        b.mark_emptied();
        b.observe_link_tension(0.8, 2, 7.0);
        b.observe_link_tension(0.9, 1, -5.0);
        let m = b.metrics();
        assert_eq!(m.max_tension_before_empty_n, 3.0);
        assert_eq!(m.max_tension_after_empty_n, Some(7.0));
        assert_eq!(m.max_tension_n, 7.0);
        assert_eq!((m.max_tension_c_n, m.t_max_tension_c_s), (2.0, 0.5));
        assert_eq!((m.t_max_tension_s, m.max_tension_link_id), (0.8, Some(2)));
        assert_eq!(
            (m.min_tension_n, m.t_min_tension_s, m.min_tension_link_id),
            (-5.0, 0.9, Some(1))
        );
    }

    /// The compression note: −5 N at T̄ = 4 N is far beyond the tolerance (5 % of T̄ =
    /// 0.2 N); a push of half the tolerance is no finding, nor is an untracked (NaN) minimum;
    /// at T̄ = 0 the floor decides.
    #[test]
    fn compression_beyond_the_tolerance_is_noted() {
        let tol = compression_tolerance_n(4.0);
        assert_eq!(tol, 0.2);
        assert!(is_compression(-5.0, 4.0));
        assert!(!is_compression(-0.5 * tol, 4.0));
        assert!(!is_compression(f64::NAN, 4.0));
        assert!(!is_compression(0.0, 0.0));
        assert!(is_compression(-2e-6, 0.0));
    }

    /// Link 0's growth counts while paying only, and never below its nominal length.
    #[test]
    fn payout_at_c_counts_link_zero_growth_while_paying() {
        assert_eq!(payout_c_m(CMode::Paying, 1.0, 2.5, 2.0), 1.5);
        assert_eq!(payout_c_m(CMode::Paying, 1.0, 1.5, 2.0), 1.0);
        assert_eq!(payout_c_m(CMode::Holding, 1.0, 2.5, 2.0), 1.0);
        assert_eq!(payout_c_m(CMode::Elastic, 1.0, 2.5, 2.0), 1.0);
    }

    /// Clearances never observed are "not applicable" (NaN), and the failure fields come
    /// from the outcome.
    #[test]
    fn finish_maps_unseen_clearances_and_failures() {
        let model = Model::new(&crate::scenario::Scenario::paper_example()).unwrap();
        let mut b = SummaryBuilder::new();
        b.observe_clearances(0.25, f64::INFINITY);
        let end = RunEnd {
            t_s: 1.0,
            payout_start_s: None,
            container_empty_s: Some(0.5),
            c_mode: CMode::Exhausted,
            payout_committed_m: 0.0,
            link0_live_m: 1.0,
            link0_nominal_m: 1.0,
            released_c: 0,
            released_p: 2,
            n_links: 3,
            events: 1,
            arrest_impulse_n_s: 0.0,
            arrest_energy_loss_j: 0.0,
            max_tip_drift_m: 0.0,
            max_rod_drift: 0.0,
            steps: 1,
            rejected_steps: 0,
            rhs_evals: 6,
            extreme_probe_evals: 0,
            three_pass_solves: 6,
            stable_solves: 0,
            max_turning_rad: 0.0,
            max_three_pass_residual: 0.0,
            negative_release_speed_steps: 0,
        };
        let failed = Outcome::Failed {
            kind: FailKind::StepUnderflow,
            t_s: Some(0.9),
            reason: "why".into(),
        };
        let s = b.finish(&model, &end, failed);
        assert_eq!(s.min_clearance_c_m, 0.25);
        assert!(s.min_clearance_p_m.is_nan());
        assert!(s.container_emptied);
        assert_eq!(s.status, Status::Failed);
        assert_eq!(s.fail_kind, FailKind::StepUnderflow.name());
        assert_eq!((s.fail_t_s, s.reason.as_str()), (Some(0.9), "why"));
        let p = model.scheduled_length(0) + model.scheduled_length(1);
        assert_eq!(s.payout_p_m, p);
        let ok = b.finish(&model, &end, Outcome::Completed);
        assert!(ok.status.is_ok() && ok.fail_kind.is_empty() && ok.fail_t_s.is_none());
    }
}
