//! The scenario: a read-only description of one deployment (the *model* half of the
//! model/data split). Parsed from TOML with every table strict (`deny_unknown_fields`), then
//! validated so that every error names its dotted field path and the reason.
//!
//! The schema is documented in `docs/scenario.md`; sweeps address it by the same dotted paths
//! (`--set platform_c.tension_limit_n=40`).

mod error;
pub mod load;
pub mod overrides;
mod validate;

pub mod schema;

pub use error::ScenarioError;
pub use load::load_scenario;
pub use overrides::{apply_override, apply_overrides, parse_override_value};
pub use schema::*;

/// The paper example (T̄ = 4 N), embedded so `cablesweep run` works with no file.
pub const PAPER_EXAMPLE_TOML: &str = include_str!("../../scenarios/paper-tbar4.toml");

impl Scenario {
    /// Parses and validates a scenario from TOML text ([`load_scenario`]).
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        load_scenario(text, "scenario", &[])
    }

    /// Parses a scenario, applies `dotted.path=value` overrides to the TOML tree (so every
    /// field can be overridden, including ones absent from the file), then validates.
    pub fn from_toml_with_overrides(
        text: &str,
        overrides: &[(String, toml::Value)],
    ) -> Result<Scenario, ScenarioError> {
        load_scenario(text, "scenario", overrides)
    }

    /// Deserializes and validates an already-built TOML tree (used by sweeps).
    pub fn from_toml_value(tree: toml::Value) -> Result<Scenario, ScenarioError> {
        load::from_tree(&tree)
    }

    /// The embedded paper example.
    pub fn paper_example() -> Scenario {
        Scenario::from_toml_str(PAPER_EXAMPLE_TOML).expect("embedded paper example is valid")
    }
}
