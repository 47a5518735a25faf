// integrate.wgsl: mirrors src/integrate.rs (merson_step, error_norm, step_factor, hermite) and
// State::project_links (src/state.rs) on the simulate kernel's banks.
//
// The y-like vectors of a deployment (y, the stage argument, y1, the located trial yc) live in
// banks of the `y_in` store and the derivative-like ones (k1 = f0, k2…k5, f1) in banks of the
// `dy_out` store, each bank `Y_HEAD + Y_PER_LINK * dims.max_links` slots, SoA within the store:
// slot s of bank b of deployment d at [(b * ys + s) * n_deployments + d]. `evaluate` (dynamics.wgsl,
// composed with its y/dy accessors offset by `y_bank` / `dy_bank`) reads and writes any bank.

const YB_Y: u32 = 0u;
const YB_TMP: u32 = 1u; // stage argument; also the interpolated sample
const YB_Y1: u32 = 2u;
const YB_YC: u32 = 3u; // Illinois trial sub-step; also the payout probe and the arrest
const N_YBANKS: u32 = 4u;
const FB_F0: u32 = 0u;
const FB_K2: u32 = 1u; // k2, then k5; also the scratch derivative of samples and probes
const FB_K3: u32 = 2u;
const FB_K4: u32 = 3u;
const FB_F1: u32 = 4u;
const FB_K5: u32 = 1u;
const FB_FS: u32 = 1u;
const N_FBANKS: u32 = 5u;

fn bank_slots() -> u32 {
    return Y_HEAD + Y_PER_LINK * dims.max_links;
}

fn yi(b: u32, s: u32, d: u32) -> u32 {
    return soa(b * bank_slots() + s, d);
}

fn yget(b: u32, s: u32, d: u32) -> Real {
    return y_in[yi(b, s, d)];
}

fn yset(b: u32, s: u32, d: u32, v: Real) {
    y_in[yi(b, s, d)] = v;
}

fn fget(b: u32, s: u32, d: u32) -> Real {
    return dy_out[yi(b, s, d)];
}

fn fset(b: u32, s: u32, d: u32, v: Real) {
    dy_out[yi(b, s, d)] = v;
}

fn yget3(b: u32, s: u32, d: u32) -> Vec3 {
    return Vec3(yget(b, s, d), yget(b, s + 1u, d), yget(b, s + 2u, d));
}

fn yset3(b: u32, s: u32, d: u32, v: Vec3) {
    yset(b, s, d, v.x);
    yset(b, s + 1u, d, v.y);
    yset(b, s + 2u, d, v.z);
}

// the length of y for the current number of links
fn y_len(d: u32) -> u32 {
    return Y_HEAD + Y_PER_LINK * deployments[d].n_links;
}

fn copy_ybank(src: u32, dst: u32, d: u32) {
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        yset(dst, i, d, yget(src, i, d));
    }
}

fn copy_fbank(src: u32, dst: u32, d: u32) {
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        fset(dst, i, d, fget(src, i, d));
    }
}

// State::project_links on bank b: returns the largest correction of |u|.
fn project_links(b: u32, d: u32) -> Real {
    var worst = Real(0.0);
    let n = deployments[d].n_links;
    for (var k = 0u; k < n; k++) {
        let i = Y_HEAD + Y_PER_LINK * k;
        var u = yget3(b, i, d);
        let norm = v3_norm(u);
        worst = max(worst, abs(norm - Real(1.0)));
        u = u / norm;
        var w = yget3(b, i + 3u, d);
        w = w - u * v3_dot(w, u);
        yset3(b, i, d, u);
        yset3(b, i + 3u, d, w);
    }
    return worst;
}

// error_norm: max_i |err_i| / (atol + rtol · max(|y0_i|, |y1_i|)), NaN → ∞ (REAL_MAX here).
// err_i = h(2k1 − 9k3 + 8k4 − k5)/30 is formed on the fly from the stage banks.
fn error_norm(d: u32, h: Real, y1: u32) -> Real {
    let n = y_len(d);
    var worst = Real(0.0);
    for (var i = 0u; i < n; i++) {
        let err = h * (Real(2.0) * fget(FB_F0, i, d) - Real(9.0) * fget(FB_K3, i, d) + Real(8.0) * fget(FB_K4, i, d) - fget(FB_K5, i, d)) / Real(30.0);
        let scale = consts.atol + consts.rtol * max(abs(yget(YB_Y, i, d)), abs(yget(y1, i, d)));
        let r = abs(err) / scale;
        if !(r == r) {
            return REAL_MAX;
        }
        worst = max(worst, r);
    }
    return worst;
}

