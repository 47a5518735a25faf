//! Sampling a run: the output grid (plus snapshot times) by Hermite interpolation between
//! accepted steps, rows just before and after each event, and the summary's running
//! extremes, observed on these samples, on every accepted step's end and on the probes that
//! locate interior extremes (`crate::extremes`), so that they do not depend on the output
//! interval.

use crate::clearance::Chain;
use crate::dynamics::elastic_line::slack_links;
use crate::dynamics::Evaluation;
use crate::dynamics::Workspace;
use crate::events::EventKind;
use crate::extremes::{tension_c_index, LinkExtremes, EXTRA_VALUES};
use crate::model::{Model, TipMode};
use crate::output::summary::SummaryBuilder;
use crate::output::{EnvelopeRow, EventRecord, LinkRecord, Run, SnapshotRow, TimeseriesRow};
use crate::state::{CMode, Modes, Origin, State};
use crate::trajectory::Vec3;

pub struct Recorder {
    pub record: bool,
    /// Sorted sample times: the output grid and the snapshot times.
    samples: Vec<(f64, bool)>,
    next_sample: usize,
    /// The summary's running metrics (the same rules as the kernel's).
    pub summary: SummaryBuilder,
    /// Per link id: its running extremes over the run and from the emptying on (links.csv's
    /// peaks, envelope.csv).
    envelope: Vec<LinkExtremes>,
    /// Scratch of one evaluation's values.
    scratch: Vec<f64>,
    /// Per link id: the time it spent slack in the elastic line, s.
    slack_s: Vec<f64>,
    slack_scratch: Vec<bool>,
    pub run: Run,
    /// Scratch of a replay frame's points and tensions (reused every sample).
    frame_points: Vec<Vec3>,
    frame_tension: Vec<f64>,
}

fn origin_name(o: Origin) -> &'static str {
    match o {
        Origin::Initial => "initial",
        Origin::C => "c",
        Origin::P => "p",
    }
}

/// The least distances at time t between the cable and Ĉ / P̄ (+∞: none) from an
/// evaluation's kinematics in `ws`: the cable more than `clearance_near_field_m` of arc
/// length away from each platform's attachment (the links at the attachment are trivially
/// close). After disconnection from C the force-free rod Ĉ→P_0 is not cable.
pub fn clearances(model: &Model, modes: &Modes, t: f64, ws: &Workspace) -> (f64, f64) {
    let n = modes.n_links();
    let near = model.sim.clearance_near_field_m;
    let c = ws.memo.c_pos(model, t);
    let detached_c = modes.c_mode == CMode::Disconnected;
    // segments k (from P_{k−1}, or Ĉ, to P_k) kept for C: past the near field of Ĉ
    let mut first = usize::from(detached_c);
    if !detached_c {
        let mut arc = 0.0;
        while first < n && arc < near {
            arc += ws.len[first];
            first += 1;
        }
    }
    // … and for P: those with at least the near field of cable between them and the tip
    let mut end = n;
    if modes.p_connected {
        let mut arc = 0.0;
        while end > 0 && arc < near {
            end -= 1;
            arc += ws.len[end];
        }
    }
    // Squared distances, one square root at the end: sqrt is monotone and correctly rounded,
    // so √(min d²) is min √(d²) bit for bit (crate::clearance: every segment measured).
    let release = (model.tip == TipMode::Track).then(|| ws.memo.release_pos(model, t));
    let from = usize::from(detached_c);
    let (for_c, for_p) = (first..n, from..end.max(from));
    let chain = Chain {
        start: c,
        pos: &ws.pos[..n],
    };
    let least_c = chain.least_distance_squared(&c, for_c);
    let least_p = release
        .as_ref()
        .map_or(f64::INFINITY, |q| chain.least_distance_squared(q, for_p));
    let clearance_c = least_c.sqrt();
    let clearance_p = if release.is_some() {
        least_p.sqrt()
    } else {
        f64::INFINITY
    };
    (clearance_c, clearance_p)
}

