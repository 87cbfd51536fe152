//! The sweep file (TOML): a base scenario, fixed overrides, axes and seeds.
//!
//! ```toml
//! name = "coil study"                  # optional, default: the file's stem
//! base = "paper"                       # a scenario file (relative to this file) or a preset
//! seeds = 5                            # or a list: seeds = [1, 7, 42]
//! samples = 50                         # optional: a seeded random subset of the grid points
//! sample_seed = 1                      # optional, default 1
//!
//! [set]                                # optional: fixed changes to the base, any scenario key
//! simulation.duration = "5 s"
//!
//! [axes]                               # any scenario key; first axis varies slowest
//! magnet.turns = [100, 400, 1600]
//! magnet.static_gap = { from = "10 mm", to = "20 mm", points = 5 }
//! road.speed = { from = "1 m/s", to = "10 m/s", points = 4, scale = "log" }
//! ```

use crate::error::{Result, SweepError};
use magdamp_scenario::reader::type_name;
use magdamp_units::{parse_quantity, parse_unit};
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// What a sweep changes and how often it runs each variant.
#[derive(Clone, Debug)]
pub struct SweepSpec {
    /// The sweep file, as named in messages.
    pub origin: String,
    /// Free-text name.
    pub name: String,
    /// The base scenario.
    pub base: Base,
    /// Fixed changes to the base: scenario key path and value.
    pub set: Vec<(Vec<String>, Value)>,
    /// The axes, in the order written (the first varies slowest).
    pub axes: Vec<Axis>,
    /// The road seeds each grid point runs with.
    pub seeds: Seeds,
    /// A random subset of the grid points, if asked for.
    pub samples: Option<Sampling>,
    /// Each run also runs its passive twin on the same seed and its row holds the reductions
    /// against it (`magdamp sweep --against-passive`).
    pub against_passive: bool,
}

/// The scenario every variant starts from.
#[derive(Clone, Debug)]
pub struct Base {
    /// As written in the sweep file (`base = "…"`).
    pub name: String,
    /// Its top-level table (for a preset: `preset = "NAME"` alone), before any change.
    pub top: Table,
    /// The folder relative paths in the scenario are taken from.
    pub dir: PathBuf,
}

/// One axis: a scenario key and the values it takes.
#[derive(Clone, Debug)]
pub struct Axis {
    /// The dotted scenario key (`magnet.turns`).
    pub key: String,
    /// Its path in the scenario table.
    pub path: Vec<String>,
    /// The values, as TOML (quantities keep their units: `"12 mm"`).
    pub values: Vec<Value>,
    /// How the values appear in `runs.csv` and `runs.parquet`.
    pub column: ColumnKind,
}

/// The type of an axis column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnKind {
    /// Numbers and quantities, written in SI.
    Number,
    /// `true` / `false`.
    Boolean,
    /// Anything else, as written (`road.class = ["B", "C"]`).
    Text,
}

/// The seeds of each grid point.
#[derive(Clone, Debug, PartialEq)]
pub enum Seeds {
    /// `seeds = N`: the variant's own `simulation.seed` plus 0, 1, …, N − 1.
    Count(u64),
    /// `seeds = [a, b, …]`: exactly these.
    List(Vec<u64>),
}

impl Seeds {
    /// Seeds per grid point.
    pub fn len(&self) -> u64 {
        match self {
            Seeds::Count(n) => *n,
            Seeds::List(l) => l.len() as u64,
        }
    }

    /// Never empty (the parser rejects that).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// `samples = N` grid points drawn without replacement, seeded by `sample_seed`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sampling {
    /// How many grid points.
    pub count: u64,
    /// Seed of the draw.
    pub seed: u64,
}

const TOP_KEYS: [&str; 7] = [
    "name",
    "base",
    "seeds",
    "samples",
    "sample_seed",
    "set",
    "axes",
];

struct Reader<'a> {
    origin: &'a str,
    text: &'a str,
    doc: toml_edit::ImDocument<&'a str>,
}

