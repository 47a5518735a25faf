//! Command-line arguments and entry points of `cablesweep sweep`, `merge`, `report` and
//! `design`. The binary wires them in; every entry point returns a [`SweepError`] whose
//! [`SweepError::exit_code`] is 2 for a bad sweep file or argument and 1 otherwise.

use super::backend::gpu::GpuBackend;
use super::backend::{Backend, CpuBackend};
use super::error::SweepError;
use super::plan::{Shard, SweepSpec};
use super::run::{run_sweep, SweepOptions};
use crate::backend::choice::{choose, ChoiceError, Chosen};
pub use crate::backend::choice::{BackendArg, PrecisionArg, SolverArg};
use crate::scenario::SolverChoice;
use clap::Args;
use std::path::PathBuf;

/// Options shared by `sweep` and `design`.
#[derive(Debug, Clone, Args)]
pub struct EngineArgs {
    /// Backend for the deployments: auto (a real GPU if present, else the CPU), cpu or gpu
    /// (any adapter, lavapipe included).
    #[arg(long, value_enum, default_value_t = BackendArg::Auto)]
    pub backend: BackendArg,
    /// Floating-point precision of the GPU kernels (auto: f64 where the adapter has
    /// SHADER_F64, else f32). The CPU backend runs in f64 only.
    #[arg(long, value_enum, default_value_t = PrecisionArg::Auto)]
    pub precision: PrecisionArg,
    /// Overrides the scenario's (and the sweep file's) solver.
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Worker threads (default: all cores; at least 1).
    #[arg(long, value_parser = parse_threads)]
    pub threads: Option<usize>,
    /// Use only the first N samples (quick looks, tests).
    #[arg(long)]
    pub samples: Option<u64>,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
}

