//! The engine's constraint-force solvers (stable tridiagonal path, three-pass, automatic choice)
//! against the dense maximal-coordinate oracle of `tests/oracle`.
//!
//! Tolerances. The oracle solves a well-scaled (4N+k)² system by full-pivot LU (by Gaussian
//! elimination with partial pivoting above 300 unknowns, tests/oracle) with one step of
//! refinement: its own error is ~1e-14 relative (checked below by plugging its answer into the
//! equations written directly from the physics, and on two analytic chains). The stable path is
//! a Thomas elimination of a weakly diagonally dominant tridiagonal system, whose error bound is
//! ~N·eps·κ with κ ≲ N² for these chains: ≤ 1e-11 for N ≤ 50. 1e-9 leaves two decades of
//! margin for that yet is ~10⁶ below any formula slip (a wrong sign or a dropped term changes
//! the answer at O(1)). The three-pass is one forward sweep affine in the base unknown τ
//! (three_pass.rs: value p and sensitivity q side by side, τ from D_p + τ D_q = 0, T = p + τq),
//! whose rounding is the digits that cancel in p + τq, growing roughly like N·eps·e^Θ: for
//! Θ ≤ 5 and N ≤ 172 that is ≤ 172 · 2.2e-16 · 150 ≈ 6e-12 ≪ 1e-9. (Before 62bb367 the
//! secant of the paper's two trial passes extrapolated from guesses off the answer's scale and
//! lost up to 4 digits; since ee2e959 there are no guesses and no secant.)

// index loops over links read like the equations
#![allow(clippy::needless_range_loop)]

#[path = "common/chain_solve.rs"]
mod chain_solve;
mod oracle;

use cablesweep::dynamics::chain::{Base, ChainProblem, ChainSolution, SolverUsed, Tip};
use cablesweep::dynamics::stable::{solve_stable, Tridiagonal};
use cablesweep::scenario::SolverChoice;
use cablesweep::trajectory::Vec3;
use chain_solve::{solve, solve_three_pass};
use oracle::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const TOL: f64 = 1e-9;

fn v3(a: V3) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}
fn arr(v: &Vec3) -> V3 {
    [v.x, v.y, v.z]
}

/// Owned engine inputs for an oracle problem (ChainProblem borrows slices).
struct EngineData {
    u: Vec<Vec3>,
    force: Vec<Vec3>,
    base: Base,
    tip: Tip,
}

fn engine_data(p: &OProblem) -> EngineData {
    let base = match p.base {
        OBase::TensionUnknown => Base::TensionUnknown,
        OBase::Growing { tension } => Base::Growing { tension },
    };
    let tip = match p.tip {
        OTip::Track { normals, b } => Tip::Track {
            nt: v3(cross(normals[0], normals[1])),
            np1: v3(normals[0]),
            np2: v3(normals[1]),
            b1: b[0],
            b2: b[1],
        },
        OTip::Prescribed { accel } => Tip::Prescribed { accel: v3(accel) },
        OTip::Free => Tip::Free,
    };
    EngineData {
        u: p.u.iter().map(|&a| v3(a)).collect(),
        force: p.force.iter().map(|&a| v3(a)).collect(),
        base,
        tip,
    }
}

fn problem<'a>(p: &'a OProblem, d: &'a EngineData) -> ChainProblem<'a> {
    ChainProblem {
        u: &d.u,
        mass: &p.mass,
        force: &d.force,
        rod: &p.rod,
        base_accel: v3(p.base_accel),
        base: d.base,
        tip: d.tip,
    }
}

fn diff(oracle: &OSolution, s: &ChainSolution) -> f64 {
    let accel: Vec<V3> = s.accel.iter().map(arr).collect();
    rel_diff(oracle, &s.tension, &accel, arr(&s.tip_force), s.lddot)
}

enum Which {
    Stable,
    ThreePass,
}

/// Solves with the engine; Err(msg) on a solver failure.
fn engine(p: &OProblem, which: Which) -> Result<ChainSolution, String> {
    let d = engine_data(p);
    let cp = problem(p, &d);
    let mut sol = ChainSolution::default();
    match which {
        Which::Stable => solve_stable(&cp, &mut Tridiagonal::default(), &mut sol),
        Which::ThreePass => solve_three_pass(&cp, &mut sol),
    }
    .map_err(|e| e.to_string())?;
    Ok(sol)
}

const TIP_NAMES: [&str; 3] = ["track", "prescribed", "free"];

