//! `cablesweep._engine`: the thin pyo3 binding under the `cablesweep` Python package. Every
//! computation is the Rust library's (`cablesweep::sweep::evaluate` for the batches, the CLI's
//! own entry points for `sweep` and `report`); this file converts arguments and errors, runs
//! the work with the GIL released, and polls for Ctrl-C while it runs.
//!
//! Written without pyo3's macros (`default-features = false`): they would pull in syn with
//! features the engine's build does not enable, and with it a rebuild of every dependency
//! that derives (serde, clap, thiserror, wgpu, …) instead of reusing `cargo test`'s. The
//! functions are closures registered by hand ([`module`]), called positionally by the
//! Python layer (`python/cablesweep/`), which is the public face.

use cablesweep::backend::choice::{choose, BackendArg, Chosen, PrecisionArg};
use cablesweep::output::{json, tables, Engine};
use cablesweep::scenario::{load_scenario, PAPER_EXAMPLE_TOML};
use cablesweep::sweep::cli::{make_backend, EngineArgs};
use cablesweep::sweep::plan::columns::METRIC_COLUMNS;
use cablesweep::sweep::run::evaluate::{metric_columns, metric_index, MetricColumn};
use cablesweep::sweep::{evaluate, Backend, CpuBackend, Evaluation, SweepError};
use cablesweep::{Model, RunOptions};
use clap::Parser;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyCFunction, PyDict, PyTuple};
use std::ffi::CStr;
use std::path::PathBuf;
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

/// The positional arguments of a binding function, checked for their count and extracted by
/// position (the Python layer calls each with all of them).
struct Args<'a, 'py> {
    function: &'static str,
    args: &'a Bound<'py, PyTuple>,
}

impl<'a, 'py> Args<'a, 'py> {
    fn new(
        function: &'static str,
        args: &'a Bound<'py, PyTuple>,
        kwargs: Option<&Bound<'py, PyDict>>,
        count: usize,
    ) -> PyResult<Self> {
        if args.len() != count || kwargs.is_some_and(|k| !k.is_empty()) {
            return Err(PyTypeError::new_err(format!(
                "_engine.{function} takes {count} positional arguments ({} given)",
                args.len()
            )));
        }
        Ok(Args { function, args })
    }

    fn get<T: FromPyObject<'py>>(&self, i: usize, name: &str) -> PyResult<T> {
        self.args
            .get_item(i)?
            .extract()
            .map_err(|e| PyTypeError::new_err(format!("_engine.{}: `{name}`: {e}", self.function)))
    }
}

/// Checks that `paths` are paths of `base`'s scenario (a file, or None for the paper
/// example): ValueError naming the first one the schema lacks.
fn check(base: Option<PathBuf>, paths: Vec<String>) -> PyResult<()> {
    Evaluation::new(base.as_deref(), &paths).map_err(py_err)?;
    Ok(())
}

