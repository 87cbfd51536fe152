//! `magdamp controllers SCENARIO --out DIR`: passive, PID (the paper's), skyhook, groundhook,
//! hybrid, LQR and tuned gains side by side on the same plant and the same road seeds; writes
//! `comparison.csv`, `comparison.md`, `comparison.json` and the figure `controllers.{svg,png}`.

use crate::tune::{self, Objective};
use anyhow::{Context, Result};
use magdamp_core::control::{LqrConfig, SkyhookConfig};
use magdamp_core::{
    simulate, ControllerSpec, DriveMode, Observer, Row, Scenario, StateSpace, Summary,
};
use magdamp_report::plot::{Axis, Figure, Legend, Panel, Series, PALETTE, PASSIVE};
use magdamp_scenario::{output, ScenarioError};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Arguments of `magdamp controllers`.
#[derive(Clone, Debug, clap::Args)]
pub struct ControllersArgs {
    /// A scenario file (TOML) or the name of an embedded preset: its plant, road and sensors.
    pub scenario: String,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Number of road seeds: simulation.seed, seed+1, ….
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// The objective the tuned row is tuned for.
    #[arg(long, value_enum, default_value_t = Objective::BodyAcc)]
    pub objective: Objective,
    /// Nelder–Mead iterations for the tuned row.
    #[arg(long, default_value_t = 40)]
    pub iterations: u64,
}

/// RMS of the wanted and delivered coil force over a run.
#[derive(Default)]
struct ForceRms {
    wanted: f64,
    coil: f64,
    n: u64,
}

impl Observer for ForceRms {
    fn observe(&mut self, row: &Row) {
        self.wanted += row.force_wanted_n * row.force_wanted_n;
        self.coil += row.coil_force_n * row.coil_force_n;
        self.n += 1;
    }
}

/// Mean metrics over the seeds.
#[derive(Clone, Debug, Serialize)]
struct Metrics {
    body_acc_rms_m_s2: f64,
    /// Per seed, in seed order.
    body_acc_rms_per_seed_m_s2: Vec<f64>,
    comfort_wk_rms_m_s2: Option<f64>,
    body_disp_rms_m: f64,
    deflection_rms_m: f64,
    tire_load_rms_n: f64,
    coil_loss_w: f64,
    wanted_force_rms_n: f64,
    coil_force_rms_n: f64,
}

fn run_all(base: &Scenario, controller: &ControllerSpec, seeds: &[u64]) -> Result<Metrics> {
    let runs: Vec<(Summary, ForceRms)> = seeds
        .par_iter()
        .map(|&seed| {
            let mut s = base.clone();
            s.controller = controller.clone();
            s.simulation.seed = seed;
            let mut f = ForceRms::default();
            let summary = simulate(&s, &mut f).with_context(|| format!("seed {seed}"))?;
            Ok((summary, f))
        })
        .collect::<Result<_>>()?;
    let n = runs.len() as f64;
    let mean = |g: &dyn Fn(&(Summary, ForceRms)) -> f64| runs.iter().map(g).sum::<f64>() / n;
    Ok(Metrics {
        body_acc_rms_m_s2: mean(&|(s, _)| s.whole.body_acc_m_s2.rms),
        body_acc_rms_per_seed_m_s2: runs
            .iter()
            .map(|(s, _)| s.whole.body_acc_m_s2.rms)
            .collect(),
        comfort_wk_rms_m_s2: runs
            .iter()
            .map(|(s, _)| s.comfort.map(|c| c.wk_rms_m_s2))
            .sum::<Option<f64>>()
            .map(|v| v / n),
        body_disp_rms_m: mean(&|(s, _)| s.whole.body_disp_m.rms),
        deflection_rms_m: mean(&|(s, _)| s.whole.deflection_m.rms),
        tire_load_rms_n: mean(&|(s, _)| s.whole.tire_force_n.rms),
        coil_loss_w: mean(&|(s, _)| s.power_w.mean_coil_loss),
        wanted_force_rms_n: mean(&|(_, f)| (f.wanted / f.n.max(1) as f64).sqrt()),
        coil_force_rms_n: mean(&|(_, f)| (f.coil / f.n.max(1) as f64).sqrt()),
    })
}

#[derive(Clone, Debug, Serialize)]
struct Entry {
    name: String,
    kind: &'static str,
    gains: String,
    metrics: Metrics,
    /// `100 (passive − this) / passive` per metric.
    reduction_percent: Reductions,
}

#[derive(Clone, Debug, Serialize)]
struct Reductions {
    body_acc: f64,
    /// Paired per seed: `100 (passive_k − this_k) / passive_k`.
    body_acc_per_seed: Vec<f64>,
    comfort_wk: Option<f64>,
    body_disp: f64,
    deflection: f64,
    tire_load: f64,
}

