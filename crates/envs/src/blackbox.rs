//! The black-box (episodic) wrapper and its parallel executor.
//!
//! One episode: reset the task with the job's context and seed → the controlled joints'
//! position and velocity become the primitive's initial condition at t = 0 → the desired
//! trajectory at t = dt, 2dt, …, duration (parameters clipped to their bounds for the
//! trajectory only; the task's callbacks see the raw vector) → the task's validity check
//! (a rejected trajectory returns the task's penalty without simulating) → control step
//! i (the state at time i·dt) tracks the desired point at (i+1)·dt with the task's
//! controller (PD, clipped to the action bounds) → the return is the sum of the step
//! rewards; the episode stops early on termination or truncation.
//!
//! Desired velocities: by default forward differences of the desired positions,
//! `(q_d(i+2) − q_d(i+1))/dt` with the last one repeated, as the reference feeds its PD
//! controller; the primitive's analytic velocities are an option
//! ([`DesiredVelocity::Analytic`]). The paper-era grid `linspace(0, duration, T)` (used
//! there for hopper and beer pong, where step 0 tracks t = 0) is the option
//! [`TimeGrid::Linspace`].
//!
//! Rejected trajectories: by default a rejection reports the penalty, `steps = 0` and no
//! metrics. A task may say otherwise with [`BlackBox::with_rejection`] (table tennis
//! counts a rejected episode as its full horizon against the budget and reports its
//! metrics as the reference does). A task whose learned parameters are given in
//! normalised units (table tennis's start time and duration) sets a fixed affine
//! [`ParamMap`] with [`BlackBox::with_param_map`]: the task and the primitive then see
//! `offset + scale ⊙ params` instead of `params`. Without either, nothing changes.
//!
//! Parallelism: a batch of jobs runs on a rayon pool; each worker owns one task instance
//! (one `MjData`) and reusable buffers, taken from and returned to a pool. Every episode
//! resets its worker completely and draws its randomness from its job seed only, so the
//! outcomes are identical whatever the number of threads and whichever worker ran a job.

use std::sync::Mutex;

use movprim::MovementPrimitive;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::env::{EpisodicTask, StepInfo, TrajectoryCheck, check_finite, check_len};
pub use crate::episodic::{BlackBoxConfig, DesiredVelocity, TimeGrid};
use crate::rng::context_rng;
use crate::sim::SimTrace;
use crate::{EnvError, EpisodeJob, EpisodeOutcome, EpisodicBatchEnv, Metric, TracedEpisode};

/// A fixed affine change of coordinates of the parameter vector: the vector the task and
/// the primitive see is `offset + scale ⊙ params`, where `params` is what the policy
/// draws. The KL trust region is invariant under such a map; what changes is which
/// values a policy with mean 0 and standard deviation 1 draws.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ParamMap {
    /// Added after scaling, one per parameter.
    pub offset: Vec<f64>,
    /// Multiplies the policy's parameter, one per parameter (> 0).
    pub scale: Vec<f64>,
}

impl ParamMap {
    /// The identity on `n` parameters.
    pub fn identity(n: usize) -> Self {
        Self {
            offset: vec![0.0; n],
            scale: vec![1.0; n],
        }
    }

    /// `out = offset + scale ⊙ params` (the lengths are checked when the map is set).
    pub fn apply(&self, params: &[f64], out: &mut [f64]) {
        for (((o, &p), &a), &b) in out
            .iter_mut()
            .zip(params)
            .zip(&self.scale)
            .zip(&self.offset)
        {
            *o = b + a * p;
        }
    }

    /// The policy's parameters that map to `values` (the inverse map).
    pub fn invert(&self, values: &[f64]) -> Vec<f64> {
        values
            .iter()
            .zip(&self.scale)
            .zip(&self.offset)
            .map(|((&v, &a), &b)| (v - b) / a)
            .collect()
    }
}

/// What a rejected trajectory reports besides its penalty.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct Rejection {
    /// Interactions a rejected episode counts against the budget
    /// ([`EpisodeOutcome::steps`]); nothing is simulated either way. Default 0.
    pub steps: usize,
    /// The episode metrics a rejected episode reports. Default none.
    pub metrics: Vec<Metric>,
}

