//! One evaluation of the state derivative: kinematics from y, loads, the constraint-force
//! solve (three-pass or stable), then u̇ and ü per link and L̇, L̈.

use super::chain::{Base, ChainProblem, ChainSolution, Singular, SolverUsed, Tip};
use super::loads::{add_bending, drag};
use super::stable::{solve_stable, Tridiagonal};
use super::three_pass::solve_three_pass;
use crate::model::{Model, TipMode};
use crate::scenario::SolverChoice;
use crate::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{track_frame, Jet, Vec3};

/// Reusable per-deployment storage, so an evaluation allocates nothing.
#[derive(Debug, Default, Clone)]
pub struct Workspace {
    pub u: Vec<Vec3>,
    pub w: Vec<Vec3>,
    pub len: Vec<f64>,
    pub mass: Vec<f64>,
    pub pos: Vec<Vec3>,
    pub vel: Vec<Vec3>,
    pub force: Vec<Vec3>,
    pub rod: Vec<f64>,
    pub sol: ChainSolution,
    pub tri: Tridiagonal,
    /// The trajectory values of the last evaluated time (a workspace serves one deployment).
    pub memo: TrajectoryMemo,
}

/// Trajectory values at the time last asked, reused while the time is the same: two of a
/// Merson step's stages share t + h/3, the end-of-step evaluation repeats the last stage's
/// t + h, and the recorder asks again at the time just evaluated. The paths are functions of
/// time alone, so a reused value is the value recomputed, bit for bit.
#[derive(Debug, Default, Clone)]
pub struct TrajectoryMemo {
    c: Option<(f64, Jet)>,
    release_velocity: Option<(f64, Vec3)>,
}

impl TrajectoryMemo {
    /// Ĉ's jet at t (the memo's when it is for t, else computed and kept).
    pub fn c_jet(&mut self, model: &Model, t: f64) -> Jet {
        match self.c {
            Some((tm, jet)) if tm.to_bits() == t.to_bits() => jet,
            _ => {
                let jet = model.c_path.eval(t);
                self.c = Some((t, jet));
                jet
            }
        }
    }

    /// Ĉ's position at t without keeping it (for readers that hold the workspace shared).
    pub fn c_pos(&self, model: &Model, t: f64) -> Vec3 {
        match self.c {
            Some((tm, jet)) if tm.to_bits() == t.to_bits() => jet.pos,
            _ => model.c_path.eval(t).pos,
        }
    }

    /// The velocity of TP's release point at t: r'(s_rel(t)) ṡ_rel(t).
    fn release_velocity(&mut self, model: &Model, t: f64) -> Vec3 {
        match self.release_velocity {
            Some((tm, v)) if tm.to_bits() == t.to_bits() => v,
            _ => {
                let (s_rel, rate) = model.release_param(t);
                let v = model.track.eval(s_rel).d1 * rate;
                self.release_velocity = Some((t, v));
                v
            }
        }
    }
}

/// What one evaluation learned besides the derivative.
#[derive(Debug, Clone, Copy, Default)]
pub struct Evaluation {
    /// T_0, the tension at Ĉ (Eq. 44); T̄ while paying out.
    pub tension_c: f64,
    pub lddot: f64,
    pub solver: Option<SolverUsed>,
    pub turning: f64,
    pub residual: f64,
    /// Release speed v = (v^P̄ − v^{P_N2})·n_t of Eq. 3 (0 when the tip is not on TP).
    pub release_speed: f64,
    /// Distance of the tip from TP and its TP parameter (tip on TP only).
    pub tip_drift: f64,
    pub tip_param: f64,
    pub tip_force: Vec3,
}

