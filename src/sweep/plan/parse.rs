//! The sweep file: a base scenario, parameters (dotted paths into the scenario schema, each a
//! distribution or a grid axis), a design, a sample count and a seed. Parsed strictly: every
//! error names the offending field (`parameter.2.std`) and the reason.
//!
//! ```toml
//! name = "reliability"
//! design = "monte-carlo"        # grid | monte-carlo | latin-hypercube | sobol
//! samples = 10000
//! seed = 1
//! [base]
//! path = "paper-tbar4.toml"     # relative to this file; or inline = """…"""
//! [[parameter]]
//! path = "environment.wind.speed_mps"
//! distribution = "weibull"
//! scale = 12.0
//! shape = 2.0
//! ```
//! See `docs/sweeps.md` for the full reference.

use super::types::{
    apply_value, Design, DesignSearchSpec, Distribution, ImportanceSpec, Mode, ParamKind,
    Parameter, ReliabilitySpec, ReportSpec, SaltelliSpec, SensitivitySpec, SubsetSpec, SweepSpec,
    DEFAULT_SENSITIVITY_METRICS,
};
use crate::scenario::overrides::adapt_wind;
use crate::scenario::{Scenario, SolverChoice};
use crate::sweep::error::SweepError;
use crate::sweep::estimate::reliability::WeibullStrength;
use crate::sweep::estimate::{importance, sensitivity, subset};
use crate::sweep::random::copula::{Copula, Pair};
use crate::sweep::random::sequence;
use std::path::Path;

fn err(field: impl Into<String>, reason: impl Into<String>) -> SweepError {
    SweepError::spec(field, reason)
}

fn join(prefix: &str, key: &str) -> String {
    if prefix.is_empty() {
        key.to_string()
    } else {
        format!("{prefix}.{key}")
    }
}

fn check_keys(t: &toml::Table, prefix: &str, allowed: &[&str]) -> Result<(), SweepError> {
    for k in t.keys() {
        if !allowed.contains(&k.as_str()) {
            return Err(err(
                join(prefix, k),
                format!("unknown key (expected one of: {})", allowed.join(", ")),
            ));
        }
    }
    Ok(())
}

fn as_f64(v: &toml::Value, field: &str) -> Result<f64, SweepError> {
    let x = match v {
        toml::Value::Float(x) => *x,
        toml::Value::Integer(i) => *i as f64,
        other => {
            return Err(err(
                field,
                format!("must be a number, got {}", other.type_str()),
            ))
        }
    };
    if !x.is_finite() {
        return Err(err(field, format!("must be finite, got {x}")));
    }
    Ok(x)
}

fn get_f64(t: &toml::Table, prefix: &str, key: &str) -> Result<f64, SweepError> {
    let f = join(prefix, key);
    let v = t.get(key).ok_or_else(|| err(&f, "is required"))?;
    as_f64(v, &f)
}

fn get_f64_or(t: &toml::Table, prefix: &str, key: &str, default: f64) -> Result<f64, SweepError> {
    match t.get(key) {
        None => Ok(default),
        Some(v) => as_f64(v, &join(prefix, key)),
    }
}

fn get_str<'a>(t: &'a toml::Table, prefix: &str, key: &str) -> Result<Option<&'a str>, SweepError> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::String(s)) => Ok(Some(s)),
        Some(other) => Err(err(
            join(prefix, key),
            format!("must be a string, got {}", other.type_str()),
        )),
    }
}

fn get_table<'a>(
    t: &'a toml::Table,
    prefix: &str,
    key: &str,
) -> Result<Option<&'a toml::Table>, SweepError> {
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Table(s)) => Ok(Some(s)),
        Some(other) => Err(err(
            join(prefix, key),
            format!("must be a table, got {}", other.type_str()),
        )),
    }
}

fn get_count(t: &toml::Table, prefix: &str, key: &str) -> Result<Option<u64>, SweepError> {
    let f = join(prefix, key);
    match t.get(key) {
        None => Ok(None),
        Some(toml::Value::Integer(i)) if *i >= 1 => Ok(Some(*i as u64)),
        Some(toml::Value::Integer(i)) => {
            Err(err(f, format!("must be a positive integer, got {i}")))
        }
        Some(other) => Err(err(
            f,
            format!("must be a positive integer, got {}", other.type_str()),
        )),
    }
}

