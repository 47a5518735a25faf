//! The simulate kernel's two variants compiled side by side before a binary's first GPU test.
//!
//! On a CPU adapter (lavapipe) a variant's first compile takes minutes (LLVM's coroutine
//! split of the whole inlined kernel, on one thread), and Mesa's disk cache keeps it for
//! every later process. Within one process lavapipe compiles on its queue's thread, so the
//! f64 and f32 variants were made one after the other, and the f32 one also held up the f64
//! tests queued behind it. Two child processes (`cablesweep run --backend gpu` of 1 ms in
//! each precision) compile them at once, one per core; when Mesa's cache has them already,
//! each child takes about a second. On a GPU, whose compiles take seconds, nothing is done.

use cablesweep::backend::gpu::GpuContext;
use std::process::{Command, Stdio};
use std::sync::OnceLock;

/// Compiles both simulate variants at once in child processes of `bin` (the `cablesweep`
/// binary: `env!("CARGO_BIN_EXE_cablesweep")`), once per test binary; returns when both are
/// in Mesa's cache. A child that fails is reported and ignored: the tests then compile the
/// variant themselves and fail with the real error if there is one.
pub fn warm_simulate_kernels(ctx: &GpuContext, bin: &str) {
    static WARM: OnceLock<()> = OnceLock::new();
    // (a CPU adapter without f64 has one variant to compile: the tests make it as before)
    if !ctx.report.is_cpu || !ctx.report.shader_f64 {
        return;
    }
    WARM.get_or_init(|| {
        let started = std::time::Instant::now();
        let out = tempfile::tempdir().expect("a temporary directory");
        let children: Vec<_> = ["f64", "f32"]
            .into_iter()
            .map(|precision| {
                let child = Command::new(bin)
                    .args([
                        "run",
                        "--quiet",
                        "--backend",
                        "gpu",
                        "--precision",
                        precision,
                    ])
                    .args(["--set", "simulation.t_end_s=0.001", "--out"])
                    .arg(out.path().join(precision))
                    .stdout(Stdio::null())
                    .stderr(Stdio::piped())
                    .spawn();
                (precision, child)
            })
            .collect();
        for (precision, child) in children {
            match child.and_then(|c| c.wait_with_output()) {
                Ok(o) if o.status.success() => {}
                Ok(o) => eprintln!(
                    "kernel_cache: the {precision} warm-up run failed ({}): {}",
                    o.status,
                    String::from_utf8_lossy(&o.stderr)
                ),
                Err(e) => eprintln!("kernel_cache: the {precision} warm-up run: {e}"),
            }
        }
        eprintln!(
            "kernel_cache: both simulate variants in Mesa's cache after {:.1} s",
            started.elapsed().as_secs_f64()
        );
    });
}
