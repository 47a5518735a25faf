//! The sweep file as written: serde types, every table strict (`deny_unknown_fields`), the
//! distributions and the base tagged by a key of their own table. What the types cannot say
//! (ranges, what a design needs, paths against the scenario schema) `super::parse` checks
//! after them. Every error names its dotted field path (`parameter.2.std`) and the reason, as
//! the scenario loader's do (`crate::scenario::load`).

use super::types::{Design, Mode};
use crate::scenario::SolverChoice;
use crate::sweep::error::SweepError;
use serde::de::{self, DeserializeOwned, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::fmt;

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
    /// Each a [`ParameterHead`] beside a [`DistributionFile`] or a `grid` ([`GridFile`]).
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

/// A grid axis: its values, or a range.
#[derive(Debug)]
pub enum GridFile {
    Values(Vec<toml::Value>),
    Range(RangeFile),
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
    /// One strength or a list.
    #[serde(default, deserialize_with = "one_or_more")]
    pub strength_n: Vec<Number>,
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

/// `limit_n`: a number, or `"tension_limit"` (each scenario's T̄: `None`).
#[derive(Debug)]
pub struct LimitN(pub Option<f64>);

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
#[derive(Debug, Clone, PartialEq)]
pub struct Indexed<T>(pub Vec<T>);

/// A finite number, written as an integer or a float (TOML's `nan` and `inf` are refused).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Number(pub f64);

/// A positive integer (a count).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Count(pub u64);

/// The visitor methods of the TOML types a visitor does not take: each refuses with
/// "`$want`, got <the TOML type>" (serde's own words would be "invalid type: …, expected …").
macro_rules! refuse_other_toml_types {
    ($want:literal; $($method:ident($arg:ty) $kind:literal),*; $($container:ident($access:ident) $ckind:literal),*) => {
        $(fn $method<E: de::Error>(self, _: $arg) -> Result<Self::Value, E> {
            Err(E::custom(concat!($want, ", got ", $kind)))
        })*
        $(fn $container<A: $access<'de>>(self, _: A) -> Result<Self::Value, A::Error> {
            Err(de::Error::custom(concat!($want, ", got ", $ckind)))
        })*
    };
}

impl<'de> Deserialize<'de> for Number {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Number;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number")
            }
            fn visit_i64<E: de::Error>(self, i: i64) -> Result<Number, E> {
                Ok(Number(i as f64))
            }
            fn visit_u64<E: de::Error>(self, i: u64) -> Result<Number, E> {
                Ok(Number(i as f64))
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<Number, E> {
                if x.is_finite() {
                    Ok(Number(x))
                } else {
                    Err(E::custom(format!("must be finite, got {x}")))
                }
            }
            refuse_other_toml_types!("must be a number";
                visit_bool(bool) "boolean", visit_str(&str) "string";
                visit_seq(SeqAccess) "array", visit_map(MapAccess) "table");
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for Count {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = Count;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a positive integer")
            }
            fn visit_i64<E: de::Error>(self, i: i64) -> Result<Count, E> {
                match u64::try_from(i) {
                    Ok(n) if n >= 1 => Ok(Count(n)),
                    _ => Err(E::custom(format!("must be a positive integer, got {i}"))),
                }
            }
            fn visit_u64<E: de::Error>(self, n: u64) -> Result<Count, E> {
                match n {
                    0 => Err(E::custom("must be a positive integer, got 0")),
                    n => Ok(Count(n)),
                }
            }
            refuse_other_toml_types!("must be a positive integer";
                visit_bool(bool) "boolean", visit_str(&str) "string", visit_f64(f64) "float";
                visit_seq(SeqAccess) "array", visit_map(MapAccess) "table");
        }
        d.deserialize_any(V)
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Indexed<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: DeserializeOwned> Visitor<'de> for V<T> {
            type Value = Indexed<T>;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a sequence")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<Indexed<T>, A::Error> {
                let mut out = Vec::new();
                while let Some(v) = a.next_element::<toml::Value>()? {
                    let item = T::deserialize(v).map_err(|e| {
                        de::Error::custom(format!("[{}] {}", out.len(), e.message().trim()))
                    })?;
                    out.push(item);
                }
                Ok(Indexed(out))
            }
        }
        d.deserialize_seq(V(std::marker::PhantomData))
    }
}

impl<'de> Deserialize<'de> for GridFile {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = GridFile;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("an array of values or { start, stop, num|step }")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<GridFile, A::Error> {
                Vec::deserialize(de::value::SeqAccessDeserializer::new(a)).map(GridFile::Values)
            }
            fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<GridFile, A::Error> {
                RangeFile::deserialize(de::value::MapAccessDeserializer::new(a))
                    .map(GridFile::Range)
            }
            fn visit_i64<E: de::Error>(self, _: i64) -> Result<GridFile, E> {
                Err(not_a_grid("integer"))
            }
            fn visit_f64<E: de::Error>(self, _: f64) -> Result<GridFile, E> {
                Err(not_a_grid("float"))
            }
            fn visit_bool<E: de::Error>(self, _: bool) -> Result<GridFile, E> {
                Err(not_a_grid("boolean"))
            }
            fn visit_str<E: de::Error>(self, _: &str) -> Result<GridFile, E> {
                Err(not_a_grid("string"))
            }
        }
        fn not_a_grid<E: de::Error>(kind: &str) -> E {
            E::custom(format!(
                "must be an array of values or {{ start, stop, num|step }}, got {kind}"
            ))
        }
        d.deserialize_any(V)
    }
}

impl<'de> Deserialize<'de> for LimitN {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = LimitN;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or \"tension_limit\"")
            }
            fn visit_str<E: de::Error>(self, s: &str) -> Result<LimitN, E> {
                match s {
                    "tension_limit" => Ok(LimitN(None)),
                    _ => Err(E::custom(format!(
                        "must be a number or \"tension_limit\", got `{s}`"
                    ))),
                }
            }
            fn visit_i64<E: de::Error>(self, i: i64) -> Result<LimitN, E> {
                self.visit_f64(i as f64)
            }
            fn visit_f64<E: de::Error>(self, x: f64) -> Result<LimitN, E> {
                Number::deserialize(de::value::F64Deserializer::<E>::new(x))
                    .map(|n| LimitN(Some(n.0)))
            }
        }
        d.deserialize_any(V)
    }
}

/// A number or an array of numbers, as an array.
fn one_or_more<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<Number>, D::Error> {
    struct V;
    impl<'de> Visitor<'de> for V {
        type Value = Vec<Number>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("a number or an array of numbers")
        }
        fn visit_seq<A: SeqAccess<'de>>(self, a: A) -> Result<Vec<Number>, A::Error> {
            Indexed::deserialize(de::value::SeqAccessDeserializer::new(a)).map(|l| l.0)
        }
        fn visit_i64<E: de::Error>(self, i: i64) -> Result<Vec<Number>, E> {
            Ok(vec![Number(i as f64)])
        }
        fn visit_f64<E: de::Error>(self, x: f64) -> Result<Vec<Number>, E> {
            Number::deserialize(de::value::F64Deserializer::<E>::new(x)).map(|n| vec![n])
        }
        refuse_other_toml_types!("must be a number or an array of numbers";
            visit_bool(bool) "boolean", visit_str(&str) "string";
            visit_map(MapAccess) "table");
    }
    d.deserialize_any(V)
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
    let found = super::parse::lookup(value, &path).filter(|_| !path.is_empty());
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
