//! The `cablesweep` command line (the binary is a thin wrapper around [`main`]).
//!
//! `cablesweep run [SCENARIO.toml] [--out DIR] [--set dotted.key=value ...] [--solver ...]
//! [--backend ...] [--precision ...] [--quiet] [--check]`
//!
//! `--backend auto|cpu|gpu` and `--precision auto|f32|f64` are decided in
//! [`crate::backend::choice`] (shared with the sweeps).
//!
//! Exit codes ([`ExitCode`]): 0 the run finished with status "ok"; 1 an I/O error (or the
//! requested backend is unavailable); 2 an invalid scenario or command line (nothing is
//! written); 3 the run failed numerically (its outputs are written, with status "failed" and
//! the reason in `summary.json`).

use crate::backend::choice::{choose, run_backend, ChoiceError, Chosen, CPU_RUN_MESSAGE};
pub use crate::backend::choice::{BackendArg, PrecisionArg, SolverArg};
use crate::backend::gpu::simulate::{simulate_batch, GpuSimOptions};
use crate::model::Model;
use crate::output::{write_run_outputs, write_run_outputs_by, Engine, Run, Summary};
use crate::scenario::{try_parse_override_value, ScenarioError, SolverChoice, PAPER_EXAMPLE_TOML};
use crate::simulate::{simulate, RunOptions};
use clap::{Args, Parser, Subcommand};

pub mod wind;
use std::path::{Path, PathBuf};

/// The process exit codes of `cablesweep`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExitCode {
    Ok = 0,
    Io = 1,
    Invalid = 2,
    RunFailed = 3,
}

impl From<ExitCode> for std::process::ExitCode {
    fn from(c: ExitCode) -> Self {
        std::process::ExitCode::from(c as u8)
    }
}

#[derive(Debug, Parser)]
#[command(
    name = "cablesweep",
    version,
    about = "Simulates a cable deployed from two moving platforms (order-n three-pass recursion)"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    /// Simulate one deployment and write its summary, tables and figures.
    Run(RunArgs),
    /// Simulate several scenarios and draw their tensions at Ĉ on one figure.
    ///
    /// The paper's Fig. 4 with T̄ = 4 N and 40 N; each run's outputs go to
    /// DIR/<scenario file stem>/ (files sharing a stem: DIR/<parent dir>-<stem>/).
    Compare(CompareArgs),
    /// Run a sweep of many deployments (see `src/sweep/`).
    Sweep(crate::sweep::cli::SweepArgs),
    /// Merge the shard directories of one sweep.
    Merge(crate::sweep::cli::MergeArgs),
    /// Write the report of a sweep directory (complete, partial, one shard, or merged).
    Report(crate::sweep::cli::ReportArgs),
    /// Search the design cases of a sweep file (e.g. minimal container against tension).
    Design(crate::sweep::cli::DesignArgs),
    /// Write the scenario's wind (mean, profile, turbulence, gusts) at points over time.
    Wind(wind::WindArgs),
}

#[derive(Debug, Clone, Args)]
pub struct CompareArgs {
    /// Scenario files (TOML), at least one; the first is drawn solid, the others dashed.
    #[arg(required = true)]
    pub scenarios: Vec<PathBuf>,
    /// Output directory: tension.png with every run, one sub-directory per run.
    #[arg(long, default_value = "cablesweep-compare")]
    pub out: PathBuf,
    /// Override a field in every scenario: dotted.key=value (value parsed as TOML).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Chain solver (overrides simulation.solver).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// No progress bars and no summaries on stdout.
    #[arg(long)]
    pub quiet: bool,
}

#[derive(Debug, Clone, Args)]
pub struct RunArgs {
    /// Scenario file (TOML). Without it, the embedded paper example (T̄ = 4 N) runs.
    pub scenario: Option<PathBuf>,
    /// Output directory (created; existing files of the same names are replaced).
    #[arg(long, default_value = "cablesweep-out")]
    pub out: PathBuf,
    /// Override a scenario field: dotted.key=value, the value parsed as TOML
    /// (e.g. platform_c.tension_limit_n=40, environment.wind.vector_mps=[10,0,0]).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Chain solver (overrides simulation.solver).
    #[arg(long, value_enum)]
    pub solver: Option<SolverArg>,
    /// Compute backend: cpu, auto (a real GPU if present, else the CPU), or gpu (any
    /// adapter, lavapipe included); the backend that ran is said on stderr. Without it the
    /// CPU runs and no GPU is probed, unless --precision f32 asks for the GPU (then: auto).
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// Floating-point precision of the GPU kernel (auto: f64 where the adapter has
    /// SHADER_F64, else f32). The CPU runs in f64 (f32 is then ignored, with a note).
    #[arg(long, value_enum, default_value_t = PrecisionArg::Auto)]
    pub precision: PrecisionArg,
    /// No progress bar and no summary on stdout (errors still go to stderr).
    #[arg(long)]
    pub quiet: bool,
    /// Only validate the scenario (with the overrides) and build the model; write nothing.
    #[arg(long)]
    pub check: bool,
}

