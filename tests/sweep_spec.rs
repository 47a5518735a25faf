//! Bad sweep files give an error naming the field (the CLI maps it to exit code 2).

mod sweep_common;
use cablesweep::sweep::SweepSpec;
use std::path::Path;
use sweep_common::*;

fn field_of(head: &str, params: &str) -> String {
    let text = sweep_text(head, params);
    match SweepSpec::from_toml_str(&text, Path::new(".")) {
        Ok(_) => panic!("accepted a bad sweep:\n{head}\n{params}"),
        Err(e) => {
            assert_eq!(e.exit_code(), 2, "{e}");
            let msg = e.to_string();
            let field = e.field().unwrap().to_string();
            assert!(msg.contains(&field), "{msg}");
            field
        }
    }
}

const UNIFORM: &str = "[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n";

#[test]
fn unknown_parameter_path() {
    let p = "[[parameter]]\npath = \"environment.wind.speeed_mps\"\ndistribution = \"uniform\"\nmin = 0\nmax = 1\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.path");
    let p = "[[parameter]]\npath = \"platform_c.no_such_field\"\ngrid = [1, 2]\n";
    assert_eq!(field_of("design = \"grid\"", p), "parameter.0.path");
    let p = "[[parameter]]\npath = \"platform_p.track.y_terms.7.amplitude_m\"\ndistribution = \"fixed\"\nvalue = 1.0\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.path");
    // A value of the wrong type for the field: the value's fault, not the path's (issue 22).
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ndistribution = \"fixed\"\nvalue = \"long\"\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.value");
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ngrid = [\"short\", \"long\"]\n";
    assert_eq!(field_of("design = \"grid\"", p), "parameter.0.grid");
}

#[test]
fn empty_ranges() {
    let p = "[[parameter]]\npath = \"environment.wind.speed_mps\"\ndistribution = \"uniform\"\nmin = 5\nmax = 5\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.max");
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ngrid = []\n";
    assert_eq!(field_of("design = \"grid\"", p), "parameter.0.grid");
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ngrid = { start = 10, stop = 1, step = 1 }\n";
    assert_eq!(field_of("design = \"grid\"", p), "parameter.0.grid.stop");
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ndistribution = \"choice\"\nvalues = []\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.values");
}

#[test]
fn bad_sample_counts() {
    assert_eq!(field_of("samples = -5", UNIFORM), "samples");
    assert_eq!(field_of("samples = 0", UNIFORM), "samples");
    assert_eq!(field_of("", UNIFORM), "samples");
    assert_eq!(field_of("samples = 2.5", UNIFORM), "samples");
    let grid = "[[parameter]]\npath = \"platform_c.container_m\"\ngrid = [1, 2]\n";
    assert_eq!(field_of("design = \"grid\"\nsamples = 3", grid), "samples");
    assert_eq!(
        field_of("design = \"grid\"\nreplicates = -1", grid),
        "replicates"
    );
}

#[test]
fn invalid_distribution_parameters() {
    let d = |body: &str| format!("[[parameter]]\npath = \"environment.wind.speed_mps\"\n{body}\n");
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"normal\"\nmean = 1\nstd = -1")
        ),
        "parameter.0.std"
    );
    assert_eq!(
        field_of("samples = 3", &d("distribution = \"normal\"\nmean = 1")),
        "parameter.0.std"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"lognormal\"\nmu = 1\nsigma = 0")
        ),
        "parameter.0.sigma"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"weibull\"\nscale = 3\nshape = 0")
        ),
        "parameter.0.shape"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"weibull\"\nscale = -3\nshape = 2")
        ),
        "parameter.0.scale"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"choice\"\nvalues = [1, 2]\nweights = [1]")
        ),
        "parameter.0.weights"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"choice\"\nvalues = [1, 2]\nweights = [1, -2]")
        ),
        "parameter.0.weights.1"
    );
    assert_eq!(
        field_of("samples = 3", &d("distribution = \"gamma\"\nk = 2")),
        "parameter.0.distribution"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"uniform\"\nmin = 0\nmax = 1\nstd = 3")
        ),
        "parameter.0.std"
    );
    assert_eq!(
        field_of(
            "samples = 3",
            &d("distribution = \"uniform\"\nmin = 0\nmax = \"x\"")
        ),
        "parameter.0.max"
    );
}

#[test]
fn other_mistakes_name_their_field() {
    assert_eq!(
        field_of("samples = 3\ndesign = \"random\"", UNIFORM),
        "design"
    );
    assert_eq!(field_of("samples = 3\nsamplez = 3", UNIFORM), "samplez");
    assert_eq!(
        field_of("samples = 3\n[reliability]\nconfidence = 1.5", UNIFORM),
        "reliability.confidence"
    );
    let p = "[[parameter]]\npath = \"platform_c.container_m\"\ngrid = [1, 2]\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.grid");
    let p = "[[parameter]]\npath = \"platform_p.release_rate_mps\"\ndistribution = \"normal\"\nmean = 0\nstd = 1\nmode = \"add\"\n";
    assert_eq!(field_of("samples = 3", p), "parameter.0.mode");
    let twice = format!("{UNIFORM}{UNIFORM}");
    assert_eq!(field_of("samples = 3", &twice), "parameter.1.path");
    let bad_base = SweepSpec::from_toml_str(
        "samples = 2\n[base]\npath = \"/no/such/file.toml\"\n",
        Path::new("."),
    )
    .unwrap_err();
    assert_eq!(bad_base.field(), Some("base.path"));
}

#[test]
fn the_shipped_sweep_files_parse() {
    for f in [
        "scenarios/container-vs-tension.sweep.toml",
        "scenarios/reliability.sweep.toml",
    ] {
        let spec = SweepSpec::from_file(Path::new(f)).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(spec.samples > 0);
    }
}

/// Through the binary (exit code 2).
#[test]
fn bad_sweep_file_exits_with_code_2() {
    let bin = env!("CARGO_BIN_EXE_cablesweep");
    let help = std::process::Command::new(bin)
        .args(["sweep", "--help"])
        .output()
        .unwrap();
    // `sweep` is wired: a help text without --resume is a regression, not a skip
    assert!(
        String::from_utf8_lossy(&help.stdout).contains("--resume"),
        "`cablesweep sweep --help` lacks --resume: {}",
        String::from_utf8_lossy(&help.stdout)
    );
    let tmp = tempfile::tempdir().unwrap();
    let f = tmp.path().join("bad.sweep.toml");
    std::fs::write(&f, sweep_text("samples = -3", UNIFORM)).unwrap();
    let out = std::process::Command::new(bin)
        .arg("sweep")
        .arg(&f)
        .arg("--out")
        .arg(tmp.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("samples"));
}
