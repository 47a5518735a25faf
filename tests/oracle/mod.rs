//! Independent test oracles for the constraint-force solvers.
//!
//! Everything here is written from the physics (a chain of point masses joined by inextensible
//! rods), not from the engine's algebra, and uses its own plain-array types so that it shares no
//! code with `src/`. The acceleration oracle assembles all of Newton's equations, all rod
//! equations and the tip/base conditions as ONE dense linear system in maximal coordinates
//! (every a_n, every T_n or L̈, the tip's constraint-force components) and solves it with
//! nalgebra's full-pivot LU plus one step of iterative refinement.
#![allow(dead_code, clippy::needless_range_loop)]

use nalgebra::{DMatrix, DVector};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

pub type V3 = [f64; 3];

pub fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
pub fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
pub fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
pub fn unit(a: V3) -> V3 {
    scale(a, 1.0 / norm(a))
}
pub fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// What is unknown at the base.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OBase {
    /// Link 0 has fixed length; its tension T_0 is unknown.
    TensionUnknown,
    /// Link 0 grows: T_0 = tension is given, L̈ is unknown and enters rod 0's equation.
    Growing { tension: f64 },
}

/// The tip's end condition.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum OTip {
    /// a_tip·e_i = b_i for the two given directions; constraint force F = F_1 e_1 + F_2 e_2.
    Track { normals: [V3; 2], b: [f64; 2] },
    /// a_tip = accel; F ∈ R³ unknown.
    Prescribed { accel: V3 },
    /// F = 0.
    Free,
}

#[derive(Debug, Clone)]
pub struct OProblem {
    pub u: Vec<V3>,
    pub mass: Vec<f64>,
    pub force: Vec<V3>,
    pub rod: Vec<f64>,
    pub base_accel: V3,
    pub base: OBase,
    pub tip: OTip,
}

#[derive(Debug, Clone)]
pub struct OSolution {
    pub tension: Vec<f64>,
    pub accel: Vec<V3>,
    pub tip_force: V3,
    pub lddot: f64,
}

