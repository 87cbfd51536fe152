//! Every value of a bench configuration is bounded: beyond its bound it is refused with its
//! key named (exit 2 in `magdamp`), never a panic, a silent truncation or an allocation the size
//! of the run. And a fuzzer: random configurations never panic, and every refusal names a key.

use magdamp_bench::config::from_toml_str;
use magdamp_bench::BenchError;
use proptest::prelude::*;
use std::path::Path;

/// A virtual-rig configuration with `extra` lines in `[section]`.
fn virtual_rig(section: &str, extra: &str) -> String {
    let mut sections = vec![
        (
            "",
            String::from(if extra.starts_with("duration") {
                "scenario = \"bench\"\n"
            } else {
                "scenario = \"bench\"\nduration = \"1 s\"\n"
            }),
        ),
        ("loop", String::from("realtime = false\n")),
        ("laser", String::new()),
        ("sensor", String::from("kind = \"virtual\"\n")),
        ("driver", String::from("kind = \"virtual\"\n")),
        ("safety", String::new()),
    ];
    for (name, body) in &mut sections {
        if *name == section {
            body.push_str(extra);
            body.push('\n');
        }
    }
    sections
        .iter()
        .map(|(name, body)| {
            if name.is_empty() {
                body.clone()
            } else {
                format!("[{name}]\n{body}")
            }
        })
        .collect()
}

/// An AQMD-over-TCP configuration (replay sensor) with `extra` lines in `[driver]` and
/// `safety` lines in `[safety]`.
fn aqmd(driver: &str, safety: &str) -> String {
    format!(
        "scenario = \"bench\"\nduration = \"1 s\"\n[sensor]\nkind = \"replay\"\npath = \"laser.csv\"\n\
         [driver]\nkind = \"aqmd\"\ntransport = \"tcp\"\naddress = \"127.0.0.1:5020\"\n{driver}\n[safety]\n{safety}\n"
    )
}

fn refused(text: &str) -> String {
    match from_toml_str(text, "test", Path::new(".")) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => {
            assert!(e.is_bad_input(), "{e} is not bad input");
            e.to_string()
        }
    }
}

fn assert_refused_naming(text: &str, key: &str) {
    let message = refused(text);
    assert!(
        message.starts_with(&format!("{key}:")),
        "expected a message about {key}, got: {message}"
    );
}

#[test]
fn a_full_scale_below_the_largest_command_is_refused() {
    // The bench preset drives current, limit 24 V / 72 Ω = 0.33 A: with full_scale 1 mA a
    // 0.07 A command would be ±1000 on the wire, the driver's whole 10 A.
    for scale in ["\"1 mA\"", "\"0 A\"", "\"-1 A\"", "\"0.3 A\""] {
        assert_refused_naming(
            &aqmd(&format!("full_scale = {scale}"), ""),
            "driver.full_scale",
        );
    }
    let message = refused(&aqmd("full_scale = \"1 mA\"", ""));
    assert!(message.contains("safety.max_command"), "{message}");
    // A full scale at or above the largest command is fine; so is a lower max_command.
    from_toml_str(&aqmd("full_scale = \"10 A\"", ""), "t", Path::new(".")).unwrap();
    from_toml_str(
        &aqmd("full_scale = \"0.2 A\"", "max_command = \"0.1 A\""),
        "t",
        Path::new("."),
    )
    .unwrap();
}

