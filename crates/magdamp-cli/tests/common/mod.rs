//! Helpers shared by the command line's tests that run the real binary.
#![allow(dead_code)] // each test file uses some of them

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};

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

/// A CSV (`runs.csv`, `candidates.csv`) as header + rows of fields.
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
