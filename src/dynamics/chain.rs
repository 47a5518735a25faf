//! The constraint-force problem of the chain at one instant, shared by the acceleration solve
//! (dynamics) and the impulse solve (arrest): unknown rod tensions T_n (or impulses), point
//! accelerations a_n (or velocity jumps), the tip's constraint force and, when the first link
//! grows, L̈.
//!
//! Equations (vector form of Eqs. 13–21, 24–25, sheet §6):
//!   Newton  m_n a_n = −T_n u_n + T_{n+1} u_{n+1} + f_n            (tip: + F, F ⊥ free dirs)
//!   rods    (a_n − a_{n−1})·u_n = rod_n  (+ L̈ for n = 0 while the first link grows)
//!   base    a_{−1} = a^Ĉ;  tip  a_tip·e_i = b_i on its constrained directions e_i.

use crate::trajectory::Vec3;

/// What is unknown at the base Ĉ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Base {
    /// L fixed: T_0 (the tension at Ĉ) is the affine unknown τ (Eq. 36).
    TensionUnknown,
    /// L grows with T_0 = the given tension (T̄, or 0 after disconnection): τ = L̈ (Eq. 52).
    Growing { tension: f64 },
}

/// The tip's end condition at this instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Tip {
    /// Sliding on TP: a·n_p1 = b1, a·n_p2 = b2 (Eqs. 24–25); n_t free.
    Track {
        nt: Vec3,
        np1: Vec3,
        np2: Vec3,
        b1: f64,
        b2: f64,
    },
    /// All three directions prescribed (fixed point: zero acceleration).
    Prescribed {
        accel: Vec3,
    },
    Free,
}

impl Tip {
    /// The tip's acceleration given the force on it other than the constraint force, g:
    /// free directions from Newton, constrained ones prescribed. Returns (a, constraint force).
    pub fn resolve(&self, g: Vec3, m: f64) -> (Vec3, Vec3) {
        match *self {
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            } => {
                let a = nt * (g.dot(&nt) / m) + np1 * b1 + np2 * b2;
                (a, a * m - g)
            }
            Tip::Prescribed { accel } => (accel, accel * m - g),
            Tip::Free => (g / m, Vec3::zeros()),
        }
    }

    /// uᵀ P u and (P f)·u + m b·u pieces of the tip row: P projects onto the free directions.
    pub fn free_projection(&self, u: &Vec3, f: &Vec3) -> (f64, f64, f64) {
        match *self {
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            } => {
                let ut = u.dot(&nt);
                (
                    ut * ut,
                    f.dot(&nt) * ut,
                    b1 * u.dot(&np1) + b2 * u.dot(&np2),
                )
            }
            Tip::Prescribed { accel } => (0.0, 0.0, accel.dot(u)),
            Tip::Free => (u.dot(u), f.dot(u), 0.0),
        }
    }
}

/// Inputs of one constraint-force solve (borrowed from the workspace).
pub struct ChainProblem<'a> {
    pub u: &'a [Vec3],
    pub mass: &'a [f64],
    /// f_n: every known force on P_n (gravity, drag, bending, the tip's thrust ρv²n_t).
    pub force: &'a [Vec3],
    /// The known part of (a_n − a_{n−1})·u_n: −L_n|u̇_n|² (velocity terms of Eq. 5).
    pub rod: &'a [f64],
    pub base_accel: Vec3,
    pub base: Base,
    pub tip: Tip,
}

impl ChainProblem<'_> {
    pub fn len(&self) -> usize {
        self.u.len()
    }
    pub fn is_empty(&self) -> bool {
        self.u.is_empty()
    }
}

/// Which algorithm produced a solution.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverUsed {
    ThreePass,
    Stable,
}

/// Outputs of one solve.
#[derive(Debug, Clone, Default)]
pub struct ChainSolution {
    /// T_n, tension of link n (T_0 is the tension at Ĉ, Eq. 44).
    pub tension: Vec<f64>,
    pub accel: Vec<Vec3>,
    /// Constraint force on the tip (F1 n_p1 + F2 n_p2 on TP).
    pub tip_force: Vec3,
    /// L̈ when the first link grows, else 0.
    pub lddot: f64,
    pub solver: Option<SolverUsed>,
    /// Σ_n 2 sin(θ_n/2) = Σ |u_{n+1} − u_n|: the cable's turning angle Θ (to O(θ³) per kink).
    pub turning: f64,
    /// Three-pass only: its conditioning estimate n·ε·max(max|p|, |τ|·max|q|)/max|T|, the
    /// tensions' relative rounding error (three_pass.rs); after `auto` fell back to the stable
    /// path, the estimate that made it.
    pub residual: f64,
}

impl ChainSolution {
    pub fn resize(&mut self, n: usize) {
        self.tension.resize(n, 0.0);
        self.accel.resize(n, Vec3::zeros());
    }
}

/// A singular configuration: a divisor or pivot of the solve vanished, or an event's. One
/// enum for both backends: the kernel reports it by its codes (`crate::failure`), and its
/// `Display` is the one text of each (the CPU's; `crate::failure::FailReason` wraps it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Singular {
    /// Some κ_n = u_n·u_{n+1} is 0: the three-pass divides by it.
    RightAngleKink,
    /// The three-pass slope α = 0: its constraint forces are indeterminate.
    ThreePassSlope,
    ThreePassNonFinite,
    /// The stable solve's constraints are redundant.
    ZeroPivot,
    /// A released link perpendicular to TP (Eq. 42's denominator Y = 0).
    ReleasedPerpendicular,
    /// `--solver three-pass`: the post-pass residual above `THREE_PASS_FAIL_RESIDUAL`.
    ThreePassIllConditioned,
    /// Two nodes of the elastic line coincide (a segment of zero length: its direction is
    /// undefined).
    SegmentCollapsed,
}

impl Singular {
    pub const ALL: [Singular; 7] = [
        Singular::RightAngleKink,
        Singular::ThreePassSlope,
        Singular::ThreePassNonFinite,
        Singular::ZeroPivot,
        Singular::ReleasedPerpendicular,
        Singular::ThreePassIllConditioned,
        Singular::SegmentCollapsed,
    ];

    pub const fn text(self) -> &'static str {
        match self {
            Singular::RightAngleKink => "right-angle kink in the three-pass (u_n·u_{n+1} = 0)",
            Singular::ThreePassSlope => "three-pass slope α = 0 (constraint forces indeterminate)",
            Singular::ThreePassNonFinite => "three-pass produced a non-finite base force",
            Singular::ZeroPivot => "zero pivot in the stable solve (constraints redundant)",
            Singular::ReleasedPerpendicular => {
                "released link perpendicular to TP (Eq. 42 denominator Y = 0)"
            }
            Singular::ThreePassIllConditioned => {
                "three-pass ill-conditioned (post-pass residual above 1e-3): use --solver stable or auto"
            }
            Singular::SegmentCollapsed => {
                "elastic line: two nodes coincide (a segment of zero length)"
            }
        }
    }
}

impl std::fmt::Display for Singular {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.text())
    }
}

/// Σ |u_{n+1} − u_n|, the conditioning monitor of the three-pass (its rounding error grows
/// roughly like e^Θ).
pub fn turning_angle(u: &[Vec3]) -> f64 {
    u.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}
