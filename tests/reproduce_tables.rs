//! End to end: the same entry point runs the tables whose tasks arrived after Table 2
//! (3 Meta-World, 4 hopper jump, 5 beer pong, 6 table tennis): a smoke reproduction of
//! BBRL-TRPL per table (Table 3: its reach task) finishes, writes the report with its row,
//! the curves and the metrics, and every iteration of the run is in the table's
//! `metrics.csv`.

use std::path::PathBuf;
use std::process::Command;

use bbrl_tests::workspace_root;

const BBRL: &str = env!("CARGO_BIN_EXE_bbrl-e2e");

#[test]
fn tables_3_to_6_reproduce_through_the_same_entry_point() {
    let root = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("reproduce-tables");
    let _ = std::fs::remove_dir_all(&root);
    for (table, label, tasks) in [
        (3u8, "reach", Some("reach")),
        (4, "jump", None),
        (5, "beer pong", None),
        (6, "4d", None),
    ] {
        let results = root.join(format!("table{table}"));
        let mut cmd = Command::new(BBRL);
        cmd.args([
            "reproduce",
            &format!("table{table}"),
            "--budget",
            "smoke",
            "--seeds",
            "1",
            "--jobs",
            "1",
            "--methods",
            "bbrl_trpl",
        ]);
        if let Some(tasks) = tasks {
            cmd.args(["--tasks", tasks]);
        }
        let out = cmd
            .arg("--configs")
            .arg(workspace_root().join("configs"))
            .arg("--results")
            .arg(&results)
            .current_dir(workspace_root())
            .env("RUST_LOG", "warn")
            .output()
            .expect("bbrl starts");
        assert!(
            out.status.success(),
            "table {table}: {}\n{}",
            out.status,
            String::from_utf8_lossy(&out.stderr)
        );
        let dir = results.join(format!("table{table}"));
        let report = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
        let row = report
            .lines()
            .find(|l| l.starts_with(&format!("| {label} | BBRL-TRPL |")))
            .unwrap_or_else(|| panic!("table {table}: no BBRL-TRPL row for {label}:\n{report}"));
        assert!(
            row.ends_with("| 1/1 |"),
            "table {table}: run not finished: {row}"
        );
        for f in ["curves.png", "curves.svg", "metrics.csv"] {
            let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
            assert!(len > 0, "table {table}: {f} missing or empty");
        }
        // The smoke budget is three iterations: one metrics row per iteration.
        let csv = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics.csv");
        assert_eq!(csv.lines().count(), 1 + 3, "table {table}: {csv}");
    }
}
