//! Why a deployment failed, typed: a stable kind (the same on the CPU engine and the GPU
//! kernel, so sweeps group failures by it), the time it happened, and the full message. The
//! message is what `summary.json`'s `reason` has always held; the kind and the time are the
//! `fail_kind` / `fail_t_s` fields and results columns. The GPU kernel reports a
//! [`FailCause`] by its stable codes; [`FailReason`]'s `Display` is its one message.

pub use crate::dynamics::Singular;
use crate::events::EventKind;

// The kernel's codes of a failure (simulate.wgsl SU_REASON, its detail SU_FAIL_DETAIL, and
// dynamics.wgsl EvalInfo::status): owned here, where they are decoded ([`FailCause`]), and
// handed to the kernels by `backend::gpu::codes`.
pub const FAIL_NONE: u32 = 0;
/// detail: the EvalInfo status, or SING_*
pub const FAIL_SINGULAR: u32 = 1;
pub const FAIL_CAPACITY: u32 = 2;
/// x: h
pub const FAIL_UNDERFLOW: u32 = 3;
pub const FAIL_MAX_STEPS: u32 = 4;
pub const FAIL_NONFINITE: u32 = 5;
/// x: the drift
pub const FAIL_ROD_DRIFT: u32 = 6;
/// x: the drift
pub const FAIL_TIP_DRIFT: u32 = 7;
pub const FAIL_THREE_PASS: u32 = 8;
/// detail: the event kind; t, x: the final bracket
pub const FAIL_LOCATE: u32 = 9;
/// detail: the driver phase
pub const FAIL_LOOP_LIMIT: u32 = 10;
/// x: M_eff
pub const FAIL_ELASTIC_INERTIA: u32 = 11;
pub const FAIL_ELASTIC_COLLAPSE: u32 = 12;
/// The GPU kernel's elastic line needs more nodes than its buffers hold (one link's slots
/// per node). detail: the nodes needed; x: the capacity
pub const FAIL_LINE_CAPACITY: u32 = 13;
/// A FAIL_SINGULAR detail beyond the EvalInfo statuses: a released link ⟂ TP (Eq. 42).
pub const SING_PERPENDICULAR: u32 = 100;
/// The elastic line's zero-length segment (elastic_line.rs, elastic_line.wgsl).
pub const SING_SEGMENT_COLLAPSED: u32 = 101;

/// The chain solve's outcome (EvalInfo::status; a [`Singular`]'s detail code).
pub const STATUS_OK: u32 = 0;
pub const STATUS_KINK: u32 = 1;
pub const STATUS_SLOPE: u32 = 2;
pub const STATUS_NONFINITE: u32 = 3;
pub const STATUS_PIVOT: u32 = 4;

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

/// What stopped a deployment, typed, for both backends: the CPU driver makes one where it
/// stops, the GPU's host decodes the kernel's codes into one ([`FailCause::from_code`]); each
/// has a stable code and detail (the kernel's `FAIL_*` / `SING_*` / `STATUS_*` above, handed
/// to the kernels by `backend::gpu::codes`), its [`FailKind`], and the figures its message
/// ([`FailReason`]'s `Display`, the one text of each) names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FailCause {
    /// At the time of the failure.
    Singular(Singular),
    /// Within the step from the time of the failure (the CPU's trial steps and sub-steps;
    /// the kernel reports it as [`FailCause::Singular`]).
    SingularInStep(Singular),
    /// At the initial state (the CPU's start; the kernel reports it as
    /// [`FailCause::Singular`]).
    SingularAtStart(Singular),
    LinkCapacity {
        max_links: usize,
    },
    StepUnderflow {
        h_s: f64,
    },
    StepLimit {
        max_steps: u64,
    },
    NonFinite,
    RodDrift {
        drift: f64,
        limit: f64,
    },
    TipDrift {
        drift_m: f64,
        limit_m: f64,
    },
    /// `event` (an `EV_*` code) not located to `tol_s` within [t, t_hi_s].
    EventLocation {
        event: u32,
        t_hi_s: f64,
        tol_s: f64,
    },
    /// The GPU implementation ended the kernel's loop (in driver phase `phase`).
    LoopGuard {
        phase: u32,
    },
    /// The effective inertia at the elastic arrest is not finite and positive.
    ElasticInertia {
        m_eff_kg: f64,
    },
    ElasticCollapse,
    /// The GPU kernel's buffers hold `capacity` nodes (`simulation.max_links`: one link's
    /// slots per node) and the elastic line needs `nodes`.
    LineCapacity {
        nodes: u32,
        capacity: usize,
    },
}