fn reductions(p: &Metrics, m: &Metrics) -> Reductions {
    let r = |a: f64, b: f64| 100.0 * (a - b) / a;
    Reductions {
        body_acc: r(p.body_acc_rms_m_s2, m.body_acc_rms_m_s2),
        body_acc_per_seed: p
            .body_acc_rms_per_seed_m_s2
            .iter()
            .zip(&m.body_acc_rms_per_seed_m_s2)
            .map(|(a, b)| r(*a, *b))
            .collect(),
        comfort_wk: p
            .comfort_wk_rms_m_s2
            .zip(m.comfort_wk_rms_m_s2)
            .map(|(a, b)| r(a, b)),
        body_disp: r(p.body_disp_rms_m, m.body_disp_rms_m),
        deflection: r(p.deflection_rms_m, m.deflection_rms_m),
        tire_load: r(p.tire_load_rms_n, m.tire_load_rms_n),
    }
}

/// The hand-chosen damping of the sky/ground laws: half of critical for the body on its
/// suspension-and-tyre mode, `c = ζ 2 m_s ω_b` with ζ = 0.5 and `ω_b` the lowest oscillating
/// passive mode.
fn hand_damping(scenario: &Scenario) -> f64 {
    let ss = StateSpace::from_quarter_car(&scenario.quarter_car);
    let wb = ss
        .eigenvalues()
        .iter()
        .filter(|l| l.im.abs() > 1e-9)
        .map(|l| l.norm())
        .fold(f64::INFINITY, f64::min);
    let wb = if wb.is_finite() {
        wb
    } else {
        (scenario.quarter_car.vehicle.tire_stiffness
            / (scenario.quarter_car.vehicle.sprung_mass
                + scenario.quarter_car.vehicle.unsprung_mass))
            .sqrt()
    };
    scenario.quarter_car.vehicle.sprung_mass * wb
}

fn describe(spec: &ControllerSpec) -> String {
    match spec {
        ControllerSpec::Passive => "coil off".into(),
        ControllerSpec::Pid(p) => {
            format!("kp = {:.4e}, kd = {:.4e}, ki = {:.4e}", p.kp, p.kd, p.ki)
        }
        ControllerSpec::Skyhook(c) => format!("c_sky = {:.4e} N*s/m", c.sky_damping),
        ControllerSpec::Groundhook(c) => format!("c_gnd = {:.4e} N*s/m", c.ground_damping),
        ControllerSpec::Hybrid(c) => format!(
            "c_sky = {:.4e}, c_gnd = {:.4e} N*s/m",
            c.sky_damping, c.ground_damping
        ),
        ControllerSpec::Lqr(c) => format!(
            "scales: acc {:?} m/s^2, defl {:?} m, tyre {:?} N, force {:.4e} N",
            c.acceleration_scale, c.deflection_scale, c.tire_load_scale, c.force_scale
        ),
        other => other.kind().into(),
    }
}

#[derive(Serialize)]
struct ComparisonReport<'a> {
    scenario: &'a str,
    driver_mode: &'static str,
    seeds: &'a [u64],
    tuned_objective: Objective,
    notes: &'a [String],
    entries: &'a [Entry],
}

