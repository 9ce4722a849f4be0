//! The SVG plot of a sweep: ε_n^HS(e) (solid) and ε_n(e) (thin) per speed,
//! refined zero crossings (circles) and the Eq. 20 estimates (triangles).

use edgas::contact::Outcome;
use edgas::{Error, Result};
use plotters::prelude::*;

const COLORS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
];

/// Render the plot as an SVG string.
pub fn plot(
    speeds: &[f64],
    grid: &[f64],
    outcomes: &[Outcome],
    crossings: &[(f64, Option<f64>, Option<f64>)],
    model: &str,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        draw(&root, speeds, grid, outcomes, crossings, model)
            .map_err(|e| Error::internal(format!("plot: {e}")))?;
        root.present()
            .map_err(|e| Error::internal(format!("plot: {e}")))?;
    }
    Ok(svg)
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

fn draw(
    root: &Area<'_>,
    speeds: &[f64],
    grid: &[f64],
    outcomes: &[Outcome],
    crossings: &[(f64, Option<f64>, Option<f64>)],
    model: &str,
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let lo = outcomes
        .iter()
        .map(|o| o.eps_n_hs.min(o.eps_n))
        .fold(0.0_f64, f64::min)
        .max(-1.1);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("coefficients of normal restitution ({model})"),
            ("sans-serif", 20),
        )
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, (lo - 0.05)..1.05)?;
    chart
        .configure_mesh()
        .x_desc("eccentricity e")
        .y_desc("ε_n^HS (thick), ε_n (thin)")
        .draw()?;
    chart.draw_series(LineSeries::new([(0.0, 0.0), (1.0, 0.0)], BLACK.mix(0.4)))?;
    for (s, &speed) in speeds.iter().enumerate() {
        let color = COLORS[s % COLORS.len()];
        let rows = &outcomes[s * grid.len()..(s + 1) * grid.len()];
        chart
            .draw_series(LineSeries::new(
                grid.iter().zip(rows).map(|(&e, o)| (e, o.eps_n_hs)),
                color.stroke_width(2),
            ))?
            .label(format!("v = {speed} m/s"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart.draw_series(LineSeries::new(
            grid.iter().zip(rows).map(|(&e, o)| (e, o.eps_n)),
            color.stroke_width(1),
        ))?;
        if let Some((_, Some(e), _)) = crossings.get(s) {
            chart.draw_series(std::iter::once(Circle::new((*e, 0.0), 5, color.filled())))?;
        }
        if let Some((_, _, Some(e))) = crossings.get(s) {
            chart.draw_series(std::iter::once(TriangleMarker::new((*e, 0.0), 6, color)))?;
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    root.draw(&Text::new(
        "● zero crossing (refined)   ▲ Eq. 20 estimate",
        (480, 30),
        ("sans-serif", 14),
    ))?;
    Ok(())
}
