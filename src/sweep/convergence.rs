//! Estimates that say when they are good enough: the standard error and coefficient of
//! variation of a proportion and a mean, and the stopping rule of `sweep --target-cov C
//! --target 'METRIC>X'`.
//!
//! The rule is checked only at fixed row counts — every [`CHECK_EVERY`] rows in sample order
//! — on the rows 0..n alone, so where it stops depends on the sweep and the rule, never on
//! threads or timing: the rows kept are a prefix of the full design, byte for byte the rows a
//! `--samples n` run writes. A resume replays the check over the kept rows and stops at the
//! same count. A shard sees only every N-th row, so the rule is refused with `--shard`.

use super::results::{ColKind, Columns};
use super::spec::{Design, SweepSpec};
use super::SweepError;
use serde::{Deserialize, Serialize};

/// Rows between checks of the stopping rule: a power of two, so that a Sobol prefix ends on
/// whole 2^m blocks of the sequence (its balanced nets).
pub const CHECK_EVERY: u64 = 128;

/// `--target-cov C --target 'METRIC>X'`: stop once CoV(P(METRIC > X)) ≤ C.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StopRule {
    pub metric: String,
    pub threshold: f64,
    pub target_cov: f64,
}

/// Where a run stopped (recorded in `manifest.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Stopped {
    pub rule: StopRule,
    /// Rows of the full design the run kept.
    pub rows: u64,
    pub estimate: f64,
    pub cov: f64,
}

/// Standard error and coefficient of variation of a proportion k/n: √(p(1 − p)/n) and
/// SE/p (infinite while k = 0, NaN without rows).
pub fn proportion_se_cov(k: u64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let p = k as f64 / n as f64;
    let se = (p * (1.0 - p) / n as f64).sqrt();
    let cov = if k == 0 { f64::INFINITY } else { se / p };
    (se, cov)
}

/// Standard error and CoV of a sample mean: s/√n and SE/|mean|.
pub fn mean_se_cov(mean: f64, std: f64, n: u64) -> (f64, f64) {
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let se = std / (n as f64).sqrt();
    (se, se / mean.abs())
}

/// Parses `--target 'METRIC>X'`.
pub fn parse_target(text: &str, target_cov: f64) -> Result<StopRule, SweepError> {
    if !(target_cov.is_finite() && target_cov > 0.0) {
        return Err(SweepError::spec(
            "--target-cov",
            format!("must be a finite number > 0, got {target_cov}"),
        ));
    }
    let (metric, x) = text.split_once('>').ok_or_else(|| {
        SweepError::spec(
            "--target",
            format!("`{text}` is not METRIC>X (the probability P(METRIC > X) is estimated)"),
        )
    })?;
    let threshold: f64 = x.trim().parse().map_err(|_| {
        SweepError::spec(
            "--target",
            format!("threshold `{}` is not a number", x.trim()),
        )
    })?;
    if !threshold.is_finite() {
        return Err(SweepError::spec(
            "--target",
            format!("the threshold must be finite, got {threshold}"),
        ));
    }
    Ok(StopRule {
        metric: metric.trim().to_string(),
        threshold,
        target_cov,
    })
}

/// `--target-cov C [--target 'METRIC>X']` of an adaptive (subset, importance) sweep: its
/// own event P(metric > threshold), which `--target` may repeat but not change.
pub fn adaptive_rule(
    spec: &SweepSpec,
    target: Option<&str>,
    target_cov: f64,
) -> Result<StopRule, SweepError> {
    let (metric, threshold) = super::subset_run::event(spec);
    let own = format!("{metric}>{threshold}");
    parse_target(target.unwrap_or(&own), target_cov)
}

impl StopRule {
    /// A stopping rule needs a design whose prefix is itself a design (Monte Carlo, Sobol),
    /// the whole sweep (not a shard), and a numeric metric.
    pub fn check(&self, spec: &SweepSpec, shard_n: u64) -> Result<usize, SweepError> {
        if spec.design.is_adaptive() {
            // Its own event; shards see every round whole, so they stop together.
            let (metric, threshold) = super::subset_run::event(spec);
            if self.metric != metric || self.threshold != threshold {
                return Err(SweepError::spec(
                    "--target",
                    format!(
                        "this {} sweep estimates P({metric} > {threshold}) only: give that or leave --target out",
                        spec.design.name()
                    ),
                ));
            }
            let columns = Columns::for_spec(spec);
            return Ok(columns.index(metric).expect("the metric is checked"));
        }
        if !matches!(spec.design, Design::MonteCarlo | Design::Sobol) {
            return Err(SweepError::spec(
                "--target-cov",
                format!(
                    "stops only a monte-carlo or sobol sweep, whose first rows are a smaller \
                     design of the same kind; a {} design's are not",
                    spec.design.name()
                ),
            ));
        }
        if shard_n > 1 {
            return Err(SweepError::spec(
                "--target-cov",
                "cannot stop a shard: each shard holds every N-th row, so no shard can \
                 decide on a prefix of the whole sweep (run it unsharded)",
            ));
        }
        let columns = Columns::for_spec(spec);
        match columns.index(&self.metric) {
            Some(i)
                if i >= columns.first_metric
                    && matches!(
                        columns.kinds[i],
                        ColKind::F64 | ColKind::I64 | ColKind::U64 | ColKind::Bool
                    ) =>
            {
                Ok(i)
            }
            _ => Err(SweepError::spec(
                "--target",
                format!("`{}` is not a numeric results column", self.metric),
            )),
        }
    }
}

