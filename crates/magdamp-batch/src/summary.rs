//! `summary.json`: per grid point, the mean, standard deviation and 95 % confidence interval of
//! every metric over the point's seeds, and the best point for each metric. Computed in one pass
//! over the finished `runs.csv` (rows of a point are consecutive), so memory does not grow with
//! the sweep.

use crate::error::{io_error, Result};
use crate::manifest::Manifest;
use magdamp_core::analysis::stats::{mean_ci95, MeanCi};
use serde_json::{Map, Value as Json};
use std::io::Write;
use std::path::Path;

struct Point {
    point: u64,
    runs: u64,
    errors: u64,
    values: Vec<Vec<f64>>,
}

struct Best {
    point: u64,
    mean: f64,
    stats: MeanCi,
}

/// The axis values of `point`, as written in the sweep file.
fn point_values(m: &Manifest, point: u64) -> Map<String, Json> {
    let mut rest = point;
    let mut out: Vec<(String, Json)> = Vec::new();
    for a in m.axes.iter().rev() {
        let n = a.values.len() as u64;
        out.push((a.key.clone(), a.values[(rest % n) as usize].clone()));
        rest /= n;
    }
    out.into_iter().rev().collect()
}

/// Adds one point's line to `body` and updates the best points.
fn emit(
    manifest: &Manifest,
    p: Point,
    body: &mut Vec<u8>,
    best: &mut [Option<Best>],
    points: &mut u64,
) {
    let mut per_metric = Map::new();
    for (i, name) in manifest.metrics().iter().enumerate() {
        let s = mean_ci95(&p.values[i]);
        if let (Some(s), 0) = (&s, p.errors) {
            // The best point of a metric is the smallest in magnitude; of a reduction against
            // passive, the largest.
            let better = best[i].as_ref().is_none_or(|b| {
                if name.starts_with("reduction_pct.") {
                    s.mean > b.mean
                } else {
                    s.mean.abs() < b.mean.abs()
                }
            });
            if better {
                best[i] = Some(Best {
                    point: p.point,
                    mean: s.mean,
                    stats: *s,
                });
            }
        }
        per_metric.insert(name.clone(), serde_json::to_value(s).unwrap_or(Json::Null));
    }
    let entry = serde_json::json!({
        "point": p.point,
        "values": point_values(manifest, p.point),
        "runs": p.runs,
        "errors": p.errors,
        "metrics": per_metric,
    });
    if *points > 0 {
        body.extend_from_slice(b",\n");
    }
    body.extend_from_slice(b"    ");
    body.extend_from_slice(entry.to_string().as_bytes());
    *points += 1;
}

/// Writes `summary.json` from the finished `csv` of the sweep described by `manifest`.
pub fn write(csv_path: &Path, json_path: &Path, manifest: &Manifest) -> Result<()> {
    let metrics = manifest.metrics();
    let first_metric = manifest.columns.len() - 1 - metrics.len();
    let status_col = first_metric - 1;
    let mut reader = csv::Reader::from_path(csv_path).map_err(|e| io_error(csv_path, e))?;
    let mut body: Vec<u8> = Vec::new();
    let mut best: Vec<Option<Best>> = (0..metrics.len()).map(|_| None).collect();
    let (mut runs, mut errors, mut points) = (0u64, 0u64, 0u64);
    let mut current: Option<Point> = None;

    // Rows are written to `body` in chunks, so a large sweep streams to the file.
    let tmp = json_path.with_extension("json.partial");
    let file = std::fs::File::create(&tmp).map_err(|e| io_error(&tmp, e))?;
    let mut out = std::io::BufWriter::new(file);
    let result = (|| -> Result<()> {
        let head = serde_json::json!({
            "sweep": manifest.name,
            "base": manifest.base,
            "axes": manifest.axes.iter().map(|a| serde_json::json!({"key": a.key, "values": a.values})).collect::<Vec<_>>(),
            "seeds": manifest.seeds,
        });
        let head = serde_json::to_string_pretty(&head).map_err(|e| io_error(json_path, e))?;
        // Open the object, keep its first keys, then stream the points.
        out.write_all(head.trim_end_matches('}').trim_end().as_bytes())
            .and_then(|_| out.write_all(b",\n  \"per_point\": [\n"))
            .map_err(|e| io_error(&tmp, e))?;
        for (n, record) in reader.records().enumerate() {
            let record = record.map_err(|e| io_error(csv_path, e))?;
            let line = n + 2;
            let field = |i: usize| record.get(i).unwrap_or("");
            let point: u64 = field(1)
                .parse()
                .map_err(|_| io_error(csv_path, format!("line {line}: point \"{}\"", field(1))))?;
            if current.as_ref().is_some_and(|c| c.point != point) {
                if let Some(p) = current.take() {
                    emit(manifest, p, &mut body, &mut best, &mut points);
                }
            }
            let p = current.get_or_insert_with(|| Point {
                point,
                runs: 0,
                errors: 0,
                values: vec![Vec::new(); metrics.len()],
            });
            p.runs += 1;
            runs += 1;
            if field(status_col) != "ok" {
                p.errors += 1;
                errors += 1;
            } else {
                for (i, (name, values)) in metrics.iter().zip(&mut p.values).enumerate() {
                    let cell = field(first_metric + i);
                    if cell.is_empty() {
                        continue;
                    }
                    let v: f64 = cell.parse().map_err(|_| {
                        io_error(csv_path, format!("line {line}, column {name}: \"{cell}\""))
                    })?;
                    values.push(v);
                }
            }
            if body.len() > 1 << 16 {
                out.write_all(&body).map_err(|e| io_error(&tmp, e))?;
                body.clear();
            }
        }
        if let Some(p) = current.take() {
            emit(manifest, p, &mut body, &mut best, &mut points);
        }
        out.write_all(&body).map_err(|e| io_error(&tmp, e))?;
        let best: Map<String, Json> = metrics
            .iter()
            .zip(&best)
            .map(|(name, b)| {
                let v = match b {
                    None => Json::Null,
                    Some(b) => serde_json::json!({
                        "point": b.point,
                        "values": point_values(manifest, b.point),
                        "mean": b.stats.mean,
                        "std": b.stats.std,
                        "ci95_low": b.stats.ci95_low,
                        "ci95_high": b.stats.ci95_high,
                        "n": b.stats.n,
                    }),
                };
                (name.clone(), v)
            })
            .collect();
        let tail = serde_json::json!({
            "runs": runs,
            "errors": errors,
            "points": points,
            "best_rule": "per metric, the point with the smallest |mean| among points without errors (the metrics are less-is-better magnitudes); per reduction_pct.* column (against the passive twin), the largest mean",
            "best": best,
        });
        let tail = serde_json::to_string_pretty(&tail).map_err(|e| io_error(json_path, e))?;
        let tail = tail.trim_start_matches('{');
        out.write_all(b"\n  ],")
            .and_then(|_| out.write_all(tail.as_bytes()))
            .and_then(|_| out.write_all(b"\n"))
            .map_err(|e| io_error(&tmp, e))?;
        let file = out
            .into_inner()
            .map_err(|e| io_error(&tmp, e.into_error()))?;
        file.sync_all().map_err(|e| io_error(&tmp, e))?;
        std::fs::rename(&tmp, json_path).map_err(|e| io_error(json_path, e))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}
