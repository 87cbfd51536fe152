//! The controller kinds beyond the paper: keys, units and errors.

use magdamp_core::control::{LqrConfig, ScheduledConfig, SkyhookConfig};
use magdamp_core::{ControllerSpec, PidMeasure};
use magdamp_scenario::from_toml_str;
use std::path::Path;

fn parse(controller: &str) -> Result<ControllerSpec, String> {
    let text = format!("preset = \"paper\"\n[controller]\n{controller}\n");
    from_toml_str(&text, "test", Path::new("."))
        .map(|s| s.controller)
        .map_err(|e| e.to_string())
}

#[test]
fn skyhook_family_parses_with_units() {
    assert_eq!(
        parse("kind = \"skyhook\"\nsky_damping = \"2 N/(mm/s)\"").unwrap(),
        ControllerSpec::Skyhook(SkyhookConfig {
            sky_damping: 2000.0,
            ground_damping: 0.0
        })
    );
    assert_eq!(
        parse("kind = \"groundhook\"\nground_damping = 1500").unwrap(),
        ControllerSpec::Groundhook(SkyhookConfig {
            sky_damping: 0.0,
            ground_damping: 1500.0
        })
    );
    assert_eq!(
        parse("kind = \"hybrid\"\nsky_damping = \"1 kN*s/m\"\nground_damping = \"500 N*s/m\"")
            .unwrap(),
        ControllerSpec::Hybrid(SkyhookConfig {
            sky_damping: 1000.0,
            ground_damping: 500.0
        })
    );
}

#[test]
fn lqr_parses_scales() {
    assert_eq!(
        parse("kind = \"lqr\"\nacceleration_scale = \"1 m/s^2\"\ndeflection_scale = \"10 mm\"\nforce_scale = \"0.2 N\"")
            .unwrap(),
        ControllerSpec::Lqr(LqrConfig {
            acceleration_scale: Some(1.0),
            deflection_scale: Some(0.01),
            tire_load_scale: None,
            force_scale: 0.2,
        })
    );
}

#[test]
fn scheduled_parses_arrays_in_the_driver_unit() {
    // The paper preset is in current mode: levels are currents.
    assert_eq!(
        parse("kind = \"scheduled\"\nthresholds = [\"0.5 mm\", \"1 mm\"]\nlevels = [\"-0.1 A\", 0, \"100 mA\"]\nwindow = \"0.5 s\"")
            .unwrap(),
        ControllerSpec::Scheduled(ScheduledConfig {
            measure: PidMeasure::BodyDisplacement,
            window: 0.5,
            thresholds: vec![0.5e-3, 1e-3],
            levels: vec![-0.1, 0.0, 0.1],
        })
    );
}

#[test]
fn errors_name_the_key() {
    let cases = [
        ("kind = \"skyhook\"", "controller.sky_damping"),
        (
            "kind = \"skyhook\"\nsky_damping = \"2 N\"",
            "controller.sky_damping",
        ),
        (
            "kind = \"skyhook\"\nsky_damping = 1000\nkp = 1",
            "controller.kp",
        ),
        (
            "kind = \"skyhook\"\nsky_damping = -5",
            "controller.sky_damping",
        ),
        (
            "kind = \"lqr\"\nacceleration_scale = 1",
            "controller.force_scale",
        ),
        (
            "kind = \"lqr\"\nforce_scale = \"1 V\"",
            "controller.force_scale",
        ),
        (
            "kind = \"scheduled\"\nthresholds = [\"1 mm\"]\nlevels = [\"1 V\", \"2 V\"]",
            "controller.levels[0]",
        ),
        (
            "kind = \"scheduled\"\nthresholds = [\"1 mm\"]\nlevels = [0.1]",
            "controller.levels",
        ),
        (
            "kind = \"scheduled\"\nthresholds = [\"2 mm\", \"1 mm\"]\nlevels = [0, 0, 0]",
            "controller.thresholds",
        ),
        (
            "kind = \"scheduled\"\nthresholds = \"1 mm\"\nlevels = [0, 0]",
            "controller.thresholds",
        ),
        ("kind = \"fuzzy\"", "controller.kind"),
    ];
    for (text, key) in cases {
        let err = parse(text).expect_err(text);
        assert!(err.contains(key), "{text}: {err}");
    }
}

#[test]
fn force_law_without_a_magnet_is_rejected_when_run() {
    let text = "preset = \"paper\"\n[magnet]\nmodel = \"none\"\n[controller]\nkind = \"skyhook\"\nsky_damping = 100\n";
    let scenario = from_toml_str(text, "test", Path::new(".")).unwrap();
    let err = magdamp_core::simulate(&scenario, &mut ())
        .unwrap_err()
        .to_string();
    assert!(err.contains("magnet.model"), "{err}");
}
