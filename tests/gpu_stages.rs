//! Parity stage by stage (issue 8 item 3): every function of `shaders/integrate.wgsl` and
//! `shaders/events.wgsl`, called by the test kernels (`kernel_integrate.wgsl`,
//! `kernel_events.wgsl`) on the simulate kernel's buffers, against the Rust function it
//! mirrors on the same f64 state. The states are those of the CPU event tests
//! (`tests/events_c.rs`, `tests/release_p.rs`): the paper's cable with arbitrary rod
//! velocities, holding or paying out, its tip on TP, free (P disconnected) or fixed. Every
//! output is NaN before the call (`common/stage_kernels.rs`), so an output a function fails to write
//! fails the comparison.
//!
//! Functions covered (integrate.wgsl): bank_slots, y_len, yget/yset/fget/fset, yget3/yset3
//! (through all of the below), copy_ybank, copy_fbank, project_links, error_norm,
//! fifth_root, step_factor, merson_stage_dt, merson_stage_bank, merson_stage_arg,
//! merson_finish, hermite, ts5_bank, ts5_stage_time, ts5_stage_arg, ts5_solution,
//! ts5_error_norm, ts5_weight and ts5_dense (Tsitouras 5(4)). (events.wgsl): link_length, set_link, release_s, scheduled_length,
//! payout_c, tip_position, is_active, event_function, tip_kinematics, capacity_ok, release_p,
//! split_c, commit_growth, payout_undecided, holding_probe, holding_restore, decide_payout,
//! arrest, container_empty, elastic_probe_delta, elastic_probe, elastic_probe_restore,
//! elastic_arrest, disconnect_c, disconnect_p.
//!
//! Tolerance: where the arithmetic is the same operation for operation, 1e−12 relative to the
//! largest magnitude of the compared vector (the kernel rounds each operation as Rust does,
//! but lavapipe splits fma and sums may associate differently: a few ulps per operation over
//! O(100) operations stays far below 1e−12). Functions that reach a different but equally
//! exact formula say so with their own bound.

