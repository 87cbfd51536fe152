//! `magdamp tune SCENARIO --objective … --out DIR`: the controller's gains optimised for an
//! objective averaged over several road seeds (Nelder–Mead, argmin), with constraints as exterior
//! penalties; writes the search history, a summary and the tuned scenario as TOML `run` accepts.

use anyhow::{bail, Context, Result};
use argmin::core::{CostFunction, Executor, State};
use argmin::solver::neldermead::NelderMead;
use magdamp_core::control::{LqrConfig, PidConfig, SkyhookConfig};
use magdamp_core::{simulate, ControllerSpec, DriveMode, Scenario, Summary};
use magdamp_scenario::{output, ScenarioError};
use rayon::prelude::*;
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// What `tune` minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Objective {
    /// RMS body acceleration, m/s².
    BodyAcc,
    /// ISO 2631-1 Wk-weighted RMS body acceleration, m/s² (ride comfort).
    Comfort,
    /// RMS body displacement, m (the paper's PID objective).
    BodyDisp,
}

impl Objective {
    fn name(self) -> &'static str {
        match self {
            Objective::BodyAcc => "RMS body acceleration (m/s^2)",
            Objective::Comfort => "Wk-weighted RMS body acceleration (m/s^2)",
            Objective::BodyDisp => "RMS body displacement (m)",
        }
    }

    fn of(self, s: &Summary) -> Result<f64> {
        Ok(match self {
            Objective::BodyAcc => s.whole.body_acc_m_s2.rms,
            Objective::BodyDisp => s.whole.body_disp_m.rms,
            Objective::Comfort => match &s.comfort {
                Some(c) => c.wk_rms_m_s2,
                None => bail!(ScenarioError::BadValue {
                    key: "simulation.output_step".into(),
                    reason: "too coarse for the ISO 2631 Wk filter; use --objective body-acc or a finer output_step".into(),
                }),
            },
        })
    }
}

/// Arguments of `magdamp tune`.
#[derive(Clone, Debug, clap::Args)]
pub struct TuneArgs {
    /// A scenario file (TOML) or the name of an embedded preset; its controller is tuned.
    pub scenario: String,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// What to minimise (averaged over the seeds).
    #[arg(long, value_enum, default_value_t = Objective::BodyAcc)]
    pub objective: Objective,
    /// Number of road seeds: simulation.seed, seed+1, ….
    #[arg(long, default_value_t = 5)]
    pub seeds: u64,
    /// Upper limit of the mean RMS deflection, e.g. "8 mm" (a penalty beyond it).
    #[arg(long)]
    pub max_deflection: Option<String>,
    /// Upper limit of the mean RMS dynamic tyre load, e.g. "1 kN" (a penalty beyond it).
    #[arg(long)]
    pub max_tire_load: Option<String>,
    /// Nelder–Mead iterations at most.
    #[arg(long, default_value_t = 60)]
    pub iterations: u64,
    /// Start from NAME=VALUE (SI) instead of the scenario's value (repeatable).
    #[arg(long = "start", value_name = "NAME=VALUE")]
    pub start: Vec<String>,
}

/// A tuned parameter.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Param {
    name: &'static str,
    unit: &'static str,
    /// Searched as `ln(value)` (positive gains and scales) or as the value (signed PID gains).
    log: bool,
    start: f64,
    /// Initial simplex step in the search coordinate.
    #[serde(skip)]
    step: f64,
}

fn pid_unit(mode: DriveMode, what: &str) -> &'static str {
    match (mode, what) {
        (DriveMode::Voltage, "kp") => "V/m",
        (DriveMode::Current, "kp") => "A/m",
        (DriveMode::Force, "kp") => "N/m",
        (DriveMode::Voltage, "kd") => "V*s/m",
        (DriveMode::Current, "kd") => "A*s/m",
        (DriveMode::Force, "kd") => "N*s/m",
        (DriveMode::Voltage, _) => "V/(m*s)",
        (DriveMode::Current, _) => "A/(m*s)",
        (DriveMode::Force, _) => "N/(m*s)",
    }
}

