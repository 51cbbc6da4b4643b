//! The 1-D dual of the KL covariance projection, solved by safeguarded Newton.
//!
//! In the basis that whitens the reference covariance (`Σ_o = L_o L_oᵀ`) and diagonalises
//! the new precision, `A = L_oᵀ Σ⁻¹ L_o = V diag(a) Vᵀ` (in the diagonal case simply
//! `a_i = σ_o,i² / σ_i²`). The projected precision `Σ̃⁻¹ = (η Σ_o⁻¹ + Σ⁻¹)/(η + 1)` then has
//! whitened eigenvalues `z_i = (η + a_i)/(η + 1) = 1 + t c_i` with `t = 1/(1 + η)`,
//! `c_i = a_i − 1 > −1`, and
//!
//! ```text
//! KL_Σ(η) = KL_Σ(Σ̃(η) ‖ Σ_o) = ½ Σ_i ψ(t c_i),   ψ(y) = ln(1 + y) − y / (1 + y).
//! ```
//!
//! `KL_Σ(η) = ε_Σ` is exactly the optimality condition `g′(η) = ε_Σ − KL_Σ(η) = 0` of the
//! dual `g`. `KL_Σ` falls strictly from `KL_Σ(0) = KL_Σ(Σ ‖ Σ_o)` to 0 and is convex in η
//! (`d²/dη² ψ = y² (3 + y) / ((1 + η)² (1 + y)³) > 0`), so the tangent at `η = 0` gives a
//! positive lower bound `η_lo = (KL_Σ(0) − ε_Σ) / (−KL_Σ′(0))`. Since
//! `ψ(y) ≤ y² / (2 (1 + min(y, 0)))`, `KL_Σ(η) ≤ Σ c_i² / (4 η²)`, so
//! `η_hi = √(Σ c_i² / (4 ε_Σ))` is an upper bound.
//!
//! Within `[η_lo, η_hi]` we run Newton's method on `F(u) = ln KL_Σ(eᵘ) − ln ε_Σ` in
//! `u = ln η`. For large η, `KL_Σ ≈ Σ c_i² / (4 (1 + η)²)`, so `F` is nearly linear in `u`
//! and Newton converges in a handful of steps from the guess `η₀ = η_hi − 1`. Every step
//! that would leave the current bracket is replaced by bisection in `ln η`, so the
//! iteration always converges. The iterate is η itself (not `t`): near `η = 0`, `t` is too
//! close to 1 to resolve `z_i = t (η + a_i)` when some `a_i` is tiny.
//!
//! Stopping rule (the documented tolerance): `|KL_Σ(η) − ε_Σ| ≤ KL_REL_TOL · ε_Σ`
//! ([`KL_REL_TOL`] = 1e-12), or the bracket has shrunk to a relative width of `8 ε_mach`.
//! After [`MAX_ITERATIONS`] evaluations without either, the feasible end of the bracket
//! (`KL_Σ ≤ ε_Σ`) is returned with `converged = false`; no NaN is ever produced for valid
//! input.

use crate::numeric::{SERIES_THRESHOLD, psi};

/// Relative tolerance on the constraint `KL_Σ = ε_Σ` at which the solver stops.
pub const KL_REL_TOL: f64 = 1e-12;

/// Iteration cap; bisection alone would need at most ~60 steps for the widest bracket.
pub const MAX_ITERATIONS: u32 = 100;

/// The solution of the dual for one state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EtaSolution {
    /// `t = 1 / (1 + η)`, the weight of the new precision in the projected precision.
    pub t: f64,
    /// The Lagrange multiplier `η = (1 − t) / t ≥ 0`.
    pub eta: f64,
    /// `KL_Σ(Σ̃ ‖ Σ_o)` at the last evaluation (when converged, the returned η has had one
    /// further Newton correction, so its KL is closer still to ε_Σ).
    pub kl: f64,
    /// Number of KL evaluations.
    pub iterations: u32,
    /// Whether the stopping rule was met (otherwise the feasible end of the bracket).
    pub converged: bool,
}

