//! MCC DAQ boards (the paper's USB-1608G) through MCC's `libuldaq`, loaded at run time with
//! `libloading`, so magdamp builds and runs on machines without it. A continuous single-ended
//! scan (`ulAInScan` with `SO_CONTINUOUS`) fills a circular buffer at the board's clock;
//! `ulAInScanStatus` says how many samples have arrived, and the loop takes each in turn.
//!
//! The C declarations below follow `uldaq.h` (libuldaq 1.2).

use super::{Reading, Sensor};
use crate::error::{BenchError, Result};
use libloading::Library;
use std::ffi::{c_char, c_double, c_int, c_longlong, c_uint, c_ulonglong, CStr};
use std::time::{Duration, Instant};

/// `DaqDeviceHandle`.
pub type DaqDeviceHandle = c_longlong;
/// `UlError` (0 = `ERR_NO_ERROR`).
pub type UlError = c_int;

/// `DaqDeviceDescriptor` of `uldaq.h`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct DaqDeviceDescriptor {
    /// Product name.
    pub product_name: [c_char; 64],
    /// Product id.
    pub product_id: c_uint,
    /// `DaqDeviceInterface`.
    pub dev_interface: c_int,
    /// Device string.
    pub dev_string: [c_char; 64],
    /// Serial number.
    pub unique_id: [c_char; 64],
    /// Reserved.
    pub reserved: [c_char; 512],
}

/// `TransferStatus` of `uldaq.h`.
#[repr(C)]
#[derive(Clone, Copy)]
pub struct TransferStatus {
    /// Scans completed.
    pub current_scan_count: c_ulonglong,
    /// Samples transferred.
    pub current_total_count: c_ulonglong,
    /// Index in the buffer of the latest sample.
    pub current_index: c_longlong,
    /// Reserved.
    pub reserved: [c_char; 64],
}

/// `ANY_IFC`.
pub const ANY_IFC: c_int = 7;
/// `AI_SINGLE_ENDED`.
pub const AI_SINGLE_ENDED: c_int = 2;
/// `SO_CONTINUOUS`.
pub const SO_CONTINUOUS: c_int = 1 << 3;
/// `AINSCAN_FF_DEFAULT`.
pub const AINSCAN_FF_DEFAULT: c_int = 0;
/// `Range` codes: `BIP10VOLTS`, `BIP5VOLTS`, `UNI10VOLTS`, `UNI5VOLTS`.
pub const RANGES: [(&str, c_int); 4] = [
    ("bip10v", 5),
    ("bip5v", 6),
    ("uni10v", 1005),
    ("uni5v", 1006),
];

type GetInventory = unsafe extern "C" fn(c_int, *mut DaqDeviceDescriptor, *mut c_uint) -> UlError;
type CreateDevice = unsafe extern "C" fn(DaqDeviceDescriptor) -> DaqDeviceHandle;
type HandleCall = unsafe extern "C" fn(DaqDeviceHandle) -> UlError;
type AInScan = unsafe extern "C" fn(
    DaqDeviceHandle,
    c_int,
    c_int,
    c_int,
    c_int,
    c_int,
    *mut c_double,
    c_int,
    c_int,
    *mut c_double,
) -> UlError;
type AInScanStatus =
    unsafe extern "C" fn(DaqDeviceHandle, *mut c_int, *mut TransferStatus) -> UlError;
type GetErrMsg = unsafe extern "C" fn(UlError, *mut c_char) -> UlError;

/// The functions magdamp uses, resolved from the library.
struct Api {
    get_inventory: GetInventory,
    create_device: CreateDevice,
    connect: HandleCall,
    disconnect: HandleCall,
    release: HandleCall,
    ain_scan: AInScan,
    ain_scan_status: AInScanStatus,
    ain_scan_stop: HandleCall,
    get_err_msg: GetErrMsg,
    /// Keeps the code the pointers point into loaded; dropped last.
    _library: Library,
}

