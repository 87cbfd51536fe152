//! # magdamp-batch
//!
//! Parameter sweeps and Monte Carlo studies over magdamp scenarios: a sweep file names a base
//! scenario and axes over any scenario key; every variant is built by changing those keys in the
//! base's TOML table and reading it with the scenario reader, so a variant is exactly the
//! scenario its own file would give, and runs metrics-only (no time series, constant memory per
//! run) on a rayon pool. Rows go to `runs.csv` in run order as they finish (resumable after a
//! kill), then to `runs.parquet`; `summary.json` gives per-point statistics over the seeds.
//! `--shard I/N` splits a sweep deterministically and [`merge`] joins the shards.
//!
//! ```
//! use magdamp_batch::{parse_spec, Plan};
//! let spec = parse_spec(
//!     "base = \"paper\"\nseeds = 3\n[set]\nsimulation.duration = \"0.5 s\"\n\
//!      [axes]\nmagnet.turns = [100, 400]\ncontroller.kp = { from = -1000, to = 0, points = 3 }\n",
//!     "example.toml",
//!     std::path::Path::new("."),
//! )
//! .unwrap();
//! let plan = Plan::new(spec).unwrap();
//! assert_eq!((plan.point_count(), plan.run_count()), (6, 18));
//! plan.validate().unwrap();
//! let id = plan.run_id(4); // point 1 (turns 100, kp -500), its second seed
//! assert_eq!((id.point, id.seed_index), (1, 1));
//! let r = magdamp_batch::run_one(&plan, id, &mut Default::default());
//! assert_eq!(r.seed, 2); // the preset's seed 1, plus 1
//! assert!(r.outcome.is_ok());
//! ```
#![warn(missing_docs)]

pub mod columns;
mod engine;
mod error;
mod manifest;
mod parquet_out;
mod plan;
mod spec;
mod store;
pub mod summary;

pub use engine::{execute, max_threads, pool, run_one, RunResult, ScenarioCache, THREADS_PER_CORE};
pub use error::{fault_of, Result, SweepError};
pub use manifest::{Manifest, ManifestAxis, ManifestShard};
pub use plan::{Plan, PointWarnings, RunId, Shard};
pub use spec::{parse as parse_spec, Axis, Base, ColumnKind, Sampling, Seeds, SweepSpec};
pub use store::{
    interrupt, merge, run_sweep, MergeReport, Progress, Report, SweepFiles, SweepOptions,
};

/// Reads a sweep file from disk.
pub fn load_spec(path: &std::path::Path) -> Result<SweepSpec> {
    let text = std::fs::read_to_string(path).map_err(|e| SweepError::Unreadable {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let dir = path.parent().unwrap_or(std::path::Path::new("."));
    parse_spec(&text, &path.display().to_string(), dir)
}