use cablesweep::backend::gpu::codes::*;
use cablesweep::backend::gpu::{gpu_or_skip, GpuContext, REQUIRE_GPU_ENV};
use cablesweep::dynamics::impulse::arrest;
use cablesweep::dynamics::rhs::kinematics;
use cablesweep::dynamics::{Evaluation, Workspace};
use cablesweep::events::{
    container_empty, decide_payout, disconnect_c, disconnect_p, effective_inertia, event_function,
    holding_tension, is_active, release_p, single_spring_arrest, split_c, tip_position,
    PayoutChange, StateEvent,
};
use cablesweep::integrate::{
    error_norm, hermite, merson_step, step_factor, tsit5_dense, tsit5_finish, tsit5_stages, Stages,
    Tsit5Stages,
};
use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
use cablesweep::state::{CMode, Origin, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{TrackCurve, Vec3};
use cablesweep::{Model, Scenario};
use common::stage_kernels::{run_stage_cases, StageCase, StageKernel, StageResult};

mod common;

/// Same arithmetic: see the header.
const SAME: f64 = 1e-12;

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

/// max |g − c| ≤ tol · max(max |c|, 1) over the first c.len() entries.
fn assert_vec_close(what: &str, g: &[f64], c: &[f64], tol: f64) {
    assert!(
        g.len() >= c.len(),
        "{what}: {} < {} values",
        g.len(),
        c.len()
    );
    let scale = c.iter().fold(1.0f64, |m, x| m.max(x.abs()));
    for (i, (a, b)) in g.iter().zip(c).enumerate() {
        assert!(
            (a - b).abs() <= tol * scale,
            "{what}[{i}]: GPU {a:e}, CPU {b:e} (diff {:e}, allowed {:e})",
            (a - b).abs(),
            tol * scale
        );
    }
}

fn assert_close(what: &str, g: f64, c: f64, tol: f64) {
    assert_vec_close(what, &[g], &[c], tol);
}

fn v3(v: Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

// ---- the states ----

fn model_of(sc: &Scenario) -> Model {
    Model::new(sc).expect("scenario")
}

/// u̇_k = ω_k × u_k for arbitrary ω_k (rod-preserving), L̇ given: as tests/events_c.rs does.
fn with_velocities(mut s: State, t: f64, ldot: f64, seed: f64) -> State {
    s.t = t;
    s.y[1] = ldot;
    for k in 0..s.n_links() {
        let kf = k as f64 + seed;
        let omega = Vec3::new(
            2.0 * kf.sin(),
            1.5 * (1.3 * kf).cos(),
            2.5 * (0.7 * kf).sin(),
        );
        let i = Y_HEAD + Y_PER_LINK * k;
        let w = omega.cross(&s.u(k));
        s.y[i + 3..i + 6].copy_from_slice(w.as_slice());
    }
    s
}

/// Paying out: L grown by `grown` past its nominal length, L̇ = `ldot`, some committed.
fn paying(mut s: State, grown: f64, ldot: f64) -> State {
    s.modes.c_mode = CMode::Paying;
    s.y[0] = s.modes.links[0].length + grown;
    s.y[1] = ldot;
    s.modes.payout_committed = 0.75;
    s
}

struct Deployment {
    name: &'static str,
    model: Model,
    state: State,
}

/// The paper's cable (tip on TP), holding and paying; P disconnected (a free tip); a fixed tip.
fn deployments() -> Vec<Deployment> {
    let sc = Scenario::paper_example();
    let m = model_of(&sc);
    let base = with_velocities(State::initial(&m), 0.35, 0.0, 0.3);
    let split = m.split_length;
    let track_chain = chain(TipCondition::Track);
    let track_state = paying(
        with_velocities(State::initial(&track_chain), 0.2, 0.0, 0.7),
        0.5 * split,
        1.2,
    );
    let fixed = chain(TipCondition::Fixed);
    let fixed_state = paying(
        with_velocities(State::initial(&fixed), 0.2, 0.0, 1.1),
        0.4 * split,
        1.7,
    );
    let mut free = paying(base.clone(), 0.6 * split, 2.3);
    free.modes.p_connected = false;
    let mut later = paying(base.clone(), 0.2 * split, -0.4);
    later.modes.released_p = 3;
    later.modes.released_c = 2;
    later.modes.tip_hint += 0.01;
    vec![
        Deployment {
            name: "paper holding",
            model: m.clone(),
            state: base.clone(),
        },
        Deployment {
            name: "paper paying",
            model: m.clone(),
            state: paying(base.clone(), 0.3 * split, 2.0),
        },
        Deployment {
            name: "paper paying, L̇ < 0, later in the schedule",
            model: m.clone(),
            state: later,
        },
        Deployment {
            name: "P disconnected, paying",
            model: m,
            state: free,
        },
        Deployment {
            name: "5-link chain, tip on TP, paying",
            model: track_chain,
            state: track_state,
        },
        Deployment {
            name: "5-link chain, fixed tip, paying",
            model: fixed,
            state: fixed_state,
        },
    ]
}

/// A sagging 5-link cable from Ĉ (held at Ĉ(0)) to the TP point at x = 12, at rest (as
/// tests/events_c.rs `chain_to_track`): the paper's single link exercises no sums over links.
fn chain(tip: TipCondition) -> Model {
    let mut sc = Scenario::paper_example();
    let PointPath::Orbit { origin_m, .. } = sc.platform_c.path.clone() else {
        unreachable!("the paper's Ĉ orbits")
    };
    let c = Vec3::from(origin_m);
    sc.platform_c.path = PointPath::Fixed { point_m: origin_m };
    sc.tip = tip;
    let end = TrackCurve::new(&sc.platform_p.track).eval(12.0).pos;
    let pts: Vec<[f64; 3]> = (0..=5)
        .map(|k| {
            let f = k as f64 / 5.0;
            let sag = if k == 0 || k == 5 {
                Vec3::zeros()
            } else {
                Vec3::new(
                    0.3 * f,
                    -1.5 * (std::f64::consts::PI * f).sin(),
                    0.4 * (5.0 * f).sin(),
                )
            };
            (c + (end - c) * f + sag).into()
        })
        .collect();
    sc.initial_cable = InitialCable::Polyline {
        points_m: pts,
        velocities_mps: None,
    };
    model_of(&sc)
}

/// Deterministic O(1) values, one vector per seed.
fn pseudo(len: usize, seed: f64) -> Vec<f64> {
    (0..len)
        .map(|i| (1.7 * i as f64 + seed).sin() * (1.0 + 0.3 * (0.9 * i as f64 * seed).cos()))
        .collect()
}

fn run(kernel: StageKernel, cases: &[StageCase]) -> Vec<StageResult> {
    run_stage_cases(ctx().expect("checked"), kernel, cases).expect("stage kernel")
}

// ---- integrate.wgsl ----

/// What Rust's merson_step does with stages k2…k5 given: the stage arguments and times it
/// evaluates at, y(t + h) and the error estimate.
struct MersonRef {
    args: Vec<Vec<f64>>,
    times: Vec<f64>,
    y_out: Vec<f64>,
    err: Vec<f64>,
}

fn merson_ref(t: f64, y: &[f64], k: &[Vec<f64>; 5], h: f64) -> MersonRef {
    let mut args = vec![];
    let mut times = vec![];
    let mut call = 0;
    let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| -> Result<(), ()> {
        args.push(yy.to_vec());
        times.push(tt);
        call += 1;
        dy.copy_from_slice(&k[call]);
        Ok(())
    };
    let (mut y_out, mut err) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    merson_step(
        &mut f,
        t,
        y,
        &k[0],
        h,
        &mut y_out,
        &mut err,
        &mut Stages::default(),
    )
    .unwrap();
    MersonRef {
        args,
        times,
        y_out,
        err,
    }
}

const FB_F0: usize = 0;
const YB_Y: usize = 0;
const YB_TMP: usize = 1;
const YB_Y1: usize = 2;
const YB_YC: usize = 3;

#[test]
fn integrate_stages_match_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let d = &deps[1];
    let (m, s) = (&d.model, &d.state);
    let n = s.y.len();
    let h = 3.7e-3;
    let k: [Vec<f64>; 5] = std::array::from_fn(|i| pseudo(n, 0.7 + i as f64));
    let r = merson_ref(s.t, &s.y, &k, h);
    let y1 = pseudo(n, 9.1);
    let f1 = pseudo(n, 5.3);
    // the stage banks as merson_step's loop leaves them for each stage (k2's bank holds k5
    // at the end)
    let case = |op: u32, ints: [u32; 3], fb: Vec<(usize, Vec<f64>)>| {
        let mut c = StageCase::new(m, s, op);
        c.ints = ints;
        c.args[0] = h;
        c.f_banks = fb;
        c.y_banks = vec![(YB_Y1, y1.clone())];
        c
    };
    // banks of k_s by the kernel's own mapping (checked below)
    let mut cases = vec![case(STAGE_OP_STAGE_DT, [0; 3], vec![])];
    let banks = run(StageKernel::Integrate, &cases)[0].out;
    let bank = |s: usize| banks[4 + s - 2] as usize;
    // stages 2…4 in distinct banks other than f0's; k5 may reuse only k2's (k3 and k4 are
    // still needed by the error estimate)
    assert!([bank(2), bank(3), bank(4)]
        .iter()
        .all(|&b| b != FB_F0 && b < N_FBANKS));
    assert!(bank(2) != bank(3) && bank(3) != bank(4) && bank(2) != bank(4));
    assert!(bank(5) != bank(3) && bank(5) != bank(4) && bank(5) != FB_F0);
    for (i, dt) in banks[..4].iter().enumerate() {
        assert_close(
            &format!("merson_stage_dt({})", i + 2),
            *dt,
            r.times[i] - s.t,
            SAME,
        );
    }
    let stage_banks = |upto: usize| -> Vec<(usize, Vec<f64>)> {
        let mut v = vec![(FB_F0, k[0].clone())];
        for st in 2..=upto {
            v.push((bank(st), k[st - 1].clone()));
        }
        v
    };
    cases.clear();
    for st in 2..=5u32 {
        cases.push(case(
            STAGE_OP_STAGE_ARG,
            [st, 0, 0],
            stage_banks(st as usize - 1),
        ));
    }
    cases.push(case(
        STAGE_OP_MERSON_FINISH,
        [YB_Y1 as u32, 0, 0],
        stage_banks(5),
    ));
    cases.push(case(
        STAGE_OP_ERROR_NORM,
        [YB_Y1 as u32, 0, 0],
        stage_banks(5),
    ));
    let mut herm = case(
        STAGE_OP_HERMITE,
        [0; 3],
        vec![(FB_F0, k[0].clone()), (4, f1.clone())],
    );
    herm.args[..3].copy_from_slice(&[s.t, s.t + h, s.t + 0.37 * h]);
    cases.push(herm);
    let mut drifted = s.y.clone();
    for kk in 0..s.n_links() {
        let i = Y_HEAD + Y_PER_LINK * kk;
        for j in 0..3 {
            drifted[i + j] *= 1.0 + 1e-3 * (kk as f64 + 1.0);
        }
    }
    let mut proj = case(STAGE_OP_PROJECT_LINKS, [YB_Y1 as u32, 0, 0], vec![]);
    proj.y_banks = vec![(YB_Y1, drifted.clone())];
    cases.push(proj);
    cases.push(case(
        STAGE_OP_COPY_YBANK,
        [YB_Y as u32, YB_YC as u32, 0],
        vec![],
    ));
    cases.push(case(
        STAGE_OP_COPY_FBANK,
        [FB_F0 as u32, 4, 0],
        vec![(FB_F0, k[0].clone())],
    ));
    cases.push(case(STAGE_OP_Y_LEN, [0; 3], vec![]));
    let res = run(StageKernel::Integrate, &cases);

    for (st, (g, arg)) in res.iter().zip(&r.args).enumerate() {
        assert_vec_close(
            &format!("merson_stage_arg({})", st + 2),
            &g.y_banks[YB_TMP][..n],
            arg,
            SAME,
        );
    }
    // merson_finish: y(t + h) projected onto the rods, the error norm against it
    let mut y_proj = r.y_out.clone();
    let drift = State::project_links(&mut y_proj, s.n_links());
    let (rtol, atol) = (m.sim.rtol, m.sim.atol);
    let fin = &res[4];
    assert_vec_close("merson_finish y1", &fin.y_banks[YB_Y1][..n], &y_proj, SAME);
    assert_close("merson_finish drift", fin.out[1], drift, SAME);
    assert_close(
        "merson_finish en",
        fin.out[0],
        error_norm(&r.err, &s.y, &y_proj, rtol, atol),
        SAME,
    );
    assert_close(
        "error_norm",
        res[5].out[0],
        error_norm(&r.err, &s.y, &y1, rtol, atol),
        SAME,
    );
    let mut out = vec![0.0; n];
    hermite(
        s.t,
        &s.y,
        &k[0],
        s.t + h,
        &y1,
        &f1,
        s.t + 0.37 * h,
        &mut out,
    );
    assert_vec_close("hermite", &res[6].y_banks[YB_TMP][..n], &out, SAME);
    let mut proj_ref = drifted.clone();
    let worst = State::project_links(&mut proj_ref, s.n_links());
    assert_vec_close(
        "project_links",
        &res[7].y_banks[YB_Y1][..n],
        &proj_ref,
        SAME,
    );
    assert_close("project_links worst", res[7].out[0], worst, SAME);
    // the copies: exactly the deployment's y_len slots, the rest of the bank untouched (NaN)
    let ys = res[8].y_banks[YB_YC].len();
    assert_eq!(&res[8].y_banks[YB_YC][..n], &s.y[..]);
    assert!(res[8].y_banks[YB_YC][n..].iter().all(|x| x.is_nan()) || n == ys);
    assert_eq!(&res[9].f_banks[4][..n], &k[0][..]);
    assert!(res[9].f_banks[4][n..].iter().all(|x| x.is_nan()) || n == ys);
    assert_eq!(res[10].out[0], n as f64);
    assert_eq!(res[10].out[1], ys as f64);
}

/// What Rust's tsit5_stages and tsit5_finish do with the stages given (k[0] = f0; the stand-in
/// right-hand side returns k[1], …, k[6] in turn): the stage arguments and times, the
/// unprojected y(t + h), the error estimate, and the stages for tsit5_dense.
struct Tsit5Ref {
    args: Vec<Vec<f64>>,
    times: Vec<f64>,
    y_out: Vec<f64>,
    err: Vec<f64>,
    stages: Tsit5Stages,
}

fn tsit5_ref(t: f64, y: &[f64], k: &[Vec<f64>; 7], h: f64) -> Tsit5Ref {
    let mut args = vec![];
    let mut times = vec![];
    let mut call = 0;
    let mut f = |tt: f64, yy: &[f64], dy: &mut [f64]| -> Result<(), ()> {
        args.push(yy.to_vec());
        times.push(tt);
        call += 1;
        dy.copy_from_slice(&k[call]);
        Ok(())
    };
    let mut st = Tsit5Stages::default();
    st.k[0] = k[0].clone();
    let (mut y_out, mut err) = (vec![0.0; y.len()], vec![0.0; y.len()]);
    tsit5_stages(&mut f, t, y, h, &mut y_out, &mut st).unwrap();
    // k7 is evaluated at the solution the caller projected; the stand-in ignores its argument,
    // so the estimate depends on the stages only
    let y1 = y_out.clone();
    tsit5_finish(&mut f, &y1, &mut err, &mut st).unwrap();
    Tsit5Ref {
        args,
        times,
        y_out,
        err,
        stages: st,
    }
}

/// Tsitouras 5(4) in integrate.wgsl against src/integrate.rs on a paying deployment, in both
/// stage sets: the bank map (the two sets of k2…k7 disjoint and clear of f0, the scratch and
/// f1, so that a sub-step of event location never overwrites the step its dense output
/// interpolates), the stage times, every stage argument, the projected solution and its drift,
/// the error norm, and the dense output at five points of the step (the ends included).
#[test]
fn tsit5_stages_match_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let d = &deps[4];
    let (m, s) = (&d.model, &d.state);
    let n = s.y.len();
    let h = 2.9e-3;
    let k: [Vec<f64>; 7] = std::array::from_fn(|i| pseudo(n, 1.3 + 0.9 * i as f64));
    let r = tsit5_ref(s.t, &s.y, &k, h);
    let y1 = pseudo(n, 4.4);

    let mut c = StageCase::new(m, s, STAGE_OP_TS5_BANK);
    let banks = run(StageKernel::Integrate, std::slice::from_ref(&c))[0].out;
    let bank = |set: usize, st: usize| banks[6 * set + st - 2] as usize;
    assert_eq!(banks[12] as usize, FB_F0, "k1 is f0");
    let mut all: Vec<usize> = (0..2)
        .flat_map(|set| (2..=7).map(move |st| (set, st)))
        .map(|(set, st)| bank(set, st))
        .collect();
    assert!(all
        .iter()
        .all(|&b| b < N_FBANKS_TSIT5 && ![FB_F0, 1, 4].contains(&b)));
    all.sort();
    all.dedup();
    assert_eq!(
        all.len(),
        12,
        "the twelve stage banks are distinct: {banks:?}"
    );

    c.op = STAGE_OP_TS5_STAGE_TIME;
    c.args[..2].copy_from_slice(&[s.t, h]);
    let times = run(StageKernel::Integrate, std::slice::from_ref(&c))[0].out;
    for (i, &tt) in r.times.iter().enumerate() {
        // the same products and sums: equal to the last bit in practice, SAME allowed
        assert_close(&format!("ts5_stage_time({})", i + 2), times[i], tt, SAME);
    }

    let filled = |set: usize| -> Vec<(usize, Vec<f64>)> {
        let mut v = vec![(FB_F0, k[0].clone())];
        v.extend((2..=7).map(|st| (bank(set, st), k[st - 1].clone())));
        v
    };
    let case = |op: u32, set: usize, b: u32| {
        let mut c = StageCase::new(m, s, op);
        c.ints = [set as u32, b, 0];
        c.args[0] = h;
        c.f_banks = filled(set);
        c.y_banks = vec![(YB_Y1, y1.clone())];
        c
    };
    let mut cases = vec![];
    for set in 0..2 {
        for st in 2..=6u32 {
            cases.push(case(STAGE_OP_TS5_STAGE_ARG, set, st));
        }
        cases.push(case(STAGE_OP_TS5_SOLUTION, set, YB_YC as u32));
        cases.push(case(STAGE_OP_TS5_ERROR_NORM, set, YB_Y1 as u32));
    }
    let thetas = [0.0, 0.23, 0.5, 0.81, 1.0];
    for (i, th) in thetas.iter().enumerate() {
        let mut c = case(STAGE_OP_TS5_DENSE, i % 2, YB_TMP as u32);
        c.args[..3].copy_from_slice(&[s.t, h, s.t + th * h]);
        cases.push(c);
    }
    let res = run(StageKernel::Integrate, &cases);
    let mut y_proj = r.y_out.clone();
    let drift = State::project_links(&mut y_proj, s.n_links());
    let en = error_norm(&r.err, &s.y, &y1, m.sim.rtol, m.sim.atol);
    for set in 0..2 {
        let g = &res[7 * set..7 * set + 7];
        for (st, (gs, arg)) in g.iter().zip(&r.args).take(5).enumerate() {
            assert_vec_close(
                &format!("ts5_stage_arg({}) in set {set}", st + 2),
                &gs.y_banks[YB_TMP][..n],
                arg,
                SAME,
            );
        }
        assert_vec_close(
            &format!("ts5_solution in set {set}"),
            &g[5].y_banks[YB_YC][..n],
            &y_proj,
            SAME,
        );
        assert_close(
            &format!("ts5_solution drift, set {set}"),
            g[5].out[0],
            drift,
            SAME,
        );
        assert_close(&format!("ts5_error_norm, set {set}"), g[6].out[0], en, SAME);
    }
    let mut out = vec![0.0; n];
    for (i, th) in thetas.iter().enumerate() {
        tsit5_dense(&r.stages, &s.y, s.t + th * h, &mut out);
        assert_vec_close(
            &format!("ts5_dense(θ = {th})"),
            &res[14 + i].y_banks[YB_TMP][..n],
            &out,
            SAME,
        );
    }
}

