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
//! - `ppo_sampling_vs_raw/<n>_cores`: PPO's sampling phase against a raw loop of the
//!   same physics, paired: every measurement runs the sampling phase (160 copies × 99
//!   steps; 99, not 100, so that no copy ends its episode and the final states can be
//!   compared) and then a loop that replays exactly the same controls (action clamp,
//!   gravity term, torque clamp, `mj_step` × frame skip per step, the copies in parallel
//!   on the same pool, no observation, reward, policy or synchronisation per step), in
//!   alternating order. Before measuring, the bench checks that both end in the same
//!   `qpos`/`qvel`, bit for bit. Criterion times the sampling phase; the median and
//!   range over the pairs of `raw time / sampling time` (the sampling's speed as a
//!   fraction of the physics) are printed to stderr.
//!
//! `<n>_cores` runs everything inside a rayon pool of n threads and gives the black-box
//! executor n threads. The matrix products have a pool of their own, sized once per
//! process by `MATMUL_NUM_THREADS` (default: the physical cores, at most 4); the PPO and
//! NDP lines on stderr name it. Compare update times across processes with
//! `MATMUL_NUM_THREADS=1` and `=2` (see docs/algos.md, Benchmarks).

use std::cell::OnceCell;
use std::hint::black_box;
use std::time::{Duration, Instant};

use algos::bbrl_ppo::BbrlPpo;
use algos::bbrl_trpl::BbrlTrpl;
use algos::metrics::names;
use algos::ndp::Ndp;
use algos::ppo::Ppo;
use algos::{BbrlPpoConfig, BbrlTrplConfig, NdpConfig, PpoConfig};
use criterion::{BatchSize, Criterion, criterion_main};
use envs::tasks::box_pushing::{ACTION_SCALE, BoxPushing, BoxPushingConfig, TORQUE_MAX};
use envs::{Env, VecEnv, VecOf};
use rayon::prelude::*;

const BB_TASK: &str = "box_pushing_dense_bb";
const STEP_TASK: &str = "box_pushing_dense";
const THREADS: [usize; 2] = [1, 2];

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .expect("thread pool")
}

