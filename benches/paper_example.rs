//! The paper example, 0–4 s, T̄ = 4 N, on one core (target ≤ 100 ms wall, stretch 50 ms).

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
    g.finish();
}

criterion_group!(benches, paper_example);
criterion_main!(benches);
