//! The uniform entry point: any algorithm on its kind of task, with metrics, periodic
//! checkpoints, resume and the non-finite stop.

use std::path::{Path, PathBuf};
use std::time::Instant;

use envs::{EpisodicBatchEnv, VecEnv};
use serde::{Deserialize, Serialize};

use crate::bbrl_ppo::{self, BbrlPpo};
use crate::bbrl_trpl::{self, BbrlTrpl};
use crate::checkpoint::{self, Identity, State, StateReader};
use crate::config::{BbrlPpoConfig, BbrlTrplConfig, NdpConfig, PpoConfig};
use crate::error::{AlgoError, Result};
use crate::metrics::{EvalResult, IterationRecord, MetricsSink};
use crate::ndp::{self, Ndp};
use crate::ppo::{self, Ppo};

/// Which algorithm to run, with its hyper-parameters.
///
/// Serialised externally tagged, e.g. in TOML `[bbrl_trpl]` followed by the fields.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum AlgoConfig {
    /// Step-based PPO.
    Ppo(PpoConfig),
    /// Neural Dynamic Policies (step-based PPO over in-network DMP segments).
    Ndp(NdpConfig),
    /// BBRL with the PPO clipped surrogate.
    BbrlPpo(BbrlPpoConfig),
    /// BBRL with the differentiable trust-region projection.
    BbrlTrpl(BbrlTrplConfig),
}

impl AlgoConfig {
    /// `ppo`, `ndp`, `bbrl_ppo` or `bbrl_trpl`.
    pub fn name(&self) -> &'static str {
        match self {
            AlgoConfig::Ppo(_) => ppo::NAME,
            AlgoConfig::Ndp(_) => ndp::NAME,
            AlgoConfig::BbrlPpo(_) => bbrl_ppo::NAME,
            AlgoConfig::BbrlTrpl(_) => bbrl_trpl::NAME,
        }
    }

    /// Whether the algorithm trains on a step-based task ([`Task::Step`]); otherwise on a
    /// black-box one ([`Task::Episodic`]).
    pub fn is_step_based(&self) -> bool {
        matches!(self, AlgoConfig::Ppo(_) | AlgoConfig::Ndp(_))
    }

    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        match self {
            AlgoConfig::Ppo(c) => c.validate(),
            AlgoConfig::Ndp(c) => c.validate(),
            AlgoConfig::BbrlPpo(c) => c.validate(),
            AlgoConfig::BbrlTrpl(c) => c.validate(),
        }
    }

    fn to_json(&self) -> serde_json::Value {
        serde_json::to_value(self).expect("configurations serialise")
    }
}

/// The task an algorithm trains on.
pub enum Task {
    /// A batch of step-based environments (PPO, NDP).
    Step(Box<dyn VecEnv>),
    /// A black-box episodic task (BBRL).
    Episodic(Box<dyn EpisodicBatchEnv>),
}

impl Task {
    fn name(&self) -> String {
        match self {
            Task::Step(e) => e.spec().name.clone(),
            Task::Episodic(e) => e.name().to_string(),
        }
    }

    fn dims(&self) -> Vec<usize> {
        match self {
            Task::Step(e) => vec![e.spec().obs_dim, e.spec().act_dim, e.num_envs()],
            Task::Episodic(e) => vec![e.context_dim(), e.num_params()],
        }
    }
}

/// Where and how often to checkpoint.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainerOptions {
    /// Directory of the run's checkpoint file; `None` disables checkpoints.
    pub checkpoint_dir: Option<PathBuf>,
    /// Write a checkpoint after every this many iterations (0: only on request and
    /// before a non-finite stop).
    pub checkpoint_every: u64,
}

#[derive(Clone, Debug)]
enum Learner {
    Ppo(Box<Ppo>),
    Ndp(Box<Ndp>),
    BbrlPpo(Box<BbrlPpo>),
    BbrlTrpl(Box<BbrlTrpl>),
}

impl Learner {
    fn iteration(&self) -> u64 {
        match self {
            Learner::Ppo(l) => l.iteration(),
            Learner::Ndp(l) => l.iteration(),
            Learner::BbrlPpo(l) => l.iteration(),
            Learner::BbrlTrpl(l) => l.iteration(),
        }
    }
    fn env_steps(&self) -> u64 {
        match self {
            Learner::Ppo(l) => l.env_steps(),
            Learner::Ndp(l) => l.env_steps(),
            Learner::BbrlPpo(l) => l.env_steps(),
            Learner::BbrlTrpl(l) => l.env_steps(),
        }
    }
    fn export_state(&self) -> State {
        match self {
            Learner::Ppo(l) => l.export_state(),
            Learner::Ndp(l) => l.export_state(),
            Learner::BbrlPpo(l) => l.export_state(),
            Learner::BbrlTrpl(l) => l.export_state(),
        }
    }
    fn import_state(&mut self, r: &StateReader<'_>) -> Result<()> {
        match self {
            Learner::Ppo(l) => l.import_state(r),
            Learner::Ndp(l) => l.import_state(r),
            Learner::BbrlPpo(l) => l.import_state(r),
            Learner::BbrlTrpl(l) => l.import_state(r),
        }
    }
}

