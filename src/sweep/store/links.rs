//! The per-sample, per-link peak tensions of a sweep: `links.csv`, appended as rows land (in
//! sample order, each chunk written and flushed *before* its rows of `results.csv`, so every
//! kept results row has its links), and `links.parquet` once the directory is complete.
//! `report` recomputes the Weibull strength model from them under any parameters, without
//! re-running the deployments.
//!
//! Columns: `sample, link, origin, released_s, length_m, peak_tension_n, peak_tension_s` (one
//! row per link of each deployment that recorded its links; `origin` is initial / c / p).

use super::results::ResultRow;
use crate::output::LinkRecord;
use crate::state::Origin;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::fmt_f64;
use crate::sweep::plan::Shard;
use std::collections::BTreeMap;
use std::io::{BufRead, BufReader, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub const LINKS_CSV: &str = "links.csv";
pub const LINKS_PARQUET: &str = "links.parquet";
pub const LINK_COLUMNS: &[&str] = &[
    "sample",
    "link",
    "origin",
    "released_s",
    "length_m",
    "peak_tension_n",
    "peak_tension_s",
];

fn header() -> String {
    LINK_COLUMNS.join(",") + "\n"
}

fn origin_name(o: Origin) -> &'static str {
    match o {
        Origin::Initial => "initial",
        Origin::C => "c",
        Origin::P => "p",
    }
}

/// One CSV line (floats in shortest round-trip form, so the file is deterministic).
fn line(sample: u64, l: &LinkRecord) -> String {
    format!(
        "{sample},{},{},{},{},{},{}\n",
        l.link_id,
        origin_name(l.origin),
        fmt_f64(l.released_s),
        fmt_f64(l.length_m),
        fmt_f64(l.peak_tension_n),
        fmt_f64(l.peak_tension_s)
    )
}

/// The append log `links.csv` of a running sweep.
pub struct LinksLog {
    path: PathBuf,
    file: std::fs::File,
    buf: String,
}

impl LinksLog {
    /// Opens `DIR/links.csv` for a run that keeps the first `done` rows of `shard`: a fresh
    /// file when `done` is 0, else the existing one cut after the links of those rows (a
    /// chunk whose results rows were lost to a kill is dropped; a torn last line too).
    pub fn open(dir: &Path, shard: Shard, done: u64) -> Result<LinksLog, SweepError> {
        Ok(Self::open_keeping(dir, shard, done, &[])?.0)
    }

    /// [`LinksLog::open`], also returning the links (CSV lines) that the existing file holds
    /// for `later` samples beyond the first `done`: rows a resume keeps after a recomputed one,
    /// whose links are written again, in sample order, with [`LinksLog::push_lines`].
    pub fn open_keeping(
        dir: &Path,
        shard: Shard,
        done: u64,
        later: &[u64],
    ) -> Result<(LinksLog, BTreeMap<u64, String>), SweepError> {
        let path = dir.join(LINKS_CSV);
        let saved = if later.is_empty() || !path.exists() {
            BTreeMap::new()
        } else {
            lines_of(&path, later)?
        };
        let keep = if done > 0 && path.exists() {
            kept_length(&path, shard, done)?
        } else {
            None
        };
        let mut file = match keep {
            Some(len) => {
                let f = std::fs::OpenOptions::new()
                    .write(true)
                    .open(&path)
                    .map_err(io_err(&path))?;
                f.set_len(len).map_err(io_err(&path))?;
                f
            }
            None => {
                // No usable log (fresh run, or a directory from before links were kept):
                // start one; `report` sees which ok rows lack records.
                let mut f = std::fs::File::create(&path).map_err(io_err(&path))?;
                f.write_all(header().as_bytes()).map_err(io_err(&path))?;
                f
            }
        };
        file.seek(std::io::SeekFrom::End(0))
            .map_err(io_err(&path))?;
        let log = LinksLog {
            path,
            file,
            buf: String::new(),
        };
        Ok((log, saved))
    }

    /// Queues links lines saved by [`LinksLog::open_keeping`] (a kept row's).
    pub fn push_lines(&mut self, lines: &str) {
        self.buf.push_str(lines);
    }

