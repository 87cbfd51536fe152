//! `magdamp sweep` through the real binary: rows equal single `magdamp run`s bit for bit, shards
//! merged equal the unsharded sweep, a sweep killed and resumed equals an uninterrupted one, a
//! failing variant becomes an error row, 1 and 2 threads agree, and bad sweep files are refused
//! before anything runs.

mod common;

use common::{column, csv_lines, magdamp, read_rows, spawn_sweep, wait_for_lines, write};
use predicates::prelude::PredicateBooleanExt;
use serde_json::Value;
use std::fs;
use std::path::Path;
use tempfile::TempDir;

fn sweep(spec: &Path, out: &Path, extra: &[&str]) {
    magdamp()
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(extra)
        .assert()
        .success();
}

fn same_files(a: &Path, b: &Path, files: &[&str]) {
    for f in files {
        let (x, y) = (fs::read(a.join(f)).unwrap(), fs::read(b.join(f)).unwrap());
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

const ALL_FILES: [&str; 4] = ["sweep.json", "runs.csv", "runs.parquet", "summary.json"];

#[test]
fn rows_equal_single_runs_of_the_same_variant_files_bit_for_bit() {
    let tmp = TempDir::new().unwrap();
    // A road kind set in [set] (the preset's white noise is replaced whole), a list axis of
    // strings, a quantity range and two seeds.
    let spec = write(
        tmp.path(),
        "spec.toml",
        r#"
base = "paper"
seeds = 2
[set]
simulation.duration = "1 s"
road.kind = "iso8608"
road.speed = "10 m/s"
[axes]
road.class = ["B", "D"]
magnet.static_gap = { from = "12 mm", to = "18 mm", points = 2 }
"#,
    );
    let out = tmp.path().join("out");
    sweep(&spec, &out, &[]);
    let (header, rows) = read_rows(&out.join("runs.csv"));
    assert_eq!(rows.len(), 8);
    let metrics = [
        ("body_disp_m", "rms"),
        ("body_disp_m", "peak"),
        ("body_disp_m", "trough"),
        ("body_disp_m", "peak_to_valley"),
        ("body_acc_m_s2", "rms"),
        ("body_acc_m_s2", "peak"),
        ("deflection_m", "rms"),
        ("tire_force_n", "rms"),
        ("tire_force_n", "peak_to_valley"),
    ];
    let mut seeds_seen = Vec::new();
    for row in &rows {
        let class = &row[column(&header, "road.class")];
        let gap_m: f64 = row[column(&header, "magnet.static_gap")].parse().unwrap();
        let seed = &row[column(&header, "seed")];
        assert_eq!(row[column(&header, "status")], "ok");
        seeds_seen.push(seed.clone());
        // The variant file a user would write by hand.
        let gap = if gap_m == 0.012 { "12 mm" } else { "18 mm" };
        let variant = format!(
            "preset = \"paper\"\n[simulation]\nduration = \"1 s\"\nseed = {seed}\n\
             [magnet]\nstatic_gap = \"{gap}\"\n\
             [road]\nkind = \"iso8608\"\nclass = \"{class}\"\nspeed = \"10 m/s\"\n"
        );
        let file = write(tmp.path(), "variant.toml", &variant);
        let run_dir = tmp.path().join("single");
        magdamp()
            .arg("run")
            .arg(&file)
            .arg("--out")
            .arg(&run_dir)
            .assert()
            .success();
        let summary: Value =
            serde_json::from_str(&fs::read_to_string(run_dir.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["seed"].to_string(), *seed);
        for (q, s) in metrics {
            let single = summary["whole"][q][s].as_f64().unwrap();
            let swept: f64 = row[column(&header, &format!("{q}.{s}"))].parse().unwrap();
            assert_eq!(
                single.to_bits(),
                swept.to_bits(),
                "{q}.{s} of class {class}, gap {gap}, seed {seed}: run {single:e}, sweep {swept:e}"
            );
        }
        for (block, k) in [
            ("power_w", "mean_electrical"),
            ("power_w", "mean_coil_loss"),
            ("comfort", "wk_rms_m_s2"),
            ("comfort", "vdv_m_s1_75"),
        ] {
            let single = summary[block][k].as_f64().unwrap();
            let swept: f64 = row[column(&header, &format!("{block}.{k}"))]
                .parse()
                .unwrap();
            assert_eq!(single.to_bits(), swept.to_bits(), "{block}.{k}");
        }
    }
    // seeds = 2: the preset's seed 1, then 2, for every point.
    assert_eq!(seeds_seen, ["1", "2", "1", "2", "1", "2", "1", "2"]);
}

const STUDY: &str = r#"
base = "paper"
seeds = 3
[set]
simulation.duration = "0.5 s"
[axes]
magnet.turns = [100, 400, 1600]
controller.kp = { from = -1000, to = 0, points = 3 }
"#;

#[test]
fn shards_merged_equal_the_unsharded_sweep_byte_for_byte() {
    let tmp = TempDir::new().unwrap();
    let spec = write(tmp.path(), "study.toml", STUDY);
    let whole = tmp.path().join("whole");
    sweep(&spec, &whole, &[]);
    let mut shards = Vec::new();
    for i in 0..4 {
        let d = tmp.path().join(format!("shard{i}"));
        sweep(&spec, &d, &["--shard", &format!("{i}/4")]);
        assert!(
            !d.join("summary.json").exists(),
            "a shard has no summary of its own"
        );
        shards.push(d);
    }
    // Given in any order.
    let merged = tmp.path().join("merged");
    magdamp()
        .args(["sweep", "merge"])
        .args([&shards[2], &shards[0], &shards[3], &shards[1]])
        .arg("--out")
        .arg(&merged)
        .assert()
        .success();
    same_files(&whole, &merged, &ALL_FILES);
    let (_, rows) = read_rows(&whole.join("runs.csv"));
    assert_eq!(rows.len(), 27);

    // A missing shard is named.
    let partial = tmp.path().join("partial");
    let out = magdamp()
        .args(["sweep", "merge"])
        .args([&shards[0], &shards[1], &shards[3]])
        .arg("--out")
        .arg(&partial)
        .assert()
        .failure()
        .get_output()
        .stderr
        .clone();
    let msg = String::from_utf8_lossy(&out);
    assert!(msg.contains("2/4"), "{msg}");
}

#[test]
fn one_and_two_threads_give_identical_files() {
    let tmp = TempDir::new().unwrap();
    let spec = write(tmp.path(), "study.toml", STUDY);
    let (one, two) = (tmp.path().join("one"), tmp.path().join("two"));
    sweep(&spec, &one, &["--threads", "1"]);
    sweep(&spec, &two, &["--threads", "2"]);
    same_files(&one, &two, &ALL_FILES);
    // RAYON_NUM_THREADS is honoured when --threads is not given.
    let env = tmp.path().join("env");
    magdamp()
        .env("RAYON_NUM_THREADS", "2")
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&env)
        .assert()
        .success()
        .stdout(predicates::str::contains("on 2 threads"));
    same_files(&one, &env, &ALL_FILES);
}

#[test]
fn killed_then_resumed_equals_uninterrupted() {
    let tmp = TempDir::new().unwrap();
    let spec = write(
        tmp.path(),
        "long.toml",
        r#"
base = "paper"
seeds = 100
[set]
simulation.duration = "1 s"
[axes]
magnet.turns = [100, 200, 400, 800, 1600, 3200]
"#,
    );
    let total = 600;
    let whole = tmp.path().join("whole");
    sweep(&spec, &whole, &["--threads", "2"]);

    let killed = tmp.path().join("killed");
    let mut child = spawn_sweep(&spec, &killed, false);
    let csv = killed.join("runs.csv");
    wait_for_lines(&csv, 30);
    child.kill().unwrap(); // SIGKILL: no chance to tidy up
    child.wait().unwrap();
    let rows_at_kill = csv_lines(&csv) - 1;
    assert!(
        rows_at_kill >= 29 && rows_at_kill < total,
        "the kill must land mid-sweep: {rows_at_kill} of {total} rows were written"
    );
    assert!(!killed.join("summary.json").exists());
    // A torn last line, as a kill during a write leaves it.
    let mut bytes = fs::read(&csv).unwrap();
    bytes.extend_from_slice(b"99999,7,0.01");
    fs::write(&csv, bytes).unwrap();

    // Without --resume the directory is refused, not overwritten: bad input, exit 2.
    magdamp()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&killed)
        .assert()
        .code(2)
        .stderr(predicates::str::contains("--resume"));

    magdamp()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&killed)
        .args(["--resume", "--threads", "2"])
        .assert()
        .success()
        .stdout(predicates::str::contains("resumed"));
    same_files(&whole, &killed, &ALL_FILES);
    let (_, rows) = read_rows(&killed.join("runs.csv"));
    let runs: Vec<String> = rows.iter().map(|r| r[0].clone()).collect();
    let expected: Vec<String> = (0..total).map(|r| r.to_string()).collect();
    assert_eq!(runs, expected, "every run once, in order");

    // Resuming a finished sweep changes nothing.
    magdamp()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&killed)
        .arg("--resume")
        .assert()
        .success();
    same_files(&whole, &killed, &ALL_FILES);

    // A changed sweep file is not resumed into the old directory.
    let changed = write(
        tmp.path(),
        "long.toml",
        &fs::read_to_string(&spec).unwrap().replace("3200", "6400"),
    );
    magdamp()
        .arg("sweep")
        .arg(&changed)
        .arg("--out")
        .arg(&killed)
        .arg("--resume")
        .assert()
        .failure()
        .stderr(predicates::str::contains("another sweep"));
}

