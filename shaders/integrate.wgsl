// integrate.wgsl: mirrors src/integrate.rs (merson_step, error_norm, step_factor, hermite,
// tsit5_stages, tsit5_finish, tsit5_dense) and State::project_links (src/state.rs) on the
// simulate kernel's banks.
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
const FB_F0: u32 = 0u;
const FB_K2: u32 = 1u; // k2, then k5; also the scratch derivative of samples and probes
const FB_K3: u32 = 2u;
const FB_K4: u32 = 3u;
const FB_F1: u32 = 4u;
const FB_K5: u32 = 1u;
const FB_FS: u32 = 1u;
// Tsitouras: FB_F0 (k1 of both stage sets), FB_FS, FB_F1 and two sets of k2…k7 in the other
// twelve banks (ts5_bank); the host allocates N_FBANKS_TSIT5 banks for a Tsitouras batch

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

// the length of y for the current number of links (the elastic line: of nodes)
fn y_len(d: u32) -> u32 {
    if deployments[d].c_mode == C_ELASTIC_LINE {
        return Y_HEAD + Y_PER_LINK * deployments[d].n_nodes;
    }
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
    // State::rigid_links: the elastic line's nodes are no rods
    let n = select(deployments[d].n_links, 0u, deployments[d].c_mode == C_ELASTIC_LINE);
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

// The dy bank of stage s = 1…7 in stage set `ks` (0 or 1): k1 is f0 for both sets (the CPU
// copies f0 into k[0] of Sim::ts and Sim::ts_sub alike); k2…k7 of set 0 in banks 2, 3, 5…8,
// of set 1 in 9…14 (FB_FS = 1 and FB_F1 = 4 stay free).
fn ts5_bank(ks: u32, s: u32) -> u32 {
    if s <= 1u {
        return FB_F0;
    }
    let i = 6u * ks + s - 2u;
    return select(i + 2u, i + 3u, i >= 2u);
}

// the time of stage s = 2…7 of a step of size h from t: t + c_s h (tsit5_stages), and k7 at
// t + h (tsit5_finish)
fn ts5_stage_time(t: Real, h: Real, s: u32) -> Real {
    switch s {
        case 2u: {
            return t + TS5_C2 * h;
        }
        case 3u: {
            return t + TS5_C3 * h;
        }
        case 4u: {
            return t + TS5_C4 * h;
        }
        case 5u: {
            return t + TS5_C5 * h;
        }
        case 6u: {
            return t + TS5_C6 * h;
        }
        default: {
            return t + h;
        }
    }
}

// the argument of stage s = 2…6 from (YB_Y, k1…k_{s−1} of `ks`) into YB_TMP: y + h Σ a_sj k_j,
// summed in the CPU's order
fn ts5_stage_arg(d: u32, h: Real, ks: u32, s: u32) {
    let n = y_len(d);
    let b2 = ts5_bank(ks, 2u);
    let b3 = ts5_bank(ks, 3u);
    let b4 = ts5_bank(ks, 4u);
    let b5 = ts5_bank(ks, 5u);
    for (var i = 0u; i < n; i++) {
        let k1 = fget(FB_F0, i, d);
        var acc: Real;
        if s == 2u {
            acc = TS5_A21 * k1;
        } else if s == 3u {
            acc = TS5_A31 * k1 + TS5_A32 * fget(b2, i, d);
        } else if s == 4u {
            acc = TS5_A41 * k1 + TS5_A42 * fget(b2, i, d) + TS5_A43 * fget(b3, i, d);
        } else if s == 5u {
            acc = TS5_A51 * k1 + TS5_A52 * fget(b2, i, d) + TS5_A53 * fget(b3, i, d) + TS5_A54 * fget(b4, i, d);
        } else {
            acc = TS5_A61 * k1 + TS5_A62 * fget(b2, i, d) + TS5_A63 * fget(b3, i, d) + TS5_A64 * fget(b4, i, d) + TS5_A65 * fget(b5, i, d);
        }
        yset(YB_TMP, i, d, yget(YB_Y, i, d) + h * acc);
    }
}

// the fifth-order solution y + h Σ b_j k_j (j ≤ 6) into bank `out`, projected onto the rods
// (Sim::step); returns the projection's size
fn ts5_solution(d: u32, h: Real, ks: u32, out: u32) -> Real {
    let n = y_len(d);
    let b2 = ts5_bank(ks, 2u);
    let b3 = ts5_bank(ks, 3u);
    let b4 = ts5_bank(ks, 4u);
    let b5 = ts5_bank(ks, 5u);
    let b6 = ts5_bank(ks, 6u);
    for (var i = 0u; i < n; i++) {
        let acc = TS5_B1 * fget(FB_F0, i, d) + TS5_B2 * fget(b2, i, d) + TS5_B3 * fget(b3, i, d) + TS5_B4 * fget(b4, i, d) + TS5_B5 * fget(b5, i, d) + TS5_B6 * fget(b6, i, d);
        yset(out, i, d, yget(YB_Y, i, d) + h * acc);
    }
    return project_links(out, d);
}

// error_norm of the estimate h Σ (b_j − b̂_j) k_j (tsit5_finish, k7 included), formed on the fly,
// against (YB_Y, bank y1)
fn ts5_error_norm(d: u32, h: Real, ks: u32, y1: u32) -> Real {
    let n = y_len(d);
    let b2 = ts5_bank(ks, 2u);
    let b3 = ts5_bank(ks, 3u);
    let b4 = ts5_bank(ks, 4u);
    let b5 = ts5_bank(ks, 5u);
    let b6 = ts5_bank(ks, 6u);
    let b7 = ts5_bank(ks, 7u);
    var worst = Real(0.0);
    for (var i = 0u; i < n; i++) {
        let acc = TS5_BT1 * fget(FB_F0, i, d) + TS5_BT2 * fget(b2, i, d) + TS5_BT3 * fget(b3, i, d) + TS5_BT4 * fget(b4, i, d) + TS5_BT5 * fget(b5, i, d) + TS5_BT6 * fget(b6, i, d) + TS5_BT7 * fget(b7, i, d);
        let err = h * acc;
        let scale = consts.atol + consts.rtol * max(abs(yget(YB_Y, i, d)), abs(yget(y1, i, d)));
        let r = abs(err) / scale;
        if !(r == r) {
            return REAL_MAX;
        }
        worst = max(worst, r);
    }
    return worst;
}

// the weight h θ b_i(θ) of stage i in the dense output (Horner in θ, as tsit5_dense)
fn ts5_weight(h: Real, th: Real, r0: Real, r1: Real, r2: Real, r3: Real) -> Real {
    return h * th * (r0 + th * (r1 + th * (r2 + th * r3)));
}

// tsit5_dense: the step of size h from (t0, YB_Y) whose stages are in `ks`, at t, into bank
// `out` (not projected: the caller projects, as on the CPU)
fn ts5_dense(d: u32, ks: u32, t0: Real, h: Real, t: Real, out: u32) {
    let th = (t - t0) / h;
    let w1 = ts5_weight(h, th, TS5_R10, TS5_R11, TS5_R12, TS5_R13);
    let w2 = ts5_weight(h, th, TS5_R20, TS5_R21, TS5_R22, TS5_R23);
    let w3 = ts5_weight(h, th, TS5_R30, TS5_R31, TS5_R32, TS5_R33);
    let w4 = ts5_weight(h, th, TS5_R40, TS5_R41, TS5_R42, TS5_R43);
    let w5 = ts5_weight(h, th, TS5_R50, TS5_R51, TS5_R52, TS5_R53);
    let w6 = ts5_weight(h, th, TS5_R60, TS5_R61, TS5_R62, TS5_R63);
    let w7 = ts5_weight(h, th, TS5_R70, TS5_R71, TS5_R72, TS5_R73);
    let b2 = ts5_bank(ks, 2u);
    let b3 = ts5_bank(ks, 3u);
    let b4 = ts5_bank(ks, 4u);
    let b5 = ts5_bank(ks, 5u);
    let b6 = ts5_bank(ks, 6u);
    let b7 = ts5_bank(ks, 7u);
    let n = y_len(d);
    for (var i = 0u; i < n; i++) {
        let acc = w1 * fget(FB_F0, i, d) + w2 * fget(b2, i, d) + w3 * fget(b3, i, d) + w4 * fget(b4, i, d) + w5 * fget(b5, i, d) + w6 * fget(b6, i, d) + w7 * fget(b7, i, d);
        yset(out, i, d, yget(YB_Y, i, d) + acc);
    }
}
