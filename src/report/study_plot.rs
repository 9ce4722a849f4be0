//! The two SVG figures of `edgas study`.
//!
//! [`study_svg`] draws the estimates (mean ± standard error) of every
//! configuration, one panel per quantity, against a grid variable or side
//! by side as categories; [`curves_svg`] draws the mean cooling curves
//! T/T0(t) with ±1 standard-error bands and, below, their ratios to the
//! first rule's curve on an axis of their own.
//!
//! Every axis carries round, labelled ticks from [`super::ticks`] (at least
//! three, however narrow the data: a range is padded by 6 % of its span,
//! an all-equal one by 5 % of its value) and a description. Non-finite
//! entries are skipped, and on a log axis so are non-positive ones.

use plotters::coord::Shift;
use plotters::element::DashedPathElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::ticked::Ticked;
use super::ticks::{linear_ticks, log_tick_label, log_ticks, tick_label, tick_step};
use crate::{Error, Result};

/// One estimate with its standard error: at grid value `x`, `mean ± se`
/// (in the units of the panel's y axis).
#[derive(Clone, Debug, PartialEq)]
pub struct ErrorPoint {
    /// The grid value (units of the grid axis; ignored on a category axis).
    pub x: f64,
    /// The mean over replicas.
    pub mean: f64,
    /// Its standard error (a negative one counts as its magnitude, a
    /// non-finite one as none).
    pub se: f64,
}

/// One series (one rule × method), points in grid order.
#[derive(Clone, Debug, PartialEq)]
pub struct EstimateSeries {
    /// The legend and category label, e.g. `"geometric · event-driven"`.
    pub label: String,
    /// The estimates, in grid order.
    pub points: Vec<ErrorPoint>,
}

/// One panel: e.g. "cooling rate γ0 (1/s)" or "cooling per collision ζ0".
#[derive(Clone, Debug, PartialEq)]
pub struct EstimatePanel {
    /// The y axis description, with its units.
    pub y_label: String,
    /// The series; a series keeps its colour and marker across panels by
    /// its label.
    pub series: Vec<EstimateSeries>,
    /// Theory lines, (label, points (x, y)), drawn dashed.
    pub theory: Vec<(String, Vec<(f64, f64)>)>,
}

/// The x axis of study.svg.
#[derive(Clone, Debug, PartialEq)]
pub enum StudyAxis {
    /// A grid variable: its description with units, and whether the axis
    /// is logarithmic.
    Grid {
        /// The axis description, e.g. `"temperature T0 (J)"`.
        label: String,
        /// A log axis (non-positive grid values are then skipped).
        log: bool,
    },
    /// No grid variable (a one-point grid): the series side by side as
    /// categories, one marker with error bar each (the series' first point
    /// with a finite mean), and each theory line's points (k, y) as a
    /// short dashed horizontal line at category k (the k-th series label)
    /// and height y.
    Categories,
}

/// A curve with a standard-error band, on a common time grid.
///
/// Entries are paired by index up to the shorter of `x` and `mean`; a
/// missing or non-finite `se` counts as zero, and a point whose `x` or
/// `mean` is not finite breaks the curve there.
#[derive(Clone, Debug, PartialEq)]
pub struct Band {
    /// The legend label; a ratio band whose label equals a curve's takes
    /// that curve's colour.
    pub label: String,
    /// The abscissae (units of the x axis description).
    pub x: Vec<f64>,
    /// The mean over replicas.
    pub mean: Vec<f64>,
    /// Its standard error.
    pub se: Vec<f64>,
}

/// The series colours of every edgas plot: ten, so that the eight
/// configurations of a two-point study with two rules and two methods each
/// get their own.
pub const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(140, 86, 75),
];

/// The colours of theory lines.
const THEORY_COLORS: [RGBColor; 3] = [
    RGBColor(0, 0, 0),
    RGBColor(120, 120, 120),
    RGBColor(140, 86, 75),
];

const FONT: &str = "sans-serif";
/// Font sizes as plotters takes them (the SVG gets size / 1.24 px).
const TICK_FONT: f64 = 19.0;
const DESC_FONT: f64 = 21.0;
const LEGEND_FONT: f64 = 19.0;
const NOTE_FONT: f64 = 16.0;
/// Roughly the advance of one character of the tick font, in px.
const TICK_CHAR_PX: f64 = 8.3;
const LEGEND_CHAR_PX: f64 = 8.3;

/// The width of the plot column (panels); the legend column is to its right.
pub(crate) const PLOT_W: u32 = 900;
/// The height of one panel of study.svg.
pub(crate) const STUDY_PANEL_H: u32 = 380;
/// The heights of the two panels of curves.svg.
pub(crate) const CURVES_TOP_H: u32 = 440;
pub(crate) const CURVES_RATIO_H: u32 = 320;
const MARGIN: u32 = 16;
const LEFT_AREA: u32 = 96;
const BOTTOM_AREA: u32 = 62;
const CATEGORY_LINE_PX: i32 = 19;
const CATEGORY_LINES: usize = 3;
const LEGEND_ROW_PX: i32 = 28;

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
type Chart<'a, 'b> = ChartContext<'a, SVGBackend<'b>, Cartesian2d<Ticked, Ticked>>;
type DrawResult<T> = std::result::Result<T, Box<dyn std::error::Error>>;

/// study.svg: one panel per entry of `panels`, stacked, with the same x
/// axis (`axis`); in each, every series as markers with error bars
/// (mean ± se, in the panel's y units), joined by a thin line on a grid
/// axis and dodged a few pixels apart so that bars at one grid value do not
/// overlap; theory as dashed lines; and one legend, to the right, of every
/// series label and theory label.
///
/// Fails (an internal error) on no panels or if plotters fails.
pub fn study_svg(axis: &StudyAxis, panels: &[EstimatePanel]) -> Result<String> {
    if panels.is_empty() {
        return Err(Error::internal("study plot: no panels to draw"));
    }
    let labels = series_labels(panels);
    let mut legend: Vec<LegendEntry> = labels
        .iter()
        .enumerate()
        .map(|(i, label)| LegendEntry {
            label: label.clone(),
            mark: Mark::Estimate(i),
        })
        .collect();
    let mut theory_labels: Vec<&str> = Vec::new();
    for panel in panels {
        for (label, _) in &panel.theory {
            if !theory_labels.contains(&label.as_str()) {
                theory_labels.push(label);
            }
        }
    }
    legend.extend(
        theory_labels
            .iter()
            .enumerate()
            .map(|(i, label)| LegendEntry {
                label: label.to_string(),
                mark: Mark::Theory(THEORY_COLORS[i % THEORY_COLORS.len()]),
            }),
    );
    let notes = ["bars: mean ± 1 standard error".to_string()];
    let legend_w = legend_width(&legend, &notes);
    let panels_h = STUDY_PANEL_H * panels.len() as u32;
    let height = panels_h.max(legend_height(&legend, &notes));
    render((PLOT_W + legend_w, height), |root| {
        root.fill(&WHITE)?;
        let (plots, side) = root.split_horizontally(PLOT_W);
        let (plots, _) = plots.split_vertically(panels_h);
        let areas = plots.split_evenly((panels.len(), 1));
        let x = study_x_axis(axis, panels);
        for (panel, area) in panels.iter().zip(&areas) {
            draw_study_panel(root, area, axis, &x, panel, &labels, &theory_labels)?;
        }
        draw_legend(&side, &legend, &notes)
    })
    .map_err(|e| Error::internal(format!("study plot: {e}")))
}