/// A singular configuration's detail code (`STATUS_*` of the solve, or `SING_*`); the
/// three-pass's ill-conditioning has a code of its own ([`FAIL_THREE_PASS`]) and detail 0.
fn singular_detail(s: Singular) -> u32 {
    match s {
        Singular::RightAngleKink => STATUS_KINK,
        Singular::ThreePassSlope => STATUS_SLOPE,
        Singular::ThreePassNonFinite => STATUS_NONFINITE,
        Singular::ZeroPivot => STATUS_PIVOT,
        Singular::ReleasedPerpendicular => SING_PERPENDICULAR,
        Singular::SegmentCollapsed => SING_SEGMENT_COLLAPSED,
        Singular::ThreePassIllConditioned => 0,
    }
}

/// Codes the kernel reported that this build cannot decode (a kernel and host out of step).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct UnknownFailCode {
    pub code: u32,
    pub detail: u32,
}

impl std::fmt::Display for UnknownFailCode {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "the GPU kernel stopped with reason code {} (detail {}), which this build does not know",
            self.code, self.detail
        )
    }
}

impl std::error::Error for UnknownFailCode {}

/// The configured limits a failure message names.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailLimits {
    pub max_links: usize,
    pub max_steps: u64,
    pub rod_drift_limit: f64,
    pub max_tip_drift_m: f64,
    pub event_time_tol_s: f64,
}

/// A cause and the time it happened; its `Display` is the one message of each cause.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FailReason {
    pub cause: FailCause,
    pub t_s: f64,
}

impl FailCause {
    /// The stable code (`FAIL_*`).
    pub fn code(&self) -> u32 {
        match *self {
            FailCause::Singular(s)
            | FailCause::SingularInStep(s)
            | FailCause::SingularAtStart(s) => match s {
                Singular::ThreePassIllConditioned => FAIL_THREE_PASS,
                _ => FAIL_SINGULAR,
            },
            FailCause::LinkCapacity { .. } => FAIL_CAPACITY,
            FailCause::StepUnderflow { .. } => FAIL_UNDERFLOW,
            FailCause::StepLimit { .. } => FAIL_MAX_STEPS,
            FailCause::NonFinite => FAIL_NONFINITE,
            FailCause::RodDrift { .. } => FAIL_ROD_DRIFT,
            FailCause::TipDrift { .. } => FAIL_TIP_DRIFT,
            FailCause::EventLocation { .. } => FAIL_LOCATE,
            FailCause::LoopGuard { .. } => FAIL_LOOP_LIMIT,
            FailCause::ElasticInertia { .. } => FAIL_ELASTIC_INERTIA,
            FailCause::ElasticCollapse => FAIL_ELASTIC_COLLAPSE,
            FailCause::LineCapacity { .. } => FAIL_LINE_CAPACITY,
        }
    }

    /// The stable detail code (the singularity, the event kind, the driver phase; else 0).
    pub fn detail(&self) -> u32 {
        match *self {
            FailCause::Singular(s)
            | FailCause::SingularInStep(s)
            | FailCause::SingularAtStart(s) => singular_detail(s),
            FailCause::EventLocation { event, .. } => event,
            FailCause::LoopGuard { phase } => phase,
            FailCause::LineCapacity { nodes, .. } => nodes,
            _ => 0,
        }
    }

