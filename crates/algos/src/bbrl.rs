//! What BBRL-PPO and BBRL-TRPL share: the episodic sampling, the critic fit, the
//! advantages, the statistics of an update and the checkpoint state. The two policy
//! losses live in their own files.
//!
//! One episode is one decision: context `c` → `w ~ N(μ(c), Σ)` → the black-box task
//! returns `R`. Episode `k` of iteration `i` uses the context seed, the episode seed and
//! the parameter noise of the streams (s, i, k), so a batch does not depend on the
//! thread count of the executor.

use std::time::Instant;

use envs::{EpisodeJob, EpisodicBatchEnv};

use crate::checkpoint::{State, StateReader};
use crate::common::{
    check_params, check_value, column, explained_variance, inference_copy, normalize_advantages,
    secs,
};
use crate::config::EpisodicConfig;
use crate::error::{AlgoError, Result};
use crate::metrics::{EpisodeStats, EvalResult, IterationRecord, names};
use crate::optim::Adam;
use crate::policy::{Critic, GaussianPolicy, HostScale};
use crate::rng::{Stream, derive_seed, fill_standard_normal, stream_rng};
use crate::tensor::{infer_device, scalar, tensor2, to_f64_vec, train_device};

/// Wall time of an iteration's statistics (KL, bounds, entropy, the record), seconds.
pub(crate) const TIME_STATISTICS: &str = "time/statistics";

/// Networks, optimisers and counters of a BBRL learner.
#[derive(Clone, Debug)]
pub(crate) struct Core {
    pub seed: u64,
    pub context_dim: usize,
    pub num_params: usize,
    pub policy: GaussianPolicy,
    pub critic: Option<Critic>,
    pub policy_opt: Adam,
    pub critic_opt: Option<Adam>,
    pub iteration: u64,
    pub env_steps: u64,
    pub episodes: u64,
}

/// Mean loss of the critic fit and explained variance of its values at sampling time.
pub(crate) type CriticStats = (f64, f64);

/// One iteration's episodes and the sampling policy's outputs on them.
#[derive(Clone, Debug)]
pub(crate) struct Batch {
    /// `[B, context_dim]`.
    pub contexts: Vec<f64>,
    /// `[B, num_params]`, the sampled parameters.
    pub params: Vec<f64>,
    /// Episode returns.
    pub returns: Vec<f64>,
    /// Means of the sampling policy, `[B, num_params]`.
    pub old_mean: Vec<f64>,
    /// Covariance of the sampling policy.
    pub old_scale: HostScale,
    pub stats: EpisodeStats,
    pub steps: u64,
}

/// The sampled episodes of one iteration, the input of the update phase.
///
/// Produced by `sample_batch` of [`crate::bbrl_ppo::BbrlPpo`] or
/// [`crate::bbrl_trpl::BbrlTrpl`] and consumed by their `update`; splitting the two
/// lets benches time the phases separately.
#[derive(Clone, Debug)]
pub struct SampledBatch {
    iteration: u64,
    batch: Batch,
    time_sampling: f64,
}

impl SampledBatch {
    /// The iteration (1-based) this batch belongs to.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Number of episodes.
    pub fn episodes(&self) -> usize {
        self.batch.returns.len()
    }

    /// Mean episode return.
    pub fn mean_return(&self) -> f64 {
        self.batch.stats.mean_return()
    }

    /// Wall time of the sampling, seconds.
    pub fn time_sampling(&self) -> f64 {
        self.time_sampling
    }
}

impl Core {
    /// Samples the next iteration's batch.
    pub fn sample_batch(&self, env: &dyn EpisodicBatchEnv, b: usize) -> Result<SampledBatch> {
        let start = Instant::now();
        let iteration = self.iteration + 1;
        let batch = self.sample(env, iteration, b)?;
        Ok(SampledBatch {
            iteration,
            batch,
            time_sampling: secs(start),
        })
    }

