//! `results.parquet` read back with parquet's row reader: every cell of every column equals
//! `results.csv`'s; empty cells (an ok row's `reason`, an invalid row's metrics) are nulls;
//! an array parameter is a list<double> column; the file is compressed; the schema is the
//! one arrow's `ArrowWriter` wrote before the writer lost arrow (root `arrow_schema`,
//! nullable columns, u64 as INT64 with an unsigned logical type, strings as UTF-8, lists in
//! the three-level `list`/`item` layout), so pandas/pyarrow see the same names and types.
//! Old code: `reason` was `''`, no compression, arrays stored as strings.

mod sweep_common;
use cablesweep::sweep::plan::columns::fmt_f64;
use cablesweep::sweep::store::parquet::parse_list;
use cablesweep::sweep::{run_sweep, SweepOptions};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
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

    let reader = SerializedFileReader::try_from(dir.join("results.parquet").as_path()).unwrap();
    let meta = reader.metadata();
    for rg in meta.row_groups() {
        for c in rg.columns() {
            assert_eq!(c.compression(), Compression::SNAPPY);
        }
    }

    // The schema, column by column, as arrow's writer laid it out.
    let root = meta.file_metadata().schema();
    assert_eq!(root.name(), "arrow_schema");
    let fields = root.get_fields();
    let names: Vec<&str> = fields.iter().map(|f| f.name()).collect();
    assert_eq!(names, header);
    for f in fields {
        let info = f.get_basic_info();
        assert_eq!(info.repetition(), Repetition::OPTIONAL, "{}", f.name());
        if f.name() == "environment.wind.vector_mps" {
            assert!(f.is_group());
            assert_eq!(info.logical_type_ref(), Some(&LogicalType::List));
            let list = &f.get_fields()[0];
            assert_eq!(list.name(), "list");
            assert_eq!(list.get_basic_info().repetition(), Repetition::REPEATED);
            let item = &list.get_fields()[0];
            assert_eq!(item.name(), "item");
            assert_eq!(item.get_basic_info().repetition(), Repetition::OPTIONAL);
            assert_eq!(item.get_physical_type(), Physical::DOUBLE);
            continue;
        }
        assert!(f.is_primitive(), "{}", f.name());
        let expected = match f.name() {
            "sample" | "seed" | "steps" => (Physical::INT64, Some(LogicalType::integer(64, false))),
            "status" | "reason" => (Physical::BYTE_ARRAY, Some(LogicalType::String)),
            "container_emptied" => (Physical::BOOLEAN, None),
            "platform_c.tension_limit_n" | "max_tension_n" => (Physical::DOUBLE, None),
            _ => continue,
        };
        assert_eq!(
            (f.get_physical_type(), info.logical_type_ref().cloned()),
            expected,
            "{}",
            f.name()
        );
    }

    // Every cell; the comparisons are exact: both are the same f64 (shortest round trip).
    let mut r = 0;
    let mut seen = [false; 6]; // ULong, Double, Bool, Str, list, null
    for row in reader.get_row_iter(None).unwrap() {
        let row = row.unwrap();
        for (c, (name, field)) in row.get_column_iter().enumerate() {
            assert_eq!(name, &header[c]);
            let cell = &rows[r][c];
            let what = format!("row {r} column {}", header[c]);
            let got = match field {
                Field::Null => {
                    seen[5] = true;
                    assert!(cell.is_empty(), "{what}: null in Parquet, `{cell}` in CSV");
                    continue;
                }
                Field::ULong(x) => {
                    seen[0] = true;
                    x.to_string()
                }
                Field::Long(x) => x.to_string(),
                Field::Double(x) => {
                    seen[1] = true;
                    fmt_f64(*x)
                }
                Field::Bool(x) => {
                    seen[2] = true;
                    x.to_string()
                }
                Field::Str(x) => {
                    seen[3] = true;
                    x.clone()
                }
                Field::ListInternal(list) => {
                    seen[4] = true;
                    let got: Vec<f64> = list
                        .elements()
                        .iter()
                        .map(|e| match e {
                            Field::Double(x) => *x,
                            other => panic!("{what}: list element {other:?}"),
                        })
                        .collect();
                    assert_eq!(Some(got), parse_list(cell), "{what}");
                    continue;
                }
                other => panic!("{what}: unexpected field {other:?}"),
            };
            assert!(!cell.is_empty(), "{what}: empty in CSV, a value in Parquet");
            assert_eq!(&got, cell, "{what}");
        }
        r += 1;
    }
    assert_eq!(r, rows.len());
    assert_eq!(seen, [true; 6], "every kind of cell was read back");
}
