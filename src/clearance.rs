//! The least distance from a point to a chain of segments (the recorder's clearances between
//! the cable and Ĉ / P̄): the squared distance to every segment, in four independent lanes
//! with an AVX2 copy, their minimum taken last.
//!
//! Every segment is measured: the minimum is an exact operation whatever the order, so the
//! lanes give the sequential scan's number bit for bit, and the per-segment arithmetic is
//! nalgebra's (`segment_distance_squared`) spelled out component by component in the same
//! order. This replaced a branch and bound along the chain (skip the segments that cannot
//! come nearer than the least distance so far): it measured fewer segments, but each with a
//! square root and two divisions on a loop-carried chain and an unpredictable branch; the
//! packed scan of all of them took less wall time (docs/performance.md, issue 20 third pass).

use crate::simd;
use crate::trajectory::Vec3;
use std::ops::Range;

/// The squared distance from q to the segment from a to b: nalgebra's
/// `(a + ab·s − q).norm_squared()` with s = clamp((q − a)·ab / |ab|², 0, 1) (0 when |ab|² = 0), component by component with the
/// same IEEE operations in the same order (nalgebra's 3-vector dot is (x + y) + z, its
/// norm_squared 0 + that, and 0 + v = v for the v ≥ +0 or NaN a sum of squares is), written
/// as selects so that four of them pack.
#[inline(always)]
fn segment_to_distance_squared(q: &Vec3, a: &Vec3, b: &Vec3) -> f64 {
    let (abx, aby, abz) = (b.x - a.x, b.y - a.y, b.z - a.z);
    let len2 = abx * abx + aby * aby + abz * abz;
    let dot = (q.x - a.x) * abx + (q.y - a.y) * aby + (q.z - a.z) * abz;
    let s = if len2 > 0.0 {
        (dot / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (dx, dy, dz) = (
        a.x + abx * s - q.x,
        a.y + aby * s - q.y,
        a.z + abz * s - q.z,
    );
    dx * dx + dy * dy + dz * dz
}

/// The chain: vertex 0 is `start`, vertex k + 1 is `pos[k]`; segment k joins vertex k to
/// vertex k + 1 (segment 0: from Ĉ to P_0).
#[derive(Debug, Clone, Copy)]
pub struct Chain<'a> {
    pub start: Vec3,
    pub pos: &'a [Vec3],
}

impl Chain<'_> {
    /// The least squared distance from q to the segments `segs` (+∞ when empty; a segment
    /// whose distance is NaN is passed over, as `f64::min` passes over a NaN).
    pub fn least_distance_squared(&self, q: &Vec3, segs: Range<usize>) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if simd::active() == simd::Path::Avx2 {
            // SAFETY: the AVX2 path is active only where the CPU has AVX2 (simd::active)
            return unsafe { self.least_distance_squared_avx2(q, segs) };
        }
        self.least_distance_squared_body(q, segs)
    }

    /// The AVX2 copy: four segments a step in packed registers (the vertices transposed from
    /// the array of 3-vectors by loads and shuffles: gathers were 3× slower here), the same operations as [`segment_to_distance_squared`] lane
    /// by lane: `max(0, r)` then `min(1, ·)` are `clamp` (vmaxpd/vminpd return their second
    /// operand when one is NaN: a NaN r stays NaN, as in `clamp`), s is masked to +0 where
    /// |ab|² > 0 fails, and `min(d, lane)` keeps the lane when d is NaN (as `f64::min`).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn least_distance_squared_avx2(&self, q: &Vec3, segs: Range<usize>) -> f64 {
        use std::arch::x86_64::*;
        // a Vec3 is three contiguous f64 (nalgebra's column array): vertex k's x is at 3k
        const _: () = assert!(std::mem::size_of::<Vec3>() == 24);
        let mut best = f64::INFINITY;
        if segs.start >= segs.end {
            return best;
        }
        let mut from = segs.start;
        if from == 0 {
            best = segment_to_distance_squared(q, &self.start, &self.pos[0]);
            from = 1;
        }
        let end = segs.end;
        assert!(end <= self.pos.len());
        let groups = (end - from) / 4;
        let base = self.pos.as_ptr() as *const f64;
        let (qx, qy, qz) = (
            _mm256_set1_pd(q.x),
            _mm256_set1_pd(q.y),
            _mm256_set1_pd(q.z),
        );
        let (zero, one) = (_mm256_setzero_pd(), _mm256_set1_pd(1.0));
        let mut lanes = _mm256_set1_pd(f64::INFINITY);
        for g in 0..groups {
            let k = from + 4 * g;
            // SAFETY: segments k … k + 3 join vertices pos[k − 1] … pos[k + 3], k ≥ 1 and
            // k + 3 < end ≤ pos.len(): the 12 words from vertex k − 1 and from vertex k are
            // inside `pos`
            let (ax, ay, az) = transpose_four(base.add(3 * (k - 1)));
            let (bx, by, bz) = transpose_four(base.add(3 * k));
            let (abx, aby, abz) = (
                _mm256_sub_pd(bx, ax),
                _mm256_sub_pd(by, ay),
                _mm256_sub_pd(bz, az),
            );
            let len2 = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(abx, abx), _mm256_mul_pd(aby, aby)),
                _mm256_mul_pd(abz, abz),
            );
            let dot = _mm256_add_pd(
                _mm256_add_pd(
                    _mm256_mul_pd(_mm256_sub_pd(qx, ax), abx),
                    _mm256_mul_pd(_mm256_sub_pd(qy, ay), aby),
                ),
                _mm256_mul_pd(_mm256_sub_pd(qz, az), abz),
            );
            let r = _mm256_min_pd(one, _mm256_max_pd(zero, _mm256_div_pd(dot, len2)));
            let s = _mm256_and_pd(r, _mm256_cmp_pd::<_CMP_GT_OQ>(len2, zero));
            let dx = _mm256_sub_pd(_mm256_add_pd(ax, _mm256_mul_pd(abx, s)), qx);
            let dy = _mm256_sub_pd(_mm256_add_pd(ay, _mm256_mul_pd(aby, s)), qy);
            let dz = _mm256_sub_pd(_mm256_add_pd(az, _mm256_mul_pd(abz, s)), qz);
            let d = _mm256_add_pd(
                _mm256_add_pd(_mm256_mul_pd(dx, dx), _mm256_mul_pd(dy, dy)),
                _mm256_mul_pd(dz, dz),
            );
            lanes = _mm256_min_pd(d, lanes);
        }
        for k in from + 4 * groups..end {
            best = best.min(segment_to_distance_squared(
                q,
                &self.pos[k - 1],
                &self.pos[k],
            ));
        }
        let mut l = [0.0f64; 4];
        _mm256_storeu_pd(l.as_mut_ptr(), lanes);
        best.min(l[0].min(l[1]).min(l[2].min(l[3])))
    }

    #[inline(always)]
    fn least_distance_squared_body(&self, q: &Vec3, segs: Range<usize>) -> f64 {
        let mut best = f64::INFINITY;
        if segs.start >= segs.end {
            return best;
        }
        let mut from = segs.start;
        if from == 0 {
            best = segment_to_distance_squared(q, &self.start, &self.pos[0]);
            from = 1;
        }
        // segment k joins pos[k − 1] to pos[k]
        let (a, b) = (&self.pos[from - 1..segs.end - 1], &self.pos[from..segs.end]);
        let mut lanes = [f64::INFINITY; 4];
        let (a4, b4) = (a.chunks_exact(4), b.chunks_exact(4));
        let (a_rest, b_rest) = (a4.remainder(), b4.remainder());
        for (a4, b4) in a4.zip(b4) {
            for l in 0..4 {
                let d = segment_to_distance_squared(q, &a4[l], &b4[l]);
                // f64::min(lane, d) for the d ≥ +0 or NaN here, as a select that packs
                lanes[l] = if d < lanes[l] { d } else { lanes[l] };
            }
        }
        for (a, b) in a_rest.iter().zip(b_rest) {
            best = best.min(segment_to_distance_squared(q, a, b));
        }
        best.min(lanes[0].min(lanes[1]).min(lanes[2].min(lanes[3])))
    }
}

