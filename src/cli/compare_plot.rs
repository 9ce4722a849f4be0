//! The SVG of `edgas compare`: T/T0 against C on log–log axes, one line per run.

use edgas::observe::Row;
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

/// Render the curves (label, samples) as an SVG string.
pub fn plot(curves: &[(String, Vec<Row>)]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 560)).into_drawing_area();
        draw(&root, curves).map_err(|e| Error::internal(format!("plot: {e}")))?;
        root.present()
            .map_err(|e| Error::internal(format!("plot: {e}")))?;
    }
    Ok(svg)
}

type Area<'a> = DrawingArea<SVGBackend<'a>, plotters::coord::Shift>;

fn draw(
    root: &Area<'_>,
    curves: &[(String, Vec<Row>)],
) -> std::result::Result<(), Box<dyn std::error::Error>> {
    root.fill(&WHITE)?;
    let points = |rows: &[Row]| -> Vec<(f64, f64)> {
        let t0 = rows.first().map(|r| r.temperature).unwrap_or(1.0);
        rows.iter()
            .filter(|r| r.collisions_per_particle > 0.0 && r.temperature > 0.0)
            .map(|r| (r.collisions_per_particle, r.temperature / t0))
            .collect()
    };
    let all: Vec<(f64, f64)> = curves.iter().flat_map(|(_, r)| points(r)).collect();
    let (cmin, cmax) = all.iter().fold((f64::INFINITY, 0.0f64), |(a, b), p| {
        (a.min(p.0), b.max(p.0))
    });
    let tmin = all.iter().map(|p| p.1).fold(1.0f64, f64::min);
    let (cmin, cmax) = if cmin < cmax {
        (cmin, cmax)
    } else {
        (0.01, 1.0)
    };
    let mut chart = ChartBuilder::on(root)
        .caption("granular temperature per collision", ("sans-serif", 20))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((cmin..cmax).log_scale(), (tmin * 0.9..1.05).log_scale())?;
    chart
        .configure_mesh()
        .x_desc("collisions per particle C")
        .y_desc("T / T0")
        .draw()?;
    for (i, (label, rows)) in curves.iter().enumerate() {
        let color = COLORS[i % COLORS.len()];
        chart
            .draw_series(LineSeries::new(points(rows), color.stroke_width(2)))?
            .label(label.clone())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .position(SeriesLabelPosition::LowerLeft)
        .draw()?;
    Ok(())
}
