//! Subset simulation (Au & Beck 2001, "Estimation of small failure probabilities in high
//! dimensions by subset simulation", Prob. Eng. Mech. 16): P_f = P(g > threshold) as a
//! product of conditional probabilities P(F_1) Π P(F_i | F_{i−1}), each about `p`, estimated
//! level by level in standard-normal space.
//!
//! Level 0 is plain Monte Carlo of `n` points. Each later level keeps the `n·p` highest
//! points of the one before (its threshold b_i is the lowest of them) as chain seeds and grows
//! each seed into a chain of `1/p` states by the modified (component-wise) Metropolis
//! algorithm: each coordinate's candidate ξ_k = z_k + N(0, 1) is kept with probability
//! min(1, φ(ξ_k)/φ(z_k)), and the whole candidate only if g(candidate) ≥ b_i, else the chain
//! stays. A level is done when at least `n·p` of its points exceed the threshold (or at
//! `max_levels`).
//!
//! The driver is a pure function of the settings and the metric values fed back to it: it
//! hands out one round of candidates (all of level 0, or one step of every chain), takes
//! their metrics, and so on. Every random number comes from a ChaCha20 stream per
//! (level, chain), so any evaluation order, thread count or a replay of stored rows
//! (`--resume`, `report`) gives the same candidates bit for bit.

pub use super::uq_math::phi;
use super::uq_math::{open_unit, phi_inv};
use rand::SeedableRng;
use rand_chacha::ChaCha20Rng;
use serde::Serialize;

/// The settings of one subset simulation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SubsetSettings {
    /// Standard-normal dimensions (the random parameters).
    pub dims: usize,
    /// Points per level, n.
    pub samples_per_level: usize,
    /// The conditional probability of each intermediate level, p ∈ (0, 0.5].
    pub level_probability: f64,
    /// Failure: metric > threshold.
    pub threshold: f64,
    /// The last level run even if it has fewer than n·p failures.
    pub max_levels: usize,
    pub seed: u64,
}

impl SubsetSettings {
    /// Chains per level, n·p (the spec checks that it is a whole number ≥ 1).
    pub fn chains(&self) -> usize {
        (self.samples_per_level as f64 * self.level_probability).round() as usize
    }

    /// States per chain (the seed included), 1/p.
    pub fn chain_len(&self) -> usize {
        self.samples_per_level / self.chains()
    }

    /// Why these settings cannot run: (field, reason).
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        let p = self.level_probability;
        if !(p > 0.0 && p <= 0.5) {
            return Err(("level_probability", format!("must be in (0, 0.5], got {p}")));
        }
        let n = self.samples_per_level;
        let np = n as f64 * p;
        let chains = np.round();
        if chains < 1.0
            || (np - chains).abs() > 1e-9 * np.max(1.0)
            || !n.is_multiple_of(chains as usize)
        {
            return Err((
                "samples_per_level",
                format!(
                    "{n} × level_probability {p} = {np} chains: must be a whole number ≥ 1 that divides {n} (whole chains of 1/p states)"
                ),
            ));
        }
        if self.threshold.is_nan() {
            return Err(("threshold", "must be a number, got NaN".into()));
        }
        if self.dims == 0 {
            return Err((
                "parameter",
                "subset simulation needs at least one random parameter (fixed ones are not dimensions)".into(),
            ));
        }
        Ok(())
    }
}

/// One point to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub level: u32,
    pub chain: u32,
    /// 0 for level 0 and for a chain's seed (never a candidate); 1.. for chain steps.
    pub step: u32,
    /// The row whose state the candidate was proposed from (None on level 0).
    pub parent: Option<u64>,
    /// The seed of its (level, chain) stream.
    pub seed: u64,
    /// Standard-normal coordinates.
    pub z: Vec<f64>,
}

/// An evaluated candidate: a results row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub cand: Candidate,
    /// The metric (−∞ where it is missing: a failed or invalid deployment never exceeds).
    pub g: f64,
    /// The row holding its chain's state after this step: itself if accepted (or on level
    /// 0), else the state it was proposed from.
    pub state: u64,
}

/// The figures of one level.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelSummary {
    pub level: u32,
    /// The level's conditioning threshold b_i (None on level 0: unconditional).
    pub conditioning: Option<f64>,
    /// The next level's threshold (None on the final level).
    pub next_threshold: Option<f64>,
    /// Its points (n) and new evaluations (n on level 0, n − n·p after).
    pub points: usize,
    pub runs: usize,
    /// Points whose metric exceeds the failure threshold.
    pub failures: usize,
    /// The conditional probability estimate p_i.
    pub p: f64,
    /// The chain correlation factor γ_i of Au & Beck's eq. (29) (0 on level 0).
    pub gamma: f64,
    /// The CoV of p_i, √((1 − p_i)/(n p_i) (1 + γ_i)).
    pub cov: f64,
    /// Accepted chain moves / chain steps (None on level 0).
    pub acceptance: Option<f64>,
}

