//! The rows of `candidates.csv` and `pareto.csv`: every front end (the CLI's files, the Python
//! package's columns) writes a candidate with these cells; and a scan's tables, `scan.csv` and
//! each level's `finalists.csv`.

use super::scan::{self, LevelResult, ScanSpec};
use super::{objective_columns, spec::value_text, Candidate, DesignSpec, Limit};
use toml::Value;

/// The columns a study with windings adds after the variables: what each candidate's winding
/// gives.
pub const WINDING_COLUMNS: [&str; 5] = [
    "turns",
    "coil_resistance_ohm",
    "coil_inductance_h",
    "copper_mass_kg",
    "thermal_resistance_k_per_w",
];

/// The header: candidate, generation, the variables, the constrained quantities, the per-road
/// reductions, the aggregated objectives, feasible and reason.
pub fn header(spec: &DesignSpec) -> Vec<String> {
    let mut h = vec!["candidate".to_string(), "generation".into()];
    h.extend(spec.variables.iter().map(|v| v.key.clone()));
    if spec.winding {
        h.extend(WINDING_COLUMNS.iter().map(|c| c.to_string()));
    }
    h.extend(Limit::ALL.iter().map(|l| l.column().to_string()));
    for r in &spec.roads {
        for m in &spec.objectives {
            h.push(format!("{}_reduction_pct_{}", m.key(), r.name));
        }
    }
    h.extend(objective_columns(spec));
    h.push("feasible".into());
    h.push("reason".into());
    h
}

/// Each column's type, in [`header`] order: "int", "float", "str" or "bool". A variable is
/// "float" when its values are numbers (a continuous range), "str" otherwise.
pub fn kinds(spec: &DesignSpec) -> Vec<&'static str> {
    let mut k = vec!["int", "int"];
    k.extend(spec.variables.iter().map(|v| match &v.domain {
        super::Domain::Continuous { integer: true, .. } => "int",
        super::Domain::Continuous { .. } => "float",
        super::Domain::Discrete(_) => "str",
    }));
    if spec.winding {
        k.extend(std::iter::repeat_n("float", WINDING_COLUMNS.len()));
    }
    let reductions = spec.roads.len() * spec.objectives.len() + spec.objectives.len();
    k.extend(std::iter::repeat_n("float", Limit::ALL.len() + reductions));
    k.push("bool");
    k.push("str");
    k
}

/// A CSV cell: quoted when it holds a comma, quote or newline.
pub fn csv_cell(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// A candidate's cells, unquoted: numbers in Rust's round-trip form, empty where a value is
/// not defined (a gain the candidate's controller does not have, a rejected candidate's
/// quantities).
pub fn cells(spec: &DesignSpec, c: &Candidate) -> Vec<String> {
    let mut cells = vec![c.index.to_string(), c.generation.to_string()];
    cells.extend(variable_cells(spec, &c.values));
    cells.extend(winding_cells(spec, &c.values));
    cells.extend(c.outcome.values.iter().map(|v| num(*v)));
    if c.per_road.is_empty() {
        // Rejected by the model: no per-road reductions.
        cells.extend(std::iter::repeat_n(
            String::new(),
            spec.roads.len() * spec.objectives.len(),
        ));
    }
    for r in &c.per_road {
        cells.extend(r.iter().map(|v| num(*v)));
    }
    cells.extend(c.objectives.iter().map(|v| num(*v)));
    cells.push(c.feasible().to_string());
    cells.push(c.reasons.join("; "));
    cells
}

/// The CSV text of `rows` (header first).
pub fn csv(spec: &DesignSpec, rows: &[&Candidate]) -> String {
    let mut s = header(spec).join(",");
    s.push('\n');
    for c in rows {
        s += &csv_line(&cells(spec, c));
    }
    s
}

/// A number cell: Rust's round-trip form, empty when not finite.
pub fn num(v: f64) -> String {
    if v.is_finite() {
        format!("{v:?}")
    } else {
        String::new()
    }
}

/// The cells of a candidate's variables `values`: each as set in its scenario, empty where it
/// does not act (a gain the candidate's controller does not have).
pub fn variable_cells(spec: &DesignSpec, values: &[Value]) -> Vec<String> {
    values
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if spec.applies(values, i) {
                value_text(v)
            } else {
                String::new()
            }
        })
        .collect()
}

