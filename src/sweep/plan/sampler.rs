//! Sample placement. Every sample's values are a function of (sweep seed, sample index) only:
//! its random stream is a ChaCha20 generator seeded from the pair, Latin-hypercube strata
//! come from permutations seeded by the sweep seed, and Sobol points are computed directly
//! from the index. So results do not depend on threads, batching, backend order or shards.

use super::types::{apply_value, Design, Distribution, ParamKind, SweepSpec};
use crate::scenario::{Scenario, ValidScenario};
use crate::sweep::estimate::uq_math::{open_unit, phi};
use crate::sweep::random::sequence::{
    sample_rng, sample_seed, sobol_bits, sobol_directions, splitmix64,
};
use crate::wind::sweep::{draw_turbulence_seed, TURBULENCE_SEED_PATH};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// One sample: its index, seed and the drawn value of every parameter (before `mode`).
#[derive(Debug, Clone, PartialEq)]
pub struct Sample {
    pub index: u64,
    pub seed: u64,
    pub values: Vec<toml::Value>,
}

/// Places the samples of a sweep.
pub struct Sampler {
    design: Design,
    n: u64,
    seed: u64,
    replicates: u64,
    /// Per parameter: Some(dimension) for random distributions (LHS / Sobol dimensions).
    dims: Vec<Option<usize>>,
    /// Latin hypercube: per dimension, a permutation of 0..n.
    lhs: Vec<Vec<u32>>,
    sobol: Vec<([u32; 32], u32)>,
    /// Saltelli: (rows per base sample, D, second order); `sobol` then has 2D dimensions
    /// (A's then B's).
    saltelli: Option<(u64, usize, bool)>,
}

impl Sampler {
    pub fn new(spec: &SweepSpec) -> Sampler {
        let mut next = 0;
        let dims: Vec<Option<usize>> = spec
            .parameters
            .iter()
            .map(|p| match &p.kind {
                ParamKind::Dist(d) if d.is_random() => {
                    next += 1;
                    Some(next - 1)
                }
                _ => None,
            })
            .collect();
        let n_dims = next;
        let design_rng = |d: usize| {
            let mut r = ChaCha20Rng::seed_from_u64(splitmix64(spec.seed ^ 0x5eed_5eed_5eed_5eed));
            r.set_stream(d as u64 + 1);
            r
        };
        let lhs = if spec.design == Design::LatinHypercube {
            assert!(
                spec.samples <= u32::MAX as u64,
                "latin hypercube: at most 2³² samples"
            );
            (0..n_dims)
                .map(|d| {
                    let mut rng = design_rng(d);
                    let mut perm: Vec<u32> = (0..spec.samples as u32).collect();
                    for i in (1..perm.len()).rev() {
                        let j = rng.gen_range(0..=i);
                        perm.swap(i, j);
                    }
                    perm
                })
                .collect()
        } else {
            Vec::new()
        };
        let saltelli = spec.saltelli.map(|d| (d.block(), d.dims, d.second_order));
        let sobol_dims = match saltelli {
            Some((_, d, _)) => 2 * d,
            None => n_dims,
        };
        let sobol = if matches!(spec.design, Design::Sobol | Design::Saltelli) {
            (0..sobol_dims)
                .map(|d| (sobol_directions(d), design_rng(d).next_u32()))
                .collect()
        } else {
            Vec::new()
        };
        Sampler {
            design: spec.design,
            n: spec.samples,
            seed: spec.seed,
            replicates: spec.replicates,
            dims,
            lhs,
            sobol,
            saltelli,
        }
    }

    /// The Sobol coordinate `dim` of point `index` in (0, 1), digitally shifted.
    fn sobol_u(&self, index: u64, dim: usize) -> f64 {
        let (v, shift) = &self.sobol[dim];
        ((sobol_bits(index, v) ^ shift) as f64 + 0.5) / 4_294_967_296.0
    }

    /// Saltelli row `index`: base sample j = index / block and matrix k = index % block, in
    /// SALib's order A, AB_1..AB_D, [BA_1..BA_D,] B; AB_i is A with column i from B, BA_i is
    /// B with column i from A. A is Sobol dimensions 0..D of point j, B dimensions D..2D.
    fn saltelli_u(&self, index: u64, dim: usize) -> f64 {
        let (block, d, second) = self.saltelli.expect("a saltelli design");
        let (j, k) = (index / block, (index % block) as usize);
        let from_b = if k == 0 {
            false
        } else if k <= d {
            dim == k - 1
        } else if second && k <= 2 * d {
            dim != k - 1 - d
        } else {
            true
        };
        self.sobol_u(j, if from_b { d + dim } else { dim })
    }

