//! The random numbers of a sample, functions of (sweep seed, sample index) alone: its seed
//! and ChaCha20 stream, and Sobol points computed directly from the index (so no sample
//! depends on threads, batching, backend order or shards).

use rand::SeedableRng;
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

pub(crate) fn splitmix64(mut z: u64) -> u64 {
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

#[cfg(test)]
mod tests {
    use super::*;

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
    fn seeds_differ_per_index_and_sweep() {
        let a: std::collections::HashSet<u64> = (0..1000).map(|i| sample_seed(7, i)).collect();
        assert_eq!(a.len(), 1000);
        assert_ne!(sample_seed(7, 0), sample_seed(8, 0));
    }
}
