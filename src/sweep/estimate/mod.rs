//! The estimators of a sweep and their statistics, on plain numbers (no sweep file, no
//! directory): binomial and quantile intervals, Sobol indices, subset simulation, importance
//! sampling at the FORM design point, the Weibull risk of rupture, and the stopping rule's
//! running estimate.

pub mod convergence;
pub mod importance;
pub mod reliability;
pub mod sensitivity;
pub mod stats;
pub mod subset;
pub mod uq_math;
