//! Normalised radial basis functions on a phase variable.
//!
//! With N basis functions, centres c_k and widths h_k,
//!
//! φ_k(z) = exp(−½ h_k (z − c_k)²) / (Σ_j exp(−½ h_j (z − c_j)²) + 1e-15)   (N > 1),
//!
//! and the un-normalised Gaussian for N = 1 (a single normalised basis would be constant).
//! Widths are h_k = b / (c_{k+1} − c_k)² with the bandwidth factor b, the last spacing
//! repeated.
//!
//! - Linear phase (ProMP): c_k = k/(N − 1) on [0, 1], so h = b (N − 1)².
//! - Exponential phase (DMP, ProDMP): c_k = exp(−α_z k/(N − 1)), the images of equally
//!   spaced scaled times.
//!
//! For N = 1 the centre is the phase at the start (0 for the linear phase, 1 for the
//! exponential one) and the width uses the whole phase range as its spacing. The reference
//! implementation fails for N = 1; this choice keeps a single basis well defined.

/// Added to the normaliser so that far outside all centres the basis stays finite.
pub const NORMALISER_EPS: f64 = 1e-15;

/// Normalised RBF basis: centres and widths on a phase variable.
#[derive(Clone, Debug, PartialEq)]
pub struct NormalizedRbf {
    centres: Vec<f64>,
    widths: Vec<f64>,
}

impl NormalizedRbf {
    /// Basis on the linear phase z ∈ [0, 1] with `n` functions and bandwidth factor `b`.
    /// `n` must be at least 1.
    pub fn linear(n: usize, b: f64) -> Self {
        let centres: Vec<f64> = if n == 1 {
            vec![0.0]
        } else {
            (0..n).map(|k| k as f64 / (n - 1) as f64).collect()
        };
        Self::from_centres(centres, b, 1.0)
    }

    /// Basis on the exponential phase x = exp(−α_z s) with `n` functions, bandwidth factor
    /// `b` and phase decay `alpha_phase`. `n` must be at least 1.
    pub fn exponential(n: usize, b: f64, alpha_phase: f64) -> Self {
        let centres: Vec<f64> = if n == 1 {
            vec![1.0]
        } else {
            (0..n)
                .map(|k| (-alpha_phase * k as f64 / (n - 1) as f64).exp())
                .collect()
        };
        Self::from_centres(centres, b, 1.0 - (-alpha_phase).exp())
    }

    fn from_centres(centres: Vec<f64>, b: f64, single_range: f64) -> Self {
        let n = centres.len();
        let widths = if n == 1 {
            vec![b / (single_range * single_range)]
        } else {
            let mut w: Vec<f64> = centres
                .windows(2)
                .map(|c| {
                    let d = c[1] - c[0];
                    b / (d * d)
                })
                .collect();
            w.push(w[n - 2]);
            w
        };
        Self { centres, widths }
    }

    /// Number of basis functions N.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Always false: a basis has at least one function.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Centres c_k on the phase axis.
    pub fn centres(&self) -> &[f64] {
        &self.centres
    }

    /// Widths h_k (inverse squared length scales on the phase axis).
    pub fn widths(&self) -> &[f64] {
        &self.widths
    }

    /// Writes φ_k(z) for all k into `values[..N]`. `values` must hold at least N entries.
    #[inline]
    pub fn eval(&self, z: f64, values: &mut [f64]) {
        let values = &mut values[..self.centres.len()];
        let mut sum = 0.0;
        for ((v, &c), &h) in values.iter_mut().zip(&self.centres).zip(&self.widths) {
            let d = z - c;
            let g = (-0.5 * h * d * d).exp();
            *v = g;
            sum += g;
        }
        if values.len() > 1 {
            let inv = 1.0 / (sum + NORMALISER_EPS);
            for v in values.iter_mut() {
                *v *= inv;
            }
        }
    }

