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

    pub(crate) fn from_toml(e: toml::de::Error) -> Self {
        // toml's message already names the offending key (`unknown field `foo``) and the line.
        let msg = e.message().trim().to_string();
        let field = msg
            .split('`')
            .nth(1)
            .filter(|_| msg.contains("field"))
            .unwrap_or("")
            .to_string();
        let location = e
            .span()
            .map(|s| format!(" (at byte {})", s.start))
            .unwrap_or_default();
        ScenarioError::new(field, format!("{msg}{location}"))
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
