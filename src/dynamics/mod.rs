//! Dynamics: the constraint-force problem and its two solvers (the paper's three-pass and the
//! stable tridiagonal path), the loads, and the evaluation of the state derivative.

pub mod chain;
pub mod elastic_line;
pub mod evaluation;
pub mod impulse;
pub mod loads;
pub mod pass;
pub mod rhs;
pub mod soa;
pub mod stable;
pub mod three_pass;

pub use chain::{Base, ChainProblem, ChainSolution, Singular, SolverUsed, Tip};
pub use evaluation::{Evaluation, Workspace};
pub use rhs::evaluate;
