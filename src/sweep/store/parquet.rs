//! `results.csv` → `results.parquet` by parquet's own column writer (no arrow: the arrow
//! crates were a third of the cold build's CPU time): snappy-compressed, one nullable
//! column per results column (an empty cell is a null, `reason` included), array parameters
//! (`environment.wind.vector_mps`) as list<double> columns in the standard three-level
//! layout. The schema is the one arrow's `ArrowWriter` wrote before (same root name, field
//! names, physical and logical types), so pandas/pyarrow read the same column names, types
//! and values. Streamed in row groups of 8192 rows, so memory does not grow with the sample
//! count; written to a temporary file and renamed into place.

use super::results::TempFile;
use crate::sweep::error::{io_err, SweepError};
use crate::sweep::plan::columns::{ColKind, Columns};
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::errors::ParquetError;
use parquet::file::properties::WriterProperties;
use parquet::file::writer::{SerializedColumnWriter, SerializedFileWriter};
use parquet::schema::types::Type;
use std::path::Path;
use std::sync::Arc;

const ROW_GROUP: usize = 8192;

/// The root (message) name, as arrow's writer named it.
const ROOT: &str = "arrow_schema";
/// A list column's repeated group and its element, as arrow's writer named them:
/// `optional group NAME (LIST) { repeated group list { optional double item; } }`.
const LIST_GROUP: &str = "list";
const LIST_ITEM: &str = "item";

/// Definition levels of a list column: null list, empty list, (null element,) element.
const LIST_NULL: i16 = 0;
const LIST_EMPTY: i16 = 1;
const LIST_ELEMENT: i16 = 3;
/// Repetition levels: a new row's first element, a further element of the same list.
const REP_NEW_ROW: i16 = 0;
const REP_SAME_LIST: i16 = 1;

