//! Divergences between Gaussians (mean and covariance parts), log-density and entropy.
//!
//! All functions take one state: slices of length `d` for means and standard deviations,
//! row-major `d × d` lower-triangular Cholesky factors `L` (`Σ = L Lᵀ`) for full
//! covariances. `p` is the first argument of the divergence (the new policy), `q` the
//! second (the reference). The parts are
//!
//! * KL: `m = ½ (μ_p − μ_q)ᵀ Σ_q⁻¹ (μ_p − μ_q)` and
//!   `c = ½ (tr(Σ_q⁻¹ Σ_p) − d + log|Σ_q| − log|Σ_p|)`, so `KL(p‖q) = m + c` exactly
//!   (note the ½ in the mean part: the paper's appendix writes ω without it, the true KL
//!   and the reference code have it);
//! * W2: `m = ‖μ_p − μ_q‖²`, `c = tr(Σ_q + Σ_p − 2 S_q S_p) = ‖S_p − S_q‖²_F` with
//!   `S = Σ^{1/2}` (the "commutative" form the reference uses);
//! * precision-scaled W2: `m = (μ_p − μ_q)ᵀ Σ_q⁻¹ (μ_p − μ_q)`,
//!   `c = tr(I + S_q⁻¹ Σ_p S_q⁻¹ − 2 S_q⁻¹ S_p) = ‖S_q⁻¹ S_p − I‖²_F`;
//! * Frobenius: `m = ‖μ_p − μ_q‖²`, `c = ‖Σ_p − Σ_q‖²_F`.
//!
//! Functions for full covariances take a [`FullScratch`] so they allocate nothing.

use crate::config::{MeanMetric, ProjectionKind};
use crate::linalg;
use crate::numeric::x_minus_log1p;

/// `ln(2π)`.
pub const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// Reusable buffers for the full-covariance functions of one dimension `d`.
#[derive(Debug, Clone)]
pub struct FullScratch {
    d: usize,
    /// `d × d` buffers.
    pub(crate) m: [Vec<f64>; 12],
    /// Length-`d` buffers.
    pub(crate) v: [Vec<f64>; 4],
    /// A `2d × d` buffer.
    pub(crate) wide: Vec<f64>,
}

impl FullScratch {
    /// Buffers for dimension `d` (allocated once, reused for every state).
    pub fn new(d: usize) -> Self {
        Self {
            d,
            m: std::array::from_fn(|_| vec![0.0; d * d]),
            v: std::array::from_fn(|_| vec![0.0; d]),
            wide: vec![0.0; 2 * d * d],
        }
    }

    /// The dimension these buffers serve.
    pub fn dim(&self) -> usize {
        self.d
    }
}

/// Squared Euclidean distance `‖a − b‖²`.
#[inline]
pub fn euclidean_sq(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum()
}

/// Squared Mahalanobis distance `(a − b)ᵀ diag(std)⁻² (a − b)`.
#[inline]
pub fn mahalanobis_sq_diag(a: &[f64], b: &[f64], std: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .zip(std)
        .map(|((x, y), s)| {
            let z = (x - y) / s;
            z * z
        })
        .sum()
}

/// Squared Mahalanobis distance `(a − b)ᵀ (L Lᵀ)⁻¹ (a − b)`; `tmp` has length `d`.
pub fn mahalanobis_sq_full(a: &[f64], b: &[f64], chol: &[f64], tmp: &mut [f64]) -> f64 {
    let d = a.len();
    for i in 0..d {
        tmp[i] = a[i] - b[i];
    }
    linalg::solve_lower_vec(chol, &mut tmp[..d], d);
    linalg::dot(&tmp[..d], &tmp[..d])
}

/// Mean part of the divergence `kind` between diagonal Gaussians (depends on `q`'s std).
pub fn mean_part_diag(kind: ProjectionKind, mean_p: &[f64], mean_q: &[f64], std_q: &[f64]) -> f64 {
    match kind.mean_metric() {
        MeanMetric::Euclidean => euclidean_sq(mean_p, mean_q),
        m => m.factor() * mahalanobis_sq_diag(mean_p, mean_q, std_q),
    }
}

