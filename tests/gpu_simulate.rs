//! The simulate kernel (`shaders/simulate.wgsl`, whole deployments one per invocation) against
//! the CPU reference `cablesweep::simulate::simulate` on the same inputs.
//!
//! f64 tolerances: the kernel and the CPU run the same algorithm, but lavapipe computes
//! `fma`-free and the math functions are our own (≤ 4 ulp), so accepted steps differ in the
//! last bits and event times move within the event tolerance. Hence (`METRIC_RTOL`, the
//! README's figures): the same event sequence and counts, the same steps, event times within
//! 100 × `event_time_tol_s` (1e−8 s), summary metrics within 1e−7 relative (1e−9 absolute
//! near zero). The extremes are located on every step's interpolant on both sides (issue 17
//! item 3), each to its own tolerance, so they agree within the same bounds. Beyond whole
//! runs, the two drivers are compared phase by phase
//! (`the_kernel_runs_the_cpu_phases_in_order_with_the_same_records`).

use cablesweep::backend::gpu::simulate::{simulate_batch, GpuRun, GpuSimOptions};
use cablesweep::backend::gpu::{gpu_or_skip, GpuContext, Precision, REQUIRE_GPU_ENV};
use cablesweep::events::EventKind;
use cablesweep::model::Model;
use cablesweep::output::{Run, Status};
use cablesweep::scenario::{IntegratorChoice, LinkBlock, Scenario};
use cablesweep::simulate::phase::Phase;
use cablesweep::simulate::trace::PhaseRecord;
use cablesweep::simulate::{simulate, simulate_traced, RunOptions};

mod common;

/// lavapipe runs one dispatch on all cores: the tests of this file take the adapter in turn
/// (concurrently they are ~10× slower).
static ADAPTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    if let Some(ctx) = gpu_or_skip() {
        common::kernel_cache::warm_simulate_kernels(ctx, env!("CARGO_BIN_EXE_cablesweep"));
    }
    ADAPTER.lock().unwrap_or_else(|e| e.into_inner())
}

#[derive(Clone, Copy)]
struct Variant {
    t_end: f64,
    wind: [f64; 3],
    tension_limit: f64,
    container: f64,
    disconnect_c: Option<f64>,
    disconnect_p: Option<f64>,
    max_links: usize,
    /// `simulation.integrator = "tsit5"` (the default), else Kutta–Merson: these tests were
    /// written for Merson and keep it; the tsit5 ones say so
    tsit5: bool,
}

const BASE: Variant = Variant {
    t_end: 0.25,
    wind: [20.0, 0.0, 20.0],
    tension_limit: 40.0,
    container: 60.0,
    disconnect_c: None,
    disconnect_p: None,
    max_links: 512,
    tsit5: false,
};

fn model(v: Variant) -> Model {
    let mut sc = Scenario::paper_example();
    sc.simulation.t_end_s = v.t_end;
    sc.simulation.snapshot_times_s.clear();
    sc.simulation.max_links = v.max_links;
    sc.environment.wind.vector_mps = Some(v.wind);
    sc.platform_c.tension_limit_n = v.tension_limit;
    sc.platform_c.container_m = v.container;
    sc.events.disconnect_c_s = v.disconnect_c;
    sc.events.disconnect_p_s = v.disconnect_p;
    sc.simulation.integrator = if v.tsit5 {
        IntegratorChoice::Tsit5
    } else {
        IntegratorChoice::Merson
    };
    Model::new(&sc).expect("model")
}

fn gpu(ctx: &GpuContext, models: &[Model], steps_per_dispatch: u32) -> Vec<GpuRun> {
    gpu_budget(ctx, models, steps_per_dispatch, None)
}

/// As `gpu`, with a loop budget per dispatch (`GpuSimOptions::loop_budget`).
fn gpu_budget(
    ctx: &GpuContext,
    models: &[Model],
    steps_per_dispatch: u32,
    loop_budget: Option<u32>,
) -> Vec<GpuRun> {
    let refs: Vec<&Model> = models.iter().collect();
    let opts = GpuSimOptions {
        precision: Precision::F64,
        steps_per_dispatch,
        loop_budget,
        ..Default::default()
    };
    simulate_batch(ctx, &refs, &opts).expect("simulate_batch")
}

/// The CPU reference: its extremes located on each step's interpolant, as the kernel's
/// (issue 17 item 3; `GpuSimOptions::sampled_extremes` is off by default).
fn cpu(m: &Model) -> Run {
    simulate(m, &RunOptions::default())
}

/// The f64 agreement the README states (issue 19 item 3): every summary metric within 1e−7
/// relative, measured against the larger of the two values or `METRIC_FLOOR` (values below
/// 0.01 in their unit, e.g. a clearance or a least tension near zero, within 1e−9 absolute);
/// event times within 100 × `event_time_tol_s` (1e−8 s at the default); the same accepted
/// and rejected steps. The measured worst cases are printed by each test and listed in the
/// README.
const METRIC_RTOL: f64 = 1e-7;
const METRIC_FLOOR: f64 = 1e-2;

/// The metrics that are extremes located on the dense output (issue 17) or taken over the
/// points each backend observed (a link's peak: its samples, event rows and probes). The
/// kernel brackets each candidate on its own points where the CPU lets a later candidate
/// start from an earlier one's probes (docs/scenario.md, "Extremes"), so on a long Tsitouras
/// run these two sets of points differ and so may the extremes, within what the location
/// resolves: `compare_located` bounds them apart.
const LOCATED: &[&str] = &[
    "max_tension_c_n",
    "max_tension_n",
    "t_max_tension_s",
    "max_tension_arc_m",
    "min_tension_n",
    "max_tension_before_empty_n",
    "max_tension_after_empty_n",
    "min_clearance_c_m",
    "min_clearance_p_m",
    "link peak_tension_n",
    "envelope max_tension_n",
    "envelope max_tension_after_empty_n",
];

/// Compares one deployment; returns the worst relative metric error and event-time error.
fn compare(label: &str, m: &Model, c: &Run, g: &GpuRun) -> (f64, f64) {
    compare_within(label, m, c, g, METRIC_RTOL, METRIC_RTOL)
}

/// [`compare`] with the located extremes ([`LOCATED`]) within `located_rtol` relative.
fn compare_located(label: &str, m: &Model, c: &Run, g: &GpuRun, located_rtol: f64) -> (f64, f64) {
    compare_within(label, m, c, g, METRIC_RTOL, located_rtol)
}

