//! The emptying with and without EA (docs/physics.md; the elastic line itself is tested in
//! tests/elastic_line.rs): with `cable.axial_stiffness_n` (EA) the chain becomes the elastic
//! line at the emptying, without a jump, carrying tension only; without EA the rigid arrest
//! runs by its old code path. The single-spring tests of issue 11 that asserted its peak
//! formula, its element and its "collapse" failure are replaced by the line's (issue 17).
//!
//! The test case: a straight cable hanging from a fixed Ĉ along n2 (free tip, no air), paid
//! out along its own axis under its weight until the container empties.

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
    // the case has a slack phase (the rebound lifts the cable off C), where a compression-
    // carrying line would push; tension-only carries exactly nothing there, and the slack is
    // recorded per link (links.csv slack_s)
    let slack = after.iter().filter(|x| x.tension_c_n == 0.0).count();
    assert!(slack > 100, "only {slack} slack rows");
    let _ = l_e;
    assert!(r.links.iter().any(|l| l.slack_s > 0.0));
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
fn the_emptying_turns_the_chain_into_the_line_without_a_jump() {
    // With EA: no impulse, the payout committed, and the line's nodes where the chain's
    // points are, moving as they do: the straight chain moves rigidly with L (every point at
    // L̇ along it), link 0 (6 m) cut into 0.5 m segments and the 1 m tail links into 2 each;
    // rounding: 1e−12
    let ea = 900.0;
    let model = Model::new(&hanging(Some(ea))).unwrap();
    let mut ws = Workspace::default();
    let before = paying_state(&model);
    let mut st = before.clone();
    let a = container_empty(&model, &mut st, &mut ws).unwrap();
    assert_eq!(st.modes.c_mode, CMode::ElasticLine);
    assert_eq!((a.impulse_c, a.dissipated), (0.0, 0.0));
    assert_eq!(a.kinetic_energy_before, a.kinetic_energy_after);
    assert!((st.modes.payout_committed - 5.0).abs() <= 1e-14);
    assert!((st.payout_c() - 5.0).abs() <= 1e-14);
    let line = st.modes.line.as_ref().unwrap();
    let l = before.y[0];
    assert_eq!(line.n_nodes(), (l / 0.5).round() as usize + 2 * TAIL_LINKS);
    let dv = before.y[1];
    for j in 0..line.n_nodes() {
        let i = 2 + 6 * j;
        let (x, v) = (&st.y[i..i + 3], &st.y[i + 3..i + 6]);
        // the chain hangs along −n2 from the origin
        assert!(x[0].abs() < 1e-12 && x[2].abs() < 1e-12 && x[1] < 0.0);
        assert!(
            (v[1] + dv).abs() <= 1e-12 * dv && v[0].abs() < 1e-12,
            "node {j}: v = {v:?}, L̇ = {dv}"
        );
    }
    // the masses are the chain's: ρ(ℓ) in all
    let total: f64 = line.mass_kg.iter().sum();
    let ell = l + TAIL_LINKS as f64 * LINK0_M;
    assert!((total - model.rho * ell).abs() <= 1e-12 * total);
}

#[test]
fn paper_example_peaks_kept_apart() {
    // The paper example empties its 60 m container at ≈ 2 s while paying out at ≈ 74 m/s.
    // Rigid: the arrest's impulse leaves a velocity field whose tension is an artefact far
    // above anything before (the paying-out tension is T̄ = 4 N, a few N more in the far
    // links). Elastic (EA = 900 N): the impact peak is at least the wave result Δv√(EAρ) (on
    // top of the T̄ the line starts with) and an order of magnitude below the rigid artefact.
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
fn a_rebound_past_the_end_element_runs_on() {
    // The old single spring failed this run ("elastic end element collapsed at t = …", its
    // end element L_e < 0.5 m lifted by the ≈ 5 m rebound): in the elastic line the rebound
    // is slack, a state, and the run reaches its end
    let mut sc = hanging(Some(900.0));
    sc.platform_c.split_length_m = 0.5;
    let r = run(&sc);
    let s = &r.summary;
    assert_eq!(s.status, "ok", "{}", s.reason);
    assert!(s.container_emptied);
    assert!((s.t_end_s - sc.simulation.t_end_s).abs() < 1e-9);
    assert!(s.links_c > 0);
    assert!(r.links.iter().any(|l| l.slack_s > 0.0));
}
