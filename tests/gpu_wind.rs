//! The wind field in the kernel (`shaders/wind.wgsl`, the test kernel `kernel_wind.wgsl`)
//! against the CPU's `WindField::velocity`, and a whole turbulent, gusty, sheared deployment
//! in the simulate kernel against the CPU reference (issue 18's acceptance: the same wind and
//! the same deployment, f64 on lavapipe, metrics to 1e-6 relative).

use cablesweep::backend::gpu::simulate::{simulate_batch, GpuSimOptions};
use cablesweep::backend::gpu::{gpu_or_skip, Precision, REQUIRE_GPU_ENV};
use cablesweep::model::Model;
use cablesweep::scenario::{Scenario, Wind};
use cablesweep::simulate::{simulate, RunOptions};
use cablesweep::trajectory::Vec3;
use cablesweep::wind::WindField;
use common::gpu_kernels::eval_wind;

mod common;

static ADAPTER: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn serial() -> std::sync::MutexGuard<'static, ()> {
    ADAPTER.lock().unwrap_or_else(|e| e.into_inner())
}

fn f64_ctx() -> Option<&'static cablesweep::backend::gpu::GpuContext> {
    let ctx = gpu_or_skip()?;
    if !ctx.report.shader_f64 {
        assert!(
            std::env::var(REQUIRE_GPU_ENV).as_deref() != Ok("1"),
            "{REQUIRE_GPU_ENV}=1 but the adapter has no SHADER_F64"
        );
        eprintln!("skipping: no SHADER_F64");
        return None;
    }
    Some(ctx)
}

const SHEARED: &str = "vector_mps = [20.0, 0.0, 20.0]\n\
    profile = { law = \"power\", exponent = 0.143, reference_height_m = 0.0, ground_height_m = -50.0 }\n\
    turbulence = { model = \"von_karman\", sigma_mps = [4.1, 2.0, 3.3], length_scale_m = 60.0, seed = 7 }\n\
    gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [5.0, 1.0, -2.0], length_m = 30.0, start_s = 0.1 },\n\
             { shape = \"one_minus_cosine\", amplitude_mps = [-3.0, 0.0, 2.0], length_m = 80.0, start_s = -1.0 }]\n";

const LOGLAW: &str = "speed_mps = 12.0\nazimuth_deg = 75.0\nelevation_deg = 4.0\n\
    profile = { law = \"log\", roughness_length_m = 0.05, reference_height_m = 10.0, ground_height_m = 0.0 }\n\
    turbulence = { model = \"von_karman\", sigma_mps = [1.8, 0.9, 1.4], length_scale_m = 150.0, seed = 123456789 }\n";

#[test]
fn f64_wind_field_matches_the_cpu_to_1e_9() {
    let _turn = serial();
    let Some(ctx) = f64_ctx() else { return };
    let fields: Vec<WindField> = [SHEARED, LOGLAW]
        .iter()
        .map(|t| WindField::new(&toml::from_str::<Wind>(t).unwrap()))
        .collect();
    let refs: Vec<&WindField> = fields.iter().collect();
    let mut queries = vec![];
    for f in 0..fields.len() {
        for i in 0..300 {
            let s = i as f64;
            // points over a few hundred metres, heights across the ground (0 wind below it),
            // times over 20 s
            let x = [-150.0 + 1.37 * s, -60.0 + 0.41 * s, 80.0 - 0.93 * s];
            queries.push((f, 0.067 * s, x));
        }
    }
    let gpu = eval_wind(ctx, Precision::F64, &refs, &queries).expect("eval_wind");
    let mut worst: f64 = 0.0;
    for (q, g) in queries.iter().zip(&gpu) {
        let c = fields[q.0].velocity(&Vec3::from(q.2), q.1);
        let err = (c - Vec3::from(*g)).norm();
        worst = worst.max(err);
        // 1e-9 m/s (the bound): the kernel's cos/sin/ln/exp are within a few ulp of
        // the CPU's and the sums are in the same order, so errors are ~1e-14 m/s
        assert!(
            err < 1e-9,
            "field {} at t = {}, x = {:?}: cpu {c:?} gpu {g:?}",
            q.0,
            q.1,
            q.2
        );
    }
    eprintln!(
        "wind field: worst |cpu − gpu| = {worst:.2e} m/s over {} points",
        queries.len()
    );
    // not vacuous: the field varies over the queries
    let spread = gpu.iter().map(|g| g[1]).fold(f64::MIN, f64::max)
        - gpu.iter().map(|g| g[1]).fold(f64::MAX, f64::min);
    assert!(spread > 1.0, "spread {spread}");
}

/// Gusts alone on the paper's mean wind (no turbulence, no shear).
const GUSTY: &str = "vector_mps = [20.0, 0.0, 20.0]\n\
    gusts = [{ shape = \"one_minus_cosine\", amplitude_mps = [6.0, 2.0, -3.0], length_m = 40.0, start_s = 0.05 }]\n";

/// Turbulence alone on the paper's mean wind (no gusts, no shear).
const TURBULENT: &str = "vector_mps = [20.0, 0.0, 20.0]\n\
    turbulence = { model = \"von_karman\", intensity = [0.145, 0.0725, 0.116], length_scale_m = 60.0, seed = 99 }\n";

