//! Which compiled copy of the hot loops (the right-hand side, the integrators' stage sums, the
//! rod projection, the clearance scan) runs: the portable one (the x86-64 baseline, SSE2) or
//! the same source compiled with AVX2 (four f64 lanes), chosen at run time. Neither
//! enables FMA, and Rust never contracts a·b + c on its own, so both copies do the same IEEE
//! operations in the same order and give the same bits: results do not depend on the CPU.
//!
//! `CABLESWEEP_SIMD=portable|avx2` overrides the detection (read once); `force_path` is the
//! tests' switch.

use std::sync::atomic::{AtomicU8, Ordering};

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Path {
    Portable,
    Avx2,
}

const UNSET: u8 = 0;
const PORTABLE: u8 = 1;
const AVX2: u8 = 2;

static PATH: AtomicU8 = AtomicU8::new(UNSET);

/// Whether this CPU can run the AVX2 copy.
pub fn avx2_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The path evaluations take now.
pub fn active() -> Path {
    match PATH.load(Ordering::Relaxed) {
        PORTABLE => Path::Portable,
        AVX2 => Path::Avx2,
        _ => {
            let wanted = match std::env::var("CABLESWEEP_SIMD").as_deref() {
                Ok("portable") => Path::Portable,
                _ => Path::Avx2,
            };
            let path = if wanted == Path::Avx2 && avx2_available() {
                Path::Avx2
            } else {
                Path::Portable
            };
            store(path);
            path
        }
    }
}

fn store(path: Path) {
    let v = match path {
        Path::Portable => PORTABLE,
        Path::Avx2 => AVX2,
    };
    PATH.store(v, Ordering::Relaxed);
}

/// Forces a path for every later evaluation in this process (AVX2 only where available);
/// returns the path now in force. Tests and benches only.
#[doc(hidden)]
pub fn force_path(path: Path) -> Path {
    store(if path == Path::Avx2 && !avx2_available() {
        Path::Portable
    } else {
        path
    });
    active()
}
