//! One right-hand-side evaluation vs the number of links (the cost must grow linearly), the
//! three-pass vs the stable path, new vs old formulas, AVX2 vs portable, and the dense Lagrange-multiplier oracle vs the three-pass
//! at the paper's 172 links.

use cablesweep::dynamics::stable::{solve_stable, Tridiagonal};
use cablesweep::dynamics::{evaluate, Base, ChainProblem, ChainSolution, Tip, Workspace};
use cablesweep::scenario::{parse_override_value, SolverChoice};
use cablesweep::simd::{force_path, Path};
use cablesweep::state::State;
use cablesweep::trajectory::Vec3;
use cablesweep::{Model, Scenario};
use chain_solve::solve_three_pass_with;
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use reference_rhs::evaluate_reference;

// The engine's solvers on an AoS problem and the pre-rewrite right-hand side, test fixtures
// (tests/common/).
#[path = "../tests/common/chain_solve.rs"]
mod chain_solve;
#[allow(dead_code)]
#[path = "../tests/common/reference_rhs.rs"]
mod reference_rhs;

#[path = "../tests/oracle/mod.rs"]
mod oracle;

/// A gently sagging cable of n 1-m links hanging from a fixed Ĉ, free tip, with wind.
fn cable_model(n: usize) -> (Model, State) {
    let points: Vec<String> = (0..=n)
        .map(|k| {
            let x = k as f64;
            format!("[{x}, {}, {}]", -0.002 * x * x, 0.001 * x)
        })
        .collect();
    let toml = format!(
        "{}\n[initial_cable]\nkind = \"polyline\"\npoints_m = [{}]\n",
        cablesweep::scenario::PAPER_EXAMPLE_TOML.replace(
            "[initial_cable]\nkind = \"single_link\"\nlength_m = 1.0\n",
            ""
        ),
        points.join(", ")
    );
    let overrides = [
        (
            "platform_c.path",
            "{ kind = \"fixed\", point_m = [0.0, 0.0, 0.0] }",
        ),
        ("tip", "{ condition = \"free\" }"),
        ("simulation.max_links", "1024"),
    ]
    .map(|(k, v)| (k.to_string(), parse_override_value(v)));
    let sc = Scenario::from_toml_with_overrides(&toml, &overrides).expect("bench scenario");
    let model = Model::new(&sc).expect("bench model");
    let state = State::initial(&model);
    (model, state)
}

/// `rhs_eval`: the evaluation per N (throughput in links), on the path the CPU selects (AVX2
/// where present), the portable path forced, and the old formulas (`common::reference_rhs`,
/// compiled into the same binary), side by side.
fn rhs_vs_links(c: &mut Criterion) {
    let mut g = c.benchmark_group("rhs_eval");
    g.warm_up_time(std::time::Duration::from_millis(800));
    g.measurement_time(std::time::Duration::from_secs(2));
    for &n in &[64usize, 128, 193, 256, 512] {
        let (model, state) = cable_model(n);
        let mut ws = Workspace::default();
        let mut tri = Default::default();
        let mut dy = vec![0.0; state.y.len()];
        g.throughput(Throughput::Elements(n as u64));
        for (name, solver) in [
            ("three_pass", SolverChoice::ThreePass),
            ("stable", SolverChoice::Stable),
            ("auto", SolverChoice::Auto),
        ] {
            for (variant, path) in [("", Path::Avx2), ("_portable", Path::Portable)] {
                if variant == "_portable" && solver == SolverChoice::Auto {
                    continue;
                }
                let label = format!("{name}{variant}");
                g.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                    force_path(path);
                    b.iter(|| {
                        evaluate(
                            &model,
                            &state.modes,
                            0.0,
                            &state.y,
                            &mut dy,
                            &mut ws,
                            solver,
                        )
                        .unwrap()
                    })
                });
            }
            if solver == SolverChoice::Auto {
                continue;
            }
            g.bench_with_input(BenchmarkId::new(format!("{name}_old"), n), &n, |b, _| {
                b.iter(|| {
                    evaluate_reference(
                        &model, &state, 0.0, &state.y, &mut dy, &mut ws, &mut tri, solver,
                    )
                    .unwrap()
                })
            });
        }
    }
    g.finish();
}

