//! Runs an adaptive sweep — `design = "subset"` or `"importance"` — into a directory: the [`Subset`] driver hands out one
//! round at a time (all of level 0, then one Metropolis step of every chain); its
//! deployments run in batches on the backend over the thread pool, and the round's rows
//! are appended to `results.csv` in (level, step, chain) order and flushed before the next
//! round is drawn. A round's candidates depend only on the rows before it, so the file does
//! not depend on the thread count, batch size or backend order.
//!
//! `--resume` replays the stored rows through the driver (their metrics fed back instead of
//! re-run), keeps every whole round whose rows match what the driver proposes (sample index,
//! seed and parameter values), cuts the file after the last one and continues from there.
//!
//! `--shard K/N` is [`super::subset_shard`]: every chain of a level starts from the
//! ranking of the whole previous level, so shards share each round's rows through a work
//! area instead of running apart.
//!
//! Random parameters are the standard-normal dimensions, in declaration order, each mapped
//! through u = Φ(z) to its quantile; a `choice` parameter is such a latent dimension cut at
//! its cumulative weights (a chain moves between choices with their probabilities); `fixed`
//! ones are not dimensions.

use super::options::{SweepOptions, SweepOutcome};
use super::rows::{rows_of_samples, TurbulenceSeeds};
use super::run_dir::{check_resumable, fresh_manifest, open_run_dir};
use crate::sweep::backend::Backend;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::estimate::convergence::Stopped;
use crate::sweep::estimate::importance::{Importance, ImportanceEstimate, ImportanceSettings};
use crate::sweep::estimate::subset::{phi, Candidate, Estimate, Row, Subset, SubsetSettings};
use crate::sweep::plan::columns::{fmt_value, Columns};
use crate::sweep::plan::sampler::Sample;
use crate::sweep::plan::{applied_value, Design, ParamKind, Shard, SweepSpec};
use crate::sweep::store::parquet::csv_to_parquet;
use crate::sweep::store::results::{csv_line_of, unix_now, Manifest, ResultRow};

use rayon::prelude::*;
use std::io::{Seek, Write};

/// The driver's settings of a subset sweep (`target_cov`: `--target-cov`).
pub fn settings(spec: &SweepSpec, target_cov: Option<f64>) -> SubsetSettings {
    let s = spec.subset.as_ref().expect("a subset sweep has [subset]");
    SubsetSettings {
        dims: random_dims(spec),
        samples_per_level: s.samples_per_level as usize,
        level_probability: s.level_probability,
        threshold: s.threshold,
        max_levels: s.max_levels as usize,
        target_cov,
        seed: spec.seed,
    }
}

/// The driver's settings of an importance sweep (`target_cov`: `--target-cov`).
pub fn importance_settings(spec: &SweepSpec, target_cov: Option<f64>) -> ImportanceSettings {
    let s = spec
        .importance
        .as_ref()
        .expect("an importance sweep has [importance]");
    ImportanceSettings {
        dims: random_dims(spec),
        threshold: s.threshold,
        samples: s.samples as usize,
        max_form_iterations: s.max_form_iterations as usize,
        form_step: s.form_step,
        target_cov,
        seed: spec.seed,
    }
}

/// The driver of an adaptive sweep: rounds of candidates, each chosen from the rows before.
pub enum Driver {
    Subset(Subset),
    Importance(Importance),
}

/// Its estimate.
pub enum DriverEstimate {
    Subset(Estimate),
    Importance(ImportanceEstimate),
}

impl Driver {
    pub fn for_spec(spec: &SweepSpec, target_cov: Option<f64>) -> Driver {
        match spec.design {
            Design::Importance => {
                Driver::Importance(Importance::new(importance_settings(spec, target_cov)))
            }
            _ => Driver::Subset(Subset::new(settings(spec, target_cov))),
        }
    }

    pub fn next_round(&mut self) -> Option<Vec<Candidate>> {
        match self {
            Driver::Subset(d) => d.next_round(),
            Driver::Importance(d) => d.next_round(),
        }
    }