/// The parameters of the scenario's controller and where the search starts.
pub(crate) fn params(scenario: &Scenario) -> Result<Vec<Param>> {
    let log = |name, unit, start: f64| Param {
        name,
        unit,
        log: true,
        start,
        step: 2f64.ln(),
    };
    let mode = scenario.quarter_car.driver.mode;
    Ok(match &scenario.controller {
        ControllerSpec::Skyhook(c) => vec![log("sky_damping", "N*s/m", c.sky_damping)],
        ControllerSpec::Groundhook(c) => vec![log("ground_damping", "N*s/m", c.ground_damping)],
        ControllerSpec::Hybrid(c) => vec![
            log("sky_damping", "N*s/m", c.sky_damping),
            log("ground_damping", "N*s/m", c.ground_damping),
        ],
        ControllerSpec::Lqr(c) => {
            let mut v = Vec::new();
            if let Some(a) = c.acceleration_scale {
                v.push(log("acceleration_scale", "m/s^2", a));
            }
            if let Some(d) = c.deflection_scale {
                v.push(log("deflection_scale", "m", d));
            }
            if let Some(t) = c.tire_load_scale {
                v.push(log("tire_load_scale", "N", t));
            }
            // The force scale alone only rescales the cost when it is the only term.
            if !v.is_empty() {
                v.push(log("force_scale", "N", c.force_scale));
            } else {
                bail!(ScenarioError::BadValue {
                    key: "controller.force_scale".into(),
                    reason: "an LQR with no acceleration, deflection or tyre-load scale has nothing to trade; give one".into(),
                });
            }
            v
        }
        ControllerSpec::Pid(p) => {
            // Scales where a gain is zero: the driver's whole range for 1 mm, 1 cm/s, 1 mm·s.
            let (_, limit) = scenario
                .quarter_car
                .driver
                .command_range(&scenario.quarter_car.coil);
            let lin = |name, start: f64, scale: f64| Param {
                name,
                unit: pid_unit(mode, name),
                log: false,
                start,
                step: if start != 0.0 {
                    0.5 * start.abs()
                } else {
                    scale
                },
            };
            vec![lin("kp", p.kp, limit / 1e-3), lin("kd", p.kd, limit / 1e-2)]
        }
        other => bail!(ScenarioError::BadValue {
            key: "controller.kind".into(),
            reason: format!(
                "\"{}\" has no gains to tune (tune skyhook, groundhook, hybrid, lqr or pid)",
                other.kind()
            ),
        }),
    })
}

/// The controller with the parameters `values` (natural units).
fn apply(spec: &ControllerSpec, names: &[&str], values: &[f64]) -> ControllerSpec {
    let get = |n: &str| names.iter().position(|x| *x == n).map(|i| values[i]);
    match spec {
        ControllerSpec::Skyhook(c) | ControllerSpec::Groundhook(c) | ControllerSpec::Hybrid(c) => {
            let c = SkyhookConfig {
                sky_damping: get("sky_damping").unwrap_or(c.sky_damping),
                ground_damping: get("ground_damping").unwrap_or(c.ground_damping),
            };
            match spec {
                ControllerSpec::Skyhook(_) => ControllerSpec::Skyhook(c),
                ControllerSpec::Groundhook(_) => ControllerSpec::Groundhook(c),
                _ => ControllerSpec::Hybrid(c),
            }
        }
        ControllerSpec::Lqr(c) => ControllerSpec::Lqr(LqrConfig {
            acceleration_scale: get("acceleration_scale").or(c.acceleration_scale),
            deflection_scale: get("deflection_scale").or(c.deflection_scale),
            tire_load_scale: get("tire_load_scale").or(c.tire_load_scale),
            force_scale: get("force_scale").unwrap_or(c.force_scale),
        }),
        ControllerSpec::Pid(p) => ControllerSpec::Pid(PidConfig {
            kp: get("kp").unwrap_or(p.kp),
            kd: get("kd").unwrap_or(p.kd),
            ..p.clone()
        }),
        other => other.clone(),
    }
}

