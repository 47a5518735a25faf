// kernel_events.wgsl: test kernel calling each function of events.wgsl on one deployment's
// state (tests/gpu_stages.rs). Composed after kernel_integrate.wgsl (its group-3 bindings and
// stage_begin); the same case layout.
#import kernel_integrate

// the cases (codes generated from src/backend/gpu/codes.rs), their arguments and outputs:
//   STAGE_EV_LINK_LENGTH: link a; out 0
//   STAGE_EV_SET_LINK: link a, (length, mass, drag length) = args 0..3
//   STAGE_EV_RELEASE_S: t = args 0; out 0
//   STAGE_EV_SCHEDULED_LENGTH: k = a; out 0
//   STAGE_EV_PAYOUT_C: out 0
//   STAGE_EV_TIP_POSITION: t = args 0, bank a; out 0..3
//   STAGE_EV_IS_ACTIVE: out k: 1 if kind k is active, else 0
//   STAGE_EV_EVENT_FUNCTION: t, tension_c = args 0, 1, bank a; out k: g_k
//   STAGE_EV_TIP_KINEMATICS: t = args 0, bank a; out 0..3 pos, 3..6 vel
//   STAGE_EV_CAPACITY_OK: out 0: 1 if ok
//   STAGE_EV_PAYOUT_UNDECIDED: out 0
//   STAGE_EV_DECIDE_PAYOUT: ht = args 0, crossing = a; out 0: the change
//   STAGE_EV_ARREST: out 0: impulse, 1: dissipated
//   STAGE_EV_CONTAINER_EMPTY: out 0: impulse, 1: dissipated
//   STAGE_EV_ELASTIC_PROBE_DELTA: t̄ = args 0; out 0
//   STAGE_EV_ELASTIC_ARREST: m_eff, t = args 0, 1
//   STAGE_EV_HOLDING_PROBE: holding_probe, then holding_restore: out 0..2 the saved (c_mode,
//     solver), 2..4 the probe's
//   STAGE_EV_ELASTIC_PROBE: elastic_probe, then elastic_probe_restore: out 0..2 saved, 2..5
//     the probe's (c_mode, solver, SR_ELASTIC_PROBE_TBAR)

@compute @workgroup_size(1)
fn events_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let d = gid.x;
    if d >= dims.n_deployments {
        return;
    }
    let op = stage_op[4u * d];
    let a = stage_op[4u * d + 1u];
    stage_begin(d);
    let x0 = stage_arg(d, 0u);
    let x1 = stage_arg(d, 1u);
    switch op {
        case STAGE_EV_LINK_LENGTH: {
            stage_put(d, 0u, link_length(d, a));
        }
        case STAGE_EV_SET_LINK: {
            set_link(d, a, x0, x1, stage_arg(d, 2u));
        }
        case STAGE_EV_RELEASE_S: {
            stage_put(d, 0u, release_s(d, x0));
        }
        case STAGE_EV_SCHEDULED_LENGTH: {
            stage_put(d, 0u, scheduled_length(d, a));
        }
        case STAGE_EV_PAYOUT_C: {
            stage_put(d, 0u, payout_c(d));
        }
        case STAGE_EV_TIP_POSITION: {
            let p = tip_position(d, x0, a);
            stage_put(d, 0u, p.x);
            stage_put(d, 1u, p.y);
            stage_put(d, 2u, p.z);
        }
        case STAGE_EV_IS_ACTIVE: {
            for (var k = 0u; k < N_STATE_EVENTS; k++) {
                stage_put(d, k, select(Real(0.0), Real(1.0), is_active(d, k)));
            }
        }
        case STAGE_EV_EVENT_FUNCTION: {
            for (var k = 0u; k < N_STATE_EVENTS; k++) {
                stage_put(d, k, event_function(d, k, x0, a, x1));
            }
        }
        case STAGE_EV_TIP_KINEMATICS: {
            let pv = tip_kinematics(d, x0, a);
            stage_put(d, 0u, pv.pos.x);
            stage_put(d, 1u, pv.pos.y);
            stage_put(d, 2u, pv.pos.z);
            stage_put(d, 3u, pv.vel.x);
            stage_put(d, 4u, pv.vel.y);
            stage_put(d, 5u, pv.vel.z);
        }
        case STAGE_EV_CAPACITY_OK: {
            stage_put(d, 0u, select(Real(0.0), Real(1.0), capacity_ok(d)));
        }
        case STAGE_EV_RELEASE_P: {
            release_p(d);
        }
        case STAGE_EV_SPLIT_C: {
            split_c(d);
        }
        case STAGE_EV_COMMIT_GROWTH: {
            commit_growth(d);
        }
        case STAGE_EV_PAYOUT_UNDECIDED: {
            stage_put(d, 0u, select(Real(0.0), Real(1.0), payout_undecided(d)));
        }
        case STAGE_EV_HOLDING_PROBE: {
            let saved = holding_probe(d);
            stage_put(d, 0u, Real(saved.x));
            stage_put(d, 1u, Real(saved.y));
            stage_put(d, 2u, Real(deployments[d].c_mode));
            stage_put(d, 3u, Real(deployments[d].solver));
            holding_restore(d, saved);
        }
        case STAGE_EV_DECIDE_PAYOUT: {
            stage_put(d, 0u, Real(decide_payout(d, x0, a != 0u)));
        }
        case STAGE_EV_ARREST: {
            let r = arrest(d);
            stage_put(d, 0u, r.impulse_c);
            stage_put(d, 1u, r.dissipated);
        }
        case STAGE_EV_CONTAINER_EMPTY: {
            let r = container_empty(d);
            stage_put(d, 0u, r.impulse_c);
            stage_put(d, 1u, r.dissipated);
        }
        case STAGE_EV_ELASTIC_PROBE_DELTA: {
            stage_put(d, 0u, elastic_probe_delta(x0));
        }
        case STAGE_EV_ELASTIC_PROBE: {
            let saved = elastic_probe(d);
            stage_put(d, 0u, Real(saved.x));
            stage_put(d, 1u, Real(saved.y));
            stage_put(d, 2u, Real(deployments[d].c_mode));
            stage_put(d, 3u, Real(deployments[d].solver));
            stage_put(d, 4u, sget(d, SR_ELASTIC_PROBE_TBAR));
            elastic_probe_restore(d, saved);
        }
        case STAGE_EV_ELASTIC_ARREST: {
            elastic_arrest(d, x0, x1);
        }
        case STAGE_EV_DISCONNECT_C: {
            disconnect_c(d);
        }
        case STAGE_EV_DISCONNECT_P: {
            disconnect_p(d);
        }
        default: {}
    }
    if sim_failed() {
        su_set(d, SU_STATUS, ST_FAILED);
    }
}