fn positive(x: f64, field: &str) -> Result<f64, SweepError> {
    if x > 0.0 {
        Ok(x)
    } else {
        Err(err(field, format!("must be > 0, got {x}")))
    }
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

fn parse_grid(v: &toml::Value, field: &str) -> Result<Vec<toml::Value>, SweepError> {
    let values = match v {
        toml::Value::Array(a) => a.clone(),
        toml::Value::Table(t) => {
            check_keys(t, field, &["start", "stop", "num", "step"])?;
            let start = get_f64(t, field, "start")?;
            let stop = get_f64(t, field, "stop")?;
            match (t.get("num"), t.get("step")) {
                (Some(_), Some(_)) => {
                    return Err(err(
                        join(field, "step"),
                        "give either num or step, not both",
                    ))
                }
                (Some(_), None) => {
                    let num = get_count(t, field, "num")?.unwrap();
                    if num == 1 {
                        vec![toml::Value::Float(start)]
                    } else {
                        (0..num)
                            .map(|i| {
                                let x = start + (stop - start) * i as f64 / (num - 1) as f64;
                                toml::Value::Float(if i == num - 1 { stop } else { x })
                            })
                            .collect()
                    }
                }
                (None, Some(_)) => {
                    let step = positive(get_f64(t, field, "step")?, &join(field, "step"))?;
                    if stop < start {
                        return Err(err(join(field, "stop"), "must be ≥ start"));
                    }
                    let n = ((stop - start) / step + 1e-9).floor() as u64 + 1;
                    if n > 10_000_000 {
                        return Err(err(join(field, "step"), "gives more than 10⁷ values"));
                    }
                    (0..n)
                        .map(|i| toml::Value::Float(start + step * i as f64))
                        .collect()
                }
                (None, None) => return Err(err(join(field, "num"), "give num or step")),
            }
        }
        other => {
            return Err(err(
                field,
                format!(
                    "must be an array of values or {{ start, stop, num|step }}, got {}",
                    other.type_str()
                ),
            ))
        }
    };
    if values.is_empty() {
        return Err(err(field, "is empty: a grid axis needs at least one value"));
    }
    Ok(values)
}

fn parse_distribution(
    t: &toml::Table,
    prefix: &str,
    name: &str,
) -> Result<Distribution, SweepError> {
    let common = ["path", "distribution", "mode"];
    let with = |extra: &[&'static str]| -> Vec<&str> {
        common
            .iter()
            .copied()
            .chain(extra.iter().copied())
            .collect()
    };
    let dist = match name {
        "fixed" => {
            check_keys(t, prefix, &with(&["value"]))?;
            let v = t
                .get("value")
                .ok_or_else(|| err(join(prefix, "value"), "is required"))?;
            Distribution::Fixed(v.clone())
        }
        "uniform" => {
            check_keys(t, prefix, &with(&["min", "max"]))?;
            let min = get_f64(t, prefix, "min")?;
            let max = get_f64(t, prefix, "max")?;
            if max <= min {
                return Err(err(
                    join(prefix, "max"),
                    format!("must be > min (empty range [{min}, {max}])"),
                ));
            }
            Distribution::Uniform { min, max }
        }
        "normal" => {
            check_keys(t, prefix, &with(&["mean", "std"]))?;
            let mean = get_f64(t, prefix, "mean")?;
            let std = positive(get_f64(t, prefix, "std")?, &join(prefix, "std"))?;
            Distribution::Normal { mean, std }
        }
        "lognormal" => {
            check_keys(t, prefix, &with(&["mu", "sigma", "median"]))?;
            let mu = match (t.get("mu"), t.get("median")) {
                (Some(_), Some(_)) => {
                    return Err(err(join(prefix, "median"), "give either mu or median, not both"))
                }
                (Some(_), None) => get_f64(t, prefix, "mu")?,
                (None, Some(_)) => {
                    positive(get_f64(t, prefix, "median")?, &join(prefix, "median"))?.ln()
                }
                (None, None) => return Err(err(join(prefix, "mu"), "is required (or median)")),
            };
            let sigma = positive(get_f64(t, prefix, "sigma")?, &join(prefix, "sigma"))?;
            Distribution::LogNormal { mu, sigma }
        }
        "weibull" => {
            check_keys(t, prefix, &with(&["scale", "shape", "location"]))?;
            let scale = positive(get_f64(t, prefix, "scale")?, &join(prefix, "scale"))?;
            let shape = positive(get_f64(t, prefix, "shape")?, &join(prefix, "shape"))?;
            let location = get_f64_or(t, prefix, "location", 0.0)?;
            Distribution::Weibull {
                scale,
                shape,
                location,
            }
        }
        "choice" => {
            check_keys(t, prefix, &with(&["values", "weights"]))?;
            let f = join(prefix, "values");
            let values = match t.get("values") {
                Some(toml::Value::Array(a)) if !a.is_empty() => a.clone(),
                Some(toml::Value::Array(_)) => return Err(err(f, "is empty")),
                Some(other) => return Err(err(f, format!("must be an array, got {}", other.type_str()))),
                None => return Err(err(f, "is required")),
            };
            let weights = match t.get("weights") {
                None => vec![1.0; values.len()],
                Some(toml::Value::Array(w)) => {
                    let fw = join(prefix, "weights");
                    if w.len() != values.len() {
                        return Err(err(
                            fw,
                            format!("has {} entries but values has {}", w.len(), values.len()),
                        ));
                    }
                    let mut out = Vec::new();
                    for (i, x) in w.iter().enumerate() {
                        let fi = format!("{fw}.{i}");
                        let x = as_f64(x, &fi)?;
                        if x < 0.0 {
                            return Err(err(fi, format!("must be ≥ 0, got {x}")));
                        }
                        out.push(x);
                    }
                    if out.iter().sum::<f64>() <= 0.0 {
                        return Err(err(fw, "must not all be 0"));
                    }
                    out
                }
                Some(other) => {
                    return Err(err(
                        join(prefix, "weights"),
                        format!("must be an array, got {}", other.type_str()),
                    ))
                }
            };
            let mut acc = 0.0;
            let cum_weights = weights
                .iter()
                .map(|w| {
                    acc += w;
                    acc
                })
                .collect();
            Distribution::Choice {
                values,
                cum_weights,
            }
        }
        other => {
            return Err(err(
                join(prefix, "distribution"),
                format!(
                    "unknown distribution `{other}` (expected fixed, uniform, normal, lognormal, weibull or choice)"
                ),
            ))
        }
    };
    Ok(dist)
}

fn parse_parameter(v: &toml::Value, prefix: &str) -> Result<(String, ParamKind, Mode), SweepError> {
    let t = v
        .as_table()
        .ok_or_else(|| err(prefix, "must be a table ([[parameter]])"))?;
    let path = get_str(t, prefix, "path")?
        .ok_or_else(|| err(join(prefix, "path"), "is required"))?
        .to_string();
    if path.is_empty() || path.split('.').any(|s| s.is_empty()) {
        return Err(err(
            join(prefix, "path"),
            format!("`{path}` is not a dotted path"),
        ));
    }
    let mode = match get_str(t, prefix, "mode")? {
        None | Some("set") => Mode::Set,
        Some("add") => Mode::Add,
        Some("scale") => Mode::Scale,
        Some(other) => {
            return Err(err(
                join(prefix, "mode"),
                format!("unknown mode `{other}` (expected set, add or scale)"),
            ))
        }
    };
    let kind = match (t.get("grid"), get_str(t, prefix, "distribution")?) {
        (Some(_), Some(_)) => {
            return Err(err(
                join(prefix, "grid"),
                "give either grid or distribution, not both",
            ))
        }
        (Some(g), None) => {
            check_keys(t, prefix, &["path", "grid", "mode"])?;
            ParamKind::Grid(parse_grid(g, &join(prefix, "grid"))?)
        }
        (None, Some(name)) => ParamKind::Dist(parse_distribution(t, prefix, name)?),
        (None, None) => {
            return Err(err(
                join(prefix, "distribution"),
                "is required (or grid = [...] for a grid axis)",
            ))
        }
    };
    Ok((path, kind, mode))
}

/// `design = "saltelli"` (and `second_order`): the base samples (`samples`, ≥ 2) and the
/// random parameters (at least one; the Sobol sequence needs 2D dimensions).
fn saltelli_design(
    root: &toml::Table,
    design: Design,
    samples: u64,
    parameters: &[Parameter],
) -> Result<Option<SaltelliSpec>, SweepError> {
    let second_order = match root.get("second_order") {
        None => None,
        Some(toml::Value::Boolean(b)) => Some(*b),
        Some(other) => {
            return Err(err(
                "second_order",
                format!("must be true or false, got {}", other.type_str()),
            ))
        }
    };
    if design != Design::Saltelli {
        if second_order.is_some() {
            return Err(err("second_order", "only for design = \"saltelli\""));
        }
        return Ok(None);
    }
    if samples < 2 {
        return Err(err(
            "samples",
            format!("a saltelli design needs at least 2 base samples, got {samples}"),
        ));
    }
    let dims = parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .count();
    if dims == 0 {
        return Err(err(
            "parameter",
            "a saltelli design needs at least one random parameter (fixed ones are not dimensions)",
        ));
    }
    if 2 * dims > sequence::SOBOL_MAX_DIMS {
        return Err(err(
            "parameter",
            format!(
                "saltelli supports up to {} random parameters (2D Sobol dimensions), got {dims}",
                sequence::SOBOL_MAX_DIMS / 2
            ),
        ));
    }
    let second_order = second_order.unwrap_or(false);
    let block = sensitivity::block(dims, second_order) as u64;
    if samples.checked_mul(block).is_none() {
        return Err(err(
            "samples",
            format!("{samples} × {block} rows overflows"),
        ));
    }
    Ok(Some(SaltelliSpec {
        base_samples: samples,
        dims,
        second_order,
    }))
}

/// `[sensitivity]`: metrics (results columns that are numbers or booleans), bootstrap
/// resamples and confidence; only for a saltelli design, whose defaults it fills in.
fn parse_sensitivity(
    root: &toml::Table,
    spec: &SweepSpec,
) -> Result<Option<SensitivitySpec>, SweepError> {
    let t = get_table(root, "", "sensitivity")?;
    if spec.saltelli.is_none() {
        return match t {
            Some(_) => Err(err("sensitivity", "only for design = \"saltelli\"")),
            None => Ok(None),
        };
    }
    let empty = toml::Table::new();
    let t = t.unwrap_or(&empty);
    let pre = "sensitivity";
    check_keys(t, pre, &["metrics", "resamples", "confidence"])?;
    let columns = super::columns::Columns::for_spec(spec);
    let usable = |name: &str| {
        name != "sample"
            && name != "seed"
            && columns.index(name).is_some_and(|i| {
                i >= columns.first_metric
                    && matches!(
                        columns.kinds[i],
                        super::columns::ColKind::F64
                            | super::columns::ColKind::I64
                            | super::columns::ColKind::U64
                            | super::columns::ColKind::Bool
                    )
            })
    };
    let metrics = match t.get("metrics") {
        None if spec.analytic.is_some() => vec![super::analytic::VALUE_COLUMN.to_string()],
        None => DEFAULT_SENSITIVITY_METRICS
            .iter()
            .map(|m| m.to_string())
            .collect(),
        Some(toml::Value::Array(a)) if !a.is_empty() => {
            let mut out = Vec::new();
            for (i, v) in a.iter().enumerate() {
                let f = format!("sensitivity.metrics.{i}");
                let name = v
                    .as_str()
                    .ok_or_else(|| err(&f, format!("must be a string, got {}", v.type_str())))?;
                if !usable(name) {
                    let names: Vec<&str> = columns.names[columns.first_metric..]
                        .iter()
                        .map(String::as_str)
                        .filter(|n| usable(n))
                        .collect();
                    return Err(err(
                        f,
                        format!(
                            "`{name}` is not a numeric or boolean results column (metrics: {})",
                            names.join(", ")
                        ),
                    ));
                }
                out.push(name.to_string());
            }
            out
        }
        Some(_) => {
            return Err(err(
                "sensitivity.metrics",
                "must be a non-empty array of column names",
            ))
        }
    };
    let resamples = match get_count(t, pre, "resamples")? {
        None => 1000,
        Some(n) if n > 100_000 => {
            return Err(err(
                "sensitivity.resamples",
                format!("must be ≤ 100000, got {n}"),
            ))
        }
        Some(n) => n as usize,
    };
    let confidence = get_f64_or(t, pre, "confidence", 0.95)?;
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(err(
            "sensitivity.confidence",
            format!("must be in (0, 1), got {confidence}"),
        ));
    }
    Ok(Some(SensitivitySpec {
        metrics,
        resamples,
        confidence,
    }))
}

