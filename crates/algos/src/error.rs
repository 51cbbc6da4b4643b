//! The one error type of the crate.

use std::path::PathBuf;

use envs::EnvError;

/// Everything that can go wrong while building, training, checkpointing or evaluating.
#[derive(Debug, thiserror::Error)]
pub enum AlgoError {
    /// The environment refused a call.
    #[error("environment: {0}")]
    Env(#[from] EnvError),
    /// The trust-region projection rejected its input.
    #[error("trust-region projection in iteration {iteration}: {source}")]
    Projection {
        /// Iteration (1-based) whose update failed.
        iteration: u64,
        /// What the projection reported.
        #[source]
        source: trpl_core::TrplError,
    },
    /// A configuration value is out of its domain.
    #[error("invalid configuration: `{field}` {reason}")]
    InvalidConfig {
        /// Name of the offending field (as in the TOML file).
        field: &'static str,
        /// Why the value is rejected.
        reason: String,
    },
    /// The environment and the configuration or network disagree about a size.
    #[error("dimension mismatch for {what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which size disagrees.
        what: &'static str,
        /// Size the algorithm expects.
        expected: usize,
        /// Size it got.
        got: usize,
    },
    /// The algorithm needs the other kind of environment (step-based vs black-box).
    #[error("{algorithm} needs a {needed} environment")]
    WrongTaskKind {
        /// Algorithm name.
        algorithm: &'static str,
        /// The kind of environment it needs.
        needed: &'static str,
    },
    /// A loss, a parameter or an episode statistic became NaN or infinite; the run stops
    /// (after writing the last good checkpoint when checkpoints are enabled).
    #[error("non-finite {quantity} in iteration {iteration}")]
    NonFinite {
        /// Iteration (1-based) in which the value appeared.
        iteration: u64,
        /// Name of the quantity, e.g. `losses/policy` or `policy.mean.0.weight`.
        quantity: String,
    },
    /// An update was handed a batch sampled for another iteration.
    #[error("batch sampled for iteration {got}, but the learner is at iteration {expected}")]
    StaleBatch {
        /// Iteration the learner would run next.
        expected: u64,
        /// Iteration of the batch.
        got: u64,
    },
    /// Reading or writing a checkpoint failed at the operating-system level.
    #[error("checkpoint {path}: {source}")]
    CheckpointIo {
        /// File concerned.
        path: PathBuf,
        /// The underlying error.
        #[source]
        source: std::io::Error,
    },
    /// A checkpoint file is damaged (bad magic, truncated, checksum mismatch, bad layout).
    #[error("checkpoint {path} is corrupt: {reason}")]
    CheckpointCorrupt {
        /// File concerned.
        path: PathBuf,
        /// What is wrong with it.
        reason: String,
    },
    /// A checkpoint was written by an incompatible version of the format.
    #[error("checkpoint {path} has format version {found}; this build reads version {supported}")]
    CheckpointVersion {
        /// File concerned.
        path: PathBuf,
        /// Version in the file.
        found: u32,
        /// Version this build reads.
        supported: u32,
    },
    /// A checkpoint belongs to a different run (algorithm, configuration, task or seed).
    #[error(
        "checkpoint {path} does not belong to this run: {field} is {found}, expected {expected}"
    )]
    CheckpointMismatch {
        /// File concerned.
        path: PathBuf,
        /// What differs.
        field: String,
        /// Value this run has.
        expected: String,
        /// Value in the checkpoint.
        found: String,
    },
    /// Resuming was requested but the directory holds no checkpoint.
    #[error("no checkpoint in {dir}")]
    NoCheckpoint {
        /// Directory searched.
        dir: PathBuf,
    },
    /// The metrics sink failed to store a record.
    #[error("metrics sink failed at iteration {iteration}: {source}")]
    Sink {
        /// Iteration whose record was refused.
        iteration: u64,
        /// The sink's own error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
}

/// Shorthand for results of this crate.
pub type Result<T> = std::result::Result<T, AlgoError>;
