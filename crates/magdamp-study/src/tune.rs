//! Tuning a controller's gains for an objective averaged over road seeds (Nelder–Mead, argmin),
//! with limits on the RMS deflection and tyre load as exterior penalties.
//!
//! A controller exposes its tunable gains as [`Gain`]s: which parameter, its unit in the
//! scenario's drive mode, and the scale it is searched on (log for positive gains and scales,
//! linear for signed PID gains). The search keeps every evaluation (its [`Record`]s, which are
//! also the cache Nelder–Mead needs when it revisits a point); progress goes to an argmin
//! observer the caller adds.

use crate::ensemble;
use crate::error::{Result, StudyError};
use crate::metric::Metric;
use argmin::core::observers::{Observe, ObserverMode};
use argmin::core::{CostFunction, Executor, IterState, State};
use argmin::solver::neldermead::NelderMead;
use magdamp_core::{ControllerSpec, DriveMode, Scenario, Summary};
use serde::{Serialize, Serializer};
use std::collections::HashMap;
use std::sync::Mutex;

/// What tuning minimises (the mean over the seeds).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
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
    /// Every objective.
    pub const ALL: [Objective; 3] = [Objective::BodyAcc, Objective::Comfort, Objective::BodyDisp];

    /// The objective of a command-line name (`body-acc`).
    pub fn from_key(key: &str) -> Option<Objective> {
        Objective::ALL.into_iter().find(|o| o.key() == key)
    }

    /// A phrase with the unit.
    pub fn describe(self) -> &'static str {
        match self {
            Objective::BodyAcc => "RMS body acceleration (m/s^2)",
            Objective::Comfort => "Wk-weighted RMS body acceleration (m/s^2)",
            Objective::BodyDisp => "RMS body displacement (m)",
        }
    }

    /// The command-line name (`body-acc`).
    pub fn key(self) -> &'static str {
        match self {
            Objective::BodyAcc => "body-acc",
            Objective::Comfort => "comfort",
            Objective::BodyDisp => "body-disp",
        }
    }

    /// The summary metric.
    pub fn metric(self) -> Metric {
        match self {
            Objective::BodyAcc => Metric::BodyAccRms,
            Objective::Comfort => Metric::ComfortWk,
            Objective::BodyDisp => Metric::BodyDispRms,
        }
    }

    fn of(self, s: &Summary) -> Result<f64> {
        self.metric().of(s).ok_or_else(|| {
            StudyError::bad(
                "simulation.output_step",
                "too coarse for the ISO 2631 Wk filter; use --objective body-acc or a finer output_step",
            )
        })
    }
}

/// A parameter of a controller that can be tuned.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GainId {
    /// Skyhook damping `c_sky`, N·s/m.
    SkyDamping,
    /// Groundhook damping `c_gnd`, N·s/m.
    GroundDamping,
    /// LQR Bryson scale of the body acceleration, m/s².
    AccelerationScale,
    /// LQR Bryson scale of the deflection, m.
    DeflectionScale,
    /// LQR Bryson scale of the dynamic tyre load, N.
    TireLoadScale,
    /// LQR Bryson scale of the coil force, N.
    ForceScale,
    /// PID proportional gain.
    Kp,
    /// PID derivative gain.
    Kd,
}

