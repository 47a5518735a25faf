//! Discrete events of a deployment: their event functions g (an event fires when g crosses
//! zero upwards) and what each does to the state: release at P (§B), split at C (§C,
//! Eqs. 53–59), payout start/stop (freeze), container empty (arrest), disconnections
//! (comments 2 and 3).

use crate::dynamics::elastic_line;
use crate::dynamics::impulse::{arrest, kinetic_energy, Arrest};
use crate::dynamics::rhs::{evaluate_with_base, kinematics};
use crate::dynamics::{evaluate, Base, Evaluation, Singular, Workspace};
use crate::model::{Model, TipMode};
use crate::scenario::SolverChoice;
use crate::state::{CMode, Link, Origin, State, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{track_frame, Vec3};

/// Every kind of event a run records, the same on both backends: the discriminant is the
/// kernel's code (`EV_*` for the state events, `REC_*` for the others: src/backend/gpu/codes.rs,
/// generated into the composed kernel; tests/event_kinds.rs checks the two agree); the name
/// (events.csv `kind`) is given at the output boundary only, by [`EventKind::name`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum EventKind {
    ReleaseP = 0,
    SplitC = 1,
    ContainerEmpty = 2,
    PayoutStop = 3,
    PayoutStart = 4,
    /// The payout decision stopped the payout (L̇ reached 0 and holding needs ≤ T̄).
    PayoutFreeze = 5,
    DisconnectC = 6,
    DisconnectP = 7,
}

impl EventKind {
    pub const ALL: [EventKind; 8] = [
        EventKind::ReleaseP,
        EventKind::SplitC,
        EventKind::ContainerEmpty,
        EventKind::PayoutStop,
        EventKind::PayoutStart,
        EventKind::PayoutFreeze,
        EventKind::DisconnectC,
        EventKind::DisconnectP,
    ];

    pub fn name(self) -> &'static str {
        match self {
            EventKind::ReleaseP => "release_p",
            EventKind::SplitC => "split_c",
            EventKind::ContainerEmpty => "container_empty",
            EventKind::PayoutStop => "payout_stop",
            EventKind::PayoutStart => "payout_start",
            EventKind::PayoutFreeze => "payout_freeze",
            EventKind::DisconnectC => "disconnect_c",
            EventKind::DisconnectP => "disconnect_p",
        }
    }

    /// The kernel's code of the kind.
    pub fn code(self) -> u32 {
        self as u32
    }

    /// The kind of a kernel code (None: no such kind).
    pub fn from_code(code: u32) -> Option<EventKind> {
        EventKind::ALL.get(code as usize).copied()
    }
}

impl std::fmt::Display for EventKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The state events: located by root finding on their event functions g, in the order they
/// are applied when several fall on one instant (a split before the arrest that coincides
/// with it).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum StateEvent {
    ReleaseP,
    SplitC,
    ContainerEmpty,
    PayoutStop,
    PayoutStart,
}

impl StateEvent {
    pub const ALL: [StateEvent; 5] = [
        StateEvent::ReleaseP,
        StateEvent::SplitC,
        StateEvent::ContainerEmpty,
        StateEvent::PayoutStop,
        StateEvent::PayoutStart,
    ];

    /// The kind it is recorded as.
    pub fn kind(self) -> EventKind {
        match self {
            StateEvent::ReleaseP => EventKind::ReleaseP,
            StateEvent::SplitC => EventKind::SplitC,
            StateEvent::ContainerEmpty => EventKind::ContainerEmpty,
            StateEvent::PayoutStop => EventKind::PayoutStop,
            StateEvent::PayoutStart => EventKind::PayoutStart,
        }
    }

    pub fn name(self) -> &'static str {
        self.kind().name()
    }
}

/// Tip position from (t, y): Ĉ(t) + Σ L_n u_n (the elastic line: its last node).
pub fn tip_position(model: &Model, state: &State, t: f64, y: &[f64]) -> Vec3 {
    if state.modes.line.is_some() {
        return elastic_line::tip_position(&state.modes, y);
    }
    let mut p = model.c_path.eval(t).pos;
    for k in 0..state.modes.n_links() {
        let i = Y_HEAD + Y_PER_LINK * k;
        let len = if k == 0 {
            y[0]
        } else {
            state.modes.links[k].length
        };
        p += Vec3::new(y[i], y[i + 1], y[i + 2]) * len;
    }
    p
}

/// Whether the event can happen in the current mode.
pub fn is_active(model: &Model, state: &State, kind: StateEvent) -> bool {
    match kind {
        StateEvent::ReleaseP => model.tip == TipMode::Track && state.modes.p_connected,
        StateEvent::SplitC | StateEvent::ContainerEmpty | StateEvent::PayoutStop => {
            state.modes.c_mode == CMode::Paying
        }
        StateEvent::PayoutStart => {
            state.modes.c_mode == CMode::Holding && state.payout_c() < model.container
        }
    }
}

