//! Run directories: everything one training run leaves behind.
//!
//! ```text
//! <results>/table<N>/runs/<budget>/<task>/<method>/seed_<k>/
//!     run.json          what was run (RunSpec)
//!     config.toml       the resolved experiment config
//!     provenance.json   commit, versions, model digests, machine
//!     metrics.jsonl     one record per iteration (also metrics.csv)
//!     checkpoint/       the latest checkpoint (written to a temporary name, then renamed)
//!     done.json         the final summary; present only when the run finished
//! ```
//! Reports read run directories only, so local and cluster runs report the same way.
//!
//! The budget is part of the path, so the runs of one cell at two budgets live side by
//! side and a finished run of one budget is never taken for a finished run of another.
//! Run directories written before that (`…/runs/<task>/<method>/seed_<k>/`) are still
//! found by [`locate`] when their `run.json` is exactly the planned run, and every reader
//! checks a finished run's `run.json` against the planned run ([`check_spec`]).

use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::config::{BudgetLevel, Method};

/// What one run is: the coordinates of a cell of a table, a seed and a budget.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunSpec {
    /// Appendix table.
    pub table: u8,
    /// Task variant label (report row).
    pub label: String,
    /// Registered task name the method runs.
    pub task: String,
    /// Method.
    pub method: Method,
    /// Seed.
    pub seed: u64,
    /// Budget level.
    pub budget: BudgetLevel,
    /// Iterations to run (derived from the budget and the samples per iteration).
    pub iterations: u64,
}

/// The summary a finished run writes.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Iterations completed.
    pub iterations: u64,
    /// Environment interactions used.
    pub interactions: u64,
    /// Success rate of the deterministic mean policy at the end.
    pub final_success_rate: f64,
    /// Mean return of the deterministic mean policy at the end.
    pub final_return: f64,
    /// Episodes of the final evaluation.
    pub eval_episodes: usize,
    /// The task's own measures of the final evaluation (`task/<metric>` means, e.g. the
    /// hopper's maximum height); empty in run directories written before they were kept.
    #[serde(default)]
    pub final_metrics: BTreeMap<String, f64>,
    /// Wall time of the whole run (over all resumptions), seconds.
    pub wall_time_s: f64,
}

/// One per-iteration record as stored in `metrics.jsonl`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricRecord {
    /// Iteration number, from 1.
    pub iteration: u64,
    /// Namespaced metric values (`charts/success_rate`, `losses/policy`, ...).
    pub values: BTreeMap<String, f64>,
}

/// File names inside a run directory.
pub const RUN_JSON: &str = "run.json";
/// Resolved config.
pub const CONFIG_TOML: &str = "config.toml";
/// Provenance record.
pub const PROVENANCE_JSON: &str = "provenance.json";
/// Per-iteration metrics, one JSON object per line.
pub const METRICS_JSONL: &str = "metrics.jsonl";
/// Per-iteration metrics as CSV.
pub const METRICS_CSV: &str = "metrics.csv";
/// Checkpoint folder.
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// Present once the run finished.
pub const DONE_JSON: &str = "done.json";

/// The directory of one run below a results folder:
/// `<results>/table<N>/runs/<budget>/<task>/<method>/seed_<k>`.
pub fn run_dir(results: &Path, spec: &RunSpec) -> PathBuf {
    cell_dir(&runs_root(results, spec).join(spec.budget.name()), spec)
}

/// Where the run directory of `spec` was before the budget was part of the path:
/// `<results>/table<N>/runs/<task>/<method>/seed_<k>`.
pub fn legacy_run_dir(results: &Path, spec: &RunSpec) -> PathBuf {
    cell_dir(&runs_root(results, spec), spec)
}

/// `<results>/table<N>/runs`.
fn runs_root(results: &Path, spec: &RunSpec) -> PathBuf {
    results.join(format!("table{}", spec.table)).join("runs")
}

/// `<below>/<task>/<method>/seed_<k>`.
fn cell_dir(below: &Path, spec: &RunSpec) -> PathBuf {
    below
        .join(&spec.task)
        .join(spec.method.slug())
        .join(format!("seed_{}", spec.seed))
}

