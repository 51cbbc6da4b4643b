//! BBRL-PPO: episodic PPO over movement-primitive parameters (the tables' BBRL-PPO
//! column).
//!
//! One iteration:
//! 1. Sample `number_samples` contexts and `w ~ π_old(·|c) = N(μ_old(c), Σ_old)`, run the
//!    black-box episodes, collect the returns `R` (see [`crate::bbrl`]).
//! 2. Advantages `A = R − V_old(c)` with the critic's values at sampling time (or `A = R`
//!    without a critic), normalised over the batch. No discount, no GAE.
//! 3. Critic fit: `epochs_critic` full-batch Adam steps on `mean((V(c) − R)²)` (with the
//!    value clip around `V_old` when `critic_clip > 0`).
//! 4. Policy: `epochs` full-batch Adam steps on the clipped surrogate
//!    `L = −mean(min(ρ A, clip(ρ, 1 − ε, 1 + ε) A)) − c_H H(π)`,
//!    `ρ = exp(log π(w|c) − log π_old(w|c))`, on the unprojected policy.

use std::time::Instant;

use envs::EpisodicBatchEnv;

use crate::bbrl::{Core, SampledBatch};
use crate::checkpoint::{State, StateReader};
use crate::common::{check_params, check_value, column, inference_copy, secs};
use crate::config::BbrlPpoConfig;
use crate::error::Result;
use crate::metrics::{EvalResult, IterationRecord, names};
use crate::policy::GaussianBatch;
use crate::tensor::{infer_device, scalar, tensor2, to_f64_vec, train_device};

/// Name of the algorithm in records and checkpoints.
pub const NAME: &str = "bbrl_ppo";

/// BBRL-PPO's complete training state.
#[derive(Clone, Debug)]
pub struct BbrlPpo {
    cfg: BbrlPpoConfig,
    core: Core,
}

impl BbrlPpo {
    /// A fresh learner for contexts of length `context_dim` and `num_params` parameters.
    pub fn new(
        cfg: BbrlPpoConfig,
        context_dim: usize,
        num_params: usize,
        seed: u64,
    ) -> Result<Self> {
        cfg.validate()?;
        let core = Core::new(&cfg.episodic, context_dim, num_params, seed);
        Ok(Self { cfg, core })
    }

    /// The configuration.
    pub fn config(&self) -> &BbrlPpoConfig {
        &self.cfg
    }

    /// Completed iterations.
    pub fn iteration(&self) -> u64 {
        self.core.iteration
    }

    /// Environment steps so far.
    pub fn env_steps(&self) -> u64 {
        self.core.env_steps
    }

    /// The policy.
    pub fn policy(&self) -> &crate::policy::GaussianPolicy {
        &self.core.policy
    }

    /// Runs one iteration on `env` and returns its metrics: [`Self::sample_batch`], then
    /// [`Self::update`].
    pub fn run_iteration(&mut self, env: &dyn EpisodicBatchEnv) -> Result<IterationRecord> {
        let batch = self.sample_batch(env)?;
        self.update(batch)
    }

    /// Phase 1 of the next iteration: samples its episodes with the current policy and
    /// runs them on `env`. Leaves the learner unchanged.
    pub fn sample_batch(&self, env: &dyn EpisodicBatchEnv) -> Result<SampledBatch> {
        self.core
            .sample_batch(env, self.cfg.episodic.number_samples)
    }

    /// The rest of the iteration on a batch from [`Self::sample_batch`] of this learner
    /// in its current state: critic fit, policy update, statistics.
    pub fn update(&mut self, sampled: SampledBatch) -> Result<IterationRecord> {
        let (i, batch, time_sampling) = self.core.accept(sampled)?;
        let b = self.cfg.episodic.number_samples;
        let (cd, np) = (self.core.context_dim, self.core.num_params);

        // 2./3. Advantages from the values at sampling time, then the critic fit.
        let t_critic = Instant::now();
        let (adv, critic_stats) = self.core.advantages_and_fit_critic(
            &self.cfg.episodic,
            self.cfg.critic_clip,
            &batch,
            i,
        )?;
        let time_critic = secs(t_critic);

        // 4. Policy update: clipped surrogate, full batch.
        let t_update = Instant::now();
        let device = train_device();
        let inner = infer_device();
        let old =
            inference_copy(&self.core.policy).forward(tensor2(&batch.contexts, b, cd, &inner));
        let logp_old = tensor2(
            &column(&old.log_prob(tensor2(&batch.params, b, np, &inner))),
            b,
            1,
            &device,
        );
        let x = tensor2(&batch.contexts, b, cd, &device);
        let w = tensor2(&batch.params, b, np, &device);
        let a = tensor2(&adv, b, 1, &device);
        let eps = self.cfg.ratio_clip;
        let lr = self.cfg.episodic.learning_rate;
        let (mut loss_sum, mut clip_sum) = (0.0, 0.0);
        for _ in 0..self.cfg.episodic.epochs {
            let dist: GaussianBatch = self.core.policy.forward(x.clone());
            let ratio = (dist.log_prob(w.clone()) - logp_old.clone()).exp();
            let surr1 = ratio.clone() * a.clone();
            let surr2 = ratio.clone().clamp(1.0 - eps, 1.0 + eps) * a.clone();
            let mut loss = surr1.min_pair(surr2).mean().neg();
            if self.cfg.episodic.entropy_loss_penalty > 0.0 {
                loss = loss
                    - crate::policy::entropy_tensor(&dist.scale)
                        .mul_scalar(self.cfg.episodic.entropy_loss_penalty);
            }
            let grads = loss.backward();
            self.core.policy_opt.step(&mut self.core.policy, &grads, lr);
            loss_sum += check_value(scalar(&loss), names::LOSS_POLICY, i)?;
            clip_sum += to_f64_vec(&ratio)
                .iter()
                .filter(|r| (*r - 1.0).abs() > eps)
                .count() as f64
                / b as f64;
        }
        check_params(&self.core.policy, i)?;
        let time_update = secs(t_update);
        let t_stats = Instant::now();

        let epochs = self.cfg.episodic.epochs.max(1) as f64;
        let mut rec = self.core.record(NAME, i, &batch, critic_stats, lr);
        rec.push(names::LOSS_POLICY, loss_sum / epochs);
        rec.push(names::CLIP_FRACTION, clip_sum / epochs);
        self.core.push_policy_stats(&mut rec, &batch);
        let times = [time_sampling, time_critic, time_update, secs(t_stats)];
        Core::finish_record(&mut rec, &batch, times);
        Ok(rec)
    }

    /// Runs the mean policy (no noise) on `episodes` contexts drawn from `seed`.
    pub fn eval_mean_policy(
        &self,
        env: &dyn EpisodicBatchEnv,
        episodes: usize,
        seed: u64,
    ) -> Result<EvalResult> {
        self.core.eval_mean_policy(env, episodes, seed)
    }

    /// Everything needed to continue this run bit-identically.
    pub fn export_state(&self) -> State {
        self.core.export_state()
    }

    /// Restores a state written by [`Self::export_state`] for the same configuration.
    pub fn import_state(&mut self, r: &StateReader<'_>) -> Result<()> {
        self.core.import_state(r)
    }
}
