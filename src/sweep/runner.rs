//! Runs a sweep (or one shard of it) into a directory: workers on a rayon pool claim batches
//! of samples in order, a writer appends finished rows to `results.csv` in sample order and
//! flushes after each, so a killed sweep loses at most the deployments in flight and
//! `--resume` finishes it with a byte-identical file.

use super::backend::{Backend, DeploymentResult};
use super::convergence::{Running, StopRule, Stopped};
use super::evaluate::{evaluate_samples, TurbulenceSeeds};
use super::lock::Lock;
use super::reliability::weibull_risk;
use super::results::{
    csv_line_of, csv_to_parquet, unix_now, Columns, Manifest, ResultRow, TEMP_FILES,
};
use super::resume::{read_kept, Kept};
use super::sampling::{Sample, Sampler};
use super::spec::SweepSpec;
use super::{io_err, SweepError};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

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

/// Options of a sweep run.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    pub out: PathBuf,
    pub shard: Shard,
    /// Continue a partial run in `out` (a fresh start if there is none).
    pub resume: bool,
    /// Worker threads (None: rayon's default, the number of cores).
    pub threads: Option<usize>,
    /// Progress bar with rate and ETA on stderr.
    pub progress: bool,
    /// Write `results.parquet` when complete.
    pub parquet: bool,
    /// `--target-cov` / `--target`: stop at the first check where the rule holds.
    pub stop: Option<StopRule>,
}

impl SweepOptions {
    pub fn new(out: impl Into<PathBuf>) -> SweepOptions {
        SweepOptions {
            out: out.into(),
            shard: Shard::WHOLE,
            resume: false,
            threads: None,
            progress: false,
            parquet: true,
            stop: None,
        }
    }
}

/// What a run did.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepOutcome {
    pub dir: PathBuf,
    /// Rows already there (resume).
    pub resumed_rows: u64,
    /// Rows written by this run.
    pub new_rows: u64,
    pub complete: bool,
    pub manifest: Manifest,
}

/// Turns one sample into its row (the deployment already run, or not for invalid ones).
pub(crate) fn make_row(
    spec: &SweepSpec,
    index: u64,
    seed: u64,
    values: Vec<toml::Value>,
    result: Result<DeploymentResult, String>,
) -> ResultRow {
    match result {
        Ok(r) => {
            // A deployment that ran has at least its initial link: an ok row without link
            // records is one whose backend did not record them (the GPU kernel before it
            // fills them), its risk unknown (an empty cell), not 0.
            let unrecorded = r.summary.status.is_ok() && r.links.is_empty();
            let weibull = spec
                .reliability
                .as_ref()
                .and_then(|rel| rel.weibull)
                .filter(|_| !unrecorded)
                .map(|w| weibull_risk(&r.links, &w));
            ResultRow {
                sample: index,
                seed,
                values,
                status: r.summary.status.name().to_string(),
                reason: r.summary.reason.clone(),
                summary: Some(r.summary),
                weibull_risk: weibull,
                links: r.links,
                value: None,
            }
        }
        Err(reason) => ResultRow {
            sample: index,
            seed,
            values,
            status: "invalid".into(),
            reason,
            summary: None,
            weibull_risk: None,
            links: Vec::new(),
            value: None,
        },
    }
}

/// Computes the rows of a batch of sample indices.
pub fn compute_rows(
    spec: &SweepSpec,
    sampler: &Sampler,
    backend: &dyn Backend,
    indices: &[u64],
) -> Vec<ResultRow> {
    let samples = indices.iter().map(|&i| sampler.sample(spec, i)).collect();
    rows_of_samples(spec, backend, samples)
}

/// The rows of drawn samples ([`evaluate_samples`], each sample's turbulence drawn from its
/// seed as a sweep's are).
pub(crate) fn rows_of_samples(
    spec: &SweepSpec,
    backend: &dyn Backend,
    samples: Vec<Sample>,
) -> Vec<ResultRow> {
    evaluate_samples(spec, backend, samples, TurbulenceSeeds::PerSample)
}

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

