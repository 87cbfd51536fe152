//! Figures of a design study: the Pareto front among every evaluated candidate, and the chosen
//! design against its passive twin over time and as power spectral densities.

use crate::plot::{
    Axis, Figure, Legend, Panel, Series, Style, PALETTE, PASSIVE, REFERENCE, SEMI_ACTIVE,
};
use magdamp_core::analysis::{welch, MeanCi};
use magdamp_core::{simulate, Row, TimeSeries};
use magdamp_study::design::{self, Candidate, DesignResult, DesignSpec};

/// Why a figure could not be made.
#[derive(Debug, thiserror::Error)]
pub enum DesignFigureError {
    /// The chosen design's run failed.
    #[error("{context}: {source}")]
    Run {
        /// Which run.
        context: String,
        /// The model's error.
        #[source]
        source: magdamp_core::ModelError,
    },
    /// The design does not resolve to a scenario.
    #[error("design: {0}")]
    Design(String),
}

/// The Pareto front: objective 1 against objective 2 (or against the candidate number when the
/// study has one objective); feasible candidates, the front, the chosen design and the targets.
pub fn pareto_figure(spec: &DesignSpec, result: &DesignResult) -> Figure {
    let two = spec.objectives.len() >= 2;
    let xy = |c: &Candidate| {
        if two {
            (c.objectives[0], c.objectives[1])
        } else {
            (c.index as f64, c.objectives[0])
        }
    };
    let all_feasible: Vec<(f64, f64)> = result
        .candidates
        .iter()
        .filter(|c| c.feasible())
        .map(xy)
        .collect();
    let feasible = all_feasible.clone();
    // The axes span the feasible candidates, the targets and zero; infeasible outliers beyond
    // them (a run that shakes the body far more than passive) would hide the front.
    let mut xs: Vec<f64> = feasible.iter().map(|p| p.0).chain([0.0]).collect();
    let mut ys: Vec<f64> = feasible.iter().map(|p| p.1).chain([0.0]).collect();
    if two {
        for (m, t) in &spec.targets {
            match spec.objectives.iter().position(|o| o == m) {
                Some(0) => xs.push(*t),
                Some(1) => ys.push(*t),
                _ => {}
            }
        }
    } else {
        xs.push(result.candidates.len() as f64);
    }
    let pad = |(lo, hi): (f64, f64)| {
        let d = (hi - lo).max(1e-9) * 0.08;
        (lo - d, hi + d)
    };
    // The lower ends start at the feasible candidates' lower quartile: a few candidates that
    // shake the body far more than passive would squeeze the front into a corner.
    let quartile = |v: &[f64]| {
        let mut v: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        v.get(v.len() / 4).copied().unwrap_or(0.0)
    };
    let (qx, qy) = (quartile(&xs), quartile(&ys));
    let (x0, x1) = pad(minmax(xs.into_iter().filter(|x| *x >= qx || !two)));
    let (y0, y1) = pad(minmax(ys.into_iter().filter(|y| *y >= qy)));
    let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
    let infeasible: Vec<(f64, f64)> = result
        .candidates
        .iter()
        .filter(|c| !c.feasible() && c.outcome.rejected.is_none())
        .map(xy)
        .filter(inside)
        .collect();
    let mut front: Vec<(f64, f64)> = result
        .pareto
        .iter()
        .map(|&i| xy(&result.candidates[i]))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut series = vec![
        Series::line(
            format!("infeasible ({})", infeasible.len()),
            PALETTE[4 % PALETTE.len()],
            infeasible,
        )
        .styled(Style::Points),
        Series::line(format!("feasible ({})", feasible.len()), PASSIVE, feasible)
            .styled(Style::Points),
        Series::line(
            format!("Pareto front ({})", front.len()),
            SEMI_ACTIVE,
            front,
        ),
    ];
    if let Some(b) = result.best {
        series.push(
            Series::line(
                format!("chosen design {b}"),
                REFERENCE,
                vec![xy(&result.candidates[b])],
            )
            .styled(Style::Points),
        );
    }
    series.retain(|s| !s.points.is_empty());
    let label = |j: usize| format!("{} reduction (%)", spec.objectives[j].describe());
    let (xl, yl) = if two {
        (label(0), label(1))
    } else {
        ("candidate".to_string(), label(0))
    };
    if two {
        for (m, t) in &spec.targets {
            let j = spec.objectives.iter().position(|o| o == m).unwrap_or(0);
            if j > 1 {
                continue;
            }
            let (lo, hi) = if j == 0 { (y0, y1) } else { (x0, x1) };
            let pts = if j == 0 {
                vec![(*t, lo), (*t, hi)]
            } else {
                vec![(lo, *t), (hi, *t)]
            };
            series.push(
                Series::line(format!("target {}: {t} %", m.key()), PALETTE[1], pts)
                    .styled(Style::Dashed),
            );
        }
    }
    Figure::panels(
        "design_pareto",
        format!(
            "{}: {} candidates, reductions against the passive twin ({} over roads)",
            spec.name,
            result.candidates.len(),
            match spec.aggregate {
                design::Aggregate::Worst => "worst",
                design::Aggregate::Mean => "mean",
            }
        ),
        1,
        vec![Panel::new(
            "Pareto front (the better three quarters of the candidates shown)",
            Axis::linear(xl).range(x0, x1),
            Axis::linear(yl).range(y0, y1),
            series,
        )
        .legend(Legend::LowerLeft)],
    )
}

