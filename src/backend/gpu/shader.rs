//! The WGSL sources (`shaders/*.wgsl`, embedded), composed at load time for one precision.
//!
//! Every stage is written once over `alias Real = f32;` (declared in `prelude.wgsl`). For f64
//! the composer rewrites that alias to `f64`, and any line of code carrying a trailing
//! `// f64: <replacement>` comment is replaced by `<replacement>` (comment lines are left alone) (precision-specific
//! constants, e.g. the Cody–Waite splits of π/2). Literals in the stages are written as
//! `Real(…)` or left abstract where WGSL infers the type from a `Real` operand, so they become
//! f64 literals in the f64 build without an `lf` suffix.

/// Floating-point precision of a kernel build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Precision {
    F32,
    F64,
}

impl Precision {
    pub fn bytes(self) -> usize {
        match self {
            Precision::F32 => 4,
            Precision::F64 => 8,
        }
    }
}

/// One source file of the kernels, in composition order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    /// `alias Real`, the vector helpers, the precision-specific constants.
    Prelude,
    /// `real_sin`, `real_cos`, `real_atan2`, `real_sqrt`, … from arithmetic and `sqrt`.
    Math,
    /// Mirrors `src/trajectory/`: profiles, splines, paths, tracks, `track_frame`, projection.
    Trajectory,
    /// Test kernel: the math functions over a buffer.
    KernelMath,
    /// Test kernel: trajectory queries over a buffer.
    KernelTrajectory,
    /// Mirrors `src/dynamics/`: loads, the chain solvers, `kinematics`, `evaluate`.
    Dynamics,
    /// The state-derivative kernel: `evaluate` for every deployment of a batch.
    KernelDynamics,
    /// `dynamics.wgsl` as the simulate kernel composes it (bindings read_write, y/dy accessors
    /// on banks, link tensions noted): see `simulate::dynamics_for_simulate`.
    SimDynamics,
    /// Mirrors `src/integrate.rs` on the simulate kernel's banks.
    Integrate,
    /// Mirrors `src/events.rs` (and the arrest of `src/dynamics/impulse.rs`).
    Events,
    /// The simulate kernel: mirrors `src/simulate.rs` and the recorder's summary.
    Simulate,
    /// Test kernel: each function of integrate.wgsl on the simulate kernel's buffers.
    KernelIntegrate,
    /// Test kernel: each function of events.wgsl (after `KernelIntegrate`).
    KernelEvents,
}

impl Stage {
    pub fn file_name(self) -> &'static str {
        match self {
            Stage::Prelude => "prelude.wgsl",
            Stage::Math => "math.wgsl",
            Stage::Trajectory => "trajectory.wgsl",
            Stage::KernelMath => "kernel_math.wgsl",
            Stage::KernelTrajectory => "kernel_trajectory.wgsl",
            Stage::Dynamics => "dynamics.wgsl",
            Stage::KernelDynamics => "kernel_dynamics.wgsl",
            Stage::SimDynamics => "dynamics.wgsl (simulate)",
            Stage::Integrate => "integrate.wgsl",
            Stage::Events => "events.wgsl",
            Stage::Simulate => "simulate.wgsl",
            Stage::KernelIntegrate => "kernel_integrate.wgsl",
            Stage::KernelEvents => "kernel_events.wgsl",
        }
    }

    pub fn source(self) -> &'static str {
        match self {
            Stage::Prelude => include_str!("../../../shaders/prelude.wgsl"),
            Stage::Math => include_str!("../../../shaders/math.wgsl"),
            Stage::Trajectory => include_str!("../../../shaders/trajectory.wgsl"),
            Stage::KernelMath => include_str!("../../../shaders/kernel_math.wgsl"),
            Stage::KernelTrajectory => include_str!("../../../shaders/kernel_trajectory.wgsl"),
            Stage::Dynamics => include_str!("../../../shaders/dynamics.wgsl"),
            Stage::KernelDynamics => include_str!("../../../shaders/kernel_dynamics.wgsl"),
            Stage::SimDynamics => super::simulate::dynamics_for_simulate(),
            Stage::Integrate => include_str!("../../../shaders/integrate.wgsl"),
            Stage::Events => include_str!("../../../shaders/events.wgsl"),
            Stage::Simulate => include_str!("../../../shaders/simulate.wgsl"),
            Stage::KernelIntegrate => include_str!("../../../shaders/kernel_integrate.wgsl"),
            Stage::KernelEvents => include_str!("../../../shaders/kernel_events.wgsl"),
        }
    }
}

