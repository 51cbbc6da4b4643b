//! The projections as differentiable burn operations (feature `burn`, on by default).
//!
//! burn 0.22 tensors carry their backend in their [`Device`]: create them on
//! `Device::ndarray().autodiff()` for training (`Autodiff<NdArray>`) or on
//! `Device::ndarray()` for inference. Both `f32` and `f64` tensors are accepted; the
//! projection itself always computes in `f64` (values are widened on the way in and
//! rounded to the input's dtype on the way out).
//!
//! [`project_diag`] and [`project_full`] register one custom autodiff step per output
//! (burn's `Backward` trait); its backward pass reads the output gradient and calls the
//! analytic gradient of [`DiagProjection`] / [`FullProjection`] — no autodiff through the
//! solver. The reference tensors (`old_*`) are constants: no gradient flows into them.
//! [`trust_region_loss_diag`] is written with ordinary burn operations;
//! [`trust_region_loss_full`] and [`log_density_full`] are custom steps with analytic
//! gradients (they need triangular solves and matrix square roots, which burn lacks).
//!
//! Supported backends: `NdArray` and `Autodiff<NdArray>` (with either gradient
//! checkpointing strategy). Tensors on other backends get
//! [`TrplError::UnsupportedTensor`].

// burn 0.22 marks NdArray deprecated in favour of Flex; the workspace's burn dependency
// enables NdArray only (the backend the project specifies), so this module names it.
#![allow(deprecated)]

use std::sync::Arc;

use burn::backend::autodiff::checkpoint::base::Checkpointer;
use burn::backend::autodiff::checkpoint::strategy::{
    BalancedCheckpointing, CheckpointStrategy, NoCheckpointing,
};
use burn::backend::autodiff::grads::Gradients as AdGradients;
use burn::backend::autodiff::ops::{Backward, NodeGuard, Ops, OpsKind};
use burn::backend::ops::FloatTensorOps;
use burn::backend::{Autodiff, DispatchKindConversion, DispatchTensor, NdArray, TensorMetadata};
use burn::tensor::{
    DType, Device, GradientCheckpointingStrategy, Tensor, TensorCreationOptions, TensorData,
};

use crate::full::CovGrad;
use crate::loss::{DivergenceParts, divergence_parts_diag, divergence_parts_full};
use crate::{
    DiagProjection, FullProjection, ProjectionConfig, ProjectionKind, ProjectionStats, TrplError,
};

type NdDevice = <NdArray as burn::backend::BackendTypes>::Device;
type NdFloat = <NdArray as burn::backend::BackendTypes>::FloatTensorPrimitive;
type AdPrimitive = <Autodiff<NdArray> as burn::backend::BackendTypes>::FloatTensorPrimitive;

/// A tensor of rank 2 or 3 read into `f64`.
struct HostData {
    values: Vec<f64>,
    shape: Vec<usize>,
    dtype: DType,
}

fn read<const D: usize>(field: &'static str, t: &Tensor<D>) -> Result<HostData, TrplError> {
    let dtype = t.dtype();
    if !dtype.is_float() {
        return Err(TrplError::UnsupportedTensor {
            field,
            reason: format!("dtype {dtype:?} is not a float type"),
        });
    }
    let shape = t.dims().to_vec();
    let data = t
        .clone()
        .try_into_data()
        .map_err(|e| TrplError::UnsupportedTensor {
            field,
            reason: format!("cannot read the tensor: {e:?}"),
        })?;
    let values =
        data.convert::<f64>()
            .try_into_vec::<f64>()
            .map_err(|e| TrplError::UnsupportedTensor {
                field,
                reason: format!("cannot convert to f64: {e:?}"),
            })?;
    Ok(HostData {
        values,
        shape,
        dtype,
    })
}

fn shape_str(s: &[usize]) -> String {
    format!("{s:?}")
}

/// Input-gradient function of a host step: output gradient → one gradient per input.
type Vjp<const N: usize> = Arc<dyn Fn(&[f64]) -> [Vec<f64>; N] + Send + Sync>;

/// State of a host step: everything needed to turn the analytic input gradients into
/// backend tensors.
#[derive(Clone)]
struct HostState<const N: usize> {
    vjp: Vjp<N>,
    shapes: [Vec<usize>; N],
    dtypes: [DType; N],
    device: NdDevice,
}

