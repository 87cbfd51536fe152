//! Figures for papers: line charts in one or more panels and heat maps, each written as SVG and PNG
//! with the same layout (plotters). One palette for the whole project, so passive is always the
//! same colour, semi-active always another.

use plotters::coord::ranged1d::{AsRangedCoord, ValueFormatter};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::FontStyle;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::Once;

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// Drawing failed (plotters).
    #[error("figure {figure}: {message}")]
    Draw {
        /// Figure id.
        figure: String,
        /// What plotters reported.
        message: String,
    },
    /// A series has no finite point, or a log axis a non-positive value.
    #[error("figure {figure}: {message}")]
    Data {
        /// Figure id.
        figure: String,
        /// What is wrong.
        message: String,
    },
}

/// Passive suspension, in every figure.
pub const PASSIVE: RGBColor = RGBColor(90, 90, 90);
/// Semi-active (controlled) suspension, in every figure.
pub const SEMI_ACTIVE: RGBColor = RGBColor(214, 39, 40);
/// A reference curve (the paper's form, a standard's line).
pub const REFERENCE: RGBColor = RGBColor(31, 119, 180);
/// Further series, in order.
pub const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

const FONT: &str = "sans-serif";
static FONT_ONCE: Once = Once::new();

/// Registers the embedded DejaVu Sans, so PNGs render the same on a machine without fonts.
fn register_font() {
    FONT_ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        // The embedded file is a valid TrueType font; failure would be a build defect.
        if plotters::style::register_font(FONT, FontStyle::Normal, bytes).is_err() {
            panic!("embedded DejaVuSans.ttf is not a valid font");
        }
    });
}

/// Axis scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Scale {
    /// Linear.
    Linear,
    /// Base-10 logarithmic.
    Log,
}

/// One axis.
#[derive(Clone, Debug)]
pub struct Axis {
    /// Label with unit, e.g. "coil voltage (V)".
    pub label: String,
    /// Scale.
    pub scale: Scale,
    /// Fixed range; `None` fits the data with a margin.
    pub range: Option<(f64, f64)>,
}

impl Axis {
    /// A linear axis fitted to the data.
    pub fn linear(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            scale: Scale::Linear,
            range: None,
        }
    }

    /// A logarithmic axis fitted to the data.
    pub fn log(label: impl Into<String>) -> Axis {
        Axis {
            label: label.into(),
            scale: Scale::Log,
            range: None,
        }
    }

    /// The same axis with a fixed range.
    pub fn range(mut self, lo: f64, hi: f64) -> Axis {
        self.range = Some((lo, hi));
        self
    }
}

/// How a series is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Style {
    /// A solid line.
    Line,
    /// A dashed line.
    Dashed,
    /// Markers only.
    Points,
    /// Markers with vertical error bars: points are `(x, mean)` and `bars` holds `(low, high)`.
    ErrorBars,
}

/// One data series.
#[derive(Clone, Debug)]
pub struct Series {
    /// Legend entry; empty for none.
    pub label: String,
    /// `(x, y)` points; non-finite ones are skipped.
    pub points: Vec<(f64, f64)>,
    /// Colour.
    pub color: RGBColor,
    /// Drawing style.
    pub style: Style,
    /// Error-bar limits for [`Style::ErrorBars`], one per point.
    pub bars: Vec<(f64, f64)>,
}

impl Series {
    /// A solid line.
    pub fn line(label: impl Into<String>, color: RGBColor, points: Vec<(f64, f64)>) -> Series {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::Line,
            bars: Vec::new(),
        }
    }

    /// The same series drawn with another style.
    pub fn styled(mut self, style: Style) -> Series {
        self.style = style;
        self
    }

    /// Markers at `(x, mean)` with bars from `low` to `high`.
    pub fn error_bars(
        label: impl Into<String>,
        color: RGBColor,
        points: Vec<(f64, f64)>,
        bars: Vec<(f64, f64)>,
    ) -> Series {
        Series {
            label: label.into(),
            points,
            color,
            style: Style::ErrorBars,
            bars,
        }
    }
}

/// Where a panel's legend goes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Legend {
    /// Upper right.
    UpperRight,
    /// Upper left.
    UpperLeft,
    /// Lower right.
    LowerRight,
    /// Lower left.
    LowerLeft,
}

/// One chart of a figure.
#[derive(Clone, Debug)]
pub struct Panel {
    /// Panel title (short).
    pub title: String,
    /// Horizontal axis.
    pub x: Axis,
    /// Vertical axis.
    pub y: Axis,
    /// The data.
    pub series: Vec<Series>,
    /// Legend position.
    pub legend: Legend,
}

