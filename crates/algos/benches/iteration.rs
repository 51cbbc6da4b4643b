//! Time per iteration on box pushing (the paper's Table 2 settings).
//!
//! - `bbrl_trpl/sampling/<n>_cores`: 160 black-box episodes with the initial policy.
//! - `bbrl_trpl/update/<n>_cores`: critic fit (100 epochs) + 100 policy epochs with the
//!   KL projection and backward + the final projection and covariance reset, on a fixed
//!   batch of 160 episodes.
//! - `bbrl_ppo/update/<n>_cores`: the same for BBRL-PPO's clipped surrogate.
//! - `ppo/iteration/<n>_cores`: one PPO iteration, 16000 steps (160 copies × 100), 10
//!   epochs × 40 minibatches for policy and critic; the sampling/update split of the
//!   measured iterations is printed to stderr.
//!
//! - `ndp/iteration/<n>_cores`: one NDP iteration with Table 2's NDP column
//!   (`NdpConfig::default()`: 16000 steps = 160 copies × 100, 3200 segments of 5 steps,
//!   10 epochs × 40 segment minibatches for policy and critic, [256, 256]).
//!
//! `<n>_cores` runs everything inside a rayon pool of n threads and gives the black-box
//! executor n threads.

use std::hint::black_box;

use algos::bbrl_ppo::BbrlPpo;
use algos::bbrl_trpl::BbrlTrpl;
use algos::metrics::names;
use algos::ndp::Ndp;
use algos::ppo::Ppo;
use algos::{BbrlPpoConfig, BbrlTrplConfig, NdpConfig, PpoConfig};
use criterion::{BatchSize, Criterion, criterion_main};

const BB_TASK: &str = "box_pushing_dense_bb";
const STEP_TASK: &str = "box_pushing_dense";
const THREADS: [usize; 2] = [1, 2];

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

fn bbrl(c: &mut Criterion) {
    let mut group = c.benchmark_group("bbrl_trpl");
    group.sample_size(10);
    for threads in THREADS {
        let pool = pool(threads);
        let env = envs::make_episodic(BB_TASK, threads).expect("box pushing");
        let learner = BbrlTrpl::new(
            BbrlTrplConfig::default(),
            env.context_dim(),
            env.num_params(),
            0,
        )
        .unwrap();
        let batch = pool.install(|| learner.sample_batch(env.as_ref())).unwrap();
        group.bench_function(format!("sampling/{threads}_cores"), |b| {
            b.iter(|| pool.install(|| black_box(learner.sample_batch(env.as_ref()).unwrap())))
        });
        group.bench_function(format!("update/{threads}_cores"), |b| {
            b.iter_batched(
                || (learner.clone(), batch.clone()),
                |(mut l, bt)| pool.install(|| black_box(l.update(bt).unwrap())),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();

    let mut group = c.benchmark_group("bbrl_ppo");
    group.sample_size(10);
    for threads in THREADS {
        let pool = pool(threads);
        let env = envs::make_episodic(BB_TASK, threads).expect("box pushing");
        let learner = BbrlPpo::new(
            BbrlPpoConfig::default(),
            env.context_dim(),
            env.num_params(),
            0,
        )
        .unwrap();
        let batch = pool.install(|| learner.sample_batch(env.as_ref())).unwrap();
        group.bench_function(format!("update/{threads}_cores"), |b| {
            b.iter_batched(
                || (learner.clone(), batch.clone()),
                |(mut l, bt)| pool.install(|| black_box(l.update(bt).unwrap())),
                BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

fn ppo(c: &mut Criterion) {
    let mut group = c.benchmark_group("ppo");
    group.sample_size(10);
    let cfg = PpoConfig::default();
    for threads in THREADS {
        let pool = pool(threads);
        let mut env = envs::make_vec_env(STEP_TASK, cfg.num_envs).expect("box pushing");
        let (od, ad) = (env.spec().obs_dim, env.spec().act_dim);
        let learner = Ppo::new(cfg.clone(), od, ad, 0).unwrap();
        let mut split = Vec::new();
        group.bench_function(format!("iteration/{threads}_cores"), |b| {
            b.iter_batched(
                || learner.clone(),
                |mut l| {
                    let rec = pool.install(|| l.run_iteration(env.as_mut()).unwrap());
                    split.push((
                        rec.get(names::TIME_SAMPLING).unwrap(),
                        rec.get(names::TIME_UPDATE).unwrap() + rec.get(names::TIME_CRITIC).unwrap(),
                    ));
                    black_box(rec)
                },
                BatchSize::LargeInput,
            )
        });
        let n = split.len() as f64;
        let (s, u) = split.iter().fold((0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1));
        eprintln!(
            "ppo/{threads}_cores: {} iterations, mean sampling {:.3} s, mean update (policy + critic) {:.3} s",
            split.len(),
            s / n,
            u / n
        );
    }
    group.finish();
}

fn ndp(c: &mut Criterion) {
    let mut group = c.benchmark_group("ndp");
    group.sample_size(10);
    let cfg = NdpConfig::default();
    for threads in THREADS {
        let pool = pool(threads);
        let mut env = envs::make_vec_env(STEP_TASK, cfg.ppo.num_envs).expect("box pushing");
        let (od, ad, dt) = (env.spec().obs_dim, env.spec().act_dim, env.spec().dt);
        let controller = env.controller().expect("box pushing has a controller");
        let learner = Ndp::new(cfg.clone(), od, ad, controller, dt, 0).unwrap();
        let mut split = Vec::new();
        group.bench_function(format!("iteration/{threads}_cores"), |b| {
            b.iter_batched(
                || learner.clone(),
                |mut l| {
                    let rec = pool.install(|| l.run_iteration(env.as_mut()).unwrap());
                    split.push((
                        rec.get(names::TIME_SAMPLING).unwrap(),
                        rec.get(names::TIME_UPDATE).unwrap(),
                        rec.get(names::TIME_CRITIC).unwrap(),
                    ));
                    black_box(rec)
                },
                BatchSize::LargeInput,
            )
        });
        let n = split.len() as f64;
        let (s, u, cr) = split
            .iter()
            .fold((0.0, 0.0, 0.0), |a, x| (a.0 + x.0, a.1 + x.1, a.2 + x.2));
        eprintln!(
            "ndp/{threads}_cores: {} iterations, mean sampling {:.3} s, policy update {:.3} s, critic {:.3} s",
            split.len(),
            s / n,
            u / n,
            cr / n
        );
    }
    group.finish();
}

// The macro's generated function has no doc comment.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(benches, super::bbrl, super::ppo, super::ndp);
}
criterion_main!(group::benches);
