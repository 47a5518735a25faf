//! The two integrators: Kutta–Merson (the paper's: RK4 with Merson's five-stage error
//! estimate, cubic Hermite output between steps) and Tsitouras 5(4) (seven stages, the last
//! reused as the next step's first, with its own fourth-order dense output).

use crate::simd;

/// Stage storage for one system size.
#[derive(Debug, Default, Clone)]
pub struct Stages {
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    k5: Vec<f64>,
    tmp: Vec<f64>,
}

/// One Merson step of size h from (t, y) with k1 = f(t, y) given. Writes y(t + h) into `y_out`
/// and the error estimate h(2k1 − 9k3 + 8k4 − k5)/30 into `err`.
#[allow(clippy::too_many_arguments)]
pub fn merson_step<E>(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    t: f64,
    y: &[f64],
    k1: &[f64],
    h: f64,
    y_out: &mut [f64],
    err: &mut [f64],
    s: &mut Stages,
) -> Result<(), E> {
    let n = y.len();
    for v in [&mut s.k2, &mut s.k3, &mut s.k4, &mut s.k5, &mut s.tmp] {
        v.resize(n, 0.0);
    }
    for i in 0..n {
        s.tmp[i] = y[i] + h * k1[i] / 3.0;
    }
    f(t + h / 3.0, &s.tmp, &mut s.k2)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] + s.k2[i]) / 6.0;
    }
    f(t + h / 3.0, &s.tmp, &mut s.k3)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] + 3.0 * s.k3[i]) / 8.0;
    }
    f(t + h / 2.0, &s.tmp, &mut s.k4)?;
    for i in 0..n {
        s.tmp[i] = y[i] + h * (k1[i] - 3.0 * s.k3[i] + 4.0 * s.k4[i]) / 2.0;
    }
    f(t + h, &s.tmp, &mut s.k5)?;
    for i in 0..n {
        y_out[i] = y[i] + h * (k1[i] + 4.0 * s.k4[i] + s.k5[i]) / 6.0;
        err[i] = h * (2.0 * k1[i] - 9.0 * s.k3[i] + 8.0 * s.k4[i] - s.k5[i]) / 30.0;
    }
    Ok(())
}

/// The error norm of both integrators: max_i |err_i| / (atol + rtol · max(|y0_i|, |y1_i|)); ≤ 1 accepts the step.
/// A NaN anywhere gives +∞. Four independent maxima (max is exact, so the lanes give the
/// number a sequential scan gives) and the NaN test folded into a flag, so the loop packs.
pub fn error_norm(err: &[f64], y0: &[f64], y1: &[f64], rtol: f64, atol: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if simd::active() == simd::Path::Avx2 {
        // SAFETY: the AVX2 path is active only where the CPU has AVX2 (simd::active)
        return unsafe { error_norm_avx2(err, y0, y1, rtol, atol) };
    }
    error_norm_body(err, y0, y1, rtol, atol)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn error_norm_avx2(err: &[f64], y0: &[f64], y1: &[f64], rtol: f64, atol: f64) -> f64 {
    error_norm_body(err, y0, y1, rtol, atol)
}

#[inline(always)]
fn error_norm_body(err: &[f64], y0: &[f64], y1: &[f64], rtol: f64, atol: f64) -> f64 {
    let n = err.len();
    let (y0, y1) = (&y0[..n], &y1[..n]);
    let mut lanes = [0.0f64; 4];
    let mut nan = [false; 4];
    let (e4, a4, b4) = (err.chunks_exact(4), y0.chunks_exact(4), y1.chunks_exact(4));
    let (e_rest, a_rest, b_rest) = (e4.remainder(), a4.remainder(), b4.remainder());
    for ((e, a), b) in e4.zip(a4).zip(b4) {
        for l in 0..4 {
            let scale = atol + rtol * a[l].abs().max(b[l].abs());
            let r = e[l].abs() / scale;
            nan[l] |= r.is_nan();
            lanes[l] = lanes[l].max(r);
        }
    }
    for ((e, a), b) in e_rest.iter().zip(a_rest).zip(b_rest) {
        let scale = atol + rtol * a.abs().max(b.abs());
        let r = e.abs() / scale;
        nan[0] |= r.is_nan();
        lanes[0] = lanes[0].max(r);
    }
    if nan.iter().any(|&x| x) {
        return f64::INFINITY;
    }
    lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]))
}

