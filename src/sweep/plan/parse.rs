//! The sweep file's checks: [`super::file`] reads its types (strict tables, tagged
//! distributions), this turns them into a [`SweepSpec`] checking what the types cannot say —
//! ranges, what each design needs, each parameter's path against the scenario schema. Every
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

use super::file::{
    join, lookup, read, tagged, BaseFile, CorrelationFile, Count, DesignSearchFile,
    DistributionFile, ImportanceFile, Indexed, Number, ParameterHead, RangeFile, ReliabilityFile,
    ReportFile, SensitivityFile, SubsetFile, SweepFile,
};
use super::types::{
    apply_value, Design, DesignSearchSpec, Distribution, ImportanceSpec, Mode, ParamKind,
    Parameter, ReliabilitySpec, ReportSpec, SaltelliSpec, SensitivitySpec, SubsetSpec, SweepSpec,
    DEFAULT_SENSITIVITY_METRICS,
};
use crate::scenario::overrides::adapt_wind;
use crate::scenario::Scenario;
use crate::sweep::error::SweepError;
use crate::sweep::estimate::reliability::WeibullStrength;
use crate::sweep::estimate::{importance, sensitivity, subset};
use crate::sweep::random::copula::{Copula, Pair};
use crate::sweep::random::sequence;
use std::path::Path;

fn err(field: impl Into<String>, reason: impl Into<String>) -> SweepError {
    SweepError::spec(field, reason)
}

fn positive(x: Number, field: &str) -> Result<f64, SweepError> {
    match x.0 {
        x if x > 0.0 => Ok(x),
        x => Err(err(field, format!("must be > 0, got {x}"))),
    }
}

/// A confidence level, in (0, 1) (default 0.95).
fn confidence(x: Option<Number>, field: &str) -> Result<f64, SweepError> {
    match x.map_or(0.95, |x| x.0) {
        c if c > 0.0 && c < 1.0 => Ok(c),
        c => Err(err(field, format!("must be in (0, 1), got {c}"))),
    }
}

/// The random parameters (the dimensions of a sampling design; `fixed` ones are not).
fn random_dims(parameters: &[Parameter]) -> usize {
    parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .count()
}

