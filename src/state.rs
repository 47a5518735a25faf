//! One deployment's mutable data (the *data* half of the model/data split): the integrated
//! vector y, the per-link discrete data and the mode flags. What is observed of it (the
//! per-link peak tensions) is the recorder's. Links are ordered from Ĉ (index 0,
//! the paper's N1) to the tip (the last, N2).
//!
//! Layout of y: y[0] = L (length of link 0), y[1] = L̇, then per link n six reals
//! y[2+6n..2+6n+3] = u_n (unit vector from P_{n−1} to P_n) and y[2+6n+3..2+6n+6] = u̇_n.

use crate::dynamics::elastic_line::ElasticLine;
use crate::model::Model;
use crate::trajectory::Vec3;
use serde::Serialize;

pub const Y_HEAD: usize = 2;
pub const Y_PER_LINK: usize = 6;

/// Where a link came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Origin {
    Initial,
    C,
    P,
}

/// Per-link discrete data.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Stable id: order of creation (the initial links first).
    pub id: usize,
    pub origin: Origin,
    pub released_s: f64,
    /// Length of the link; for link 0 the live length is y[0] (this is its nominal length).
    pub length: f64,
    /// Mass lumped at the link's end P_n. For link 0 while connected to C it is ρ·y[0].
    pub mass: f64,
    /// Length used by the drag law at P_n (frozen with the mass after disconnection from C).
    pub drag_length: f64,
}

/// Platform C's container mode (§C).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CMode {
    /// L fixed; the tension at Ĉ is a constraint force (≤ T̄).
    Holding,
    /// L grows with T̄ applied at Ĉ; L̈ is the affine unknown (Eq. 52).
    Paying,
    /// The container is empty: L fixed for good.
    Exhausted,
    /// Disconnected from C (comment 3): L grows freely with zero tension, point 0's mass frozen.
    Disconnected,
    /// The single-spring arrest of issue 11, which neither engine runs any more (both run
    /// [`CMode::ElasticLine`]): kept as `events::single_spring_arrest` and events.wgsl's
    /// `elastic_arrest` for their stage tests. Link 0 is an elastic element of rest length L_e,
    /// its mass and drag length frozen; L stays free with the base tension
    /// T_C = k·max(0, L − L_e) (tension only).
    Elastic,
    /// The container emptied with EA given: the cable is an elastic lumped-mass line from
    /// now on (`dynamics::elastic_line`, docs/physics.md); `Modes::line` holds its data and y
    /// the node positions and velocities.
    ElasticLine,
}

/// The discrete half of a deployment's data: the per-link data and the mode flags. It
/// changes only at events (and `tip_hint` on accepted steps), never within a step, so the
/// right-hand side reads it as fixed while the integrator moves y.
#[derive(Debug, Clone, PartialEq)]
pub struct Modes {
    pub links: Vec<Link>,
    pub c_mode: CMode,
    pub p_connected: bool,
    /// Number of links released from P so far (index into the schedule).
    pub released_p: u32,
    /// Links split off at C so far.
    pub released_c: u32,
    /// Cable paid out from C in completed links and frozen growth, m (payout = this + L − nominal).
    pub payout_committed: f64,
    /// TP parameter of the tip, a hint for the projection (updated on accepted steps).
    pub tip_hint: f64,
    pub next_id: usize,
    /// L_e, the end element's unstretched length, set at an elastic arrest (0 before).
    pub elastic_rest_length_m: f64,
    /// k = EA·ρ/M_eff, the end element's stiffness, set at an elastic arrest (0 before).
    pub elastic_stiffness_n_per_m: f64,
    /// The elastic line's data from the emptying on (CMode::ElasticLine; None before).
    pub line: Option<ElasticLine>,
}

impl Modes {
    pub fn n_links(&self) -> usize {
        self.links.len()
    }

    /// The links whose directions y holds as rods (re-projected onto |u| = 1 after each
    /// step): all of them in the rigid modes, none once the line is elastic (y then holds
    /// node positions and velocities).
    pub fn rigid_links(&self) -> usize {
        if self.line.is_some() {
            0
        } else {
            self.links.len()
        }
    }

