//! The driver of one deployment: Kutta–Merson steps, event location and handling, health
//! checks and recording. (Implementation in progress.)

use crate::model::Model;
use crate::output::Run;
use crate::scenario::{Scenario, ScenarioError, SolverChoice};

/// Options of one run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Overrides the scenario's `simulation.solver`.
    pub solver: Option<SolverChoice>,
    /// Record the time series and snapshots (off in sweeps, which keep only the summary and
    /// the per-link records).
    pub record: bool,
    /// Show a progress bar on stderr.
    pub progress: bool,
}

/// Simulates one deployment. Never panics on numerical failure: the run's summary then has
/// status "failed" and a reason, with everything recorded up to the failure.
pub fn simulate(model: &Model, options: &RunOptions) -> Run {
    let _ = (model, options);
    todo!("simulate")
}

/// Builds the model and simulates.
pub fn run_scenario(scenario: &Scenario, options: &RunOptions) -> Result<Run, ScenarioError> {
    let model = Model::new(scenario)?;
    Ok(simulate(&model, options))
}
