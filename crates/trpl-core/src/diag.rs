//! Projections of Gaussians with diagonal covariances, forward and backward.
//!
//! A state is given by its mean `μ ∈ ℝᵈ` and standard deviations `σ ∈ ℝᵈ₊`
//! (`Σ = diag(σ²)`), its reference by `μ_o`, `σ_o`. The two parts are projected
//! independently.
//!
//! **Mean** (all kinds). With `δ = μ − μ_o` and the kind's mean part `m = c δᵀ P δ`
//! ([`MeanMetric`](crate::config::MeanMetric): `c = ½, P = Σ_o⁻¹` for KL — the ½ of the
//! true KL, which the paper's appendix omits — `c = 1, P = Σ_o⁻¹` for precision-scaled W2,
//! `c = 1, P = I` for W2 and Frobenius): if `m ≤ ε_μ` the mean is returned bit-identical,
//! else `ω = √(m/ε_μ) − 1` and `μ̃ = (μ + ω μ_o)/(1 + ω) = μ_o + k δ`, `k = √(ε_μ/m)`, so that
//! the mean part of `μ̃` is exactly `ε_μ`. ("≤ ε" means `≤ ε (1 + ACTIVE_REL_TOL)` throughout,
//! see [`ACTIVE_REL_TOL`].) Backward: `∂L/∂μ = k g − (k c / m)(gᵀδ) P δ`.
//!
//! **Covariance, KL.** If `KL_Σ(Σ‖Σ_o) ≤ ε_Σ` the std is returned bit-identical. Else with
//! `a_i = σ_o,i²/σ_i²`, `c_i = a_i − 1` and `t = 1/(1 + η)` from
//! [`kl_solver::solve`]: `σ̃_i = σ_o,i / √(1 + t c_i)`, i.e.
//! `Σ̃⁻¹ = (η Σ_o⁻¹ + Σ⁻¹)/(η + 1)` with `KL_Σ(Σ̃‖Σ_o) = ε_Σ`. Backward: the implicit
//! (KKT) differentiation of the active constraint, element-wise, with `G = ∂L/∂Σ̃`,
//! `Q = Σ⁻¹`, `Q_o = Σ_o⁻¹`:
//!
//! ```text
//! dΛ = −Σ̃ G Σ̃,   dη = tr(dΛ (Q_o − Q)) / (1 + η)²,
//! F = Σ̃ (I − Q_o Σ̃),   ∂η/∂Q = −F / tr(F (Q_o − Q) / (1 + η)),
//! dQ = dη ∂η/∂Q + dΛ / (1 + η),   ∂L/∂Σ = −Q dQ Q,   ∂L/∂σ = 2 σ ∂L/∂Σ.
//! ```
//!
//! **Covariance, W2 / precision-scaled W2.** Part `p = Σ (σ − σ_o)²` resp.
//! `Σ ((σ − σ_o)/σ_o)²`; if `p > ε_Σ`, `η = √(p/ε_Σ) − 1` and `σ̃ = (σ + η σ_o)/(1 + η)`.
//!
//! **Covariance, Frobenius.** Part `p = Σ (σ² − σ_o²)²`; if `p > ε_Σ`,
//! `Σ̃ = (Σ + η Σ_o)/(1 + η)` with the same `η` rule. The backward passes of W2 and
//! Frobenius are the chain rule of these closed forms.

use rayon::prelude::*;

use crate::TrplError;
use crate::config::{ProjectionConfig, ProjectionKind};
use crate::divergence::{cov_part_diag, kl_cov_part_diag, mean_part_diag};
use crate::kl_solver;
use crate::numeric::Real;

/// Relative slack of the activity test: a part `p` counts as inside the trust region when
/// `p ≤ ε (1 + ACTIVE_REL_TOL)`. Without it, a projected input (whose part equals ε up to
/// rounding) could be projected again by a hair; with it, projecting twice returns the
/// first result bit-identically. It plays the role of the reference's "η < 1e-10 means no
/// projection" rule, but bounds the accepted violation of the bound directly (1e-9
/// relative, below the 1e-8 the constraint is guaranteed to).
pub const ACTIVE_REL_TOL: f64 = 1e-9;

/// States per parallel task. Fixed (not derived from the thread count) so the work split,
/// and therefore every result, is the same whatever the number of threads.
pub const CHUNK_STATES: usize = 64;

/// The KL covariance solve aims at `ε_Σ (1 − KL_TARGET_MARGIN)`: wider than the solver's
/// stopping tolerance ([`kl_solver::KL_REL_TOL`]) plus the rounding of its evaluation, so
/// the projected part ends at or below `ε_Σ`, and far below anything that matters to the
/// trust region.
pub const KL_TARGET_MARGIN: f64 = 4e-10;

/// What the mean projection did for one state.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeanStep {
    /// The mean part `m` of the divergence before projection.
    pub part: f64,
    /// The interpolation factor `k = 1/(1 + ω)` (1 when inactive).
    pub scale: f64,
    /// Whether the bound was violated and the mean moved.
    pub active: bool,
}

/// What the covariance projection did for one state (or for the shared covariance).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CovStep {
    /// The covariance part of the divergence before projection.
    pub part: f64,
    /// Whether the bound was violated and the covariance moved.
    pub active: bool,
    /// The Lagrange multiplier η (0 when inactive).
    pub eta: f64,
    /// The weight `t = 1/(1 + η)` of the new covariance (1 when inactive).
    pub t: f64,
    /// KL solver evaluations (0 for the closed-form kinds and inactive states).
    pub iterations: u32,
    /// False only if the KL solver hit its iteration cap (the result is then the best
    /// feasible iterate).
    pub converged: bool,
}

