//! The SVG plot of a sweep: ε_n^HS(e) (solid) and ε_n(e) (thin) per speed,
//! refined zero crossings (circles) and the Eq. 20 estimates (triangles).
//! Both axes carry round, labelled ticks ([`edgas::report::ticked`]).

use edgas::contact::Outcome;
use edgas::report::study_plot::COLORS;
use edgas::report::ticked::{Ticked, nearest_label};
use edgas::{Error, Result};
use plotters::prelude::*;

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
    let (x_axis, x_labels) = Ticked::linear(0.0, 1.0, 6);
    let (y_axis, y_labels) = Ticked::linear(lo - 0.05, 1.05, 8);
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!("coefficients of normal restitution ({model})"),
            ("sans-serif", 20),
        )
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
        .y_desc("ε_n^HS (thick), ε_n (thin), dimensionless")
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

#[cfg(test)]
mod tests {
    use edgas::contact::{NormalLaw, Pair, SolverOptions, solve};

    /// The numeric labels of `<text>` elements of `svg` anchored as
    /// `anchor` ("middle": the x axis's tick labels, "end": the y axis's).
    fn numeric_texts(svg: &str, anchor: &str) -> Vec<String> {
        let mut out = Vec::new();
        let mut rest = svg;
        while let Some(open) = rest.find("<text") {
            rest = &rest[open..];
            let close = rest.find('>').expect("text tag closes");
            let end = rest.find("</text>").expect("text element ends");
            let tag = &rest[..close];
            let text = rest[close + 1..end].trim();
            let anchored = tag.contains(&format!("text-anchor=\"{anchor}\""));
            if anchored && !tag.contains("transform") && text.parse::<f64>().is_ok() {
                out.push(text.to_string());
            }
            rest = &rest[end + "</text>".len()..];
        }
        out
    }

    #[test]
    fn both_axes_carry_round_labelled_ticks() {
        // The seed's Fig. 4 dashpot: k = 1.5e5 N/m, γ = 1000 kg/s,
        // R = 0.1 m, ρ = 1140 kg/m³, at v = 10 m/s.
        let pair = Pair::equal(0.1, 1140.0).unwrap();
        let law = NormalLaw::linear_dashpot(1.5e5, 1000.0).unwrap();
        let grid: Vec<f64> = (0..=20).map(|i| i as f64 * 0.0495).collect();
        let options = SolverOptions::default();
        let outcomes: Vec<_> = grid
            .iter()
            .map(|&e| solve(&pair, &law, None, 10.0, e, &options).unwrap())
            .collect();
        let svg = super::plot(&[10.0], &grid, &outcomes, &[], "linear-dashpot").unwrap();
        for (anchor, axis) in [("middle", "x"), ("end", "y")] {
            let labels = numeric_texts(&svg, anchor);
            assert!(labels.len() >= 3, "{axis} axis tick labels: {labels:?}");
            for label in &labels {
                let digits = label.chars().filter(|c| c.is_ascii_digit()).count();
                assert!(digits <= 3, "{axis} axis label {label} is not round");
            }
        }
        assert!(svg.contains("eccentricity e"), "x axis description");
        assert!(svg.contains("ε_n^HS"), "y axis description");
    }
}
