//! The GPU sweep backend: large batches of deployments through the simulate kernel
//! ([`simulate_batch`]), on one worker.
//!
//! A batch's models are grouped by their `[simulation]` settings (the kernel's uniform is
//! shared by one call), each group is one `simulate_batch` call, and the results go back in
//! the scenarios' order. A whole-group error (packing, device) is retried deployment by
//! deployment, so that a row's result never depends on the other rows of its batch: a
//! deployment the kernel cannot take fails alone, with the error as its reason.
//!
//! Within a group the deployments go to the kernel ordered by their expected link count
//! ([`expected_links`]), so that the invocations of one workgroup run loops of similar length
//! (fewer idle lanes), and the buffers are sized to the group's largest expected count with a
//! margin rather than to `simulation.max_links`; a deployment that outgrows that capacity is
//! run again at its full `max_links` (so the capacity never changes a result, only the cost).

use super::{panic_message, solver_label, Backend, DeploymentResult};
use crate::backend::choice::precision_name;
use crate::backend::gpu::simulate::{same_settings, simulate_batch, GpuRun, GpuSimOptions};
use crate::backend::gpu::{GpuContext, GpuError, Precision};
use crate::failure::FailKind;
use crate::model::Model;
use crate::scenario::{SolverChoice, ValidScenario};

/// Deployments per `run_batch` call by default.
pub const GPU_BATCH_SIZE: usize = 1024;

/// Runs sweeps' deployments on a GPU adapter (lavapipe included).
#[derive(Debug, Clone)]
pub struct GpuBackend {
    pub ctx: &'static GpuContext,
    pub precision: Precision,
    /// Overrides every scenario's `simulation.solver`.
    pub solver: Option<SolverChoice>,
    /// Deployments per `run_batch` call (the runner's batch).
    pub batch_size: usize,
    /// Step attempts per deployment per dispatch (see [`GpuSimOptions`]).
    pub steps_per_dispatch: u32,
}

impl GpuBackend {
    pub fn new(
        ctx: &'static GpuContext,
        precision: Precision,
        solver: Option<SolverChoice>,
    ) -> Self {
        GpuBackend {
            ctx,
            precision,
            solver,
            batch_size: GPU_BATCH_SIZE,
            steps_per_dispatch: GpuSimOptions::default().steps_per_dispatch,
        }
    }

    fn options(&self) -> GpuSimOptions {
        GpuSimOptions {
            precision: self.precision,
            steps_per_dispatch: self.steps_per_dispatch,
            progress: false,
            // sweeps keep the per-link records (they come back regardless), not the series
            record_series: false,
            ..GpuSimOptions::default()
        }
    }

    /// One `simulate_batch` call at `capacity` links (None: the models' `max_links`); a panic
    /// becomes an error like any other.
    fn call(&self, models: &[&Model], capacity: Option<usize>) -> Result<Vec<GpuRun>, String> {
        let opts = GpuSimOptions {
            link_capacity: capacity,
            ..self.options()
        };
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            simulate_batch(self.ctx, models, &opts)
        })) {
            Ok(Ok(runs)) if runs.len() == models.len() => Ok(runs),
            Ok(Ok(runs)) => Err(format!(
                "GPU: {} runs for {} deployments",
                runs.len(),
                models.len()
            )),
            Ok(Err(e)) => Err(gpu_reason(&e)),
            Err(p) => Err(format!("panic: {}", panic_message(p.as_ref()))),
        }
    }

    /// Runs one group of models sharing their settings, in the models' order: ordered by
    /// expected links, at the group's capacity; those that outgrew it again at full capacity.
    fn run_group(&self, models: &[&Model]) -> Vec<DeploymentResult> {
        let order = by_expected_links(models);
        let sorted: Vec<&Model> = order.iter().map(|&i| models[i]).collect();
        let capacity = group_capacity(&sorted);
        let mut results = self.run_sorted(&sorted, capacity);
        if let Some(cap) = capacity {
            let outgrown: Vec<usize> = (0..sorted.len())
                .filter(|&i| {
                    results[i].summary.fail_kind == FailKind::LinkCapacity.name()
                        && sorted[i].sim.max_links > cap
                })
                .collect();
            if !outgrown.is_empty() {
                let again: Vec<&Model> = outgrown.iter().map(|&i| sorted[i]).collect();
                for (&i, r) in outgrown.iter().zip(self.run_sorted(&again, None)) {
                    results[i] = r;
                }
            }
        }
        let mut out: Vec<Option<DeploymentResult>> = vec![None; models.len()];
        for (r, &i) in results.into_iter().zip(&order) {
            out[i] = Some(r);
        }
        out.into_iter().map(|r| r.expect("a permutation")).collect()
    }

    /// One call, or on a whole-group error one call per model (each then fails or succeeds on
    /// its own).
    fn run_sorted(&self, models: &[&Model], capacity: Option<usize>) -> Vec<DeploymentResult> {
        let one = |r: Result<GpuRun, String>| match r {
            Ok(run) => DeploymentResult {
                summary: run.summary,
                links: run.links,
            },
            Err(reason) => DeploymentResult::failed(FailKind::Backend, reason),
        };
        match self.call(models, capacity) {
            Ok(runs) => runs.into_iter().map(|r| one(Ok(r))).collect(),
            Err(reason) if models.len() == 1 => vec![one(Err(reason))],
            Err(_) => models
                .iter()
                .map(|m| {
                    one(self
                        .call(std::slice::from_ref(m), capacity)
                        .map(|mut v| v.remove(0)))
                })
                .collect(),
        }
    }
}

