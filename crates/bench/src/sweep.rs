//! `bbrl sweep tableN`: the runs of a table as one SLURM job array.
//!
//! The sweep plans exactly the runs `bbrl reproduce` would (same planning code, same
//! filters), writes them to a plan file beside the results
//! (`<results>/tableN/sweep/plan.json`, array index = position in the plan), writes an
//! `sbatch` script with one array task per run and submits it. Each array task execs
//! `bbrl train --plan <plan.json> --plan-index $SLURM_ARRAY_TASK_ID`, which trains its run
//! into the usual run directory and resumes from the run's checkpoint when one exists, so
//! a preempted or requeued task (`--requeue`) continues where it stopped and a finished
//! one returns at once. After the job (`--wait`), the report is written from the run
//! directories exactly as after a local run; runs without `done.json` are named.
//!
//! SLURM is the only engine: nothing here runs a daemon or polls the queue.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::config::BudgetLevel;
use crate::reproduce::{PlannedRun, ReproduceOptions, plan, report_table};
use crate::rundir::{self, RunSpec};

/// Sub-folder of `<results>/tableN/` holding the plan, the script and the task logs.
pub const SWEEP_DIR: &str = "sweep";
/// The plan file: array index → run.
pub const PLAN_JSON: &str = "plan.json";
/// The submitted batch script.
pub const SCRIPT_FILE: &str = "sweep.sbatch";
/// Folder of the array tasks' logs (`<job>_<index>.log`, appended across requeues).
pub const LOG_DIR: &str = "logs";

/// The resources each array task asks SLURM for.
#[derive(Clone, Debug, PartialEq)]
pub struct SlurmOptions {
    /// Partition (`--partition`); `None` leaves it to the cluster's default.
    pub partition: Option<String>,
    /// Wall-time limit per task, `[D-]HH:MM:SS` (`--time`).
    pub time: String,
    /// CPUs per task (`--cpus-per-task`); also the run's worker threads.
    pub cpus_per_task: u32,
    /// Memory per task, a number with an optional K/M/G/T suffix (`--mem`, MiB if bare).
    pub mem: String,
    /// Array tasks running at once (`--array=0-N%throttle`); `None`: no limit.
    pub throttle: Option<u32>,
}

impl SlurmOptions {
    /// Checks every value the way SLURM reads it, so a typo is refused before anything
    /// is written or submitted.
    pub fn validate(&self) -> Result<(), BenchError> {
        let bad = |option: &'static str, value: &str, reason: &str| {
            Err(BenchError::SlurmOption {
                option,
                value: value.to_string(),
                reason: reason.to_string(),
            })
        };
        if let Some(p) = &self.partition
            && (p.is_empty() || p.contains(|c: char| c.is_whitespace() || c == ','))
        {
            return bad(
                "partition",
                p,
                "one partition name without spaces or commas",
            );
        }
        if !valid_time(&self.time) {
            return bad("time", &self.time, "expected HH:MM:SS or D-HH:MM:SS");
        }
        if self.cpus_per_task == 0 {
            return bad("cpus-per-task", "0", "at least 1");
        }
        if !valid_mem(&self.mem) {
            return bad(
                "mem",
                &self.mem,
                "expected a number with K, M, G or T (e.g. 4G)",
            );
        }
        if self.throttle == Some(0) {
            return bad("throttle", "0", "at least 1 task at a time");
        }
        Ok(())
    }
}

fn valid_time(t: &str) -> bool {
    let clock = match t.split_once('-') {
        Some((days, rest)) => {
            if days.is_empty() || !days.bytes().all(|b| b.is_ascii_digit()) {
                return false;
            }
            rest
        }
        None => t,
    };
    let parts: Vec<&str> = clock.split(':').collect();
    parts.len() == 3
        && parts
            .iter()
            .all(|p| p.len() == 2 && p.bytes().all(|b| b.is_ascii_digit()))
        && parts[1] < "60"
        && parts[2] < "60"
        && t.bytes().any(|b| (b'1'..=b'9').contains(&b))
}

fn valid_mem(m: &str) -> bool {
    let digits = m.trim_end_matches(['K', 'M', 'G', 'T']);
    m.len() - digits.len() <= 1
        && !digits.is_empty()
        && digits.bytes().all(|b| b.is_ascii_digit())
        && digits.bytes().any(|b| b != b'0')
}

