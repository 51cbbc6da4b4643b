//! The burn integration: values and gradients of the custom autodiff steps equal the plain
//! analytic ones, for f64 and f32 tensors, on autodiff and plain devices.
#![cfg(feature = "burn")]
// The project runs burn on the NdArray backend, which burn 0.22 marks deprecated.
#![allow(deprecated)]

mod common;

use burn::tensor::{DType, Device, Tensor, TensorCreationOptions, TensorData};
use common::*;
use trpl_core::burn_ops;
use trpl_core::full::CovGrad;
use trpl_core::loss;
use trpl_core::{DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, TrplError};

/// Burn's gradient must equal the plain analytic gradient up to rounding (the same f64
/// code runs in both; only the summation of `G ⊙ X` differs).
const F64_TOL: f64 = 1e-12;
/// f32 tensors: values and gradients agree with the f64 computation to f32 precision
/// (inputs are rounded to f32 before the f64 projection runs).
const F32_TOL: f64 = 1e-4;

fn ad() -> Device {
    Device::ndarray().autodiff()
}

fn opts(device: &Device, dtype: DType) -> TensorCreationOptions {
    TensorCreationOptions::new(device.clone()).with_dtype(dtype)
}

fn t2(v: &[f64], n: usize, d: usize, device: &Device, dtype: DType) -> Tensor<2> {
    Tensor::from_data(TensorData::new(v.to_vec(), [n, d]), opts(device, dtype))
}

fn t3(v: &[f64], n: usize, d: usize, device: &Device, dtype: DType) -> Tensor<3> {
    Tensor::from_data(TensorData::new(v.to_vec(), [n, d, d]), opts(device, dtype))
}

fn values<const D: usize>(t: &Tensor<D>) -> Vec<f64> {
    t.clone()
        .into_data()
        .convert::<f64>()
        .try_to_vec::<f64>()
        .expect("f64 data")
}

fn max_rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
    max_abs_diff(a, b) / scale
}

fn diag_inputs(seed: u64, n: usize, d: usize) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut r = rng(seed);
    let old_mean = vectors(&mut r, n, d, 1.0);
    let old_std = stds(&mut r, n, d, 0.5, 1.5);
    let mean = axpy(&old_mean, 1.0, &vectors(&mut r, n, d, 0.3));
    let std = perturb_stds(&mut r, &old_std, 0.4);
    (mean, std, old_mean, old_std)
}

#[test]
fn diagonal_op_gradient_equals_the_analytic_gradient() {
    let (n, d) = (9, 7);
    for kind in ProjectionKind::ALL {
        for dtype in [DType::F64, DType::F32] {
            let (mean, std, old_mean, old_std) = diag_inputs(3, n, d);
            let cfg = ProjectionConfig::new(kind, 0.01, 0.005);
            let dev = ad();
            let mean_t = t2(&mean, n, d, &dev, dtype).require_grad();
            let std_t = t2(&std, n, d, &dev, dtype).require_grad();
            let (pm, ps) = burn_ops::project_diag(
                &cfg,
                mean_t.clone(),
                std_t.clone(),
                t2(&old_mean, n, d, &dev, dtype),
                t2(&old_std, n, d, &dev, dtype),
            )
            .expect("valid input");
            assert_eq!(pm.dtype(), dtype);
            assert_eq!(ps.dtype(), dtype);
            let mut r = rng(11);
            let gm = vectors(&mut r, n, d, 1.0);
            let gs = vectors(&mut r, n, d, 1.0);
            let loss = (pm.clone() * t2(&gm, n, d, &dev, dtype)).sum()
                + (ps.clone() * t2(&gs, n, d, &dev, dtype)).sum();
            let grads = loss.backward();
            let g_mean = values(&mean_t.grad(&grads).expect("mean gradient"));
            let g_std = values(&std_t.grad(&grads).expect("std gradient"));
            // The plain tier on the same (possibly f32-rounded) inputs.
            let round = |v: &[f64]| values(&t2(v, n, d, &Device::ndarray(), dtype));
            let p = DiagProjection::new(
                &cfg,
                d,
                &round(&mean),
                &round(&std),
                &round(&old_mean),
                &round(&old_std),
            )
            .expect("valid input");
            let tol = if dtype == DType::F64 {
                F64_TOL
            } else {
                F32_TOL
            };
            let e = [
                max_rel(&values(&pm), p.proj_mean()),
                max_rel(&values(&ps), p.proj_std()),
                max_rel(&g_mean, &p.backward_mean(&round(&gm)).expect("shape")),
                max_rel(&g_std, &p.backward_std(&round(&gs)).expect("shape")),
            ];
            assert!(
                e.iter().all(|&x| x < tol),
                "{kind:?} {dtype:?}: relative errors (mean, std, grad mean, grad std) {e:?}"
            );
            assert!(
                p.stats().cov_active > 0 && p.stats().mean_active > 0,
                "{kind:?}: {:?}",
                p.stats()
            );
        }
    }
}

