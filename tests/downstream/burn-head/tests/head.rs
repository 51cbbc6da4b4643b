//! The user's head through the KL projection layer: autodiff gradients against central
//! finite differences in f64 (with the projection active and inactive), against the plain
//! tier's backward pass, a few optimizer steps that lower the loss, and the KL bound on
//! the projected distribution.
#![allow(deprecated)]

use burn::optim::{AdamConfig, GradientsParams};
use burn::tensor::{Device, Tensor};
use downstream_burn_head::{Batch, GaussianHead, tensor, values};
use trpl_core::{DiagProjection, ProjectionConfig, ProjectionKind, kl_parts_diag};

const OBS: usize = 3;
const ACT: usize = 2;
const N: usize = 6;
/// Box-pushing bounds of the paper.
const EPS_MEAN: f64 = 0.005;
const EPS_COV: f64 = 0.0005;
/// Weight of the trust-region loss.
const ALPHA_TR: f64 = 25.0;
/// Central-difference step used by the assertions (see `fd_error_against_the_step`).
const H: f64 = 1e-5;
/// Allowed relative difference between autodiff and central differences at `H`: the
/// truncation error is O(h²) ≈ 1e-10 and the rounding noise of the O(1) loss is
/// ≈ 1e-16 / h ≈ 1e-11, so this leaves two orders of magnitude.
const FD_TOL: f64 = 1e-7;

fn device() -> Device {
    Device::ndarray().autodiff()
}

fn cfg() -> ProjectionConfig {
    ProjectionConfig::new(ProjectionKind::Kl, EPS_MEAN, EPS_COV)
}

/// Deterministic pseudo-random numbers in [−1, 1] (a fixed sequence, no RNG needed).
fn wave(len: usize, phase: f64) -> Vec<f64> {
    (0..len)
        .map(|i| (1.7 * i as f64 + phase).sin() * (0.9 + 0.1 * (0.3 * i as f64).cos()))
        .collect()
}

/// The starting parameters: small weights, unit-ish standard deviations.
fn params0() -> Vec<f64> {
    wave(GaussianHead::num_params(OBS, ACT), 0.4)
        .iter()
        .map(|x| 0.3 * x)
        .collect()
}

/// A batch whose reference distribution is the head's prediction at `params0`.
fn batch(device: &Device) -> Batch {
    let obs = wave(N * OBS, 2.1);
    let actions = wave(N * ACT, 0.7)
        .iter()
        .map(|x| 1.5 * x)
        .collect::<Vec<_>>();
    let head = GaussianHead::from_params(OBS, ACT, &params0(), device);
    let obs_t = tensor(&obs, [N, OBS], device);
    let (m, s) = head.forward(obs_t.clone());
    Batch {
        obs: obs_t,
        actions: tensor(&actions, [N, ACT], device),
        old_mean: tensor(&values(&m), [N, ACT], device),
        old_std: tensor(&values(&s), [N, ACT], device),
    }
}

/// The parameters the gradient is checked at: `params0` moved by `scale` along a fixed
/// direction. `scale = 0.4` puts every covariance and five of the six means outside the
/// trust region; `0.004` leaves all inside (`setups_are_where_they_claim_to_be`).
fn params_at(scale: f64) -> Vec<f64> {
    let dir = wave(GaussianHead::num_params(OBS, ACT), 5.3);
    params0()
        .iter()
        .zip(dir)
        .map(|(p, v)| p + scale * v)
        .collect()
}

/// KL parts of the unprojected prediction at `params` from the reference, as multiples of
/// the bounds (the distance to the active/inactive switch is `|ratio − 1|`).
fn part_ratios(params: &[f64], b: &Batch, device: &Device) -> (Vec<f64>, Vec<f64>) {
    let head = GaussianHead::from_params(OBS, ACT, params, device);
    let (m, s) = head.forward(b.obs.clone());
    let k = kl_parts_diag(
        ACT,
        &values(&m),
        &values(&s),
        &values(&b.old_mean),
        &values(&b.old_std),
    )
    .expect("valid parts");
    (
        k.mean.iter().map(|x| x / EPS_MEAN).collect(),
        k.cov.iter().map(|x| x / EPS_COV).collect(),
    )
}

/// Value of a scalar `[1]` tensor.
fn scalar(t: &Tensor<1>) -> f64 {
    values(t)[0]
}

/// Central differences of `f` at `x` with step `h`, one coordinate at a time.
fn central(f: &dyn Fn(&[f64]) -> f64, x: &[f64], h: f64) -> Vec<f64> {
    (0..x.len())
        .map(|i| {
            let mut p = x.to_vec();
            p[i] = x[i] + h;
            let up = f(&p);
            p[i] = x[i] - h;
            let down = f(&p);
            (up - down) / (2.0 * h)
        })
        .collect()
}

/// `max |a − b| / max |b|`.
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(1e-300f64, |m, x| m.max(x.abs()));
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
        / scale
}