/// The event function g(t, y); `eval` is the evaluation at (t, y) (for the tension at Ĉ).
pub fn event_function(
    model: &Model,
    state: &State,
    kind: StateEvent,
    t: f64,
    y: &[f64],
    eval: &Evaluation,
) -> f64 {
    match kind {
        // chord criterion |P̄ − P_N2| = L_next (§B)
        StateEvent::ReleaseP => {
            let (s, _) = model.release_param(t);
            let release = model.track.eval(s).pos;
            (release - tip_position(model, state, t, y)).norm()
                - model.scheduled_length(state.modes.released_p)
        }
        StateEvent::SplitC => y[0] - (state.modes.links[0].length + model.split_length),
        StateEvent::ContainerEmpty => {
            state.modes.payout_committed + y[0] - state.modes.links[0].length - model.container
        }
        StateEvent::PayoutStop => -y[1],
        StateEvent::PayoutStart => eval.tension_c - model.tension_limit,
    }
}

/// Why a discrete event could not be applied.
#[derive(Debug, Clone, PartialEq)]
pub enum EventError {
    Capacity(usize),
    Singular(Singular),
    /// The elastic arrest's effective inertia M_eff (kg) is not finite and positive.
    ElasticInertia(f64),
}

impl From<Singular> for EventError {
    fn from(s: Singular) -> Self {
        EventError::Singular(s)
    }
}

fn new_link(state: &mut State, origin: Origin, length: f64, mass: f64) -> Link {
    let id = state.modes.next_id;
    state.modes.next_id += 1;
    Link {
        id,
        origin,
        released_s: state.t,
        length,
        mass,
        drag_length: length,
    }
}

/// §B: a new link from the tip to P̄, its end on TP with the velocity of Eq. 40 projected on the
/// track (Eqs. 42–43, corrected sign, in vector form): impulse-free, no other velocity changes.
pub fn release_p(model: &Model, state: &mut State, ws: &mut Workspace) -> Result<(), EventError> {
    if state.modes.n_links() + 1 > model.sim.max_links {
        return Err(EventError::Capacity(model.sim.max_links));
    }
    let len = model.scheduled_length(state.modes.released_p);
    if state.modes.line.is_some() {
        let link = new_link(state, Origin::P, len, model.rho * len);
        elastic_line::release_p(model, &mut state.modes, link, state.t, &mut state.y)?;
        state.modes.released_p += 1;
        return Ok(());
    }
    let y = state.y.clone();
    kinematics(model, &state.modes, state.t, &y, ws);
    let n = state.modes.n_links();
    let (tip, v_tip) = (ws.pos[n - 1], ws.vel[n - 1]);
    let (s, _) = model.release_param(state.t);
    let jet = model.track.eval(s);
    let u = (jet.pos - tip).normalize();
    let (nt, _, _) = track_frame(&jet.d1);
    let y_dot = nt.dot(&u);
    if y_dot.abs() < 1e-12 {
        return Err(EventError::Singular(Singular::ReleasedPerpendicular));
    }
    let v_new = nt * (v_tip.dot(&u) / y_dot);
    let w = (v_new - v_tip) / len;
    let link = new_link(state, Origin::P, len, model.rho * len);
    state.modes.links.push(link);
    state.y.extend_from_slice(u.as_slice());
    state.y.extend_from_slice(w.as_slice());
    state.modes.released_p += 1;
    state.modes.tip_hint = s;
    Ok(())
}

/// §C, Eqs. 53–59: the growing first link (length L = nominal + split) splits into a new first
/// link of the split length at Ĉ, growing at the same L̇, and the old link at its nominal
/// length; both keep u and ω, so no velocity changes.
pub fn split_c(model: &Model, state: &mut State) -> Result<(), EventError> {
    if state.modes.n_links() + 1 > model.sim.max_links {
        return Err(EventError::Capacity(model.sim.max_links));
    }
    let l = state.y[0];
    // the growth actually paid out since the nominal length (the split fires ≤ L̇·tol late)
    let paid = l - state.modes.links[0].length;
    let old_len = l - model.split_length;
    state.modes.links[0].length = old_len;
    state.modes.links[0].mass = model.rho * old_len;
    state.modes.links[0].drag_length = old_len;
    let link = new_link(
        state,
        Origin::C,
        model.split_length,
        model.rho * model.split_length,
    );
    state.modes.links.insert(0, link);
    let uw: Vec<f64> = state.y[Y_HEAD..Y_HEAD + Y_PER_LINK].to_vec();
    state.y.splice(Y_HEAD..Y_HEAD, uw);
    state.y[0] = model.split_length;
    state.modes.payout_committed += paid;
    state.modes.released_c += 1;
    Ok(())
}

