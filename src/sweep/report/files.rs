//! The files `report` writes, removed before a new report is written (so that no figure
//! computed under other parameters than the ones the report states stays beside it).

use crate::sweep::error::{io_err, SweepError};
use std::path::Path;

/// The files `report` writes.
pub const REPORT_FILES: &[&str] = &[
    "report.md",
    "report.html",
    "report.json",
    "peak_tension_hist.png",
    "exceedance.png",
    "heatmap.png",
    "sensitivity.csv",
    "sensitivity.png",
    "convergence.png",
    "scatter_matrix.png",
];

/// Removes the earlier report's files from `dir`.
pub fn remove_report_files(dir: &Path) -> Result<(), SweepError> {
    for f in REPORT_FILES {
        let p = dir.join(f);
        if p.exists() {
            std::fs::remove_file(&p).map_err(io_err(&p))?;
        }
    }
    Ok(())
}
