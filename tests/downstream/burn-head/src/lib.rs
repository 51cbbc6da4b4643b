//! A model written outside the project: a user's own burn module whose Gaussian head goes
//! through `trpl-core`'s KL projection layer.
//!
//! [`GaussianHead`] maps an observation `x` (`[n, obs]`) to a diagonal Gaussian: the mean
//! `x W_μ + b_μ` and the state-dependent standard deviation `exp(x W_σ + b_σ)`. Before the
//! distribution is used it is projected onto the KL trust region around an "old"
//! distribution (the same model's prediction before the update) with
//! `trpl_core::burn_ops::project_diag`, so the gradient of any loss of the projected
//! distribution flows back into the module's parameters through the layer's analytic
//! backward pass. [`Batch::loss`] is such a loss: the negative log-likelihood of target
//! actions under the projected Gaussian plus `α_TR` times the trust-region regression loss.
//!
//! Everything runs on `Autodiff<NdArray>` in `f64` (the parameters are created as `f64`
//! tensors, whatever the device's default float type is).

// burn 0.22 marks the NdArray backend deprecated in favour of Flex; the project runs on
// NdArray, so this crate names it.
#![allow(deprecated)]

use burn::module::{Module, Param};
use burn::tensor::{DType, Device, Gradients, Tensor, TensorCreationOptions, TensorData};
use trpl_core::{
    DivergenceParts, ProjectionConfig, ProjectionStats, TrplError, burn_ops, kl_parts_diag,
};

/// An `f64` tensor of shape `shape` on `device`.
pub fn tensor<const D: usize>(values: &[f64], shape: [usize; D], device: &Device) -> Tensor<D> {
    Tensor::from_data(
        TensorData::new(values.to_vec(), shape),
        TensorCreationOptions::new(device.clone()).with_dtype(DType::F64),
    )
}

/// The values of a tensor, widened to `f64`.
pub fn values<const D: usize>(t: &Tensor<D>) -> Vec<f64> {
    t.clone()
        .into_data()
        .convert::<f64>()
        .to_vec::<f64>()
        .expect("an f64 buffer after conversion")
}

/// A linear map to the mean and the log standard deviation of a diagonal Gaussian.
#[derive(Module, Debug)]
pub struct GaussianHead {
    /// `W_μ`, `[obs, act]`.
    mean_weight: Param<Tensor<2>>,
    /// `b_μ`, `[act]`.
    mean_bias: Param<Tensor<1>>,
    /// `W_σ`, `[obs, act]`.
    log_std_weight: Param<Tensor<2>>,
    /// `b_σ`, `[act]`.
    log_std_bias: Param<Tensor<1>>,
}

impl GaussianHead {
    /// Number of parameters of a head with `obs` inputs and `act` action dimensions.
    pub fn num_params(obs: usize, act: usize) -> usize {
        2 * (obs * act + act)
    }

    /// A head from its flat parameters `[W_μ, b_μ, W_σ, b_σ]` (row-major), on `device`.
    ///
    /// # Panics
    /// `params.len() != num_params(obs, act)`.
    pub fn from_params(obs: usize, act: usize, params: &[f64], device: &Device) -> Self {
        assert_eq!(params.len(), Self::num_params(obs, act), "parameter count");
        let (w, rest) = params.split_at(obs * act);
        let (b, rest) = rest.split_at(act);
        let (v, c) = rest.split_at(obs * act);
        Self {
            mean_weight: Param::from_tensor(tensor(w, [obs, act], device)),
            mean_bias: Param::from_tensor(tensor(b, [act], device)),
            log_std_weight: Param::from_tensor(tensor(v, [obs, act], device)),
            log_std_bias: Param::from_tensor(tensor(c, [act], device)),
        }
    }

    /// The flat parameters, in the order of [`GaussianHead::from_params`].
    pub fn params(&self) -> Vec<f64> {
        let mut p = values(&self.mean_weight.val());
        p.extend(values(&self.mean_bias.val()));
        p.extend(values(&self.log_std_weight.val()));
        p.extend(values(&self.log_std_bias.val()));
        p
    }

    /// The gradient of a loss w.r.t. the flat parameters, from its `backward()`.
    ///
    /// # Panics
    /// A parameter without a gradient (the loss does not depend on it).
    pub fn param_grads(&self, grads: &Gradients) -> Vec<f64> {
        let g = |t: Tensor<2>| values(&t.grad(grads).expect("a parameter gradient"));
        let g1 = |t: Tensor<1>| values(&t.grad(grads).expect("a parameter gradient"));
        let mut p = g(self.mean_weight.val());
        p.extend(g1(self.mean_bias.val()));
        p.extend(g(self.log_std_weight.val()));
        p.extend(g1(self.log_std_bias.val()));
        p
    }

