//! The few special functions the subset, copula and quantile-design modules need (Φ, Φ⁻¹,
//! the binomial CDF, a one-sided Clopper–Pearson bound), on `libm`: `super::stats` is being
//! moved onto `statrs` by another change, so these modules do not lean on its internals
//! meanwhile, and four small functions did not justify the new dependency here (it turns on
//! `num-traits/libm` for every numeric crate of the build). Each is checked against a closed
//! form in its tests. And the open-interval uniform draw that subset simulation and the
//! sampler share.

use rand::RngCore;

/// Φ(z), accurate in both tails (erfc).
pub fn phi(z: f64) -> f64 {
    0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)
}

/// Φ⁻¹(p) for p in (0, 1): Acklam's rational approximation (relative error 1.15e−9) refined
/// by one Halley step on erfc, to full double precision.
pub fn phi_inv(p: f64) -> f64 {
    if p <= 0.0 {
        return f64::NEG_INFINITY;
    }
    if p >= 1.0 {
        return f64::INFINITY;
    }
    const A: [f64; 6] = [
        -3.969683028665376e+01,
        2.209460984245205e+02,
        -2.759285104469687e+02,
        1.383_577_518_672_69e2,
        -3.066479806614716e+01,
        2.506628277459239e+00,
    ];
    const B: [f64; 5] = [
        -5.447609879822406e+01,
        1.615858368580409e+02,
        -1.556989798598866e+02,
        6.680131188771972e+01,
        -1.328068155288572e+01,
    ];
    const C: [f64; 6] = [
        -7.784894002430293e-03,
        -3.223964580411365e-01,
        -2.400758277161838e+00,
        -2.549732539343734e+00,
        4.374664141464968e+00,
        2.938163982698783e+00,
    ];
    const D: [f64; 4] = [
        7.784695709041462e-03,
        3.224671290700398e-01,
        2.445134137142996e+00,
        3.754408661907416e+00,
    ];
    let tail = |q: f64| {
        let r = (-2.0 * q.ln()).sqrt();
        (((((C[0] * r + C[1]) * r + C[2]) * r + C[3]) * r + C[4]) * r + C[5])
            / ((((D[0] * r + D[1]) * r + D[2]) * r + D[3]) * r + 1.0)
    };
    let x = if p < 0.02425 {
        tail(p)
    } else if p > 1.0 - 0.02425 {
        -tail(1.0 - p)
    } else {
        let q = p - 0.5;
        let r = q * q;
        (((((A[0] * r + A[1]) * r + A[2]) * r + A[3]) * r + A[4]) * r + A[5]) * q
            / (((((B[0] * r + B[1]) * r + B[2]) * r + B[3]) * r + B[4]) * r + 1.0)
    };
    // Halley: e = Φ(x) − p, u = e √(2π) e^{x²/2}.
    let e = phi(x) - p;
    let u = e * (2.0 * std::f64::consts::PI).sqrt() * (0.5 * x * x).exp();
    x - u / (1.0 + 0.5 * x * u)
}

/// P(B ≤ k) for B ~ Binomial(n, q) (log-space terms).
pub fn binom_cdf(k: u64, n: u64, q: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    if q <= 0.0 {
        return 1.0;
    }
    if q >= 1.0 {
        return 0.0;
    }
    let lg = |x: f64| libm::lgamma(x);
    let base = lg(n as f64 + 1.0);
    (0..=k)
        .map(|i| {
            let i = i as f64;
            let n = n as f64;
            (base - lg(i + 1.0) - lg(n - i + 1.0) + i * q.ln() + (n - i) * (-q).ln_1p()).exp()
        })
        .sum::<f64>()
        .min(1.0)
}

/// The one-sided upper Clopper–Pearson bound of k successes in n at `confidence`: the U with
/// P(Binomial(n, U) ≤ k) = 1 − confidence (bisection; 1 when k = n).
pub fn clopper_pearson_upper(k: u64, n: u64, confidence: f64) -> f64 {
    if k >= n {
        return 1.0;
    }
    let (mut lo, mut hi) = (0.0f64, 1.0f64);
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if binom_cdf(k, n, mid) > 1.0 - confidence {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

/// A uniform variate in the open interval (0, 1).
pub fn open_unit<R: RngCore>(rng: &mut R) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn normal_quantile_inverts_the_cdf() {
        for p in [1e-12, 1e-6, 0.01, 0.3, 0.5, 0.9, 0.999_999] {
            let x = phi_inv(p);
            assert!((phi(x) - p).abs() < 1e-14 * p.max(1e-2), "p {p}: {x}");
        }
        // Φ(−3) = 1.349 898 031 630 094 5e−3 (tables).
        assert!((phi(-3.0) - 1.349_898_031_630_094_5e-3).abs() < 1e-17);
    }

    #[test]
    fn binomial_and_clopper_pearson_closed_forms() {
        // P(B ≤ 0) = (1 − q)^n; the upper bound with k = 0 is 1 − (1 − c)^(1/n).
        assert!((binom_cdf(0, 10, 0.2) - 0.8f64.powi(10)).abs() < 1e-14);
        let u = clopper_pearson_upper(0, 100, 0.95);
        assert!((u - (1.0 - 0.05f64.powf(0.01))).abs() < 1e-12);
        // Bin(4, 0.5): P(B ≤ 2) = 11/16.
        assert!((binom_cdf(2, 4, 0.5) - 11.0 / 16.0).abs() < 1e-14);
    }
}
