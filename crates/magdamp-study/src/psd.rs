//! The Welch PSD of a recorded signal (`magdamp psd`): the samples are checked (enough of
//! them, uniformly sampled, a finite result), then [`magdamp_core::analysis::welch`] at the
//! rate they were sampled at.

use crate::error::{Result, StudyError};
use magdamp_core::analysis::{default_segment, welch, Psd};
use std::fmt::Write as _;

/// A signal's PSD and how it was taken.
#[derive(Clone, Debug)]
pub struct SignalPsd {
    /// The one-sided density.
    pub psd: Psd,
    /// The sampling rate, Hz (from the mean time step).
    pub rate_hz: f64,
    /// The Welch segment, samples.
    pub segment: usize,
}

impl SignalPsd {
    /// The `f_hz,psd` CSV text (header first, numbers in `{:e}` form).
    pub fn csv(&self) -> String {
        let mut text = String::from("f_hz,psd\n");
        for (f, d) in self.psd.frequencies.iter().zip(&self.psd.density) {
            let _ = writeln!(text, "{f:e},{d:e}");
        }
        text
    }
}

/// The Welch PSD of `column` (values `x`) sampled at the times `t`, s, of the input `what` (a
/// CSV file with one header line: sample `k` is on line `k + 2`), with `segment` samples per
/// segment (default [`default_segment`]). Bad input, named `what` (or `--segment N`), unless
/// there are as many times as values and at least 4 of them, `t` increases uniformly (every step within 10⁻⁶ of the mean
/// step), the segment fits and every density is finite.
pub fn signal_psd(
    t: &[f64],
    x: &[f64],
    segment: Option<usize>,
    what: &str,
    column: &str,
) -> Result<SignalPsd> {
    if t.len() != x.len() {
        return Err(StudyError::bad(
            what,
            format!(
                "{} times for {} values of column {column}",
                t.len(),
                x.len()
            ),
        ));
    }
    if x.len() < 4 {
        return Err(StudyError::bad(
            what,
            format!("{} rows; the PSD needs at least 4", x.len()),
        ));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt > 0.0) {
        return Err(StudyError::bad(what, "column t_s must increase"));
    }
    if let Some(k) = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt)
    {
        return Err(StudyError::bad(
            what,
            format!(
                "column t_s is not uniformly sampled (line {}: step {} s, mean {dt} s)",
                k + 3,
                t[k + 1] - t[k]
            ),
        ));
    }
    let segment = segment.unwrap_or_else(|| default_segment(x.len()));
    let psd = welch(x, 1.0 / dt, segment)
        .map_err(|e| StudyError::bad(format!("--segment {segment}"), e.to_string()))?;
    if let Some(bin) = psd.density.iter().position(|d| !d.is_finite()) {
        return Err(StudyError::bad(
            what,
            format!(
                "the PSD of column {column} is not finite from {:e} Hz on: its values are too large to square (largest magnitude {:e})",
                psd.frequencies[bin],
                x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
            ),
        ));
    }
    Ok(SignalPsd {
        psd,
        rate_hz: 1.0 / dt,
        segment,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn times(n: usize, dt: f64) -> Vec<f64> {
        (0..n).map(|k| k as f64 * dt).collect()
    }

    #[test]
    fn a_sine_has_its_power_at_its_frequency_and_the_rate_of_its_times() {
        let t = times(4096, 1e-3);
        let x: Vec<f64> = t
            .iter()
            .map(|t| (2.0 * std::f64::consts::PI * 125.0 * t).sin())
            .collect();
        let p = signal_psd(&t, &x, Some(256), "run.csv", "a").unwrap();
        assert!((p.rate_hz - 1000.0).abs() < 1e-9);
        assert_eq!(p.segment, 256);
        let peak = (0..p.psd.density.len())
            .max_by(|&i, &j| p.psd.density[i].total_cmp(&p.psd.density[j]))
            .unwrap();
        assert_eq!(p.psd.frequencies[peak], 125.0);
        assert!(p.csv().starts_with("f_hz,psd\n0e0,"));
    }

    #[test]
    fn bad_samples_are_named() {
        let msg = |t: &[f64], x: &[f64]| {
            signal_psd(t, x, None, "run.csv", "a")
                .unwrap_err()
                .to_string()
        };
        assert_eq!(
            msg(&times(3, 1.0), &[1.0, 2.0, 3.0]),
            "run.csv: 3 rows; the PSD needs at least 4"
        );
        assert_eq!(
            msg(&times(5, 1.0), &[1.0; 4]),
            "run.csv: 5 times for 4 values of column a"
        );
        assert_eq!(
            msg(&[1.0; 5], &[1.0; 5]),
            "run.csv: column t_s must increase"
        );
        assert_eq!(
            msg(&[0.0, 1.0, 3.0, 4.0, 5.0], &[1.0; 5]),
            "run.csv: column t_s is not uniformly sampled (line 3: step 1 s, mean 1.25 s)"
        );
        let e = signal_psd(&times(8, 1.0), &[1.0; 8], Some(9), "run.csv", "a").unwrap_err();
        assert!(e.to_string().starts_with("--segment 9: "), "{e}");
        assert!(e.is_bad_input());
    }
}