impl CovStep {
    fn inactive(part: f64) -> Self {
        Self {
            part,
            active: false,
            eta: 0.0,
            t: 1.0,
            iterations: 0,
            converged: true,
        }
    }
}

/// Projects one mean. `out` receives `μ̃`; all slices have length `d`.
pub fn project_mean_diag(
    kind: ProjectionKind,
    eps_mean: f64,
    mean: &[f64],
    old_mean: &[f64],
    old_std: &[f64],
    out: &mut [f64],
) -> MeanStep {
    let part = mean_part_diag(kind, mean, old_mean, old_std);
    if part <= eps_mean * (1.0 + ACTIVE_REL_TOL) {
        out.copy_from_slice(mean);
        return MeanStep {
            part,
            scale: 1.0,
            active: false,
        };
    }
    let k = feasible_weight(eps_mean, (eps_mean / part).sqrt(), |k| {
        interpolate(mean, old_mean, k, out);
        mean_part_diag(kind, out, old_mean, old_std)
    });
    MeanStep {
        part,
        scale: k,
        active: true,
    }
}

/// `out = x_o + k (x − x_o)`, and exactly `x_o` for `k = 0`.
#[inline]
pub(crate) fn interpolate(x: &[f64], old: &[f64], k: f64, out: &mut [f64]) {
    if k == 0.0 {
        out.copy_from_slice(old);
        return;
    }
    for ((o, &m), &mo) in out.iter_mut().zip(x).zip(old) {
        *o = mo + k * (m - mo);
    }
}

/// Safeguard steps of `feasible_weight` before it falls back to the old value itself.
pub const SAFEGUARD_STEPS: i32 = 13;

/// The final, safeguarded re-scaling of every projection toward the old distribution.
///
/// `apply(k)` writes the projected value for the interpolation weight `k ∈ [0, 1]` (the
/// weight of the new distribution: `k = 1/(1 + ω)` for the closed forms, `t = 1/(1 + η)`
/// for the KL covariance) and returns the divergence part of what it wrote, re-evaluated
/// from the rounded output. `apply(0)` must write the old value exactly (part 0). While the
/// part exceeds `eps`, `k` is shrunk by `√(eps/part)` (exact for parts quadratic in `k`)
/// times `1 − 16ʲ ε_mach` (`j` = 0, 1, …), so the rounding of the output can not keep it
/// stuck above the bound; after [`SAFEGUARD_STEPS`] steps (where `16ʲ ε_mach` reaches 1)
/// the old value itself is returned. The result's part is therefore always `≤ eps`, as
/// evaluated by `apply`. Returns the weight used; the backward passes differentiate the
/// map with this weight, i.e. they treat the correction factor as a constant.
#[inline]
pub(crate) fn feasible_weight(eps: f64, k: f64, mut apply: impl FnMut(f64) -> f64) -> f64 {
    let mut k = k;
    let mut after = apply(k);
    let mut j = 0;
    while after > eps || after.is_nan() {
        if j >= SAFEGUARD_STEPS || !after.is_finite() {
            apply(0.0);
            return 0.0;
        }
        k *= (eps / after).sqrt() * (1.0 - f64::EPSILON * 16f64.powi(j));
        after = apply(k);
        j += 1;
    }
    k
}

/// States that the batch projection runs interleaved (see [`project_means_lanes`]).
pub(crate) const LANES: usize = 4;

/// The lanes' first step: a lane whose part is within `eps` is returned unchanged (its
/// input copied to its output, weight 1); every other lane is active, with the closed-form
/// weight `√(eps / part)` for the safeguard to refine.
fn split_active<const L: usize>(
    eps: f64,
    parts: [f64; L],
    input: [&[f64]; L],
    out: &mut [&mut [f64]; L],
) -> ([f64; L], [bool; L]) {
    let mut k = [1.0; L];
    let mut active = [false; L];
    for l in 0..L {
        if parts[l] <= eps * (1.0 + ACTIVE_REL_TOL) {
            out[l].copy_from_slice(input[l]);
        } else {
            active[l] = true;
            k[l] = (eps / parts[l]).sqrt();
        }
    }
    (k, active)
}

/// `L` sums of `d` terms each, every one a sequential left fold
/// `((−0 + t(l, 0)) + t(l, 1)) + …` — exactly what `Iterator::sum` computes for lane `l` —
/// with the `L` dependency chains interleaved so that their latencies overlap. A fold over
/// `d` values is a chain of `d` dependent additions, and for the closed-form projections that
/// chain, not the arithmetic around it, bounds the cost of a part; `L` chains in flight cost
/// about as much as one.
#[inline(always)]
fn folds<const L: usize>(d: usize, term: impl Fn(usize, usize) -> f64) -> [f64; L] {
    let mut acc = [-0.0; L];
    for i in 0..d {
        for (l, a) in acc.iter_mut().enumerate() {
            *a += term(l, i);
        }
    }
    acc
}

/// The term `i` of the mean part of `metric` (before its factor), as
/// [`mean_part_diag`] computes it.
#[inline(always)]
fn mean_term(prec: bool, x: f64, y: f64, s: f64) -> f64 {
    if prec {
        let z = (x - y) / s;
        z * z
    } else {
        (x - y) * (x - y)
    }
}

