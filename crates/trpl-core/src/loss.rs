//! Batched divergence parts (for logging) and the trust-region regression loss.
//!
//! The policy is trained through the projected distribution, so its raw output may drift
//! outside the trust region. The regression term pulls it back towards the (detached)
//! projection:
//!
//! ```text
//! L_TR = mean_s D(π_θ(·|s) ‖ stopgrad(π̃(·|s)))     (the weight α_TR is applied by the caller)
//! ```
//!
//! with `D` the projection's own divergence: mean part + covariance part
//! ([`divergence`](crate::divergence)) for KL and both W2 variants; for Frobenius the
//! covariance term is the squared error between the Cholesky factors, `‖L − L̃‖²_F` (what
//! the reference implementation uses, because `‖Σ − Σ̃‖²_F` grows too fast). When the
//! covariance does not depend on the state only the mean part enters, measured with the
//! detached projected covariance (the second argument's covariance, as in `D(p‖q)`).

use crate::config::ProjectionKind;
use crate::diag::{check_finite, expect_len, row, rows_of};
use crate::divergence::{
    FullScratch, cov_part_diag, cov_part_full, mean_part_diag, mean_part_full, sqrtm_from_chol,
};
use crate::{TrplError, linalg};

/// Mean and covariance parts of a divergence, one entry per state.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DivergenceParts {
    /// Mean part per state.
    pub mean: Vec<f64>,
    /// Covariance part per state.
    pub cov: Vec<f64>,
}

impl DivergenceParts {
    /// Average of the mean parts.
    pub fn mean_avg(&self) -> f64 {
        avg(&self.mean)
    }
    /// Average of the covariance parts.
    pub fn cov_avg(&self) -> f64 {
        avg(&self.cov)
    }
    /// Largest mean part.
    pub fn mean_max(&self) -> f64 {
        self.mean.iter().cloned().fold(0.0, f64::max)
    }
    /// Largest covariance part.
    pub fn cov_max(&self) -> f64 {
        self.cov.iter().cloned().fold(0.0, f64::max)
    }
}

fn avg(x: &[f64]) -> f64 {
    if x.is_empty() {
        0.0
    } else {
        x.iter().sum::<f64>() / x.len() as f64
    }
}

fn check_positive(field: &'static str, data: &[f64], d: usize) -> Result<(), TrplError> {
    check_finite(field, data, d)?;
    match data.iter().position(|&x| x <= 0.0) {
        None => Ok(()),
        Some(p) => Err(TrplError::NonPositiveStd {
            field,
            state: p / d,
            index: p % d,
            value: data[p],
        }),
    }
}

fn check_factor(field: &'static str, data: &[f64], d: usize) -> Result<(), TrplError> {
    check_finite(field, data, d * d)?;
    for (state, l) in data.chunks_exact(d * d).enumerate() {
        for i in 0..d {
            if l[i * d + i] <= 0.0 {
                return Err(TrplError::NonPositiveCholeskyDiagonal {
                    field,
                    state,
                    row: i,
                    value: l[i * d + i],
                });
            }
        }
    }
    Ok(())
}

/// Parts of the divergence `kind` of `p` from `q` for diagonal Gaussians, per state. Any of
/// the four arrays may have a single row (broadcast); `mean_p` fixes `n`.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive standard deviations.
pub fn divergence_parts_diag(
    kind: ProjectionKind,
    d: usize,
    mean_p: &[f64],
    std_p: &[f64],
    mean_q: &[f64],
    std_q: &[f64],
) -> Result<DivergenceParts, TrplError> {
    let n = rows_of("mean_p", mean_p.len(), d, None)?;
    let rows = [
        rows_of("std_p", std_p.len(), d, Some(n))?,
        rows_of("mean_q", mean_q.len(), d, Some(n))?,
        rows_of("std_q", std_q.len(), d, Some(n))?,
    ];
    check_finite("mean_p", mean_p, d)?;
    check_finite("mean_q", mean_q, d)?;
    check_positive("std_p", std_p, d)?;
    check_positive("std_q", std_q, d)?;
    let mut out = DivergenceParts::default();
    for s in 0..n {
        let sq = row(std_q, rows[2], s, d);
        out.mean.push(mean_part_diag(
            kind,
            &mean_p[s * d..(s + 1) * d],
            row(mean_q, rows[1], s, d),
            sq,
        ));
        out.cov
            .push(cov_part_diag(kind, row(std_p, rows[0], s, d), sq));
    }
    Ok(out)
}

