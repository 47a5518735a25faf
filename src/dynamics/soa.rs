//! The per-link data of one evaluation as a structure of arrays (one `Vec<f64>` per component),
//! so the passes that have no loop-carried dependency compile to packed arithmetic: the
//! projections both solvers need, the loads, Newton for the accelerations. Only the tension
//! recurrence (three-pass) and the Thomas sweeps (stable) stay scalar.

use super::chain::ChainProblem;

/// Reusable per-link arrays (a workspace serves one deployment, so nothing is allocated once
/// the cable has reached its length).
#[derive(Debug, Default, Clone)]
pub struct LinkArrays {
    // inputs of the constraint-force problem
    pub ux: Vec<f64>,
    pub uy: Vec<f64>,
    pub uz: Vec<f64>,
    pub fx: Vec<f64>,
    pub fy: Vec<f64>,
    pub fz: Vec<f64>,
    pub mass: Vec<f64>,
    pub rod: Vec<f64>,
    // kinematics used by the loads and ü (filled by `evaluate` only; u̇ and L only for the
    // bending couples)
    pub wx: Vec<f64>,
    pub wy: Vec<f64>,
    pub wz: Vec<f64>,
    pub vx: Vec<f64>,
    pub vy: Vec<f64>,
    pub vz: Vec<f64>,
    pub len: Vec<f64>,
    pub drag_len: Vec<f64>,
    /// 1/L_n for ü (filled by the kinematics' packed pass, not a scalar division per link in
    /// the stride-6 assembly of dy).
    pub inv_len: Vec<f64>,
    // projections (`prepare`): 1/m_n, κ_n = u_n·u_{n+1}, f_n·u_n, f_n·u_{n+1}, |u_{n+1} − u_n|
    pub inv_m: Vec<f64>,
    pub kappa: Vec<f64>,
    pub fu: Vec<f64>,
    pub fun: Vec<f64>,
    pub turn: Vec<f64>,
    /// |u_n|²: 1 to rounding, but the integrator's state drifts off the unit sphere between
    /// projections, and Newton projected on u_{n+1} sees |u_{n+1}|².
    pub uu: Vec<f64>,
    // three-pass: T_{j+1} = α_j T_j + β_j T_{j−1} + γ_j, and T = p + τ q
    pub alpha: Vec<f64>,
    pub beta: Vec<f64>,
    pub gamma: Vec<f64>,
    pub p: Vec<f64>,
    pub q: Vec<f64>,
    // stable: the tridiagonal rows and the inverse pivots
    pub sub: Vec<f64>,
    pub diag: Vec<f64>,
    pub sup: Vec<f64>,
    pub rhs: Vec<f64>,
    pub inv_piv: Vec<f64>,
    // point accelerations a_n
    pub ax: Vec<f64>,
    pub ay: Vec<f64>,
    pub az: Vec<f64>,
    /// The length every array has (`resize` is a no-op while n stays: 36 Vec resizes per
    /// evaluation otherwise).
    sized: usize,
}

/// What `prepare` learned about the chain's shape.
#[derive(Debug, Clone, Copy)]
pub struct Shape {
    /// Θ = Σ |u_{n+1} − u_n|, the turning (the three-pass's conditioning grows like e^Θ).
    pub turning: f64,
    /// Some κ_n = u_n·u_{n+1} is exactly 0 (a right-angle kink: the three-pass divides by κ).
    pub right_angle: bool,
}

impl LinkArrays {
    pub fn resize(&mut self, n: usize) {
        if self.sized == n && self.ux.len() == n {
            return;
        }
        self.sized = n;
        for v in [
            &mut self.ux,
            &mut self.uy,
            &mut self.uz,
            &mut self.fx,
            &mut self.fy,
            &mut self.fz,
            &mut self.mass,
            &mut self.rod,
            &mut self.wx,
            &mut self.wy,
            &mut self.wz,
            &mut self.vx,
            &mut self.vy,
            &mut self.vz,
            &mut self.len,
            &mut self.drag_len,
            &mut self.inv_len,
            &mut self.inv_m,
            &mut self.kappa,
            &mut self.fu,
            &mut self.fun,
            &mut self.turn,
            &mut self.uu,
            &mut self.alpha,
            &mut self.beta,
            &mut self.gamma,
            &mut self.p,
            &mut self.q,
            &mut self.sub,
            &mut self.diag,
            &mut self.sup,
            &mut self.rhs,
            &mut self.inv_piv,
            &mut self.ax,
            &mut self.ay,
            &mut self.az,
        ] {
            v.resize(n, 0.0);
        }
    }