    pub fn kind(&self) -> FailKind {
        match self {
            FailCause::Singular(_)
            | FailCause::SingularInStep(_)
            | FailCause::SingularAtStart(_)
            | FailCause::ElasticInertia { .. } => FailKind::Singular,
            FailCause::LinkCapacity { .. } | FailCause::LineCapacity { .. } => {
                FailKind::LinkCapacity
            }
            FailCause::StepUnderflow { .. } => FailKind::StepUnderflow,
            FailCause::StepLimit { .. } => FailKind::StepLimit,
            FailCause::NonFinite => FailKind::NonFinite,
            FailCause::RodDrift { .. } => FailKind::RodDrift,
            FailCause::TipDrift { .. } => FailKind::TipDrift,
            FailCause::EventLocation { .. } => FailKind::EventLocation,
            FailCause::LoopGuard { .. } => FailKind::GpuLoopGuard,
            FailCause::ElasticCollapse => FailKind::ElasticCollapse,
        }
    }

    /// The cause the kernel reports as (`SU_REASON`, `SU_FAIL_DETAIL`, `SR_FAIL_X`): x is h,
    /// a drift, M_eff or the bracket's end, as the code says. A code or a singular detail
    /// this build does not know is an error, not a default.
    pub fn from_code(
        code: u32,
        detail: u32,
        x: f64,
        limits: &FailLimits,
    ) -> Result<FailCause, UnknownFailCode> {
        let unknown = UnknownFailCode { code, detail };
        Ok(match code {
            FAIL_SINGULAR => FailCause::Singular(
                Singular::ALL
                    .into_iter()
                    .filter(|&s| s != Singular::ThreePassIllConditioned)
                    .find(|&s| singular_detail(s) == detail)
                    .ok_or(unknown)?,
            ),
            FAIL_CAPACITY => FailCause::LinkCapacity {
                max_links: limits.max_links,
            },
            FAIL_UNDERFLOW => FailCause::StepUnderflow { h_s: x },
            FAIL_MAX_STEPS => FailCause::StepLimit {
                max_steps: limits.max_steps,
            },
            FAIL_NONFINITE => FailCause::NonFinite,
            FAIL_ROD_DRIFT => FailCause::RodDrift {
                drift: x,
                limit: limits.rod_drift_limit,
            },
            FAIL_TIP_DRIFT => FailCause::TipDrift {
                drift_m: x,
                limit_m: limits.max_tip_drift_m,
            },
            FAIL_THREE_PASS => FailCause::Singular(Singular::ThreePassIllConditioned),
            FAIL_LOCATE if EventKind::from_code(detail).is_some() => FailCause::EventLocation {
                event: detail,
                t_hi_s: x,
                tol_s: limits.event_time_tol_s,
            },
            FAIL_LOOP_LIMIT => FailCause::LoopGuard { phase: detail },
            FAIL_ELASTIC_INERTIA => FailCause::ElasticInertia { m_eff_kg: x },
            FAIL_ELASTIC_COLLAPSE => FailCause::ElasticCollapse,
            FAIL_LINE_CAPACITY => FailCause::LineCapacity {
                nodes: detail,
                capacity: x as usize,
            },
            _ => return Err(unknown),
        })
    }

    /// This cause at time `t_s`, as the engine's [`Failure`].
    pub fn at(self, t_s: f64) -> Failure {
        FailReason { cause: self, t_s }.failure()
    }
}

impl FailReason {
    pub fn kind(&self) -> FailKind {
        self.cause.kind()
    }

    /// As the engine's [`Failure`].
    pub fn failure(&self) -> Failure {
        Failure::new(self.kind(), self.t_s, self.to_string())
    }
}