#[test]
fn full_op_gradient_equals_the_analytic_gradient() {
    let (n, d) = (5, 4);
    for kind in ProjectionKind::ALL {
        for dtype in [DType::F64, DType::F32] {
            let mut r = rng(21);
            let old_mean = vectors(&mut r, n, d, 1.0);
            let old_chol = chols(&mut r, n, d);
            let mean = axpy(&old_mean, 1.0, &vectors(&mut r, n, d, 0.3));
            let chol = perturb_chols(&mut r, &old_chol, d, 0.3);
            let cfg = ProjectionConfig::new(kind, 0.01, 0.005);
            let dev = ad();
            let mean_t = t2(&mean, n, d, &dev, dtype).require_grad();
            let chol_t = t3(&chol, n, d, &dev, dtype).require_grad();
            let (pm, pc) = burn_ops::project_full(
                &cfg,
                mean_t.clone(),
                chol_t.clone(),
                t2(&old_mean, n, d, &dev, dtype),
                t3(&old_chol, n, d, &dev, dtype),
            )
            .expect("valid input");
            let gm = vectors(&mut r, n, d, 1.0);
            let gc = lower_direction(&mut r, n, d);
            let loss = (pm.clone() * t2(&gm, n, d, &dev, dtype)).sum()
                + (pc.clone() * t3(&gc, n, d, &dev, dtype)).sum();
            let grads = loss.backward();
            let g_mean = values(&mean_t.grad(&grads).expect("mean gradient"));
            let g_chol = values(&chol_t.grad(&grads).expect("chol gradient"));
            let round2 = |v: &[f64]| values(&t2(v, n, d, &Device::ndarray(), dtype));
            let round3 = |v: &[f64]| values(&t3(v, n, d, &Device::ndarray(), dtype));
            let p = FullProjection::new(
                &cfg,
                d,
                &round2(&mean),
                &round3(&chol),
                &round2(&old_mean),
                &round3(&old_chol),
            )
            .expect("valid input");
            let tol = if dtype == DType::F64 {
                F64_TOL
            } else {
                F32_TOL
            };
            let e = [
                max_rel(&values(&pm), p.proj_mean()),
                max_rel(&values(&pc), p.proj_chol()),
                max_rel(&g_mean, &p.backward_mean(&round2(&gm)).expect("shape")),
                max_rel(
                    &g_chol,
                    &p.backward_cov(CovGrad::Chol(&round3(&gc))).expect("shape"),
                ),
            ];
            assert!(
                e.iter().all(|&x| x < tol),
                "{kind:?} {dtype:?}: relative errors (mean, chol, grad mean, grad chol) {e:?}"
            );
        }
    }
}

