//! What can go wrong on the GPU path (the bottom of the GPU backend: every module of it may
//! return one).

/// Everything that can go wrong on the GPU path. No GPU call in this crate panics.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    #[error(
        "no GPU adapter found ({0}); install mesa-vulkan-drivers libvulkan1 for a software one"
    )]
    NoAdapter(String),
    #[error("the adapter refused the device: {0}")]
    RequestDevice(String),
    #[error("the adapter `{0}` has no SHADER_F64: f64 kernels cannot run on it")]
    NoF64(String),
    #[error("shader `{label}` is invalid: {message}")]
    Shader { label: String, message: String },
    #[error("GPU error in {stage}: {message}")]
    Device { stage: String, message: String },
    #[error("packing: {0}")]
    Layout(String),
}
