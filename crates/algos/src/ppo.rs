//! Step-based PPO (the tables' PPO baseline), written out top to bottom.
//!
//! One iteration:
//! 1. Reset every environment copy (seed from (s, i)) and run `number_samples /
//!    num_envs` steps per copy with `a ~ N(μ(o), diag σ²)`, the noise of copy k drawn
//!    from the stream (s, i, k). Observations are normalised with running statistics
//!    (updated with every batch the policy acts on) and clipped; rewards are divided by
//!    the running std of the discounted return and clipped.
//! 2. Values `V(o)` of every visited observation; at a time-limit truncation the step
//!    reward gets `+ γ V(o_T)` and the episode is treated as ended (the bootstrap the
//!    specification asks for); the iteration's last observation bootstraps the GAE.
//! 3. GAE(γ, λ): `δ_t = r_t + γ V(o_{t+1}) (1 − d_t) − V(o_t)`,
//!    `A_t = δ_t + γ λ (1 − d_t) A_{t+1}`, value targets `R_t = A_t + V(o_t)`;
//!    advantages normalised over the whole batch.
//! 4. Policy: `epochs` passes over `number_minibatches` shuffled minibatches (shuffle
//!    keyed by (s, i, epoch)) of
//!    `L = −mean(min(ρ A, clip(ρ, 1 − ε, 1 + ε) A)) − c_H H`, `ρ = exp(log π(a|o) −
//!    log π_old(a|o))`, Adam. Each minibatch's gradient is the sum, in shard order, of
//!    the gradients of its [`crate::shard::SHARDS`] row shards, computed in parallel
//!    (the critic's too).
//! 5. Critic: `epochs_critic` passes of `mean(max((V − R)², (V_old + clip(V − V_old, ±c)
//!    − R)²))` (plain squared error when the clip is 0), its own Adam and learning rate.
//!
//! Every iteration starts fresh episodes, so an iteration depends only on the weights,
//! the normalisers and (s, i): this is what makes a resumed run bit-identical without
//! saving simulator state. With the defaults (160 copies × 100 steps for 100-step box
//! pushing) an iteration is exactly one episode per copy, as in a continuous rollout.

use std::time::Instant;

use burn::tensor::Device;
use envs::{StepOutcome, VecEnv};

use crate::checkpoint::{State, StateReader};
use crate::common::{
    check_params, check_value, column, explained_variance, gather_rows, inference_copy,
    normalize_advantages, secs,
};
use crate::config::PpoConfig;
use crate::error::{AlgoError, Result};
use crate::metrics::{EpisodeStats, EvalResult, IterationRecord, names};
use crate::normalize::{RewardScaler, RunningMeanStd};
use crate::optim::Adam;
use crate::policy::{CovarianceKind, Critic, GaussianPolicy, HostScale};
use crate::rng::{Stream, derive_seed, fill_standard_normal, permutation, stream_rng};
use crate::shard::{SHARDS, sharded_gradients};
use crate::tensor::{tensor2, to_f64_vec, train_device};

/// Name of the algorithm in records and checkpoints.
pub const NAME: &str = "ppo";

/// PPO's complete training state.
#[derive(Clone, Debug)]
pub struct Ppo {
    cfg: PpoConfig,
    seed: u64,
    obs_dim: usize,
    act_dim: usize,
    policy: GaussianPolicy,
    critic: Critic,
    policy_opt: Adam,
    critic_opt: Adam,
    obs_norm: RunningMeanStd,
    reward_scaler: RewardScaler,
    iteration: u64,
    env_steps: u64,
    episodes: u64,
}