/// Mean part of the divergence `kind` for full covariances (`chol_q` is `q`'s factor).
pub fn mean_part_full(
    kind: ProjectionKind,
    mean_p: &[f64],
    mean_q: &[f64],
    chol_q: &[f64],
    scratch: &mut FullScratch,
) -> f64 {
    match kind.mean_metric() {
        MeanMetric::Euclidean => euclidean_sq(mean_p, mean_q),
        m => m.factor() * mahalanobis_sq_full(mean_p, mean_q, chol_q, &mut scratch.v[0]),
    }
}

/// KL covariance part `½ Σ_i (ρ_i² − 1 − ln ρ_i²)`, `ρ_i = σ_p,i / σ_q,i`, accurate also
/// when `p ≈ q`.
pub fn kl_cov_part_diag(std_p: &[f64], std_q: &[f64]) -> f64 {
    0.5 * std_p
        .iter()
        .zip(std_q)
        .map(|(&sp, &sq)| x_minus_log1p((sp - sq) * (sp + sq) / (sq * sq)))
        .sum::<f64>()
}

/// W2 covariance part `Σ_i (σ_p,i − σ_q,i)²`.
pub fn w2_cov_part_diag(std_p: &[f64], std_q: &[f64]) -> f64 {
    euclidean_sq(std_p, std_q)
}

/// Precision-scaled W2 covariance part `Σ_i (σ_p,i / σ_q,i − 1)²`.
pub fn w2_prec_cov_part_diag(std_p: &[f64], std_q: &[f64]) -> f64 {
    std_p
        .iter()
        .zip(std_q)
        .map(|(&sp, &sq)| {
            let z = (sp - sq) / sq;
            z * z
        })
        .sum()
}

/// Frobenius covariance part `Σ_i (σ_p,i² − σ_q,i²)²`.
pub fn frob_cov_part_diag(std_p: &[f64], std_q: &[f64]) -> f64 {
    std_p
        .iter()
        .zip(std_q)
        .map(|(&sp, &sq)| {
            let z = (sp - sq) * (sp + sq);
            z * z
        })
        .sum()
}

/// Covariance part of the divergence `kind` between diagonal Gaussians.
pub fn cov_part_diag(kind: ProjectionKind, std_p: &[f64], std_q: &[f64]) -> f64 {
    match kind {
        ProjectionKind::Kl => kl_cov_part_diag(std_p, std_q),
        ProjectionKind::W2 => w2_cov_part_diag(std_p, std_q),
        ProjectionKind::W2Prec => w2_prec_cov_part_diag(std_p, std_q),
        ProjectionKind::Frobenius => frob_cov_part_diag(std_p, std_q),
    }
}

/// KL covariance part for Cholesky factors: with `N = L_q⁻¹ L_p`,
/// `½ (‖N‖²_F − d − 2 Σ ln N_ii)`, evaluated term-wise so that `p ≈ q` keeps full
/// relative accuracy.
pub fn kl_cov_part_full(chol_p: &[f64], chol_q: &[f64], scratch: &mut FullScratch) -> f64 {
    let d = scratch.d;
    let n = &mut scratch.m[0];
    n.copy_from_slice(&chol_p[..d * d]);
    linalg::solve_lower_mat(chol_q, n, d);
    let mut s = 0.0;
    for i in 0..d {
        for j in 0..i {
            s += n[i * d + j] * n[i * d + j];
        }
        let nii = n[i * d + i];
        s += x_minus_log1p((nii - 1.0) * (nii + 1.0));
    }
    0.5 * s
}

