//! The paper's three-pass procedure (§A, Eqs. 33–36; Eq. 52 for L̈) as one affine sweep: every
//! quantity of the forward pass is affine in the base unknown τ, so the pass carries the value
//! at τ = 0 (p) and the sensitivity ∂/∂τ (q) side by side, the root of D(τ) = D_p + τ D_q
//! replaces the secant of Eq. 36, and the third pass is T = p + τ q, link by link.
//!
//! The recurrence. Link n's rod equation and Newton at P_n (Eqs. 13–18 in vector form) give
//! T_{n+1} = (T_n|u_n|² − f_n·u_n + m_n (a_{n−1}·u_n + rod_n))/κ_n, κ_n = u_n·u_{n+1}, and
//! a_n·u_{n+1} = (T_{n+1}|u_{n+1}|² − κ_n T_n + f_n·u_{n+1})/m_n. Eliminating a leaves a
//! three-term scalar recurrence in the tensions alone,
//!   T_{j+1} = α_j T_j + β_j T_{j−1} + γ_j,   r_j = m_j/m_{j−1},
//!   α_j = (1 + r_j)|u_j|²/κ_j,  β_j = −r_j κ_{j−1}/κ_j,  γ_j = (r_j f_{j−1}·u_j − f_j·u_j + m_j rod_j)/κ_j,
//! with |u_j|² kept in both of link j's Newton terms: the state drifts off |u| = 1 between
//! projections, and the equations (Newton, rods) hold for the directions as they are.
//! whose coefficients are computed for all links at once (packed), leaving one multiply-add per
//! link on the loop-carried chain.
//!
//! Conditioning. Forward shooting loses the digits that cancel in T = p + τ q, so
//! `residual` = n·ε·max(|p|, |τ q|)/max|T| estimates the tensions' relative rounding error
//! (it replaces the post-pass residual |D(τ*)| of the old three passes); `auto` switches to the
//! stable path above `AUTO_MAX_RESIDUAL`.

use super::chain::{Base, Singular, Tip};
use super::pass::{choose_residual, homogeneous, tip_step};
use super::soa::{max_abs, LinkArrays};
use crate::trajectory::Vec3;

/// The three-pass's own result besides the tensions (written into `a.p`… and `tension`).
#[derive(Debug, Clone, Copy)]
pub struct Solved {
    pub tip_accel: Vec3,
    pub tip_force: Vec3,
    pub lddot: f64,
    pub residual: f64,
}

