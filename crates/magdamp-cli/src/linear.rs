//! `magdamp linear SCENARIO --out DIR`: the linearised plant (MODEL.md §4), passive and with the LQR
//! loop closed: eigenvalues, natural frequencies, damping ratios, frequency responses (CSV and Bode
//! plots) and the matrices (JSON) an independent tool can re-solve.

use anyhow::{Context, Result};
use magdamp_core::control::lqr::{self, closed_loop, LqrDesign};
use magdamp_core::control::LqrConfig;
use magdamp_core::linear::{Complex, StationaryRms};
use magdamp_core::{ControllerSpec, Scenario, StateSpace};
use magdamp_report::plot::{Axis, Figure, Legend, Panel, Series, Style, PASSIVE, SEMI_ACTIVE};
use magdamp_scenario::output;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Frequency grid and extra points of `magdamp linear`.
#[derive(Clone, Debug, clap::Args)]
pub struct LinearArgs {
    /// A scenario file (TOML) or the name of an embedded preset.
    pub scenario: String,
    #[command(flatten)]
    pub overrides: crate::scenario_args::Overrides,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Lowest frequency of the grid, Hz.
    #[arg(long, default_value_t = 0.1)]
    pub f_min: f64,
    /// Highest frequency of the grid, Hz.
    #[arg(long, default_value_t = 100.0)]
    pub f_max: f64,
    /// Points of the log-spaced grid (2 to 100 000).
    #[arg(long, default_value_t = 300, value_parser = points_in_range)]
    pub points: usize,
    /// An extra frequency to include exactly, Hz (repeatable).
    #[arg(long = "at")]
    pub at: Vec<f64>,
}

/// Inputs of the model, as named in the files.
const INPUTS: [(&str, &str); 2] = [("road", "m"), ("force", "N")];
/// Outputs reported: (index in the model's outputs, name, unit).
const OUTPUTS: [(usize, &str, &str); 4] = [
    (0, "body_acc", "m/s^2"),
    (1, "deflection", "m"),
    (2, "deflection_rate", "m/s"),
    (3, "tire_load", "N"),
];

#[derive(Serialize)]
struct Mode {
    re: f64,
    im: f64,
    natural_frequency_hz: f64,
    damping_ratio: f64,
}

fn modes(eigenvalues: &[Complex<f64>]) -> Vec<Mode> {
    let mut v: Vec<Mode> = eigenvalues
        .iter()
        .map(|l| {
            let wn = l.norm();
            Mode {
                re: l.re,
                im: l.im,
                natural_frequency_hz: wn / (2.0 * std::f64::consts::PI),
                damping_ratio: if wn > 0.0 { -l.re / wn } else { f64::NAN },
            }
        })
        .collect();
    v.sort_by(|a, b| {
        a.natural_frequency_hz
            .total_cmp(&b.natural_frequency_hz)
            .then(a.im.total_cmp(&b.im))
    });
    v
}

fn rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|i| (0..C).map(|j| m[(i, j)]).collect())
        .collect()
}

fn drows(m: &nalgebra::DMatrix<f64>) -> Vec<Vec<f64>> {
    (0..m.nrows())
        .map(|i| (0..m.ncols()).map(|j| m[(i, j)]).collect())
        .collect()
}

