//! What one run produces, as plain records (written by the sibling modules, collected by
//! sweeps). Field names carry units.

use crate::state::Origin;
use serde::Serialize;

/// How a run ended (`summary.json` `status`: "ok" / "failed", the name given only here).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// It ran to t_end.
    Ok,
    /// A numerical failure or health check ended it (`Summary::reason`, `fail_kind`); also a
    /// summary not yet finished, which is no success.
    #[default]
    Failed,
}

impl Status {
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
    }

    pub fn is_ok(self) -> bool {
        self == Status::Ok
    }
}

/// Against the output name ("ok" / "failed"), as summary.json and the results rows hold it.
impl PartialEq<&str> for Status {
    fn eq(&self, other: &&str) -> bool {
        self.name() == *other
    }
}

impl std::fmt::Display for Status {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `summary.json`; also one row of a sweep's results.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    pub status: Status,
    /// Why the run failed ("" when ok): the full message.
    pub reason: String,
    /// The failure's stable kind (`crate::failure::FailKind::name`: `link_capacity`,
    /// `step_underflow`, …; "" when ok), by which sweeps group failures.
    pub fail_kind: String,
    /// When it failed, s (None when ok).
    pub fail_t_s: Option<f64>,
    pub t_end_s: f64,
    pub payout_start_s: Option<f64>,
    pub container_empty_s: Option<f64>,
    /// Cable paid out from C beyond the initial cable.
    pub payout_c_m: f64,
    /// Links released from C (splits) and from P; the initial cable counts in neither.
    pub links_c: u32,
    pub links_p: u32,
    pub max_tension_c_n: f64,
    pub t_max_tension_c_s: f64,
    /// Largest tension in any link (located on the dense output, like every extreme here),
    /// when and in which link; the arc length from Ĉ of that link's middle along the cable at
    /// the end of the run (envelope.csv's abscissa; NaN where the backend does not know it).
    pub max_tension_n: f64,
    pub t_max_tension_s: f64,
    pub max_tension_link_id: Option<u64>,
    pub max_tension_arc_m: f64,
    /// Least tension in any link (negative: the rigid chain pushes), when and in which link
    /// (NaN / None where the backend does not track it).
    pub min_tension_n: f64,
    pub t_min_tension_s: f64,
    pub min_tension_link_id: Option<u64>,
    /// The rigid chain carried compression beyond `COMPRESSION_TOLERANCE` (the model is
    /// outside its validity there: a fibre cannot push); `health_note` says where.
    pub compression: bool,
    /// Health notes of a run that completed outside the model's validity ("" when none).
    pub health_note: String,
    /// Whether the container emptied while paying out (the arrest).
    pub container_emptied: bool,
    /// Largest tension in any link before the container emptied (the whole run when it never
    /// empties): the tension the deployment itself sets, apart from the arrest.
    pub max_tension_before_empty_n: f64,
    /// Largest tension in any link from the emptying on (the arrest and after); None when the
    /// container never empties.
    pub max_tension_after_empty_n: Option<f64>,
    pub arrest_impulse_n_s: f64,
    pub arrest_energy_loss_j: f64,
    pub payout_p_m: f64,
    /// Least distance between the cable (links not attached to that platform) and P̄ / Ĉ.
    pub min_clearance_p_m: f64,
    pub min_clearance_c_m: f64,
    pub max_tip_drift_m: f64,
    pub max_rod_drift: f64,
    pub steps: u64,
    pub rejected_steps: u64,
    pub rhs_evals: u64,
    /// Of `rhs_evals`, those that probed the dense output to locate an interior extreme.
    pub extreme_probe_evals: u64,
    pub three_pass_solves: u64,
    pub stable_solves: u64,
    /// Largest Θ = Σ 2 sin(θ_n/2) seen, rad.
    pub max_turning_rad: f64,
    /// Largest post-pass residual of the three-pass seen (relative).
    pub max_three_pass_residual: f64,
    /// Accepted steps at whose end the release speed v of Eq. 3 was negative.
    pub negative_release_speed_steps: u64,
    pub n_links_end: u32,
    pub events: u32,
    pub wall_s: f64,
}

/// `timeseries.csv`: on the output grid plus just before and after each event.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TimeseriesRow {
    pub t_s: f64,
    pub tension_c_n: f64,
    pub payout_c_m: f64,
    pub links_c: u32,
    pub links_p: u32,
    pub max_tension_n: f64,
    pub n_links: u32,
    pub first_link_m: f64,
    pub first_link_rate_mps: f64,
    pub release_speed_mps: f64,
    pub tip_drift_m: f64,
    /// "" on the grid; "before:<event>" / "after:<event>" around events.
    pub event: String,
    /// The wind (n1, n2, n3) at Ĉ, at mid-cable (half the arc length) and at the tip, when
    /// the wind is not constant: then nine columns `wind_{c,mid,tip}_{x,y,z}_mps` follow
    /// `event` (tables.rs); a constant wind writes none, as before.
    #[serde(skip)]
    pub wind_seen_mps: Option<[f64; 9]>,
}

