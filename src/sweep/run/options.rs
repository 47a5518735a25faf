//! The options of a run and what it did; the stopping rule checked against the sweep.

use crate::sweep::error::SweepError;
use crate::sweep::estimate::convergence::{parse_target, StopRule};
use crate::sweep::plan::columns::{ColKind, Columns};
use crate::sweep::plan::{Design, Shard, SweepSpec};
use crate::sweep::store::results::Manifest;
use std::path::PathBuf;

/// Options of a sweep run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub out: PathBuf,
    pub shard: Shard,
    /// Continue a partial run in `out` (a fresh start if there is none).
    pub resume: bool,
    /// Worker threads (None: rayon's default, the number of cores).
    pub threads: Option<usize>,
    /// Progress bar with rate and ETA on stderr.
    pub progress: bool,
    /// Write `results.parquet` when complete.
    pub parquet: bool,
    /// `--target-cov` / `--target`: stop at the first check where the rule holds.
    pub stop: Option<StopRule>,
}

impl SweepOptions {
    pub fn new(out: impl Into<PathBuf>) -> SweepOptions {
        SweepOptions {
            out: out.into(),
            shard: Shard::WHOLE,
            resume: false,
            threads: None,
            progress: false,
            parquet: true,
            stop: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub dir: PathBuf,
    /// Rows already there (resume).
    pub resumed_rows: u64,
    /// Rows written by this run.
    pub new_rows: u64,
    pub complete: bool,
    pub manifest: Manifest,
}

/// `--target-cov C [--target 'METRIC>X']` of an adaptive (subset, importance) sweep: its
/// own event P(metric > threshold), which `--target` may repeat but not change.
pub fn adaptive_rule(
    spec: &SweepSpec,
    target: Option<&str>,
    target_cov: f64,
) -> Result<StopRule, SweepError> {
    let (metric, threshold) = spec.adaptive_event();
    let own = format!("{metric}>{threshold}");
    parse_target(target.unwrap_or(&own), target_cov)
}

impl StopRule {
    /// A stopping rule needs a design whose prefix is itself a design (Monte Carlo, Sobol),
    /// the whole sweep (not a shard), and a numeric metric.
    pub fn check(&self, spec: &SweepSpec, shard_n: u64) -> Result<usize, SweepError> {
        if spec.design.is_adaptive() {
            // Its own event; shards see every round whole, so they stop together.
            let (metric, threshold) = spec.adaptive_event();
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
