//! BBRL-TRPL: episodic policy search through a differentiable trust-region projection
//! (the tables' BBRL-TRPL column, the paper's method).
//!
//! One iteration:
//! 1. Sample `number_samples` contexts and `w ~ π_old(·|c) = N(μ_old(c), Σ_old)`, run the
//!    black-box episodes, collect the returns `R` (see [`crate::bbrl`]).
//! 2. Advantages `A = R − V_old(c)` with the critic's values at sampling time (or `A = R`
//!    without a critic), normalised over the batch. No discount, no GAE.
//! 3. Critic fit: `epochs_critic` full-batch Adam steps on `mean((V(c) − R)²)`.
//! 4. Policy: `epochs` full-batch Adam steps. Each step predicts `(μ(c), Σ)`, projects
//!    it per context onto the trust region around `(μ_old(c), Σ_old)` (`trpl-core`,
//!    ε_μ / ε_Σ, f64 inside, analytic backward), and minimises
//!    `L = −mean(exp(log π̃(w|c) − log π_old(w|c)) · A) − c_H H(π̃)
//!         + α_TR · mean_c D(π(·|c) ‖ stopgrad π̃(·|c))`,
//!    where `D` is the projection's own divergence; the covariance is shared by all
//!    contexts, so only the mean part of `D` enters (with the projected covariance).
//!    No ratio clipping.
//! 5. After the last step: project the final prediction once more and set the
//!    covariance parameter to the projected covariance, so the next iteration samples
//!    from inside the trust region. The bounds this projection satisfies, per context,
//!    are part of the record (`policy/bound_*`).

use std::time::Instant;

use burn::tensor::Tensor;
use envs::EpisodicBatchEnv;
use trpl_core::burn_ops;
use trpl_core::{ProjectionConfig, TrplError};

use crate::bbrl::{Core, SampledBatch};
use crate::checkpoint::{State, StateReader};
use crate::common::{check_params, check_value, column, inference_copy, secs};
use crate::config::BbrlTrplConfig;
use crate::error::{AlgoError, Result};
use crate::metrics::{EvalResult, IterationRecord, names};
use crate::policy::{GaussianBatch, HostScale, Scale, entropy_tensor};
use crate::tensor::{infer_device, scalar, tensor2, to_f64_vec, train_device};

/// Name of the algorithm in records and checkpoints.
pub const NAME: &str = "bbrl_trpl";

/// Largest mean part over the batch of the projection's divergence between the final
/// projected policy and the sampling policy.
pub const BOUND_MEAN_MAX: &str = "policy/bound_mean_max";
/// Covariance part of the projection's divergence between the final projected policy and
/// the sampling policy (the covariance is shared).
pub const BOUND_COV: &str = "policy/bound_cov";
/// Fraction of the batch whose mean the final projection moved.
pub const PROJECTED_MEAN_FRACTION: &str = "policy/projected_mean_fraction";
/// 1 if the final projection moved the covariance, else 0.
pub const PROJECTED_COV: &str = "policy/projected_cov";

/// BBRL-TRPL's complete training state.
#[derive(Clone, Debug)]
pub struct BbrlTrpl {
    cfg: BbrlTrplConfig,
    core: Core,
}

/// Projects `dist` onto the trust region around `old` (shared covariances).
fn project(
    cfg: &ProjectionConfig,
    dist: &GaussianBatch,
    old: &GaussianBatch,
    i: u64,
) -> Result<(GaussianBatch, trpl_core::ProjectionStats)> {
    let err = |source: TrplError| match source {
        TrplError::NonFinite { field, .. } => AlgoError::NonFinite {
            iteration: i,
            quantity: format!("projection input `{field}`"),
        },
        source => AlgoError::Projection {
            iteration: i,
            source,
        },
    };
    match (&dist.scale, &old.scale) {
        (Scale::Diag(std), Scale::Diag(old_std)) => {
            let (mean, std, stats) = burn_ops::project_diag_with_stats(
                cfg,
                dist.mean.clone(),
                std.clone(),
                old.mean.clone(),
                old_std.clone(),
            )
            .map_err(err)?;
            Ok((
                GaussianBatch {
                    mean,
                    scale: Scale::Diag(std),
                },
                stats,
            ))
        }
        (Scale::Chol(l), Scale::Chol(old_l)) => {
            let d = l.dims()[0];
            let (mean, chol, stats) = burn_ops::project_full_with_stats(
                cfg,
                dist.mean.clone(),
                l.clone().reshape([1, d, d]),
                old.mean.clone(),
                old_l.clone().reshape([1, d, d]),
            )
            .map_err(err)?;
            Ok((
                GaussianBatch {
                    mean,
                    scale: Scale::Chol(chol.reshape([d, d])),
                },
                stats,
            ))
        }
        _ => unreachable!("the sampling policy and the policy share the parametrisation"),
    }
}

