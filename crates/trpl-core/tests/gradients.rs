//! Every backward pass against central finite differences in f64.
//!
//! For a random output gradient `G` the scalar `L(x) = ⟨G, proj(x)⟩` is differentiated
//! along random directions `v`: the analytic `⟨∇L, v⟩` from the backward pass must match
//! `(L(x + h v) − L(x − h v)) / 2h`. Dimensions 1–35, all four kinds, diagonal and full
//! covariances, constraints active and inactive.

mod common;

use common::*;
use trpl_core::full::CovGrad;
use trpl_core::{
    DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, cov_part_diag, cov_part_full,
    divergence::FullScratch, mean_part_diag, mean_part_full,
};

/// Central-difference step (inputs are O(1)). The projected covariances carry ~1e-15
/// relative noise (the KL solver, eigen-decompositions), which a step of 1e-5 turns into
/// ~5e-11 of derivative noise, while the O(h²) truncation error stays near 1e-10.
const FD_STEP: f64 = 1e-5;
/// Allowed relative difference between analytic and finite-difference directional
/// derivatives (two orders of magnitude above the expected FD error).
const FD_TOL: f64 = 1e-6;
/// Relative-error floor: the losses are O(1), so finite differences carry rounding noise
/// of ~1e-10 absolute; derivatives below the floor (e.g. the exactly zero std gradient of
/// the 1-D KL projection) are compared absolutely at `FD_TOL × FLOOR = 1e-9`.
const FLOOR: f64 = 1e-3;
/// States per batch (exercises the batch plumbing).
const N: usize = 3;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Activity {
    Active,
    Inactive,
}

/// Bound that makes every state active (0.3 × the smallest part) or inactive (3 × the
/// largest).
fn bound(parts: &[f64], activity: Activity) -> f64 {
    match activity {
        Activity::Active => 0.3 * parts.iter().cloned().fold(f64::INFINITY, f64::min),
        Activity::Inactive => 3.0 * parts.iter().cloned().fold(0.0, f64::max),
    }
}

struct Worst {
    err: f64,
    what: String,
}

impl Worst {
    fn new() -> Self {
        Self {
            err: 0.0,
            what: String::new(),
        }
    }
    fn record(&mut self, err: f64, what: impl FnOnce() -> String) {
        if err > self.err || err.is_nan() {
            self.err = err;
            self.what = what();
        }
    }
    fn check(&self, name: &str) {
        assert!(
            self.err < FD_TOL,
            "{name}: largest relative FD error {:e} at {}",
            self.err,
            self.what
        );
        eprintln!(
            "{name}: largest relative FD error {:e} ({})",
            self.err, self.what
        );
    }
}

fn diag_case(kind: ProjectionKind, d: usize, activity: Activity, seed: u64, worst: &mut Worst) {
    let mut r = rng(seed);
    let old_mean = vectors(&mut r, N, d, 1.0);
    let old_std = stds(&mut r, N, d, 0.5, 1.5);
    let mean = axpy(&old_mean, 1.0, &vectors(&mut r, N, d, 0.5));
    let std = perturb_stds(&mut r, &old_std, 0.5);
    let (mut mparts, mut cparts) = (vec![], vec![]);
    for s in 0..N {
        let sl = s * d..(s + 1) * d;
        mparts.push(mean_part_diag(
            kind,
            &mean[sl.clone()],
            &old_mean[sl.clone()],
            &old_std[sl.clone()],
        ));
        cparts.push(cov_part_diag(kind, &std[sl.clone()], &old_std[sl]));
    }
    let cfg = ProjectionConfig::new(kind, bound(&mparts, activity), bound(&cparts, activity));
    let gm = vectors(&mut r, N, d, 1.0);
    let gs = vectors(&mut r, N, d, 1.0);
    let loss = |m: &[f64], s: &[f64]| {
        let p = DiagProjection::new(&cfg, d, m, s, &old_mean, &old_std).expect("valid input");
        dot(&gm, p.proj_mean()) + dot(&gs, p.proj_std())
    };
    let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid input");
    let expect_active = activity == Activity::Active;
    assert!(p.mean_steps().iter().all(|s| s.active == expect_active));
    assert!(p.cov_steps().iter().all(|s| s.active == expect_active));
    let grad_mean = p.backward_mean(&gm).expect("shape");
    let grad_std = p.backward_std(&gs).expect("shape");
    for _ in 0..2 {
        let v = vectors(&mut r, N, d, 1.0);
        let fd = (loss(&axpy(&mean, FD_STEP, &v), &std) - loss(&axpy(&mean, -FD_STEP, &v), &std))
            / (2.0 * FD_STEP);
        let an = dot(&grad_mean, &v);
        worst.record(rel_err(an, fd, FLOOR), || {
            format!("{kind:?} d={d} {activity:?} mean: analytic {an:e} fd {fd:e}")
        });
        let u = vectors(&mut r, N, d, 1.0);
        let v: Vec<f64> = u.iter().zip(&std).map(|(a, s)| a * s).collect();
        let fd = (loss(&mean, &axpy(&std, FD_STEP, &v)) - loss(&mean, &axpy(&std, -FD_STEP, &v)))
            / (2.0 * FD_STEP);
        let an = dot(&grad_std, &v);
        worst.record(rel_err(an, fd, FLOOR), || {
            format!("{kind:?} d={d} {activity:?} std: analytic {an:e} fd {fd:e}")
        });
    }
}

