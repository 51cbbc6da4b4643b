//! One training run: experiment file + task variant + seed → a run directory.
//!
//! The run resumes from its checkpoint when one exists (metrics written after that
//! checkpoint by an interrupted invocation are dropped, so the curve stays exactly the
//! one an uninterrupted run writes), checkpoints periodically, evaluates the mean policy
//! at the end and writes `done.json`. A failure leaves `failed.txt` with the error.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use algos::{AlgoConfig, IterationRecord, MetricsSink, Trainer, TrainerOptions};
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::config::{BudgetLevel, ExperimentConfig, TaskVariant};
use crate::provenance::Provenance;
use crate::report::{INTERACTIONS_KEY, SUCCESS_KEY};
use crate::rundir::{
    self, CHECKPOINT_DIR, CONFIG_TOML, DONE_JSON, METRICS_CSV, METRICS_JSONL, MetricRecord,
    PROVENANCE_JSON, RUN_JSON, RunSpec, RunSummary,
};
use crate::setup::{TaskSetup, algo_config, resolve_task};

/// Episodes of the final mean-policy evaluation.
pub const EVAL_EPISODES: usize = 100;
/// Seed of the evaluation contexts: the same for every run, so methods are compared on
/// the same contexts.
pub const EVAL_SEED: u64 = 1_000_000_007;
/// Checkpoints per run (at most; at least one every this fraction of the run).
const CHECKPOINTS_PER_RUN: u64 = 50;

/// A request to train one run.
#[derive(Clone, Debug)]
pub struct TrainRequest {
    /// The experiment file it came from.
    pub config_path: PathBuf,
    /// Its parsed content.
    pub experiment: ExperimentConfig,
    /// Task variant label or registered task (default: the first variant).
    pub task: Option<String>,
    /// Seed.
    pub seed: u64,
    /// Budget level.
    pub budget: BudgetLevel,
    /// Iterations instead of the budget's.
    pub iterations: Option<u64>,
    /// Run directory instead of the default one under `results`.
    pub out: Option<PathBuf>,
    /// Results folder.
    pub results: PathBuf,
    /// Worker threads (0 = all cores).
    pub threads: usize,
    /// Show a progress bar.
    pub progress: bool,
}

/// The resolved configuration saved as `config.toml` in the run directory.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ResolvedConfig {
    /// What is run.
    pub run: RunSpec,
    /// Worker threads.
    pub threads: usize,
    /// The algorithm's full configuration, defaults included.
    pub algorithm: AlgoConfig,
    /// The task it trains on, with the table's task rows applied.
    pub task: TaskSetup,
    /// The experiment file as read.
    pub experiment: ExperimentConfig,
}

/// Picks the task variant named by `task` (a label or a task name).
pub fn select_variant(
    config: &ExperimentConfig,
    task: Option<&str>,
) -> Result<TaskVariant, BenchError> {
    match task {
        None => Ok(config.tasks[0].clone()),
        Some(t) => config
            .tasks
            .iter()
            .find(|v| v.label == t || v.task == t || v.task_for(config.method) == t)
            .cloned()
            .ok_or_else(|| {
                let known: Vec<&str> = config.tasks.iter().map(|v| v.label.as_str()).collect();
                BenchError::Unsupported(format!(
                    "`{t}` is not a task variant of this file; it has {known:?}"
                ))
            }),
    }
}

/// Appends every record to `metrics.jsonl` and `metrics.csv`, and drives the progress bar.
///
/// Each record goes out as one write per file, and `metrics.jsonl` is flushed to disk
/// before the iteration's checkpoint can be written, so a checkpoint never gets ahead
/// of the metrics. The CSV columns are the metric names sorted (as in
/// [`rundir::metrics_csv`]), so a resumed run's file equals an uninterrupted one's.
struct RunSink {
    /// The run directory.
    dir: PathBuf,
    jsonl: std::fs::File,
    csv: std::fs::File,
    /// CSV columns after `iteration`; empty until the header is written.
    columns: Vec<String>,
    bar: Option<indicatif::ProgressBar>,
    /// TensorBoard events of the same records.
    events: crate::tensorboard::EventWriter,
}

