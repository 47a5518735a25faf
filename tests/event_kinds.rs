//! The event kinds are one definition on both backends: `EventKind`'s codes are the
//! simulate kernel's (read by naga reflection from the composed kernel; no adapter needed).

use cablesweep::backend::gpu::shader::{compose, validate, SIMULATE_KERNEL};
use cablesweep::backend::gpu::Precision;
use cablesweep::events::{EventKind, StateEvent};

/// The value of the WGSL `const NAME: u32` in the module.
fn wgsl_u32(module: &naga::Module, name: &str) -> u32 {
    let (_, c) = module
        .constants
        .iter()
        .find(|(_, c)| c.name.as_deref() == Some(name))
        .unwrap_or_else(|| panic!("no const {name} in the simulate kernel"));
    match module.global_expressions[c.init] {
        naga::Expression::Literal(naga::Literal::U32(v)) => v,
        ref e => panic!("{name} is not a u32 literal: {e:?}"),
    }
}

/// The event kinds' codes are the kernel's (`EV_*` for the state events, in the order they
/// are applied, `REC_*` for the others; codes.rs, generated into the composed kernel): the
/// GPU event log is read back through `EventKind::from_code`, so a code changed on one side
/// alone would rename events.
#[test]
fn event_kind_codes_are_the_kernels() {
    let p = Precision::F32;
    let module = validate("simulate", &compose(SIMULATE_KERNEL, p).unwrap(), p).unwrap();
    for k in EventKind::ALL {
        let prefix = if StateEvent::ALL.iter().any(|s| s.kind() == k) {
            "EV_"
        } else {
            "REC_"
        };
        let name = format!("{prefix}{}", k.name().to_uppercase());
        assert_eq!(wgsl_u32(&module, &name), k.code(), "{name}");
        assert_eq!(EventKind::from_code(k.code()), Some(k));
    }
    assert_eq!(
        wgsl_u32(&module, "N_STATE_EVENTS") as usize,
        StateEvent::ALL.len()
    );
    for (i, s) in StateEvent::ALL.iter().enumerate() {
        assert_eq!(s.kind().code() as usize, i, "{}", s.name());
    }
    assert_eq!(EventKind::from_code(EventKind::ALL.len() as u32), None);
}
