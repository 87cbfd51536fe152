//! The sweep file and its plan: ranges against hand-computed values, grid order, seeds, sampling,
//! shards, and `runs.parquet` read back against `runs.csv`.

use magdamp_batch::{parse_spec, run_sweep, Plan, Shard, SweepOptions};
use parquet::file::reader::{FileReader, SerializedFileReader};
use parquet::record::Field;
use std::path::Path;
use toml::Value;

fn plan(text: &str) -> Plan {
    Plan::new(parse_spec(text, "test.toml", Path::new(".")).expect("the sweep file parses"))
        .expect("the plan is valid")
}

#[test]
fn ranges_expand_to_hand_computed_values() {
    let p = plan(
        r#"
base = "paper"
[axes]
magnet.static_gap = { from = "10 mm", to = "20 mm", points = 5 }
controller.kp = { from = 0, to = 1, points = 11 }
magnet.turns = { from = 100, to = 10000, points = 3, scale = "log" }
sensors.latency_ticks = { from = 0, to = 4, points = 3 }
road.power = { from = "0.1 mm^2*s", to = "1e-6 m^2*s", points = 2, scale = "log" }
"#,
    );
    let axes = &p.spec.axes;
    let strings = |v: &[Value]| -> Vec<String> { v.iter().map(|x| x.to_string()).collect() };
    assert_eq!(
        strings(&axes[0].values),
        [
            "\"10.0 mm\"",
            "\"12.5 mm\"",
            "\"15.0 mm\"",
            "\"17.5 mm\"",
            "\"20.0 mm\""
        ]
    );
    // 12 significant digits: 0.3, not 0.30000000000000004.
    let kp: Vec<f64> = axes[1]
        .values
        .iter()
        .map(|v| v.as_float().unwrap())
        .collect();
    assert_eq!(kp, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]);
    assert_eq!(strings(&axes[2].values), ["100", "1000", "10000"]);
    // Whole-number ends and steps stay integers (a count key accepts them).
    assert_eq!(strings(&axes[3].values), ["0", "2", "4"]);
    // `to` in another unit is expressed in `from`'s unit.
    assert_eq!(
        strings(&axes[4].values),
        ["\"0.1 mm^2*s\"", "\"1.0 mm^2*s\""]
    );
    assert_eq!(p.grid_size, 5 * 11 * 3 * 3 * 2);
}

#[test]
fn the_first_axis_varies_slowest_and_seeds_fastest() {
    let p = plan(
        "base = \"paper\"\nseeds = [5, 9]\n[axes]\nmagnet.turns = [1, 2, 3]\ncontroller.kd = [10, 20]\n",
    );
    assert_eq!(p.run_count(), 12);
    let id = p.run_id(7); // point 3 = (turns 2, kd 20), second seed
    assert_eq!((id.point, id.seed_index), (3, 1));
    let values: Vec<String> = p.values(3).iter().map(|v| v.to_string()).collect();
    assert_eq!(values, ["2", "20"]);
    assert_eq!(p.seed(1, 1).unwrap(), 9);
    // A quoted dotted key is the same key as a dotted one.
    let q = plan("base = \"paper\"\n[axes]\n\"magnet.turns\" = [1, 2]\n");
    assert_eq!(q.spec.axes[0].key, "magnet.turns");
    assert_eq!(q.spec.axes[0].path, ["magnet", "turns"]);
}

#[test]
fn samples_are_distinct_sorted_and_reproducible() {
    let text = "base = \"paper\"\nsamples = 50\nsample_seed = 3\n[axes]\nmagnet.turns = { from = 1, to = 1000, points = 1000 }\ncontroller.kd = [1, 2]\n";
    let (a, b) = (plan(text), plan(text));
    let pa: Vec<u64> = (0..a.point_count()).map(|s| a.point_at(s)).collect();
    let pb: Vec<u64> = (0..b.point_count()).map(|s| b.point_at(s)).collect();
    assert_eq!(pa, pb);
    assert_eq!(pa.len(), 50);
    assert!(pa.windows(2).all(|w| w[0] < w[1]));
    assert!(pa.iter().all(|p| *p < 2000));
    let c = plan(&text.replace("sample_seed = 3", "sample_seed = 4"));
    let pc: Vec<u64> = (0..c.point_count()).map(|s| c.point_at(s)).collect();
    assert_ne!(pa, pc);
}

#[test]
fn shards_partition_the_runs() {
    for total in [0u64, 1, 7, 100] {
        for count in 1..6 {
            let mut all: Vec<u64> = (0..count)
                .flat_map(|index| {
                    let s = Shard { index, count };
                    (0..s.len(total)).map(move |pos| s.run(pos))
                })
                .collect();
            all.sort();
            assert_eq!(
                all,
                (0..total).collect::<Vec<_>>(),
                "{total} runs, {count} shards"
            );
        }
    }
    assert_eq!(Shard::parse("2/8").unwrap(), Shard { index: 2, count: 8 });
    assert!(Shard::parse("8/8").is_err());
    assert!(Shard::parse("1-8").is_err());
}

#[test]
fn parquet_holds_the_rows_of_the_csv() {
    let tmp = tempfile::TempDir::new().unwrap();
    let p = plan(
        r#"
base = "paper"
seeds = 2
[set]
simulation.duration = "0.2 s"
[axes]
magnet.static_gap = ["4 mm", "15 mm"]
controller.measure = ["body_displacement", "deflection"]
"#,
    );
    let report = run_sweep(&p, tmp.path(), &SweepOptions::default(), &mut ()).unwrap();
    assert_eq!((report.runs, report.errors), (8, 4));
    let mut csv = csv::Reader::from_path(&report.files.csv).unwrap();
    let header: Vec<String> = csv.headers().unwrap().iter().map(str::to_string).collect();
    let rows: Vec<csv::StringRecord> = csv.records().map(|r| r.unwrap()).collect();
    let file = std::fs::File::open(&report.files.parquet).unwrap();
    let reader = SerializedFileReader::new(file).unwrap();
    let schema: Vec<String> = reader
        .metadata()
        .file_metadata()
        .schema_descr()
        .columns()
        .iter()
        .map(|c| c.name().to_string())
        .collect();
    assert_eq!(schema, header);
    let records: Vec<parquet::record::Row> = reader
        .get_row_iter(None)
        .unwrap()
        .map(|r| r.unwrap())
        .collect();
    assert_eq!(records.len(), rows.len());
    for (row, rec) in rows.iter().zip(&records) {
        for (i, (_, field)) in rec.get_column_iter().enumerate() {
            let cell = &row[i];
            match field {
                Field::ULong(v) => assert_eq!(v.to_string(), *cell),
                Field::Double(v) => assert_eq!(v.to_bits(), cell.parse::<f64>().unwrap().to_bits()),
                Field::Str(s) => assert_eq!(s, cell),
                Field::Null => assert!(cell.is_empty(), "{} is null in parquet", header[i]),
                other => panic!("unexpected parquet field {other:?} in {}", header[i]),
            }
        }
    }
}
