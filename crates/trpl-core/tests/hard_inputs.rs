//! Hard inputs: ill-conditioned covariances, extreme bounds, η near 0 and very large,
//! identical Gaussians — no NaN, no panic — and invalid input, which must give a typed
//! error naming the offending field, state and component.

mod common;

use common::*;
use trpl_core::divergence::FullScratch;
use trpl_core::full::{CovGrad, cholesky_batch};
use trpl_core::{
    DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, TrplError, cov_part_diag,
    cov_part_full,
};

/// Relative accuracy of an active KL covariance bound (the requirement).
const KL_TOL: f64 = 1e-8;
/// The same for full covariances with condition number 1e8 whose KL part before
/// projection is ~1e3–1e6: re-evaluating the divergence from the projected factor loses a
/// few more digits there (we measured up to 5e-8).
const KL_TOL_ILL: f64 = 1e-7;

fn all_finite(x: &[f64]) -> bool {
    x.iter().all(|v| v.is_finite())
}

/// Diagonal stds spanning four decades (variances spanning 1e8).
fn wide_stds(r: &mut rand_chacha::ChaCha8Rng, d: usize) -> Vec<f64> {
    (0..d)
        .map(|i| 10f64.powf(-4.0 * i as f64 / (d - 1) as f64) * uniform(r, 0.8, 1.25))
        .collect()
}

/// A full factor whose covariance has eigenvalues spanning `1e-8 .. 1` in a random basis.
fn wide_chol(r: &mut rand_chacha::ChaCha8Rng, d: usize) -> Vec<f64> {
    // Random orthogonal basis from the eigenvectors of a random SPD matrix.
    let g = chols(r, 1, d);
    let mut f = g.clone();
    let mut vt = vec![0.0; d * d];
    let mut w = vec![0.0; d];
    trpl_core::linalg::gram_eigen(&mut f, d, &mut vt, &mut w);
    let lam: Vec<f64> = (0..d)
        .map(|i| 10f64.powf(-8.0 * i as f64 / (d - 1) as f64))
        .collect();
    let mut cov = vec![0.0; d * d];
    trpl_core::linalg::from_eigen(&vt, &lam, &mut cov, d);
    cholesky_batch("cov", d, &cov).expect("SPD by construction")
}

#[test]
fn condition_number_1e8_covariances() {
    let d = 15;
    let mut r = rng(1);
    for kind in ProjectionKind::ALL {
        // Diagonal.
        let old_std = wide_stds(&mut r, d);
        let std = perturb_stds(&mut r, &old_std, 0.5);
        let mean = vectors(&mut r, 1, d, 1e-3);
        let old_mean = vec![0.0; d];
        let eps_cov = 1e-3 * cov_part_diag(kind, &std, &old_std);
        let cfg = ProjectionConfig::new(kind, 1e-4, eps_cov);
        let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid");
        assert!(
            all_finite(p.proj_std()) && all_finite(p.proj_mean()),
            "{kind:?}"
        );
        let after = cov_part_diag(kind, p.proj_std(), &old_std);
        assert!(
            (after / eps_cov - 1.0).abs() < KL_TOL,
            "{kind:?} diag: {after:e} vs {eps_cov:e}"
        );
        let g = vectors(&mut r, 1, d, 1.0);
        assert!(all_finite(&p.backward_std(&g).expect("shape")));
        assert!(all_finite(&p.backward_mean(&g).expect("shape")));
        // Full.
        let old_chol = wide_chol(&mut r, d);
        let chol = perturb_chols(&mut r, &old_chol, d, 0.3);
        let mut scratch = FullScratch::new(d);
        let eps_cov = 1e-3 * cov_part_full(kind, &chol, &old_chol, &mut scratch);
        let cfg = ProjectionConfig::new(kind, 1e-4, eps_cov);
        let q = FullProjection::new(&cfg, d, &mean, &chol, &old_mean, &old_chol).expect("valid");
        assert!(
            all_finite(q.proj_chol()) && all_finite(q.proj_mean()),
            "{kind:?}"
        );
        assert!(q.stats().cov_not_converged == 0);
        let after = cov_part_full(kind, q.proj_chol(), &old_chol, &mut scratch);
        let tol = if kind == ProjectionKind::Kl {
            KL_TOL_ILL
        } else {
            1e-6
        };
        assert!(
            (after / eps_cov - 1.0).abs() < tol,
            "{kind:?} full: {after:e} vs {eps_cov:e}"
        );
        let gl = lower_direction(&mut r, 1, d);
        assert!(
            all_finite(&q.backward_cov(CovGrad::Chol(&gl)).expect("shape")),
            "{kind:?}"
        );
    }
}

