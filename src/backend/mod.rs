//! Compute backends besides the CPU reference: the WGSL kernels run through `wgpu`; and the
//! choice between them and the CPU ([`choice`]: `--backend`, `--precision`).

pub mod choice;
pub mod gpu;
