//! BBRL-PPO on the contextual quadratic bandit: learning, determinism, resume, guards.

mod common;

use algos::testing::QuadraticBandit;
use algos::{Task, Trainer, TrainerOptions, VecSink};
use common::*;

const CONTEXT_DIM: usize = 2;
const NUM_PARAMS: usize = 3;
const PROBLEM_SEED: u64 = 17;
const EVAL_EPISODES: usize = 256;
const EVAL_SEED: u64 = 1234;

fn bandit() -> Box<QuadraticBandit> {
    Box::new(QuadraticBandit::new(CONTEXT_DIM, NUM_PARAMS, PROBLEM_SEED))
}

/// Iterations of the learning test.
const LEARN_ITERATIONS: u64 = 40;
/// The mean policy's squared error must fall to this fraction of its initial value.
const LEARN_RATIO: f64 = 0.05;

#[test]
fn bbrl_ppo_learns_the_quadratic_bandit() {
    let mut t = Trainer::new(
        bbrl_ppo(bandit_bbrl_ppo()),
        Task::Episodic(bandit()),
        3,
        TrainerOptions::default(),
    )
    .unwrap();
    let before = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let mut sink = VecSink::default();
    t.run_until(LEARN_ITERATIONS, &mut sink).unwrap();
    let after = t.eval_mean_policy(EVAL_EPISODES, EVAL_SEED).unwrap();
    let first = sink.records[0].get("charts/mean_return").unwrap();
    let last = sink
        .records
        .last()
        .unwrap()
        .get("charts/mean_return")
        .unwrap();
    eprintln!(
        "eval return {:.4} -> {:.4}, training return {first:.4} -> {last:.4}",
        before.mean_return, after.mean_return
    );
    assert!(
        after.mean_return > LEARN_RATIO * before.mean_return,
        "mean-policy return {} did not reach {LEARN_RATIO} × the initial {}",
        after.mean_return,
        before.mean_return
    );
    assert!(
        last > 0.1 * first,
        "training return went from {first} to {last}"
    );
}