/// A command-line failure: the message (printed after `error: `) and the exit code.
#[derive(Debug, Clone, PartialEq)]
pub struct CliError {
    pub code: ExitCode,
    pub message: String,
}

impl CliError {
    pub fn invalid(message: impl Into<String>) -> Self {
        CliError {
            code: ExitCode::Invalid,
            message: message.into(),
        }
    }
    pub fn io(message: impl Into<String>) -> Self {
        CliError {
            code: ExitCode::Io,
            message: message.into(),
        }
    }
}

impl From<ChoiceError> for CliError {
    fn from(e: ChoiceError) -> Self {
        CliError {
            code: if e.exit_code() == 2 {
                ExitCode::Invalid
            } else {
                ExitCode::Io
            },
            message: e.to_string(),
        }
    }
}

impl From<ScenarioError> for CliError {
    fn from(e: ScenarioError) -> Self {
        CliError::invalid(e.to_string())
    }
}

impl std::fmt::Display for CliError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

/// Splits `--set` arguments `dotted.key=value` into (path, TOML value).
pub fn parse_sets(sets: &[String]) -> Result<Vec<(String, toml::Value)>, CliError> {
    sets.iter()
        .map(|s| {
            let (key, value) = s.split_once('=').ok_or_else(|| {
                CliError::invalid(format!("invalid --set `{s}`: expected dotted.key=value"))
            })?;
            let key = key.trim();
            if key.is_empty() {
                return Err(CliError::invalid(format!(
                    "invalid --set `{s}`: empty key before `=`"
                )));
            }
            let value = try_parse_override_value(value.trim()).map_err(|reason| {
                CliError::from(ScenarioError::new(key, format!("{reason} (in --set {s})")))
            })?;
            Ok((key.to_string(), value))
        })
        .collect()
}

/// The one scenario loader (`crate::scenario::load`), kept at its old path.
pub use crate::scenario::load_scenario;

/// Everything `run` checks before it writes anything: the scenario (file or embedded
/// default, with the overrides), the model built from it (geometry), the options, and the
/// engine (`--backend`, `--precision`: `crate::backend::choice`, said on stderr).
pub fn prepare(args: &RunArgs) -> Result<(Model, RunOptions, Chosen), CliError> {
    let overrides = parse_sets(&args.set)?;
    let (text, source) = match &args.scenario {
        Some(path) => (
            std::fs::read_to_string(path)
                .map_err(|e| CliError::io(format!("cannot read {}: {e}", path.display())))?,
            path.display().to_string(),
        ),
        None => (
            PAPER_EXAMPLE_TOML.to_string(),
            "embedded paper example".to_string(),
        ),
    };
    let scenario = load_scenario(&text, &source, &overrides)?;
    let model = Model::from_valid(&scenario)?;
    if args.out.exists() && !args.out.is_dir() {
        return Err(CliError::io(format!(
            "--out {} exists and is not a directory",
            args.out.display()
        )));
    }
    let backend = run_backend(args.backend, args.precision);
    let chosen = match choose(backend, args.precision, args.quiet) {
        Err(ChoiceError::CpuRunsF64) => {
            if !args.quiet {
                eprintln!("note: the CPU backend runs in f64; --precision f32 is ignored");
            }
            choose(backend, PrecisionArg::F64, args.quiet)?
        }
        other => other?,
    };
    // `choose` says nothing where the CPU was asked for (or is the default): say it here
    if backend == BackendArg::Cpu && !args.quiet {
        eprintln!("{CPU_RUN_MESSAGE}");
    }
    let options = RunOptions {
        solver: args.solver.map(SolverChoice::from),
        record: true,
        progress: !args.quiet,
        sampled_extremes: false,
    };
    Ok((model, options, chosen))
}