impl Reader<'_> {
    fn line_of(&self, path: &[String]) -> String {
        let mut item = self.doc.as_item();
        for p in path {
            match item.as_table_like().and_then(|t| t.get(p)) {
                Some(i) => item = i,
                None => return String::new(),
            }
        }
        match item.span() {
            Some(span) => {
                let line = self.text[..span.start].matches('\n').count() + 1;
                format!(" (line {line})")
            }
            None => String::new(),
        }
    }

    fn bad(&self, path: &[String], reason: impl Into<String>) -> SweepError {
        SweepError::BadKey {
            origin: self.origin.to_string(),
            key: path.join("."),
            line: self.line_of(path),
            reason: reason.into(),
        }
    }

    /// Leaves under `path` in document order: `(path, is_axis_spec)`. A table with a `from` key
    /// is a range (a leaf); other tables are walked into.
    fn leaves(&self, path: &[String], axes: bool) -> Vec<Vec<String>> {
        let mut item = self.doc.as_item();
        for p in path {
            match item.as_table_like().and_then(|t| t.get(p)) {
                Some(i) => item = i,
                None => return Vec::new(),
            }
        }
        let mut out = Vec::new();
        walk(item, path.to_vec(), axes, &mut out);
        // Dotted keys of one section are grouped in the table; their values' positions give the
        // order they were written in.
        out.sort_by_key(|(_, start)| *start);
        out.into_iter().map(|(p, _)| p).collect()
    }
}

fn walk(
    item: &toml_edit::Item,
    path: Vec<String>,
    axes: bool,
    out: &mut Vec<(Vec<String>, usize)>,
) {
    match item.as_table_like() {
        Some(t) if !(axes && t.contains_key("from")) => {
            for (k, child) in t.iter() {
                let mut p = path.clone();
                p.push(k.to_string());
                walk(child, p, axes, out);
            }
        }
        _ => {
            let start = item.span().map_or(usize::MAX, |s| s.start);
            out.push((path, start));
        }
    }
}

fn lookup<'a>(table: &'a Table, path: &[String]) -> Option<&'a Value> {
    let (last, parents) = path.split_last()?;
    let mut t = table;
    for p in parents {
        t = t.get(p)?.as_table()?;
    }
    t.get(last)
}

/// `["magnet.turns"]` (a quoted key) and `["magnet", "turns"]` are the same scenario key.
fn scenario_path(path: &[String]) -> Vec<String> {
    path.iter()
        .flat_map(|p| p.split('.').map(str::to_string))
        .collect()
}

