//! Gaussian policies with a state-independent covariance, and the critic.
//!
//! The mean is an MLP of the input (observation or context). The covariance is one
//! trainable parameter shared by every input:
//! - diagonal: `σ = softplus(p + shift) + σ_min`, `p: [1, d]`;
//! - full: a lower-triangular Cholesky factor `L` with `L_ii = softplus(p_ii + shift) +
//!   σ_min` and `L_ij = p_ij` below the diagonal (`p: [d, d]`, its upper triangle unused).
//!
//! `shift = softplus⁻¹(σ₀ − σ_min)` and `p` starts at zero, so the initial standard
//! deviation is exactly the table's "initial std" σ₀. The mean's output layer is
//! orthogonal with gain 0.01, so the initial mean is close to zero for every input.

use burn::tensor::{Device, Tensor};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::nn::{Activation, Mlp, Parameters};
use crate::tensor::{leaf, tensor2, to_f64_vec};

/// Lower bound added to every standard deviation (and Cholesky diagonal).
pub const MIN_STD: f64 = 1e-5;
/// Gain of the policy mean's output layer.
pub const POLICY_OUTPUT_GAIN: f64 = 0.01;
/// Gain of the critic's output layer.
pub const CRITIC_OUTPUT_GAIN: f64 = 1.0;

const LN_2PI: f64 = 1.837_877_066_409_345_5;

/// How the policy's covariance is parametrised.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CovarianceKind {
    /// Independent standard deviations (the paper's code; the default).
    Diagonal,
    /// A full covariance through its Cholesky factor.
    Full,
}

/// `softplus(x) = ln(1 + eˣ)`, stable for large |x|.
pub fn softplus(x: f64) -> f64 {
    if x > 30.0 { x } else { x.exp().ln_1p() }
}

/// The inverse of [`softplus`] for `y > 0`: `ln(eʸ − 1)`, stable for large and small y.
pub fn softplus_inv(y: f64) -> f64 {
    if y > 30.0 {
        y
    } else {
        y + (-(-y).exp_m1()).ln()
    }
}

/// The shared covariance of a batch of Gaussians (autodiff-capable tensors).
#[derive(Clone, Debug)]
pub enum Scale {
    /// Standard deviations, `[1, d]`.
    Diag(Tensor<2>),
    /// Lower-triangular Cholesky factor, `[d, d]`.
    Chol(Tensor<2>),
}

impl Scale {
    /// The same covariance without gradient tracking.
    pub fn detach(&self) -> Self {
        match self {
            Scale::Diag(s) => Scale::Diag(s.clone().detach()),
            Scale::Chol(l) => Scale::Chol(l.clone().detach()),
        }
    }

    /// The same covariance off the autodiff device.
    pub fn inner(&self) -> Self {
        match self {
            Scale::Diag(s) => Scale::Diag(s.clone().inner()),
            Scale::Chol(l) => Scale::Chol(l.clone().inner()),
        }
    }

    /// The values on the host.
    pub fn to_host(&self) -> HostScale {
        match self {
            Scale::Diag(s) => HostScale::Diag(to_f64_vec(s)),
            Scale::Chol(l) => {
                let d = l.dims()[0];
                HostScale::Chol {
                    l: to_f64_vec(l),
                    d,
                }
            }
        }
    }

    /// Dimension of the Gaussian.
    pub fn dim(&self) -> usize {
        match self {
            Scale::Diag(s) => s.dims()[1],
            Scale::Chol(l) => l.dims()[0],
        }
    }
}

/// A batch of Gaussians `N(μᵢ, Σ)` sharing one covariance.
#[derive(Clone, Debug)]
pub struct GaussianBatch {
    /// Means, `[n, d]`.
    pub mean: Tensor<2>,
    /// The shared covariance.
    pub scale: Scale,
}

