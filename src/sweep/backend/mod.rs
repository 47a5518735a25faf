//! Backends run batches of deployments. The CPU backend runs `cablesweep::simulate` (the
//! runner spreads batches over a rayon pool); the GPU backend ([`gpu`]) takes
//! large batches on one worker; tests use cheap fakes where the physics is irrelevant.

pub mod analytic;
pub mod gpu;

use crate::failure::FailKind;
use crate::output::{LinkRecord, Status, Summary};
use crate::scenario::{SolverChoice, ValidScenario};
use crate::{Model, RunOptions};

/// What a sweep keeps of one deployment.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DeploymentResult {
    /// `status` "ok" or "failed" with `reason`.
    pub summary: Summary,
    /// Per-link peak tensions (for the Weibull strength model).
    pub links: Vec<LinkRecord>,
}

impl DeploymentResult {
    /// A failed deployment (nothing simulated).
    pub fn failed(kind: FailKind, reason: impl Into<String>) -> Self {
        DeploymentResult {
            summary: Summary {
                status: Status::Failed,
                fail_kind: kind.name().into(),
                reason: reason.into(),
                ..Summary::default()
            },
            links: Vec::new(),
        }
    }
}

/// Runs deployments. Implementations must be deterministic per scenario: a result may depend
/// only on the scenario, never on the batch it came in.
pub trait Backend: Sync {
    /// "cpu", "gpu", … (manifest.json).
    fn name(&self) -> String;
    /// "f64", "f32", … (manifest.json).
    fn precision(&self) -> String {
        "f64".into()
    }
    /// The solver recorded in the manifest.
    fn solver(&self) -> String {
        "auto".into()
    }
    /// Deployments per `run_batch` call.
    fn batch_size(&self) -> usize {
        1
    }
    /// Most concurrent `run_batch` calls (a GPU backend: 1).
    fn max_workers(&self) -> usize {
        usize::MAX
    }
    /// One result per scenario, in order (validated: a row that is not a valid scenario is
    /// recorded `invalid` before any backend sees it).
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult>;
}

/// The reference engine, one deployment per call on the calling (rayon) thread.
#[derive(Debug, Clone, Default)]
pub struct CpuBackend {
    pub solver: Option<SolverChoice>,
}

pub(crate) fn panic_message(e: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = e.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = e.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".into()
    }
}

/// The solver as the manifest records it ("scenario" when the scenarios' own solvers run).
pub fn solver_label(solver: Option<SolverChoice>) -> String {
    match solver {
        None => "scenario".into(),
        Some(SolverChoice::Auto) => "auto".into(),
        Some(SolverChoice::ThreePass) => "three-pass".into(),
        Some(SolverChoice::Stable) => "stable".into(),
    }
}

/// Runs one scenario on the CPU engine; model errors and panics become failed results.
pub fn run_one_cpu(scenario: &ValidScenario, solver: Option<SolverChoice>) -> DeploymentResult {
    let options = RunOptions {
        solver,
        record: false,
        progress: false,
        sampled_extremes: false,
    };
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        Model::from_valid(scenario).map(|model| crate::simulate(&model, &options))
    }));
    match outcome {
        Ok(Ok(run)) => DeploymentResult {
            summary: run.summary,
            links: run.links,
        },
        Ok(Err(e)) => {
            DeploymentResult::failed(FailKind::InvalidModel, format!("invalid model: {e}"))
        }
        Err(p) => DeploymentResult::failed(
            FailKind::Panic,
            format!("panic: {}", panic_message(p.as_ref())),
        ),
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        "cpu".into()
    }
    fn solver(&self) -> String {
        solver_label(self.solver)
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|s| run_one_cpu(s, self.solver))
            .collect()
    }
}
