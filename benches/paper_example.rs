//! The paper example, 0–4 s, T̄ = 4 N, on one core: the simulation in process, and the whole
//! process `cablesweep run --out DIR --quiet` (issue 10: ≤ 50 ms). Pin it to a core
//! (`taskset -c 0 cargo bench --bench paper_example`); `scripts/cpu-bench.sh` runs the whole
//! process beside a baseline commit.

use cablesweep::{simulate, Model, RunOptions, Scenario};
use criterion::{criterion_group, criterion_main, Criterion};

fn paper_example(c: &mut Criterion) {
    let model = Model::new(&Scenario::paper_example()).unwrap();
    let run = simulate(&model, &RunOptions::default());
    eprintln!(
        "paper example: status {}, {} steps, {} rejected, {} RHS evaluations, {} links at 4 s",
        run.summary.status,
        run.summary.steps,
        run.summary.rejected_steps,
        run.summary.rhs_evals,
        run.summary.n_links_end
    );
    let mut g = c.benchmark_group("paper_example");
    g.sample_size(10);
    g.bench_function("tbar4_4s", |b| {
        b.iter(|| simulate(&model, &RunOptions::default()))
    });
    let out = std::env::temp_dir().join(format!("cablesweep-bench-{}", std::process::id()));
    g.bench_function("whole_process", |b| {
        b.iter(|| {
            let status = std::process::Command::new(env!("CARGO_BIN_EXE_cablesweep"))
                .args(["run", "--quiet", "--out"])
                .arg(&out)
                .status()
                .expect("the cablesweep binary runs");
            assert!(status.success(), "cablesweep run failed: {status}");
        })
    });
    let _ = std::fs::remove_dir_all(&out);
    g.finish();
}

criterion_group!(benches, paper_example);
criterion_main!(benches);