/// Simulates the one deployment on the GPU (`simulate_batch` with the series recorded), the
/// model's solver overridden by `options.solver`.
pub fn simulate_gpu(
    ctx: &crate::backend::gpu::GpuContext,
    precision: crate::backend::gpu::Precision,
    model: &Model,
    options: &RunOptions,
) -> Result<Run, CliError> {
    let mut model = model.clone();
    if let Some(solver) = options.solver {
        model.solver = solver;
    }
    let opts = GpuSimOptions {
        precision,
        progress: options.progress,
        record_series: true,
        ..GpuSimOptions::default()
    };
    let mut runs = simulate_batch(ctx, &[&model], &opts)
        .map_err(|e| CliError::io(format!("GPU backend: {e}")))?;
    match runs.pop() {
        Some(run) if runs.is_empty() => {
            let mut run = run.into_run();
            // the kernel's series holds no cable points: the wind columns from the host
            crate::backend::gpu::wind::wind_seen_of_series(&model, &mut run.timeseries);
            Ok(run)
        }
        _ => Err(CliError::io("GPU backend: not one run for one deployment")),
    }
}

/// `cablesweep run`: prepares, simulates, writes the outputs into `args.out`, and returns the
/// run with its exit code (Ok, or RunFailed when the summary's status is not "ok").
pub fn run_command(args: &RunArgs) -> Result<(Run, ExitCode), CliError> {
    let (model, options, chosen) = prepare(args)?;
    if !args.quiet {
        note_skipped_snapshots(&model);
    }
    if args.check {
        if !args.quiet {
            println!(
                "scenario ok: {} ({} initial link(s), t_end {} s)",
                model.scenario.name,
                model.initial_points.len() - 1,
                model.sim.t_end_s
            );
        }
        return Ok((Run::default(), ExitCode::Ok));
    }
    let run = match chosen {
        Chosen::Cpu => simulate(&model, &options),
        Chosen::Gpu { ctx, precision } => simulate_gpu(ctx, precision, &model, &options)?,
    };
    let engine = Engine {
        backend: chosen.backend_name().into(),
        precision: chosen.precision_name().into(),
    };
    write_run_outputs_by(&args.out, &model, &run, &engine)
        .map_err(|e| CliError::io(e.to_string()))?;
    let code = if run.summary.status.is_ok() {
        ExitCode::Ok
    } else {
        ExitCode::RunFailed
    };
    if !args.quiet {
        print!("{}", human_summary(&model, &run.summary, &args.out));
    }
    if code == ExitCode::RunFailed {
        eprintln!("error: run failed: {}", run.summary.reason);
    }
    Ok((run, code))
}

/// Says on stderr which snapshot times lie after t_end (they are skipped, so a shortened
/// run needs no other change, but never silently).
fn note_skipped_snapshots(model: &Model) {
    let after = model.scenario.snapshots_after_end();
    if !after.is_empty() {
        let times: Vec<String> = after.iter().map(|t| format!("{t} s")).collect();
        eprintln!(
            "note: simulation.snapshot_times_s {} after t_end_s = {} s: no snapshot taken there",
            times.join(", "),
            model.sim.t_end_s
        );
    }
}