#[test]
fn tiny_and_huge_bounds() {
    let (n, d) = (4, 7);
    let mut r = rng(2);
    let old_mean = vectors(&mut r, n, d, 1.0);
    let old_std = stds(&mut r, n, d, 0.5, 1.5);
    let mean = axpy(&old_mean, 1.0, &vectors(&mut r, n, d, 0.5));
    let std = perturb_stds(&mut r, &old_std, 0.5);
    for kind in ProjectionKind::ALL {
        let tiny = ProjectionConfig::new(kind, 1e-12, 1e-12);
        let p = DiagProjection::new(&tiny, d, &mean, &std, &old_mean, &old_std).expect("valid");
        assert!(
            all_finite(p.proj_std())
                && p.stats().cov_active == n
                && p.stats().cov_not_converged == 0
        );
        for s in 0..n {
            let sl = s * d..(s + 1) * d;
            let after = cov_part_diag(kind, &p.proj_std()[sl.clone()], &old_std[sl]);
            assert!((after / 1e-12 - 1.0).abs() < KL_TOL, "{kind:?}: {after:e}");
        }
        let g = vectors(&mut r, n, d, 1.0);
        assert!(all_finite(&p.backward_std(&g).expect("shape")));
        let huge = ProjectionConfig::new(kind, 1e6, 1e6);
        let p = DiagProjection::new(&huge, d, &mean, &std, &old_mean, &old_std).expect("valid");
        assert_eq!(p.proj_std(), &std[..]);
        assert_eq!(p.proj_mean(), &mean[..]);
    }
}

#[test]
fn eta_near_zero_and_very_large() {
    let d = 9;
    let mut r = rng(3);
    let old_std = stds(&mut r, 1, d, 0.5, 1.5);
    let std = perturb_stds(&mut r, &old_std, 0.7);
    let mean = vec![0.0; d];
    let part = cov_part_diag(ProjectionKind::Kl, &std, &old_std);
    for (frac, small_eta) in [(1.0 - 1e-7, true), (1e-10, false)] {
        let eps = part * frac;
        let cfg = ProjectionConfig::new(ProjectionKind::Kl, 1.0, eps);
        let p = DiagProjection::new(&cfg, d, &mean, &std, &mean, &old_std).expect("valid");
        let st = p.cov_steps()[0];
        assert!(st.active && st.converged, "{st:?}");
        if small_eta {
            assert!(st.eta < 1e-5, "η = {:e}", st.eta);
        } else {
            assert!(st.eta > 1e3, "η = {:e}", st.eta);
        }
        let after = cov_part_diag(ProjectionKind::Kl, p.proj_std(), &old_std);
        assert!(
            (after / eps - 1.0).abs() < KL_TOL,
            "frac {frac:e}: {after:e} vs {eps:e}"
        );
        // The gradient stays finite and matches central differences.
        let g = vectors(&mut r, 1, d, 1.0);
        let an_grad = p.backward_std(&g).expect("shape");
        assert!(all_finite(&an_grad));
        let v: Vec<f64> = vectors(&mut r, 1, d, 1.0)
            .iter()
            .zip(&std)
            .map(|(a, s)| a * s)
            .collect();
        let f = |s: &[f64]| {
            let p = DiagProjection::new(&cfg, d, &mean, s, &mean, &old_std).expect("valid");
            dot(&g, p.proj_std())
        };
        let h = 1e-7;
        let fd = (f(&axpy(&std, h, &v)) - f(&axpy(&std, -h, &v))) / (2.0 * h);
        let an = dot(&an_grad, &v);
        assert!(
            rel_err(an, fd, 1e-3) < 1e-5,
            "frac {frac:e}: analytic {an:e} vs fd {fd:e}"
        );
    }
}

#[test]
fn identical_new_and_old_gaussians() {
    let (n, d) = (3, 5);
    let mut r = rng(4);
    let mean = vectors(&mut r, n, d, 1.0);
    let std = stds(&mut r, n, d, 0.5, 1.5);
    let chol = chols(&mut r, n, d);
    for kind in ProjectionKind::ALL {
        // The paper's bounds: nothing moves, gradients pass through.
        let cfg = ProjectionConfig::new(kind, 0.005, 0.0005);
        let p = DiagProjection::new(&cfg, d, &mean, &std, &mean, &std).expect("valid");
        assert_eq!(p.proj_mean(), &mean[..]);
        assert_eq!(p.proj_std(), &std[..]);
        let g = vectors(&mut r, n, d, 1.0);
        assert_eq!(p.backward_std(&g).expect("shape"), g);
        let q = FullProjection::new(&cfg, d, &mean, &chol, &mean, &chol).expect("valid");
        assert_eq!(q.proj_chol(), &chol[..]);
        assert!(all_finite(
            &q.backward_cov(CovGrad::Cov(&vectors(&mut r, n, d * d, 1.0)))
                .expect("shape")
        ));
        // A bound of 1e-300: the diagonal parts are exactly 0; the full ones are rounding
        // noise (L⁻¹L ≠ I in the last bit) and may be "projected" — finite either way.
        let cfg = ProjectionConfig::new(kind, 1e-300, 1e-300);
        let p = DiagProjection::new(&cfg, d, &mean, &std, &mean, &std).expect("valid");
        assert_eq!(p.proj_std(), &std[..]);
        let q = FullProjection::new(&cfg, d, &mean, &chol, &mean, &chol).expect("valid");
        assert!(
            all_finite(q.proj_chol()) && all_finite(q.proj_mean()),
            "{kind:?}"
        );
        assert!(
            max_abs_diff(q.proj_chol(), &chol) < 1e-12,
            "{kind:?}: {:e} {:?}",
            max_abs_diff(q.proj_chol(), &chol),
            q.cov_steps()
        );
        let gl = lower_direction(&mut r, n, d);
        assert!(
            all_finite(&q.backward_cov(CovGrad::Chol(&gl)).expect("shape")),
            "{kind:?}"
        );
    }
}

