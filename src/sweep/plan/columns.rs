//! The columns of a sweep's results table, from its spec: the sample, the parameters' applied
//! values, status and reason, then the metrics (the engine's summary, or an analytic base's
//! value), with their types (for Parquet) and how a cell is written.

use super::types::{Distribution, Mode, ParamKind, SweepSpec};
use crate::output::Summary;

/// The type of a results column (for Parquet).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColKind {
    U64,
    I64,
    F64,
    Str,
    /// `true` / `false` in CSV, BOOLEAN in Parquet.
    Bool,
    /// An array parameter: TOML (`[20.0, 0.0, 20.0]`) in CSV, list<double> in Parquet.
    ListF64,
}

/// One cell of a row.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    U64(u64),
    F64(f64),
    OptF64(Option<f64>),
    OptU64(Option<u64>),
    Bool(bool),
    Str(String),
}

trait IntoCell {
    fn cell(&self) -> Cell;
}
impl IntoCell for f64 {
    fn cell(&self) -> Cell {
        Cell::F64(*self)
    }
}
impl IntoCell for String {
    fn cell(&self) -> Cell {
        Cell::Str(self.replace(['\n', '\r'], " "))
    }
}
impl IntoCell for bool {
    fn cell(&self) -> Cell {
        Cell::Bool(*self)
    }
}
impl IntoCell for Option<f64> {
    fn cell(&self) -> Cell {
        Cell::OptF64(*self)
    }
}
impl IntoCell for Option<u64> {
    fn cell(&self) -> Cell {
        Cell::OptU64(*self)
    }
}
impl IntoCell for u32 {
    fn cell(&self) -> Cell {
        Cell::U64(*self as u64)
    }
}
impl IntoCell for u64 {
    fn cell(&self) -> Cell {
        Cell::U64(*self)
    }
}

macro_rules! metrics {
    ($($name:ident : $kind:ident),* $(,)?) => {
        /// The summary metrics of a row, in column order (every `Summary` field but
        /// `status`, `reason` and the wall-clock `wall_s`).
        pub const METRIC_COLUMNS: &[(&str, ColKind)] = &[$((stringify!($name), ColKind::$kind)),*];
        pub(crate) fn metric_cells(s: &Summary) -> Vec<Cell> {
            vec![$(s.$name.cell()),*]
        }
    };
}

metrics! {
    fail_kind: Str,
    fail_t_s: F64,
    max_tension_c_n: F64,
    container_empty_s: F64,
    payout_c_m: F64,
    links_c: U64,
    links_p: U64,
    max_tension_n: F64,
    t_max_tension_s: F64,
    max_tension_link_id: U64,
    max_tension_arc_m: F64,
    min_tension_n: F64,
    t_min_tension_s: F64,
    min_tension_link_id: U64,
    compression: Bool,
    health_note: Str,
    container_emptied: Bool,
    max_tension_before_empty_n: F64,
    max_tension_after_empty_n: F64,
    arrest_impulse_n_s: F64,
    min_clearance_p_m: F64,
    min_clearance_c_m: F64,
    t_max_tension_c_s: F64,
    payout_start_s: F64,
    payout_p_m: F64,
    arrest_energy_loss_j: F64,
    max_tip_drift_m: F64,
    max_rod_drift: F64,
    max_turning_rad: F64,
    max_three_pass_residual: F64,
    n_links_end: U64,
    events: U64,
    t_end_s: F64,
    steps: U64,
    rejected_steps: U64,
    rhs_evals: U64,
    extreme_probe_evals: U64,
    three_pass_solves: U64,
    stable_solves: U64,
    negative_release_speed_steps: U64,
}

/// Summary fields that are not metric columns.
pub const NON_METRIC_FIELDS: &[&str] = &["status", "reason", "wall_s"];

/// The per-deployment Weibull risk of rupture Σ (L_i/L_ref)(T_i/σ₀)^m (with
/// `[reliability.weibull]`); P_f = 1 − exp(−risk).
pub const WEIBULL_RISK_COLUMN: &str = "weibull_risk";

/// The bookkeeping columns of a subset simulation, after the metrics (`estimate::subset`):
/// its level, chain and step, the row whose state the candidate was proposed from (empty on
/// level 0), and the row holding the chain's state after it. (`seed` is the stream of the
/// row's (level, chain).)
pub const SUBSET_COLUMNS: &[&str] = &["level", "chain", "step", "parent", "state"];

