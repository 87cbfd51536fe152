//! The AQMD driver against a pymodbus stand-in, over Modbus-TCP and Modbus-RTU (pty pair), and
//! the faults of the link.

mod common;

use common::*;
use magdamp_bench::driver::aqmd::{REG_MODE, REG_SET_VALUE, REG_WATCHDOG};

fn run(config: &std::path::Path, out: &std::path::Path) -> magdamp_bench::BenchReport {
    let cfg = magdamp_bench::config::load(config).unwrap();
    magdamp_bench::run(&cfg, out, &mut |_, _| {}).unwrap()
}

fn startup_commands_and_shutdown(rtu: bool) {
    if !peers_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let peer = start_peer(dir.path(), rtu, 0.0);
    let record = dir.path().join("laser.csv");
    laser_record(&record, 1.0, None, 0.0);
    let config = aqmd_config(dir.path(), &peer, rtu, &record, 1.0, "");
    let out = dir.path().join("out");
    let report = run(&config, &out);
    let s = &report.summary;
    assert!(s.completed, "{:?}", s.fallbacks);
    assert!(s.link.zero_confirmed);
    let w = peer.writes();
    // Start-up: coil off, constant-current mode (1, the bench preset's), watchdog 0.5 s = 5, in
    // that order, before any command.
    assert_eq!(
        &w[..3]
            .iter()
            .map(|w| (w.register, w.value))
            .collect::<Vec<_>>(),
        &[(REG_SET_VALUE, 0), (REG_MODE, 1), (REG_WATCHDOG, 5)]
    );
    // Shutdown: the last write is zero to the set value.
    let last = w.last().unwrap();
    assert_eq!((last.register, last.value), (REG_SET_VALUE, 0));
    // Commands arrive in 0x0040 scaled to ±1000 of the 0.5 A full scale: every command the driver
    // acknowledged is one of the words the peer received.
    let words: std::collections::BTreeSet<u16> = w[3..]
        .iter()
        .filter(|w| w.register == REG_SET_VALUE)
        .map(|w| w.value)
        .collect();
    let (h, rows) = read_log(&out.join("log.csv"));
    let sent = column(&h, &rows, "command_sent");
    let distinct: std::collections::BTreeSet<u64> = sent
        .iter()
        .filter(|c| c.is_finite())
        .map(|c| c.to_bits())
        .collect();
    assert!(
        distinct.len() > 20,
        "only {} distinct commands",
        distinct.len()
    );
    for bits in distinct {
        let c = f64::from_bits(bits);
        assert!(
            words.contains(&set_value(c)),
            "command {c} V never arrived as {}",
            set_value(c) as i16
        );
    }
    // The PID on a ±1 mm, 2 Hz body motion asks for up to about ±0.07 A (kp 69.4 A/m, plus
    // the derivative): ±140 counts or so, both signs, well inside ±1000.
    let signed: Vec<i16> = words.iter().map(|w| *w as i16).collect();
    assert!(signed.iter().any(|v| *v > 100) && signed.iter().any(|v| *v < -100));
    assert!(signed.iter().all(|v| v.abs() <= 400), "{signed:?}");
    // The current read back is the peer's (set value / 10, in 0.01 A).
    let current = column(&h, &rows, "coil_current_a");
    assert!(current.iter().filter(|c| c.is_finite()).count() > rows.len() / 2);
    // Round trips are measured.
    assert!(
        s.link.round_trip_ms.count as u64 == s.link.commands_sent && s.link.round_trip_ms.p50 > 0.0
    );
}

#[test]
fn tcp_startup_writes_mode_and_watchdog_commands_scale_and_shutdown_writes_zero() {
    startup_commands_and_shutdown(false);
}

#[test]
fn rtu_on_a_pty_pair_startup_commands_and_shutdown() {
    startup_commands_and_shutdown(true);
}

#[test]
fn peer_killed_mid_run_falls_back_and_stops_cleanly_with_the_log_complete() {
    if !peers_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let mut peer = start_peer(dir.path(), false, 0.0);
    let record = dir.path().join("laser.csv");
    laser_record(&record, 5.0, None, 0.0);
    let config = aqmd_config(dir.path(), &peer, false, &record, 5.0, "");
    let out = dir.path().join("out");
    let cfg = magdamp_bench::config::load(&config).unwrap();
    let handle =
        std::thread::spawn(move || magdamp_bench::run(&cfg, &out, &mut |_, _| {}).unwrap());
    std::thread::sleep(std::time::Duration::from_millis(1000));
    peer.child.kill().unwrap();
    let report = handle.join().unwrap();
    let s = &report.summary;
    assert!(report.faulted());
    let f = &s.fallbacks[0];
    assert!(f.cause.contains("driver link"), "{}", f.cause);
    assert!(f.time_s > 0.5 && f.time_s < 2.0, "{}", f.time_s);
    assert!(!s.link.zero_confirmed, "nobody was there to confirm zero");
    let (h, rows) = read_log(&dir.path().join("out/log.csv"));
    assert_eq!(rows.len() as u64, f.sample + 1);
    assert_eq!(rows.len() as u64, s.log.rows);
    let n = column(&h, &rows, "n");
    assert!(n.iter().enumerate().all(|(i, v)| *v == i as f64));
    assert_eq!(*column(&h, &rows, "command").last().unwrap(), 0.0);
}

#[test]
fn slow_peer_coalesces_commands_and_the_latency_shows_it() {
    if !peers_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    // 15 ms per request: a write and a current read take about 30 ms, three control periods.
    let peer = start_peer(dir.path(), false, 0.015);
    let record = dir.path().join("laser.csv");
    laser_record(&record, 1.5, None, 0.0);
    let config = aqmd_config(dir.path(), &peer, false, &record, 1.5, "");
    let out = dir.path().join("out");
    let report = run(&config, &out);
    let s = &report.summary;
    assert!(s.completed, "{:?}", s.fallbacks);
    assert!(
        s.link.round_trip_ms.p50 >= 30.0,
        "{:?}",
        s.link.round_trip_ms
    );
    // 150 control ticks; at ~30 ms per command only about 50 can go out: the rest coalesce.
    assert!(s.link.commands_coalesced >= 60, "{:?}", s.link);
    assert!(s.link.commands_sent <= 80, "{:?}", s.link);
    assert_eq!(
        s.link.commands_sent + s.link.commands_coalesced - s.link.keepalives,
        s.link.commands_handed_over,
        "{:?}",
        s.link
    );
    // Nothing queued: the loop never waited, every sample is logged.
    assert_eq!(s.log.rows, 3001);
    assert!(s.link.zero_confirmed);
}

#[test]
fn out_of_range_reading_sends_zero_within_one_control_period() {
    if !peers_available() {
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let peer = start_peer(dir.path(), false, 0.0);
    let record = dir.path().join("laser.csv");
    laser_record(&record, 2.0, Some(0.8), 4.8e-3);
    let config = aqmd_config(
        dir.path(),
        &peer,
        false,
        &record,
        2.0,
        "max_displacement = \"4 mm\"\n",
    );
    let out = dir.path().join("out");
    let report = run(&config, &out);
    let s = &report.summary;
    let f = &s.fallbacks[0];
    assert!(f.cause.contains("out of range"), "{}", f.cause);
    assert!((f.time_s - 0.8).abs() < 1e-9);
    let off = f.coil_off_after_ms.expect("zero confirmed");
    assert!(
        off <= 10.0,
        "coil off {off} ms after the reading; the control period is 10 ms"
    );
    let w = peer.writes();
    let last = w.last().unwrap();
    assert_eq!((last.register, last.value), (REG_SET_VALUE, 0));
}