/// The running count of the rule's exceedances, fed rows in sample order.
#[derive(Debug, Clone, Default)]
pub struct Running {
    /// Rows seen (every status: checks fall at fixed row counts).
    pub rows: u64,
    /// Ok rows, the estimate's denominator (as the report's).
    pub n: u64,
    pub k: u64,
}

/// The value of a results cell as a number (a boolean as 0/1; empty: none).
pub fn cell_value(cell: &str) -> Option<f64> {
    match cell {
        "true" => Some(1.0),
        "false" => Some(0.0),
        s => s.parse::<f64>().ok(),
    }
}

impl Running {
    /// Adds one row (its status and the metric's cell); returns Some(stop) at a check.
    pub fn add(&mut self, rule: &StopRule, ok: bool, cell: &str) -> Option<Stopped> {
        self.rows += 1;
        if ok {
            self.n += 1;
            // A missing value (an after-emptying peak of a run that never empties) does not
            // exceed, as in the report.
            if cell_value(cell).is_some_and(|v| v > rule.threshold) {
                self.k += 1;
            }
        }
        if !self.rows.is_multiple_of(CHECK_EVERY) {
            return None;
        }
        let (_, cov) = proportion_se_cov(self.k, self.n);
        (cov <= rule.target_cov).then(|| Stopped {
            rule: rule.clone(),
            rows: self.rows,
            estimate: self.k as f64 / self.n as f64,
            cov,
        })
    }
}

/// The running estimate of P(value > threshold) over rows in order, at every
/// [`CHECK_EVERY`] rows and the last: (rows, estimate, Wilson interval), for `convergence.png`.
pub fn running_curve(
    rows: &[(bool, Option<f64>)],
    threshold: f64,
    confidence: f64,
) -> Vec<(u64, f64, f64, f64)> {
    let (mut n, mut k) = (0u64, 0u64);
    let mut out = Vec::new();
    for (i, (ok, v)) in rows.iter().enumerate() {
        if *ok {
            n += 1;
            if v.is_some_and(|v| v > threshold) {
                k += 1;
            }
        }
        let r = i as u64 + 1;
        if n > 0 && (r.is_multiple_of(CHECK_EVERY) || r == rows.len() as u64 || r.is_power_of_two())
        {
            let w = super::stats::wilson(k, n, confidence);
            out.push((r, k as f64 / n as f64, w.lo, w.hi));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn proportion_cov_by_hand() {
        // p = 0.1 of 100: SE = √(0.09/100) = 0.03, CoV = 0.3.
        let (se, cov) = proportion_se_cov(10, 100);
        assert!((se - 0.03).abs() < 1e-15 && (cov - 0.3).abs() < 1e-14);
        assert_eq!(proportion_se_cov(0, 10).1, f64::INFINITY);
    }

    #[test]
    fn targets_parse_and_refuse() {
        let r = parse_target("y > 2.5", 0.05).unwrap();
        assert_eq!((r.metric.as_str(), r.threshold), ("y", 2.5));
        let field = |t: &str, c: f64| parse_target(t, c).unwrap_err().field().unwrap().to_string();
        assert_eq!(field("y>NaN", 0.05), "--target");
        assert_eq!(field("y>1", 0.0), "--target-cov");
        assert_eq!(field("y>1", -1.0), "--target-cov");
        assert_eq!(field("y<1", 0.1), "--target");
    }

    #[test]
    fn the_rule_stops_only_at_checks() {
        let rule = StopRule {
            metric: "y".into(),
            threshold: 0.0,
            target_cov: 0.5,
        };
        let mut r = Running::default();
        // Every row exceeds: CoV = 0 from the first row, but the first check is at 128.
        for i in 1..CHECK_EVERY {
            assert!(r.add(&rule, true, "1.0").is_none(), "row {i}");
        }
        let s = r.add(&rule, true, "1.0").unwrap();
        assert_eq!((s.rows, s.estimate), (CHECK_EVERY, 1.0));
    }
}