impl Panel {
    /// A panel with the legend upper right.
    pub fn new(title: impl Into<String>, x: Axis, y: Axis, series: Vec<Series>) -> Panel {
        Panel {
            title: title.into(),
            x,
            y,
            series,
            legend: Legend::UpperRight,
        }
    }

    /// The same panel with its legend elsewhere.
    pub fn legend(mut self, legend: Legend) -> Panel {
        self.legend = legend;
        self
    }
}

/// A heat map over a grid: `values[j][i]` at `(x_values[i], y_values[j])`; `None` cells are drawn
/// grey and labelled with `missing_label`.
#[derive(Clone, Debug)]
pub struct HeatMap {
    /// Panel title.
    pub title: String,
    /// Horizontal axis label.
    pub x_label: String,
    /// Vertical axis label.
    pub y_label: String,
    /// Column values (labels of the cells).
    pub x_values: Vec<f64>,
    /// Row values.
    pub y_values: Vec<f64>,
    /// Cell values, row by row.
    pub values: Vec<Vec<Option<f64>>>,
    /// Colour-bar label with unit.
    pub value_label: String,
    /// Cells to outline (e.g. those meeting a target), `(i, j)`.
    pub outlined: Vec<(usize, usize)>,
    /// A cell to mark with a label, `(i, j, text)`.
    pub marks: Vec<(usize, usize, String)>,
    /// Colour range; values outside take the end colours (their numbers are still printed).
    /// `None` spans the data.
    pub color_range: Option<(f64, f64)>,
}

/// What a figure is made of.
#[derive(Clone, Debug)]
pub enum Content {
    /// Line charts laid out in `columns` columns.
    Panels {
        /// The charts, row-major.
        panels: Vec<Panel>,
        /// Columns of the layout.
        columns: usize,
    },
    /// Heat maps side by side.
    HeatMaps(Vec<HeatMap>),
}

/// A figure: an id (its file name), a title and its content.
#[derive(Clone, Debug)]
pub struct Figure {
    /// File stem, e.g. `fig18_constant_voltage`.
    pub id: String,
    /// Title drawn above the panels.
    pub title: String,
    /// The charts.
    pub content: Content,
}

/// The files a figure was written to.
#[derive(Clone, Debug, serde::Serialize)]
pub struct FigureFiles {
    /// The SVG.
    pub svg: PathBuf,
    /// The PNG.
    pub png: PathBuf,
    /// Number of data series drawn (over all panels; a heat map counts as one).
    pub series: usize,
    /// Their legend entries (empty for unlabelled series).
    pub labels: Vec<String>,
}

const TITLE_HEIGHT: u32 = 44;

/// Pixel size of one panel in a layout of `columns` columns (one column gets a wide panel).
fn panel_size(columns: usize) -> (u32, u32) {
    match columns {
        1 => (1100, 400),
        2 => (640, 440),
        _ => (560, 420),
    }
}

impl Figure {
    /// A figure of line-chart panels.
    pub fn panels(
        id: impl Into<String>,
        title: impl Into<String>,
        columns: usize,
        panels: Vec<Panel>,
    ) -> Figure {
        Figure {
            id: id.into(),
            title: title.into(),
            content: Content::Panels {
                panels,
                columns: columns.max(1),
            },
        }
    }

    /// Pixel size.
    pub fn size(&self) -> (u32, u32) {
        let (cols, rows) = self.grid();
        let (w, h) = panel_size(cols);
        (w * cols as u32, h * rows as u32 + TITLE_HEIGHT)
    }

    fn grid(&self) -> (usize, usize) {
        match &self.content {
            Content::Panels { panels, columns } => {
                let cols = (*columns).min(panels.len()).max(1);
                (cols, panels.len().div_ceil(cols).max(1))
            }
            Content::HeatMaps(maps) => (maps.len().max(1), 1),
        }
    }

    /// Number of data series.
    pub fn series_count(&self) -> usize {
        self.series_labels().len()
    }

    /// The series' legend entries (a heat map: its title), in drawing order; unlabelled
    /// series as empty strings.
    pub fn series_labels(&self) -> Vec<String> {
        match &self.content {
            Content::Panels { panels, .. } => panels
                .iter()
                .flat_map(|p| p.series.iter().map(|s| s.label.clone()))
                .collect(),
            Content::HeatMaps(maps) => maps.iter().map(|m| m.title.clone()).collect(),
        }
    }

