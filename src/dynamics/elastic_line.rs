//! The elastic line (issue 17): from the container's emptying on, with `cable.axial_stiffness_n`
//! (EA) given, the rigid chain becomes a lumped-mass line over its whole length (a MoorDyn-style
//! model): every link split into segments of at most `cable.elastic_segment_length_m`, each an
//! axial spring EA/L₀ that carries tension only (a slack segment carries nothing and may
//! shorten freely), with optional Kelvin–Voigt damping c·ε̇ (`cable.axial_damping_ns`); the
//! link masses and drag are lumped at the segment ends (nodes), gravity and wind act as in the
//! rigid model, the C end sits on Ĉ and the tip keeps the rigid model's condition (on TP with
//! the ρv² thrust of Eq. 3, fixed, on its path, free). docs/physics.md derives it and says what
//! it leaves out.
//!
//! Everything here is a function of (model, modes, t, y). The discrete data (rest lengths,
//! node masses, which segments belong to which link) is [`ElasticLine`] in `Modes`; the
//! integrated vector keeps its head (y[0] = link 0's length at the emptying, y[1] = 0) and
//! then holds, per node j (the end of segment j, node 0 next to Ĉ, the last one the tip),
//! its position and velocity: y[2+6j..2+6j+3] = x_j, y[2+6j+3..2+6j+6] = v_j.

use super::chain::Singular;
use super::evaluation::{tip_mode_now, Evaluation, TipModeNow, Workspace};
use super::loads::{add_bending, drag, drag_in};
use crate::model::{Model, TipMode};
use crate::state::{ElasticLine, Link, Modes, Origin, Y_HEAD, Y_PER_LINK};
use crate::trajectory::{track_frame, Vec3};

/// The relative excess over a whole number of segments that still gets that number: the
/// rigid chain's links are their nominal lengths only to the rod drift (≈ 1e−9 of a 1 m link
/// at the emptying), and a 1 m link must make two 0.5 m segments, not three of 0.33 m (whose
/// stable step is 2/3 as long: 1.5× the line's cost, as the first version of the line had).
pub const SEGMENT_LENGTH_SLACK: f64 = 1e-6;

/// How many segments a link of length `len` gets: the fewest of at most `max_segment_m`
/// (to `SEGMENT_LENGTH_SLACK`).
pub fn segments_for(len: f64, max_segment_m: f64) -> usize {
    ((len / max_segment_m) * (1.0 - SEGMENT_LENGTH_SLACK))
        .ceil()
        .max(1.0) as usize
}

fn node(y: &[f64], j: usize) -> (Vec3, Vec3) {
    let i = Y_HEAD + Y_PER_LINK * j;
    (
        Vec3::new(y[i], y[i + 1], y[i + 2]),
        Vec3::new(y[i + 3], y[i + 4], y[i + 5]),
    )
}

/// The axial tension of a segment of rest length `rest` stretched to `len`, extending at
/// `rate` (m/s): EA·ε + c·ε̇ with ε = len/L₀ − 1, tension only (Kelvin–Voigt; zero while slack,
/// and the damper cannot push either).
#[inline]
pub fn segment_tension(ea: f64, damping: f64, rest: f64, len: f64, rate: f64) -> f64 {
    let strain = len / rest - 1.0;
    if strain <= 0.0 {
        return 0.0;
    }
    (ea * strain + damping * rate / rest).max(0.0)
}

/// The model's EA and the Kelvin–Voigt damping of a segment of rest length `rest`, N·s: the
/// cable's own (`axial_damping_ns`) plus the segment damping 2ζ·L₀·√(EA·ρ), ζ of the segment's
/// critical damping 2√(k m) = 2√(EA·ρ) against its relative velocity (k = EA/L₀, m = ρL₀; a
/// damper c·ε̇ = (c/L₀)·l̇).
#[inline]
fn axial(model: &Model, rest: f64) -> (f64, f64) {
    let ea = model.axial_stiffness_n.unwrap_or(0.0);
    (
        ea,
        model.axial_damping_ns
            + 2.0 * model.elastic_segment_damping * rest * (ea * model.rho).sqrt(),
    )
}

