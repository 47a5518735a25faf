//! Evaluation at given parameter values: the rows a sweep computes for the samples it draws,
//! computed for values a caller chooses (the Python package's `cablesweep.evaluate`, and
//! through it OpenTURNS and SALib).
//!
//! The rows come from [`rows_of_samples`], the function every sweep's rows come from (plain
//! runs, subset simulation, importance sampling), so a row evaluated here is bit for bit the
//! sweep's row for the same values and seed.

use super::rows::{rows_of_samples, TurbulenceSeeds};
use crate::sweep::backend::Backend;
use crate::sweep::error::SweepError;
use crate::sweep::plan::columns::{metric_cells, Cell, ColKind, METRIC_COLUMNS};
use crate::sweep::plan::lookup;
use crate::sweep::plan::sampler::Sample;
use crate::sweep::plan::SweepSpec;
use crate::sweep::random::sequence::sample_seed;
use crate::sweep::store::results::ResultRow;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::Mutex;

/// What to evaluate: a base scenario and the dotted scenario paths (as in `--set` and a
/// sweep's `[[parameter]] path`) whose values each point gives. Built as a sweep of
/// `distribution = "fixed"` parameters, so the base, the paths and the wind's form go
/// through the sweep file's own checks.
#[derive(Debug, Clone)]
pub struct Evaluation {
    pub spec: SweepSpec,
    /// Per path: an integer field the base leaves out (integral values go in as integers).
    integer: Vec<bool>,
}

/// A sweep error about parameter `i` names its path instead (`parameter.1.path` →
/// `environment.wind.speed_mps`): the caller gave paths, not a sweep file.
fn name_path(e: SweepError, paths: &[String]) -> SweepError {
    match e {
        SweepError::Spec { field, reason } => {
            let path = field
                .strip_prefix("parameter.")
                .and_then(|rest| rest.split('.').next())
                .and_then(|i| i.parse::<usize>().ok())
                .and_then(|i| paths.get(i));
            match path {
                Some(p) => SweepError::spec(p.clone(), reason),
                None => SweepError::Spec { field, reason },
            }
        }
        other => other,
    }
}

impl Evaluation {
    /// `base`: a scenario file, or None for the embedded paper example. Unknown paths (not in
    /// the scenario schema) and paths given twice are refused, naming the path.
    pub fn new(base: Option<&Path>, paths: &[String]) -> Result<Evaluation, SweepError> {
        let base_text = match base {
            Some(p) => std::fs::read_to_string(p).map_err(|e| SweepError::io(p, e))?,
            None => crate::scenario::PAPER_EXAMPLE_TOML.to_string(),
        };
        Self::from_scenario_text(&base_text, paths)
    }

    /// [`Evaluation::new`] from a scenario's TOML text.
    pub fn from_scenario_text(base_text: &str, paths: &[String]) -> Result<Evaluation, SweepError> {
        let base_tree: toml::Value = toml::from_str(base_text)
            .map_err(|e| SweepError::spec("base", format!("not valid TOML: {}", e.message())))?;
        if let Some(p) = paths.iter().find(|p| p.trim().is_empty()) {
            return Err(SweepError::spec("paths", format!("an empty path `{p}`")));
        }
        // The values only let the sweep check the paths against the schema: the base's own
        // where it has one, else a float, else (an integer field the base leaves out) an
        // integer; such a path then takes integral values as integers, as a sweep's
        // `distribution = "fixed"` does.
        let mut values: Vec<toml::Value> = paths
            .iter()
            .map(|p| {
                lookup(&base_tree, p)
                    .filter(|v| v.is_float() || v.is_integer())
                    .cloned()
                    .unwrap_or(toml::Value::Float(1.0))
            })
            .collect();
        let mut integer = vec![false; paths.len()];
        loop {
            match Self::spec_of(base_text, paths, &values) {
                Ok(spec) => return Ok(Evaluation { spec, integer }),
                Err(SweepError::Spec { field, reason }) => {
                    // A float where the schema wants an integer: try an integer there.
                    let i = field
                        .strip_prefix("parameter.")
                        .and_then(|r| r.strip_suffix(".value"))
                        .and_then(|i| i.parse::<usize>().ok());
                    match i {
                        Some(i)
                            if values[i].is_float() && lookup(&base_tree, &paths[i]).is_none() =>
                        {
                            values[i] = toml::Value::Integer(1);
                            integer[i] = true;
                        }
                        _ => return Err(name_path(SweepError::Spec { field, reason }, paths)),
                    }
                }
                Err(e) => return Err(e),
            }
        }
    }

