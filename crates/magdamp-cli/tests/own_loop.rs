//! `magdamp linear` on the scenario's own loop, with the real binary: its stationary RMS against
//! long `magdamp run`s of the same scenario, its files and what it prints, and the controllers it
//! refuses to analyse because they have no linear form.

use assert_cmd::Command;
use serde_json::Value;
use std::fs;
use std::path::PathBuf;
use tempfile::TempDir;

fn magdamp() -> Command {
    Command::cargo_bin("magdamp").unwrap()
}

fn repo_file(path: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(path)
        .to_string_lossy()
        .into_owned()
}

fn linear(scenario: &str, extra: &[&str]) -> (TempDir, String) {
    let dir = TempDir::new().unwrap();
    let out = magdamp()
        .arg("linear")
        .arg(scenario)
        .args(extra)
        .arg("--out")
        .arg(dir.path())
        .assert()
        .success();
    let stdout = String::from_utf8(out.get_output().stdout.clone()).unwrap();
    (dir, stdout)
}

fn json(path: PathBuf) -> Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// Three 600-s runs of a PID in force mode on an ISO 8608 class C road (1800 s of road, about 1500
/// correlation times of the slowest well-damped mode), mean square over the seeds, against the
/// closed-loop Lyapunov RMS that `magdamp linear` prints: within 3 % for body displacement,
/// acceleration, deflection and tyre load. The passive answer is more than 10 % away from the
/// runs, so the check tells the loops apart.
#[test]
fn own_loop_rms_matches_long_runs_of_the_binary() {
    let scenario = repo_file("tests/control/pid_force_iso.toml");
    let (dir, _) = linear(&scenario, &[]);
    let own = json(dir.path().join("own_loop.json"));
    assert_eq!(own["status"], "linear");
    let rms = &own["stationary_rms"];
    let keys = [
        ("body_disp_m", "body_disp_m"),
        ("body_acc_m_s2", "body_acc_m_s2"),
        ("deflection_m", "deflection_m"),
        ("tire_force_n", "tire_force_n"),
    ];
    let mut ms = [0.0; 4];
    let seeds = 3;
    for seed in 1..=seeds {
        let run = TempDir::new().unwrap();
        magdamp()
            .args([
                "run",
                &scenario,
                "--set",
                "simulation.duration=\"600 s\"",
                "--seed",
            ])
            .arg(seed.to_string())
            .arg("--out")
            .arg(run.path())
            .assert()
            .success();
        let s = json(run.path().join("summary.json"));
        for (k, (_, run_key)) in keys.iter().enumerate() {
            let v = s["whole"][run_key]["rms"].as_f64().unwrap();
            ms[k] += v * v / seeds as f64;
        }
    }
    for (k, (key, _)) in keys.iter().enumerate() {
        let lin = rms["closed"][key].as_f64().unwrap();
        let passive = rms["passive"][key].as_f64().unwrap();
        let sim = ms[k].sqrt();
        let err = (lin / sim - 1.0).abs();
        assert!(
            err < 0.03,
            "{key}: closed-loop Lyapunov {lin:.6e}, runs {sim:.6e} ({:.2} %)",
            100.0 * err
        );
        assert!(
            (passive / sim - 1.0).abs() > 0.1,
            "{key}: the passive answer {passive:.6e} is as close as the loop's"
        );
    }
}

#[test]
fn own_loop_files_and_summary() {
    let (dir, stdout) = linear(&repo_file("tests/control/pid_force_iso.toml"), &[]);
    for f in [
        "own_loop.json",
        "loop_step.csv",
        "loop_frequency_response.csv",
        "loop_bode.svg",
        "loop_bode.png",
        "loop_step.svg",
        "loop_step.png",
    ] {
        assert!(dir.path().join(f).is_file(), "{f} missing");
    }
    let own = json(dir.path().join("own_loop.json"));
    assert_eq!(own["kind"], "pid");
    assert_eq!(own["stable"], true);
    let m = &own["margins"];
    assert!(m["gain_margin"]["margin"].as_f64().unwrap() > 1.0);
    assert!(m["phase_margin"]["margin"].as_f64().unwrap() > 0.0);
    for needle in [
        "scenario's own loop (pid, sampled every 2 ms)",
        "gain margin",
        "phase margin",
        "stationary RMS, pid loop vs passive",
        "reduction",
    ] {
        assert!(stdout.contains(needle), "{needle:?} not in:\n{stdout}");
    }
    let step = fs::read_to_string(dir.path().join("loop_step.csv")).unwrap();
    assert!(
        step.starts_with("response,time_s,loop_body_disp_m,"),
        "{step:.200}"
    );
    assert!(step.contains("\nforce_impulse,"));
    // Unwrapped phase: no jump of more than 180° between neighbouring frequencies.
    let fr = fs::read_to_string(dir.path().join("loop_frequency_response.csv")).unwrap();
    let mut lines = fr.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "loop_body_acc_phase_deg")
        .unwrap();
    let phases: Vec<f64> = lines
        .map(|l| l.split(',').nth(col).unwrap().parse().unwrap())
        .collect();
    assert!(phases.windows(2).all(|w| (w[1] - w[0]).abs() < 180.0));
}

/// The paper's 100-turn coil cannot follow what a PID with these gains asks: the summary says
/// that the run saturates, so that nobody mistakes the linear RMS for the run's.
#[test]
fn saturation_is_named() {
    let (_, stdout) = linear(&repo_file("tests/control/pid_coil_iso.toml"), &[]);
    assert!(stdout.contains("the run saturates"), "{stdout}");
}

/// A constant command is no feedback law: the loop is not analysed and the reason is printed;
/// no loop figures are drawn for a loop that was not analysed.
#[test]
fn controller_without_a_linear_form_is_named_not_analysed() {
    let (dir, stdout) = linear(
        "paper",
        &[
            "--set",
            "controller.kind=\"constant\"",
            "--set",
            "controller.value=0.1",
        ],
    );
    assert!(
        stdout.contains("scenario's own loop (constant): not analysed"),
        "{stdout}"
    );
    let own = json(dir.path().join("own_loop.json"));
    assert_eq!(own["status"], "not_linear");
    assert!(!dir.path().join("loop_bode.png").exists());
}

#[test]
fn passive_scenario_loop_is_the_plant() {
    let (dir, stdout) = linear("paper", &["--set", "controller.kind=\"passive\""]);
    assert!(stdout.contains("passive (open)"), "{stdout}");
    let own = json(dir.path().join("own_loop.json"));
    assert!(own["margins"].is_null());
}