/// N = 1 with a prescribed tip and unknown T_0 is indeterminate (T_0 and F·u trade off): skip.
fn determinate(n: usize, base: OBase, tip: usize) -> bool {
    !(n == 1 && tip == 1 && base == OBase::TensionUnknown)
}

fn random_base(rng: &mut ChaCha8Rng, growing: bool) -> OBase {
    if growing {
        OBase::Growing {
            tension: rng.gen_range(0.0..5.0),
        }
    } else {
        OBase::TensionUnknown
    }
}

// ------------------------------------------------------------------ the oracle itself

/// A vertical chain hanging at rest from a fixed base with a free tip: a = 0, T_n = g Σ_{k≥n} m_k.
/// A horizontal chain at rest with a free tip: it falls freely, a = g, T = 0. Both by hand.
#[test]
fn oracle_matches_analytic_chains() {
    let g = 9.81;
    let mass = vec![1e-3, 2e-3, 5e-4, 1.5e-3];
    let n = mass.len();
    let force: Vec<V3> = mass.iter().map(|m| [0.0, -m * g, 0.0]).collect();
    let hanging = OProblem {
        u: vec![[0.0, -1.0, 0.0]; n],
        mass: mass.clone(),
        force: force.clone(),
        rod: vec![0.0; n],
        base_accel: [0.0; 3],
        base: OBase::TensionUnknown,
        tip: OTip::Free,
    };
    let s = solve_dense(&hanging);
    for j in 0..n {
        let expect = g * mass[j..].iter().sum::<f64>();
        // rounding only: a handful of flops on O(1)-scaled numbers, 1e-13 relative
        assert!(
            (s.tension[j] - expect).abs() <= 1e-13 * expect,
            "T_{j} {} vs {expect}",
            s.tension[j]
        );
        assert!(norm(s.accel[j]) <= 1e-13 * g);
    }
    let horizontal = OProblem {
        u: vec![[1.0, 0.0, 0.0]; n],
        ..hanging
    };
    let s = solve_dense(&horizontal);
    for j in 0..n {
        assert!(s.tension[j].abs() <= 1e-13 * g * mass.iter().sum::<f64>());
        assert!(norm(sub(s.accel[j], [0.0, -g, 0.0])) <= 1e-13 * g);
    }
}

/// The oracle's answers satisfy the equations as written directly from the physics.
#[test]
fn oracle_satisfies_the_equations() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for case in 0..120 {
        let n = 1 + case % 30;
        let tip = case % 3;
        let base = random_base(&mut rng, case % 2 == 1);
        if !determinate(n, base, tip) {
            continue;
        }
        let shape = if case % 4 < 2 {
            Shape::Smooth
        } else {
            Shape::Folded
        };
        let p = random_problem(&mut rng, n, shape, 0.3, base, tip);
        let s = solve_dense(&p);
        let r = equation_residual(&p, &s);
        // a backward-stable solve of an O(1)-scaled system: residual ~ dim·eps ≈ 1e-14
        assert!(r <= 1e-12, "case {case}: oracle residual {r:e}");
    }
}

/// The sparse elimination used for the long arcs agrees with nalgebra's full-pivot LU.
#[test]
fn oracle_sparse_elimination_matches_full_pivot_lu() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for case in 0..30 {
        let n = 10 + case;
        let base = random_base(&mut rng, case % 2 == 0);
        let p = random_problem(&mut rng, n, Shape::Folded, 0.0, base, case % 3);
        let (a, b) = assemble(&p);
        let x1 = a.clone().full_piv_lu().solve(&b).unwrap();
        let x2 = sparse_gauss_refined(&a, &b);
        // two backward-stable solves of a well-scaled system: ~κ·eps ≲ 1e-12 of max|x|
        let e = (&x1 - &x2).amax() / x1.amax();
        assert!(e <= 1e-11, "case {case}: {e:e}");
    }
}

// ------------------------------------------------------------------ the stable path