impl GaussianBatch {
    /// `log N(xᵢ; μᵢ, Σ)` for each row of `x: [n, d]`, as `[n, 1]`.
    pub fn log_prob(&self, x: Tensor<2>) -> Tensor<2> {
        let d = self.scale.dim();
        let diff = x - self.mean.clone();
        let (z, log_det_half) = match &self.scale {
            Scale::Diag(std) => (diff / std.clone(), std.clone().log().sum_dim(1)),
            Scale::Chol(l) => {
                let inv_t = lower_triangular_inverse(l.clone()).transpose();
                let diag = (l.clone() * Tensor::eye(d, &l.device())).sum_dim(1);
                (diff.matmul(inv_t), diag.log().sum_dim(0))
            }
        };
        (z.square().sum_dim(1).mul_scalar(-0.5) - log_det_half).sub_scalar(0.5 * d as f64 * LN_2PI)
    }

    /// The means without gradient tracking, and the covariance likewise.
    pub fn detach(&self) -> Self {
        Self {
            mean: self.mean.clone().detach(),
            scale: self.scale.detach(),
        }
    }
}

/// The inverse of a lower-triangular `L: [d, d]` with positive diagonal, by
/// differentiable tensor operations only.
///
/// `L = D (I + N)` with `D = diag(L)` and `N` strictly lower triangular, hence nilpotent
/// (`Nᵈ = 0`), so `(I + N)⁻¹ = Σₖ (−N)ᵏ = ∏ⱼ (I + (−N)^(2ʲ))` over `2ʲ < d`, and
/// `L⁻¹ = (I + N)⁻¹ D⁻¹`: about 2 log₂ d small matrix products.
pub fn lower_triangular_inverse(l: Tensor<2>) -> Tensor<2> {
    let d = l.dims()[0];
    let device = l.device();
    let eye = Tensor::<2>::eye(d, &device);
    let diag = (l.clone() * eye.clone()).sum_dim(1); // [d, 1]
    let n = l / diag.clone() - eye.clone(); // rows scaled: D⁻¹ L − I
    let mut p = n.neg(); // (−N)^(2^j)
    let mut inv = eye.clone() + p.clone();
    let mut power = 1usize;
    while 2 * power < d {
        p = p.clone().matmul(p);
        power *= 2;
        inv = inv.matmul(eye.clone() + p.clone());
    }
    // (I + N)⁻¹ D⁻¹: scale the columns by 1 / L_jj.
    inv / diag.transpose()
}

/// The shared covariance on the host (f64), for sampling and statistics.
#[derive(Clone, Debug, PartialEq)]
pub enum HostScale {
    /// Standard deviations, length d.
    Diag(Vec<f64>),
    /// Row-major lower-triangular Cholesky factor.
    Chol {
        /// Entries, `d * d`.
        l: Vec<f64>,
        /// Dimension.
        d: usize,
    },
}

impl HostScale {
    /// Dimension of the Gaussian.
    pub fn dim(&self) -> usize {
        match self {
            HostScale::Diag(s) => s.len(),
            HostScale::Chol { d, .. } => *d,
        }
    }

    /// `x = μ + L ε` (row `ε` of standard-normal draws).
    pub fn sample_into(&self, mean: &[f64], eps: &[f64], out: &mut [f64]) {
        match self {
            HostScale::Diag(s) => {
                for j in 0..s.len() {
                    out[j] = mean[j] + s[j] * eps[j];
                }
            }
            HostScale::Chol { l, d } => {
                for i in 0..*d {
                    let mut acc = mean[i];
                    for j in 0..=i {
                        acc += l[i * d + j] * eps[j];
                    }
                    out[i] = acc;
                }
            }
        }
    }

    /// `Σᵢ ln L_ii` (half the log-determinant of Σ).
    pub fn half_log_det(&self) -> f64 {
        match self {
            HostScale::Diag(s) => s.iter().map(|x| x.ln()).sum(),
            HostScale::Chol { l, d } => (0..*d).map(|i| l[i * d + i].ln()).sum(),
        }
    }

