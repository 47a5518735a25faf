//! The paper's own angle equations, implemented here in the A-measure numbers (corrected per the
//! sheet, /work/shared/notes/equations.md): Eqs. 10–12 and 16–18 for the links, Eq. 5 for the
//! point accelerations, the corrected Z of Eq. 26 and Eqs. 27–30 for the tip sliding on TP,
//! Eq. 24 as the residual D(A) and Eq. 36 (secant) for A_{N1−1}; Eq. 44 for the tensions.
//! With a growing first link (N ≥ 2): Eq. 47 for its velocity, Eqs. 49–51 for k_N1, Eq. 48 for
//! a^{P_N1}, and the secant in L̈ (Eq. 52), T̄ known. Checked against the engine's vector form (`solve_stable`) and the dense oracle on random
//! regular states (|c_n|, |c̄_n| ≥ cos 0.7, |X|, |Y| ≥ 0.2).
//!
//! Tolerance 1e-9 relative (tensions to max|T|, accelerations to max|a|, tip force to
//! max(|F|, max|T|)): the scalar recursion on ≤ 7 regular links has divisors ≥ ~0.2 and Θ ≲ 4,
//! so its rounding is ≲ 1e-12 (measured worst is printed); a formula slip is O(1). The
//! printed (uncorrected) Z is run as a mutant to show the comparison does fail on a slip.

// index loops over links read like the equations
#![allow(clippy::needless_range_loop)]

mod oracle;

use cablesweep::dynamics::chain::{Base, ChainProblem, ChainSolution, Tip};
use cablesweep::dynamics::stable::{solve_stable, Tridiagonal};
use cablesweep::trajectory::Vec3;
use oracle::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One random state in the paper's variables.
struct AngleState {
    rho: f64,
    len: Vec<f64>,
    q: Vec<f64>,
    qb: Vec<f64>,
    qd: Vec<f64>,
    qbd: Vec<f64>,
    /// D^{P_n}: every known force on P_n except the tip's thrust
    d: Vec<V3>,
    a_c: V3,
    theta: f64,
    phi: f64,
    theta_dot: f64,
    phi_dot: f64,
    /// ρv² of Eq. 3
    thrust: f64,
    /// v^{P_N2}, from the rates (tangent to TP by construction)
    v_tip: V3,
    /// v^{P_{N2−1}}
    v_prev_tip: V3,
    /// Some((T̄, L̇)) when the first link grows (§4, Eqs. 47–52)
    growing: Option<(f64, f64)>,
}

/// §0: c_1n = u_n, c_2n, c_3n from (q, q̄).
fn triad(q: f64, qb: f64) -> (V3, V3, V3) {
    let (s, c) = q.sin_cos();
    let (sb, cb) = qb.sin_cos();
    ([c * cb, s, c * sb], [-s * cb, c, -s * sb], [-sb, 0.0, cb])
}

/// §0: (n_t, n_p1, n_p2) from (θ, φ).
fn track_triad(theta: f64, phi: f64) -> (V3, V3, V3) {
    let (st, ct) = theta.sin_cos();
    let (sp, cp) = phi.sin_cos();
    (
        [ct * cp, st, ct * sp],
        [-st * cp, ct, -st * sp],
        [-sp, 0.0, cp],
    )
}

