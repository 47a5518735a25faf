// kernel_dynamics_parts.wgsl: test kernel calling one function of dynamics.wgsl per case on
// the dynamics kernel's buffers (tests/gpu_dynamics_parts.rs; tests/common/dynamics_parts.rs
// packs the cases, fills y, the link data and the scratch's inputs, and poisons every output
// with NaN first). Composed over dynamics.wgsl without SIMULATE (its group-0 and group-1
// bindings, `evaluate` unused); the cases are in a group of their own (2).
//
// The op codes, the sizes and the host's names for the tip kinds, the base kinds and the open
// residuals are `override`s with no default, set from Rust by the host (`compute_pipeline_with`):
// one definition of each value, and a name either side lacks fails the pipeline's creation.
// dynamics.wgsl's own codes (TIPC_*, BASE_*, RES_*) stay its own: they are mapped here.
//
// One invocation per case = deployment d: part_op[4d..4d+4] = (op, a, b, c), part_args[DP_ARGS d..]
// the real arguments, part_out[DP_OUT d..] the real results. The argument block: the tip
// (kind = a) nt 0..3, np1 3..6, np2 6..9, b1 9, b2 10, accel 11..14; the base (kind = b) tension 14;
// base_accel 15..18; the op's own arguments from 18 (DP_ARG):
//   DP_OP_DRAG: u, len, v = args 18..21, 21, 22..25; out 0..3
//   DP_OP_DRAG_IN: as drag, wind = args 25..28; out 0..3
//   DP_OP_ELASTIC_TENSION: L = args 18; out 0
//   DP_OP_LINK_DATA: out 3k..3k+3 = link_len, link_mass, link_drag_len of link k
//   DP_OP_TIP_RESOLVE: g, m = args 18..21, 21; out a 0..3, force 3..6
//   DP_OP_TIP_FREE_PROJECTION: u, f = args 18..21, 21..24; out 0..3
//   DP_OP_CHOOSE_RESIDUAL: u = args 18..21; out 0: the DP_RES_* code
//   DP_OP_TIP_STEP: residual = DP_RES_* code c, homogeneous = b != 0; u, m, g, a_prev, rod =
//     args 18..21, 21, 22..25, 25..28, 28; out a 0..3, D 3
//   DP_OP_IS_FINITE: x = args 18; out 0: 1 or 0
//   DP_OP_CONDITIONING: n = c; max_p, |τ| max_q, max_T = args 18, 19, 20; out 0
//   DP_OP_THREE_PASS, DP_OP_STABLE_WITH, DP_OP_STABLE: the chain in y, the link data and the
//     scratch's forces and rod terms (solve_stable writes its rod terms itself); out: the
//     Solution (part_solution); ü into dy, the pieces (p, q) or the tensions into the scratch
//   DP_OP_SOLVE: as those, choice = c (SOLVER_*), θ_max, Θ = args 18, 19
//   DP_OP_KINEMATICS: at dep.t; out Ĉ's pos, d1, d2 0..9, tip_pos 9..12, tip_vel 12..15, Θ 15;
//     forces and rod terms into the scratch, u̇ into dy
//   DP_OP_ADD_BENDING: on the scratch's forces
//   DP_OP_WRITE_LINK_UDD: link k = b, growing = c != 0; len, a, a_prev, L̇, L̈ = args 18,
//     19..22, 22..25, 25, 26; into dy
//   DP_OP_SAMPLE_TURBULENCE: Ĉ's position, t = args 18..21, 21; the turbulence at each link's
//     end into the scratch's wind slots
#import dynamics

override DP_ARGS: u32;
override DP_OUT: u32;
override DP_ARG: u32;
override DP_LINK_IN: u32;
override DP_LINK_OUT: u32;
override DP_OP_DRAG: u32;
override DP_OP_DRAG_IN: u32;
override DP_OP_ELASTIC_TENSION: u32;
override DP_OP_LINK_DATA: u32;
override DP_OP_TIP_RESOLVE: u32;
override DP_OP_TIP_FREE_PROJECTION: u32;
override DP_OP_CHOOSE_RESIDUAL: u32;
override DP_OP_TIP_STEP: u32;
override DP_OP_IS_FINITE: u32;
override DP_OP_CONDITIONING: u32;
override DP_OP_THREE_PASS: u32;
override DP_OP_STABLE_WITH: u32;
override DP_OP_STABLE: u32;
override DP_OP_SOLVE: u32;
override DP_OP_KINEMATICS: u32;
override DP_OP_ADD_BENDING: u32;
override DP_OP_WRITE_LINK_UDD: u32;
override DP_OP_SAMPLE_TURBULENCE: u32;
override DP_TIP_TRACK: u32;
override DP_TIP_PRESCRIBED: u32;
override DP_TIP_FREE: u32;
override DP_BASE_TENSION_UNKNOWN: u32;
override DP_BASE_GROWING: u32;
override DP_RES_TRACK_TANGENT: u32;
override DP_RES_TRACK_NORMAL1: u32;
override DP_RES_TRACK_NORMAL2: u32;
override DP_RES_ROD: u32;