impl GainId {
    /// The scenario key under `[controller]`.
    pub fn name(self) -> &'static str {
        match self {
            GainId::SkyDamping => "sky_damping",
            GainId::GroundDamping => "ground_damping",
            GainId::AccelerationScale => "acceleration_scale",
            GainId::DeflectionScale => "deflection_scale",
            GainId::TireLoadScale => "tire_load_scale",
            GainId::ForceScale => "force_scale",
            GainId::Kp => "kp",
            GainId::Kd => "kd",
        }
    }

    /// Its value in `spec`, if `spec` has it.
    pub fn get(self, spec: &ControllerSpec) -> Option<f64> {
        match (self, spec) {
            (
                GainId::SkyDamping,
                ControllerSpec::Skyhook(c)
                | ControllerSpec::Groundhook(c)
                | ControllerSpec::Hybrid(c),
            ) => Some(c.sky_damping),
            (
                GainId::GroundDamping,
                ControllerSpec::Skyhook(c)
                | ControllerSpec::Groundhook(c)
                | ControllerSpec::Hybrid(c),
            ) => Some(c.ground_damping),
            (GainId::AccelerationScale, ControllerSpec::Lqr(c)) => c.acceleration_scale,
            (GainId::DeflectionScale, ControllerSpec::Lqr(c)) => c.deflection_scale,
            (GainId::TireLoadScale, ControllerSpec::Lqr(c)) => c.tire_load_scale,
            (GainId::ForceScale, ControllerSpec::Lqr(c)) => Some(c.force_scale),
            (GainId::Kp, ControllerSpec::Pid(p)) => Some(p.kp),
            (GainId::Kd, ControllerSpec::Pid(p)) => Some(p.kd),
            _ => None,
        }
    }

    /// `spec` with this parameter set to `value` (unchanged if `spec` has no such parameter).
    pub fn set(self, spec: &mut ControllerSpec, value: f64) {
        match (self, spec) {
            (
                GainId::SkyDamping,
                ControllerSpec::Skyhook(c)
                | ControllerSpec::Groundhook(c)
                | ControllerSpec::Hybrid(c),
            ) => c.sky_damping = value,
            (
                GainId::GroundDamping,
                ControllerSpec::Skyhook(c)
                | ControllerSpec::Groundhook(c)
                | ControllerSpec::Hybrid(c),
            ) => c.ground_damping = value,
            (GainId::AccelerationScale, ControllerSpec::Lqr(c)) => {
                c.acceleration_scale = Some(value)
            }
            (GainId::DeflectionScale, ControllerSpec::Lqr(c)) => c.deflection_scale = Some(value),
            (GainId::TireLoadScale, ControllerSpec::Lqr(c)) => c.tire_load_scale = Some(value),
            (GainId::ForceScale, ControllerSpec::Lqr(c)) => c.force_scale = value,
            (GainId::Kp, ControllerSpec::Pid(p)) => p.kp = value,
            (GainId::Kd, ControllerSpec::Pid(p)) => p.kd = value,
            _ => {}
        }
    }
}

/// How a gain is searched.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// As `ln(value)`: positive gains and scales; the simplex step is a factor.
    Log,
    /// As the value: signed gains.
    Linear,
}

/// A tunable gain: which, its unit, its scale and where the search starts.
#[derive(Clone, Debug, PartialEq)]
pub struct Gain {
    /// Which parameter.
    pub id: GainId,
    /// Its unit (the drive mode's, for PID gains).
    pub unit: &'static str,
    /// The search scale.
    pub scale: Scale,
    /// The starting value, in `unit`.
    pub start: f64,
    /// The initial simplex step in the search coordinate (`ln 2` on the log scale).
    pub step: f64,
}

impl Gain {
    /// The parameter's scenario key.
    pub fn name(&self) -> &'static str {
        self.id.name()
    }

    /// Sets the start value (and, for linear gains, the step as half of it).
    pub fn start_at(&mut self, value: f64) {
        self.start = value;
        if self.scale == Scale::Linear && value != 0.0 {
            self.step = 0.5 * value.abs();
        }
    }

    fn to_search(&self, v: f64) -> f64 {
        match self.scale {
            Scale::Log => v.ln(),
            Scale::Linear => v,
        }
    }

    fn from_search(&self, t: f64) -> f64 {
        match self.scale {
            Scale::Log => t.exp(),
            Scale::Linear => t,
        }
    }
}

impl Serialize for Gain {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        struct G {
            name: &'static str,
            unit: &'static str,
            log: bool,
            start: f64,
        }
        G {
            name: self.name(),
            unit: self.unit,
            log: self.scale == Scale::Log,
            start: self.start,
        }
        .serialize(s)
    }
}

/// The unit of a PID gain in a drive mode.
pub fn pid_unit(mode: DriveMode, id: GainId) -> &'static str {
    match (mode, id) {
        (DriveMode::Voltage, GainId::Kp) => "V/m",
        (DriveMode::Current, GainId::Kp) => "A/m",
        (DriveMode::Force, GainId::Kp) => "N/m",
        (DriveMode::Voltage, GainId::Kd) => "V*s/m",
        (DriveMode::Current, GainId::Kd) => "A*s/m",
        (DriveMode::Force, GainId::Kd) => "N*s/m",
        (DriveMode::Voltage, _) => "V/(m*s)",
        (DriveMode::Current, _) => "A/(m*s)",
        (DriveMode::Force, _) => "N/(m*s)",
    }
}

