//! Parallel step-based rollouts: N episodes of one task, actions from a policy closure.
//!
//! The black-box counterpart is [`crate::EpisodicBatchEnv::run_episodes`] on a [`crate::BlackBox`]. Here each episode
//! starts from its own seed (and optionally an explicit context), every worker owns one
//! task instance, and the policy sees `(episode index, step, observation)`. Outcomes come
//! back in job order and, for a deterministic policy, do not depend on the thread count.

use std::sync::Mutex;

use rayon::prelude::*;

use crate::env::{Env, StepInfo};
use crate::{EnvError, Metric};

/// One step-based episode to run.
#[derive(Clone, Debug, PartialEq)]
pub struct StepEpisodeJob {
    /// The episode seed (context and reset noise).
    pub seed: u64,
    /// An explicit context; `None` draws it from the seed.
    pub context: Option<Vec<f64>>,
}

/// The aggregated result of one step-based episode.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct StepEpisodeOutcome {
    /// Sum of the step rewards.
    pub ret: f64,
    /// Control steps taken.
    pub steps: usize,
    /// The task's success criterion at the last step.
    pub success: bool,
    /// Some step was unstable.
    pub unstable: bool,
    /// The task's metrics at the last step.
    pub metrics: Vec<Metric>,
}

/// Runs one episode per job with actions from `policy(job index, step, obs, action)`;
/// `threads` = 0 uses the caller's rayon pool, n > 0 a dedicated pool of n threads.
pub fn run_step_episodes<E, P>(
    config: &E::Config,
    jobs: &[StepEpisodeJob],
    policy: &P,
    threads: usize,
) -> Result<Vec<StepEpisodeOutcome>, EnvError>
where
    E: Env,
    P: Fn(usize, usize, &[f64], &mut [f64]) + Sync,
{
    let pool: Mutex<Vec<E>> = Mutex::new(Vec::new());
    let take = || -> Result<E, EnvError> {
        let existing = pool.lock().unwrap_or_else(|p| p.into_inner()).pop();
        match existing {
            Some(e) => Ok(e),
            None => E::new(config, 0),
        }
    };
    let run = || {
        jobs.par_iter()
            .enumerate()
            .map(|(index, job)| {
                let mut env = take()?;
                let out = run_one(&mut env, index, job, policy);
                pool.lock().unwrap_or_else(|p| p.into_inner()).push(env);
                out
            })
            .collect::<Result<Vec<_>, _>>()
    };
    match threads {
        0 => run(),
        n => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| EnvError::InvalidConfig {
                what: format!("thread pool of {n}: {e}"),
            })?
            .install(run),
    }
}

fn run_one<E: Env, P>(
    env: &mut E,
    index: usize,
    job: &StepEpisodeJob,
    policy: &P,
) -> Result<StepEpisodeOutcome, EnvError>
where
    P: Fn(usize, usize, &[f64], &mut [f64]) + Sync,
{
    let spec = env.spec().clone();
    let mut obs = vec![0.0; spec.obs_dim];
    let mut action = vec![0.0; spec.act_dim];
    match &job.context {
        Some(c) => env.reset_with_context(c, job.seed, &mut obs)?,
        None => env.reset_with_seed(job.seed, &mut obs)?,
    }
    let mut out = StepEpisodeOutcome::default();
    for t in 0..spec.max_steps {
        policy(index, t, &obs, &mut action);
        let step = env.step(&action, &mut obs)?;
        out.ret += step.reward;
        out.steps += 1;
        out.unstable |= step.info.unstable();
        if step.terminated || step.truncated || t + 1 == spec.max_steps {
            out.success = step.info.success();
            step.info.write_metrics(&mut out.metrics);
            break;
        }
    }
    Ok(out)
}