/// How the tip is held at time t in this state.
pub fn tip_mode_now(model: &Model, state: &State) -> TipModeNow {
    match &model.tip {
        TipMode::Track if state.modes.p_connected => TipModeNow::Track,
        TipMode::Track => TipModeNow::Free,
        TipMode::Fixed(_) => TipModeNow::Prescribed,
        TipMode::Path(_) => TipModeNow::Prescribed,
        TipMode::Free => TipModeNow::Free,
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TipModeNow {
    Track,
    Prescribed,
    Free,
}

/// Fills positions, velocities, u, u̇, lengths and masses from (t, y); returns Ĉ's jet.
pub fn kinematics(model: &Model, state: &State, t: f64, y: &[f64], ws: &mut Workspace) -> Jet {
    let n = state.modes.n_links();
    ws.u.resize(n, Vec3::zeros());
    ws.w.resize(n, Vec3::zeros());
    ws.len.resize(n, 0.0);
    ws.mass.resize(n, 0.0);
    ws.pos.resize(n, Vec3::zeros());
    ws.vel.resize(n, Vec3::zeros());
    let c = ws.memo.c_jet(model, t);
    let (mut p, mut v) = (c.pos, c.d1);
    let growing_rate = y[1];
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let u = Vec3::new(y[i], y[i + 1], y[i + 2]);
        let w = Vec3::new(y[i + 3], y[i + 4], y[i + 5]);
        let (len, mass) = if k == 0 {
            // disconnected, or the elastic end element: it stretches, it gains no cable
            let frozen = matches!(state.modes.c_mode, CMode::Disconnected | CMode::Elastic);
            (
                y[0],
                if frozen {
                    state.modes.links[0].mass
                } else {
                    model.rho * y[0]
                },
            )
        } else {
            (state.modes.links[k].length, state.modes.links[k].mass)
        };
        p += u * len;
        v += w * len
            + if k == 0 {
                u * growing_rate
            } else {
                Vec3::zeros()
            };
        ws.u[k] = u;
        ws.w[k] = w;
        ws.len[k] = len;
        ws.mass[k] = mass;
        ws.pos[k] = p;
        ws.vel[k] = v;
    }
    c
}

/// What is unknown at Ĉ in this mode, with the known base tension where L is free.
pub fn base_of(model: &Model, state: &State, y: &[f64]) -> Base {
    match state.modes.c_mode {
        CMode::Paying => Base::Growing {
            tension: model.tension_limit,
        },
        CMode::Disconnected => Base::Growing { tension: 0.0 },
        CMode::Elastic => Base::Growing {
            tension: state.modes.elastic_tension(y[0]),
        },
        CMode::Holding | CMode::Exhausted => Base::TensionUnknown,
    }
}

/// Evaluates dy/dt at (t, y) for the discrete state `state` (its y is not read).
pub fn evaluate(
    model: &Model,
    state: &State,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
) -> Result<Evaluation, Singular> {
    let base = base_of(model, state, y);
    evaluate_with_base(model, state, t, y, dy, ws, solver, base)
}

/// `evaluate` with the base condition given (the elastic arrest probes the paying-mode solve
/// at two base tensions to measure the chain's effective inertia).
#[allow(clippy::too_many_arguments)]
pub fn evaluate_with_base(
    model: &Model,
    state: &State,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
    base: Base,
) -> Result<Evaluation, Singular> {
    let c = kinematics(model, state, t, y, ws);
    let n = state.modes.n_links();
    // loads
    let detached = state.modes.c_mode == CMode::Disconnected;
    ws.force.resize(n, Vec3::zeros());
    ws.rod.resize(n, 0.0);
    for k in 0..n {
        let frozen = matches!(state.modes.c_mode, CMode::Disconnected | CMode::Elastic);
        let drag_len = if k == 0 && !frozen {
            y[0]
        } else {
            state.modes.links[k].drag_length
        };
        // After disconnection from C the rod Ĉ→P_0 is fictitious: the free end's drag is split
        // along the cable's direction there, link 1's.
        let along = if k == 0 && detached && n > 1 {
            ws.u[1]
        } else {
            ws.u[k]
        };
        ws.force[k] = model.gravity * ws.mass[k] + drag(model, &along, drag_len, &ws.vel[k]);
        // velocity part of (a_n − a_{n−1})·u_n (Eq. 5 along u_n): −L|u̇|²
        ws.rod[k] = -ws.len[k] * ws.w[k].norm_squared();
    }
    // (no bending couple between the fictitious rod Ĉ→P_0 and the cable after disconnection)
    add_bending(
        model,
        &ws.u,
        &ws.w,
        &ws.len,
        usize::from(detached),
        &mut ws.force,
    );

    // the tip
    let mut info = Evaluation::default();
    let tip_k = n - 1;
    let tip = match tip_mode_now(model, state) {
        TipModeNow::Track => {
            let (s, dist) = model.track.project(&ws.pos[tip_k], state.modes.tip_hint);
            let jet = model.track.eval(s);
            let (nt, np1, np2) = track_frame(&jet.d1);
            let v_tip = ws.vel[tip_k];
            let sdot = v_tip.dot(&jet.d1) / jet.d1.norm_squared();
            // a = s̈ r' + ṡ² r'': the normal parts are known (Eqs. 24–25, A8–A9)
            let (b1, b2) = (
                sdot * sdot * jet.d2.dot(&np1),
                sdot * sdot * jet.d2.dot(&np2),
            );
            let v_release = ws.memo.release_velocity(model, t);
            let v = (v_release - v_tip).dot(&nt);
            ws.force[tip_k] += nt * (model.rho * v * v); // Eq. 3
            info.release_speed = v;
            info.tip_drift = dist;
            info.tip_param = s;
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            }
        }
        TipModeNow::Prescribed => {
            let accel = match &model.tip {
                TipMode::Path(path) => path.eval(t).d2,
                _ => Vec3::zeros(),
            };
            Tip::Prescribed { accel }
        }
        TipModeNow::Free => Tip::Free,
    };

    let problem = ChainProblem {
        u: &ws.u,
        mass: &ws.mass,
        force: &ws.force,
        rod: &ws.rod,
        base_accel: c.d2,
        base,
        tip,
    };
    solve(
        &problem,
        solver,
        model.sim.three_pass_max_turning_rad,
        &mut ws.tri,
        &mut ws.sol,
    )?;
    let sol = &ws.sol;

    // derivatives
    let growing = matches!(base, Base::Growing { .. });
    let (ldot, lddot) = if growing {
        (y[1], sol.lddot)
    } else {
        (0.0, 0.0)
    };
    dy[0] = ldot;
    dy[1] = lddot;
    let mut a_prev = c.d2;
    for k in 0..n {
        let i = Y_HEAD + Y_PER_LINK * k;
        let (u, w, len) = (ws.u[k], ws.w[k], ws.len[k]);
        let mut rel = sol.accel[k] - a_prev;
        if k == 0 && growing {
            // d²(L u)/dt² = L̈ u + 2 L̇ u̇ + L ü
            rel -= u * lddot + w * (2.0 * ldot);
        }
        let udd = rel / len;
        dy[i..i + 3].copy_from_slice(w.as_slice());
        dy[i + 3..i + 6].copy_from_slice(udd.as_slice());
        a_prev = sol.accel[k];
    }
    info.tension_c = sol.tension[0];
    info.lddot = lddot;
    info.solver = sol.solver;
    info.turning = sol.turning;
    info.residual = sol.residual;
    info.tip_force = sol.tip_force;
    Ok(info)
}

