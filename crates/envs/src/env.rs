//! The task-level traits: a step-based [`Env`] and its episodic side [`EpisodicTask`].
//!
//! One type per task family implements both. The batched interfaces of [`crate::api`]
//! (what the algorithms see) are built from these by [`crate::VecOf`] and the black-box
//! wrapper (`BlackBox`), so a new task (hopper jump, beer pong, table tennis, Meta-World)
//! only implements these two traits and adds registry entries.
//!
//! Seeds: an environment is built with a seed, and every [`Env::reset`] starts the next
//! episode of that seed's stream. An episode's randomness comes from its episode seed
//! only: the context from [`crate::rng::context_rng`], any further reset noise from
//! [`crate::rng::noise_rng`]. So `reset_with_seed(s)` equals
//! `reset_with_context(sample_context(s), s)`, which is how black-box episodes run.

use std::fmt::Debug;

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::episodic::BlackBoxConfig;
pub use crate::episodic::PdGains;
use crate::rng::{SeedStream, context_rng};
use crate::{EnvError, Metric, StepSpec};

/// What one control step of an [`Env`] returns besides the observation.
#[derive(Clone, Debug, PartialEq)]
pub struct Step<I> {
    /// The step's reward (finite, also for an unstable simulation).
    pub reward: f64,
    /// The episode ended inside the task's dynamics (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by the horizon.
    pub truncated: bool,
    /// The task's typed information about this step.
    pub info: I,
}

/// The typed per-step information of a task.
pub trait StepInfo: Clone + Debug + Send + Serialize {
    /// The task's success criterion, as evaluated at this step.
    fn success(&self) -> bool;
    /// The simulation became unstable during this step (the task's penalty applied).
    fn unstable(&self) -> bool;
    /// Appends the task's named metrics (box distance, jump height, ...) to `out`.
    /// Called every step with a reused buffer, so it should not allocate.
    fn write_metrics(&self, out: &mut Vec<Metric>);
}

/// A step-based task: observation → action every control step.
///
/// Observations and actions are flat `f64` slices of the lengths in [`Env::spec`].
pub trait Env: Send + Sized {
    /// The task's configuration (serde, documented defaults).
    type Config: Clone + Debug + Default + Serialize + DeserializeOwned + Send + Sync + 'static;
    /// The task's typed step information.
    type Info: StepInfo;

    /// Builds the task; `seed` starts the stream of episode seeds used by [`Env::reset`].
    fn new(config: &Self::Config, seed: u64) -> Result<Self, EnvError>;

    /// Dimensions, horizon and control period.
    fn spec(&self) -> &StepSpec;

    /// Length of a context vector (the part of the reset that the black-box policy sees).
    fn context_dim(&self) -> usize;

    /// The environment's stream of episode seeds.
    fn seed_stream(&mut self) -> &mut SeedStream;

    /// Draws a context from the task's reset distribution with `rng`, into `context`.
    fn sample_context(&self, rng: &mut crate::rng::TaskRng, context: &mut [f64]);

    /// Starts an episode with an explicit context; `episode_seed` seeds whatever reset
    /// noise the context leaves open. Writes the first observation.
    fn reset_with_context(
        &mut self,
        context: &[f64],
        episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError>;

    /// Applies one action for one control step and writes the next observation.
    /// Fails if no episode is running (before the first reset or after the episode ended).
    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<Self::Info>, EnvError>;

    /// The context of the running episode.
    fn context(&self) -> &[f64];

    /// Restarts the stream of episode seeds.
    fn seed(&mut self, seed: u64) {
        *self.seed_stream() = SeedStream::new(seed);
    }

    /// Starts the episode of an explicit episode seed (context drawn from it).
    fn reset_with_seed(&mut self, episode_seed: u64, obs: &mut [f64]) -> Result<(), EnvError> {
        let mut context = vec![0.0; self.context_dim()];
        self.sample_context(&mut context_rng(episode_seed), &mut context);
        self.reset_with_context(&context, episode_seed, obs)
    }

    /// Starts the next episode of the environment's seed stream.
    fn reset(&mut self, obs: &mut [f64]) -> Result<(), EnvError> {
        let seed = self.seed_stream().next_seed();
        self.reset_with_seed(seed, obs)
    }
}

/// The result of a task's check of a desired trajectory before simulating it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrajectoryCheck {
    /// Simulate it.
    Valid,
    /// Do not simulate; the episode's return is this penalty.
    Invalid {
        /// The return of the rejected episode (usually negative).
        penalty: f64,
    },
}

