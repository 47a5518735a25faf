//! GPU throughput of the simulate kernel beside the rayon CPU backend, on paper-example
//! deployments (wind varied). Prints deployments/s, link-steps/s and memory per deployment.
//!
//! Sizes: `CABLESWEEP_BENCH_SIZES` (comma-separated, default "8"; lavapipe is only meaningful
//! at small sizes, see scripts/gpu-bench.sh for 1k/10k/100k on a real GPU) and the simulated
//! time `CABLESWEEP_BENCH_T_END` (default 0.25 s; the paper example runs 4 s). Timings include
//! the pipeline build (one per `simulate_batch` call, about 2 s on lavapipe).
//!
//! Time limit: `CABLESWEEP_BENCH_CPU_LIMIT_S` (default 60 s) per size for the CPU backend,
//! which runs the size's deployments in rayon chunks and stops after the chunk that crosses
//! the limit, reporting the rate over the deployments it finished (column `done`); the GPU
//! batch of a size always runs whole (scripts/gpu-bench.sh bounds the whole run).

use cablesweep::backend::gpu::simulate::{memory_per_deployment, simulate_batch, GpuSimOptions};
use cablesweep::backend::gpu::{GpuContext, Precision};
use cablesweep::model::Model;
use cablesweep::scenario::Scenario;
use cablesweep::simulate::{simulate, RunOptions};
use criterion::{criterion_group, criterion_main, Criterion};
use rayon::prelude::*;
use std::time::Instant;

fn models(n: usize, t_end: f64) -> Vec<Model> {
    (0..n)
        .map(|i| {
            let mut sc = Scenario::paper_example();
            sc.simulation.t_end_s = t_end;
            sc.simulation.snapshot_times_s.retain(|&t| t <= t_end);
            let f = i as f64 / n.max(1) as f64;
            sc.environment.wind.vector_mps = Some([15.0 + 10.0 * f, 0.0, 20.0]);
            Model::new(&sc).expect("paper example")
        })
        .collect()
}

fn env_sizes() -> Vec<usize> {
    std::env::var("CABLESWEEP_BENCH_SIZES")
        .unwrap_or_else(|_| "8".into())
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect()
}

/// `CABLESWEEP_BENCH_PRECISIONS`: "f64" (default), "f32" or "f64,f32". The f32 kernel is not
/// validated yet (see tests/gpu_simulate.rs) and can take very long on lavapipe.
fn env_precisions() -> Vec<Precision> {
    std::env::var("CABLESWEEP_BENCH_PRECISIONS")
        .unwrap_or_else(|_| "f64".into())
        .split(',')
        .filter_map(|s| match s.trim() {
            "f64" => Some(Precision::F64),
            "f32" => Some(Precision::F32),
            _ => None,
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let t_end: f64 = std::env::var("CABLESWEEP_BENCH_T_END")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(0.25);
    let ctx = match GpuContext::shared() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            eprintln!("no GPU adapter ({e}): CPU only");
            None
        }
    };
    let cpu_limit_s: f64 = std::env::var("CABLESWEEP_BENCH_CPU_LIMIT_S")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0);
    println!(
        "| adapter | precision | deployments | done | t_end s | backend | wall s | deployments/s | link-steps/s | MB/deployment |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for n in env_sizes() {
        let ms = models(n, t_end);
        // chunks of a few deployments per thread, so the limit is checked often enough
        let chunk = 4 * rayon::current_num_threads();
        let started = Instant::now();
        let mut runs = Vec::with_capacity(n);
        for part in ms.chunks(chunk) {
            runs.par_extend(part.par_iter().map(|m| simulate(m, &RunOptions::default())));
            if started.elapsed().as_secs_f64() > cpu_limit_s {
                break;
            }
        }
        let cpu_s = started.elapsed().as_secs_f64();
        let link_steps: f64 = runs
            .iter()
            .map(|r| r.summary.steps as f64 * r.summary.n_links_end as f64)
            .sum();
        let cpu_failed = runs.iter().filter(|r| r.summary.status != "ok").count();
        println!(
            "| cpu ({} threads) | f64 | {n} | {} | {t_end} | rayon{} | {cpu_s:.4} | {:.1} | {:.3e} | - |",
            rayon::current_num_threads(),
            runs.len(),
            if cpu_failed > 0 { format!(" ({cpu_failed} failed)") } else { String::new() },
            runs.len() as f64 / cpu_s,
            link_steps / cpu_s
        );
        if let Some(ctx) = ctx {
            for precision in env_precisions() {
                if !ctx.supports(precision) {
                    continue;
                }
                let opts = GpuSimOptions {
                    precision,
                    link_capacity: Some(256),
                    ..Default::default()
                };
                let refs: Vec<&Model> = ms.iter().collect();
                let started = Instant::now();
                let runs = match simulate_batch(ctx, &refs, &opts) {
                    Ok(r) => r,
                    Err(e) => {
                        eprintln!("gpu {precision:?}: {e}");
                        continue;
                    }
                };
                let s = started.elapsed().as_secs_f64();
                let link_steps: f64 = runs
                    .iter()
                    .map(|r| r.summary.steps as f64 * r.summary.n_links_end as f64)
                    .sum();
                let failed = runs.iter().filter(|r| r.summary.status != "ok").count();
                println!(
                    "| {} | {precision:?} | {n} | {n} | {t_end} | gpu{} | {s:.3} | {:.1} | {:.3e} | {:.3} |",
                    ctx.report.name,
                    if failed > 0 { format!(" ({failed} failed)") } else { String::new() },
                    n as f64 / s,
                    link_steps / s,
                    memory_per_deployment(precision, 256, opts.max_events) as f64 / 1e6
                );
            }
        }
    }
    // one small criterion measurement, so `cargo bench` has a tracked number
    if let Some(ctx) = ctx {
        let ms = models(4, 0.05);
        let refs: Vec<&Model> = ms.iter().collect();
        let opts = GpuSimOptions {
            link_capacity: Some(64),
            ..Default::default()
        };
        let mut g = c.benchmark_group("gpu_throughput");
        g.sample_size(10);
        g.bench_function("4 deployments x 0.05 s (f64)", |b| {
            b.iter(|| simulate_batch(ctx, &refs, &opts).expect("gpu"))
        });
        g.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