/// Evaluates dy/dt of the elastic line at (t, y). Fills `ws` as the rigid evaluation does for
/// the recorder: per link k the position and velocity of its end node (`pos`, `vel`), its
/// stretched length (`len`), its mass (`mass`) and its largest segment tension
/// (`sol.tension[k]`); `seg_tension` holds every segment's.
pub fn evaluate(
    model: &Model,
    modes: &Modes,
    t: f64,
    y: &[f64],
    dy: &mut [f64],
    ws: &mut Workspace,
) -> Result<Evaluation, Singular> {
    let line = modes
        .line
        .as_ref()
        .expect("elastic_line::evaluate needs the line (CMode::ElasticLine)");
    let m = line.n_nodes();
    let c = ws.memo.c_jet(model, t);
    ws.seg_dir.resize(m, Vec3::zeros());
    ws.seg_rate.resize(m, Vec3::zeros());
    ws.seg_len.resize(m, 0.0);
    ws.seg_tension.resize(m, 0.0);
    ws.node_force.resize(m, Vec3::zeros());
    // segments: direction, length, tension
    let (mut prev_x, mut prev_v) = (c.pos, c.d1);
    for j in 0..m {
        let (x, v) = node(y, j);
        let d = x - prev_x;
        let len = d.norm();
        if len.is_nan() || len <= 0.0 {
            return Err(Singular::SegmentCollapsed);
        }
        let e = d / len;
        let dv = v - prev_v;
        let rate = dv.dot(&e);
        let tension = if j == 0 && !line.c_attached {
            0.0
        } else {
            let (ea, damping) = axial(model, line.rest_m[j]);
            segment_tension(ea, damping, line.rest_m[j], len, rate)
        };
        ws.seg_dir[j] = e;
        ws.seg_rate[j] = (dv - e * rate) / len; // ė, the rate of the direction
        ws.seg_len[j] = len;
        ws.seg_tension[j] = tension;
        (prev_x, prev_v) = (x, v);
    }
    // the wind field at the nodes (a field that is not constant): its turbulence at stations
    // every `station_spacing_m` of rest length along the line, as on the rigid chain's points
    let constant_wind = model.wind_field.is_constant();
    if !constant_wind {
        ws.pos.clear();
        ws.pos.extend((0..m).map(|j| node(y, j).0));
        if let Some(turb) = &model.wind_field.turbulence {
            ws.stations
                .place(m, turb.station_spacing_m, |j| line.rest_m[j]);
        }
        ws.stations
            .sample(&model.wind_field, &ws.pos[..m], t, &mut ws.wind);
    }
    // forces on the nodes: the two segments' tensions, gravity, drag (node j's direction is
    // its segment's, as the rigid model uses the link ending at P_n)
    for j in 0..m {
        let (_, v) = node(y, j);
        let d = if constant_wind {
            drag(model, &ws.seg_dir[j], line.drag_len_m[j], &v)
        } else {
            drag_in(model, &ws.wind[j], &ws.seg_dir[j], line.drag_len_m[j], &v)
        };
        let mut f = -ws.seg_dir[j] * ws.seg_tension[j] + model.gravity * line.mass_kg[j] + d;
        if j + 1 < m {
            f += ws.seg_dir[j + 1] * ws.seg_tension[j + 1];
        }
        ws.node_force[j] = f;
    }
    // bending couples (comment 6) between segments, as on the rods of the rigid model
    add_bending(
        model,
        &ws.seg_dir,
        &ws.seg_rate,
        &ws.seg_len,
        usize::from(!line.c_attached),
        &mut ws.node_force,
    );
    // the tip
    let mut info = Evaluation::default();
    let tip = m - 1;
    let (x_tip, v_tip) = node(y, tip);
    let m_tip = line.mass_kg[tip];
    let tip_mode = tip_mode_now(model, modes);
    let tip_accel = match tip_mode {
        TipModeNow::Track => {
            let (s, dist) = model.track.project(&x_tip, modes.tip_hint);
            let jet = model.track.eval(s);
            let (nt, np1, np2) = track_frame(&jet.d1);
            let sdot = v_tip.dot(&jet.d1) / jet.d1.norm_squared();
            let v_release = ws.memo.release_velocity(model, t);
            let v = (v_release - v_tip).dot(&nt);
            ws.node_force[tip] += nt * (model.rho * v * v); // Eq. 3
            let f = ws.node_force[tip];
            // a = s̈ r' + ṡ² r'': along n_t from the forces, the normal parts are the
            // curvature's (Eqs. 24–25), the track's reaction supplies the difference
            let a = nt * (f.dot(&nt) / m_tip)
                + np1 * (sdot * sdot * jet.d2.dot(&np1))
                + np2 * (sdot * sdot * jet.d2.dot(&np2));
            info.release_speed = v;
            info.tip_drift = dist;
            info.tip_param = s;
            info.tip_force = a * m_tip - f;
            Some(a)
        }
        TipModeNow::Prescribed => Some(match &model.tip {
            TipMode::Path(path) => path.eval(t).d2,
            _ => Vec3::zeros(),
        }),
        TipModeNow::Free => None,
    };
    if let (Some(a), TipModeNow::Prescribed) = (tip_accel, tip_mode) {
        // the force that holds a prescribed tip on its path
        info.tip_force = a * m_tip - ws.node_force[tip];
    }
    // derivatives
    for j in 0..m {
        let i = Y_HEAD + Y_PER_LINK * j;
        let a = match tip_accel {
            Some(a) if j == tip => a,
            _ => ws.node_force[j] / line.mass_kg[j],
        };
        dy[i..i + 3].copy_from_slice(&y[i + 3..i + 6]);
        dy[i + 3] = a.x;
        dy[i + 4] = a.y;
        dy[i + 5] = a.z;
    }
    dy[0] = 0.0;
    dy[1] = 0.0;
    info.tension_c = ws.seg_tension[0];
    fill_links(modes, line, y, ws);
    Ok(info)
}

