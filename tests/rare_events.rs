//! Rare failures done right (issue 21 items 3–5): subset simulation with adaptive conditional
//! sampling and an honest CoV, importance sampling at the FORM design point, and stopping on
//! a target CoV — on the analytic base's limit states (closed form, nothing per evaluation),
//! over enough seeds to check the acceptance lines at a size CI affords. The ≥ 200-seed
//! tables of docs/sweeps.md come from examples/rare_seed_study.rs.

use cablesweep::sweep::estimate::importance::{self, ImportanceSettings};
use cablesweep::sweep::estimate::subset::{self, phi, Subset, SubsetSettings, TARGET_ACCEPTANCE};
use cablesweep::sweep::plan::analytic::AnalyticFn;

/// Failure g > 0 of the linear limit state y = β − (u1 + u2 + u3)/√3 < 0 (P = Φ(−β)).
fn linear(beta: f64) -> impl Fn(&[f64]) -> f64 + Sync {
    let f = AnalyticFn::Linear {
        beta,
        coefficients: ["u1", "u2", "u3"].map(|n| (n.to_string(), 1.0)).to_vec(),
    };
    move |z: &[f64]| -f.eval(z)
}

/// Ishigami (7, 0.1) − 30 on standard-normal inputs: two failure modes, x3 → ±∞.
fn ishigami(z: &[f64]) -> f64 {
    AnalyticFn::Ishigami { a: 7.0, b: 0.1 }.eval(z) - 30.0
}

/// P(ishigami(x) > 30), x ~ N(0, I3), by the midpoint rule over (x1, x2) of the exact tail
/// in x3 (|x3| > r with r⁴ = (30 − sin x1 − 7 sin² x2)/(0.1 sin x1) where sin x1 > 0): an
/// oracle independent of every sampler (step 0.02 over ±8; the script's step 0.01 gives
/// 9.293046e−6, and the test below holds the two within 1e−3).
fn ishigami_truth() -> f64 {
    let (n, lim) = (800, 8.0);
    let h = 2.0 * lim / n as f64;
    let xs: Vec<f64> = (0..n).map(|i| -lim + (i as f64 + 0.5) * h).collect();
    let pdf = |x: f64| (-0.5 * x * x).exp() / (2.0 * std::f64::consts::PI).sqrt();
    let mut total = 0.0;
    for &x1 in &xs {
        let s1 = x1.sin();
        if s1 <= 0.0 {
            continue;
        }
        for &x2 in &xs {
            let r4 = (30.0 - s1 - 7.0 * x2.sin().powi(2)) / (0.1 * s1);
            let tail = if r4 > 0.0 {
                2.0 * phi(-r4.powf(0.25))
            } else {
                1.0
            };
            total += pdf(x1) * pdf(x2) * h * h * tail;
        }
    }
    total
}

fn subset_settings(seed: u64) -> SubsetSettings {
    SubsetSettings {
        dims: 3,
        samples_per_level: 1000,
        level_probability: 0.1,
        threshold: 0.0,
        max_levels: 20,
        target_cov: None,
        seed,
    }
}