/// Symmetric square root `S = (L Lᵀ)^{1/2}` of a covariance given by its Cholesky factor,
/// plus (optionally) its inverse. Uses buffers `m[8..12]` of the scratch.
pub(crate) fn sqrtm_from_chol(
    chol: &[f64],
    d: usize,
    f: &mut [f64],
    vt: &mut [f64],
    w: &mut [f64],
    s: &mut [f64],
    s_inv: Option<&mut [f64]>,
) {
    f[..d * d].copy_from_slice(&chol[..d * d]);
    linalg::gram_eigen(f, d, vt, w);
    for x in w.iter_mut().take(d) {
        *x = x.max(0.0).sqrt();
    }
    linalg::from_eigen(vt, w, s, d);
    if let Some(s_inv) = s_inv {
        for x in w.iter_mut().take(d) {
            *x = 1.0 / *x;
        }
        linalg::from_eigen(vt, w, s_inv, d);
        for x in w.iter_mut().take(d) {
            *x = 1.0 / *x;
        }
    }
}

/// W2 covariance part `‖S_p − S_q‖²_F` for Cholesky factors.
pub fn w2_cov_part_full(chol_p: &[f64], chol_q: &[f64], scratch: &mut FullScratch) -> f64 {
    let d = scratch.d;
    let [sp, sq, f, vt, ..] = &mut scratch.m;
    let w = &mut scratch.v[0];
    sqrtm_from_chol(chol_p, d, f, vt, w, sp, None);
    sqrtm_from_chol(chol_q, d, f, vt, w, sq, None);
    euclidean_sq(sp, sq)
}

/// Precision-scaled W2 covariance part `‖S_q⁻¹ S_p − I‖²_F` for Cholesky factors.
pub fn w2_prec_cov_part_full(chol_p: &[f64], chol_q: &[f64], scratch: &mut FullScratch) -> f64 {
    let d = scratch.d;
    let [sp, sq, f, vt, sq_inv, prod, ..] = &mut scratch.m;
    let w = &mut scratch.v[0];
    sqrtm_from_chol(chol_p, d, f, vt, w, sp, None);
    sqrtm_from_chol(chol_q, d, f, vt, w, sq, Some(sq_inv));
    for (x, y) in sp.iter_mut().zip(sq.iter()) {
        *x -= y;
    }
    linalg::matmul(sq_inv, sp, prod, d);
    linalg::dot(prod, prod)
}

/// Frobenius covariance part `‖L_p L_pᵀ − L_q L_qᵀ‖²_F`.
pub fn frob_cov_part_full(chol_p: &[f64], chol_q: &[f64], scratch: &mut FullScratch) -> f64 {
    let d = scratch.d;
    let [a, b, ..] = &mut scratch.m;
    linalg::gram_lower(chol_p, a, d);
    linalg::gram_lower(chol_q, b, d);
    euclidean_sq(a, b)
}

/// Covariance part of the divergence `kind` for Cholesky factors.
pub fn cov_part_full(
    kind: ProjectionKind,
    chol_p: &[f64],
    chol_q: &[f64],
    scratch: &mut FullScratch,
) -> f64 {
    match kind {
        ProjectionKind::Kl => kl_cov_part_full(chol_p, chol_q, scratch),
        ProjectionKind::W2 => w2_cov_part_full(chol_p, chol_q, scratch),
        ProjectionKind::W2Prec => w2_prec_cov_part_full(chol_p, chol_q, scratch),
        ProjectionKind::Frobenius => frob_cov_part_full(chol_p, chol_q, scratch),
    }
}

/// Log-density `ln N(x; μ, diag(σ²))`.
pub fn log_density_diag(x: &[f64], mean: &[f64], std: &[f64]) -> f64 {
    let d = x.len() as f64;
    let log_det: f64 = std.iter().map(|s| s.ln()).sum();
    -0.5 * mahalanobis_sq_diag(x, mean, std) - log_det - 0.5 * d * LN_2PI
}

/// Log-density `ln N(x; μ, L Lᵀ)`; `tmp` has length `d`.
pub fn log_density_full(x: &[f64], mean: &[f64], chol: &[f64], tmp: &mut [f64]) -> f64 {
    let d = x.len();
    let log_det: f64 = (0..d).map(|i| chol[i * d + i].ln()).sum();
    -0.5 * mahalanobis_sq_full(x, mean, chol, tmp) - log_det - 0.5 * d as f64 * LN_2PI
}

