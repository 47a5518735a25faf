//! Statics and simple dynamics through the full evaluation (`dynamics::evaluate`): the discrete
//! catenary (both ends fixed, solved here by Newton's method, independent of the engine) must
//! be an equilibrium with the catenary's tensions; a single-link pendulum must have the
//! analytic tension and acceleration.
//!
//! Tolerances. At the catenary each point's net force is a difference of O(T) terms, T ≲ N·m·g,
//! so rounding leaves |a| ~ κ·eps·T/m ≲ 1e-12 g for N ≤ 40 (κ the tridiagonal's condition,
//! ≲ N²); 1e-9 g and 1e-9 relative tensions leave ≥ 3 decades of margin. The catenary itself is
//! solved to ~1e-15 relative (its closure error is asserted). The pendulum is a handful of
//! flops: 1e-12.

// index loops over links read like the equations
#![allow(clippy::needless_range_loop)]

use cablesweep::dynamics::{evaluate, Workspace};
use cablesweep::scenario::SolverChoice;
use cablesweep::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use cablesweep::{Model, Scenario};

const RHO: f64 = 2.8e-4;
const G: f64 = 9.81;

type V3 = [f64; 3];

fn fmt_points(p: &[V3]) -> String {
    let inner: Vec<String> = p
        .iter()
        .map(|q| format!("[{:?}, {:?}, {:?}]", q[0], q[1], q[2]))
        .collect();
    format!("[{}]", inner.join(", "))
}

/// Ĉ fixed at the first point, no air (no drag), tip `tip` ("fixed" or "free").
fn scenario(points: &[V3], velocities: Option<&[V3]>, tip: &str, solver: &str) -> Scenario {
    let a = points[0];
    let vel = velocities
        .map(|v| format!("velocities_mps = {}", fmt_points(v)))
        .unwrap_or_default();
    let text = format!(
        r#"
[cable]
linear_density_kg_m = {RHO:?}
diameter_m = 5.0e-4
drag_normal = 1.2
drag_tangential = 0.01
[environment]
gravity_mps2 = {G:?}
air_density_kg_m3 = 0.0
wind = {{ vector_mps = [0.0, 0.0, 0.0] }}
[platform_p]
track = {{ kind = "sines" }}
release_rate_mps = {{ t_s = [0.0], value = [0.0] }}
link_schedule = [{{ length_m = 1.0 }}]
[platform_c]
path = {{ kind = "fixed", point_m = [{:?}, {:?}, {:?}] }}
container_m = 0.0
split_length_m = 1.0
tension_limit_n = 0.01
[initial_cable]
kind = "polyline"
points_m = {}
{vel}
[tip]
condition = "{tip}"
[simulation]
t_end_s = 1.0
solver = "{solver}"
"#,
        a[0],
        a[1],
        a[2],
        fmt_points(points)
    );
    Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e:?}"))
}