    pub fn feed(&mut self, metrics: &[f64]) {
        match self {
            Driver::Subset(d) => d.feed(metrics),
            Driver::Importance(d) => d.feed(metrics),
        }
    }

    pub fn rows(&self) -> &[Row] {
        match self {
            Driver::Subset(d) => d.rows(),
            Driver::Importance(d) => d.rows(),
        }
    }

    pub fn estimate(&self) -> DriverEstimate {
        match self {
            Driver::Subset(d) => DriverEstimate::Subset(d.estimate()),
            Driver::Importance(d) => DriverEstimate::Importance(d.estimate()),
        }
    }

    /// The progress line's message.
    pub fn progress_message(&self) -> String {
        if let Driver::Subset(d) = self {
            // Without the bootstrap of a full estimate: this runs every round.
            let l = d.levels();
            let replica = l.last().map_or(0, |x| x.replica);
            let p: f64 = l
                .iter()
                .filter(|x| x.replica == replica)
                .map(|x| x.p)
                .product();
            return format!("level {}: P_f so far {p:.3e}", l.len());
        }
        match self.estimate() {
            DriverEstimate::Subset(e) => {
                format!("level {}: P_f so far {:.3e}", e.levels.len(), e.p_f)
            }
            DriverEstimate::Importance(e) if e.samples == 0 => {
                format!("FORM iteration {}", e.form_iterations + 1)
            }
            DriverEstimate::Importance(e) => {
                format!("{} samples: P_f {:.3e}, CoV {:.3}", e.samples, e.p_f, e.cov)
            }
        }
    }
}

fn random_dims(spec: &SweepSpec) -> usize {
    spec.parameters
        .iter()
        .filter(|p| matches!(&p.kind, ParamKind::Dist(d) if d.is_random()))
        .count()
}

/// The drawn parameter values of a candidate (before `mode`).
pub fn candidate_values(spec: &SweepSpec, cand: &Candidate) -> Vec<toml::Value> {
    let mut k = 0;
    spec.parameters
        .iter()
        .map(|p| match &p.kind {
            ParamKind::Dist(d) if d.is_random() => {
                // Clamped inside (0, 1): a quantile at 0 or 1 may be infinite.
                let u = phi(cand.z[k]).clamp(f64::MIN_POSITIVE, 1.0 - f64::EPSILON / 2.0);
                k += 1;
                d.quantile(u)
            }
            ParamKind::Dist(d) => d.quantile(0.5),
            ParamKind::Grid(v) => v[0].clone(),
        })
        .collect()
}

/// A metric cell as a number (booleans 0/1; empty or unparsable: NaN, "missing").
pub fn metric_value(cell: &str) -> f64 {
    match cell {
        "true" => 1.0,
        "false" => 0.0,
        s => s.parse().unwrap_or(f64::NAN),
    }
}

/// The subset cells of a row numbered `index` (see `SUBSET_COLUMNS`).
pub(super) fn subset_cells(c: &Candidate, state: u64) -> [String; 5] {
    [
        c.level.to_string(),
        c.chain.to_string(),
        c.step.to_string(),
        c.parent.map(|p| p.to_string()).unwrap_or_default(),
        state.to_string(),
    ]
}

/// Runs deployments: per (row index, candidate) its results record without the subset cells
/// (the state column needs the driver's verdict) and status, in the order given.
pub(super) fn computed_rows(
    spec: &SweepSpec,
    backend: &dyn Backend,
    pool: &rayon::ThreadPool,
    batch: usize,
    items: &[(u64, &Candidate)],
) -> Vec<(Vec<String>, String)> {
    let columns = Columns::for_spec(spec);
    let run = |chunk: &[(u64, &Candidate)]| -> Vec<(Vec<String>, String)> {
        let samples: Vec<Sample> = chunk
            .iter()
            .map(|&(index, c)| Sample {
                index,
                seed: c.seed,
                values: candidate_values(spec, c),
            })
            .collect();
        let rows: Vec<ResultRow> =
            rows_of_samples(spec, backend, samples, TurbulenceSeeds::PerSample);
        rows.into_iter()
            .map(|row| (row.record(&columns), row.status))
            .collect()
    };
    let parts: Vec<Vec<(Vec<String>, String)>> =
        pool.install(|| items.par_chunks(batch).map(run).collect());
    parts.into_iter().flatten().collect()
}

