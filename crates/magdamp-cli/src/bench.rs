//! `magdamp bench run CONFIG --out DIR` and `magdamp bench check CONFIG`.

use anyhow::{anyhow, Result};
use clap::{Args, Subcommand};
use magdamp_bench::BenchError;
use std::path::PathBuf;

/// Run the shaker rig (real or virtual) closed-loop, or check its links.
#[derive(Args)]
pub struct BenchArgs {
    #[command(subcommand)]
    command: BenchCommand,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Run the bench: writes DIR/log.csv, DIR/summary.json (and, for the virtual rig,
    /// DIR/timeseries.csv). Exit status 1 if a safety fallback stopped the run.
    Run {
        /// The bench configuration (TOML).
        config: PathBuf,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Connect, read one second of samples and the driver's state; command nothing.
    Check {
        /// The bench configuration (TOML).
        config: PathBuf,
    },
}

/// Errors that are bad input keep their type, so that `main` exits 2 for them.
fn lift(e: BenchError) -> anyhow::Error {
    match e {
        BenchError::Config(s) => s.into(),
        BenchError::Model(m) => m.into(),
        other => other.into(),
    }
}

/// Runs a `bench` subcommand.
pub fn execute(args: BenchArgs) -> Result<()> {
    match args.command {
        BenchCommand::Run { config, out } => {
            let config = magdamp_bench::config::load(&config).map_err(lift)?;
            let bar = indicatif::ProgressBar::new((config.duration * 10.0).round() as u64);
            bar.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} bench {msg} [{bar:30}] {pos}/{len} (0.1 s)",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
            bar.set_message(config.name.clone());
            let report = magdamp_bench::run(&config, &out, &mut |t, _| {
                bar.set_position((t * 10.0).round() as u64)
            })
            .map_err(lift)?;
            bar.finish_and_clear();
            let s = &report.summary;
            let t = &s.timing;
            println!(
                "{}: {} samples over {:.3} s, stopped by {}; body displacement RMS {:.4} mm (laser)",
                s.name,
                s.log.rows,
                s.ran_s,
                s.stopped_by,
                s.measured.body_disp_m.rms * 1e3
            );
            if t.realtime {
                println!(
                    "timing: period error p50/p99/max {:.1}/{:.1}/{:.1} us, compute p50/p99/max {:.1}/{:.1}/{:.1} us, {} missed deadlines",
                    t.period_error_us.p50,
                    t.period_error_us.p99,
                    t.period_error_us.max,
                    t.compute_us.p50,
                    t.compute_us.p99,
                    t.compute_us.max,
                    t.missed_deadlines
                );
            }
            println!(
                "link: {} commands sent ({} coalesced), round trip p50/p99 {:.3}/{:.3} ms, zero confirmed: {}",
                s.link.commands_sent,
                s.link.commands_coalesced,
                s.link.round_trip_ms.p50,
                s.link.round_trip_ms.p99,
                s.link.zero_confirmed
            );
            for f in &s.fallbacks {
                eprintln!(
                    "fallback at {:.4} s (sample {}): {}",
                    f.time_s, f.sample, f.cause
                );
            }
            println!("written: {}", out.display());
            if report.faulted() {
                let cause = s.fallbacks.first().map_or("unknown", |f| f.cause.as_str());
                return Err(anyhow!("the run was stopped by a safety fallback: {cause}"));
            }
            Ok(())
        }
        BenchCommand::Check { config } => {
            let config = magdamp_bench::config::load(&config).map_err(lift)?;
            let report = magdamp_bench::check::check(&config).map_err(lift)?;
            for (what, value) in &report.lines {
                println!("{what:<28} {value}");
            }
            Ok(())
        }
    }
}
