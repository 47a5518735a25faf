//! `cablesweep._engine`: the thin pyo3 binding under the `cablesweep` Python package. Every
//! computation is the Rust library's (`cablesweep::sweep::evaluate` for the batches, the CLI's
//! own entry points for `sweep` and `report`); this file converts arguments and errors, runs
//! the work with the GIL released, and polls for Ctrl-C while it runs.

use cablesweep::backend::choice::{choose, BackendArg, Chosen, PrecisionArg};
use cablesweep::output::{json, tables, Engine};
use cablesweep::scenario::{load_scenario, PAPER_EXAMPLE_TOML};
use cablesweep::sweep::cli::{make_backend, EngineArgs};
use cablesweep::sweep::evaluate::{metric_columns, metric_index, MetricColumn};
use cablesweep::sweep::{evaluate, Backend, CpuBackend, Evaluation, SweepError};
use cablesweep::{Model, RunOptions};
use clap::Parser;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A bad argument (a sweep `Spec` error names its field) is a ValueError; the rest RuntimeError.
fn py_err(e: SweepError) -> PyErr {
    match &e {
        SweepError::Spec { field, reason } if !field.is_empty() => {
            PyValueError::new_err(format!("`{field}`: {reason}"))
        }
        SweepError::Spec { reason, .. } => PyValueError::new_err(reason.clone()),
        _ => PyRuntimeError::new_err(e.to_string()),
    }
}

/// How often the waiting thread looks for a signal (Ctrl-C), s.
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Runs `work` on a thread of its own with the GIL released, checking for signals every
/// [`SIGNAL_POLL`]; on one (KeyboardInterrupt) `cancel` is set, the work is waited for (it
/// stops between batches) and the signal's exception returned.
fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    std::thread::scope(|s| {
        let handle = s.spawn(work);
        loop {
            let finished = py.allow_threads(|| {
                let t0 = std::time::Instant::now();
                while !handle.is_finished() && t0.elapsed() < SIGNAL_POLL {
                    std::thread::sleep(Duration::from_millis(1));
                }
                handle.is_finished()
            });
            if finished {
                break;
            }
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                let _ = py.allow_threads(|| handle.join());
                return Err(e);
            }
        }
        py.allow_threads(|| handle.join())
            .map_err(|_| PyRuntimeError::new_err("the evaluation panicked"))
    })
}

fn backend_arg(name: &str) -> PyResult<BackendArg> {
    match name {
        "cpu" => Ok(BackendArg::Cpu),
        "gpu" => Ok(BackendArg::Gpu),
        "auto" => Ok(BackendArg::Auto),
        other => Err(PyValueError::new_err(format!(
            "`backend`: unknown backend `{other}` (expected cpu, gpu or auto)"
        ))),
    }
}

/// A base scenario and the paths its points set (`cablesweep.evaluate`'s engine).
#[pyclass(module = "cablesweep._engine", frozen)]
struct Evaluator {
    evaluation: Evaluation,
    paths: Vec<String>,
}

#[pymethods]
impl Evaluator {
    /// `base`: a scenario file, or None for the embedded paper example; `paths`: dotted
    /// scenario paths. ValueError naming the path for one the schema lacks.
    #[new]
    #[pyo3(signature = (base, paths))]
    fn new(base: Option<std::path::PathBuf>, paths: Vec<String>) -> PyResult<Self> {
        let evaluation = Evaluation::new(base.as_deref(), &paths).map_err(py_err)?;
        Ok(Evaluator { evaluation, paths })
    }

    #[getter]
    fn paths(&self) -> Vec<String> {
        self.paths.clone()
    }

    /// Evaluates `values` (row-major, len(paths) per row): returns (status, reason, one
    /// column per metric: a list of floats, NaN where the row is not ok, or of str/None).
    #[pyo3(signature = (values, metrics, seeds=None, backend="cpu", threads=None))]
    fn evaluate<'py>(
        &self,
        py: Python<'py>,
        values: Vec<f64>,
        metrics: Vec<String>,
        seeds: Option<Vec<u64>>,
        backend: &str,
        threads: Option<usize>,
    ) -> PyResult<(Vec<String>, Vec<String>, Vec<PyObject>)> {
        let metric_ids = metrics
            .iter()
            .map(|m| metric_index(m))
            .collect::<Result<Vec<_>, _>>()
            .map_err(py_err)?;
        self.evaluation
            .check(&values, seeds.as_deref())
            .map_err(py_err)?;
        let engine: Box<dyn Backend> = match backend_arg(backend)? {
            BackendArg::Cpu => Box::new(CpuBackend {
                solver: self.evaluation.spec.solver,
            }),
            b => {
                let args = EngineArgs {
                    backend: b,
                    precision: PrecisionArg::Auto,
                    solver: None,
                    threads,
                    samples: None,
                    quiet: true,
                };
                make_backend(&args, &self.evaluation.spec).map_err(py_err)?
            }
        };
        let cancel = AtomicBool::new(false);
        let engine = engine.as_ref();
        let rows = interruptible(py, &cancel, || {
            evaluate(
                &self.evaluation,
                engine,
                &values,
                seeds.as_deref(),
                threads,
                &cancel,
            )
        })?
        .map_err(py_err)?
        .ok_or_else(|| PyKeyboardInterrupt::new_err("evaluation cancelled"))?;
        let columns = metric_columns(&rows, &metric_ids)
            .into_iter()
            .map(|c| match c {
                MetricColumn::Numbers(v) => v.into_pyobject(py).map(|o| o.into_any().unbind()),
                MetricColumn::Texts(v) => v.into_pyobject(py).map(|o| o.into_any().unbind()),
            })
            .collect::<PyResult<Vec<_>>>()?;
        let (status, reason) = rows.into_iter().map(|r| (r.status, r.reason)).unzip();
        Ok((status, reason, columns))
    }
}

