//! The learning curves and the combined `metrics.csv`: writing, reading back, binning.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use super::data::{INTERACTIONS_KEY, RETURN_KEY, RunMetrics, RunState, SUCCESS_KEY};
use crate::BenchError;
use crate::config::Method;
use crate::plot::{CURVE_BINS, Curve, CurveRow, binned_curve, plot_curves};
use crate::rundir::MetricRecord;
use crate::stats::Bootstrap;

/// Writes `curves.png` and `curves.svg` into `out`: success rate (top row, only where the
/// task has a success criterion) and mean return (bottom row) of the sampled episodes,
/// binned (see [`curves_of`]).
pub fn write_curves(
    out: &Path,
    title: &str,
    runs: &[RunMetrics],
    with_success: bool,
) -> Result<(), BenchError> {
    let mut labels: Vec<String> = Vec::new();
    for r in runs {
        if !labels.contains(&r.label) {
            labels.push(r.label.clone());
        }
    }
    let rows = curve_rows(runs, with_success);
    plot_curves(
        &out.join("curves.png"),
        &out.join("curves.svg"),
        title,
        &labels,
        &rows,
    )?;
    Ok(())
}

/// The rows of the curve figure: success rate on [0, 1] (when `with_success`: the task has
/// a success criterion) and mean return.
pub fn curve_rows(runs: &[RunMetrics], with_success: bool) -> Vec<CurveRow> {
    let success = with_success.then(|| CurveRow {
        y_desc: "success rate",
        y_range: Some((0.0, 1.0)),
        curves: curves_of(runs, SUCCESS_KEY),
    });
    let ret = CurveRow {
        y_desc: "mean return",
        y_range: None,
        curves: curves_of(runs, RETURN_KEY),
    };
    success.into_iter().chain([ret]).collect()
}

/// Reads a combined `metrics.csv` (as [`combined_csv`] writes it: `table, label, task,
/// method, seed, iteration`, then one column per metric; empty cells are absent values).
pub fn parse_combined_csv(path: &Path, text: &str) -> Result<Vec<RunMetrics>, BenchError> {
    let corrupt = |line: usize, message: String| BenchError::Corrupt {
        path: path.to_path_buf(),
        message: format!("line {line}: {message}"),
    };
    let mut lines = text.lines().enumerate();
    let (_, header) = lines
        .next()
        .ok_or_else(|| corrupt(1, "empty file".into()))?;
    let header: Vec<&str> = header.split(',').collect();
    const FRONT: [&str; 6] = ["table", "label", "task", "method", "seed", "iteration"];
    if header.len() < FRONT.len() || header[..FRONT.len()] != FRONT {
        return Err(corrupt(
            1,
            format!("the header must start with {}", FRONT.join(",")),
        ));
    }
    let mut out: Vec<RunMetrics> = Vec::new();
    for (i, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(corrupt(
                i + 1,
                format!(
                    "{} cells where the header has {}",
                    cells.len(),
                    header.len()
                ),
            ));
        }
        let method = Method::from_slug(cells[3])
            .ok_or_else(|| corrupt(i + 1, format!("unknown method `{}`", cells[3])))?;
        let seed: u64 = cells[4]
            .parse()
            .map_err(|e| corrupt(i + 1, format!("seed `{}`: {e}", cells[4])))?;
        let iteration: u64 = cells[5]
            .parse()
            .map_err(|e| corrupt(i + 1, format!("iteration `{}`: {e}", cells[5])))?;
        let mut values = BTreeMap::new();
        for (name, cell) in header.iter().zip(&cells).skip(FRONT.len()) {
            if !cell.is_empty() {
                let v: f64 = cell
                    .parse()
                    .map_err(|e| corrupt(i + 1, format!("{name} `{cell}`: {e}")))?;
                values.insert(name.to_string(), v);
            }
        }
        let record = MetricRecord { iteration, values };
        match out
            .iter_mut()
            .find(|r| r.label == cells[1] && r.method == method && r.seed == seed)
        {
            Some(run) => run.records.push(record),
            None => out.push(RunMetrics {
                label: cells[1].to_string(),
                method,
                seed,
                records: vec![record],
            }),
        }
    }
    Ok(out)
}

/// All runs' per-iteration metrics in one CSV, with the run's coordinates in front.
pub fn combined_csv(runs: &[RunState]) -> String {
    let mut names: Vec<&String> = runs
        .iter()
        .flat_map(|r| r.metrics.iter().flat_map(|m| m.values.keys()))
        .collect();
    names.sort();
    names.dedup();
    let mut csv = String::from("table,label,task,method,seed,iteration");
    for n in &names {
        csv.push(',');
        csv.push_str(n);
    }
    csv.push('\n');
    for r in runs {
        for m in &r.metrics {
            let _ = write!(
                csv,
                "{},{},{},{},{},{}",
                r.spec.table,
                r.spec.label,
                r.spec.task,
                r.spec.method.slug(),
                r.spec.seed,
                m.iteration
            );
            for n in &names {
                csv.push(',');
                if let Some(v) = m.values.get(*n) {
                    csv.push_str(&v.to_string());
                }
            }
            csv.push('\n');
        }
    }
    csv
}

/// Curves of the per-iteration metric `key` (e.g. [`SUCCESS_KEY`], [`RETURN_KEY`]) per
/// (label, method): each run's `(interactions, value)` records binned on a common grid
/// of [`CURVE_BINS`] intervals, IQM over seeds with the bootstrap band
/// ([`binned_curve`]).
pub fn curves_of(runs: &[RunMetrics], key: &str) -> Vec<Curve> {
    let boot = Bootstrap::default();
    let mut labels: Vec<&String> = Vec::new();
    for r in runs {
        if !labels.contains(&&r.label) {
            labels.push(&r.label);
        }
    }
    let mut methods: Vec<Method> = runs.iter().map(|r| r.method).collect();
    methods.sort();
    methods.dedup();
    let mut out = Vec::new();
    for label in labels {
        for &method in &methods {
            let series: Vec<Vec<(f64, f64)>> = runs
                .iter()
                .filter(|r| &r.label == label && r.method == method && !r.records.is_empty())
                .map(|r| {
                    r.records
                        .iter()
                        .filter_map(|m| {
                            Some((*m.values.get(INTERACTIONS_KEY)?, *m.values.get(key)?))
                        })
                        .collect()
                })
                .collect();
            if series.is_empty() {
                continue;
            }
            out.push(Curve {
                label: label.clone(),
                method: method.display_name().to_string(),
                points: binned_curve(&series, CURVE_BINS, &boot),
            });
        }
    }
    out
}
