//! The CPU driver's phase trace (`simulate_traced`): the record of every phase entered, the
//! reference the kernel's trace is compared with (tests/gpu_simulate.rs,
//! `the_kernel_runs_the_cpu_phases_in_order_with_the_same_records`). Here: the trace is the
//! run's own bookkeeping, phase for phase.

use cablesweep::model::Model;
use cablesweep::scenario::{IntegratorChoice, Scenario};
use cablesweep::simulate::phase::Phase;
use cablesweep::simulate::{simulate, simulate_traced, RunOptions};

fn short(integrator: IntegratorChoice) -> Model {
    let mut sc = Scenario::paper_example();
    sc.simulation.t_end_s = 0.3;
    sc.simulation.integrator = integrator;
    // pays out from the start, so every phase of the payout decision runs
    sc.platform_c.tension_limit_n = 0.3;
    sc.platform_c.container_m = 2.0;
    Model::new(&sc).expect("model")
}

#[test]
fn the_trace_counts_what_the_run_counts() {
    for integrator in [IntegratorChoice::Merson, IntegratorChoice::Tsit5] {
        let m = short(integrator);
        let (run, trace) = simulate_traced(&m, &RunOptions::default());
        let count = |p: Phase| trace.iter().filter(|r| r.phase == p).count() as u64;
        let s = &run.summary;
        assert_eq!(trace[0].phase, Phase::Start, "{integrator:?}");
        assert_eq!(count(Phase::Start), 1);
        // every attempt is a trial step; every accepted one is taken and sized once
        assert_eq!(
            count(Phase::TrialStep),
            s.steps + s.rejected_steps,
            "{integrator:?}"
        );
        assert_eq!(count(Phase::Accept), s.steps, "{integrator:?}");
        assert_eq!(count(Phase::NextStepSize), s.steps, "{integrator:?}");
        assert_eq!(
            count(Phase::Done),
            0,
            "Done is where the run stops, not a phase it runs"
        );
        let located = match integrator {
            IntegratorChoice::Merson => count(Phase::Locate),
            IntegratorChoice::Tsit5 => count(Phase::LocateDense),
        };
        // every state event row (not the scheduled disconnections) was located first
        assert!(located >= 1, "{integrator:?}: nothing located");
        // the record's state is the run's: time never goes back, and it ends at t_end
        for w in trace.windows(2) {
            assert!(w[1].t >= w[0].t, "{integrator:?}: time went back");
            assert!(w[1].steps >= w[0].steps);
        }
        let last = trace.last().unwrap();
        assert_eq!(last.phase, Phase::NextStepSize);
        assert_eq!(last.t, s.t_end_s);
        assert_eq!(last.events, run.events.len());
        // tracing changes nothing
        let plain = simulate(&m, &RunOptions::default());
        assert_eq!(plain.summary.steps, s.steps);
        assert_eq!(plain.summary.max_tension_c_n, s.max_tension_c_n);
        assert_eq!(plain.events.len(), run.events.len());
    }
}