fn minmax(v: impl Iterator<Item = f64>) -> (f64, f64) {
    v.filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
}

/// The chosen design against its passive twin on road `road` and its first seed: body
/// displacement and acceleration over time, and their Welch PSDs.
pub fn best_figures(
    spec: &DesignSpec,
    c: &Candidate,
    road: usize,
) -> Result<Vec<Figure>, DesignFigureError> {
    let scenarios = design::scenarios(spec, &c.values).map_err(DesignFigureError::Design)?;
    let sc = &scenarios[road];
    let run = |s: &magdamp_core::Scenario, what: &str| -> Result<Vec<Row>, DesignFigureError> {
        let mut ts = TimeSeries::default();
        simulate(s, &mut ts).map_err(|source| DesignFigureError::Run {
            context: format!(
                "design {} on road {}, {what}",
                c.index, spec.roads[road].name
            ),
            source,
        })?;
        Ok(ts.rows)
    };
    let (p, q) = (run(&sc.passive(), "passive")?, run(sc, "controlled")?);
    let col = |rows: &[Row], f: fn(&Row) -> f64, scale: f64| -> Vec<(f64, f64)> {
        rows.iter().map(|r| (r.t_s, f(r) * scale)).collect()
    };
    let time_panel = |title: &str, y: &str, f: fn(&Row) -> f64, scale: f64| {
        Panel::new(
            title,
            Axis::linear("time (s)"),
            Axis::linear(y),
            vec![
                Series::line("passive", PASSIVE, col(&p, f, scale)),
                Series::line(
                    format!("design {}", c.index),
                    SEMI_ACTIVE,
                    col(&q, f, scale),
                ),
            ],
        )
        .legend(Legend::UpperRight)
    };
    let road_name = &spec.roads[road].name;
    let time = Figure::panels(
        "design_best_time",
        format!(
            "Chosen design {} against passive on road {road_name} (seed {})",
            c.index, sc.simulation.seed
        ),
        1,
        vec![
            time_panel(
                "body displacement",
                "body displacement (mm)",
                |r| r.body_disp_m,
                1e3,
            ),
            time_panel(
                "body acceleration",
                "body acceleration (m/s²)",
                |r| r.body_acc_m_s2,
                1.0,
            ),
        ],
    );
    let fs = 1.0 / sc.simulation.output_step;
    let psd = |rows: &[Row], f: fn(&Row) -> f64| -> Vec<(f64, f64)> {
        let x: Vec<f64> = rows.iter().map(f).collect();
        let seg = (x.len() / 4).next_power_of_two().min(4096).min(x.len());
        let seg = if seg > x.len() / 2 { seg / 2 } else { seg }.max(2);
        welch(&x, fs, seg)
            .map(|p| {
                p.frequencies
                    .into_iter()
                    .zip(p.density)
                    .filter(|(f, d)| *f > 0.0 && *f <= 50.0 && *d > 0.0)
                    .collect()
            })
            .unwrap_or_default()
    };
    let psd_panel = |title: &str, y: &str, f: fn(&Row) -> f64| {
        Panel::new(
            title,
            Axis::log("frequency (Hz)"),
            Axis::log(y),
            vec![
                Series::line("passive", PASSIVE, psd(&p, f)),
                Series::line(format!("design {}", c.index), SEMI_ACTIVE, psd(&q, f)),
            ],
        )
        .legend(Legend::LowerLeft)
    };
    let spectra = Figure::panels(
        "design_best_psd",
        format!(
            "Chosen design {} against passive on road {road_name}: Welch PSDs",
            c.index
        ),
        2,
        vec![
            psd_panel("body displacement", "PSD (m²/Hz)", |r| r.body_disp_m),
            psd_panel("body acceleration", "PSD ((m/s²)²/Hz)", |r| {
                r.body_acc_m_s2
            }),
        ],
    );
    Ok(vec![time, spectra])
}

