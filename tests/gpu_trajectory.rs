//! `shaders/trajectory.wgsl` on the adapter against the CPU trajectories: `Profile::rate` /
//! `integral`, `PathCurve::eval` (orbit, spline, fixed), `TrackCurve::eval` (sines, spline,
//! extrapolated past the knots), `track_frame`, `TrackCurve::project`.
//!
//! Error of a quantity (scalar or 3-vector): |kernel − CPU| / max(|CPU|, floor). f64: ≤ 1e−12
//! with floor 1e−6. f32: ≤ 1e−4 with floor 1: the coefficients and arguments are rounded to
//! f32 (ε = 6e−8) and the phases k·s + φ reach ~30 rad, the spline parameters ~3000 m, so
//! the inherent f32 error is a few 1e−6 of the quantity's scale; 1e−4 leaves margin.

use cablesweep::backend::gpu::layout::TrajectoryPool;
use cablesweep::backend::gpu::{gpu_or_skip, Precision};
use cablesweep::scenario::{PiecewiseLinear, SineTerm, Track};
use cablesweep::trajectory::{track_frame, CubicSpline, PathCurve, Profile, TrackCurve, Vec3};
use common::gpu_kernels::{eval_trajectories, TrajectoryQuery, QUERY_OUT};
use rand::{Rng, SeedableRng};

mod common;

fn profile(t: &[f64], v: &[f64]) -> Profile {
    Profile::new(&PiecewiseLinear {
        t_s: t.to_vec(),
        value: v.to_vec(),
    })
}

struct Fixture {
    profiles: Vec<Profile>,
    paths: Vec<PathCurve>,
    tracks: Vec<TrackCurve>,
    pool: TrajectoryPool,
    // pool indices
    profile_ix: Vec<u32>,
    path_ix: Vec<u32>,
    track_ix: Vec<u32>,
}

fn fixture() -> Fixture {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let pi = std::f64::consts::PI;
    // profiles: the paper's release rate and orbit rate, one point, 16 random breakpoints
    let mut t16 = vec![-3.0];
    for _ in 1..16 {
        let last = *t16.last().unwrap();
        t16.push(last + rng.gen_range(0.1..1.5));
    }
    let v16: Vec<f64> = (0..16).map(|_| rng.gen_range(-5.0..20.0)).collect();
    let profiles = vec![
        profile(&[0.0, 1.0], &[0.0, 100.0]),
        profile(&[0.0, 2.0, 4.0], &[0.0, pi, 0.0]),
        profile(&[2.0], &[3.5]),
        profile(&t16, &v16),
    ];
    // a spline path through 12 random points, t in [0, 11]
    let knots: Vec<f64> = (0..12)
        .map(|i| {
            i as f64
                + if i > 0 && i < 11 {
                    rng.gen_range(-0.3..0.3)
                } else {
                    0.0
                }
        })
        .collect();
    let pts: Vec<Vec3> = (0..12)
        .map(|_| {
            Vec3::new(
                rng.gen_range(-50.0..50.0),
                rng.gen_range(-50.0..50.0),
                rng.gen_range(-50.0..50.0),
            )
        })
        .collect();
    let paths = vec![
        PathCurve::Orbit {
            origin: Vec3::zeros(),
            radius_a: Vec3::new(30.0, 0.0, 0.0),
            radius_b: Vec3::new(0.0, 0.0, 30.0),
            climb: Vec3::new(0.0, -4.0, 0.0),
            angular_rate: profiles[1].clone(),
        },
        PathCurve::Orbit {
            origin: Vec3::new(5.0, 100.0, -7.0),
            radius_a: Vec3::new(20.0, 3.0, 1.0),
            radius_b: Vec3::new(-1.0, 2.0, 25.0),
            climb: Vec3::new(0.5, -2.0, 0.25),
            angular_rate: profiles[3].clone(),
        },
        PathCurve::Spline(CubicSpline::new(knots, pts)),
        PathCurve::Fixed(Vec3::new(1.0, -2.0, 3.0)),
    ];
    // tracks: the paper's sines, 8-term sines in y and z, a spline through 40 waypoints
    let terms = |n: usize, rng: &mut rand_chacha::ChaCha8Rng| -> Vec<SineTerm> {
        (0..n)
            .map(|_| SineTerm {
                amplitude_m: rng.gen_range(-40.0..40.0),
                period_m: rng.gen_range(100.0..2000.0),
                phase_rad: rng.gen_range(-pi..pi),
            })
            .collect()
    };
    let mut way = vec![[0.0, 0.0, 0.0]];
    for i in 1..40 {
        let p: [f64; 3] = way[i - 1];
        way.push([
            p[0] + rng.gen_range(30.0..90.0),
            p[1] + rng.gen_range(-20.0..20.0),
            p[2] + rng.gen_range(-20.0..20.0),
        ]);
    }
    let tracks = vec![
        TrackCurve::new(&Track::Sines {
            y_terms: vec![SineTerm {
                amplitude_m: 35.0,
                period_m: 700.0,
                phase_rad: 0.0,
            }],
            z_terms: vec![SineTerm {
                amplitude_m: 7.0,
                period_m: 700.0,
                phase_rad: 0.0,
            }],
        }),
        TrackCurve::new(&Track::Sines {
            y_terms: terms(8, &mut rng),
            z_terms: terms(8, &mut rng),
        }),
        TrackCurve::new(&Track::Spline { waypoints_m: way }),
    ];
    let mut pool = TrajectoryPool::default();
    let profile_ix = profiles
        .iter()
        .map(|p| pool.push_profile(p).unwrap())
        .collect();
    let path_ix = paths.iter().map(|p| pool.push_path(p).unwrap()).collect();
    let track_ix = tracks.iter().map(|t| pool.push_track(t).unwrap()).collect();
    Fixture {
        profiles,
        paths,
        tracks,
        pool,
        profile_ix,
        path_ix,
        track_ix,
    }
}

