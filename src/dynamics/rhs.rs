//! One evaluation of the state derivative: kinematics from y, loads, the constraint-force
//! solve (three-pass or stable), then u̇ and ü per link and L̇, L̈, all on per-link arrays
//! (soa.rs) so the passes without a loop-carried dependency pack.

use super::chain::{Base, ChainSolution, Singular, SolverUsed, Tip};
use super::evaluation::{tip_mode_now, Evaluation, TipModeNow, Workspace};
use super::loads::{add_bending_arrays, drag, drag_in, loads_arrays, loads_arrays_in};
use super::soa::{LinkArrays, Shape};
use super::stable::stable_arrays;
use super::three_pass::three_pass_arrays;
use crate::model::{Model, TipMode};
use crate::scenario::SolverChoice;
use crate::simd;
use crate::state::{CMode, Modes, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{track_frame, Jet, Vec3};

/// Fills `ws.wind` with the wind field's value at each point `ws.pos[k]` at time t: the
/// turbulence at the stations of `stations.rs` (placed from the nominal lengths of `modes`).
#[inline(always)]
pub fn sample_wind(model: &Model, modes: &Modes, t: f64, ws: &mut Workspace) {
    let field = &model.wind_field;
    let n = modes.n_links();
    if let Some(turb) = &field.turbulence {
        ws.stations
            .place(n, turb.station_spacing_m, |k| modes.links[k].length);
    }
    ws.stations.sample(field, &ws.pos[..n], t, &mut ws.wind);
}

/// Fills positions, velocities, u, u̇, lengths and masses from (t, y); returns Ĉ's jet.
pub fn kinematics(model: &Model, modes: &Modes, t: f64, y: &[f64], ws: &mut Workspace) -> Jet {
    let n = modes.n_links();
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
            let frozen = matches!(modes.c_mode, CMode::Disconnected | CMode::Elastic);
            (
                y[0],
                if frozen {
                    modes.links[0].mass
                } else {
                    model.rho * y[0]
                },
            )
        } else {
            (modes.links[k].length, modes.links[k].mass)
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
pub fn base_of(model: &Model, modes: &Modes, y: &[f64]) -> Base {
    match modes.c_mode {
        CMode::Paying => Base::Growing {
            tension: model.tension_limit,
        },
        CMode::Disconnected => Base::Growing { tension: 0.0 },
        CMode::Elastic => Base::Growing {
            tension: modes.elastic_tension(y[0]),
        },
        // (the elastic line has no chain solve: `evaluate` hands it to elastic_line)
        CMode::Holding | CMode::Exhausted | CMode::ElasticLine => Base::TensionUnknown,
    }
}

/// Evaluates dy/dt at (t, y) for the discrete modes `modes` (the integrator moves y alone).
pub fn evaluate(
    model: &Model,
    modes: &Modes,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
) -> Result<Evaluation, Singular> {
    if modes.c_mode == CMode::ElasticLine {
        return super::elastic_line::evaluate(model, modes, t, y, dy, ws);
    }
    let base = base_of(model, modes, y);
    evaluate_with_base(model, modes, t, y, dy, ws, solver, base)
}

/// `evaluate` with the base condition given (the elastic arrest probes the paying-mode solve
/// at two base tensions to measure the chain's effective inertia). Fills the per-link arrays
/// `ws.arrays`, the positions `ws.pos` and lengths `ws.len` (callers read them after an
/// evaluation) and `ws.sol`; `ws.u`, `ws.w`, `ws.mass`, `ws.vel` are left empty (call
/// `kinematics` for them) and `ws.force`, `ws.rod` are not used.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_with_base(
    model: &Model,
    modes: &Modes,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
    base: Base,
) -> Result<Evaluation, Singular> {
    #[cfg(target_arch = "x86_64")]
    if simd::active() == simd::Path::Avx2 {
        // SAFETY: the AVX2 path is active only where the CPU has AVX2 (simd::active)
        return unsafe { evaluate_avx2(model, modes, t, y, dy, ws, solver, base) };
    }
    evaluate_body(model, modes, t, y, dy, ws, solver, base)
}

/// The same body compiled for AVX2 (no FMA: the bits equal the portable copy's).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
unsafe fn evaluate_avx2(
    model: &Model,
    modes: &Modes,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
    base: Base,
) -> Result<Evaluation, Singular> {
    evaluate_body(model, modes, t, y, dy, ws, solver, base)
}

#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn evaluate_body(
    model: &Model,
    modes: &Modes,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
    solver: SolverChoice,
    base: Base,
) -> Result<Evaluation, Singular> {
    let n = modes.n_links();
    let c = ws.memo.c_jet(model, t);
    kinematics_arrays(model, modes, &c, y, ws, n);
    // loads (packed), then the cases the packed loop does not cover
    let constant_wind = model.wind_field.is_constant();
    if constant_wind {
        loads_arrays(model, &mut ws.arrays, n);
    } else {
        sample_wind(model, modes, t, ws);
        loads_arrays_in(model, &mut ws.arrays, n, &ws.wind);
    }
    let a = &mut ws.arrays;
    let detached = modes.c_mode == CMode::Disconnected;
    if detached && n > 1 {
        // After disconnection from C the rod Ĉ→P_0 is fictitious: the free end's drag is split
        // along the cable's direction there, link 1's.
        let along = Vec3::new(a.ux[1], a.uy[1], a.uz[1]);
        let vel = Vec3::new(a.vx[0], a.vy[0], a.vz[0]);
        let d = if constant_wind {
            drag(model, &along, a.drag_len[0], &vel)
        } else {
            drag_in(model, &ws.wind[0], &along, a.drag_len[0], &vel)
        };
        let f = model.gravity * a.mass[0] + d;
        (a.fx[0], a.fy[0], a.fz[0]) = (f.x, f.y, f.z);
        a.refresh_fu(0);
    }
    if model.bending_stiffness != 0.0 || model.bending_damping != 0.0 {
        // (rarely on: the couples read u̇ and L from arrays the kinematics no longer fill)
        let (rates, _) = y[Y_HEAD..Y_HEAD + Y_PER_LINK * n].as_chunks::<Y_PER_LINK>();
        for (k, yk) in rates.iter().enumerate() {
            (a.wx[k], a.wy[k], a.wz[k]) = (yk[3], yk[4], yk[5]);
        }
        a.len[..n].copy_from_slice(&ws.len[..n]);
        // (no bending couple between the fictitious rod Ĉ→P_0 and the cable after disconnection)
        add_bending_arrays(model, a, n, usize::from(detached));
        for k in 0..n {
            a.refresh_fu(k);
        }
    }

    // the tip
    let mut info = Evaluation::default();
    let tip_k = n - 1;
    let tip = match tip_mode_now(model, modes) {
        TipModeNow::Track => {
            let (s, dist, jet) = model.track.project_jet(&ws.pos[tip_k], modes.tip_hint);
            let (nt, np1, np2) = track_frame(&jet.d1);
            let v_tip = Vec3::new(a.vx[tip_k], a.vy[tip_k], a.vz[tip_k]);
            let sdot = v_tip.dot(&jet.d1) / jet.d1.norm_squared();
            // a = s̈ r' + ṡ² r'': the normal parts are known (Eqs. 24–25, A8–A9)
            let (b1, b2) = (
                sdot * sdot * jet.d2.dot(&np1),
                sdot * sdot * jet.d2.dot(&np2),
            );
            let v_release = ws.memo.release_velocity(model, t);
            let v = (v_release - v_tip).dot(&nt);
            let thrust = nt * (model.rho * v * v); // Eq. 3
            a.fx[tip_k] += thrust.x;
            a.fy[tip_k] += thrust.y;
            a.fz[tip_k] += thrust.z;
            a.refresh_fu(tip_k);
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

    let sol = &mut ws.sol;
    sol.resize(n);
    // 1/m_n, |u_n|² (kinematics) and f_n·u_n (loads) are in the arrays already
    let shape = a.prepare_joints(n);
    solve_shaped(
        a,
        n,
        shape,
        base,
        c.d2,
        &tip,
        solver,
        model.sim.three_pass_max_turning_rad,
        sol,
    )?;

    // derivatives: u̇ from y, ü = (a_n − a_{n−1})/L_n
    let growing = matches!(base, Base::Growing { .. });
    let (ldot, lddot) = if growing {
        (y[1], sol.lddot)
    } else {
        (0.0, 0.0)
    };
    dy[0] = ldot;
    dy[1] = lddot;
    let (ax, ay, az, inv_len) = (&a.ax[..n], &a.ay[..n], &a.az[..n], &a.inv_len[..n]);
    let accel = &mut sol.accel[..n];
    let mut a_prev = c.d2;
    if growing {
        // d²(L u)/dt² = L̈ u + 2 L̇ u̇ + L ü
        let u = Vec3::new(a.ux[0], a.uy[0], a.uz[0]);
        let w = Vec3::new(y[Y_HEAD + 3], y[Y_HEAD + 4], y[Y_HEAD + 5]);
        a_prev += u * lddot + w * (2.0 * ldot);
    }
    // (rows as `[f64; 6]`, index loops, a_{n−1} read back rather than carried: each row is
    // written whole, and no iterator state is kept on the stack)
    let (derivs, _) = dy[Y_HEAD..Y_HEAD + Y_PER_LINK * n].as_chunks_mut::<Y_PER_LINK>();
    let (rates, _) = y[Y_HEAD..Y_HEAD + Y_PER_LINK * n].as_chunks::<Y_PER_LINK>();
    let (derivs, rates) = (&mut derivs[..n], &rates[..n]);
    let r0 = &rates[0];
    let udd0 = (Vec3::new(ax[0], ay[0], az[0]) - a_prev) * inv_len[0];
    derivs[0] = [r0[3], r0[4], r0[5], udd0.x, udd0.y, udd0.z];
    for k in 1..n {
        let (yk, il) = (&rates[k], inv_len[k]);
        derivs[k] = [
            yk[3],
            yk[4],
            yk[5],
            (ax[k] - ax[k - 1]) * il,
            (ay[k] - ay[k - 1]) * il,
            (az[k] - az[k - 1]) * il,
        ];
    }
    for k in 0..n {
        accel[k] = Vec3::new(ax[k], ay[k], az[k]);
    }
    info.tension_c = sol.tension[0];
    info.lddot = lddot;
    info.solver = sol.solver;
    info.turning = sol.turning;
    info.residual = sol.residual;
    info.tip_force = sol.tip_force;
    Ok(info)
}

/// The kinematics of `evaluate`: u, the link data, the per-link terms that need no force
/// (|u_n|², 1/m_n, 1/L_n, the rod term −L_n|u̇_n|² of Eq. 5) and the velocities into the
/// per-link arrays, positions and lengths into `ws.pos` / `ws.len` (what the recorder reads
/// after an evaluation). u̇ is read from y where it is needed, not copied (`a.wx`… and `a.len`
/// are filled only for the bending couples). Every array is sliced to n first, so the stores
/// carry no bounds checks and need not reload each Vec's pointer. The AoS copies `ws.u`, `ws.w`,
/// `ws.mass`, `ws.vel` are `kinematics`' alone: they are emptied here, so a reader that skipped
/// `kinematics` fails rather than reads stale data.
#[inline(always)]
fn kinematics_arrays(
    model: &Model,
    modes: &Modes,
    c: &Jet,
    y: &[f64],
    ws: &mut Workspace,
    n: usize,
) {
    ws.u.clear();
    ws.w.clear();
    ws.mass.clear();
    ws.vel.clear();
    ws.pos.resize(n, Vec3::zeros());
    ws.len.resize(n, 0.0);
    let a = &mut ws.arrays;
    a.resize(n);
    if n == 0 {
        return;
    }
    // (an index loop over fixed-size rows: the zipped and enumerated chunk iterators kept
    // their state on the stack, a store and reload on every link's path)
    let (rates, _) = y[Y_HEAD..Y_HEAD + Y_PER_LINK * n].as_chunks::<Y_PER_LINK>();
    let (rates, links) = (&rates[..n], &modes.links[..n]);
    let lens = &mut ws.len[..n];
    {
        // every per-link term without a loop-carried value, in one packed pass (these were
        // four: the copies, the loads' rod term, `prepare`'s 1/m and |u|², 1/L for ü)
        let (ux, uy, uz) = (&mut a.ux[..n], &mut a.uy[..n], &mut a.uz[..n]);
        let (mass, drag_len, rod) = (&mut a.mass[..n], &mut a.drag_len[..n], &mut a.rod[..n]);
        let (uu, inv_m, inv_len) = (&mut a.uu[..n], &mut a.inv_m[..n], &mut a.inv_len[..n]);
        for k in 0..n {
            let (yk, link) = (&rates[k], &links[k]);
            let (x, y, z) = (yk[0], yk[1], yk[2]);
            let (wx, wy, wz) = (yk[3], yk[4], yk[5]);
            let (l, m) = (link.length, link.mass);
            (ux[k], uy[k], uz[k]) = (x, y, z);
            (lens[k], mass[k], drag_len[k]) = (l, m, link.drag_length);
            rod[k] = -l * (wx * wx + wy * wy + wz * wz);
            uu[k] = x * x + y * y + z * z;
            inv_m[k] = 1.0 / m;
            inv_len[k] = 1.0 / l;
        }
        // link 0's length is y[0]
        if !matches!(modes.c_mode, CMode::Disconnected | CMode::Elastic) {
            // (disconnected, or the elastic end element: it stretches, it gains no cable)
            (mass[0], drag_len[0]) = (model.rho * y[0], y[0]);
        }
        let w0 = &rates[0][3..];
        lens[0] = y[0];
        rod[0] = -y[0] * (w0[0] * w0[0] + w0[1] * w0[1] + w0[2] * w0[2]);
        inv_m[0] = 1.0 / mass[0];
        inv_len[0] = 1.0 / y[0];
    }
    // positions and velocities are prefix sums from Ĉ (serial, cheap)
    let (vx, vy, vz) = (&mut a.vx[..n], &mut a.vy[..n], &mut a.vz[..n]);
    let pos = &mut ws.pos[..n];
    let (mut p, mut v) = (c.pos, c.d1);
    for k in 0..n {
        let yk = &rates[k];
        let u = Vec3::new(yk[0], yk[1], yk[2]);
        let w = Vec3::new(yk[3], yk[4], yk[5]);
        let l = lens[k];
        p += u * l;
        // (+ 0 off link 0 kept: it is what makes −0 +0, so the bits stay those of before)
        v += w * l + if k == 0 { u * y[1] } else { Vec3::zeros() };
        (vx[k], vy[k], vz[k]) = (v.x, v.y, v.z);
        pos[k] = p;
    }
}

/// Estimated relative error of the three-pass's tensions (three_pass.rs) above which `auto`
/// redoes the solve on the stable path.
pub const AUTO_MAX_RESIDUAL: f64 = 1e-9;

/// Solves the problem held in the arrays with the requested algorithm, writing tensions, L̈,
/// the tip force, the solver, Θ and the residual into `out` and the accelerations into
/// `a.ax`…. `auto`: the three-pass while Θ ≤ theta_max and its conditioning estimate ≤
/// AUTO_MAX_RESIDUAL, else the stable path. Θ comes from the same packed pass as the
/// projections, so `auto` has no separate turning pass.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn solve_arrays(
    a: &mut LinkArrays,
    n: usize,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    choice: SolverChoice,
    theta_max: f64,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let shape = a.prepare(n);
    solve_shaped(a, n, shape, base, base_accel, tip, choice, theta_max, out)
}

/// `solve_arrays` once `prepare`'s projections are in the arrays (`shape`: what it found).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn solve_shaped(
    a: &mut LinkArrays,
    n: usize,
    shape: Shape,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    choice: SolverChoice,
    theta_max: f64,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    out.turning = shape.turning;
    // the two solvers are functions, not closures: a closure does not inherit the caller's
    // `#[target_feature(enable = "avx2")]` and ran SSE2 code inside `evaluate_avx2`
    let right_angle = shape.right_angle;
    match choice {
        SolverChoice::ThreePass => {
            solve_three_pass_arrays(a, n, base, base_accel, tip, right_angle, out)
        }
        SolverChoice::Stable => solve_stable_arrays(a, n, base, base_accel, tip, 0.0, out),
        SolverChoice::Auto => {
            if shape.turning > theta_max {
                return solve_stable_arrays(a, n, base, base_accel, tip, 0.0, out);
            }
            let tried = solve_three_pass_arrays(a, n, base, base_accel, tip, right_angle, out);
            if tried.is_ok() && out.residual <= AUTO_MAX_RESIDUAL {
                return Ok(());
            }
            // a failed three-pass has no residual to report
            let worst = if tried.is_ok() { out.residual } else { 0.0 };
            solve_stable_arrays(a, n, base, base_accel, tip, worst, out)
        }
    }
}

/// The three-pass of `solve_arrays`, with Newton for the accelerations.
#[inline(always)]
fn solve_three_pass_arrays(
    a: &mut LinkArrays,
    n: usize,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    right_angle: bool,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    if right_angle {
        return Err(Singular::RightAngleKink);
    }
    let s = three_pass_arrays(a, n, base, base_accel, tip, &mut out.tension)?;
    a.newton(n, &out.tension);
    out.tip_force = s.tip_force;
    out.lddot = s.lddot;
    out.residual = s.residual;
    out.solver = Some(SolverUsed::ThreePass);
    Ok(())
}

/// The stable path of `solve_arrays`, reporting `residual` (the three-pass's it replaced).
#[inline(always)]
fn solve_stable_arrays(
    a: &mut LinkArrays,
    n: usize,
    base: Base,
    base_accel: Vec3,
    tip: &Tip,
    residual: f64,
    out: &mut ChainSolution,
) -> Result<(), Singular> {
    let (force, lddot) = stable_arrays(a, n, base, base_accel, tip, &mut out.tension)?;
    out.tip_force = force;
    out.lddot = lddot;
    out.residual = residual;
    out.solver = Some(SolverUsed::Stable);
    Ok(())
}