/// The estimate so far.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Π p_i.
    pub p_f: f64,
    /// √Σ δ_i² (Au & Beck's estimate, levels taken as uncorrelated: a lower bound).
    pub cov: f64,
    pub levels: Vec<LevelSummary>,
    pub runs: usize,
    /// Whether the last level reached the threshold (else max_levels stopped it).
    pub converged: bool,
    pub complete: bool,
}

fn splitmix64(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The seed of the stream of (level, chain): the `seed` column of its rows.
pub fn stream_seed(sweep_seed: u64, level: u32, chain: u32) -> u64 {
    splitmix64(
        splitmix64(sweep_seed ^ 0x5b5e_7000_0000_0000)
            ^ ((level as u64) << 32 | chain as u64).wrapping_mul(0xD6E8_FEB8_6659_FD93),
    )
}

fn std_normal(rng: &mut ChaCha20Rng) -> f64 {
    phi_inv(open_unit(rng))
}

/// The chain correlation factor γ of Au & Beck (2001) eq. (29)–(31), from the failure
/// indicators of `chains` chains of `len` states each (`ind[c * len + l]`).
pub fn gamma(ind: &[bool], chains: usize, len: usize) -> f64 {
    let n = chains * len;
    let p = ind.iter().filter(|&&b| b).count() as f64 / n as f64;
    let r0 = p * (1.0 - p);
    if r0 <= 0.0 {
        return 0.0;
    }
    let mut g = 0.0;
    for k in 1..len {
        let mut s = 0.0;
        for c in 0..chains {
            for l in 0..len - k {
                if ind[c * len + l] && ind[c * len + l + k] {
                    s += 1.0;
                }
            }
        }
        let r = s / (n - k * chains) as f64 - p * p;
        g += 2.0 * (1.0 - k as f64 / len as f64) * r / r0;
    }
    g
}

/// The driver: hands out rounds of candidates and takes their metrics back.
pub struct Subset {
    s: SubsetSettings,
    rows: Vec<Row>,
    levels: Vec<LevelSummary>,
    level: u32,
    /// Level ≥ 1: the conditioning threshold, each chain's seed row, current state row and
    /// stream, the next step, and accepted moves.
    b: f64,
    seeds: Vec<u64>,
    current: Vec<u64>,
    rngs: Vec<ChaCha20Rng>,
    step: u32,
    accepted: usize,
    /// The candidates handed out and not yet fed back.
    pending: Option<Vec<Candidate>>,
    done: bool,
    converged: bool,
}

impl Subset {
    /// `s` must pass [`SubsetSettings::check`].
    pub fn new(s: SubsetSettings) -> Subset {
        Subset {
            s,
            rows: Vec::new(),
            levels: Vec::new(),
            level: 0,
            b: f64::NEG_INFINITY,
            seeds: Vec::new(),
            current: Vec::new(),
            rngs: Vec::new(),
            step: 0,
            accepted: 0,
            pending: None,
            done: false,
            converged: false,
        }
    }

    pub fn rows(&self) -> &[Row] {
        &self.rows
    }

    pub fn is_done(&self) -> bool {
        self.done
    }

    /// The next round's candidates (their rows will be numbered from `rows().len()`), or
    /// None when the simulation is done. Calling it again before [`Subset::feed`] returns the
    /// same round.
    pub fn next_round(&mut self) -> Option<Vec<Candidate>> {
        if self.done {
            return None;
        }
        if let Some(p) = &self.pending {
            return Some(p.clone());
        }
        let round: Vec<Candidate> = if self.level == 0 {
            (0..self.s.samples_per_level as u32)
                .map(|j| {
                    let seed = stream_seed(self.s.seed, 0, j);
                    let mut rng = ChaCha20Rng::seed_from_u64(seed);
                    Candidate {
                        level: 0,
                        chain: j,
                        step: 0,
                        parent: None,
                        seed,
                        z: (0..self.s.dims).map(|_| std_normal(&mut rng)).collect(),
                    }
                })
                .collect()
        } else {
            (0..self.current.len())
                .map(|c| {
                    let from = self.current[c];
                    let rng = &mut self.rngs[c];
                    let z = self.rows[from as usize]
                        .cand
                        .z
                        .iter()
                        .map(|&zk| {
                            // Both draws always, so the stream does not depend on the outcome.
                            let xi = zk + std_normal(rng);
                            let u = open_unit(rng);
                            let ratio = (-0.5 * (xi * xi - zk * zk)).exp();
                            if u < ratio {
                                xi
                            } else {
                                zk
                            }
                        })
                        .collect();
                    Candidate {
                        level: self.level,
                        chain: c as u32,
                        step: self.step,
                        parent: Some(from),
                        seed: stream_seed(self.s.seed, self.level, c as u32),
                        z,
                    }
                })
                .collect()
        };
        self.pending = Some(round.clone());
        Some(round)
    }

    /// The metrics of the round [`Subset::next_round`] gave, in its order (NaN: missing).
    pub fn feed(&mut self, metrics: &[f64]) {
        let round = self.pending.take().expect("feed after next_round");
        assert_eq!(round.len(), metrics.len(), "one metric per candidate");
        for (c, (cand, &g)) in round.into_iter().zip(metrics).enumerate() {
            let g = if g.is_nan() { f64::NEG_INFINITY } else { g };
            let index = self.rows.len() as u64;
            let state = if cand.level == 0 {
                index
            } else if g >= self.b {
                self.accepted += 1;
                self.current[c] = index;
                index
            } else {
                self.current[c]
            };
            self.rows.push(Row { cand, g, state });
        }
        if self.level == 0 {
            let states: Vec<u64> = (0..self.rows.len() as u64).collect();
            self.close_level(&states, 1);
        } else if self.step as usize + 1 == self.s.chain_len() {
            // Each chain's states: its seed, then the state after each step.
            let len = self.s.chain_len();
            let chains = self.current.len();
            let start = self.rows.len() - chains * (len - 1);
            let mut states = Vec::with_capacity(chains * len);
            for c in 0..chains {
                states.push(self.seeds[c]);
                for l in 0..len - 1 {
                    states.push(self.rows[start + l * chains + c].state);
                }
            }
            self.close_level(&states, len);
        } else {
            self.step += 1;
        }
    }

    /// Ends the current level over its points `states` (chain-major, `len` per chain).
    fn close_level(&mut self, states: &[u64], len: usize) {
        let n = states.len();
        let nc = self.s.chains();
        let g = |r: u64| self.rows[r as usize].g;
        let failures = states.iter().filter(|&&r| g(r) > self.s.threshold).count();
        // Rank by metric, highest first; ties by position (deterministic).
        let mut order: Vec<usize> = (0..n).collect();
        order.sort_by(|&a, &b| g(states[b]).total_cmp(&g(states[a])).then(a.cmp(&b)));
        let last = failures >= nc || self.level as usize + 1 >= self.s.max_levels;
        let (p, ind, next): (f64, Vec<bool>, Option<f64>) = if last {
            let ind = states.iter().map(|&r| g(r) > self.s.threshold).collect();
            (failures as f64 / n as f64, ind, None)
        } else {
            let mut ind = vec![false; n];
            for &i in &order[..nc] {
                ind[i] = true;
            }
            (nc as f64 / n as f64, ind, Some(g(states[order[nc - 1]])))
        };
        let gam = if self.level == 0 {
            0.0
        } else {
            gamma(&ind, n / len, len)
        };
        let cov = if p > 0.0 {
            ((1.0 - p) / (n as f64 * p) * (1.0 + gam)).sqrt()
        } else {
            f64::INFINITY
        };
        let steps = (n / len) * (len - 1);
        self.levels.push(LevelSummary {
            level: self.level,
            conditioning: (self.level > 0).then_some(self.b),
            next_threshold: next,
            points: n,
            runs: if self.level == 0 { n } else { steps },
            failures,
            p,
            gamma: gam,
            cov,
            acceptance: (self.level > 0).then(|| self.accepted as f64 / steps as f64),
        });
        match next {
            None => {
                self.done = true;
                self.converged = failures >= nc;
            }
            Some(b) => {
                self.level += 1;
                self.b = b;
                self.seeds = order[..nc].iter().map(|&i| states[i]).collect();
                self.current = self.seeds.clone();
                self.rngs = (0..nc as u32)
                    .map(|c| ChaCha20Rng::seed_from_u64(stream_seed(self.s.seed, self.level, c)))
                    .collect();
                self.step = 1;
                self.accepted = 0;
            }
        }
    }

    /// P_f = Π p_i and its CoV over the levels closed so far.
    pub fn estimate(&self) -> Estimate {
        Estimate {
            p_f: self.levels.iter().map(|l| l.p).product(),
            cov: self
                .levels
                .iter()
                .map(|l| l.cov * l.cov)
                .sum::<f64>()
                .sqrt(),
            levels: self.levels.clone(),
            runs: self.rows.len(),
            converged: self.converged,
            complete: self.done,
        }
    }
}

/// Runs a subset simulation of `metric` over standard-normal points to the end.
pub fn run_closure(s: SubsetSettings, metric: impl Fn(&[f64]) -> f64) -> Estimate {
    let mut sub = Subset::new(s);
    while let Some(round) = sub.next_round() {
        let g: Vec<f64> = round.iter().map(|c| metric(&c.z)).collect();
        sub.feed(&g);
    }
    sub.estimate()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(beta: f64, seed: u64) -> SubsetSettings {
        SubsetSettings {
            dims: 3,
            samples_per_level: 1000,
            level_probability: 0.1,
            threshold: beta,
            max_levels: 20,
            seed,
        }
    }

    /// g = Σ z_k / √D ~ N(0, 1): P(g > β) = Φ(−β).
    fn linear(z: &[f64]) -> f64 {
        z.iter().sum::<f64>() / (z.len() as f64).sqrt()
    }

    #[test]
    fn linear_limit_state_matches_phi_of_minus_beta() {
        for beta in [3.0, 4.0, 4.75] {
            let e = run_closure(settings(beta, 11), linear);
            let truth = phi(-beta);
            // Within 3 estimated CoVs (the estimator's own error bar; its O(1/n) bias is far
            // below that at n = 1000).
            assert!(
                (e.p_f - truth).abs() < 3.0 * e.cov * truth,
                "β {beta}: {} vs {truth} (CoV {})",
                e.p_f,
                e.cov
            );
            assert!(e.converged && e.complete);
        }
    }

    #[test]
    fn gamma_of_independent_and_of_stuck_chains() {
        // Chains that never move repeat their seed's indicator: ρ(k) = 1 for all k, so
        // γ = 2 Σ_{k=1}^{L−1} (1 − k/L) = L − 1.
        let len = 10;
        let ind: Vec<bool> = (0..20)
            .flat_map(|c| std::iter::repeat_n(c % 4 == 0, len))
            .collect();
        assert!((gamma(&ind, 20, len) - (len as f64 - 1.0)).abs() < 1e-12);
        // Alternating indicators inside a chain with p = 1/2 give ρ(k) = (−1)^k exactly.
        let ind: Vec<bool> = (0..8).flat_map(|_| (0..4).map(|l| l % 2 == 0)).collect();
        // 2[(1 − 1/4)(−1) + (1 − 2/4)(1) + (1 − 3/4)(−1)] = −1
        assert!((gamma(&ind, 8, 4) + 1.0).abs() < 1e-12);
    }

    #[test]
    fn a_round_replayed_gives_the_same_candidates() {
        let s = settings(3.0, 5);
        let mut a = Subset::new(s);
        let mut b = Subset::new(s);
        for _ in 0..4 {
            let ra = a.next_round().unwrap();
            assert_eq!(a.next_round().unwrap(), ra);
            let rb = b.next_round().unwrap();
            assert_eq!(ra, rb);
            let g: Vec<f64> = ra.iter().map(|c| linear(&c.z)).collect();
            a.feed(&g);
            b.feed(&g);
        }
    }

    #[test]
    fn settings_are_checked() {
        let ok = settings(3.0, 0);
        assert!(ok.check().is_ok());
        let field = |s: SubsetSettings| s.check().unwrap_err().0;
        for p in [0.0, 0.6, -0.1, f64::NAN] {
            assert_eq!(
                field(SubsetSettings {
                    level_probability: p,
                    ..ok
                }),
                "level_probability"
            );
        }
        // 1000 × 0.3 = 300 chains do not divide 1000; 5 × 0.1 = 0.5 chains.
        for (n, p) in [(1000, 0.3), (5, 0.1), (1001, 0.1)] {
            let s = SubsetSettings {
                samples_per_level: n,
                level_probability: p,
                ..ok
            };
            assert_eq!(field(s), "samples_per_level");
        }
        assert_eq!(
            field(SubsetSettings {
                threshold: f64::NAN,
                ..ok
            }),
            "threshold"
        );
        assert_eq!(field(SubsetSettings { dims: 0, ..ok }), "parameter");
    }
}
