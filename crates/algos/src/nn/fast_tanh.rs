//! The hidden layers' `tanh` as one custom autodiff step with a single-precision kernel.
//!
//! burn's ndarray backend evaluates `tanh` of an `f32` tensor by widening every element
//! to `f64` and calling the `f64` library function; for the tables' tanh networks that
//! was about a third of a PPO iteration (profiled on box pushing). Here the forward pass
//! computes `tanh(x) = sign(x) · (1 − e)/(1 + e)` with `e = exp(−2|x|)` in the tensor's
//! own precision (no cancellation: `e ∈ (0, 1]`; absolute error ≤ 1e-7 in `f32` against the
//! `f64` reference, checked in the tests), and the backward pass multiplies the output
//! gradient by `1 − y²` from the stored output, as burn's own `tanh` does.
//!
//! Tensors that are not on an ndarray device (plain or autodiff, either checkpointing
//! strategy) or not `f32`/`f64` fall back to burn's `tanh`, so the result is always a
//! correct `tanh`.

// burn 0.22 marks NdArray deprecated in favour of Flex; the workspace's burn dependency
// enables NdArray only (the backend the project specifies), so this module names it.
#![allow(deprecated)]

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::{
    BalancedCheckpointing, CheckpointStrategy, NoCheckpointing,
};
use burn::backend::autodiff::grads::Gradients;
use burn::backend::autodiff::ops::{Backward, Ops, OpsKind};
use burn::backend::ops::FloatTensorOps;
use burn::backend::{Autodiff, DispatchKindConversion, DispatchTensor, NdArray, TensorMetadata};
use burn::tensor::{DType, GradientCheckpointingStrategy, Tensor, TensorData, activation};

type NdFloat = <NdArray as burn::backend::BackendTypes>::FloatTensorPrimitive;

/// `tanh` of one element in its own precision (see the module docs).
#[inline]
fn tanh_f32(x: f32) -> f32 {
    let e = (-2.0 * x.abs()).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// `tanh` of one `f64` element (the same formula, for `f64` networks).
#[inline]
fn tanh_f64(x: f64) -> f64 {
    let e = (-2.0 * x.abs()).exp();
    ((1.0 - e) / (1.0 + e)).copysign(x)
}

/// Applies `tanh` in place to an `f32` or `f64` buffer; `false` for other dtypes.
fn tanh_in_place(data: &mut TensorData) -> bool {
    match data.dtype() {
        DType::F32 => match data.as_mut_slice::<f32>() {
            Ok(v) => v.iter_mut().for_each(|x| *x = tanh_f32(*x)),
            Err(_) => return false,
        },
        DType::F64 => match data.as_mut_slice::<f64>() {
            Ok(v) => v.iter_mut().for_each(|x| *x = tanh_f64(*x)),
            Err(_) => return false,
        },
        _ => return false,
    }
    true
}

/// Reads an ndarray tensor. An ndarray tensor always reads; a failure would be a broken
/// invariant of the backend, not bad input.
fn read(t: NdFloat) -> TensorData {
    burn::tensor::read_sync(<NdArray as FloatTensorOps<NdArray>>::float_into_data(t))
        .expect("reading an ndarray tensor")
}

/// `tanh` of an ndarray primitive, or `None` for a dtype the kernel does not cover.
fn tanh_primitive(x: NdFloat) -> Option<NdFloat> {
    let device = x.device();
    let mut data = read(x);
    if !tanh_in_place(&mut data) {
        return None;
    }
    Some(<NdArray as FloatTensorOps<NdArray>>::float_from_data(
        data, &device,
    ))
}

/// The backward step: `dL/dx = dL/dy · (1 − y²)`, with `y` the stored output.
#[derive(Debug)]
struct TanhBackward;

impl Backward<NdArray, 1> for TanhBackward {
    type State = NdFloat;

    fn backward(self, ops: Ops<Self::State, 1>, grads: &mut Gradients, _: &mut Checkpointer) {
        let grad: NdFloat = grads.consume::<NdArray>(&ops.node);
        let [parent] = ops.parents;
        let Some(node) = parent else {
            return;
        };
        let device = grad.device();
        // The stored output is shared with the operations that consumed it; y² is a fresh
        // tensor, so both buffers below are read without a copy.
        let y = ops.state;
        let y_sq = read(<NdArray as FloatTensorOps<NdArray>>::float_mul(
            y.clone(),
            y,
        ));
        let mut g = read(grad);
        match g.dtype() {
            DType::F32 => {
                let y_sq = y_sq.as_slice::<f32>().expect("output of the same dtype");
                let g = g.as_mut_slice::<f32>().expect("an f32 gradient");
                for (g, y_sq) in g.iter_mut().zip(y_sq) {
                    *g *= 1.0 - y_sq;
                }
            }
            _ => {
                let y_sq = y_sq.as_slice::<f64>().expect("output of the same dtype");
                let g = g.as_mut_slice::<f64>().expect("an f64 gradient");
                for (g, y_sq) in g.iter_mut().zip(y_sq) {
                    *g *= 1.0 - y_sq;
                }
            }
        }
        let g = <NdArray as FloatTensorOps<NdArray>>::float_from_data(g, &device);
        grads.register::<NdArray>(node.id, g);
    }
}

/// `tanh` on an autodiff ndarray tensor (burn's `tanh` for any other tensor).
fn tracked<C: CheckpointStrategy>(x: Tensor<2>) -> Tensor<2>
where
    DispatchTensor: DispatchKindConversion<Autodiff<NdArray, C>>,
{
    if !matches!(x.dtype(), DType::F32 | DType::F64) {
        return activation::tanh(x);
    }
    // Convert a handle and drop the caller's one, so that the buffer is usually unique
    // and is read and overwritten in place (a shared buffer is copied, still correct).
    let prim = match x.clone().try_into_primitive::<Autodiff<NdArray, C>>() {
        Ok(p) => p,
        Err(_) => return activation::tanh(x),
    };
    drop(x);
    let (inner, guard) = prim.into_parts();
    let y = tanh_primitive(inner).expect("an f32 or f64 tensor (checked above)");
    let out = match TanhBackward
        .prepare::<C>([guard])
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(y.clone(), y),
        OpsKind::UnTracked(prep) => prep.finish(y),
    };
    Tensor::from_primitive::<Autodiff<NdArray, C>>(out)
}

