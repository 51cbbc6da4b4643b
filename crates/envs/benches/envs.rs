//! Environment throughput.
//!
//! - `step_based/<task>/env`: full episodes (reset + every control step) of the task;
//!   `step_based/<task>/raw_mj_step`: the same episodes with only the controls written
//!   and `mj_step` called (no observation, reward or instability check; beer pong keeps
//!   its gravity compensation and its ball pinned until the release, the physics of the
//!   task). Before measuring, the bench checks that the raw loop ends in the env's state,
//!   bit for bit. The ratio is our overhead per step over the physics.
//! - `black_box/<task>/threads_<n>`: batches of black-box episodes (trajectory generation,
//!   PD tracking, simulation) on n threads.
//!
//! Run with `cargo bench -p bbrl-envs --bench envs -- --warm-up-time 1 --measurement-time 3`.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_main};
use envs::rng::{TaskRng, uniform};
use envs::tasks::beer_pong::{self, BeerPong, BeerPongConfig};
use envs::tasks::box_pushing::{
    ACTION_SCALE, BoxPushing, BoxPushingConfig, BoxPushingReward, TORQUE_MAX, reward,
};
use envs::tasks::hopper_jump::{HopperJump, HopperJumpConfig};
use envs::tasks::reacher::{Reacher, ReacherConfig};
use envs::tasks::table_tennis::{self, TableTennis, TableTennisConfig};
use envs::{Env, EpisodeJob, EpisodicBatchEnv};
use rand::SeedableRng;

/// Black-box episodes per measured batch.
const BATCH: usize = 16;

fn actions(steps: usize, dim: usize) -> Vec<f64> {
    let mut rng = TaskRng::seed_from_u64(1);
    (0..steps * dim)
        .map(|_| uniform(&mut rng, -1.0, 1.0))
        .collect()
}

