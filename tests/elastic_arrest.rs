//! The elastic arrest (docs/physics.md): with `cable.axial_stiffness_n` (EA) the container's
//! emptying is a longitudinal impact whose peak follows the wave result Δv·√(EA·ρ), carried in
//! tension only, conserving energy; without EA the rigid arrest runs by its old code path.
//!
//! The test case: a straight cable hanging from a fixed Ĉ along n2 (free tip, no air), paid
//! out along its own axis under its weight until the container empties. The chain is straight
//! and rigid, so it moves as one body with L: its effective inertia against L is its whole
//! mass M = ρℓ (ℓ its length), every point's velocity is L̇, and after the emptying L obeys
//! the spring–mass equation M L̈ = W − k·max(0, L − L_e) with W = M g and k = EA/ℓ.

use cablesweep::dynamics::impulse::arrest;
use cablesweep::dynamics::Workspace;
use cablesweep::events::container_empty;
use cablesweep::output::{Run, TimeseriesRow};
use cablesweep::scenario::{InitialCable, PointPath, TipCondition};
use cablesweep::state::{CMode, State};
use cablesweep::{simulate, Model, RunOptions, Scenario};

const G: f64 = 9.81;
/// Links below link 0 (each 1 m), and link 0's initial length.
const TAIL_LINKS: usize = 9;
const LINK0_M: f64 = 1.0;
const CONTAINER_M: f64 = 5.0;

/// The hanging cable: Ĉ fixed at the origin, 1 + TAIL_LINKS links of 1 m straight down, at
/// rest; T̄ far below the weight, so it pays out from t = 0 and falls almost freely; splits
/// never happen (split length beyond the container), so link 0 grows from 1 m to 6 m and is
/// the elastic element.
fn hanging(ea: Option<f64>) -> Scenario {
    let mut sc = Scenario::paper_example();
    sc.name = "hanging cable paid out along its axis".into();
    sc.cable.axial_stiffness_n = ea;
    sc.environment.air_density_kg_m3 = 0.0;
    sc.environment.wind.vector_mps = Some([0.0; 3]);
    sc.platform_c.path = PointPath::Fixed { point_m: [0.0; 3] };
    sc.platform_c.container_m = CONTAINER_M;
    sc.platform_c.split_length_m = 100.0;
    sc.platform_c.tension_limit_n = 1e-3;
    sc.tip = TipCondition::Free;
    let pts: Vec<[f64; 3]> = (0..=TAIL_LINKS + 1)
        .map(|k| [0.0, -(k as f64) * LINK0_M, 0.0])
        .collect();
    sc.initial_cable = InitialCable::Polyline {
        velocities_mps: Some(vec![[0.0; 3]; pts.len()]),
        points_m: pts,
    };
    // empties at ≈ √(2·5/g) ≈ 1.0 s; the spring phase lasts π·ℓ/c ≤ 26 ms; the rebound after
    // it climbs ≈ the container's 5 m, less than L_e = 6 m, so the element never collapses
    sc.simulation.t_end_s = 1.2;
    // 0.1 ms samples: the quarter period (π/2)ℓ/c is ≥ 3.3 ms (EA = 14 kN), so the sampled peak
    // misses the true one by at most 1 − cos(π/2 · 0.05/3.3) ≈ 3e−4 relative
    sc.simulation.output_interval_s = 1e-4;
    sc.simulation.snapshot_times_s = vec![];
    sc
}

fn run(sc: &Scenario) -> Run {
    let model = Model::new(sc).unwrap();
    simulate(
        &model,
        &RunOptions {
            record: true,
            ..Default::default()
        },
    )
}

/// Whether a row's event tag ("before:a+b") is `event` ("before:b"), alone or with others
/// that fell on the same instant (the paper example's 60th split at C can coincide with the
/// emptying to the last bits).
fn is_event(tag: &str, event: &str) -> bool {
    match (tag.split_once(':'), event.split_once(':')) {
        (Some((side, kinds)), Some((want_side, want))) => {
            side == want_side && kinds.split('+').any(|k| k == want)
        }
        _ => tag == event,
    }
}

