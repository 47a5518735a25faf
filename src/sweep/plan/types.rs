//! The parsed sweep ([`SweepSpec`]): its design, parameters (each a distribution or a grid
//! axis, applied to the base scenario by [`apply_value`]) and the settings of its tables.
//! Read from the sweep file (`super::file`) and checked by `super::parse`.

pub use super::file::{Design, Mode};
use crate::scenario::{apply_override, SolverChoice};
use crate::sweep::estimate::reliability::WeibullStrength;
use crate::sweep::estimate::{sensitivity, stats};
use crate::sweep::random::copula::Copula;
use sha2::{Digest, Sha256};

/// A probability distribution of one parameter.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    Fixed(toml::Value),
    Uniform {
        min: f64,
        max: f64,
    },
    Normal {
        mean: f64,
        std: f64,
    },
    /// ln X ~ N(mu, sigma²).
    LogNormal {
        mu: f64,
        sigma: f64,
    },
    /// F(x) = 1 − exp(−((x − location)/scale)^shape).
    Weibull {
        scale: f64,
        shape: f64,
        location: f64,
    },
    /// One of `values`, with probabilities ∝ weights (uniform by default).
    Choice {
        values: Vec<toml::Value>,
        cum_weights: Vec<f64>,
    },
}

impl Distribution {
    /// Whether a sample of it needs a uniform variate (everything but `fixed`).
    pub fn is_random(&self) -> bool {
        !matches!(self, Distribution::Fixed(_))
    }

    /// The value at probability u ∈ (0, 1) (the quantile function).
    pub fn quantile(&self, u: f64) -> toml::Value {
        use toml::Value::Float;
        match self {
            Distribution::Fixed(v) => v.clone(),
            Distribution::Uniform { min, max } => Float(min + (max - min) * u),
            Distribution::Normal { mean, std } => Float(mean + std * stats::norm_ppf(u)),
            Distribution::LogNormal { mu, sigma } => Float((mu + sigma * stats::norm_ppf(u)).exp()),
            Distribution::Weibull {
                scale,
                shape,
                location,
            } => Float(location + scale * (-(-u).ln_1p()).powf(1.0 / shape)),
            Distribution::Choice {
                values,
                cum_weights,
            } => {
                let total = *cum_weights.last().unwrap();
                let target = u * total;
                let i = cum_weights
                    .iter()
                    .position(|&c| target < c)
                    .unwrap_or(values.len() - 1);
                values[i].clone()
            }
        }
    }

    /// A representative value (used to check the parameter's path against the schema).
    pub fn representative(&self) -> toml::Value {
        self.quantile(0.5)
    }
}

#[derive(Debug, Clone, PartialEq)]
pub enum ParamKind {
    /// A grid axis (design `grid` only): the values in order.
    Grid(Vec<toml::Value>),
    Dist(Distribution),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Parameter {
    /// Dotted path into the scenario schema; also the results column name.
    pub path: String,
    pub kind: ParamKind,
    pub mode: Mode,
    /// The base scenario's value at the path (needed by `add` / `scale`).
    pub base_value: Option<toml::Value>,
}

/// `[reliability]`: what the report's reliability tables use.
#[derive(Debug, Clone, PartialEq)]
pub struct ReliabilitySpec {
    /// The results column compared with the strength (default `max_tension_n`).
    pub metric: String,
    /// Deterministic strengths, N.
    pub strength_n: Vec<f64>,
    /// Confidence level of the intervals (default 0.95).
    pub confidence: f64,
    pub weibull: Option<WeibullStrength>,
}

/// `[design_search]`: the minimal-container search of `cablesweep design`.
#[derive(Debug, Clone, PartialEq)]
pub struct DesignSearchSpec {
    /// Tension limit at Ĉ, N; `None`: the limit is each scenario's T̄.
    pub limit_n: Option<f64>,
    /// The container of the "unlimited" run, m.
    pub unlimited_container_m: f64,
}

/// `[subset]`: a subset simulation of P(metric > threshold) (`estimate::subset`).
#[derive(Debug, Clone, PartialEq)]
pub struct SubsetSpec {
    /// A numeric results column.
    pub metric: String,
    pub threshold: f64,
    /// p of each intermediate level (default 0.1).
    pub level_probability: f64,
    /// n: points per level; n·p chains of 1/p states.
    pub samples_per_level: u64,
    /// The last level run (default 20).
    pub max_levels: u64,
}

/// `[importance]`: importance sampling of P(metric > threshold) at the FORM design point
/// (`crate::sweep::estimate::importance`).
#[derive(Debug, Clone, PartialEq)]
pub struct ImportanceSpec {
    /// A numeric results column.
    pub metric: String,
    pub threshold: f64,
    /// Samples around the design point (the FORM rows come on top).
    pub samples: u64,
    /// HL-RF iterations at most (default 20), each D + 1 evaluations.
    pub max_form_iterations: u64,
    /// The finite-difference step in standard-normal units (default 0.05).
    pub form_step: f64,
}

/// `[report]`: heatmap axes (default: the first two grid axes) and metric.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReportSpec {
    pub heatmap_x: Option<String>,
    pub heatmap_y: Option<String>,
    pub heatmap_metric: Option<String>,
}

/// `design = "saltelli"`: N base samples of D random parameters give N·(D+2) rows
/// (N·(2D+2) with `second_order = true`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SaltelliSpec {
    pub base_samples: u64,
    /// The random parameters (the indices' dimensions).
    pub dims: usize,
    pub second_order: bool,
}