/// The tunable gains of `scenario`'s controller, starting at the scenario's values.
pub fn tunable_gains(scenario: &Scenario) -> Result<Vec<Gain>> {
    let log = |id: GainId, unit, start: f64| Gain {
        id,
        unit,
        scale: Scale::Log,
        start,
        step: 2f64.ln(),
    };
    let mode = scenario.quarter_car.driver.mode;
    Ok(match &scenario.controller {
        ControllerSpec::Skyhook(c) => vec![log(GainId::SkyDamping, "N*s/m", c.sky_damping)],
        ControllerSpec::Groundhook(c) => {
            vec![log(GainId::GroundDamping, "N*s/m", c.ground_damping)]
        }
        ControllerSpec::Hybrid(c) => vec![
            log(GainId::SkyDamping, "N*s/m", c.sky_damping),
            log(GainId::GroundDamping, "N*s/m", c.ground_damping),
        ],
        ControllerSpec::Lqr(c) => {
            let mut v = Vec::new();
            if let Some(a) = c.acceleration_scale {
                v.push(log(GainId::AccelerationScale, "m/s^2", a));
            }
            if let Some(d) = c.deflection_scale {
                v.push(log(GainId::DeflectionScale, "m", d));
            }
            if let Some(t) = c.tire_load_scale {
                v.push(log(GainId::TireLoadScale, "N", t));
            }
            // The force scale alone only rescales the cost when it is the only term.
            if v.is_empty() {
                return Err(StudyError::bad(
                    "controller.force_scale",
                    "an LQR with no acceleration, deflection or tyre-load scale has nothing to trade; give one",
                ));
            }
            v.push(log(GainId::ForceScale, "N", c.force_scale));
            v
        }
        ControllerSpec::Pid(p) => {
            // Scales where a gain is zero: the driver's whole range for 1 mm, 1 cm/s.
            let (_, limit) = scenario
                .quarter_car
                .driver
                .command_range(&scenario.quarter_car.coil);
            let lin = |id: GainId, start: f64, zero_step: f64| Gain {
                id,
                unit: pid_unit(mode, id),
                scale: Scale::Linear,
                start,
                step: if start != 0.0 {
                    0.5 * start.abs()
                } else {
                    zero_step
                },
            };
            vec![
                lin(GainId::Kp, p.kp, limit / 1e-3),
                lin(GainId::Kd, p.kd, limit / 1e-2),
            ]
        }
        other => {
            return Err(StudyError::bad(
                "controller.kind",
                format!(
                    "\"{}\" has no gains to tune (tune skyhook, groundhook, hybrid, lqr or pid)",
                    other.kind()
                ),
            ))
        }
    })
}

/// `spec` with `gains` set to `values` (in the gains' units).
pub fn apply(spec: &ControllerSpec, gains: &[Gain], values: &[f64]) -> ControllerSpec {
    let mut s = spec.clone();
    for (g, v) in gains.iter().zip(values) {
        g.id.set(&mut s, *v);
    }
    s
}

/// Sets the start of the gain named `name` (`--start NAME=VALUE`).
pub fn set_start(gains: &mut [Gain], name: &str, value: f64) -> Result<()> {
    let names: Vec<&str> = gains.iter().map(|g| g.name()).collect();
    let g = gains.iter_mut().find(|g| g.name() == name).ok_or_else(|| {
        StudyError::bad(
            "--start",
            format!(
                "\"{name}\" is not a tuned parameter of this controller ({})",
                names.join(", ")
            ),
        )
    })?;
    if !value.is_finite() {
        return Err(StudyError::bad(
            "--start",
            format!("\"{value}\" is not a finite number"),
        ));
    }
    g.start_at(value);
    Ok(())
}

/// Checks that log-scale gains start positive.
pub fn check_starts(gains: &[Gain]) -> Result<()> {
    for g in gains {
        if g.scale == Scale::Log && (g.start.is_nan() || g.start <= 0.0) {
            return Err(StudyError::bad(
                format!("controller.{}", g.name()),
                format!(
                    "{} is searched on a log scale and must start positive; give --start {}=VALUE",
                    g.start,
                    g.name()
                ),
            ));
        }
    }
    Ok(())
}

