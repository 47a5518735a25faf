// math.wgsl: sin, cos, atan2 and sqrt built from arithmetic and sqrt only, accurate to about
// one ulp in both precisions (fdlibm's kernels; Cody–Waite reduction by π/2).
//
// Domain: finite arguments; sin/cos are accurate for |x| < 2^20·π/2 (f64) and 8192·π/2 (f32),
// the range where k·C1 is exact (k = nearest integer to x·2/π). Beyond it they degrade
// gracefully, and k saturates past 2^31 (no undefined behaviour).
#import prelude

// π/2 = C1 + C2 + C3 + C4 + C5 (Cody–Waite). f32: four 11-bit parts and a 24-bit tail, so that
// k·C1…k·C4 are exact for |k| < 2^13; f64: three 33-bit parts and two 53-bit tails, exact for
// |k| < 2^20.
#ifdef F64
const PIO2_C1: Real = 1.5707963267341256;
const PIO2_C2: Real = 6.077100506303966e-11;
const PIO2_C3: Real = 2.0222662487111665e-21;
const PIO2_C4: Real = 8.4784276603689e-32;
const PIO2_C5: Real = 7.398504768267704e-49;
#else
const PIO2_C1: Real = 1.5703125;
const PIO2_C2: Real = 0.0004837512969970703;
const PIO2_C3: Real = 7.549533620476723e-08;
const PIO2_C4: Real = 2.5632829192545614e-12;
const PIO2_C5: Real = 6.123234262925839e-17;
#endif
const TWO_OVER_PI: Real = 0.6366197723675814;

// fdlibm __kernel_sin on [−π/4, π/4]: sin x = x + x³(S1 + x²·r), |error| < 2^−58.
const SIN_S1: Real = -1.66666666666666324348e-01;
const SIN_S2: Real = 8.33333333332248946124e-03;
const SIN_S3: Real = -1.98412698298579493134e-04;
const SIN_S4: Real = 2.75573137070700676789e-06;
const SIN_S5: Real = -2.50507602534068634195e-08;
const SIN_S6: Real = 1.58969099521155010221e-10;

// fdlibm __kernel_cos on [−π/4, π/4]: cos x = 1 − x²/2 + x⁴(C1 + …), |error| < 2^−58.
const COS_C1: Real = 4.16666666666666019037e-02;
const COS_C2: Real = -1.38888888888741095749e-03;
const COS_C3: Real = 2.48015872894767294178e-05;
const COS_C4: Real = -2.75573143513906633035e-07;
const COS_C5: Real = 2.08757232129817482790e-09;
const COS_C6: Real = -1.13596475577881948265e-11;

// fdlibm s_atan: atan on |t| < 7/16, and atan(0.5), atan(1), atan(1.5), atan(∞) as hi + lo
// (hi rounded to the precision, lo the rest).
const ATAN_T0: Real = 3.33333333333329318027e-01;
const ATAN_T1: Real = -1.99999999998764832476e-01;
const ATAN_T2: Real = 1.42857142725034663711e-01;
const ATAN_T3: Real = -1.11111104054623557880e-01;
const ATAN_T4: Real = 9.09088713343650656196e-02;
const ATAN_T5: Real = -7.69187620504482999495e-02;
const ATAN_T6: Real = 6.66107313738753120669e-02;
const ATAN_T7: Real = -5.83357013379057348645e-02;
const ATAN_T8: Real = 4.97687799461593236017e-02;
const ATAN_T9: Real = -3.65315727442169155270e-02;
const ATAN_T10: Real = 1.62858201153657823623e-02;
#ifdef F64
const ATAN_HI0: Real = 0.4636476090008061;
const ATAN_LO0: Real = 2.2698777452961687e-17;
const ATAN_HI1: Real = 0.7853981633974483;
const ATAN_LO1: Real = 3.061616997868383e-17;
const ATAN_HI2: Real = 0.982793723247329;
const ATAN_LO2: Real = 1.3903311031230998e-17;
const ATAN_HI3: Real = 1.5707963267948966;
const ATAN_LO3: Real = 6.123233995736766e-17;
const PI_HI: Real = 3.141592653589793;
const PI_LO: Real = 1.2246467991473532e-16;
#else
const ATAN_HI0: Real = 0.46364760398864746;
const ATAN_LO0: Real = 5.01215868808913e-09;
const ATAN_HI1: Real = 0.7853981852531433;
const ATAN_LO1: Real = -2.1855694143368964e-08;
const ATAN_HI2: Real = 0.9827937483787537;
const ATAN_LO2: Real = -2.5131424052915463e-08;
const ATAN_HI3: Real = 1.5707963705062866;
const ATAN_LO3: Real = -4.371138828673793e-08;
const PI_HI: Real = 3.1415927410125732;
const PI_LO: Real = -8.742277657347586e-08;
#endif