    /// Differential entropy `½ ln|2πe Σ|`, in nats.
    pub fn entropy(&self) -> f64 {
        self.half_log_det() + 0.5 * self.dim() as f64 * (1.0 + LN_2PI)
    }

    /// Mean of the standard deviations `√Σ_ii`.
    pub fn mean_std(&self) -> f64 {
        let d = self.dim();
        match self {
            HostScale::Diag(s) => s.iter().sum::<f64>() / d as f64,
            HostScale::Chol { l, d } => {
                (0..*d)
                    .map(|i| (0..=i).map(|j| l[i * d + j].powi(2)).sum::<f64>().sqrt())
                    .sum::<f64>()
                    / *d as f64
            }
        }
    }

    /// `L⁻¹ v` by forward substitution (`v / σ` for the diagonal).
    fn solve_lower(&self, v: &[f64]) -> Vec<f64> {
        match self {
            HostScale::Diag(s) => v.iter().zip(s).map(|(a, b)| a / b).collect(),
            HostScale::Chol { l, d } => {
                let mut z = vec![0.0; *d];
                for i in 0..*d {
                    let mut acc = v[i];
                    for j in 0..i {
                        acc -= l[i * d + j] * z[j];
                    }
                    z[i] = acc / l[i * d + i];
                }
                z
            }
        }
    }

    /// Mean part of the KL divergence, `½ (μ − μₒ)ᵀ Σₒ⁻¹ (μ − μₒ)`, with `self` = Σₒ.
    pub fn kl_mean_part(&self, mean: &[f64], old_mean: &[f64]) -> f64 {
        let diff: Vec<f64> = mean.iter().zip(old_mean).map(|(a, b)| a - b).collect();
        0.5 * self.solve_lower(&diff).iter().map(|z| z * z).sum::<f64>()
    }

    /// Covariance part of `KL(N(·, Σ) ‖ N(·, Σₒ))`,
    /// `½ (tr(Σₒ⁻¹ Σ) − d + ln|Σₒ| − ln|Σ|)`, with `self` = Σₒ and `new` = Σ.
    pub fn kl_cov_part(&self, new: &HostScale) -> f64 {
        let d = self.dim();
        // tr(Σₒ⁻¹ Σ) = ‖Lₒ⁻¹ L‖_F², column by column.
        let mut trace = 0.0;
        for j in 0..d {
            let col: Vec<f64> = (0..d)
                .map(|i| match new {
                    HostScale::Diag(s) => {
                        if i == j {
                            s[i]
                        } else {
                            0.0
                        }
                    }
                    HostScale::Chol { l, d } => l[i * d + j],
                })
                .collect();
            trace += self.solve_lower(&col).iter().map(|z| z * z).sum::<f64>();
        }
        0.5 * (trace - d as f64) + self.half_log_det() - new.half_log_det()
    }
}

/// A Gaussian policy: MLP mean, state-independent covariance.
#[derive(Clone, Debug)]
pub struct GaussianPolicy {
    mean: Mlp,
    cov: Tensor<2>,
    kind: CovarianceKind,
    shift: f64,
    input_dim: usize,
    dim: usize,
}

impl GaussianPolicy {
    /// A fresh policy for inputs of length `input_dim` and outputs of length `dim`.
    #[allow(clippy::too_many_arguments)]
    pub fn new<R: Rng + ?Sized>(
        input_dim: usize,
        dim: usize,
        hidden: &[usize],
        activation: Activation,
        initial_std: f64,
        kind: CovarianceKind,
        rng: &mut R,
        device: &Device,
    ) -> Self {
        let mean = Mlp::new(
            input_dim,
            hidden,
            dim,
            activation,
            POLICY_OUTPUT_GAIN,
            rng,
            device,
        );
        let shift = softplus_inv(initial_std - MIN_STD);
        let cov = match kind {
            CovarianceKind::Diagonal => leaf(tensor2(&vec![0.0; dim], 1, dim, device)),
            CovarianceKind::Full => leaf(tensor2(&vec![0.0; dim * dim], dim, dim, device)),
        };
        Self {
            mean,
            cov,
            kind,
            shift,
            input_dim,
            dim,
        }
    }

