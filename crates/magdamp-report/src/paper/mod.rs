//! `magdamp paper`: the paper's studies redone from the embedded presets, each a figure (SVG, PNG),
//! a CSV table where it has numbers, and a few sentences, gathered into `report.html` and
//! `report.md`.

mod components;
mod design;
mod design_targets;
mod excitation;
mod response;
mod statistics;

use crate::plot::{Figure, FigureFiles, PlotError};
use magdamp_core::sim::{Row, Scenario, TimeSeries};
use magdamp_core::{ModelError, Summary};
use magdamp_scenario::ScenarioError;
use std::path::{Path, PathBuf};

pub use crate::report::write_report;

/// How thoroughly the studies run.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperSettings {
    /// Road seeds of the Monte Carlo study (the paper's headline claims), from `first_seed`.
    pub seeds: u64,
    /// First road seed.
    pub first_seed: u64,
    /// Road seeds per cell of the design map.
    pub design_seeds: u64,
    /// Coil turns of the design map's columns.
    pub design_turns: Vec<f64>,
    /// Static gaps of the design map's rows, m.
    pub design_gaps: Vec<f64>,
    /// Simulated time of every closed-loop run, s (the paper: 10 s).
    pub duration: f64,
    /// Length of the generated ISO 8608 profiles whose PSD is checked, s.
    pub road_duration: f64,
    /// The command line that asked for the study, printed in the report's footer.
    pub command: String,
}

impl Default for PaperSettings {
    /// The full study: 50 seeds, a 7 × 5 design map with 8 seeds per cell, 10-s runs.
    fn default() -> Self {
        PaperSettings {
            seeds: 50,
            first_seed: 1,
            design_seeds: 8,
            design_turns: vec![100.0, 300.0, 1000.0, 2000.0, 4000.0, 7000.0, 10000.0],
            design_gaps: vec![8e-3, 10e-3, 15e-3, 20e-3, 25e-3],
            duration: 10.0,
            road_duration: 600.0,
            command: "magdamp paper".into(),
        }
    }
}

impl PaperSettings {
    /// A reduced study for tests: 4 seeds, a 3 × 2 map with 2 seeds, 4-s runs.
    pub fn quick() -> PaperSettings {
        PaperSettings {
            seeds: 4,
            first_seed: 1,
            design_seeds: 2,
            design_turns: vec![100.0, 2000.0, 10000.0],
            design_gaps: vec![10e-3, 15e-3],
            duration: 4.0,
            road_duration: 120.0,
            command: "magdamp paper --quick".into(),
        }
    }

    /// Checks the settings, naming the offending one.
    pub fn validate(&self) -> Result<(), ReportError> {
        let bad = |what: &str, why: &str| Err(ReportError::Settings(format!("{what}: {why}")));
        if self.seeds < 2 {
            return bad("seeds", "at least 2 are needed for a confidence interval");
        }
        if self.design_seeds < 1 {
            return bad("design seeds", "at least 1");
        }
        if self.design_turns.is_empty() || self.design_turns.iter().any(|t| !(*t > 0.0)) {
            return bad("design turns", "a non-empty list of positive values");
        }
        if self.design_gaps.is_empty() || self.design_gaps.iter().any(|g| !(*g > 0.0)) {
            return bad("design gaps", "a non-empty list of positive values");
        }
        if !(self.duration >= 2.0 && self.duration.is_finite()) {
            return bad("duration", "at least 2 s (one metrics window)");
        }
        if !(self.road_duration >= 20.0 && self.road_duration.is_finite()) {
            return bad("road duration", "at least 20 s");
        }
        Ok(())
    }

    fn closed_loop_runs(&self) -> u64 {
        let design = (self.design_turns.len() * self.design_gaps.len()) as u64 * self.design_seeds;
        // time response (paper and bench presets) + constant voltage (5 voltages, two roads) + Monte Carlo + design map
        // + the two designed dampers on two roads against their passive twins and the paper's car.
        4 + 10 + 2 * self.seeds + 2 * design + 12 * self.seeds
    }
}

/// Why the study failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A preset or scenario was rejected.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A run was rejected or diverged.
    #[error("{context}: {source}")]
    Model {
        /// Which run.
        context: String,
        /// The model's error.
        source: ModelError,
    },
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A file could not be written.
    #[error("cannot write {path}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Bad settings.
    #[error("paper settings: {0}")]
    Settings(String),
}

