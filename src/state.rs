//! One deployment's mutable data (the *data* half of the model/data split): the integrated
//! vector y, the per-link discrete data and the mode flags. What is observed of it (the
//! per-link peak tensions) is the recorder's. Links are ordered from Ĉ (index 0,
//! the paper's N1) to the tip (the last, N2).
//!
//! Layout of y: y[0] = L (length of link 0), y[1] = L̇, then per link n six reals
//! y[2+6n..2+6n+3] = u_n (unit vector from P_{n−1} to P_n) and y[2+6n+3..2+6n+6] = u̇_n.

use crate::model::Model;
use crate::trajectory::Vec3;
use serde::Serialize;

pub const Y_HEAD: usize = 2;
pub const Y_PER_LINK: usize = 6;

/// Where a link came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    Initial,
    C,
    P,
}

/// Per-link discrete data.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Stable id: order of creation (the initial links first).
    pub id: usize,
    pub origin: Origin,
    pub released_s: f64,
    /// Length of the link; for link 0 the live length is y[0] (this is its nominal length).
    pub length: f64,
    /// Mass lumped at the link's end P_n. For link 0 while connected to C it is ρ·y[0].
    pub mass: f64,
    /// Length used by the drag law at P_n (frozen with the mass after disconnection from C).
    pub drag_length: f64,
}

/// Platform C's container mode (§C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CMode {
    /// L fixed; the tension at Ĉ is a constraint force (≤ T̄).
    Holding,
    /// L grows with T̄ applied at Ĉ; L̈ is the affine unknown (Eq. 52).
    Paying,
    /// The container is empty: L fixed for good.
    Exhausted,
    /// Disconnected from C (comment 3): L grows freely with zero tension, point 0's mass frozen.
    Disconnected,
    /// The single-spring arrest of issue 11, which neither engine runs any more (both run
    /// [`CMode::ElasticLine`]): kept as `events::single_spring_arrest` and events.wgsl's
    /// `elastic_arrest` for their stage tests. Link 0 is an elastic element of rest length L_e,
    /// its mass and drag length frozen; L stays free with the base tension
    /// T_C = k·max(0, L − L_e) (tension only).
    Elastic,
    /// The container emptied with EA given: the cable is an elastic lumped-mass line from
    /// now on (`dynamics::elastic_line`, docs/physics.md); `Modes::line` holds its data and y
    /// the node positions and velocities.
    ElasticLine,
}

/// The discrete half of a deployment's data: the per-link data and the mode flags. It
/// changes only at events (and `tip_hint` on accepted steps), never within a step, so the
/// right-hand side reads it as fixed while the integrator moves y.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    pub links: Vec<Link>,
    pub c_mode: CMode,
    pub p_connected: bool,
    /// Number of links released from P so far (index into the schedule).
    pub released_p: u32,
    /// Links split off at C so far.
    pub released_c: u32,
    /// Cable paid out from C in completed links and frozen growth, m (payout = this + L − nominal).
    pub payout_committed: f64,
    /// TP parameter of the tip, a hint for the projection (updated on accepted steps).
    pub tip_hint: f64,
    pub next_id: usize,
    /// L_e, the end element's unstretched length, set at an elastic arrest (0 before).
    pub elastic_rest_length_m: f64,
    /// k = EA·ρ/M_eff, the end element's stiffness, set at an elastic arrest (0 before).
    pub elastic_stiffness_n_per_m: f64,
    /// The elastic line's data from the emptying on (CMode::ElasticLine; None before).
    pub line: Option<ElasticLine>,
}

impl Modes {
    pub fn n_links(&self) -> usize {
        self.links.len()
    }

    /// The links whose directions y holds as rods (re-projected onto |u| = 1 after each
    /// step): all of them in the rigid modes, none once the line is elastic (y then holds
    /// node positions and velocities).
    pub fn rigid_links(&self) -> usize {
        if self.line.is_some() {
            0
        } else {
            self.links.len()
        }
    }

