//! Cable frames for the 3-D replay: the cable's points and each link's tension at a modest,
//! bounded rate, taken from the samples the recorder already evaluates (no extra evaluation).
//!
//! A frame is taken at the first output-grid sample of each `interval_s` bin, at every snapshot
//! time (pinned: the replay shows the cable exactly where `snapshots.csv` has it), and at the
//! run's last sample. The store is bounded: when it passes [`MAX_POINT_RECORDS`] points or
//! [`MAX_FRAMES`] frames, every other unpinned frame is dropped and the interval doubles, so a
//! long run keeps an even, coarser replay instead of growing without limit. Positions and
//! tensions are kept in f32: a millimetre at 10 km, far below a pixel.

use crate::trajectory::Vec3;

/// The frame spacing aimed at, s: 50 frames per simulated second (a 4 s deployment gives 200
/// frames; never finer than the output grid, on which frames are taken).
pub const TARGET_INTERVAL_S: f64 = 0.02;
/// At most this many cable points over all frames (16 bytes each: about 2 MB in the page).
pub const MAX_POINT_RECORDS: usize = 120_000;
/// At most this many frames.
pub const MAX_FRAMES: usize = 2_000;

/// The frames of one run (empty for a run that records nothing, e.g. a GPU run).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ReplayFrames {
    /// Spacing of the unpinned frames, s (doubled by each thinning).
    pub interval_s: f64,
    /// Frame times, increasing.
    pub t_s: Vec<f64>,
    /// Snapshot (and last-sample) frames, never thinned.
    pub pinned: Vec<bool>,
    /// Frame i's points are `start[i]..start[i + 1]` (len = frames + 1 once one is taken).
    pub start: Vec<u32>,
    /// Cable points, m: Ĉ first while attached, then P_0 … P_N.
    pub xyz: Vec<[f32; 3]>,
    /// Per point, the tension of the link ending there, N (the first point's entry is the
    /// tension at Ĉ: no link ends at Ĉ).
    pub tension_n: Vec<f32>,
    /// The latest grid sample not taken as a frame (becomes the last frame at the end).
    tail: Option<(f64, Vec<[f32; 3]>, Vec<f32>)>,
}

impl ReplayFrames {
    /// Frames every `max(TARGET_INTERVAL_S, output_interval_s)`.
    pub fn new(output_interval_s: f64) -> Self {
        ReplayFrames {
            interval_s: TARGET_INTERVAL_S.max(output_interval_s),
            ..ReplayFrames::default()
        }
    }

    pub fn len(&self) -> usize {
        self.t_s.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t_s.is_empty()
    }

    /// Frame i: (time, points, tensions).
    pub fn frame(&self, i: usize) -> (f64, &[[f32; 3]], &[f32]) {
        let (a, b) = (self.start[i] as usize, self.start[i + 1] as usize);
        (self.t_s[i], &self.xyz[a..b], &self.tension_n[a..b])
    }

    fn bin(&self, t: f64) -> i64 {
        // a grid time within rounding of a bin edge belongs to the bin it starts
        (t / self.interval_s + 1e-9).floor() as i64
    }

    /// Whether a grid sample at t starts a new bin (after the last frame).
    fn wants(&self, t: f64) -> bool {
        self.t_s
            .last()
            .is_none_or(|&last| self.bin(t) > self.bin(last))
    }

    /// Offers one output-grid sample: `points` with `tension_n` per point (same length).
    /// Taken as a frame when it is a snapshot or starts a new bin; else kept as the tail.
    pub fn offer(&mut self, t: f64, snapshot: bool, points: &[Vec3], tension_n: &[f64]) {
        debug_assert_eq!(points.len(), tension_n.len());
        if self.interval_s.is_nan() || self.interval_s <= 0.0 {
            return;
        }
        if !(snapshot || self.wants(t)) {
            let (tt, xyz, ten) = self.tail.get_or_insert_with(Default::default);
            *tt = t;
            xyz.clear();
            xyz.extend(points.iter().map(to_f32));
            ten.clear();
            ten.extend(tension_n.iter().map(|&x| x as f32));
            return;
        }
        self.tail = None;
        self.push(
            t,
            snapshot,
            points.iter().map(to_f32),
            tension_n.iter().map(|&x| x as f32),
        );
        if self.xyz.len() > MAX_POINT_RECORDS || self.len() > MAX_FRAMES {
            self.thin();
        }
    }

    fn push(
        &mut self,
        t: f64,
        pinned: bool,
        xyz: impl Iterator<Item = [f32; 3]>,
        ten: impl Iterator<Item = f32>,
    ) {
        if self.start.is_empty() {
            self.start.push(0);
        }
        self.xyz.extend(xyz);
        self.tension_n.extend(ten);
        self.t_s.push(t);
        self.pinned.push(pinned);
        self.start.push(self.xyz.len() as u32);
    }

