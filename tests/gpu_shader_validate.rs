//! Every kernel, composed for f32 and for f64, parses and validates with naga (no adapter
//! needed): a WGSL syntax or type error fails `cargo test` on any machine.

use cablesweep::backend::gpu::shader::{compose, validate, Precision, ALL_KERNELS};

#[test]
fn every_kernel_validates_in_both_precisions() {
    let mut failures = vec![];
    for &(name, stages, entry) in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let src = compose(stages, precision);
            match validate(name, &src, precision) {
                Ok(module) => {
                    assert!(
                        module.entry_points.iter().any(|e| e.name == entry),
                        "{name} ({precision:?}) has no entry point `{entry}`"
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
    for &(name, stages, _) in ALL_KERNELS {
        let src = compose(stages, Precision::F64);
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
            &compose(TRAJECTORY_KERNEL, precision),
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
    use cablesweep::backend::gpu::shader::specialise;
    let src =
        "alias Real = f32;\nfn f(x: Real) -> Real {\n    let h = 0.5;\n    return h * x;\n}\n";
    assert!(validate("ok", &specialise(src, Precision::F32), Precision::F32).is_ok());
    let err = validate("bad", &specialise(src, Precision::F64), Precision::F64).unwrap_err();
    eprintln!("{err}");
}
