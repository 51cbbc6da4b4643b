//! End to end on a real SLURM cluster: this test brings up a single-node cluster
//! (munged, slurmctld, slurmd from Debian's packages, a minimal `slurm.conf` in a
//! temporary folder), runs a four-run smoke sweep of Table 2 as one job array with
//! `bbrl sweep --wait`, requeues one array task after its first checkpoint, and checks
//!
//! - the requeued task resumed from its checkpoint (logged; each iteration once),
//! - the sweep's runs equal the same runs made locally by `bbrl reproduce` (every metric
//!   and final evaluation, wall times aside; the local values are the golden file that
//!   `reproduce_smoke.rs` checks a local reproduction against), and a local
//!   `bbrl reproduce` over the sweep's run directories writes the same report,
//! - an array task that fails (its config made invalid) makes the sweep list it and exit
//!   non-zero, while the report still covers the run that finished.
//!
//! SLURM missing is a failure, not a skip: `.ci/run` installs it.

use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use bbrl_tests::runs::{check_golden_subset, metrics_without_times};
use bbrl_tests::workspace_root;
use serde_json::Value;

const BBRL: &str = env!("CARGO_BIN_EXE_bbrl-e2e");
/// Programs the cluster needs.
const SLURM_PROGRAMS: [&str; 7] = [
    "munged",
    "slurmctld",
    "slurmd",
    "sbatch",
    "scontrol",
    "squeue",
    "scancel",
];
/// Time the daemons get to come up.
const STARTUP: Duration = Duration::from_secs(60);
/// Time a daemon gets to stop on SIGTERM before it is killed.
const STOP_GRACE: Duration = Duration::from_secs(10);
/// Time the whole four-run sweep may take (two at a time, about a minute each).
const SWEEP_TIMEOUT: Duration = Duration::from_secs(420);
/// The runs of the sweep: the two black-box methods on two box-pushing rewards.
const METHODS: &str = "bbrl_trpl,bbrl_ppo";
const TASKS: &str = "dense,temporal sparse";

fn program_on_path(name: &str) -> bool {
    std::env::var_os("PATH")
        .is_some_and(|p| std::env::split_paths(&p).any(|d| d.join(name).is_file()))
}

fn text(out: &Output) -> String {
    format!(
        "status {}\n--- stdout\n{}\n--- stderr\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free local port")
        .port()
}