impl<const N: usize> core::fmt::Debug for HostState<N> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("HostState")
            .field("shapes", &self.shapes)
            .field("dtypes", &self.dtypes)
            .finish_non_exhaustive()
    }
}

/// The custom autodiff step: its backward hands the output gradient to the host closure.
#[derive(Debug)]
struct HostBackward<const N: usize>;

impl<const N: usize> Backward<NdArray, N> for HostBackward<N> {
    type State = HostState<N>;

    fn backward(
        self,
        ops: Ops<Self::State, N>,
        grads: &mut AdGradients,
        _checkpointer: &mut Checkpointer,
    ) {
        let grad: NdFloat = grads.consume::<NdArray>(&ops.node);
        // Reading an ndarray tensor cannot fail; a failure would be a broken invariant of
        // the backend, not bad user input.
        let data =
            burn::tensor::read_sync(<NdArray as FloatTensorOps<NdArray>>::float_into_data(grad))
                .expect("reading an ndarray gradient");
        let g = data
            .convert::<f64>()
            .try_into_vec::<f64>()
            .expect("an f64 buffer after conversion");
        let state = ops.state;
        let input_grads = (state.vjp)(&g);
        for (k, (parent, values)) in ops.parents.iter().zip(input_grads).enumerate() {
            if let Some(node) = parent {
                let data =
                    TensorData::new(values, state.shapes[k].clone()).convert_dtype(state.dtypes[k]);
                let t = <NdArray as FloatTensorOps<NdArray>>::float_from_data(data, &state.device);
                grads.register::<NdArray>(node.id, t);
            }
        }
    }
}

/// An input of a host step (the projections mix rank-2 and rank-3 tensors).
enum Input {
    R2(Tensor<2>),
    R3(Tensor<3>),
}

impl Input {
    fn device(&self) -> Device {
        match self {
            Input::R2(t) => t.device(),
            Input::R3(t) => t.device(),
        }
    }
    fn dtype(&self) -> DType {
        match self {
            Input::R2(t) => t.dtype(),
            Input::R3(t) => t.dtype(),
        }
    }
    fn dims(&self) -> Vec<usize> {
        match self {
            Input::R2(t) => t.dims().to_vec(),
            Input::R3(t) => t.dims().to_vec(),
        }
    }
    fn into_autodiff<C: CheckpointStrategy>(
        self,
        field: &'static str,
    ) -> Result<AdPrimitive, TrplError>
    where
        DispatchTensor: DispatchKindConversion<Autodiff<NdArray, C>>,
    {
        let r = match self {
            Input::R2(t) => t.try_into_primitive::<Autodiff<NdArray, C>>(),
            Input::R3(t) => t.try_into_primitive::<Autodiff<NdArray, C>>(),
        };
        r.map_err(|e| TrplError::UnsupportedTensor {
            field,
            reason: format!("not an Autodiff<NdArray> tensor: {e:?}"),
        })
    }
}