/// The matrix products' thread count as configured for this process.
fn gemm_threads() -> String {
    match std::env::var("MATMUL_NUM_THREADS") {
        Ok(v) if !v.is_empty() => v,
        _ => "default".into(),
    }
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
        // Sampled on first use, so that a filter that skips this group costs nothing.
        let batch = OnceCell::new();
        let batch =
            || batch.get_or_init(|| pool.install(|| learner.sample_batch(env.as_ref())).unwrap());
        group.bench_function(format!("sampling/{threads}_cores"), |b| {
            b.iter(|| pool.install(|| black_box(learner.sample_batch(env.as_ref()).unwrap())))
        });
        group.bench_function(format!("update/{threads}_cores"), |b| {
            b.iter_batched(
                || (learner.clone(), batch().clone()),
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
        let batch = OnceCell::new();
        let batch =
            || batch.get_or_init(|| pool.install(|| learner.sample_batch(env.as_ref())).unwrap());
        group.bench_function(format!("update/{threads}_cores"), |b| {
            b.iter_batched(
                || (learner.clone(), batch().clone()),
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
            "ppo/{threads}_cores (MATMUL_NUM_THREADS={}): {} iterations, mean sampling {:.3} s, mean update (policy + critic) {:.3} s",
            gemm_threads(),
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
            "ndp/{threads}_cores (MATMUL_NUM_THREADS={}): {} iterations, mean sampling {:.3} s, policy update {:.3} s, critic {:.3} s",
            gemm_threads(),
            split.len(),
            s / n,
            u / n,
            cr / n
        );
    }
    group.finish();
}

/// Steps per copy of the paired sampling bench (box pushing's episodes have 100).
const PAIRED_STEPS: usize = 99;

/// Replays `actions` (`[step][copy][7]`) on `copies` with nothing but the physics, from
/// the states [`VecEnv::reset_all`] with `seed` gives.
fn raw_replay(copies: &mut [BoxPushing], seed: u64, actions: &[f64], steps: usize) {
    let n = copies.len();
    copies.par_iter_mut().enumerate().for_each(|(k, env)| {
        let mut obs = vec![0.0; env.spec().obs_dim];
        env.seed(envs::rng::derive_seed(seed, k as u64));
        env.reset(&mut obs).expect("reset");
        let fs = env.sim().frame_skip();
        let d = env.sim_mut().data_mut();
        for t in 0..steps {
            let a = &actions[(t * n + k) * 7..(t * n + k + 1) * 7];
            let mut ctrl = [0.0; 7];
            for i in 0..7 {
                ctrl[i] = (ACTION_SCALE * a[i].clamp(-1.0, 1.0) + d.qfrc_bias()[i])
                    .clamp(-TORQUE_MAX[i], TORQUE_MAX[i]);
            }
            d.ctrl_mut().copy_from_slice(&ctrl);
            for _ in 0..fs {
                d.step();
            }
        }
    });
}

/// Panics unless every copy of `env` is in the state of its raw counterpart, bit for bit.
fn assert_same_states(env: &VecOf<BoxPushing>, raw: &[BoxPushing]) {
    for (k, (e, r)) in env.envs().iter().zip(raw).enumerate() {
        let (de, dr) = (e.sim().data(), r.sim().data());
        let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert!(
            bits(de.qpos()) == bits(dr.qpos()) && bits(de.qvel()) == bits(dr.qvel()),
            "copy {k}: the raw loop must simulate exactly what the sampling phase does"
        );
    }
}

fn ppo_sampling_vs_raw(c: &mut Criterion) {
    let mut group = c.benchmark_group("ppo_sampling_vs_raw");
    group.sample_size(10);
    let base = PpoConfig::default();
    let cfg = PpoConfig {
        number_samples: base.num_envs * PAIRED_STEPS,
        ..base
    };
    let task = BoxPushingConfig::default();
    for threads in THREADS {
        let pool = pool(threads);
        let mut env =
            VecOf::<BoxPushing>::new(STEP_TASK, &task, cfg.num_envs).expect("box pushing");
        let mut raw: Vec<BoxPushing> = (0..cfg.num_envs)
            .map(|k| BoxPushing::new(&task, k as u64).expect("box pushing"))
            .collect();
        let (od, ad) = (env.spec().obs_dim, env.spec().act_dim);
        assert_eq!(ad, 7);
        let learner = Ppo::new(cfg.clone(), od, ad, 0).unwrap();

        let mut ratios = Vec::new();
        group.bench_function(format!("{threads}_cores"), |b| {
            let (seed, actions) = pool
                .install(|| learner.clone().sample_actions(&mut env))
                .unwrap();
            pool.install(|| raw_replay(&mut raw, seed, &actions, PAIRED_STEPS));
            assert_same_states(&env, &raw);
            b.iter_custom(|iters| {
                let mut sampling = Duration::ZERO;
                for _ in 0..iters {
                    let mut l = learner.clone();
                    let (mut t_s, mut t_r) = (Duration::ZERO, Duration::ZERO);
                    let mut sample = || {
                        let t0 = Instant::now();
                        let out = pool.install(|| l.sample_actions(&mut env)).unwrap();
                        t_s = t0.elapsed();
                        out
                    };
                    let mut replay = |seed: u64, actions: &[f64]| {
                        let t0 = Instant::now();
                        pool.install(|| raw_replay(&mut raw, seed, actions, PAIRED_STEPS));
                        t_r = t0.elapsed();
                    };
                    // Alternate the order so that neither loop always runs first.
                    if ratios.len() % 2 == 0 {
                        let (s, a) = sample();
                        replay(s, &a);
                    } else {
                        // The controls are the same in every pair (same learner, seed
                        // and iteration), so the replay can run before the sampling.
                        replay(seed, &actions);
                        black_box(sample());
                    }
                    ratios.push(t_r.as_secs_f64() / t_s.as_secs_f64());
                    sampling += t_s;
                }
                sampling
            })
        });
        if ratios.is_empty() {
            // Filtered out.
            continue;
        }
        ratios.sort_by(f64::total_cmp);
        eprintln!(
            "ppo_sampling_vs_raw/{threads}_cores: {} pairs, raw time / sampling time: median {:.3}, min {:.3}, max {:.3}",
            ratios.len(),
            ratios[ratios.len() / 2],
            ratios[0],
            ratios[ratios.len() - 1]
        );
    }
    group.finish();
}

// The macro's generated function has no doc comment.
#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(
        benches,
        super::bbrl,
        super::ppo,
        super::ndp,
        super::ppo_sampling_vs_raw
    );
}
criterion_main!(group::benches);
