//! Meta-World throughput.
//!
//! - `metaworld_step/<task>/env`: full episodes (reset + 500 control steps with seeded
//!   random actions) of the task; `metaworld_step/<task>/raw_mj_step`: the same episodes
//!   with only the mocap target and the controls written and `mj_step` called five times
//!   per step (no kinematics pass, observation, reward or instability check). Both include
//!   the reset (its 250 hand-reset substeps). Before measuring, the bench checks that the
//!   raw loop ends in the env's state, bit for bit. The ratio is the task's overhead.
//! - `metaworld_black_box/<task>/threads_<n>`: batches of 16 black-box episodes (ProMP,
//!   end-effector delta controller, simulation) on n threads, for Table 3's eight tasks.
//!
//! Run with `cargo bench -p bbrl-envs --bench metaworld -- --warm-up-time 1 --measurement-time 3`
//! (every registered Meta-World task; about 12 minutes).

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_main};
use envs::rng::{TaskRng, uniform};
use envs::tasks::metaworld::{
    ACT_DIM, ACTION_SCALE, FRAME_SKIP, MOCAP_QUAT, MetaWorld, MetaWorldConfig, MetaWorldTask,
    OBS_DIM,
};
use envs::{Env, EpisodeJob};
use rand::SeedableRng;

/// Black-box episodes per measured batch (Table 3's BBRL batch size).
const BATCH: usize = 16;

fn actions(steps: usize) -> Vec<f64> {
    let mut rng = TaskRng::seed_from_u64(1);
    (0..steps * ACT_DIM)
        .map(|_| uniform(&mut rng, -1.0, 1.0))
        .collect()
}

/// One episode with only the physics: mocap update, controls, `mj_step`.
fn raw_episode(env: &mut MetaWorld, acts: &[f64], obs: &mut [f64]) -> f64 {
    env.reset_with_seed(3, obs).unwrap();
    let spec = env.task().spec();
    let d = env.sim_mut().data_mut();
    for a in acts.chunks(ACT_DIM) {
        let mut m = d.mocap_pos()[0];
        for k in 0..3 {
            m[k] = (m[k] + a[k].clamp(-1.0, 1.0) * ACTION_SCALE)
                .clamp(spec.mocap_low[k], spec.mocap_high[k]);
        }
        d.mocap_pos_mut()[0] = m;
        d.mocap_quat_mut()[0] = MOCAP_QUAT;
        let g = a[3].clamp(-1.0, 1.0);
        d.ctrl_mut().copy_from_slice(&[g, -g]);
        for _ in 0..FRAME_SKIP {
            d.step();
        }
    }
    d.qpos()[0]
}

fn env_episode(env: &mut MetaWorld, acts: &[f64], obs: &mut [f64]) -> f64 {
    env.reset_with_seed(3, obs).unwrap();
    let mut ret = 0.0;
    for a in acts.chunks(ACT_DIM) {
        ret += env.step(a, obs).unwrap().reward;
    }
    ret
}

fn step_based(c: &mut Criterion) {
    let mut g = c.benchmark_group("metaworld_step");
    g.sample_size(10);
    for task in MetaWorldTask::ALL {
        let mut env = MetaWorld::new(&MetaWorldConfig::new(task), 0).expect("task builds");
        assert_eq!(env.sim().model().nmocap(), 1);
        let t = env.spec().max_steps;
        let acts = actions(t);
        let mut obs = vec![0.0; OBS_DIM];
        // The raw loop simulates exactly what the env simulates.
        env_episode(&mut env, &acts, &mut obs);
        let q_env: Vec<u64> = env
            .sim()
            .data()
            .qpos()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        raw_episode(&mut env, &acts, &mut obs);
        let q_raw: Vec<u64> = env
            .sim()
            .data()
            .qpos()
            .iter()
            .map(|x| x.to_bits())
            .collect();
        assert_eq!(q_env, q_raw, "{task:?}: the raw loop diverges from the env");
        let name = task.spec().name;
        g.throughput(Throughput::Elements(t as u64));
        g.bench_function(BenchmarkId::new(name, "env"), |b| {
            b.iter(|| black_box(env_episode(&mut env, &acts, &mut obs)))
        });
        g.bench_function(BenchmarkId::new(name, "raw_mj_step"), |b| {
            b.iter(|| black_box(raw_episode(&mut env, &acts, &mut obs)))
        });
    }
    g.finish();
}

fn black_box_episodes(c: &mut Criterion) {
    let mut g = c.benchmark_group("metaworld_black_box");
    g.sample_size(10);
    // Table 3's eight tasks.
    for name in [
        "metaworld_reach_bb",
        "metaworld_push_bb",
        "metaworld_pick_place_bb",
        "metaworld_door_open_bb",
        "metaworld_drawer_close_bb",
        "metaworld_button_press_bb",
        "metaworld_window_open_bb",
        "metaworld_peg_insert_side_bb",
    ] {
        for threads in [1, 2] {
            let env = envs::make_episodic(name, threads).expect(name);
            let seeds: Vec<u64> = (0..BATCH as u64).collect();
            let mut rng = TaskRng::seed_from_u64(9);
            let jobs = EpisodeJob::batch(&*env, &seeds, |_| uniform(&mut rng, -5.0, 5.0)).unwrap();
            g.throughput(Throughput::Elements(BATCH as u64));
            g.bench_function(BenchmarkId::new(name, format!("threads_{threads}")), |b| {
                b.iter(|| black_box(env.run_episodes(&jobs).unwrap()))
            });
        }
    }
    g.finish();
}

fn benches() {
    let mut c = Criterion::default().configure_from_args();
    step_based(&mut c);
    black_box_episodes(&mut c);
}

criterion_main!(benches);