/// `mean_c D(π(·|c) ‖ stopgrad π̃(·|c))` for a shared covariance: the mean part only.
fn trust_region_loss(
    cfg: &ProjectionConfig,
    dist: &GaussianBatch,
    proj: &GaussianBatch,
) -> Tensor<1> {
    match (&dist.scale, &proj.scale) {
        (Scale::Diag(std), Scale::Diag(pstd)) => burn_ops::trust_region_loss_diag(
            cfg,
            dist.mean.clone(),
            std.clone(),
            proj.mean.clone(),
            pstd.clone(),
            false,
        ),
        (Scale::Chol(l), Scale::Chol(pl)) => {
            let d = l.dims()[0];
            burn_ops::trust_region_loss_full(
                cfg,
                dist.mean.clone(),
                l.clone().reshape([1, d, d]),
                proj.mean.clone().detach(),
                pl.clone().detach().reshape([1, d, d]),
                false,
            )
        }
        _ => unreachable!("the projection keeps the parametrisation"),
    }
}

impl BbrlTrpl {
    /// A fresh learner for contexts of length `context_dim` and `num_params` parameters.
    pub fn new(
        cfg: BbrlTrplConfig,
        context_dim: usize,
        num_params: usize,
        seed: u64,
    ) -> Result<Self> {
        cfg.validate()?;
        let core = Core::new(&cfg.episodic, context_dim, num_params, seed);
        Ok(Self { cfg, core })
    }