/// Step-size factor for the next step after an error norm `en` (both estimates are treated
/// as fifth order in h: Tsitouras' is, Merson's behaves like h⁴ in practice): 0.9·en^(−1/5), limited to [0.2, 5].
pub fn step_factor(en: f64) -> f64 {
    if en <= 0.0 {
        return 5.0;
    }
    (0.9 * en.powf(-0.2)).clamp(0.2, 5.0)
}

/// Tsitouras 5(4) (Ch. Tsitouras, Comput. Math. Appl. 62 (2011) 770–775), coefficients as in
/// OrdinaryDiffEq.jl's `Tsit5`: nodes c, the stage rows a, the solution weights b (= the seventh
/// row, FSAL), the error weights b − b̂ and the dense-output polynomials bᵢ(θ).
pub mod tsit5 {
    pub const C: [f64; 6] = [0.161, 0.327, 0.9, 0.980_025_540_904_509_7, 1.0, 1.0];
    pub const A: [&[f64]; 6] = [
        &[0.161],
        &[-0.008_480_655_492_356_989, 0.335_480_655_492_357],
        &[
            2.897_153_057_105_493_5,
            -6.359_448_489_975_075,
            4.362_295_432_869_581_5,
        ],
        &[
            5.325_864_828_439_257,
            -11.748_883_564_062_828,
            7.495_539_342_889_836_5,
            -0.092_495_066_361_755_25,
        ],
        &[
            5.861_455_442_946_42,
            -12.920_969_317_847_11,
            8.159_367_898_576_159,
            -0.071_584_973_281_401,
            -0.028_269_050_394_068_383,
        ],
        &[
            0.096_460_766_818_065_23,
            0.01,
            0.479_889_650_414_499_6,
            1.379_008_574_103_742,
            -3.290_069_515_436_081,
            2.324_710_524_099_774,
        ],
    ];
    pub const BTILDE: [f64; 7] = [
        -0.001_780_011_052_225_777,
        -0.000_816_434_459_656_746_9,
        0.007_880_878_010_261_995,
        -0.144_711_007_173_262_9,
        0.582_357_165_452_555_2,
        -0.458_082_105_929_186_97,
        1.0 / 66.0,
    ];
    /// bᵢ(θ) = Σⱼ R[i][j] θ^(j+1) (b₁ has a linear term, the others start at θ²).
    pub const R: [[f64; 4]; 7] = [
        [
            1.0,
            -2.763_706_197_274_826,
            2.913_255_461_821_912_6,
            -1.053_088_497_729_021_6,
        ],
        [0.0, 0.131_699_999_999_999_98, -0.2234, 0.1017],
        [
            0.0,
            3.930_296_236_894_751_6,
            -5.941_033_872_131_505,
            2.490_627_285_651_253,
        ],
        [
            0.0,
            -12.411_077_166_933_676,
            30.338_188_630_282_32,
            -16.548_102_889_244_902,
        ],
        [
            0.0,
            37.509_313_416_511_04,
            -88.178_904_894_766_4,
            47.379_521_962_819_28,
        ],
        [
            0.0,
            -27.896_526_289_197_286,
            65.091_894_674_793_66,
            -34.870_657_861_496_61,
        ],
        [0.0, 1.5, -4.0, 2.5],
    ];
}

/// Stage storage of Tsitouras 5(4): k[0] = f(t, y) (given: the previous step's k[6]),
/// k[6] = f(t + h, y(t + h)) once the step is finished. The stages of the step last computed
/// stay here for its dense output.
#[derive(Debug, Default, Clone)]
pub struct Tsit5Stages {
    pub k: [Vec<f64>; 7],
    tmp: Vec<f64>,
    /// The step these stages belong to (t, h).
    pub t: f64,
    pub h: f64,
}

impl Tsit5Stages {
    /// The derivative at the step's end (the next step's first stage).
    pub fn last(&self) -> &[f64] {
        &self.k[6]
    }
}

/// How `combine` forms its output from the stage sum acc = Σⱼ wⱼ kⱼ.
const BASE_PLUS_SCALED: u8 = 0; // out = base + h·acc (a stage's argument, the solution)
const SCALED: u8 = 1; // out = h·acc (the error estimate)
const BASE_PLUS: u8 = 2; // out = base + acc (the dense output, h already in w)

