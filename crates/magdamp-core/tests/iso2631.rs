//! ISO 2631-1 Wk weighting against the standard's tabulated weights, the digital filter against the
//! analog weighting, and the time-domain weighted RMS against the PSD route.

use magdamp_core::analysis::iso2631::{self, weighted_rms_from_psd, ComfortAccumulator, WkFilter};
use magdamp_core::analysis::{welch, wk};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// ISO 2631-1:1997 Table 3, weighting Wk (factor × 1000) at the nominal one-third-octave
/// frequencies.
const ISO_WK: [(f64, f64); 27] = [
    (0.1, 31.2),
    (0.2, 121.0),
    (0.315, 263.0),
    (0.5, 418.0),
    (0.63, 459.0),
    (0.8, 477.0),
    (1.0, 482.0),
    (1.25, 484.0),
    (1.6, 494.0),
    (2.0, 531.0),
    (2.5, 631.0),
    (3.15, 804.0),
    (4.0, 967.0),
    (5.0, 1039.0),
    (6.3, 1054.0),
    (8.0, 1036.0),
    (10.0, 988.0),
    (12.5, 902.0),
    (16.0, 768.0),
    (20.0, 636.0),
    (25.0, 513.0),
    (31.5, 405.0),
    (40.0, 314.0),
    (50.0, 246.0),
    (63.0, 186.0),
    (80.0, 132.0),
    (100.0, 88.7),
];

#[test]
fn wk_magnitude_matches_the_tabulated_weights() {
    for (f, tabulated) in ISO_WK {
        let got = 1000.0 * wk(f).norm();
        let rel = (got / tabulated - 1.0).abs();
        assert!(
            rel < 0.01,
            "|Wk({f} Hz)| = {got:.2}/1000, ISO {tabulated}/1000"
        );
    }
}

#[test]
fn digital_filter_follows_the_analog_weighting() {
    // At the paper preset's 1 kHz output rate: within 1 % up to 40 Hz, and close to the band edge.
    let dt = 1e-3;
    let filter = WkFilter::new(dt).unwrap();
    assert!(filter.has_low_pass());
    for (f, _) in ISO_WK.iter().filter(|(f, _)| *f <= 40.0) {
        let (digital, analog) = (filter.response(*f).norm(), wk(*f).norm());
        assert!(
            (digital / analog - 1.0).abs() < 0.01,
            "{f} Hz: digital {digital}, analog {analog}"
        );
    }
    // Towards the band edge the sections warped at lower corners drift; 80 Hz is still within 2 %.
    for f in [50.0, 63.0, 80.0] {
        let (digital, analog) = (filter.response(f).norm(), wk(f).norm());
        assert!(
            (digital / analog - 1.0).abs() < 0.02,
            "{f} Hz: digital {digital}, analog {analog}"
        );
    }
}

#[test]
fn low_rates_are_refused_and_the_band_limit_dropped_near_nyquist() {
    assert!(WkFilter::new(1.0 / 50.0).is_none());
    assert!(ComfortAccumulator::new(1.0 / 99.0).is_none());
    let f = WkFilter::new(1.0 / 200.0).unwrap();
    assert!(!f.has_low_pass());
    assert!(WkFilter::new(1.0 / 2000.0).unwrap().has_low_pass());
}

fn white_noise(n: usize, seed: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n).map(|_| rng.random_range(-1.0..1.0)).collect()
}

#[test]
fn time_domain_and_psd_routes_agree_on_broadband_noise() {
    let dt = 1e-3;
    let x = white_noise(600_000, 7);
    let mut acc = ComfortAccumulator::new(dt).unwrap();
    for &v in &x {
        acc.add(v);
    }
    let time_rms = acc.comfort().wk_rms_m_s2;
    let psd = welch(&x, 1.0 / dt, 8192).unwrap();
    let psd_rms = weighted_rms_from_psd(&psd);
    let rel = (time_rms / psd_rms - 1.0).abs();
    assert!(rel < 0.03, "time {time_rms}, PSD {psd_rms}");
}

#[test]
fn weighted_rms_of_a_sine_is_the_weight_times_its_rms() {
    // A 4 Hz sine of amplitude 1 has RMS 1/√2; weighted by |Wk(4)| = 0.967 (ISO).
    let dt = 1e-3;
    let f = 4.0;
    let x: Vec<f64> = (0..200_000)
        .map(|k| (2.0 * std::f64::consts::PI * f * k as f64 * dt).sin())
        .collect();
    let w = iso2631::weight(&x, dt).unwrap();
    let settled = &w[20_000..];
    let rms = (settled.iter().map(|v| v * v).sum::<f64>() / settled.len() as f64).sqrt();
    let expected = wk(f).norm() / 2f64.sqrt();
    assert!((rms / expected - 1.0).abs() < 0.005, "{rms} vs {expected}");
}

#[test]
fn vdv_of_a_sine_matches_its_closed_form() {
    // For a_w = A sin(ωt) over T (whole periods): ∫ a_w⁴ dt = 3 A⁴ T / 8.
    let dt = 1e-3;
    let (a, f, seconds) = (0.8, 5.0, 100.0);
    let n = (seconds / dt) as usize;
    let gain = wk(f).norm();
    let mut acc = ComfortAccumulator::new(dt).unwrap();
    for k in 0..n {
        acc.add(a * (2.0 * std::f64::consts::PI * f * k as f64 * dt).sin());
    }
    let vdv = acc.comfort().vdv_m_s1_75;
    let expected = (3.0 * (a * gain).powi(4) * seconds / 8.0).powf(0.25);
    // The filter's start-up transient is a small part of 100 s.
    assert!((vdv / expected - 1.0).abs() < 0.01, "{vdv} vs {expected}");
}