/// The term `i` of the closed-form covariance part of `kind`, as [`cov_part_diag`]
/// computes it (W2, W2-prec, Frobenius).
#[inline(always)]
fn cov_term(kind: ProjectionKind, sp: f64, sq: f64) -> f64 {
    match kind {
        ProjectionKind::W2Prec => {
            let z = (sp - sq) / sq;
            z * z
        }
        ProjectionKind::Frobenius => {
            let z = (sp - sq) * (sp + sq);
            z * z
        }
        _ => (sp - sq) * (sp - sq),
    }
}

/// [`feasible_weight`] for `L` states at once, bit for bit the same per state: `write(l, k,
/// out)` writes lane `l`'s value for weight `k` (and the old value for `k = 0`), `parts`
/// re-evaluates the parts of all lanes from what was written (interleaved, see [`folds`]).
/// Lanes with `pending[l] = false` are left alone; their `parts` values are ignored.
#[inline(always)]
fn feasible_weights<const L: usize>(
    eps: f64,
    k: &mut [f64; L],
    pending: [bool; L],
    outs: &mut [&mut [f64]; L],
    write: impl Fn(usize, f64, &mut [f64]),
    parts: impl Fn(&[&mut [f64]; L]) -> [f64; L],
) {
    let mut pending = pending;
    for l in 0..L {
        if pending[l] {
            write(l, k[l], outs[l]);
        }
    }
    let mut j = [0i32; L];
    loop {
        let after = parts(outs);
        let mut again = false;
        for l in 0..L {
            if !pending[l] {
                continue;
            }
            let a = after[l];
            if !(a > eps || a.is_nan()) {
                pending[l] = false;
            } else if j[l] >= SAFEGUARD_STEPS || !a.is_finite() {
                write(l, 0.0, outs[l]);
                k[l] = 0.0;
                pending[l] = false;
            } else {
                k[l] *= (eps / a).sqrt() * (1.0 - f64::EPSILON * 16f64.powi(j[l]));
                write(l, k[l], outs[l]);
                j[l] += 1;
                again = true;
            }
        }
        if !again {
            return;
        }
    }
}

/// [`project_mean_diag`] for [`LANES`] states (rows `l` of the arrays), with their
/// divergence sums interleaved; the results are bit for bit those of [`project_mean_diag`].
pub(crate) fn project_means_lanes(
    kind: ProjectionKind,
    eps_mean: f64,
    mean: [&[f64]; LANES],
    old_mean: [&[f64]; LANES],
    old_std: [&[f64]; LANES],
    mut out: [&mut [f64]; LANES],
) -> [MeanStep; LANES] {
    let d = mean[0].len();
    let mean = mean.map(|x| &x[..d]);
    let old_mean = old_mean.map(|x| &x[..d]);
    let old_std = old_std.map(|x| &x[..d]);
    let metric = kind.mean_metric();
    let prec = metric.uses_precision();
    let factor = metric.factor();
    // `mean_part_diag`: the Euclidean part is the bare sum, the others `factor · sum`.
    let scale = |s: f64| if prec { factor * s } else { s };
    let parts = folds::<LANES>(d, |l, i| {
        mean_term(prec, mean[l][i], old_mean[l][i], old_std[l][i])
    })
    .map(scale);
    let (mut k, active) = split_active(eps_mean, parts, mean, &mut out);
    if active.contains(&true) {
        feasible_weights(
            eps_mean,
            &mut k,
            active,
            &mut out,
            |l, k, o| interpolate(mean[l], old_mean[l], k, o),
            |o| {
                folds::<LANES>(d, |l, i| {
                    mean_term(prec, o[l][i], old_mean[l][i], old_std[l][i])
                })
                .map(scale)
            },
        );
    }
    std::array::from_fn(|l| MeanStep {
        part: parts[l],
        scale: k[l],
        active: active[l],
    })
}

/// [`project_cov_diag`] for [`LANES`] states of a closed-form kind (W2, W2-prec,
/// Frobenius), with their divergence sums interleaved; bit for bit the results of
/// [`project_cov_diag`].
pub(crate) fn project_covs_lanes(
    kind: ProjectionKind,
    eps_cov: f64,
    std: [&[f64]; LANES],
    old_std: [&[f64]; LANES],
    mut out: [&mut [f64]; LANES],
) -> [CovStep; LANES] {
    debug_assert!(kind != ProjectionKind::Kl);
    let d = std[0].len();
    let std = std.map(|x| &x[..d]);
    let old_std = old_std.map(|x| &x[..d]);
    let parts = folds::<LANES>(d, |l, i| cov_term(kind, std[l][i], old_std[l][i]));
    let (mut k, active) = split_active(eps_cov, parts, std, &mut out);
    if active.contains(&true) {
        feasible_weights(
            eps_cov,
            &mut k,
            active,
            &mut out,
            |l, k, o| write_closed_form(kind, std[l], old_std[l], k, o),
            |o| folds::<LANES>(d, |l, i| cov_term(kind, o[l][i], old_std[l][i])),
        );
    }
    std::array::from_fn(|l| {
        if active[l] {
            closed_form_step(parts[l], k[l])
        } else {
            CovStep::inactive(parts[l])
        }
    })
}

/// The closed-form covariance for weight `k` (the old one exactly for `k = 0`).
#[inline(always)]
fn write_closed_form(kind: ProjectionKind, std: &[f64], old_std: &[f64], k: f64, out: &mut [f64]) {
    if kind == ProjectionKind::Frobenius && k != 0.0 {
        for ((o, &s), &so) in out.iter_mut().zip(std).zip(old_std) {
            let vo = so * so;
            *o = (vo + k * (s * s - vo)).sqrt();
        }
    } else {
        interpolate(std, old_std, k, out);
    }
}