/// Leaves the paying mode: the growth of the first link so far is committed and its current
/// length becomes its nominal length.
fn commit_growth(model: &Model, state: &mut State) {
    let l = state.y[0];
    state.modes.payout_committed += l - state.modes.links[0].length;
    state.modes.links[0].length = l;
    state.modes.links[0].mass = model.rho * l;
    state.modes.links[0].drag_length = l;
}

/// The tension holding L fixed would need now (L̇ taken as 0).
pub fn holding_tension(model: &Model, state: &State, ws: &mut Workspace) -> Result<f64, Singular> {
    let mut probe = state.clone();
    probe.modes.c_mode = CMode::Holding;
    probe.y[1] = 0.0;
    let mut dy = vec![0.0; probe.y.len()];
    let y = probe.y.clone();
    let e = evaluate(
        model,
        &probe.modes,
        probe.t,
        &y,
        &mut dy,
        ws,
        SolverChoice::Stable,
    )?;
    Ok(e.tension_c)
}

/// What a payout decision did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PayoutChange {
    None,
    Started,
    Stopped,
}

/// A located upward crossing of T̄ by the tension at Ĉ (the payout-start event) lands where
/// T_C − T̄ is zero to rounding, and the decision's probe (stable solver) can round just
/// below it: within this relative margin the crossing decides, or payout would start only at
/// the next level check, a step later (the tension is rising there, so no chatter).
pub const CROSSING_MARGIN: f64 = 1e-9;

/// Payout decision (re-evaluated after every event and whenever L̇ reaches 0): pay out if and
/// only if holding L would need more than T̄ (more than T̄(1 − `CROSSING_MARGIN`) when the
/// payout-start crossing was just located: `crossing`).
pub fn decide_payout(
    model: &Model,
    state: &mut State,
    ws: &mut Workspace,
    crossing: bool,
) -> Result<PayoutChange, Singular> {
    let undecided = match state.modes.c_mode {
        CMode::Holding => true,
        CMode::Paying => state.y[1] <= 0.0,
        CMode::Exhausted | CMode::Disconnected | CMode::Elastic | CMode::ElasticLine => false,
    };
    if !undecided {
        return Ok(PayoutChange::None);
    }
    let limit = if crossing {
        model.tension_limit * (1.0 - CROSSING_MARGIN)
    } else {
        model.tension_limit
    };
    let pay = holding_tension(model, state, ws)? > limit
        && (state.modes.c_mode == CMode::Paying || state.payout_c() < model.container);
    Ok(match (state.modes.c_mode, pay) {
        (CMode::Holding, true) => {
            state.modes.c_mode = CMode::Paying;
            state.y[1] = 0.0;
            PayoutChange::Started
        }
        (CMode::Paying, false) => {
            commit_growth(model, state);
            state.y[1] = 0.0;
            state.modes.c_mode = CMode::Holding;
            PayoutChange::Stopped
        }
        _ => PayoutChange::None,
    })
}

/// The container is empty while paying out. Without EA: the rigid arrest (impulse
/// projection, L̇ → 0), then L is fixed for good. With EA: the cable becomes the elastic line
/// (`dynamics::elastic_line`), no impulse; the wave the stop sends along it is its dynamics.
pub fn container_empty(
    model: &Model,
    state: &mut State,
    ws: &mut Workspace,
) -> Result<Arrest, EventError> {
    if model.axial_stiffness_n.is_none() {
        let a = arrest(model, state, ws)?;
        commit_growth(model, state);
        state.modes.c_mode = CMode::Exhausted;
        return Ok(a);
    }
    start_elastic_line(model, state, ws)
}

/// The rigid chain becomes the elastic line at the emptying: the chain's points, velocities
/// and tensions just before (the paying-mode solve, T̄ at Ĉ) start it
/// (`elastic_line::from_rigid`). Kinetic energy is unchanged: nothing is stopped yet.
pub fn start_elastic_line(
    model: &Model,
    state: &mut State,
    ws: &mut Workspace,
) -> Result<Arrest, EventError> {
    let y = state.y.clone();
    let mut dy = vec![0.0; y.len()];
    evaluate(
        model,
        &state.modes,
        state.t,
        &y,
        &mut dy,
        ws,
        SolverChoice::Stable,
    )?;
    // the evaluation leaves the velocities and masses to `kinematics` (the perf split)
    kinematics(model, &state.modes, state.t, &y, ws);
    let kinetic = kinetic_energy(ws);
    let n = state.modes.n_links();
    let c = model.c_path.eval(state.t);
    let (line, y_line) = elastic_line::from_rigid(
        model,
        &state.modes.links,
        state.t,
        y[0],
        y[1],
        (c.pos, c.d1),
        &ws.pos[..n],
        &ws.vel[..n],
        &ws.sol.tension[..n],
    );
    commit_growth(model, state);
    state.modes.c_mode = CMode::ElasticLine;
    state.modes.line = Some(line);
    state.y = y_line;
    Ok(Arrest {
        impulse_c: 0.0,
        kinetic_energy_before: kinetic,
        kinetic_energy_after: kinetic,
        dissipated: 0.0,
    })
}

