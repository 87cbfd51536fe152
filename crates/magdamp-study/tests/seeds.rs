//! Road seeds of a study never wrap around past 64 bits, and a count no study could run is
//! refused before anything runs: `compare::seeds_from` (the one place seed lists are made from
//! a first seed and a count), and the design study file's `[[road]]` seeds, `verify_seeds` and
//! a scan's `selection_seeds`, which go through it.

use magdamp_study::compare::{seeds_from, MAX_SEEDS};
use magdamp_study::design::scan::ScanSpec;
use magdamp_study::design::DesignSpec;
use std::path::Path;

#[test]
fn seeds_end_at_the_last_64_bit_seed_and_never_wrap() {
    assert_eq!(
        seeds_from(u64::MAX - 2, 3, "--seeds").unwrap(),
        [u64::MAX - 2, u64::MAX - 1, u64::MAX]
    );
    assert_eq!(seeds_from(u64::MAX, 1, "--seeds").unwrap(), [u64::MAX]);
    let e = seeds_from(u64::MAX - 1, 3, "--seeds").unwrap_err();
    assert!(e.is_bad_input());
    assert_eq!(
        e.to_string(),
        format!("--seeds: seeds from {} on overflow 64 bits", u64::MAX - 1)
    );
    for n in [0, MAX_SEEDS + 1] {
        let e = seeds_from(1, n, "road[0].seeds").unwrap_err();
        assert_eq!(e.to_string(), "road[0].seeds: must be 1 to 10000");
    }
    assert_eq!(seeds_from(7, MAX_SEEDS, "k").unwrap().len(), 10_000);
}

const STUDY: &str = r#"
[study]
name = "seeds"
base = "paper"
duration = "1 s"
verify_seeds = 3

[[road]]
name = "paper"
seeds = 2

[variables]
"magnet.static_gap" = { min = "10 mm", max = "20 mm" }

[objectives]
maximise = ["body_disp_rms"]
"#;

fn spec(text: &str) -> magdamp_study::Result<DesignSpec> {
    DesignSpec::from_toml_str(text, Path::new("."))
}

#[test]
fn a_study_file_takes_first_seeds_up_to_the_largest_toml_integer() {
    // TOML integers end at i64::MAX; the seeds after it still fit in 64 bits.
    let top = i64::MAX as u64;
    let s = spec(&STUDY.replace(
        "seeds = 2",
        &format!("seeds = 2\nfirst_seed = {}", i64::MAX),
    ))
    .unwrap();
    assert_eq!(s.roads[0].seeds, [top, top + 1]);
    let s = spec(&STUDY.replace(
        "verify_seeds = 3",
        &format!("verify_seeds = 3\nverify_first_seed = {}", i64::MAX),
    ))
    .unwrap();
    assert_eq!(s.verify_seeds, [top, top + 1, top + 2]);
}

#[test]
fn a_seed_count_no_study_could_run_is_refused_naming_the_key() {
    // (A road's `seeds` above 10 000 and a huge `verify_seeds` are refused through the
    // binary, nothing written: the CLI's tests/design.rs.)
    let cases = [(
        "verify_seeds = 3",
        "verify_seeds = 0",
        "study.verify_seeds: must be 1 to 10000",
    )];
    for (from, to, message) in cases {
        let e = spec(&STUDY.replace(from, to)).unwrap_err();
        assert!(e.is_bad_input(), "{to}");
        assert_eq!(magdamp_study::chain(&e), message, "{to}");
    }
    let scan = format!(
        "{STUDY}\n[objectives.targets]\nbody_disp_rms = 5\n\n[scan]\nselection_seeds = 100000000000\n\n[scan.constraints]\nmax_mean_coil_power = [\"6 W\", \"8 W\"]\n"
    );
    let e = ScanSpec::from_toml_str(&scan, Path::new(".")).unwrap_err();
    assert!(e.is_bad_input());
    assert_eq!(
        magdamp_study::chain(&e),
        "scan.selection_seeds: must be 1 to 10000"
    );
}