/// The negative log-likelihood of the projected head and its autodiff gradient.
fn nll_and_grad(params: &[f64], b: &Batch, device: &Device) -> (f64, Vec<f64>) {
    let head = GaussianHead::from_params(OBS, ACT, params, device);
    let parts = b.loss_parts(&head, &cfg()).expect("valid input");
    let value = scalar(&parts.nll);
    let grads = parts.nll.backward();
    (value, head.param_grads(&grads))
}

fn nll_value(params: &[f64], b: &Batch, device: &Device) -> f64 {
    let head = GaussianHead::from_params(OBS, ACT, params, device);
    scalar(&b.loss_parts(&head, &cfg()).expect("valid input").nll)
}

/// Where the checked points sit: at `scale = 0.4` every covariance and five of the six
/// means are projected, at `0.004` nothing is; no part lies within 30 % of its bound, so
/// no finite-difference step crosses the active/inactive switch (where the projection is
/// not differentiable).
#[test]
fn setups_are_where_they_claim_to_be() {
    let dev = device();
    let b = batch(&dev);
    let active = |r: &[f64]| r.iter().filter(|&&x| x > 1.0).count();
    let (mean_r, cov_r) = part_ratios(&params_at(0.4), &b, &dev);
    assert!(
        mean_r.iter().chain(&cov_r).all(|&r| (r - 1.0).abs() > 0.3),
        "active setup near the switch: mean {mean_r:?}, cov {cov_r:?}"
    );
    assert_eq!((active(&mean_r), active(&cov_r)), (N - 1, N));
    let head = GaussianHead::from_params(OBS, ACT, &params_at(0.4), &dev);
    let stats = b.loss_parts(&head, &cfg()).expect("valid").stats;
    assert_eq!(
        (stats.mean_active, stats.cov_active),
        (N - 1, N),
        "{stats:?}"
    );
    assert_eq!(stats.cov_not_converged, 0);
    let (mean_r, cov_r) = part_ratios(&params_at(0.004), &b, &dev);
    assert!(
        mean_r.iter().chain(&cov_r).all(|&r| r < 0.7),
        "inactive setup: every part well below its bound: mean {mean_r:?}, cov {cov_r:?}"
    );
}

/// (a) The gradient of the projected head's NLL w.r.t. the module's parameters equals
/// central differences, projection active and inactive.
#[test]
fn parameter_gradient_matches_central_differences() {
    let dev = device();
    let b = batch(&dev);
    for scale in [0.4, 0.004] {
        let x = params_at(scale);
        let (_, grad) = nll_and_grad(&x, &b, &dev);
        let fd = central(&|p| nll_value(p, &b, &dev), &x, H);
        let e = rel_err(&grad, &fd);
        assert!(
            e < FD_TOL,
            "scale {scale}: relative error {e:e}\nautodiff {grad:?}\nfd       {fd:?}"
        );
    }
}

/// The finite-difference error against the step: it falls as h² down to the rounding
/// floor of the O(1) loss (≈ 1e-16/h) and then rises — the floor is the loss's own rounding,
/// not the KL solver (whose stop at 1e-10 relative plus a final Halley correction leaves η
/// at rounding level). A solver-tolerance floor would instead show an error of roughly
/// tolerance/h, i.e. ≥ 1e-5 at h = 1e-5.
#[test]
fn fd_error_against_the_step() {
    let dev = device();
    let b = batch(&dev);
    let x = params_at(0.4);
    let (_, grad) = nll_and_grad(&x, &b, &dev);
    let errs: Vec<(f64, f64)> = [1e-3, 1e-4, 1e-5, 1e-6, 1e-7]
        .iter()
        .map(|&h| {
            (
                h,
                rel_err(&grad, &central(&|p| nll_value(p, &b, &dev), &x, h)),
            )
        })
        .collect();
    println!("active setup, relative FD error by step: {errs:?}");
    // Truncation regime: the error falls like h² between 1e-3 and 1e-4.
    assert!(errs[1].1 < errs[0].1 / 20.0, "{errs:?}");
    // Every step from 1e-4 to 1e-7 agrees to far better than any solver tolerance would allow.
    assert!(errs[1..].iter().all(|&(_, e)| e < 1e-6), "{errs:?}");
}