/// Runs `spec` (the shard of `options`) on `backend` into `options.out`.
///
/// Refusals (exit code 2) leave the directory as it was. Under the directory's lock, stale
/// temporaries of a killed run are removed, kept rows checked ([`super::resume`]), and the
/// manifest rewritten as rows land (rows done, counts, wall time summed over runs).
pub fn run_sweep(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    if spec.design == super::spec::Design::Subset {
        return super::subset_run::run_subset(spec, backend, options);
    }
    let t0 = std::time::Instant::now();
    if options.threads == Some(0) {
        return Err(SweepError::spec(
            "--threads",
            "must be ≥ 1 (0 threads cannot run a sweep)",
        ));
    }
    let dir = &options.out;
    let csv_path = dir.join("results.csv");
    let columns = Columns::for_spec(spec);
    let header = columns.header_line();
    let shard = options.shard;
    let expected = shard.len(spec.samples);

    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = options.threads {
            b = b.num_threads(t);
        }
        b.build()
            .map_err(|e| SweepError::other(format!("thread pool: {e}")))?
    };
    let workers = pool.current_num_threads().min(backend.max_workers()).max(1);
    let batch = backend.batch_size().max(1);
    let mut manifest = fresh_manifest(spec, backend, shard, workers, batch);
    let stop_col = match &options.stop {
        Some(rule) => Some(rule.check(spec, shard.n)?),
        None => None,
    };

    let (_lock, previous) = open_run_dir(dir, options.resume)?;
    if let Some(m) = &previous {
        if let Some(s) = &m.stopped {
            return already_stopped(dir, spec, s, m, options);
        }
        check_resumable(dir, m, &manifest)?;
    }

    let sampler = Sampler::new(spec);
    let mut kept = match previous {
        Some(_) => read_kept(
            &csv_path,
            &columns,
            spec,
            &sampler,
            shard,
            expected as usize,
        )?,
        None => Kept::default(),
    };
    for (i, note) in kept.notes.iter().enumerate() {
        if i == 10 {
            eprintln!("note: … and {} more rows recomputed", kept.notes.len() - 10);
            break;
        }
        eprintln!("note: {note}");
    }
    let done = kept.prefix as u64 + kept.tail.len() as u64;
    if let Some(m) = &previous {
        manifest.wall_s = m.wall_s;
        manifest.runs = m.runs + 1;
        manifest.started_unix_s = m.started_unix_s;
    }
    manifest.rows_done = kept.prefix as u64;
    let mut counts = kept.counts;
    (manifest.ok, manifest.failed, manifest.invalid) = (counts.ok, counts.failed, counts.invalid);
    let prior_wall = manifest.wall_s;

    // The stopping rule replays the kept prefix: a resume stops where the first run would.
    let mut running = Running::default();
    let mut stopped: Option<Stopped> = None;
    if let (Some(rule), Some(ci), true) = (&options.stop, stop_col, kept.prefix > 0) {
        if let Some((s, bytes)) = replay_prefix(&csv_path, rule, ci, kept.prefix, &mut running)? {
            kept.prefix = s.rows as usize;
            kept.keep_bytes = bytes;
            kept.tail.clear();
            stopped = Some(s);
        }
    }
    let sweep_toml = dir.join("sweep.toml");
    std::fs::write(&sweep_toml, &spec.resolved_text).map_err(io_err(&sweep_toml))?;
    manifest.write(dir)?;
    // The manifest exists before results.csv does, so a results.csv always has one.
    let mut file = if previous.is_some() && kept.keep_bytes > 0 {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&csv_path)
            .map_err(io_err(&csv_path))?;
        f.set_len(kept.keep_bytes).map_err(io_err(&csv_path))?;
        let mut f = f;
        f.seek(std::io::SeekFrom::End(0))
            .map_err(io_err(&csv_path))?;
        f
    } else {
        let mut f = std::fs::File::create(&csv_path).map_err(io_err(&csv_path))?;
        f.write_all(header.as_bytes()).map_err(io_err(&csv_path))?;
        f
    };
    // links.csv is cut back to the kept prefix; the links of the rows kept beyond it (after a
    // recomputed one) are read first and written again in sample order with their rows.
    let later: Vec<u64> = kept.tail.keys().map(|&p| shard.index(p as u64)).collect();
    let (mut links, mut kept_links) =
        super::links::LinksLog::open_keeping(dir, shard, kept.prefix as u64, &later)?;

    // Positions still to compute: after the kept prefix, less the checked rows kept beyond it.
    let todo: Vec<usize> = if stopped.is_some() {
        Vec::new()
    } else {
        (kept.prefix..expected as usize)
            .filter(|p| !kept.tail.contains_key(p))
            .collect()
    };
    let mut tail = kept.tail;
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Entries of `todo` written so far: workers claim no further than `window` ahead of it,
    // so the reorder buffer and the channel stay bounded (memory independent of the sample
    // count) even when one deployment is slow or the writer is the bottleneck.
    let written_t = AtomicUsize::new(0);
    let window = (64 * workers * batch).max(256);
    let (tx, rx) = mpsc::channel::<(usize, Vec<ResultRow>)>();

    let progress = if options.progress {
        let pb = indicatif::ProgressBar::new(expected);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {pos}/{len} deployments  {per_sec}  ETA {eta}  {msg}",
            )
            .expect("valid template"),
        );
        pb.set_position(done);
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };

    let write_result: Result<u64, SweepError> = std::thread::scope(|ts| {
        let writer = ts.spawn(|| -> Result<u64, SweepError> {
            let mut pending: BTreeMap<usize, ResultRow> = BTreeMap::new();
            let mut next_t = 0usize;
            let mut next_pos = kept.prefix;
            let mut written = 0u64;
            let mut last_manifest = std::time::Instant::now();
            let mut rx = rx.into_iter();
            loop {
                // Rows in position order: kept ones from `tail`, computed ones from `pending`.
                let mut buf = String::new();
                while next_pos < expected as usize && stopped.is_none() {
                    let cell: Option<(bool, String)> =
                        if let Some((line, status)) = tail.remove(&next_pos) {
                            if let Some(l) = kept_links.remove(&shard.index(next_pos as u64)) {
                                links.push_lines(&l);
                            }
                            counts.add(&status);
                            buf.push_str(&line);
                            stop_col.map(|ci| (status == "ok", line_cell(&line, ci)))
                        } else if let Some(r) = pending.remove(&next_t) {
                            debug_assert_eq!(todo[next_t], next_pos);
                            links.push(std::slice::from_ref(&r));
                            counts.add(&r.status);
                            let record = r.record(&columns);
                            buf.push_str(&csv_line_of(&record));
                            next_t += 1;
                            written += 1;
                            stop_col.map(|ci| (r.status == "ok", record[ci].clone()))
                        } else {
                            break;
                        };
                    next_pos += 1;
                    if let (Some(rule), Some((ok, c))) = (&options.stop, cell) {
                        if let Some(s) = running.add(rule, ok, &c) {
                            stopped = Some(s);
                            // Workers stop claiming; rows beyond the check are not written.
                            stop.store(true, Ordering::Relaxed);
                        }
                    }
                }
                written_t.store(next_t, Ordering::Release);
                if !buf.is_empty() {
                    // The links first: a kept results row always has its links.
                    if let Err(e) = links.flush() {
                        stop.store(true, Ordering::Relaxed);
                        return Err(e);
                    }
                    if let Err(e) = file.write_all(buf.as_bytes()).and_then(|_| file.flush()) {
                        stop.store(true, Ordering::Relaxed);
                        return Err(SweepError::io(&csv_path, e));
                    }
                    progress.set_position(next_pos as u64);
                    progress.set_message(format!(
                        "{} failed, {} invalid",
                        counts.failed, counts.invalid
                    ));
                    if last_manifest.elapsed().as_secs_f64() >= MANIFEST_EVERY_S {
                        last_manifest = std::time::Instant::now();
                        let mut m = manifest.clone();
                        m.rows_done = next_pos as u64;
                        (m.ok, m.failed, m.invalid) = (counts.ok, counts.failed, counts.invalid);
                        m.wall_s = prior_wall + t0.elapsed().as_secs_f64();
                        m.updated_unix_s = unix_now();
                        if let Err(e) = m.write(dir) {
                            stop.store(true, Ordering::Relaxed);
                            return Err(e);
                        }
                    }
                }
                if stopped.is_some() {
                    break;
                }
                match rx.next() {
                    Some((t, rows)) => {
                        for (j, r) in rows.into_iter().enumerate() {
                            pending.insert(t + j, r);
                        }
                    }
                    None => break,
                }
            }
            file.sync_all().map_err(io_err(&csv_path))?;
            Ok(written)
        });
        pool.scope(|s| {
            for _ in 0..workers {
                let tx = tx.clone();
                let (next, stop, sampler, written_t, todo) =
                    (&next, &stop, &sampler, &written_t, &todo);
                s.spawn(move |_| loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let start = next.fetch_add(batch, Ordering::Relaxed);
                    if start >= todo.len() {
                        break;
                    }
                    while start >= written_t.load(Ordering::Acquire) + window {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_micros(200));
                    }
                    let end = (start + batch).min(todo.len());
                    let indices: Vec<u64> = todo[start..end]
                        .iter()
                        .map(|&p| shard.index(p as u64))
                        .collect();
                    let rows = compute_rows(spec, sampler, backend, &indices);
                    if tx.send((start, rows)).is_err() {
                        break;
                    }
                });
            }
        });
        drop(tx);
        writer.join().expect("writer thread")
    });
    progress.finish_and_clear();
    let new_rows = write_result?;

    let expected = match &stopped {
        // Stopped: the directory is the run of the first `rows` rows (`--samples rows`).
        Some(s) => {
            manifest.samples = s.rows;
            manifest.sweep_hash = spec.clone().with_samples(s.rows)?.hash();
            manifest.rows_expected = s.rows;
            manifest.stopped = Some(s.clone());
            s.rows
        }
        None => expected,
    };
    manifest.rows_done = expected;
    (manifest.ok, manifest.failed, manifest.invalid) = (counts.ok, counts.failed, counts.invalid);
    if options.parquet {
        csv_to_parquet(&csv_path, &dir.join("results.parquet"), &columns)?;
        super::links::to_parquet(dir)?;
    }
    manifest.complete = true;
    manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
    manifest.updated_unix_s = unix_now();
    manifest.write(dir)?;
    if expected > 0 && manifest.invalid == expected {
        let first = first_reason(&csv_path, &columns).unwrap_or_default();
        let what = if shard.n > 1 { "of this shard " } else { "" };
        if shard.n == 1 {
            return Err(SweepError::spec(
                "parameter",
                format!(
                    "all {expected} rows {what}are invalid scenarios (the first: {first}); see {}",
                    csv_path.display()
                ),
            ));
        }
        eprintln!("warning: all {expected} rows {what}are invalid scenarios (the first: {first})");
    }
    Ok(SweepOutcome {
        dir: dir.clone(),
        resumed_rows: done,
        new_rows,
        complete: manifest.complete,
        manifest,
    })
}

