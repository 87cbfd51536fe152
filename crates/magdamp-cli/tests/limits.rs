//! Bounds of the command line and results that are not numbers: each refused or failed with a
//! clear message, never a panic, an abort or a success that reports "inf". Sweeps refuse what
//! would run for hours or spawn thousands of threads, and two sweeps never write into one
//! directory at once.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn magdamp(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_magdamp"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn a_run_whose_metrics_overflow_is_a_failed_run_not_a_success() {
    let dir = tempfile::tempdir().unwrap();
    // Every state stays finite (1e300 m), but not its square.
    std::fs::write(
        dir.path().join("huge.toml"),
        "preset = \"paper\"\n[simulation]\nduration = \"1 s\"\n[road]\nkind = \"sine\"\namplitude = \"1e300 m\"\nfrequency = \"2 Hz\"\n",
    )
    .unwrap();
    let o = magdamp(&["run", "huge.toml", "--out", "out"], dir.path());
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains(
            "the run's metrics are not finite: the body displacement's RMS or range overflowed"
        ),
        "{}",
        stderr(&o)
    );
    assert!(!dir.path().join("out/summary.json").exists());
    assert!(!dir.path().join("out/timeseries.csv").exists());
}

#[test]
fn seed_and_point_counts_beyond_their_bounds_are_refused_with_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    for args in [
        vec![
            "tune",
            "bench",
            "--out",
            "o",
            "--seeds",
            "18446744073709551615",
        ],
        vec!["tune", "bench", "--out", "o", "--seeds", "0"],
        vec!["controllers", "bench", "--out", "o", "--seeds", "100000"],
        vec![
            "linear",
            "paper",
            "--out",
            "o",
            "--points",
            "18446744073709551615",
        ],
        vec!["linear", "paper", "--out", "o", "--points", "1000000000"],
        vec!["linear", "paper", "--out", "o", "--points", "0"],
        vec!["paper", "--out", "o", "--seeds", "18446744073709551615"],
    ] {
        let o = magdamp(&args, dir.path());
        let flag = args[args.len() - 2];
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(flag), "{args:?}: {}", stderr(&o));
        assert!(!stderr(&o).contains("panicked"), "{args:?}: {}", stderr(&o));
        // `--points 0` is about the number of points, not a frequency.
        assert!(
            !stderr(&o).contains("frequency"),
            "{args:?}: {}",
            stderr(&o)
        );
    }
}

#[test]
fn a_second_sweep_into_a_directory_in_use_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("long.toml"),
        "base = \"paper\"\nseeds = 200\n[set]\nsimulation.duration = \"1 s\"\n[axes]\nmagnet.turns = [100, 200, 400, 800]\n",
    )
    .unwrap();
    let mut first = Command::new(env!("CARGO_BIN_EXE_magdamp"))
        .args([
            "sweep",
            "long.toml",
            "--out",
            "out",
            "--overwrite",
            "--threads",
            "1",
        ])
        .current_dir(dir.path())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the first one is running (its runs.csv has rows).
    let csv = dir.path().join("out/runs.csv");
    let start = Instant::now();
    while std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count()) < 3 {
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "the first sweep did not start"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    let second = magdamp(
        &["sweep", "long.toml", "--out", "out", "--overwrite"],
        dir.path(),
    );
    let still_running = first.try_wait().unwrap().is_none();
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(
        still_running,
        "the first sweep ended too early for the test"
    );
    assert_eq!(second.status.code(), Some(2), "{}", stderr(&second));
    assert!(
        stderr(&second).contains("another sweep is writing into it"),
        "{}",
        stderr(&second)
    );
}

#[test]
fn thread_counts_beyond_eight_per_core_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("s.toml"),
        "base = \"paper\"\n[axes]\nmagnet.turns = [100, 200]\n",
    )
    .unwrap();
    let o = magdamp(
        &["sweep", "s.toml", "--check", "--threads", "100000"],
        dir.path(),
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--threads"), "{}", stderr(&o));
    assert!(stderr(&o).contains("per core"), "{}", stderr(&o));
}

#[test]
fn a_grid_past_ten_million_points_is_refused_at_once() {
    let dir = tempfile::tempdir().unwrap();
    // 1000 × 1000 × 1000 = 1e9 points.
    std::fs::write(
        dir.path().join("huge.toml"),
        "base = \"paper\"\n[axes]\nmagnet.turns = { from = 100, to = 1099, points = 1000 }\n\
         coil.resistance = { from = \"1 ohm\", to = \"100 ohm\", points = 1000 }\n\
         vehicle.sprung_mass = { from = \"200 kg\", to = \"400 kg\", points = 1000 }\n",
    )
    .unwrap();
    // Refused from the axes' sizes, not after reading a billion scenarios (hours).
    let o = magdamp(&["sweep", "huge.toml", "--check"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("10000000"), "{}", stderr(&o));
}

#[test]
fn a_repeated_value_on_a_long_axis_is_found() {
    let dir = tempfile::tempdir().unwrap();
    // 200 000 distinct values, the last one a repeat: refused, naming the value (one pass
    // with a set; the speed is measured, not asserted: see the report).
    let mut values: Vec<String> = (0..200_000)
        .map(|i| format!("\"{} kg\"", 200 + i))
        .collect();
    values.push("\"200 kg\"".into());
    std::fs::write(
        dir.path().join("dup.toml"),
        format!(
            "base = \"paper\"\n[axes]\nvehicle.sprung_mass = [{}]\n",
            values.join(", ")
        ),
    )
    .unwrap();
    let o = magdamp(&["sweep", "dup.toml", "--check"], dir.path());
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("appears twice"), "{}", stderr(&o));
}