/// Mean metrics of one controller over the seeds.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Evaluation {
    /// The objective per seed.
    objective_per_seed: Vec<f64>,
    /// Mean objective.
    objective: f64,
    /// Mean RMS deflection, m.
    deflection_rms_m: f64,
    /// Mean RMS dynamic tyre load, N.
    tire_load_rms_n: f64,
    /// Mean RMS body acceleration, m/s².
    body_acc_rms_m_s2: f64,
    /// Mean RMS body displacement, m.
    body_disp_rms_m: f64,
    /// Mean Wk-weighted RMS body acceleration, m/s², where available.
    comfort_wk_rms_m_s2: Option<f64>,
}

fn evaluate(
    base: &Scenario,
    controller: &ControllerSpec,
    seeds: &[u64],
    objective: Objective,
) -> Result<Evaluation> {
    let summaries: Vec<Summary> = seeds
        .par_iter()
        .map(|&seed| {
            let mut s = base.clone();
            s.controller = controller.clone();
            s.simulation.seed = seed;
            simulate(&s, &mut ()).with_context(|| format!("seed {seed}"))
        })
        .collect::<Result<_>>()?;
    let n = summaries.len() as f64;
    let mean = |f: &dyn Fn(&Summary) -> f64| summaries.iter().map(f).sum::<f64>() / n;
    let objective_per_seed = summaries
        .iter()
        .map(|s| objective.of(s))
        .collect::<Result<Vec<_>>>()?;
    Ok(Evaluation {
        objective: objective_per_seed.iter().sum::<f64>() / n,
        objective_per_seed,
        deflection_rms_m: mean(&|s| s.whole.deflection_m.rms),
        tire_load_rms_n: mean(&|s| s.whole.tire_force_n.rms),
        body_acc_rms_m_s2: mean(&|s| s.whole.body_acc_m_s2.rms),
        body_disp_rms_m: mean(&|s| s.whole.body_disp_m.rms),
        comfort_wk_rms_m_s2: summaries
            .iter()
            .map(|s| s.comfort.map(|c| c.wk_rms_m_s2))
            .sum::<Option<f64>>()
            .map(|v| v / n),
    })
}

/// One point of the search.
#[derive(Clone, Debug, Serialize)]
pub(crate) struct Record {
    evaluation: usize,
    values: Vec<f64>,
    /// `None` when the run failed (diverged, or the LQR design failed).
    result: Option<Evaluation>,
    penalty: f64,
    cost: f64,
    error: Option<String>,
}

struct Problem<'a> {
    base: &'a Scenario,
    params: &'a [Param],
    names: Vec<&'static str>,
    seeds: Vec<u64>,
    objective: Objective,
    limits: (Option<f64>, Option<f64>),
    /// The passive objective: the scale of the penalty.
    reference: f64,
    history: Mutex<Vec<Record>>,
    /// Costs of points already run (by bit pattern): Nelder–Mead revisits its start.
    cache: Mutex<std::collections::HashMap<Vec<u64>, f64>>,
    bar: indicatif::ProgressBar,
}

/// Penalty weight: a constraint exceeded by 10 % costs as much as the passive objective.
const PENALTY: f64 = 100.0;
/// Cost of a point whose runs fail: far above any feasible one.
const FAILED: f64 = 1e6;

