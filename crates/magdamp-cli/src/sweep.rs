//! `magdamp sweep SPEC --out DIR` and `magdamp sweep merge DIR… --out DIR`: the CLI of
//! `magdamp-batch`, with an indicatif progress bar (runs done, rate, time left).

use anyhow::Result;
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use magdamp_batch::{load_spec, merge, run_sweep, Plan, Progress, Shard, SweepOptions};
use std::path::PathBuf;

/// Arguments of `magdamp sweep`.
#[derive(Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct SweepArgs {
    #[command(subcommand)]
    command: Option<SweepCommand>,
    /// The sweep file (TOML): base scenario, [set], [axes], seeds, samples.
    #[arg(required = true)]
    spec: Option<PathBuf>,
    /// Output directory: sweep.json, runs.csv, runs.parquet, summary.json.
    #[arg(long, required_unless_present = "check")]
    out: Option<PathBuf>,
    /// Continue the sweep in DIR where it stopped (no run lost or repeated).
    #[arg(long, conflicts_with = "overwrite")]
    resume: bool,
    /// Delete the sweep already in DIR and start over.
    #[arg(long)]
    overwrite: bool,
    /// Run only shard I of N (0 ≤ I < N): the runs whose index is I modulo N.
    #[arg(long, value_name = "I/N", value_parser = Shard::parse)]
    shard: Option<Shard>,
    /// Worker threads (default: RAYON_NUM_THREADS, else one per core; at most 8 per core).
    #[arg(long, default_value_t = 0, value_parser = threads_in_range)]
    threads: usize,
    /// Check the sweep file and print its plan; run nothing.
    #[arg(long)]
    check: bool,
}

#[derive(Subcommand)]
enum SweepCommand {
    /// Join the shard directories of one sweep into one result, identical to an unsharded run.
    Merge {
        /// The shard directories (all N of them).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
        /// Delete a sweep already in the output directory.
        #[arg(long)]
        overwrite: bool,
    },
}

/// The progress bar on stderr (hidden when stderr is not a terminal).
struct Bar {
    bar: ProgressBar,
    errors: u64,
}

impl Bar {
    fn new() -> Bar {
        let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
        Bar { bar, errors: 0 }
    }
}

impl Progress for Bar {
    fn phase(&mut self, what: &str) {
        if what != "running" {
            self.bar.set_style(
                ProgressStyle::with_template("{spinner} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            self.bar.set_message(format!("{what} …"));
            self.bar.tick();
        }
    }

    fn start(&mut self, total: u64, done: u64) {
        self.bar.set_length(total);
        self.bar.set_position(done);
        self.bar.reset_eta();
        self.bar.set_style(
            ProgressStyle::with_template(
                "{bar:40} {pos}/{len} runs  {rate}  {elapsed_precise} elapsed, ETA {eta_precise}  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .with_key(
                "rate",
                |state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write| {
                    let _ = write!(w, "{}", per_second(state.per_sec()));
                },
            ),
        );
        self.bar.set_message("");
    }

    fn advance(&mut self, failed: bool) {
        if failed {
            self.errors += 1;
            self.bar.set_message(format!("{} error rows", self.errors));
        }
        self.bar.inc(1);
    }
}

impl Drop for Bar {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// A rate as people write it: three significant figures at most ("49.6/s", "1230/s", "0.25/s").
pub fn per_second(rate: f64) -> String {
    if !(rate.is_finite() && rate > 0.0) {
        return "0/s".into();
    }
    let digits = (2 - rate.log10().floor() as i32).max(0) as usize;
    let text = format!("{rate:.digits$}");
    let text = if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    };
    format!("{text}/s")
}

/// Runs `magdamp sweep …`.
pub fn execute(args: SweepArgs) -> Result<()> {
    if let Some(SweepCommand::Merge {
        dirs,
        out,
        overwrite,
    }) = args.command
    {
        let r = merge(&dirs, &out, overwrite)?;
        println!(
            "merged {} shards: {} runs ({} errors) -> {}",
            r.shards,
            r.runs,
            r.errors,
            out.display()
        );
        return Ok(());
    }
    let spec_path = args.spec.ok_or_else(|| {
        magdamp_scenario::BadInput::new("sweep", "give a sweep file (or `merge DIR…`)")
    })?;
    let plan = Plan::new(load_spec(&spec_path)?)?;
    let shard = args.shard.unwrap_or(Shard::WHOLE);
    if args.check {
        magdamp_batch::pool(args.threads)?.install(|| plan.validate())?;
        print_plan(&plan, shard);
        return Ok(());
    }
    let out = args
        .out
        .ok_or_else(|| magdamp_scenario::BadInput::new("sweep", "--out DIR is required"))?;
    let options = SweepOptions {
        shard,
        threads: args.threads,
        resume: args.resume,
        overwrite: args.overwrite,
    };
    let report = {
        let mut bar = Bar::new();
        run_sweep(&plan, &out, &options, &mut bar)?
    };
    let secs = report.elapsed.as_secs_f64();
    let rate = if secs > 0.0 {
        report.ran as f64 / secs
    } else {
        0.0
    };
    let shard_text = if shard.is_whole() {
        String::new()
    } else {
        format!(" (shard {}/{})", shard.index, shard.count)
    };
    println!(
        "{}{}: {} runs, {} new{} ({} errors) in {:.2} s on {} threads, {} -> {}",
        plan.spec.name,
        shard_text,
        report.runs,
        report.ran,
        if report.resumed > 0 {
            format!(", {} resumed", report.resumed)
        } else {
            String::new()
        },
        report.errors,
        secs,
        report.threads,
        per_second(rate),
        out.display()
    );
    if !report.summary {
        println!("join the shards with `magdamp sweep merge DIR… --out DIR` for summary.json");
    }
    Ok(())
}

fn print_plan(plan: &Plan, shard: Shard) {
    let spec = &plan.spec;
    println!("sweep \"{}\" on base {}", spec.name, spec.base.name);
    for (path, value) in &spec.set {
        println!("  set  {} = {value}", path.join("."));
    }
    for a in &spec.axes {
        let values: Vec<String> = a.values.iter().map(|v| v.to_string()).collect();
        println!(
            "  axis {} ({} values): {}",
            a.key,
            a.values.len(),
            values.join(", ")
        );
    }
    println!(
        "  {} grid points{}, {} seeds each: {} runs",
        plan.point_count(),
        if plan.point_count() < plan.grid_size {
            format!(" (sampled from {})", plan.grid_size)
        } else {
            String::new()
        },
        spec.seeds.len(),
        plan.run_count()
    );
    if !shard.is_whole() {
        println!(
            "  shard {}/{}: {} runs",
            shard.index,
            shard.count,
            shard.len(plan.run_count())
        );
    }
    println!("ok: every grid point reads as a scenario");
}

/// `--threads`: 0 (the default) up to [`magdamp_batch::max_threads`].
fn threads_in_range(text: &str) -> std::result::Result<usize, String> {
    let n: usize = text
        .parse()
        .map_err(|_| format!("\"{text}\" is not a whole number"))?;
    let most = magdamp_batch::max_threads();
    if n <= most {
        Ok(n)
    } else {
        Err(format!(
            "{n} is more than {most} ({} per core on this machine)",
            magdamp_batch::THREADS_PER_CORE
        ))
    }
}