    /// The tension the elastic end element carries at length L: k·max(0, L − L_e) (a slack
    /// fibre carries nothing, never compression).
    pub fn elastic_tension(&self, l: f64) -> f64 {
        self.elastic_stiffness_n_per_m * (l - self.elastic_rest_length_m).max(0.0)
    }
}

/// The elastic line's discrete data, set at the emptying and extended by releases at P
/// (`dynamics::elastic_line` builds it and evaluates the line with it).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ElasticLine {
    /// When the line started (the emptying), s.
    pub started_s: f64,
    /// L₀ of each segment, m (segment j runs from node j − 1, or Ĉ, to node j).
    pub rest_m: Vec<f64>,
    /// Mass lumped at each node, kg.
    pub mass_kg: Vec<f64>,
    /// Length the drag law uses at each node, m.
    pub drag_len_m: Vec<f64>,
    /// Per link k: its segments are first_seg[k]..first_seg[k + 1] (n_links + 1 entries).
    pub first_seg: Vec<usize>,
    /// The C end is attached to Ĉ (false after disconnection from C: segment 0 carries nothing).
    pub c_attached: bool,
    /// The explicit scheme's stable step (`stable_step`), s.
    pub stable_step_s: f64,
}

impl ElasticLine {
    pub fn n_nodes(&self) -> usize {
        self.rest_m.len()
    }

    /// The segments of link k.
    pub fn segments_of(&self, k: usize) -> std::ops::Range<usize> {
        self.first_seg[k]..self.first_seg[k + 1]
    }
}

/// One deployment's data: the time, the integrated vector y (what the integrator moves) and
/// the discrete modes (what the events change).
#[derive(Debug, Clone)]
pub struct State {
    pub t: f64,
    pub y: Vec<f64>,
    pub modes: Modes,
}

/// Cable paid out from C beyond the initial cable, m: the committed payout, plus link 0's
/// growth while C pays out (its live length is then beyond its nominal one).
pub fn payout_c_m(c_mode: CMode, committed_m: f64, link0_live_m: f64, link0_nominal_m: f64) -> f64 {
    match c_mode {
        CMode::Paying => committed_m + (link0_live_m - link0_nominal_m).max(0.0),
        _ => committed_m,
    }
}

impl State {
    pub fn n_links(&self) -> usize {
        self.modes.n_links()
    }

    pub fn u(&self, n: usize) -> Vec3 {
        let i = Y_HEAD + Y_PER_LINK * n;
        Vec3::new(self.y[i], self.y[i + 1], self.y[i + 2])
    }

    /// The tension the elastic end element carries at length L: k·max(0, L − L_e) (a slack
    /// fibre carries nothing, never compression).
    pub fn elastic_tension(&self, l: f64) -> f64 {
        self.modes.elastic_tension(l)
    }

    /// Cable paid out from C beyond the initial cable, m.
    pub fn payout_c(&self) -> f64 {
        let m = &self.modes;
        payout_c_m(m.c_mode, m.payout_committed, self.y[0], m.links[0].length)
    }

    /// The initial state from the model's initial cable.
    pub fn initial(model: &Model) -> State {
        let pts = &model.initial_points;
        let vel = &model.initial_velocities;
        let n = pts.len() - 1;
        let mut y = vec![0.0; Y_HEAD + Y_PER_LINK * n];
        let mut links = Vec::with_capacity(n);
        for k in 0..n {
            let d = pts[k + 1] - pts[k];
            let len = d.norm();
            let u = d / len;
            let dv = vel[k + 1] - vel[k];
            let w = (dv - u * dv.dot(&u)) / len;
            let i = Y_HEAD + Y_PER_LINK * k;
            y[i..i + 3].copy_from_slice(u.as_slice());
            y[i + 3..i + 6].copy_from_slice(w.as_slice());
            links.push(Link {
                id: k,
                origin: Origin::Initial,
                released_s: 0.0,
                length: len,
                mass: model.rho * len,
                drag_length: len,
            });
        }
        y[0] = links[0].length;
        y[1] = 0.0;
        State {
            t: 0.0,
            y,
            modes: Modes {
                links,
                c_mode: CMode::Holding,
                p_connected: true,
                released_p: 0,
                released_c: 0,
                payout_committed: 0.0,
                tip_hint: model.release_s0,
                next_id: n,
                elastic_rest_length_m: 0.0,
                elastic_stiffness_n_per_m: 0.0,
                line: None,
            },
        }
    }

