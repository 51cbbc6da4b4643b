//! The run contract, for every algorithm: same seed → same curve whatever the thread
//! count, checkpoint + resume → the uninterrupted run, non-finite values stop the run
//! after a checkpoint, and bad checkpoints are errors.

mod common;

use std::path::Path;

use algos::checkpoint::CHECKPOINT_FILE;
use algos::testing::{PointMass, QuadraticBandit};
use algos::{AlgoConfig, AlgoError, IterationRecord, Task, Trainer, TrainerOptions, VecSink};
use common::*;

const ITERATIONS: u64 = 3;

fn small_episodic() -> algos::EpisodicConfig {
    algos::EpisodicConfig {
        epochs: 20,
        epochs_critic: 10,
        number_samples: 32,
        ..bandit_episodic()
    }
}

fn small_trpl() -> AlgoConfig {
    AlgoConfig::BbrlTrpl(algos::BbrlTrplConfig {
        episodic: small_episodic(),
        ..bandit_bbrl_trpl()
    })
}

fn small_bbrl_ppo() -> AlgoConfig {
    AlgoConfig::BbrlPpo(algos::BbrlPpoConfig {
        episodic: small_episodic(),
        ..bandit_bbrl_ppo()
    })
}

fn small_ppo() -> AlgoConfig {
    AlgoConfig::Ppo(algos::PpoConfig {
        number_samples: 320,
        epochs: 2,
        epochs_critic: 2,
        number_minibatches: 4,
        ..point_mass_ppo()
    })
}

fn small_ndp() -> AlgoConfig {
    let AlgoConfig::Ppo(ppo) = small_ppo() else {
        unreachable!()
    };
    AlgoConfig::Ndp(algos::NdpConfig {
        ppo,
        weight_scale: 1.0,
        ..algos::NdpConfig::default()
    })
}

fn configs() -> Vec<AlgoConfig> {
    vec![small_ppo(), small_ndp(), small_bbrl_ppo(), small_trpl()]
}

fn task_for(cfg: &AlgoConfig) -> Task {
    match cfg {
        AlgoConfig::Ppo(c) => Task::Step(Box::new(PointMass::new(c.num_envs))),
        AlgoConfig::Ndp(c) => Task::Step(Box::new(PointMass::new(c.ppo.num_envs))),
        _ => Task::Episodic(Box::new(QuadraticBandit::new(2, 3, 17))),
    }
}

fn options(dir: Option<&Path>, every: u64) -> TrainerOptions {
    TrainerOptions {
        checkpoint_dir: dir.map(Path::to_path_buf),
        checkpoint_every: every,
    }
}

fn curve(cfg: &AlgoConfig, seed: u64, threads: usize) -> Vec<IterationRecord> {
    with_threads(threads, || {
        let mut t =
            Trainer::new(cfg.clone(), task_for(cfg), seed, TrainerOptions::default()).unwrap();
        let mut sink = VecSink::default();
        t.run_until(ITERATIONS, &mut sink).unwrap();
        sink.records
    })
}

#[test]
fn same_seed_gives_the_same_curve_with_one_and_two_threads() {
    for cfg in configs() {
        let one = curve(&cfg, 7, 1);
        let two = curve(&cfg, 7, 2);
        assert_same_curve(&one, &two);
        let other = curve(&cfg, 8, 2);
        assert_ne!(
            one[0].get("charts/mean_return"),
            other[0].get("charts/mean_return"),
            "{}: a different seed should change the first iteration",
            cfg.name()
        );
    }
}

#[test]
fn resume_from_iteration_two_continues_bit_identically() {
    for cfg in configs() {
        let name = cfg.name();
        let dir_a = temp_dir(&format!("resume-a-{name}"));
        let dir_b = temp_dir(&format!("resume-b-{name}"));
        // Uninterrupted.
        let mut a =
            Trainer::new(cfg.clone(), task_for(&cfg), 11, options(Some(&dir_a), 0)).unwrap();
        let mut sink_a = VecSink::default();
        a.run_until(ITERATIONS, &mut sink_a).unwrap();
        a.save_checkpoint().unwrap();
        // Interrupted after iteration 2 (checkpoint every 2), resumed in a new trainer.
        let mut b =
            Trainer::new(cfg.clone(), task_for(&cfg), 11, options(Some(&dir_b), 2)).unwrap();
        let mut sink_b = VecSink::default();
        b.run_until(2, &mut sink_b).unwrap();
        drop(b);
        let mut b =
            Trainer::resume(cfg.clone(), task_for(&cfg), 11, options(Some(&dir_b), 2)).unwrap();
        assert_eq!(b.iteration(), 2, "{name}");
        b.run_until(ITERATIONS, &mut sink_b).unwrap();
        b.save_checkpoint().unwrap();
        assert_same_curve(&sink_a.records, &sink_b.records);
        let bytes_a = std::fs::read(dir_a.join(CHECKPOINT_FILE)).unwrap();
        let bytes_b = std::fs::read(dir_b.join(CHECKPOINT_FILE)).unwrap();
        assert!(
            bytes_a == bytes_b,
            "{name}: final states differ after resume"
        );
        let _ = std::fs::remove_dir_all(&dir_a);
        let _ = std::fs::remove_dir_all(&dir_b);
    }
}

fn poisoned_run(cfg: AlgoConfig, value: f64, tag: &str) -> (AlgoError, std::path::PathBuf) {
    let dir = temp_dir(tag);
    let task = Task::Episodic(Box::new(QuadraticBandit::new(2, 3, 17).poisoned(2, value)));
    let mut t = Trainer::new(cfg, task, 5, options(Some(&dir), 0)).unwrap();
    let mut sink = VecSink::default();
    let err = t.run_until(ITERATIONS, &mut sink).unwrap_err();
    assert_eq!(
        sink.records.len(),
        2,
        "{tag}: the first two iterations are recorded"
    );
    assert_eq!(
        t.iteration(),
        2,
        "{tag}: the trainer is rolled back to the last good state"
    );
    (err, dir)
}