/// Whether stored `fields` are the row the driver proposes as `cand` numbered `index`
/// (sample index, seed and applied parameter values; the subset cells not compared).
pub(super) fn row_matches(
    spec: &SweepSpec,
    index: u64,
    cand: &Candidate,
    fields: &[String],
) -> bool {
    let values = candidate_values(spec, cand);
    fields.len() >= 2 + values.len()
        && fields[0] == index.to_string()
        && fields[1] == cand.seed.to_string()
        && spec
            .parameters
            .iter()
            .zip(&values)
            .zip(&fields[2..])
            .all(|((p, v), f)| {
                applied_value(p, v)
                    .map(|a| fmt_value(&a))
                    .unwrap_or_else(|_| fmt_value(v))
                    == *f
            })
}

/// One stored line: where it ends in the file, and its fields.
struct StoredLine {
    end: u64,
    fields: Vec<String>,
}

fn read_stored(path: &std::path::Path, header: &str) -> Result<(u64, Vec<StoredLine>), SweepError> {
    let text = std::fs::read_to_string(path).map_err(io_err(path))?;
    if !text.starts_with(header) {
        return Ok((0, Vec::new()));
    }
    let mut out = Vec::new();
    let mut pos = header.len();
    while let Some(nl) = text[pos..].find('\n') {
        let line = &text[pos..pos + nl + 1];
        let rec = csv::ReaderBuilder::new()
            .has_headers(false)
            .from_reader(line.as_bytes())
            .records()
            .next();
        match rec {
            Some(Ok(r)) => out.push(StoredLine {
                end: (pos + nl + 1) as u64,
                fields: r.iter().map(str::to_string).collect(),
            }),
            _ => break,
        }
        pos += nl + 1;
    }
    Ok((header.len() as u64, out))
}

/// The pool of a run: `threads` (rayon's default if None), at most the backend's workers.
pub(super) fn worker_pool(
    backend: &dyn Backend,
    threads: Option<usize>,
) -> Result<rayon::ThreadPool, SweepError> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(t) = threads {
        b = b.num_threads(t);
    }
    let threads = b
        .build()
        .map_err(|e| SweepError::other(format!("thread pool: {e}")))?
        .current_num_threads();
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads.min(backend.max_workers()).max(1))
        .build()
        .map_err(|e| SweepError::other(format!("thread pool: {e}")))
}