    /// Length of the input vector.
    pub fn input_dim(&self) -> usize {
        self.input_dim
    }

    /// Dimension of the Gaussian.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// The covariance parametrisation.
    pub fn kind(&self) -> CovarianceKind {
        self.kind
    }

    /// The mean network.
    pub fn mean_net(&self) -> &Mlp {
        &self.mean
    }

    /// The means for a `[n, input_dim]` batch.
    pub fn mean(&self, x: Tensor<2>) -> Tensor<2> {
        self.mean.forward(x)
    }

    /// The shared covariance from the current parameter.
    pub fn scale(&self) -> Scale {
        let diag_of =
            |p: Tensor<2>| activation_softplus(p.add_scalar(self.shift)).add_scalar(MIN_STD);
        match self.kind {
            CovarianceKind::Diagonal => Scale::Diag(diag_of(self.cov.clone())),
            CovarianceKind::Full => {
                let d = self.dim;
                let eye = Tensor::<2>::eye(d, &self.cov.device());
                let raw_diag = (self.cov.clone() * eye.clone()).sum_dim(1); // [d, 1]
                let l = self.cov.clone().tril(-1) + eye * diag_of(raw_diag);
                Scale::Chol(l)
            }
        }
    }

    /// The policy's Gaussians for a `[n, input_dim]` batch.
    pub fn forward(&self, x: Tensor<2>) -> GaussianBatch {
        GaussianBatch {
            mean: self.mean(x),
            scale: self.scale(),
        }
    }

    /// Sets the covariance parameter so that [`Self::scale`] reproduces `target` (up to
    /// the floating-point round trip through softplus): the BBRL-TRPL reset to the
    /// projected covariance. Entries below `MIN_STD` are raised to just above it.
    pub fn set_scale(&mut self, target: &HostScale) {
        let device = self.cov.device();
        let inv = |s: f64| softplus_inv((s - MIN_STD).max(MIN_STD * 1e-3)) - self.shift;
        let raw = match (self.kind, target) {
            (CovarianceKind::Diagonal, HostScale::Diag(s)) => tensor2(
                &s.iter().map(|&x| inv(x)).collect::<Vec<_>>(),
                1,
                self.dim,
                &device,
            ),
            (CovarianceKind::Full, HostScale::Chol { l, d }) => {
                let mut p = vec![0.0; d * d];
                for i in 0..*d {
                    for j in 0..i {
                        p[i * d + j] = l[i * d + j];
                    }
                    p[i * d + i] = inv(l[i * d + i]);
                }
                tensor2(&p, *d, *d, &device)
            }
            (CovarianceKind::Diagonal, HostScale::Chol { .. })
            | (CovarianceKind::Full, HostScale::Diag(_)) => {
                unreachable!("the projection keeps the covariance parametrisation")
            }
        };
        self.cov = leaf(raw);
    }
}

/// Entropy `½ ln|2πe Σ|` of a shared covariance as a differentiable scalar tensor.
pub fn entropy_tensor(scale: &Scale) -> Tensor<1> {
    let d = scale.dim() as f64;
    let half_log_det = match scale {
        Scale::Diag(s) => s.clone().log().sum(),
        Scale::Chol(l) => {
            let eye = Tensor::<2>::eye(l.dims()[0], &l.device());
            (l.clone() * eye).sum_dim(1).log().sum()
        }
    };
    half_log_det.add_scalar(0.5 * d * (1.0 + LN_2PI))
}

fn activation_softplus(x: Tensor<2>) -> Tensor<2> {
    burn::tensor::activation::softplus(x, 1.0)
}

impl Parameters for GaussianPolicy {
    fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>)) {
        self.mean.visit_prefixed("policy.mean", f);
        f("policy.cov", &self.cov);
    }
    fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
        self.mean.visit_prefixed_mut("policy.mean", f);
        f("policy.cov", &mut self.cov);
    }
}

