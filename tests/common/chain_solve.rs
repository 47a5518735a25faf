//! The engine's chain solvers on an array-of-structs problem ([`ChainProblem`]): what the
//! oracle comparisons and the benches call. Test fixtures, not the engine's (its `evaluate`
//! fills the per-link arrays itself): they load the problem into the arrays and call the
//! engine's solvers (`rhs::solve_arrays`, `three_pass::three_pass_arrays`). Each binary that
//! includes it uses a part.
#![allow(dead_code)]

use cablesweep::dynamics::chain::{ChainProblem, ChainSolution, Singular, SolverUsed};
use cablesweep::dynamics::rhs::solve_arrays;
use cablesweep::dynamics::soa::LinkArrays;
use cablesweep::dynamics::stable::Tridiagonal;
use cablesweep::dynamics::three_pass::{three_pass_arrays, Solved};
use cablesweep::scenario::SolverChoice;
use cablesweep::trajectory::Vec3;

/// `solve_arrays` for an AoS problem (the oracle comparisons of the automatic choice).
pub fn solve(
    p: &ChainProblem,
    choice: SolverChoice,
    theta_max: f64,
    tri: &mut Tridiagonal,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let n = p.len();
    out.resize(n);
    tri.load(p);
    solve_arrays(tri, n, p.base, p.base_accel, &p.tip, choice, theta_max, out)?;
    for k in 0..n {
        out.accel[k] = Vec3::new(tri.ax[k], tri.ay[k], tri.az[k]);
    }
    Ok(())
}

/// Solves `p` by the three-pass. `out.residual` is the conditioning estimate of
/// `three_pass_arrays`; `out.turning` is Θ.
pub fn solve_three_pass(p: &ChainProblem, out: &mut ChainSolution) -> Result<(), Singular> {
    solve_three_pass_with(p, &mut LinkArrays::default(), out)
}

/// `solve_three_pass` with reusable arrays.
pub fn solve_three_pass_with(
    p: &ChainProblem,
    a: &mut LinkArrays,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let n = p.len();
    out.resize(n);
    a.load(p);
    let shape = a.prepare(n);
    out.turning = shape.turning;
    if shape.right_angle {
        return Err(Singular::RightAngleKink);
    }
    let s = three_pass_arrays(a, n, p.base, p.base_accel, &p.tip, &mut out.tension)?;
    a.newton(n, &out.tension);
    write_solution(a, n, &s, out);
    Ok(())
}

/// The accelerations from the arrays into `out` (AoS), with the three-pass's scalars.
fn write_solution(a: &LinkArrays, n: usize, s: &Solved, out: &mut ChainSolution) {
    for k in 0..n {
        out.accel[k] = Vec3::new(a.ax[k], a.ay[k], a.az[k]);
    }
    out.tip_force = s.tip_force;
    out.lddot = s.lddot;
    out.residual = s.residual;
    out.solver = Some(SolverUsed::ThreePass);
}
