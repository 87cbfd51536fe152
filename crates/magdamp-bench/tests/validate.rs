//! `validate` (the paper's §6.1) against known answers: a record the scenario itself produced
//! validates within 10 %; a response scaled by k has a peak error of |k − 1|/k of the measured
//! peaks.

use magdamp_bench::validate::{validate, Record};
use magdamp_core::{simulate, TimeSeries};

fn record(scale: f64) -> (magdamp_core::Scenario, Record) {
    let scenario = magdamp_scenario::load("bench").unwrap();
    let mut series = TimeSeries::default();
    simulate(&scenario, &mut series).unwrap();
    let r = Record {
        times: series.rows.iter().map(|r| r.t_s).collect(),
        excitation: series.rows.iter().map(|r| r.road_m).collect(),
        response: series.rows.iter().map(|r| scale * r.body_disp_m).collect(),
    };
    (scenario, r)
}

#[test]
fn own_record_validates_within_ten_percent() {
    let (s, r) = record(1.0);
    let v = validate(&s, &r).unwrap();
    assert_eq!(v.windows.len(), 5);
    // The road is re-interpolated from its 0.5 ms samples: tiny, not zero, differences.
    assert!(v.peak_error_percent < 1.0, "{}", v.peak_error_percent);
    assert!(v.rms_error_percent < 2.0, "{}", v.rms_error_percent);
    assert!(v.within_10_percent);
}

#[test]
fn scaled_response_gives_the_analytic_peak_error() {
    let k = 1.3;
    let (s, r) = record(k);
    let v = validate(&s, &r).unwrap();
    let expected = 100.0 * (k - 1.0) / k; // 23.1 %
    assert!(
        (v.peak_error_percent - expected).abs() < 0.5,
        "{} vs {expected}",
        v.peak_error_percent
    );
    assert!(
        (v.rms_error_percent - expected).abs() < 1.0,
        "{}",
        v.rms_error_percent
    );
    assert!(!v.within_10_percent);
}