    /// Unpacks a batch for the update, checking that it belongs to the next iteration.
    pub fn accept(&self, s: SampledBatch) -> Result<(u64, Batch, f64)> {
        let expected = self.iteration + 1;
        if s.iteration != expected {
            return Err(AlgoError::StaleBatch {
                expected,
                got: s.iteration,
            });
        }
        Ok((s.iteration, s.batch, s.time_sampling))
    }

    pub fn new(c: &EpisodicConfig, context_dim: usize, num_params: usize, seed: u64) -> Self {
        let device = train_device();
        let mut rng = stream_rng(seed, 0, 0, Stream::Init);
        let policy = GaussianPolicy::new(
            context_dim,
            num_params,
            &c.hidden_layers_policy,
            c.hidden_activation,
            c.initial_std,
            c.covariance,
            &mut rng,
            &device,
        );
        let critic = c.use_critic.then(|| {
            Critic::new(
                context_dim,
                &c.hidden_layers_critic,
                c.hidden_activation,
                &mut rng,
                &device,
            )
        });
        let policy_opt = Adam::new(&policy, c.adam_epsilon);
        let critic_opt = critic.as_ref().map(|cr| Adam::new(cr, c.adam_epsilon));
        Self {
            seed,
            context_dim,
            num_params,
            policy,
            critic,
            policy_opt,
            critic_opt,
            iteration: 0,
            env_steps: 0,
            episodes: 0,
        }
    }

    pub fn check_env(&self, env: &dyn EpisodicBatchEnv) -> Result<()> {
        for (what, expected, got) in [
            ("context size", self.context_dim, env.context_dim()),
            ("number of parameters", self.num_params, env.num_params()),
        ] {
            if expected != got {
                return Err(AlgoError::DimensionMismatch {
                    what,
                    expected,
                    got,
                });
            }
        }
        Ok(())
    }

    fn contexts(&self, env: &dyn EpisodicBatchEnv, seeds: &[u64]) -> Result<Vec<f64>> {
        let ctx = env.sample_contexts(seeds)?;
        if ctx.len() != seeds.len() {
            return Err(AlgoError::DimensionMismatch {
                what: "number of contexts",
                expected: seeds.len(),
                got: ctx.len(),
            });
        }
        let mut flat = Vec::with_capacity(seeds.len() * self.context_dim);
        for c in &ctx {
            if c.len() != self.context_dim {
                return Err(AlgoError::DimensionMismatch {
                    what: "context size",
                    expected: self.context_dim,
                    got: c.len(),
                });
            }
            flat.extend_from_slice(c);
        }
        Ok(flat)
    }

    fn run(
        &self,
        env: &dyn EpisodicBatchEnv,
        jobs: &[EpisodeJob],
    ) -> Result<(Vec<f64>, EpisodeStats, u64)> {
        let outcomes = env.run_episodes(jobs)?;
        if outcomes.len() != jobs.len() {
            return Err(AlgoError::DimensionMismatch {
                what: "number of episode outcomes",
                expected: jobs.len(),
                got: outcomes.len(),
            });
        }
        let mut stats = EpisodeStats::default();
        let mut steps = 0u64;
        for o in &outcomes {
            stats.add(o.ret, o.steps, o.success, o.invalid, o.unstable, &o.metrics);
            steps += o.steps as u64;
        }
        Ok((outcomes.iter().map(|o| o.ret).collect(), stats, steps))
    }