/// Backward of [`project_mean_diag`]: maps `g = ∂L/∂μ̃` to `∂L/∂μ` (written to `grad_mean`).
pub fn project_mean_diag_backward(
    kind: ProjectionKind,
    step: &MeanStep,
    mean: &[f64],
    old_mean: &[f64],
    old_std: &[f64],
    grad_proj_mean: &[f64],
    grad_mean: &mut [f64],
) {
    if !step.active {
        grad_mean.copy_from_slice(grad_proj_mean);
        return;
    }
    let metric = kind.mean_metric();
    let k = step.scale;
    let g_dot_delta: f64 = grad_proj_mean
        .iter()
        .zip(mean.iter().zip(old_mean))
        .map(|(g, (m, mo))| g * (m - mo))
        .sum();
    let f = k * metric.factor() / step.part * g_dot_delta;
    let prec = metric.uses_precision();
    for i in 0..mean.len() {
        let delta = mean[i] - old_mean[i];
        let p_delta = if prec {
            delta / (old_std[i] * old_std[i])
        } else {
            delta
        };
        grad_mean[i] = k * grad_proj_mean[i] - f * p_delta;
    }
}

/// Projects one diagonal covariance given by standard deviations. `out` receives `σ̃`;
/// `scratch` needs length `d`.
pub fn project_cov_diag(
    kind: ProjectionKind,
    eps_cov: f64,
    std: &[f64],
    old_std: &[f64],
    scratch: &mut [f64],
    out: &mut [f64],
) -> CovStep {
    if kind == ProjectionKind::Kl {
        // Whitened precision ratios a_i = σ_o,i²/σ_i²; KL_Σ(Σ‖Σ_o) and its η-derivative come
        // out of the solver's own evaluation at η = 0 (one logarithm for the state).
        let d = std.len();
        let a = &mut scratch[..d];
        for i in 0..d {
            let r = old_std[i] / std[i];
            a[i] = r * r;
        }
        let ratios = kl_solver::Ratios::of(a);
        let at_zero = kl_solver::kl_at(0.0, a, ratios);
        let part = at_zero.0;
        if part <= eps_cov * (1.0 + ACTIVE_REL_TOL) {
            out.copy_from_slice(std);
            return CovStep::inactive(part);
        }
        // One-sided solve: aim a hair below the bound, so that the solver's stopping
        // tolerance and the rounding of its KL evaluation end on the feasible side.
        let sol = kl_solver::solve_from(a, eps_cov * (1.0 - KL_TARGET_MARGIN), ratios, at_zero);
        // Σ̃ from the solution; `spread` = Σ|y_i| / min z_i bounds Σ|ρ̃_i² − 1|, the
        // sensitivity of KL_Σ to the relative rounding of each σ̃_i.
        let mut spread = 0.0;
        let mut z_min = f64::INFINITY;
        for i in 0..d {
            let z = sol.t * (sol.eta + a[i]);
            out[i] = old_std[i] / z.sqrt();
            spread += (z - 1.0).abs();
            z_min = z_min.min(z);
        }
        let (mut t, mut eta) = (sol.t, sol.eta);
        // Each σ̃_i carries at most ~3 ε_mach relative rounding, which moves KL_Σ by at most
        // 3 ε_mach Σ|ρ̃_i² − 1|; with a factor 4 of headroom, only when that could eat the
        // margin is the result re-evaluated (and, if need be, pulled back).
        if !sol.converged || 12.0 * f64::EPSILON * spread / z_min > 0.5 * KL_TARGET_MARGIN * eps_cov
        {
            t = feasible_weight(eps_cov, t, |t| {
                if t == 0.0 {
                    out.copy_from_slice(old_std);
                    return 0.0;
                }
                let eta = (1.0 - t) / t;
                for i in 0..d {
                    out[i] = old_std[i] / (t * (eta + a[i])).sqrt();
                }
                kl_cov_part_diag(out, old_std)
            });
            if t != sol.t {
                eta = if t == 0.0 { f64::MAX } else { (1.0 - t) / t };
            }
        }
        return CovStep {
            part,
            active: true,
            eta,
            t,
            iterations: sol.iterations,
            converged: sol.converged,
        };
    }
    let part = cov_part_diag(kind, std, old_std);
    if part <= eps_cov * (1.0 + ACTIVE_REL_TOL) {
        out.copy_from_slice(std);
        return CovStep::inactive(part);
    }
    let k = feasible_weight(eps_cov, (eps_cov / part).sqrt(), |k| {
        write_closed_form(kind, std, old_std, k, out);
        cov_part_diag(kind, out, old_std)
    });
    closed_form_step(part, k)
}

pub(crate) fn closed_form_step(part: f64, k: f64) -> CovStep {
    CovStep {
        part,
        active: true,
        eta: if k == 0.0 { f64::MAX } else { 1.0 / k - 1.0 },
        t: k,
        iterations: 0,
        converged: true,
    }
}