    /// Doubles the interval and keeps the first unpinned frame of each new bin (and every
    /// pinned one).
    fn thin(&mut self) {
        let old = std::mem::take(self);
        *self = ReplayFrames {
            interval_s: old.interval_s * 2.0,
            ..ReplayFrames::default()
        };
        let mut last_bin = None;
        for i in 0..old.len() {
            let (t, xyz, ten) = old.frame(i);
            let pinned = old.pinned[i];
            if !pinned {
                let b = self.bin(t);
                if last_bin == Some(b) {
                    continue;
                }
                last_bin = Some(b);
            }
            self.push(t, pinned, xyz.iter().copied(), ten.iter().copied());
        }
        self.tail = old.tail;
    }

    /// Ends the recording: the last sample seen becomes the last (pinned) frame, so the replay
    /// runs to the end of the run (t_end, or the last sample before a failure).
    pub fn finish(&mut self) {
        if let Some((t, xyz, ten)) = self.tail.take() {
            self.push(t, true, xyz.into_iter(), ten.into_iter());
        }
    }
}

fn to_f32(p: &Vec3) -> [f32; 3] {
    [p.x as f32, p.y as f32, p.z as f32]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(n: usize, t: f64) -> (Vec<Vec3>, Vec<f64>) {
        let p = (0..n).map(|k| Vec3::new(k as f64, t, 0.0)).collect();
        (p, vec![t; n])
    }

    /// Output grid 5 ms, frames every 20 ms: the first sample of each 20 ms bin (0, 0.02, …,
    /// exactly on the grid here), the snapshot at 0.013 pinned besides, the last sample 0.1 at
    /// the end (it starts a bin itself, so no tail is left).
    #[test]
    fn frames_are_taken_per_bin_at_snapshots_and_at_the_end() {
        let mut f = ReplayFrames::new(0.005);
        let mut times: Vec<f64> = (0..=20).map(|k| k as f64 * 0.005).collect();
        times.push(0.013);
        times.sort_by(|a, b| a.partial_cmp(b).unwrap());
        for &t in &times {
            let (p, ten) = pts(3, t);
            f.offer(t, t == 0.013, &p, &ten);
        }
        f.finish();
        let want = [0.0, 0.013, 0.02, 0.04, 0.06, 0.08, 0.1];
        assert_eq!(f.len(), want.len(), "{:?}", f.t_s);
        for (a, b) in f.t_s.iter().zip(want) {
            // grid times k·0.005 in f64, compared with 1e-15 slack
            assert!((a - b).abs() < 1e-15, "{:?}", f.t_s);
        }
        // each frame holds what was offered at its time
        for i in 0..f.len() {
            let (t, xyz, ten) = f.frame(i);
            assert_eq!(xyz.len(), 3);
            assert_eq!(xyz[2], [2.0, t as f32, 0.0]);
            assert_eq!(ten[0], t as f32);
        }
    }

    /// A run whose last sample falls inside a bin ends with that sample as a frame.
    #[test]
    fn the_last_sample_is_the_last_frame() {
        let mut f = ReplayFrames::new(0.005);
        for k in 0..=7 {
            let t = k as f64 * 0.005;
            let (p, ten) = pts(2, t);
            f.offer(t, false, &p, &ten);
        }
        f.finish();
        assert_eq!(f.t_s.len(), 3, "{:?}", f.t_s);
        assert!((f.t_s[2] - 0.035).abs() < 1e-15);
        assert!(f.pinned[2]);
    }

    /// 10 000 samples of 100 points over 50 s: the store stays within the bound (1 200 frames
    /// of 100 points, 0.042 s apart at least, so the interval doubles from 0.02 to 0.08), the
    /// frames stay evenly spaced and the snapshot at 25.0025 s survives every thinning.
    #[test]
    fn a_long_run_is_thinned_within_the_bound() {
        let mut f = ReplayFrames::new(0.005);
        for k in 0..10_000 {
            let t = k as f64 * 0.005;
            let (p, ten) = pts(100, t);
            f.offer(t, k == 5_000, &p, &ten);
            if k == 5_000 {
                let (p, ten) = pts(100, 25.0025);
                f.offer(25.0025, true, &p, &ten);
            }
        }
        f.finish();
        assert!(f.xyz.len() <= MAX_POINT_RECORDS + 100, "{}", f.xyz.len());
        assert!(f.interval_s >= 0.08 - 1e-12, "{}", f.interval_s);
        assert!(f.t_s.contains(&25.0025));
        let gaps: Vec<f64> = f
            .t_s
            .windows(2)
            .zip(f.pinned.windows(2))
            .filter(|(_, p)| !p[0] && !p[1])
            .map(|(w, _)| w[1] - w[0])
            .collect();
        let (lo, hi) = gaps
            .iter()
            .fold((f64::INFINITY, 0.0_f64), |(a, b), &g| (a.min(g), b.max(g)));
        // unpinned neighbours one interval apart (to the 5 ms grid: a bin's first sample)
        assert!(hi - lo <= 0.005 + 1e-9, "{lo} {hi}");
        assert!(f.t_s.windows(2).all(|w| w[1] > w[0]));
    }
}