/// A parameter of an analytic base: a variable's name, applied as is (there is no base
/// value to add to or scale).
fn check_analytic_parameter(p: &Parameter, prefix: &str) -> Result<(), SweepError> {
    if p.mode != Mode::Set {
        return Err(err(
            join(prefix, "mode"),
            "an analytic base has no base values: only mode = \"set\"",
        ));
    }
    Ok(())
}

/// Ties each variable of an analytic function to the parameter that gives it.
fn analytic_base(
    function: super::analytic::AnalyticFn,
    parameters: &[Parameter],
) -> Result<super::analytic::AnalyticBase, SweepError> {
    let vars = function.variables();
    for (i, p) in parameters.iter().enumerate() {
        if !vars.contains(&p.path) {
            return Err(err(
                format!("parameter.{i}.path"),
                format!(
                    "`{}` is not a variable of the {} function (variables: {})",
                    p.path,
                    function.name(),
                    vars.join(", ")
                ),
            ));
        }
    }
    let variable_params = vars
        .iter()
        .map(|v| {
            parameters.iter().position(|p| &p.path == v).ok_or_else(|| {
                err(
                    "parameter",
                    format!(
                        "the {} function needs a parameter for its variable `{v}` (variables: {})",
                        function.name(),
                        vars.join(", ")
                    ),
                )
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(super::analytic::AnalyticBase {
        function,
        variable_params,
    })
}

/// `[base] path = …` or `inline = …`: the base scenario's text and tree.
fn parse_scenario_base(
    base: &toml::Table,
    dir: &Path,
) -> Result<(String, toml::Value), SweepError> {
    check_keys(base, "base", &["kind", "path", "inline"])?;
    let base_text = match (
        get_str(base, "base", "path")?,
        get_str(base, "base", "inline")?,
    ) {
        (Some(_), Some(_)) => {
            return Err(err("base.inline", "give either path or inline, not both"))
        }
        (Some(p), None) => {
            let full = dir.join(p);
            std::fs::read_to_string(&full)
                .map_err(|e| err("base.path", format!("cannot read {}: {e}", full.display())))?
        }
        (None, Some(t)) => t.to_string(),
        (None, None) => return Err(err("base", "give path or inline")),
    };
    Scenario::from_toml_str(&base_text).map_err(|e| {
        err(
            join("base", &e.field),
            format!("base scenario: {}", e.reason),
        )
    })?;
    let base_tree: toml::Value =
        toml::from_str(&base_text).map_err(|e| err("base", e.to_string()))?;
    Ok((base_text, base_tree))
}

impl SweepSpec {
    /// Reads a sweep file; a relative base path is resolved against the file's folder.
    pub fn from_file(path: &Path) -> Result<SweepSpec, SweepError> {
        let text = std::fs::read_to_string(path).map_err(|e| SweepError::io(path, e))?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Self::from_toml_str(&text, dir)
    }

    /// Parses and checks a sweep from TOML text; `dir` resolves a relative `base.path`.
    pub fn from_toml_str(text: &str, dir: &Path) -> Result<SweepSpec, SweepError> {
        let mut root: toml::Table = toml::from_str(text).map_err(|e| {
            let msg = e.message().trim().to_string();
            let at = e
                .span()
                .map(|s| format!(" (at byte {})", s.start))
                .unwrap_or_default();
            err("", format!("not valid TOML: {msg}{at}"))
        })?;
        check_keys(
            &root,
            "",
            &[
                "name",
                "design",
                "samples",
                "replicates",
                "seed",
                "base",
                "parameter",
                "solver",
                "reliability",
                "design_search",
                "report",
                "subset",
                "importance",
                "correlation",
                "second_order",
                "sensitivity",
            ],
        )?;
        let name = get_str(&root, "", "name")?.unwrap_or("").to_string();
        let design = match get_str(&root, "", "design")? {
            Some("grid") => Design::Grid,
            Some("monte-carlo") | None => Design::MonteCarlo,
            Some("latin-hypercube") => Design::LatinHypercube,
            Some("sobol") => Design::Sobol,
            Some("subset") => Design::Subset,
            Some("saltelli") => Design::Saltelli,
            Some("importance") => Design::Importance,
            Some(other) => {
                return Err(err(
                    "design",
                    format!("unknown design `{other}` (expected grid, monte-carlo, latin-hypercube, sobol, saltelli, subset or importance)"),
                ))
            }
        };
        let samples = get_count(&root, "", "samples")?;
        let replicates = get_count(&root, "", "replicates")?;
        let seed = match root.get("seed") {
            None => 0,
            Some(toml::Value::Integer(i)) if *i >= 0 => *i as u64,
            Some(other) => {
                return Err(err(
                    "seed",
                    format!("must be a non-negative integer, got {other}"),
                ))
            }
        };
        let solver = match get_str(&root, "", "solver")? {
            None => None,
            Some(s) => Some(
                toml::Value::String(s.to_string())
                    .try_into::<SolverChoice>()
                    .map_err(|_| {
                        err(
                            "solver",
                            format!("unknown solver `{s}` (expected three-pass, stable or auto)"),
                        )
                    })?,
            ),
        };

        // Base scenario.
        let base = get_table(&root, "", "base")?.ok_or_else(|| {
            err(
                "base",
                "is required ([base] path = \"…\" or inline = \"…\")",
            )
        })?;
        let analytic_fn = match get_str(base, "base", "kind")? {
            None | Some("scenario") => None,
            Some("analytic") => Some(super::analytic::AnalyticFn::parse(base)?),
            Some(other) => {
                return Err(err(
                    "base.kind",
                    format!("unknown base kind `{other}` (expected scenario or analytic)"),
                ))
            }
        };
        let (base_text, mut base_tree) = match &analytic_fn {
            Some(_) => (String::new(), toml::Value::Table(toml::Table::new())),
            None => parse_scenario_base(base, dir)?,
        };

        // Parameters.
        let raw = match root.get("parameter") {
            None => Vec::new(),
            Some(toml::Value::Array(a)) => a.clone(),
            Some(_) => {
                return Err(err(
                    "parameter",
                    "must be an array of tables ([[parameter]])",
                ))
            }
        };
        let mut parsed = Vec::new();
        for (i, v) in raw.iter().enumerate() {
            let prefix = format!("parameter.{i}");
            let (path, kind, mode) = parse_parameter(v, &prefix)?;
            if parsed
                .iter()
                .any(|(p, _, _, _): &(String, ParamKind, Mode, String)| *p == path)
            {
                return Err(err(
                    join(&prefix, "path"),
                    format!("`{path}` is given twice"),
                ));
            }
            if matches!(kind, ParamKind::Grid(_)) && design != Design::Grid {
                return Err(err(
                    join(&prefix, "grid"),
                    format!(
                        "grid axes need design = \"grid\" (this sweep is {})",
                        design.name()
                    ),
                ));
            }
            parsed.push((path, kind, mode, prefix));
        }
        let paths: Vec<&str> = parsed.iter().map(|p| p.0.as_str()).collect();
        if analytic_fn.is_none() {
            adapt_wind(&mut base_tree, &paths);
        }

        let mut parameters = Vec::new();
        for (path, kind, mode, prefix) in parsed {
            let base_value = lookup(&base_tree, &path).cloned();
            let p = Parameter {
                path: path.clone(),
                kind,
                mode,
                base_value,
            };
            if mode != Mode::Set
                && !matches!(
                    p.base_value,
                    Some(toml::Value::Float(_)) | Some(toml::Value::Integer(_))
                )
            {
                return Err(err(
                    join(&prefix, "mode"),
                    format!(
                        "mode `add`/`scale` needs a numeric value at `{path}` in the base scenario"
                    ),
                ));
            }
            if analytic_fn.is_some() {
                check_analytic_parameter(&p, &prefix)?;
                parameters.push(p);
                continue;
            }
            // Check the path against the schema: apply a representative value and deserialise.
            let rep = match &p.kind {
                ParamKind::Grid(v) => v[0].clone(),
                ParamKind::Dist(d) => d.representative(),
            };
            let mut tree = base_tree.clone();
            apply_value(&mut tree, &p, &rep).map_err(|e| err(join(&prefix, "path"), e))?;
            let text =
                toml::to_string(&tree).map_err(|e| err(join(&prefix, "path"), e.to_string()))?;
            if let Err(e) = toml::from_str::<Scenario>(&text) {
                let msg = e.message().trim().to_string();
                // A path the schema lacks is the path's fault; a value of the wrong type (the
                // path exists) is the value's: name the key that holds it.
                let unknown =
                    msg.starts_with("unknown field") || msg.starts_with("unknown variant");
                let field = match &p.kind {
                    _ if unknown => "path",
                    ParamKind::Grid(_) => "grid",
                    ParamKind::Dist(Distribution::Fixed(_)) => "value",
                    ParamKind::Dist(Distribution::Choice { .. }) => "values",
                    ParamKind::Dist(_) => "distribution",
                };
                let reason = if unknown {
                    format!("`{path}` does not fit the scenario schema: {msg}")
                } else {
                    format!("the value `{rep}` does not fit `{path}`: {msg}")
                };
                return Err(err(join(&prefix, field), reason));
            }
            parameters.push(p);
        }

        let grid_points: u64 = parameters
            .iter()
            .filter_map(|p| match &p.kind {
                ParamKind::Grid(v) => Some(v.len() as u64),
                _ => None,
            })
            .product();
        let (samples, replicates) = match design {
            Design::Grid => {
                let reps = replicates.unwrap_or(1);
                let full = grid_points.saturating_mul(reps);
                match samples {
                    Some(n) if n > full => {
                        return Err(err(
                            "samples",
                            format!("{n} exceeds the grid's {full} points × replicates"),
                        ))
                    }
                    Some(n) => (n, reps),
                    None => (full, reps),
                }
            }
            Design::Subset => {
                if replicates.is_some() {
                    return Err(err("replicates", "only for design = \"grid\""));
                }
                if samples.is_some() {
                    return Err(err(
                        "samples",
                        "not used by design = \"subset\" (its size is [subset] samples_per_level per level)",
                    ));
                }
                // Filled in from [subset] below (an upper bound: levels × n).
                (0, 1)
            }
            Design::Importance => {
                if replicates.is_some() {
                    return Err(err("replicates", "only for design = \"grid\""));
                }
                if samples.is_some() {
                    return Err(err(
                        "samples",
                        "not used by design = \"importance\" (its size is [importance] samples)",
                    ));
                }
                // Filled in from [importance] below (an upper bound: FORM + samples).
                (0, 1)
            }
            _ => {
                if replicates.is_some() {
                    return Err(err("replicates", "only for design = \"grid\""));
                }
                (samples.ok_or_else(|| err("samples", "is required"))?, 1)
            }
        };
        let saltelli = saltelli_design(&root, design, samples, &parameters)?;
        let samples = match &saltelli {
            Some(d) => d.base_samples * d.block(),
            None => samples,
        };
        if design == Design::Sobol {
            let dims = parameters
                .iter()
                .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
                .count();
            if dims > sequence::SOBOL_MAX_DIMS {
                return Err(err(
                    "parameter",
                    format!(
                        "sobol supports up to {} random parameters, got {dims}",
                        sequence::SOBOL_MAX_DIMS
                    ),
                ));
            }
        }

        let reliability = match get_table(&root, "", "reliability")? {
            None => None,
            Some(t) => Some(parse_reliability(t)?),
        };
        let design_search = match get_table(&root, "", "design_search")? {
            None => None,
            Some(t) => {
                let pre = "design_search";
                check_keys(t, pre, &["limit_n", "unlimited_container_m"])?;
                let limit_n = match t.get("limit_n") {
                    None => None,
                    Some(toml::Value::String(s)) if s == "tension_limit" => None,
                    Some(v) => Some(positive(
                        as_f64(v, "design_search.limit_n")?,
                        "design_search.limit_n",
                    )?),
                };
                let unlimited = positive(
                    get_f64_or(t, pre, "unlimited_container_m", 10_000.0)?,
                    "design_search.unlimited_container_m",
                )?;
                Some(DesignSearchSpec {
                    limit_n,
                    unlimited_container_m: unlimited,
                })
            }
        };
        let subset = parse_subset(&root, design, &parameters)?;
        let copula = parse_correlation(&root, design, &parameters)?;
        let importance = parse_importance(&root, design, &parameters)?;
        let samples = match (&subset, &importance) {
            (Some(s), _) => s.samples_per_level.saturating_mul(s.max_levels),
            (_, Some(i)) => {
                let dims = parameters
                    .iter()
                    .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
                    .count() as u64;
                i.samples
                    .saturating_add(i.max_form_iterations.saturating_mul(dims + 1))
            }
            _ => samples,
        };
        let report = match get_table(&root, "", "report")? {
            None => ReportSpec::default(),
            Some(t) => {
                check_keys(t, "report", &["heatmap_x", "heatmap_y", "heatmap_metric"])?;
                for key in ["heatmap_x", "heatmap_y"] {
                    if let Some(p) = get_str(t, "report", key)? {
                        if !parameters
                            .iter()
                            .any(|q| q.path == p && matches!(q.kind, ParamKind::Grid(_)))
                        {
                            return Err(err(
                                join("report", key),
                                format!("`{p}` is not a grid axis of this sweep"),
                            ));
                        }
                    }
                }
                ReportSpec {
                    heatmap_x: get_str(t, "report", "heatmap_x")?.map(String::from),
                    heatmap_y: get_str(t, "report", "heatmap_y")?.map(String::from),
                    heatmap_metric: get_str(t, "report", "heatmap_metric")?.map(String::from),
                }
            }
        };

        let analytic = match analytic_fn {
            Some(f) => Some(analytic_base(f, &parameters)?),
            None => None,
        };
        if analytic.is_none() {
            root.insert("base".into(), {
                let mut b = toml::Table::new();
                b.insert("inline".into(), toml::Value::String(base_text.clone()));
                toml::Value::Table(b)
            });
        }
        let resolved_text = toml::to_string(&root).map_err(|e| err("", e.to_string()))?;
        let spec = SweepSpec {
            name,
            design,
            samples,
            replicates,
            seed,
            base_text,
            base_tree,
            parameters,
            solver,
            reliability,
            design_search,
            subset,
            importance,
            copula,
            report,
            resolved_text,
            analytic,
            saltelli,
            sensitivity: None,
        };
        spec.check_report_columns()?;
        let sensitivity = parse_sensitivity(&root, &spec)?;
        let mut spec = spec;
        spec.sensitivity = sensitivity;
        Ok(spec)
    }

    /// The report's settings name results columns: checked when the sweep is read (before
    /// any deployment runs), not only by `report` afterwards.
    fn check_report_columns(&self) -> Result<(), SweepError> {
        let columns = super::columns::Columns::for_spec(self);
        let numeric = |name: &str| {
            columns.index(name).is_some_and(|i| {
                matches!(
                    columns.kinds[i],
                    super::columns::ColKind::F64
                        | super::columns::ColKind::I64
                        | super::columns::ColKind::U64
                )
            }) && name != "sample"
                && name != "seed"
        };
        let check = |field: &str, name: &str| {
            if numeric(name) {
                Ok(())
            } else {
                let metrics: Vec<&str> = columns.names[columns.first_metric..]
                    .iter()
                    .map(String::as_str)
                    .filter(|n| numeric(n))
                    .collect();
                Err(err(
                    field,
                    format!(
                        "`{name}` is not a numeric results column (metrics: {})",
                        metrics.join(", ")
                    ),
                ))
            }
        };
        if let Some(r) = &self.reliability {
            check("reliability.metric", &r.metric)?;
        }
        if let Some(m) = &self.report.heatmap_metric {
            check("report.heatmap_metric", m)?;
        }
        if let Some(s) = &self.subset {
            if super::columns::SUBSET_COLUMNS.contains(&s.metric.as_str()) {
                return Err(err(
                    "subset.metric",
                    format!(
                        "`{}` is a subset bookkeeping column, not a metric",
                        s.metric
                    ),
                ));
            }
            check("subset.metric", &s.metric)?;
        }
        if let Some(s) = &self.importance {
            if super::columns::SUBSET_COLUMNS.contains(&s.metric.as_str()) {
                return Err(err(
                    "importance.metric",
                    format!("`{}` is a bookkeeping column, not a metric", s.metric),
                ));
            }
            check("importance.metric", &s.metric)?;
        }
        Ok(())
    }

    /// Keeps the first `n` rows of the design (`--samples`): the same rows, value for value,
    /// as the first `n` of the full run. A Latin hypercube cannot be cut (its strata depend
    /// on the sample count), so there `n` must be the file's count.
    pub fn with_samples(mut self, n: u64) -> Result<SweepSpec, SweepError> {
        if n == 0 {
            return Err(err("samples", "must be ≥ 1"));
        }
        if self.design == Design::Subset {
            return Err(err(
                "samples",
                "a subset simulation cannot be cut: its levels depend on whole earlier levels (set [subset] samples_per_level)",
            ));
        }
        if self.design == Design::Importance {
            return Err(err(
                "samples",
                "an importance sampling starts with its FORM search, no prefix design (set [importance] samples)",
            ));
        }
        let full = match self.design {
            Design::Grid => self.grid_points() * self.replicates,
            _ => self.samples,
        };
        if n > full {
            let what = match self.design {
                Design::Grid => format!("the grid's {full} points × replicates"),
                _ => format!("the sweep file's samples = {full} (it takes the first N rows)"),
            };
            return Err(err("samples", format!("{n} exceeds {what}")));
        }
        if let Some(d) = &mut self.saltelli {
            // A prefix of whole base samples is the Saltelli design of fewer base samples.
            let block = d.block();
            if !n.is_multiple_of(block) || n / block < 2 {
                return Err(err(
                    "samples",
                    format!(
                        "a saltelli design is cut in whole base samples of {block} rows \
                         (at least 2): {n} rows is not"
                    ),
                ));
            }
            d.base_samples = n / block;
        }
        if self.design == Design::LatinHypercube && n != full {
            return Err(err(
                "samples",
                format!(
                    "a Latin hypercube of {full} samples cannot be cut to {n}: its strata depend \
                     on the count, so its first {n} rows are not a Latin hypercube (set samples = {n} \
                     in the file)"
                ),
            ));
        }
        self.samples = n;
        Ok(self)
    }
}

/// `[subset]`: required by (and only for) design = "subset"; settings checked by
/// [`subset::SubsetSettings::check`] (level_probability, whole chains, NaN, D ≥ 1).
fn parse_subset(
    root: &toml::Table,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<SubsetSpec>, SweepError> {
    let pre = "subset";
    let t = match (get_table(root, "", pre)?, design) {
        (None, Design::Subset) => return Err(err(
            pre,
            "is required by design = \"subset\" ([subset] metric, threshold, samples_per_level)",
        )),
        (None, _) => return Ok(None),
        (Some(_), d) if d != Design::Subset => {
            return Err(err(
                pre,
                format!("only for design = \"subset\" (this sweep is {})", d.name()),
            ))
        }
        (Some(t), _) => t,
    };
    check_keys(
        t,
        pre,
        &[
            "metric",
            "threshold",
            "level_probability",
            "samples_per_level",
            "max_levels",
        ],
    )?;
    let metric = get_str(t, pre, "metric")?
        .ok_or_else(|| err("subset.metric", "is required"))?
        .to_string();
    // TOML's `nan` is refused here as not finite, like every other number.
    let threshold = get_f64(t, pre, "threshold")?;
    let level_probability = get_f64_or(t, pre, "level_probability", 0.1)?;
    let samples_per_level = get_count(t, pre, "samples_per_level")?
        .ok_or_else(|| err("subset.samples_per_level", "is required"))?;
    let max_levels = get_count(t, pre, "max_levels")?.unwrap_or(20);
    let dims = parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .count();
    let settings = subset::SubsetSettings {
        dims,
        samples_per_level: samples_per_level as usize,
        level_probability,
        threshold,
        max_levels: max_levels as usize,
        target_cov: None,
        seed: 0,
    };
    settings.check().map_err(|(field, reason)| {
        let field = if field == "parameter" {
            field.to_string()
        } else {
            join(pre, field)
        };
        err(field, reason)
    })?;
    Ok(Some(SubsetSpec {
        metric,
        threshold,
        level_probability,
        samples_per_level,
        max_levels,
    }))
}

/// `[importance]`: required by (and only for) design = "importance"; settings checked by
/// [`importance::ImportanceSettings::check`].
fn parse_importance(
    root: &toml::Table,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<ImportanceSpec>, SweepError> {
    let pre = "importance";
    let t =
        match (get_table(root, "", pre)?, design) {
            (None, Design::Importance) => return Err(err(
                pre,
                "is required by design = \"importance\" ([importance] metric, threshold, samples)",
            )),
            (None, _) => return Ok(None),
            (Some(_), d) if d != Design::Importance => {
                return Err(err(
                    pre,
                    format!(
                        "only for design = \"importance\" (this sweep is {})",
                        d.name()
                    ),
                ))
            }
            (Some(t), _) => t,
        };
    check_keys(
        t,
        pre,
        &[
            "metric",
            "threshold",
            "samples",
            "max_form_iterations",
            "form_step",
        ],
    )?;
    let metric = get_str(t, pre, "metric")?
        .ok_or_else(|| err("importance.metric", "is required"))?
        .to_string();
    let threshold = get_f64(t, pre, "threshold")?;
    let samples =
        get_count(t, pre, "samples")?.ok_or_else(|| err("importance.samples", "is required"))?;
    let max_form_iterations = get_count(t, pre, "max_form_iterations")?.unwrap_or(20);
    let form_step = get_f64_or(t, pre, "form_step", 0.05)?;
    let dims = parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .count();
    let settings = importance::ImportanceSettings {
        dims,
        threshold,
        samples: samples as usize,
        max_form_iterations: max_form_iterations as usize,
        form_step,
        target_cov: None,
        seed: 0,
    };
    settings.check().map_err(|(field, reason)| {
        let field = if field == "parameter" {
            field.to_string()
        } else {
            join(pre, field)
        };
        err(field, reason)
    })?;
    Ok(Some(ImportanceSpec {
        metric,
        threshold,
        samples,
        max_form_iterations,
        form_step,
    }))
}

fn parse_reliability(t: &toml::Table) -> Result<ReliabilitySpec, SweepError> {
    let pre = "reliability";
    check_keys(t, pre, &["metric", "strength_n", "confidence", "weibull"])?;
    let metric = get_str(t, pre, "metric")?
        .unwrap_or("max_tension_n")
        .to_string();
    let strength_n = match t.get("strength_n") {
        None => Vec::new(),
        Some(toml::Value::Array(a)) => {
            let mut out = Vec::new();
            for (i, v) in a.iter().enumerate() {
                let f = format!("reliability.strength_n.{i}");
                out.push(positive(as_f64(v, &f)?, &f)?);
            }
            out
        }
        Some(v) => vec![positive(
            as_f64(v, "reliability.strength_n")?,
            "reliability.strength_n",
        )?],
    };
    let confidence = get_f64_or(t, pre, "confidence", 0.95)?;
    if !(confidence > 0.0 && confidence < 1.0) {
        return Err(err(
            "reliability.confidence",
            format!("must be in (0, 1), got {confidence}"),
        ));
    }
    let weibull = match get_table(t, pre, "weibull")? {
        None => None,
        Some(w) => {
            let p = "reliability.weibull";
            check_keys(w, p, &["scale_n", "modulus", "reference_length_m"])?;
            Some(WeibullStrength {
                scale_n: positive(get_f64(w, p, "scale_n")?, "reliability.weibull.scale_n")?,
                modulus: positive(get_f64(w, p, "modulus")?, "reliability.weibull.modulus")?,
                reference_length_m: positive(
                    get_f64(w, p, "reference_length_m")?,
                    "reliability.weibull.reference_length_m",
                )?,
            })
        }
    };
    Ok(ReliabilitySpec {
        metric,
        strength_n,
        confidence,
        weibull,
    })
}

/// Parses `[[correlation]]` against the parameters: (copula, the correlated parameters'
/// indices), None without correlations. Both paths must be continuous random parameters of a
/// monte-carlo, latin-hypercube or sobol sweep; |rho| < 1; a pair at most once.
fn parse_correlation(
    root: &toml::Table,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<(Copula, Vec<usize>)>, SweepError> {
    let raw = match root.get("correlation") {
        None => return Ok(None),
        Some(toml::Value::Array(a)) => a,
        Some(_) => {
            return Err(SweepError::spec(
                "correlation",
                "must be an array of tables ([[correlation]])",
            ))
        }
    };
    if !matches!(
        design,
        Design::MonteCarlo | Design::LatinHypercube | Design::Sobol
    ) {
        return Err(SweepError::spec(
            "correlation",
            format!(
                "correlated inputs need design = monte-carlo, latin-hypercube or sobol (this sweep is {})",
                design.name()
            ),
        ));
    }
    let mut used: Vec<usize> = Vec::new();
    let mut pairs: Vec<(usize, usize, f64, usize)> = Vec::new();
    for (k, v) in raw.iter().enumerate() {
        let pre = format!("correlation.{k}");
        let t = v
            .as_table()
            .ok_or_else(|| SweepError::spec(&pre, "must be a table"))?;
        for key in t.keys() {
            if !["a", "b", "rho"].contains(&key.as_str()) {
                return Err(SweepError::spec(
                    format!("{pre}.{key}"),
                    "unknown key (expected one of: a, b, rho)",
                ));
            }
        }
        let mut idx = [0usize; 2];
        for (j, key) in ["a", "b"].iter().enumerate() {
            let field = format!("{pre}.{key}");
            let path = t
                .get(*key)
                .and_then(|v| v.as_str())
                .ok_or_else(|| SweepError::spec(&field, "is required (a parameter path)"))?;
            let i = parameters
                .iter()
                .position(|p| p.path == path)
                .ok_or_else(|| {
                    SweepError::spec(&field, format!("`{path}` is not a parameter of this sweep"))
                })?;
            match &parameters[i].kind {
                ParamKind::Dist(Distribution::Fixed(_)) | ParamKind::Grid(_) => {
                    return Err(SweepError::spec(
                        &field,
                        format!("`{path}` is not random: only random parameters correlate"),
                    ))
                }
                ParamKind::Dist(Distribution::Choice { .. }) => {
                    return Err(SweepError::spec(
                        &field,
                        format!("`{path}` is a choice: the copula needs continuous distributions"),
                    ))
                }
                _ => {}
            }
            idx[j] = i;
        }
        if idx[0] == idx[1] {
            return Err(SweepError::spec(
                format!("{pre}.b"),
                "is the same parameter as a",
            ));
        }
        let rho_field = format!("{pre}.rho");
        let rho = match t.get("rho") {
            Some(toml::Value::Float(x)) => *x,
            Some(toml::Value::Integer(i)) => *i as f64,
            Some(other) => {
                return Err(SweepError::spec(
                    &rho_field,
                    format!("must be a number, got {}", other.type_str()),
                ))
            }
            None => return Err(SweepError::spec(&rho_field, "is required")),
        };
        if rho.is_nan() || rho.abs() >= 1.0 {
            return Err(SweepError::spec(
                &rho_field,
                format!("must be in (−1, 1), got {rho}"),
            ));
        }
        let key = (idx[0].min(idx[1]), idx[0].max(idx[1]));
        if pairs.iter().any(|p| (p.0.min(p.1), p.0.max(p.1)) == key) {
            return Err(SweepError::spec(&pre, "this pair is given twice"));
        }
        for i in idx {
            if !used.contains(&i) {
                used.push(i);
            }
        }
        pairs.push((idx[0], idx[1], rho, k));
    }
    used.sort_unstable();
    let dim = |i: usize| used.iter().position(|&u| u == i).expect("used");
    let by_dim: Vec<Pair> = pairs
        .iter()
        .map(|&(a, b, rho, k)| (dim(a), dim(b), rho, k))
        .collect();
    Ok(Some((Copula::new(used.len(), &by_dim)?, used)))
}
