//! Known forces on the point masses: gravity, aerodynamic drag, optional bending couples
//! (comment 6, as transverse force pairs on the rods), and the tip's thrust T = ρv²n_t (Eq. 3).

use super::soa::LinkArrays;
use crate::model::Model;
use crate::trajectory::Vec3;

/// Drag on P_n from the link ending at it (length `len`, direction `u`), velocity `v`:
/// w = V_wind − v split along u; D = ½ ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t).
pub fn drag(model: &Model, u: &Vec3, len: f64, v: &Vec3) -> Vec3 {
    drag_in(model, &model.wind, u, len, v)
}

/// `drag` in the wind `wind` (the wind field's value at P_n) rather than the mean.
pub fn drag_in(model: &Model, wind: &Vec3, u: &Vec3, len: f64, v: &Vec3) -> Vec3 {
    let w = wind - v;
    let along = w.dot(u); // |w_t| = |w·u| since |u| = 1
    let w_t = u * along;
    let w_n = w - w_t;
    let q = 0.5 * model.air_density * model.diameter * len;
    (w_n * (model.drag_normal * w_n.norm())
        + w_t * (std::f64::consts::PI * model.drag_tangential * along.abs()))
        * q
}

/// Adds the bending forces: energy Σ_j (EI/ℓ_j)(1 − u_j·u_{j+1}), ℓ_j the mean length of the
/// two links, plus a Rayleigh damping ½(c/ℓ_j)(d/dt u_j·u_{j+1})². Each rod's transverse
/// generalized force g⊥ becomes +g⊥/L on its end and −g⊥/L on its start (the start of link 0
/// is Ĉ, whose share the platform absorbs). Joints before `first_joint` carry no couple.
pub fn add_bending(
    model: &Model,
    u: &[Vec3],
    w: &[Vec3],
    len: &[f64],
    first_joint: usize,
    force: &mut [Vec3],
) {
    if model.bending_stiffness == 0.0 && model.bending_damping == 0.0 {
        return;
    }
    for j in first_joint..u.len().saturating_sub(1) {
        let (ua, ub) = (u[j], u[j + 1]);
        let ell = 0.5 * (len[j] + len[j + 1]);
        let cos = ua.dot(&ub);
        let rate = w[j].dot(&ub) + ua.dot(&w[j + 1]);
        let k = (model.bending_stiffness - model.bending_damping * rate) / ell;
        let ga = (ub - ua * cos) * k; // −∂E/∂u_a, transverse to u_a
        let gb = (ua - ub * cos) * k;
        force[j] += ga / len[j];
        if j > 0 {
            force[j - 1] -= ga / len[j];
        }
        force[j + 1] += gb / len[j + 1];
        force[j] -= gb / len[j + 1];
    }
}

/// Gravity and drag on every point from the arrays (`drag` written out per component so the
/// loop packs), with f_n·u_n for the solvers (`LinkArrays::prepare`'s, fused here: one pass
/// over u and f instead of two). The rod term −L|u̇|² of Eq. 5 is the kinematics' (rhs.rs).
#[inline(always)]
pub fn loads_arrays(model: &Model, a: &mut LinkArrays, n: usize) {
    let (wind, g) = (model.wind, model.gravity);
    let half_rho_d = 0.5 * model.air_density * model.diameter;
    let (c_n, c_t) = (
        model.drag_normal,
        std::f64::consts::PI * model.drag_tangential,
    );
    let (ux, uy, uz) = (&a.ux[..n], &a.uy[..n], &a.uz[..n]);
    let (vx, vy, vz) = (&a.vx[..n], &a.vy[..n], &a.vz[..n]);
    let (mass, drag_len) = (&a.mass[..n], &a.drag_len[..n]);
    let (fx, fy, fz, fu) = (
        &mut a.fx[..n],
        &mut a.fy[..n],
        &mut a.fz[..n],
        &mut a.fu[..n],
    );
    for k in 0..n {
        let f = drag_parts(
            (wind.x - vx[k], wind.y - vy[k], wind.z - vz[k]),
            (ux[k], uy[k], uz[k]),
            half_rho_d * drag_len[k],
            c_n,
            c_t,
        );
        let (x, y, z) = (
            g.x * mass[k] + f.0,
            g.y * mass[k] + f.1,
            g.z * mass[k] + f.2,
        );
        (fx[k], fy[k], fz[k]) = (x, y, z);
        fu[k] = x * ux[k] + y * uy[k] + z * uz[k];
    }
}