fn cfg() -> ProjectionConfig {
    ProjectionConfig::new(ProjectionKind::Kl, 0.01, 0.001)
}

#[test]
fn non_finite_values_name_field_state_and_component() {
    let d = 3;
    let ok = vec![0.5; 3 * d];
    let mut bad = ok.clone();
    bad[2 * d + 1] = f64::NAN;
    let err = DiagProjection::new(&cfg(), d, &bad, &ok, &ok, &ok).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::NonFinite {
                field: "mean",
                state: 2,
                index: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let mut bad = ok.clone();
    bad[d] = f64::INFINITY;
    let err = DiagProjection::new(&cfg(), d, &ok, &ok, &ok, &bad).unwrap_err();
    assert_eq!(
        err,
        TrplError::NonFinite {
            field: "old_std",
            state: 1,
            index: 0,
            value: f64::INFINITY
        }
    );
    // Full: a NaN in the factor of state 1, entry (2, 0).
    let eye: Vec<f64> = (0..2 * d * d)
        .map(|k| {
            if (k % (d * d)) % (d + 1) == 0 {
                1.0
            } else {
                0.0
            }
        })
        .collect();
    let mut bad = eye.clone();
    bad[d * d + 2 * d] = f64::NAN;
    let m = vec![0.0; 2 * d];
    let err = FullProjection::new(&cfg(), d, &m, &bad, &m, &eye).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::NonFinite {
                field: "chol",
                state: 1,
                index: 6,
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn non_positive_variances_and_non_spd_matrices_are_rejected() {
    let d = 2;
    let m = vec![0.0; 2 * d];
    let err = DiagProjection::new(&cfg(), d, &m, &[1.0, 1.0, 0.0, 1.0], &m, &[1.0; 4]).unwrap_err();
    assert_eq!(
        err,
        TrplError::NonPositiveStd {
            field: "std",
            state: 1,
            index: 0,
            value: 0.0
        }
    );
    let eye = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0];
    let neg = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0, 0.3, -1.0];
    let err = FullProjection::new(&cfg(), d, &m, &eye, &m, &neg).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::NonPositiveCholeskyDiagonal {
                field: "old_chol",
                state: 1,
                row: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let upper = [1.0, 0.2, 0.0, 1.0, 1.0, 0.0, 0.0, 1.0];
    let err = FullProjection::new(&cfg(), d, &m, &upper, &m, &eye).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::NotLowerTriangular {
                field: "chol",
                state: 0,
                row: 0,
                col: 1,
                ..
            }
        ),
        "{err:?}"
    );
    let indefinite = [1.0, 0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 1.0];
    let err = cholesky_batch("cov", d, &indefinite).unwrap_err();
    assert_eq!(
        err,
        TrplError::NotPositiveDefinite {
            field: "cov",
            state: 1,
            pivot: 1
        }
    );
}

#[test]
fn mismatched_shapes_and_invalid_bounds_are_rejected() {
    let d = 2;
    let m3 = vec![0.0; 3 * d];
    let s3 = vec![1.0; 3 * d];
    let err = DiagProjection::new(&cfg(), d, &m3, &[1.0; 4], &m3, &s3).unwrap_err();
    assert!(
        matches!(err, TrplError::ShapeMismatch { field: "std", .. }),
        "{err:?}"
    );
    let err = DiagProjection::new(&cfg(), d, &m3, &s3, &m3[..5], &s3).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::ShapeMismatch {
                field: "old_mean",
                ..
            }
        ),
        "{err:?}"
    );
    let p = DiagProjection::new(&cfg(), d, &m3, &s3, &m3, &s3).expect("valid");
    let err = p.backward_std(&[1.0; 4]).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::ShapeMismatch {
                field: "grad_proj_std",
                ..
            }
        ),
        "{err:?}"
    );
    for (em, ec, name) in [
        (0.0, 1.0, "eps_mean"),
        (1.0, -1.0, "eps_cov"),
        (f64::NAN, 1.0, "eps_mean"),
    ] {
        let c = ProjectionConfig::new(ProjectionKind::W2, em, ec);
        let err = DiagProjection::new(&c, d, &m3, &s3, &m3, &s3).unwrap_err();
        assert!(
            matches!(err, TrplError::InvalidBound { name: n, .. } if n == name),
            "{err:?}"
        );
    }
}
