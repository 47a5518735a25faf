//! The structure-of-arrays right-hand side (one affine pass, packed loads and final pass)
//! against the dense Lagrange-multiplier oracle (tests/oracle), fed by a derivation of the
//! loads, rods and end conditions written here from the physics (issue 19 item 7: it was
//! compared with the old formulas, which share `kinematics`, `base_of` and `tip_mode_now`
//! with it, so an error there cancelled), and its conditioning estimate against the oracle.

use cablesweep::dynamics::stable::Tridiagonal;
use cablesweep::dynamics::{evaluate, Base, ChainProblem, ChainSolution, Tip, Workspace};
use cablesweep::model::TipMode;
use cablesweep::scenario::{parse_override_value, SolverChoice};
use cablesweep::state::{CMode, Modes, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{PathCurve, Profile, Vec3};
use cablesweep::{Model, Scenario};
use chain_solve::solve;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

#[path = "common/chain_solve.rs"]
mod chain_solve;
#[path = "oracle/mod.rs"]
mod oracle;

/// The paper's cable as n 1-m links along a gentle sag from Ĉ; `tip` is the tip condition.
fn cable_model(n: usize, tip: &str) -> (Model, State) {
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
    // a tip on TP is set after the model is built (the sag does not end on TP; the
    // evaluation projects the tip onto TP wherever it is)
    let on_track = tip.is_empty();
    let tip = if on_track {
        "{ condition = \"free\" }"
    } else {
        tip
    };
    let overrides = vec![
        ("simulation.max_links", "1024"),
        ("tip", tip),
        (
            "platform_c.path",
            "{ kind = \"fixed\", point_m = [0.0, 0.0, 0.0] }",
        ),
    ];
    let overrides: Vec<_> = overrides
        .into_iter()
        .map(|(k, v)| (k.to_string(), parse_override_value(v)))
        .collect();
    let sc = Scenario::from_toml_with_overrides(&toml, &overrides).expect("scenario");
    let mut model = Model::new(&sc).expect("model");
    if on_track {
        model.tip = TipMode::Track;
    }
    let state = State::initial(&model);
    (model, state)
}

/// Directions bent smoothly away from the sag by a random low mode (so the turning Θ stays
/// ≲ 2 rad, where the three-pass is accurate to ~1e-13: per-link noise would make Θ ~ 15 and
/// compare two roundings of an ill-conditioned shooting), and random rates, so every term of
/// the loads and the centripetal rod terms is exercised.
fn perturb(rng: &mut ChaCha8Rng, state: &mut State) {
    let n = state.modes.n_links();
    let amp: [f64; 3] = [0.0; 3].map(|_| rng.gen_range(-0.3..0.3));
    let phase: [f64; 3] = [0.0; 3].map(|_| rng.gen_range(0.0..std::f64::consts::TAU));
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let mut u = Vec3::new(state.y[i], state.y[i + 1], state.y[i + 2]);
        let s = k as f64 / n as f64;
        u += Vec3::new(
            amp[0] * (2.0 * s + phase[0]).sin(),
            amp[1] * (3.0 * s + phase[1]).sin(),
            amp[2] * (1.5 * s + phase[2]).sin(),
        );
        let u = u.normalize();
        let w = Vec3::new(
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
        );
        let w = w - u * w.dot(&u);
        state.y[i..i + 3].copy_from_slice(u.as_slice());
        state.y[i + 3..i + 6].copy_from_slice(w.as_slice());
    }
    state.y[1] = rng.gen_range(0.0..3.0);
}

/// max |a − b| over max |b|, per block of the derivative (L̇ and L̈; u̇; ü).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let d = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 {
        d
    } else {
        d / scale
    }
}

fn udd(dy: &[f64], n: usize) -> Vec<f64> {
    (0..n)
        .flat_map(|k| {
            let i = Y_HEAD + Y_PER_LINK * k + 3;
            dy[i..i + 3].to_vec()
        })
        .collect()
}

/// What the dense oracle says one evaluation must return: the derivative and the solve.
struct OracleEvaluation {
    dy: Vec<f64>,
    solution: oracle::OSolution,
    /// Σ |u_{k+1} − u_k| of the state (the three-pass's conditioning grows like e^Θ).
    turning: f64,
    /// Release speed v of Eq. 3 and the tip's distance from TP (tip on TP only).
    release_speed: f64,
    tip_drift: f64,
}

fn v3(a: Vec3) -> oracle::V3 {
    [a.x, a.y, a.z]
}