    /// The sweep of `paths` at fixed `values` over the base.
    fn spec_of(
        base_text: &str,
        paths: &[String],
        values: &[toml::Value],
    ) -> Result<SweepSpec, SweepError> {
        let mut root = toml::Table::new();
        root.insert("name".into(), "evaluate".into());
        root.insert("design".into(), "monte-carlo".into());
        root.insert("samples".into(), toml::Value::Integer(1));
        let mut base = toml::Table::new();
        base.insert("inline".into(), base_text.into());
        root.insert("base".into(), toml::Value::Table(base));
        let parameters = paths
            .iter()
            .zip(values)
            .map(|(path, value)| {
                let mut p = toml::Table::new();
                p.insert("path".into(), path.as_str().into());
                p.insert("distribution".into(), "fixed".into());
                p.insert("value".into(), value.clone());
                toml::Value::Table(p)
            })
            .collect();
        root.insert("parameter".into(), toml::Value::Array(parameters));
        let text = toml::to_string(&root).map_err(|e| SweepError::other(e.to_string()))?;
        SweepSpec::from_toml_str(&text, Path::new("."))
    }

    /// The number of values per point.
    pub fn dims(&self) -> usize {
        self.spec.parameters.len()
    }

    /// Checks `values` (row-major, `dims()` per point) and `seeds` (one per point, if given):
    /// a length that is no multiple of the paths, a non-finite value (named by its path and
    /// row) or a seed count that is not the row count is an error.
    pub fn check(&self, values: &[f64], seeds: Option<&[u64]>) -> Result<usize, SweepError> {
        let d = self.dims();
        if d == 0 {
            return Err(SweepError::spec("paths", "no paths: give at least one"));
        }
        if !values.len().is_multiple_of(d) {
            return Err(SweepError::spec(
                "X",
                format!("{} values are not rows of {d} (one per path)", values.len()),
            ));
        }
        let n = values.len() / d;
        if let Some((k, x)) = values.iter().enumerate().find(|(_, x)| !x.is_finite()) {
            return Err(SweepError::spec(
                self.spec.parameters[k % d].path.clone(),
                format!("row {}: the value {x} is not a finite number", k / d),
            ));
        }
        if let Some(s) = seeds {
            if s.len() != n {
                return Err(SweepError::spec(
                    "seeds",
                    format!("{} seeds for {n} rows", s.len()),
                ));
            }
        }
        Ok(n)
    }

    /// The sample of point `row`: its values, and its seed (given, or the sweep's seed of
    /// index `row` with the scenario's turbulence seed kept).
    fn sample(&self, values: &[f64], seeds: Option<&[u64]>, row: usize) -> Sample {
        let d = self.dims();
        Sample {
            index: row as u64,
            seed: seeds.map_or_else(|| sample_seed(self.spec.seed, row as u64), |s| s[row]),
            values: values[row * d..(row + 1) * d]
                .iter()
                .zip(&self.integer)
                .map(|(&x, &int)| {
                    if int && x.fract() == 0.0 && x.abs() < 9.0e15 {
                        toml::Value::Integer(x as i64)
                    } else {
                        toml::Value::Float(x)
                    }
                })
                .collect(),
        }
    }
}