    /// Queues the links of rows about to be written (in sample order).
    pub fn push(&mut self, rows: &[ResultRow]) {
        for r in rows {
            for l in &r.links {
                self.buf.push_str(&line(r.sample, l));
            }
        }
    }

    /// Writes and flushes what was queued; call before writing the rows themselves.
    pub fn flush(&mut self) -> Result<(), SweepError> {
        if !self.buf.is_empty() {
            self.file
                .write_all(self.buf.as_bytes())
                .and_then(|_| self.file.flush())
                .map_err(|e| SweepError::io(&self.path, e))?;
            self.buf.clear();
        }
        Ok(())
    }
}

/// The complete lines of `links.csv` (our header) whose sample is one of `samples`, by sample.
fn lines_of(path: &Path, samples: &[u64]) -> Result<BTreeMap<u64, String>, SweepError> {
    let wanted: std::collections::BTreeSet<u64> = samples.iter().copied().collect();
    let f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut r = BufReader::new(f);
    let mut lineb = String::new();
    let mut out: BTreeMap<u64, String> = BTreeMap::new();
    r.read_line(&mut lineb).map_err(io_err(path))?;
    if lineb != header() {
        return Ok(out);
    }
    loop {
        lineb.clear();
        let n = r.read_line(&mut lineb).map_err(io_err(path))?;
        if n == 0 || !lineb.ends_with('\n') {
            break;
        }
        if let Some(s) = lineb.split(',').next().and_then(|s| s.parse::<u64>().ok()) {
            if wanted.contains(&s) {
                out.entry(s).or_default().push_str(&lineb);
            }
        }
    }
    Ok(out)
}

/// The byte length of `links.csv` holding exactly the links of the first `done` samples of
/// `shard` (None: the header is not ours, start afresh).
fn kept_length(path: &Path, shard: Shard, done: u64) -> Result<Option<u64>, SweepError> {
    let f = std::fs::File::open(path).map_err(io_err(path))?;
    let mut r = BufReader::new(f);
    let mut lineb = String::new();
    r.read_line(&mut lineb).map_err(io_err(path))?;
    if lineb != header() {
        return Ok(None);
    }
    let mut keep = lineb.len() as u64;
    let last = shard.index(done - 1);
    loop {
        lineb.clear();
        let n = r.read_line(&mut lineb).map_err(io_err(path))?;
        if n == 0 || !lineb.ends_with('\n') {
            break;
        }
        let sample: Option<u64> = lineb.split(',').next().and_then(|s| s.parse().ok());
        match sample {
            Some(s) if s <= last && s >= shard.k && (s - shard.k).is_multiple_of(shard.n) => {
                keep += n as u64
            }
            _ => break,
        }
    }
    Ok(Some(keep))
}

/// What the report needs of one sample's links.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkPeak {
    pub length_m: f64,
    pub peak_tension_n: f64,
}

/// Reads `DIR/links.csv` grouped by sample (None when the directory has none).
pub fn read_links(dir: &Path) -> Result<Option<BTreeMap<u64, Vec<LinkPeak>>>, SweepError> {
    let path = dir.join(LINKS_CSV);
    if !path.exists() {
        return Ok(None);
    }
    let bad = |e: String| SweepError::other(format!("{}: {e}", path.display()));
    let mut reader = csv::Reader::from_path(&path).map_err(|e| bad(e.to_string()))?;
    let head = reader.headers().map_err(|e| bad(e.to_string()))?.clone();
    let col = |name: &str| {
        head.iter()
            .position(|h| h == name)
            .ok_or_else(|| bad(format!("no column `{name}`")))
    };
    let (is, il, it) = (col("sample")?, col("length_m")?, col("peak_tension_n")?);
    let mut out: BTreeMap<u64, Vec<LinkPeak>> = BTreeMap::new();
    for (i, rec) in reader.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let f = |j: usize| rec.get(j).and_then(|s| s.parse::<f64>().ok());
        let (Some(s), Some(length_m), Some(peak_tension_n)) = (
            rec.get(is).and_then(|s| s.parse::<u64>().ok()),
            f(il),
            f(it),
        ) else {
            return Err(bad(format!("line {}: cannot parse", i + 2)));
        };
        out.entry(s).or_default().push(LinkPeak {
            length_m,
            peak_tension_n,
        });
    }
    Ok(Some(out))
}

