//! The stable O(n) path for the same equations: the rod equations written as a tridiagonal
//! system in the tensions (the tip's constraint force eliminated into the last row, L̈ bordered
//! into the first), solved by the Thomas algorithm. The matrix is a weighted graph Laplacian
//! (diagonally dominant), so elimination without pivoting is stable whatever the turning Θ —
//! unlike the three-pass, which is forward shooting along the same rows.

use super::chain::{turning_angle, Base, ChainProblem, ChainSolution, Singular, SolverUsed};
use crate::trajectory::Vec3;

/// Reusable storage for the tridiagonal rows.
#[derive(Debug, Default, Clone)]
pub struct Tridiagonal {
    sub: Vec<f64>,
    diag: Vec<f64>,
    sup: Vec<f64>,
    rhs: Vec<f64>,
}

pub fn solve_stable(
    p: &ChainProblem,
    tri: &mut Tridiagonal,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let n = p.len();
    out.resize(n);
    tri.sub.resize(n, 0.0);
    tri.diag.resize(n, 0.0);
    tri.sup.resize(n, 0.0);
    tri.rhs.resize(n, 0.0);
    // Row k: (a_k − a_{k−1})·u_k = rod_k, with a_k from Newton (tip: free part only).
    for k in 0..n {
        let (u, m, f) = (p.u[k], p.mass[k], p.force[k]);
        let (mut sub, mut diag, mut sup) = (0.0, 0.0, 0.0);
        let mut rhs = p.rod[k];
        if k + 1 < n {
            // a_k·u_k = (−T_k + T_{k+1} u_{k+1}·u_k + f_k·u_k)/m_k
            diag -= 1.0 / m;
            sup = p.u[k + 1].dot(&u) / m;
            rhs -= f.dot(&u) / m;
        } else {
            // tip: a·u = (−T uᵀPu + (Pf)·u)/m + b·u
            let (upu, pfu, bu) = p.tip.free_projection(&u, &f);
            diag -= upu / m;
            rhs -= pfu / m + bu;
        }
        if k > 0 {
            // a_{k−1}·u_k = (−T_{k−1} u_{k−1}·u_k + T_k + f_{k−1}·u_k)/m_{k−1}
            let mp = p.mass[k - 1];
            sub = p.u[k - 1].dot(&u) / mp;
            diag -= 1.0 / mp;
            rhs += p.force[k - 1].dot(&u) / mp;
        } else {
            rhs += p.base_accel.dot(&u);
        }
        tri.sub[k] = sub;
        tri.diag[k] = diag;
        tri.sup[k] = sup;
        tri.rhs[k] = rhs;
    }
    // Growing first link: T_0 is known, L̈ (coefficient −1 in row 0 only) is the unknown x_0.
    if let Base::Growing { tension } = p.base {
        tri.rhs[0] -= tri.diag[0] * tension;
        tri.diag[0] = -1.0;
        if n > 1 {
            tri.rhs[1] -= tri.sub[1] * tension;
            tri.sub[1] = 0.0;
        }
    }
    // Thomas: forward elimination, back substitution (x overwrites rhs).
    for k in 1..n {
        let piv = tri.diag[k - 1];
        if piv == 0.0 {
            return Err(Singular(
                "zero pivot in the stable solve (constraints redundant)",
            ));
        }
        let w = tri.sub[k] / piv;
        tri.diag[k] -= w * tri.sup[k - 1];
        tri.rhs[k] -= w * tri.rhs[k - 1];
    }
    if tri.diag[n - 1] == 0.0 {
        return Err(Singular(
            "zero pivot in the stable solve (constraints redundant)",
        ));
    }
    tri.rhs[n - 1] /= tri.diag[n - 1];
    for k in (0..n - 1).rev() {
        tri.rhs[k] = (tri.rhs[k] - tri.sup[k] * tri.rhs[k + 1]) / tri.diag[k];
    }
    for k in 0..n {
        out.tension[k] = tri.rhs[k];
    }
    out.lddot = 0.0;
    if let Base::Growing { tension } = p.base {
        out.lddot = tri.rhs[0];
        out.tension[0] = tension;
    }
    accelerations_from_tensions(p, out);
    out.turning = turning_angle(p.u);
    out.residual = 0.0;
    out.solver = Some(SolverUsed::Stable);
    Ok(())
}

/// Newton for every point once the tensions are known; the tip through its end condition.
pub fn accelerations_from_tensions(p: &ChainProblem, out: &mut ChainSolution) {
    let n = p.len();
    for k in 0..n {
        let pull = if k + 1 < n {
            p.u[k + 1] * out.tension[k + 1]
        } else {
            Vec3::zeros()
        };
        let g = pull - p.u[k] * out.tension[k] + p.force[k];
        if k + 1 < n {
            out.accel[k] = g / p.mass[k];
        } else {
            let (a, force) = p.tip.resolve(g, p.mass[k]);
            out.accel[k] = a;
            out.tip_force = force;
        }
    }
}