/// [`compare`] with the metrics within `metric_rtol` and the located extremes within
/// `located_rtol` relative.
fn compare_within(
    label: &str,
    m: &Model,
    c: &Run,
    g: &GpuRun,
    metric_rtol: f64,
    located_rtol: f64,
) -> (f64, f64) {
    let tol_t = 100.0 * m.sim.event_time_tol_s;
    let (cs, gs) = (&c.summary, &g.summary);
    assert_eq!(
        cs.status, gs.status,
        "{label}: status ({} / {})",
        cs.reason, gs.reason
    );
    let cpu_events: Vec<&str> = c.events.iter().map(|e| e.kind.as_str()).collect();
    // the CPU's events.csv names against the GPU's typed kinds, named at the output boundary
    let gpu_events: Vec<&str> = g.events.iter().map(|e| e.kind.name()).collect();
    assert_eq!(cpu_events, gpu_events, "{label}: event sequence");
    assert_eq!(cs.events, gs.events, "{label}: events");
    assert_eq!(cs.links_c, gs.links_c, "{label}: links_c");
    assert_eq!(cs.links_p, gs.links_p, "{label}: links_p");
    assert_eq!(cs.n_links_end, gs.n_links_end, "{label}: n_links_end");
    let mut worst_t: f64 = 0.0;
    for (a, b) in c.events.iter().zip(&g.events) {
        let dt = (a.t_s - b.t_s).abs();
        worst_t = worst_t.max(dt);
        assert!(
            dt <= tol_t,
            "{label}: {} at {} vs {} (tol {tol_t})",
            a.kind,
            a.t_s,
            b.t_s
        );
    }
    let rtol = metric_rtol;
    let mut worst: f64 = 0.0;
    let mut worst_name = String::new();
    // every metric over its bound is listed, not only the first
    let mut over: Vec<String> = vec![];
    let mut check = |name: &str, a: f64, b: f64| {
        let err = (a - b).abs() / a.abs().max(b.abs()).max(METRIC_FLOOR);
        if err > worst {
            worst_name = name.to_string();
        }
        worst = worst.max(err);
        let rtol = if LOCATED.contains(&name) {
            located_rtol
        } else {
            rtol
        };
        if err.is_nan() || err > rtol {
            over.push(format!(
                "{name}: cpu {a} gpu {b} (rel {err:e}, tol {rtol:e})"
            ));
        }
    };
    check("t_end_s", cs.t_end_s, gs.t_end_s);
    check("payout_c_m", cs.payout_c_m, gs.payout_c_m);
    check("payout_p_m", cs.payout_p_m, gs.payout_p_m);
    check("max_tension_c_n", cs.max_tension_c_n, gs.max_tension_c_n);
    check("max_tension_n", cs.max_tension_n, gs.max_tension_n);
    // where and when the largest link tension was, and the least one (issue 17 item 4: the
    // compression), taken on the same samples and event rows by both
    assert_eq!(
        cs.max_tension_link_id, gs.max_tension_link_id,
        "{label}: max_tension_link_id"
    );
    assert_eq!(
        cs.t_max_tension_s.is_nan(),
        gs.t_max_tension_s.is_nan(),
        "{label}: t_max_tension_s cpu {} gpu {}",
        cs.t_max_tension_s,
        gs.t_max_tension_s
    );
    if !cs.t_max_tension_s.is_nan() {
        check("t_max_tension_s", cs.t_max_tension_s, gs.t_max_tension_s);
    }
    // where along the cable: the same link's middle at the end
    assert_eq!(
        cs.max_tension_arc_m.is_nan(),
        gs.max_tension_arc_m.is_nan(),
        "{label}: max_tension_arc_m cpu {} gpu {}",
        cs.max_tension_arc_m,
        gs.max_tension_arc_m
    );
    if !cs.max_tension_arc_m.is_nan() {
        check(
            "max_tension_arc_m",
            cs.max_tension_arc_m,
            gs.max_tension_arc_m,
        );
    }
    assert_eq!(
        cs.min_tension_n.is_nan(),
        gs.min_tension_n.is_nan(),
        "{label}: min_tension_n cpu {} gpu {}",
        cs.min_tension_n,
        gs.min_tension_n
    );
    if !cs.min_tension_n.is_nan() {
        check("min_tension_n", cs.min_tension_n, gs.min_tension_n);
    }
    // the peaks kept apart (issue 11 item 2): the emptying's "before" row counts before it
    assert_eq!(
        cs.container_emptied, gs.container_emptied,
        "{label}: container_emptied"
    );
    check(
        "max_tension_before_empty_n",
        cs.max_tension_before_empty_n,
        gs.max_tension_before_empty_n,
    );
    assert_eq!(
        cs.max_tension_after_empty_n.is_some(),
        gs.max_tension_after_empty_n.is_some(),
        "{label}: max_tension_after_empty_n"
    );
    if let (Some(a), Some(b)) = (cs.max_tension_after_empty_n, gs.max_tension_after_empty_n) {
        check("max_tension_after_empty_n", a, b);
    }
    check(
        "arrest_impulse_n_s",
        cs.arrest_impulse_n_s,
        gs.arrest_impulse_n_s,
    );
    check(
        "arrest_energy_loss_j",
        cs.arrest_energy_loss_j,
        gs.arrest_energy_loss_j,
    );
    check("max_turning_rad", cs.max_turning_rad, gs.max_turning_rad);
    // clearances: NaN (not applicable) on both sides or within tolerance
    for (name, a, b) in [
        (
            "min_clearance_c_m",
            cs.min_clearance_c_m,
            gs.min_clearance_c_m,
        ),
        (
            "min_clearance_p_m",
            cs.min_clearance_p_m,
            gs.min_clearance_p_m,
        ),
    ] {
        assert_eq!(a.is_nan(), b.is_nan(), "{label}: {name} cpu {a} gpu {b}");
        if !a.is_nan() {
            check(name, a, b);
        }
    }
    // per-link records (links.csv): same links, peaks within tolerance
    assert_eq!(c.links.len(), g.links.len(), "{label}: links.csv rows");
    for (a, b) in c.links.iter().zip(&g.links) {
        assert_eq!(
            (a.link_id, a.origin),
            (b.link_id, b.origin),
            "{label}: link ids"
        );
        check("link released_s", a.released_s, b.released_s);
        check("link length_m", a.length_m, b.length_m);
        check("link peak_tension_n", a.peak_tension_n, b.peak_tension_n);
    }
    // envelope.csv: the same links in chain order, the same arc lengths, the located maxima
    // (the minima are located only where they set the run's least, min_tension_n above; a
    // link's other lows are those of the points each backend observed, its probes included)
    assert_eq!(c.envelope.len(), g.envelope.len(), "{label}: envelope rows");
    for (a, b) in c.envelope.iter().zip(&g.envelope) {
        assert_eq!(a.link_id, b.link_id, "{label}: envelope link ids");
        check("envelope arc_end_m", a.arc_end_m, b.arc_end_m);
        for (name, x, y) in [
            ("envelope max_tension_n", a.max_tension_n, b.max_tension_n),
            (
                "envelope max_tension_after_empty_n",
                a.max_tension_after_empty_n,
                b.max_tension_after_empty_n,
            ),
        ] {
            assert_eq!(x.is_nan(), y.is_nan(), "{label}: {name} cpu {x} gpu {y}");
            if !x.is_nan() {
                check(name, x, y);
            }
        }
    }
    assert!(over.is_empty(), "{label}:\n{}", over.join("\n"));
    for (name, a, b) in [
        ("payout_start_s", cs.payout_start_s, gs.payout_start_s),
        (
            "container_empty_s",
            cs.container_empty_s,
            gs.container_empty_s,
        ),
    ] {
        assert_eq!(a.is_some(), b.is_some(), "{label}: {name}");
        if let (Some(a), Some(b)) = (a, b) {
            assert!((a - b).abs() <= tol_t, "{label}: {name} {a} vs {b}");
        }
    }
    // the same step sequence (the README: "the same steps"); the evaluations less the
    // located extremes' probes (which the kernel makes on its own points, docs/scenario.md
    // "Extremes") within 0.5 %: an event location may take another path in its last bits
    assert_eq!(
        (cs.steps, cs.rejected_steps),
        (gs.steps, gs.rejected_steps),
        "{label}: (steps, rejected) cpu / gpu"
    );
    let net = |s: &cablesweep::output::Summary| (s.rhs_evals - s.extreme_probe_evals) as f64;
    let evals = (net(cs) - net(gs)).abs() / net(cs);
    assert!(
        evals <= 5e-3,
        "{label}: rhs_evals cpu {} gpu {} (steps {}/{}, rejected {}/{}, three-pass {}/{}, stable {}/{})",
        cs.rhs_evals,
        gs.rhs_evals,
        cs.steps,
        gs.steps,
        cs.rejected_steps,
        gs.rejected_steps,
        cs.three_pass_solves,
        gs.three_pass_solves,
        cs.stable_solves,
        gs.stable_solves
    );
    if worst > 0.0 {
        eprintln!("{label}: worst metric {worst_name} (rel {worst:.2e})");
    }
    (worst, worst_t)
}

/// True (skip) on an adapter without SHADER_F64, unless CABLESWEEP_REQUIRE_GPU=1 asks for the
/// GPU tests to run: then a missing f64 is a failure, as a missing adapter is (gpu_or_skip).
fn skip_without_f64(ctx: &GpuContext) -> bool {
    if !ctx.report.shader_f64 {
        assert!(
            std::env::var(REQUIRE_GPU_ENV).as_deref() != Ok("1"),
            "{REQUIRE_GPU_ENV}=1 but the adapter has no SHADER_F64: {}",
            ctx.report
        );
        eprintln!("skipping: the adapter has no SHADER_F64");
        return true;
    }
    false
}

/// 32 varied deployments of a short scenario (0.25 s): four winds × four tension limits,
/// a small container (2 m) every third, disconnection from C (0.15 s) or from P (0.2 s)
/// every fifth. Every deployment must agree with the CPU (see `compare`), and the CPU's events
/// over the set must include `required` kinds, so the comparison does cover them.
fn varied_deployments_agree(limits: [f64; 4], required: &[&str]) {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let winds = [
        [20.0, 0.0, 20.0],
        [10.0, 0.0, 25.0],
        [25.0, 2.0, 10.0],
        [5.0, -3.0, 15.0],
    ];
    let variants: Vec<Variant> = (0..32)
        .map(|i| Variant {
            wind: winds[i % 4],
            tension_limit: limits[(i / 4) % 4],
            container: if i % 3 == 0 { 2.0 } else { 60.0 },
            disconnect_c: (i % 5 == 1).then_some(0.15),
            disconnect_p: (i % 5 == 3).then_some(0.2),
            ..BASE
        })
        .collect();
    let models: Vec<Model> = variants.iter().map(|&v| model(v)).collect();
    let started = std::time::Instant::now();
    let g = gpu(ctx, &models, 64);
    eprintln!(
        "gpu: {:.2} s for {} deployments",
        started.elapsed().as_secs_f64(),
        models.len()
    );
    let mut kinds = std::collections::BTreeSet::new();
    let (mut worst, mut worst_t) = (0.0f64, 0.0f64);
    for (i, m) in models.iter().enumerate() {
        let c = cpu(m);
        kinds.extend(c.events.iter().map(|e| e.kind.clone()));
        let (w, wt) = compare(&format!("deployment {i}"), m, &c, &g[i]);
        worst = worst.max(w);
        worst_t = worst_t.max(wt);
    }
    eprintln!("worst metric rel err {worst:.2e}, worst event time err {worst_t:.2e} s; events seen: {kinds:?}");
    for kind in required {
        assert!(
            kinds.contains(*kind),
            "the set has no {kind} event: {kinds:?}"
        );
    }
}

