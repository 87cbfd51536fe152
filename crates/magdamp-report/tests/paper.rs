//! `magdamp paper` on the reduced setting: every figure and table it lists is written, each figure
//! is a valid, non-empty SVG and PNG with the expected data series, and both reports hold them.

use magdamp_report::paper::{self, NoProgress, PaperSettings};
use std::collections::BTreeMap;

/// Figure id → number of data series (a heat map counts as one), by the studies' design.
const EXPECTED: [(&str, usize); 11] = [
    ("fig_magnet_force", 9),
    ("fig_stiffness", 4),
    ("fig_damper", 4),
    ("fig08_excitation", 12),
    ("fig09_15_time_response", 12),
    ("fig16_psd", 12),
    ("fig18_constant_voltage", 18),
    ("fig_headline_claims", 14),
    ("fig_comfort_iso2631", 5),
    ("fig_design_map", 2),
    ("fig_design_targets", 12),
];

const TABLES: [&str; 14] = [
    "table_magnet_force",
    "table_stiffness",
    "table_damper",
    "table01_iso8608_classes",
    "table_excitation_check",
    "table06_displacement",
    "table07_acceleration",
    "table06_paper_vs_bench",
    "table07_paper_vs_bench",
    "table18_constant_voltage",
    "table_headline_claims",
    "table_comfort_iso2631",
    "table_design_map",
    "table_design_targets",
];

fn png_size(bytes: &[u8]) -> (u32, u32) {
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    assert_eq!(&bytes[12..16], b"IHDR");
    let be = |b: &[u8]| u32::from_be_bytes([b[0], b[1], b[2], b[3]]);
    (be(&bytes[16..20]), be(&bytes[20..24]))
}

#[test]
fn reduced_study_writes_every_figure_table_and_report() {
    let dir = tempfile::tempdir().unwrap();
    let written = paper::run(&PaperSettings::quick(), dir.path(), &NoProgress).unwrap();

    let mut figures = BTreeMap::new();
    for w in &written {
        for (fig, files) in w.study.figures.iter().zip(&w.figures) {
            figures.insert(fig.id.clone(), (fig.clone(), files.clone()));
        }
    }
    assert_eq!(figures.len(), EXPECTED.len(), "{:?}", figures.keys());
    for (id, series) in EXPECTED {
        let (fig, files) = figures
            .get(id)
            .unwrap_or_else(|| panic!("figure {id} missing"));
        assert_eq!(files.series, series, "{id}: series");
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        let text = svg
            .replace("&apos;", "'")
            .replace("&#39;", "'")
            .replace("&quot;", "\"");
        assert!(
            svg.trim_start().starts_with("<svg") && svg.trim_end().ends_with("</svg>"),
            "{id}.svg"
        );
        // Every labelled series has its legend entry drawn (plotters writes one text per entry).
        for label in files.labels.iter().filter(|l| !l.is_empty()) {
            let escaped = label
                .replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;");
            assert!(
                text.contains(&escaped),
                "{id}.svg lacks the legend entry '{label}'"
            );
        }
        let drawn = svg.matches("<polyline").count()
            + svg.matches("<circle").count()
            + svg.matches("<rect").count();
        assert!(drawn > series, "{id}.svg draws only {drawn} elements");
        let png = std::fs::read(&files.png).unwrap();
        assert_eq!(png_size(&png), fig.size(), "{id}.png size");
        assert!(png.len() > 10_000, "{id}.png is only {} bytes", png.len());
    }
    for t in TABLES {
        let path = dir.path().join(format!("{t}.csv"));
        let text = std::fs::read_to_string(&path).unwrap_or_else(|_| panic!("{t}.csv missing"));
        let lines: Vec<&str> = text.lines().collect();
        assert!(lines.len() >= 2, "{t}.csv has no data rows");
        let columns = lines[0].split(',').count();
        assert!(lines.iter().all(|l| !l.is_empty()), "{t}.csv");
        assert!(columns >= 2, "{t}.csv");
    }
    let html = std::fs::read_to_string(dir.path().join("report.html")).unwrap();
    assert_eq!(
        html.matches("<svg").count(),
        EXPECTED.len(),
        "inline figures"
    );
    assert!(html.contains("printing errors"));
    let md = std::fs::read_to_string(dir.path().join("report.md")).unwrap();
    for (id, _) in EXPECTED {
        assert!(
            md.contains(&format!("({id}.png)")),
            "report.md lacks {id}.png"
        );
    }
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("figures.json")).unwrap())
            .unwrap();
    assert_eq!(manifest.as_array().unwrap().len(), written.len());
}

#[test]
fn bad_settings_are_rejected_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let mut s = PaperSettings::quick();
    s.seeds = 1;
    let err = paper::run(&s, &out, &NoProgress).unwrap_err().to_string();
    assert!(err.contains("seeds"), "{err}");
    assert!(!out.exists());
}
