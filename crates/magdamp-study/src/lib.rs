//! # magdamp-study
//!
//! Studies over many runs, shared by every front end (the `magdamp` CLI, the Python package, the
//! paper report): one scenario over many road seeds ([`ensemble`]), a scenario against its
//! passive twin over seeds with confidence intervals ([`compare`]), tuning a controller's gains
//! ([`tune`]), the controller comparison ([`controllers`]), the linearised plant ([`linear`]) and design
//! synthesis ([`design`]).
//! No printing and no files: results are values; progress goes to a [`Progress`] the caller
//! gives (or an argmin observer, for searches).
//!
//! ```no_run
//! use magdamp_study::{compare, ensemble};
//! let scenario = magdamp_scenario::load("paper").unwrap();
//! let seeds = ensemble::consecutive(1, 8);
//! let c = compare::compare_over_seeds(&scenario, &seeds, &|| {}).unwrap();
//! let d = c.get(magdamp_study::Metric::BodyDispRms).unwrap();
//! println!("{:.2} % ± CI [{:.2}, {:.2}]", d.reduction_stats.mean,
//!          d.reduction_stats.ci95_low, d.reduction_stats.ci95_high);
//! ```
#![warn(missing_docs)]

pub mod compare;
pub mod controllers;
pub mod design;
pub mod ensemble;
mod error;
pub mod linear;
pub mod linear_loop;
pub mod metric;
pub mod psd;
pub mod tune;

pub use error::{chain, Result, StudyError};
pub use metric::Metric;

/// Where a long study reports how far it is. Every method has a no-op default; `()` reports
/// nothing.
pub trait Progress: Sync {
    /// A stage of `total` steps starts.
    fn start(&self, _stage: &str, _total: u64) {}
    /// `n` more steps are done.
    fn inc(&self, _n: u64) {}
    /// What is being done now.
    fn message(&self, _message: &str) {}
    /// The stage is over.
    fn finish(&self) {}
}

impl Progress for () {}