#[test]
fn durations_and_counts_beyond_their_bounds_are_refused_with_the_key() {
    for (section, line, key) in [
        ("", "duration = \"1e300 s\"", "duration"),
        ("", "duration = \"2e18 s\"", "duration"),
        ("", "duration = \"0 s\"", "duration"),
        ("loop", "spin = \"1e300 s\"", "loop.spin"),
        ("loop", "spin = \"-1 s\"", "loop.spin"),
        ("loop", "sample_rate = \"1e300 Hz\"", "loop.sample_rate"),
        ("loop", "sample_rate = \"1e-3 Hz\"", "loop.sample_rate"),
        ("loop", "log_block = 9223372036854775807", "loop.log_block"),
        ("loop", "log_block = 0", "loop.log_block"),
        ("loop", "priority = 1000", "loop.priority"),
        ("loop", "priority = 0", "loop.priority"),
        (
            "safety",
            "sample_timeout = \"1e300 s\"",
            "safety.sample_timeout",
        ),
        (
            "safety",
            "sample_timeout = \"0 s\"",
            "safety.sample_timeout",
        ),
        (
            "safety",
            "saturation_margin = \"-0.1 V\"",
            "safety.saturation_margin",
        ),
        (
            "safety",
            "saturation_margin = \"3 V\"",
            "safety.saturation_margin",
        ),
        ("safety", "max_command = \"-0.5 A\"", "safety.max_command"),
        (
            "safety",
            "max_displacement = \"1e300 m\"",
            "safety.max_displacement",
        ),
        ("driver", "round_trip = \"1e300 s\"", "driver.round_trip"),
        ("driver", "round_trip = \"-1 s\"", "driver.round_trip"),
        (
            "laser",
            "model = \"custom\"\nscale = \"1e-300 m/V\"\noffset = \"20 mm\"",
            "laser.scale",
        ),
        ("laser", "offset = \"1e300 m\"", "laser.offset"),
        ("laser", "volts_max = \"1e9 V\"", "laser.volts_max"),
        ("laser", "volts_max = \"-1 V\"", "laser.volts_max"),
    ] {
        assert_refused_naming(&virtual_rig(section, line), key);
    }
    for (line, key) in [
        ("timeout = \"1e300 s\"", "driver.timeout"),
        ("timeout = \"2e18 s\"", "driver.timeout"),
        ("timeout = \"0 s\"", "driver.timeout"),
    ] {
        assert_refused_naming(&aqmd(&format!("full_scale = \"10 A\"\n{line}"), ""), key);
    }
}

#[test]
fn out_of_range_channels_registers_and_baud_rates_are_refused_not_truncated() {
    let modbus = |line: &str| {
        format!(
            "scenario = \"bench\"\nduration = \"1 s\"\n[sensor]\nkind = \"modbus\"\ntransport = \"rtu\"\nport = \"/dev/null\"\n{line}\n[driver]\nkind = \"virtual\"\n"
        )
    };
    let with_scale = |line: &str| modbus(&format!("volts_per_count = 0.001\n{line}"));
    assert_refused_naming(&with_scale("register = 70000"), "sensor.register");
    assert_refused_naming(&with_scale("baud = 9223372036854775807"), "sensor.baud");
    assert_refused_naming(&with_scale("baud = 0"), "sensor.baud");
    assert_refused_naming(&modbus("volts_per_count = 0"), "sensor.volts_per_count");
    let uldaq = |line: &str| {
        format!(
            "scenario = \"bench\"\nduration = \"1 s\"\n[sensor]\nkind = \"uldaq\"\n{line}\n[driver]\nkind = \"virtual\"\n"
        )
    };
    assert_refused_naming(&uldaq("channel = 4294967297"), "sensor.channel");
    assert_refused_naming(&uldaq("device = 4294967297"), "sensor.device");
    // In range they are taken as written.
    from_toml_str(
        &with_scale("register = 65535\nbaud = 115200"),
        "t",
        Path::new("."),
    )
    .unwrap();
}

/// Keys of a bench configuration and values to try for them (the fuzzer's alphabet).
const KEYS: &[(&str, &str)] = &[
    ("", "duration"),
    ("loop", "sample_rate"),
    ("loop", "spin"),
    ("loop", "log_block"),
    ("loop", "priority"),
    ("loop", "realtime"),
    ("laser", "model"),
    ("laser", "scale"),
    ("laser", "offset"),
    ("laser", "reference"),
    ("laser", "volts_min"),
    ("laser", "volts_max"),
    ("laser", "mount"),
    ("safety", "max_command"),
    ("safety", "max_displacement"),
    ("safety", "sample_timeout"),
    ("safety", "saturation_margin"),
    ("driver", "round_trip"),
    ("driver", "full_scale"),
    ("driver", "timeout"),
    ("driver", "watchdog"),
    ("driver", "keepalive"),
    ("driver", "unit"),
    ("driver", "startup_writes"),
    ("sensor", "channel"),
    ("sensor", "register"),
    ("sensor", "baud"),
];