/// The [`WINDING_COLUMNS`] cells of a candidate's variables `values` (empty where its window
/// holds no winding); none for a study without windings.
pub fn winding_cells(spec: &DesignSpec, values: &[Value]) -> Vec<String> {
    if !spec.winding {
        return Vec::new();
    }
    match super::winding_of(spec, values) {
        Some(w) => [
            w.coil.turns,
            w.resistance,
            w.coil.inductance,
            w.coil.copper_mass,
            w.thermal_resistance,
        ]
        .map(num)
        .to_vec(),
        None => vec![String::new(); WINDING_COLUMNS.len()],
    }
}

/// One CSV line of `cells`, each quoted as needed ([`csv_cell`]), with its newline.
pub fn csv_line(cells: &[String]) -> String {
    let mut s = cells
        .iter()
        .map(|x| csv_cell(x))
        .collect::<Vec<_>>()
        .join(",");
    s.push('\n');
    s
}

/// `finalists.csv` of a scan's level: each finalist on the selection seeds, per road and
/// objective its mean reduction with the 95 % interval and its mean coil loss, then its
/// variables.
pub fn finalists_csv(scan: &ScanSpec, r: &LevelResult) -> String {
    let spec = &scan.levels[r.level].spec;
    let mut h: Vec<String> = [
        "from_level",
        "candidate",
        "chosen",
        "search_target_score",
        "selection_target_score",
        "holds_limits",
        "broken",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for road in &spec.roads {
        for m in &spec.objectives {
            for s in ["mean", "ci_low", "ci_high"] {
                h.push(format!("{}_selection_{s}_pct_{}", m.key(), road.name));
            }
        }
        h.push(format!("mean_coil_power_w_selection_{}", road.name));
    }
    h.extend(spec.variables.iter().map(|v| v.key.clone()));
    let mut s = h.join(",") + "\n";
    for (i, f) in r.finalists.iter().enumerate() {
        let mut c = vec![
            f.from_level.to_string(),
            f.candidate.to_string(),
            (r.chosen == Some(i)).to_string(),
            num(f.search_score),
            num(f.selection.score),
            f.selection.holds_limits.to_string(),
            f.selection.broken.join("; "),
        ];
        for (k, _) in spec.roads.iter().enumerate() {
            for m in &spec.objectives {
                match f.selection.reduction(k, m.key()) {
                    Some(x) => c.extend([num(x.mean), num(x.ci95_low), num(x.ci95_high)]),
                    None => c.extend([String::new(), String::new(), String::new()]),
                }
            }
            c.push(
                f.selection
                    .roads
                    .get(k)
                    .map_or(String::new(), |x| num(x.mean_coil_power_w.mean)),
            );
        }
        c.extend(variable_cells(spec, &f.values));
        s += &csv_line(&c);
    }
    s
}

/// The limits that are lower bounds (a design holds one when its value is at least the limit).
/// `scan.csv` gives their smallest value over the fresh runs as `fresh_min_…`, in the last
/// columns; the `fresh_max_…` column of the same quantity, kept under its old name, holds the
/// same minimum.
const LOWER_LIMITS: [Limit; 1] = [Limit::StabilityMargin];

/// `scan.csv`: one row per level with the scanned values, the candidates evaluated and
/// feasible, the chosen design (its level and candidate, variables and winding), per road and
/// objective its search-seed mean, selection lower bound and fresh-seed mean with the 95 %
/// interval, its fresh-seed mean coil loss with the interval, each constrained quantity over the
/// fresh runs (`fresh_max_…`: the largest value, or the smallest for a lower-bound limit), and
/// whether it holds the limits, clears the targets and reaches them, what binds, and last the
/// lower-bound limits' smallest values under their own names (`fresh_min_…`).
pub fn scan_csv(scan: &ScanSpec, results: &[LevelResult]) -> String {
    let study = &scan.study;
    let mut h: Vec<String> = vec!["level".into(), "label".into()];
    h.extend(scan.keys.iter().map(|k| k.name.clone()));
    h.extend(
        [
            "evaluations",
            "feasible_candidates",
            "chosen_from_level",
            "chosen_candidate",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.extend(study.variables.iter().map(|v| v.key.clone()));
    if study.winding {
        h.extend(WINDING_COLUMNS.iter().map(|c| c.to_string()));
    }
    for road in &study.roads {
        for m in &study.objectives {
            for s in [
                "search_mean",
                "selection_ci_low",
                "fresh_mean",
                "fresh_ci_low",
                "fresh_ci_high",
            ] {
                h.push(format!("{}_{s}_pct_{}", m.key(), road.name));
            }
        }
        for s in ["mean", "ci_low", "ci_high"] {
            h.push(format!("mean_coil_power_w_fresh_{s}_{}", road.name));
        }
    }
    h.extend(
        Limit::ALL
            .iter()
            .map(|l| format!("fresh_max_{}", l.column())),
    );
    h.extend(
        [
            "fresh_seeds",
            "holds_limits",
            "clears_targets",
            "reaches",
            "binds",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    h.extend(
        LOWER_LIMITS
            .iter()
            .map(|l| format!("fresh_min_{}", l.column())),
    );
    let mut s = h.join(",") + "\n";
    for r in results {
        let l = &scan.levels[r.level];
        let spec = &l.spec;
        let mut c = vec![l.number.to_string(), l.label.clone()];
        c.extend(l.settings.iter().map(|(_, v)| v.clone()));
        c.push(r.search.candidates.len().to_string());
        c.push(
            r.search
                .candidates
                .iter()
                .filter(|c| c.feasible())
                .count()
                .to_string(),
        );
        let empty = |n: usize| std::iter::repeat_n(String::new(), n);
        match (r.chosen(), &r.verification) {
            (Some(f), Some(v)) => {
                c.push(f.from_level.to_string());
                c.push(f.candidate.to_string());
                c.extend(variable_cells(spec, &f.values));
                c.extend(winding_cells(spec, &f.values));
                for (k, _) in study.roads.iter().enumerate() {
                    for (j, m) in study.objectives.iter().enumerate() {
                        c.push(num(f
                            .search_per_road
                            .get(k)
                            .and_then(|x| x.get(j))
                            .copied()
                            .unwrap_or(f64::NAN)));
                        c.push(
                            f.selection
                                .reduction(k, m.key())
                                .map_or(String::new(), |x| num(x.ci95_low)),
                        );
                        match v.reduction(k, m.key()) {
                            Some(x) => c.extend([num(x.mean), num(x.ci95_low), num(x.ci95_high)]),
                            None => c.extend(empty(3)),
                        }
                    }
                    match v.roads.get(k) {
                        Some(x) => {
                            let p = x.mean_coil_power_w;
                            c.extend([num(p.mean), num(p.ci95_low), num(p.ci95_high)]);
                        }
                        None => c.extend(empty(3)),
                    }
                }
                c.extend(v.limits.iter().map(|(_, x)| num(*x)));
                c.push(v.seeds.len().to_string());
                c.push(v.holds_limits.to_string());
                c.push(v.clears_targets.to_string());
                c.push(v.reaches().to_string());
                c.push(scan::binding(spec, &f.values, v).text());
                c.extend(LOWER_LIMITS.iter().map(|l| {
                    v.limits
                        .iter()
                        .find(|(k, _)| *k == l.column())
                        .map_or(String::new(), |(_, x)| num(*x))
                }));
            }
            _ => {
                let n = h.len() - c.len() - 5 - LOWER_LIMITS.len();
                c.extend(empty(n));
                c.extend(["0".into(), "false".into(), "false".into(), "false".into()]);
                c.push("no finalist held the limits on the selection seeds".into());
                c.extend(empty(LOWER_LIMITS.len()));
            }
        }
        s += &csv_line(&c);
    }
    s
}