fn random_state(rng: &mut ChaCha8Rng, n: usize, grow: bool) -> AngleState {
    loop {
        let growing = grow.then(|| (rng.gen_range(0.0..5.0), rng.gen_range(-5.0..20.0)));
        let rho = 2.8e-4;
        let len: Vec<f64> = (0..n).map(|_| rng.gen_range(0.5..4.0)).collect();
        let q: Vec<f64> = (0..n).map(|_| rng.gen_range(-0.7..0.7)).collect();
        let qb: Vec<f64> = (0..n).map(|_| rng.gen_range(-0.7..0.7)).collect();
        let mut qd: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let mut qbd: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let d: Vec<V3> = len
            .iter()
            .map(|l| {
                let drag = scale(random_unit(rng), l * rng.gen_range(0.0..0.15));
                add([0.0, -9.81 * rho * l, 0.0], drag)
            })
            .collect();
        let a_c = scale(random_unit(rng), rng.gen_range(0.0..15.0));
        let v_c = scale(random_unit(rng), rng.gen_range(0.0..6.0));
        let theta = rng.gen_range(-0.6..0.6);
        let phi = rng.gen_range(-0.6..0.6);
        let (nt, np1, np2) = track_triad(theta, phi);
        let k = n - 1;
        let (u, c2, c3) = triad(q[k], qb[k]);
        let (x_, y_) = (-dot(u, np1), dot(u, nt));
        if x_.abs() < 0.2 || y_.abs() < 0.2 {
            continue;
        }
        // Eq. 4 up to P_{N2−1}
        let mut v = v_c; // v^Ĉ
        for j in 0..k {
            let (_, c2j, c3j) = triad(q[j], qb[j]);
            let cj = q[j].cos();
            v = add(
                v,
                scale(add(scale(c2j, qd[j]), scale(c3j, cj * qbd[j])), len[j]),
            );
        }
        let v_prev_tip = v;
        // tip link's rates from Eq. 1 (v^{P_N2}·n_pi = 0): a 2×2 solve for (q̇, c q̄̇)
        let (a11, a12, a21, a22) = (dot(c2, np1), dot(c3, np1), dot(c2, np2), dot(c3, np2));
        let (r1, r2) = (-dot(v, np1) / len[k], -dot(v, np2) / len[k]);
        let det = a11 * a22 - a12 * a21;
        let x1 = (r1 * a22 - a12 * r2) / det;
        let x2 = (a11 * r2 - a21 * r1) / det;
        qd[k] = x1;
        qbd[k] = x2 / q[k].cos();
        let v_tip = add(v, scale(add(scale(c2, qd[k]), scale(c3, x2)), len[k]));
        if qd[k].abs() > 20.0 || qbd[k].abs() > 20.0 {
            continue;
        }
        return AngleState {
            rho,
            len,
            q,
            qb,
            qd,
            qbd,
            d,
            a_c,
            theta,
            phi,
            theta_dot: rng.gen_range(-2.0..2.0),
            phi_dot: rng.gen_range(-2.0..2.0),
            thrust: 2.8e-4 * rng.gen_range(0.0f64..30.0).powi(2),
            v_tip,
            v_prev_tip,
            growing,
        };
    }
}

#[derive(Clone, Copy, PartialEq)]
enum ZForm {
    Corrected,
    /// as printed: the velocity in Z taken at P_{N2−1}
    Printed,
}

struct PassOut {
    /// A_{n−1} for each link n (A_{N1−1} first)
    a_meas: Vec<f64>,
    accel: Vec<V3>,
    f1: f64,
    f2: f64,
    d: f64,
}