#[test]
fn non_finite_values_stop_the_run_after_writing_the_last_good_checkpoint() {
    for cfg in [small_bbrl_ppo(), small_trpl()] {
        let name = cfg.name();
        // A NaN return is caught at sampling time.
        let (err, dir) = poisoned_run(cfg.clone(), f64::NAN, &format!("nan-{name}"));
        match &err {
            AlgoError::NonFinite {
                iteration: 3,
                quantity,
            } => assert_eq!(quantity, "return of episode 0"),
            e => panic!("{name}: unexpected error {e}"),
        }
        assert!(err.to_string().contains("iteration 3"), "{err}");
        let resumed =
            Trainer::resume(cfg.clone(), task_for(&cfg), 5, options(Some(&dir), 0)).unwrap();
        assert_eq!(
            resumed.iteration(),
            2,
            "{name}: checkpoint of the last good iteration"
        );
        let _ = std::fs::remove_dir_all(&dir);

        // A finite but huge return overflows the f32 critic loss.
        let (err, dir) = poisoned_run(cfg.clone(), 1e30, &format!("inf-{name}"));
        assert!(
            matches!(&err, AlgoError::NonFinite { iteration: 3, quantity } if quantity == "losses/critic"),
            "{name}: unexpected error {err}"
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}

#[test]
fn corrupt_foreign_or_missing_checkpoints_are_errors() {
    let cfg = small_trpl();
    let dir = temp_dir("corrupt");
    let mut t = Trainer::new(cfg.clone(), task_for(&cfg), 5, options(Some(&dir), 1)).unwrap();
    t.run_iteration(&mut VecSink::default()).unwrap();
    let path = dir.join(CHECKPOINT_FILE);
    let good = std::fs::read(&path).unwrap();

    let resume = |cfg: AlgoConfig, seed: u64| {
        Trainer::resume(cfg.clone(), task_for(&cfg), seed, options(Some(&dir), 1))
    };

    // Another learning rate.
    let AlgoConfig::BbrlTrpl(c) = &cfg else {
        unreachable!()
    };
    let other = AlgoConfig::BbrlTrpl(algos::BbrlTrplConfig {
        episodic: algos::EpisodicConfig {
            learning_rate: c.episodic.learning_rate * 2.0,
            ..c.episodic.clone()
        },
        ..c.clone()
    });
    match resume(other, 5) {
        Err(AlgoError::CheckpointMismatch { field, .. }) => {
            assert_eq!(field, "config.bbrl_trpl.episodic.learning_rate")
        }
        Err(e) => panic!("unexpected error {e}"),
        Ok(_) => panic!("a different configuration was accepted"),
    }
    // Another seed, another algorithm.
    assert!(
        matches!(resume(cfg.clone(), 6), Err(AlgoError::CheckpointMismatch { field, .. }) if field == "seed")
    );
    assert!(
        matches!(resume(small_bbrl_ppo(), 5), Err(AlgoError::CheckpointMismatch { field, .. }) if field == "algorithm")
    );
    // Damaged bytes, truncation, a newer format.
    let mut bad = good.clone();
    bad[good.len() / 2] ^= 1;
    std::fs::write(&path, &bad).unwrap();
    assert!(matches!(
        resume(cfg.clone(), 5),
        Err(AlgoError::CheckpointCorrupt { .. })
    ));
    std::fs::write(&path, &good[..good.len() - 3]).unwrap();
    assert!(matches!(
        resume(cfg.clone(), 5),
        Err(AlgoError::CheckpointCorrupt { .. })
    ));
    let mut newer = good.clone();
    newer[8] = 99;
    std::fs::write(&path, &newer).unwrap();
    assert!(matches!(
        resume(cfg.clone(), 5),
        Err(AlgoError::CheckpointVersion { found: 99, .. })
    ));
    // Intact again: loads.
    std::fs::write(&path, &good).unwrap();
    assert_eq!(resume(cfg.clone(), 5).unwrap().iteration(), 1);
    // Nothing there.
    std::fs::remove_file(&path).unwrap();
    assert!(matches!(
        resume(cfg.clone(), 5),
        Err(AlgoError::NoCheckpoint { .. })
    ));
    // new_or_resume starts fresh then.
    let fresh =
        Trainer::new_or_resume(cfg.clone(), task_for(&cfg), 5, options(Some(&dir), 1)).unwrap();
    assert_eq!(fresh.iteration(), 0);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn algorithms_refuse_the_other_kind_of_task() {
    let err = Trainer::new(
        small_ppo(),
        task_for(&small_trpl()),
        1,
        TrainerOptions::default(),
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            AlgoError::WrongTaskKind {
                algorithm: "ppo",
                ..
            }
        ),
        "{err}"
    );
    let err = Trainer::new(
        small_trpl(),
        task_for(&small_ppo()),
        1,
        TrainerOptions::default(),
    )
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            AlgoError::WrongTaskKind {
                algorithm: "bbrl_trpl",
                ..
            }
        ),
        "{err}"
    );
    // PPO's number of copies must match the environment's.
    let err = Trainer::new(
        small_ppo(),
        Task::Step(Box::new(PointMass::new(3))),
        1,
        TrainerOptions::default(),
    )
    .and_then(|mut t| t.run_iteration(&mut VecSink::default()))
    .err()
    .unwrap();
    assert!(
        matches!(
            err,
            AlgoError::DimensionMismatch {
                what: "number of environment copies",
                expected: 16,
                got: 3
            }
        ),
        "{err}"
    );
}