/// Parts of the divergence `kind` of `p` from `q` for full covariances (Cholesky factors
/// `[rows, d, d]`), per state; single-row arrays broadcast.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive factor diagonals.
pub fn divergence_parts_full(
    kind: ProjectionKind,
    d: usize,
    mean_p: &[f64],
    chol_p: &[f64],
    mean_q: &[f64],
    chol_q: &[f64],
) -> Result<DivergenceParts, TrplError> {
    let n = rows_of("mean_p", mean_p.len(), d, None)?;
    let rows = [
        rows_of("chol_p", chol_p.len(), d * d, Some(n))?,
        rows_of("mean_q", mean_q.len(), d, Some(n))?,
        rows_of("chol_q", chol_q.len(), d * d, Some(n))?,
    ];
    check_finite("mean_p", mean_p, d)?;
    check_finite("mean_q", mean_q, d)?;
    check_factor("chol_p", chol_p, d)?;
    check_factor("chol_q", chol_q, d)?;
    let mut scratch = FullScratch::new(d);
    let dd = d * d;
    let mut out = DivergenceParts::default();
    for s in 0..n {
        let lq = row(chol_q, rows[2], s, dd);
        out.mean.push(mean_part_full(
            kind,
            &mean_p[s * d..(s + 1) * d],
            row(mean_q, rows[1], s, d),
            lq,
            &mut scratch,
        ));
        out.cov.push(cov_part_full(
            kind,
            row(chol_p, rows[0], s, dd),
            lq,
            &mut scratch,
        ));
    }
    Ok(out)
}

/// KL mean and covariance parts `KL(p‖q)` between diagonal Gaussians, per state (for
/// logging "mean/cov KL before and after projection").
///
/// # Errors
/// As [`divergence_parts_diag`].
pub fn kl_parts_diag(
    d: usize,
    mean_p: &[f64],
    std_p: &[f64],
    mean_q: &[f64],
    std_q: &[f64],
) -> Result<DivergenceParts, TrplError> {
    divergence_parts_diag(ProjectionKind::Kl, d, mean_p, std_p, mean_q, std_q)
}

/// KL mean and covariance parts `KL(p‖q)` between full Gaussians, per state.
///
/// # Errors
/// As [`divergence_parts_full`].
pub fn kl_parts_full(
    d: usize,
    mean_p: &[f64],
    chol_p: &[f64],
    mean_q: &[f64],
    chol_q: &[f64],
) -> Result<DivergenceParts, TrplError> {
    divergence_parts_full(ProjectionKind::Kl, d, mean_p, chol_p, mean_q, chol_q)
}

/// Value and gradients of a scalar loss w.r.t. a mean and a covariance parameter.
#[derive(Debug, Clone, PartialEq)]
pub struct LossWithGrad {
    /// The loss value.
    pub value: f64,
    /// Gradient w.r.t. the means, `[n, d]`.
    pub grad_mean: Vec<f64>,
    /// Gradient w.r.t. the std (`[rows, d]`) or Cholesky factors (`[rows, d, d]`).
    pub grad_cov: Vec<f64>,
}