/// Differential entropy `½ d (1 + ln 2π) + Σ ln σ_i` of `N(μ, diag(σ²))`, in nats.
pub fn entropy_diag(std: &[f64]) -> f64 {
    let d = std.len() as f64;
    0.5 * d * (1.0 + LN_2PI) + std.iter().map(|s| s.ln()).sum::<f64>()
}

/// Differential entropy `½ d (1 + ln 2π) + Σ ln L_ii` of `N(μ, L Lᵀ)`, in nats.
pub fn entropy_full(chol: &[f64], d: usize) -> f64 {
    0.5 * d as f64 * (1.0 + LN_2PI) + (0..d).map(|i| chol[i * d + i].ln()).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    #[test]
    fn kl_parts_sum_to_the_closed_form_kl_in_1d() {
        // KL(N(μp, sp²) ‖ N(μq, sq²)) = ln(sq/sp) + (sp² + (μp − μq)²)/(2 sq²) − ½.
        let cases: [(f64, f64, f64, f64); 3] = [
            (0.3, 0.7, -0.2, 1.3),
            (1.0, 2.0, 1.0, 2.0),
            (5.0, 0.1, 4.0, 3.0),
        ];
        for &(mp, sp, mq, sq) in &cases {
            let closed = (sq / sp).ln() + (sp * sp + (mp - mq) * (mp - mq)) / (2.0 * sq * sq) - 0.5;
            let parts = mean_part_diag(ProjectionKind::Kl, &[mp], &[mq], &[sq])
                + kl_cov_part_diag(&[sp], &[sq]);
            assert!((parts - closed).abs() < TOL, "{parts} vs {closed}");
            let mut scratch = FullScratch::new(1);
            let full = mean_part_full(ProjectionKind::Kl, &[mp], &[mq], &[sq], &mut scratch)
                + kl_cov_part_full(&[sp], &[sq], &mut scratch);
            assert!((full - closed).abs() < TOL, "{full} vs {closed}");
        }
    }

    #[test]
    fn w2_and_frobenius_reduce_to_1d_closed_forms() {
        let (sp, sq) = (0.7f64, 1.3f64);
        let mut scratch = FullScratch::new(1);
        let w2 = (sp - sq).powi(2);
        assert!((w2_cov_part_diag(&[sp], &[sq]) - w2).abs() < TOL);
        assert!((w2_cov_part_full(&[sp], &[sq], &mut scratch) - w2).abs() < TOL);
        let w2p = (sp / sq - 1.0).powi(2);
        assert!((w2_prec_cov_part_diag(&[sp], &[sq]) - w2p).abs() < TOL);
        assert!((w2_prec_cov_part_full(&[sp], &[sq], &mut scratch) - w2p).abs() < TOL);
        let fr = (sp * sp - sq * sq).powi(2);
        assert!((frob_cov_part_diag(&[sp], &[sq]) - fr).abs() < TOL);
        assert!((frob_cov_part_full(&[sp], &[sq], &mut scratch) - fr).abs() < TOL);
    }

    #[test]
    fn entropy_and_log_density_match_1d_closed_forms() {
        let (x, m, s) = (0.4f64, -0.1f64, 0.8f64);
        let lp = -0.5 * ((x - m) / s).powi(2) - s.ln() - 0.5 * LN_2PI;
        assert!((log_density_diag(&[x], &[m], &[s]) - lp).abs() < TOL);
        let mut tmp = [0.0];
        assert!((log_density_full(&[x], &[m], &[s], &mut tmp) - lp).abs() < TOL);
        let h = 0.5 * (2.0 * std::f64::consts::PI * std::f64::consts::E * s * s).ln();
        assert!((entropy_diag(&[s]) - h).abs() < TOL);
        assert!((entropy_full(&[s], 1) - h).abs() < TOL);
    }
}
