//! Correlated inputs (issue 12, item 5): the Gaussian copula of `[[correlation]]` gives the
//! sampled parameters the rank correlation it implies, keeps their marginals, and refuses
//! impossible matrices.

mod sweep_common;
use cablesweep::sweep::plan::sampler::Sampler;
use cablesweep::sweep::SweepSpec;
use std::path::Path;

fn params(rho: &str) -> String {
    format!(
        r#"
[[parameter]]
path = "environment.wind.speed_mps"
distribution = "weibull"
scale = 20.0
shape = 2.0

[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "lognormal"
median = 4.0
sigma = 0.3

[[parameter]]
path = "environment.wind.azimuth_deg"
distribution = "uniform"
min = 0.0
max = 360.0

[[correlation]]
a = "environment.wind.speed_mps"
b = "platform_c.tension_limit_n"
rho = {rho}
"#
    )
}

fn spec(design: &str, rho: &str, n: u64) -> Result<SweepSpec, cablesweep::sweep::SweepError> {
    SweepSpec::from_toml_str(
        &sweep_common::sweep_text(
            &format!("design = \"{design}\"\nsamples = {n}\nseed = 4"),
            &params(rho),
        ),
        Path::new("."),
    )
}

fn ranks(x: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..x.len()).collect();
    idx.sort_by(|&a, &b| x[a].total_cmp(&x[b]));
    let mut r = vec![0.0; x.len()];
    for (k, &i) in idx.iter().enumerate() {
        r[i] = k as f64;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

#[test]
fn sample_rank_correlation_matches_the_copula() {
    let n = 4000;
    for design in ["monte-carlo", "latin-hypercube", "sobol"] {
        for rho in [0.7, -0.5] {
            let s = spec(design, &format!("{rho}"), n).unwrap();
            let sampler = Sampler::new(&s);
            let cols: Vec<Vec<f64>> = (0..3)
                .map(|k| {
                    (0..n)
                        .map(|i| sampler.sample(&s, i).values[k].as_float().unwrap())
                        .collect()
                })
                .collect();
            let spearman = pearson(&ranks(&cols[0]), &ranks(&cols[1]));
            let want = 6.0 / std::f64::consts::PI * (rho / 2.0f64).asin();
            // Spearman's standard error ≈ (1 − ρ_S²)/√n ≤ 0.016 at n = 4000: 4 of them.
            assert!(
                (spearman - want).abs() < 0.06,
                "{design} ρ {rho}: Spearman {spearman}, copula {want}"
            );
            // The uncorrelated pair stays uncorrelated (same error bound).
            let other = pearson(&ranks(&cols[0]), &ranks(&cols[2]));
            assert!(other.abs() < 0.06, "{design}: azimuth correlated {other}");
            // The Weibull marginal is kept: its median is 20 (ln 2)^(1/2) = 16.65 m/s; the
            // sample median's standard error is ~0.13 m/s at n = 4000.
            let mut w = cols[0].clone();
            w.sort_by(f64::total_cmp);
            let med = w[w.len() / 2];
            assert!(
                (med - 20.0 * 2f64.ln().sqrt()).abs() < 0.6,
                "{design}: median {med}"
            );
        }
    }
}

#[test]
fn bad_correlations_name_the_field() {
    let field = |r: Result<SweepSpec, cablesweep::sweep::SweepError>| {
        r.unwrap_err().field().unwrap().to_string()
    };
    assert_eq!(field(spec("monte-carlo", "1.0", 10)), "correlation.0.rho");
    assert_eq!(field(spec("monte-carlo", "-1.5", 10)), "correlation.0.rho");
    assert_eq!(field(spec("monte-carlo", "nan", 10)), "correlation.0.rho");
    assert_eq!(field(spec("grid", "0.5", 1)), "correlation");
    // ρ(speed, T̄) = ρ(speed, azimuth) = 0.9 force ρ(T̄, azimuth) ≥ 0.62: −0.9 is impossible.
    let text = sweep_common::sweep_text(
        "samples = 10",
        &(params("0.9")
            + "\n[[correlation]]\na = \"environment.wind.speed_mps\"\nb = \"environment.wind.azimuth_deg\"\nrho = 0.9\n\
               \n[[correlation]]\na = \"platform_c.tension_limit_n\"\nb = \"environment.wind.azimuth_deg\"\nrho = -0.9\n"),
    );
    let e = SweepSpec::from_toml_str(&text, Path::new(".")).unwrap_err();
    assert_eq!(e.field(), Some("correlation.2.rho"), "{e}");
    let text = sweep_common::sweep_text(
        "samples = 10",
        &params("0.5").replace(
            "b = \"platform_c.tension_limit_n\"",
            "b = \"platform_c.nothing\"",
        ),
    );
    let e = SweepSpec::from_toml_str(&text, Path::new(".")).unwrap_err();
    assert_eq!(e.field(), Some("correlation.0.b"), "{e}");
}
