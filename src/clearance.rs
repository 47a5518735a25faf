//! The least distance from a point to a chain of segments (the recorder's clearances between
//! the cable and Ĉ / P̄), by branch and bound along the chain, with the same value, bit for
//! bit, as the scan of every segment.
//!
//! Every segment of the chain is at most `reach` long, so a point of the segment j places
//! further along the walk is within j · reach (by arc length, hence in space) of the far end
//! of the segment just measured. When that end is d away from the point and the least distance
//! found so far is m, the next ⌊(d − m)/reach⌋ segments are all farther than m and cannot
//! change the minimum: they are skipped unmeasured. A cable running away from the point (the
//! usual case: it leaves Ĉ, it arrives at P̄) is so measured at a few segments, each skip
//! about as long as the distance already reached; where the cable lies along the point (a
//! loop) every segment is still measured. A small slack (1e−9 relative) covers rounding, so a
//! skipped segment's computed distance is never below the least one: the minimum, an exact
//! operation whatever the order, is the full scan's. A segment that is not finite turns the
//! skips off (the bound along the chain would not hold across it).

use crate::trajectory::Vec3;
use std::ops::Range;

/// Squared distance from point q to the segment [a, a + ab] (|ab|² = len2 given); its square
/// root is the distance (nalgebra's norm is the square root of norm_squared).
#[inline(always)]
pub fn segment_distance_squared(q: &Vec3, a: &Vec3, ab: &Vec3, len2: f64) -> f64 {
    let s = if len2 > 0.0 {
        ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * s - q).norm_squared()
}

/// The chain: vertex 0 is `start`, vertex k + 1 is `pos[k]`; segment k joins vertex k to
/// vertex k + 1 (segment 0: from Ĉ to P_0).
#[derive(Debug, Clone, Copy)]
pub struct Chain<'a> {
    pub start: Vec3,
    pub pos: &'a [Vec3],
}

/// Which end of the range the walk starts from (the end nearest the point, where the least
/// distance likely is: Ĉ's end for Ĉ, the tip's for P̄).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Walk {
    FromStart,
    FromEnd,
}

