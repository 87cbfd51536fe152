//! A recorded CSV of laser volts, replayed sample by sample (linear interpolation onto the
//! sample grid). The record must cover the whole run.

use super::{Reading, Sensor};
use crate::error::{BenchError, Result};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The replay sensor.
pub struct ReplaySensor {
    path: PathBuf,
    volts: Vec<f64>,
}

impl ReplaySensor {
    /// Reads `path` and resamples it onto `n · period`, `n = 0 ..= duration / period`.
    pub fn load(
        path: &Path,
        time_column: &str,
        volts_column: &str,
        period: f64,
        duration: f64,
    ) -> Result<ReplaySensor> {
        let (times, values) =
            magdamp_scenario::output::read_record(path, time_column, volts_column)
                .map_err(|e| BenchError::config("sensor.path", e.to_string()))?;
        let fail = |reason: String| {
            BenchError::config("sensor.path", format!("{}: {reason}", path.display()))
        };
        if times.len() < 2 {
            return Err(fail("needs at least two rows".into()));
        }
        if let Some(i) = times.windows(2).position(|w| w[1] <= w[0]) {
            return Err(fail(format!(
                "time is not increasing at data row {}",
                i + 2
            )));
        }
        let last = (duration / period).round() as usize;
        let (t0, t1) = (times[0], times[times.len() - 1]);
        if t0 > 0.0 || t1 < last as f64 * period - 1e-9 {
            return Err(fail(format!(
                "the record covers {t0} to {t1} s, the run needs 0 to {duration} s"
            )));
        }
        let mut volts = Vec::with_capacity(last + 1);
        let mut j = 0;
        for n in 0..=last {
            let t = n as f64 * period;
            while j + 2 < times.len() && times[j + 1] < t {
                j += 1;
            }
            let (ta, tb) = (times[j], times[j + 1]);
            let w = ((t - ta) / (tb - ta)).clamp(0.0, 1.0);
            volts.push(values[j] + w * (values[j + 1] - values[j]));
        }
        Ok(ReplaySensor {
            path: path.to_path_buf(),
            volts,
        })
    }
}

impl Sensor for ReplaySensor {
    fn describe(&self) -> String {
        format!("replay of {}", self.path.display())
    }

    fn start(&mut self, _period: f64) -> Result<()> {
        Ok(())
    }

    fn sample(&mut self, n: u64, _give_up: Instant) -> Result<Option<Reading>> {
        Ok(self
            .volts
            .get(n as usize)
            .map(|&volts| Reading { volts, road: None }))
    }
}