/// Wall-clock seconds from the previous iteration's record to this one's (from the start
/// of this iteration for the first one of a process): the learner's phases plus what the
/// trainer does between them (the rollback copy, the previous record's write to the sink
/// and the previous checkpoint). Their sum over a run is its wall time.
pub const TIME_WALL: &str = "time/wall";
/// Wall-clock seconds of the copy of the learner kept for a rollback on a non-finite value.
pub const TIME_ROLLBACK_COPY: &str = "time/rollback_copy";

/// Trains one algorithm on one task with one seed.
pub struct Trainer {
    learner: Learner,
    task: Task,
    identity: Identity,
    options: TrainerOptions,
    /// When the previous iteration's record was built.
    last_record: Option<Instant>,
}

impl Trainer {
    /// A fresh run. Fails if the configuration is invalid or does not fit the task.
    pub fn new(config: AlgoConfig, task: Task, seed: u64, options: TrainerOptions) -> Result<Self> {
        config.validate()?;
        let learner = match (&config, &task) {
            (AlgoConfig::Ppo(c), Task::Step(e)) => Learner::Ppo(Box::new(Ppo::new(
                c.clone(),
                e.spec().obs_dim,
                e.spec().act_dim,
                seed,
            )?)),
            (AlgoConfig::Ndp(c), Task::Step(e)) => {
                let controller = e.controller().ok_or(AlgoError::WrongTaskKind {
                    algorithm: ndp::NAME,
                    needed: "step-based environment with a tracking controller",
                })?;
                Learner::Ndp(Box::new(Ndp::new(
                    c.clone(),
                    e.spec().obs_dim,
                    e.spec().act_dim,
                    controller,
                    e.spec().dt,
                    seed,
                )?))
            }
            (AlgoConfig::BbrlPpo(c), Task::Episodic(e)) => Learner::BbrlPpo(Box::new(
                BbrlPpo::new(c.clone(), e.context_dim(), e.num_params(), seed)?,
            )),
            (AlgoConfig::BbrlTrpl(c), Task::Episodic(e)) => Learner::BbrlTrpl(Box::new(
                BbrlTrpl::new(c.clone(), e.context_dim(), e.num_params(), seed)?,
            )),
            (c, _) => {
                return Err(AlgoError::WrongTaskKind {
                    algorithm: c.name(),
                    needed: if c.is_step_based() {
                        "step-based"
                    } else {
                        "black-box (episodic)"
                    },
                });
            }
        };
        let identity = Identity {
            algorithm: config.name().to_string(),
            config: config.to_json(),
            task: task.name(),
            dims: task.dims(),
            seed,
        };
        Ok(Self {
            learner,
            task,
            identity,
            options,
            last_record: None,
        })
    }

    /// Continues a run from the checkpoint in `options.checkpoint_dir`. The checkpoint
    /// must have been written by a run with the same algorithm, configuration, task and
    /// seed; anything else is an error.
    pub fn resume(
        config: AlgoConfig,
        task: Task,
        seed: u64,
        options: TrainerOptions,
    ) -> Result<Self> {
        let Some(dir) = options.checkpoint_dir.clone() else {
            return Err(AlgoError::InvalidConfig {
                field: "checkpoint_dir",
                reason: "resuming needs a checkpoint directory".to_string(),
            });
        };
        let mut t = Self::new(config, task, seed, options)?;
        let (path, meta, state) = checkpoint::read(&dir)?;
        checkpoint::check_identity(&path, &t.identity, &meta.identity)?;
        t.learner.import_state(&StateReader::new(&path, &state))?;
        if t.learner.iteration() != meta.iteration {
            return Err(AlgoError::CheckpointCorrupt {
                path,
                reason: format!(
                    "header says iteration {} but the state says {}",
                    meta.iteration,
                    t.learner.iteration()
                ),
            });
        }
        Ok(t)
    }

