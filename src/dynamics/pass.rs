//! The tip of the forward pass (paper §A, vector form of sheet §6): which equation is left open
//! as the residual D, and the tip step itself. Every line is affine in τ, so D(τ) is exactly
//! affine (Eq. 33).

use super::chain::Tip;
use crate::trajectory::Vec3;

/// Which equation at the tip is left open as the residual D (Discussion item 1): the one along
/// the track-frame direction most aligned with the tip link, so no small divisor appears.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Residual {
    /// Newton along n_t (divisor u·n_t = Y).
    TrackTangent,
    /// The n_p1 acceleration constraint, Eq. 24 (the paper's choice; divisor u·n_p1 = −X).
    TrackNormal1,
    /// The n_p2 acceleration constraint, Eq. 25 (divisor u·n_p2 = −cσ).
    TrackNormal2,
    /// Prescribed or free tip: the tip link's rod equation.
    Rod,
}

pub fn choose_residual(tip: &Tip, u_tip: &Vec3) -> Residual {
    match tip {
        Tip::Track { nt, np1, np2, .. } => {
            let (t, p1, p2) = (
                u_tip.dot(nt).abs(),
                u_tip.dot(np1).abs(),
                u_tip.dot(np2).abs(),
            );
            if t >= p1 && t >= p2 {
                Residual::TrackTangent
            } else if p1 >= p2 {
                Residual::TrackNormal1
            } else {
                Residual::TrackNormal2
            }
        }
        _ => Residual::Rod,
    }
}

/// The tip (n = N2, Eqs. 19–21, 24–30 in vector form): given the tip link's tension `t` and
/// a_{N2−1}, the tip's acceleration, its constraint force and the open residual D.
/// The tip link's direction u, mass m and known force f are given; the affine sensitivity of
/// all this to τ is the same function with f = 0, rod = 0 and the tip `homogeneous`.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn tip_step(
    u: Vec3,
    m: f64,
    f: Vec3,
    tip: &Tip,
    residual: Residual,
    t: f64,
    a_prev: Vec3,
    rod: f64,
) -> (Vec3, Vec3, f64) {
    let g = f - u * t; // force on the tip other than the constraint force
    let (a, d) = match (residual, *tip) {
        (
            Residual::TrackTangent,
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            },
        ) => {
            let a_t = (a_prev.dot(&u) + rod - b1 * u.dot(&np1) - b2 * u.dot(&np2)) / u.dot(&nt);
            let a = nt * a_t + np1 * b1 + np2 * b2;
            (a, m * a_t - g.dot(&nt))
        }
        (
            Residual::TrackNormal1 | Residual::TrackNormal2,
            Tip::Track {
                np1, np2, b1, b2, ..
            },
        ) => {
            // impose the other normal constraint (Eq. 28) and the rod (Eq. 27), leave this one open
            let (e_open, b_open, e_imp, b_imp) = if residual == Residual::TrackNormal1 {
                (np1, b1, np2, b2)
            } else {
                (np2, b2, np1, b1)
            };
            let f_imp = m * b_imp - g.dot(&e_imp);
            let r = m * (a_prev.dot(&u) + rod) - g.dot(&u);
            let f_open = (r - f_imp * u.dot(&e_imp)) / u.dot(&e_open);
            let a = (g + e_open * f_open + e_imp * f_imp) / m;
            (a, a.dot(&e_open) - b_open)
        }
        (_, tip) => {
            let (a, _) = tip.resolve(g, m);
            (a, (a - a_prev).dot(&u) - rod)
        }
    };
    (a, a * m - g, d)
}

/// The tip condition with its inhomogeneous parts (b_i, a prescribed acceleration) zeroed: what
/// the τ-sensitivity of the pass sees.
pub fn homogeneous(tip: &Tip) -> Tip {
    match *tip {
        Tip::Track { nt, np1, np2, .. } => Tip::Track {
            nt,
            np1,
            np2,
            b1: 0.0,
            b2: 0.0,
        },
        Tip::Prescribed { .. } => Tip::Prescribed {
            accel: Vec3::zeros(),
        },
        Tip::Free => Tip::Free,
    }
}
