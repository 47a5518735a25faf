//! Sweeps: many deployments of one base scenario with varied parameters — design-space
//! exploration (`cablesweep design`) and reliability studies (`cablesweep report`), sharded
//! (`--shard K/N`, `cablesweep merge`) and resumable (`--resume`).
//!
//! Results are deterministic: each sample's values depend only on (sweep seed, sample index)
//! and its deployment only on its scenario, so thread count, batching and sharding do not
//! change a byte of `results.csv`.

pub mod analytic;
pub mod backend;
pub mod cli;
pub mod convergence;
pub mod copula;
pub mod design;
pub mod design_plot;
pub mod design_search;
pub mod evaluate;
pub mod gpu_backend;
pub mod links;
pub mod lock;
pub mod merge;
pub mod parquet_out;
pub mod quantile_design;
pub mod reliability;
pub mod replay_sample;
pub mod report;
pub mod report_convergence;
pub mod report_data;
pub mod report_md;
pub mod report_plots;
pub mod report_sensitivity;
pub mod report_subset;
pub mod results;
pub mod resume;
pub mod runner;
pub mod sampling;
pub mod sensitivity;
pub mod spec;
pub mod stats;
pub mod subset;
pub mod subset_run;
pub mod subset_shard;
pub mod uq_math;

pub use backend::{Backend, CpuBackend, DeploymentResult};
pub use evaluate::{evaluate, evaluate_samples, Evaluation, TurbulenceSeeds};
pub use gpu_backend::GpuBackend;
pub use runner::{run_sweep, Shard, SweepOptions, SweepOutcome};
pub use spec::SweepSpec;

use std::fmt;
use std::path::Path;

/// An error of the sweep commands. `Spec` is a user error in a sweep file or argument (the
/// CLI maps it to exit code 2); the rest are run-time failures (exit code 1).
#[derive(Debug)]
pub enum SweepError {
    /// `field` is the dotted path of the offending key (`parameter.2.std`), or an argument
    /// name (`--shard`).
    Spec {
        field: String,
        reason: String,
    },
    Io {
        path: String,
        error: std::io::Error,
    },
    Other(String),
}

impl SweepError {
    pub fn spec(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SweepError::Spec {
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub fn io(path: &Path, error: std::io::Error) -> Self {
        SweepError::Io {
            path: path.display().to_string(),
            error,
        }
    }

    pub fn other(msg: impl Into<String>) -> Self {
        SweepError::Other(msg.into())
    }

    /// 2 for a bad sweep file or argument, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Spec { .. } => 2,
            _ => 1,
        }
    }

    /// The offending field of a `Spec` error.
    pub fn field(&self) -> Option<&str> {
        match self {
            SweepError::Spec { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Spec { field, reason } if field.is_empty() => {
                write!(f, "invalid sweep: {reason}")
            }
            SweepError::Spec { field, reason } => {
                write!(f, "invalid sweep field `{field}`: {reason}")
            }
            SweepError::Io { path, error } => write!(f, "{path}: {error}"),
            SweepError::Other(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SweepError {}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::io(path, e)
}
