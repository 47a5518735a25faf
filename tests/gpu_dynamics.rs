//! `shaders/dynamics.wgsl` on the adapter against `cablesweep::dynamics::evaluate`: many
//! deployments in one batch (1 to 40 links; C holding, exhausted, paying, disconnected and the
//! elastic end element, stretched and slack; tip on TP, free, fixed, on a path, released from
//! P; three-pass, stable, auto; bending on and off; directions off |u| = 1 in an axial wind).
//!
//! Error per deployment: max over the slots of |dy_gpu − dy_cpu| / max |dy_cpu| (the
//! derivative's scale), and the same for the evaluation scalars.
//!
//! f64: ≤ 1e−10. Exception: a forced three-pass on a cable turning by Θ beyond the auto
//! solver's limit θ_max (5 rad) amplifies rounding by ~e^Θ (three_pass.rs), so the CPU
//! reference itself is only good to ~ε·e^Θ there: ≤ 1e−10·e^(Θ−θ_max).
//!
//! f32: stable solver ≤ 1e−3, three-pass ≤ 5e−2 for Θ ≤ θ_max (not checked beyond). The
//! accelerations are small differences of large terms (in these cases, measured on the CPU:
//! point masses 1.6e−4 … 0.1 kg, median 6e−3; the largest load or tension per deployment
//! 0.1 N … 1e5 N, median ~1e2 N; the largest |a| per deployment median 3e4 m/s², up to
//! 9e5), and the three-pass also sweeps forward through n links and takes T = p + τq, whose
//! cancellation the sweep's rounding feeds: single precision keeps about 1e−5…1e−2 of the
//! derivative's scale (the measured worst cases are printed). f32 is for throughput studies,
//! not for the reference.

