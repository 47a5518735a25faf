//! The arrest (`dynamics::impulse::arrest`, the container empties while paying out) against a
//! dense velocity-level KKT projection written here from its definition: the velocity jump Δv
//! of the points minimises ½ΔvᵀMΔv subject to the linearised constraints after the impact —
//! every rod keeps its length, (v'_n − v'_{n−1})·u_n = 0, including link 0 whose L̇ becomes 0
//! (v'_{−1} = v^Ĉ, the platform's velocity, is prescribed), and the tip condition at velocity
//! level (fixed: v'_tip = 0; on TP: v'_tip ⊥ the track's normal plane; free: nothing). With
//! multipliers μ (the rods' impulsive tensions, μ_0 the impulse at Ĉ):
//!     M Δv + Jᵀ μ = 0,   J Δv = c.
//! The state's velocities are read from y per the layout documented in src/state.rs, not
//! through the engine's kinematics.
//!
//! Tolerances: the KKT system is (3N + N + k)² with N ≤ 12, scaled to O(1) entries; its LU
//! error is ~1e-14. The engine's answer goes through u̇ = Δv/L and back (a few roundings per
//! link on velocities of ~10 m/s). 1e-9 relative to max|Δv| (Δv is made comparable to the
//! velocities by drawing L̇ ~ 2–20 m/s) leaves ~4 decades of margin over that rounding.

// index loops over links read like the equations
#![allow(clippy::needless_range_loop)]

mod oracle;

use cablesweep::dynamics::impulse::arrest;
use cablesweep::dynamics::Workspace;
use cablesweep::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use cablesweep::{Model, Scenario};
use nalgebra::{DMatrix, DVector};
use oracle::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const RHO: f64 = 2.8e-4;

