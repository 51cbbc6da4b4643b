//! [`VecOf`]: a batch of copies of one [`Env`], as the [`VecEnv`] the algorithms train on.
//!
//! Copy `i` is seeded with `derive_seed(seed, i)` at [`VecEnv::reset_all`] and then draws
//! its episodes from that stream, so a batch replays identically for a seed whatever the
//! thread count. The copies step in parallel on rayon's current pool; each copy owns its
//! `MjData`, and no buffer is allocated per step (metrics are written into the caller's
//! reused vectors).

use rayon::prelude::*;

use crate::env::{Env, EpisodicTask, StepInfo, check_len};
use crate::rng::derive_seed;
use crate::{Controller, EnvError, StepOutcome, StepSpec, VecEnv};

/// A batch of independent copies of a step-based task.
#[derive(Debug)]
pub struct VecOf<E: Env> {
    envs: Vec<E>,
    spec: StepSpec,
    config: E::Config,
    ready: bool,
}

impl<E: Env> VecOf<E> {
    /// Builds `num_envs` copies with the same configuration; `name` becomes the spec's
    /// name (the registry name).
    pub fn new(name: &str, config: &E::Config, num_envs: usize) -> Result<Self, EnvError> {
        if num_envs == 0 {
            return Err(EnvError::InvalidConfig {
                what: "num_envs must be at least 1".into(),
            });
        }
        let envs = (0..num_envs)
            .map(|i| E::new(config, i as u64))
            .collect::<Result<Vec<_>, _>>()?;
        let mut spec = envs[0].spec().clone();
        spec.name = name.to_string();
        Ok(Self {
            envs,
            spec,
            config: config.clone(),
            ready: false,
        })
    }

    /// The copies (for inspection).
    pub fn envs(&self) -> &[E] {
        &self.envs
    }
}

impl<E: EpisodicTask> VecEnv for VecOf<E> {
    fn spec(&self) -> &StepSpec {
        &self.spec
    }

    fn num_envs(&self) -> usize {
        self.envs.len()
    }

    fn reset_all(&mut self, seed: u64, obs: &mut [f64]) -> Result<(), EnvError> {
        let od = self.spec.obs_dim;
        check_len("reset_all observations", self.envs.len() * od, obs.len())?;
        self.envs
            .par_iter_mut()
            .zip(obs.par_chunks_mut(od))
            .enumerate()
            .try_for_each(|(i, (env, o))| {
                env.seed(derive_seed(seed, i as u64));
                env.reset(o)
            })?;
        self.ready = true;
        Ok(())
    }

    fn step_all(
        &mut self,
        actions: &[f64],
        obs: &mut [f64],
        final_obs: &mut [f64],
        out: &mut [StepOutcome],
    ) -> Result<(), EnvError> {
        if !self.ready {
            return Err(EnvError::NoEpisode);
        }
        let (n, od, ad) = (self.envs.len(), self.spec.obs_dim, self.spec.act_dim);
        check_len("step_all actions", n * ad, actions.len())?;
        check_len("step_all observations", n * od, obs.len())?;
        check_len("step_all final observations", n * od, final_obs.len())?;
        check_len("step_all outcomes", n, out.len())?;
        self.envs
            .par_iter_mut()
            .zip(actions.par_chunks(ad))
            .zip(obs.par_chunks_mut(od))
            .zip(final_obs.par_chunks_mut(od))
            .zip(out.par_iter_mut())
            .try_for_each(|((((env, a), o), fo), res)| {
                let step = env.step(a, o)?;
                res.reward = step.reward;
                res.terminated = step.terminated;
                res.truncated = step.truncated;
                res.success = step.info.success();
                res.unstable = step.info.unstable();
                res.metrics.clear();
                step.info.write_metrics(&mut res.metrics);
                if step.terminated || step.truncated {
                    fo.copy_from_slice(o);
                    env.reset(o)?;
                }
                Ok(())
            })
    }

    /// [`EpisodicTask::step_controller`] of the task configuration.
    fn controller(&self) -> Option<Controller> {
        Some(E::step_controller(&self.config))
    }

    /// [`EpisodicTask::current_state`] of every copy.
    fn controlled_state(&self, pos: &mut [f64], vel: &mut [f64]) -> Result<(), EnvError> {
        let dof = self.envs[0].num_dof();
        let n = self.envs.len();
        check_len("controlled_state positions", n * dof, pos.len())?;
        check_len("controlled_state velocities", n * dof, vel.len())?;
        for ((env, p), v) in self
            .envs
            .iter()
            .zip(pos.chunks_mut(dof))
            .zip(vel.chunks_mut(dof))
        {
            env.current_state(p, v);
        }
        Ok(())
    }
}
