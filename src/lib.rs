//! cablesweep: simulation of a cable deployed from two moving platforms (the paper's order-n
//! three-pass recursion), one deployment at a time on the CPU in f64 (the reference), and many
//! at once on rayon or a WGSL kernel.
//!
//! Model/data split: [`scenario::Scenario`] → [`model::Model`] (read-only) and
//! [`state::State`] (one deployment's data); algorithms are functions of (model, state).

pub mod backend;
pub mod clearance;
pub mod cli;
pub mod dynamics;
pub mod events;
pub mod extremes;
pub mod failure;
pub mod integrate;
pub mod model;
pub mod output;
pub mod recorder;
pub mod replay;
pub mod scenario;
pub mod simulate;
pub mod state;
pub mod sweep;
pub mod trajectory;
pub mod wind;

pub use model::Model;
pub use output::{Run, Summary};
pub use scenario::{Scenario, ScenarioError};
pub use simulate::{run_scenario, simulate, RunOptions};
