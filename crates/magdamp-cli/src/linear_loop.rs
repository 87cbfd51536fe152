//! The files and figures of `magdamp linear` for the scenario's own loop
//! (`magdamp_study::linear_loop`): `own_loop.json`, `loop_step.csv`,
//! `loop_frequency_response.csv`, `loop_bode.svg/png` and `loop_step.svg/png`.

use anyhow::{Context, Result};
use magdamp_core::metrics::reduction_percent;
use magdamp_report::plot::{
    Axis, Figure, Legend, Panel, Series, Style, PASSIVE, REFERENCE, SEMI_ACTIVE,
};
use magdamp_scenario::output;
use magdamp_study::linear_loop::{
    frequency_csv, step_csv, LoopReport, OwnLoop, TimeResponse, RESPONSE_OUTPUTS,
};
use std::path::{Path, PathBuf};

/// Every file this part of `magdamp linear` may write in `dir`.
pub fn outputs(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = [
        "own_loop.json",
        "loop_step.csv",
        "loop_frequency_response.csv",
    ]
    .iter()
    .map(|f| dir.join(f))
    .collect();
    for id in ["loop_bode", "loop_step"] {
        v.push(dir.join(format!("{id}.svg")));
        v.push(dir.join(format!("{id}.png")));
    }
    v
}

fn unit_per_road(unit: &str) -> String {
    match unit {
        "m" => "m per m".into(),
        u => format!("{u} per m"),
    }
}

fn bode_figure(r: &LoopReport, name: &str) -> Figure {
    let mut panels = Vec::new();
    if r.margins.is_some() {
        let l: Vec<(f64, f64, f64)> = r
            .frequency
            .iter()
            .filter_map(|p| p.loop_transfer.map(|(m, ph)| (p.frequency_hz, m, ph)))
            .collect();
        let m = r.margins.as_ref();
        let mut mag = vec![Series::line(
            "loop transfer L",
            SEMI_ACTIVE,
            l.iter().map(|(f, m, _)| (*f, *m)).collect(),
        )];
        mag.push(Series::dashed(
            "|L| = 1",
            PASSIVE,
            vec![
                (l.first().map_or(0.1, |p| p.0), 1.0),
                (l.last().map_or(1.0, |p| p.0), 1.0),
            ],
        ));
        if let Some(pm) = m.and_then(|m| m.phase_margin) {
            mag.push(Series::points(
                format!("gain crossover {:.3} Hz", pm.frequency_hz),
                REFERENCE,
                vec![(pm.frequency_hz, 1.0)],
            ));
        }
        panels.push(
            Panel::new(
                "loop transfer L (broken at the command): magnitude",
                Axis::log("frequency (Hz)"),
                Axis::log("|L|"),
                mag,
            )
            .legend(Legend::Outside),
        );
        let mut ph = vec![Series::line(
            "loop transfer L",
            SEMI_ACTIVE,
            l.iter().map(|(f, _, p)| (*f, *p)).collect(),
        )];
        if let Some(gm) = m.and_then(|m| m.gain_margin) {
            // The phase crossing −180° (mod 360°) on the unwrapped curve nearest that frequency.
            let at = l
                .iter()
                .min_by(|a, b| {
                    (a.0 - gm.frequency_hz)
                        .abs()
                        .total_cmp(&(b.0 - gm.frequency_hz).abs())
                })
                .map_or(-180.0, |p| -180.0 + 360.0 * ((p.2 + 180.0) / 360.0).round());
            ph.push(Series::points(
                format!("phase crossover {:.3} Hz", gm.frequency_hz),
                REFERENCE,
                vec![(gm.frequency_hz, at)],
            ));
        }
        let mut panel = Panel::new(
            "loop transfer L: phase (unwrapped)",
            Axis::log("frequency (Hz)"),
            Axis::linear("phase (deg)"),
            ph,
        )
        .legend(Legend::Outside);
        if let Some(m) = m {
            panel = panel.note(match m.gain_margin {
                Some(g) => format!("gain margin {:.2} dB", 20.0 * g.margin.log10()),
                None => "gain margin infinite".into(),
            });
            panel = panel.note(match m.phase_margin {
                Some(p) => format!("phase margin {:.1} deg", p.margin),
                None => "phase margin infinite (|L| < 1)".into(),
            });
        }
        panels.push(panel);
    }
    for (k, (_, out, unit)) in RESPONSE_OUTPUTS.iter().enumerate() {
        if *out == "deflection" {
            continue;
        }
        let pts = |closed: bool, mag: bool| -> Vec<(f64, f64)> {
            r.frequency
                .iter()
                .map(|p| {
                    let (m, ph) = if closed { p.closed[k] } else { p.passive[k] };
                    (p.frequency_hz, if mag { m } else { ph })
                })
                .collect()
        };
        let own = format!("{} loop", r.kind);
        panels.push(
            Panel::new(
                format!("{out} per road displacement"),
                Axis::log("frequency (Hz)"),
                Axis::log(format!("|H| ({})", unit_per_road(unit))),
                vec![
                    Series::line("passive", PASSIVE, pts(false, true)),
                    Series::line(own.clone(), SEMI_ACTIVE, pts(true, true)).styled(Style::Dashed),
                ],
            )
            .legend(Legend::LowerLeft),
        );
        panels.push(Panel::new(
            format!("{out} per road displacement: phase (unwrapped)"),
            Axis::log("frequency (Hz)"),
            Axis::linear("phase (deg)"),
            vec![
                Series::line("passive", PASSIVE, pts(false, false)),
                Series::line(own, SEMI_ACTIVE, pts(true, false)).styled(Style::Dashed),
            ],
        ));
    }
    Figure::panels(
        "loop_bode",
        format!(
            "The scenario's own {} loop, sampled at {} ms: {name}",
            r.kind,
            r.period_s * 1e3
        ),
        2,
        panels,
    )
}