const REAL_PI: Real = 3.141592653589793;

fn real_sqrt(x: Real) -> Real {
    return sqrt(x);
}

// sin on [−π/4, π/4]
fn kernel_sin(x: Real) -> Real {
    let z = x * x;
    let v = z * x;
    let r = SIN_S2 + z * (SIN_S3 + z * (SIN_S4 + z * (SIN_S5 + z * SIN_S6)));
    return x + v * (SIN_S1 + z * r);
}

// cos on [−π/4, π/4]
fn kernel_cos(x: Real) -> Real {
    let z = x * x;
    let w = z * z;
    let r = z * (COS_C1 + z * (COS_C2 + z * COS_C3)) + w * w * (COS_C4 + z * (COS_C5 + z * COS_C6));
    let hz = Real(0.5) * z;
    let one_minus_hz = Real(1.0) - hz;
    return one_minus_hz + (((Real(1.0) - one_minus_hz) - hz) + z * r);
}

struct Reduced {
    r: Real,
    // quadrant: x ≈ k·π/2 + r, q = k mod 4
    q: i32,
}

// x = k·π/2 + r with |r| ≤ π/4 (about), Cody–Waite in five parts.
fn reduce_pio2(x: Real) -> Reduced {
    let half = select(Real(-0.5), Real(0.5), x >= Real(0.0));
    let k = i32(x * TWO_OVER_PI + half);
    let kf = Real(k);
    var r = x - kf * PIO2_C1;
    r = r - kf * PIO2_C2;
    r = r - kf * PIO2_C3;
    r = r - kf * PIO2_C4;
    r = r - kf * PIO2_C5;
    return Reduced(r, k & 3);
}

fn real_sin(x: Real) -> Real {
    let red = reduce_pio2(x);
    switch red.q {
        case 0: { return kernel_sin(red.r); }
        case 1: { return kernel_cos(red.r); }
        case 2: { return -kernel_sin(red.r); }
        default: { return -kernel_cos(red.r); }
    }
}

fn real_cos(x: Real) -> Real {
    let red = reduce_pio2(x);
    switch red.q {
        case 0: { return kernel_cos(red.r); }
        case 1: { return -kernel_sin(red.r); }
        case 2: { return -kernel_cos(red.r); }
        default: { return kernel_sin(red.r); }
    }
}

// (sin x, cos x) with one reduction (Rust's `sin_cos`).
fn real_sin_cos(x: Real) -> vec2<Real> {
    let red = reduce_pio2(x);
    let s = kernel_sin(red.r);
    let c = kernel_cos(red.r);
    switch red.q {
        case 0: { return vec2<Real>(s, c); }
        case 1: { return vec2<Real>(c, -s); }
        case 2: { return vec2<Real>(-s, -c); }
        default: { return vec2<Real>(-c, s); }
    }
}

