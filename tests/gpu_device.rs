//! Device plumbing: the adapter report, and a clear error (no panic) when there is no adapter.

use cablesweep::backend::gpu::{gpu_or_skip, GpuContext, GpuError};

#[test]
fn reports_the_adapter_and_fails_cleanly_without_one() {
    if let Some(ctx) = gpu_or_skip() {
        eprintln!("adapter: {} (real GPU: {})", ctx.report, ctx.is_real_gpu());
        assert_eq!(
            ctx.report.is_cpu,
            ctx.report.device_type == wgpu::DeviceType::Cpu
        );
        if ctx.report.is_cpu {
            assert!(!ctx.is_real_gpu());
        }
        assert!(std::env::var_os("XDG_RUNTIME_DIR").is_some());
    }
    // No backend this build can open (only Vulkan is compiled in): NoAdapter, not a panic.
    std::env::set_var("WGPU_BACKEND", "metal");
    let r = GpuContext::new();
    std::env::remove_var("WGPU_BACKEND");
    match r {
        Err(GpuError::NoAdapter(msg)) => {
            eprintln!("without an adapter: {}", GpuError::NoAdapter(msg))
        }
        other => panic!("expected NoAdapter, got {other:?}"),
    }
}
