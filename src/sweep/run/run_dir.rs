//! The run directory, the same for every design: opened (refused, created, locked, a killed
//! run's temporaries removed), its fresh manifest, and whether an earlier run in it can be
//! continued.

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
