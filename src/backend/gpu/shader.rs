//! The WGSL sources (`shaders/*.wgsl`, embedded) and the kernels composed from them by the
//! preprocessor (`preprocess.rs`) for one precision.
//!
//! Every file is written once over `Real`, which `prelude.wgsl` declares as `f32` or `f64`
//! under `#ifdef F64`; precision-specific constants (e.g. the Cody–Waite splits of π/2) sit in
//! `#ifdef F64 … #else … #endif` blocks. Literals are written as `Real(…)` or left abstract
//! where WGSL infers the type from a `Real` operand, so they become f64 literals in the f64
//! build without an `lf` suffix.

use super::layout::Precision;

/// Every WGSL file, by the name `#import` uses (`shaders/NAME.wgsl`, embedded).
pub const SOURCES: &[(&str, &str)] = &[
    ("prelude", include_str!("../../../shaders/prelude.wgsl")),
    ("math", include_str!("../../../shaders/math.wgsl")),
    (
        "trajectory",
        include_str!("../../../shaders/trajectory.wgsl"),
    ),
    (
        "kernel_math",
        include_str!("../../../shaders/kernel_math.wgsl"),
    ),
    (
        "kernel_trajectory",
        include_str!("../../../shaders/kernel_trajectory.wgsl"),
    ),
    ("wind", include_str!("../../../shaders/wind.wgsl")),
    (
        "kernel_wind",
        include_str!("../../../shaders/kernel_wind.wgsl"),
    ),
    ("dynamics", include_str!("../../../shaders/dynamics.wgsl")),
    (
        "kernel_dynamics",
        include_str!("../../../shaders/kernel_dynamics.wgsl"),
    ),
    ("integrate", include_str!("../../../shaders/integrate.wgsl")),
    ("events", include_str!("../../../shaders/events.wgsl")),
    (
        "elastic_line",
        include_str!("../../../shaders/elastic_line.wgsl"),
    ),
    ("extremes", include_str!("../../../shaders/extremes.wgsl")),
    ("simulate", include_str!("../../../shaders/simulate.wgsl")),
    (
        "kernel_integrate",
        include_str!("../../../shaders/kernel_integrate.wgsl"),
    ),
    (
        "kernel_events",
        include_str!("../../../shaders/kernel_events.wgsl"),
    ),
    (
        "kernel_dynamics_parts",
        include_str!("../../../shaders/kernel_dynamics_parts.wgsl"),
    ),
];

/// The symbols a conditional may test: `F32`/`F64` (set by the precision) and `SIMULATE`
/// (dynamics.wgsl inside the simulate kernel: read_write bindings, y/dy on the integrator's
/// banks, link tensions noted for the recorder).
pub const KNOWN_SYMBOLS: &[&str] = &["F32", "F64", "SIMULATE"];

/// One compute kernel: its root file (which imports the rest), the symbols it defines, its
/// entry point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Kernel {
    pub name: &'static str,
    pub root: &'static str,
    pub defines: &'static [&'static str],
    pub entry: &'static str,
}

/// The math test kernel.
pub const MATH_KERNEL: &Kernel = &Kernel {
    name: "math",
    root: "kernel_math",
    defines: &[],
    entry: "main",
};
/// The trajectory test kernel.
pub const TRAJECTORY_KERNEL: &Kernel = &Kernel {
    name: "trajectory",
    root: "kernel_trajectory",
    defines: &[],
    entry: "main",
};
/// The wind test kernel (`tests/gpu_wind.rs`): the wind field at query points.
pub const WIND_KERNEL: &Kernel = &Kernel {
    name: "wind",
    root: "kernel_wind",
    defines: &[],
    entry: "main",
};
/// The state-derivative kernel: `evaluate` for every deployment of a batch.
pub const DYNAMICS_KERNEL: &Kernel = &Kernel {
    name: "dynamics",
    root: "kernel_dynamics",
    defines: &[],
    entry: "main",
};
/// The simulate kernel (whole deployments, `src/backend/gpu/simulate.rs`).
pub const SIMULATE_KERNEL: &Kernel = &Kernel {
    name: "simulate",
    root: "simulate",
    defines: &["SIMULATE"],
    entry: "main",
};

/// The integrate.wgsl test kernel (`tests/gpu_stages.rs`): the simulate kernel's sources and
/// bindings (its `main` unused) plus the test entry point `integrate_main`.
pub const STAGE_INTEGRATE_KERNEL: &Kernel = &Kernel {
    name: "stage_integrate",
    root: "kernel_integrate",
    defines: &["SIMULATE"],
    entry: "integrate_main",
};
/// The events.wgsl test kernel (entry point `events_main`), composed over the integrate one.
pub const STAGE_EVENTS_KERNEL: &Kernel = &Kernel {
    name: "stage_events",
    root: "kernel_events",
    defines: &["SIMULATE"],
    entry: "events_main",
};

