//! The simulate kernel's uniform (`SimConstants`, one per batch) and per-deployment
//! parameters (`SimParams`) as the host lays them out; their WGSL declarations are generated
//! from these (`definitions::shared_structs`).

use bytemuck::{Pod, Zeroable};

use super::codes::{MAX_BREAKPOINTS, MAX_SCHEDULE};
use super::layout::GpuReal;

/// WGSL `SimConstants` (uniform): shared by every deployment of a batch.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimConstants<R> {
    pub n_samples: u32,
    pub max_events: u32,
    pub steps_per_dispatch: u32,
    pub max_steps: u32,
    /// 1: record the output-grid series of every deployment (`series`)
    pub record_series: u32,
    /// Loop iterations one dispatch may spend (simulate.wgsl `loop_budget`).
    pub loop_budget: u32,
    /// The estimated loop iterations of one evaluation: fixed + per link · n.
    pub loop_cost_fixed: u32,
    pub loop_cost_per_link: u32,
    pub loop_cost_per_node: u32,
    /// `INTEGRATOR_MERSON` or `INTEGRATOR_TSIT5` (`simulation.integrator`): a uniform, so
    /// that one kernel serves both and a batch is grouped by it (see [`BatchSettings`]).
    pub integrator: u32,
    /// [`GUARD_PROBE_ITERATIONS`]: the trip count of the loop by which a dispatch checks that
    /// llvmpipe's hang guard did not cut it (a uniform, so that no compiler folds the loop).
    pub guard_probe: u32,
    /// 1: extremes located on each step's interpolant (`crate::extremes`); 0: taken on the
    /// output grid and at the events alone (`RunOptions::sampled_extremes`). Also what
    /// makes the reals start 8-aligned with no implicit padding.
    pub locate_extremes: u32,
    /// Phase records kept per deployment (`phase_trace`, [`GpuSimOptions::trace_capacity`]);
    /// 0: no trace.
    pub trace_capacity: u32,
    /// explicit, so that the reals start 8-aligned with no implicit padding
    pub pad: u32,
    pub rtol: R,
    pub atol: R,
    pub event_tol: R,
    pub initial_step: R,
    pub min_step: R,
    pub max_step: R,
    pub t_end: R,
    pub max_tip_drift: R,
    pub clearance_near_field: R,
    /// ROD_DRIFT_LIMIT or rtol, the larger (simulate.rs)
    pub rod_drift_limit: R,
}

/// WGSL `SimParams`: the per-deployment model data `DeploymentCoeffs` does not carry.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimParams<R> {
    pub max_links: u32,
    pub n_schedule: u32,
    pub n_breakpoints: u32,
    /// bit 0: disconnect_c set, bit 1: disconnect_p set
    pub flags: u32,
    pub container: R,
    pub split_length: R,
    pub disconnect_c: R,
    pub disconnect_p: R,
    /// The elastic line (`Model`): Kelvin–Voigt damping, N·s; the longest segment, m; the
    /// segment damping ratio.
    pub axial_damping_ns: R,
    pub elastic_segment_m: R,
    pub elastic_segment_damping: R,
    pub pad_r: R,
    /// (count, length) pairs
    pub schedule: [R; 2 * MAX_SCHEDULE],
    pub breakpoints: [R; MAX_BREAKPOINTS],
}

// SAFETY: repr(C), 16 or 40 bytes of u32 then an even number of reals: no padding in either
// precision (sizes asserted below).
unsafe impl<R: GpuReal> Zeroable for SimConstants<R> {}
unsafe impl<R: GpuReal> Pod for SimConstants<R> {}
unsafe impl<R: GpuReal> Zeroable for SimParams<R> {}
unsafe impl<R: GpuReal> Pod for SimParams<R> {}

const _: () = {
    use std::mem::size_of;
    assert!(size_of::<SimConstants<f64>>() == 56 + 8 * 10);
    assert!(size_of::<SimConstants<f32>>() == 56 + 4 * 10);
    assert!(size_of::<SimParams<f64>>() == 16 + 8 * 32);
    assert!(size_of::<SimParams<f32>>() == 16 + 4 * 32);
};

pub(super) fn cast_constants<S: GpuReal>(c: &SimConstants<f64>) -> SimConstants<S> {
    let r = S::from_f64;
    SimConstants {
        n_samples: c.n_samples,
        max_events: c.max_events,
        steps_per_dispatch: c.steps_per_dispatch,
        max_steps: c.max_steps,
        record_series: c.record_series,
        loop_budget: c.loop_budget,
        loop_cost_fixed: c.loop_cost_fixed,
        loop_cost_per_link: c.loop_cost_per_link,
        loop_cost_per_node: c.loop_cost_per_node,
        integrator: c.integrator,
        guard_probe: c.guard_probe,
        locate_extremes: c.locate_extremes,
        trace_capacity: c.trace_capacity,
        pad: 0,
        rtol: r(c.rtol),
        atol: r(c.atol),
        event_tol: r(c.event_tol),
        initial_step: r(c.initial_step),
        min_step: r(c.min_step),
        max_step: r(c.max_step),
        t_end: r(c.t_end),
        max_tip_drift: r(c.max_tip_drift),
        clearance_near_field: r(c.clearance_near_field),
        rod_drift_limit: r(c.rod_drift_limit),
    }
}

pub(super) fn cast_params<S: GpuReal>(p: &SimParams<f64>) -> SimParams<S> {
    let r = S::from_f64;
    SimParams {
        max_links: p.max_links,
        n_schedule: p.n_schedule,
        n_breakpoints: p.n_breakpoints,
        flags: p.flags,
        container: r(p.container),
        split_length: r(p.split_length),
        disconnect_c: r(p.disconnect_c),
        disconnect_p: r(p.disconnect_p),
        axial_damping_ns: r(p.axial_damping_ns),
        elastic_segment_m: r(p.elastic_segment_m),
        elastic_segment_damping: r(p.elastic_segment_damping),
        pad_r: r(p.pad_r),
        schedule: p.schedule.map(r),
        breakpoints: p.breakpoints.map(r),
    }
}