#[test]
fn diagonal_backward_matches_finite_differences() {
    let mut worst = Worst::new();
    for kind in ProjectionKind::ALL {
        for d in 1..=35 {
            for (a, activity) in [Activity::Active, Activity::Inactive]
                .into_iter()
                .enumerate()
            {
                diag_case(kind, d, activity, 1000 * d as u64 + a as u64, &mut worst);
            }
        }
    }
    worst.check("diagonal");
}

/// How the covariance gradient enters a full-covariance FD case.
#[derive(Debug, Clone, Copy)]
enum FullGrad {
    /// `∂L/∂L̃`.
    Chol,
    /// `∂L/∂Σ̃`.
    Cov,
}

fn full_case(
    kind: ProjectionKind,
    d: usize,
    activity: Activity,
    grad_kind: FullGrad,
    seed: u64,
    worst: &mut Worst,
) {
    let mut r = rng(seed);
    let old_mean = vectors(&mut r, N, d, 1.0);
    let old_chol = chols(&mut r, N, d);
    let mean = axpy(&old_mean, 1.0, &vectors(&mut r, N, d, 0.5));
    let chol = perturb_chols(&mut r, &old_chol, d, 0.4);
    let mut scratch = FullScratch::new(d);
    let dd = d * d;
    let (mut mparts, mut cparts) = (vec![], vec![]);
    for s in 0..N {
        mparts.push(mean_part_full(
            kind,
            &mean[s * d..(s + 1) * d],
            &old_mean[s * d..(s + 1) * d],
            &old_chol[s * dd..(s + 1) * dd],
            &mut scratch,
        ));
        cparts.push(cov_part_full(
            kind,
            &chol[s * dd..(s + 1) * dd],
            &old_chol[s * dd..(s + 1) * dd],
            &mut scratch,
        ));
    }
    let cfg = ProjectionConfig::new(kind, bound(&mparts, activity), bound(&cparts, activity));
    let gm = vectors(&mut r, N, d, 1.0);
    let gc = match grad_kind {
        FullGrad::Chol => lower_direction(&mut r, N, d),
        FullGrad::Cov => vectors(&mut r, N, dd, 1.0),
    };
    let loss = |m: &[f64], l: &[f64]| {
        let p = FullProjection::new(&cfg, d, m, l, &old_mean, &old_chol).expect("valid input");
        let cov_term = match grad_kind {
            FullGrad::Chol => dot(&gc, p.proj_chol()),
            FullGrad::Cov => dot(&gc, &grams(p.proj_chol(), d)),
        };
        dot(&gm, p.proj_mean()) + cov_term
    };
    let p = FullProjection::new(&cfg, d, &mean, &chol, &old_mean, &old_chol).expect("valid input");
    let expect_active = activity == Activity::Active;
    assert!(p.mean_steps().iter().all(|s| s.active == expect_active));
    assert!(
        p.cov_steps().iter().all(|s| s.active == expect_active),
        "{kind:?} d={d}"
    );
    let grad_mean = p.backward_mean(&gm).expect("shape");
    let grad_chol = p
        .backward_cov(match grad_kind {
            FullGrad::Chol => CovGrad::Chol(&gc),
            FullGrad::Cov => CovGrad::Cov(&gc),
        })
        .expect("shape");
    let v = vectors(&mut r, N, d, 1.0);
    let fd = (loss(&axpy(&mean, FD_STEP, &v), &chol) - loss(&axpy(&mean, -FD_STEP, &v), &chol))
        / (2.0 * FD_STEP);
    let an = dot(&grad_mean, &v);
    worst.record(rel_err(an, fd, FLOOR), || {
        format!("{kind:?} d={d} {activity:?} mean: analytic {an:e} fd {fd:e}")
    });
    let v = lower_direction(&mut r, N, d);
    let fd = (loss(&mean, &axpy(&chol, FD_STEP, &v)) - loss(&mean, &axpy(&chol, -FD_STEP, &v)))
        / (2.0 * FD_STEP);
    let an = dot(&grad_chol, &v);
    worst.record(rel_err(an, fd, FLOOR), || {
        format!("{kind:?} d={d} {activity:?} {grad_kind:?}: analytic {an:e} fd {fd:e}")
    });
    // The upper triangle of a factor gradient is zero by convention.
    for s in 0..N {
        for i in 0..d {
            for j in i + 1..d {
                assert_eq!(grad_chol[s * dd + i * d + j], 0.0);
            }
        }
    }
}