/// Mean metrics of one controller over the seeds.
#[derive(Clone, Debug, Serialize)]
pub struct Evaluation {
    /// The objective per seed.
    pub objective_per_seed: Vec<f64>,
    /// Mean objective.
    pub objective: f64,
    /// Mean RMS deflection, m.
    pub deflection_rms_m: f64,
    /// Mean RMS dynamic tyre load, N.
    pub tire_load_rms_n: f64,
    /// Mean RMS body acceleration, m/s².
    pub body_acc_rms_m_s2: f64,
    /// Mean RMS body displacement, m.
    pub body_disp_rms_m: f64,
    /// Mean Wk-weighted RMS body acceleration, m/s², where available.
    pub comfort_wk_rms_m_s2: Option<f64>,
}

/// Runs `controller` on `base` over `seeds` and averages.
pub fn evaluate(
    base: &Scenario,
    controller: &ControllerSpec,
    seeds: &[u64],
    objective: Objective,
) -> Result<Evaluation> {
    let scenario = Scenario {
        controller: controller.clone(),
        ..base.clone()
    };
    let summaries = ensemble::summaries(&scenario, seeds)?;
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
pub struct Record {
    /// Its index in the history, from 0.
    pub evaluation: usize,
    /// The gains, in their units.
    pub values: Vec<f64>,
    /// `None` when the run failed (diverged, or the LQR design failed).
    pub result: Option<Evaluation>,
    /// The constraint penalty.
    pub penalty: f64,
    /// Objective + penalty.
    pub cost: f64,
    /// Why the runs failed.
    pub error: Option<String>,
}

/// What to tune for.
#[derive(Clone, Debug)]
pub struct TuneSettings {
    /// The objective (mean over the seeds).
    pub objective: Objective,
    /// The road seeds (common to every evaluation).
    pub seeds: Vec<u64>,
    /// Upper limit of the mean RMS deflection, m (a penalty beyond it).
    pub max_deflection_rms: Option<f64>,
    /// Upper limit of the mean RMS dynamic tyre load, N (a penalty beyond it).
    pub max_tire_load_rms: Option<f64>,
    /// Nelder–Mead iterations at most.
    pub max_iterations: u64,
}

/// Penalty weight: a constraint exceeded by 10 % costs as much as the passive objective.
const PENALTY: f64 = 100.0;
/// Cost of a point whose runs fail: far above any feasible one.
const FAILED: f64 = 1e6;

struct Problem<'a> {
    base: &'a Scenario,
    gains: &'a [Gain],
    settings: &'a TuneSettings,
    /// The passive objective: the scale of the penalty.
    reference: f64,
    history: Mutex<Vec<Record>>,
    /// Costs of points already run (by bit pattern): Nelder–Mead revisits its start.
    cache: Mutex<HashMap<Vec<u64>, f64>>,
}

impl Problem<'_> {
    fn values(&self, theta: &[f64]) -> Vec<f64> {
        self.gains
            .iter()
            .zip(theta)
            .map(|(g, t)| g.from_search(*t))
            .collect()
    }

    fn penalty(&self, e: &Evaluation) -> f64 {
        let over =
            |v: f64, limit: Option<f64>| limit.map_or(0.0, |l| (v / l - 1.0).max(0.0).powi(2));
        PENALTY
            * self.reference
            * (over(e.deflection_rms_m, self.settings.max_deflection_rms)
                + over(e.tire_load_rms_n, self.settings.max_tire_load_rms))
    }

    fn record(&self, values: Vec<f64>) -> Record {
        let spec = apply(&self.base.controller, self.gains, &values);
        let evaluation = self.history.lock().unwrap_or_else(|e| e.into_inner()).len();
        let rec = match evaluate(
            self.base,
            &spec,
            &self.settings.seeds,
            self.settings.objective,
        ) {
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
                error: Some(crate::error::chain(&err)),
            },
        };
        self.history
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(rec.clone());
        rec
    }
}

/// The problem as argmin sees it (borrowed, so the history stays with the caller).
struct Search<'a, 'b>(&'a Problem<'b>);

impl CostFunction for Search<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Self::Param) -> std::result::Result<f64, argmin::core::Error> {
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

/// The solver state an observer of the search sees (parameters in search coordinates: `ln` of
/// log-scale gains).
pub type TuneState = IterState<Vec<f64>, (), (), (), (), f64>;

/// An observer that sees nothing (for a search nobody watches).
pub struct Unobserved;

impl Observe<TuneState> for Unobserved {}

/// The outcome of a search.
#[derive(Clone, Debug)]
pub struct Tuned {
    /// The tuned gains (with their starts).
    pub gains: Vec<Gain>,
    /// The passive evaluation on the same seeds.
    pub passive: Evaluation,
    /// The start point.
    pub start: Record,
    /// The best successful point.
    pub best: Record,
    /// Every evaluation, in order.
    pub history: Vec<Record>,
    /// Nelder–Mead iterations done.
    pub iterations: u64,
    /// Why the search stopped.
    pub termination: String,
}

impl Tuned {
    /// `base` with the tuned gains.
    pub fn controller(&self, base: &ControllerSpec) -> ControllerSpec {
        apply(base, &self.gains, &self.best.values)
    }