/// The directory that holds (or will hold) the run of `spec`: [`run_dir`], unless that
/// does not exist and the older layout's [`legacy_run_dir`] holds a `run.json` equal to
/// `spec`. A directory of the older layout whose `run.json` is another run (another
/// budget, say), unreadable or missing, is not this run and is left alone.
pub fn locate(results: &Path, spec: &RunSpec) -> PathBuf {
    let dir = run_dir(results, spec);
    if dir.exists() {
        return dir;
    }
    let legacy = legacy_run_dir(results, spec);
    let path = legacy.join(RUN_JSON);
    if path.is_file() {
        match read_json::<RunSpec>(&path) {
            Ok(stored) if stored == *spec => return legacy,
            Ok(_) => {}
            Err(e) => tracing::warn!("{e}; not taken for the planned run"),
        }
    }
    dir
}

/// Checks that a finished run in `dir` is the run `spec`: a finished run (`done.json`)
/// whose `run.json` is another run (another budget or iteration count, say) is a
/// [`BenchError::RunMismatch`] naming the directory and what differs, never a result of
/// the planned run. An unfinished run passes: training resumes it as `spec` (and refuses
/// it if its configuration differs), which may extend it to more iterations.
pub fn check_spec(dir: &Path, spec: &RunSpec) -> Result<(), BenchError> {
    let path = dir.join(RUN_JSON);
    if !path.is_file() || !dir.join(DONE_JSON).is_file() {
        return Ok(());
    }
    let stored: RunSpec = read_json(&path)?;
    if stored == *spec {
        return Ok(());
    }
    let mut differences = Vec::new();
    let mut differ = |field: &str, stored: String, planned: String| {
        if stored != planned {
            differences.push(format!("{field} {stored} (planned: {planned})"));
        }
    };
    differ("table", stored.table.to_string(), spec.table.to_string());
    differ("label", stored.label.clone(), spec.label.clone());
    differ("task", stored.task.clone(), spec.task.clone());
    differ(
        "method",
        stored.method.slug().to_string(),
        spec.method.slug().to_string(),
    );
    differ("seed", stored.seed.to_string(), spec.seed.to_string());
    differ(
        "budget",
        stored.budget.name().to_string(),
        spec.budget.name().to_string(),
    );
    differ(
        "iterations",
        stored.iterations.to_string(),
        spec.iterations.to_string(),
    );
    Err(BenchError::RunMismatch {
        dir: dir.to_path_buf(),
        differences,
    })
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, then rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), BenchError> {
    let io = |source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = path.with_extension("tmp");
    let mut file = std::fs::File::create(&tmp).map_err(io)?;
    file.write_all(bytes).map_err(io)?;
    file.sync_all().map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}

