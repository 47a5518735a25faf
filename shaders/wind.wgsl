// wind.wgsl: mirrors src/wind/ (same names where WGSL allows): WindField::mean_at,
// ShearProfile::factor, Gust::velocity, Turbulence::velocity, and the cable's stations
// (stations.rs Stations::place and ::sample, done inside dynamics.wgsl's kinematics).
//
// The field of each deployment is one `WindCoeffs` of a pool (src/backend/gpu/wind.rs packs
// it from the CPU's WindField: the mode table is drawn on the host from the seed). The kernel
// that imports this file declares the pool `winds` (dynamics.wgsl: group 1, binding 7).
#import math

// struct WindCoeffs: generated from its Rust twin (layout::shared_structs)

// ShearProfile::factor at n2 coordinate y (0 at and below the ground; log: below z0)
fn shear_factor(wf: u32, y: Real) -> Real {
    let kind = winds[wf].profile;
    let ground = winds[wf].ground_height_m;
    let h = y - ground;
    let p = winds[wf].profile_param;
    if kind == WIND_PROFILE_POWER {
        if h <= Real(0.0) {
            return Real(0.0);
        }
        // powf(h/h_ref, α) as e^{α ln(h/h_ref)} (no f64 pow on these devices)
        return real_exp(p * real_ln(h / (winds[wf].reference_height_m - ground)));
    }
    if h <= p {
        return Real(0.0);
    }
    return real_ln(h / p) / real_ln((winds[wf].reference_height_m - ground) / p);
}

// WindField::mean_at
fn wind_mean_at(wf: u32, x: Vec3) -> Vec3 {
    let mean = Vec3(winds[wf].mean[0], winds[wf].mean[1], winds[wf].mean[2]);
    if winds[wf].profile == WIND_PROFILE_NONE {
        return mean;
    }
    return mean * shear_factor(wf, x.y);
}

// WindField::gusts_at: Σ Gust::velocity, the shape sin²(π ξ/ℓ) over 0 < ξ < ℓ
fn wind_gusts_at(wf: u32, x: Vec3, t: Real) -> Vec3 {
    var v = v3_zero();
    let n = winds[wf].n_gusts;
    let speed = winds[wf].gust_speed;
    for (var g = 0u; g < n; g++) {
        let i = WIND_GUST_REALS * g;
        let amp = Vec3(winds[wf].gusts[i], winds[wf].gusts[i + 1u], winds[wf].gusts[i + 2u]);
        let len = winds[wf].gusts[i + 3u];
        let start = winds[wf].gusts[i + 4u];
        let dir = Vec3(winds[wf].gusts[i + 5u], winds[wf].gusts[i + 6u], winds[wf].gusts[i + 7u]);
        let xi = speed * (t - start) - v3_dot(dir, x);
        var shape = Real(0.0);
        if xi > Real(0.0) && xi < len {
            let s = real_sin(REAL_PI * xi / len);
            shape = s * s;
        }
        v += amp * shape;
    }
    return v;
}

// WindField::turbulence_at (Turbulence::velocity): Σ a cos(k·x − ω t + φ)
fn wind_turbulence_at(wf: u32, x: Vec3, t: Real) -> Vec3 {
    var u = v3_zero();
    let n = winds[wf].n_modes;
    for (var m = 0u; m < n; m++) {
        let i = WIND_MODE_REALS * m;
        let arg = winds[wf].modes[i] * x.x + winds[wf].modes[i + 1u] * x.y
            + winds[wf].modes[i + 2u] * x.z - winds[wf].modes[i + 3u] * t + winds[wf].modes[i + 4u];
        let amp = Vec3(winds[wf].modes[i + 5u], winds[wf].modes[i + 6u], winds[wf].modes[i + 7u]);
        u += amp * real_cos(arg);
    }
    return u;
}

// WindField::velocity
fn wind_velocity(wf: u32, x: Vec3, t: Real) -> Vec3 {
    return wind_mean_at(wf, x) + wind_gusts_at(wf, x, t) + wind_turbulence_at(wf, x, t);
}
