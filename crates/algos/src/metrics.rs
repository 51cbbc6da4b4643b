//! One record per iteration, and the sink trait that receives it.
//!
//! A record is an ordered list of `(name, value)` pairs with namespaced names
//! (`charts/…`, `losses/…`, `policy/…`, `time/…`, `task/…`). The set and order of names
//! is fixed per algorithm and configuration, so a CSV writer can take its header from
//! the first record. Everything except `time/…` is a deterministic function of the
//! configuration, the task and the seed. The glossary is in `docs/algos.md`.

use std::error::Error;

use serde::Serialize;

/// Metric names shared by the algorithms.
pub mod names {
    /// Environment interactions (control steps) so far, summed over all episodes.
    pub const ENV_STEPS: &str = "charts/env_steps";
    /// Episodes finished so far.
    pub const EPISODES: &str = "charts/episodes";
    /// Mean return of the episodes finished in this iteration.
    pub const MEAN_RETURN: &str = "charts/mean_return";
    /// Fraction of this iteration's finished episodes that met the task's success criterion.
    pub const SUCCESS_RATE: &str = "charts/success_rate";
    /// Mean length (control steps) of this iteration's finished episodes.
    pub const EPISODE_LENGTH: &str = "charts/episode_length";
    /// Fraction of this iteration's episodes whose trajectory was rejected (BBRL).
    pub const INVALID_RATE: &str = "charts/invalid_rate";
    /// Fraction of this iteration's episodes in which the simulation became unstable.
    pub const UNSTABLE_RATE: &str = "charts/unstable_rate";
    /// Learning rate of the policy in this iteration.
    pub const LEARNING_RATE: &str = "charts/learning_rate";
    /// Surrogate policy loss (mean over the update's gradient steps).
    pub const LOSS_POLICY: &str = "losses/policy";
    /// Trust-region regression loss, α_TR included (mean over the gradient steps; TRPL).
    pub const LOSS_TRUST_REGION: &str = "losses/trust_region";
    /// Critic loss (mean over the critic's gradient steps).
    pub const LOSS_CRITIC: &str = "losses/critic";
    /// Fraction of samples whose importance ratio was clipped (PPO, BBRL-PPO).
    pub const CLIP_FRACTION: &str = "losses/clip_fraction";
    /// Explained variance of the critic's values at sampling time.
    pub const EXPLAINED_VARIANCE: &str = "losses/explained_variance";
    /// Entropy (nats) of the policy after the update.
    pub const ENTROPY: &str = "policy/entropy";
    /// Mean standard deviation of the policy after the update.
    pub const MEAN_STD: &str = "policy/mean_std";
    /// Mean over inputs of the mean part of KL(new ‖ old), network output.
    pub const KL_MEAN: &str = "policy/kl_mean";
    /// Largest mean part of KL(new ‖ old) over the batch, network output.
    pub const KL_MEAN_MAX: &str = "policy/kl_mean_max";
    /// Covariance part of KL(new ‖ old), network output (the covariance is shared).
    pub const KL_COV: &str = "policy/kl_cov";
    /// Mean over contexts of the mean part of KL(projected ‖ old) (TRPL).
    pub const KL_MEAN_PROJECTED: &str = "policy/kl_mean_projected";
    /// Largest mean part of KL(projected ‖ old) over the batch (TRPL).
    pub const KL_MEAN_PROJECTED_MAX: &str = "policy/kl_mean_projected_max";
    /// Covariance part of KL(projected ‖ old) (TRPL).
    pub const KL_COV_PROJECTED: &str = "policy/kl_cov_projected";
    /// Wall time of sampling (episodes or steps), seconds.
    pub const TIME_SAMPLING: &str = "time/sampling";
    /// Wall time of the critic fit, seconds.
    pub const TIME_CRITIC: &str = "time/critic";
    /// Wall time of the policy update, seconds.
    pub const TIME_UPDATE: &str = "time/update";
    /// Wall time of the whole iteration, seconds.
    pub const TIME_TOTAL: &str = "time/total";
    /// Prefix of the task's own episode metrics (mean over this iteration's episodes).
    pub const TASK_PREFIX: &str = "task/";
    /// Prefix of the wall-time metrics, which are the only non-deterministic entries.
    pub const TIME_PREFIX: &str = "time/";
}

/// The metrics of one training iteration.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IterationRecord {
    /// Algorithm that produced the record (`ppo`, `bbrl_ppo`, `bbrl_trpl`).
    pub algorithm: &'static str,
    /// Completed iterations, this one included (1 for the first).
    pub iteration: u64,
    /// The metrics, in a fixed order.
    pub entries: Vec<(String, f64)>,
}

impl IterationRecord {
    /// An empty record.
    pub fn new(algorithm: &'static str, iteration: u64) -> Self {
        Self {
            algorithm,
            iteration,
            entries: Vec::new(),
        }
    }

    /// Appends a metric.
    pub fn push(&mut self, name: impl Into<String>, value: f64) {
        self.entries.push((name.into(), value));
    }

