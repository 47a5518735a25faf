//! `cablesweep::sweep::evaluate` (what the Python package's `evaluate` runs) against the
//! sweep: a row evaluated at a sweep row's values and seed is that row bit for bit, a failed
//! deployment inside a batch is a row, a cancelled evaluation returns nothing.

mod sweep_common;
use cablesweep::sweep::plan::columns::Columns;
use cablesweep::sweep::{evaluate, run_sweep, CpuBackend, Evaluation, SweepOptions};
use std::sync::atomic::AtomicBool;
use sweep_common::*;

/// 0.3 s of the paper example: a few hundred steps.
fn short_base() -> String {
    BASE.replace("t_end_s = 4.0", "t_end_s = 0.3")
        .replace("snapshot_times_s = [1.0, 2.0, 4.0]", "")
}

const PATHS: [&str; 3] = [
    "environment.wind.speed_mps",
    "environment.wind.azimuth_deg",
    "simulation.max_steps",
];

/// Winds of 0–30 m/s; one sample in four gets 20 steps (a `failed` row: the step limit).
/// The base has no turbulence, but the seeds are passed as a sweep's would be anyway.
fn sweep_text(samples: u64) -> String {
    format!(
        "samples = {samples}\nseed = 11\n[base]\ninline = '''\n{}\n'''\n\
         [[parameter]]\npath = \"{}\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 30.0\n\
         [[parameter]]\npath = \"{}\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = 90.0\n\
         [[parameter]]\npath = \"{}\"\ndistribution = \"choice\"\nvalues = [1000000, 20]\nweights = [3.0, 1.0]\n",
        short_base(),
        PATHS[0],
        PATHS[1],
        PATHS[2]
    )
}

#[test]
fn evaluated_rows_are_the_sweeps_rows_bit_for_bit() {
    let spec = spec(&sweep_text(6));
    let tmp = tempfile::tempdir().unwrap();
    let mut options = SweepOptions::new(tmp.path().join("s"));
    options.threads = Some(2);
    options.parquet = false;
    run_sweep(&spec, &CpuBackend::default(), &options).unwrap();
    let csv = std::fs::read_to_string(tmp.path().join("s/results.csv")).unwrap();
    let mut reader = csv::Reader::from_reader(csv.as_bytes());
    let records: Vec<csv::StringRecord> = reader.records().map(|r| r.unwrap()).collect();
    let (mut values, mut seeds) = (Vec::new(), Vec::new());
    for r in &records {
        seeds.push(r[1].parse::<u64>().unwrap());
        for j in 0..PATHS.len() {
            values.push(r[2 + j].parse::<f64>().unwrap());
        }
    }
    let statuses: Vec<&str> = records.iter().map(|r| &r[5]).collect();
    assert!(
        statuses.contains(&"ok") && statuses.contains(&"failed"),
        "the sweep must hold ok and failed rows to compare both: {statuses:?}"
    );

    let paths: Vec<String> = PATHS.iter().map(|p| p.to_string()).collect();
    let evaluation = Evaluation::from_scenario_text(&short_base(), &paths).unwrap();
    let columns = Columns::for_spec(&spec);
    let cancel = AtomicBool::new(false);
    // One thread and two: the rows do not depend on the workers.
    for threads in [1, 2] {
        let rows = evaluate(
            &evaluation,
            &CpuBackend::default(),
            &values,
            Some(&seeds),
            Some(threads),
            &cancel,
        )
        .unwrap()
        .expect("not cancelled");
        assert_eq!(rows.len(), records.len());
        for (row, rec) in rows.iter().zip(&records) {
            // Every cell but `sample` (the evaluation numbers its rows 0..n in its own order,
            // here the sweep's): seed, values, status, reason and every metric, as text that
            // round-trips each float exactly.
            let ours = row.record(&columns);
            let theirs: Vec<&str> = rec.iter().collect();
            assert_eq!(&ours[1..], &theirs[1..], "row {}", &rec[0]);
        }
    }
}

