//! Reading finished run directories without their timing, and checking a table's runs
//! against golden values committed under `tests/golden/`.
//!
//! A run's behaviour is its `metrics.jsonl` without the `time/…` metrics plus its
//! `done.json` without `wall_time_s`: the rest is a function of the seed and the code.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::{Map, Value};

/// Set to rewrite a golden file from the runs at hand instead of checking against it.
pub const BLESS_VAR: &str = "BBRL_BLESS_GOLDEN";

/// Relative tolerance of a golden comparison. Runs are bit-identical on one machine; the
/// tolerance only absorbs last-bit differences another CPU's maths library could make,
/// far below any change of behaviour (a changed default moves these metrics by 1e-3 or
/// more).
pub const GOLDEN_RTOL: f64 = 1e-9;

fn read_json(path: &Path) -> Value {
    let body = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A run's per-iteration metrics without the timing ones (`time/*`), by iteration.
pub fn metrics_without_times(dir: &Path) -> Vec<(u64, BTreeMap<String, Value>)> {
    let path = dir.join("metrics.jsonl");
    let body = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(body.ends_with('\n'), "{}: torn last line", path.display());
    body.lines()
        .map(|l| {
            let v: Value = serde_json::from_str(l).unwrap();
            let values = v["values"]
                .as_object()
                .unwrap()
                .iter()
                .filter(|(k, _)| !k.starts_with("time/"))
                .map(|(k, v)| (k.clone(), v.clone()))
                .collect();
            (v["iteration"].as_u64().unwrap(), values)
        })
        .collect()
}

/// A run's final summary (`done.json`) without the wall time.
pub fn summary_without_time(dir: &Path) -> Value {
    let mut v = read_json(&dir.join("done.json"));
    v.as_object_mut().unwrap().remove("wall_time_s");
    v
}

/// Every finished run directory (holding `done.json`) below `table/runs`, by its path
/// below the budget's folder (`<task>/<method>/seed_<k>` of `runs/<budget>/…`, the key the
/// golden files have used since before the budget was part of the path), sorted.
pub fn finished_runs(table: &Path) -> BTreeMap<String, PathBuf> {
    fn walk(dir: &Path, root: &Path, out: &mut BTreeMap<String, PathBuf>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(&p, root, out);
            } else if p.file_name().is_some_and(|n| n == "done.json") {
                let run = p.parent().unwrap().to_path_buf();
                let rel = run.strip_prefix(root).unwrap();
                let below_budget = match rel.iter().next().and_then(|c| c.to_str()) {
                    Some("smoke" | "short" | "paper") => rel.iter().skip(1).collect(),
                    _ => rel.to_path_buf(),
                };
                out.insert(below_budget.to_string_lossy().into_owned(), run);
            }
        }
    }
    let root = table.join("runs");
    let mut out = BTreeMap::new();
    walk(&root, &root, &mut out);
    out
}

/// The behaviour of a table's finished runs as one JSON value: for each run, its metrics
/// by iteration and its summary, without timing.
pub fn behaviour(table: &Path) -> Value {
    let mut runs = Map::new();
    for (rel, dir) in finished_runs(table) {
        let metrics: Vec<Value> = metrics_without_times(&dir)
            .into_iter()
            .map(|(iteration, values)| {
                serde_json::json!({ "iteration": iteration, "values": values })
            })
            .collect();
        runs.insert(
            rel,
            serde_json::json!({ "metrics": metrics, "done": summary_without_time(&dir) }),
        );
    }
    serde_json::json!({ "runs": runs })
}

fn numbers_agree(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= GOLDEN_RTOL * a.abs().max(b.abs())
}

/// Every place where `got` differs from `want`, as `path: want … got …` lines.
pub fn differences(want: &Value, got: &Value) -> Vec<String> {
    fn go(path: &str, want: &Value, got: &Value, out: &mut Vec<String>) {
        match (want, got) {
            (Value::Object(w), Value::Object(g)) => {
                for (k, wv) in w {
                    match g.get(k) {
                        Some(gv) => go(&format!("{path}/{k}"), wv, gv, out),
                        None => out.push(format!("{path}/{k}: missing (want {wv})")),
                    }
                }
                for k in g.keys().filter(|k| !w.contains_key(*k)) {
                    out.push(format!("{path}/{k}: not in the golden file"));
                }
            }
            (Value::Array(w), Value::Array(g)) => {
                if w.len() != g.len() {
                    out.push(format!("{path}: {} entries, want {}", g.len(), w.len()));
                }
                for (i, (wv, gv)) in w.iter().zip(g).enumerate() {
                    go(&format!("{path}[{i}]"), wv, gv, out);
                }
            }
            (Value::Number(w), Value::Number(g)) => {
                let (w, g) = (w.as_f64().unwrap(), g.as_f64().unwrap());
                if !numbers_agree(w, g) {
                    out.push(format!("{path}: want {w:e}, got {g:e}"));
                }
            }
            _ if want == got => {}
            _ => out.push(format!("{path}: want {want}, got {got}")),
        }
    }
    let mut out = Vec::new();
    go("", want, got, &mut out);
    out
}