fn row<'a>(run: &'a Run, event: &str) -> &'a TimeseriesRow {
    run.timeseries
        .iter()
        .find(|r| is_event(&r.event, event))
        .unwrap_or_else(|| panic!("no {event} row"))
}

/// Index of the after:container_empty row.
fn empty_index(run: &Run) -> usize {
    run.timeseries
        .iter()
        .position(|r| is_event(&r.event, "after:container_empty"))
        .expect("the container empties")
}

#[test]
fn hanging_cable_peak_follows_the_wave_result() {
    let sc = hanging(None);
    let rho = sc.cable.linear_density_kg_m;
    for ea in [900.0, 3_000.0, 14_000.0] {
        let r = run(&hanging(Some(ea)));
        let s = &r.summary;
        assert_eq!(s.status, "ok", "EA = {ea}: {}", s.reason);
        assert!(s.container_emptied && s.container_empty_s.is_some());
        let dv = row(&r, "before:container_empty").first_link_rate_mps;
        let l_e = row(&r, "after:container_empty").first_link_m;
        // the static tension at Ĉ once it hangs from the fixed end: the whole weight
        let w = rho * G * (l_e + TAIL_LINKS as f64 * LINK0_M);
        let impact = dv * (ea * rho).sqrt();
        let estimate = w + impact;
        let peak = r.timeseries[empty_index(&r)..]
            .iter()
            .map(|x| x.tension_c_n)
            .fold(0.0, f64::max);
        // Spring–mass with the weight W: M ẍ = W − k x, x(0) = 0, ẋ(0) = Δv, peaks at
        // k x_max = W + √(W² + Δv² k M) = W + √(W² + I²) with I = Δv√(EA ρ) (k M = EA ρ).
        // Against the estimate W + I the gap is √(W² + I²) − I ≤ W²/(2I): here W ≈ 0.041 N,
        // I ≥ 4.9 N (Δv ≈ 9.9 m/s), so ≤ 1.7e−4 N, 4e−5 relative. The sampling misses ≤ 3e−4
        // (see `hanging`) and the integration error is ~rtol = 1e−6:
        // margin: 1e−3 bounds it all, inside the 5 % the issue asks.
        assert!(w < 0.01 * impact, "W = {w} N not ≪ I = {impact} N");
        let rel = (peak - estimate).abs() / estimate;
        eprintln!("EA = {ea} N: Δv = {dv} m/s, W = {w} N, peak {peak} N, W + Δv√(EAρ) = {estimate} N ({rel:.2e})");
        assert!(
            rel < 1e-3,
            "EA = {ea} N: peak {peak} N, estimate W + Δv√(EAρ) = {w} + {impact} N ({rel:.2e})"
        );
        // the elastic arrest applies no impulse
        assert_eq!(s.arrest_impulse_n_s, 0.0);
        assert_eq!(s.arrest_energy_loss_j, 0.0);
        // and the peak is the summary's
        assert!((s.max_tension_after_empty_n.unwrap() - peak).abs() <= 1e-12 * peak);
        // the payout counts the container's whole content (located to ≤ L̇·tol ≈ 1e−8 m)
        assert!(
            (s.payout_c_m - CONTAINER_M).abs() < 1e-6,
            "{}",
            s.payout_c_m
        );
    }
}

#[test]
fn tension_at_c_never_negative_after_the_emptying() {
    let r = run(&hanging(Some(900.0)));
    assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
    let i = empty_index(&r);
    let l_e = r.timeseries[i].first_link_m;
    let after = &r.timeseries[i..];
    for x in after {
        assert!(
            x.tension_c_n >= 0.0,
            "t = {}: T_C = {}",
            x.t_s,
            x.tension_c_n
        );
    }
    // the case has a slack phase (the rebound lifts the cable: L < L_e), where a compression-
    // carrying element would push; tension-only carries exactly nothing there
    let slack: Vec<_> = after.iter().filter(|x| x.first_link_m < l_e).collect();
    assert!(slack.len() > 100, "only {} slack rows", slack.len());
    assert!(slack.iter().all(|x| x.tension_c_n == 0.0));
}

