//! `bbrl reproduce tableN`: every task variant × method × seed of a table, in parallel
//! child processes, each resumable; finished runs are skipped; then the report.

use std::path::{Path, PathBuf};
use std::process::{Command, ExitStatus};
use std::sync::Mutex;

use crate::BenchError;
use crate::config::{BudgetLevel, ExperimentConfig, Method, TaskVariant, table_configs};
use crate::report::{ReportInput, RunState, write_report};
use crate::rundir::{self, DONE_JSON, RunSpec};

/// Options of one reproduction.
#[derive(Clone, Debug)]
pub struct ReproduceOptions {
    /// Appendix table.
    pub table: u8,
    /// Budget level.
    pub budget: BudgetLevel,
    /// Number of seeds (0, 1, …, seeds − 1).
    pub seeds: u64,
    /// Runs at once.
    pub jobs: usize,
    /// Folder holding the `configs/tableN/` files.
    pub configs: PathBuf,
    /// Results folder (`results/`).
    pub results: PathBuf,
    /// Only these methods (empty: every method of the table).
    pub methods: Vec<Method>,
    /// Only these task variants, by label (`dense`) or task name (`box_pushing_dense`,
    /// `box_pushing_dense_bb`); empty: every variant.
    pub tasks: Vec<String>,
}

impl ReproduceOptions {
    /// Options for every run of `table` with the default folders (`configs/`,
    /// `results/`), one seed, the smoke budget, one job and no filters.
    pub fn new(table: u8) -> Self {
        ReproduceOptions {
            table,
            budget: BudgetLevel::Smoke,
            seeds: 1,
            jobs: 1,
            configs: PathBuf::from("configs"),
            results: PathBuf::from("results"),
            methods: Vec::new(),
            tasks: Vec::new(),
        }
    }

    /// Whether the `--tasks` filter keeps `variant` as run by `method`.
    fn keeps_variant(&self, variant: &TaskVariant, method: Method) -> bool {
        self.tasks.is_empty()
            || self.tasks.iter().any(|t| {
                *t == variant.label || *t == variant.task || *t == variant.task_for(method)
            })
    }
}

/// One planned run: its spec and the config file it comes from.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// What the run is.
    pub spec: RunSpec,
    /// The experiment file.
    pub config_path: PathBuf,
}

/// The paper's claims per table, for the report.
pub fn paper_claims(table: u8) -> &'static [&'static str] {
    match table {
        2 => &[
            "Paper: step-based PPO learns box pushing only with the dense reward; BBRL-TRPL also does well with the temporal and temporal-spatial sparse rewards.",
            "Public anchors (a later re-run of BBRL by the same group on the harder random-initial-state variant, 8 seeds, IQM success after 5e7 interactions): BBRL ≈ 0.54 dense, ≈ 0.45 temporal sparse; PPO ≈ 0.03.",
        ],
        1 => &[
            "Paper: on the sparse reacher, BBRL-TRPL reaches the goal reliably while step-based PPO struggles; with the dense reward all methods learn.",
        ],
        _ => &["See the paper's learning curves for this table."],
    }
}

/// Iterations a run of `config` on `task` takes under `budget`.
pub fn iterations_for(
    config: &ExperimentConfig,
    task: &str,
    budget: BudgetLevel,
) -> Result<u64, BenchError> {
    let Some(total) = config.interaction_budget(budget) else {
        return Ok(config.budget.smoke_iterations);
    };
    let info = envs::task_info(task)?;
    let per_iteration = if config.method.is_black_box() {
        config.hyper.number_samples * info.max_steps as u64
    } else {
        config.hyper.number_samples
    };
    Ok(total.div_ceil(per_iteration.max(1)).max(1))
}

