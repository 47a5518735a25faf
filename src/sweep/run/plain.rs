//! Runs a plain sweep (or one shard of it) into a directory: workers on a rayon pool claim batches
//! of samples in order, a writer appends finished rows to `results.csv` in sample order and
//! flushes after each, so a killed sweep loses at most the deployments in flight and
//! `--resume` finishes it with a byte-identical file.

use super::options::{SweepOptions, SweepOutcome};
use super::resume::{read_kept, Kept};
use super::rows::compute_rows;
use super::run_dir::{check_resumable, fresh_manifest, open_run_dir};
use crate::sweep::backend::Backend;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::convergence::{Running, StopRule, Stopped};
use crate::sweep::plan::columns::Columns;
use crate::sweep::plan::sampler::Sampler;
use crate::sweep::plan::SweepSpec;
use crate::sweep::store::links;
use crate::sweep::store::parquet::csv_to_parquet;
use crate::sweep::store::results::{csv_line_of, unix_now, Manifest, ResultRow};
use std::collections::BTreeMap;
use std::io::{Seek, Write};
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::sync::mpsc;

/// Runs `spec` (the shard of `options`; any design but subset) on `backend` into
/// `options.out`.
///
/// Refusals (exit code 2) leave the directory as it was. Under the directory's lock, stale
/// temporaries of a killed run are removed, kept rows checked ([`super::resume`]), and the
/// manifest rewritten as rows land (rows done, counts, wall time summed over runs).
pub fn run_plain(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    let t0 = std::time::Instant::now();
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
        links::LinksLog::open_keeping(dir, shard, kept.prefix as u64, &later)?;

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
        links::to_parquet(dir)?;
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
