//! The paper's three-pass procedure (§A, Eqs. 33–36; Eq. 52 for L̈): two passes for guesses
//! τ', τ'', the root of the affine residual D by the secant formula, and a final pass.

use super::chain::{turning_angle, Base, ChainProblem, ChainSolution, Singular, SolverUsed};
use super::pass::{choose_residual, pass};

/// Solves `p` by three passes. `out.residual` is the post-pass |D(τ*)| relative to the guesses'
/// |D|, the cheap conditioning monitor (0 in exact arithmetic).
pub fn solve_three_pass(p: &ChainProblem, out: &mut ChainSolution) -> Result<(), Singular> {
    out.resize(p.len());
    let residual = choose_residual(&p.tip, &p.u[p.len() - 1]);
    // Guesses: 0 and a scale of the unknown (the weight of the cable, or 1 m/s² for L̈).
    let scale = match p.base {
        Base::TensionUnknown => p.mass.iter().sum::<f64>().max(1e-12) * 10.0,
        Base::Growing { .. } => 1.0,
    };
    let (tau1, tau2) = (0.0, scale);
    let d1 = pass(p, residual, tau1, out)?;
    let d2 = pass(p, residual, tau2, out)?;
    if d2 == d1 {
        return Err(Singular(
            "three-pass slope α = 0 (constraint forces indeterminate)",
        ));
    }
    // Eq. 36 / Eq. 52
    let tau = (tau1 * d2 - tau2 * d1) / (d2 - d1);
    let d = pass(p, residual, tau, out)?;
    out.residual = d.abs() / (d1.abs() + d2.abs());
    out.turning = turning_angle(p.u);
    out.solver = Some(SolverUsed::ThreePass);
    if !tau.is_finite() {
        return Err(Singular("three-pass produced a non-finite base force"));
    }
    Ok(())
}