/// Runs a whole subset sweep (see the module comment); called by [`super::run_sweep`].
pub fn run_subset(
    spec: &SweepSpec,
    backend: &dyn Backend,
    options: &SweepOptions,
) -> Result<SweepOutcome, SweepError> {
    let t0 = std::time::Instant::now();
    let target_cov = options.stop.as_ref().map(|r| r.target_cov);
    let dir = &options.out;
    let csv_path = dir.join("results.csv");
    let columns = Columns::for_spec(spec);
    let header = columns.header_line();
    let pool = worker_pool(backend, options.threads)?;
    let workers = pool.current_num_threads();
    let batch = backend.batch_size().max(1);
    let mut manifest = fresh_manifest(spec, backend, Shard::WHOLE, workers, batch);

    let (_lock, previous) = open_run_dir(dir, options.resume)?;
    if let Some(m) = &previous {
        check_resumable(dir, m, &manifest)?;
    }

    let mut sub = Driver::for_spec(spec, target_cov);
    let status_i = columns.index("status").expect("status column");
    let metric_i = columns
        .index(spec.adaptive_event().0)
        .expect("the metric is checked against the columns");
    let state_i = columns.names.len() - 1;
    let mut counts = [0u64; 3];
    let count = |counts: &mut [u64; 3], status: &str| match status {
        "ok" => counts[0] += 1,
        "failed" => counts[1] += 1,
        _ => counts[2] += 1,
    };
    // Replay the stored rows, whole rounds only.
    let mut keep_bytes = 0u64;
    if previous.is_some() {
        let (header_end, stored) = read_stored(&csv_path, &header)?;
        keep_bytes = header_end;
        let mut next = 0usize;
        while let Some(round) = sub.next_round() {
            if stored.len() < next + round.len() {
                break;
            }
            let lines = &stored[next..next + round.len()];
            let matches = round.iter().zip(lines).enumerate().all(|(j, (c, l))| {
                l.fields.len() == columns.names.len()
                    && row_matches(spec, (next + j) as u64, c, &l.fields)
            });
            if !matches {
                break;
            }
            let g: Vec<f64> = lines
                .iter()
                .map(|l| metric_value(&l.fields[metric_i]))
                .collect();
            sub.feed(&g);
            // The stored state column must be the one the driver decides.
            let rows = sub.rows();
            let consistent = lines
                .iter()
                .zip(&rows[next..])
                .all(|(l, r)| l.fields[state_i] == r.state.to_string());
            if !consistent {
                return Err(SweepError::other(format!(
                    "{}: row {next}'s round has state columns the driver does not reproduce; the file was edited (choose another --out)",
                    csv_path.display()
                )));
            }
            for l in lines {
                count(&mut counts, &l.fields[status_i]);
            }
            next += round.len();
            keep_bytes = lines.last().map(|l| l.end).unwrap_or(keep_bytes);
        }
        if (next as u64) < stored.len() as u64 {
            eprintln!(
                "note: {} stored rows after row {next} are recomputed (a partial or edited round)",
                stored.len() - next
            );
        }
    }
    let resumed = sub.rows().len() as u64;
    if let Some(m) = &previous {
        manifest.wall_s = m.wall_s;
        manifest.runs = m.runs + 1;
        manifest.started_unix_s = m.started_unix_s;
    }
    let prior_wall = manifest.wall_s;
    let set_counts = |m: &mut Manifest, counts: &[u64; 3], rows: u64| {
        m.rows_done = rows;
        (m.ok, m.failed, m.invalid) = (counts[0], counts[1], counts[2]);
    };
    set_counts(&mut manifest, &counts, resumed);

    let sweep_toml = dir.join("sweep.toml");
    std::fs::write(&sweep_toml, &spec.resolved_text).map_err(io_err(&sweep_toml))?;
    manifest.write(dir)?;
    let mut file = if previous.is_some() && keep_bytes > 0 {
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(&csv_path)
            .map_err(io_err(&csv_path))?;
        f.set_len(keep_bytes).map_err(io_err(&csv_path))?;
        f.seek(std::io::SeekFrom::End(0))
            .map_err(io_err(&csv_path))?;
        f
    } else {
        let mut f = std::fs::File::create(&csv_path).map_err(io_err(&csv_path))?;
        f.write_all(header.as_bytes()).map_err(io_err(&csv_path))?;
        f
    };

    let progress = if options.progress {
        let pb = indicatif::ProgressBar::new_spinner();
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {pos} deployments  {per_sec}  {msg}",
            )
            .expect("valid template"),
        );
        pb.set_position(resumed);
        pb
    } else {
        indicatif::ProgressBar::hidden()
    };
    let mut new_rows = 0u64;
    while let Some(round) = sub.next_round() {
        let first = sub.rows().len() as u64;
        let items: Vec<(u64, &Candidate)> = (first..).zip(&round).collect();
        let computed = computed_rows(spec, backend, &pool, batch, &items);
        let g: Vec<f64> = computed
            .iter()
            .map(|(f, _)| metric_value(&f[metric_i]))
            .collect();
        sub.feed(&g);
        let mut buf = String::new();
        for ((fields, status), row) in computed.iter().zip(&sub.rows()[first as usize..]) {
            let mut all = fields.clone();
            all.extend(subset_cells(&row.cand, row.state));
            buf.push_str(&csv_line_of(&all));
            count(&mut counts, status);
        }
        file.write_all(buf.as_bytes())
            .and_then(|_| file.flush())
            .map_err(io_err(&csv_path))?;
        new_rows += round.len() as u64;
        progress.set_position(sub.rows().len() as u64);
        progress.set_message(sub.progress_message());
        set_counts(&mut manifest, &counts, sub.rows().len() as u64);
        manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
        manifest.updated_unix_s = unix_now();
        manifest.write(dir)?;
    }
    file.sync_all().map_err(io_err(&csv_path))?;
    progress.finish_and_clear();

    let total = sub.rows().len() as u64;
    manifest.rows_expected = total;
    set_counts(&mut manifest, &counts, total);
    if options.parquet {
        csv_to_parquet(&csv_path, &dir.join("results.parquet"), &columns)?;
    }
    manifest.stopped = stop_record(options, &sub);
    manifest.complete = true;
    manifest.wall_s = prior_wall + t0.elapsed().as_secs_f64();
    manifest.updated_unix_s = unix_now();
    manifest.write(dir)?;
    Ok(SweepOutcome {
        dir: dir.clone(),
        resumed_rows: resumed,
        new_rows,
        complete: true,
        manifest,
    })
}

