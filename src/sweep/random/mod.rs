//! The random numbers samples are made of: each sample's seed and stream, Sobol points, and
//! the Gaussian copula that correlates inputs.

pub mod copula;
pub mod sequence;
