//! The plots of `edgas study` from its report: which series, axes and
//! labels; the drawing is edgas::report::study_plot.

use std::path::Path;

use edgas::Result;
use edgas::observe;
use edgas::report::study_plot::{
    Band, ErrorPoint, EstimatePanel, EstimateSeries, StudyAxis, curves_svg, study_svg,
};
use edgas::scenario::study::short_value;
use edgas::study::Study;
use edgas::study::aggregate::Stat;
use edgas::study::report::{StudyReport, has_dem, rule_label};

/// The axis description of a grid key, with its units.
fn key_label(key: &str) -> String {
    let unit = match key {
        "initial.temperature" => "T0 (J)",
        "scene.packing_fraction" => "packing fraction φ",
        "scene.particles" => "particles N",
        "scene.box" => "box edge L (m)",
        "species.radius" => "radius R (m)",
        "species.density" => "density (kg/m³)",
        "material.stiffness" => "stiffness k (N/m)",
        "material.damping" => "damping γ (kg/s)",
        "material.young" => "Young's modulus Y (Pa)",
        "material.dissipation" => "dissipation A (s)",
        "material.poisson" => "Poisson ratio ν",
        "run.collisions_per_particle" => "run length C",
        "run.time" => "run length (s)",
        _ => "",
    };
    if unit.is_empty() {
        key.to_string()
    } else {
        format!("{key}: {unit}")
    }
}

