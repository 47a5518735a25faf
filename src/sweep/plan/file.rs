//! The sweep file as written: serde types, every table strict (`deny_unknown_fields`), the
//! distributions and the base tagged by a key of their own table. What the types cannot say
//! (ranges, what a design needs, paths against the scenario schema) `super::parse` checks
//! after them. Every error names its dotted field path (`parameter.2.std`) and the reason, as
//! the scenario loader's do (`crate::scenario::load`).

use crate::scenario::SolverChoice;
use crate::sweep::error::SweepError;
use serde::de::DeserializeOwned;
use serde::Deserialize;
use std::collections::BTreeMap;

/// How sample points are placed (`design = "…"`, in the order an unknown one's message lists
/// them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Design {
    Grid,
    #[default]
    MonteCarlo,
    LatinHypercube,
    Sobol,
    /// Saltelli's design for Sobol indices (SALib's order; `estimate::sensitivity`).
    Saltelli,
    /// Subset simulation (`[subset]`, `estimate::subset`): levels of conditional samples.
    Subset,
    /// Importance sampling at the FORM design point (`[importance]`,
    /// `crate::sweep::estimate::importance`).
    Importance,
}

impl Design {
    pub fn name(&self) -> &'static str {
        match self {
            Design::Grid => "grid",
            Design::MonteCarlo => "monte-carlo",
            Design::LatinHypercube => "latin-hypercube",
            Design::Sobol => "sobol",
            Design::Subset => "subset",
            Design::Saltelli => "saltelli",
            Design::Importance => "importance",
        }
    }

    /// A design whose rows are chosen in rounds from the rows before (subset simulation,
    /// importance sampling): run by `crate::sweep::run::subset`, no prefix design, no sample
    /// index to replay.
    pub fn is_adaptive(&self) -> bool {
        matches!(self, Design::Subset | Design::Importance)
    }
}

/// How a sampled value is applied to the base scenario's value at the path.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    /// Replace it.
    #[default]
    Set,
    /// Add the sample to it (perturbations: `distribution = "normal"`, `mean = 0`).
    Add,
    /// Multiply it by the sample.
    Scale,
}

/// Looks up a dotted path in a TOML tree (numeric segments index arrays).
pub fn lookup<'a>(tree: &'a toml::Value, path: &str) -> Option<&'a toml::Value> {
    let mut node = tree;
    for seg in path.split('.') {
        node = match node {
            toml::Value::Table(t) => t.get(seg)?,
            toml::Value::Array(a) => a.get(seg.parse::<usize>().ok()?)?,
            _ => return None,
        };
    }
    Some(node)
}

/// The top level. Its arrays of tables stay TOML values, each read by [`read`] with its index
/// in the prefix (`parameter.2`): toml's deserialiser names the keys on an error's path, not
/// the indices. The fields' order is the order an unknown key's message lists them in.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepFile {
    #[serde(default)]
    pub name: String,
    #[serde(default)]
    pub design: Design,
    pub samples: Option<Count>,
    pub replicates: Option<Count>,
    pub seed: Option<i64>,
    /// Tagged by `kind` ([`BaseFile`]), read by [`tagged`].
    pub base: Option<toml::Table>,
    /// Each a [`ParameterHead`] beside a [`DistributionFile`] or a `grid` (values or a
    /// [`RangeFile`]).
    #[serde(default)]
    pub parameter: Vec<toml::Value>,
    pub solver: Option<SolverChoice>,
    pub reliability: Option<ReliabilityFile>,
    pub design_search: Option<DesignSearchFile>,
    pub report: Option<ReportFile>,
    /// A [`SubsetFile`], an [`ImportanceFile`], a [`SensitivityFile`]: each read only once
    /// the design is known to take it ("only for design = …" comes before its keys).
    pub subset: Option<toml::Value>,
    pub importance: Option<toml::Value>,
    /// Each a [`CorrelationFile`].
    #[serde(default)]
    pub correlation: Vec<toml::Value>,
    pub second_order: Option<bool>,
    pub sensitivity: Option<toml::Value>,
}

/// `[base]`, by its `kind` (default `scenario`).
#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum BaseFile {
    Scenario {
        path: Option<String>,
        inline: Option<String>,
    },
    /// Tagged again, by `function` ([`AnalyticFile`]).
    Analytic(toml::Table),
}

/// `[base] kind = "analytic"`, by its `function`.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum AnalyticFile {
    Ishigami {
        a: Option<Number>,
        b: Option<Number>,
    },
    Linear {
        beta: Number,
        coefficients: BTreeMap<String, Number>,
    },
}

/// The keys every `[[parameter]]` has beside its distribution's or its `grid`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParameterHead {
    pub path: String,
    #[serde(default)]
    pub mode: Mode,
}