/// Post-pass residual above which the automatic choice redoes a three-pass solve on the
/// stable path (in f64 a well-conditioned three-pass leaves ~1e-15).
pub const AUTO_MAX_RESIDUAL: f64 = 1e-9;

/// Solves the constraint-force problem with the requested algorithm. `auto`: the three-pass
/// while Θ ≤ theta_max and its post-pass residual ≤ AUTO_MAX_RESIDUAL, else the stable path.
pub fn solve(
    p: &ChainProblem,
    choice: SolverChoice,
    theta_max: f64,
    tri: &mut Tridiagonal,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    match choice {
        SolverChoice::ThreePass => solve_three_pass(p, out),
        SolverChoice::Stable => solve_stable(p, tri, out),
        SolverChoice::Auto => {
            // the three-pass while Θ is small and its post-pass residual confirms it; else the
            // stable path (Θ first, a sqrt per link, so a long folded cable costs one solve)
            if super::chain::turning_angle(p.u) > theta_max {
                solve_stable(p, tri, out)?;
                return Ok(());
            }
            let three_pass = solve_three_pass(p, out);
            if three_pass.is_ok() && out.turning <= theta_max && out.residual <= AUTO_MAX_RESIDUAL {
                return Ok(());
            }
            // a failed three-pass has no residual to report
            let worst_residual = if three_pass.is_ok() {
                out.residual
            } else {
                0.0
            };
            solve_stable(p, tri, out)?;
            out.residual = worst_residual;
            Ok(())
        }
    }
}
