//! The interfaces the learning algorithms see.
//!
//! These traits are the contract between `envs` and `algos`: `algos` trains on any
//! [`VecEnv`] (step-based, PPO) or [`EpisodicBatchEnv`] (black-box, BBRL), so its own
//! tests can use small pure-Rust problems, and every MuJoCo task of this crate plugs in
//! through the registry. All buffers are flat `f64` slices, row-major.

use serde::{Deserialize, Serialize};

use crate::{EnvError, PdGains};

/// The fixed dimensions of a step-based task.
#[derive(Clone, Debug, PartialEq)]
pub struct StepSpec {
    /// Stable registry name, e.g. `box_pushing_dense`.
    pub name: String,
    /// Length of an observation vector.
    pub obs_dim: usize,
    /// Length of an action vector.
    pub act_dim: usize,
    /// Control steps until truncation.
    pub max_steps: usize,
    /// Seconds per control step.
    pub dt: f64,
}

/// A task's metric at one step or at the end of an episode, e.g. `("box_dist", 0.12)`.
pub type Metric = (&'static str, f64);

/// What one control step returns besides the observation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepOutcome {
    /// The step's reward.
    pub reward: f64,
    /// The episode ended inside the task's dynamics (no bootstrapping).
    pub terminated: bool,
    /// The episode was cut by the horizon (bootstrap from the final observation).
    pub truncated: bool,
    /// The task's success criterion, as evaluated at this step.
    pub success: bool,
    /// The simulation became unstable at this step (the task's penalty was applied).
    pub unstable: bool,
    /// Named task metrics at this step (box distance, jump height, ...).
    pub metrics: Vec<Metric>,
}

/// A batch of independent copies of one step-based task, stepped together.
///
/// Copy `i` of the batch owns its own random stream, derived from the seed given to
/// [`VecEnv::reset_all`] and `i` only, so results never depend on the number of threads.
/// A copy whose episode ended is reset automatically inside [`VecEnv::step_all`]; its
/// observation slot then holds the first observation of the new episode and
/// `final_obs` receives the last observation of the finished one.
pub trait VecEnv: Send {
    /// Dimensions of one copy.
    fn spec(&self) -> &StepSpec;
    /// Number of copies.
    fn num_envs(&self) -> usize;
    /// Resets every copy; `obs` is `[num_envs * obs_dim]`.
    fn reset_all(&mut self, seed: u64, obs: &mut [f64]) -> Result<(), EnvError>;
    /// Applies `actions` (`[num_envs * act_dim]`), writes the next observations into `obs`
    /// and the outcomes into `out` (`[num_envs]`). For a copy whose episode ended,
    /// `final_obs[i * obs_dim..]` holds its last observation (untouched otherwise).
    fn step_all(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        final_obs: &mut [f64],
        out: &mut [StepOutcome],
    ) -> Result<(), EnvError>;

    /// The task's tracking controller, which turns a desired state of the controlled
    /// degrees of freedom into an action (what step-based movement-primitive policies
    /// such as NDP act through). Default: none.
    fn controller(&self) -> Option<Controller> {
        None
    }

    /// Position and velocity of every copy's controlled degrees of freedom now, each
    /// `[num_envs * dof]` with `dof` = [`Controller::num_dof`] (after an automatic reset:
    /// the state at the start of the new episode). Default: unsupported, a
    /// [`EnvError::WrongTaskKind`].
    fn controlled_state(&self, pos: &mut [f64], vel: &mut [f64]) -> Result<(), EnvError> {
        let _ = (pos, vel);
        Err(EnvError::WrongTaskKind {
            name: self.spec().name.clone(),
            requested: "a task with a tracking controller",
            actual: "a step-based task without one",
        })
    }
}

