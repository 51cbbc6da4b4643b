//! Experiment files: one TOML file per appendix table × method (`configs/tableN/*.toml`).
//!
//! The `[hyper]` table holds one field per row of the appendix table, named like the
//! row; rows a method does not have ("n.a.") are left out. Unknown fields are errors, so a
//! typo in a config never silently falls back to a default.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::BenchError;

/// The methods compared in the paper.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Step-based PPO.
    Ppo,
    /// Neural Dynamic Policies (step-based PPO with a DMP inside the policy).
    Ndp,
    /// Black-box PPO: the clipped surrogate on the episodic policy.
    BbrlPpo,
    /// Black-box RL with trust-region projection layers.
    BbrlTrpl,
}

impl Method {
    /// The name used in the paper and in reports.
    pub fn display_name(self) -> &'static str {
        match self {
            Method::Ppo => "PPO",
            Method::Ndp => "NDP",
            Method::BbrlPpo => "BBRL-PPO",
            Method::BbrlTrpl => "BBRL-TRPL",
        }
    }

    /// The file stem of this method's config (`ppo`, `bbrl_trpl`, ...).
    pub fn slug(self) -> &'static str {
        match self {
            Method::Ppo => "ppo",
            Method::Ndp => "ndp",
            Method::BbrlPpo => "bbrl_ppo",
            Method::BbrlTrpl => "bbrl_trpl",
        }
    }

    /// The method whose [`slug`](Self::slug) is `slug`, for `--methods` lists.
    pub fn from_slug(slug: &str) -> Option<Method> {
        [Method::Ppo, Method::Ndp, Method::BbrlPpo, Method::BbrlTrpl]
            .into_iter()
            .find(|m| m.slug() == slug)
    }

    /// Whether the method works on the episodic (black-box) form of a task.
    pub fn is_black_box(self) -> bool {
        matches!(self, Method::BbrlPpo | Method::BbrlTrpl)
    }
}

/// Hidden-layer activation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Hyperbolic tangent (all tables but Table 3's BBRL columns).
    Tanh,
    /// Rectified linear unit (Table 3's BBRL columns).
    Relu,
}

/// The black-box policy's covariance (not an appendix row; see [`Hyper::covariance`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Covariance {
    /// Independent standard deviations per parameter (the paper code's KL layer).
    Diagonal,
    /// A full covariance through its Cholesky factor.
    Full,
}

/// The optimiser row.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Optimizer {
    /// Adam (every table).
    Adam,
}

/// A task variant of a table: its report label and the registered step-based task name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskVariant {
    /// Label in reports, e.g. `temporal sparse`.
    pub label: String,
    /// Registered step-based task name; black-box methods use `<task>_bb`.
    pub task: String,
}

impl TaskVariant {
    /// The registered task a method runs.
    pub fn task_for(&self, method: Method) -> String {
        if method.is_black_box() {
            format!("{}_bb", self.task)
        } else {
            self.task.clone()
        }
    }
}

/// How long a run lasts under each `--budget`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Budget {
    /// `smoke`: this many iterations (proves the pipeline runs).
    pub smoke_iterations: u64,
    /// `short`: environment interactions per run (learning should be visible).
    pub short_interactions: u64,
    /// `paper`: environment interactions per run (the specification's totals).
    pub paper_interactions: u64,
}

/// The budget levels of `--budget`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum BudgetLevel {
    /// A few iterations per run.
    Smoke,
    /// Tens of minutes per table on two cores.
    Short,
    /// The paper's interaction counts.
    Paper,
}

impl BudgetLevel {
    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            BudgetLevel::Smoke => "smoke",
            BudgetLevel::Short => "short",
            BudgetLevel::Paper => "paper",
        }
    }
}