#[test]
fn failing_variants_become_error_rows_and_the_rest_complete() {
    let tmp = TempDir::new().unwrap();
    let spec = write(
        tmp.path(),
        "fail.toml",
        r#"
base = "paper"
seeds = 2
[set]
simulation.duration = "0.2 s"
[axes]
# 4 mm: statically unstable (rejected by the model); 10000 N/(mm/s): RK4 diverges at 0.1 ms.
magnet.static_gap = ["4 mm", "15 mm"]
damper.damping = ["10 N/(mm/s)", "10000 N/(mm/s)"]
"#,
    );
    let out = tmp.path().join("out");
    magdamp()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .assert()
        .success()
        .stdout(predicates::str::contains("(6 errors)"));
    let (header, rows) = read_rows(&out.join("runs.csv"));
    let (status, error) = (column(&header, "status"), column(&header, "error"));
    let rms = column(&header, "body_disp_m.rms");
    assert_eq!(rows.len(), 8);
    for row in &rows {
        let point: u64 = row[1].parse().unwrap();
        match point {
            0 | 1 => {
                assert_eq!(row[status], "error");
                assert!(row[error].contains("statically unstable"), "{row:?}");
                assert!(row[rms].is_empty());
            }
            3 => {
                assert_eq!(row[status], "error");
                assert!(row[error].contains("diverged"), "{row:?}");
            }
            _ => {
                assert_eq!(row[status], "ok");
                assert!(row[error].is_empty());
                assert!(row[rms].parse::<f64>().unwrap() > 0.0);
            }
        }
    }
    let summary: Value =
        serde_json::from_str(&fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["errors"], 6);
    assert_eq!(summary["runs"], 8);
    // Only the point that ran cleanly can be best.
    assert_eq!(summary["best"]["body_disp_m.rms"]["point"], 2);
    assert!(out.join("runs.parquet").is_file());
}

