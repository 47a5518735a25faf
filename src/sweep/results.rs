//! The results table (one row per deployment, in sample order, no wall-clock fields) as CSV,
//! converted to Parquet once complete; and `manifest.json`.

use super::spec::{Distribution, Mode, ParamKind, SweepSpec};
use super::{io_err, SweepError};
use crate::output::Summary;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The type of a results column (for Parquet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColKind {
    U64,
    I64,
    F64,
    Str,
    /// `true` / `false` in CSV, BOOLEAN in Parquet.
    Bool,
    /// An array parameter: TOML (`[20.0, 0.0, 20.0]`) in CSV, list<double> in Parquet.
    ListF64,
}

/// One cell of a row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    U64(u64),
    F64(f64),
    OptF64(Option<f64>),
    OptU64(Option<u64>),
    Bool(bool),
    Str(String),
}

trait IntoCell {
    fn cell(&self) -> Cell;
}
impl IntoCell for f64 {
    fn cell(&self) -> Cell {
        Cell::F64(*self)
    }
}
impl IntoCell for String {
    fn cell(&self) -> Cell {
        Cell::Str(self.replace(['\n', '\r'], " "))
    }
}
impl IntoCell for bool {
    fn cell(&self) -> Cell {
        Cell::Bool(*self)
    }
}
impl IntoCell for Option<f64> {
    fn cell(&self) -> Cell {
        Cell::OptF64(*self)
    }
}
impl IntoCell for Option<u64> {
    fn cell(&self) -> Cell {
        Cell::OptU64(*self)
    }
}
impl IntoCell for u32 {
    fn cell(&self) -> Cell {
        Cell::U64(*self as u64)
    }
}
impl IntoCell for u64 {
    fn cell(&self) -> Cell {
        Cell::U64(*self)
    }
}

macro_rules! metrics {
    ($($name:ident : $kind:ident),* $(,)?) => {
        /// The summary metrics of a row, in column order (every `Summary` field but
        /// `status`, `reason` and the wall-clock `wall_s`).
        pub const METRIC_COLUMNS: &[(&str, ColKind)] = &[$((stringify!($name), ColKind::$kind)),*];
        /// The metric cells of a summary, in [`METRIC_COLUMNS`] order.
        pub fn metric_cells(s: &Summary) -> Vec<Cell> {
            vec![$(s.$name.cell()),*]
        }
    };
}

metrics! {
    fail_kind: Str,
    fail_t_s: F64,
    max_tension_c_n: F64,
    container_empty_s: F64,
    payout_c_m: F64,
    links_c: U64,
    links_p: U64,
    max_tension_n: F64,
    t_max_tension_s: F64,
    max_tension_link_id: U64,
    max_tension_arc_m: F64,
    min_tension_n: F64,
    t_min_tension_s: F64,
    min_tension_link_id: U64,
    compression: Bool,
    health_note: Str,
    container_emptied: Bool,
    max_tension_before_empty_n: F64,
    max_tension_after_empty_n: F64,
    arrest_impulse_n_s: F64,
    min_clearance_p_m: F64,
    min_clearance_c_m: F64,
    t_max_tension_c_s: F64,
    payout_start_s: F64,
    payout_p_m: F64,
    arrest_energy_loss_j: F64,
    max_tip_drift_m: F64,
    max_rod_drift: F64,
    max_turning_rad: F64,
    max_three_pass_residual: F64,
    n_links_end: U64,
    events: U64,
    t_end_s: F64,
    steps: U64,
    rejected_steps: U64,
    rhs_evals: U64,
    extreme_probe_evals: U64,
    three_pass_solves: U64,
    stable_solves: U64,
    negative_release_speed_steps: U64,
}

/// Summary fields that are not metric columns.
pub const NON_METRIC_FIELDS: &[&str] = &["status", "reason", "wall_s"];

/// The per-deployment Weibull risk of rupture Σ (L_i/L_ref)(T_i/σ₀)^m (with
/// `[reliability.weibull]`); P_f = 1 − exp(−risk).
pub const WEIBULL_RISK_COLUMN: &str = "weibull_risk";

/// The bookkeeping columns of a subset simulation, after the metrics (`super::subset`):
/// its level, chain and step, the row whose state the candidate was proposed from (empty on
/// level 0), and the row holding the chain's state after it. (`seed` is the stream of the
/// row's (level, chain).)
pub const SUBSET_COLUMNS: &[&str] = &["level", "chain", "step", "parent", "state"];