    /// [`Self::resume`] if the checkpoint directory holds a checkpoint, else [`Self::new`].
    pub fn new_or_resume(
        config: AlgoConfig,
        task: Task,
        seed: u64,
        options: TrainerOptions,
    ) -> Result<Self> {
        match &options.checkpoint_dir {
            Some(dir) if checkpoint::exists(dir) => Self::resume(config, task, seed, options),
            _ => Self::new(config, task, seed, options),
        }
    }

    /// Completed iterations.
    pub fn iteration(&self) -> u64 {
        self.learner.iteration()
    }

    /// Environment interactions (control steps) so far.
    pub fn env_steps(&self) -> u64 {
        self.learner.env_steps()
    }

    /// The task.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// Runs one iteration, hands its record to `sink` and writes a checkpoint when due.
    ///
    /// On a NaN or infinity the learner is rolled back to the state before this
    /// iteration, that state is checkpointed (if checkpoints are enabled) and the error
    /// names the iteration and the quantity. Any other error also rolls back.
    pub fn run_iteration(&mut self, sink: &mut dyn MetricsSink) -> Result<IterationRecord> {
        let start = Instant::now();
        let last_good = self.learner.clone();
        let time_copy = start.elapsed().as_secs_f64();
        let result = match (&mut self.learner, &mut self.task) {
            (Learner::Ppo(l), Task::Step(e)) => l.run_iteration(e.as_mut()),
            (Learner::Ndp(l), Task::Step(e)) => l.run_iteration(e.as_mut()),
            (Learner::BbrlPpo(l), Task::Episodic(e)) => l.run_iteration(e.as_ref()),
            (Learner::BbrlTrpl(l), Task::Episodic(e)) => l.run_iteration(e.as_ref()),
            _ => unreachable!("the constructor pairs learners with their kind of task"),
        };
        let mut rec = match result {
            Ok(rec) => rec,
            Err(e) => {
                self.learner = last_good;
                if matches!(e, AlgoError::NonFinite { .. }) && self.options.checkpoint_dir.is_some()
                {
                    self.save_checkpoint()?;
                }
                return Err(e);
            }
        };
        let now = Instant::now();
        let since = self.last_record.unwrap_or(start);
        self.last_record = Some(now);
        rec.push(TIME_ROLLBACK_COPY, time_copy);
        rec.push(TIME_WALL, now.duration_since(since).as_secs_f64());
        sink.record(&rec).map_err(|source| AlgoError::Sink {
            iteration: rec.iteration,
            source,
        })?;
        let every = self.options.checkpoint_every;
        if every > 0 && rec.iteration % every == 0 && self.options.checkpoint_dir.is_some() {
            self.save_checkpoint()?;
        }
        Ok(rec)
    }

    /// Runs iterations until `iterations` have been completed in total (counting those
    /// before a resume).
    pub fn run_until(&mut self, iterations: u64, sink: &mut dyn MetricsSink) -> Result<()> {
        while self.iteration() < iterations {
            self.run_iteration(sink)?;
        }
        Ok(())
    }

    /// Writes the current state to the checkpoint directory; the path written, or
    /// `None` when checkpoints are disabled.
    pub fn save_checkpoint(&self) -> Result<Option<PathBuf>> {
        let Some(dir) = &self.options.checkpoint_dir else {
            return Ok(None);
        };
        let bytes = checkpoint::encode(
            &self.identity,
            self.iteration(),
            &self.learner.export_state(),
        );
        checkpoint::write_atomic(dir, &bytes).map(Some)
    }

    /// Evaluates the mean (noise-free) policy on `episodes` episodes whose contexts or
    /// resets come from `seed` (independent of the training streams).
    pub fn eval_mean_policy(&mut self, episodes: usize, seed: u64) -> Result<EvalResult> {
        match (&self.learner, &mut self.task) {
            (Learner::Ppo(l), Task::Step(e)) => l.eval_mean_policy(e.as_mut(), episodes, seed),
            (Learner::Ndp(l), Task::Step(e)) => l.eval_mean_policy(e.as_mut(), episodes, seed),
            (Learner::BbrlPpo(l), Task::Episodic(e)) => {
                l.eval_mean_policy(e.as_ref(), episodes, seed)
            }
            (Learner::BbrlTrpl(l), Task::Episodic(e)) => {
                l.eval_mean_policy(e.as_ref(), episodes, seed)
            }
            _ => unreachable!("the constructor pairs learners with their kind of task"),
        }
    }

    /// The checkpoint directory, if any.
    pub fn checkpoint_dir(&self) -> Option<&Path> {
        self.options.checkpoint_dir.as_deref()
    }
}
