//! A scenario fuzzer: random values (huge, tiny, negative, wrong units, wrong types) on random
//! keys of the `paper` preset. Reading never panics; every refusal is bad input that names the
//! key it is about (`section.key`), and a scenario that reads also validates or says why.

use magdamp_scenario::{from_toml_str, ScenarioError};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;
use std::path::Path;

/// `(section, key)` pairs of the paper preset and of the other road and controller kinds.
const KEYS: &[(&str, &str)] = &[
    ("simulation", "duration"),
    ("simulation", "step"),
    ("simulation", "output_step"),
    ("simulation", "window"),
    ("simulation", "seed"),
    ("vehicle", "sprung_mass"),
    ("vehicle", "unsprung_mass"),
    ("vehicle", "tire_stiffness"),
    ("spring", "stiffness"),
    ("damper", "damping"),
    ("damper", "quadratic"),
    ("magnet", "core_area"),
    ("magnet", "turns"),
    ("magnet", "static_gap"),
    ("magnet", "stop_gap"),
    ("coil", "resistance"),
    ("coil", "inductance"),
    ("driver", "mode"),
    ("driver", "max_voltage"),
    ("driver", "max_current"),
    ("sensors", "quantization"),
    ("sensors", "noise"),
    ("sensors", "latency_ticks"),
    ("controller", "kind"),
    ("controller", "period"),
    ("controller", "kp"),
    ("controller", "ki"),
    ("controller", "kd"),
    ("road", "kind"),
    ("road", "amplitude"),
    ("road", "frequency"),
    ("road", "speed"),
    ("road", ""),
];

/// The scenario's sections: a refusal names a key of one of them (`section.key`). A value can be
/// refused under another key than the one it was given to: a spring too soft for the magnet is
/// refused as `magnet.static_gap …: statically unstable`.
const SECTIONS: &[&str] = &[
    "simulation",
    "vehicle",
    "spring",
    "damper",
    "magnet",
    "coil",
    "driver",
    "sensors",
    "controller",
    "road",
];

/// A fixed seed, so that every run of the suite tries the same cases (`PROPTEST_RNG_SEED=N`
/// explores others).
fn config(cases: u32) -> ProptestConfig {
    let mut config = ProptestConfig::with_cases(cases);
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        config.rng_seed = RngSeed::Fixed(0x6d61_6764_616d_70);
    }
    config
}

fn value() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(1e300),
        Just(-1e300),
        Just(1e-300),
        Just(2e18),
        -1e6f64..1e6,
    ];
    let unit = prop_oneof![
        Just(""),
        Just(" s"),
        Just(" ms"),
        Just(" Hz"),
        Just(" kg"),
        Just(" N/m"),
        Just(" N*s/m"),
        Just(" m"),
        Just(" mm"),
        Just(" ohm"),
        Just(" H"),
        Just(" V"),
        Just(" A"),
        Just(" m^2"),
        Just(" km/h"),
        Just(" furlong"),
    ];
    prop_oneof![
        (number, unit).prop_map(|(n, u)| format!("\"{n:e}{u}\"")),
        any::<i64>().prop_map(|i| i.to_string()),
        any::<f64>().prop_map(|f| if f.is_finite() {
            format!("{f:e}")
        } else {
            "nan".into()
        }),
        Just("true".to_string()),
        Just("[1, 2]".to_string()),
        Just("{ a = 1 }".to_string()),
        prop::sample::select(vec![
            "\"sine\"",
            "\"pid\"",
            "\"lqr\"",
            "\"skyhook\"",
            "\"current\"",
            "\"force\"",
            "\"iso8608\"",
            "\"bump\""
        ])
        .prop_map(str::to_string),
        "[a-z ]{0,6}".prop_map(|s| format!("\"{s}\"")),
    ]
}

proptest! {
    #![proptest_config(config(400))]

    #[test]
    fn random_scenarios_never_panic_and_refusals_name_their_key(
        picks in prop::collection::vec((0..KEYS.len(), value()), 1..5),
    ) {
        let mut sections: Vec<(&str, String)> = Vec::new();
        for (k, v) in &picks {
            let (section, key) = KEYS[*k];
            let key = if key.is_empty() { "\"\"".to_string() } else { key.to_string() };
            match sections.iter_mut().find(|(s, _)| *s == section) {
                Some((_, body)) if body.contains(&format!("\n{key} =")) => {}
                Some((_, body)) => body.push_str(&format!("{key} = {v}\n")),
                None => sections.push((section, format!("\n{key} = {v}\n"))),
            }
        }
        let mut text = String::from("preset = \"paper\"\n");
        for (section, body) in &sections {
            text.push_str(&format!("[{section}]{body}"));
        }
        match from_toml_str(&text, "fuzz", Path::new(".")) {
            Ok(scenario) => {
                // Whatever reads either validates or is refused with a message.
                if let Err(e) = scenario.validate() {
                    prop_assert!(!e.to_string().is_empty());
                }
            }
            Err(ScenarioError::Toml { .. }) => {} // e.g. `nan` is TOML, `- 1` is not
            Err(e) => {
                prop_assert!(!matches!(e, ScenarioError::Io { .. }), "{}", e);
                let message = e.to_string();
                let named = SECTIONS.iter().any(|s| message.starts_with(&format!("{s}.")))
                    || message.starts_with("preset")
                    || message.contains("controller.")
                    || message.contains("road.");
                prop_assert!(named, "no key in: {}\n{}", message, text);
                prop_assert!(!message.contains(". :") && !message.contains(".:"), "an empty key unnamed: {}", message);
            }
        }
    }
}

#[test]
fn a_spring_too_soft_for_the_magnet_is_refused_naming_a_key() {
    // The case a random run of the fuzzer found: the refusal names `magnet.static_gap`.
    let text = "preset = \"paper\"\n[spring]\nstiffness = 7.88e-225\n";
    let message = match from_toml_str(text, "fuzz", Path::new(".")) {
        Ok(scenario) => scenario.validate().err().map(|e| e.to_string()),
        Err(e) => Some(e.to_string()),
    }
    .expect("a spring of 7.88e-225 N/m under the paper's magnet is refused");
    assert!(
        SECTIONS
            .iter()
            .any(|s| message.starts_with(&format!("{s}."))),
        "{message}"
    );
}
