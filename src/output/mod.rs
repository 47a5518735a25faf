//! Outputs of a run: records, and their files (summary.json, CSVs, plots).

pub mod base64;
pub mod envelope_plot;
pub mod figure;
pub mod json;
pub mod labels;
pub mod plots;
pub mod records;
pub mod report_html;
pub mod summary;
pub mod tables;

pub use json::Engine;
pub use records::{
    EnvelopeRow, EventRecord, LinkRecord, Run, SnapshotRow, Status, Summary, TimeseriesRow,
};

use crate::model::Model;
use std::path::{Path, PathBuf};

/// The files [`write_run_outputs`] writes into its directory.
pub const RUN_FILES: &[&str] = &[
    "summary.json",
    "timeseries.csv",
    "snapshots.csv",
    "links.csv",
    "events.csv",
    "envelope.csv",
    "tension.png",
    "snapshots.png",
    "replay.html",
    "envelope.png",
];
// (and `wind.png` when the wind is not constant: `plots::wind_plot`)

/// Writing a run's outputs failed: which file and why.
#[derive(Debug)]
pub struct OutputError {
    pub path: PathBuf,
    pub reason: String,
}

impl std::fmt::Display for OutputError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write {}: {}", self.path.display(), self.reason)
    }
}

impl std::error::Error for OutputError {}

fn io_at(path: &Path) -> impl Fn(std::io::Error) -> OutputError + '_ {
    move |e| OutputError {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Writes every file of [`RUN_FILES`] into `dir` (created if missing, with its parents):
/// the summary, the five tables, the three figures (`tension.png` with this run alone) and the
/// 3-D replay, for a run of the CPU engine.
pub fn write_run_outputs(dir: &Path, model: &Model, run: &Run) -> Result<(), OutputError> {
    write_run_outputs_by(dir, model, run, &Engine::cpu())
}

/// [`write_run_outputs`] for a run computed by `engine` (recorded in `summary.json`). A GPU
/// run has no snapshots (empty `snapshots.csv`, the tracks alone in `snapshots.png`) nor an
/// envelope (`envelope.csv` with its header alone, `envelope.png` saying so) and may have NaN
/// in the fields the kernel does not track.
pub fn write_run_outputs_by(
    dir: &Path,
    model: &Model,
    run: &Run,
    engine: &Engine,
) -> Result<(), OutputError> {
    std::fs::create_dir_all(dir).map_err(io_at(dir))?;
    let p = |name: &str| dir.join(name);
    let path = p("summary.json");
    json::write_summary_by(&path, &run.summary, engine).map_err(io_at(&path))?;
    let path = p("timeseries.csv");
    tables::write_timeseries(&path, &run.timeseries).map_err(io_at(&path))?;
    let path = p("snapshots.csv");
    tables::write_snapshots(&path, &run.snapshots).map_err(io_at(&path))?;
    let path = p("links.csv");
    tables::write_links(&path, &run.links).map_err(io_at(&path))?;
    let path = p("events.csv");
    tables::write_events(&path, &run.events).map_err(io_at(&path))?;
    let path = p("envelope.csv");
    tables::write_envelope(&path, &run.envelope).map_err(io_at(&path))?;
    let label = tension_label(model);
    let path = p("tension.png");
    plots::tension_plot(&path, &[(label.as_str(), run)]).map_err(|e| OutputError {
        path: path.clone(),
        reason: e.0,
    })?;
    let path = p("snapshots.png");
    plots::snapshots_plot(&path, model, run).map_err(|e| OutputError {
        path: path.clone(),
        reason: e.0,
    })?;
    let path = p("replay.html");
    let title = run_title(model);
    let one = crate::replay::ReplayRun {
        label: title.clone(),
        model,
        run,
    };
    crate::replay::write_replay(&path, &title, &[one]).map_err(io_at(&path))?;
    let path = p("envelope.png");
    envelope_plot::envelope_plot(&path, model, run).map_err(|e| OutputError {
        path: path.clone(),
        reason: e.0,
    })?;
    // a wind that is not constant: its panel (the wind seen at Ĉ, mid-cable and the tip)
    if run.timeseries.iter().any(|r| r.wind_seen_mps.is_some()) {
        let path = p("wind.png");
        plots::wind_plot(&path, run).map_err(|e| OutputError {
            path: path.clone(),
            reason: e.0,
        })?;
    }
    Ok(())
}

/// A run's name on pages: the scenario's name, else "cablesweep run".
pub fn run_title(model: &Model) -> String {
    if model.scenario.name.is_empty() {
        "cablesweep run".to_string()
    } else {
        model.scenario.name.clone()
    }
}

/// The legend label of a run on the tension plot: "T̄ = 4 N".
pub fn tension_label(model: &Model) -> String {
    format!("T̄ = {} N", model.tension_limit)
}