    /// The values of sample `index` (< samples).
    pub fn sample(&self, spec: &SweepSpec, index: u64) -> Sample {
        debug_assert!(index < self.n);
        let seed = sample_seed(self.seed, index);
        let mut rng = sample_rng(seed);
        // Grid coordinates: the first axis varies slowest.
        let mut point = index / self.replicates.max(1);
        let axes: Vec<usize> = spec
            .parameters
            .iter()
            .map(|p| match &p.kind {
                ParamKind::Grid(v) => v.len(),
                _ => 1,
            })
            .collect();
        let mut coords = vec![0usize; axes.len()];
        for (i, len) in axes.iter().enumerate().rev() {
            coords[i] = (point % *len as u64) as usize;
            point /= *len as u64;
        }
        let values = spec
            .parameters
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let jitter = open_unit(&mut rng);
                match &p.kind {
                    ParamKind::Grid(v) => v[coords[i]].clone(),
                    ParamKind::Dist(d) => {
                        let u = match (self.design, self.dims[i]) {
                            (Design::LatinHypercube, Some(dim)) => {
                                (self.lhs[dim][index as usize] as f64 + jitter) / self.n as f64
                            }
                            (Design::Sobol, Some(dim)) => self.sobol_u(index, dim),
                            (Design::Saltelli, Some(dim)) => self.saltelli_u(index, dim),
                            _ => jitter,
                        };
                        d.quantile(u)
                    }
                }
            })
            .collect::<Vec<_>>();
        let mut values = values;
        correlate(spec, &mut values);
        Sample {
            index,
            seed,
            values,
        }
    }
}

/// F(x) of a continuous distribution (None for fixed and choice: no continuous score).
pub fn cdf(d: &Distribution, x: f64) -> Option<f64> {
    use Distribution::*;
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
pub fn correlate(spec: &SweepSpec, values: &mut [toml::Value]) {
    let Some((copula, params)) = &spec.copula else {
        return;
    };
    let mut u: Vec<f64> = params
        .iter()
        .map(|&i| {
            let x = values[i].as_float().unwrap_or(f64::NAN);
            match &spec.parameters[i].kind {
                ParamKind::Dist(d) => cdf(d, x).unwrap_or(0.5),
                ParamKind::Grid(_) => 0.5,
            }
            .clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0)
        })
        .collect();
    copula.apply(&mut u);
    for (&i, &ui) in params.iter().zip(&u) {
        if let ParamKind::Dist(d) = &spec.parameters[i].kind {
            values[i] = d.quantile(ui);
        }
    }
}

/// The scenario of one sample and the applied parameter values (after `mode`), or why it is
/// not a valid scenario (a row with status `invalid`; the values are still reported).
pub fn build_scenario(
    spec: &SweepSpec,
    sample: &Sample,
) -> (Vec<toml::Value>, Result<ValidScenario, String>) {
    build_scenario_with(spec, sample, true)
}

/// [`build_scenario`], the turbulence seed drawn from the sample seed only with
/// `draw_turbulence` (else the scenario's own is kept: `run::rows::TurbulenceSeeds`).
pub fn build_scenario_with(
    spec: &SweepSpec,
    sample: &Sample,
    draw_turbulence: bool,
) -> (Vec<toml::Value>, Result<ValidScenario, String>) {
    let mut tree = spec.base_tree.clone();
    let mut applied = Vec::with_capacity(sample.values.len());
    let mut failure = None;
    for (p, v) in spec.parameters.iter().zip(&sample.values) {
        match apply_value(&mut tree, p, v) {
            Ok(a) => applied.push(a),
            Err(e) => {
                applied.push(v.clone());
                failure.get_or_insert(format!("{}: {e}", p.path));
            }
        }
    }
    if let Some(f) = failure {
        return (applied, Err(f));
    }
    // each sample its own turbulence, unless a parameter sets the seed (src/wind/sweep.rs)
    let seed_fixed = spec
        .parameters
        .iter()
        .any(|p| p.path == TURBULENCE_SEED_PATH);
    if draw_turbulence && !seed_fixed {
        draw_turbulence_seed(&mut tree, sample.seed);
    }
    let scenario = Scenario::from_toml_value(tree).map_err(|e| e.to_string());
    (applied, scenario)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_right() {
        let w = Distribution::Weibull {
            scale: 2.0,
            shape: 3.0,
            location: 0.0,
        };
        let x = w.quantile(0.4).as_float().unwrap();
        assert!(((1.0 - (-(x / 2.0f64).powi(3)).exp()) - 0.4).abs() < 1e-12);
        let c = Distribution::Choice {
            values: vec![1.into(), 2.into()],
            cum_weights: vec![1.0, 4.0],
        };
        assert_eq!(c.quantile(0.2), toml::Value::Integer(1));
        assert_eq!(c.quantile(0.3), toml::Value::Integer(2));
        let ln = Distribution::LogNormal {
            mu: 1.0,
            sigma: 0.5,
        };
        assert!((ln.quantile(0.5).as_float().unwrap() - 1f64.exp()).abs() < 1e-12);
    }
}
