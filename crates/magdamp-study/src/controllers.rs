//! Passive, PID (the paper's), skyhook, groundhook, hybrid, LQR and a tuned hybrid law side by
//! side on the same plant and the same road seeds.

use crate::ensemble;
use crate::error::Result;
use crate::tune::{self, Objective, TuneSettings, TuneState};
use crate::Progress;
use argmin::core::observers::Observe;
use magdamp_core::control::{LqrConfig, SkyhookConfig};
use magdamp_core::{ControllerSpec, DriveMode, Observer, Row, Scenario, StateSpace, Summary};
use serde::Serialize;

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
pub struct Metrics {
    /// Mean RMS body acceleration, m/s².
    pub body_acc_rms_m_s2: f64,
    /// RMS body acceleration per seed, in seed order, m/s².
    pub body_acc_rms_per_seed_m_s2: Vec<f64>,
    /// Mean Wk-weighted RMS, m/s², where available.
    pub comfort_wk_rms_m_s2: Option<f64>,
    /// Mean RMS body displacement, m.
    pub body_disp_rms_m: f64,
    /// Mean RMS deflection, m.
    pub deflection_rms_m: f64,
    /// Mean RMS dynamic tyre load, N.
    pub tire_load_rms_n: f64,
    /// Mean coil loss, W.
    pub coil_loss_w: f64,
    /// Mean RMS of the force the law asked for, N.
    pub wanted_force_rms_n: f64,
    /// Mean RMS of the coil force delivered, N.
    pub coil_force_rms_n: f64,
}

