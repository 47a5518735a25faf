//! The stable O(n) path for the same equations: the rod equations written as a tridiagonal
//! system in the tensions (the tip's constraint force eliminated into the last row, L̈ bordered
//! into the first), solved by the Thomas algorithm. The matrix is a weighted graph Laplacian
//! (diagonally dominant), so elimination without pivoting is stable whatever the turning Θ —
//! unlike the three-pass, which is forward shooting along the same rows.

use super::chain::{Base, ChainProblem, ChainSolution, Singular, SolverUsed, Tip};
use super::soa::LinkArrays;
use crate::trajectory::Vec3;

/// The stable path's reusable storage is the per-link arrays (the rows live there).
pub type Tridiagonal = LinkArrays;

/// Solves the problem held in `a` (after `a.prepare(n)`): tensions into `tension[..n]`, the
/// accelerations into `a.ax`…; returns (tip force, L̈).
#[inline(always)]
pub fn stable_arrays(
    a: &mut LinkArrays,
    n: usize,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    tension: &mut [f64],
) -> Result<(Vec3, f64), Singular> {
    // Row k: (a_k − a_{k−1})·u_k = rod_k with a_k from Newton (the tip: its free part only):
    //   a_k·u_k = (−T_k|u_k|² + κ_k T_{k+1} + f_k·u_k)/m_k,
    //   a_{k−1}·u_k = (−κ_{k−1} T_{k−1} + T_k|u_k|² + f_{k−1}·u_k)/m_{k−1}
    // (|u_k|² kept: the state drifts off |u| = 1 between projections).
    let m1 = n - 1;
    {
        let (inv_m, kappa, fu, fun, rod, uu) = (
            &a.inv_m[..n],
            &a.kappa[..n],
            &a.fu[..n],
            &a.fun[..n],
            &a.rod[..n],
            &a.uu[..n],
        );
        let (sub, diag, sup, rhs) = (
            &mut a.sub[..n],
            &mut a.diag[..n],
            &mut a.sup[..n],
            &mut a.rhs[..n],
        );
        for k in 1..m1 {
            sub[k] = kappa[k - 1] * inv_m[k - 1];
            diag[k] = -(uu[k] * inv_m[k]) - uu[k] * inv_m[k - 1];
            sup[k] = kappa[k] * inv_m[k];
            rhs[k] = rod[k] - fu[k] * inv_m[k] + fun[k - 1] * inv_m[k - 1];
        }
        // the tip row: a·u = (−T uᵀPu + (Pf)·u)/m + b·u
        let ut = Vec3::new(a.ux[m1], a.uy[m1], a.uz[m1]);
        let ft = Vec3::new(a.fx[m1], a.fy[m1], a.fz[m1]);
        let (upu, pfu, bu) = tip.free_projection(&ut, &ft);
        diag[m1] = -upu * inv_m[m1];
        rhs[m1] = rod[m1] - (pfu * inv_m[m1] + bu);
        sup[m1] = 0.0;
        if n > 1 {
            sub[m1] = kappa[m1 - 1] * inv_m[m1 - 1];
            diag[m1] -= uu[m1] * inv_m[m1 - 1];
            rhs[m1] += fun[m1 - 1] * inv_m[m1 - 1];
            // row 0 (not the tip): its start is Ĉ
            diag[0] = -(uu[0] * inv_m[0]);
            sup[0] = kappa[0] * inv_m[0];
            rhs[0] = rod[0] - fu[0] * inv_m[0];
        }
        sub[0] = 0.0;
        rhs[0] += base_accel.dot(&ut_at(&a.ux, &a.uy, &a.uz, 0));
    }
    // Growing first link: T_0 is known, L̈ (coefficient −1 in row 0 only) is the unknown x_0.
    if let Base::Growing { tension } = base {
        a.rhs[0] -= a.diag[0] * tension;
        a.diag[0] = -1.0;
        if n > 1 {
            a.rhs[1] -= a.sub[1] * tension;
            a.sub[1] = 0.0;
        }
    }
    // Thomas with inverse pivots, so the back substitution multiplies (x overwrites rhs).
    let (sub, diag, sup, rhs, inv_piv) = (
        &a.sub[..n],
        &mut a.diag[..n],
        &a.sup[..n],
        &mut a.rhs[..n],
        &mut a.inv_piv[..n],
    );
    if diag[0] == 0.0 {
        return Err(Singular::ZeroPivot);
    }
    inv_piv[0] = 1.0 / diag[0];
    for k in 1..n {
        let w = sub[k] * inv_piv[k - 1];
        diag[k] -= w * sup[k - 1];
        rhs[k] -= w * rhs[k - 1];
        if diag[k] == 0.0 {
            return Err(Singular::ZeroPivot);
        }
        inv_piv[k] = 1.0 / diag[k];
    }
    rhs[m1] *= inv_piv[m1];
    for k in (0..m1).rev() {
        rhs[k] = (rhs[k] - sup[k] * rhs[k + 1]) * inv_piv[k];
    }
    tension[..n].copy_from_slice(rhs);
    let mut lddot = 0.0;
    if let Base::Growing { tension: t0 } = base {
        lddot = rhs[0];
        tension[0] = t0;
    }
    a.newton(n, tension);
    // the tip through its end condition
    let ut = ut_at(&a.ux, &a.uy, &a.uz, m1);
    let ft = Vec3::new(a.fx[m1], a.fy[m1], a.fz[m1]);
    let g = ft - ut * tension[m1];
    let (acc, force) = tip.resolve(g, a.mass[m1]);
    (a.ax[m1], a.ay[m1], a.az[m1]) = (acc.x, acc.y, acc.z);
    Ok((force, lddot))
}

#[inline(always)]
fn ut_at(ux: &[f64], uy: &[f64], uz: &[f64], k: usize) -> Vec3 {
    Vec3::new(ux[k], uy[k], uz[k])
}

/// Solves `p` on the stable path (tests, benches and the arrest's impulse solve).
pub fn solve_stable(
    p: &ChainProblem,
    tri: &mut Tridiagonal,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let n = p.len();
    out.resize(n);
    tri.load(p);
    let shape = tri.prepare(n);
    let (force, lddot) = stable_arrays(tri, n, p.base, p.base_accel, &p.tip, &mut out.tension)?;
    for k in 0..n {
        out.accel[k] = Vec3::new(tri.ax[k], tri.ay[k], tri.az[k]);
    }
    out.tip_force = force;
    out.lddot = lddot;
    out.turning = shape.turning;
    out.residual = 0.0;
    out.solver = Some(SolverUsed::Stable);
    Ok(())
}