fn full_sweep(grad_kind: FullGrad, seed: u64) {
    let mut worst = Worst::new();
    for kind in ProjectionKind::ALL {
        for d in 1..=35 {
            for (a, activity) in [Activity::Active, Activity::Inactive]
                .into_iter()
                .enumerate()
            {
                full_case(
                    kind,
                    d,
                    activity,
                    grad_kind,
                    seed + 1000 * d as u64 + a as u64,
                    &mut worst,
                );
            }
        }
    }
    worst.check(&format!("full ({grad_kind:?} gradient)"));
}

#[test]
fn full_backward_from_factor_gradient_matches_finite_differences() {
    full_sweep(FullGrad::Chol, 1);
}

#[test]
fn full_backward_from_covariance_gradient_matches_finite_differences() {
    full_sweep(FullGrad::Cov, 500_000);
}

/// A shared covariance (`std` and `old_std` with one row) is projected once and its
/// gradient collects the contributions of every state through the mean projection only
/// (the mean projection depends on `old_std`, not on `std`).
#[test]
fn shared_and_broadcast_covariances_differentiate() {
    let d = 6;
    let n = 5;
    let mut worst = Worst::new();
    for kind in ProjectionKind::ALL {
        for (case, std_rows, old_rows) in [(0, 1, 1), (1, 1, n), (2, n, 1)] {
            let mut r = rng(77 + case as u64);
            let old_mean = vectors(&mut r, n, d, 1.0);
            let old_std = stds(&mut r, old_rows, d, 0.5, 1.5);
            let mean = axpy(&old_mean, 1.0, &vectors(&mut r, n, d, 0.5));
            let std = stds(&mut r, std_rows, d, 0.3, 2.0);
            let cfg = ProjectionConfig::new(kind, 1e-3, 1e-3);
            let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid");
            let cov_rows = std_rows.max(old_rows);
            assert_eq!(p.cov_rows(), cov_rows);
            assert_eq!(p.proj_std().len(), cov_rows * d);
            let gs = vectors(&mut r, cov_rows, d, 1.0);
            let grad = p.backward_std(&gs).expect("shape");
            assert_eq!(grad.len(), std_rows * d);
            let loss = |s: &[f64]| {
                let p = DiagProjection::new(&cfg, d, &mean, s, &old_mean, &old_std).expect("valid");
                dot(&gs, p.proj_std())
            };
            let v = vectors(&mut r, std_rows, d, 0.3);
            let fd = (loss(&axpy(&std, FD_STEP, &v)) - loss(&axpy(&std, -FD_STEP, &v)))
                / (2.0 * FD_STEP);
            let an = dot(&grad, &v);
            worst.record(rel_err(an, fd, FLOOR), || {
                format!("{kind:?} std rows {std_rows}, old rows {old_rows}: {an:e} vs {fd:e}")
            });
        }
    }
    worst.check("shared/broadcast covariance");
}

