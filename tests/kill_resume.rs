//! Runs survive a kill at any moment, and damaged run directories fail loudly.
//!
//! `bbrl train` on a small BBRL-TRPL run of the 5-link reacher (checkpoint after every
//! iteration) is killed with SIGKILL several times over at seeded random moments —
//! after a random delay, a random time into an iteration, and inside the checkpoint
//! write (half the temporary file written; temporary file complete; previous
//! checkpoint kept but the new one not renamed yet), the write window being hit
//! deterministically through the checkpoint writer's test hook
//! (`BBRL_CHECKPOINT_PAUSE`). Once the latest checkpoint is damaged on purpose, so the
//! resume must fall back to the previous one. Every resume alternates the worker
//! thread count. The end must be exactly the run an uninterrupted invocation with one
//! thread writes: every per-iteration metric but the `time/…` ones, bit for bit, in
//! `metrics.jsonl` and `metrics.csv`, and the final evaluation in `done.json`.
//!
//! The damaged-file cases that have no recovery (a truncated only checkpoint, metrics
//! that stop before the checkpoint, a run directory without its `config.toml`) must end
//! the run with an error naming the file, never a panic and never a run that carries on.

use std::collections::BTreeMap;
use std::fs;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use bbrl_tests::runs::{metrics_without_times, summary_without_time};
use bbrl_tests::workspace_root;

const BBRL: &str = env!("CARGO_BIN_EXE_bbrl-e2e");
/// Iterations of the run (one checkpoint after each).
const ITERATIONS: u64 = 20;
/// Seed of the run.
const RUN_SEED: u64 = 5;
/// Seed of the kill schedule (`BBRL_KILL_SEED` overrides it, to explore others).
const KILL_SEED: u64 = 0x6b69_6c6c;
/// Longest a single invocation may take before the test gives up on it.
const TIMEOUT: Duration = Duration::from_secs(120);

/// SplitMix64: a small seeded generator for the kill schedule.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in `lo..=hi`.
    fn range(&mut self, lo: u64, hi: u64) -> u64 {
        lo + self.next() % (hi - lo + 1)
    }
}