/// One array task of a sweep.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepRun {
    /// Array index (`$SLURM_ARRAY_TASK_ID`).
    pub index: usize,
    /// Experiment file (absolute, so tasks do not depend on their working directory).
    pub config: PathBuf,
    /// What the run is.
    pub spec: RunSpec,
    /// Its run directory.
    pub dir: PathBuf,
}

/// The plan file of a sweep: which run each array index trains.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepPlan {
    /// Appendix table.
    pub table: u8,
    /// Budget of every run.
    pub budget: BudgetLevel,
    /// Results folder (absolute).
    pub results: PathBuf,
    /// The runs, `runs[i].index == i`.
    pub runs: Vec<SweepRun>,
}

impl SweepPlan {
    /// The plan of `runs` (in the order [`plan`] returns them) under `results`.
    pub fn new(table: u8, budget: BudgetLevel, results: &Path, runs: &[PlannedRun]) -> Self {
        SweepPlan {
            table,
            budget,
            results: results.to_path_buf(),
            runs: runs
                .iter()
                .enumerate()
                .map(|(index, r)| SweepRun {
                    index,
                    config: r.config_path.clone(),
                    spec: r.spec.clone(),
                    dir: rundir::locate(results, &r.spec),
                })
                .collect(),
        }
    }

    /// Reads a plan file.
    pub fn load(path: &Path) -> Result<Self, BenchError> {
        let plan: SweepPlan = rundir::read_json(path)?;
        if let Some((i, r)) = plan.runs.iter().enumerate().find(|(i, r)| r.index != *i) {
            return Err(BenchError::Corrupt {
                path: path.to_path_buf(),
                message: format!("entry {i} has index {}", r.index),
            });
        }
        Ok(plan)
    }

    /// The run of array index `index`.
    pub fn run(&self, plan_path: &Path, index: usize) -> Result<&SweepRun, BenchError> {
        self.runs.get(index).ok_or(BenchError::PlanIndex {
            plan: plan_path.to_path_buf(),
            index,
            runs: self.runs.len(),
        })
    }
}

/// What the batch script needs besides the resources.
#[derive(Clone, Debug)]
pub struct ScriptInput<'a> {
    /// Appendix table (job name).
    pub table: u8,
    /// Array tasks (runs in the plan).
    pub runs: usize,
    /// The `bbrl` binary the tasks exec.
    pub exe: &'a Path,
    /// The plan file.
    pub plan: &'a Path,
    /// Working directory of the tasks (provenance reads the git commit there).
    pub workdir: &'a Path,
    /// Folder of the task logs.
    pub log_dir: &'a Path,
    /// Resources.
    pub slurm: &'a SlurmOptions,
}

/// Quotes `s` for a POSIX shell.
fn shell_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Paths in `#SBATCH` lines cannot be quoted: refuse the ones SLURM would split.
fn directive_path(option: &'static str, path: &Path) -> Result<String, BenchError> {
    let text = path.to_string_lossy().into_owned();
    if text.contains(|c: char| c.is_whitespace() || c == '%') {
        return Err(BenchError::SlurmOption {
            option,
            value: text,
            reason: "an #SBATCH path must not contain spaces or `%`".into(),
        });
    }
    Ok(text)
}