/// Backward of [`project_cov_diag`]: maps `g = ∂L/∂σ̃` to `∂L/∂σ` (written to `grad_std`).
/// `proj_std` is the forward output; `scratch` needs length `3d`.
#[allow(clippy::too_many_arguments)]
pub fn project_cov_diag_backward(
    kind: ProjectionKind,
    step: &CovStep,
    std: &[f64],
    old_std: &[f64],
    proj_std: &[f64],
    grad_proj_std: &[f64],
    scratch: &mut [f64],
    grad_std: &mut [f64],
) {
    if !step.active {
        grad_std.copy_from_slice(grad_proj_std);
        return;
    }
    let d = std.len();
    match kind {
        ProjectionKind::Kl => {
            // 1 + η = 1/t; all quantities are element-wise (diagonal matrices). With
            // G = g/(2σ̃): dΛ = −σ̃⁴ G = −σ̃³ g/2, and ∂L/∂σ = 2σ (−Q² dQ) = −2 dQ/σ³.
            let t = step.t;
            let (d_lambda, rest) = scratch.split_at_mut(d);
            let (f, inv_s) = rest.split_at_mut(d);
            let mut d_eta = 0.0;
            let mut denom = 0.0;
            for i in 0..d {
                let is = 1.0 / std[i];
                let iso = 1.0 / old_std[i];
                let q = is * is;
                let qo = iso * iso;
                let ps = proj_std[i];
                let st = ps * ps;
                let dl = -0.5 * st * ps * grad_proj_std[i];
                let fi = st - st * qo * st;
                d_eta += dl * (qo - q);
                denom += fi * (qo - q);
                d_lambda[i] = dl;
                f[i] = fi;
                inv_s[i] = is;
            }
            let ratio = kkt_ratio(d_eta * t * t, denom * t);
            for i in 0..d {
                let d_q = -ratio * f[i] + d_lambda[i] * t;
                let is = inv_s[i];
                grad_std[i] = -2.0 * d_q * is * is * is;
            }
        }
        ProjectionKind::W2 | ProjectionKind::W2Prec => {
            let k = step.t;
            let prec = kind == ProjectionKind::W2Prec;
            let g_dot_delta: f64 = (0..d)
                .map(|i| grad_proj_std[i] * (std[i] - old_std[i]))
                .sum();
            let f = k / step.part * g_dot_delta;
            for i in 0..d {
                let delta = std[i] - old_std[i];
                let dp = if prec {
                    delta / (old_std[i] * old_std[i])
                } else {
                    delta
                };
                grad_std[i] = k * grad_proj_std[i] - f * dp;
            }
        }
        ProjectionKind::Frobenius => {
            let k = step.t;
            let mut g_dot_e = 0.0;
            for i in 0..d {
                let g_var = grad_proj_std[i] / (2.0 * proj_std[i]);
                let e = (std[i] - old_std[i]) * (std[i] + old_std[i]);
                g_dot_e += g_var * e;
            }
            let f = k / step.part * g_dot_e;
            for i in 0..d {
                let g_var = grad_proj_std[i] / (2.0 * proj_std[i]);
                let e = (std[i] - old_std[i]) * (std[i] + old_std[i]);
                let g_sigma = k * g_var - f * e;
                grad_std[i] = 2.0 * std[i] * g_sigma;
            }
        }
    }
}

/// `dη / tr(F (Q_o − Q)/(1 + η))` of the KKT backward. For η → ∞ both factors vanish
/// (the ratio like `1/(1 + η)`) and may underflow to 0/0; the true limit is then 0.
#[inline]
pub(crate) fn kkt_ratio(d_eta: f64, denom: f64) -> f64 {
    let r = d_eta / denom;
    if r.is_finite() { r } else { 0.0 }
}

/// Row `i` of a `rows × d` array that is either per-state (`rows = n`) or shared (`rows = 1`).
#[inline]
pub(crate) fn row(data: &[f64], rows: usize, i: usize, d: usize) -> &[f64] {
    let r = if rows == 1 { 0 } else { i };
    &data[r * d..(r + 1) * d]
}

/// Number of rows of a flat array of `len` values with `d` per row, checked against the
/// allowed counts.
pub(crate) fn rows_of(
    field: &'static str,
    len: usize,
    d: usize,
    n: Option<usize>,
) -> Result<usize, TrplError> {
    if d == 0 || !len.is_multiple_of(d) || len == 0 {
        return Err(TrplError::ShapeMismatch {
            field,
            expected: format!("a non-empty multiple of d = {d} values"),
            got: format!("{len} values"),
        });
    }
    let rows = len / d;
    if let Some(n) = n
        && rows != n
        && rows != 1
    {
        return Err(TrplError::ShapeMismatch {
            field,
            expected: format!("[{n} or 1, {d}]"),
            got: format!("[{rows}, {d}]"),
        });
    }
    Ok(rows)
}

pub(crate) fn check_finite(
    field: &'static str,
    data: &[f64],
    per_state: usize,
) -> Result<(), TrplError> {
    match data.iter().position(|x| !x.is_finite()) {
        None => Ok(()),
        Some(p) => Err(TrplError::NonFinite {
            field,
            state: p / per_state,
            index: p % per_state,
            value: data[p],
        }),
    }
}

fn check_std(field: &'static str, data: &[f64], d: usize) -> Result<(), TrplError> {
    // One pass: `x > 0 && x < ∞` fails for NaN, ±∞, 0 and negatives alike.
    match data.iter().position(|&x| !(x > 0.0 && x < f64::INFINITY)) {
        None => Ok(()),
        Some(p) if data[p].is_finite() => Err(TrplError::NonPositiveStd {
            field,
            state: p / d,
            index: p % d,
            value: data[p],
        }),
        Some(p) => Err(TrplError::NonFinite {
            field,
            state: p / d,
            index: p % d,
            value: data[p],
        }),
    }
}

