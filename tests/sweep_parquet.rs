//! `results.parquet` (arrow's `ArrowWriter`) read back with the arrow reader: every cell
//! equals `results.csv`'s; empty cells (an ok row's `reason`, an invalid row's metrics) are
//! nulls; an array parameter is a list<double> column; the file is compressed.
//! Old code: `reason` was `''`, no compression, arrays stored as strings.

mod sweep_common;
use arrow_array::cast::AsArray;
use arrow_array::types::{Float64Type, Int64Type, UInt64Type};
use arrow_array::Array;
use arrow_schema::DataType;
use cablesweep::sweep::plan::columns::fmt_f64;
use cablesweep::sweep::store::parquet::parse_list;
use cablesweep::sweep::{run_sweep, SweepOptions};
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;
use sweep_common::*;

#[test]
fn parquet_cells_equal_the_csv_cells() {
    // Winds as vectors (a list column), one above the fake's 45 m/s failure threshold, and a
    // tension limit whose negative values make invalid rows.
    let text = sweep_text(
        "design = \"grid\"\nseed = 3",
        r#"
[[parameter]]
path = "environment.wind.vector_mps"
grid = [[20.0, 0.0, 20.0], [0, 0, 0], [50.0, 0.0, 0.0]]

[[parameter]]
path = "platform_c.tension_limit_n"
grid = [-1.0, 4.0, 40.0]
"#,
    );
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("d");
    run_sweep(&spec(&text), &FakeBackend::new(), &SweepOptions::new(&dir)).unwrap();

    let mut csv = csv::Reader::from_path(dir.join("results.csv")).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(String::from).collect();
    let rows: Vec<Vec<String>> = csv
        .records()
        .map(|r| r.unwrap().iter().map(String::from).collect())
        .collect();
    assert_eq!(rows.len(), 9);
    let status_col = header.iter().position(|h| h == "status").unwrap();
    for s in ["ok", "failed", "invalid"] {
        assert!(rows.iter().any(|r| r[status_col] == s), "no {s} row");
    }

    let file = std::fs::File::open(dir.join("results.parquet")).unwrap();
    let builder = ParquetRecordBatchReaderBuilder::try_new(file).unwrap();
    let meta = builder.metadata().clone();
    for rg in meta.row_groups() {
        for c in rg.columns() {
            assert_eq!(c.compression(), parquet::basic::Compression::SNAPPY);
        }
    }
    let batches: Vec<_> = builder.build().unwrap().map(|b| b.unwrap()).collect();
    let schema = batches[0].schema();
    let names: Vec<&str> = schema.fields().iter().map(|f| f.name().as_str()).collect();
    assert_eq!(names, header);
    assert!(matches!(
        schema
            .field_with_name("environment.wind.vector_mps")
            .unwrap()
            .data_type(),
        DataType::List(_)
    ));
    let mut r = 0;
    for b in &batches {
        for i in 0..b.num_rows() {
            for (c, col) in b.columns().iter().enumerate() {
                let cell = &rows[r][c];
                let what = format!("row {r} column {}", header[c]);
                if col.is_null(i) {
                    assert!(cell.is_empty(), "{what}: null in Parquet, `{cell}` in CSV");
                    continue;
                }
                assert!(!cell.is_empty(), "{what}: empty in CSV, a value in Parquet");
                // Every comparison is exact: both are the same f64 (shortest round trip).
                match col.data_type() {
                    DataType::UInt64 => {
                        assert_eq!(
                            col.as_primitive::<UInt64Type>().value(i).to_string(),
                            *cell,
                            "{what}"
                        )
                    }
                    DataType::Int64 => {
                        assert_eq!(
                            col.as_primitive::<Int64Type>().value(i).to_string(),
                            *cell,
                            "{what}"
                        )
                    }
                    DataType::Float64 => {
                        assert_eq!(
                            fmt_f64(col.as_primitive::<Float64Type>().value(i)),
                            *cell,
                            "{what}"
                        )
                    }
                    DataType::Boolean => {
                        assert_eq!(col.as_boolean().value(i).to_string(), *cell, "{what}")
                    }
                    DataType::Utf8 => assert_eq!(col.as_string::<i32>().value(i), cell, "{what}"),
                    DataType::List(_) => {
                        let v = col.as_list::<i32>().value(i);
                        let got: Vec<f64> = v.as_primitive::<Float64Type>().values().to_vec();
                        assert_eq!(Some(got), parse_list(cell), "{what}");
                    }
                    other => panic!("{what}: unexpected type {other}"),
                }
            }
            r += 1;
        }
    }
    assert_eq!(r, rows.len());
}
