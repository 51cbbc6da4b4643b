//! Data-parallel gradients of one minibatch.
//!
//! A minibatch of `rows` rows is cut into [`SHARDS`] contiguous shards, a number that
//! does not depend on the thread count. Each shard's loss is weighted so that the shard
//! losses add up to the minibatch's loss (for a mean over rows: the shard's sum divided
//! by the minibatch's row count). Every shard takes its gradient with burn's autodiff on
//! its own copy of the model whose trainable tensors are fresh leaves (so the shards
//! build independent graphs), on rayon's current pool: in parallel with two threads or
//! more, one after the other with one. The gradients are then added in shard order, so
//! the result is the same bits whatever the thread count; it differs from the gradient
//! of one unsharded backward pass only by the order of the floating-point sums.

use std::ops::Range;

use burn::tensor::Tensor;
use rayon::prelude::*;

use crate::nn::Parameters;
use crate::tensor::{leaf, scalar};

/// Shards per minibatch.
pub const SHARDS: usize = 2;

/// The gradients of a sharded minibatch loss.
#[derive(Debug)]
pub struct ShardedGradients<T> {
    /// One entry per parameter in the model's visiting order (`None` for a parameter
    /// that no shard's loss depends on): the shards' gradients added in shard order.
    pub grads: Vec<Option<Tensor<2>>>,
    /// The minibatch's loss: the shards' loss values (widened to f64) added in shard
    /// order.
    pub loss: f64,
    /// What each shard's closure returned besides its loss, in shard order.
    pub aux: Vec<T>,
}

/// The `shards` contiguous ranges of `0..rows`, sizes differing by at most one, empty
/// ranges left out (fewer rows than shards).
pub fn shard_ranges(rows: usize, shards: usize) -> Vec<Range<usize>> {
    let shards = shards.max(1);
    (0..shards)
        .map(|s| s * rows / shards..(s + 1) * rows / shards)
        .filter(|r| !r.is_empty())
        .collect()
}

/// A copy of `model` whose trainable tensors are new autodiff leaves with the same
/// values (tensors that carry no gradient are shared as they are).
pub fn fresh_leaves<M: Parameters + Clone>(model: &M) -> M {
    let mut copy = model.clone();
    copy.visit_mut(&mut |_, p| {
        if p.is_require_grad() {
            *p = leaf(p.clone().inner());
        }
    });
    copy
}

/// The gradients of `model`'s parameters in visiting order.
pub fn gradients_of<M: Parameters>(
    model: &M,
    grads: &burn::tensor::Gradients,
) -> Vec<Option<Tensor<2>>> {
    let mut out = Vec::new();
    model.visit(&mut |_, p| out.push(p.grad(grads)));
    out
}