/// Widens `src` into `dst` (reusing its capacity) and validates it in the same pass:
/// finite, and positive when `positive`. Errors name the first offending component.
pub(crate) fn load<T: Real>(
    field: &'static str,
    src: &[T],
    dst: &mut Vec<f64>,
    per_state: usize,
    positive: bool,
) -> Result<(), TrplError> {
    // Values per parallel piece: large enough that splitting costs nothing measurable,
    // small enough that a batch of a few thousand states uses every core.
    const PIECE: usize = 8192;
    let lo = if positive { 0.0 } else { f64::NEG_INFINITY };
    // Widens one piece and reports whether it holds a bad value (NaN, ±∞, and when
    // `positive` also v ≤ 0); which one is found afterwards, serially, so the error always
    // names the first offending entry whatever the thread count.
    let convert = |s: &[T], d: &mut [f64]| -> bool {
        let mut bad = false;
        for (x, o) in s.iter().zip(d.iter_mut()) {
            let v = x.to_f64();
            bad |= !(v > lo && v < f64::INFINITY);
            *o = v;
        }
        bad
    };
    dst.resize(src.len(), 0.0);
    let bad = if src.len() <= PIECE {
        convert(src, dst)
    } else {
        src.par_chunks(PIECE)
            .zip(dst.par_chunks_mut(PIECE))
            .map(|(s, d)| convert(s, d))
            .reduce(|| false, |a, b| a | b)
    };
    if bad {
        if positive {
            check_std(field, dst, per_state)?;
        }
        check_finite(field, dst, per_state)?;
    }
    Ok(())
}

pub(crate) fn to_f64_vec<T: Real>(x: &[T]) -> Vec<f64> {
    x.iter().map(|v| v.to_f64()).collect()
}

/// The projection of a batch of diagonal Gaussians, with everything the backward pass needs.
///
/// Shapes (row-major, `d` values per row): `mean`, `old_mean` are `[n, d]` (`old_mean` may
/// also be `[1, d]`); `std`, `old_std` are `[n, d]` or `[1, d]`. When both std arrays have a
/// single row the covariance is shared by all states and projected once: `proj_std` then has
/// one row. Otherwise it has `n` rows (a single-row array is broadcast).
#[derive(Debug, Clone)]
pub struct DiagProjection {
    cfg: ProjectionConfig,
    n: usize,
    d: usize,
    old_mean_rows: usize,
    std_rows: usize,
    old_std_rows: usize,
    cov_rows: usize,
    mean: Vec<f64>,
    std: Vec<f64>,
    old_mean: Vec<f64>,
    old_std: Vec<f64>,
    proj_mean: Vec<f64>,
    proj_std: Vec<f64>,
    mean_steps: Vec<MeanStep>,
    cov_steps: Vec<CovStep>,
}

impl DiagProjection {
    /// Validates the inputs and projects every state (in parallel over chunks of
    /// [`CHUNK_STATES`] states on the current rayon pool; results do not depend on it).
    ///
    /// # Errors
    /// Invalid bounds, inconsistent shapes, non-finite values or non-positive standard
    /// deviations, each naming the field, state and component.
    pub fn new<T: Real>(
        cfg: &ProjectionConfig,
        d: usize,
        mean: &[T],
        std: &[T],
        old_mean: &[T],
        old_std: &[T],
    ) -> Result<Self, TrplError> {
        let mut out = Self {
            cfg: *cfg,
            n: 0,
            d,
            old_mean_rows: 0,
            std_rows: 0,
            old_std_rows: 0,
            cov_rows: 0,
            mean: Vec::new(),
            std: Vec::new(),
            old_mean: Vec::new(),
            old_std: Vec::new(),
            proj_mean: Vec::new(),
            proj_std: Vec::new(),
            mean_steps: Vec::new(),
            cov_steps: Vec::new(),
        };
        out.reproject(cfg, d, mean, std, old_mean, old_std)?;
        Ok(out)
    }

    /// Projects a new batch into this value, reusing its buffers: once the batch shape has
    /// been seen, nothing is allocated (the steady state of a training loop). On error the
    /// previous contents are lost.
    ///
    /// # Errors
    /// As [`Self::new`].
    pub fn reproject<T: Real>(
        &mut self,
        cfg: &ProjectionConfig,
        d: usize,
        mean: &[T],
        std: &[T],
        old_mean: &[T],
        old_std: &[T],
    ) -> Result<(), TrplError> {
        cfg.validate()?;
        let n = rows_of("mean", mean.len(), d, None)?;
        self.old_mean_rows = rows_of("old_mean", old_mean.len(), d, Some(n))?;
        self.std_rows = rows_of("std", std.len(), d, Some(n))?;
        self.old_std_rows = rows_of("old_std", old_std.len(), d, Some(n))?;
        load("mean", mean, &mut self.mean, d, false)?;
        load("std", std, &mut self.std, d, true)?;
        load("old_mean", old_mean, &mut self.old_mean, d, false)?;
        load("old_std", old_std, &mut self.old_std, d, true)?;
        self.cfg = *cfg;
        self.n = n;
        self.d = d;
        self.cov_rows = self.std_rows.max(self.old_std_rows);
        self.proj_mean.resize(n * d, 0.0);
        self.proj_std.resize(self.cov_rows * d, 0.0);
        self.mean_steps.resize(n, MeanStep::default());
        self.cov_steps.resize(self.cov_rows, CovStep::default());
        self.run_forward();
        Ok(())
    }

