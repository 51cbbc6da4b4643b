//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use algos::nn::Activation;
use algos::{AlgoConfig, BbrlPpoConfig, IterationRecord, PpoConfig};

/// A fresh, empty directory under the system temp dir, unique per test and process.
pub fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("algos-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// Runs `f` inside a rayon pool of `threads` threads.
pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
        .install(f)
}

/// The shared BBRL settings of the bandit tests.
pub fn bandit_episodic() -> algos::EpisodicConfig {
    algos::EpisodicConfig {
        number_samples: 64,
        epochs: 100,
        learning_rate: 1e-3,
        use_critic: true,
        epochs_critic: 50,
        lr_critic: 3e-3,
        hidden_layers_policy: vec![32, 32],
        hidden_layers_critic: vec![16, 16],
        hidden_activation: Activation::Tanh,
        ..algos::EpisodicConfig::default()
    }
}

/// Small BBRL-PPO settings for the bandit: faster learning rates than the tables' so
/// that tests finish in seconds.
pub fn bandit_bbrl_ppo() -> BbrlPpoConfig {
    BbrlPpoConfig {
        episodic: bandit_episodic(),
        critic_clip: 0.0,
        ..BbrlPpoConfig::default()
    }
}

/// Small PPO settings for the point mass.
pub fn point_mass_ppo() -> PpoConfig {
    PpoConfig {
        number_samples: 1280,
        num_envs: 16,
        epochs: 10,
        number_minibatches: 8,
        epochs_critic: 10,
        hidden_layers_policy: vec![32, 32],
        hidden_layers_critic: vec![32, 32],
        learning_rate: 1e-3,
        lr_critic: 1e-3,
        initial_std: 0.5,
        ..PpoConfig::default()
    }
}

/// Asserts that two runs produced the same deterministic metrics, bit for bit.
pub fn assert_same_curve(a: &[IterationRecord], b: &[IterationRecord]) {
    assert_eq!(a.len(), b.len(), "different number of records");
    for (x, y) in a.iter().zip(b) {
        assert_eq!(x.iteration, y.iteration);
        let (ex, ey) = (x.deterministic_entries(), y.deterministic_entries());
        assert_eq!(
            ex.len(),
            ey.len(),
            "iteration {}: different metric sets",
            x.iteration
        );
        for ((nx, vx), (ny, vy)) in ex.iter().zip(&ey) {
            assert_eq!(nx, ny);
            assert!(
                vx.to_bits() == vy.to_bits(),
                "iteration {}: {nx} differs: {vx} vs {vy}",
                x.iteration
            );
        }
    }
}

/// Wraps a config for the trainer.
pub fn bbrl_ppo(c: BbrlPpoConfig) -> AlgoConfig {
    AlgoConfig::BbrlPpo(c)
}

/// Small BBRL-TRPL settings for the bandit: bounds ten times the reacher's so that
/// tests finish in seconds.
pub fn bandit_bbrl_trpl() -> algos::BbrlTrplConfig {
    algos::BbrlTrplConfig {
        episodic: bandit_episodic(),
        epsilon_mean: 0.05,
        epsilon_cov: 0.005,
        trust_region_loss_weight: 10.0,
        ..algos::BbrlTrplConfig::default()
    }
}