#[test]
fn shared_covariance_is_projected_once_and_plain_devices_work() {
    let (n, d) = (6, 3);
    let (mean, _, old_mean, _) = diag_inputs(5, n, d);
    let std = vec![0.9, 1.6, 0.4];
    let old_std = vec![1.0, 1.0, 0.5];
    let cfg = ProjectionConfig::new(ProjectionKind::Kl, 0.01, 0.001);
    for dev in [ad(), Device::ndarray()] {
        let (pm, ps) = burn_ops::project_diag(
            &cfg,
            t2(&mean, n, d, &dev, DType::F64),
            t2(&std, 1, d, &dev, DType::F64),
            t2(&old_mean, n, d, &dev, DType::F64),
            t2(&old_std, 1, d, &dev, DType::F64),
        )
        .expect("valid input");
        assert_eq!(pm.dims(), [n, d]);
        assert_eq!(ps.dims(), [1, d]);
        let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std).expect("valid");
        assert_eq!(values(&ps), p.proj_std());
        assert_eq!(values(&pm), p.proj_mean());
    }
}

#[test]
fn invalid_tensors_give_typed_errors() {
    let dev = ad();
    let cfg = ProjectionConfig::new(ProjectionKind::Kl, 0.01, 0.001);
    let ok = t2(&[0.0, 0.0, 0.0, 0.0], 2, 2, &dev, DType::F64);
    let std_bad = t2(&[1.0, 1.0, 1.0, -2.0], 2, 2, &dev, DType::F64);
    let one = t2(&[1.0; 4], 2, 2, &dev, DType::F64);
    let err =
        burn_ops::project_diag(&cfg, ok.clone(), std_bad, ok.clone(), one.clone()).unwrap_err();
    assert_eq!(
        err,
        TrplError::NonPositiveStd {
            field: "std",
            state: 1,
            index: 1,
            value: -2.0
        }
    );
    let wrong = t2(&[1.0; 6], 2, 3, &dev, DType::F64);
    let err = burn_ops::project_diag(&cfg, ok.clone(), one.clone(), ok, wrong).unwrap_err();
    assert!(
        matches!(
            err,
            TrplError::ShapeMismatch {
                field: "old_std",
                ..
            }
        ),
        "{err:?}"
    );
}

#[test]
fn trust_region_losses_match_the_plain_losses() {
    let (n, d) = (7, 4);
    for kind in ProjectionKind::ALL {
        for dependent in [true, false] {
            // Diagonal, from ordinary burn operations.
            let (mean, std, pmean, pstd) = diag_inputs(31, n, d);
            let cfg = ProjectionConfig::new(kind, 0.01, 0.001);
            let dev = ad();
            let mean_t = t2(&mean, n, d, &dev, DType::F64).require_grad();
            let std_t = t2(&std, n, d, &dev, DType::F64).require_grad();
            let l = burn_ops::trust_region_loss_diag(
                &cfg,
                mean_t.clone(),
                std_t.clone(),
                t2(&pmean, n, d, &dev, DType::F64),
                t2(&pstd, n, d, &dev, DType::F64),
                dependent,
            );
            let plain =
                loss::trust_region_loss_diag(kind, d, &mean, &std, &pmean, &pstd, dependent)
                    .expect("valid");
            let grads = l.backward();
            let v = values(&l);
            assert!(
                rel_err(v[0], plain.value, 1e-300) < F64_TOL,
                "{kind:?} diag: {} vs {}",
                v[0],
                plain.value
            );
            let gm = values(&mean_t.grad(&grads).expect("mean grad"));
            assert!(
                max_rel(&gm, &plain.grad_mean) < 1e-10,
                "{kind:?} diag mean grad"
            );
            if dependent {
                let gs = values(&std_t.grad(&grads).expect("std grad"));
                assert!(
                    max_rel(&gs, &plain.grad_cov) < 1e-10,
                    "{kind:?} diag std grad"
                );
            }
            // Full, a custom step with the analytic gradient.
            let mut r = rng(41);
            let pchol = chols(&mut r, n, d);
            let chol = perturb_chols(&mut r, &pchol, d, 0.3);
            let mean_t = t2(&mean, n, d, &dev, DType::F64).require_grad();
            let chol_t = t3(&chol, n, d, &dev, DType::F64).require_grad();
            let l = burn_ops::trust_region_loss_full(
                &cfg,
                mean_t.clone(),
                chol_t.clone(),
                t2(&pmean, n, d, &dev, DType::F64),
                t3(&pchol, n, d, &dev, DType::F64),
                dependent,
            );
            let plain =
                loss::trust_region_loss_full(kind, d, &mean, &chol, &pmean, &pchol, dependent)
                    .expect("valid");
            let grads = l.backward();
            assert!(
                rel_err(values(&l)[0], plain.value, 1e-300) < F64_TOL,
                "{kind:?} full value"
            );
            let gm = values(&mean_t.grad(&grads).expect("mean grad"));
            assert!(
                max_rel(&gm, &plain.grad_mean) < F64_TOL,
                "{kind:?} full mean grad"
            );
            if dependent {
                let gc = values(&chol_t.grad(&grads).expect("chol grad"));
                assert!(
                    max_rel(&gc, &plain.grad_cov) < F64_TOL,
                    "{kind:?} full chol grad"
                );
            }
        }
    }
}