/// The per-link view of the line for the recorder (module docs of `evaluate`).
fn fill_links(modes: &Modes, line: &ElasticLine, y: &[f64], ws: &mut Workspace) {
    let n = modes.n_links();
    ws.pos.resize(n, Vec3::zeros());
    ws.vel.resize(n, Vec3::zeros());
    ws.len.resize(n, 0.0);
    ws.mass.resize(n, 0.0);
    ws.sol.resize(n);
    for k in 0..n {
        let segs = line.segments_of(k);
        let (x, v) = node(y, segs.end - 1);
        ws.pos[k] = x;
        ws.vel[k] = v;
        ws.len[k] = segs.clone().map(|j| ws.seg_len[j]).sum();
        ws.mass[k] = segs.clone().map(|j| line.mass_kg[j]).sum();
        ws.sol.tension[k] = segs.map(|j| ws.seg_tension[j]).fold(0.0, f64::max);
    }
}

/// Per link, whether it is slack at (t, y): one of its segments carries no tension.
pub fn slack_links(model: &Model, modes: &Modes, t: f64, y: &[f64], out: &mut Vec<bool>) {
    let line = modes.line.as_ref().expect("the elastic line");
    let c = model.c_path.eval(t);
    out.clear();
    out.resize(modes.n_links(), false);
    let (mut prev_x, mut prev_v) = (c.pos, c.d1);
    for (k, slack) in out.iter_mut().enumerate() {
        for j in line.segments_of(k) {
            let (x, v) = node(y, j);
            let d = x - prev_x;
            let len = d.norm();
            let rate = (v - prev_v).dot(&(d / len));
            let cut = j == 0 && !line.c_attached;
            let (ea, damping) = axial(model, line.rest_m[j]);
            if !cut && segment_tension(ea, damping, line.rest_m[j], len, rate) == 0.0 {
                *slack = true;
            }
            (prev_x, prev_v) = (x, v);
        }
    }
}

/// The line's mechanical energy at (t, y), J: kinetic, gravitational (zero at the origin) and
/// the springs' strain energy ½(EA/L₀)(l − L₀)² of the stretched segments (for the energy
/// checks; drag, damping, the moving Ĉ and the tip's thrust change it).
pub fn energy(model: &Model, modes: &Modes, t: f64, y: &[f64]) -> f64 {
    let line = modes.line.as_ref().expect("the elastic line");
    let ea = model.axial_stiffness_n.unwrap_or(0.0);
    let mut prev = model.c_path.eval(t).pos;
    let mut e = 0.0;
    for j in 0..line.n_nodes() {
        let (x, v) = node(y, j);
        let mass = line.mass_kg[j];
        e += 0.5 * mass * v.norm_squared() - mass * model.gravity.dot(&x);
        let stretch = (x - prev).norm() - line.rest_m[j];
        if stretch > 0.0 && (j != 0 || line.c_attached) {
            e += 0.5 * ea / line.rest_m[j] * stretch * stretch;
        }
        prev = x;
    }
    e
}

