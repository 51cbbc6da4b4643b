//! Hyper-parameters, one serde struct per algorithm.
//!
//! Field names follow the rows of the appendix tables (`hyperparameters.md`): "number
//! samples" is `number_samples`, "epochs critic / lr critic" are `epochs_critic` and
//! `lr_critic`, and so on. Every field has a default; the defaults are Table 2's (box
//! pushing) column of the algorithm, plus the decisions of `algos.md` for what the
//! tables leave out. Unknown fields are rejected, so a typo in a TOML file is an error.

use serde::{Deserialize, Serialize};

use crate::error::{AlgoError, Result};
use crate::nn::Activation;
use crate::policy::CovarianceKind;

/// Adam's denominator offset ε (every reference configuration uses 1e-5).
pub const DEFAULT_ADAM_EPSILON: f64 = 1e-5;

fn invalid(field: &'static str, reason: impl Into<String>) -> AlgoError {
    AlgoError::InvalidConfig {
        field,
        reason: reason.into(),
    }
}

fn positive(field: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be positive and finite, got {v}"),
        ))
    }
}

fn non_negative(field: &'static str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(invalid(
            field,
            format!("must be non-negative and finite, got {v}"),
        ))
    }
}

fn nonzero(field: &'static str, v: usize) -> Result<()> {
    if v > 0 {
        Ok(())
    } else {
        Err(invalid(field, "must be at least 1"))
    }
}

fn layers(field: &'static str, v: &[usize]) -> Result<()> {
    if v.iter().all(|&h| h > 0) {
        Ok(())
    } else {
        Err(invalid(field, "hidden layer sizes must be at least 1"))
    }
}

/// Step-based PPO (the tables' PPO column).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Environment steps per iteration, summed over the copies (16000).
    pub number_samples: usize,
    /// Environment copies stepped together; `number_samples` must be a multiple (160, so
    /// that one iteration is exactly one 100-step box-pushing episode per copy).
    pub num_envs: usize,
    /// Passes of the policy update over the iteration's samples (10).
    pub epochs: usize,
    /// Policy learning rate at the first iteration (3e-4).
    pub learning_rate: f64,
    /// Passes of the critic update over the iteration's samples (10).
    pub epochs_critic: usize,
    /// Critic learning rate at the first iteration (3e-4).
    pub lr_critic: f64,
    /// Minibatches per pass (40).
    pub number_minibatches: usize,
    /// Hidden layers of the policy mean ([256, 256]).
    pub hidden_layers_policy: Vec<usize>,
    /// Hidden layers of the critic ([256, 256]).
    pub hidden_layers_critic: Vec<usize>,
    /// Hidden activation of both networks (tanh).
    pub hidden_activation: Activation,
    /// Initial standard deviation of the action noise (1.0).
    pub initial_std: f64,
    /// Discount γ (0.99).
    pub discount: f64,
    /// GAE λ (0.95).
    pub gae_lambda: f64,
    /// Importance-ratio clip ε (0.2).
    pub ratio_clip: f64,
    /// Value clip around the sampling-time values (0.2; 0 disables clipping).
    pub critic_clip: f64,
    /// Entropy bonus coefficient in the policy loss (0).
    pub entropy_loss_penalty: f64,
    /// Normalise observations with running statistics (true).
    pub normalize_observations: bool,
    /// Scale rewards by the running std of the discounted return (true).
    pub normalize_rewards: bool,
    /// Clip of the normalised observations (10).
    pub clip_observations: f64,
    /// Clip of the scaled rewards (10).
    pub clip_rewards: f64,
    /// Normalise advantages over the iteration's batch (true).
    pub normalize_advantages: bool,
    /// Both learning rates fall linearly to 0 over this many iterations; 0 keeps them
    /// constant. The runner sets it from the interaction budget
    /// (budget / `number_samples`).
    pub lr_decay_iterations: u64,
    /// Adam's ε (1e-5).
    pub adam_epsilon: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            number_samples: 16000,
            num_envs: 160,
            epochs: 10,
            learning_rate: 3e-4,
            epochs_critic: 10,
            lr_critic: 3e-4,
            number_minibatches: 40,
            hidden_layers_policy: vec![256, 256],
            hidden_layers_critic: vec![256, 256],
            hidden_activation: Activation::Tanh,
            initial_std: 1.0,
            discount: 0.99,
            gae_lambda: 0.95,
            ratio_clip: 0.2,
            critic_clip: 0.2,
            entropy_loss_penalty: 0.0,
            normalize_observations: true,
            normalize_rewards: true,
            clip_observations: 10.0,
            clip_rewards: 10.0,
            normalize_advantages: true,
            lr_decay_iterations: 0,
            adam_epsilon: DEFAULT_ADAM_EPSILON,
        }
    }
}

