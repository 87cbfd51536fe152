//! The linear analysis of a scenario's own control loop: the loop of
//! [`magdamp_core::closed_loop::SampledLoop`] (the plant discretised at the control period with the
//! command held, the controller's own discrete law) turned into what a user reads: closed-loop
//! poles, gain and phase margins with their crossover frequencies, step and impulse responses
//! beside the passive car, frequency responses with unwrapped phase, and the stationary RMS on the
//! scenario's ISO 8608 road from the Lyapunov equation, closed loop beside passive. Every front end
//! (the CLI's `magdamp linear`, the Python package) calls [`analyse`].

use magdamp_core::closed_loop::{unwrap_degrees, Discrete, LoopLaw, LoopRms, Margins, SampledLoop};
use magdamp_core::linear::{Complex, StationaryRms};
use magdamp_core::road::{Iso8608Method, RoadSpec};
use magdamp_core::{ControllerSpec, Scenario, StateSpace};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;
use std::fmt::Write as _;

/// Outputs in the responses, as named in files: (index in the loop's outputs, name, unit).
pub const RESPONSE_OUTPUTS: [(usize, &str, &str); 4] = [
    (0, "body_disp", "m"),
    (1, "body_acc", "m/s^2"),
    (2, "deflection", "m"),
    (4, "tire_load", "N"),
];