fn refused(spec_text: &str, key: &str) {
    let tmp = TempDir::new().unwrap();
    let spec = write(tmp.path(), "bad.toml", spec_text);
    let out = tmp.path().join("out");
    let assert = magdamp()
        .arg("sweep")
        .arg(&spec)
        .arg("--out")
        .arg(&out)
        .assert()
        .code(2);
    let msg = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(msg.contains(key), "the message must name {key}: {msg}");
    assert!(!msg.contains("panicked"), "{msg}");
    assert!(!out.join("runs.csv").exists(), "nothing may run: {msg}");
}

#[test]
fn bad_sweep_files_are_refused_before_anything_runs_naming_the_key() {
    let head = "base = \"paper\"\n[axes]\n";
    refused(&format!("{head}magnet.turnz = [1, 2]\n"), "magnet.turnz");
    refused(
        &format!("{head}magnet.static_gap = [\"12 mm\", \"3 kg\"]\n"),
        "magnet.static_gap",
    );
    refused(
        &format!("{head}magnet.static_gap = {{ from = \"10 mm\", to = 20, points = 3 }}\n"),
        "axes.magnet.static_gap.to",
    );
    refused(
        &format!("{head}controller.kp = {{ from = 1, to = 2 }}\n"),
        "axes.controller.kp.points",
    );
    refused(&format!("{head}road.class = [\"C\"]\n"), "road.class");
    refused(&format!("{head}simulation.seed = [1, 2]\n"), "seeds");
    refused("base = \"nope\"\n[axes]\nmagnet.turns = [1]\n", "base");
    // A sweep with no [axes] is a Monte Carlo of its base (tests/input.rs), not an error.
    refused(&format!("seed = 3\n{head}magnet.turns = [1]\n"), "seed");
    refused(
        &format!("samples = 5\n{head}magnet.turns = [1, 2]\n"),
        "samples",
    );
    // A key that only one grid point gets wrong: kind "sine" has no class.
    refused(
        "base = \"paper\"\n[set]\nroad.speed = \"1 m/s\"\nroad.class = \"C\"\n[axes]\nroad.kind = [\"iso8608\", \"sine\"]\n",
        "grid point 1 (road.kind = \"sine\"): road.",
    );
}