fn response_panels(t: &TimeResponse, kind: &str, what: &str, outputs: &[usize]) -> Vec<Panel> {
    outputs
        .iter()
        .map(|&k| {
            let (_, name, unit) = RESPONSE_OUTPUTS[k];
            let series = |v: &[f64]| t.time_s.iter().copied().zip(v.iter().copied()).collect();
            Panel::new(
                format!("{name}, {what}"),
                Axis::linear("time (s)"),
                Axis::linear(format!("{name} ({unit})")),
                vec![
                    Series::line("passive", PASSIVE, series(&t.passive[k])),
                    Series::line(format!("{kind} loop"), SEMI_ACTIVE, series(&t.closed[k]))
                        .styled(Style::Dashed),
                ],
            )
        })
        .collect()
}

fn step_figure(r: &LoopReport, name: &str) -> Figure {
    let mut panels = response_panels(&r.step, r.kind, "road step 1 m", &[0, 1, 2, 3]);
    panels.extend(response_panels(
        &r.impulse,
        r.kind,
        "impulse 1 N*s on the body",
        &[0, 1],
    ));
    Figure::panels(
        "loop_step",
        format!("Step and impulse responses of the {} loop: {name}", r.kind),
        2,
        panels,
    )
}

/// Writes the files of the scenario's loop into `dir`.
pub fn write(dir: &Path, own: &OwnLoop, name: &str) -> Result<()> {
    output::write_json(&dir.join("own_loop.json"), own)?;
    let OwnLoop::Linear(r) = own else {
        return Ok(());
    };
    output::write_text(&dir.join("loop_step.csv"), &step_csv(r))?;
    output::write_text(&dir.join("loop_frequency_response.csv"), &frequency_csv(r))?;
    bode_figure(r, name).save(dir).context("figure loop_bode")?;
    step_figure(r, name).save(dir).context("figure loop_step")?;
    Ok(())
}

