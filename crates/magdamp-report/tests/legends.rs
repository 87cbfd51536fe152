//! No legend box of a shipped figure covers data. Each SVG of `magdamp paper --quick` is parsed
//! (roxmltree) and checked by `common/legend_check.rs`.

#[path = "common/legend_check.rs"]
mod legend_check;

use legend_check::check;
use magdamp_report::paper::{self, NoProgress, PaperSettings};
use std::path::Path;

#[test]
fn no_legend_covers_data_in_any_shipped_figure() {
    let dir = tempfile::tempdir().unwrap();
    let written = paper::run(&PaperSettings::quick(), dir.path(), &NoProgress).unwrap();
    let mut legends = 0;
    for files in written.iter().flat_map(|w| &w.figures) {
        let svg = std::fs::read_to_string(&files.svg).unwrap();
        let (n, overlaps) = check(&svg);
        legends += n;
        assert!(
            overlaps.is_empty(),
            "{}: {}",
            Path::new(&files.svg).display(),
            overlaps.join("; ")
        );
    }
    assert!(legends >= 20, "only {legends} legend boxes found");
}

#[test]
fn the_check_finds_a_legend_drawn_over_data() {
    // A hand-written SVG: a line straight through a legend box must be reported.
    let svg = r##"<svg xmlns="http://www.w3.org/2000/svg" width="100" height="100">
        <polyline fill="none" stroke="#D62728" points="0,50 100,50 "/>
        <rect x="40" y="40" width="20" height="20" fill="none" stroke="#A1A1A1"/>
        <line stroke="#D62728" x1="42" y1="45" x2="58" y2="45"/></svg>"##;
    let (n, overlaps) = check(svg);
    assert_eq!(n, 1);
    assert_eq!(overlaps.len(), 1, "{overlaps:?}");
    let clear = svg.replace("0,50 100,50", "0,90 100,90");
    assert!(check(&clear).1.is_empty());
}
