//! `magdamp paper` (the paper's study as a report) and `magdamp psd` (Welch PSD of a CSV column).

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use magdamp_core::analysis::{default_segment, welch};
use magdamp_report::paper::{self, PaperSettings, Progress};
use magdamp_scenario::BadInput;
use std::fmt::Write as _;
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
/// column) to `out`.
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
    if x.len() < 4 {
        return Err(
            BadInput::new(what, format!("{} rows; the PSD needs at least 4", x.len())).into(),
        );
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt > 0.0) {
        return Err(BadInput::new(what, "column t_s must increase").into());
    }
    if let Some(k) = t
        .windows(2)
        .position(|w| ((w[1] - w[0]) - dt).abs() > 1e-6 * dt)
    {
        return Err(BadInput::new(
            what,
            format!(
                "column t_s is not uniformly sampled (line {}: step {} s, mean {dt} s)",
                k + 3,
                t[k + 1] - t[k]
            ),
        )
        .into());
    }
    let segment = segment.unwrap_or_else(|| default_segment(x.len()));
    let p = welch(&x, 1.0 / dt, segment)
        .map_err(|e| BadInput::new(format!("--segment {segment}"), e.to_string()))?;
    if let Some(bin) = p.density.iter().position(|d| !d.is_finite()) {
        return Err(BadInput::new(
            what,
            format!(
                "the PSD of column {column} is not finite from {:e} Hz on: its values are too large to square (largest magnitude {:e})",
                p.frequencies[bin],
                x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
            ),
        )
        .into());
    }
    let mut text = String::from("f_hz,psd\n");
    for (fr, d) in p.frequencies.iter().zip(&p.density) {
        let _ = writeln!(text, "{fr:e},{d:e}");
    }
    // Through a partial file renamed into place; a missing folder is created.
    magdamp_scenario::output::write_text(out, &text)
        .with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "{column}: {} samples at {:.6} Hz, segment {segment} -> {} bins in {}",
        x.len(),
        1.0 / dt,
        p.frequencies.len(),
        out.display()
    );
    Ok(())
}