impl PpoConfig {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        nonzero("number_samples", self.number_samples)?;
        nonzero("num_envs", self.num_envs)?;
        if !self.number_samples.is_multiple_of(self.num_envs) {
            return Err(invalid(
                "number_samples",
                format!(
                    "must be a multiple of num_envs = {}, got {}",
                    self.num_envs, self.number_samples
                ),
            ));
        }
        nonzero("number_minibatches", self.number_minibatches)?;
        if !self.number_samples.is_multiple_of(self.number_minibatches) {
            return Err(invalid(
                "number_minibatches",
                format!("must divide number_samples = {}", self.number_samples),
            ));
        }
        positive("learning_rate", self.learning_rate)?;
        positive("lr_critic", self.lr_critic)?;
        layers("hidden_layers_policy", &self.hidden_layers_policy)?;
        layers("hidden_layers_critic", &self.hidden_layers_critic)?;
        positive("initial_std", self.initial_std)?;
        if !(0.0..=1.0).contains(&self.discount) {
            return Err(invalid("discount", "must lie in [0, 1]"));
        }
        if !(0.0..=1.0).contains(&self.gae_lambda) {
            return Err(invalid("gae_lambda", "must lie in [0, 1]"));
        }
        positive("ratio_clip", self.ratio_clip)?;
        non_negative("critic_clip", self.critic_clip)?;
        non_negative("entropy_loss_penalty", self.entropy_loss_penalty)?;
        positive("clip_observations", self.clip_observations)?;
        positive("clip_rewards", self.clip_rewards)?;
        positive("adam_epsilon", self.adam_epsilon)?;
        Ok(())
    }
}

impl PpoConfig {
    /// The learning-rate factor of iteration `i` (1-based): linear decay to 0 over
    /// `lr_decay_iterations`, or 1 when that is 0.
    pub fn lr_frac(&self, i: u64) -> f64 {
        match self.lr_decay_iterations {
            0 => 1.0,
            n => (1.0 - (i - 1) as f64 / n as f64).max(0.0),
        }
    }
}

/// Neural Dynamic Policies (the tables' NDP column): PPO's settings plus the DMP's.
///
/// In TOML the PPO part is its own table, e.g. `[ndp]` with `weight_scale = 10.0` and
/// `[ndp.ppo]` with `number_samples = 16000`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct NdpConfig {
    /// The PPO settings (sampling, GAE, clipping, normalisation, optimiser, networks).
    pub ppo: PpoConfig,
    /// Basis functions per degree of freedom, N (5).
    pub num_basis: usize,
    /// Factor on the network's goal and weight outputs (20 reacher, 10 box pushing, 100
    /// Meta-World; the default is box pushing's 10).
    pub weight_scale: f64,
    /// Environment steps per DMP segment, T (5, as the original code).
    pub segment_steps: usize,
    /// Euler sub-steps per environment step, l (8, as the original code).
    pub substeps: usize,
    /// Spring constant α of the transformation system (25; β = α/4).
    pub alpha: f64,
    /// Decay a_x of the canonical system (1).
    pub alpha_phase: f64,
}

impl Default for NdpConfig {
    fn default() -> Self {
        Self {
            ppo: PpoConfig::default(),
            num_basis: 5,
            weight_scale: 10.0,
            segment_steps: 5,
            substeps: 8,
            alpha: 25.0,
            alpha_phase: 1.0,
        }
    }
}

impl NdpConfig {
    /// Checks every field's domain (the PPO part included).
    pub fn validate(&self) -> Result<()> {
        self.ppo.validate()?;
        if self.num_basis < 2 {
            return Err(invalid(
                "num_basis",
                "needs at least 2 basis functions (the centres are spread over k/(N-1))",
            ));
        }
        positive("weight_scale", self.weight_scale)?;
        nonzero("segment_steps", self.segment_steps)?;
        nonzero("substeps", self.substeps)?;
        positive("alpha", self.alpha)?;
        positive("alpha_phase", self.alpha_phase)?;
        Ok(())
    }
}