/// A fresh scratch folder below the test target's temporary directory.
fn scratch(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("kill-resume")
        .join(name);
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// Table 1's BBRL-TRPL file with fewer samples and epochs, so an iteration is quick;
/// written into `dir`.
fn small_config(dir: &Path) -> PathBuf {
    let text = fs::read_to_string(workspace_root().join("configs/table1/bbrl_trpl.toml")).unwrap();
    let mut small = text.clone();
    for (row, value) in [("number_samples", "16"), ("epochs", "10")] {
        let line = text
            .lines()
            .find(|l| l.starts_with(&format!("{row} = ")))
            .unwrap_or_else(|| panic!("table1/bbrl_trpl.toml has no `{row}` row"));
        small = small.replace(line, &format!("{row} = {value}"));
    }
    let path = dir.join("bbrl_trpl.toml");
    fs::write(&path, small).unwrap();
    path
}

fn train(config: &Path, out: &Path, iterations: u64, threads: usize) -> Command {
    let mut cmd = Command::new(BBRL);
    cmd.arg("train")
        .arg("--config")
        .arg(config)
        .args(["--task", "dense", "--seed", &RUN_SEED.to_string()])
        .args(["--iterations", &iterations.to_string()])
        .arg("--out")
        .arg(out)
        .args(["--threads", &threads.to_string(), "--quiet"])
        .current_dir(workspace_root())
        .env("RUST_LOG", "warn")
        .env_remove("BBRL_CHECKPOINT_PAUSE")
        .stdout(Stdio::null());
    cmd
}

fn text(out: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

/// Complete lines of `metrics.jsonl` (0 when absent).
fn metric_lines(dir: &Path) -> usize {
    fs::read_to_string(dir.join("metrics.jsonl"))
        .map(|t| t.matches('\n').count())
        .unwrap_or(0)
}

/// Waits until `ready` holds, failing if the run ends or takes too long first.
fn wait_for(child: &mut Child, what: &str, mut ready: impl FnMut() -> bool) {
    let deadline = Instant::now() + TIMEOUT;
    while !ready() {
        if let Some(status) = child.try_wait().unwrap() {
            panic!("the run ended ({status}) before {what}");
        }
        assert!(Instant::now() < deadline, "no {what} within {TIMEOUT:?}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn sigkill(child: &mut Child) {
    // `Child::kill` sends SIGKILL on Unix.
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "killed run reported success");
}

/// A run's per-iteration metrics without the timing ones, by iteration; every value as
/// its bit pattern.
fn metrics_bits_without_times(dir: &Path) -> Vec<(u64, BTreeMap<String, u64>)> {
    metrics_without_times(dir)
        .into_iter()
        .map(|(iteration, values)| {
            let bits = values
                .into_iter()
                .map(|(k, v)| (k, v.as_f64().unwrap().to_bits()))
                .collect();
            (iteration, bits)
        })
        .collect()
}

/// `metrics.csv` without its `time/…` columns.
fn csv_without_times(dir: &Path) -> Vec<Vec<String>> {
    let body = fs::read_to_string(dir.join("metrics.csv")).unwrap();
    let rows: Vec<Vec<&str>> = body.lines().map(|l| l.split(',').collect()).collect();
    let keep: Vec<usize> = (0..rows[0].len())
        .filter(|&i| !rows[0][i].starts_with("time/"))
        .collect();
    rows.iter()
        .map(|r| keep.iter().map(|&i| r[i].to_string()).collect())
        .collect()
}

/// One interrupted invocation.
#[derive(Clone, Copy, Debug)]
enum Kill {
    /// SIGKILL this long after the start.
    AfterDelay(Duration),
    /// SIGKILL this long after the run has written `records` more metric records.
    IntoIteration { records: usize, delay: Duration },
    /// SIGKILL while the `write`-th checkpoint write of the invocation is paused at
    /// `stage` (`partial`, `written` or `linked`).
    InWrite { write: u64, stage: &'static str },
    /// Flip a byte of the latest checkpoint, then resume and kill after `records`
    /// records: the resume must fall back to the previous checkpoint.
    DamagedLatest { records: usize },
}

/// The seeded schedule: every kind of kill, in a seeded order, with seeded parameters.
/// Each kill advances the run by a few iterations at most (the delay is at most a fifth
/// of `whole_run`, the time of an uninterrupted run), so the run is still going at
/// every kill.
fn schedule(rng: &mut Rng, whole_run: Duration) -> Vec<Kill> {
    let mut kills = vec![
        Kill::AfterDelay(whole_run.mul_f64(rng.range(0, 1000) as f64 / 5000.0)),
        Kill::IntoIteration {
            records: rng.range(1, 2) as usize,
            delay: Duration::from_millis(rng.range(0, 100)),
        },
        Kill::InWrite {
            write: rng.range(1, 2),
            stage: "partial",
        },
        Kill::InWrite {
            write: rng.range(1, 2),
            stage: "written",
        },
        Kill::InWrite {
            write: rng.range(1, 2),
            stage: "linked",
        },
        Kill::IntoIteration {
            records: 1,
            delay: Duration::from_millis(rng.range(0, 100)),
        },
    ];
    // Fisher–Yates with the seeded generator.
    for i in (1..kills.len()).rev() {
        kills.swap(i, rng.range(0, i as u64) as usize);
    }
    // The damaged checkpoint needs a previous one, so it comes after two kills.
    let at = rng.range(2, kills.len() as u64) as usize;
    kills.insert(at, Kill::DamagedLatest { records: 1 });
    kills
}

fn interrupt(config: &Path, dir: &Path, kill: Kill, threads: usize) {
    let ckpt = dir.join("checkpoint");
    let before = metric_lines(dir);
    match kill {
        Kill::AfterDelay(delay) => {
            let mut child = train(config, dir, ITERATIONS, threads).spawn().unwrap();
            std::thread::sleep(delay);
            assert!(
                child.try_wait().unwrap().is_none(),
                "the run ended within {delay:?}"
            );
            sigkill(&mut child);
        }
        Kill::IntoIteration { records, delay } => {
            let mut child = train(config, dir, ITERATIONS, threads).spawn().unwrap();
            // A resume first drops the records after its checkpoint (at most one), so
            // this waits for `records` to `records + 1` new iterations.
            wait_for(&mut child, "new metric records", || {
                metric_lines(dir) >= before + records
            });
            std::thread::sleep(delay);
            sigkill(&mut child);
        }
        Kill::InWrite { write, stage } => {
            let marker = ckpt.join("checkpoint.bbrl.paused");
            let _ = fs::remove_file(&marker);
            let mut child = train(config, dir, ITERATIONS, threads)
                .env("BBRL_CHECKPOINT_PAUSE", format!("{write}:{stage}"))
                .spawn()
                .unwrap();
            wait_for(&mut child, "the paused checkpoint write", || {
                marker.is_file()
            });
            sigkill(&mut child);
            assert_eq!(fs::read_to_string(&marker).unwrap().to_lowercase(), stage);
            fs::remove_file(&marker).unwrap();
            let tmp = fs::metadata(ckpt.join("checkpoint.bbrl.tmp"))
                .unwrap()
                .len();
            let latest = ckpt.join("checkpoint.bbrl");
            if stage == "partial" && latest.is_file() {
                assert!(tmp < fs::metadata(&latest).unwrap().len(), "torn temp file");
            }
            if stage == "linked" && latest.is_file() {
                let prev = fs::read(ckpt.join("checkpoint.prev.bbrl")).unwrap();
                assert_eq!(prev, fs::read(&latest).unwrap(), "previous = latest");
            }
        }
        Kill::DamagedLatest { records } => {
            let latest = ckpt.join("checkpoint.bbrl");
            let prev = ckpt.join("checkpoint.prev.bbrl");
            if !prev.is_file() {
                // Too early for a fallback: run until there is one.
                let mut child = train(config, dir, ITERATIONS, threads).spawn().unwrap();
                wait_for(&mut child, "a previous checkpoint", || {
                    prev.is_file() && latest.is_file()
                });
                sigkill(&mut child);
            }
            let mut bytes = fs::read(&latest).unwrap();
            let at = bytes.len() / 3;
            bytes[at] ^= 0x04;
            fs::write(&latest, &bytes).unwrap();
            let log = dir.join("damaged-resume.log");
            let before = metric_lines(dir);
            let mut child = train(config, dir, ITERATIONS, threads)
                .stderr(fs::File::create(&log).unwrap())
                .spawn()
                .unwrap();
            // The fallback redoes up to two iterations: wait for one more than that.
            wait_for(&mut child, "a record after the fallback", || {
                fs::read_to_string(&log).is_ok_and(|l| l.contains("previous checkpoint"))
                    && metric_lines(dir) >= before + records
            });
            sigkill(&mut child);
            let log = fs::read_to_string(&log).unwrap();
            assert!(
                log.contains(&format!("{} is corrupt", latest.display())),
                "{log}"
            );
            assert!(log.contains(&prev.display().to_string()), "{log}");
        }
    }
    assert!(!dir.join("done.json").exists(), "finished despite {kill:?}");
}

#[test]
fn a_run_killed_at_random_moments_ends_as_an_uninterrupted_one() {
    let root = scratch("random-kills");
    let config = small_config(&root);
    let seed = std::env::var("BBRL_KILL_SEED")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(KILL_SEED);

    let reference = root.join("uninterrupted");
    let started = Instant::now();
    let out = train(&config, &reference, ITERATIONS, 1)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    let whole_run = started.elapsed();

    let kills = schedule(&mut Rng(seed), whole_run);
    eprintln!("kill seed {seed}, uninterrupted run {whole_run:?}: {kills:?}");

    let killed = root.join("killed");
    for (i, kill) in kills.iter().enumerate() {
        interrupt(&config, &killed, *kill, 1 + (i + 1) % 2);
    }
    let out = train(&config, &killed, ITERATIONS, 2)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));

    let (a, b) = (
        metrics_bits_without_times(&reference),
        metrics_bits_without_times(&killed),
    );
    assert_eq!(a.len() as u64, ITERATIONS);
    assert!(a.iter().map(|(i, _)| *i).eq(1..=ITERATIONS));
    assert_eq!(a, b, "metrics.jsonl after {kills:?}");
    assert_eq!(
        csv_without_times(&reference),
        csv_without_times(&killed),
        "metrics.csv"
    );
    assert_eq!(
        summary_without_time(&reference),
        summary_without_time(&killed)
    );
}

/// A finished one-iteration run, with `done.json` removed so that `train` resumes it.
fn resumable_run(name: &str) -> (PathBuf, PathBuf) {
    let root = scratch(name);
    let config = small_config(&root);
    let dir = root.join("run");
    let out = train(&config, &dir, 1, 1)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", text(&out));
    fs::remove_file(dir.join("done.json")).unwrap();
    (config, dir)
}

/// Resumes `dir` for two iterations; it must fail with an error naming `file` once.
fn assert_fails_naming(config: &Path, dir: &Path, file: &Path, says: &str) {
    let out = train(config, dir, 2, 1)
        .stderr(Stdio::piped())
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{}", text(&out));
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    assert!(!stderr.contains("panicked"), "{}", text(&out));
    // The message, from its `error: ` line to the end.
    let error = stderr
        .find("error: ")
        .map(|at| &stderr[at..])
        .unwrap_or_else(|| panic!("no error message:\n{}", text(&out)));
    let name = file.display().to_string();
    assert_eq!(error.matches(&name).count(), 1, "{error}");
    assert!(error.contains(says), "{error}");
    assert!(!dir.join("done.json").exists());
    let failed = fs::read_to_string(dir.join("failed.txt")).unwrap();
    assert!(failed.contains(&name), "{failed}");
}

#[test]
fn a_truncated_only_checkpoint_is_an_error_naming_it() {
    let (config, dir) = resumable_run("truncated");
    let ckpt = dir.join("checkpoint");
    // The previous checkpoint would be the fallback: without it there is none.
    fs::remove_file(ckpt.join("checkpoint.prev.bbrl")).unwrap();
    let latest = ckpt.join("checkpoint.bbrl");
    let bytes = fs::read(&latest).unwrap();
    fs::write(&latest, &bytes[..bytes.len() * 2 / 3]).unwrap();
    assert_fails_naming(&config, &dir, &latest, "truncated or damaged");
    // Nothing was overwritten: the damaged file is still there for inspection.
    assert_eq!(
        fs::metadata(&latest).unwrap().len() as usize,
        bytes.len() * 2 / 3
    );
}

#[test]
fn metrics_that_stop_before_the_checkpoint_are_an_error_naming_the_file() {
    let (config, dir) = resumable_run("metrics-behind");
    let metrics = dir.join("metrics.jsonl");
    let body = fs::read_to_string(&metrics).unwrap();
    // The checkpoint is at iteration 1, but its record is cut short: a gap, not a tail.
    fs::write(&metrics, &body[..body.len() / 2]).unwrap();
    assert_fails_naming(&config, &dir, &metrics, "line 1 is cut short");
    fs::remove_file(&metrics).unwrap();
    assert_fails_naming(&config, &dir, &metrics, "the file is missing");
}

#[test]
fn a_run_directory_without_its_config_is_an_error_naming_the_file() {
    let (config, dir) = resumable_run("no-config");
    let resolved = dir.join("config.toml");
    fs::remove_file(&resolved).unwrap();
    assert_fails_naming(&config, &dir, &resolved, "missing beside a checkpoint");
    // A config of another layout (an older version's) names the file and the field.
    fs::write(&resolved, "threads = 1\nformat = 0\n").unwrap();
    assert_fails_naming(&config, &dir, &resolved, "another version");
}