/// Runs a SLURM client with configuration `conf`; its stdout if it succeeded.
fn slurm_command(conf: &Path, program: &str, args: &[&str]) -> Option<String> {
    let out = Command::new(program)
        .args(args)
        .env("SLURM_CONF", conf)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// A running single-node cluster; dropping it cancels its jobs and stops the daemons
/// by PID (also when the test panics).
struct Cluster {
    dir: PathBuf,
    conf: PathBuf,
    daemons: Vec<(&'static str, Child)>,
}

impl Cluster {
    fn start(dir: &Path) -> Cluster {
        let missing: Vec<&str> = SLURM_PROGRAMS
            .iter()
            .copied()
            .filter(|p| !program_on_path(p))
            .collect();
        assert!(
            missing.is_empty(),
            "SLURM is not installed (missing {}); install it with \
             `apt-get install -y slurmctld slurmd slurm-client munge` (.ci/run does)",
            missing.join(", ")
        );
        let _ = std::fs::remove_dir_all(dir);
        for sub in ["state", "spool", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        let key = dir.join("munge.key");
        if !key.is_file() {
            let mut bytes = vec![0u8; 1024];
            let mut urandom = std::fs::File::open("/dev/urandom").unwrap();
            std::io::Read::read_exact(&mut urandom, &mut bytes).unwrap();
            let mut f = std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .mode(0o400)
                .open(&key)
                .unwrap();
            f.write_all(&bytes).unwrap();
        }
        // The node line as slurmd sees this machine (name = `hostname -s`, its CPUs,
        // sockets, cores, threads and memory), reachable on the loopback address.
        let probe = Command::new("slurmd").arg("-C").output().unwrap();
        let probe_text = String::from_utf8_lossy(&probe.stdout).into_owned();
        let node_line = probe_text
            .lines()
            .find(|l| l.starts_with("NodeName="))
            .unwrap_or_else(|| panic!("no node line from `slurmd -C`:\n{}", text(&probe)))
            .to_string();
        let host = node_line["NodeName=".len()..]
            .split_whitespace()
            .next()
            .unwrap()
            .to_string();
        let short = Command::new("hostname").arg("-s").output().unwrap();
        assert_eq!(
            String::from_utf8_lossy(&short.stdout).trim(),
            host,
            "slurmd -C and hostname -s disagree"
        );
        let d = dir.display();
        let socket = dir.join("munge.sock");
        let conf = dir.join("slurm.conf");
        let conf_text = format!(
            "ClusterName=bbrltest\n\
             SlurmctldHost={host}(127.0.0.1)\n\
             SlurmctldPort={ctld}\n\
             SlurmdPort={slurmd}\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={socket}\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool\n\
             SlurmctldPidFile={d}/slurmctld.pid\n\
             SlurmdPidFile={d}/slurmd.pid\n\
             SlurmctldLogFile={d}/log/slurmctld.log\n\
             SlurmdLogFile={d}/log/slurmd.log\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             MpiDefault=none\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU_Memory\n\
             SchedulerType=sched/backfill\n\
             ReturnToService=2\n\
             KillWait=5\n\
             {node_line} NodeAddr=127.0.0.1 State=UNKNOWN\n\
             PartitionName=debug Nodes={host} Default=YES MaxTime=INFINITE State=UP\n",
            ctld = free_port(),
            slurmd = free_port(),
            socket = socket.display(),
        );
        std::fs::write(&conf, conf_text).unwrap();

        let mut cluster = Cluster {
            dir: dir.to_path_buf(),
            conf: conf.clone(),
            daemons: Vec::new(),
        };
        let log = |name: &str| std::fs::File::create(dir.join("log").join(name)).unwrap();
        let munged = Command::new("munged")
            .arg("--foreground")
            .arg(format!("--socket={}", socket.display()))
            .arg(format!("--key-file={}", key.display()))
            .arg(format!("--pid-file={d}/munged.pid"))
            .arg(format!("--log-file={d}/log/munged.log"))
            .arg(format!("--seed-file={d}/munged.seed"))
            .stdout(log("munged.out"))
            .stderr(log("munged.err"))
            .spawn()
            .expect("munged starts");
        cluster.daemons.push(("munged", munged));
        cluster.wait_for("munge socket", || socket.exists());
        for (name, args) in [("slurmctld", vec!["-D", "-i"]), ("slurmd", vec!["-D"])] {
            let child = Command::new(name)
                .args(&args)
                .arg("-f")
                .arg(&conf)
                .env("SLURM_CONF", &conf)
                .stdout(log(&format!("{name}.out")))
                .stderr(log(&format!("{name}.err")))
                .spawn()
                .unwrap_or_else(|e| panic!("{name} starts: {e}"));
            cluster.daemons.push((name, child));
        }
        cluster.wait_for("the node to be idle", || {
            slurm_command(&conf, "sinfo", &["-h", "-o", "%T"]).is_some_and(|s| s.trim() == "idle")
        });
        cluster
    }

    /// Runs a SLURM client against this cluster; its stdout if it succeeded.
    fn slurm(&self, program: &str, args: &[&str]) -> Option<String> {
        slurm_command(&self.conf, program, args)
    }

    fn wait_for(&mut self, what: &str, mut ready: impl FnMut() -> bool) {
        let start = Instant::now();
        while !ready() {
            for (name, child) in &mut self.daemons {
                if let Ok(Some(status)) = child.try_wait() {
                    panic!("{name} exited with {status} while waiting for {what}");
                }
            }
            assert!(start.elapsed() < STARTUP, "timed out waiting for {what}");
            std::thread::sleep(Duration::from_millis(200));
        }
    }

    /// A `bbrl` command with this cluster's configuration in its environment.
    fn bbrl(&self, args: &[&str]) -> Command {
        let mut cmd = Command::new(BBRL);
        cmd.args(args)
            .current_dir(workspace_root())
            .env("SLURM_CONF", &self.conf)
            .env("RUST_LOG", "info");
        cmd
    }

    fn logs(&self) -> String {
        let mut out = String::new();
        for name in ["slurmctld.log", "slurmd.log", "munged.log"] {
            let body = std::fs::read_to_string(self.dir.join("log").join(name)).unwrap_or_default();
            let tail: Vec<&str> = body.lines().rev().take(30).collect();
            out.push_str(&format!("--- {name} (last lines)\n"));
            for l in tail.into_iter().rev() {
                out.push_str(l);
                out.push('\n');
            }
        }
        out
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        if std::thread::panicking() {
            eprintln!("{}", self.logs());
        }
        // Jobs first, so no task outlives its slurmd.
        let _ = self.slurm("scancel", &["--user=root"]);
        let start = Instant::now();
        while start.elapsed() < STOP_GRACE
            && self
                .slurm("squeue", &["-h", "-o", "%i"])
                .is_some_and(|s| !s.trim().is_empty())
        {
            std::thread::sleep(Duration::from_millis(200));
        }
        // Then the daemons, newest first, by PID: SIGTERM, and SIGKILL after a grace.
        for (_, child) in self.daemons.iter_mut().rev() {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            let start = Instant::now();
            while start.elapsed() < STOP_GRACE && matches!(child.try_wait(), Ok(None)) {
                std::thread::sleep(Duration::from_millis(100));
            }
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

fn run_dir(results: &Path, task: &str, method: &str) -> PathBuf {
    results
        .join("table2/runs/smoke")
        .join(task)
        .join(method)
        .join("seed_0")
}

/// The four runs of the sweep, as (task, method) directories.
fn sweep_runs() -> Vec<(&'static str, &'static str)> {
    let mut runs = Vec::new();
    for task in ["box_pushing_dense_bb", "box_pushing_temporal_sparse_bb"] {
        for method in ["bbrl_ppo", "bbrl_trpl"] {
            runs.push((task, method));
        }
    }
    runs
}

fn read_json(path: &Path) -> Value {
    let body = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&body).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The combined `metrics.csv` of a table with the timing columns removed.
fn table_csv_without_times(results: &Path) -> Vec<Vec<String>> {
    let body = std::fs::read_to_string(results.join("table2/metrics.csv")).unwrap();
    let mut lines = body.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| !header[i].starts_with("time/"))
        .collect();
    std::iter::once(header.iter().map(|s| s.to_string()).collect::<Vec<_>>())
        .chain(lines.map(|l| l.split(',').map(str::to_string).collect()))
        .map(|row: Vec<String>| keep.iter().map(|&i| row[i].clone()).collect())
        .collect()
}

/// The rows of the report's results table without the wall-time columns.
fn report_rows_without_times(results: &Path) -> Vec<Vec<String>> {
    let body = std::fs::read_to_string(results.join("table2/report.md")).unwrap();
    let mut lines = body
        .lines()
        .skip_while(|l| !l.starts_with("| task variant |"));
    let header: Vec<String> = lines
        .next()
        .expect("a results table")
        .split('|')
        .map(|c| c.trim().to_string())
        .collect();
    let drop: Vec<usize> = header
        .iter()
        .enumerate()
        .filter(|(_, h)| h.starts_with("wall time") || h.starts_with("interactions/s"))
        .map(|(i, _)| i)
        .collect();
    assert_eq!(drop.len(), 2, "wall-time columns in {header:?}");
    lines
        .skip(1)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.split('|')
                .map(|c| c.trim().to_string())
                .enumerate()
                .filter(|(i, _)| !drop.contains(i))
                .map(|(_, c)| c)
                .collect()
        })
        .collect()
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for entry in std::fs::read_dir(from).unwrap().flatten() {
        let target = to.join(entry.file_name());
        if entry.path().is_dir() {
            copy_dir(&entry.path(), &target);
        } else {
            std::fs::copy(entry.path(), target).unwrap();
        }
    }
}

/// Waits until run `dir` has a checkpoint after at least one iteration but is not yet
/// finished, then requeues array task 0 of the running array and lets it start again at
/// once (SLURM holds a requeued job for a while by default).
fn requeue_after_first_checkpoint(cluster: &Cluster, dir: &Path, sweep: &mut Child) -> String {
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < SWEEP_TIMEOUT,
            "no checkpoint in {}",
            dir.display()
        );
        if let Ok(Some(status)) = sweep.try_wait() {
            panic!("the sweep ended ({status}) before task 0 checkpointed");
        }
        let iterations = std::fs::read_to_string(dir.join("metrics.jsonl"))
            .map(|b| b.lines().count())
            .unwrap_or(0);
        if iterations >= 1 && dir.join("checkpoint/checkpoint.bbrl").is_file() {
            break;
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    assert!(
        !dir.join("done.json").exists(),
        "task 0 finished before it could be requeued"
    );
    let running = cluster
        .slurm("squeue", &["-h", "-t", "R", "-o", "%i"])
        .expect("squeue works");
    let task = running
        .lines()
        .map(str::trim)
        .find(|id| id.ends_with("_0"))
        .unwrap_or_else(|| panic!("array task 0 is not running: {running:?}"))
        .to_string();
    assert!(
        cluster.slurm("scontrol", &["requeue", &task]).is_some(),
        "scontrol requeue {task}"
    );
    // Clear the hold SLURM puts on requeued jobs (BeginTime = now + 2 min) once the
    // task is back in the queue, and check it took.
    let start = Instant::now();
    loop {
        assert!(
            start.elapsed() < STARTUP,
            "could not release the requeued {task}"
        );
        let state = cluster
            .slurm("squeue", &["-h", "-j", &task, "-o", "%T %r"])
            .unwrap_or_default();
        let state = state.trim();
        if state.starts_with("RUNNING") {
            break;
        }
        if state.starts_with("PENDING") {
            if !state.contains("BeginTime") {
                break;
            }
            let _ = cluster.slurm(
                "scontrol",
                &["update", &format!("JobId={task}"), "StartTime=now"],
            );
        }
        std::thread::sleep(Duration::from_millis(200));
    }
    task
}

#[test]
fn sweep_on_a_slurm_cluster_matches_local_runs_resumes_requeued_tasks_and_reports_failures() {
    let tmp = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("slurm-sweep");
    let cluster = Cluster::start(&tmp.join("cluster"));
    let configs = workspace_root().join("configs");
    let configs_arg = configs.to_str().unwrap();
    let slurm_results = tmp.join("results-slurm");
    let local_results = tmp.join("results-local");
    let failing_results = tmp.join("results-failing");
    for r in [&slurm_results, &local_results, &failing_results] {
        let _ = std::fs::remove_dir_all(r);
    }
    let sweep_args = |results: &Path, configs: &str, methods: &str, tasks: &str| -> Vec<String> {
        [
            "sweep",
            "table2",
            "--budget",
            "smoke",
            "--seeds",
            "1",
            "--methods",
            methods,
            "--tasks",
            tasks,
            "--configs",
            configs,
            "--partition",
            "debug",
            "--time",
            "00:20:00",
            "--cpus-per-task",
            "1",
            "--mem",
            "1G",
            "--throttle",
            "2",
            "--wait",
            "--results",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain(std::iter::once(results.to_str().unwrap().to_string()))
        .collect()
    };

    // 1. The sweep on the cluster; array task 0 is requeued after its first checkpoint.
    let args = sweep_args(&slurm_results, configs_arg, METHODS, TASKS);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut sweep = cluster
        .bbrl(&args)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("bbrl sweep starts");
    let plan_path = slurm_results.join("table2/sweep/plan.json");
    let start = Instant::now();
    while !plan_path.is_file() {
        assert!(start.elapsed() < STARTUP, "no plan file from the sweep");
        std::thread::sleep(Duration::from_millis(100));
    }
    let plan = read_json(&plan_path);
    let first = &plan["runs"][0];
    assert_eq!(plan["runs"].as_array().unwrap().len(), 4, "{plan}");
    let first_dir = PathBuf::from(first["dir"].as_str().unwrap());
    let requeued = requeue_after_first_checkpoint(&cluster, &first_dir, &mut sweep);
    let start = Instant::now();
    while matches!(sweep.try_wait(), Ok(None)) {
        assert!(start.elapsed() < SWEEP_TIMEOUT, "the sweep did not end");
        std::thread::sleep(Duration::from_millis(500));
    }
    let out = sweep.wait_with_output().unwrap();
    assert!(out.status.success(), "sweep failed:\n{}", text(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("runs finished: 4 of 4"), "{}", text(&out));

    // The requeued task resumed: its log says so, and every iteration is recorded once.
    let job = requeued.trim_end_matches("_0");
    let log = std::fs::read_to_string(slurm_results.join(format!("table2/sweep/logs/{job}_0.log")))
        .unwrap();
    assert!(
        log.contains("restart 0") && log.contains("restart 1"),
        "{log}"
    );
    assert!(log.contains("resuming"), "no resume in the log:\n{log}");
    let iterations: Vec<u64> = metrics_without_times(&first_dir)
        .iter()
        .map(|(i, _)| *i)
        .collect();
    let expected = first["spec"]["iterations"].as_u64().unwrap();
    assert_eq!(iterations, (1..=expected).collect::<Vec<_>>(), "{log}");

    // 2. The same runs as a local reproduction. Their metrics and final evaluations
    //    equal the golden values of Table 2's smoke runs, which `reproduce_smoke` checks
    //    a local `bbrl reproduce` of all twelve runs against (so the four are not run a
    //    second time here).
    check_golden_subset(&slurm_results.join("table2"), "table2-smoke.json");
    //    A local `bbrl reproduce` over copies of the sweep's finished run directories
    //    only reports, and writes the same report and table as the sweep did.
    for (task, method) in sweep_runs() {
        copy_dir(
            &run_dir(&slurm_results, task, method),
            &run_dir(&local_results, task, method),
        );
    }
    let done_times = |results: &Path| -> Vec<std::time::SystemTime> {
        sweep_runs()
            .into_iter()
            .map(|(task, method)| {
                let done = run_dir(results, task, method).join("done.json");
                std::fs::metadata(&done).unwrap().modified().unwrap()
            })
            .collect()
    };
    let copied = done_times(&local_results);
    let out = Command::new(BBRL)
        .args([
            "reproduce",
            "table2",
            "--budget",
            "smoke",
            "--seeds",
            "1",
            "--jobs",
            "2",
            "--methods",
            METHODS,
            "--tasks",
            TASKS,
            "--configs",
            configs_arg,
            "--results",
        ])
        .arg(&local_results)
        .current_dir(workspace_root())
        .env("RUST_LOG", "warn")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "local reproduce failed:\n{}",
        text(&out)
    );
    assert_eq!(
        done_times(&local_results),
        copied,
        "a finished run was redone"
    );
    assert_eq!(
        table_csv_without_times(&slurm_results),
        table_csv_without_times(&local_results)
    );
    let rows = report_rows_without_times(&slurm_results);
    assert_eq!(rows.len(), 4, "{rows:?}");
    assert_eq!(rows, report_rows_without_times(&local_results));

    // 3. A failing array task: BBRL-PPO's config made invalid (its `ratio_clip` row
    //    removed), next to BBRL-TRPL's finished dense run.
    let bad_configs = tmp.join("configs-failing");
    let _ = std::fs::remove_dir_all(&bad_configs);
    std::fs::create_dir_all(bad_configs.join("table2")).unwrap();
    for method in ["bbrl_ppo", "bbrl_trpl"] {
        let body = std::fs::read_to_string(configs.join(format!("table2/{method}.toml"))).unwrap();
        let body = if method == "bbrl_ppo" {
            assert!(body.contains("ratio_clip = 0.2\n"));
            body.replace("ratio_clip = 0.2\n", "")
        } else {
            body
        };
        std::fs::write(bad_configs.join(format!("table2/{method}.toml")), body).unwrap();
    }
    copy_dir(
        &run_dir(&slurm_results, "box_pushing_dense_bb", "bbrl_trpl"),
        &run_dir(&failing_results, "box_pushing_dense_bb", "bbrl_trpl"),
    );
    let args = sweep_args(
        &failing_results,
        bad_configs.to_str().unwrap(),
        "bbrl_ppo,bbrl_trpl",
        "dense",
    );
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let out = cluster.bbrl(&args).output().unwrap();
    assert!(
        !out.status.success(),
        "a failed task must fail the sweep:\n{}",
        text(&out)
    );
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("1 run(s) did not finish")
            && stderr.contains(
                "box_pushing_dense_bb bbrl_ppo seed 0: failed: BBRL-PPO needs the row `ratio_clip`"
            ),
        "{}",
        text(&out)
    );
    let report = std::fs::read_to_string(failing_results.join("table2/report.md")).unwrap();
    assert!(report.contains("runs finished: 1 of 2"), "{report}");
    assert!(report.contains("## Runs not finished"), "{report}");
    assert!(
        report.contains("BBRL-PPO / seed 0: failed: BBRL-PPO needs the row `ratio_clip`"),
        "{report}"
    );
    drop(cluster);
}

#[test]
fn sweep_without_sbatch_is_a_clear_error_and_dry_run_needs_no_slurm() {
    let results = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("slurm-sweep-no-sbatch");
    let _ = std::fs::remove_dir_all(&results);
    let run = |extra: &[&str]| {
        Command::new(BBRL)
            .args([
                "sweep",
                "table2",
                "--methods",
                "bbrl_trpl",
                "--tasks",
                "dense",
                "--configs",
            ])
            .arg(workspace_root().join("configs"))
            .arg("--results")
            .arg(&results)
            .args(extra)
            .env("PATH", "/nonexistent")
            .current_dir(workspace_root())
            .output()
            .unwrap()
    };
    let out = run(&[]);
    assert!(!out.status.success(), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("`sbatch` not found on PATH") && stderr.contains("bbrl reproduce"),
        "{}",
        text(&out)
    );
    let out = run(&["--dry-run", "--throttle", "3"]);
    assert!(out.status.success(), "{}", text(&out));
    let script = String::from_utf8_lossy(&out.stdout);
    assert!(script.starts_with("#!/bin/bash\n"), "{script}");
    assert!(script.contains("#SBATCH --array=0-0%3"), "{script}");
    assert!(script.contains("train --plan"), "{script}");
}