/// The observed values of an evaluation at t that filled `ws`, into `out`
/// ([`crate::extremes`]): the link tensions T_0 … T_{n−1}, the tension at Ĉ, the clearances
/// to Ĉ and P̄.
pub fn values_of(
    model: &Model,
    modes: &Modes,
    t: f64,
    eval: &Evaluation,
    ws: &Workspace,
    out: &mut Vec<f64>,
) {
    let n = modes.n_links();
    out.clear();
    out.extend_from_slice(&ws.sol.tension[..n]);
    let (c, p) = clearances(model, modes, t, ws);
    out.extend_from_slice(&[eval.tension_c, c, p]);
    debug_assert_eq!(out.len(), n + EXTRA_VALUES);
}

impl Recorder {
    pub fn new(model: &Model, record: bool) -> Self {
        let samples = crate::output::records::sample_grid(model);
        Recorder {
            record,
            samples,
            next_sample: 0,
            summary: SummaryBuilder::new(),
            envelope: Vec::new(),
            scratch: Vec::new(),
            slack_s: Vec::new(),
            slack_scratch: Vec::new(),
            run: Run {
                replay: crate::replay::ReplayFrames::new(model.sim.output_interval_s),
                ..Run::default()
            },
            frame_points: Vec::new(),
            frame_tension: Vec::new(),
        }
    }

    /// How many sample times in (ta, tb] are not yet recorded: they are
    /// [`Recorder::pending_sample`] 0 to this (no list is built per step).
    pub fn pending_count(&self, tb: f64) -> usize {
        self.samples[self.next_sample..]
            .iter()
            .take_while(|s| s.0 <= tb)
            .count()
    }

    /// The i-th pending sample: (time, whether a snapshot is taken).
    pub fn pending_sample(&self, i: usize) -> (f64, bool) {
        self.samples[self.next_sample + i]
    }

    pub fn mark_sampled(&mut self, n: usize) {
        self.next_sample += n;
    }

    /// Updates the summary's extremes, the per-link envelope and the clearances from an
    /// evaluation at time t that filled `ws` (kinematics and tensions). Called on every sample
    /// (the output grid and the rows around events); the accepted steps' ends and the probes
    /// of located extremes go through [`Recorder::observe_values`].
    pub fn observe(
        &mut self,
        model: &Model,
        state: &State,
        t: f64,
        eval: &Evaluation,
        ws: &Workspace,
    ) {
        let mut v = std::mem::take(&mut self.scratch);
        values_of(model, &state.modes, t, eval, ws, &mut v);
        self.observe_values(&state.modes, t, &v);
        self.scratch = v;
    }

    /// Folds one evaluation's values ([`values_of`]: the link tensions in chain order, the
    /// tension at Ĉ, the clearances) at time t into the running extremes.
    pub fn observe_values(&mut self, modes: &Modes, t: f64, v: &[f64]) {
        let n = modes.n_links();
        let emptied = self.summary.emptied();
        self.summary.observe_tension_c(t, v[tension_c_index(n)]);
        for (k, &tk) in v[..n].iter().enumerate() {
            if !tk.is_finite() {
                continue;
            }
            let id = modes.links[k].id;
            self.summary.observe_link_tension(t, id as u64, tk);
            if self.envelope.len() <= id {
                self.envelope.resize(id + 1, LinkExtremes::default());
            }
            self.envelope[id].observe(t, tk, emptied);
        }
        self.summary.observe_clearances(v[n + 1], v[n + 2]);
    }

    /// The running extreme of quantity `i` of the values of `modes`' links in sense `sense`,
    /// signed (s·extreme): what an interior value must pass to change a recorded number
    /// ([`crate::extremes::candidates`]).
    pub fn running(&self, modes: &Modes, i: usize, sense: f64) -> f64 {
        let n = modes.n_links();
        let m = self.summary.metrics();
        if i < n && sense < 0.0 {
            // a link's least tension is located where it would set the run's least
            // (min_tension_n, the compression); elsewhere the envelope's minima are those
            // of the step ends, samples and probes: every link's record low on every wave
            // cost 20 % more evaluations on the paper example for a curve no sweep reads
            return -m.min_tension_n;
        }
        if i < n {
            let id = modes.links[i].id;
            let emptied = self.summary.emptied();
            return self
                .envelope
                .get(id)
                .map_or(f64::NEG_INFINITY, |e| e.running(sense, emptied));
        }
        match i - n {
            0 => m.max_tension_c_n,
            1 => -m.min_clearance_c_m,
            _ => -m.min_clearance_p_m,
        }
    }