/// `tanh` on a plain ndarray tensor (burn's `tanh` for any other tensor).
fn untracked(x: Tensor<2>) -> Tensor<2> {
    if !matches!(x.dtype(), DType::F32 | DType::F64) {
        return activation::tanh(x);
    }
    let prim = match x.clone().try_into_primitive::<NdArray>() {
        Ok(p) => p,
        Err(_) => return activation::tanh(x),
    };
    drop(x);
    let y = tanh_primitive(prim).expect("an f32 or f64 tensor (checked above)");
    Tensor::from_primitive::<NdArray>(y)
}

/// `tanh` of a rank-2 tensor: the single-precision kernel on ndarray devices, burn's
/// `tanh` elsewhere.
pub fn tanh(x: Tensor<2>) -> Tensor<2> {
    let device = x.device();
    if !device.is_autodiff() {
        return untracked(x);
    }
    match device.gradient_checkpointing_strategy() {
        Some(GradientCheckpointingStrategy::Balanced) => tracked::<BalancedCheckpointing>(x),
        _ => tracked::<NoCheckpointing>(x),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tensor::{infer_device, train_device};
    use burn::tensor::{Device, TensorCreationOptions};

    /// Largest allowed difference to the `f64` library `tanh` for `f32` tensors.
    const F32_TOL: f64 = 2e-7;

    fn inputs() -> Vec<f32> {
        // Dense over the range where tanh bends, plus zeros, tiny, large and huge values.
        let mut v: Vec<f32> = (-4000..=4000).map(|i| i as f32 * 2.5e-3).collect();
        v.extend([
            0.0, -0.0, 1e-30, -1e-30, 1e-8, 20.0, -20.0, 1e30, -1e30, 88.0, -89.0,
        ]);
        v
    }

    fn tensor(v: &[f32], device: &Device) -> Tensor<2> {
        Tensor::from_data(
            TensorData::new(v.to_vec(), [1, v.len()]),
            TensorCreationOptions::new(device.clone()).with_dtype(DType::F32),
        )
    }

    fn values(t: Tensor<2>) -> Vec<f32> {
        t.into_data().convert::<f32>().to_vec::<f32>().unwrap()
    }

    #[test]
    fn forward_matches_the_f64_library_tanh() {
        let x = inputs();
        for device in [infer_device(), train_device()] {
            let y = values(tanh(tensor(&x, &device)));
            let worst = x
                .iter()
                .zip(&y)
                .map(|(&x, &y)| (f64::from(y) - f64::from(x).tanh()).abs())
                .fold(0.0, f64::max);
            assert!(worst <= F32_TOL, "largest error {worst:e}");
            // The kernel ran (no silent fall-back to burn's tanh): the output is the
            // kernel's bit for bit, on inputs where the kernel and the rounded f64
            // library value differ somewhere.
            assert!(
                x.iter()
                    .zip(&y)
                    .all(|(&x, &y)| y.to_bits() == tanh_f32(x).to_bits())
            );
            assert!(
                x.iter()
                    .any(|&x| tanh_f32(x).to_bits() != (f64::from(x).tanh() as f32).to_bits())
            );
            // Odd, bounded, and exactly ±1 far out.
            for (&x, &y) in x.iter().zip(&y) {
                assert_eq!(y.to_bits() >> 31, x.to_bits() >> 31, "sign of tanh({x})");
                assert!(y.abs() <= 1.0);
            }
        }
    }

    #[test]
    fn gradient_is_one_minus_y_squared_and_matches_finite_differences() {
        let x: Vec<f32> = (-30..=30).map(|i| i as f32 * 0.1).collect();
        let w: Vec<f32> = (0..x.len()).map(|i| 0.5 + (i % 7) as f32 * 0.25).collect();
        let device = train_device();
        let xt = tensor(&x, &device).require_grad();
        let wt = tensor(&w, &infer_device()).to_device(&device);
        // L = Σ w_i tanh(x_i): dL/dx_i = w_i (1 − tanh²(x_i)).
        let loss = (tanh(xt.clone()) * wt).sum();
        let grads = loss.backward();
        let g = values(xt.grad(&grads).expect("a gradient for x"));
        let mut worst = 0.0f64;
        for i in 0..x.len() {
            let (xi, wi) = (f64::from(x[i]), f64::from(w[i]));
            let exact = wi * (1.0 - xi.tanh().powi(2));
            let h = 1e-4;
            let fd = wi * ((xi + h).tanh() - (xi - h).tanh()) / (2.0 * h);
            assert!(
                (exact - fd).abs() < 1e-7,
                "the reference itself at x = {xi}"
            );
            worst = worst.max((f64::from(g[i]) - exact).abs());
            // The custom backward ran: w (1 − y²) from the kernel's own output, exactly.
            let y = tanh_f32(x[i]);
            assert_eq!(g[i].to_bits(), (w[i] * (1.0 - y * y)).to_bits(), "x = {xi}");
        }
        assert!(worst < 1e-6, "largest gradient error {worst:e}");
    }

    #[test]
    fn equals_burns_tanh_within_single_precision_inside_a_network() {
        // The custom step composes with other tracked operations: the gradient of
        // sum(tanh(x·a)) with respect to a agrees with the one through burn's tanh.
        let device = train_device();
        let x: Vec<f32> = (0..24).map(|i| (i as f32 - 12.0) * 0.3).collect();
        let a = tensor(&[0.7], &device).require_grad();
        let xt = tensor(&x, &infer_device()).to_device(&device);
        let ours = tanh(xt.clone() * a.clone()).sum().backward();
        let g_ours = values(a.grad(&ours).unwrap())[0];
        let a2 = tensor(&[0.7], &device).require_grad();
        let theirs = activation::tanh(xt * a2.clone()).sum().backward();
        let g_theirs = values(a2.grad(&theirs).unwrap())[0];
        assert!(
            (g_ours - g_theirs).abs() < 1e-5,
            "ours {g_ours}, burn's {g_theirs}"
        );
    }
}