#import bindings_kernel_dynamics_parts

fn part_arg(d: u32, i: u32) -> Real {
    return part_args[DP_ARGS * d + i];
}

fn part_arg3(d: u32, i: u32) -> Vec3 {
    return Vec3(part_arg(d, i), part_arg(d, i + 1u), part_arg(d, i + 2u));
}

fn part_put(d: u32, i: u32, v: Real) {
    part_out[DP_OUT * d + i] = v;
}

fn part_put3(d: u32, i: u32, v: Vec3) {
    part_put(d, i, v.x);
    part_put(d, i + 1u, v.y);
    part_put(d, i + 2u, v.z);
}

// The tip of the argument block (an unknown host code leaves kind 99, a code of no tip).
fn part_tip(d: u32, kind: u32) -> Tip {
    var tip: Tip;
    tip.kind = 99u;
    if kind == DP_TIP_TRACK {
        tip.kind = TIPC_TRACK;
    } else if kind == DP_TIP_PRESCRIBED {
        tip.kind = TIPC_PRESCRIBED;
    } else if kind == DP_TIP_FREE {
        tip.kind = TIPC_FREE;
    }
    tip.nt = part_arg3(d, 0u);
    tip.np1 = part_arg3(d, 3u);
    tip.np2 = part_arg3(d, 6u);
    tip.b1 = part_arg(d, 9u);
    tip.b2 = part_arg(d, 10u);
    tip.accel = part_arg3(d, 11u);
    return tip;
}

fn part_base(d: u32, kind: u32) -> Base {
    var b = Base(99u, part_arg(d, 14u));
    if kind == DP_BASE_TENSION_UNKNOWN {
        b.kind = BASE_TENSION_UNKNOWN;
    } else if kind == DP_BASE_GROWING {
        b.kind = BASE_GROWING;
    }
    return b;
}

fn residual_from_host(code: u32) -> u32 {
    if code == DP_RES_TRACK_TANGENT {
        return RES_TRACK_TANGENT;
    }
    if code == DP_RES_TRACK_NORMAL1 {
        return RES_TRACK_NORMAL1;
    }
    if code == DP_RES_TRACK_NORMAL2 {
        return RES_TRACK_NORMAL2;
    }
    if code == DP_RES_ROD {
        return RES_ROD;
    }
    return 99u;
}

fn residual_to_host(r: u32) -> Real {
    var code = 99u;
    if r == RES_TRACK_TANGENT {
        code = DP_RES_TRACK_TANGENT;
    } else if r == RES_TRACK_NORMAL1 {
        code = DP_RES_TRACK_NORMAL1;
    } else if r == RES_TRACK_NORMAL2 {
        code = DP_RES_TRACK_NORMAL2;
    } else if r == RES_ROD {
        code = DP_RES_ROD;
    }
    return Real(code);
}

// out 0 status, 1 solver, 2 T_0, 3 L̈, 4 residual, 5..8 the tip's constraint force
fn part_solution(d: u32, s: Solution) {
    part_put(d, 0u, Real(s.status));
    part_put(d, 1u, Real(s.solver));
    part_put(d, 2u, s.tension0);
    part_put(d, 3u, s.lddot);
    part_put(d, 4u, s.residual);
    part_put3(d, 5u, s.tip_force);
}

fn part_load_scratch(d: u32, n: u32) {
    for (var k = 0u; k < n; k++) {
        let i = DP_LINK_IN * (d * dims.max_links + k);
        set_ws_force(d, k, Vec3(part_links_in[i], part_links_in[i + 1u], part_links_in[i + 2u]));
        ws[soa(WS_PER_LINK * k + WS_ROD, d)] = part_links_in[i + 3u];
    }
}

fn part_read_scratch(d: u32, n: u32) {
    for (var k = 0u; k < n; k++) {
        let i = DP_LINK_OUT * (d * dims.max_links + k);
        let f = ws_force(d, k);
        part_links_out[i] = f.x;
        part_links_out[i + 1u] = f.y;
        part_links_out[i + 2u] = f.z;
        part_links_out[i + 3u] = ws_rod(d, k);
        part_links_out[i + 4u] = ws_t0(d, k);
        part_links_out[i + 5u] = ws_ts(d, k);
        part_links_out[i + 6u] = tri(d, k, 3u);
        let w = ws_wind(d, k);
        part_links_out[i + 7u] = w.x;
        part_links_out[i + 8u] = w.y;
        part_links_out[i + 9u] = w.z;
    }
}

