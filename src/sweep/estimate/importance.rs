//! Importance sampling at the FORM design point: P_f = P(g > threshold) in standard-normal
//! space.
//!
//! **FORM.** The design point u* (the failure point nearest the origin) is found by the
//! Hasofer–Lind–Rackwitz–Fiessler iteration on h(u) = g(u) − threshold with forward
//! finite-difference gradients (a round is the iterate and its D probes u + δ e_k):
//! u_{k+1} = ((∇h·u_k − h(u_k)) / ‖∇h‖²) ∇h, the nearest point of the linearised limit
//! state (Rackwitz & Fiessler 1978). It starts at the origin and stops when the step is below
//! 10⁻⁴ (1 + ‖u‖), at `max_form_iterations`, or when a gradient is flat or a metric missing
//! (then at the last good iterate). It is deterministic: no random number.
//!
//! **Sampling.** n points u = u* + w, w ~ N(0, I) (the standard normal shifted to u*), each
//! from its own ChaCha20 stream (the row's `seed`), weighted by the likelihood ratio
//! φ(u)/φ(u − u*) = exp(−u·u* + ‖u*‖²/2). P̂ = mean of 1[g > threshold]·w, its CoV the
//! sample standard deviation of the terms over √n P̂. For a fixed u* the estimate is unbiased
//! whatever u* is (a poor u* only costs variance); on a linear limit state at β the
//! per-sample relative variance is e^{β²} Φ(−2β)/Φ(−β)² − 1 (5.4 at β = 4.75: CoV 0.074 at
//! n = 1 000). Several failure modes far apart are not covered by one shifted normal (the
//! estimate is then low, the missed mode's share): use subset simulation there.
//!
//! Samples are drawn in rounds of [`SAMPLE_BLOCK`]; with a target CoV the driver stops after
//! the first round where the CoV is at or below it (with at least [`MIN_HITS`] failures).
//! Like a stopped Monte Carlo estimate, the stopped one is slightly biased (stopping when the
//! estimated CoV is low favours the rounds where P̂ came out high: ≈ +C² relative, C the
//! target; docs/sweeps.md).
//!
//! The driver speaks the rounds protocol of [`super::subset::Subset`] (same [`Candidate`]
//! and [`Row`]), so the subset runner writes, resumes and shards it: `level` 0 are FORM
//! rows (`step` the iteration, `chain` 0 the iterate and k its probe along u_k, `parent`
//! the iterate's row), `level` 1 the samples (`step` the round, `chain` the place in it).

use super::subset::{stream_seed, Candidate, Row};
use super::uq_math::{open_unit, phi, phi_inv};
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use serde::Serialize;

/// Samples per round of the sampling phase (the granularity of `--target-cov`).
pub const SAMPLE_BLOCK: usize = 250;
/// Failures needed before a target CoV may stop the sampling (a CoV from fewer is noise).
pub const MIN_HITS: usize = 20;
/// Mixed into the sweep seed so the sampling streams differ from a subset's.
const STREAM_SALT: u64 = 0x1a5_0000_0000_0001;

/// The settings of one importance-sampling estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImportanceSettings {
    /// Standard-normal dimensions (the random parameters).
    pub dims: usize,
    /// Failure: metric > threshold.
    pub threshold: f64,
    /// Samples around the design point (the FORM rows come on top).
    pub samples: usize,
    /// HL-RF iterations at most (each D + 1 evaluations).
    pub max_form_iterations: usize,
    /// The finite-difference step δ in standard-normal units.
    pub form_step: f64,
    /// Stop sampling once the CoV is at or below this (None: all `samples`).
    pub target_cov: Option<f64>,
    pub seed: u64,
}

impl ImportanceSettings {
    /// Why these settings cannot run: (field, reason).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !self.threshold.is_finite() {
            return Err((
                "threshold",
                format!("must be a finite number, got {}", self.threshold),
            ));
        }
        if self.samples == 0 {
            return Err(("samples", "must be ≥ 1".into()));
        }
        if self.max_form_iterations == 0 {
            return Err(("max_form_iterations", "must be ≥ 1".into()));
        }
        if !(self.form_step.is_finite() && self.form_step > 0.0) {
            return Err((
                "form_step",
                format!("must be a positive number, got {}", self.form_step),
            ));
        }
        if self.dims == 0 {
            return Err((
                "parameter",
                "importance sampling needs at least one random parameter (fixed ones are not dimensions)".into(),
            ));
        }
        Ok(())
    }
}

