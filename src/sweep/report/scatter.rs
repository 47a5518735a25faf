//! A study at a glance: `scatter_matrix.png`, every deployment of a sweep as a point of each
//! numeric input (across) against each main outcome (up: the report's metric and the cable
//! paid out from C), coloured by what happened to it — failed (drawn as a cross on the
//! panel's floor: it has no outcome), over the lowest strength, container emptied, or none of
//! these. Read from `results.csv`, like the rest of the report.

use crate::output::figure::{
    legend_row, perr, pick, render_png, Axes, Frame, Mark, CATEGORY_COLOURS, FAMILY,
};
use crate::output::labels::plain_label;
use crate::sweep::error::SweepError;
use crate::sweep::plan::SweepSpec;
use plotters::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// At most this many inputs are drawn (the first, in the sweep file's order), so that a
/// panel stays readable.
pub const MAX_INPUTS: usize = 6;

/// What happened to a deployment, in the order the classes are drawn (the rarer on top).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
pub enum Outcome {
    /// Completed, the container did not empty, the metric under the lowest strength.
    Held,
    Emptied,
    /// The metric above the lowest strength (whether or not the container emptied).
    OverStrength,
    /// Not completed (failed, invalid): no outcome to plot.
    Failed,
}

impl Outcome {
    pub const ALL: [Outcome; 4] = [
        Outcome::Held,
        Outcome::Emptied,
        Outcome::OverStrength,
        Outcome::Failed,
    ];

    pub fn colour(self) -> RGBColor {
        match self {
            Outcome::Held => RGBColor(150, 150, 150),
            Outcome::Emptied => pick(&CATEGORY_COLOURS, 0),
            Outcome::OverStrength => pick(&CATEGORY_COLOURS, 1),
            Outcome::Failed => pick(&CATEGORY_COLOURS, 3),
        }
    }

    pub fn words(self, strength_n: Option<f64>) -> String {
        match (self, strength_n) {
            (Outcome::Held, _) => "container held, under strength".into(),
            (Outcome::Emptied, _) => "container emptied, under strength".into(),
            (Outcome::OverStrength, Some(s)) => format!("over strength {s} N"),
            (Outcome::OverStrength, None) => "over strength".into(),
            (Outcome::Failed, _) => "failed (×: no outcome)".into(),
        }
    }
}

/// The points of the matrix: per row its inputs, its outcomes (NaN where absent) and class.
#[derive(Debug, Clone, PartialEq)]
pub struct ScatterData {
    /// (column, values per row).
    pub inputs: Vec<(String, Vec<f64>)>,
    pub outcomes: Vec<(String, Vec<f64>)>,
    pub class: Vec<Outcome>,
    /// The strength "over strength" refers to (the lowest of the report's), N.
    pub strength_n: Option<f64>,
}

/// What report.json and report.md say of the matrix.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ScatterSummary {
    pub inputs: Vec<String>,
    /// Numeric inputs left out (beyond [`MAX_INPUTS`]).
    pub inputs_left_out: Vec<String>,
    pub outcomes: Vec<String>,
    pub strength_n: Option<f64>,
    /// Deployments per class.
    pub counts: BTreeMap<String, u64>,
}

fn number(s: Option<&str>) -> f64 {
    s.and_then(|s| s.parse::<f64>().ok())
        .filter(|v| v.is_finite())
        .unwrap_or(f64::NAN)
}

