//! The SVG figure of the coefficients of normal restitution against the
//! eccentricity, one curve per impact speed: `edgas sweep --plot` (from the
//! contact solver, with ε_n and the zero crossings) and `edgas table plot`
//! (from a rule table, ε_n^HS alone).
//!
//! Both axes carry round, labelled ticks ([`super::ticked`]): e from 0 to
//! 1, and ε from the lowest value or 0, whichever is lower (but not below
//! −1.1), to the highest or 1, padded by 0.05 at both ends.

use plotters::prelude::*;

use super::study_plot::COLORS;
use super::ticked::{Ticked, nearest_label};
use crate::{Error, Result};

/// One impact speed's curves.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RestitutionCurve {
    /// The legend label, with units (e.g. `"v = 10 m/s"`).
    pub label: String,
    /// The eccentricities e = d/l of the points.
    pub eccentricity: Vec<f64>,
    /// ε_n^HS (Eq. 1) at each eccentricity, drawn thick.
    pub eps_n_hs: Vec<f64>,
    /// ε_n (Eq. 2) at each eccentricity, drawn thin; empty for none.
    pub eps_n: Vec<f64>,
    /// Where ε_n^HS changes sign (refined), marked ● on the e axis.
    pub zero_crossing: Option<f64>,
    /// The seed paper's Eq. 20 estimate of that crossing, marked ▲.
    pub estimate: Option<f64>,
}

/// The lowest ε axis value: below it, curves leave the plot.
const FLOOR: f64 = -1.1;

/// The figure: `title` over the curves and a legend of their labels and
/// of the markers (● zero crossing, ▲ Eq. 20 estimate) where there are any. Fails (an internal error) if
/// plotters fails.
pub fn restitution_svg(title: &str, curves: &[RestitutionCurve]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        draw(&root, title, curves).map_err(|e| Error::internal(format!("plot: {e}")))?;
        root.present()
            .map_err(|e| Error::internal(format!("plot: {e}")))?;
    }
    Ok(svg)
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

