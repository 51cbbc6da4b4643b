//! Phase generators: map absolute time to the phase the basis functions live on.
//!
//! - Linear (ProMP): z(t) = clip((t − delay)/τ, 0, 1), so the movement holds its start
//!   before the delay and its end after delay + τ.
//! - Scaled time (DMP, ProDMP): s(t) = max(0, (t − delay)/τ), and the exponential phase
//!   x(s) = exp(−α_z s).
//!
//! All times are in seconds.

/// Linear phase z(t) = clip((t − delay)/τ, 0, 1) and its time derivative dz/dt in 1/s.
///
/// The derivative is 1/τ on the closed interval delay ≤ t ≤ delay + τ (one-sided at the
/// ends: the right derivative at the start, the left one at the end, so the last point of
/// a τ = duration movement still reports the velocity it arrives with) and 0 outside.
#[inline]
pub fn linear(t: f64, tau: f64, delay: f64) -> (f64, f64) {
    let u = (t - delay) / tau;
    if u < 0.0 {
        (0.0, 0.0)
    } else if u > 1.0 {
        (1.0, 0.0)
    } else {
        (u, 1.0 / tau)
    }
}

/// Scaled time s(t) = max(0, (t − delay)/τ), dimensionless: the DMP runs in s.
#[inline]
pub fn scaled_time(t: f64, tau: f64, delay: f64) -> f64 {
    let u = (t - delay) / tau;
    if u > 0.0 { u } else { 0.0 }
}

/// Exponential phase x(s) = exp(−α_z s) of the scaled time s.
#[inline]
pub fn exponential(s: f64, alpha_phase: f64) -> f64 {
    (-alpha_phase * s).exp()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    /// The linear phase is clipped to [0, 1] and its derivative matches central differences
    /// away from the kinks.
    #[test]
    fn linear_phase_clips_and_differentiates() {
        let (tau, delay) = (0.8, 0.1);
        assert_eq!(linear(0.0, tau, delay), (0.0, 0.0));
        assert_eq!(linear(2.0, tau, delay), (1.0, 0.0));
        let h = 1e-6;
        let mut max_err: f64 = 0.0;
        for i in 1..100 {
            let t = delay + tau * i as f64 / 100.0;
            let (_, d) = linear(t, tau, delay);
            let fd = (linear(t + h, tau, delay).0 - linear(t - h, tau, delay).0) / (2.0 * h);
            max_err = max_err.max((d - fd).abs());
        }
        assert!(max_err < 1e-6, "max derivative error {max_err}");
        // One-sided at the ends.
        assert!((linear(delay, tau, delay).1 - 1.0 / tau).abs() < TOL);
        assert!((linear(delay + tau, tau, delay).1 - 1.0 / tau).abs() < TOL);
    }

    /// Scaled time is zero before the delay and grows with slope 1/τ after it.
    #[test]
    fn scaled_time_starts_at_delay() {
        assert_eq!(scaled_time(0.05, 2.0, 0.1), 0.0);
        assert!((scaled_time(1.1, 2.0, 0.1) - 0.5).abs() < TOL);
        assert!((exponential(1.0, 3.0) - (-3.0f64).exp()).abs() < TOL);
    }
}
