//! What one evaluation of the state derivative works in and what it learns, shared by the
//! rigid chain's right-hand side (`rhs`), the elastic line's (`elastic_line`) and the arrest
//! (`impulse`): the reusable [`Workspace`] with its [`TrajectoryMemo`], the [`Evaluation`]
//! besides the derivative, and how the tip is held now ([`tip_mode_now`]).

use super::chain::{ChainSolution, SolverUsed};
use super::soa::LinkArrays;
use super::stable::Tridiagonal;
use crate::model::{Model, TipMode};
use crate::state::Modes;
use crate::trajectory::{Jet, Vec3};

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
    /// The per-link arrays `evaluate` works in.
    pub arrays: LinkArrays,
    /// The trajectory values of the last evaluated time (a workspace serves one deployment).
    pub memo: TrajectoryMemo,
    /// The wind at each point (a wind field that is not constant) and its stations.
    pub wind: Vec<Vec3>,
    pub stations: crate::wind::Stations,
    /// The elastic line's per-segment direction, its rate, length and tension, and the
    /// per-node force (`elastic_line::evaluate`).
    pub seg_dir: Vec<Vec3>,
    pub seg_rate: Vec<Vec3>,
    pub seg_len: Vec<f64>,
    pub seg_tension: Vec<f64>,
    pub node_force: Vec<Vec3>,
}

/// Trajectory values at the time last asked, reused while the time is the same: two of a
/// Merson step's stages share t + h/3, the end-of-step evaluation repeats the last stage's
/// t + h, and the recorder asks again at the time just evaluated. The paths are functions of
/// time alone, so a reused value is the value recomputed, bit for bit.
#[derive(Debug, Default, Clone)]
pub struct TrajectoryMemo {
    c: Option<(f64, Jet)>,
    /// TP's release point at t: (t, position, velocity r'(s_rel) ṡ_rel).
    release: Option<(f64, Vec3, Vec3)>,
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
    pub fn release_velocity(&mut self, model: &Model, t: f64) -> Vec3 {
        match self.release {
            Some((tm, _, v)) if tm.to_bits() == t.to_bits() => v,
            _ => {
                let (s_rel, rate) = model.release_param(t);
                let jet = model.track.eval(s_rel);
                let v = jet.d1 * rate;
                self.release = Some((t, jet.pos, v));
                v
            }
        }
    }

    /// The position of TP's release point at t, r(s_rel(t)) (the memo's when it is for t; for
    /// readers that hold the workspace shared: the clearances after an evaluation).
    pub fn release_pos(&self, model: &Model, t: f64) -> Vec3 {
        match self.release {
            Some((tm, p, _)) if tm.to_bits() == t.to_bits() => p,
            _ => model.track.eval(model.release_param(t).0).pos,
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
pub fn tip_mode_now(model: &Model, modes: &Modes) -> TipModeNow {
    match &model.tip {
        TipMode::Track if modes.p_connected => TipModeNow::Track,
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
