// kernel_trajectory.wgsl: trajectory queries over a buffer (tests/gpu_trajectory.rs;
// tests/common/gpu_kernels.rs packs them). Per query: head (kind, index), 8 reals in, 9 out.
#import trajectory

#import bindings_kernel_trajectory

fn put3(base: u32, v: Vec3) {
    query_out[base] = v.x;
    query_out[base + 1u] = v.y;
    query_out[base + 2u] = v.z;
}

fn put_jet(o: u32, j: Jet) {
    put3(o, j.pos);
    put3(o + 3u, j.d1);
    put3(o + 6u, j.d2);
}

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&query_out) / 9u {
        return;
    }
    let kind = query_head[2u * i];
    let index = query_head[2u * i + 1u];
    let a = 8u * i;
    let o = 9u * i;
    let t = query_args[a];
    let v = Vec3(query_args[a + 1u], query_args[a + 2u], query_args[a + 3u]);
    switch kind {
        case 0u: {
            let r = profile_rate(index, t);
            query_out[o] = r.x;
            query_out[o + 1u] = r.y;
            query_out[o + 2u] = profile_integral(index, t);
        }
        case 1u: {
            put_jet(o, path_eval(index, t));
        }
        case 2u: {
            put_jet(o, track_eval(index, t));
        }
        case 3u: {
            let f = track_frame(v);
            put3(o, f.nt);
            put3(o + 3u, f.np1);
            put3(o + 6u, f.np2);
        }
        default: {
            let r = track_project(index, v, t);
            query_out[o] = r.x;
            query_out[o + 1u] = r.y;
        }
    }
}
