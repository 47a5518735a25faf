use cablesweep::backend::gpu::simulate::{simulate_batch, GpuSimOptions};
use cablesweep::backend::gpu::{GpuContext, Precision};
use cablesweep::model::Model;
use cablesweep::scenario::Scenario;
use cablesweep::simulate::{simulate, RunOptions};

fn main() {
    let ctx = GpuContext::shared().unwrap();
    let mut sc = Scenario::paper_example();
    sc.simulation.t_end_s = 0.25;
    sc.simulation.snapshot_times_s.clear();
    sc.simulation.max_links = 512;
    if std::env::var("DT").is_ok() { sc.simulation.output_interval_s = 0.002; }
    sc.environment.wind.vector_mps = Some([25.0, 2.0, 10.0]);
    sc.platform_c.tension_limit_n = 10.0;
    sc.platform_c.container_m = 2.0;
    let m = Model::new(&sc).unwrap();
    let mut others = vec![];
    for (w, tl, cont, dc) in [([20.0,0.0,20.0],40.0,60.0,None),([10.0,0.0,25.0],4.0,60.0,None),([20.0,0.0,20.0],4.0,60.0,Some(0.15))] {
        let mut s2 = sc.clone();
        s2.environment.wind.vector_mps = Some(w);
        s2.platform_c.tension_limit_n = tl;
        s2.platform_c.container_m = cont;
        s2.events.disconnect_c_s = dc;
        others.push(Model::new(&s2).unwrap());
    }
    let which: Vec<usize> = std::env::args().skip(1).map(|a| a.parse().unwrap()).collect();
    let c = simulate(&m, &RunOptions { record: true, ..Default::default() });
    for e in &c.events { println!("cpu event {} {}", e.t_s, e.kind); }
    let opts = GpuSimOptions { precision: Precision::F64, steps_per_dispatch: std::env::var("SPD").map(|v| v.parse().unwrap()).unwrap_or(1000), record_series: std::env::var("REC").is_ok(), ..Default::default() };
    let mut batch: Vec<&Model> = which.iter().map(|&i| &others[i]).collect();
    let pos: usize = std::env::var("POS").map(|v| v.parse().unwrap()).unwrap_or(batch.len());
    batch.insert(pos, &m);
    if std::env::var("DUP").is_ok() { batch.push(&m); }
    let g = simulate_batch(ctx, &batch, &opts).unwrap();
    for r in &g { println!("batch member {} {} events {}", r.summary.status, r.summary.reason, r.summary.events); }
    let g = &g[pos];
    println!("gpu {} {} steps {} rej {}", g.summary.status, g.summary.reason, g.summary.steps, g.summary.rejected_steps);
    println!("cpu steps {} rej {}", c.summary.steps, c.summary.rejected_steps);
    for e in &g.events { println!("gpu event {} {}", e.t_s, e.kind); }
    let cs: Vec<_> = c.timeseries.iter().filter(|r| r.event.is_empty()).collect();
    for (a, b) in cs.iter().zip(&g.timeseries) {
        if b.t_s > g.summary.t_end_s { break; }
        println!("{:.3} T {:.9} {:.9} L {:.9} {:.9} Ld {:.6} {:.6} drift {:.2e} {:.2e} n {} {}", a.t_s, a.tension_c_n, b.tension_c_n, a.first_link_m, b.first_link_m, a.first_link_rate_mps, b.first_link_rate_mps, a.tip_drift_m, b.tip_drift_m, a.n_links, b.n_links);
    }
}
