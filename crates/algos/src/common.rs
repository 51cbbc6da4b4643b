//! Pieces shared by the algorithm files: inference copies, finiteness checks, batch
//! statistics and minibatch gathering.

use burn::tensor::Tensor;

use crate::error::{AlgoError, Result};
use crate::nn::Parameters;
use crate::tensor::to_real_vec;

/// Offset added to the standard deviation when normalising advantages.
pub const ADV_NORM_EPS: f64 = 1e-8;

/// A copy of `model` whose tensors carry no autodiff, for sampling and evaluation.
pub fn inference_copy<M: Parameters + Clone>(model: &M) -> M {
    let mut m = model.clone();
    m.visit_mut(&mut |_, t| *t = t.clone().inner());
    m
}

/// The name of the first parameter of `model` holding a NaN or infinity.
pub fn first_non_finite_param(model: &impl Parameters) -> Option<String> {
    let mut bad = None;
    model.visit(&mut |name, t| {
        if bad.is_none() && to_real_vec(t).iter().any(|x| !x.is_finite()) {
            bad = Some(name.to_string());
        }
    });
    bad
}

/// Fails with [`AlgoError::NonFinite`] if any parameter of `model` is not finite.
pub fn check_params(model: &impl Parameters, iteration: u64) -> Result<()> {
    match first_non_finite_param(model) {
        Some(quantity) => Err(AlgoError::NonFinite {
            iteration,
            quantity,
        }),
        None => Ok(()),
    }
}

/// Fails with [`AlgoError::NonFinite`] naming `quantity` if `v` is not finite.
pub fn check_value(v: f64, quantity: &str, iteration: u64) -> Result<f64> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(AlgoError::NonFinite {
            iteration,
            quantity: quantity.to_string(),
        })
    }
}

/// Mean of a slice (NaN for an empty slice).
pub fn mean(xs: &[f64]) -> f64 {
    xs.iter().sum::<f64>() / xs.len() as f64
}

/// Sample standard deviation (n − 1 in the denominator, as `torch.std`).
pub fn sample_std(xs: &[f64]) -> f64 {
    let m = mean(xs);
    (xs.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (xs.len() as f64 - 1.0)).sqrt()
}

/// `(x − mean) / (std + ε)` in place, std as in [`sample_std`].
pub fn normalize_advantages(xs: &mut [f64]) {
    let m = mean(xs);
    let s = sample_std(xs);
    for x in xs.iter_mut() {
        *x = (*x - m) / (s + ADV_NORM_EPS);
    }
}

/// `1 − Var(targets − predictions) / Var(targets)`; NaN when the targets are constant.
pub fn explained_variance(predictions: &[f64], targets: &[f64]) -> f64 {
    let var = |v: &[f64]| {
        let m = mean(v);
        v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / v.len() as f64
    };
    let resid: Vec<f64> = targets
        .iter()
        .zip(predictions)
        .map(|(t, p)| t - p)
        .collect();
    let vt = var(targets);
    if vt == 0.0 {
        f64::NAN
    } else {
        1.0 - var(&resid) / vt
    }
}

/// Rows `idx` of a row-major `[_, width]` buffer, as a new row-major buffer.
pub fn gather_rows(data: &[f64], width: usize, idx: &[usize]) -> Vec<f64> {
    let mut out = Vec::with_capacity(idx.len() * width);
    for &i in idx {
        out.extend_from_slice(&data[i * width..(i + 1) * width]);
    }
    out
}

/// The values of a `[n, 1]` tensor.
pub fn column(t: &Tensor<2>) -> Vec<f64> {
    crate::tensor::to_f64_vec(t)
}

/// Seconds elapsed since `start`.
pub fn secs(start: std::time::Instant) -> f64 {
    start.elapsed().as_secs_f64()
}
