//! Closed-loop responses on the paper's road: time response (Fig. 9, 14, 15), the windowed tables
//! (Tables 6 and 7) with their PSDs (Fig. 16), and the constant-voltage runs (Fig. 18).

use super::{column, pct, trace, Cell, Context, ReportError, Study, Table};
use crate::plot::{Axis, Figure, Legend, Panel, Series, PALETTE, PASSIVE, SEMI_ACTIVE};
use magdamp_core::analysis::welch;
use magdamp_core::metrics::{difference, reduction_percent, Comparison};
use magdamp_core::road::Step;
use magdamp_core::sim::Row;
use magdamp_core::{ControllerSpec, DriveMode, RoadSpec};

/// Fig. 9/14/15 and Tables 6/7 with Fig. 16, from one passive and one semi-active run (seed of the
/// preset).
pub(crate) fn time_response(ctx: &Context) -> Result<Vec<Study>, ReportError> {
    let semi = &ctx.paper;
    let passive = semi.passive();
    let (ps, prow) = ctx.series(&passive, "paper preset, passive")?;
    let (cs, crow) = ctx.series(semi, "paper preset, semi-active")?;
    let cmp = Comparison::new(ps.clone(), cs.clone());
    let seed = semi.simulation.seed;

    let panels = vec![
        Panel::new(
            "Body displacement",
            Axis::linear("time (s)"),
            Axis::linear("body displacement (mm)"),
            vec![
                Series::line("passive", PASSIVE, trace(&prow, |r| r.body_disp_m * 1e3)),
                Series::line(
                    "semi-active (PID)",
                    SEMI_ACTIVE,
                    trace(&crow, |r| r.body_disp_m * 1e3),
                ),
            ],
        ),
        Panel::new(
            "Body acceleration",
            Axis::linear("time (s)"),
            Axis::linear("body acceleration (m/s²)"),
            vec![
                Series::line("passive", PASSIVE, trace(&prow, |r| r.body_acc_m_s2)),
                Series::line(
                    "semi-active (PID)",
                    SEMI_ACTIVE,
                    trace(&crow, |r| r.body_acc_m_s2),
                ),
            ],
        ),
        Panel::new(
            "Coil current and magnet force change",
            Axis::linear("time (s)"),
            Axis::linear("coil current (mA)"),
            vec![Series::line(
                "semi-active coil current",
                SEMI_ACTIVE,
                trace(&crow, |r| r.coil_current_a * 1e3),
            )],
        ),
    ];
    let time_fig = Figure::panels(
        "fig09_15_time_response",
        "Passive against semi-active on the paper's road (Fig. 9 simulation, Fig. 14/15 experiment)",
        1,
        panels,
    );
    let max_abs =
        |rows: &[Row], f: fn(&Row) -> f64| rows.iter().map(|r| f(r).abs()).fold(0.0, f64::max);
    let pa = max_abs(&prow, |r| r.body_acc_m_s2);
    let ca = max_abs(&crow, |r| r.body_acc_m_s2);
    let whole = &cmp.reduction_percent.whole;
    let current_max = max_abs(&crow, |r| r.coil_current_a);
    let force_swing = {
        let f: Vec<f64> = column(&crow, |r| r.magnet_force_n);
        let (lo, hi) = f
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
                (a.min(*v), b.max(*v))
            });
        hi - lo
    };
    let time_study =
        Study {
            id: "time_response",
            title: "Time response, passive against semi-active".into(),
            answers: "paper Fig. 9 (simulation), Fig. 14 and 15 (experiment)".into(),
            figures: vec![time_fig],
            tables: vec![],
            findings: format!(
            "On the paper's road the PID with the Table 3 coil changes body displacement RMS by \
             {d} and its peak-to-valley by {pv}; body acceleration RMS by {a}. The largest \
             acceleration is {pa:.3} m/s² passive and {ca:.3} m/s² semi-active (the paper reports \
             2.5 → 0.3 m/s²). The coil current peaks at {imax:.0} mA (limit {ilim:.0} mA), which \
             swings the magnet force by {force_swing:.3} N against a {mass:.0} kg body{same}.",
            d = pct(-whole.body_disp_m.rms.unwrap_or(f64::NAN)),
            pv = pct(-whole.body_disp_m.peak_to_valley.unwrap_or(f64::NAN)),
            a = pct(-whole.body_acc_m_s2.rms.unwrap_or(f64::NAN)),
            imax = current_max * 1e3,
            ilim = semi.quarter_car.driver.current_limit(&semi.quarter_car.coil) * 1e3,
            mass = semi.quarter_car.vehicle.sprung_mass,
            same = if whole.body_disp_m.rms.is_some_and(|r| r.abs() < 2.0) {
                ": the two curves are almost indistinguishable"
            } else {
                ""
            },
        ),
            parameters: format!(
                "`paper` preset (PID kp = −500 A/m, kd = 100 A·s/m, assumed; Table 4 is missing), \
             {dur:.0} s, road seed {seed}; passive = same run with the coil off.",
                dur = semi.simulation.duration
            ),
            headline: format!(
                "body displacement RMS {}, acceleration RMS {} (seed {seed})",
                pct(-whole.body_disp_m.rms.unwrap_or(f64::NAN)),
                pct(-whole.body_acc_m_s2.rms.unwrap_or(f64::NAN))
            ),
        };

    // Tables 6 and 7.
    let table =
        |id: &str,
         caption: &str,
         scale: f64,
         unit: &str,
         pick: fn(&magdamp_core::metrics::Window) -> magdamp_core::metrics::WindowStats| {
            let mut rows = Vec::new();
            for (p, c) in ps.windows.iter().zip(&cs.windows) {
                let (pw, cw) = (pick(p), pick(c));
                for (name, pv, cv) in [
                    ("trough", pw.trough, cw.trough),
                    ("peak", pw.peak, cw.peak),
                    ("RMS", pw.rms, cw.rms),
                ] {
                    rows.push(vec![
                        Cell::Text(format!("{:.0}–{:.0} s", p.start_s, p.end_s)),
                        Cell::Text(name.into()),
                        Cell::Num(pv * scale, 5),
                        Cell::Num(cv * scale, 5),
                        Cell::Num(difference(pv, cv) * scale, 5),
                        Cell::Num(reduction_percent(pv, cv).unwrap_or(f64::NAN), 2),
                    ]);
                }
            }
            Table {
                id: id.into(),
                caption: caption.into(),
                header: vec![
                    "window".into(),
                    "statistic".into(),
                    format!("passive ({unit})"),
                    format!("semi-active ({unit})"),
                    format!("difference |p|−|c| ({unit})"),
                    "reduction (%)".into(),
                ],
                rows,
            }
        };
    let t6 = table(
        "table06_displacement",
        "Table 6: body displacement per window (paper's layout; difference = |passive| − |semi-active|)",
        1e3,
        "mm",
        |w| w.body_disp_m,
    );
    let t7 = table(
        "table07_acceleration",
        "Table 7: body acceleration per window (the paper's unit column says mm; it is m/s²)",
        1.0,
        "m/s²",
        |w| w.body_acc_m_s2,
    );
    let worst_window = cmp
        .reduction_percent
        .windows
        .iter()
        .filter_map(|w| w.body_disp_m.rms)
        .fold(f64::NEG_INFINITY, f64::max);

    let fs = 1.0 / semi.simulation.output_step;
    let segment = (prow.len() / 4).next_power_of_two().min(4096).max(256);
    let psd =
        |rows: &[Row], f: fn(&Row) -> f64, what: &str| -> Result<Vec<(f64, f64)>, ReportError> {
            let p = welch(&column(rows, f), fs, segment.min(rows.len()))
                .map_err(|e| ReportError::Settings(format!("{what}: {e}")))?;
            Ok(p.frequencies
                .into_iter()
                .zip(p.density)
                .skip(1)
                .filter(|(f, _)| *f <= 50.0)
                .collect())
        };
    let psd_fig = Figure::panels(
        "fig16_psd",
        "PSDs of the body response, passive against semi-active (Fig. 16)",
        2,
        vec![
            Panel::new(
                "Body displacement",
                Axis::log("frequency (Hz)"),
                Axis::log("PSD (m²/Hz)"),
                vec![
                    Series::line(
                        "passive",
                        PASSIVE,
                        psd(&prow, |r| r.body_disp_m, "displacement PSD")?,
                    ),
                    Series::line(
                        "semi-active",
                        SEMI_ACTIVE,
                        psd(&crow, |r| r.body_disp_m, "displacement PSD")?,
                    ),
                ],
            )
            .legend(Legend::LowerLeft),
            Panel::new(
                "Body acceleration",
                Axis::log("frequency (Hz)"),
                Axis::log("PSD ((m/s²)²/Hz)"),
                vec![
                    Series::line(
                        "passive",
                        PASSIVE,
                        psd(&prow, |r| r.body_acc_m_s2, "acceleration PSD")?,
                    ),
                    Series::line(
                        "semi-active",
                        SEMI_ACTIVE,
                        psd(&crow, |r| r.body_acc_m_s2, "acceleration PSD")?,
                    ),
                ],
            )
            .legend(Legend::LowerLeft),
        ],
    );
    // How far apart the two displacement spectra are, 0.2–20 Hz.
    let spectra_db = {
        let p = psd(&prow, |r| r.body_disp_m, "displacement PSD")?;
        let c = psd(&crow, |r| r.body_disp_m, "displacement PSD")?;
        p.iter()
            .zip(&c)
            .filter(|((f, _), _)| (0.2..=20.0).contains(f))
            .map(|((_, a), (_, b))| (10.0 * (b / a).log10()).abs())
            .fold(0.0, f64::max)
    };
    let tables_study = Study {
        id: "tables_6_7",
        title: "Windowed trough, peak and RMS (Tables 6 and 7) and the response PSDs".into(),
        answers: "paper Tables 6 and 7, Fig. 16".into(),
        figures: vec![psd_fig],
        tables: vec![t6, t7],
        findings: format!(
            "Per window, the best body-displacement RMS reduction is {worst_window:.2} %; the \
             paper prints differences of about 20 % (Table 6) and 10 % (Table 7). Between 0.2 and \
             20 Hz the semi-active displacement PSD differs from the passive one by at most \
             {spectra_db:.2} dB. Positive reduction means the semi-active run is smaller."
        ),
        parameters: format!(
            "as the time response; windows of {w:.0} s; Welch {segment}-sample segments at \
             {fs:.0} Hz (Hann, 50 % overlap).",
            w = semi.simulation.window
        ),
        headline: format!("best window RMS reduction {worst_window:.2} %"),
    };
    Ok(vec![time_study, tables_study])
}