/// Plans the runs of a table; unsupported methods are skipped with a note.
pub fn plan(opts: &ReproduceOptions) -> Result<(Vec<PlannedRun>, Vec<String>), BenchError> {
    let configs = table_configs(&opts.configs, opts.table)?;
    if configs.is_empty() {
        return Err(BenchError::Unsupported(format!(
            "no config files for table {} under {}",
            opts.table,
            opts.configs.display()
        )));
    }
    check_filters(opts, &configs)?;
    let registered = envs::task_names();
    let mut notes = Vec::new();
    let mut runs = Vec::new();
    for (path, config) in &configs {
        if !opts.methods.is_empty() && !opts.methods.contains(&config.method) {
            continue;
        }
        if let Some(reason) = &config.unsupported {
            notes.push(format!(
                "{}: skipped — {reason}",
                config.method.display_name()
            ));
            continue;
        }
        let variants: Vec<&TaskVariant> = config
            .tasks
            .iter()
            .filter(|v| opts.keeps_variant(v, config.method))
            .collect();
        let missing: Vec<String> = variants
            .iter()
            .map(|t| t.task_for(config.method))
            .filter(|t| !registered.contains(&t.as_str()))
            .collect();
        if !missing.is_empty() {
            notes.push(format!(
                "{}: skipped — task(s) {} not implemented yet",
                config.method.display_name(),
                missing.join(", ")
            ));
            continue;
        }
        for variant in variants {
            let task = variant.task_for(config.method);
            let iterations = iterations_for(config, &task, opts.budget)?;
            for seed in 0..opts.seeds {
                runs.push(PlannedRun {
                    spec: RunSpec {
                        table: opts.table,
                        label: variant.label.clone(),
                        task: task.clone(),
                        method: config.method,
                        seed,
                        budget: opts.budget,
                        iterations,
                    },
                    config_path: path.clone(),
                });
            }
        }
    }
    if runs.is_empty() {
        return Err(BenchError::Unsupported(format!(
            "table {} cannot run yet:\n  {}",
            opts.table,
            notes.join("\n  ")
        )));
    }
    runs.sort_by(|a, b| {
        (a.spec.seed, &a.spec.label, a.spec.method).cmp(&(
            b.spec.seed,
            &b.spec.label,
            b.spec.method,
        ))
    });
    Ok((runs, notes))
}

/// Refuses `--methods`/`--tasks` entries that name nothing in the table, so a typo is
/// an error instead of a silently smaller sweep.
fn check_filters(
    opts: &ReproduceOptions,
    configs: &[(PathBuf, ExperimentConfig)],
) -> Result<(), BenchError> {
    for m in &opts.methods {
        if !configs.iter().any(|(_, c)| c.method == *m) {
            return Err(BenchError::UnknownFilter {
                kind: "method",
                value: m.slug().to_string(),
                choices: configs
                    .iter()
                    .map(|(_, c)| c.method.slug().to_string())
                    .collect(),
            });
        }
    }
    for t in &opts.tasks {
        let known = configs.iter().any(|(_, c)| {
            c.tasks
                .iter()
                .any(|v| *t == v.label || *t == v.task || *t == v.task_for(c.method))
        });
        if !known {
            let mut choices: Vec<String> = configs
                .iter()
                .flat_map(|(_, c)| c.tasks.iter().map(|v| v.label.clone()))
                .collect();
            choices.sort();
            choices.dedup();
            return Err(BenchError::UnknownFilter {
                kind: "task",
                value: t.clone(),
                choices,
            });
        }
    }
    Ok(())
}

/// How a child run ended.
#[derive(Debug)]
enum Outcome {
    Skipped,
    Finished,
    Failed(String),
}