/// The dynamics.wgsl test kernel (`tests/gpu_dynamics_parts.rs`): the dynamics kernel's
/// sources and bindings (its `main` unused) plus the test entry point `parts_main`, which
/// calls one function per case. Its op codes are `override`s the test sets.
pub const DYNAMICS_PARTS_KERNEL: &Kernel = &Kernel {
    name: "dynamics_parts",
    root: "kernel_dynamics_parts",
    defines: &[],
    entry: "parts_main",
};

/// Every kernel this crate builds (validated by `tests/gpu_shader_validate.rs`).
pub const ALL_KERNELS: &[&Kernel] = &[
    MATH_KERNEL,
    TRAJECTORY_KERNEL,
    WIND_KERNEL,
    DYNAMICS_KERNEL,
    SIMULATE_KERNEL,
    STAGE_INTEGRATE_KERNEL,
    STAGE_EVENTS_KERNEL,
    DYNAMICS_PARTS_KERNEL,
];

/// The name under which the generated definitions are imported (`#import codes`, in
/// prelude.wgsl): [`generated_codes`].
pub const GENERATED: &str = "codes";

fn source_named(name: &str) -> Option<&'static str> {
    if name == GENERATED {
        return Some(super::definitions::generated_codes());
    }
    if let Some(text) = super::bindings::generated(name) {
        return Some(text);
    }
    SOURCES.iter().find(|(n, _)| *n == name).map(|(_, s)| *s)
}

fn precision_symbol(precision: Precision) -> &'static str {
    match precision {
        Precision::F32 => "F32",
        Precision::F64 => "F64",
    }
}

/// Composes `kernel` for `precision`: its root file with every import inserted once, `F32` or
/// `F64` and the kernel's own symbols defined (`preprocess.rs`). With `CABLESWEEP_DUMP_WGSL=DIR`
/// the result is also written to `DIR/NAME.PRECISION.wgsl`, exactly as naga and the driver get it.
pub fn compose(kernel: &Kernel, precision: Precision) -> Result<String, super::GpuError> {
    let source = compose_from(kernel, precision, &source_named)?;
    if let Some(dir) = std::env::var_os(DUMP_ENV) {
        write_dump(std::path::Path::new(&dir), kernel, precision, &source)?;
    }
    Ok(source)
}

/// [`compose`] over other sources (tests of the composition itself).
pub fn compose_from<'a>(
    kernel: &Kernel,
    precision: Precision,
    files: &'a dyn Fn(&str) -> Option<&'a str>,
) -> Result<String, super::GpuError> {
    let mut defines = vec![precision_symbol(precision)];
    defines.extend_from_slice(kernel.defines);
    super::preprocess::preprocess(kernel.root, files, &defines, KNOWN_SYMBOLS).map_err(|e| {
        super::GpuError::Shader {
            label: format!("{} ({precision:?})", kernel.name),
            message: format!("preprocessing: {e}"),
        }
    })
}

/// Set to a directory to write every composed kernel there (`compose`).
pub const DUMP_ENV: &str = "CABLESWEEP_DUMP_WGSL";

/// The file a dump of `kernel` composed for `precision` goes to in `dir`.
pub fn dump_path(
    dir: &std::path::Path,
    kernel: &Kernel,
    precision: Precision,
) -> std::path::PathBuf {
    dir.join(format!("{}.{precision:?}.wgsl", kernel.name).to_lowercase())
}

fn write_dump(
    dir: &std::path::Path,
    kernel: &Kernel,
    precision: Precision,
    source: &str,
) -> Result<std::path::PathBuf, super::GpuError> {
    let path = dump_path(dir, kernel, precision);
    std::fs::create_dir_all(dir)
        .and_then(|_| std::fs::write(&path, source))
        .map_err(|e| super::GpuError::Shader {
            label: kernel.name.into(),
            message: format!(
                "cannot write the composed kernel to {}: {e}",
                path.display()
            ),
        })?;
    Ok(path)
}

/// Writes every kernel of [`ALL_KERNELS`], composed for both precisions, into `dir` (what
/// `CABLESWEEP_DUMP_WGSL` does for the kernels a run builds); returns the files written.
pub fn dump_all(dir: &std::path::Path) -> Result<Vec<std::path::PathBuf>, super::GpuError> {
    let mut out = vec![];
    for kernel in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let source = compose_from(kernel, precision, &source_named)?;
            out.push(write_dump(dir, kernel, precision, &source)?);
        }
    }
    Ok(out)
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