#[test]
fn stable_matches_oracle_on_random_chains() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261213);
    let mut worst: f64 = 0.0;
    let mut count = 0;
    for case in 0..600 {
        let n = match case % 5 {
            0 => 1,
            1 => rng.gen_range(2..6),
            _ => rng.gen_range(1..=50),
        };
        let tip = case % 3;
        let growing = (case / 3) % 2 == 1;
        let base = random_base(&mut rng, growing);
        if !determinate(n, base, tip) {
            continue;
        }
        let shape = if (case / 6) % 2 == 0 {
            Shape::Smooth
        } else {
            Shape::Folded
        };
        let p = random_problem(&mut rng, n, shape, 0.3, base, tip);
        let o = solve_dense(&p);
        let s = engine(&p, Which::Stable).unwrap_or_else(|e| panic!("case {case}: {e}"));
        let e = diff(&o, &s);
        assert!(
            e <= TOL,
            "case {case}: N={n} tip={} base={base:?} shape={shape:?}: stable vs oracle {e:e}",
            TIP_NAMES[tip]
        );
        worst = worst.max(e);
        count += 1;
    }
    eprintln!("stable vs oracle: {count} random chains, worst relative difference {worst:.2e}");
}

/// The cases the brief singles out: one growing link that is also the tip, for each tip.
#[test]
fn single_growing_link_that_is_the_tip() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for case in 0..60 {
        let tip = case % 3;
        let base = random_base(&mut rng, true);
        let p = random_problem(&mut rng, 1, Shape::Smooth, 0.0, base, tip);
        let o = solve_dense(&p);
        for (name, which) in [("stable", Which::Stable), ("three-pass", Which::ThreePass)] {
            let s = engine(&p, which).unwrap_or_else(|e| panic!("case {case} {name}: {e}"));
            let e = diff(&o, &s);
            assert!(e <= TOL, "case {case} tip={} {name}: {e:e}", TIP_NAMES[tip]);
        }
    }
}

// ------------------------------------------------------------------ the three-pass

/// Random smooth chains with Θ ≤ 5 rad; returns (worst error, Θ at the worst, count).
fn three_pass_small_turning(seed: u64, growing: bool) -> (f64, f64, usize) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut worst, mut worst_theta, mut count): (f64, f64, usize) = (0.0, 0.0, 0);
    let mut skipped = 0;
    for case in 0..400 {
        let n = if case % 5 == 0 {
            1
        } else {
            rng.gen_range(1..=50)
        };
        let tip = case % 3;
        let base = random_base(&mut rng, growing);
        if !determinate(n, base, tip) {
            continue;
        }
        // kinks sized so that Θ spans 0 … ~5 rad
        let max_kink = rng.gen_range(0.0..10.0) / n.max(2) as f64;
        let p = random_problem(&mut rng, n, Shape::Smooth, max_kink, base, tip);
        // chosen by the problem's own turning, not by what the engine reports (issue 19 item 7)
        let theta = turning_of(&p);
        if theta > 5.0 {
            continue;
        }
        let s = engine(&p, Which::ThreePass)
            .unwrap_or_else(|e| panic!("case {case}: three-pass failed: {e}"));
        assert!(
            (s.turning - theta).abs() <= 1e-12 * theta.max(1.0),
            "case {case}: the engine's turning {} is not the chain's {theta}",
            s.turning
        );
        // A prescribed tip on a nearly straight chain is nearly indeterminate (a uniform
        // pretension of a straight string between two prescribed points is free): κ ~ 1/Θ².
        // There every solver, the oracle included, has errors ~ κ·eps; 1e-9 is only meaningful
        // for κ ≤ 1e5 (κ·eps ≤ 2e-11), so such states are skipped (and counted).
        if tip == 1 && theta < 1.0 && condition(&p) > 1e5 {
            skipped += 1;
            continue;
        }
        let e = diff(&solve_dense(&p), &s);
        assert!(
            e <= TOL,
            "case {case}: N={n} tip={} base={base:?} Θ={:.2}: three-pass vs oracle {e:e} (its conditioning estimate {:.1e})",
            TIP_NAMES[tip],
            theta,
            s.residual
        );
        if e > worst {
            worst = e;
            worst_theta = theta;
        }
        count += 1;
    }
    assert!(count > 200, "too few Θ ≤ 5 cases ({count})");
    eprintln!("({skipped} ill-conditioned prescribed-tip states skipped)");
    (worst, worst_theta, count)
}

#[test]
fn three_pass_matches_oracle_for_small_turning_fixed_length() {
    let (worst, theta, count) = three_pass_small_turning(99, false);
    eprintln!("three-pass (T_0 unknown) vs oracle: {count} chains with Θ ≤ 5, worst {worst:.2e} at Θ = {theta:.2}");
}

