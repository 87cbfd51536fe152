//! The paper's open question: the design `magdamp design scenarios/paper_targets.toml` chose
//! inside 24 V / 8 W, the designs the scans `scenarios/paper_targets_power.toml` (coil power) and
//! `scenarios/paper_targets_envelope.toml` (supply, damper, stroke, power) chose at their most
//! generous levels, and the ideal force actuator `scenarios/paper_targets_force.toml` found to be
//! the weakest that reaches the targets, re-verified here on fresh road seeds against their
//! passive twins on both roads.
//!
//! The searches are not rerun (they take minutes); the chosen designs are stored as
//! `scenarios/paper_targets_*design.toml` (paper road) and `…_iso_c.toml` (ISO 8608 class C), the
//! scenario files `magdamp design` exported, and every number below is measured by this report.

use super::{Cell, Context, ReportError, Study, Table};
use crate::plot::{Axis, Figure, Legend, Panel, Series, PALETTE, TARGET};
use magdamp_study::compare::compare_over_seeds;
use magdamp_study::{ensemble, Metric};
use std::path::Path;

/// A design stored from a study: which study chose it, and its scenario file on each road.
struct Stored {
    /// The study file that chose it.
    study: &'static str,
    /// What it is, for the figure's legend and the table.
    what: &'static str,
    /// How the study chose it, for the findings.
    why: &'static str,
    /// (road name, scenario TOML) on each of the study's roads.
    roads: [(&'static str, &'static str); 2],
}

/// The stored designs, from the paper's limits to the ideal actuator that reaches the targets.
const DESIGNS: [Stored; 4] = [
    Stored {
        study: "scenarios/paper_targets.toml",
        what: "8 W design",
        why: "searched the damper hardware (coil turns and resistance, static gap, magnet core \
              and pole areas and thickness, spring, damper) and the controller (kind and gains) \
              inside 24 V, 8 W mean and peak coil power, the driver's 10 A, a 60 K winding rise, \
              a 20 % static stability margin, 25 mm stroke and tyre contact",
        roads: [
            (
                "paper",
                include_str!("../../../../scenarios/paper_targets_design.toml"),
            ),
            (
                "iso_c",
                include_str!("../../../../scenarios/paper_targets_design_iso_c.toml"),
            ),
        ],
    },
    Stored {
        study: "scenarios/paper_targets_power.toml",
        what: "32 W power-scan design",
        why: "scanned a coil you can wind (a winding window, a standard wire, a magnet grade) \
              over coil power ratings of 8, 16 and 32 W at 24 V, the cooling scaled with the \
              power so that the winding stays inside 60 K; no level reached the targets, and \
              this is the design it chose at 32 W",
        roads: [
            (
                "paper",
                include_str!("../../../../scenarios/paper_targets_power_design.toml"),
            ),
            (
                "iso_c",
                include_str!("../../../../scenarios/paper_targets_power_design_iso_c.toml"),
            ),
        ],
    },
    Stored {
        study: "scenarios/paper_targets_envelope.toml",
        what: "envelope-scan design",
        why: "widened, level by level, the limits the wound designs hit: a 36 V supply, a \
              damper down to 0.3 N/(mm/s), 40 mm of stroke, 32 W, a 48 V supply; no level \
              reached the targets, and every level from the second on chose this 36 V, 8 W \
              design as its best on the selection seeds",
        roads: [
            (
                "paper",
                include_str!("../../../../scenarios/paper_targets_envelope_design.toml"),
            ),
            (
                "iso_c",
                include_str!("../../../../scenarios/paper_targets_envelope_design_iso_c.toml"),
            ),
        ],
    },
    Stored {
        study: "scenarios/paper_targets_force.toml",
        what: FORCE_WHAT,
        why: FORCE_WHY,
        roads: [
            (
                "paper",
                include_str!("../../../../scenarios/paper_targets_force_design.toml"),
            ),
            (
                "iso_c",
                include_str!("../../../../scenarios/paper_targets_force_design_iso_c.toml"),
            ),
        ],
    },
];

/// The ideal force actuator stored: the weakest level of `scenarios/paper_targets_force.toml`
/// whose design clears both targets on the scan's fresh seeds.
const FORCE_WHAT: &str = "ideal 50 N actuator";
const FORCE_WHY: &str = "replaced the electromagnet by an ideal force actuator (the commanded \
    force, clamped to ±driver.max_force, acts at once: no magnet, no coil, no power limit) and \
    scanned its limit over 25, 50, 75, 100, 150 and 200 N; from 50 N on, the chosen designs clear \
    both targets on both roads with the whole interval on the scan's fresh seeds, but in the worst \
    of those runs their deflection peaks just past the 25 mm stroke (26.7 mm at 50 N, 25.4 mm from \
    75 N on), so by the scan's rule no level reaches the targets; at 25 N the ISO C displacement \
    target is missed. This is the design it chose at 50 N";

