//! Runs a sweep (or one shard of it) into a directory: workers on a rayon pool claim batches
//! of samples in order, a writer appends finished rows to `results.csv` in sample order and
//! flushes after each, so a killed sweep loses at most the deployments in flight and
//! `--resume` finishes it with a byte-identical file.

use super::backend::{Backend, DeploymentResult};
use super::reliability::weibull_risk;
use super::results::{
    csv_line, csv_to_parquet, line_sample, unix_now, Columns, Manifest, ResultRow,
};
use super::sampling::{build_scenario, Sampler};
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
fn make_row(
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
            let unrecorded = r.summary.status == "ok" && r.links.is_empty();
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
                status: r.summary.status.clone(),
                reason: r.summary.reason.clone(),
                summary: Some(r.summary),
                weibull_risk: weibull,
                links: r.links,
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
    let mut built = Vec::with_capacity(indices.len());
    let mut scenarios = Vec::new();
    for &i in indices {
        let sample = sampler.sample(spec, i);
        let (applied, scenario) = build_scenario(spec, &sample);
        match scenario {
            Ok(s) => {
                scenarios.push(s);
                built.push((sample, applied, None));
            }
            Err(e) => built.push((sample, applied, Some(e))),
        }
    }
    let mut results = if scenarios.is_empty() {
        Vec::new()
    } else {
        backend.run_batch(&scenarios)
    }
    .into_iter();
    built
        .into_iter()
        .map(|(sample, applied, invalid)| {
            let result = match invalid {
                Some(e) => Err(e),
                None => Ok(results.next().unwrap_or_else(|| {
                    DeploymentResult::failed("backend returned too few results")
                })),
            };
            make_row(spec, sample.index, sample.seed, applied, result)
        })
        .collect()
}

/// Reads the rows already in `results.csv` for a resume: checks the header and that the rows
/// are this shard's first ones, drops a partial last line. Returns (rows, byte length kept).
fn existing_rows(path: &Path, header: &str, shard: Shard) -> Result<(u64, u64), SweepError> {
    let data = std::fs::read(path).map_err(io_err(path))?;
    let text = String::from_utf8_lossy(&data);
    if !text.starts_with(header) {
        return Err(SweepError::other(format!(
            "{}: its header differs from this sweep's columns; cannot resume",
            path.display()
        )));
    }
    let mut keep = header.len() as u64;
    let mut rows = 0u64;
    let body = &text[header.len()..];
    let mut offset = 0;
    while let Some(nl) = body[offset..].find('\n') {
        let line = &body[offset..offset + nl];
        let expected = shard.index(rows);
        if line_sample(line) != Some(expected) {
            return Err(SweepError::other(format!(
                "{}: row {} is not sample {expected}; cannot resume",
                path.display(),
                rows + 1
            )));
        }
        rows += 1;
        offset += nl + 1;
        keep = (header.len() + offset) as u64;
    }
    Ok((rows, keep))
}

/// Status counts of the rows of a results file (for the manifest after a resume).
fn count_statuses(
    path: &Path,
    status_col: usize,
    rows: u64,
) -> Result<(u64, u64, u64), SweepError> {
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| SweepError::other(format!("{}: {e}", path.display())))?;
    let (mut ok, mut failed, mut invalid) = (0, 0, 0);
    for rec in reader.records().take(rows as usize) {
        let rec = rec.map_err(|e| SweepError::other(format!("{}: {e}", path.display())))?;
        match rec.get(status_col) {
            Some("ok") => ok += 1,
            Some("invalid") => invalid += 1,
            _ => failed += 1,
        }
    }
    Ok((ok, failed, invalid))
}

