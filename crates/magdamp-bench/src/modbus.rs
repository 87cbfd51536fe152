//! A blocking Modbus client over TCP or RTU (tokio-modbus on a current-thread runtime owned by
//! the client), with a timeout on every request. Used by the AQMD driver and the Modbus sensor,
//! each from its own thread.

use crate::config::{Link, ModbusPeer, Parity};
use crate::error::{BenchError, Result};
use std::future::Future;
use std::time::Duration;
use tokio::runtime::Runtime;
use tokio_modbus::client::{Context, Reader, Writer};
use tokio_modbus::Slave;

/// A connected Modbus client.
pub struct ModbusClient {
    runtime: Runtime,
    context: Context,
    timeout: Duration,
    name: String,
}

impl ModbusClient {
    /// Connects to `peer` (TCP connect or serial open), within its timeout.
    pub fn connect(peer: &ModbusPeer) -> Result<ModbusClient> {
        let name = peer.link.to_string();
        let runtime = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .map_err(|e| BenchError::device(&name, e))?;
        let timeout = Duration::from_secs_f64(peer.timeout);
        let slave = Slave(peer.unit);
        let context = match &peer.link {
            Link::Tcp { address } => {
                let address = *address;
                // Connecting may take longer than one request: allow ten timeouts.
                runtime
                    .block_on(async {
                        tokio::time::timeout(
                            timeout * 10,
                            tokio_modbus::client::tcp::connect_slave(address, slave),
                        )
                        .await
                    })
                    .map_err(|_| BenchError::device(&name, "connect timed out"))?
                    .map_err(|e| BenchError::device(&name, format!("connect: {e}")))?
            }
            Link::Rtu {
                port,
                baud,
                parity,
                stop_bits,
            } => {
                let builder = tokio_serial::new(port.as_str(), *baud)
                    .data_bits(tokio_serial::DataBits::Eight)
                    .parity(match parity {
                        Parity::None => tokio_serial::Parity::None,
                        Parity::Even => tokio_serial::Parity::Even,
                        Parity::Odd => tokio_serial::Parity::Odd,
                    })
                    .stop_bits(if *stop_bits == 2 {
                        tokio_serial::StopBits::Two
                    } else {
                        tokio_serial::StopBits::One
                    });
                let stream = runtime
                    .block_on(async { tokio_serial::SerialStream::open(&builder) })
                    .map_err(|e| BenchError::device(&name, format!("open: {e}")))?;
                tokio_modbus::client::rtu::attach_slave(stream, slave)
            }
        };
        Ok(ModbusClient {
            runtime,
            context,
            timeout,
            name,
        })
    }

    /// The link, for messages.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn call<T, F>(&mut self, what: String, request: F) -> Result<T>
    where
        F: FnOnce(
            &mut Context,
        ) -> std::pin::Pin<Box<dyn Future<Output = tokio_modbus::Result<T>> + '_>>,
    {
        let timeout = self.timeout;
        let context = &mut self.context;
        let answer = self
            .runtime
            .block_on(async move { tokio::time::timeout(timeout, request(context)).await });
        match answer {
            Err(_) => Err(BenchError::device(
                &self.name,
                format!(
                    "{what}: no answer within {} ms",
                    timeout.as_secs_f64() * 1e3
                ),
            )),
            Ok(Err(e)) => Err(BenchError::device(&self.name, format!("{what}: {e}"))),
            Ok(Ok(Err(code))) => Err(BenchError::device(
                &self.name,
                format!("{what}: exception {code}"),
            )),
            Ok(Ok(Ok(v))) => Ok(v),
        }
    }

    /// Writes one holding register (function 6).
    pub fn write_register(&mut self, register: u16, value: u16) -> Result<()> {
        self.call(format!("write 0x{register:04X} = {value}"), move |c| {
            Box::pin(c.write_single_register(register, value))
        })
    }

    /// Reads holding registers (function 3).
    pub fn read_holding(&mut self, register: u16, count: u16) -> Result<Vec<u16>> {
        self.call(format!("read 0x{register:04X}"), move |c| {
            Box::pin(c.read_holding_registers(register, count))
        })
    }

    /// Reads input registers (function 4).
    pub fn read_input(&mut self, register: u16, count: u16) -> Result<Vec<u16>> {
        self.call(format!("read input 0x{register:04X}"), move |c| {
            Box::pin(c.read_input_registers(register, count))
        })
    }
}
