//! `tuned.toml` reads back to exactly the tuned gains, with no plausibility warning, for every
//! tunable gain in every drive mode — also for gains far from their usual size, which as bare
//! numbers the reader would take for unit slips.

use magdamp_core::ControllerSpec;
use magdamp_scenario::Source;
use magdamp_study::tune::{self, Gain};
use std::path::Path;

/// The paper preset with `extra` laid over it.
fn scenario_text(extra: &str) -> String {
    format!("preset = \"paper\"\n[simulation]\nduration = \"1 s\"\n{extra}")
}

fn read(text: &str) -> (magdamp_core::Scenario, Vec<String>) {
    let (s, w) = Source::from_text(text, "<test>", Path::new("."), None)
        .unwrap()
        .read()
        .unwrap();
    (s, w.into_iter().map(|w| w.message).collect())
}

/// Writes `values` for `gains` of the scenario `text` as `tuned.toml` does and reads it back.
fn round_trip(text: &str, values: &[f64]) -> (Vec<Gain>, ControllerSpec, Vec<String>) {
    let (scenario, warnings) = read(text);
    assert!(warnings.is_empty(), "the base warns: {warnings:?}");
    let gains = tune::tunable_gains(&scenario).unwrap();
    assert_eq!(gains.len(), values.len(), "{gains:?}");
    let tuned = magdamp_core::Scenario {
        controller: tune::apply(&scenario.controller, &gains, values),
        ..scenario.clone()
    };
    let file = tune::tuned_toml(text, Path::new("."), &tuned, &gains, values, "test").unwrap();
    let (back, warnings) = read(&file);
    assert_eq!(back.controller, tuned.controller, "{file}");
    for (g, v) in gains.iter().zip(values) {
        assert_eq!(
            g.id.get(&back.controller).map(f64::to_bits),
            Some(v.to_bits()),
            "{} = {v:e} in\n{file}",
            g.name()
        );
    }
    (gains, back.controller, warnings)
}

const SKYHOOK: &str =
    "[driver]\nmode = \"force\"\nmax_force = \"2 kN\"\n[controller]\nkind = \"skyhook\"\nsky_damping = 6000\n";

#[test]
fn gains_far_from_their_usual_size_read_back_exactly_and_without_a_warning() {
    let lqr = "[driver]\nmode = \"force\"\nmax_force = \"2 kN\"\n[controller]\nkind = \"lqr\"\n\
               acceleration_scale = 1.0\ndeflection_scale = 0.01\ntire_load_scale = 500.0\nforce_scale = 100.0\n";
    let hybrid =
        "[driver]\nmode = \"force\"\nmax_force = \"2 kN\"\n[controller]\nkind = \"hybrid\"\n\
                  sky_damping = 3000\nground_damping = 300\n";
    let cases: Vec<(String, Vec<Vec<f64>>)> = vec![
        (
            scenario_text(SKYHOOK),
            vec![
                vec![5.0],
                vec![15.000000000000002],
                vec![812.345_678_901_234_5],
                vec![3e7],
                vec![1e-300],
            ],
        ),
        (
            scenario_text(hybrid),
            vec![vec![0.1, 2e7], vec![1234.5, 0.012_345_678_901_234_56]],
        ),
        (
            scenario_text(lqr),
            vec![
                vec![1e-9, 5.0, 1e9, 3e-7],
                vec![123.456, 0.000_123, 7.0, 1e12],
            ],
        ),
    ];
    for (mode, unit) in [("current", "A"), ("voltage", "V"), ("force", "N")] {
        let pid = format!(
            "[driver]\nmode = \"{mode}\"\nmax_force = \"2 kN\"\n[controller]\nkind = \"pid\"\nkp = -500.0\nkd = 100.0\n"
        );
        let text = scenario_text(&pid);
        let (gains, _, warnings) = round_trip(&text, &[-1.234_567_890_123_4e9, 3.3e-12]);
        assert!(warnings.is_empty(), "{mode}: {warnings:?}");
        assert!(gains.iter().all(|g| g.unit.starts_with(unit)), "{gains:?}");
        let (_, _, warnings) = round_trip(&text, &[0.0, -0.0]);
        assert!(warnings.is_empty(), "{mode}: {warnings:?}");
    }
    for (text, sets) in &cases {
        for values in sets {
            let (_, _, warnings) = round_trip(text, values);
            assert!(warnings.is_empty(), "{values:?}: {warnings:?}");
        }
    }
}

/// Why the units are written: the same gain as a bare number is taken for a unit slip.
#[test]
fn the_same_gain_as_a_bare_number_would_warn() {
    let text = scenario_text(&SKYHOOK.replace("sky_damping = 6000", "sky_damping = 5"));
    let (_, warnings) = read(&text);
    assert!(
        warnings.iter().any(|w| w.contains("sky_damping")),
        "{warnings:?}"
    );
    let (_, spec, warnings) = round_trip(&scenario_text(SKYHOOK), &[5.0]);
    assert!(warnings.is_empty(), "{warnings:?}");
    assert!(matches!(spec, ControllerSpec::Skyhook(c) if c.sky_damping == 5.0));
}

/// The unit is the gain's own: `tuned.toml` says what each number is.
#[test]
fn each_gain_is_written_with_its_unit() {
    let (scenario, _) = read(&scenario_text(SKYHOOK));
    let gains = tune::tunable_gains(&scenario).unwrap();
    let file = tune::tuned_toml(
        &scenario_text(SKYHOOK),
        Path::new("."),
        &scenario,
        &gains,
        &[812.5],
        "note",
    )
    .unwrap();
    assert!(file.contains("sky_damping = \"812.5 N*s/m\""), "{file}");
    assert!(file.starts_with("# note\n"), "{file}");
}
