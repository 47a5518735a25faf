//! Parity function by function (issue 19 item 2): every function of `shaders/dynamics.wgsl`,
//! called by the test kernel `kernel_dynamics_parts.wgsl` (host side:
//! `common/dynamics_parts.rs`) on the dynamics kernel's buffers, against the Rust it mirrors
//! on the same f64 inputs. `tests/gpu_dynamics.rs` checks `evaluate` whole; this checks its
//! parts. Every output is NaN before the call (dy, the scratch, the results), so an output a
//! function fails to write fails the comparison.
//!
//! The states: a sagging chain of 1, 2, 3, 7, 15 and 40 links from Ĉ(t) towards TP with
//! random rod velocities, the directions drifted off |u| = 1 by up to 1e−3 in half of them
//! (the integrator's state between projections: the solvers keep |u|² and the drag's |w·u|);
//! C holding, paying (L̇ ≠ 0), exhausted, disconnected and the elastic end element stretched
//! and slack; the tip on TP, released from P (free), free, fixed and on a path; bending on in
//! a third; a folded 15- and 40-link chain (Θ ≫ θ_max); edge cases where a divisor vanishes.
//!
//! Functions covered, each against (Rust):
//! - `drag`, `drag_in` (loads.rs `drag`, `drag_in`), with w = 0 and w ∥ u;
//! - `elastic_tension` (`Modes::elastic_tension`), slack, at rest, stretched;
//! - `link_len`, `link_mass`, `link_drag_len` (rhs.rs `kinematics`' lengths and masses and
//!   `evaluate`'s per-link arrays for the drag length: no Rust function has that cut);
//! - `tip_resolve`, `tip_free_projection` (`Tip::resolve`, `Tip::free_projection`);
//! - `choose_residual`, `tip_step` (pass.rs, `tip_step` with `homogeneous`), every residual on
//!   every tip kind, ties in `choose_residual`;
//! - `is_finite` (`f64::is_finite`); `conditioning` (three_pass.rs computes it inline in
//!   `three_pass_arrays`: compared with those lines transcribed here, and through
//!   `solve_three_pass`'s residual against the Rust's);
//! - `solve_three_pass` (rhs.rs `solve_arrays` with the three-pass: `three_pass_arrays` and
//!   Newton), its pieces p, q per link; `solve_stable_with` (the same with the stable path,
//!   `stable_arrays`) and its tensions; `solve_stable` (stable.rs `solve_stable` with the rod
//!   terms of `evaluate`'s kinematics); `solve` (`solve_arrays`, auto below and above θ_max and
//!   above AUTO_MAX_RESIDUAL); for each: status (the singular cases: a right-angle kink, a zero
//!   slope, a zero pivot, a non-finite τ), solver, T_0, L̈, the residual, the tip's
//!   constraint force and ü of every link;
//! - `write_link_udd` (the assembly of ü in rhs.rs `evaluate`, transcribed: no Rust function
//!   of that cut), growing first link or not;
//! - `kinematics` (rhs.rs `kinematics` for Ĉ's jet, positions, velocities; chain.rs
//!   `turning_angle`; gravity plus `drag` / `drag_in` for the known forces, with the wind of
//!   `rhs::sample_wind` in a sheared, gusty, turbulent field; `evaluate`'s rod terms), and u̇;
//! - `add_bending` (loads.rs `add_bending_arrays`), on and off, from joint 1 when disconnected;
//! - `sample_turbulence`, `ws_wind` (`Stations::place` and `Stations::sample` on the
//!   turbulence alone) at several station spacings.
//!
//! The accessors (soa, y_at, y_u, y_w, set_dy, set_dy3, ws_*, tri, set_tri, coeffs_of) are
//! exercised by all of these.
//!
//! Tolerances, relative to the largest magnitude of the compared vector (an exactly zero one
//! must come back exactly zero):
//! - SAME = 1e−12 where the arithmetic is the same operation for operation (dynamics.wgsl
//!   writes the CPU's operations in the CPU's order; lavapipe may contract a·b + c into an fma
//!   and its sqrt may differ by an ulp: a few ulps per operation over O(100) operations stays
//!   far below 1e−12, as in tests/gpu_stages.rs);
//! - WIND = 1e−10 where the wind field's trigonometry enters (math.wgsl's f64 sin/cos are not
//!   libm's: tests/gpu_wind.rs bounds the field at 1e−9 m/s on winds of ~10–30 m/s, ~5e−11
//!   relative; the drag is quadratic in the wind: 1e−10);
//! - the three-pass: SAME + 100 × its own conditioning estimate (n·ε·max(|p|, |τq|)/max|T|,
//!   three_pass.rs: the tensions' relative rounding error, which the two backends' different
//!   roundings each make), so beyond θ_max, where forward shooting amplifies rounding by
//!   ~e^Θ (tests/gpu_dynamics.rs), the bound grows as the method's own error does.
//!
//! Measured on lavapipe (each test prints its worst): most functions agree bit for bit; the
//! kinematics to 1.3e−15, ü and the stable path to ~1e−15, the turbulence to 5e−17; the
//! three-pass's closest approach to its bound is 0.007 of it. Each comparison was checked to
//! fail: one-line perturbations of each function in dynamics.wgsl (a sign, a factor
//! 1 + 1e−7, |u|² replaced by 1, a tie broken the other way, a store removed) each made its
//! test fail.

use cablesweep::backend::gpu::codes::{
    SOLVER_AUTO, SOLVER_STABLE, SOLVER_THREE_PASS, STATUS_KINK, STATUS_NONFINITE, STATUS_OK,
    STATUS_PIVOT, STATUS_SLOPE, USED_NONE, USED_STABLE, USED_THREE_PASS,
};
use cablesweep::backend::gpu::{gpu_or_skip, GpuContext, REQUIRE_GPU_ENV};
use cablesweep::dynamics::chain::turning_angle;
use cablesweep::dynamics::loads::{add_bending_arrays, drag, drag_in};
use cablesweep::dynamics::pass::{choose_residual, homogeneous, tip_step, Residual};
use cablesweep::dynamics::rhs::{evaluate_with_base, kinematics, sample_wind, solve_arrays};
use cablesweep::dynamics::soa::LinkArrays;
use cablesweep::dynamics::stable::solve_stable;
use cablesweep::dynamics::{
    Base, ChainProblem, ChainSolution, Singular, SolverUsed, Tip, Workspace,
};
use cablesweep::model::{Model, TipMode};
use cablesweep::scenario::{PiecewiseLinear, Scenario, SolverChoice, Wind};
use cablesweep::state::{CMode, Link, Modes, Origin, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{track_frame, PathCurve, Profile, Vec3};
use cablesweep::wind::{Stations, WindField};
use common::dynamics_parts::{residual_code, run_parts, Op, PartCase, PartResult};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

mod common;

/// Same arithmetic: see the header.
const SAME: f64 = 1e-12;
/// The wind field's trigonometry: see the header.
const WIND: f64 = 1e-10;

fn ctx() -> Option<&'static GpuContext> {
    let ctx = gpu_or_skip()?;
    if !ctx.report.shader_f64 {
        assert!(
            std::env::var(REQUIRE_GPU_ENV).as_deref() != Ok("1"),
            "{REQUIRE_GPU_ENV}=1 but the adapter has no SHADER_F64: {}",
            ctx.report
        );
        eprintln!("skipping: the adapter has no SHADER_F64");
        return None;
    }
    Some(ctx)
}