/// Four consecutive 3-vectors from `p` (12 words: x0 y0 z0 x1 | y1 z1 x2 y2 | z2 x3 y3 z3) as
/// their x, y and z lanes: three loads, two blends and a lane swap into (x0 y0 x2 y2),
/// (z0 x1 z2 x3), (y1 z1 y3 z3), then one blend or shuffle per component.
///
/// # Safety
/// The CPU has AVX2 and the 12 words from `p` are readable.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn transpose_four(
    p: *const f64,
) -> (
    std::arch::x86_64::__m256d,
    std::arch::x86_64::__m256d,
    std::arch::x86_64::__m256d,
) {
    use std::arch::x86_64::*;
    let (r0, r1, r2) = (
        _mm256_loadu_pd(p),
        _mm256_loadu_pd(p.add(4)),
        _mm256_loadu_pd(p.add(8)),
    );
    let u = _mm256_blend_pd::<0b1100>(r0, r1); // x0 y0 x2 y2
    let v = _mm256_permute2f128_pd::<0x21>(r0, r2); // z0 x1 z2 x3
    let w = _mm256_blend_pd::<0b1100>(r1, r2); // y1 z1 y3 z3
    (
        _mm256_blend_pd::<0b1010>(u, v),
        _mm256_shuffle_pd::<0b0101>(u, w),
        _mm256_blend_pd::<0b1010>(v, w),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Squared distance from point q to the segment [a, a + ab] (|ab|² = len2 given); its square
    /// root is the distance (nalgebra's norm is the square root of norm_squared).
    fn segment_distance_squared(q: &Vec3, a: &Vec3, ab: &Vec3, len2: f64) -> f64 {
        let s = if len2 > 0.0 {
            ((q - a).dot(ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * s - q).norm_squared()
    }

    /// The oracle: every segment measured in order with nalgebra's operations, folded by
    /// `f64::min` (the code the packed scan replaced, less its skips).
    fn scan(chain: &Chain, q: &Vec3, segs: Range<usize>) -> f64 {
        segs.map(|k| {
            let a = if k == 0 {
                chain.start
            } else {
                chain.pos[k - 1]
            };
            let ab = chain.pos[k] - a;
            segment_distance_squared(q, &a, &ab, ab.norm_squared())
        })
        .fold(f64::INFINITY, f64::min)
    }

    /// Both compiled copies (the AVX2 one where the CPU has it), called directly: the tests
    /// of this binary run in parallel and `simd::force_path` is process-wide.
    fn both_copies(chain: &Chain, q: &Vec3, segs: Range<usize>) -> Vec<f64> {
        let mut got = vec![chain.least_distance_squared_body(q, segs.clone())];
        #[cfg(target_arch = "x86_64")]
        if simd::avx2_available() {
            // SAFETY: checked just above
            got.push(unsafe { chain.least_distance_squared_avx2(q, segs) });
        }
        got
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

    /// Bit for bit the oracle's minimum, in both copies, over random sub-ranges (empty ones,
    /// ones starting at Ĉ's segment, shorter than a lane group, with a remainder), points and
    /// chain shapes; a spelled-out operation out of nalgebra's order, or a lane merge that
    /// loses a value, shows as a different last bit somewhere in 3 000 cases.
    #[test]
    fn the_packed_scan_gives_the_oracles_minimum_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(20);
        for case in 0..3000 {
            let n = rng.gen_range(1..200);
            let (start, pos) = chain_points(&mut rng, n, case % 3);
            let chain = Chain { start, pos: &pos };
            let lo = if case % 4 == 0 {
                0
            } else {
                rng.gen_range(0..n)
            };
            let hi = rng.gen_range(lo..=n);
            let q = if case % 2 == 0 {
                start + Vec3::new(rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0), 0.5)
            } else {
                pos[n - 1] + Vec3::new(0.3, rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0))
            };
            let want = scan(&chain, &q, lo..hi);
            for got in both_copies(&chain, &q, lo..hi) {
                assert_eq!(got.to_bits(), want.to_bits(), "case {case} {lo}..{hi}");
            }
        }
    }

    /// Analytic distances, independent of the code's formula: a straight cable along x with
    /// vertices at the integers; a point off its start is nearest Ĉ's vertex (squared
    /// distance 0.5² + 1² = 1.25, exact in binary), a point above the middle of segment 300
    /// is at its height (1.5² = 2.25), a point on the cable at 0.
    #[test]
    fn distances_to_a_straight_cable_are_the_analytic_ones() {
        let pos: Vec<Vec3> = (1..=500).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
        let chain = Chain {
            start: Vec3::zeros(),
            pos: &pos,
        };
        for (q, want) in [
            (Vec3::new(-0.5, 1.0, 0.0), 1.25),
            (Vec3::new(300.5, 0.0, 1.5), 2.25),
            (Vec3::new(123.25, 0.0, 0.0), 0.0),
        ] {
            for got in both_copies(&chain, &q, 0..500) {
                assert_eq!(got, want, "{q:?}");
            }
        }
        // a range that leaves the nearest segments out: from segment 10 on, the point off
        // the start is nearest vertex 10 (10.5² + 1)
        for got in both_copies(&chain, &Vec3::new(-0.5, 1.0, 0.0), 10..500) {
            assert_eq!(got, 10.5 * 10.5 + 1.0);
        }
        assert!(both_copies(&chain, &Vec3::zeros(), 7..7)
            .iter()
            .all(|d| *d == f64::INFINITY));
    }

    /// Non-finite vertices and points: a segment whose distance is NaN is passed over (as
    /// `f64::min` passes over it), so the minimum is the rest's; a NaN point gives +∞.
    #[test]
    fn non_finite_segments_are_passed_over() {
        let mut pos: Vec<Vec3> = (1..=50).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
        pos[20] = Vec3::new(f64::NAN, 0.0, 0.0);
        pos[33] = Vec3::new(f64::INFINITY, 0.0, 0.0);
        pos[30] = Vec3::new(1.0, 0.5, 0.0); // the far part comes back near the point
        let chain = Chain {
            start: Vec3::zeros(),
            pos: &pos,
        };
        // nearest the vertex (1, 0.5) the far part comes back through, 0.05 away: the NaN
        // and ∞ segments between did not hide it
        let q = Vec3::new(1.0, 0.55, 0.0);
        let want = scan(&chain, &q, 0..50);
        assert!(want <= 0.05 * 0.05 * (1.0 + 1e-12), "{want}");
        for got in both_copies(&chain, &q, 0..50) {
            assert_eq!(got.to_bits(), want.to_bits());
        }
        let nan_q = Vec3::new(f64::NAN, 0.0, 0.0);
        for got in both_copies(&chain, &nan_q, 0..50) {
            assert_eq!(got, f64::INFINITY);
        }
    }
}