    /// The value of a metric, if present.
    pub fn get(&self, name: &str) -> Option<f64> {
        self.entries
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| *v)
    }

    /// The entries without the wall times: what must repeat bit for bit under the same
    /// seed.
    pub fn deterministic_entries(&self) -> Vec<(String, f64)> {
        self.entries
            .iter()
            .filter(|(n, _)| !n.starts_with(names::TIME_PREFIX))
            .cloned()
            .collect()
    }

    /// The first non-finite entry, if any.
    pub fn first_non_finite(&self) -> Option<&str> {
        self.entries
            .iter()
            .find(|(_, v)| !v.is_finite())
            .map(|(n, _)| n.as_str())
    }
}

/// Receives one [`IterationRecord`] per iteration (CSV/JSONL writers, plots, tests).
pub trait MetricsSink {
    /// Stores a record. An error stops the training loop.
    fn record(&mut self, record: &IterationRecord) -> Result<(), Box<dyn Error + Send + Sync>>;
}

/// A sink that keeps every record in memory.
#[derive(Clone, Debug, Default)]
pub struct VecSink {
    /// The records received, in order.
    pub records: Vec<IterationRecord>,
}

impl MetricsSink for VecSink {
    fn record(&mut self, record: &IterationRecord) -> Result<(), Box<dyn Error + Send + Sync>> {
        self.records.push(record.clone());
        Ok(())
    }
}

/// A sink that drops every record.
#[derive(Clone, Copy, Debug, Default)]
pub struct NullSink;

impl MetricsSink for NullSink {
    fn record(&mut self, _record: &IterationRecord) -> Result<(), Box<dyn Error + Send + Sync>> {
        Ok(())
    }
}

/// Mean of task metrics over episodes, keeping the first-seen order of the names.
#[derive(Clone, Debug, Default)]
pub(crate) struct MetricMeans {
    sums: Vec<(&'static str, f64, usize)>,
}

impl MetricMeans {
    pub(crate) fn add(&mut self, metrics: &[(&'static str, f64)]) {
        for &(name, v) in metrics {
            match self.sums.iter_mut().find(|(n, _, _)| *n == name) {
                Some(e) => {
                    e.1 += v;
                    e.2 += 1;
                }
                None => self.sums.push((name, v, 1)),
            }
        }
    }

    /// Appends `task/<name>` means, sorted by name so the columns stay put.
    pub(crate) fn write(&self, rec: &mut IterationRecord) {
        let mut sums = self.sums.clone();
        sums.sort_by(|a, b| a.0.cmp(b.0));
        for &(name, sum, n) in &sums {
            rec.push(format!("{}{}", names::TASK_PREFIX, name), sum / n as f64);
        }
    }
}

/// The outcome of evaluating the mean (deterministic) policy.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct EvalResult {
    /// Episodes evaluated.
    pub episodes: usize,
    /// Mean return.
    pub mean_return: f64,
    /// Fraction of successful episodes.
    pub success_rate: f64,
    /// Mean episode length in control steps.
    pub episode_length: f64,
    /// Means of the task's episode metrics, named `task/<metric>`.
    pub metrics: Vec<(String, f64)>,
}

/// Accumulates finished episodes into iteration statistics.
#[derive(Clone, Debug, Default)]
pub(crate) struct EpisodeStats {
    pub(crate) returns: Vec<f64>,
    pub(crate) lengths: Vec<f64>,
    pub(crate) successes: usize,
    pub(crate) invalid: usize,
    pub(crate) unstable: usize,
    pub(crate) metrics: MetricMeans,
}

impl EpisodeStats {
    pub(crate) fn add(
        &mut self,
        ret: f64,
        length: usize,
        success: bool,
        invalid: bool,
        unstable: bool,
        metrics: &[(&'static str, f64)],
    ) {
        self.returns.push(ret);
        self.lengths.push(length as f64);
        self.successes += usize::from(success);
        self.invalid += usize::from(invalid);
        self.unstable += usize::from(unstable);
        self.metrics.add(metrics);
    }

    pub(crate) fn count(&self) -> usize {
        self.returns.len()
    }

    fn frac(&self, k: usize) -> f64 {
        k as f64 / self.count() as f64
    }

    pub(crate) fn mean_return(&self) -> f64 {
        crate::common::mean(&self.returns)
    }

    pub(crate) fn write_charts(&self, rec: &mut IterationRecord, with_invalid: bool) {
        rec.push(names::MEAN_RETURN, self.mean_return());
        rec.push(names::SUCCESS_RATE, self.frac(self.successes));
        rec.push(names::EPISODE_LENGTH, crate::common::mean(&self.lengths));
        if with_invalid {
            rec.push(names::INVALID_RATE, self.frac(self.invalid));
        }
        rec.push(names::UNSTABLE_RATE, self.frac(self.unstable));
    }

    pub(crate) fn into_eval(self) -> EvalResult {
        let mut rec = IterationRecord::new("eval", 0);
        self.metrics.write(&mut rec);
        EvalResult {
            episodes: self.count(),
            mean_return: self.mean_return(),
            success_rate: self.frac(self.successes),
            episode_length: crate::common::mean(&self.lengths),
            metrics: rec.entries,
        }
    }
}
