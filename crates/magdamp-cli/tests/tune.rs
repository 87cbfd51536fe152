//! `magdamp tune` with the real binary: from a poor start it finds skyhook gains at least as good
//! as the hand-chosen ones on its own objective (checked with independent `magdamp run`s), and the
//! tuned scenario it writes runs and reproduces the reported objective.

use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::{Path, PathBuf};
use tempfile::TempDir;

fn magdamp() -> Command {
    Command::cargo_bin("magdamp").unwrap()
}

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// RMS body acceleration of `magdamp run` on scenario `text` with `{seed}` replaced by `seed`.
fn run_body_acc(dir: &Path, name: &str, text: &str, seed: u64) -> f64 {
    let path = dir.join(format!("{name}_{seed}.toml"));
    fs::write(&path, text.replace("{seed}", &seed.to_string())).unwrap();
    let out = dir.join(format!("{name}_{seed}"));
    magdamp()
        .arg("run")
        .arg(&path)
        .arg("--out")
        .arg(&out)
        .assert()
        .success();
    json(&out.join("summary.json"))["whole"]["body_acc_m_s2"]["rms"]
        .as_f64()
        .unwrap()
}

#[test]
fn tune_beats_the_hand_chosen_skyhook_gain_from_a_poor_start() {
    let dir = TempDir::new().unwrap();
    let scenario = repo().join("tests/control/skyhook_iso_c.toml");
    let out = dir.path().join("tune");
    magdamp()
        .arg("tune")
        .arg(&scenario)
        .args([
            "--objective",
            "body-acc",
            "--seeds",
            "2",
            "--start",
            "sky_damping=100",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    let report = json(&out.join("tune.json"));
    let tuned = report["tuned"]["result"]["objective"].as_f64().unwrap();
    let start = report["start"]["result"]["objective"].as_f64().unwrap();

    // The hand-chosen gain (6000 N·s/m, the scenario's) on the same seeds, by independent runs.
    let hand_text = "preset = \"paper\"\n[simulation]\nduration = \"20 s\"\nseed = {seed}\n\
         [vehicle]\ntire_liftoff = true\n[driver]\nmode = \"force\"\nmax_force = \"2 kN\"\n\
         [road]\nkind = \"iso8608\"\nclass = \"C\"\nspeed = \"10 m/s\"\n\
         [controller]\nkind = \"skyhook\"\nsky_damping = 6000\n";
    let hand: f64 = [1u64, 2]
        .iter()
        .map(|&s| run_body_acc(dir.path(), "hand", hand_text, s))
        .sum::<f64>()
        / 2.0;
    assert!(
        tuned <= hand,
        "tuned {tuned} m/s² is worse than the hand-chosen gain's {hand} m/s²"
    );
    assert!(tuned < start, "tuned {tuned} not below the start {start}");

    // history.csv: one row per evaluation, with the parameter column.
    let history = fs::read_to_string(out.join("history.csv")).unwrap();
    let mut lines = history.lines();
    assert!(lines
        .next()
        .unwrap()
        .starts_with("evaluation,sky_damping,objective"));
    assert_eq!(
        lines.count() as u64,
        report["evaluations"].as_u64().unwrap()
    );

    // The tuned scenario runs and gives the reported per-seed objective (seed 1 is its own seed).
    let run_out = dir.path().join("rerun");
    magdamp()
        .arg("run")
        .arg(out.join("tuned.toml"))
        .arg("--out")
        .arg(&run_out)
        .assert()
        .success();
    let rerun = json(&run_out.join("summary.json"))["whole"]["body_acc_m_s2"]["rms"]
        .as_f64()
        .unwrap();
    let seed1 = report["tuned"]["result"]["objective_per_seed"][0]
        .as_f64()
        .unwrap();
    assert!(
        (rerun - seed1).abs() <= 1e-12 * seed1,
        "tuned.toml gives {rerun}, tune reported {seed1}"
    );
}

#[test]
fn tune_rejects_what_it_cannot_tune() {
    let dir = TempDir::new().unwrap();
    let passive = dir.path().join("passive.toml");
    fs::write(
        &passive,
        "preset = \"paper\"\n[controller]\nkind = \"passive\"\n",
    )
    .unwrap();
    for (args, needle) in [
        (
            vec![passive.to_str().unwrap().to_string()],
            "no gains to tune",
        ),
        (
            vec!["paper".into(), "--start".into(), "kx=1".into()],
            "not a tuned parameter",
        ),
        (
            vec!["paper".into(), "--max-deflection".into(), "3 N".into()],
            "--max-deflection",
        ),
    ] {
        let out = dir.path().join("out");
        let a = magdamp()
            .arg("tune")
            .args(&args)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(needle), "{args:?}: {err}");
        assert!(!out.join("tune.json").exists());
    }
}

#[test]
fn controllers_writes_the_comparison_on_shared_seeds() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("cmp");
    magdamp()
        .args([
            "controllers",
            "paper",
            "--seeds",
            "2",
            "--iterations",
            "6",
            "--out",
        ])
        .arg(&out)
        .assert()
        .success();
    for f in [
        "comparison.csv",
        "comparison.md",
        "comparison.json",
        "controllers.svg",
        "controllers.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let report = json(&out.join("comparison.json"));
    let entries = report["entries"].as_array().unwrap();
    let kinds: Vec<&str> = entries
        .iter()
        .map(|e| e["kind"].as_str().unwrap())
        .collect();
    assert_eq!(
        kinds,
        [
            "passive",
            "pid",
            "skyhook",
            "groundhook",
            "hybrid",
            "lqr",
            "hybrid"
        ]
    );
    assert_eq!(entries[0]["reduction_percent"]["body_acc"], 0.0);
    // The tuned hybrid starts from the hand-chosen hybrid, so it is no worse on its objective.
    let acc = |i: usize| entries[i]["metrics"]["body_acc_rms_m_s2"].as_f64().unwrap();
    assert!(
        acc(6) <= acc(4),
        "tuned {} > hand-chosen {}",
        acc(6),
        acc(4)
    );
    // The passive row equals an independent `magdamp run` of the passive scenario (seed 1 and 2).
    let passive_text =
        "preset = \"paper\"\n[simulation]\nseed = {seed}\n[controller]\nkind = \"passive\"\n";
    let p: Vec<f64> = [1u64, 2]
        .iter()
        .map(|&s| run_body_acc(dir.path(), "passive", passive_text, s))
        .collect();
    let per_seed = &entries[0]["metrics"]["body_acc_rms_per_seed_m_s2"];
    for (k, v) in p.iter().enumerate() {
        assert!((per_seed[k].as_f64().unwrap() - v).abs() <= 1e-12 * v);
    }
    // CSV rows carry the same numbers.
    let csv = fs::read_to_string(out.join("comparison.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8);
    let second: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    assert_eq!(second[1], "pid");
    // (serde_json parses without exact float round trip: allow an ulp or two.)
    assert!((second[2].parse::<f64>().unwrap() - acc(1)).abs() <= 1e-14 * acc(1));
}