    fn run_forward(&mut self) {
        let d = self.d;
        let cfg = self.cfg;
        let (mean, old_mean, old_std) = (&self.mean, &self.old_mean, &self.old_std);
        let (om_rows, os_rows) = (self.old_mean_rows, self.old_std_rows);
        for_each_chunk(
            &mut self.proj_mean,
            &mut self.mean_steps,
            d,
            |first, out, steps, _scratch: &mut ()| {
                // Groups of `LANES` states interleaved, the rest one by one (same bits).
                let mut rows = out.chunks_exact_mut(d);
                let mut j = 0;
                while j + LANES <= steps.len() {
                    let i = first + j;
                    let outs = std::array::from_fn(|_| rows.next().expect("a row per state"));
                    let got = project_means_lanes(
                        cfg.kind,
                        cfg.eps_mean,
                        std::array::from_fn(|l| &mean[(i + l) * d..(i + l + 1) * d]),
                        std::array::from_fn(|l| row(old_mean, om_rows, i + l, d)),
                        std::array::from_fn(|l| row(old_std, os_rows, i + l, d)),
                        outs,
                    );
                    steps[j..j + LANES].copy_from_slice(&got);
                    j += LANES;
                }
                for (o, st) in rows.zip(steps[j..].iter_mut()) {
                    let i = first + j;
                    *st = project_mean_diag(
                        cfg.kind,
                        cfg.eps_mean,
                        &mean[i * d..(i + 1) * d],
                        row(old_mean, om_rows, i, d),
                        row(old_std, os_rows, i, d),
                        o,
                    );
                    j += 1;
                }
            },
            || (),
        );
        let (std, s_rows) = (&self.std, self.std_rows);
        for_each_chunk(
            &mut self.proj_std,
            &mut self.cov_steps,
            d,
            |first, out, steps, scratch: &mut Vec<f64>| {
                // The closed forms in groups of `LANES` states interleaved (same bits); the
                // KL covariance, whose cost is its solve, one by one.
                let mut rows = out.chunks_exact_mut(d);
                let mut j = 0;
                while cfg.kind != ProjectionKind::Kl && j + LANES <= steps.len() {
                    let i = first + j;
                    let outs = std::array::from_fn(|_| rows.next().expect("a row per state"));
                    let got = project_covs_lanes(
                        cfg.kind,
                        cfg.eps_cov,
                        std::array::from_fn(|l| row(std, s_rows, i + l, d)),
                        std::array::from_fn(|l| row(old_std, os_rows, i + l, d)),
                        outs,
                    );
                    steps[j..j + LANES].copy_from_slice(&got);
                    j += LANES;
                }
                for (o, st) in rows.zip(steps[j..].iter_mut()) {
                    let i = first + j;
                    *st = project_cov_diag(
                        cfg.kind,
                        cfg.eps_cov,
                        row(std, s_rows, i, d),
                        row(old_std, os_rows, i, d),
                        scratch,
                        o,
                    );
                    j += 1;
                }
            },
            || vec![0.0; d],
        );
    }

    /// The configuration used.
    pub fn config(&self) -> &ProjectionConfig {
        &self.cfg
    }
    /// Number of states `n`.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Dimension `d`.
    pub fn d(&self) -> usize {
        self.d
    }
    /// Rows of `proj_std` (1 for a shared covariance, else `n`).
    pub fn cov_rows(&self) -> usize {
        self.cov_rows
    }
    /// Rows of the `std` input (1 or `n`), i.e. of the gradient [`Self::backward_std`] returns.
    pub fn std_rows(&self) -> usize {
        self.std_rows
    }
    /// Projected means, `[n, d]`.
    pub fn proj_mean(&self) -> &[f64] {
        &self.proj_mean
    }
    /// Projected standard deviations, `[cov_rows, d]`.
    pub fn proj_std(&self) -> &[f64] {
        &self.proj_std
    }
    /// Per-state record of the mean projection.
    pub fn mean_steps(&self) -> &[MeanStep] {
        &self.mean_steps
    }
    /// Per-row record of the covariance projection.
    pub fn cov_steps(&self) -> &[CovStep] {
        &self.cov_steps
    }
    /// Counts of active and unconverged projections, for logging.
    pub fn stats(&self) -> ProjectionStats {
        ProjectionStats::from_steps(&self.mean_steps, &self.cov_steps)
    }

    /// Gradient `∂L/∂μ` (`[n, d]`) from `∂L/∂μ̃` (`[n, d]`).
    ///
    /// # Errors
    /// [`TrplError::ShapeMismatch`] if `grad_proj_mean` is not `[n, d]`.
    pub fn backward_mean(&self, grad_proj_mean: &[f64]) -> Result<Vec<f64>, TrplError> {
        let mut grad = Vec::new();
        self.backward_mean_into(grad_proj_mean, &mut grad)?;
        Ok(grad)
    }

    /// [`Self::backward_mean`] into a reused buffer (resized to `[n, d]`).
    ///
    /// # Errors
    /// As [`Self::backward_mean`].
    pub fn backward_mean_into(
        &self,
        grad_proj_mean: &[f64],
        grad: &mut Vec<f64>,
    ) -> Result<(), TrplError> {
        let d = self.d;
        expect_len("grad_proj_mean", grad_proj_mean.len(), self.n, d)?;
        grad.resize(self.n * d, 0.0);
        let (mean, old_mean, old_std) = (&self.mean, &self.old_mean, &self.old_std);
        let (om_rows, os_rows, kind) = (self.old_mean_rows, self.old_std_rows, self.cfg.kind);
        let steps = &self.mean_steps;
        let mut dummy = vec![(); self.n];
        for_each_chunk(
            grad,
            &mut dummy,
            d,
            |first, out, _, _scratch: &mut ()| {
                for (j, o) in out.chunks_exact_mut(d).enumerate() {
                    let i = first + j;
                    project_mean_diag_backward(
                        kind,
                        &steps[i],
                        &mean[i * d..(i + 1) * d],
                        row(old_mean, om_rows, i, d),
                        row(old_std, os_rows, i, d),
                        &grad_proj_mean[i * d..(i + 1) * d],
                        o,
                    );
                }
            },
            || (),
        );
        Ok(())
    }

