//! Helpers shared by the integration tests.
#![allow(dead_code)]

use movprim::basis::NormalizedRbf;
use movprim::{DmpConfig, MovementPrimitive, MpConfig, phase};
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

/// DMP forcing term s_w x(s) Σ φ_k(x(s)) w_k written directly from the formula.
pub fn dmp_forcing(c: &DmpConfig, basis: &NormalizedRbf, s: f64, w: &[f64]) -> f64 {
    let x = phase::exponential(s, c.alpha_phase);
    let mut phi = vec![0.0; basis.len()];
    basis.eval(x, &mut phi);
    let k0 = c.common.num_basis_zero_start;
    c.common.weight_scale
        * x
        * (0..c.common.num_basis)
            .map(|k| phi[k0 + k] * w[k])
            .sum::<f64>()
}

/// Classical RK4 on the DMP in scaled time with a fine fixed step, independent of the
/// crate's scheme; returns the position at each requested scaled time.
pub fn rk4_positions(c: &DmpConfig, w: &[f64], goal: f64, y0: f64, s_out: &[f64]) -> Vec<f64> {
    let total = c.common.num_basis + c.common.num_basis_zero_start + c.common.num_basis_zero_goal;
    let basis = NormalizedRbf::exponential(total, c.common.basis_bandwidth_factor, c.alpha_phase);
    let (alpha, beta, g) = (c.alpha, c.alpha / 4.0, c.goal_scale * goal);
    let rhs = |s: f64, y: f64, v: f64| {
        (
            v,
            alpha * (beta * (g - y) - v) + dmp_forcing(c, &basis, s, w),
        )
    };
    let h: f64 = 1e-4;
    let (mut s, mut y, mut v) = (0.0, y0, 0.0);
    let mut out = Vec::new();
    for &target in s_out {
        while s < target - 1e-12 {
            let step = h.min(target - s);
            let (k1y, k1v) = rhs(s, y, v);
            let (k2y, k2v) = rhs(s + step / 2.0, y + step / 2.0 * k1y, v + step / 2.0 * k1v);
            let (k3y, k3v) = rhs(s + step / 2.0, y + step / 2.0 * k2y, v + step / 2.0 * k2v);
            let (k4y, k4v) = rhs(s + step, y + step * k3y, v + step * k3v);
            y += step / 6.0 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y);
            v += step / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            s += step;
        }
        out.push(y);
    }
    out
}