    /// The tension the elastic end element carries at length L: k·max(0, L − L_e) (a slack
    /// fibre carries nothing, never compression).
    pub fn elastic_tension(&self, l: f64) -> f64 {
        self.elastic_stiffness_n_per_m * (l - self.elastic_rest_length_m).max(0.0)
    }
}

/// One deployment's data: the time, the integrated vector y (what the integrator moves) and
/// the discrete modes (what the events change).
#[derive(Debug, Clone)]
pub struct State {
    pub t: f64,
    pub y: Vec<f64>,
    pub modes: Modes,
}

/// Cable paid out from C beyond the initial cable, m: the committed payout, plus link 0's
/// growth while C pays out (its live length is then beyond its nominal one).
pub fn payout_c_m(c_mode: CMode, committed_m: f64, link0_live_m: f64, link0_nominal_m: f64) -> f64 {
    match c_mode {
        CMode::Paying => committed_m + (link0_live_m - link0_nominal_m).max(0.0),
        _ => committed_m,
    }
}

impl State {
    pub fn n_links(&self) -> usize {
        self.modes.n_links()
    }

    pub fn u(&self, n: usize) -> Vec3 {
        let i = Y_HEAD + Y_PER_LINK * n;
        Vec3::new(self.y[i], self.y[i + 1], self.y[i + 2])
    }

    /// The tension the elastic end element carries at length L: k·max(0, L − L_e) (a slack
    /// fibre carries nothing, never compression).
    pub fn elastic_tension(&self, l: f64) -> f64 {
        self.modes.elastic_tension(l)
    }

    /// Cable paid out from C beyond the initial cable, m.
    pub fn payout_c(&self) -> f64 {
        let m = &self.modes;
        payout_c_m(m.c_mode, m.payout_committed, self.y[0], m.links[0].length)
    }

    /// The initial state from the model's initial cable.
    pub fn initial(model: &Model) -> State {
        let pts = &model.initial_points;
        let vel = &model.initial_velocities;
        let n = pts.len() - 1;
        let mut y = vec![0.0; Y_HEAD + Y_PER_LINK * n];
        let mut links = Vec::with_capacity(n);
        for k in 0..n {
            let d = pts[k + 1] - pts[k];
            let len = d.norm();
            let u = d / len;
            let dv = vel[k + 1] - vel[k];
            let w = (dv - u * dv.dot(&u)) / len;
            let i = Y_HEAD + Y_PER_LINK * k;
            y[i..i + 3].copy_from_slice(u.as_slice());
            y[i + 3..i + 6].copy_from_slice(w.as_slice());
            links.push(Link {
                id: k,
                origin: Origin::Initial,
                released_s: 0.0,
                length: len,
                mass: model.rho * len,
                drag_length: len,
            });
        }
        y[0] = links[0].length;
        y[1] = 0.0;
        State {
            t: 0.0,
            y,
            modes: Modes {
                links,
                c_mode: CMode::Holding,
                p_connected: true,
                released_p: 0,
                released_c: 0,
                payout_committed: 0.0,
                tip_hint: model.release_s0,
                next_id: n,
                elastic_rest_length_m: 0.0,
                elastic_stiffness_n_per_m: 0.0,
                line: None,
            },
        }
    }

    /// Re-projects each u onto the unit sphere and u̇ onto its tangent plane (rod-length drift).
    /// Returns the largest correction of |u| applied.
    pub fn project_links(y: &mut [f64], n_links: usize) -> f64 {
        let mut worst: f64 = 0.0;
        for k in 0..n_links {
            let i = Y_HEAD + Y_PER_LINK * k;
            let u = Vec3::new(y[i], y[i + 1], y[i + 2]);
            let norm = u.norm();
            worst = worst.max((norm - 1.0).abs());
            let u = u / norm;
            let w = Vec3::new(y[i + 3], y[i + 4], y[i + 5]);
            let w = w - u * w.dot(&u);
            y[i..i + 3].copy_from_slice(u.as_slice());
            y[i + 3..i + 6].copy_from_slice(w.as_slice());
        }
        worst
    }
}
