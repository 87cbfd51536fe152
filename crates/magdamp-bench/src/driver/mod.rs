//! Driver backends: where the coil command goes.

pub mod aqmd;

pub use aqmd::AqmdDriver;

use crate::error::Result;

/// A coil driver on a link. Each call is one or more request/response round trips; the
/// actuator task calls it from its own thread, never from the sampling loop.
pub trait CoilDriver: Send {
    /// What it is, for messages and the summary.
    fn describe(&self) -> String;

    /// Connects and writes the start-up settings (coil off, mode, limits, the driver's own
    /// watchdog). Called once before the loop starts; an error here stops the run before it
    /// begins.
    fn start(&mut self) -> Result<()>;

    /// Sends a command in the driver's unit (V or A, already within the hard limits). Returns
    /// the coil current read back, A, when the driver reads it.
    fn send(&mut self, command: f64) -> Result<Option<f64>>;

    /// Coil off: sends zero.
    fn shutdown(&mut self) -> Result<()>;

    /// Reads the driver's state for `magdamp bench check` (commands nothing).
    fn check(&mut self) -> Result<Vec<(String, String)>> {
        Ok(vec![("driver".into(), self.describe())])
    }
}