/// The nearest point of TP to `p` near `hint`, by Newton on φ(s) = (r(s) − p)·r'(s), checked
/// to be a minimum of the distance (φ' > 0); the track itself is an input, not the algorithm.
fn nearest_on_track(model: &Model, p: Vec3, hint: f64) -> f64 {
    let mut s = hint;
    for _ in 0..60 {
        let j = model.track.eval(s);
        let d = j.pos - p;
        let step = d.dot(&j.d1) / (j.d1.norm_squared() + d.dot(&j.d2));
        s -= step;
        if step.abs() <= 1e-14 * (1.0 + s.abs()) {
            break;
        }
    }
    let j = model.track.eval(s);
    let d = j.pos - p;
    assert!(
        d.dot(&j.d1).abs() <= 1e-9 * (1.0 + d.norm()) && j.d1.norm_squared() + d.dot(&j.d2) > 0.0,
        "no nearest point of TP near s = {hint}"
    );
    s
}

/// The state derivative at (t, y) built from the physics alone, in maximal coordinates: the
/// points P_k = Ĉ + Σ_{j≤k} L_j u_j and their velocities, the loads on them (gravity; the
/// drag law ½ρ_air d L (C_n|w_n|w_n + πC_t|w_t|w_t) of the relative air velocity split along
/// the link ending at the point; the bending couples as −∂/∂P of the energy
/// Σ (EI/ℓ_j)(1 − u_j·u_{j+1}) and of the Rayleigh function ½Σ (c/ℓ_j)(d/dt u_j·u_{j+1})²;
/// the tip's thrust ρv²n_t of Eq. 3), the rods' velocity terms −L|u̇|², the base condition of
/// the mode and the tip's end condition, handed to the dense Lagrange-multiplier solve
/// (tests/oracle); then ü_k = (a_k − a_{k−1})/L_k, with a_{−1} = a_Ĉ + L̈u_0 + 2L̇u̇_0 for a
/// growing first link. Nothing of `cablesweep::dynamics` is used: only the scenario's data
/// (the model's parameters, trajectories and per-link records).
fn oracle_evaluation(model: &Model, modes: &Modes, t: f64, y: &[f64]) -> OracleEvaluation {
    let n = modes.links.len();
    let c = model.c_path.eval(t);
    let growing = matches!(
        modes.c_mode,
        CMode::Paying | CMode::Disconnected | CMode::Elastic
    );
    // a first link that has left C (or is the elastic end element) keeps its mass and drag
    // length; while C holds or pays out it carries ρ·L of cable
    let frozen = matches!(modes.c_mode, CMode::Disconnected | CMode::Elastic);
    let ldot = if growing { y[1] } else { 0.0 };
    let mut u = vec![Vec3::zeros(); n];
    let mut w = vec![Vec3::zeros(); n];
    let mut len = vec![0.0; n];
    let mut mass = vec![0.0; n];
    let mut drag_len = vec![0.0; n];
    let mut pos = vec![Vec3::zeros(); n];
    let mut vel = vec![Vec3::zeros(); n];
    let (mut p, mut v) = (c.pos, c.d1);
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        u[k] = Vec3::new(y[i], y[i + 1], y[i + 2]);
        w[k] = Vec3::new(y[i + 3], y[i + 4], y[i + 5]);
        let link = &modes.links[k];
        (len[k], mass[k], drag_len[k]) = if k > 0 {
            (link.length, link.mass, link.drag_length)
        } else if frozen {
            (y[0], link.mass, link.drag_length)
        } else {
            (y[0], model.rho * y[0], y[0])
        };
        p += u[k] * len[k];
        v += w[k] * len[k] + if k == 0 { u[k] * ldot } else { Vec3::zeros() };
        pos[k] = p;
        vel[k] = v;
    }
    assert!(
        model.wind_field.is_constant(),
        "the oracle's drag takes the mean wind"
    );
    let drag = |along: Vec3, l: f64, v: Vec3| {
        let air = model.wind - v;
        let axial = along * air.dot(&along);
        let normal = air - axial;
        (normal * (model.drag_normal * normal.norm())
            + axial * (std::f64::consts::PI * model.drag_tangential * axial.norm()))
            * (0.5 * model.air_density * model.diameter * l)
    };
    let mut force: Vec<Vec3> = (0..n)
        .map(|k| {
            // after disconnection from C the rod Ĉ→P_0 is fictitious: the free end meets the
            // air along the cable, link 1
            let along = if k == 0 && modes.c_mode == CMode::Disconnected && n > 1 {
                u[1]
            } else {
                u[k]
            };
            model.gravity * mass[k] + drag(along, drag_len[k], vel[k])
        })
        .collect();
    // bending: joint j between links j and j+1 (none between the fictitious rod and the cable)
    let first_joint = usize::from(modes.c_mode == CMode::Disconnected);
    for j in first_joint..n.saturating_sub(1) {
        let ell = 0.5 * (len[j] + len[j + 1]);
        let rate = w[j].dot(&u[j + 1]) + u[j].dot(&w[j + 1]);
        // −∂E/∂u and −∂R/∂u̇ of this joint, w.r.t. each of its two directions
        let k = (model.bending_stiffness - model.bending_damping * rate) / ell;
        for (link, other) in [(j, j + 1), (j + 1, j)] {
            // u = (P_link − P_link−1)/|…|: ∂u/∂P_link = (I − uuᵀ)/L, ∂u/∂P_link−1 = −(I − uuᵀ)/L
            let g = (u[other] - u[link] * u[link].dot(&u[other])) * (k / len[link]);
            force[link] += g;
            if link > 0 {
                force[link - 1] -= g; // (P_−1 = Ĉ is the platform's)
            }
        }
    }
    let base = match modes.c_mode {
        CMode::Paying => oracle::OBase::Growing {
            tension: model.tension_limit,
        },
        CMode::Disconnected => oracle::OBase::Growing { tension: 0.0 },
        CMode::Elastic => oracle::OBase::Growing {
            tension: modes.elastic_stiffness_n_per_m
                * (y[0] - modes.elastic_rest_length_m).max(0.0),
        },
        _ => oracle::OBase::TensionUnknown,
    };
    let tip_k = n - 1;
    let (mut release_speed, mut tip_drift) = (0.0, 0.0);
    let tip = match &model.tip {
        TipMode::Track if modes.p_connected => {
            // the tip slides on TP: at its nearest point r(s), a = s̈r' + ṡ²r'', so the normal
            // parts are known, ṡ²r''·n, with ṡ = v·r'/|r'|²
            let s = nearest_on_track(model, pos[tip_k], modes.tip_hint);
            let jet = model.track.eval(s);
            let tangent = jet.d1.normalize();
            let helper = if tangent.x.abs() < 0.6 {
                Vec3::x()
            } else {
                Vec3::z()
            };
            let n1 = tangent.cross(&helper).normalize();
            let n2 = tangent.cross(&n1);
            let sdot = vel[tip_k].dot(&jet.d1) / jet.d1.norm_squared();
            // Eq. 3: the cable leaving P̄ at its release speed pushes the tip along TP
            let (s_rel, s_rel_rate) = model.release_param(t);
            let v_release = model.track.eval(s_rel).d1 * s_rel_rate;
            let speed = (v_release - vel[tip_k]).dot(&tangent);
            force[tip_k] += tangent * (model.rho * speed * speed);
            release_speed = speed;
            tip_drift = (jet.pos - pos[tip_k]).norm();
            oracle::OTip::Track {
                normals: [v3(n1), v3(n2)],
                b: [sdot * sdot * jet.d2.dot(&n1), sdot * sdot * jet.d2.dot(&n2)],
            }
        }
        TipMode::Fixed(_) => oracle::OTip::Prescribed { accel: [0.0; 3] },
        TipMode::Path(path) => oracle::OTip::Prescribed {
            accel: v3(path.eval(t).d2),
        },
        TipMode::Track | TipMode::Free => oracle::OTip::Free,
    };
    let problem = oracle::OProblem {
        u: u.iter().map(|&a| v3(a)).collect(),
        mass,
        force: force.iter().map(|&a| v3(a)).collect(),
        rod: (0..n).map(|k| -len[k] * w[k].norm_squared()).collect(),
        base_accel: v3(c.d2),
        base,
        tip,
    };
    let turning = oracle::turning_of(&problem);
    let solution = oracle::solve_dense(&problem);
    let at = |a: oracle::V3| Vec3::new(a[0], a[1], a[2]);
    let mut dy = vec![0.0; y.len()];
    dy[0] = ldot;
    dy[1] = if growing { solution.lddot } else { 0.0 };
    let mut a_prev = at(problem.base_accel);
    if growing {
        a_prev += u[0] * solution.lddot + w[0] * (2.0 * ldot);
    }
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let a = at(solution.accel[k]);
        let udd = (a - a_prev) / len[k];
        dy[i..i + 3].copy_from_slice(w[k].as_slice());
        dy[i + 3..i + 6].copy_from_slice(udd.as_slice());
        a_prev = a;
    }
    OracleEvaluation {
        dy,
        solution,
        turning,
        release_speed,
        tip_drift,
    }
}