#[derive(Debug, Clone, Copy, PartialEq)]
enum TipKind {
    Fixed,
    Track,
    Free,
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum BaseKind {
    /// Ĉ at rest at the origin
    Rest,
    /// Ĉ on an orbit: at t = 0 its velocity is radius_b·α̇ + climb = (0, −4, 30) m/s
    Moving,
}

/// TP of the paper: y = 35 sin(πx/350), z = 7 sin(πx/350).
fn track_point(x: f64) -> V3 {
    let k = std::f64::consts::PI / 350.0;
    [x, 35.0 * (k * x).sin(), 7.0 * (k * x).sin()]
}
fn track_tangent(x: f64) -> V3 {
    let k = std::f64::consts::PI / 350.0;
    unit([1.0, 35.0 * k * (k * x).cos(), 7.0 * k * (k * x).cos()])
}

fn fmt_points(p: &[V3]) -> String {
    let inner: Vec<String> = p
        .iter()
        .map(|q| format!("[{:?}, {:?}, {:?}]", q[0], q[1], q[2]))
        .collect();
    format!("[{}]", inner.join(", "))
}

fn scenario(points: &[V3], tip: TipKind, base: BaseKind) -> Scenario {
    let path = match base {
        BaseKind::Rest => "{ kind = \"fixed\", point_m = [0.0, 0.0, 0.0] }".to_string(),
        BaseKind::Moving => "{ kind = \"orbit\", radius_a_m = [30.0, 0.0, 0.0], radius_b_m = [0.0, 0.0, 30.0], climb_mps = [0.0, -4.0, 0.0], angular_rate_rad_s = { t_s = [0.0], value = [1.0] } }".to_string(),
    };
    // a moving base needs the initial velocities to start at Ĉ's; a rigid translation
    // stretches nothing (they are overwritten below anyway)
    let velocities = match base {
        BaseKind::Rest => String::new(),
        BaseKind::Moving => format!(
            "velocities_mps = {}",
            fmt_points(&vec![[0.0, -4.0, 30.0]; points.len()])
        ),
    };
    let tip = match tip {
        TipKind::Fixed => "fixed",
        TipKind::Track => "track",
        TipKind::Free => "free",
    };
    let text = format!(
        r#"
name = "arrest oracle"
[cable]
linear_density_kg_m = {RHO:?}
diameter_m = 5.0e-4
drag_normal = 1.2
drag_tangential = 0.01
[environment]
gravity_mps2 = 9.81
air_density_kg_m3 = 1.225
wind = {{ vector_mps = [20.0, 0.0, 20.0] }}
[platform_p]
track = {{ kind = "sines", y_terms = [{{ amplitude_m = 35.0, period_m = 700.0 }}], z_terms = [{{ amplitude_m = 7.0, period_m = 700.0 }}] }}
release_rate_mps = {{ t_s = [0.0], value = [0.0] }}
link_schedule = [{{ length_m = 1.0 }}]
[platform_c]
path = {path}
container_m = 60.0
split_length_m = 1.0
tension_limit_n = 4.0
[initial_cable]
kind = "polyline"
points_m = {points}
{velocities}
[tip]
condition = "{tip}"
[simulation]
t_end_s = 1.0
"#,
        points = fmt_points(points)
    );
    Scenario::from_toml_str(&text).unwrap_or_else(|e| panic!("{e:?}\n{text}"))
}

/// Random polyline from Ĉ(0) = 0 (links 0.5–4 m, random directions, |kink cos| ≥ 0.05); on TP
/// the last point is put on the track a few metres ahead in x.
fn random_points(rng: &mut ChaCha8Rng, n: usize, tip: TipKind) -> Vec<V3> {
    let mut pts = vec![[0.0; 3]];
    let mut prev_u: Option<V3> = None;
    let free_links = if tip == TipKind::Track { n - 1 } else { n };
    while pts.len() < free_links + 1 {
        let u = random_unit(rng);
        if let Some(p) = prev_u {
            if dot(p, u).abs() < 0.05 {
                continue;
            }
        }
        let last = *pts.last().unwrap();
        pts.push(add(last, scale(u, rng.gen_range(0.5..4.0))));
        prev_u = Some(u);
    }
    if tip == TipKind::Track {
        let last = *pts.last().unwrap();
        pts.push(track_point(last[0] + rng.gen_range(1.0..3.0)));
    }
    pts
}

struct Kin {
    u: Vec<V3>,
    mass: Vec<f64>,
    vel: Vec<V3>,
}

/// Point velocities from y by the documented layout: v_k = v^Ĉ + L̇ u_0 + Σ_{j≤k} L_j u̇_j.
fn kin_from_y(state: &State, v_c: V3) -> Kin {
    let n = state.modes.links.len();
    let y = &state.y;
    let (mut u, mut mass, mut vel) = (vec![], vec![], vec![]);
    let mut v = v_c;
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let uk = [y[i], y[i + 1], y[i + 2]];
        let wk = [y[i + 3], y[i + 4], y[i + 5]];
        let l = if k == 0 {
            y[0]
        } else {
            state.modes.links[k].length
        };
        v = add(v, scale(wk, l));
        if k == 0 {
            v = add(v, scale(uk, y[1]));
        }
        u.push(uk);
        mass.push(if k == 0 {
            RHO * y[0]
        } else {
            state.modes.links[k].mass
        });
        vel.push(v);
    }
    Kin { u, mass, vel }
}

