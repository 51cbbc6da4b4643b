//! Learning-curve plots (plotters): one panel per task variant, one line per method,
//! shaded min–max band over seeds; written as PNG and SVG.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::BenchError;

/// One method's curve on one task variant: `(interactions, mean, low, high)` points.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Task variant label (the panel).
    pub label: String,
    /// Method name (the line).
    pub method: String,
    /// Points in increasing interactions.
    pub points: Vec<(f64, f64, f64, f64)>,
}

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

fn colour_of(method: &str) -> RGBColor {
    match method {
        "PPO" => COLOURS[0],
        "NDP" => COLOURS[1],
        "BBRL-PPO" => COLOURS[2],
        _ => COLOURS[3],
    }
}

/// Draws the curves into `png` and `svg`.
pub fn plot_curves(
    png: &Path,
    svg: &Path,
    title: &str,
    labels: &[String],
    curves: &[Curve],
) -> Result<(), BenchError> {
    let width = 480 * labels.len().max(1) as u32;
    let size = (width, 400);
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw(&root, title, labels, curves).map_err(|e| plot_error(png, e))?;
        root.present().map_err(|e| plot_error(png, e))?;
    }
    {
        let root = SVGBackend::new(svg, size).into_drawing_area();
        draw(&root, title, labels, curves).map_err(|e| plot_error(svg, e))?;
        root.present().map_err(|e| plot_error(svg, e))?;
    }
    Ok(())
}

fn plot_error(path: &Path, e: impl std::fmt::Display) -> BenchError {
    BenchError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

type DrawResult<DB> = Result<(), DrawingAreaErrorKind<<DB as DrawingBackend>::ErrorType>>;

fn draw<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    labels: &[String],
    curves: &[Curve],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let panels = root.split_evenly((1, labels.len().max(1)));
    for (panel, label) in panels.iter().zip(labels) {
        let mine: Vec<&Curve> = curves.iter().filter(|c| &c.label == label).collect();
        let x_max = mine
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .fold(1.0f64, f64::max);
        let mut chart = ChartBuilder::on(panel)
            .caption(label, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..x_max * 1.02, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("environment interactions")
            .y_desc("success rate")
            .x_label_formatter(&|x| format!("{x:.1e}"))
            .draw()?;
        for curve in mine {
            let colour = colour_of(&curve.method);
            let mut band: Vec<(f64, f64)> = curve.points.iter().map(|p| (p.0, p.3)).collect();
            band.extend(curve.points.iter().rev().map(|p| (p.0, p.2)));
            if band.len() >= 3 {
                chart.draw_series(std::iter::once(Polygon::new(
                    band,
                    colour.mix(0.2).filled(),
                )))?;
            }
            chart
                .draw_series(LineSeries::new(
                    curve.points.iter().map(|p| (p.0, p.1)),
                    colour.stroke_width(2),
                ))?
                .label(curve.method.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 18, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperLeft)
            .draw()?;
    }
    Ok(())
}