    /// Step 1: sample `b` contexts, draw parameters from the current policy, run them.
    pub fn sample(&self, env: &dyn EpisodicBatchEnv, i: u64, b: usize) -> Result<Batch> {
        self.check_env(env)?;
        let (cd, np, s) = (self.context_dim, self.num_params, self.seed);
        let seeds: Vec<u64> = (0..b as u64)
            .map(|k| derive_seed(s, i, k, Stream::Context))
            .collect();
        let contexts = self.contexts(env, &seeds)?;
        let policy = inference_copy(&self.policy);
        let dist = policy.forward(tensor2(&contexts, b, cd, &infer_device()));
        let old_mean = to_f64_vec(&dist.mean);
        let old_scale = dist.scale.to_host();
        let mut params = vec![0.0; b * np];
        let mut eps = vec![0.0; np];
        let mut jobs = Vec::with_capacity(b);
        for k in 0..b {
            fill_standard_normal(
                &mut stream_rng(s, i, k as u64, Stream::Exploration),
                &mut eps,
            );
            old_scale.sample_into(
                &old_mean[k * np..(k + 1) * np],
                &eps,
                &mut params[k * np..(k + 1) * np],
            );
            jobs.push(EpisodeJob {
                seed: derive_seed(s, i, k as u64, Stream::Episode),
                context: contexts[k * cd..(k + 1) * cd].to_vec(),
                params: params[k * np..(k + 1) * np].to_vec(),
            });
        }
        let (returns, stats, steps) = self.run(env, &jobs)?;
        for (k, r) in returns.iter().enumerate() {
            check_value(*r, &format!("return of episode {k}"), i)?;
        }
        Ok(Batch {
            contexts,
            params,
            returns,
            old_mean,
            old_scale,
            stats,
            steps,
        })
    }

    /// Steps 2 and 6: the critic's values at sampling time, then its full-batch fit to
    /// the returns; gives the advantages (normalised if asked) and the critic's mean
    /// loss and explained variance.
    pub fn advantages_and_fit_critic(
        &mut self,
        c: &EpisodicConfig,
        critic_clip: f64,
        batch: &Batch,
        i: u64,
    ) -> Result<(Vec<f64>, Option<CriticStats>)> {
        let b = batch.returns.len();
        let mut adv = batch.returns.clone();
        let mut critic_stats = None;
        if let (Some(critic), Some(opt)) = (self.critic.as_mut(), self.critic_opt.as_mut()) {
            let device = train_device();
            let v_old = column(&inference_copy(critic).values(tensor2(
                &batch.contexts,
                b,
                self.context_dim,
                &device.clone().inner(),
            )));
            for (a, v) in adv.iter_mut().zip(&v_old) {
                *a -= v;
            }
            let x = tensor2(&batch.contexts, b, self.context_dim, &device);
            let target = tensor2(&batch.returns, b, 1, &device);
            let v_old_t = tensor2(&v_old, b, 1, &device);
            let mut loss_sum = 0.0;
            for _ in 0..c.epochs_critic {
                let v = critic.values(x.clone());
                let err = (v.clone() - target.clone()).square();
                let loss = if critic_clip > 0.0 {
                    let v_clipped =
                        v_old_t.clone() + (v - v_old_t.clone()).clamp(-critic_clip, critic_clip);
                    err.max_pair((v_clipped - target.clone()).square()).mean()
                } else {
                    err.mean()
                };
                let grads = loss.backward();
                opt.step(critic, &grads, c.lr_critic);
                loss_sum += check_value(scalar(&loss), names::LOSS_CRITIC, i)?;
            }
            check_params(critic, i)?;
            critic_stats = Some((
                loss_sum / c.epochs_critic.max(1) as f64,
                explained_variance(&v_old, &batch.returns),
            ));
        }
        if c.normalize_advantages {
            normalize_advantages(&mut adv);
        }
        Ok((adv, critic_stats))
    }

    /// Counters, charts, critic and policy statistics common to both variants. Call
    /// after the policy update; `losses` are the algorithm's own loss entries.
    pub fn record(
        &mut self,
        name: &'static str,
        i: u64,
        batch: &Batch,
        critic: Option<CriticStats>,
        lr: f64,
    ) -> IterationRecord {
        self.iteration = i;
        self.env_steps += batch.steps;
        self.episodes += batch.returns.len() as u64;
        let mut rec = IterationRecord::new(name, i);
        rec.push(names::ENV_STEPS, self.env_steps as f64);
        rec.push(names::EPISODES, self.episodes as f64);
        batch.stats.write_charts(&mut rec, true);
        rec.push(names::LEARNING_RATE, lr);
        if let Some((loss, ev)) = critic {
            rec.push(names::LOSS_CRITIC, loss);
            rec.push(names::EXPLAINED_VARIANCE, ev);
        }
        rec
    }

