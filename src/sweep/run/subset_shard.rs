//! `--shard K/N` of a subset simulation. A level's chains start from the ranking of the
//! whole level before, so shards cannot run apart: they cooperate through a work area
//! beside their directories, `PARENT/subset-work-KEY/` (PARENT the parent of `--out`, KEY
//! a hash of the run's identity: sweep file, backend, precision, solver, version).
//!
//! Every round (all of level 0, or one step of every chain) is cut into chunks of rows whose
//! bounds depend on the round's size only ([`chunk_bounds`]), never on N. A shard claims a
//! chunk with a create-exclusive claim file (`claims/FIRST.claim`, [`Lock::claim`]), runs
//! it, writes its rows as `rows/FIRST.csv` (temporary file + rename, so a chunk file is
//! whole or absent) and drops the claim. With no unclaimed chunk left it polls the claimed
//! ones; a claim is taken over when its holder is certainly gone (a dead pid on this host)
//! or its heartbeat (the claim's mtime, touched while it runs) has not changed for
//! `CABLESWEEP_CLAIM_STALE_S` (default 60 s) of the watcher's own clock, so no shard waits
//! for one that is not running. When every chunk is there, each shard reads the round in
//! index order, feeds it to the driver and draws the next round itself.
//!
//! Rows are the same bytes whoever ran them, so any shard can finish the run alone
//! (shards run one after another: the first does all, the next ones only read), a killed
//! shard's chunk is redone by another, and two shards racing for a stale claim at worst run
//! a chunk twice (the same bytes). Shard K/N writes the rows K, K+N, … of the whole file in
//! its `--out`, which `merge` interleaves as for every other design.

use super::lock::{self, holder_gone, Claim, Lock};
use super::options::{SweepOptions, SweepOutcome};
use super::run_dir::{check_resumable, fresh_manifest, open_run_dir};
use super::subset::{
    computed_rows, metric_value, row_matches, stop_record, subset_cells, worker_pool, Driver,
};
use crate::sweep::backend::Backend;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::subset::Candidate;
use crate::sweep::plan::columns::Columns;
use crate::sweep::plan::{Shard, SweepSpec};
use crate::sweep::store::parquet::csv_to_parquet;
use crate::sweep::store::results::{csv_line_of, unix_now, Manifest, TempFile};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant, SystemTime};

/// Chunks per round at most: enough for many shards to share a round, few enough files.
const MAX_CHUNKS: usize = 64;

/// The first wait between polls of chunks run by others (then doubling, up to a quarter of
/// this shard's last chunk run time, within [`MAX_POLL`]).
const MIN_POLL: Duration = Duration::from_millis(10);
/// The longest wait between polls: slow deployments do not need faster ones.
const MAX_POLL: Duration = Duration::from_secs(1);

/// The bookkeeping columns after the metrics (level, chain, step, parent, state).
const SUBSET_CELLS: usize = 5;

/// The environment variable that sets how long an unchanging claim of a process this host
/// cannot check is trusted, in seconds.
pub const STALE_ENV: &str = "CABLESWEEP_CLAIM_STALE_S";

/// The row ranges of a round of `len` candidates: at most [`MAX_CHUNKS`] of equal length
/// (the last shorter), a function of `len` alone.
pub fn chunk_bounds(len: usize) -> Vec<std::ops::Range<usize>> {
    let size = len.div_ceil(MAX_CHUNKS).max(1);
    (0..len)
        .step_by(size)
        .map(|a| a..(a + size).min(len))
        .collect()
}

/// The work area shared by the shards of the run `m` writing into `out`.
pub fn work_dir(out: &Path, m: &Manifest) -> PathBuf {
    let mut h = Sha256::new();
    for (field, value) in m.identity() {
        h.update(field.as_bytes());
        h.update([0u8]);
        h.update(value.as_bytes());
        h.update([0u8]);
    }
    let key: String = h.finalize()[..8]
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect();
    let parent = match out.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    parent.join(format!("subset-work-{key}"))
}

