//! Special functions and binomial confidence intervals: the normal quantile and the
//! regularised incomplete beta function from `statrs`; the normal CDF (libm's erfc) and the
//! beta quantile (bisection) kept where statrs' were measured less accurate (below).

use statrs::function::{beta, erf};

/// Φ(x), the standard normal CDF. libm's erfc, not statrs': statrs 0.19's erfc is off by up
/// to 2e-11 relative (Φ(0.8416…) = 0.8 to 1.9e-11; measured 2026-12-17 against libm, whose
/// round trip of the quantile below is exact to the last bit there).
pub fn norm_cdf(x: f64) -> f64 {
    0.5 * libm::erfc(-x / std::f64::consts::SQRT_2)
}

/// Φ⁻¹(p) for p in (0, 1): −√2 erfc⁻¹(2p) with statrs' erfc⁻¹ (z₀.₉₇₅ to 2e-16; the
/// round-trip test covers 1e-10 … 1 − 1e-9). Returns ∓∞ at 0 and 1.
pub fn norm_ppf(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    -std::f64::consts::SQRT_2 * erf::erfc_inv(2.0 * p)
}

/// I_x(a, b), the regularised incomplete beta function (the CDF of Beta(a, b)).
pub fn beta_cdf(x: f64, a: f64, b: f64) -> f64 {
    if x <= 0.0 {
        return 0.0;
    }
    if x >= 1.0 {
        return 1.0;
    }
    beta::beta_reg(a, b, x)
}

/// The p-quantile of Beta(a, b), by bisection on statrs' I_x (absolute error < 1e-15).
/// Hand-written, not statrs' `inv_beta_reg`: that is 13× faster (3 µs against 38 µs) but
/// off by 9.5e-8 relative at Beta(1, 10⁶) (against the closed form 1 − (1 − p)^(1/b)) and
/// 5e-4 at Beta(10⁶, 1) — the Clopper–Pearson shapes of large sweeps (measured 2026-12-17).
pub fn beta_ppf(p: f64, a: f64, b: f64) -> f64 {
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if beta_cdf(mid, a, b) < p {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo < 1e-16 {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// A two-sided interval for a binomial proportion.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Interval {
    pub lo: f64,
    pub hi: f64,
}

impl Interval {
    pub fn contains(&self, p: f64) -> bool {
        self.lo <= p && p <= self.hi
    }
}

/// Wilson score interval for k successes in n trials at the given confidence (e.g. 0.95).
pub fn wilson(k: u64, n: u64, confidence: f64) -> Interval {
    if n == 0 {
        return Interval { lo: 0.0, hi: 1.0 };
    }
    let z = norm_ppf(1.0 - (1.0 - confidence) / 2.0);
    let n_f = n as f64;
    let p = k as f64 / n_f;
    let z2 = z * z;
    let denom = 1.0 + z2 / n_f;
    let centre = (p + z2 / (2.0 * n_f)) / denom;
    let half = z / denom * (p * (1.0 - p) / n_f + z2 / (4.0 * n_f * n_f)).sqrt();
    Interval {
        lo: (centre - half).max(0.0),
        hi: (centre + half).min(1.0),
    }
}

/// Clopper–Pearson ("exact") interval for k successes in n trials.
pub fn clopper_pearson(k: u64, n: u64, confidence: f64) -> Interval {
    if n == 0 {
        return Interval { lo: 0.0, hi: 1.0 };
    }
    let alpha = 1.0 - confidence;
    let (kf, nf) = (k as f64, n as f64);
    let lo = if k == 0 {
        0.0
    } else {
        beta_ppf(alpha / 2.0, kf, nf - kf + 1.0)
    };
    let hi = if k == n {
        1.0
    } else {
        beta_ppf(1.0 - alpha / 2.0, kf + 1.0, nf - kf)
    };
    Interval { lo, hi }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_round_trips() {
        for &p in &[
            1e-10,
            1e-4,
            0.01,
            0.025,
            0.3,
            0.5,
            0.8,
            0.975,
            0.999,
            1.0 - 1e-9,
        ] {
            let x = norm_ppf(p);
            assert!((norm_cdf(x) - p).abs() < 1e-13 * p.max(1e-3), "p = {p}");
        }
        assert!((norm_ppf(0.975) - 1.959963984540054).abs() < 1e-12);
    }

    #[test]
    fn incomplete_beta_known_values() {
        // Beta(1, 1) is uniform; Beta(2, 1) has CDF x².
        assert!((beta_cdf(0.3, 1.0, 1.0) - 0.3).abs() < 1e-14);
        assert!((beta_cdf(0.3, 2.0, 1.0) - 0.09).abs() < 1e-14);
        // I_x(a, b) = 1 − I_{1−x}(b, a).
        let v = beta_cdf(0.37, 3.5, 7.25) + beta_cdf(0.63, 7.25, 3.5);
        assert!((v - 1.0).abs() < 1e-13);
        let q = beta_ppf(0.123, 4.0, 9.0);
        assert!((beta_cdf(q, 4.0, 9.0) - 0.123).abs() < 1e-12);
        // The Clopper–Pearson shapes of large sweeps (k = 1 of 10⁶, k = n − 1, mid k): the
        // quantile round-trips through I_x to 1e-9 relative, the precision of I_x itself at
        // b = 10⁶ (3e-10; the intervals are printed to 6 digits, far coarser).
        for (p, a, b) in [
            (0.025, 1.0, 1e6),
            (0.975, 2.0, 999_999.0),
            (0.025, 1e6, 1.0),
            (0.975, 5001.0, 5000.0),
            (0.025, 3.0, 17.0),
        ] {
            let q = beta_ppf(p, a, b);
            assert!(
                (beta_cdf(q, a, b) - p).abs() < 1e-9 * p,
                "({p}, {a}, {b}) → {q}"
            );
        }
        // Beta(1, b) has the closed-form quantile 1 − (1 − p)^(1/b): statrs' inv_beta_reg is
        // 9.5e-8 off here, the bisection within 1e-9 (3e-10 measured).
        let exact = -((-0.025f64).ln_1p() / 1e6).exp_m1();
        assert!((beta_ppf(0.025, 1.0, 1e6) / exact - 1.0).abs() < 1e-9);
    }

    #[test]
    fn intervals_match_reference_values() {
        // Reference: k = 5, n = 20, 95 %: Wilson [0.1119, 0.4687], CP [0.0866, 0.4910].
        let w = wilson(5, 20, 0.95);
        assert!(
            (w.lo - 0.11186).abs() < 1e-4 && (w.hi - 0.46870).abs() < 1e-4,
            "{w:?}"
        );
        let c = clopper_pearson(5, 20, 0.95);
        assert!(
            (c.lo - 0.08657).abs() < 1e-4 && (c.hi - 0.49105).abs() < 1e-4,
            "{c:?}"
        );
        let c0 = clopper_pearson(0, 10, 0.95);
        assert_eq!(c0.lo, 0.0);
        assert!((c0.hi - (1.0 - 0.025f64.powf(0.1))).abs() < 1e-10);
    }
}