/// Gradients of a minibatch loss of `rows` rows computed over `shards` shards.
///
/// `loss(copy, range)` gets a shard's copy of the model (see [`fresh_leaves`]) and the
/// shard's rows `range` of the minibatch; it returns the shard's weighted loss (shape
/// `[1]`) and anything else the caller wants back from that shard (e.g. a count).
pub fn sharded_gradients<M, T, F>(
    model: &M,
    rows: usize,
    shards: usize,
    loss: F,
) -> ShardedGradients<T>
where
    M: Parameters + Clone + Sync,
    T: Send,
    F: Fn(&M, Range<usize>) -> (Tensor<1>, T) + Sync,
{
    let per_shard: Vec<(Vec<Option<Tensor<2>>>, f64, T)> = shard_ranges(rows, shards)
        .into_par_iter()
        .map(|range| {
            let copy = fresh_leaves(model);
            let (l, aux) = loss(&copy, range);
            let grads = l.backward();
            (gradients_of(&copy, &grads), scalar(&l), aux)
        })
        .collect();
    let mut grads: Vec<Option<Tensor<2>>> = Vec::new();
    let mut total = 0.0;
    let mut aux = Vec::with_capacity(per_shard.len());
    for (g, l, a) in per_shard {
        if grads.is_empty() {
            grads = g;
        } else {
            for (acc, g) in grads.iter_mut().zip(g) {
                *acc = match (acc.take(), g) {
                    (Some(x), Some(y)) => Some(x + y),
                    (x, y) => x.or(y),
                };
            }
        }
        total += l;
        aux.push(a);
    }
    ShardedGradients {
        grads,
        loss: total,
        aux,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{Activation, Mlp};
    use crate::optim::Adam;
    use crate::rng::{Stream, standard_normal, stream_rng};
    use crate::tensor::{tensor2, to_real_vec, train_device};

    #[derive(Clone)]
    struct Net(Mlp);
    impl Parameters for Net {
        fn visit(&self, f: &mut dyn FnMut(&str, &Tensor<2>)) {
            self.0.visit_prefixed("net", f)
        }
        fn visit_mut(&mut self, f: &mut dyn FnMut(&str, &mut Tensor<2>)) {
            self.0.visit_prefixed_mut("net", f)
        }
    }

    const ROWS: usize = 37;
    const INPUT: usize = 5;
    const OUTPUT: usize = 3;

    fn setup() -> (Net, Vec<f64>, Vec<f64>) {
        let mut rng = stream_rng(3, 0, 0, Stream::Init);
        let net = Net(Mlp::new(
            INPUT,
            &[16, 16],
            OUTPUT,
            Activation::Tanh,
            1.0,
            &mut rng,
            &train_device(),
        ));
        let x: Vec<f64> = (0..ROWS * INPUT)
            .map(|_| standard_normal(&mut rng))
            .collect();
        let y: Vec<f64> = (0..ROWS * OUTPUT)
            .map(|_| standard_normal(&mut rng))
            .collect();
        (net, x, y)
    }

    /// Mean squared error of `rows` (a range of the data) divided by `ROWS`, so that
    /// the shards' losses add up to the full batch's mean.
    fn shard_loss(net: &Net, x: &[f64], y: &[f64], rows: Range<usize>) -> Tensor<1> {
        let dev = train_device();
        let n = rows.len();
        let xs = tensor2(&x[rows.start * INPUT..rows.end * INPUT], n, INPUT, &dev);
        let ys = tensor2(&y[rows.start * OUTPUT..rows.end * OUTPUT], n, OUTPUT, &dev);
        (net.0.forward(xs) - ys)
            .square()
            .sum()
            .div_scalar((ROWS * OUTPUT) as f64)
    }

    #[test]
    fn ranges_cover_the_rows_in_order() {
        assert_eq!(shard_ranges(400, 2), vec![0..200, 200..400]);
        assert_eq!(shard_ranges(7, 3), vec![0..2, 2..4, 4..7]);
        assert_eq!(shard_ranges(1, 2), vec![0..1]);
        assert!(shard_ranges(0, 2).is_empty());
    }

    /// The summed shard gradients equal the gradient of one backward pass over the whole
    /// batch (same loss, unsharded), to f32 rounding.
    #[test]
    fn sharded_gradient_equals_the_full_batch_gradient() {
        const TOL: f64 = 1e-5;
        let (net, x, y) = setup();
        let full = {
            let copy = fresh_leaves(&net);
            let l = shard_loss(&copy, &x, &y, 0..ROWS);
            let g = l.backward();
            (gradients_of(&copy, &g), scalar(&l))
        };
        for shards in [2, 3] {
            let sharded = sharded_gradients(&net, ROWS, shards, |m, r| {
                (shard_loss(m, &x, &y, r.clone()), r.len())
            });
            assert_eq!(sharded.aux.iter().sum::<usize>(), ROWS);
            assert_eq!(sharded.grads.len(), full.0.len());
            assert!(
                (sharded.loss - full.1).abs() <= TOL * full.1.abs(),
                "{shards} shards: loss {} vs {}",
                sharded.loss,
                full.1
            );
            for (k, (a, b)) in sharded.grads.iter().zip(&full.0).enumerate() {
                let a = to_real_vec(a.as_ref().expect("every parameter has a gradient"));
                let b = to_real_vec(b.as_ref().expect("every parameter has a gradient"));
                let scale = b.iter().fold(0.0f64, |m, v| m.max(f64::from(v.abs())));
                let worst = a
                    .iter()
                    .zip(&b)
                    .fold(0.0f64, |m, (p, q)| m.max(f64::from((p - q).abs())));
                assert!(
                    scale > 0.0 && worst <= TOL * scale,
                    "{shards} shards, parameter {k}: largest difference {worst:e} of {scale:e}"
                );
            }
        }
    }

    /// An Adam step on sharded gradients gives the same parameter bits on a 1-thread and
    /// a 2-thread pool.
    #[test]
    fn one_and_two_threads_give_identical_parameters() {
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool");
            pool.install(|| {
                let (mut net, x, y) = setup();
                let mut adam = Adam::new(&net, 1e-5);
                for _ in 0..3 {
                    let g = sharded_gradients(&net, ROWS, SHARDS, |m, r| {
                        (shard_loss(m, &x, &y, r), ())
                    });
                    adam.step_with(&mut net, g.grads, 1e-2);
                }
                let mut bits = Vec::new();
                net.visit(&mut |_, p| {
                    bits.extend(to_real_vec(p).into_iter().map(f32::to_bits));
                });
                bits
            })
        };
        let one = run(1);
        let two = run(2);
        let (net, _, _) = setup();
        let mut before = Vec::new();
        net.visit(&mut |_, p| before.extend(to_real_vec(p).into_iter().map(f32::to_bits)));
        assert_ne!(one, before, "the update moved the parameters");
        assert_eq!(one, two);
    }
}
