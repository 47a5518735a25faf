//! The right-hand side as it was before the structure-of-arrays rewrite (two guesses side by
//! side, a final pass, AoS vectors), kept verbatim as a test-only reference: the rewritten
//! derivatives are compared against it (tests/rhs_fused.rs, benches/dynamics.rs). A test
//! fixture, not the engine's: it uses only the crate's public dynamics API.

use cablesweep::dynamics::chain::{
    turning_angle, Base, ChainProblem, ChainSolution, Singular, SolverUsed, Tip,
};
use cablesweep::dynamics::evaluation::{tip_mode_now, Evaluation, TipModeNow, Workspace};
use cablesweep::dynamics::loads::{add_bending, drag, drag_in};
use cablesweep::dynamics::pass::{choose_residual, Residual};
use cablesweep::dynamics::rhs::{base_of, kinematics};
use cablesweep::model::{Model, TipMode};
use cablesweep::scenario::SolverChoice;
use cablesweep::state::{CMode, State, Y_HEAD, Y_PER_LINK};
use cablesweep::trajectory::{track_frame, Vec3};

/// The trial value τ split into the base tension T_0 and L̈ (Eq. 36 or Eq. 52).
fn base_unknowns(base: Base, tau: f64) -> (f64, f64) {
    match base {
        Base::TensionUnknown => (tau, 0.0),
        Base::Growing { tension } => (tension, tau),
    }
}

/// One link of the pass: from the tension T_n of link n and a_{n−1}, the tension of link n+1
/// (Eq. 16 as T_{n+1} = −(k_n·u_n)/(u_n·u_{n+1}), k_n the known force of Eqs. 10–12) and a_n
/// by Newton (replaces Eqs. 5, 17, 18).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn link_step(
    u: Vec3,
    u_next: Vec3,
    inv_kink: f64,
    m: f64,
    f: Vec3,
    rod: f64,
    t_prev: f64,
    a_prev: Vec3,
) -> (f64, Vec3) {
    let t_next = (t_prev - f.dot(&u) + m * (a_prev.dot(&u) + rod)) * inv_kink;
    let a = (u_next * t_next - u * t_prev + f) * (1.0 / m);
    (t_next, a)
}

/// The tip (n = N2, Eqs. 19–21, 24–30 in vector form): given the tip link's tension `t` and
/// a_{N2−1}, the tip's acceleration, its constraint force and the open residual D.
fn tip_step(
    p: &ChainProblem,
    residual: Residual,
    t: f64,
    a_prev: Vec3,
    rod: f64,
) -> (Vec3, Vec3, f64) {
    let k = p.len() - 1;
    let (u, m, f) = (p.u[k], p.mass[k], p.force[k]);
    let g = f - u * t; // force on the tip other than the constraint force
    let (a, d) = match (residual, p.tip) {
        (
            Residual::TrackTangent,
            Tip::Track {
                nt,
                np1,
                np2,
                b1,
                b2,
            },
        ) => {
            let a_t = (a_prev.dot(&u) + rod - b1 * u.dot(&np1) - b2 * u.dot(&np2)) / u.dot(&nt);
            let a = nt * a_t + np1 * b1 + np2 * b2;
            (a, m * a_t - g.dot(&nt))
        }
        (
            Residual::TrackNormal1 | Residual::TrackNormal2,
            Tip::Track {
                np1, np2, b1, b2, ..
            },
        ) => {
            // impose the other normal constraint (Eq. 28) and the rod (Eq. 27), leave this one open
            let (e_open, b_open, e_imp, b_imp) = if residual == Residual::TrackNormal1 {
                (np1, b1, np2, b2)
            } else {
                (np2, b2, np1, b1)
            };
            let f_imp = m * b_imp - g.dot(&e_imp);
            let r = m * (a_prev.dot(&u) + rod) - g.dot(&u);
            let f_open = (r - f_imp * u.dot(&e_imp)) / u.dot(&e_open);
            let a = (g + e_open * f_open + e_imp * f_imp) / m;
            (a, a.dot(&e_open) - b_open)
        }
        (_, tip) => {
            let (a, _) = tip.resolve(g, m);
            (a, (a - a_prev).dot(&u) - rod)
        }
    };
    (a, a * m - g, d)
}