/// A state-value (or context-value) function: an MLP with one output.
#[derive(Clone, Debug)]
pub struct Critic {
    net: Mlp,
}

impl Critic {
    /// A fresh critic for inputs of length `input_dim`.
    pub fn new<R: Rng + ?Sized>(
        input_dim: usize,
        hidden: &[usize],
        activation: Activation,
        rng: &mut R,
        device: &Device,
    ) -> Self {
        Self {
            net: Mlp::new(
                input_dim,
                hidden,
                1,
                activation,
                CRITIC_OUTPUT_GAIN,
                rng,
                device,
            ),
        }
    }

    /// Values of a `[n, input_dim]` batch, `[n, 1]`.
    pub fn values(&self, x: Tensor<2>) -> Tensor<2> {
        self.net.forward(x)
    }
}

impl Parameters for Critic {
    fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>)) {
        self.net.visit_prefixed("critic", f);
    }
    fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
        self.net.visit_prefixed_mut("critic", f);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, standard_normal, stream_rng};
    use crate::tensor::{infer_device, tensor2};

    /// Relative agreement of f32 network arithmetic with f64 reference formulas.
    const F32_TOL: f64 = 2e-5;

    fn random_chol(d: usize, seed: u64) -> Vec<f64> {
        let mut rng = stream_rng(seed, 0, 0, Stream::Init);
        let mut l = vec![0.0; d * d];
        for i in 0..d {
            for j in 0..i {
                l[i * d + j] = 0.3 * standard_normal(&mut rng);
            }
            l[i * d + i] = 0.5 + standard_normal(&mut rng).abs();
        }
        l
    }

    fn rel_err(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(1.0)
    }

    #[test]
    fn initial_std_is_the_configured_value() {
        let dev = infer_device();
        for &(kind, s0) in &[
            (CovarianceKind::Diagonal, 1.0),
            (CovarianceKind::Full, 0.3),
            (CovarianceKind::Diagonal, 5e-3),
        ] {
            let mut rng = stream_rng(1, 0, 0, Stream::Init);
            let p = GaussianPolicy::new(3, 4, &[8], Activation::Tanh, s0, kind, &mut rng, &dev);
            let host = p.scale().to_host();
            let worst = match &host {
                HostScale::Diag(s) => s.iter().map(|x| (x - s0).abs() / s0).fold(0.0, f64::max),
                HostScale::Chol { l, d } => (0..*d)
                    .flat_map(|i| (0..*d).map(move |j| (i, j)))
                    .map(|(i, j)| (l[i * d + j] - if i == j { s0 } else { 0.0 }).abs() / s0)
                    .fold(0.0, f64::max),
            };
            assert!(
                worst < F32_TOL,
                "{kind:?} σ0={s0}: largest relative error {worst:e}"
            );
        }
    }

    #[test]
    fn triangular_inverse_inverts() {
        const TOL: f64 = 1e-5;
        let dev = infer_device();
        for d in [1usize, 2, 3, 5, 8, 17] {
            let l = random_chol(d, d as u64);
            let lt = tensor2(&l, d, d, &dev);
            let prod = crate::tensor::to_f64_vec(&lt.clone().matmul(lower_triangular_inverse(lt)));
            let worst = (0..d * d)
                .map(|k| (prod[k] - if k / d == k % d { 1.0 } else { 0.0 }).abs())
                .fold(0.0, f64::max);
            assert!(worst < TOL, "d={d}: largest |L L⁻¹ − I| entry {worst:e}");
        }
    }

    #[test]
    fn log_prob_matches_the_closed_form() {
        let dev = infer_device();
        let (n, d) = (6, 5);
        let mut rng = stream_rng(2, 0, 0, Stream::Init);
        let mean: Vec<f64> = (0..n * d).map(|_| standard_normal(&mut rng)).collect();
        let x: Vec<f64> = (0..n * d)
            .map(|_| 2.0 * standard_normal(&mut rng))
            .collect();
        let l = random_chol(d, 9);
        let host = HostScale::Chol { l: l.clone(), d };
        let batch = GaussianBatch {
            mean: tensor2(&mean, n, d, &dev),
            scale: Scale::Chol(tensor2(&l, d, d, &dev)),
        };
        let got = crate::tensor::to_f64_vec(&batch.log_prob(tensor2(&x, n, d, &dev)));
        // Diagonal of the same size: std = diag of L.
        let std: Vec<f64> = (0..d).map(|i| l[i * d + i]).collect();
        let diag_batch = GaussianBatch {
            mean: tensor2(&mean, n, d, &dev),
            scale: Scale::Diag(tensor2(&std, 1, d, &dev)),
        };
        let got_diag = crate::tensor::to_f64_vec(&diag_batch.log_prob(tensor2(&x, n, d, &dev)));
        let diag_host = HostScale::Diag(std);
        let mut worst = 0.0f64;
        for r in 0..n {
            let row = |v: &[f64]| v[r * d..(r + 1) * d].to_vec();
            // log N = −m − ln|L| − d/2 ln 2π with m the half squared Mahalanobis norm.
            let expect = |h: &HostScale| {
                -h.kl_mean_part(&row(&x), &row(&mean)) - h.half_log_det() - 0.5 * d as f64 * LN_2PI
            };
            worst = worst.max(rel_err(got[r], expect(&host)));
            worst = worst.max(rel_err(got_diag[r], expect(&diag_host)));
        }
        assert!(worst < 1e-4, "largest relative log-density error {worst:e}");
    }

    #[test]
    fn set_scale_reproduces_the_target() {
        let dev = infer_device();
        let d = 4;
        let mut rng = stream_rng(3, 0, 0, Stream::Init);
        let mut p = GaussianPolicy::new(
            2,
            d,
            &[4],
            Activation::Relu,
            1.0,
            CovarianceKind::Full,
            &mut rng,
            &dev,
        );
        let target = HostScale::Chol {
            l: random_chol(d, 5),
            d,
        };
        p.set_scale(&target);
        let (HostScale::Chol { l: got, .. }, HostScale::Chol { l: want, .. }) =
            (p.scale().to_host(), &target)
        else {
            unreachable!()
        };
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| rel_err(*a, *b))
            .fold(0.0, f64::max);
        assert!(worst < F32_TOL, "largest relative error {worst:e}");

        let mut q = GaussianPolicy::new(
            2,
            d,
            &[4],
            Activation::Tanh,
            1.0,
            CovarianceKind::Diagonal,
            &mut rng,
            &dev,
        );
        let target = HostScale::Diag(vec![1e-3, 0.2, 1.0, 7.0]);
        q.set_scale(&target);
        let HostScale::Diag(got) = q.scale().to_host() else {
            unreachable!()
        };
        let HostScale::Diag(want) = &target else {
            unreachable!()
        };
        let worst = got
            .iter()
            .zip(want)
            .map(|(a, b)| (a - b).abs() / b)
            .fold(0.0, f64::max);
        assert!(worst < 1e-4, "largest relative error {worst:e}");
    }

    #[test]
    fn host_kl_parts_match_dense_formulas() {
        // d = 2 by hand: Σ = L Lᵀ, KL_Σ = ½ (tr(Σₒ⁻¹Σ) − 2 + ln|Σₒ| − ln|Σ|).
        const TOL: f64 = 1e-12;
        let lo = vec![1.2, 0.0, 0.4, 0.7];
        let l = vec![0.9, 0.0, -0.3, 1.1];
        let sig = |l: &[f64]| {
            [
                l[0] * l[0],
                l[0] * l[2],
                l[0] * l[2],
                l[2] * l[2] + l[3] * l[3],
            ]
        };
        let (so, s) = (sig(&lo), sig(&l));
        let det = |m: [f64; 4]| m[0] * m[3] - m[1] * m[2];
        let inv_o = {
            let dt = det(so);
            [so[3] / dt, -so[1] / dt, -so[2] / dt, so[0] / dt]
        };
        let tr = inv_o[0] * s[0] + inv_o[1] * s[2] + inv_o[2] * s[1] + inv_o[3] * s[3];
        let expect = 0.5 * (tr - 2.0 + det(so).ln() - det(s).ln());
        let old = HostScale::Chol { l: lo, d: 2 };
        let got = old.kl_cov_part(&HostScale::Chol { l, d: 2 });
        assert!((got - expect).abs() < TOL, "{got} vs {expect}");
        let delta = [0.3, -0.5];
        let m_expect = 0.5
            * (delta[0] * (inv_o[0] * delta[0] + inv_o[1] * delta[1])
                + delta[1] * (inv_o[2] * delta[0] + inv_o[3] * delta[1]));
        let m_got = old.kl_mean_part(&delta, &[0.0, 0.0]);
        assert!((m_got - m_expect).abs() < TOL, "{m_got} vs {m_expect}");
        assert!(old.kl_cov_part(&old).abs() < TOL);
    }
}