/// The dense KKT projection. Returns (Δv per point, μ per rod).
fn kkt_projection(k: &Kin, v_c: V3, tip: TipKind, tip_tangent: V3) -> (Vec<V3>, Vec<f64>) {
    let n = k.u.len();
    // constraint rows: (row over the 3N velocities, right-hand side)
    let mut rows: Vec<(Vec<f64>, f64)> = Vec::new();
    for j in 0..n {
        let mut r = vec![0.0; 3 * n];
        for c in 0..3 {
            r[3 * j + c] += k.u[j][c];
            if j > 0 {
                r[3 * (j - 1) + c] -= k.u[j][c];
            }
        }
        let v_prev = if j == 0 { v_c } else { k.vel[j - 1] };
        rows.push((r, -dot(sub(k.vel[j], v_prev), k.u[j])));
    }
    let tip_dirs: Vec<V3> = match tip {
        TipKind::Fixed => vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        TipKind::Track => {
            let (e1, e2) = {
                let t = tip_tangent;
                let a = if t[1].abs() < 0.9 {
                    [0.0, 1.0, 0.0]
                } else {
                    [1.0, 0.0, 0.0]
                };
                let e1 = unit(cross(t, a));
                (e1, cross(t, e1))
            };
            vec![e1, e2]
        }
        TipKind::Free => vec![],
    };
    for e in &tip_dirs {
        let mut r = vec![0.0; 3 * n];
        for c in 0..3 {
            r[3 * (n - 1) + c] = e[c];
        }
        rows.push((r, -dot(k.vel[n - 1], *e)));
    }
    let m = rows.len();
    let dim = 3 * n + m;
    let m_ref = k.mass.iter().sum::<f64>() / n as f64;
    // [M/m_ref  Jᵀ; J  0] [Δv; μ/m_ref] = [0; c]
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    let mut b = DVector::<f64>::zeros(dim);
    for j in 0..n {
        for c in 0..3 {
            a[(3 * j + c, 3 * j + c)] = k.mass[j] / m_ref;
        }
    }
    for (i, (r, rhs)) in rows.iter().enumerate() {
        for (col, &x) in r.iter().enumerate() {
            a[(3 * n + i, col)] = x;
            a[(col, 3 * n + i)] = x;
        }
        b[3 * n + i] = *rhs;
    }
    let x = a.full_piv_lu().solve(&b).expect("KKT singular");
    let dv = (0..n)
        .map(|j| [x[3 * j], x[3 * j + 1], x[3 * j + 2]])
        .collect();
    let mu = (0..n).map(|j| x[3 * n + j] * m_ref).collect();
    (dv, mu)
}

fn ke(k: &Kin) -> f64 {
    (0..k.u.len())
        .map(|j| 0.5 * k.mass[j] * dot(k.vel[j], k.vel[j]))
        .sum()
}

fn run_case(rng: &mut ChaCha8Rng, tip: TipKind, base: BaseKind, n: usize) -> f64 {
    let pts = random_points(rng, n, tip);
    let sc = scenario(&pts, tip, base);
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    state.modes.c_mode = CMode::Paying;
    // random link rates u̇ ⊥ u (|u̇| up to 5 rad/s) and a pay-out rate L̇ of 2–20 m/s
    for j in 0..n {
        let i = Y_HEAD + Y_PER_LINK * j;
        let u = [state.y[i], state.y[i + 1], state.y[i + 2]];
        let w = scale(perpendicular(rng, u), rng.gen_range(0.0..5.0));
        state.y[i + 3..i + 6].copy_from_slice(&w);
    }
    state.y[1] = rng.gen_range(2.0..20.0);
    let v_c = match base {
        BaseKind::Rest => [0.0; 3],
        BaseKind::Moving => [0.0, -4.0, 30.0],
    };
    let before = kin_from_y(&state, v_c);
    let tangent = track_tangent(pts[n][0]);
    let (dv, mu) = kkt_projection(&before, v_c, tip, tangent);

    let mut ws = Workspace::default();
    let r = arrest(&model, &mut state, &mut ws).unwrap();
    assert_eq!(state.y[1], 0.0, "L̇ must be 0 after the arrest");
    let after = kin_from_y(&state, v_c);

    let dv_max = dv.iter().map(|d| norm(*d)).fold(0.0, f64::max);
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let expect = add(before.vel[j], dv[j]);
        worst = worst.max(norm(sub(after.vel[j], expect)) / dv_max);
    }
    let mu_max = mu.iter().map(|m| m.abs()).fold(0.0, f64::max);
    worst = worst.max((r.impulse_c - mu[0]).abs() / mu_max);
    assert!(
        worst <= 1e-9,
        "{tip:?} {base:?} N={n}: arrest vs KKT {worst:e}"
    );

    // energy: KE_before − KE_after = ½ΔvᵀMΔv + μ_0 (v^Ĉ·u_0) (the last term is the platform's
    // work on the cable; it vanishes for Ĉ at rest). Tip terms vanish: a fixed tip ends at
    // rest, a TP tip moves ⊥ its constraint normals, a free tip has none.
    let ke_b = ke(&before);
    let ke_a = ke(&after);
    // engine's bookkeeping of KE equals the independent sum (1e-12: summation rounding)
    assert!((r.kinetic_energy_before - ke_b).abs() <= 1e-12 * ke_b);
    assert!((r.kinetic_energy_after - ke_a).abs() <= 1e-12 * ke_b);
    let quad: f64 = (0..n)
        .map(|j| 0.5 * before.mass[j] * dot(dv[j], dv[j]))
        .sum();
    let work = mu[0] * dot(v_c, before.u[0]);
    let lost = ke_b - ke_a;
    // the identity holds exactly for the projection; the engine's KE after carries the
    // velocity error above (≤ 1e-9 |Δv|), so its rounding is ≲ 1e-9·KE
    assert!(
        (lost - quad - work).abs() <= 1e-9 * ke_b,
        "{tip:?} {base:?}: KE lost {lost:e} vs ½ΔvᵀMΔv {quad:e} + work {work:e}"
    );
    if base == BaseKind::Rest {
        assert!(
            work == 0.0 && lost > 0.0,
            "an inelastic arrest from rest dissipates"
        );
    }
    worst
}