    /// Records one sample of the state at time t whose evaluation filled `ws` (kinematics and
    /// tensions). `event` is "" on the grid.
    #[allow(clippy::too_many_arguments)]
    pub fn sample(
        &mut self,
        model: &Model,
        state: &State,
        t: f64,
        y: &[f64],
        eval: &Evaluation,
        ws: &Workspace,
        event: &str,
        snapshot: bool,
    ) {
        self.observe(model, state, t, eval, ws);
        let n = state.modes.n_links();
        let tc = eval.tension_c;
        let max_t = ws.sol.tension[..n]
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0_f64, f64::max);
        if !self.record {
            return;
        }
        self.run.timeseries.push(TimeseriesRow {
            t_s: t,
            tension_c_n: tc,
            payout_c_m: if state.modes.c_mode == CMode::Paying {
                state.modes.payout_committed + y[0] - state.modes.links[0].length
            } else {
                state.modes.payout_committed
            },
            links_c: state.modes.released_c,
            links_p: state.modes.released_p,
            max_tension_n: max_t,
            n_links: n as u32,
            first_link_m: ws.len[0],
            first_link_rate_mps: y[1],
            release_speed_mps: eval.release_speed,
            tip_drift_m: eval.tip_drift,
            event: event.to_string(),
            wind_seen_mps: wind_seen(model, state, t, ws),
        });
        if snapshot {
            let detached = state.modes.c_mode == CMode::Disconnected;
            let c = ws.memo.c_pos(model, t);
            for (k, p) in std::iter::once(&c).chain(&ws.pos[..n]).enumerate() {
                // after disconnection from C the rod Ĉ→P_0 is no cable: the cable starts at P_0
                if detached && k == 0 {
                    continue;
                }
                let (link_id, origin) = if k == 0 {
                    (-1, "c_point")
                } else {
                    let l = &state.modes.links[k - 1];
                    (l.id as i64, origin_name(l.origin))
                };
                self.run.snapshots.push(SnapshotRow {
                    t_s: t,
                    point: k as u32,
                    link_id,
                    origin: origin.to_string(),
                    x_m: p.x,
                    y_m: p.y,
                    z_m: p.z,
                });
            }
        }
        if event.is_empty() {
            self.offer_replay_frame(model, state, t, tc, ws, snapshot);
        }
    }

    /// Offers the grid sample to the replay's frames: the snapshot's points (Ĉ first while
    /// attached) and per point the tension of the link ending there (at Ĉ: the tension at Ĉ).
    fn offer_replay_frame(
        &mut self,
        model: &Model,
        state: &State,
        t: f64,
        tension_c: f64,
        ws: &Workspace,
        snapshot: bool,
    ) {
        let n = state.modes.n_links();
        let detached = state.modes.c_mode == CMode::Disconnected;
        let (points, tension) = (&mut self.frame_points, &mut self.frame_tension);
        points.clear();
        tension.clear();
        if !detached {
            points.push(ws.memo.c_pos(model, t));
            tension.push(tension_c);
        }
        points.extend_from_slice(&ws.pos[..n]);
        tension.extend_from_slice(&ws.sol.tension[..n]);
        self.run.replay.offer(t, snapshot, points, tension);
    }

    /// An accepted step of the elastic line of length `h` ending at (t, y): every link with
    /// a slack segment there has been slack for the step (to the step size: the steps are
    /// a wave transit of a segment, ~0.1 ms, where the line is slack for tens of ms).
    pub fn observe_slack(&mut self, model: &Model, state: &State, h: f64, t: f64, y: &[f64]) {
        let mut slack = std::mem::take(&mut self.slack_scratch);
        slack_links(model, &state.modes, t, y, &mut slack);
        for (k, &is_slack) in slack.iter().enumerate() {
            let id = state.modes.links[k].id;
            if self.slack_s.len() <= id {
                self.slack_s.resize(id + 1, 0.0);
            }
            if is_slack {
                self.slack_s[id] += h;
            }
        }
        self.slack_scratch = slack;
    }

    pub fn event(&mut self, t: f64, kind: EventKind, state: &State, tension_c: f64) {
        if kind == EventKind::ContainerEmpty {
            // the emptying's own rows: "before:" counted before, "after:" from here on
            self.summary.mark_emptied();
        }
        self.run.events.push(EventRecord {
            t_s: t,
            kind: kind.name().to_string(),
            n_links: state.modes.n_links() as u32,
            tension_c_n: tension_c,
        });
    }

    /// The per-link records at the end of the run (links.csv: the peak is 0 at the link's
    /// release when it never carried tension) and the envelope, per link in chain order from
    /// Ĉ with its arc length (envelope.csv); the summary's link and arc length of the overall
    /// maximum.
    pub fn finish_links(&mut self, state: &State) {
        let mut out = Vec::with_capacity(state.modes.n_links());
        let mut env = Vec::with_capacity(state.modes.n_links());
        let mut arc = 0.0;
        for (k, l) in state.modes.links.iter().enumerate() {
            let e = self.envelope.get(l.id).copied().unwrap_or_default();
            let (peak, peak_s) = if e.max.0 > 0.0 {
                e.max
            } else {
                (0.0, l.released_s)
            };
            let length_m = if k == 0 && state.modes.c_mode != CMode::Disconnected {
                state.y[0]
            } else {
                l.length
            };
            out.push(LinkRecord {
                link_id: l.id as u64,
                origin: l.origin,
                released_s: l.released_s,
                length_m,
                peak_tension_n: peak,
                peak_tension_s: peak_s,
                slack_s: self.slack_s.get(l.id).copied().unwrap_or(0.0),
            });
            let none = |v: (f64, f64)| {
                if v.0.is_finite() {
                    v
                } else {
                    (f64::NAN, f64::NAN)
                }
            };
            let (max, min) = (none(e.max), none(e.min));
            let (max_a, min_a) = (none(e.max_after_empty), none(e.min_after_empty));
            env.push(EnvelopeRow {
                link_id: l.id as u64,
                origin: l.origin,
                arc_start_m: arc,
                arc_end_m: arc + length_m,
                max_tension_n: max.0,
                t_max_tension_s: max.1,
                min_tension_n: min.0,
                t_min_tension_s: min.1,
                max_tension_after_empty_n: max_a.0,
                t_max_tension_after_empty_s: max_a.1,
                min_tension_after_empty_n: min_a.0,
                t_min_tension_after_empty_s: min_a.1,
            });
            arc += length_m;
        }
        out.sort_by_key(|r| r.link_id);
        self.run.links = out;
        self.run.envelope = env;
    }
}