    /// Writes `DIR/<id>.svg` and `DIR/<id>.png`.
    pub fn save(&self, dir: &Path) -> Result<FigureFiles, PlotError> {
        self.check()?;
        register_font();
        let size = self.size();
        let svg = dir.join(format!("{}.svg", self.id));
        let png = dir.join(format!("{}.png", self.id));
        {
            let root = SVGBackend::new(&svg, size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.draw_error(e))?;
        }
        {
            let root = BitMapBackend::new(&png, size).into_drawing_area();
            self.draw(&root)?;
            root.present().map_err(|e| self.draw_error(e))?;
        }
        Ok(FigureFiles {
            svg,
            png,
            series: self.series_count(),
            labels: self.series_labels(),
        })
    }

    fn draw_error(&self, e: impl std::fmt::Display) -> PlotError {
        PlotError::Draw {
            figure: self.id.clone(),
            message: e.to_string(),
        }
    }

    fn data_error(&self, message: String) -> PlotError {
        PlotError::Data {
            figure: self.id.clone(),
            message,
        }
    }

    /// Every series has a finite point, log axes only positive values.
    fn check(&self) -> Result<(), PlotError> {
        let Content::Panels { panels, .. } = &self.content else {
            return Ok(());
        };
        for p in panels {
            for s in &p.series {
                let finite = s
                    .points
                    .iter()
                    .filter(|(x, y)| x.is_finite() && y.is_finite())
                    .count();
                if finite == 0 {
                    return Err(self.data_error(format!(
                        "panel '{}': series '{}' has no finite point",
                        p.title, s.label
                    )));
                }
            }
        }
        Ok(())
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(|e| self.draw_error(e))?;
        let body = root
            .titled(&self.title, (FONT, 24))
            .map_err(|e| self.draw_error(e))?;
        let (cols, rows) = self.grid();
        let areas = body.split_evenly((rows, cols));
        match &self.content {
            Content::Panels { panels, .. } => {
                for (panel, area) in panels.iter().zip(&areas) {
                    self.draw_panel(area, panel)?;
                }
            }
            Content::HeatMaps(maps) => {
                for (map, area) in maps.iter().zip(&areas) {
                    self.draw_heat_map(area, map)?;
                }
            }
        }
        Ok(())
    }