/// fifth_root (range reduction and Newton, no f64 pow) and step_factor against Rust's powf:
/// different arithmetic, both correctly rounded to a few ulps, so 1e−14.
#[test]
fn step_size_control_matches_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let (m, s) = (&deps[0].model, &deps[0].state);
    let xs = [
        1e-5, 3.3e-4, 0.031, 0.7, 1.0, 31.9, 32.0, 1234.5, 9.9e4, 1e5,
    ];
    let ens = [
        -1.0,
        0.0,
        1e-9,
        1.8e-4,
        1.9e-4,
        0.01,
        0.5,
        1.0,
        7.5,
        1800.0,
        1845.0,
        1900.0,
        2000.0,
        1e6,
        f64::MAX,
    ];
    let mut cases = vec![];
    for &x in &xs {
        let mut c = StageCase::new(m, s, STAGE_OP_FIFTH_ROOT);
        c.args[0] = x;
        cases.push(c);
    }
    for &en in &ens {
        let mut c = StageCase::new(m, s, STAGE_OP_STEP_FACTOR);
        c.args[0] = en;
        cases.push(c);
    }
    let res = run(StageKernel::Integrate, &cases);
    for (i, &x) in xs.iter().enumerate() {
        assert_close(
            &format!("fifth_root({x})"),
            res[i].out[0],
            x.powf(0.2),
            1e-14,
        );
    }
    for (i, &en) in ens.iter().enumerate() {
        let g = res[xs.len() + i].out[0];
        assert_close(&format!("step_factor({en})"), g, step_factor(en), 1e-14);
    }
}

