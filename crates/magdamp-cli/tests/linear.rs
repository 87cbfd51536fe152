//! `magdamp linear` against the nonlinear simulator: the frequency response it writes matches the
//! steady-state amplitude of `magdamp run` on small sine roads within 1 %, passive (with the
//! hybrid magnet's negative stiffness) and with the LQR loop closed; and its files are complete.

use assert_cmd::Command;
use serde_json::Value;
use std::collections::HashMap;
use std::fs;
use std::path::Path;
use tempfile::TempDir;

fn magdamp() -> Command {
    Command::cargo_bin("magdamp").unwrap()
}

/// The paper's car on a sine road; `extra` is appended (controller, driver overrides).
fn scenario(amplitude: &str, frequency: f64, extra: &str) -> String {
    format!(
        "name = \"sine\"\npreset = \"paper\"\n[simulation]\nduration = \"30 s\"\n\
         [vehicle]\ntire_liftoff = false\n\
         [road]\nkind = \"sine\"\namplitude = \"{amplitude}\"\nfrequency = {frequency}\n{extra}"
    )
}

/// `(loop, input, output, f) -> magnitude` from `frequency_response.csv`.
fn read_response(path: &Path) -> HashMap<(String, String, String, String), f64> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "loop,input,output,frequency_hz,magnitude,magnitude_db,phase_deg,unit"
    );
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            let freq: f64 = f[3].parse().unwrap();
            (
                (
                    f[0].to_string(),
                    f[1].to_string(),
                    f[2].to_string(),
                    format!("{freq}"),
                ),
                f[4].parse().unwrap(),
            )
        })
        .collect()
}

/// Columns of a `timeseries.csv` by name.
fn read_columns(path: &Path) -> HashMap<String, Vec<f64>> {
    let text = fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(String::from).collect();
    let mut cols: Vec<Vec<f64>> = vec![Vec::new(); header.len()];
    for l in lines {
        for (j, v) in l.split(',').enumerate() {
            cols[j].push(v.parse().unwrap());
        }
    }
    header.into_iter().zip(cols).collect()
}

/// Amplitude of the component at `f` over the last `periods` whole periods.
fn amplitude(t: &[f64], y: &[f64], f: f64, periods: usize) -> f64 {
    let dt = t[1] - t[0];
    let n = (1.0 / (f * dt)).round() as usize * periods;
    let start = t.len() - 1 - n;
    let (mut re, mut im) = (0.0, 0.0);
    for k in start..start + n {
        let w = 2.0 * std::f64::consts::PI * f * t[k];
        re += y[k] * w.sin();
        im += y[k] * w.cos();
    }
    2.0 * (re * re + im * im).sqrt() / n as f64
}

fn check(loop_name: &str, amp_m: f64, amp_text: &str, extra: &str) {
    let dir = TempDir::new().unwrap();
    let freqs = [0.5, 1.25, 5.0];
    // The linear analysis of the scenario (its frequency does not matter to it).
    let lin_scenario = dir.path().join("lin.toml");
    fs::write(&lin_scenario, scenario(amp_text, 1.0, extra)).unwrap();
    let mut cmd = magdamp();
    cmd.arg("linear")
        .arg(&lin_scenario)
        .arg("--out")
        .arg(dir.path().join("lin"));
    for f in freqs {
        cmd.arg("--at").arg(f.to_string());
    }
    cmd.assert().success();
    let h = read_response(&dir.path().join("lin/frequency_response.csv"));
    for f in freqs {
        let path = dir.path().join(format!("sine_{f}.toml"));
        fs::write(&path, scenario(amp_text, f, extra)).unwrap();
        let out = dir.path().join(format!("run_{f}"));
        magdamp()
            .arg("run")
            .arg(&path)
            .arg("--out")
            .arg(&out)
            .assert()
            .success();
        let cols = read_columns(&out.join("timeseries.csv"));
        let t = &cols["t_s"];
        for (output, column) in [
            ("body_acc", "body_acc_m_s2"),
            ("deflection", "deflection_m"),
            ("tire_load", "tire_force_n"),
        ] {
            let key = (
                loop_name.to_string(),
                "road".to_string(),
                output.to_string(),
                format!("{f}"),
            );
            let linear = h[&key] * amp_m;
            let simulated = amplitude(t, &cols[column], f, (5.0 * f) as usize);
            let err = (simulated / linear - 1.0).abs();
            assert!(
                err < 0.01,
                "{loop_name} {output} at {f} Hz: linear {linear:.6e}, simulated {simulated:.6e} ({:.3} %)",
                100.0 * err
            );
        }
    }
}

#[test]
fn passive_response_matches_nonlinear_runs_with_the_magnet() {
    // 10 µm of road: the magnet's nonlinearity stays far below 1 %.
    check(
        "passive",
        1e-5,
        "10 um",
        "[controller]\nkind = \"passive\"\n",
    );
}

#[test]
fn lqr_closed_loop_response_matches_nonlinear_runs() {
    // An ideal 1 kN actuator, control every step, unfiltered velocity differences: the loop is the
    // continuous design up to one step of delay.
    check(
        "lqr",
        1e-3,
        "1 mm",
        "[driver]\nmode = \"force\"\nmax_force = \"1 kN\"\n\
         [sensors]\nvelocity_filter = 0\n\
         [controller]\nkind = \"lqr\"\nperiod = \"0.1 ms\"\nacceleration_scale = \"0.5 m/s^2\"\n\
         deflection_scale = \"20 mm\"\ntire_load_scale = \"500 N\"\nforce_scale = \"100 N\"\n",
    );
}

#[test]
fn linear_writes_every_file_and_reports_the_lqr_weights() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("lin");
    magdamp()
        .args(["linear", "paper", "--points", "50", "--out"])
        .arg(&out)
        .assert()
        .success();
    for f in [
        "linear.json",
        "eigenvalues.csv",
        "frequency_response.csv",
        "bode_road.svg",
        "bode_road.png",
        "bode_force.svg",
        "bode_force.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let json: Value =
        serde_json::from_str(&fs::read_to_string(out.join("linear.json")).unwrap()).unwrap();
    assert_eq!(json["lqr"]["weights_from"], "default");
    assert_eq!(json["passive_modes"].as_array().unwrap().len(), 4);
    // The negative stiffness of the paper's magnet at 15 mm: −2 F_m / x_e = −2 · 10.19 / 0.01599.
    let k = json["magnet_stiffness_n_per_m"].as_f64().unwrap();
    assert!((k + 1275.0).abs() < 5.0, "{k}");
    let csv = fs::read_to_string(out.join("frequency_response.csv")).unwrap();
    // 2 loops × 2 inputs × 4 outputs × 50 frequencies + header.
    assert_eq!(csv.lines().count(), 2 * 2 * 4 * 50 + 1);
}

#[test]
fn bad_grid_is_an_error_without_files() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("lin");
    let assert = magdamp()
        .args(["linear", "paper", "--f-min", "10", "--f-max", "1", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    let err = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(err.contains("--f-min"), "{err}");
    assert!(!out.join("linear.json").exists());
}
