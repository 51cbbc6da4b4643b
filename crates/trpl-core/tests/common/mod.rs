//! Shared generators and error measures for the integration tests.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// A seeded generator (every test is reproducible).
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Log-uniform sample in `[lo, hi)` (the hard ranges of examples/bound_fuzz.rs).
pub fn log_uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    10f64.powf(rng.random_range(lo.log10()..hi.log10()))
}

/// Standard normal sample (Box–Muller; deterministic, not fast).
pub fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let u1: f64 = rng.random_range(f64::MIN_POSITIVE..1.0);
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Uniform sample in `[lo, hi)`.
pub fn uniform(rng: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    rng.random_range(lo..hi)
}

/// `n` vectors of length `d` with entries in `[-scale, scale)`.
pub fn vectors(rng: &mut ChaCha8Rng, n: usize, d: usize, scale: f64) -> Vec<f64> {
    (0..n * d).map(|_| uniform(rng, -scale, scale)).collect()
}

/// `n` std vectors with entries in `[lo, hi)`.
pub fn stds(rng: &mut ChaCha8Rng, n: usize, d: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n * d).map(|_| uniform(rng, lo, hi)).collect()
}

/// Multiplies each std by `exp(u)`, `u ∈ [-scale, scale)`.
pub fn perturb_stds(rng: &mut ChaCha8Rng, std: &[f64], scale: f64) -> Vec<f64> {
    std.iter()
        .map(|s| s * uniform(rng, -scale, scale).exp())
        .collect()
}

/// `n` well-conditioned lower-triangular factors with positive diagonals.
pub fn chols(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * d * d];
    let off = 0.4 / (d as f64).sqrt();
    for l in out.chunks_exact_mut(d * d) {
        for i in 0..d {
            for j in 0..i {
                l[i * d + j] = uniform(rng, -off, off);
            }
            l[i * d + i] = uniform(rng, 0.5, 1.5);
        }
    }
    out
}

/// Adds a random lower-triangular perturbation of relative size `scale` (diagonals are
/// multiplied by `exp(u)` so they stay positive).
pub fn perturb_chols(rng: &mut ChaCha8Rng, chol: &[f64], d: usize, scale: f64) -> Vec<f64> {
    let mut out = chol.to_vec();
    let off = scale / (d as f64).sqrt();
    for l in out.chunks_exact_mut(d * d) {
        for i in 0..d {
            for j in 0..i {
                l[i * d + j] += uniform(rng, -off, off);
            }
            l[i * d + i] *= uniform(rng, -scale, scale).exp();
        }
    }
    out
}

/// A random lower-triangular direction (upper triangle zero).
pub fn lower_direction(rng: &mut ChaCha8Rng, n: usize, d: usize) -> Vec<f64> {
    let mut out = vec![0.0; n * d * d];
    for l in out.chunks_exact_mut(d * d) {
        for i in 0..d {
            for j in 0..=i {
                l[i * d + j] = uniform(rng, -1.0, 1.0);
            }
        }
    }
    out
}

/// `Σ x_i y_i`.
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// `x + h v`.
pub fn axpy(x: &[f64], h: f64, v: &[f64]) -> Vec<f64> {
    x.iter().zip(v).map(|(a, b)| a + h * b).collect()
}

/// Relative difference `|a − b| / max(|a|, |b|, floor)`.
pub fn rel_err(a: f64, b: f64, floor: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(floor)
}

/// Largest absolute entry-wise difference.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// `L Lᵀ` of every `d × d` factor in a batch.
pub fn grams(chol: &[f64], d: usize) -> Vec<f64> {
    let mut out = vec![0.0; chol.len()];
    for (l, s) in chol.chunks_exact(d * d).zip(out.chunks_exact_mut(d * d)) {
        for i in 0..d {
            for j in 0..d {
                s[i * d + j] = (0..d).map(|k| l[i * d + k] * l[j * d + k]).sum();
            }
        }
    }
    out
}

/// Diagonal Cholesky factors `diag(std)` of a batch of std vectors.
pub fn diag_chols(std: &[f64], d: usize) -> Vec<f64> {
    let n = std.len() / d;
    let mut out = vec![0.0; n * d * d];
    for s in 0..n {
        for i in 0..d {
            out[s * d * d + i * d + i] = std[s * d + i];
        }
    }
    out
}
