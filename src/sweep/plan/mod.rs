//! The plan of a sweep: its file read ([`file`]) and checked ([`parse`]) into a [`SweepSpec`] ([`types`]),
//! the samples it plans ([`sampler`]) and their slices ([`shard`]), the columns of its results
//! ([`columns`]), and an analytic base ([`analytic`]).

pub mod analytic;
pub mod columns;
pub mod file;
pub mod parse;
pub mod sampler;
pub mod shard;
pub mod types;

pub use file::lookup;
pub use shard::Shard;
pub use types::*;