/// A prescribed tip on one link of fixed length: Newton's three equations hold four unknowns
/// (T_0 and the tip force), so the evaluation must refuse it.
fn indeterminate(model: &Model, modes: &Modes) -> bool {
    modes.links.len() == 1
        && matches!(model.tip, TipMode::Fixed(_) | TipMode::Path(_))
        && matches!(modes.c_mode, CMode::Holding | CMode::Exhausted)
}

/// The whole evaluation (kinematics from y, loads, base and tip conditions, the solve, ü and
/// L̈) against [`oracle_evaluation`], which shares no code with it, within 1e-9 relative per
/// block: N = 1 … 193; tip on TP, released from P, free, fixed and on a path; C holding,
/// exhausted, paying out, disconnected and the elastic end element (stretched and slack);
/// bending on and off; drag lengths other than the link lengths; the three solvers. 1e-9 is
/// the solver oracle tests' tolerance (tests/chain_oracle.rs derives it): the oracle's own
/// error is ~1e-14, the three-pass's rounding ~N·ε·e^Θ ≤ 193 · 2.2e-16 · e³ ≈ 1e-12 with Θ < 3
/// here, and the stable path's N·ε·κ is bounded by N³ε ≈ 1.6e-9 at 193 links only for the
/// worst conditioning (these smooth sags measure 1.9e-11 at worst, printed); yet it is far
/// below a slip in a formula (the defects tried on this test, a wrong base tension or tip
/// condition, moved a block by 5e-3 and 1).
#[test]
fn derivatives_match_the_dense_oracle() {
    let mut rng = ChaCha8Rng::seed_from_u64(10);
    let mut worst: f64 = 0.0;
    let mut compared = 0;
    let orbit = PathCurve::Orbit {
        origin: Vec3::new(40.0, -10.0, 3.0),
        radius_a: Vec3::new(5.0, 1.0, 0.0),
        radius_b: Vec3::new(0.0, 2.0, 5.0),
        climb: Vec3::new(1.0, 0.0, 0.0),
        angular_rate: Profile::new(&cablesweep::scenario::PiecewiseLinear {
            t_s: vec![0.0, 1.5, 3.0],
            value: vec![0.5, 2.0, -1.0],
        }),
    };
    let modes_tried = [
        CMode::Holding,
        CMode::Exhausted,
        CMode::Paying,
        CMode::Disconnected,
        CMode::Elastic,
    ];
    let mut case = 0usize;
    for &n in &[1usize, 2, 3, 7, 64, 193] {
        for tip in ["track", "released", "free", "fixed", "path"] {
            let toml_tip = match tip {
                "free" | "path" => "{ condition = \"free\" }",
                "fixed" => "{ condition = \"fixed\" }",
                _ => "",
            };
            let (mut model, state0) = cable_model(n, toml_tip);
            if tip == "path" {
                model.tip = TipMode::Path(orbit.clone());
            }
            for mode in modes_tried {
                case += 1;
                let mut model = model.clone();
                if case.is_multiple_of(3) {
                    model.bending_stiffness = 1e-3;
                    model.bending_damping = 2e-4;
                }
                let mut state = state0.clone();
                state.modes.c_mode = mode;
                state.modes.p_connected = tip != "released";
                perturb(&mut rng, &mut state);
                if !matches!(mode, CMode::Paying | CMode::Disconnected | CMode::Elastic) {
                    state.y[1] = 0.0; // a first link of fixed length has no L̇
                }
                for (k, link) in state.modes.links.iter_mut().enumerate() {
                    link.drag_length = link.length * rng.gen_range(0.8..1.0);
                    if k == 0 {
                        // what link 0 kept when it froze
                        link.mass = model.rho * state.y[0] * rng.gen_range(0.9..1.1);
                        link.drag_length = state.y[0] * rng.gen_range(0.8..1.0);
                    }
                }
                if mode == CMode::Elastic {
                    let stretch = if case.is_multiple_of(2) { 0.95 } else { 1.05 };
                    state.modes.elastic_rest_length_m = state.y[0] * stretch;
                    state.modes.elastic_stiffness_n_per_m = rng.gen_range(50.0..2000.0);
                }
                let t = rng.gen_range(0.0..4.0);
                let ctx = format!(
                    "N={n} tip={tip} {mode:?} EI={} t={t:.3}",
                    model.bending_stiffness
                );
                if indeterminate(&model, &state.modes) {
                    for solver in [
                        SolverChoice::ThreePass,
                        SolverChoice::Stable,
                        SolverChoice::Auto,
                    ] {
                        let mut dy = vec![0.0; state.y.len()];
                        let r = evaluate(
                            &model,
                            &state.modes,
                            t,
                            &state.y,
                            &mut dy,
                            &mut Workspace::default(),
                            solver,
                        );
                        assert!(
                            r.is_err(),
                            "{ctx} {solver:?}: an indeterminate problem solved"
                        );
                    }
                    continue;
                }
                let want = oracle_evaluation(&model, &state.modes, t, &state.y);
                assert!(want.turning < 3.0, "{ctx}: Θ = {}", want.turning);
                for solver in [
                    SolverChoice::ThreePass,
                    SolverChoice::Stable,
                    SolverChoice::Auto,
                ] {
                    let ctx = format!("{ctx} {solver:?}");
                    let mut dy = vec![0.0; state.y.len()];
                    let mut ws = Workspace::default();
                    let got = evaluate(&model, &state.modes, t, &state.y, &mut dy, &mut ws, solver)
                        .unwrap_or_else(|e| panic!("{ctx}: {e:?}"));
                    let tension = &ws.sol.tension[..n];
                    let tmax = want
                        .solution
                        .tension
                        .iter()
                        .fold(1e-300f64, |m, t| m.max(t.abs()));
                    let f = got.tip_force;
                    let blocks = [
                        ("L̇, L̈", rel(&dy[..2], &want.dy[..2])),
                        ("ü", rel(&udd(&dy, n), &udd(&want.dy, n))),
                        ("tensions", rel(tension, &want.solution.tension)),
                        // relative to the force scale (a free tip's is 0)
                        (
                            "tip force",
                            oracle::norm(oracle::sub([f.x, f.y, f.z], want.solution.tip_force))
                                / oracle::norm(want.solution.tip_force).max(tmax),
                        ),
                        (
                            "T_0 reported",
                            (got.tension_c - want.solution.tension[0]).abs() / tmax,
                        ),
                        (
                            "release speed",
                            (got.release_speed - want.release_speed).abs()
                                / want.release_speed.abs().max(1.0),
                        ),
                    ];
                    for (name, d) in blocks {
                        assert!(d <= 1e-9, "{ctx}: {name} off the oracle by {d:e} relative");
                        worst = worst.max(d);
                    }
                    // u̇ is y's: exact; the tip's distance from TP to rounding of |r − p|
                    for k in 0..n {
                        let i = Y_HEAD + Y_PER_LINK * k;
                        assert_eq!(dy[i..i + 3], state.y[i + 3..i + 6], "{ctx}");
                    }
                    assert!(
                        (got.tip_drift - want.tip_drift).abs() <= 1e-9 * (1.0 + want.tip_drift),
                        "{ctx}: tip drift {} against {}",
                        got.tip_drift,
                        want.tip_drift
                    );
                    assert!(
                        (got.turning - want.turning).abs() <= 1e-12 * (1.0 + want.turning),
                        "{ctx}: Θ {} against {}",
                        got.turning,
                        want.turning
                    );
                    compared += 1;
                }
            }
        }
    }
    // every case but the refused ones compared (6 N × 5 tips × 5 modes × 3 solvers, less the
    // 2 one-link prescribed tips × 2 fixed-length modes × 3)
    assert_eq!(compared, 6 * 5 * 5 * 3 - 2 * 2 * 3);
    eprintln!(
        "{compared} evaluations; worst relative difference from the dense oracle: {worst:.2e}"
    );
}