// ---- events.wgsl ----

fn kind_of(code: u32) -> StateEvent {
    match code {
        EV_RELEASE_P => StateEvent::ReleaseP,
        EV_SPLIT_C => StateEvent::SplitC,
        EV_CONTAINER_EMPTY => StateEvent::ContainerEmpty,
        EV_PAYOUT_STOP => StateEvent::PayoutStop,
        EV_PAYOUT_START => StateEvent::PayoutStart,
        _ => unreachable!(),
    }
}

fn c_mode_code(c: CMode) -> u32 {
    match c {
        CMode::Holding => C_HOLDING,
        CMode::Paying => C_PAYING,
        CMode::Exhausted => C_EXHAUSTED,
        CMode::Disconnected => C_DISCONNECTED,
        CMode::Elastic => C_ELASTIC,
        CMode::ElasticLine => unreachable!("the kernel has no elastic line"),
    }
}

fn change_code(c: PayoutChange) -> f64 {
    (match c {
        PayoutChange::None => PAYOUT_NONE,
        PayoutChange::Started => PAYOUT_STARTED,
        PayoutChange::Stopped => PAYOUT_STOPPED,
    }) as f64
}

/// The GPU's discrete state and cable against a CPU state after the same event.
fn assert_state(what: &str, g: &StageResult, c: &State, tol: f64) {
    let n = c.n_links();
    assert_eq!(g.deployment.n_links as usize, n, "{what}: n_links");
    assert_eq!(
        g.deployment.c_mode,
        c_mode_code(c.modes.c_mode),
        "{what}: c_mode"
    );
    assert_eq!(
        g.deployment.p_connected != 0,
        c.modes.p_connected,
        "{what}: p_connected"
    );
    assert_vec_close(
        &format!("{what}: y"),
        &g.y_banks[YB_Y][..c.y.len()],
        &c.y,
        tol,
    );
    for (k, l) in c.modes.links.iter().enumerate() {
        assert_vec_close(
            &format!("{what}: link {k}"),
            &g.links[k],
            &[l.length, l.mass, l.drag_length],
            tol,
        );
        let origin = match l.origin {
            Origin::Initial => 0.0,
            Origin::C => ORIGIN_C as f64,
            Origin::P => ORIGIN_P as f64,
        };
        assert_eq!(g.records[k][LR_ID], l.id as f64, "{what}: link {k} id");
        assert_eq!(g.records[k][LR_ORIGIN], origin, "{what}: link {k} origin");
        assert_eq!(
            g.records[k][LR_RELEASED_S], l.released_s,
            "{what}: link {k} released"
        );
    }
    assert_close(
        &format!("{what}: payout_committed"),
        g.sreal[SR_PAYOUT_COMMITTED],
        c.modes.payout_committed,
        tol,
    );
    assert_eq!(
        g.suint[SU_RELEASED_P], c.modes.released_p,
        "{what}: released_p"
    );
    assert_eq!(
        g.suint[SU_RELEASED_C], c.modes.released_c,
        "{what}: released_c"
    );
    assert_eq!(
        g.suint[SU_NEXT_ID] as usize, c.modes.next_id,
        "{what}: next_id"
    );
    assert_close(
        &format!("{what}: tip_hint"),
        g.deployment.tip_hint,
        c.modes.tip_hint,
        tol,
    );
    assert_eq!(g.suint[SU_REASON], FAIL_NONE, "{what}: failed");
}

