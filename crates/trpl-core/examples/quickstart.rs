//! Using `trpl-core` from another crate: the plain f64 tier, then a few gradient steps of a
//! toy policy trained through the differentiable KL projection on burn.
//!
//! ```text
//! cargo run -p trpl-core --example quickstart
//! ```
// The project runs burn on the NdArray backend, which burn 0.22 marks deprecated.
#![allow(deprecated)]

use burn::tensor::{DType, Device, Tensor, TensorCreationOptions, TensorData};
use trpl_core::{
    DiagProjection, ProjectionConfig, ProjectionKind, TrplError, burn_ops, kl_parts_diag,
};

fn tensor(values: Vec<f64>, shape: [usize; 2], device: &Device) -> Tensor<2> {
    Tensor::from_data(
        TensorData::new(values, shape),
        TensorCreationOptions::new(device.clone()).with_dtype(DType::F64),
    )
}

fn to_vec(t: &Tensor<2>) -> Vec<f64> {
    t.clone()
        .into_data()
        .convert::<f64>()
        .try_to_vec::<f64>()
        .expect("f64 data")
}

fn main() -> Result<(), TrplError> {
    // Box-pushing bounds from the paper (ε_μ = 0.005, ε_Σ = 0.0005).
    let cfg = ProjectionConfig::new(ProjectionKind::Kl, 0.005, 0.0005);
    let (n, d) = (4, 3);

    // --- Plain tier: f64 slices in, projected Gaussians and gradients out. ---
    let old_mean = vec![0.0; n * d];
    let old_std = vec![1.0; n * d];
    let mean: Vec<f64> = (0..n * d).map(|i| 0.05 * i as f64).collect();
    let std: Vec<f64> = (0..n * d).map(|i| 1.0 + 0.02 * i as f64).collect();
    let p = DiagProjection::new(&cfg, d, &mean, &std, &old_mean, &old_std)?;
    let after = kl_parts_diag(d, p.proj_mean(), p.proj_std(), &old_mean, &old_std)?;
    println!("plain tier: {:?}", p.stats());
    println!(
        "  KL mean part after projection (max) = {:.6}",
        after.mean_max()
    );
    println!(
        "  KL cov part after projection (max)  = {:.6}",
        after.cov_max()
    );
    let grad_mean = p.backward_mean(&vec![1.0; n * d])?;
    println!("  ∂(Σ μ̃)/∂μ of state 0 = {:?}", &grad_mean[..d]);

    // --- burn tier: train a toy policy through the projection. ---
    let device = Device::ndarray().autodiff();
    let old_mean_t = tensor(old_mean.clone(), [n, d], &device);
    let old_std_t = tensor(vec![1.0; d], [1, d], &device); // shared covariance
    let target = tensor(vec![2.0; n * d], [n, d], &device); // where the "reward" pulls
    let mut mean_param = old_mean.clone();
    let mut log_std_param = vec![0.0; d];
    let lr = 0.1;
    for step in 0..5 {
        let mean_t = tensor(mean_param.clone(), [n, d], &device).require_grad();
        let log_std_t = tensor(log_std_param.clone(), [1, d], &device).require_grad();
        let std_t = log_std_t.clone().exp();
        let (proj_mean, proj_std) = burn_ops::project_diag(
            &cfg,
            mean_t.clone(),
            std_t.clone(),
            old_mean_t.clone(),
            old_std_t.clone(),
        )?;
        // Maximise the log-density of the target under the projected policy, plus the
        // trust-region regression term (α_TR = 25) that keeps the raw output close.
        let objective =
            burn_ops::log_density_diag(target.clone(), proj_mean.clone(), proj_std.clone())
                .mean()
                .neg();
        let tr = burn_ops::trust_region_loss_diag(
            &cfg,
            mean_t.clone(),
            std_t,
            proj_mean.clone(),
            proj_std.clone(),
            false,
        );
        let loss = objective + tr.mul_scalar(25.0);
        let grads = loss.backward();
        let g_mean = to_vec(&mean_t.grad(&grads).expect("mean gradient"));
        let g_log_std = to_vec(&log_std_t.grad(&grads).expect("std gradient"));
        for (p, g) in mean_param.iter_mut().zip(&g_mean) {
            *p -= lr * g;
        }
        for (p, g) in log_std_param.iter_mut().zip(&g_log_std) {
            *p -= lr * g;
        }
        let parts = burn_ops::divergence_parts_diag_tensors(
            ProjectionKind::Kl,
            &proj_mean,
            &proj_std,
            &old_mean_t,
            &old_std_t,
        )?;
        println!(
            "step {step}: loss {:.4}, projected KL mean part {:.6} (≤ 0.005), cov part {:.6} (≤ 0.0005)",
            to_vec(&loss.unsqueeze_dim::<2>(0))[0],
            parts.mean_max(),
            parts.cov_max()
        );
    }
    Ok(())
}
