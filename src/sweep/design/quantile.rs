//! Design under uncertainty: over the replicates of one design case (its random parameters
//! drawn anew each time), the container needed at quantiles of the random inputs, with a
//! distribution-free order-statistic interval, and the smallest container whose probability
//! of emptying stays below P at a confidence (an upper Clopper–Pearson bound).
//!
//! Both use only that the replicates are independent draws of the needed container X:
//! - the q-quantile ξ_q lies in [X_(l), X_(u)] with probability Σ_{i=l}^{u−1} C(n,i) qⁱ(1−q)ⁿ⁻ⁱ
//!   (the number of replicates below ξ_q is Binomial(n, q)), whatever X's distribution;
//! - a container c = X_(n−k) is exceeded by k of the n replicates; P(X > c) ≤ U, the one-sided
//!   upper Clopper–Pearson bound of k in n, at the confidence. The smallest such container
//!   takes the largest k whose bound is ≤ P.

use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::uq_math::binom_cdf;
pub use crate::sweep::estimate::uq_math::clopper_pearson_upper;
use crate::sweep::plan;
use serde::Serialize;

/// The 1-based ranks (l, u) of the order statistics bounding the q-quantile of n draws with
/// coverage ≥ `confidence` (equal tails), or None where n is too small for that coverage.
pub fn order_stat_ranks(n: usize, q: f64, confidence: f64) -> Option<(usize, usize)> {
    if n == 0 {
        return None;
    }
    let cdf = |k: u64| binom_cdf(k, n as u64, q);
    let tail = (1.0 - confidence) / 2.0;
    // P(X_(l) > ξ_q) = P(B ≤ l − 1) ≤ tail: the largest such l ≥ 1.
    let mut l = 0;
    for i in 1..=n {
        if cdf(i as u64 - 1) <= tail {
            l = i;
        } else {
            break;
        }
    }
    // P(X_(u) < ξ_q) = P(B ≥ u) = 1 − P(B ≤ u − 1) ≤ tail: the smallest such u ≤ n.
    let u = (1..=n).find(|&i| 1.0 - cdf(i as u64 - 1) <= tail)?;
    (l >= 1).then_some((l, u))
}

/// The container needed at one quantile of the random inputs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct QuantileRow {
    pub quantile: f64,
    /// The empirical quantile X_(⌈qn⌉), m.
    pub container_m: f64,
    /// The order-statistic interval (None: too few replicates for the confidence), m.
    pub low_m: Option<f64>,
    pub high_m: Option<f64>,
}

/// The quantile rows of sorted draws `x` (ascending).
pub fn quantile_rows(x: &[f64], quantiles: &[f64], confidence: f64) -> Vec<QuantileRow> {
    let n = x.len();
    quantiles
        .iter()
        .map(|&q| {
            let k = ((q * n as f64).ceil() as usize).clamp(1, n);
            let ranks = order_stat_ranks(n, q, confidence);
            QuantileRow {
                quantile: q,
                container_m: x[k - 1],
                low_m: ranks.map(|(l, _)| x[l - 1]),
                high_m: ranks.map(|(_, u)| x[u - 1]),
            }
        })
        .collect()
}