/// Passes 1 and 2: D(τ') and D(τ'') propagated side by side (the same equations for both
/// guesses in one sweep, nothing stored). Also returns the turning Θ = Σ|u_{n+1} − u_n|.
pub fn pass_pair(
    p: &ChainProblem,
    residual: Residual,
    tau: [f64; 2],
) -> Result<([f64; 2], f64), Singular> {
    let n = p.len();
    let (t0a, lda) = base_unknowns(p.base, tau[0]);
    let (t0b, ldb) = base_unknowns(p.base, tau[1]);
    let (mut ta, mut tb) = (t0a, t0b);
    let (mut aa, mut ab) = (p.base_accel, p.base_accel);
    let mut turning = 0.0;
    // slices of length n: the loop's indexing needs no bounds checks
    let (us, mass, force, rods) = (&p.u[..n], &p.mass[..n], &p.force[..n], &p.rod[..n]);
    for k in 0..n - 1 {
        let (u, u_next) = (us[k], us[k + 1]);
        let kink = u.dot(&u_next);
        if kink == 0.0 {
            return Err(Singular::RightAngleKink);
        }
        turning += (u_next - u).norm();
        let inv_kink = 1.0 / kink;
        let (m, f, rod) = (mass[k], force[k], rods[k]);
        let (rod_a, rod_b) = if k == 0 {
            (rod + lda, rod + ldb)
        } else {
            (rod, rod)
        };
        (ta, aa) = link_step(u, u_next, inv_kink, m, f, rod_a, ta, aa);
        (tb, ab) = link_step(u, u_next, inv_kink, m, f, rod_b, tb, ab);
    }
    let rod = p.rod[n - 1];
    let (rod_a, rod_b) = if n == 1 {
        (rod + lda, rod + ldb)
    } else {
        (rod, rod)
    };
    let (_, _, da) = tip_step(p, residual, ta, aa, rod_a);
    let (_, _, db) = tip_step(p, residual, tb, ab, rod_b);
    Ok(([da, db], turning))
}

/// The final pass for τ, writing tensions, accelerations and the tip force into `out`;
/// returns D(τ), which vanishes in exact arithmetic at the root.
pub fn pass(
    p: &ChainProblem,
    residual: Residual,
    tau: f64,
    out: &mut ChainSolution,
) -> Result<f64, Singular> {
    let n = p.len();
    let (mut t_prev, lddot) = base_unknowns(p.base, tau);
    let mut a_prev = p.base_accel;
    let (us, mass, force, rods) = (&p.u[..n], &p.mass[..n], &p.force[..n], &p.rod[..n]);
    let (tension, accel) = (&mut out.tension[..n], &mut out.accel[..n]);
    for k in 0..n - 1 {
        let (u, u_next) = (us[k], us[k + 1]);
        let kink = u.dot(&u_next);
        if kink == 0.0 {
            return Err(Singular::RightAngleKink);
        }
        let rod = rods[k] + if k == 0 { lddot } else { 0.0 };
        let (t_next, a) = link_step(
            u,
            u_next,
            1.0 / kink,
            mass[k],
            force[k],
            rod,
            t_prev,
            a_prev,
        );
        tension[k] = t_prev;
        accel[k] = a;
        a_prev = a;
        t_prev = t_next;
    }
    let rod = p.rod[n - 1] + if n == 1 { lddot } else { 0.0 };
    let (a, force, d) = tip_step(p, residual, t_prev, a_prev, rod);
    out.tension[n - 1] = t_prev;
    out.accel[n - 1] = a;
    out.tip_force = force;
    out.lddot = lddot;
    Ok(d)
}

/// Solves `p` by three passes. `out.residual` is the post-pass |D(τ*)| relative to the guesses'
/// |D|, the cheap conditioning monitor (0 in exact arithmetic); `out.turning` is Θ.
pub fn solve_three_pass(p: &ChainProblem, out: &mut ChainSolution) -> Result<(), Singular> {
    out.resize(p.len());
    let residual = choose_residual(&p.tip, &p.u[p.len() - 1]);
    // Guesses: 0 and a physical scale of the answer, so the secant interpolates rather than
    // extrapolating far beyond its interval (which would multiply the rounding of D):
    // T̄ + Σ|f_n|₁ bounds the tension a quasi-static cable can carry; L̈ ~ that over m_0.
    let load: f64 = p
        .force
        .iter()
        .map(|f| f.x.abs() + f.y.abs() + f.z.abs())
        .sum();
    let scale = match p.base {
        Base::TensionUnknown => load.max(1e-12),
        Base::Growing { tension } => ((tension.abs() + load) / p.mass[0]).max(1e-12),
    };
    let guesses = [0.0, scale];
    let ([d1, d2], turning) = pass_pair(p, residual, guesses)?;
    out.turning = turning;
    if d2 == d1 {
        return Err(Singular::ThreePassSlope);
    }
    // Eq. 36 / Eq. 52
    let tau = (guesses[0] * d2 - guesses[1] * d1) / (d2 - d1);
    if !tau.is_finite() {
        return Err(Singular::ThreePassNonFinite);
    }
    let d = pass(p, residual, tau, out)?;
    out.residual = d.abs() / (d1.abs() + d2.abs());
    out.solver = Some(SolverUsed::ThreePass);
    Ok(())
}

/// Reusable storage for the tridiagonal rows.
#[derive(Debug, Default, Clone)]
pub struct Tridiagonal {
    sub: Vec<f64>,
    diag: Vec<f64>,
    sup: Vec<f64>,
    rhs: Vec<f64>,
}