    /// Mean `[n, act]` and standard deviation `[n, act]` for the observations `x`.
    pub fn forward(&self, x: Tensor<2>) -> (Tensor<2>, Tensor<2>) {
        let mean = x.clone().matmul(self.mean_weight.val()) + self.mean_bias.val().unsqueeze();
        let log_std = x.matmul(self.log_std_weight.val()) + self.log_std_bias.val().unsqueeze();
        (mean, log_std.exp())
    }
}

/// One batch of training data with the reference ("old") distribution it is projected to.
#[derive(Debug, Clone)]
pub struct Batch {
    /// Observations `[n, obs]`.
    pub obs: Tensor<2>,
    /// Target actions `[n, act]` (a constant).
    pub actions: Tensor<2>,
    /// Reference mean `[n, act]` (a constant).
    pub old_mean: Tensor<2>,
    /// Reference standard deviation `[n, act]` (a constant).
    pub old_std: Tensor<2>,
}

/// The terms of [`Batch::loss`] and what the projection did.
#[derive(Debug, Clone)]
pub struct LossParts {
    /// `−mean_s ln π̃(a_s | s)` of the projected Gaussian, `[1]`.
    pub nll: Tensor<1>,
    /// The trust-region regression loss `mean_s KL(π ‖ stopgrad π̃)`, `[1]`.
    pub trust_region: Tensor<1>,
    /// Projected mean `[n, act]`.
    pub proj_mean: Tensor<2>,
    /// Projected standard deviation `[n, act]`.
    pub proj_std: Tensor<2>,
    /// States whose mean or covariance was projected.
    pub stats: ProjectionStats,
}

impl Batch {
    /// The head's Gaussian for this batch, projected onto the trust region around the
    /// reference, and its losses.
    ///
    /// # Errors
    /// The projection refuses the input (e.g. an invalid bound or mismatched shapes).
    pub fn loss_parts(
        &self,
        head: &GaussianHead,
        cfg: &ProjectionConfig,
    ) -> Result<LossParts, TrplError> {
        let (mean, std) = head.forward(self.obs.clone());
        let (proj_mean, proj_std, stats) = burn_ops::project_diag_with_stats(
            cfg,
            mean.clone(),
            std.clone(),
            self.old_mean.clone(),
            self.old_std.clone(),
        )?;
        let n = mean.dims()[0];
        // `mul_scalar(1/n)` rather than `mean()`: burn 0.22's `div_scalar` backward rounds
        // the reciprocal to f32, which an f64 gradient check would see.
        let nll =
            burn_ops::log_density_diag(self.actions.clone(), proj_mean.clone(), proj_std.clone())
                .sum()
                .mul_scalar(-1.0 / n as f64);
        let trust_region = burn_ops::trust_region_loss_diag(
            cfg,
            mean,
            std,
            proj_mean.clone(),
            proj_std.clone(),
            true,
        );
        Ok(LossParts {
            nll,
            trust_region,
            proj_mean,
            proj_std,
            stats,
        })
    }

    /// The training loss `nll + α_TR · trust_region` of [`Batch::loss_parts`].
    ///
    /// # Errors
    /// As [`Batch::loss_parts`].
    pub fn loss(
        &self,
        head: &GaussianHead,
        cfg: &ProjectionConfig,
        alpha_tr: f64,
    ) -> Result<Tensor<1>, TrplError> {
        let p = self.loss_parts(head, cfg)?;
        Ok(p.nll + p.trust_region.mul_scalar(alpha_tr))
    }

    /// KL mean and covariance parts of the projected distribution from the reference, per
    /// state.
    ///
    /// # Errors
    /// As [`Batch::loss_parts`].
    pub fn projected_kl(
        &self,
        head: &GaussianHead,
        cfg: &ProjectionConfig,
    ) -> Result<DivergenceParts, TrplError> {
        let p = self.loss_parts(head, cfg)?;
        let d = p.proj_mean.dims()[1];
        kl_parts_diag(
            d,
            &values(&p.proj_mean),
            &values(&p.proj_std),
            &values(&self.old_mean),
            &values(&self.old_std),
        )
    }
}