/// The tip's position (the last node).
pub fn tip_position(modes: &Modes, y: &[f64]) -> Vec3 {
    let line = modes.line.as_ref().expect("the elastic line");
    node(y, line.n_nodes() - 1).0
}

/// The line at the emptying from the rigid chain: positions and velocities of its points
/// (`pos`, `vel`: the ends of the links, filled by the rigid kinematics), Ĉ's position and
/// velocity, L̇ (link 0's payout rate just before) and each link's tension (the rigid solve
/// just before). Every link is split into `segments_for` equal segments whose nodes take the
/// rigid motion of the material there (for link 0 the cable moving out of the container at
/// L̇: v = v_Ĉ + L̇u + s·u̇), and whose rest length L₀ = l/(1 + T/EA) makes each carry its
/// link's tension (compression is not carried: a link the rigid chain pushed starts unstrained).
/// Returns the line and the new y.
#[allow(clippy::too_many_arguments)]
pub fn from_rigid(
    model: &Model,
    links: &[Link],
    t: f64,
    y0_len: f64,
    ldot: f64,
    c: (Vec3, Vec3),
    pos: &[Vec3],
    vel: &[Vec3],
    tension: &[f64],
) -> (ElasticLine, Vec<f64>) {
    let ea = model.axial_stiffness_n.expect("EA");
    let max_seg = model.elastic_segment_m;
    let n = links.len();
    let mut line = ElasticLine {
        started_s: t,
        first_seg: Vec::with_capacity(n + 1),
        c_attached: true,
        ..Default::default()
    };
    let mut y = vec![y0_len, 0.0];
    let (mut xa, mut va) = c;
    for k in 0..n {
        let (xb, vb) = (pos[k], vel[k]);
        let chord = xb - xa;
        let len = chord.norm();
        let u = chord / len;
        let mass = if k == 0 {
            model.rho * y0_len
        } else {
            links[k].mass
        };
        let drag_len = if k == 0 { y0_len } else { links[k].drag_length };
        let pieces = segments_for(len, max_seg);
        let stretch = 1.0 + tension[k].max(0.0) / ea;
        line.first_seg.push(line.rest_m.len());
        // the link's rigid motion: v(s) = v_a + (v_b − v_a)·s/L, except link 0, whose
        // material leaves the container at L̇ (v(s) = v_Ĉ + L̇u + s·u̇)
        let w = (vb - va - if k == 0 { u * ldot } else { Vec3::zeros() }) / len;
        let base_v = if k == 0 { va + u * ldot } else { va };
        for i in 1..=pieces {
            let s = len * i as f64 / pieces as f64;
            let x = if i == pieces { xb } else { xa + u * s };
            let v = if i == pieces { vb } else { base_v + w * s };
            y.extend_from_slice(x.as_slice());
            y.extend_from_slice(v.as_slice());
            line.rest_m.push(len / pieces as f64 / stretch);
            line.mass_kg.push(mass / pieces as f64);
            line.drag_len_m.push(drag_len / pieces as f64);
        }
        (xa, va) = (xb, vb);
    }
    line.first_seg.push(line.rest_m.len());
    line.stable_step_s = stable_step(model, &line);
    (line, y)
}