/// Checks a table's finished runs against `tests/golden/<name>`; with
/// `BBRL_BLESS_GOLDEN=1` set, rewrites that file from them instead.
///
/// Panics with the differing values (run, iteration, metric) when they disagree.
pub fn check_golden(table: &Path, name: &str) {
    let got = behaviour(table);
    let path = golden_path(name);
    if std::env::var_os(BLESS_VAR).is_some() {
        let body = serde_json::to_string_pretty(&got).unwrap();
        std::fs::write(&path, body + "\n").unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let want = read_json(&path);
    assert_no_differences(&differences(&want, &got), &path);
}

fn golden_path(name: &str) -> PathBuf {
    crate::workspace_root().join("tests/golden").join(name)
}

/// Panics with the number of differing values, the first 30 of them, and how to rewrite
/// the golden file when the change is intended.
fn assert_no_differences(diffs: &[String], path: &Path) {
    if diffs.is_empty() {
        return;
    }
    let mut msg = format!(
        "{} values differ from {} (first 30 below). If the change of behaviour is \
         intended, rewrite the file with {BLESS_VAR}=1 (the test that checks all of its \
         runs) and say why in the commit.\n",
        diffs.len(),
        path.display()
    );
    for d in diffs.iter().take(30) {
        let _ = writeln!(msg, "  {d}");
    }
    panic!("{msg}");
}

/// Checks that every finished run of a table equals the run of the same key in
/// `tests/golden/<name>`, which may hold more runs than the table (a sweep of some of
/// Table 2's smoke runs against the golden values of all twelve). Never rewrites the
/// file: the test that checks all of its runs does that.
///
/// Panics when the table has no finished run, when a run is not in the golden file, or
/// with the differing values.
pub fn check_golden_subset(table: &Path, name: &str) {
    let got = behaviour(table);
    let path = golden_path(name);
    let want = read_json(&path);
    let (got_runs, want_runs) = (
        got["runs"].as_object().unwrap(),
        want["runs"].as_object().unwrap(),
    );
    assert!(
        !got_runs.is_empty(),
        "no finished run below {}",
        table.display()
    );
    let missing: Vec<&String> = got_runs
        .keys()
        .filter(|k| !want_runs.contains_key(*k))
        .collect();
    assert!(missing.is_empty(), "{missing:?} not in {}", path.display());
    let want_here: Map<String, Value> = want_runs
        .iter()
        .filter(|(k, _)| got_runs.contains_key(*k))
        .map(|(k, v)| (k.clone(), v.clone()))
        .collect();
    assert_no_differences(
        &differences(&serde_json::json!({ "runs": want_here }), &got),
        &path,
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn differences_name_each_changed_missing_or_extra_value() {
        let want =
            json!({"runs": {"a": {"metrics": [{"iteration": 1, "values": {"x": 1.0, "y": 2.0}}]}}});
        assert!(differences(&want, &want).is_empty());
        let got = json!({"runs": {"a": {"metrics": [{"iteration": 1, "values": {"x": 1.0 + 1e-12, "z": 3.0}}]}}});
        let d = differences(&want, &got);
        assert_eq!(d.len(), 2, "{d:?}");
        assert!(
            d[0].contains("/runs/a/metrics[0]/values/y: missing"),
            "{d:?}"
        );
        assert!(d[1].contains("values/z: not in the golden file"), "{d:?}");
        let moved = json!({"runs": {"a": {"metrics": [{"iteration": 1, "values": {"x": 1.001, "y": 2.0}}]}}});
        let d = differences(&want, &moved);
        assert_eq!(d.len(), 1, "{d:?}");
        assert!(d[0].contains("values/x: want 1e0, got 1.001e0"), "{d:?}");
        let shorter = json!({"runs": {"a": {"metrics": []}}});
        assert_eq!(differences(&want, &shorter).len(), 1);
    }
}