/// The discrete catenary: N equal links of length `len` from A = 0 to a point at horizontal
/// distance `dh` (along `eh`) and height `dv`; point masses m = ρ·len at P_0 … P_{N−2} (the tip
/// P_{N−1} is fixed). With T_n u_n = H e_h + V_n ŷ, equilibrium of P_n gives H constant and
/// V_{n+1} = V_n + m g; closure Σ len·u_n = (dh, dv) fixes (H, V_0). Newton on (H, V_0).
/// Returns (points, tensions).
fn discrete_catenary(n: usize, len: f64, dh: f64, dv: f64, eh: V3) -> (Vec<V3>, Vec<f64>) {
    let mg = RHO * len * G;
    let closure = |h: f64, v0: f64| -> (f64, f64, [[f64; 2]; 2]) {
        let (mut fx, mut fy) = (-dh, -dv);
        let mut jac = [[0.0; 2]; 2];
        for k in 0..n {
            let v = v0 + k as f64 * mg;
            let r = (h * h + v * v).sqrt();
            let r3 = r * r * r;
            fx += len * h / r;
            fy += len * v / r;
            jac[0][0] += len * v * v / r3;
            jac[0][1] -= len * h * v / r3;
            jac[1][0] -= len * h * v / r3;
            jac[1][1] += len * h * h / r3;
        }
        (fx, fy, jac)
    };
    let (mut h, mut v0) = (n as f64 * mg, -0.5 * n as f64 * mg);
    for _ in 0..200 {
        let (fx, fy, j) = closure(h, v0);
        let res = fx.hypot(fy);
        if res <= 1e-15 * dh.hypot(dv) {
            break;
        }
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        let dh_ = (fx * j[1][1] - fy * j[0][1]) / det;
        let dv_ = (j[0][0] * fy - j[1][0] * fx) / det;
        // damped: halve until H stays positive and the residual drops
        let mut step = 1.0;
        loop {
            let (h2, v2) = (h - step * dh_, v0 - step * dv_);
            if h2 > 0.0 {
                let (gx, gy, _) = closure(h2, v2);
                if gx.hypot(gy) < res || step < 1e-6 {
                    h = h2;
                    v0 = v2;
                    break;
                }
            }
            step *= 0.5;
        }
    }
    let mut pts = vec![[0.0; 3]];
    let mut tension = vec![];
    for k in 0..n {
        let v = v0 + k as f64 * mg;
        let r = (h * h + v * v).sqrt();
        let (ch, cv) = (h / r, v / r);
        let p = *pts.last().unwrap();
        pts.push([
            p[0] + len * ch * eh[0],
            p[1] + len * cv,
            p[2] + len * ch * eh[2],
        ]);
        tension.push(r);
    }
    let end = *pts.last().unwrap();
    let closure_err =
        ((end[0] - dh * eh[0]).powi(2) + (end[1] - dv).powi(2) + (end[2] - dh * eh[2]).powi(2))
            .sqrt();
    assert!(
        closure_err <= 1e-12 * dh.hypot(dv),
        "catenary not closed: {closure_err:e}"
    );
    (pts, tension)
}

/// (point accelerations from dy, i.e. Σ L_k ü_k from the fixed base, and ws's tensions).
fn evaluate_at_rest(sc: &Scenario, choice: SolverChoice) -> (Vec<V3>, Vec<V3>, Vec<f64>) {
    let model = Model::new(sc).unwrap();
    let state = State::initial(&model);
    let y = state.y.clone();
    let mut dy = vec![0.0; y.len()];
    let mut ws = Workspace::default();
    evaluate(&model, &state.modes, 0.0, &y, &mut dy, &mut ws, choice).unwrap();
    let n = state.modes.n_links();
    let mut a = [0.0; 3];
    let mut from_dy = vec![];
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let l = if k == 0 {
            y[0]
        } else {
            state.modes.links[k].length
        };
        for c in 0..3 {
            a[c] += l * dy[i + 3 + c];
        }
        from_dy.push(a);
    }
    let sol: Vec<V3> = ws.sol.accel.iter().map(|v| [v.x, v.y, v.z]).collect();
    (from_dy, sol, ws.sol.tension.clone())
}