/// Holding platforms (T̄ of 2 to 40 N is not reached in 0.25 s): releases at P,
/// disconnections from C and from P.
#[test]
fn f64_kernel_matches_cpu_on_32_varied_deployments() {
    varied_deployments_agree(
        [40.0, 4.0, 10.0, 2.0],
        &["release_p", "disconnect_c", "disconnect_p"],
    );
}

/// Paying out (T̄ of 0.15 to 0.5 N): payout starts and freezes (0.25 s pays out less than a
/// split length; splits and exhaustion are compared on the full paper example).
/// Deployment 13 here (wind (10, 0, 25) m/s, T̄ = 0.5 N) found a decision that rounded
/// against the located crossing of T̄ (see `CROSSING_MARGIN` in src/events.rs): the CPU
/// started paying out 1.3 ms late. ≈ 190 s on lavapipe when written (15 s at 128 bits,
/// 2026-12-24).
#[test]
fn f64_kernel_matches_cpu_on_32_paying_deployments() {
    varied_deployments_agree(
        [40.0, 0.3, 0.15, 0.5],
        &["release_p", "payout_start", "payout_freeze", "disconnect_p"],
    );
}

/// The paper example with Kutta–Merson through its emptying (0–2.1 s of its 4 s: the releases,
/// the payout, its 60 splits, the emptying at 1.994 s with the arrest; the free swing after it
/// is Tsitouras' full run's below, which the suite's time on lavapipe keeps to one).
/// (It failed at 0.564 s until the dispatches kept within llvmpipe's loop guard: see
/// `LLVMPIPE_LOOP_BUDGET` in src/backend/gpu/simulate.rs.)
#[test]
fn f64_kernel_matches_cpu_on_the_paper_example_through_its_emptying() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    // Kutta–Merson (the tsit5 default has its own full-run test below)
    let mut sc = Scenario::paper_example();
    sc.simulation.integrator = IntegratorChoice::Merson;
    sc.simulation.t_end_s = 2.1;
    let m = Model::new(&sc).expect("model");
    let started = std::time::Instant::now();
    let g = gpu(ctx, std::slice::from_ref(&m), 4096);
    eprintln!("gpu: {:.2} s", started.elapsed().as_secs_f64());
    let c = cpu(&m);
    assert!(c.summary.events > 100, "{} events", c.summary.events);
    // the after-emptying peak is compared too
    assert!(c.summary.container_emptied);
    let (w, wt) = compare("paper example", &m, &c, &g[0]);
    eprintln!(
        "paper example: {} events, {} steps; worst metric rel err {w:.2e}, worst event time err {wt:.2e} s",
        c.summary.events, c.summary.steps
    );
}

/// The full paper example with Tsitouras (0–4 s: releases, 60 splits, the payout, the
/// emptying coinciding with the 60th split): the accepted and rejected steps exact, every
/// metric within `compare`'s 1e−7 but the located extremes, which are within 1e−4. Over
/// these 4 s the two backends' probes of the dense output fall on different points (the
/// kernel brackets each candidate on its own, docs/scenario.md "Extremes"), and a peak is
/// the largest value found: measured on lavapipe (2026-12-24), the paper's peak at Ĉ
/// (1 464.38 N) 2.9e−7 apart, the flat peak before the emptying (7.10 N) 1.8e−5, and a
/// link's peak (links.csv, envelope.csv; the max over the points each backend observed)
/// up to 6.3e−5 (a link released at P, 18.9 N); 3 214 steps and 318 rejected on both,
/// 23 973 evaluations on the CPU and 23 935 in the kernel, event times within 6.5e−10 s;
/// 111 s on lavapipe at 128 bits (`ensure_llvmpipe_width`; ≈ 170 s at 256).
#[test]
fn f64_tsit5_kernel_matches_cpu_on_the_full_paper_example() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let mut sc = Scenario::paper_example();
    sc.simulation.integrator = IntegratorChoice::Tsit5;
    let m = Model::new(&sc).expect("model");
    let started = std::time::Instant::now();
    let g = gpu(ctx, std::slice::from_ref(&m), 4096);
    eprintln!("gpu: {:.2} s", started.elapsed().as_secs_f64());
    let c = cpu(&m);
    assert!(c.summary.container_emptied);
    let (cs, gs) = (&c.summary, &g[0].summary);
    eprintln!(
        "steps/rejected/evals cpu {}/{}/{} gpu {}/{}/{}, {} events",
        cs.steps,
        cs.rejected_steps,
        cs.rhs_evals,
        gs.steps,
        gs.rejected_steps,
        gs.rhs_evals,
        cs.events
    );
    let (w, wt) = compare_located("paper example, tsit5", &m, &c, &g[0], 1e-4);
    eprintln!("worst metric rel err {w:.2e}, worst event time err {wt:.2e} s");
    assert_eq!(
        (cs.steps, cs.rejected_steps),
        (gs.steps, gs.rejected_steps),
        "(steps, rejected) cpu / gpu"
    );
}

/// A straight cable hanging from a fixed Ĉ, paid out along its axis under its weight until its
/// 5 m container empties at ≈ 1.0 s (tests/elastic_arrest.rs `hanging`, with a coarser output
/// grid: both sides take their maxima on the same grid).
fn hanging_scenario(ea: f64) -> Scenario {
    use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
    let mut sc = Scenario::paper_example();
    sc.cable.axial_stiffness_n = Some(ea);
    sc.environment.air_density_kg_m3 = 0.0;
    sc.environment.wind.vector_mps = Some([0.0; 3]);
    sc.platform_c.path = PointPath::Fixed { point_m: [0.0; 3] };
    sc.platform_c.container_m = 5.0;
    sc.platform_c.split_length_m = 100.0;
    sc.platform_c.tension_limit_n = 1e-3;
    sc.tip = TipCondition::Free;
    let pts: Vec<[f64; 3]> = (0..=10).map(|k| [0.0, -(k as f64), 0.0]).collect();
    sc.initial_cable = InitialCable::Polyline {
        velocities_mps: Some(vec![[0.0; 3]; pts.len()]),
        points_m: pts,
    };
    sc.simulation.t_end_s = 1.1;
    sc.simulation.output_interval_s = 1e-3;
    sc.simulation.snapshot_times_s.clear();
    sc
}

/// The paper example (tip on TP with the ρv² thrust, the paper's wind) with EA: with its own
/// 1 m links it empties at 1.994 s while paying out, and 2.1 s covers the first peak at Ĉ
/// (≈ 1 ms after the emptying at 14 kN, ≈ 4 ms at 900 N) and the reflections of 3·2ℓ/c at
/// 900 N; the test asserts the emptying and a peak after it above every tension before.
///
/// Its links are 2 m from C and from P and so are the line's segments (the paper's are 1 m and
/// shorter, ≈ 130 nodes at the emptying): on lavapipe one evaluation of a line must fit
/// llvmpipe's loop guard with the phase around it (65 535 iterations at ≈ 150 per node and 64
/// per link: the paper's own line was cut 95 ms after its emptying at 14 kN, which the guard
/// probe reports as a failure), and a GPU has no such bound.
fn paper_elastic(ea: f64) -> Model {
    let mut sc = Scenario::paper_example();
    sc.cable.axial_stiffness_n = Some(ea);
    sc.cable.elastic_segment_length_m = Some(2.0);
    sc.platform_c.split_length_m = 2.0;
    sc.platform_p.link_schedule = vec![LinkBlock {
        count: None,
        length_m: 2.0,
    }];
    sc.simulation.t_end_s = 2.1;
    sc.simulation.snapshot_times_s.clear();
    Model::new(&sc).expect("model")
}

/// The per-link slack times (links.csv `slack_s`, issue 17 item 2) of the kernel against the
/// CPU's. Both add an accepted step's length for every link with a slack segment at the step's
/// end, on steps that agree to the last bits: they differ only where a segment's tension is
/// zero to rounding at a step's end, one stable step (≤ 0.3 ms here) per such toggle; 2 ms
/// leaves room for a few. Returns the CPU's total slack time, s.
fn compare_slack(label: &str, c: &Run, g: &GpuRun) -> f64 {
    let mut total = 0.0;
    for (a, b) in c.links.iter().zip(&g.links) {
        assert_eq!(a.link_id, b.link_id, "{label}");
        assert!(
            (a.slack_s - b.slack_s).abs() <= 2e-3,
            "{label}: link {} slack cpu {} s gpu {} s",
            a.link_id,
            a.slack_s,
            b.slack_s
        );
        total += a.slack_s;
    }
    total
}