impl Chain<'_> {
    #[inline(always)]
    fn vertex(&self, i: usize) -> Vec3 {
        if i == 0 {
            self.start
        } else {
            self.pos[i - 1]
        }
    }

    /// An upper bound of the length of every segment in `segs` (slightly above the longest);
    /// not finite when a segment is not (then nothing is skipped: the bound along the chain
    /// would not hold across it). One packed pass: the squared lengths' maximum, and their sum
    /// only to see a NaN or ∞ (f64::max drops a NaN).
    pub fn reach(&self, segs: Range<usize>) -> f64 {
        if segs.is_empty() {
            return 0.0;
        }
        let len2 = |a: &Vec3, b: &Vec3| (b - a).norm_squared();
        let first = len2(&self.vertex(segs.start), &self.pos[segs.start]);
        let (mut longest2, mut sum) = (first, first);
        for w in self.pos[segs.start..segs.end].windows(2) {
            let l2 = len2(&w[0], &w[1]);
            longest2 = longest2.max(l2);
            sum += l2;
        }
        if sum.is_finite() {
            longest2.sqrt() * (1.0 + 1e-9)
        } else {
            f64::NAN
        }
    }

    /// The least squared distance from q to the segments `segs` (+∞ when empty), `reach` an
    /// upper bound of their lengths ([`Chain::reach`]), walked as `walk` says.
    pub fn least_distance_squared(
        &self,
        q: &Vec3,
        segs: Range<usize>,
        reach: f64,
        walk: Walk,
    ) -> f64 {
        self.walk(q, segs, reach, walk).0
    }

    /// [`Chain::least_distance_squared`] and the number of segments measured.
    #[inline(always)]
    fn walk(&self, q: &Vec3, segs: Range<usize>, reach: f64, walk: Walk) -> (f64, usize) {
        let count = segs.end.saturating_sub(segs.start);
        let skips = reach.is_finite() && reach > 0.0;
        let mut best = f64::INFINITY;
        let (mut i, mut measured) = (0, 0);
        while i < count {
            let k = match walk {
                Walk::FromStart => segs.start + i,
                Walk::FromEnd => segs.end - 1 - i,
            };
            let (a, b) = (self.vertex(k), self.pos[k]);
            let ab = b - a;
            best = best.min(segment_distance_squared(q, &a, &ab, ab.norm_squared()));
            i += 1;
            measured += 1;
            if !skips || i == count {
                continue;
            }
            // the j-th segment next in the walk lies within j · reach of this one's far end
            let far = if walk == Walk::FromStart { b } else { a };
            let d_far = (far - q).norm();
            let budget = d_far - best.sqrt() - 1e-9 * (1.0 + d_far);
            if budget > 0.0 {
                // ⌊budget / reach⌋ by truncation (positive; `as` saturates), at most what is left
                let skip = (budget / reach) as usize;
                i += skip.min(count - i);
            }
        }
        (best, measured)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The oracle: every segment measured.
    fn scan(chain: &Chain, q: &Vec3, segs: Range<usize>) -> f64 {
        segs.map(|k| {
            let a = chain.vertex(k);
            let ab = chain.pos[k] - a;
            segment_distance_squared(q, &a, &ab, ab.norm_squared())
        })
        .fold(f64::INFINITY, f64::min)
    }

    /// Random chains of unit-ish links: straight-ish (a cable leaving the point), coiled
    /// (a loop around it), and with repeated vertices (zero-length links).
    fn chain_points(rng: &mut ChaCha8Rng, n: usize, shape: u32) -> (Vec3, Vec<Vec3>) {
        let start = Vec3::new(rng.gen_range(-5.0..5.0), 0.0, rng.gen_range(-5.0..5.0));
        let mut p = start;
        let mut pos = Vec::with_capacity(n);
        for k in 0..n {
            let step = match shape {
                0 => Vec3::new(1.0, rng.gen_range(-0.3..0.3), rng.gen_range(-0.3..0.3)),
                1 => {
                    let a = k as f64 * 0.2;
                    Vec3::new(a.cos(), a.sin(), rng.gen_range(-0.05..0.05))
                }
                _ if k % 3 == 0 => Vec3::zeros(),
                _ => Vec3::new(
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                    rng.gen_range(-1.0..1.0),
                ),
            };
            p += step * rng.gen_range(0.5..2.0);
            pos.push(p);
        }
        (start, pos)
    }

    /// Bit for bit the full scan's minimum, from either end, over random sub-ranges, points
    /// and chain shapes (an inexact skip shows as a larger value somewhere in 3 000 cases).
    #[test]
    fn the_walk_gives_the_scans_minimum_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        // segments in all and segments measured, on the straight-ish chains (shape 0)
        let (mut total, mut measured) = (0, 0);
        for case in 0..3000 {
            let n = rng.gen_range(1..200);
            let (start, pos) = chain_points(&mut rng, n, case % 3);
            let chain = Chain { start, pos: &pos };
            let lo = rng.gen_range(0..n);
            let hi = rng.gen_range(lo..=n);
            let q = if case % 2 == 0 {
                start + Vec3::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), 0.5)
            } else {
                pos[n - 1] + Vec3::new(0.3, rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0))
            };
            let reach = chain.reach(lo..hi);
            let want = scan(&chain, &q, lo..hi);
            for walk in [Walk::FromStart, Walk::FromEnd] {
                let (got, m) = chain.walk(&q, lo..hi, reach, walk);
                assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "case {case} {walk:?} {lo}..{hi}"
                );
                if case % 3 == 0 {
                    (total, measured) = (total + hi - lo, measured + m);
                }
            }
        }
        // the skips are exercised (were nothing skipped, the test would prove nothing): 40 %
        // of the segments are skipped here, half the walks starting from the far end
        assert!(
            4 * measured < 3 * total,
            "{measured} of {total} segments measured"
        );
    }

    /// A straight cable leaving the point is measured at a few segments, not at each.
    #[test]
    fn a_cable_leaving_the_point_is_measured_at_few_segments() {
        let pos: Vec<Vec3> = (1..=500).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
        let chain = Chain {
            start: Vec3::zeros(),
            pos: &pos,
        };
        let q = Vec3::new(-0.5, 1.0, 0.0);
        let reach = chain.reach(0..500);
        let (least, measured) = chain.walk(&q, 0..500, reach, Walk::FromStart);
        assert!(measured <= 12, "{measured} segments measured");
        assert_eq!(least.to_bits(), scan(&chain, &q, 0..500).to_bits());
        // from the far end the walk measures more (the distance falls on its way) but gives
        // the same value
        let (back, _) = chain.walk(&q, 0..500, reach, Walk::FromEnd);
        assert_eq!(back.to_bits(), least.to_bits());
    }

    /// A non-finite vertex: nothing is skipped (the bound along the chain does not hold across
    /// it) and the minimum is the scan's (which drops the NaN distances), here on the part of
    /// the chain that comes back near the point beyond it.
    #[test]
    fn a_non_finite_vertex_disables_the_skips() {
        let mut pos: Vec<Vec3> = (1..=50).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
        pos[20] = Vec3::new(f64::NAN, 0.0, 0.0);
        pos[30] = Vec3::new(1.0, 0.5, 0.0); // the far part comes back near the point
        let chain = Chain {
            start: Vec3::zeros(),
            pos: &pos,
        };
        let q = Vec3::new(0.0, 0.6, 0.0);
        let reach = chain.reach(0..50);
        assert!(!reach.is_finite());
        for walk in [Walk::FromStart, Walk::FromEnd] {
            let got = chain.least_distance_squared(&q, 0..50, reach, walk);
            assert_eq!(got.to_bits(), scan(&chain, &q, 0..50).to_bits(), "{walk:?}");
        }
    }
}