    /// Copies an AoS problem in (the solvers' public entry points; `evaluate` fills the arrays
    /// directly).
    pub fn load(&mut self, p: &ChainProblem) {
        let n = p.len();
        self.resize(n);
        for k in 0..n {
            let (u, f) = (p.u[k], p.force[k]);
            (self.ux[k], self.uy[k], self.uz[k]) = (u.x, u.y, u.z);
            (self.fx[k], self.fy[k], self.fz[k]) = (f.x, f.y, f.z);
            self.mass[k] = p.mass[k];
            self.rod[k] = p.rod[k];
        }
    }

    /// The projections every solver needs, in one packed pass over the links and one over
    /// the joints.
    #[inline(always)]
    pub fn prepare(&mut self, n: usize) -> Shape {
        {
            let (ux, uy, uz) = (&self.ux[..n], &self.uy[..n], &self.uz[..n]);
            let (fx, fy, fz) = (&self.fx[..n], &self.fy[..n], &self.fz[..n]);
            let mass = &self.mass[..n];
            let (inv_m, fu, uu) = (&mut self.inv_m[..n], &mut self.fu[..n], &mut self.uu[..n]);
            for k in 0..n {
                inv_m[k] = 1.0 / mass[k];
                fu[k] = fx[k] * ux[k] + fy[k] * uy[k] + fz[k] * uz[k];
                uu[k] = ux[k] * ux[k] + uy[k] * uy[k] + uz[k] * uz[k];
            }
        }
        self.prepare_joints(n)
    }

    /// f_n·u_n for link k alone (after a force was changed once `fu` was filled).
    #[inline(always)]
    pub fn refresh_fu(&mut self, k: usize) {
        self.fu[k] = self.fx[k] * self.ux[k] + self.fy[k] * self.uy[k] + self.fz[k] * self.uz[k];
    }

    /// The joints' part of `prepare` (κ_n, f_n·u_{n+1}, the turning), for a caller that filled
    /// 1/m_n, f_n·u_n and |u_n|² itself (the right-hand side, in its kinematics and loads).
    #[inline(always)]
    pub fn prepare_joints(&mut self, n: usize) -> Shape {
        let (ux, uy, uz) = (&self.ux[..n], &self.uy[..n], &self.uz[..n]);
        let (fx, fy, fz) = (&self.fx[..n], &self.fy[..n], &self.fz[..n]);
        let m1 = n - 1;
        let (kappa, fun, turn) = (
            &mut self.kappa[..m1],
            &mut self.fun[..m1],
            &mut self.turn[..m1],
        );
        let (ux1, uy1, uz1) = (&ux[1..], &uy[1..], &uz[1..]);
        for k in 0..m1 {
            kappa[k] = ux[k] * ux1[k] + uy[k] * uy1[k] + uz[k] * uz1[k];
            fun[k] = fx[k] * ux1[k] + fy[k] * uy1[k] + fz[k] * uz1[k];
            let (dx, dy, dz) = (ux1[k] - ux[k], uy1[k] - uy[k], uz1[k] - uz[k]);
            turn[k] = (dx * dx + dy * dy + dz * dz).sqrt();
        }
        // in link order, so Θ is the same number whichever path computed the terms
        let mut turning = 0.0;
        let mut right_angle = false;
        for k in 0..m1 {
            turning += turn[k];
            right_angle |= kappa[k] == 0.0;
        }
        Shape {
            turning,
            right_angle,
        }
    }

    /// Newton for the points below the tip once the tensions are known:
    /// a_n = (T_{n+1} u_{n+1} − T_n u_n + f_n)/m_n (the tip's comes from its end condition).
    #[inline(always)]
    pub fn newton(&mut self, n: usize, tension: &[f64]) {
        let m1 = n - 1;
        let (ux, uy, uz) = (&self.ux[..n], &self.uy[..n], &self.uz[..n]);
        let (fx, fy, fz) = (&self.fx[..m1], &self.fy[..m1], &self.fz[..m1]);
        let (t, inv_m) = (&tension[..n], &self.inv_m[..m1]);
        let (ax, ay, az) = (&mut self.ax[..m1], &mut self.ay[..m1], &mut self.az[..m1]);
        for k in 0..m1 {
            let (ta, tb) = (t[k], t[k + 1]);
            ax[k] = (ux[k + 1] * tb - ux[k] * ta + fx[k]) * inv_m[k];
            ay[k] = (uy[k + 1] * tb - uy[k] * ta + fy[k]) * inv_m[k];
            az[k] = (uz[k + 1] * tb - uz[k] * ta + fz[k]) * inv_m[k];
        }
    }
}

/// max |x_k|, in four independent lanes so it vectorises (max is exact: the lanes give the
/// same number as a sequential scan).
#[inline(always)]
pub fn max_abs(x: &[f64]) -> f64 {
    let mut lanes = [0.0f64; 4];
    let chunks = x.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for i in 0..4 {
            lanes[i] = lanes[i].max(c[i].abs());
        }
    }
    for &v in rest {
        lanes[0] = lanes[0].max(v.abs());
    }
    lanes[0].max(lanes[1]).max(lanes[2].max(lanes[3]))
}