impl MetricsSink for RunSink {
    fn record(
        &mut self,
        record: &IterationRecord,
    ) -> Result<(), Box<dyn std::error::Error + Send + Sync>> {
        let values = record.entries.iter().cloned().collect();
        let m = MetricRecord {
            iteration: record.iteration,
            values,
        };
        self.jsonl
            .write_all(format!("{}\n", serde_json::to_string(&m)?).as_bytes())?;
        self.jsonl.sync_data()?;
        self.events.record(&m)?;
        let mut csv = String::new();
        if self.columns.is_empty() {
            self.columns = m.values.keys().cloned().collect();
            csv = format!("iteration,{}\n", self.columns.join(","));
        }
        if m.values.keys().any(|k| !self.columns.contains(k)) {
            // A metric that first appears now (say a task measure of simulated episodes
            // after an iteration whose episodes were all rejected): the CSV is written
            // again from metrics.jsonl, which already holds this record, with the new
            // column in its sorted place.
            let records = rundir::read_metrics(&self.dir, None)?;
            let path = self.dir.join(METRICS_CSV);
            rundir::write_atomic(&path, rundir::metrics_csv(&records).as_bytes())?;
            self.csv = OpenOptions::new().append(true).open(&path)?;
            self.columns = m.values.keys().chain(&self.columns).cloned().collect();
            self.columns.sort();
            self.columns.dedup();
            csv.clear();
        } else {
            csv.push_str(&m.iteration.to_string());
            for name in &self.columns {
                csv.push(',');
                if let Some(v) = m.values.get(name) {
                    csv.push_str(&v.to_string());
                }
            }
            csv.push('\n');
        }
        self.csv.write_all(csv.as_bytes())?;
        if let Some(bar) = &self.bar {
            bar.set_position(record.iteration);
            bar.set_message(format!(
                "{:.0} interactions, success {:.2}",
                record.get(INTERACTIONS_KEY).unwrap_or(0.0),
                record.get(SUCCESS_KEY).unwrap_or(0.0)
            ));
        }
        Ok(())
    }
}

impl RunSink {
    /// Opens the metric files of `dir`, keeping only the records up to `iteration` (the
    /// checkpoint's), which are rewritten in both files; these records must all be there
    /// (see [`rundir::read_metrics`]). A fresh run (`iteration` 0) starts empty files.
    fn open(
        dir: &Path,
        iteration: u64,
        bar: Option<indicatif::ProgressBar>,
    ) -> Result<Self, BenchError> {
        let kept = if iteration == 0 {
            Vec::new()
        } else {
            rundir::read_metrics(dir, Some(iteration))?
        };
        if kept.is_empty() {
            for f in [METRICS_JSONL, METRICS_CSV] {
                let _ = std::fs::remove_file(dir.join(f));
            }
        } else {
            rundir::write_metrics(dir, &kept)?;
        }
        let mut columns: Vec<String> = kept.iter().flat_map(|r| r.values.keys()).cloned().collect();
        columns.sort();
        columns.dedup();
        let open = |name: &str| {
            let path = dir.join(name);
            OpenOptions::new()
                .create(true)
                .append(true)
                .open(&path)
                .map_err(|source| BenchError::Io { path, source })
        };
        Ok(RunSink {
            dir: dir.to_path_buf(),
            jsonl: open(METRICS_JSONL)?,
            csv: open(METRICS_CSV)?,
            columns,
            bar,
            events: crate::tensorboard::EventWriter::start(dir, &kept)?,
        })
    }
}

