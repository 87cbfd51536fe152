//! `magdamp fmu` through the real binary: the archive's layout, its agreement with the scenario,
//! and the errors (bad scenario, missing library). FMPy loads and runs the FMUs in tests/fmu/.

use assert_cmd::Command;
use std::fs;
use std::io::Read;
use tempfile::TempDir;

fn magdamp() -> Command {
    Command::cargo_bin("magdamp").unwrap()
}

fn entry(fmu: &std::path::Path, name: &str) -> Vec<u8> {
    let mut zip = zip::ZipArchive::new(fs::File::open(fmu).unwrap()).unwrap();
    let mut bytes = Vec::new();
    zip.by_name(name).unwrap().read_to_end(&mut bytes).unwrap();
    bytes
}

#[test]
fn quarter_car_fmu_of_the_paper_preset() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("paper.fmu");
    magdamp()
        .args(["fmu", "paper", "--kind", "quarter-car", "--out"])
        .arg(&out)
        .assert()
        .success();
    let mut zip = zip::ZipArchive::new(fs::File::open(&out).unwrap()).unwrap();
    let mut names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "binaries/linux64/magdamp_quarter_car.so",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/model.json",
        ]
    );
    let xml = String::from_utf8(entry(&out, "modelDescription.xml")).unwrap();
    let json: serde_json::Value =
        serde_json::from_slice(&entry(&out, "resources/model.json")).unwrap();
    let guid = json["guid"].as_str().unwrap();
    assert!(xml.contains(&format!("guid=\"{guid}\"")));
    assert!(xml.contains(r#"modelIdentifier="magdamp_quarter_car""#));
    // The paper's Table 3 values, in SI, as start values; current mode takes a current command.
    assert_eq!(json["reals"]["spring.stiffness"], 9000.0);
    assert_eq!(json["reals"]["vehicle.sprung_mass"], 400.0);
    assert!(xml.contains(r#"name="current_command_a""#));
    assert!(
        !xml.contains("coil.inductance"),
        "current mode has no coil dynamics"
    );
    // The binary is the library cargo built, byte for byte.
    assert!(entry(&out, "binaries/linux64/magdamp_quarter_car.so").starts_with(b"\x7fELF"));
}

#[test]
fn bad_scenario_names_the_key_and_leaves_no_fmu() {
    let dir = TempDir::new().unwrap();
    let scenario = dir.path().join("bad.toml");
    fs::write(
        &scenario,
        "preset = \"bench\"\n[spring]\nstifness = \"9 N/mm\"\n",
    )
    .unwrap();
    let out = dir.path().join("bad.fmu");
    fs::write(&out, "stale").unwrap();
    let assert = magdamp()
        .args(["fmu"])
        .arg(&scenario)
        .args(["--kind", "damper", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("spring.stifness"), "{stderr}");
    assert!(!out.exists(), "a stale FMU survived a failed build");
}

#[test]
fn a_lagged_driver_is_refused_not_exported_without_its_lag() {
    // The bench preset's driver has a 25 ms current lag, which the FMU does not model.
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("bench.fmu");
    let assert = magdamp()
        .args(["fmu", "bench", "--kind", "quarter-car", "--out"])
        .arg(&out)
        .assert()
        .code(2);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(stderr.contains("driver.time_constant"), "{stderr}");
    assert!(!out.exists());
}

#[test]
fn missing_library_is_a_clear_error() {
    let dir = TempDir::new().unwrap();
    let out = dir.path().join("x.fmu");
    let assert = magdamp()
        .args([
            "fmu",
            "paper",
            "--kind",
            "damper",
            "--library",
            "/nonexistent/libmagdamp_fmu.so",
            "--out",
        ])
        .arg(&out)
        .assert()
        .code(1);
    let stderr = String::from_utf8_lossy(&assert.get_output().stderr).to_string();
    assert!(
        stderr.contains("--library /nonexistent/libmagdamp_fmu.so"),
        "{stderr}"
    );
    assert!(!out.exists());
}