/// The stages of the math test kernel.
pub const MATH_KERNEL: &[Stage] = &[Stage::Prelude, Stage::Math, Stage::KernelMath];
/// The stages of the trajectory test kernel.
pub const TRAJECTORY_KERNEL: &[Stage] = &[
    Stage::Prelude,
    Stage::Math,
    Stage::Trajectory,
    Stage::KernelTrajectory,
];

/// The stages of the state-derivative kernel.
pub const DYNAMICS_KERNEL: &[Stage] = &[
    Stage::Prelude,
    Stage::Math,
    Stage::Trajectory,
    Stage::Dynamics,
    Stage::KernelDynamics,
];

/// The stages of the simulate kernel (whole deployments, `src/backend/gpu/simulate.rs`).
pub const SIMULATE_KERNEL: &[Stage] = &[
    Stage::Prelude,
    Stage::Math,
    Stage::Trajectory,
    Stage::SimDynamics,
    Stage::Integrate,
    Stage::Events,
    Stage::Simulate,
];

/// The stages of the integrate.wgsl test kernel (entry point `integrate_main`,
/// `tests/gpu_stages.rs`): the simulate kernel's, then the test entry point.
pub const STAGE_INTEGRATE_KERNEL: &[Stage] = &[
    Stage::Prelude,
    Stage::Math,
    Stage::Trajectory,
    Stage::SimDynamics,
    Stage::Integrate,
    Stage::Events,
    Stage::Simulate,
    Stage::KernelIntegrate,
];

/// The stages of the events.wgsl test kernel (entry point `events_main`).
pub const STAGE_EVENTS_KERNEL: &[Stage] = &[
    Stage::Prelude,
    Stage::Math,
    Stage::Trajectory,
    Stage::SimDynamics,
    Stage::Integrate,
    Stage::Events,
    Stage::Simulate,
    Stage::KernelIntegrate,
    Stage::KernelEvents,
];

/// Every kernel this crate builds (validated by `tests/gpu_shader_validate.rs`).
pub const ALL_KERNELS: &[(&str, &[Stage], &str)] = &[
    ("math", MATH_KERNEL, "main"),
    ("trajectory", TRAJECTORY_KERNEL, "main"),
    ("dynamics", DYNAMICS_KERNEL, "main"),
    ("simulate", SIMULATE_KERNEL, "main"),
    ("stage_integrate", STAGE_INTEGRATE_KERNEL, "integrate_main"),
    ("stage_events", STAGE_EVENTS_KERNEL, "events_main"),
];

const ALIAS_F32: &str = "alias Real = f32;";
const F64_MARK: &str = "// f64:";

/// Rewrites one stage's source for `precision`.
pub fn specialise(source: &str, precision: Precision) -> String {
    let mut out = String::with_capacity(source.len() + 64);
    for line in source.lines() {
        match precision {
            Precision::F32 => out.push_str(line),
            Precision::F64 => {
                let marked = line.find(F64_MARK).filter(|&pos| {
                    !line[..pos].trim().is_empty() && !line.trim_start().starts_with("//")
                });
                if let Some(pos) = marked {
                    let indent: String = line.chars().take_while(|c| c.is_whitespace()).collect();
                    out.push_str(&indent);
                    out.push_str(line[pos + F64_MARK.len()..].trim());
                } else if line.trim() == ALIAS_F32 {
                    out.push_str("alias Real = f64;");
                } else {
                    out.push_str(line);
                }
            }
        }
        out.push('\n');
    }
    out
}

/// Concatenates the stages in order, specialised for `precision`, each headed by a comment
/// naming its file (so naga's line numbers can be traced back).
pub fn compose(stages: &[Stage], precision: Precision) -> String {
    let mut out = String::new();
    for s in stages {
        out.push_str(&format!(
            "// ---- shaders/{} ({:?}) ----\n",
            s.file_name(),
            precision
        ));
        out.push_str(&specialise(s.source(), precision));
    }
    out
}

/// Parses and validates a composed module with naga (the same naga version wgpu uses), with
/// `FLOAT64` allowed for f64 builds. The error message carries naga's source-annotated report.
pub fn validate(
    label: &str,
    source: &str,
    precision: Precision,
) -> Result<naga::Module, super::GpuError> {
    let err = |message: String| super::GpuError::Shader {
        label: format!("{label} ({precision:?})"),
        message,
    };
    let module = naga::front::wgsl::parse_str(source).map_err(|e| err(e.emit_to_string(source)))?;
    let caps = match precision {
        Precision::F32 => naga::valid::Capabilities::empty(),
        Precision::F64 => naga::valid::Capabilities::FLOAT64,
    };
    naga::valid::Validator::new(naga::valid::ValidationFlags::all(), caps)
        .validate(&module)
        .map_err(|e| err(e.emit_to_string(source)))?;
    Ok(module)
}