/// One forward pass of the paper's scalar recursion for a trial A = A_{N1−1} (Eq. 36), or a
/// trial L̈ when the first link grows (Eq. 52; then A_{N1−1} = T̄ c c̄ is known).
fn paper_pass(st: &AngleState, guess: f64, z_form: ZForm) -> PassOut {
    let n = st.len.len();
    let rho = st.rho;
    let mut a_prev = st.a_c;
    let mut a_meas_prev = match st.growing {
        None => guess,
        Some((tbar, _)) => tbar * st.q[0].cos() * st.qb[0].cos(),
    };
    let (ldot, lddot) = match st.growing {
        None => (0.0, 0.0),
        Some((_, ldot)) => (ldot, guess),
    };
    let mut a_meas = Vec::with_capacity(n);
    let mut accel = Vec::with_capacity(n);
    // Eqs. 10–12
    let kvec = |j: usize, a_m: f64, ap: V3| -> (f64, f64, f64) {
        let (s, c) = st.q[j].sin_cos();
        let (sb, cb) = st.qb[j].sin_cos();
        let (t, tb) = (s / c, sb / cb);
        let (l, qd, qbd) = (st.len[j], st.qd[j], st.qbd[j]);
        let k1 = -a_m
            - rho * l * (ap[0] - l * c * cb * (qd * qd + qbd * qbd) + 2.0 * l * s * sb * qd * qbd)
            + st.d[j][0];
        let k2 = -a_m * t / cb - rho * l * (ap[1] - l * s * qd * qd) + st.d[j][1];
        let k3 = -a_m * tb
            - rho * l * (ap[2] - l * c * sb * (qd * qd + qbd * qbd) - 2.0 * l * s * cb * qd * qbd)
            + st.d[j][2];
        if j == 0 && st.growing.is_some() {
            // Eqs. 49–51: the L̇ and L̈ terms of the growing link (−T̄ c c̄ = −A_{N1−1} above)
            let k1 = k1 - rho * l * (-2.0 * (c * sb * qbd + cb * s * qd) * ldot + c * cb * lddot);
            let k2 = k2 - rho * l * (2.0 * c * qd * ldot + s * lddot);
            let k3 = k3 - rho * l * (-2.0 * (s * sb * qd - c * cb * qbd) * ldot + c * sb * lddot);
            return (k1, k2, k3);
        }
        (k1, k2, k3)
    };
    // Eq. 5
    let eq5 = |j: usize, ap: V3, qdd: f64, qbdd: f64| -> V3 {
        let (s, c) = st.q[j].sin_cos();
        let (c1, c2, c3) = triad(st.q[j], st.qb[j]);
        let (l, qd, qbd) = (st.len[j], st.qd[j], st.qbd[j]);
        let mut a = ap;
        a = add(a, scale(c1, -l * (qd * qd + c * c * qbd * qbd)));
        a = add(a, scale(c2, l * (qdd + s * c * qbd * qbd)));
        a = add(a, scale(c3, -l * (2.0 * s * qd * qbd - c * qbdd)));
        if j == 0 && st.growing.is_some() {
            // Eq. 48: + L̈ c_1 + 2 q̇ L̇ c_2 + 2 c q̄̇ L̇ c_3
            a = add(a, scale(c1, lddot));
            a = add(a, scale(c2, 2.0 * qd * ldot));
            a = add(a, scale(c3, 2.0 * c * qbd * ldot));
        }
        a
    };
    for j in 0..n - 1 {
        a_meas.push(a_meas_prev);
        let (k1, k2, k3) = kvec(j, a_meas_prev, a_prev);
        let (s, c) = st.q[j].sin_cos();
        let (sb, cb) = st.qb[j].sin_cos();
        let t = s / c;
        let l = st.len[j];
        let tp = st.q[j + 1].tan();
        let (sbp, cbp) = st.qb[j + 1].sin_cos();
        let tbp = sbp / cbp;
        // Eq. 16
        let a_n = -(k1 * cb + k2 * t + k3 * sb) * c / (c * cb + tp * s / cbp + sb * c * tbp);
        // Eqs. 17, 18
        let qdd = (k2 + a_n * tp / cbp) / (rho * l * l * c);
        let qbdd = (k3 + a_n * tbp + rho * l * l * s * sb * qdd) / (rho * l * l * c * cb);
        let a = eq5(j, a_prev, qdd, qbdd);
        accel.push(a);
        a_prev = a;
        a_meas_prev = a_n;
    }
    // the tip, n = N2: Eqs. 10–12, 26 (corrected Z), 27–30, 5, 24
    let j = n - 1;
    a_meas.push(a_meas_prev);
    let (k1, k2, k3) = kvec(j, a_meas_prev, a_prev);
    let (s, c) = st.q[j].sin_cos();
    let (sb, cb) = st.qb[j].sin_cos();
    let (t, tb) = (s / c, sb / cb);
    let (l, qd, qbd) = (st.len[j], st.qd[j], st.qbd[j]);
    let (sth, cth) = st.theta.sin_cos();
    let (sph, cph) = st.phi.sin_cos();
    let sigma = (st.phi - st.qb[j]).sin();
    let gamma = (st.phi - st.qb[j]).cos();
    let x_ = sth * c * gamma - cth * s;
    let y_ = cth * c * gamma + sth * s;
    let v = match z_form {
        ZForm::Corrected => st.v_tip,
        ZForm::Printed => st.v_prev_tip,
    };
    let z = -a_prev[0] * sph + a_prev[2] * cph - (v[0] * cph + v[2] * sph) * st.phi_dot
        + l * c * sigma * (qd * qd + qbd * qbd)
        - 2.0 * l * s * gamma * qd * qbd;
    let rv2 = st.thrust;
    let f2 = k1 * sph - k3 * cph - rho * l * z; // Eq. 28
    let f1 =
        (c * (k1 * cph * gamma + k2 * t + k3 * sph * gamma + rho * l * sigma * z) + rv2 * y_) / x_; // Eq. 27
    let qdd = (k2 + f1 * cth + rv2 * sth) / (rho * l * l * c); // Eq. 29
    let qbdd =
        (rv2 * sph * cth - f1 * sph * sth + f2 * cph + k3) / (rho * l * l * c * cb) + t * tb * qdd; // Eq. 30
    let a = eq5(j, a_prev, qdd, qbdd);
    accel.push(a);
    let v1 = st.v_tip[0];
    let d = -a[0] * sth * cph + a[1] * cth - a[2] * sth * sph - v1 * st.theta_dot / (cth * cph); // Eq. 24
    PassOut {
        a_meas,
        accel,
        f1,
        f2,
        d,
    }
}

