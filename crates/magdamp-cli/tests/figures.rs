//! No legend covers data in any figure the command line draws (`run`, `compare`, `controllers`,
//! `linear`, `validate`, `design`): every SVG each command writes is parsed and checked by the
//! report's legend check (`magdamp-report/tests/common/legend_check.rs`), the same one the
//! report's figures pass.

#[path = "../../magdamp-report/tests/common/legend_check.rs"]
mod legend_check;

use assert_cmd::Command;
use std::fs;
use std::path::{Path, PathBuf};

fn magdamp(args: &[&str], dir: &Path) {
    let out = Command::cargo_bin("magdamp")
        .unwrap()
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "magdamp {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every `.svg` below `dir`, sorted.
fn svgs(dir: &Path) -> Vec<PathBuf> {
    let mut found = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "svg") {
                found.push(p);
            }
        }
    }
    found.sort();
    found
}

const STUDY: &str = r#"
[study]
name = "tiny"
base = "paper"
duration = "2 s"
evaluations = 16
quick_evaluations = 12
population = 6
seed = 3
verify_seeds = 2

[[road]]
name = "paper"
seeds = 2

[variables]
"magnet.static_gap" = { min = "10 mm", max = "20 mm" }
"controller.kp" = { min = -3000, max = 0 }

[constraints]
max_mean_coil_power = "8 W"

[objectives]
maximise = ["body_disp_rms", "body_acc_rms"]
"#;

#[test]
fn no_legend_covers_data_in_any_figure_of_the_command_line() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let short = ["--set", "simulation.duration=4 s"];
    magdamp(
        &[&["run", "paper", "--out", "run"][..], &short].concat(),
        dir,
    );
    magdamp(
        &[&["compare", "paper", "--out", "compare"][..], &short].concat(),
        dir,
    );
    magdamp(
        &[
            &["controllers", "paper", "--out", "controllers"][..],
            &["--seeds", "2", "--iterations", "4"],
            &short,
        ]
        .concat(),
        dir,
    );
    magdamp(&["linear", "paper", "--out", "linear"], dir);
    magdamp(
        &[
            "validate",
            "run/timeseries.csv",
            "--scenario",
            "paper",
            "--out",
            "validate",
            "--set",
            "simulation.duration=4 s",
        ],
        dir,
    );
    fs::write(dir.join("study.toml"), STUDY).unwrap();
    magdamp(&["design", "study.toml", "--out", "design", "--quick"], dir);

    let mut checked = Vec::new();
    let mut legends = 0;
    for command in [
        "run",
        "compare",
        "controllers",
        "linear",
        "validate",
        "design",
    ] {
        let files = svgs(&dir.join(command));
        assert!(!files.is_empty(), "magdamp {command} drew no figure");
        for svg in files {
            let (n, overlaps) = legend_check::check(&fs::read_to_string(&svg).unwrap());
            legends += n;
            assert!(
                overlaps.is_empty(),
                "{}: {}",
                svg.strip_prefix(dir).unwrap().display(),
                overlaps.join("; ")
            );
            checked.push(svg);
        }
    }
    assert!(
        legends >= checked.len() / 2,
        "only {legends} legend boxes in {} figures: is the legend colour still the one the check looks for?",
        checked.len()
    );
}