/// The test kernel compiles once (minutes on lavapipe): the tests take turns.
static ADAPTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn run(ctx: &GpuContext, cases: &[PartCase]) -> Vec<PartResult> {
    let _turn = ADAPTER.lock().unwrap_or_else(|e| e.into_inner());
    run_parts(ctx, cases).expect("the dynamics parts kernel runs")
}

/// max |g − c| ≤ tol · max |c| (exactly equal where c is all zero); returns the error
/// relative to that scale.
fn assert_vec_close(what: &str, g: &[f64], c: &[f64], tol: f64) -> f64 {
    assert_eq!(g.len(), c.len(), "{what}: lengths");
    let scale = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let mut worst = 0.0f64;
    for (i, (a, b)) in g.iter().zip(c).enumerate() {
        let diff = (a - b).abs();
        assert!(
            diff <= tol * scale,
            "{what}[{i}]: GPU {a:e}, CPU {b:e} (diff {diff:e}, allowed {:e})",
            tol * scale
        );
        if scale > 0.0 {
            worst = worst.max(diff / scale);
        }
    }
    worst
}

fn flat(v: &[Vec3]) -> Vec<f64> {
    v.iter().flat_map(|x| [x.x, x.y, x.z]).collect()
}

fn v3(o: &[f64]) -> Vec3 {
    Vec3::new(o[0], o[1], o[2])
}

fn report(what: &str, cases: usize, worst: f64) {
    eprintln!("{what}: {cases} cases, worst relative difference {worst:.2e}");
}

// ---- the states ----

struct Setup {
    label: String,
    model: Model,
    state: State,
}

fn rand_vec(rng: &mut ChaCha8Rng, r: f64) -> Vec3 {
    Vec3::new(
        rng.gen_range(-r..r),
        rng.gen_range(-r..r),
        rng.gen_range(-r..r),
    )
}

/// A sagging chain of `n` links from Ĉ(t) to a point near TP ahead of P̄ (as
/// tests/gpu_dynamics.rs), u̇ ⊥ u random; with `drift`, each u_k scaled by 1 + δ_k,
/// |δ_k| ≤ 1e−3.
fn chain_state(model: &Model, n: usize, t: f64, drift: bool, rng: &mut ChaCha8Rng) -> State {
    let c = model.c_path.eval(t);
    let s_tip = model.release_param(t).0 + rng.gen_range(5.0..30.0);
    let tip = model.track.eval(s_tip).pos;
    let sag = rng.gen_range(0.0..0.3) * (tip - c.pos).norm();
    let pts: Vec<Vec3> = (0..=n)
        .map(|i| {
            let f = i as f64 / n as f64;
            let jitter = if i > 0 && i < n {
                rand_vec(rng, 0.2)
            } else {
                Vec3::zeros()
            };
            c.pos + (tip - c.pos) * f - Vec3::new(0.0, sag * (std::f64::consts::PI * f).sin(), 0.0)
                + jitter
        })
        .collect();
    let dirs: Vec<(Vec3, f64)> = (0..n)
        .map(|k| {
            let d = pts[k + 1] - pts[k];
            (d / d.norm(), d.norm())
        })
        .collect();
    state_of(model, t, &dirs, drift, s_tip, rng)
}

