#![doc = include_str!("../README.md")]
//!
//! ## Layout
//!
//! Layers, bottom up:
//! - [`assets`]: finds the task models (`BBRL_ASSETS_DIR`), loads them with MuJoCo once per
//!   process, fingerprints their files;
//! - [`sim`]: one `MjData` with frame-skipped control steps and instability detection;
//! - [`env`]: the step-based [`Env`] trait and its episodic side [`EpisodicTask`], which
//!   every task family implements ([`tasks`]); rewards are pure functions of typed
//!   snapshots in each family's module;
//! - [`VecOf`] (batched step-based, for PPO) and the black-box wrapper, which turn any
//!   task into the interfaces of [`api`] that the algorithms train on;
//! - [`executor`]: parallel step-based episodes driven by a policy closure;
//! - [`registry`]: stable task names; [`rollout_json`]: one episode of any task as JSON.

pub mod api;
pub mod assets;
pub mod blackbox;
mod env;
mod episodic;
mod error;
pub mod executor;
pub mod math;
pub mod registry;
pub mod rng;
pub mod rollout;
pub mod sim;
pub mod tasks;
mod vec_env;

pub use api::Controller;
pub use api::{
    EpisodeJob, EpisodeOutcome, EpisodicBatchEnv, Metric, StepOutcome, StepSpec, TracedEpisode,
    VecEnv,
};
pub use blackbox::{
    BlackBox, BlackBoxConfig, DesiredVelocity, EpisodeRecord, StepRecord, TimeGrid,
};
pub use env::{Env, EpisodicTask, Step, StepInfo, TrajectoryCheck};
pub use episodic::PdGains;
pub use error::EnvError;
pub use executor::{StepEpisodeJob, StepEpisodeOutcome, run_step_episodes};
pub use registry::{
    TaskConfig, TaskInfo, TaskKind, default_black_box, default_config, make_episodic,
    make_episodic_with, make_vec_env, make_vec_env_with, model_file, model_files_sha256, task_info,
    task_names, task_names_of,
};
pub use rollout::{RolloutRequest, rollout_json};
pub use vec_env::VecOf;
