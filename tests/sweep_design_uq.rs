//! Design under uncertainty (issue 12, item 4): per design case, the container needed at
//! quantiles of the random inputs and the smallest container with P(empties) ≤ P, on the fake
//! backend of `sweep_common`, whose needed payout 5 + 2·wind + 10/T̄ makes every quantile
//! analytic when the wind speed is uniform.

mod sweep_common;
use cablesweep::sweep::design::quantile::{case_tables, check_args};
use cablesweep::sweep::design::{run_design, DesignOptions};
use cablesweep::sweep::SweepSpec;
use std::path::Path;
use std::process::Command;
use sweep_common::*;

const WIND_MAX_MPS: f64 = 20.0;

fn spec(replicates: u64) -> SweepSpec {
    let text = sweep_text(
        &format!("design = \"grid\"\nreplicates = {replicates}\nseed = 5"),
        &format!(
            "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = [2.0, 5.0]\n\n\
             [[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0.0\nmax = {WIND_MAX_MPS:?}\n"
        ),
    );
    SweepSpec::from_toml_str(&text, Path::new(".")).unwrap()
}

/// The needed container's q-quantile: 5 + 2·(20 q) + 10/T̄ (the fake's payout, wind uniform).
fn truth(q: f64, tbar: f64) -> f64 {
    5.0 + 2.0 * WIND_MAX_MPS * q + 10.0 / tbar
}

#[test]
fn quantiles_and_p_empty_match_the_analytic_case() {
    let spec = spec(800);
    let tmp = tempfile::tempdir().unwrap();
    let mut o = DesignOptions::new(tmp.path());
    o.resolution_m = 0.01;
    run_design(&spec, &FakeBackend::new(), &o).unwrap();
    let quantiles = [0.5, 0.9, 0.99];
    // At 99.9 % the six interval checks below all hold with probability ≥ 99.4 % for any seed
    // (0.99 needs n ≥ 691 there: 0.99ⁿ ≤ 0.0005).
    let conf = 0.999;
    let tables = case_tables(
        &spec,
        &tmp.path().join("design.csv"),
        &quantiles,
        Some(0.05),
        conf,
    )
    .unwrap();
    assert_eq!(tables.len(), 2);
    for t in &tables {
        assert_eq!(t.replicates, 800);
        let tbar = t.tension_limit_n;
        assert_eq!(t.axes[0].0, "platform_c.tension_limit_n");
        for q in &t.quantiles {
            let want = truth(q.quantile, tbar);
            let (lo, hi) = (q.low_m.unwrap(), q.high_m.unwrap());
            // The true quantile lies in the order-statistic interval (the search's
            // answer is on a 0.01 m grid, at most one step above the fake's payout).
            assert!(
                lo - 0.011 <= want && want <= hi + 0.011,
                "T̄ {tbar} q {}: {want} not in [{lo}, {hi}]",
                q.quantile
            );
            assert!(lo <= q.container_m && q.container_m <= hi);
        }
        // The container whose emptying probability is ≤ 5 % at 99.9 % confidence: its true
        // exceedance probability 1 − (c − 5 − 10/T̄)/40 is ≤ 5 %, and not vanishingly small
        // (800 replicates allow ~2.5 % exceedances below a 5 % upper bound at 99.9 %).
        let (p, c, u) = t.p_empty.unwrap();
        let c = c.unwrap();
        let exceed = 1.0 - (c - 5.0 - 10.0 / tbar) / (2.0 * WIND_MAX_MPS);
        assert!(
            exceed <= p && exceed > 0.002,
            "T̄ {tbar}: c {c}, true P {exceed}"
        );
        assert!(u.unwrap() <= p);
    }
}

#[test]
fn too_few_replicates_give_no_interval() {
    let spec = spec(20);
    let tmp = tempfile::tempdir().unwrap();
    run_design(&spec, &FakeBackend::new(), &DesignOptions::new(tmp.path())).unwrap();
    let tables = case_tables(
        &spec,
        &tmp.path().join("design.csv"),
        &[0.99],
        Some(0.01),
        0.95,
    )
    .unwrap();
    // 20 draws cannot bound the 0.99 quantile, nor show P ≤ 1 % (1 − 0.05^(1/20) = 0.139).
    assert!(tables[0].quantiles[0].low_m.is_none());
    assert_eq!(tables[0].p_empty.unwrap().1, None);
}

#[test]
fn bad_uq_arguments_exit_2_and_write_nothing() {
    let s = spec(10);
    assert_eq!(
        check_args(&s, &[1.5], None, false).unwrap_err().field(),
        Some("--quantiles")
    );
    assert_eq!(
        check_args(&s, &[], Some(0.0), false).unwrap_err().field(),
        Some("--max-p-empty")
    );
    assert_eq!(
        check_args(&s, &[0.5], None, true).unwrap_err().field(),
        Some("--quantiles")
    );
    // A subset sweep is no set of design cases (with or without the UQ arguments).
    let subset = SweepSpec::from_toml_str(
        &sweep_text(
            "design = \"subset\"\n[subset]\nmetric = \"max_tension_n\"\nthreshold = 9.0\nsamples_per_level = 10",
            "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ndistribution = \"normal\"\nmean = 4.0\nstd = 0.4\n",
        ),
        Path::new("."),
    )
    .unwrap();
    assert_eq!(
        check_args(&subset, &[], None, false).unwrap_err().field(),
        Some("design")
    );
    let tmp = tempfile::tempdir().unwrap();
    let path = tmp.path().join("s.toml");
    std::fs::write(
        &path,
        sweep_text(
            "design = \"grid\"",
            "[[parameter]]\npath = \"platform_c.tension_limit_n\"\ngrid = [2.0, 5.0]\n",
        ),
    )
    .unwrap();
    for args in [
        vec!["--quantiles", "0.5,1.2"],
        vec!["--max-p-empty", "2"],
        vec!["--quantiles", "0.5"],
    ] {
        let out = tmp.path().join("o");
        let o = Command::new(env!("CARGO_BIN_EXE_cablesweep"))
            .args([
                "design",
                path.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
            .args(["--backend", "cpu", "--quiet"])
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(&format!("`{}`", args[0])), "{args:?}: {err}");
        assert!(!out.exists(), "{args:?} wrote {}", out.display());
    }
}