    fn draw_panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &Panel,
    ) -> Result<(), PlotError> {
        let xr = fit(
            &panel.x,
            panel
                .series
                .iter()
                .flat_map(|s| s.points.iter().map(|p| p.0)),
        );
        let ys = panel.series.iter().flat_map(|s| {
            s.points
                .iter()
                .map(|p| p.1)
                .chain(s.bars.iter().flat_map(|b| [b.0, b.1]))
        });
        let yr = fit(&panel.y, ys);
        let (xr, yr) = match (xr, yr) {
            (Some(x), Some(y)) => (x, y),
            _ => {
                return Err(self.data_error(format!(
                    "panel '{}': no finite data (log axes need positive values)",
                    panel.title
                )))
            }
        };
        // On a linear axis a tick within 1e-9 of the span from zero is zero (rounding).
        let zero = (1e-9 * (xr.end - xr.start), 1e-9 * (yr.end - yr.start));
        match (panel.x.scale, panel.y.scale) {
            (Scale::Linear, Scale::Linear) => self.chart(area, panel, xr, yr, zero),
            (Scale::Log, Scale::Linear) => {
                self.chart(area, panel, xr.log_scale(), yr, (0.0, zero.1))
            }
            (Scale::Linear, Scale::Log) => {
                self.chart(area, panel, xr, yr.log_scale(), (zero.0, 0.0))
            }
            (Scale::Log, Scale::Log) => {
                self.chart(area, panel, xr.log_scale(), yr.log_scale(), (0.0, 0.0))
            }
        }
    }

    fn chart<DB, X, Y>(
        &self,
        area: &DrawingArea<DB, Shift>,
        panel: &Panel,
        xr: X,
        yr: Y,
        (x_zero, y_zero): (f64, f64),
    ) -> Result<(), PlotError>
    where
        DB: DrawingBackend,
        X: AsRangedCoord<Value = f64>,
        Y: AsRangedCoord<Value = f64>,
        X::CoordDescType: ValueFormatter<f64>,
        Y::CoordDescType: ValueFormatter<f64>,
    {
        let err = |e: &dyn std::fmt::Display| self.draw_error(e);
        let mut chart = ChartBuilder::on(area)
            .caption(&panel.title, (FONT, 18))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(xr, yr)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(&panel.x.label)
            .y_desc(&panel.y.label)
            .label_style((FONT, 14))
            .axis_desc_style((FONT, 16))
            .x_labels(8)
            .y_labels(8)
            .x_label_formatter(&|v| tick(if v.abs() < x_zero { 0.0 } else { *v }))
            .y_label_formatter(&|v| tick(if v.abs() < y_zero { 0.0 } else { *v }))
            .light_line_style(RGBColor(235, 235, 235))
            .bold_line_style(RGBColor(215, 215, 215))
            .draw()
            .map_err(|e| err(&e))?;
        let log_x = panel.x.scale == Scale::Log;
        let log_y = panel.y.scale == Scale::Log;
        for s in &panel.series {
            let color = s.color;
            let points: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|&(x, y)| {
                    x.is_finite() && y.is_finite() && (!log_x || x > 0.0) && (!log_y || y > 0.0)
                })
                .collect();
            let stroke = color.stroke_width(2);
            let drawn = match s.style {
                Style::Line => chart
                    .draw_series(LineSeries::new(points, stroke))
                    .map_err(|e| err(&e))?,
                Style::Dashed => chart
                    .draw_series(DashedLineSeries::new(points, 8, 5, stroke))
                    .map_err(|e| err(&e))?,
                Style::Points => chart
                    .draw_series(points.iter().map(|&p| Circle::new(p, 4, color.filled())))
                    .map_err(|e| err(&e))?,
                Style::ErrorBars => chart
                    .draw_series(s.points.iter().zip(&s.bars).map(|(&(x, m), &(lo, hi))| {
                        ErrorBar::new_vertical(x, lo, m, hi, color.stroke_width(2), 10)
                    }))
                    .map_err(|e| err(&e))?,
            };
            if s.label.is_empty() {
                continue;
            }
            let drawn = drawn.label(&s.label);
            if matches!(s.style, Style::Points | Style::ErrorBars) {
                drawn.legend(move |(x, y)| Circle::new((x + 11, y), 4, color.filled()));
            } else {
                drawn.legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 22, y)], color.stroke_width(2))
                });
            }
        }
        let position = match panel.legend {
            Legend::UpperRight => SeriesLabelPosition::UpperRight,
            Legend::UpperLeft => SeriesLabelPosition::UpperLeft,
            Legend::LowerRight => SeriesLabelPosition::LowerRight,
            Legend::LowerLeft => SeriesLabelPosition::LowerLeft,
        };
        chart
            .configure_series_labels()
            .position(position)
            .label_font((FONT, 14))
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(160, 160, 160))
            .draw()
            .map_err(|e| err(&e))?;
        Ok(())
    }

    fn draw_heat_map<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        map: &HeatMap,
    ) -> Result<(), PlotError> {
        let err = |e: &dyn std::fmt::Display| self.draw_error(e);
        let (nx, ny) = (map.x_values.len(), map.y_values.len());
        let finite: Vec<f64> = map.values.iter().flatten().flatten().copied().collect();
        let (lo, hi) = finite
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
                (a.min(v), b.max(v))
            });
        let (lo, hi) = match map.color_range {
            Some(range) => range,
            None if lo.is_finite() && hi > lo => (lo, hi),
            None => (lo.min(0.0) - 1.0, hi.max(0.0) + 1.0),
        };
        let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 110);
        let mut chart = ChartBuilder::on(&plot)
            .caption(&map.title, (FONT, 18))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(0.0..nx as f64, 0.0..ny as f64)
            .map_err(|e| err(&e))?;
        let xs = map.x_values.clone();
        let ys = map.y_values.clone();
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc(&map.x_label)
            .y_desc(&map.y_label)
            .label_style((FONT, 13))
            .axis_desc_style((FONT, 16))
            .x_labels(nx * 2 + 1)
            .y_labels(ny * 2 + 1)
            .x_label_formatter(&|v| cell_label(*v, &xs))
            .y_label_formatter(&|v| cell_label(*v, &ys))
            .draw()
            .map_err(|e| err(&e))?;
        let color_of = |v: f64| ViridisRGB::get_color_normalized(v.clamp(lo, hi), lo, hi);
        for (j, row) in map.values.iter().enumerate() {
            for (i, v) in row.iter().enumerate() {
                let (x0, y0) = (i as f64, j as f64);
                let fill = match v {
                    Some(v) => color_of(*v).filled(),
                    None => RGBColor(200, 200, 200).filled(),
                };
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [(x0, y0), (x0 + 1.0, y0 + 1.0)],
                        fill,
                    )))
                    .map_err(|e| err(&e))?;
                let text = match v {
                    Some(v) => format!("{v:.1}"),
                    None => "unstable".to_string(),
                };
                let dark = v.is_some_and(|v| (v.clamp(lo, hi) - lo) / (hi - lo) < 0.55);
                let color = if dark { WHITE } else { BLACK };
                chart
                    .draw_series(std::iter::once(Text::new(
                        text,
                        (x0 + 0.5, y0 + 0.5),
                        (FONT, 12)
                            .into_font()
                            .color(&color)
                            .pos(text_anchor_center()),
                    )))
                    .map_err(|e| err(&e))?;
            }
        }
        for &(i, j) in &map.outlined {
            let (x0, y0) = (i as f64, j as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0 + 0.04, y0 + 0.04), (x0 + 0.96, y0 + 0.96)],
                    RGBColor(255, 255, 255).stroke_width(3),
                )))
                .map_err(|e| err(&e))?;
        }
        for (i, j, label) in &map.marks {
            let (x0, y0) = (*i as f64, *j as f64);
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(x0 + 0.02, y0 + 0.02), (x0 + 0.98, y0 + 0.98)],
                    SEMI_ACTIVE.stroke_width(4),
                )))
                .map_err(|e| err(&e))?;
            chart
                .draw_series(std::iter::once(Text::new(
                    label.clone(),
                    (x0 + 0.5, y0 + 0.18),
                    (FONT, 12)
                        .into_font()
                        .color(&SEMI_ACTIVE)
                        .pos(text_anchor_center()),
                )))
                .map_err(|e| err(&e))?;
        }
        // Colour bar.
        let mut scale = ChartBuilder::on(&bar)
            .margin_top(40)
            .margin_bottom(60)
            .margin_right(8)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..1.0, lo..hi)
            .map_err(|e| err(&e))?;
        scale
            .configure_mesh()
            .disable_mesh()
            .disable_x_axis()
            .y_desc(&map.value_label)
            .label_style((FONT, 12))
            .axis_desc_style((FONT, 14))
            .y_label_formatter(&|v| tick(*v))
            .draw()
            .map_err(|e| err(&e))?;
        let steps = 64;
        scale
            .draw_series((0..steps).map(|k| {
                let a = lo + (hi - lo) * k as f64 / steps as f64;
                let b = lo + (hi - lo) * (k + 1) as f64 / steps as f64;
                Rectangle::new([(0.0, a), (1.0, b)], color_of(0.5 * (a + b)).filled())
            }))
            .map_err(|e| err(&e))?;
        Ok(())
    }
}

