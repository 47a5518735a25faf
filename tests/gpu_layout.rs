//! One definition of the data shared with the WGSL (issue 8 item 1), checked without an
//! adapter: every kernel this crate builds is composed for both precisions and parsed with
//! naga (the version wgpu uses), and
//! - every constant of `definitions::SHARED_CONSTANTS` (taken from the Rust items of the same name)
//!   has the Rust value in every kernel that declares it, and each is declared somewhere;
//! - every WGSL constant whose name has a shared prefix (`SR_`, `SU_`, `FAIL_`, …) is in that
//!   table (a constant added to the WGSL alone fails);
//! - every struct of `definitions::shared_structs` (from `offset_of!` on the `#[repr(C)]` Rust
//!   structs) has in WGSL the same size and the same members at the same offsets and sizes;
//! - every struct the kernels bind as a uniform or storage buffer is one of them.
//!
//! Integers are compared exactly; `Real` constants exactly after rounding to the kernel
//! precision (the WGSL literal is the Rust value's decimal, which rounds to the same float).

use std::collections::{BTreeMap, BTreeSet};

use cablesweep::backend::gpu::definitions::{
    shared_structs, SharedMember, SharedStruct, SHARED_CONSTANTS, SHARED_PREFIXES,
};
use cablesweep::backend::gpu::shader::{compose, ALL_KERNELS};
use cablesweep::backend::gpu::Precision;

fn modules(precision: Precision) -> Vec<(&'static str, naga::Module)> {
    ALL_KERNELS
        .iter()
        .map(|kernel| {
            let label = kernel.name;
            let src = compose(kernel, precision)
                .unwrap_or_else(|e| panic!("{label} ({precision:?}): {e}"));
            let module = naga::front::wgsl::parse_str(&src)
                .unwrap_or_else(|e| panic!("{label} ({precision:?}): {}", e.emit_to_string(&src)));
            (label, module)
        })
        .collect()
}

/// A constant's value as f64 (integers exactly), None for other expressions.
fn constant_value(module: &naga::Module, c: &naga::Constant) -> Option<f64> {
    match module.global_expressions[c.init] {
        naga::Expression::Literal(lit) => match lit {
            naga::Literal::U32(v) => Some(v as f64),
            naga::Literal::I32(v) => Some(v as f64),
            naga::Literal::F32(v) => Some(v as f64),
            naga::Literal::F64(v) => Some(v),
            naga::Literal::AbstractInt(v) => Some(v as f64),
            naga::Literal::AbstractFloat(v) => Some(v),
            _ => None,
        },
        _ => None,
    }
}

fn is_shared_name(name: &str) -> bool {
    SHARED_PREFIXES.iter().any(|p| name.starts_with(p))
}

fn check_constants(precision: Precision, modules: &[(&str, naga::Module)]) -> Vec<String> {
    let table: BTreeMap<&str, _> = SHARED_CONSTANTS.iter().map(|c| (c.name, c)).collect();
    assert_eq!(table.len(), SHARED_CONSTANTS.len(), "a name listed twice");
    let mut errors = Vec::new();
    let mut seen = BTreeSet::new();
    for (label, module) in modules {
        for (_, c) in module.constants.iter() {
            let Some(name) = c.name.as_deref() else {
                continue;
            };
            let Some(rust) = table.get(name) else {
                if is_shared_name(name) {
                    errors.push(format!(
                        "{label} ({precision:?}): WGSL constant {name} has a shared prefix but no Rust definition in definitions::SHARED_CONSTANTS"
                    ));
                }
                continue;
            };
            seen.insert(name.to_string());
            let Some(wgsl) = constant_value(module, c) else {
                errors.push(format!("{label}: {name} is not a literal"));
                continue;
            };
            let expected = match (rust.real, precision) {
                (true, Precision::F32) => rust.value as f32 as f64,
                _ => rust.value,
            };
            if wgsl != expected {
                errors.push(format!(
                    "{label} ({precision:?}): {name} = {wgsl} in WGSL, {expected} in Rust"
                ));
            }
        }
    }
    for c in SHARED_CONSTANTS {
        if !seen.contains(c.name) {
            errors.push(format!(
                "{} ({precision:?}): in definitions::SHARED_CONSTANTS but in no kernel",
                c.name
            ));
        }
    }
    errors
}

/// The WGSL struct `name` of `module` as (size, members), None if absent.
fn wgsl_struct(module: &naga::Module, name: &str) -> Option<(usize, Vec<SharedMember>)> {
    let ctx = module.to_ctx();
    module.types.iter().find_map(|(_, ty)| {
        if ty.name.as_deref() != Some(name) {
            return None;
        }
        let naga::TypeInner::Struct { members, span } = &ty.inner else {
            return None;
        };
        let members = members
            .iter()
            .map(|m| SharedMember {
                name: m.name.clone().unwrap_or_default(),
                offset: m.offset as usize,
                size: module.types[m.ty].inner.size(ctx) as usize,
            })
            .collect();
        Some((*span as usize, members))
    })
}