/// §B on the line: a new link of length `len` from the tip to P̄ (on TP at time t), its
/// nodes on the chord, the new tip with the velocity of Eq. 40 projected on the track (as
/// the rigid release: impulse-free, the old tip keeps its velocity), its segments pre-stretched
/// to the tension of the old tip segment (so the tension at P stays continuous). Returns the
/// new link's segments' count.
pub fn release_p(
    model: &Model,
    modes: &mut Modes,
    link: Link,
    t: f64,
    y: &mut Vec<f64>,
) -> Result<usize, Singular> {
    let line = modes.line.as_mut().expect("the elastic line");
    let m = line.n_nodes();
    let (ea, damping) = axial(model, line.rest_m[m - 1]);
    let (x_tip, v_tip) = node(y, m - 1);
    let (x_prev, v_prev) = if m >= 2 {
        node(y, m - 2)
    } else {
        let c = model.c_path.eval(t);
        (c.pos, c.d1)
    };
    let d = x_tip - x_prev;
    let tip_tension = segment_tension(
        ea,
        damping,
        line.rest_m[m - 1],
        d.norm(),
        (v_tip - v_prev).dot(&d) / d.norm(),
    );
    let (s, _) = model.release_param(t);
    let jet = model.track.eval(s);
    let chord = jet.pos - x_tip;
    let len = chord.norm();
    let u = chord / len;
    let (nt, _, _) = track_frame(&jet.d1);
    let y_dot = nt.dot(&u);
    if y_dot.abs() < 1e-12 {
        return Err(Singular::ReleasedPerpendicular);
    }
    let v_new = nt * (v_tip.dot(&u) / y_dot);
    let pieces = segments_for(len, model.elastic_segment_m);
    let stretch = 1.0 + tip_tension / ea;
    for i in 1..=pieces {
        let f = i as f64 / pieces as f64;
        let x = if i == pieces {
            jet.pos
        } else {
            x_tip + chord * f
        };
        let v = v_tip + (v_new - v_tip) * f;
        y.extend_from_slice(x.as_slice());
        y.extend_from_slice(v.as_slice());
        line.rest_m.push(len / pieces as f64 / stretch);
        line.mass_kg.push(link.mass / pieces as f64);
        line.drag_len_m.push(link.drag_length / pieces as f64);
    }
    line.first_seg.push(line.rest_m.len());
    line.stable_step_s = stable_step(model, line);
    debug_assert_eq!(link.origin, Origin::P);
    modes.links.push(link);
    modes.tip_hint = s;
    Ok(pieces)
}

/// The safety factor on the stable step: the bound below neglects the transverse stiffness
/// T/l of the tensioned segments (≤ T/EA ≈ 1 % of the axial one at the paper's peaks), the
/// drag's and the thrust's damping (≈ 10² s⁻¹ against the segments' ≈ 10⁴–10⁵ s⁻¹).
pub const STABLE_STEP_SAFETY: f64 = 0.9;

/// The largest step the line's explicit scheme (`explicit_step`) takes, s: for a mode of
/// frequency ω and damping rate d (2ζω), kick–drift is stable while ω²h² + 2dh ≤ 4, i.e.
/// h ≤ (√(d² + 4ω²) − d)/ω² (2/ω undamped: the wave's CFL, L/c over a segment of length
/// L, as ω_max = 2c/L). ω² and d are bounded by Gershgorin's theorem on M⁻¹K and M⁻¹C
/// (3×3 blocks, spectral norm): at node j, 2(k_j + k_{j+1})/m_j with k = EA/L₀ (plus the
/// bending's 16EI/(m L₀³), the highest mode of a discrete beam) and 2(c_j + c_{j+1})/m_j
/// with c the segment's damping per unit of extension rate (`axial`/L₀, plus the bending
/// damping's 16c_b/(m L₀³)).
pub fn stable_step(model: &Model, line: &ElasticLine) -> f64 {
    let m = line.n_nodes();
    let per_seg = |j: usize| -> (f64, f64) {
        if j >= m || (j == 0 && !line.c_attached) {
            return (0.0, 0.0);
        }
        let rest = line.rest_m[j];
        let (ea, damping) = axial(model, rest);
        (ea / rest, damping / rest)
    };
    let (mut w2, mut d) = (0.0_f64, 0.0_f64);
    for (j, (&mass, &rest)) in line.mass_kg.iter().zip(&line.rest_m).enumerate() {
        let (ka, ca) = per_seg(j);
        let (kb, cb) = per_seg(j + 1);
        let bend = 16.0 / (mass * rest.powi(3));
        w2 = w2.max(2.0 * (ka + kb) / mass + model.bending_stiffness * bend);
        d = d.max(2.0 * (ca + cb) / mass + model.bending_damping * bend);
    }
    if w2 <= 0.0 {
        return f64::INFINITY;
    }
    STABLE_STEP_SAFETY * ((d * d + 4.0 * w2).sqrt() - d) / w2
}