/// out_i = (base_i +) (h ·) Σⱼ wⱼ k_{j,i} over S stages, the sum from 0 in stage order (the
/// operations of the plain loops this replaced, so the bits are theirs). S and the form are
/// compile-time constants, so the stage loop unrolls; every row is sliced to n first, so no
/// row-length check is left in the loop; the AVX2 copy packs four components (no FMA).
#[inline(always)]
fn combine<const S: usize, const FORM: u8>(
    out: &mut [f64],
    base: &[f64],
    h: f64,
    w: &[f64; S],
    k: [&[f64]; S],
) {
    #[cfg(target_arch = "x86_64")]
    if simd::active() == simd::Path::Avx2 {
        // SAFETY: the AVX2 path is active only where the CPU has AVX2 (simd::active)
        return unsafe { combine_avx2::<S, FORM>(out, base, h, w, k) };
    }
    combine_body::<S, FORM>(out, base, h, w, k)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn combine_avx2<const S: usize, const FORM: u8>(
    out: &mut [f64],
    base: &[f64],
    h: f64,
    w: &[f64; S],
    k: [&[f64]; S],
) {
    combine_body::<S, FORM>(out, base, h, w, k)
}

#[inline(always)]
fn combine_body<const S: usize, const FORM: u8>(
    out: &mut [f64],
    base: &[f64],
    h: f64,
    w: &[f64; S],
    k: [&[f64]; S],
) {
    let n = out.len();
    let base = if FORM == SCALED { &[][..] } else { &base[..n] };
    let k = k.map(|row| &row[..n]);
    for i in 0..n {
        let mut acc = 0.0;
        for j in 0..S {
            acc += w[j] * k[j][i];
        }
        out[i] = match FORM {
            BASE_PLUS_SCALED => base[i] + h * acc,
            SCALED => h * acc,
            _ => base[i] + acc,
        };
    }
}

/// The first S rows of `k` as slices.
fn rows<const S: usize>(k: &[Vec<f64>]) -> [&[f64]; S] {
    std::array::from_fn(|j| &k[j][..])
}

/// Row `stage` of tsit5::A as an array of its length.
fn a_row<const S: usize>(stage: usize) -> [f64; S] {
    tsit5::A[stage]
        .try_into()
        .expect("tsit5::A row length is its stage")
}

/// Stages 2–6 of a Tsitouras 5(4) step of size h from (t, y) with k1 = f(t, y) given in
/// `s.k[0]`, and the fifth-order solution y(t + h) in `y_out`. The step is finished (k7, error)
/// by [`tsit5_finish`] once the caller has projected `y_out` onto its constraints.
pub fn tsit5_stages<E>(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    t: f64,
    y: &[f64],
    h: f64,
    y_out: &mut [f64],
    s: &mut Tsit5Stages,
) -> Result<(), E> {
    let n = y.len();
    for v in s.k.iter_mut().chain([&mut s.tmp]) {
        v.resize(n, 0.0);
    }
    (s.t, s.h) = (t, h);
    let c = tsit5::C;
    let (done, rest) = s.k.split_at_mut(1);
    combine::<1, BASE_PLUS_SCALED>(&mut s.tmp, y, h, &a_row(0), rows(done));
    f(t + c[0] * h, &s.tmp, &mut rest[0])?;
    let (done, rest) = s.k.split_at_mut(2);
    combine::<2, BASE_PLUS_SCALED>(&mut s.tmp, y, h, &a_row(1), rows(done));
    f(t + c[1] * h, &s.tmp, &mut rest[0])?;
    let (done, rest) = s.k.split_at_mut(3);
    combine::<3, BASE_PLUS_SCALED>(&mut s.tmp, y, h, &a_row(2), rows(done));
    f(t + c[2] * h, &s.tmp, &mut rest[0])?;
    let (done, rest) = s.k.split_at_mut(4);
    combine::<4, BASE_PLUS_SCALED>(&mut s.tmp, y, h, &a_row(3), rows(done));
    f(t + c[3] * h, &s.tmp, &mut rest[0])?;
    let (done, rest) = s.k.split_at_mut(5);
    combine::<5, BASE_PLUS_SCALED>(&mut s.tmp, y, h, &a_row(4), rows(done));
    f(t + c[4] * h, &s.tmp, &mut rest[0])?;
    combine::<6, BASE_PLUS_SCALED>(&mut y_out[..n], y, h, &a_row(5), rows(&s.k));
    Ok(())
}

/// Finishes a Tsitouras step: k7 = f(t + h, y1) (y1 as projected by the caller; the next
/// step's k1) and the error estimate h Σ (bᵢ − b̂ᵢ) kᵢ in `err`.
pub fn tsit5_finish<E>(
    f: &mut impl FnMut(f64, &[f64], &mut [f64]) -> Result<(), E>,
    y1: &[f64],
    err: &mut [f64],
    s: &mut Tsit5Stages,
) -> Result<(), E> {
    let (t, h) = (s.t, s.h);
    let mut k7 = std::mem::take(&mut s.k[6]);
    let r = f(t + h, y1, &mut k7);
    s.k[6] = k7;
    r?;
    combine::<7, SCALED>(err, &[], h, &tsit5::BTILDE, rows(&s.k));
    Ok(())
}

/// Tsitouras' dense output at t in [s.t, s.t + h] from the step's start y0 (fourth order,
/// continuous with the step's ends; needs k7).
pub fn tsit5_dense(s: &Tsit5Stages, y0: &[f64], t: f64, out: &mut [f64]) {
    let th = (t - s.t) / s.h;
    let mut w = [0.0; 7];
    for (wi, r) in w.iter_mut().zip(tsit5::R.iter()) {
        // Horner in θ: θ (r0 + θ (r1 + θ (r2 + θ r3)))
        *wi = s.h * th * (r[0] + th * (r[1] + th * (r[2] + th * r[3])));
    }
    combine::<7, BASE_PLUS>(out, y0, 0.0, &w, rows(&s.k));
}

/// Cubic Hermite interpolation on [ta, tb] from values and derivatives at both ends.
#[allow(clippy::too_many_arguments)]
pub fn hermite(
    ta: f64,
    ya: &[f64],
    fa: &[f64],
    tb: f64,
    yb: &[f64],
    fb: &[f64],
    t: f64,
    out: &mut [f64],
) {
    let h = tb - ta;
    let s = (t - ta) / h;
    let (s2, s3) = (s * s, s * s * s);
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    for i in 0..out.len() {
        out[i] = h00 * ya[i] + h10 * h * fa[i] + h01 * yb[i] + h11 * h * fb[i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y' = −y from 1: Merson's step is exact to O(h⁵); its estimate has the right size.
    #[test]
    fn merson_is_fourth_order_on_exponential_decay() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
            dy[0] = -y[0];
            Ok(())
        };
        let mut s = Stages::default();
        let errs: Vec<f64> = [0.1, 0.05]
            .iter()
            .map(|&h| {
                let (mut y1, mut e) = ([0.0], [0.0]);
                merson_step(&mut f, 0.0, &[1.0], &[-1.0], h, &mut y1, &mut e, &mut s).unwrap();
                (y1[0] - (-h).exp()).abs()
            })
            .collect();
        // local error O(h⁵): halving h divides it by ≈ 32 (a 4th-order method)
        let ratio = errs[0] / errs[1];
        assert!((25.0..40.0).contains(&ratio), "ratio {ratio}");
    }

    /// y' = −y from 1 over [0, 1] in N fixed Tsitouras steps (FSAL): the global error of a
    /// fifth-order method falls by 2⁵ = 32 per halving of h, the local one by 2⁶ = 64.
    /// Tsitouras chose his coefficients to make the h⁵ error term small, so at these h the
    /// h⁶ term still shows: the global ratios fall from ≈ 49 (h = 1/4) towards 32; they must
    /// lie in [28, 50] and decrease (order 5, not 4 (16) nor 6 (64)); the errors (≥ 1e−13)
    /// are far above round-off. The local ratios likewise in [60, 90], falling.
    #[test]
    fn tsit5_is_fifth_order() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
            dy[0] = -y[0];
            Ok(())
        };
        let mut s = Tsit5Stages::default();
        type Rhs<'a> = &'a mut dyn FnMut(f64, &[f64], &mut [f64]) -> Result<(), ()>;
        let global = |n: usize, f: Rhs<'_>, s: &mut Tsit5Stages| {
            let h = 1.0 / n as f64;
            let (mut y, mut y1, mut e) = ([1.0], [0.0], [0.0]);
            s.k[0] = vec![-1.0];
            let mut f = |t: f64, y: &[f64], dy: &mut [f64]| f(t, y, dy);
            for i in 0..n {
                tsit5_stages(&mut f, i as f64 * h, &y, h, &mut y1, s).unwrap();
                tsit5_finish(&mut f, &y1, &mut e, s).unwrap();
                y = y1;
                s.k[0] = s.k[6].clone();
            }
            (y[0] - (-1.0f64).exp()).abs()
        };
        let errs: Vec<f64> = [4, 8, 16, 32]
            .iter()
            .map(|&n| global(n, &mut f, &mut s))
            .collect();
        let ratios: Vec<f64> = errs.windows(2).map(|w| w[0] / w[1]).collect();
        for w in ratios.windows(2) {
            assert!(w[1] < w[0], "ratios {ratios:?} must fall towards 32");
        }
        for r in &ratios {
            assert!(
                (28.0..50.0).contains(r),
                "global ratios {ratios:?} ({errs:?})"
            );
        }
        let local: Vec<f64> = [0.2, 0.1, 0.05]
            .iter()
            .map(|&h| {
                let (mut y1, mut e) = ([0.0], [0.0]);
                s.k[0] = vec![-1.0];
                tsit5_stages(&mut f, 0.0, &[1.0], h, &mut y1, &mut s).unwrap();
                tsit5_finish(&mut f, &y1, &mut e, &mut s).unwrap();
                (y1[0] - (-h).exp()).abs()
            })
            .collect();
        // local: ≈ 83 then ≈ 76, falling towards 64 (the h⁷ term shows, as above)
        let ratios: Vec<f64> = local.windows(2).map(|w| w[0] / w[1]).collect();
        assert!(ratios[1] < ratios[0], "local ratios {ratios:?} must fall");
        for r in &ratios {
            assert!((60.0..90.0).contains(r), "local ratios {ratios:?}");
        }
    }

    /// The embedded estimate is of order h⁵ (the fourth-order solution's local error), so the
    /// controller's exponent −1/5 is right for it: halving h divides it by ≈ 32 (±25 %).
    #[test]
    fn tsit5_error_estimate_is_of_order_h5() {
        let mut f = |t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
            dy[0] = -y[0] + t.sin();
            Ok(())
        };
        let mut s = Tsit5Stages::default();
        let est: Vec<f64> = [0.2, 0.1]
            .iter()
            .map(|&h| {
                let (mut y1, mut e) = ([0.0], [0.0]);
                s.k[0] = vec![-1.0];
                tsit5_stages(&mut f, 0.0, &[1.0], h, &mut y1, &mut s).unwrap();
                tsit5_finish(&mut f, &y1, &mut e, &mut s).unwrap();
                e[0].abs()
            })
            .collect();
        let ratio = est[0] / est[1];
        assert!((24.0..40.0).contains(&ratio), "estimate ratio {ratio}");
    }

    /// The dense output meets both ends of the step (θ = 0: y0; θ = 1: y1, since b₇(1) = 0
    /// and bᵢ(1) = bᵢ: round-off of seven terms of ~1 and the polynomials' coefficients of up
    /// to ~90, 1e−14) and is fourth order inside: at the midpoint its error falls by ≈ 2⁵ =
    /// 32 per halving of h (local error of a 4th-order interpolant); measured ≈ 43 then ≈ 38
    /// (the next term still shows), so the ratios must lie in [30, 50] and fall.
    #[test]
    fn tsit5_dense_output_is_continuous_and_fourth_order() {
        let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| -> Result<(), ()> {
            dy[0] = -y[0];
            Ok(())
        };
        let mut s = Tsit5Stages::default();
        let mut mid = vec![];
        for h in [0.2, 0.1, 0.05] {
            let (mut y1, mut e, mut out) = ([0.0], [0.0], [0.0]);
            s.k[0] = vec![-1.0];
            tsit5_stages(&mut f, 0.0, &[1.0], h, &mut y1, &mut s).unwrap();
            tsit5_finish(&mut f, &y1, &mut e, &mut s).unwrap();
            tsit5_dense(&s, &[1.0], 0.0, &mut out);
            assert!((out[0] - 1.0).abs() < 1e-15);
            tsit5_dense(&s, &[1.0], h, &mut out);
            assert!((out[0] - y1[0]).abs() < 1e-14, "{} vs {}", out[0], y1[0]);
            tsit5_dense(&s, &[1.0], 0.5 * h, &mut out);
            mid.push((out[0] - (-0.5 * h).exp()).abs());
        }
        let ratios: Vec<f64> = mid.windows(2).map(|w| w[0] / w[1]).collect();
        assert!(
            ratios[1] < ratios[0],
            "midpoint ratios {ratios:?} must fall"
        );
        for r in &ratios {
            assert!(
                (30.0..50.0).contains(r),
                "midpoint ratios {ratios:?} ({mid:?})"
            );
        }
    }

    /// The stage combinations and the error norm reproduce the plain loops they replaced bit
    /// for bit, on both compiled copies: sums from 0 in stage order (signed zeros included,
    /// which an unrolled sum without the leading 0 would not keep), and the four-lane norm
    /// equals the sequential scan, a NaN in any lane or in the remainder giving +∞.
    #[test]
    fn combinations_and_norm_equal_the_plain_loops_bit_for_bit() {
        use crate::simd::{force_path, Path};
        let n = 23; // five lanes of four and a remainder of three
        let val = |i: usize, j: usize| -> f64 {
            match (i * 7 + j * 3) % 11 {
                0 => -0.0,
                1 => 0.0,
                r => ((i as f64 + 1.3) * (j as f64 + 0.7)).sin() * 10f64.powi(r as i32 - 5),
            }
        };
        let k: Vec<Vec<f64>> = (0..7)
            .map(|j| (0..n).map(|i| val(i, j)).collect())
            .collect();
        let y: Vec<f64> = (0..n).map(|i| val(i, 9)).collect();
        let h = 0.37;
        let plain = |w: &[f64]| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    let mut acc = 0.0;
                    for (j, wj) in w.iter().enumerate() {
                        acc += wj * k[j][i];
                    }
                    y[i] + h * acc
                })
                .collect()
        };
        for path in [Path::Portable, Path::Avx2] {
            force_path(path);
            let mut out = vec![0.0; n];
            combine::<5, BASE_PLUS_SCALED>(&mut out, &y, h, &a_row(4), rows(&k));
            let want = plain(tsit5::A[4]);
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&out), bits(&want), "{path:?}");
            let mut err = vec![0.0; n];
            combine::<7, SCALED>(&mut err, &[], h, &tsit5::BTILDE, rows(&k));
            let want: Vec<f64> = (0..n)
                .map(|i| {
                    let mut acc = 0.0;
                    for (j, b) in tsit5::BTILDE.iter().enumerate() {
                        acc += b * k[j][i];
                    }
                    h * acc
                })
                .collect();
            assert_eq!(bits(&err), bits(&want), "{path:?}");
            let sequential = |e: &[f64]| {
                let mut worst: f64 = 0.0;
                for i in 0..n {
                    let r = e[i].abs() / (1e-8 + 1e-6 * y[i].abs().max(out[i].abs()));
                    if r.is_nan() {
                        return f64::INFINITY;
                    }
                    worst = worst.max(r);
                }
                worst
            };
            let en = error_norm(&err, &y, &out, 1e-6, 1e-8);
            assert_eq!(en.to_bits(), sequential(&err).to_bits(), "{path:?}");
            for at in [0, 6, 21] {
                let mut e = err.clone();
                e[at] = f64::NAN;
                assert_eq!(error_norm(&e, &y, &out, 1e-6, 1e-8), f64::INFINITY);
            }
        }
        force_path(Path::Avx2);
    }

    #[test]
    fn hermite_is_exact_for_cubics() {
        let p = |t: f64| 2.0 * t * t * t - t * t + 3.0;
        let dp = |t: f64| 6.0 * t * t - 2.0 * t;
        let mut out = [0.0];
        hermite(
            0.5,
            &[p(0.5)],
            &[dp(0.5)],
            1.5,
            &[p(1.5)],
            &[dp(1.5)],
            0.8,
            &mut out,
        );
        assert!((out[0] - p(0.8)).abs() < 1e-14);
    }
}
