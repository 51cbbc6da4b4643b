//! `bbrl`: train, evaluate and inspect BBRL experiments, and reproduce the paper's tables.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

use bench::config::{BudgetLevel, ExperimentConfig, Method};
use bench::reproduce::{ReproduceOptions, reproduce};
use bench::sweep::{SlurmOptions, SweepOptions, SweepOutcome};

#[derive(Parser)]
#[command(
    name = "bbrl",
    version,
    about = "Deep black-box RL with movement primitives: experiments"
)]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Train one run of an experiment file (resumes from its checkpoint if present).
    Train {
        /// Experiment file, e.g. configs/table2/bbrl_trpl.toml.
        #[arg(long, required_unless_present = "plan", conflicts_with = "plan")]
        config: Option<PathBuf>,
        /// A sweep's plan file: train its entry `--plan-index` (config, task, seed, budget
        /// and results folder all come from the plan). Used by the sweep's array tasks.
        #[arg(long, requires = "plan_index")]
        plan: Option<PathBuf>,
        /// Entry of `--plan` to train (the SLURM array index).
        #[arg(long, requires = "plan")]
        plan_index: Option<usize>,
        /// Seed of the run.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Task variant label or registered task name (default: the file's first variant).
        #[arg(long)]
        task: Option<String>,
        /// Budget level.
        #[arg(long, value_enum, default_value_t = BudgetLevel::Short)]
        budget: BudgetLevel,
        /// Iterations to run instead of the budget's.
        #[arg(long)]
        iterations: Option<u64>,
        /// Run directory (default: `<results>/tableN/runs/<budget>/<task>/<method>/seed_<k>`).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Results folder for the default run directory.
        #[arg(long, default_value = "results")]
        results: PathBuf,
        /// Worker threads (0 = all cores).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Evaluate the mean policy of a run's checkpoint.
    Eval {
        /// A run directory (or its checkpoint folder).
        #[arg(long)]
        checkpoint: PathBuf,
        /// Episodes (contexts) to evaluate.
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Seed of the evaluation contexts.
        #[arg(long, default_value_t = 1_000_000)]
        seed: u64,
    },
    /// List the registered tasks with their dimensions.
    Tasks,
    /// Roll out one episode of a task and print it as JSON.
    Rollout {
        /// Registered task name.
        #[arg(long)]
        task: String,
        /// Seed of the reset.
        #[arg(long, default_value_t = 0)]
        seed: u64,
        /// Black-box tasks: JSON array of parameters (default zeros).
        #[arg(long)]
        params: Option<String>,
        /// Step-based tasks: JSON array of action arrays (default zeros for the whole episode).
        #[arg(long)]
        actions: Option<String>,
    },
    /// Run every task variant × method × seed of a table, then write its report.
    Reproduce {
        #[command(flatten)]
        select: Selection,
        /// Runs at once (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Run a table's runs as one SLURM job array (one array task per run), then write
    /// the same report as `reproduce`.
    Sweep {
        #[command(flatten)]
        select: Selection,
        /// SLURM partition (default: the cluster's default partition).
        #[arg(long)]
        partition: Option<String>,
        /// Wall-time limit per array task, HH:MM:SS or D-HH:MM:SS.
        #[arg(long, default_value = "24:00:00")]
        time: String,
        /// CPUs per array task; the run uses as many worker threads.
        #[arg(long, default_value_t = 2)]
        cpus_per_task: u32,
        /// Memory per array task (SLURM units: 4G, 512M, ...).
        #[arg(long, default_value = "4G")]
        mem: String,
        /// Array tasks running at once (`%N` of `--array`; default: no limit).
        #[arg(long)]
        throttle: Option<u32>,
        /// Print the batch script (and write it with the plan), submit nothing.
        #[arg(long)]
        dry_run: bool,
        /// Wait for the whole array (`sbatch --wait`), then write the report and fail if
        /// any run did not finish.
        #[arg(long)]
        wait: bool,
    },
    /// Rewrite a table's report from the run directories on disk.
    Report {
        #[command(flatten)]
        select: Selection,
    },
}

/// Which runs of a table: the same for `reproduce`, `sweep` and `report`.
#[derive(clap::Args)]
struct Selection {
    /// `table1` … `table6` (or the number).
    table: String,
    /// Budget level.
    #[arg(long, value_enum, default_value_t = BudgetLevel::Smoke)]
    budget: BudgetLevel,
    /// Seeds per cell.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
    /// Only these methods, comma-separated slugs (ppo, ndp, bbrl_ppo, bbrl_trpl).
    #[arg(long, value_delimiter = ',')]
    methods: Vec<String>,
    /// Only these task variants, comma-separated labels or task names.
    #[arg(long, value_delimiter = ',')]
    tasks: Vec<String>,
    /// Folder with the experiment files.
    #[arg(long, default_value = "configs")]
    configs: PathBuf,
    /// Results folder.
    #[arg(long, default_value = "results")]
    results: PathBuf,
}

impl Selection {
    fn options(self, jobs: usize) -> Result<ReproduceOptions> {
        let methods = self
            .methods
            .iter()
            .map(|m| {
                Method::from_slug(m).with_context(|| {
                    format!("unknown method `{m}`; use ppo, ndp, bbrl_ppo or bbrl_trpl")
                })
            })
            .collect::<Result<_>>()?;
        Ok(ReproduceOptions {
            table: parse_table(&self.table)?,
            budget: self.budget,
            seeds: self.seeds,
            jobs,
            configs: self.configs,
            results: self.results,
            methods,
            tasks: self.tasks,
        })
    }
}

fn parse_table(s: &str) -> Result<u8> {
    let n: u8 = s
        .trim_start_matches("table")
        .parse()
        .with_context(|| format!("`{s}` is not a table; use table1 … table6"))?;
    if !(1..=6).contains(&n) {
        bail!("the appendix has tables 1 to 6, not {n}");
    }
    Ok(n)
}

fn report_path(opts: &ReproduceOptions) -> PathBuf {
    opts.results
        .join(format!("table{}", opts.table))
        .join("report.md")
}

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {}", bench::error_messages(err.chain()).join(": "));
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Cmd::Train {
            config,
            plan,
            plan_index,
            mut seed,
            mut task,
            mut budget,
            iterations,
            out,
            mut results,
            threads,
            quiet,
        } => {
            let config = match (config, plan, plan_index) {
                (Some(config), _, _) => config,
                (None, Some(plan_path), Some(index)) => {
                    let sweep_plan = bench::sweep::SweepPlan::load(&plan_path)?;
                    let entry = sweep_plan.run(&plan_path, index)?;
                    tracing::info!(
                        "array index {index}: {} {} seed {} → {}",
                        entry.spec.task,
                        entry.spec.method.slug(),
                        entry.spec.seed,
                        entry.dir.display()
                    );
                    seed = entry.spec.seed;
                    task = Some(entry.spec.label.clone());
                    budget = entry.spec.budget;
                    results = sweep_plan.results.clone();
                    entry.config.clone()
                }
                _ => bail!("`train` needs --config, or --plan with --plan-index"),
            };
            let experiment = ExperimentConfig::load(&config)?;
            let request = bench::train::TrainRequest {
                config_path: config,
                experiment,
                task,
                seed,
                budget,
                iterations,
                out,
                results,
                threads,
                progress: !quiet,
            };
            let summary = bench::train::train(&request)?;
            println!("{}", serde_json::to_string_pretty(&summary)?);
        }
        Cmd::Eval {
            checkpoint,
            episodes,
            seed,
        } => {
            let eval = bench::train::evaluate_run(&checkpoint, episodes, seed)?;
            println!("{}", serde_json::to_string_pretty(&eval)?);
        }
        Cmd::Tasks => {
            println!(
                "{:<40} {:<10} {:>4} {:>4} {:>4} {:>6} {:>6} {:>7}",
                "task", "kind", "obs", "act", "ctx", "params", "steps", "dt [s]"
            );
            for name in envs::task_names() {
                let i = envs::task_info(name)?;
                let kind = serde_json::to_value(i.kind)?;
                println!(
                    "{:<40} {:<10} {:>4} {:>4} {:>4} {:>6} {:>6} {:>7}",
                    i.name,
                    kind.as_str().unwrap_or(""),
                    i.obs_dim,
                    i.act_dim,
                    i.context_dim,
                    i.num_params,
                    i.max_steps,
                    i.dt
                );
            }
        }
        Cmd::Rollout {
            task,
            seed,
            params,
            actions,
        } => {
            let json = bench::train::rollout(&task, seed, params.as_deref(), actions.as_deref())?;
            println!("{json}");
        }
        Cmd::Reproduce { select, jobs } => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let opts = select.options(jobs.unwrap_or(cores))?;
            let exe = std::env::current_exe().context("locating the bbrl binary")?;
            let (text, failed) = reproduce(&opts, &exe)?;
            println!("{text}");
            eprintln!("report: {}", report_path(&opts).display());
            if failed > 0 {
                eprintln!("error: {failed} run(s) failed; see the report's \"Runs not finished\"");
                return Ok(ExitCode::FAILURE);
            }
        }
        Cmd::Sweep {
            select,
            partition,
            time,
            cpus_per_task,
            mem,
            throttle,
            dry_run,
            wait,
        } => {
            let opts = SweepOptions {
                reproduce: select.options(1)?,
                slurm: SlurmOptions {
                    partition,
                    time,
                    cpus_per_task,
                    mem,
                    throttle,
                },
                dry_run,
                wait,
            };
            let exe = std::env::current_exe().context("locating the bbrl binary")?;
            match bench::sweep::sweep(&opts, &exe)? {
                SweepOutcome::DryRun { script } => {
                    print!("{script}");
                    eprintln!("dry run: nothing submitted");
                }
                SweepOutcome::Submitted { job_id } => {
                    println!("{job_id}");
                    eprintln!(
                        "submitted job array {job_id}; when it has ended, `bbrl report` \
                         (same options) writes the report"
                    );
                }
                SweepOutcome::Finished {
                    job_id,
                    report,
                    unfinished,
                } => {
                    println!("{report}");
                    eprintln!(
                        "job array {job_id} ended; report: {}",
                        report_path(&opts.reproduce).display()
                    );
                    if !unfinished.is_empty() {
                        eprintln!("error: {} run(s) did not finish:", unfinished.len());
                        for u in &unfinished {
                            eprintln!("  {u}");
                        }
                        return Ok(ExitCode::FAILURE);
                    }
                }
            }
        }
        Cmd::Report { select } => {
            let opts = select.options(1)?;
            let (runs, _) = bench::reproduce::plan(&opts)?;
            println!("{}", bench::reproduce::report_table(&opts, &runs)?);
        }
    }
    Ok(ExitCode::SUCCESS)
}