/// Failed on b3496b8 (fixed in 62bb367): with a growing first link the second guess was
/// L̈'' = 1 m/s² while L̈ is of order T̄/m_0 ~ 10⁴ m/s² for this fibre, so the secant
/// extrapolated ~10⁴ times its own interval and lost ~4 digits (errors up to 4e-9 at Θ ≈ 4).
/// 62bb367 put the guesses on a physical scale; since ee2e959 the affine sweep solves for L̈
/// without guesses (three_pass.rs). This test asserts ≤ 1e-9.
#[test]
fn three_pass_matches_oracle_for_small_turning_growing() {
    let (worst, theta, count) = three_pass_small_turning(99, true);
    eprintln!("three-pass (growing) vs oracle: {count} chains with Θ ≤ 5, worst {worst:.2e} at Θ = {theta:.2}");
}

/// A 172-link chain bent into a planar circular arc of total turning Θ, with the loads of a
/// deployed cable; returns the problem.
fn arc_problem(rng: &mut ChaCha8Rng, theta: f64, base: OBase, tip: usize) -> OProblem {
    arc_problem_n(rng, 172, theta, base, tip)
}

fn arc_problem_n(rng: &mut ChaCha8Rng, n: usize, theta: f64, base: OBase, tip: usize) -> OProblem {
    let mut p = random_problem(rng, n, Shape::Smooth, 0.0, base, tip);
    let (e, f, _) = random_frame(rng);
    p.u = arc_directions(n, theta, e, f);
    p
}

/// Prints the three-pass error against the oracle as the turning grows on 172-link arcs (the
/// stable path's error alongside; one seed per cell: one oracle solve of 690 unknowns each, by
/// the oracle's sparse elimination). Asserts, after printing: the
/// stable path ≤ 1e-9 everywhere, and the three-pass ≤ 1e-9 wherever Θ ≤ 5 (the brief's claim,
/// and what the automatic choice relies on with theta_max = 5).
///
/// Failed on b3496b8 (fixed in 62bb367): at 172 links the three-pass missed 1e-9 for Θ ≤ 5
/// (free tip 6.5e-9 at Θ = 0.5, track 3.2e-9 at Θ = 1, growing 3.3e-8 at Θ = 5): the secant
/// root τ* was extrapolated far outside the guess interval [0, 10·Σm], magnifying the
/// rounding of D(τ'') − D(τ') by |τ*|/|τ''−τ'|. Guesses on the answer's physical scale made
/// the secant interpolate; the affine sweep of ee2e959 has neither guesses nor secant.
#[test]
fn three_pass_error_vs_turning_table() {
    let thetas = [0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 15.0, 20.0, 30.0];
    let mut violations = Vec::new();
    eprintln!("\n172-link arcs: relative difference from the dense oracle (one seed per cell)");
    eprintln!(
        "{:>7} {:>8} | {:>11} {:>11} {:>11} {:>11} | {:>11}",
        "Θ_arc", "Θ_sum", "3p track", "3p prescr", "3p free", "3p grow/tr", "stable max"
    );
    for &theta in &thetas {
        let mut cells = Vec::new();
        let mut stable_worst: f64 = 0.0;
        let mut turning = 0.0;
        for (tip, growing) in [(0, false), (1, false), (2, false), (0, true)] {
            let mut worst: f64 = 0.0;
            let mut failed = false;
            for seed in 0..1u64 {
                let mut rng =
                    ChaCha8Rng::seed_from_u64(1000 * seed + tip as u64 + 17 * growing as u64);
                let base = random_base(&mut rng, growing);
                let p = arc_problem(&mut rng, theta, base, tip);
                let o = solve_dense(&p);
                let st = engine(&p, Which::Stable).expect("stable never fails on an arc");
                let es = diff(&o, &st);
                assert!(es <= TOL, "stable at Θ={theta}: {es:e}");
                stable_worst = stable_worst.max(es);
                turning = turning_of(&p);
                match engine(&p, Which::ThreePass) {
                    Ok(s) => {
                        let e = diff(&o, &s);
                        if turning <= 5.0 && e > TOL {
                            violations.push(format!(
                                "Θ={turning:.2} tip={} growing={growing} seed={seed}: {e:.2e}",
                                TIP_NAMES[tip]
                            ));
                        }
                        worst = worst.max(e);
                    }
                    Err(_) => failed = true,
                }
            }
            cells.push(if failed {
                "fail".to_string()
            } else {
                format!("{worst:.2e}")
            });
        }
        eprintln!(
            "{theta:>7.1} {turning:>8.3} | {:>11} {:>11} {:>11} {:>11} | {stable_worst:>11.2e}",
            cells[0], cells[1], cells[2], cells[3]
        );
    }
    assert!(
        violations.is_empty(),
        "three-pass above 1e-9 at Θ ≤ 5 on 172-link arcs:\n{}",
        violations.join("\n")
    );
}