/// The plain trust-region losses (whose gradients the burn steps call) against central
/// differences, diagonal and full, with and without a state-dependent covariance.
#[test]
fn trust_region_loss_gradients_match_finite_differences() {
    use trpl_core::loss::{trust_region_loss_diag, trust_region_loss_full};
    let mut worst = Worst::new();
    for kind in ProjectionKind::ALL {
        for d in [1, 2, 5, 13, 35] {
            for dependent in [true, false] {
                let mut r = rng(9000 + d as u64);
                let pmean = vectors(&mut r, N, d, 1.0);
                let mean = axpy(&pmean, 1.0, &vectors(&mut r, N, d, 0.3));
                let pstd = stds(&mut r, N, d, 0.5, 1.5);
                let std = perturb_stds(&mut r, &pstd, 0.3);
                let f = |m: &[f64], s: &[f64]| {
                    trust_region_loss_diag(kind, d, m, s, &pmean, &pstd, dependent)
                        .expect("valid")
                        .value
                };
                let g = trust_region_loss_diag(kind, d, &mean, &std, &pmean, &pstd, dependent)
                    .expect("valid");
                let v = vectors(&mut r, N, d, 1.0);
                let fd = (f(&axpy(&mean, FD_STEP, &v), &std) - f(&axpy(&mean, -FD_STEP, &v), &std))
                    / (2.0 * FD_STEP);
                let an = dot(&g.grad_mean, &v);
                worst.record(rel_err(an, fd, FLOOR), || {
                    format!("{kind:?} d={d} diag mean: {an:e} vs {fd:e}")
                });
                let fd = (f(&mean, &axpy(&std, FD_STEP, &v)) - f(&mean, &axpy(&std, -FD_STEP, &v)))
                    / (2.0 * FD_STEP);
                let an = if dependent { dot(&g.grad_cov, &v) } else { 0.0 };
                worst.record(rel_err(an, fd, FLOOR), || {
                    format!("{kind:?} d={d} diag std: {an:e} vs {fd:e}")
                });

                let pchol = chols(&mut r, N, d);
                let chol = perturb_chols(&mut r, &pchol, d, 0.3);
                let f = |m: &[f64], l: &[f64]| {
                    trust_region_loss_full(kind, d, m, l, &pmean, &pchol, dependent)
                        .expect("valid")
                        .value
                };
                let g = trust_region_loss_full(kind, d, &mean, &chol, &pmean, &pchol, dependent)
                    .expect("valid");
                let fd = (f(&axpy(&mean, FD_STEP, &v), &chol)
                    - f(&axpy(&mean, -FD_STEP, &v), &chol))
                    / (2.0 * FD_STEP);
                let an = dot(&g.grad_mean, &v);
                worst.record(rel_err(an, fd, FLOOR), || {
                    format!("{kind:?} d={d} full mean: {an:e} vs {fd:e}")
                });
                let w = lower_direction(&mut r, N, d);
                let fd = (f(&mean, &axpy(&chol, FD_STEP, &w))
                    - f(&mean, &axpy(&chol, -FD_STEP, &w)))
                    / (2.0 * FD_STEP);
                let an = if dependent { dot(&g.grad_cov, &w) } else { 0.0 };
                worst.record(rel_err(an, fd, FLOOR), || {
                    format!("{kind:?} d={d} full chol: {an:e} vs {fd:e}")
                });
            }
        }
    }
    worst.check("trust-region loss");
}
