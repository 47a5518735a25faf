//! The drag law (docs/scenario.md "Drag"): D = ½ ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t),
//! w = V_wind − v, against closed forms written out here for a straight link along n1: in a
//! cross-wind only the normal term acts, in an axial wind only the tangential one, at an angle
//! φ both with |w_n| = W sin φ, |w_t| = W cos φ. Checked on `loads::drag` itself and through
//! `dynamics::evaluate` (one link, free tip at rest, C fixed, no gravity), where the tip's
//! acceleration and the link tension must carry exactly that force.
//!
//! Tolerance 1e−12 relative: each expected value is a handful of products of O(1) factors
//! (a few ulps each); the engine's path adds a dot product and a norm of the same size, and
//! the one-link solve a division — far below 1e−12, far above any real law error (a wrong
//! coefficient, π missing, |w_t| from the wrong vector, the wrong length: ≥ 1e−2).

use cablesweep::dynamics::loads::drag;
use cablesweep::dynamics::{evaluate, Workspace};
use cablesweep::model::{Model, TipMode};
use cablesweep::scenario::Scenario;
use cablesweep::state::{CMode, Link, Modes, Origin, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{PathCurve, Vec3};

const TOL: f64 = 1e-12;

/// The paper's cable and air (ρ_air, d, C_n, C_t from the example), wind `wind`.
fn model(wind: Vec3) -> Model {
    let mut m = Model::new(&Scenario::paper_example()).unwrap();
    assert!(m.air_density > 0.0 && m.drag_normal > 0.0 && m.drag_tangential > 0.0);
    m.wind = wind;
    m
}

fn close(got: Vec3, want: Vec3) {
    let err = (got - want).norm() / want.norm().max(1e-300);
    assert!(err <= TOL, "got {got:?} want {want:?} (rel {err:.2e})");
}

/// ½ ρ_air d L, the dynamic-pressure factor, from the model's fields.
fn q(m: &Model, len: f64) -> f64 {
    0.5 * m.air_density * m.diameter * len
}

#[test]
fn cross_wind_gives_the_normal_law_only() {
    let (wind_mps, len_m) = (20.0, 0.7);
    let m = model(Vec3::new(0.0, 0.0, wind_mps));
    let got = drag(&m, &Vec3::x(), len_m, &Vec3::zeros());
    let want = Vec3::z() * (q(&m, len_m) * m.drag_normal * wind_mps * wind_mps);
    close(got, want);
}

#[test]
fn axial_wind_gives_the_tangential_law_only() {
    let (wind_mps, len_m) = (20.0, 0.7);
    // along +u and against it: the force follows the relative wind (|w_t| w_t is odd)
    for sign in [1.0, -1.0] {
        let m = model(Vec3::new(sign * wind_mps, 0.0, 0.0));
        let got = drag(&m, &Vec3::x(), len_m, &Vec3::zeros());
        let want = Vec3::x()
            * (sign
                * q(&m, len_m)
                * std::f64::consts::PI
                * m.drag_tangential
                * wind_mps
                * wind_mps);
        close(got, want);
    }
}

#[test]
fn oblique_relative_wind_splits_by_the_angle() {
    // wind W at φ from the link in the n1–n3 plane, and the point moving at v: the law sees
    // only the relative wind V − v, here chosen as that oblique W.
    let (w_mps, phi, len_m) = (13.0f64, 0.6f64, 1.3);
    let v = Vec3::new(2.0, -1.0, 4.0);
    let rel = Vec3::new(phi.cos(), 0.0, phi.sin()) * w_mps;
    let m = model(rel + v);
    let got = drag(&m, &Vec3::x(), len_m, &v);
    let want = (Vec3::z() * (m.drag_normal * (w_mps * phi.sin()).powi(2))
        + Vec3::x() * (std::f64::consts::PI * m.drag_tangential * (w_mps * phi.cos()).powi(2)))
        * q(&m, len_m);
    close(got, want);
}

/// One link Ĉ → P_1 along n1, at rest, C fixed at the origin and holding, tip free, no
/// gravity: `evaluate`'s dy and its tension. Ĉ's link (link 0, the one that grows while C
/// pays out) drags over its current length L = y[0], not the stored drag length (rhs.rs), so
/// the stored one is set to something else to catch a mix-up.
fn one_link(m: &mut Model, len_m: f64) -> (Vec<f64>, f64) {
    let drag_len_m = 0.8 * len_m;
    m.c_path = PathCurve::Fixed(Vec3::zeros());
    m.gravity = Vec3::zeros();
    m.tip = TipMode::Free;
    m.bending_stiffness = 0.0;
    m.bending_damping = 0.0;
    let mut y = vec![0.0; Y_HEAD + Y_PER_LINK];
    y[0] = len_m;
    y[Y_HEAD..Y_HEAD + 3].copy_from_slice(Vec3::x().as_slice());
    let state = State {
        t: 0.0,
        y: y.clone(),
        modes: Modes {
            links: vec![Link {
                id: 0,
                origin: Origin::Initial,
                released_s: 0.0,
                length: len_m,
                mass: m.rho * len_m,
                drag_length: drag_len_m,
            }],
            c_mode: CMode::Holding,
            p_connected: false,
            released_p: 0,
            released_c: 0,
            payout_committed: 0.0,
            tip_hint: 0.0,
            next_id: 1,
            elastic_rest_length_m: 0.0,
            elastic_stiffness_n_per_m: 0.0,
            line: None,
        },
    };
    let mut dy = vec![0.0; y.len()];
    let ev = evaluate(
        m,
        &state.modes,
        0.0,
        &y,
        &mut dy,
        &mut Workspace::default(),
        m.solver,
    )
    .unwrap();
    (dy, ev.tension_c)
}

#[test]
fn a_straight_link_in_a_cross_wind_turns_at_the_drag_over_its_mass() {
    // P_1 = L u, at rest: the normal force F turns the link, m L ẇ = F (no tension: nothing
    // pulls along u).
    let (wind_mps, len_m) = (20.0, 0.9);
    let mut m = model(Vec3::new(0.0, 0.0, wind_mps));
    let (dy, tension_n) = one_link(&mut m, len_m);
    let force_n = q(&m, len_m) * m.drag_normal * wind_mps * wind_mps;
    let mass_kg = m.rho * len_m;
    let w_dot = Vec3::new(dy[Y_HEAD + 3], dy[Y_HEAD + 4], dy[Y_HEAD + 5]);
    close(w_dot, Vec3::z() * (force_n / (mass_kg * len_m)));
    // u̇ = w = 0; the tension is zero up to the solve's rounding of O(F)
    assert_eq!(&dy[Y_HEAD..Y_HEAD + 3], &[0.0; 3]);
    assert!(tension_n.abs() <= TOL * force_n, "{tension_n}");
}

#[test]
fn a_straight_link_in_an_axial_wind_holds_the_drag_as_tension() {
    // the tangential force F along +u is carried by the link: T = F, no turning
    let (wind_mps, len_m) = (20.0, 0.9);
    let mut m = model(Vec3::new(wind_mps, 0.0, 0.0));
    let (dy, tension_n) = one_link(&mut m, len_m);
    let force_n = q(&m, len_m) * std::f64::consts::PI * m.drag_tangential * wind_mps * wind_mps;
    assert!(
        (tension_n - force_n).abs() <= TOL * force_n,
        "tension {tension_n} want {force_n}"
    );
    let w_dot = Vec3::new(dy[Y_HEAD + 3], dy[Y_HEAD + 4], dy[Y_HEAD + 5]);
    // ẇ ≈ 0 to rounding relative to the acceleration scale F/(m L)
    assert!(
        w_dot.norm() <= TOL * force_n / (m.rho * len_m * len_m),
        "{w_dot:?}"
    );
}