/// Rounds to 12 significant digits, so that range steps of 0.1 give 0.3 and not
/// 0.30000000000000004.
fn round_sig(v: f64) -> f64 {
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// `"12.5 mm"` as `(12.5, "mm")`, if the text is a number, a space and a unit.
fn split_unit(text: &str) -> Option<(f64, String)> {
    let (number, unit) = text.trim().split_once(char::is_whitespace)?;
    let unit = unit.trim();
    parse_unit(unit).ok()?;
    Some((number.parse().ok()?, unit.to_string()))
}

/// A range end: its value in `unit`, the unit (empty for a bare number), the unit's SI scale and
/// whether it was a TOML integer. Without a `unit` to follow, a quantity keeps its own unit
/// (`"10 mm"` gives 10, `mm`), or SI if it is not written as number-space-unit.
fn range_end(
    v: &Value,
    unit: Option<(&str, f64)>,
) -> std::result::Result<(f64, String, f64, bool), String> {
    match v {
        Value::Integer(i) => Ok((*i as f64, String::new(), 1.0, true)),
        Value::Float(f) if f.is_finite() => Ok((*f, String::new(), 1.0, false)),
        Value::String(s) => {
            let q = parse_quantity(s).map_err(|e| e.to_string())?;
            if q.dimension.is_dimensionless() {
                return Ok((q.value, String::new(), 1.0, false));
            }
            if let Some((u, scale)) = unit {
                return match split_unit(s) {
                    Some((n, own)) if own == u => Ok((n, own, scale, false)),
                    _ => Ok((round_sig(q.value / scale), u.to_string(), scale, false)),
                };
            }
            match split_unit(s) {
                Some((n, own)) => {
                    let scale = parse_unit(&own).map_err(|e| e.to_string())?.value;
                    Ok((n, own, scale, false))
                }
                None => Ok((q.value, q.dimension.to_string(), 1.0, false)),
            }
        }
        other => Err(format!(
            "expected a number or a quantity such as \"12 mm\", found {}",
            type_name(other)
        )),
    }
}

/// Expands `{ from, to, points, scale }`.
fn range(r: &Reader, path: &[String], t: &Table) -> Result<Vec<Value>> {
    let key = |k: &str| {
        let mut p = path.to_vec();
        p.push(k.to_string());
        p
    };
    if let Some(k) = t
        .keys()
        .find(|k| !["from", "to", "points", "scale"].contains(&k.as_str()))
    {
        return Err(r.bad(
            &key(k),
            "unknown key in a range (keys: from, to, points, scale)",
        ));
    }
    let end = |k: &str, unit: Option<(&str, f64)>| -> Result<(f64, String, f64, bool)> {
        let v = t
            .get(k)
            .ok_or_else(|| r.bad(&key(k), "missing: a range needs from, to and points"))?;
        range_end(v, unit).map_err(|e| r.bad(&key(k), e))
    };
    let (from, from_unit, scale, from_int) = end("from", None)?;
    let dimension = |v: &Value| match v {
        Value::String(s) => parse_quantity(s).ok().map(|q| q.dimension),
        _ => Some(magdamp_units::Dimension::NONE),
    };
    let (from_dim, to_dim) = (dimension(&t["from"]), dimension(&t["to"]));
    let (to, _, _, to_int) = end(
        "to",
        (!from_unit.is_empty()).then_some((from_unit.as_str(), scale)),
    )?;
    if from_dim != to_dim {
        return Err(r.bad(
            &key("to"),
            format!(
                "has the dimension {}, but from has {}",
                to_dim.map(|d| d.describe()).unwrap_or_default(),
                from_dim.map(|d| d.describe()).unwrap_or_default(),
            ),
        ));
    }
    let points = match t.get("points") {
        Some(Value::Integer(n)) if *n >= 1 => *n as u64,
        Some(v) => {
            return Err(r.bad(
                &key("points"),
                format!("expected a whole number ≥ 1, found {v}"),
            ))
        }
        None => return Err(r.bad(&key("points"), "missing: a range needs points")),
    };
    if points > 1_000_000 {
        return Err(r.bad(&key("points"), "more than 1000000 points on one axis"));
    }
    let log = match t.get("scale") {
        None => false,
        Some(Value::String(s)) if s == "linear" => false,
        Some(Value::String(s)) if s == "log" => true,
        Some(v) => {
            return Err(r.bad(
                &key("scale"),
                format!("expected \"linear\" or \"log\", found {v}"),
            ))
        }
    };
    if points == 1 && from != to {
        return Err(r.bad(&key("points"), "one point cannot span from..to"));
    }
    if log && (from == 0.0 || to == 0.0 || (from < 0.0) != (to < 0.0)) {
        return Err(r.bad(
            &key("scale"),
            "a log range needs from and to of the same sign, neither zero",
        ));
    }
    let n = points - 1;
    let numbers: Vec<f64> = (0..points)
        .map(|k| {
            if k == 0 {
                from
            } else if k == n {
                to
            } else if log {
                round_sig(from * (to / from).powf(k as f64 / n as f64))
            } else {
                round_sig(from + (to - from) * (k as f64 / n as f64))
            }
        })
        .collect();
    // A count (`magnet.turns`) is whole: a log range of turns from 100 to 10000 takes 316, not
    // 316.227766017 (which the scenario reader refuses).
    let dotted = path.iter().skip(1).cloned().collect::<Vec<_>>().join(".");
    let count = magdamp_scenario::COUNT_KEYS.contains(&dotted.as_str());
    let numbers: Vec<f64> = if count && from_unit.is_empty() {
        numbers.into_iter().map(f64::round).collect()
    } else {
        numbers
    };
    // Integers only if the ends are and every value is whole (a count key then accepts them).
    let integers = (count || (from_int && to_int))
        && numbers.iter().all(|v| v.fract() == 0.0 && v.abs() < 9.0e15);
    let values = numbers.into_iter().map(|v| {
        if !from_unit.is_empty() {
            Value::String(format!("{v:?} {from_unit}"))
        } else if integers {
            Value::Integer(v as i64)
        } else {
            Value::Float(v)
        }
    });
    Ok(values.collect())
}

/// The SI value of an axis value that is a number or a quantity.
pub(crate) fn si_value(v: &Value) -> Option<f64> {
    match v {
        Value::Integer(i) => Some(*i as f64),
        Value::Float(f) => Some(*f),
        Value::String(s) => parse_quantity(s).ok().map(|q| q.value),
        _ => None,
    }
}

fn column_kind(values: &[Value]) -> ColumnKind {
    if values.iter().all(|v| matches!(v, Value::Boolean(_))) {
        ColumnKind::Boolean
    } else if values.iter().all(|v| si_value(v).is_some()) {
        ColumnKind::Number
    } else {
        ColumnKind::Text
    }
}

fn whole(r: &Reader, path: &[String], v: &Value, min: i64) -> Result<u64> {
    match v {
        Value::Integer(i) if *i >= min => Ok(*i as u64),
        other => Err(r.bad(
            path,
            format!("expected a whole number ≥ {min}, found {other}"),
        )),
    }
}

/// Reads a sweep file. `origin` names it in messages; `dir` is its folder (a relative `base`
/// path is taken from there).
pub fn parse(text: &str, origin: &str, dir: &Path) -> Result<SweepSpec> {
    let table: Table = text
        .parse()
        .map_err(|e: toml::de::Error| SweepError::Toml {
            origin: origin.to_string(),
            message: e.to_string().trim().to_string(),
        })?;
    let doc = toml_edit::ImDocument::parse(text).map_err(|e| SweepError::Toml {
        origin: origin.to_string(),
        message: e.to_string().trim().to_string(),
    })?;
    let r = Reader { origin, text, doc };
    let p = |k: &str| vec![k.to_string()];

    if let Some(k) = table.keys().find(|k| !TOP_KEYS.contains(&k.as_str())) {
        return Err(r.bad(
            &p(k),
            format!("unknown key (keys: {})", TOP_KEYS.join(", ")),
        ));
    }

    let name = match table.get("name") {
        None => Path::new(origin)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "sweep".into()),
        Some(Value::String(s)) => s.clone(),
        Some(v) => return Err(r.bad(&p("name"), format!("expected a string, found {v}"))),
    };

    let base = match table.get("base") {
        None => {
            return Err(r.bad(
                &p("base"),
                "missing: the scenario file or preset every variant starts from",
            ))
        }
        Some(Value::String(s)) => base(&r, s, dir)?,
        Some(v) => {
            return Err(r.bad(
                &p("base"),
                format!("expected a scenario path or preset name, found {v}"),
            ))
        }
    };

    let seeds = match table.get("seeds") {
        None => Seeds::Count(1),
        Some(Value::Integer(_)) => Seeds::Count(whole(&r, &p("seeds"), &table["seeds"], 1)?),
        Some(Value::Array(list)) => {
            if list.is_empty() {
                return Err(r.bad(&p("seeds"), "an empty list"));
            }
            let mut seeds = Vec::with_capacity(list.len());
            let mut seen = std::collections::HashSet::with_capacity(list.len());
            for v in list {
                let s = whole(&r, &p("seeds"), v, 0)?;
                if !seen.insert(s) {
                    return Err(r.bad(&p("seeds"), format!("seed {s} appears twice")));
                }
                seeds.push(s);
            }
            Seeds::List(seeds)
        }
        Some(v) => {
            return Err(r.bad(
                &p("seeds"),
                format!("expected a count or a list of seeds, found {v}"),
            ))
        }
    };

    let samples = match table.get("samples") {
        None => {
            if table.contains_key("sample_seed") {
                return Err(r.bad(&p("sample_seed"), "given without samples"));
            }
            None
        }
        Some(v) => Some(Sampling {
            count: whole(&r, &p("samples"), v, 1)?,
            seed: match table.get("sample_seed") {
                None => 1,
                Some(s) => whole(&r, &p("sample_seed"), s, 0)?,
            },
        }),
    };

    let mut set = Vec::new();
    match table.get("set") {
        None => {}
        Some(Value::Table(_)) => {
            for path in r.leaves(&p("set"), false) {
                let v = lookup(&table, &path).cloned().ok_or_else(|| {
                    r.bad(&path, "cannot read this key (internal: not in the table)")
                })?;
                set.push((scenario_path(&path[1..]), v));
            }
        }
        Some(v) => {
            return Err(r.bad(
                &p("set"),
                format!("expected a table of scenario keys, found {v}"),
            ))
        }
    }

    let mut axes: Vec<Axis> = Vec::new();
    match table.get("axes") {
        Some(Value::Table(t)) if !t.is_empty() => {
            for path in r.leaves(&p("axes"), true) {
                let spath = scenario_path(&path[1..]);
                let key = spath.join(".");
                let values = match lookup(&table, &path) {
                    Some(Value::Array(list)) => {
                        if list.is_empty() {
                            return Err(r.bad(&path, "an axis needs at least one value"));
                        }
                        for v in list {
                            if matches!(v, Value::Array(_) | Value::Table(_) | Value::Datetime(_)) {
                                return Err(r.bad(
                                    &path,
                                    format!("axis values are numbers, quantities, strings or booleans, found {}", type_name(v)),
                                ));
                            }
                        }
                        if let Some(Value::String(t)) = list
                            .iter()
                            .find(|v| matches!(v, Value::String(t) if t.chars().any(char::is_control)))
                        {
                            return Err(r.bad(&path, format!("the value {t:?} holds a control character (a line break?)")));
                        }
                        list.clone()
                    }
                    Some(Value::Table(range_table)) => range(&r, &path, range_table)?,
                    Some(v) => {
                        return Err(r.bad(
                            &path,
                            format!(
                                "an axis takes a list of values or a range {{ from, to, points }}, found {}",
                                type_name(v)
                            ),
                        ))
                    }
                    None => return Err(r.bad(&path, "cannot read this key")),
                };
                // Equal values print alike (an integer and a float never do, as they never
                // compare equal): one pass with a set, not a quadratic search.
                let mut seen = std::collections::HashSet::with_capacity(values.len());
                if let Some(v) = values.iter().find(|v| !seen.insert(v.to_string())) {
                    return Err(r.bad(&path, format!("the value {v} appears twice")));
                }
                if key == "simulation.seed" {
                    return Err(r.bad(
                        &path,
                        "the seed is not an axis: use seeds = N or seeds = [..] at the top",
                    ));
                }
                if axes.iter().any(|a| a.key == key) {
                    return Err(r.bad(&path, "the same scenario key is swept twice"));
                }
                if set.iter().any(|(k, _)| k.join(".") == key) {
                    return Err(r.bad(&path, "this key is also fixed in [set]"));
                }
                let column = column_kind(&values);
                axes.push(Axis {
                    key,
                    path: spath,
                    values,
                    column,
                });
            }
        }
        // No axes: a Monte Carlo of the base scenario alone, one grid point over the seeds.
        Some(Value::Table(_)) | None => {}
        Some(v) => {
            return Err(r.bad(
                &p("axes"),
                format!("expected a table of scenario keys, found {v}"),
            ))
        }
    }
    if let Some((k, _)) = set.iter().find(|(k, _)| k.join(".") == "simulation.seed") {
        if matches!(seeds, Seeds::List(_)) {
            return Err(r.bad(
                &[vec!["set".to_string()], k.clone()].concat(),
                "a seeds list replaces simulation.seed: give one or the other",
            ));
        }
    }

    Ok(SweepSpec {
        origin: origin.to_string(),
        name,
        base,
        set,
        axes,
        seeds,
        samples,
        against_passive: false,
    })
}