impl Api {
    fn load(name: &str) -> Result<Api> {
        let fail = |e: libloading::Error| {
            BenchError::device(
                format!("uldaq ({name})"),
                format!(
                    "cannot load MCC's libuldaq: {e} (install libuldaq, or set sensor.library)"
                ),
            )
        };
        // SAFETY: loading a shared library runs its initialisers; libuldaq's are its own.
        let library = unsafe { Library::new(name) }.map_err(fail)?;
        // SAFETY: each symbol is declared with the signature of uldaq.h; the pointers are kept
        // only as long as `library`, which the struct owns.
        unsafe {
            Ok(Api {
                get_inventory: *library
                    .get::<GetInventory>(b"ulGetDaqDeviceInventory\0")
                    .map_err(fail)?,
                create_device: *library
                    .get::<CreateDevice>(b"ulCreateDaqDevice\0")
                    .map_err(fail)?,
                connect: *library
                    .get::<HandleCall>(b"ulConnectDaqDevice\0")
                    .map_err(fail)?,
                disconnect: *library
                    .get::<HandleCall>(b"ulDisconnectDaqDevice\0")
                    .map_err(fail)?,
                release: *library
                    .get::<HandleCall>(b"ulReleaseDaqDevice\0")
                    .map_err(fail)?,
                ain_scan: *library.get::<AInScan>(b"ulAInScan\0").map_err(fail)?,
                ain_scan_status: *library
                    .get::<AInScanStatus>(b"ulAInScanStatus\0")
                    .map_err(fail)?,
                ain_scan_stop: *library
                    .get::<HandleCall>(b"ulAInScanStop\0")
                    .map_err(fail)?,
                get_err_msg: *library.get::<GetErrMsg>(b"ulGetErrMsg\0").map_err(fail)?,
                _library: library,
            })
        }
    }

    fn message(&self, code: UlError) -> String {
        let mut buf = [0 as c_char; 512];
        // SAFETY: ulGetErrMsg writes at most ERR_MSG_LEN (512) bytes, NUL-terminated.
        unsafe { (self.get_err_msg)(code, buf.as_mut_ptr()) };
        buf[511] = 0;
        // SAFETY: NUL-terminated above.
        let text = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy();
        format!("error {code}: {text}")
    }
}

fn c_text(chars: &[c_char]) -> String {
    let bytes: Vec<u8> = chars
        .iter()
        .take_while(|c| **c != 0)
        .map(|c| *c as u8)
        .collect();
    String::from_utf8_lossy(&bytes).into_owned()
}

/// The DAQ sensor.
pub struct UldaqSensor {
    library: String,
    device: usize,
    channel: c_int,
    range: c_int,
    api: Option<Api>,
    handle: DaqDeviceHandle,
    product: String,
    /// The scan's circular buffer; the library writes into it while the scan runs.
    buffer: Vec<f64>,
    scanning: bool,
}

impl UldaqSensor {
    /// A sensor on `channel` of inventory entry `device` in range `range` (a `Range` code).
    pub fn new(library: &str, device: usize, channel: i32, range: i32) -> UldaqSensor {
        UldaqSensor {
            library: library.to_string(),
            device,
            channel,
            range,
            api: None,
            handle: 0,
            product: String::new(),
            buffer: Vec::new(),
            scanning: false,
        }
    }

    fn name(&self) -> String {
        format!("uldaq device {} channel {}", self.device, self.channel)
    }

    fn check(&self, code: UlError, what: &str) -> Result<()> {
        match (code, &self.api) {
            (0, _) => Ok(()),
            (c, Some(api)) => Err(BenchError::device(
                self.name(),
                format!("{what}: {}", api.message(c)),
            )),
            (c, None) => Err(BenchError::device(
                self.name(),
                format!("{what}: error {c}"),
            )),
        }
    }

    fn status(&self) -> Result<(c_int, TransferStatus)> {
        let api = self
            .api
            .as_ref()
            .ok_or_else(|| BenchError::device(self.name(), "not started"))?;
        let mut state: c_int = 0;
        let mut status = TransferStatus {
            current_scan_count: 0,
            current_total_count: 0,
            current_index: -1,
            reserved: [0; 64],
        };
        // SAFETY: both pointers are to locals of the declared types.
        let code = unsafe { (api.ain_scan_status)(self.handle, &mut state, &mut status) };
        self.check(code, "ulAInScanStatus")?;
        Ok((state, status))
    }
}

impl Sensor for UldaqSensor {
    fn describe(&self) -> String {
        if self.product.is_empty() {
            self.name()
        } else {
            format!("{} ({})", self.name(), self.product)
        }
    }

