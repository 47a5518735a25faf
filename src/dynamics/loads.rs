//! Known forces on the point masses: gravity, aerodynamic drag, optional bending couples
//! (comment 6, as transverse force pairs on the rods), and the tip's thrust T = ρv²n_t (Eq. 3).

use crate::model::Model;
use crate::trajectory::Vec3;

/// Drag on P_n from the link ending at it (length `len`, direction `u`), velocity `v`:
/// w = V_wind − v split along u; D = ½ ρ_air d L (C_n |w_n| w_n + π C_t |w_t| w_t).
pub fn drag(model: &Model, u: &Vec3, len: f64, v: &Vec3) -> Vec3 {
    let w = model.wind - v;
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

/// Bending energy (for energy checks).
pub fn bending_energy(model: &Model, u: &[Vec3], len: &[f64]) -> f64 {
    (0..u.len().saturating_sub(1))
        .map(|j| {
            model.bending_stiffness / (0.5 * (len[j] + len[j + 1])) * (1.0 - u[j].dot(&u[j + 1]))
        })
        .sum()
}
