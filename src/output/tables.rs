//! The CSV files of a run: `timeseries.csv`, `snapshots.csv`, `links.csv`, `events.csv`,
//! `envelope.csv`.
//! Column names are the record fields (units in the names). The header row is written even
//! when a table has no rows, so every file always has its columns.

use super::records::{EnvelopeRow, EventRecord, LinkRecord, SnapshotRow, TimeseriesRow};
use serde::Serialize;
use std::path::Path;

pub const TIMESERIES_COLUMNS: &[&str] = &[
    "t_s",
    "tension_c_n",
    "payout_c_m",
    "links_c",
    "links_p",
    "max_tension_n",
    "n_links",
    "first_link_m",
    "first_link_rate_mps",
    "release_speed_mps",
    "tip_drift_m",
    "event",
];
pub const SNAPSHOT_COLUMNS: &[&str] = &["t_s", "point", "link_id", "origin", "x_m", "y_m", "z_m"];
pub const LINK_COLUMNS: &[&str] = &[
    "link_id",
    "origin",
    "released_s",
    "length_m",
    "peak_tension_n",
    "peak_tension_s",
    "slack_s",
];
pub const EVENT_COLUMNS: &[&str] = &["t_s", "kind", "n_links", "tension_c_n"];
pub const ENVELOPE_COLUMNS: &[&str] = &[
    "link_id",
    "origin",
    "arc_start_m",
    "arc_end_m",
    "max_tension_n",
    "t_max_tension_s",
    "min_tension_n",
    "t_min_tension_s",
    "max_tension_after_empty_n",
    "t_max_tension_after_empty_s",
    "min_tension_after_empty_n",
    "t_min_tension_after_empty_s",
];

/// Writes `rows` to `path` as CSV under the header `columns`.
pub fn write_csv<T: Serialize>(path: &Path, columns: &[&str], rows: &[T]) -> std::io::Result<()> {
    let mut w = csv::WriterBuilder::new()
        .has_headers(false)
        .from_path(path)
        .map_err(csv_to_io)?;
    w.write_record(columns).map_err(csv_to_io)?;
    for row in rows {
        w.serialize(row).map_err(csv_to_io)?;
    }
    w.flush()
}

fn csv_to_io(e: csv::Error) -> std::io::Error {
    match e.into_kind() {
        csv::ErrorKind::Io(e) => e,
        other => std::io::Error::other(format!("{other:?}")),
    }
}

/// The columns a wind that is not constant adds after `event` (`TimeseriesRow::wind_seen_mps`).
pub const TIMESERIES_WIND_COLUMNS: &[&str] = &[
    "wind_c_x_mps",
    "wind_c_y_mps",
    "wind_c_z_mps",
    "wind_mid_x_mps",
    "wind_mid_y_mps",
    "wind_mid_z_mps",
    "wind_tip_x_mps",
    "wind_tip_y_mps",
    "wind_tip_z_mps",
];

pub fn write_timeseries(path: &Path, rows: &[TimeseriesRow]) -> std::io::Result<()> {
    if rows.iter().all(|r| r.wind_seen_mps.is_none()) {
        return write_csv(path, TIMESERIES_COLUMNS, rows);
    }
    let columns: Vec<&str> = TIMESERIES_COLUMNS
        .iter()
        .chain(TIMESERIES_WIND_COLUMNS)
        .copied()
        .collect();
    let rows: Vec<_> = rows
        .iter()
        .map(|r| (r, r.wind_seen_mps.unwrap_or([f64::NAN; 9])))
        .collect();
    write_csv(path, &columns, &rows)
}

pub fn write_snapshots(path: &Path, rows: &[SnapshotRow]) -> std::io::Result<()> {
    write_csv(path, SNAPSHOT_COLUMNS, rows)
}

pub fn write_links(path: &Path, rows: &[LinkRecord]) -> std::io::Result<()> {
    write_csv(path, LINK_COLUMNS, rows)
}

pub fn write_events(path: &Path, rows: &[EventRecord]) -> std::io::Result<()> {
    write_csv(path, EVENT_COLUMNS, rows)
}

pub fn write_envelope(path: &Path, rows: &[EnvelopeRow]) -> std::io::Result<()> {
    write_csv(path, ENVELOPE_COLUMNS, rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::Origin;

    /// The header consts must be the records' serialised field names, in order.
    fn header_of<T: Serialize>(row: &T) -> Vec<String> {
        let mut w = csv::Writer::from_writer(vec![]);
        w.serialize(row).unwrap();
        let text = String::from_utf8(w.into_inner().unwrap()).unwrap();
        text.lines()
            .next()
            .unwrap()
            .split(',')
            .map(String::from)
            .collect()
    }

    #[test]
    fn columns_match_records() {
        let ts = TimeseriesRow {
            t_s: 0.0,
            tension_c_n: 0.0,
            payout_c_m: 0.0,
            links_c: 0,
            links_p: 0,
            max_tension_n: 0.0,
            n_links: 1,
            first_link_m: 1.0,
            first_link_rate_mps: 0.0,
            release_speed_mps: 0.0,
            tip_drift_m: 0.0,
            event: String::new(),
            wind_seen_mps: None,
        };
        assert_eq!(header_of(&ts), TIMESERIES_COLUMNS);
        let sn = SnapshotRow {
            t_s: 0.0,
            point: 0,
            link_id: -1,
            origin: "c".into(),
            x_m: 0.0,
            y_m: 0.0,
            z_m: 0.0,
        };
        assert_eq!(header_of(&sn), SNAPSHOT_COLUMNS);
        let lk = LinkRecord {
            link_id: 0,
            origin: Origin::Initial,
            released_s: 0.0,
            length_m: 1.0,
            peak_tension_n: 0.0,
            peak_tension_s: 0.0,
            slack_s: 0.0,
        };
        assert_eq!(header_of(&lk), LINK_COLUMNS);
        let ev = EventRecord {
            t_s: 0.0,
            kind: "x".into(),
            n_links: 1,
            tension_c_n: 0.0,
        };
        assert_eq!(header_of(&ev), EVENT_COLUMNS);
        let en = EnvelopeRow {
            link_id: 0,
            origin: Origin::Initial,
            arc_start_m: 0.0,
            arc_end_m: 1.0,
            max_tension_n: 1.0,
            t_max_tension_s: 0.0,
            min_tension_n: 0.0,
            t_min_tension_s: 0.0,
            max_tension_after_empty_n: f64::NAN,
            t_max_tension_after_empty_s: f64::NAN,
            min_tension_after_empty_n: f64::NAN,
            t_min_tension_after_empty_s: f64::NAN,
        };
        assert_eq!(header_of(&en), ENVELOPE_COLUMNS);
    }
}
