//! What a resume keeps of an earlier run's `results.csv`: every complete row is checked (it
//! parses, it is in canonical form, its sample, seed and input columns are the ones this
//! sweep draws for that index); a row that fails is dropped, to be recomputed, and said on
//! stderr. So a damaged file never makes a resume fail or stick, and the finished table is
//! the one an uninterrupted run writes.

use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::{fmt_f64, fmt_value, ColKind, Columns};
use crate::sweep::plan::sampler::Sampler;
use crate::sweep::plan::{applied_value, Shard, SweepSpec};
use crate::sweep::random::sequence::sample_seed;
use crate::sweep::store::results::csv_line_of;
use std::collections::HashMap;
use std::path::Path;

/// Row counts by status.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Counts {
    pub ok: u64,
    pub failed: u64,
    pub invalid: u64,
}

impl Counts {
    pub fn add(&mut self, status: &str) {
        match status {
            "ok" => self.ok += 1,
            "invalid" => self.invalid += 1,
            _ => self.failed += 1,
        }
    }
}

/// The rows kept from an earlier run.
#[derive(Debug, Default)]
pub struct Kept {
    /// Bytes of `results.csv` to keep: the header and the rows of positions `0..prefix`.
    pub keep_bytes: u64,
    pub prefix: usize,
    /// Status counts of the prefix.
    pub counts: Counts,
    /// Checked rows after the first dropped one: position → (line with its newline, status).
    pub tail: HashMap<usize, (String, String)>,
    /// Why rows were dropped (for stderr).
    pub notes: Vec<String>,
}

/// Checks one complete line; returns (position in the shard, status).
fn check_line(
    line: &str,
    columns: &Columns,
    spec: &SweepSpec,
    sampler: &Sampler,
    shard: Shard,
    rows: usize,
) -> Result<(usize, String), String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .from_reader(line.as_bytes());
    let rec = reader
        .records()
        .next()
        .ok_or("empty line")?
        .map_err(|e| format!("not CSV: {e}"))?;
    let f: Vec<&str> = rec.iter().collect();
    if f.len() != columns.names.len() {
        return Err(format!("{} fields, not {}", f.len(), columns.names.len()));
    }
    if csv_line_of(&f) != format!("{line}\n") {
        return Err("not in the form this sweep writes".into());
    }
    let sample: u64 = f[0]
        .parse()
        .map_err(|_| format!("sample `{}` is not an index", f[0]))?;
    if sample >= spec.samples || sample % shard.n != shard.k {
        return Err(format!("sample {sample} is not in this sweep or shard"));
    }
    let pos = ((sample - shard.k) / shard.n) as usize;
    if pos >= rows {
        return Err(format!("sample {sample} is beyond this shard"));
    }
    let name = |i: usize| &columns.names[i];
    if f[1] != sample_seed(spec.seed, sample).to_string() {
        return Err(format!(
            "sample {sample}: seed `{}` is not this sweep's",
            f[1]
        ));
    }
    let drawn = sampler.sample(spec, sample);
    for (i, (p, v)) in spec.parameters.iter().zip(&drawn.values).enumerate() {
        let expected = fmt_value(&applied_value(p, v).unwrap_or_else(|_| v.clone()));
        if f[2 + i] != expected {
            return Err(format!(
                "sample {sample}: `{}` = `{}`, but this sweep draws `{expected}`",
                name(2 + i),
                f[2 + i]
            ));
        }
    }
    let status = f[columns.first_metric - 2];
    if !matches!(status, "ok" | "failed" | "invalid") {
        return Err(format!("sample {sample}: status `{status}`"));
    }
    for (i, &s) in f.iter().enumerate().skip(columns.first_metric) {
        if s.is_empty() {
            continue;
        }
        if status == "invalid" {
            return Err(format!(
                "sample {sample}: an invalid row with `{}` = `{s}`",
                name(i)
            ));
        }
        let canonical = match columns.kinds[i] {
            ColKind::U64 => s.parse::<u64>().ok().map(|u| u.to_string()),
            ColKind::I64 => s.parse::<i64>().ok().map(|u| u.to_string()),
            ColKind::F64 => s.parse::<f64>().ok().map(fmt_f64),
            ColKind::Bool => s.parse::<bool>().ok().map(|b| b.to_string()),
            ColKind::Str | ColKind::ListF64 => Some(s.to_string()),
        };
        if canonical.as_deref() != Some(s) {
            return Err(format!(
                "sample {sample}: `{}` = `{s}` does not parse",
                name(i)
            ));
        }
    }
    Ok((pos, status.to_string()))
}

/// Reads and checks the rows of `path` for a resume of `rows` rows of `shard`.
pub fn read_kept(
    path: &Path,
    columns: &Columns,
    spec: &SweepSpec,
    sampler: &Sampler,
    shard: Shard,
    rows: usize,
) -> Result<Kept, SweepError> {
    let data = std::fs::read(path).map_err(io_err(path))?;
    let header = columns.header_line();
    let mut kept = Kept::default();
    if !data.starts_with(header.as_bytes()) {
        kept.notes.push(format!(
            "{}: its header is not this sweep's columns: every row is recomputed",
            path.display()
        ));
        return Ok(kept);
    }
    kept.keep_bytes = header.len() as u64;
    let mut broken = false;
    let mut offset = header.len();
    let mut line_no = 1; // the header is line 1
    while let Some(nl) = data[offset..].iter().position(|&b| b == b'\n') {
        line_no += 1;
        let raw = &data[offset..offset + nl];
        offset += nl + 1;
        let checked = std::str::from_utf8(raw)
            .map_err(|_| "not UTF-8".to_string())
            .and_then(|line| check_line(line, columns, spec, sampler, shard, rows));
        match checked {
            Ok((pos, status)) if !broken && pos == kept.prefix => {
                kept.prefix += 1;
                kept.counts.add(&status);
                kept.keep_bytes = offset as u64;
            }
            Ok((pos, status)) if pos >= kept.prefix && !kept.tail.contains_key(&pos) => {
                broken = true;
                let line = String::from_utf8_lossy(raw).into_owned() + "\n";
                kept.tail.insert(pos, (line, status));
            }
            Ok((pos, _)) => {
                broken = true;
                kept.notes.push(format!(
                    "{}: line {line_no}: a second row of shard position {pos}: dropped",
                    path.display()
                ));
            }
            Err(why) => {
                broken = true;
                kept.notes.push(format!(
                    "{}: line {line_no}: {why}: recomputed",
                    path.display()
                ));
            }
        }
    }
    if offset < data.len() {
        kept.notes.push(format!(
            "{}: a partial last line (the run was stopped mid-write): recomputed",
            path.display()
        ));
    }
    Ok(kept)
}