/// Queries: the state is read, not changed.
#[test]
fn event_queries_match_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let mut cases = vec![];
    let mut ws = Workspace::default();
    type Check = Box<dyn Fn(&StageResult)>;
    let mut checks: Vec<Check> = vec![];
    for dep in &deps {
        let (m, s) = (&dep.model, &dep.state);
        let name = dep.name;
        let t = s.t + 0.013;
        let n = s.n_links();
        for k in [0, n / 2, n - 1] {
            let mut c = StageCase::new(m, s, STAGE_EV_LINK_LENGTH);
            c.ints[0] = k as u32;
            cases.push(c);
            let len = s.modes.links[k].length;
            checks.push(Box::new(move |g: &StageResult| {
                assert_eq!(g.out[0], len, "{name}: link_length({k})")
            }));
        }
        let mut c = StageCase::new(m, s, STAGE_EV_SET_LINK);
        c.ints[0] = 1;
        c.args[..3].copy_from_slice(&[0.5, 0.25, 0.125]);
        cases.push(c);
        checks.push(Box::new(move |g: &StageResult| {
            assert_eq!(g.links[1], [0.5, 0.25, 0.125], "{name}: set_link")
        }));
        let mut c = StageCase::new(m, s, STAGE_EV_RELEASE_S);
        c.args[0] = t;
        cases.push(c);
        let rs = m.release_param(t).0;
        checks.push(Box::new(move |g: &StageResult| {
            assert_close(&format!("{name}: release_s"), g.out[0], rs, SAME)
        }));
        for k in [0u32, 1, 7, 40, 1000] {
            let mut c = StageCase::new(m, s, STAGE_EV_SCHEDULED_LENGTH);
            c.ints[0] = k;
            cases.push(c);
            let l = m.scheduled_length(k);
            checks.push(Box::new(move |g: &StageResult| {
                assert_eq!(g.out[0], l, "{name}: scheduled_length({k})")
            }));
        }
        cases.push(StageCase::new(m, s, STAGE_EV_PAYOUT_C));
        let pc = s.payout_c();
        checks.push(Box::new(move |g: &StageResult| {
            assert_close(&format!("{name}: payout_c"), g.out[0], pc, SAME)
        }));
        let mut c = StageCase::new(m, s, STAGE_EV_TIP_POSITION);
        c.args[0] = t;
        cases.push(c);
        let tp = v3(tip_position(m, s, t, &s.y));
        checks.push(Box::new(move |g: &StageResult| {
            assert_vec_close(&format!("{name}: tip_position"), &g.out[..3], &tp, SAME)
        }));
        let mut c = StageCase::new(m, s, STAGE_EV_TIP_KINEMATICS);
        c.args[0] = t;
        cases.push(c);
        kinematics(m, &s.modes, t, &s.y, &mut ws);
        let pv: Vec<f64> = v3(ws.pos[n - 1])
            .into_iter()
            .chain(v3(ws.vel[n - 1]))
            .collect();
        checks.push(Box::new(move |g: &StageResult| {
            assert_vec_close(&format!("{name}: tip_kinematics"), &g.out[..6], &pv, SAME)
        }));
        cases.push(StageCase::new(m, s, STAGE_EV_IS_ACTIVE));
        let active: Vec<f64> = (0..N_STATE_EVENTS)
            .map(|k| f64::from(u8::from(is_active(m, s, kind_of(k)))))
            .collect();
        checks.push(Box::new(move |g: &StageResult| {
            assert_eq!(&g.out[..active.len()], &active[..], "{name}: is_active")
        }));
        let tension_c = 0.9 * m.tension_limit + 0.3;
        let mut c = StageCase::new(m, s, STAGE_EV_EVENT_FUNCTION);
        c.args[0] = t;
        c.args[1] = tension_c;
        cases.push(c);
        let eval = Evaluation {
            tension_c,
            ..Default::default()
        };
        let gs: Vec<f64> = (0..N_STATE_EVENTS)
            .map(|k| event_function(m, s, kind_of(k), t, &s.y, &eval))
            .collect();
        checks.push(Box::new(move |g: &StageResult| {
            // each g_k against its own scale (a length or a tension)
            for (k, &c) in gs.iter().enumerate() {
                assert_close(&format!("{name}: event_function({k})"), g.out[k], c, SAME);
            }
        }));
        cases.push(StageCase::new(m, s, STAGE_EV_PAYOUT_UNDECIDED));
        // decide_payout's first match (events.rs): holding, or paying with L̇ ≤ 0
        let undecided = match s.modes.c_mode {
            CMode::Holding => 1.0,
            CMode::Paying => f64::from(u8::from(s.y[1] <= 0.0)),
            _ => 0.0,
        };
        checks.push(Box::new(move |g: &StageResult| {
            assert_eq!(g.out[0], undecided, "{name}: payout_undecided")
        }));
        cases.push(StageCase::new(m, s, STAGE_EV_HOLDING_PROBE));
        let (mode, solver) = (c_mode_code(s.modes.c_mode), m_solver(m));
        let y_probe: Vec<f64> =
            s.y.iter()
                .enumerate()
                .map(|(i, &v)| if i == 1 { 0.0 } else { v })
                .collect();
        checks.push(Box::new(move |g: &StageResult| {
            // holding_tension's probe: C holding, L̇ = 0, the stable solver; then restored
            let o = &g.out;
            assert_eq!(
                o[..4],
                [
                    mode as f64,
                    solver as f64,
                    C_HOLDING as f64,
                    SOLVER_STABLE as f64
                ],
                "{name}: holding_probe"
            );
            assert_eq!(
                &g.y_banks[YB_YC][..y_probe.len()],
                &y_probe[..],
                "{name}: probe bank"
            );
            assert_eq!(
                (g.deployment.c_mode, g.deployment.solver),
                (mode, solver),
                "{name}: holding_restore"
            );
        }));
        let mut c = StageCase::new(m, s, STAGE_EV_ELASTIC_PROBE_DELTA);
        c.args[0] = 0.4;
        cases.push(c);
        checks.push(Box::new(move |g: &StageResult| {
            // effective_inertia's δ = max(T̄, 1)
            assert_eq!(g.out[0], 1.0, "{name}: elastic_probe_delta(0.4)")
        }));
        cases.push(StageCase::new(m, s, STAGE_EV_ELASTIC_PROBE));
        let tbar = m.tension_limit;
        checks.push(Box::new(move |g: &StageResult| {
            // effective_inertia's probe: C paying, the stable solver, T̄ kept; then restored
            let o = &g.out;
            assert_eq!(
                o[..5],
                [
                    mode as f64,
                    solver as f64,
                    C_PAYING as f64,
                    SOLVER_STABLE as f64,
                    tbar
                ],
                "{name}: elastic_probe"
            );
            assert_eq!(
                (g.deployment.c_mode, g.deployment.solver),
                (mode, solver),
                "{name}: elastic_probe_restore"
            );
            assert_eq!(g.deployment.tension_limit, tbar, "{name}: T̄ restored");
        }));
    }
    let res = run(StageKernel::Events, &cases);
    for (g, check) in res.iter().zip(&checks) {
        check(g);
    }
}

