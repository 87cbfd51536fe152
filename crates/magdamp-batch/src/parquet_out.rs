//! `runs.parquet`: the rows of `runs.csv` as typed columns (written from the finished CSV, in row
//! groups of 65 536 rows, so memory stays bounded whatever the sweep's size).

use crate::error::{io_error, Result};
use crate::manifest::Manifest;
use crate::spec::ColumnKind;
use parquet::basic::{Compression, LogicalType, Repetition, Type as Physical};
use parquet::data_type::{BoolType, ByteArray, ByteArrayType, DoubleType, Int64Type};
use parquet::file::properties::WriterProperties;
use parquet::file::writer::SerializedFileWriter;
use parquet::schema::types::Type;
use std::path::Path;
use std::sync::Arc;

const ROW_GROUP: usize = 65_536;

#[derive(Clone, Copy, PartialEq)]
enum Kind {
    Index,
    Number,
    Boolean,
    Text,
    Metric,
    Error,
}

enum Data {
    Int(Vec<i64>),
    Double(Vec<f64>, Vec<i16>),
    Bool(Vec<bool>),
    /// Values, definition levels, whether the column is optional.
    Bytes(Vec<ByteArray>, Vec<i16>, bool),
}

fn kinds(m: &Manifest) -> Vec<Kind> {
    let mut k = vec![Kind::Index, Kind::Index];
    k.extend(m.axes.iter().map(|a| match a.column {
        ColumnKind::Number => Kind::Number,
        ColumnKind::Boolean => Kind::Boolean,
        ColumnKind::Text => Kind::Text,
    }));
    k.push(Kind::Index); // seed
    k.push(Kind::Text); // status
    k.extend(std::iter::repeat_n(Kind::Metric, m.metrics().len()));
    k.push(Kind::Error);
    k
}

fn schema(m: &Manifest, kinds: &[Kind]) -> parquet::errors::Result<Type> {
    let fields = m
        .columns
        .iter()
        .zip(kinds)
        .map(|(name, kind)| {
            let t = match kind {
                Kind::Index => Type::primitive_type_builder(name, Physical::INT64)
                    .with_repetition(Repetition::REQUIRED)
                    .with_logical_type(Some(LogicalType::integer(64, false))),
                Kind::Number => Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::REQUIRED),
                Kind::Boolean => Type::primitive_type_builder(name, Physical::BOOLEAN)
                    .with_repetition(Repetition::REQUIRED),
                Kind::Text => Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_repetition(Repetition::REQUIRED)
                    .with_logical_type(Some(LogicalType::String)),
                Kind::Metric => Type::primitive_type_builder(name, Physical::DOUBLE)
                    .with_repetition(Repetition::OPTIONAL),
                Kind::Error => Type::primitive_type_builder(name, Physical::BYTE_ARRAY)
                    .with_repetition(Repetition::OPTIONAL)
                    .with_logical_type(Some(LogicalType::String)),
            };
            t.build().map(Arc::new)
        })
        .collect::<parquet::errors::Result<Vec<_>>>()?;
    Type::group_type_builder("runs").with_fields(fields).build()
}

fn empty(kinds: &[Kind]) -> Vec<Data> {
    kinds
        .iter()
        .map(|k| match k {
            Kind::Index => Data::Int(Vec::new()),
            Kind::Number | Kind::Metric => Data::Double(Vec::new(), Vec::new()),
            Kind::Boolean => Data::Bool(Vec::new()),
            Kind::Text => Data::Bytes(Vec::new(), Vec::new(), false),
            Kind::Error => Data::Bytes(Vec::new(), Vec::new(), true),
        })
        .collect()
}