/// The struct types bound as uniform or storage buffers (directly or as array elements).
fn bound_structs(module: &naga::Module) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for (_, g) in module.global_variables.iter() {
        if !matches!(
            g.space,
            naga::AddressSpace::Uniform | naga::AddressSpace::Storage { .. }
        ) {
            continue;
        }
        let mut ty = &module.types[g.ty];
        if let naga::TypeInner::Array { base, .. } = ty.inner {
            ty = &module.types[base];
        }
        if let (naga::TypeInner::Struct { .. }, Some(name)) = (&ty.inner, &ty.name) {
            out.insert(name.clone());
        }
    }
    out
}

fn check_structs(
    precision: Precision,
    rust: &[SharedStruct],
    modules: &[(&str, naga::Module)],
) -> Vec<String> {
    let mut errors = Vec::new();
    let mut seen = BTreeSet::new();
    let known: BTreeSet<&str> = rust.iter().map(|s| s.name).collect();
    for (label, module) in modules {
        for s in rust {
            let Some((size, members)) = wgsl_struct(module, s.name) else {
                continue;
            };
            seen.insert(s.name);
            if size != s.size {
                errors.push(format!(
                    "{label} ({precision:?}): struct {} is {size} bytes in WGSL, {} in Rust",
                    s.name, s.size
                ));
            }
            if members != s.members {
                let w: Vec<_> = members
                    .iter()
                    .map(|m| (&m.name, m.offset, m.size))
                    .collect();
                let r: Vec<_> = s
                    .members
                    .iter()
                    .map(|m| (&m.name, m.offset, m.size))
                    .collect();
                errors.push(format!(
                    "{label} ({precision:?}): struct {} members (name, offset, size) differ:\n  WGSL {w:?}\n  Rust {r:?}",
                    s.name
                ));
            }
        }
        for name in bound_structs(module) {
            if !known.contains(name.as_str()) {
                errors.push(format!(
                    "{label} ({precision:?}): buffer struct {name} has no Rust twin in definitions::shared_structs"
                ));
            }
        }
    }
    for s in rust {
        if !seen.contains(s.name) {
            errors.push(format!("struct {}: in no kernel", s.name));
        }
    }
    errors
}

#[test]
fn shared_constants_match_their_rust_definitions() {
    let mut errors = check_constants(Precision::F32, &modules(Precision::F32));
    errors.extend(check_constants(Precision::F64, &modules(Precision::F64)));
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

#[test]
fn shared_structs_match_their_rust_layouts() {
    let mut errors = check_structs(
        Precision::F32,
        &shared_structs::<f32>(),
        &modules(Precision::F32),
    );
    errors.extend(check_structs(
        Precision::F64,
        &shared_structs::<f64>(),
        &modules(Precision::F64),
    ));
    assert!(errors.is_empty(), "{}", errors.join("\n"));
}

/// The checks above can fail: the same two checkers, handed a WGSL module with one shared
/// constant changed, one unknown shared constant, one struct member renamed and one buffer
/// struct that Rust does not know, report each of them (issue 19 item 7: the test called its
/// own copy of the check before).
#[test]
fn a_changed_constant_or_member_is_caught() {
    let src = "
        const SR_T: u32 = 4242u;
        const SR_NOT_IN_RUST: u32 = 99u;
        struct Dims { max_links: u32, n_deployments_renamed: u32, pad0: u32, pad1: u32, }
        struct Stranger { a: u32, }
        @group(0) @binding(0) var<uniform> dims: Dims;
        @group(0) @binding(1) var<storage, read_write> stranger: array<Stranger>;
        @compute @workgroup_size(1) fn main() { _ = dims.max_links; _ = SR_T; stranger[0].a = 1u; }
    ";
    let module = naga::front::wgsl::parse_str(src).expect("parses");
    let crafted = [("crafted", module)];
    let sr_t = SHARED_CONSTANTS
        .iter()
        .find(|c| c.name == "SR_T")
        .expect("SR_T is a shared constant");
    assert_ne!(
        sr_t.value, 4242.0,
        "the crafted value must differ from Rust's"
    );

    let constants = check_constants(Precision::F64, &crafted);
    let has = |errors: &[String], needle: &str| errors.iter().any(|e| e.contains(needle));
    assert!(
        has(&constants, "SR_T = 4242 in WGSL"),
        "changed constant not reported: {constants:#?}"
    );
    assert!(
        has(
            &constants,
            "SR_NOT_IN_RUST has a shared prefix but no Rust definition"
        ),
        "unknown shared constant not reported: {constants:#?}"
    );
    // every other shared constant is declared by no kernel of this one-module set
    assert!(has(&constants, "but in no kernel"), "{constants:#?}");

    let structs = check_structs(Precision::F64, &shared_structs::<f64>(), &crafted);
    assert!(
        has(&structs, "struct Dims members (name, offset, size) differ"),
        "renamed member not reported: {structs:#?}"
    );
    assert!(
        has(&structs, "buffer struct Stranger has no Rust twin"),
        "unknown buffer struct not reported: {structs:#?}"
    );
}
