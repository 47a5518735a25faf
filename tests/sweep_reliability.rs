//! The reliability estimators on cases with a known answer, and the coverage of their
//! intervals over repeated seeds.

mod sweep_common;
use cablesweep::sweep::estimate::reliability::WeibullStrength;
use cablesweep::sweep::estimate::reliability::{
    exceedance, failure_probability, mean_probability, weibull_risk,
};
use cablesweep::sweep::plan::sampler::{build_scenario, Sampler};
use cablesweep::sweep::{run_sweep, SweepOptions};
use sweep_common::*;

/// Peak tension T ~ Weibull(scale 5 N, shape 2) through the fake backend (T = T̄ at Ĉ with an
/// ample container and a zero trajectory amplitude).
fn tension_sweep(seed: u64, n: u64) -> cablesweep::sweep::SweepSpec {
    spec(&sweep_text(
        &format!("samples = {n}\nseed = {seed}\n[reliability]\nstrength_n = [6.0]\nweibull = {{ scale_n = 8.0, modulus = 2.0, reference_length_m = 1.0 }}"),
        r#"
[[parameter]]
path = "platform_c.tension_limit_n"
distribution = "weibull"
scale = 5.0
shape = 2.0
[[parameter]]
path = "platform_c.container_m"
distribution = "fixed"
value = 1000.0
[[parameter]]
path = "platform_p.track.y_terms.0.amplitude_m"
distribution = "fixed"
value = 0.0
[[parameter]]
path = "environment.wind.vector_mps"
distribution = "fixed"
value = [0.0, 0.0, 0.0]
"#,
    ))
}

/// (peak tension, Weibull-model P_f) of every sample. The fake's peak tension is the sampled
/// T̄ (ample container, no wind, zero amplitude: see `fake_run`), so the values are taken from
/// the sampler directly; `report_on_a_sweep` runs the same through the whole pipeline.
fn tensions(spec: &cablesweep::sweep::SweepSpec) -> Vec<(f64, f64)> {
    let sampler = Sampler::new(spec);
    let w = WeibullStrength {
        scale_n: 8.0,
        modulus: 2.0,
        reference_length_m: 1.0,
    };
    (0..spec.samples)
        .map(|i| {
            let t = sampler.sample(spec, i).values[0].as_float().unwrap();
            let link = cablesweep::output::LinkRecord {
                link_id: 0,
                origin: cablesweep::state::Origin::C,
                released_s: 0.0,
                length_m: 1.0,
                peak_tension_n: t,
                peak_tension_s: 0.0,
                slack_s: 0.0,
            };
            (t, failure_probability(weibull_risk(&[link], &w)))
        })
        .collect()
}

#[test]
fn the_fake_pipeline_gives_the_sampled_tension() {
    let spec = tension_sweep(3, 50);
    let sampler = Sampler::new(&spec);
    for (i, (t, _)) in tensions(&spec).into_iter().enumerate() {
        let (_, s) = build_scenario(&spec, &sampler.sample(&spec, i as u64));
        assert_eq!(fake_run(&s.unwrap()).summary.max_tension_n, t);
    }
}

const STRENGTH: f64 = 6.0;

fn p_true() -> f64 {
    (-(STRENGTH / 5.0f64).powi(2)).exp()
}

/// E[1 − exp(−(T/σ₀)^m)] with T ~ Weibull(λ, k), m = k: c/(1 + c), c = (λ/σ₀)^k.
fn pf_true() -> f64 {
    let c = (5.0f64 / 8.0).powi(2);
    c / (1.0 + c)
}

#[test]
fn estimates_converge_to_the_analytic_values() {
    let spec = tension_sweep(1, 20_000);
    let t = tensions(&spec);
    let values: Vec<f64> = t.iter().map(|x| x.0).collect();
    let e = exceedance(&values, STRENGTH, 0.95);
    assert!(
        e.wilson.contains(p_true()) && e.clopper_pearson.contains(p_true()),
        "{e:?} vs {}",
        p_true()
    );
    assert!((e.p - p_true()).abs() < 0.015);
    let m = mean_probability(&t.iter().map(|x| x.1).collect::<Vec<_>>(), 0.95);
    assert!((m.mean - pf_true()).abs() < 0.01, "{m:?} vs {}", pf_true());
    assert!(m.interval.contains(pf_true()), "{m:?} vs {}", pf_true());
}

#[test]
fn intervals_cover_at_the_stated_rate() {
    // 400 independent sweeps of 150 deployments each.
    let reps = 400;
    let (mut wilson, mut cp, mut weib) = (0, 0, 0);
    for seed in 0..reps {
        let t = tensions(&tension_sweep(1000 + seed, 150));
        let values: Vec<f64> = t.iter().map(|x| x.0).collect();
        let e = exceedance(&values, STRENGTH, 0.95);
        wilson += e.wilson.contains(p_true()) as u32;
        cp += e.clopper_pearson.contains(p_true()) as u32;
        weib += mean_probability(&t.iter().map(|x| x.1).collect::<Vec<_>>(), 0.95)
            .interval
            .contains(pf_true()) as u32;
    }
    let rate = |k: u32| k as f64 / reps as f64;
    // 95 % nominal; the binomial s.d. of a coverage estimate over 400 reps is 1.1 %.
    assert!(
        (0.92..=0.98).contains(&rate(wilson)),
        "Wilson coverage {}",
        rate(wilson)
    );
    assert!(rate(cp) >= 0.93, "Clopper–Pearson coverage {}", rate(cp));
    assert!(
        (0.91..=0.98).contains(&rate(weib)),
        "Weibull-model coverage {}",
        rate(weib)
    );
}

#[test]
fn report_on_a_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let spec = tension_sweep(7, 3000);
    let dir = tmp.path().join("r");
    let mut o = SweepOptions::new(&dir);
    o.threads = Some(2);
    run_sweep(&spec, &FakeBackend::new(), &o).unwrap();
    let md =
        std::fs::read_to_string(cablesweep::sweep::report::report(&dir, &[]).unwrap()).unwrap();
    assert!(
        md.contains("Wilson") && md.contains("Clopper") && md.contains("Weibull strength model"),
        "{md}"
    );
    assert!(md.contains("| 6.000000 |"), "{md}");
    sweep_common::check_report_figures(&dir);
}