/// Trains (or resumes) one run and returns its summary.
pub fn train(req: &TrainRequest) -> Result<RunSummary, BenchError> {
    let exp = &req.experiment;
    if let Some(reason) = &exp.unsupported {
        return Err(BenchError::Unsupported(format!(
            "{}: {reason}",
            req.config_path.display()
        )));
    }
    let variant = select_variant(exp, req.task.as_deref())?;
    let task_name = variant.task_for(exp.method);
    let info = envs::task_info(&task_name)?;
    let iterations = match req.iterations {
        Some(n) => n,
        None => crate::reproduce::iterations_for(exp, &task_name, req.budget)?,
    };
    let spec = RunSpec {
        table: exp.table,
        label: variant.label.clone(),
        task: task_name.clone(),
        method: exp.method,
        seed: req.seed,
        budget: req.budget,
        iterations,
    };
    let dir = req
        .out
        .clone()
        .unwrap_or_else(|| rundir::locate(&req.results, &spec));
    rundir::check_spec(&dir, &spec)?;
    std::fs::create_dir_all(&dir).map_err(|source| BenchError::Io {
        path: dir.clone(),
        source,
    })?;
    let _ = std::fs::remove_file(dir.join(crate::FAILED_TXT));
    let result = train_in(req, &spec, &info, &dir);
    if let Err(e) = &result {
        let text = crate::error_messages(crate::error_chain(e)).join("\ncaused by: ") + "\n";
        let _ = rundir::write_atomic(&dir.join(crate::FAILED_TXT), text.as_bytes());
    }
    result
}

fn train_in(
    req: &TrainRequest,
    spec: &RunSpec,
    info: &envs::TaskInfo,
    dir: &Path,
) -> Result<RunSummary, BenchError> {
    // Resolved here, not before the run directory exists, so that rows the task cannot
    // take are recorded in `failed.txt` and reported like any other failure.
    let setup = resolve_task(spec.method, &req.experiment.hyper, &spec.task)?;
    let threads = if req.threads == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        req.threads
    };
    // All data-parallel work (rollouts, projections) runs on this pool; results do not
    // depend on its size. A second call in the same process keeps the first pool.
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();

    if dir.join(DONE_JSON).is_file() {
        tracing::info!("{} already finished", dir.display());
        return rundir::read_json(&dir.join(DONE_JSON));
    }
    let algorithm = algo_config(spec.method, &req.experiment.hyper, info, spec.iterations)?;
    let resolved = ResolvedConfig {
        run: spec.clone(),
        threads,
        algorithm: algorithm.clone(),
        task: setup.clone(),
        experiment: req.experiment.clone(),
    };
    check_resumed_config(dir, &resolved)?;
    let toml_text = toml::to_string(&resolved).map_err(|e| BenchError::Corrupt {
        path: dir.join(CONFIG_TOML),
        message: e.to_string(),
    })?;
    rundir::write_atomic(&dir.join(CONFIG_TOML), toml_text.as_bytes())?;
    rundir::write_json(&dir.join(RUN_JSON), spec)?;
    if !dir.join(PROVENANCE_JSON).is_file() {
        let workspace = std::env::current_dir().unwrap_or_else(|_| PathBuf::from("."));
        let provenance = Provenance::collect(&workspace, &spec.task, spec.seed, threads);
        rundir::write_json(&dir.join(PROVENANCE_JSON), &provenance)?;
    }

    let task = setup.build(&algorithm, threads)?;
    let options = TrainerOptions {
        checkpoint_dir: Some(dir.join(CHECKPOINT_DIR)),
        checkpoint_every: spec.iterations.div_ceil(CHECKPOINTS_PER_RUN).max(1),
    };
    let mut trainer =
        Trainer::new_or_resume(algorithm, task, spec.seed, options).map_err(algo_error)?;
    let start_iteration = trainer.iteration();
    if start_iteration > 0 {
        tracing::info!(
            "resuming {} from iteration {start_iteration}",
            dir.display()
        );
    }
    let bar = req.progress.then(|| {
        let bar = indicatif::ProgressBar::new(spec.iterations);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{prefix} [{bar:30}] {pos}/{len} it · {msg} · ETA {eta}",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(format!(
            "{} {} seed {}",
            spec.task,
            spec.method.slug(),
            spec.seed
        ));
        bar.set_position(start_iteration);
        bar
    });
    let mut sink = RunSink::open(dir, start_iteration, bar.clone())?;
    let started = Instant::now();
    trainer
        .run_until(spec.iterations, &mut sink)
        .map_err(algo_error)?;
    trainer.save_checkpoint().map_err(algo_error)?;
    if let Some(bar) = bar {
        bar.finish_and_clear();
    }
    let eval = trainer
        .eval_mean_policy(EVAL_EPISODES, EVAL_SEED)
        .map_err(algo_error)?;
    // The whole curve, 1 to the last iteration, or a typed error.
    let records = rundir::read_metrics(dir, Some(trainer.iteration()))?;
    let wall: f64 = records
        .iter()
        .filter_map(|r| r.values.get("time/total"))
        .sum::<f64>()
        .max(started.elapsed().as_secs_f64());
    let summary = RunSummary {
        iterations: trainer.iteration(),
        interactions: trainer.env_steps(),
        final_success_rate: eval.success_rate,
        final_return: eval.mean_return,
        eval_episodes: eval.episodes,
        final_metrics: eval.metrics.iter().cloned().collect(),
        wall_time_s: wall,
    };
    rundir::write_json(&dir.join(DONE_JSON), &summary)?;
    Ok(summary)
}