#[test]
fn sampled_sweeps_draw_the_same_points_every_time() {
    let tmp = TempDir::new().unwrap();
    let spec = write(
        tmp.path(),
        "sample.toml",
        r#"
base = "paper"
samples = 5
sample_seed = 7
[set]
simulation.duration = "0.2 s"
[axes]
magnet.turns = { from = 100, to = 1000, points = 10 }
controller.kd = { from = 1, to = 1000, points = 4, scale = "log" }
"#,
    );
    let (a, b) = (tmp.path().join("a"), tmp.path().join("b"));
    sweep(&spec, &a, &[]);
    sweep(&spec, &b, &["--threads", "1"]);
    same_files(&a, &b, &ALL_FILES);
    let (header, rows) = read_rows(&a.join("runs.csv"));
    assert_eq!(rows.len(), 5);
    let points: Vec<u64> = rows.iter().map(|r| r[1].parse().unwrap()).collect();
    assert!(points.windows(2).all(|w| w[0] < w[1]), "{points:?}");
    assert!(points.iter().all(|p| *p < 40));
    let kd = column(&header, "controller.kd");
    for r in &rows {
        let v: f64 = r[kd].parse().unwrap();
        assert!(
            [1.0, 10.0, 100.0, 1000.0].contains(&v),
            "log range value {v}"
        );
    }
}

#[test]
fn the_example_sweep_file_reads_and_plans() {
    let example = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/coil_sweep.toml");
    magdamp()
        .arg("sweep")
        .arg(&example)
        .arg("--check")
        .assert()
        .success()
        .stdout(predicates::str::contains(
            "60 grid points, 8 seeds each: 480 runs",
        ))
        .stdout(predicates::str::contains("--shard").not());
    magdamp()
        .arg("sweep")
        .arg(&example)
        .args(["--check", "--shard", "1/4"])
        .assert()
        .success()
        .stdout(predicates::str::contains("shard 1/4: 120 runs"));
}
