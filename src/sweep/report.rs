//! `cablesweep report DIR`: `report.md` with the status counts, the peak-tension
//! distribution, the exceedance probabilities (deterministic strength: Wilson and
//! Clopper–Pearson; Weibull strength: mean P_f) and PNG plots: peak-tension histogram,
//! exceedance probability vs strength, heatmap of a metric over two grid axes.

use super::reliability::{exceedance, failure_probability, mean_probability, quantile_sorted};
use super::results::{fmt_value, Columns, Manifest, WEIBULL_RISK_COLUMN};
use super::spec::SweepSpec;
use super::stats::wilson;
use super::{io_err, SweepError};
use plotters::prelude::*;
use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

static FONT: std::sync::Once = std::sync::Once::new();

pub(crate) fn ensure_font() {
    FONT.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../../assets/DejaVuSans.ttf");
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, bytes);
    });
}

fn perr<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> SweepError + '_ {
    move |e| SweepError::other(format!("{}: {e}", path.display()))
}

fn padded(lo: f64, hi: f64) -> (f64, f64) {
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    if hi > lo {
        let pad = 0.05 * (hi - lo);
        (lo - pad, hi + pad)
    } else {
        (lo - 0.5 - lo.abs() * 0.05, hi + 0.5 + hi.abs() * 0.05)
    }
}

const PALETTE: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
];

/// Line plot with markers, one curve per series (legend from the labels).
pub fn line_plot(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), SweepError> {
    ensure_font();
    let pts = series.iter().flat_map(|s| s.1.iter());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    let (x0, x1) = padded(x0, x1);
    let (y0, y1) = padded(y0, y1);
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(perr(path))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(perr(path))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(perr(path))?;
    for (i, (label, data)) in series.iter().enumerate() {
        let color = PALETTE[i % PALETTE.len()];
        chart
            .draw_series(LineSeries::new(data.iter().copied(), color.stroke_width(2)))
            .map_err(perr(path))?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 18, y)], color.stroke_width(2))
            });
        if data.len() <= 40 {
            chart
                .draw_series(data.iter().map(|&p| Circle::new(p, 3, color.filled())))
                .map_err(perr(path))?;
        }
    }
    if series.iter().any(|s| !s.0.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 13))
            .draw()
            .map_err(perr(path))?;
    }
    root.present().map_err(perr(path))?;
    Ok(())
}