pub fn solve_stable(
    p: &ChainProblem,
    tri: &mut Tridiagonal,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let n = p.len();
    out.resize(n);
    tri.sub.resize(n, 0.0);
    tri.diag.resize(n, 0.0);
    tri.sup.resize(n, 0.0);
    tri.rhs.resize(n, 0.0);
    // Row k: (a_k − a_{k−1})·u_k = rod_k, with a_k from Newton (tip: free part only).
    for k in 0..n {
        let (u, m, f) = (p.u[k], p.mass[k], p.force[k]);
        let (mut sub, mut diag, mut sup) = (0.0, 0.0, 0.0);
        let mut rhs = p.rod[k];
        if k + 1 < n {
            // a_k·u_k = (−T_k + T_{k+1} u_{k+1}·u_k + f_k·u_k)/m_k
            diag -= 1.0 / m;
            sup = p.u[k + 1].dot(&u) / m;
            rhs -= f.dot(&u) / m;
        } else {
            // tip: a·u = (−T uᵀPu + (Pf)·u)/m + b·u
            let (upu, pfu, bu) = p.tip.free_projection(&u, &f);
            diag -= upu / m;
            rhs -= pfu / m + bu;
        }
        if k > 0 {
            // a_{k−1}·u_k = (−T_{k−1} u_{k−1}·u_k + T_k + f_{k−1}·u_k)/m_{k−1}
            let mp = p.mass[k - 1];
            sub = p.u[k - 1].dot(&u) / mp;
            diag -= 1.0 / mp;
            rhs += p.force[k - 1].dot(&u) / mp;
        } else {
            rhs += p.base_accel.dot(&u);
        }
        tri.sub[k] = sub;
        tri.diag[k] = diag;
        tri.sup[k] = sup;
        tri.rhs[k] = rhs;
    }
    // Growing first link: T_0 is known, L̈ (coefficient −1 in row 0 only) is the unknown x_0.
    if let Base::Growing { tension } = p.base {
        tri.rhs[0] -= tri.diag[0] * tension;
        tri.diag[0] = -1.0;
        if n > 1 {
            tri.rhs[1] -= tri.sub[1] * tension;
            tri.sub[1] = 0.0;
        }
    }
    // Thomas: forward elimination, back substitution (x overwrites rhs).
    for k in 1..n {
        let piv = tri.diag[k - 1];
        if piv == 0.0 {
            return Err(Singular::ZeroPivot);
        }
        let w = tri.sub[k] / piv;
        tri.diag[k] -= w * tri.sup[k - 1];
        tri.rhs[k] -= w * tri.rhs[k - 1];
    }
    if tri.diag[n - 1] == 0.0 {
        return Err(Singular::ZeroPivot);
    }
    tri.rhs[n - 1] /= tri.diag[n - 1];
    for k in (0..n - 1).rev() {
        tri.rhs[k] = (tri.rhs[k] - tri.sup[k] * tri.rhs[k + 1]) / tri.diag[k];
    }
    for k in 0..n {
        out.tension[k] = tri.rhs[k];
    }
    out.lddot = 0.0;
    if let Base::Growing { tension } = p.base {
        out.lddot = tri.rhs[0];
        out.tension[0] = tension;
    }
    accelerations_from_tensions(p, out);
    out.turning = turning_angle(p.u);
    out.residual = 0.0;
    out.solver = Some(SolverUsed::Stable);
    Ok(())
}

/// Newton for every point once the tensions are known; the tip through its end condition.
pub fn accelerations_from_tensions(p: &ChainProblem, out: &mut ChainSolution) {
    let n = p.len();
    for k in 0..n {
        let pull = if k + 1 < n {
            p.u[k + 1] * out.tension[k + 1]
        } else {
            Vec3::zeros()
        };
        let g = pull - p.u[k] * out.tension[k] + p.force[k];
        if k + 1 < n {
            out.accel[k] = g / p.mass[k];
        } else {
            let (a, force) = p.tip.resolve(g, p.mass[k]);
            out.accel[k] = a;
            out.tip_force = force;
        }
    }
}

/// The old `evaluate` (both solvers and `auto` as they were), with its own tridiagonal store.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_reference(
    model: &Model,
    state: &State,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    tri: &mut Tridiagonal,
    solver: SolverChoice,
) -> Result<Evaluation, Singular> {
    let base = base_of(model, &state.modes, y);
    let c = kinematics(model, &state.modes, t, y, ws);
    let n = state.modes.n_links();
    // loads
    let detached = state.modes.c_mode == CMode::Disconnected;
    ws.force.resize(n, Vec3::zeros());
    ws.rod.resize(n, 0.0);
    let constant_wind = model.wind_field.is_constant();
    if !constant_wind {
        cablesweep::dynamics::rhs::sample_wind(model, &state.modes, t, ws);
    }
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
        let d = if constant_wind {
            drag(model, &along, drag_len, &ws.vel[k])
        } else {
            drag_in(model, &ws.wind[k], &along, drag_len, &ws.vel[k])
        };
        ws.force[k] = model.gravity * ws.mass[k] + d;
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
    let tip = match tip_mode_now(model, &state.modes) {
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
        tri,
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
            if turning_angle(p.u) > theta_max {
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