/// A task's tracking controller: desired state of the controlled degrees of freedom →
/// action.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Controller {
    /// Joint-space PD, `a = clip(P (q_d − q) + D (q̇_d − q̇), −1, 1)`, the controller of
    /// [`crate::EpisodicTask::track`] with the task's black-box gains.
    JointPd {
        /// Gains, one per controlled joint.
        gains: PdGains,
    },
    /// End-effector position deltas, `a = clip(gain (x_d − x), −1, 1)` per Cartesian
    /// axis (velocities unused), for tasks whose actions move the end effector. The last
    /// `pass_through` entries are commands rather than positions (Meta-World's gripper):
    /// their action is the desired value itself, `a = clip(x_d, −1, 1)`, as on the
    /// task's black-box side.
    EndEffectorDelta {
        /// Number of controlled coordinates, pass-through entries included.
        dof: usize,
        /// Action units per unit of position error.
        gain: f64,
        /// How many of the last entries pass their desired value through.
        #[serde(default)]
        pass_through: usize,
    },
}

impl Controller {
    /// Number of controlled degrees of freedom (the desired state's dimension).
    pub fn num_dof(&self) -> usize {
        match self {
            Controller::JointPd { gains } => gains.p.len(),
            Controller::EndEffectorDelta { dof, .. } => *dof,
        }
    }

    /// Whether entry `i` passes its desired value through (no feedback on the state).
    pub fn passes_through(&self, i: usize) -> bool {
        match self {
            Controller::JointPd { .. } => false,
            Controller::EndEffectorDelta {
                dof, pass_through, ..
            } => i + pass_through >= *dof,
        }
    }

    /// Proportional and derivative gain of degree of freedom `i`, before the clip
    /// (1 and 0 for a pass-through entry).
    pub fn gains_of(&self, i: usize) -> (f64, f64) {
        match self {
            Controller::JointPd { gains } => (gains.p[i], gains.d[i]),
            Controller::EndEffectorDelta { .. } if self.passes_through(i) => (1.0, 0.0),
            Controller::EndEffectorDelta { gain, .. } => (*gain, 0.0),
        }
    }

    /// Weight of the measured state in entry `i`'s error: 1 for tracked entries, 0 for
    /// pass-through ones, so that every entry's action is
    /// `P (x_d − f x) + D (ẋ_d − f ẋ)` with `(P, D) = gains_of(i)`, `f = feedback_of(i)`.
    pub fn feedback_of(&self, i: usize) -> f64 {
        if self.passes_through(i) { 0.0 } else { 1.0 }
    }

    /// The action for one copy: every argument has length [`Self::num_dof`] (the action
    /// too; a task with further action entries fills them itself).
    pub fn apply(
        &self,
        des_pos: &[f64],
        des_vel: &[f64],
        pos: &[f64],
        vel: &[f64],
        action: &mut [f64],
    ) {
        for i in 0..self.num_dof() {
            let (p, d) = self.gains_of(i);
            let f = self.feedback_of(i);
            let a = p * (des_pos[i] - f * pos[i]) + d * (des_vel[i] - f * vel[i]);
            action[i] = a.clamp(-1.0, 1.0);
        }
    }
}

/// One black-box episode to run: a context and the movement-primitive parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct EpisodeJob {
    /// Seed of the episode's own random stream (reset noise that the context leaves open).
    pub seed: u64,
    /// The task context, as returned by [`EpisodicBatchEnv::sample_contexts`].
    pub context: Vec<f64>,
    /// Raw (unclipped) movement-primitive parameters, `[num_params]`.
    pub params: Vec<f64>,
}

