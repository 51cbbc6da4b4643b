//! BBRL-TRPL on the contextual quadratic bandit: learning and the trust-region bounds.

mod common;

use algos::bbrl_trpl::{BOUND_COV, BOUND_MEAN_MAX};
use algos::metrics::names;
use algos::policy::CovarianceKind;
use algos::testing::QuadraticBandit;
use algos::{
    AlgoConfig, BbrlTrplConfig, EpisodicConfig, ProjectionKind, Task, Trainer, TrainerOptions,
    VecSink,
};
use common::*;

const CONTEXT_DIM: usize = 2;
const NUM_PARAMS: usize = 3;
const PROBLEM_SEED: u64 = 17;
const EVAL_EPISODES: usize = 256;
const EVAL_SEED: u64 = 1234;
/// Relative slack on the bounds: the projection solves in f64, its output is rounded to
/// the networks' f32 and the divergences are recomputed from the rounded values.
const BOUND_REL_TOL: f64 = 1e-3;

fn bandit() -> Box<QuadraticBandit> {
    Box::new(QuadraticBandit::new(CONTEXT_DIM, NUM_PARAMS, PROBLEM_SEED))
}

fn run(cfg: BbrlTrplConfig, iterations: u64, seed: u64) -> (Trainer, VecSink) {
    let mut t = Trainer::new(
        AlgoConfig::BbrlTrpl(cfg),
        Task::Episodic(bandit()),
        seed,
        TrainerOptions::default(),
    )
    .unwrap();
    let mut sink = VecSink::default();
    t.run_until(iterations, &mut sink).unwrap();
    (t, sink)
}

fn assert_bounds(sink: &VecSink, cfg: &BbrlTrplConfig, what: &str) {
    let (mut worst_mean, mut worst_cov) = (0.0f64, 0.0f64);
    for r in &sink.records {
        let m = r.get(BOUND_MEAN_MAX).unwrap();
        let c = r.get(BOUND_COV).unwrap();
        worst_mean = worst_mean.max(m / cfg.epsilon_mean);
        worst_cov = worst_cov.max(c / cfg.epsilon_cov);
        assert!(
            m <= cfg.epsilon_mean * (1.0 + BOUND_REL_TOL)
                && c <= cfg.epsilon_cov * (1.0 + BOUND_REL_TOL),
            "{what}, iteration {}: mean part {m} (ε_μ {}), covariance part {c} (ε_Σ {})",
            r.iteration,
            cfg.epsilon_mean,
            cfg.epsilon_cov
        );
        if cfg.projection == ProjectionKind::Kl {
            // The KL numbers are the same quantity, computed independently in this crate.
            let km = r.get(names::KL_MEAN_PROJECTED_MAX).unwrap();
            let kc = r.get(names::KL_COV_PROJECTED).unwrap();
            assert!(
                km <= cfg.epsilon_mean * (1.0 + BOUND_REL_TOL),
                "{what}: KL mean {km}"
            );
            assert!(
                kc <= cfg.epsilon_cov * (1.0 + BOUND_REL_TOL),
                "{what}: KL cov {kc}"
            );
        }
    }
    eprintln!("{what}: largest bound use mean {worst_mean:.4}, cov {worst_cov:.4}");
}

/// Iterations of the learning test.
const LEARN_ITERATIONS: u64 = 40;
/// The mean policy's squared error must fall to this fraction of its initial value.
const LEARN_RATIO: f64 = 0.05;