/// Settling time: the last time after `from` at which `x` is outside ±`band` of its final value
/// (the mean of the last second), minus `from`.
fn settling_time(rows: &[Row], from: f64, band: f64) -> f64 {
    let end = rows.last().map_or(0.0, |r| r.t_s);
    let tail: Vec<f64> = rows
        .iter()
        .filter(|r| r.t_s >= end - 1.0)
        .map(|r| r.body_disp_m)
        .collect();
    let final_value = tail.iter().sum::<f64>() / tail.len().max(1) as f64;
    rows.iter()
        .filter(|r| r.t_s >= from && (r.body_disp_m - final_value).abs() > band)
        .map(|r| r.t_s)
        .fold(from, f64::max)
        - from
}

/// Fig. 18: the coil held at constant voltages.
pub(crate) fn constant_voltage(ctx: &Context) -> Result<Study, ReportError> {
    let mut base = ctx.paper.clone();
    base.quarter_car.driver.mode = DriveMode::Voltage;
    let qc = &base.quarter_car;
    let r = qc.coil.resistance;
    let step_height = 10e-3;
    let step_at = 1.0;
    let step_duration = 20.0;
    let volts = [0.0, 12.0, 18.0, 24.0, -18.0];
    let colors = [PASSIVE, PALETTE[0], SEMI_ACTIVE, PALETTE[1], PALETTE[2]];
    let mut noise_series = Vec::new();
    let mut step_series = Vec::new();
    let mut rows = Vec::new();
    let mut settle = Vec::new();
    for (&u, &color) in volts.iter().zip(&colors) {
        let mut s = base.clone();
        s.controller = if u == 0.0 {
            ControllerSpec::Passive
        } else {
            ControllerSpec::Constant { value: u }
        };
        s.name = format!("paper, constant {u:+.0} V");
        let label = if u == 0.0 {
            "0 V (passive)".to_string()
        } else {
            format!("{u:+.0} V")
        };
        let (summary, noise_rows) = ctx.series(&s, &s.name.clone())?;
        let mut step = s.clone();
        step.road = RoadSpec::Step(Step {
            height: step_height,
            start: step_at,
        });
        step.simulation.duration = step_duration;
        let (_, step_rows) = ctx.series(&step, &format!("{}, road step", s.name))?;
        let ts = settling_time(&step_rows, step_at, 0.02 * step_height);
        settle.push(ts);
        noise_series.push(Series::line(
            label.clone(),
            color,
            trace(&noise_rows, |r| r.body_disp_m * 1e3),
        ));
        step_series.push(Series::line(
            label,
            color,
            trace(&step_rows, |r| r.body_disp_m * 1e3),
        ));
        let i = u / r;
        let m = &qc.magnet;
        rows.push(vec![
            Cell::Num(u, 0),
            Cell::Num(i * 1e3, 1),
            Cell::Num(m.force(m.static_gap, i) - m.force(m.static_gap, 0.0), 3),
            Cell::Num(
                m.tangent_stiffness(qc.spring_stiffness, m.static_gap, i) / 1e3,
                4,
            ),
            Cell::Num(summary.whole.body_disp_m.rms * 1e3, 5),
            Cell::Num(summary.whole.body_acc_m_s2.rms, 5),
            Cell::Num(ts, 3),
            Cell::Num(summary.power_w.mean_coil_loss, 2),
        ]);
    }
    let figure = Figure::panels(
        "fig18_constant_voltage",
        "Coil held at constant voltage (Fig. 18), Table 3 coil in voltage mode",
        1,
        vec![
            Panel::new(
                "Body displacement on the paper's road",
                Axis::linear("time (s)"),
                Axis::linear("body displacement (mm)"),
                noise_series,
            ),
            Panel::new(
                format!(
                    "Response to a {:.0} mm road step at t = {step_at:.0} s",
                    step_height * 1e3
                ),
                Axis::linear("time (s)"),
                Axis::linear("body displacement (mm)"),
                step_series,
            )
            .legend(Legend::LowerRight),
        ],
    );
    let spread = settle.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
        - settle.iter().cloned().fold(f64::INFINITY, f64::min);
    let stiffness: Vec<f64> = volts
        .iter()
        .map(|u| {
            qc.magnet
                .tangent_stiffness(qc.spring_stiffness, qc.magnet.static_gap, u / r)
        })
        .collect();
    let k_spread = 100.0
        * (stiffness.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
            - stiffness.iter().cloned().fold(f64::INFINITY, f64::min))
        / stiffness[0];
    let small = k_spread < 1.0;
    Ok(Study {
        id: "constant_voltage",
        title: "Constant coil voltage and response speed".into(),
        answers: "paper §7, Fig. 18".into(),
        figures: vec![figure],
        tables: vec![Table {
            id: "table18_constant_voltage".into(),
            caption: "Constant-voltage runs: static force change, stiffness, response and settling"
                .into(),
            header: vec![
                "U (V)".into(),
                "i (mA)".into(),
                "ΔF at z0 (N)".into(),
                "tangent stiffness (N/mm)".into(),
                "body disp RMS (mm)".into(),
                "body acc RMS (m/s²)".into(),
                "2 % settling after step (s)".into(),
                "coil loss (W)".into(),
            ],
            rows,
        }],
        findings: format!(
            "Response speed is measured here as the 2 % settling time of the body after a \
             {h:.0} mm road step: the time after the step until the body stays within ±2 % of the \
             step height around its final position. It captures both the stiffness (frequency) \
             and the damping of the dominant mode, which is what the paper means by a faster \
             response. Across the voltages the settling times differ by {spread:.3} s and the \
             tangent stiffness by {k_spread:.2} %{verdict}",
            h = step_height * 1e3,
            verdict = if small {
                ": with the Table 3 coil the voltage cannot make the differences Fig. 18 shows; the \
                 paper's ordering (18 V best, 24 V larger amplitude) needs a much stronger coil \
                 (see the design map)."
            } else {
                "."
            },
        ),
        parameters: format!(
            "`paper` preset switched to driver mode `voltage` (L = {l:.2} H assumed), constant \
             controller at each voltage; road as the preset (seed {seed}) and a {h:.0} mm step \
             (duration {step_duration:.0} s).",
            l = qc.coil.inductance,
            seed = base.simulation.seed,
            h = step_height * 1e3,
        ),
        headline: format!("settling times within {spread:.3} s of each other across 0…24 V"),
    })
}
