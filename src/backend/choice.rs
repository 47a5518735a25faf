//! Which engine runs a command: `--backend auto|cpu|gpu` and `--precision auto|f32|f64`, the
//! one place where `cablesweep run`, `sweep` and `design` decide.
//!
//! - `auto`: a real GPU (an adapter that is not a CPU implementation such as lavapipe) when
//!   there is one, else the rayon CPU engine; the choice is said on stderr (unless quiet).
//! - `gpu`: any adapter, lavapipe included; none is an error naming the fix.
//! - `cpu`: the CPU engine, which runs in f64.
//!
//! Precision `auto` is f64 where the adapter has `SHADER_F64`, else f32; `f64` on an adapter
//! without it is an error (with `--backend auto`: the CPU runs instead); `f32` on the CPU is
//! [`ChoiceError::CpuRunsF64`], which `run` turns into a note and the sweeps into a usage error.
//!
//! A single `cablesweep run` without `--backend` does not probe ([`run_backend`]): opening
//! Vulkan costs more CPU time and memory than the paper example itself (+35 ms, peak memory
//! 12 → 82 MB, issue 10) and a real GPU gains nothing on one deployment, so it runs on the
//! CPU unless a GPU is asked for (`--backend gpu|auto`, or `--precision f32`, which only the
//! GPU computes). Sweeps and design keep `auto` as their default.
//!
//! [`decide`] is the pure part (from an adapter report or the reason there is none), unit
//! tested below; [`choose`] opens the shared adapter when the decision needs it.

use super::gpu::{AdapterReport, GpuContext, GpuError, Precision};
use crate::scenario::SolverChoice;
use clap::ValueEnum;

/// `--backend`: where deployments are computed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum BackendArg {
    /// A real GPU when one is present, the CPU otherwise (lavapipe does not count).
    Auto,
    /// The rayon CPU engine (f64).
    Cpu,
    /// Any GPU adapter, a CPU implementation such as lavapipe included.
    Gpu,
}

/// `--precision`: the floating-point precision of the GPU kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PrecisionArg {
    /// f64 where the adapter has SHADER_F64, else f32 (the CPU: f64).
    Auto,
    F32,
    F64,
}

/// `--solver`: the chain solver (overrides the scenario's `simulation.solver`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SolverArg {
    ThreePass,
    Stable,
    Auto,
}

impl From<SolverArg> for SolverChoice {
    fn from(s: SolverArg) -> SolverChoice {
        match s {
            SolverArg::ThreePass => SolverChoice::ThreePass,
            SolverArg::Stable => SolverChoice::Stable,
            SolverArg::Auto => SolverChoice::Auto,
        }
    }
}

/// `"f32"` / `"f64"`.
pub fn precision_name(p: Precision) -> &'static str {
    match p {
        Precision::F32 => "f32",
        Precision::F64 => "f64",
    }
}

/// Where the work goes (the pure decision).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Target {
    Cpu,
    Gpu(Precision),
}

/// A decision and the line to print on stderr about it (None: nothing worth saying).
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    pub target: Target,
    pub message: Option<String>,
}

/// The engine chosen, with the opened device for the GPU.
#[derive(Debug, Clone, Copy)]
pub enum Chosen {
    Cpu,
    Gpu {
        ctx: &'static GpuContext,
        precision: Precision,
    },
}

impl Chosen {
    /// "cpu" / "gpu".
    pub fn backend_name(&self) -> &'static str {
        match self {
            Chosen::Cpu => "cpu",
            Chosen::Gpu { .. } => "gpu",
        }
    }
    /// "f64" on the CPU, the kernel precision on the GPU.
    pub fn precision_name(&self) -> &'static str {
        match self {
            Chosen::Cpu => "f64",
            Chosen::Gpu { precision, .. } => precision_name(*precision),
        }
    }
}

/// Why no engine could be chosen.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ChoiceError {
    /// `--backend gpu` and no adapter could be opened.
    #[error("--backend gpu: {0}; or use --backend cpu (or auto)")]
    NoAdapter(String),
    /// `--precision f64` on an adapter without SHADER_F64.
    #[error("--precision f64: the adapter {0} has no SHADER_F64; use --precision f32 (or auto), or --backend cpu")]
    NoF64(String),
    /// `--precision f32` where the CPU engine runs (it computes in f64 only).
    #[error(
        "the CPU backend runs in f64, not f32 (use --precision f64 or auto, or --backend gpu)"
    )]
    CpuRunsF64,
}

impl ChoiceError {
    /// The CLI exit code: 2 (a usage error) for [`ChoiceError::CpuRunsF64`], 1 (the backend
    /// is unavailable) otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            ChoiceError::CpuRunsF64 => 2,
            _ => 1,
        }
    }
}