fn m_solver(m: &Model) -> u32 {
    use cablesweep::scenario::SolverChoice;
    match m.solver {
        SolverChoice::ThreePass => SOLVER_THREE_PASS,
        SolverChoice::Stable => SOLVER_STABLE,
        SolverChoice::Auto => SOLVER_AUTO,
    }
}

/// The events that change the state: release at P, split at C, the growth committed, the
/// disconnections, capacity.
#[test]
fn state_events_match_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let mut ws = Workspace::default();
    let mut cases = vec![];
    let mut expected: Vec<(String, State)> = vec![];
    let mut split_states = vec![];
    for dep in &deps {
        let mut s = dep.state.clone();
        if s.modes.c_mode == CMode::Paying {
            s.y[0] = s.modes.links[0].length + dep.model.split_length + 2e-5;
        }
        split_states.push(s);
    }
    for (dep, split_state) in deps.iter().zip(&split_states) {
        let (m, s) = (&dep.model, &dep.state);
        if m.tip == cablesweep::model::TipMode::Track && s.modes.p_connected {
            cases.push(StageCase::new(m, s, STAGE_EV_RELEASE_P));
            let mut c = s.clone();
            release_p(m, &mut c, &mut ws).unwrap();
            expected.push((format!("{}: release_p", dep.name), c));
        }
        if s.modes.c_mode == CMode::Paying {
            cases.push(StageCase::new(m, split_state, STAGE_EV_SPLIT_C));
            let mut c = split_state.clone();
            split_c(m, &mut c).unwrap();
            expected.push((format!("{}: split_c", dep.name), c));
            cases.push(StageCase::new(m, s, STAGE_EV_COMMIT_GROWTH));
            // events.rs commit_growth: the growth so far committed, L the nominal length
            let mut c = s.clone();
            let l = c.y[0];
            c.modes.payout_committed += l - c.modes.links[0].length;
            c.modes.links[0].length = l;
            c.modes.links[0].mass = m.rho * l;
            c.modes.links[0].drag_length = l;
            expected.push((format!("{}: commit_growth", dep.name), c));
        }
        cases.push(StageCase::new(m, s, STAGE_EV_DISCONNECT_C));
        let mut c = s.clone();
        disconnect_c(m, &mut c);
        expected.push((format!("{}: disconnect_c", dep.name), c));
        cases.push(StageCase::new(m, s, STAGE_EV_DISCONNECT_P));
        let mut c = s.clone();
        disconnect_p(&mut c);
        expected.push((format!("{}: disconnect_p", dep.name), c));
    }
    let res = run(StageKernel::Events, &cases);
    for (g, (what, c)) in res.iter().zip(&expected) {
        assert_state(what, g, c, SAME);
    }

    // capacity: a model that allows no more links fails the release as the CPU does
    let mut sc = Scenario::paper_example();
    let m0 = model_of(&sc);
    let s0 = with_velocities(State::initial(&m0), 0.1, 0.0, 0.5);
    sc.simulation.max_links = s0.modes.n_links();
    let full = model_of(&sc);
    let cases = vec![
        StageCase::new(&full, &s0, STAGE_EV_CAPACITY_OK),
        StageCase::new(&full, &s0, STAGE_EV_RELEASE_P),
        StageCase::new(&m0, &s0, STAGE_EV_CAPACITY_OK),
    ];
    let res = run(StageKernel::Events, &cases);
    let mut c = s0.clone();
    assert!(release_p(&full, &mut c, &mut ws).is_err());
    assert_eq!(res[0].out[0], 0.0, "capacity_ok at max_links");
    for g in &res[..2] {
        assert_eq!(g.suint[SU_REASON], FAIL_CAPACITY);
        assert_eq!(g.suint[SU_STATUS], ST_FAILED);
    }
    assert_eq!(
        res[1].deployment.n_links as usize,
        s0.modes.n_links(),
        "no link added"
    );
    assert_eq!(res[2].out[0], 1.0, "capacity_ok below max_links");
    assert_eq!(res[2].suint[SU_REASON], FAIL_NONE);
}