/// The state with links (direction, length); u̇ ⊥ u random.
fn state_of(
    model: &Model,
    t: f64,
    dirs: &[(Vec3, f64)],
    drift: bool,
    tip_hint: f64,
    rng: &mut ChaCha8Rng,
) -> State {
    let n = dirs.len();
    let mut y = vec![0.0; Y_HEAD + Y_PER_LINK * n];
    let mut links = vec![];
    for (k, &(u, len)) in dirs.iter().enumerate() {
        let w = rand_vec(rng, 3.0);
        let w = w - u * w.dot(&u);
        let scale = if drift {
            1.0 + rng.gen_range(-1e-3..1e-3)
        } else {
            1.0
        };
        let i = Y_HEAD + Y_PER_LINK * k;
        y[i..i + 3].copy_from_slice((u * scale).as_slice());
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
    State {
        t,
        y,
        modes: Modes {
            links,
            c_mode: CMode::Holding,
            p_connected: true,
            released_p: 0,
            released_c: 0,
            payout_committed: 0.0,
            tip_hint,
            next_id: n,
            elastic_rest_length_m: 0.0,
            elastic_stiffness_n_per_m: 0.0,
            line: None,
        },
    }
}

fn orbit_tip() -> TipMode {
    TipMode::Path(PathCurve::Orbit {
        origin: Vec3::new(50.0, -10.0, 3.0),
        radius_a: Vec3::new(5.0, 1.0, 0.0),
        radius_b: Vec3::new(0.0, 2.0, 5.0),
        climb: Vec3::new(1.0, 0.0, 0.0),
        angular_rate: Profile::new(&PiecewiseLinear {
            t_s: vec![0.0, 1.5, 3.0],
            value: vec![0.5, 2.0, -1.0],
        }),
    })
}

/// The C modes of the setups: (mode, L_e/L for the elastic end element).
const C_MODES: [(CMode, f64); 6] = [
    (CMode::Holding, 0.0),
    (CMode::Paying, 0.0),
    (CMode::Disconnected, 0.0),
    (CMode::Exhausted, 0.0),
    (CMode::Elastic, 0.95),
    (CMode::Elastic, 1.05),
];

/// Sets the C mode (L̇ random where L grows; the elastic end element's L_e and k).
fn set_c_mode(s: &mut State, (mode, rest): (CMode, f64), rng: &mut ChaCha8Rng) {
    s.modes.c_mode = mode;
    if matches!(mode, CMode::Paying | CMode::Disconnected | CMode::Elastic) {
        s.y[1] = rng.gen_range(-1.0..5.0);
    }
    if mode == CMode::Elastic {
        s.modes.elastic_rest_length_m = s.y[0] * rest;
        s.modes.elastic_stiffness_n_per_m = rng.gen_range(50.0..2000.0);
    }
}

fn setups() -> Vec<Setup> {
    let mut rng = ChaCha8Rng::seed_from_u64(19);
    let base = Model::new(&Scenario::paper_example()).unwrap();
    let mut out = vec![];
    let mut i = 0;
    for &n in &[1usize, 2, 3, 7, 15, 40] {
        for (ci, &c_mode) in C_MODES.iter().enumerate() {
            for tip in 0..4 {
                i += 1;
                let mut model = base.clone();
                if i % 3 == 0 {
                    model.bending_stiffness = rng.gen_range(1e-4..1e-2);
                    model.bending_damping = rng.gen_range(0.0..1e-3);
                }
                model.tip = match tip {
                    0 => TipMode::Track,
                    1 => TipMode::Free,
                    2 => TipMode::Fixed(Vec3::new(40.0, -5.0, 2.0)),
                    _ => orbit_tip(),
                };
                let t = rng.gen_range(0.0..4.0);
                let drift = (i + ci) % 2 == 0;
                let mut state = chain_state(&model, n, t, drift, &mut rng);
                set_c_mode(&mut state, c_mode, &mut rng);
                if tip == 0 && i % 5 == 0 {
                    state.modes.p_connected = false;
                }
                out.push(Setup {
                    label: format!(
                        "n={n} c={:?} L_e/L={} tip={} p_connected={} EI={:.1e} drift={drift}",
                        c_mode.0,
                        c_mode.1,
                        ["track", "free", "fixed", "path"][tip],
                        state.modes.p_connected,
                        model.bending_stiffness
                    ),
                    model,
                    state,
                });
            }
        }
    }
    // folded chains: every joint turns by ~110°, Θ ≈ 1.6 per joint ≫ θ_max = 5 rad
    for (j, &n) in [15usize, 40].iter().enumerate() {
        let mut model = base.clone();
        model.tip = if j == 0 {
            TipMode::Free
        } else {
            TipMode::Track
        };
        let t = 0.5;
        let dirs: Vec<(Vec3, f64)> = (0..n)
            .map(|k| {
                let side = if k % 2 == 0 { 1.5 } else { -1.5 };
                (Vec3::new(1.0, side, 0.2).normalize(), 0.7)
            })
            .collect();
        let s_tip = model.release_param(t).0 + 10.0;
        let state = state_of(&model, t, &dirs, true, s_tip, &mut rng);
        out.push(Setup {
            label: format!("folded n={n}"),
            model,
            state,
        });
    }
    out
}

/// A paper-example chain in the wind `toml` (tests/gpu_wind.rs's sheared, gusty, turbulent
/// field), n links, turbulence stations `spacing` m apart.
fn windy_setups() -> Vec<Setup> {
    const SHEARED: &str = "vector_mps = [20.0, 0.0, 20.0]\n\
        profile = { law = \"power\", exponent = 0.143, reference_height_m = 0.0, ground_height_m = -50.0 }\n\
        turbulence = { model = \"von_karman\", sigma_mps = [4.1, 2.0, 3.3], length_scale_m = 60.0, seed = 7 }\n\
        gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [5.0, 1.0, -2.0], length_m = 30.0, start_s = 0.1 },\n\
                 { shape = \"one_minus_cosine\", amplitude_mps = [-3.0, 0.0, 2.0], length_m = 80.0, start_s = -1.0 }]\n";
    let mut rng = ChaCha8Rng::seed_from_u64(20);
    let mut sc = Scenario::paper_example();
    sc.environment.wind = toml::from_str::<Wind>(SHEARED).unwrap();
    let base = Model::new(&sc).unwrap();
    let mut out = vec![];
    for (i, &n) in [1usize, 2, 5, 15, 40].iter().enumerate() {
        for (j, &spacing) in [0.5, 4.0, 1e3].iter().enumerate() {
            let mut model = base.clone();
            model
                .wind_field
                .turbulence
                .as_mut()
                .expect("turbulent")
                .station_spacing_m = spacing;
            let t = rng.gen_range(0.0..3.0);
            let mut state = chain_state(&model, n, t, (i + j) % 2 == 0, &mut rng);
            set_c_mode(&mut state, C_MODES[(i + j) % C_MODES.len()], &mut rng);
            out.push(Setup {
                label: format!(
                    "wind field n={n} spacing={spacing} c={:?}",
                    state.modes.c_mode
                ),
                model,
                state,
            });
        }
    }
    out
}

// ---- the CPU side ----

/// rhs::kinematics on the setup: u, u̇, lengths, masses, positions, velocities, Ĉ's jet.
fn cpu_kinematics(s: &Setup) -> (Workspace, cablesweep::trajectory::Jet) {
    let mut ws = Workspace::default();
    let c = kinematics(&s.model, &s.state.modes, s.state.t, &s.state.y, &mut ws);
    (ws, c)
}

/// `evaluate`'s per-link arrays after its kinematics (drag lengths, rod terms), the
/// evaluation's own result ignored.
fn cpu_arrays(s: &Setup) -> LinkArrays {
    let mut ws = Workspace::default();
    let mut dy = vec![0.0; s.state.y.len()];
    let _ = evaluate_with_base(
        &s.model,
        &s.state.modes,
        s.state.t,
        &s.state.y,
        &mut dy,
        &mut ws,
        SolverChoice::Stable,
        Base::TensionUnknown,
    );
    ws.arrays
}

/// The base condition evaluate uses in this mode (rhs.rs base_of).
fn base_of(s: &Setup) -> Base {
    cablesweep::dynamics::rhs::base_of(&s.model, &s.state.modes, &s.state.y)
}

/// A tip of the setup's kind: a random track frame and b_i, a random prescribed acceleration.
fn tip_of(s: &Setup, rng: &mut ChaCha8Rng) -> Tip {
    match (&s.model.tip, s.state.modes.p_connected) {
        (TipMode::Track, true) => random_track_tip(rng),
        (TipMode::Fixed(_) | TipMode::Path(_), _) => Tip::Prescribed {
            accel: rand_vec(rng, 20.0),
        },
        _ => Tip::Free,
    }
}

fn random_track_tip(rng: &mut ChaCha8Rng) -> Tip {
    let (nt, np1, np2) = track_frame(&rand_vec(rng, 5.0));
    Tip::Track {
        nt,
        np1,
        np2,
        b1: rng.gen_range(-50.0..50.0),
        b2: rng.gen_range(-50.0..50.0),
    }
}

fn status_of(e: Singular) -> u32 {
    match e {
        Singular::RightAngleKink => STATUS_KINK,
        Singular::ThreePassSlope => STATUS_SLOPE,
        Singular::ThreePassNonFinite => STATUS_NONFINITE,
        Singular::ZeroPivot => STATUS_PIVOT,
        other => panic!("not a solve's: {other:?}"),
    }
}

fn used_code(s: Option<SolverUsed>) -> u32 {
    match s {
        None => USED_NONE,
        Some(SolverUsed::ThreePass) => USED_THREE_PASS,
        Some(SolverUsed::Stable) => USED_STABLE,
    }
}

/// ü of every link from the accelerations, as rhs.rs `evaluate` assembles dy (a growing
/// first link: a_{−1} + L̈ u_0 + 2 L̇ u̇_0).
fn udd_of(
    accel: &[Vec3],
    ws: &Workspace,
    base_accel: Vec3,
    growing: bool,
    ldot: f64,
    lddot: f64,
) -> Vec<Vec3> {
    let mut a_prev = base_accel;
    if growing {
        a_prev += ws.u[0] * lddot + ws.w[0] * (2.0 * ldot);
    }
    (0..accel.len())
        .map(|k| {
            let prev = if k == 0 { a_prev } else { accel[k - 1] };
            (accel[k] - prev) * (1.0 / ws.len[k])
        })
        .collect()
}

fn udd_gpu(r: &PartResult, n: usize) -> Vec<Vec3> {
    (0..n)
        .map(|k| v3(&r.dy[Y_HEAD + Y_PER_LINK * k + 3..]))
        .collect()
}

// ---- loads ----

#[test]
fn drag_and_drag_in_match_loads_rs() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut cases = vec![];
    let mut want = vec![];
    for (i, s) in setups.iter().enumerate() {
        for op in [Op::Drag, Op::DragIn] {
            let u = rand_vec(&mut rng, 1.0).normalize() * (1.0 + rng.gen_range(-1e-3..1e-3));
            let len = rng.gen_range(0.01..5.0);
            let wind = rand_vec(&mut rng, 30.0);
            let here = if op == Op::Drag { s.model.wind } else { wind };
            // edges: no relative air velocity; relative air velocity along u (w_n = 0)
            let v = match i % 7 {
                0 => here,
                1 => here - u * 3.5,
                _ => rand_vec(&mut rng, 20.0),
            };
            let mut c = PartCase::new(&s.model, &s.state, op);
            c.arg3(0, u);
            c.arg(3, len);
            c.arg3(4, v);
            c.arg3(7, wind);
            cases.push(c);
            want.push(if op == Op::Drag {
                drag(&s.model, &u, len, &v)
            } else {
                drag_in(&s.model, &wind, &u, len, &v)
            });
        }
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for ((c, r), w) in cases.iter().zip(&got).zip(&want) {
        worst = worst.max(assert_vec_close(
            &format!("{:?}", c.op),
            &r.out[..3],
            w.as_slice(),
            SAME,
        ));
    }
    report("drag, drag_in", cases.len(), worst);
}

#[test]
fn elastic_tension_matches_modes() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let mut cases = vec![];
    let mut want = vec![];
    for s in setups
        .iter()
        .filter(|s| s.state.modes.c_mode == CMode::Elastic)
    {
        let rest = s.state.modes.elastic_rest_length_m;
        // slack, at rest (exactly 0), stretched
        for l in [0.9 * rest, rest, 1.1 * rest, s.state.y[0]] {
            let mut c = PartCase::new(&s.model, &s.state, Op::ElasticTension);
            c.arg(0, l);
            cases.push(c);
            want.push(s.state.modes.elastic_tension(l));
        }
    }
    assert!(want.contains(&0.0) && want.iter().any(|&t| t > 0.0));
    let got = run(ctx, &cases);
    for ((c, r), w) in cases.iter().zip(&got).zip(&want) {
        assert_vec_close(
            &format!("elastic_tension({})", c.args[18]),
            &r.out[..1],
            &[*w],
            SAME,
        );
    }
    report("elastic_tension", cases.len(), 0.0);
}