/// One column of an appendix hyper-parameter table. Field names follow the rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hyper {
    /// Environment steps (PPO/NDP) or episodes (BBRL) per iteration.
    pub number_samples: u64,
    /// Mean bound ε_μ of the trust region (BBRL-TRPL).
    pub eps_mean: Option<f64>,
    /// Covariance bound ε_Σ of the trust region (BBRL-TRPL).
    pub eps_cov: Option<f64>,
    /// Policy epochs per iteration.
    pub epochs: u32,
    /// Policy learning rate.
    pub learning_rate: f64,
    /// Whether a critic (value function) is learned.
    pub use_critic: bool,
    /// Critic epochs per iteration.
    pub epochs_critic: Option<u32>,
    /// Critic learning rate.
    pub lr_critic: Option<f64>,
    /// Minibatches per epoch (PPO/NDP).
    pub number_minibatches: Option<u32>,
    /// Weight α_TR of the trust-region regression loss (BBRL-TRPL).
    pub trust_region_loss_weight: Option<f64>,
    /// Hidden layer widths of the policy.
    pub hidden_layers_policy: Vec<usize>,
    /// Hidden layer widths of the critic.
    pub hidden_layers_critic: Option<Vec<usize>>,
    /// Initial standard deviation of the Gaussian policy.
    pub initial_std: f64,
    /// Learned basis functions per degree of freedom (movement primitive).
    pub basis_functions: Option<u32>,
    /// Zero-start basis functions per degree of freedom.
    pub zero_basis: Option<u32>,
    /// Zero-goal basis functions per degree of freedom (table tennis).
    pub zero_goal_basis: Option<u32>,
    /// Scale of the movement-primitive weights.
    pub weight_scale: Option<f64>,
    /// Hidden-layer activation.
    pub hidden_activation: Activation,
    /// Optimiser.
    pub optimizer: Optimizer,
    /// GAE λ (PPO/NDP).
    pub gae_lambda: Option<f64>,
    /// Discount γ (PPO/NDP).
    pub discount: Option<f64>,
    /// Running observation normalisation (PPO/NDP).
    pub normalize_observations: Option<bool>,
    /// Running reward normalisation (PPO/NDP).
    pub normalize_rewards: Option<bool>,
    /// Clip of normalised observations and rewards.
    pub normalization_clip: Option<f64>,
    /// Value-function clip (PPO, BBRL-PPO with a critic); 0 disables it.
    pub critic_clip: Option<f64>,
    /// Importance-ratio clip (PPO, BBRL-PPO).
    pub ratio_clip: Option<f64>,
    /// Entropy bonus coefficient.
    pub entropy_coefficient: f64,
    /// Covariance of the black-box methods' parameter distribution. No appendix table
    /// has this row: absent means diagonal, the paper code's KL layer; `full` is a
    /// variant's choice (the group's later black-box code learns a full covariance).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub covariance: Option<Covariance>,
    /// Duration τ in seconds over which the black-box methods' movement primitive runs
    /// (its phase goes from 0 to 1 in τ; after τ the desired trajectory holds its end
    /// point for the rest of the episode). No appendix table has this row: absent means
    /// the task's own (the whole episode for every registered ProMP task); a variant sets
    /// it as a diagnostic.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub primitive_tau: Option<f64>,
}

impl Hyper {
    /// The rows that are set but would do nothing for `method`: every row either acts or
    /// is refused. The critic's rows act only when a critic is learned.
    pub fn idle_rows(&self, method: Method) -> Vec<&'static str> {
        let step_based = !method.is_black_box();
        // PPO and NDP always learn a critic (a `use_critic = false` there is refused).
        let critic = self.use_critic || step_based;
        let rows: [(&str, bool, bool); 20] = [
            // (row, set, acts)
            (
                "eps_mean",
                self.eps_mean.is_some(),
                method == Method::BbrlTrpl,
            ),
            (
                "eps_cov",
                self.eps_cov.is_some(),
                method == Method::BbrlTrpl,
            ),
            (
                "trust_region_loss_weight",
                self.trust_region_loss_weight.is_some(),
                method == Method::BbrlTrpl,
            ),
            ("epochs_critic", self.epochs_critic.is_some(), critic),
            ("lr_critic", self.lr_critic.is_some(), critic),
            (
                "hidden_layers_critic",
                self.hidden_layers_critic.is_some(),
                critic,
            ),
            (
                "number_minibatches",
                self.number_minibatches.is_some(),
                step_based,
            ),
            (
                "basis_functions",
                self.basis_functions.is_some(),
                method != Method::Ppo,
            ),
            ("zero_basis", self.zero_basis.is_some(), !step_based),
            (
                "zero_goal_basis",
                self.zero_goal_basis.is_some(),
                !step_based,
            ),
            (
                "weight_scale",
                self.weight_scale.is_some(),
                method != Method::Ppo,
            ),
            ("gae_lambda", self.gae_lambda.is_some(), step_based),
            ("discount", self.discount.is_some(), step_based),
            (
                "normalize_observations",
                self.normalize_observations.is_some(),
                step_based,
            ),
            (
                "normalize_rewards",
                self.normalize_rewards.is_some(),
                step_based,
            ),
            (
                "normalization_clip",
                self.normalization_clip.is_some(),
                step_based,
            ),
            (
                "critic_clip",
                self.critic_clip.is_some(),
                method != Method::BbrlTrpl && critic,
            ),
            (
                "ratio_clip",
                self.ratio_clip.is_some(),
                method != Method::BbrlTrpl,
            ),
            ("covariance", self.covariance.is_some(), !step_based),
            ("primitive_tau", self.primitive_tau.is_some(), !step_based),
        ];
        rows.iter()
            .filter(|(_, set, acts)| *set && !*acts)
            .map(|(row, _, _)| *row)
            .collect()
    }
}