fn step_based(c: &mut Criterion) {
    let mut g = c.benchmark_group("step_based");

    let mut bp = BoxPushing::new(&BoxPushingConfig::default(), 0).expect("box pushing");
    let (t, fs) = (bp.spec().max_steps, bp.sim().frame_skip());
    let acts = actions(t, 7);
    let mut obs = vec![0.0; bp.spec().obs_dim];
    g.throughput(Throughput::Elements(t as u64));
    g.bench_function(BenchmarkId::new("box_pushing", "env"), |b| {
        b.iter(|| {
            bp.reset_with_seed(3, &mut obs).unwrap();
            let mut ret = 0.0;
            for a in acts.chunks(7) {
                ret += bp.step(a, &mut obs).unwrap().reward;
            }
            black_box(ret)
        })
    });
    g.bench_function(BenchmarkId::new("box_pushing", "raw_mj_step"), |b| {
        b.iter(|| {
            bp.reset_with_seed(3, &mut obs).unwrap();
            let d = bp.sim_mut().data_mut();
            for a in acts.chunks(7) {
                let mut ctrl = [0.0; 7];
                for i in 0..7 {
                    ctrl[i] = (ACTION_SCALE * a[i] + d.qfrc_bias()[i])
                        .clamp(-TORQUE_MAX[i], TORQUE_MAX[i]);
                }
                d.ctrl_mut().copy_from_slice(&ctrl);
                for _ in 0..fs {
                    d.step();
                }
            }
            black_box(d.qpos()[0])
        })
    });

    // The task-side work of one box-pushing step without the physics: controls from the
    // action and the held gravity term, the reward snapshot (body, site and joint reads),
    // the three rewards' terms and the success check.
    bp.reset_with_seed(3, &mut obs).unwrap();
    let coeffs = bp.config().coeffs.clone();
    g.throughput(Throughput::Elements(1));
    g.bench_function(BenchmarkId::new("box_pushing", "task_work_per_step"), |b| {
        let a = &acts[..7];
        b.iter(|| {
            let d = bp.sim_mut().data_mut();
            let mut ctrl = [0.0; 7];
            let mut torque = [0.0; 7];
            for i in 0..7 {
                torque[i] = ACTION_SCALE * black_box(a[i]).clamp(-1.0, 1.0);
                ctrl[i] = (torque[i] + d.qfrc_bias()[i]).clamp(-TORQUE_MAX[i], TORQUE_MAX[i]);
            }
            d.ctrl_mut().copy_from_slice(&ctrl);
            let state = bp.snapshot(torque);
            let terms = reward::reward(&state, false, BoxPushingReward::Dense, &coeffs);
            black_box((terms.total, reward::is_success(&state)))
        })
    });

    let mut r = Reacher::new(&ReacherConfig::default(), 0).expect("reacher");
    let (t, fs) = (r.spec().max_steps, r.sim().frame_skip());
    let acts = actions(t, 5);
    let mut obs = vec![0.0; r.spec().obs_dim];
    g.throughput(Throughput::Elements(t as u64));
    g.bench_function(BenchmarkId::new("reacher5d", "env"), |b| {
        b.iter(|| {
            r.reset_with_seed(3, &mut obs).unwrap();
            let mut ret = 0.0;
            for a in acts.chunks(5) {
                ret += r.step(a, &mut obs).unwrap().reward;
            }
            black_box(ret)
        })
    });
    g.bench_function(BenchmarkId::new("reacher5d", "raw_mj_step"), |b| {
        b.iter(|| {
            r.reset_with_seed(3, &mut obs).unwrap();
            let d = r.sim_mut().data_mut();
            for a in acts.chunks(5) {
                d.ctrl_mut().copy_from_slice(a);
                for _ in 0..fs {
                    d.step();
                }
            }
            black_box(d.qpos()[0])
        })
    });

    let mut h = HopperJump::new(&HopperJumpConfig::default(), 0).expect("hopper");
    let (t, fs) = (h.spec().max_steps, 4);
    let acts = actions(t, 3);
    let mut obs = vec![0.0; h.spec().obs_dim];
    g.throughput(Throughput::Elements(t as u64));
    g.bench_function(BenchmarkId::new("hopper_jump", "env"), |b| {
        b.iter(|| {
            h.reset_with_seed(3, &mut obs).unwrap();
            let mut ret = 0.0;
            for a in acts.chunks(3) {
                ret += h.step(a, &mut obs).unwrap().reward;
            }
            black_box(ret)
        })
    });
    g.bench_function(BenchmarkId::new("hopper_jump", "raw_mj_step"), |b| {
        b.iter(|| {
            h.reset_with_seed(3, &mut obs).unwrap();
            let d = h.sim_mut().data_mut();
            for a in acts.chunks(3) {
                d.ctrl_mut().copy_from_slice(a);
                for _ in 0..fs {
                    d.step();
                }
            }
            black_box(d.qpos()[0])
        })
    });

    // Beer pong's episodic form (300 steps, the ball released at step 62). The raw
    // baseline does the same physics: the per-substep gravity-compensated control law and
    // the ball pinned to the hand until the release; it leaves out observations, contact
    // classification and rewards.
    let mut bp = BeerPong::new(&BeerPongConfig::default(), 0).expect("beer pong");
    let t = bp.spec().max_steps;
    let acts = actions(t, 7);
    let mut obs = vec![0.0; bp.spec().obs_dim];
    let env_episode = |bp: &mut BeerPong, obs: &mut [f64]| {
        bp.reset_with_seed(3, obs).unwrap();
        let mut ret = 0.0;
        for a in acts.chunks(7) {
            ret += bp.step(a, obs).unwrap().reward;
        }
        ret
    };
    let raw_episode = |bp: &mut BeerPong, obs: &mut [f64]| {
        bp.reset_with_seed(3, obs).unwrap();
        let release_step = bp.release_time() / beer_pong::DT;
        for (k, a) in acts.chunks(7).enumerate() {
            let held = (k as f64) < release_step;
            for _ in 0..beer_pong::SUBSTEPS {
                let d = bp.sim_mut().data_mut();
                let mut ctrl = [0.0; 7];
                for i in 0..7 {
                    ctrl[i] = a[i] + d.qfrc_bias()[i] / beer_pong::GEARS[i];
                }
                d.ctrl_mut().copy_from_slice(&ctrl);
                d.step();
                if held {
                    let hand = bp.hand_pos();
                    let d = bp.sim_mut().data_mut();
                    let mut vel = [0.0; 3];
                    vel.copy_from_slice(&d.sensordata()[..3]);
                    d.qpos_mut()[7..10].copy_from_slice(&hand);
                    d.qvel_mut()[7..10].copy_from_slice(&vel);
                }
            }
        }
        bp.sim().data().qpos()[0]
    };
    env_episode(&mut bp, &mut obs);
    let env_end = bp.sim().data().qpos().to_vec();
    raw_episode(&mut bp, &mut obs);
    assert_eq!(
        env_end,
        bp.sim().data().qpos(),
        "the raw beer-pong loop must simulate exactly what the env does"
    );
    g.throughput(Throughput::Elements(t as u64));
    g.bench_function(BenchmarkId::new("beer_pong", "env"), |b| {
        b.iter(|| black_box(env_episode(&mut bp, &mut obs)))
    });
    g.bench_function(BenchmarkId::new("beer_pong", "raw_mj_step"), |b| {
        b.iter(|| black_box(raw_episode(&mut bp, &mut obs)))
    });

    // Beer pong's own work per substep without the physics: classify the contact list
    // (ball, table, rim, wall, cup base, ground, robot) and update the contact history,
    // at the step of the episode with the longest contact list.
    let ncon_after = |bp: &mut BeerPong, obs: &mut [f64], steps: usize| {
        bp.reset_with_seed(3, obs).unwrap();
        let mut most = (0, 0);
        for (k, a) in acts.chunks(7).take(steps).enumerate() {
            bp.step(a, obs).unwrap();
            let n = bp.sim().data().contact().len();
            if n > most.1 {
                most = (k + 1, n);
            }
        }
        most
    };
    let (busiest, ncon) = ncon_after(&mut bp, &mut obs, t);
    ncon_after(&mut bp, &mut obs, busiest);
    eprintln!("beer pong contacts_per_substep: {ncon} contacts (after step {busiest})");
    g.throughput(Throughput::Elements(1));
    g.bench_function(BenchmarkId::new("beer_pong", "contacts_per_substep"), |b| {
        let mut history = beer_pong::BallContacts::default();
        b.iter(|| {
            let seen = black_box(&bp).contacts_now();
            black_box(history.update(&seen))
        })
    });

    // Table tennis ends when the ball reaches the floor: both sides run the env's episode
    // length for this seed and these actions, and end in the same state (checked).
    let mut tt = TableTennis::new(&TableTennisConfig::default(), 0).expect("table tennis");
    let acts = actions(tt.spec().max_steps, 7);
    let mut obs = vec![0.0; tt.spec().obs_dim];
    tt.reset_with_seed(3, &mut obs).unwrap();
    let mut t = 0;
    for a in acts.chunks(7) {
        t += 1;
        let s = tt.step(a, &mut obs).unwrap();
        if s.terminated || s.truncated {
            break;
        }
    }
    let env_end = tt.sim().data().qpos().to_vec();
    let acts = &acts[..t * 7];
    let raw_episode = |tt: &mut TableTennis, obs: &mut [f64]| {
        tt.reset_with_seed(3, obs).unwrap();
        let d = tt.sim_mut().data_mut();
        for a in acts.chunks(7) {
            d.ctrl_mut().copy_from_slice(a);
            for _ in 0..table_tennis::FRAME_SKIP {
                d.step();
            }
        }
        d.qpos()[0]
    };
    raw_episode(&mut tt, &mut obs);
    assert_eq!(
        env_end,
        tt.sim().data().qpos(),
        "the raw table-tennis loop must simulate exactly what the env does"
    );
    g.throughput(Throughput::Elements(t as u64));
    g.bench_function(BenchmarkId::new("table_tennis_4d", "env"), |b| {
        b.iter(|| {
            tt.reset_with_seed(3, &mut obs).unwrap();
            let mut ret = 0.0;
            for a in acts.chunks(7) {
                ret += tt.step(a, &mut obs).unwrap().reward;
            }
            black_box(ret)
        })
    });
    g.bench_function(BenchmarkId::new("table_tennis_4d", "raw_mj_step"), |b| {
        b.iter(|| black_box(raw_episode(&mut tt, &mut obs)))
    });
    g.finish();
}