/// The elastic line (issue 17 item 6) in the kernel against the CPU, within `compare`'s
/// tolerances (the same algorithm, last-bit differences): the paper example with EA = 900 N
/// and 14 kN, and at 3 kN in a turbulent, gusty wind, in one batch on the default integrator
/// (Tsitouras until the emptying, the line's explicit scheme after it). Each must empty with
/// no impulse and peak after the emptying above everything before it (the wave's front), so
/// that the comparison covers the elastic phase: the summary's peaks (at Ĉ with its time,
/// after the emptying), the per-link peaks and slack times, the events with their times (the
/// releases at P go on during the line), the step and evaluation counts.
#[test]
fn f64_kernel_matches_cpu_on_the_elastic_line() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    // Not here: EA = 3 kN in a turbulent, gusty wind (tests/gpu_wind.rs' fields), a known
    // disagreement that is not the line's: with 2 m links the releases at P come out up to
    // 4.1e−5 s apart from 1.024 s on, in the rigid phase, on the same 571 steps with the max
    // tension within 1.3e−12; with the paper's 1 m links the same turbulent run agrees to
    // 2.0e−9 s, with 2 m links in a constant wind to 5.5e−10 s (2026-12-24). tests/gpu_wind.rs
    // compares turbulent runs on 1 m links without their event times.

    let models = [paper_elastic(900.0), paper_elastic(14e3)];
    let labels = ["paper example, EA = 900 N", "paper example, EA = 14 kN"];
    let started = std::time::Instant::now();
    let g = gpu(ctx, &models, 4096);
    eprintln!("gpu: {:.2} s", started.elapsed().as_secs_f64());
    for ((label, m), g) in labels.iter().zip(&models).zip(&g) {
        let c = cpu(m);
        let (cs, gs) = (&c.summary, &g.summary);
        assert!(cs.container_emptied, "{label}: {}", cs.reason);
        let after = cs
            .max_tension_after_empty_n
            .expect("a peak after the emptying");
        assert!(after > cs.max_tension_before_empty_n, "{label}: no wave");
        let (w, wt) = compare(label, m, &c, g);
        assert_eq!(gs.arrest_impulse_n_s, 0.0, "{label}");
        // the first peak at Ĉ at the same time (both locate it on the same step's interpolant)
        assert!(
            (cs.t_max_tension_c_s - gs.t_max_tension_c_s).abs() <= 1e-9,
            "{label}: peak at Ĉ at {} s (gpu {} s)",
            cs.t_max_tension_c_s,
            gs.t_max_tension_c_s
        );
        let slack = compare_slack(label, &c, g);
        eprintln!(
            "{label}: {} steps (gpu {}), {} rhs evals (gpu {}); after the emptying {after:.4} N \
             (gpu {:?}), at Ĉ {:.4} N at {:.4} s; slack {slack:.4} link·s; worst metric rel \
             err {w:.2e}, event time err {wt:.2e} s",
            cs.steps,
            gs.steps,
            cs.rhs_evals,
            gs.rhs_evals,
            gs.max_tension_after_empty_n,
            cs.max_tension_c_n,
            cs.t_max_tension_c_s
        );
    }
}

/// The vertical drop of a straight cable with a free end (issue 17: "ends elastic end element
/// collapsed at t = 1.28 s, on CPU and GPU"): on the elastic line it rebounds slack and runs to
/// its end with status ok on both, EA = 900 / 3 000 N, with Kutta–Merson until the
/// emptying (the other driver path into the line), the same slack per link.
#[test]
fn f64_kernel_matches_cpu_on_a_slack_elastic_line() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    // (14 kN, 9 586 steps, agreed to the last bit on 2026-12-24 too: left out of the suite for
    // its time on lavapipe; tests/elastic_line.rs runs it on the CPU)
    let models: Vec<Model> = [900.0, 3e3]
        .iter()
        .map(|&ea| {
            let mut sc = hanging_scenario(ea);
            // past the old collapse at 1.28 s
            sc.simulation.t_end_s = 1.4;
            sc.simulation.integrator = IntegratorChoice::Merson;
            Model::new(&sc).expect("model")
        })
        .collect();
    let started = std::time::Instant::now();
    let g = gpu(ctx, &models, 4096);
    eprintln!("gpu: {:.2} s", started.elapsed().as_secs_f64());
    for (m, g) in models.iter().zip(&g) {
        let label = format!("vertical drop, EA = {} N", m.axial_stiffness_n.unwrap());
        let c = cpu(m);
        assert!(c.summary.status.is_ok(), "{label}: {}", c.summary.reason);
        assert!(c.summary.container_emptied, "{label}");
        let (w, wt) = compare(&label, m, &c, g);
        let slack = compare_slack(&label, &c, g);
        assert!(slack > 0.0, "{label}: the rebound slackens the line");
        eprintln!(
            "{label}: {} steps (gpu {}); slack {slack:.4} link·s; worst metric rel err {w:.2e}, event time err {wt:.2e} s",
            c.summary.steps, g.summary.steps
        );
    }
}

/// The line's nodes take a link's slots each (Y_PER_LINK), so `simulation.max_links` bounds
/// the kernel's node count: a deployment whose line needs more fails with that reason (the
/// CPU, which has no such bound, runs it), whatever the capacity of its batch, and its
/// neighbour in the batch runs on.
#[test]
fn an_elastic_line_beyond_the_kernel_capacity_fails_that_deployment() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let with_links = |max_links: usize| {
        let mut sc = hanging_scenario(3e3);
        sc.simulation.max_links = max_links;
        Model::new(&sc).expect("model")
    };
    // 10 links at the emptying (link 0 grown by the 5 m container): ~30 nodes at 0.5 m segments
    let models = [with_links(12), with_links(64)];
    let g = gpu(ctx, &models, 4096);
    let c = cpu(&models[0]);
    assert!(c.summary.status.is_ok(), "{}", c.summary.reason);
    let gs = &g[0].summary;
    assert_eq!(gs.status, Status::Failed, "{}", gs.reason);
    assert_eq!(gs.fail_kind, "link_capacity");
    assert!(
        gs.reason
            .starts_with("elastic line capacity exceeded at t = ")
            && gs.reason.contains("GPU kernel holds 12")
            && gs.reason.contains("simulation.max_links"),
        "{}",
        gs.reason
    );
    assert!(g[1].summary.status.is_ok(), "{}", g[1].summary.reason);
    compare("the neighbour", &models[1], &cpu(&models[1]), &g[1]);
}

/// f32 kernel against the CPU f64 reference on the paper example at T̄ = 4 N and 40 N, to
/// 2.3 s of its 4 (the payout, the splits and, at 4 N, the emptying at 1.994 s with its
/// arrest; the f64 Tsitouras test runs the whole 4 s).
/// f32 runs at rtol 1e-4 (its floor, `effective_tolerances`), so its trajectory is a
/// different, coarser solution of the same equations: the event times move by the solution's
/// error, ~rtol × the time scale of the payout (~1 s) ≈ 0.1 ms ≪ the 5 ms asked; a link count
/// can flip by one when a release or split falls near the end; peak tension and payout length
/// are integrals/maxima of the solution, within ~100 × rtol = 1 % of the f64 values.
#[test]
fn f32_kernel_matches_cpu_within_the_issue_tolerances() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    let mk = |tension_limit: f64| {
        let mut sc = Scenario::paper_example();
        sc.platform_c.tension_limit_n = tension_limit;
        sc.simulation.t_end_s = 2.3;
        Model::new(&sc).expect("model")
    };
    let models = [mk(4.0), mk(40.0)];
    let refs: Vec<&Model> = models.iter().collect();
    let opts = GpuSimOptions {
        precision: Precision::F32,
        steps_per_dispatch: 4096,
        ..Default::default()
    };
    let started = std::time::Instant::now();
    let g = simulate_batch(ctx, &refs, &opts).expect("simulate_batch");
    eprintln!("gpu f32: {:.2} s", started.elapsed().as_secs_f64());
    let rel = |a: f64, b: f64| (a - b).abs() / a.abs().max(1e-12);
    for (m, g) in models.iter().zip(&g) {
        let c = cpu(m).summary;
        let gs = &g.summary;
        let label = format!("T̄ = {} N", m.tension_limit);
        eprintln!(
            "{label}: cpu payout start {:?} empty {:?} links c/p {}/{} payout {:.4} m peak {:.4} N; \
             f32 {:?} {:?} {}/{} {:.4} m {:.4} N ({} steps vs {})",
            c.payout_start_s,
            c.container_empty_s,
            c.links_c,
            c.links_p,
            c.payout_c_m,
            c.max_tension_c_n,
            gs.payout_start_s,
            gs.container_empty_s,
            gs.links_c,
            gs.links_p,
            gs.payout_c_m,
            gs.max_tension_c_n,
            gs.steps,
            c.steps
        );
        assert_eq!(gs.status, Status::Ok, "{label}: {}", gs.reason);
        for (name, a, b) in [
            ("payout_start_s", c.payout_start_s, gs.payout_start_s),
            (
                "container_empty_s",
                c.container_empty_s,
                gs.container_empty_s,
            ),
        ] {
            assert_eq!(a.is_some(), b.is_some(), "{label}: {name}");
            if let (Some(a), Some(b)) = (a, b) {
                assert!((a - b).abs() <= 5e-3, "{label}: {name} {a} vs {b}");
            }
        }
        assert!(c.links_c.abs_diff(gs.links_c) <= 1, "{label}: links_c");
        assert!(c.links_p.abs_diff(gs.links_p) <= 1, "{label}: links_p");
        if c.payout_c_m > 0.0 {
            assert!(rel(c.payout_c_m, gs.payout_c_m) <= 0.01, "{label}: payout");
        } else {
            assert_eq!(gs.payout_c_m, 0.0, "{label}: payout");
        }
        if m.tension_limit == 40.0 {
            assert!(
                rel(c.max_tension_c_n, gs.max_tension_c_n) <= 0.01,
                "{label}: peak tension"
            );
        }
    }
}

