#![doc = include_str!("../README.md")]
pub mod claims;
pub mod config;
pub mod plot;
pub mod provenance;
pub mod report;
pub mod reproduce;
pub mod rundir;
pub mod setup;
pub mod stats;
pub mod sweep;
pub mod tensorboard;
pub mod train;

use std::path::PathBuf;

/// Written into a run directory when the run failed: the error, one line per cause.
pub const FAILED_TXT: &str = "failed.txt";

/// Everything that can go wrong in the runner.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BenchError {
    /// Reading or writing a file failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// A config file is malformed or inconsistent.
    #[error("config {}: {message}", path.display())]
    Config {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file in a run directory cannot be parsed.
    #[error("corrupt {}: {message}", path.display())]
    Corrupt {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A run directory's metrics stop before the iteration of its checkpoint: resuming
    /// would leave a gap in the curve.
    #[error(
        "{}: the records stop after iteration {found} ({detail}), but the checkpoint is \
         at iteration {checkpoint}; resuming would leave a gap in the curve, so remove the \
         run directory to run it anew",
        path.display()
    )]
    MetricsBehindCheckpoint {
        /// The metrics file.
        path: PathBuf,
        /// The last iteration with a complete record (0: none).
        found: u64,
        /// The checkpoint's iteration.
        checkpoint: u64,
        /// Where the records stop (a line cut short, the end of the file, no file).
        detail: String,
    },
    /// Drawing a plot failed.
    #[error("plot {}: {message}", path.display())]
    Plot {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The experiment cannot run (unsupported method, unregistered task, ...).
    #[error("{0}")]
    Unsupported(String),
    /// A run directory holds a checkpoint trained with another resolved configuration
    /// (algorithm or task setup) than the experiment file now gives; resuming it would mix
    /// two configurations.
    #[error(
        "{} was started with another configuration ({}: {}); use another results \
         folder or remove the run directory",
        dir.display(),
        rows.join(", "),
        detail
    )]
    ResumeMismatch {
        /// The run directory.
        dir: PathBuf,
        /// The settings that differ, as dotted paths into the resolved configuration
        /// (`algorithm.bbrl_trpl.epsilon_mean`, `task.black_box.mp.weight_scale`).
        rows: Vec<String>,
        /// Stored and new values of the first differing row.
        detail: String,
    },
    /// A run directory holds another finished run than the one planned for it (another
    /// budget or iteration count, typically): its results are not the planned run's.
    #[error(
        "{} holds another finished run than the one planned: {}; use another results \
         folder or remove the run directory",
        dir.display(),
        differences.join(", ")
    )]
    RunMismatch {
        /// The run directory.
        dir: PathBuf,
        /// What differs, field by field, as `<field> <stored> (planned: <planned>)`.
        differences: Vec<String>,
    },
    /// The environment layer failed.
    #[error(transparent)]
    Env(#[from] envs::EnvError),
    /// A `--methods` or `--tasks` entry names nothing in the table.
    #[error("no {kind} `{value}` in this table; choices: {}", choices.join(", "))]
    UnknownFilter {
        /// `method` or `task`.
        kind: &'static str,
        /// The entry as given.
        value: String,
        /// What the table has.
        choices: Vec<String>,
    },
    /// A SLURM program the sweep needs is not installed (not on `PATH`).
    #[error(
        "`{program}` not found on PATH: `bbrl sweep` submits to SLURM and needs its client \
         tools (Debian: `apt-get install slurm-client`); local runs use `bbrl reproduce`"
    )]
    SlurmMissing {
        /// The program looked for.
        program: String,
    },
    /// A sweep option has a value SLURM would refuse or misread.
    #[error("--{option} `{value}`: {reason}")]
    SlurmOption {
        /// The option (`time`, `mem`, ...).
        option: &'static str,
        /// The value given.
        value: String,
        /// What is wrong.
        reason: String,
    },
    /// A SLURM command ran but did not do what was asked.
    #[error("`{command}` failed ({status}): {stderr}")]
    SlurmFailed {
        /// The command line.
        command: String,
        /// Its exit status.
        status: String,
        /// What it printed on stderr (or why its output was unusable).
        stderr: String,
    },
    /// The sweep plan has no run at the given array index.
    #[error("{}: no run at array index {index} (the plan has {runs})", plan.display())]
    PlanIndex {
        /// The plan file.
        plan: PathBuf,
        /// The index asked for.
        index: usize,
        /// Runs in the plan.
        runs: usize,
    },
    /// Training failed (boxed: the algorithm error is large).
    #[error(transparent)]
    Algo(Box<algos::AlgoError>),
}

/// The messages of an error and its causes, outermost first, each told once.
///
/// Many error types print their cause inside their own message (`path: cause`) and
/// also return it as their source; a cause whose text the messages before it already
/// contain is left out, so a printed chain never repeats it.
pub fn error_messages<'a>(
    chain: impl IntoIterator<Item = &'a (dyn std::error::Error + 'static)>,
) -> Vec<String> {
    let mut parts: Vec<String> = Vec::new();
    for e in chain {
        let text = e.to_string();
        if text.is_empty() || parts.iter().any(|p| p.contains(&text)) {
            continue;
        }
        parts.push(text);
    }
    parts
}

/// The causes of `err`, outermost first (`err` itself included).
pub fn error_chain<'a>(
    err: &'a (dyn std::error::Error + 'static),
) -> impl Iterator<Item = &'a (dyn std::error::Error + 'static)> {
    std::iter::successors(Some(err), |e| e.source())
}

/// Whether the task of an appendix table has a success criterion: box pushing,
/// Meta-World, beer pong and table tennis do; the reacher and hopper jump do not (their
/// measure is the return, and hopper jump's height and landing metrics), so their reports
/// draw no success curves and pool no success over variants.
pub fn table_has_success(table: u8) -> bool {
    !matches!(table, 1 | 4)
}

/// The task family of an appendix table, as used in report titles.
pub fn table_title(table: u8) -> &'static str {
    match table {
        1 => "5-link reacher",
        2 => "box pushing",
        3 => "Meta-World ML1",
        4 => "hopper jump",
        5 => "beer pong",
        6 => "table tennis",
        _ => "unknown table",
    }
}