/// Solves the problem held in `a` (after `a.prepare(n)`, which must not have found a right
/// angle): tensions into `tension[..n]`, the tip's acceleration into `a.ax[n−1]`…
#[inline(always)]
pub fn three_pass_arrays(
    a: &mut LinkArrays,
    n: usize,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    tension: &mut [f64],
) -> Result<Solved, Singular> {
    let u_at = |a: &LinkArrays, k: usize| Vec3::new(a.ux[k], a.uy[k], a.uz[k]);
    let f_at = |a: &LinkArrays, k: usize| Vec3::new(a.fx[k], a.fy[k], a.fz[k]);
    let u0 = u_at(a, 0);
    let kt = n - 1;
    let (ut, ft) = (u_at(a, kt), f_at(a, kt));
    // the link below the tip (its own values when the tip is link 0; then unused)
    let kb = n.saturating_sub(2);
    let (ub, fb) = (u_at(a, kb), f_at(a, kb));
    // T_0 and the known part of link 0's rod equation; τ is T_0 or L̈ (Eq. 36 / Eq. 52)
    let (p0, q0, rod0_q) = match base {
        Base::TensionUnknown => (0.0, 1.0, 0.0),
        Base::Growing { tension } => (tension, 0.0, 1.0),
    };
    let (p, q) = (&mut a.p[..n], &mut a.q[..n]);
    p[0] = p0;
    q[0] = q0;
    if n > 1 {
        // link 0: T_1 from T_0 and a^Ĉ (the only step that sees the base acceleration)
        let ik = 1.0 / a.kappa[0];
        let s0 = base_accel.dot(&u0);
        let m0 = a.mass[0];
        let uu0 = a.uu[0];
        p[1] = (p0 * uu0 - a.fu[0] + m0 * (s0 + a.rod[0])) * ik;
        q[1] = (q0 * uu0 + m0 * rod0_q) * ik;
        // the coefficients of the three-term recurrence, packed
        let m1 = n - 1;
        let (kappa, fu, fun) = (&a.kappa[..m1], &a.fu[..m1], &a.fun[..m1]);
        let (mass, inv_m, rod, uu) = (&a.mass[..m1], &a.inv_m[..m1], &a.rod[..m1], &a.uu[..m1]);
        let (alpha, beta, gamma) = (&mut a.alpha[..m1], &mut a.beta[..m1], &mut a.gamma[..m1]);
        for j in 1..m1 {
            let ik = 1.0 / kappa[j];
            let r = mass[j] * inv_m[j - 1];
            alpha[j] = ((1.0 + r) * uu[j]) * ik;
            beta[j] = -(r * kappa[j - 1]) * ik;
            gamma[j] = (r * fun[j - 1] - fu[j] + mass[j] * rod[j]) * ik;
        }
        // the loop-carried chain: value and sensitivity, independent of each other
        let (mut pa, mut pb) = (p[0], p[1]);
        let (mut qa, mut qb) = (q[0], q[1]);
        for j in 1..m1 {
            let pn = alpha[j] * pb + (beta[j] * pa + gamma[j]);
            let qn = alpha[j] * qb + beta[j] * qa;
            p[j + 1] = pn;
            q[j + 1] = qn;
            (pa, pb, qa, qb) = (pb, pn, qb, qn);
        }
    }
    // the tip (Eqs. 19–30): its tension and a_{N2−1}, both affine in τ
    let (a_prev_p, a_prev_q) = if n == 1 {
        (base_accel, Vec3::zeros())
    } else {
        let im = a.inv_m[kb];
        (
            (ut * p[kt] - ub * p[kb] + fb) * im,
            (ut * q[kt] - ub * q[kb]) * im,
        )
    };
    let rod_tip_q = if n == 1 { rod0_q } else { 0.0 };
    let open = choose_residual(tip, &ut);
    let mt = a.mass[kt];
    let (acc_p, force_p, d_p) = tip_step(ut, mt, ft, tip, open, p[kt], a_prev_p, a.rod[kt]);
    let (acc_q, force_q, d_q) = tip_step(
        ut,
        mt,
        Vec3::zeros(),
        &homogeneous(tip),
        open,
        q[kt],
        a_prev_q,
        rod_tip_q,
    );
    if d_q == 0.0 {
        return Err(Singular::ThreePassSlope);
    }
    let tau = -d_p / d_q;
    if !tau.is_finite() {
        return Err(Singular::ThreePassNonFinite);
    }
    // the third pass: T = p + τ q
    let t = &mut tension[..n];
    for k in 0..n {
        t[k] = p[k] + tau * q[k];
    }
    let before = max_abs(p).max(tau.abs() * max_abs(q));
    let after = max_abs(t);
    let residual = if before == 0.0 {
        0.0
    } else if after == 0.0 {
        1.0
    } else {
        (n as f64 * f64::EPSILON * before / after).min(1.0)
    };
    let tip_accel = acc_p + acc_q * tau;
    (a.ax[kt], a.ay[kt], a.az[kt]) = (tip_accel.x, tip_accel.y, tip_accel.z);
    Ok(Solved {
        tip_accel,
        // a free tip has no constraint force: 0, not the rounding of m a − g
        tip_force: if matches!(tip, Tip::Free) {
            Vec3::zeros()
        } else {
            force_p + force_q * tau
        },
        lddot: match base {
            Base::TensionUnknown => 0.0,
            Base::Growing { .. } => tau,
        },
        residual,
    })
}
