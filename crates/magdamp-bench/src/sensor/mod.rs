//! Sensor backends: where the loop's samples come from.

mod modbus;
mod replay;
pub mod uldaq;
mod virtual_rig;

pub use modbus::ModbusSensor;
pub use replay::ReplaySensor;
pub use uldaq::UldaqSensor;
pub use virtual_rig::{VirtualDriver, VirtualRig};

use crate::error::Result;
use magdamp_core::Row;
use std::time::Instant;

/// One reading of the laser channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Reading {
    /// Output voltage of the laser, V.
    pub volts: f64,
    /// What the virtual rig knows and a real rig does not: the road (shaker) displacement, m.
    pub road: Option<f64>,
}

/// A source of laser samples at a fixed period.
pub trait Sensor: Send {
    /// What it is, for messages and the summary (`virtual rig`, `uldaq device 0 channel 0`, ...).
    fn describe(&self) -> String;

    /// Starts acquisition at `period` seconds per sample.
    fn start(&mut self, period: f64) -> Result<()>;

    /// The sample of index `n` (due at `n · period` after the start). A device that clocks its
    /// own samples ([`Sensor::paced`]) waits for it until `give_up`; `Ok(None)` means it did not
    /// come in time (the loop's sample watchdog).
    fn sample(&mut self, n: u64, give_up: Instant) -> Result<Option<Reading>>;

    /// Whether the device's clock paces the samples (the loop then waits on the device instead
    /// of its own timer).
    fn paced(&self) -> bool {
        false
    }

    /// The virtual rig's true row now (state, forces, coil), with the command now applied.
    fn truth(&self) -> Option<Row> {
        None
    }

    /// Stops acquisition. Called once, also after a fault.
    fn stop(&mut self) {}
}