impl Problem<'_> {
    fn values(&self, theta: &[f64]) -> Vec<f64> {
        self.params
            .iter()
            .zip(theta)
            .map(|(p, t)| if p.log { t.exp() } else { *t })
            .collect()
    }

    fn penalty(&self, e: &Evaluation) -> f64 {
        let over =
            |v: f64, limit: Option<f64>| limit.map_or(0.0, |l| (v / l - 1.0).max(0.0).powi(2));
        PENALTY
            * self.reference
            * (over(e.deflection_rms_m, self.limits.0) + over(e.tire_load_rms_n, self.limits.1))
    }

    fn record(&self, values: Vec<f64>) -> Record {
        let spec = apply(&self.base.controller, &self.names, &values);
        let mut history = self.history.lock().unwrap_or_else(|e| e.into_inner());
        let evaluation = history.len();
        drop(history);
        let rec = match evaluate(self.base, &spec, &self.seeds, self.objective) {
            Ok(e) => {
                let penalty = self.penalty(&e);
                Record {
                    evaluation,
                    values,
                    cost: e.objective + penalty,
                    result: Some(e),
                    penalty,
                    error: None,
                }
            }
            Err(err) => Record {
                evaluation,
                values,
                result: None,
                penalty: 0.0,
                cost: FAILED * self.reference,
                error: Some(format!("{err:#}")),
            },
        };
        history = self.history.lock().unwrap_or_else(|e| e.into_inner());
        history.push(rec.clone());
        let best = history.iter().map(|r| r.cost).fold(f64::INFINITY, f64::min);
        self.bar.inc(1);
        self.bar.set_message(format!("best cost {best:.6e}"));
        rec
    }
}

/// The problem as argmin sees it (borrowed, so the history stays with the caller).
struct Search<'a, 'b>(&'a Problem<'b>);

impl CostFunction for Search<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Self::Param) -> Result<f64, argmin::core::Error> {
        let values = self.0.values(theta);
        let key: Vec<u64> = values.iter().map(|v| v.to_bits()).collect();
        let cached = self
            .0
            .cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .get(&key)
            .copied();
        if let Some(c) = cached {
            return Ok(c);
        }
        let cost = self.0.record(values).cost;
        self.0
            .cache
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .insert(key, cost);
        Ok(cost)
    }
}

fn quantity(text: &str, dim: magdamp_units::Dimension, flag: &str) -> Result<f64> {
    let bad = |reason: String| ScenarioError::BadValue {
        key: flag.into(),
        reason,
    };
    let q = magdamp_units::parse_quantity(text).map_err(|e| bad(e.to_string()))?;
    if q.dimension != dim && !(q.dimension.is_dimensionless()) {
        bail!(bad(format!(
            "\"{text}\" is a {}, expected a {}",
            q.dimension.describe(),
            dim.describe()
        )));
    }
    if !(q.value > 0.0 && q.value.is_finite()) {
        bail!(bad("must be positive".into()));
    }
    Ok(q.value)
}

#[derive(Serialize)]
struct TuneReport<'a> {
    scenario: &'a str,
    controller: &'static str,
    objective: Objective,
    objective_description: &'static str,
    seeds: &'a [u64],
    max_deflection_rms_m: Option<f64>,
    max_tire_load_rms_n: Option<f64>,
    parameters: &'a [Param],
    evaluations: usize,
    iterations: u64,
    termination: String,
    passive: &'a Evaluation,
    start: &'a Record,
    tuned: &'a Record,
    tuned_values: Vec<(&'static str, f64, &'static str)>,
    reduction_vs_passive_percent: f64,
    reduction_vs_start_percent: f64,
}