/// The columns of a sweep's results, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub names: Vec<String>,
    pub kinds: Vec<ColKind>,
    /// Index of the first metric column.
    pub first_metric: usize,
    pub weibull: bool,
    /// An analytic base: the only metric is its value (`y`), not the engine's summary.
    pub analytic: bool,
}

fn value_kind(values: &[toml::Value]) -> ColKind {
    let number = |v: &toml::Value| v.is_integer() || v.is_float();
    if values
        .iter()
        .all(|v| v.as_array().is_some_and(|a| a.iter().all(number)))
    {
        ColKind::ListF64
    } else if values.iter().all(|v| v.is_integer()) {
        ColKind::I64
    } else if values.iter().all(|v| v.is_integer() || v.is_float()) {
        ColKind::F64
    } else {
        ColKind::Str
    }
}

impl Columns {
    pub fn for_spec(spec: &SweepSpec) -> Columns {
        let mut names = vec!["sample".to_string(), "seed".to_string()];
        let mut kinds = vec![ColKind::U64, ColKind::U64];
        for p in &spec.parameters {
            names.push(p.path.clone());
            let base_int = matches!(p.base_value, Some(toml::Value::Integer(_)));
            kinds.push(match (&p.kind, p.mode) {
                (_, Mode::Add | Mode::Scale) if base_int => ColKind::I64,
                (_, Mode::Add | Mode::Scale) => ColKind::F64,
                (ParamKind::Grid(v), _) => value_kind(v),
                (ParamKind::Dist(Distribution::Fixed(v)), _) => value_kind(std::slice::from_ref(v)),
                (ParamKind::Dist(Distribution::Choice { values, .. }), _) => value_kind(values),
                (ParamKind::Dist(_), _) if base_int => ColKind::I64,
                (ParamKind::Dist(_), _) => ColKind::F64,
            });
        }
        names.push("status".into());
        kinds.push(ColKind::Str);
        names.push("reason".into());
        kinds.push(ColKind::Str);
        let first_metric = names.len();
        if spec.analytic.is_some() {
            names.push(super::analytic::VALUE_COLUMN.into());
            kinds.push(ColKind::F64);
            // A subset sweep's bookkeeping follows the metrics here too.
            if spec.design == super::spec::Design::Subset {
                for n in SUBSET_COLUMNS {
                    names.push(n.to_string());
                    kinds.push(ColKind::U64);
                }
            }
            return Columns {
                names,
                kinds,
                first_metric,
                weibull: false,
                analytic: true,
            };
        }
        for (n, k) in METRIC_COLUMNS {
            names.push(n.to_string());
            kinds.push(*k);
        }
        let weibull = spec
            .reliability
            .as_ref()
            .is_some_and(|r| r.weibull.is_some());
        if weibull {
            names.push(WEIBULL_RISK_COLUMN.into());
            kinds.push(ColKind::F64);
        }
        if spec.design == super::spec::Design::Subset {
            for n in SUBSET_COLUMNS {
                names.push(n.to_string());
                kinds.push(ColKind::U64);
            }
        }
        Columns {
            names,
            kinds,
            first_metric,
            weibull,
            analytic: false,
        }
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The CSV header line (with its newline).
    pub fn header_line(&self) -> String {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(&self.names).expect("in-memory write");
        String::from_utf8(w.into_inner().expect("in-memory write")).expect("utf-8")
    }
}

/// Formats a float so that it parses back to the same value (shortest round trip).
pub fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}

/// Formats a parameter value for its column.
pub fn fmt_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => fmt_f64(*x),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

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
    pub stopped: Option<super::convergence::Stopped>,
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

pub use super::parquet_out::csv_to_parquet;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_columns_cover_the_summary() {
        let v = serde_json::to_value(Summary::default()).unwrap();
        let mut fields: Vec<String> = v
            .as_object()
            .unwrap()
            .keys()
            .filter(|k| !NON_METRIC_FIELDS.contains(&k.as_str()))
            .cloned()
            .collect();
        fields.sort();
        let mut cols: Vec<String> = METRIC_COLUMNS.iter().map(|(n, _)| n.to_string()).collect();
        cols.sort();
        assert_eq!(
            fields, cols,
            "a Summary field is missing from METRIC_COLUMNS (or vice versa)"
        );
    }

    #[test]
    fn floats_round_trip() {
        for x in [0.1, 1.0 / 3.0, 4.0, 1e-300, 6.02e23, -0.0] {
            assert_eq!(fmt_f64(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }
}
