//! Sampling a run: the output grid (plus snapshot times) by Hermite interpolation between
//! accepted steps, rows just before and after each event, and the summary's running metrics.
//! Maxima are taken on these samples, so they do not depend on where the steps fell.

use crate::dynamics::elastic_line::slack_links;
use crate::dynamics::rhs::Evaluation;
use crate::dynamics::Workspace;
use crate::events::EventKind;
use crate::model::{Model, TipMode};
use crate::output::summary::SummaryBuilder;
use crate::output::{EventRecord, LinkRecord, Run, SnapshotRow, TimeseriesRow};
use crate::state::{CMode, Origin, State};
use crate::trajectory::Vec3;

pub struct Recorder {
    pub record: bool,
    /// Sorted sample times: the output grid and the snapshot times.
    samples: Vec<(f64, bool)>,
    next_sample: usize,
    /// The summary's running metrics (the same rules as the kernel's).
    pub summary: SummaryBuilder,
    /// Per link id: its peak tension so far and when (NaN: no positive tension seen, the
    /// peak is 0 at the link's release).
    peaks: Vec<(f64, f64)>,
    /// Per link id: the time it spent slack in the elastic line, s.
    slack_s: Vec<f64>,
    slack_scratch: Vec<bool>,
    pub run: Run,
}

fn origin_name(o: Origin) -> &'static str {
    match o {
        Origin::Initial => "initial",
        Origin::C => "c",
        Origin::P => "p",
    }
}

/// Distance from point q to the segment [a, b].
fn segment_distance(q: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((q - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * s - q).norm()
}

impl Recorder {
    pub fn new(model: &Model, record: bool) -> Self {
        let samples = crate::output::records::sample_grid(model);
        Recorder {
            record,
            samples,
            next_sample: 0,
            summary: SummaryBuilder::new(),
            peaks: Vec::new(),
            slack_s: Vec::new(),
            slack_scratch: Vec::new(),
            run: Run::default(),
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

    /// Updates the summary's maxima, the per-link peak tensions and the clearances from an
    /// evaluation at time t that filled `ws` (kinematics and tensions). Called on every sample
    /// (the output grid and the rows around events).
    pub fn observe(
        &mut self,
        model: &Model,
        state: &State,
        t: f64,
        eval: &Evaluation,
        ws: &Workspace,
    ) {
        let n = state.modes.n_links();
        self.summary.observe_tension_c(t, eval.tension_c);
        for (k, &tk) in ws.sol.tension[..n].iter().enumerate() {
            if !tk.is_finite() {
                continue;
            }
            self.summary.observe_link_tension(tk);
            let id = state.modes.links[k].id;
            if self.peaks.len() <= id {
                self.peaks.resize(id + 1, (0.0, f64::NAN));
            }
            if tk > self.peaks[id].0 {
                self.peaks[id] = (tk, t);
            }
        }
        // Clearances: the cable more than `clearance_near_field_m` of arc length away from
        // each platform's attachment (the links at the attachment are trivially close). After
        // disconnection from C the force-free rod Ĉ→P_0 is not cable.
        let near = model.sim.clearance_near_field_m;
        let c = ws.memo.c_pos(model, t);
        let detached_c = state.modes.c_mode == CMode::Disconnected;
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
        if state.modes.p_connected {
            let mut arc = 0.0;
            while end > 0 && arc < near {
                end -= 1;
                arc += ws.len[end];
            }
        }
        let seg = |k: usize| (if k == 0 { c } else { ws.pos[k - 1] }, ws.pos[k]);
        let dist = |q: &Vec3, ks: std::ops::Range<usize>| {
            ks.map(|k| {
                let (a, b) = seg(k);
                segment_distance(q, &a, &b)
            })
            .fold(f64::INFINITY, f64::min)
        };
        let clearance_c = dist(&c, first..n);
        let clearance_p = if model.tip == TipMode::Track {
            let release = model.track.eval(model.release_param(t).0).pos;
            let from = usize::from(detached_c);
            dist(&release, from..end.max(from))
        } else {
            f64::INFINITY
        };
        self.summary.observe_clearances(clearance_c, clearance_p);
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

    /// The per-link records at the end of the run.
    pub fn finish_links(&mut self, state: &State) {
        let mut out = Vec::with_capacity(state.modes.n_links());
        for (k, l) in state.modes.links.iter().enumerate() {
            let (peak, peak_s) = self.peaks.get(l.id).copied().unwrap_or((0.0, f64::NAN));
            out.push(LinkRecord {
                link_id: l.id as u64,
                origin: l.origin,
                released_s: l.released_s,
                length_m: if k == 0 && state.modes.c_mode != CMode::Disconnected {
                    state.y[0]
                } else {
                    l.length
                },
                peak_tension_n: peak,
                peak_tension_s: if peak_s.is_nan() {
                    l.released_s
                } else {
                    peak_s
                },
                slack_s: self.slack_s.get(l.id).copied().unwrap_or(0.0),
            });
        }
        out.sort_by_key(|r| r.link_id);
        self.run.links = out;
    }
}