/// The manifest's record of the `--target-cov` an adaptive run ran under (its estimate and
/// CoV at the end, reached or not): `report` replays the rows with the same target.
pub(super) fn stop_record(options: &SweepOptions, sub: &Driver) -> Option<Stopped> {
    let rule = options.stop.as_ref()?;
    let (estimate, cov) = match sub.estimate() {
        DriverEstimate::Subset(e) => (e.p_f, e.cov),
        DriverEstimate::Importance(e) => (e.p_f, e.cov),
    };
    Some(Stopped {
        rule: rule.clone(),
        rows: sub.rows().len() as u64,
        estimate,
        cov,
    })
}

/// Replays a complete adaptive directory's rows through the driver: the estimate `report`
/// shows (the same code that chose the rows, so the levels cannot disagree with them).
pub fn estimate_from_dir(spec: &SweepSpec, dir: &std::path::Path) -> Result<Driver, SweepError> {
    let manifest = Manifest::read(dir)?;
    if let Some(k) = manifest.shard {
        // Every N-th row of the simulation replays as a different (wrong) one.
        return Err(SweepError::spec(
            "DIR",
            format!(
                "{} holds shard {k} of an adaptive ({}) sweep (every N-th row): merge the shards first (cablesweep merge)",
                dir.display(),
                spec.design.name()
            ),
        ));
    }
    let target_cov = manifest.stopped.as_ref().map(|s| s.rule.target_cov);
    let columns = Columns::for_spec(spec);
    let csv_path = dir.join("results.csv");
    let (_, stored) = read_stored(&csv_path, &columns.header_line())?;
    let metric_i = columns
        .index(spec.adaptive_event().0)
        .expect("the metric is checked against the columns");
    let mut sub = Driver::for_spec(spec, target_cov);
    let mut next = 0;
    while let Some(round) = sub.next_round() {
        if stored.len() < next + round.len() {
            return Err(SweepError::other(format!(
                "{}: {} rows end inside the round of row {next} (level {}; finish it with --resume)",
                csv_path.display(),
                stored.len(),
                round[0].level
            )));
        }
        let g: Vec<f64> = stored[next..next + round.len()]
            .iter()
            .map(|l| metric_value(&l.fields[metric_i]))
            .collect();
        sub.feed(&g);
        next += round.len();
    }
    Ok(sub)
}