#[test]
fn link_data_matches_the_kinematics() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let cases: Vec<PartCase> = setups
        .iter()
        .map(|s| PartCase::new(&s.model, &s.state, Op::LinkData))
        .collect();
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for (s, r) in setups.iter().zip(&got) {
        let n = s.state.n_links();
        let (ws, _) = cpu_kinematics(s);
        let a = cpu_arrays(s);
        let pick = |j: usize| (0..n).map(|k| r.out[3 * k + j]).collect::<Vec<_>>();
        worst = worst.max(assert_vec_close(
            &format!("{}: link_len", s.label),
            &pick(0),
            &ws.len,
            SAME,
        ));
        worst = worst.max(assert_vec_close(
            &format!("{}: link_mass", s.label),
            &pick(1),
            &ws.mass,
            SAME,
        ));
        worst = worst.max(assert_vec_close(
            &format!("{}: link_drag_len", s.label),
            &pick(2),
            &a.drag_len[..n],
            SAME,
        ));
    }
    report("link_len, link_mass, link_drag_len", cases.len(), worst);
}

#[test]
fn add_bending_matches_add_bending_arrays() {
    let Some(ctx) = ctx() else { return };
    let mut setups = setups();
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    // bending on in all but every fourth (off: the forces come back unchanged)
    for (i, s) in setups.iter_mut().enumerate() {
        if i % 4 == 0 {
            s.model.bending_stiffness = 0.0;
            s.model.bending_damping = 0.0;
        } else {
            s.model.bending_stiffness = rng.gen_range(1e-4..1e-1);
            s.model.bending_damping = if i % 4 == 1 {
                0.0
            } else {
                rng.gen_range(0.0..1e-2)
            };
        }
    }
    let forces: Vec<Vec<Vec3>> = setups
        .iter()
        .map(|s| {
            (0..s.state.n_links())
                .map(|_| rand_vec(&mut rng, 2.0))
                .collect()
        })
        .collect();
    let cases: Vec<PartCase> = setups
        .iter()
        .zip(&forces)
        .map(|(s, f)| {
            let mut c = PartCase::new(&s.model, &s.state, Op::AddBending);
            c.force = f.clone();
            c
        })
        .collect();
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for ((s, r), f) in setups.iter().zip(&got).zip(&forces) {
        let n = s.state.n_links();
        let (ws, _) = cpu_kinematics(s);
        let mut a = LinkArrays::default();
        a.resize(n);
        for (k, fk) in f.iter().enumerate() {
            (a.ux[k], a.uy[k], a.uz[k]) = (ws.u[k].x, ws.u[k].y, ws.u[k].z);
            (a.wx[k], a.wy[k], a.wz[k]) = (ws.w[k].x, ws.w[k].y, ws.w[k].z);
            (a.fx[k], a.fy[k], a.fz[k]) = (fk.x, fk.y, fk.z);
            a.len[k] = ws.len[k];
        }
        let first_joint = usize::from(s.state.modes.c_mode == CMode::Disconnected);
        add_bending_arrays(&s.model, &mut a, n, first_joint);
        let want: Vec<Vec3> = (0..n)
            .map(|k| Vec3::new(a.fx[k], a.fy[k], a.fz[k]))
            .collect();
        let gpu: Vec<Vec3> = r.links.iter().map(|l| l.force).collect();
        worst = worst.max(assert_vec_close(
            &format!("{}: add_bending", s.label),
            &flat(&gpu),
            &flat(&want),
            SAME,
        ));
    }
    report("add_bending", cases.len(), worst);
}

// ---- the tip ----

/// Tips of every kind, an axis-aligned track frame among them (for exact ties).
fn some_tips(rng: &mut ChaCha8Rng) -> Vec<Tip> {
    let mut tips = vec![Tip::Track {
        nt: Vec3::x(),
        np1: Vec3::y(),
        np2: Vec3::z(),
        b1: 3.0,
        b2: -7.0,
    }];
    for _ in 0..6 {
        tips.push(random_track_tip(rng));
    }
    for _ in 0..3 {
        tips.push(Tip::Prescribed {
            accel: rand_vec(rng, 20.0),
        });
    }
    tips.push(Tip::Prescribed {
        accel: Vec3::zeros(),
    });
    tips.push(Tip::Free);
    tips
}