/// `loads_arrays` with the wind `wind[k]` at each point (a wind field that is not constant).
#[inline(always)]
#[allow(clippy::needless_range_loop)]
pub fn loads_arrays_in(model: &Model, a: &mut LinkArrays, n: usize, wind: &[Vec3]) {
    let g = model.gravity;
    let half_rho_d = 0.5 * model.air_density * model.diameter;
    let (c_n, c_t) = (
        model.drag_normal,
        std::f64::consts::PI * model.drag_tangential,
    );
    for k in 0..n {
        let f = drag_parts(
            (
                wind[k].x - a.vx[k],
                wind[k].y - a.vy[k],
                wind[k].z - a.vz[k],
            ),
            (a.ux[k], a.uy[k], a.uz[k]),
            half_rho_d * a.drag_len[k],
            c_n,
            c_t,
        );
        a.fx[k] = g.x * a.mass[k] + f.0;
        a.fy[k] = g.y * a.mass[k] + f.1;
        a.fz[k] = g.z * a.mass[k] + f.2;
        a.refresh_fu(k);
    }
}

/// The drag law of `drag` on components: relative air velocity w, direction u, ½ρ_air d L.
#[inline(always)]
pub fn drag_parts(
    w: (f64, f64, f64),
    u: (f64, f64, f64),
    q: f64,
    c_n: f64,
    c_t_pi: f64,
) -> (f64, f64, f64) {
    let along = w.0 * u.0 + w.1 * u.1 + w.2 * u.2;
    let (tx, ty, tz) = (u.0 * along, u.1 * along, u.2 * along);
    let (nx, ny, nz) = (w.0 - tx, w.1 - ty, w.2 - tz);
    let sn = c_n * (nx * nx + ny * ny + nz * nz).sqrt();
    let st = c_t_pi * along.abs();
    (
        (nx * sn + tx * st) * q,
        (ny * sn + ty * st) * q,
        (nz * sn + tz * st) * q,
    )
}

/// `add_bending` on the arrays (the same couples; rarely on, so left scalar).
pub fn add_bending_arrays(model: &Model, a: &mut LinkArrays, n: usize, first_joint: usize) {
    if model.bending_stiffness == 0.0 && model.bending_damping == 0.0 {
        return;
    }
    let v = |x: &[f64], y: &[f64], z: &[f64], k: usize| Vec3::new(x[k], y[k], z[k]);
    for j in first_joint..n.saturating_sub(1) {
        let (ua, ub) = (v(&a.ux, &a.uy, &a.uz, j), v(&a.ux, &a.uy, &a.uz, j + 1));
        let (wa, wb) = (v(&a.wx, &a.wy, &a.wz, j), v(&a.wx, &a.wy, &a.wz, j + 1));
        let ell = 0.5 * (a.len[j] + a.len[j + 1]);
        let cos = ua.dot(&ub);
        let rate = wa.dot(&ub) + ua.dot(&wb);
        let k = (model.bending_stiffness - model.bending_damping * rate) / ell;
        let ga = (ub - ua * cos) * k / a.len[j];
        let gb = (ua - ub * cos) * k / a.len[j + 1];
        let mut add = |k: usize, f: Vec3| {
            a.fx[k] += f.x;
            a.fy[k] += f.y;
            a.fz[k] += f.z;
        };
        add(j, ga - gb);
        if j > 0 {
            add(j - 1, -ga);
        }
        add(j + 1, gb);
    }
}