fn push(data: &mut Data, cell: &str) -> std::result::Result<(), String> {
    match data {
        Data::Int(v) => v.push(
            cell.parse::<u64>()
                .map_err(|_| format!("\"{cell}\" is not a whole number"))? as i64,
        ),
        Data::Double(v, def) => {
            if cell.is_empty() {
                def.push(0);
            } else {
                v.push(
                    cell.parse::<f64>()
                        .map_err(|_| format!("\"{cell}\" is not a number"))?,
                );
                def.push(1);
            }
        }
        Data::Bool(v) => v.push(cell == "true"),
        Data::Bytes(v, def, optional) => {
            if *optional {
                def.push(i16::from(!cell.is_empty()));
            }
            if !*optional || !cell.is_empty() {
                v.push(ByteArray::from(cell));
            }
        }
    }
    Ok(())
}

fn flush<W: std::io::Write + Send>(
    writer: &mut SerializedFileWriter<W>,
    columns: &mut [Data],
    kinds: &[Kind],
) -> parquet::errors::Result<()> {
    let mut group = writer.next_row_group()?;
    for (data, kind) in columns.iter_mut().zip(kinds) {
        let Some(mut col) = group.next_column()? else {
            break;
        };
        let optional = matches!(kind, Kind::Metric | Kind::Error);
        match data {
            Data::Int(v) => {
                col.typed::<Int64Type>().write_batch(v, None, None)?;
                v.clear();
            }
            Data::Double(v, def) => {
                let levels = optional.then_some(def.as_slice());
                col.typed::<DoubleType>().write_batch(v, levels, None)?;
                v.clear();
                def.clear();
            }
            Data::Bool(v) => {
                col.typed::<BoolType>().write_batch(v, None, None)?;
                v.clear();
            }
            Data::Bytes(v, def, _) => {
                let levels = optional.then_some(def.as_slice());
                col.typed::<ByteArrayType>().write_batch(v, levels, None)?;
                v.clear();
                def.clear();
            }
        }
        col.close()?;
    }
    group.close()?;
    Ok(())
}

/// Writes `parquet` from the finished `csv` of the sweep described by `manifest`.
pub fn write(csv_path: &Path, parquet_path: &Path, manifest: &Manifest) -> Result<()> {
    let kinds = kinds(manifest);
    let schema = Arc::new(schema(manifest, &kinds).map_err(|e| io_error(parquet_path, e))?);
    let props = Arc::new(
        WriterProperties::builder()
            .set_compression(Compression::SNAPPY)
            .set_created_by(format!("magdamp {}", env!("CARGO_PKG_VERSION")))
            .build(),
    );
    let tmp = parquet_path.with_extension("parquet.partial");
    let result = (|| -> Result<()> {
        let file = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
        let mut writer = SerializedFileWriter::new(std::io::BufWriter::new(&file), schema, props)
            .map_err(|e| io_error(&tmp, e))?;
        let mut reader = csv::Reader::from_path(csv_path).map_err(|e| io_error(csv_path, e))?;
        let mut columns = empty(&kinds);
        let mut rows = 0usize;
        for (n, record) in reader.records().enumerate() {
            let record = record.map_err(|e| io_error(csv_path, e))?;
            if record.len() != kinds.len() {
                return Err(io_error(
                    csv_path,
                    format!(
                        "line {}: {} fields, expected {}",
                        n + 2,
                        record.len(),
                        kinds.len()
                    ),
                ));
            }
            for (i, cell) in record.iter().enumerate() {
                push(&mut columns[i], cell).map_err(|e| {
                    io_error(
                        csv_path,
                        format!("line {}, column {}: {e}", n + 2, manifest.columns[i]),
                    )
                })?;
            }
            rows += 1;
            if rows == ROW_GROUP {
                flush(&mut writer, &mut columns, &kinds).map_err(|e| io_error(&tmp, e))?;
                rows = 0;
            }
        }
        if rows > 0 {
            flush(&mut writer, &mut columns, &kinds).map_err(|e| io_error(&tmp, e))?;
        }
        writer.close().map_err(|e| io_error(&tmp, e))?;
        file.sync_all().map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, parquet_path).map_err(|e| io_error(parquet_path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