#[test]
fn tip_resolve_projection_and_residual_match_chain_and_pass() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let s = &setups[0];
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut cases = vec![];
    let mut want: Vec<Vec<f64>> = vec![];
    for tip in some_tips(&mut rng) {
        let mut us: Vec<Vec3> = (0..8)
            .map(|_| rand_vec(&mut rng, 1.0).normalize() * (1.0 + rng.gen_range(-1e-3..1e-3)))
            .collect();
        // ties: |u·n_t| = |u·n_p1|, |u·n_p1| = |u·n_p2| (exact on the axis-aligned frame)
        us.push(Vec3::new(0.6, -0.6, 0.1));
        us.push(Vec3::new(0.1, 0.5, 0.5));
        us.push(Vec3::new(0.3, 0.3, 0.3));
        for u in us {
            let g = rand_vec(&mut rng, 10.0);
            let f = rand_vec(&mut rng, 10.0);
            let m = rng.gen_range(1e-3..1.0);
            let mut c = PartCase::new(&s.model, &s.state, Op::TipResolve);
            c.set_tip(&tip);
            c.arg3(0, g);
            c.arg(3, m);
            let (a, force) = tip.resolve(g, m);
            cases.push(c);
            want.push(flat(&[a, force]));
            let mut c = PartCase::new(&s.model, &s.state, Op::TipFreeProjection);
            c.set_tip(&tip);
            c.arg3(0, u);
            c.arg3(3, f);
            let (upu, pfu, bu) = tip.free_projection(&u, &f);
            cases.push(c);
            want.push(vec![upu, pfu, bu]);
            let mut c = PartCase::new(&s.model, &s.state, Op::ChooseResidual);
            c.set_tip(&tip);
            c.arg3(0, u);
            cases.push(c);
            want.push(vec![residual_code(choose_residual(&tip, &u)) as f64]);
        }
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    let mut chosen = std::collections::BTreeSet::new();
    for ((c, r), w) in cases.iter().zip(&got).zip(&want) {
        let what = format!("{:?} tip {}", c.op, c.ints[0]);
        if c.op == Op::ChooseResidual {
            assert_eq!(r.out[0], w[0], "{what}: u {:?}", &c.args[18..21]);
            chosen.insert(w[0] as u32);
        } else {
            worst = worst.max(assert_vec_close(&what, &r.out[..w.len()], w, SAME));
        }
    }
    // every residual was chosen at least once
    assert_eq!(chosen.len(), 4, "{chosen:?}");
    report(
        "tip_resolve, tip_free_projection, choose_residual",
        cases.len(),
        worst,
    );
}

#[test]
fn tip_step_matches_pass_rs_for_every_residual_and_tip() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let s = &setups[0];
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let residuals = [
        Residual::TrackTangent,
        Residual::TrackNormal1,
        Residual::TrackNormal2,
        Residual::Rod,
    ];
    let mut cases = vec![];
    let mut want = vec![];
    for tip in some_tips(&mut rng) {
        for &residual in &residuals {
            for homog in [false, true] {
                for _ in 0..3 {
                    let u =
                        rand_vec(&mut rng, 1.0).normalize() * (1.0 + rng.gen_range(-1e-3..1e-3));
                    let m = rng.gen_range(1e-3..1.0);
                    let f = rand_vec(&mut rng, 10.0);
                    let t = rng.gen_range(-50.0..200.0);
                    let a_prev = rand_vec(&mut rng, 100.0);
                    let rod = rng.gen_range(-30.0..0.0);
                    // the force on the tip besides the constraint force, as tip_step forms it
                    let g = f - u * t;
                    let rtip = if homog { homogeneous(&tip) } else { tip };
                    let (a, _, d) = tip_step(u, m, f, &rtip, residual, t, a_prev, rod);
                    let mut c = PartCase::new(&s.model, &s.state, Op::TipStep);
                    c.set_tip(&tip);
                    c.ints[1] = u32::from(homog);
                    c.ints[2] = residual_code(residual);
                    c.arg3(0, u);
                    c.arg(3, m);
                    c.arg3(4, g);
                    c.arg3(7, a_prev);
                    c.arg(10, rod);
                    cases.push(c);
                    want.push(vec![a.x, a.y, a.z, d]);
                }
            }
        }
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for ((c, r), w) in cases.iter().zip(&got).zip(&want) {
        let what = format!(
            "tip_step tip {} homogeneous {} residual {}",
            c.ints[0], c.ints[1], c.ints[2]
        );
        worst = worst.max(assert_vec_close(
            &format!("{what}: a"),
            &r.out[..3],
            &w[..3],
            SAME,
        ));
        worst = worst.max(assert_vec_close(
            &format!("{what}: D"),
            &r.out[3..4],
            &w[3..4],
            SAME,
        ));
    }
    report("tip_step", cases.len(), worst);
}

