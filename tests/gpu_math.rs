//! `shaders/math.wgsl` on the adapter against Rust's f64 functions: sin, cos over |x| ≤ 1e4
//! (random, tiny, and next to multiples of π/2), atan2 over all quadrants and ratios, sqrt.
//! Errors in ulps of the kernel precision (the f32 reference is the f64 value rounded to f32).

use cablesweep::backend::gpu::{gpu_or_skip, Precision};
use common::gpu_kernels::eval_math;
use rand::{Rng, SeedableRng};

mod common;

fn ordered64(x: f64) -> i128 {
    let b = x.to_bits() as i64;
    (if b < 0 { i64::MIN - b } else { b }) as i128
}

fn ordered32(x: f32) -> i128 {
    let b = x.to_bits() as i32;
    (if b < 0 { i32::MIN - b } else { b }) as i128
}

fn ulps(precision: Precision, got: f64, want: f64) -> f64 {
    if got.is_nan() || want.is_nan() {
        return f64::INFINITY;
    }
    match precision {
        Precision::F64 => (ordered64(got) - ordered64(want)).abs() as f64,
        Precision::F32 => (ordered32(got as f32) - ordered32(want as f32)).abs() as f64,
    }
}

fn arguments(precision: Precision) -> Vec<(f64, f64)> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut v = vec![];
    let round = |x: f64| match precision {
        Precision::F64 => x,
        Precision::F32 => x as f32 as f64,
    };
    let y_for = |rng: &mut rand_chacha::ChaCha8Rng| -> f64 {
        let mag = 10f64.powf(rng.gen_range(-8.0..8.0));
        let y = if rng.gen_bool(0.5) { mag } else { -mag };
        round(y)
    };
    // uniform over |x| ≤ 1e4
    for _ in 0..20000 {
        let x = round(rng.gen_range(-1e4..1e4));
        let y = y_for(&mut rng);
        v.push((x, y));
    }
    // moderate and tiny magnitudes
    for _ in 0..4000 {
        let mag = 10f64.powf(rng.gen_range(-30.0..1.0));
        let x = round(if rng.gen_bool(0.5) { mag } else { -mag });
        let y = y_for(&mut rng);
        v.push((x, y));
    }
    // next to multiples of π/2 (where the reduction cancels), and their float neighbours
    for k in 1..6000i64 {
        let x = round(k as f64 * std::f64::consts::FRAC_PI_2);
        let next = match precision {
            Precision::F64 => [
                x,
                f64::from_bits(x.to_bits() + 1),
                f64::from_bits(x.to_bits() - 1),
            ],
            Precision::F32 => {
                let f = x as f32;
                [
                    f as f64,
                    f32::from_bits(f.to_bits() + 1) as f64,
                    f32::from_bits(f.to_bits() - 1) as f64,
                ]
            }
        };
        for s in [1.0, -1.0] {
            for x in next {
                v.push((s * x, 1.0));
            }
        }
    }
    // atan2 on the axes
    for &(x, y) in &[
        (0.0, 1.0),
        (0.0, -2.0),
        (3.0, 0.0),
        (-3.0, 0.0),
        (-1.0, 1e-30),
        (-1.0, -1e-30),
    ] {
        v.push((x, y));
    }
    v
}

struct Worst {
    ulps: f64,
    at: (f64, f64),
}

fn check(precision: Precision, tolerance_ulps: f64) {
    let Some(ctx) = gpu_or_skip() else { return };
    if !ctx.supports(precision) {
        assert!(
            std::env::var("CABLESWEEP_REQUIRE_GPU").as_deref() != Ok("1"),
            "adapter {} lacks SHADER_F64",
            ctx.report
        );
        eprintln!("skipping: adapter {} has no SHADER_F64", ctx.report);
        return;
    }
    let args = arguments(precision);
    let out = eval_math(ctx, precision, &args).unwrap();
    let names = ["sin", "cos", "atan2", "sqrt"];
    let mut worst: Vec<Worst> = names
        .iter()
        .map(|_| Worst {
            ulps: 0.0,
            at: (0.0, 0.0),
        })
        .collect();
    for (&(x, y), got) in args.iter().zip(&out) {
        let want = [x.sin(), x.cos(), y.atan2(x), x.abs().sqrt()];
        for f in 0..4 {
            let e = ulps(precision, got[f], want[f]);
            if e > worst[f].ulps {
                worst[f] = Worst {
                    ulps: e,
                    at: (x, y),
                };
            }
        }
    }
    eprintln!("adapter: {}", ctx.report);
    for (f, w) in worst.iter().enumerate() {
        eprintln!(
            "{precision:?} {:5}: max {} ulp over {} arguments (at x = {:e}, y = {:e})",
            names[f],
            w.ulps,
            args.len(),
            w.at.0,
            w.at.1
        );
    }
    for (f, w) in worst.iter().enumerate() {
        assert!(
            w.ulps <= tolerance_ulps,
            "{precision:?} {}: {} ulp at x = {:e}, y = {:e}",
            names[f],
            w.ulps,
            w.at.0,
            w.at.1
        );
    }
}

#[test]
fn math_f64_within_4_ulp() {
    check(Precision::F64, 4.0);
}

#[test]
fn math_f32_within_4_ulp() {
    check(Precision::F32, 4.0);
}