/// Reads the matrix's points from `dir/results.csv`: the sweep's numeric parameters that vary
/// (at most [`MAX_INPUTS`]), the outcomes `metric` and `payout_c_m`; None when there is no
/// varying numeric input or no outcome column (an analytic sweep has no container).
pub fn read(
    dir: &Path,
    spec: &SweepSpec,
    metric: &str,
    strengths: &[f64],
) -> Result<Option<(ScatterData, Vec<String>)>, SweepError> {
    let path = dir.join("results.csv");
    let err = |e: csv::Error| SweepError::other(format!("{}: {e}", path.display()));
    let mut reader = csv::Reader::from_path(&path).map_err(err)?;
    let head = reader.headers().map_err(err)?.clone();
    let col = |n: &str| head.iter().position(|h| h == n);
    let mut outcome_names = vec![metric.to_string()];
    if metric != "payout_c_m" {
        outcome_names.push("payout_c_m".into());
    }
    let outcome_cols: Vec<(String, usize)> = outcome_names
        .into_iter()
        .filter_map(|n| col(&n).map(|c| (n, c)))
        .collect();
    let (Some(i_status), false) = (col("status"), outcome_cols.is_empty()) else {
        return Ok(None);
    };
    let i_emptied = col("container_emptied");
    let i_metric = col(metric);
    let param_cols: Vec<(String, usize)> = spec
        .parameters
        .iter()
        .filter_map(|p| col(&p.path).map(|c| (p.path.clone(), c)))
        .collect();
    let records: Vec<csv::StringRecord> =
        reader.records().collect::<Result<_, _>>().map_err(err)?;
    // Numeric inputs that vary over the rows.
    let mut inputs: Vec<(String, Vec<f64>)> = Vec::new();
    for (name, c) in &param_cols {
        let v: Vec<f64> = records.iter().map(|r| number(r.get(*c))).collect();
        let finite: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        let varies = finite.iter().any(|&x| x != finite[0]);
        if finite.len() == v.len() && !finite.is_empty() && varies {
            inputs.push((name.clone(), v));
        }
    }
    if inputs.is_empty() {
        return Ok(None);
    }
    let left_out: Vec<String> = inputs
        .iter()
        .skip(MAX_INPUTS)
        .map(|i| i.0.clone())
        .collect();
    inputs.truncate(MAX_INPUTS);
    let strength_n = strengths
        .iter()
        .copied()
        .filter(|s| s.is_finite())
        .reduce(f64::min);
    let mut outcomes: Vec<(String, Vec<f64>)> = outcome_cols
        .iter()
        .map(|(n, _)| (n.clone(), Vec::with_capacity(records.len())))
        .collect();
    let mut class = Vec::with_capacity(records.len());
    for r in &records {
        let ok = r.get(i_status) == Some("ok");
        for ((_, c), (_, v)) in outcome_cols.iter().zip(&mut outcomes) {
            v.push(if ok { number(r.get(*c)) } else { f64::NAN });
        }
        let m = i_metric.map_or(f64::NAN, |i| number(r.get(i)));
        let emptied = i_emptied.and_then(|i| r.get(i)) == Some("true");
        class.push(if !ok {
            Outcome::Failed
        } else if strength_n.is_some_and(|s| m > s) {
            Outcome::OverStrength
        } else if emptied {
            Outcome::Emptied
        } else {
            Outcome::Held
        });
    }
    Ok(Some((
        ScatterData {
            inputs,
            outcomes,
            class,
            strength_n,
        },
        left_out,
    )))
}

impl ScatterData {
    pub fn summary(&self, left_out: Vec<String>) -> ScatterSummary {
        let mut counts = BTreeMap::new();
        for o in Outcome::ALL {
            let n = self.class.iter().filter(|&&c| c == o).count() as u64;
            counts.insert(o.words(self.strength_n), n);
        }
        ScatterSummary {
            inputs: self.inputs.iter().map(|i| i.0.clone()).collect(),
            inputs_left_out: left_out,
            outcomes: self.outcomes.iter().map(|o| o.0.clone()).collect(),
            strength_n: self.strength_n,
            counts,
        }
    }
}

fn range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 + 0.05 * lo.abs()
    };
    (lo - pad, hi + pad)
}

/// Draws `scatter_matrix.png` (90 + 250 px per input wide, at least 900; 110 + 250 px per
/// outcome high): one panel per (outcome, input), outcomes down, inputs across,
/// the legend (with each class's count) in a row under the title. Returns each panel's frame,
/// row by row.
pub fn plot(path: &Path, data: &ScatterData) -> Result<Vec<Frame>, SweepError> {
    let (nx, ny) = (data.inputs.len(), data.outcomes.len());
    // at least 900 px wide: the legend in one row
    let (w, h) = ((90 + 250 * nx as u32).max(900), 110 + 250 * ny as u32);
    let entries: Vec<(String, Mark)> = Outcome::ALL
        .into_iter()
        .map(|o| {
            let n = data.class.iter().filter(|&&c| c == o).count();
            let mark = if o == Outcome::Failed {
                Mark::Cross(o.colour(), 4)
            } else {
                Mark::Dot(o.colour(), 4)
            };
            (format!("{} ({n})", o.words(data.strength_n)), mark)
        })
        .collect();
    let mut frames = Vec::new();
    render_png(path, (w, h), |root| {
        let root = root
            .titled(
                "Inputs against outcomes, one point per deployment",
                (FAMILY, 22),
            )
            .map_err(perr)?;
        let (lh, _) = legend_row(&root, (80, 2), w as i32 - 100, &entries, 14)?;
        let (_, grid) = root.split_vertically(lh + 6);
        let panels = grid.split_evenly((ny, nx));
        for (j, (oname, ov)) in data.outcomes.iter().enumerate() {
            let (y0, y1) = range(ov.iter().copied());
            let o_label = plain_label(oname);
            for (i, (iname, iv)) in data.inputs.iter().enumerate() {
                let (x0, x1) = range(iv.iter().copied());
                let i_label = plain_label(iname);
                let axes = Axes::new(&i_label, &o_label).fonts(11, 12).areas(6, 38, 56);
                let mut chart = axes
                    .builder(&panels[j * nx + i])
                    .build_cartesian_2d(x0..x1, y0..y1)
                    .map_err(perr)?;
                // few ticks: a 250 px panel holds five labels without overlap
                axes.mesh(&mut chart)
                    .x_labels(5)
                    .y_labels(6)
                    .draw()
                    .map_err(perr)?;
                for class in Outcome::ALL {
                    let pts = iv
                        .iter()
                        .zip(ov)
                        .zip(&data.class)
                        .filter(|(_, &c)| c == class)
                        .map(|((&x, &y), _)| (x, y));
                    let c = class.colour();
                    if class == Outcome::Failed {
                        // no outcome: a cross on the panel's floor
                        let floor = y0 + 0.02 * (y1 - y0);
                        chart
                            .draw_series(pts.map(|(x, _)| {
                                EmptyElement::at((x, floor))
                                    + PathElement::new(vec![(-4, -4), (4, 4)], c.stroke_width(2))
                                    + PathElement::new(vec![(-4, 4), (4, -4)], c.stroke_width(2))
                            }))
                            .map_err(perr)?;
                    } else {
                        chart
                            .draw_series(
                                pts.filter(|p| p.1.is_finite())
                                    .map(|p| Circle::new(p, 2, c.filled())),
                            )
                            .map_err(perr)?;
                    }
                }
                frames.push(Frame::of(&chart));
            }
        }
        Ok(())
    })?;
    Ok(frames)
}