/// `cablesweep sweep SWEEP.toml --out DIR [--backend …] [--shard K/N] [--resume]`
#[derive(Debug, Clone, Args)]
pub struct SweepArgs {
    /// The sweep file.
    pub sweep: PathBuf,
    /// Output directory (results.csv, results.parquet, manifest.json, sweep.toml).
    #[arg(long)]
    pub out: PathBuf,
    /// Run the K-th (0-based) of N disjoint slices (job arrays); merge them with `merge`.
    /// `auto`: K/N from SLURM_ARRAY_TASK_ID/COUNT (or MIN/MAX), or from a Kubernetes
    /// Indexed Job's JOB_COMPLETION_INDEX with CABLESWEEP_SHARDS = its completions.
    #[arg(long, value_name = "K/N|auto")]
    pub shard: Option<String>,
    /// Continue an interrupted run in DIR (starts afresh if DIR holds none).
    #[arg(long)]
    pub resume: bool,
    /// Stop a monte-carlo or sobol sweep once the coefficient of variation of P(METRIC > X)
    /// (--target) is at most this, checked every 128 rows (the rows kept are a prefix); an
    /// importance sweep after the first round of samples at or below it; a subset sweep
    /// after the first whole simulation whose replicas' mean has it (--target optional).
    #[arg(long, allow_negative_numbers = true)]
    pub target_cov: Option<f64>,
    /// The probability of --target-cov: `METRIC>X` (a results column and a threshold).
    #[arg(long, requires = "target_cov", value_name = "METRIC>X")]
    pub target: Option<String>,
    /// Do not sweep: re-run sample SAMPLE (its 0-based index, the `sample` column of
    /// results.csv) on the CPU with everything recorded, into DIR/sample-SAMPLE/ (the outputs
    /// of `run`, replay.html included). Give the --samples the sweep ran with.
    #[arg(long, value_name = "SAMPLE", conflicts_with_all = ["shard", "resume", "target_cov"])]
    pub replay: Option<u64>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// `cablesweep merge DIR... --out DIR`
#[derive(Debug, Clone, Args)]
pub struct MergeArgs {
    /// Shard directories (all N shards of one sweep).
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    #[arg(long)]
    pub out: PathBuf,
}

/// `cablesweep report DIR [--strength 5,6,8] [--weibull scale_n=…,modulus=…,reference_length_m=…]`
#[derive(Debug, Clone, Args)]
pub struct ReportArgs {
    /// A sweep directory: complete, partial (said so), one shard (said so), or merged shards.
    pub dir: PathBuf,
    /// Deterministic strengths to tabulate, N, each ≥ 0 (default: the sweep file's, else
    /// quantiles). Recomputed from the stored results; nothing is re-run.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub strength: Vec<f64>,
    /// The Weibull strength model, `scale_n=…,modulus=…,reference_length_m=…` (each > 0;
    /// default: the sweep file's), recomputed from the stored per-link peaks (links.csv).
    #[arg(long, value_name = "scale_n=…,modulus=…,reference_length_m=…")]
    pub weibull: Option<String>,
}

/// `cablesweep design SWEEP.toml --out DIR [--limit-n X] [--metric NAME] [--resolution-m R]
/// [--scan-points N] [--shard K/N] [--resume]`
#[derive(Debug, Clone, Args)]
pub struct DesignArgs {
    /// A sweep file whose samples are the design cases (typically a grid of T̄ × winds).
    pub sweep: PathBuf,
    /// Output directory (design.csv, design.json, design.png, sweep.toml).
    #[arg(long)]
    pub out: PathBuf,
    /// Tension limit, N (default: the sweep's [design_search], else each case's T̄).
    #[arg(long)]
    pub limit_n: Option<f64>,
    /// The tension metric held to the limit: max_tension_n (any link; the default with a
    /// limit in N), max_tension_c_n (the winch; the default for T̄),
    /// max_tension_before_empty_n or max_tension_after_empty_n.
    #[arg(long)]
    pub metric: Option<String>,
    /// Grid step of the answer, m.
    #[arg(long, default_value_t = super::design::DEFAULT_RESOLUTION_M)]
    pub resolution_m: f64,
    /// Intervals of the coarse scan from 0 to the payout needed.
    #[arg(long, default_value_t = super::design::DEFAULT_SCAN_POINTS)]
    pub scan_points: u32,
    /// Search the K-th (0-based) of N disjoint slices of the cases (job arrays).
    #[arg(long, value_name = "K/N")]
    pub shard: Option<String>,
    /// Continue an interrupted design in DIR (starts afresh if DIR holds none).
    #[arg(long)]
    pub resume: bool,
    /// Design under uncertainty: per case (grid point), the container needed at these
    /// quantiles of the random inputs over its replicates, each in (0, 1), with a
    /// distribution-free order-statistic interval (design_uq.csv).
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    pub quantiles: Vec<f64>,
    /// Per case, the smallest container with P(container empties) ≤ P at the sweep's
    /// confidence (upper Clopper–Pearson bound over the replicates), P in (0, 1).
    #[arg(long, value_name = "P", allow_negative_numbers = true)]
    pub max_p_empty: Option<f64>,
    #[command(flatten)]
    pub engine: EngineArgs,
}

/// The backend the arguments select (`crate::backend::choice`): the CPU engine on the rayon
/// pool, or the GPU backend on the adapter. `--precision f32` where the CPU runs is a usage
/// error (exit code 2); an unavailable GPU exits with 1.
pub fn make_backend(engine: &EngineArgs, spec: &SweepSpec) -> Result<Box<dyn Backend>, SweepError> {
    if spec.analytic.is_some() {
        // A closed-form function runs on no engine: only the analytic backend fits.
        if engine.backend == BackendArg::Gpu {
            return Err(SweepError::spec(
                "--backend",
                "an analytic base runs no deployments: use --backend auto or cpu",
            ));
        }
        return Ok(Box::new(super::backend::analytic::AnalyticBackend));
    }
    let solver = engine.solver.map(SolverChoice::from).or(spec.solver);
    match choose(engine.backend, engine.precision, engine.quiet) {
        Ok(Chosen::Cpu) => Ok(Box::new(CpuBackend { solver })),
        Ok(Chosen::Gpu { ctx, precision }) => Ok(Box::new(GpuBackend::new(ctx, precision, solver))),
        Err(e @ ChoiceError::CpuRunsF64) => Err(SweepError::spec("--precision", e.to_string())),
        Err(e) => Err(SweepError::other(e.to_string())),
    }
}

fn parse_threads(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(0) => Err("must be ≥ 1 (0 threads cannot run anything)".into()),
        Ok(n) => Ok(n),
        Err(_) => Err(format!("`{s}` is not a positive integer")),
    }
}

