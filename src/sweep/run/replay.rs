//! `cablesweep sweep SWEEP.toml --out DIR --replay SAMPLE`: re-runs one sample of a sweep on
//! the CPU reference with everything recorded, into `DIR/sample-SAMPLE/`, with the outputs of
//! `run` (summary, tables, figures and `replay.html`). A sweep stores only summaries and
//! per-link peaks, so the replay is computed again: the same sampler and scenario builder as
//! the sweep (`plan::sampler`), hence the same deployment — with the same `--samples`, since
//! a Latin hypercube's or Sobol' points depend on the sample count.

use crate::model::Model;
use crate::scenario::SolverChoice;
use crate::simulate::{simulate, RunOptions};
use crate::sweep::error::SweepError;
use crate::sweep::plan::sampler::{build_scenario, Sampler};
use crate::sweep::plan::SweepSpec;
use std::path::{Path, PathBuf};

/// Re-runs sample `index` of `spec` and writes its run outputs under `out`; returns the
/// directory and whether the run ended "ok".
pub fn replay_sample(
    spec: &SweepSpec,
    index: u64,
    out: &Path,
    solver: Option<SolverChoice>,
    progress: bool,
) -> Result<(PathBuf, bool), SweepError> {
    if spec.design.is_adaptive() {
        return Err(SweepError::spec(
            "--replay",
            "an adaptive (subset or importance) sweep's samples are drawn round by round from \
             the rows before; they have no index to re-run",
        ));
    }
    if spec.analytic.is_some() {
        return Err(SweepError::spec(
            "--replay",
            "an analytic sweep evaluates a formula, there is no deployment to replay",
        ));
    }
    if index >= spec.samples {
        return Err(SweepError::spec(
            "--replay",
            format!(
                "sample {index} is not in the sweep: it has {} samples (0 to {})",
                spec.samples,
                spec.samples.saturating_sub(1)
            ),
        ));
    }
    let sample = Sampler::new(spec).sample(spec, index);
    let (_, scenario) = build_scenario(spec, &sample);
    let scenario = scenario.map_err(|e| {
        SweepError::spec(
            "--replay",
            format!("sample {index} is no valid scenario (its row is `invalid`): {e}"),
        )
    })?;
    let model = Model::from_valid(&scenario)
        .map_err(|e| SweepError::spec("--replay", format!("sample {index}: invalid model: {e}")))?;
    let run = simulate(
        &model,
        &RunOptions {
            solver,
            record: true,
            progress,
            sampled_extremes: false,
        },
    );
    let dir = out.join(format!("sample-{index}"));
    crate::output::write_run_outputs(&dir, &model, &run)
        .map_err(|e| SweepError::other(e.to_string()))?;
    Ok((dir, run.summary.status.is_ok()))
}