/// The payout decision from the holding tension (computed on the CPU, as the kernel's
/// driver hands it over from its own probe evaluation): start, stay, stop, and the located
/// crossing's margin.
#[test]
fn payout_decision_matches_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let mut ws = Workspace::default();
    let mut models = vec![];
    let mut states = vec![];
    for dep in &deps[..2] {
        let ht = holding_tension(&dep.model, &dep.state, &mut ws).unwrap();
        // T̄ just below and just above the holding tension, and within the crossing margin
        for factor in [
            0.999,
            1.001,
            1.0 + 0.5 * cablesweep::events::CROSSING_MARGIN,
        ] {
            let mut sc = Scenario::paper_example();
            sc.platform_c.tension_limit_n = ht * factor;
            models.push((model_of(&sc), ht));
        }
        states.push(dep.state.clone());
    }
    // paying with L̇ ≤ 0 (undecided) as well as holding
    let mut stopped = deps[1].state.clone();
    stopped.y[1] = -0.2;
    let mut cases = vec![];
    let mut expected = vec![];
    for (i, (m, ht)) in models.iter().enumerate() {
        let s = if i < 3 { &states[0] } else { &stopped };
        for crossing in [false, true] {
            let mut c = StageCase::new(m, s, STAGE_EV_DECIDE_PAYOUT);
            c.args[0] = *ht;
            c.ints[0] = u32::from(crossing);
            cases.push(c);
            let mut st = s.clone();
            let change = decide_payout(m, &mut st, &mut ws, crossing).unwrap();
            expected.push((
                format!(
                    "T̄/ht = {:.10}, {:?}, crossing {crossing}",
                    m.tension_limit / ht,
                    s.modes.c_mode
                ),
                change,
                st,
            ));
        }
    }
    let res = run(StageKernel::Events, &cases);
    let changes: Vec<PayoutChange> = expected.iter().map(|e| e.1).collect();
    // the cases must exercise every outcome
    for want in [
        PayoutChange::None,
        PayoutChange::Started,
        PayoutChange::Stopped,
    ] {
        assert!(changes.contains(&want), "no case gives {want:?}");
    }
    for (g, (what, change, st)) in res.iter().zip(&expected) {
        assert_eq!(g.out[0], change_code(*change), "{what}: change");
        assert_state(what, g, st, SAME);
    }
}

