//! One forward pass from Ĉ to the tip for a trial value τ of the base unknown (paper §A, vector
//! form of sheet §6). Every line is affine in τ, so the residual D(τ) is exactly affine (Eq. 33).

use super::chain::{Base, ChainProblem, ChainSolution, Singular, Tip};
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

/// Runs the pass for τ, writing tensions and accelerations into `out`; returns D(τ).
pub fn pass(
    p: &ChainProblem,
    residual: Residual,
    tau: f64,
    out: &mut ChainSolution,
) -> Result<f64, Singular> {
    let n = p.len();
    let (mut t_prev, lddot) = match p.base {
        Base::TensionUnknown => (tau, 0.0),
        Base::Growing { tension } => (tension, tau),
    };
    let mut a_prev = p.base_accel;
    for k in 0..n - 1 {
        let (u, u_next, m) = (p.u[k], p.u[k + 1], p.mass[k]);
        let rod = p.rod[k] + if k == 0 { lddot } else { 0.0 };
        let kink = u.dot(&u_next);
        if kink == 0.0 {
            return Err(Singular(
                "right-angle kink in the three-pass (u_n·u_{n+1} = 0)",
            ));
        }
        // Eq. 16 as T_{n+1} = −(k_n·u_n)/(u_n·u_{n+1}), k_n the known force of Eqs. 10–12.
        let t_next = (t_prev - p.force[k].dot(&u) + m * (a_prev.dot(&u) + rod)) / kink;
        // Newton for P_n; replaces Eqs. 5, 17, 18.
        let a = (u_next * t_next - u * t_prev + p.force[k]) / m;
        out.tension[k] = t_prev;
        out.accel[k] = a;
        a_prev = a;
        t_prev = t_next;
    }
    // tip n = N2 (Eqs. 19–21, 24–30 in vector form)
    let k = n - 1;
    let (u, m, f) = (p.u[k], p.mass[k], p.force[k]);
    let rod = p.rod[k] + if n == 1 { lddot } else { 0.0 };
    out.tension[k] = t_prev;
    let g = f - u * t_prev; // force on the tip other than the constraint force
    let (a, d) = match (residual, p.tip) {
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
            let y = u.dot(&nt);
            let a_t = (a_prev.dot(&u) + rod - b1 * u.dot(&np1) - b2 * u.dot(&np2)) / y;
            let a = nt * a_t + np1 * b1 + np2 * b2;
            (a, m * a_t - g.dot(&nt))
        }
        (
            Residual::TrackNormal1 | Residual::TrackNormal2,
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            },
        ) => {
            // impose the other normal constraint (Eq. 28) and the rod (Eq. 27), leave this one open
            let (e_open, b_open, e_imp, b_imp) = if residual == Residual::TrackNormal1 {
                (np1, b1, np2, b2)
            } else {
                (np2, b2, np1, b1)
            };
            let _ = nt;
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
    out.accel[k] = a;
    out.tip_force = a * m - g;
    out.lddot = lddot;
    Ok(d)
}