/// Projection, log-density and trust-region loss chained in one graph, as BBRL-TRPL uses
/// them: the gradient reaches the network outputs through both terms.
#[test]
fn projection_chains_with_log_density_and_loss() {
    let (n, d) = (8, 3);
    let (mean, std, old_mean, old_std) = diag_inputs(51, n, d);
    let mut r = rng(52);
    let x = vectors(&mut r, n, d, 1.0);
    let cfg = ProjectionConfig::new(ProjectionKind::Kl, 0.005, 0.0005);
    let dev = ad();
    let mean_t = t2(&mean, n, d, &dev, DType::F32).require_grad();
    let std_t = t2(&std, n, d, &dev, DType::F32).require_grad();
    let (pm, ps) = burn_ops::project_diag(
        &cfg,
        mean_t.clone(),
        std_t.clone(),
        t2(&old_mean, n, d, &dev, DType::F32),
        t2(&old_std, n, d, &dev, DType::F32),
    )
    .expect("valid");
    let lp = burn_ops::log_density_diag(t2(&x, n, d, &dev, DType::F32), pm.clone(), ps.clone());
    let tr = burn_ops::trust_region_loss_diag(&cfg, mean_t.clone(), std_t.clone(), pm, ps, true);
    let total = lp.mean().neg() + tr.mul_scalar(25.0);
    let grads = total.backward();
    for g in [mean_t.grad(&grads), std_t.grad(&grads)] {
        let g = values(&g.expect("gradient"));
        assert!(
            g.iter().all(|v| v.is_finite()) && g.iter().any(|v| *v != 0.0),
            "{g:?}"
        );
    }
}

#[test]
fn full_log_density_matches_the_plain_density_and_its_gradient() {
    let (n, d) = (4, 3);
    let mut r = rng(61);
    let x = vectors(&mut r, n, d, 1.0);
    let mean = vectors(&mut r, n, d, 0.5);
    let chol = chols(&mut r, n, d);
    let dev = ad();
    let mean_t = t2(&mean, n, d, &dev, DType::F64).require_grad();
    let chol_t = t3(&chol, n, d, &dev, DType::F64).require_grad();
    let lp = burn_ops::log_density_full(
        t2(&x, n, d, &dev, DType::F64),
        mean_t.clone(),
        chol_t.clone(),
    )
    .expect("valid");
    let lpv = values(&lp);
    let mut tmp = vec![0.0; d];
    let plain: Vec<f64> = (0..n)
        .map(|s| {
            trpl_core::log_density_full(
                &x[s * d..(s + 1) * d],
                &mean[s * d..(s + 1) * d],
                &chol[s * d * d..(s + 1) * d * d],
                &mut tmp,
            )
        })
        .collect();
    assert!(max_rel(&lpv, &plain) < F64_TOL);
    // Gradient of Σ_s lp_s against central differences along a random factor direction.
    let grads = lp.sum().backward();
    let gc = values(&chol_t.grad(&grads).expect("chol grad"));
    let v = lower_direction(&mut r, n, d);
    let f = |c: &[f64]| -> f64 {
        (0..n)
            .map(|s| {
                trpl_core::log_density_full(
                    &x[s * d..(s + 1) * d],
                    &mean[s * d..(s + 1) * d],
                    &c[s * d * d..(s + 1) * d * d],
                    &mut vec![0.0; d],
                )
            })
            .sum()
    };
    let h = 1e-6;
    let fd = (f(&axpy(&chol, h, &v)) - f(&axpy(&chol, -h, &v))) / (2.0 * h);
    let an = dot(&gc, &v);
    assert!(rel_err(an, fd, 1e-3) < 1e-6, "analytic {an} vs fd {fd}");
}