/// One step of the line from (t, y) with derivative `f0` = f(t, y) to t + h into `y1`, by
/// kick–drift (symplectic Euler: v ← v + h·a(t, x, v), then x ← x + h·v; for the undamped
/// wave the positions are the leapfrog's, second order, exact at the CFL for a uniform 1-D
/// line), in as many equal sub-steps as keep each within `ElasticLine::stable_step_s`; each
/// sub-step after the first evaluates `f` once (the driver's evaluation at t + h is the next
/// step's f0: one evaluation per sub-step in all). The tip is put back on its condition
/// after each sub-step: on TP by projection (its velocity along the track), on a prescribed
/// path onto it. The scheme has no embedded error estimate (its accuracy is the CFL's, not
/// rtol's, docs/physics.md): `err` carries the step's ratio to the stable step as the error
/// norm (0.9h/h_s)⁵ on y[0] (a constant of the line), capped below 1: the driver's
/// controller (0.9·en^(−1/5)) then asks for h_s next and never rejects a step, and the driver
/// caps its step at h_s (`Sim::next_step_size`), so that sub-steps are taken only by a step
/// that was longer (none in practice) and the dense output spans one step of the scheme.
#[allow(clippy::too_many_arguments)]
pub fn explicit_step<E>(
    model: &Model,
    modes: &Modes,
    f: &mut E,
    t: f64,
    y: &[f64],
    f0: &[f64],
    h: f64,
    y1: &mut [f64],
    err: &mut [f64],
    rtol: f64,
    atol: f64,
) -> Result<(), Singular>
where
    E: FnMut(f64, &[f64], &mut [f64]) -> Result<(), Singular>,
{
    let line = modes.line.as_ref().expect("the elastic line");
    let m = line.n_nodes();
    let h_s = line.stable_step_s;
    let subs = ((h / h_s) * (1.0 - 1e-12)).ceil().max(1.0) as usize;
    let h_sub = h / subs as f64;
    y1.copy_from_slice(y);
    // `err` holds each sub-step's derivative until the end
    err.copy_from_slice(f0);
    for i in 0..subs {
        let t_i = t + h * i as f64 / subs as f64;
        if i > 0 {
            f(t_i, y1, err)?;
        }
        for j in 0..m {
            let k = Y_HEAD + Y_PER_LINK * j;
            for c in 0..3 {
                y1[k + 3 + c] += h_sub * err[k + 3 + c];
                y1[k + c] += h_sub * y1[k + 3 + c];
            }
        }
        let t_next = if i + 1 == subs {
            t + h
        } else {
            t + h * (i + 1) as f64 / subs as f64
        };
        hold_tip(model, modes, t_next, y1);
    }
    err.fill(0.0);
    let en = (0.9 * h / h_s).powi(5).min(0.99);
    err[0] = en * (atol + rtol * y[0].abs().max(y1[0].abs()));
    Ok(())
}

/// The tip's condition at time t imposed on the node: on TP (projected, the velocity along
/// the track's tangent), on its prescribed path or fixed point; nothing when free.
fn hold_tip(model: &Model, modes: &Modes, t: f64, y: &mut [f64]) {
    let line = modes.line.as_ref().expect("the elastic line");
    let i = Y_HEAD + Y_PER_LINK * (line.n_nodes() - 1);
    let (x, v) = node(y, line.n_nodes() - 1);
    let (x, v) = match tip_mode_now(model, modes) {
        TipModeNow::Track => {
            let (s, _) = model.track.project(&x, modes.tip_hint);
            let jet = model.track.eval(s);
            let (nt, _, _) = track_frame(&jet.d1);
            (jet.pos, nt * v.dot(&nt))
        }
        TipModeNow::Prescribed => match &model.tip {
            TipMode::Path(path) => {
                let jet = path.eval(t);
                (jet.pos, jet.d1)
            }
            TipMode::Fixed(p) => (*p, Vec3::zeros()),
            _ => (x, v),
        },
        TipModeNow::Free => return,
    };
    y[i..i + 3].copy_from_slice(x.as_slice());
    y[i + 3..i + 6].copy_from_slice(v.as_slice());
}

/// The dense output of `explicit_step` between its ends (ta, ya) and (tb, yb): linear in
/// positions and velocities, the drift's own path (x moves at the kicked velocity over the
/// step) and of the scheme's order. A cubic Hermite on the ends' derivatives would not do:
/// the kick's accelerations are those of the segments' fastest modes, which the cubic turns
/// into spurious extensions and extension rates within the step (at 14 kN, a tension at C
/// of 288 N between steps whose ends carry 151 N).
pub fn explicit_dense(ta: f64, ya: &[f64], tb: f64, yb: &[f64], t: f64, out: &mut [f64]) {
    let s = (t - ta) / (tb - ta);
    for ((o, a), b) in out.iter_mut().zip(ya).zip(yb) {
        *o = a + s * (b - a);
    }
}