/// One control step of a recorded black-box episode.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct StepRecord {
    /// The action applied (controller output after clipping).
    pub action: Vec<f64>,
    /// The observation after the step.
    pub obs: Vec<f64>,
    /// The step's reward.
    pub reward: f64,
    /// Terminated at this step.
    pub terminated: bool,
    /// Truncated at this step.
    pub truncated: bool,
    /// The task's success criterion at this step.
    pub success: bool,
    /// The simulation was unstable in this step.
    pub unstable: bool,
    /// The task's metrics at this step.
    pub metrics: Vec<Metric>,
}

/// Everything about one black-box episode, for debugging and comparisons.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EpisodeRecord {
    /// The observation after reset.
    pub reset_obs: Vec<f64>,
    /// Initial joint positions (the primitive's initial condition).
    pub init_pos: Vec<f64>,
    /// Initial joint velocities.
    pub init_vel: Vec<f64>,
    /// Times of the desired trajectory (s).
    pub times: Vec<f64>,
    /// Desired positions `[T × dof]`, time-major.
    pub des_pos: Vec<f64>,
    /// Desired velocities `[T × dof]` as tracked (after the forward difference, if used).
    pub des_vel: Vec<f64>,
    /// The control steps simulated (empty for a rejected trajectory).
    pub steps: Vec<StepRecord>,
}

/// The immutable part shared by all workers.
#[derive(Debug)]
struct Shared {
    mp: MovementPrimitive,
    bb: BlackBoxConfig,
    times: Vec<f64>,
    dof: usize,
    /// `None`: the policy's parameters go to the task and the primitive unchanged.
    param_map: Option<ParamMap>,
    rejection: Rejection,
}

/// A task instance with its per-episode buffers.
#[derive(Debug)]
struct Worker<E> {
    env: E,
    obs: Vec<f64>,
    pos: Vec<f64>,
    vel: Vec<f64>,
    init_pos: Vec<f64>,
    init_vel: Vec<f64>,
    cur_pos: Vec<f64>,
    cur_vel: Vec<f64>,
    action: Vec<f64>,
    /// The mapped parameters (used only with a [`ParamMap`]).
    mapped: Vec<f64>,
}

impl<E: EpisodicTask> Worker<E> {
    fn new(env: E, shared: &Shared) -> Self {
        let (t, d) = (shared.times.len(), shared.dof);
        Self {
            obs: vec![0.0; env.spec().obs_dim],
            pos: vec![0.0; t * d],
            vel: vec![0.0; t * d],
            init_pos: vec![0.0; d],
            init_vel: vec![0.0; d],
            cur_pos: vec![0.0; d],
            cur_vel: vec![0.0; d],
            action: vec![0.0; env.spec().act_dim],
            mapped: vec![0.0; shared.mp.num_params()],
            env,
        }
    }

