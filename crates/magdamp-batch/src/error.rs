//! Errors of a sweep: a bad sweep file (named by file and key), an output directory that does
//! not fit the sweep, or a file that cannot be read or written.

use magdamp_scenario::{Classify, Fault, ScenarioError};
use std::path::PathBuf;
use thiserror::Error;

/// Why a sweep cannot be set up, resumed, merged or written.
#[derive(Debug, Error)]
pub enum SweepError {
    /// The sweep file is not valid TOML.
    #[error("{origin}: not valid TOML: {message}")]
    Toml {
        /// The sweep file.
        origin: String,
        /// The parser's message (with line and column).
        message: String,
    },
    /// A key of the sweep file is wrong.
    #[error("{origin}: {key}{line}: {reason}")]
    BadKey {
        /// The sweep file.
        origin: String,
        /// The key, dotted (`axes.magnet.turns`).
        key: String,
        /// ` (line N)` where known, else empty.
        line: String,
        /// What is wrong.
        reason: String,
    },
    /// A grid point whose scenario the scenario format rejects (an unknown key, a wrong unit…).
    #[error("{origin}: grid point {point} ({values})")]
    BadVariant {
        /// The sweep file.
        origin: String,
        /// Index of the grid point.
        point: u64,
        /// Its axis values, `key = value, …`.
        values: String,
        /// What the scenario reader said (it names the scenario key).
        #[source]
        source: Box<ScenarioError>,
    },
    /// The base scenario cannot be read.
    #[error("{origin}: base")]
    Base {
        /// The sweep file.
        origin: String,
        /// What went wrong.
        #[source]
        source: Box<ScenarioError>,
    },
    /// The output directory holds something that does not fit (another sweep, a damaged file).
    #[error("{path}: {reason}")]
    Output {
        /// The file or directory.
        path: PathBuf,
        /// What is wrong and what to do.
        reason: String,
    },
    /// An input file (the sweep file, its base scenario) that is missing or cannot be read as
    /// text: bad input.
    #[error("{path}: cannot be read: {message}")]
    Unreadable {
        /// The file.
        path: PathBuf,
        /// What the system said.
        message: String,
    },
    /// A file could not be read or written while the sweep ran.
    #[error("{path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the system said.
        message: String,
    },
    /// The sweep was asked to stop ([`crate::interrupt`]: Ctrl-C) after `done` of its `runs`;
    /// every row written is whole, so `--resume` continues it.
    #[error("interrupted after {done} of {runs} runs")]
    Interrupted {
        /// Runs in `runs.csv` when it stopped.
        done: u64,
        /// Runs of the shard.
        runs: u64,
    },
}

impl Classify for SweepError {
    /// Bad input: the sweep file, its base scenario, a grid point the scenario reader rejects,
    /// an output directory that holds another sweep (the command is refused before anything
    /// runs). A failed run: a file that cannot be read or written on the way.
    fn fault(&self) -> Fault {
        match self {
            SweepError::Io { .. } | SweepError::Interrupted { .. } => Fault::Failed,
            SweepError::Base { source, .. } | SweepError::BadVariant { source, .. } => {
                source.fault()
            }
            _ => Fault::BadInput,
        }
    }
}

impl SweepError {
    /// Whether the error is bad input (exit status 2), as [`Classify`] decides.
    pub fn is_bad_input(&self) -> bool {
        self.fault() == Fault::BadInput
    }
}

/// The fault of `err` if it is a sweep's error, the scenario reader's or the core's: the
/// classification every front end of a sweep uses.
pub fn fault_of(err: &(dyn std::error::Error + 'static)) -> Option<Fault> {
    err.downcast_ref::<SweepError>()
        .map(Classify::fault)
        .or_else(|| magdamp_scenario::fault::known(err))
}

pub(crate) fn io_error(path: &std::path::Path, e: impl std::fmt::Display) -> SweepError {
    SweepError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Result with a [`SweepError`].
pub type Result<T, E = SweepError> = std::result::Result<T, E>;