fn draw(
    root: &Area<'_>,
    title: &str,
    curves: &[RestitutionCurve],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let values = || {
        curves
            .iter()
            .flat_map(|c| c.eps_n_hs.iter().chain(&c.eps_n))
            .copied()
            .filter(|v| v.is_finite())
    };
    let lo = values().fold(0.0_f64, f64::min).max(FLOOR);
    let hi = values().fold(1.0_f64, f64::max);
    let (x_axis, x_labels) = Ticked::linear(0.0, 1.0, 6);
    let (y_axis, y_labels) = Ticked::linear(lo - 0.05, hi + 0.05, 8);
    let thin = curves.iter().any(|c| !c.eps_n.is_empty());
    let y_desc = if thin {
        "ε_n^HS (thick), ε_n (thin), dimensionless"
    } else {
        "ε_n^HS (dimensionless)"
    };
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 20))
        .margin(12)
        .margin_right(24)
        .x_label_area_size(44)
        .y_label_area_size(60)
        .build_cartesian_2d(x_axis, y_axis)?;
    let x_format = |c: &f64| nearest_label(&x_labels, *c);
    let y_format = |c: &f64| nearest_label(&y_labels, *c);
    chart
        .configure_mesh()
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .label_style(("sans-serif", 14))
        .bold_line_style(RGBColor(222, 222, 222))
        .light_line_style(TRANSPARENT)
        .x_desc("eccentricity e = d/l (dimensionless)")
        .y_desc(y_desc)
        .draw()?;
    chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 0.0)], BLACK.mix(0.4)))?;
    let points = |ys: &[f64], curve: &RestitutionCurve| -> Vec<(f64, f64)> {
        curve
            .eccentricity
            .iter()
            .zip(ys)
            .map(|(&e, &y)| (e, y))
            .filter(|p| p.0.is_finite() && p.1.is_finite())
            .collect()
    };
    for (k, curve) in curves.iter().enumerate() {
        let color = COLORS[k % COLORS.len()];
        chart
            .draw_series(LineSeries::new(
                points(&curve.eps_n_hs, curve),
                color.stroke_width(2),
            ))?
            .label(curve.label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        if !curve.eps_n.is_empty() {
            chart.draw_series(LineSeries::new(
                points(&curve.eps_n, curve),
                color.stroke_width(1),
            ))?;
        }
        if let Some(e) = curve.zero_crossing {
            chart.draw_series(std::iter::once(Circle::new((e, 0.0), 5, color.filled())))?;
        }
        if let Some(e) = curve.estimate {
            chart.draw_series(std::iter::once(TriangleMarker::new((e, 0.0), 6, color)))?;
        }
    }
    // The markers' legend entries (black), where there are markers.
    if curves.iter().any(|c| c.zero_crossing.is_some()) {
        chart
            .draw_series(std::iter::empty::<Circle<(f64, f64), i32>>())?
            .label("zero crossing (refined)")
            .legend(|(x, y)| Circle::new((x + 10, y), 5, BLACK.filled()));
    }
    if curves.iter().any(|c| c.estimate.is_some()) {
        chart
            .draw_series(std::iter::empty::<TriangleMarker<(f64, f64), i32>>())?
            .label("Eq. 20 estimate")
            .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::{NormalLaw, Pair, SolverOptions, solve};
    use crate::report::svg_text::{round_axis_problem, tick_labels};

    /// The seed's Fig. 4 dashpot (k = 1.5e5 N/m, γ = 1000 kg/s, R = 0.1 m,
    /// ρ = 1140 kg/m³) at v = 10 m/s, e = 0 .. 0.99 in 21 points.
    fn fig4_curve(with_eps_n: bool) -> RestitutionCurve {
        let pair = Pair::equal(0.1, 1140.0).unwrap();
        let law = NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap();
        let grid: Vec<f64> = (0..=20).map(|i| i as f64 * 0.0495).collect();
        let options = SolverOptions::default();
        let outcomes: Vec<_> = grid
            .iter()
            .map(|&e| solve(&pair, &law, None, 10.0, e, &options).unwrap())
            .collect();
        RestitutionCurve {
            label: "v = 10 m/s".to_string(),
            eps_n_hs: outcomes.iter().map(|o| o.eps_n_hs).collect(),
            eps_n: if with_eps_n {
                outcomes.iter().map(|o| o.eps_n).collect()
            } else {
                Vec::new()
            },
            eccentricity: grid,
            ..RestitutionCurve::default()
        }
    }

    fn assert_round_axes(svg: &str) -> (Vec<String>, Vec<String>) {
        let (x, y) = tick_labels(svg);
        assert_eq!(round_axis_problem(&x, true), None, "x axis");
        assert_eq!(round_axis_problem(&y, true), None, "y axis");
        (x, y)
    }

    #[test]
    fn both_axes_carry_round_labelled_ticks() {
        let mut curve = fig4_curve(true);
        curve.zero_crossing = Some(0.9);
        curve.estimate = Some(0.91);
        let svg = restitution_svg("coefficients (linear-dashpot)", &[curve]).unwrap();
        let (x, y) = assert_round_axes(&svg);
        // e 0..1, target 6: raw 0.2, step 0.2 gives 6 ticks.
        assert_eq!(x, ["0", "0.2", "0.4", "0.6", "0.8", "1"]);
        assert!(y.contains(&"0".to_string()) && y.contains(&"1".to_string()));
        assert!(svg.contains("eccentricity e = d/l (dimensionless)"));
        assert!(svg.contains("ε_n^HS (thick), ε_n (thin), dimensionless"));
        assert!(svg.contains("zero crossing"));
        assert!(svg.contains("v = 10 m/s"));
    }

    #[test]
    fn curves_of_eps_n_hs_alone_say_so_and_carry_no_marker_note() {
        let svg = restitution_svg("from the table", &[fig4_curve(false)]).unwrap();
        assert_round_axes(&svg);
        assert!(svg.contains("ε_n^HS (dimensionless)"));
        assert!(!svg.contains("zero crossing"));
    }

    #[test]
    fn non_finite_points_and_no_curves_still_give_round_axes() {
        let mut curve = fig4_curve(false);
        curve.eps_n_hs[3] = f64::NAN;
        curve.eps_n_hs[4] = -7.0; // below the floor: the axis stops at -1.15
        let svg = restitution_svg("awkward", &[curve]).unwrap();
        let (_, y) = assert_round_axes(&svg);
        assert!(
            y.iter().all(|l| l.parse::<f64>().unwrap() >= -1.15),
            "{y:?}"
        );
        assert!(!svg.contains("NaN"));
        assert_round_axes(&restitution_svg("empty", &[]).unwrap());
    }
}