/// The `sbatch` script of a sweep: one array task per plan entry, requeueable, logs
/// appended across restarts, each task exec-ing `bbrl train` for its entry.
pub fn sbatch_script(input: &ScriptInput<'_>) -> Result<String, BenchError> {
    let s = input.slurm;
    s.validate()?;
    if input.runs == 0 {
        return Err(BenchError::Unsupported(
            "a sweep needs at least one run".into(),
        ));
    }
    let log_dir = directive_path("results", input.log_dir)?;
    let workdir = directive_path("chdir", input.workdir)?;
    let mut array = format!("0-{}", input.runs - 1);
    if let Some(n) = s.throttle {
        array.push_str(&format!("%{n}"));
    }
    let mut out = String::from("#!/bin/bash\n");
    out.push_str(&format!(
        "# bbrl sweep: table {}, {} run(s); array index = entry of {}\n",
        input.table,
        input.runs,
        input.plan.display()
    ));
    out.push_str(&format!("#SBATCH --job-name=bbrl-table{}\n", input.table));
    if let Some(p) = &s.partition {
        out.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    out.push_str(&format!("#SBATCH --time={}\n", s.time));
    out.push_str("#SBATCH --ntasks=1\n");
    out.push_str(&format!("#SBATCH --cpus-per-task={}\n", s.cpus_per_task));
    out.push_str(&format!("#SBATCH --mem={}\n", s.mem));
    out.push_str(&format!("#SBATCH --array={array}\n"));
    out.push_str("#SBATCH --requeue\n");
    out.push_str("#SBATCH --open-mode=append\n");
    out.push_str(&format!("#SBATCH --output={log_dir}/%A_%a.log\n"));
    out.push_str(&format!("#SBATCH --chdir={workdir}\n"));
    out.push_str("set -eu\n");
    out.push_str("export RUST_LOG=\"${RUST_LOG:-info}\"\n");
    // The matrix products' pool: one thread per CPU of the task, unless set.
    out.push_str(&format!(
        "export {var}=\"${{{var}:-${{SLURM_CPUS_PER_TASK:-{}}}}}\"\n",
        s.cpus_per_task,
        var = crate::reproduce::MATMUL_THREADS_VAR
    ));
    out.push_str(
        "echo \"bbrl sweep: array task ${SLURM_ARRAY_TASK_ID} of job ${SLURM_ARRAY_JOB_ID} \
         on $(hostname), restart ${SLURM_RESTART_COUNT:-0}\"\n",
    );
    out.push_str(&format!(
        "exec {} train --plan {} --plan-index \"${{SLURM_ARRAY_TASK_ID}}\" --threads \"${{SLURM_CPUS_PER_TASK:-{}}}\" --quiet\n",
        shell_quote(&input.exe.to_string_lossy()),
        shell_quote(&input.plan.to_string_lossy()),
        s.cpus_per_task
    ));
    Ok(out)
}

/// Where `program` is on `PATH`, if anywhere.
pub fn find_program(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH")?;
    std::env::split_paths(&path)
        .map(|dir| dir.join(program))
        .find(|p| p.is_file())
}

/// How a sweep is run.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// The runs (table, budget, seeds, filters, folders); `jobs` is unused.
    pub reproduce: ReproduceOptions,
    /// Resources per array task.
    pub slurm: SlurmOptions,
    /// Print the script, submit nothing.
    pub dry_run: bool,
    /// Wait for the whole array (`sbatch --wait`), then write the report.
    pub wait: bool,
}

/// What a sweep did.
#[derive(Clone, Debug, PartialEq)]
pub enum SweepOutcome {
    /// `--dry-run`: the script (also written beside the plan).
    DryRun {
        /// The script text.
        script: String,
    },
    /// Submitted without waiting.
    Submitted {
        /// SLURM job id of the array.
        job_id: String,
    },
    /// Submitted, waited for, reported.
    Finished {
        /// SLURM job id of the array.
        job_id: String,
        /// The report text (also in `report.md`).
        report: String,
        /// Runs without `done.json`: `"<task> <method> seed <k>: <why>"`.
        unfinished: Vec<String>,
    },
}

/// The folder of a table's sweep files.
pub fn sweep_dir(results: &Path, table: u8) -> PathBuf {
    results.join(format!("table{table}")).join(SWEEP_DIR)
}

