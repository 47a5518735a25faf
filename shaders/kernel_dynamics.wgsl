// kernel_dynamics.wgsl: the state derivative of every deployment of a batch, one invocation
// each (src/backend/gpu/dynamics.rs drives it; tests/gpu_dynamics.rs checks it).
#import dynamics

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let d = gid.x;
    if d >= dims.n_deployments {
        return;
    }
    evaluate(d);
}