#[test]
fn is_finite_and_conditioning_match_the_cpu() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let s = &setups[0];
    let mut cases = vec![];
    let mut want = vec![];
    for x in [
        1.0,
        -0.0,
        f64::MAX,
        -f64::MAX,
        f64::MIN_POSITIVE,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ] {
        let mut c = PartCase::new(&s.model, &s.state, Op::IsFinite);
        c.arg(0, x);
        cases.push(c);
        want.push(if x.is_finite() { 1.0 } else { 0.0 });
    }
    // three_pass.rs three_pass_arrays' residual, transcribed (no Rust function of that cut)
    let conditioning = |n: u32, max_p: f64, max_tau_q: f64, max_t: f64| {
        let before = max_p.max(max_tau_q);
        if before == 0.0 {
            0.0
        } else if max_t == 0.0 {
            1.0
        } else {
            (n as f64 * f64::EPSILON * before / max_t).min(1.0)
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut args = vec![
        (1, 0.0, 0.0, 0.0),
        (3, 0.0, 0.0, 5.0),
        (3, 2.0, 0.0, 0.0),
        (40, 1e20, 1.0, 1.0),
        (7, 1.0, 2.0, 3.0),
    ];
    for _ in 0..20 {
        args.push((
            rng.gen_range(1..41),
            10f64.powf(rng.gen_range(-3.0..8.0)),
            10f64.powf(rng.gen_range(-3.0..8.0)),
            10f64.powf(rng.gen_range(-3.0..4.0)),
        ));
    }
    for (n, p, q, t) in args {
        let mut c = PartCase::new(&s.model, &s.state, Op::Conditioning);
        c.ints[2] = n;
        c.arg(0, p);
        c.arg(1, q);
        c.arg(2, t);
        cases.push(c);
        want.push(conditioning(n, p, q, t));
    }
    let got = run(ctx, &cases);
    for ((c, r), w) in cases.iter().zip(&got).zip(&want) {
        assert_vec_close(
            &format!("{:?} {:?}", c.op, &c.args[18..21]),
            &r.out[..1],
            &[*w],
            SAME,
        );
    }
    report("is_finite, conditioning", cases.len(), 0.0);
}

// ---- the solvers ----

/// One solver case: the setup's chain with known forces (gravity and a random load) and rod
/// terms −L|u̇|², a tip of its kind, its base, a random base acceleration.
struct Problem {
    force: Vec<Vec3>,
    rod: Vec<f64>,
    tip: Tip,
    base: Base,
    base_accel: Vec3,
}

fn problem_of(s: &Setup, rng: &mut ChaCha8Rng) -> Problem {
    let (ws, _) = cpu_kinematics(s);
    let n = s.state.n_links();
    Problem {
        force: (0..n)
            .map(|k| s.model.gravity * ws.mass[k] + rand_vec(rng, 0.5))
            .collect(),
        rod: (0..n)
            .map(|k| -ws.len[k] * ws.w[k].norm_squared())
            .collect(),
        tip: tip_of(s, rng),
        base: base_of(s),
        base_accel: rand_vec(rng, 10.0),
    }
}

/// The edge problems: a right-angle kink (κ_0 = 0), a prescribed single link with T_0
/// unknown (three-pass slope 0, stable pivot 0), an infinite rod term at the tip (τ not
/// finite).
fn edge_setups() -> Vec<(Setup, Problem)> {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let mut out = vec![];
    let kink = state_of(
        &model,
        0.5,
        &[
            (Vec3::x(), 2.0),
            (Vec3::y(), 2.0),
            (Vec3::new(0.6, 0.8, 0.0), 1.5),
        ],
        false,
        10.0,
        &mut rng,
    );
    let s = Setup {
        label: "right-angle kink".into(),
        model: model.clone(),
        state: kink,
    };
    let mut p = problem_of(&s, &mut rng);
    p.tip = Tip::Free;
    out.push((s, p));
    let single = state_of(
        &model,
        0.5,
        &[(Vec3::new(0.6, 0.0, -0.8), 3.0)],
        false,
        10.0,
        &mut rng,
    );
    let mut m = model.clone();
    m.tip = TipMode::Fixed(Vec3::zeros());
    let s = Setup {
        label: "prescribed single link, T_0 unknown".into(),
        model: m,
        state: single,
    };
    let mut p = problem_of(&s, &mut rng);
    p.base = Base::TensionUnknown;
    out.push((s, p));
    let chain = chain_state(&model, 4, 0.7, false, &mut rng);
    let s = Setup {
        label: "infinite rod term at the tip".into(),
        model: model.clone(),
        state: chain,
    };
    let mut p = problem_of(&s, &mut rng);
    p.tip = Tip::Free;
    p.rod[3] = f64::INFINITY;
    out.push((s, p));
    out
}

/// rhs.rs solve_arrays on the problem: (result, solution, arrays after the solve).
fn cpu_solve(
    s: &Setup,
    p: &Problem,
    choice: SolverChoice,
    theta_max: f64,
) -> (Result<(), Singular>, ChainSolution, LinkArrays) {
    let (ws, _) = cpu_kinematics(s);
    let n = s.state.n_links();
    let problem = ChainProblem {
        u: &ws.u,
        mass: &ws.mass,
        force: &p.force,
        rod: &p.rod,
        base_accel: p.base_accel,
        base: p.base,
        tip: p.tip,
    };
    let mut a = LinkArrays::default();
    a.load(&problem);
    let mut out = ChainSolution::default();
    out.resize(n);
    let r = solve_arrays(
        &mut a,
        n,
        p.base,
        p.base_accel,
        &p.tip,
        choice,
        theta_max,
        &mut out,
    );
    (r, out, a)
}

fn solver_case<'a>(s: &'a Setup, p: &Problem, op: Op) -> PartCase<'a> {
    let mut c = PartCase::new(&s.model, &s.state, op);
    c.set_tip(&p.tip);
    c.set_base(&p.base, p.base_accel);
    c.force = p.force.clone();
    // solve_stable computes its rod terms from y: the scratch's stay NaN
    if op != Op::Stable {
        c.rod = p.rod.clone();
    }
    c
}

/// Compares one solve: status, solver, T_0, L̈, the residual, the tip force, ü (tolerance
/// `tol` relative to each one's scale).
fn check_solution(
    what: &str,
    s: &Setup,
    p: &Problem,
    r: &PartResult,
    cpu: &(Result<(), Singular>, ChainSolution, LinkArrays),
    tol: f64,
) -> f64 {
    let (res, sol, a) = cpu;
    let n = s.state.n_links();
    match res {
        Err(e) => {
            assert_eq!(r.out[0], status_of(*e) as f64, "{what}: status (CPU {e:?})");
            return 0.0;
        }
        Ok(()) => assert_eq!(r.out[0], STATUS_OK as f64, "{what}: status (CPU ok)"),
    }
    assert_eq!(r.out[1], used_code(sol.solver) as f64, "{what}: solver");
    if !sol.tension[..n].iter().all(|t| t.is_finite()) {
        // (the stable path solves an infinite rod term into non-finite tensions, "ok": the
        // integrator's checks catch them; nothing finite to compare)
        return 0.0;
    }
    // the conditioning estimate: max|T| differs by about the estimate itself (as
    // tests/gpu_dynamics.rs): 1e−6 plus 100× the estimate, relative
    let (rg, rc) = (r.out[4], sol.residual);
    assert!(
        (rg - rc).abs() <= (1e-6 + 100.0 * rc) * rc,
        "{what}: residual GPU {rg:e} CPU {rc:e}"
    );
    // T_0 relative to the largest tension (or tip force), L̈ to the largest acceleration
    let tscale = sol
        .tension
        .iter()
        .fold(sol.tip_force.norm(), |m, t| m.max(t.abs()));
    let accel: Vec<Vec3> = (0..n)
        .map(|k| Vec3::new(a.ax[k], a.ay[k], a.az[k]))
        .collect();
    let ascale = accel.iter().fold(sol.lddot.abs(), |m, x| m.max(x.norm()));
    let mut worst = 0.0f64;
    for (name, g, c, scale) in [
        ("T_0", r.out[2], sol.tension[0], tscale),
        ("L̈", r.out[3], sol.lddot, ascale),
    ] {
        let e = (g - c).abs() / scale.max(1e-300);
        assert!(
            e <= tol,
            "{what}: {name} GPU {g:e} CPU {c:e} (rel {e:e}, allowed {tol:e})"
        );
        worst = worst.max(e);
    }
    let e = (v3(&r.out[5..8]) - sol.tip_force).norm() / tscale.max(1e-300);
    assert!(
        e <= tol,
        "{what}: tip force GPU {:?} CPU {:?}",
        &r.out[5..8],
        sol.tip_force
    );
    if sol.tip_force == Vec3::zeros() {
        // a free tip has no constraint force: exactly 0, not rounding
        assert_eq!(v3(&r.out[5..8]), Vec3::zeros(), "{what}: tip force");
    }
    worst = worst.max(e);
    let (ws, _) = cpu_kinematics(s);
    let growing = matches!(p.base, Base::Growing { .. });
    let lddot = if growing { sol.lddot } else { 0.0 };
    let ldot = if growing { s.state.y[1] } else { 0.0 };
    let want = udd_of(&accel, &ws, p.base_accel, growing, ldot, lddot);
    worst = worst.max(assert_vec_close(
        &format!("{what}: ü"),
        &flat(&udd_gpu(r, n)),
        &flat(&want),
        tol,
    ));
    worst
}

