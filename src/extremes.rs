//! Extremes located on the integrator's dense output, not read off the output grid (issue 17
//! item 3): every accepted step's end is observed (it is exact), and where an evaluation made
//! inside the step (a stage, an event-location sub-step, a sample) shows a value beyond both
//! ends and beyond the running extreme, the extremum is located by a bracketed parabolic
//! search on the step's interpolant, each probe one right-hand side evaluation (the tensions
//! come from the chain's solve).
//!
//! The observed quantities of one evaluation are a flat vector (`Values`): the link tensions
//! T_0 … T_{n−1} in chain order, then the tension at Ĉ, the clearance to Ĉ and the clearance
//! to P̄ (+∞ where there is none). Links hold both senses (maximum: the peaks; minimum:
//! compression); the tension at Ĉ its maximum; the clearances their minimum.

/// Values after the n link tensions: tension at Ĉ, clearance to Ĉ, clearance to P̄.
pub const EXTRA_VALUES: usize = 3;

/// Index of the tension at Ĉ in the values of n links.
pub fn tension_c_index(n: usize) -> usize {
    n
}

/// +1: the quantity's maximum is tracked; −1: its minimum.
pub fn senses(i: usize, n: usize) -> &'static [f64] {
    if i < n {
        &[1.0, -1.0]
    } else if i == n {
        &[1.0]
    } else {
        &[-1.0]
    }
}

/// The probes one candidate may spend (its first probe at the hint, then parabolic steps).
/// Near a smooth extremum each parabolic step roughly squares the relative error in time (the
/// value's error is quadratic in it): from a hint a few tenths of the step off, five or six
/// reach 1e−12 (tests below); where the hint is close (a stage near the extremum, as on the
/// paper example, 1.1 probes per candidate) one or two suffice.
pub const MAX_PROBES_PER_CANDIDATE: usize = 6;

/// The probes of one step at most, whatever the number of candidates (a wave crossing many
/// links at once): each probe observes every quantity, so later candidates mostly find their
/// bracket already made by earlier probes.
pub const MAX_PROBES_PER_STEP: usize = 16;

/// The evaluations made during one step attempt (stages, sub-steps, samples) with their
/// values: the hints of interior extremes. Cleared at each trial step.
#[derive(Debug, Default, Clone)]
pub struct StepLog {
    width: usize,
    times: Vec<f64>,
    values: Vec<f64>,
}

impl StepLog {
    pub fn clear(&mut self) {
        self.times.clear();
        self.values.clear();
        self.width = 0;
    }

    /// Appends one evaluation's values (an entry of another width than the first, as after
    /// a change of the chain, clears the log first).
    pub fn push(&mut self, t: f64, values: &[f64]) {
        if self.width != values.len() {
            self.clear();
            self.width = values.len();
        }
        self.times.push(t);
        self.values.extend_from_slice(values);
    }

    pub fn len(&self) -> usize {
        self.times.len()
    }

    pub fn is_empty(&self) -> bool {
        self.times.is_empty()
    }

    /// The entries of `width` values at times strictly inside (t0, t1).
    pub fn inside(&self, t0: f64, t1: f64, width: usize) -> impl Iterator<Item = (f64, &[f64])> {
        let ok = self.width == width && width > 0;
        self.times
            .iter()
            .zip(self.values.chunks(width.max(1)))
            .filter(move |(t, _)| ok && **t > t0 && **t < t1)
            .map(|(t, v)| (*t, v))
    }
}

/// An interior extremum suggested by the log: quantity `index` in sense `sense` (±1), the
/// time of its best hint, and by how much the hint passes the larger of the step's ends and
/// the running extreme (in the sense's units, > 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    pub index: usize,
    pub sense: f64,
    pub t_hint: f64,
    pub excess: f64,
}

