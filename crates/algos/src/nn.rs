//! Multi-layer perceptrons on burn tensors, with orthogonal initialisation.
//!
//! A layer computes `y = x W + b` with `W: [in, out]` and `b: [1, out]`, so a batch is
//! a `[n, in]` tensor. Parameters are plain burn tensors (trainable leaves on the
//! autodiff device); every model exposes them in one fixed order through
//! [`Parameters`], which is what the optimiser and the checkpoints walk.

use burn::tensor::{Device, Tensor, activation};
use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::rng::standard_normal;
use crate::tensor::{leaf, tensor2};

mod fast_tanh;

/// Hidden-layer non-linearity (the tables' "hidden activation").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// Hyperbolic tangent (every table except Table 3's BBRL columns).
    Tanh,
    /// Rectified linear unit (Table 3, BBRL).
    Relu,
}

impl Activation {
    fn apply(self, x: Tensor<2>) -> Tensor<2> {
        match self {
            Activation::Tanh => fast_tanh::tanh(x),
            Activation::Relu => activation::relu(x),
        }
    }
}

/// Gain of the orthogonal initialisation of hidden layers (√2, as in the reference PPO
/// implementations and the specification).
pub const HIDDEN_GAIN: f64 = std::f64::consts::SQRT_2;

/// Something that owns trainable tensors, visited in a fixed order with stable names.
pub trait Parameters {
    /// Calls `f(name, tensor)` for every parameter, always in the same order.
    fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>));
    /// Calls `f(name, tensor)` for every parameter, in the same order as [`Self::visit`],
    /// allowing replacement.
    fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>));

    /// Number of scalar parameters.
    fn num_params(&self) -> usize {
        let mut n = 0;
        self.visit(&mut |_, t| n += t.shape().num_elements());
        n
    }
}

/// One affine layer `y = x W + b`.
#[derive(Clone, Debug)]
pub struct Linear {
    /// Weight, `[in, out]`.
    pub weight: Tensor<2>,
    /// Bias, `[1, out]`.
    pub bias: Tensor<2>,
}

impl Linear {
    /// A layer with an orthogonal weight scaled by `gain` and a zero bias.
    pub fn orthogonal<R: Rng + ?Sized>(
        input: usize,
        output: usize,
        gain: f64,
        rng: &mut R,
        device: &Device,
    ) -> Self {
        let w = orthogonal_matrix(input, output, gain, rng);
        Self {
            weight: leaf(tensor2(&w, input, output, device)),
            bias: leaf(tensor2(&vec![0.0; output], 1, output, device)),
        }
    }

    /// Applies the layer to a `[n, in]` batch.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        x.matmul(self.weight.clone()) + self.bias.clone()
    }
}

/// A multi-layer perceptron: hidden layers with an activation, then a linear output.
#[derive(Clone, Debug)]
pub struct Mlp {
    layers: Vec<Linear>,
    activation: Activation,
}

impl Mlp {
    /// Builds `input → hidden[0] → … → output`, hidden layers orthogonal with gain √2,
    /// the output layer orthogonal with `output_gain`, every bias zero.
    pub fn new<R: Rng + ?Sized>(
        input: usize,
        hidden: &[usize],
        output: usize,
        activation: Activation,
        output_gain: f64,
        rng: &mut R,
        device: &Device,
    ) -> Self {
        let mut layers = Vec::with_capacity(hidden.len() + 1);
        let mut fan_in = input;
        for &h in hidden {
            layers.push(Linear::orthogonal(fan_in, h, HIDDEN_GAIN, rng, device));
            fan_in = h;
        }
        layers.push(Linear::orthogonal(fan_in, output, output_gain, rng, device));
        Self { layers, activation }
    }

    /// Applies the network to a `[n, input]` batch, giving `[n, output]`.
    pub fn forward(&self, x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len() - 1;
        let mut h = x;
        for (i, layer) in self.layers.iter().enumerate() {
            h = layer.forward(h);
            if i < last {
                h = self.activation.apply(h);
            }
        }
        h
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Linear] {
        &self.layers
    }

    /// Visits the parameters with names `{prefix}.{layer}.weight|bias`.
    pub fn visit_prefixed(&self, prefix: &str, f: &mut dyn FnMut(&str, &Tensor<2>)) {
        for (i, l) in self.layers.iter().enumerate() {
            f(&format!("{prefix}.{i}.weight"), &l.weight);
            f(&format!("{prefix}.{i}.bias"), &l.bias);
        }
    }