fn outputs(dir: &Path) -> Vec<PathBuf> {
    [
        "comparison.csv",
        "comparison.md",
        "comparison.json",
        "controllers.svg",
        "controllers.png",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect()
}

fn fmt_opt(v: Option<f64>, scale: f64, digits: usize) -> String {
    v.map_or("—".into(), |v| format!("{:.*}", digits, v * scale))
}

/// Runs `magdamp controllers`.
pub fn run(args: &ControllersArgs) -> Result<()> {
    let files = outputs(&args.out);
    output::clear(&files)?;
    let scenario = magdamp_scenario::load(&args.scenario)?;
    if args.seeds == 0 {
        anyhow::bail!(ScenarioError::BadValue {
            key: "--seeds".into(),
            reason: "must be at least 1".into()
        });
    }
    let seeds: Vec<u64> = (0..args.seeds)
        .map(|k| scenario.simulation.seed + k)
        .collect();
    let qc = &scenario.quarter_car;
    let mut notes = Vec::new();

    // The contenders: the scenario's own gains where it has that kind, hand-chosen ones otherwise.
    let c = hand_damping(&scenario);
    let mut rows: Vec<(String, ControllerSpec)> = vec![("passive".into(), ControllerSpec::Passive)];
    match &scenario.controller {
        ControllerSpec::Pid(_) => rows.push(("PID (scenario)".into(), scenario.controller.clone())),
        _ if qc.driver.mode == DriveMode::Current => {
            let paper = magdamp_scenario::load("paper")?;
            rows.push(("PID (paper preset gains)".into(), paper.controller));
        }
        _ => notes.push(format!(
            "PID omitted: the paper preset's gains are in A (current mode); this scenario's driver is in {} mode",
            qc.driver.mode.unit()
        )),
    }
    let own =
        |kind: &str| (scenario.controller.kind() == kind).then(|| scenario.controller.clone());
    let sky = own("skyhook").unwrap_or(ControllerSpec::Skyhook(SkyhookConfig {
        sky_damping: c,
        ground_damping: 0.0,
    }));
    let ground = own("groundhook").unwrap_or(ControllerSpec::Groundhook(SkyhookConfig {
        sky_damping: 0.0,
        ground_damping: c,
    }));
    let hybrid = own("hybrid").unwrap_or(ControllerSpec::Hybrid(SkyhookConfig {
        sky_damping: 0.5 * c,
        ground_damping: 0.5 * c,
    }));
    // LQR: the scenario's weights, or the plant's Bryson defaults with the acceleration scale set
    // to the passive RMS body acceleration on these seeds (the default 1 m/s² would make the law
    // ask for almost nothing on a smooth road).
    let passive_acc = run_all(&scenario, &ControllerSpec::Passive, &seeds)?.body_acc_rms_m_s2;
    let lqr = own("lqr").unwrap_or(ControllerSpec::Lqr(LqrConfig {
        acceleration_scale: Some(passive_acc),
        ..LqrConfig::default_for(qc)
    }));
    notes.push(format!(
        "hand-chosen sky/ground damping {c:.4e} N*s/m = 0.5 x critical of the body mode (m_s w_b); hybrid = half of each; \
         LQR weights {} (see README, magdamp linear)",
        if own("lqr").is_some() {
            "from the scenario".to_string()
        } else {
            format!("Bryson scales from the plant, acceleration scale = passive RMS {passive_acc:.4e} m/s^2")
        }
    ));
    rows.push(("skyhook".into(), sky));
    rows.push(("groundhook".into(), ground));
    rows.push(("hybrid".into(), hybrid.clone()));
    rows.push(("LQR".into(), lqr));

    // Tuned: the hybrid law, from the hand-chosen start, on the same seeds.
    eprintln!(
        "tuning the hybrid law ({} seeds, at most {} iterations)…",
        seeds.len(),
        args.iterations
    );
    let tuned_base = Scenario {
        controller: hybrid,
        ..scenario.clone()
    };
    let params = tune::params(&tuned_base)?;
    let opt = tune::optimise(
        &tuned_base,
        params,
        args.objective,
        &seeds,
        (None, None),
        args.iterations,
    )
    .context("tuning the hybrid law")?;
    let tuned = opt.controller(&tuned_base.controller);
    notes.push(format!(
        "tuned: the hybrid law tuned by Nelder-Mead for {} over the same seeds ({})",
        serde_json::to_value(args.objective)?.as_str().unwrap_or(""),
        opt.describe()
    ));
    rows.push(("hybrid, tuned".into(), tuned));

    let bar = indicatif::ProgressBar::new(rows.len() as u64).with_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} controllers {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let mut metrics = Vec::new();
    for (name, spec) in &rows {
        bar.set_message(name.clone());
        metrics
            .push(run_all(&scenario, spec, &seeds).with_context(|| format!("controller {name}"))?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let passive = metrics[0].clone();
    let entries: Vec<Entry> = rows
        .iter()
        .zip(&metrics)
        .map(|((name, spec), m)| Entry {
            name: name.clone(),
            kind: spec.kind(),
            gains: describe(spec),
            metrics: m.clone(),
            reduction_percent: reductions(&passive, m),
        })
        .collect();

    // CSV (SI), Markdown (readable units), JSON, figure.
    let mut csv = String::from(
        "controller,kind,body_acc_rms_m_s2,comfort_wk_rms_m_s2,body_disp_rms_m,deflection_rms_m,tire_load_rms_n,\
         coil_loss_w,wanted_force_rms_n,coil_force_rms_n,body_acc_reduction_pct,comfort_reduction_pct,\
         body_disp_reduction_pct,deflection_reduction_pct,tire_load_reduction_pct,gains\n",
    );
    let opt_s = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:?}"));
    for e in &entries {
        let (m, r) = (&e.metrics, &e.reduction_percent);
        csv += &format!(
            "\"{}\",{},{:?},{},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{},{:?},{:?},{:?},\"{}\"\n",
            e.name,
            e.kind,
            m.body_acc_rms_m_s2,
            opt_s(m.comfort_wk_rms_m_s2),
            m.body_disp_rms_m,
            m.deflection_rms_m,
            m.tire_load_rms_n,
            m.coil_loss_w,
            m.wanted_force_rms_n,
            m.coil_force_rms_n,
            r.body_acc,
            opt_s(r.comfort_wk),
            r.body_disp,
            r.deflection,
            r.tire_load,
            e.gains
        );
    }
    let mut md = format!(
        "Controllers on `{}` ({} mode), mean over road seeds {:?}. Reductions against passive in parentheses.\n\n\
         | controller | body acc. RMS (m/s²) | Wk RMS (m/s²) | body disp. RMS (mm) | deflection RMS (mm) | tyre load RMS (N) | coil loss (W) | wanted / delivered force RMS (N) |\n\
         |---|---|---|---|---|---|---|---|\n",
        scenario.name,
        qc.driver.mode.unit(),
        seeds
    );
    for e in &entries {
        let (m, r) = (&e.metrics, &e.reduction_percent);
        let pct = |v: f64| format!("{v:+.1} %");
        let force = if matches!(e.kind, "passive" | "pid" | "constant" | "scheduled") {
            format!("— / {:.3}", m.coil_force_rms_n)
        } else {
            format!("{:.3} / {:.3}", m.wanted_force_rms_n, m.coil_force_rms_n)
        };
        md += &format!(
            "| {} | {:.4} ({}) | {} ({}) | {:.4} ({}) | {:.4} ({}) | {:.2} ({}) | {:.3e} | {} |\n",
            e.name,
            m.body_acc_rms_m_s2,
            pct(r.body_acc),
            fmt_opt(m.comfort_wk_rms_m_s2, 1.0, 4),
            r.comfort_wk.map_or("—".into(), pct),
            m.body_disp_rms_m * 1e3,
            pct(r.body_disp),
            m.deflection_rms_m * 1e3,
            pct(r.deflection),
            m.tire_load_rms_n,
            pct(r.tire_load),
            m.coil_loss_w,
            force
        );
    }
    md += "\n";
    for n in &notes {
        md += &format!("- {n}\n");
    }
    for e in &entries {
        md += &format!("- {}: {}\n", e.name, e.gains);
    }

    let written = (|| -> Result<()> {
        output::write_text(&args.out.join("comparison.csv"), &csv)?;
        output::write_text(&args.out.join("comparison.md"), &md)?;
        output::write_json(
            &args.out.join("comparison.json"),
            &ComparisonReport {
                scenario: &scenario.name,
                driver_mode: qc.driver.mode.unit(),
                seeds: &seeds,
                tuned_objective: args.objective,
                notes: &notes,
                entries: &entries,
            },
        )?;
        figure(&scenario.name, &entries)
            .save(&args.out)
            .context("figure controllers")?;
        Ok(())
    })();
    written.inspect_err(|_| {
        let _ = output::clear(&files);
    })?;
    print!("{md}");
    println!("\nwritten: {}", args.out.display());
    Ok(())
}

/// A value with its low and high bar.
type Bar = (f64, f64, f64);

fn figure(name: &str, entries: &[Entry]) -> Figure {
    let color = |i: usize| {
        if i == 0 {
            PASSIVE
        } else {
            PALETTE[(i - 1) % PALETTE.len()]
        }
    };
    let panel = |title: &str, get: &dyn Fn(&Reductions) -> Option<Bar>| {
        let series = entries
            .iter()
            .enumerate()
            .filter_map(|(i, e)| {
                get(&e.reduction_percent).map(|(v, lo, hi)| {
                    Series::error_bars(
                        e.name.clone(),
                        color(i),
                        vec![(i as f64, v)],
                        vec![(lo, hi)],
                    )
                })
            })
            .collect();
        Panel::new(
            title,
            Axis::linear("controller (legend order)").range(-0.5, entries.len() as f64 + 1.5),
            Axis::linear("reduction against passive (%)"),
            series,
        )
        .legend(Legend::UpperRight)
    };
    let flat = |v: f64| Some((v, v, v));
    Figure::panels(
        "controllers",
        format!("Controllers against passive: {name} (mean over seeds; bars: range of the paired per-seed reduction)"),
        2,
        vec![
            panel("body acceleration RMS", &|r| {
                let lo = r.body_acc_per_seed.iter().copied().fold(f64::INFINITY, f64::min);
                let hi = r.body_acc_per_seed.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                Some((r.body_acc, lo, hi))
            }),
            panel("Wk-weighted RMS (ISO 2631)", &|r| r.comfort_wk.and_then(flat)),
            panel("body displacement RMS", &|r| flat(r.body_disp)),
            panel("deflection RMS", &|r| flat(r.deflection)),
        ],
    )
}