/// The trust-region loss for diagonal Gaussians and its gradient w.r.t. `mean` and `std`
/// (targets are constants). `std` and `proj_std` may each have one row.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive standard deviations.
pub fn trust_region_loss_diag(
    kind: ProjectionKind,
    d: usize,
    mean: &[f64],
    std: &[f64],
    proj_mean: &[f64],
    proj_std: &[f64],
    cov_state_dependent: bool,
) -> Result<LossWithGrad, TrplError> {
    let n = rows_of("mean", mean.len(), d, None)?;
    expect_len("proj_mean", proj_mean.len(), n, d)?;
    let s_rows = rows_of("std", std.len(), d, Some(n))?;
    let ps_rows = rows_of("proj_std", proj_std.len(), d, Some(n))?;
    check_finite("mean", mean, d)?;
    check_finite("proj_mean", proj_mean, d)?;
    check_positive("std", std, d)?;
    check_positive("proj_std", proj_std, d)?;
    let metric = kind.mean_metric();
    let inv_n = 1.0 / n as f64;
    let mut value = 0.0;
    let mut grad_mean = vec![0.0; n * d];
    let mut grad_cov = vec![0.0; s_rows * d];
    for s in 0..n {
        let ps = row(proj_std, ps_rows, s, d);
        for i in 0..d {
            let delta = mean[s * d + i] - proj_mean[s * d + i];
            let p = if metric.uses_precision() {
                1.0 / (ps[i] * ps[i])
            } else {
                1.0
            };
            value += inv_n * metric.factor() * delta * delta * p;
            grad_mean[s * d + i] = inv_n * 2.0 * metric.factor() * p * delta;
        }
        if cov_state_dependent {
            let st = row(std, s_rows, s, d);
            let g_row = if s_rows == 1 { 0 } else { s };
            value += inv_n * tr_cov_term_diag(kind, st, ps);
            for i in 0..d {
                let (x, q) = (st[i], ps[i]);
                let g = match kind {
                    ProjectionKind::Kl => x / (q * q) - 1.0 / x,
                    ProjectionKind::W2 | ProjectionKind::Frobenius => 2.0 * (x - q),
                    ProjectionKind::W2Prec => 2.0 * (x / q - 1.0) / q,
                };
                grad_cov[g_row * d + i] += inv_n * g;
            }
        }
    }
    Ok(LossWithGrad {
        value,
        grad_mean,
        grad_cov,
    })
}

/// The covariance term of the trust-region loss for one diagonal state.
pub fn tr_cov_term_diag(kind: ProjectionKind, std: &[f64], proj_std: &[f64]) -> f64 {
    match kind {
        // For diagonal factors the squared error of the Cholesky factors is that of the stds.
        ProjectionKind::Frobenius => crate::divergence::euclidean_sq(std, proj_std),
        _ => cov_part_diag(kind, std, proj_std),
    }
}

/// The trust-region loss for full Gaussians (Cholesky factors) and its gradient w.r.t.
/// `mean` and `chol` (targets are constants). `chol` and `proj_chol` may each have one row.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive factor diagonals.
pub fn trust_region_loss_full(
    kind: ProjectionKind,
    d: usize,
    mean: &[f64],
    chol: &[f64],
    proj_mean: &[f64],
    proj_chol: &[f64],
    cov_state_dependent: bool,
) -> Result<LossWithGrad, TrplError> {
    let dd = d * d;
    let n = rows_of("mean", mean.len(), d, None)?;
    expect_len("proj_mean", proj_mean.len(), n, d)?;
    let c_rows = rows_of("chol", chol.len(), dd, Some(n))?;
    let pc_rows = rows_of("proj_chol", proj_chol.len(), dd, Some(n))?;
    check_finite("mean", mean, d)?;
    check_finite("proj_mean", proj_mean, d)?;
    check_factor("chol", chol, d)?;
    check_factor("proj_chol", proj_chol, d)?;
    let metric = kind.mean_metric();
    let inv_n = 1.0 / n as f64;
    let mut scratch = FullScratch::new(d);
    let mut value = 0.0;
    let mut grad_mean = vec![0.0; n * d];
    let mut grad_cov = vec![0.0; c_rows * dd];
    let mut g_l = vec![0.0; dd];
    for s in 0..n {
        let lq = row(proj_chol, pc_rows, s, dd);
        let m = &mean[s * d..(s + 1) * d];
        let mq = &proj_mean[s * d..(s + 1) * d];
        value += inv_n * mean_part_full(kind, m, mq, lq, &mut scratch);
        // ∂m/∂μ = 2 c P δ.
        let pd = &mut scratch.v[1];
        for i in 0..d {
            pd[i] = m[i] - mq[i];
        }
        if metric.uses_precision() {
            linalg::solve_lower_vec(lq, pd, d);
            linalg::solve_lower_transpose_vec(lq, pd, d);
        }
        for i in 0..d {
            grad_mean[s * d + i] = inv_n * 2.0 * metric.factor() * scratch.v[1][i];
        }
        if cov_state_dependent {
            let l = row(chol, c_rows, s, dd);
            value += inv_n * tr_cov_term_full(kind, l, lq, &mut scratch);
            tr_cov_term_full_grad(kind, l, lq, &mut scratch, &mut g_l);
            let g_row = if c_rows == 1 { 0 } else { s };
            for (a, g) in grad_cov[g_row * dd..(g_row + 1) * dd].iter_mut().zip(&g_l) {
                *a += inv_n * g;
            }
        }
    }
    Ok(LossWithGrad {
        value,
        grad_mean,
        grad_cov,
    })
}