/// Rows of a matrix, for JSON.
pub fn rows(m: &DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

/// A state space as JSON rows.
#[derive(Clone, Debug, Serialize)]
pub struct Matrices {
    /// `A`.
    pub a: Vec<Vec<f64>>,
    /// `B`.
    pub b: Vec<Vec<f64>>,
    /// `C`.
    pub c: Vec<Vec<f64>>,
    /// `D`.
    pub d: Vec<Vec<f64>>,
    /// Sampling period, s (`None`: continuous).
    pub period_s: Option<f64>,
}

impl Matrices {
    fn discrete(d: &Discrete) -> Matrices {
        Matrices {
            a: rows(&d.a),
            b: rows(&d.b),
            c: rows(&d.c),
            d: rows(&d.d),
            period_s: Some(d.period),
        }
    }
}

/// One closed-loop pole.
#[derive(Clone, Debug, Serialize)]
pub struct Pole {
    /// `z`, real part.
    pub z_re: f64,
    /// `z`, imaginary part.
    pub z_im: f64,
    /// `|z|` (stable below 1).
    pub z_abs: f64,
    /// `s = ln(z)/T_c`, real part, 1/s (`None` for `z = 0`, a pure delay).
    pub s_re: Option<f64>,
    /// `s`, imaginary part, rad/s.
    pub s_im: Option<f64>,
    /// `|s|/2π`, Hz.
    pub natural_frequency_hz: Option<f64>,
    /// `−Re s/|s|`.
    pub damping_ratio: Option<f64>,
}

fn pole(z: Complex<f64>, period: f64) -> Pole {
    let s = (z.norm() > 1e-12).then(|| z.ln() / period);
    Pole {
        z_re: z.re,
        z_im: z.im,
        z_abs: z.norm(),
        s_re: s.map(|s| s.re),
        s_im: s.map(|s| s.im),
        natural_frequency_hz: s.map(|s| s.norm() / (2.0 * std::f64::consts::PI)),
        damping_ratio: s.map(|s| {
            if s.norm() > 0.0 {
                -s.re / s.norm()
            } else {
                0.0
            }
        }),
    }
}

/// Time responses at the control ticks, the scenario's loop beside the passive car.
#[derive(Clone, Debug, Serialize)]
pub struct TimeResponse {
    /// What excites it.
    pub input: &'static str,
    /// Tick times, s.
    pub time_s: Vec<f64>,
    /// Per [`RESPONSE_OUTPUTS`] entry: the loop's samples.
    pub closed: Vec<Vec<f64>>,
    /// Per [`RESPONSE_OUTPUTS`] entry: the passive car's samples.
    pub passive: Vec<Vec<f64>>,
    /// The command, in the driver's unit.
    pub command: Vec<f64>,
}

/// One frequency of the responses.
#[derive(Clone, Debug, Serialize)]
pub struct FrequencyPoint {
    /// Hz.
    pub frequency_hz: f64,
    /// Per [`RESPONSE_OUTPUTS`] entry: `(magnitude, phase in degrees, unwrapped)` of the loop's
    /// response to road displacement (per m of road).
    pub closed: Vec<(f64, f64)>,
    /// The same for the passive car.
    pub passive: Vec<(f64, f64)>,
    /// The loop transfer `L` at this frequency (`None` above Nyquist or at a pole).
    pub loop_transfer: Option<(f64, f64)>,
}

/// The stationary RMS on the scenario's ISO 8608 road.
#[derive(Clone, Debug, Serialize)]
pub struct RoadRms {
    /// `G_q(n0)`, m³.
    pub roughness_m3: f64,
    /// m/s.
    pub speed_m_s: f64,
    /// 1/m.
    pub lower_cutoff_1_m: f64,
    /// The passive car (continuous Lyapunov equation).
    pub passive: StationaryRms,
    /// The scenario's loop at its control ticks (discrete Lyapunov equation); `None` when the
    /// loop is unstable.
    pub closed: Option<LoopRms>,
    /// The command's limit (driver range or the PID's own), in the command's unit.
    pub command_limit: f64,
    /// The share of ticks at which the linear loop's Gaussian command would exceed the limit,
    /// `erfc(limit / (σ √2))`: where this is not small the run saturates and its RMS differs.
    pub share_beyond_limit: Option<f64>,
}

/// The controller's parameters as the loop uses them (SI, the command's unit per measured unit),
/// so that an independent tool can rebuild the law.
#[derive(Clone, Debug, Default, Serialize)]
pub struct LawParameters {
    /// PID: `body_displacement` or `deflection`.
    pub measure: Option<&'static str>,
    /// PID `K_p`.
    pub kp: Option<f64>,
    /// PID `K_i`, per second.
    pub ki: Option<f64>,
    /// PID `K_d`, seconds.
    pub kd: Option<f64>,
    /// PID derivative filter `T_f`, s.
    pub derivative_filter_s: Option<f64>,
    /// Skyhook family `c_sky`, N·s/m.
    pub sky_damping: Option<f64>,
    /// Skyhook family `c_gnd`, N·s/m.
    pub ground_damping: Option<f64>,
    /// LQR gain `K` on `[x_s − x_t, x_u − x_t, ẋ_s, ẋ_u]`, N per state unit.
    pub lqr_gain: Option<[f64; 4]>,
    /// The sensors' velocity filter `T_v`, s.
    pub velocity_filter_s: f64,
    /// The sensors' latency, ticks.
    pub latency_ticks: usize,
}

fn law_parameters(scenario: &Scenario) -> LawParameters {
    let mut p = LawParameters {
        velocity_filter_s: scenario.sensors.velocity_filter,
        latency_ticks: scenario.sensors.latency_ticks,
        ..Default::default()
    };
    match &scenario.controller {
        ControllerSpec::Pid(c) => {
            p.measure = Some(match c.measure {
                magdamp_core::PidMeasure::BodyDisplacement => "body_displacement",
                magdamp_core::PidMeasure::Deflection => "deflection",
            });
            p.kp = Some(c.kp);
            p.ki = Some(c.ki);
            p.kd = Some(c.kd);
            p.derivative_filter_s = Some(c.derivative_filter);
        }
        ControllerSpec::Skyhook(c) | ControllerSpec::Groundhook(c) | ControllerSpec::Hybrid(c) => {
            p.sky_damping = Some(c.sky_damping);
            p.ground_damping = Some(c.ground_damping);
        }
        ControllerSpec::Lqr(c) => {
            p.lqr_gain = magdamp_core::control::lqr::design(
                &StateSpace::from_quarter_car(&scenario.quarter_car),
                c,
            )
            .ok()
            .map(|d| d.gain);
        }
        _ => {}
    }
    p
}

/// The analysis of a linear loop.
#[derive(Clone, Debug, Serialize)]
pub struct LoopReport {
    /// `controller.kind`.
    pub kind: &'static str,
    /// What the loop is, in words (`None` for a passive scenario: the loop is open).
    pub law: Option<String>,
    /// `T_c`, s.
    pub period_s: f64,
    /// `1/(2 T_c)`, Hz.
    pub nyquist_hz: f64,
    /// The command's unit.
    pub command_unit: &'static str,
    /// The law's parameters.
    pub parameters: LawParameters,
    /// The coil's force per unit of command at the static point.
    pub force_per_command: f64,
    /// The plant's state names.
    pub plant_states: Vec<&'static str>,
    /// The continuous plant, inputs `[road m, command]`, outputs body displacement,
    /// acceleration, deflection, deflection rate, tyre load.
    pub plant: Matrices,
    /// The plant discretised at `T_c` (zero-order hold on both inputs).
    pub plant_discrete: Matrices,
    /// The controller, inputs the readings `[x_s, x_u, x_t]`, output the command.
    pub controller: Matrices,
    /// `L(z)`, broken at the command (negative feedback).
    pub loop_transfer: Matrices,
    /// The closed loop, input the road (held per tick), outputs as the plant's plus the command.
    pub closed_loop: Matrices,
    /// Whether every closed-loop pole lies inside the unit circle.
    pub stable: bool,
    /// Closed-loop poles, by natural frequency.
    pub poles: Vec<Pole>,
    /// Margins (`None` for an open loop).
    pub margins: Option<Margins>,
    /// Response to a 1 m road step (in the CSV files, not in JSON).
    #[serde(skip)]
    pub step: TimeResponse,
    /// Response to a 1 N·s force impulse on the body (its velocity starts at `1/m_s`) (in the CSV files, not in JSON).
    #[serde(skip)]
    pub impulse: TimeResponse,
    /// Frequency responses (in the CSV files, not in JSON).
    #[serde(skip)]
    pub frequency: Vec<FrequencyPoint>,
    /// `None` unless the road is ISO 8608 filtered noise.
    pub stationary_rms: Option<RoadRms>,
}

/// The scenario's loop analysed, or why it has no linear form.
#[derive(Clone, Debug, Serialize)]
#[serde(tag = "status", rename_all = "snake_case")]
pub enum OwnLoop {
    /// A linear loop and its analysis.
    Linear(Box<LoopReport>),
    /// The controller has no linear form; nothing else is analysed in its place.
    NotLinear {
        /// `controller.kind`.
        kind: &'static str,
        /// Why.
        reason: String,
    },
}

impl OwnLoop {
    /// The analysis, if the loop is linear.
    pub fn linear(&self) -> Option<&LoopReport> {
        match self {
            OwnLoop::Linear(r) => Some(r),
            OwnLoop::NotLinear { .. } => None,
        }
    }
}

/// The most samples the time responses keep (`magdamp linear`'s `loop_step.csv`).
pub const RESPONSE_SAMPLES: usize = 4000;

/// The text of `loop_step.csv`: the road step and the force impulse, the loop beside passive,
/// one row per kept tick.
pub fn step_csv(r: &LoopReport) -> String {
    let mut s = String::from("response,time_s");
    for prefix in ["loop", "passive"] {
        for (_, name, unit) in RESPONSE_OUTPUTS {
            let _ = write!(
                s,
                ",{prefix}_{name}_{}",
                unit.replace("/s^2", "_s2").replace('/', "_")
            );
        }
    }
    let _ = writeln!(s, ",command_{}", r.command_unit);
    for (label, t) in [("road_step", &r.step), ("force_impulse", &r.impulse)] {
        for (k, time) in t.time_s.iter().enumerate() {
            let _ = write!(s, "{label},{time:?}");
            for series in t.closed.iter().chain(&t.passive) {
                let _ = write!(s, ",{:?}", series[k]);
            }
            let _ = writeln!(s, ",{:?}", t.command[k]);
        }
    }
    s
}

/// The text of `loop_frequency_response.csv`: per frequency the loop's and the passive car's
/// response to road displacement, and the loop transfer `L` (empty where undefined).
pub fn frequency_csv(r: &LoopReport) -> String {
    let mut s = String::from("frequency_hz");
    for prefix in ["loop", "passive"] {
        for (_, name, _) in RESPONSE_OUTPUTS {
            let _ = write!(s, ",{prefix}_{name}_magnitude,{prefix}_{name}_phase_deg");
        }
    }
    s += ",loop_transfer_magnitude,loop_transfer_phase_deg\n";
    for p in &r.frequency {
        let _ = write!(s, "{:?}", p.frequency_hz);
        for (m, ph) in p.closed.iter().chain(&p.passive) {
            let _ = write!(s, ",{m:?},{ph:?}");
        }
        match p.loop_transfer {
            Some((m, ph)) => {
                let _ = writeln!(s, ",{m:?},{ph:?}");
            }
            None => s += ",,\n",
        }
    }
    s
}

/// The command limit of the scenario's controller.
fn command_limit(scenario: &Scenario) -> f64 {
    let qc = &scenario.quarter_car;
    let (lo, hi) = qc.driver.command_range(&qc.coil);
    let (lo, hi) = match &scenario.controller {
        ControllerSpec::Pid(p) => (p.output_min.unwrap_or(lo), p.output_max.unwrap_or(hi)),
        _ => (lo, hi),
    };
    (-lo).min(hi)
}

fn mag_phase(values: &[Option<Complex<f64>>]) -> Vec<Option<(f64, f64)>> {
    // Unwrap along the run of defined values.
    let phases: Vec<f64> = values
        .iter()
        .flatten()
        .map(|h| h.arg().to_degrees())
        .collect();
    let mut unwrapped = unwrap_degrees(&phases).into_iter();
    values
        .iter()
        .map(|v| v.map(|h| (h.norm(), unwrapped.next().unwrap_or(f64::NAN))))
        .collect()
}

/// Analyses `scenario`'s own loop on the frequency grid `freqs` (Hz); time responses over
/// `duration` seconds of ticks (`None`: five times the slowest closed-loop time constant, 1 to 30
/// s), at most `max_samples` samples kept (evenly thinned).
pub fn analyse(
    scenario: &Scenario,
    freqs: &[f64],
    duration: Option<f64>,
    max_samples: usize,
) -> crate::Result<OwnLoop> {
    let lp = match SampledLoop::of(scenario) {
        Ok(lp) => lp,
        Err(magdamp_core::ModelError::Unsupported {
            key: "controller.kind",
            reason,
        }) => {
            return Ok(OwnLoop::NotLinear {
                kind: scenario.controller.kind(),
                reason,
            })
        }
        Err(e) => {
            return Err(crate::StudyError::Run {
                context: "the scenario's loop".into(),
                source: e,
            })
        }
    };
    let t = lp.period;
    let closed = lp.closed();
    let plant_d = lp.plant_discrete();
    let l = lp.loop_transfer();
    let stable = closed.is_stable();
    let mut poles: Vec<Pole> = closed.poles().into_iter().map(|z| pole(z, t)).collect();
    poles.sort_by(|a, b| {
        a.natural_frequency_hz
            .unwrap_or(f64::INFINITY)
            .total_cmp(&b.natural_frequency_hz.unwrap_or(f64::INFINITY))
            .then(a.z_im.total_cmp(&b.z_im))
    });
    let margins = lp.margins(freqs.first().copied().unwrap_or(0.01));

    // Time responses.
    let slowest = lp
        .closed_loop_poles_s()
        .iter()
        .chain(
            StateSpace::from_quarter_car(&scenario.quarter_car)
                .eigenvalues()
                .iter(),
        )
        .map(|s| -s.re)
        .filter(|d| *d > 0.0)
        .fold(f64::INFINITY, f64::min);
    let duration = duration.unwrap_or_else(|| (5.0 / slowest).clamp(1.0, 30.0));
    let steps = ((duration / t).round() as usize).max(2);
    let every = steps.div_ceil(max_samples.max(2));
    let ms = scenario.quarter_car.vehicle.sprung_mass;
    let response = |input: &'static str, road: f64, kick: f64| {
        let mut x0 = DVector::zeros(closed.a.nrows());
        x0[2] = kick;
        let y = closed.simulate(&x0, steps, |_| DVector::from_element(1, road));
        let mut p0 = DVector::zeros(plant_d.a.nrows());
        p0[2] = kick;
        let yp = plant_d.simulate(&p0, steps, |_| DVector::from_row_slice(&[road, 0.0]));
        let keep: Vec<usize> = (0..steps).step_by(every).collect();
        TimeResponse {
            input,
            time_s: keep.iter().map(|k| *k as f64 * t).collect(),
            closed: RESPONSE_OUTPUTS
                .iter()
                .map(|(i, _, _)| keep.iter().map(|k| y[*k][*i]).collect())
                .collect(),
            passive: RESPONSE_OUTPUTS
                .iter()
                .map(|(i, _, _)| keep.iter().map(|k| yp[*k][*i]).collect())
                .collect(),
            command: keep.iter().map(|k| y[*k][5]).collect(),
        }
    };
    let step = response("road step 1 m", 1.0, 0.0);
    let impulse = response("force impulse 1 N*s on the body", 0.0, 1.0 / ms);

    // Frequency responses.
    let nyquist = 0.5 / t;
    let plant = &lp.plant;
    let passive_at = |f: f64| {
        let n = plant.a.nrows();
        let s = Complex::new(0.0, 2.0 * std::f64::consts::PI * f);
        let m = DMatrix::<Complex<f64>>::identity(n, n) * s - plant.a.map(|v| Complex::new(v, 0.0));
        let x = m
            .lu()
            .solve(&plant.b.columns(0, 1).map(|v| Complex::new(v, 0.0)))?;
        let y = plant.c.map(|v| Complex::new(v, 0.0)) * x
            + plant.d.columns(0, 1).map(|v| Complex::new(v, 0.0));
        Some(y.iter().copied().collect::<Vec<_>>())
    };
    let closed_h: Vec<Option<Vec<Complex<f64>>>> =
        freqs.iter().map(|f| lp.road_response(*f)).collect();
    let passive_h: Vec<Option<Vec<Complex<f64>>>> = freqs.iter().map(|f| passive_at(*f)).collect();
    let per_output = |h: &[Option<Vec<Complex<f64>>>]| {
        RESPONSE_OUTPUTS
            .iter()
            .map(|(i, _, _)| {
                mag_phase(
                    &h.iter()
                        .map(|v| v.as_ref().map(|v| v[*i]))
                        .collect::<Vec<_>>(),
                )
            })
            .collect::<Vec<_>>()
    };
    let passive_mp = per_output(&passive_h);
    // The loop's phase on the passive curve's branch at the lowest frequency, so that the two
    // curves are compared, not two whole turns apart.
    let closed_mp: Vec<Vec<Option<(f64, f64)>>> = per_output(&closed_h)
        .into_iter()
        .zip(&passive_mp)
        .map(|(c, p)| {
            let first = |v: &[Option<(f64, f64)>]| v.iter().flatten().next().map(|x| x.1);
            let turns = match (first(&c), first(p)) {
                (Some(a), Some(b)) => ((b - a) / 360.0).round() * 360.0,
                _ => 0.0,
            };
            c.into_iter()
                .map(|x| x.map(|(m, ph)| (m, ph + turns)))
                .collect()
        })
        .collect();
    let l_mp = mag_phase(
        &freqs
            .iter()
            .map(|f| {
                (*f <= nyquist * (1.0 + 1e-12))
                    .then(|| l.frequency_response(*f).map(|h| h[(0, 0)]))
                    .flatten()
            })
            .collect::<Vec<_>>(),
    );
    let nan = (f64::NAN, f64::NAN);
    let frequency = freqs
        .iter()
        .enumerate()
        .map(|(k, f)| FrequencyPoint {
            frequency_hz: *f,
            closed: closed_mp.iter().map(|c| c[k].unwrap_or(nan)).collect(),
            passive: passive_mp.iter().map(|c| c[k].unwrap_or(nan)).collect(),
            loop_transfer: if matches!(lp.law, LoopLaw::Open) {
                None
            } else {
                l_mp[k]
            },
        })
        .collect();

    let stationary_rms = match scenario.road {
        RoadSpec::Iso8608 {
            roughness,
            speed,
            lower_cutoff,
            method: Iso8608Method::FilteredNoise,
        } => StateSpace::from_quarter_car(&scenario.quarter_car)
            .iso8608_rms(roughness, speed, lower_cutoff)
            .map(|passive| {
                let closed = lp.iso8608_rms(roughness, speed, lower_cutoff);
                let limit = command_limit(scenario);
                RoadRms {
                    roughness_m3: roughness,
                    speed_m_s: speed,
                    lower_cutoff_1_m: lower_cutoff,
                    passive,
                    share_beyond_limit: closed.and_then(|c| {
                        (c.command > 0.0)
                            .then(|| statrs::function::erf::erfc(limit / (c.command * 2f64.sqrt())))
                    }),
                    closed,
                    command_limit: limit,
                }
            }),
        _ => None,
    };

    Ok(OwnLoop::Linear(Box::new(LoopReport {
        kind: lp.kind,
        law: match &lp.law {
            LoopLaw::Open => None,
            LoopLaw::Linear(s) => Some(s.clone()),
        },
        period_s: t,
        nyquist_hz: nyquist,
        command_unit: lp.command_unit,
        parameters: law_parameters(scenario),
        force_per_command: lp.force_per_command,
        plant_states: lp.plant_states.clone(),
        plant: Matrices {
            a: rows(&lp.plant.a),
            b: rows(&lp.plant.b),
            c: rows(&lp.plant.c),
            d: rows(&lp.plant.d),
            period_s: None,
        },
        plant_discrete: Matrices::discrete(&plant_d),
        controller: Matrices::discrete(&lp.controller),
        loop_transfer: Matrices::discrete(&l),
        closed_loop: Matrices::discrete(&closed),
        stable,
        poles,
        margins,
        step,
        impulse,
        frequency,
        stationary_rms,
    })))
}