impl OProblem {
    fn tip_dirs(&self) -> Vec<V3> {
        match self.tip {
            OTip::Track { normals, .. } => normals.to_vec(),
            OTip::Prescribed { .. } => vec![[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
            OTip::Free => vec![],
        }
    }
}

/// Solves the constraint-force problem as one dense (4N + k) × (4N + k) system.
///
/// Unknowns: a_n (3N), then x_n = T_n / M (N; x_0 = L̈ when the base grows), then the tip
/// force components / M (k = 2, 3 or 0). M is the mean point mass: with T and F measured in
/// units of M and each Newton row divided by its m_n, every coefficient is O(1), so LU sees a
/// well-scaled matrix.
pub fn assemble(p: &OProblem) -> (DMatrix<f64>, DVector<f64>) {
    let n = p.u.len();
    let dirs = p.tip_dirs();
    let k = dirs.len();
    let dim = 4 * n + k;
    let m_ref = p.mass.iter().sum::<f64>() / n as f64;
    let growing = matches!(p.base, OBase::Growing { .. });
    let mut a = DMatrix::<f64>::zeros(dim, dim);
    let mut b = DVector::<f64>::zeros(dim);
    let ia = |j: usize, c: usize| 3 * j + c;
    let it = |j: usize| 3 * n + j;
    let if_ = |i: usize| 4 * n + i;
    // Newton: m_j a_j + T_j u_j − T_{j+1} u_{j+1} − F(tip) = f_j, divided by m_j.
    for j in 0..n {
        let mj = p.mass[j];
        for c in 0..3 {
            let row = 3 * j + c;
            a[(row, ia(j, c))] = 1.0;
            b[row] = p.force[j][c] / mj;
            if j == 0 && growing {
                if let OBase::Growing { tension } = p.base {
                    b[row] -= tension * p.u[0][c] / mj;
                }
            } else {
                a[(row, it(j))] += m_ref / mj * p.u[j][c];
            }
            if j + 1 < n {
                a[(row, it(j + 1))] -= m_ref / mj * p.u[j + 1][c];
            } else {
                for (i, e) in dirs.iter().enumerate() {
                    a[(row, if_(i))] -= m_ref / mj * e[c];
                }
            }
        }
    }
    // Rods: (a_j − a_{j−1})·u_j = rod_j (+ L̈ for j = 0 when growing), a_{−1} = a_C.
    for j in 0..n {
        let row = 3 * n + j;
        for c in 0..3 {
            a[(row, ia(j, c))] += p.u[j][c];
            if j > 0 {
                a[(row, ia(j - 1, c))] -= p.u[j][c];
            }
        }
        b[row] = p.rod[j];
        if j == 0 {
            b[row] += dot(p.base_accel, p.u[0]);
            if growing {
                a[(row, it(0))] -= 1.0;
            }
        }
    }
    // Tip: a_tip·e_i = prescribed value.
    let targets: Vec<f64> = match p.tip {
        OTip::Track { b, .. } => b.to_vec(),
        OTip::Prescribed { accel } => accel.to_vec(),
        OTip::Free => vec![],
    };
    for (i, e) in dirs.iter().enumerate() {
        let row = 4 * n + i;
        for c in 0..3 {
            a[(row, ia(n - 1, c))] = e[c];
        }
        b[row] = targets[i];
    }
    (a, b)
}

pub fn solve_dense(p: &OProblem) -> OSolution {
    let n = p.u.len();
    let k = p.tip_dirs().len();
    let dirs = p.tip_dirs();
    let m_ref = p.mass.iter().sum::<f64>() / n as f64;
    let ia = |j: usize, c: usize| 3 * j + c;
    let it = |j: usize| 3 * n + j;
    let if_ = |i: usize| 4 * n + i;
    let _ = k;
    let (a, b) = assemble(p);
    // Full-pivot LU (nalgebra) for the small systems; for the long arcs (dim > 300) Gaussian
    // elimination with partial pivoting that skips structural zeros (the matrix is sparse and
    // nalgebra's dense LU of a 690² matrix costs ~0.3 s at the test opt-level). The two are
    // compared on random problems in `tests/chain_oracle.rs`. One step of iterative refinement
    // either way (cheap insurance; the system is well scaled).
    let x = if a.nrows() <= 300 {
        let lu = a.clone().full_piv_lu();
        let mut x = lu.solve(&b).expect("oracle: singular constraint system");
        let r = &b - &a * &x;
        if let Some(dx) = lu.solve(&r) {
            x += dx;
        }
        x
    } else {
        sparse_gauss_refined(&a, &b)
    };
    let accel = (0..n)
        .map(|j| [x[ia(j, 0)], x[ia(j, 1)], x[ia(j, 2)]])
        .collect();
    let mut tension: Vec<f64> = (0..n).map(|j| x[it(j)] * m_ref).collect();
    let mut lddot = 0.0;
    if let OBase::Growing { tension: t0 } = p.base {
        lddot = x[it(0)];
        tension[0] = t0;
    }
    let mut tip_force = [0.0; 3];
    for (i, e) in dirs.iter().enumerate() {
        tip_force = add(tip_force, scale(*e, x[if_(i)] * m_ref));
    }
    OSolution {
        tension,
        accel,
        tip_force,
        lddot,
    }
}

/// Solves A x = b by Gaussian elimination with partial (row) pivoting, touching only nonzero
/// entries of the pivot row and column, plus one step of iterative refinement.
pub fn sparse_gauss_refined(a: &DMatrix<f64>, b: &DVector<f64>) -> DVector<f64> {
    let solve = |rhs: &DVector<f64>| -> DVector<f64> {
        let n = a.nrows();
        // row-major working copy
        let mut m: Vec<Vec<f64>> = (0..n)
            .map(|i| (0..n).map(|j| a[(i, j)]).collect())
            .collect();
        let mut r: Vec<f64> = rhs.iter().copied().collect();
        for k in 0..n {
            // partial pivoting: the largest |m[i][k]| for i ≥ k
            let p = (k..n)
                .max_by(|&i, &j| m[i][k].abs().partial_cmp(&m[j][k].abs()).unwrap())
                .unwrap();
            assert!(m[p][k] != 0.0, "oracle: singular constraint system");
            m.swap(k, p);
            r.swap(k, p);
            let cols: Vec<usize> = (k + 1..n).filter(|&j| m[k][j] != 0.0).collect();
            for i in k + 1..n {
                let f = m[i][k];
                if f == 0.0 {
                    continue;
                }
                let w = f / m[k][k];
                m[i][k] = 0.0;
                for &j in &cols {
                    m[i][j] -= w * m[k][j];
                }
                r[i] -= w * r[k];
            }
        }
        let mut x = vec![0.0; n];
        for k in (0..n).rev() {
            let mut acc = r[k];
            for j in k + 1..n {
                if m[k][j] != 0.0 {
                    acc -= m[k][j] * x[j];
                }
            }
            x[k] = acc / m[k][k];
        }
        DVector::from_vec(x)
    };
    let mut x = solve(b);
    let res = b - a * &x;
    x += solve(&res);
    x
}

/// The largest violation of the stated equations by `s`, written directly from the physics
/// (not from the matrix above): Newton residuals relative to the force scale, rod and tip
/// residuals relative to the acceleration scale. Used to check the oracle itself.
pub fn equation_residual(p: &OProblem, s: &OSolution) -> f64 {
    let n = p.u.len();
    let fscale = s
        .tension
        .iter()
        .map(|t| t.abs())
        .chain(p.force.iter().map(|f| norm(*f)))
        .chain(std::iter::once(norm(s.tip_force)))
        .fold(0.0, f64::max)
        .max(1e-300);
    let ascale = s
        .accel
        .iter()
        .map(|a| norm(*a))
        .chain(std::iter::once(norm(p.base_accel)))
        .chain(p.rod.iter().map(|r| r.abs()))
        .fold(s.lddot.abs(), f64::max)
        .max(1e-300);
    let mut worst: f64 = 0.0;
    for j in 0..n {
        let mut net = sub(p.force[j], scale(p.u[j], s.tension[j]));
        if j + 1 < n {
            net = add(net, scale(p.u[j + 1], s.tension[j + 1]));
        } else {
            net = add(net, s.tip_force);
        }
        let r = sub(scale(s.accel[j], p.mass[j]), net);
        worst = worst.max(norm(r) / fscale);
        let prev = if j == 0 { p.base_accel } else { s.accel[j - 1] };
        let mut rod = p.rod[j];
        if j == 0 && matches!(p.base, OBase::Growing { .. }) {
            rod += s.lddot;
        }
        worst = worst.max((dot(sub(s.accel[j], prev), p.u[j]) - rod).abs() / ascale);
    }
    let tip_a = s.accel[n - 1];
    match p.tip {
        OTip::Track { normals, b } => {
            for i in 0..2 {
                worst = worst.max((dot(tip_a, normals[i]) - b[i]).abs() / ascale);
            }
            // the constraint force has no component along the free direction
            let free = unit(cross(normals[0], normals[1]));
            worst = worst.max(dot(s.tip_force, free).abs() / fscale);
        }
        OTip::Prescribed { accel } => worst = worst.max(norm(sub(tip_a, accel)) / ascale),
        OTip::Free => worst = worst.max(norm(s.tip_force) / fscale),
    }
    worst
}

/// Relative differences (tensions / max|T|, accelerations / max|a|, tip force / max(|F|,
/// max|T|), L̈ / max|a|) between two solutions; returns the largest.
pub fn rel_diff(ref_: &OSolution, tension: &[f64], accel: &[V3], tip_force: V3, lddot: f64) -> f64 {
    let tmax = ref_.tension.iter().map(|t| t.abs()).fold(1e-300, f64::max);
    let amax = ref_
        .accel
        .iter()
        .map(|a| norm(*a))
        .fold(ref_.lddot.abs(), f64::max)
        .max(1e-300);
    let fmax = norm(ref_.tip_force).max(tmax);
    let mut worst: f64 = 0.0;
    for j in 0..tension.len() {
        worst = worst.max((tension[j] - ref_.tension[j]).abs() / tmax);
        worst = worst.max(norm(sub(accel[j], ref_.accel[j])) / amax);
    }
    worst = worst.max(norm(sub(tip_force, ref_.tip_force)) / fmax);
    worst = worst.max((lddot - ref_.lddot).abs() / amax);
    if worst.is_nan() {
        f64::INFINITY
    } else {
        worst
    }
}

// ---------------------------------------------------------------- random states

pub fn random_unit(rng: &mut ChaCha8Rng) -> V3 {
    loop {
        let v = [
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
        ];
        let r = norm(v);
        if r > 0.1 && r <= 1.0 {
            return scale(v, 1.0 / r);
        }
    }
}

/// A unit vector perpendicular to `u`.
pub fn perpendicular(rng: &mut ChaCha8Rng, u: V3) -> V3 {
    loop {
        let v = random_unit(rng);
        let w = sub(v, scale(u, dot(v, u)));
        if norm(w) > 0.1 {
            return unit(w);
        }
    }
}

/// Rotates `u` by `angle` towards the perpendicular unit vector `w`.
pub fn rotate_towards(u: V3, w: V3, angle: f64) -> V3 {
    unit(add(scale(u, angle.cos()), scale(w, angle.sin())))
}

/// A random orthonormal frame (e_t, e_1, e_2), dextral.
pub fn random_frame(rng: &mut ChaCha8Rng) -> (V3, V3, V3) {
    let t = random_unit(rng);
    let e1 = perpendicular(rng, t);
    let e2 = cross(t, e1);
    (t, e1, e2)
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// consecutive links turn by at most `max_kink` rad
    Smooth,
    /// independent random directions (kinks up to ~180°), |u_n·u_{n+1}| ≥ 0.02
    Folded,
}

/// Physically sensible random data: ρ ≈ 2.8e-4 kg/m, L ∈ [0.5, 4] m, forces = weight + a
/// drag-like force of up to ~0.15 N per metre (the paper's 20 m/s wind on a 0.5 mm cable),
/// rod terms −L|u̇|² with |u̇| up to 10 rad/s, base and tip accelerations of order 10 m/s².
pub fn random_problem(
    rng: &mut ChaCha8Rng,
    n: usize,
    shape: Shape,
    max_kink: f64,
    base: OBase,
    tip_kind: usize,
) -> OProblem {
    let rho = 2.8e-4 * rng.gen_range(0.8..1.25);
    let len: Vec<f64> = (0..n).map(|_| rng.gen_range(0.5..4.0)).collect();
    let mut u = vec![random_unit(rng)];
    while u.len() < n {
        let prev = *u.last().unwrap();
        let next = match shape {
            Shape::Smooth => {
                let w = perpendicular(rng, prev);
                rotate_towards(prev, w, rng.gen_range(0.0..=max_kink))
            }
            Shape::Folded => random_unit(rng),
        };
        if dot(prev, next).abs() >= 0.02 {
            u.push(next);
        }
    }
    let g = [0.0, -9.81, 0.0];
    let mass: Vec<f64> = len.iter().map(|l| rho * l).collect();
    let force = (0..n)
        .map(|j| {
            let drag = scale(random_unit(rng), len[j] * rng.gen_range(0.0..0.15));
            add(scale(g, mass[j]), drag)
        })
        .collect();
    let rod = (0..n)
        .map(|j| {
            let w: f64 = rng.gen_range(0.0..10.0);
            -len[j] * w * w
        })
        .collect();
    let base_accel = scale(random_unit(rng), rng.gen_range(0.0..15.0));
    let tip = match tip_kind {
        0 => {
            let (_, e1, e2) = random_frame(rng);
            OTip::Track {
                normals: [e1, e2],
                b: [rng.gen_range(-10.0..10.0), rng.gen_range(-10.0..10.0)],
            }
        }
        1 => OTip::Prescribed {
            accel: scale(random_unit(rng), rng.gen_range(0.0..15.0)),
        },
        _ => OTip::Free,
    };
    OProblem {
        u,
        mass,
        force,
        rod,
        base_accel,
        base,
        tip,
    }
}

/// A planar circular arc of `n` links of length `len` with total turning `theta` (each kink
/// theta/(n−1)), in the plane spanned by `e` (start direction) and `f`.
pub fn arc_directions(n: usize, theta: f64, e: V3, f: V3) -> Vec<V3> {
    let step = if n > 1 { theta / (n - 1) as f64 } else { 0.0 };
    (0..n)
        .map(|j| {
            let a = step * j as f64;
            add(scale(e, a.cos()), scale(f, a.sin()))
        })
        .collect()
}

/// Total turning of a chain, Σ_j |u_{j+1} − u_j| (the chord of each kink, ≈ its angle), taken
/// from the problem's own directions: the tests choose their cases by it without asking the
/// engine (whose solution also reports a turning).
pub fn turning_of(p: &OProblem) -> f64 {
    p.u.windows(2).map(|w| norm(sub(w[1], w[0]))).sum()
}

/// 2-norm condition number of the oracle's scaled matrix (debug aid).
pub fn condition(p: &OProblem) -> f64 {
    let (a, _) = assemble(p);
    let sv = a.singular_values();
    sv.max() / sv.min()
}
