//! Sobol sensitivity indices from the rows of a `design = "saltelli"` sweep, with the
//! estimators of SALib 1.6 `analyze.sobol`: Y standardised over all rows, S1 of Saltelli et
//! al. (2010), ST of Jansen (1999), S2 as SALib's, variances with ddof 0, and a constant output
//! giving 0 (with a warning). The intervals are percentile bootstrap intervals over the base
//! samples (one resample of base-sample indices serves every index and metric), from a
//! ChaCha20 stream seeded by the sweep seed, so a report is reproducible.
//!
//! Rows of base sample j, in SALib's order (`block` = D + 2, or 2D + 2 with S2):
//! A_j, AB_j^(1..D), [BA_j^(1..D),] B_j.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha20Rng;

/// One index with its interval.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Estimate {
    pub value: f64,
    pub low: f64,
    pub high: f64,
}

/// The indices of one output.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Indices {
    /// Per parameter.
    pub s1: Vec<Estimate>,
    pub st: Vec<Estimate>,
    /// (j, k, S2_jk) for j < k, with `second_order`.
    pub s2: Vec<(usize, usize, Estimate)>,
    /// The output was constant over [A; B]: every index is 0 (SALib warns likewise).
    pub constant: bool,
}

/// How the estimates are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    pub dims: usize,
    pub second_order: bool,
    pub resamples: usize,
    pub confidence: f64,
    pub seed: u64,
}

impl Settings {
    /// Rows per base sample.
    pub fn block(&self) -> usize {
        block(self.dims, self.second_order)
    }
}

/// Rows per base sample: D + 2, or 2D + 2 with second-order indices.
pub fn block(dims: usize, second_order: bool) -> usize {
    if second_order {
        2 * dims + 2
    } else {
        dims + 2
    }
}

/// The outputs of one metric split by matrix: (A, B, AB[i], BA[i]), each N long.
struct Split {
    a: Vec<f64>,
    b: Vec<f64>,
    ab: Vec<Vec<f64>>,
    ba: Vec<Vec<f64>>,
}

fn split(y: &[f64], dims: usize, second_order: bool) -> Split {
    let blk = block(dims, second_order);
    let n = y.len() / blk;
    let col = |off: usize| (0..n).map(|j| y[j * blk + off]).collect::<Vec<f64>>();
    Split {
        a: col(0),
        b: col(blk - 1),
        ab: (0..dims).map(|i| col(1 + i)).collect(),
        ba: if second_order {
            (0..dims).map(|i| col(1 + dims + i)).collect()
        } else {
            Vec::new()
        },
    }
}

fn mean(it: impl Iterator<Item = f64>, n: usize) -> f64 {
    it.sum::<f64>() / n as f64
}

/// The point estimates over the base samples `r` (the identity, or a bootstrap resample):
/// (S1, ST, S2 in (j, k) order), or None when [A; B] is constant there.
fn estimate(s: &Split, r: &[usize], second_order: bool) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let n = r.len();
    let ab_all = || r.iter().flat_map(|&j| [s.a[j], s.b[j]]);
    let (lo, hi) = ab_all().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
        (l.min(v), h.max(v))
    });
    if hi - lo == 0.0 {
        return None;
    }
    // var([A; B]) with ddof 0.
    let m = mean(ab_all(), 2 * n);
    let var = mean(ab_all().map(|v| (v - m) * (v - m)), 2 * n);
    let dims = s.ab.len();
    // Saltelli 2010: S1_i = mean(B (AB_i − A)) / V.
    let s1: Vec<f64> = (0..dims)
        .map(|i| mean(r.iter().map(|&j| s.b[j] * (s.ab[i][j] - s.a[j])), n) / var)
        .collect();
    // Jansen 1999: ST_i = ½ mean((A − AB_i)²) / V.
    let st: Vec<f64> = (0..dims)
        .map(|i| 0.5 * mean(r.iter().map(|&j| (s.a[j] - s.ab[i][j]).powi(2)), n) / var)
        .collect();
    let mut s2 = Vec::new();
    if second_order {
        for j in 0..dims {
            for k in j + 1..dims {
                // SALib: V_jk = mean(BA_j AB_k − A B) / V; S2 = V_jk − S1_j − S1_k.
                let vjk = mean(
                    r.iter().map(|&q| s.ba[j][q] * s.ab[k][q] - s.a[q] * s.b[q]),
                    n,
                ) / var;
                s2.push(vjk - s1[j] - s1[k]);
            }
        }
    }
    Some((s1, st, s2))
}

/// The p-quantile of sorted values, interpolated linearly (numpy's default).
fn percentile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = (sorted.len() - 1) as f64 * p;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

/// The bootstrap resamples of base-sample indices (the same for every metric of a report).
pub fn resamples(n: usize, settings: &Settings) -> Vec<Vec<usize>> {
    let mut rng = ChaCha20Rng::seed_from_u64(settings.seed ^ 0x5a17_e111_b007_5eed);
    (0..settings.resamples)
        .map(|_| (0..n).map(|_| rng.gen_range(0..n)).collect())
        .collect()
}

