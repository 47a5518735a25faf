use std::fmt;

/// A user error in a scenario: which field (dotted path) and why.
#[derive(Debug, Clone, PartialEq)]
pub struct ScenarioError {
    pub field: String,
    pub reason: String,
}

impl ScenarioError {
    pub fn new(field: impl Into<String>, reason: impl Into<String>) -> Self {
        ScenarioError {
            field: field.into(),
            reason: reason.into(),
        }
    }
}

impl fmt::Display for ScenarioError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.field.is_empty() {
            write!(f, "invalid scenario: {}", self.reason)
        } else {
            write!(
                f,
                "invalid scenario field `{}`: {}",
                self.field, self.reason
            )
        }
    }
}

impl std::error::Error for ScenarioError {}