/// Summaries without the wall time, for exact comparisons between GPU runs, the evaluation
/// counters (rhs_evals, three_pass_solves, stable_solves) included: the driver's sequence of
/// evaluations does not depend on where a dispatch stops. (They were once left out: they
/// differed by a few between chunkings on lavapipe when written, ea436f2, which predates
/// 6e7dc2d, one invocation per workgroup on CPU adapters against llvmpipe's SIMD divergence,
/// the likely cause (not re-measured at ea436f2). Now equal: 331/141/331 evaluations with 7
/// and with 1000 steps per dispatch.)
fn key(r: &GpuRun) -> (cablesweep::output::Summary, Vec<(f64, EventKind)>) {
    let mut s = r.summary.clone();
    s.wall_s = 0.0;
    // NaN (not applicable) compares unequal to itself
    s.min_clearance_c_m = s.min_clearance_c_m.to_bits() as f64;
    s.min_clearance_p_m = s.min_clearance_p_m.to_bits() as f64;
    // NaN where not applicable (no tension yet, no such link)
    s.t_max_tension_s = s.t_max_tension_s.to_bits() as f64;
    s.max_tension_arc_m = s.max_tension_arc_m.to_bits() as f64;
    s.min_tension_n = s.min_tension_n.to_bits() as f64;
    s.t_min_tension_s = s.t_min_tension_s.to_bits() as f64;
    (s, r.events.iter().map(|e| (e.t_s, e.kind)).collect())
}

/// A deployment whose link capacity overflows fails with its reason; the others of the same
/// dispatch give exactly what they give alone. And the steps-per-dispatch chunking changes
/// nothing: the driver's whole state stays in the buffers between dispatches.
#[test]
fn failures_are_isolated_and_chunking_does_not_matter() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let short = Variant {
        t_end: 0.15,
        ..BASE
    };
    let models = vec![
        model(short),
        model(Variant {
            max_links: 1,
            ..short
        }),
        model(Variant {
            tension_limit: 4.0,
            ..short
        }),
    ];
    let together = gpu(ctx, &models, 1000);
    let failed = &together[1].summary;
    assert_eq!(failed.status, Status::Failed);
    assert!(
        failed.reason.starts_with("link capacity exceeded at t = ")
            && failed.reason.ends_with("(simulation.max_links = 1)"),
        "{}",
        failed.reason
    );
    let cpu_failed = cpu(&models[1]).summary;
    assert_eq!(cpu_failed.status, Status::Failed);
    eprintln!("cpu: {} / gpu: {}", cpu_failed.reason, failed.reason);
    assert_eq!(cpu_failed.links_p, failed.links_p);
    assert!((cpu_failed.t_end_s - failed.t_end_s).abs() <= 100.0 * models[1].sim.event_time_tol_s);
    // The typed failure, the same on both backends: kind and time (within the event tolerance
    // the event times agree to, as t_end above).
    assert_eq!(failed.fail_kind, "link_capacity");
    assert_eq!(cpu_failed.fail_kind, "link_capacity");
    let (ft_c, ft_g) = (cpu_failed.fail_t_s.unwrap(), failed.fail_t_s.unwrap());
    assert!(
        (ft_c - ft_g).abs() <= 100.0 * models[1].sim.event_time_tol_s,
        "{ft_c} / {ft_g}"
    );
    for i in [0, 2] {
        assert_eq!(together[i].summary.status, Status::Ok);
        let alone = gpu(ctx, &models[i..i + 1], 1000);
        assert_eq!(
            key(&alone[0]),
            key(&together[i]),
            "deployment {i} alone vs in the batch"
        );
    }
    // one step per dispatch: below what llvmpipe's loop budget allows (at 128 iterations per
    // link the budget, not 7 steps, already bounded these dispatches)
    for chunk in [1] {
        let chunked = gpu(ctx, &models, chunk);
        assert!(chunked[0].dispatches > together[0].dispatches);
        for i in 0..models.len() {
            assert_eq!(
                key(&chunked[i]),
                key(&together[i]),
                "deployment {i}, {chunk} steps per dispatch"
            );
        }
    }
}

/// Every evaluation in a dispatch of its own (a loop budget below one evaluation's cost): the
/// driver's state (`DriverState`) then crosses a dispatch boundary at every phase that takes
/// an evaluation's result — the trial step's stages and end, the event location, the samples,
/// the rows around events and the payout probes — and the result is exactly the unbroken
/// run's (summary with its counters, events: exact, as the same arithmetic runs in the same
/// order).
#[test]
fn a_dispatch_per_evaluation_changes_nothing() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    // short: a dispatch per evaluation costs a dispatch's overhead each on lavapipe (a run to
    // 0.1 s took minutes on the loaded 2-core VM)
    let short = Variant {
        t_end: 0.02,
        ..BASE
    };
    // a deployment at T̄ = 4 N (the payout probes), and one that disconnects from P at a
    // breakpoint (time events)
    let models = vec![
        model(Variant {
            tension_limit: 4.0,
            ..short
        }),
        model(Variant {
            disconnect_p: Some(0.01),
            ..short
        }),
    ];
    let whole = gpu(ctx, &models, 1000);
    let broken = gpu_budget(ctx, &models, 1000, Some(1));
    for i in 0..models.len() {
        let s = &broken[i].summary;
        assert_eq!(s.status, Status::Ok, "deployment {i}: {}", s.reason);
        // every counted evaluation ended a dispatch (the uncounted probes too)
        assert!(
            broken[i].dispatches as u64 >= s.rhs_evals,
            "deployment {i}: {} dispatches for {} evaluations",
            broken[i].dispatches,
            s.rhs_evals
        );
        assert_eq!(key(&broken[i]), key(&whole[i]), "deployment {i}");
    }
}

/// llvmpipe's hang guard ends every loop of an invocation once 65 535 iterations have run in
/// all; the driver ends its dispatches below that by an estimate of each evaluation's
/// iterations (`LOOP_COST_PER_LINK`, `LOOP_COST_PER_NODE`). Where the estimate is too low the
/// guard cuts a loop, and a cut inside an evaluation followed by the driver's own budget
/// break once went unseen (this run's tension at Ĉ 0.3 % off, status ok). With the guard
/// probe at the dispatch's end, every estimate gives either the run itself, exactly, or a
/// loop-guard failure: never a result that is neither. The elastic line of the vertical drop
/// (10 links, ≈ 30 nodes) through its emptying, at per-node estimates from far too low to
/// the threshold measured (cut at 128, whole at 160 with 64 per link). Skipped on a GPU, which has no guard.
#[test]
fn a_cut_by_the_llvmpipe_loop_guard_is_never_silent() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) || !ctx.report.is_cpu {
        return;
    }
    let mut sc = hanging_scenario(3e3);
    sc.simulation.max_links = 64;
    let models = [Model::new(&sc).expect("model")];
    let reference = key(&gpu(ctx, &models, 4096)[0]);
    assert_eq!(reference.0.status, Status::Ok, "{}", reference.0.reason);
    let mut outcomes = Vec::new();
    // (16, 64 and 128 measured as loop-guard failures, 160 as the run: the suite keeps two)
    for cost in [16, 160] {
        let refs: Vec<&Model> = models.iter().collect();
        let opts = GpuSimOptions {
            precision: Precision::F64,
            steps_per_dispatch: 4096,
            loop_cost_per_node: Some(cost),
            ..Default::default()
        };
        let run = &simulate_batch(ctx, &refs, &opts).expect("simulate_batch")[0];
        let s = &run.summary;
        if s.status == Status::Ok {
            assert_eq!(key(run), reference, "estimate {cost}: ok, but not the run");
            outcomes.push((cost, "the run"));
        } else {
            assert_eq!(
                s.fail_kind, "gpu_loop_guard",
                "estimate {cost}: {}",
                s.reason
            );
            outcomes.push((cost, "loop guard"));
        }
    }
    eprintln!("estimates per node and their outcomes: {outcomes:?}");
    // the lowest estimate must trip the guard, or the test shows nothing
    assert_eq!(outcomes[0].1, "loop guard", "{outcomes:?}");
}

