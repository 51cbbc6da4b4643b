//! Learning-curve plots (plotters): one row of panels per quantity (success rate,
//! return), one panel per task variant, one line per method, shaded min–max band over
//! seeds; written as PNG and SVG.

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

/// One row of panels: one quantity (success rate, return) for every task variant.
#[derive(Clone, Debug, PartialEq)]
pub struct CurveRow {
    /// The y-axis description.
    pub y_desc: &'static str,
    /// A fixed y range (success rate: 0–1), or `None` to fit the data.
    pub y_range: Option<(f64, f64)>,
    /// The row's curves.
    pub curves: Vec<Curve>,
}

/// Draws the rows of curves (one row per quantity, one column per task variant) into
/// `png` and `svg`.
pub fn plot_curves(
    png: &Path,
    svg: &Path,
    title: &str,
    labels: &[String],
    rows: &[CurveRow],
) -> Result<(), BenchError> {
    let width = 480 * labels.len().max(1) as u32;
    let size = (width, 40 + 360 * rows.len().max(1) as u32);
    {
        let root = BitMapBackend::new(png, size).into_drawing_area();
        draw(&root, title, labels, rows).map_err(|e| plot_error(png, e))?;
        root.present().map_err(|e| plot_error(png, e))?;
    }
    {
        let root = SVGBackend::new(svg, size).into_drawing_area();
        draw(&root, title, labels, rows).map_err(|e| plot_error(svg, e))?;
        root.present().map_err(|e| plot_error(svg, e))?;
    }
    Ok(())
}

/// The y range of a row: its fixed range, or the data's with a 5 % margin (a flat or
/// empty row gets a unit range around its value).
fn y_range(row: &CurveRow) -> (f64, f64) {
    if let Some(r) = row.y_range {
        return r;
    }
    let (lo, hi) = row
        .curves
        .iter()
        .flat_map(|c| c.points.iter().flat_map(|p| [p.1, p.2, p.3]))
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo < 1e-12 {
        return (lo - 0.5, hi + 0.5);
    }
    let m = 0.05 * (hi - lo);
    (lo - m, hi + m)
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
    rows: &[CurveRow],
) -> DrawResult<DB> {
    root.fill(&WHITE)?;
    let root = root.titled(title, ("sans-serif", 22))?;
    let cols = labels.len().max(1);
    let panels = root.split_evenly((rows.len().max(1), cols));
    for (k, panel) in panels.iter().enumerate() {
        let (Some(row), Some(label)) = (rows.get(k / cols), labels.get(k % cols)) else {
            continue;
        };
        let (y_lo, y_hi) = y_range(row);
        let mine: Vec<&Curve> = row.curves.iter().filter(|c| &c.label == label).collect();
        let x_max = mine
            .iter()
            .flat_map(|c| c.points.iter().map(|p| p.0))
            .fold(1.0f64, f64::max);
        let mut chart = ChartBuilder::on(panel)
            .caption(label, ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..x_max * 1.02, y_lo..y_hi)?;
        chart
            .configure_mesh()
            .x_desc("environment interactions")
            .y_desc(row.y_desc)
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