fn model_in(wind: &str) -> Model {
    let mut sc = Scenario::paper_example();
    sc.simulation.t_end_s = 0.6;
    sc.simulation.snapshot_times_s.clear();
    sc.environment.wind = toml::from_str(wind).unwrap();
    Model::new(&sc).expect("model")
}

fn turbulent_model() -> Model {
    model_in(SHEARED)
}

#[test]
fn f64_kernel_matches_the_cpu_on_turbulent_and_gusty_deployments() {
    let _turn = serial();
    let Some(ctx) = f64_ctx() else { return };
    for wind in [SHEARED, TURBULENT, GUSTY] {
        deployment_matches(ctx, &model_in(wind));
    }
}

fn deployment_matches(ctx: &cablesweep::backend::gpu::GpuContext, m: &Model) {
    let m = m.clone();
    let c = simulate(&m, &RunOptions::default());
    let opts = GpuSimOptions {
        precision: Precision::F64,
        ..Default::default()
    };
    let g = simulate_batch(ctx, &[&m], &opts)
        .expect("simulate_batch")
        .remove(0);
    let (cs, gs) = (&c.summary, &g.summary);
    assert_eq!(cs.status, gs.status, "{} / {}", cs.reason, gs.reason);
    assert!(cs.status.is_ok(), "{}", cs.reason);
    assert_eq!(cs.events, gs.events);
    assert_eq!((cs.links_c, cs.links_p), (gs.links_c, gs.links_p));
    assert!(
        cs.events > 10,
        "{} events: the run releases links",
        cs.events
    );
    // 1e-6 relative (the bound; tests/gpu_simulate.rs sees ~1e-8 on constant winds)
    let check = |name: &str, a: f64, b: f64| {
        let err = (a - b).abs() / a.abs().max(b.abs()).max(1e-6);
        assert!(err <= 1e-6, "{name}: cpu {a} gpu {b} (rel {err:e})");
        err
    };
    let worst = [
        check("t_end_s", cs.t_end_s, gs.t_end_s),
        check("payout_c_m", cs.payout_c_m, gs.payout_c_m),
        check("payout_p_m", cs.payout_p_m, gs.payout_p_m),
        check("max_tension_c_n", cs.max_tension_c_n, gs.max_tension_c_n),
        check("max_tension_n", cs.max_tension_n, gs.max_tension_n),
        check("max_turning_rad", cs.max_turning_rad, gs.max_turning_rad),
    ]
    .into_iter()
    .fold(0.0_f64, f64::max);
    for (a, b) in c.links.iter().zip(&g.links) {
        check("link peak_tension_n", a.peak_tension_n, b.peak_tension_n);
    }
    // the wind field matters here: the same deployment in the mean wind alone differs
    let mut sc = m.scenario.clone();
    sc.environment.wind = toml::from_str("vector_mps = [20.0, 0.0, 20.0]").unwrap();
    let plain = simulate(&Model::new(&sc).unwrap(), &RunOptions::default());
    let moved = (plain.summary.max_tension_n - cs.max_tension_n).abs() / cs.max_tension_n;
    assert!(
        moved > 1e-3,
        "the wind field changed max_tension_n by only {moved:e}"
    );
    eprintln!(
        "deployment in a wind field: {} events, worst metric rel err {worst:.2e}",
        cs.events
    );
}

#[test]
fn f64_gpu_run_writes_the_cpus_wind_columns_where_its_series_knows_the_point() {
    // `cablesweep run --backend gpu`: the kernel's series holds no cable points, so the wind
    // columns are computed on the host from time alone (Ĉ on its path); the tip on TP and
    // mid-cable are NaN. Ĉ's columns must be the CPU run's at every grid time.
    let _turn = serial();
    let Some(ctx) = f64_ctx() else { return };
    let m = turbulent_model();
    let opts = RunOptions {
        record: true,
        ..RunOptions::default()
    };
    let cpu = simulate(&m, &opts);
    let gpu = cablesweep::cli::simulate_gpu(ctx, Precision::F64, &m, &opts).expect("gpu run");
    let cpu_grid: Vec<_> = cpu
        .timeseries
        .iter()
        .filter(|r| r.event.is_empty())
        .collect();
    assert_eq!(cpu_grid.len(), gpu.timeseries.len(), "grid rows");
    assert!(gpu.timeseries.len() > 100, "{} rows", gpu.timeseries.len());
    let mut worst: f64 = 0.0;
    for (c, g) in cpu_grid.iter().zip(&gpu.timeseries) {
        assert_eq!(c.t_s, g.t_s, "the shared output grid");
        let (cw, gw) = (
            c.wind_seen_mps.unwrap(),
            g.wind_seen_mps.expect("GPU wind columns"),
        );
        for i in 0..3 {
            // 1e-9 m/s, the field bound; the same function at the same (x, t) gives
            // the same bits
            worst = worst.max((cw[i] - gw[i]).abs());
            assert!((cw[i] - gw[i]).abs() < 1e-9, "Ĉ at t = {}", c.t_s);
        }
        assert!(gw[3..].iter().all(|x| x.is_nan()), "mid and tip unknown");
    }
    // and timeseries.csv carries the nine columns
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("timeseries.csv");
    cablesweep::output::tables::write_timeseries(&path, &gpu.timeseries).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.lines().next().unwrap().ends_with("wind_tip_z_mps"));
    eprintln!("GPU run's wind at Ĉ: worst |cpu − gpu| = {worst:.2e} m/s");
}
