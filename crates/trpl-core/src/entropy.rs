//! Optional entropy control (off by default): after the trust-region projection, a
//! covariance whose entropy `H` fell below a scheduled bound `β` is scaled up so that its
//! entropy is exactly `β`:
//!
//! ```text
//! σ̃ ← σ̃ · exp((β − H) / d)   (diagonal),      L̃ ← L̃ · exp((β − H) / d)   (Cholesky),
//! H = ½ d (1 + ln 2π) + Σ_i ln σ̃_i   (resp. Σ_i ln L̃_ii),
//! ```
//!
//! so `Σ ln` grows by `β − H`. The bound moves from the initial policy's entropy `H₀` to a
//! target `H_T` over `total_steps` updates, linearly (`β = H_T + (H₀ − H_T)(1 − s/T)`) or
//! exponentially (`β = H_T + (H₀ − H_T) τ^{10 s/T}`, temperature `τ = 0.5` by default).
//! Backward (`s = exp((β − H)/d)`): `∂L/∂σ_j = s g_j − ⟨g, σ̃⟩ / (d σ_j)`; for factors
//! `∂L/∂L = s G − diag(⟨G, L̃⟩ / (d L_jj))`; identity when inactive.

use serde::{Deserialize, Serialize};

use crate::divergence::{entropy_diag, entropy_full};

/// How the entropy bound moves from the initial entropy to the target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum EntropySchedule {
    /// `β = H_T + (H₀ − H_T)(1 − s/T)`.
    Linear,
    /// `β = H_T + (H₀ − H_T) τ^{10 s/T}`.
    Exponential,
}

fn default_temperature() -> f64 {
    0.5
}

/// Entropy-control settings (the projection layers leave them off unless asked).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EntropyControl {
    /// Shape of the schedule.
    pub schedule: EntropySchedule,
    /// Entropy `H_T` the bound reaches at the end (nats).
    pub target_entropy: f64,
    /// Temperature `τ` of the exponential schedule (default 0.5).
    #[serde(default = "default_temperature")]
    pub temperature: f64,
    /// Number of updates `T` over which the bound moves (≥ 1).
    pub total_steps: u64,
}

impl EntropyControl {
    /// The bound `β` at update `step` for a policy that started with entropy
    /// `initial_entropy` (nats). Steps beyond `total_steps` keep the final value.
    pub fn bound(&self, initial_entropy: f64, step: u64) -> f64 {
        let frac = (step as f64 / self.total_steps.max(1) as f64).min(1.0);
        let span = initial_entropy - self.target_entropy;
        match self.schedule {
            EntropySchedule::Linear => self.target_entropy + span * (1.0 - frac),
            EntropySchedule::Exponential => {
                self.target_entropy + span * self.temperature.powf(10.0 * frac)
            }
        }
    }
}

/// Scales one diagonal std vector up to entropy `beta` if its entropy is lower. Writes
/// the result to `out` and returns the scale `s` (1 when nothing changed).
pub fn entropy_project_diag(std: &[f64], beta: f64, out: &mut [f64]) -> f64 {
    let h = entropy_diag(std);
    if h >= beta {
        out.copy_from_slice(std);
        return 1.0;
    }
    let s = ((beta - h) / std.len() as f64).exp();
    for (o, x) in out.iter_mut().zip(std) {
        *o = s * x;
    }
    s
}

/// Backward of [`entropy_project_diag`] (`scale` is its return value, `out` its output).
pub fn entropy_project_diag_backward(
    std: &[f64],
    scale: f64,
    out: &[f64],
    grad_out: &[f64],
    grad_std: &mut [f64],
) {
    if scale == 1.0 {
        grad_std.copy_from_slice(grad_out);
        return;
    }
    let d = std.len() as f64;
    let g_dot: f64 = grad_out.iter().zip(out).map(|(g, o)| g * o).sum();
    for ((gs, &g), &x) in grad_std.iter_mut().zip(grad_out).zip(std) {
        *gs = scale * g - g_dot / (d * x);
    }
}

