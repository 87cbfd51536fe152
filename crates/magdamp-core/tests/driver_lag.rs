//! The current-mode driver lag (`driver.time_constant`) against the analytic first-order step
//! response `i(t) = I (1 − e^{−t/τ})`.

mod common;

use magdamp_core::*;

fn lagged(tau: Option<f64>, command: f64) -> Scenario {
    let mut car = common::paper_car();
    car.driver.time_constant = tau;
    let mut s = common::sine_scenario(car, 0.0, 1.0, 0.2);
    s.controller = ControllerSpec::Constant { value: command };
    s
}

#[test]
fn current_step_follows_the_first_order_lag() {
    let (tau, command) = (25e-3, 0.2); // 0.2 A, inside the paper coil's 24 V / 95 Ω = 0.2526 A
    let mut series = TimeSeries::default();
    simulate(&lagged(Some(tau), command), &mut series).unwrap();
    let mut worst = 0.0f64;
    for r in &series.rows {
        let exact = command * (1.0 - (-r.t_s / tau).exp());
        worst = worst.max((r.coil_current_a - exact).abs());
        assert!((r.coil_voltage_v - 95.0 * r.coil_current_a).abs() < 1e-12);
    }
    // RK4 at h = 0.1 ms on a 25 ms lag: error of order (h/τ)⁴ · I.
    assert!(worst < 1e-10, "worst current error {worst} A");
    // Within 2 % after τ ln 50 = 97.8 ms: the AQMD's "about 0.1 s".
    let at = |t: f64| {
        series
            .rows
            .iter()
            .find(|r| (r.t_s - t).abs() < 1e-9)
            .unwrap()
            .coil_current_a
    };
    assert!(at(0.097) < 0.98 * command && at(0.098) > 0.98 * command);
}

#[test]
fn the_lag_acts_on_the_clamped_command() {
    let tau = 10e-3;
    let mut series = TimeSeries::default();
    simulate(&lagged(Some(tau), 5.0), &mut series).unwrap(); // far beyond the 0.2526 A limit
    let limit = 24.0 / 95.0;
    let last = series.rows.last().unwrap();
    let exact = limit * (1.0 - (-last.t_s / tau).exp());
    assert!((last.coil_current_a - exact).abs() < 1e-10);
}

#[test]
fn without_a_time_constant_nothing_changes() {
    let mut a = TimeSeries::default();
    let mut b = TimeSeries::default();
    let mut s = lagged(None, 0.2);
    s.road = RoadSpec::Sine(road::SineWave {
        amplitude: 2e-3,
        frequency: 2.0,
    });
    simulate(&s, &mut a).unwrap();
    simulate(&s.clone(), &mut b).unwrap();
    // The current follows the command at once, as before the lag existed.
    assert!(a.rows.iter().all(|r| r.coil_current_a == 0.2));
    assert_eq!(a.rows, b.rows);
}

#[test]
fn a_time_constant_outside_current_mode_is_rejected() {
    let mut s = lagged(Some(0.01), 1.0);
    s.quarter_car.driver.mode = DriveMode::Voltage;
    let err = s.validate().unwrap_err().to_string();
    assert!(err.contains("driver.time_constant"), "{err}");
    let mut s = lagged(Some(-0.01), 0.1);
    s.quarter_car.driver.mode = DriveMode::Current;
    assert!(s
        .validate()
        .unwrap_err()
        .to_string()
        .contains("driver.time_constant"));
}