fn value() -> impl Strategy<Value = String> {
    let number = prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(1e300),
        Just(-1e300),
        Just(2e18),
        Just(1e-300),
        -1e6f64..1e6,
    ];
    let unit = prop_oneof![
        Just(""),
        Just(" s"),
        Just(" ms"),
        Just(" Hz"),
        Just(" kHz"),
        Just(" V"),
        Just(" A"),
        Just(" mA"),
        Just(" m"),
        Just(" mm"),
        Just(" m/V"),
        Just(" kg"),
    ];
    prop_oneof![
        (number, unit).prop_map(|(n, u)| format!("\"{n:e}{u}\"")),
        any::<i64>().prop_map(|i| i.to_string()),
        Just("true".to_string()),
        Just("\"custom\"".to_string()),
        Just("[[64, 1], [70000, -1]]".to_string()),
        "[a-z ]{0,6}".prop_map(|s| format!("\"{s}\"")),
    ]
}

proptest! {
    #![proptest_config({
        // A fixed seed, so that every run of the suite tries the same cases
        // (`PROPTEST_RNG_SEED=N` explores others).
        let mut config = ProptestConfig::with_cases(300);
        if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
            config.rng_seed = proptest::test_runner::RngSeed::Fixed(0x6d61_6764_616d_70);
        }
        config
    })]

    /// Random values on random keys of the virtual rig and the AQMD configurations: parsing
    /// never panics, and every refusal is bad input that names the key it is about.
    #[test]
    fn random_configurations_never_panic_and_refusals_name_a_key(
        picks in prop::collection::vec((0..KEYS.len(), value()), 1..4),
        aqmd_driver in any::<bool>(),
    ) {
        let mut sections: Vec<(&str, String)> = ["", "loop", "laser", "sensor", "driver", "safety"]
            .iter()
            .map(|s| (*s, String::new()))
            .collect();
        sections[0].1.push_str("scenario = \"bench\"\n");
        if aqmd_driver {
            sections[3].1.push_str("kind = \"replay\"\npath = \"laser.csv\"\n");
            sections[4].1.push_str("kind = \"aqmd\"\ntransport = \"tcp\"\naddress = \"127.0.0.1:5020\"\n");
        } else {
            sections[3].1.push_str("kind = \"virtual\"\n");
            sections[4].1.push_str("kind = \"virtual\"\n");
        }
        let mut used = Vec::new();
        for (k, v) in &picks {
            let (section, key) = KEYS[*k];
            if used.contains(k) {
                continue;
            }
            used.push(*k);
            let body = &mut sections.iter_mut().find(|(s, _)| *s == section).unwrap().1;
            body.push_str(&format!("{key} = {v}\n"));
        }
        let text: String = sections
            .iter()
            .map(|(name, body)| if name.is_empty() { body.clone() } else { format!("[{name}]\n{body}") })
            .collect();
        match from_toml_str(&text, "fuzz", Path::new(".")) {
            Ok(_) => {}
            Err(e) => {
                prop_assert!(e.is_bad_input(), "{}", e);
                let message = e.to_string();
                let named = KEYS.iter().any(|(s, k)| {
                    let key = if s.is_empty() { k.to_string() } else { format!("{s}.{k}") };
                    message.contains(&key)
                }) || message.starts_with("sensor.path") || message.starts_with("controller.");
                prop_assert!(named, "no key in: {}\n{}", message, text);
                let io = matches!(e, BenchError::Io { .. });
                prop_assert!(!io, "an I/O error for a configuration: {}", message);
            }
        }
    }
}
