//! The arrest when the container empties while paying out: the velocity-level version of the
//! same recursion. A perfectly inelastic impact, Δv minimising ½ΔvᵀMΔv subject to L̇ = 0 and
//! the other constraints: impulses for forces, velocity jumps for accelerations, no loads.

use super::chain::{Base, ChainProblem, Singular, Tip};
use super::evaluation::{tip_mode_now, TipModeNow, Workspace};
use super::rhs::kinematics;
use super::stable::solve_stable;
use crate::model::{Model, TipMode};
use crate::state::{State, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{track_frame, Vec3};

/// What the arrest did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Arrest {
    /// Impulse of the first rod at Ĉ, N·s (the rod's impulsive tension).
    pub impulse_c: f64,
    pub kinetic_energy_before: f64,
    pub kinetic_energy_after: f64,
    /// ½ΔvᵀMΔv, the energy the perfectly inelastic impact dissipates. It equals
    /// before − after when Ĉ is at rest; a moving Ĉ (infinite mass) also does work on the
    /// cable during the impact, so the ground-frame kinetic energy may even rise.
    pub dissipated: f64,
}

/// Σ ½ m_n |v_n|² from the kinematics in `ws`.
pub fn kinetic_energy(ws: &Workspace) -> f64 {
    (0..ws.mass.len())
        .map(|k| 0.5 * ws.mass[k] * ws.vel[k].norm_squared())
        .sum()
}

/// Applies the arrest to `state` at its time: L̇ → 0, velocities projected. The base Ĉ keeps
/// its prescribed velocity (the platform's mass is taken as infinite).
pub fn arrest(model: &Model, state: &mut State, ws: &mut Workspace) -> Result<Arrest, Singular> {
    let t = state.t;
    let y = state.y.clone();
    kinematics(model, &state.modes, t, &y, ws);
    let n = state.modes.n_links();
    let before = kinetic_energy(ws);
    let tip_k = n - 1;
    let v_tip = ws.vel[tip_k];
    let tip = match tip_mode_now(model, &state.modes) {
        TipModeNow::Track => {
            let (s, _) = model.track.project(&ws.pos[tip_k], state.modes.tip_hint);
            let (nt, np1, np2) = track_frame(&model.track.eval(s).d1);
            Tip::Track {
                nt,
                np1,
                np2,
                b1: -v_tip.dot(&np1),
                b2: -v_tip.dot(&np2),
            }
        }
        TipModeNow::Prescribed => {
            let v = match &model.tip {
                TipMode::Path(p) => p.eval(t).d1,
                _ => Vec3::zeros(),
            };
            Tip::Prescribed { accel: v - v_tip }
        }
        TipModeNow::Free => Tip::Free,
    };
    let force = vec![Vec3::zeros(); n];
    let mut rod = vec![0.0; n];
    rod[0] = -y[1]; // (Δv_0 − Δv_Ĉ)·u_0 = −L̇
    let problem = ChainProblem {
        u: &ws.u,
        mass: &ws.mass,
        force: &force,
        rod: &rod,
        base_accel: Vec3::zeros(),
        base: Base::TensionUnknown,
        tip,
    };
    let mut tri = std::mem::take(&mut ws.tri);
    let mut sol = std::mem::take(&mut ws.sol);
    let r = solve_stable(&problem, &mut tri, &mut sol);
    ws.tri = tri;
    r?;
    let impulse_c = sol.tension[0];
    // new velocities, then back to u̇ per link (all links fixed now)
    let dissipated: f64 = (0..n)
        .map(|k| 0.5 * ws.mass[k] * sol.accel[k].norm_squared())
        .sum();
    let c = model.c_path.eval(t);
    let mut v_prev = c.d1;
    for k in 0..n {
        let v_new = ws.vel[k] + sol.accel[k];
        let w = (v_new - v_prev) / ws.len[k];
        let u = ws.u[k];
        let w = w - u * w.dot(&u);
        let i = Y_HEAD + Y_PER_LINK * k;
        state.y[i + 3..i + 6].copy_from_slice(w.as_slice());
        ws.vel[k] = v_new;
        v_prev = v_new;
    }
    state.y[1] = 0.0;
    ws.sol = sol;
    let after = kinetic_energy(ws);
    Ok(Arrest {
        impulse_c,
        kinetic_energy_before: before,
        kinetic_energy_after: after,
        dissipated,
    })
}
