//! `--shard K/N`: which slice of a sweep's samples one process runs (given, or from a Slurm
//! job array or a Kubernetes Indexed Job).

use crate::sweep::error::SweepError;
use std::str::FromStr;

/// The K-th (0-based) of N disjoint slices of a sweep: samples K, K+N, K+2N, … (strided, so
/// slices of a grid sweep cost about the same).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub k: u64,
    pub n: u64,
}

impl Shard {
    pub const WHOLE: Shard = Shard { k: 0, n: 1 };

    /// Number of samples of a sweep of `samples` in this shard.
    pub fn len(&self, samples: u64) -> u64 {
        if self.k >= samples {
            0
        } else {
            (samples - self.k - 1) / self.n + 1
        }
    }

    pub fn is_empty(&self, samples: u64) -> bool {
        self.len(samples) == 0
    }

    /// The sample index at position `pos` of this shard.
    pub fn index(&self, pos: u64) -> u64 {
        self.k + pos * self.n
    }

    pub fn label(&self) -> Option<String> {
        (self.n > 1).then(|| format!("{}/{}", self.k, self.n))
    }
}

impl FromStr for Shard {
    type Err = SweepError;
    /// "K/N" with 0 ≤ K < N.
    fn from_str(s: &str) -> Result<Shard, SweepError> {
        let bad = || SweepError::spec("--shard", format!("`{s}` is not K/N with 0 ≤ K < N"));
        let (k, n) = s.split_once('/').ok_or_else(bad)?;
        let k: u64 = k.trim().parse().map_err(|_| bad())?;
        let n: u64 = n.trim().parse().map_err(|_| bad())?;
        if n == 0 || k >= n {
            return Err(bad());
        }
        Ok(Shard { k, n })
    }
}

/// The variable that states the shard count of a Kubernetes Indexed Job (its
/// `completions`, which Kubernetes does not put in the environment itself).
pub const SHARDS_ENV: &str = "CABLESWEEP_SHARDS";

impl Shard {
    /// `--shard auto`: K/N from a Slurm job array (`SLURM_ARRAY_TASK_ID` with
    /// `SLURM_ARRAY_TASK_COUNT`, or `_MIN`/`_MAX`; the array must be contiguous with step 1)
    /// or a Kubernetes Indexed Job (`JOB_COMPLETION_INDEX` with [`SHARDS_ENV`]). Returns the
    /// shard and where it came from.
    pub fn from_env(var: impl Fn(&str) -> Option<String>) -> Result<(Shard, String), SweepError> {
        let bad = |r: String| SweepError::spec("--shard", format!("auto: {r}"));
        let num = |name: &str| -> Result<Option<u64>, SweepError> {
            match var(name) {
                None => Ok(None),
                Some(v) => v
                    .trim()
                    .parse::<u64>()
                    .map(Some)
                    .map_err(|_| bad(format!("{name}=`{v}` is not a non-negative integer"))),
            }
        };
        let shard = |k: u64, n: u64, from: String| {
            if n == 0 || k >= n {
                Err(bad(format!("{from} gives shard {k}/{n}, outside 0..{n}")))
            } else {
                Ok((Shard { k, n }, from))
            }
        };
        if let Some(id) = num("SLURM_ARRAY_TASK_ID")? {
            let (min, max, count) = (
                num("SLURM_ARRAY_TASK_MIN")?,
                num("SLURM_ARRAY_TASK_MAX")?,
                num("SLURM_ARRAY_TASK_COUNT")?,
            );
            if let Some(step) = num("SLURM_ARRAY_TASK_STEP")? {
                if step != 1 {
                    return Err(bad(format!("SLURM_ARRAY_TASK_STEP={step}: the array must be contiguous (--array=0-N, step 1)")));
                }
            }
            let min = min.unwrap_or(0);
            let n = match (count, max) {
                (Some(c), Some(mx)) if mx + 1 != min + c => {
                    return Err(bad(format!(
                        "SLURM_ARRAY_TASK_COUNT={c} but MIN..MAX = {min}..{mx}: the array must be contiguous (--array={min}-{})",
                        min + c - 1
                    )))
                }
                (Some(c), _) => c,
                (None, Some(mx)) if mx >= min => mx - min + 1,
                _ => {
                    return Err(bad(
                        "SLURM_ARRAY_TASK_ID without SLURM_ARRAY_TASK_COUNT or SLURM_ARRAY_TASK_MAX".into(),
                    ))
                }
            };
            let k = id.checked_sub(min).ok_or_else(|| {
                bad(format!(
                    "SLURM_ARRAY_TASK_ID={id} < SLURM_ARRAY_TASK_MIN={min}"
                ))
            })?;
            return shard(k, n, format!("SLURM_ARRAY_TASK_ID={id} of {n} from {min}"));
        }
        if let Some(k) = num("JOB_COMPLETION_INDEX")? {
            let n = num(SHARDS_ENV)?.ok_or_else(|| {
                bad(format!(
                    "JOB_COMPLETION_INDEX is set but {SHARDS_ENV} is not: set it to the Job's completions"
                ))
            })?;
            return shard(k, n, format!("JOB_COMPLETION_INDEX={k}, {SHARDS_ENV}={n}"));
        }
        Err(bad(
            "neither SLURM_ARRAY_TASK_ID (a Slurm job array) nor JOB_COMPLETION_INDEX (a Kubernetes Indexed Job) is set".into(),
        ))
    }
}
