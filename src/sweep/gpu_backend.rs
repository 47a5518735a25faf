//! The GPU sweep backend: large batches of deployments through the simulate kernel
//! ([`simulate_batch`]), on one worker.
//!
//! A batch's models are grouped by their `[simulation]` settings (the kernel's uniform is
//! shared by one call), each group is one `simulate_batch` call, and the results go back in
//! the scenarios' order. A whole-group error (packing, device) is retried deployment by
//! deployment, so that a row's result never depends on the other rows of its batch: a
//! deployment the kernel cannot take fails alone, with the error as its reason.

use super::backend::{panic_message, Backend, DeploymentResult};
use crate::backend::choice::precision_name;
use crate::backend::gpu::simulate::{same_settings, simulate_batch, GpuRun, GpuSimOptions};
use crate::backend::gpu::{GpuContext, GpuError, Precision};
use crate::failure::FailKind;
use crate::model::Model;
use crate::scenario::{Scenario, SolverChoice};

/// Deployments per `run_batch` call by default.
pub const GPU_BATCH_SIZE: usize = 1024;

/// Runs sweeps' deployments on a GPU adapter (lavapipe included).
#[derive(Debug, Clone)]
pub struct GpuBackend {
    pub ctx: &'static GpuContext,
    pub precision: Precision,
    /// Overrides every scenario's `simulation.solver`.
    pub solver: Option<SolverChoice>,
    /// Deployments per `run_batch` call (the runner's batch).
    pub batch_size: usize,
    /// Step attempts per deployment per dispatch (see [`GpuSimOptions`]).
    pub steps_per_dispatch: u32,
}

impl GpuBackend {
    pub fn new(
        ctx: &'static GpuContext,
        precision: Precision,
        solver: Option<SolverChoice>,
    ) -> Self {
        GpuBackend {
            ctx,
            precision,
            solver,
            batch_size: GPU_BATCH_SIZE,
            steps_per_dispatch: GpuSimOptions::default().steps_per_dispatch,
        }
    }

    fn options(&self) -> GpuSimOptions {
        GpuSimOptions {
            precision: self.precision,
            steps_per_dispatch: self.steps_per_dispatch,
            progress: false,
            // sweeps keep the per-link records (they come back regardless), not the series
            record_series: false,
            ..GpuSimOptions::default()
        }
    }

    /// One `simulate_batch` call; a panic becomes an error like any other.
    fn call(&self, models: &[&Model]) -> Result<Vec<GpuRun>, String> {
        let opts = self.options();
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            simulate_batch(self.ctx, models, &opts)
        })) {
            Ok(Ok(runs)) if runs.len() == models.len() => Ok(runs),
            Ok(Ok(runs)) => Err(format!(
                "GPU: {} runs for {} deployments",
                runs.len(),
                models.len()
            )),
            Ok(Err(e)) => Err(gpu_reason(&e)),
            Err(p) => Err(format!("panic: {}", panic_message(p.as_ref()))),
        }
    }

    /// Runs one group of models sharing their settings: one call, or on a whole-group error
    /// one call per model (each then fails or succeeds on its own).
    fn run_group(&self, models: &[&Model]) -> Vec<DeploymentResult> {
        let one = |r: Result<GpuRun, String>| match r {
            Ok(run) => DeploymentResult {
                summary: run.summary,
                links: run.links,
            },
            Err(reason) => DeploymentResult::failed(FailKind::Backend, reason),
        };
        match self.call(models) {
            Ok(runs) => runs.into_iter().map(|r| one(Ok(r))).collect(),
            Err(reason) if models.len() == 1 => vec![one(Err(reason))],
            Err(_) => models
                .iter()
                .map(|m| one(self.call(std::slice::from_ref(m)).map(|mut v| v.remove(0))))
                .collect(),
        }
    }
}

fn gpu_reason(e: &GpuError) -> String {
    format!("GPU: {e}")
}

impl Backend for GpuBackend {
    fn name(&self) -> String {
        "gpu".into()
    }
    fn precision(&self) -> String {
        precision_name(self.precision).into()
    }
    fn solver(&self) -> String {
        super::backend::solver_label(self.solver)
    }
    fn batch_size(&self) -> usize {
        self.batch_size.max(1)
    }
    fn max_workers(&self) -> usize {
        1
    }
    fn run_batch(&self, scenarios: &[Scenario]) -> Vec<DeploymentResult> {
        let mut results: Vec<Option<DeploymentResult>> = vec![None; scenarios.len()];
        let mut models: Vec<(usize, Model)> = Vec::with_capacity(scenarios.len());
        for (i, s) in scenarios.iter().enumerate() {
            let built = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Model::new(s)));
            match built {
                Ok(Ok(mut m)) => {
                    if let Some(solver) = self.solver {
                        m.solver = solver;
                    }
                    models.push((i, m));
                }
                Ok(Err(e)) => {
                    results[i] = Some(DeploymentResult::failed(
                        FailKind::InvalidModel,
                        format!("invalid model: {e}"),
                    ))
                }
                Err(p) => {
                    results[i] = Some(DeploymentResult::failed(
                        FailKind::Panic,
                        format!("panic: {}", panic_message(p.as_ref())),
                    ))
                }
            }
        }
        // groups of indices into `models`, in order of first appearance
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (k, (_, m)) in models.iter().enumerate() {
            match groups
                .iter_mut()
                .find(|g| same_settings(&models[g[0]].1, m))
            {
                Some(g) => g.push(k),
                None => groups.push(vec![k]),
            }
        }
        for g in groups {
            let refs: Vec<&Model> = g.iter().map(|&k| &models[k].1).collect();
            for (&k, r) in g.iter().zip(self.run_group(&refs)) {
                results[models[k].0] = Some(r);
            }
        }
        results
            .into_iter()
            .map(|r| {
                r.unwrap_or_else(|| {
                    DeploymentResult::failed(FailKind::Backend, "GPU backend: no result")
                })
            })
            .collect()
    }
}