/// The smallest container among the sorted draws `x` (payout needed with an unlimited
/// container) with P(needed > container) ≤ `p_max` at `confidence`, and the bound it has; None
/// where even the largest draw's bound, 1 − (1 − confidence)^(1/n), exceeds `p_max`.
pub fn min_container_for_p_empty(x: &[f64], p_max: f64, confidence: f64) -> Option<(f64, f64)> {
    let n = x.len();
    let mut best = None;
    for k in 0..n {
        // c = X_(n−k): k draws exceed it unless ties at c, which only lower the count.
        let c = x[n - 1 - k];
        let exceed = x.iter().filter(|&&v| v > c).count();
        let u = clopper_pearson_upper(exceed as u64, n as u64, confidence);
        if u <= p_max {
            best = Some((c, u));
        } else {
            break;
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranks_cover_the_quantile_as_the_binomial_says() {
        // The coverage of (l, u) is P(l ≤ B < u) ≥ confidence, by construction; check it.
        for (n, q) in [(100, 0.5), (200, 0.9), (1000, 0.99)] {
            let (l, u) = order_stat_ranks(n, q, 0.95).unwrap();
            let cover = binom_cdf(u as u64 - 1, n as u64, q) - binom_cdf(l as u64 - 1, n as u64, q);
            assert!(
                cover >= 0.95 - 1e-12 && l < u,
                "n {n} q {q}: {l} {u} {cover}"
            );
        }
        // 10 draws cannot bound the 0.99 quantile at 95 %.
        assert_eq!(order_stat_ranks(10, 0.99, 0.95), None);
        // The median of 100: the textbook ranks 40 and 61 (coverage 0.9648).
        assert_eq!(order_stat_ranks(100, 0.5, 0.95), Some((40, 61)));
    }

    #[test]
    fn p_empty_container_uses_the_upper_bound() {
        let x: Vec<f64> = (1..=100).map(|i| i as f64).collect();
        // k = 0 exceedances: U = 1 − 0.05^(1/100) = 0.0295.
        let (c, u) = min_container_for_p_empty(&x, 0.03, 0.95).unwrap();
        assert_eq!(c, 100.0);
        assert!((u - (1.0 - 0.05f64.powf(0.01))).abs() < 1e-9);
        assert_eq!(min_container_for_p_empty(&x, 0.02, 0.95), None);
        // A looser P lets some draws exceed the container.
        let (c, u) = min_container_for_p_empty(&x, 0.2, 0.95).unwrap();
        assert!(c < 100.0 && u <= 0.2);
        let exceed = x.iter().filter(|&&v| v > c).count();
        assert!(clopper_pearson_upper(exceed as u64 + 1, 100, 0.95) > 0.2);
    }
}

/// The uncertainty table of one design case (a grid point; the whole sweep without a grid).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CaseUq {
    pub group: u64,
    /// The grid axes' values of the case (path, value).
    pub axes: Vec<(String, String)>,
    /// T̄ of the case's first replicate (the abscissa of `design.png`), N.
    pub tension_limit_n: f64,
    pub replicates: usize,
    /// Replicates where no container held the limit (counted as needing an infinite one).
    pub infeasible: usize,
    pub quantiles: Vec<QuantileRow>,
    /// `--max-p-empty`: (P, the container, its upper bound); the container None where the
    /// replicates are too few for that P at the confidence.
    pub p_empty: Option<(f64, Option<f64>, Option<f64>)>,
}

/// Checks `--quantiles` and `--max-p-empty` (each in (0, 1)) against the sweep.
pub fn check_args(
    spec: &plan::SweepSpec,
    quantiles: &[f64],
    max_p_empty: Option<f64>,
    sharded: bool,
) -> Result<(), SweepError> {
    if spec.design.is_adaptive() {
        return Err(SweepError::spec(
            "design",
            "an adaptive (subset or importance) sweep's points are conditional samples, not design cases: give design a grid, monte-carlo, latin-hypercube or sobol sweep",
        ));
    }
    for &q in quantiles {
        if !(q > 0.0 && q < 1.0) {
            return Err(SweepError::spec(
                "--quantiles",
                format!("a quantile must be in (0, 1), got {q}"),
            ));
        }
    }
    if let Some(p) = max_p_empty {
        if !(p > 0.0 && p < 1.0) {
            return Err(SweepError::spec(
                "--max-p-empty",
                format!("must be in (0, 1), got {p}"),
            ));
        }
    }
    if quantiles.is_empty() && max_p_empty.is_none() {
        return Ok(());
    }
    let field = if quantiles.is_empty() {
        "--max-p-empty"
    } else {
        "--quantiles"
    };
    if sharded {
        return Err(SweepError::spec(
            field,
            "needs every replicate of a case: run unsharded (or compute it after `merge`)",
        ));
    }
    let random = spec
        .parameters
        .iter()
        .any(|p| matches!(&p.kind, plan::ParamKind::Dist(d) if d.is_random()));
    if !random {
        return Err(SweepError::spec(
            field,
            "the sweep has no random parameters: each case has one answer, no quantiles",
        ));
    }
    Ok(())
}

/// Reads `design.csv` of a complete design and computes each case's table: needed container
/// (`min_container_m`) at the quantiles, and with `max_p_empty` the smallest container whose
/// P(payout needed with an unlimited container > container) is ≤ P at `confidence`.
pub fn case_tables(
    spec: &plan::SweepSpec,
    design_csv: &std::path::Path,
    quantiles: &[f64],
    max_p_empty: Option<f64>,
    confidence: f64,
) -> Result<Vec<CaseUq>, SweepError> {
    let perr = |e: csv::Error| SweepError::other(format!("{}: {e}", design_csv.display()));
    let mut r = csv::Reader::from_path(design_csv).map_err(perr)?;
    let head = r.headers().map_err(perr)?.clone();
    let col = |n: &str| {
        head.iter()
            .position(|h| h == n)
            .expect("a design.csv column")
    };
    let (case_i, min_i, payout_i) = (
        col("case"),
        col("min_container_m"),
        col("unlimited_payout_c_m"),
    );
    let tbar_i = col("tension_limit_n");
    let axes: Vec<(String, usize)> = spec
        .grid_axes()
        .iter()
        .map(|(p, _)| (p.to_string(), col(p)))
        .collect();
    let per_point = if axes.is_empty() {
        u64::MAX
    } else {
        spec.replicates.max(1)
    };
    type Group = (Vec<(String, String)>, f64, Vec<f64>, Vec<f64>);
    let mut groups: std::collections::BTreeMap<u64, Group> = Default::default();
    for rec in r.records() {
        let rec = rec.map_err(perr)?;
        let case: u64 = rec[case_i].parse().unwrap_or(0);
        let g = if per_point == u64::MAX {
            0
        } else {
            case / per_point
        };
        let e = groups.entry(g).or_insert_with(|| {
            (
                axes.iter()
                    .map(|(p, i)| (p.clone(), rec[*i].to_string()))
                    .collect(),
                rec[tbar_i].parse().unwrap_or(f64::NAN),
                Vec::new(),
                Vec::new(),
            )
        });
        e.2.push(rec[min_i].parse().unwrap_or(f64::INFINITY));
        e.3.push(rec[payout_i].parse().unwrap_or(f64::INFINITY));
    }
    // The payouts needed are the engine's (76.13796068307617 m); a container holding one is
    // the first point of the design's resolution grid at or above it (76.14 m at 1 cm).
    let resolution_m = design_csv
        .parent()
        .map(|d| d.join("design.json"))
        .and_then(|p| super::DesignManifest::read(&p).ok())
        .map_or(super::DEFAULT_RESOLUTION_M, |m| m.resolution_m);
    Ok(groups
        .into_iter()
        .map(|(group, (axes, tension_limit_n, mut need, payout))| {
            need.sort_by(f64::total_cmp);
            let mut payout: Vec<f64> = payout
                .into_iter()
                .map(|x| {
                    if x.is_finite() {
                        super::search::grid_ceil(x, resolution_m)
                    } else {
                        x
                    }
                })
                .collect();
            payout.sort_by(f64::total_cmp);
            let p_empty = max_p_empty.map(|p| {
                let hit = min_container_for_p_empty(&payout, p, confidence);
                (p, hit.map(|h| h.0), hit.map(|h| h.1))
            });
            CaseUq {
                group,
                axes,
                tension_limit_n,
                replicates: need.len(),
                infeasible: need.iter().filter(|x| x.is_infinite()).count(),
                quantiles: quantile_rows(&need, quantiles, confidence),
                p_empty,
            }
        })
        .collect())
}

/// Writes `design_uq.csv` (one row per case and quantile, then per case the `--max-p-empty`
/// row) and `design_uq.json`.
pub fn write_tables(
    dir: &std::path::Path,
    tables: &[CaseUq],
    confidence: f64,
) -> Result<(), SweepError> {
    use crate::sweep::plan::columns::fmt_f64;
    let opt = |x: Option<f64>| x.map(fmt_f64).unwrap_or_default();
    let path = dir.join("design_uq.csv");
    let mut w = csv::WriterBuilder::new().from_writer(Vec::new());
    let mut head: Vec<String> = vec!["case_group".into()];
    if let Some(t) = tables.first() {
        head.extend(t.axes.iter().map(|a| a.0.clone()));
    }
    head.extend(
        [
            "replicates",
            "infeasible",
            "kind",
            "quantile",
            "max_p_empty",
            "container_m",
            "low_m",
            "high_m",
            "p_empty_upper",
            "confidence",
        ]
        .map(String::from),
    );
    w.write_record(&head).expect("in-memory write");
    for t in tables {
        let start = |kind: &str| {
            let mut r = vec![t.group.to_string()];
            r.extend(t.axes.iter().map(|a| a.1.clone()));
            r.extend([
                t.replicates.to_string(),
                t.infeasible.to_string(),
                kind.into(),
            ]);
            r
        };
        for q in &t.quantiles {
            let mut r = start("quantile");
            r.extend([
                fmt_f64(q.quantile),
                String::new(),
                fmt_f64(q.container_m),
                opt(q.low_m),
                opt(q.high_m),
                String::new(),
                fmt_f64(confidence),
            ]);
            w.write_record(&r).expect("in-memory write");
        }
        if let Some((p, c, u)) = t.p_empty {
            let mut r = start("max_p_empty");
            r.extend([
                String::new(),
                fmt_f64(p),
                opt(c),
                String::new(),
                String::new(),
                opt(u),
                fmt_f64(confidence),
            ]);
            w.write_record(&r).expect("in-memory write");
        }
    }
    let bytes = w.into_inner().expect("in-memory write");
    std::fs::write(&path, bytes).map_err(io_err(&path))?;
    let json = dir.join("design_uq.json");
    let text = serde_json::to_string_pretty(tables).expect("serialises") + "\n";
    std::fs::write(&json, text).map_err(io_err(&json))
}

/// `--max-p-empty`'s answers as a curve of `design.png`: per case (T̄, the smallest container
/// whose P(container empties) is at most P at the confidence); None without the flag or
/// where no case has an answer (too few replicates for that P).
pub fn p_empty_curve(tables: &[CaseUq], confidence: f64) -> Option<super::plot::PEmptyCurve> {
    let p = tables.iter().find_map(|t| t.p_empty.map(|p| p.0))?;
    let mut pts: Vec<(f64, f64)> = tables
        .iter()
        .filter_map(|t| {
            let c = t.p_empty?.1?;
            c.is_finite().then_some((t.tension_limit_n, c))
        })
        .collect();
    if pts.is_empty() {
        return None;
    }
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    Some((
        format!(
            "--max-p-empty: smallest container with P(container empties) ≤ {p} at {} % confidence",
            confidence * 100.0
        ),
        pts,
    ))
}

/// Redraws `design.png` as bands: per quantile (and combination of the other grid axes) the
/// needed container against T̄, shaded over its order-statistic interval; `--max-p-empty`'s
/// answers over them.
pub fn plot_bands(
    png: &std::path::Path,
    tables: &[CaseUq],
    confidence: f64,
) -> Result<(), SweepError> {
    use crate::output::labels::plain_label;
    let mut curves: Vec<(String, super::plot::Band)> = Vec::new();
    for t in tables {
        let others: Vec<String> = t
            .axes
            .iter()
            .filter(|a| a.0 != "platform_c.tension_limit_n")
            .map(|a| format!("{} = {}", plain_label(&a.0), a.1))
            .collect();
        for q in &t.quantiles {
            if !q.container_m.is_finite() {
                continue;
            }
            let mut label = format!("quantile {}", q.quantile);
            if !others.is_empty() {
                label = format!("{label}, {}", others.join(", "));
            }
            let point = (
                t.tension_limit_n,
                q.container_m,
                q.low_m.unwrap_or(q.container_m),
                q.high_m.filter(|h| h.is_finite()).unwrap_or(q.container_m),
            );
            match curves.iter_mut().find(|c| c.0 == label) {
                Some(c) => c.1.push(point),
                None => curves.push((label, vec![point])),
            }
        }
    }
    for c in &mut curves {
        c.1.sort_by(|a, b| a.0.total_cmp(&b.0));
    }
    let p_empty = p_empty_curve(tables, confidence);
    super::plot::band_plot(
        png,
        &super::plot::DesignFigure {
            title: "container needed at quantiles of the random inputs",
            subtitle: &format!(
                "each quantile's band: its {} % order-statistic interval",
                confidence * 100.0
            ),
            x_label: &plain_label("platform_c.tension_limit_n"),
            y_label: "container (m)",
            curves: &curves,
            also: &[],
            p_empty: p_empty.as_ref(),
        },
    )?;
    Ok(())
}
