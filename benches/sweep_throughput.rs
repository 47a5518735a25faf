//! Sweep throughput on the CPU backend (deployments per second on 1 and 2 threads, and the
//! scaling) and peak memory, which must not grow with the sample count (results streamed).
//!
//!   cargo bench --bench sweep_throughput                     # defaults below
//!   SWEEP_BENCH_T_END=4.0 SWEEP_BENCH_N=16 cargo bench --bench sweep_throughput
//!   SWEEP_BENCH_MEMORY_N=10000 cargo bench --bench sweep_throughput
//!
//! Not a timed test: it prints figures (recorded in docs/sweeps.md).

use cablesweep::sweep::{
    run_sweep, Backend, CpuBackend, DeploymentResult, SweepOptions, SweepSpec,
};
use std::path::Path;
use std::time::Instant;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

fn spec(t_end: f64, samples: u64) -> SweepSpec {
    let base = cablesweep::scenario::PAPER_EXAMPLE_TOML
        .replace("t_end_s = 4.0", &format!("t_end_s = {t_end:?}"))
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "");
    let text = format!(
        "samples = {samples}\nseed = 1\n[base]\ninline = '''\n{base}\n'''\n\
         [[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"weibull\"\nscale = 20.0\nshape = 2.0\n\
         [[parameter]]\npath = \"environment.wind.azimuth_deg\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 90.0\n\
         [[parameter]]\npath = \"simulation.max_links\"\ndistribution = \"fixed\"\nvalue = 2048\n"
    );
    SweepSpec::from_toml_str(&text, Path::new(".")).expect("valid sweep")
}

fn peak_rss_kib() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = s.lines().find(|l| l.starts_with("VmHWM:"))?;
    line.split_whitespace().nth(1)?.parse().ok()
}

/// User + system CPU seconds of this process so far.
fn cpu_s() -> f64 {
    let s = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = s.rsplit(')').next().unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks = |i: usize| f.get(i).and_then(|x| x.parse::<f64>().ok()).unwrap_or(0.0);
    (ticks(11) + ticks(12)) / 100.0
}

/// Sleeps instead of simulating: measures the runner's own scaling, whatever the load.
struct Sleeper;
impl Backend for Sleeper {
    fn name(&self) -> String {
        "sleep".into()
    }
    fn run_batch(&self, s: &[cablesweep::scenario::ValidScenario]) -> Vec<DeploymentResult> {
        std::thread::sleep(std::time::Duration::from_millis(10) * s.len() as u32);
        s.iter()
            .map(|_| {
                let mut r = DeploymentResult::failed(cablesweep::failure::FailKind::Unknown, "");
                r.summary.status = cablesweep::output::Status::Ok;
                r
            })
            .collect()
    }
}

/// (deployments per second, CPU seconds per wall second).
fn rate_with(spec: &SweepSpec, threads: usize, backend: &dyn Backend) -> (f64, f64) {
    let tmp = tempfile::tempdir().expect("tempdir");
    let mut o = SweepOptions::new(tmp.path().join("out"));
    o.threads = Some(threads);
    let (t0, c0) = (Instant::now(), cpu_s());
    let out = run_sweep(spec, backend, &o).expect("sweep");
    let dt = t0.elapsed().as_secs_f64();
    assert!(out.complete);
    (spec.samples as f64 / dt, (cpu_s() - c0) / dt)
}

fn rate(spec: &SweepSpec, threads: usize) -> f64 {
    rate_with(spec, threads, &CpuBackend::default()).0
}

fn main() {
    // `cargo bench` passes --bench; `cargo test --benches` runs this too: keep that quick.
    if std::env::args().any(|a| a == "--list" || a == "--test") {
        return;
    }
    let t_end: f64 = env_or("SWEEP_BENCH_T_END", 1.0);
    let n: u64 = env_or("SWEEP_BENCH_N", 24);
    let s = spec(t_end, n);
    let _ = rate(&spec(t_end, 2), 1); // warm-up
    let (r1, u1) = rate_with(&s, 1, &CpuBackend::default());
    let (r2, u2) = rate_with(&s, 2, &CpuBackend::default());
    println!(
        "throughput, {n} deployments of {t_end} s: 1 thread {r1:.2}/s (CPU {u1:.2}), 2 threads {r2:.2}/s (CPU {u2:.2}), scaling {:.2}x",
        r2 / r1
    );
    let z = spec(t_end, 200);
    let (z1, _) = rate_with(&z, 1, &Sleeper);
    let (z2, _) = rate_with(&z, 2, &Sleeper);
    println!(
        "runner alone (10 ms sleeping backend, 200 samples): 1 thread {z1:.1}/s, 2 threads {z2:.1}/s, scaling {:.2}x",
        z2 / z1
    );
    let m: u64 = env_or("SWEEP_BENCH_MEMORY_N", 0);
    if m > 0 {
        let s = spec(env_or("SWEEP_BENCH_MEMORY_T_END", 0.02), m);
        let before = peak_rss_kib();
        let r = rate(&s, 2);
        println!(
            "memory, {m} deployments ({r:.1}/s): peak RSS {:?} KiB (before the run {:?} KiB)",
            peak_rss_kib(),
            before
        );
    }
}