fn engine_problem(p: &oracle::OProblem) -> (Vec<Vec3>, Vec<Vec3>, Base, Tip) {
    let v = |a: oracle::V3| Vec3::new(a[0], a[1], a[2]);
    let base = match p.base {
        oracle::OBase::TensionUnknown => Base::TensionUnknown,
        oracle::OBase::Growing { tension } => Base::Growing { tension },
    };
    let tip = match p.tip {
        oracle::OTip::Track { normals, b } => Tip::Track {
            nt: v(oracle::cross(normals[0], normals[1])),
            np1: v(normals[0]),
            np2: v(normals[1]),
            b1: b[0],
            b2: b[1],
        },
        oracle::OTip::Prescribed { accel } => Tip::Prescribed { accel: v(accel) },
        oracle::OTip::Free => Tip::Free,
    };
    (
        p.u.iter().map(|&a| v(a)).collect(),
        p.force.iter().map(|&a| v(a)).collect(),
        base,
        tip,
    )
}

fn solve_with(p: &oracle::OProblem, choice: SolverChoice, theta_max: f64) -> ChainSolution {
    let (u, force, base, tip) = engine_problem(p);
    let cp = ChainProblem {
        u: &u,
        mass: &p.mass,
        force: &force,
        rod: &p.rod,
        base_accel: Vec3::new(p.base_accel[0], p.base_accel[1], p.base_accel[2]),
        base,
        tip,
    };
    let mut sol = ChainSolution::default();
    solve(
        &cp,
        choice,
        theta_max,
        &mut Tridiagonal::default(),
        &mut sol,
    )
    .expect("solve");
    sol
}