    /// `name = value unit` of `values` (`digits` significant decimals).
    pub fn describe_values(&self, values: &[f64], digits: usize) -> String {
        self.gains
            .iter()
            .zip(values)
            .map(|(g, v)| format!("{} = {v:.digits$e} {}", g.name(), g.unit))
            .collect::<Vec<_>>()
            .join(", ")
    }

    /// `name = value unit` of the tuned gains.
    pub fn describe(&self) -> String {
        self.describe_values(&self.best.values, 4)
    }

    /// The search history as CSV: one row per evaluation.
    pub fn history_csv(&self) -> String {
        let names: Vec<&str> = self.gains.iter().map(|g| g.name()).collect();
        let mut csv = format!(
            "evaluation,{},objective,penalty,cost,deflection_rms_m,tire_load_rms_n,body_acc_rms_m_s2,error\n",
            names.join(",")
        );
        let fmt = |v: f64| {
            if v.is_finite() {
                format!("{v:?}")
            } else {
                String::new()
            }
        };
        for r in &self.history {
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
        csv
    }
}

/// What `tune.json` holds: the search, its passive, start and tuned evaluations.
#[derive(Serialize)]
pub struct TuneReport<'a> {
    scenario: &'a str,
    controller: &'static str,
    objective: Objective,
    objective_description: &'static str,
    seeds: &'a [u64],
    max_deflection_rms_m: Option<f64>,
    max_tire_load_rms_n: Option<f64>,
    parameters: &'a [Gain],
    evaluations: usize,
    iterations: u64,
    termination: &'a str,
    passive: &'a Evaluation,
    start: &'a Record,
    tuned: &'a Record,
    tuned_values: Vec<(&'static str, f64, &'static str)>,
    reduction_vs_passive_percent: f64,
    reduction_vs_start_percent: f64,
}

impl Tuned {
    /// The report of this search of `scenario` with `settings`.
    pub fn report<'a>(
        &'a self,
        scenario: &'a Scenario,
        settings: &'a TuneSettings,
    ) -> TuneReport<'a> {
        let objective = |r: &Record| r.result.as_ref().map_or(f64::NAN, |e| e.objective);
        let (best, start) = (objective(&self.best), objective(&self.start));
        TuneReport {
            scenario: &scenario.name,
            controller: scenario.controller.kind(),
            objective: settings.objective,
            objective_description: settings.objective.describe(),
            seeds: &settings.seeds,
            max_deflection_rms_m: settings.max_deflection_rms,
            max_tire_load_rms_n: settings.max_tire_load_rms,
            parameters: &self.gains,
            evaluations: self.history.len(),
            iterations: self.iterations,
            termination: &self.termination,
            passive: &self.passive,
            start: &self.start,
            tuned: &self.best,
            tuned_values: self
                .gains
                .iter()
                .zip(&self.best.values)
                .map(|(g, v)| (g.name(), *v, g.unit))
                .collect(),
            reduction_vs_passive_percent: 100.0 * (self.passive.objective - best)
                / self.passive.objective,
            reduction_vs_start_percent: 100.0 * (start - best) / start,
        }
    }
}