/// A parameter's distribution, by its `distribution` key.
#[derive(Debug, Deserialize)]
#[serde(rename_all = "lowercase", deny_unknown_fields)]
pub enum DistributionFile {
    Fixed {
        value: toml::Value,
    },
    Uniform {
        min: Number,
        max: Number,
    },
    Normal {
        mean: Number,
        std: Number,
    },
    Lognormal {
        mu: Option<Number>,
        sigma: Number,
        median: Option<Number>,
    },
    Weibull {
        scale: Number,
        shape: Number,
        location: Option<Number>,
    },
    Choice {
        values: Vec<toml::Value>,
        weights: Option<Indexed<Number>>,
    },
}

/// `grid = { start, stop, num }` or `{ start, stop, step }`.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RangeFile {
    pub start: Number,
    pub stop: Number,
    pub num: Option<Count>,
    pub step: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReliabilityFile {
    pub metric: Option<String>,
    #[serde(default)]
    pub strength_n: Strengths,
    pub confidence: Option<Number>,
    pub weibull: Option<WeibullFile>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WeibullFile {
    pub scale_n: Number,
    pub modulus: Number,
    pub reference_length_m: Number,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSearchFile {
    pub limit_n: Option<LimitN>,
    pub unlimited_container_m: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReportFile {
    pub heatmap_x: Option<String>,
    pub heatmap_y: Option<String>,
    pub heatmap_metric: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SubsetFile {
    pub metric: String,
    pub threshold: Number,
    pub level_probability: Option<Number>,
    pub samples_per_level: Count,
    pub max_levels: Option<Count>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ImportanceFile {
    pub metric: String,
    pub threshold: Number,
    pub samples: Count,
    pub max_form_iterations: Option<Count>,
    pub form_step: Option<Number>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CorrelationFile {
    pub a: String,
    pub b: String,
    pub rho: Number,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensitivityFile {
    pub metrics: Option<Indexed<String>>,
    pub resamples: Option<Count>,
    pub confidence: Option<Number>,
}

/// An array whose elements' errors name their index (`weights.1`): toml's deserialiser names
/// the keys on an error's path, not the indices, so the index travels in the message, as
/// `[1] …`, to [`field_error`].
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(try_from = "toml::Value", bound(deserialize = "T: DeserializeOwned"))]
pub struct Indexed<T>(pub Vec<T>);

/// A finite number, written as an integer or a float (TOML's `nan` and `inf` are refused).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "toml::Value")]
pub struct Number(pub f64);

/// A positive integer (a count).
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(try_from = "toml::Value")]
pub struct Count(pub u64);

/// `strength_n`: one strength or a list of them.
#[derive(Debug, Default, Deserialize)]
#[serde(try_from = "toml::Value")]
pub struct Strengths(pub Vec<Number>);

/// `limit_n`: a number, or `"tension_limit"` (each scenario's T̄: `None`).
#[derive(Debug, Deserialize)]
#[serde(try_from = "toml::Value")]
pub struct LimitN(pub Option<f64>);

// Each reads the TOML value first and refuses it in the file's words ("must be a number, got
// string"), where serde's would be "invalid type: string \"x\", expected …".

impl<T: DeserializeOwned> TryFrom<toml::Value> for Indexed<T> {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Array(items) => items
                .into_iter()
                .enumerate()
                .map(|(i, v)| T::deserialize(v).map_err(|e| format!("[{i}] {}", e.message())))
                .collect::<Result<_, _>>()
                .map(Indexed),
            other => Err(format!("must be an array, got {}", other.type_str())),
        }
    }
}

impl TryFrom<toml::Value> for Number {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Integer(i) => Ok(Number(i as f64)),
            toml::Value::Float(x) if x.is_finite() => Ok(Number(x)),
            toml::Value::Float(x) => Err(format!("must be finite, got {x}")),
            other => Err(format!("must be a number, got {}", other.type_str())),
        }
    }
}

impl TryFrom<toml::Value> for Count {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Integer(i) if i >= 1 => Ok(Count(i as u64)),
            toml::Value::Integer(i) => Err(format!("must be a positive integer, got {i}")),
            other => Err(format!(
                "must be a positive integer, got {}",
                other.type_str()
            )),
        }
    }
}

impl TryFrom<toml::Value> for Strengths {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::Array(_) => Indexed::try_from(v).map(|l| Strengths(l.0)),
            one => Number::try_from(one).map(|n| Strengths(vec![n])),
        }
    }
}

impl TryFrom<toml::Value> for LimitN {
    type Error = String;
    fn try_from(v: toml::Value) -> Result<Self, String> {
        match v {
            toml::Value::String(s) if s == "tension_limit" => Ok(LimitN(None)),
            v => Number::try_from(v).map(|n| LimitN(Some(n.0))),
        }
    }
}

/// `prefix.key`, or `key` at the top.
pub fn join(prefix: &str, key: &str) -> String {
    match (prefix.is_empty(), key.is_empty()) {
        (true, _) => key.to_string(),
        (_, true) => prefix.to_string(),
        _ => format!("{prefix}.{key}"),
    }
}

