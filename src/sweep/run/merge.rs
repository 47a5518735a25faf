//! `cablesweep merge DIR... --out DIR`: combines the shards of one sweep into what one
//! unsharded run gives (the same `results.csv`, byte for byte).

use super::lock::Lock;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::Columns;
use crate::sweep::plan::{Shard, SweepSpec};
use crate::sweep::store::links;
use crate::sweep::store::parquet::csv_to_parquet;
use crate::sweep::store::results::{line_sample, unix_now, Manifest, TempFile, TEMP_FILES};
use std::io::{BufRead, BufReader, BufWriter, Write};
use std::path::{Path, PathBuf};

/// Merges complete shard directories into `out`.
pub fn merge(inputs: &[PathBuf], out: &Path) -> Result<Manifest, SweepError> {
    if inputs.is_empty() {
        return Err(SweepError::spec("DIR", "give at least one shard directory"));
    }
    let mut parts = Vec::new();
    for dir in inputs {
        let m = Manifest::read(dir)?;
        if !m.complete {
            return Err(SweepError::other(format!(
                "{}: shard {} is incomplete ({}/{} rows): finish it with --resume",
                dir.display(),
                m.shard.as_deref().unwrap_or("0/1"),
                m.rows_done,
                m.rows_expected
            )));
        }
        let (k, n) = match &m.shard {
            None => (0, 1),
            Some(s) => {
                let sh: Shard = s.parse()?;
                (sh.k, sh.n)
            }
        };
        parts.push((dir.clone(), m, k, n));
    }
    let first = parts[0].1.clone();
    let n = parts[0].3;
    for (dir, m, _, pn) in &parts {
        if let Some((field, a, b)) = first.identity_difference(m) {
            return Err(SweepError::spec(
                field,
                format!(
                    "shard {} has {field} {b}, shard {} has {a}: shards of different runs cannot be merged",
                    dir.display(),
                    parts[0].0.display()
                ),
            ));
        }
        if *pn != n {
            return Err(SweepError::spec(
                "DIR",
                format!(
                    "{} is split into {pn} shards, {} into {n}",
                    dir.display(),
                    parts[0].0.display()
                ),
            ));
        }
    }
    let mut by_k: Vec<Option<&PathBuf>> = vec![None; n as usize];
    for (dir, _, k, _) in &parts {
        if let Some(other) = by_k[*k as usize] {
            return Err(SweepError::spec(
                "DIR",
                format!(
                    "shard {k}/{n} is given twice: {} and {}",
                    other.display(),
                    dir.display()
                ),
            ));
        }
        by_k[*k as usize] = Some(dir);
    }
    if by_k.iter().any(Option::is_none) {
        let missing: Vec<String> = by_k
            .iter()
            .enumerate()
            .filter(|(_, d)| d.is_none())
            .map(|(i, _)| format!("{i}/{n}"))
            .collect();
        return Err(SweepError::spec(
            "DIR",
            format!("shards missing: {} (of {n})", missing.join(", ")),
        ));
    }
    parts.sort_by_key(|p| p.2);
    // Merging onto an input would overwrite a shard's results while reading them.
    if let Ok(o) = out.canonicalize() {
        for (dir, ..) in &parts {
            if dir.canonicalize().is_ok_and(|d| d == o) {
                return Err(SweepError::spec(
                    "--out",
                    format!(
                        "{} is one of the shards: merge into another directory",
                        out.display()
                    ),
                ));
            }
        }
    }

    let spec_text =
        std::fs::read_to_string(parts[0].0.join("sweep.toml")).map_err(io_err(&parts[0].0))?;
    let spec = SweepSpec::from_toml_str(&spec_text, Path::new("."))?;
    // A subset sweep's `samples` is its bound, not a cut (which it refuses).
    let spec = if spec.design.is_adaptive() {
        spec
    } else {
        spec.with_samples(first.samples)?
    };
    let columns = Columns::for_spec(&spec);
    // A subset simulation's size is known only at its end (`samples` bounds it): its
    // shards' rows together.
    let total = if spec.design.is_adaptive() {
        parts.iter().map(|p| p.1.rows_done).sum()
    } else {
        first.samples
    };

    let mut readers = Vec::new();
    let header = columns.header_line();
    for (dir, ..) in &parts {
        let path = dir.join("results.csv");
        let mut r = BufReader::new(std::fs::File::open(&path).map_err(io_err(&path))?);
        let mut h = String::new();
        r.read_line(&mut h).map_err(io_err(&path))?;
        if h != header {
            return Err(SweepError::other(format!(
                "{}: its header is not this sweep's columns",
                path.display()
            )));
        }
        readers.push((path, r.lines()));
    }

    std::fs::create_dir_all(out).map_err(io_err(out))?;
    let _lock = Lock::acquire(out, "merge")?;
    // Until the merged manifest is written, `out` must not look like a finished table.
    for t in TEMP_FILES.iter().chain(&["manifest.json"]) {
        let _ = std::fs::remove_file(out.join(t));
    }
    let out_csv = out.join("results.csv");
    let tmp_file = TempFile::new(out.join("results.csv.tmp"));
    let tmp = tmp_file.path().to_path_buf();
    {
        let mut w = BufWriter::new(std::fs::File::create(&tmp).map_err(io_err(&tmp))?);
        w.write_all(header.as_bytes()).map_err(io_err(&tmp))?;
        for i in 0..total {
            let (path, lines) = &mut readers[(i % n) as usize];
            let line = lines
                .next()
                .ok_or_else(|| {
                    SweepError::other(format!("{}: ends before sample {i}", path.display()))
                })?
                .map_err(io_err(path))?;
            if line_sample(&line) != Some(i) {
                return Err(SweepError::other(format!(
                    "{}: expected sample {i}",
                    path.display()
                )));
            }
            w.write_all(line.as_bytes()).map_err(io_err(&tmp))?;
            w.write_all(b"\n").map_err(io_err(&tmp))?;
        }
        w.flush().map_err(io_err(&tmp))?;
    }
    for (path, lines) in &mut readers {
        if lines.next().is_some() {
            return Err(SweepError::other(format!(
                "{}: has rows beyond the sweep",
                path.display()
            )));
        }
    }
    tmp_file.commit(&out_csv)?;
    csv_to_parquet(&out_csv, &out.join("results.parquet"), &columns)?;
    let dirs: Vec<PathBuf> = parts.iter().map(|p| p.0.clone()).collect();
    links::merge(&dirs, total, out)?;
    std::fs::write(out.join("sweep.toml"), &spec_text).map_err(io_err(out))?;
    let mut m = first.clone();
    m.shard = None;
    m.rows_expected = total;
    m.rows_done = total;
    m.complete = true;
    m.ok = parts.iter().map(|p| p.1.ok).sum();
    m.failed = parts.iter().map(|p| p.1.failed).sum();
    m.invalid = parts.iter().map(|p| p.1.invalid).sum();
    m.wall_s = parts.iter().map(|p| p.1.wall_s).sum();
    m.runs = parts.iter().map(|p| p.1.runs).sum();
    m.started_unix_s = parts
        .iter()
        .map(|p| p.1.started_unix_s)
        .fold(f64::INFINITY, f64::min);
    m.updated_unix_s = unix_now();
    m.write(out)?;
    Ok(m)
}