/// Searches `gains` of `scenario`'s controller from their starts; `observer` watches every
/// iteration (progress).
pub fn optimise<O: Observe<TuneState> + 'static>(
    scenario: &Scenario,
    gains: Vec<Gain>,
    settings: &TuneSettings,
    observer: O,
) -> Result<Tuned> {
    if settings.seeds.is_empty() {
        return Err(StudyError::bad("--seeds", "must be at least 1"));
    }
    check_starts(&gains)?;
    let passive = evaluate(
        scenario,
        &ControllerSpec::Passive,
        &settings.seeds,
        settings.objective,
    )
    .map_err(|e| e.context("passive runs"))?;
    let problem = Problem {
        base: scenario,
        gains: &gains,
        settings,
        reference: passive.objective.max(f64::MIN_POSITIVE),
        history: Mutex::new(Vec::new()),
        cache: Mutex::new(HashMap::new()),
    };
    let start_theta: Vec<f64> = gains.iter().map(|g| g.to_search(g.start)).collect();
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
        return Err(StudyError::Optimiser(format!(
            "the starting gains fail: {err}"
        )));
    }
    let mut simplex = vec![start_theta.clone()];
    for (i, g) in gains.iter().enumerate() {
        let mut v = start_theta.clone();
        v[i] += g.step;
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex)
        .with_sd_tolerance(1e-9 * problem.reference)
        .map_err(|e| StudyError::Optimiser(e.to_string()))?;
    let result = Executor::new(Search(&problem), solver)
        .configure(|s| s.max_iters(settings.max_iterations))
        .add_observer(observer, ObserverMode::Always)
        .run()
        .map_err(|e| StudyError::Optimiser(e.to_string()))?;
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
    Ok(Tuned {
        gains,
        passive,
        start,
        best,
        history,
        iterations,
        termination,
    })
}

/// The scenario TOML `text` (read from folder `dir`) with its `[controller]` set to `tuned`'s
/// kind and the tuned `values`, its name marked "(tuned)" and `note` on top. A recorded road's
/// relative path is made absolute so that the file runs from anywhere. Each value is written
/// with its SI unit in its shortest round-trip form (`sky_damping = "812.3456 N*s/m"`): it reads
/// back to the same bits, and, unlike a bare number, it is never taken for a unit slip (a skyhook
/// gain tuned down to 15 N·s/m is not "15 N/(mm/s)").
pub fn tuned_toml(
    text: &str,
    dir: &std::path::Path,
    tuned: &Scenario,
    gains: &[Gain],
    values: &[f64],
    note: &str,
) -> Result<String> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| StudyError::bad("scenario", format!("re-reading: {e}")))?;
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
        return Err(StudyError::bad("controller", "[controller] is not a table"));
    };
    c.insert(
        "kind".into(),
        toml::Value::String(tuned.controller.kind().into()),
    );
    for (g, v) in gains.iter().zip(values) {
        c.insert(g.name().into(), toml::Value::String(with_unit(*v, g.unit)));
    }
    let name = format!("{} (tuned)", tuned.name);
    table.insert("name".into(), toml::Value::String(name));
    let body = toml::to_string(&table)
        .map_err(|e| StudyError::bad("scenario", format!("writing TOML: {e}")))?;
    Ok(format!("# {note}\n{body}"))
}

/// `value` in `unit` as a quantity the scenario reader takes back to the same bits: the
/// shortest round-trip decimal, then the unit (`"-1234.5 A/m"`, `"1e-5 m"`).
pub fn with_unit(value: f64, unit: &str) -> String {
    format!("{value:?} {unit}")
}

impl Tuned {
    /// The tuned scenario's TOML (see [`tuned_toml`]) from the scenario's resolved TOML `text`
    /// read from folder `dir`, checked to load back to exactly the tuned controller.
    pub fn tuned_file(
        &self,
        scenario: &Scenario,
        text: &str,
        dir: &std::path::Path,
        note: &str,
    ) -> Result<String> {
        let tuned = Scenario {
            controller: self.controller(&scenario.controller),
            ..scenario.clone()
        };
        let toml_text = tuned_toml(text, dir, &tuned, &self.gains, &self.best.values, note)?;
        let reloaded = magdamp_scenario::from_toml_str(&toml_text, "tuned.toml", dir)
            .map_err(|e| StudyError::bad("tuned.toml", format!("does not load back: {e}")))?;
        if reloaded.controller != tuned.controller {
            return Err(StudyError::bad(
                "tuned.toml",
                format!(
                    "loads back with another controller: {:?}",
                    reloaded.controller
                ),
            ));
        }
        Ok(toml_text)
    }
}

/// A finished tuning with the text of its `tuned.toml`.
pub struct TuneOutcome {
    /// The search.
    pub tuned: Tuned,
    /// `tuned.toml` (see [`tuned_toml`]), checked to load back to the tuned controller.
    pub toml: String,
}