/// The grid axis when the study varies one numeric key (log when its
/// values are positive and span a factor of 10 or more); None otherwise.
fn grid_axis(study: &Study) -> Option<(StudyAxis, Vec<f64>)> {
    let [axis] = study.plan.grid.as_slice() else {
        return None;
    };
    let values: Option<Vec<f64>> = axis
        .values
        .iter()
        .map(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .collect();
    let values = values?;
    let (lo, hi) = values
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let log = lo > 0.0 && hi / lo >= 10.0;
    Some((
        StudyAxis::Grid {
            label: key_label(&axis.key),
            log,
        },
        values,
    ))
}

/// A series label: the rule (with its ε when constant, for a one-point
/// study), the method, and for several points the point first.
fn series_label(study: &Study, c: usize, with_point: bool) -> String {
    let cfg = &study.prepared[c].configuration;
    let rule = if study.plan.points.len() == 1 {
        rule_label(study, c)
    } else {
        cfg.rule_kind.clone()
    };
    let base = format!("{rule} · {}", cfg.method.name());
    if with_point {
        format!("{} · {base}", point_label(study, cfg.point))
    } else {
        base
    }
}

/// A grid point in a few characters: its values, `·`-separated.
fn point_label(study: &Study, point: usize) -> String {
    study.plan.points[point]
        .values
        .iter()
        .map(|(_, v)| short_value(v))
        .collect::<Vec<_>>()
        .join(" · ")
}

fn error_point(x: f64, s: &Option<Stat>) -> ErrorPoint {
    ErrorPoint {
        x,
        mean: s.map_or(f64::NAN, |s| s.mean),
        se: s.map_or(f64::NAN, |s| s.se),
    }
}

/// The two quantities of study.svg: the axis description and whether it
/// is γ0 (else ζ0).
const QUANTITIES: [(&str, bool); 2] = [
    ("cooling rate γ0 (1/s)", true),
    ("cooling per collision ζ0", false),
];

/// The estimate of configuration `c`: γ0 (`rate`) or ζ0.
fn stat(report: &StudyReport, c: usize, rate: bool) -> Option<Stat> {
    let r = &report.configurations[c];
    if rate { r.cooling_rate } else { r.zeta0 }
}

/// Theory's γ0 (`rate`) or ζ0 of configuration `c` (NaN if unknown).
fn theory(study: &Study, c: usize, rate: bool) -> f64 {
    let p = &study.prepared[c];
    if rate { p.theory_rate() } else { p.theory_zeta }.unwrap_or(f64::NAN)
}

/// The y axis of the panel of γ0 over DEM's (studies with DEM).
const DEM_RATIO_LABEL: &str = "γ0 / DEM's γ0 (paired by replica)";

/// γ0 of configuration `c` over DEM's at its point, as a plotted estimate
/// (DEM itself: 1, without an error bar).
fn dem_ratio(study: &Study, report: &StudyReport, c: usize) -> Option<Stat> {
    if study.prepared[c].configuration.method == edgas::scenario::Method::Dem {
        return Some(Stat {
            mean: 1.0,
            se: f64::NAN,
            n: report.configurations[c].replicas,
        });
    }
    report.configurations[c].dem_ratio.map(|r| Stat {
        mean: r.value,
        se: r.se,
        n: report.configurations[c].replicas,
    })
}

/// The panel of γ0 over DEM's against a numeric grid variable: one series
/// per rule × method, DEM as the line at 1.
fn dem_ratio_panel(study: &Study, report: &StudyReport, values: &[f64]) -> EstimatePanel {
    let mut series: Vec<EstimateSeries> = Vec::new();
    let mut xs: Vec<f64> = Vec::new();
    for (c, p) in study.prepared.iter().enumerate() {
        let x = values[p.configuration.point];
        if !xs.contains(&x) {
            xs.push(x);
        }
        if p.configuration.method == edgas::scenario::Method::Dem {
            continue;
        }
        let label = series_label(study, c, false);
        let point = error_point(x, &dem_ratio(study, report, c));
        match series.iter_mut().find(|s| s.label == label) {
            Some(s) => s.points.push(point),
            None => series.push(EstimateSeries {
                label,
                points: vec![point],
            }),
        }
    }
    EstimatePanel {
        y_label: DEM_RATIO_LABEL.to_string(),
        series,
        theory: vec![(
            "DEM (= 1)".to_string(),
            xs.into_iter().map(|x| (x, 1.0)).collect(),
        )],
    }
}

/// The panels against a numeric grid variable (`values`): one series per
/// rule × method, one theory line per rule; with DEM, a third panel of
/// γ0 over DEM's.
fn grid_panels(study: &Study, report: &StudyReport, values: &[f64]) -> Vec<EstimatePanel> {
    let mut panels: Vec<EstimatePanel> = QUANTITIES
        .iter()
        .map(|&(y_label, rate)| {
            let mut series: Vec<EstimateSeries> = Vec::new();
            let mut lines: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
            for (c, p) in study.prepared.iter().enumerate() {
                let x = values[p.configuration.point];
                let label = series_label(study, c, false);
                let point = error_point(x, &stat(report, c, rate));
                match series.iter_mut().find(|s| s.label == label) {
                    Some(s) => s.points.push(point),
                    None => series.push(EstimateSeries {
                        label,
                        points: vec![point],
                    }),
                }
                // theory depends on the rule and the point, not the method;
                // DEM has none
                if p.configuration.method == edgas::scenario::Method::Dem {
                    continue;
                }
                let name = format!("theory · {}", p.configuration.rule_kind);
                let y = theory(study, c, rate);
                match lines.iter_mut().find(|t| t.0 == name) {
                    Some(t) if t.1.iter().any(|q| q.0 == x) => {}
                    Some(t) => t.1.push((x, y)),
                    None => lines.push((name, vec![(x, y)])),
                }
            }
            EstimatePanel {
                y_label: y_label.to_string(),
                series,
                theory: lines,
            }
        })
        .collect();
    if has_dem(study) {
        panels.push(dem_ratio_panel(study, report, values));
    }
    panels
}

/// The panels without a numeric grid variable: per quantity and grid
/// point one panel, the configurations of that point side by side as
/// categories (rule × method, the same in every panel), theory as a short
/// line at each; with DEM, per point a panel of γ0 over DEM's (DEM at 1).
fn category_panels(study: &Study, report: &StudyReport) -> Vec<EstimatePanel> {
    let mut panels = Vec::new();
    let points = study.plan.points.len();
    if has_dem(study) {
        for point in 0..points {
            let mine = study
                .prepared
                .iter()
                .enumerate()
                .filter(|(_, p)| p.configuration.point == point);
            let mut series = Vec::new();
            let mut line = Vec::new();
            for (k, (c, _)) in mine.enumerate() {
                series.push(EstimateSeries {
                    label: series_label(study, c, false),
                    points: vec![error_point(k as f64, &dem_ratio(study, report, c))],
                });
                line.push((k as f64, 1.0));
            }
            let y_label = if points > 1 {
                format!("{DEM_RATIO_LABEL}, {}", point_label(study, point))
            } else {
                DEM_RATIO_LABEL.to_string()
            };
            panels.push(EstimatePanel {
                y_label,
                series,
                theory: vec![("DEM (= 1)".to_string(), line)],
            });
        }
    }
    let mut ratio_panels = std::mem::take(&mut panels);
    for &(y_label, rate) in &QUANTITIES {
        for point in 0..points {
            let mut series = Vec::new();
            let mut line = Vec::new();
            let mine = study
                .prepared
                .iter()
                .enumerate()
                .filter(|(_, p)| p.configuration.point == point);
            for (k, (c, _)) in mine.enumerate() {
                series.push(EstimateSeries {
                    label: series_label(study, c, false),
                    points: vec![error_point(k as f64, &stat(report, c, rate))],
                });
                line.push((k as f64, theory(study, c, rate)));
            }
            let y_label = if points > 1 {
                format!("{y_label}, {}", point_label(study, point))
            } else {
                y_label.to_string()
            };
            panels.push(EstimatePanel {
                y_label,
                series,
                theory: vec![("theory (Maxwellian at T0)".to_string(), line)],
            });
        }
    }
    panels.append(&mut ratio_panels);
    panels
}

/// study.svg and curves.svg, written into `dir`.
pub fn write_plots(study: &Study, report: &StudyReport, dir: &Path) -> Result<()> {
    let (axis, panels) = match grid_axis(study) {
        Some((axis, values)) => (axis, grid_panels(study, report, &values)),
        None => (StudyAxis::Categories, category_panels(study, report)),
    };
    observe::write_atomically(
        &dir.join("study.svg"),
        study_svg(&axis, &panels)?.as_bytes(),
    )?;

    let several_points = study.plan.points.len() > 1;
    let mut curves = Vec::new();
    let mut ratios = Vec::new();
    for curve in &report.curves {
        let label = series_label(study, curve.configuration, several_points);
        curves.push(Band {
            label: label.clone(),
            x: curve.time.clone(),
            mean: curve.temperature_ratio.clone(),
            se: curve.temperature_ratio_se.clone(),
        });
        if let Some((mean, se)) = &curve.rule_ratio {
            ratios.push(Band {
                label,
                x: curve.time.clone(),
                mean: mean.clone(),
                se: se.clone(),
            });
        }
    }
    observe::write_atomically(
        &dir.join("curves.svg"),
        curves_svg("time t (s)", &curves, &ratios)?.as_bytes(),
    )
}