/// Success flag and task metrics at the end of an evaluation episode.
type EpisodeEnd = (bool, Vec<(&'static str, f64)>);

/// What one rollout collected (all buffers `[T, N, ·]` flattened time-major).
struct Rollout {
    obs: Vec<f64>,
    actions: Vec<f64>,
    rewards: Vec<f64>,
    dones: Vec<bool>,
    last_obs: Vec<f64>,
    /// (flat index t·N + k, normalised final observation) of each time-limit truncation.
    truncations: Vec<(usize, Vec<f64>)>,
    stats: EpisodeStats,
}

/// `export_state` / `import_state` of a step-based learner (PPO, NDP): its policy and
/// critic parameters, their Adam moments, the observation normaliser and reward scaler,
/// and the iteration, step and episode counters. The learner has fields of these names
/// (`policy`, `critic`, `policy_opt`, `critic_opt`, `obs_norm`, `reward_scaler`,
/// `obs_dim`, `iteration`, `env_steps`, `episodes`).
macro_rules! step_learner_state {
    () => {
        /// Everything needed to continue this run bit-identically.
        pub fn export_state(&self) -> $crate::checkpoint::State {
            let mut s = $crate::checkpoint::State::default();
            s.push_params(&self.policy);
            s.push_params(&self.critic);
            s.push_adam("adam.policy", &self.policy_opt, &self.policy);
            s.push_adam("adam.critic", &self.critic_opt, &self.critic);
            $crate::ppo::push_normalizers(&mut s, &self.obs_norm, &self.reward_scaler);
            s.push_int("iteration", self.iteration);
            s.push_int("env_steps", self.env_steps);
            s.push_int("episodes", self.episodes);
            s
        }

        /// Restores a state written by [`Self::export_state`] for the same configuration.
        pub fn import_state(
            &mut self,
            r: &$crate::checkpoint::StateReader<'_>,
        ) -> $crate::Result<()> {
            r.load_params(&mut self.policy)?;
            r.load_params(&mut self.critic)?;
            r.load_adam("adam.policy", &mut self.policy_opt, &self.policy)?;
            r.load_adam("adam.critic", &mut self.critic_opt, &self.critic)?;
            $crate::ppo::load_normalizers(
                r,
                &mut self.obs_norm,
                &mut self.reward_scaler,
                self.obs_dim,
            )?;
            self.iteration = r.int("iteration")?;
            self.env_steps = r.int("env_steps")?;
            self.episodes = r.int("episodes")?;
            Ok(())
        }
    };
}
pub(crate) use step_learner_state;

impl Ppo {
    /// A fresh learner for a task with `obs_dim` observations and `act_dim` actions.
    pub fn new(cfg: PpoConfig, obs_dim: usize, act_dim: usize, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let device = train_device();
        let mut rng = stream_rng(seed, 0, 0, Stream::Init);
        let policy = GaussianPolicy::new(
            obs_dim,
            act_dim,
            &cfg.hidden_layers_policy,
            cfg.hidden_activation,
            cfg.initial_std,
            CovarianceKind::Diagonal,
            &mut rng,
            &device,
        );
        let critic = Critic::new(
            obs_dim,
            &cfg.hidden_layers_critic,
            cfg.hidden_activation,
            &mut rng,
            &device,
        );
        let policy_opt = Adam::new(&policy, cfg.adam_epsilon);
        let critic_opt = Adam::new(&critic, cfg.adam_epsilon);
        Ok(Self {
            obs_norm: RunningMeanStd::new(obs_dim),
            reward_scaler: RewardScaler::new(cfg.num_envs),
            cfg,
            seed,
            obs_dim,
            act_dim,
            policy,
            critic,
            policy_opt,
            critic_opt,
            iteration: 0,
            env_steps: 0,
            episodes: 0,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// Completed iterations.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Environment steps so far.
    pub fn env_steps(&self) -> u64 {
        self.env_steps
    }

    /// The policy.
    pub fn policy(&self) -> &GaussianPolicy {
        &self.policy
    }

    fn check_env(&self, env: &dyn VecEnv) -> Result<()> {
        check_step_env(env, self.obs_dim, self.act_dim, self.cfg.num_envs)
    }

    /// Normalises (and clips) a batch of raw observations with the current statistics.
    fn normalized(&self, raw: &[f64]) -> Vec<f64> {
        let mut x = raw.to_vec();
        if self.cfg.normalize_observations {
            self.obs_norm.normalize(&mut x, self.cfg.clip_observations);
        }
        x
    }

    /// Step 1: the rollout.
    fn rollout(&mut self, env: &mut dyn VecEnv, i: u64, device: &Device) -> Result<Rollout> {
        let (n, od, ad) = (self.cfg.num_envs, self.obs_dim, self.act_dim);
        let steps = self.cfg.number_samples / n;
        let policy = inference_copy(&self.policy);
        let HostScale::Diag(std) = policy.scale().to_host() else {
            unreachable!("PPO's policy is diagonal")
        };
        let mut noise_rngs: Vec<_> = (0..n as u64)
            .map(|k| stream_rng(self.seed, i, k, Stream::Exploration))
            .collect();

        let mut raw = vec![0.0; n * od];
        env.reset_all(derive_seed(self.seed, i, 0, Stream::EnvReset), &mut raw)?;
        self.reward_scaler.reset_returns();

        let mut r = Rollout {
            obs: Vec::with_capacity(steps * n * od),
            actions: Vec::with_capacity(steps * n * ad),
            rewards: Vec::with_capacity(steps * n),
            dones: Vec::with_capacity(steps * n),
            last_obs: Vec::new(),
            truncations: Vec::new(),
            stats: EpisodeStats::default(),
        };
        let mut final_obs = vec![0.0; n * od];
        let mut outcomes = vec![StepOutcome::default(); n];
        let mut ep_return = vec![0.0; n];
        let mut ep_len = vec![0usize; n];
        let mut ep_unstable = vec![false; n];
        let mut eps = vec![0.0; ad];
        let mut actions = vec![0.0; n * ad];
        for t in 0..steps {
            if self.cfg.normalize_observations {
                self.obs_norm.update(&raw, n);
            }
            let obs = self.normalized(&raw);
            let mean = to_f64_vec(&policy.mean(tensor2(&obs, n, od, device)));
            for k in 0..n {
                fill_standard_normal(&mut noise_rngs[k], &mut eps);
                for j in 0..ad {
                    actions[k * ad + j] = mean[k * ad + j] + std[j] * eps[j];
                }
            }
            env.step_all(&actions, &mut raw, &mut final_obs, &mut outcomes)?;
            let mut rewards: Vec<f64> = outcomes.iter().map(|o| o.reward).collect();
            let dones: Vec<bool> = outcomes
                .iter()
                .map(|o| o.terminated || o.truncated)
                .collect();
            for (k, o) in outcomes.iter().enumerate() {
                ep_return[k] += o.reward;
                ep_len[k] += 1;
                ep_unstable[k] |= o.unstable;
                if dones[k] {
                    r.stats.add(
                        ep_return[k],
                        ep_len[k],
                        o.success,
                        false,
                        ep_unstable[k],
                        &o.metrics,
                    );
                    ep_return[k] = 0.0;
                    ep_len[k] = 0;
                    ep_unstable[k] = false;
                }
                if o.truncated && !o.terminated {
                    r.truncations
                        .push((t * n + k, self.normalized(&final_obs[k * od..(k + 1) * od])));
                }
            }
            if self.cfg.normalize_rewards {
                self.reward_scaler.scale(
                    &mut rewards,
                    &dones,
                    self.cfg.discount,
                    self.cfg.clip_rewards,
                );
            }
            r.obs.extend_from_slice(&obs);
            r.actions.extend_from_slice(&actions);
            r.rewards.extend_from_slice(&rewards);
            r.dones.extend_from_slice(&dones);
        }
        r.last_obs = self.normalized(&raw);
        Ok(r)
    }

    /// The sampling phase of the next [`Self::run_iteration`] alone, for benches that
    /// replay its controls: one rollout with the current policy (the observation
    /// normaliser and the reward scaler advance as in the iteration; the iteration counter
    /// does not). Returns the seed the copies were reset with
    /// ([`VecEnv::reset_all`]'s `seed`) and the actions sent to the environment,
    /// `[step][copy][action]` flattened.
    pub fn sample_actions(&mut self, env: &mut dyn VecEnv) -> Result<(u64, Vec<f64>)> {
        self.check_env(env)?;
        let i = self.iteration + 1;
        let ro = self.rollout(env, i, &train_device().inner())?;
        Ok((derive_seed(self.seed, i, 0, Stream::EnvReset), ro.actions))
    }

    /// Runs one iteration on `env` and returns its metrics.
    pub fn run_iteration(&mut self, env: &mut dyn VecEnv) -> Result<IterationRecord> {
        self.check_env(env)?;
        let i = self.iteration + 1;
        let t_start = Instant::now();
        let device = train_device();
        let inner = device.clone().inner();
        let (n, od, ad) = (self.cfg.num_envs, self.obs_dim, self.act_dim);
        let steps = self.cfg.number_samples / n;
        let batch = steps * n;

        // 1. Rollout.
        let mut ro = self.rollout(env, i, &inner)?;
        for (idx, &ret) in ro.stats.returns.iter().enumerate() {
            check_value(ret, &format!("return of episode {idx}"), i)?;
        }
        let time_sampling = secs(t_start);

        // 2. Values, old log-probabilities and old means at sampling time.
        let t_update = Instant::now();
        let old_policy = inference_copy(&self.policy);
        let critic0 = inference_copy(&self.critic);
        let obs_t = tensor2(&ro.obs, batch, od, &inner);
        let act_t = tensor2(&ro.actions, batch, ad, &inner);
        let old_dist = old_policy.forward(obs_t.clone());
        let old_logp = column(&old_dist.log_prob(act_t));
        let old_mean = to_f64_vec(&old_dist.mean);
        let old_scale = old_dist.scale.to_host();
        let values = column(&critic0.values(obs_t));
        let last_values = column(&critic0.values(tensor2(&ro.last_obs, n, od, &inner)));
        if !ro.truncations.is_empty() {
            let fin: Vec<f64> = ro
                .truncations
                .iter()
                .flat_map(|(_, o)| o.iter().copied())
                .collect();
            let v_fin = column(&critic0.values(tensor2(&fin, ro.truncations.len(), od, &inner)));
            for ((idx, _), v) in ro.truncations.iter().zip(v_fin) {
                ro.rewards[*idx] += self.cfg.discount * v;
            }
        }

        // 3. GAE and value targets.
        let (gamma, lambda) = (self.cfg.discount, self.cfg.gae_lambda);
        let mut adv = gae(&ro.rewards, &values, &ro.dones, &last_values, gamma, lambda);
        let returns: Vec<f64> = adv.iter().zip(&values).map(|(a, v)| a + v).collect();
        if self.cfg.normalize_advantages {
            normalize_advantages(&mut adv);
        }

        // 4. Policy update.
        let frac = self.cfg.lr_frac(i);
        let lr = self.cfg.learning_rate * frac;
        let mb = batch / self.cfg.number_minibatches;
        let eps = self.cfg.ratio_clip;
        let (mut loss_sum, mut clip_sum, mut steps_done) = (0.0, 0.0, 0usize);
        for epoch in 0..self.cfg.epochs {
            let perm = permutation(
                &mut stream_rng(self.seed, i, epoch as u64, Stream::Minibatch),
                batch,
            );
            for chunk in perm.chunks(mb) {
                // The minibatch mean as the sum of its shards' sums over `mb`; the
                // entropy term (one per minibatch) weighted by the shard's share of rows.
                let sharded = sharded_gradients(&self.policy, mb, SHARDS, |policy, range| {
                    let rows = &chunk[range];
                    let n = rows.len();
                    let obs = tensor2(&gather_rows(&ro.obs, od, rows), n, od, &device);
                    let act = tensor2(&gather_rows(&ro.actions, ad, rows), n, ad, &device);
                    let logp_old = tensor2(&gather_rows(&old_logp, 1, rows), n, 1, &device);
                    let a = tensor2(&gather_rows(&adv, 1, rows), n, 1, &device);
                    let dist = policy.forward(obs);
                    let ratio = (dist.log_prob(act) - logp_old).exp();
                    let surr1 = ratio.clone() * a.clone();
                    let surr2 = ratio.clone().clamp(1.0 - eps, 1.0 + eps) * a;
                    let mut loss = surr1.min_pair(surr2).sum().div_scalar(mb as f64).neg();
                    if self.cfg.entropy_loss_penalty > 0.0 {
                        loss = loss
                            - crate::policy::entropy_tensor(&dist.scale)
                                .mul_scalar(self.cfg.entropy_loss_penalty * n as f64 / mb as f64);
                    }
                    let clipped = to_f64_vec(&ratio)
                        .iter()
                        .filter(|x| (*x - 1.0).abs() > eps)
                        .count();
                    (loss, clipped)
                });
                loss_sum += check_value(sharded.loss, names::LOSS_POLICY, i)?;
                self.policy_opt
                    .step_with(&mut self.policy, sharded.grads, lr);
                clip_sum += sharded.aux.iter().sum::<usize>() as f64 / mb as f64;
                steps_done += 1;
            }
        }
        check_params(&self.policy, i)?;
        let time_policy = secs(t_update);

        // 5. Critic update.
        let t_critic = Instant::now();
        let lr_critic = self.cfg.lr_critic * frac;
        let (critic_sum, critic_steps) = fit_critic(
            &mut self.critic,
            &mut self.critic_opt,
            &self.cfg,
            self.seed,
            i,
            &ro.obs,
            od,
            &returns,
            &values,
            mb,
            lr_critic,
        )?;
        check_params(&self.critic, i)?;
        let time_critic = secs(t_critic);

        // Statistics of the new policy against the sampling policy.
        let new_policy = inference_copy(&self.policy);
        let new_mean = to_f64_vec(&new_policy.mean(tensor2(&ro.obs, batch, od, &inner)));
        let new_scale = new_policy.scale().to_host();
        let kl_means: Vec<f64> = (0..batch)
            .map(|b| {
                old_scale.kl_mean_part(
                    &new_mean[b * ad..(b + 1) * ad],
                    &old_mean[b * ad..(b + 1) * ad],
                )
            })
            .collect();

        self.iteration = i;
        self.env_steps += batch as u64;
        self.episodes += ro.stats.count() as u64;

        let mut rec = IterationRecord::new(NAME, i);
        rec.push(names::ENV_STEPS, self.env_steps as f64);
        rec.push(names::EPISODES, self.episodes as f64);
        ro.stats.write_charts(&mut rec, false);
        rec.push(names::LEARNING_RATE, lr);
        rec.push(names::LOSS_POLICY, loss_sum / steps_done as f64);
        rec.push(names::LOSS_CRITIC, critic_sum / critic_steps as f64);
        rec.push(names::CLIP_FRACTION, clip_sum / steps_done as f64);
        rec.push(
            names::EXPLAINED_VARIANCE,
            explained_variance(&values, &returns),
        );
        rec.push(names::ENTROPY, new_scale.entropy());
        rec.push(names::MEAN_STD, new_scale.mean_std());
        rec.push(names::KL_MEAN, crate::common::mean(&kl_means));
        rec.push(
            names::KL_MEAN_MAX,
            kl_means.iter().copied().fold(0.0, f64::max),
        );
        rec.push(names::KL_COV, old_scale.kl_cov_part(&new_scale));
        rec.push(names::TIME_SAMPLING, time_sampling);
        rec.push(names::TIME_UPDATE, time_policy);
        rec.push(names::TIME_CRITIC, time_critic);
        rec.push(names::TIME_TOTAL, secs(t_start));
        ro.stats.metrics.write(&mut rec);
        Ok(rec)
    }

    /// Evaluates the mean action (no noise) with the frozen observation normaliser on
    /// the first `episodes` episodes: rounds of one episode per environment copy, the
    /// copies reset with seeds from (`seed`, round); within a round episodes are taken
    /// in copy order.
    pub fn eval_mean_policy(
        &self,
        env: &mut dyn VecEnv,
        episodes: usize,
        seed: u64,
    ) -> Result<EvalResult> {
        self.check_env(env)?;
        let (n, od) = (self.cfg.num_envs, self.obs_dim);
        let device = train_device().inner();
        let policy = inference_copy(&self.policy);
        eval_rounds(
            env,
            episodes,
            seed,
            &mut |_| Ok(()),
            &mut |_, raw, actions| {
                let obs = self.normalized(raw);
                actions.copy_from_slice(&to_f64_vec(&policy.mean(tensor2(&obs, n, od, &device))));
                Ok(())
            },
        )
    }

    step_learner_state!();
}

/// Checks a step-based environment batch against a learner's dimensions.
pub(crate) fn check_step_env(
    env: &dyn VecEnv,
    obs_dim: usize,
    act_dim: usize,
    num_envs: usize,
) -> Result<()> {
    let spec = env.spec();
    let dims = [
        ("observation size", obs_dim, spec.obs_dim),
        ("action size", act_dim, spec.act_dim),
        ("number of environment copies", num_envs, env.num_envs()),
    ];
    for (what, expected, got) in dims {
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

/// Step 5 of PPO (and NDP): `epochs_critic` passes over shuffled chunks of `chunk` rows
/// (shuffle keyed by (s, i, epochs + epoch)) of the value loss against `returns`, with
/// the value clip around `values` (the sampling-time values) when `critic_clip > 0`.
/// Returns the summed loss and the number of gradient steps.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_critic(
    critic: &mut Critic,
    opt: &mut Adam,
    cfg: &PpoConfig,
    seed: u64,
    i: u64,
    obs: &[f64],
    od: usize,
    returns: &[f64],
    values: &[f64],
    chunk: usize,
    lr_critic: f64,
) -> Result<(f64, usize)> {
    let device = train_device();
    let rows = returns.len();
    let clip = cfg.critic_clip;
    let (mut critic_sum, mut critic_steps) = (0.0, 0usize);
    for epoch in 0..cfg.epochs_critic {
        let key = (cfg.epochs + epoch) as u64;
        let perm = permutation(&mut stream_rng(seed, i, key, Stream::Minibatch), rows);
        for idx in perm.chunks(chunk) {
            let mb = idx.len();
            // The minibatch mean as the sum of its shards' sums over `mb`.
            let sharded = sharded_gradients(critic, mb, SHARDS, |critic, range| {
                let rows = &idx[range];
                let n = rows.len();
                let obs = tensor2(&gather_rows(obs, od, rows), n, od, &device);
                let target = tensor2(&gather_rows(returns, 1, rows), n, 1, &device);
                let v = critic.values(obs);
                let err = (v.clone() - target.clone()).square();
                let per_row = if clip > 0.0 {
                    let v_old = tensor2(&gather_rows(values, 1, rows), n, 1, &device);
                    let v_clipped = v_old.clone() + (v - v_old).clamp(-clip, clip);
                    err.max_pair((v_clipped - target).square())
                } else {
                    err
                };
                (per_row.sum().div_scalar(mb as f64), ())
            });
            critic_sum += check_value(sharded.loss, names::LOSS_CRITIC, i)?;
            opt.step_with(critic, sharded.grads, lr_critic);
            critic_steps += 1;
        }
    }
    Ok((critic_sum, critic_steps))
}

/// Running observation statistics and reward scaler into a checkpoint state.
pub(crate) fn push_normalizers(s: &mut State, obs: &RunningMeanStd, rewards: &RewardScaler) {
    s.push_f64("obs_norm.mean", obs.mean.clone());
    s.push_f64("obs_norm.var", obs.var.clone());
    s.push_f64("obs_norm.count", vec![obs.count]);
    s.push_f64("reward_norm.mean", rewards.stats.mean.clone());
    s.push_f64("reward_norm.var", rewards.stats.var.clone());
    s.push_f64("reward_norm.count", vec![rewards.stats.count]);
}

/// The inverse of [`push_normalizers`].
pub(crate) fn load_normalizers(
    r: &StateReader<'_>,
    obs: &mut RunningMeanStd,
    rewards: &mut RewardScaler,
    obs_dim: usize,
) -> Result<()> {
    obs.mean = r.f64("obs_norm.mean", obs_dim)?;
    obs.var = r.f64("obs_norm.var", obs_dim)?;
    obs.count = r.f64("obs_norm.count", 1)?[0];
    rewards.stats.mean = r.f64("reward_norm.mean", 1)?;
    rewards.stats.var = r.f64("reward_norm.var", 1)?;
    rewards.stats.count = r.f64("reward_norm.count", 1)?[0];
    Ok(())
}

/// A deterministic step-based policy for [`eval_rounds`]: `(env, raw_obs, actions)`.
pub(crate) type StepActor<'a> = dyn FnMut(&dyn VecEnv, &[f64], &mut [f64]) -> Result<()> + 'a;

/// Evaluation rounds of a deterministic step-based policy: one episode per copy per
/// round, the copies reset with seeds from (`seed`, round); within a round episodes are
/// taken in copy order, until `episodes` have finished. `act(raw_obs, actions)` fills
/// the actions of every copy; `act` is told of each round's reset through `reset`.
pub(crate) fn eval_rounds(
    env: &mut dyn VecEnv,
    episodes: usize,
    seed: u64,
    reset: &mut dyn FnMut(&dyn VecEnv) -> Result<()>,
    act: &mut StepActor<'_>,
) -> Result<EvalResult> {
    let (n, od, ad) = (env.num_envs(), env.spec().obs_dim, env.spec().act_dim);
    let mut stats = EpisodeStats::default();
    let max_steps = env.spec().max_steps;
    let mut round = 0u64;
    let mut actions = vec![0.0; n * ad];
    while stats.count() < episodes {
        let mut raw = vec![0.0; n * od];
        env.reset_all(derive_seed(seed, round, 0, Stream::Eval), &mut raw)?;
        reset(env)?;
        let mut final_obs = vec![0.0; n * od];
        let mut outcomes = vec![StepOutcome::default(); n];
        let mut ret = vec![0.0; n];
        let mut len = vec![0usize; n];
        let mut unstable = vec![false; n];
        let mut ended: Vec<Option<EpisodeEnd>> = vec![None; n];
        for _ in 0..max_steps {
            act(env, &raw, &mut actions)?;
            env.step_all(&actions, &mut raw, &mut final_obs, &mut outcomes)?;
            for (k, o) in outcomes.iter().enumerate() {
                if ended[k].is_some() {
                    continue;
                }
                ret[k] += o.reward;
                len[k] += 1;
                unstable[k] |= o.unstable;
                if o.terminated || o.truncated {
                    ended[k] = Some((o.success, o.metrics.clone()));
                }
            }
            if ended.iter().all(Option::is_some) {
                break;
            }
        }
        let before = stats.count();
        for k in 0..n {
            if stats.count() == episodes {
                break;
            }
            if let Some((success, metrics)) = &ended[k] {
                stats.add(ret[k], len[k], *success, false, unstable[k], metrics);
            }
        }
        round += 1;
        if stats.count() == before {
            // No copy finished within the horizon (a task breaking the truncation
            // contract): report what there is rather than loop forever.
            break;
        }
    }
    Ok(stats.into_eval())
}

/// Generalised advantage estimation over time-major `[T, N]` buffers:
/// `δ_t = r_t + γ V_{t+1} (1 − d_t) − V_t`, `A_t = δ_t + γ λ (1 − d_t) A_{t+1}`, with
/// `V_T = last_values` (the observation after the last step) and `d_t` = the episode
/// ended at step t (truncations already carry their bootstrap in `r_t`).
pub fn gae(
    rewards: &[f64],
    values: &[f64],
    dones: &[bool],
    last_values: &[f64],
    gamma: f64,
    lambda: f64,
) -> Vec<f64> {
    let n = last_values.len();
    let steps = rewards.len() / n;
    let mut adv = vec![0.0; rewards.len()];
    for (k, &last_value) in last_values.iter().enumerate() {
        let mut next_adv = 0.0;
        for t in (0..steps).rev() {
            let idx = t * n + k;
            let not_done = if dones[idx] { 0.0 } else { 1.0 };
            let next_value = if t + 1 == steps {
                last_value
            } else {
                values[idx + n]
            };
            let delta = rewards[idx] + gamma * next_value * not_done - values[idx];
            next_adv = delta + gamma * lambda * not_done * next_adv;
            adv[idx] = next_adv;
        }
    }
    adv
}

#[cfg(test)]
mod tests {
    use super::*;

    /// GAE against its definition as a discounted sum of TD errors within an episode:
    /// `A_t = Σ_l (γλ)^l δ_{t+l}`, stopping after the step that ends the episode.
    #[test]
    fn gae_equals_the_discounted_sum_of_td_errors() {
        const TOL: f64 = 1e-12;
        let (steps, n, gamma, lambda) = (9usize, 3usize, 0.9, 0.8);
        let f = |i: usize| ((i * 7919) % 13) as f64 / 13.0 - 0.4;
        let rewards: Vec<f64> = (0..steps * n).map(f).collect();
        let values: Vec<f64> = (0..steps * n).map(|i| f(i + 5) * 2.0).collect();
        let dones: Vec<bool> = (0..steps * n).map(|i| i % 7 == 3).collect();
        let last: Vec<f64> = (0..n).map(|k| f(k + 11)).collect();
        let adv = gae(&rewards, &values, &dones, &last, gamma, lambda);
        let v_next = |t: usize, k: usize| {
            if t + 1 == steps {
                last[k]
            } else {
                values[(t + 1) * n + k]
            }
        };
        let delta = |t: usize, k: usize| {
            let nd = if dones[t * n + k] { 0.0 } else { 1.0 };
            rewards[t * n + k] + gamma * v_next(t, k) * nd - values[t * n + k]
        };
        let mut worst = 0.0f64;
        for k in 0..n {
            for t in 0..steps {
                let mut expect = 0.0;
                let mut w = 1.0;
                for u in t..steps {
                    expect += w * delta(u, k);
                    if dones[u * n + k] {
                        break;
                    }
                    w *= gamma * lambda;
                }
                worst = worst.max((adv[t * n + k] - expect).abs());
            }
        }
        assert!(worst < TOL, "largest GAE error {worst:e}");
    }
}