    /// Re-projects each u onto the unit sphere and u̇ onto its tangent plane (rod-length drift).
    /// Returns the largest correction of |u| applied. The AVX2 copy projects four links at a
    /// time with the same IEEE operations (a square root, three divisions per link: the
    /// divisions are most of the time, and packed they cost about what one costs), so both
    /// copies give the same bits.
    pub fn project_links(y: &mut [f64], n_links: usize) -> f64 {
        #[cfg(target_arch = "x86_64")]
        if crate::simd::active() == crate::simd::Path::Avx2 {
            // SAFETY: the AVX2 path is active only where the CPU has AVX2 (simd::active)
            return unsafe { project_links_avx2(y, n_links) };
        }
        project_link_range(y, 0..n_links, 0.0)
    }
}

/// [`State::project_links`] of the links `links`, one at a time, the largest correction
/// folded into `worst` (`f64::max`: a NaN correction is passed over).
fn project_link_range(y: &mut [f64], links: std::ops::Range<usize>, mut worst: f64) -> f64 {
    for k in links {
        let i = Y_HEAD + Y_PER_LINK * k;
        let u = Vec3::new(y[i], y[i + 1], y[i + 2]);
        let norm = u.norm();
        worst = worst.max((norm - 1.0).abs());
        let u = u / norm;
        let w = Vec3::new(y[i + 3], y[i + 4], y[i + 5]);
        let w = w - u * w.dot(&u);
        y[i..i + 3].copy_from_slice(u.as_slice());
        y[i + 3..i + 6].copy_from_slice(w.as_slice());
    }
    worst
}