/// The estimate so far.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportanceEstimate {
    /// P̂_f (None before the sampling starts).
    pub p_f: f64,
    pub cov: f64,
    /// The design point u* and ‖u*‖ (the FORM reliability index β).
    pub design_point: Vec<f64>,
    pub beta_form: f64,
    /// FORM's first-order estimate Φ(−β) (Φ(β) if the origin fails).
    pub p_form: f64,
    pub form_iterations: usize,
    pub form_runs: usize,
    pub samples: usize,
    pub failures: usize,
    pub runs: usize,
    /// Whether the target CoV stopped it before `samples`.
    pub stopped_on_target: bool,
    pub complete: bool,
}

enum Phase {
    /// HL-RF at iterate `u` (iteration `iter`).
    Form {
        u: Vec<f64>,
        iter: u32,
    },
    Sampling,
    Done,
}

/// The driver: hands out rounds of candidates and takes their metrics back.
pub struct Importance {
    s: ImportanceSettings,
    rows: Vec<Row>,
    phase: Phase,
    design_point: Vec<f64>,
    /// h at the origin (the first iterate), for the sign of β.
    h_origin: f64,
    form_iterations: usize,
    form_runs: usize,
    /// Σ terms, Σ terms², samples, failures.
    sum: f64,
    sum_sq: f64,
    samples: usize,
    failures: usize,
    stopped_on_target: bool,
    pending: Option<Vec<Candidate>>,
}