use cablesweep::backend::gpu::dynamics::{DeploymentInput, RhsBatch};
use cablesweep::backend::gpu::{gpu_or_skip, Precision};
use cablesweep::dynamics::{evaluate, SolverUsed, Workspace};
use cablesweep::model::{Model, TipMode};
use cablesweep::scenario::{Scenario, SolverChoice};
use cablesweep::state::{CMode, Link, Modes, Origin, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{PathCurve, Profile, Vec3};
use common::gpu_kernels::{eval_rhs, GpuStatus};
use rand::{Rng, SeedableRng};

mod common;

struct Case {
    model: Model,
    state: State,
    t: f64,
    y: Vec<f64>,
    label: String,
}

/// A sagging chain of `n` links from Ĉ(t) to a point near TP ahead of P̄, with random
/// transverse velocities (u̇ ⊥ u).
fn chain_state(
    model: &Model,
    n: usize,
    t: f64,
    rng: &mut rand_chacha::ChaCha8Rng,
) -> (State, Vec<f64>) {
    let c = model.c_path.eval(t);
    let s_tip = model.release_param(t).0 + rng.gen_range(5.0..30.0);
    let tip = model.track.eval(s_tip).pos;
    let sag = rng.gen_range(0.0..0.3) * (tip - c.pos).norm();
    let pts: Vec<Vec3> = (0..=n)
        .map(|i| {
            let f = i as f64 / n as f64;
            let jitter = if i > 0 && i < n {
                Vec3::new(
                    rng.gen_range(-0.2..0.2),
                    rng.gen_range(-0.2..0.2),
                    rng.gen_range(-0.2..0.2),
                )
            } else {
                Vec3::zeros()
            };
            c.pos + (tip - c.pos) * f - Vec3::new(0.0, sag * (std::f64::consts::PI * f).sin(), 0.0)
                + jitter
        })
        .collect();
    let mut y = vec![0.0; Y_HEAD + Y_PER_LINK * n];
    let mut links = vec![];
    for k in 0..n {
        let dvec = pts[k + 1] - pts[k];
        let len = dvec.norm();
        let u = dvec / len;
        let w = Vec3::new(
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
            rng.gen_range(-3.0..3.0),
        );
        let w = w - u * w.dot(&u);
        let i = Y_HEAD + Y_PER_LINK * k;
        y[i..i + 3].copy_from_slice(u.as_slice());
        y[i + 3..i + 6].copy_from_slice(w.as_slice());
        links.push(Link {
            id: k,
            origin: Origin::Initial,
            released_s: 0.0,
            length: len,
            mass: model.rho * len,
            drag_length: len * rng.gen_range(0.8..1.0),
        });
    }
    y[0] = links[0].length;
    let state = State {
        t,
        y: y.clone(),
        modes: Modes {
            links,
            c_mode: CMode::Holding,
            p_connected: true,
            released_p: 0,
            released_c: 0,
            payout_committed: 0.0,
            tip_hint: s_tip + rng.gen_range(-1.0..1.0),
            next_id: n,
            elastic_rest_length_m: 0.0,
            elastic_stiffness_n_per_m: 0.0,
            line: None,
        },
    };
    (state, y)
}

fn cases() -> Vec<Case> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let base = Model::new(&Scenario::paper_example()).unwrap();
    let mut out = vec![];
    let solvers = [
        SolverChoice::ThreePass,
        SolverChoice::Stable,
        SolverChoice::Auto,
    ];
    let c_modes = [
        CMode::Holding,
        CMode::Paying,
        CMode::Disconnected,
        CMode::Exhausted,
    ];
    let mut i = 0;
    for &n in &[1usize, 2, 3, 7, 15, 40] {
        for tip in 0..4 {
            for &c_mode in &c_modes {
                i += 1;
                let mut model = base.clone();
                model.solver = solvers[i % 3];
                if i % 4 == 1 {
                    model.bending_stiffness = 1e-3;
                    model.bending_damping = 2e-4;
                }
                model.tip = match tip {
                    0 => TipMode::Track,
                    1 => TipMode::Free,
                    2 => TipMode::Fixed(Vec3::zeros()),
                    _ => TipMode::Path(PathCurve::Orbit {
                        origin: Vec3::new(50.0, -10.0, 3.0),
                        radius_a: Vec3::new(5.0, 1.0, 0.0),
                        radius_b: Vec3::new(0.0, 2.0, 5.0),
                        climb: Vec3::new(1.0, 0.0, 0.0),
                        angular_rate: Profile::new(&cablesweep::scenario::PiecewiseLinear {
                            t_s: vec![0.0, 1.5, 3.0],
                            value: vec![0.5, 2.0, -1.0],
                        }),
                    }),
                };
                let t = rng.gen_range(0.0..4.0);
                let (mut state, mut y) = chain_state(&model, n, t, &mut rng);
                state.modes.c_mode = c_mode;
                if c_mode == CMode::Paying || c_mode == CMode::Disconnected {
                    y[1] = rng.gen_range(0.0..5.0);
                }
                // the tip released from P (free) in some track cases
                if tip == 0 && i % 5 == 0 {
                    state.modes.p_connected = false;
                }
                out.push(Case {
                    label: format!(
                        "n={n} tip={} c={c_mode:?} solver={:?} EI={} p_connected={}",
                        ["track", "free", "fixed", "path"][tip],
                        model.solver,
                        model.bending_stiffness,
                        state.modes.p_connected
                    ),
                    model,
                    state,
                    t,
                    y,
                });
            }
        }
    }
    // The elastic end element (issue 11): each paying case again in CMode::Elastic, stretched
    // (L > L_e: base tension k(L − L_e)) or slack (L < L_e: none), link 0's mass and drag
    // length frozen. A separate generator, so the cases above stay as they were.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let paying: Vec<usize> = (0..out.len())
        .filter(|&i| out[i].state.modes.c_mode == CMode::Paying)
        .collect();
    for (j, i) in paying.into_iter().enumerate() {
        let mut case = Case {
            model: out[i].model.clone(),
            state: out[i].state.clone(),
            t: out[i].t,
            y: out[i].y.clone(),
            label: String::new(),
        };
        case.model.axial_stiffness_n = Some(900.0);
        case.state.modes.c_mode = CMode::Elastic;
        let stretch = if j % 2 == 0 { 0.95 } else { 1.05 };
        case.state.modes.elastic_rest_length_m = case.y[0] * stretch;
        case.state.modes.elastic_stiffness_n_per_m = rng.gen_range(50.0..2000.0);
        case.label = out[i]
            .label
            .replace("c=Paying", &format!("c=Elastic L_e/L={stretch}"));
        out.push(case);
    }
    // Drag with |u| ≠ 1 (the integrated u drifts off unit length between projections): the
    // law's |w_t| is |w·u| on both backends (loads.rs). The WGSL once used |(w·u)u|, equal
    // only for |u| = 1: off by (|u| − 1) of the tangential drag, here ~1e−6 × 2 % of the
    // derivative's scale ≈ 1e−8 ≫ the 1e−10 tolerance. Air as in the paper (ρ_air > 0), the
    // wind along the first link so the tangential term is not negligible.
    let free_holding: Vec<usize> = (0..out.len())
        .filter(|&i| {
            out[i].model.tip == TipMode::Free && out[i].state.modes.c_mode == CMode::Holding
        })
        .collect();
    for i in free_holding {
        let mut case = Case {
            model: out[i].model.clone(),
            state: out[i].state.clone(),
            t: out[i].t,
            y: out[i].y.clone(),
            label: String::new(),
        };
        assert!(case.model.air_density > 0.0 && case.model.drag_tangential > 0.0);
        let n = case.state.modes.n_links();
        let u0 = Vec3::new(case.y[Y_HEAD], case.y[Y_HEAD + 1], case.y[Y_HEAD + 2]);
        case.model.wind = u0 * 30.0 + Vec3::new(0.0, 0.0, 5.0);
        for k in 0..n {
            let scale = 1.0 + 1e-6 * (k as f64 + 1.0) * if k % 2 == 0 { 1.0 } else { -1.0 };
            let j = Y_HEAD + Y_PER_LINK * k;
            for e in 0..3 {
                case.y[j + e] *= scale;
            }
        }
        case.state.y = case.y.clone();
        case.label = format!("{} axial wind, |u| - 1 ~ 1e-6", out[i].label);
        out.push(case);
    }
    out
}