/// The three-pass's bound: SAME plus 100× its conditioning estimate (header).
fn three_pass_tol(sol: &ChainSolution) -> f64 {
    SAME + 100.0 * sol.residual
}

fn all_problems() -> (Vec<Setup>, Vec<Problem>) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut setups = setups();
    let mut problems: Vec<Problem> = setups.iter().map(|s| problem_of(s, &mut rng)).collect();
    for (s, p) in edge_setups() {
        setups.push(s);
        problems.push(p);
    }
    (setups, problems)
}

#[test]
fn solve_three_pass_matches_three_pass_arrays() {
    let Some(ctx) = ctx() else { return };
    let (setups, problems) = all_problems();
    let cases: Vec<PartCase> = setups
        .iter()
        .zip(&problems)
        .map(|(s, p)| solver_case(s, p, Op::ThreePass))
        .collect();
    let got = run(ctx, &cases);
    let (mut worst, mut failed, mut beyond) = (0.0f64, 0, 0);
    // (difference / its bound, difference, bound, case)
    let mut worst_of_tol = (0.0f64, 0.0, 0.0, String::new());
    for ((s, p), r) in setups.iter().zip(&problems).zip(&got) {
        let cpu = cpu_solve(s, p, SolverChoice::ThreePass, 0.0);
        let what = format!("three-pass {}", s.label);
        let tol = three_pass_tol(&cpu.1);
        let e = check_solution(&what, s, p, r, &cpu, tol);
        worst = worst.max(e);
        if e / tol > worst_of_tol.0 {
            worst_of_tol = (e / tol, e, tol, s.label.clone());
        }
        let (res, sol, a) = &cpu;
        if res.is_err() {
            failed += 1;
            continue;
        }
        if sol.turning > s.model.sim.three_pass_max_turning_rad {
            beyond += 1;
        }
        // the pieces of every tension, T_k = p_k + τ q_k (k ≥ 1: link 0's are carried)
        let n = s.state.n_links();
        let (pg, qg): (Vec<f64>, Vec<f64>) = r.links[1..].iter().map(|l| (l.p, l.q)).unzip();
        assert_vec_close(&format!("{what}: p"), &pg, &a.p[1..n], tol);
        assert_vec_close(&format!("{what}: q"), &qg, &a.q[1..n], tol);
    }
    assert!(
        failed >= 3 && beyond >= 2,
        "{failed} singular, {beyond} beyond θ_max"
    );
    report("solve_three_pass", cases.len(), worst);
    eprintln!(
        "solve_three_pass: closest to its bound: {:.2e} of {:.2e} ({:.3} of it) at {}",
        worst_of_tol.1, worst_of_tol.2, worst_of_tol.0, worst_of_tol.3
    );
}

