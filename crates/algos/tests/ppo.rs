//! PPO on the point mass: learning within a bounded number of iterations.

mod common;

use algos::metrics::names;
use algos::testing::PointMass;
use algos::{AlgoConfig, Task, Trainer, TrainerOptions, VecSink};
use common::*;

const EVAL_EPISODES: usize = 64;
const EVAL_SEED: u64 = 99;
/// Iterations of the learning test (1280 steps each).
const LEARN_ITERATIONS: u64 = 30;
/// The mean policy's return (negative summed distance) must shrink to this fraction.
const LEARN_RATIO: f64 = 0.5;

#[test]
fn ppo_learns_to_reach_the_goal() {
    let cfg = point_mass_ppo();
    let task = Task::Step(Box::new(PointMass::new(cfg.num_envs)));
    let mut t = Trainer::new(AlgoConfig::Ppo(cfg), task, 1, TrainerOptions::default()).unwrap();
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
        "eval return {:.3} -> {:.3} (success {:.2} -> {:.2}), training return {first:.3} -> {last:.3}",
        before.mean_return, after.mean_return, before.success_rate, after.success_rate
    );
    assert_eq!(before.episodes, EVAL_EPISODES);
    assert!(
        after.mean_return > LEARN_RATIO * before.mean_return,
        "mean-policy return {} did not reach {LEARN_RATIO} × the initial {}",
        after.mean_return,
        before.mean_return
    );
}