fn base(r: &Reader, name: &str, dir: &Path) -> Result<Base> {
    let path = dir.join(name);
    if path.is_file() {
        let text = std::fs::read_to_string(&path).map_err(|e| SweepError::Base {
            origin: r.origin.to_string(),
            source: Box::new(magdamp_scenario::ScenarioError::Unreadable {
                path: path.clone(),
                message: e.to_string(),
            }),
        })?;
        let mut top: Table = text
            .parse()
            .map_err(|e: toml::de::Error| SweepError::Base {
                origin: r.origin.to_string(),
                source: Box::new(magdamp_scenario::ScenarioError::Toml {
                    origin: path.display().to_string(),
                    message: e.to_string().trim().to_string(),
                }),
            })?;
        if let (None, Some(stem)) = (top.get("name"), path.file_stem()) {
            // A base file that sets no name is named for its file, as `magdamp run` names it.
            let stem = stem.to_string_lossy().into_owned();
            top.insert("name".into(), Value::String(stem));
        }
        return Ok(Base {
            name: name.to_string(),
            top,
            dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        });
    }
    if magdamp_scenario::preset(name).is_some() {
        let mut top = Table::new();
        top.insert("preset".into(), Value::String(name.to_string()));
        return Ok(Base {
            name: name.to_string(),
            top,
            dir: dir.to_path_buf(),
        });
    }
    let presets: Vec<&str> = magdamp_scenario::PRESETS.iter().map(|p| p.name).collect();
    Err(r.bad(
        &["base".to_string()],
        format!(
            "\"{name}\" is neither a scenario file (looked for {}) nor a preset ({})",
            path.display(),
            presets.join(", ")
        ),
    ))
}

/// Sets `value` at `path` in `table`, creating sections on the way. A path through a value that
/// is not a table is an error naming the key.
pub(crate) fn set_path(
    table: &mut Table,
    path: &[String],
    value: Value,
) -> std::result::Result<(), String> {
    let Some((last, parents)) = path.split_last() else {
        return Err("an empty key".into());
    };
    let mut t = table;
    for (i, p) in parents.iter().enumerate() {
        let entry = t
            .entry(p.clone())
            .or_insert_with(|| Value::Table(Table::new()));
        t = match entry {
            Value::Table(sub) => sub,
            other => {
                return Err(format!(
                    "{} is {}, not a section",
                    path[..=i].join("."),
                    type_name(other)
                ))
            }
        };
    }
    t.insert(last.clone(), value);
    Ok(())
}
