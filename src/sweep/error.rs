//! The error of the sweep commands, and its exit code.

use std::fmt;
use std::path::Path;

/// An error of the sweep commands. `Spec` is a user error in a sweep file or argument (the
/// CLI maps it to exit code 2); the rest are run-time failures (exit code 1).
#[derive(Debug)]
pub enum SweepError {
    /// `field` is the dotted path of the offending key (`parameter.2.std`), or an argument
    /// name (`--shard`).
    Spec {
        field: String,
        reason: String,
    },
    Io {
        path: String,
        error: std::io::Error,
    },
    Other(String),
}

/// A figure that could not be drawn or written (the message names the file).
impl From<crate::output::figure::PlotError> for SweepError {
    fn from(e: crate::output::figure::PlotError) -> Self {
        SweepError::Other(e.0)
    }
}

impl SweepError {
    pub fn spec(field: impl Into<String>, reason: impl Into<String>) -> Self {
        SweepError::Spec {
            field: field.into(),
            reason: reason.into(),
        }
    }

    pub fn io(path: &Path, error: std::io::Error) -> Self {
        SweepError::Io {
            path: path.display().to_string(),
            error,
        }
    }

    pub fn other(msg: impl Into<String>) -> Self {
        SweepError::Other(msg.into())
    }

    /// 2 for a bad sweep file or argument, 1 otherwise.
    pub fn exit_code(&self) -> i32 {
        match self {
            SweepError::Spec { .. } => 2,
            _ => 1,
        }
    }

    /// The offending field of a `Spec` error.
    pub fn field(&self) -> Option<&str> {
        match self {
            SweepError::Spec { field, .. } => Some(field),
            _ => None,
        }
    }
}

impl fmt::Display for SweepError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            SweepError::Spec { field, reason } if field.is_empty() => {
                write!(f, "invalid sweep: {reason}")
            }
            SweepError::Spec { field, reason } => {
                write!(f, "invalid sweep field `{field}`: {reason}")
            }
            SweepError::Io { path, error } => write!(f, "{path}: {error}"),
            SweepError::Other(m) => f.write_str(m),
        }
    }
}

impl std::error::Error for SweepError {}

pub(crate) fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> SweepError + '_ {
    move |e| SweepError::io(path, e)
}
