//! End to end: `bbrl reproduce table2 --budget smoke` produces the report, the plots and
//! the metrics with all twelve rows (three rewards × PPO, NDP, BBRL-PPO, BBRL-TRPL);
//! killing it part-way and running it again finishes without redoing the runs that had
//! finished. The runs' metrics (timing aside) equal the golden values in
//! `tests/golden/`, taken from an earlier build, so a refactor that changes behaviour
//! fails here; so does Table 3's smoke run of pick-place (its four methods).

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use bbrl_tests::runs::{check_golden, finished_runs};
use bbrl_tests::workspace_root;

const BBRL: &str = env!("CARGO_BIN_EXE_bbrl-e2e");

/// Runs of the table at one seed: three rewards × four methods.
const RUNS: usize = 12;

/// The `done.json` of every finished run of the table under `results`.
fn done_files(results: &Path) -> Vec<PathBuf> {
    finished_runs(&results.join("table2"))
        .into_values()
        .map(|run| run.join("done.json"))
        .collect()
}

fn reproduce(results: &Path) -> Command {
    reproduce_table(results, "table2", &[])
}

fn reproduce_table(results: &Path, table: &str, extra: &[&str]) -> Command {
    let mut cmd = Command::new(BBRL);
    cmd.args([
        "reproduce",
        table,
        "--budget",
        "smoke",
        "--seeds",
        "1",
        "--jobs",
        "2",
    ])
    .args(extra)
    .arg("--configs")
    .arg(workspace_root().join("configs"))
    .arg("--results")
    .arg(results)
    .current_dir(workspace_root())
    .env("RUST_LOG", "warn");
    cmd
}

#[test]
fn smoke_reproduction_survives_a_kill_and_reports_twelve_rows() {
    let results = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reproduce-smoke");
    let _ = std::fs::remove_dir_all(&results);

    // First invocation: killed (with its children) as soon as one run has finished.
    let mut child = {
        use std::os::unix::process::CommandExt;
        reproduce(&results)
            .process_group(0)
            .spawn()
            .expect("bbrl starts")
    };
    let deadline = Instant::now() + Duration::from_secs(900);
    while done_files(&results).is_empty() {
        assert!(
            Instant::now() < deadline,
            "no run finished within 15 minutes"
        );
        if let Some(status) = child.try_wait().unwrap() {
            panic!("reproduce exited early with {status}");
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    let pgid = child.id().to_string();
    let killed = Command::new("kill")
        .args(["-KILL", "--", &format!("-{pgid}")])
        .status()
        .unwrap();
    assert!(killed.success());
    let _ = child.wait();
    let finished_before: Vec<(PathBuf, std::time::SystemTime)> = done_files(&results)
        .into_iter()
        .map(|p| {
            let t = std::fs::metadata(&p).unwrap().modified().unwrap();
            (p, t)
        })
        .collect();
    assert!(!finished_before.is_empty() && finished_before.len() < RUNS);

    // Second invocation: completes the rest.
    let out = reproduce(&results).output().unwrap();
    assert!(
        out.status.success(),
        "reproduce failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    for (path, modified) in &finished_before {
        let now = std::fs::metadata(path).unwrap().modified().unwrap();
        assert_eq!(&now, modified, "{} was redone", path.display());
    }
    assert_eq!(done_files(&results).len(), RUNS);

    let table = results.join("table2");
    let report = std::fs::read_to_string(table.join("report.md")).unwrap();
    // One row per reward × method in the results table, and again in the table of the
    // paper's own measures (box–goal distances).
    let section = |heading: &str| -> &str {
        let after = report
            .split(heading)
            .nth(1)
            .unwrap_or_else(|| panic!("no `{heading}` in:\n{report}"));
        after.split("\n## ").next().unwrap()
    };
    for heading in ["## Results", "## The paper's measures"] {
        let part = section(heading);
        for label in ["dense", "temporal sparse", "temporal-spatial sparse"] {
            for method in ["PPO", "NDP", "BBRL-PPO", "BBRL-TRPL"] {
                let row = format!("| {label} | {method} |");
                assert_eq!(
                    part.matches(&row).count(),
                    1,
                    "row `{row}` under {heading} in:\n{report}"
                );
            }
        }
    }
    assert!(
        report.contains(&format!("runs finished: {RUNS} of {RUNS}")),
        "{report}"
    );
    assert!(report.contains("Budget: **smoke**"));
    assert!(report.contains("## Provenance"));
    for file in ["curves.png", "curves.svg", "metrics.csv"] {
        let len = std::fs::metadata(table.join(file))
            .map(|m| m.len())
            .unwrap_or(0);
        assert!(len > 1000, "{file}: {len} bytes");
    }
    let csv = std::fs::read_to_string(table.join("metrics.csv")).unwrap();
    // Three smoke iterations per run.
    assert_eq!(csv.lines().count(), 1 + RUNS * 3, "{csv}");

    // The same behaviour as the build the golden values were taken from, the kill and
    // resume above included.
    assert_eq!(finished_runs(&table).len(), RUNS);
    check_golden(&table, "table2-smoke.json");
}

#[test]
fn table3_smoke_runs_of_pick_place_keep_their_golden_metrics() {
    let results = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reproduce-smoke-table3");
    let _ = std::fs::remove_dir_all(&results);
    let out = reproduce_table(&results, "table3", &["--tasks", "pick-place"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "reproduce failed:\n{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let table = results.join("table3");
    // Step-based and black-box pick-place, each method once.
    let runs: Vec<String> = finished_runs(&table).into_keys().collect();
    assert_eq!(
        runs,
        [
            "metaworld_pick_place/ndp/seed_0",
            "metaworld_pick_place/ppo/seed_0",
            "metaworld_pick_place_bb/bbrl_ppo/seed_0",
            "metaworld_pick_place_bb/bbrl_trpl/seed_0",
        ]
    );
    check_golden(&table, "table3-smoke-pick-place.json");
}