/// Loads the sweep file with `--samples` applied.
pub fn load_spec(path: &std::path::Path, samples: Option<u64>) -> Result<SweepSpec, SweepError> {
    let spec = SweepSpec::from_file(path)?;
    match samples {
        Some(n) => spec.with_samples(n).map_err(|e| match e {
            SweepError::Spec { reason, .. } => SweepError::spec("--samples", reason),
            other => other,
        }),
        None => Ok(spec),
    }
}

/// `--shard K/N` or `--shard auto` (from the Slurm array or Kubernetes Indexed Job
/// variables), for `sweep` and `design` alike.
fn shard_arg(arg: Option<&str>, quiet: bool) -> Result<Shard, SweepError> {
    Ok(match arg {
        None => Shard::WHOLE,
        Some("auto") => {
            let (shard, from) = Shard::from_env(|v| std::env::var(v).ok())?;
            if !quiet {
                eprintln!("shard: auto → {}/{} ({from})", shard.k, shard.n);
            }
            shard
        }
        Some(s) => s.parse()?,
    })
}

/// `cablesweep sweep`.
pub fn sweep(args: &SweepArgs) -> Result<(), SweepError> {
    let shard = shard_arg(args.shard.as_deref(), args.engine.quiet)?;
    let spec = load_spec(&args.sweep, args.engine.samples)?;
    if let Some(index) = args.replay {
        return replay(&spec, index, args);
    }
    let stop =
        match (&args.target, args.target_cov) {
            (t, Some(c)) if spec.design.is_adaptive() => {
                let rule = super::run::options::adaptive_rule(&spec, t.as_deref(), c)?;
                rule.check(&spec, shard.n)?;
                Some(rule)
            }
            (Some(t), Some(c)) => {
                let rule = super::estimate::convergence::parse_target(t, c)?;
                rule.check(&spec, shard.n)?;
                Some(rule)
            }
            (None, Some(_)) => return Err(SweepError::spec(
                "--target",
                "is required with --target-cov (METRIC>X: the probability whose CoV is watched)",
            )),
            _ => None,
        };
    let backend = make_backend(&args.engine, &spec)?;
    let options = SweepOptions {
        stop,
        out: args.out.clone(),
        shard,
        resume: args.resume,
        threads: args.engine.threads,
        progress: !args.engine.quiet,
        parquet: true,
    };
    let outcome = run_sweep(&spec, backend.as_ref(), &options)?;
    let m = &outcome.manifest;
    eprintln!(
        "{}: {} rows ({} ok, {} failed, {} invalid) in {:.1} s{}",
        outcome.dir.display(),
        m.rows_done,
        m.ok,
        m.failed,
        m.invalid,
        m.wall_s,
        if outcome.resumed_rows > 0 {
            format!(", {} resumed", outcome.resumed_rows)
        } else {
            String::new()
        }
    );
    match (&m.stopped, &options.stop) {
        (Some(s), _) => eprintln!(
            "target reached: P({} > {}) = {:.6} with CoV {:.4} ≤ {} after {} rows",
            s.rule.metric, s.rule.threshold, s.estimate, s.cov, s.rule.target_cov, s.rows
        ),
        (None, Some(r)) => eprintln!(
            "target not reached: CoV of P({} > {}) still above {} after all {} rows",
            r.metric, r.threshold, r.target_cov, m.rows_done
        ),
        (None, None) => {}
    }
    Ok(())
}