/// The covariance term of the trust-region loss for one full state.
pub fn tr_cov_term_full(
    kind: ProjectionKind,
    chol: &[f64],
    proj_chol: &[f64],
    scratch: &mut FullScratch,
) -> f64 {
    match kind {
        ProjectionKind::Frobenius => crate::divergence::euclidean_sq(chol, proj_chol),
        _ => cov_part_full(kind, chol, proj_chol, scratch),
    }
}

/// Gradient of [`tr_cov_term_full`] w.r.t. `chol` (lower triangle), written to `out`.
pub fn tr_cov_term_full_grad(
    kind: ProjectionKind,
    chol: &[f64],
    proj_chol: &[f64],
    scratch: &mut FullScratch,
    out: &mut [f64],
) {
    let d = scratch.dim();
    let dd = d * d;
    match kind {
        ProjectionKind::Frobenius => {
            for i in 0..dd {
                out[i] = 2.0 * (chol[i] - proj_chol[i]);
            }
            linalg::zero_upper(out, d);
        }
        ProjectionKind::Kl => {
            // ½ tr(Σ_q⁻¹ L Lᵀ) − Σ ln L_ii  ⇒  tril(Σ_q⁻¹ L) − diag(1/L_ii).
            let [inv, q, ..] = &mut scratch.m;
            linalg::invert_lower(proj_chol, inv, d);
            linalg::matmul_tn(inv, inv, q, d);
            linalg::matmul(q, chol, out, d);
            linalg::zero_upper(out, d);
            for i in 0..d {
                out[i * d + i] -= 1.0 / chol[i * d + i];
            }
        }
        ProjectionKind::W2 | ProjectionKind::W2Prec => {
            let [s, vt, f, sq, sq_inv, gs, t1, t2, g_sigma, ..] = &mut scratch.m;
            let [lam, w, ..] = &mut scratch.v;
            f.copy_from_slice(&chol[..dd]);
            linalg::gram_eigen(f, d, vt, lam);
            for x in lam.iter_mut() {
                *x = x.max(0.0).sqrt();
            }
            linalg::from_eigen(vt, lam, s, d);
            sqrtm_from_chol(proj_chol, d, f, t1, w, sq, Some(sq_inv));
            // ∂c/∂S: 2 (S − S_q), or 2 sym(S_q⁻² S − S_q⁻¹) for the precision-scaled part.
            if kind == ProjectionKind::W2 {
                for i in 0..dd {
                    gs[i] = 2.0 * (s[i] - sq[i]);
                }
            } else {
                linalg::matmul(sq_inv, s, t1, d);
                linalg::matmul(sq_inv, t1, t2, d);
                for i in 0..dd {
                    gs[i] = 2.0 * (t2[i] - sq_inv[i]);
                }
                linalg::symmetrize(gs, d);
            }
            // Square-root backward in the eigenbasis of Σ.
            linalg::to_basis(vt, gs, t1, t2, d);
            for i in 0..d {
                for j in 0..d {
                    t2[i * d + j] /= lam[i] + lam[j];
                }
            }
            linalg::from_basis(vt, t2, t1, g_sigma, d);
            linalg::symmetrize(g_sigma, d);
            crate::full::sym_grad_to_chol_grad(g_sigma, chol, out, d);
        }
    }
}