/// Runs `controller` on `base` over `seeds`.
pub fn metrics(base: &Scenario, controller: &ControllerSpec, seeds: &[u64]) -> Result<Metrics> {
    let scenario = Scenario {
        controller: controller.clone(),
        ..base.clone()
    };
    let runs: Vec<(Summary, ForceRms)> =
        ensemble::run(&scenario, seeds, |_| ForceRms::default(), &|| {})?;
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

/// One controller of the comparison.
#[derive(Clone, Debug, Serialize)]
pub struct Entry {
    /// Its row name (`skyhook`, `hybrid, tuned`).
    pub name: String,
    /// The controller kind.
    pub kind: &'static str,
    /// Its gains, as text.
    pub gains: String,
    /// Its metrics.
    pub metrics: Metrics,
    /// `100 (passive − this) / passive` per metric.
    pub reduction_percent: Reductions,
}

impl Entry {
    /// Whether the law asks for a force (sky/groundhook, hybrid, LQR), so that its wanted force
    /// RMS means something beside the delivered one; passive, PID, constant and scheduled
    /// command the driver directly.
    pub fn asks_for_force(&self) -> bool {
        !matches!(self.kind, "passive" | "pid" | "constant" | "scheduled")
    }
}

/// Reductions against passive, %; positive is better.
#[derive(Clone, Debug, Serialize)]
pub struct Reductions {
    /// RMS body acceleration.
    pub body_acc: f64,
    /// Paired per seed: `100 (passive_k − this_k) / passive_k`.
    pub body_acc_per_seed: Vec<f64>,
    /// Wk-weighted RMS.
    pub comfort_wk: Option<f64>,
    /// RMS body displacement.
    pub body_disp: f64,
    /// RMS deflection.
    pub deflection: f64,
    /// RMS dynamic tyre load.
    pub tire_load: f64,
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
pub fn hand_damping(scenario: &Scenario) -> f64 {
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

/// The gains of `spec`, as text.
pub fn describe(spec: &ControllerSpec) -> String {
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
        ControllerSpec::Lqr(c) => {
            let scale = |v: Option<f64>, unit: &str| {
                v.map_or("none".to_string(), |v| format!("{v:.4e} {unit}"))
            };
            format!(
                "scales: acceleration {}, deflection {}, tyre load {}, force {:.4e} N",
                scale(c.acceleration_scale, "m/s^2"),
                scale(c.deflection_scale, "m"),
                scale(c.tire_load_scale, "N"),
                c.force_scale
            )
        }
        other => other.kind().into(),
    }
}

/// The comparison of the controllers.
#[derive(Clone, Debug, Serialize)]
pub struct ControllerComparison {
    /// The scenario's name.
    pub scenario: String,
    /// The driver's command unit (`A`, `V`, `N`).
    pub driver_mode: &'static str,
    /// The road seeds shared by every controller.
    pub seeds: Vec<u64>,
    /// What the tuned row is tuned for.
    pub tuned_objective: Objective,
    /// How the contenders were chosen.
    pub notes: Vec<String>,
    /// The contenders, passive first.
    pub entries: Vec<Entry>,
}

/// Compares the controllers on `scenario`'s plant over `seeds`; the tuned hybrid law gets
/// `iterations` Nelder–Mead iterations for `objective` (watched by `observer`); `progress`
/// counts the contenders.
pub fn compare_controllers<O: Observe<TuneState> + 'static>(
    scenario: &Scenario,
    seeds: &[u64],
    objective: Objective,
    iterations: u64,
    observer: O,
    progress: &dyn Progress,
) -> Result<ControllerComparison> {
    if seeds.is_empty() {
        return Err(crate::StudyError::bad("--seeds", "must be at least 1"));
    }
    let qc = &scenario.quarter_car;
    let mut notes = Vec::new();

    // The contenders: the scenario's own gains where it has that kind, hand-chosen ones otherwise.
    let c = hand_damping(scenario);
    let mut rows: Vec<(String, ControllerSpec)> = vec![("passive".into(), ControllerSpec::Passive)];
    match &scenario.controller {
        ControllerSpec::Pid(_) => rows.push(("PID (scenario)".into(), scenario.controller.clone())),
        _ if qc.driver.mode == DriveMode::Current => {
            let paper = magdamp_scenario::load("paper")?;
            rows.push(("PID (paper preset gains)".into(), paper.controller));
        }
        _ => notes.push(format!(
            "PID omitted: the paper preset's gains are in A (current mode); this scenario's driver is in {} mode",
            qc.driver.mode.name()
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
    let passive_acc = metrics(scenario, &ControllerSpec::Passive, seeds)?.body_acc_rms_m_s2;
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
    let tuned_base = Scenario {
        controller: hybrid,
        ..scenario.clone()
    };
    let gains = tune::tunable_gains(&tuned_base)?;
    let settings = TuneSettings {
        objective,
        seeds: seeds.to_vec(),
        max_deflection_rms: None,
        max_tire_load_rms: None,
        max_iterations: iterations,
    };
    let opt = tune::optimise(&tuned_base, gains, &settings, observer)
        .map_err(|e| e.context("tuning the hybrid law"))?;
    let tuned = opt.controller(&tuned_base.controller);
    notes.push(format!(
        "tuned: the hybrid law tuned by Nelder-Mead for {} over the same seeds ({})",
        objective.key(),
        opt.describe()
    ));
    rows.push(("hybrid, tuned".into(), tuned));

    progress.start("controllers", rows.len() as u64);
    let mut all = Vec::new();
    for (name, spec) in &rows {
        progress.message(name);
        all.push(
            metrics(scenario, spec, seeds).map_err(|e| e.context(format!("controller {name}")))?,
        );
        progress.inc(1);
    }
    progress.finish();
    let passive = all[0].clone();
    let entries = rows
        .iter()
        .zip(&all)
        .map(|((name, spec), m)| Entry {
            name: name.clone(),
            kind: spec.kind(),
            gains: describe(spec),
            metrics: m.clone(),
            reduction_percent: reductions(&passive, m),
        })
        .collect();
    Ok(ControllerComparison {
        scenario: scenario.name.clone(),
        driver_mode: qc.driver.mode.unit(),
        seeds: seeds.to_vec(),
        tuned_objective: objective,
        notes,
        entries,
    })
}

impl ControllerComparison {
    /// The text of `comparison.csv`: one row per contender, values in SI, reductions in %.
    pub fn csv(&self) -> String {
        let mut csv = String::from(
            "controller,kind,body_acc_rms_m_s2,comfort_wk_rms_m_s2,body_disp_rms_m,deflection_rms_m,tire_load_rms_n,\
             coil_loss_w,wanted_force_rms_n,coil_force_rms_n,body_acc_reduction_pct,comfort_reduction_pct,\
             body_disp_reduction_pct,deflection_reduction_pct,tire_load_reduction_pct,gains\n",
        );
        let opt_s = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v:?}"));
        for e in &self.entries {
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
        csv
    }
}