/// The TOML text the scenario came from and the folder relative paths are taken from.
fn source_text(scenario: &str) -> Result<(String, PathBuf)> {
    let path = Path::new(scenario);
    if path.is_file() {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::Io {
            path: path.to_path_buf(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        return Ok((text, dir));
    }
    let p = magdamp_scenario::preset(scenario).context("unknown preset")?;
    Ok((p.toml.to_string(), PathBuf::from(".")))
}

/// The scenario's TOML with its `[controller]` set to the tuned values (bare SI numbers).
fn tuned_toml(
    scenario: &str,
    tuned: &Scenario,
    params: &[Param],
    values: &[f64],
    note: &str,
) -> Result<String> {
    let (text, dir) = source_text(scenario)?;
    let mut table: toml::Table = text.parse().context("re-reading the scenario")?;
    // A recorded road's path is relative to the scenario's folder: make it absolute.
    if let Some(toml::Value::Table(road)) = table.get_mut("road") {
        if let Some(toml::Value::String(p)) = road.get("path") {
            let abs = std::path::absolute(dir.join(p)).unwrap_or_else(|_| dir.join(p));
            road.insert(
                "path".into(),
                toml::Value::String(abs.display().to_string()),
            );
        }
    }
    let controller = table
        .entry("controller")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    let toml::Value::Table(c) = controller else {
        bail!("[controller] is not a table");
    };
    c.insert(
        "kind".into(),
        toml::Value::String(tuned.controller.kind().into()),
    );
    for (p, v) in params.iter().zip(values) {
        c.insert(p.name.into(), toml::Value::Float(*v));
    }
    let name = format!("{} (tuned)", tuned.name);
    table.insert("name".into(), toml::Value::String(name));
    let body = toml::to_string(&table).context("writing TOML")?;
    Ok(format!(
        "# {note}\n# Tuned values are bare SI numbers: {}.\n{body}",
        params
            .iter()
            .map(|p| format!("{} in {}", p.name, p.unit))
            .collect::<Vec<_>>()
            .join(", ")
    ))
}

fn outputs(dir: &Path) -> Vec<PathBuf> {
    ["history.csv", "tune.json", "tuned.toml"]
        .iter()
        .map(|f| dir.join(f))
        .collect()
}

/// The outcome of a search.
pub(crate) struct Optimised {
    params: Vec<Param>,
    passive: Evaluation,
    start: Record,
    best: Record,
    history: Vec<Record>,
    iterations: u64,
    termination: String,
}

impl Optimised {
    /// The tuned controller.
    pub(crate) fn controller(&self, base: &ControllerSpec) -> ControllerSpec {
        let names: Vec<&str> = self.params.iter().map(|p| p.name).collect();
        apply(base, &names, &self.best.values)
    }

    /// `name = value unit` of the tuned parameters.
    pub(crate) fn describe(&self) -> String {
        self.params
            .iter()
            .zip(&self.best.values)
            .map(|(p, v)| format!("{} = {v:.4e} {}", p.name, p.unit))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

/// Searches the gains of `scenario`'s controller from `params`' start values.
pub(crate) fn optimise(
    scenario: &Scenario,
    params: Vec<Param>,
    objective: Objective,
    seeds: &[u64],
    limits: (Option<f64>, Option<f64>),
    max_iterations: u64,
) -> Result<Optimised> {
    let seeds = seeds.to_vec();
    let passive =
        evaluate(scenario, &ControllerSpec::Passive, &seeds, objective).context("passive runs")?;

    let bar = indicatif::ProgressBar::new_spinner().with_style(
        indicatif::ProgressStyle::with_template(
            "{spinner} tune: {pos} evaluations, {elapsed} — {msg}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_spinner()),
    );
    let problem = Problem {
        base: scenario,
        params: &params,
        names: params.iter().map(|p| p.name).collect(),
        seeds: seeds.clone(),
        objective,
        limits,
        reference: passive.objective.max(f64::MIN_POSITIVE),
        history: Mutex::new(Vec::new()),
        cache: Mutex::new(std::collections::HashMap::new()),
        bar: bar.clone(),
    };
    let start_theta: Vec<f64> = params
        .iter()
        .map(|p| if p.log { p.start.ln() } else { p.start })
        .collect();
    let start = problem.record(problem.values(&start_theta));
    problem
        .cache
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .insert(
            start.values.iter().map(|v| v.to_bits()).collect(),
            start.cost,
        );
    if let Some(err) = &start.error {
        bail!("the starting gains fail: {err}");
    }
    let mut simplex = vec![start_theta.clone()];
    for (i, p) in params.iter().enumerate() {
        let mut v = start_theta.clone();
        v[i] += p.step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-9 * problem.reference)
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    let result = Executor::new(Search(&problem), solver)
        .configure(|s| s.max_iters(max_iterations))
        .run()
        .map_err(|e| anyhow::anyhow!("optimiser: {e}"))?;
    bar.finish_and_clear();
    let state = result.state();
    let iterations = state.get_iter();
    let termination = format!("{:?}", state.get_termination_status());

    let history = problem
        .history
        .into_inner()
        .unwrap_or_else(|e| e.into_inner());
    let best = history
        .iter()
        .filter(|r| r.result.is_some())
        .min_by(|a, b| a.cost.total_cmp(&b.cost))
        .cloned()
        .unwrap_or_else(|| start.clone());
    Ok(Optimised {
        params,
        passive,
        start,
        best,
        history,
        iterations,
        termination,
    })
}

/// Runs `magdamp tune`.
pub fn run(args: &TuneArgs) -> Result<()> {
    let files = outputs(&args.out);
    output::clear(&files)?;
    let scenario = magdamp_scenario::load(&args.scenario)?;
    let mut params = params(&scenario)?;
    for s in &args.start {
        let (name, value) = s.split_once('=').ok_or_else(|| ScenarioError::BadValue {
            key: "--start".into(),
            reason: format!("\"{s}\" is not NAME=VALUE"),
        })?;
        let names: Vec<&str> = params.iter().map(|p| p.name).collect();
        let p = params
            .iter_mut()
            .find(|p| p.name == name.trim())
            .ok_or_else(|| ScenarioError::BadValue {
                key: "--start".into(),
                reason: format!(
                    "\"{name}\" is not a tuned parameter of this controller ({})",
                    names.join(", ")
                ),
            })?;
        p.start = value
            .trim()
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite())
            .ok_or_else(|| ScenarioError::BadValue {
                key: "--start".into(),
                reason: format!("\"{value}\" is not a finite number"),
            })?;
        if !p.log && p.start != 0.0 {
            p.step = 0.5 * p.start.abs();
        }
    }
    for p in &params {
        if p.log && (p.start.is_nan() || p.start <= 0.0) {
            bail!(ScenarioError::BadValue {
                key: format!("controller.{}", p.name),
                reason: format!(
                    "{} is searched on a log scale and must start positive; give --start {}=VALUE",
                    p.start, p.name
                ),
            });
        }
    }
    if args.seeds == 0 {
        bail!(ScenarioError::BadValue {
            key: "--seeds".into(),
            reason: "must be at least 1".into()
        });
    }
    let limits = (
        args.max_deflection
            .as_deref()
            .map(|t| quantity(t, magdamp_units::Dimension::LENGTH, "--max-deflection"))
            .transpose()?,
        args.max_tire_load
            .as_deref()
            .map(|t| quantity(t, magdamp_units::Dimension::FORCE, "--max-tire-load"))
            .transpose()?,
    );
    let seeds: Vec<u64> = (0..args.seeds)
        .map(|k| scenario.simulation.seed + k)
        .collect();
    let opt = optimise(
        &scenario,
        params,
        args.objective,
        &seeds,
        limits,
        args.iterations,
    )?;
    let Optimised {
        params,
        passive,
        start,
        best,
        history,
        iterations,
        termination,
    } = opt;
    let names: Vec<&'static str> = params.iter().map(|p| p.name).collect();
    let tuned_spec = apply(&scenario.controller, &names, &best.values);
    let tuned = Scenario {
        controller: tuned_spec,
        ..scenario.clone()
    };

    let note = format!(
        "tuned by `magdamp tune {} --objective {}` over seeds {:?}",
        args.scenario,
        serde_json::to_value(args.objective)?.as_str().unwrap_or(""),
        seeds
    );
    let toml_text = tuned_toml(&args.scenario, &tuned, &params, &best.values, &note)?;
    // The file must load back to exactly the tuned controller.
    let base_dir = source_text(&args.scenario)?.1;
    let reloaded = magdamp_scenario::from_toml_str(&toml_text, "tuned.toml", &base_dir)
        .context("the tuned scenario does not load back")?;
    if reloaded.controller != tuned.controller {
        bail!(
            "the tuned scenario loads back with another controller: {:?}",
            reloaded.controller
        );
    }

    let best_eval = best.result.as_ref().context("no successful evaluation")?;
    let names: Vec<&str> = params.iter().map(|p| p.name).collect();
    let mut csv = format!("evaluation,{},objective,penalty,cost,deflection_rms_m,tire_load_rms_n,body_acc_rms_m_s2,error\n", names.join(","));
    for r in &history {
        let vals: Vec<String> = r.values.iter().map(|v| format!("{v:?}")).collect();
        let (o, d, t, a) =
            r.result
                .as_ref()
                .map_or((f64::NAN, f64::NAN, f64::NAN, f64::NAN), |e| {
                    (
                        e.objective,
                        e.deflection_rms_m,
                        e.tire_load_rms_n,
                        e.body_acc_rms_m_s2,
                    )
                });
        let fmt = |v: f64| {
            if v.is_finite() {
                format!("{v:?}")
            } else {
                String::new()
            }
        };
        csv += &format!(
            "{},{},{},{:?},{:?},{},{},{},\"{}\"\n",
            r.evaluation,
            vals.join(","),
            fmt(o),
            r.penalty,
            r.cost,
            fmt(d),
            fmt(t),
            fmt(a),
            r.error.clone().unwrap_or_default().replace('"', "'")
        );
    }
    let start_eval = start.result.as_ref().context("start failed")?;
    let report = TuneReport {
        scenario: &scenario.name,
        controller: scenario.controller.kind(),
        objective: args.objective,
        objective_description: args.objective.name(),
        seeds: &seeds,
        max_deflection_rms_m: limits.0,
        max_tire_load_rms_n: limits.1,
        parameters: &params,
        evaluations: history.len(),
        iterations,
        termination,
        passive: &passive,
        start: &start,
        tuned: &best,
        tuned_values: params
            .iter()
            .zip(&best.values)
            .map(|(p, v)| (p.name, *v, p.unit))
            .collect(),
        reduction_vs_passive_percent: 100.0 * (passive.objective - best_eval.objective)
            / passive.objective,
        reduction_vs_start_percent: 100.0 * (start_eval.objective - best_eval.objective)
            / start_eval.objective,
    };
    let written = (|| -> Result<()> {
        output::write_text(&args.out.join("history.csv"), &csv)?;
        output::write_json(&args.out.join("tune.json"), &report)?;
        output::write_text(&args.out.join("tuned.toml"), &toml_text)?;
        Ok(())
    })();
    written.inspect_err(|_| {
        let _ = output::clear(&files);
    })?;

    println!(
        "{} ({}), {} over seeds {:?}: {} evaluations, {} iterations",
        scenario.name,
        scenario.controller.kind(),
        args.objective.name(),
        seeds,
        history.len(),
        iterations
    );
    let show = |vals: &[f64]| {
        params
            .iter()
            .zip(vals)
            .map(|(p, v)| format!("{} = {v:.5e} {}", p.name, p.unit))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  passive: {:.6e}", passive.objective);
    println!(
        "  start:   {:.6e}  ({})",
        start_eval.objective,
        show(&start.values)
    );
    println!(
        "  tuned:   {:.6e}  ({}){}",
        best_eval.objective,
        show(&best.values),
        if best.penalty > 0.0 {
            format!("  constraint penalty {:.3e}", best.penalty)
        } else {
            String::new()
        }
    );
    println!("written: {}", args.out.display());
    Ok(())
}
