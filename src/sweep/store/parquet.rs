//! `results.csv` → `results.parquet` by arrow's `ArrowWriter`: snappy-compressed, one
//! nullable column per results column (an empty cell is a null, `reason` included), array
//! parameters (`environment.wind.vector_mps`) as list<double> columns. Streamed in row groups
//! of 8192 rows, so memory does not grow with the sample count; written to a temporary
//! file and renamed into place.

use super::results::TempFile;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::{ColKind, Columns};
use arrow_array::builder::{
    BooleanBuilder, Float64Builder, Int64Builder, ListBuilder, StringBuilder, UInt64Builder,
};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema};
use parquet::arrow::ArrowWriter;
use parquet::basic::Compression;
use parquet::file::properties::WriterProperties;
use std::path::Path;
use std::sync::Arc;

const ROW_GROUP: usize = 8192;

/// The arrow type of a results column.
pub fn data_type(kind: ColKind) -> DataType {
    match kind {
        ColKind::U64 => DataType::UInt64,
        ColKind::I64 => DataType::Int64,
        ColKind::F64 => DataType::Float64,
        ColKind::Bool => DataType::Boolean,
        ColKind::Str => DataType::Utf8,
        ColKind::ListF64 => DataType::List(Arc::new(Field::new("item", DataType::Float64, true))),
    }
}

/// Parses the CSV form of an array parameter (`[20.0, 0.0, 20.0]`, TOML) into numbers.
pub fn parse_list(s: &str) -> Option<Vec<f64>> {
    let t: toml::Table = toml::from_str(&format!("v = {s}")).ok()?;
    t.get("v")?
        .as_array()?
        .iter()
        .map(|x| x.as_float().or(x.as_integer().map(|i| i as f64)))
        .collect()
}

enum Builder {
    U(UInt64Builder),
    I(Int64Builder),
    F(Float64Builder),
    B(BooleanBuilder),
    S(StringBuilder),
    L(ListBuilder<Float64Builder>),
}

impl Builder {
    fn new(kind: ColKind) -> Builder {
        match kind {
            ColKind::U64 => Builder::U(UInt64Builder::new()),
            ColKind::I64 => Builder::I(Int64Builder::new()),
            ColKind::F64 => Builder::F(Float64Builder::new()),
            ColKind::Bool => Builder::B(BooleanBuilder::new()),
            ColKind::Str => Builder::S(StringBuilder::new()),
            ColKind::ListF64 => Builder::L(ListBuilder::new(Float64Builder::new())),
        }
    }

    /// Appends one CSV cell (empty: null); false if it does not parse.
    fn push(&mut self, s: &str) -> bool {
        if s.is_empty() {
            match self {
                Builder::U(b) => b.append_null(),
                Builder::I(b) => b.append_null(),
                Builder::F(b) => b.append_null(),
                Builder::B(b) => b.append_null(),
                Builder::S(b) => b.append_null(),
                Builder::L(b) => b.append_null(),
            }
            return true;
        }
        match self {
            Builder::U(b) => s.parse().map(|x| b.append_value(x)).is_ok(),
            Builder::I(b) => s.parse().map(|x| b.append_value(x)).is_ok(),
            Builder::F(b) => s.parse().map(|x| b.append_value(x)).is_ok(),
            Builder::B(b) => s.parse().map(|x| b.append_value(x)).is_ok(),
            Builder::S(b) => {
                b.append_value(s);
                true
            }
            Builder::L(b) => match parse_list(s) {
                Some(v) => {
                    b.values().append_slice(&v);
                    b.append(true);
                    true
                }
                None => false,
            },
        }
    }

    fn finish(&mut self) -> ArrayRef {
        match self {
            Builder::U(b) => Arc::new(b.finish()),
            Builder::I(b) => Arc::new(b.finish()),
            Builder::F(b) => Arc::new(b.finish()),
            Builder::B(b) => Arc::new(b.finish()),
            Builder::S(b) => Arc::new(b.finish()),
            Builder::L(b) => Arc::new(b.finish()),
        }
    }
}

/// Converts a complete `results.csv` to `results.parquet`.
pub fn csv_to_parquet(
    csv_path: &Path,
    parquet_path: &Path,
    columns: &Columns,
) -> Result<(), SweepError> {
    let pq = |e: parquet::errors::ParquetError| {
        SweepError::other(format!("{}: {e}", parquet_path.display()))
    };
    let schema = Arc::new(Schema::new(
        columns
            .names
            .iter()
            .zip(&columns.kinds)
            .map(|(n, k)| Field::new(n, data_type(*k), true))
            .collect::<Vec<_>>(),
    ));
    let tmp = TempFile::new(parquet_path.with_extension("parquet.tmp"));
    let file = std::fs::File::create(tmp.path()).map_err(io_err(tmp.path()))?;
    let props = WriterProperties::builder()
        .set_created_by("cablesweep".into())
        .set_compression(Compression::SNAPPY)
        .set_max_row_group_row_count(Some(ROW_GROUP))
        .build();
    let mut writer = ArrowWriter::try_new(file, schema.clone(), Some(props)).map_err(pq)?;
    let mut reader = csv::Reader::from_path(csv_path)
        .map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
    let mut records = reader.records();
    loop {
        let mut builders: Vec<Builder> = columns.kinds.iter().map(|k| Builder::new(*k)).collect();
        let mut rows = 0;
        for rec in records.by_ref().take(ROW_GROUP) {
            let rec = rec.map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
            for (i, (b, cell)) in builders.iter_mut().zip(rec.iter()).enumerate() {
                if !b.push(cell) {
                    return Err(SweepError::other(format!(
                        "{}: column {}: cannot parse `{cell}`",
                        csv_path.display(),
                        columns.names[i]
                    )));
                }
            }
            rows += 1;
        }
        if rows == 0 {
            break;
        }
        let arrays: Vec<ArrayRef> = builders.iter_mut().map(Builder::finish).collect();
        let batch = RecordBatch::try_new(schema.clone(), arrays)
            .map_err(|e| SweepError::other(format!("{}: {e}", parquet_path.display())))?;
        writer.write(&batch).map_err(pq)?;
    }
    writer.close().map_err(pq)?;
    tmp.commit(parquet_path)
}