/// The links a deployment is expected to reach by `t_end`: the initial links, plus those P
/// releases (the TP length P̄ covers, ∫ rate dt, cut into the link schedule's lengths in
/// order), plus the splits at C (the container over the split length), plus one each. The tip
/// sliding along TP makes the true count differ by a few links either way (the paper example:
/// 188 expected, 193 at 4 s), hence the margin of [`group_capacity`].
pub fn expected_links(m: &Model) -> usize {
    let initial = m.initial_points.len().saturating_sub(1);
    let mut rest = m.release_rate.integral(m.sim.t_end_s).abs();
    let mut from_p = 0.0;
    for &(count, len) in &m.schedule {
        if len <= 0.0 || rest <= 0.0 {
            break;
        }
        let block = f64::from(count) * len;
        if rest <= block {
            from_p += (rest / len).ceil();
            break;
        }
        from_p += f64::from(count);
        rest -= block;
    }
    let from_c = if m.split_length > 0.0 {
        (m.container / m.split_length).ceil()
    } else {
        0.0
    };
    // f64 → usize saturates; a huge estimate only means the full max_links
    initial + from_p.min(1e9) as usize + from_c.min(1e9) as usize + 2
}

/// Indices of `models` by expected links, the largest first (ties in the given order, so the
/// order is deterministic).
pub fn by_expected_links(models: &[&Model]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..models.len()).collect();
    order.sort_by_key(|&i| std::cmp::Reverse(expected_links(models[i])));
    order
}

/// The link capacity for a group: its largest expected count plus a margin (a quarter and 16
/// links: the estimate ignores the tip sliding back along TP), None where that is not below
/// the largest `max_links` (then the buffers take `max_links` as before).
pub fn group_capacity(models: &[&Model]) -> Option<usize> {
    if models.iter().any(|m| m.axial_stiffness_n.is_some()) {
        // the elastic line's nodes (two or more per link) take the link slots: a capacity
        // sized by the links would fail every such deployment once before the full one
        return None;
    }
    let max_links = models.iter().map(|m| m.sim.max_links).max()?;
    let expected = models.iter().map(|m| expected_links(m)).max()?;
    let cap = expected + expected / 4 + 16;
    (cap < max_links).then_some(cap)
}

fn gpu_reason(e: &GpuError) -> String {
    format!("GPU: {e}")
}

impl Backend for GpuBackend {
    fn name(&self) -> String {
        "gpu".into()
    }
    fn precision(&self) -> String {
        precision_name(self.precision).into()
    }
    fn solver(&self) -> String {
        solver_label(self.solver)
    }
    fn batch_size(&self) -> usize {
        self.batch_size.max(1)
    }
    fn max_workers(&self) -> usize {
        1
    }
    fn run_batch(&self, scenarios: &[ValidScenario]) -> Vec<DeploymentResult> {
        let mut results: Vec<Option<DeploymentResult>> = vec![None; scenarios.len()];
        let mut models: Vec<(usize, Model)> = Vec::with_capacity(scenarios.len());
        for (i, s) in scenarios.iter().enumerate() {
            let built =
                std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| Model::from_valid(s)));
            match built {
                Ok(Ok(mut m)) => {
                    if let Some(solver) = self.solver {
                        m.solver = solver;
                    }
                    models.push((i, m));
                }
                Ok(Err(e)) => {
                    results[i] = Some(DeploymentResult::failed(
                        FailKind::InvalidModel,
                        format!("invalid model: {e}"),
                    ))
                }
                Err(p) => {
                    results[i] = Some(DeploymentResult::failed(
                        FailKind::Panic,
                        format!("panic: {}", panic_message(p.as_ref())),
                    ))
                }
            }
        }
        // groups of indices into `models`, in order of first appearance
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for (k, (_, m)) in models.iter().enumerate() {
            match groups
                .iter_mut()
                .find(|g| same_settings(&models[g[0]].1, m))
            {
                Some(g) => g.push(k),
                None => groups.push(vec![k]),
            }
        }
        for g in groups {
            let refs: Vec<&Model> = g.iter().map(|&k| &models[k].1).collect();
            for (&k, r) in g.iter().zip(self.run_group(&refs)) {
                results[models[k].0] = Some(r);
            }
        }
        results
            .into_iter()
            .map(|r| {
                r.unwrap_or_else(|| {
                    DeploymentResult::failed(FailKind::Backend, "GPU backend: no result")
                })
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn paper_with(f: impl FnOnce(&mut Scenario)) -> Model {
        let mut s = Scenario::paper_example();
        f(&mut s);
        Model::new(&s).unwrap()
    }

    /// The paper example by hand: 1 initial link; P̄ covers ∫ rate = 50 m (the ramp to
    /// 100 m/s over 1 s) + 300 m = 350 m, i.e. 50 links of 1 m and 75 of 4 m; the 60 m
    /// container in 1 m splits is 60 links; plus 2.
    #[test]
    fn expected_links_of_the_paper_example() {
        let m = paper_with(|_| {});
        assert_eq!(expected_links(&m), 1 + 50 + 75 + 60 + 2);
        // the margin keeps it below the default max_links = 512: the buffers shrink
        assert_eq!(group_capacity(&[&m]), Some(188 + 47 + 16));
    }

    #[test]
    fn order_is_by_expected_links_largest_first_ties_in_order() {
        let long = paper_with(|_| {});
        let short = paper_with(|s| s.simulation.t_end_s = 1.0);
        let models = [&short, &long, &short, &long];
        assert!(expected_links(&long) > expected_links(&short));
        assert_eq!(by_expected_links(&models), [1, 3, 0, 2]);
    }

    #[test]
    fn no_capacity_below_max_links_means_max_links() {
        let m = paper_with(|s| s.simulation.max_links = 200);
        assert_eq!(group_capacity(&[&m]), None);
    }
}