/// Refuses to resume a run directory whose checkpoint was trained with another resolved
/// configuration: another algorithm configuration or another task setup (the rows that
/// configure the task, such as the black-box `weight_scale`, are not in the algorithm's
/// checkpoint). The thread count may differ: results do not depend on it.
fn check_resumed_config(dir: &Path, resolved: &ResolvedConfig) -> Result<(), BenchError> {
    let path = dir.join(CONFIG_TOML);
    if !algos::checkpoint::exists(&dir.join(CHECKPOINT_DIR)) {
        return Ok(());
    }
    let corrupt = |message: String| BenchError::Corrupt {
        path: path.clone(),
        message,
    };
    if !path.is_file() {
        // Every version writes the config before the first checkpoint.
        return Err(corrupt(
            "missing beside a checkpoint, so the configuration the run was started with \
             cannot be checked; remove the run directory to run it anew"
                .into(),
        ));
    }
    let text = std::fs::read_to_string(&path).map_err(|source| BenchError::Io {
        path: path.clone(),
        source,
    })?;
    let stored: ResolvedConfig = toml::from_str(&text).map_err(|e| {
        corrupt(format!(
            "{} (a run directory from another version of bbrl? remove it to run anew)",
            e.to_string().trim_end()
        ))
    })?;
    let value = |r: &ResolvedConfig| {
        let part = |v: Result<toml::Value, toml::ser::Error>| v.map_err(|e| corrupt(e.to_string()));
        let mut t = toml::map::Map::new();
        t.insert(
            "algorithm".into(),
            part(toml::Value::try_from(&r.algorithm))?,
        );
        t.insert("task".into(), part(toml::Value::try_from(&r.task))?);
        Ok::<_, BenchError>(toml::Value::Table(t))
    };
    let (old, new) = (value(&stored)?, value(resolved)?);
    let mut rows = Vec::new();
    differing_paths(Some(&old), Some(&new), String::new(), &mut rows);
    let Some((first, was, now)) = rows.first().cloned() else {
        return Ok(());
    };
    Err(BenchError::ResumeMismatch {
        dir: dir.to_path_buf(),
        rows: rows.into_iter().map(|(p, _, _)| p).collect(),
        detail: format!("`{first}` was {was}, is now {now}"),
    })
}

/// The dotted paths where two TOML values differ, with both values as text (`absent`
/// where a side has none), in key order.
fn differing_paths(
    a: Option<&toml::Value>,
    b: Option<&toml::Value>,
    path: String,
    out: &mut Vec<(String, String, String)>,
) {
    if let (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) = (a, b) {
        let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
        keys.sort();
        keys.dedup();
        for k in keys {
            let sub = if path.is_empty() {
                k.clone()
            } else {
                format!("{path}.{k}")
            };
            differing_paths(x.get(k), y.get(k), sub, out);
        }
    } else if a != b {
        let show =
            |v: Option<&toml::Value>| v.map_or_else(|| "absent".to_string(), |v| v.to_string());
        out.push((path, show(a), show(b)));
    }
}