#[test]
fn entropy_control_matches_the_plain_functions() {
    use trpl_core::entropy::{
        entropy_project_diag, entropy_project_diag_backward, entropy_project_full,
        entropy_project_full_backward,
    };
    let (n, d) = (4, 3);
    let mut r = rng(71);
    let std = stds(&mut r, n, d, 0.2, 1.5);
    let beta = trpl_core::entropy_diag(&std[..d]) + 0.2; // row 0 is below the bound
    let dev = ad();
    let std_t = t2(&std, n, d, &dev, DType::F64).require_grad();
    let out = burn_ops::entropy_control_diag(std_t.clone(), beta);
    let g = vectors(&mut r, n, d, 1.0);
    let grads = (out.clone() * t2(&g, n, d, &dev, DType::F64))
        .sum()
        .backward();
    let got = values(&out);
    let got_g = values(&std_t.grad(&grads).expect("grad"));
    let mut changed = 0;
    for s in 0..n {
        let sl = s * d..(s + 1) * d;
        let mut o = vec![0.0; d];
        let scale = entropy_project_diag(&std[sl.clone()], beta, &mut o);
        changed += usize::from(scale != 1.0);
        let mut gs = vec![0.0; d];
        entropy_project_diag_backward(&std[sl.clone()], scale, &o, &g[sl.clone()], &mut gs);
        assert!(max_rel(&got[sl.clone()], &o) < F64_TOL);
        assert!(
            max_rel(&got_g[sl.clone()], &gs) < 1e-10,
            "state {s}: {:?} vs {gs:?}",
            &got_g[sl]
        );
    }
    assert!(changed >= 1);
    // Cholesky factors.
    let chol = chols(&mut r, n, d);
    let beta = trpl_core::entropy_full(&chol[..d * d], d) + 0.2;
    let chol_t = t3(&chol, n, d, &dev, DType::F64).require_grad();
    let out = burn_ops::entropy_control_full(chol_t.clone(), beta);
    let g = lower_direction(&mut r, n, d);
    let grads = (out.clone() * t3(&g, n, d, &dev, DType::F64))
        .sum()
        .backward();
    let got = values(&out);
    let got_g = values(&chol_t.grad(&grads).expect("grad"));
    for s in 0..n {
        let sl = s * d * d..(s + 1) * d * d;
        let mut o = vec![0.0; d * d];
        let scale = entropy_project_full(&chol[sl.clone()], d, beta, &mut o);
        let mut gs = vec![0.0; d * d];
        entropy_project_full_backward(&chol[sl.clone()], d, scale, &o, &g[sl.clone()], &mut gs);
        assert!(max_rel(&got[sl.clone()], &o) < F64_TOL);
        // burn also reports gradient on the (zero) upper triangle entries; compare all.
        assert!(
            max_rel(&got_g[sl.clone()], &gs) < 1e-10,
            "state {s}: {:?} vs {gs:?}",
            &got_g[sl]
        );
    }
}