/// Merges the links of the N shards of a sweep (`dirs[k]` is shard k/N) into `out`, in
/// sample order (what one unsharded run writes); nothing when a shard has no links file.
pub fn merge(dirs: &[PathBuf], samples: u64, out: &Path) -> Result<(), SweepError> {
    if dirs.iter().any(|d| !d.join(LINKS_CSV).exists()) {
        return Ok(());
    }
    let mut readers = Vec::new();
    for d in dirs {
        let path = d.join(LINKS_CSV);
        let mut r = BufReader::new(std::fs::File::open(&path).map_err(io_err(&path))?);
        let mut h = String::new();
        r.read_line(&mut h).map_err(io_err(&path))?;
        if h != header() {
            return Err(SweepError::other(format!(
                "{}: not a links file of this version",
                path.display()
            )));
        }
        readers.push((path, r.lines().peekable()));
    }
    let tmp = out.join("links.csv.tmp");
    {
        let mut w = std::io::BufWriter::new(std::fs::File::create(&tmp).map_err(io_err(&tmp))?);
        w.write_all(header().as_bytes()).map_err(io_err(&tmp))?;
        for i in 0..samples {
            let (path, lines) = &mut readers[(i % dirs.len() as u64) as usize];
            while let Some(Ok(line)) = lines.peek() {
                if line.split(',').next().and_then(|s| s.parse::<u64>().ok()) != Some(i) {
                    break;
                }
                w.write_all(line.as_bytes())
                    .and_then(|_| w.write_all(b"\n"))
                    .map_err(io_err(&tmp))?;
                lines.next();
            }
            if let Some(Err(_)) = lines.peek() {
                let e = lines.next().unwrap().unwrap_err();
                return Err(SweepError::io(path, e));
            }
        }
        w.flush().map_err(io_err(&tmp))?;
    }
    for (path, lines) in &mut readers {
        if lines.next().is_some() {
            return Err(SweepError::other(format!(
                "{}: links of samples beyond the shard's rows",
                path.display()
            )));
        }
    }
    let csv = out.join(LINKS_CSV);
    std::fs::rename(&tmp, &csv).map_err(io_err(&csv))?;
    to_parquet(out)
}

fn pq_err(path: &Path) -> impl Fn(parquet::errors::ParquetError) -> SweepError + '_ {
    move |e| SweepError::other(format!("{}: {e}", path.display()))
}