fn text_anchor_center() -> plotters::style::text_anchor::Pos {
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    Pos::new(HPos::Center, VPos::Center)
}

/// The value of the cell whose centre is at `v` (labels only at centres).
fn cell_label(v: f64, values: &[f64]) -> String {
    let i = v - 0.5;
    if (i - i.round()).abs() > 1e-6 || i < -1e-6 {
        return String::new();
    }
    values
        .get(i.round() as usize)
        .map(|x| tick(*x))
        .unwrap_or_default()
}

/// A short tick label: up to 4 significant digits, no trailing zeros, engineering-friendly.
pub fn tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}");
    }
    let digits = (3 - a.log10().floor() as i32).clamp(0, 6) as usize;
    let s = format!("{v:.digits$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// The axis range: the fixed one, or the data's with a 4 % margin (log: a factor).
fn fit(axis: &Axis, values: impl Iterator<Item = f64>) -> Option<Range<f64>> {
    if let Some((lo, hi)) = axis.range {
        return Some(lo..hi);
    }
    let log = axis.scale == Scale::Log;
    let (lo, hi) = values
        .filter(|v| v.is_finite() && (!log || *v > 0.0))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    if !lo.is_finite() {
        return None;
    }
    Some(if log {
        if hi > lo {
            lo / 1.15..hi * 1.15
        } else {
            lo / 2.0..hi * 2.0
        }
    } else if hi > lo {
        let m = 0.04 * (hi - lo);
        lo - m..hi + m
    } else {
        let m = lo.abs().max(1.0) * 0.1;
        lo - m..hi + m
    })
}
