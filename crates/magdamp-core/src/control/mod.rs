//! Controllers (MODEL.md §8). A controller sees only [`Measurement`]s and returns the driver
//! command (V, A or N by driver mode), held until the next control tick.

mod pid;

pub use pid::{PidConfig, PidController, PidMeasure};

use crate::error::{finite, positive, Result};
use crate::sensors::Measurement;

/// A control law run once per control period.
pub trait Controller {
    /// The command for this tick, in the driver's unit.
    fn update(&mut self, measurement: &Measurement) -> f64;

    /// Back to the state before the first tick.
    fn reset(&mut self) {}
}

/// Coil off: command 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct Passive;

impl Controller for Passive {
    fn update(&mut self, _: &Measurement) -> f64 {
        0.0
    }
}

/// A fixed command (the paper's 12, 18, 24 and −18 V runs).
#[derive(Clone, Copy, Debug)]
pub struct Constant {
    /// The command, in the driver's unit.
    pub value: f64,
}

impl Controller for Constant {
    fn update(&mut self, _: &Measurement) -> f64 {
        self.value
    }
}

/// Which controller a scenario uses.
#[derive(Clone, Debug, PartialEq)]
pub enum ControllerSpec {
    /// [`Passive`].
    Passive,
    /// [`Constant`], the value in the driver's unit.
    Constant {
        /// The command.
        value: f64,
    },
    /// [`PidController`].
    Pid(PidConfig),
}

impl ControllerSpec {
    /// The scenario name of the kind.
    pub fn kind(&self) -> &'static str {
        match self {
            ControllerSpec::Passive => "passive",
            ControllerSpec::Constant { .. } => "constant",
            ControllerSpec::Pid(_) => "pid",
        }
    }

    /// Checks the parameters; names the offending `controller.*` key.
    pub fn validate(&self) -> Result<()> {
        match self {
            ControllerSpec::Passive => Ok(()),
            ControllerSpec::Constant { value } => finite("controller.value", *value),
            ControllerSpec::Pid(p) => p.validate(),
        }
    }

    /// The controller for a run with control period `period` (s) and driver command range
    /// `range`, which is the PID's default output range.
    pub fn build(&self, period: f64, range: (f64, f64)) -> Result<Box<dyn Controller + Send>> {
        positive("controller.period", period)?;
        self.validate()?;
        Ok(match self {
            ControllerSpec::Passive => Box::new(Passive),
            ControllerSpec::Constant { value } => Box::new(Constant { value: *value }),
            ControllerSpec::Pid(p) => Box::new(PidController::new(p.clone(), period, range)?),
        })
    }
}