#[test]
fn a_cancelled_evaluation_returns_nothing() {
    let paths = vec![PATHS[0].to_string()];
    let evaluation = Evaluation::from_scenario_text(&short_base(), &paths).unwrap();
    let cancel = AtomicBool::new(true);
    let out = evaluate(
        &evaluation,
        &CpuBackend::default(),
        &[1.0, 2.0],
        None,
        Some(1),
        &cancel,
    )
    .unwrap();
    assert!(out.is_none());
}

#[test]
fn bad_values_name_their_path() {
    let paths: Vec<String> = PATHS[..2].iter().map(|p| p.to_string()).collect();
    let evaluation = Evaluation::from_scenario_text(&short_base(), &paths).unwrap();
    let e = evaluation.check(&[1.0, 2.0, 3.0], None).unwrap_err();
    assert_eq!(e.field(), Some("X"), "{e}");
    let e = evaluation
        .check(&[1.0, 2.0, 3.0, f64::INFINITY], None)
        .unwrap_err();
    assert_eq!(e.field(), Some(PATHS[1]), "{e}");
    let e = evaluation.check(&[1.0, 2.0], Some(&[1, 2])).unwrap_err();
    assert_eq!(e.field(), Some("seeds"), "{e}");
    let e = Evaluation::from_scenario_text(&short_base(), &["cable.no_such_field".to_string()])
        .unwrap_err();
    assert_eq!(e.field(), Some("cable.no_such_field"), "{e}");
}

/// The short base in turbulent wind (its own realisation: seed 7), the wind given by speed
/// and azimuth (the form the evaluated path sets).
fn turbulent_base() -> String {
    let base = short_base().replace(
        "wind = { vector_mps = [20.0, 0.0, 20.0] }",
        "wind = { speed_mps = 20.0, azimuth_deg = 30.0, turbulence = { model = \"von_karman\", \
         sigma_mps = [4.0, 2.0, 3.0], length_scale_m = 50.0, seed = 7 } }",
    );
    assert!(
        base.contains("von_karman"),
        "the paper example's wind line moved"
    );
    base
}

#[test]
fn without_seeds_a_row_keeps_the_scenarios_turbulence_and_is_that_scenarios_run() {
    use cablesweep::sweep::run::evaluate::{metric_columns, metric_index, MetricColumn};
    let base = turbulent_base();
    let paths = vec![PATHS[1].to_string()];
    let evaluation = Evaluation::from_scenario_text(&base, &paths).unwrap();
    let cancel = AtomicBool::new(false);
    // Two rows at the base's own azimuth (30°).
    let tension = |seeds: Option<&[u64]>| {
        let rows = evaluate(
            &evaluation,
            &CpuBackend::default(),
            &[30.0, 30.0],
            seeds,
            Some(1),
            &cancel,
        )
        .unwrap()
        .expect("not cancelled");
        match &metric_columns(&rows, &[metric_index("max_tension_n").unwrap()])[0] {
            MetricColumn::Numbers(v) => v.clone(),
            MetricColumn::Texts(_) => panic!("max_tension_n is a number"),
        }
    };
    // The oracle: the base scenario itself, run directly (no sweep machinery).
    let scenario = cablesweep::Scenario::from_toml_str(&base).unwrap();
    let direct = cablesweep::run_scenario(&scenario, &cablesweep::RunOptions::default()).unwrap();
    assert_eq!(direct.summary.status.name(), "ok");
    // Without seeds both rows are the scenario's own realisation (seed 7): its run, bit for bit.
    let kept = tension(None);
    assert_eq!(kept[0].to_bits(), direct.summary.max_tension_n.to_bits());
    assert_eq!(kept[1].to_bits(), direct.summary.max_tension_n.to_bits());
    // With a sweep's seeds each row draws its own realisation: two seeds, two peaks, and
    // neither is the scenario's seed-7 one.
    let drawn = tension(Some(&[1, 2]));
    assert_ne!(drawn[0].to_bits(), drawn[1].to_bits());
    assert!(drawn.iter().all(|t| t.to_bits() != kept[0].to_bits()));
}