/// The cell `ci` of one results line.
fn line_cell(line: &str, ci: usize) -> String {
    let mut r = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    r.records()
        .next()
        .and_then(|rec| rec.ok())
        .and_then(|rec| rec.get(ci).map(str::to_string))
        .unwrap_or_default()
}

/// Feeds the first `prefix` rows of `path` to the stopping rule; where it stops inside them,
/// (where, the bytes of the header and the rows up to there).
fn replay_prefix(
    path: &Path,
    rule: &StopRule,
    ci: usize,
    prefix: usize,
    running: &mut Running,
) -> Result<Option<(Stopped, u64)>, SweepError> {
    let perr = |e: csv::Error| SweepError::other(format!("{}: {e}", path.display()));
    let mut r = csv::Reader::from_path(path).map_err(perr)?;
    let i_status = r
        .headers()
        .map_err(perr)?
        .iter()
        .position(|h| h == "status")
        .ok_or_else(|| SweepError::other(format!("{}: no status column", path.display())))?;
    let mut rec = csv::StringRecord::new();
    for _ in 0..prefix {
        if !r.read_record(&mut rec).map_err(perr)? {
            break;
        }
        let ok = rec.get(i_status) == Some("ok");
        if let Some(s) = running.add(rule, ok, rec.get(ci).unwrap_or("")) {
            // The end of this record: the reader's position after it.
            return Ok(Some((s, r.position().byte())));
        }
    }
    Ok(None)
}

