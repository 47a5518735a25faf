//! `report.md`: the `Report` in words and tables (every number here is in `report.json`).

use super::data::{Proportion, Report};
use std::fmt::Write as _;

fn interval(i: &[f64; 2]) -> String {
    format!("[{:.6}, {:.6}]", i[0], i[1])
}

/// A standard error and CoV as the tables show them.
fn se_cov(se: f64, cov: f64) -> String {
    format!("{se:.6} | {cov:.4}")
}

fn proportion_row(label: &str, p: &Proportion) -> String {
    format!(
        "| {label} | {} | {} | {:.6} | {} | {} | {} |",
        p.k,
        p.n,
        p.estimate,
        se_cov(p.se, p.cov),
        interval(&p.wilson),
        interval(&p.clopper_pearson)
    )
}

pub fn markdown(r: &Report) -> String {
    let mut md = String::new();
    let s = &r.sweep;
    let title = if s.name.is_empty() { "sweep" } else { &s.name };
    let pct = r.parameters.confidence * 100.0;
    let _ = writeln!(md, "# Sweep report: {title}\n");
    let _ = writeln!(
        md,
        "Design `{}`, {} samples (seed {}), backend `{}` ({}, solver {}), sweep hash `{}`; wall time {:.1} s over {} run(s). Computed from the stored records (`results.csv`, `links.csv`); every figure is also in `report.json`.\n",
        s.design,
        s.samples,
        s.seed,
        s.backend,
        s.precision,
        s.solver,
        &s.sweep_hash[..16.min(s.sweep_hash.len())],
        s.wall_s,
        s.runs
    );
    if let Some(k_n) = &s.shard {
        let (k, n) = k_n.split_once('/').unwrap_or((k_n.as_str(), "?"));
        let _ = writeln!(
            md,
            "**One shard:** this directory is shard {k_n} of the sweep: {} of its {} samples (samples {k}, {k} + {n}, {k} + 2·{n}, …){}. Every figure below is of this shard's rows alone; `cablesweep merge` the {n} shards for the sweep's report.\n",
            s.rows,
            s.samples,
            if s.complete {
                String::new()
            } else {
                format!(", of the {} this shard is to hold", s.rows_expected)
            }
        );
    } else if !s.complete {
        let _ = writeln!(md, "**Incomplete:** {} of {} rows.\n", s.rows, s.samples);
    }
    if let Some(why) = &r.deployments.independence {
        let _ = writeln!(md, "**Independent rows:** {why}.\n");
    }
    let p = &r.parameters;
    let strengths: Vec<String> = p.strength_n.iter().map(|s| format!("{s}")).collect();
    let _ = writeln!(
        md,
        "Parameters: confidence {pct} %; strengths {} N ({}); Weibull strength model {}.\n",
        strengths.join(", "),
        p.strength_source,
        match (&p.weibull, &p.weibull_source) {
            (Some(w), Some(src)) => format!(
                "σ₀ = {} N, m = {}, L_ref = {} m ({src})",
                w.scale_n, w.modulus, w.reference_length_m
            ),
            _ => "none".to_string(),
        }
    );

    let _ = writeln!(md, "## Deployments\n\n| status | count |\n|---|---|");
    for (st, c) in &r.deployments.by_status {
        let _ = writeln!(md, "| {st} | {c} |");
    }
    if !r.deployments.failure_reasons.is_empty() {
        let _ = writeln!(
            md,
            "\n| failure kind (or invalid row's reason) | count |\n|---|---|"
        );
        for (why, c) in &r.deployments.failure_reasons {
            let _ = writeln!(md, "| {} | {c} |", why.replace('|', "\\|"));
        }
    }
    // always stated, so that a reader sees it was checked
    let _ = writeln!(
        md,
        "\n**Compression.** {} of the {} completed deployments had the rigid chain push \
         (`compression`: least tension below −max(1e−6 N, 0.05 · T̄)); where it \
         does, the model is outside its validity (a fibre cannot carry compression) and the \
         tensions are the rigid chain's, not the cable's.",
        r.deployments.compression, r.deployments.ok
    );

    let _ = writeln!(md, "\n## What the tension metrics measure\n");
    for m in &r.metric_order {
        let _ = writeln!(md, "- `{m}`: {}.", r.metrics[m].meaning);
    }
    let _ = writeln!(md, "\n**The arrest.** {}\n", r.rigid_arrest.statement);

    let grid = r.grid.is_some();
    let _ = writeln!(md, "## The container's emptying\n");
    if grid {
        let pc = &r.p_container_empty;
        let _ = writeln!(
            md,
            "{} of the {} ok grid runs emptied the container (a grid is not a distribution: see the table per grid point).\n",
            pc.k, pc.n
        );
    } else {
        let _ = writeln!(
            md,
            "P(container empties) over the ok deployments, {pct} % intervals.\n\n| | k | n | P | SE | CoV | Wilson | Clopper–Pearson |\n|---|---|---|---|---|---|---|---|\n{}\n",
            proportion_row("container emptied", &r.p_container_empty)
        );
    }

    if !grid {
        let _ = writeln!(
            md,
            "## Peak tensions (ok deployments)\n\n| metric | n | mean | SE of mean | CoV of mean | std | min | 5 % | 25 % | 50 % | 75 % | 95 % | 99 % | max |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"
        );
        for m in &r.metric_order {
            match &r.metrics[m].distribution {
                Some(d) => {
                    let _ = writeln!(
                        md,
                        "| `{m}` | {} | {:.6} | {} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} | {:.6} |",
                        d.n, d.mean_n, se_cov(d.mean_se_n, d.mean_cov), d.std_n, d.min_n, d.q05_n, d.q25_n, d.median_n, d.q75_n, d.q95_n, d.q99_n, d.max_n
                    );
                }
                None => {
                    let _ = writeln!(
                        md,
                        "| `{m}` | 0 | – | – | – | – | – | – | – | – | – | – | – | – |"
                    );
                }
            }
        }
        if r.figures.iter().any(|f| f == "peak_tension_hist.png") {
            let _ = writeln!(md, "\n![peak tensions](peak_tension_hist.png)");
        }
        let _ = writeln!(
            md,
            "\n## P(metric > strength), deterministic strength\n\nOver all {} ok deployments (a deployment without a value, e.g. no emptying for `max_tension_after_empty_n`, does not exceed); {pct} % intervals.\n",
            r.deployments.independent_ok
        );
        for m in &r.metric_order {
            let _ = writeln!(
                md,
                "`{m}`:\n\n| strength (N) | k | n | P | SE | CoV | Wilson | Clopper–Pearson |\n|---|---|---|---|---|---|---|---|"
            );
            for e in r.metrics[m].exceedance.iter().flatten() {
                let _ = writeln!(
                    md,
                    "| {:.6} | {} | {} | {:.6} | {} | {} | {} |",
                    e.strength_n,
                    e.k,
                    e.n,
                    e.estimate,
                    se_cov(e.se, e.cov),
                    interval(&e.wilson),
                    interval(&e.clopper_pearson)
                );
            }
            let _ = writeln!(md);
        }
        if r.figures.iter().any(|f| f == "exceedance.png") {
            let _ = writeln!(md, "![exceedance](exceedance.png)\n");
        }
    }

    if let Some(w) = &r.weibull {
        let _ = writeln!(
            md,
            "## Weibull strength model\n\nσ₀ = {} N, m = {}, L_ref = {} m ({}); per deployment P_f = 1 − exp(−Σ_links (L_i/L_ref)(T_i/σ₀)^m) from the per-link peak tensions T_i over the deployed lengths L_i (from `{}`).\n",
            w.scale_n, w.modulus, w.reference_length_m, w.source, w.computed_from
        );
        if w.ok_without_link_records > 0 {
            let _ = writeln!(
                md,
                "{} ok deployments have no link records and are left out.\n",
                w.ok_without_link_records
            );
        }
        if !grid {
            let _ = writeln!(
                md,
                "| deployments | mean P_f | {pct} % interval (normal) | max P_f |\n|---|---|---|---|\n| {} | {:.6e} | [{:.6e}, {:.6e}] | {:.6e} |\n",
                w.n, w.mean_pf, w.interval[0], w.interval[1], w.max_pf
            );
        }
    }

    if let Some(g) = &r.grid {
        let _ = writeln!(
            md,
            "## Per grid point\n\nOne row per grid point (replicates pooled: mean [min, max]); `>s` columns count the runs of `max_tension_n` above each strength.\n"
        );
        let mut head = String::from("|");
        let mut rule = String::from("|");
        for a in &g.axes {
            let _ = write!(head, " {a} |");
            rule.push_str("---|");
        }
        head.push_str(" n | emptied |");
        rule.push_str("---|---|");
        for m in &r.metric_order {
            let _ = write!(head, " {m} |");
            rule.push_str("---|");
        }
        for s in &r.parameters.strength_n {
            let _ = write!(head, " >{s} N |");
            rule.push_str("---|");
        }
        let pf = r.weibull.is_some();
        if pf {
            head.push_str(" mean P_f |");
            rule.push_str("---|");
        }
        let _ = writeln!(md, "{head}\n{rule}");
        for pt in &g.points {
            let mut line = String::from("|");
            for v in &pt.values {
                let _ = write!(line, " {v} |");
            }
            let _ = write!(line, " {} | {} |", pt.n, pt.container_emptied);
            for m in &r.metric_order {
                match pt.metrics.get(m) {
                    Some(x) if x.n == 0 => line.push_str(" – |"),
                    Some(x) if x.n == 1 => {
                        let _ = write!(line, " {:.4} |", x.mean_n);
                    }
                    Some(x) => {
                        let _ = write!(line, " {:.4} [{:.4}, {:.4}] |", x.mean_n, x.min_n, x.max_n);
                    }
                    None => line.push_str(" – |"),
                }
            }
            if let Some(x) = pt.metrics.get("max_tension_n") {
                for k in &x.exceedances {
                    let _ = write!(line, " {k}/{} |", pt.n);
                }
            }
            if pf {
                match pt.mean_pf {
                    Some(v) => {
                        let _ = write!(line, " {v:.4e} |");
                    }
                    None => line.push_str(" – |"),
                }
            }
            let _ = writeln!(md, "{line}");
        }
        let _ = writeln!(md);
    }

    if let Some(h) = &r.heatmap {
        let _ = writeln!(md, "## Mean `{}` over `{}` × `{}`\n", h.metric, h.x, h.y);
        if r.figures.iter().any(|f| f == "heatmap.png") {
            let _ = writeln!(md, "![heatmap](heatmap.png)\n");
        }
        let _ = write!(md, "| {} \\ {} |", h.y, h.x);
        for v in &h.x_values {
            let _ = write!(md, " {v} |");
        }
        let _ = write!(md, "\n|---|");
        for _ in &h.x_values {
            let _ = write!(md, "---|");
        }
        let _ = writeln!(md);
        for (j, yv) in h.y_values.iter().enumerate() {
            let _ = write!(md, "| {yv} |");
            for v in &h.mean[j] {
                match v {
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
    if let Some(m) = &r.scatter_matrix {
        let _ = writeln!(md, "\n{}", super::scatter::markdown(m));
    }
    if let Some(c) = &r.convergence {
        let _ = writeln!(md, "\n{}", super::convergence::markdown(c));
    }
    if let Some(s) = &r.sensitivity {
        let _ = writeln!(md, "\n{}", super::sensitivity::markdown(s));
    }
    md
}