/// Runs every planned run not yet finished with up to `jobs` children, then reports.
/// Returns the report text and the number of failed runs.
pub fn reproduce(opts: &ReproduceOptions, exe: &Path) -> Result<(String, usize), BenchError> {
    let (runs, notes) = plan(opts)?;
    for note in &notes {
        tracing::warn!("{note}");
    }
    // Before any run starts: a directory holding another run than the planned one (a
    // finished short run where a paper run is planned, say) stops the reproduction here,
    // rather than being skipped as finished or reported as the planned run.
    for run in &runs {
        rundir::check_spec(&rundir::locate(&opts.results, &run.spec), &run.spec)?;
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let jobs = opts.jobs.max(1);
    let threads = (cores / jobs).max(1);
    tracing::info!(
        runs = runs.len(),
        jobs,
        threads_per_run = threads,
        budget = opts.budget.name(),
        "reproducing table {}",
        opts.table
    );
    let queue = Mutex::new(runs.iter().collect::<Vec<_>>().into_iter());
    let outcomes = Mutex::new(Vec::new());
    std::thread::scope(|scope| {
        for _ in 0..jobs.min(runs.len()) {
            scope.spawn(|| {
                loop {
                    let next = queue.lock().expect("queue lock").next();
                    let Some(run) = next else { break };
                    let outcome = run_child(exe, opts, run, threads);
                    outcomes
                        .lock()
                        .expect("outcome lock")
                        .push((run.spec.clone(), outcome));
                }
            });
        }
    });
    let outcomes = outcomes.into_inner().expect("outcome lock");
    let mut failed = 0;
    for (spec, outcome) in &outcomes {
        match outcome {
            Outcome::Skipped => tracing::info!(
                "{} {} seed {}: already finished",
                spec.task,
                spec.method.slug(),
                spec.seed
            ),
            Outcome::Finished => {}
            Outcome::Failed(why) => {
                failed += 1;
                tracing::error!(
                    "{} {} seed {} failed: {why}",
                    spec.task,
                    spec.method.slug(),
                    spec.seed
                );
            }
        }
    }
    let text = report_table(opts, &runs)?;
    Ok((text, failed))
}

/// Writes the table's report from whatever run directories exist.
pub fn report_table(opts: &ReproduceOptions, runs: &[PlannedRun]) -> Result<String, BenchError> {
    let states: Vec<RunState> = runs
        .iter()
        .map(|r| RunState::read(&opts.results, &r.spec))
        .collect::<Result<_, _>>()?;
    let title = crate::table_title(opts.table);
    let input = ReportInput {
        table: opts.table,
        title,
        budget: opts.budget,
        runs: &states,
        paper_claims: paper_claims(opts.table),
    };
    write_report(&opts.results.join(format!("table{}", opts.table)), &input)
}

/// The environment variable that sizes the matrix products' thread pool.
pub const MATMUL_THREADS_VAR: &str = "MATMUL_NUM_THREADS";

fn run_child(exe: &Path, opts: &ReproduceOptions, run: &PlannedRun, threads: usize) -> Outcome {
    let dir = rundir::locate(&opts.results, &run.spec);
    if dir.join(DONE_JSON).is_file() {
        return Outcome::Skipped;
    }
    tracing::info!(
        "start {} {} seed {}",
        run.spec.task,
        run.spec.method.slug(),
        run.spec.seed
    );
    let mut child = Command::new(exe);
    // The matrix products' own pool (matrixmultiply's `threading`) takes its size from
    // this variable: as many product threads as the run has workers, unless the user
    // set it.
    if std::env::var_os(MATMUL_THREADS_VAR).is_none() {
        child.env(MATMUL_THREADS_VAR, threads.to_string());
    }
    let status: std::io::Result<ExitStatus> = child
        .arg("train")
        .arg("--config")
        .arg(&run.config_path)
        .args(["--task", &run.spec.label])
        .args(["--seed", &run.spec.seed.to_string()])
        .args(["--budget", run.spec.budget.name()])
        .args(["--threads", &threads.to_string()])
        .arg("--results")
        .arg(&opts.results)
        .arg("--quiet")
        .status();
    match status {
        Ok(s) if s.success() => Outcome::Finished,
        Ok(s) => Outcome::Failed(match std::fs::read_to_string(dir.join(crate::FAILED_TXT)) {
            Ok(text) => text.lines().next().unwrap_or("").to_string(),
            Err(_) => format!("exited with {s}"),
        }),
        Err(e) => Outcome::Failed(format!("could not start {}: {e}", exe.display())),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn options() -> ReproduceOptions {
        let mut o = ReproduceOptions::new(2);
        o.configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        o
    }

    fn cells(runs: &[PlannedRun]) -> Vec<(String, Method, u64)> {
        runs.iter()
            .map(|r| (r.spec.label.clone(), r.spec.method, r.spec.seed))
            .collect()
    }

    #[test]
    fn filters_keep_exactly_the_named_methods_and_variants() {
        let (all, _) = plan(&options()).unwrap();
        let mut o = options();
        o.seeds = 2;
        o.methods = vec![Method::BbrlTrpl, Method::BbrlPpo];
        // A label, and a variant named by its black-box task name.
        o.tasks = vec!["dense".into(), "box_pushing_temporal_sparse_bb".into()];
        let (runs, _) = plan(&o).unwrap();
        let mut expected = Vec::new();
        for seed in 0..2 {
            for label in ["dense", "temporal sparse"] {
                for method in [Method::BbrlPpo, Method::BbrlTrpl] {
                    expected.push((label.to_string(), method, seed));
                }
            }
        }
        assert_eq!(cells(&runs), expected);
        // The filtered runs are the unfiltered plan's runs, unchanged.
        let mut o1 = o.clone();
        o1.seeds = 1;
        for r in plan(&o1).unwrap().0 {
            assert!(
                all.iter()
                    .any(|a| a.spec == r.spec && a.config_path == r.config_path),
                "{:?} not in the full plan",
                r.spec
            );
        }
        // The step-based name of a variant selects it for every method.
        o1.methods = vec![Method::Ppo];
        o1.tasks = vec!["box_pushing_dense".into()];
        let (ppo, _) = plan(&o1).unwrap();
        assert_eq!(cells(&ppo), vec![("dense".to_string(), Method::Ppo, 0)]);
    }

    #[test]
    fn filters_naming_nothing_are_errors_with_the_choices() {
        let mut o = options();
        o.tasks = vec!["dense".into(), "sparse-ish".into()];
        match plan(&o) {
            Err(BenchError::UnknownFilter {
                kind,
                value,
                choices,
            }) => {
                assert_eq!((kind, value.as_str()), ("task", "sparse-ish"));
                assert!(
                    choices.contains(&"temporal sparse".to_string()),
                    "{choices:?}"
                );
            }
            other => panic!("{other:?}"),
        }
        // A method whose config is unsupported leaves nothing to run: refused too (a
        // copy of table 2 whose NDP file is marked unsupported).
        let dir = std::env::temp_dir().join(format!("bench-unsupported-{}", std::process::id()));
        let table2 = dir.join("table2");
        std::fs::create_dir_all(&table2).unwrap();
        for e in std::fs::read_dir(options().configs.join("table2")).unwrap() {
            let path = e.unwrap().path();
            let mut text = std::fs::read_to_string(&path).unwrap();
            if path.file_name().is_some_and(|n| n == "ndp.toml") {
                text = text.replacen("\n[[tasks]]", "\nunsupported = \"not here\"\n[[tasks]]", 1);
            }
            std::fs::write(table2.join(path.file_name().unwrap()), text).unwrap();
        }
        let mut o = options();
        o.configs = dir.clone();
        o.methods = vec![Method::Ndp];
        assert!(matches!(plan(&o), Err(BenchError::Unsupported(m)) if m.contains("not here")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[cfg(test)]
mod table_plans {
    use super::*;

    /// Every table of the appendix plans one run per registered task variant × supported
    /// method × seed, and names each method it skips with the reason (unsupported, or
    /// the unregistered task).
    #[test]
    fn every_table_plans_its_registered_runs_and_names_what_it_skips() {
        let configs_dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let registered = envs::task_names();
        for table in 1..=6u8 {
            let mut o = ReproduceOptions::new(table);
            o.configs = configs_dir.clone();
            o.seeds = 2;
            let configs = table_configs(&o.configs, table).unwrap();
            assert!(!configs.is_empty(), "table {table} has config files");
            let mut expected = 0usize;
            let mut skipped = Vec::new();
            for (_, c) in &configs {
                let tasks: Vec<String> = c.tasks.iter().map(|v| v.task_for(c.method)).collect();
                if c.unsupported.is_some()
                    || tasks.iter().any(|t| !registered.contains(&t.as_str()))
                {
                    skipped.push(c.method.display_name());
                } else {
                    expected += tasks.len() * 2;
                }
            }
            match plan(&o) {
                Ok((runs, notes)) => {
                    assert_eq!(runs.len(), expected, "table {table}: {notes:?}");
                    for name in &skipped {
                        assert!(
                            notes.iter().any(|n| n.starts_with(name)),
                            "table {table}: no note for skipped {name}: {notes:?}"
                        );
                    }
                    for r in &runs {
                        assert!(registered.contains(&r.spec.task.as_str()));
                        assert!(r.spec.iterations >= 1);
                    }
                }
                // Nothing runnable: refused, naming what is missing.
                Err(BenchError::Unsupported(msg)) => {
                    assert_eq!(expected, 0, "table {table} refused: {msg}");
                    for name in &skipped {
                        assert!(msg.contains(name), "table {table}: {name} not named: {msg}");
                    }
                }
                Err(e) => panic!("table {table}: {e}"),
            }
        }
    }
}

#[cfg(test)]
mod budgets {
    use super::*;
    use crate::rundir::{MetricRecord, RUN_JSON, RunSummary, legacy_run_dir, write_json};

    fn options(results: &Path, budget: BudgetLevel) -> ReproduceOptions {
        let mut o = ReproduceOptions::new(6);
        o.configs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        o.results = results.to_path_buf();
        o.methods = vec![Method::BbrlTrpl];
        o.budget = budget;
        o
    }

    fn only_spec(o: &ReproduceOptions) -> RunSpec {
        let (runs, _) = plan(o).unwrap();
        assert_eq!(runs.len(), 1);
        runs[0].spec.clone()
    }

    /// Writes a finished run whose `run.json` is `stored` into `dir`.
    fn finished(dir: &Path, stored: &RunSpec, success: f64) {
        std::fs::create_dir_all(dir).unwrap();
        write_json(&dir.join(RUN_JSON), stored).unwrap();
        let record = MetricRecord {
            iteration: 1,
            values: [(crate::report::INTERACTIONS_KEY.to_string(), 350.0)]
                .into_iter()
                .collect(),
        };
        rundir::write_metrics(dir, &[record]).unwrap();
        let summary = RunSummary {
            iterations: stored.iterations,
            interactions: 350 * stored.iterations,
            final_success_rate: success,
            final_return: 1.0,
            eval_episodes: 10,
            final_metrics: Default::default(),
            wall_time_s: 1.0,
        };
        write_json(&dir.join(DONE_JSON), &summary).unwrap();
    }

    fn temp(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("bench-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        dir
    }

    /// The bug this guards against: a finished short-budget run, in the run-directory
    /// layout that did not name the budget, was skipped by `reproduce --budget paper` as
    /// "already finished" and reported as the paper run.
    #[test]
    fn a_finished_run_of_one_budget_is_never_a_finished_run_of_another() {
        let results = temp("budgets");
        let short = options(&results, BudgetLevel::Short);
        let paper = options(&results, BudgetLevel::Paper);
        let (short_spec, paper_spec) = (only_spec(&short), only_spec(&paper));
        assert!(short_spec.iterations < paper_spec.iterations);
        // Both layouts: the finished short run in the older one.
        let legacy = legacy_run_dir(&results, &short_spec);
        assert_eq!(legacy, legacy_run_dir(&results, &paper_spec));
        assert_ne!(
            rundir::run_dir(&results, &short_spec),
            rundir::run_dir(&results, &paper_spec)
        );
        finished(&legacy, &short_spec, 0.25);

        // The short run is found where it is and read as itself ...
        assert_eq!(rundir::locate(&results, &short_spec), legacy);
        let read = RunState::read(&results, &short_spec).unwrap();
        assert_eq!(read.dir, legacy);
        assert_eq!(read.summary.unwrap().final_success_rate, 0.25);
        // ... and the paper run is not it: not run yet, in its own directory.
        let paper_dir = rundir::locate(&results, &paper_spec);
        assert_eq!(paper_dir, rundir::run_dir(&results, &paper_spec));
        assert!(
            RunState::read(&results, &paper_spec)
                .unwrap()
                .summary
                .is_none()
        );

        // `reproduce --budget paper` tries to run it (and fails only because the
        // executable does not exist), where it used to skip it as finished.
        let missing_exe = results.join("no-such-bbrl");
        let (_, failed) = reproduce(&paper, &missing_exe).unwrap();
        assert_eq!(failed, 1);
        // `reproduce --budget short` skips its finished run: no child is started.
        let (_, failed) = reproduce(&short, &missing_exe).unwrap();
        assert_eq!(failed, 0);
        // The finished short run is untouched.
        assert_eq!(
            rundir::read_json::<RunSpec>(&legacy.join(RUN_JSON)).unwrap(),
            short_spec
        );

        // An older-layout directory whose `run.json` cannot be read is not taken for
        // the planned run either.
        std::fs::write(legacy.join(RUN_JSON), "{\"table\": 6,").unwrap();
        assert_eq!(
            rundir::locate(&results, &short_spec),
            rundir::run_dir(&results, &short_spec)
        );
        let _ = std::fs::remove_dir_all(&results);
    }

    /// A run directory at the planned place that holds another finished run (here one
    /// trained with `bbrl train --iterations 5`) is a typed error naming the directory
    /// and the fields that differ, for the report and for `reproduce`, before any run
    /// starts.
    #[test]
    fn a_run_directory_holding_another_run_is_a_typed_error_naming_it() {
        let results = temp("mismatch");
        let paper = options(&results, BudgetLevel::Paper);
        let spec = only_spec(&paper);
        let dir = rundir::run_dir(&results, &spec);
        let mut stored = spec.clone();
        stored.iterations = 5;
        finished(&dir, &stored, 1.0);

        let expected = format!("iterations 5 (planned: {})", spec.iterations);
        let check = |e: BenchError| match &e {
            BenchError::RunMismatch {
                dir: d,
                differences,
            } => {
                assert_eq!(d, &dir);
                assert_eq!(differences, &vec![expected.clone()]);
                let text = e.to_string();
                assert_eq!(text.matches(&*dir.to_string_lossy()).count(), 1, "{text}");
            }
            other => panic!("{other:?}"),
        };
        check(RunState::read(&results, &spec).unwrap_err());
        check(reproduce(&paper, &results.join("no-such-bbrl")).unwrap_err());
        // The stored run is left as it was.
        assert_eq!(
            rundir::read_json::<RunSpec>(&dir.join(RUN_JSON)).unwrap(),
            stored
        );
        // Unfinished, the same directory is the planned run in progress: training
        // resumes it to the planned iterations, and the report shows it as running.
        std::fs::remove_file(dir.join(DONE_JSON)).unwrap();
        let state = RunState::read(&results, &spec).unwrap();
        assert!(state.summary.is_none());
        assert_eq!(state.metrics.len(), 1);
        let _ = std::fs::remove_dir_all(&results);
    }
}