#[test]
fn energy_is_conserved_through_the_impact() {
    // No air, no drag, the chain moves with L alone: E = ½ M L̇² − M g L + ½ k max(0, L − L_e)²
    // (up to a constant) from the timeseries' L and L̇, with M = ρℓ and k = EA/ℓ derived
    // above, none of it from the engine's energy bookkeeping.
    let ea = 3_000.0;
    let mut sc = hanging(Some(ea));
    // The rows between steps are cubic Hermite interpolants, in error by ~(ωh)⁴/384 of the
    // motion (ω = c/ℓ ≈ 220 /s): the step the integrator carries over from the free fall
    // (≈ 2.4 ms) makes that 2e−4 inside the first spring step although its end is accurate
    // to rtol. Steps ≤ 0.2 ms make the interpolation error ~1e−8, below the integration's.
    sc.simulation.max_step_s = 2e-4;
    let rho = sc.cable.linear_density_kg_m;
    let r = run(&sc);
    assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
    let i = empty_index(&r);
    let l_e = r.timeseries[i].first_link_m;
    let ell = l_e + TAIL_LINKS as f64 * LINK0_M;
    let (m, k) = (rho * ell, ea / ell);
    let energy = |x: &TimeseriesRow| {
        let l = x.first_link_m;
        0.5 * m * x.first_link_rate_mps.powi(2) - m * G * l + 0.5 * k * (l - l_e).max(0.0).powi(2)
    };
    let e0 = energy(&r.timeseries[i]);
    let kinetic = 0.5 * m * r.timeseries[i].first_link_rate_mps.powi(2);
    // the stored energy must really have been exercised: the spring takes the kinetic energy
    let stored_max = r.timeseries[i..]
        .iter()
        .map(|x| 0.5 * k * (x.first_link_m - l_e).max(0.0).powi(2))
        .fold(0.0, f64::max);
    assert!(stored_max > 0.9 * kinetic, "{stored_max} vs {kinetic}");
    let worst = r.timeseries[i..]
        .iter()
        .map(|x| (energy(x) - e0).abs())
        .fold(0.0, f64::max);
    // Kutta–Merson holds each step's error to rtol·|y| (rtol = 1e−6): an error δ in L̇ ≈ 10 m/s
    // moves E by M L̇ δ, ~2 rtol of the kinetic energy per step, and accurate steps' errors
    // largely cancel (measured: 3 rtol over the ~10³ steps). 100 rtol leaves a factor 30 for
    // other step sequences, while a missing ½kx² term (≈ the whole kinetic energy at the peak)
    // or any dissipation in the element (≥ 1 %) exceeds it by 10² to 10⁴.
    let rtol = sc.simulation.rtol;
    eprintln!("energy drift {worst:e} J of the kinetic {kinetic:e} J");
    assert!(
        worst <= 100.0 * rtol * kinetic,
        "energy drift {worst:e} J of {kinetic:e} J"
    );
}

#[test]
fn rigid_and_elastic_agree_until_the_emptying() {
    // EA changes nothing before the emptying: every row up to the before:container_empty
    // one is bit-identical to the rigid run's (a leak of EA into the paying mode fails this)
    let rigid = run(&hanging(None));
    let elastic = run(&hanging(Some(900.0)));
    let n = rigid
        .timeseries
        .iter()
        .position(|r| is_event(&r.event, "before:container_empty"))
        .unwrap();
    assert!(n > 1000);
    assert_eq!(rigid.timeseries[..=n], elastic.timeseries[..=n]);
    // the rigid run stops L̇ by an impulse (M Δv) and then hangs at rest at L_e
    let dv = rigid.timeseries[n].first_link_rate_mps;
    let l_e = rigid.timeseries[n + 1].first_link_m;
    let m = hanging(None).cable.linear_density_kg_m * (l_e + TAIL_LINKS as f64);
    let s = &rigid.summary;
    // round-off of the impulse solve: 1e−9 relative
    assert!((s.arrest_impulse_n_s - m * dv).abs() <= 1e-9 * m * dv);
    // … and then hangs at rest: the tension at Ĉ is the whole weight (a wrong mass or base
    // condition in the exhausted mode breaks it); rounding of the solve: 1e−12 relative
    let w = m * G;
    for r in &rigid.timeseries[n + 1..] {
        assert!(
            (r.tension_c_n - w).abs() <= 1e-12 * w,
            "t = {}: T_C = {} N, weight {w} N",
            r.t_s,
            r.tension_c_n
        );
    }
    for r in &rigid.timeseries[n + 1..] {
        // L is held exactly; the grid rows are Hermite interpolants whose weights sum to 1
        // only to rounding: 4 ulp
        assert!(
            r.first_link_rate_mps == 0.0
                && (r.first_link_m - l_e).abs() <= 4.0 * f64::EPSILON * l_e,
            "t = {}: L = {} (L_e = {l_e}), L̇ = {} ({})",
            r.t_s,
            r.first_link_m,
            r.first_link_rate_mps,
            r.event
        );
    }
}

