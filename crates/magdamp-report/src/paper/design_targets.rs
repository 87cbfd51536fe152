//! The paper's open question: the design `magdamp design scenarios/paper_targets.toml` chose,
//! re-verified here on fresh road seeds against its passive twin on both of the study's roads.
//!
//! The search itself is not rerun (it takes minutes); the chosen design is stored as
//! `scenarios/paper_targets_design.toml` (paper road) and `…_iso_c.toml` (ISO 8608 class C), the
//! scenario files `magdamp design` exported, and every number below is measured by this report.

use super::{Cell, Context, ReportError, Study, Table};
use crate::plot::{Axis, Figure, Legend, Panel, Series, PALETTE, REFERENCE};
use magdamp_study::compare::compare_over_seeds;
use magdamp_study::{ensemble, Metric};
use std::path::Path;

/// The stored design on each road: (road name, scenario TOML).
const DESIGNS: [(&str, &str); 2] = [
    (
        "paper",
        include_str!("../../../../scenarios/paper_targets_design.toml"),
    ),
    (
        "iso_c",
        include_str!("../../../../scenarios/paper_targets_design_iso_c.toml"),
    ),
];

/// First fresh seed: the search ran on seeds 1 and 2.
const FIRST_SEED: u64 = 1001;

pub(crate) fn design_targets(ctx: &Context) -> Result<Study, ReportError> {
    let seeds = ensemble::consecutive(FIRST_SEED, ctx.settings.seeds);
    let targets = [(Metric::BodyDispRms, 20.0), (Metric::BodyAccRms, 10.0)];
    let mut rows = Vec::new();
    let mut series = Vec::new();
    let mut lines = Vec::new();
    let mut reached = true;
    let mut vs_paper_lines = Vec::new();
    let mut design_name = String::new();
    for (k, (road, text)) in DESIGNS.iter().enumerate() {
        let sc = magdamp_scenario::from_toml_str(text, road, Path::new("."))?;
        design_name = sc.name.clone();
        let c = compare_over_seeds(&sc, &seeds, &|| ctx.progress.inc(1)).map_err(|e| match e {
            magdamp_study::StudyError::Run { context, source } => ReportError::Model {
                context: format!("design targets, road {road}, {context}"),
                source,
            },
            other => ReportError::Settings(magdamp_study::chain(&other)),
        })?;
        // The same design against the paper's own passive car (its damper, spring and magnet,
        // coil off) on the same road and seeds: the twin above shares the design's hardware.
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
            rows.push(vec![
                Cell::Text((*road).into()),
                Cell::Text(m.describe().into()),
                Cell::Num(s.mean, 2),
                Cell::Num(s.ci95_low, 2),
                Cell::Num(s.ci95_high, 2),
                Cell::Num(*target, 0),
                Cell::Num(power, 3),
            ]);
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
            rows.push(vec![
                Cell::Text(format!("{road}, against the paper's passive car")),
                Cell::Text(m.describe().into()),
                Cell::Num(vp.mean, 2),
                Cell::Num(vp.ci95_low, 2),
                Cell::Num(vp.ci95_high, 2),
                Cell::Num(*target, 0),
                Cell::Num(power, 3),
            ]);
            vs_paper_lines.push(format!(
                "{road}: {} {:.2} % ({:.2} … {:.2} %)",
                m.describe(),
                vp.mean,
                vp.ci95_low,
                vp.ci95_high
            ));
            points.push((j as f64 + 0.15 * k as f64, s.mean));
            bars.push((s.ci95_low, s.ci95_high));
            lines.push(format!(
                "{road}: {} {:.2} % (95 % CI {:.2} … {:.2} %)",
                m.describe(),
                s.mean,
                s.ci95_low,
                s.ci95_high
            ));
        }
        series.push(Series::error_bars(
            format!("road {road} (mean coil loss {power:.2} W)"),
            PALETTE[k % PALETTE.len()],
            points,
            bars,
        ));
    }
    series.push(
        Series::line(
            "targets: 20 % and 10 %",
            REFERENCE,
            vec![(-0.3, 20.0), (0.3, 20.0)],
        )
        .styled(crate::plot::Style::Dashed),
    );
    series.push(
        Series::line("", REFERENCE, vec![(0.7, 10.0), (1.3, 10.0)])
            .styled(crate::plot::Style::Dashed),
    );
    let figure = Figure::panels(
        "fig_design_targets",
        format!(
            "The designed damper against its passive twin over {} fresh road seeds",
            seeds.len()
        ),
        1,
        vec![Panel::new(
            "reduction of each objective, mean and 95 % CI",
            Axis::categories(
                "objective",
                ["body displacement RMS", "body acceleration RMS"],
            )
            .range(-0.5, 1.6),
            Axis::linear("reduction against passive (%)"),
            series,
        )
        .legend(Legend::UpperRight)],
    );
    Ok(Study {
        id: "design_targets",
        // The Conclusions' hook: this study's headline joins them when it is written.
        conclusion: None,
        title: "What damper would reach the paper's targets".into(),
        answers: "the paper's open question: 20 % displacement and 10 % acceleration inside 24 V / 8 W".into(),
        figures: vec![figure],
        tables: vec![Table {
            id: "table_design_targets".into(),
            caption: format!(
                "The design chosen by `magdamp design scenarios/paper_targets.toml` on fresh seeds \
                 {FIRST_SEED}…{}: reduction against the passive twin of the same hardware (and, \
                 second rows, against the paper's passive car), mean and 95 % CI (Student's t), \
                 the paper's target, and the mean coil loss",
                FIRST_SEED + seeds.len() as u64 - 1
            ),
            header: vec![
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
            "`magdamp design scenarios/paper_targets.toml` searched the damper hardware (coil turns \
             and resistance, static gap, magnet core and pole areas and thickness, spring, damper) \
             and the controller (kind and gains) inside 24 V, 8 W mean and peak coil power, the \
             driver's 10 A, a 60 K winding rise, a 20 % static stability margin, 25 mm stroke and \
             tyre contact, on the paper's road and on ISO 8608 class C. Its chosen design, rerun \
             here on fresh seeds: {}. The targets (20 % and 10 % on both roads, with the whole 95 % \
             interval above them) are {}. The reductions are against the passive twin of the same \
             hardware (the design's own, lighter damper with the coil off); against the paper's \
             passive car (its 10 N/(mm/s) damper) the same runs give: {}. See docs/design.md for \
             the search and the envelope.",
            lines.join("; "),
            if reached { "reached" } else { "not reached" },
            vs_paper_lines.join("; ")
        ),
        parameters: format!(
            "the stored design `{design_name}` (scenarios/paper_targets_design*.toml), its own run \
             length, road seeds {FIRST_SEED}…{} (not the search's seeds 1–2).",
            FIRST_SEED + seeds.len() as u64 - 1
        ),
        headline: lines.join("; "),
    })
}
