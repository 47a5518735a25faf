// prelude.wgsl: the scalar type and the small vector helpers shared by every stage.
//
// Every file is written over `Real`; the composer (src/backend/gpu/shader.rs, preprocess.rs)
// defines F64 or F32, which picks the alias below and any `#ifdef F64` constants. Write
// literals as `Real(…)` (or next to a `Real` operand) so that they become f64 in the f64
// build; a bare `let h = 0.5;` would stay f32.
//
// Only arithmetic, comparisons, `select`, `abs`, `sqrt` and conversions are used on Real:
// the f64 built-in transcendentals return garbage on some drivers (lavapipe), silently.

#ifdef F64
alias Real = f64;
// the unit roundoff ×2 of Real (f64::EPSILON)
const REAL_EPSILON: Real = 2.220446049250313e-16;
const REAL_MAX: Real = 1.7976931348623157e308;
#else
alias Real = f32;
const REAL_EPSILON: Real = 1.1920928955078125e-07;
const REAL_MAX: Real = 3.4028234663852886e38;
#endif

alias Vec3 = vec3<Real>;

// every constant, code and slot shared with the host, generated from Rust
// (src/backend/gpu/shader.rs generated_codes)
#import codes

fn v3_dot(a: Vec3, b: Vec3) -> Real {
    // the order of nalgebra's dot: x·x + y·y + z·z, left to right
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn v3_norm_squared(a: Vec3) -> Real {
    return v3_dot(a, a);
}

fn v3_norm(a: Vec3) -> Real {
    return sqrt(v3_dot(a, a));
}

fn v3_normalize(a: Vec3) -> Vec3 {
    return a / v3_norm(a);
}

fn v3_cross(a: Vec3, b: Vec3) -> Vec3 {
    return Vec3(a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x);
}

fn v3_zero() -> Vec3 {
    return Vec3(Real(0.0), Real(0.0), Real(0.0));
}