/// The chosen design's coil and magnet circuit as an axial cross-section to scale (mm, both axes
/// alike): the iron core, the bobbin tube, the winding window and the copper it holds, the air
/// gap and the permanent magnet, with the winding's numbers. `None` when the study's candidates
/// have no winding (a coil given by turns and resistance has no geometry to draw) or the
/// candidate's winding does not resolve.
pub fn coil_figure(spec: &DesignSpec, c: &Candidate) -> Option<Figure> {
    let w = design::winding_of(spec, &c.values)?;
    let props = &w.coil;
    let window = props.design.window;
    let m = &w.magnet;
    let mm = 1e3;
    let r_core = (m.core_area / std::f64::consts::PI).sqrt() * mm;
    let (r_in, r_out) = (
        0.5 * window.inner_diameter * mm,
        0.5 * window.outer_diameter * mm,
    );
    let r_cu = 0.5 * props.winding_diameter * mm;
    let length = window.length * mm;
    let gap = m.static_gap * mm;
    let r_pm = (m.pole_area / std::f64::consts::PI).sqrt() * mm;
    let t_pm = m.thickness * mm;
    // A closed outline of the rectangle [x0, x1] × [y0, y1], mirrored about the axis.
    let rect = |x0: f64, x1: f64, y0: f64, y1: f64| -> Vec<(f64, f64)> {
        let mut v = vec![(x0, y0), (x1, y0), (x1, y1), (x0, y1), (x0, y0)];
        v.push((f64::NAN, f64::NAN));
        v.extend([(-x0, y0), (-x1, y0), (-x1, y1), (-x0, y1), (-x0, y0)]);
        v
    };
    let core = vec![
        (-r_core, 0.0),
        (r_core, 0.0),
        (r_core, length),
        (-r_core, length),
        (-r_core, 0.0),
    ];
    let pm = vec![
        (-r_pm, -gap - t_pm),
        (r_pm, -gap - t_pm),
        (r_pm, -gap),
        (-r_pm, -gap),
        (-r_pm, -gap - t_pm),
    ];
    let mut series = vec![
        Series::line("iron core", PASSIVE, core).width(2),
        Series::line(
            "winding window (bobbin)",
            PASSIVE,
            rect(r_in, r_out, 0.0, length),
        )
        .styled(Style::Dashed),
        Series::line("copper winding", SEMI_ACTIVE, rect(r_in, r_cu, 0.0, length)).width(2),
        Series::line(magnet_label(spec, c, t_pm), REFERENCE, pm).width(2),
    ];
    if r_in > r_core {
        series.push(
            Series::line("bobbin tube", PALETTE[2], rect(r_core, r_in, 0.0, length))
                .styled(Style::Dotted),
        );
    }
    // The air gap: a dimension line on the axis between the magnet's face and the core's.
    series.push(
        Series::line(
            format!("air gap {:.2} mm", gap),
            PALETTE[1],
            vec![(0.0, -gap), (0.0, 0.0)],
        )
        .width(3),
    );
    let half = r_out.max(r_pm) * 1.1;
    let (y0, y1) = (-gap - t_pm - 0.1 * length, length * 1.1);
    // Both axes in mm at one scale: the panel's plotting area is about 3.3 times as wide as it is
    // tall, so the x range is widened to match (the legend and numbers go in the room beside).
    let x_span = (3.3 * (y1 - y0)).max(2.0 * half);
    let x1 = -half + x_span;
    let temp = c.value(design::Limit::TemperatureRise);
    let panel = Panel::new(
        "Axial cross-section, to scale",
        Axis::linear("radial position (mm)").range(-half, x1),
        Axis::linear("axial position (mm)").range(y0, y1),
        series,
    )
    .legend(Legend::UpperRight)
    .note(format!(
        "{:.0} turns of {}, {} layers",
        props.turns,
        props.design.wire.describe(),
        props.layers
    ))
    .note(format!(
        "R = {:.2} Ω, L = {:.4} H (at the static gap)",
        w.resistance, props.inductance
    ))
    .note(format!(
        "window Φ{:.1}/Φ{:.1} × {:.1} mm; copper {:.3} kg",
        2.0 * r_in,
        2.0 * r_out,
        length,
        props.copper_mass
    ))
    .note(format!(
        "mean coil loss {:.2} W, rise {} (R_th {:.2} K/W)",
        c.value(design::Limit::MeanCoilPower),
        if temp.is_finite() {
            format!("{temp:.1} K")
        } else {
            "—".into()
        },
        w.thermal_resistance
    ));
    Some(Figure::panels(
        "design_best_coil",
        format!(
            "Design {} of {}: coil and magnet circuit",
            c.index, spec.name
        ),
        1,
        vec![panel],
    ))
}