impl EpisodeJob {
    /// One job per seed, in seed order: the context `env` samples for the seed
    /// ([`EpisodicBatchEnv::sample_contexts`]) and `env.num_params()` parameters from
    /// `draw`, called as `draw(k)` for parameter `k`, all of one job's parameters before
    /// the next job's. A `draw` that samples a random stream therefore gives job `j`
    /// the stream's values `j · num_params .. (j + 1) · num_params`.
    ///
    /// ```no_run
    /// # fn main() -> Result<(), envs::EnvError> {
    /// use envs::rng::{TaskRng, uniform};
    /// use rand::SeedableRng;
    ///
    /// let env = envs::make_episodic("reacher5d_dense_bb", 0)?;
    /// let mut rng = TaskRng::seed_from_u64(5);
    /// let jobs = envs::EpisodeJob::batch(&*env, &[11, 12, 13], |_| uniform(&mut rng, -0.3, 0.3))?;
    /// let outcomes = env.run_episodes(&jobs)?;
    /// # Ok(())
    /// # }
    /// ```
    pub fn batch<E: EpisodicBatchEnv + ?Sized>(
        env: &E,
        seeds: &[u64],
        mut draw: impl FnMut(usize) -> f64,
    ) -> Result<Vec<EpisodeJob>, EnvError> {
        let contexts = env.sample_contexts(seeds)?;
        if contexts.len() != seeds.len() {
            return Err(EnvError::Shape {
                what: "contexts per seed",
                expected: seeds.len(),
                got: contexts.len(),
            });
        }
        let num_params = env.num_params();
        Ok(seeds
            .iter()
            .zip(contexts)
            .map(|(&seed, context)| EpisodeJob {
                seed,
                context,
                params: (0..num_params).map(&mut draw).collect(),
            })
            .collect())
    }
}

/// The aggregated result of one black-box episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EpisodeOutcome {
    /// Sum of the step rewards (or the invalid-trajectory penalty).
    pub ret: f64,
    /// The task's success criterion at the end of the episode.
    pub success: bool,
    /// Control steps simulated (0 for a rejected trajectory); counts interactions.
    pub steps: usize,
    /// The trajectory was rejected before simulating it.
    pub invalid: bool,
    /// Some step was unstable.
    pub unstable: bool,
    /// Named task metrics at the end of the episode.
    pub metrics: Vec<Metric>,
}

/// One episode of [`EpisodicBatchEnv::run_episodes_traced`].
#[derive(Clone, Debug)]
pub struct TracedEpisode {
    /// What `run_episodes` returns for the job.
    pub outcome: EpisodeOutcome,
    /// The physics it ran (`None`: rejected before simulating).
    pub trace: Option<crate::sim::SimTrace>,
}

/// A black-box (episodic) task: context in, parameters in, one aggregated outcome out.
///
/// Implementations run a batch of episodes in parallel; the outcomes come back in job
/// order and depend only on the jobs, never on the number of threads.
pub trait EpisodicBatchEnv: Send + Sync {
    /// Stable registry name, e.g. `box_pushing_dense_bb`.
    fn name(&self) -> &str;
    /// Length of a context vector.
    fn context_dim(&self) -> usize;
    /// Length of a parameter vector.
    fn num_params(&self) -> usize;
    /// Control steps of a full episode (for counting interactions).
    fn episode_steps(&self) -> usize;
    /// One context per seed from the task's reset distribution, deterministic in the seed.
    fn sample_contexts(&self, seeds: &[u64]) -> Result<Vec<Vec<f64>>, EnvError>;
    /// Runs one episode per job.
    fn run_episodes(&self, jobs: &[EpisodeJob]) -> Result<Vec<EpisodeOutcome>, EnvError>;

    /// Runs the jobs as [`EpisodicBatchEnv::run_episodes`] does (the same outcomes) and
    /// records each simulated episode's physics ([`crate::sim::SimTrace`]; `None` for a
    /// rejected trajectory), for benches that replay it with bare `mj_step`. Slower than
    /// `run_episodes`. Default: an error (the implementation cannot trace).
    fn run_episodes_traced(&self, jobs: &[EpisodeJob]) -> Result<Vec<TracedEpisode>, EnvError> {
        let _ = jobs;
        Err(EnvError::InvalidConfig {
            what: format!("{}: episodes cannot be traced", self.name()),
        })
    }
}
