//! The rows of `candidates.csv` and `pareto.csv`: every front end (the CLI's files, the Python
//! package's columns) writes a candidate with these cells.

use super::{objective_columns, spec::value_text, Candidate, DesignSpec, Limit};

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
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:?}")
        } else {
            String::new()
        }
    };
    let mut cells = vec![c.index.to_string(), c.generation.to_string()];
    cells.extend(c.values.iter().enumerate().map(|(i, v)| {
        if spec.applies(&c.values, i) {
            value_text(v)
        } else {
            String::new()
        }
    }));
    if spec.winding {
        match super::winding_of(spec, &c.values) {
            Some(w) => cells.extend(
                [
                    w.coil.turns,
                    w.resistance,
                    w.coil.inductance,
                    w.coil.copper_mass,
                    w.thermal_resistance,
                ]
                .map(num),
            ),
            None => cells.extend(std::iter::repeat_n(String::new(), WINDING_COLUMNS.len())),
        }
    }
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
        let line: Vec<String> = cells(spec, c).iter().map(|x| csv_cell(x)).collect();
        s += &line.join(",");
        s.push('\n');
    }
    s
}
