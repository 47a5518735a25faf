//! The backend of an analytic base (`[base] kind = "analytic"`, `plan::analytic`).

use super::{Backend, DeploymentResult};
use crate::failure::FailKind;
use crate::scenario::ValidScenario;

/// The backend of an analytic sweep, as the manifest names it. It runs no scenarios: the
/// runner evaluates an analytic base's rows itself (`run::rows::evaluate_row`), from the values.
#[derive(Debug, Clone, Copy, Default)]
pub struct AnalyticBackend;

impl Backend for AnalyticBackend {
    fn name(&self) -> String {
        "analytic".into()
    }
    fn solver(&self) -> String {
        "none".into()
    }
    fn batch_size(&self) -> usize {
        // Rows cost nanoseconds: large batches keep the workers' claims cheap.
        256
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        scenarios
            .iter()
            .map(|_| {
                DeploymentResult::failed(
                    FailKind::Backend,
                    "the analytic backend runs no scenarios (only an analytic base)",
                )
            })
            .collect()
    }
}
