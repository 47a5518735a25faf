//! The results table (one row per deployment, in sample order, no wall-clock fields) as CSV,
//! converted to Parquet once complete; and `manifest.json`.

use crate::output::Summary;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::convergence::Stopped;
use crate::sweep::plan::columns::{
    fmt_f64, fmt_value, metric_cells, Cell, Columns, METRIC_COLUMNS,
};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One row of the results.
#[derive(Debug, Clone, PartialEq)]
pub struct ResultRow {
    pub sample: u64,
    pub seed: u64,
    /// Applied parameter values, in parameter order.
    pub values: Vec<toml::Value>,
    /// "ok", "failed" (the engine's reason) or "invalid" (the sampled scenario is invalid).
    pub status: String,
    pub reason: String,
    /// None for invalid rows (empty metric cells).
    pub summary: Option<Summary>,
    pub weibull_risk: Option<f64>,
    /// The deployment's per-link peak tensions (for `links.csv`; not a results column).
    pub links: Vec<crate::output::LinkRecord>,
    /// An analytic base's function value (its `y` column; None for the engine's rows).
    pub value: Option<f64>,
}

impl ResultRow {
    pub fn record(&self, columns: &Columns) -> Vec<String> {
        let mut out = Vec::with_capacity(columns.names.len());
        out.push(self.sample.to_string());
        out.push(self.seed.to_string());
        out.extend(self.values.iter().map(fmt_value));
        out.push(self.status.clone());
        out.push(self.reason.replace(['\n', '\r'], " "));
        if columns.analytic {
            out.push(self.value.map(fmt_f64).unwrap_or_default());
            return out;
        }
        match &self.summary {
            Some(s) => out.extend(metric_cells(s).into_iter().map(|c| match c {
                Cell::U64(u) => u.to_string(),
                Cell::F64(x) => fmt_f64(x),
                Cell::OptF64(x) => x.map(fmt_f64).unwrap_or_default(),
                Cell::OptU64(x) => x.map(|u| u.to_string()).unwrap_or_default(),
                Cell::Bool(b) => b.to_string(),
                Cell::Str(s) => s,
            })),
            None => out.extend(std::iter::repeat_n(String::new(), METRIC_COLUMNS.len())),
        }
        if columns.weibull {
            out.push(self.weibull_risk.map(fmt_f64).unwrap_or_default());
        }
        out
    }
}

/// Formats one row as a CSV line (with its newline).
pub fn csv_line(row: &ResultRow, columns: &Columns) -> String {
    csv_line_of(&row.record(columns))
}

/// Formats fields as one CSV line (with its newline), quoted as the results file is.
pub fn csv_line_of<S: AsRef<[u8]>>(fields: &[S]) -> String {
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    w.write_record(fields).expect("in-memory write");
    String::from_utf8(w.into_inner().expect("in-memory write")).expect("utf-8")
}

/// The leading sample index of a CSV line.
pub fn line_sample(line: &str) -> Option<u64> {
    line.split(',').next()?.trim().parse().ok()
}

/// `manifest.json`: everything about a run that is not a result (wall-clock times included).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    pub cablesweep_version: String,
    pub sweep_name: String,
    pub sweep_hash: String,
    pub design: String,
    pub seed: u64,
    /// Samples of the whole sweep.
    pub samples: u64,
    /// "K/N", or null for the whole sweep.
    pub shard: Option<String>,
    /// Rows this directory holds when complete.
    pub rows_expected: u64,
    pub rows_done: u64,
    pub complete: bool,
    pub backend: String,
    pub precision: String,
    pub solver: String,
    pub threads: usize,
    pub batch_size: usize,
    pub ok: u64,
    pub failed: u64,
    pub invalid: u64,
    /// Wall time over all (resumed) runs, s.
    pub wall_s: f64,
    pub runs: u32,
    pub started_unix_s: f64,
    pub updated_unix_s: f64,
    /// Where `--target-cov` stopped the run (then `samples` is the rows kept, and the sweep
    /// hash that of `--samples` = those rows).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stopped: Option<Stopped>,
}

pub fn unix_now() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs_f64())
        .unwrap_or(0.0)
}

impl Manifest {
    pub fn read(dir: &Path) -> Result<Manifest, SweepError> {
        let path = dir.join("manifest.json");
        let text = std::fs::read_to_string(&path).map_err(io_err(&path))?;
        serde_json::from_str(&text)
            .map_err(|e| SweepError::other(format!("{}: {e}", path.display())))
    }

    /// Writes atomically (temporary file + rename; the temporary removed on failure).
    pub fn write(&self, dir: &Path) -> Result<(), SweepError> {
        let path = dir.join("manifest.json");
        let tmp = TempFile::new(dir.join("manifest.json.tmp"));
        let text = serde_json::to_string_pretty(self).expect("manifest serialises") + "\n";
        std::fs::write(tmp.path(), text).map_err(io_err(tmp.path()))?;
        tmp.commit(&path)
    }

    /// Everything besides the sweep file that changes a row: rows differing in any of these
    /// must not share one results table. (field named in messages, value).
    pub fn identity(&self) -> [(&'static str, &str); 5] {
        [
            ("sweep file", &self.sweep_hash),
            ("--solver", &self.solver),
            ("--backend", &self.backend),
            ("--precision", &self.precision),
            ("cablesweep_version", &self.cablesweep_version),
        ]
    }

    /// The first identity field in which `other` differs: (field, self's value, other's).
    pub fn identity_difference(&self, other: &Manifest) -> Option<(&'static str, String, String)> {
        self.identity()
            .into_iter()
            .zip(other.identity())
            .find(|((_, a), (_, b))| a != b)
            .map(|((f, a), (_, b))| (f, a.to_string(), b.to_string()))
    }
}

/// A file written under a temporary name and renamed into place; removed if dropped before
/// [`TempFile::commit`] (an error on any path), so no `*.tmp` outlives a failed run. (A
/// SIGKILL leaves it: the next run of the directory removes it under the lock.)
#[derive(Debug)]
pub struct TempFile {
    path: std::path::PathBuf,
    done: bool,
}

impl TempFile {
    pub fn new(path: std::path::PathBuf) -> TempFile {
        TempFile { path, done: false }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Renames it to `to`.
    pub fn commit(mut self, to: &Path) -> Result<(), SweepError> {
        std::fs::rename(&self.path, to).map_err(io_err(to))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for TempFile {
    fn drop(&mut self) {
        if !self.done {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

/// The temporary files of a results directory (removed when a run takes it over).
pub const TEMP_FILES: &[&str] = &[
    "manifest.json.tmp",
    "results.parquet.tmp",
    "results.csv.tmp",
];