/// `cablesweep compare`: validates every scenario first (nothing is written if one is
/// invalid), then runs each into `out/<file stem>/` and draws `out/tension.png` with all of
/// them. Returns RunFailed if any run failed.
pub fn compare_command(args: &CompareArgs) -> Result<ExitCode, CliError> {
    let mut jobs = vec![];
    for path in &args.scenarios {
        let run_args = RunArgs {
            scenario: Some(path.clone()),
            out: PathBuf::new(),
            set: args.set.clone(),
            solver: args.solver,
            backend: Some(BackendArg::Cpu),
            precision: PrecisionArg::Auto,
            quiet: args.quiet,
            check: false,
        };
        let (model, options, _) = prepare(&run_args)?;
        if !args.quiet {
            note_skipped_snapshots(&model);
        }
        jobs.push((model, options));
    }
    let stems = run_dir_names(&args.scenarios)?;
    let jobs: Vec<_> = jobs
        .into_iter()
        .zip(stems)
        .map(|((model, options), stem)| {
            let label = if model.scenario.name.is_empty() {
                stem.clone()
            } else {
                model.scenario.name.clone()
            };
            (model, options, stem, label)
        })
        .collect();
    if args.out.exists() && !args.out.is_dir() {
        return Err(CliError::io(format!(
            "--out {} exists and is not a directory",
            args.out.display()
        )));
    }
    let mut runs = vec![];
    let mut code = ExitCode::Ok;
    for (model, options, stem, label) in &jobs {
        let run = simulate(model, options);
        let dir = args.out.join(stem);
        write_run_outputs(&dir, model, &run).map_err(|e| CliError::io(e.to_string()))?;
        if !args.quiet {
            print!("{}", human_summary(model, &run.summary, &dir));
            println!();
        }
        if !run.summary.status.is_ok() {
            eprintln!("error: run {stem} failed: {}", run.summary.reason);
            code = ExitCode::RunFailed;
        }
        runs.push((label.as_str(), run));
    }
    let path = args.out.join("tension.png");
    let pairs: Vec<(&str, &Run)> = runs.iter().map(|(l, r)| (*l, r)).collect();
    crate::output::plots::tension_plot(&path, &pairs)
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", path.display())))?;
    // every run in one replay: one time slider over runs that share their trajectories is the
    // comparison (each run's own page is in its directory)
    let replay_path = args.out.join("replay.html");
    let replay_runs: Vec<crate::replay::ReplayRun> = jobs
        .iter()
        .zip(&runs)
        .map(|((model, ..), (label, run))| crate::replay::ReplayRun {
            label: label.to_string(),
            model,
            run,
        })
        .collect();
    crate::replay::write_replay(&replay_path, "comparison", &replay_runs)
        .map_err(|e| CliError::io(format!("cannot write {}: {e}", replay_path.display())))?;
    if !args.quiet {
        println!("comparison: {}", path.display());
        println!("replay: {}", replay_path.display());
    }
    Ok(code)
}

/// The sub-directory of each run of `compare`: the scenario file's stem, or where two files
/// share a stem (`a/x.toml`, `b/x.toml`) their parent directories joined in (`a-x`, `b-x`), so
/// no run overwrites another; the same file given twice is refused (exit 2).
pub fn run_dir_names(paths: &[PathBuf]) -> Result<Vec<String>, CliError> {
    let stem = |i: usize, p: &Path| {
        p.file_stem()
            .map_or_else(|| format!("run{i}"), |s| s.to_string_lossy().into_owned())
    };
    let mut seen: Vec<PathBuf> = Vec::new();
    for p in paths {
        let canonical = p.canonicalize().unwrap_or_else(|_| p.clone());
        if seen.contains(&canonical) {
            return Err(CliError::invalid(format!(
                "compare: {} is given twice (its two runs would be the same and write one directory)",
                p.display()
            )));
        }
        seen.push(canonical);
    }
    let mut names: Vec<String> = paths.iter().enumerate().map(|(i, p)| stem(i, p)).collect();
    let clash = |names: &[String], i: usize| names.iter().filter(|n| **n == names[i]).count() > 1;
    // Prefix the parent directories of clashing names, one level at a time.
    let mut depth = vec![0usize; paths.len()];
    for _ in 0..8 {
        let clashing: Vec<usize> = (0..names.len()).filter(|&i| clash(&names, i)).collect();
        if clashing.is_empty() {
            return Ok(names);
        }
        for i in clashing {
            depth[i] += 1;
            let abs = seen[i].clone();
            let parents: Vec<String> = abs
                .parent()
                .into_iter()
                .flat_map(|p| p.components().rev().take(depth[i]))
                .map(|c| c.as_os_str().to_string_lossy().replace('/', ""))
                .filter(|c| !c.is_empty())
                .collect();
            let mut parts: Vec<String> = parents.into_iter().rev().collect();
            parts.push(stem(i, &paths[i]));
            names[i] = parts.join("-");
        }
    }
    // Still clashing (deep identical trees): the position decides.
    let clashing: Vec<usize> = (0..names.len()).filter(|&i| clash(&names, i)).collect();
    for i in clashing {
        names[i] = format!("{}-{}", names[i], i + 1);
    }
    Ok(names)
}

fn opt_s(x: Option<f64>) -> String {
    x.map_or("never".to_string(), |t| format!("{t:.4} s"))
}