/// The permanent magnet's legend entry: its grade when the study varies it, and its thickness.
fn magnet_label(spec: &DesignSpec, c: &Candidate, thickness_mm: f64) -> String {
    let grade = spec
        .variables
        .iter()
        .zip(&c.values)
        .find(|(v, _)| v.key == "magnet.grade")
        .map(|(_, x)| format!("{}, ", design::spec::value_text(x)))
        .unwrap_or_default();
    format!("permanent magnet ({grade}{thickness_mm:.1} mm thick)")
}

/// One error-bar series per road of `scan`: at each level of `results` the mean and 95 % CI
/// that `stat(level, road)` gives (a level without one is left out), the roads side by side.
fn road_series(
    scan: &design::scan::ScanSpec,
    results: &[design::scan::LevelResult],
    mut stat: impl FnMut(&design::scan::LevelResult, usize) -> Option<MeanCi>,
) -> Vec<Series> {
    let roads = scan.study.roads.len().max(1);
    let offset = |r: usize| 0.24 * (r as f64 - (roads as f64 - 1.0) / 2.0) / roads as f64 * 2.0;
    let mut series = Vec::new();
    for (r, road) in scan.study.roads.iter().enumerate() {
        let (mut points, mut bars) = (Vec::new(), Vec::new());
        for res in results {
            let Some(s) = stat(res, r) else { continue };
            points.push((res.level as f64 + offset(r), s.mean));
            bars.push((s.ci95_low, s.ci95_high));
        }
        series.push(Series::error_bars(
            format!("road {}", road.name),
            PALETTE[r % PALETTE.len()],
            points,
            bars,
        ));
    }
    series
}

/// A scan's answer as a figure: for each objective, every level's chosen design on the fresh
/// seeds (mean and 95 % CI, one marker per road) against the level, with the target; and the
/// mean coil loss it used on each road, with the level's mean-power limit.
pub fn scan_figure(scan: &design::scan::ScanSpec, results: &[design::scan::LevelResult]) -> Figure {
    let labels: Vec<String> = scan.levels.iter().map(|l| l.label.clone()).collect();
    let x_label = format!("level: {}", scan.keys[0].name);
    let mut seeds = 0;
    let mut panels = Vec::new();
    for m in &scan.study.objectives {
        let mut series = road_series(scan, results, |res, r| {
            let v = res.verification.as_ref()?;
            let s = v.reduction(r, m.key())?;
            seeds = v.seeds.len();
            Some(*s)
        });
        if let Some((_, t)) = scan.study.targets.iter().find(|(k, _)| k == m) {
            series.push(Series::dashed(
                format!("target {t} %"),
                REFERENCE,
                vec![(-0.5, *t), (labels.len() as f64 - 0.5, *t)],
            ));
        }
        panels.push(
            Panel::new(
                format!("{} reduction", m.describe()),
                Axis::categories(x_label.clone(), labels.clone()),
                Axis::linear("reduction against the passive twin (%)"),
                series,
            )
            .legend(Legend::Auto),
        );
    }
    let mut series = road_series(scan, results, |res, r| {
        res.verification
            .as_ref()
            .and_then(|v| v.roads.get(r))
            .map(|x| x.mean_coil_power_w)
    });
    let limit: Vec<(f64, f64)> = scan
        .levels
        .iter()
        .enumerate()
        .filter_map(|(k, l)| {
            l.spec
                .constraints
                .max_mean_coil_power
                .map(|p| (k as f64, p))
        })
        .collect();
    if !limit.is_empty() {
        series.push(
            Series::line("the level's mean coil power limit", PASSIVE, limit).styled(Style::Dashed),
        );
    }
    panels.push(
        Panel::new(
            "mean coil loss used",
            Axis::categories(x_label, labels),
            Axis::linear("mean coil loss (W)"),
            series,
        )
        .legend(Legend::Auto),
    );
    Figure::panels(
        "scan_reduction",
        format!("The chosen design of each level on {seeds} fresh road seeds (mean and 95 % CI)"),
        panels.len().min(3),
        panels,
    )
}