    fn run(
        &mut self,
        shared: &Shared,
        job: &EpisodeJob,
        mut record: Option<&mut EpisodeRecord>,
        trace: Option<&mut Option<SimTrace>>,
    ) -> Result<EpisodeOutcome, EnvError> {
        let dof = shared.dof;
        check_len(
            "episode parameters",
            shared.mp.num_params(),
            job.params.len(),
        )?;
        check_finite("episode parameters", &job.params)?;
        let params: &[f64] = match &shared.param_map {
            Some(map) => {
                map.apply(&job.params, &mut self.mapped);
                &self.mapped
            }
            None => &job.params,
        };
        self.env
            .reset_with_context(&job.context, job.seed, &mut self.obs)?;
        self.env.begin_episode(params)?;
        self.env
            .current_state(&mut self.init_pos, &mut self.init_vel);
        // The primitive clips τ and the delay to their bounds itself; the task's callbacks
        // get the unclipped vector (after the parameter map, if any).
        shared.mp.trajectory_into(
            params,
            0.0,
            &self.init_pos,
            &self.init_vel,
            &shared.times,
            &mut self.pos,
            &mut self.vel,
        )?;
        let t_len = shared.times.len();
        if shared.bb.desired_velocity == DesiredVelocity::ForwardDifference && t_len >= 2 {
            forward_differences(&shared.times, &self.pos, &mut self.vel, dof);
        }
        if let Some(r) = record.as_deref_mut() {
            r.reset_obs = self.obs.clone();
            r.init_pos = self.init_pos.clone();
            r.init_vel = self.init_vel.clone();
            r.times = shared.times.clone();
            r.des_pos = self.pos.clone();
            r.des_vel = self.vel.clone();
            r.steps.clear();
        }
        if let TrajectoryCheck::Invalid { penalty } =
            self.env.check_trajectory(params, &self.pos, &self.vel)
        {
            return Ok(EpisodeOutcome {
                ret: penalty,
                success: false,
                steps: shared.rejection.steps,
                invalid: true,
                unstable: false,
                metrics: shared.rejection.metrics.clone(),
            });
        }
        let tracing = trace.is_some();
        if tracing {
            let sim = self
                .env
                .traced_sim()
                .ok_or_else(|| EnvError::InvalidConfig {
                    what: "this task's episodes cannot be traced".into(),
                })?;
            sim.start_trace();
        }
        let mut out = EpisodeOutcome::default();
        let mut last_info = None;
        for i in 0..t_len {
            self.env.current_state(&mut self.cur_pos, &mut self.cur_vel);
            let at = i * dof..(i + 1) * dof;
            self.env.track(
                &shared.bb.gains,
                &self.pos[at.clone()],
                &self.vel[at],
                &self.cur_pos,
                &self.cur_vel,
                &mut self.action,
            );
            let step = self.env.step(&self.action, &mut self.obs)?;
            out.ret += step.reward;
            out.steps += 1;
            out.unstable |= step.info.unstable();
            let done = step.terminated || step.truncated;
            if let Some(r) = record.as_deref_mut() {
                let mut metrics = Vec::new();
                step.info.write_metrics(&mut metrics);
                r.steps.push(StepRecord {
                    action: self.action.clone(),
                    obs: self.obs.clone(),
                    reward: step.reward,
                    terminated: step.terminated,
                    truncated: step.truncated,
                    success: step.info.success(),
                    unstable: step.info.unstable(),
                    metrics,
                });
            }
            last_info = Some(step.info);
            if done {
                break;
            }
        }
        if let Some(info) = last_info {
            out.success = info.success();
            info.write_metrics(&mut out.metrics);
        }
        if let Some(slot) = trace {
            *slot = self.env.traced_sim().and_then(|sim| sim.take_trace());
        }
        Ok(out)
    }
}

/// `vel[i] = (pos[i+1] − pos[i]) / (t[i+1] − t[i])`, the last row repeated.
fn forward_differences(times: &[f64], pos: &[f64], vel: &mut [f64], dof: usize) {
    let t_len = times.len();
    for i in 0..t_len - 1 {
        let h = times[i + 1] - times[i];
        for k in 0..dof {
            vel[i * dof + k] = (pos[(i + 1) * dof + k] - pos[i * dof + k]) / h;
        }
    }
    let (head, tail) = vel.split_at_mut((t_len - 1) * dof);
    tail.copy_from_slice(&head[(t_len - 2) * dof..]);
}

/// Returns a worker to its pool when dropped.
struct Pooled<'a, E> {
    worker: Option<Worker<E>>,
    pool: &'a Mutex<Vec<Worker<E>>>,
}

impl<E> Drop for Pooled<'_, E> {
    fn drop(&mut self) {
        if let Some(w) = self.worker.take() {
            self.pool
                .lock()
                .unwrap_or_else(|poisoned| poisoned.into_inner())
                .push(w);
        }
    }
}

/// The black-box form under which the registry offers a task, to training
/// (`make_episodic_with`) and to the debug rollout (`rollout_json`) alike: by default
/// [`BlackBox::new`]. A task whose configuration also says how the policy's parameters
/// map onto the primitive or how rejected episodes count overrides it (table tennis).
pub(crate) trait RegisteredBlackBox: EpisodicTask + Sized {
    /// Builds the registered form; the arguments are those of [`BlackBox::new`].
    fn registered_black_box(
        name: &str,
        config: &Self::Config,
        bb: BlackBoxConfig,
        threads: usize,
    ) -> Result<BlackBox<Self>, EnvError> {
        BlackBox::new(name, config, bb, threads)
    }
}

/// A task in its black-box form: the [`EpisodicBatchEnv`] the BBRL algorithms train on.
#[derive(Debug)]
pub struct BlackBox<E: EpisodicTask> {
    name: String,
    task_config: E::Config,
    shared: Shared,
    context_dim: usize,
    episode_steps: usize,
    pool: Mutex<Vec<Worker<E>>>,
    threads: Option<rayon::ThreadPool>,
}