fn stale_after() -> Result<Duration, SweepError> {
    match std::env::var(STALE_ENV) {
        Err(_) => Ok(Duration::from_secs(60)),
        Ok(v) => match v.trim().parse::<f64>() {
            Ok(s) if s > 0.0 && s.is_finite() => Ok(Duration::from_secs_f64(s)),
            _ => Err(SweepError::spec(
                STALE_ENV,
                format!("`{v}` is not a positive number of seconds"),
            )),
        },
    }
}

/// What a shard needs to settle rounds.
struct Ctx<'a> {
    spec: &'a SweepSpec,
    backend: &'a dyn Backend,
    pool: rayon::ThreadPool,
    batch: usize,
    /// Rows claimed at once: enough to keep every worker busy.
    want: usize,
    rows_dir: PathBuf,
    claims_dir: PathBuf,
    stale: Duration,
    /// Rows this process ran.
    computed: u64,
    /// The longest wait between polls of others' chunks.
    poll_cap: Duration,
}

/// A claim seen held by another process: its text and mtime, and since when unchanged.
type Watch = HashMap<PathBuf, (String, Option<SystemTime>, Instant)>;

impl Ctx<'_> {
    fn rows_path(&self, first: u64) -> PathBuf {
        self.rows_dir.join(format!("{first}.csv"))
    }

    fn claim_path(&self, first: u64) -> PathBuf {
        self.claims_dir.join(format!("{first}.claim"))
    }

    /// The records (without the subset cells) of the round whose rows start at `first`,
    /// in order: read from the work area, the missing chunks run here or waited for.
    fn settle(&mut self, first: u64, round: &[Candidate]) -> Result<Vec<Vec<String>>, SweepError> {
        let bounds = chunk_bounds(round.len());
        let mut watch: Watch = HashMap::new();
        let mut delay = MIN_POLL;
        loop {
            let missing: Vec<&std::ops::Range<usize>> = bounds
                .iter()
                .filter(|r| !self.rows_path(first + r.start as u64).exists())
                .collect();
            if missing.is_empty() {
                match self.read_round(first, round, &bounds)? {
                    Ok(records) => return Ok(records),
                    Err(torn) => {
                        eprintln!(
                            "note: {}: a torn chunk file: running it again",
                            torn.display()
                        );
                        let _ = std::fs::remove_file(&torn);
                        continue;
                    }
                }
            }
            let mut mine: Vec<(std::ops::Range<usize>, Lock)> = Vec::new();
            let mut rows = 0;
            for r in missing {
                if rows >= self.want {
                    break;
                }
                let at = first + r.start as u64;
                let claim_path = self.claim_path(at);
                // A live claim is only read (one open on a shared file system, not a
                // link attempt); an absent or abandoned one is claimed.
                if let Ok(text) = std::fs::read_to_string(&claim_path) {
                    if !holder_gone(&text) {
                        self.check_heartbeat(&claim_path, text, &mut watch);
                        continue;
                    }
                }
                match Lock::claim(&claim_path, "subset chunk")? {
                    // Finished (and released) since the listing above: nothing to run.
                    Claim::Taken(_) if self.rows_path(at).exists() => {}
                    Claim::Taken(lock) => {
                        rows += r.len();
                        mine.push((r.clone(), lock));
                    }
                    Claim::Held(_, text) => self.check_heartbeat(&claim_path, text, &mut watch),
                }
            }
            if mine.is_empty() {
                std::thread::sleep(delay);
                delay = (delay * 2).min(self.poll_cap);
                continue;
            }
            let t = Instant::now();
            self.run_chunks(first, round, &mine)?;
            // Others' chunks take about as long as ours: poll at a quarter of that.
            self.poll_cap = (t.elapsed() / 4).clamp(MIN_POLL, MAX_POLL);
            delay = MIN_POLL;
        }
    }

    /// Drops a claim whose text and mtime have not changed for the stale time (its holder
    /// stopped beating), so the next pass can take it.
    fn check_heartbeat(&self, path: &Path, text: String, watch: &mut Watch) {
        let mtime = std::fs::metadata(path).and_then(|m| m.modified()).ok();
        let now = Instant::now();
        let seen = watch
            .entry(path.to_path_buf())
            .or_insert_with(|| (text.clone(), mtime, now));
        if seen.0 != text || seen.1 != mtime {
            *seen = (text, mtime, now);
        } else if now.duration_since(seen.2) >= self.stale {
            eprintln!(
                "note: {}: no heartbeat for {:.0} s: taking the chunk over",
                path.display(),
                self.stale.as_secs_f64()
            );
            let _ = std::fs::remove_file(path);
            watch.remove(path);
        }
    }

    /// Runs the claimed chunks together (over the pool) and writes each one's rows file,
    /// beating the claims' hearts meanwhile.
    fn run_chunks(
        &mut self,
        first: u64,
        round: &[Candidate],
        mine: &[(std::ops::Range<usize>, Lock)],
    ) -> Result<(), SweepError> {
        let items: Vec<(u64, &Candidate)> = mine
            .iter()
            .flat_map(|(r, _)| r.clone().map(|j| (first + j as u64, &round[j])))
            .collect();
        let beat = self.stale / 4;
        let computed = std::thread::scope(|s| {
            let (stop, stopped) = std::sync::mpsc::channel::<()>();
            s.spawn(move || {
                while let Err(std::sync::mpsc::RecvTimeoutError::Timeout) =
                    stopped.recv_timeout(beat)
                {
                    mine.iter().for_each(|(_, l)| l.heartbeat());
                }
            });
            let c = computed_rows(self.spec, self.backend, &self.pool, self.batch, &items);
            drop(stop);
            c
        });
        self.computed += computed.len() as u64;
        let mut rows = computed.into_iter();
        for (r, _) in mine {
            let mut text = String::new();
            for (fields, _) in rows.by_ref().take(r.len()) {
                text.push_str(&csv_line_of(&fields));
            }
            let path = self.rows_path(first + r.start as u64);
            let tmp = TempFile::new(path.with_extension(format!(
                "csv.{}.{}.tmp",
                lock::host_name(),
                std::process::id()
            )));
            // Not synced: a file torn by a machine's crash is found and run again.
            std::fs::write(tmp.path(), text).map_err(io_err(tmp.path()))?;
            tmp.commit(&path)?;
        }
        Ok(())
    }

    /// The round's records from its chunk files, each checked against the candidates; or
    /// the first chunk file that is torn (unreadable, or a true prefix of its rows).
    fn read_round(
        &self,
        first: u64,
        round: &[Candidate],
        bounds: &[std::ops::Range<usize>],
    ) -> Result<Result<Vec<Vec<String>>, PathBuf>, SweepError> {
        let width = Columns::for_spec(self.spec).names.len() - SUBSET_CELLS;
        let mut out = Vec::with_capacity(round.len());
        for r in bounds {
            let path = self.rows_path(first + r.start as u64);
            let text = std::fs::read(&path).map_err(io_err(&path))?;
            let records: Result<Vec<Vec<String>>, _> = csv::ReaderBuilder::new()
                .has_headers(false)
                .flexible(true)
                .from_reader(text.as_slice())
                .records()
                .map(|rec| rec.map(|r| r.iter().map(str::to_string).collect()))
                .collect();
            let whole = text.ends_with(b"\n");
            let records = match records {
                Ok(v) => v,
                Err(_) if !whole => return Ok(Err(path)),
                Err(e) => return Err(SweepError::other(format!("{}: {e}", path.display()))),
            };
            let fits = |f: &Vec<String>, j: usize| {
                f.len() == width && row_matches(self.spec, first + j as u64, &round[j], f)
            };
            let n = records.len();
            let complete = whole && n == r.len();
            // The complete rows of a torn file (its last line may be cut short).
            let checked = if complete { n } else { n.saturating_sub(1) };
            let prefix_ok = n <= r.len()
                && records[..checked]
                    .iter()
                    .zip(r.clone())
                    .all(|(f, j)| fits(f, j));
            if !complete && prefix_ok {
                return Ok(Err(path));
            }
            if !prefix_ok {
                return Err(SweepError::other(format!(
                    "{}: not the rows {}..{} this run proposes (an edited or foreign work area: delete {})",
                    path.display(),
                    first + r.start as u64,
                    first + r.end as u64,
                    self.rows_dir.parent().unwrap_or(&self.rows_dir).display()
                )));
            }
            out.extend(records);
        }
        Ok(Ok(out))
    }
}

