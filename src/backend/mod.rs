//! Compute backends besides the CPU reference: the WGSL kernels run through `wgpu`.

pub mod gpu;
