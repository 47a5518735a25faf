//! The seed study of docs/sweeps.md ("Rare failures"): subset simulation and importance
//! sampling over many seeds on the analytic base's limit states (src/sweep/plan/analytic.rs,
//! evaluated in closed form: nothing per evaluation but the function), against the truth.
//!
//! `cargo run --release --example rare_seed_study [SEEDS]` (default 200) prints, per case and
//! method, the markdown row: truth, mean estimate, its bias in standard errors of the mean,
//! the real scatter (CoV of the estimates over seeds, about the truth), the mean reported CoV
//! and its ratio to the real scatter, the coverage of the reported 95 % interval
//! P̂(1 ± 1.96 CoV), the mean evaluations and the work for equal accuracy (evaluations × real
//! CoV²: the evaluations a CoV of 1 would need), comparable with
//! scripts/rare-openturns-reference.py's same columns for OpenTURNS's SubsetSampling.
//!
//! Cases: linear y = β − (u₁ + u₂ + u₃)/√3 < 0 at β = 3, 4, 4.75 (P = Φ(−β)), and Ishigami
//! (a = 7, b = 0.1) > 30 on standard-normal inputs, two failure modes (x₃ → ±∞), truth
//! 9.293e−6 by quadrature (the script's `ishigami_truth`). Subset: n = 1000, p₀ = 0.1
//! (OpenTURNS's defaults); importance: 1 000 samples at the FORM design point.

use cablesweep::sweep::estimate::importance::{self, ImportanceSettings};
use cablesweep::sweep::estimate::subset::{self, phi, SubsetSettings};
use cablesweep::sweep::plan::analytic::AnalyticFn;
use rayon::prelude::*;

struct Case {
    name: String,
    truth: f64,
    f: AnalyticFn,
    /// Failure: sign·y > threshold.
    sign: f64,
    threshold: f64,
}

fn cases() -> Vec<Case> {
    let mut out: Vec<Case> = [3.0, 4.0, 4.75]
        .iter()
        .map(|&beta| Case {
            name: format!("linear, β = {beta}"),
            truth: phi(-beta),
            f: AnalyticFn::Linear {
                beta,
                coefficients: ["u1", "u2", "u3"].map(|n| (n.to_string(), 1.0)).to_vec(),
            },
            sign: -1.0,
            threshold: 0.0,
        })
        .collect();
    out.push(Case {
        name: "Ishigami > 30, normal inputs (two modes)".into(),
        truth: 9.293046e-6,
        f: AnalyticFn::Ishigami { a: 7.0, b: 0.1 },
        sign: 1.0,
        threshold: 30.0,
    });
    out
}

/// (estimate, reported CoV, evaluations, subset's uncorrelated and bootstrap CoVs).
type Outcome = (f64, f64, usize, f64, f64);

fn row(name: &str, method: &str, truth: f64, out: &[Outcome]) {
    let n = out.len() as f64;
    let mean = out.iter().map(|o| o.0).sum::<f64>() / n;
    let sd = (out.iter().map(|o| (o.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let real = (out.iter().map(|o| (o.0 - truth).powi(2)).sum::<f64>() / n).sqrt() / truth;
    let reported = out.iter().map(|o| o.1).sum::<f64>() / n;
    let unc = out.iter().map(|o| o.3).sum::<f64>() / n;
    let full = out.iter().map(|o| o.4).sum::<f64>() / n;
    let cover = out
        .iter()
        .filter(|o| (o.0 - truth).abs() <= 1.96 * o.1 * o.0)
        .count() as f64
        / n;
    let evals = out.iter().map(|o| o.2 as f64).sum::<f64>() / n;
    println!(
        "| {name} | {method} | {truth:.3e} | {mean:.3e} | {:+.2} | {real:.3} | {reported:.3} ({unc:.3}; {full:.3}) | {:.2} | {:.2} | {evals:.0} | {:.0} |",
        (mean - truth) / (sd / n.sqrt()),
        reported / real,
        cover,
        evals * real * real,
    );
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map(|s| s.parse().expect("SEEDS: a whole number"))
        .unwrap_or(200);
    println!("{seeds} seeds each.\n");
    println!("| case | method | truth | mean estimate | bias (std. errors) | real CoV | mean reported CoV (Au & Beck uncorrelated; lineage bootstrap) | reported / real | coverage of 95 % | evaluations | work for CoV 1 |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for c in cases() {
        let g = |z: &[f64]| c.sign * c.f.eval(z);
        let sub: Vec<Outcome> = (0..seeds)
            .into_par_iter()
            .map(|seed| {
                let s = SubsetSettings {
                    dims: 3,
                    samples_per_level: 1000,
                    level_probability: 0.1,
                    threshold: c.threshold,
                    max_levels: 20,
                    target_cov: None,
                    seed,
                };
                let e = subset::run_closure(s, g);
                (e.p_f, e.cov, e.runs, e.cov_uncorrelated, e.cov_bootstrap)
            })
            .collect();
        row(&c.name, "subset", c.truth, &sub);
        let is: Vec<Outcome> = (0..seeds)
            .into_par_iter()
            .map(|seed| {
                let s = ImportanceSettings {
                    dims: 3,
                    threshold: c.threshold,
                    samples: 1000,
                    max_form_iterations: 20,
                    form_step: 0.05,
                    target_cov: None,
                    seed,
                };
                let e = importance::run_closure(s, g);
                (e.p_f, e.cov, e.runs, e.cov, e.cov)
            })
            .collect();
        row(&c.name, "importance", c.truth, &is);
    }
}
