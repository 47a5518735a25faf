//! Sweeps: many deployments of one base scenario with varied parameters — design-space
//! exploration (`cablesweep design`) and reliability studies (`cablesweep report`), sharded
//! (`--shard K/N`, `cablesweep merge`) and resumable (`--resume`).
//!
//! Results are deterministic: each sample's values depend only on (sweep seed, sample index)
//! and its deployment only on its scenario, so thread count, batching and sharding do not
//! change a byte of `results.csv`.
//!
//! The parts, each importing only those listed before it:
//! - [`error`]: [`SweepError`] and its exit code;
//! - [`estimate`]: the estimators and their statistics (intervals, Sobol indices, subset
//!   simulation, Weibull risk, the stopping rule), on plain numbers;
//! - [`random`]: the random numbers samples are made of (seeded streams, Sobol points, the
//!   Gaussian copula);
//! - [`plan`]: the sweep as data ([`SweepSpec`]) — its file read and checked, the samples it
//!   plans and their shards, its results columns, its analytic base;
//! - [`store`]: the results table, `links.csv`, Parquet, `manifest.json`;
//! - [`backend`]: what runs a batch of deployments (CPU, GPU, none for an analytic base);
//! - [`run`]: `sweep` into a run directory (plain, subset simulation, subset shards), with
//!   its lock, resume and `merge`;
//! - [`design`]: `cablesweep design` (minimal container, quantile design);
//! - [`report`]: `cablesweep report`;
//! - [`cli`]: the commands' arguments.

pub mod backend;
pub mod cli;
pub mod design;
pub mod error;
pub mod estimate;
pub mod plan;
pub mod random;
pub mod report;
pub mod run;
pub mod store;

pub use backend::gpu::GpuBackend;
pub use backend::{Backend, CpuBackend, DeploymentResult};
pub use error::SweepError;
pub use plan::{Shard, SweepSpec};
pub use run::{evaluate, run_sweep, Evaluation, SweepOptions, SweepOutcome};
