//! `bbrl`: train, evaluate and inspect BBRL experiments, and reproduce the paper's tables.

use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};

use bench::config::{BudgetLevel, ExperimentConfig};
use bench::reproduce::{ReproduceOptions, reproduce};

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
        #[arg(long)]
        config: PathBuf,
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
        /// Run directory (default: <results>/tableN/runs/<task>/<method>/seed_<k>).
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
        /// `table1` … `table6` (or the number).
        table: String,
        /// Budget level.
        #[arg(long, value_enum, default_value_t = BudgetLevel::Smoke)]
        budget: BudgetLevel,
        /// Seeds per cell.
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Runs at once (default: one per core).
        #[arg(long)]
        jobs: Option<usize>,
        /// Folder with the experiment files.
        #[arg(long, default_value = "configs")]
        configs: PathBuf,
        /// Results folder.
        #[arg(long, default_value = "results")]
        results: PathBuf,
    },
    /// Rewrite a table's report from the run directories on disk.
    Report {
        /// `table1` … `table6`.
        table: String,
        /// Budget level of the runs.
        #[arg(long, value_enum, default_value_t = BudgetLevel::Smoke)]
        budget: BudgetLevel,
        /// Seeds per cell.
        #[arg(long, default_value_t = 1)]
        seeds: u64,
        /// Folder with the experiment files.
        #[arg(long, default_value = "configs")]
        configs: PathBuf,
        /// Results folder.
        #[arg(long, default_value = "results")]
        results: PathBuf,
    },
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

fn main() -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .with_writer(std::io::stderr)
        .init();
    match run(Cli::parse()) {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Cmd::Train {
            config,
            seed,
            task,
            budget,
            iterations,
            out,
            results,
            threads,
            quiet,
        } => {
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
        Cmd::Reproduce {
            table,
            budget,
            seeds,
            jobs,
            configs,
            results,
        } => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let opts = ReproduceOptions {
                table: parse_table(&table)?,
                budget,
                seeds,
                jobs: jobs.unwrap_or(cores),
                configs,
                results,
            };
            let exe = std::env::current_exe().context("locating the bbrl binary")?;
            let (text, failed) = reproduce(&opts, &exe)?;
            println!("{text}");
            eprintln!(
                "report: {}",
                opts.results
                    .join(format!("table{}", opts.table))
                    .join("report.md")
                    .display()
            );
            if failed > 0 {
                eprintln!("error: {failed} run(s) failed; see the report's \"Runs not finished\"");
                return Ok(ExitCode::FAILURE);
            }
        }
        Cmd::Report {
            table,
            budget,
            seeds,
            configs,
            results,
        } => {
            let opts = ReproduceOptions {
                table: parse_table(&table)?,
                budget,
                seeds,
                jobs: 1,
                configs,
                results,
            };
            let (runs, _) = bench::reproduce::plan(&opts)?;
            println!("{}", bench::reproduce::report_table(&opts, &runs)?);
        }
    }
    Ok(ExitCode::SUCCESS)
}