#[test]
fn arrest_matches_kkt_projection() {
    let mut rng = ChaCha8Rng::seed_from_u64(42);
    let mut worst: f64 = 0.0;
    let cases = [
        (TipKind::Fixed, BaseKind::Rest),
        (TipKind::Track, BaseKind::Rest),
        (TipKind::Free, BaseKind::Rest),
        (TipKind::Free, BaseKind::Moving),
    ];
    for (tip, base) in cases {
        for i in 0..15 {
            let n = match tip {
                TipKind::Fixed | TipKind::Track => 2 + i % 11,
                TipKind::Free => 1 + i % 12,
            };
            worst = worst.max(run_case(&mut rng, tip, base, n));
        }
    }
    eprintln!("arrest vs dense KKT projection: worst relative difference {worst:.2e}");
}

/// Energy check by hand on one link: a free point at the end of a single growing link with
/// L̇ = v_r along u and transverse velocity v_t loses exactly ½ m v_r² (the transverse motion
/// is untouched), and the impulse is m v_r.
#[test]
fn arrest_single_link_by_hand() {
    let pts = [[0.0, 0.0, 0.0], [1.5, 0.0, 0.0]];
    let sc = scenario(&pts, TipKind::Free, BaseKind::Rest);
    let model = Model::new(&sc).unwrap();
    let mut state = State::initial(&model);
    state.modes.c_mode = CMode::Paying;
    let (vr, wt) = (7.0, 2.0); // L̇ and |u̇| (transverse speed L|u̇| = 3 m/s)
    state.y[1] = vr;
    state.y[Y_HEAD + 4] = wt; // u̇ = (0, 2, 0) ⊥ u = (1, 0, 0)
    let m = RHO * 1.5;
    let r = arrest(&model, &mut state, &mut Workspace::default()).unwrap();
    let lost = r.kinetic_energy_before - r.kinetic_energy_after;
    // a few roundings on O(1) numbers: 1e-12 relative
    assert!(
        (lost - 0.5 * m * vr * vr).abs() <= 1e-12 * lost,
        "lost {lost}"
    );
    assert!((r.impulse_c - m * vr).abs() <= 1e-12 * m * vr);
    assert!(
        (state.y[Y_HEAD + 4] - wt).abs() <= 1e-12 * wt,
        "transverse rate kept"
    );
}