/// The paper's three-pass (Eq. 36) and the conversion to tensions (Eq. 44, and A_n = T_n c' c̄').
fn paper_three_pass(st: &AngleState, z_form: ZForm) -> OSolution {
    // Guesses: A'' = 1 N; for L̈ the scale of T̄/(ρL) for this fibre, 1e4 m/s² (a guess of
    // 1 m/s² extrapolates the secant 10⁴-fold and was measured to lose 4 digits, 1.5e-8).
    let (a1, a2) = (0.0, if st.growing.is_some() { 1e4 } else { 1.0 });
    let d1 = paper_pass(st, a1, z_form).d;
    let d2 = paper_pass(st, a2, z_form).d;
    let a = (a1 * d2 - a2 * d1) / (d2 - d1);
    let out = paper_pass(st, a, z_form);
    let mut tension: Vec<f64> = (0..st.len.len())
        .map(|j| out.a_meas[j] / (st.q[j].cos() * st.qb[j].cos()))
        .collect();
    let mut lddot = 0.0;
    if let Some((tbar, _)) = st.growing {
        tension[0] = tbar;
        lddot = a;
    }
    let (_, np1, np2) = track_triad(st.theta, st.phi);
    OSolution {
        tension,
        accel: out.accel,
        tip_force: add(scale(np1, out.f1), scale(np2, out.f2)),
        lddot,
    }
}

/// The same state in vector form (§6): u = c_1, rod = −L(q̇² + c²q̄̇²), b1 = v_1θ̇/(cθcφ),
/// b2 = v_1φ̇/cφ, thrust ρv²n_t added to the tip's force.
fn vector_problem(st: &AngleState) -> OProblem {
    let n = st.len.len();
    let (nt, np1, np2) = track_triad(st.theta, st.phi);
    let u = (0..n).map(|j| triad(st.q[j], st.qb[j]).0).collect();
    let mut force = st.d.clone();
    force[n - 1] = add(force[n - 1], scale(nt, st.thrust));
    let rod = (0..n)
        .map(|j| {
            let c = st.q[j].cos();
            -st.len[j] * (st.qd[j].powi(2) + c * c * st.qbd[j].powi(2))
        })
        .collect();
    let v1 = st.v_tip[0];
    let (cth, cph) = (st.theta.cos(), st.phi.cos());
    OProblem {
        u,
        mass: st.len.iter().map(|l| st.rho * l).collect(),
        force,
        rod,
        base_accel: st.a_c,
        base: match st.growing {
            None => OBase::TensionUnknown,
            Some((tension, _)) => OBase::Growing { tension },
        },
        tip: OTip::Track {
            normals: [np1, np2],
            b: [v1 * st.theta_dot / (cth * cph), v1 * st.phi_dot / cph],
        },
    }
}

fn v3(a: V3) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn engine_stable(p: &OProblem) -> ChainSolution {
    let u: Vec<Vec3> = p.u.iter().map(|&a| v3(a)).collect();
    let force: Vec<Vec3> = p.force.iter().map(|&a| v3(a)).collect();
    let OTip::Track { normals, b } = p.tip else {
        unreachable!()
    };
    let cp = ChainProblem {
        u: &u,
        mass: &p.mass,
        force: &force,
        rod: &p.rod,
        base_accel: v3(p.base_accel),
        base: match p.base {
            OBase::TensionUnknown => Base::TensionUnknown,
            OBase::Growing { tension } => Base::Growing { tension },
        },
        tip: Tip::Track {
            nt: v3(cross(normals[0], normals[1])),
            np1: v3(normals[0]),
            np2: v3(normals[1]),
            b1: b[0],
            b2: b[1],
        },
    };
    let mut sol = ChainSolution::default();
    solve_stable(&cp, &mut Tridiagonal::default(), &mut sol).unwrap();
    sol
}