    /// The configuration.
    pub fn config(&self) -> &BbrlTrplConfig {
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
        let proj_cfg = self.cfg.projection_config();

        // 2./3. Advantages from the values at sampling time, then the critic fit.
        let t_critic = Instant::now();
        let (adv, critic_stats) =
            self.core
                .advantages_and_fit_critic(&self.cfg.episodic, 0.0, &batch, i)?;
        let time_critic = secs(t_critic);

        // 4. Policy update through the projection, full batch.
        let t_update = Instant::now();
        let device = train_device();
        let inner = infer_device();
        // The sampling policy π_old, a constant of this iteration.
        let old =
            inference_copy(&self.core.policy).forward(tensor2(&batch.contexts, b, cd, &inner));
        let logp_old = tensor2(
            &column(&old.log_prob(tensor2(&batch.params, b, np, &inner))),
            b,
            1,
            &device,
        );
        let old = GaussianBatch {
            mean: old.mean.autodiff().detach(),
            scale: match old.scale {
                Scale::Diag(s) => Scale::Diag(s.autodiff().detach()),
                Scale::Chol(l) => Scale::Chol(l.autodiff().detach()),
            },
        };
        let x = tensor2(&batch.contexts, b, cd, &device);
        let w = tensor2(&batch.params, b, np, &device);
        let a = tensor2(&adv, b, 1, &device);
        let alpha = self.cfg.trust_region_loss_weight;
        let lr = self.cfg.episodic.learning_rate;
        let (mut policy_sum, mut tr_sum) = (0.0, 0.0);
        for _ in 0..self.cfg.episodic.epochs {
            let dist = self.core.policy.forward(x.clone());
            let (proj, _) = project(&proj_cfg, &dist, &old, i)?;
            let ratio = (proj.log_prob(w.clone()) - logp_old.clone()).exp();
            let mut policy_loss = (ratio * a.clone()).mean().neg();
            if self.cfg.episodic.entropy_loss_penalty > 0.0 {
                policy_loss = policy_loss
                    - entropy_tensor(&proj.scale)
                        .mul_scalar(self.cfg.episodic.entropy_loss_penalty);
            }
            let tr_loss = trust_region_loss(&proj_cfg, &dist, &proj).mul_scalar(alpha);
            let loss = policy_loss.clone() + tr_loss.clone();
            let grads = loss.backward();
            self.core.policy_opt.step(&mut self.core.policy, &grads, lr);
            policy_sum += check_value(scalar(&policy_loss), names::LOSS_POLICY, i)?;
            tr_sum += check_value(scalar(&tr_loss), names::LOSS_TRUST_REGION, i)?;
        }
        check_params(&self.core.policy, i)?;

        // 5. Final projection; the covariance parameter becomes the projected covariance.
        let final_pred =
            inference_copy(&self.core.policy).forward(tensor2(&batch.contexts, b, cd, &inner));
        let old_inner = GaussianBatch {
            mean: old.mean.clone().inner(),
            scale: old.scale.detach().inner(),
        };
        let (final_proj, stats) = project(&proj_cfg, &final_pred, &old_inner, i)?;
        let proj_mean = to_f64_vec(&final_proj.mean);
        let proj_scale = final_proj.scale.to_host();
        self.core.policy.set_scale(&proj_scale);
        check_params(&self.core.policy, i)?;
        let time_update = secs(t_update);

        // Statistics.
        let t_stats = Instant::now();
        let epochs = self.cfg.episodic.epochs.max(1) as f64;
        let mut rec = self.core.record(NAME, i, &batch, critic_stats, lr);
        rec.push(names::LOSS_POLICY, policy_sum / epochs);
        rec.push(names::LOSS_TRUST_REGION, tr_sum / epochs);
        // KL of the network prediction before the covariance reset (the "before
        // projection" numbers) ...
        push_network_kl(
            &mut rec,
            &batch,
            &to_f64_vec(&final_pred.mean),
            &final_pred.scale.to_host(),
            np,
        );
        // ... and of the projected policy ("after projection").
        let kl_proj: Vec<f64> = (0..b)
            .map(|k| {
                batch.old_scale.kl_mean_part(
                    &proj_mean[k * np..(k + 1) * np],
                    &batch.old_mean[k * np..(k + 1) * np],
                )
            })
            .collect();
        rec.push(names::KL_MEAN_PROJECTED, crate::common::mean(&kl_proj));
        rec.push(
            names::KL_MEAN_PROJECTED_MAX,
            kl_proj.iter().copied().fold(0.0, f64::max),
        );
        rec.push(
            names::KL_COV_PROJECTED,
            batch.old_scale.kl_cov_part(&proj_scale),
        );
        let bound = bound_parts(
            &proj_cfg,
            np,
            &proj_mean,
            &proj_scale,
            &batch.old_mean,
            &batch.old_scale,
        )
        .map_err(|source| AlgoError::Projection {
            iteration: i,
            source,
        })?;
        rec.push(BOUND_MEAN_MAX, bound.mean_max());
        rec.push(BOUND_COV, bound.cov_max());
        rec.push(PROJECTED_MEAN_FRACTION, stats.mean_active as f64 / b as f64);
        rec.push(PROJECTED_COV, if stats.cov_active > 0 { 1.0 } else { 0.0 });
        let scale_now = self.core.policy.scale().to_host();
        rec.push(names::ENTROPY, scale_now.entropy());
        rec.push(names::MEAN_STD, scale_now.mean_std());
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

/// KL(network ‖ sampling policy): mean part per context (mean and max) and the shared
/// covariance part.
fn push_network_kl(
    rec: &mut IterationRecord,
    batch: &crate::bbrl::Batch,
    mean: &[f64],
    scale: &HostScale,
    np: usize,
) {
    let b = batch.returns.len();
    let kl: Vec<f64> = (0..b)
        .map(|k| {
            batch.old_scale.kl_mean_part(
                &mean[k * np..(k + 1) * np],
                &batch.old_mean[k * np..(k + 1) * np],
            )
        })
        .collect();
    rec.push(names::KL_MEAN, crate::common::mean(&kl));
    rec.push(names::KL_MEAN_MAX, kl.iter().copied().fold(0.0, f64::max));
    rec.push(names::KL_COV, batch.old_scale.kl_cov_part(scale));
}

/// The projection's own divergence parts (the quantities ε_μ and ε_Σ bound) of the
/// projected policy from the sampling policy, per context.
pub fn bound_parts(
    cfg: &ProjectionConfig,
    d: usize,
    mean: &[f64],
    scale: &HostScale,
    old_mean: &[f64],
    old_scale: &HostScale,
) -> std::result::Result<trpl_core::loss::DivergenceParts, TrplError> {
    match (scale, old_scale) {
        (HostScale::Diag(s), HostScale::Diag(so)) => {
            trpl_core::loss::divergence_parts_diag(cfg.kind, d, mean, s, old_mean, so)
        }
        (HostScale::Chol { l, .. }, HostScale::Chol { l: lo, .. }) => {
            trpl_core::loss::divergence_parts_full(cfg.kind, d, mean, l, old_mean, lo)
        }
        _ => unreachable!("the projection keeps the parametrisation"),
    }
}