fn dense_vs_three_pass(c: &mut Criterion) {
    let n = 172;
    let u: Vec<Vec3> = oracle::arc_directions(n, 2.0, [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
        .into_iter()
        .map(Vec3::from)
        .collect();
    let mass = vec![2.8e-4; n];
    let force: Vec<Vec3> = (0..n)
        .map(|k| Vec3::new(0.01, -0.0027, 0.003 * (k % 3) as f64))
        .collect();
    let rod = vec![-0.1; n];
    let p = ChainProblem {
        u: &u,
        mass: &mass,
        force: &force,
        rod: &rod,
        base_accel: Vec3::zeros(),
        base: Base::TensionUnknown,
        tip: Tip::Free,
    };
    let op = oracle::OProblem {
        u: u.iter().map(|v| [v.x, v.y, v.z]).collect(),
        mass: mass.clone(),
        force: force.iter().map(|v| [v.x, v.y, v.z]).collect(),
        rod: rod.clone(),
        base_accel: [0.0; 3],
        base: oracle::OBase::TensionUnknown,
        tip: oracle::OTip::Free,
    };
    let mut g = c.benchmark_group("constraint_solve_172_links");
    let mut sol = ChainSolution::default();
    let mut tri = Tridiagonal::default();
    g.bench_function("three_pass", |b| {
        b.iter(|| solve_three_pass_with(&p, &mut tri, &mut sol).unwrap())
    });
    g.bench_function("stable", |b| {
        b.iter(|| solve_stable(&p, &mut tri, &mut sol).unwrap())
    });
    g.sample_size(10);
    g.bench_function("dense_kkt_lu", |b| {
        b.iter(|| {
            let (a, rhs) = oracle::assemble(&op);
            a.lu().solve(&rhs).unwrap()
        })
    });
    g.finish();
}

/// `integrator_193_links`: the integrator's own work of one Tsitouras step at the paper's 193
/// links (stages 2–6, the solution, k7's error estimate, the error norm; the right-hand side
/// does nothing), on each path. Per link-evaluation: the time / (6 ×
/// 193) (six evaluations a step: five stages and the FSAL k7).
fn integrator_work(c: &mut Criterion) {
    use cablesweep::integrate::{error_norm, tsit5_finish, tsit5_stages, Tsit5Stages};
    let (_, state) = cable_model(193);
    let n = state.y.len();
    // a right-hand side that leaves its output as it was: what is timed is the integrator's
    let mut f = |_t: f64, _y: &[f64], _dy: &mut [f64]| -> Result<(), ()> { Ok(()) };
    let mut g = c.benchmark_group("integrator_193_links");
    g.throughput(Throughput::Elements(6 * 193));
    for (label, path) in [
        ("tsit5_step", Path::Avx2),
        ("tsit5_step_portable", Path::Portable),
    ] {
        let mut s = Tsit5Stages::default();
        s.k[0] = state.y.iter().map(|v| 1e-3 * v).collect();
        let (mut y1, mut err) = (vec![0.0; n], vec![0.0; n]);
        g.bench_function(label, |b| {
            force_path(path);
            b.iter(|| {
                tsit5_stages(&mut f, 0.0, &state.y, 1e-3, &mut y1, &mut s).unwrap();
                tsit5_finish(&mut f, &y1, &mut err, &mut s).unwrap();
                error_norm(&err, &state.y, &y1, 1e-6, 1e-8)
            })
        });
    }
    g.finish();
}

criterion_group!(benches, rhs_vs_links, dense_vs_three_pass, integrator_work);
criterion_main!(benches);
