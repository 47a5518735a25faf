//! The analytic base (`[base] kind = "analytic"`): rows carry the closed-form value `y` of
//! their sampled parameters, through the ordinary sweep machinery.

use cablesweep::sweep::backend::analytic::AnalyticBackend;
use cablesweep::sweep::{run_sweep, SweepOptions, SweepSpec};
use std::path::Path;

fn spec(text: &str) -> Result<SweepSpec, cablesweep::sweep::SweepError> {
    SweepSpec::from_toml_str(text, Path::new("."))
}

const ISHIGAMI: &str = r#"
design = "monte-carlo"
samples = 4000
seed = 11
[base]
kind = "analytic"
function = "ishigami"
[[parameter]]
path = "x1"
distribution = "uniform"
min = -3.141592653589793
max = 3.141592653589793
[[parameter]]
path = "x2"
distribution = "uniform"
min = -3.141592653589793
max = 3.141592653589793
[[parameter]]
path = "x3"
distribution = "uniform"
min = -3.141592653589793
max = 3.141592653589793
"#;

fn options(out: &Path) -> SweepOptions {
    let mut o = SweepOptions::new(out);
    o.threads = Some(2);
    o
}

/// (x1, x2, x3, y) of every row.
fn rows(dir: &Path) -> Vec<[f64; 4]> {
    let mut r = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    let col = |n: &str| h.iter().position(|c| c == n).unwrap();
    let idx = [col("x1"), col("x2"), col("x3"), col("y")];
    r.records()
        .map(|rec| {
            let rec = rec.unwrap();
            idx.map(|i| rec[i].parse::<f64>().unwrap())
        })
        .collect()
}

#[test]
fn ishigami_rows_carry_the_function_value_and_its_mean() {
    let dir = tempfile::tempdir().unwrap();
    let s = spec(ISHIGAMI).unwrap();
    let out = run_sweep(&s, &AnalyticBackend, &options(dir.path())).unwrap();
    assert_eq!(out.manifest.backend, "analytic");
    assert_eq!(out.manifest.ok, 4000);
    let rows = rows(dir.path());
    assert_eq!(rows.len(), 4000);
    for [x1, x2, x3, y] in &rows {
        // The closed form, written out here independently of the backend.
        let want = x1.sin() + 7.0 * x2.sin() * x2.sin() + 0.1 * x3.powi(4) * x1.sin();
        // y round-trips through the CSV exactly; the 1e-12 allows a different but
        // equivalent order of the floating-point operations.
        assert!((y - want).abs() < 1e-12, "y = {y}, want {want}");
    }
    // E[Y] = a/2 = 3.5 and Var Y = a²/8 + bπ⁴/5 + b²π⁸/18 + 1/2 = 13.8446 (Ishigami & Homma):
    // the mean of 4000 independent draws is within 4 standard errors (√(13.84/4000) = 0.059).
    let n = rows.len() as f64;
    let mean = rows.iter().map(|r| r[3]).sum::<f64>() / n;
    let var = rows.iter().map(|r| (r[3] - mean).powi(2)).sum::<f64>() / (n - 1.0);
    assert!(
        (mean - 3.5).abs() < 4.0 * (13.8446f64 / n).sqrt(),
        "mean {mean}"
    );
    // The sample variance of 4000 draws: its relative standard error is about
    // √((κ − 1)/n) with the kurtosis κ of Y below 4, so 10 % is over 3 standard errors.
    assert!((var / 13.8446 - 1.0).abs() < 0.10, "variance {var}");
}

#[test]
fn linear_limit_state_with_named_coefficients() {
    let text = r#"
samples = 50
[base]
kind = "analytic"
function = "linear"
beta = 3.0
coefficients = { u1 = 3.0, u2 = 4.0 }
[[parameter]]
path = "u1"
distribution = "normal"
mean = 0.0
std = 1.0
[[parameter]]
path = "u2"
distribution = "fixed"
value = 2.0
"#;
    let dir = tempfile::tempdir().unwrap();
    let s = spec(text).unwrap();
    run_sweep(&s, &AnalyticBackend, &options(dir.path())).unwrap();
    let mut r = csv::Reader::from_path(dir.path().join("results.csv")).unwrap();
    let h = r.headers().unwrap().clone();
    assert_eq!(
        h.iter().collect::<Vec<_>>(),
        ["sample", "seed", "u1", "u2", "status", "reason", "y"]
    );
    for rec in r.records() {
        let rec = rec.unwrap();
        let u1: f64 = rec[2].parse().unwrap();
        let y: f64 = rec[6].parse().unwrap();
        // ‖a‖ = 5: y = 3 − (3 u1 + 4·2)/5, to rounding.
        assert!((y - (3.0 - (3.0 * u1 + 8.0) / 5.0)).abs() < 1e-12);
    }
}

#[test]
fn bad_analytic_bases_name_the_field() {
    let field = |text: &str| spec(text).unwrap_err().field().unwrap().to_string();
    let with_base = |base: &str, params: &str| format!("samples = 4\n[base]\n{base}\n{params}");
    let x = |name: &str| {
        format!("[[parameter]]\npath = \"{name}\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n")
    };
    let all = format!("{}{}{}", x("x1"), x("x2"), x("x3"));
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"rosen\"",
            &all
        )),
        "base.function"
    );
    assert_eq!(
        field(&with_base("kind = \"analytic\"", &all)),
        "base.function"
    );
    assert_eq!(field(&with_base("kind = \"formula\"", &all)), "base.kind");
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"ishigami\"\nc = 1",
            &all
        )),
        "base.c"
    );
    // A variable without its parameter, and a parameter that is no variable.
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"ishigami\"",
            &format!("{}{}", x("x1"), x("x2"))
        )),
        "parameter"
    );
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"ishigami\"",
            &format!("{all}{}", x("x4"))
        )),
        "parameter.3.path"
    );
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"linear\"\ncoefficients = { u = 1.0 }",
            &x("u")
        )),
        "base.beta"
    );
    assert_eq!(
        field(&with_base(
            "kind = \"analytic\"\nfunction = \"linear\"\nbeta = 1\ncoefficients = { u = 0.0 }",
            &x("u")
        )),
        "base.coefficients"
    );
}