/// The candidates of a step from (t0, v0) to (t1, v1) of n links: the quantities whose best
/// hint inside the step passes both ends and the running extreme `running(index, sense)`
/// (signed by the sense: s·extreme, −∞ when none yet) by more than `margin(index)`, largest
/// excess first. A hint is an evaluation off the accepted trajectory (a stage's state is of
/// low order), so it only points where to look: the value recorded is the probe's, on the
/// interpolant. The margin is the location's own tolerance: a hint within it of the recorded
/// value could change that value by no more than the location resolves, and where a value
/// is flat at a step's end (a tension slowly falling, a clearance at its least) the stages'
/// own error makes such hints on every step.
pub fn candidates(
    n: usize,
    (t0, v0): (f64, &[f64]),
    (t1, v1): (f64, &[f64]),
    log: &StepLog,
    running: impl Fn(usize, f64) -> f64,
    margin: impl Fn(usize) -> f64,
    out: &mut Vec<Candidate>,
) {
    out.clear();
    let width = n + EXTRA_VALUES;
    if log.is_empty() || v0.len() != width || v1.len() != width {
        return;
    }
    // The best s·v of each value and sense and its time, the log's rows outer (it is
    // row-major: one contiguous pass, where a pass per value strode through all of it), the
    // first of equal bests kept as before. The links' two senses are spelled out (s·x is x
    // and −x exactly; "finite and above b" is "above b and below +∞", b ≥ −∞).
    let mut bests = vec![[(f64::NEG_INFINITY, f64::NAN); 2]; width];
    for (t, v) in log.inside(t0, t1, width) {
        for (b, &x) in bests[..n].iter_mut().zip(&v[..n]) {
            if x > b[0].0 && x < f64::INFINITY {
                b[0] = (x, t);
            }
            if -x > b[1].0 && -x < f64::INFINITY {
                b[1] = (-x, t);
            }
        }
        for (i, b) in bests.iter_mut().enumerate().skip(n) {
            for (j, &s) in senses(i, n).iter().enumerate() {
                let x = s * v[i];
                if x.is_finite() && x > b[j].0 {
                    b[j] = (x, t);
                }
            }
        }
    }
    for i in 0..width {
        for (j, &s) in senses(i, n).iter().enumerate() {
            let (best, t_best) = bests[i][j];
            if !best.is_finite() {
                continue;
            }
            // most values pass neither end: decided before the running extreme is asked for
            // (ends ≥ the larger end, and a rounded sum is monotone, so the test below fails too)
            let end = [s * v0[i], s * v1[i]]
                .into_iter()
                .filter(|x| !x.is_nan())
                .fold(f64::NEG_INFINITY, f64::max);
            if best <= end + margin(i) {
                continue;
            }
            let ends = [s * v0[i], s * v1[i], running(i, s)]
                .into_iter()
                .filter(|x| !x.is_nan())
                .fold(f64::NEG_INFINITY, f64::max);
            if best > ends + margin(i) {
                out.push(Candidate {
                    index: i,
                    sense: s,
                    t_hint: t_best,
                    excess: best - ends,
                });
            }
        }
    }
    out.sort_by(|a, b| b.excess.total_cmp(&a.excess));
}

/// The points of one step known exactly (its ends and the probes made), sorted by time.
#[derive(Debug, Default, Clone)]
pub struct StepPoints {
    pub points: Vec<(f64, Vec<f64>)>,
}

impl StepPoints {
    pub fn new(t0: f64, v0: &[f64], t1: f64, v1: &[f64]) -> Self {
        StepPoints {
            points: vec![(t0, v0.to_vec()), (t1, v1.to_vec())],
        }
    }

    fn insert(&mut self, t: f64, v: Vec<f64>) -> usize {
        let at = self.points.partition_point(|p| p.0 < t);
        self.points.insert(at, (t, v));
        at
    }
}

/// The vertex of the parabola through (a, fa), (b, fb), (c, fc) (None when the three are on
/// a line or the points coincide).
pub fn parabola_vertex(
    (a, fa): (f64, f64),
    (b, fb): (f64, f64),
    (c, fc): (f64, f64),
) -> Option<f64> {
    let p = (b - a) * (fb - fc);
    let q = (b - c) * (fb - fa);
    let den = 2.0 * (p - q);
    if den == 0.0 || !den.is_finite() {
        return None;
    }
    let v = b - ((b - a) * p - (b - c) * q) / den;
    v.is_finite().then_some(v)
}

