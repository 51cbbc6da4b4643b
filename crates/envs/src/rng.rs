//! Seeds and random streams.
//!
//! Every random draw of an episode comes from a generator seeded by that episode's seed
//! alone, never from a stream shared between episodes, so results do not depend on the
//! number of threads or on which worker ran an episode. Seeds for sub-streams (copy `i` of
//! a batch, the context of an episode, its reset noise) are derived with a SplitMix64-style
//! mixer, which turns nearby inputs into unrelated outputs.

use rand::{RngExt, SeedableRng};

/// The generator every task draws from (ChaCha with 8 rounds: fast, portable, and its
/// stream for a seed is fixed across platforms and crate versions).
pub type TaskRng = rand_chacha::ChaCha8Rng;

/// A seed derived from `base` and an index, e.g. copy `i` of a batch or episode `k`.
pub fn derive_seed(base: u64, index: u64) -> u64 {
    let mut z = base ^ index.wrapping_add(1).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// The generator of an episode's context (sub-stream 0 of its seed).
pub fn context_rng(episode_seed: u64) -> TaskRng {
    TaskRng::seed_from_u64(derive_seed(episode_seed, 0))
}

/// The generator of an episode's reset noise that the context leaves open (sub-stream 1).
pub fn noise_rng(episode_seed: u64) -> TaskRng {
    TaskRng::seed_from_u64(derive_seed(episode_seed, 1))
}

/// A uniform draw from `[lo, hi)`, as `lo + (hi − lo) u` with `u ∈ [0, 1)` (numpy's
/// formula, so ranges read the same as in the reference).
pub fn uniform(rng: &mut TaskRng, lo: f64, hi: f64) -> f64 {
    let u: f64 = rng.random();
    lo + (hi - lo) * u
}

/// The stream of episode seeds of one environment: seeded at construction, advanced by
/// every [`crate::Env::reset`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SeedStream {
    base: u64,
    next: u64,
}

impl SeedStream {
    /// A stream starting at episode 0 of `seed`.
    pub fn new(seed: u64) -> Self {
        Self {
            base: seed,
            next: 0,
        }
    }

    /// The seed of the next episode.
    pub fn next_seed(&mut self) -> u64 {
        let s = derive_seed(self.base, self.next);
        self.next += 1;
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derived_seeds_differ_and_repeat() {
        let a: Vec<u64> = (0..1000).map(|i| derive_seed(7, i)).collect();
        let mut sorted = a.clone();
        sorted.sort_unstable();
        sorted.dedup();
        assert_eq!(sorted.len(), a.len(), "collision among 1000 derived seeds");
        assert_eq!(a[17], derive_seed(7, 17));
        assert_ne!(derive_seed(7, 0), derive_seed(8, 0));
    }

    #[test]
    fn uniform_stays_in_range() {
        let mut rng = TaskRng::seed_from_u64(3);
        for _ in 0..10_000 {
            let x = uniform(&mut rng, -0.45, 0.45);
            assert!((-0.45..0.45).contains(&x), "{x}");
        }
    }
}