fn err3(got: &[f64], want: &Vec3, floor: f64) -> f64 {
    let g = Vec3::new(got[0], got[1], got[2]);
    (g - want).norm() / want.norm().max(floor)
}

fn err1(got: f64, want: f64, floor: f64) -> f64 {
    (got - want).abs() / want.abs().max(floor)
}

fn check(precision: Precision, tol: f64, floor: f64) {
    let Some(ctx) = gpu_or_skip() else { return };
    if !ctx.supports(precision) {
        assert!(
            std::env::var("CABLESWEEP_REQUIRE_GPU").as_deref() != Ok("1"),
            "no SHADER_F64 on {}",
            ctx.report
        );
        eprintln!("skipping: adapter {} has no SHADER_F64", ctx.report);
        return;
    }
    let fx = fixture();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    // round an argument to the kernel precision, so both sides see the same input
    let r = |x: f64| match precision {
        Precision::F64 => x,
        Precision::F32 => x as f32 as f64,
    };
    let mut queries = vec![];
    for (i, _) in fx.profiles.iter().enumerate() {
        for _ in 0..200 {
            queries.push((
                i,
                TrajectoryQuery::Profile {
                    index: fx.profile_ix[i],
                    t: r(rng.gen_range(-6.0..25.0)),
                },
            ));
        }
        queries.push((
            i,
            TrajectoryQuery::Profile {
                index: fx.profile_ix[i],
                t: fx.profiles[i].t[0],
            },
        ));
    }
    for (i, _) in fx.paths.iter().enumerate() {
        for _ in 0..300 {
            queries.push((
                i,
                TrajectoryQuery::Path {
                    index: fx.path_ix[i],
                    t: r(rng.gen_range(-2.0..14.0)),
                },
            ));
        }
    }
    for (i, tc) in fx.tracks.iter().enumerate() {
        let hi = match tc {
            TrackCurve::Spline(sp) => sp.last_knot() + 100.0,
            _ => 3000.0,
        };
        for _ in 0..300 {
            queries.push((
                i,
                TrajectoryQuery::Track {
                    index: fx.track_ix[i],
                    s: r(rng.gen_range(-100.0..hi)),
                },
            ));
        }
        // projections of points about 0.5–5 m off the track, from a hint a few metres away
        for _ in 0..100 {
            let s0 = rng.gen_range(10.0..hi - 150.0);
            let j = tc.eval(s0);
            let (_, np1, np2) = track_frame(&j.d1);
            let p = j.pos + np1 * rng.gen_range(-5.0..5.0) + np2 * rng.gen_range(-5.0..5.0);
            let p = [r(p.x), r(p.y), r(p.z)];
            queries.push((
                i,
                TrajectoryQuery::Project {
                    index: fx.track_ix[i],
                    point: p,
                    hint: r(s0 + rng.gen_range(-3.0..3.0)),
                },
            ));
        }
    }
    for _ in 0..300 {
        let d = [
            r(rng.gen_range(-2.0..2.0)),
            r(rng.gen_range(-2.0..2.0)),
            r(rng.gen_range(-2.0..2.0)),
        ];
        queries.push((0, TrajectoryQuery::Frame { d1: d }));
    }
    // near-vertical tangents (the n_1 reference branch)
    queries.push((
        0,
        TrajectoryQuery::Frame {
            d1: [0.1, 1.0, -0.05],
        },
    ));
    queries.push((
        0,
        TrajectoryQuery::Frame {
            d1: [0.0, -3.0, 0.2],
        },
    ));

    let qs: Vec<TrajectoryQuery> = queries.iter().map(|q| q.1).collect();
    let out = eval_trajectories(ctx, precision, &fx.pool, &qs).unwrap();
    let mut worst = [0.0f64; 5];
    let names = ["profile", "path", "track", "frame", "project"];
    let mut worst_at: [Option<TrajectoryQuery>; 5] = [None; 5];
    let mut first_slopes = 0;
    for ((i, q), o) in queries.iter().zip(&out) {
        let o: &[f64; QUERY_OUT] = o;
        let (kind, e) = match *q {
            TrajectoryQuery::Profile { t, .. } => {
                let p = &fx.profiles[*i];
                if t == p.t[0] && p.t.len() >= 2 {
                    // issue 11 item 5: the first breakpoint takes the first segment's slope,
                    // computed here from the breakpoints, not from the CPU Profile (same
                    // tolerance as the comparison with the CPU below)
                    let want = (p.value[1] - p.value[0]) / (p.t[1] - p.t[0]);
                    assert!(
                        err1(o[1], want, floor) <= tol,
                        "{precision:?} profile {i}: slope {} at its first breakpoint, want {want}",
                        o[1]
                    );
                    first_slopes += 1;
                }
                let (rate, slope) = p.rate(t);
                let e = err1(o[0], rate, floor)
                    .max(err1(o[1], slope, floor))
                    .max(err1(o[2], p.integral(t), floor));
                (0, e)
            }
            TrajectoryQuery::Path { t, .. } => {
                let j = fx.paths[*i].eval(t);
                (
                    1,
                    err3(&o[0..3], &j.pos, floor)
                        .max(err3(&o[3..6], &j.d1, floor))
                        .max(err3(&o[6..9], &j.d2, floor)),
                )
            }
            TrajectoryQuery::Track { s, .. } => {
                let j = fx.tracks[*i].eval(s);
                (
                    2,
                    err3(&o[0..3], &j.pos, floor)
                        .max(err3(&o[3..6], &j.d1, floor))
                        .max(err3(&o[6..9], &j.d2, floor)),
                )
            }
            TrajectoryQuery::Frame { d1 } => {
                let (nt, np1, np2) = track_frame(&Vec3::from(d1));
                (
                    3,
                    err3(&o[0..3], &nt, floor)
                        .max(err3(&o[3..6], &np1, floor))
                        .max(err3(&o[6..9], &np2, floor)),
                )
            }
            TrajectoryQuery::Project { point, hint, .. } => {
                let (s, d) = fx.tracks[*i].project(&Vec3::from(point), hint);
                // the distance's error is set by the positions' (|p|), not by its own size
                let p = Vec3::from(point).norm();
                (4, err1(o[0], s, floor).max((o[1] - d).abs() / p.max(floor)))
            }
        };
        if e > worst[kind] || e.is_nan() {
            worst[kind] = e;
            worst_at[kind] = Some(*q);
        }
    }
    // the paper's release and orbit rates and the 16-breakpoint profile
    assert_eq!(first_slopes, 3);
    eprintln!("adapter: {}", ctx.report);
    for k in 0..5 {
        eprintln!(
            "{precision:?} {:8}: max relative error {:.3e}",
            names[k], worst[k]
        );
    }
    for k in 0..5 {
        assert!(
            worst[k] <= tol,
            "{precision:?} {}: {:e} at {:?}",
            names[k],
            worst[k],
            worst_at[k]
        );
    }
}

#[test]
fn trajectories_f64_match_cpu_to_1e_12() {
    check(Precision::F64, 1e-12, 1e-6);
}

#[test]
fn trajectories_f32_match_cpu_to_1e_4() {
    check(Precision::F32, 1e-4, 1.0);
}