/// Weights uniform in ±0.5, learned times (beer pong's release, table tennis' duration
/// and delay) uniform within the primitive's bounds in seconds. Table tennis' registered
/// form reads its two times in normalised units, so these draws give τ ∈ [1.29, 1.41] s
/// and a delay in [0.101, 0.104] s: valid, near the middle of both ranges.
fn jobs(env: &dyn EpisodicBatchEnv, batch: usize) -> Vec<EpisodeJob> {
    let seeds: Vec<u64> = (0..batch as u64).collect();
    let mp = envs::default_black_box(&envs::default_config(env.name()).unwrap())
        .mp
        .build()
        .unwrap();
    let (lo, hi) = mp.param_bounds();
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

fn black_box_episodes(c: &mut Criterion) {
    let mut g = c.benchmark_group("black_box");
    g.throughput(Throughput::Elements(BATCH as u64));
    // A batch takes a large fraction of a second; ten samples keep the run short.
    g.sample_size(10);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    for name in [
        "box_pushing_dense_bb",
        "reacher5d_sparse_bb",
        "hopper_jump_bb",
        "beer_pong_bb",
        "table_tennis_4d_bb",
    ] {
        for threads in [1, cores] {
            let env = envs::make_episodic(name, threads).unwrap();
            let batch = jobs(&*env, BATCH);
            g.bench_function(BenchmarkId::new(name, format!("threads_{threads}")), |b| {
                b.iter(|| black_box(env.run_episodes(&batch).unwrap()))
            });
            if cores == 1 {
                break;
            }
        }
    }
    g.finish();
}

/// One BBRL iteration's batch (160 box-pushing episodes, Table 2's "number samples"):
/// the scaling the training loop sees, with less end-of-batch imbalance than 16 episodes.
fn black_box_training_batch(c: &mut Criterion) {
    const TRAINING_BATCH: usize = 160;
    let mut g = c.benchmark_group("black_box_batch160");
    g.throughput(Throughput::Elements(TRAINING_BATCH as u64));
    g.sample_size(10);
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let name = "box_pushing_dense_bb";
    for threads in [1, cores] {
        let env = envs::make_episodic(name, threads).unwrap();
        let batch = jobs(&*env, TRAINING_BATCH);
        g.bench_function(BenchmarkId::new(name, format!("threads_{threads}")), |b| {
            b.iter(|| black_box(env.run_episodes(&batch).unwrap()))
        });
        if cores == 1 {
            break;
        }
    }
    g.finish();
}

#[allow(missing_docs)]
mod group {
    criterion::criterion_group!(
        benches,
        super::step_based,
        super::black_box_episodes,
        super::black_box_training_batch
    );
}
criterion_main!(group::benches);
