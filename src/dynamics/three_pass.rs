//! The paper's three-pass procedure (§A, Eqs. 33–36; Eq. 52 for L̈): two passes for guesses
//! τ', τ'' (run side by side in one sweep), the root of the affine residual D by the secant
//! formula, and a final pass.

use super::chain::{Base, ChainProblem, ChainSolution, Singular, SolverUsed};
use super::pass::{choose_residual, pass, pass_pair};

/// Solves `p` by three passes. `out.residual` is the post-pass |D(τ*)| relative to the guesses'
/// |D|, the cheap conditioning monitor (0 in exact arithmetic); `out.turning` is Θ.
pub fn solve_three_pass(p: &ChainProblem, out: &mut ChainSolution) -> Result<(), Singular> {
    out.resize(p.len());
    let residual = choose_residual(&p.tip, &p.u[p.len() - 1]);
    // Guesses: 0 and a physical scale of the answer, so the secant interpolates rather than
    // extrapolating far beyond its interval (which would multiply the rounding of D):
    // T̄ + Σ|f_n|₁ bounds the tension a quasi-static cable can carry; L̈ ~ that over m_0.
    let load: f64 = p
        .force
        .iter()
        .map(|f| f.x.abs() + f.y.abs() + f.z.abs())
        .sum();
    let scale = match p.base {
        Base::TensionUnknown => load.max(1e-12),
        Base::Growing { tension } => ((tension.abs() + load) / p.mass[0]).max(1e-12),
    };
    let guesses = [0.0, scale];
    let ([d1, d2], turning) = pass_pair(p, residual, guesses)?;
    out.turning = turning;
    if d2 == d1 {
        return Err(Singular(
            "three-pass slope α = 0 (constraint forces indeterminate)",
        ));
    }
    // Eq. 36 / Eq. 52
    let tau = (guesses[0] * d2 - guesses[1] * d1) / (d2 - d1);
    if !tau.is_finite() {
        return Err(Singular("three-pass produced a non-finite base force"));
    }
    let d = pass(p, residual, tau, out)?;
    out.residual = d.abs() / (d1.abs() + d2.abs());
    out.solver = Some(SolverUsed::ThreePass);
    Ok(())
}
