//! Correlated inputs: a Gaussian copula over the random parameters. `[[correlation]] a = PATH,
//! b = PATH, rho = ρ` sets the correlation of the two parameters' normal scores; the sampler
//! maps each sample's uniforms u to z = Φ⁻¹(u), correlates them by z' = L z (L the Cholesky
//! factor of the correlation matrix R = L Lᵀ) and hands Φ(z') to each marginal's quantile, so
//! every parameter keeps its distribution while their ranks are correlated (Spearman's
//! ρ_S = (6/π) asin(ρ/2) for the normal scores).

use crate::sweep::error::SweepError;
use crate::sweep::estimate::uq_math::{phi, phi_inv};

/// The lower-triangular Cholesky factor of the correlation matrix of `dims` dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct Copula {
    dims: usize,
    /// Row-major `dims × dims`, zero above the diagonal.
    l: Vec<f64>,
}

/// One `[[correlation]]` entry, by dimension index: (a, b, rho, its table index).
pub type Pair = (usize, usize, f64, usize);

impl Copula {
    /// Builds the copula of `pairs` (unlisted pairs uncorrelated). |rho| ≥ 1 is refused by
    /// the parser; a matrix that is not positive definite is refused here, naming the
    /// `[[correlation]]` entry whose row fails.
    pub fn new(dims: usize, pairs: &[Pair]) -> Result<Copula, SweepError> {
        let mut r = vec![0.0; dims * dims];
        for i in 0..dims {
            r[i * dims + i] = 1.0;
        }
        for &(a, b, rho, _) in pairs {
            r[a * dims + b] = rho;
            r[b * dims + a] = rho;
        }
        let mut l = vec![0.0; dims * dims];
        for i in 0..dims {
            for j in 0..=i {
                let s: f64 = (0..j).map(|k| l[i * dims + k] * l[j * dims + k]).sum();
                if i == j {
                    let d = r[i * dims + i] - s;
                    if d <= 1e-12 {
                        // The last entry touching dimension i closes the failing minor.
                        let at = pairs
                            .iter()
                            .filter(|p| p.0 == i || p.1 == i)
                            .map(|p| p.3)
                            .max()
                            .unwrap_or(0);
                        return Err(SweepError::spec(
                            format!("correlation.{at}.rho"),
                            "the correlation matrix is not positive definite (these correlations cannot hold together)",
                        ));
                    }
                    l[i * dims + i] = d.sqrt();
                } else {
                    l[i * dims + j] = (r[i * dims + j] - s) / l[j * dims + j];
                }
            }
        }
        Ok(Copula { dims, l })
    }

    /// Correlates one sample's uniforms (one per dimension) in place.
    pub fn apply(&self, u: &mut [f64]) {
        debug_assert_eq!(u.len(), self.dims);
        let z: Vec<f64> = u.iter().map(|&x| phi_inv(x)).collect();
        for (i, ui) in u.iter_mut().enumerate() {
            let zi: f64 = (0..=i).map(|k| self.l[i * self.dims + k] * z[k]).sum();
            *ui = phi(zi).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_reproduces_the_matrix_and_refuses_an_impossible_one() {
        let c = Copula::new(3, &[(0, 1, 0.6, 0), (1, 2, -0.3, 1)]).unwrap();
        let l = |i: usize, j: usize| c.l[i * 3 + j];
        let r = |i: usize, j: usize| (0..3).map(|k| l(i, k) * l(j, k)).sum::<f64>();
        assert!((r(0, 1) - 0.6).abs() < 1e-12 && (r(1, 2) + 0.3).abs() < 1e-12);
        assert!(r(0, 2).abs() < 1e-12 && (r(2, 2) - 1.0).abs() < 1e-12);
        // ρ12 = ρ13 = 0.9 force ρ23 ≥ 0.62: −0.9 is impossible.
        let e = Copula::new(3, &[(0, 1, 0.9, 0), (0, 2, 0.9, 1), (1, 2, -0.9, 2)]).unwrap_err();
        assert_eq!(e.field(), Some("correlation.2.rho"));
    }
}