/// curves.svg: the top panel draws each of `curves` as its mean T/T0
/// against the abscissa (`x_label`, e.g. "time t (s)") with a filled ±se
/// band; the bottom panel draws each of `ratios` (each rule's T divided
/// by the first rule's T, computed by the caller) the same way, on a
/// linear axis of its own that always includes 1 (drawn as a dashed
/// reference line), so that curves a few per cent apart are told apart.
/// Both panels share the x range. The top y axis is linear unless its
/// positive values span a factor of 30 or more, when it is logarithmic.
/// An empty `ratios` leaves out the bottom panel. A legend to the right
/// names every curve (and every ratio whose label is not a curve's).
///
/// Fails (an internal error) if plotters fails.
pub fn curves_svg(x_label: &str, curves: &[Band], ratios: &[Band]) -> Result<String> {
    let curve_labels: Vec<&str> = curves.iter().map(|c| c.label.as_str()).collect();
    let mut legend: Vec<LegendEntry> = curves
        .iter()
        .enumerate()
        .map(|(i, c)| LegendEntry {
            label: c.label.clone(),
            mark: Mark::Band(COLORS[i % COLORS.len()]),
        })
        .collect();
    let ratio_colors: Vec<RGBColor> = ratios
        .iter()
        .enumerate()
        .map(
            |(j, r)| match curve_labels.iter().position(|l| *l == r.label) {
                Some(i) => COLORS[i % COLORS.len()],
                None => COLORS[(curves.len() + j) % COLORS.len()],
            },
        )
        .collect();
    for (r, color) in ratios.iter().zip(&ratio_colors) {
        if !curve_labels.contains(&r.label.as_str()) {
            legend.push(LegendEntry {
                label: r.label.clone(),
                mark: Mark::Band(*color),
            });
        }
    }
    let notes = ["bands: mean ± 1 standard error".to_string()];
    let legend_w = legend_width(&legend, &notes);
    let panels_h = CURVES_TOP_H + if ratios.is_empty() { 0 } else { CURVES_RATIO_H };
    let height = panels_h.max(legend_height(&legend, &notes));
    render((PLOT_W + legend_w, height), |root| {
        root.fill(&WHITE)?;
        let (plots, side) = root.split_horizontally(PLOT_W);
        let (plots, _) = plots.split_vertically(panels_h);
        let x = Axis::from_values(
            curves
                .iter()
                .chain(ratios)
                .flat_map(|b| b.x.iter().copied()),
            false,
        );
        let top_values = curves.iter().flat_map(band_extent);
        let positive: Vec<f64> = top_values
            .clone()
            .filter(|v| v.is_finite() && *v > 0.0)
            .collect();
        let lo = positive.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = positive.iter().copied().fold(0.0, f64::max);
        let top_log = positive.len() >= 2 && lo > 0.0 && hi / lo >= 30.0;
        let y = Axis::from_values(top_values, top_log);
        let colors: Vec<RGBColor> = (0..curves.len())
            .map(|i| COLORS[i % COLORS.len()])
            .collect();
        if ratios.is_empty() {
            draw_band_panel(&plots, &x, &y, x_label, "T/T0", curves, &colors, None)?;
        } else {
            let (top, bottom) = plots.split_vertically(CURVES_TOP_H);
            draw_band_panel(&top, &x, &y, x_label, "T/T0", curves, &colors, None)?;
            let r = Axis::from_values(
                ratios
                    .iter()
                    .flat_map(band_extent)
                    .chain(std::iter::once(1.0)),
                false,
            );
            draw_band_panel(
                &bottom,
                &x,
                &r,
                x_label,
                "T / T(first rule)",
                ratios,
                &ratio_colors,
                Some(1.0),
            )?;
        }
        draw_legend(&side, &legend, &notes)
    })
    .map_err(|e| Error::internal(format!("curves plot: {e}")))
}

/// Render into an SVG string of `size` px with `draw`.
fn render(size: (u32, u32), draw: impl FnOnce(&Area<'_>) -> DrawResult<()>) -> DrawResult<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        draw(&root)?;
        root.present()?;
    }
    Ok(svg)
}

/// One axis: its range and ticks in plot coordinates (log10 of the value on
/// a log axis) and the tick labels.
#[derive(Debug)]
struct Axis {
    log: bool,
    lo: f64,
    hi: f64,
    ticks: Vec<(f64, String)>,
}

/// A value in the plot coordinates of a linear or log axis, if it has one.
fn to_coord(value: f64, log: bool) -> Option<f64> {
    if !value.is_finite() {
        None
    } else if log {
        (value > 0.0).then(|| value.log10())
    } else {
        Some(value)
    }
}

impl Axis {
    /// The axis that shows `values` (those it can: finite, and positive on
    /// a log axis), padded, with at least 3 round ticks.
    fn from_values(values: impl IntoIterator<Item = f64>, log: bool) -> Axis {
        let (mut lo, mut hi) = values
            .into_iter()
            .filter_map(|v| to_coord(v, log))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), c| {
                (a.min(c), b.max(c))
            });
        if lo > hi {
            (lo, hi) = (0.0, 1.0);
        }
        let span = hi - lo;
        let pad = if span > 1e-9 * lo.abs().max(hi.abs()) {
            0.06 * span
        } else if log {
            0.1
        } else if lo != 0.0 {
            0.05 * lo.abs()
        } else {
            0.5
        };
        lo -= pad;
        hi += pad;
        let ticks = if log {
            let values = log_ticks(10f64.powf(lo), 10f64.powf(hi));
            values
                .iter()
                .map(|&v| (v.log10(), log_tick_label(v, &values)))
                .collect()
        } else {
            let mut values = Vec::new();
            for target in 5..=9 {
                values = linear_ticks(lo, hi, target);
                if values.len() >= 3 {
                    break;
                }
            }
            let step = tick_step(&values);
            values.iter().map(|&v| (v, tick_label(v, step))).collect()
        };
        Axis { log, lo, hi, ticks }
    }

    /// The axis of `n` categories at 0, 1, …, n − 1, without ticks.
    fn categories(n: usize) -> Axis {
        Axis {
            log: false,
            lo: -0.5,
            hi: n.max(1) as f64 - 0.5,
            ticks: Vec::new(),
        }
    }

    fn coord(&self, value: f64) -> Option<f64> {
        to_coord(value, self.log)
    }

    fn contains(&self, c: f64) -> bool {
        c >= self.lo && c <= self.hi
    }

    fn spec(&self) -> Ticked {
        Ticked {
            lo: self.lo,
            hi: self.hi,
            ticks: self.ticks.iter().map(|t| t.0).collect(),
        }
    }

    /// The label of the tick nearest the plot coordinate `c`.
    fn label(&self, c: f64) -> String {
        self.ticks
            .iter()
            .min_by(|a, b| (a.0 - c).abs().total_cmp(&(b.0 - c).abs()))
            .map(|t| t.1.clone())
            .unwrap_or_default()
    }
}

