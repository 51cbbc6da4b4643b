//! The burn backend and small conversions between burn tensors and `f64` buffers.
//!
//! Networks run on burn's ndarray CPU backend; training tensors carry autodiff. The
//! element type of every network tensor is [`Real`] (f32): the projections and all
//! statistics that matter for the bounds run in f64 on the host.

use burn::tensor::{DType, Device, Tensor, TensorData};

/// Element type of the network tensors.
pub type Real = f32;

/// The burn data type matching [`Real`].
pub const REAL_DTYPE: DType = DType::F32;

/// The CPU device without autodiff, for sampling, evaluation and statistics.
///
/// burn 0.22 marks its ndarray backend as deprecated in favour of `flex`; the
/// workspace builds burn with `ndarray` only, as the specification asks.
#[allow(deprecated)]
pub fn infer_device() -> Device {
    Device::ndarray()
}

/// The CPU device with autodiff, for the updates.
pub fn train_device() -> Device {
    infer_device().autodiff()
}

/// A `[rows, cols]` tensor of [`Real`] from row-major `f64` data.
pub fn tensor2(data: &[f64], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    debug_assert_eq!(data.len(), rows * cols);
    let v: Vec<Real> = data.iter().map(|&x| x as Real).collect();
    Tensor::from_data(TensorData::new(v, [rows, cols]), (device, REAL_DTYPE))
}

/// A `[rows, cols]` tensor of [`Real`] from row-major [`Real`] data.
pub fn tensor2_real(data: Vec<Real>, rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    debug_assert_eq!(data.len(), rows * cols);
    Tensor::from_data(TensorData::new(data, [rows, cols]), (device, REAL_DTYPE))
}

/// The tensor's values in row-major order, as [`Real`].
pub fn to_real_vec<const D: usize>(t: &Tensor<D>) -> Vec<Real> {
    t.to_data()
        .convert::<Real>()
        .try_to_vec::<Real>()
        .expect("a float tensor converts to its own element type")
}

/// The tensor's values in row-major order, widened to f64.
pub fn to_f64_vec<const D: usize>(t: &Tensor<D>) -> Vec<f64> {
    to_real_vec(t).into_iter().map(f64::from).collect()
}

/// The value of a one-element tensor, widened to f64.
pub fn scalar(t: &Tensor<1>) -> f64 {
    to_f64_vec(t)[0]
}

/// A fresh trainable leaf on the autodiff device holding `t`'s values.
pub fn leaf<const D: usize>(t: Tensor<D>) -> Tensor<D> {
    t.inner().autodiff().require_grad()
}