/// The wind at Ĉ, at the point half way along the cable (by arc length, from Ĉ, or from P_0
/// after disconnection from C) and at the tip, exactly from the field (None when constant).
fn wind_seen(model: &Model, state: &State, t: f64, ws: &Workspace) -> Option<[f64; 9]> {
    let field = &model.wind_field;
    if field.is_constant() {
        return None;
    }
    let n = state.modes.n_links();
    let c = ws.memo.c_pos(model, t);
    let detached = state.modes.c_mode == CMode::Disconnected;
    let first = usize::from(detached && n > 1);
    let start = if first == 1 { ws.pos[0] } else { c };
    let total: f64 = ws.len[first..n].iter().sum();
    let (mut s, mut from, mut mid) = (0.0, start, ws.pos[n - 1]);
    for k in first..n {
        if s + ws.len[k] >= 0.5 * total {
            let f = if ws.len[k] > 0.0 {
                (0.5 * total - s) / ws.len[k]
            } else {
                0.0
            };
            mid = from + (ws.pos[k] - from) * f;
            break;
        }
        s += ws.len[k];
        from = ws.pos[k];
    }
    let mut out = [0.0; 9];
    for (i, x) in [c, mid, ws.pos[n - 1]].iter().enumerate() {
        let v = field.velocity(x, t);
        out[3 * i..3 * i + 3].copy_from_slice(&[v.x, v.y, v.z]);
    }
    Some(out)
}
