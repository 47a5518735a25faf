//! Outputs of a run: records, and their files (summary.json, CSVs, plots).

pub mod records;

pub use records::{EventRecord, LinkRecord, Run, SnapshotRow, Summary, TimeseriesRow};