impl std::fmt::Display for FailReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let t = self.t_s;
        match self.cause {
            FailCause::Singular(s) => write!(f, "singular configuration at t = {t:.9} s: {s}"),
            FailCause::SingularInStep(s) => {
                write!(f, "singular configuration near t = {t:.9} s: {s}")
            }
            FailCause::SingularAtStart(s) => write!(f, "singular configuration at t = 0: {s}"),
            FailCause::LinkCapacity { max_links } => write!(
                f,
                "link capacity exceeded at t = {t:.9} s (simulation.max_links = {max_links})"
            ),
            FailCause::StepUnderflow { h_s } => {
                write!(f, "step size underflow at t = {t:.9} s (h = {h_s:e} s)")
            }
            FailCause::StepLimit { max_steps } => {
                write!(f, "step limit simulation.max_steps = {max_steps} reached")
            }
            FailCause::NonFinite => write!(f, "non-finite state at t = {t:.9} s"),
            FailCause::RodDrift { drift, limit } => write!(
                f,
                "health check: rod-length drift {drift:.3e} in one step at t = {t:.9} s (limit {limit:e})"
            ),
            FailCause::TipDrift { drift_m, limit_m } => write!(
                f,
                "health check: the tip left TP by {drift_m:.3e} m at t = {t:.9} s (limit simulation.max_tip_drift_m = {limit_m:e})"
            ),
            FailCause::EventLocation {
                event,
                t_hi_s,
                tol_s,
            } => write!(
                f,
                "event {} not located to {tol_s:e} s within [{t:.12}, {t_hi_s:.12}] s",
                EventKind::from_code(event).map_or("unknown", |k| k.name())
            ),
            FailCause::LoopGuard { phase } => write!(
                f,
                "the GPU implementation ended the kernel's loop at t = {t:.9} s (phase {phase}); on llvmpipe, lower simulate.rs LLVMPIPE_LOOP_BUDGET"
            ),
            FailCause::ElasticInertia { m_eff_kg } => write!(
                f,
                "singular configuration at t = {t:.9} s: the chain's effective inertia at the elastic arrest is M_eff = {m_eff_kg:e} kg (must be finite and > 0)"
            ),
            FailCause::ElasticCollapse => {
                write!(f, "elastic end element collapsed at t = {t:.9} s")
            }
            FailCause::LineCapacity { nodes, capacity } => write!(
                f,
                "elastic line capacity exceeded at t = {t:.9} s: the line needs {nodes} nodes and the GPU kernel holds {capacity} (one link's slots per node, simulation.max_links): raise simulation.max_links or cable.elastic_segment_length_m, or use --backend cpu"
            ),
        }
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

    fn limits() -> FailLimits {
        FailLimits {
            max_links: 512,
            max_steps: 1000,
            rod_drift_limit: 1e-6,
            max_tip_drift_m: 1e-3,
            event_time_tol_s: 1e-10,
        }
    }

    /// Every cause the kernel can report survives its encoding (code, detail, x) unchanged,
    /// and the codes of distinct causes differ (the GPU could not tell them apart otherwise).
    #[test]
    fn causes_round_trip_through_their_codes() {
        let l = limits();
        let mut causes: Vec<FailCause> =
            Singular::ALL.into_iter().map(FailCause::Singular).collect();
        causes.extend([
            FailCause::LinkCapacity { max_links: 512 },
            FailCause::StepUnderflow { h_s: 1e-14 },
            FailCause::StepLimit { max_steps: 1000 },
            FailCause::NonFinite,
            FailCause::RodDrift {
                drift: 2e-6,
                limit: 1e-6,
            },
            FailCause::TipDrift {
                drift_m: 2e-3,
                limit_m: 1e-3,
            },
            FailCause::EventLocation {
                event: EventKind::SplitC.code(),
                t_hi_s: 1.5,
                tol_s: 1e-10,
            },
            FailCause::LoopGuard { phase: 9 },
            FailCause::ElasticInertia { m_eff_kg: -1.0 },
            FailCause::ElasticCollapse,
            FailCause::LineCapacity {
                nodes: 700,
                capacity: 512,
            },
        ]);
        let mut codes = Vec::new();
        for c in &causes {
            let x = match *c {
                FailCause::StepUnderflow { h_s } => h_s,
                FailCause::RodDrift { drift, .. } => drift,
                FailCause::TipDrift { drift_m, .. } => drift_m,
                FailCause::EventLocation { t_hi_s, .. } => t_hi_s,
                FailCause::ElasticInertia { m_eff_kg } => m_eff_kg,
                FailCause::LineCapacity { capacity, .. } => capacity as f64,
                _ => 0.0,
            };
            assert_eq!(FailCause::from_code(c.code(), c.detail(), x, &l), Ok(*c));
            assert_ne!(c.code(), FAIL_NONE, "{c:?}");
            codes.push((c.code(), c.detail()));
        }
        codes.sort();
        codes.dedup();
        assert_eq!(codes.len(), causes.len());
    }

    /// A code or detail this build does not know decodes to an error, not a default cause.
    #[test]
    fn unknown_codes_are_errors() {
        let l = limits();
        let unknown = |code, detail| FailCause::from_code(code, detail, 0.0, &l);
        assert_eq!(
            unknown(99, 0),
            Err(UnknownFailCode {
                code: 99,
                detail: 0
            })
        );
        assert_eq!(
            unknown(FAIL_NONE, 0),
            Err(UnknownFailCode { code: 0, detail: 0 })
        );
        // a singular detail beyond the solve's statuses and SING_*, and an event code no event has
        assert!(unknown(FAIL_SINGULAR, 42).is_err());
        assert!(unknown(FAIL_SINGULAR, STATUS_OK).is_err());
        assert!(unknown(FAIL_LOCATE, 999).is_err());
        assert!(unknown(99, 7)
            .unwrap_err()
            .to_string()
            .contains("reason code 99 (detail 7)"));
    }

    /// Every failure code the kernel's WGSL names decodes to the text the CPU engine writes
    /// for the same failure: the texts below are main's CPU messages (src/simulate/*.rs,
    /// src/dynamics, src/events.rs before they went through this enum), written out here so
    /// that neither backend's formatting is checked against itself. The GPU wrote e.g.
    /// "right-angle kink (u_n·u_{n+1} = 0) in the three-pass" before.
    #[test]
    fn every_kernel_code_decodes_to_the_cpus_text() {
        let l = limits();
        let t = 1.25;
        let sing = |what: &str| format!("singular configuration at t = 1.250000000 s: {what}");
        // (code, detail, x, the CPU's message)
        let cases: Vec<(&str, u32, u32, f64, String)> = vec![
            ("STATUS_KINK", FAIL_SINGULAR, STATUS_KINK, 0.0, sing("right-angle kink in the three-pass (u_n·u_{n+1} = 0)")),
            ("STATUS_SLOPE", FAIL_SINGULAR, STATUS_SLOPE, 0.0, sing("three-pass slope α = 0 (constraint forces indeterminate)")),
            ("STATUS_NONFINITE", FAIL_SINGULAR, STATUS_NONFINITE, 0.0, sing("three-pass produced a non-finite base force")),
            ("STATUS_PIVOT", FAIL_SINGULAR, STATUS_PIVOT, 0.0, sing("zero pivot in the stable solve (constraints redundant)")),
            ("SING_PERPENDICULAR", FAIL_SINGULAR, SING_PERPENDICULAR, 0.0, sing("released link perpendicular to TP (Eq. 42 denominator Y = 0)")),
            ("FAIL_CAPACITY", FAIL_CAPACITY, 0, 0.0, "link capacity exceeded at t = 1.250000000 s (simulation.max_links = 512)".into()),
            ("FAIL_UNDERFLOW", FAIL_UNDERFLOW, 0, 1e-14, "step size underflow at t = 1.250000000 s (h = 1e-14 s)".into()),
            ("FAIL_MAX_STEPS", FAIL_MAX_STEPS, 0, 0.0, "step limit simulation.max_steps = 1000 reached".into()),
            ("FAIL_NONFINITE", FAIL_NONFINITE, 0, 0.0, "non-finite state at t = 1.250000000 s".into()),
            ("FAIL_ROD_DRIFT", FAIL_ROD_DRIFT, 0, 2e-6, "health check: rod-length drift 2.000e-6 in one step at t = 1.250000000 s (limit 1e-6)".into()),
            ("FAIL_TIP_DRIFT", FAIL_TIP_DRIFT, 0, 2e-3, "health check: the tip left TP by 2.000e-3 m at t = 1.250000000 s (limit simulation.max_tip_drift_m = 1e-3)".into()),
            ("FAIL_THREE_PASS", FAIL_THREE_PASS, 0, 0.0, sing("three-pass ill-conditioned (post-pass residual above 1e-3): use --solver stable or auto")),
            ("FAIL_LOCATE", FAIL_LOCATE, EventKind::PayoutStart.code(), 1.5, "event payout_start not located to 1e-10 s within [1.250000000000, 1.500000000000] s".into()),
            ("FAIL_ELASTIC_INERTIA", FAIL_ELASTIC_INERTIA, 0, -1.0, sing("the chain's effective inertia at the elastic arrest is M_eff = -1e0 kg (must be finite and > 0)")),
            ("FAIL_ELASTIC_COLLAPSE", FAIL_ELASTIC_COLLAPSE, 0, 0.0, "elastic end element collapsed at t = 1.250000000 s".into()),
            ("SING_SEGMENT_COLLAPSED", FAIL_SINGULAR, SING_SEGMENT_COLLAPSED, 0.0, sing(&Singular::SegmentCollapsed.to_string())),
            // GPU only: the CPU's line has no fixed node capacity
            ("FAIL_LINE_CAPACITY", FAIL_LINE_CAPACITY, 700, 512.0, "elastic line capacity exceeded at t = 1.250000000 s: the line needs 700 nodes and the GPU kernel holds 512 (one link's slots per node, simulation.max_links): raise simulation.max_links or cable.elastic_segment_length_m, or use --backend cpu".into()),
            // GPU only: the CPU has no loop guard
            ("FAIL_LOOP_LIMIT", FAIL_LOOP_LIMIT, 3, 0.0, "the GPU implementation ended the kernel's loop at t = 1.250000000 s (phase 3); on llvmpipe, lower simulate.rs LLVMPIPE_LOOP_BUDGET".into()),
        ];
        for (name, code, detail, x, cpu) in &cases {
            let cause = FailCause::from_code(*code, *detail, *x, &l)
                .unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(FailReason { cause, t_s: t }.to_string(), *cpu, "{name}");
        }
        // Every code and detail the kernel's sources name is one of the cases (FAIL_NONE and
        // STATUS_OK are no failure): a new kernel code without its decode fails here.
        // (FAIL_SINGULAR is decoded by its details: the STATUS_* and SING_* cases)
        let mut covered: Vec<&str> = cases.iter().map(|c| c.0).collect();
        covered.push("FAIL_SINGULAR");
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("shaders");
        let mut named = std::collections::BTreeSet::new();
        for entry in std::fs::read_dir(&dir).unwrap() {
            let text = std::fs::read_to_string(entry.unwrap().path()).unwrap();
            for word in text.split(|c: char| !(c.is_ascii_alphanumeric() || c == '_')) {
                let code = ["FAIL_", "STATUS_", "SING_"]
                    .iter()
                    .any(|p| word.starts_with(p))
                    && !word.ends_with('_')
                    && word.chars().all(|c| c.is_ascii_uppercase() || c == '_');
                if code && !["FAIL_NONE", "STATUS_OK"].contains(&word) {
                    named.insert(word.to_string());
                }
            }
        }
        assert!(named.len() >= 15, "the kernel names {named:?}");
        for n in &named {
            assert!(
                covered.contains(&n.as_str()),
                "the kernel's {n} has no decode test"
            );
        }
    }

    /// One message per cause, naming the time and the limit it broke.
    #[test]
    fn messages_name_the_time_and_the_limit() {
        let r = FailReason {
            cause: FailCause::TipDrift {
                drift_m: 2e-3,
                limit_m: 1e-3,
            },
            t_s: 1.25,
        };
        let f = r.failure();
        assert_eq!(f.kind, FailKind::TipDrift);
        assert_eq!(f.t_s, Some(1.25));
        assert_eq!(
            f.message,
            "health check: the tip left TP by 2.000e-3 m at t = 1.250000000 s (limit simulation.max_tip_drift_m = 1e-3)"
        );
        let e = FailReason {
            cause: FailCause::EventLocation {
                event: EventKind::PayoutStart.code(),
                t_hi_s: 0.5,
                tol_s: 1e-10,
            },
            t_s: 0.25,
        };
        assert!(e.to_string().starts_with("event payout_start not located"));
    }
}