/// The single-spring arrest of issue 11 (link 0 an elastic element of stiffness EA·ρ/M_eff):
/// neither engine runs it any more (both run the elastic line from the emptying: here
/// `container_empty`, in the kernel shaders/elastic_line.wgsl); kept as the mirror of
/// events.wgsl's `elastic_arrest`, which the stage tests compare with.
pub fn single_spring_arrest(
    model: &Model,
    state: &mut State,
    ws: &mut Workspace,
) -> Result<Arrest, EventError> {
    // without EA there is no spring: an inertia of NaN, which the arrest reports as such
    let ea = model.axial_stiffness_n.unwrap_or(f64::NAN);
    elastic_arrest(model, state, ws, ea)
}

/// The chain's effective inertia against L at Ĉ: in the paying-mode solve L̈ is affine in
/// the base tension, L̈(T) = L̈(T̄) − (T − T̄)/M_eff; two solves (stable path) measure it.
pub fn effective_inertia(
    model: &Model,
    state: &State,
    ws: &mut Workspace,
) -> Result<f64, EventError> {
    let mut probe = state.clone();
    probe.modes.c_mode = CMode::Paying;
    let y = probe.y.clone();
    let mut dy = vec![0.0; y.len()];
    let t_bar = model.tension_limit;
    // exactly affine: δ only sets the rounding
    let delta = t_bar.max(1.0);
    let mut lddot = |tension: f64, ws: &mut Workspace| {
        evaluate_with_base(
            model,
            &probe.modes,
            probe.t,
            &y,
            &mut dy,
            ws,
            SolverChoice::Stable,
            Base::Growing { tension },
        )
        .map(|e| e.lddot)
    };
    let a0 = lddot(t_bar, ws)?;
    let a1 = lddot(t_bar + delta, ws)?;
    let m_eff = -delta / (a1 - a0);
    if !(m_eff.is_finite() && m_eff > 0.0) {
        return Err(EventError::ElasticInertia(m_eff));
    }
    Ok(m_eff)
}

/// The elastic arrest (docs/physics.md): no impulse; link 0 becomes an elastic end element of
/// rest length L_e = L (mass and drag length frozen) and stiffness k = EA·ρ/M_eff, so that a
/// spring k stopping the effective inertia M_eff at Δv peaks at Δv·√(EA·ρ), the wave result.
fn elastic_arrest(
    model: &Model,
    state: &mut State,
    ws: &mut Workspace,
    ea: f64,
) -> Result<Arrest, EventError> {
    let m_eff = effective_inertia(model, state, ws)?;
    let y = state.y.clone();
    kinematics(model, &state.modes, state.t, &y, ws);
    let kinetic = kinetic_energy(ws);
    commit_growth(model, state);
    state.modes.elastic_rest_length_m = state.y[0];
    state.modes.elastic_stiffness_n_per_m = ea * model.rho / m_eff;
    state.modes.c_mode = CMode::Elastic;
    Ok(Arrest {
        impulse_c: 0.0,
        kinetic_energy_before: kinetic,
        kinetic_energy_after: kinetic,
        dissipated: 0.0,
    })
}

/// Comment 3: the first rod carries no force from now on; point 0's mass and drag length are
/// frozen at their current values and L grows freely (T̄ = 0).
pub fn disconnect_c(model: &Model, state: &mut State) {
    if let Some(line) = state.modes.line.as_mut() {
        // the elastic line: its first segment (Ĉ to node 0) carries nothing from now on
        line.c_attached = false;
        return;
    }
    if state.modes.c_mode == CMode::Paying {
        commit_growth(model, state);
    }
    state.modes.links[0].mass = model.rho * state.y[0];
    state.modes.links[0].drag_length = state.y[0];
    state.modes.c_mode = CMode::Disconnected;
}

/// Comment 2: the tip constraints, the tip force and releases from P are removed.
pub fn disconnect_p(state: &mut State) {
    state.modes.p_connected = false;
}