/// The episodic side of a task: what the black-box wrapper needs besides stepping.
///
/// The wrapper resets the task with the episode's context, reads the controlled joints'
/// state as the primitive's initial condition, builds the desired trajectory, lets the
/// task check it, and then tracks it with [`EpisodicTask::track`] each control step.
pub trait EpisodicTask: Env {
    /// The task's black-box settings from the paper (primitive, gains, grid) for a task
    /// configuration.
    fn default_black_box(config: &Self::Config) -> BlackBoxConfig;

    /// Number of controlled degrees of freedom (the trajectory's dimension).
    fn num_dof(&self) -> usize;

    /// Position and velocity of the controlled degrees of freedom now (after reset:
    /// the primitive's initial condition at t = 0).
    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]);

    /// Called after reset and before the trajectory is built, with the raw (unclipped)
    /// parameter vector; tasks with parameters beyond the trajectory (beer pong's
    /// release time) read them here.
    fn begin_episode(&mut self, raw_params: &[f64]) -> Result<(), EnvError> {
        let _ = raw_params;
        Ok(())
    }

    /// Checks a desired trajectory (`pos`, `vel` time-major `[T × dof]`) before it is
    /// simulated; `raw_params` is the unclipped parameter vector. Default: always valid.
    fn check_trajectory(&self, raw_params: &[f64], pos: &[f64], vel: &[f64]) -> TrajectoryCheck {
        let _ = (raw_params, pos, vel);
        TrajectoryCheck::Valid
    }

    /// The task's simulation, for recording an episode's physics ([`crate::sim::SimTrace`],
    /// used by the paired benches). Default `None`: the task cannot be traced.
    fn traced_sim(&mut self) -> Option<&mut crate::sim::Sim> {
        None
    }

    /// The tracking controller of the step-based form ([`crate::VecEnv::controller`]),
    /// for step-based policies that act through it (NDP). Default: joint PD with the
    /// black-box gains, as [`EpisodicTask::track`].
    fn step_controller(config: &Self::Config) -> crate::api::Controller {
        crate::api::Controller::JointPd {
            gains: Self::default_black_box(config).gains,
        }
    }

    /// The tracking controller: the action that follows the desired point. Default: PD,
    /// `P (q_d − q) + D (q̇_d − q̇)`, then clipped to [−1, 1] (the action bounds of every
    /// task so far).
    fn track(
        &self,
        gains: &PdGains,
        des_pos: &[f64],
        des_vel: &[f64],
        pos: &[f64],
        vel: &[f64],
        action: &mut [f64],
    ) {
        for i in 0..action.len() {
            let a = gains.p[i] * (des_pos[i] - pos[i]) + gains.d[i] * (des_vel[i] - vel[i]);
            action[i] = a.clamp(-1.0, 1.0);
        }
    }
}

/// Checks that a slice has the expected length.
pub(crate) fn check_len(what: &'static str, expected: usize, got: usize) -> Result<(), EnvError> {
    if expected == got {
        Ok(())
    } else {
        Err(EnvError::Shape {
            what,
            expected,
            got,
        })
    }
}

/// Checks that every entry of a slice is finite.
pub(crate) fn check_finite(what: &'static str, values: &[f64]) -> Result<(), EnvError> {
    match values.iter().position(|x| !x.is_finite()) {
        Some(index) => Err(EnvError::NonFinite { what, index }),
        None => Ok(()),
    }
}
