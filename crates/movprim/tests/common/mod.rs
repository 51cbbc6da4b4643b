//! Helpers shared by the integration tests.
#![allow(dead_code)]

use movprim::{MovementPrimitive, MpConfig};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seeded RNG so every test run sees the same numbers.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Builds a configuration that the test expects to be valid.
pub fn build(config: impl Into<MpConfig>) -> MovementPrimitive {
    config.into().build().expect("valid configuration")
}

/// `n` values uniform in [lo, hi).
pub fn uniform(rng: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// A random parameter vector: phase parameters uniform within their bounds, weights in
/// [-scale, scale).
pub fn random_params(mp: &MovementPrimitive, rng: &mut ChaCha8Rng, scale: f64) -> Vec<f64> {
    let (lo, hi) = mp.param_bounds();
    (0..mp.num_params())
        .map(|i| {
            if lo[i].is_finite() {
                rng.random_range(lo[i]..=hi[i])
            } else {
                rng.random_range(-scale..scale)
            }
        })
        .collect()
}

/// Largest absolute elementwise difference.
pub fn max_abs_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len(), "length mismatch");
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Positions and velocities of one trajectory at arbitrary times.
pub fn eval(
    mp: &MovementPrimitive,
    params: &[f64],
    init_time: f64,
    init_pos: &[f64],
    init_vel: &[f64],
    times: &[f64],
) -> (Vec<f64>, Vec<f64>) {
    let n = times.len() * mp.num_dof();
    let (mut pos, mut vel) = (vec![0.0; n], vec![0.0; n]);
    mp.trajectory_into(
        params, init_time, init_pos, init_vel, times, &mut pos, &mut vel,
    )
    .expect("valid inputs");
    (pos, vel)
}

/// A uniform grid from `start` to `end` inclusive with `n` intervals.
pub fn grid(start: f64, end: f64, n: usize) -> Vec<f64> {
    (0..=n)
        .map(|i| start + (end - start) * i as f64 / n as f64)
        .collect()
}