impl Importance {
    /// `s` must pass [`ImportanceSettings::check`].
    pub fn new(s: ImportanceSettings) -> Importance {
        Importance {
            s,
            rows: Vec::new(),
            phase: Phase::Form {
                u: vec![0.0; s.dims],
                iter: 0,
            },
            design_point: vec![0.0; s.dims],
            h_origin: f64::NAN,
            form_iterations: 0,
            form_runs: 0,
            sum: 0.0,
            sum_sq: 0.0,
            samples: 0,
            failures: 0,
            stopped_on_target: false,
            pending: None,
        }
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    pub fn is_done(&self) -> bool {
        matches!(self.phase, Phase::Done)
    }

    /// The seed of sample `j`'s stream.
    fn sample_seed(&self, j: usize) -> u64 {
        stream_seed(self.s.seed ^ STREAM_SALT, 1, j as u32)
    }

    /// The next round's candidates (numbered from `rows().len()`), or None when done;
    /// the same round again until [`Importance::feed`].
    pub fn next_round(&mut self) -> Option<Vec<Candidate>> {
        if let Some(p) = &self.pending {
            return Some(p.clone());
        }
        let first = self.rows.len() as u64;
        let round: Vec<Candidate> = match &self.phase {
            Phase::Done => return None,
            Phase::Form { u, iter } => (0..=self.s.dims)
                .map(|k| {
                    let mut z = u.clone();
                    if k > 0 {
                        z[k - 1] += self.s.form_step;
                    }
                    Candidate {
                        level: 0,
                        chain: k as u32,
                        step: *iter,
                        parent: (k > 0).then_some(first),
                        seed: 0,
                        z,
                    }
                })
                .collect(),
            Phase::Sampling => {
                let n = SAMPLE_BLOCK.min(self.s.samples - self.samples);
                let step = (self.samples / SAMPLE_BLOCK) as u32;
                (0..n)
                    .map(|i| {
                        let seed = self.sample_seed(self.samples + i);
                        let mut rng = ChaCha20Rng::seed_from_u64(seed);
                        let z = self
                            .design_point
                            .iter()
                            .map(|&c| c + phi_inv(open_unit(&mut rng)))
                            .collect();
                        Candidate {
                            level: 1,
                            chain: i as u32,
                            step,
                            parent: None,
                            seed,
                            z,
                        }
                    })
                    .collect()
            }
        };
        self.pending = Some(round.clone());
        Some(round)
    }

    /// The metrics of the round [`Importance::next_round`] gave, in its order (NaN: missing).
    pub fn feed(&mut self, metrics: &[f64]) {
        let round = self.pending.take().expect("feed after next_round");
        assert_eq!(round.len(), metrics.len(), "one metric per candidate");
        let g: Vec<f64> = metrics
            .iter()
            .map(|&g| if g.is_nan() { f64::NEG_INFINITY } else { g })
            .collect();
        let phase = std::mem::replace(&mut self.phase, Phase::Done);
        self.phase = match phase {
            Phase::Form { u, iter } => {
                self.form_iterations += 1;
                self.form_runs += round.len();
                let h: Vec<f64> = g.iter().map(|&x| x - self.s.threshold).collect();
                if iter == 0 {
                    self.h_origin = h[0];
                }
                let next = hlrf_step(&u, &h, self.s.form_step);
                match next {
                    // A missing metric or a flat gradient: sample around the last iterate.
                    None => {
                        self.design_point = u;
                        Phase::Sampling
                    }
                    Some(v) => {
                        let step = v.iter().zip(&u).map(|(a, b)| (a - b).powi(2)).sum::<f64>();
                        let norm = u.iter().map(|x| x * x).sum::<f64>().sqrt();
                        let converged = step.sqrt() <= 1e-4 * (1.0 + norm);
                        if converged || self.form_iterations >= self.s.max_form_iterations {
                            self.design_point = v;
                            Phase::Sampling
                        } else {
                            Phase::Form {
                                u: v,
                                iter: iter + 1,
                            }
                        }
                    }
                }
            }
            Phase::Sampling => {
                let c = &self.design_point;
                let half_sq = 0.5 * c.iter().map(|x| x * x).sum::<f64>();
                for (cand, &gi) in round.iter().zip(&g) {
                    if gi > self.s.threshold {
                        let dot: f64 = cand.z.iter().zip(c).map(|(a, b)| a * b).sum();
                        let w = (half_sq - dot).exp();
                        self.sum += w;
                        self.sum_sq += w * w;
                        self.failures += 1;
                    }
                }
                self.samples += round.len();
                let on_target = self
                    .s
                    .target_cov
                    .is_some_and(|t| self.failures >= MIN_HITS && self.cov() <= t);
                if on_target && self.samples < self.s.samples {
                    self.stopped_on_target = true;
                }
                if on_target || self.samples >= self.s.samples {
                    Phase::Done
                } else {
                    Phase::Sampling
                }
            }
            Phase::Done => unreachable!("fed after the end"),
        };
        for (cand, gi) in round.into_iter().zip(g) {
            let state = self.rows.len() as u64;
            self.rows.push(Row { cand, g: gi, state });
        }
    }

    fn cov(&self) -> f64 {
        let n = self.samples as f64;
        let mean = self.sum / n;
        if mean <= 0.0 || self.samples < 2 {
            return f64::INFINITY;
        }
        // The terms' sample variance, /(n − 1).
        let var = (self.sum_sq - n * mean * mean).max(0.0) / (n - 1.0);
        (var / n).sqrt() / mean
    }

    pub fn estimate(&self) -> ImportanceEstimate {
        let beta = self.design_point.iter().map(|x| x * x).sum::<f64>().sqrt();
        ImportanceEstimate {
            p_f: if self.samples > 0 {
                self.sum / self.samples as f64
            } else {
                f64::NAN
            },
            cov: self.cov(),
            design_point: self.design_point.clone(),
            beta_form: beta,
            p_form: if self.h_origin > 0.0 {
                phi(beta)
            } else {
                phi(-beta)
            },
            form_iterations: self.form_iterations,
            form_runs: self.form_runs,
            samples: self.samples,
            failures: self.failures,
            runs: self.rows.len(),
            stopped_on_target: self.stopped_on_target,
            complete: self.is_done(),
        }
    }
}

/// One HL-RF step from `u` given h at u (`h[0]`) and at its forward probes (`h[1..]`):
/// the nearest point to the origin of the linearised limit state; None where a value is
/// missing or the gradient vanishes.
pub fn hlrf_step(u: &[f64], h: &[f64], delta: f64) -> Option<Vec<f64>> {
    if h.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let grad: Vec<f64> = h[1..].iter().map(|&hk| (hk - h[0]) / delta).collect();
    let g2: f64 = grad.iter().map(|a| a * a).sum();
    if g2 <= 0.0 || !g2.is_finite() {
        return None;
    }
    let lambda = (grad.iter().zip(u).map(|(a, b)| a * b).sum::<f64>() - h[0]) / g2;
    Some(grad.iter().map(|a| lambda * a).collect())
}

/// Runs importance sampling of `metric` over standard-normal points to the end.
pub fn run_closure(s: ImportanceSettings, metric: impl Fn(&[f64]) -> f64) -> ImportanceEstimate {
    let mut d = Importance::new(s);
    while let Some(round) = d.next_round() {
        let g: Vec<f64> = round.iter().map(|c| metric(&c.z)).collect();
        d.feed(&g);
    }
    d.estimate()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(seed: u64) -> ImportanceSettings {
        ImportanceSettings {
            dims: 3,
            threshold: 4.75,
            samples: 1000,
            max_form_iterations: 20,
            form_step: 0.05,
            target_cov: None,
            seed,
        }
    }

    #[test]
    fn hlrf_lands_on_the_design_point_of_a_linear_limit_state_in_one_step() {
        // h = a·u − 3 with a = (1, 2, 2)/3 (unit): u* = 3a; forward differences are exact.
        let a = [1.0 / 3.0, 2.0 / 3.0, 2.0 / 3.0];
        let h = |u: &[f64]| u.iter().zip(&a).map(|(x, y)| x * y).sum::<f64>() - 3.0;
        let u0 = [0.5, -1.0, 0.2];
        let mut probes = vec![h(&u0)];
        for k in 0..3 {
            let mut v = u0;
            v[k] += 0.1;
            probes.push(h(&v));
        }
        let u1 = hlrf_step(&u0, &probes, 0.1).unwrap();
        for k in 0..3 {
            // Rounding of (h(u + δe) − h(u))/δ: ~1e−15/0.1.
            assert!((u1[k] - 3.0 * a[k]).abs() < 1e-12, "{u1:?}");
        }
        assert!(hlrf_step(&u0, &[1.0, 1.0, 1.0, 1.0], 0.1).is_none());
        assert!(hlrf_step(&u0, &[1.0, f64::NEG_INFINITY, 1.0, 1.0], 0.1).is_none());
    }

    #[test]
    fn linear_limit_state_at_beta_4_75_matches_phi_within_its_cov() {
        let truth = phi(-4.75);
        let e = run_closure(settings(3), |z| z.iter().sum::<f64>() / 3f64.sqrt());
        assert!((e.beta_form - 4.75).abs() < 1e-9, "β {}", e.beta_form);
        assert_eq!(e.form_runs, 8, "two HL-RF rounds of D + 1");
        // The analytic per-sample variance gives CoV 0.074 at n = 1000 (module comment); the
        // estimate's own CoV agrees within its sampling error (±~15 %), and P̂ is within 3.
        assert!((e.cov - 0.074).abs() < 0.02, "CoV {}", e.cov);
        assert!(
            (e.p_f - truth).abs() < 3.0 * e.cov * truth,
            "{} vs {truth}",
            e.p_f
        );
        assert_eq!(e.runs, 1008);
    }

    #[test]
    fn a_target_cov_stops_after_the_first_round_below_it() {
        let s = ImportanceSettings {
            samples: 5000,
            target_cov: Some(0.1),
            ..settings(5)
        };
        let e = run_closure(s, |z| z.iter().sum::<f64>() / 3f64.sqrt());
        assert!(e.stopped_on_target && e.cov <= 0.1);
        // CoV 0.074 at 1000 → ≈ 550 samples for 0.1: stopped at 500 or 750, well before 5000.
        assert!(
            e.samples <= 1000 && e.samples.is_multiple_of(SAMPLE_BLOCK),
            "{}",
            e.samples
        );
    }

    #[test]
    fn settings_are_checked() {
        let ok = settings(0);
        assert!(ok.check().is_ok());
        let field = |s: ImportanceSettings| s.check().unwrap_err().0;
        assert_eq!(field(ImportanceSettings { samples: 0, ..ok }), "samples");
        assert_eq!(
            field(ImportanceSettings {
                threshold: f64::NAN,
                ..ok
            }),
            "threshold"
        );
        assert_eq!(
            field(ImportanceSettings {
                form_step: 0.0,
                ..ok
            }),
            "form_step"
        );
        assert_eq!(
            field(ImportanceSettings {
                max_form_iterations: 0,
                ..ok
            }),
            "max_form_iterations"
        );
        assert_eq!(field(ImportanceSettings { dims: 0, ..ok }), "parameter");
    }
}