/// `snapshots.csv`: the cable's points at the snapshot times (point 0 is Ĉ).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SnapshotRow {
    pub t_s: f64,
    pub point: u32,
    /// Id of the link ending at this point (−1 for Ĉ).
    pub link_id: i64,
    pub origin: String,
    pub x_m: f64,
    pub y_m: f64,
    pub z_m: f64,
}

/// `links.csv`: one row per link, the per-element history a fibre-strength model needs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LinkRecord {
    pub link_id: u64,
    pub origin: Origin,
    pub released_s: f64,
    pub length_m: f64,
    pub peak_tension_n: f64,
    pub peak_tension_s: f64,
    /// Time the link spent slack (some segment at zero tension) in the elastic line, s
    /// (0 in the rigid modes, where links do not slacken).
    pub slack_s: f64,
}

/// `envelope.csv`: per link in chain order from Ĉ (at the end of the run), its arc length
/// from Ĉ and its least and largest tension over the run and from the emptying on (NaN when
/// the container never emptied), with their times: the range graph of the tension along the
/// cable.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeRow {
    pub link_id: u64,
    pub origin: Origin,
    pub arc_start_m: f64,
    pub arc_end_m: f64,
    pub max_tension_n: f64,
    pub t_max_tension_s: f64,
    pub min_tension_n: f64,
    pub t_min_tension_s: f64,
    pub max_tension_after_empty_n: f64,
    pub t_max_tension_after_empty_s: f64,
    pub min_tension_after_empty_n: f64,
    pub t_min_tension_after_empty_s: f64,
}

/// One discrete event of the run (`events.csv`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EventRecord {
    pub t_s: f64,
    pub kind: String,
    pub n_links: u32,
    pub tension_c_n: f64,
}

/// Everything one run produced.
#[derive(Debug, Clone, Default)]
pub struct Run {
    pub summary: Summary,
    pub timeseries: Vec<TimeseriesRow>,
    pub snapshots: Vec<SnapshotRow>,
    pub links: Vec<LinkRecord>,
    pub events: Vec<EventRecord>,
    /// The cable frames of `replay.html` (empty where nothing is recorded).
    pub replay: crate::replay::ReplayFrames,
    /// The tension envelope per link (empty where the backend does not track it).
    pub envelope: Vec<EnvelopeRow>,
}

/// The sample grid of a run, shared by both backends (the CPU recorder and the GPU kernel's
/// `sample_times`): the output grid k·Δt up to t_end (the last clamped to t_end), and the
/// snapshot times not already on it, sorted; `true` marks a snapshot.
pub fn sample_grid(model: &crate::model::Model) -> Vec<(f64, bool)> {
    let dt = model.sim.output_interval_s;
    let t_end = model.sim.t_end_s;
    let mut samples: Vec<(f64, bool)> = (0..)
        .map(|k| k as f64 * dt)
        .take_while(|&t| t <= t_end * (1.0 + 1e-12))
        .map(|t| (t.min(t_end), false))
        .collect();
    for &t in model.sim.snapshot_times_s.iter().filter(|&&t| t <= t_end) {
        // a snapshot within rounding of a grid time marks it
        if let Some(s) = samples
            .iter_mut()
            .find(|s| (s.0 - t).abs() <= 1e-12 * (1.0 + t))
        {
            s.1 = true;
        } else {
            samples.push((t, true));
        }
    }
    samples.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    samples
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 0, 0.3, 0.6, 0.9 and t_end = 1.0 is not on the grid: the grid stops at 0.9; snapshots
    /// at 0.6 (on the grid, marked) and 0.75 (added) and 2.0 (after t_end, dropped).
    #[test]
    fn the_grid_holds_the_output_times_and_the_snapshots() {
        let mut sc = crate::scenario::Scenario::paper_example();
        sc.simulation.t_end_s = 1.0;
        sc.simulation.output_interval_s = 0.3;
        sc.simulation.snapshot_times_s = vec![0.6, 0.75, 2.0];
        let model = crate::model::Model::new(&sc).unwrap();
        let g = sample_grid(&model);
        let times: Vec<f64> = g.iter().map(|s| s.0).collect();
        let marks: Vec<bool> = g.iter().map(|s| s.1).collect();
        // k·0.3 in f64: 0.3·3 = 0.8999999999999999, compared with 1e-15 slack
        let want = [0.0, 0.3, 0.6, 0.75, 0.9];
        assert_eq!(times.len(), want.len(), "{times:?}");
        for (a, b) in times.iter().zip(want) {
            assert!((a - b).abs() < 1e-15, "{times:?}");
        }
        assert_eq!(marks, [false, false, true, true, false]);
    }
}