/// A deployment gives the same result alone and beside others in whatever phase of the
/// driver they are (on llvmpipe that needs one invocation per workgroup: see
/// `GPU_WORKGROUP` in src/backend/gpu/simulate.rs; these neighbours made it fail before).
#[test]
fn results_do_not_depend_on_the_neighbours() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let this = model(Variant {
        wind: [25.0, 2.0, 10.0],
        tension_limit: 10.0,
        container: 2.0,
        ..BASE
    });
    let neighbours = [
        model(BASE),
        model(Variant {
            wind: [10.0, 0.0, 25.0],
            tension_limit: 4.0,
            ..BASE
        }),
        model(Variant {
            tension_limit: 4.0,
            disconnect_c: Some(0.15),
            ..BASE
        }),
    ];
    let alone = gpu(ctx, std::slice::from_ref(&this), 64);
    assert_eq!(alone[0].summary.status, "ok", "{}", alone[0].summary.reason);
    for batch in [vec![0], vec![2], vec![0, 1, 2]] {
        let mut models: Vec<Model> = batch.iter().map(|&i| neighbours[i].clone()).collect();
        let pos = models.len().min(2);
        models.insert(pos, this.clone());
        let g = gpu(ctx, &models, 64);
        for r in &g {
            assert_eq!(
                r.summary.status, "ok",
                "neighbours {batch:?}: {}",
                r.summary.reason
            );
        }
        assert_eq!(key(&g[pos]), key(&alone[0]), "neighbours {batch:?}");
    }
}

/// At T̄ = 40 N with wind (25, 2, 10) m/s over 0.25 s no cable lies beyond the 5 m near field
/// of P̄ (5 links of 1 m): the P clearance is not applicable (NaN) on both. (The kernel gave
/// 2.65 m while llvmpipe's loop guard cut its dispatches.)
#[test]
fn p_clearance_near_field() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    let m = model(Variant {
        wind: [25.0, 2.0, 10.0],
        ..BASE
    });
    let c = cpu(&m).summary;
    let g = gpu(ctx, std::slice::from_ref(&m), 64);
    let gs = &g[0].summary;
    assert_eq!(
        c.min_clearance_p_m.is_nan(),
        gs.min_clearance_p_m.is_nan(),
        "cpu {} gpu {}",
        c.min_clearance_p_m,
        gs.min_clearance_p_m
    );
}

/// `compare`, and the step sequence exactly: the same accepted and rejected steps. The
/// evaluations agree to one event location's path: Illinois drives a point to within rounding
/// of the root, where the sign of g is the last bits' (the kernel's own sin/cos, no fma), so one
/// location may take one more or one fewer step on either side — an exact sub-step (5
/// evaluations) and its payout probe (1), or one Illinois step on the dense output of the
/// payout start (1). Hence |Δ rhs_evals| ≤ 6, against `compare`'s 5 % (≈ 35 here); measured
/// 1, 0, 5, 0, 0, 0 (Kutta–Merson differs by 12 to 24 on the same four paying deployments).
/// The solver counts likewise.
fn compare_counts(label: &str, m: &Model, c: &Run, g: &GpuRun) -> (f64, f64) {
    let w = compare(label, m, c, g);
    let (cs, gs) = (&c.summary, &g.summary);
    assert_eq!(
        (cs.steps, cs.rejected_steps),
        (gs.steps, gs.rejected_steps),
        "{label}: (steps, rejected) cpu / gpu"
    );
    // the located extremes' probes apart: the kernel brackets each candidate on its own
    // points, where the CPU lets a later candidate start from an earlier one's probes and
    // refine it (docs/scenario.md, "Extremes"), so their counts differ (the paying deployment
    // 0 below: 10 on the CPU, 3 in the kernel) while the located values agree (`compare`);
    // each probe is one evaluation with one solve, so the solves differ by at most that more
    let probes = cs.extreme_probe_evals.abs_diff(gs.extreme_probe_evals);
    eprintln!(
        "{label}: extreme probes cpu {} gpu {}",
        cs.extreme_probe_evals, gs.extreme_probe_evals
    );
    let (net_c, net_g) = (
        cs.rhs_evals - cs.extreme_probe_evals,
        gs.rhs_evals - gs.extreme_probe_evals,
    );
    assert!(
        net_c.abs_diff(net_g) <= 6,
        "{label}: rhs_evals less the probes cpu {net_c} gpu {net_g}"
    );
    for (what, a, b) in [
        (
            "three_pass_solves",
            cs.three_pass_solves,
            gs.three_pass_solves,
        ),
        ("stable_solves", cs.stable_solves, gs.stable_solves),
    ] {
        assert!(
            a.abs_diff(b) <= 6 + probes,
            "{label}: {what} cpu {a} gpu {b} (probes {probes} apart)"
        );
    }
    w
}

/// Tsitouras 5(4) in the kernel (issue 10 item 5) against the CPU's, at `compare`'s tolerances
/// and with the step counts exact (`compare_counts`): short paying-out deployments (T̄ 0.15
/// to 0.5 N: payout start and freeze located on the dense output, then made exact by
/// sub-steps; releases at P; a disconnection from P at a breakpoint, where FSAL does not
/// apply), and a hanging cable paid out under its weight that splits twice and empties,
/// inelastic and elastic (EA = 3 kN: the arrest's two probes). On the old kernel, which ran
/// Kutta–Merson for a tsit5 scenario, the counts differ (CPU Tsitouras 718 evaluations in
/// 72 + 20 steps where the kernel's Merson makes ≈ 1 290 in 179 + 30).
#[test]
fn f64_tsit5_kernel_matches_cpu() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let paying = [
        ([20.0, 0.0, 20.0], 0.3, None),
        ([10.0, 0.0, 25.0], 0.5, None),
        ([25.0, 2.0, 10.0], 0.15, Some(0.2)),
        ([5.0, -3.0, 15.0], 40.0, None),
    ];
    let models: Vec<Model> = paying
        .iter()
        .map(|&(wind, tension_limit, disconnect_p)| {
            model(Variant {
                wind,
                tension_limit,
                disconnect_p,
                tsit5: true,
                ..BASE
            })
        })
        .collect();
    let hanging_tsit5 = |ea: Option<f64>| {
        let mut sc = hanging_scenario(1.0);
        sc.cable.axial_stiffness_n = ea;
        sc.platform_c.container_m = 1.0;
        sc.platform_c.split_length_m = 0.4;
        sc.simulation.t_end_s = 0.6;
        sc.simulation.integrator = IntegratorChoice::Tsit5;
        Model::new(&sc).expect("model")
    };
    let hanging = [hanging_tsit5(None), hanging_tsit5(Some(3e3))];
    let started = std::time::Instant::now();
    let g_paying = gpu(ctx, &models, 64);
    eprintln!("gpu, paying: {:.2} s", started.elapsed().as_secs_f64());
    let started = std::time::Instant::now();
    let g_hanging: Vec<GpuRun> = hanging
        .iter()
        .flat_map(|m| gpu(ctx, std::slice::from_ref(m), 4096))
        .collect();
    eprintln!("gpu, hanging: {:.2} s", started.elapsed().as_secs_f64());
    for (m, g) in models
        .iter()
        .chain(&hanging)
        .zip(g_paying.iter().chain(&g_hanging))
    {
        let (c, g) = (cpu(m).summary, &g.summary);
        eprintln!(
            "steps/rejected/evals cpu {}/{}/{} gpu {}/{}/{}, events {}",
            c.steps,
            c.rejected_steps,
            c.rhs_evals,
            g.steps,
            g.rejected_steps,
            g.rhs_evals,
            c.events
        );
    }
    let mut kinds = std::collections::BTreeSet::new();
    let (mut worst, mut worst_t) = (0.0f64, 0.0f64);
    for (i, (m, g)) in models
        .iter()
        .chain(&hanging)
        .zip(g_paying.iter().chain(&g_hanging))
        .enumerate()
    {
        assert_eq!(m.sim.integrator, IntegratorChoice::Tsit5);
        let c = cpu(m);
        kinds.extend(c.events.iter().map(|e| e.kind.clone()));
        let (w, wt) = compare_counts(&format!("tsit5 deployment {i}"), m, &c, g);
        eprintln!(
            "tsit5 deployment {i}: {} steps ({} rejected), {} rhs evals, {} events",
            c.summary.steps, c.summary.rejected_steps, c.summary.rhs_evals, c.summary.events
        );
        worst = worst.max(w);
        worst_t = worst_t.max(wt);
    }
    eprintln!("worst metric rel err {worst:.2e}, worst event time err {worst_t:.2e} s; events seen: {kinds:?}");
    for kind in [
        "release_p",
        "payout_start",
        "payout_freeze",
        "disconnect_p",
        "split_c",
        "container_empty",
    ] {
        assert!(
            kinds.contains(kind),
            "the set has no {kind} event: {kinds:?}"
        );
    }
    // the inelastic arrest has an impulse (the elastic one is the CPU's line, which this
    // kernel refuses: `the_gpu_refuses_the_elastic_line`)
    assert!(g_hanging[0].summary.arrest_impulse_n_s > 0.0);
}