/// Everything of a run but its wall-clock time, as text: Rust's `{:?}` writes each f64 as
/// its shortest round-trip form, so equal texts mean bit-identical numbers (NaN included,
/// which `==` would not equate).
fn outputs(mut r: Run) -> String {
    r.summary.wall_s = 0.0;
    format!("{r:?}")
}

#[test]
fn without_emptying_ea_changes_nothing_bit_for_bit() {
    // The paper example with EA absent, and with EA set but a container that never empties
    // (the mission pays out ≈ 57 m): identical summaries, timeseries, events, snapshots,
    // links. Any read of EA outside the emptying (a stiffness term in the paying mode, say)
    // breaks the equality.
    let mut base = Scenario::paper_example();
    base.platform_c.container_m = 1e4;
    let mut with_ea = base.clone();
    with_ea.cable.axial_stiffness_n = Some(900.0);
    let a = run(&base);
    let b = run(&with_ea);
    let s = &a.summary;
    assert_eq!(s.status, "ok", "{}", s.reason);
    assert!(!s.container_emptied && s.payout_c_m > 0.0);
    assert!(
        outputs(a.clone()) == outputs(b),
        "EA leaked into a run that never empties"
    );
    // the peaks kept apart: a run that never empties has every peak before the emptying
    assert_eq!(s.max_tension_before_empty_n, s.max_tension_n);
    assert_eq!(s.max_tension_after_empty_n, None);
}

/// The hanging cable's initial state put into the paying mode mid-growth: link 0 grown by
/// 0.3 m, moving out at 7 m/s (every point moves along the line with L̇).
fn paying_state(model: &Model) -> State {
    let mut st = State::initial(model);
    st.modes.c_mode = CMode::Paying;
    st.modes.links[0].length = st.y[0] - 0.3;
    st.modes.payout_committed = 4.7;
    st.y[1] = 7.0;
    st
}

#[test]
fn without_ea_the_emptying_is_the_old_rigid_arrest() {
    // `container_empty` with EA absent against the old code path spelt out: the impulse
    // projection, the growth committed, L fixed for good; bit for bit on the whole state
    let model = Model::new(&hanging(None)).unwrap();
    let mut ws = Workspace::default();
    let mut new = paying_state(&model);
    let a = container_empty(&model, &mut new, &mut ws).unwrap();
    let mut old = paying_state(&model);
    let b = arrest(&model, &mut old, &mut Workspace::default()).unwrap();
    let l = old.y[0];
    old.modes.payout_committed += l - old.modes.links[0].length;
    old.modes.links[0].length = l;
    old.modes.links[0].mass = model.rho * l;
    old.modes.links[0].drag_length = l;
    old.modes.c_mode = CMode::Exhausted;
    assert_eq!(format!("{new:?}"), format!("{old:?}"));
    assert_eq!(a, b);
    assert!(a.impulse_c > 0.0);
}

