//! BBRL-TRPL from `algos` learns the user-defined reaching task: the mean return of the
//! last iteration beats the first by a margin, and the mean policy ends closer to its goals.

use algos::metrics::names;
use algos::{
    AlgoConfig, BbrlTrplConfig, EpisodicBatchEnv, EpisodicConfig, Task, Trainer, TrainerOptions,
    VecSink,
};
use downstream_reaching_task::Reaching;

/// Training iterations (a few seconds in the test profile).
const ITERATIONS: u64 = 12;
/// How much the last iteration's mean return must exceed the first's (the return is a
/// negative distance in metres, so this is 20 cm closer on average).
const MARGIN: f64 = 0.2;
/// Episodes of the mean-policy evaluations.
const EVAL_EPISODES: usize = 64;

#[test]
fn bbrl_trpl_learns_to_reach() {
    let task = Reaching::new().expect("valid primitive");
    assert_eq!(task.num_params(), 4);
    let config = BbrlTrplConfig {
        episodic: EpisodicConfig {
            number_samples: 48,
            epochs: 30,
            learning_rate: 3e-3,
            use_critic: false,
            hidden_layers_policy: vec![16],
            initial_std: 0.5,
            ..EpisodicConfig::default()
        },
        epsilon_mean: 0.1,
        epsilon_cov: 0.01,
        trust_region_loss_weight: 10.0,
        ..BbrlTrplConfig::default()
    };
    let mut trainer = Trainer::new(
        AlgoConfig::BbrlTrpl(config),
        Task::Episodic(Box::new(task)),
        11,
        TrainerOptions::default(),
    )
    .expect("valid configuration");
    let before = trainer.eval_mean_policy(EVAL_EPISODES, 5).unwrap();
    let mut sink = VecSink::default();
    trainer.run_until(ITERATIONS, &mut sink).unwrap();
    let after = trainer.eval_mean_policy(EVAL_EPISODES, 5).unwrap();

    let ret = |i: usize| sink.records[i].get(names::MEAN_RETURN).unwrap();
    let (first, last) = (ret(0), ret(sink.records.len() - 1));
    eprintln!(
        "training return {first:.4} -> {last:.4}; mean policy {:.4} -> {:.4}, success {:.2} -> {:.2}",
        before.mean_return, after.mean_return, before.success_rate, after.success_rate
    );
    assert_eq!(sink.records.len() as u64, ITERATIONS);
    assert!(
        last > first + MARGIN,
        "the last iteration's mean return {last} does not beat the first {first} by {MARGIN}"
    );
    assert!(
        after.mean_return > before.mean_return + MARGIN,
        "the mean policy's return went from {} to {}",
        before.mean_return,
        after.mean_return
    );
}

/// The task itself: parameters that put the primitive's weights at the goal end near it,
/// zero parameters stay at the origin, and the same job gives the same outcome.
#[test]
fn the_task_rewards_reaching_the_goal() {
    let task = Reaching::new().unwrap();
    let goal = Reaching::goal(3);
    let context = task.sample_contexts(&[3]).unwrap().remove(0);
    assert_eq!(context, goal.to_vec());
    let zero = algos::EpisodeJob {
        seed: 3,
        context: context.clone(),
        params: vec![0.0; task.num_params()],
    };
    // Weights DoF-major: both learned weights of an axis at the goal coordinate.
    let aimed = algos::EpisodeJob {
        params: vec![goal[0], goal[0], goal[1], goal[1]],
        ..zero.clone()
    };
    let out = task.run_episodes(&[zero.clone(), aimed, zero]).unwrap();
    let dist = (goal[0].powi(2) + goal[1].powi(2)).sqrt();
    assert!(
        (out[0].ret + dist).abs() < 1e-9,
        "zero parameters: return {} vs −‖g‖ = {}",
        out[0].ret,
        -dist
    );
    assert!(
        out[1].ret > out[0].ret + 0.5 * dist,
        "aimed {} vs zero {}",
        out[1].ret,
        out[0].ret
    );
    assert_eq!(out[0], out[2]);
}