// ------------------------------------------------------------------ the automatic choice

#[test]
fn auto_choice_switches_on_turning_and_matches_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for tip in 0..3 {
        // a short straight-ish chain that the automatic choice must leave to the three-pass,
        // and a long, strongly turning one (Θ = 20 > θ_max = 5) that it must hand to the stable
        // path; the three-pass's accuracy itself is the table test's business
        for (n, theta, expect) in [
            (40, 0.5, SolverUsed::ThreePass),
            (172, 20.0, SolverUsed::Stable),
        ] {
            // T_0 unknown: the growing base has its own test above
            let p = arc_problem_n(&mut rng, n, theta, OBase::TensionUnknown, tip);
            let d = engine_data(&p);
            let cp = problem(&p, &d);
            let mut sol = ChainSolution::default();
            solve(
                &cp,
                SolverChoice::Auto,
                5.0,
                &mut Tridiagonal::default(),
                &mut sol,
            )
            .unwrap();
            assert_eq!(
                sol.solver,
                Some(expect),
                "Θ = {theta}, tip {}",
                TIP_NAMES[tip]
            );
            let e = diff(&solve_dense(&p), &sol);
            assert!(
                e <= TOL,
                "auto at Θ = {theta}, tip {}: {e:e}",
                TIP_NAMES[tip]
            );
        }
    }
}

// ------------------------------------------------------------------ directions off |u| = 1

/// The integrated state drifts off |u_j| = 1 between projections, and both solvers must solve
/// the equations (Newton at every node, the rods (a_j − a_{j−1})·u_j = rod_j) for the directions
/// as they are, as the oracle does. Failed before the fix of this test's commit: the three-pass
/// recurrence carried |u_j|² in one of link j's two Newton terms only (α_j = (1 + r_j|u_j|²)/κ_j
/// instead of (1 + r_j)|u_j|²/κ_j, and T_1 without |u_0|²), and the stable rows and the free
/// tip's uᵀPu assumed |u| = 1: both missed the oracle by O(δ) (≈ 1e-3 at δ = 1e-4). The drift
/// here, |δ| ≤ 1e-4, is far above what the integrator leaves (its error per step, ~1e-9) so that
/// a missing |u|² shows at ~1e-4 against the 1e-9 tolerance of the unit-state tests (the
/// module's header derives that tolerance; the drift changes no conditioning).
#[test]
fn both_solvers_match_oracle_on_drifted_directions() {
    let mut rng = ChaCha8Rng::seed_from_u64(20261224);
    let (mut worst_stable, mut worst_three, mut count): (f64, f64, usize) = (0.0, 0.0, 0);
    for case in 0..300 {
        let n = if case % 5 == 0 {
            1
        } else {
            rng.gen_range(2..=40)
        };
        let tip = case % 3;
        let base = random_base(&mut rng, (case / 3) % 2 == 1);
        if !determinate(n, base, tip) {
            continue;
        }
        // small turning, so the three-pass is well inside its Θ ≤ 5 accuracy range
        let max_kink = rng.gen_range(0.0..3.0) / n.max(2) as f64;
        let mut p = random_problem(&mut rng, n, Shape::Smooth, max_kink, base, tip);
        for u in p.u.iter_mut() {
            *u = scale(*u, 1.0 + rng.gen_range(-1e-4..1e-4));
        }
        if tip == 1 && condition(&p) > 1e5 {
            continue; // nearly indeterminate (see three_pass_small_turning)
        }
        let o = solve_dense(&p);
        for (which, worst) in [
            (Which::Stable, &mut worst_stable),
            (Which::ThreePass, &mut worst_three),
        ] {
            let s = engine(&p, which).unwrap_or_else(|e| panic!("case {case}: {e}"));
            let e = diff(&o, &s);
            assert!(
                e <= TOL,
                "case {case}: N={n} tip={} base={base:?}: {:?} vs oracle {e:e} on drifted directions",
                TIP_NAMES[tip],
                s.solver
            );
            *worst = worst.max(e);
        }
        count += 1;
    }
    assert!(count > 150, "too few drifted cases ({count})");
    eprintln!(
        "drifted directions (|δ| ≤ 1e-4), {count} chains: stable worst {worst_stable:.2e}, three-pass worst {worst_three:.2e}"
    );
}
