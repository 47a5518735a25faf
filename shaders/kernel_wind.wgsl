// kernel_wind.wgsl: the wind field at query points (tests/gpu_wind.rs; src/backend/gpu/wind.rs
// packs them). Per query: the pool entry, then (t, x, y, z) in, (u, v, w) out.
#import wind

#import bindings_kernel_wind

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&wind_query_field) {
        return;
    }
    let a = 4u * i;
    let x = Vec3(wind_query_args[a + 1u], wind_query_args[a + 2u], wind_query_args[a + 3u]);
    let v = wind_velocity(wind_query_field[i], x, wind_query_args[a]);
    wind_query_out[3u * i] = v.x;
    wind_query_out[3u * i + 1u] = v.y;
    wind_query_out[3u * i + 2u] = v.z;
}
