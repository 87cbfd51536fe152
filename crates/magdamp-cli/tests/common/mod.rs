//! Helpers shared by the command line's tests that run the real binary.
#![allow(dead_code)] // each test file uses some of them

use assert_cmd::Command;
use std::collections::HashMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

/// The report's check that a figure's legends do not overlap its data.
#[path = "../../../magdamp-report/tests/common/legend_check.rs"]
pub mod legend_check;

/// The `magdamp` binary of this build.
pub fn magdamp() -> Command {
    Command::cargo_bin("magdamp").expect("the magdamp binary is built")
}

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    fs::write(&p, text).unwrap();
    p
}

/// The JSON file at `path`.
pub fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&fs::read_to_string(path).unwrap()).unwrap()
}

/// Writes the design study `text` to `dir/study.toml` and returns the path.
pub fn study(dir: &Path, text: &str) -> PathBuf {
    write(dir, "study.toml", text)
}

/// A CSV as rows of column → cell.
pub fn read_records(path: &Path) -> Vec<HashMap<String, String>> {
    let (header, rows) = read_rows(path);
    rows.into_iter()
        .map(|row| header.iter().cloned().zip(row).collect())
        .collect()
}

/// A CSV (`runs.csv`, `candidates.csv`) as header + rows of fields (cells may be quoted).
pub fn read_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| rec.unwrap().iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// The index of column `name`.
pub fn column(header: &[String], name: &str) -> usize {
    header
        .iter()
        .position(|h| h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"))
}

/// The number of lines in the file at `path` so far (0 if it does not exist yet).
pub fn csv_lines(path: &Path) -> usize {
    fs::read(path)
        .map(|b| b.iter().filter(|c| **c == b'\n').count())
        .unwrap_or(0)
}

/// `magdamp sweep SPEC --out OUT --threads 2` started in the background, its output captured
/// (`piped`) or dropped.
pub fn spawn_sweep(spec: &Path, out: &Path, piped: bool) -> Child {
    let stdio = || if piped { Stdio::piped() } else { Stdio::null() };
    std::process::Command::new(assert_cmd::cargo::cargo_bin("magdamp"))
        .arg("sweep")
        .arg(spec)
        .arg("--out")
        .arg(out)
        .args(["--threads", "2"])
        .stdout(stdio())
        .stderr(stdio())
        .spawn()
        .expect("magdamp sweep starts")
}

/// Waits (at most a minute) until `csv` has at least `lines` lines.
pub fn wait_for_lines(csv: &Path, lines: usize) {
    let started = Instant::now();
    while csv_lines(csv) < lines && started.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(1));
    }
}

/// For each `(from, to, needle)`: the design study `text` with `from` replaced by `to` is
/// refused by `magdamp design` (exit status 2, stderr naming `needle`) and nothing is written.
pub fn refused_edits(text: &str, cases: &[(&str, &str, &str)]) {
    let dir = tempfile::TempDir::new().unwrap();
    for (from, to, needle) in cases {
        assert!(text.contains(from), "{from}");
        let spec = study(dir.path(), &text.replacen(from, to, 1));
        let out = dir.path().join("out");
        let a = magdamp()
            .arg("design")
            .arg(&spec)
            .arg("--out")
            .arg(&out)
            .assert()
            .code(2);
        let err = String::from_utf8_lossy(&a.get_output().stderr).to_string();
        assert!(err.contains(needle), "{to}: {err}");
        assert!(!out.exists(), "{to}: something was written");
    }
}