fn error(o: &oracle::OSolution, s: &ChainSolution) -> f64 {
    let accel: Vec<oracle::V3> = s.accel.iter().map(|a| [a.x, a.y, a.z]).collect();
    let f = s.tip_force;
    oracle::rel_diff(o, &s.tension, &accel, [f.x, f.y, f.z], s.lddot)
}

/// The conditioning estimate alone (Θ limit off) keeps `auto` within the oracle tests' 1e-9
/// on 172-link arcs from Θ = 0.5 to 30 rad, where the three-pass alone reaches O(1) errors:
/// it switches to the stable path before the three-pass loses accuracy. And where the
/// three-pass is kept, its error is within a factor 100 of the estimate (the estimate is a
/// rounding-error model, n·ε·cancellation, so only its order of magnitude is claimed).
#[test]
fn conditioning_estimate_switches_before_accuracy_is_lost() {
    let mut kept = 0;
    let mut switched = 0;
    let mut loose = Vec::new();
    for (i, &theta) in [0.5, 1.0, 2.0, 3.0, 5.0, 7.5, 10.0, 12.5, 15.0, 20.0, 30.0]
        .iter()
        .enumerate()
    {
        for tip in 0..3usize {
            for growing in [false, true] {
                let mut rng = ChaCha8Rng::seed_from_u64(100 + i as u64 * 7 + tip as u64);
                let base = if growing {
                    oracle::OBase::Growing {
                        tension: rng.gen_range(0.5..8.0),
                    }
                } else {
                    oracle::OBase::TensionUnknown
                };
                let mut p =
                    oracle::random_problem(&mut rng, 172, oracle::Shape::Smooth, 0.0, base, tip);
                let (e, f, _) = oracle::random_frame(&mut rng);
                p.u = oracle::arc_directions(172, theta, e, f);
                let o = oracle::solve_dense(&p);
                let auto = solve_with(&p, SolverChoice::Auto, f64::INFINITY);
                let e_auto = error(&o, &auto);
                let three = solve_with(&p, SolverChoice::ThreePass, f64::INFINITY);
                let e_three = error(&o, &three);
                eprintln!(
                    "Θ={theta:>5} tip={tip} growing={growing:<5}: three-pass {e_three:.1e}, estimate {:.1e}; auto → {:?} {e_auto:.1e}",
                    three.residual, auto.solver
                );
                assert!(
                    e_auto <= 1e-9 || (tip == 1 && theta < 1.0 && e_auto <= 1e-7),
                    "Θ={theta} tip={tip} growing={growing}: auto error {e_auto:e} (estimate {:e})",
                    three.residual
                );
                if auto.solver == Some(cablesweep::dynamics::SolverUsed::ThreePass) {
                    kept += 1;
                    // A prescribed tip on a nearly straight chain is nearly indeterminate
                    // (κ ~ 1/Θ², chain_oracle.rs): every solver, the oracle included, errs by
                    // κ·ε there, which is not the three-pass's shooting error estimated here.
                    // Below 1e-10 other roundings (the oracle's own, the tip's slope) dominate.
                    if !(tip == 1 && theta < 1.0) && e_three > 100.0 * three.residual + 1e-10 {
                        loose.push(format!("Θ={theta} tip={tip} growing={growing}: error {e_three:.1e}, estimate {:.1e}", three.residual));
                    }
                } else {
                    switched += 1;
                }
            }
        }
    }
    assert!(loose.is_empty(), "estimate too low:\n{}", loose.join("\n"));
    // both outcomes occur, or the test would not test the switch
    assert!(kept > 0 && switched > 0, "kept {kept}, switched {switched}");
}