    /// KL(new network ‖ sampling policy) per context (mean part) and for the shared
    /// covariance, plus entropy and mean std of the current policy.
    pub fn push_policy_stats(&self, rec: &mut IterationRecord, batch: &Batch) {
        let b = batch.returns.len();
        let np = self.num_params;
        let policy = inference_copy(&self.policy);
        let dist = policy.forward(tensor2(
            &batch.contexts,
            b,
            self.context_dim,
            &infer_device(),
        ));
        let mean = to_f64_vec(&dist.mean);
        let scale = dist.scale.to_host();
        let kl: Vec<f64> = (0..b)
            .map(|k| {
                batch.old_scale.kl_mean_part(
                    &mean[k * np..(k + 1) * np],
                    &batch.old_mean[k * np..(k + 1) * np],
                )
            })
            .collect();
        rec.push(names::ENTROPY, scale.entropy());
        rec.push(names::MEAN_STD, scale.mean_std());
        rec.push(names::KL_MEAN, crate::common::mean(&kl));
        rec.push(names::KL_MEAN_MAX, kl.iter().copied().fold(0.0, f64::max));
        rec.push(names::KL_COV, batch.old_scale.kl_cov_part(&scale));
    }

    /// Appends the timings (`[sampling, critic, update, statistics]`, seconds; the total
    /// is their sum) and the task metrics.
    pub fn finish_record(rec: &mut IterationRecord, batch: &Batch, times: [f64; 4]) {
        let [sampling, critic, update, statistics] = times;
        rec.push(names::TIME_SAMPLING, sampling);
        rec.push(names::TIME_CRITIC, critic);
        rec.push(names::TIME_UPDATE, update);
        rec.push(TIME_STATISTICS, statistics);
        rec.push(names::TIME_TOTAL, sampling + critic + update + statistics);
        batch.stats.metrics.write(rec);
    }

    /// Runs the mean policy (no noise) on `episodes` contexts drawn from `seed`.
    pub fn eval_mean_policy(
        &self,
        env: &dyn EpisodicBatchEnv,
        episodes: usize,
        seed: u64,
    ) -> Result<EvalResult> {
        self.check_env(env)?;
        let (cd, np) = (self.context_dim, self.num_params);
        let seeds: Vec<u64> = (0..episodes as u64)
            .map(|k| derive_seed(seed, 0, k, Stream::Eval))
            .collect();
        let contexts = self.contexts(env, &seeds)?;
        let mean = to_f64_vec(&inference_copy(&self.policy).mean(tensor2(
            &contexts,
            episodes,
            cd,
            &infer_device(),
        )));
        let jobs: Vec<EpisodeJob> = (0..episodes)
            .map(|k| EpisodeJob {
                seed: derive_seed(seed, 1, k as u64, Stream::Eval),
                context: contexts[k * cd..(k + 1) * cd].to_vec(),
                params: mean[k * np..(k + 1) * np].to_vec(),
            })
            .collect();
        let (_, stats, _) = self.run(env, &jobs)?;
        Ok(stats.into_eval())
    }

    pub fn export_state(&self) -> State {
        let mut s = State::default();
        s.push_params(&self.policy);
        s.push_adam("adam.policy", &self.policy_opt, &self.policy);
        if let (Some(c), Some(o)) = (&self.critic, &self.critic_opt) {
            s.push_params(c);
            s.push_adam("adam.critic", o, c);
        }
        s.push_int("iteration", self.iteration);
        s.push_int("env_steps", self.env_steps);
        s.push_int("episodes", self.episodes);
        s
    }

    pub fn import_state(&mut self, r: &StateReader<'_>) -> Result<()> {
        r.load_params(&mut self.policy)?;
        r.load_adam("adam.policy", &mut self.policy_opt, &self.policy)?;
        if let (Some(c), Some(o)) = (self.critic.as_mut(), self.critic_opt.as_mut()) {
            r.load_params(c)?;
            r.load_adam("adam.critic", o, c)?;
        }
        self.iteration = r.int("iteration")?;
        self.env_steps = r.int("env_steps")?;
        self.episodes = r.int("episodes")?;
        Ok(())
    }
}