/// What `magdamp linear` prints about the scenario's loop.
pub fn summary(own: &OwnLoop) -> Vec<String> {
    let r = match own {
        OwnLoop::NotLinear { kind, reason } => {
            return vec![format!(
                "scenario's own loop ({kind}): not analysed, it has no linear form: {reason}"
            )]
        }
        OwnLoop::Linear(r) => r,
    };
    let mut v = Vec::new();
    match &r.law {
        None => v.push("scenario's own loop: passive (open), the plant itself".to_string()),
        Some(law) => v.push(format!(
            "scenario's own loop ({}, sampled every {} ms): {law}",
            r.kind,
            r.period_s * 1e3
        )),
    }
    let modes: Vec<String> = r
        .poles
        .iter()
        .filter(|p| p.s_im.is_some_and(|im| im >= 0.0) && p.z_abs > 1e-9)
        .filter(|p| p.natural_frequency_hz.is_some_and(|f| f < r.nyquist_hz))
        .map(|p| {
            format!(
                "{:.3} Hz ζ {:.3}",
                p.natural_frequency_hz.unwrap_or(f64::NAN),
                p.damping_ratio.unwrap_or(f64::NAN)
            )
        })
        .collect();
    v.push(format!(
        "  closed loop {}: {}",
        if r.stable { "stable" } else { "UNSTABLE" },
        modes.join(", ")
    ));
    if let Some(m) = &r.margins {
        let gm = match m.gain_margin {
            Some(g) => format!(
                "gain margin {:.2} dB ({:.3}x) at {:.3} Hz",
                20.0 * g.margin.log10(),
                g.margin,
                g.frequency_hz
            ),
            None => "gain margin infinite (no phase crossover)".into(),
        };
        let pm = match m.phase_margin {
            Some(p) => format!(
                "phase margin {:.1} deg at {:.3} Hz",
                p.margin, p.frequency_hz
            ),
            None => "phase margin infinite (|L| never reaches 1)".into(),
        };
        v.push(format!(
            "  {gm}; {pm}; stability margin min|1+L| {:.3} at {:.3} Hz",
            m.stability_margin.margin, m.stability_margin.frequency_hz
        ));
    }
    if let Some(rms) = &r.stationary_rms {
        match &rms.closed {
            Some(c) => {
                let red = |p: f64, s: f64| reduction_percent(p, s).unwrap_or(f64::NAN);
                let p = &rms.passive;
                v.push(format!(
                    "  stationary RMS, {} loop vs passive: body acceleration {:.4} vs {:.4} m/s^2 (reduction {:.1} %), deflection {:.3} vs {:.3} mm ({:.1} %), tyre load {:.1} vs {:.1} N ({:.1} %), body displacement {:.3} vs {:.3} mm ({:.1} %)",
                    r.kind,
                    c.body_acc_m_s2,
                    p.body_acc_m_s2,
                    red(p.body_acc_m_s2, c.body_acc_m_s2),
                    c.deflection_m * 1e3,
                    p.deflection_m * 1e3,
                    red(p.deflection_m, c.deflection_m),
                    c.tire_force_n,
                    p.tire_force_n,
                    red(p.tire_force_n, c.tire_force_n),
                    c.body_disp_m * 1e3,
                    p.body_disp_m * 1e3,
                    red(p.body_disp_m, c.body_disp_m),
                ));
                if let Some(share) = rms.share_beyond_limit {
                    let line = format!(
                        "  command RMS {:.4} {} against a limit of {:.4} {}: the linear loop would ask beyond it at {:.1} % of the ticks",
                        c.command, r.command_unit, rms.command_limit, r.command_unit, 100.0 * share
                    );
                    v.push(if share > 0.01 {
                        format!("{line}; the run saturates there, so its RMS will differ from this linear answer")
                    } else {
                        line
                    });
                }
            }
            None => v.push(format!(
                "  stationary RMS: none, the {} loop is unstable",
                r.kind
            )),
        }
    }
    v
}
