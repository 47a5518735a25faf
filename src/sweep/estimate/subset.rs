//! Subset simulation (Au & Beck 2001, "Estimation of small failure probabilities in high
//! dimensions by subset simulation", Prob. Eng. Mech. 16): P_f = P(g > threshold) as a
//! product of conditional probabilities P(F_1) Π P(F_i | F_{i−1}), each about `p`, estimated
//! level by level in standard-normal space.
//!
//! Level 0 is plain Monte Carlo of `n` points. Each later level keeps the `n·p` highest
//! points of the one before (its threshold b_i is the lowest of them) as chain seeds and grows
//! each seed into a chain of `1/p` *new* states (the seed moves before anything counts, so a
//! level is n fresh points, as in Papaioannou et al. 2015 and OpenTURNS) by adaptive
//! conditional sampling (aCS; Papaioannou, Betz, Zwirglmaier & Straub 2015, "MCMC algorithms
//! for subset simulation", Prob. Eng. Mech. 41, Algorithm 5): the candidate
//! ξ_k = ρ_k z_k + σ_k w_k, w_k ~ N(0, 1), ρ_k = √(1 − σ_k²), leaves the standard normal
//! invariant, so it is kept iff g(ξ) ≥ b_i, else the chain stays. Every coordinate moves,
//! so no candidate equals its parent (none is evaluated twice). The spread is
//! σ_k = min(1, λ σ̂_k), σ̂_k the seeds' standard deviation in coordinate k; after each step
//! of all chains log λ moves by (â − 0.44)/√j (â that step's acceptance rate, j the step),
//! towards the acceptance rate 0.44 that the paper finds best; λ starts at 0.6 and carries
//! over from one level to the next. A level is done when at least `n·p` of its points
//! exceed the threshold (or at `max_levels`).
//!
//! The CoV is Au & Beck's per level, δ_i² = (1 − p_i)/(n p_i) (1 + γ_i) with γ_i from the
//! chains' indicator correlations (their eq. 29), combined as [`combined_cov`] explains.
//!
//! The driver is a pure function of the settings and the metric values fed back to it: it
//! hands out one round of candidates (all of level 0, or one step of every chain), takes
//! their metrics, and so on. Every random number comes from a ChaCha20 stream per
//! (level, chain), and λ from the rows before, so any evaluation order, thread count or a
//! replay of stored rows (`--resume`, `report`) gives the same candidates bit for bit.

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
    /// `--target-cov`: independent simulations (replicas) are run until the CoV of their
    /// mean is at or below it, at most [`MAX_REPLICAS`] (None: one simulation).
    pub target_cov: Option<f64>,
    pub seed: u64,
}

/// The most replicas a target CoV runs.
pub const MAX_REPLICAS: usize = 64;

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

/// The acceptance rate aCS steers its spread towards (Papaioannou et al. 2015, §4.2).
pub const TARGET_ACCEPTANCE: f64 = 0.44;
/// λ of the first level (Papaioannou et al. 2015: 0.6).
pub const INITIAL_SCALE: f64 = 0.6;

/// One point to evaluate.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    pub level: u32,
    pub chain: u32,
    /// 0 on level 0; 1 ..= 1/p for the states of a chain (its seed is a row of the level
    /// before, never a candidate).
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
    /// The level's number over the whole run (a replica's levels follow the one before's).
    pub level: u32,
    /// The independent simulation it belongs to (0 without a target CoV).
    pub replica: u32,
    /// The level's conditioning threshold b_i (None on level 0: unconditional).
    pub conditioning: Option<f64>,
    /// The next level's threshold (None on the final level).
    pub next_threshold: Option<f64>,
    /// Its points (n) and new evaluations (n: every point is new).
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
    /// aCS's scale λ at the level's start and end (None on level 0).
    pub scale_start: Option<f64>,
    pub scale_end: Option<f64>,
}

/// One complete simulation of a run with a target CoV.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ReplicaEstimate {
    pub p_f: f64,
    pub cov: f64,
    pub cov_uncorrelated: f64,
    pub cov_bootstrap: f64,
    pub runs: usize,
}

/// The estimate so far.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// Π p_i (with replicas: their mean).
    pub p_f: f64,
    /// The reported CoV ([`combined_cov`]).
    pub cov: f64,
    /// √Σ δ_i²: the levels taken as uncorrelated (Au & Beck's lower estimate).
    pub cov_uncorrelated: f64,
    /// The bootstrap over lineages ([`lineage_bootstrap_cov`]).
    pub cov_bootstrap: f64,
    /// Σ δ_i: the levels taken as fully correlated (Au & Beck's upper bound).
    pub cov_correlated_bound: f64,
    pub levels: Vec<LevelSummary>,
    /// The complete simulations (one without a target CoV).
    pub replicas: Vec<ReplicaEstimate>,
    pub runs: usize,
    /// Whether the last level of every replica reached the threshold (else max_levels
    /// stopped it).
    pub converged: bool,
    pub complete: bool,
}