impl<E: EpisodicTask> BlackBox<E> {
    /// Wraps a task. `bb` is usually [`EpisodicTask::default_black_box`]; `threads` = 0
    /// runs batches on the caller's rayon pool (by default one thread per core), n > 0 on
    /// a dedicated pool of n threads.
    pub fn new(
        name: &str,
        task_config: &E::Config,
        bb: BlackBoxConfig,
        threads: usize,
    ) -> Result<Self, EnvError> {
        let env = E::new(task_config, 0)?;
        let mp = bb.mp.build()?;
        let spec = env.spec().clone();
        let dof = env.num_dof();
        let invalid = |what: String| Err(EnvError::InvalidConfig { what });
        if mp.num_dof() != dof {
            return invalid(format!(
                "{name}: the primitive has {} degrees of freedom, the task controls {dof}",
                mp.num_dof()
            ));
        }
        if bb.gains.p.len() != dof || bb.gains.d.len() != dof {
            return invalid(format!(
                "{name}: {} P and {} D gains for {dof} joints",
                bb.gains.p.len(),
                bb.gains.d.len()
            ));
        }
        if dof != spec.act_dim {
            return invalid(format!(
                "{name}: {dof} controlled joints but {} actions",
                spec.act_dim
            ));
        }
        let duration = spec.max_steps as f64 * spec.dt;
        if mp.num_times() != spec.max_steps
            || (mp.dt() - spec.dt).abs() > 1e-12 * spec.dt
            || (mp.duration() - duration).abs() > 1e-9 * duration
        {
            return invalid(format!(
                "{name}: the primitive's grid ({} points, dt {}, duration {}) is not the \
                 task's ({} steps, dt {}, duration {duration})",
                mp.num_times(),
                mp.dt(),
                mp.duration(),
                spec.max_steps,
                spec.dt
            ));
        }
        let times = match bb.time_grid {
            TimeGrid::FromDt => mp.default_times().to_vec(),
            TimeGrid::Linspace => {
                let t = spec.max_steps;
                (0..t)
                    .map(|i| {
                        if t > 1 {
                            duration * i as f64 / (t - 1) as f64
                        } else {
                            0.0
                        }
                    })
                    .collect()
            }
        };
        let threads = match threads {
            0 => None,
            n => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| EnvError::InvalidConfig {
                        what: format!("thread pool of {n}: {e}"),
                    })?,
            ),
        };
        let shared = Shared {
            mp,
            bb,
            times,
            dof,
            param_map: None,
            rejection: Rejection::default(),
        };
        let context_dim = env.context_dim();
        let worker = Worker::new(env, &shared);
        Ok(Self {
            name: name.to_string(),
            task_config: task_config.clone(),
            shared,
            context_dim,
            episode_steps: spec.max_steps,
            pool: Mutex::new(vec![worker]),
            threads,
        })
    }

    /// Sets the fixed change of coordinates of the parameters (see [`ParamMap`]). Errors
    /// if its lengths are not the number of parameters or a value is not finite or a
    /// scale not positive.
    pub fn with_param_map(mut self, map: ParamMap) -> Result<Self, EnvError> {
        let n = self.shared.mp.num_params();
        if map.offset.len() != n || map.scale.len() != n {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "{}: a parameter map with {} offsets and {} scales for {n} parameters",
                    self.name,
                    map.offset.len(),
                    map.scale.len()
                ),
            });
        }
        let bad_offset = map.offset.iter().any(|v| !v.is_finite());
        let bad_scale = map.scale.iter().any(|v| !v.is_finite() || *v <= 0.0);
        if bad_offset || bad_scale {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "{}: parameter map offsets must be finite and scales finite and positive",
                    self.name
                ),
            });
        }
        self.shared.param_map = Some(map);
        Ok(self)
    }

    /// Sets what a rejected trajectory reports (see [`Rejection`]).
    pub fn with_rejection(mut self, rejection: Rejection) -> Self {
        self.shared.rejection = rejection;
        self
    }

    /// The change of coordinates of the parameters, if any.
    pub fn param_map(&self) -> Option<&ParamMap> {
        self.shared.param_map.as_ref()
    }

    /// What a rejected trajectory reports.
    pub fn rejection(&self) -> &Rejection {
        &self.shared.rejection
    }

    /// The built movement primitive.
    pub fn mp(&self) -> &MovementPrimitive {
        &self.shared.mp
    }

    /// The black-box configuration.
    pub fn config(&self) -> &BlackBoxConfig {
        &self.shared.bb
    }

    /// The times the desired trajectory is evaluated at.
    pub fn times(&self) -> &[f64] {
        &self.shared.times
    }

    fn take(&self) -> Result<Pooled<'_, E>, EnvError> {
        let existing = self
            .pool
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
            .pop();
        let worker = match existing {
            Some(w) => w,
            None => {
                let env =
                    E::new(&self.task_config, 0).map_err(|e| EnvError::Worker(e.to_string()))?;
                Worker::new(env, &self.shared)
            }
        };
        Ok(Pooled {
            worker: Some(worker),
            pool: &self.pool,
        })
    }

    fn run_one(
        &self,
        job: &EpisodeJob,
        record: Option<&mut EpisodeRecord>,
    ) -> Result<EpisodeOutcome, EnvError> {
        let mut guard = self.take()?;
        let worker = guard
            .worker
            .as_mut()
            .expect("a pooled worker is present until drop");
        worker.run(&self.shared, job, record, None)
    }

    /// Runs one episode and records every step, the desired trajectory and the reset.
    pub fn run_episode_recorded(
        &self,
        job: &EpisodeJob,
    ) -> Result<(EpisodeOutcome, EpisodeRecord), EnvError> {
        let mut record = EpisodeRecord::default();
        let out = self.run_one(job, Some(&mut record))?;
        Ok((out, record))
    }

    fn run_batch(&self, jobs: &[EpisodeJob]) -> Result<Vec<EpisodeOutcome>, EnvError> {
        jobs.par_iter()
            .map_init(
                || self.take(),
                |worker, job| match worker {
                    Ok(guard) => guard
                        .worker
                        .as_mut()
                        .expect("a pooled worker is present until drop")
                        .run(&self.shared, job, None, None),
                    Err(e) => Err(EnvError::Worker(e.to_string())),
                },
            )
            .collect()
    }

    fn run_batch_traced(&self, jobs: &[EpisodeJob]) -> Result<Vec<TracedEpisode>, EnvError> {
        jobs.par_iter()
            .map_init(
                || self.take(),
                |worker, job| match worker {
                    Ok(guard) => {
                        let mut trace = None;
                        let outcome = guard
                            .worker
                            .as_mut()
                            .expect("a pooled worker is present until drop")
                            .run(&self.shared, job, None, Some(&mut trace))?;
                        Ok(TracedEpisode { outcome, trace })
                    }
                    Err(e) => Err(EnvError::Worker(e.to_string())),
                },
            )
            .collect()
    }
}