/// The projection's contribution by two implementations: burn's gradient w.r.t. the head
/// outputs (mean, std) equals the plain tier's `DiagProjection` backward of the analytic
/// NLL gradient.
#[test]
fn head_output_gradient_equals_the_plain_backward() {
    let dev = device();
    let b = batch(&dev);
    let head = GaussianHead::from_params(OBS, ACT, &params_at(0.4), &dev);
    let (m, s) = head.forward(b.obs.clone());
    let (m, s) = (values(&m), values(&s));
    let mean_t = tensor(&m, [N, ACT], &dev).require_grad();
    let std_t = tensor(&s, [N, ACT], &dev).require_grad();
    let (pm, ps) = trpl_core::burn_ops::project_diag(
        &cfg(),
        mean_t.clone(),
        std_t.clone(),
        b.old_mean.clone(),
        b.old_std.clone(),
    )
    .expect("valid");
    let nll = trpl_core::burn_ops::log_density_diag(b.actions.clone(), pm, ps)
        .sum()
        .mul_scalar(-1.0 / N as f64);
    let grads = nll.backward();
    let g_mean = values(&mean_t.grad(&grads).expect("mean grad"));
    let g_std = values(&std_t.grad(&grads).expect("std grad"));

    let p = DiagProjection::new(
        &cfg(),
        ACT,
        &m,
        &s,
        &values(&b.old_mean),
        &values(&b.old_std),
    )
    .expect("valid");
    let a = values(&b.actions);
    // d(−mean ln N(a; μ̃, σ̃²))/dμ̃ and /dσ̃.
    let (gm, gs): (Vec<f64>, Vec<f64>) = (0..N * ACT)
        .map(|i| {
            let (mu, sd) = (p.proj_mean()[i], p.proj_std()[i]);
            let r = a[i] - mu;
            (
                -r / (sd * sd) / N as f64,
                (1.0 / sd - r * r / (sd * sd * sd)) / N as f64,
            )
        })
        .unzip();
    let plain_mean = p.backward_mean(&gm).expect("shape");
    let plain_std = p.backward_std(&gs).expect("shape");
    let e = (rel_err(&g_mean, &plain_mean), rel_err(&g_std, &plain_std));
    assert!(e.0 < 1e-12 && e.1 < 1e-12, "{e:?}");
}

/// The training loss adds α_TR · mean KL(π ‖ stopgrad π̃). Its autodiff gradient is, by
/// design, not the derivative of its value (the target π̃ is detached): it equals central
/// differences of `nll(θ) + α_TR · KL(π_θ ‖ π̃(θ₀))` with the target frozen at the
/// evaluation point, and differs from central differences of the full value.
#[test]
fn trust_region_term_differentiates_with_a_frozen_target() {
    let dev = device();
    let b = batch(&dev);
    let x = params_at(0.4);
    let head = GaussianHead::from_params(OBS, ACT, &x, &dev);
    let parts = b.loss_parts(&head, &cfg()).expect("valid");
    let (frozen_mean, frozen_std) = (values(&parts.proj_mean), values(&parts.proj_std));
    let loss = b.loss(&head, &cfg(), ALPHA_TR).expect("valid");
    let grad = head.param_grads(&loss.backward());

    let frozen = |p: &[f64]| {
        let h = GaussianHead::from_params(OBS, ACT, p, &dev);
        let parts = b.loss_parts(&h, &cfg()).expect("valid");
        let (m, s) = h.forward(b.obs.clone());
        let tr = trpl_core::burn_ops::trust_region_loss_diag(
            &cfg(),
            m,
            s,
            tensor(&frozen_mean, [N, ACT], &dev),
            tensor(&frozen_std, [N, ACT], &dev),
            true,
        );
        scalar(&parts.nll) + ALPHA_TR * scalar(&tr)
    };
    let full = |p: &[f64]| {
        let h = GaussianHead::from_params(OBS, ACT, p, &dev);
        scalar(&b.loss(&h, &cfg(), ALPHA_TR).expect("valid"))
    };
    let e_frozen = rel_err(&grad, &central(&frozen, &x, H));
    let e_full = rel_err(&grad, &central(&full, &x, H));
    println!(
        "trust-region loss: rel error vs frozen-target FD {e_frozen:e}, vs full FD {e_full:e}"
    );
    assert!(e_frozen < FD_TOL, "frozen target: {e_frozen:e}");
    assert!(
        e_full > 1e3 * FD_TOL,
        "the detached target must show: {e_full:e}"
    );
}

/// (b) A few Adam steps lower the loss; (c) every projected distribution along the way
/// meets the KL bounds, and the bounds bind by the end.
#[test]
fn adam_steps_lower_the_loss_within_the_trust_region() {
    let dev = device();
    let b = batch(&dev);
    let mut head = GaussianHead::from_params(OBS, ACT, &params0(), &dev);
    let mut optim = AdamConfig::new().init();
    let mut losses = Vec::new();
    let mut last_stats = None;
    for _ in 0..30 {
        let kl = b.projected_kl(&head, &cfg()).expect("valid");
        assert!(
            kl.mean_max() <= EPS_MEAN * (1.0 + 1e-8) && kl.cov_max() <= EPS_COV * (1.0 + 1e-8),
            "bounds: mean {} cov {}",
            kl.mean_max(),
            kl.cov_max()
        );
        let parts = b.loss_parts(&head, &cfg()).expect("valid");
        last_stats = Some(parts.stats);
        let loss = parts.nll + parts.trust_region.mul_scalar(ALPHA_TR);
        losses.push(scalar(&loss));
        let grads = GradientsParams::from_grads(loss.backward(), &head);
        head = optim.step(0.02, head, grads);
    }
    let stats = last_stats.expect("steps ran");
    println!("losses {losses:?}\nlast step {stats:?}");
    assert!(
        losses[losses.len() - 1] < losses[0] - 0.01,
        "the loss must fall: {losses:?}"
    );
    assert!(
        stats.mean_active > 0 && stats.cov_active > 0,
        "after 30 steps the prediction has left the trust region, so the bound binds: {stats:?}"
    );
}