/// Bootstrap resamples of the lineage bootstrap (its CoV known to ≈ 1/√(2B) = 3.5 %).
pub const BOOTSTRAP_RESAMPLES: usize = 400;

/// The reported CoV of P_f = Π p_i: the larger of Au & Beck's Σ δ_i² (their eq. 33, the
/// levels taken as uncorrelated) and the lineage bootstrap ([`lineage_bootstrap_cov`]).
///
/// Au & Beck bound δ² between Σ δ_i² and (Σ δ_i)² (fully correlated levels). The seed study
/// (examples/rare_seed_study.rs, 200 seeds, docs/sweeps.md) finds Σ δ_i² within 1.3× of the
/// real scatter on a linear limit state but 0.63× on a two-mode one, where chains cannot
/// cross between the modes and each level inherits the previous level's share of them; the
/// full bound over-covers by up to √m. The bootstrap over lineages sees that inheritance.
pub fn combined_cov(uncorrelated: f64, bootstrap: f64) -> f64 {
    uncorrelated.max(bootstrap)
}

/// One level's points grouped by lineage: per root (a chain of the first conditional
/// level, whose descendants every later chain is), its points and those above the level's
/// next threshold (or the failure threshold on the last level). Level 0 has one group.
#[derive(Debug, Clone, PartialEq)]
struct LevelLineages {
    points: Vec<u32>,
    hits: Vec<u32>,
}

