//! Files: the recorded road read in, `timeseries.csv`, `summary.json` and `comparison.json`
//! written out (SCENARIO.md). Each output is written to a temporary name and renamed into place,
//! so a file that exists is complete.

use crate::error::{Result, ScenarioError};
use magdamp_core::{Comparison, Row, Summary};
use serde::Serialize;
use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

fn io_error(path: &Path, e: impl std::fmt::Display) -> ScenarioError {
    ScenarioError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Reads a recorded road: columns `time_column` (s) and `value_column` (m) of a CSV with a header.
pub fn read_record(
    path: &Path,
    time_column: &str,
    value_column: &str,
) -> Result<(Vec<f64>, Vec<f64>)> {
    let bad = |reason: String| ScenarioError::BadValue {
        key: "road.path".into(),
        reason,
    };
    let mut reader = csv::Reader::from_path(path)
        .map_err(|e| bad(format!("cannot read {}: {}", path.display(), e)))?;
    let headers = reader
        .headers()
        .map_err(|e| bad(format!("{}: {}", path.display(), e)))?
        .clone();
    let column = |name: &str, key: &str| {
        headers
            .iter()
            .position(|h| h.trim() == name)
            .ok_or_else(|| ScenarioError::BadValue {
                key: format!("road.{key}"),
                reason: format!(
                    "{} has no column \"{}\" (columns: {})",
                    path.display(),
                    name,
                    headers.iter().collect::<Vec<_>>().join(", ")
                ),
            })
    };
    let (ti, xi) = (
        column(time_column, "time_column")?,
        column(value_column, "displacement_column")?,
    );
    let (mut times, mut values) = (Vec::new(), Vec::new());
    for (n, record) in reader.records().enumerate() {
        let line = n + 2;
        let record = record.map_err(|e| bad(format!("{} line {line}: {e}", path.display())))?;
        let field = |i: usize, name: &str| -> Result<f64> {
            let text = record.get(i).unwrap_or("").trim();
            text.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    bad(format!(
                        "{} line {line}, column \"{name}\": \"{text}\" is not a finite number",
                        path.display()
                    ))
                })
        };
        times.push(field(ti, time_column)?);
        values.push(field(xi, value_column)?);
    }
    Ok((times, values))
}

/// The files `run` writes into a directory.
pub fn run_outputs(dir: &Path) -> [PathBuf; 2] {
    [dir.join("timeseries.csv"), dir.join("summary.json")]
}

/// Removes earlier results so that a failed run leaves none that look like its own.
pub fn clear(paths: &[PathBuf]) -> Result<()> {
    for p in paths {
        match fs::remove_file(p) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(io_error(p, e)),
        }
    }
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file renamed into place.
fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    if let Some(dir) = path.parent() {
        fs::create_dir_all(dir).map_err(|e| io_error(dir, e))?;
    }
    let tmp = path.with_extension("partial");
    let result = (|| {
        let file = fs::File::create(&tmp)?;
        let mut out = std::io::BufWriter::new(file);
        write(&mut out)?;
        out.into_inner().map_err(|e| e.into_error())?.sync_all()?;
        fs::rename(&tmp, path)
    })();
    result.map_err(|e| {
        let _ = fs::remove_file(&tmp);
        io_error(path, e)
    })
}

/// Writes `timeseries.csv`: the header of SCENARIO.md, then one row per output step (SI, shortest
/// round-trip decimal form of each value).
pub fn write_timeseries(path: &Path, rows: &[Row]) -> Result<()> {
    write_atomic(path, |out| {
        let mut w = csv::Writer::from_writer(out);
        w.write_record(Row::COLUMNS)?;
        for r in rows {
            w.write_record(r.values().iter().map(|v| v.to_string()))?;
        }
        w.flush()?;
        Ok(())
    })
}

/// Writes any serialisable value as pretty JSON.
pub fn write_json(path: &Path, value: &impl Serialize) -> Result<()> {
    write_atomic(path, |out| {
        serde_json::to_writer_pretty(&mut *out, value)?;
        out.write_all(b"\n")
    })
}

/// Writes `summary.json`.
pub fn write_summary(path: &Path, summary: &Summary) -> Result<()> {
    write_json(path, summary)
}

/// Writes `comparison.json`.
pub fn write_comparison(path: &Path, comparison: &Comparison) -> Result<()> {
    write_json(path, comparison)
}
