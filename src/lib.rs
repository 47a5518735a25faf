//! cablesweep: simulation of a cable deployed from two moving platforms (the paper's order-n
//! three-pass recursion), one deployment at a time on the CPU in f64 (the reference), and many
//! at once on rayon or a WGSL kernel.
//!
//! Model/data split: [`scenario::Scenario`] → [`model::Model`] (read-only) and
//! [`state::State`] (one deployment's data); algorithms are functions of (model, state).
//!
//! Layers, from the bottom up: a module imports from its own layer and those below, never
//! from one above (`tests/layers.rs` checks it; `sweep/mod.rs` lists the sweep's own).
//! 1. [`simd`]: which compiled copy of the hot loops runs.
//! 2. [`scenario`]: the input (schema, validation, the n-frame `Vec3`, the wind frame).
//! 3. [`trajectory`], [`wind`]: the platforms' paths and the wind, functions of time.
//! 4. [`model`]: the read-only compiled scenario.
//! 5. [`state`]: one deployment's mutable data.
//! 6. [`dynamics`]: the state derivative (and the arrest's velocity jump).
//! 7. [`integrate`], [`events`], [`clearance`], [`extremes`]: what a step does with it.
//! 8. [`failure`]: why a deployment failed.
//! 9. [`output`], [`replay`]: a run's records and files.
//! 10. [`recorder`]: samples a run into them.
//! 11. [`simulate`]: the driver of one deployment.
//! 12. [`backend`]: the executors of many (rayon, the WGSL kernel).
//! 13. [`sweep`]: many deployments of one scenario.
//! 14. [`cli`]: the command line (the Python module, python/, sits beside it).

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
pub mod simd;
pub mod simulate;
pub mod state;
pub mod sweep;
pub mod trajectory;
pub mod wind;

pub use model::Model;
pub use output::{Run, Summary};
pub use scenario::{Scenario, ScenarioError};
pub use simulate::{run_scenario, simulate, RunOptions};