/// The settings both BBRL learners share: the rows the tables' BBRL-PPO and BBRL-TRPL
/// columns have in common. Both learners' defaults are these.
///
/// In TOML it is the `episodic` table of either learner, e.g. `[bbrl_trpl.episodic]` with
/// `number_samples = 160`; the field names are the tables' rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EpisodicConfig {
    /// Episodes (contexts) per iteration (160).
    pub number_samples: usize,
    /// Full-batch policy gradient steps per iteration (100).
    pub epochs: usize,
    /// Policy learning rate (1e-4, constant).
    pub learning_rate: f64,
    /// Fit a context-value critic and use `A = R − V(c)` (true).
    pub use_critic: bool,
    /// Full-batch critic gradient steps per iteration (100).
    pub epochs_critic: usize,
    /// Critic learning rate (1e-4).
    pub lr_critic: f64,
    /// Hidden layers of the policy mean ([128, 128]).
    pub hidden_layers_policy: Vec<usize>,
    /// Hidden layers of the critic ([32, 32]).
    pub hidden_layers_critic: Vec<usize>,
    /// Hidden activation of both networks (tanh).
    pub hidden_activation: Activation,
    /// Initial standard deviation of the parameter distribution (1.0).
    pub initial_std: f64,
    /// Covariance parametrisation (diagonal, as the paper's KL layer).
    pub covariance: CovarianceKind,
    /// Entropy bonus coefficient in the policy loss (0).
    pub entropy_loss_penalty: f64,
    /// Normalise advantages over the batch (true).
    pub normalize_advantages: bool,
    /// Adam's ε (1e-5).
    pub adam_epsilon: f64,
}

impl Default for EpisodicConfig {
    fn default() -> Self {
        Self {
            number_samples: 160,
            epochs: 100,
            learning_rate: 1e-4,
            use_critic: true,
            epochs_critic: 100,
            lr_critic: 1e-4,
            hidden_layers_policy: vec![128, 128],
            hidden_layers_critic: vec![32, 32],
            hidden_activation: Activation::Tanh,
            initial_std: 1.0,
            covariance: CovarianceKind::Diagonal,
            entropy_loss_penalty: 0.0,
            normalize_advantages: true,
            adam_epsilon: DEFAULT_ADAM_EPSILON,
        }
    }
}

impl EpisodicConfig {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        nonzero("number_samples", self.number_samples)?;
        if self.normalize_advantages && self.number_samples < 2 {
            return Err(invalid(
                "number_samples",
                "advantage normalisation needs at least 2 episodes",
            ));
        }
        positive("learning_rate", self.learning_rate)?;
        positive("lr_critic", self.lr_critic)?;
        layers("hidden_layers_policy", &self.hidden_layers_policy)?;
        layers("hidden_layers_critic", &self.hidden_layers_critic)?;
        positive("initial_std", self.initial_std)?;
        non_negative("entropy_loss_penalty", self.entropy_loss_penalty)?;
        positive("adam_epsilon", self.adam_epsilon)?;
        Ok(())
    }
}

/// BBRL with the PPO clipped surrogate (the tables' BBRL-PPO column).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BbrlPpoConfig {
    /// The rows shared with BBRL-TRPL (sampling, epochs, networks, optimiser).
    pub episodic: EpisodicConfig,
    /// Importance-ratio clip ε (0.2).
    pub ratio_clip: f64,
    /// Value clip around the sampling-time values (0.2 as the table reads; 0 disables it,
    /// which suits unnormalised episode returns).
    pub critic_clip: f64,
}

impl Default for BbrlPpoConfig {
    fn default() -> Self {
        Self {
            episodic: EpisodicConfig::default(),
            ratio_clip: 0.2,
            critic_clip: 0.2,
        }
    }
}

impl BbrlPpoConfig {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        self.episodic.validate()?;
        positive("ratio_clip", self.ratio_clip)?;
        non_negative("critic_clip", self.critic_clip)?;
        Ok(())
    }
}

/// BBRL with the differentiable trust-region projection (the tables' BBRL-TRPL column).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BbrlTrplConfig {
    /// The rows shared with BBRL-PPO (sampling, epochs, networks, optimiser).
    pub episodic: EpisodicConfig,
    /// Bound ε_μ on the mean part of the divergence (0.005).
    pub epsilon_mean: f64,
    /// Bound ε_Σ on the covariance part of the divergence (0.0005).
    pub epsilon_cov: f64,
    /// Weight α_TR of the trust-region regression loss (25.0).
    pub trust_region_loss_weight: f64,
    /// Which divergence the projection bounds (`kl`; also `w2`, `w2_prec`, `frob`).
    pub projection: trpl_core::ProjectionKind,
}

impl Default for BbrlTrplConfig {
    fn default() -> Self {
        Self {
            episodic: EpisodicConfig::default(),
            epsilon_mean: 0.005,
            epsilon_cov: 0.0005,
            trust_region_loss_weight: 25.0,
            projection: trpl_core::ProjectionKind::Kl,
        }
    }
}

impl BbrlTrplConfig {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        self.episodic.validate()?;
        positive("epsilon_mean", self.epsilon_mean)?;
        positive("epsilon_cov", self.epsilon_cov)?;
        non_negative("trust_region_loss_weight", self.trust_region_loss_weight)?;
        Ok(())
    }

    /// The projection's kind and bounds.
    pub fn projection_config(&self) -> trpl_core::ProjectionConfig {
        trpl_core::ProjectionConfig::new(self.projection, self.epsilon_mean, self.epsilon_cov)
    }
}