/// Converts a complete `DIR/links.csv` to `DIR/links.parquet` (row groups of 65536 links).
pub fn to_parquet(dir: &Path) -> Result<(), SweepError> {
    use parquet::basic::{LogicalType, Repetition, Type as Physical};
    use parquet::data_type::{ByteArray, ByteArrayType, DoubleType, Int64Type};
    use parquet::file::properties::WriterProperties;
    use parquet::file::writer::SerializedFileWriter;
    use parquet::schema::types::Type;

    let csv_path = dir.join(LINKS_CSV);
    let out = dir.join(LINKS_PARQUET);
    let field = |name: &str, phys, logical| {
        Type::primitive_type_builder(name, phys)
            .with_repetition(Repetition::REQUIRED)
            .with_logical_type(logical)
            .build()
            .map(Arc::new)
    };
    let u64t = || Some(LogicalType::integer(64, false));
    let fields = vec![
        field("sample", Physical::INT64, u64t()),
        field("link", Physical::INT64, u64t()),
        field("origin", Physical::BYTE_ARRAY, Some(LogicalType::String)),
        field("released_s", Physical::DOUBLE, None),
        field("length_m", Physical::DOUBLE, None),
        field("peak_tension_n", Physical::DOUBLE, None),
        field("peak_tension_s", Physical::DOUBLE, None),
    ]
    .into_iter()
    .collect::<Result<Vec<_>, _>>()
    .map_err(pq_err(&out))?;
    let schema = Arc::new(
        Type::group_type_builder("links")
            .with_fields(fields)
            .build()
            .map_err(pq_err(&out))?,
    );
    let tmp = dir.join("links.parquet.tmp");
    let file = std::fs::File::create(&tmp).map_err(io_err(&tmp))?;
    let props = Arc::new(
        WriterProperties::builder()
            .set_created_by("cablesweep".into())
            .build(),
    );
    let mut writer = SerializedFileWriter::new(file, schema, props).map_err(pq_err(&out))?;
    let mut reader = csv::Reader::from_path(&csv_path)
        .map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
    let mut records = reader.records();
    loop {
        let mut ints: [Vec<i64>; 2] = Default::default();
        let mut origin: Vec<ByteArray> = Vec::new();
        let mut floats: [Vec<f64>; 4] = Default::default();
        for rec in records.by_ref().take(65536) {
            let rec = rec.map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
            let bad = || SweepError::other(format!("{}: cannot parse a row", csv_path.display()));
            for (j, v) in ints.iter_mut().enumerate() {
                v.push(rec.get(j).and_then(|s| s.parse().ok()).ok_or_else(bad)?);
            }
            origin.push(ByteArray::from(rec.get(2).ok_or_else(bad)?));
            for (j, v) in floats.iter_mut().enumerate() {
                v.push(
                    rec.get(3 + j)
                        .and_then(|s| s.parse().ok())
                        .ok_or_else(bad)?,
                );
            }
        }
        if origin.is_empty() {
            break;
        }
        let mut rg = writer.next_row_group().map_err(pq_err(&out))?;
        let mut i = 0;
        while let Some(mut col) = rg.next_column().map_err(pq_err(&out))? {
            match i {
                0 | 1 => col
                    .typed::<Int64Type>()
                    .write_batch(&ints[i], None, None)
                    .map(|_| ()),
                2 => col
                    .typed::<ByteArrayType>()
                    .write_batch(&origin, None, None)
                    .map(|_| ()),
                _ => col
                    .typed::<DoubleType>()
                    .write_batch(&floats[i - 3], None, None)
                    .map(|_| ()),
            }
            .map_err(pq_err(&out))?;
            col.close().map_err(pq_err(&out))?;
            i += 1;
        }
        rg.close().map_err(pq_err(&out))?;
    }
    writer.close().map_err(pq_err(&out))?;
    std::fs::rename(&tmp, &out).map_err(io_err(&out))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(id: u64, t: f64) -> LinkRecord {
        LinkRecord {
            link_id: id,
            origin: Origin::C,
            released_s: 0.25,
            length_m: 1.0,
            peak_tension_n: t,
            peak_tension_s: 0.5,
            slack_s: 0.0,
        }
    }

    #[test]
    fn a_resume_keeps_exactly_the_links_of_the_kept_rows() {
        let tmp = tempfile::tempdir().unwrap();
        let dir = tmp.path();
        // Shard 1/2: samples 1, 3, 5, …; three rows kept, a fourth chunk's links written
        // (its results rows lost to the kill) and a torn line after it.
        let mut text = header();
        for s in [1u64, 3, 5, 7] {
            text.push_str(&line(s, &rec(0, 1.0)));
            text.push_str(&line(s, &rec(1, 2.0)));
        }
        text.push_str("9,0,c,0.2");
        std::fs::write(dir.join(LINKS_CSV), &text).unwrap();
        let shard = Shard { k: 1, n: 2 };
        drop(LinksLog::open(dir, shard, 3).unwrap());
        let kept = std::fs::read_to_string(dir.join(LINKS_CSV)).unwrap();
        let samples: Vec<&str> = kept.lines().skip(1).map(|l| &l[..1]).collect();
        assert_eq!(samples, ["1", "1", "3", "3", "5", "5"]);
        let links = read_links(dir).unwrap().unwrap();
        assert_eq!(links.keys().copied().collect::<Vec<_>>(), [1, 3, 5]);
    }
}