fn norm(a: V3) -> f64 {
    (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt()
}

#[test]
fn discrete_catenary_is_an_equilibrium() {
    // (links, link length, horizontal span, height difference, horizontal direction)
    let cases = [
        (20, 1.0, 16.0, 0.0, [1.0, 0.0, 0.0]),
        (12, 2.5, 20.0, 8.0, [0.6, 0.0, 0.8]),
        (40, 0.5, 12.0, -5.0, [0.0, 0.0, 1.0]),
        (3, 1.0, 2.0, 0.5, [0.8, 0.0, -0.6]),
    ];
    let (mut worst_a, mut worst_t): (f64, f64) = (0.0, 0.0);
    for (n, len, dh, dv, eh) in cases {
        let (pts, tension) = discrete_catenary(n, len, dh, dv, eh);
        let tmax = tension.iter().fold(0.0f64, |a, &t| a.max(t));
        for (name, choice) in [
            ("stable", SolverChoice::Stable),
            ("three-pass", SolverChoice::ThreePass),
        ] {
            let solver = if choice == SolverChoice::Stable {
                "stable"
            } else {
                "three-pass"
            };
            let sc = scenario(&pts, None, "fixed", solver);
            let (from_dy, from_sol, t) = evaluate_at_rest(&sc, choice);
            for k in 0..n {
                worst_t = worst_t.max((t[k] - tension[k]).abs() / tmax);
                for (what, a) in [("dy", from_dy[k]), ("sol", from_sol[k])] {
                    worst_a = worst_a.max(norm(a) / G);
                    assert!(
                        norm(a) <= 1e-9 * G,
                        "N={n} {name}: point {k} accelerates ({what}) |a| = {:e} g",
                        norm(a) / G
                    );
                }
                assert!(
                    (t[k] - tension[k]).abs() <= 1e-9 * tmax,
                    "N={n} {name}: T_{k} = {} vs catenary {} (rel {:e})",
                    t[k],
                    tension[k],
                    (t[k] - tension[k]).abs() / tmax
                );
            }
        }
    }
    eprintln!(
        "catenary: worst |a| = {worst_a:.1e} g, worst tension error {worst_t:.1e} (relative)"
    );
}

/// The check above can fail: the same chain a little off its equilibrium (one interior point's
/// links rotated) accelerates far above 1e-9 g.
#[test]
fn perturbed_catenary_is_not_an_equilibrium() {
    let (mut pts, _) = discrete_catenary(20, 1.0, 16.0, 0.0, [1.0, 0.0, 0.0]);
    // move P_9 by 1 mm sideways (z): links 9 and 10 turn by ~1e-3 rad (their lengths change
    // by ~1e-7, irrelevant), so P_9 feels a net sideways pull ~1e-3·T ≈ 5e-3 m g
    pts[10][2] += 1e-3;
    let sc = scenario(&pts, None, "fixed", "stable");
    let (_, a, _) = evaluate_at_rest(&sc, SolverChoice::Stable);
    let worst = a.iter().map(|x| norm(*x)).fold(0.0, f64::max);
    assert!(worst > 1e-4 * G, "a perturbed chain should move: {worst:e}");
}

/// One link from a fixed base, free tip. T = m v²/L + m g⃗·u and a = −(v²/L) u + g⃗ − (g⃗·u) u
/// (Newton m a = −T u + m g⃗ with the rod condition a·u = −v²/L).
#[test]
fn pendulum_tension_and_acceleration() {
    let gv = [0.0, -G, 0.0];
    let len = 1.7;
    let m = RHO * len;
    // (direction, tip velocity ⊥ u)
    let cases: [(V3, V3); 4] = [
        ([1.0, 0.0, 0.0], [0.0, 0.0, 0.0]), // at rest, horizontal: T = 0, a = g⃗
        ([0.0, -1.0, 0.0], [3.0, 0.0, 0.0]), // bottom of a swing: T = m v²/L + m g
        ([0.6, -0.8, 0.0], [0.8, 0.6, 0.0]), // in-plane swing
        ([0.0, 0.6, 0.8], [2.0, 0.0, 0.0]), // above the base, moving out of plane
    ];
    for (u, v) in cases {
        let pts = [[0.0; 3], [len * u[0], len * u[1], len * u[2]]];
        let vels = [[0.0; 3], v];
        let v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
        let gu = gv[1] * u[1];
        let t_expect = m * v2 / len + m * gu;
        let a_expect: V3 = [0, 1, 2].map(|c| -v2 / len * u[c] + gv[c] - gu * u[c]);
        for choice in [
            SolverChoice::Stable,
            SolverChoice::ThreePass,
            SolverChoice::Auto,
        ] {
            let sc = scenario(&pts, Some(&vels), "free", "auto");
            let model = Model::new(&sc).unwrap();
            let state = State::initial(&model);
            let y = state.y.clone();
            let mut dy = vec![0.0; y.len()];
            let mut ws = Workspace::default();
            evaluate(&model, &state.modes, 0.0, &y, &mut dy, &mut ws, choice).unwrap();
            let t = ws.sol.tension[0];
            let scale_t = m * (v2 / len + G);
            assert!(
                (t - t_expect).abs() <= 1e-12 * scale_t,
                "u={u:?}: T {t} vs {t_expect}"
            );
            let a_dy: V3 = [0, 1, 2].map(|c| len * dy[Y_HEAD + 3 + c]);
            let a_sol = ws.sol.accel[0];
            for c in 0..3 {
                let sc_a = v2 / len + G;
                assert!(
                    (a_dy[c] - a_expect[c]).abs() <= 1e-12 * sc_a,
                    "u={u:?}: a(dy) {a_dy:?} vs {a_expect:?}"
                );
                assert!((a_sol[c] - a_expect[c]).abs() <= 1e-12 * sc_a);
            }
        }
    }
}

/// A single growing link (paying out at T̄ from a fixed base, free tip) through `evaluate`:
/// Newton m a = −T̄ u + m g⃗ and a = L̈ u + 2L̇ u̇ + L ü give
/// L̈ = a·u + L|u̇|² and ü = (a − L̈ u − 2 L̇ u̇)/L, by hand.
#[test]
fn growing_pendulum_through_evaluate() {
    let gv = [0.0, -G, 0.0];
    let tbar = 0.01; // the scenario's tension_limit_n
    let len = 1.3;
    let u = [0.6, 0.0, -0.8];
    let w = [0.8 * 2.0, 1.5, 0.6 * 2.0]; // ⊥ u
    let ldot = 4.0;
    let pts = [[0.0; 3], [len * u[0], len * u[1], len * u[2]]];
    let sc = scenario(&pts, None, "free", "auto");
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    state.modes.c_mode = CMode::Paying;
    state.y[1] = ldot;
    state.y[Y_HEAD + 3..Y_HEAD + 6].copy_from_slice(&w);
    let m = RHO * len;
    let a: V3 = [0, 1, 2].map(|c| -tbar / m * u[c] + gv[c]);
    let w2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
    let lddot = a[0] * u[0] + a[1] * u[1] + a[2] * u[2] + len * w2;
    let udd: V3 = [0, 1, 2].map(|c| (a[c] - lddot * u[c] - 2.0 * ldot * w[c]) / len);
    for choice in [SolverChoice::Stable, SolverChoice::ThreePass] {
        let y = state.y.clone();
        let mut dy = vec![0.0; y.len()];
        let mut ws = Workspace::default();
        let ev = evaluate(&model, &state.modes, 0.0, &y, &mut dy, &mut ws, choice).unwrap();
        // a handful of flops on numbers of size T̄/m ≈ 27 m/s²: 1e-12 relative
        let sa = tbar / m + G;
        assert!((dy[0] - ldot).abs() <= 1e-15, "dL/dt");
        assert!(
            (dy[1] - lddot).abs() <= 1e-12 * sa,
            "L̈ {} vs {lddot}",
            dy[1]
        );
        assert!((ev.tension_c - tbar).abs() <= 1e-15);
        for c in 0..3 {
            assert!((dy[Y_HEAD + c] - w[c]).abs() <= 1e-15, "du/dt");
            assert!(
                (dy[Y_HEAD + 3 + c] - udd[c]).abs() <= 1e-12 * sa / len,
                "ü {:?} vs {udd:?}",
                &dy[Y_HEAD + 3..]
            );
        }
    }
}