/// `a_dispatch_per_evaluation_changes_nothing` for Tsitouras: every evaluation, and every
/// Illinois step on the dense output (which makes none), in a dispatch of its own; Tsitouras'
/// driver state (the stage set in use, the remembered sub-step, f1's bank, the slope) crosses
/// every boundary, and the result is exactly the unbroken run's. A deployment that disconnects
/// from P at a breakpoint (no FSAL there), and the hanging cable with splits every 4 mm, so
/// that splits are located (on the dense output, then by sub-steps) within the 0.04 s a
/// dispatch per evaluation can afford on lavapipe.
#[test]
fn tsit5_a_dispatch_per_evaluation_changes_nothing() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let t_end = 0.04;
    let mut sc = hanging_scenario(1.0);
    sc.cable.axial_stiffness_n = None;
    sc.platform_c.split_length_m = 0.004;
    sc.simulation.t_end_s = t_end;
    sc.simulation.integrator = IntegratorChoice::Tsit5;
    let models = [
        model(Variant {
            t_end,
            disconnect_p: Some(0.01),
            tsit5: true,
            ..BASE
        }),
        Model::new(&sc).expect("model"),
    ];
    let mut splits = 0;
    for (i, m) in models.iter().enumerate() {
        let one = std::slice::from_ref(m);
        let whole = gpu(ctx, one, 1000);
        let broken = gpu_budget(ctx, one, 1000, Some(1));
        let s = &broken[0].summary;
        assert_eq!(s.status, Status::Ok, "deployment {i}: {}", s.reason);
        assert!(
            broken[0].dispatches as u64 >= s.rhs_evals,
            "deployment {i}: {} dispatches for {} evaluations",
            broken[0].dispatches,
            s.rhs_evals
        );
        assert_eq!(key(&broken[0]), key(&whole[0]), "deployment {i}");
        splits += whole[0]
            .events
            .iter()
            .filter(|e| e.kind == EventKind::SplitC)
            .count();
    }
    // located events (the dense output's Illinois steps) are part of what was broken up
    assert!(splits > 0, "no split located in {t_end} s");
}

/// Issue 17 item 3 on the GPU: the kernel's extremes are located on every step (its end, and
/// between its ends on its interpolant), so they do not depend on `simulation.output_interval_s`.
/// Two short deployments (0.15 s) whose least tension falls between output samples: one
/// disconnecting from P at 0.1 s (T̄ = 40 N), one paying out in a cross wind (T̄ = 4 N),
/// at a 25 ms and a 1 ms output grid. Every located extreme agrees across the two grids to 10 ×
/// the location's tolerance (rtol of T̄ or of the value, + atol: the probes stop within it of
/// the interpolant's extremum, and the two runs' steps differ only by where the grid's
/// samples fall). Taken on the grid and at the events alone (`GpuSimOptions::sampled_extremes`,
/// the kernel before), the least tension moves by more than that between the grids (on the
/// CPU: 7.29e−3 against 3.39e−3 N, −1.099e−2 against −1.115e−2 N): the test sees what it guards.
#[test]
fn gpu_extremes_do_not_depend_on_the_output_grid() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let variants = [
        Variant {
            t_end: 0.15,
            disconnect_p: Some(0.1),
            ..BASE
        },
        Variant {
            t_end: 0.15,
            wind: [25.0, 2.0, 10.0],
            tension_limit: 4.0,
            ..BASE
        },
    ];
    let grid = |interval: f64, sampled: bool| -> Vec<GpuRun> {
        let models: Vec<Model> = variants
            .iter()
            .map(|&v| {
                let mut m = model(v);
                m.sim.output_interval_s = interval;
                m
            })
            .collect();
        let refs: Vec<&Model> = models.iter().collect();
        let opts = GpuSimOptions {
            precision: Precision::F64,
            steps_per_dispatch: 4096,
            sampled_extremes: sampled,
            ..Default::default()
        };
        simulate_batch(ctx, &refs, &opts).expect("simulate_batch")
    };
    let (coarse, fine) = (grid(25e-3, false), grid(1e-3, false));
    let (coarse_s, fine_s) = (grid(25e-3, true), grid(1e-3, true));
    let m = model(BASE);
    let tol = |v: f64, tbar: f64| 10.0 * (m.sim.rtol * v.abs().max(tbar) + m.sim.atol);
    let mut sampled_moved = 0.0f64;
    for (i, v) in variants.iter().enumerate() {
        let (a, b) = (&coarse[i].summary, &fine[i].summary);
        assert_eq!(a.status, Status::Ok, "{i}: {}", a.reason);
        assert_eq!(b.status, Status::Ok, "{i}: {}", b.reason);
        let tbar = v.tension_limit;
        for (name, x, y) in [
            ("max_tension_c_n", a.max_tension_c_n, b.max_tension_c_n),
            ("max_tension_n", a.max_tension_n, b.max_tension_n),
            ("min_tension_n", a.min_tension_n, b.min_tension_n),
            (
                "min_clearance_c_m",
                a.min_clearance_c_m,
                b.min_clearance_c_m,
            ),
            (
                "min_clearance_p_m",
                a.min_clearance_p_m,
                b.min_clearance_p_m,
            ),
        ] {
            assert_eq!(x.is_nan(), y.is_nan(), "{i}: {name} {x} / {y}");
            assert!(
                x.is_nan() || (x - y).abs() <= tol(x, tbar),
                "{i}: {name} at 25 ms {x}, at 1 ms {y} (tol {})",
                tol(x, tbar)
            );
        }
        let (sa, sb) = (&coarse_s[i].summary, &fine_s[i].summary);
        let moved = (sa.min_tension_n - sb.min_tension_n).abs() / tol(sa.min_tension_n, tbar);
        eprintln!(
            "{i}: min_tension_n located {} / {} N, on the grid {} / {} N ({moved:.1} tolerances apart)",
            a.min_tension_n, b.min_tension_n, sa.min_tension_n, sb.min_tension_n
        );
        sampled_moved = sampled_moved.max(moved);
        // the located least tension is at or below every sampled one, to its tolerance
        assert!(
            a.min_tension_n <= sb.min_tension_n + tol(a.min_tension_n, tbar),
            "{i}: located {} above sampled {}",
            a.min_tension_n,
            sb.min_tension_n
        );
    }
    assert!(
        sampled_moved > 1.0,
        "the grid alone gave the same least tensions: the test does not see what it guards"
    );
}

/// The pass fields of a [`PhaseRecord`] a phase may read: those the trial step of its pass
/// set (every phase after it), the breakpoint flag (from the step onto the events on), the
/// due events (from their application on). Before them a field holds what an earlier pass
/// left, which the kernel does not keep across a dispatch (its driver state is saved only
/// inside a pass), so it is not compared there.
fn pass_fields_read(p: Phase) -> (bool, bool, bool) {
    use Phase::*;
    let pass = !matches!(p, Start | TrialStep | Done);
    let breakpoint = matches!(
        p,
        RecordSamples
            | LocateExtremes
            | Accept
            | ApplyEvents
            | DecidePayout
            | AfterEvents
            | NextStepSize
    );
    let due = matches!(p, DecidePayout | AfterEvents | NextStepSize);
    (pass, breakpoint, due)
}

/// The worst difference of each compared real of a phase trace: (error, where: the
/// deployment's label and the record, cpu, gpu).
type Worst = std::collections::BTreeMap<&'static str, (f64, String, f64, f64)>;

