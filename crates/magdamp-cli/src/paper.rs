//! `magdamp paper` (the paper's study as a report) and `magdamp psd` (Welch PSD of a CSV column).

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use magdamp_report::paper::{self, PaperSettings, Progress};
use std::path::Path;
use std::time::Instant;

struct Bar(ProgressBar);

impl Progress for Bar {
    fn set_length(&self, total: u64) {
        self.0.set_length(total);
    }
    fn inc(&self, n: u64) {
        self.0.inc(n);
    }
    fn message(&self, message: &str) {
        self.0.set_message(message.to_string());
    }
}

/// Runs every study into `out`.
pub fn paper(out: &Path, quick: bool, seeds: Option<u64>) -> Result<()> {
    let mut settings = if quick {
        PaperSettings::quick()
    } else {
        PaperSettings::default()
    };
    if let Some(n) = seeds {
        settings.seeds = n;
    }
    settings.command = std::env::args().collect::<Vec<_>>().join(" ");
    let bar = ProgressBar::new(0);
    bar.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:32} {pos}/{len} runs ({per_sec}, ~{eta} left) {msg}",
        )
        .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let start = Instant::now();
    let written = paper::run(&settings, out, &Bar(bar.clone()));
    bar.finish_and_clear();
    let written = written.context("magdamp paper")?;
    let figures: usize = written.iter().map(|w| w.figures.len()).sum();
    let tables: usize = written.iter().map(|w| w.tables.len()).sum();
    for w in &written {
        println!("{:<18} {}", w.study.id, w.study.headline);
    }
    println!(
        "\n{} studies, {figures} figures, {tables} tables in {:.1} s -> {}",
        written.len(),
        start.elapsed().as_secs_f64(),
        out.join("report.html").display()
    );
    Ok(())
}

/// Writes `f_hz,psd` rows of the Welch PSD of `column` of `csv_path` (sampled by its `t_s`
/// column; checked and computed by the study library's `psd`) to `out`.
pub fn psd(csv_path: &Path, column: &str, segment: Option<usize>, out: &Path) -> Result<()> {
    use magdamp_scenario::output::{read_columns, Column};
    let what = csv_path.display().to_string();
    let mut cols = read_columns(
        csv_path,
        &what,
        &[
            Column {
                header: "t_s",
                named_by: &what,
            },
            Column {
                header: column,
                named_by: "--column",
            },
        ],
    )?
    .into_iter();
    let (t, x) = (
        cols.next().unwrap_or_default(),
        cols.next().unwrap_or_default(),
    );
    let p = magdamp_study::psd::signal_psd(&t, &x, segment, &what, column)?;
    // Through a partial file renamed into place; a missing folder is created.
    magdamp_scenario::output::write_text(out, &p.csv())
        .with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "{column}: {} samples at {:.6} Hz, segment {} -> {} bins in {}",
        x.len(),
        p.rate_hz,
        p.segment,
        p.psd.frequencies.len(),
        out.display()
    );
    Ok(())
}