/// Over seeds: (bias in standard errors of the mean, real CoV about the truth, mean reported
/// CoV, mean evaluations).
fn over_seeds(truth: f64, runs: &[(f64, f64, usize)]) -> (f64, f64, f64, f64) {
    let n = runs.len() as f64;
    let mean = runs.iter().map(|r| r.0).sum::<f64>() / n;
    let sd = (runs.iter().map(|r| (r.0 - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let real = (runs.iter().map(|r| (r.0 - truth).powi(2)).sum::<f64>() / n).sqrt() / truth;
    let reported = runs.iter().map(|r| r.1).sum::<f64>() / n;
    let evals = runs.iter().map(|r| r.2 as f64).sum::<f64>() / n;
    ((mean - truth) / (sd / n.sqrt()), real, reported, evals)
}

use rayon::prelude::*;

#[test]
fn the_ishigami_oracle_matches_a_finer_quadrature() {
    // 9.293e−6 by the same rule at twice the resolution (scripts/rare-openturns-reference.py).
    let t = ishigami_truth();
    assert!((t / 9.293046e-6 - 1.0).abs() < 1e-3, "{t:e}");
}

#[test]
fn subset_over_seeds_is_unbiased_and_its_cov_is_honest() {
    // 60 seeds per case (the docs' table has 200). With S seeds the real CoV is known to
    // ≈ 1/√(2S) ≈ 9 % for a light-tailed estimate (more for the two-mode case), so the
    // acceptance band 1/1.3 … 1.3 is widened by 2 of those: 0.65 … 1.5; the bias bound is the
    // issue's 3 standard errors.
    let seeds = 60;
    // The last number is OpenTURNS 1.28's work for equal accuracy (evaluations × real CoV²)
    // on the same case, p0 and N, over 200 seeds, measured by
    // scripts/rare-openturns-reference.py (OpenTURNS is no dependency of the suite).
    type Case = (String, f64, Box<dyn Fn(&[f64]) -> f64 + Sync>, f64);
    let cases: Vec<Case> = vec![
        ("β = 3".into(), phi(-3.0), Box::new(linear(3.0)), 244.2),
        ("β = 4".into(), phi(-4.0), Box::new(linear(4.0)), 719.1),
        (
            "β = 4.75".into(),
            phi(-4.75),
            Box::new(linear(4.75)),
            1687.9,
        ),
        (
            "Ishigami".into(),
            ishigami_truth(),
            Box::new(ishigami),
            5030.7,
        ),
    ];
    for (name, truth, g, openturns_work) in &cases {
        let runs: Vec<(f64, f64, usize)> = (0..seeds)
            .into_par_iter()
            .map(|seed| {
                let e = subset::run_closure(subset_settings(1000 + seed), g);
                (e.p_f, e.cov, e.runs)
            })
            .collect();
        let (bias, real, reported, evals) = over_seeds(*truth, &runs);
        eprintln!("{name}: bias {bias:+.2} SE, real CoV {real:.3}, reported {reported:.3}, {evals:.0} runs");
        assert!(bias.abs() < 3.0, "{name}: bias {bias:.2} standard errors");
        let ratio = reported / real;
        assert!(
            (0.65..1.5).contains(&ratio),
            "{name}: reported/real {ratio:.3}"
        );
        // ≤ 1.2× OpenTURNS's work for the same accuracy (measured 0.39–0.71× over 200
        // seeds; 60 seeds know the work to ≈ ±20 %, inside that margin).
        let work = evals * real * real;
        assert!(
            work <= 1.2 * openturns_work,
            "{name}: work {work:.0} vs OpenTURNS's {openturns_work}"
        );
    }
}

#[test]
fn adaptive_conditional_sampling_moves_every_coordinate_and_tunes_its_spread() {
    let g = linear(4.0);
    let mut sub = Subset::new(subset_settings(3));
    while let Some(round) = sub.next_round() {
        let m: Vec<f64> = round.iter().map(|c| g(&c.z)).collect();
        sub.feed(&m);
    }
    let e = sub.estimate();
    for row in sub.rows() {
        if let Some(p) = row.cand.parent {
            let parent = &sub.rows()[p as usize].cand.z;
            // No candidate equal to its parent in any coordinate: none is evaluated twice.
            assert!(row.cand.z.iter().zip(parent).all(|(a, b)| a != b));
        }
    }
    assert!(e.levels.len() >= 4);
    for l in &e.levels[1..] {
        // Every point of a level is new (seeds move before they count): n runs a level.
        assert_eq!((l.points, l.runs), (1000, 1000));
        let (a, lo, hi) = (
            l.acceptance.unwrap(),
            l.scale_start.unwrap(),
            l.scale_end.unwrap(),
        );
        // The spread is steered towards 0.44 acceptance: the level's rate lies near it
        // (10 steps of adaptation from the previous level's λ; ±0.15 covers the first
        // level's start at λ = 0.6) and λ moves.
        assert!(
            (a - TARGET_ACCEPTANCE).abs() < 0.15,
            "level {}: acceptance {a}",
            l.level
        );
        assert!(lo != hi);
    }
}

#[test]
fn a_target_cov_runs_replicas_until_their_mean_has_it() {
    let s = SubsetSettings {
        target_cov: Some(0.12),
        ..subset_settings(8)
    };
    let e = subset::run_closure(s, linear(3.0));
    // One simulation at β = 3 has CoV ≈ 0.25: ≈ (0.25/0.12)² ≈ 4–5 replicas.
    assert!(e.replicas.len() >= 3, "{} replicas", e.replicas.len());
    assert!(e.cov <= 0.12 && e.complete);
    let mean = e.replicas.iter().map(|r| r.p_f).sum::<f64>() / e.replicas.len() as f64;
    assert_eq!(e.p_f, mean);
    assert_eq!(e.runs, e.replicas.iter().map(|r| r.runs).sum::<usize>());
    // Within 3 CoVs of the truth.
    assert!((e.p_f - phi(-3.0)).abs() < 3.0 * e.cov * e.p_f);
    // The replicas are independent streams: their estimates differ.
    assert!(e.replicas.windows(2).all(|w| w[0].p_f != w[1].p_f));
    // Without a target the same seed gives the first replica alone.
    let one = subset::run_closure(subset_settings(8), linear(3.0));
    assert_eq!(one.p_f, e.replicas[0].p_f);
}

fn is_settings(seed: u64) -> ImportanceSettings {
    ImportanceSettings {
        dims: 3,
        threshold: 0.0,
        samples: 1000,
        max_form_iterations: 20,
        form_step: 0.05,
        target_cov: None,
        seed,
    }
}

#[test]
fn importance_at_beta_4_75_meets_cov_0_1_in_2000_runs_honestly() {
    // 100 seeds (the docs' table has 200): the CoV over seeds is known to ≈ 7 %, so the
    // honesty band 1/1.3 … 1.3 is kept with that margin: 0.7 … 1.4.
    let truth = phi(-4.75);
    let g = linear(4.75);
    let runs: Vec<(f64, f64, usize)> = (0..100)
        .into_par_iter()
        .map(|seed| {
            let e = importance::run_closure(is_settings(seed), &g);
            (e.p_f, e.cov, e.runs)
        })
        .collect();
    let (bias, real, reported, evals) = over_seeds(truth, &runs);
    eprintln!("IS β = 4.75: bias {bias:+.2} SE, real CoV {real:.3}, reported {reported:.3}, {evals:.0} runs");
    assert!(evals <= 2000.0);
    assert!(
        reported <= 0.1 && real <= 0.1,
        "CoV {reported} (real {real})"
    );
    assert!(bias.abs() < 3.0, "bias {bias:.2} standard errors");
    assert!(
        (0.7..1.4).contains(&(reported / real)),
        "reported/real {}",
        reported / real
    );
}