/// A panel's chart on `area`, with its mesh (grid lines at the ticks,
/// tick labels, axis descriptions) drawn. `bottom` is the height of the
/// x label area.
fn chart<'a, 'b>(
    area: &'a Area<'b>,
    x: &Axis,
    y: &Axis,
    x_desc: &str,
    y_desc: &str,
    bottom: u32,
) -> DrawResult<Chart<'a, 'b>> {
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_right(MARGIN * 2)
        .x_label_area_size(bottom)
        .y_label_area_size(LEFT_AREA)
        .build_cartesian_2d(x.spec(), y.spec())?;
    let x_format = |c: &f64| x.label(*c);
    let y_format = |c: &f64| y.label(*c);
    let mut mesh = chart.configure_mesh();
    mesh.x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style((FONT, TICK_FONT))
        .axis_desc_style((FONT, DESC_FONT))
        .bold_line_style(RGBColor(222, 222, 222))
        .light_line_style(TRANSPARENT)
        .axis_style(BLACK.stroke_width(1))
        .y_desc(y_desc);
    if !x_desc.is_empty() {
        mesh.x_desc(x_desc);
    }
    mesh.draw()?;
    Ok(chart)
}

/// The series labels of all panels, in order of first appearance: a
/// label's index picks its colour and marker.
fn series_labels(panels: &[EstimatePanel]) -> Vec<String> {
    let mut labels: Vec<String> = Vec::new();
    for s in panels.iter().flat_map(|p| &p.series) {
        if !labels.contains(&s.label) {
            labels.push(s.label.clone());
        }
    }
    labels
}

/// The first point of a series with a finite mean (a category's estimate).
fn first_point(series: &EstimateSeries) -> Option<&ErrorPoint> {
    series.points.iter().find(|p| p.mean.is_finite())
}

/// A standard error as drawn: its magnitude, or none if not finite.
fn clean_se(se: f64) -> f64 {
    if se.is_finite() { se.abs() } else { 0.0 }
}

/// The points of a theory line on a category axis: (k, y) with k a
/// category index in [0, categories) and y finite.
fn category_points(
    points: &[(f64, f64)],
    categories: usize,
) -> impl Iterator<Item = (f64, f64)> + '_ {
    points.iter().copied().filter(move |&(k, y)| {
        y.is_finite() && k >= 0.0 && k.fract() == 0.0 && (k as usize) < categories
    })
}

/// The x axis of study.svg: the grid values of every series of every
/// panel (the theory's where there are none), or the categories.
fn study_x_axis(axis: &StudyAxis, panels: &[EstimatePanel]) -> Axis {
    match axis {
        StudyAxis::Categories => Axis::categories(series_labels(panels).len()),
        StudyAxis::Grid { log, .. } => {
            let grid: Vec<f64> = panels
                .iter()
                .flat_map(|p| &p.series)
                .flat_map(|s| &s.points)
                .filter(|p| p.mean.is_finite())
                .map(|p| p.x)
                .collect();
            let any = grid.iter().any(|&v| to_coord(v, *log).is_some());
            if any {
                Axis::from_values(grid, *log)
            } else {
                Axis::from_values(
                    panels
                        .iter()
                        .flat_map(|p| &p.theory)
                        .flat_map(|(_, pts)| pts.iter().map(|p| p.0)),
                    *log,
                )
            }
        }
    }
}

/// One panel of study.svg on `area` (`root` is the whole figure, for the
/// category labels drawn below the plot).
fn draw_study_panel(
    root: &Area<'_>,
    area: &Area<'_>,
    axis: &StudyAxis,
    x: &Axis,
    panel: &EstimatePanel,
    labels: &[String],
    theory_labels: &[&str],
) -> DrawResult<()> {
    let categories = matches!(axis, StudyAxis::Categories);
    // The y values to show: every mean ± se, and the theory inside the x range.
    let mut ys: Vec<f64> = Vec::new();
    for s in &panel.series {
        let points: Vec<&ErrorPoint> = if categories {
            first_point(s).into_iter().collect()
        } else {
            s.points.iter().filter(|p| x.coord(p.x).is_some()).collect()
        };
        for p in points {
            let se = clean_se(p.se);
            ys.extend([p.mean - se, p.mean + se]);
        }
    }
    for (_, pts) in &panel.theory {
        if categories {
            ys.extend(category_points(pts, labels.len()).map(|p| p.1));
        } else {
            ys.extend(
                pts.iter()
                    .filter(|p| x.coord(p.0).is_some_and(|c| x.contains(c)))
                    .map(|p| p.1),
            );
        }
    }
    let y = Axis::from_values(ys, false);
    let (x_desc, bottom) = match axis {
        StudyAxis::Grid { label, .. } => (label.as_str(), BOTTOM_AREA),
        StudyAxis::Categories => ("", 14 + CATEGORY_LINE_PX as u32 * CATEGORY_LINES as u32),
    };
    let mut chart = chart(area, x, &y, x_desc, &panel.y_label, bottom)?;
    let (plot_w, _) = chart.plotting_area().dim_in_pixel();
    let per_px = (x.hi - x.lo) / plot_w.max(1) as f64;

    // Theory first, under the estimates.
    for (label, pts) in &panel.theory {
        let k = theory_labels.iter().position(|l| l == label).unwrap_or(0);
        let style = THEORY_COLORS[k % THEORY_COLORS.len()].stroke_width(2);
        if categories {
            for (c, ty) in category_points(pts, labels.len()) {
                chart.draw_series(DashedLineSeries::new(
                    [(c - 0.38, ty), (c + 0.38, ty)],
                    7,
                    4,
                    style,
                ))?;
            }
        } else {
            let line: Vec<(f64, f64)> = pts
                .iter()
                .filter(|p| p.1.is_finite())
                .filter_map(|p| x.coord(p.0).map(|c| (c, p.1)))
                .filter(|p| x.contains(p.0))
                .collect();
            let line = if line.len() == 1 {
                let half = 20.0 * per_px;
                vec![(line[0].0 - half, line[0].1), (line[0].0 + half, line[0].1)]
            } else {
                line
            };
            chart.draw_series(DashedLineSeries::new(line, 7, 4, style))?;
        }
    }

    let n = panel.series.len();
    for (j, s) in panel.series.iter().enumerate() {
        let index = labels.iter().position(|l| *l == s.label).unwrap_or(j);
        let color = COLORS[index % COLORS.len()];
        let points: Vec<(f64, f64, f64)> = if categories {
            first_point(s)
                .map(|p| (index as f64, p.mean, clean_se(p.se)))
                .into_iter()
                .collect()
        } else {
            // Dodge the series a few pixels apart around each grid value.
            let dodge = (j as f64 - (n as f64 - 1.0) / 2.0) * 9.0 * per_px;
            s.points
                .iter()
                .filter(|p| p.mean.is_finite())
                .filter_map(|p| x.coord(p.x).map(|c| (c + dodge, p.mean, clean_se(p.se))))
                .collect()
        };
        if !categories && points.len() >= 2 {
            chart.draw_series(LineSeries::new(
                points.iter().map(|p| (p.0, p.1)),
                color.mix(0.6).stroke_width(1),
            ))?;
        }
        for &(px, mean, se) in &points {
            error_bar(chart.plotting_area(), (px, mean), se, color)?;
            marker(chart.plotting_area(), (px, mean), index, color)?;
        }
    }

    if categories {
        let slot_px = plot_w as f64 / labels.len().max(1) as f64;
        let max_chars = ((slot_px - 8.0) / TICK_CHAR_PX).floor().max(4.0) as usize;
        let style = TextStyle::from((FONT, TICK_FONT).into_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Top));
        for (i, label) in labels.iter().enumerate() {
            let (px, py) = chart.backend_coord(&(i as f64, y.lo));
            for (k, line) in wrap(label, max_chars, CATEGORY_LINES).iter().enumerate() {
                root.draw(&Text::new(
                    line.clone(),
                    (px, py + 10 + CATEGORY_LINE_PX * k as i32),
                    style.clone(),
                ))?;
            }
        }
    }
    Ok(())
}