/// Builds the output tensor `values` (shape `shape`, dtype `dtype`) of a host step with
/// the given differentiable inputs. On an autodiff device the output is tracked and its
/// backward calls `vjp`; otherwise it is a plain tensor.
fn host_step<const N: usize, const D: usize>(
    fields: [&'static str; N],
    inputs: [Input; N],
    values: Vec<f64>,
    shape: [usize; D],
    dtype: DType,
    vjp: Vjp<N>,
) -> Result<Tensor<D>, TrplError> {
    let device = inputs[0].device();
    let data = TensorData::new(values, shape.to_vec()).convert_dtype(dtype);
    if !device.is_autodiff() {
        return Ok(Tensor::from_data(
            data,
            TensorCreationOptions::new(device).with_dtype(dtype),
        ));
    }
    match device.gradient_checkpointing_strategy() {
        Some(GradientCheckpointingStrategy::Balanced) => {
            tracked_step::<BalancedCheckpointing, N, D>(fields, inputs, data, vjp)
        }
        _ => tracked_step::<NoCheckpointing, N, D>(fields, inputs, data, vjp),
    }
}

fn tracked_step<C: CheckpointStrategy, const N: usize, const D: usize>(
    fields: [&'static str; N],
    inputs: [Input; N],
    data: TensorData,
    vjp: Vjp<N>,
) -> Result<Tensor<D>, TrplError>
where
    DispatchTensor: DispatchKindConversion<Autodiff<NdArray, C>>,
{
    let ad_device = inputs[0].device();
    let shapes: [Vec<usize>; N] = std::array::from_fn(|k| inputs[k].dims());
    let dtypes: [DType; N] = std::array::from_fn(|k| inputs[k].dtype());
    let mut guards: Vec<NodeGuard> = Vec::with_capacity(N);
    let mut nd_device = None;
    for (k, input) in inputs.into_iter().enumerate() {
        // An input on a plain device is a constant: give it an untracked autodiff leaf.
        let input = if input.device().is_autodiff() {
            input
        } else {
            match input {
                Input::R2(t) => Input::R2(t.to_device(&ad_device)),
                Input::R3(t) => Input::R3(t.to_device(&ad_device)),
            }
        };
        let prim = input.into_autodiff::<C>(fields[k])?;
        nd_device.get_or_insert_with(|| prim.primitive().device());
        let (_inner, guard) = prim.into_parts();
        guards.push(guard);
    }
    let nd_device = nd_device.expect("at least one input");
    let guards: [NodeGuard; N] = guards.try_into().expect("one guard per input");
    let out: NdFloat = <NdArray as FloatTensorOps<NdArray>>::float_from_data(data, &nd_device);
    let state = HostState {
        vjp,
        shapes,
        dtypes,
        device: nd_device,
    };
    let out: AdPrimitive = match HostBackward::<N>
        .prepare::<C>(guards)
        .compute_bound()
        .stateful()
    {
        OpsKind::Tracked(prep) => prep.finish(state, out),
        OpsKind::UnTracked(prep) => prep.finish(out),
    };
    Ok(Tensor::from_primitive::<Autodiff<NdArray, C>>(out))
}

fn check_rank2(
    field: &'static str,
    got: &[usize],
    n: usize,
    d: usize,
    allow_one: bool,
) -> Result<(), TrplError> {
    let ok = got.len() == 2 && got[1] == d && (got[0] == n || (allow_one && got[0] == 1));
    if ok {
        Ok(())
    } else {
        Err(TrplError::ShapeMismatch {
            field,
            expected: if allow_one {
                format!("[{n} or 1, {d}]")
            } else {
                format!("[{n}, {d}]")
            },
            got: shape_str(got),
        })
    }
}

fn check_rank3(field: &'static str, got: &[usize], n: usize, d: usize) -> Result<(), TrplError> {
    if got.len() == 3 && got[1] == d && got[2] == d && (got[0] == n || got[0] == 1) {
        Ok(())
    } else {
        Err(TrplError::ShapeMismatch {
            field,
            expected: format!("[{n} or 1, {d}, {d}]"),
            got: shape_str(got),
        })
    }
}

/// Projects a batch of diagonal Gaussians.
///
/// `mean`, `old_mean`: `[n, d]`; `std`, `old_std`: `[n, d]` or `[1, d]` — when both are
/// `[1, d]` the covariance is shared and projected once (result `[1, d]`). Returns the
/// projected mean `[n, d]` and std (`[n, d]` or `[1, d]`), both differentiable w.r.t.
/// `mean` and `std` through the analytic backward pass.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive stds, invalid bounds, tensors on an
/// unsupported backend.
pub fn project_diag(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    std: Tensor<2>,
    old_mean: Tensor<2>,
    old_std: Tensor<2>,
) -> Result<(Tensor<2>, Tensor<2>), TrplError> {
    project_diag_with_stats(cfg, mean, std, old_mean, old_std).map(|(m, s, _)| (m, s))
}

/// [`project_diag`], also returning how many states were projected.
///
/// # Errors
/// As [`project_diag`].
pub fn project_diag_with_stats(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    std: Tensor<2>,
    old_mean: Tensor<2>,
    old_std: Tensor<2>,
) -> Result<(Tensor<2>, Tensor<2>, ProjectionStats), TrplError> {
    let m = read("mean", &mean)?;
    if m.shape.len() != 2 {
        return Err(TrplError::ShapeMismatch {
            field: "mean",
            expected: "[n, d]".into(),
            got: shape_str(&m.shape),
        });
    }
    let (n, d) = (m.shape[0], m.shape[1]);
    let s = read("std", &std)?;
    let om = read("old_mean", &old_mean)?;
    let os = read("old_std", &old_std)?;
    check_rank2("std", &s.shape, n, d, true)?;
    check_rank2("old_mean", &om.shape, n, d, false)?;
    check_rank2("old_std", &os.shape, n, d, true)?;
    let proj = Arc::new(DiagProjection::new(
        cfg, d, &m.values, &s.values, &om.values, &os.values,
    )?);
    let stats = proj.stats();
    let p = proj.clone();
    let mean_out = host_step(
        ["mean"],
        [Input::R2(mean)],
        proj.proj_mean().to_vec(),
        [n, d],
        m.dtype,
        Arc::new(move |g: &[f64]| {
            [p.backward_mean(g)
                .expect("gradient shape matches the output")]
        }),
    )?;
    let p = proj.clone();
    let std_out = host_step(
        ["std"],
        [Input::R2(std)],
        proj.proj_std().to_vec(),
        [proj.cov_rows(), d],
        s.dtype,
        Arc::new(move |g: &[f64]| {
            [p.backward_std(g)
                .expect("gradient shape matches the output")]
        }),
    )?;
    Ok((mean_out, std_out, stats))
}

/// Projects a batch of Gaussians with full covariances given by lower-triangular Cholesky
/// factors.
///
/// `mean`, `old_mean`: `[n, d]`; `chol`, `old_chol`: `[n, d, d]` or `[1, d, d]` (both
/// `[1, d, d]`: a shared covariance, projected once). Returns the projected mean and
/// factor, differentiable w.r.t. `mean` and `chol` (the gradient w.r.t. `chol` lives on
/// its lower triangle).
///
/// # Errors
/// As [`project_diag`], plus factors that are not lower triangular or have a
/// non-positive diagonal.
pub fn project_full(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    chol: Tensor<3>,
    old_mean: Tensor<2>,
    old_chol: Tensor<3>,
) -> Result<(Tensor<2>, Tensor<3>), TrplError> {
    project_full_with_stats(cfg, mean, chol, old_mean, old_chol).map(|(m, c, _)| (m, c))
}

/// [`project_full`], also returning how many states were projected.
///
/// # Errors
/// As [`project_full`].
pub fn project_full_with_stats(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    chol: Tensor<3>,
    old_mean: Tensor<2>,
    old_chol: Tensor<3>,
) -> Result<(Tensor<2>, Tensor<3>, ProjectionStats), TrplError> {
    let m = read("mean", &mean)?;
    let (n, d) = (m.shape[0], m.shape[1]);
    let c = read("chol", &chol)?;
    let om = read("old_mean", &old_mean)?;
    let oc = read("old_chol", &old_chol)?;
    check_rank3("chol", &c.shape, n, d)?;
    check_rank2("old_mean", &om.shape, n, d, false)?;
    check_rank3("old_chol", &oc.shape, n, d)?;
    let proj = Arc::new(FullProjection::new(
        cfg, d, &m.values, &c.values, &om.values, &oc.values,
    )?);
    let stats = proj.stats();
    let p = proj.clone();
    let mean_out = host_step(
        ["mean"],
        [Input::R2(mean)],
        proj.proj_mean().to_vec(),
        [n, d],
        m.dtype,
        Arc::new(move |g: &[f64]| {
            [p.backward_mean(g)
                .expect("gradient shape matches the output")]
        }),
    )?;
    let p = proj.clone();
    let chol_out = host_step(
        ["chol"],
        [Input::R3(chol)],
        proj.proj_chol().to_vec(),
        [proj.cov_rows(), d, d],
        c.dtype,
        Arc::new(move |g: &[f64]| {
            [p.backward_cov(CovGrad::Chol(g))
                .expect("gradient shape matches the output")]
        }),
    )?;
    Ok((mean_out, chol_out, stats))
}

/// The trust-region regression loss of the crate docs for diagonal Gaussians, averaged
/// over states, without the weight α_TR: `mean_s D(π(·|s) ‖ stopgrad(π̃(·|s)))`.
///
/// `mean`, `proj_mean`: `[n, d]`; `std`, `proj_std`: `[n, d]` or `[1, d]`. The targets are
/// detached here (whatever the caller passes). With `cov_state_dependent = false` only the
/// mean part enters. Built from ordinary burn operations, so it is differentiable on any
/// autodiff device. Returns a `[1]` tensor.
pub fn trust_region_loss_diag(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    std: Tensor<2>,
    proj_mean: Tensor<2>,
    proj_std: Tensor<2>,
    cov_state_dependent: bool,
) -> Tensor<1> {
    let proj_mean = proj_mean.detach();
    let proj_std = proj_std.detach();
    let metric = cfg.kind.mean_metric();
    let diff = mean - proj_mean;
    let sq = if metric.uses_precision() {
        (diff / proj_std.clone()).powi_scalar(2)
    } else {
        diff.powi_scalar(2)
    };
    let mean_part = sq.sum_dim(1).mul_scalar(metric.factor()); // [n, 1]
    if !cov_state_dependent {
        return mean_part.mean();
    }
    let cov_part = match cfg.kind {
        ProjectionKind::Kl => {
            let ratio = std / proj_std;
            (ratio.clone().powi_scalar(2) - ratio.log().mul_scalar(2.0))
                .sub_scalar(1.0)
                .sum_dim(1)
                .mul_scalar(0.5)
        }
        ProjectionKind::W2 | ProjectionKind::Frobenius => {
            (std - proj_std).powi_scalar(2).sum_dim(1)
        }
        ProjectionKind::W2Prec => (std / proj_std).sub_scalar(1.0).powi_scalar(2).sum_dim(1),
    };
    // A shared covariance gives a [1, 1] covariance part: broadcasting adds it to every state.
    (mean_part + cov_part).mean()
}

/// The trust-region loss for full covariances (Cholesky factors `[n or 1, d, d]`), as
/// [`trust_region_loss_diag`]; for Frobenius the covariance term is `‖L − L̃‖²_F`. A custom
/// autodiff step whose backward is [`crate::loss::trust_region_loss_full`]'s analytic
/// gradient. Invalid input (e.g. a factor with a non-positive diagonal) gives a NaN loss;
/// use [`try_trust_region_loss_full`] for the typed error.
pub fn trust_region_loss_full(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    chol: Tensor<3>,
    proj_mean: Tensor<2>,
    proj_chol: Tensor<3>,
    cov_state_dependent: bool,
) -> Tensor<1> {
    let device = mean.device();
    let dtype = mean.dtype();
    match try_trust_region_loss_full(cfg, mean, chol, proj_mean, proj_chol, cov_state_dependent) {
        Ok(t) => t,
        Err(_) => Tensor::from_data(
            TensorData::new(vec![f64::NAN], [1]),
            TensorCreationOptions::new(device).with_dtype(dtype),
        ),
    }
}

/// [`trust_region_loss_full`] with a typed error for invalid input.
///
/// # Errors
/// Shape mismatches, non-finite values, factors with non-positive diagonals, tensors on an
/// unsupported backend.
pub fn try_trust_region_loss_full(
    cfg: &ProjectionConfig,
    mean: Tensor<2>,
    chol: Tensor<3>,
    proj_mean: Tensor<2>,
    proj_chol: Tensor<3>,
    cov_state_dependent: bool,
) -> Result<Tensor<1>, TrplError> {
    let m = read("mean", &mean)?;
    let (n, d) = (m.shape[0], m.shape[1]);
    let c = read("chol", &chol)?;
    let pm = read("proj_mean", &proj_mean)?;
    let pc = read("proj_chol", &proj_chol)?;
    check_rank3("chol", &c.shape, n, d)?;
    check_rank2("proj_mean", &pm.shape, n, d, false)?;
    check_rank3("proj_chol", &pc.shape, n, d)?;
    let res = crate::loss::trust_region_loss_full(
        cfg.kind,
        d,
        &m.values,
        &c.values,
        &pm.values,
        &pc.values,
        cov_state_dependent,
    )?;
    let value = res.value;
    let res = Arc::new(res);
    host_step(
        ["mean", "chol"],
        [Input::R2(mean), Input::R3(chol)],
        vec![value],
        [1],
        m.dtype,
        Arc::new(move |g: &[f64]| {
            let g0 = g[0];
            [
                res.grad_mean.iter().map(|x| g0 * x).collect(),
                res.grad_cov.iter().map(|x| g0 * x).collect(),
            ]
        }),
    )
}

/// Log-density `ln N(x; μ, diag(σ²))` per row, `[n]`, from ordinary burn operations.
/// `std` may be `[1, d]`.
pub fn log_density_diag(x: Tensor<2>, mean: Tensor<2>, std: Tensor<2>) -> Tensor<1> {
    let d = x.dims()[1] as f64;
    let z = (x - mean) / std.clone();
    let quad = z.powi_scalar(2).sum_dim(1).mul_scalar(-0.5); // [n, 1]
    let log_det = std.log().sum_dim(1); // [n or 1, 1]
    (quad - log_det)
        .sub_scalar(0.5 * d * crate::divergence::LN_2PI)
        .squeeze_dim::<1>(1)
}

/// Entropy `½ d (1 + ln 2π) + Σ ln σ_i` per row of `std` (`[rows]`), in nats.
pub fn entropy_diag(std: Tensor<2>) -> Tensor<1> {
    let d = std.dims()[1] as f64;
    std.log()
        .sum_dim(1)
        .add_scalar(0.5 * d * (1.0 + crate::divergence::LN_2PI))
        .squeeze_dim::<1>(1)
}

/// Entropy control for diagonal Gaussians (see [`crate::entropy`]): every row of `std`
/// whose entropy is below `beta` is scaled by `exp((β − H)/d)`, the others pass through.
/// Ordinary burn operations, so it is differentiable.
pub fn entropy_control_diag(std: Tensor<2>, beta: f64) -> Tensor<2> {
    let d = std.dims()[1] as f64;
    let deficit = entropy_diag(std.clone())
        .neg()
        .add_scalar(beta)
        .clamp_min(0.0); // [rows]
    // `mul_scalar(1/d)`, not `div_scalar(d)`: burn 0.22 differentiates `div_scalar` with
    // the reciprocal rounded to f32 even for f64 tensors.
    let scale = deficit.mul_scalar(1.0 / d).exp().unsqueeze_dim::<2>(1); // [rows, 1]
    std * scale
}

/// Entropy control for Cholesky factors `[rows, d, d]`, as [`entropy_control_diag`].
pub fn entropy_control_full(chol: Tensor<3>, beta: f64) -> Tensor<3> {
    let d = chol.dims()[1];
    let device = chol.device();
    let eye: Tensor<2> = Tensor::<2>::eye(d, &device).cast(chol.dtype());
    let diag = (chol.clone() * eye.unsqueeze_dim::<3>(0)).sum_dim(2); // [rows, d, 1]
    let h = diag
        .log()
        .sum_dim(1)
        .add_scalar(0.5 * d as f64 * (1.0 + crate::divergence::LN_2PI)); // [rows, 1, 1]
    let scale = h
        .neg()
        .add_scalar(beta)
        .clamp_min(0.0)
        .mul_scalar(1.0 / d as f64)
        .exp();
    chol * scale
}

/// Log-density `ln N(x; μ, L Lᵀ)` per row, `[n]`, differentiable w.r.t. `mean` and `chol`
/// (`x` is a constant, e.g. sampled actions). `chol` is `[n or 1, d, d]`.
///
/// # Errors
/// Shape mismatches, non-finite values, factors with non-positive diagonals, tensors on an
/// unsupported backend.
pub fn log_density_full(
    x: Tensor<2>,
    mean: Tensor<2>,
    chol: Tensor<3>,
) -> Result<Tensor<1>, TrplError> {
    let xv = read("x", &x)?;
    let (n, d) = (xv.shape[0], xv.shape[1]);
    let m = read("mean", &mean)?;
    let c = read("chol", &chol)?;
    check_rank2("mean", &m.shape, n, d, false)?;
    check_rank3("chol", &c.shape, n, d)?;
    crate::diag::check_finite("x", &xv.values, d)?;
    crate::diag::check_finite("mean", &m.values, d)?;
    crate::diag::check_finite("chol", &c.values, d * d)?;
    let dd = d * d;
    let c_rows = c.shape[0];
    let mut values = vec![0.0; n];
    let mut w_all = vec![0.0; n * d];
    let mut z_all = vec![0.0; n * d];
    for s in 0..n {
        let l = crate::diag::row(&c.values, c_rows, s, dd);
        for i in 0..d {
            if l[i * d + i] <= 0.0 {
                return Err(TrplError::NonPositiveCholeskyDiagonal {
                    field: "chol",
                    state: if c_rows == 1 { 0 } else { s },
                    row: i,
                    value: l[i * d + i],
                });
            }
        }
        let z = &mut z_all[s * d..(s + 1) * d];
        for i in 0..d {
            z[i] = xv.values[s * d + i] - m.values[s * d + i];
        }
        crate::linalg::solve_lower_vec(l, z, d);
        let w = &mut w_all[s * d..(s + 1) * d];
        w.copy_from_slice(z);
        crate::linalg::solve_lower_transpose_vec(l, w, d);
        let log_det: f64 = (0..d).map(|i| l[i * d + i].ln()).sum();
        values[s] =
            -0.5 * crate::linalg::dot(z, z) - log_det - 0.5 * d as f64 * crate::divergence::LN_2PI;
    }
    let chol_vals = c.values;
    host_step(
        ["mean", "chol"],
        [Input::R2(mean), Input::R3(chol)],
        values,
        [n],
        m.dtype,
        Arc::new(move |g: &[f64]| {
            // ∂lp/∂μ = w = Σ⁻¹ (x − μ);  ∂lp/∂L = tril(w zᵀ) − diag(1/L_ii), z = L⁻¹ (x − μ).
            let mut gm = vec![0.0; n * d];
            let mut gl = vec![0.0; c_rows * dd];
            for s in 0..n {
                let l = crate::diag::row(&chol_vals, c_rows, s, dd);
                let r = if c_rows == 1 { 0 } else { s };
                for i in 0..d {
                    gm[s * d + i] = g[s] * w_all[s * d + i];
                    for j in 0..=i {
                        gl[r * dd + i * d + j] += g[s] * w_all[s * d + i] * z_all[s * d + j];
                    }
                    gl[r * dd + i * d + i] -= g[s] / l[i * d + i];
                }
            }
            [gm, gl]
        }),
    )
}

/// Mean and covariance parts of the divergence `kind` of `p` from `q` per state, for
/// logging (no gradient). Shapes as in [`project_diag`]; any std may be `[1, d]`.
///
/// # Errors
/// Shape mismatches, non-finite values, non-positive stds, unreadable tensors.
pub fn divergence_parts_diag_tensors(
    kind: ProjectionKind,
    mean_p: &Tensor<2>,
    std_p: &Tensor<2>,
    mean_q: &Tensor<2>,
    std_q: &Tensor<2>,
) -> Result<DivergenceParts, TrplError> {
    let m = read("mean_p", mean_p)?;
    let d = m.shape[1];
    divergence_parts_diag(
        kind,
        d,
        &m.values,
        &read("std_p", std_p)?.values,
        &read("mean_q", mean_q)?.values,
        &read("std_q", std_q)?.values,
    )
}

/// Mean and covariance parts of the divergence `kind` of `p` from `q` per state for full
/// covariances (Cholesky factors), for logging.
///
/// # Errors
/// As [`divergence_parts_diag_tensors`], plus invalid factors.
pub fn divergence_parts_full_tensors(
    kind: ProjectionKind,
    mean_p: &Tensor<2>,
    chol_p: &Tensor<3>,
    mean_q: &Tensor<2>,
    chol_q: &Tensor<3>,
) -> Result<DivergenceParts, TrplError> {
    let m = read("mean_p", mean_p)?;
    let d = m.shape[1];
    divergence_parts_full(
        kind,
        d,
        &m.values,
        &read("chol_p", chol_p)?.values,
        &read("mean_q", mean_q)?.values,
        &read("chol_q", chol_q)?.values,
    )
}