fn rel(got: f64, want: f64, scale: f64) -> f64 {
    (got - want).abs() / scale.max(1e-300)
}

/// The tolerance for one deployment (module doc), None where nothing is asserted.
fn tolerance(
    precision: Precision,
    solver: Option<SolverUsed>,
    theta: f64,
    theta_max: f64,
) -> Option<f64> {
    let three_pass = solver == Some(SolverUsed::ThreePass);
    match precision {
        Precision::F64 if three_pass && theta > theta_max => {
            Some(1e-10 * (theta - theta_max).exp())
        }
        Precision::F64 => Some(1e-10),
        Precision::F32 if three_pass && theta > theta_max => None,
        Precision::F32 if three_pass => Some(5e-2),
        Precision::F32 => Some(1e-3),
    }
}

fn check(precision: Precision) {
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
    let cases = cases();
    let inputs: Vec<DeploymentInput> = cases
        .iter()
        .map(|c| DeploymentInput {
            model: &c.model,
            state: &c.state,
            t: c.t,
            y: &c.y,
        })
        .collect();
    let batch = RhsBatch::pack(&inputs, 48).unwrap();
    let clock = std::time::Instant::now();
    let out = eval_rhs(ctx, precision, &batch).unwrap();
    eprintln!(
        "{precision:?}: eval_rhs of {} deployments took {:?}",
        cases.len(),
        clock.elapsed()
    );
    // worst error relative to its tolerance, error, label
    let mut worst = (0.0f64, 0.0f64, String::new());
    let mut worst_info = (0.0f64, 0.0f64, String::new());
    let mut ws = Workspace::default();
    let mut compared = 0;
    for (d, c) in cases.iter().enumerate() {
        let mut dy = vec![0.0; c.y.len()];
        let cpu = evaluate(
            &c.model,
            &c.state.modes,
            c.t,
            &c.y,
            &mut dy,
            &mut ws,
            c.model.solver,
        );
        let gpu = &out.info[d];
        match cpu {
            Err(e) => {
                assert_ne!(
                    gpu.status,
                    GpuStatus::Ok,
                    "{}: CPU failed ({e:?}), GPU did not",
                    c.label
                );
                continue;
            }
            Ok(ev) => {
                assert_eq!(
                    gpu.status,
                    GpuStatus::Ok,
                    "{}: GPU failed, CPU did not",
                    c.label
                );
                if precision == Precision::F64 {
                    assert_eq!(gpu.solver, ev.solver, "{}", c.label);
                    // the conditioning estimate `auto` reads (three_pass.rs): max|T| there is
                    // off by about the estimate itself (within the factor 100 rhs_fused.rs
                    // allows), so the two agree to 1e−6 plus 100× the estimate, relative
                    let (r_gpu, r_cpu) = (gpu.residual, ev.residual);
                    assert!(
                        (r_gpu - r_cpu).abs() <= (1e-6 + 100.0 * r_cpu) * r_cpu,
                        "{}: residual gpu {r_gpu:e} cpu {r_cpu:e}",
                        c.label
                    );
                }
                // a free tip has no constraint force: exactly 0 on both sides, not rounding
                if ev.tip_force == Vec3::zeros() {
                    assert_eq!(gpu.tip_force, Vec3::zeros(), "{}: tip force", c.label);
                }
                let scale = dy.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
                let e = dy
                    .iter()
                    .zip(&out.dy[d])
                    .map(|(&w, &g)| rel(g, w, scale))
                    .fold(0.0, f64::max);
                let tol = tolerance(
                    precision,
                    ev.solver,
                    ev.turning,
                    c.model.sim.three_pass_max_turning_rad,
                );
                if std::env::var_os("GPU_DYN_VERBOSE").is_some() {
                    eprintln!(
                        "{:.2e} theta {:.2} tol {:?} {}",
                        e, ev.turning, tol, c.label
                    );
                }
                let Some(tol) = tol else { continue };
                if e / tol > worst.0 || e.is_nan() {
                    worst = (e / tol, e, c.label.clone());
                }
                let tscale = ev.tension_c.abs().max(ev.tip_force.norm()).max(1e-3);
                let ie = [
                    rel(gpu.tension_c, ev.tension_c, tscale),
                    rel(gpu.lddot, ev.lddot, scale),
                    rel(gpu.turning, ev.turning, ev.turning.max(1.0)),
                    rel(
                        gpu.release_speed,
                        ev.release_speed,
                        ev.release_speed.abs().max(1.0),
                    ),
                    rel(gpu.tip_param, ev.tip_param, ev.tip_param.abs().max(1.0)),
                    (gpu.tip_force - ev.tip_force).norm() / tscale,
                ]
                .into_iter()
                .fold(0.0, f64::max);
                if ie / tol > worst_info.0 || ie.is_nan() {
                    worst_info = (ie / tol, ie, c.label.clone());
                }
                compared += 1;
            }
        }
    }
    eprintln!("adapter: {}", ctx.report);
    eprintln!(
        "{precision:?}: {compared} of {} deployments compared; worst dy error {:.3e} = {:.2} of its tolerance ({}); evaluation {:.3e} = {:.2} ({})",
        cases.len(),
        worst.1,
        worst.0,
        worst.2,
        worst_info.1,
        worst_info.0,
        worst_info.2
    );
    assert!(compared > cases.len() * 3 / 4);
    assert!(worst.0 <= 1.0, "dy: {:e} at {}", worst.1, worst.2);
    assert!(
        worst_info.0 <= 1.0,
        "evaluation: {:e} at {}",
        worst_info.1,
        worst_info.2
    );
}

#[test]
fn rhs_f64_matches_cpu_evaluate_to_1e_10() {
    check(Precision::F64);
}

#[test]
fn rhs_f32_matches_cpu_evaluate_loosely() {
    check(Precision::F32);
}

#[test]
fn deployments_sharing_a_model_share_its_trajectories() {
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let state = State::initial(&model);
    let inputs: Vec<DeploymentInput> = (0..10)
        .map(|_| DeploymentInput {
            model: &model,
            state: &state,
            t: 0.0,
            y: &state.y,
        })
        .collect();
    let batch = RhsBatch::pack(&inputs, 4).unwrap();
    assert_eq!(batch.n_deployments(), 10);
    assert_eq!(batch.pool.paths.len(), 1);
    assert_eq!(batch.pool.tracks.len(), 1);
    // the orbit's angular rate and the release rate
    assert_eq!(batch.pool.profiles.len(), 2);
}
