//! The GPU backend: device plumbing ([`device`]), shader composition ([`preprocess`]) and
//! validation ([`shader`]), packed coefficient layouts mirrored in WGSL ([`layout`], one
//! definition in [`codes`]), the simulate
//! kernel's host side ([`simulate`]) and its saved driver state ([`driver`]).

pub mod bindings;
pub mod codes;
pub mod definitions;
pub mod device;
pub mod driver;
pub mod dynamics;
pub mod error;
pub mod kernel_params;
pub mod layout;
pub mod preprocess;
pub mod shader;
pub mod simulate;
pub mod wind;

pub use device::{
    ensure_xdg_runtime_dir, gpu_or_skip, AdapterReport, GpuContext, Pipeline, REQUIRE_GPU_ENV,
};
pub use error::GpuError;
pub use layout::Precision;
pub use shader::{compose, validate, Kernel};

/// The simulate kernel's parameters of deployment `d` (public for the host side of the stage
/// test kernels, tests/common/stage_kernels.rs, which sets the buffers as `simulate` does).
pub fn simulate_params(
    model: &crate::model::Model,
    d: usize,
) -> Result<kernel_params::SimParams<f64>, GpuError> {
    simulate::params(model, d)
}