fn gpu_precision(
    precision: PrecisionArg,
    report: &AdapterReport,
) -> Result<Precision, ChoiceError> {
    match precision {
        PrecisionArg::F32 => Ok(Precision::F32),
        PrecisionArg::F64 if report.shader_f64 => Ok(Precision::F64),
        PrecisionArg::F64 => Err(ChoiceError::NoF64(report.to_string())),
        PrecisionArg::Auto if report.shader_f64 => Ok(Precision::F64),
        PrecisionArg::Auto => Ok(Precision::F32),
    }
}

fn cpu(precision: PrecisionArg, message: Option<String>) -> Result<Decision, ChoiceError> {
    if precision == PrecisionArg::F32 {
        return Err(ChoiceError::CpuRunsF64);
    }
    Ok(Decision {
        target: Target::Cpu,
        message,
    })
}

/// The backend of a single `run`: the one given, else `auto` where a GPU-only option
/// (`--precision f32`) asks for a GPU, else the CPU, with no adapter probed. Pure.
pub fn run_backend(backend: Option<BackendArg>, precision: PrecisionArg) -> BackendArg {
    match (backend, precision) {
        (Some(b), _) => b,
        (None, PrecisionArg::F32) => BackendArg::Auto,
        (None, _) => BackendArg::Cpu,
    }
}

/// The stderr line of a run on the CPU that [`decide`] had nothing to say about
/// (`--backend cpu`, or a run's default): which backend ran, and how to get a GPU.
pub const CPU_RUN_MESSAGE: &str = "backend: cpu (f64) (--backend auto or gpu to use a GPU)";

/// Whether [`decide`] needs the adapter for `backend` (`cpu` never opens one).
pub fn needs_adapter(backend: BackendArg) -> bool {
    backend != BackendArg::Cpu
}

/// The decision from the adapter (its report, or why there is none). Pure.
pub fn decide(
    backend: BackendArg,
    precision: PrecisionArg,
    adapter: Result<&AdapterReport, &GpuError>,
) -> Result<Decision, ChoiceError> {
    match backend {
        BackendArg::Cpu => cpu(precision, None),
        BackendArg::Gpu => {
            let report = adapter.map_err(|e| ChoiceError::NoAdapter(e.to_string()))?;
            let p = gpu_precision(precision, report)?;
            Ok(Decision {
                target: Target::Gpu(p),
                message: Some(format!("backend: gpu {report} ({})", precision_name(p))),
            })
        }
        BackendArg::Auto => {
            let why = match adapter {
                Err(GpuError::NoAdapter(why)) => format!("no GPU adapter ({why})"),
                Err(e) => format!("no usable GPU adapter ({e})"),
                Ok(r) if r.is_cpu => format!("only a CPU adapter ({r})"),
                Ok(r) => match gpu_precision(precision, r) {
                    Ok(p) => {
                        return Ok(Decision {
                            target: Target::Gpu(p),
                            message: Some(format!(
                                "backend: auto → gpu {r} ({})",
                                precision_name(p)
                            )),
                        })
                    }
                    Err(_) => format!("the GPU {r} has no SHADER_F64 for --precision f64"),
                },
            };
            cpu(precision, Some(format!("backend: auto → cpu (f64): {why}")))
        }
    }
}

