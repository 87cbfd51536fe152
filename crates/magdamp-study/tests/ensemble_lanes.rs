//! The ensemble runner steps the seeds of one scenario together in SIMD lanes: every result must
//! be the scalar engine's, bit for bit, on random roads (each lane its own road generator), with
//! lanes that fail among lanes that run on; errors name their seed and progress ticks once a run.

use magdamp_core::lanes::simulate_lanes;
use magdamp_core::{simulate, Comparison, Scenario, TimeSeries};
use magdamp_study::ensemble::{self, consecutive, with_seed};
use magdamp_study::StudyError;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// A 1-s variant of the paper preset with `extra` TOML laid over it.
fn scenario(extra: &str) -> Scenario {
    let text = format!(
        "name = \"ensemble\"\npreset = \"paper\"\n[simulation]\nduration = \"1 s\"\n{extra}\n"
    );
    magdamp_scenario::from_toml_str(&text, "ensemble.toml", Path::new("."))
        .unwrap_or_else(|e| panic!("{e:#}\n{text}"))
}

/// Random roads: ISO 8608 by filtered noise and by harmonics, band-limited white noise.
const RANDOM_ROADS: [&str; 3] = [
    "[road]\nkind = \"iso8608\"\nclass = \"D\"\nspeed = \"10 m/s\"",
    "[road]\nkind = \"iso8608\"\nclass = \"C\"\nspeed = \"20 m/s\"\nmethod = \"harmonic\"\nharmonics = 40",
    "[road]\nkind = \"white-noise\"\npower = \"0.1 mm^2*s\"\nsample_time = \"10 ms\"\nlimit = \"4 mm\"\ncutoff = \"20 Hz\"",
];

const PID: &str =
    "[controller]\nkind = \"pid\"\nkp = -500.0\nkd = 100.0\nderivative_filter = \"5 ms\"";

/// Every bit of a result: `{:?}` of an `f64` is its shortest round trip; errors by message.
fn text<T: std::fmt::Debug, E: std::fmt::Display>(r: &Result<T, E>) -> String {
    match r {
        Ok(v) => format!("{v:?}"),
        Err(e) => format!("error: {e}"),
    }
}

/// Eleven seeds: a full group of lanes and a partial one.
fn seeds() -> Vec<u64> {
    consecutive(3, 11)
}

#[test]
fn summaries_over_random_roads_equal_scalar_runs() {
    for road in RANDOM_ROADS {
        let base = scenario(&format!("{PID}\n{road}"));
        let got = ensemble::summaries(&base, &seeds()).unwrap();
        assert_eq!(got.len(), 11);
        for (seed, summary) in seeds().into_iter().zip(&got) {
            let scalar = simulate(&with_seed(&base, seed), &mut ()).unwrap();
            assert_eq!(summary.seed, seed);
            assert_eq!(
                format!("{summary:?}"),
                format!("{scalar:?}"),
                "{road}: seed {seed}"
            );
        }
        // The seeds' roads differ, so their results do.
        assert_ne!(
            got[0].whole.body_acc_m_s2.rms,
            got[1].whole.body_acc_m_s2.rms
        );
    }
}

#[test]
fn compare_over_seeds_equals_scalar_pairs_and_ticks_twice_a_seed() {
    let base = scenario(&format!("{PID}\n{}", RANDOM_ROADS[0]));
    let ticks = AtomicUsize::new(0);
    let got = ensemble::compare(&base, &seeds(), &|| {
        ticks.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(ticks.load(Ordering::Relaxed), 22);
    for (seed, c) in seeds().into_iter().zip(&got) {
        let s = with_seed(&base, seed);
        let scalar = Comparison::new(
            simulate(&s.passive(), &mut ()).unwrap(),
            simulate(&s, &mut ()).unwrap(),
        );
        assert_eq!(format!("{c:?}"), format!("{scalar:?}"), "seed {seed}");
    }
}

#[test]
fn run_with_row_observers_still_records_rows() {
    let base = scenario(&format!("{PID}\n{}", RANDOM_ROADS[2]));
    let ticks = AtomicUsize::new(0);
    let got = ensemble::run(&base, &seeds(), |_| TimeSeries::default(), &|| {
        ticks.fetch_add(1, Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(ticks.load(Ordering::Relaxed), 11);
    let metrics_only = ensemble::summaries(&base, &seeds()).unwrap();
    for ((summary, rows), lanes) in got.iter().zip(&metrics_only) {
        assert_eq!(rows.rows.len(), 1001, "1 s of 1-ms rows, both ends");
        assert_eq!(format!("{summary:?}"), format!("{lanes:?}"));
    }
}

/// A lane that diverges (a road of 1e307 m) and one the model rejects, among lanes on random
/// roads that run on: each result is its scalar run's.
#[test]
fn failing_lanes_among_random_roads_match_the_scalar_engine() {
    let base = scenario(&format!("{PID}\n{}", RANDOM_ROADS[0]));
    let mut group: Vec<Scenario> = seeds().into_iter().map(|s| with_seed(&base, s)).collect();
    let diverging = scenario(&format!(
        "{PID}\n[road]\nkind = \"sine\"\namplitude = 1e307\nfrequency = \"1.5 Hz\""
    ));
    group[2] = diverging.clone();
    group[9] = diverging;
    group[5].sensors.latency_ticks = 5000;
    let scalar: Vec<String> = group.iter().map(|s| text(&simulate(s, &mut ()))).collect();
    assert!(scalar[2].starts_with("error:") && scalar[9].starts_with("error:"));
    assert!(scalar[5].starts_with("error:"));
    assert!(!scalar[3].starts_with("error:"));
    let lanes: Vec<String> = simulate_lanes(&group).iter().map(text).collect();
    assert_eq!(lanes, scalar);
}

/// A run that fails names its seed (and, in a comparison, which twin).
#[test]
fn errors_name_the_seed() {
    let base = scenario(&format!(
        "{PID}\n[road]\nkind = \"sine\"\namplitude = 1e307\nfrequency = \"1.5 Hz\""
    ));
    let context = |e: StudyError| match e {
        StudyError::Run { context, .. } => context,
        other => panic!("not a run error: {other}"),
    };
    let seeds = [5, 6, 7];
    assert_eq!(
        context(ensemble::summaries(&base, &seeds).unwrap_err()),
        "seed 5"
    );
    assert_eq!(
        context(ensemble::compare(&base, &seeds, &|| {}).unwrap_err()),
        "seed 5, passive"
    );
}
