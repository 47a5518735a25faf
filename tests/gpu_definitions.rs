//! Issue 19: no constant, code or struct is written by hand in both Rust and WGSL. The shared
//! ones are generated from Rust into the composed kernels (`definitions::generated_codes`); this
//! test lists every one that a hand-written `.wgsl` file (`shader::SOURCES`) declares anyway:
//!
//! - a `const` whose name a Rust `const` in `src/` also has, or that has a shared prefix
//!   (`definitions::SHARED_PREFIXES`) or the phase codes' `P_`;
//! - a `struct` that crosses the boundary: the type (or array element type) of a binding of
//!   any kernel, a struct one of those holds, or one named like a struct of the GPU backend's
//!   host side (`src/backend/gpu/`).
//!
//! No adapter is needed: the kernels are composed and parsed with naga.

use std::collections::BTreeSet;
use std::path::Path;

use cablesweep::backend::gpu::definitions::{generated_codes, SHARED_PREFIXES};
use cablesweep::backend::gpu::shader::{compose, validate, ALL_KERNELS, SOURCES};
use cablesweep::backend::gpu::Precision;

/// The names after `keyword ` at the start of a line (after indentation) of `src`.
fn declared(src: &str, keyword: &str) -> Vec<String> {
    src.lines()
        .filter_map(|l| l.trim_start().strip_prefix(keyword))
        .filter_map(|rest| rest.strip_prefix(' '))
        .map(|rest| {
            rest.chars()
                .take_while(|c| c.is_ascii_alphanumeric() || *c == '_')
                .collect::<String>()
        })
        .filter(|n| !n.is_empty())
        .collect()
}

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for entry in std::fs::read_dir(dir).expect("src/ is readable") {
        let path = entry.expect("a directory entry").path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// Every name declared by `keyword` (with or without `pub…`) in the Rust files under `dir`.
fn rust_declared(dir: &Path, keyword: &str) -> BTreeSet<String> {
    let mut files = vec![];
    rust_files(dir, &mut files);
    let mut names = BTreeSet::new();
    for f in files {
        let text = std::fs::read_to_string(&f).expect("a Rust source");
        for line in text.lines() {
            let l = line.trim_start();
            let l = l
                .strip_prefix("pub(crate) ")
                .or_else(|| l.strip_prefix("pub(super) "))
                .or_else(|| l.strip_prefix("pub "))
                .unwrap_or(l);
            names.extend(declared(l, keyword));
        }
    }
    names
}

/// The struct names a type is made of (itself, array elements, nested members).
fn structs_in(module: &naga::Module, ty: naga::Handle<naga::Type>, out: &mut BTreeSet<String>) {
    match &module.types[ty].inner {
        naga::TypeInner::Struct { members, .. } => {
            if let Some(name) = &module.types[ty].name {
                if !out.insert(name.clone()) {
                    return;
                }
            }
            for m in members {
                structs_in(module, m.ty, out);
            }
        }
        naga::TypeInner::Array { base, .. } | naga::TypeInner::BindingArray { base, .. } => {
            structs_in(module, *base, out)
        }
        _ => {}
    }
}

/// Every struct that crosses the boundary in some kernel: held by a binding.
fn bound_structs() -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for kernel in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let src = compose(kernel, precision).expect("composes");
            let module = validate(kernel.name, &src, precision).expect("validates");
            for (_, var) in module.global_variables.iter() {
                if var.binding.is_some() {
                    structs_in(&module, var.ty, &mut out);
                }
            }
        }
    }
    out
}

/// The definitions that `files` (name, hand-written WGSL) write by hand although Rust owns
/// them: one line each, "file: const NAME" or "file: struct NAME".
fn written_twice(
    files: &[(&str, &str)],
    rust_consts: &BTreeSet<String>,
    rust_structs: &BTreeSet<String>,
    crossing: &BTreeSet<String>,
) -> Vec<String> {
    let mut listed = vec![];
    for (file, src) in files {
        for name in declared(src, "const") {
            let shared = SHARED_PREFIXES.iter().any(|p| name.starts_with(p))
                || name.starts_with("P_")
                || rust_consts.contains(&name);
            if shared {
                listed.push(format!("{file}.wgsl: const {name}"));
            }
        }
        for name in declared(src, "struct") {
            if crossing.contains(&name) || rust_structs.contains(&name) {
                listed.push(format!("{file}.wgsl: struct {name}"));
            }
        }
    }
    listed
}