/// `(KL_Σ(η), dKL_Σ/dη)` for the whitened precision ratios `a` (`c_i = a_i − 1`).
///
/// The whitened projected precision `z_i = (η + a_i)/(1 + η) = 1 + t c_i` is evaluated as
/// `t (η + a_i)`, a product of non-negative terms, so it keeps full relative accuracy for
/// every `η ≥ 0`, also when `a_i ≪ 1` (a new variance far larger than the old one) and
/// `η ≪ 1`, where `t = 1/(1 + η)` itself is too close to 1 to resolve `z_i`.
#[inline]
pub fn kl_at(eta: f64, a: &[f64], max_abs_c: f64) -> (f64, f64) {
    let t = 1.0 / (1.0 + eta);
    // dKL/dt = ½ Σ c_i y_i / z_i², and dt/dη = −t².
    let mut dkl_dt = 0.0;
    let kl = if t * max_abs_c < SERIES_THRESHOLD {
        let mut kl = 0.0;
        for &ai in a {
            let c = ai - 1.0;
            let y = t * c;
            let u = 1.0 / (t * (eta + ai));
            kl += psi(y);
            dkl_dt += c * y * u * u;
        }
        0.5 * kl
    } else {
        // ψ summed as ln Π z_i − Σ y_i/z_i: one logarithm per evaluation. The product is
        // renormalised so that it can neither overflow nor underflow.
        let mut log_prod = 0.0;
        let mut prod = 1.0;
        let mut sum_w = 0.0;
        for &ai in a {
            let c = ai - 1.0;
            let z = t * (eta + ai);
            let u = 1.0 / z;
            let w = t * c * u;
            sum_w += w;
            dkl_dt += c * w * u;
            prod *= z;
            if !(1e-100..=1e100).contains(&prod) {
                log_prod += prod.ln();
                prod = 1.0;
            }
        }
        (0.5 * (log_prod + prod.ln() - sum_w)).max(0.0)
    };
    (kl, -0.5 * dkl_dt * t * t)
}

/// Solves `KL_Σ(η) = eps` for `η > 0` given the whitened precision ratios `a_i > 0`.
/// The caller guarantees that the constraint is active, i.e. `KL_Σ(0) > eps > 0`.
pub fn solve(a: &[f64], eps: f64) -> EtaSolution {
    let mut max_abs_c = 0.0f64;
    let mut sum_c2 = 0.0;
    for &ai in a {
        let c = ai - 1.0;
        max_abs_c = max_abs_c.max(c.abs());
        sum_c2 += c * c;
    }
    // KL_Σ is convex and decreasing in η, so the tangent at η = 0 reaches ε before the
    // function does: a positive lower bound. The upper bound is the analytic one.
    let (kl0, dkl0) = kl_at(0.0, a, max_abs_c);
    let mut lo = if dkl0 < 0.0 {
        ((kl0 - eps) / -dkl0).max(f64::MIN_POSITIVE)
    } else {
        f64::MIN_POSITIVE
    };
    let mut hi = (sum_c2 / (4.0 * eps)).sqrt();
    if hi.partial_cmp(&lo) != Some(core::cmp::Ordering::Greater) {
        hi = lo * 2.0;
    }
    let mut kl_hi = f64::NAN;
    // For large η, KL_Σ ≈ Σ c_i² / (4 (1 + η)²): the asymptotic guess is `hi − 1`.
    let guess = hi - 1.0;
    let mut eta = if guess > lo && guess < hi {
        guess
    } else {
        (lo * hi).sqrt()
    };
    let ln_eps = eps.ln();
    let mut iterations = 1; // the evaluation at η = 0
    while iterations < MAX_ITERATIONS {
        iterations += 1;
        let (kl, dkl) = kl_at(eta, a, max_abs_c);
        let done = (kl - eps).abs() <= KL_REL_TOL * eps;
        if !done {
            if kl > eps {
                lo = eta;
            } else {
                hi = eta;
                kl_hi = kl;
            }
            if hi / lo - 1.0 <= 8.0 * f64::EPSILON {
                break;
            }
        }
        // Newton step on F(u) = ln KL − ln ε in u = ln η: Δu = −F / F′, F′ = η KL′ / KL.
        let slope = eta * dkl / kl;
        let step = -(kl.ln() - ln_eps) / slope;
        let eta_new = eta * step.exp();
        let newton_ok = slope < 0.0 && eta_new > lo && eta_new < hi;
        if done {
            // One free Newton correction from the last evaluation squares the residual, so
            // the returned η sits at rounding level instead of anywhere below the
            // tolerance (this keeps η a smooth function of the input).
            let eta = if newton_ok { eta_new } else { eta };
            return solution(eta, kl, iterations, true);
        }
        eta = if newton_ok { eta_new } else { (lo * hi).sqrt() };
    }
    // Best feasible iterate: the upper end of the bracket has KL_Σ ≤ ε.
    let converged = hi / lo - 1.0 <= 8.0 * f64::EPSILON;
    if kl_hi.is_nan() {
        kl_hi = kl_at(hi, a, max_abs_c).0;
    }
    solution(hi, kl_hi, iterations, converged)
}