/// One experiment file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ExperimentConfig {
    /// The appendix table (1–6).
    pub table: u8,
    /// The table's column.
    pub method: Method,
    /// Human-readable title.
    pub title: String,
    /// Set when the runner cannot run this method yet: the reason shown to the user.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub unsupported: Option<String>,
    /// The table's task variants.
    pub tasks: Vec<TaskVariant>,
    /// Run lengths.
    pub budget: Budget,
    /// The table's column of hyper-parameters.
    pub hyper: Hyper,
}

impl ExperimentConfig {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> Result<Self, BenchError> {
        let text = std::fs::read_to_string(path).map_err(|source| BenchError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text).map_err(|message| BenchError::Config {
            path: path.to_path_buf(),
            message,
        })
    }

    /// Parses and validates config text; the error is a human-readable message.
    pub fn parse(text: &str) -> Result<Self, String> {
        let config: Self = toml::from_str(text).map_err(|e| e.to_string())?;
        config.validate()?;
        Ok(config)
    }

    fn validate(&self) -> Result<(), String> {
        if !(1..=6).contains(&self.table) {
            return Err(format!("table must be 1..=6, got {}", self.table));
        }
        if self.tasks.is_empty() {
            return Err("at least one [[tasks]] entry is needed".into());
        }
        let h = &self.hyper;
        let positive = [
            ("learning_rate", Some(h.learning_rate)),
            ("initial_std", Some(h.initial_std)),
            ("eps_mean", h.eps_mean),
            ("eps_cov", h.eps_cov),
            ("lr_critic", h.lr_critic),
            ("weight_scale", h.weight_scale),
            ("primitive_tau", h.primitive_tau),
        ];
        for (name, value) in positive {
            if let Some(v) = value
                && !(v.is_finite() && v > 0.0)
            {
                return Err(format!("hyper.{name} must be finite and > 0, got {v}"));
            }
        }
        if h.number_samples == 0 || h.epochs == 0 {
            return Err("hyper.number_samples and hyper.epochs must be > 0".into());
        }
        if self.method == Method::BbrlTrpl
            && (h.eps_mean.is_none() || h.eps_cov.is_none() || h.trust_region_loss_weight.is_none())
        {
            return Err("BBRL-TRPL needs eps_mean, eps_cov and trust_region_loss_weight".into());
        }
        if h.use_critic && (h.epochs_critic.is_none() || h.lr_critic.is_none()) {
            return Err("use_critic = true needs epochs_critic and lr_critic".into());
        }
        if let Some(row) = h.idle_rows(self.method).first() {
            return Err(format!(
                "hyper.{row} does nothing for {} (remove the row; the table reads n.a. there)",
                self.method.display_name()
            ));
        }
        if !self.method.is_black_box() && !h.use_critic {
            return Err(format!(
                "hyper.use_critic = false: {} always learns a critic",
                self.method.display_name()
            ));
        }
        Ok(())
    }

    /// Environment interactions a run may use under `level`; `None` for smoke, which
    /// counts iterations instead.
    pub fn interaction_budget(&self, level: BudgetLevel) -> Option<u64> {
        match level {
            BudgetLevel::Smoke => None,
            BudgetLevel::Short => Some(self.budget.short_interactions),
            BudgetLevel::Paper => Some(self.budget.paper_interactions),
        }
    }
}

/// The config files of one table, in method order.
pub fn table_configs(
    configs_dir: &Path,
    table: u8,
) -> Result<Vec<(PathBuf, ExperimentConfig)>, BenchError> {
    let dir = configs_dir.join(format!("table{table}"));
    let entries = std::fs::read_dir(&dir).map_err(|source| BenchError::Io {
        path: dir.clone(),
        source,
    })?;
    let mut out = Vec::new();
    for entry in entries.flatten() {
        let path = entry.path();
        if path.extension().is_some_and(|e| e == "toml") {
            let config = ExperimentConfig::load(&path)?;
            out.push((path, config));
        }
    }
    out.sort_by_key(|(_, c)| c.method);
    Ok(out)
}
