//! The GPU backend, in layers (each module imports only those before it in this list):
//! [`error`]; the packed layouts ([`layout`], with [`Precision`]) and the wind's
//! ([`wind`]); the codes and slots shared with the kernels ([`codes`], which also re-exports
//! those two modules' codes, so that every code has one place to be found); the structs the
//! kernels share ([`driver`], [`kernel_params`]); the tables of every shared definition and
//! the WGSL generated from them ([`definitions`]) and of every binding ([`bindings`]); shader
//! composition ([`preprocess`], [`shader`]); device plumbing ([`device`]); the host sides of
//! the dynamics and simulate kernels ([`dynamics`], [`simulate`]).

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
    ensure_llvmpipe_width, ensure_xdg_runtime_dir, gpu_or_skip, AdapterReport, GpuContext,
    Pipeline, LLVMPIPE_WIDTH_BITS, LLVMPIPE_WIDTH_ENV, REQUIRE_GPU_ENV,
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