/// Tunes `gains` of `scenario` with `settings` (see [`optimise`]) and writes the tuned scenario
/// from its resolved TOML `text` (read from folder `dir`); `label` names the scenario in the
/// file's first comment (as the user gave it: a path or preset name).
pub fn tune<O: Observe<TuneState> + 'static>(
    scenario: &Scenario,
    text: &str,
    dir: &std::path::Path,
    label: &str,
    gains: Vec<Gain>,
    settings: &TuneSettings,
    observer: O,
) -> Result<TuneOutcome> {
    let tuned = optimise(scenario, gains, settings, observer)?;
    let note = tuned_note(label, settings.objective, &settings.seeds);
    let toml = tuned.tuned_file(scenario, text, dir, &note)?;
    Ok(TuneOutcome { tuned, toml })
}

/// The comment on top of `tuned.toml`: the command that tuned it.
pub fn tuned_note(scenario: &str, objective: Objective, seeds: &[u64]) -> String {
    format!(
        "tuned by `magdamp tune {scenario} --objective {}` over seeds {seeds:?}",
        objective.key()
    )
}

/// What a front end asks `tune` for, as given: the limits as quantities with their units.
#[derive(Clone, Copy, Debug)]
pub struct TuneRequest<'a> {
    /// What to minimise.
    pub objective: Objective,
    /// How many road seeds, from the scenario's seed on.
    pub seeds: u64,
    /// Nelder–Mead iterations at most.
    pub iterations: u64,
    /// Upper limit of the mean RMS deflection (`"8 mm"`; a bare number is SI).
    pub max_deflection: Option<&'a str>,
    /// Upper limit of the mean RMS dynamic tyre load (`"1 kN"`).
    pub max_tire_load: Option<&'a str>,
}

/// How a front end names the settings of a [`TuneRequest`] in its errors (`--seeds`, or
/// `seeds` for a keyword argument).
#[derive(Clone, Copy, Debug)]
pub struct TuneKeys<'a> {
    /// The number of seeds.
    pub seeds: &'a str,
    /// The deflection limit.
    pub max_deflection: &'a str,
    /// The tyre-load limit.
    pub max_tire_load: &'a str,
}

/// The gains of `scenario`'s controller to tune, each started from `starts` (gain name and SI
/// value, in order; an error among them is passed on as it comes) or from the scenario, and the
/// settings of `request`: every front end's preparation of [`tune`]. Bad input, named by
/// `keys`, for a gain the controller does not tune, a log-scale gain that does not start
/// positive, a limit in the wrong unit or not positive, or a seed count [`seeds_from`] refuses.
///
/// [`seeds_from`]: crate::compare::seeds_from
pub fn prepare(
    scenario: &Scenario,
    request: &TuneRequest,
    starts: impl IntoIterator<Item = Result<(String, f64)>>,
    keys: &TuneKeys,
) -> Result<(Vec<Gain>, TuneSettings)> {
    use magdamp_units::Dimension;
    let mut gains = tunable_gains(scenario)?;
    for start in starts {
        let (name, value) = start?;
        set_start(&mut gains, &name, value)?;
    }
    check_starts(&gains)?;
    let limit =
        |text: Option<&str>, dim, key| text.map(|t| positive_quantity(t, dim, key)).transpose();
    let max_deflection_rms = limit(
        request.max_deflection,
        Dimension::LENGTH,
        keys.max_deflection,
    )?;
    let max_tire_load_rms = limit(request.max_tire_load, Dimension::FORCE, keys.max_tire_load)?;
    let settings = TuneSettings {
        objective: request.objective,
        seeds: crate::compare::seeds_from(scenario.simulation.seed, request.seeds, keys.seeds)?,
        max_deflection_rms,
        max_tire_load_rms,
        max_iterations: request.iterations,
    };
    Ok((gains, settings))
}

/// A positive limit written with its unit (`"8 mm"`, `"1 kN"`; a bare number is SI) for `key`
/// (the flag or argument), of dimension `dim`.
pub fn positive_quantity(text: &str, dim: magdamp_units::Dimension, key: &str) -> Result<f64> {
    let q = magdamp_units::parse_quantity(text).map_err(|e| StudyError::bad(key, e.to_string()))?;
    if q.dimension != dim && !(q.dimension.is_dimensionless()) {
        return Err(StudyError::bad(
            key,
            format!(
                "\"{text}\" is a {}, expected a {}",
                q.dimension.describe(),
                dim.describe()
            ),
        ));
    }
    if !(q.value > 0.0 && q.value.is_finite()) {
        return Err(StudyError::bad(key, "must be positive"));
    }
    Ok(q.value)
}