/// Words of `label` in lines of at most `width` characters (a longer word
/// keeps a line of its own), at most `lines` lines (the last takes the rest).
fn wrap(label: &str, width: usize, lines: usize) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    for word in label.split_whitespace() {
        let full = out.len() >= lines;
        match out.last_mut() {
            Some(line) if full || line.chars().count() + 1 + word.chars().count() <= width => {
                line.push(' ');
                line.push_str(word);
            }
            _ => out.push(word.to_string()),
        }
    }
    out
}

/// A vertical error bar `at.1 ± se` with 10 px caps (none for se = 0).
fn error_bar<CT>(
    area: &DrawingArea<SVGBackend<'_>, CT>,
    at: (f64, f64),
    se: f64,
    color: RGBColor,
) -> DrawResult<()>
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    if se <= 0.0 {
        return Ok(());
    }
    let style = color.stroke_width(2);
    let (x, m) = at;
    area.draw(&PathElement::new(vec![(x, m - se), (x, m + se)], style))?;
    for end in [m - se, m + se] {
        area.draw(&(EmptyElement::at((x, end)) + PathElement::new(vec![(-5, 0), (5, 0)], style)))?;
    }
    Ok(())
}

/// The marker of series `index` at `at`: a filled circle, triangle,
/// square or diamond, in turn.
fn marker<C, CT>(
    area: &DrawingArea<SVGBackend<'_>, CT>,
    at: C,
    index: usize,
    color: RGBColor,
) -> DrawResult<()>
where
    C: Clone,
    CT: plotters::coord::CoordTranslate<From = C>,
{
    let fill = color.filled();
    let edge = WHITE.stroke_width(1);
    match index % 4 {
        0 => {
            area.draw(&(EmptyElement::at(at.clone()) + Circle::new((0, 0), 6, fill)))?;
            area.draw(&(EmptyElement::at(at) + Circle::new((0, 0), 6, edge)))?;
        }
        1 => {
            let shape = vec![(0, -8), (7, 5), (-7, 5)];
            area.draw(&(EmptyElement::at(at.clone()) + Polygon::new(shape.clone(), fill)))?;
            area.draw(
                &(EmptyElement::at(at)
                    + PathElement::new([shape.clone(), vec![shape[0]]].concat(), edge)),
            )?;
        }
        2 => {
            area.draw(&(EmptyElement::at(at.clone()) + Rectangle::new([(-6, -6), (6, 6)], fill)))?;
            area.draw(&(EmptyElement::at(at) + Rectangle::new([(-6, -6), (6, 6)], edge)))?;
        }
        _ => {
            let shape = vec![(0, -8), (7, 0), (0, 8), (-7, 0)];
            area.draw(&(EmptyElement::at(at.clone()) + Polygon::new(shape.clone(), fill)))?;
            area.draw(
                &(EmptyElement::at(at)
                    + PathElement::new([shape.clone(), vec![shape[0]]].concat(), edge)),
            )?;
        }
    }
    Ok(())
}

/// The values a band shows: mean ± se at every paired entry.
fn band_extent(band: &Band) -> impl Iterator<Item = f64> + Clone + '_ {
    band.x
        .iter()
        .zip(&band.mean)
        .enumerate()
        .filter(|(_, (x, m))| x.is_finite() && m.is_finite())
        .flat_map(move |(i, (_, &m))| {
            let se = clean_se(band.se.get(i).copied().unwrap_or(0.0));
            [m - se, m + se]
        })
}

/// The runs of consecutive drawable points of a band, each point
/// (x, mean, lower, upper) in plot coordinates.
fn band_segments(band: &Band, x: &Axis, y: &Axis) -> Vec<Vec<(f64, f64, f64, f64)>> {
    let mut segments = vec![Vec::new()];
    for (i, (&t, &m)) in band.x.iter().zip(&band.mean).enumerate() {
        let se = clean_se(band.se.get(i).copied().unwrap_or(0.0));
        match (x.coord(t), y.coord(m)) {
            (Some(xc), Some(mc)) => {
                let lower = y.coord(m - se).unwrap_or(y.lo).max(y.lo);
                let upper = y.coord(m + se).unwrap_or(mc);
                segments
                    .last_mut()
                    .expect("one segment")
                    .push((xc, mc, lower, upper));
            }
            _ => {
                if !segments.last().expect("one segment").is_empty() {
                    segments.push(Vec::new());
                }
            }
        }
    }
    segments.retain(|s| !s.is_empty());
    segments
}