/// Where the study reports how far it has come (runs done of the total).
pub trait Progress: Sync {
    /// The total number of steps.
    fn set_length(&self, total: u64);
    /// `n` more steps done.
    fn inc(&self, n: u64);
    /// What is running now.
    fn message(&self, message: &str);
}

/// Reports nothing.
pub struct NoProgress;

impl Progress for NoProgress {
    fn set_length(&self, _: u64) {}
    fn inc(&self, _: u64) {}
    fn message(&self, _: &str) {}
}

/// A table cell: text, or a number shown with `decimals` digits in the report and in full in the
/// CSV.
#[derive(Clone, Debug, PartialEq)]
pub enum Cell {
    /// Text.
    Text(String),
    /// A number and the decimals shown in the report.
    Num(f64, usize),
}

impl Cell {
    /// The report's rendering.
    pub fn shown(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Num(v, _) if !v.is_finite() => "–".to_string(),
            Cell::Num(v, d) => {
                let s = format!("{v:.d$}", d = *d);
                // A value that rounds to zero is shown without a sign.
                if s.trim_start_matches('-')
                    .chars()
                    .all(|c| c == '0' || c == '.')
                {
                    s.trim_start_matches('-').to_string()
                } else {
                    s
                }
            }
        }
    }

    /// The CSV's rendering.
    pub fn csv(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Num(v, _) if !v.is_finite() => String::new(),
            Cell::Num(v, _) => format!("{v}"),
        }
    }
}

/// A table of a study, written as `DIR/<id>.csv` and shown in the report.
#[derive(Clone, Debug)]
pub struct Table {
    /// File stem.
    pub id: String,
    /// Caption.
    pub caption: String,
    /// Column headers (with units).
    pub header: Vec<String>,
    /// Rows.
    pub rows: Vec<Vec<Cell>>,
}

/// One study's result.
#[derive(Clone, Debug)]
pub struct Study {
    /// Short id, e.g. `constant_voltage`.
    pub id: &'static str,
    /// Heading.
    pub title: String,
    /// The paper's figure, table or section it answers.
    pub answers: String,
    /// Figures.
    pub figures: Vec<Figure>,
    /// Tables.
    pub tables: Vec<Table>,
    /// What it shows, with its numbers (a short paragraph, Markdown).
    pub findings: String,
    /// The parameters and seeds used.
    pub parameters: String,
    /// The headline number for the closing summary.
    pub headline: String,
    /// A sentence for the report's Conclusions (Markdown), in the order of the studies; `None`
    /// for a study that adds none. A new study joins the conclusions by setting it.
    pub conclusion: Option<String>,
}

/// A study with its files written.
#[derive(Clone, Debug)]
pub struct WrittenStudy {
    /// The study.
    pub study: Study,
    /// Its figures' files, in order.
    pub figures: Vec<FigureFiles>,
    /// Its tables' CSV files, in order.
    pub tables: Vec<PathBuf>,
}

/// Runs every study and writes figures, tables and the two reports into `dir` (created).
pub fn run(
    settings: &PaperSettings,
    dir: &Path,
    progress: &dyn Progress,
) -> Result<Vec<WrittenStudy>, ReportError> {
    settings.validate()?;
    let paper = magdamp_scenario::load("paper")?;
    std::fs::create_dir_all(dir).map_err(|source| ReportError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let component_studies = 4;
    progress.set_length(settings.closed_loop_runs() + component_studies);
    let ctx = Context {
        settings,
        paper: with_duration(&paper, settings.duration),
        progress,
    };
    let mut studies = Vec::new();
    progress.message("magnet, stiffness and damper characteristics");
    studies.push(components::magnet_force(&ctx)?);
    studies.push(components::stiffness(&ctx)?);
    studies.push(components::damper(&ctx)?);
    progress.inc(3);
    progress.message("road excitation");
    studies.push(excitation::excitation(&ctx)?);
    progress.inc(1);
    progress.message("time response, Tables 6 and 7");
    studies.extend(response::time_response(&ctx)?);
    progress.message("constant-voltage runs (Fig. 18)");
    studies.push(response::constant_voltage(&ctx)?);
    progress.message(&format!("Monte Carlo over {} road seeds", settings.seeds));
    let monte_carlo = statistics::monte_carlo(&ctx)?;
    studies.push(monte_carlo.headline);
    studies.push(monte_carlo.comfort);
    progress.message("design map: coil turns × static gap");
    studies.push(design::design_map(&ctx)?);
    progress.message("the designed damper against the paper's targets");
    studies.push(design_targets::design_targets(&ctx)?);

    let mut written = Vec::new();
    for study in studies {
        let figures = study
            .figures
            .iter()
            .map(|f| f.save(dir))
            .collect::<Result<Vec<_>, _>>()?;
        let tables = study
            .tables
            .iter()
            .map(|t| write_table(dir, t))
            .collect::<Result<Vec<_>, _>>()?;
        written.push(WrittenStudy {
            study,
            figures,
            tables,
        });
    }
    write_manifest(dir, &written)?;
    write_report(dir, settings, &written)?;
    Ok(written)
}

/// What every study needs.
pub(crate) struct Context<'a> {
    pub settings: &'a PaperSettings,
    /// The `paper` preset with the settings' duration.
    pub paper: Scenario,
    pub progress: &'a dyn Progress,
}

