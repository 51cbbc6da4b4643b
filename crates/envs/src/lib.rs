//! The BBRL MuJoCo tasks, their rewards, the black-box episodic wrapper and a parallel
//! rollout executor.

pub mod api;
mod error;

pub use api::{EpisodeJob, EpisodeOutcome, EpisodicBatchEnv, Metric, StepOutcome, StepSpec, VecEnv};
pub use error::EnvError;