    /// Gradient `∂L/∂σ` (`[std_rows, d]`) from `∂L/∂σ̃` (`[cov_rows, d]`). When a single
    /// `std` row was broadcast against per-state `old_std`, the per-state gradients are
    /// summed in state order (deterministically).
    ///
    /// # Errors
    /// [`TrplError::ShapeMismatch`] if `grad_proj_std` is not `[cov_rows, d]`.
    pub fn backward_std(&self, grad_proj_std: &[f64]) -> Result<Vec<f64>, TrplError> {
        let mut grad = Vec::new();
        self.backward_std_into(grad_proj_std, &mut grad)?;
        Ok(grad)
    }

    /// [`Self::backward_std`] into a reused buffer (resized to `[std_rows, d]`).
    ///
    /// # Errors
    /// As [`Self::backward_std`].
    pub fn backward_std_into(
        &self,
        grad_proj_std: &[f64],
        grad: &mut Vec<f64>,
    ) -> Result<(), TrplError> {
        let d = self.d;
        expect_len("grad_proj_std", grad_proj_std.len(), self.cov_rows, d)?;
        grad.resize(self.cov_rows * d, 0.0);
        let (std, old_std, proj_std) = (&self.std, &self.old_std, &self.proj_std);
        let (s_rows, os_rows, kind) = (self.std_rows, self.old_std_rows, self.cfg.kind);
        let steps = &self.cov_steps;
        let mut dummy = vec![(); self.cov_rows];
        for_each_chunk(
            grad,
            &mut dummy,
            d,
            |first, out, _, scratch: &mut Vec<f64>| {
                for (j, o) in out.chunks_exact_mut(d).enumerate() {
                    let i = first + j;
                    project_cov_diag_backward(
                        kind,
                        &steps[i],
                        row(std, s_rows, i, d),
                        row(old_std, os_rows, i, d),
                        &proj_std[i * d..(i + 1) * d],
                        &grad_proj_std[i * d..(i + 1) * d],
                        scratch,
                        o,
                    );
                }
            },
            || vec![0.0; 3 * d],
        );
        if self.cov_rows != self.std_rows {
            // A single std row broadcast against per-state old stds: sum in state order.
            let (first, rest) = grad.split_at_mut(d);
            for r in rest.chunks_exact(d) {
                for (a, g) in first.iter_mut().zip(r) {
                    *a += g;
                }
            }
            grad.truncate(d);
        }
        Ok(())
    }
}

/// Sums a `[rows, d]` gradient down to `[target_rows, d]` when the input was broadcast.
pub(crate) fn sum_rows_to(grad: Vec<f64>, rows: usize, target_rows: usize, d: usize) -> Vec<f64> {
    if rows == target_rows {
        return grad;
    }
    debug_assert_eq!(target_rows, 1);
    let mut acc = vec![0.0; d];
    for r in grad.chunks_exact(d) {
        for (a, g) in acc.iter_mut().zip(r) {
            *a += g;
        }
    }
    acc
}

pub(crate) fn expect_len(
    field: &'static str,
    len: usize,
    rows: usize,
    d: usize,
) -> Result<(), TrplError> {
    if len != rows * d {
        return Err(TrplError::ShapeMismatch {
            field,
            expected: format!("[{rows}, {d}] ({} values)", rows * d),
            got: format!("{len} values"),
        });
    }
    Ok(())
}

/// Runs `f(first_state, out_chunk, steps_chunk, scratch)` over chunks of
/// [`CHUNK_STATES`] states, in parallel when there is more than one chunk. `stride` is the
/// number of output values per state; `make_scratch` builds one scratch per chunk (never
/// per state).
pub(crate) fn for_each_chunk<S, W, F, M>(
    out: &mut [f64],
    steps: &mut [S],
    stride: usize,
    f: F,
    make_scratch: M,
) where
    S: Send,
    F: Fn(usize, &mut [f64], &mut [S], &mut W) + Sync,
    M: Fn() -> W + Sync,
{
    let states = steps.len();
    if states <= CHUNK_STATES {
        let mut scratch = make_scratch();
        f(0, out, steps, &mut scratch);
        return;
    }
    out.par_chunks_mut(CHUNK_STATES * stride)
        .zip(steps.par_chunks_mut(CHUNK_STATES))
        .enumerate()
        .for_each(|(c, (o, s))| {
            let mut scratch = make_scratch();
            f(c * CHUNK_STATES, o, s, &mut scratch);
        });
}

/// Summary of a batch projection, for logging.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ProjectionStats {
    /// States whose mean was projected.
    pub mean_active: usize,
    /// Covariance rows that were projected (a shared covariance counts once).
    pub cov_active: usize,
    /// Covariance rows where the KL solver hit its iteration cap and returned the best
    /// feasible iterate instead of the exact solution.
    pub cov_not_converged: usize,
    /// The largest number of KL solver iterations over the batch.
    pub max_iterations: u32,
}

impl ProjectionStats {
    /// Summarises per-state records.
    pub fn from_steps(mean_steps: &[MeanStep], cov_steps: &[CovStep]) -> Self {
        Self {
            mean_active: mean_steps.iter().filter(|s| s.active).count(),
            cov_active: cov_steps.iter().filter(|s| s.active).count(),
            cov_not_converged: cov_steps.iter().filter(|s| !s.converged).count(),
            max_iterations: cov_steps.iter().map(|s| s.iterations).max().unwrap_or(0),
        }
    }
}
