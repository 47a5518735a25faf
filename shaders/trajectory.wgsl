// trajectory.wgsl: mirrors src/trajectory/ (same names, same arithmetic order): Profile
// rate/integral (piecewise.rs), CubicSpline eval (spline.rs), PathCurve eval (point_path.rs),
// TrackCurve eval/project and track_frame (track.rs).
//
// The coefficients live in four pools bound at group 0 (src/backend/gpu/layout.rs packs them;
// the structs below are its `#[repr(C)]` structs field for field). Functions take an index
// into a pool: WGSL cannot pass pointers to storage, and copying a spline would be 3.6 KB.
#import math

// Newton on the projection stops when |step| ≤ tol (1 + |s|) (track.rs uses 1e-15 in f64).
#ifdef F64
const PROJECT_TOL: Real = 1e-15;
#else
const PROJECT_TOL: Real = 2.4e-7;
#endif

// struct ProfileCoeffs: generated from its Rust twin (layout::shared_structs)

// struct SplineCoeffs: generated from its Rust twin (layout::shared_structs)

// struct PathCoeffs: generated from its Rust twin (layout::shared_structs)

// struct TrackCoeffs: generated from its Rust twin (layout::shared_structs)

#import bindings_trajectory

// Position and its first two derivatives (trajectory::Jet).
struct Jet {
    pos: Vec3,
    d1: Vec3,
    d2: Vec3,
}

fn a3(a: array<Real, 3>) -> Vec3 {
    return Vec3(a[0], a[1], a[2]);
}

// ---- Profile (piecewise.rs) ----

// index i with t[i] <= t < t[i+1], for t in [t[0], t[n-1])
fn profile_segment(p: u32, t: Real) -> u32 {
    let n = profiles[p].n;
    var i = 0u;
    for (var j = 1u; j + 1u < n; j++) {
        if profiles[p].t[j] > t {
            break;
        }
        i = j;
    }
    return i;
}

// Profile::rate: (rate, d rate/dt); the right-hand slope at every breakpoint, the first included
fn profile_rate(p: u32, t: Real) -> vec2<Real> {
    let n = profiles[p].n;
    if t < profiles[p].t[0] {
        return vec2<Real>(profiles[p].value[0], Real(0.0));
    }
    if t >= profiles[p].t[n - 1u] {
        return vec2<Real>(profiles[p].value[n - 1u], Real(0.0));
    }
    let i = profile_segment(p, t);
    let t0 = profiles[p].t[i];
    let v0 = profiles[p].value[i];
    let slope = (profiles[p].value[i + 1u] - v0) / (profiles[p].t[i + 1u] - t0);
    return vec2<Real>(v0 + slope * (t - t0), slope);
}

// Profile::integral: ∫_0^t rate, exact midpoint rule on the pieces between 0 and t.
fn profile_integral(p: u32, t: Real) -> Real {
    var lo = Real(0.0);
    var hi = t;
    var sign = Real(1.0);
    if t < Real(0.0) {
        lo = t;
        hi = Real(0.0);
        sign = Real(-1.0);
    }
    let n = profiles[p].n;
    var a = lo;
    var acc = Real(0.0);
    // the knots inside (lo, hi), then the last piece to hi as the loop's last pass: one call
    // site of profile_rate (lavapipe inlines every call, and each is a copy in its compile)
    for (var i = 0u; i <= n; i++) {
        var k = hi;
        if i < n {
            k = profiles[p].t[i];
            if !(k > lo && k < hi) {
                continue;
            }
        }
        acc += (k - a) * profile_rate(p, Real(0.5) * (a + k)).x;
        a = k;
    }
    return sign * acc;
}

// ---- CubicSpline (spline.rs) ----

fn spline_point(sp: u32, i: u32) -> Vec3 {
    return Vec3(splines[sp].point[3u * i], splines[sp].point[3u * i + 1u], splines[sp].point[3u * i + 2u]);
}

fn spline_m(sp: u32, i: u32) -> Vec3 {
    return Vec3(splines[sp].m[3u * i], splines[sp].m[3u * i + 1u], splines[sp].m[3u * i + 2u]);
}