/// One panel of curves.svg: every band's filled ±se area (alpha 0.25),
/// then every mean curve over them; a one-point run is drawn as a marker
/// with an error bar; `reference` adds a dashed grey line at that y.
#[allow(clippy::too_many_arguments)]
fn draw_band_panel(
    area: &Area<'_>,
    x: &Axis,
    y: &Axis,
    x_desc: &str,
    y_desc: &str,
    bands: &[Band],
    colors: &[RGBColor],
    reference: Option<f64>,
) -> DrawResult<()> {
    let mut chart = chart(area, x, y, x_desc, y_desc, BOTTOM_AREA)?;
    if let Some(r) = reference.and_then(|r| y.coord(r)) {
        chart.draw_series(DashedLineSeries::new(
            [(x.lo, r), (x.hi, r)],
            7,
            4,
            RGBColor(90, 90, 90).stroke_width(1),
        ))?;
    }
    let segments: Vec<_> = bands.iter().map(|b| band_segments(b, x, y)).collect();
    for (segs, color) in segments.iter().zip(colors) {
        for seg in segs.iter().filter(|s| s.len() >= 2) {
            let outline: Vec<(f64, f64)> = seg
                .iter()
                .map(|p| (p.0, p.3))
                .chain(seg.iter().rev().map(|p| (p.0, p.2)))
                .collect();
            chart.draw_series(std::iter::once(Polygon::new(
                outline,
                color.mix(0.25).filled(),
            )))?;
        }
    }
    for (segs, &color) in segments.iter().zip(colors) {
        for seg in segs {
            if seg.len() >= 2 {
                chart.draw_series(LineSeries::new(
                    seg.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))?;
            } else {
                let (xc, mc, lower, upper) = seg[0];
                let area = chart.plotting_area();
                if upper > lower {
                    let style = color.stroke_width(2);
                    area.draw(&PathElement::new(vec![(xc, lower), (xc, upper)], style))?;
                }
                area.draw(&(EmptyElement::at((xc, mc)) + Circle::new((0, 0), 5, color.filled())))?;
            }
        }
    }
    Ok(())
}

/// What a legend row shows before its label.
#[derive(Clone, Copy, Debug)]
enum Mark {
    /// The marker and error bar of the series with this index.
    Estimate(usize),
    /// A dashed theory line.
    Theory(RGBColor),
    /// A band with its mean line.
    Band(RGBColor),
}

#[derive(Clone, Debug)]
struct LegendEntry {
    label: String,
    mark: Mark,
}

/// The legend column's width: the longest label or note, within limits.
fn legend_width(entries: &[LegendEntry], notes: &[String]) -> u32 {
    let chars = entries
        .iter()
        .map(|e| e.label.chars().count())
        .chain(notes.iter().map(|n| n.chars().count() * 7 / 8))
        .max()
        .unwrap_or(0);
    (64.0 + LEGEND_CHAR_PX * chars as f64).clamp(180.0, 560.0) as u32
}

/// The first legend row's centre and the offset of the notes below the rows.
const LEGEND_TOP: i32 = MARGIN as i32 + 12;
const NOTE_GAP: i32 = 8;
const NOTE_ROW_PX: i32 = 22;

/// The height the legend takes (the figure grows to it if the panels are
/// shorter).
fn legend_height(entries: &[LegendEntry], notes: &[String]) -> u32 {
    let rows = LEGEND_ROW_PX * entries.len() as i32 + NOTE_ROW_PX * notes.len() as i32;
    (LEGEND_TOP + rows + NOTE_GAP + MARGIN as i32) as u32
}