    fn start(&mut self, period: f64) -> Result<()> {
        let api = Api::load(&self.library)?;
        let mut descriptors = vec![
            DaqDeviceDescriptor {
                product_name: [0; 64],
                product_id: 0,
                dev_interface: 0,
                dev_string: [0; 64],
                unique_id: [0; 64],
                reserved: [0; 512],
            };
            16
        ];
        let mut count = descriptors.len() as c_uint;
        // SAFETY: `descriptors` holds `count` entries.
        let code = unsafe { (api.get_inventory)(ANY_IFC, descriptors.as_mut_ptr(), &mut count) };
        self.api = Some(api);
        self.check(code, "ulGetDaqDeviceInventory")?;
        if self.device >= count as usize {
            return Err(BenchError::device(
                self.name(),
                format!("no such device: the inventory lists {count}"),
            ));
        }
        let d = descriptors[self.device];
        self.product = format!("{} {}", c_text(&d.product_name), c_text(&d.unique_id));
        let api = self.api.as_ref().expect("set above");
        // SAFETY: the descriptor came from the inventory.
        self.handle = unsafe { (api.create_device)(d) };
        if self.handle == 0 {
            return Err(BenchError::device(
                self.name(),
                "ulCreateDaqDevice returned no handle",
            ));
        }
        // SAFETY: a handle from ulCreateDaqDevice.
        let code = unsafe { (api.connect)(self.handle) };
        self.check(code, "ulConnectDaqDevice")?;
        // Ten seconds of circular buffer: the loop may fall that far behind before samples are lost.
        let rate_wanted = 1.0 / period;
        let per_channel = (10.0 * rate_wanted).ceil().max(1000.0) as usize;
        self.buffer = vec![f64::NAN; per_channel];
        let mut rate = rate_wanted;
        let api = self.api.as_ref().expect("set above");
        // SAFETY: `buffer` holds `per_channel` samples of the one channel scanned and lives in
        // `self` until `stop` has stopped the scan.
        let code = unsafe {
            (api.ain_scan)(
                self.handle,
                self.channel,
                self.channel,
                AI_SINGLE_ENDED,
                self.range,
                per_channel as c_int,
                &mut rate,
                SO_CONTINUOUS,
                AINSCAN_FF_DEFAULT,
                self.buffer.as_mut_ptr(),
            )
        };
        self.check(code, "ulAInScan")?;
        self.scanning = true;
        if (rate - rate_wanted).abs() > 1e-3 * rate_wanted {
            self.stop();
            return Err(BenchError::device(
                self.name(),
                format!("the board paces {rate} Hz, not the {rate_wanted} Hz asked for"),
            ));
        }
        Ok(())
    }

    fn sample(&mut self, n: u64, give_up: Instant) -> Result<Option<Reading>> {
        loop {
            let (state, status) = self.status()?;
            let total = status.current_total_count;
            if total > n {
                let len = self.buffer.len() as u64;
                if total - n > len {
                    return Err(BenchError::device(
                        self.name(),
                        format!(
                            "sample {n} overwritten: the scan is {} samples ahead of the loop",
                            total - n
                        ),
                    ));
                }
                // SAFETY: the library writes the buffer from its own thread; a volatile read
                // of a sample it has reported complete.
                let volts = unsafe {
                    std::ptr::read_volatile(self.buffer.as_ptr().add((n % len) as usize))
                };
                return Ok(Some(Reading { volts, road: None }));
            }
            if state == 0 {
                return Err(BenchError::device(self.name(), "the scan stopped"));
            }
            let now = Instant::now();
            if now >= give_up {
                return Ok(None);
            }
            std::thread::sleep((give_up - now).min(Duration::from_micros(50)));
        }
    }

    fn paced(&self) -> bool {
        true
    }

    fn stop(&mut self) {
        if let Some(api) = &self.api {
            // SAFETY: the handle came from ulCreateDaqDevice; stopping before the buffer is freed.
            unsafe {
                if self.scanning {
                    (api.ain_scan_stop)(self.handle);
                    self.scanning = false;
                }
                if self.handle != 0 {
                    (api.disconnect)(self.handle);
                    (api.release)(self.handle);
                    self.handle = 0;
                }
            }
        }
    }
}

impl Drop for UldaqSensor {
    fn drop(&mut self) {
        self.stop();
    }
}