fn algo_error(e: algos::AlgoError) -> BenchError {
    BenchError::Algo(Box::new(e))
}

/// Evaluates the mean policy stored in a run directory's checkpoint.
pub fn evaluate_run(
    path: &Path,
    episodes: usize,
    seed: u64,
) -> Result<algos::EvalResult, BenchError> {
    let dir = if path.ends_with(CHECKPOINT_DIR) {
        path.parent().unwrap_or(path).to_path_buf()
    } else {
        path.to_path_buf()
    };
    let text = std::fs::read_to_string(dir.join(CONFIG_TOML)).map_err(|source| BenchError::Io {
        path: dir.join(CONFIG_TOML),
        source,
    })?;
    let resolved: ResolvedConfig = toml::from_str(&text).map_err(|e| BenchError::Corrupt {
        path: dir.join(CONFIG_TOML),
        message: e.to_string(),
    })?;
    let task = resolved.task.build(&resolved.algorithm, resolved.threads)?;
    let options = TrainerOptions {
        checkpoint_dir: Some(dir.join(CHECKPOINT_DIR)),
        checkpoint_every: 0,
    };
    let mut trainer = Trainer::resume(resolved.algorithm, task, resolved.run.seed, options)
        .map_err(algo_error)?;
    trainer.eval_mean_policy(episodes, seed).map_err(algo_error)
}

