//! The simulate kernel's saved driver state has one layout: the WGSL `DriverState` and `Eval`
//! (shaders/simulate.wgsl), read by naga reflection from the composed kernel, member for
//! member equal to their host twins in src/backend/gpu/driver.rs (name, byte offset, byte
//! size; and the struct's size), in both precisions. No adapter needed. Exact equality: a
//! layout either matches or the kernel reads another member's bytes.

use cablesweep::backend::gpu::driver::{DriverEval, DriverState, Member};
use cablesweep::backend::gpu::shader::{compose, validate, SIMULATE_KERNEL};
use cablesweep::backend::gpu::Precision;

/// The members (name, offset, size) and the size of WGSL struct `name` in the module.
fn wgsl_struct(module: &naga::Module, name: &str) -> (Vec<(String, usize, usize)>, usize) {
    let gctx = module.to_ctx();
    let (_, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no struct {name} in the simulate kernel"));
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        panic!("{name} is not a struct");
    };
    let list = members
        .iter()
        .map(|m| {
            (
                m.name.clone().unwrap_or_default(),
                m.offset as usize,
                module.types[m.ty].inner.size(gctx) as usize,
            )
        })
        .collect();
    (list, *span as usize)
}

fn check(module: &naga::Module, name: &str, host: Vec<Member>, host_size: usize, p: Precision) {
    let (wgsl, span) = wgsl_struct(module, name);
    let host: Vec<(String, usize, usize)> = host
        .into_iter()
        .map(|(n, o, s)| (n.to_string(), o, s))
        .collect();
    let longest = wgsl.len().max(host.len());
    for i in 0..longest {
        assert_eq!(
            wgsl.get(i),
            host.get(i),
            "{name} ({p:?}) member {i}: WGSL (name, offset, size) vs src/backend/gpu/driver.rs"
        );
    }
    assert_eq!(span, host_size, "{name} ({p:?}): size WGSL vs host");
}

#[test]
fn driver_state_layout_matches_its_host_twin() {
    for p in [Precision::F32, Precision::F64] {
        let src = compose(SIMULATE_KERNEL, p).unwrap();
        let module = validate("simulate", &src, p).expect("the simulate kernel validates");
        match p {
            Precision::F64 => {
                check(
                    &module,
                    "Eval",
                    DriverEval::<f64>::members(),
                    size_of::<DriverEval<f64>>(),
                    p,
                );
                check(
                    &module,
                    "DriverState",
                    DriverState::<f64>::members(),
                    size_of::<DriverState<f64>>(),
                    p,
                );
            }
            Precision::F32 => {
                check(
                    &module,
                    "Eval",
                    DriverEval::<f32>::members(),
                    size_of::<DriverEval<f32>>(),
                    p,
                );
                check(
                    &module,
                    "DriverState",
                    DriverState::<f32>::members(),
                    size_of::<DriverState<f32>>(),
                    p,
                );
            }
        }
    }
}

/// The check itself can fail: a host list with two members swapped is caught.
#[test]
#[should_panic(expected = "member 2")]
fn a_reordered_host_twin_is_caught() {
    let p = Precision::F64;
    let module = validate("simulate", &compose(SIMULATE_KERNEL, p).unwrap(), p).unwrap();
    let mut host = DriverState::<f64>::members();
    host.swap(2, 3);
    check(
        &module,
        "DriverState",
        host,
        size_of::<DriverState<f64>>(),
        p,
    );
}