/// The few lines printed on stdout after a run.
pub fn human_summary(model: &Model, s: &Summary, out: &Path) -> String {
    let name = if model.scenario.name.is_empty() {
        "(unnamed scenario)"
    } else {
        model.scenario.name.as_str()
    };
    let mut t = String::new();
    use std::fmt::Write;
    let _ = writeln!(t, "scenario: {name}");
    let _ = writeln!(
        t,
        "status: {}{}",
        s.status,
        if s.reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", s.reason)
        }
    );
    let _ = writeln!(
        t,
        "t_end: {:.4} s   links: {} at end ({} from C, {} from P)",
        s.t_end_s, s.n_links_end, s.links_c, s.links_p
    );
    let _ = writeln!(
        t,
        "payout from C: {:.3} m, starts {}, container empty {}",
        s.payout_c_m,
        opt_s(s.payout_start_s),
        opt_s(s.container_empty_s)
    );
    let _ = writeln!(
        t,
        "max tension at Ĉ: {:.4} N at {:.4} s   max tension (any link): {:.4} N",
        s.max_tension_c_n, s.t_max_tension_c_s, s.max_tension_n
    );
    if s.min_tension_n.is_finite() {
        let at = |link: Option<u64>, t_s: f64, arc: Option<f64>| {
            let link = link.map_or(String::new(), |k| format!(" in link {k}"));
            let arc = arc
                .filter(|a| a.is_finite())
                .map_or(String::new(), |a| format!(" ({a:.2} m from Ĉ)"));
            format!("{link}{arc} at {t_s:.4} s")
        };
        let _ = writeln!(
            t,
            "max tension{}   min tension: {:.4} N{}",
            at(
                s.max_tension_link_id,
                s.t_max_tension_s,
                Some(s.max_tension_arc_m)
            ),
            s.min_tension_n,
            at(s.min_tension_link_id, s.t_min_tension_s, None)
        );
    }
    if !s.health_note.is_empty() {
        let _ = writeln!(t, "health note: {}", s.health_note);
    }
    if s.arrest_impulse_n_s != 0.0 {
        let _ = writeln!(
            t,
            "arrest: impulse {:.4e} N·s, kinetic energy lost {:.4e} J",
            s.arrest_impulse_n_s, s.arrest_energy_loss_j
        );
    }
    // NaN: not applicable (summary.json's null), said in words rather than "NaN m"
    let near = model.sim.clearance_near_field_m;
    let clearance = |x: f64, tip_on_tp: bool| {
        if x.is_finite() {
            format!("{x:.3} m")
        } else if !tip_on_tp {
            "n/a (no P̄: the tip is not on TP)".to_string()
        } else {
            format!("n/a (no cable beyond {near} m of it along the cable)")
        }
    };
    let _ = writeln!(
        t,
        "min clearance: P̄ {}, Ĉ {}   max tip drift: {:.2e} m",
        clearance(
            s.min_clearance_p_m,
            model.tip == crate::model::TipMode::Track
        ),
        clearance(s.min_clearance_c_m, true),
        s.max_tip_drift_m
    );
    let _ = writeln!(
        t,
        "steps: {} ({} rejected), rhs evals: {}, solves: {} three-pass / {} stable, wall: {:.3} s",
        s.steps, s.rejected_steps, s.rhs_evals, s.three_pass_solves, s.stable_solves, s.wall_s
    );
    let _ = writeln!(t, "outputs: {}", out.display());
    t
}

fn sweep_exit(result: Result<(), crate::sweep::SweepError>) -> std::process::ExitCode {
    std::process::ExitCode::from(crate::sweep::cli::exit_code(result) as u8)
}

/// Entry point of the binary: parses the command line, runs, prints errors as one line
/// `error: …` on stderr, and returns the exit code.
pub fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Run(args) => run_command(args).map(|(_, code)| code),
        Command::Compare(args) => compare_command(args),
        Command::Sweep(args) => return sweep_exit(crate::sweep::cli::sweep(args)),
        Command::Merge(args) => return sweep_exit(crate::sweep::cli::merge(args)),
        Command::Report(args) => return sweep_exit(crate::sweep::cli::report(args)),
        Command::Design(args) => return sweep_exit(crate::sweep::cli::design(args)),
        Command::Wind(args) => wind::wind_command(args),
    };
    match result {
        Ok(code) => code.into(),
        Err(e) => {
            eprintln!("error: {}", e.message);
            e.code.into()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_need_an_equals_sign() {
        assert!(parse_sets(&["a.b".into()]).is_err());
        let v = parse_sets(&["a.b = [1, 2]".into()]).unwrap();
        assert_eq!(v[0].0, "a.b");
        assert!(v[0].1.is_array());
    }
}