/// Sobol indices of one output `y` (all rows of the sweep, in sample order; its length a
/// multiple of the block) with percentile bootstrap intervals over `boot`.
pub fn analyze(y: &[f64], settings: &Settings, boot: &[Vec<usize>]) -> Indices {
    let d = settings.dims;
    let n = y.len() / settings.block();
    // Standardise over all rows (SALib): Y ← (Y − mean)/std, ddof 0. A constant output is
    // left as it is (the estimators then give 0).
    let my = y.iter().sum::<f64>() / y.len() as f64;
    let sd = (y.iter().map(|v| (v - my).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
    let z: Vec<f64> = if sd > 0.0 {
        y.iter().map(|v| (v - my) / sd).collect()
    } else {
        vec![0.0; y.len()]
    };
    let s = split(&z, d, settings.second_order);
    let all: Vec<usize> = (0..n).collect();
    let n_pairs = d * d.saturating_sub(1) / 2;
    let zero = Estimate {
        value: 0.0,
        low: 0.0,
        high: 0.0,
    };
    let Some((s1, st, s2)) = estimate(&s, &all, settings.second_order) else {
        let pairs = (0..d)
            .flat_map(|j| (j + 1..d).map(move |k| (j, k, zero)))
            .filter(|_| settings.second_order)
            .collect();
        return Indices {
            s1: vec![zero; d],
            st: vec![zero; d],
            s2: pairs,
            constant: true,
        };
    };
    // Per index, the bootstrap values (a constant resample gives 0, as SALib's does).
    let width = 2 * d + n_pairs;
    let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(boot.len()); width];
    for r in boot {
        match estimate(&s, r, settings.second_order) {
            Some((a, b, c)) => {
                for (k, v) in a.into_iter().chain(b).chain(c).enumerate() {
                    draws[k].push(v);
                }
            }
            None => draws.iter_mut().for_each(|dr| dr.push(0.0)),
        }
    }
    let alpha = (1.0 - settings.confidence) / 2.0;
    let mut intervals = draws.into_iter().map(|mut v| {
        v.sort_by(f64::total_cmp);
        (percentile(&v, alpha), percentile(&v, 1.0 - alpha))
    });
    let mut with = |values: Vec<f64>| -> Vec<Estimate> {
        values
            .into_iter()
            .map(|value| {
                let (low, high) = intervals.next().unwrap_or((f64::NAN, f64::NAN));
                Estimate { value, low, high }
            })
            .collect()
    };
    let s1 = with(s1);
    let st = with(st);
    let s2v = with(s2);
    let pairs = (0..d).flat_map(|j| (j + 1..d).map(move |k| (j, k)));
    Indices {
        s1,
        st,
        s2: pairs.zip(s2v).map(|((j, k), e)| (j, k, e)).collect(),
        constant: false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(dims: usize, second_order: bool) -> Settings {
        Settings {
            dims,
            second_order,
            resamples: 50,
            confidence: 0.95,
            seed: 1,
        }
    }

    #[test]
    fn a_constant_output_gives_zero_indices() {
        let s = settings(2, true);
        let y = vec![3.0; 6 * 10];
        let boot = resamples(10, &s);
        let r = analyze(&y, &s, &boot);
        assert!(r.constant);
        assert!(r.s1.iter().chain(&r.st).all(|e| e.value == 0.0));
        assert_eq!(r.s2.len(), 1);
    }

    #[test]
    fn an_additive_function_by_hand() {
        // y = x1 on a hand-made design: A = [0, 1], B = [1, 0] per base sample, AB_1 takes
        // x1 from B, AB_2 takes x2 from B (so it keeps A's x1). N = 2 base samples:
        // rows of j: A, AB1, AB2, B with y = x1: j=0: A(x1=0) → 0, AB1 → 1, AB2 → 0, B → 1;
        // j=1: A(x1=1) → 1, AB1 → 0, AB2 → 1, B → 0.
        let y = vec![0.0, 1.0, 0.0, 1.0, 1.0, 0.0, 1.0, 0.0];
        let s = settings(2, false);
        let r = analyze(&y, &s, &[]);
        // Standardised: z = ±1, var([A; B]) = 1. S1_1 = mean(B (AB1 − A)) = mean(1·2, −1·−2)
        // = 2; ST_1 = ½ mean((A − AB1)²) = ½·4 = 2; S1_2 = mean(B (AB2 − A)) = 0; ST_2 = 0.
        // (N = 2 is far from the limit; the numbers check the formulas, not convergence.)
        assert_eq!(r.s1[0].value, 2.0);
        assert_eq!(r.st[0].value, 2.0);
        assert_eq!(r.s1[1].value, 0.0);
        assert_eq!(r.st[1].value, 0.0);
    }

    #[test]
    fn percentiles_interpolate_like_numpy() {
        // numpy.percentile([1, 2, 3, 4], 25) = 1.75.
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 0.25), 1.75);
        assert_eq!(percentile(&[1.0, 2.0, 3.0, 4.0], 1.0), 4.0);
    }
}
