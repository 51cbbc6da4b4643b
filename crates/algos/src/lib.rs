#![doc = include_str!("../README.md")]
//!
//! ## Modules
//!
//! - [`ppo`]: step-based PPO (the baseline of every table).
//! - [`ndp`]: Neural Dynamic Policies, PPO over DMP segments integrated in the network
//!   (the NDP baseline of tables 1-3).
//! - [`bbrl_ppo`], [`bbrl_trpl`]: episodic (black-box) learners over movement-primitive
//!   parameters, sharing [`bbrl`]'s sampling and critic.
//! - [`policy`]: Gaussian policies (MLP mean, state-independent diagonal or Cholesky
//!   covariance) and the critic; [`nn`], [`optim`]: MLPs and Adam on burn tensors;
//!   [`shard`]: a minibatch's gradient computed over a fixed number of shards in parallel.
//! - [`trainer`]: the uniform entry point with metrics, checkpoints and resume;
//!   [`metrics`]: the per-iteration record and the sink trait; [`checkpoint`]: the file
//!   format.
//!
//! Determinism: every random draw comes from a generator keyed by (seed, iteration,
//! index, purpose); each network computation is single-threaded, and the shards of a
//! minibatch gradient ([`shard`]) are added in a fixed order; so a run is a function of
//! its configuration, task and seed, whatever the thread count.

pub mod bbrl;
pub mod bbrl_ppo;
pub mod bbrl_trpl;
pub mod checkpoint;
pub(crate) mod common;
pub mod config;
mod error;
pub mod metrics;
pub mod ndp;
pub mod nn;
pub mod normalize;
pub mod optim;
pub mod policy;
pub mod ppo;
pub(crate) mod rng;
pub mod shard;
pub(crate) mod tensor;
/// Small pure-Rust tasks and tensor helpers for this crate's own tests and benches
/// (feature `testing`); not part of the supported API.
#[cfg(any(test, feature = "testing"))]
#[doc(hidden)]
pub mod testing;
pub mod trainer;

pub use config::{BbrlPpoConfig, BbrlTrplConfig, EpisodicConfig, NdpConfig, PpoConfig};
pub use error::{AlgoError, Result};
pub use metrics::{EvalResult, IterationRecord, MetricsSink, NullSink, VecSink};
pub use trainer::{AlgoConfig, Task, Trainer, TrainerOptions};
pub use trpl_core::ProjectionKind;

// The task-side contract, so that a crate implementing its own task needs no direct
// dependency on `envs`.
pub use envs::{
    EnvError, EpisodeJob, EpisodeOutcome, EpisodicBatchEnv, Metric, StepOutcome, StepSpec, VecEnv,
};