    /// Writes φ_k(z) into `values[..N]` and dφ_k/dz into `derivatives[..N]`.
    ///
    /// With g_k the Gaussians and S = Σ g_j + ε: dφ_k/dz = g_k′/S − φ_k S′/S, where
    /// g_k′ = −h_k (z − c_k) g_k and S′ = Σ g_j′.
    #[inline]
    pub fn eval_with_derivative(&self, z: f64, values: &mut [f64], derivatives: &mut [f64]) {
        let n = self.centres.len();
        let values = &mut values[..n];
        let derivatives = &mut derivatives[..n];
        let mut sum = 0.0;
        let mut dsum = 0.0;
        for (((v, dv), &c), &h) in values
            .iter_mut()
            .zip(derivatives.iter_mut())
            .zip(&self.centres)
            .zip(&self.widths)
        {
            let d = z - c;
            let g = (-0.5 * h * d * d).exp();
            let dg = -h * d * g;
            *v = g;
            *dv = dg;
            sum += g;
            dsum += dg;
        }
        if n > 1 {
            let inv = 1.0 / (sum + NORMALISER_EPS);
            let ratio = dsum * inv;
            for (v, dv) in values.iter_mut().zip(derivatives.iter_mut()) {
                *v *= inv;
                *dv = *dv * inv - *v * ratio;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Tolerance for sums of a handful of O(1) terms.
    const SUM_TOL: f64 = 1e-13;

    /// S/(S + ε) computed directly from the centres and widths.
    fn expected_sum(basis: &NormalizedRbf, z: f64) -> f64 {
        let s: f64 = basis
            .centres()
            .iter()
            .zip(basis.widths())
            .map(|(c, h)| (-0.5 * h * (z - c) * (z - c)).exp())
            .sum();
        s / (s + NORMALISER_EPS)
    }

    /// Every row of a normalised basis sums to one up to the 1e-15 regulariser, i.e. to
    /// S/(S + ε) with S the sum of the Gaussians, for both phases and several sizes.
    #[test]
    fn rows_sum_to_one() {
        let mut worst: f64 = 0.0;
        // Phases a little beyond [0, 1] for the linear phase, and x = exp(−3 s) for
        // s ∈ [0, 2] for the exponential one (far outside all centres the regulariser
        // would dominate, which the phases never reach).
        let mut v = vec![0.0; 16];
        for n in 2..12 {
            for basis in [NormalizedRbf::linear(n, 3.0), NormalizedRbf::linear(n, 2.0)] {
                for i in 0..=200 {
                    let z = -0.2 + 1.4 * i as f64 / 200.0;
                    basis.eval(z, &mut v);
                    worst = worst.max((v[..n].iter().sum::<f64>() - expected_sum(&basis, z)).abs());
                }
            }
            let basis = NormalizedRbf::exponential(n, 3.0, 3.0);
            for i in 0..=200 {
                let x = (-3.0 * 2.0 * i as f64 / 200.0).exp();
                basis.eval(x, &mut v);
                worst = worst.max((v[..n].iter().sum::<f64>() - expected_sum(&basis, x)).abs());
            }
        }
        assert!(
            worst < SUM_TOL,
            "largest deviation of a row sum from 1: {worst}"
        );
    }

    /// The analytic phase derivative agrees with central differences, and the derivatives
    /// of a normalised basis sum to zero.
    #[test]
    fn derivative_matches_finite_differences() {
        let basis = NormalizedRbf::linear(6, 3.0);
        let (mut v, mut d, mut vp, mut vm) =
            (vec![0.0; 6], vec![0.0; 6], vec![0.0; 6], vec![0.0; 6]);
        let h = 1e-6;
        let (mut worst, mut worst_sum): (f64, f64) = (0.0, 0.0);
        for i in 0..=100 {
            let z = i as f64 / 100.0;
            basis.eval_with_derivative(z, &mut v, &mut d);
            basis.eval(z + h, &mut vp);
            basis.eval(z - h, &mut vm);
            for k in 0..6 {
                worst = worst.max((d[k] - (vp[k] - vm[k]) / (2.0 * h)).abs());
            }
            worst_sum = worst_sum.max(d.iter().sum::<f64>().abs());
        }
        assert!(worst < 1e-5, "largest derivative error {worst}");
        assert!(worst_sum < 1e-9, "largest derivative row sum {worst_sum}");
    }

    /// The spec's statement about zero-start padding: with one zero-start basis among six,
    /// the first learned basis still carries ≈ 0.18 of the weight at z = 0 for bandwidth 3
    /// and ≈ 0.27 for bandwidth 2.
    #[test]
    fn first_learned_basis_weight_at_start() {
        let mut v = vec![0.0; 6];
        NormalizedRbf::linear(6, 3.0).eval(0.0, &mut v);
        assert!((v[1] - 0.18).abs() < 0.01, "bandwidth 3: {}", v[1]);
        NormalizedRbf::linear(6, 2.0).eval(0.0, &mut v);
        assert!((v[1] - 0.27).abs() < 0.01, "bandwidth 2: {}", v[1]);
    }

    /// Linear-phase widths are b (N − 1)²; exponential centres are exp(−α_z k/(N − 1)).
    #[test]
    fn centres_and_widths_follow_the_formulas() {
        let b = NormalizedRbf::linear(5, 3.0);
        for &h in b.widths() {
            assert!((h - 3.0 * 16.0).abs() < 1e-9);
        }
        let e = NormalizedRbf::exponential(4, 2.0, 3.0);
        for (k, &c) in e.centres().iter().enumerate() {
            assert!((c - (-3.0 * k as f64 / 3.0).exp()).abs() < SUM_TOL);
        }
        let d = e.centres()[3] - e.centres()[2];
        assert!((e.widths()[3] - 2.0 / (d * d)).abs() < 1e-9);
        assert_eq!(NormalizedRbf::linear(1, 3.0).len(), 1);
    }
}