/// The columns of a sweep's results, in order.
#[derive(Debug, Clone, PartialEq)]
pub struct Columns {
    pub names: Vec<String>,
    pub kinds: Vec<ColKind>,
    /// Index of the first metric column.
    pub first_metric: usize,
    pub weibull: bool,
    /// An analytic base: the only metric is its value (`y`), not the engine's summary.
    pub analytic: bool,
}

fn value_kind(values: &[toml::Value]) -> ColKind {
    let number = |v: &toml::Value| v.is_integer() || v.is_float();
    if values
        .iter()
        .all(|v| v.as_array().is_some_and(|a| a.iter().all(number)))
    {
        ColKind::ListF64
    } else if values.iter().all(|v| v.is_integer()) {
        ColKind::I64
    } else if values.iter().all(|v| v.is_integer() || v.is_float()) {
        ColKind::F64
    } else {
        ColKind::Str
    }
}

impl Columns {
    pub fn for_spec(spec: &SweepSpec) -> Columns {
        let mut names = vec!["sample".to_string(), "seed".to_string()];
        let mut kinds = vec![ColKind::U64, ColKind::U64];
        for p in &spec.parameters {
            names.push(p.path.clone());
            let base_int = matches!(p.base_value, Some(toml::Value::Integer(_)));
            kinds.push(match (&p.kind, p.mode) {
                (_, Mode::Add | Mode::Scale) if base_int => ColKind::I64,
                (_, Mode::Add | Mode::Scale) => ColKind::F64,
                (ParamKind::Grid(v), _) => value_kind(v),
                (ParamKind::Dist(Distribution::Fixed(v)), _) => value_kind(std::slice::from_ref(v)),
                (ParamKind::Dist(Distribution::Choice { values, .. }), _) => value_kind(values),
                (ParamKind::Dist(_), _) if base_int => ColKind::I64,
                (ParamKind::Dist(_), _) => ColKind::F64,
            });
        }
        names.push("status".into());
        kinds.push(ColKind::Str);
        names.push("reason".into());
        kinds.push(ColKind::Str);
        let first_metric = names.len();
        if spec.analytic.is_some() {
            names.push(super::analytic::VALUE_COLUMN.into());
            kinds.push(ColKind::F64);
            // A subset sweep's bookkeeping follows the metrics here too.
            if spec.design.is_adaptive() {
                for n in SUBSET_COLUMNS {
                    names.push(n.to_string());
                    kinds.push(ColKind::U64);
                }
            }
            return Columns {
                names,
                kinds,
                first_metric,
                weibull: false,
                analytic: true,
            };
        }
        for (n, k) in METRIC_COLUMNS {
            names.push(n.to_string());
            kinds.push(*k);
        }
        let weibull = spec
            .reliability
            .as_ref()
            .is_some_and(|r| r.weibull.is_some());
        if weibull {
            names.push(WEIBULL_RISK_COLUMN.into());
            kinds.push(ColKind::F64);
        }
        if spec.design.is_adaptive() {
            for n in SUBSET_COLUMNS {
                names.push(n.to_string());
                kinds.push(ColKind::U64);
            }
        }
        Columns {
            names,
            kinds,
            first_metric,
            weibull,
            analytic: false,
        }
    }

    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The CSV header line (with its newline).
    pub fn header_line(&self) -> String {
        let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
        w.write_record(&self.names).expect("in-memory write");
        String::from_utf8(w.into_inner().expect("in-memory write")).expect("utf-8")
    }
}

/// Formats a float so that it parses back to the same value (shortest round trip).
pub fn fmt_f64(x: f64) -> String {
    format!("{x:?}")
}

/// Formats a parameter value for its column.
pub fn fmt_value(v: &toml::Value) -> String {
    match v {
        toml::Value::Float(x) => fmt_f64(*x),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::String(s) => s.clone(),
        toml::Value::Boolean(b) => b.to_string(),
        other => other.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metric_columns_cover_the_summary() {
        let v = serde_json::to_value(Summary::default()).unwrap();
        let mut fields: Vec<String> = v
            .as_object()
            .unwrap()
            .keys()
            .filter(|k| !NON_METRIC_FIELDS.contains(&k.as_str()))
            .cloned()
            .collect();
        fields.sort();
        let mut cols: Vec<String> = METRIC_COLUMNS.iter().map(|(n, _)| n.to_string()).collect();
        cols.sort();
        assert_eq!(
            fields, cols,
            "a Summary field is missing from METRIC_COLUMNS (or vice versa)"
        );
    }

    #[test]
    fn floats_round_trip() {
        for x in [0.1, 1.0 / 3.0, 4.0, 1e-300, 6.02e23, -0.0] {
            assert_eq!(fmt_f64(x).parse::<f64>().unwrap().to_bits(), x.to_bits());
        }
    }
}