fn absolute(path: &Path) -> Result<PathBuf, BenchError> {
    std::path::absolute(path).map_err(|source| BenchError::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// Plans, writes the plan and the script, submits (unless `dry_run`) and, with `wait`,
/// reports. `exe` is the `bbrl` binary the array tasks run.
pub fn sweep(opts: &SweepOptions, exe: &Path) -> Result<SweepOutcome, BenchError> {
    opts.slurm.validate()?;
    let mut ro = opts.reproduce.clone();
    ro.results = absolute(&ro.results)?;
    ro.configs = absolute(&ro.configs)?;
    let (runs, notes) = plan(&ro)?;
    for note in &notes {
        tracing::warn!("{note}");
    }
    let dir = sweep_dir(&ro.results, ro.table);
    let log_dir = dir.join(LOG_DIR);
    std::fs::create_dir_all(&log_dir).map_err(|source| BenchError::Io {
        path: log_dir.clone(),
        source,
    })?;
    let plan_path = dir.join(PLAN_JSON);
    let sweep_plan = SweepPlan::new(ro.table, ro.budget, &ro.results, &runs);
    rundir::write_json(&plan_path, &sweep_plan)?;
    let exe = absolute(exe)?;
    let workdir = absolute(&std::env::current_dir().unwrap_or_else(|_| PathBuf::from(".")))?;
    let script = sbatch_script(&ScriptInput {
        table: ro.table,
        runs: runs.len(),
        exe: &exe,
        plan: &plan_path,
        workdir: &workdir,
        log_dir: &log_dir,
        slurm: &opts.slurm,
    })?;
    let script_path = dir.join(SCRIPT_FILE);
    rundir::write_atomic(&script_path, script.as_bytes())?;
    if opts.dry_run {
        return Ok(SweepOutcome::DryRun { script });
    }
    let sbatch = find_program("sbatch").ok_or_else(|| BenchError::SlurmMissing {
        program: "sbatch".into(),
    })?;
    let job_id = submit(&sbatch, &script_path, opts.wait)?;
    if !opts.wait {
        return Ok(SweepOutcome::Submitted { job_id });
    }
    let report = report_table(&ro, &runs)?;
    let unfinished = unfinished_runs(&ro, &runs)?;
    Ok(SweepOutcome::Finished {
        job_id,
        report,
        unfinished,
    })
}

/// Runs `sbatch --parsable [--wait] <script>`; returns the job id as soon as SLURM
/// prints it and, with `wait`, returns only when the whole array has ended. A non-zero
/// exit of `sbatch --wait` (some task failed) is not an error here: the report, read from
/// the run directories, says which runs did not finish.
fn submit(sbatch: &Path, script: &Path, wait: bool) -> Result<String, BenchError> {
    let mut cmd = Command::new(sbatch);
    cmd.arg("--parsable");
    if wait {
        cmd.arg("--wait");
    }
    cmd.arg(script)
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit());
    let command = format!("{} {}", sbatch.display(), script.display());
    let mut child = cmd.spawn().map_err(|source| BenchError::Io {
        path: sbatch.to_path_buf(),
        source,
    })?;
    let stdout = child.stdout.take().expect("stdout is piped");
    let mut first = String::new();
    let mut reader = BufReader::new(stdout);
    let _ = reader.read_line(&mut first);
    // `--parsable` prints `<job id>[;<cluster>]`.
    let job_id = first.trim().split(';').next().unwrap_or("").to_string();
    if !job_id.is_empty() && job_id.bytes().all(|b| b.is_ascii_digit()) {
        tracing::info!("submitted job array {job_id}");
    }
    let mut rest = String::new();
    let _ = std::io::Read::read_to_string(&mut reader, &mut rest);
    let status = child.wait().map_err(|source| BenchError::Io {
        path: sbatch.to_path_buf(),
        source,
    })?;
    if job_id.is_empty() || !job_id.bytes().all(|b| b.is_ascii_digit()) {
        return Err(BenchError::SlurmFailed {
            command,
            status: status.to_string(),
            stderr: format!("no job id in the output `{}`", first.trim()),
        });
    }
    if !status.success() {
        tracing::warn!("job array {job_id}: sbatch --wait ended with {status} (a task failed)");
    }
    Ok(job_id)
}

/// The planned runs without `done.json`, each with the reason: the first line of its
/// `failed.txt`, or that it never finished.
pub fn unfinished_runs(
    opts: &ReproduceOptions,
    runs: &[PlannedRun],
) -> Result<Vec<String>, BenchError> {
    let mut out = Vec::new();
    for r in runs {
        let state = crate::report::RunState::read(&opts.results, &r.spec)?;
        if state.summary.is_some() {
            continue;
        }
        let why = match &state.failure {
            Some(text) => format!("failed: {}", text.lines().next().unwrap_or("")),
            None if state.metrics.is_empty() => "missing: never started".to_string(),
            None => format!(
                "missing: stopped after iteration {} of {}",
                state.metrics.last().map_or(0, |m| m.iteration),
                r.spec.iterations
            ),
        };
        out.push(format!(
            "{} {} seed {}: {why}",
            r.spec.task,
            r.spec.method.slug(),
            r.spec.seed
        ));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Method;

    fn slurm() -> SlurmOptions {
        SlurmOptions {
            partition: Some("gpu_short".into()),
            time: "1-02:30:00".into(),
            cpus_per_task: 3,
            mem: "6G".into(),
            throttle: Some(7),
        }
    }

    fn spec(label: &str, method: Method, seed: u64) -> RunSpec {
        RunSpec {
            table: 2,
            label: label.into(),
            task: format!("box_pushing_{}_bb", label.replace(' ', "_")),
            method,
            seed,
            budget: BudgetLevel::Smoke,
            iterations: 3,
        }
    }

    fn script(runs: usize, slurm: &SlurmOptions) -> Result<String, BenchError> {
        sbatch_script(&ScriptInput {
            table: 2,
            runs,
            exe: Path::new("/opt/bbrl/bin/bbrl"),
            plan: Path::new("/data/it's here/results/table2/sweep/plan.json"),
            workdir: Path::new("/data/work"),
            log_dir: Path::new("/data/results/table2/sweep/logs"),
            slurm,
        })
    }

    fn directives(text: &str) -> Vec<&str> {
        text.lines()
            .filter_map(|l| l.strip_prefix("#SBATCH "))
            .collect()
    }

    #[test]
    fn every_knob_appears_as_one_directive() {
        let text = script(12, &slurm()).unwrap();
        let d = directives(&text);
        for expected in [
            "--partition=gpu_short",
            "--time=1-02:30:00",
            "--cpus-per-task=3",
            "--mem=6G",
            "--array=0-11%7",
            "--requeue",
            "--open-mode=append",
            "--output=/data/results/table2/sweep/logs/%A_%a.log",
            "--chdir=/data/work",
            "--job-name=bbrl-table2",
        ] {
            assert_eq!(
                d.iter().filter(|l| **l == expected).count(),
                1,
                "`{expected}` once in:\n{text}"
            );
        }
        // The directives come before the first command, or sbatch ignores them.
        let lines: Vec<&str> = text.lines().collect();
        let first_command = lines
            .iter()
            .position(|l| !l.starts_with('#'))
            .expect("a command");
        let last_directive = lines
            .iter()
            .rposition(|l| l.starts_with("#SBATCH"))
            .unwrap();
        assert!(last_directive < first_command, "{text}");
        assert!(text.starts_with("#!/bin/bash\n"));
    }

    #[test]
    fn the_task_execs_train_for_its_plan_entry_with_quoted_paths() {
        let text = script(4, &slurm()).unwrap();
        // The matrix products get the task's CPUs unless the user sized their pool.
        assert!(
            text.lines().any(|l| l
                == "export MATMUL_NUM_THREADS=\"${MATMUL_NUM_THREADS:-${SLURM_CPUS_PER_TASK:-3}}\""),
            "{text}"
        );
        let exec = text
            .lines()
            .find(|l| l.starts_with("exec "))
            .expect("an exec line");
        assert_eq!(
            exec,
            "exec '/opt/bbrl/bin/bbrl' train --plan '/data/it'\\''s here/results/table2/sweep/plan.json' \
             --plan-index \"${SLURM_ARRAY_TASK_ID}\" --threads \"${SLURM_CPUS_PER_TASK:-3}\" --quiet"
        );
        // The quoting survives a real shell: `printf %s <quoted>` gives the path back.
        let quoted = shell_quote("/data/it's here/plan.json");
        let out = Command::new("sh")
            .arg("-c")
            .arg(format!("printf %s {quoted}"))
            .output()
            .unwrap();
        assert_eq!(
            String::from_utf8_lossy(&out.stdout),
            "/data/it's here/plan.json"
        );
    }

    #[test]
    fn array_range_covers_the_plan_and_throttle_is_optional() {
        for runs in [1, 2, 9, 100] {
            let mut s = slurm();
            s.throttle = None;
            let text = script(runs, &s).unwrap();
            let array = directives(&text)
                .into_iter()
                .find_map(|l| l.strip_prefix("--array="))
                .unwrap()
                .to_string();
            assert_eq!(array, format!("0-{}", runs - 1));
            s.partition = None;
            let text = script(runs, &s).unwrap();
            assert!(!text.contains("--partition"), "{text}");
        }
        assert!(script(0, &slurm()).is_err());
    }

    #[test]
    fn malformed_knobs_are_typed_errors_naming_the_option() {
        type Change = fn(&mut SlurmOptions);
        let cases: Vec<(&str, Change)> = vec![
            ("time", |s| s.time = "90".into()),
            ("time", |s| s.time = "1:00:00".into()),
            ("time", |s| s.time = "01:60:00".into()),
            ("time", |s| s.time = "x-01:00:00".into()),
            ("time", |s| s.time = "00:00:00".into()),
            ("mem", |s| s.mem = "4GB".into()),
            ("mem", |s| s.mem = "G".into()),
            ("mem", |s| s.mem = "0".into()),
            ("cpus-per-task", |s| s.cpus_per_task = 0),
            ("throttle", |s| s.throttle = Some(0)),
            ("partition", |s| s.partition = Some("a b".into())),
        ];
        for (option, change) in cases {
            let mut s = slurm();
            change(&mut s);
            match s.validate() {
                Err(BenchError::SlurmOption { option: o, .. }) => assert_eq!(o, option),
                other => panic!("{option}: {other:?} for {s:?}"),
            }
            assert!(script(3, &s).is_err());
        }
        for ok in ["00:10:00", "12:00:00", "7-00:00:00"] {
            let mut s = slurm();
            s.time = ok.into();
            s.validate().unwrap();
        }
        for ok in ["4096", "512M", "16G", "1T"] {
            let mut s = slurm();
            s.mem = ok.into();
            s.validate().unwrap();
        }
        let spaced = sbatch_script(&ScriptInput {
            table: 2,
            runs: 2,
            exe: Path::new("/bin/bbrl"),
            plan: Path::new("/p/plan.json"),
            workdir: Path::new("/p"),
            log_dir: Path::new("/my results/logs"),
            slurm: &slurm(),
        });
        assert!(matches!(spaced, Err(BenchError::SlurmOption { .. })));
    }

    #[test]
    fn plan_file_maps_each_array_index_to_its_run() {
        let dir = std::env::temp_dir().join(format!("bench-sweep-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let planned: Vec<PlannedRun> = [
            spec("dense", Method::BbrlPpo, 0),
            spec("dense", Method::BbrlTrpl, 0),
            spec("temporal sparse", Method::BbrlPpo, 0),
            spec("dense", Method::BbrlPpo, 1),
        ]
        .into_iter()
        .map(|spec| PlannedRun {
            config_path: PathBuf::from(format!("/c/table2/{}.toml", spec.method.slug())),
            spec,
        })
        .collect();
        let results = dir.join("results");
        let plan = SweepPlan::new(2, BudgetLevel::Smoke, &results, &planned);
        let path = dir.join(PLAN_JSON);
        rundir::write_json(&path, &plan).unwrap();
        let back = SweepPlan::load(&path).unwrap();
        assert_eq!(back, plan);
        for (i, p) in planned.iter().enumerate() {
            let run = back.run(&path, i).unwrap();
            assert_eq!(run.index, i);
            assert_eq!(run.spec, p.spec);
            assert_eq!(run.config, p.config_path);
            assert_eq!(run.dir, rundir::run_dir(&results, &p.spec));
        }
        // Distinct runs, distinct directories.
        let mut dirs: Vec<&PathBuf> = back.runs.iter().map(|r| &r.dir).collect();
        dirs.sort();
        dirs.dedup();
        assert_eq!(dirs.len(), planned.len());
        assert!(matches!(
            back.run(&path, 4),
            Err(BenchError::PlanIndex {
                index: 4,
                runs: 4,
                ..
            })
        ));
        // A plan whose indices were edited out of order is refused.
        let mut shuffled = plan.clone();
        shuffled.runs.swap(0, 1);
        rundir::write_json(&path, &shuffled).unwrap();
        assert!(matches!(
            SweepPlan::load(&path),
            Err(BenchError::Corrupt { .. })
        ));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_missing_sbatch_is_a_typed_error() {
        assert!(find_program("sh").is_some());
        assert!(find_program("surely-not-a-program-bbrl").is_none());
        let err = BenchError::SlurmMissing {
            program: "sbatch".into(),
        };
        assert!(err.to_string().contains("sbatch"), "{err}");
    }
}
