//! Sample placement. Every sample's values are a function of (sweep seed, sample index) only:
//! its random stream is a ChaCha20 generator seeded from the pair, Latin-hypercube strata
//! come from permutations seeded by the sweep seed, and Sobol points are computed directly
//! from the index. So results do not depend on threads, batching, backend order or shards.

use super::spec::{apply_value, Design, ParamKind, SweepSpec};
use crate::scenario::{Scenario, ValidScenario};
use crate::wind::sweep::{draw_turbulence_seed, TURBULENCE_SEED_PATH};
use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// Dimensions with built-in Sobol direction numbers (Joe & Kuo, new-joe-kuo-6.21201). Kept
/// rather than `sobol_burley` (Owen-scrambled, 256 dimensions, resolves here): that gives at
/// most 2^16 points per sequence, as f32 (24 bits), too few for sweeps of 10^5–10^6 rows.
pub const SOBOL_MAX_DIMS: usize = 21;

/// (s, a, m_1..m_s) for dimensions 2..=21; dimension 1 is van der Corput.
const JOE_KUO: [(u32, u32, &[u32]); 20] = [
    (1, 0, &[1]),
    (2, 1, &[1, 3]),
    (3, 1, &[1, 3, 1]),
    (3, 2, &[1, 1, 1]),
    (4, 1, &[1, 1, 3, 3]),
    (4, 4, &[1, 3, 5, 13]),
    (5, 2, &[1, 1, 5, 5, 17]),
    (5, 4, &[1, 1, 5, 5, 5]),
    (5, 7, &[1, 1, 7, 11, 19]),
    (5, 11, &[1, 1, 5, 1, 1]),
    (5, 13, &[1, 1, 1, 3, 11]),
    (5, 14, &[1, 3, 5, 5, 31]),
    (6, 1, &[1, 3, 3, 9, 7, 49]),
    (6, 13, &[1, 1, 1, 15, 21, 21]),
    (6, 16, &[1, 3, 1, 13, 27, 49]),
    (6, 19, &[1, 1, 1, 15, 7, 5]),
    (6, 22, &[1, 3, 1, 15, 13, 25]),
    (6, 25, &[1, 1, 5, 5, 19, 61]),
    (7, 1, &[1, 3, 7, 11, 23, 15, 103]),
    (7, 4, &[1, 3, 7, 13, 13, 15, 69]),
];

/// 32-bit direction numbers v_1..v_32 of one Sobol dimension (0-based `dim`).
pub fn sobol_directions(dim: usize) -> [u32; 32] {
    let mut v = [0u32; 32];
    if dim == 0 {
        for (k, vk) in v.iter_mut().enumerate() {
            *vk = 1u32 << (31 - k);
        }
        return v;
    }
    let (s, a, m0) = JOE_KUO[dim - 1];
    let s = s as usize;
    let mut m = vec![0u64; 33];
    for k in 1..=32 {
        m[k] = if k <= s {
            m0[k - 1] as u64
        } else {
            let mut x = m[k - s] ^ (m[k - s] << s);
            for j in 1..s {
                let bit = (a >> (s - 1 - j)) & 1;
                if bit == 1 {
                    x ^= m[k - j] << j;
                }
            }
            x
        };
    }
    for k in 1..=32 {
        v[k - 1] = (m[k] << (32 - k)) as u32;
    }
    v
}

/// The Sobol point `index` in dimension with direction numbers `v` (no scrambling), as u32.
pub fn sobol_bits(index: u64, v: &[u32; 32]) -> u32 {
    let mut x = 0u32;
    let mut i = index;
    let mut k = 0;
    while i != 0 && k < 32 {
        if i & 1 == 1 {
            x ^= v[k];
        }
        i >>= 1;
        k += 1;
    }
    x
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The per-sample seed (the `seed` column): a mix of the sweep seed and the sample index.
pub fn sample_seed(sweep_seed: u64, index: u64) -> u64 {
    splitmix64(splitmix64(sweep_seed) ^ index.wrapping_mul(0xD6E8_FEB8_6659_FD93))
}

/// The random stream of one sample.
pub fn sample_rng(sample_seed: u64) -> ChaCha20Rng {
    ChaCha20Rng::seed_from_u64(sample_seed)
}

/// A uniform variate in the open interval (0, 1).
pub fn open_unit<R: RngCore>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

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
        super::copula::correlate(spec, &mut values);
        Sample {
            index,
            seed,
            values,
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
/// `draw_turbulence` (else the scenario's own is kept: `super::evaluate::TurbulenceSeeds`).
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
    use crate::sweep::spec::Distribution;

    #[test]
    fn sobol_one_dimensional_projections_are_stratified() {
        for dim in 0..SOBOL_MAX_DIMS {
            let v = sobol_directions(dim);
            let m = 8;
            let mut seen = vec![false; 1 << m];
            for i in 0..(1u64 << m) {
                let cell = (sobol_bits(i, &v) >> (32 - m)) as usize;
                assert!(!seen[cell], "dimension {dim}: cell {cell} twice");
                seen[cell] = true;
            }
        }
    }

    #[test]
    fn sobol_first_two_dimensions_form_a_net() {
        // (0, m, 2)-net: every 2^a × 2^(m−a) box holds exactly one of the first 2^m points.
        let (v0, v1) = (sobol_directions(0), sobol_directions(1));
        let m = 6;
        let top = |bits: u32, k: u32| if k == 0 { 0 } else { bits >> (32 - k) };
        for a in 0..=m {
            let mut seen = std::collections::HashSet::new();
            for i in 0..(1u64 << m) {
                let cell = (top(sobol_bits(i, &v0), a), top(sobol_bits(i, &v1), m - a));
                assert!(seen.insert(cell), "a = {a}");
            }
        }
    }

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

    #[test]
    fn seeds_differ_per_index_and_sweep() {
        let a: std::collections::HashSet<u64> = (0..1000).map(|i| sample_seed(7, i)).collect();
        assert_eq!(a.len(), 1000);
        assert_ne!(sample_seed(7, 0), sample_seed(8, 0));
    }
}