#[test]
fn bbrl_trpl_learns_the_quadratic_bandit_inside_the_bounds() {
    let cfg = bandit_bbrl_trpl();
    let mut t = Trainer::new(
        AlgoConfig::BbrlTrpl(cfg.clone()),
        Task::Episodic(bandit()),
        3,
        TrainerOptions::default(),
    )
    .unwrap();
    let before = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let mut sink = VecSink::default();
    t.run_until(LEARN_ITERATIONS, &mut sink).unwrap();
    let after = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let first = sink.records[0].get(names::MEAN_RETURN).unwrap();
    let last = sink
        .records
        .last()
        .unwrap()
        .get(names::MEAN_RETURN)
        .unwrap();
    eprintln!(
        "eval return {:.4} -> {:.4}, training return {first:.4} -> {last:.4}",
        before.mean_return, after.mean_return
    );
    assert_bounds(&sink, &cfg, "kl/diag");
    assert!(
        after.mean_return > LEARN_RATIO * before.mean_return,
        "mean-policy return {} did not reach {LEARN_RATIO} × the initial {}",
        after.mean_return,
        before.mean_return
    );
}

/// Iterations of the bound tests of the other projections.
const BOUND_ITERATIONS: u64 = 6;

#[test]
fn every_projection_keeps_every_context_inside_its_bounds() {
    let cases = [
        (ProjectionKind::Kl, CovarianceKind::Full),
        (ProjectionKind::W2, CovarianceKind::Diagonal),
        (ProjectionKind::W2Prec, CovarianceKind::Diagonal),
        (ProjectionKind::Frobenius, CovarianceKind::Diagonal),
        (ProjectionKind::W2, CovarianceKind::Full),
        (ProjectionKind::Frobenius, CovarianceKind::Full),
    ];
    for (projection, covariance) in cases {
        let cfg = BbrlTrplConfig {
            projection,
            episodic: EpisodicConfig {
                covariance,
                epochs: 40,
                epochs_critic: 20,
                ..bandit_bbrl_trpl().episodic
            },
            ..bandit_bbrl_trpl()
        };
        let (_, sink) = run(cfg.clone(), BOUND_ITERATIONS, 5);
        assert_bounds(&sink, &cfg, &format!("{projection:?}/{covariance:?}"));
    }
}

/// Agreement of the policy's covariance after the reset with the projected covariance
/// (round trip of f32 values through the softplus parametrisation), relative to ε_Σ.
const RESET_TOL: f64 = 1e-3;

#[test]
fn covariance_parameter_is_reset_to_the_projected_covariance() {
    use algos::bbrl_trpl::BbrlTrpl;
    // A learning rate large enough that the network's own covariance leaves the region.
    let base = bandit_bbrl_trpl();
    let cfg = BbrlTrplConfig {
        episodic: EpisodicConfig {
            learning_rate: 1e-2,
            ..base.episodic.clone()
        },
        ..base
    };
    let env = QuadraticBandit::new(CONTEXT_DIM, NUM_PARAMS, PROBLEM_SEED);
    let mut learner = BbrlTrpl::new(cfg.clone(), CONTEXT_DIM, NUM_PARAMS, 2).unwrap();
    for _ in 0..3 {
        let old = learner.policy().scale().to_host();
        let rec = learner.run_iteration(&env).unwrap();
        let now = learner.policy().scale().to_host();
        let kl_now = old.kl_cov_part(&now);
        let kl_projected = rec.get(names::KL_COV_PROJECTED).unwrap();
        let kl_network = rec.get(names::KL_COV).unwrap();
        eprintln!(
            "iteration {}: network {kl_network:.3e}, projected {kl_projected:.3e}, after reset {kl_now:.3e}",
            rec.iteration
        );
        assert!(
            (kl_now - kl_projected).abs() <= RESET_TOL * cfg.epsilon_cov,
            "iteration {}: covariance after the reset has KL {kl_now}, the projection {kl_projected}",
            rec.iteration
        );
        assert!(
            kl_now <= cfg.epsilon_cov * (1.0 + BOUND_REL_TOL),
            "iteration {}: {kl_now}",
            rec.iteration
        );
        // The setting really exercises the reset: the network alone leaves the region.
        assert!(
            kl_network > cfg.epsilon_cov,
            "iteration {}: network KL {kl_network}",
            rec.iteration
        );
    }
}
