//! Correlated inputs: a Gaussian copula over the random parameters. `[[correlation]] a = PATH,
//! b = PATH, rho = ρ` sets the correlation of the two parameters' normal scores; the sampler
//! maps each sample's uniforms u to z = Φ⁻¹(u), correlates them by z' = L z (L the Cholesky
//! factor of the correlation matrix R = L Lᵀ) and hands Φ(z') to each marginal's quantile, so
//! every parameter keeps its distribution while their ranks are correlated (Spearman's
//! ρ_S = (6/π) asin(ρ/2) for the normal scores).

use super::uq_math::{phi, phi_inv};
use super::SweepError;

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

/// F(x) of a continuous distribution (None for fixed and choice: no continuous score).
pub fn cdf(d: &super::spec::Distribution, x: f64) -> Option<f64> {
    use super::spec::Distribution::*;
    Some(match d {
        Uniform { min, max } => (x - min) / (max - min),
        Normal { mean, std } => phi((x - mean) / std),
        LogNormal { mu, sigma } => phi((x.ln() - mu) / sigma),
        Weibull {
            scale,
            shape,
            location,
        } => -(-((x - location) / scale).max(0.0).powf(*shape)).exp_m1(),
        Fixed(_) | Choice { .. } => return None,
    })
}

/// The correlated values of one sample: each correlated parameter's drawn value is taken
/// back to its uniform score u = F(x), the scores correlated by the copula, and mapped
/// through the quantile again. (The independent draw already honours the design: Monte
/// Carlo, Latin-hypercube strata or Sobol points of the scores before correlation.)
pub fn correlate(spec: &super::spec::SweepSpec, values: &mut [toml::Value]) {
    let Some((copula, params)) = &spec.copula else {
        return;
    };
    let mut u: Vec<f64> = params
        .iter()
        .map(|&i| {
            let x = values[i].as_float().unwrap_or(f64::NAN);
            match &spec.parameters[i].kind {
                super::spec::ParamKind::Dist(d) => cdf(d, x).unwrap_or(0.5),
                super::spec::ParamKind::Grid(_) => 0.5,
            }
            .clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)
        })
        .collect();
    copula.apply(&mut u);
    for (&i, &ui) in params.iter().zip(&u) {
        if let super::spec::ParamKind::Dist(d) = &spec.parameters[i].kind {
            values[i] = d.quantile(ui);
        }
    }
}

/// Parses `[[correlation]]` against the parameters: (copula, the correlated parameters'
/// indices), None without correlations. Both paths must be continuous random parameters of a
/// monte-carlo, latin-hypercube or sobol sweep; |rho| < 1; a pair at most once.
pub fn parse(
    root: &toml::Table,
    design: super::spec::Design,
    parameters: &[super::spec::Parameter],
) -> Result<Option<(Copula, Vec<usize>)>, SweepError> {
    use super::spec::{Design, Distribution, ParamKind};
    let raw = match root.get("correlation") {
        None => return Ok(None),
        Some(toml::Value::Array(a)) => a,
        Some(_) => {
            return Err(SweepError::spec(
                "correlation",
                "must be an array of tables ([[correlation]])",
            ))
        }
    };
    if !matches!(
        design,
        Design::MonteCarlo | Design::LatinHypercube | Design::Sobol
    ) {
        return Err(SweepError::spec(
            "correlation",
            format!(
                "correlated inputs need design = monte-carlo, latin-hypercube or sobol (this sweep is {})",
                design.name()
            ),
        ));
    }
    let mut used: Vec<usize> = Vec::new();
    let mut pairs: Vec<(usize, usize, f64, usize)> = Vec::new();
    for (k, v) in raw.iter().enumerate() {
        let pre = format!("correlation.{k}");
        let t = v
            .as_table()
            .ok_or_else(|| SweepError::spec(&pre, "must be a table"))?;
        for key in t.keys() {
            if !["a", "b", "rho"].contains(&key.as_str()) {
                return Err(SweepError::spec(
                    format!("{pre}.{key}"),
                    "unknown key (expected one of: a, b, rho)",
                ));
            }
        }
        let mut idx = [0usize; 2];
        for (j, key) in ["a", "b"].iter().enumerate() {
            let field = format!("{pre}.{key}");
            let path = t
                .get(*key)
                .and_then(|v| v.as_str())
                .ok_or_else(|| SweepError::spec(&field, "is required (a parameter path)"))?;
            let i = parameters
                .iter()
                .position(|p| p.path == path)
                .ok_or_else(|| {
                    SweepError::spec(&field, format!("`{path}` is not a parameter of this sweep"))
                })?;
            match &parameters[i].kind {
                ParamKind::Dist(Distribution::Fixed(_)) | ParamKind::Grid(_) => {
                    return Err(SweepError::spec(
                        &field,
                        format!("`{path}` is not random: only random parameters correlate"),
                    ))
                }
                ParamKind::Dist(Distribution::Choice { .. }) => {
                    return Err(SweepError::spec(
                        &field,
                        format!("`{path}` is a choice: the copula needs continuous distributions"),
                    ))
                }
                _ => {}
            }
            idx[j] = i;
        }
        if idx[0] == idx[1] {
            return Err(SweepError::spec(
                format!("{pre}.b"),
                "is the same parameter as a",
            ));
        }
        let rho_field = format!("{pre}.rho");
        let rho = match t.get("rho") {
            Some(toml::Value::Float(x)) => *x,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(other) => {
                return Err(SweepError::spec(
                    &rho_field,
                    format!("must be a number, got {}", other.type_str()),
                ))
            }
            None => return Err(SweepError::spec(&rho_field, "is required")),
        };
        if rho.is_nan() || rho.abs() >= 1.0 {
            return Err(SweepError::spec(
                &rho_field,
                format!("must be in (−1, 1), got {rho}"),
            ));
        }
        let key = (idx[0].min(idx[1]), idx[0].max(idx[1]));
        if pairs.iter().any(|p| (p.0.min(p.1), p.0.max(p.1)) == key) {
            return Err(SweepError::spec(&pre, "this pair is given twice"));
        }
        for i in idx {
            if !used.contains(&i) {
                used.push(i);
            }
        }
        pairs.push((idx[0], idx[1], rho, k));
    }
    used.sort_unstable();
    let dim = |i: usize| used.iter().position(|&u| u == i).expect("used");
    let by_dim: Vec<Pair> = pairs
        .iter()
        .map(|&(a, b, rho, k)| (dim(a), dim(b), rho, k))
        .collect();
    Ok(Some((Copula::new(used.len(), &by_dim)?, used)))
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