/// Histogram of `values` with `bins` equal bins.
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<(), SweepError> {
    ensure_font();
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let (lo, hi) = if hi > lo { (lo, hi) } else { padded(lo, hi) };
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0u64; bins];
    for &v in values {
        let b = (((v - lo) / width) as usize).min(bins - 1);
        counts[b] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64 * 1.08;
    let root = BitMapBackend::new(path, (900, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(perr(path))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(65)
        .build_cartesian_2d(lo..hi, 0.0..top)
        .map_err(perr(path))?;
    chart
        .configure_mesh()
        .x_desc(x_label)
        .y_desc("deployments")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(perr(path))?;
    chart
        .draw_series(counts.iter().enumerate().map(|(i, &c)| {
            let x = lo + i as f64 * width;
            Rectangle::new(
                [(x, 0.0), (x + width, c as f64)],
                PALETTE[0].mix(0.8).filled(),
            )
        }))
        .map_err(perr(path))?;
    root.present().map_err(perr(path))?;
    Ok(())
}

fn ramp(t: f64) -> RGBColor {
    // A blue → yellow ramp (viridis-like endpoints).
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let lerp = |a: f64, b: f64| (a + (b - a) * t) as u8;
    RGBColor(lerp(68.0, 253.0), lerp(1.0, 231.0), lerp(84.0, 37.0))
}

/// Heatmap of `cells[(ix, iy)]` over categorical axes.
pub fn heatmap(
    path: &Path,
    title: &str,
    x: (&str, &[String]),
    y: (&str, &[String]),
    cells: &BTreeMap<(usize, usize), f64>,
) -> Result<(), SweepError> {
    ensure_font();
    let lo = cells.values().copied().fold(f64::INFINITY, f64::min);
    let hi = cells.values().copied().fold(f64::NEG_INFINITY, f64::max);
    let root = BitMapBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(perr(path))?;
    let (nx, ny) = (x.1.len(), y.1.len());
    let xs = x.1.to_vec();
    let ys = y.1.to_vec();
    let longest = ys.iter().map(|s| s.chars().count()).max().unwrap_or(4) as u32;
    let mut chart = ChartBuilder::on(&root)
        .caption(
            format!("{title} (min {lo:.4}, max {hi:.4})"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(30 + 8 * longest.min(30))
        .build_cartesian_2d(
            (0..nx.saturating_sub(1)).into_segmented(),
            (0..ny.saturating_sub(1)).into_segmented(),
        )
        .map_err(perr(path))?;
    let label = |names: &[String], v: &SegmentValue<usize>| match v {
        SegmentValue::CenterOf(i) => names.get(*i).cloned().unwrap_or_default(),
        _ => String::new(),
    };
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(x.0)
        .y_desc(y.0)
        .x_labels(nx + 1)
        .y_labels(ny + 1)
        .x_label_formatter(&|v| label(&xs, v))
        .y_label_formatter(&|v| label(&ys, v))
        .label_style(("sans-serif", 13))
        .draw()
        .map_err(perr(path))?;
    let span = if hi > lo { hi - lo } else { 1.0 };
    chart
        .draw_series(cells.iter().map(|(&(ix, iy), &v)| {
            Rectangle::new(
                [
                    (SegmentValue::Exact(ix), SegmentValue::Exact(iy)),
                    (SegmentValue::Exact(ix + 1), SegmentValue::Exact(iy + 1)),
                ],
                ramp((v - lo) / span).filled(),
            )
        }))
        .map_err(perr(path))?;
    root.present().map_err(perr(path))?;
    Ok(())
}

/// Writes `DIR/report.md` and its plots; returns the report's path.
pub fn report(dir: &Path, strengths: &[f64]) -> Result<PathBuf, SweepError> {
    let manifest = Manifest::read(dir)?;
    let sweep_path = dir.join("sweep.toml");
    let text = std::fs::read_to_string(&sweep_path).map_err(io_err(&sweep_path))?;
    let spec = SweepSpec::from_toml_str(&text, Path::new("."))?.with_samples(manifest.samples)?;
    let columns = Columns::for_spec(&spec);
    let csv_path = dir.join("results.csv");
    let mut reader = csv::Reader::from_path(&csv_path).map_err(perr(&csv_path))?;

    let rel = spec.reliability.clone();
    let metric = rel
        .as_ref()
        .map_or("max_tension_n".to_string(), |r| r.metric.clone());
    let confidence = rel.as_ref().map_or(0.95, |r| r.confidence);
    let col = |name: &str| {
        columns.index(name).ok_or_else(|| {
            SweepError::spec(
                "reliability.metric",
                format!("`{name}` is not a results column"),
            )
        })
    };
    let i_metric = col(&metric)?;
    let i_status = col("status")?;
    let i_reason = col("reason")?;
    let i_risk = columns.index(WEIBULL_RISK_COLUMN);
    let axes = spec.grid_axes();
    let hx = spec
        .report
        .heatmap_x
        .clone()
        .or(axes.first().map(|a| a.0.to_string()));
    let hy = spec
        .report
        .heatmap_y
        .clone()
        .or(axes.get(1).map(|a| a.0.to_string()));
    let hmetric = spec
        .report
        .heatmap_metric
        .clone()
        .unwrap_or("payout_c_m".into());
    let heat = match (&hx, &hy) {
        (Some(x), Some(y)) if x != y => {
            let ax = axes
                .iter()
                .find(|a| a.0 == x)
                .map(|a| a.1.iter().map(fmt_value).collect::<Vec<_>>());
            let ay = axes
                .iter()
                .find(|a| a.0 == y)
                .map(|a| a.1.iter().map(fmt_value).collect::<Vec<_>>());
            match (ax, ay, columns.index(x), columns.index(y)) {
                (Some(ax), Some(ay), Some(ix), Some(iy)) => Some((ax, ay, ix, iy, col(&hmetric)?)),
                _ => None,
            }
        }
        _ => None,
    };

    let (mut n_rows, mut n_ok) = (0u64, 0u64);
    let mut by_status: BTreeMap<String, u64> = BTreeMap::new();
    let mut reasons: BTreeMap<String, u64> = BTreeMap::new();
    let mut values = Vec::new();
    let mut pf = Vec::new();
    let mut cells: BTreeMap<(usize, usize), (f64, u64)> = BTreeMap::new();
    for rec in reader.records() {
        let rec = rec.map_err(perr(&csv_path))?;
        n_rows += 1;
        let status = rec.get(i_status).unwrap_or("").to_string();
        *by_status.entry(status.clone()).or_default() += 1;
        if status != "ok" {
            let reason = rec.get(i_reason).unwrap_or("").to_string();
            *reasons
                .entry(reason.chars().take(120).collect())
                .or_default() += 1;
            continue;
        }
        n_ok += 1;
        if let Some(v) = rec
            .get(i_metric)
            .and_then(|s| s.parse::<f64>().ok())
            .filter(|v| v.is_finite())
        {
            values.push(v);
        }
        if let Some(r) = i_risk
            .and_then(|i| rec.get(i))
            .and_then(|s| s.parse::<f64>().ok())
        {
            pf.push(failure_probability(r));
        }
        if let Some((ax, ay, ix, iy, im)) = &heat {
            let (xv, yv) = (rec.get(*ix).unwrap_or(""), rec.get(*iy).unwrap_or(""));
            if let (Some(px), Some(py), Some(m)) = (
                ax.iter().position(|a| a == xv),
                ay.iter().position(|a| a == yv),
                rec.get(*im).and_then(|s| s.parse::<f64>().ok()),
            ) {
                let c = cells.entry((px, py)).or_insert((0.0, 0));
                c.0 += m;
                c.1 += 1;
            }
        }
    }
    values.sort_by(|a, b| a.total_cmp(b));

    let mut md = String::new();
    let title = if spec.name.is_empty() {
        "sweep"
    } else {
        &spec.name
    };
    let _ = writeln!(md, "# Sweep report: {title}\n");
    let _ = writeln!(
        md,
        "Design `{}`, {} samples (seed {}), backend `{}` ({}, solver {}), sweep hash `{}`; wall time {:.1} s over {} run(s).\n",
        spec.design.name(),
        manifest.samples,
        spec.seed,
        manifest.backend,
        manifest.precision,
        manifest.solver,
        &manifest.sweep_hash[..16.min(manifest.sweep_hash.len())],
        manifest.wall_s,
        manifest.runs
    );
    if !manifest.complete || n_rows != manifest.samples {
        let _ = writeln!(
            md,
            "**Incomplete:** {n_rows} of {} rows.\n",
            manifest.samples
        );
    }
    let _ = writeln!(md, "## Deployments\n\n| status | count |\n|---|---|");
    for (s, c) in &by_status {
        let _ = writeln!(md, "| {s} | {c} |");
    }
    if !reasons.is_empty() {
        let _ = writeln!(md, "\n| failure reason | count |\n|---|---|");
        for (r, c) in &reasons {
            let _ = writeln!(md, "| {} | {c} |", r.replace('|', "\\|"));
        }
    }

    let _ = writeln!(md, "\n## Distribution of `{metric}` (ok deployments)\n");
    if values.is_empty() {
        let _ = writeln!(md, "No ok deployment with a finite value.");
    } else {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let sd =
            (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
        let _ = writeln!(md, "| n | mean | std | min | 5 % | 25 % | 50 % | 75 % | 95 % | 99 % | max |\n|---|---|---|---|---|---|---|---|---|---|---|");
        let q = |p: f64| format!("{:.6}", quantile_sorted(&values, p));
        let _ = writeln!(
            md,
            "| {} | {mean:.6} | {sd:.6} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            values.len(),
            q(0.0),
            q(0.05),
            q(0.25),
            q(0.5),
            q(0.75),
            q(0.95),
            q(0.99),
            q(1.0)
        );
        histogram(
            &dir.join("peak_tension_hist.png"),
            &format!("{metric}: {} deployments", values.len()),
            &metric,
            &values,
            40,
        )?;
        let _ = writeln!(md, "![histogram](peak_tension_hist.png)\n");

        let mut s_list: Vec<f64> = if !strengths.is_empty() {
            strengths.to_vec()
        } else if let Some(r) = rel.as_ref().filter(|r| !r.strength_n.is_empty()) {
            r.strength_n.clone()
        } else {
            vec![
                quantile_sorted(&values, 0.5),
                quantile_sorted(&values, 0.9),
                quantile_sorted(&values, 0.99),
            ]
        };
        s_list.sort_by(|a, b| a.total_cmp(b));
        let pct = confidence * 100.0;
        let _ = writeln!(
            md,
            "## P(`{metric}` > strength), deterministic strength\n\nOver the {} ok deployments; {pct} % intervals.\n\n| strength (N) | exceedances | P | Wilson | Clopper–Pearson |\n|---|---|---|---|---|",
            values.len()
        );
        for s in &s_list {
            let e = exceedance(&values, *s, confidence);
            let _ = writeln!(
                md,
                "| {s:.6} | {} / {} | {:.6} | [{:.6}, {:.6}] | [{:.6}, {:.6}] |",
                e.k, e.n, e.p, e.wilson.lo, e.wilson.hi, e.clopper_pearson.lo, e.clopper_pearson.hi
            );
        }
        let (lo, hi) = (values[0], values[values.len() - 1]);
        let (lo, hi) = if hi > lo { (lo, hi) } else { padded(lo, hi) };
        let curve: Vec<(f64, f64, f64, f64)> = (0..=100)
            .map(|i| {
                let s = lo + (hi - lo) * i as f64 / 100.0;
                let k = values.len() - values.partition_point(|v| *v <= s);
                let w = wilson(k as u64, values.len() as u64, confidence);
                (s, k as f64 / values.len() as f64, w.lo, w.hi)
            })
            .collect();
        line_plot(
            &dir.join("exceedance.png"),
            &format!("P({metric} > strength), {pct} % Wilson band"),
            "strength (N)",
            "exceedance probability",
            &[
                (
                    "estimate".into(),
                    curve.iter().map(|c| (c.0, c.1)).collect(),
                ),
                (
                    "Wilson lower".into(),
                    curve.iter().map(|c| (c.0, c.2)).collect(),
                ),
                (
                    "Wilson upper".into(),
                    curve.iter().map(|c| (c.0, c.3)).collect(),
                ),
            ],
        )?;
        let _ = writeln!(md, "\n![exceedance](exceedance.png)\n");
    }

    if let Some(w) = rel.as_ref().and_then(|r| r.weibull) {
        let m = mean_probability(&pf, confidence);
        let _ = writeln!(
            md,
            "## Weibull strength model\n\nσ₀ = {} N, m = {}, L_ref = {} m; per deployment P_f = 1 − exp(−Σ_links (L_i/L_ref)(T_i/σ₀)^m) from the per-link peak tensions.\n\n| deployments | mean P_f | {} % interval (normal) | max P_f |\n|---|---|---|---|\n| {} | {:.6e} | [{:.6e}, {:.6e}] | {:.6e} |\n",
            w.scale_n,
            w.modulus,
            w.reference_length_m,
            confidence * 100.0,
            m.n,
            m.mean,
            m.interval.lo,
            m.interval.hi,
            pf.iter().copied().fold(0.0, f64::max)
        );
    }

    if let Some((ax, ay, ..)) = &heat {
        let means: BTreeMap<(usize, usize), f64> = cells
            .iter()
            .map(|(k, (s, c))| (*k, s / *c as f64))
            .collect();
        let (x, y) = (
            hx.clone().unwrap_or_default(),
            hy.clone().unwrap_or_default(),
        );
        heatmap(
            &dir.join("heatmap.png"),
            &format!("mean {hmetric}"),
            (&x, ax),
            (&y, ay),
            &means,
        )?;
        let _ = writeln!(
            md,
            "## Mean `{hmetric}` over `{x}` × `{y}`\n\n![heatmap](heatmap.png)\n"
        );
        let _ = write!(md, "| {y} \\ {x} |");
        for v in ax {
            let _ = write!(md, " {v} |");
        }
        let _ = write!(md, "\n|---|");
        for _ in ax {
            let _ = write!(md, "---|");
        }
        let _ = writeln!(md);
        for (j, yv) in ay.iter().enumerate() {
            let _ = write!(md, "| {yv} |");
            for i in 0..ax.len() {
                match means.get(&(i, j)) {
                    Some(v) => {
                        let _ = write!(md, " {v:.4} |");
                    }
                    None => {
                        let _ = write!(md, " – |");
                    }
                }
            }
            let _ = writeln!(md);
        }
    }
    let _ = n_ok;
    let path = dir.join("report.md");
    std::fs::write(&path, md).map_err(io_err(&path))?;
    Ok(path)
}