/// `cablesweep.evaluate`'s engine: `values` row-major, len(paths) per row. Returns (status,
/// reason, one column per metric: a list of floats, NaN where the row is not ok, or of
/// str/None).
#[allow(clippy::too_many_arguments)]
fn evaluate_rows(
    py: Python<'_>,
    base: Option<PathBuf>,
    paths: Vec<String>,
    values: Vec<f64>,
    metrics: Vec<String>,
    seeds: Option<Vec<u64>>,
    backend: &str,
    threads: Option<usize>,
) -> PyResult<PyObject> {
    let evaluation = Evaluation::new(base.as_deref(), &paths).map_err(py_err)?;
    let metric_ids = metrics
        .iter()
        .map(|m| metric_index(m))
        .collect::<Result<Vec<_>, _>>()
        .map_err(py_err)?;
    evaluation
        .check(&values, seeds.as_deref())
        .map_err(py_err)?;
    let engine: Box<dyn Backend> = match backend_arg(backend)? {
        BackendArg::Cpu => Box::new(CpuBackend {
            solver: evaluation.spec.solver,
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
            make_backend(&args, &evaluation.spec).map_err(py_err)?
        }
    };
    let cancel = AtomicBool::new(false);
    let engine = engine.as_ref();
    let rows = interruptible(py, &cancel, || {
        evaluate(
            &evaluation,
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
    let (status, reason): (Vec<String>, Vec<String>) =
        rows.into_iter().map(|r| (r.status, r.reason)).unzip();
    Ok((status, reason, columns)
        .into_pyobject(py)?
        .into_any()
        .unbind())
}

/// One deployment with everything recorded: (summary.json's text, timeseries.csv,
/// events.csv, links.csv), written by the run command's own writers.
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
fn tempdir() -> PyResult<PathBuf> {
    static NEXT: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = NEXT.fetch_add(1, Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("cablesweep-py-{}-{n}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| PyRuntimeError::new_err(e.to_string()))?;
    Ok(dir)
}

/// Runs one command of the command line (`["sweep", FILE, "--out", DIR, ...]`, `["report",
/// DIR, ...]`) in this process with the GIL released: the binary's own argument parser and
/// entry points. ValueError for a bad argument or sweep file (the CLI's exit code 2).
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
fn toml_of_json(json: &str) -> PyResult<String> {
    let value: toml::Value = serde_json::from_str(json)
        .map_err(|e| PyValueError::new_err(format!("`scenario`: not a TOML tree: {e}")))?;
    if !value.is_table() {
        return Err(PyValueError::new_err("`scenario`: a dict is expected"));
    }
    toml::to_string(&value).map_err(|e| PyValueError::new_err(format!("`scenario`: {e}")))
}

/// Adds `f` to `m` as the function `name` taking `count` positional arguments.
fn add<F>(
    m: &Bound<'_, PyModule>,
    name: &'static CStr,
    doc: &'static CStr,
    count: usize,
    f: F,
) -> PyResult<()>
where
    F: for<'a, 'py> Fn(Python<'py>, &Args<'a, 'py>) -> PyResult<PyObject> + Send + 'static,
{
    let label = name.to_str().expect("an ASCII name");
    let function = PyCFunction::new_closure(m.py(), Some(name), Some(doc), move |args, kwargs| {
        let args = Args::new(label, args, kwargs, count)?;
        f(args.args.py(), &args)
    })?;
    m.add(label, function)
}

/// The module definition the interpreter keeps (it writes its `m_base`): a static, as a
/// single-phase extension module's must be (the import checks that the module has one).
struct ModuleDef(std::cell::UnsafeCell<pyo3::ffi::PyModuleDef>);
// SAFETY: only the interpreter touches it, with the GIL held (the one import of the module).
unsafe impl Sync for ModuleDef {}

static MODULE_DEF: ModuleDef = ModuleDef(std::cell::UnsafeCell::new(pyo3::ffi::PyModuleDef {
    m_base: pyo3::ffi::PyModuleDef_HEAD_INIT,
    m_name: c"cablesweep._engine".as_ptr(),
    m_doc: c"The native engine of the cablesweep package (use the cablesweep functions)".as_ptr(),
    // no per-module state; -1: not for sub-interpreters (the engine has process-wide pools)
    m_size: -1,
    m_methods: std::ptr::null_mut(),
    m_slots: std::ptr::null_mut(),
    m_traverse: None,
    m_clear: None,
    m_free: None,
}));

/// The module `cablesweep._engine`, its functions added.
fn module(py: Python<'_>) -> PyResult<Bound<'_, PyModule>> {
    // SAFETY: MODULE_DEF is a valid definition that lives for the process; the GIL is held.
    let m = unsafe {
        Bound::from_owned_ptr_or_err(py, pyo3::ffi::PyModule_Create(MODULE_DEF.0.get()))?
    }
    .downcast_into::<PyModule>()?;
    let none = |py: Python<'_>| py.None();
    add(
        &m,
        c"check",
        c"check(base, paths): ValueError naming the first path base's scenario lacks",
        2,
        move |py, a| check(a.get(0, "base")?, a.get(1, "paths")?).map(|()| none(py)),
    )?;
    add(
        &m,
        c"evaluate",
        c"evaluate(base, paths, values, metrics, seeds, backend, threads) -> (status, reason, columns)",
        7,
        |py, a| {
            let backend: String = a.get(5, "backend")?;
            evaluate_rows(
                py,
                a.get(0, "base")?,
                a.get(1, "paths")?,
                a.get(2, "values")?,
                a.get(3, "metrics")?,
                a.get(4, "seeds")?,
                &backend,
                a.get(6, "threads")?,
            )
        },
    )?;
    add(
        &m,
        c"run",
        c"run(text, source, sets, backend) -> (summary json, timeseries, events, links csv)",
        4,
        |py, a| {
            let backend: String = a.get(3, "backend")?;
            let out = run(
                py,
                a.get(0, "text")?,
                a.get(1, "source")?,
                a.get(2, "sets")?,
                &backend,
            )?;
            Ok(out.into_pyobject(py)?.into_any().unbind())
        },
    )?;
    add(
        &m,
        c"command",
        c"command(args): one command of the command line (sweep, report, merge, design)",
        1,
        move |py, a| command(py, a.get(0, "args")?).map(|()| none(py)),
    )?;
    add(
        &m,
        c"toml_of_json",
        c"toml_of_json(json) -> a scenario dict's JSON text as TOML text",
        1,
        |py, a| {
            let json: String = a.get(0, "json")?;
            let text = toml_of_json(&json)?;
            Ok(text.into_pyobject(py)?.into_any().unbind())
        },
    )?;
    add(
        &m,
        c"metric_names",
        c"metric_names() -> the metric names evaluate accepts, in column order",
        0,
        |py, _| {
            let names: Vec<&str> = METRIC_COLUMNS.iter().map(|(n, _)| *n).collect();
            Ok(names.into_pyobject(py)?.into_any().unbind())
        },
    )?;
    m.add("PAPER_EXAMPLE_TOML", PAPER_EXAMPLE_TOML)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(m)
}

/// The extension's entry point (single-phase initialisation: the module object itself).
///
/// # Safety
/// Called by the Python interpreter, with the GIL held, on `import cablesweep._engine`.
#[no_mangle]
pub unsafe extern "C" fn PyInit__engine() -> *mut pyo3::ffi::PyObject {
    let made = std::panic::catch_unwind(|| {
        Python::with_gil(|py| match module(py) {
            Ok(m) => m.into_ptr(),
            Err(e) => {
                e.restore(py);
                std::ptr::null_mut()
            }
        })
    });
    made.unwrap_or(std::ptr::null_mut())
}
