//! Running mean and variance, and the observation/reward normalisers of PPO.
//!
//! Same conventions as gymnasium's `NormalizeObservation` / `NormalizeReward` wrappers,
//! which the reference PPO runs used: statistics are updated with every batch of
//! observations before that batch is normalised; rewards are divided by the standard
//! deviation of a running discounted return (not centred); both are clipped to ±clip.

use serde::{Deserialize, Serialize};

/// Offset inside the square root of the normalisers, `x / √(var + ε)`.
pub const NORM_EPS: f64 = 1e-8;

/// Running mean and (population) variance of vectors, merged batch-wise (Chan et al.).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Per-component mean.
    pub mean: Vec<f64>,
    /// Per-component variance.
    pub var: Vec<f64>,
    /// Number of vectors seen (starts at a tiny positive value, as gymnasium does, so
    /// the first merge is well defined).
    pub count: f64,
}

/// Initial pseudo-count of [`RunningMeanStd`] (gymnasium's `epsilon=1e-4`).
pub const INITIAL_COUNT: f64 = 1e-4;

impl RunningMeanStd {
    /// Statistics of dimension `dim`: mean 0, variance 1.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: INITIAL_COUNT,
        }
    }

    /// Merges a batch of `rows` vectors stored row-major in `batch`.
    pub fn update(&mut self, batch: &[f64], rows: usize) {
        if rows == 0 {
            return;
        }
        let dim = self.mean.len();
        let n = rows as f64;
        for j in 0..dim {
            let mut m = 0.0;
            for r in 0..rows {
                m += batch[r * dim + j];
            }
            m /= n;
            let mut v = 0.0;
            for r in 0..rows {
                v += (batch[r * dim + j] - m).powi(2);
            }
            v /= n;
            let delta = m - self.mean[j];
            let total = self.count + n;
            let new_mean = self.mean[j] + delta * n / total;
            let m2 = self.var[j] * self.count + v * n + delta * delta * self.count * n / total;
            self.mean[j] = new_mean;
            self.var[j] = m2 / total;
        }
        self.count += n;
    }

    /// `clip((x − mean) / √(var + ε), ±clip)` in place, row-major.
    pub fn normalize(&self, batch: &mut [f64], clip: f64) {
        let dim = self.mean.len();
        for (i, x) in batch.iter_mut().enumerate() {
            let j = i % dim;
            *x = ((*x - self.mean[j]) / (self.var[j] + NORM_EPS).sqrt()).clamp(-clip, clip);
        }
    }
}

/// PPO's reward scaling: rewards divided by the running std of the discounted return.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RewardScaler {
    /// Statistics of the discounted return.
    pub stats: RunningMeanStd,
    /// Discounted return per environment copy since its episode started.
    pub returns: Vec<f64>,
}

impl RewardScaler {
    /// A scaler for `num_envs` copies.
    pub fn new(num_envs: usize) -> Self {
        Self {
            stats: RunningMeanStd::new(1),
            returns: vec![0.0; num_envs],
        }
    }

    /// Scales one step's rewards (one per copy) in place; `done[i]` ends copy i's
    /// return after this step.
    pub fn scale(&mut self, rewards: &mut [f64], done: &[bool], discount: f64, clip: f64) {
        for (ret, r) in self.returns.iter_mut().zip(rewards.iter()) {
            *ret = *ret * discount + r;
        }
        self.stats.update(&self.returns, self.returns.len());
        let std = (self.stats.var[0] + NORM_EPS).sqrt();
        for r in rewards.iter_mut() {
            *r = (*r / std).clamp(-clip, clip);
        }
        for (ret, &d) in self.returns.iter_mut().zip(done) {
            if d {
                *ret = 0.0;
            }
        }
    }

    /// Forgets the running returns (every copy starts a new episode).
    pub fn reset_returns(&mut self) {
        self.returns.iter_mut().for_each(|r| *r = 0.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative agreement of batched merging with the two-pass statistics.
    const TOL: f64 = 1e-10;

    #[test]
    fn batched_merge_equals_two_pass_statistics() {
        let dim = 3;
        let data: Vec<f64> = (0..60)
            .map(|i| ((i * 37 % 11) as f64).sin() * (i as f64 + 1.0))
            .collect();
        let mut rms = RunningMeanStd::new(dim);
        rms.count = 0.0; // exact statistics for the comparison
        rms.update(&data[0..dim * 7], 7);
        rms.update(&data[dim * 7..dim * 12], 5);
        rms.update(&data[dim * 12..], 8);
        let n = 20.0;
        for j in 0..dim {
            let xs: Vec<f64> = (0..20).map(|r| data[r * dim + j]).collect();
            let m = xs.iter().sum::<f64>() / n;
            let v = xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / n;
            assert!(
                (rms.mean[j] - m).abs() <= TOL * m.abs().max(1.0),
                "mean {j}"
            );
            assert!(
                (rms.var[j] - v).abs() <= TOL * v.max(1.0),
                "var {j}: {} vs {v}",
                rms.var[j]
            );
        }
    }

    /// The reward scaler against a direct computation: the running discounted returns of
    /// every copy, their population variance over all updates, the division and the clip.
    #[test]
    fn reward_scaling_divides_by_the_std_of_the_discounted_return() {
        const TOL: f64 = 1e-9;
        let (gamma, clip) = (0.9, 10.0);
        let mut scaler = RewardScaler::new(2);
        scaler.stats.count = 0.0;
        let steps = [
            ([1.0, -2.0], [false, false]),
            ([0.5, 3.0], [true, false]),
            ([2.0, 1.0], [false, true]),
        ];
        let mut ret = [0.0f64; 2];
        let mut seen = Vec::new();
        for (r, done) in steps {
            for k in 0..2 {
                ret[k] = ret[k] * gamma + r[k];
            }
            seen.extend_from_slice(&ret);
            let m = seen.iter().sum::<f64>() / seen.len() as f64;
            let var = seen.iter().map(|x| (x - m).powi(2)).sum::<f64>() / seen.len() as f64;
            let mut got = r;
            scaler.scale(&mut got, &done, gamma, clip);
            for k in 0..2 {
                let expect = (r[k] / (var + NORM_EPS).sqrt()).clamp(-clip, clip);
                assert!((got[k] - expect).abs() < TOL, "{} vs {expect}", got[k]);
                if done[k] {
                    ret[k] = 0.0;
                }
            }
        }
    }
}
