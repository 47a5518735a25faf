//! The simulate kernel's size as lavapipe compiles it. Mesa inlines every call, so a WGSL
//! function called from k sites is compiled k times, and llvmpipe's compile (the coroutine
//! split of the one inlined function, LLVM 15) grows faster than linearly with the result:
//! 35 % fewer inlined expressions made the first compile 3.1× faster (`INLINED_BUDGET`). This
//! test bounds that inlined size, so that a new call site of a large function (a trajectory,
//! the event function, a solver) shows here with the copies that cost most, not as a CI run
//! grown by minutes (docs/performance.md, "The suite on lavapipe").
//!
//! No adapter is needed: the kernel is composed and parsed with naga.

use std::collections::HashMap;

use cablesweep::backend::gpu::shader::{compose, validate, ALL_KERNELS};
use cablesweep::backend::gpu::Precision;
use naga::{Block, Function, Handle, Module, Statement};

/// The calls a block makes, with their multiplicity (each site counts).
fn calls_in(block: &Block, out: &mut HashMap<Handle<Function>, u64>) {
    for st in block.iter() {
        match st {
            Statement::Call { function, .. } => *out.entry(*function).or_default() += 1,
            Statement::Block(b) => calls_in(b, out),
            Statement::If { accept, reject, .. } => {
                calls_in(accept, out);
                calls_in(reject, out);
            }
            Statement::Switch { cases, .. } => cases.iter().for_each(|c| calls_in(&c.body, out)),
            Statement::Loop {
                body, continuing, ..
            } => {
                calls_in(body, out);
                calls_in(continuing, out);
            }
            _ => {}
        }
    }
}

/// How many copies of each function the fully inlined entry point holds, and the size of
/// that entry point in naga expressions (each function's own expressions times its copies).
fn inlined(module: &Module, entry: &Function) -> (u64, Vec<(u64, u64, String)>) {
    let mut calls: HashMap<Handle<Function>, HashMap<Handle<Function>, u64>> = HashMap::new();
    for (h, f) in module.functions.iter() {
        calls_in(&f.body, calls.entry(h).or_default());
    }
    let mut entry_calls = HashMap::new();
    calls_in(&entry.body, &mut entry_calls);
    // copies: the entry's calls, then each callee's calls times its own copies. WGSL has no
    // recursion and naga's arena holds every callee before its callers, so walking it
    // backwards finishes a function's copies before it hands them on (checked here: the
    // count would be wrong otherwise)
    for (&caller, callees) in &calls {
        for callee in callees.keys() {
            assert!(
                callee.index() < caller.index(),
                "{:?} calls {:?}, later in naga's arena",
                module.functions[caller].name,
                module.functions[*callee].name
            );
        }
    }
    let mut copies: HashMap<Handle<Function>, u64> = entry_calls.clone();
    let handles: Vec<_> = module.functions.iter().map(|(h, _)| h).collect();
    for &h in handles.iter().rev() {
        let c = copies.get(&h).copied().unwrap_or(0);
        if c == 0 {
            continue;
        }
        for (&callee, &k) in &calls[&h] {
            *copies.entry(callee).or_default() += c * k;
        }
    }
    let mut total = entry.expressions.len() as u64;
    let mut rows = vec![];
    for (h, f) in module.functions.iter() {
        let c = copies.get(&h).copied().unwrap_or(0);
        let own = f.expressions.len() as u64;
        total += c * own;
        rows.push((c * own, c, f.name.clone().unwrap_or_default()));
    }
    rows.sort_unstable_by(|a, b| b.cmp(a));
    (total, rows)
}

/// The bound, in naga expressions of the inlined entry point, for either precision. Measured
/// 2026-12-24: 118 001 (f64) before one call site was made of each large function that had
/// several (the event function from nine sites to two, the solvers, track_project's and
/// spline_eval's second evaluations, profile_integral's last piece, track_eval's two axes),
/// 76 327 after, and llvmpipe's first compile of the f64 variant (at 128 bits) went from ≈ 15
/// CPU-min to 4.9 on the 2-core VM; 73 591 once the projections' callers took the jet the
/// projection ends on (`track_project_jet`, as the CPU's `project_jet`) and hold_tip's two
/// paths shared one evaluation. 17 % above that leaves room for work, not for the old copies
/// (44 410 expressions of them).
const INLINED_BUDGET: u64 = 86_000;

#[test]
fn the_simulate_kernel_inlines_within_its_budget() {
    let kernel = ALL_KERNELS
        .iter()
        .find(|k| k.name == "simulate")
        .expect("the simulate kernel");
    for precision in [Precision::F64, Precision::F32] {
        let src = compose(kernel, precision).expect("composes");
        let module = validate(kernel.name, &src, precision).expect("validates");
        let ep = &module.entry_points[0];
        let (total, rows) = inlined(&module, &ep.function);
        let top: Vec<String> = rows
            .iter()
            .take(12)
            .map(|(size, c, name)| format!("{name} ×{c} = {size}"))
            .collect();
        eprintln!("{precision:?}: {total} expressions inlined; largest: {top:?}");
        assert!(
            total <= INLINED_BUDGET,
            "{precision:?}: the inlined simulate kernel is {total} naga expressions, above \
             its budget of {INLINED_BUDGET} (lavapipe's compile time grows faster than this \
             size); the largest copies: {top:?}"
        );
    }
}