/// Four links a step in AVX2 registers, lane by lane the operations of
/// [`project_link_range`] as nalgebra orders them: |u| = √((x² + y²) + z²) (norm_squared's
/// 0 + s is s for the s ≥ +0 or NaN here), u/|u| componentwise, w·u = (wx ux + wy uy) + wz uz,
/// w − u (w·u); the correction's |·| by clearing the sign bit as `f64::abs` does, and
/// `max(c, lane)` keeps the lane when c is NaN, as `f64::max` does. max is exact, so the
/// lanes' maximum is the sequential one.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn project_links_avx2(y: &mut [f64], n_links: usize) -> f64 {
    use std::arch::x86_64::*;
    let groups = n_links / 4;
    assert!(Y_HEAD + Y_PER_LINK * n_links <= y.len());
    let one = _mm256_set1_pd(1.0);
    let magnitude = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
    let mut lanes = _mm256_setzero_pd();
    for g in 0..groups {
        // SAFETY: links 4g … 4g + 3 are words Y_HEAD + 24 g … + 23, inside y (asserted)
        let q = y.as_mut_ptr().add(Y_HEAD + 4 * Y_PER_LINK * g);
        let load = |c: usize| {
            _mm256_set_pd(
                *q.add(3 * Y_PER_LINK + c),
                *q.add(2 * Y_PER_LINK + c),
                *q.add(Y_PER_LINK + c),
                *q.add(c),
            )
        };
        let (ux, uy, uz) = (load(0), load(1), load(2));
        let (wx, wy, wz) = (load(3), load(4), load(5));
        let norm2 = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(ux, ux), _mm256_mul_pd(uy, uy)),
            _mm256_mul_pd(uz, uz),
        );
        let norm = _mm256_sqrt_pd(norm2);
        let correction = _mm256_and_pd(_mm256_sub_pd(norm, one), magnitude);
        lanes = _mm256_max_pd(correction, lanes);
        let (ux, uy, uz) = (
            _mm256_div_pd(ux, norm),
            _mm256_div_pd(uy, norm),
            _mm256_div_pd(uz, norm),
        );
        let wu = _mm256_add_pd(
            _mm256_add_pd(_mm256_mul_pd(wx, ux), _mm256_mul_pd(wy, uy)),
            _mm256_mul_pd(wz, uz),
        );
        let out = [
            ux,
            uy,
            uz,
            _mm256_sub_pd(wx, _mm256_mul_pd(ux, wu)),
            _mm256_sub_pd(wy, _mm256_mul_pd(uy, wu)),
            _mm256_sub_pd(wz, _mm256_mul_pd(uz, wu)),
        ];
        for (c, v) in out.iter().enumerate() {
            let mut l = [0.0f64; 4];
            _mm256_storeu_pd(l.as_mut_ptr(), *v);
            for (j, x) in l.iter().enumerate() {
                *q.add(j * Y_PER_LINK + c) = *x;
            }
        }
    }
    let mut l = [0.0f64; 4];
    _mm256_storeu_pd(l.as_mut_ptr(), lanes);
    let worst = l[0].max(l[1]).max(l[2].max(l[3]));
    project_link_range(y, 4 * groups..n_links, worst)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The oracle: the projection written out with nalgebra, one link at a time (the code
    /// before the packed copy).
    fn oracle(y: &mut [f64], n_links: usize) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 0..n_links {
            let i = Y_HEAD + Y_PER_LINK * k;
            let u = Vec3::new(y[i], y[i + 1], y[i + 2]);
            let norm = u.norm();
            worst = worst.max((norm - 1.0).abs());
            let u = u / norm;
            let w = Vec3::new(y[i + 3], y[i + 4], y[i + 5]);
            let w = w - u * w.dot(&u);
            y[i..i + 3].copy_from_slice(u.as_slice());
            y[i + 3..i + 6].copy_from_slice(w.as_slice());
        }
        worst
    }

    /// Both copies (the AVX2 one where the CPU has it, called directly: `force_path` is
    /// process-wide and the tests run in parallel) give the oracle's bits, for every link
    /// count mod 4, on drifted unit vectors, zero vectors (0/0: NaN, passed over by the max)
    /// and a NaN component; the head y[0], y[1] and words past the links are left alone.
    #[test]
    fn the_packed_projection_gives_the_oracles_bits() {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        for case in 0..400 {
            let n = rng.gen_range(0..40);
            let mut y: Vec<f64> = (0..Y_HEAD + Y_PER_LINK * n + 3)
                .map(|_| rng.gen_range(-1.0..1.0))
                .collect();
            for k in 0..n {
                let i = Y_HEAD + Y_PER_LINK * k;
                let u = Vec3::new(y[i], y[i + 1], y[i + 2]).normalize()
                    * (1.0 + rng.gen_range(-1e-6..1e-6));
                y[i..i + 3].copy_from_slice(u.as_slice());
                if case % 7 == 0 && k == n / 2 {
                    y[i..i + 3].fill(0.0);
                }
                if case % 11 == 0 && k == n / 3 {
                    y[i + 4] = f64::NAN;
                }
            }
            let mut want = y.clone();
            let want_worst = oracle(&mut want, n);
            let mut copies = vec![{
                let mut z = y.clone();
                let w = project_link_range(&mut z, 0..n, 0.0);
                (w, z)
            }];
            #[cfg(target_arch = "x86_64")]
            if crate::simd::avx2_available() {
                let mut z = y.clone();
                // SAFETY: checked just above
                let w = unsafe { project_links_avx2(&mut z, n) };
                copies.push((w, z));
            }
            for (worst, z) in copies {
                assert_eq!(worst.to_bits(), want_worst.to_bits(), "case {case}");
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&z), bits(&want), "case {case}");
            }
            // a drift of up to 1e-6 was applied: the correction reports it
            if n > 0 && case % 7 != 0 && case % 11 != 0 {
                assert!(want_worst > 0.0 && want_worst < 2e-6, "{want_worst}");
            }
        }
    }
}