/// `cablesweep sweep --replay SAMPLE`.
fn replay(spec: &SweepSpec, index: u64, args: &SweepArgs) -> Result<(), SweepError> {
    let solver = args.engine.solver.map(SolverChoice::from).or(spec.solver);
    let (dir, ok) =
        super::run::replay::replay_sample(spec, index, &args.out, solver, !args.engine.quiet)?;
    eprintln!(
        "sample {index} re-run on the CPU ({}): {}",
        if ok { "ok" } else { "failed" },
        dir.join("replay.html").display()
    );
    Ok(())
}

/// `cablesweep merge`.
pub fn merge(args: &MergeArgs) -> Result<(), SweepError> {
    let m = super::run::merge::merge(&args.dirs, &args.out)?;
    eprintln!(
        "{}: merged {} rows from {} shards",
        args.out.display(),
        m.rows_done,
        args.dirs.len()
    );
    Ok(())
}

/// `cablesweep report`.
pub fn report(args: &ReportArgs) -> Result<(), SweepError> {
    let options = super::report::ReportOptions {
        strengths: args.strength.clone(),
        weibull: args
            .weibull
            .as_deref()
            .map(super::report::parse_weibull)
            .transpose()?,
    };
    let out = super::report::report_with(&args.dir, &options)?;
    eprintln!("{}", out.display());
    Ok(())
}

/// `cablesweep design`.
pub fn design(args: &DesignArgs) -> Result<(), SweepError> {
    let spec = load_spec(&args.sweep, args.engine.samples)?;
    if spec.analytic.is_some() {
        return Err(SweepError::spec(
            "base.kind",
            "`design` searches the engine's container: an analytic base has none",
        ));
    }
    let shard = shard_arg(args.shard.as_deref(), args.engine.quiet)?;
    let options = super::design::DesignOptions {
        out: args.out.clone(),
        limit_n: args.limit_n,
        metric: args.metric.clone(),
        resolution_m: args.resolution_m,
        scan_points: args.scan_points,
        shard,
        resume: args.resume,
        threads: args.engine.threads,
        progress: !args.engine.quiet,
    };
    // The arguments are checked before a backend is chosen (a GPU can take seconds to open).
    super::design::check_options(&spec, &options)?;
    super::design::quantile::check_args(&spec, &args.quantiles, args.max_p_empty, shard.n > 1)?;
    let backend = make_backend(&args.engine, &spec)?;
    let outcome = super::design::run_design(&spec, backend.as_ref(), &options)?;
    if !args.engine.quiet {
        // the answers, each with what it holds and what it does not (design.csv has them all)
        let (_, metric) = super::design::check_options(&spec, &options)?;
        for c in &outcome.cases {
            println!("{}", super::design::headline(&spec, c, metric));
        }
    }
    if !args.quantiles.is_empty() || args.max_p_empty.is_some() {
        let confidence = spec.reliability.as_ref().map_or(0.95, |r| r.confidence);
        let tables = super::design::quantile::case_tables(
            &spec,
            &args.out.join("design.csv"),
            &args.quantiles,
            args.max_p_empty,
            confidence,
        )?;
        super::design::quantile::write_tables(&args.out, &tables, confidence)?;
        let png = args.out.join("design.png");
        if !args.quantiles.is_empty() {
            super::design::quantile::plot_bands(&png, &tables, confidence)?;
        } else if let Some(curve) = super::design::quantile::p_empty_curve(&tables, confidence) {
            // --max-p-empty alone: its answers over the design's own curves
            let (limit, metric) = super::design::check_options(&spec, &options)?;
            super::design::plot::plot_design(
                &spec,
                &args.out.join("design.csv"),
                &png,
                limit,
                metric,
                Some(&curve),
            )?;
        }
    }
    eprintln!(
        "{}: {} design cases{}",
        args.out.display(),
        outcome.resumed_cases + outcome.cases.len() as u64,
        if outcome.resumed_cases > 0 {
            format!(", {} resumed", outcome.resumed_cases)
        } else {
            String::new()
        }
    );
    Ok(())
}

/// Runs an entry point and maps its error to an exit code (prints the message).
pub fn exit_code(result: Result<(), SweepError>) -> i32 {
    match result {
        Ok(()) => 0,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    }
}
