//! Adam, written out so that its state is part of this crate's checkpoint format.
//!
//! Update (Kingma & Ba; PyTorch's formulation, no weight decay, no gradient clipping):
//! `m ← β₁ m + (1 − β₁) g`, `v ← β₂ v + (1 − β₂) g²`,
//! `θ ← θ − lr · (m / (1 − β₁ᵗ)) / (√(v / (1 − β₂ᵗ)) + ε)`.
//! A parameter without a gradient in a step is left untouched, moments and step count
//! included (as PyTorch skips parameters whose `.grad` is `None`); `t` counts the
//! updates of that parameter.

use burn::tensor::{Gradients, Tensor};

use crate::nn::Parameters;
use crate::tensor::leaf;

/// Adam's first-moment decay.
pub const ADAM_BETA1: f64 = 0.9;
/// Adam's second-moment decay.
pub const ADAM_BETA2: f64 = 0.999;

/// The state of one parameter tensor.
#[derive(Clone, Debug)]
pub struct Moments {
    /// Updates of this parameter so far (the `t` of the bias corrections).
    pub t: u64,
    /// First moment (no autodiff).
    pub m: Tensor<2>,
    /// Second moment (no autodiff).
    pub v: Tensor<2>,
}

/// Adam over every tensor of one [`Parameters`] model.
#[derive(Clone, Debug)]
pub struct Adam {
    eps: f64,
    /// Moments per parameter, in the model's visiting order; `None` until its first
    /// gradient arrives.
    pub moments: Vec<Option<Moments>>,
}

impl Adam {
    /// A fresh optimiser for `model` with denominator offset `eps`.
    pub fn new(model: &impl Parameters, eps: f64) -> Self {
        let mut n = 0;
        model.visit(&mut |_, _| n += 1);
        Self {
            eps,
            moments: vec![None; n],
        }
    }

    /// The denominator offset ε.
    pub fn eps(&self) -> f64 {
        self.eps
    }

    /// One update of every parameter of `model` with learning rate `lr`, using the
    /// gradients of a loss that was computed from `model`'s current tensors.
    pub fn step(&mut self, model: &mut impl Parameters, grads: &Gradients, lr: f64) {
        let mut per_param = Vec::new();
        model.visit(&mut |_, p| per_param.push(p.grad(grads)));
        self.step_with(model, per_param, lr);
    }

    /// [`Self::step`] with the gradients given per parameter, in the model's visiting
    /// order (`None`: no gradient, the parameter is left untouched), e.g. the summed
    /// shard gradients of [`crate::shard::sharded_gradients`].
    pub fn step_with(
        &mut self,
        model: &mut impl Parameters,
        grads: Vec<Option<Tensor<2>>>,
        lr: f64,
    ) {
        assert_eq!(
            grads.len(),
            self.moments.len(),
            "one gradient entry per parameter"
        );
        let eps = self.eps;
        let mut i = 0;
        let moments = &mut self.moments;
        let mut grads = grads.into_iter();
        model.visit_mut(&mut |_, p| {
            let slot = &mut moments[i];
            i += 1;
            let Some(g) = grads.next().flatten() else {
                return;
            };
            let (t, m, v) = match slot.take() {
                Some(Moments { t, m, v }) => (
                    t + 1,
                    m.mul_scalar(ADAM_BETA1) + g.clone().mul_scalar(1.0 - ADAM_BETA1),
                    v.mul_scalar(ADAM_BETA2) + g.square().mul_scalar(1.0 - ADAM_BETA2),
                ),
                None => (
                    1,
                    g.clone().mul_scalar(1.0 - ADAM_BETA1),
                    g.square().mul_scalar(1.0 - ADAM_BETA2),
                ),
            };
            let bc1 = 1.0 - ADAM_BETA1.powi(t as i32);
            let bc2 = 1.0 - ADAM_BETA2.powi(t as i32);
            let denom = v.clone().div_scalar(bc2).sqrt().add_scalar(eps);
            let delta = m.clone().div_scalar(bc1).div(denom).mul_scalar(lr);
            *p = leaf(p.clone().inner() - delta);
            *slot = Some(Moments { t, m, v });
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{tensor2, to_f64_vec, train_device};

    struct One(Tensor<2>);
    impl Parameters for One {
        fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>)) {
            f("x", &self.0)
        }
        fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
            f("x", &mut self.0)
        }
    }

    /// Adam on `L = Σ cᵢ xᵢ` (constant gradient c) moves every coordinate by exactly
    /// `lr · c / (|c| + ε)` per step: m̂ = c and v̂ = c² whatever t is.
    #[test]
    fn constant_gradient_steps_have_the_closed_form_size() {
        const TOL: f64 = 1e-6;
        let dev = train_device();
        let c = [0.5, -2.0, 1e-3];
        let (lr, eps) = (0.01, 1e-5);
        let mut model = One(leaf(tensor2(&[0.0, 0.0, 0.0], 1, 3, &dev)));
        let mut adam = Adam::new(&model, eps);
        let coef = tensor2(&c, 1, 3, &dev.clone().inner());
        for step in 1..=3 {
            let loss = (model.0.clone() * coef.clone()).sum();
            let grads = loss.backward();
            adam.step(&mut model, &grads, lr);
            let x = to_f64_vec(&model.0);
            for k in 0..3 {
                let expect = -(step as f64) * lr * c[k] / (c[k].abs() + eps);
                assert!(
                    (x[k] - expect).abs() < TOL,
                    "step {step}, coordinate {k}: {} vs {expect}",
                    x[k]
                );
            }
        }
    }
}