/// The arrest (impulse.rs) and the container emptying, rigid and elastic.
#[test]
fn arrests_match_the_cpu() {
    if ctx().is_none() {
        return;
    }
    let deps = deployments();
    let mut ws = Workspace::default();
    let paying: Vec<&Deployment> = deps
        .iter()
        .filter(|d| d.state.modes.c_mode == CMode::Paying && d.state.y[1] > 0.0)
        .collect();
    let mut cases = vec![];
    let mut expected = vec![];
    for dep in &paying {
        let (m, s) = (&dep.model, &dep.state);
        cases.push(StageCase::new(m, s, STAGE_EV_ARREST));
        let mut c = s.clone();
        let a = arrest(m, &mut c, &mut ws).map_err(|e| format!("{e:?}"));
        expected.push((format!("{}: arrest", dep.name), a, c));
        cases.push(StageCase::new(m, s, STAGE_EV_CONTAINER_EMPTY));
        let mut c = s.clone();
        let a = container_empty(m, &mut c, &mut ws).map_err(|e| format!("{e:?}"));
        expected.push((format!("{}: container_empty", dep.name), a, c));
    }
    let res = run(StageKernel::Events, &cases);
    // the tip on TP, free and fixed, and a chain: every arrest regular on the CPU
    assert_eq!(
        expected.iter().filter(|e| e.1.is_ok()).count(),
        2 * paying.len()
    );
    assert!(paying.len() >= 4, "{} paying states", paying.len());
    for (g, (what, a, c)) in res.iter().zip(&expected) {
        // a singular arrest on the CPU is a singular failure on the GPU
        let a = match a {
            Ok(a) => a,
            Err(e) => {
                assert_eq!(g.suint[SU_REASON], FAIL_SINGULAR, "{what}: CPU {e}");
                continue;
            }
        };
        // the kernel's arrest is the same velocity-level stable solve (dynamics.wgsl
        // solve_stable on rows built for it) as impulse.rs's: the same arithmetic
        assert_close(&format!("{what}: impulse"), g.out[0], a.impulse_c, SAME);
        assert_close(&format!("{what}: dissipated"), g.out[1], a.dissipated, SAME);
        assert_state(what, g, c, SAME);
    }

    // the elastic arrest: M_eff from the CPU's two probes, the end element's k = EA·ρ/M_eff
    let mut sc = Scenario::paper_example();
    sc.cable.axial_stiffness_n = Some(2.5e3);
    let m = model_of(&sc);
    let s = &deps[1].state;
    let m_eff = effective_inertia(&m, s, &mut ws).unwrap();
    let mut c = StageCase::new(&m, s, STAGE_EV_ELASTIC_ARREST);
    c.args[..2].copy_from_slice(&[m_eff, s.t]);
    let mut bad = StageCase::new(&m, s, STAGE_EV_ELASTIC_ARREST);
    bad.args[..2].copy_from_slice(&[-1.0, s.t]);
    let res = run(StageKernel::Events, &[c, bad]);
    let mut cpu = s.clone();
    single_spring_arrest(&m, &mut cpu, &mut ws).unwrap();
    assert_eq!(cpu.modes.c_mode, CMode::Elastic);
    let g = &res[0];
    assert_state("elastic_arrest", g, &cpu, SAME);
    assert_close(
        "L_e",
        g.deployment.elastic_rest_length_m,
        cpu.modes.elastic_rest_length_m,
        SAME,
    );
    assert_close(
        "k",
        g.deployment.elastic_stiffness_n_per_m,
        cpu.modes.elastic_stiffness_n_per_m,
        SAME,
    );
    assert_eq!(
        res[1].suint[SU_REASON], FAIL_ELASTIC_INERTIA,
        "M_eff < 0 fails"
    );
    assert_eq!(res[1].deployment.c_mode, C_PAYING, "and changes nothing");
}