/// The report.md section.
pub fn markdown(s: &ScatterSummary) -> String {
    let mut md = String::from("## Inputs against outcomes\n\n");
    let names = |v: &[String]| {
        v.iter()
            .map(|n| plain_label(n))
            .collect::<Vec<_>>()
            .join(", ")
    };
    md.push_str(&format!(
        "Every deployment as a point of each input ({}) against {} (`scatter_matrix.png`), coloured by what happened to it: ",
        names(&s.inputs),
        names(&s.outcomes)
    ));
    let counts: Vec<String> = s.counts.iter().map(|(k, n)| format!("{k}: {n}")).collect();
    md.push_str(&counts.join("; "));
    md.push('.');
    if !s.inputs_left_out.is_empty() {
        md.push_str(&format!(
            " Inputs not drawn (at most {MAX_INPUTS}): {}.",
            names(&s.inputs_left_out)
        ));
    }
    md.push_str("\n\n![inputs against outcomes](scatter_matrix.png)\n");
    md
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::output::figure::testing::{decode, figure_path, has_colour_near};

    /// Each point lands where its values say, in its class's colour; a failed row as a
    /// cross on the floor.
    #[test]
    fn points_are_coloured_by_outcome_where_they_lie() {
        let data = ScatterData {
            inputs: vec![
                (
                    "environment.wind.speed_mps".into(),
                    vec![1.0, 5.0, 9.0, 3.0],
                ),
                (
                    "platform_c.tension_limit_n".into(),
                    vec![4.0, 3.0, 5.0, 4.5],
                ),
            ],
            outcomes: vec![
                ("max_tension_n".into(), vec![2.0, 8.0, 5.0, f64::NAN]),
                ("payout_c_m".into(), vec![10.0, 60.0, 30.0, f64::NAN]),
            ],
            class: vec![
                Outcome::Held,
                Outcome::OverStrength,
                Outcome::Emptied,
                Outcome::Failed,
            ],
            strength_n: Some(6.0),
        };
        let (_dir, path) = figure_path("scatter_matrix.png");
        // the classes tell apart: four distinct colours
        for (i, a) in Outcome::ALL.iter().enumerate() {
            for b in &Outcome::ALL[i + 1..] {
                assert_ne!(a.colour(), b.colour(), "{a:?} and {b:?} look alike");
            }
        }
        let frames = plot(&path, &data).unwrap();
        assert_eq!(frames.len(), 4);
        let img = decode(&path);
        for (j, (_, ov)) in data.outcomes.iter().enumerate() {
            for (i, (_, iv)) in data.inputs.iter().enumerate() {
                let f = &frames[j * 2 + i];
                for k in 0..3 {
                    let at = f.px(iv[k], ov[k]);
                    let c = data.class[k].colour();
                    // a 2 px dot: its colour within 1 px of its centre (tolerance: the
                    // anti-aliased rim)
                    assert!(
                        has_colour_near(&img, at, 1, [c.0, c.1, c.2], 10),
                        "panel ({j}, {i}) point {k} at {at:?}: not {c:?}"
                    );
                }
                let floor = f.y.0 + 0.02 * (f.y.1 - f.y.0);
                let c = Outcome::Failed.colour();
                assert!(has_colour_near(
                    &img,
                    f.px(iv[3], floor),
                    2,
                    [c.0, c.1, c.2],
                    10
                ));
            }
        }
    }
}
