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
pub mod wind_frame;
pub use validate::MAX_OUTPUT_ROWS;
pub use wind_frame::WindFrame;

/// A vector of the n-frame (n1 horizontal, n2 up, n3 = n1 × n2) in which the scenario is
/// written; every layer above computes with it.
pub type Vec3 = nalgebra::Vector3<f64>;

pub mod schema;

pub use error::ScenarioError;
pub use load::load_scenario;
pub use overrides::{
    apply_override, apply_overrides, parse_override_value, try_parse_override_value,
};
pub use schema::*;

/// The paper example (T̄ = 4 N), embedded so `cablesweep run` works with no file.
pub const PAPER_EXAMPLE_TOML: &str = include_str!("../../scenarios/paper-tbar4.toml");

/// A scenario that passed [`Scenario::validate`]. Only [`Scenario::validated`] (and the
/// loaders, which call it) make one, and it cannot be changed in place (no `DerefMut`), so a
/// model is built from it without validating again ([`crate::Model::from_valid`]): the
/// loaders and `Model::new` each validate once, and the paths that load and then build
/// (`run`, a sweep's rows) validate once in all.
///
/// Neither made without validating nor changed after it:
/// ```compile_fail
/// let v = cablesweep::scenario::ValidScenario(cablesweep::Scenario::paper_example());
/// ```
/// ```compile_fail
/// let mut v = cablesweep::Scenario::paper_example().validated().unwrap();
/// v.simulation.t_end_s = -1.0;
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct ValidScenario(Scenario);

impl std::ops::Deref for ValidScenario {
    type Target = Scenario;
    fn deref(&self) -> &Scenario {
        &self.0
    }
}

impl ValidScenario {
    /// The scenario itself, to change (then validate again to build a model from it).
    pub fn into_inner(self) -> Scenario {
        self.0
    }
}

impl Scenario {
    /// This scenario, checked (every error names its dotted field path and the reason).
    pub fn validated(self) -> Result<ValidScenario, ScenarioError> {
        self.validate()?;
        Ok(ValidScenario(self))
    }

    /// Parses and validates a scenario from TOML text ([`load_scenario`]).
    pub fn from_toml_str(text: &str) -> Result<Scenario, ScenarioError> {
        load_scenario(text, "scenario", &[]).map(ValidScenario::into_inner)
    }

    /// Parses a scenario, applies `dotted.path=value` overrides to the TOML tree (so every
    /// field can be overridden, including ones absent from the file), then validates.
    pub fn from_toml_with_overrides(
        text: &str,
        overrides: &[(String, toml::Value)],
    ) -> Result<Scenario, ScenarioError> {
        load_scenario(text, "scenario", overrides).map(ValidScenario::into_inner)
    }

    /// Deserializes and validates an already-built TOML tree (used by sweeps).
    pub fn from_toml_value(tree: toml::Value) -> Result<ValidScenario, ScenarioError> {
        load::from_tree(&tree)
    }

    /// The embedded paper example.
    pub fn paper_example() -> Scenario {
        Scenario::from_toml_str(PAPER_EXAMPLE_TOML).expect("embedded paper example is valid")
    }
}
