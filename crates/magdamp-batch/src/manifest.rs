//! `sweep.json`: what a sweep directory holds, so that `--resume` can refuse a different sweep
//! and `sweep merge` can check that its shards belong together.

use crate::columns::{header, LEAD};
use crate::error::{io_error, Result, SweepError};
use crate::plan::{Plan, Shard};
use crate::spec::{ColumnKind, Seeds};
use serde::{Deserialize, Serialize};
use serde_json::Value as Json;
use std::path::Path;

/// One axis as the manifest records it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ManifestAxis {
    /// The scenario key.
    pub key: String,
    /// Its values as written (ranges expanded).
    pub values: Vec<Json>,
    /// Its column type.
    #[serde(with = "column_kind")]
    pub column: ColumnKind,
}

mod column_kind {
    use crate::spec::ColumnKind;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(k: &ColumnKind, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(match k {
            ColumnKind::Number => "number",
            ColumnKind::Boolean => "boolean",
            ColumnKind::Text => "text",
        })
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<ColumnKind, D::Error> {
        match String::deserialize(d)?.as_str() {
            "number" => Ok(ColumnKind::Number),
            "boolean" => Ok(ColumnKind::Boolean),
            "text" => Ok(ColumnKind::Text),
            other => Err(serde::de::Error::custom(format!(
                "unknown column kind {other}"
            ))),
        }
    }
}

/// The shard a directory holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct ManifestShard {
    /// 0-based index.
    pub index: u64,
    /// Number of shards.
    pub count: u64,
}

/// The contents of `sweep.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Layout version of the directory.
    pub format: u32,
    /// The magdamp version that ran it.
    pub magdamp: String,
    /// The sweep's name.
    pub name: String,
    /// The base scenario, as the sweep file names it.
    pub base: String,
    /// Fixed changes, `key = value`.
    pub set: Vec<(String, Json)>,
    /// The axes.
    pub axes: Vec<ManifestAxis>,
    /// `seeds = N` (a number) or the list.
    pub seeds: Json,
    /// Grid points of the full grid.
    pub grid_points: u64,
    /// Grid points that run (fewer with `samples`).
    pub points: u64,
    /// Runs of the whole sweep (all shards).
    pub runs: u64,
    /// `samples` and `sample_seed`, if sampled.
    pub samples: Option<(u64, u64)>,
    /// The columns of `runs.csv`.
    pub columns: Vec<String>,
    /// A hash of everything that decides the rows (base scenario, presets, sweep, version),
    /// shard excluded.
    pub fingerprint: String,
    /// The shard this directory holds; `null` for a whole sweep (or a merged one).
    pub shard: Option<ManifestShard>,
}

/// FNV-1a, 64 bit: a stable hash (the same on every machine and Rust version).
fn fnv1a(parts: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for part in parts {
        for b in part.iter().chain(&[0xff]) {
            h ^= u64::from(*b);
            h = h.wrapping_mul(0x0100_0000_01b3);
        }
    }
    h
}

fn json(v: &toml::Value) -> Json {
    serde_json::to_value(v).unwrap_or(Json::Null)
}

impl Manifest {
    /// The manifest of `plan`'s `shard`.
    pub fn new(plan: &Plan, shard: Shard) -> Manifest {
        let spec = &plan.spec;
        let mut m = Manifest {
            format: 1,
            magdamp: env!("CARGO_PKG_VERSION").to_string(),
            name: spec.name.clone(),
            base: spec.base.name.clone(),
            set: spec
                .set
                .iter()
                .map(|(k, v)| (k.join("."), json(v)))
                .collect(),
            axes: spec
                .axes
                .iter()
                .map(|a| ManifestAxis {
                    key: a.key.clone(),
                    values: a.values.iter().map(json).collect(),
                    column: a.column,
                })
                .collect(),
            seeds: match &spec.seeds {
                Seeds::Count(n) => Json::from(*n),
                Seeds::List(l) => Json::from(l.clone()),
            },
            grid_points: plan.grid_size,
            points: plan.point_count(),
            runs: plan.run_count(),
            samples: spec.samples.map(|s| (s.count, s.seed)),
            columns: header(spec),
            fingerprint: String::new(),
            shard: None,
        };
        let content = serde_json::to_vec(&m).unwrap_or_default();
        let base = toml::to_string(&spec.base.top).unwrap_or_default();
        let mut parts: Vec<&[u8]> = vec![&content, base.as_bytes()];
        for p in &magdamp_scenario::PRESETS {
            parts.push(p.toml.as_bytes());
        }
        m.fingerprint = format!("{:016x}", fnv1a(&parts));
        m.shard = (!shard.is_whole()).then_some(ManifestShard {
            index: shard.index,
            count: shard.count,
        });
        m
    }

    /// The shard this directory holds.
    pub fn shard(&self) -> Shard {
        match self.shard {
            Some(s) => Shard {
                index: s.index,
                count: s.count,
            },
            None => Shard::WHOLE,
        }
    }

    /// Runs this directory holds when complete.
    pub fn shard_runs(&self) -> u64 {
        self.shard().len(self.runs)
    }

    /// The metric columns.
    pub fn metrics(&self) -> &[String] {
        let start = LEAD.len() + self.axes.len() + 2;
        &self.columns[start..self.columns.len() - 1]
    }

    /// Reads `sweep.json`.
    pub fn read(path: &Path) -> Result<Manifest> {
        let text = std::fs::read_to_string(path).map_err(|e| io_error(path, e))?;
        let m: Manifest = serde_json::from_str(&text).map_err(|e| SweepError::Output {
            path: path.to_path_buf(),
            reason: format!("not a sweep manifest: {e}"),
        })?;
        let fixed = LEAD.len() + m.axes.len() + 3;
        if m.columns.len() < fixed {
            return Err(SweepError::Output {
                path: path.to_path_buf(),
                reason: "the column list is too short for its axes".into(),
            });
        }
        Ok(m)
    }

    /// Writes `sweep.json` (through a temporary file).
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut text = serde_json::to_string_pretty(self).map_err(|e| io_error(path, e))?;
        text.push('\n');
        crate::store::write_atomic(path, text.as_bytes())
    }
}