/// The Parquet type of a results column: nullable, with arrow's physical and logical types
/// (u64 as INT64 with an unsigned 64-bit logical type, strings as UTF-8 byte arrays).
pub fn column_type(name: &str, kind: ColKind) -> Result<Type, ParquetError> {
    let primitive = |name: &str, physical, logical| {
        Type::primitive_type_builder(name, physical)
            .with_repetition(Repetition::OPTIONAL)
            .with_logical_type(logical)
            .build()
    };
    match kind {
        ColKind::U64 => primitive(name, Physical::INT64, Some(LogicalType::integer(64, false))),
        ColKind::I64 => primitive(name, Physical::INT64, None),
        ColKind::F64 => primitive(name, Physical::DOUBLE, None),
        ColKind::Bool => primitive(name, Physical::BOOLEAN, None),
        ColKind::Str => primitive(name, Physical::BYTE_ARRAY, Some(LogicalType::String)),
        ColKind::ListF64 => {
            let item = primitive(LIST_ITEM, Physical::DOUBLE, None)?;
            let list = Type::group_type_builder(LIST_GROUP)
                .with_repetition(Repetition::REPEATED)
                .with_fields(vec![Arc::new(item)])
                .build()?;
            Type::group_type_builder(name)
                .with_repetition(Repetition::OPTIONAL)
                .with_logical_type(Some(LogicalType::List))
                .with_fields(vec![Arc::new(list)])
                .build()
        }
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

/// One column of a row group: the non-null values and the definition levels (and, for a
/// list, the repetition levels) that place them.
enum Chunk {
    /// U64 (stored as its two's-complement i64, as the unsigned logical type says) and I64.
    Int(Vec<i64>, Vec<i16>),
    F64(Vec<f64>, Vec<i16>),
    Bool(Vec<bool>, Vec<i16>),
    Str(Vec<ByteArray>, Vec<i16>),
    List {
        values: Vec<f64>,
        def: Vec<i16>,
        rep: Vec<i16>,
    },
}

impl Chunk {
    fn new(kind: ColKind) -> Chunk {
        match kind {
            ColKind::U64 | ColKind::I64 => Chunk::Int(Vec::new(), Vec::new()),
            ColKind::F64 => Chunk::F64(Vec::new(), Vec::new()),
            ColKind::Bool => Chunk::Bool(Vec::new(), Vec::new()),
            ColKind::Str => Chunk::Str(Vec::new(), Vec::new()),
            ColKind::ListF64 => Chunk::List {
                values: Vec::new(),
                def: Vec::new(),
                rep: Vec::new(),
            },
        }
    }

    /// Appends one CSV cell (empty: null); false if it does not parse.
    fn push(&mut self, kind: ColKind, s: &str) -> bool {
        fn put<T>(values: &mut Vec<T>, def: &mut Vec<i16>, v: Option<T>) -> bool {
            match v {
                Some(v) => {
                    values.push(v);
                    def.push(1);
                    true
                }
                None => false,
            }
        }
        if s.is_empty() {
            match self {
                Chunk::Int(_, d) | Chunk::F64(_, d) | Chunk::Bool(_, d) | Chunk::Str(_, d) => {
                    d.push(0)
                }
                Chunk::List { def, rep, .. } => {
                    def.push(LIST_NULL);
                    rep.push(REP_NEW_ROW);
                }
            }
            return true;
        }
        match self {
            Chunk::Int(v, d) if kind == ColKind::U64 => {
                put(v, d, s.parse::<u64>().ok().map(|x| x as i64))
            }
            Chunk::Int(v, d) => put(v, d, s.parse().ok()),
            Chunk::F64(v, d) => put(v, d, s.parse().ok()),
            Chunk::Bool(v, d) => put(v, d, s.parse().ok()),
            Chunk::Str(v, d) => put(v, d, Some(ByteArray::from(s))),
            Chunk::List { values, def, rep } => match parse_list(s) {
                Some(list) if list.is_empty() => {
                    def.push(LIST_EMPTY);
                    rep.push(REP_NEW_ROW);
                    true
                }
                Some(list) => {
                    for (i, x) in list.into_iter().enumerate() {
                        values.push(x);
                        def.push(LIST_ELEMENT);
                        rep.push(if i == 0 { REP_NEW_ROW } else { REP_SAME_LIST });
                    }
                    true
                }
                None => false,
            },
        }
    }

    fn write(&self, col: &mut SerializedColumnWriter<'_>) -> Result<(), ParquetError> {
        match self {
            Chunk::Int(v, d) => col.typed::<Int64Type>().write_batch(v, Some(d), None),
            Chunk::F64(v, d) => col.typed::<DoubleType>().write_batch(v, Some(d), None),
            Chunk::Bool(v, d) => col.typed::<BoolType>().write_batch(v, Some(d), None),
            Chunk::Str(v, d) => col.typed::<ByteArrayType>().write_batch(v, Some(d), None),
            Chunk::List { values, def, rep } => {
                col.typed::<DoubleType>()
                    .write_batch(values, Some(def), Some(rep))
            }
        }
        .map(|_| ())
    }
}

/// Converts a complete `results.csv` to `results.parquet`.
pub fn csv_to_parquet(
    csv_path: &Path,
    parquet_path: &Path,
    columns: &Columns,
) -> Result<(), SweepError> {
    let pq = |e: ParquetError| SweepError::other(format!("{}: {e}", parquet_path.display()));
    let fields = columns
        .names
        .iter()
        .zip(&columns.kinds)
        .map(|(n, k)| column_type(n, *k).map(Arc::new))
        .collect::<Result<Vec<_>, _>>()
        .map_err(pq)?;
    let schema = Arc::new(
        Type::group_type_builder(ROOT)
            .with_fields(fields)
            .build()
            .map_err(pq)?,
    );
    let tmp = TempFile::new(parquet_path.with_extension("parquet.tmp"));
    let file = std::fs::File::create(tmp.path()).map_err(io_err(tmp.path()))?;
    let props = Arc::new(
        WriterProperties::builder()
            .set_created_by("cablesweep".into())
            .set_compression(Compression::SNAPPY)
            .set_max_row_group_row_count(Some(ROW_GROUP))
            .build(),
    );
    let mut writer = SerializedFileWriter::new(file, schema, props).map_err(pq)?;
    let mut reader = csv::Reader::from_path(csv_path)
        .map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
    let mut records = reader.records();
    loop {
        let mut chunks: Vec<Chunk> = columns.kinds.iter().map(|k| Chunk::new(*k)).collect();
        let mut rows = 0;
        for rec in records.by_ref().take(ROW_GROUP) {
            let rec = rec.map_err(|e| SweepError::other(format!("{}: {e}", csv_path.display())))?;
            for (i, ((chunk, kind), cell)) in chunks
                .iter_mut()
                .zip(&columns.kinds)
                .zip(rec.iter())
                .enumerate()
            {
                if !chunk.push(*kind, cell) {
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
        let mut rg = writer.next_row_group().map_err(pq)?;
        for chunk in &chunks {
            let mut col = rg.next_column().map_err(pq)?.ok_or_else(|| {
                SweepError::other("results.parquet: fewer columns than the schema")
            })?;
            chunk.write(&mut col).map_err(pq)?;
            col.close().map_err(pq)?;
        }
        rg.close().map_err(pq)?;
    }
    writer.close().map_err(pq)?;
    tmp.commit(parquet_path)
}

#[cfg(test)]
mod tests {
    use super::*;
    use parquet::file::reader::{FileReader, SerializedFileReader};
    use parquet::record::Field;

    /// Every column kind, with nulls, an empty list and a u64 above i64::MAX (stored as its
    /// two's complement, read back through the unsigned logical type), read back by
    /// parquet's row reader (an independent path from the column writer's levels).
    #[test]
    fn every_kind_of_cell_reads_back() {
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("results.csv");
        std::fs::write(
            &csv,
            "u,i,f,b,s,l\n\
             18446744073709551615,-3,0.1,true,a \"q\",\"[1.0, 2.5]\"\n\
             ,,,,,\n\
             0,7,-1e300,false,,[]\n",
        )
        .unwrap();
        let kinds = vec![
            ColKind::U64,
            ColKind::I64,
            ColKind::F64,
            ColKind::Bool,
            ColKind::Str,
            ColKind::ListF64,
        ];
        let columns = Columns {
            names: ["u", "i", "f", "b", "s", "l"].map(String::from).to_vec(),
            kinds,
            first_metric: 6,
            weibull: false,
            analytic: false,
        };
        let out = tmp.path().join("results.parquet");
        csv_to_parquet(&csv, &out, &columns).unwrap();
        let reader = SerializedFileReader::try_from(out.as_path()).unwrap();
        let rows: Vec<Vec<Field>> = reader
            .get_row_iter(None)
            .unwrap()
            .map(|r| {
                r.unwrap()
                    .get_column_iter()
                    .map(|(_, f)| f.clone())
                    .collect()
            })
            .collect();
        let list = |v: &[f64]| {
            format!(
                "{:?}",
                v.iter().map(|x| Field::Double(*x)).collect::<Vec<_>>()
            )
        };
        let show = |f: &Field| match f {
            Field::ListInternal(l) => format!("{:?}", l.elements()),
            other => format!("{other:?}"),
        };
        let got: Vec<Vec<String>> = rows.iter().map(|r| r.iter().map(show).collect()).collect();
        assert_eq!(
            got,
            vec![
                vec![
                    format!("{:?}", Field::ULong(u64::MAX)),
                    format!("{:?}", Field::Long(-3)),
                    format!("{:?}", Field::Double(0.1)),
                    format!("{:?}", Field::Bool(true)),
                    format!("{:?}", Field::Str("a \"q\"".into())),
                    list(&[1.0, 2.5]),
                ],
                vec![format!("{:?}", Field::Null); 6],
                vec![
                    format!("{:?}", Field::ULong(0)),
                    format!("{:?}", Field::Long(7)),
                    format!("{:?}", Field::Double(-1e300)),
                    format!("{:?}", Field::Bool(false)),
                    format!("{:?}", Field::Null),
                    list(&[]),
                ],
            ]
        );
    }

    #[test]
    fn an_unparsable_cell_names_its_column() {
        let tmp = tempfile::tempdir().unwrap();
        let csv = tmp.path().join("results.csv");
        std::fs::write(&csv, "n\nx\n").unwrap();
        let columns = Columns {
            names: vec!["n".into()],
            kinds: vec![ColKind::U64],
            first_metric: 1,
            weibull: false,
            analytic: false,
        };
        let out = tmp.path().join("results.parquet");
        let err = csv_to_parquet(&csv, &out, &columns)
            .unwrap_err()
            .to_string();
        assert!(err.contains("column n: cannot parse `x`"), "{err}");
        assert!(!out.exists() && !out.with_extension("parquet.tmp").exists());
    }
}
