//! `summary.json` of a bench run: the measured metrics (as a simulation's, for what the laser
//! sees), the virtual rig's full metrics, loop timing, link statistics and every fallback.

use magdamp_core::metrics::{Power, Stats, WindowStats};
use magdamp_core::Summary;
use serde::Serialize;

/// p50, p99 and max of a set of durations.
#[derive(Clone, Copy, Debug, Default, Serialize, PartialEq)]
pub struct Percentiles {
    /// Median.
    pub p50: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest.
    pub max: f64,
    /// How many values.
    pub count: usize,
}

impl Percentiles {
    /// Nearest-rank percentiles of `values` scaled by `scale` (e.g. 1e6 for µs); zeros if empty.
    pub fn of(values: &mut [f64], scale: f64) -> Percentiles {
        if values.is_empty() {
            return Percentiles::default();
        }
        values.sort_by(f64::total_cmp);
        let rank = |p: f64| {
            let i = ((p * values.len() as f64).ceil() as usize).clamp(1, values.len()) - 1;
            values[i] * scale
        };
        Percentiles {
            p50: rank(0.5),
            p99: rank(0.99),
            max: values[values.len() - 1] * scale,
            count: values.len(),
        }
    }
}

/// One window of the measured body displacement.
#[derive(Clone, Debug, Serialize)]
pub struct MeasuredWindow {
    /// Start, s.
    pub start_s: f64,
    /// End, s.
    pub end_s: f64,
    /// Trough, peak and RMS of the laser's body displacement, m.
    pub body_disp_m: WindowStats,
}

/// What the laser measured.
#[derive(Clone, Debug, Serialize)]
pub struct Measured {
    /// Whole-run statistics of the body displacement, m.
    pub body_disp_m: Stats,
    /// The paper's windows.
    pub windows: Vec<MeasuredWindow>,
    /// Mean power from the voltage sent and the current read back (voltage mode with current
    /// read-back only; otherwise null).
    pub power_w: Option<Power>,
}

impl Measured {
    /// The measured part of an accumulated summary.
    pub fn from_summary(s: &Summary, power_measured: bool) -> Measured {
        Measured {
            body_disp_m: s.whole.body_disp_m,
            windows: s
                .windows
                .iter()
                .map(|w| MeasuredWindow {
                    start_s: w.start_s,
                    end_s: w.end_s,
                    body_disp_m: w.body_disp_m,
                })
                .collect(),
            power_w: power_measured.then_some(s.power_w),
        }
    }
}

/// Loop timing.
#[derive(Clone, Debug, Serialize)]
pub struct Timing {
    /// |actual period − nominal period| between consecutive tick starts, µs.
    pub period_error_us: Percentiles,
    /// Tick start after its scheduled time, µs.
    pub lateness_us: Percentiles,
    /// Work per tick (sample, safety checks, control, hand-over, log push), µs.
    pub compute_us: Percentiles,
    /// Ticks whose work ended after the next tick was due.
    pub missed_deadlines: u64,
    /// Ticks run.
    pub ticks: u64,
    /// Whether the loop ran in wall-clock real time.
    pub realtime: bool,
}

/// The driver link.
#[derive(Clone, Debug, Serialize)]
pub struct Link {
    /// Request/response time per command (write, and the current read if configured), ms.
    pub round_trip_ms: Percentiles,
    /// Commands the loop handed over.
    pub commands_handed_over: u64,
    /// Commands sent.
    pub commands_sent: u64,
    /// Commands overwritten by a newer one before they could be sent (latest wins).
    pub commands_coalesced: u64,
    /// Re-sends of the latest command that fed the driver's watchdog.
    pub keepalives: u64,
    /// Whether the driver acknowledged the final zero.
    pub zero_confirmed: bool,
    /// The link fault, if any.
    pub fault: Option<String>,
}

/// One safety fallback.
#[derive(Clone, Debug, Serialize)]
pub struct Fallback {
    /// When, s since the start (the due time of the sample).
    pub time_s: f64,
    /// Sample index.
    pub sample: u64,
    /// Why.
    pub cause: String,
    /// From the fallback to the driver's acknowledgement of zero, ms (null: not acknowledged).
    pub coil_off_after_ms: Option<f64>,
}

/// The log file.
#[derive(Clone, Debug, Serialize)]
pub struct LogInfo {
    /// File name in the output directory.
    pub file: String,
    /// Rows written.
    pub rows: u64,
    /// Blocks flushed and synced.
    pub blocks: u64,
    /// A write error, if any.
    pub error: Option<String>,
}

/// `summary.json` of a bench run.
#[derive(Clone, Debug, Serialize)]
pub struct BenchSummary {
    /// The configuration's name.
    pub name: String,
    /// The scenario's name.
    pub scenario: String,
    /// Seed of the scenario (the virtual rig's road and noise).
    pub seed: u64,
    /// The sensor backend.
    pub sensor: String,
    /// The driver backend.
    pub driver: String,
    /// Planned length, s.
    pub duration_s: f64,
    /// Time of the last sample, s.
    pub ran_s: f64,
    /// Whether the run reached its planned length.
    pub completed: bool,
    /// `end of run`, `SIGINT`, `SIGTERM` or `fallback`.
    pub stopped_by: String,
    /// Sensor rate, Hz.
    pub sample_rate_hz: f64,
    /// Control rate, Hz.
    pub control_rate_hz: f64,
    /// What the laser measured.
    pub measured: Measured,
    /// The virtual rig's true motion: the same metrics as `magdamp run`'s summary.
    pub rig: Option<Summary>,
    /// Loop timing.
    pub timing: Timing,
    /// The driver link.
    pub link: Link,
    /// Every fallback, with cause and time.
    pub fallbacks: Vec<Fallback>,
    /// The log.
    pub log: LogInfo,
}