/// First fresh seed: the search ran on seeds 1 and 2.
const FIRST_SEED: u64 = 1001;

pub(crate) fn design_targets(ctx: &Context) -> Result<Study, ReportError> {
    let seeds = ensemble::consecutive(FIRST_SEED, ctx.settings.seeds);
    let targets = [(Metric::BodyDispRms, 20.0), (Metric::BodyAccRms, 10.0)];
    let mut rows = Vec::new();
    let mut series: [Vec<Series>; 2] = [Vec::new(), Vec::new()];
    let mut sentences = Vec::new();
    let mut headline = Vec::new();
    let mut names = Vec::new();
    for (d, stored) in DESIGNS.iter().enumerate() {
        let mut lines = Vec::new();
        let mut vs_paper_lines = Vec::new();
        let mut reached = true;
        let mut design_name = String::new();
        for (k, (road, text)) in stored.roads.iter().enumerate() {
            let sc = magdamp_scenario::from_toml_str(text, road, Path::new("."))?;
            design_name = sc.name.clone();
            let c =
                compare_over_seeds(&sc, &seeds, &|| ctx.progress.inc(1)).map_err(|e| match e {
                    magdamp_study::StudyError::Run { context, source } => ReportError::Model {
                        context: format!(
                            "design targets, {}, road {road}, {context}",
                            stored.study
                        ),
                        source,
                    },
                    other => ReportError::Settings(magdamp_study::chain(&other)),
                })?;
            // The same design against the paper's own passive car (its damper, spring and
            // magnet, coil off) on the same road and seeds: the twin above shares the design's
            // hardware.
            let paper_passive = magdamp_core::Scenario {
                quarter_car: ctx.paper.quarter_car.clone(),
                controller: magdamp_core::ControllerSpec::Passive,
                ..sc.clone()
            };
            let reference = ensemble::run(&paper_passive, &seeds, |_| (), &|| ctx.progress.inc(1))
                .map_err(|e| ReportError::Settings(magdamp_study::chain(&e)))?;
            // The passive twin's coil loss is 0, so there is no reduction of it: average the
            // controlled runs' loss directly.
            let power = c
                .comparisons
                .iter()
                .map(|x| x.controlled.power_w.mean_coil_loss)
                .sum::<f64>()
                / c.comparisons.len().max(1) as f64;
            let mut points = Vec::new();
            let mut bars = Vec::new();
            for (j, (m, target)) in targets.iter().enumerate() {
                let s = c
                    .get(*m)
                    .ok_or_else(|| {
                        ReportError::Settings(format!("design targets: {} missing", m.key()))
                    })?
                    .reduction_stats;
                reached &= s.ci95_low >= *target;
                let row = |against: String, r: &magdamp_core::analysis::MeanCi| {
                    vec![
                        Cell::Text(stored.what.into()),
                        Cell::Text(against),
                        Cell::Text(m.describe().into()),
                        Cell::Num(r.mean, 2),
                        Cell::Num(r.ci95_low, 2),
                        Cell::Num(r.ci95_high, 2),
                        Cell::Num(*target, 0),
                        Cell::Num(power, 3),
                    ]
                };
                rows.push(row((*road).into(), &s));
                let vs_paper: Vec<f64> = reference
                    .iter()
                    .zip(&c.comparisons)
                    .filter_map(|((p, ()), cmp)| {
                        magdamp_core::metrics::reduction_percent(m.of(p)?, m.of(&cmp.controlled)?)
                    })
                    .collect();
                let vp = magdamp_core::analysis::mean_ci95(&vs_paper).ok_or_else(|| {
                    ReportError::Settings(
                        "design targets: reduction against the paper's car undefined".into(),
                    )
                })?;
                rows.push(row(format!("{road}, against the paper's passive car"), &vp));
                vs_paper_lines.push(format!(
                    "{road}: {} {:.2} % ({:.2} … {:.2} %)",
                    m.describe(),
                    vp.mean,
                    vp.ci95_low,
                    vp.ci95_high
                ));
                let slot = d as f64 - (DESIGNS.len() - 1) as f64 / 2.0;
                points.push((j as f64 + 0.18 * slot, s.mean));
                bars.push((s.ci95_low, s.ci95_high));
                lines.push(format!(
                    "{road}: {} {:.2} % (95 % CI {:.2} … {:.2} %)",
                    m.describe(),
                    s.mean,
                    s.ci95_low,
                    s.ci95_high
                ));
            }
            series[k].push(Series::error_bars(
                if power == 0.0 {
                    format!("{} (no coil)", stored.what)
                } else {
                    format!("{} (mean coil loss {power:.2} W)", stored.what)
                },
                PALETTE[d % PALETTE.len()],
                points,
                bars,
            ));
        }
        sentences.push(format!(
            "`magdamp design {}` {}. Its design (`{design_name}`), rerun here on fresh seeds: \
             {}. The targets (20 % and 10 % on both roads, with the whole 95 % interval above \
             them) are {} by it. Against the paper's passive car (its 10 N/(mm/s) damper) the \
             same runs give: {}.",
            stored.study,
            stored.why,
            lines.join("; "),
            if reached { "reached" } else { "not reached" },
            vs_paper_lines.join("; ")
        ));
        headline.push(format!("{}: {}", stored.what, lines.join("; ")));
        names.push(format!("`{design_name}` ({})", stored.study));
    }
    let panels = series
        .into_iter()
        .zip(["the paper's road", "ISO 8608 class C at 10 m/s"])
        .map(|(mut series, title)| {
            series.push(
                Series::line(
                    "targets: 20 % and 10 %",
                    TARGET,
                    vec![(-0.4, 20.0), (0.4, 20.0)],
                )
                .styled(crate::plot::Style::Dashed),
            );
            series.push(
                Series::line("", TARGET, vec![(0.6, 10.0), (1.4, 10.0)])
                    .styled(crate::plot::Style::Dashed),
            );
            Panel::new(
                title,
                Axis::categories(
                    "objective",
                    ["body displacement RMS", "body acceleration RMS"],
                )
                .range(-0.5, 1.5),
                Axis::linear("reduction against passive (%), mean and 95 % CI"),
                series,
            )
            .legend(Legend::Outside)
        })
        .collect();
    let figure = Figure::panels(
        "fig_design_targets",
        format!(
            "The designed dampers against their passive twins over {} fresh road seeds",
            seeds.len()
        ),
        1,
        panels,
    );
    Ok(Study {
        id: "design_targets",
        // The Conclusions' hook: this study's headline joins them when it is written.
        conclusion: None,
        title: "What damper would reach the paper's targets".into(),
        answers:
            "the paper's open question: 20 % displacement and 10 % acceleration inside 24 V / 8 W"
                .into(),
        figures: vec![figure],
        tables: vec![Table {
            id: "table_design_targets".into(),
            caption: format!(
                "The designs chosen by {}, on fresh seeds {FIRST_SEED}…{}: reduction against the \
                 passive twin of the same hardware (and, second rows, against the paper's passive \
                 car), mean and 95 % CI (Student's t), the paper's target, and the mean coil loss \
                 (0 for the ideal force actuator, which has no coil)",
                DESIGNS
                    .iter()
                    .map(|d| format!("`magdamp design {}` ({})", d.study, d.what))
                    .collect::<Vec<_>>()
                    .join(", "),
                FIRST_SEED + seeds.len() as u64 - 1
            ),
            header: vec![
                "design".into(),
                "road".into(),
                "metric".into(),
                "reduction mean (%)".into(),
                "CI95 low (%)".into(),
                "CI95 high (%)".into(),
                "target (%)".into(),
                "mean coil loss (W)".into(),
            ],
            rows,
        }],
        findings: format!(
            "Each study searched the hardware and the controller (kind and gains) on the paper's \
             road and on ISO 8608 class C, with the same stroke, tyre-contact and static \
             stability limits and the targets 20 % and 10 %. {} The reductions are against the \
             passive twin of the same hardware (the design's own damper and spring with the \
             actuator off). See docs/design.md for the searches, the scans and the envelopes.",
            sentences.join(" ")
        ),
        parameters: format!(
            "the stored designs {} (scenarios/paper_targets_*design*.toml), their own run length, \
             road seeds {FIRST_SEED}…{} (neither the searches' seeds 1–2 nor the scans' selection \
             seeds 501–520).",
            names.join(", "),
            FIRST_SEED + seeds.len() as u64 - 1
        ),
        headline: headline.join(" | "),
    })
}