@compute @workgroup_size(1)
fn parts_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let d = gid.x;
    if d >= dims.n_deployments {
        return;
    }
    let op = part_op[4u * d];
    let a = part_op[4u * d + 1u];
    let b = part_op[4u * d + 2u];
    let c = part_op[4u * d + 3u];
    let dep = deployments[d];
    let co = coeffs_of(dep);
    let n = dep.n_links;
    let tip = part_tip(d, a);
    let base = part_base(d, b);
    let base_accel = part_arg3(d, 15u);
    let x = DP_ARG;
    part_load_scratch(d, n);
    if op == DP_OP_DRAG {
        part_put3(d, 0u, drag(co, part_arg3(d, x), part_arg(d, x + 3u), part_arg3(d, x + 4u)));
    } else if op == DP_OP_DRAG_IN {
        part_put3(d, 0u, drag_in(co, part_arg3(d, x + 7u), part_arg3(d, x), part_arg(d, x + 3u), part_arg3(d, x + 4u)));
    } else if op == DP_OP_ELASTIC_TENSION {
        part_put(d, 0u, elastic_tension(dep, part_arg(d, x)));
    } else if op == DP_OP_LINK_DATA {
        for (var k = 0u; k < n; k++) {
            part_put(d, 3u * k, link_len(d, k));
            part_put(d, 3u * k + 1u, link_mass(d, co, k));
            part_put(d, 3u * k + 2u, link_drag_len(d, co, k));
        }
    } else if op == DP_OP_TIP_RESOLVE {
        let r = tip_resolve(tip, part_arg3(d, x), part_arg(d, x + 3u));
        part_put3(d, 0u, r.a);
        part_put3(d, 3u, r.force);
    } else if op == DP_OP_TIP_FREE_PROJECTION {
        part_put3(d, 0u, tip_free_projection(tip, part_arg3(d, x), part_arg3(d, x + 3u)));
    } else if op == DP_OP_CHOOSE_RESIDUAL {
        part_put(d, 0u, residual_to_host(choose_residual(tip, part_arg3(d, x))));
    } else if op == DP_OP_TIP_STEP {
        let r = tip_step(tip, residual_from_host(c), part_arg3(d, x), part_arg(d, x + 3u), part_arg3(d, x + 4u), part_arg3(d, x + 7u), part_arg(d, x + 10u), b != 0u);
        part_put3(d, 0u, r.a);
        part_put(d, 3u, r.d);
    } else if op == DP_OP_IS_FINITE {
        part_put(d, 0u, select(Real(0.0), Real(1.0), is_finite(part_arg(d, x))));
    } else if op == DP_OP_CONDITIONING {
        part_put(d, 0u, conditioning(c, part_arg(d, x), part_arg(d, x + 1u), part_arg(d, x + 2u)));
    } else if op == DP_OP_THREE_PASS {
        part_solution(d, solve_three_pass(d, co, n, base, base_accel, tip));
    } else if op == DP_OP_STABLE_WITH {
        part_solution(d, solve_stable_with(d, co, n, base, base_accel, tip));
    } else if op == DP_OP_STABLE {
        part_solution(d, solve_stable(d, n, base, base_accel, tip));
    } else if op == DP_OP_SOLVE {
        part_solution(d, solve(d, co, c, part_arg(d, x), n, base, base_accel, tip, part_arg(d, x + 1u)));
    } else if op == DP_OP_KINEMATICS {
        let kin = kinematics(d, co, dep, n, dep.t);
        part_put3(d, 0u, kin.c.pos);
        part_put3(d, 3u, kin.c.d1);
        part_put3(d, 6u, kin.c.d2);
        part_put3(d, 9u, kin.tip_pos);
        part_put3(d, 12u, kin.tip_vel);
        part_put(d, 15u, kin.turning);
    } else if op == DP_OP_ADD_BENDING {
        add_bending(d, dep, n);
    } else if op == DP_OP_WRITE_LINK_UDD {
        write_link_udd(d, b, part_arg(d, x), part_arg3(d, x + 1u), part_arg3(d, x + 4u), c != 0u, part_arg(d, x + 7u), part_arg(d, x + 8u));
    } else if op == DP_OP_SAMPLE_TURBULENCE {
        sample_turbulence(d, dep.wind_field, n, part_arg3(d, x), part_arg(d, x + 3u));
    }
    part_read_scratch(d, n);
}