impl SaltelliSpec {
    /// Rows per base sample.
    pub fn block(&self) -> u64 {
        sensitivity::block(self.dims, self.second_order) as u64
    }
}

/// `[sensitivity]`: what `report` computes Sobol indices of (a saltelli sweep).
#[derive(Debug, Clone, PartialEq)]
pub struct SensitivitySpec {
    /// Numeric (or boolean, as 0/1) results columns.
    pub metrics: Vec<String>,
    /// Bootstrap resamples of the intervals.
    pub resamples: usize,
    pub confidence: f64,
}

/// The metrics of the Sobol indices when `[sensitivity] metrics` is not given.
pub const DEFAULT_SENSITIVITY_METRICS: &[&str] = &[
    "payout_c_m",
    "max_tension_before_empty_n",
    "container_emptied",
];

/// A parsed, checked sweep.
#[derive(Debug, Clone)]
pub struct SweepSpec {
    pub name: String,
    pub design: Design,
    /// Number of deployments (after `--samples`).
    pub samples: u64,
    /// Grid design: repetitions of each grid point (random parameters drawn anew).
    pub replicates: u64,
    pub seed: u64,
    /// The base scenario's TOML text.
    pub base_text: String,
    /// The base scenario tree, with the wind's form adapted to the parameters.
    pub base_tree: toml::Value,
    pub parameters: Vec<Parameter>,
    pub solver: Option<SolverChoice>,
    pub reliability: Option<ReliabilitySpec>,
    pub design_search: Option<DesignSearchSpec>,
    pub subset: Option<SubsetSpec>,
    pub importance: Option<ImportanceSpec>,
    /// `[[correlation]]`: the Gaussian copula and the indices of the parameters it couples.
    pub copula: Option<(Copula, Vec<usize>)>,
    pub report: ReportSpec,
    /// The sweep file with the base made inline: self-contained, written to `DIR/sweep.toml`.
    pub resolved_text: String,
    /// `[base] kind = "analytic"`: a closed-form function instead of the engine
    /// (`base_text` is then empty and `base_tree` an empty table).
    pub analytic: Option<super::analytic::AnalyticBase>,
    /// `design = "saltelli"`: its base samples and dimensions (`samples` is the row count).
    pub saltelli: Option<SaltelliSpec>,
    /// `[sensitivity]` (defaults filled in for a saltelli design).
    pub sensitivity: Option<SensitivitySpec>,
}

impl SweepSpec {
    /// The metric and threshold an adaptive (subset, importance) sweep estimates
    /// P(metric > threshold) of.
    pub fn adaptive_event(&self) -> (&str, f64) {
        match (&self.subset, &self.importance) {
            (Some(s), _) => (&s.metric, s.threshold),
            (_, Some(i)) => (&i.metric, i.threshold),
            _ => panic!("an adaptive sweep has [subset] or [importance]"),
        }
    }

    /// Number of grid points (1 without grid axes).
    pub fn grid_points(&self) -> u64 {
        self.grid_axes()
            .iter()
            .map(|(_, v)| v.len() as u64)
            .product()
    }

    /// The grid axes in declaration order: (path, values).
    pub fn grid_axes(&self) -> Vec<(&str, &[toml::Value])> {
        self.parameters
            .iter()
            .filter_map(|p| match &p.kind {
                ParamKind::Grid(v) => Some((p.path.as_str(), v.as_slice())),
                _ => None,
            })
            .collect()
    }

    /// SHA-256 (hex) of the resolved sweep and the sample count: what a resume or a merge
    /// checks so that only parts of the same sweep are combined.
    pub fn hash(&self) -> String {
        let mut h = Sha256::new();
        h.update(self.resolved_text.as_bytes());
        h.update([0u8]);
        h.update(self.samples.to_le_bytes());
        h.finalize().iter().map(|b| format!("{b:02x}")).collect()
    }
}

/// Applies one parameter's value to a tree, honouring its mode; numeric values aimed at an
/// integer field are rounded.
pub fn apply_value(
    tree: &mut toml::Value,
    p: &Parameter,
    value: &toml::Value,
) -> Result<toml::Value, String> {
    let out = applied_value(p, value)?;
    apply_override(tree, &p.path, out.clone()).map_err(|e| e.to_string())?;
    Ok(out)
}

/// The value a parameter's sample puts at its path (after `mode`, rounded for an integer
/// field): the results column's value, computed without the scenario tree.
pub fn applied_value(p: &Parameter, value: &toml::Value) -> Result<toml::Value, String> {
    let num = |v: &toml::Value| v.as_float().or(v.as_integer().map(|i| i as f64));
    let mut out = match p.mode {
        Mode::Set => value.clone(),
        Mode::Add | Mode::Scale => {
            let base = p
                .base_value
                .as_ref()
                .and_then(num)
                .ok_or("no numeric base value")?;
            let x = num(value).ok_or("a non-numeric sample")?;
            toml::Value::Float(if p.mode == Mode::Add {
                base + x
            } else {
                base * x
            })
        }
    };
    if let (Some(toml::Value::Integer(_)), toml::Value::Float(x)) = (&p.base_value, &out) {
        out = toml::Value::Integer(x.round() as i64);
    }
    Ok(out)
}
