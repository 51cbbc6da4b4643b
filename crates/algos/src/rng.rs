//! Counter-based random streams.
//!
//! Every random draw of a run comes from a ChaCha12 generator whose 256-bit key is the
//! tuple (run seed, iteration, index, stream) itself, so a draw for episode (or
//! environment copy) `k` of iteration `i` depends on nothing else: not on the thread
//! count, not on the order in which episodes run, and not on how many draws earlier
//! iterations made. This is also why a checkpoint needs no generator state beyond the
//! seed and the iteration counter.

use rand::Rng;
use rand_chacha::ChaCha12Rng;
use rand_chacha::rand_core::SeedableRng;
use rand_distr::{Distribution, StandardNormal};

/// What a random stream is used for; part of the generator key so the purposes never
/// share draws.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Network initialisation (iteration 0).
    Init = 1,
    /// Seeds of the task contexts of BBRL episodes.
    Context = 2,
    /// Seeds handed to the environment with each BBRL episode.
    Episode = 3,
    /// Exploration noise (parameter noise for BBRL, action noise for PPO).
    Exploration = 4,
    /// Minibatch permutations of PPO (index = epoch).
    Minibatch = 5,
    /// Reset seed of the step-based environment batch at the start of an iteration.
    EnvReset = 6,
    /// Evaluation contexts and resets.
    Eval = 7,
}

/// The generator for (seed, iteration, index, stream).
pub fn stream_rng(seed: u64, iteration: u64, index: u64, stream: Stream) -> ChaCha12Rng {
    let mut key = [0u8; 32];
    key[0..8].copy_from_slice(&seed.to_le_bytes());
    key[8..16].copy_from_slice(&iteration.to_le_bytes());
    key[16..24].copy_from_slice(&index.to_le_bytes());
    key[24..32].copy_from_slice(&(stream as u64).to_le_bytes());
    ChaCha12Rng::from_seed(key)
}

/// A 64-bit seed derived from (seed, iteration, index, stream), for handing to an
/// environment that seeds its own generator.
pub fn derive_seed(seed: u64, iteration: u64, index: u64, stream: Stream) -> u64 {
    stream_rng(seed, iteration, index, stream).next_u64()
}

/// One standard-normal draw in f64.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f64 {
    StandardNormal.sample(rng)
}

/// Fills `out` with standard-normal draws, in order.
pub fn fill_standard_normal<R: Rng + ?Sized>(rng: &mut R, out: &mut [f64]) {
    for x in out.iter_mut() {
        *x = standard_normal(rng);
    }
}

/// A uniformly random permutation of `0..n` (Fisher–Yates, drawing from `rng`).
pub fn permutation<R: Rng + ?Sized>(rng: &mut R, n: usize) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        // Lemire-free modulo reduction is fine here: n is tiny compared to 2^64, the bias
        // is below 2^-40 for every batch size this crate sees.
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        idx.swap(i, j);
    }
    idx
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_differ_in_every_key_component() {
        let base = derive_seed(1, 2, 3, Stream::Exploration);
        assert_ne!(base, derive_seed(0, 2, 3, Stream::Exploration));
        assert_ne!(base, derive_seed(1, 0, 3, Stream::Exploration));
        assert_ne!(base, derive_seed(1, 2, 0, Stream::Exploration));
        assert_ne!(base, derive_seed(1, 2, 3, Stream::Context));
        assert_eq!(base, derive_seed(1, 2, 3, Stream::Exploration));
    }

    #[test]
    fn permutation_is_a_permutation() {
        let mut rng = stream_rng(7, 0, 0, Stream::Minibatch);
        for n in [0usize, 1, 2, 17, 400] {
            let mut p = permutation(&mut rng, n);
            p.sort_unstable();
            assert_eq!(p, (0..n).collect::<Vec<_>>());
        }
    }

    #[test]
    fn normal_draws_have_unit_moments() {
        const N: usize = 20_000;
        // Standard error of the mean is 1/sqrt(N) = 0.007; 5 sigma.
        const TOL_MEAN: f64 = 0.035;
        const TOL_VAR: f64 = 0.05;
        let mut rng = stream_rng(3, 1, 4, Stream::Exploration);
        let mut xs = vec![0.0; N];
        fill_standard_normal(&mut rng, &mut xs);
        let mean = xs.iter().sum::<f64>() / N as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / N as f64;
        assert!(mean.abs() < TOL_MEAN, "mean {mean}");
        assert!((var - 1.0).abs() < TOL_VAR, "var {var}");
    }
}