/// One episode of a registered task as JSON (see `envs::rollout_json`): `params` is a
/// JSON array of parameters (black-box tasks), `actions` a JSON array of action arrays
/// (step-based tasks).
pub fn rollout(
    task: &str,
    seed: u64,
    params: Option<&str>,
    actions: Option<&str>,
) -> Result<String, BenchError> {
    fn parse<T: for<'de> Deserialize<'de>>(what: &str, s: &str) -> Result<T, BenchError> {
        serde_json::from_str(s).map_err(|e| {
            BenchError::Unsupported(format!("--{what} is not a JSON array of numbers: {e}"))
        })
    }
    let request = envs::RolloutRequest {
        task: task.to_string(),
        seed,
        params: params.map(|p| parse("params", p)).transpose()?,
        actions: actions.map(|a| parse("actions", a)).transpose()?,
        ..envs::RolloutRequest::default()
    };
    let value = envs::rollout_json(&request)?;
    Ok(serde_json::to_string_pretty(&value).expect("JSON values serialise"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Hyper;
    use crate::setup::ppo_num_envs;
    use algos::Task;

    #[test]
    fn ppo_env_count_divides_the_samples() {
        assert_eq!(ppo_num_envs(16000, 100), 160);
        assert_eq!(ppo_num_envs(16000, 200), 80);
        // 16384 / 250 = 65.5: the largest divisor at most 66 is 64.
        assert_eq!(ppo_num_envs(16384, 250), 64);
        assert_eq!(ppo_num_envs(16000, 350), 40);
        assert_eq!(ppo_num_envs(7, 100), 1);
    }

    /// Each table's NDP column becomes an NDP configuration with the table's weight
    /// scale and basis count, PPO's settings from the same rows, and one episode per
    /// environment copy per iteration; the task it trains on exposes a controller of
    /// one DoF per action.
    #[test]
    fn ndp_columns_become_ndp_configs_on_controlled_step_tasks() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        for (table, scale, minibatches) in [(1u8, 20.0, 32), (2, 10.0, 40), (3, 100.0, 32)] {
            let exp = ExperimentConfig::load(&root.join(format!("table{table}/ndp.toml"))).unwrap();
            let task = exp.tasks[0].task_for(exp.method);
            let info = envs::task_info(&task).unwrap();
            let cfg = algo_config(exp.method, &exp.hyper, &info, 7).unwrap();
            let AlgoConfig::Ndp(c) = &cfg else {
                panic!("table {table}: {cfg:?}")
            };
            assert_eq!(c.weight_scale, scale, "table {table}");
            assert_eq!(c.num_basis, 5);
            assert_eq!(c.ppo.number_minibatches, minibatches);
            assert_eq!(c.ppo.lr_decay_iterations, 7);
            assert_eq!(c.ppo.num_envs * info.max_steps, c.ppo.number_samples);
            cfg.validate().unwrap();
            let setup = resolve_task(exp.method, &exp.hyper, &task).unwrap();
            let Task::Step(env) = setup.build(&cfg, 1).unwrap() else {
                panic!("table {table}: NDP trains on the step-based task")
            };
            let controller = env.controller().expect("a tracking controller");
            assert_eq!(controller.num_dof(), env.spec().act_dim, "table {table}");
        }
    }

    /// The `weight_scale` row of a black-box column reaches the task's movement
    /// primitive: parameters `p` under scale 10 (Table 3's default) give exactly the
    /// episode of `10·p` under the literal scale 1, and a different one from `p` under
    /// scale 1.
    #[test]
    fn the_weight_scale_row_scales_the_black_box_primitive() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let mut exp = ExperimentConfig::load(&root.join("table3/bbrl_trpl.toml")).unwrap();
        assert_eq!(exp.hyper.weight_scale, Some(10.0));
        exp.hyper.weight_scale = Some(1.0);
        let task = exp.tasks[0].task_for(exp.method);
        let info = envs::task_info(&task).unwrap();
        let cfg = algo_config(exp.method, &exp.hyper, &info, 1).unwrap();
        let mut ten = exp.hyper.clone();
        ten.weight_scale = Some(10.0);
        let episodic = |h: &Hyper| match resolve_task(exp.method, h, &task)
            .unwrap()
            .build(&cfg, 1)
            .unwrap()
        {
            Task::Episodic(e) => e,
            Task::Step(_) => panic!("BBRL trains on the black-box task"),
        };
        let (one, scaled) = (episodic(&exp.hyper), episodic(&ten));
        let context = one.sample_contexts(&[5]).unwrap().remove(0);
        let p: Vec<f64> = (0..info.num_params)
            .map(|i| 0.4 * ((i as f64) * 1.3).sin())
            .collect();
        let job = |params: Vec<f64>| envs::EpisodeJob {
            seed: 5,
            context: context.clone(),
            params,
        };
        let a = scaled.run_episodes(&[job(p.clone())]).unwrap();
        let b = one
            .run_episodes(&[job(p.iter().map(|x| 10.0 * x).collect())])
            .unwrap();
        let c = one.run_episodes(&[job(p)]).unwrap();
        assert_eq!(a, b);
        assert_ne!(a[0].ret, c[0].ret);
    }

    /// A run directory resumes only with the hyper-parameter rows it was started with:
    /// another `weight_scale` (a row the algorithm's checkpoint does not cover) is a
    /// typed error naming the row, and nothing in the directory changes; the same rows
    /// with another thread count resume.
    #[test]
    fn a_run_resumes_only_with_its_own_rows() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let config_path = root.join("table1/bbrl_trpl.toml");
        let experiment = ExperimentConfig::load(&config_path).unwrap();
        let dir = std::env::temp_dir().join(format!("bbrl-resume-rows-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let request =
            |experiment: ExperimentConfig, iterations: u64, threads: usize| TrainRequest {
                config_path: config_path.clone(),
                experiment,
                task: None,
                seed: 0,
                budget: BudgetLevel::Smoke,
                iterations: Some(iterations),
                out: Some(dir.clone()),
                results: dir.clone(),
                threads,
                progress: false,
            };
        // Stopped after one of two iterations: the directory keeps its checkpoint.
        let first = train(&request(experiment.clone(), 1, 1)).unwrap();
        assert_eq!(first.iterations, 1);
        std::fs::remove_file(dir.join(DONE_JSON)).unwrap();
        let stored = std::fs::read_to_string(dir.join(CONFIG_TOML)).unwrap();

        let mut other = experiment.clone();
        other.hyper.weight_scale = Some(10.0);
        let err = train(&request(other, 2, 1)).unwrap_err();
        match &err {
            BenchError::ResumeMismatch { rows, detail, .. } => {
                assert_eq!(
                    rows,
                    &["task.black_box.mp.weight_scale".to_string()],
                    "{err}"
                );
                assert!(detail.contains("1.0") && detail.contains("10.0"), "{err}");
            }
            e => panic!("expected a mismatch, got {e}"),
        }
        assert_eq!(
            std::fs::read_to_string(dir.join(CONFIG_TOML)).unwrap(),
            stored
        );

        let resumed = train(&request(experiment, 2, 2)).unwrap();
        assert_eq!(resumed.iterations, 2);
        let _ = std::fs::remove_dir_all(&dir);
    }

    /// `bbrl train` writes events beside `metrics.jsonl` that hold the same values at the
    /// same steps; a resume drops the events written after the checkpoint together with
    /// their metric records, so each step appears once.
    #[test]
    fn train_writes_events_matching_metrics_jsonl_across_a_resume() {
        use crate::rundir::{METRICS_JSONL, read_metrics};
        use crate::tensorboard::{
            EVENT_FILE_PREFIX, FILE_VERSION, What, event_files, event_of, read_events,
            read_scalars, tfrecord,
        };
        use prost::Message;

        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        let config_path = root.join("table1/bbrl_trpl.toml");
        let experiment = ExperimentConfig::load(&config_path).unwrap();
        let dir = std::env::temp_dir().join(format!("bbrl-tensorboard-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let request = |iterations: u64| TrainRequest {
            config_path: config_path.clone(),
            experiment: experiment.clone(),
            task: None,
            seed: 0,
            budget: BudgetLevel::Smoke,
            iterations: Some(iterations),
            out: Some(dir.clone()),
            results: dir.clone(),
            threads: 1,
            progress: false,
        };
        let check = |n: usize| {
            let records = read_metrics(&dir, None).unwrap();
            assert_eq!(records.len(), n);
            let files = event_files(&dir).unwrap();
            assert_eq!(files.len(), 1, "{files:?}");
            let first = read_events(&files[0]).unwrap();
            assert_eq!(first[0].what, Some(What::FileVersion(FILE_VERSION.into())));
            let scalars = read_scalars(&dir).unwrap();
            assert_eq!(scalars.len(), records.len());
            for (r, (step, values)) in records.iter().zip(&scalars) {
                assert_eq!(*step, r.values[INTERACTIONS_KEY] as i64);
                assert_eq!(values.len(), r.values.len());
                for (tag, v) in &r.values {
                    assert_eq!(values[tag], *v as f32, "{tag} at iteration {}", r.iteration);
                }
            }
            let mut steps: Vec<i64> = scalars.iter().map(|s| s.0).collect();
            steps.dedup();
            assert_eq!(steps.len(), n, "a step appears twice");
        };
        train(&request(1)).unwrap();
        check(1);
        // An interrupted second invocation: a metric record and an event file written
        // after the checkpoint of iteration 1 (here faked; the checkpoint stays at 1).
        std::fs::remove_file(dir.join(DONE_JSON)).unwrap();
        let mut extra = read_metrics(&dir, None).unwrap()[0].clone();
        extra.iteration = 2;
        let line = serde_json::to_string(&extra).unwrap();
        let mut jsonl = std::fs::read_to_string(dir.join(METRICS_JSONL)).unwrap();
        jsonl.push_str(&line);
        jsonl.push('\n');
        std::fs::write(dir.join(METRICS_JSONL), jsonl).unwrap();
        let stale = dir.join(format!("{EVENT_FILE_PREFIX}1.bbrl.0"));
        std::fs::write(&stale, tfrecord(&event_of(&extra, 1.0).encode_to_vec())).unwrap();
        train(&request(2)).unwrap();
        assert!(!stale.exists());
        check(2);
        let _ = std::fs::remove_dir_all(&dir);
    }
}
