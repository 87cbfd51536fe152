//! Design exploration: the semi-active reduction against coil turns and static gap.

use super::{with_seed, Cell, Context, ReportError, Study, Table};
use crate::plot::{Content, Figure, HeatMap};
use magdamp_core::analysis::mean_ci95;
use magdamp_core::metrics::Comparison;
use magdamp_core::Scenario;

/// Mean reductions of one cell, `None` where the variant is statically unstable or diverges.
#[derive(Clone, Copy)]
struct CellResult {
    disp_rms: f64,
    acc_rms: f64,
    disp_ptv: f64,
}

pub(crate) fn design_map(ctx: &Context) -> Result<Study, ReportError> {
    let s = ctx.settings;
    let (turns, gaps) = (&s.design_turns, &s.design_gaps);
    let jobs: Vec<(usize, usize, u64)> = (0..gaps.len())
        .flat_map(|j| {
            (0..turns.len()).flat_map(move |i| (0..s.design_seeds).map(move |k| (i, j, k)))
        })
        .collect();
    // Every cell's passive and controlled runs, stepped together in SIMD lanes (the cells'
    // plants differ, their timing does not).
    let scenarios: Vec<Scenario> = jobs
        .iter()
        .flat_map(|&(i, j, k)| {
            let mut sc = with_seed(&ctx.paper, s.first_seed + k);
            sc.quarter_car.magnet.turns = turns[i];
            sc.quarter_car.magnet.static_gap = gaps[j];
            [sc.passive(), sc]
        })
        .collect();
    let mut results = magdamp_study::ensemble::run_all(scenarios).into_iter();
    ctx.progress.inc(2 * jobs.len() as u64);
    let runs: Vec<Option<Comparison>> =
        std::iter::from_fn(|| Some((results.next()?, results.next()?)))
            // A statically unstable or diverging variant is a result ("unstable"), not a failure.
            .map(|(p, c)| {
                p.ok()
                    .zip(c.ok())
                    .map(|((p, _), (c, _))| Comparison::new(p, c))
            })
            .collect();
    let mut cells = vec![vec![None; turns.len()]; gaps.len()];
    for (j, row) in cells.iter_mut().enumerate() {
        for (i, cell) in row.iter_mut().enumerate() {
            let of_cell: Vec<&Option<Comparison>> = jobs
                .iter()
                .zip(&runs)
                .filter(|((a, b, _), _)| *a == i && *b == j)
                .map(|(_, r)| r)
                .collect();
            if of_cell.iter().any(|r| r.is_none()) {
                continue;
            }
            let mean = |f: &dyn Fn(&Comparison) -> Option<f64>| {
                let v: Vec<f64> = of_cell
                    .iter()
                    .filter_map(|r| r.as_ref().and_then(f))
                    .collect();
                mean_ci95(&v).map(|m| m.mean)
            };
            let w = |c: &Comparison| c.reduction_percent.whole;
            if let (Some(d), Some(a), Some(p)) = (
                mean(&|c| w(c).body_disp_m.rms),
                mean(&|c| w(c).body_acc_m_s2.rms),
                mean(&|c| w(c).body_disp_m.peak_to_valley),
            ) {
                *cell = Some(CellResult {
                    disp_rms: d,
                    acc_rms: a,
                    disp_ptv: p,
                });
            }
        }
    }
    let paper_turns = ctx.paper.quarter_car.magnet.turns;
    let paper_gap = ctx.paper.quarter_car.magnet.static_gap;
    let paper_cell = turns
        .iter()
        .position(|t| (*t - paper_turns).abs() < 1e-9)
        .zip(gaps.iter().position(|g| (*g - paper_gap).abs() < 1e-12));
    let grid = |f: fn(&CellResult) -> f64| -> Vec<Vec<Option<f64>>> {
        cells
            .iter()
            .map(|row| row.iter().map(|c| c.as_ref().map(f)).collect())
            .collect()
    };
    let reaching = |f: fn(&CellResult) -> f64, target: f64| -> Vec<(usize, usize)> {
        let mut v = Vec::new();
        for (j, row) in cells.iter().enumerate() {
            for (i, c) in row.iter().enumerate() {
                if c.as_ref().is_some_and(|c| f(c) >= target) {
                    v.push((i, j));
                }
            }
        }
        v
    };
    let marks: Vec<(usize, usize, String)> = paper_cell
        .map(|(i, j)| vec![(i, j, "Table 3".to_string())])
        .unwrap_or_default();
    let map = |title: &str, f: fn(&CellResult) -> f64, target: f64| HeatMap {
        title: title.into(),
        x_label: "coil turns N".into(),
        y_label: "static gap z0 (mm)".into(),
        x_values: turns.clone(),
        y_values: gaps.iter().map(|g| g * 1e3).collect(),
        values: grid(f),
        value_label: "reduction against passive (%)".into(),
        outlined: reaching(f, target),
        marks: marks.clone(),
        // From "as much worse as the target is better" to the best cell or the target.
        color_range: Some((
            -target,
            cells
                .iter()
                .flatten()
                .flatten()
                .map(f)
                .fold(target, f64::max),
        )),
    };
    let figure = Figure {
        id: "fig_design_map".into(),
        title: format!(
            "Design map: reduction against passive by coil turns and static gap (mean of {} \
             seeds; white outline: target reached)",
            s.design_seeds
        ),
        content: Content::HeatMaps(vec![
            map("Body displacement RMS (target 20 %)", |c| c.disp_rms, 20.0),
            map("Body acceleration RMS (target 10 %)", |c| c.acc_rms, 10.0),
        ]),
    };
    let mut rows = Vec::new();
    for (j, g) in gaps.iter().enumerate() {
        for (i, t) in turns.iter().enumerate() {
            let c = cells[j][i];
            rows.push(vec![
                Cell::Num(*t, 0),
                Cell::Num(g * 1e3, 1),
                Cell::Num(
                    t * ctx
                        .paper
                        .quarter_car
                        .driver
                        .current_limit(&ctx.paper.quarter_car.coil),
                    0,
                ),
                c.map_or(Cell::Text("unstable".into()), |c| Cell::Num(c.disp_rms, 3)),
                c.map_or(Cell::Text("unstable".into()), |c| Cell::Num(c.disp_ptv, 3)),
                c.map_or(Cell::Text("unstable".into()), |c| Cell::Num(c.acc_rms, 3)),
            ]);
        }
    }
    let i_max = ctx
        .paper
        .quarter_car
        .driver
        .current_limit(&ctx.paper.quarter_car.coil);
    // What it takes: the fewest turns reaching 20 % displacement RMS at the paper's gap, else the best cell.
    let at_paper_gap = gaps.iter().position(|g| (*g - paper_gap).abs() < 1e-12);
    let needed = at_paper_gap.and_then(|j| {
        turns
            .iter()
            .enumerate()
            .find(|(i, _)| cells[j][*i].is_some_and(|c| c.disp_rms >= 20.0))
            .map(|(_, t)| *t)
    });
    let best = cells
        .iter()
        .enumerate()
        .flat_map(|(j, row)| row.iter().enumerate().map(move |(i, c)| (i, j, *c)))
        .filter_map(|(i, j, c)| c.map(|c| (i, j, c)))
        .max_by(|a, b| a.2.disp_rms.total_cmp(&b.2.disp_rms));
    let paper_value = paper_cell.and_then(|(i, j)| cells[j][i]);
    let unstable = cells.iter().flatten().filter(|c| c.is_none()).count();
    let worse = cells
        .iter()
        .flatten()
        .flatten()
        .filter(|c| c.disp_rms < 0.0)
        .count();
    let what_it_takes = match (needed, best) {
        (Some(n), _) => format!(
            "At the {:.0} mm gap, a 20 % reduction of body displacement RMS first appears at {n:.0} turns \
             ({:.0} ampere-turns at the {:.0} mA current limit).",
            paper_gap * 1e3,
            n * i_max,
            i_max * 1e3
        ),
        (None, Some((i, j, c))) => format!(
            "No cell of the grid reaches a 20 % reduction of body displacement RMS; the best is {:.2} % at {:.0} \
             turns and {:.0} mm ({:.0} ampere-turns).",
            c.disp_rms,
            turns[i],
            gaps[j] * 1e3,
            turns[i] * i_max
        ),
        (None, None) => "Every variant of the grid is unstable.".to_string(),
    };
    Ok(Study {
        id: "design_map",
        conclusion: Some(format!(
            "**What would reach the claim.** {what_it_takes} The design map keeps the Table 3 \
             coil's resistance, current limit and PID gains and changes only the turns and the \
             static gap, so it says how much magnetic authority the claim needs, not how to wind \
             it."
        )),
        title: "Design exploration: coil turns and static gap".into(),
        answers: "beyond the paper (Table 3's coil in context)".into(),
        figures: vec![figure],
        tables: vec![Table {
            id: "table_design_map".into(),
            caption: format!(
                "Mean reduction against passive over {} seeds per cell; 'unstable' = statically \
                 unstable or diverging variant",
                s.design_seeds
            ),
            header: vec![
                "turns".into(),
                "static gap (mm)".into(),
                "ampere-turns at I_max".into(),
                "body disp RMS reduction (%)".into(),
                "body disp peak-to-valley reduction (%)".into(),
                "body acc RMS reduction (%)".into(),
            ],
            rows,
        }],
        findings: format!(
            "{paper}{what_it_takes} {unstable} of {total} cells are statically unstable (the magnet's \
             negative stiffness beats the spring at small gaps) or diverge, and in {worse} the \
             semi-active body moves more than the passive one (the preset's PID gains, chosen for \
             the Table 3 coil, overdrive a strong coil near instability). The coil's authority \
             is its ampere-turns against the magnet's; note that a real coil with more turns in \
             the same winding window has a resistance growing with N², so at a fixed voltage more \
             turns do not come free — the map keeps R and the current limit of Table 3 to isolate \
             the magnetic effect, and the PID gains of the preset.",
            paper = paper_value.map_or(String::new(), |c| format!(
                "The Table 3 coil ({paper_turns:.0} turns, {:.0} mm) gives {:.2} % body \
                 displacement RMS reduction. ",
                paper_gap * 1e3,
                c.disp_rms
            )),
            total = turns.len() * gaps.len(),
        ),
        parameters: format!(
            "`paper` preset with magnet.turns ∈ {turns:?} and magnet.static_gap ∈ {gaps_mm:?} mm; \
             {seeds} road seeds from {first}; {dur:.0} s runs; PID gains, R and current limit as \
             the preset.",
            gaps_mm = gaps.iter().map(|g| g * 1e3).collect::<Vec<_>>(),
            seeds = s.design_seeds,
            first = s.first_seed,
            dur = ctx.paper.simulation.duration,
        ),
        headline: match (needed, best) {
            (Some(n), _) => format!("a 20 % displacement RMS reduction needs {n:.0} turns at {:.0} mm", paper_gap * 1e3),
            (None, Some((i, j, c))) => format!(
                "20 % reduction not reached; best {:.2} % at {:.0} turns, {:.0} mm",
                c.disp_rms,
                turns[i],
                gaps[j] * 1e3
            ),
            (None, None) => "all variants unstable".into(),
        },
    })
}