/// Reads a JSON file into `T`, naming the file on failure.
pub fn read_json<T: for<'de> Deserialize<'de>>(path: &Path) -> Result<T, BenchError> {
    let text = std::fs::read_to_string(path).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    serde_json::from_str(&text).map_err(|e| BenchError::Corrupt {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

/// Writes `value` as pretty JSON, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<(), BenchError> {
    let text = serde_json::to_string_pretty(value).map_err(|e| BenchError::Corrupt {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    write_atomic(path, text.as_bytes())
}

/// Reads the metrics of a run.
///
/// The records must be those of iterations 1, 2, 3, … in order, once each; anything
/// else is a [`BenchError::Corrupt`] naming the file and the line. A last line without
/// its newline that does not parse is an append cut short by a kill and is dropped.
///
/// With `up_to = Some(k)` (resuming from a checkpoint at iteration `k`) the records
/// past `k`, written after that checkpoint by an interrupted invocation, are dropped,
/// and the records of iterations 1 to `k` must all be present: a file that stops short
/// of the checkpoint (missing, or cut before iteration `k`) is a
/// [`BenchError::MetricsBehindCheckpoint`], since resuming would leave a gap in the
/// curve. So a torn last line is dropped only when it lies after the checkpoint.
pub fn read_metrics(dir: &Path, up_to: Option<u64>) -> Result<Vec<MetricRecord>, BenchError> {
    let path = dir.join(METRICS_JSONL);
    let behind = |path: &Path, found: u64, detail: &str| BenchError::MetricsBehindCheckpoint {
        path: path.to_path_buf(),
        found,
        checkpoint: up_to.unwrap_or(0),
        detail: detail.to_string(),
    };
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return match up_to {
                Some(k) if k > 0 => Err(behind(&path, 0, "the file is missing")),
                _ => Ok(Vec::new()),
            };
        }
        Err(source) => return Err(BenchError::Io { path, source }),
    };
    let corrupt = |line: usize, message: String| BenchError::Corrupt {
        path: path.clone(),
        message: format!("line {line}: {message}"),
    };
    let mut out = Vec::new();
    let mut seen = 0u64;
    let mut torn = None;
    let lines: Vec<&str> = text.lines().collect();
    for (i, line) in lines.iter().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let record: MetricRecord = match serde_json::from_str(line) {
            Ok(r) => r,
            Err(_) if i + 1 == lines.len() && !text.ends_with('\n') => {
                torn = Some(i + 1);
                break;
            }
            Err(e) => return Err(corrupt(i + 1, e.to_string())),
        };
        if record.iteration != seen + 1 {
            return Err(corrupt(
                i + 1,
                format!(
                    "record of iteration {} where iteration {} was expected (records run \
                     1, 2, 3, … once each)",
                    record.iteration,
                    seen + 1
                ),
            ));
        }
        seen = record.iteration;
        if up_to.is_none_or(|n| record.iteration <= n) {
            out.push(record);
        }
    }
    if let Some(k) = up_to
        && seen < k
    {
        let detail = match torn {
            Some(line) => format!("line {line} is cut short"),
            None => "the file ends there".to_string(),
        };
        return Err(behind(&path, seen, &detail));
    }
    Ok(out)
}

/// Rewrites `metrics.jsonl` and `metrics.csv` from `records` (atomically).
pub fn write_metrics(dir: &Path, records: &[MetricRecord]) -> Result<(), BenchError> {
    let mut jsonl = String::new();
    for r in records {
        jsonl.push_str(&serde_json::to_string(r).expect("metric records serialise"));
        jsonl.push('\n');
    }
    write_atomic(&dir.join(METRICS_JSONL), jsonl.as_bytes())?;
    write_atomic(&dir.join(METRICS_CSV), metrics_csv(records).as_bytes())
}

/// The CSV form of metric records: `iteration` then every metric name, sorted.
pub fn metrics_csv(records: &[MetricRecord]) -> String {
    let mut names: Vec<&String> = records.iter().flat_map(|r| r.values.keys()).collect();
    names.sort();
    names.dedup();
    let mut csv = String::from("iteration");
    for n in &names {
        csv.push(',');
        csv.push_str(n);
    }
    csv.push('\n');
    for r in records {
        csv.push_str(&r.iteration.to_string());
        for n in &names {
            csv.push(',');
            if let Some(v) = r.values.get(*n) {
                csv.push_str(&v.to_string());
            }
        }
        csv.push('\n');
    }
    csv
}

#[cfg(test)]
mod tests {
    use super::*;

    fn record(iteration: u64, pairs: &[(&str, f64)]) -> MetricRecord {
        MetricRecord {
            iteration,
            values: pairs.iter().map(|(k, v)| (k.to_string(), *v)).collect(),
        }
    }

    #[test]
    fn metrics_round_trip_and_truncate_after_the_checkpoint() {
        let dir = std::env::temp_dir().join(format!("bench-rundir-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let records = vec![
            record(1, &[("charts/success_rate", 0.0), ("losses/policy", 1.5)]),
            record(2, &[("charts/success_rate", 0.25)]),
            record(3, &[("charts/success_rate", 0.5)]),
        ];
        write_metrics(&dir, &records).unwrap();
        assert_eq!(read_metrics(&dir, None).unwrap(), records);
        assert_eq!(read_metrics(&dir, Some(2)).unwrap(), records[..2].to_vec());
        let csv = std::fs::read_to_string(dir.join(METRICS_CSV)).unwrap();
        assert_eq!(
            csv,
            "iteration,charts/success_rate,losses/policy\n1,0,1.5\n2,0.25,\n3,0.5,\n"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_corrupt_metrics_line_is_an_error_naming_the_line() {
        let dir = std::env::temp_dir().join(format!("bench-corrupt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join(METRICS_JSONL),
            "{\"iteration\":1,\"values\":{}}\nnot json\n",
        )
        .unwrap();
        let err = read_metrics(&dir, None).unwrap_err().to_string();
        assert!(err.contains("line 2"), "{err}");
        // The same garbage as an unterminated last line is a cut-short append: dropped.
        std::fs::write(
            dir.join(METRICS_JSONL),
            "{\"iteration\":1,\"values\":{}}\n{\"itera",
        )
        .unwrap();
        assert_eq!(read_metrics(&dir, None).unwrap().len(), 1);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
