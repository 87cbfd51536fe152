//! Bounds of the command line and results that are not numbers: each refused or failed with a
//! clear message, never a panic, an abort or a success that reports "inf".

use std::process::{Command, Output};

fn magdamp(args: &[&str], dir: &std::path::Path) -> Output {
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
        stderr(&o).contains("statistics is not finite"),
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
