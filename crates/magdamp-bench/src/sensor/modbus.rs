//! Analog input registers of a Modbus I/O module, read once per sample (a blocking round
//! trip: the sample rate must leave time for it).

use super::{Reading, Sensor};
use crate::config::{ModbusPeer, SensorSpec};
use crate::error::{BenchError, Result};
use crate::modbus::ModbusClient;
use std::time::Instant;

/// The Modbus sensor.
pub struct ModbusSensor {
    peer: ModbusPeer,
    register: u16,
    input_registers: bool,
    volts_per_count: f64,
    offset_volts: f64,
    signed: bool,
    client: Option<ModbusClient>,
}

impl ModbusSensor {
    /// From a `SensorSpec::Modbus`.
    pub fn new(spec: SensorSpec) -> Result<ModbusSensor> {
        match spec {
            SensorSpec::Modbus {
                peer,
                register,
                input_registers,
                volts_per_count,
                offset_volts,
                signed,
            } => Ok(ModbusSensor {
                peer,
                register,
                input_registers,
                volts_per_count,
                offset_volts,
                signed,
                client: None,
            }),
            _ => Err(BenchError::config("sensor.kind", "not a modbus sensor")),
        }
    }

    /// Converts a register word to volts.
    pub fn volts(&self, word: u16) -> f64 {
        let counts = if self.signed {
            word as i16 as f64
        } else {
            word as f64
        };
        self.offset_volts + self.volts_per_count * counts
    }
}

impl Sensor for ModbusSensor {
    fn describe(&self) -> String {
        format!(
            "modbus analog input unit {} register 0x{:04X} over {}",
            self.peer.unit, self.register, self.peer.link
        )
    }

    fn start(&mut self, _period: f64) -> Result<()> {
        self.client = Some(ModbusClient::connect(&self.peer)?);
        Ok(())
    }

    fn sample(&mut self, _n: u64, _give_up: Instant) -> Result<Option<Reading>> {
        let name = self.describe();
        let (register, input) = (self.register, self.input_registers);
        let client = self
            .client
            .as_mut()
            .ok_or_else(|| BenchError::device(name, "not started"))?;
        let words = if input {
            client.read_input(register, 1)?
        } else {
            client.read_holding(register, 1)?
        };
        Ok(words.first().map(|w| Reading {
            volts: self.volts(*w),
            road: None,
        }))
    }
}