/// One deployment with everything recorded: (summary.json's text, timeseries.csv,
/// events.csv, links.csv), written by the run command's own writers.
#[pyfunction]
#[pyo3(signature = (text, source, sets, backend="cpu"))]
fn run(
    py: Python<'_>,
    text: Option<String>,
    source: String,
    sets: Vec<(String, String)>,
    backend: &str,
) -> PyResult<(String, String, String, String)> {
    let backend = backend_arg(backend)?;
    let text = text.unwrap_or_else(|| PAPER_EXAMPLE_TOML.to_string());
    let overrides = sets
        .into_iter()
        .map(|(path, value)| {
            cablesweep::scenario::try_parse_override_value(&value)
                .map(|v| (path.clone(), v))
                .map_err(|reason| PyValueError::new_err(format!("`{path}`: {reason}")))
        })
        .collect::<PyResult<Vec<_>>>()?;
    let scenario = load_scenario(&text, &source, &overrides)
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    let model = Model::from_valid(&scenario).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let options = RunOptions {
        solver: None,
        record: true,
        progress: false,
        sampled_extremes: false,
    };
    let chosen = choose(backend, PrecisionArg::Auto, true)
        .map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    let run = py.allow_threads(|| match chosen {
        Chosen::Cpu => Ok(cablesweep::simulate(&model, &options)),
        Chosen::Gpu { ctx, precision } => {
            cablesweep::cli::simulate_gpu(ctx, precision, &model, &options)
        }
    });
    let run = run.map_err(|e| PyRuntimeError::new_err(e.message))?;
    let engine = Engine {
        backend: chosen.backend_name().into(),
        precision: chosen.precision_name().into(),
    };
    // The tables through the files' own writers, so each is byte for byte the file.
    let dir = tempdir()?;
    let write = || -> std::io::Result<(String, String, String)> {
        let (ts, ev, li) = (
            dir.join("timeseries.csv"),
            dir.join("events.csv"),
            dir.join("links.csv"),
        );
        tables::write_timeseries(&ts, &run.timeseries)?;
        tables::write_events(&ev, &run.events)?;
        tables::write_links(&li, &run.links)?;
        Ok((
            std::fs::read_to_string(ts)?,
            std::fs::read_to_string(ev)?,
            std::fs::read_to_string(li)?,
        ))
    };
    let tables = write();
    let _ = std::fs::remove_dir_all(&dir);
    let (ts, ev, li) = tables.map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok((json::summary_file_json(&run.summary, &engine), ts, ev, li))
}

/// A fresh private directory under the system's temporary one.
fn tempdir() -> PyResult<std::path::PathBuf> {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("cablesweep-py-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(dir)
}

/// Runs one command of the command line (`["sweep", FILE, "--out", DIR, ...]`, `["report",
/// DIR, ...]`) in this process with the GIL released: the binary's own argument parser and
/// entry points. ValueError for a bad argument or sweep file (the CLI's exit code 2).
#[pyfunction]
fn command(py: Python<'_>, args: Vec<String>) -> PyResult<()> {
    use cablesweep::cli::{Cli, Command};
    let argv = std::iter::once("cablesweep".to_string()).chain(args);
    let cli = Cli::try_parse_from(argv).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.allow_threads(|| match &cli.command {
        Command::Sweep(a) => cablesweep::sweep::cli::sweep(a),
        Command::Report(a) => cablesweep::sweep::cli::report(a),
        Command::Merge(a) => cablesweep::sweep::cli::merge(a),
        Command::Design(a) => cablesweep::sweep::cli::design(a),
        _ => Err(SweepError::spec(
            "command",
            "only sweep, report, merge and design run here (run: cablesweep.run)",
        )),
    })
    .map_err(py_err)
}

/// A scenario given as a dict (its JSON text) as TOML text, for the scenario loader.
#[pyfunction]
fn toml_of_json(json: &str) -> PyResult<String> {
    let value: toml::Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("`scenario`: not a TOML tree: {e}")))?;
    if !value.is_table() {
        return Err(PyValueError::new_err("`scenario`: a dict is expected"));
    }
    toml::to_string(&value).map_err(|e| PyValueError::new_err(format!("`scenario`: {e}")))
}

/// The metric names `evaluate` accepts (the results columns of a sweep), in column order.
#[pyfunction]
fn metric_names() -> Vec<&'static str> {
    cablesweep::sweep::results::METRIC_COLUMNS
        .iter()
        .map(|(n, _)| *n)
        .collect()
}

#[pymodule]
fn _engine(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Evaluator>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(command, m)?)?;
    m.add_function(wrap_pyfunction!(metric_names, m)?)?;
    m.add_function(wrap_pyfunction!(toml_of_json, m)?)?;
    m.add("PAPER_EXAMPLE_TOML", PAPER_EXAMPLE_TOML)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