impl Context<'_> {
    /// Runs `scenario`, keeping its rows.
    pub fn series(
        &self,
        scenario: &Scenario,
        what: &str,
    ) -> Result<(Summary, Vec<Row>), ReportError> {
        let mut rows = TimeSeries::default();
        let summary =
            magdamp_core::simulate(scenario, &mut rows).map_err(|source| ReportError::Model {
                context: what.to_string(),
                source,
            })?;
        self.progress.inc(1);
        Ok((summary, rows.rows))
    }
}

/// `scenario` with another duration.
pub(crate) fn with_duration(scenario: &Scenario, duration: f64) -> Scenario {
    let mut s = scenario.clone();
    s.simulation.duration = duration;
    s
}

/// `scenario` with another road seed.
pub(crate) fn with_seed(scenario: &Scenario, seed: u64) -> Scenario {
    let mut s = scenario.clone();
    s.simulation.seed = seed;
    s
}

/// `DIR/figures.json`: every figure's files and series, every table's CSV, per study.
fn write_manifest(dir: &Path, written: &[WrittenStudy]) -> Result<(), ReportError> {
    let studies: Vec<serde_json::Value> = written
        .iter()
        .map(|w| {
            serde_json::json!({
                "id": w.study.id,
                "title": w.study.title,
                "answers": w.study.answers,
                "headline": w.study.headline,
                "figures": w.figures,
                "tables": w.tables,
            })
        })
        .collect();
    let path = dir.join("figures.json");
    let text = serde_json::to_string_pretty(&studies).map_err(|e| ReportError::Io {
        path: path.clone(),
        source: std::io::Error::other(e),
    })?;
    std::fs::write(&path, text).map_err(|source| ReportError::Io { path, source })
}

fn write_table(dir: &Path, table: &Table) -> Result<PathBuf, ReportError> {
    let path = dir.join(format!("{}.csv", table.id));
    let io = |source: std::io::Error| ReportError::Io {
        path: path.clone(),
        source,
    };
    let mut w = csv::Writer::from_writer(Vec::new());
    let csv_err = |e: csv::Error| io(std::io::Error::other(e));
    w.write_record(&table.header).map_err(csv_err)?;
    for row in &table.rows {
        w.write_record(row.iter().map(Cell::csv)).map_err(csv_err)?;
    }
    let bytes = w
        .into_inner()
        .map_err(|e| io(std::io::Error::other(e.to_string())))?;
    std::fs::write(&path, bytes).map_err(io)?;
    Ok(path)
}

/// Column of `rows` as a vector.
pub(crate) fn column(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<f64> {
    rows.iter().map(f).collect()
}

/// `(t, f(row))` points.
pub(crate) fn trace(rows: &[Row], f: impl Fn(&Row) -> f64) -> Vec<(f64, f64)> {
    rows.iter().map(|r| (r.t_s, f(r))).collect()
}

/// A reduction in per cent, `100 (|passive| − |semi-active|) / |passive|` (positive is better),
/// as the report prints it.
pub(crate) fn pct(v: f64) -> String {
    format!("{v:.2} %")
}