// the largest i <= n-2 with knot[i] <= x (x within the knots): the CPU's binary search
fn spline_segment(sp: u32, x: Real) -> u32 {
    var lo = 0u;
    var hi = splines[sp].n - 1u;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if splines[sp].knot[mid] <= x {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

fn spline_eval_inside(sp: u32, x: Real) -> Jet {
    let i = spline_segment(sp, x);
    let k0 = splines[sp].knot[i];
    let k1 = splines[sp].knot[i + 1u];
    let h = k1 - k0;
    let a = (k1 - x) / h;
    let b = (x - k0) / h;
    let m0 = spline_m(sp, i);
    let m1 = spline_m(sp, i + 1u);
    let p0 = spline_point(sp, i);
    let p1 = spline_point(sp, i + 1u);
    let pos = p0 * a + p1 * b + (m0 * (a * a * a - a) + m1 * (b * b * b - b)) * (h * h / Real(6.0));
    let d1 = (p1 - p0) / h + (m1 * (Real(3.0) * b * b - Real(1.0)) - m0 * (Real(3.0) * a * a - Real(1.0))) * (h / Real(6.0));
    let d2 = m0 * a + m1 * b;
    return Jet(pos, d1, d2);
}

// CubicSpline::eval: linear extrapolation outside the knots
fn spline_eval(sp: u32, x: Real) -> Jet {
    let n = splines[sp].n;
    let first = splines[sp].knot[0];
    let last = splines[sp].knot[n - 1u];
    // one call site of spline_eval_inside, at x or at the end it is extrapolated from
    let outside = x < first || x > last;
    let end = select(last, first, x < first);
    let j = spline_eval_inside(sp, select(x, end, outside));
    if outside {
        return Jet(j.pos + j.d1 * (x - end), j.d1, v3_zero());
    }
    return j;
}

// ---- PathCurve (point_path.rs) ----

fn path_eval(pa: u32, t: Real) -> Jet {
    let c = paths[pa];
    if c.kind == PATH_SPLINE {
        return spline_eval(c.spline, t);
    }
    if c.kind == PATH_ORBIT {
        let origin = a3(c.origin);
        let ra = a3(c.radius_a);
        let rb = a3(c.radius_b);
        let climb = a3(c.climb);
        let alpha = profile_integral(c.profile, t);
        let rate = profile_rate(c.profile, t);
        let w = rate.x;
        let wdot = rate.y;
        let sc = real_sin_cos(alpha);
        let s = sc.x;
        let co = sc.y;
        let pos = origin + ra * (co - Real(1.0)) + rb * s + climb * t;
        let d1 = (rb * co - ra * s) * w + climb;
        let d2 = (rb * co - ra * s) * wdot - (ra * co + rb * s) * (w * w);
        return Jet(pos, d1, d2);
    }
    return Jet(a3(c.origin), v3_zero(), v3_zero());
}

// ---- TrackCurve (track.rs) ----

fn sine_term(tr: u32, z: bool, j: u32) -> Real {
    if z {
        return tracks[tr].z_terms[j];
    }
    return tracks[tr].y_terms[j];
}

// sines(): (f, f', f'') of Σ a sin(k x + φ)
fn track_sines(tr: u32, z: bool, x: Real) -> Vec3 {
    let n = select(tracks[tr].n_y, tracks[tr].n_z, z);
    var f = v3_zero();
    for (var i = 0u; i < n; i++) {
        let a = sine_term(tr, z, 3u * i);
        let k = sine_term(tr, z, 3u * i + 1u);
        let ph = sine_term(tr, z, 3u * i + 2u);
        let sc = real_sin_cos(k * x + ph);
        f.x += a * sc.x;
        f.y += a * k * sc.y;
        f.z -= a * k * k * sc.x;
    }
    return f;
}

// TrackCurve::eval
fn track_eval(tr: u32, s: Real) -> Jet {
    if tracks[tr].kind == TRACK_SPLINE {
        return spline_eval(tracks[tr].spline, s);
    }
    // y, then z, from one call site of track_sines (lavapipe inlines every call)
    var y = v3_zero();
    var z = v3_zero();
    for (var axis = 0u; axis < 2u; axis++) {
        let f = track_sines(tr, axis == 1u, s);
        if axis == 1u {
            z = f;
        } else {
            y = f;
        }
    }
    return Jet(Vec3(s, y.x, z.x), Vec3(Real(1.0), y.y, z.y), Vec3(Real(0.0), y.z, z.z));
}

// TrackCurve::project_jet: the TP point nearest p (Newton from hint), its distance, and the
// curve's jet there (the evaluation the distance is measured from: a caller needing r, r',
// r'' at s need not make it again)
struct Projection {
    s: Real,
    dist: Real,
    jet: Jet,
}

fn track_project_jet(tr: u32, p: Vec3, hint: Real) -> Projection {
    // up to 20 Newton steps, then the distance at the last point: that evaluation is the
    // loop's last pass, so that track_eval has one call site (lavapipe inlines every call)
    var s = hint;
    var dist = Real(0.0);
    var jet: Jet;
    var done = false;
    for (var it = 0; it <= 20; it++) {
        let j = track_eval(tr, s);
        let d = j.pos - p;
        if done || it == 20 {
            dist = v3_norm(d);
            jet = j;
            break;
        }
        let g = v3_dot(d, j.d1);
        let dg = v3_norm_squared(j.d1) + v3_dot(d, j.d2);
        if dg <= Real(0.0) {
            done = true;
            continue;
        }
        let step = g / dg;
        s -= step;
        done = abs(step) <= PROJECT_TOL * (Real(1.0) + abs(s));
    }
    return Projection(s, dist, jet);
}

// TrackCurve::project: (s, distance) of the TP point nearest p, Newton from hint
fn track_project(tr: u32, p: Vec3, hint: Real) -> vec2<Real> {
    let pr = track_project_jet(tr, p, hint);
    return vec2<Real>(pr.s, pr.dist);
}

// The tip frame on TP (Eq. 23): n_t, n_p1, n_p2
struct Frame {
    nt: Vec3,
    np1: Vec3,
    np2: Vec3,
}

fn track_frame(d1: Vec3) -> Frame {
    let nt = v3_normalize(d1);
    var reference = Vec3(Real(1.0), Real(0.0), Real(0.0));
    if abs(nt.y) < Real(0.9) {
        reference = Vec3(Real(0.0), Real(1.0), Real(0.0));
    }
    let np2 = v3_normalize(v3_cross(nt, reference));
    let np1 = v3_cross(np2, nt);
    return Frame(nt, np1, np2);
}