fn against(reference: &OSolution, s: &OSolution) -> f64 {
    rel_diff(reference, &s.tension, &s.accel, s.tip_force, s.lddot)
}

#[test]
fn tip_frame_and_triads_are_orthonormal_and_dextral() {
    // §0 claims; checked so the conversions below rest on something (1e-15: a few roundings)
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    for _ in 0..100 {
        let (a, b) = (rng.gen_range(-1.5..1.5), rng.gen_range(-3.0..3.0));
        for (e1, e2, e3) in [triad(a, b), track_triad(a, b)] {
            for (x, y) in [(e1, e2), (e2, e3), (e1, e3)] {
                assert!(dot(x, y).abs() < 1e-15);
            }
            assert!(
                norm(sub(cross(e2, e3), e1)) < 1e-15,
                "e1 = e2 × e3 (dextral)"
            );
        }
    }
}

#[test]
fn paper_angle_equations_match_vector_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(2026);
    let (mut worst_stable, mut worst_oracle, mut worst_mutant): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for case in 0..300 {
        // the growing first link (Eqs. 47–52) for N ≥ 2; the paper does not cover a growing
        // link that is also the tip (see the sheet, §2 "26 Z, growing tip link")
        let n = 1 + case % 7;
        let grow = n >= 2 && case % 2 == 1;
        let st = random_state(&mut rng, n, grow);
        let paper = paper_three_pass(&st, ZForm::Corrected);
        let p = vector_problem(&st);
        let oracle = solve_dense(&p);
        let s = engine_stable(&p);
        let accel: Vec<V3> = s.accel.iter().map(|a| [a.x, a.y, a.z]).collect();
        let f = [s.tip_force.x, s.tip_force.y, s.tip_force.z];
        let e_stable = rel_diff(&paper, &s.tension, &accel, f, s.lddot);
        let e_oracle = against(&oracle, &paper);
        assert!(
            e_stable <= 1e-9,
            "case {case} (N={n}, growing {grow}): paper vs solve_stable {e_stable:e}"
        );
        assert!(
            e_oracle <= 1e-9,
            "case {case} (N={n}, growing {grow}): paper vs oracle {e_oracle:e}"
        );
        worst_stable = worst_stable.max(e_stable);
        worst_oracle = worst_oracle.max(e_oracle);
        let mutant = paper_three_pass(&st, ZForm::Printed);
        worst_mutant = worst_mutant.max(against(&oracle, &mutant));
    }
    eprintln!(
        "paper's angle form vs solve_stable: worst {worst_stable:.2e}; vs oracle {worst_oracle:.2e}; printed-Z mutant {worst_mutant:.2e}"
    );
    // the comparison can fail: the printed Z (velocity at P_{N2−1}) is off at O(1)
    assert!(
        worst_mutant > 1e-2,
        "printed Z should be detectably wrong ({worst_mutant:e})"
    );
}

/// The sheet (§3, Eq. 33): D(A) is exactly affine in A — a third guess lies on the line.
#[test]
fn paper_residual_is_affine_in_a() {
    let mut rng = ChaCha8Rng::seed_from_u64(77);
    for case in 0..100 {
        let n = 1 + case % 7;
        let st = random_state(&mut rng, n, n >= 2 && case % 2 == 1);
        let d = |a: f64| paper_pass(&st, a, ZForm::Corrected).d;
        let (d0, d1, d3) = (d(0.0), d(1.0), d(3.0));
        let line = d0 + 3.0 * (d1 - d0);
        // rounding of three passes with terms up to ~|D|: 1e-10 of the scale
        let scale_ = d0.abs().max(d1.abs()).max(d3.abs());
        assert!(
            (d3 - line).abs() <= 1e-10 * scale_,
            "case {case}: {d3} vs {line}"
        );
    }
}