// x^(1/5) for x in [1e-5, 1e5] by range reduction (factors of 32) and Newton (no f64 pow).
fn fifth_root(x: Real) -> Real {
    var a = x;
    var r = Real(1.0);
    for (var i = 0u; i < 8u && a >= Real(32.0); i++) {
        a = a / Real(32.0);
        r = r * Real(2.0);
    }
    for (var i = 0u; i < 8u && a < Real(1.0); i++) {
        a = a * Real(32.0);
        r = r / Real(2.0);
    }
    var z = Real(1.0) + (a - Real(1.0)) / Real(31.0);
    for (var i = 0u; i < 8u; i++) {
        let z2 = z * z;
        let z4 = z2 * z2;
        z = z - (z4 * z - a) / (Real(5.0) * z4);
    }
    return r * z;
}

// step_factor: 0.9·en^(−1/5), limited to [0.2, 5].
fn step_factor(en: Real) -> Real {
    if !(en > Real(0.0)) {
        return Real(5.0);
    }
    // outside (1.9e-4, 1845) the clamp decides
    if en <= Real(1.8e-4) {
        return Real(5.0);
    }
    if en >= Real(2.0e3) {
        return Real(0.2);
    }
    return clamp(Real(0.9) / fifth_root(en), Real(0.2), Real(5.0));
}

struct StepOut {
    en: Real,
    drift: Real,
}

// merson_step from (t, y = YB_Y, k1 = FB_F0) of size h, split at its evaluations (the
// simulate kernel has a single call site of evaluate(), see simulate.wgsl): stage s = 2…5
// writes the argument of k_s into YB_TMP; its time is t + merson_stage_dt(h, s).
fn merson_stage_dt(h: Real, s: u32) -> Real {
    if s <= 3u {
        return h / Real(3.0);
    }
    if s == 4u {
        return h / Real(2.0);
    }
    return h;
}

// the bank k_s goes to
fn merson_stage_bank(s: u32) -> u32 {
    if s == 2u {
        return FB_K2;
    }
    if s == 3u {
        return FB_K3;
    }
    if s == 4u {
        return FB_K4;
    }
    return FB_K5;
}

fn merson_stage_arg(d: u32, h: Real, s: u32) {
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        let y = yget(YB_Y, i, d);
        let k1 = fget(FB_F0, i, d);
        var v: Real;
        if s == 2u {
            v = y + h * k1 / Real(3.0);
        } else if s == 3u {
            v = y + h * (k1 + fget(FB_K2, i, d)) / Real(6.0);
        } else if s == 4u {
            v = y + h * (k1 + Real(3.0) * fget(FB_K3, i, d)) / Real(8.0);
        } else {
            v = y + h * (k1 - Real(3.0) * fget(FB_K3, i, d) + Real(4.0) * fget(FB_K4, i, d)) / Real(2.0);
        }
        yset(YB_TMP, i, d, v);
    }
}

// the end of the step into bank `out`, projected onto the rods (Sim::step); en is the error
// norm against the projected result, as on the CPU.
fn merson_finish(d: u32, h: Real, out: u32) -> StepOut {
    var so: StepOut;
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        yset(out, i, d, yget(YB_Y, i, d) + h * (fget(FB_F0, i, d) + Real(4.0) * fget(FB_K4, i, d) + fget(FB_K5, i, d)) / Real(6.0));
    }
    so.drift = project_links(out, d);
    so.en = error_norm(d, h, out);
    return so;
}

// hermite on [ta, tb] from (YB_Y, FB_F0) and (YB_Y1, FB_F1) at t, into YB_TMP.
fn hermite(d: u32, ta: Real, tb: Real, t: Real) {
    let h = tb - ta;
    let s = (t - ta) / h;
    let s2 = s * s;
    let s3 = s * s * s;
    let h00 = Real(2.0) * s3 - Real(3.0) * s2 + Real(1.0);
    let h10 = s3 - Real(2.0) * s2 + s;
    let h01 = Real(-2.0) * s3 + Real(3.0) * s2;
    let h11 = s3 - s2;
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        yset(YB_TMP, i, d, h00 * yget(YB_Y, i, d) + h10 * h * fget(FB_F0, i, d) + h01 * yget(YB_Y1, i, d) + h11 * h * fget(FB_F1, i, d));
    }
}