/// Runs `spec` (the shard of `options`) on `backend` into `options.out`.
pub fn run_sweep(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    let t0 = std::time::Instant::now();
    let dir = &options.out;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let csv_path = dir.join("results.csv");
    let columns = Columns::for_spec(spec);
    let header = columns.header_line();
    let shard = options.shard;
    let expected = shard.len(spec.samples);
    let hash = spec.hash();

    let pool = {
        let mut b = rayon::ThreadPoolBuilder::new();
        if let Some(t) = options.threads {
            b = b.num_threads(t.max(1));
        }
        b.build()
            .map_err(|e| SweepError::other(format!("thread pool: {e}")))?
    };
    let workers = pool.current_num_threads().min(backend.max_workers()).max(1);
    let batch = backend.batch_size().max(1);

    let previous = if csv_path.exists() {
        if !options.resume {
            return Err(SweepError::spec(
                "--out",
                format!("{} already holds results: pass --resume to continue it, or choose another --out", dir.display()),
            ));
        }
        let m = Manifest::read(dir)?;
        if m.sweep_hash != hash {
            return Err(SweepError::spec(
                "--resume",
                format!(
                    "{} holds a different sweep (hash {} ≠ {hash})",
                    dir.display(),
                    m.sweep_hash
                ),
            ));
        }
        if m.shard != shard.label() {
            return Err(SweepError::spec(
                "--shard",
                format!(
                    "{} holds shard {:?}, not {:?}",
                    dir.display(),
                    m.shard,
                    shard.label()
                ),
            ));
        }
        Some(m)
    } else {
        None
    };

    let (done, keep) = match previous {
        Some(_) => existing_rows(&csv_path, &header, shard)?,
        None => (0, 0),
    };
    let (mut ok, mut failed, mut invalid) = if done > 0 {
        count_statuses(&csv_path, columns.first_metric - 2, done)?
    } else {
        (0, 0, 0)
    };

    let sweep_toml = dir.join("sweep.toml");
    std::fs::write(&sweep_toml, &spec.resolved_text).map_err(io_err(&sweep_toml))?;
    let now = unix_now();
    let mut manifest = Manifest {
        cablesweep_version: env!("CARGO_PKG_VERSION").to_string(),
        sweep_name: spec.name.clone(),
        sweep_hash: hash,
        design: spec.design.name().to_string(),
        seed: spec.seed,
        samples: spec.samples,
        shard: shard.label(),
        rows_expected: expected,
        rows_done: done,
        complete: done == expected,
        backend: backend.name(),
        precision: backend.precision(),
        solver: backend.solver(),
        threads: workers,
        batch_size: batch,
        ok,
        failed,
        invalid,
        wall_s: previous.as_ref().map_or(0.0, |m| m.wall_s),
        runs: previous.as_ref().map_or(0, |m| m.runs) + 1,
        started_unix_s: previous.as_ref().map_or(now, |m| m.started_unix_s),
        updated_unix_s: now,
    };
    let prior_wall = manifest.wall_s;
    manifest.write(dir)?;
    // The manifest exists before results.csv does, so a results.csv always has one.
    let mut file = if previous.is_some() {
        let f = std::fs::OpenOptions::new()
            .write(true)
            .open(&csv_path)
            .map_err(io_err(&csv_path))?;
        f.set_len(keep).map_err(io_err(&csv_path))?;
        let mut f = f;
        f.seek(std::io::SeekFrom::End(0))
            .map_err(io_err(&csv_path))?;
        f
    } else {
        let mut f = std::fs::File::create(&csv_path).map_err(io_err(&csv_path))?;
        f.write_all(header.as_bytes()).map_err(io_err(&csv_path))?;
        f
    };
    let mut links = super::links::LinksLog::open(dir, shard, done)?;

    let remaining = (expected - done) as usize;
    let sampler = Sampler::new(spec);
    let next = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    // Positions written so far: workers claim no further than `window` ahead of it, so the
    // reorder buffer and the channel stay bounded (memory independent of the sample count)
    // even when one deployment is slow or the writer is the bottleneck.
    let written_pos = AtomicUsize::new(0);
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
            let mut pending: BTreeMap<usize, Vec<ResultRow>> = BTreeMap::new();
            let mut next_pos = 0usize;
            let mut written = 0u64;
            for (pos, rows) in rx {
                pending.insert(pos, rows);
                let mut buf = String::new();
                while let Some(rows) = pending.remove(&next_pos) {
                    next_pos += rows.len();
                    links.push(&rows);
                    for r in &rows {
                        match r.status.as_str() {
                            "ok" => ok += 1,
                            "invalid" => invalid += 1,
                            _ => failed += 1,
                        }
                        buf.push_str(&csv_line(r, &columns));
                    }
                    written += rows.len() as u64;
                    written_pos.store(next_pos, Ordering::Release);
                }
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
                    progress.set_position(done + written);
                    progress.set_message(format!("{failed} failed, {invalid} invalid"));
                }
            }
            file.sync_all().map_err(io_err(&csv_path))?;
            Ok(written)
        });
        pool.scope(|s| {
            for _ in 0..workers {
                let tx = tx.clone();
                let (next, stop, sampler, written_pos) = (&next, &stop, &sampler, &written_pos);
                s.spawn(move |_| loop {
                    if stop.load(Ordering::Relaxed) {
                        break;
                    }
                    let start = next.fetch_add(batch, Ordering::Relaxed);
                    if start >= remaining {
                        break;
                    }
                    while start >= written_pos.load(Ordering::Acquire) + window {
                        if stop.load(Ordering::Relaxed) {
                            return;
                        }
                        std::thread::sleep(std::time::Duration::from_micros(200));
                    }
                    let end = (start + batch).min(remaining);
                    let indices: Vec<u64> =
                        (start..end).map(|p| shard.index(done + p as u64)).collect();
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

    manifest.rows_done = done + new_rows;
    manifest.complete = manifest.rows_done == expected;
    manifest.ok = ok;
    manifest.failed = failed;
    manifest.invalid = invalid;
    if manifest.complete && options.parquet {
        csv_to_parquet(&csv_path, &dir.join("results.parquet"), &columns)?;
        super::links::to_parquet(dir)?;
    }
    manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
    manifest.updated_unix_s = unix_now();
    manifest.write(dir)?;
    Ok(SweepOutcome {
        dir: dir.clone(),
        resumed_rows: done,
        new_rows,
        complete: manifest.complete,
        manifest,
    })
}