/// Scales one Cholesky factor (`d × d`) up to entropy `beta` if its entropy is lower;
/// returns the scale.
pub fn entropy_project_full(chol: &[f64], d: usize, beta: f64, out: &mut [f64]) -> f64 {
    let h = entropy_full(chol, d);
    if h >= beta {
        out.copy_from_slice(&chol[..d * d]);
        return 1.0;
    }
    let s = ((beta - h) / d as f64).exp();
    for (o, x) in out.iter_mut().zip(chol) {
        *o = s * x;
    }
    s
}

/// Backward of [`entropy_project_full`].
pub fn entropy_project_full_backward(
    chol: &[f64],
    d: usize,
    scale: f64,
    out: &[f64],
    grad_out: &[f64],
    grad_chol: &mut [f64],
) {
    if scale == 1.0 {
        grad_chol.copy_from_slice(&grad_out[..d * d]);
        return;
    }
    let g_dot: f64 = grad_out.iter().zip(out).map(|(g, o)| g * o).sum();
    for k in 0..d * d {
        grad_chol[k] = scale * grad_out[k];
    }
    for j in 0..d {
        grad_chol[j * d + j] -= g_dot / (d as f64 * chol[j * d + j]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central differences on O(1) inputs.
    const FD_TOL: f64 = 1e-7;

    #[test]
    fn projected_entropy_equals_the_bound_and_gradients_match_fd() {
        let std = [0.3, 0.7, 1.1];
        let beta = entropy_diag(&std) + 0.4;
        let mut out = [0.0; 3];
        let s = entropy_project_diag(&std, beta, &mut out);
        assert!((entropy_diag(&out) - beta).abs() < 1e-12);
        let g = [0.3, -1.0, 0.5];
        let mut an = [0.0; 3];
        entropy_project_diag_backward(&std, s, &out, &g, &mut an);
        let f = |x: &[f64]| {
            let mut o = [0.0; 3];
            entropy_project_diag(x, beta, &mut o);
            o.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>()
        };
        for j in 0..3 {
            let h = 1e-6;
            let mut p = std;
            let mut m = std;
            p[j] += h;
            m[j] -= h;
            let fd = (f(&p) - f(&m)) / (2.0 * h);
            assert!((fd - an[j]).abs() < FD_TOL, "j={j}: {fd} vs {}", an[j]);
        }
        // Above the bound nothing changes.
        assert_eq!(entropy_project_diag(&std, beta - 1.0, &mut out), 1.0);
        assert_eq!(out, std);
    }

    #[test]
    fn full_factor_gradient_matches_fd() {
        let d = 2;
        let l = [0.5, 0.0, 0.2, 0.8];
        let beta = entropy_full(&l, d) + 0.3;
        let mut out = [0.0; 4];
        let s = entropy_project_full(&l, d, beta, &mut out);
        assert!((entropy_full(&out, d) - beta).abs() < 1e-12);
        let g = [0.4, 0.0, -0.7, 0.2];
        let mut an = [0.0; 4];
        entropy_project_full_backward(&l, d, s, &out, &g, &mut an);
        let f = |x: &[f64]| {
            let mut o = [0.0; 4];
            entropy_project_full(x, d, beta, &mut o);
            o.iter().zip(&g).map(|(a, b)| a * b).sum::<f64>()
        };
        for k in [0, 2, 3] {
            let h = 1e-6;
            let mut p = l;
            let mut m = l;
            p[k] += h;
            m[k] -= h;
            let fd = (f(&p) - f(&m)) / (2.0 * h);
            assert!((fd - an[k]).abs() < FD_TOL, "k={k}: {fd} vs {}", an[k]);
        }
    }

    #[test]
    fn schedules_run_from_the_initial_to_the_target_entropy() {
        for schedule in [EntropySchedule::Linear, EntropySchedule::Exponential] {
            let c = EntropyControl {
                schedule,
                target_entropy: -2.0,
                temperature: 0.5,
                total_steps: 100,
            };
            assert_eq!(c.bound(3.0, 0), 3.0);
            let end = c.bound(3.0, 100);
            let expected = match schedule {
                EntropySchedule::Linear => -2.0,
                EntropySchedule::Exponential => -2.0 + 5.0 * 0.5f64.powi(10),
            };
            assert!((end - expected).abs() < 1e-12);
            assert!(c.bound(3.0, 50) < 3.0 && c.bound(3.0, 50) > end);
            assert_eq!(c.bound(3.0, 500), end);
        }
    }
}