/// Decides (opening the shared adapter unless `--backend cpu`) and says the choice on stderr
/// unless `quiet`.
pub fn choose(
    backend: BackendArg,
    precision: PrecisionArg,
    quiet: bool,
) -> Result<Chosen, ChoiceError> {
    let ctx = if needs_adapter(backend) {
        // a software adapter's first kernel compile takes minutes: said unless quiet
        crate::backend::gpu::device::announce_compiles(!quiet);
        GpuContext::shared()
    } else {
        Err(GpuError::NoAdapter("not looked for".into()))
    };
    let decision = decide(backend, precision, ctx.as_ref().map(|c| &c.report))?;
    if let (Some(m), false) = (&decision.message, quiet) {
        eprintln!("{m}");
    }
    Ok(match (decision.target, ctx) {
        (Target::Gpu(precision), Ok(ctx)) => Chosen::Gpu { ctx, precision },
        // decide gives Gpu only with an adapter
        _ => Chosen::Cpu,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn report(is_cpu: bool, shader_f64: bool) -> AdapterReport {
        AdapterReport {
            name: if is_cpu { "llvmpipe" } else { "NVIDIA H100" }.into(),
            device_type: if is_cpu {
                wgpu::DeviceType::Cpu
            } else {
                wgpu::DeviceType::DiscreteGpu
            },
            backend: wgpu::Backend::Vulkan,
            driver: "d".into(),
            driver_info: "i".into(),
            is_cpu,
            shader_f64,
        }
    }

    fn none() -> GpuError {
        GpuError::NoAdapter("no adapters".into())
    }

    use BackendArg as B;
    use PrecisionArg as P;

    #[test]
    fn a_run_probes_only_when_a_gpu_is_asked_for() {
        // no --backend: the CPU, no adapter opened (precision auto or f64: the CPU's own)
        for p in [P::Auto, P::F64] {
            assert_eq!(run_backend(None, p), B::Cpu);
            assert!(!needs_adapter(run_backend(None, p)));
        }
        // f32 is computed only by the GPU kernel: asking for it probes, as `auto`
        assert_eq!(run_backend(None, P::F32), B::Auto);
        assert!(needs_adapter(run_backend(None, P::F32)));
        // an explicit --backend is kept, whatever the precision
        for b in [B::Auto, B::Cpu, B::Gpu] {
            for p in [P::Auto, P::F32, P::F64] {
                assert_eq!(run_backend(Some(b), p), b);
            }
        }
    }

    #[test]
    fn cpu_never_needs_an_adapter() {
        assert!(!needs_adapter(B::Cpu));
        for p in [P::Auto, P::F64] {
            let d = decide(B::Cpu, p, Err(&none())).unwrap();
            assert_eq!(d.target, Target::Cpu);
            assert_eq!(d.message, None);
        }
        assert_eq!(
            decide(B::Cpu, P::F32, Err(&none())),
            Err(ChoiceError::CpuRunsF64)
        );
        assert_eq!(ChoiceError::CpuRunsF64.exit_code(), 2);
    }

    #[test]
    fn gpu_without_an_adapter_is_an_error_naming_the_fix() {
        for p in [P::Auto, P::F32, P::F64] {
            let e = decide(B::Gpu, p, Err(&none())).unwrap_err();
            assert!(matches!(e, ChoiceError::NoAdapter(_)), "{e:?}");
            assert_eq!(e.exit_code(), 1);
            let text = e.to_string();
            assert!(text.contains("mesa-vulkan-drivers"), "{text}");
            assert!(text.contains("--backend cpu"), "{text}");
        }
    }

    #[test]
    fn gpu_takes_any_adapter_and_precision_follows_shader_f64() {
        for is_cpu in [true, false] {
            let f64_ok = report(is_cpu, true);
            let no_f64 = report(is_cpu, false);
            let t = |p, r: &AdapterReport| decide(B::Gpu, p, Ok(r)).map(|d| d.target);
            assert_eq!(t(P::Auto, &f64_ok), Ok(Target::Gpu(Precision::F64)));
            assert_eq!(t(P::F64, &f64_ok), Ok(Target::Gpu(Precision::F64)));
            assert_eq!(t(P::F32, &f64_ok), Ok(Target::Gpu(Precision::F32)));
            assert_eq!(t(P::Auto, &no_f64), Ok(Target::Gpu(Precision::F32)));
            assert_eq!(t(P::F32, &no_f64), Ok(Target::Gpu(Precision::F32)));
            let e = t(P::F64, &no_f64).unwrap_err();
            assert!(matches!(e, ChoiceError::NoF64(_)), "{e:?}");
            assert_eq!(e.exit_code(), 1);
            assert!(e.to_string().contains("--precision f32"), "{e}");
        }
    }

    #[test]
    fn auto_takes_a_real_gpu_only() {
        let d = decide(B::Auto, P::Auto, Ok(&report(false, true))).unwrap();
        assert_eq!(d.target, Target::Gpu(Precision::F64));
        let m = d.message.unwrap();
        assert!(m.starts_with("backend: auto → gpu NVIDIA H100"), "{m}");
        assert!(m.ends_with("(f64)"), "{m}");
        let d = decide(B::Auto, P::Auto, Ok(&report(false, false))).unwrap();
        assert_eq!(d.target, Target::Gpu(Precision::F32));
        let d = decide(B::Auto, P::F32, Ok(&report(false, true))).unwrap();
        assert_eq!(d.target, Target::Gpu(Precision::F32));

        // lavapipe: the CPU engine, saying why
        let d = decide(B::Auto, P::Auto, Ok(&report(true, true))).unwrap();
        assert_eq!(d.target, Target::Cpu);
        let m = d.message.unwrap();
        assert!(
            m.starts_with("backend: auto → cpu (f64): only a CPU adapter (llvmpipe"),
            "{m}"
        );
        // no adapter at all
        let d = decide(B::Auto, P::F64, Err(&none())).unwrap();
        assert_eq!(d.target, Target::Cpu);
        let m = d.message.unwrap();
        assert!(
            m.starts_with("backend: auto → cpu (f64): no GPU adapter ("),
            "{m}"
        );
        // f64 asked of a real GPU without it: the CPU computes in f64
        let d = decide(B::Auto, P::F64, Ok(&report(false, false))).unwrap();
        assert_eq!(d.target, Target::Cpu);
        assert!(d.message.unwrap().contains("SHADER_F64"));
        // f32 where auto lands on the CPU
        assert_eq!(
            decide(B::Auto, P::F32, Ok(&report(true, true))),
            Err(ChoiceError::CpuRunsF64)
        );
        assert_eq!(
            decide(B::Auto, P::F32, Err(&none())),
            Err(ChoiceError::CpuRunsF64)
        );
    }
}
