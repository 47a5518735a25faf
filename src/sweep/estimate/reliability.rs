//! Reliability estimators: the probability that the tension exceeds the fibre's strength,
//! for a deterministic strength (binomial proportion with Wilson and Clopper–Pearson
//! intervals) and for a Weibull strength model over the per-link tension history; and the
//! empirical distribution of peak tension.

use super::stats::{clopper_pearson, norm_ppf, wilson, Interval};
use crate::output::LinkRecord;

/// Weibull strength model of the fibre: P_f = 1 − exp(−Σ (L_i/L_ref)(T_i/σ₀)^m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WeibullStrength {
    pub scale_n: f64,
    pub modulus: f64,
    pub reference_length_m: f64,
}

/// The Weibull risk of rupture of one deployment: Σ_links (L_i/L_ref)(T_i/σ₀)^m, with T_i the
/// link's peak tension (weakest link, independent elements). P_f = 1 − exp(−risk).
pub fn weibull_risk(links: &[LinkRecord], w: &WeibullStrength) -> f64 {
    links
        .iter()
        .map(|l| link_risk(l.length_m, l.peak_tension_n, w))
        .sum()
}

/// One link's term (L/L_ref)(T/σ₀)^m of the Weibull risk (a slack link, T ≤ 0, adds nothing).
pub fn link_risk(length_m: f64, peak_tension_n: f64, w: &WeibullStrength) -> f64 {
    (length_m / w.reference_length_m) * (peak_tension_n.max(0.0) / w.scale_n).powf(w.modulus)
}

/// P_f of one deployment from its risk.
pub fn failure_probability(risk: f64) -> f64 {
    -(-risk).exp_m1()
}

/// An estimated exceedance probability.
#[derive(Debug, Clone, PartialEq)]
pub struct Exceedance {
    pub strength: f64,
    /// Samples with the metric > strength.
    pub k: u64,
    pub n: u64,
    pub p: f64,
    pub wilson: Interval,
    pub clopper_pearson: Interval,
}

/// P(metric > strength) from the samples (non-finite values are excluded by the caller).
pub fn exceedance(values: &[f64], strength: f64, confidence: f64) -> Exceedance {
    let n = values.len() as u64;
    let k = values.iter().filter(|&&v| v > strength).count() as u64;
    Exceedance {
        strength,
        k,
        n,
        p: if n == 0 {
            f64::NAN
        } else {
            k as f64 / n as f64
        },
        wilson: wilson(k, n, confidence),
        clopper_pearson: clopper_pearson(k, n, confidence),
    }
}

/// The mean of per-deployment failure probabilities (the mission's P_f integrated over the
/// sampled conditions) with a normal-approximation interval, clipped to [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct MeanProbability {
    pub n: u64,
    pub mean: f64,
    pub interval: Interval,
}

pub fn mean_probability(p: &[f64], confidence: f64) -> MeanProbability {
    let n = p.len();
    if n == 0 {
        return MeanProbability {
            n: 0,
            mean: f64::NAN,
            interval: Interval { lo: 0.0, hi: 1.0 },
        };
    }
    let mean = p.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        p.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    let z = norm_ppf(1.0 - (1.0 - confidence) / 2.0);
    let half = z * (var / n as f64).sqrt();
    MeanProbability {
        n: n as u64,
        mean,
        interval: Interval {
            lo: (mean - half).max(0.0),
            hi: (mean + half).min(1.0),
        },
    }
}

/// The q-quantile of sorted values (linear interpolation between order statistics).
pub fn quantile_sorted(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let h = q.clamp(0.0, 1.0) * (sorted.len() - 1) as f64;
    let (i, f) = (h.floor() as usize, h - h.floor());
    if i + 1 < sorted.len() {
        sorted[i] + f * (sorted[i + 1] - sorted[i])
    } else {
        sorted[i]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Origin;

    #[test]
    fn weibull_risk_of_one_reference_link() {
        let w = WeibullStrength {
            scale_n: 10.0,
            modulus: 5.0,
            reference_length_m: 2.0,
        };
        let link = |len: f64, t: f64| LinkRecord {
            link_id: 0,
            origin: Origin::C,
            released_s: 0.0,
            length_m: len,
            peak_tension_n: t,
            peak_tension_s: 0.0,
            slack_s: 0.0,
        };
        // One reference link at the scale tension: P_f = 1 − 1/e.
        let r = weibull_risk(&[link(2.0, 10.0)], &w);
        assert!((failure_probability(r) - (1.0 - (-1.0f64).exp())).abs() < 1e-15);
        // Two half-length links at half the scale: risk = 2 · 0.5 · 0.5⁵.
        let r = weibull_risk(&[link(1.0, 5.0), link(1.0, 5.0)], &w);
        assert!((r - 0.5f64.powi(5)).abs() < 1e-15);
    }

    #[test]
    fn quantiles_interpolate() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(quantile_sorted(&v, 0.0), 1.0);
        assert_eq!(quantile_sorted(&v, 1.0), 4.0);
        assert!((quantile_sorted(&v, 0.5) - 2.5).abs() < 1e-15);
    }
}