fn src_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_shared_constant_code_or_struct_is_written_by_hand_in_wgsl() {
    let rust_consts = rust_declared(&src_dir(), "const");
    let rust_structs = rust_declared(&src_dir().join("backend/gpu"), "struct");
    let listed = written_twice(SOURCES, &rust_consts, &rust_structs, &bound_structs());
    assert!(
        listed.is_empty(),
        "written by hand in WGSL as well as in Rust (generate them instead: \
         definitions::generated_codes):\n{}",
        listed.join("\n")
    );
}

/// The listing can fail: a shared slot, a phase code, a constant Rust declares elsewhere, a
/// buffer struct and a host-side struct, each written into a WGSL file by hand, are all
/// listed; a kernel-only constant and struct are not.
#[test]
fn a_definition_written_in_both_is_listed() {
    let rust_consts = rust_declared(&src_dir(), "const");
    let rust_structs = rust_declared(&src_dir().join("backend/gpu"), "struct");
    assert!(
        rust_consts.contains("ROD_DRIFT_LIMIT"),
        "the scan finds Rust constants"
    );
    assert!(
        rust_structs.contains("SimParams"),
        "the scan finds host structs"
    );
    let crafted = "
        const SR_T: u32 = 0u;
        const P_TRIAL_STEP: u32 = 1u;
        const ROD_DRIFT_LIMIT: Real = 1e-6;
        const KERNEL_ONLY: u32 = 3u;
        struct SimParams { max_links: u32, }
        struct Bound { a: u32, }
        struct Private { b: u32, }
    ";
    let crossing: BTreeSet<String> = ["Bound".to_string()].into();
    let listed = written_twice(
        &[("crafted", crafted)],
        &rust_consts,
        &rust_structs,
        &crossing,
    );
    assert_eq!(
        listed,
        [
            "crafted.wgsl: const SR_T",
            "crafted.wgsl: const P_TRIAL_STEP",
            "crafted.wgsl: const ROD_DRIFT_LIMIT",
            "crafted.wgsl: struct SimParams",
            "crafted.wgsl: struct Bound",
        ]
    );
}

/// What the hand-written files no longer declare, the generated module does: every bound
/// struct of every kernel is declared in exactly one place, the generated one or a `.wgsl`
/// file (a struct declared in neither would not compose, one in both would not parse).
#[test]
fn every_bound_struct_is_generated() {
    let generated: BTreeSet<String> = declared(generated_codes(), "struct").into_iter().collect();
    let missing: Vec<_> = bound_structs()
        .into_iter()
        .filter(|s| !generated.contains(s))
        .collect();
    assert!(
        missing.is_empty(),
        "bound structs not generated: {missing:?}"
    );
}

/// Every enum that crosses the boundary decodes with an error, not a default: each value
/// round-trips through its code, and a code that is none of them is refused (the old decoders
/// read an unknown container mode as holding and an unknown origin as initial).
#[test]
fn crossing_enums_round_trip_and_unknown_codes_are_errors() {
    use cablesweep::backend::gpu::codes::{
        c_mode_code, c_mode_of, kernel_phase, kernel_phases, origin_code, origin_of,
    };
    use cablesweep::state::{CMode, Origin};
    for m in [
        CMode::Holding,
        CMode::Paying,
        CMode::Exhausted,
        CMode::Disconnected,
        CMode::Elastic,
    ] {
        let code = c_mode_code(m).expect("encodes");
        assert_eq!(c_mode_of(code).expect("decodes"), m);
    }
    // the kernel starts the elastic line itself at the emptying (its nodes are not packed):
    // a state already on it is an error, not a default; the kernel's code decodes
    let refused = c_mode_code(CMode::ElasticLine).expect_err("a line state is not packed");
    assert!(
        refused.to_string().contains("elastic line"),
        "the error says why: {refused}"
    );
    assert_eq!(
        c_mode_of(cablesweep::backend::gpu::codes::C_ELASTIC_LINE).expect("decodes"),
        CMode::ElasticLine
    );
    for o in [Origin::Initial, Origin::C, Origin::P] {
        assert_eq!(origin_of(origin_code(o)).expect("decodes"), o);
    }
    assert!(c_mode_of(6).is_err(), "container mode 6 is none");
    assert!(origin_of(3).is_err(), "origin 3 is none");
    let phases = kernel_phases();
    assert!(
        kernel_phase(phases.len() as u32).is_err(),
        "past the last phase"
    );
    // the generated module declares each phase under its code
    for (code, p) in phases.iter().enumerate() {
        let decl = format!("const P_{}: u32 = {code}u;", p.name);
        assert!(generated_codes().contains(&decl), "{decl} not generated");
        assert_eq!(kernel_phase(code as u32).expect("decodes").name, p.name);
    }
}

