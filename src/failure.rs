//! Why a deployment failed, typed: a stable kind (the same on the CPU engine and the GPU
//! kernel, so sweeps group failures by it), the time it happened, and the full message. The
//! message is what `summary.json`'s `reason` has always held; the kind and the time are the
//! `fail_kind` / `fail_t_s` fields and results columns. The GPU kernel's reason codes are
//! given their kind beside their message, in `failure_reason` (`backend/gpu/simulate.rs`).

/// The kinds of numerical failure, with their stable names (results column `fail_kind`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum FailKind {
    /// A singular or ill-conditioned configuration (kink, zero pivot, M_eff ≤ 0, …).
    Singular,
    /// More links than `simulation.max_links` (or the GPU batch's capacity).
    LinkCapacity,
    /// The step size fell below its floor.
    StepUnderflow,
    /// `simulation.max_steps` reached.
    StepLimit,
    /// A NaN or infinity in the state.
    NonFinite,
    /// Health check: the rod lengths drifted in one step.
    RodDrift,
    /// Health check: the tip left TP.
    TipDrift,
    /// An event could not be located to the event tolerance.
    EventLocation,
    /// The elastic end element slackened by more than its length.
    ElasticCollapse,
    /// The GPU kernel's loop was cut (llvmpipe's loop guard).
    GpuLoopGuard,
    /// The sampled scenario built no model (a sweep row, not an engine failure).
    InvalidModel,
    /// The engine panicked (a bug; the sweep goes on).
    Panic,
    /// The backend gave no result (a GPU error, a short batch).
    Backend,
    /// A GPU reason code this build does not know.
    Unknown,
}

impl FailKind {
    pub const ALL: [FailKind; 14] = [
        FailKind::Singular,
        FailKind::LinkCapacity,
        FailKind::StepUnderflow,
        FailKind::StepLimit,
        FailKind::NonFinite,
        FailKind::RodDrift,
        FailKind::TipDrift,
        FailKind::EventLocation,
        FailKind::ElasticCollapse,
        FailKind::GpuLoopGuard,
        FailKind::InvalidModel,
        FailKind::Panic,
        FailKind::Backend,
        FailKind::Unknown,
    ];

    pub const fn name(self) -> &'static str {
        match self {
            FailKind::Singular => "singular",
            FailKind::LinkCapacity => "link_capacity",
            FailKind::StepUnderflow => "step_underflow",
            FailKind::StepLimit => "step_limit",
            FailKind::NonFinite => "non_finite",
            FailKind::RodDrift => "rod_drift",
            FailKind::TipDrift => "tip_drift",
            FailKind::EventLocation => "event_location",
            FailKind::ElasticCollapse => "elastic_collapse",
            FailKind::GpuLoopGuard => "gpu_loop_guard",
            FailKind::InvalidModel => "invalid_model",
            FailKind::Panic => "panic",
            FailKind::Backend => "backend",
            FailKind::Unknown => "unknown",
        }
    }
}

impl std::fmt::Display for FailKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// A failed deployment: its kind, when (None where no time applies), and the message.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub kind: FailKind,
    pub t_s: Option<f64>,
    pub message: String,
}

impl Failure {
    pub fn new(kind: FailKind, t_s: f64, message: String) -> Failure {
        Failure {
            kind,
            t_s: Some(t_s),
            message,
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.message)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names are the results column's values: stable, distinct, snake_case.
    #[test]
    fn names_are_distinct_snake_case() {
        let mut names: Vec<&str> = FailKind::ALL.iter().map(|k| k.name()).collect();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), FailKind::ALL.len());
        assert!(names
            .iter()
            .all(|n| n.chars().all(|c| c.is_ascii_lowercase() || c == '_')));
    }
}