/// The legend on `side`: one row per entry, then the notes in grey.
fn draw_legend(side: &Area<'_>, entries: &[LegendEntry], notes: &[String]) -> DrawResult<()> {
    let x0 = 6;
    let y0 = LEGEND_TOP;
    let text = TextStyle::from((FONT, LEGEND_FONT).into_font())
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Center));
    for (k, entry) in entries.iter().enumerate() {
        let cy = y0 + LEGEND_ROW_PX * k as i32;
        let cx = x0 + 20;
        match entry.mark {
            Mark::Estimate(i) => {
                let color = COLORS[i % COLORS.len()];
                let style = color.stroke_width(2);
                side.draw(&PathElement::new(vec![(cx, cy - 10), (cx, cy + 10)], style))?;
                for end in [cy - 10, cy + 10] {
                    side.draw(&PathElement::new(vec![(cx - 5, end), (cx + 5, end)], style))?;
                }
                marker(side, (cx, cy), i, color)?;
            }
            Mark::Theory(color) => {
                side.draw(&DashedPathElement::new(
                    vec![(cx - 16, cy), (cx + 16, cy)],
                    7,
                    4,
                    color.stroke_width(2),
                ))?;
            }
            Mark::Band(color) => {
                side.draw(&Rectangle::new(
                    [(cx - 16, cy - 7), (cx + 16, cy + 7)],
                    color.mix(0.25).filled(),
                ))?;
                side.draw(&PathElement::new(
                    vec![(cx - 16, cy), (cx + 16, cy)],
                    color.stroke_width(2),
                ))?;
            }
        }
        side.draw(&Text::new(entry.label.clone(), (x0 + 46, cy), text.clone()))?;
    }
    let note = TextStyle::from((FONT, NOTE_FONT).into_font())
        .color(&RGBColor(90, 90, 90))
        .pos(Pos::new(HPos::Left, VPos::Center));
    let base = y0 + LEGEND_ROW_PX * entries.len() as i32 + NOTE_GAP;
    for (k, line) in notes.iter().enumerate() {
        side.draw(&Text::new(
            line.clone(),
            (x0 + 6, base + NOTE_ROW_PX * k as i32),
            note.clone(),
        ))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use std::ops::Range;

    use super::*;
    use crate::report::svg_text::{SvgText, attr, round_axis_problem, texts, tick_labels_in};

    /// The numeric tick labels of the panel spanning `rows` px: (x axis,
    /// y axis), as printed, in the order drawn.
    fn ticks_in(texts: &[SvgText], rows: Range<f64>) -> (Vec<String>, Vec<String>) {
        tick_labels_in(texts, f64::NEG_INFINITY..PLOT_W as f64, rows)
    }

    /// ≥ 3 labels, each a round number (≤ 3 significant digits), distinct;
    /// on a linear axis evenly spaced.
    fn assert_round_axis(labels: &[String], linear: bool, what: &str) {
        assert_eq!(round_axis_problem(labels, linear), None, "{what}");
    }

    /// The labels of the legend column (left-aligned texts right of the plots).
    fn legend(texts: &[SvgText]) -> Vec<&str> {
        texts
            .iter()
            .filter(|t| t.x >= PLOT_W as f64 && t.anchor == "start")
            .map(|t| t.text.as_str())
            .collect()
    }

    fn rows(panel: u32, height: u32) -> Range<f64> {
        (panel * height) as f64..((panel + 1) * height) as f64
    }

    fn rows_from(top: u32, height: u32) -> Range<f64> {
        top as f64..(top + height) as f64
    }

    const LABELS: [&str; 4] = [
        "constant · event-driven",
        "constant · dsmc",
        "geometric · event-driven",
        "geometric · dsmc",
    ];

    fn point(x: f64, mean: f64, se: f64) -> ErrorPoint {
        ErrorPoint { x, mean, se }
    }

    /// The one-point study: γ0 3.20, 3.18, 2.90, 2.88 ± 0.05 1/s; ζ0 0.300,
    /// 0.298, 0.276, 0.277 ± 0.004; theory 3.13 and 0.2966.
    fn one_point_panels() -> Vec<EstimatePanel> {
        let gamma = [3.20, 3.18, 2.90, 2.88];
        let zeta = [0.300, 0.298, 0.276, 0.277];
        let panel = |y_label: &str, means: [f64; 4], se: f64, theory: f64| EstimatePanel {
            y_label: y_label.to_string(),
            series: LABELS
                .iter()
                .zip(means)
                .map(|(label, m)| EstimateSeries {
                    label: label.to_string(),
                    points: vec![point(60.0, m, se)],
                })
                .collect(),
            // at the two constant-rule categories (0 and 1)
            theory: vec![(
                "Haff, constant ε".to_string(),
                vec![(0.0, theory), (1.0, theory)],
            )],
        };
        vec![
            panel("cooling rate γ0 (1/s)", gamma, 0.05, 3.13),
            panel("cooling per collision ζ0", zeta, 0.004, 0.2966),
        ]
    }

    /// A grid of temperatures 15, 60, 240 J: γ0 ∝ √T0, ζ0 flat.
    fn grid_panels() -> Vec<EstimatePanel> {
        let temps = [15.0, 60.0, 240.0];
        let scale = [1.0, 0.99, 0.906, 0.9];
        let gamma = |s: f64| -> Vec<ErrorPoint> {
            temps
                .iter()
                .map(|&t| {
                    point(
                        t,
                        3.2 * s * (t / 60.0f64).sqrt(),
                        0.05 * (t / 60.0f64).sqrt(),
                    )
                })
                .collect()
        };
        let zeta = |s: f64| -> Vec<ErrorPoint> {
            temps
                .iter()
                .enumerate()
                .map(|(i, &t)| point(t, 0.3 * s + 0.001 * i as f64, 0.004))
                .collect()
        };
        let series = |f: &dyn Fn(f64) -> Vec<ErrorPoint>| -> Vec<EstimateSeries> {
            LABELS
                .iter()
                .zip(scale)
                .map(|(l, s)| EstimateSeries {
                    label: l.to_string(),
                    points: f(s),
                })
                .collect()
        };
        let dense: Vec<f64> = (0..=20)
            .map(|i| 15.0 * 16f64.powf(i as f64 / 20.0))
            .collect();
        vec![
            EstimatePanel {
                y_label: "cooling rate γ0 (1/s)".to_string(),
                series: series(&gamma),
                theory: vec![(
                    "Haff, constant ε".to_string(),
                    dense
                        .iter()
                        .map(|&t| (t, 3.13 * (t / 60.0).sqrt()))
                        .collect(),
                )],
            },
            EstimatePanel {
                y_label: "cooling per collision ζ0".to_string(),
                series: series(&zeta),
                theory: vec![(
                    "Haff, constant ε".to_string(),
                    vec![(15.0, 0.2966), (240.0, 0.2966)],
                )],
            },
        ]
    }

    fn haff(gamma: f64, t: f64) -> f64 {
        1.0 / (1.0 + gamma * t / 2.0).powi(2)
    }

    /// T/T0 of four configurations over t in [0, 0.4] s (se 0.002), and the
    /// ratios of each geometric run to the constant one of its method.
    fn example_bands() -> (Vec<Band>, Vec<Band>) {
        let t: Vec<f64> = (0..=80).map(|i| i as f64 * 0.005).collect();
        let gammas = [4.3, 4.36, 4.0, 4.12];
        let curves: Vec<Band> = LABELS
            .iter()
            .zip(gammas)
            .map(|(label, g)| Band {
                label: label.to_string(),
                x: t.clone(),
                mean: t.iter().map(|&s| haff(g, s)).collect(),
                se: t
                    .iter()
                    .map(|&s| if s == 0.0 { 0.0 } else { 0.002 })
                    .collect(),
            })
            .collect();
        let ratio = |num: &Band, den: &Band| Band {
            label: num.label.clone(),
            x: t.clone(),
            mean: num.mean.iter().zip(&den.mean).map(|(a, b)| a / b).collect(),
            se: num
                .mean
                .iter()
                .zip(&den.mean)
                .zip(num.se.iter().zip(&den.se))
                .map(|((a, b), (sa, sb))| a / b * ((sa / a).powi(2) + (sb / b).powi(2)).sqrt())
                .collect(),
        };
        let ratios = vec![ratio(&curves[2], &curves[0]), ratio(&curves[3], &curves[1])];
        (curves, ratios)
    }

    #[test]
    fn study_categories_have_round_y_ticks_descriptions_and_legend() {
        let panels = one_point_panels();
        let svg = study_svg(&StudyAxis::Categories, &panels).unwrap();
        let texts = texts(&svg);
        let (x0, y0) = ticks_in(&texts, rows(0, STUDY_PANEL_H));
        let (x1, y1) = ticks_in(&texts, rows(1, STUDY_PANEL_H));
        // γ0 2.83..3.25 padded by 6 % of 0.42 to 2.8048..3.2752: raw step
        // 0.1176, so 0.1 gives 2.9..3.2 (4 ticks), 0.05 gives 9, 0.2 and
        // 0.25 give 2.
        assert_eq!(y0, ["2.9", "3", "3.1", "3.2"]);
        // ζ0 0.272..0.304 padded to 0.27008..0.30592: 0.01 gives 0.28,
        // 0.29, 0.3 (3 ticks, 2 short of 5), 0.005 gives 0.275..0.305 (7,
        // 2 over): the tie goes to the larger step.
        assert_eq!(y1, ["0.28", "0.29", "0.3"]);
        assert_round_axis(&y0, true, "γ0");
        assert_round_axis(&y1, true, "ζ0");
        // Categories carry no numeric ticks, but their labels, wrapped.
        assert!(x0.is_empty() && x1.is_empty());
        for panel in 0..2 {
            let words: Vec<&str> = texts
                .iter()
                .filter(|t| rows(panel, STUDY_PANEL_H).contains(&t.y) && t.x < PLOT_W as f64)
                .flat_map(|t| t.text.split_whitespace())
                .collect();
            for label in LABELS {
                for word in label.split_whitespace() {
                    assert!(words.contains(&word), "panel {panel}: {word} of {label}");
                }
            }
        }
        for desc in ["cooling rate γ0 (1/s)", "cooling per collision ζ0"] {
            assert!(texts.iter().any(|t| t.rotated && t.text == desc), "{desc}");
        }
        let legend = legend(&texts);
        for label in LABELS.iter().chain(&["Haff, constant ε"]) {
            assert!(legend.contains(label), "legend lacks {label}: {legend:?}");
        }
        // One estimate per series and panel: the circle marker (of the
        // first series; a fill and a white edge) in each of 2 panels and in
        // the legend.
        let panels_and_legend = 2 + 1;
        assert_eq!(svg.matches("<circle").count(), 2 * panels_and_legend);
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn study_grid_on_a_log_axis_labels_both_axes() {
        let panels = grid_panels();
        let axis = StudyAxis::Grid {
            label: "temperature T0 (J)".to_string(),
            log: true,
        };
        let svg = study_svg(&axis, &panels).unwrap();
        let texts = texts(&svg);
        for panel in 0..2 {
            let (x, y) = ticks_in(&texts, rows(panel, STUDY_PANEL_H));
            // log10 15 .. log10 240 (1.176..2.380) padded by 6 % of 1.204
            // decades to 12.7..283 J: the decade 100 alone inside, so
            // 2 and 5 x decade join it.
            assert_eq!(x, ["20", "50", "100", "200"], "panel {panel}");
            assert_round_axis(&y, true, "y");
        }
        let descs = texts
            .iter()
            .filter(|t| t.text == "temperature T0 (J)" && !t.rotated)
            .count();
        assert_eq!(descs, 2);
        let legend = legend(&texts);
        for label in LABELS {
            assert!(legend.contains(&label), "{label}");
        }
    }

    #[test]
    fn curves_have_round_ticks_on_both_panels_and_a_told_apart_ratio() {
        let (curves, ratios) = example_bands();
        let svg = curves_svg("time t (s)", &curves, &ratios).unwrap();
        let texts = texts(&svg);
        let (tx, ty) = ticks_in(&texts, rows_from(0, CURVES_TOP_H));
        let (rx, ry) = ticks_in(&texts, rows_from(CURVES_TOP_H, CURVES_RATIO_H));
        // t 0..0.4 s padded to -0.024..0.424: raw step 0.112, 0.1 gives 5.
        assert_eq!(tx, ["0", "0.1", "0.2", "0.3", "0.4"]);
        assert_eq!(rx, tx);
        assert_round_axis(&ty, true, "T/T0");
        assert_round_axis(&ry, true, "ratio");
        // The ratios span 1 to 1.065 ± 0.015: 1 % of ratio must be at least
        // 15 px tall (it is ~35), where the top panel gives it ~3.
        let pos = |label: &str| {
            texts
                .iter()
                .find(|t| t.text == label && t.anchor == "end" && t.y >= CURVES_TOP_H as f64)
                .map(|t| t.y)
                .unwrap()
        };
        let (a, b) = (&ry[0], &ry[ry.len() - 1]);
        let (va, vb): (f64, f64) = (a.parse().unwrap(), b.parse().unwrap());
        let px_per_percent = (pos(a) - pos(b)).abs() / ((vb - va).abs() * 100.0);
        assert!(px_per_percent > 15.0, "{px_per_percent} px per %");
        for desc in ["T/T0", "T / T(first rule)"] {
            assert!(texts.iter().any(|t| t.rotated && t.text == desc), "{desc}");
        }
        assert_eq!(texts.iter().filter(|t| t.text == "time t (s)").count(), 2);
        let legend = legend(&texts);
        for label in LABELS {
            assert!(legend.contains(&label), "{label}");
        }
        // One filled band per curve and ratio, plus one legend swatch each
        // (rectangles, not polygons).
        assert_eq!(svg.matches("<polygon").count(), curves.len() + ratios.len());
    }

    /// Panel 0: a NaN mean, a NaN se, a one-point series, negative
    /// values, no theory. Panel 1: all means equal (0.3), zero se, a
    /// theory line with a NaN point.
    fn awkward_panels() -> Vec<EstimatePanel> {
        vec![
            EstimatePanel {
                y_label: "a (1/s)".to_string(),
                series: vec![
                    EstimateSeries {
                        label: "long".to_string(),
                        points: vec![
                            point(1.0, -2.0, 0.1),
                            point(2.0, f64::NAN, 0.1),
                            point(3.0, -1.0, f64::NAN),
                        ],
                    },
                    EstimateSeries {
                        label: "short".to_string(),
                        points: vec![point(1.0, -1.5, 0.0)],
                    },
                ],
                theory: vec![],
            },
            EstimatePanel {
                y_label: "b".to_string(),
                series: vec![
                    EstimateSeries {
                        label: "long".to_string(),
                        points: vec![point(1.0, 0.3, 0.0), point(3.0, 0.3, 0.0)],
                    },
                    EstimateSeries {
                        label: "short".to_string(),
                        points: vec![point(2.0, 0.3, 0.0)],
                    },
                ],
                theory: vec![("flat".to_string(), vec![(f64::NAN, 1.0), (2.0, 0.3)])],
            },
        ]
    }

    #[test]
    fn awkward_estimates_still_give_three_round_ticks() {
        let panels = awkward_panels();
        let axis = StudyAxis::Grid {
            label: "x (m)".to_string(),
            log: false,
        };
        let svg = study_svg(&axis, &panels).unwrap();
        let texts = texts(&svg);
        let (x0, y0) = ticks_in(&texts, rows(0, STUDY_PANEL_H));
        let (x1, y1) = ticks_in(&texts, rows(1, STUDY_PANEL_H));
        // x 1..3 padded to 0.88..3.12: raw 0.56; 0.5 gives 1..3 (5).
        assert_eq!(x0, ["1", "1.5", "2", "2.5", "3"]);
        assert_eq!(x1, x0);
        // -2.1..-1.0 (the NaN se counts as none) padded by 0.066: raw
        // 0.308; 0.25 gives -2..-1 (5, exact), 0.2 gives 6.
        assert_eq!(y0, ["-2", "-1.75", "-1.5", "-1.25", "-1"]);
        // All 0.3 padded by 5 % to 0.285..0.315: 0.01 gives 0.29, 0.3,
        // 0.31 (3), 0.005 gives 7; the tie goes to the larger step.
        assert_eq!(y1, ["0.29", "0.3", "0.31"]);
        assert!(!svg.contains("NaN"));
    }

    #[test]
    fn a_log_grid_skips_non_positive_values() {
        let panels = vec![EstimatePanel {
            y_label: "y".to_string(),
            series: vec![EstimateSeries {
                label: "s".to_string(),
                points: [-5.0, 0.0, 10.0, 100.0, 1000.0]
                    .iter()
                    .map(|&x| point(x, x.abs().sqrt(), 1.0))
                    .collect(),
            }],
            theory: vec![],
        }];
        let axis = StudyAxis::Grid {
            label: "x".to_string(),
            log: true,
        };
        let svg = study_svg(&axis, &panels).unwrap();
        let (x, y) = ticks_in(&texts(&svg), rows(0, STUDY_PANEL_H));
        // 10..1000 padded by 0.12 decade: the three decades.
        assert_eq!(x, ["10", "100", "1000"]);
        assert_round_axis(&y, true, "y");
        // The three positive grid values alone are drawn: 3 markers (fill
        // and edge each), and the legend's.
        assert_eq!(svg.matches("<circle").count(), 2 * (3 + 1));
    }

    #[test]
    fn awkward_bands_still_give_three_round_ticks() {
        let curves = vec![
            Band {
                label: "uneven".to_string(),
                x: vec![0.0, 1.0, 2.0, 3.0, 4.0],
                mean: vec![1.0, 0.8, f64::NAN, 0.5],
                se: vec![0.0, 0.01],
            },
            Band {
                label: "one point".to_string(),
                x: vec![2.0],
                mean: vec![0.7],
                se: vec![0.02],
            },
        ];
        let svg = curves_svg("time t (s)", &curves, &[]).unwrap();
        assert!(svg.contains(&format!("height=\"{CURVES_TOP_H}\"")));
        let texts = texts(&svg);
        let (x, y) = ticks_in(&texts, rows_from(0, CURVES_TOP_H));
        // x 0..4 padded to -0.24..4.24: raw 1.12, step 1 gives 0..4.
        assert_eq!(x, ["0", "1", "2", "3", "4"]);
        // y 0.5..1.0 padded to 0.47..1.03: raw 0.14; 0.1 gives 0.5..1 (6),
        // 0.2 gives 0.6, 0.8, 1 (3), 0.25 gives 0.5, 0.75, 1 (3).
        assert_eq!(y, ["0.5", "0.6", "0.7", "0.8", "0.9", "1"]);
        // The first run (0, 1) and the third (3) around the NaN: one band
        // polygon (the runs of one point are markers).
        assert_eq!(svg.matches("<polygon").count(), 1);
        assert!(!svg.contains("NaN"));
        let legend = legend(&texts);
        assert!(legend.contains(&"uneven") && legend.contains(&"one point"));
    }

    #[test]
    fn a_long_legend_grows_the_figure_and_keeps_the_panel() {
        let curves: Vec<Band> = (0..20)
            .map(|i| Band {
                label: format!("run {i}"),
                x: vec![0.0, 1.0],
                mean: vec![1.0, 0.5 + 0.01 * i as f64],
                se: vec![0.0, 0.01],
            })
            .collect();
        let svg = curves_svg("time t (s)", &curves, &[]).unwrap();
        let height: f64 = attr(&svg[..svg.find('>').unwrap()], "height")
            .unwrap()
            .parse()
            .unwrap();
        // 20 rows of 28 px and a note: taller than the one panel (440 px).
        assert!(height > CURVES_TOP_H as f64, "{height}");
        let texts = texts(&svg);
        let legend = legend(&texts);
        assert_eq!(legend.len(), 20 + 1);
        assert!(texts.iter().all(|t| t.y < height - 10.0));
        let (x, y) = ticks_in(&texts, rows_from(0, CURVES_TOP_H));
        // 0..1 padded to -0.06..1.06: raw 0.28; 0.25 gives 0..1 in 5
        // ticks (miss 0), 0.2 gives 6, 0.1 gives 11.
        assert_eq!(x, ["0", "0.25", "0.5", "0.75", "1"]);
        assert_round_axis(&y, true, "y");
    }

    /// T/T0 from 1 down to 0.01 over 0..10 s.
    fn long_decay() -> Vec<Band> {
        let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
        vec![Band {
            label: "long run".to_string(),
            x: t.clone(),
            mean: t.iter().map(|&s| 0.01f64.powf(s / 10.0)).collect(),
            se: t.iter().map(|&s| 0.001 * 0.01f64.powf(s / 10.0)).collect(),
        }]
    }

    #[test]
    fn a_decay_over_decades_gets_a_log_t_axis() {
        let svg = curves_svg("time t (s)", &long_decay(), &[]).unwrap();
        let (x, y) = ticks_in(&texts(&svg), rows_from(0, CURVES_TOP_H));
        // 1 .. 0.01 spans a factor 100 >= 30: log axis, padded by 0.12
        // decade, holding the decades 0.01, 0.1, 1.
        assert_eq!(y, ["0.01", "0.1", "1"]);
        // 0..10 s padded to -0.6..10.6: raw 2.8; 2.5 gives 0..10 in 5.
        assert_eq!(x, ["0", "2.5", "5", "7.5", "10"]);
    }

    #[test]
    fn no_panels_is_an_internal_error() {
        let err = study_svg(&StudyAxis::Categories, &[]).unwrap_err();
        assert!(matches!(err, Error::Internal(_)));
    }

    #[test]
    fn labels_wrap_at_words() {
        assert_eq!(
            wrap("geometric · event-driven", 12, 3),
            ["geometric ·", "event-driven"]
        );
        assert_eq!(wrap("a b c d", 1, 2), ["a", "b c d"]);
    }

    /// Writes /tmp/study.svg, /tmp/study-grid.svg and /tmp/curves.svg for a
    /// look (`cargo test --release --lib report -- --ignored`).
    #[test]
    #[ignore]
    fn render_examples_to_tmp() {
        let study = study_svg(&StudyAxis::Categories, &one_point_panels()).unwrap();
        std::fs::write("/tmp/study.svg", study).unwrap();
        let axis = StudyAxis::Grid {
            label: "temperature T0 (J)".to_string(),
            log: true,
        };
        std::fs::write(
            "/tmp/study-grid.svg",
            study_svg(&axis, &grid_panels()).unwrap(),
        )
        .unwrap();
        let svg = curves_svg("time t (s)", &long_decay(), &[]).unwrap();
        std::fs::write("/tmp/curves-log.svg", svg).unwrap();
        let axis = StudyAxis::Grid {
            label: "x (m)".to_string(),
            log: false,
        };
        let svg = study_svg(&axis, &awkward_panels()).unwrap();
        std::fs::write("/tmp/study-awkward.svg", svg).unwrap();
        let (curves, ratios) = example_bands();
        std::fs::write(
            "/tmp/curves.svg",
            curves_svg("time t (s)", &curves, &ratios).unwrap(),
        )
        .unwrap();
    }
}