impl<E: EpisodicTask> EpisodicBatchEnv for BlackBox<E> {
    fn name(&self) -> &str {
        &self.name
    }

    fn context_dim(&self) -> usize {
        self.context_dim
    }

    fn num_params(&self) -> usize {
        self.shared.mp.num_params()
    }

    fn episode_steps(&self) -> usize {
        self.episode_steps
    }

    fn sample_contexts(&self, seeds: &[u64]) -> Result<Vec<Vec<f64>>, EnvError> {
        let guard = self.take()?;
        let env = &guard.worker.as_ref().expect("present until drop").env;
        Ok(seeds
            .iter()
            .map(|&s| {
                let mut c = vec![0.0; self.context_dim];
                env.sample_context(&mut context_rng(s), &mut c);
                c
            })
            .collect())
    }

    fn run_episodes(&self, jobs: &[EpisodeJob]) -> Result<Vec<EpisodeOutcome>, EnvError> {
        match &self.threads {
            Some(pool) => pool.install(|| self.run_batch(jobs)),
            None => self.run_batch(jobs),
        }
    }

    fn run_episodes_traced(&self, jobs: &[EpisodeJob]) -> Result<Vec<TracedEpisode>, EnvError> {
        match &self.threads {
            Some(pool) => pool.install(|| self.run_batch_traced(jobs)),
            None => self.run_batch_traced(jobs),
        }
    }
}

/// The number of parameters of a black-box configuration's primitive.
pub fn num_params(bb: &BlackBoxConfig) -> Result<usize, EnvError> {
    Ok(bb.mp.build()?.num_params())
}