/// Runs shard `options.shard` of a subset sweep (see the module comment).
pub fn run_shard(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    let t0 = Instant::now();
    let shard = options.shard;
    let stale = stale_after()?;
    let dir = &options.out;
    let csv_path = dir.join("results.csv");
    let columns = Columns::for_spec(spec);
    let header = columns.header_line();
    let pool = worker_pool(backend, options.threads)?;
    let workers = pool.current_num_threads();
    let batch = backend.batch_size().max(1);
    let mut manifest = fresh_manifest(spec, backend, shard, workers, batch);
    let (_lock, previous) = open_run_dir(dir, options.resume)?;
    if let Some(m) = &previous {
        check_resumable(dir, m, &manifest)?;
    }
    if let Some(m) = previous.as_ref().filter(|m| m.complete) {
        // Nothing to redo (the work area may be gone after a merge).
        return Ok(SweepOutcome {
            dir: dir.clone(),
            resumed_rows: m.rows_done,
            new_rows: 0,
            complete: true,
            manifest: m.clone(),
        });
    }
    if let Some(m) = &previous {
        manifest.wall_s = m.wall_s;
        manifest.runs = m.runs + 1;
        manifest.started_unix_s = m.started_unix_s;
    }
    let prior_wall = manifest.wall_s;
    let work = work_dir(dir, &fresh_manifest(spec, backend, Shard::WHOLE, 1, 1));
    let mut ctx = Ctx {
        spec,
        backend,
        pool,
        batch,
        want: workers * batch,
        rows_dir: work.join("rows"),
        claims_dir: work.join("claims"),
        stale,
        computed: 0,
        poll_cap: Duration::from_millis(200),
    };
    for d in [&ctx.rows_dir, &ctx.claims_dir] {
        std::fs::create_dir_all(d).map_err(io_err(d))?;
    }
    let sweep_toml = dir.join("sweep.toml");
    std::fs::write(&sweep_toml, &spec.resolved_text).map_err(io_err(&sweep_toml))?;
    manifest.write(dir)?;
    // This shard's rows are rewritten from the work area: start from the header.
    let mut file = std::fs::File::create(&csv_path).map_err(io_err(&csv_path))?;
    file.write_all(header.as_bytes())
        .map_err(io_err(&csv_path))?;

    let status_i = columns.index("status").expect("status column");
    let metric_i = columns
        .index(spec.adaptive_event().0)
        .expect("the metric is checked against the columns");
    let progress = if options.progress {
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_style(
            indicatif::ProgressStyle::with_template("{spinner} {pos} rows  {per_sec}  {msg}")
                .expect("valid template"),
        );
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut sub = Driver::for_spec(spec, options.stop.as_ref().map(|r| r.target_cov));
    let mut counts = [0u64; 3];
    let mut mine = 0u64;
    while let Some(round) = sub.next_round() {
        let first = sub.rows().len() as u64;
        let records = ctx.settle(first, &round)?;
        let g: Vec<f64> = records.iter().map(|f| metric_value(&f[metric_i])).collect();
        sub.feed(&g);
        let mut buf = String::new();
        for (fields, row) in records.iter().zip(&sub.rows()[first as usize..]) {
            if row_index(&fields[0]) % shard.n != shard.k {
                continue;
            }
            let mut all = fields.clone();
            all.extend(subset_cells(&row.cand, row.state));
            buf.push_str(&csv_line_of(&all));
            match fields[status_i].as_str() {
                "ok" => counts[0] += 1,
                "failed" => counts[1] += 1,
                _ => counts[2] += 1,
            }
            mine += 1;
        }
        file.write_all(buf.as_bytes())
            .and_then(|_| file.flush())
            .map_err(io_err(&csv_path))?;
        progress.set_position(sub.rows().len() as u64);
        progress.set_message(sub.progress_message());
        manifest.rows_done = mine;
        (manifest.ok, manifest.failed, manifest.invalid) = (counts[0], counts[1], counts[2]);
        manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
        manifest.updated_unix_s = unix_now();
        manifest.write(dir)?;
    }
    file.sync_all().map_err(io_err(&csv_path))?;
    progress.finish_and_clear();
    if options.parquet {
        csv_to_parquet(&csv_path, &dir.join("results.parquet"), &columns)?;
    }
    manifest.rows_expected = mine;
    manifest.stopped = stop_record(options, &sub);
    manifest.complete = true;
    manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
    manifest.updated_unix_s = unix_now();
    manifest.write(dir)?;
    let total = sub.rows().len() as u64;
    Ok(SweepOutcome {
        dir: dir.clone(),
        resumed_rows: total - ctx.computed.min(total),
        new_rows: ctx.computed,
        complete: true,
        manifest,
    })
}

fn row_index(cell: &str) -> u64 {
    cell.parse().expect("a checked row's index")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunks_cover_the_round_in_order_whatever_its_size() {
        for len in [1, 2, 63, 64, 65, 100, 1000, 4097] {
            let b = chunk_bounds(len);
            assert!(b.len() <= MAX_CHUNKS, "{len}: {} chunks", b.len());
            assert_eq!(b[0].start, 0);
            assert_eq!(b.last().unwrap().end, len);
            assert!(b
                .windows(2)
                .all(|w| w[0].end == w[1].start && !w[1].is_empty()));
        }
        // 1000 rows: chunks of ⌈1000/64⌉ = 16, the last 1000 − 62·16 = 8.
        let b = chunk_bounds(1000);
        assert_eq!((b.len(), b[0].len(), b[62].len()), (63, 16, 8));
    }

    fn manifest(backend: &str, shard: Option<&str>) -> Manifest {
        serde_json::from_value(serde_json::json!({
            "cablesweep_version": "0", "sweep_name": "", "sweep_hash": "abc",
            "design": "subset", "seed": 1, "samples": 10, "shard": shard,
            "rows_expected": 10, "rows_done": 0, "complete": false, "backend": backend,
            "precision": "f64", "solver": "s", "threads": 1, "batch_size": 1, "ok": 0,
            "failed": 0, "invalid": 0, "wall_s": 0.0, "runs": 1, "started_unix_s": 0.0,
            "updated_unix_s": 0.0
        }))
        .unwrap()
    }

    #[test]
    fn the_work_area_is_beside_the_shard_and_keyed_by_identity_not_shard() {
        let a = work_dir(Path::new("out/rel/shard-0"), &manifest("cpu", None));
        assert!(a.starts_with("out/rel") && a.to_string_lossy().contains("subset-work-"));
        assert_eq!(
            work_dir(Path::new("out/rel/shard-1"), &manifest("cpu", Some("1/2"))),
            a
        );
        assert_ne!(
            work_dir(Path::new("out/rel/shard-0"), &manifest("gpu", None)),
            a
        );
        // A bare name's parent is the working directory.
        assert!(work_dir(Path::new("shard-0"), &manifest("cpu", None)).starts_with("."));
    }
}