#[test]
fn solve_stable_with_and_solve_stable_match_stable_rs() {
    let Some(ctx) = ctx() else { return };
    let (setups, problems) = all_problems();
    let mut cases = vec![];
    for (s, p) in setups.iter().zip(&problems) {
        cases.push(solver_case(s, p, Op::StableWith));
        cases.push(solver_case(s, p, Op::Stable));
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for (i, (s, p)) in setups.iter().zip(&problems).enumerate() {
        let n = s.state.n_links();
        // solve_stable_with: the stable path of solve_arrays
        let cpu = cpu_solve(s, p, SolverChoice::Stable, 0.0);
        let what = format!("solve_stable_with {}", s.label);
        let r = &got[2 * i];
        worst = worst.max(check_solution(&what, s, p, r, &cpu, SAME));
        if cpu.0.is_ok() && cpu.1.tension.iter().all(|t| t.is_finite()) {
            // the solution in the rows' rhs: T_k (row 0: L̈ while the first link grows)
            let tg: Vec<f64> = r.links.iter().map(|l| l.tension).collect();
            worst = worst.max(assert_vec_close(
                &format!("{what}: tensions"),
                &tg,
                &cpu.2.rhs[..n],
                SAME,
            ));
        }
        // solve_stable: stable.rs solve_stable with evaluate's rod terms (from y)
        let rod = cpu_arrays(s).rod[..n].to_vec();
        let (ws, _) = cpu_kinematics(s);
        let problem = ChainProblem {
            u: &ws.u,
            mass: &ws.mass,
            force: &p.force,
            rod: &rod,
            base_accel: p.base_accel,
            base: p.base,
            tip: p.tip,
        };
        let mut tri = LinkArrays::default();
        let mut sol = ChainSolution::default();
        let res = solve_stable(&problem, &mut tri, &mut sol);
        let what = format!("solve_stable {}", s.label);
        let r = &got[2 * i + 1];
        let rods: Vec<f64> = r.links.iter().map(|l| l.rod).collect();
        assert_vec_close(&format!("{what}: rod terms"), &rods, &rod, SAME);
        let p2 = Problem {
            force: p.force.clone(),
            rod,
            tip: p.tip,
            base: p.base,
            base_accel: p.base_accel,
        };
        worst = worst.max(check_solution(&what, s, &p2, r, &(res, sol, tri), SAME));
    }
    report("solve_stable_with, solve_stable", cases.len(), worst);
}

#[test]
fn solve_switches_as_solve_arrays() {
    let Some(ctx) = ctx() else { return };
    let (setups, problems) = all_problems();
    // (choice, θ_max): the forced solvers, auto at the model's θ_max, auto always below Θ
    // (the stable path unless Θ = 0), auto never above it (the three-pass, unless its
    // estimate exceeds AUTO_MAX_RESIDUAL: the folded chains)
    let choices = [
        (SolverChoice::ThreePass, SOLVER_THREE_PASS, 5.0),
        (SolverChoice::Stable, SOLVER_STABLE, 5.0),
        (SolverChoice::Auto, SOLVER_AUTO, 5.0),
        (SolverChoice::Auto, SOLVER_AUTO, 0.0),
        (SolverChoice::Auto, SOLVER_AUTO, 1e6),
    ];
    let mut cases = vec![];
    let mut cpus = vec![];
    for (s, p) in setups.iter().zip(&problems) {
        for &(choice, code, theta_max) in &choices {
            let cpu = cpu_solve(s, p, choice, theta_max);
            let mut c = solver_case(s, p, Op::Solve);
            c.ints[2] = code;
            c.arg(0, theta_max);
            // Θ as the CPU's prepare summed it (kinematics computes it on the GPU)
            let (ws, _) = cpu_kinematics(s);
            c.arg(1, turning_angle(&ws.u));
            cases.push(c);
            cpus.push((s, p, choice, theta_max, cpu));
        }
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    let mut fell_back = 0;
    for ((s, p, choice, theta_max, cpu), r) in cpus.iter().zip(&got) {
        let what = format!("solve {choice:?} θ_max {theta_max} {}", s.label);
        let tol = if cpu.1.solver == Some(SolverUsed::ThreePass) {
            three_pass_tol(&cpu.1)
        } else {
            SAME
        };
        worst = worst.max(check_solution(&what, s, p, r, cpu, tol));
        if *choice == SolverChoice::Auto
            && cpu.1.solver == Some(SolverUsed::Stable)
            && cpu.1.residual > 0.0
        {
            fell_back += 1;
        }
    }
    assert!(
        fell_back >= 2,
        "auto fell back on the three-pass's estimate {fell_back} times"
    );
    report("solve", cases.len(), worst);
}

// ---- kinematics, ü, the wind ----

#[test]
fn kinematics_matches_rhs_kinematics_and_the_loads() {
    let Some(ctx) = ctx() else { return };
    let mut setups = setups();
    setups.extend(windy_setups());
    let cases: Vec<PartCase> = setups
        .iter()
        .map(|s| PartCase::new(&s.model, &s.state, Op::Kinematics))
        .collect();
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for (s, r) in setups.iter().zip(&got) {
        let n = s.state.n_links();
        let windy = !s.model.wind_field.is_constant();
        let tol = if windy { WIND } else { SAME };
        let arrays = cpu_arrays(s);
        let (mut ws, c) = cpu_kinematics(s);
        let what = |x: &str| format!("kinematics {}: {x}", s.label);
        worst = worst.max(assert_vec_close(
            &what("Ĉ"),
            &r.out[..9],
            &flat(&[c.pos, c.d1, c.d2]),
            SAME,
        ));
        worst = worst.max(assert_vec_close(
            &what("tip position, velocity"),
            &r.out[9..15],
            &flat(&[ws.pos[n - 1], ws.vel[n - 1]]),
            SAME,
        ));
        worst = worst.max(assert_vec_close(
            &what("Θ"),
            &r.out[15..16],
            &[turning_angle(&ws.u)],
            SAME,
        ));
        // the known forces: gravity and drag (the free end's along link 1 after disconnection)
        if windy {
            sample_wind(&s.model, &s.state.modes, s.state.t, &mut ws);
        }
        let split = s.state.modes.c_mode == CMode::Disconnected && n > 1;
        let want: Vec<Vec3> = (0..n)
            .map(|k| {
                let along = if k == 0 && split { ws.u[1] } else { ws.u[k] };
                let d = if windy {
                    drag_in(
                        &s.model,
                        &ws.wind[k],
                        &along,
                        arrays.drag_len[k],
                        &ws.vel[k],
                    )
                } else {
                    drag(&s.model, &along, arrays.drag_len[k], &ws.vel[k])
                };
                s.model.gravity * ws.mass[k] + d
            })
            .collect();
        let gpu: Vec<Vec3> = r.links.iter().map(|l| l.force).collect();
        worst = worst.max(assert_vec_close(
            &what("forces"),
            &flat(&gpu),
            &flat(&want),
            tol,
        ));
        let rods: Vec<f64> = r.links.iter().map(|l| l.rod).collect();
        worst = worst.max(assert_vec_close(
            &what("rod terms"),
            &rods,
            &arrays.rod[..n],
            SAME,
        ));
        let udot: Vec<Vec3> = (0..n)
            .map(|k| v3(&r.dy[Y_HEAD + Y_PER_LINK * k..]))
            .collect();
        assert_vec_close(&what("u̇"), &flat(&udot), &flat(&ws.w), 0.0);
    }
    report("kinematics", cases.len(), worst);
}

#[test]
fn write_link_udd_matches_evaluates_assembly() {
    let Some(ctx) = ctx() else { return };
    let setups = setups();
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let mut cases = vec![];
    let mut want = vec![];
    for s in &setups {
        let n = s.state.n_links();
        let (ws, _) = cpu_kinematics(s);
        for k in [0, n / 2, n - 1] {
            for growing in [false, true] {
                let len = rng.gen_range(0.05..5.0);
                let a = rand_vec(&mut rng, 1e3);
                let a_prev = rand_vec(&mut rng, 1e3);
                let (ldot, lddot) = (rng.gen_range(-2.0..5.0), rng.gen_range(-100.0..100.0));
                // rhs.rs evaluate: ü_0 = (a_0 − (a^Ĉ + L̈ u_0 + 2 L̇ u̇_0))/L_0 while L grows
                let mut start = a_prev;
                if k == 0 && growing {
                    start += ws.u[0] * lddot + ws.w[0] * (2.0 * ldot);
                }
                want.push((k, (a - start) * (1.0 / len)));
                let mut c = PartCase::new(&s.model, &s.state, Op::WriteLinkUdd);
                c.ints[1] = k as u32;
                c.ints[2] = u32::from(growing);
                c.arg(0, len);
                c.arg3(1, a);
                c.arg3(4, a_prev);
                c.arg(7, ldot);
                c.arg(8, lddot);
                cases.push(c);
            }
        }
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    for ((c, r), (k, w)) in cases.iter().zip(&got).zip(&want) {
        let i = Y_HEAD + Y_PER_LINK * k + 3;
        worst = worst.max(assert_vec_close(
            &format!("write_link_udd k={k} growing={}", c.ints[2]),
            &r.dy[i..i + 3],
            w.as_slice(),
            SAME,
        ));
    }
    report("write_link_udd", cases.len(), worst);
}

#[test]
fn sample_turbulence_matches_the_stations() {
    let Some(ctx) = ctx() else { return };
    let setups = windy_setups();
    let mut cases = vec![];
    for s in &setups {
        let c_pos = s.model.c_path.eval(s.state.t).pos;
        let mut c = PartCase::new(&s.model, &s.state, Op::SampleTurbulence);
        c.arg3(0, c_pos);
        c.arg(3, s.state.t);
        cases.push(c);
    }
    let got = run(ctx, &cases);
    let mut worst = 0.0f64;
    let mut interpolated = 0;
    for (s, r) in setups.iter().zip(&got) {
        let n = s.state.n_links();
        let (ws, _) = cpu_kinematics(s);
        let turb = s.model.wind_field.turbulence.clone().expect("turbulent");
        let spacing = turb.station_spacing_m;
        // the turbulence alone: no mean, no shear, no gusts
        let field = WindField {
            mean: Vec3::zeros(),
            profile: None,
            turbulence: Some(turb),
            gusts: vec![],
        };
        let mut stations = Stations::default();
        stations.place(n, spacing, |k| s.state.modes.links[k].length);
        interpolated += stations.station.iter().filter(|&&x| !x).count();
        let mut want = vec![];
        stations.sample(&field, &ws.pos[..n], s.state.t, &mut want);
        let gpu: Vec<Vec3> = r.links.iter().map(|l| l.wind).collect();
        worst = worst.max(assert_vec_close(
            &format!("sample_turbulence {}", s.label),
            &flat(&gpu),
            &flat(&want),
            WIND,
        ));
    }
    assert!(interpolated > 10, "{interpolated} links between stations");
    report("sample_turbulence", cases.len(), worst);
}
