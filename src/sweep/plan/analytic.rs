//! The analytic base (`[base] kind = "analytic"`): a closed-form function of the sampled
//! parameters stands in for the engine, so every sweep method (designs, Sobol indices,
//! convergence, subset simulation) can be checked against a known truth through the same
//! machinery (sampling, results, resume, shards). Each row's value is its `y` column
//! (`run::rows::evaluate_row`; `backend::analytic` names the backend in the manifest).
//!
//! - `function = "ishigami"`: y = sin x1 + a sin² x2 + b x3⁴ sin x1 (Ishigami & Homma 1990;
//!   a = 7, b = 0.1 by default), the usual Sobol-index benchmark on x_i ~ U(−π, π).
//! - `function = "linear"`: y = β − Σ aᵢ uᵢ / ‖a‖, a linear limit state with named
//!   coefficients (`coefficients = { u1 = 1.0, u2 = 2.0 }`, `beta = 3.0`); with independent
//!   standard-normal uᵢ, P(y < 0) = Φ(−β).

use super::file::{tagged, AnalyticFile};
use crate::sweep::error::SweepError;

/// The results column that holds the function's value.
pub const VALUE_COLUMN: &str = "y";

/// A closed-form function of named variables.
#[derive(Debug, Clone, PartialEq)]
pub enum AnalyticFn {
    /// sin x1 + a sin² x2 + b x3⁴ sin x1.
    Ishigami { a: f64, b: f64 },
    /// β − Σ aᵢ uᵢ / ‖a‖ over the named coefficients (in name order).
    Linear {
        beta: f64,
        coefficients: Vec<(String, f64)>,
    },
}

/// The analytic base of a sweep: the function and, per variable, the index of the sweep
/// parameter that gives it.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalyticBase {
    pub function: AnalyticFn,
    pub variable_params: Vec<usize>,
}

impl AnalyticFn {
    pub fn name(&self) -> &'static str {
        match self {
            AnalyticFn::Ishigami { .. } => "ishigami",
            AnalyticFn::Linear { .. } => "linear",
        }
    }

    /// The variable names, in the order `eval` takes them.
    pub fn variables(&self) -> Vec<String> {
        match self {
            AnalyticFn::Ishigami { .. } => ["x1", "x2", "x3"].map(String::from).to_vec(),
            AnalyticFn::Linear { coefficients, .. } => {
                coefficients.iter().map(|(n, _)| n.clone()).collect()
            }
        }
    }

    /// The value at `x` (in `variables()` order).
    pub fn eval(&self, x: &[f64]) -> f64 {
        match self {
            AnalyticFn::Ishigami { a, b } => {
                let s1 = x[0].sin();
                s1 + a * x[1].sin().powi(2) + b * x[2].powi(4) * s1
            }
            AnalyticFn::Linear { beta, coefficients } => {
                let norm = coefficients.iter().map(|c| c.1 * c.1).sum::<f64>().sqrt();
                beta - coefficients
                    .iter()
                    .zip(x)
                    .map(|(c, u)| c.1 * u)
                    .sum::<f64>()
                    / norm
            }
        }
    }

    /// Reads the `[base]` table of an analytic base (`kind` already taken out), by its
    /// `function` ([`AnalyticFile`]).
    pub fn read(mut t: toml::Table) -> Result<AnalyticFn, SweepError> {
        let function = match t.remove("function") {
            Some(toml::Value::String(s)) => s,
            _ => {
                return Err(SweepError::spec(
                    "base.function",
                    "is required for kind = \"analytic\" (ishigami or linear), as a string",
                ))
            }
        };
        let shared = ["kind", "function"];
        match tagged(
            &function,
            t,
            "base",
            "function",
            "analytic function",
            &shared,
        )? {
            AnalyticFile::Ishigami { a, b } => Ok(AnalyticFn::Ishigami {
                a: a.map_or(7.0, |a| a.0),
                b: b.map_or(0.1, |b| b.0),
            }),
            AnalyticFile::Linear { beta, coefficients } => {
                if coefficients.is_empty() {
                    return Err(SweepError::spec(
                        "base.coefficients",
                        "must be a non-empty table of NAME = number",
                    ));
                }
                if coefficients.values().all(|c| c.0 == 0.0) {
                    return Err(SweepError::spec(
                        "base.coefficients",
                        "must not all be 0 (‖a‖ = 0)",
                    ));
                }
                Ok(AnalyticFn::Linear {
                    beta: beta.0,
                    coefficients: coefficients.into_iter().map(|(n, c)| (n, c.0)).collect(),
                })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ishigami_at_known_points() {
        let f = AnalyticFn::Ishigami { a: 7.0, b: 0.1 };
        // sin(π/2) + 7 sin²(π/2) + 0.1·1⁴·sin(π/2) = 1 + 7 + 0.1, to rounding.
        let y = f.eval(&[
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::FRAC_PI_2,
            1.0,
        ]);
        assert!((y - 8.1).abs() < 1e-12, "{y}");
        assert_eq!(f.eval(&[0.0, 0.0, 3.0]), 0.0);
    }

    #[test]
    fn linear_is_beta_minus_the_normalised_sum() {
        let f = AnalyticFn::Linear {
            beta: 3.0,
            coefficients: vec![("u1".into(), 3.0), ("u2".into(), 4.0)],
        };
        // ‖a‖ = 5: 3 − (3·1 + 4·2)/5 = 0.8, to rounding.
        assert!((f.eval(&[1.0, 2.0]) - 0.8).abs() < 1e-12);
    }
}
