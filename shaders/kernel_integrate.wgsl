// kernel_integrate.wgsl: test kernel calling each function of integrate.wgsl on the simulate
// kernel's buffers (tests/gpu_stages.rs; src/backend/gpu/stage_kernels.rs packs the cases).
// Composed after simulate.wgsl (all its bindings, its `main` unused); kernel_events.wgsl
// composes this file for the group-3 bindings.
#import simulate
//
// One invocation per case = deployment d: stage_op[4d..4d+4] = (op, a, b, c), stage_args[8d..]
// the real arguments, stage_out[16d..] the real results (the host fills it with NaN).

#import bindings_kernel_stages

// the cases (codes generated from src/backend/gpu/codes.rs), their arguments and outputs:
//   STAGE_OP_COPY_YBANK, STAGE_OP_COPY_FBANK: a → b
//   STAGE_OP_PROJECT_LINKS: bank a; out 0: the largest correction
//   STAGE_OP_ERROR_NORM: h = args 0, y1 = bank a; out 0
//   STAGE_OP_FIFTH_ROOT: x = args 0; out 0
//   STAGE_OP_STEP_FACTOR: en = args 0; out 0
//   STAGE_OP_STAGE_DT: h = args 0; out s−2: dt of stage s, out 4 + s−2: its bank
//   STAGE_OP_STAGE_ARG: h = args 0, stage a: into YB_TMP
//   STAGE_OP_MERSON_FINISH: h = args 0, into bank a; out 0: en, 1: drift
//   STAGE_OP_HERMITE: ta, tb, t = args 0..3: into YB_TMP
//   STAGE_OP_Y_LEN: out 0: y_len, 1: bank_slots
//   STAGE_OP_TS5_STAGE_TIME: t, h = args 0, 1; out s−2: the time of stage s = 2…7
//   STAGE_OP_TS5_STAGE_ARG: h = args 0, stage set a, stage b: into YB_TMP
//   STAGE_OP_TS5_SOLUTION: h = args 0, stage set a, into bank b; out 0: drift
//   STAGE_OP_TS5_ERROR_NORM: h = args 0, stage set a, y1 = bank b; out 0
//   STAGE_OP_TS5_DENSE: t0, h, t = args 0..3, stage set a, into bank b
//   STAGE_OP_TS5_BANK: out 6 ks + s − 2: the bank of stage s = 2…7; out 12: s = 1

fn stage_arg(d: u32, i: u32) -> Real {
    return stage_args[STAGE_ARGS * d + i];
}

fn stage_put(d: u32, i: u32, v: Real) {
    stage_out[STAGE_OUT * d + i] = v;
}

// the driver's private state as a fresh dispatch has it
fn stage_begin(d: u32) {
    fail_d = d;
    fail_code = FAIL_NONE;
    y_bank = 0u;
    dy_bank = 0u;
    sim_max_t = Real(0.0);
    sim_sampling = false;
}

@compute @workgroup_size(1)
fn integrate_main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let d = gid.x;
    if d >= dims.n_deployments {
        return;
    }
    let op = stage_op[4u * d];
    let a = stage_op[4u * d + 1u];
    let b = stage_op[4u * d + 2u];
    stage_begin(d);
    let h = stage_arg(d, 0u);
    switch op {
        case STAGE_OP_COPY_YBANK: {
            copy_ybank(a, b, d);
        }
        case STAGE_OP_COPY_FBANK: {
            copy_fbank(a, b, d);
        }
        case STAGE_OP_PROJECT_LINKS: {
            stage_put(d, 0u, project_links(a, d));
        }
        case STAGE_OP_ERROR_NORM: {
            stage_put(d, 0u, error_norm(d, h, a));
        }
        case STAGE_OP_FIFTH_ROOT: {
            stage_put(d, 0u, fifth_root(h));
        }
        case STAGE_OP_STEP_FACTOR: {
            stage_put(d, 0u, step_factor(h));
        }
        case STAGE_OP_STAGE_DT: {
            for (var s = 2u; s <= 5u; s++) {
                stage_put(d, s - 2u, merson_stage_dt(h, s));
                stage_put(d, 4u + s - 2u, Real(merson_stage_bank(s)));
            }
        }
        case STAGE_OP_STAGE_ARG: {
            merson_stage_arg(d, h, a);
        }
        case STAGE_OP_MERSON_FINISH: {
            let r = merson_finish(d, h, a);
            stage_put(d, 0u, r.en);
            stage_put(d, 1u, r.drift);
        }
        case STAGE_OP_HERMITE: {
            hermite(d, stage_arg(d, 0u), stage_arg(d, 1u), stage_arg(d, 2u));
        }
        case STAGE_OP_Y_LEN: {
            stage_put(d, 0u, Real(y_len(d)));
            stage_put(d, 1u, Real(bank_slots()));
        }
        case STAGE_OP_TS5_STAGE_TIME: {
            for (var s = 2u; s <= 7u; s++) {
                stage_put(d, s - 2u, ts5_stage_time(h, stage_arg(d, 1u), s));
            }
        }
        case STAGE_OP_TS5_STAGE_ARG: {
            ts5_stage_arg(d, h, a, b);
        }
        case STAGE_OP_TS5_SOLUTION: {
            stage_put(d, 0u, ts5_solution(d, h, a, b));
        }
        case STAGE_OP_TS5_ERROR_NORM: {
            stage_put(d, 0u, ts5_error_norm(d, h, a, b));
        }
        case STAGE_OP_TS5_DENSE: {
            ts5_dense(d, a, stage_arg(d, 0u), stage_arg(d, 1u), stage_arg(d, 2u), b);
        }
        case STAGE_OP_TS5_BANK: {
            for (var ks = 0u; ks < 2u; ks++) {
                for (var s = 2u; s <= 7u; s++) {
                    stage_put(d, 6u * ks + s - 2u, Real(ts5_bank(ks, s)));
                }
            }
            stage_put(d, 12u, Real(ts5_bank(0u, 1u)));
        }
        default: {}
    }
}
