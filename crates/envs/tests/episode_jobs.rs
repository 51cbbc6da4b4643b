//! `EpisodeJob::batch` gives exactly the job lists its four users built by hand: the
//! paired bench's initial-policy batch, the traced-episode test of `tests/blackbox.rs`,
//! and the black-box batches of the `envs` and `metaworld` benches. Each user's recipe
//! (tasks, seeds, random stream, distribution) is written twice here, once as the loop
//! it replaced and once through `batch`; both must be equal job by job, and their hash
//! (seeds, contexts and parameters, floats to 12 significant digits) must equal the
//! value recorded from the loops.

use envs::rng::{TaskRng, uniform};
use envs::{EpisodeJob, EpisodicBatchEnv};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// FNV-1a (64 bit) of the job list: per job its seed, context and parameters, each float
/// formatted with 12 significant digits.
fn hash(jobs: &[EpisodeJob]) -> u64 {
    let mut text = String::new();
    for j in jobs {
        text.push_str(&j.seed.to_string());
        for list in [&j.context, &j.params] {
            text.push(';');
            for x in list {
                text.push_str(&format!("{x:.11e},"));
            }
        }
        text.push('\n');
    }
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn env(name: &str) -> Box<dyn EpisodicBatchEnv> {
    envs::make_episodic(name, 1).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Hashes the jobs of every task in order into one value.
fn combined(per_task: &[(String, u64)]) -> u64 {
    per_task.iter().fold(0, |h, (_, x)| {
        h.rotate_left(7) ^ x.wrapping_mul(0x9e37_79b9_7f4a_7c15)
    })
}

/// Checks one recipe on `tasks`: the loop and `batch` agree job by job, and the combined
/// hash is `golden`.
fn check(
    recipe: &str,
    tasks: &[(&str, f64)],
    by_loop: impl Fn(&dyn EpisodicBatchEnv, f64) -> Vec<EpisodeJob>,
    by_batch: impl Fn(&dyn EpisodicBatchEnv, f64) -> Vec<EpisodeJob>,
    golden: u64,
) {
    let mut hashes = Vec::new();
    for &(name, arg) in tasks {
        let env = env(name);
        let a = by_loop(&*env, arg);
        let b = by_batch(&*env, arg);
        assert!(!a.is_empty() && a[0].params.len() == env.num_params());
        assert_eq!(a, b, "{recipe}, {name}: `batch` changed the jobs");
        hashes.push((name.to_string(), hash(&b)));
    }
    let h = combined(&hashes);
    eprintln!("{recipe}: {h:#018x} {hashes:x?}");
    assert_eq!(
        h, golden,
        "{recipe}: the jobs differ from the recorded ones"
    );
}

// The paired bench (`benches/paired.rs`): N(0, std²) per parameter, ChaCha8 seeded 7,
// episode seeds 1000 + k, batch 32.

fn paired_loop(env: &dyn EpisodicBatchEnv, std: f64) -> Vec<EpisodeJob> {
    let batch = 32;
    let seeds: Vec<u64> = (0..batch as u64).map(|k| 1_000 + k).collect();
    let contexts = env.sample_contexts(&seeds).expect("contexts");
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    seeds
        .iter()
        .zip(contexts)
        .map(|(&seed, context)| EpisodeJob {
            seed,
            context,
            params: (0..env.num_params())
                .map(|_| {
                    let z: f64 = StandardNormal.sample(&mut rng);
                    std * z
                })
                .collect(),
        })
        .collect()
}

fn paired_batch(env: &dyn EpisodicBatchEnv, std: f64) -> Vec<EpisodeJob> {
    let batch = 32;
    let seeds: Vec<u64> = (0..batch as u64).map(|k| 1_000 + k).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    EpisodeJob::batch(env, &seeds, |_| {
        let z: f64 = StandardNormal.sample(&mut rng);
        std * z
    })
    .expect("contexts")
}

#[test]
fn the_paired_bench_jobs_are_unchanged() {
    check(
        "paired",
        &[
            ("table_tennis_4d_bb", 1.0),
            ("box_pushing_dense_bb", 1.0),
            ("beer_pong_bb", 0.5),
            ("metaworld_reach_bb", 1.0),
        ],
        paired_loop,
        paired_batch,
        PAIRED,
    );
}

// The traced-episode test (`tests/blackbox.rs`): seeds 11, 12, 13, weights uniform in
// ±0.3 from a task stream seeded 5.

fn traced_loop(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let seeds = [11u64, 12, 13];
    let contexts = env.sample_contexts(&seeds).unwrap();
    let mut rng = TaskRng::seed_from_u64(5);
    seeds
        .iter()
        .zip(contexts)
        .map(|(&seed, context)| EpisodeJob {
            seed,
            context,
            params: (0..env.num_params())
                .map(|_| uniform(&mut rng, -0.3, 0.3))
                .collect(),
        })
        .collect()
}

fn traced_batch(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let mut rng = TaskRng::seed_from_u64(5);
    EpisodeJob::batch(env, &[11, 12, 13], |_| uniform(&mut rng, -0.3, 0.3)).unwrap()
}

#[test]
fn the_traced_test_jobs_are_unchanged() {
    check(
        "traced",
        &[
            ("reacher5d_dense_bb", 0.0),
            ("beer_pong_bb", 0.0),
            ("hopper_jump_bb", 0.0),
            ("metaworld_reach_bb", 0.0),
        ],
        traced_loop,
        traced_batch,
        TRACED,
    );
}

// The `envs` bench (`benches/envs.rs`): 16 jobs, seeds 0..16, learned times uniform
// within the primitive's bounds, weights uniform in ±0.5, task stream seeded 2.

fn envs_bench_bounds(env: &dyn EpisodicBatchEnv) -> (Vec<f64>, Vec<f64>) {
    let mp = envs::default_black_box(&envs::default_config(env.name()).unwrap())
        .mp
        .build()
        .unwrap();
    mp.param_bounds()
}

fn envs_bench_loop(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let batch = 16;
    let seeds: Vec<u64> = (0..batch as u64).collect();
    let contexts = env.sample_contexts(&seeds).unwrap();
    let (lo, hi) = envs_bench_bounds(env);
    let mut rng = TaskRng::seed_from_u64(2);
    seeds
        .iter()
        .zip(contexts)
        .map(|(&seed, context)| EpisodeJob {
            seed,
            context,
            params: (0..env.num_params())
                .map(|k| {
                    if lo[k].is_finite() && hi[k].is_finite() {
                        uniform(&mut rng, lo[k], hi[k])
                    } else {
                        uniform(&mut rng, -0.5, 0.5)
                    }
                })
                .collect(),
        })
        .collect()
}

fn envs_bench_batch(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let batch = 16;
    let seeds: Vec<u64> = (0..batch as u64).collect();
    let (lo, hi) = envs_bench_bounds(env);
    let mut rng = TaskRng::seed_from_u64(2);
    EpisodeJob::batch(env, &seeds, |k| {
        if lo[k].is_finite() && hi[k].is_finite() {
            uniform(&mut rng, lo[k], hi[k])
        } else {
            uniform(&mut rng, -0.5, 0.5)
        }
    })
    .unwrap()
}

#[test]
fn the_envs_bench_jobs_are_unchanged() {
    check(
        "envs bench",
        &[
            ("box_pushing_dense_bb", 0.0),
            ("reacher5d_sparse_bb", 0.0),
            ("hopper_jump_bb", 0.0),
            ("beer_pong_bb", 0.0),
            ("table_tennis_4d_bb", 0.0),
        ],
        envs_bench_loop,
        envs_bench_batch,
        ENVS_BENCH,
    );
}

// The Meta-World bench (`benches/metaworld.rs`): 16 jobs, seeds 0..16, weights uniform
// in ±5 from a task stream seeded 9.

fn metaworld_bench_loop(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let batch = 16;
    let seeds: Vec<u64> = (0..batch as u64).collect();
    let contexts = env.sample_contexts(&seeds).unwrap();
    let mut rng = TaskRng::seed_from_u64(9);
    seeds
        .iter()
        .zip(contexts)
        .map(|(&seed, context)| EpisodeJob {
            seed,
            context,
            params: (0..env.num_params())
                .map(|_| uniform(&mut rng, -5.0, 5.0))
                .collect(),
        })
        .collect()
}

fn metaworld_bench_batch(env: &dyn EpisodicBatchEnv, _: f64) -> Vec<EpisodeJob> {
    let batch = 16;
    let seeds: Vec<u64> = (0..batch as u64).collect();
    let mut rng = TaskRng::seed_from_u64(9);
    EpisodeJob::batch(env, &seeds, |_| uniform(&mut rng, -5.0, 5.0)).unwrap()
}

#[test]
fn the_metaworld_bench_jobs_are_unchanged() {
    check(
        "metaworld bench",
        &[
            ("metaworld_reach_bb", 0.0),
            ("metaworld_push_bb", 0.0),
            ("metaworld_door_open_bb", 0.0),
            ("metaworld_peg_insert_side_bb", 0.0),
        ],
        metaworld_bench_loop,
        metaworld_bench_batch,
        METAWORLD_BENCH,
    );
}

#[test]
fn a_batch_draws_job_after_job_and_keeps_the_seed_order() {
    let env = env("reacher5d_dense_bb");
    let n = env.num_params();
    let mut calls = Vec::new();
    let mut count = 0.0;
    let jobs = EpisodeJob::batch(&*env, &[5, 3, 9], |k| {
        calls.push(k);
        count += 1.0;
        count
    })
    .unwrap();
    assert_eq!(jobs.iter().map(|j| j.seed).collect::<Vec<_>>(), [5, 3, 9]);
    let expected_calls: Vec<usize> = (0..3).flat_map(|_| 0..n).collect();
    assert_eq!(calls, expected_calls);
    for (j, job) in jobs.iter().enumerate() {
        let want: Vec<f64> = (1..=n).map(|i| (j * n + i) as f64).collect();
        assert_eq!(job.params, want, "job {j}");
        assert_eq!(job.context, env.sample_contexts(&[job.seed]).unwrap()[0]);
    }
    assert!(EpisodeJob::batch(&*env, &[], |_| 0.0).unwrap().is_empty());
}

// Recorded from the hand-written loops (the `*_loop` functions above, the code the four
// users ran before `batch`).
/// The paired bench's jobs.
const PAIRED: u64 = 0xfb55_a3c4_9bb0_1357;
/// The traced-episode test's jobs.
const TRACED: u64 = 0x6212_3e11_1a41_dd9a;
/// The `envs` bench's jobs.
const ENVS_BENCH: u64 = 0x1bf6_546a_0944_bb9f;
/// The Meta-World bench's jobs.
const METAWORLD_BENCH: u64 = 0xe753_61bb_4cb1_c532;