/// Evaluates every point of `values` (row-major, [`Evaluation::dims`] per point) on
/// `backend`, in parallel on `threads` rayon workers (None: all cores), and returns one row
/// per point in order. With `seeds` (a sweep's `seed` column) each point draws its
/// turbulence seed as that sweep's sample did, so its row is that sweep's row bit for bit;
/// without, the scenario's seed is kept.
///
/// `cancel` stops it between batches: Ok(None) then (the deployments in flight finish
/// first). A failed deployment is a row (status `failed` with its reason), never an error.
pub fn evaluate(
    evaluation: &Evaluation,
    backend: &dyn Backend,
    values: &[f64],
    seeds: Option<&[u64]>,
    threads: Option<usize>,
    cancel: &AtomicBool,
) -> Result<Option<Vec<ResultRow>>, SweepError> {
    let n = evaluation.check(values, seeds)?;
    if threads == Some(0) {
        return Err(SweepError::spec("threads", "must be ≥ 1"));
    }
    let turbulence = if seeds.is_some() {
        TurbulenceSeeds::PerSample
    } else {
        TurbulenceSeeds::Scenario
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| SweepError::other(format!("thread pool: {e}")))?;
    let workers = pool.current_num_threads().min(backend.max_workers()).max(1);
    let batch = backend.batch_size().max(1);
    let next = AtomicUsize::new(0);
    let parts: Mutex<Vec<(usize, Vec<ResultRow>)>> = Mutex::new(Vec::new());
    pool.scope(|s| {
        for _ in 0..workers {
            let (next, parts) = (&next, &parts);
            s.spawn(move |_| loop {
                if cancel.load(Ordering::Relaxed) {
                    break;
                }
                let start = next.fetch_add(batch, Ordering::Relaxed);
                if start >= n {
                    break;
                }
                let end = (start + batch).min(n);
                let samples = (start..end)
                    .map(|r| evaluation.sample(values, seeds, r))
                    .collect();
                let rows = rows_of_samples(&evaluation.spec, backend, samples, turbulence);
                parts.lock().expect("no panic holds it").push((start, rows));
            });
        }
    });
    if cancel.load(Ordering::Relaxed) {
        return Ok(None);
    }
    let mut parts = parts.into_inner().expect("no panic holds it");
    parts.sort_by_key(|(start, _)| *start);
    Ok(Some(parts.into_iter().flat_map(|(_, rows)| rows).collect()))
}

/// One metric column of evaluated rows: numbers (integers and booleans as f64, NaN where the
/// row is not `ok`), or the text metrics (`fail_kind`, `health_note`; None for invalid rows).
#[derive(Debug, Clone, PartialEq)]
pub enum MetricColumn {
    Numbers(Vec<f64>),
    Texts(Vec<Option<String>>),
}

/// The position of a metric among [`METRIC_COLUMNS`]; an unknown name is an error naming it.
pub fn metric_index(name: &str) -> Result<usize, SweepError> {
    METRIC_COLUMNS
        .iter()
        .position(|(n, _)| *n == name)
        .ok_or_else(|| {
            let known: Vec<&str> = METRIC_COLUMNS.iter().map(|(n, _)| *n).collect();
            SweepError::spec(
                name,
                format!("unknown metric (expected one of: {})", known.join(", ")),
            )
        })
}

/// The columns of `metrics` (indices from [`metric_index`]) over `rows`.
pub fn metric_columns(rows: &[ResultRow], metrics: &[usize]) -> Vec<MetricColumn> {
    let cells: Vec<Option<Vec<Cell>>> = rows
        .iter()
        .map(|r| r.summary.as_ref().map(metric_cells))
        .collect();
    metrics
        .iter()
        .map(|&m| match METRIC_COLUMNS[m].1 {
            ColKind::Str => MetricColumn::Texts(
                cells
                    .iter()
                    .map(|c| match c.as_ref().map(|c| &c[m]) {
                        Some(Cell::Str(s)) => Some(s.clone()),
                        _ => None,
                    })
                    .collect(),
            ),
            _ => MetricColumn::Numbers(
                rows.iter()
                    .zip(&cells)
                    .map(
                        |(r, c)| match (r.status.as_str(), c.as_ref().map(|c| &c[m])) {
                            ("ok", Some(cell)) => cell_number(cell),
                            _ => f64::NAN,
                        },
                    )
                    .collect(),
            ),
        })
        .collect()
}

fn cell_number(c: &Cell) -> f64 {
    match c {
        Cell::U64(u) => *u as f64,
        Cell::F64(x) => *x,
        Cell::OptF64(x) => x.unwrap_or(f64::NAN),
        Cell::OptU64(x) => x.map_or(f64::NAN, |u| u as f64),
        Cell::Bool(b) => f64::from(u8::from(*b)),
        Cell::Str(_) => f64::NAN,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_path() {
        let paths = vec!["platform_c.tension_limit_n".into(), "no.such.field".into()];
        let e = Evaluation::new(None, &paths).unwrap_err();
        assert_eq!(e.field(), Some("no.such.field"), "{e}");
        let ok = Evaluation::new(None, &paths[..1]).unwrap();
        let e = ok.check(&[4.0, f64::NAN], None).unwrap_err();
        assert_eq!(e.field(), Some("platform_c.tension_limit_n"), "{e}");
        assert!(e.to_string().contains("row 1"), "{e}");
        assert_eq!(metric_index("max_tension_n").unwrap(), 7);
        assert_eq!(
            metric_index("max_tension").unwrap_err().field(),
            Some("max_tension")
        );
    }
}
