//! A test-only stand-in for MCC's `libuldaq`: the nine functions `magdamp-bench` loads at run
//! time, with the C signatures of `uldaq.h`. One device ("USB-1608G (magdamp mock)"); a
//! continuous single-ended scan of one channel in ±5 V writes
//! `2.5 + 1.0 · sin(2π · 5 Hz · t)` V into the caller's circular buffer at the requested rate, in
//! wall-clock time, from its own thread — as the real library does.
//!
//! `MAGDAMP_ULDAQ_MOCK_STALL_AFTER=N` stops the signal after `N` samples while the scan still
//! reports itself running (a stalled board: the caller's sample watchdog must fire).
#![allow(clippy::missing_safety_doc)]

use std::ffi::{c_char, c_double, c_int, c_longlong, c_uint, c_ulonglong};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// `DaqDeviceDescriptor` of `uldaq.h`.
#[repr(C)]
pub struct DaqDeviceDescriptor {
    /// Product name.
    pub product_name: [c_char; 64],
    /// Product id.
    pub product_id: c_uint,
    /// Interface.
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
pub struct TransferStatus {
    /// Scans done.
    pub current_scan_count: c_ulonglong,
    /// Samples done.
    pub current_total_count: c_ulonglong,
    /// Index of the latest sample.
    pub current_index: c_longlong,
    /// Reserved.
    pub reserved: [c_char; 64],
}

/// The synthetic signal, V.
pub fn signal(t: f64) -> f64 {
    2.5 + (2.0 * std::f64::consts::PI * 5.0 * t).sin()
}

const HANDLE: c_longlong = 0x1608;
const ERR_BAD_DEV_HANDLE: c_int = 1;
const ERR_BAD_ARG: c_int = 10;

struct Buffer(*mut f64, usize);
// SAFETY: the caller guarantees the buffer outlives the scan (ulAInScanStop joins the writer).
unsafe impl Send for Buffer {}

struct Scan {
    count: Arc<AtomicU64>,
    stop: Arc<AtomicBool>,
    writer: Option<JoinHandle<()>>,
    len: usize,
}

static SCAN: Mutex<Option<Scan>> = Mutex::new(None);

fn put(dst: &mut [c_char], text: &str) {
    for (d, b) in dst.iter_mut().zip(text.bytes().chain(std::iter::once(0))) {
        *d = b as c_char;
    }
}

/// Lists one device.
#[no_mangle]
pub unsafe extern "C" fn ulGetDaqDeviceInventory(
    _interfaces: c_int,
    descriptors: *mut DaqDeviceDescriptor,
    count: *mut c_uint,
) -> c_int {
    if count.is_null() || descriptors.is_null() || *count < 1 {
        return ERR_BAD_ARG;
    }
    let d = &mut *descriptors;
    put(&mut d.product_name, "USB-1608G (magdamp mock)");
    d.product_id = 0x0110;
    d.dev_interface = 1;
    put(&mut d.dev_string, "mock");
    put(&mut d.unique_id, "MOCK0001");
    *count = 1;
    0
}

/// The device's handle.
#[no_mangle]
pub extern "C" fn ulCreateDaqDevice(_descriptor: DaqDeviceDescriptor) -> c_longlong {
    HANDLE
}

fn check(handle: c_longlong) -> c_int {
    if handle == HANDLE {
        0
    } else {
        ERR_BAD_DEV_HANDLE
    }
}

/// Connects.
#[no_mangle]
pub extern "C" fn ulConnectDaqDevice(handle: c_longlong) -> c_int {
    check(handle)
}

/// Disconnects.
#[no_mangle]
pub extern "C" fn ulDisconnectDaqDevice(handle: c_longlong) -> c_int {
    check(handle)
}

/// Releases.
#[no_mangle]
pub extern "C" fn ulReleaseDaqDevice(handle: c_longlong) -> c_int {
    check(handle)
}

/// Starts a continuous scan of one channel, single-ended, ±5 V.
#[no_mangle]
pub unsafe extern "C" fn ulAInScan(
    handle: c_longlong,
    low: c_int,
    high: c_int,
    mode: c_int,
    range: c_int,
    samples_per_channel: c_int,
    rate: *mut c_double,
    options: c_int,
    _flags: c_int,
    data: *mut c_double,
) -> c_int {
    if check(handle) != 0 {
        return ERR_BAD_DEV_HANDLE;
    }
    // What magdamp asks for: one channel, AI_SINGLE_ENDED (2), BIP5VOLTS (6), SO_CONTINUOUS.
    if low != high || mode != 2 || range != 6 || options & (1 << 3) == 0 {
        return ERR_BAD_ARG;
    }
    if rate.is_null() || data.is_null() || samples_per_channel <= 0 || *rate <= 0.0 {
        return ERR_BAD_ARG;
    }
    let rate = *rate;
    let len = samples_per_channel as usize;
    let stall: Option<u64> = std::env::var("MAGDAMP_ULDAQ_MOCK_STALL_AFTER")
        .ok()
        .and_then(|s| s.parse().ok());
    let count = Arc::new(AtomicU64::new(0));
    let stop = Arc::new(AtomicBool::new(false));
    let buffer = Buffer(data, len);
    let (c, s) = (count.clone(), stop.clone());
    let writer = std::thread::spawn(move || {
        let buffer = buffer;
        let start = Instant::now();
        let mut n = 0u64;
        while !s.load(Ordering::Acquire) {
            let due = (start.elapsed().as_secs_f64() * rate) as u64;
            let until = stall.map_or(due, |k| due.min(k));
            while n < until {
                // SAFETY: index within the caller's buffer of `len` samples.
                unsafe {
                    std::ptr::write_volatile(
                        buffer.0.add((n as usize) % buffer.1),
                        signal(n as f64 / rate),
                    )
                };
                n += 1;
                c.store(n, Ordering::Release);
            }
            std::thread::sleep(Duration::from_micros(100));
        }
    });
    let mut scan = SCAN.lock().unwrap_or_else(|e| e.into_inner());
    *scan = Some(Scan {
        count,
        stop,
        writer: Some(writer),
        len,
    });
    0
}

/// How far the scan is.
#[no_mangle]
pub unsafe extern "C" fn ulAInScanStatus(
    handle: c_longlong,
    status: *mut c_int,
    transfer: *mut TransferStatus,
) -> c_int {
    if check(handle) != 0 || status.is_null() || transfer.is_null() {
        return ERR_BAD_ARG;
    }
    let scan = SCAN.lock().unwrap_or_else(|e| e.into_inner());
    let (running, n, len) = match scan.as_ref() {
        Some(s) => (1, s.count.load(Ordering::Acquire), s.len as u64),
        None => (0, 0, 1),
    };
    *status = running;
    let t = &mut *transfer;
    t.current_scan_count = n;
    t.current_total_count = n;
    t.current_index = if n == 0 {
        -1
    } else {
        ((n - 1) % len) as c_longlong
    };
    0
}

/// Stops the scan (joins the writer: the caller may free its buffer after this).
#[no_mangle]
pub extern "C" fn ulAInScanStop(handle: c_longlong) -> c_int {
    if check(handle) != 0 {
        return ERR_BAD_DEV_HANDLE;
    }
    let taken = SCAN.lock().unwrap_or_else(|e| e.into_inner()).take();
    if let Some(mut s) = taken {
        s.stop.store(true, Ordering::Release);
        if let Some(w) = s.writer.take() {
            let _ = w.join();
        }
    }
    0
}

/// The message of an error code.
#[no_mangle]
pub unsafe extern "C" fn ulGetErrMsg(code: c_int, message: *mut c_char) -> c_int {
    if message.is_null() {
        return ERR_BAD_ARG;
    }
    let text = format!("mock libuldaq error {code}");
    let buf = std::slice::from_raw_parts_mut(message, 512);
    put(buf, &text);
    0
}
