//! `summary.json`: the [`Summary`] record, pretty-printed, its keys exactly the record's fields.

use super::records::Summary;
use std::io::Write;
use std::path::Path;

/// The summary as pretty JSON text (non-finite numbers become `null`).
pub fn summary_json(summary: &Summary) -> String {
    serde_json::to_string_pretty(summary).expect("Summary serialises")
}

/// Writes `summary.json` (with a trailing newline).
pub fn write_summary(path: &Path, summary: &Summary) -> std::io::Result<()> {
    let mut f = std::io::BufWriter::new(std::fs::File::create(path)?);
    f.write_all(summary_json(summary).as_bytes())?;
    f.write_all(b"\n")?;
    f.flush()
}
