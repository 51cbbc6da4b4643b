//! Scalar helpers: accurate small-argument functions and the float trait of the batch API.

/// A float type the batch API accepts (`f32` or `f64`). All arithmetic happens in `f64`;
/// the type only decides how values are read and written.
pub trait Real: Copy + Send + Sync + 'static + core::fmt::Debug {
    /// Widens to `f64` (exact for both implementors).
    fn to_f64(self) -> f64;
    /// Rounds an `f64` to this type.
    fn from_f64(x: f64) -> Self;
}

impl Real for f64 {
    #[inline]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x
    }
}

impl Real for f32 {
    #[inline]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline]
    fn from_f64(x: f64) -> Self {
        x as f32
    }
}

/// Below this magnitude the series forms of [`x_minus_log1p`] and [`psi`] are used; at the
/// threshold the ninth-order truncation error is below 1e-17 relative, and above it the
/// closed forms lose at most `2ε_mach / |x| ≤ 2e-14` relative to cancellation.
pub const SERIES_THRESHOLD: f64 = 0.01;

/// `x − ln(1 + x)` for `x > −1`, accurate to a few ulps also for tiny `|x|` (where the
/// naive formula cancels). Equals `Σ_{k≥2} (−x)^k / k`.
#[inline]
pub fn x_minus_log1p(x: f64) -> f64 {
    if x.abs() < SERIES_THRESHOLD {
        // Horner form of x²/2 − x³/3 + x⁴/4 − … − x¹¹/11.
        let mut s = -1.0 / 11.0;
        for k in (2..=10).rev() {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            s = sign / k as f64 + x * s;
        }
        x * x * s
    } else {
        x - x.ln_1p()
    }
}

/// `ψ(y) = ln(1 + y) − y / (1 + y)` for `y > −1`: twice the KL covariance part of one
/// whitened eigen-direction whose precision ratio is `1 + y`. Accurate for tiny `|y|`
/// (series `Σ_{k≥2} (−1)^k (k−1)/k · y^k`).
#[inline]
pub fn psi(y: f64) -> f64 {
    if y.abs() < SERIES_THRESHOLD {
        let mut s = -10.0 / 11.0;
        for k in (2..=10).rev() {
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            s = sign * (k as f64 - 1.0) / k as f64 + y * s;
        }
        y * y * s
    } else {
        y.ln_1p() - y / (1.0 + y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relative accuracy demanded against a reference that sums 60 series terms: the
    /// series branch is good to a few ulps, the closed form just above the threshold to
    /// `2ε_mach/|x| ≈ 2.2e-14`.
    const REL_TOL: f64 = 3e-14;

    fn x_minus_log1p_ref(x: f64) -> f64 {
        let mut s = 0.0;
        let mut p = x;
        for k in 2..60 {
            p *= -x;
            s -= p / k as f64;
        }
        // p_k = (−1)^(k−1) x^k after k−1 multiplications; term = (−1)^k x^k / k.
        s
    }

    #[test]
    fn series_and_closed_forms_agree_near_the_threshold() {
        for &x in &[
            -0.0099, -0.005, -1e-4, -1e-8, 1e-12, 1e-6, 0.003, 0.0099, 0.0101,
        ] {
            let r = x_minus_log1p_ref(x);
            let v = x_minus_log1p(x);
            assert!(
                ((v - r) / r).abs() < REL_TOL,
                "x={x}: {v:e} vs {r:e} (rel {:e})",
                ((v - r) / r).abs()
            );
            // ψ(y) = x_minus_log1p(y) − y²/(1+y) + …; check via its own identity
            // ψ(y) = ln(1+y) − y/(1+y) = (y − ln(1+y)) · (−1) + y²/(1+y).
            let psi_ref = -r + x * x / (1.0 + x);
            let p = psi(x);
            assert!(
                ((p - psi_ref) / psi_ref).abs() < 1e-12,
                "y={x}: {p:e} vs {psi_ref:e}"
            );
        }
    }

    #[test]
    fn closed_forms_for_large_arguments() {
        for &x in &[-0.9, -0.5, 0.5, 3.0, 1e6] {
            assert_eq!(x_minus_log1p(x), x - x.ln_1p());
            assert_eq!(psi(x), x.ln_1p() - x / (1.0 + x));
        }
    }
}