fn solution(eta: f64, kl: f64, iterations: u32, converged: bool) -> EtaSolution {
    EtaSolution {
        t: 1.0 / (1.0 + eta),
        eta,
        kl,
        iterations,
        converged,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative accuracy of the constraint the solver must reach (the issue asks 1e-8).
    const CONSTRAINT_TOL: f64 = 1e-8;

    /// Element-wise reference: `ψ` per direction, with `z = (1 − t) + t a` for the
    /// closed form.
    fn kl_direct(eta: f64, a: &[f64]) -> f64 {
        0.5 * a
            .iter()
            .map(|&ai| {
                let y = (ai - 1.0) / (1.0 + eta);
                if y.abs() < SERIES_THRESHOLD {
                    psi(y)
                } else {
                    let z = (eta + ai) / (1.0 + eta);
                    z.ln() - y / z
                }
            })
            .sum::<f64>()
    }

    #[test]
    fn converges_for_wide_ranges_of_offsets_and_bounds() {
        let cases: Vec<Vec<f64>> = vec![
            vec![1.5],
            vec![0.1, 4.0, 1.01],
            vec![1e8, 1e-8, 1.3],
            (0..35)
                .map(|i| 1.0 + (i as f64 * 0.37).sin() * 0.9)
                .collect(),
            vec![1.001; 7],
        ];
        let mut worst: f64 = 0.0;
        let mut max_iter = 0;
        for a in &cases {
            let kl1 = kl_direct(0.0, a);
            for &frac in &[1e-12, 1e-6, 1e-3, 0.1, 0.5, 0.999_999] {
                let eps = kl1 * frac;
                let sol = solve(a, eps);
                assert!(sol.converged, "a={a:?} eps={eps:e}: {sol:?}");
                let rel = (kl_direct(sol.eta, a) - eps).abs() / eps;
                worst = worst.max(rel);
                max_iter = max_iter.max(sol.iterations);
                assert!(rel < CONSTRAINT_TOL, "a={a:?} eps={eps:e}: rel err {rel:e}");
            }
        }
        assert!(max_iter <= 40, "worst iteration count {max_iter}");
        assert!(
            worst < CONSTRAINT_TOL,
            "worst relative constraint error {worst:e}"
        );
    }

    #[test]
    fn derivative_matches_finite_differences() {
        let a = [1.7, 0.6, 3.5, 1.001];
        let m = 2.5;
        for &eta in &[1e-4, 0.1, 3.0, 1e4] {
            let h = 1e-6 * eta;
            let fd = (kl_at(eta + h, &a, m).0 - kl_at(eta - h, &a, m).0) / (2.0 * h);
            let an = kl_at(eta, &a, m).1;
            assert!(
                ((fd - an) / an).abs() < 1e-6,
                "eta={eta}: fd {fd:e} vs {an:e}"
            );
        }
    }
}
