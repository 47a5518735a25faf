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

/// The trial value τ split into the base tension T_0 and L̈ (Eq. 36 or Eq. 52).
fn base_unknowns(base: Base, tau: f64) -> (f64, f64) {
    match base {
        Base::TensionUnknown => (tau, 0.0),
        Base::Growing { tension } => (tension, tau),
    }
}

/// One link of the pass: from the tension T_n of link n and a_{n−1}, the tension of link n+1
/// (Eq. 16 as T_{n+1} = −(k_n·u_n)/(u_n·u_{n+1}), k_n the known force of Eqs. 10–12) and a_n
/// by Newton (replaces Eqs. 5, 17, 18).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn link_step(
    u: Vec3,
    u_next: Vec3,
    inv_kink: f64,
    m: f64,
    f: Vec3,
    rod: f64,
    t_prev: f64,
    a_prev: Vec3,
) -> (f64, Vec3) {
    let t_next = (t_prev - f.dot(&u) + m * (a_prev.dot(&u) + rod)) * inv_kink;
    let a = (u_next * t_next - u * t_prev + f) * (1.0 / m);
    (t_next, a)
}

/// The tip (n = N2, Eqs. 19–21, 24–30 in vector form): given the tip link's tension `t` and
/// a_{N2−1}, the tip's acceleration, its constraint force and the open residual D.
fn tip_step(
    p: &ChainProblem,
    residual: Residual,
    t: f64,
    a_prev: Vec3,
    rod: f64,
) -> (Vec3, Vec3, f64) {
    let k = p.len() - 1;
    let (u, m, f) = (p.u[k], p.mass[k], p.force[k]);
    let g = f - u * t; // force on the tip other than the constraint force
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

/// Passes 1 and 2: D(τ') and D(τ'') propagated side by side (the same equations for both
/// guesses in one sweep, nothing stored). Also returns the turning Θ = Σ|u_{n+1} − u_n|.
pub fn pass_pair(
    p: &ChainProblem,
    residual: Residual,
    tau: [f64; 2],
) -> Result<([f64; 2], f64), Singular> {
    let n = p.len();
    let (t0a, lda) = base_unknowns(p.base, tau[0]);
    let (t0b, ldb) = base_unknowns(p.base, tau[1]);
    let (mut ta, mut tb) = (t0a, t0b);
    let (mut aa, mut ab) = (p.base_accel, p.base_accel);
    let mut turning = 0.0;
    // slices of length n: the loop's indexing needs no bounds checks
    let (us, mass, force, rods) = (&p.u[..n], &p.mass[..n], &p.force[..n], &p.rod[..n]);
    for k in 0..n - 1 {
        let (u, u_next) = (us[k], us[k + 1]);
        let kink = u.dot(&u_next);
        if kink == 0.0 {
            return Err(Singular(
                "right-angle kink in the three-pass (u_n·u_{n+1} = 0)",
            ));
        }
        turning += (u_next - u).norm();
        let inv_kink = 1.0 / kink;
        let (m, f, rod) = (mass[k], force[k], rods[k]);
        let (rod_a, rod_b) = if k == 0 {
            (rod + lda, rod + ldb)
        } else {
            (rod, rod)
        };
        (ta, aa) = link_step(u, u_next, inv_kink, m, f, rod_a, ta, aa);
        (tb, ab) = link_step(u, u_next, inv_kink, m, f, rod_b, tb, ab);
    }
    let rod = p.rod[n - 1];
    let (rod_a, rod_b) = if n == 1 {
        (rod + lda, rod + ldb)
    } else {
        (rod, rod)
    };
    let (_, _, da) = tip_step(p, residual, ta, aa, rod_a);
    let (_, _, db) = tip_step(p, residual, tb, ab, rod_b);
    Ok(([da, db], turning))
}

/// The final pass for τ, writing tensions, accelerations and the tip force into `out`;
/// returns D(τ), which vanishes in exact arithmetic at the root.
pub fn pass(
    p: &ChainProblem,
    residual: Residual,
    tau: f64,
    out: &mut ChainSolution,
) -> Result<f64, Singular> {
    let n = p.len();
    let (mut t_prev, lddot) = base_unknowns(p.base, tau);
    let mut a_prev = p.base_accel;
    let (us, mass, force, rods) = (&p.u[..n], &p.mass[..n], &p.force[..n], &p.rod[..n]);
    let (tension, accel) = (&mut out.tension[..n], &mut out.accel[..n]);
    for k in 0..n - 1 {
        let (u, u_next) = (us[k], us[k + 1]);
        let kink = u.dot(&u_next);
        if kink == 0.0 {
            return Err(Singular(
                "right-angle kink in the three-pass (u_n·u_{n+1} = 0)",
            ));
        }
        let rod = rods[k] + if k == 0 { lddot } else { 0.0 };
        let (t_next, a) = link_step(
            u,
            u_next,
            1.0 / kink,
            mass[k],
            force[k],
            rod,
            t_prev,
            a_prev,
        );
        tension[k] = t_prev;
        accel[k] = a;
        a_prev = a;
        t_prev = t_next;
    }
    let rod = p.rod[n - 1] + if n == 1 { lddot } else { 0.0 };
    let (a, force, d) = tip_step(p, residual, t_prev, a_prev, rod);
    out.tension[n - 1] = t_prev;
    out.accel[n - 1] = a;
    out.tip_force = force;
    out.lddot = lddot;
    Ok(d)
}