#[cfg(test)]
mod gradient_tests {
    use super::*;
    use crate::rng::{Stream, standard_normal, stream_rng};
    use crate::tensor::{scalar, tensor2, to_f64_vec, train_device};

    /// Central-difference step on the raw covariance parameter (f32 arithmetic).
    const FD_STEP: f64 = 1e-2;
    /// Agreement of autodiff with central differences in f32.
    const FD_TOL: f64 = 2e-2;

    /// ∂/∂p Σᵢ log N(xᵢ; μᵢ, Σ(p)) through the Cholesky parametrisation (softplus
    /// diagonal, strictly lower part, triangular inverse, log-determinant), autodiff
    /// against central differences.
    #[test]
    fn full_covariance_log_prob_gradient_matches_finite_differences() {
        let dev = train_device();
        let (n, d) = (5, 3);
        let mut rng = stream_rng(4, 0, 0, Stream::Init);
        let mut policy = GaussianPolicy::new(
            2,
            d,
            &[4],
            Activation::Tanh,
            0.7,
            CovarianceKind::Full,
            &mut rng,
            &dev,
        );
        let raw: Vec<f64> = (0..d * d)
            .map(|_| 0.3 * standard_normal(&mut rng))
            .collect();
        let inputs: Vec<f64> = (0..n * 2).map(|_| standard_normal(&mut rng)).collect();
        let xs: Vec<f64> = (0..n * d).map(|_| standard_normal(&mut rng)).collect();
        let total = |policy: &GaussianPolicy| {
            policy
                .forward(tensor2(&inputs, n, 2, &dev))
                .log_prob(tensor2(&xs, n, d, &dev))
                .sum()
        };
        let set =
            |policy: &mut GaussianPolicy, p: &[f64]| policy.cov = leaf(tensor2(p, d, d, &dev));
        set(&mut policy, &raw);
        let grads = total(&policy).backward();
        let g = to_f64_vec(&policy.cov.grad(&grads).expect("covariance gradient"));
        let mut worst = 0.0f64;
        for k in 0..d * d {
            let (i, j) = (k / d, k % d);
            let mut plus = raw.clone();
            plus[k] += FD_STEP;
            let mut minus = raw.clone();
            minus[k] -= FD_STEP;
            set(&mut policy, &plus);
            let fp = scalar(&total(&policy));
            set(&mut policy, &minus);
            let fm = scalar(&total(&policy));
            let fd = (fp - fm) / (2.0 * FD_STEP);
            if j > i {
                // The upper triangle of the parameter is unused.
                assert_eq!(g[k], 0.0, "entry ({i}, {j}) should get no gradient");
            }
            worst = worst.max((g[k] - fd).abs() / fd.abs().max(1.0));
        }
        assert!(worst < FD_TOL, "largest relative gradient error {worst:e}");
    }
}
