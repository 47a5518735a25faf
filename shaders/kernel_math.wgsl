// kernel_math.wgsl: evaluates the math functions over a buffer (tests/gpu_math.rs).
// input[2i] = x, input[2i+1] = y; output[4i..4i+4] = sin x, cos x, atan2(y, x), sqrt |x|.
#import math

#import bindings_kernel_math

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if i >= arrayLength(&math_output) / 4u {
        return;
    }
    let x = math_input[2u * i];
    let y = math_input[2u * i + 1u];
    math_output[4u * i] = real_sin(x);
    math_output[4u * i + 1u] = real_cos(x);
    math_output[4u * i + 2u] = real_atan2(y, x);
    math_output[4u * i + 3u] = real_sqrt(abs(x));
}