/// The value at t of the parabola through (a, fa), (b, fb), (c, fc) (Lagrange).
fn parabola_at((a, fa): (f64, f64), (b, fb): (f64, f64), (c, fc): (f64, f64), t: f64) -> f64 {
    fa * (t - b) * (t - c) / ((a - b) * (a - c))
        + fb * (t - a) * (t - c) / ((b - a) * (b - c))
        + fc * (t - a) * (t - b) / ((c - a) * (c - b))
}

/// A parabola's vertex this close to the best point (relative to the bracket) adds nothing:
/// the location has converged.
pub const VERTEX_AT_BEST: f64 = 1e-9;

/// 1 − 1/φ: golden section, the fallback where the parabola's vertex is outside the bracket.
pub const GOLDEN: f64 = 0.381_966_011_250_105;

/// Locates candidate `c`'s extremum among `pts`: a probe at the hint unless a known interior
/// point already passes both ends, then parabolic steps on the bracket around the best point
/// (golden section where the vertex falls outside it) until the parabola promises no more
/// than `value_tol` beyond the best point, the bracket is narrower than `time_tol`, or
/// `max_probes` are spent. `probe(t)` evaluates the values at t on the interpolant (and
/// records them). Returns the probes made.
pub fn locate<E>(
    c: &Candidate,
    pts: &mut StepPoints,
    probe: &mut dyn FnMut(f64) -> Result<Vec<f64>, E>,
    value_tol: f64,
    time_tol: f64,
    max_probes: usize,
) -> Result<usize, E> {
    let (i, s) = (c.index, c.sense);
    let val = |p: &(f64, Vec<f64>)| {
        let x = s * p.1[i];
        if x.is_nan() {
            f64::NEG_INFINITY
        } else {
            x
        }
    };
    let last = pts.points.len() - 1;
    let ends = val(&pts.points[0]).max(val(&pts.points[last]));
    let interior_best = |pts: &StepPoints| {
        let m = pts.points.len() - 1;
        (1..m).max_by(|&a, &b| val(&pts.points[a]).total_cmp(&val(&pts.points[b])))
    };
    let mut used = 0;
    let mut best = match interior_best(pts) {
        Some(b) if val(&pts.points[b]) > ends => b,
        _ => {
            if max_probes == 0 {
                return Ok(0);
            }
            let v = probe(c.t_hint)?;
            used += 1;
            let at = pts.insert(c.t_hint, v);
            if val(&pts.points[at]) <= ends {
                // the hint was the stage's error, not an extremum of the trajectory
                return Ok(used);
            }
            at
        }
    };
    while used < max_probes {
        let (l, r) = (&pts.points[best - 1], &pts.points[best + 1]);
        let (tl, tr, tm) = (l.0, r.0, pts.points[best].0);
        if tr - tl <= time_tol {
            break;
        }
        let (pl, pm, pr) = ((tl, val(l)), (tm, val(&pts.points[best])), (tr, val(r)));
        let tv = match parabola_vertex(pl, pm, pr) {
            Some(v) if v > tl && v < tr => {
                // converged: the parabola promises no more than the tolerance, or its vertex
                // is the best point itself
                if parabola_at(pl, pm, pr, v) - pm.1 <= value_tol
                    || (v - tm).abs() <= VERTEX_AT_BEST * (tr - tl)
                {
                    break;
                }
                v
            }
            // the vertex outside the bracket (or none): golden section of the larger side
            _ if tr - tm > tm - tl => tm + GOLDEN * (tr - tm),
            _ => tm - GOLDEN * (tm - tl),
        };
        let before = val(&pts.points[best]);
        let v = probe(tv)?;
        used += 1;
        let at = pts.insert(tv, v);
        if at <= best {
            best += 1;
        }
        if val(&pts.points[at]) > before {
            best = at;
        }
    }
    Ok(used)
}

/// Running extremes of one link over the run and over the window from the emptying on:
/// (value, time) of the maximum and the minimum (±∞ and NaN before any value).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkExtremes {
    pub max: (f64, f64),
    pub min: (f64, f64),
    pub max_after_empty: (f64, f64),
    pub min_after_empty: (f64, f64),
}

