//! Test fixtures shared by the integration tests (and benches/dynamics.rs), kept out of the
//! library: the pre-rewrite right-hand side ([`reference_rhs`]), the host side of the math,
//! trajectory, wind and dynamics test kernels ([`gpu_kernels`]), of the stage test kernels
//! ([`stage_kernels`]) and of the dynamics.wgsl test kernel ([`dynamics_parts`]), and the
//! simulate kernel's variants compiled side by side on lavapipe ([`kernel_cache`]). A test
//! binary uses what it needs.
#![allow(dead_code)]

pub mod chain_solve;
pub mod dynamics_parts;
pub mod gpu_kernels;
pub mod kernel_cache;
pub mod reference_rhs;
pub mod stage_kernels;