#[test]
fn the_elastic_arrest_matches_the_element_to_the_chain() {
    // With EA: no velocity change, link 0 becomes the element of rest length L_e = L with its
    // mass ρL_e frozen, the payout committed, and k = EA·ρ/M_eff with M_eff = ρℓ, the whole
    // straight chain's mass (it moves rigidly with L); rounding of two solves: 1e−12
    let ea = 900.0;
    let model = Model::new(&hanging(Some(ea))).unwrap();
    let mut ws = Workspace::default();
    let before = paying_state(&model);
    let mut st = before.clone();
    let a = container_empty(&model, &mut st, &mut ws).unwrap();
    assert_eq!(st.modes.c_mode, CMode::Elastic);
    assert_eq!(st.y, before.y, "the elastic arrest changes no velocity");
    assert_eq!((a.impulse_c, a.dissipated), (0.0, 0.0));
    let l = before.y[0];
    assert_eq!(st.modes.elastic_rest_length_m, l);
    assert_eq!(st.modes.links[0].length, l);
    assert_eq!(st.modes.links[0].mass, model.rho * l);
    assert!((st.modes.payout_committed - 5.0).abs() <= 1e-14);
    assert!((st.payout_c() - 5.0).abs() <= 1e-14);
    let ell = l + TAIL_LINKS as f64 * LINK0_M;
    let k = ea / ell;
    assert!(
        (st.modes.elastic_stiffness_n_per_m - k).abs() <= 1e-12 * k,
        "k = {} N/m, expected EA/ℓ = {k}",
        st.modes.elastic_stiffness_n_per_m
    );
    // tension only: slack carries nothing, stretch carries k·x
    assert_eq!(st.modes.elastic_tension(l - 0.1), 0.0);
    assert!((st.modes.elastic_tension(l + 0.01) - 0.01 * k).abs() <= 1e-12 * k);
}

#[test]
fn paper_example_peaks_kept_apart() {
    // The paper example empties its 60 m container at ≈ 2 s while paying out at ≈ 74 m/s.
    // Rigid: the arrest's impulse leaves a velocity field whose tension is an artefact far
    // above anything before (the paying-out tension is T̄ = 4 N, a few N more in the far
    // links). Elastic (EA = 900 N): the impact peak is at least the wave result Δv√(EAρ) (the
    // spring starts unstretched and the platforms keep pulling) and an order of magnitude
    // below the rigid artefact.
    let rigid = run(&Scenario::paper_example());
    let mut sc = Scenario::paper_example();
    sc.cable.axial_stiffness_n = Some(900.0);
    let elastic = run(&sc);
    for r in [&rigid, &elastic] {
        assert_eq!(r.summary.status, "ok", "{}", r.summary.reason);
        assert!(r.summary.container_emptied);
    }
    let (s, e) = (&rigid.summary, &elastic.summary);
    let rigid_after = s.max_tension_after_empty_n.unwrap();
    assert!(
        s.max_tension_before_empty_n < 10.0,
        "{}",
        s.max_tension_before_empty_n
    );
    assert!(rigid_after > 10.0 * s.max_tension_before_empty_n);
    assert_eq!(s.max_tension_n, rigid_after);
    // EA changes nothing before the emptying
    assert_eq!(e.max_tension_before_empty_n, s.max_tension_before_empty_n);
    assert_eq!(e.container_empty_s, s.container_empty_s);
    let dv = row(&elastic, "before:container_empty").first_link_rate_mps;
    let wave = dv * (900.0 * sc.cable.linear_density_kg_m).sqrt();
    let after = e.max_tension_after_empty_n.unwrap();
    eprintln!("rigid {rigid_after} N, elastic {after} N, Δv = {dv} m/s, Δv√(EAρ) = {wave} N");
    assert!(after >= wave && after < 0.1 * rigid_after);
}

#[test]
fn a_collapsing_end_element_fails_the_run() {
    // Splits every 0.5 m leave an end element L_e < 0.5 m at the emptying, while the rebound
    // lifts the cable by about the container's 5 m: L falls below 1e−3·L_e and the run fails
    // with its reason, after the impact (the spring phase lasts π·ℓ/c ≈ 26 ms)
    let mut sc = hanging(Some(900.0));
    sc.platform_c.split_length_m = 0.5;
    let r = run(&sc);
    let s = &r.summary;
    assert_eq!(s.status, "failed");
    assert!(
        s.reason
            .starts_with("elastic end element collapsed at t = "),
        "{}",
        s.reason
    );
    let t_empty = s.container_empty_s.unwrap();
    assert!(s.t_end_s > t_empty + 0.026, "{} vs {t_empty}", s.t_end_s);
    assert!(s.links_c > 0);
}