/// The CoV of Π p_i by a bootstrap over lineages: each resample draws the first
/// conditional level's chains with replacement, and every later level's points come with
/// the chains they descend from, so a resample that draws more chains of one failure mode
/// carries that share through all the levels, as a rerun would; the thresholds are held at
/// their values; level 0's points are resampled on their own (iid). Deterministic (its own
/// ChaCha20 stream from `seed`).
fn lineage_bootstrap_cov(levels: &[LevelLineages], seed: u64) -> f64 {
    let Some(first) = levels.first() else {
        return f64::INFINITY;
    };
    let estimate = |w: &[u32], l0: f64| -> f64 {
        let mut p = l0;
        for l in &levels[1..] {
            let (mut h, mut n) = (0u64, 0u64);
            for (r, &wr) in w.iter().enumerate() {
                h += wr as u64 * l.hits[r] as u64;
                n += wr as u64 * l.points[r] as u64;
            }
            p *= if n > 0 { h as f64 / n as f64 } else { 0.0 };
        }
        p
    };
    let (n0, h0) = (first.points[0], first.hits[0]);
    let roots = levels.get(1).map_or(0, |l| l.points.len());
    let p_hat = estimate(&vec![1; roots], h0 as f64 / n0 as f64);
    if p_hat <= 0.0 {
        return f64::INFINITY;
    }
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    let mut w = vec![0u32; roots];
    let (mut sum, mut sum_sq) = (0.0, 0.0);
    let f0 = h0 as f64 / n0 as f64;
    for _ in 0..BOOTSTRAP_RESAMPLES {
        let k0 = (0..n0).filter(|_| open_unit(&mut rng) < f0).count();
        w.iter_mut().for_each(|x| *x = 0);
        for _ in 0..roots {
            w[((open_unit(&mut rng) * roots as f64) as usize).min(roots - 1)] += 1;
        }
        let p = estimate(&w, k0 as f64 / n0 as f64);
        sum += p;
        sum_sq += p * p;
    }
    let b = BOOTSTRAP_RESAMPLES as f64;
    let mean = sum / b;
    ((sum_sq - b * mean * mean).max(0.0) / (b - 1.0)).sqrt() / p_hat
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
    /// The level being run (numbered over the whole run), and the current replica's
    /// level 0 and first row.
    level: u32,
    replica_level0: u32,
    replica_row0: usize,
    replicas: Vec<ReplicaEstimate>,
    /// The current replica's levels by lineage, and each current chain's root.
    lineages: Vec<LevelLineages>,
    chain_root: Vec<u32>,
    /// Level ≥ 1: the conditioning threshold, each chain's current state row and stream,
    /// the next step (1 ..= 1/p), accepted moves of the level and of the step.
    b: f64,
    current: Vec<u64>,
    rngs: Vec<ChaCha20Rng>,
    step: u32,
    accepted: usize,
    accepted_step: usize,
    /// aCS: the scale λ now and at the level's start, and the seeds' spread σ̂_k.
    scale: f64,
    scale_start: f64,
    seed_spread: Vec<f64>,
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
            replica_level0: 0,
            replica_row0: 0,
            replicas: Vec::new(),
            lineages: Vec::new(),
            chain_root: Vec::new(),
            b: f64::NEG_INFINITY,
            current: Vec::new(),
            rngs: Vec::new(),
            step: 0,
            accepted: 0,
            accepted_step: 0,
            scale: INITIAL_SCALE,
            scale_start: INITIAL_SCALE,
            seed_spread: Vec::new(),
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

    /// The levels closed so far (all replicas).
    pub fn levels(&self) -> &[LevelSummary] {
        &self.levels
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
        let round: Vec<Candidate> = if self.level == self.replica_level0 {
            (0..self.s.samples_per_level as u32)
                .map(|j| {
                    let seed = stream_seed(self.s.seed, self.level, j);
                    let mut rng = ChaCha20Rng::seed_from_u64(seed);
                    Candidate {
                        level: self.level,
                        chain: j,
                        step: 0,
                        parent: None,
                        seed,
                        z: (0..self.s.dims).map(|_| std_normal(&mut rng)).collect(),
                    }
                })
                .collect()
        } else {
            // aCS spreads: σ_k = min(1, λ σ̂_k), ρ_k = √(1 − σ_k²) (Papaioannou et al. eq. 27).
            let sigma: Vec<f64> = self
                .seed_spread
                .iter()
                .map(|&s| (self.scale * s).min(1.0))
                .collect();
            (0..self.current.len())
                .map(|c| {
                    let from = self.current[c];
                    let rng = &mut self.rngs[c];
                    let z = self.rows[from as usize]
                        .cand
                        .z
                        .iter()
                        .zip(&sigma)
                        .map(|(&zk, &sk)| (1.0 - sk * sk).sqrt() * zk + sk * std_normal(rng))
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
        self.accepted_step = 0;
        for (c, (cand, &g)) in round.into_iter().zip(metrics).enumerate() {
            let g = if g.is_nan() { f64::NEG_INFINITY } else { g };
            let index = self.rows.len() as u64;
            let state = if cand.step == 0 {
                index
            } else if g >= self.b {
                self.accepted_step += 1;
                self.current[c] = index;
                index
            } else {
                self.current[c]
            };
            self.rows.push(Row { cand, g, state });
        }
        if self.level == self.replica_level0 {
            let states: Vec<u64> = (self.replica_row0 as u64..self.rows.len() as u64).collect();
            self.close_level(&states, 1);
            return;
        }
        self.accepted += self.accepted_step;
        // Adapt λ after every step of all chains (Papaioannou et al. Algorithm 5, with the
        // chains' step j as the adaptation index): log λ += (â − a*)/√j.
        let rate = self.accepted_step as f64 / self.current.len() as f64;
        self.scale =
            (self.scale.ln() + (rate - TARGET_ACCEPTANCE) / (self.step as f64).sqrt()).exp();
        if self.step as usize == self.s.chain_len() {
            // Each chain's states after each step, chain-major.
            let len = self.s.chain_len();
            let chains = self.current.len();
            let start = self.rows.len() - chains * len;
            let mut states = Vec::with_capacity(chains * len);
            for c in 0..chains {
                for l in 0..len {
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
        let depth = (self.level - self.replica_level0) as usize;
        let last = failures >= nc || depth + 1 >= self.s.max_levels;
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
        let conditional = depth > 0;
        let gam = if conditional {
            gamma(&ind, n / len, len)
        } else {
            0.0
        };
        let cov = if p > 0.0 {
            ((1.0 - p) / (n as f64 * p) * (1.0 + gam)).sqrt()
        } else {
            f64::INFINITY
        };
        // The level's points by lineage (chain-major: chain c's are states[c·len ..]).
        let groups = if conditional { nc } else { 1 };
        let mut lin = LevelLineages {
            points: vec![0; groups],
            hits: vec![0; groups],
        };
        for (i, &hit) in ind.iter().enumerate() {
            let r = if conditional {
                self.chain_root[i / len] as usize
            } else {
                0
            };
            lin.points[r] += 1;
            lin.hits[r] += hit as u32;
        }
        self.lineages.push(lin);
        self.levels.push(LevelSummary {
            level: self.level,
            replica: self.replicas.len() as u32,
            conditioning: conditional.then_some(self.b),
            next_threshold: next,
            points: n,
            runs: n,
            failures,
            p,
            gamma: gam,
            cov,
            acceptance: conditional.then(|| self.accepted as f64 / n as f64),
            scale_start: conditional.then_some(self.scale_start),
            scale_end: conditional.then_some(self.scale),
        });
        match next {
            None => {
                let own = &self.levels[self.levels.len() - depth - 1..];
                let unc = own.iter().map(|l| l.cov * l.cov).sum::<f64>().sqrt();
                let boot = self.bootstrap();
                self.replicas.push(ReplicaEstimate {
                    p_f: own.iter().map(|l| l.p).product(),
                    cov: combined_cov(unc, boot),
                    cov_uncorrelated: unc,
                    cov_bootstrap: boot,
                    runs: self.rows.len() - self.replica_row0,
                });
                self.converged = (self.replicas.len() == 1 || self.converged) && failures >= nc;
                let more = self.s.target_cov.is_some_and(|t| {
                    self.replicas.len() < MAX_REPLICAS && replicas_cov(&self.replicas) > t
                });
                if more {
                    // A fresh simulation: its streams are those of its (new) level numbers.
                    self.level += 1;
                    self.replica_level0 = self.level;
                    self.replica_row0 = self.rows.len();
                    self.b = f64::NEG_INFINITY;
                    self.step = 0;
                    self.lineages.clear();
                    self.chain_root.clear();
                } else {
                    self.done = true;
                }
            }
            Some(b) => {
                self.level += 1;
                self.b = b;
                self.current = order[..nc].iter().map(|&i| states[i]).collect();
                // Lineages: the first conditional level's chains are the roots.
                self.chain_root = if conditional {
                    order[..nc]
                        .iter()
                        .map(|&i| self.chain_root[i / len])
                        .collect()
                } else {
                    (0..nc as u32).collect()
                };
                self.seed_spread = (0..self.s.dims)
                    .map(|k| {
                        let z: Vec<f64> = self
                            .current
                            .iter()
                            .map(|&r| self.rows[r as usize].cand.z[k])
                            .collect();
                        spread(&z)
                    })
                    .collect();
                self.rngs = (0..nc as u32)
                    .map(|c| ChaCha20Rng::seed_from_u64(stream_seed(self.s.seed, self.level, c)))
                    .collect();
                self.step = 1;
                self.accepted = 0;
                self.scale_start = self.scale;
            }
        }
    }

    /// The lineage bootstrap's CoV of the current replica's levels so far.
    fn bootstrap(&self) -> f64 {
        let seed = stream_seed(self.s.seed ^ 0xB007_0000_0000_0000, self.replica_level0, 0);
        lineage_bootstrap_cov(&self.lineages, seed)
    }

    /// Whether the rows so far end a replica (and another would start): where a replay
    /// of a run stopped on its target CoV ends.
    pub fn at_replica_start(&self) -> bool {
        !self.replicas.is_empty() && self.rows.len() == self.replica_row0 && !self.done
    }

    /// P_f and its CoV: over the levels closed so far while the first simulation runs, then
    /// the mean of the complete replicas.
    pub fn estimate(&self) -> Estimate {
        let first: Vec<&LevelSummary> = self.levels.iter().take_while(|l| l.replica == 0).collect();
        let full = first.iter().map(|l| l.cov).sum();
        let (p_f, cov, unc, boot, full) = match self.replicas.as_slice() {
            [] => {
                let unc = first.iter().map(|l| l.cov * l.cov).sum::<f64>().sqrt();
                let boot = self.bootstrap();
                let p = first.iter().map(|l| l.p).product();
                (p, combined_cov(unc, boot), unc, boot, full)
            }
            [r] => (r.p_f, r.cov, r.cov_uncorrelated, r.cov_bootstrap, full),
            all => {
                let p = all.iter().map(|x| x.p_f).sum::<f64>() / all.len() as f64;
                let c = replicas_cov(all);
                (p, c, c, c, c)
            }
        };
        Estimate {
            p_f,
            cov,
            cov_uncorrelated: unc,
            cov_bootstrap: boot,
            cov_correlated_bound: full,
            levels: self.levels.clone(),
            replicas: self.replicas.clone(),
            runs: self.rows.len(),
            converged: self.converged,
            complete: self.done,
        }
    }
}

/// The CoV of the mean of independent replicas: each one's CoV is an estimate of the same
/// relative error (their P_f differ by sampling only), so Var(mean) ≈ (mean CoV · P̄)²/R:
/// mean CoV / √R. (Their own P_f · CoV would weight high estimates more, biasing the stop.)
fn replicas_cov(r: &[ReplicaEstimate]) -> f64 {
    let n = r.len() as f64;
    r.iter().map(|x| x.cov).sum::<f64>() / n / n.sqrt()
}

/// The seeds' sample standard deviation in one coordinate, σ̂_k of aCS (1 for a single
/// seed, where it is undefined: the unconditional spread).
fn spread(z: &[f64]) -> f64 {
    if z.len() < 2 {
        return 1.0;
    }
    let m = z.iter().sum::<f64>() / z.len() as f64;
    let v = z.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (z.len() - 1) as f64;
    v.sqrt()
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
            target_cov: None,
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