    /// Mutable version of [`Self::visit_prefixed`].
    pub fn visit_prefixed_mut(&mut self, prefix: &str, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
        for (i, l) in self.layers.iter_mut().enumerate() {
            f(&format!("{prefix}.{i}.weight"), &mut l.weight);
            f(&format!("{prefix}.{i}.bias"), &mut l.bias);
        }
    }
}

/// A `rows × cols` matrix (row-major) with orthonormal columns (if rows ≥ cols) or rows
/// (if rows < cols), times `gain`.
///
/// Same distribution as `torch.nn.init.orthogonal_`: the Q factor of a Gaussian matrix
/// with the signs fixed so that R has a positive diagonal (Haar measure). Q comes from
/// modified Gram–Schmidt with one re-orthogonalisation pass, in f64; R's diagonal is then
/// positive by construction.
pub fn orthogonal_matrix<R: Rng + ?Sized>(
    rows: usize,
    cols: usize,
    gain: f64,
    rng: &mut R,
) -> Vec<f64> {
    // Work on the tall orientation: m ≥ n, orthonormalise the n columns of an m × n matrix.
    let (m, n) = if rows >= cols {
        (rows, cols)
    } else {
        (cols, rows)
    };
    // Column-major storage: column j is a[j*m .. (j+1)*m].
    let mut a: Vec<f64> = (0..m * n).map(|_| standard_normal(rng)).collect();
    for j in 0..n {
        for _pass in 0..2 {
            for k in 0..j {
                let (done, rest) = a.split_at_mut(j * m);
                let qk = &done[k * m..(k + 1) * m];
                let aj = &mut rest[..m];
                let dot: f64 = qk.iter().zip(aj.iter()).map(|(x, y)| x * y).sum();
                for (y, x) in aj.iter_mut().zip(qk) {
                    *y -= dot * x;
                }
            }
        }
        let col = &mut a[j * m..(j + 1) * m];
        let norm = col.iter().map(|x| x * x).sum::<f64>().sqrt();
        for x in col.iter_mut() {
            *x /= norm;
        }
    }
    let mut out = vec![0.0; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            // Tall case: out[r, c] = Q[r, c]; wide case: out = Qᵀ, out[r, c] = Q[c, r].
            let q = if rows >= cols {
                a[c * m + r]
            } else {
                a[r * m + c]
            };
            out[r * cols + c] = gain * q;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Stream, stream_rng};

    /// Orthonormality error allowed for f64 Gram–Schmidt with re-orthogonalisation.
    const ORTHO_TOL: f64 = 1e-12;

    fn gram(m: &[f64], rows: usize, cols: usize, by_cols: bool) -> Vec<f64> {
        let k = if by_cols { cols } else { rows };
        let mut g = vec![0.0; k * k];
        for i in 0..k {
            for j in 0..k {
                let mut s = 0.0;
                if by_cols {
                    for r in 0..rows {
                        s += m[r * cols + i] * m[r * cols + j];
                    }
                } else {
                    for c in 0..cols {
                        s += m[i * cols + c] * m[j * cols + c];
                    }
                }
                g[i * k + j] = s;
            }
        }
        g
    }

    #[test]
    fn orthogonal_init_is_orthonormal_times_gain() {
        let mut rng = stream_rng(11, 0, 0, Stream::Init);
        for &(rows, cols, gain) in &[
            (7usize, 3usize, 1.0f64),
            (3, 7, 2.0),
            (64, 64, 0.01),
            (128, 9, 1.5),
        ] {
            let m = orthogonal_matrix(rows, cols, gain, &mut rng);
            let by_cols = rows >= cols;
            let g = gram(&m, rows, cols, by_cols);
            let k = if by_cols { cols } else { rows };
            let mut worst = 0.0f64;
            for i in 0..k {
                for j in 0..k {
                    let expect = if i == j { gain * gain } else { 0.0 };
                    worst = worst.max((g[i * k + j] - expect).abs() / (gain * gain));
                }
            }
            assert!(
                worst < ORTHO_TOL,
                "{rows}x{cols}: largest Gram error {worst:e}"
            );
        }
    }
}