impl Default for LinkExtremes {
    fn default() -> Self {
        LinkExtremes {
            max: (f64::NEG_INFINITY, f64::NAN),
            min: (f64::INFINITY, f64::NAN),
            max_after_empty: (f64::NEG_INFINITY, f64::NAN),
            min_after_empty: (f64::INFINITY, f64::NAN),
        }
    }
}

impl LinkExtremes {
    /// One finite tension at t (after the emptying or not).
    pub fn observe(&mut self, t: f64, tension: f64, emptied: bool) {
        let up = |m: &mut (f64, f64)| {
            if tension > m.0 {
                *m = (tension, t)
            }
        };
        let down = |m: &mut (f64, f64)| {
            if tension < m.0 {
                *m = (tension, t)
            }
        };
        up(&mut self.max);
        down(&mut self.min);
        if emptied {
            up(&mut self.max_after_empty);
            down(&mut self.min_after_empty);
        }
    }

    /// The running extreme of the current window, signed by the sense (s·extreme): the one
    /// a new value must pass to change a recorded number.
    pub fn running(&self, sense: f64, emptied: bool) -> f64 {
        match (sense > 0.0, emptied) {
            (true, false) => self.max.0,
            (true, true) => self.max_after_empty.0,
            (false, false) => -self.min.0,
            (false, true) => -self.min_after_empty.0,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The candidates as first written (one pass per value and sense, the running extreme
    /// asked for every value): the oracle of the faster `candidates`.
    fn candidates_oracle(
        n: usize,
        (t0, v0): (f64, &[f64]),
        (t1, v1): (f64, &[f64]),
        log: &StepLog,
        running: impl Fn(usize, f64) -> f64,
        margin: impl Fn(usize) -> f64,
    ) -> Vec<Candidate> {
        let mut out = vec![];
        let width = n + EXTRA_VALUES;
        let mut bests = vec![[(f64::NEG_INFINITY, f64::NAN); 2]; width];
        for (t, v) in log.inside(t0, t1, width) {
            for ((i, b), &x) in bests.iter_mut().enumerate().zip(&v[..width]) {
                for (j, &s) in senses(i, n).iter().enumerate() {
                    let x = s * x;
                    if x.is_finite() && x > b[j].0 {
                        b[j] = (x, t);
                    }
                }
            }
        }
        for i in 0..width {
            for (j, &s) in senses(i, n).iter().enumerate() {
                let (best, t_best) = bests[i][j];
                if !best.is_finite() {
                    continue;
                }
                let ends = [s * v0[i], s * v1[i], running(i, s)]
                    .into_iter()
                    .filter(|x| !x.is_nan())
                    .fold(f64::NEG_INFINITY, f64::max);
                if best > ends + margin(i) {
                    out.push(Candidate {
                        index: i,
                        sense: s,
                        t_hint: t_best,
                        excess: best - ends,
                    });
                }
            }
        }
        out.sort_by(|a, b| b.excess.total_cmp(&a.excess));
        out
    }

    /// The same candidates, bit for bit and in the same order, as the oracle on random logs
    /// with ties, NaN, ±∞, NaN ends and running extremes, and margins of 0 to 0.3: the
    /// short cut (no running extreme asked where a hint passes neither end) and the spelled-out
    /// senses change no decision.
    #[test]
    fn candidates_equal_the_oracles() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(17);
        let mut found = 0;
        for case in 0..2000 {
            let n = rng.gen_range(1..12);
            let width = n + EXTRA_VALUES;
            let value = |rng: &mut rand_chacha::ChaCha8Rng| match rng.gen_range(0..40) {
                0 => f64::NAN,
                1 => f64::INFINITY,
                2 => f64::NEG_INFINITY,
                3..=8 => 0.5, // ties
                _ => rng.gen_range(-1.0..1.0),
            };
            let v0: Vec<f64> = (0..width).map(|_| value(&mut rng)).collect();
            let v1: Vec<f64> = (0..width).map(|_| value(&mut rng)).collect();
            let mut log = StepLog::default();
            for _ in 0..rng.gen_range(0..8) {
                let t = rng.gen_range(-0.2..1.2);
                let row: Vec<f64> = (0..width).map(|_| value(&mut rng)).collect();
                log.push(t, &row);
            }
            let run: Vec<f64> = (0..2 * width).map(|_| value(&mut rng)).collect();
            let running = |i: usize, s: f64| run[2 * i + usize::from(s < 0.0)];
            let margins: Vec<f64> = (0..width).map(|_| rng.gen_range(0.0..0.3)).collect();
            let margin = |i: usize| margins[i];
            let want = candidates_oracle(n, (0.0, &v0), (1.0, &v1), &log, running, margin);
            let mut got = vec![];
            candidates(n, (0.0, &v0), (1.0, &v1), &log, running, margin, &mut got);
            let bits = |c: &[Candidate]| {
                c.iter()
                    .map(|c| {
                        (
                            c.index,
                            c.sense.to_bits(),
                            c.t_hint.to_bits(),
                            c.excess.to_bits(),
                        )
                    })
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&got), bits(&want), "case {case}");
            found += want.len();
        }
        assert!(
            found > 100,
            "{found} candidates in all: the cases exercise too little"
        );
    }

    /// The vertex of a parabola through three of its points is its vertex (exact to
    /// rounding: 1e−12 on unit-sized data).
    #[test]
    fn parabola_vertex_of_a_parabola() {
        let f = |t: f64| -3.0 * (t - 0.37) * (t - 0.37) + 2.0;
        let v = parabola_vertex((0.0, f(0.0)), (0.5, f(0.5)), (1.0, f(1.0))).unwrap();
        assert!((v - 0.37).abs() < 1e-12, "{v}");
        assert!(parabola_vertex((0.0, 1.0), (0.5, 2.0), (1.0, 3.0)).is_none());
    }

    /// One quantity sin(ω t) over a step [0, 1] whose ends are below its peak 1 at
    /// t* = π/(2ω) = 0.6: the search from a hint 0.1 off finds the peak to 1e−12 (a parabola
    /// near a smooth maximum converges superlinearly; the value error is quadratic in the
    /// time error) within the per-candidate probes.
    #[test]
    fn locate_finds_a_smooth_interior_maximum() {
        let w = std::f64::consts::FRAC_PI_2 / 0.6;
        // one link: values [T_0, tension at Ĉ, clearance C, clearance P]
        let vals = |t: f64| vec![(w * t).sin(), 0.0, 1.0, 1.0];
        let mut pts = StepPoints::new(0.0, &vals(0.0), 1.0, &vals(1.0));
        let mut probes = vec![];
        let mut probe = |t: f64| -> Result<Vec<f64>, ()> {
            probes.push(t);
            Ok(vals(t))
        };
        let c = Candidate {
            index: 0,
            sense: 1.0,
            t_hint: 0.5,
            excess: 0.1,
        };
        let used = locate(
            &c,
            &mut pts,
            &mut probe,
            1e-13,
            1e-12,
            MAX_PROBES_PER_CANDIDATE,
        )
        .unwrap();
        let best = pts.points.iter().map(|p| p.1[0]).fold(f64::MIN, f64::max);
        assert!(used <= MAX_PROBES_PER_CANDIDATE);
        assert!(
            1.0 - best < 1e-12,
            "peak {best} after {used} probes at {probes:?}"
        );
    }

    /// A minimum (sense −1) of cos over a step, with the hint at the far end of the bracket:
    /// found to 1e−12 (an independent run of the same iteration took 6 probes).
    #[test]
    fn locate_finds_an_interior_minimum() {
        let vals = |t: f64| vec![(4.0 * t).cos(), 0.0, 1.0, 1.0];
        // cos(4t) has its minimum −1 at t = π/4 ≈ 0.785 in [0, 1]
        let mut pts = StepPoints::new(0.0, &vals(0.0), 1.0, &vals(1.0));
        let mut probe = |t: f64| -> Result<Vec<f64>, ()> { Ok(vals(t)) };
        let c = Candidate {
            index: 0,
            sense: -1.0,
            t_hint: 0.9,
            excess: 0.1,
        };
        locate(
            &c,
            &mut pts,
            &mut probe,
            1e-13,
            1e-12,
            MAX_PROBES_PER_CANDIDATE,
        )
        .unwrap();
        let best = pts.points.iter().map(|p| p.1[0]).fold(f64::MAX, f64::min);
        assert!(best + 1.0 < 1e-12, "min {best}");
    }

    /// A hint that the trajectory does not confirm (monotone over the step) costs one probe
    /// and records nothing new.
    #[test]
    fn a_false_hint_costs_one_probe() {
        let vals = |t: f64| vec![t, 0.0, 1.0, 1.0];
        let mut pts = StepPoints::new(0.0, &vals(0.0), 1.0, &vals(1.0));
        let mut probe = |t: f64| -> Result<Vec<f64>, ()> { Ok(vals(t)) };
        let c = Candidate {
            index: 0,
            sense: 1.0,
            t_hint: 0.9,
            excess: 0.1,
        };
        let used = locate(&c, &mut pts, &mut probe, 1e-12, 1e-12, 4).unwrap();
        assert_eq!(used, 1);
    }

    /// Candidates: a hint above both ends and the running maximum is one; a hint below the
    /// running maximum is none (it could change no recorded number); a minimum hint below
    /// both ends is one, and the tension at Ĉ has no minimum candidate.
    #[test]
    fn candidates_need_a_hint_beyond_the_ends_and_the_running_extreme() {
        let n = 1;
        let mut log = StepLog::default();
        // T_0, T_C, clearance C, clearance P
        log.push(0.5, &[3.0, -5.0, 0.2, f64::INFINITY]);
        log.push(1.5, &[99.0, 99.0, 0.0, 0.0]); // outside the step: ignored
        let v0 = [1.0, 1.0, 0.5, f64::INFINITY];
        let v1 = [2.0, 2.0, 0.5, f64::INFINITY];
        let mut out = vec![];
        let none = |_, _| f64::NEG_INFINITY;
        candidates(n, (0.0, &v0), (1.0, &v1), &log, none, |_| 0.0, &mut out);
        // T_0 max (3 > 2), clearance C min (0.2 < 0.5); T_C's −5 is no maximum
        assert_eq!(out.len(), 2, "{out:?}");
        assert!(out
            .iter()
            .any(|c| (c.index, c.sense) == (0, 1.0) && (c.excess - 1.0).abs() < 1e-15));
        assert!(out
            .iter()
            .any(|c| (c.index, c.sense) == (2, -1.0) && (c.excess - 0.3).abs() < 1e-15));
        // a running maximum of 5 hides the T_0 hint
        candidates(
            n,
            (0.0, &v0),
            (1.0, &v1),
            &log,
            |i, s| {
                if i == 0 && s > 0.0 {
                    5.0
                } else {
                    f64::NEG_INFINITY
                }
            },
            |_| 0.0,
            &mut out,
        );
        assert!(out.iter().all(|c| c.index != 0 || c.sense < 0.0), "{out:?}");
        // a margin of 1 hides the T_0 hint, which passes the ends by exactly 1
        candidates(n, (0.0, &v0), (1.0, &v1), &log, none, |_| 1.0, &mut out);
        assert!(out.iter().all(|c| c.index != 0), "{out:?}");
    }

    #[test]
    fn link_extremes_keep_both_windows() {
        let mut e = LinkExtremes::default();
        e.observe(0.1, 5.0, false);
        e.observe(0.2, -1.0, false);
        e.observe(0.3, 2.0, true);
        assert_eq!(e.max, (5.0, 0.1));
        assert_eq!(e.min, (-1.0, 0.2));
        assert_eq!(e.max_after_empty, (2.0, 0.3));
        assert_eq!(e.min_after_empty, (2.0, 0.3));
        assert_eq!(e.running(1.0, true), 2.0);
        assert_eq!(e.running(-1.0, false), 1.0);
    }
}
