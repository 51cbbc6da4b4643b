//! Smoke runs on the real box-pushing task (MuJoCo): three iterations of each algorithm
//! with a small batch, and the thread-count independence of a BBRL-TRPL run.

mod common;

use algos::metrics::names;
use algos::{
    AlgoConfig, BbrlPpoConfig, BbrlTrplConfig, EpisodicConfig, IterationRecord, PpoConfig, Task,
    Trainer, TrainerOptions, VecSink,
};
use common::*;

const ITERATIONS: u64 = 3;
/// Episodes per BBRL iteration in the smoke runs (the paper: 160).
const EPISODES: usize = 16;
/// Environment copies of the PPO smoke run (one 100-step episode each per iteration).
const COPIES: usize = 16;
const EPISODE_STEPS: u64 = 100;

fn bbrl_task(threads: usize) -> Task {
    Task::Episodic(
        envs::make_episodic("box_pushing_dense_bb", threads).expect("box pushing black-box task"),
    )
}

fn run(cfg: AlgoConfig, task: Task) -> Vec<IterationRecord> {
    let mut t = Trainer::new(cfg, task, 42, TrainerOptions::default()).unwrap();
    let mut sink = VecSink::default();
    t.run_until(ITERATIONS, &mut sink).unwrap();
    sink.records
}

fn check_records(recs: &[IterationRecord], steps_per_iteration: u64) {
    assert_eq!(recs.len(), ITERATIONS as usize);
    for r in recs {
        for (name, v) in &r.entries {
            assert!(
                v.is_finite(),
                "{} iteration {}: {name} = {v}",
                r.algorithm,
                r.iteration
            );
        }
        let rate = r.get(names::SUCCESS_RATE).unwrap();
        assert!((0.0..=1.0).contains(&rate));
        assert!(
            r.entries
                .iter()
                .any(|(n, _)| n.starts_with(names::TASK_PREFIX)),
            "task metrics missing"
        );
    }
    let last = recs.last().unwrap();
    assert_eq!(
        last.get(names::ENV_STEPS).unwrap() as u64,
        ITERATIONS * steps_per_iteration,
        "{}",
        last.algorithm
    );
}

fn small_episodic() -> EpisodicConfig {
    EpisodicConfig {
        number_samples: EPISODES,
        epochs: 20,
        epochs_critic: 20,
        ..Default::default()
    }
}

#[test]
fn bbrl_trpl_runs_on_box_pushing_identically_with_one_and_two_threads() {
    let cfg = AlgoConfig::BbrlTrpl(BbrlTrplConfig {
        episodic: small_episodic(),
        ..Default::default()
    });
    let one = run(cfg.clone(), bbrl_task(1));
    let two = run(cfg, bbrl_task(2));
    check_records(&one, EPISODES as u64 * EPISODE_STEPS);
    assert_same_curve(&one, &two);
}

#[test]
fn bbrl_ppo_runs_on_box_pushing() {
    let cfg = AlgoConfig::BbrlPpo(BbrlPpoConfig {
        episodic: small_episodic(),
        ..Default::default()
    });
    check_records(&run(cfg, bbrl_task(0)), EPISODES as u64 * EPISODE_STEPS);
}

#[test]
fn ppo_runs_on_box_pushing() {
    let cfg = PpoConfig {
        number_samples: COPIES * EPISODE_STEPS as usize,
        num_envs: COPIES,
        number_minibatches: 4,
        epochs: 2,
        epochs_critic: 2,
        ..Default::default()
    };
    let task =
        Task::Step(envs::make_vec_env("box_pushing_dense", COPIES).expect("box pushing step task"));
    check_records(
        &run(AlgoConfig::Ppo(cfg), task),
        (COPIES as u64) * EPISODE_STEPS,
    );
}