/// The kernel's phases are the CPU driver's, under the same names: every CPU phase has its
/// code, first and in order (`P_START` is 0), and every phase function `sim_x` the kernel
/// defines for a phase code `P_X` exists in shaders/simulate.wgsl, for every code but the
/// CPU-only end marker `P_DONE` (the kernel ends a run at t_end in `main`).
#[test]
fn the_kernel_phases_are_the_cpu_phases() {
    use cablesweep::backend::gpu::codes::kernel_phases;
    use cablesweep::simulate::phase::Phase;
    let phases = kernel_phases();
    for (i, p) in Phase::ALL.iter().enumerate() {
        assert_eq!(phases[i].name, p.name().to_uppercase());
        assert_eq!(phases[i].of, Some(*p));
    }
    let simulate = SOURCES
        .iter()
        .find(|(n, _)| *n == "simulate")
        .expect("simulate.wgsl")
        .1;
    let functions: BTreeSet<String> = declared(simulate, "fn").into_iter().collect();
    for p in &phases {
        if p.name == "DONE" {
            continue;
        }
        // a loop's next round (`_NEXT`) without a function of its own runs its phase's, in
        // the same case: `case P_X, P_X_NEXT: {`
        let base = p.name.strip_suffix("_NEXT").filter(|b| {
            !functions.contains(&format!("sim_{}", p.name.to_lowercase()))
                && functions.contains(&format!("sim_{}", b.to_lowercase()))
        });
        if let Some(b) = base {
            assert!(
                simulate.contains(&format!("case P_{b}, P_{}: {{", p.name)),
                "advance runs P_{} in no case with P_{b}",
                p.name
            );
            continue;
        }
        let f = format!("sim_{}", p.name.to_lowercase());
        assert!(
            functions.contains(&f),
            "no kernel function {f} for P_{}",
            p.name
        );
        if p.name != "NEXT_STEP_SIZE" {
            let alone = format!("case P_{}: {{", p.name);
            let with_next = format!("case P_{0}, P_{0}_NEXT: {{", p.name);
            assert!(
                simulate.contains(&alone) || simulate.contains(&with_next),
                "advance runs no case P_{}",
                p.name
            );
        }
    }
}

/// The `@group(g) @binding(i)` declarations of a hand-written `.wgsl` file (none: every
/// binding comes from a table of `bindings.rs`, imported as `#import bindings_SET`).
fn hand_written_bindings() -> Vec<String> {
    SOURCES
        .iter()
        .flat_map(|(file, src)| {
            src.lines()
                .filter(|l| l.contains("@binding(") || l.contains("@group("))
                .map(move |l| format!("shaders/{file}.wgsl: {}", l.trim()))
        })
        .collect()
}

#[test]
fn no_binding_is_written_by_hand_in_wgsl() {
    let listed = hand_written_bindings();
    assert!(
        listed.is_empty(),
        "bindings written by hand:\n{}",
        listed.join("\n")
    );
}

/// Every binding a composed kernel declares comes from one table, once, and the tables'
/// slots and names are unique within each kernel (`bindings::by_group` checks both).
#[test]
fn every_kernel_binds_each_name_once_from_its_tables() {
    use cablesweep::backend::gpu::bindings::{by_group, sets_in, ALL_SETS};
    for kernel in ALL_KERNELS {
        for precision in [Precision::F32, Precision::F64] {
            let source = compose(kernel, precision).expect("composes");
            let sets = sets_in(&source);
            assert!(!sets.is_empty(), "{}: binds nothing", kernel.name);
            let groups = by_group(&sets).expect("no clash");
            let module = validate(kernel.name, &source, precision).expect("validates");
            // naga's view of the module: every global with a binding is one of the table's
            let bound: BTreeSet<(u32, u32, String)> = module
                .global_variables
                .iter()
                .filter_map(|(_, g)| {
                    let b = g.binding.as_ref()?;
                    Some((b.group, b.binding, g.name.clone().unwrap_or_default()))
                })
                .collect();
            let table: BTreeSet<(u32, u32, String)> = groups
                .iter()
                .flatten()
                .map(|b| (b.group, b.index, b.name.to_string()))
                .collect();
            assert_eq!(bound, table, "{} ({precision:?})", kernel.name);
        }
    }
    // a clash is an error naming both bindings
    let err = by_group(&[ALL_SETS[0], ALL_SETS[0]])
        .unwrap_err()
        .to_string();
    assert!(err.contains("clashes with"), "{err}");
}
