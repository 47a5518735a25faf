//! Every kernel, composed for f32 and for f64, parses and validates with naga (no adapter
//! needed): a WGSL syntax or type error, or a preprocessing error, fails `cargo test` on any
//! machine. The composed sources are also dumped and re-validated from the files, so that what
//! a reader opens is what runs.

use cablesweep::backend::gpu::shader::{
    compose, compose_from, dump_all, validate, Kernel, ALL_KERNELS, DYNAMICS_KERNEL,
    SIMULATE_KERNEL,
};
use cablesweep::backend::gpu::Precision;

#[test]
fn every_kernel_validates_in_both_precisions() {
    let mut failures = vec![];
    for kernel in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let src = match compose(kernel, precision) {
                Ok(s) => s,
                Err(e) => {
                    failures.push(e.to_string());
                    continue;
                }
            };
            match validate(kernel.name, &src, precision) {
                Ok(module) => {
                    assert!(
                        module.entry_points.iter().any(|e| e.name == kernel.entry),
                        "{} ({precision:?}) has no entry point `{}`",
                        kernel.name,
                        kernel.entry
                    );
                }
                Err(e) => failures.push(e.to_string()),
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn f64_build_has_no_f32_left() {
    for kernel in ALL_KERNELS {
        let name = kernel.name;
        let src = compose(kernel, Precision::F64).unwrap();
        assert!(src.contains("alias Real = f64;"), "{name}");
        assert!(!src.contains("alias Real = f32;"), "{name}");
        // stages are written over Real: an explicit f32 would silently lose precision
        for (i, line) in src.lines().enumerate() {
            let code = line.split("//").next().unwrap();
            assert!(
                !code.contains("f32"),
                "{name}: line {} mentions f32: {line}",
                i + 1
            );
            assert!(
                !line.trim_start().starts_with('#'),
                "{name}: line {} is a directive left in: {line}",
                i + 1
            );
        }
    }
}

/// The simulate kernel's dynamics reads y on the integrator's banks and notes the link
/// tensions; the state-derivative kernel's does neither (one file, two compositions).
#[test]
fn simulate_composes_dynamics_with_its_banks() {
    let sim = compose(SIMULATE_KERNEL, Precision::F64).unwrap();
    let dyn_ = compose(DYNAMICS_KERNEL, Precision::F64).unwrap();
    for needle in [
        "return y_in[soa(y_bank + slot, d)];",
        "dy_out[soa(dy_bank + slot, d)] = v;",
        "sim_note_link_tension(d, k + 1u, t_next);",
        "var<storage, read_write> deployments",
    ] {
        assert!(sim.contains(needle), "simulate lacks {needle}");
        assert_eq!(dyn_.matches(needle).count(), 0, "dynamics has {needle}");
    }
    // each file once, however often it is imported
    assert_eq!(sim.matches("// ---- shaders/dynamics.wgsl ----").count(), 1);
    assert_eq!(sim.matches("// ---- shaders/prelude.wgsl ----").count(), 1);
}

/// `dump_all` writes what `compose` returns, and the written files validate as they are.
#[test]
fn dumped_kernels_are_what_runs() {
    let dir = tempfile::tempdir().unwrap();
    let files = dump_all(dir.path()).unwrap();
    assert_eq!(files.len(), 2 * ALL_KERNELS.len());
    for kernel in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let path = cablesweep::backend::gpu::shader::dump_path(dir.path(), kernel, precision);
            let text = std::fs::read_to_string(&path).unwrap();
            assert_eq!(
                text,
                compose(kernel, precision).unwrap(),
                "{}",
                path.display()
            );
            validate(kernel.name, &text, precision).unwrap();
        }
    }
}

/// The WGSL structs of `trajectory.wgsl` have the sizes of their `#[repr(C)]` mirrors in
/// `layout.rs`, in both precisions (naga's layouter gives the WGSL storage size).
#[test]
fn wgsl_struct_sizes_match_the_rust_layouts() {
    use cablesweep::backend::gpu::layout::{PathCoeffs, ProfileCoeffs, SplineCoeffs, TrackCoeffs};
    use cablesweep::backend::gpu::shader::TRAJECTORY_KERNEL;
    use std::mem::size_of;
    for precision in [Precision::F32, Precision::F64] {
        let module = validate(
            "trajectory",
            &compose(TRAJECTORY_KERNEL, precision).unwrap(),
            precision,
        )
        .unwrap();
        let span = |name: &str| -> usize {
            module
                .types
                .iter()
                .find_map(|(_, t)| match (&t.name, &t.inner) {
                    (Some(n), naga::TypeInner::Struct { span, .. }) if n == name => {
                        Some(*span as usize)
                    }
                    _ => None,
                })
                .unwrap_or_else(|| panic!("no struct {name}"))
        };
        let rust = match precision {
            Precision::F32 => [
                size_of::<ProfileCoeffs<f32>>(),
                size_of::<SplineCoeffs<f32>>(),
                size_of::<PathCoeffs<f32>>(),
                size_of::<TrackCoeffs<f32>>(),
            ],
            Precision::F64 => [
                size_of::<ProfileCoeffs<f64>>(),
                size_of::<SplineCoeffs<f64>>(),
                size_of::<PathCoeffs<f64>>(),
                size_of::<TrackCoeffs<f64>>(),
            ],
        };
        for (name, size) in ["ProfileCoeffs", "SplineCoeffs", "PathCoeffs", "TrackCoeffs"]
            .iter()
            .zip(rust)
        {
            assert_eq!(span(name), size, "{name} ({precision:?})");
        }
    }
}

/// The validator catches what the f64 build would get wrong: a bare literal bound by `let`
/// stays f32 and no longer combines with a Real.
#[test]
fn a_precision_mismatch_fails_validation() {
    let src = "#ifdef F64\nalias Real = f64;\n#else\nalias Real = f32;\n#endif\nfn f(x: Real) -> Real {\n    let h = 0.5;\n    return h * x;\n}\n";
    let files = |name: &str| (name == "t").then_some(src);
    let kernel = Kernel {
        name: "t",
        root: "t",
        defines: &[],
        entry: "main",
    };
    let f32_src = compose_from(&kernel, Precision::F32, &files).unwrap();
    assert!(validate("ok", &f32_src, Precision::F32).is_ok());
    let f64_src = compose_from(&kernel, Precision::F64, &files).unwrap();
    let err = validate("bad", &f64_src, Precision::F64).unwrap_err();
    eprintln!("{err}");
}
