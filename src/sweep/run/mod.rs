//! `cablesweep sweep`: a sweep run into its directory. [`run_sweep`] is the one entry: it
//! picks the plain run ([`plain`]: every design but the adaptive ones, whole or one shard),
//! the adaptive run — subset simulation or importance sampling ([`subset`]) — or one shard
//! of it ([`subset_shard`]). They share the options
//! ([`options`]), the run directory and its lock ([`run_dir`], [`lock`]) and the rows of
//! samples ([`rows`]); a plain run resumes through [`resume`]; [`merge`] joins shards;
//! [`replay`] re-runs one sample with everything recorded (`sweep --replay`); [`evaluate`]
//! computes the rows at values a caller gives (the Python package), through [`rows`] too.

pub mod evaluate;
pub mod lock;
pub mod merge;
pub mod options;
pub mod plain;
pub mod replay;
pub mod resume;
pub mod rows;
pub mod run_dir;
pub mod subset;
pub mod subset_shard;

pub use evaluate::{evaluate, Evaluation};
pub use options::{SweepOptions, SweepOutcome};
pub use rows::{rows_of_samples, TurbulenceSeeds};

use crate::sweep::backend::Backend;
use crate::sweep::error::SweepError;
use crate::sweep::plan::{Shard, SweepSpec};

/// Runs `spec` (the shard of `options`) on `backend` into `options.out`: an adaptive design
/// (subset, importance) round by round (whole or one shard), every other design as a plain
/// run.
pub fn run_sweep(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    if options.threads == Some(0) {
        return Err(SweepError::spec(
            "--threads",
            "must be ≥ 1 (0 threads cannot run a sweep)",
        ));
    }
    if !spec.design.is_adaptive() {
        return plain::run_plain(spec, backend, options);
    }
    if let Some(rule) = &options.stop {
        rule.check(spec, options.shard.n)?;
    }
    if options.shard == Shard::WHOLE {
        subset::run_subset(spec, backend, options)
    } else {
        subset_shard::run_shard(spec, backend, options)
    }
}