/// "a, b or c".
fn or_list(names: &[&str]) -> String {
    match names {
        [] => String::new(),
        [one] => one.to_string(),
        [init @ .., last] => format!("{} or {last}", init.join(", ")),
    }
}

/// Reads `T` from a TOML value found at `prefix`, an error naming its dotted field path.
pub fn read<T: DeserializeOwned>(value: toml::Value, prefix: &str) -> Result<T, SweepError> {
    T::deserialize(value.clone()).map_err(|e| field_error(&e, &value, prefix, &[]))
}

/// Reads `E`, an enum of serde's default (externally tagged) form, from a table that names
/// its variant in a key of its own, `tag` (`distribution = "normal"` beside `mean` and
/// `std`); `variant` is that key's value, `rest` the table without it. serde's internally
/// tagged enums buffer the table and lose the keys of their errors, so the table is read as
/// `{ normal = { mean = …, std = … } }`, the variant's fields at `prefix`. `shared` are the
/// table's keys read elsewhere (listed too when a key is unknown); `noun` names the tag in
/// an unknown variant's message ("unknown distribution `gauss`").
pub fn tagged<E: DeserializeOwned>(
    variant: &str,
    rest: toml::Table,
    prefix: &str,
    tag: &str,
    noun: &str,
    shared: &[&str],
) -> Result<E, SweepError> {
    let rest = toml::Value::Table(rest);
    let mut outer = toml::Table::new();
    outer.insert(variant.to_string(), rest.clone());
    E::deserialize(toml::Value::Table(outer)).map_err(|e| {
        let msg = e.message().trim();
        if msg.starts_with("unknown variant") {
            let names: Vec<&str> = msg.split('`').skip(3).step_by(2).collect();
            SweepError::spec(
                join(prefix, tag),
                format!("unknown {noun} `{variant}` (expected {})", or_list(&names)),
            )
        } else {
            field_error(&e, &rest, prefix, shared)
        }
    })
}

/// A deserialisation error of `value` (found at `prefix`) as (dotted field, reason). toml's
/// deserialiser ends its text with the keys from the table read to the value that failed ("in
/// `reliability.weibull`"); [`Indexed`] starts the message with an index, an unknown or
/// missing key names itself. serde's wordings become the file's: "unknown key (expected one
/// of: …)", "is required", "unknown design `random` (expected grid, …)", "must be a string,
/// got integer".
fn field_error(
    e: &toml::de::Error,
    value: &toml::Value,
    prefix: &str,
    shared: &[&str],
) -> SweepError {
    let text = e.to_string();
    let mut path = text
        .lines()
        .rev()
        .find_map(|l| l.strip_prefix("in `")?.strip_suffix('`'))
        .unwrap_or("")
        .to_string();
    let mut msg = e.message().trim();
    if let Some((i, rest)) = msg
        .strip_prefix('[')
        .and_then(|m| m.split_once("] "))
        .filter(|(i, _)| i.parse::<usize>().is_ok())
    {
        path = join(&path, i);
        msg = rest;
    }
    let at = join(prefix, &path);
    // serde quotes the names it speaks of: unknown field `colour`, expected one of `name`, …
    let quoted: Vec<&str> = msg.split('`').skip(1).step_by(2).collect();
    match quoted.split_first() {
        Some((key, expected)) if msg.starts_with("unknown field") => {
            let expected: Vec<&str> = shared.iter().chain(expected).copied().collect();
            return SweepError::spec(
                join(&at, key),
                format!("unknown key (expected one of: {})", expected.join(", ")),
            );
        }
        Some((key, _)) if msg.starts_with("missing field") => {
            return SweepError::spec(join(&at, key), "is required")
        }
        Some((name, expected)) if msg.starts_with("unknown variant") => {
            let noun = at.rsplit('.').next().unwrap_or("value");
            return SweepError::spec(
                &at,
                format!("unknown {noun} `{name}` (expected {})", or_list(expected)),
            );
        }
        _ => {}
    }
    // "invalid type: integer `5`, expected a string": the TOML type, from the value itself.
    let found = lookup(value, &path).filter(|_| !path.is_empty());
    match (
        msg.split_once(", expected "),
        found.or(path.is_empty().then_some(value)),
    ) {
        (Some((_, expected)), Some(found)) if msg.starts_with("invalid type") => {
            let expected = match expected {
                "a string" | "string only" => "a string",
                "a sequence" => "an array",
                "a map" => "a table",
                "a boolean" => "true or false",
                "i64" | "u64" => "an integer",
                s if s.starts_with("struct ") => "a table",
                s => s,
            };
            SweepError::spec(at, format!("must be {expected}, got {}", found.type_str()))
        }
        _ => SweepError::spec(at, msg),
    }
}