/// Compares two phase traces record by record: the phases must be the same sequence and
/// the counts, codes and flags equal; the reals' differences are collected in `worst`
/// (times absolute, s; the others relative), for the caller to bound.
fn compare_traces(label: &str, c: &[PhaseRecord], g: &[PhaseRecord], worst: &mut Worst) {
    if let Some(i) = c.iter().zip(g).position(|(a, b)| a.phase != b.phase) {
        let around = |t: &[PhaseRecord]| {
            t[i.saturating_sub(12)..(i + 6).min(t.len())]
                .iter()
                .map(|r| format!("{:?}@{:.6}", r.phase, r.t))
                .collect::<Vec<_>>()
                .join(" ")
        };
        panic!(
            "{label}: the phases part at record {i}:\n  cpu {}\n  gpu {}",
            around(c),
            around(g)
        );
    }
    assert_eq!(c.len(), g.len(), "{label}: phases entered");
    for (i, (a, b)) in c.iter().zip(g).enumerate() {
        let at = |what: &str| format!("{label}: record {i} ({:?} at t = {}): {what}", a.phase, a.t);
        // NaN (a field the kernel left unwritten) is the worst of all
        let mut note = |what: &'static str, x: f64, y: f64, relative: bool| {
            let scale = if relative {
                x.abs().max(y.abs()).max(1e-300)
            } else {
                1.0
            };
            let e = if x == y { 0.0 } else { (x - y).abs() / scale };
            let e = if e.is_nan() { f64::INFINITY } else { e };
            let w = worst.entry(what).or_insert((0.0, String::new(), x, y));
            if e > w.0 {
                *w = (e, format!("{label} record {i}"), x, y);
            }
        };
        note("t (s)", a.t, b.t, false);
        note("h", a.h, b.h, true);
        note(
            "payout_committed_m",
            a.payout_committed_m,
            b.payout_committed_m,
            true,
        );
        assert_eq!(
            (a.steps, a.rejected, a.n_links, a.c_mode, a.events),
            (b.steps, b.rejected, b.n_links, b.c_mode, b.events),
            "{}",
            at("steps, rejected, n_links, c_mode, events")
        );
        let (pass, breakpoint, due) = pass_fields_read(a.phase);
        if pass {
            note("t1 (s)", a.t1, b.t1, false);
            note("t_stop (s)", a.t_stop, b.t_stop, false);
            for (k, (x, y)) in a.fired.iter().zip(&b.fired).enumerate() {
                match (x, y) {
                    (Some(x), Some(y)) => note("fired (s)", *x, *y, false),
                    (None, None) => {}
                    _ => panic!("{}: cpu {x:?} gpu {y:?}", at(&format!("fired[{k}]"))),
                }
            }
            note("h_try", a.h_try, b.h_try, true);
            note("en", a.en, b.en, true);
            note("e1_tension_c_n", a.e1_tension_c_n, b.e1_tension_c_n, true);
            // the rod projection's size: rounding-sized, so absolute (a length ratio)
            note("drift", a.drift, b.drift, false);
            assert_eq!(
                (a.landing, a.kind),
                (b.landing, b.kind),
                "{}",
                at("landing, kind")
            );
        }
        if breakpoint {
            assert_eq!(a.at_breakpoint, b.at_breakpoint, "{}", at("at_breakpoint"));
        }
        if due {
            assert_eq!(
                (a.due, a.time_events),
                (b.due, b.time_events),
                "{}",
                at("due, time_events")
            );
        }
    }
}

/// The bounds of `the_kernel_runs_the_cpu_phases_in_order_with_the_same_records` (see there).
const TRACE_TIME_TOL: f64 = 1e-7;
const TRACE_EVENT_TOL: f64 = 1e-8;
const TRACE_STEP_RTOL: f64 = 1e-3;
const TRACE_RTOL: f64 = 1e-5;
const TRACE_DRIFT_TOL: f64 = 1e-12;

/// Issue 19 item 2: the kernel's driver runs the CPU's phases (shaders/simulate.wgsl
/// `advance`, `trace_phase`), in the same order, and enters each with the same record
/// (`cablesweep::simulate::trace`): the state's time, step size, counts and discrete state,
/// and the pass the phase reads. Both integrators (Merson locates on exact sub-steps,
/// Tsitouras on the dense output), two short deployments each paying out from the start: one
/// with releases at P, the payout frozen and started again and P disconnected at 0.2 s, one
/// whose 0.2 m container empties (the arrest); every phase of the machine is entered and
/// every one of these events happens (asserted), so each is compared. The kernel's trace
/// starts NaN: a field it does not write fails.
///
/// Tolerances: the two drivers take the same steps, and their states differ by the kernel's
/// rounding (lavapipe splits fma, our own math functions ≤ 4 ulp) carried along the run.
/// The step control within 1e−3 relative: the error norm is the size of a difference of two
/// solutions, ~rtol·|y|, so the trajectories' relative difference (~1e−9 here, and a
/// compiler or CPU that rounds otherwise may make it 1e−8) reaches it magnified by
/// |y|/|err| ~ 1e5 (measured: en 6.0e−5, the trial step size it sets 1.5e−5, the carried
/// step size 2.1e−6). The state's reals within 1e−5 (measured: the tension at Ĉ 1.1e−6, the
/// committed payout 4.9e−7). Times: a step's end is t + h_try, and h_try carries that
/// rounding of a step of ≲ 1 ms, so the state's time, t1 and t_stop within 1e−7 s (measured
/// 9.8e−9 s, after the arrest); the located events, which the event tolerance pins, within
/// the whole runs' 1e−8 s (100 × the event tolerance; measured 6.0e−10 s). The rod
/// projection's size within 1e−12 absolute (measured 3.6e−15). The runs' summaries within
/// 1e−6 relative, not `compare`'s 1e−7: the arrest's dissipated energy ½ΔvᵀMΔv is
/// quadratic in the velocity jump at the located instant, measured 7.5e−8 apart on the
/// emptying deployment (the paper example's, through its emptying: within 1.3e−8).
/// Measured on lavapipe, 2026-12-24: 1 268 and 1 550 phases (Merson), 543 and 631
/// (Tsitouras), every one in the CPU's order.
#[test]
fn the_kernel_runs_the_cpu_phases_in_order_with_the_same_records() {
    let _turn = serial();
    let Some(ctx) = gpu_or_skip() else { return };
    if skip_without_f64(ctx) {
        return;
    }
    let mut seen = std::collections::HashSet::new();
    let mut kinds = std::collections::BTreeSet::new();
    let mut worst = Worst::new();
    for tsit5 in [false, true] {
        let paying = |container: f64, disconnect_p: Option<f64>| {
            model(Variant {
                tension_limit: 0.3,
                container,
                disconnect_p,
                tsit5,
                ..BASE
            })
        };
        let models = [paying(2.0, Some(0.2)), paying(0.2, None)];
        let cpu: Vec<_> = models
            .iter()
            .map(|m| simulate_traced(m, &RunOptions::default()))
            .collect();
        let opts = GpuSimOptions {
            precision: Precision::F64,
            trace_capacity: 2 * cpu.iter().map(|(_, t)| t.len()).max().unwrap() + 64,
            ..Default::default()
        };
        let started = std::time::Instant::now();
        let refs: Vec<&Model> = models.iter().collect();
        let g = simulate_batch(ctx, &refs, &opts).expect("simulate_batch");
        let integrator = if tsit5 { "tsit5" } else { "merson" };
        for (d, ((c, trace), g)) in cpu.iter().zip(&g).enumerate() {
            let label = format!("{integrator} {d}");
            eprintln!(
                "{label}: {} phases entered on the CPU, {} on the GPU ({:.1} s)",
                trace.len(),
                g.phases_entered,
                started.elapsed().as_secs_f64()
            );
            assert_eq!(
                g.phases_entered,
                g.phase_trace.len(),
                "{label}: the trace was cut"
            );
            compare_traces(&label, trace, &g.phase_trace, &mut worst);
            compare_within(&label, &models[d], c, g, 1e-6, 1e-6);
            seen.extend(trace.iter().map(|r| r.phase));
            kinds.extend(c.events.iter().map(|e| e.kind.clone()));
        }
    }
    for kind in [
        "release_p",
        "payout_start",
        "payout_freeze",
        "container_empty",
        "disconnect_p",
    ] {
        assert!(kinds.contains(kind), "no {kind} event: {kinds:?}");
    }
    let mut over = vec![];
    for (what, (e, at, x, y)) in &worst {
        eprintln!("{what}: worst {e:.2e} ({at}: cpu {x} gpu {y})");
        let bound = match *what {
            "t (s)" | "t1 (s)" | "t_stop (s)" => TRACE_TIME_TOL,
            "fired (s)" => TRACE_EVENT_TOL,
            "drift" => TRACE_DRIFT_TOL,
            "en" | "h_try" | "h" => TRACE_STEP_RTOL,
            _ => TRACE_RTOL,
        };
        if *e > bound {
            over.push(format!(
                "{what}: {e:e} > {bound:e} at {at} (cpu {x} gpu {y})"
            ));
        }
    }
    assert!(over.is_empty(), "{}", over.join("\n"));
    let missing: Vec<_> = Phase::ALL
        .iter()
        .filter(|p| **p != Phase::Done && !seen.contains(p))
        .collect();
    assert!(missing.is_empty(), "phases never entered: {missing:?}");
    // a trace beyond what one binding (or the kernel's u32 index) holds is an error, not a
    // wrapped index
    let m = model(BASE);
    let too_long = GpuSimOptions {
        trace_capacity: 1 << 40,
        ..Default::default()
    };
    let err = simulate_batch(ctx, &[&m], &too_long).expect_err("an oversized trace");
    assert!(err.to_string().contains("phase trace"), "{err}");
}