/// A grid axis's values: as written (an array), or a range's (a [`RangeFile`]).
fn grid_values(grid: toml::Value, field: &str) -> Result<Vec<toml::Value>, SweepError> {
    let values = match grid {
        toml::Value::Array(v) => v,
        toml::Value::Table(t) => {
            let r: RangeFile = read(toml::Value::Table(t), field)?;
            let (start, stop) = (r.start.0, r.stop.0);
            match (r.num, r.step) {
                (Some(_), Some(_)) => {
                    return Err(err(
                        join(field, "step"),
                        "give either num or step, not both",
                    ))
                }
                (Some(Count(1)), None) => vec![toml::Value::Float(start)],
                (Some(Count(num)), None) => (0..num)
                    .map(|i| {
                        let x = start + (stop - start) * i as f64 / (num - 1) as f64;
                        toml::Value::Float(if i == num - 1 { stop } else { x })
                    })
                    .collect(),
                (None, Some(step)) => {
                    let step = positive(step, &join(field, "step"))?;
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

/// A distribution's values checked: ranges not empty, spreads and weights positive.
fn distribution(d: DistributionFile, prefix: &str) -> Result<Distribution, SweepError> {
    let at = |key: &str| join(prefix, key);
    Ok(match d {
        DistributionFile::Fixed { value } => Distribution::Fixed(value),
        DistributionFile::Uniform { min, max } => {
            let (min, max) = (min.0, max.0);
            if max <= min {
                return Err(err(
                    at("max"),
                    format!("must be > min (empty range [{min}, {max}])"),
                ));
            }
            Distribution::Uniform { min, max }
        }
        DistributionFile::Normal { mean, std } => Distribution::Normal {
            mean: mean.0,
            std: positive(std, &at("std"))?,
        },
        DistributionFile::Lognormal { mu, sigma, median } => {
            let mu = match (mu, median) {
                (Some(_), Some(_)) => {
                    return Err(err(at("median"), "give either mu or median, not both"))
                }
                (Some(mu), None) => mu.0,
                (None, Some(median)) => positive(median, &at("median"))?.ln(),
                (None, None) => return Err(err(at("mu"), "is required (or median)")),
            };
            Distribution::LogNormal {
                mu,
                sigma: positive(sigma, &at("sigma"))?,
            }
        }
        DistributionFile::Weibull {
            scale,
            shape,
            location,
        } => Distribution::Weibull {
            scale: positive(scale, &at("scale"))?,
            shape: positive(shape, &at("shape"))?,
            location: location.map_or(0.0, |l| l.0),
        },
        DistributionFile::Choice { values, weights } => {
            if values.is_empty() {
                return Err(err(at("values"), "is empty"));
            }
            let weights = match weights {
                None => vec![1.0; values.len()],
                Some(Indexed(w)) if w.len() != values.len() => {
                    return Err(err(
                        at("weights"),
                        format!("has {} entries but values has {}", w.len(), values.len()),
                    ))
                }
                Some(Indexed(w)) => {
                    if let Some(i) = w.iter().position(|x| x.0 < 0.0) {
                        return Err(err(
                            at(&format!("weights.{i}")),
                            format!("must be ≥ 0, got {}", w[i].0),
                        ));
                    }
                    if w.iter().map(|x| x.0).sum::<f64>() <= 0.0 {
                        return Err(err(at("weights"), "must not all be 0"));
                    }
                    w.iter().map(|x| x.0).collect()
                }
            };
            let cum_weights = weights
                .iter()
                .scan(0.0, |acc, w| {
                    *acc += w;
                    Some(*acc)
                })
                .collect();
            Distribution::Choice {
                values,
                cum_weights,
            }
        }
    })
}

/// One `[[parameter]]`: its path and mode ([`ParameterHead`]) beside either a `grid` or a
/// `distribution` and that distribution's keys ([`DistributionFile`], tagged by the key).
fn parameter(value: toml::Value, prefix: &str) -> Result<(String, ParamKind, Mode), SweepError> {
    let toml::Value::Table(mut rest) = value else {
        return Err(err(prefix, "must be a table ([[parameter]])"));
    };
    let head: toml::Table = ["path", "mode"]
        .into_iter()
        .filter_map(|k| Some((k.to_string(), rest.remove(k)?)))
        .collect();
    let ParameterHead { path, mode } = read(toml::Value::Table(head), prefix)?;
    if path.is_empty() || path.split('.').any(|s| s.is_empty()) {
        return Err(err(
            join(prefix, "path"),
            format!("`{path}` is not a dotted path"),
        ));
    }
    let kind = match (rest.remove("grid"), rest.remove("distribution")) {
        (Some(_), Some(_)) => {
            return Err(err(
                join(prefix, "grid"),
                "give either grid or distribution, not both",
            ))
        }
        (Some(grid), None) => {
            if let Some(key) = rest.keys().next() {
                return Err(err(
                    join(prefix, key),
                    "unknown key (expected one of: path, grid, mode)",
                ));
            }
            let field = join(prefix, "grid");
            ParamKind::Grid(grid_values(grid, &field)?)
        }
        (None, Some(toml::Value::String(name))) => {
            let shared = ["path", "distribution", "mode"];
            let d = tagged(&name, rest, prefix, "distribution", "distribution", &shared)?;
            ParamKind::Dist(distribution(d, prefix)?)
        }
        (None, Some(other)) => {
            return Err(err(
                join(prefix, "distribution"),
                format!("must be a string, got {}", other.type_str()),
            ))
        }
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
    second_order: Option<bool>,
    design: Design,
    samples: u64,
    parameters: &[Parameter],
) -> Result<Option<SaltelliSpec>, SweepError> {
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
    let dims = random_dims(parameters);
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
fn sensitivity_spec(
    table: Option<toml::Value>,
    spec: &SweepSpec,
) -> Result<Option<SensitivitySpec>, SweepError> {
    if spec.saltelli.is_none() {
        return match table {
            Some(_) => Err(err("sensitivity", "only for design = \"saltelli\"")),
            None => Ok(None),
        };
    }
    let table = table.unwrap_or(toml::Value::Table(toml::Table::new()));
    let file: SensitivityFile = read(table, "sensitivity")?;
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
    let metrics = match file.metrics {
        None if spec.analytic.is_some() => vec![super::analytic::VALUE_COLUMN.to_string()],
        None => DEFAULT_SENSITIVITY_METRICS
            .iter()
            .map(|m| m.to_string())
            .collect(),
        Some(Indexed(names)) if names.is_empty() => {
            return Err(err(
                "sensitivity.metrics",
                "must be a non-empty array of column names",
            ))
        }
        Some(Indexed(names)) => {
            if let Some(i) = names.iter().position(|n| !usable(n)) {
                let usable: Vec<&str> = columns.names[columns.first_metric..]
                    .iter()
                    .map(String::as_str)
                    .filter(|n| usable(n))
                    .collect();
                return Err(err(
                    format!("sensitivity.metrics.{i}"),
                    format!(
                        "`{}` is not a numeric or boolean results column (metrics: {})",
                        names[i],
                        usable.join(", ")
                    ),
                ));
            }
            names
        }
    };
    let resamples = match file.resamples {
        None => 1000,
        Some(Count(n)) if n > 100_000 => {
            return Err(err(
                "sensitivity.resamples",
                format!("must be ≤ 100000, got {n}"),
            ))
        }
        Some(Count(n)) => n as usize,
    };
    Ok(Some(SensitivitySpec {
        metrics,
        resamples,
        confidence: confidence(file.confidence, "sensitivity.confidence")?,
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

/// `[base]`, by its `kind`: a scenario's text and tree, or an analytic function.
enum Base {
    Scenario { text: String, tree: toml::Value },
    Analytic(super::analytic::AnalyticFn),
}

fn base(mut table: toml::Table, dir: &Path) -> Result<Base, SweepError> {
    let kind = match table.remove("kind") {
        None => "scenario".to_string(),
        Some(toml::Value::String(s)) => s,
        Some(other) => {
            return Err(err(
                "base.kind",
                format!("must be a string, got {}", other.type_str()),
            ))
        }
    };
    let (path, inline) = match tagged(&kind, table, "base", "kind", "base kind", &["kind"])? {
        BaseFile::Analytic(t) => return Ok(Base::Analytic(super::analytic::AnalyticFn::read(t)?)),
        BaseFile::Scenario { path, inline } => (path, inline),
    };
    let text = match (path, inline) {
        (Some(_), Some(_)) => {
            return Err(err("base.inline", "give either path or inline, not both"))
        }
        (Some(p), None) => {
            let full = dir.join(p);
            std::fs::read_to_string(&full)
                .map_err(|e| err("base.path", format!("cannot read {}: {e}", full.display())))?
        }
        (None, Some(t)) => t,
        (None, None) => return Err(err("base", "give path or inline")),
    };
    Scenario::from_toml_str(&text).map_err(|e| {
        err(
            join("base", &e.field),
            format!("base scenario: {}", e.reason),
        )
    })?;
    let tree: toml::Value = toml::from_str(&text).map_err(|e| err("base", e.to_string()))?;
    Ok(Base::Scenario { text, tree })
}

/// A parameter's path checked against the scenario schema: a representative value applied
/// to the base tree, and the tree deserialised.
fn check_against_schema(
    p: &Parameter,
    base_tree: &toml::Value,
    prefix: &str,
) -> Result<(), SweepError> {
    let rep = match &p.kind {
        ParamKind::Grid(v) => v[0].clone(),
        ParamKind::Dist(d) => d.representative(),
    };
    let mut tree = base_tree.clone();
    apply_value(&mut tree, p, &rep).map_err(|e| err(join(prefix, "path"), e))?;
    let text = toml::to_string(&tree).map_err(|e| err(join(prefix, "path"), e.to_string()))?;
    let Err(e) = toml::from_str::<Scenario>(&text) else {
        return Ok(());
    };
    let msg = e.message().trim().to_string();
    // A path the schema lacks is the path's fault; a value of the wrong type (the path
    // exists) is the value's: name the key that holds it.
    let unknown = msg.starts_with("unknown field") || msg.starts_with("unknown variant");
    let field = match &p.kind {
        _ if unknown => "path",
        ParamKind::Grid(_) => "grid",
        ParamKind::Dist(Distribution::Fixed(_)) => "value",
        ParamKind::Dist(Distribution::Choice { .. }) => "values",
        ParamKind::Dist(_) => "distribution",
    };
    let reason = if unknown {
        format!("`{}` does not fit the scenario schema: {msg}", p.path)
    } else {
        format!("the value `{rep}` does not fit `{}`: {msg}", p.path)
    };
    Err(err(join(prefix, field), reason))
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
        let file: SweepFile = read(toml::Value::Table(root.clone()), "")?;
        let design = file.design;
        let seed = match file.seed {
            None => 0,
            Some(i) if i >= 0 => i as u64,
            Some(i) => {
                return Err(err(
                    "seed",
                    format!("must be a non-negative integer, got {i}"),
                ))
            }
        };
        let base_table = file.base.ok_or_else(|| {
            err(
                "base",
                "is required ([base] path = \"…\" or inline = \"…\")",
            )
        })?;
        let (base_text, mut base_tree, analytic_fn) = match base(base_table, dir)? {
            Base::Scenario { text, tree } => (text, tree, None),
            Base::Analytic(f) => (
                String::new(),
                toml::Value::Table(toml::Table::new()),
                Some(f),
            ),
        };

        // Parameters.
        let mut parsed: Vec<(String, ParamKind, Mode, String)> = Vec::new();
        for (i, v) in file.parameter.into_iter().enumerate() {
            let prefix = format!("parameter.{i}");
            let (path, kind, mode) = parameter(v, &prefix)?;
            if parsed.iter().any(|(p, ..)| *p == path) {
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
            } else {
                check_against_schema(&p, &base_tree, &prefix)?;
            }
            parameters.push(p);
        }

        let samples = file.samples.map(|c| c.0);
        let replicates = file.replicates.map(|c| c.0);
        if replicates.is_some() && design != Design::Grid {
            return Err(err("replicates", "only for design = \"grid\""));
        }
        let (samples, replicates) = match design {
            Design::Grid => {
                let grid_points: u64 = parameters
                    .iter()
                    .filter_map(|p| match &p.kind {
                        ParamKind::Grid(v) => Some(v.len() as u64),
                        _ => None,
                    })
                    .product();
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
            // Filled in from [subset] or [importance] below (an upper bound).
            Design::Subset | Design::Importance if samples.is_some() => {
                let size = match design {
                    Design::Subset => "[subset] samples_per_level per level",
                    _ => "[importance] samples",
                };
                return Err(err(
                    "samples",
                    format!(
                        "not used by design = \"{}\" (its size is {size})",
                        design.name()
                    ),
                ));
            }
            Design::Subset | Design::Importance => (0, 1),
            _ => (samples.ok_or_else(|| err("samples", "is required"))?, 1),
        };
        let saltelli = saltelli_design(file.second_order, design, samples, &parameters)?;
        let samples = match &saltelli {
            Some(d) => d.base_samples * d.block(),
            None => samples,
        };
        if design == Design::Sobol && random_dims(&parameters) > sequence::SOBOL_MAX_DIMS {
            return Err(err(
                "parameter",
                format!(
                    "sobol supports up to {} random parameters, got {}",
                    sequence::SOBOL_MAX_DIMS,
                    random_dims(&parameters)
                ),
            ));
        }

        let reliability = file.reliability.map(reliability_spec).transpose()?;
        let design_search = file.design_search.map(design_search_spec).transpose()?;
        let subset = subset_spec(file.subset, design, &parameters)?;
        let copula = correlation(file.correlation, design, &parameters)?;
        let importance = importance_spec(file.importance, design, &parameters)?;
        let samples = match (&subset, &importance) {
            (Some(s), _) => s.samples_per_level.saturating_mul(s.max_levels),
            (_, Some(i)) => i.samples.saturating_add(
                i.max_form_iterations
                    .saturating_mul(random_dims(&parameters) as u64 + 1),
            ),
            _ => samples,
        };
        let report = match file.report {
            None => ReportSpec::default(),
            Some(ReportFile {
                heatmap_x,
                heatmap_y,
                heatmap_metric,
            }) => {
                for (key, axis) in [("heatmap_x", &heatmap_x), ("heatmap_y", &heatmap_y)] {
                    if let Some(p) = axis {
                        if !parameters
                            .iter()
                            .any(|q| q.path == *p && matches!(q.kind, ParamKind::Grid(_)))
                        {
                            return Err(err(
                                join("report", key),
                                format!("`{p}` is not a grid axis of this sweep"),
                            ));
                        }
                    }
                }
                ReportSpec {
                    heatmap_x,
                    heatmap_y,
                    heatmap_metric,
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
        let mut spec = SweepSpec {
            name: file.name,
            design,
            samples,
            replicates,
            seed,
            base_text,
            base_tree,
            parameters,
            solver: file.solver,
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
        spec.sensitivity = sensitivity_spec(file.sensitivity, &spec)?;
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

/// `[subset]` or `[importance]`: required by (and only for) its design, then read.
fn only_for<T: serde::de::DeserializeOwned>(
    table: Option<toml::Value>,
    name: &str,
    design: Design,
    keys: &str,
) -> Result<Option<T>, SweepError> {
    match table {
        None if design.name() == name => Err(err(
            name,
            format!("is required by design = \"{name}\" ([{name}] {keys})"),
        )),
        Some(_) if design.name() != name => Err(err(
            name,
            format!(
                "only for design = \"{name}\" (this sweep is {})",
                design.name()
            ),
        )),
        None => Ok(None),
        Some(t) => read(t, name).map(Some),
    }
}

/// A settings check's (field, reason) as an error of the table `pre` (`parameter` stays).
fn settings_error(pre: &str) -> impl Fn((&str, String)) -> SweepError + '_ {
    move |(field, reason)| match field {
        "parameter" => err(field, reason),
        _ => err(join(pre, field), reason),
    }
}

/// `[subset]`; settings checked by [`subset::SubsetSettings::check`] (level_probability,
/// whole chains, NaN, D ≥ 1).
fn subset_spec(
    file: Option<toml::Value>,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<SubsetSpec>, SweepError> {
    let keys = "metric, threshold, samples_per_level";
    let Some(f) = only_for::<SubsetFile>(file, "subset", design, keys)? else {
        return Ok(None);
    };
    let spec = SubsetSpec {
        metric: f.metric,
        threshold: f.threshold.0,
        level_probability: f.level_probability.map_or(0.1, |p| p.0),
        samples_per_level: f.samples_per_level.0,
        max_levels: f.max_levels.map_or(20, |c| c.0),
    };
    subset::SubsetSettings {
        dims: random_dims(parameters),
        samples_per_level: spec.samples_per_level as usize,
        level_probability: spec.level_probability,
        threshold: spec.threshold,
        max_levels: spec.max_levels as usize,
        target_cov: None,
        seed: 0,
    }
    .check()
    .map_err(settings_error("subset"))?;
    Ok(Some(spec))
}

/// `[importance]`; settings checked by [`importance::ImportanceSettings::check`].
fn importance_spec(
    file: Option<toml::Value>,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<ImportanceSpec>, SweepError> {
    let keys = "metric, threshold, samples";
    let Some(f) = only_for::<ImportanceFile>(file, "importance", design, keys)? else {
        return Ok(None);
    };
    let spec = ImportanceSpec {
        metric: f.metric,
        threshold: f.threshold.0,
        samples: f.samples.0,
        max_form_iterations: f.max_form_iterations.map_or(20, |c| c.0),
        form_step: f.form_step.map_or(0.05, |s| s.0),
    };
    importance::ImportanceSettings {
        dims: random_dims(parameters),
        threshold: spec.threshold,
        samples: spec.samples as usize,
        max_form_iterations: spec.max_form_iterations as usize,
        form_step: spec.form_step,
        target_cov: None,
        seed: 0,
    }
    .check()
    .map_err(settings_error("importance"))?;
    Ok(Some(spec))
}

fn reliability_spec(f: ReliabilityFile) -> Result<ReliabilitySpec, SweepError> {
    let strength_n = match f.strength_n.0.as_slice() {
        [one] => vec![positive(*one, "reliability.strength_n")?],
        list => list
            .iter()
            .enumerate()
            .map(|(i, x)| positive(*x, &format!("reliability.strength_n.{i}")))
            .collect::<Result<_, _>>()?,
    };
    let weibull = match f.weibull {
        None => None,
        Some(w) => Some(WeibullStrength {
            scale_n: positive(w.scale_n, "reliability.weibull.scale_n")?,
            modulus: positive(w.modulus, "reliability.weibull.modulus")?,
            reference_length_m: positive(
                w.reference_length_m,
                "reliability.weibull.reference_length_m",
            )?,
        }),
    };
    Ok(ReliabilitySpec {
        metric: f.metric.unwrap_or_else(|| "max_tension_n".to_string()),
        strength_n,
        confidence: confidence(f.confidence, "reliability.confidence")?,
        weibull,
    })
}

fn design_search_spec(f: DesignSearchFile) -> Result<DesignSearchSpec, SweepError> {
    let limit_n = match f.limit_n.and_then(|l| l.0) {
        None => None,
        Some(x) => Some(positive(Number(x), "design_search.limit_n")?),
    };
    let unlimited = f.unlimited_container_m.unwrap_or(Number(10_000.0));
    Ok(DesignSearchSpec {
        limit_n,
        unlimited_container_m: positive(unlimited, "design_search.unlimited_container_m")?,
    })
}

/// `[[correlation]]` against the parameters: (copula, the correlated parameters' indices),
/// None without correlations. Both paths must be continuous random parameters of a
/// monte-carlo, latin-hypercube or sobol sweep; |rho| < 1; a pair at most once.
fn correlation(
    raw: Vec<toml::Value>,
    design: Design,
    parameters: &[Parameter],
) -> Result<Option<(Copula, Vec<usize>)>, SweepError> {
    if raw.is_empty() {
        return Ok(None);
    }
    if !matches!(
        design,
        Design::MonteCarlo | Design::LatinHypercube | Design::Sobol
    ) {
        return Err(err(
            "correlation",
            format!(
                "correlated inputs need design = monte-carlo, latin-hypercube or sobol (this sweep is {})",
                design.name()
            ),
        ));
    }
    let mut used: Vec<usize> = Vec::new();
    let mut pairs: Vec<(usize, usize, f64, usize)> = Vec::new();
    for (k, v) in raw.into_iter().enumerate() {
        let pre = format!("correlation.{k}");
        let c: CorrelationFile = read(v, &pre)?;
        let mut idx = [0usize; 2];
        for (j, (key, path)) in [("a", &c.a), ("b", &c.b)].into_iter().enumerate() {
            let field = join(&pre, key);
            let i = parameters
                .iter()
                .position(|p| p.path == *path)
                .ok_or_else(|| err(&field, format!("`{path}` is not a parameter of this sweep")))?;
            match &parameters[i].kind {
                ParamKind::Dist(Distribution::Fixed(_)) | ParamKind::Grid(_) => {
                    return Err(err(
                        &field,
                        format!("`{path}` is not random: only random parameters correlate"),
                    ))
                }
                ParamKind::Dist(Distribution::Choice { .. }) => {
                    return Err(err(
                        &field,
                        format!("`{path}` is a choice: the copula needs continuous distributions"),
                    ))
                }
                _ => {}
            }
            idx[j] = i;
        }
        if idx[0] == idx[1] {
            return Err(err(join(&pre, "b"), "is the same parameter as a"));
        }
        let rho = c.rho.0;
        if rho.abs() >= 1.0 {
            return Err(err(
                join(&pre, "rho"),
                format!("must be in (−1, 1), got {rho}"),
            ));
        }
        let key = (idx[0].min(idx[1]), idx[0].max(idx[1]));
        if pairs.iter().any(|p| (p.0.min(p.1), p.0.max(p.1)) == key) {
            return Err(err(&pre, "this pair is given twice"));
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
