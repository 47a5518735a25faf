//! The rows of samples: each built into its scenario and run on a backend (or evaluated, for
//! an analytic base), in sample order.

use crate::sweep::backend::{Backend, DeploymentResult};
use crate::sweep::estimate::reliability::weibull_risk;
use crate::sweep::plan::analytic::AnalyticBase;
use crate::sweep::plan::sampler::{build_scenario_with, Sample, Sampler};
use crate::sweep::plan::{applied_value, SweepSpec};
use crate::sweep::store::results::ResultRow;

/// Turns one sample into its row (the deployment already run, or not for invalid ones).
pub(crate) fn make_row(
    spec: &SweepSpec,
    index: u64,
    seed: u64,
    values: Vec<toml::Value>,
    result: Result<DeploymentResult, String>,
) -> ResultRow {
    match result {
        Ok(r) => {
            // A deployment that ran has at least its initial link: an ok row without link
            // records is one whose backend did not record them (the GPU kernel before it
            // fills them), its risk unknown (an empty cell), not 0.
            let unrecorded = r.summary.status.is_ok() && r.links.is_empty();
            let weibull = spec
                .reliability
                .as_ref()
                .and_then(|rel| rel.weibull)
                .filter(|_| !unrecorded)
                .map(|w| weibull_risk(&r.links, &w));
            ResultRow {
                sample: index,
                seed,
                values,
                status: r.summary.status.name().to_string(),
                reason: r.summary.reason.clone(),
                summary: Some(r.summary),
                weibull_risk: weibull,
                links: r.links,
                value: None,
            }
        }
        Err(reason) => ResultRow {
            sample: index,
            seed,
            values,
            status: "invalid".into(),
            reason,
            summary: None,
            weibull_risk: None,
            links: Vec::new(),
            value: None,
        },
    }
}

/// Whether each sample draws its own turbulence seed from its sample seed, as a sweep's
/// samples do (`crate::wind::sweep`), or keeps the scenario's `wind.turbulence.seed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TurbulenceSeeds {
    /// A sweep's rows: the turbulence seed drawn from the sample seed (unless a parameter
    /// sets it).
    PerSample,
    /// The scenario's own seed: the row is a function of its values alone
    /// (`cablesweep.evaluate` without seeds).
    Scenario,
}

/// Computes the rows of a batch of sample indices.
pub fn compute_rows(
    spec: &SweepSpec,
    sampler: &Sampler,
    backend: &dyn Backend,
    indices: &[u64],
) -> Vec<ResultRow> {
    let samples = indices.iter().map(|&i| sampler.sample(spec, i)).collect();
    rows_of_samples(spec, backend, samples, TurbulenceSeeds::PerSample)
}

/// The rows of `samples`, in order — the one function that turns samples into rows, for a
/// plain sweep ([`compute_rows`]), subset simulation and importance sampling
/// (`super::subset`) and values a caller chose (`super::evaluate`, the Python package), so
/// each is bit for bit the others' row for the same values and seed. Each sample's scenario
/// is built (an invalid one becomes an `invalid` row), the valid ones run as one batch on
/// `backend`, the results matched back in order; an analytic base evaluates its function
/// instead.
pub fn rows_of_samples(
    spec: &SweepSpec,
    backend: &dyn Backend,
    samples: Vec<Sample>,
    turbulence: TurbulenceSeeds,
) -> Vec<ResultRow> {
    if let Some(base) = &spec.analytic {
        // A closed-form function of the values: no scenario, no deployment.
        return samples
            .into_iter()
            .map(|s| evaluate_row(spec, base, s))
            .collect();
    }
    let draw = turbulence == TurbulenceSeeds::PerSample;
    let mut built = Vec::with_capacity(samples.len());
    let mut scenarios = Vec::new();
    for sample in samples {
        let (applied, scenario) = build_scenario_with(spec, &sample, draw);
        match scenario {
            Ok(s) => {
                scenarios.push(s);
                built.push((sample, applied, None));
            }
            Err(e) => built.push((sample, applied, Some(e))),
        }
    }
    let mut results = if scenarios.is_empty() {
        Vec::new()
    } else {
        backend.run_batch(&scenarios)
    }
    .into_iter();
    built
        .into_iter()
        .map(|(sample, applied, invalid)| {
            let result = match invalid {
                Some(e) => Err(e),
                None => Ok(results.next().unwrap_or_else(|| {
                    DeploymentResult::failed(
                        crate::failure::FailKind::Backend,
                        "backend returned too few results",
                    )
                })),
            };
            make_row(spec, sample.index, sample.seed, applied, result)
        })
        .collect()
}

/// The row of one sample of an analytic sweep: the applied values and y (a non-finite value
/// or a non-numeric variable makes the row `failed`, its `y` empty).
pub fn evaluate_row(spec: &SweepSpec, base: &AnalyticBase, sample: Sample) -> ResultRow {
    let values: Vec<toml::Value> = spec
        .parameters
        .iter()
        .zip(&sample.values)
        .map(|(p, v)| applied_value(p, v).unwrap_or_else(|_| v.clone()))
        .collect();
    let x: Option<Vec<f64>> = base
        .variable_params
        .iter()
        .map(|&i| {
            let v = &values[i];
            v.as_float().or(v.as_integer().map(|i| i as f64))
        })
        .collect();
    let y = x.map(|x| base.function.eval(&x));
    let (status, reason, value) = match y {
        Some(y) if y.is_finite() => ("ok", String::new(), Some(y)),
        Some(y) => ("failed", format!("non-finite value {y}"), None),
        None => ("failed", "a variable is not a number".to_string(), None),
    };
    ResultRow {
        sample: sample.index,
        seed: sample.seed,
        values,
        status: status.into(),
        reason,
        summary: None,
        weibull_risk: None,
        links: Vec::new(),
        value,
    }
}