/// A `--resume` of a directory that a stopping rule already finished: nothing to do under
/// the same rule and sweep; anything else cannot extend it.
fn already_stopped(
    dir: &Path,
    spec: &SweepSpec,
    s: &Stopped,
    m: &Manifest,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    let same_sweep = spec.clone().with_samples(s.rows)?.hash() == m.sweep_hash;
    if options.stop.as_ref() == Some(&s.rule) && same_sweep {
        return Ok(SweepOutcome {
            dir: dir.to_path_buf(),
            resumed_rows: s.rows,
            new_rows: 0,
            complete: true,
            manifest: m.clone(),
        });
    }
    Err(SweepError::spec(
        "--target-cov",
        format!(
            "{} was stopped at {} rows by --target-cov {} --target '{}>{}': it can be resumed \
             only with the same rule and sweep file (choose another --out to run on)",
            dir.display(),
            s.rows,
            s.rule.target_cov,
            s.rule.metric,
            s.rule.threshold
        ),
    ))
}

/// How often the manifest is rewritten while rows land, s.
const MANIFEST_EVERY_S: f64 = 0.5;

/// The reason of the first row of a results file.
fn first_reason(path: &Path, columns: &Columns) -> Option<String> {
    let i = columns.index("reason")?;
    let mut r = csv::Reader::from_path(path).ok()?;
    let rec = r.records().next()?.ok()?;
    rec.get(i).map(str::to_string)
}