#[derive(Serialize)]
struct Model {
    states: [&'static str; 4],
    inputs: [&'static str; 2],
    outputs: [&'static str; 4],
    a: Vec<Vec<f64>>,
    b: Vec<Vec<f64>>,
    c: Vec<Vec<f64>>,
    d: Vec<Vec<f64>>,
}

fn model(ss: &StateSpace) -> Model {
    Model {
        states: ["x_s", "x_u", "v_s", "v_u"],
        inputs: ["road_m", "force_n"],
        outputs: [
            "body_acc_m_s2",
            "deflection_m",
            "deflection_rate_m_s",
            "tire_load_n",
        ],
        a: rows(&ss.a),
        b: rows(&ss.b),
        c: rows(&ss.c),
        d: rows(&ss.d),
    }
}

#[derive(Serialize)]
struct LqrReport {
    /// Where the weights come from: "scenario" or "default".
    weights_from: &'static str,
    acceleration_scale_m_s2: Option<f64>,
    deflection_scale_m: Option<f64>,
    tire_load_scale_n: Option<f64>,
    force_scale_n: f64,
    q: Vec<Vec<f64>>,
    r: Vec<Vec<f64>>,
    n: Vec<Vec<f64>>,
    /// `u = −K x`, `x = [x_s, x_u, v_s, v_u]` (the controller uses displacements relative to the road).
    gain: [f64; 4],
    riccati: Vec<Vec<f64>>,
    riccati_relative_residual: f64,
    closed_loop_modes: Vec<Mode>,
    closed_loop: Model,
}

/// The stationary RMS on the scenario's ISO 8608 road, from the Lyapunov equation.
#[derive(Serialize)]
struct RoadRms {
    roughness_m3: f64,
    speed_m_s: f64,
    lower_cutoff_1_m: f64,
    /// The linearised plant with no actuator force (the scenario's own loop when its controller
    /// is passive).
    passive: StationaryRms,
    /// The LQR state feedback of this report closed ideally (continuous, full state, no
    /// saturation).
    lqr: Option<StationaryRms>,
}

#[derive(Serialize)]
struct LinearReport {
    scenario: String,
    driver_mode: &'static str,
    magnet_stiffness_n_per_m: f64,
    model: Model,
    passive_modes: Vec<Mode>,
    lqr: LqrReport,
    /// `None` unless the road is ISO 8608 filtered noise.
    stationary_rms: Option<RoadRms>,
}

/// The stationary RMS of the passive plant and the ideal LQR loop on `scenario`'s road, if it
/// is an ISO 8608 filtered-noise road.
fn road_rms(scenario: &Scenario, an: &Analysis) -> Option<RoadRms> {
    let magdamp_core::road::RoadSpec::Iso8608 {
        roughness,
        speed,
        lower_cutoff,
        method: magdamp_core::road::Iso8608Method::FilteredNoise,
    } = scenario.road
    else {
        return None;
    };
    Some(RoadRms {
        roughness_m3: roughness,
        speed_m_s: speed,
        lower_cutoff_1_m: lower_cutoff,
        passive: an.open.iso8608_rms(roughness, speed, lower_cutoff)?,
        lqr: an.closed.iso8608_rms(roughness, speed, lower_cutoff),
    })
}

/// The LQR weights of the scenario's controller, or the plant's defaults.
pub fn lqr_weights(scenario: &Scenario) -> (LqrConfig, &'static str) {
    match &scenario.controller {
        ControllerSpec::Lqr(c) => (*c, "scenario"),
        _ => (LqrConfig::default_for(&scenario.quarter_car), "default"),
    }
}

/// Most points of the frequency grid (`--points`).
const MAX_POINTS: usize = 100_000;

/// `--points`: a whole number from 2 to [`MAX_POINTS`].
fn points_in_range(text: &str) -> std::result::Result<usize, String> {
    let n: usize = text
        .parse()
        .map_err(|_| format!("\"{text}\" is not a whole number"))?;
    if (2..=MAX_POINTS).contains(&n) {
        Ok(n)
    } else {
        Err(format!(
            "{n} is out of range: the grid takes 2 to {MAX_POINTS} points"
        ))
    }
}

fn grid(args: &LinearArgs) -> Result<Vec<f64>> {
    let bad = |what: &str| {
        anyhow::Error::new(magdamp_scenario::ScenarioError::BadValue {
            key: what.into(),
            reason: "must be a positive finite frequency, --f-min below --f-max".into(),
        })
    };
    if !(args.f_min > 0.0 && args.f_max > args.f_min && args.f_max.is_finite()) {
        return Err(bad("--f-min/--f-max"));
    }
    if !(2..=MAX_POINTS).contains(&args.points) {
        anyhow::bail!(magdamp_scenario::ScenarioError::BadValue {
            key: "--points".into(),
            reason: format!("must be 2 to {MAX_POINTS}"),
        });
    }
    let mut f: Vec<f64> = (0..args.points)
        .map(|k| args.f_min * (args.f_max / args.f_min).powf(k as f64 / (args.points - 1) as f64))
        .collect();
    for &x in &args.at {
        if !(x > 0.0 && x.is_finite()) {
            return Err(bad("--at"));
        }
        f.push(x);
    }
    f.sort_by(f64::total_cmp);
    f.dedup();
    Ok(f)
}

/// One curve: magnitude and phase per frequency.
struct Curve {
    input: usize,
    output: usize,
    points: Vec<(f64, f64, f64)>,
}

fn responses(ss: &StateSpace, freqs: &[f64]) -> Vec<Curve> {
    let mut curves = Vec::new();
    let h: Vec<_> = freqs.iter().map(|f| ss.frequency_response(*f)).collect();
    for input in 0..2 {
        for (oi, (row, _, _)) in OUTPUTS.iter().enumerate() {
            let points = freqs
                .iter()
                .zip(&h)
                .filter_map(|(f, h)| {
                    h.as_ref().map(|h| {
                        let v = h[(*row, input)];
                        (*f, v.norm(), v.arg().to_degrees())
                    })
                })
                .collect();
            curves.push(Curve {
                input,
                output: oi,
                points,
            });
        }
    }
    curves
}

fn bode(id: &str, title: &str, input: usize, passive: &[Curve], lqr: &[Curve]) -> Figure {
    let mut panels = Vec::new();
    for (oi, (_, name, unit)) in OUTPUTS.iter().enumerate() {
        if *name == "deflection_rate" {
            continue;
        }
        let find = |cs: &[Curve]| {
            cs.iter()
                .find(|c| c.input == input && c.output == oi)
                .map(|c| c.points.clone())
                .unwrap_or_default()
        };
        let (p, l) = (find(passive), find(lqr));
        let in_unit = INPUTS[input].1;
        let mag = |pts: &[(f64, f64, f64)]| pts.iter().map(|(f, m, _)| (*f, *m)).collect();
        let ph = |pts: &[(f64, f64, f64)]| pts.iter().map(|(f, _, d)| (*f, *d)).collect();
        panels.push(
            Panel::new(
                format!("{name} per {}", INPUTS[input].0),
                Axis::log("frequency (Hz)"),
                Axis::log(format!("|H| ({unit} per {in_unit})")),
                vec![
                    Series::line("passive", PASSIVE, mag(&p)),
                    Series::line("LQR closed loop", SEMI_ACTIVE, mag(&l)).styled(Style::Dashed),
                ],
            )
            .legend(Legend::LowerLeft),
        );
        panels.push(Panel::new(
            format!("{name} per {}: phase", INPUTS[input].0),
            Axis::log("frequency (Hz)"),
            Axis::linear("phase (deg)").range(-180.0, 180.0),
            vec![
                Series::line("passive", PASSIVE, ph(&p)),
                Series::line("LQR closed loop", SEMI_ACTIVE, ph(&l)).styled(Style::Dashed),
            ],
        ));
    }
    Figure::panels(id, title, 2, panels)
}

/// The files `linear` writes.
fn outputs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = ["linear.json", "eigenvalues.csv", "frequency_response.csv"]
        .iter()
        .map(|f| dir.join(f))
        .collect();
    for id in ["bode_road", "bode_force"] {
        v.push(dir.join(format!("{id}.svg")));
        v.push(dir.join(format!("{id}.png")));
    }
    v
}

/// The linear analysis of a scenario: the model, its LQR design and the closed loop.
pub struct Analysis {
    /// The open (passive) model.
    pub open: StateSpace,
    /// The LQR weights used and where they come from.
    pub weights: (LqrConfig, &'static str),
    /// The design.
    pub design: LqrDesign,
    /// The closed loop, inputs `[x_t, extra force]`.
    pub closed: StateSpace,
}

/// Linearises `scenario` and designs its LQR.
pub fn analyse(scenario: &Scenario) -> Result<Analysis> {
    let open = StateSpace::from_quarter_car(&scenario.quarter_car);
    let weights = lqr_weights(scenario);
    let design = lqr::design(&open, &weights.0).context("LQR design")?;
    let closed = closed_loop(&open, &design.gain);
    Ok(Analysis {
        open,
        weights,
        design,
        closed,
    })
}

/// Runs `magdamp linear`.
pub fn run(args: &LinearArgs) -> Result<()> {
    let files = outputs(&args.out);
    output::clear(&files)?;
    let freqs = grid(args)?;
    let scenario = args.overrides.load(&args.scenario)?;
    let an = analyse(&scenario)?;
    let qc = &scenario.quarter_car;
    let (cfg, from) = an.weights;
    let (q, r, n) = lqr::weights(&an.open, &cfg);

    let written = (|| -> Result<()> {
        let passive = responses(&an.open, &freqs);
        let lqr_curves = responses(&an.closed, &freqs);

        let mut csv =
            String::from("loop,input,output,frequency_hz,magnitude,magnitude_db,phase_deg,unit\n");
        for (name, curves) in [("passive", &passive), ("lqr", &lqr_curves)] {
            for c in curves {
                let (_, out, unit) = OUTPUTS[c.output];
                let (inp, in_unit) = INPUTS[c.input];
                for (f, m, ph) in &c.points {
                    csv += &format!(
                        "{name},{inp},{out},{f:?},{m:?},{:?},{ph:?},{unit}/{in_unit}\n",
                        20.0 * m.log10()
                    );
                }
            }
        }
        output::write_text(&args.out.join("frequency_response.csv"), &csv)?;

        let passive_modes = modes(&an.open.eigenvalues());
        let lqr_modes = modes(&an.design.closed_loop);
        let mut eig = String::from("loop,re,im,natural_frequency_hz,damping_ratio\n");
        for (name, ms) in [("passive", &passive_modes), ("lqr", &lqr_modes)] {
            for m in ms {
                eig += &format!(
                    "{name},{:?},{:?},{:?},{:?}\n",
                    m.re, m.im, m.natural_frequency_hz, m.damping_ratio
                );
            }
        }
        output::write_text(&args.out.join("eigenvalues.csv"), &eig)?;

        let report = LinearReport {
            scenario: scenario.name.clone(),
            driver_mode: match qc.driver.mode {
                magdamp_core::DriveMode::Voltage => "voltage",
                magdamp_core::DriveMode::Current => "current",
                magdamp_core::DriveMode::Force => "force",
            },
            magnet_stiffness_n_per_m: if qc.has_magnet() {
                qc.magnet.dforce_dz(qc.magnet.static_gap, 0.0)
            } else {
                0.0
            },
            model: model(&an.open),
            passive_modes,
            stationary_rms: road_rms(&scenario, &an),
            lqr: LqrReport {
                weights_from: from,
                acceleration_scale_m_s2: cfg.acceleration_scale,
                deflection_scale_m: cfg.deflection_scale,
                tire_load_scale_n: cfg.tire_load_scale,
                force_scale_n: cfg.force_scale,
                q: drows(&q),
                r: drows(&r),
                n: drows(&n),
                gain: an.design.gain,
                riccati: drows(&an.design.riccati),
                riccati_relative_residual: an.design.residual,
                closed_loop_modes: lqr_modes,
                closed_loop: model(&an.closed),
            },
        };
        output::write_json(&args.out.join("linear.json"), &report)?;

        for (id, title, input) in [
            ("bode_road", "Frequency response to road displacement", 0),
            ("bode_force", "Frequency response to coil force", 1),
        ] {
            bode(
                id,
                &format!("{title}: {}", scenario.name),
                input,
                &passive,
                &lqr_curves,
            )
            .save(&args.out)
            .with_context(|| format!("figure {id}"))?;
        }
        Ok(())
    })();
    written.inspect_err(|_| {
        let _ = output::clear(&files);
    })?;

    println!(
        "{}: modes (natural frequency, damping ratio)",
        scenario.name
    );
    let show = |ms: &[Mode]| {
        ms.iter()
            .filter(|m| m.im >= 0.0)
            .map(|m| format!("{:.3} Hz ζ {:.3}", m.natural_frequency_hz, m.damping_ratio))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!("  passive: {}", show(&modes(&an.open.eigenvalues())));
    println!(
        "  LQR ({} weights, K = [{:.4e}, {:.4e}, {:.4e}, {:.4e}]): {}",
        from,
        an.design.gain[0],
        an.design.gain[1],
        an.design.gain[2],
        an.design.gain[3],
        show(&modes(&an.design.closed_loop))
    );
    match road_rms(&scenario, &an) {
        Some(r) => {
            let show = |what: &str, s: &StationaryRms| {
                println!(
                    "  {what}: body acceleration {:.4} m/s^2, deflection {:.3} mm, tyre load {:.1} N, body displacement {:.3} mm",
                    s.body_acc_m_s2,
                    s.deflection_m * 1e3,
                    s.tire_force_n,
                    s.body_disp_m * 1e3
                );
            };
            println!(
                "stationary RMS on the road (ISO 8608, G_q(n0) = {:.3e} m^3, {} m/s; Lyapunov equation of the linear model):",
                r.roughness_m3, r.speed_m_s
            );
            show("passive", &r.passive);
            if let Some(l) = &r.lqr {
                show("LQR (ideal state feedback)", l);
            }
        }
        None => println!(
            "stationary RMS: computed for an ISO 8608 road with method \"filtered-noise\" only"
        ),
    }
    println!("written: {}", args.out.display());
    Ok(())
}