// atan of a ≥ 0 (a may be +∞).
fn atan_nonneg(a: Real) -> Real {
    var t = a;
    var id = -1;
    if a >= Real(0.4375) {
        if a < Real(0.6875) {
            id = 0;
            t = (Real(2.0) * a - Real(1.0)) / (Real(2.0) + a);
        } else if a < Real(1.1875) {
            id = 1;
            t = (a - Real(1.0)) / (a + Real(1.0));
        } else if a < Real(2.4375) {
            id = 2;
            t = (a - Real(1.5)) / (Real(1.0) + Real(1.5) * a);
        } else {
            id = 3;
            t = Real(-1.0) / a;
        }
    }
    let z = t * t;
    let w = z * z;
    let s1 = z * (ATAN_T0 + w * (ATAN_T2 + w * (ATAN_T4 + w * (ATAN_T6 + w * (ATAN_T8 + w * ATAN_T10)))));
    let s2 = w * (ATAN_T1 + w * (ATAN_T3 + w * (ATAN_T5 + w * (ATAN_T7 + w * ATAN_T9))));
    if id < 0 {
        return t - t * (s1 + s2);
    }
    var hi = ATAN_HI3;
    var lo = ATAN_LO3;
    if id == 0 {
        hi = ATAN_HI0;
        lo = ATAN_LO0;
    } else if id == 1 {
        hi = ATAN_HI1;
        lo = ATAN_LO1;
    } else if id == 2 {
        hi = ATAN_HI2;
        lo = ATAN_LO2;
    }
    return hi - ((t * (s1 + s2) - lo) - t);
}

fn real_atan(x: Real) -> Real {
    let z = atan_nonneg(abs(x));
    return select(z, -z, x < Real(0.0));
}

// atan2(y, x) in (−π, π] for finite arguments; atan2(0, 0) = 0 (signed zeros are not
// distinguished: atan2(±0, x < 0) = π).
fn real_atan2(y: Real, x: Real) -> Real {
    let ax = abs(x);
    let ay = abs(y);
    if ay == Real(0.0) {
        return select(Real(0.0), REAL_PI, x < Real(0.0));
    }
    var z = atan_nonneg(ay / ax);
    if x < Real(0.0) {
        z = PI_HI - (z - PI_LO);
    }
    return select(z, -z, y < Real(0.0));
}

// ln 2 = LN2_HI + LN2_LO (fdlibm's split: LN2_HI has 32 significant bits, so k·LN2_HI is exact
// for the |k| ≤ 1100 of finite arguments)
const LN2_HI: Real = 6.93147180369123816490e-01;
const LN2_LO: Real = 1.90821492927058770002e-10;
const SQRT_HALF: Real = 0.70710678118654752440;

// ln x for finite x > 0 (the wind's log law and power law): x = m·2^e with m in [√½, √2)
// (by exact halvings and doublings: no frexp, whose f64 form needs 64-bit integers), ln m =
// 2 atanh(s), s = (m − 1)/(m + 1), |s| ≤ 0.172, by its series to s^23 (the next term is
// below 2^−58 of the result), then e·ln 2 added in two parts.
fn real_ln(x: Real) -> Real {
    var m = x;
    var e = 0;
    for (var i = 0; i < 1100 && m >= Real(2.0) * SQRT_HALF; i++) {
        m = m * Real(0.5);
        e = e + 1;
    }
    for (var i = 0; i < 1100 && m < SQRT_HALF; i++) {
        m = m * Real(2.0);
        e = e - 1;
    }
    let s = (m - Real(1.0)) / (m + Real(1.0));
    let z = s * s;
    var p = Real(1.0) / Real(23.0);
    for (var k = 21; k >= 1; k -= 2) {
        p = p * z + Real(1.0) / Real(k);
    }
    let ef = Real(e);
    return ef * LN2_HI + (ef * LN2_LO + Real(2.0) * s * p);
}

// e^x for finite x (below overflow): x = k ln 2 + r, |r| ≤ ln 2 / 2 (Cody–Waite in two parts),
// e^r by its Taylor series to r^18/18! (the next term is below 2^−60), then ·2^k by exact
// squarings (no ldexp).
fn real_exp(x: Real) -> Real {
    let half = select(Real(-0.5), Real(0.5), x >= Real(0.0));
    let k = i32(x / (LN2_HI + LN2_LO) + half);
    let kf = Real(k);
    let r = (x - kf * LN2_HI) - kf * LN2_LO;
    var p = Real(1.0);
    for (var n = 18; n >= 1; n -= 1) {
        p = Real(1.0) + p * r / Real(n);
    }
    var base = select(Real(2.0), Real(0.5), k < 0);
    var bits = abs(k);
    var scale = Real(1.0);
    for (var i = 0; i < 12 && bits > 0; i++) {
        if (bits & 1) == 1 {
            scale = scale * base;
        }
        base = base * base;
        bits = bits >> 1u;
    }
    return p * scale;
}
