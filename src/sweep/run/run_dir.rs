//! The run directory, the same for every design: opened (refused, created, locked, a killed
//! run's temporaries removed), its fresh manifest, whether an earlier run in it can be
//! continued, and whether it holds a run of the other kind (`sweep` or `design`).

use super::lock::Lock;
use crate::sweep::backend::Backend;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::{Shard, SweepSpec};
use crate::sweep::store::results::{unix_now, Manifest, TEMP_FILES};
use std::path::Path;

/// The manifest of this run before any row (what a resume's directory must match).
pub(crate) fn fresh_manifest(
    spec: &SweepSpec,
    backend: &dyn Backend,
    shard: Shard,
    workers: usize,
    batch: usize,
) -> Manifest {
    let now = unix_now();
    Manifest {
        cablesweep_version: env!("CARGO_PKG_VERSION").to_string(),
        sweep_name: spec.name.clone(),
        sweep_hash: spec.hash(),
        design: spec.design.name().to_string(),
        seed: spec.seed,
        samples: spec.samples,
        shard: shard.label(),
        rows_expected: shard.len(spec.samples),
        rows_done: 0,
        complete: false,
        backend: backend.name(),
        precision: backend.precision(),
        solver: backend.solver(),
        threads: workers,
        batch_size: batch,
        ok: 0,
        failed: 0,
        invalid: 0,
        wall_s: 0.0,
        runs: 1,
        started_unix_s: now,
        updated_unix_s: now,
        stopped: None,
    }
}

fn shard_name(label: &Option<String>) -> String {
    match label {
        Some(s) => format!("shard {s}"),
        None => "the whole sweep".into(),
    }
}

/// Why the earlier run in `dir` (its manifest `old`) cannot be continued by this one.
/// Opens a run directory for writing, the same for every design: refused when it already
/// holds results and `--resume` was not given (nothing is touched then); created and locked;
/// the previous run's manifest read when there are results (the caller checks it resumable:
/// [`check_resumable`]); a killed run's temporaries removed (ours: the directory is locked).
pub(crate) fn open_run_dir(
    dir: &Path,
    resume: bool,
) -> Result<(Lock, Option<Manifest>), SweepError> {
    check_out_dir(dir, RunKind::Sweep)?;
    let csv_path = dir.join("results.csv");
    if csv_path.exists() && !resume {
        return Err(SweepError::spec(
            "--out",
            format!(
                "{} already holds results: pass --resume to continue it, or choose another --out",
                dir.display()
            ),
        ));
    }
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let lock = Lock::acquire(dir, "sweep")?;
    let previous = if csv_path.exists() {
        Some(Manifest::read(dir)?)
    } else {
        None
    };
    for t in TEMP_FILES {
        let _ = std::fs::remove_file(dir.join(t));
    }
    Ok((lock, previous))
}

/// What writes a run directory: `sweep` (and `merge`) or `design`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum RunKind {
    Sweep,
    Design,
}

impl RunKind {
    fn name(self) -> &'static str {
        match self {
            RunKind::Sweep => "sweep",
            RunKind::Design => "design",
        }
    }

    /// The files that say a directory holds a run of this kind.
    fn markers(self) -> &'static [&'static str] {
        match self {
            RunKind::Sweep => &["manifest.json", "results.csv"],
            RunKind::Design => &["design.json", "design.csv"],
        }
    }
}

/// Refuses (exit 2, nothing touched) an `--out` that is not a directory, or that holds a run
/// of the other kind: a `design` into a finished sweep's directory would overwrite its
/// `sweep.toml`, and `report` would then read the sweep's rows as the design's sweep.
pub(crate) fn check_out_dir(dir: &Path, kind: RunKind) -> Result<(), SweepError> {
    if dir.exists() && !dir.is_dir() {
        return Err(SweepError::spec(
            "--out",
            format!("{} exists and is not a directory", dir.display()),
        ));
    }
    let other = match kind {
        RunKind::Sweep => RunKind::Design,
        RunKind::Design => RunKind::Sweep,
    };
    if let Some(m) = other.markers().iter().find(|m| dir.join(m).exists()) {
        return Err(SweepError::spec(
            "--out",
            format!(
                "{} holds a `{}` ({m}), not a `{}`: a {} there would overwrite its sweep.toml; choose another --out",
                dir.display(),
                other.name(),
                kind.name(),
                kind.name()
            ),
        ));
    }
    Ok(())
}

pub(crate) fn check_resumable(
    dir: &Path,
    old: &Manifest,
    new: &Manifest,
) -> Result<(), SweepError> {
    if let Some((field, was, now)) = old.identity_difference(new) {
        let reason = if field == "sweep file" {
            format!(
                "{} holds another sweep (its sweep file, base scenario or sample count differ: hash {was} ≠ {now})",
                dir.display()
            )
        } else {
            format!(
                "{} holds rows computed with {field} {was}, this run would use {now}: their rows cannot share a table (rerun with {field} {was}, or choose another --out)",
                dir.display()
            )
        };
        return Err(SweepError::spec(field, reason));
    }
    if old.shard != new.shard {
        return Err(SweepError::spec(
            "--shard",
            format!(
                "{} holds {}, not {}",
                dir.display(),
                shard_name(&old.shard),
                shard_name(&new.shard)
            ),
        ));
    }
    Ok(())
}
