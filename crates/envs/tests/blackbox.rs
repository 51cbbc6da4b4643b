//! The black-box wrapper: parameter counts, zero weights, the tracking grid, thread-count
//! independence, and the invalid-trajectory path (with a small pure-Rust test task).

use std::sync::atomic::{AtomicUsize, Ordering};

use envs::rng::{SeedStream, TaskRng, uniform};
use envs::tasks::box_pushing::{BB_D_GAINS, BB_P_GAINS, BoxPushing, BoxPushingConfig};
use envs::tasks::reacher::{Reacher, ReacherConfig};
use envs::{
    BlackBox, BlackBoxConfig, DesiredVelocity, Env, EnvError, EpisodeJob, EpisodicBatchEnv,
    EpisodicTask, Metric, PdGains, Step, StepInfo, StepSpec, TimeGrid, TrajectoryCheck,
};
use movprim::{MpCommon, MpConfig, ProMpConfig};
use rand::SeedableRng;

/// With zero weights the arm may move by at most this much (rad): the PD controller
/// holds a constant target against gravity-compensated dynamics.
const HOLD_TOL: f64 = 1e-3;
/// Rounding tolerance for recomputed trajectory quantities.
const TOL: f64 = 1e-12;

fn jobs(env: &dyn EpisodicBatchEnv, n: usize, scale: f64, seed: u64) -> Vec<EpisodeJob> {
    let seeds: Vec<u64> = (0..n as u64).map(|i| seed * 1000 + i).collect();
    let contexts = env.sample_contexts(&seeds).expect("contexts");
    let mut rng = TaskRng::seed_from_u64(seed);
    seeds
        .iter()
        .zip(contexts)
        .map(|(&s, context)| EpisodeJob {
            seed: s,
            context,
            params: (0..env.num_params())
                .map(|_| uniform(&mut rng, -scale, scale))
                .collect(),
        })
        .collect()
}

#[test]
fn parameter_counts_and_dimensions_match_the_spec() {
    for (name, params, context, steps) in [
        ("box_pushing_dense_bb", 35, 7, 100),
        ("box_pushing_temporal_sparse_bb", 35, 7, 100),
        ("box_pushing_temporal_spatial_sparse_bb", 35, 7, 100),
        ("reacher5d_dense_bb", 25, 2, 200),
        ("reacher5d_sparse_bb", 25, 2, 200),
        ("hopper_jump_bb", 15, 4, 250),
        ("beer_pong_bb", 15, 2, 300),
        ("table_tennis_4d_bb", 23, 4, 350),
    ] {
        let env = envs::make_episodic(name, 1).expect(name);
        assert_eq!(env.num_params(), params, "{name}");
        assert_eq!(env.context_dim(), context, "{name}");
        assert_eq!(env.episode_steps(), steps, "{name}");
        assert_eq!(env.name(), name);
        let info = envs::task_info(name).expect(name);
        assert_eq!(
            (info.num_params, info.context_dim, info.max_steps),
            (params, context, steps)
        );
    }
    assert!(matches!(
        envs::make_episodic("box_pushing_dense", 1),
        Err(EnvError::WrongTaskKind { .. })
    ));
}

#[test]
fn zero_weights_hold_the_start_state() {
    let cfg = BoxPushingConfig::default();
    let bb =
        BlackBox::<BoxPushing>::new("bp", &cfg, BoxPushing::default_black_box(&cfg), 1).unwrap();
    let context = bb.sample_contexts(&[4]).unwrap().remove(0);
    let job = EpisodeJob {
        seed: 4,
        context,
        params: vec![0.0; 35],
    };
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    assert_eq!(out.steps, 100);
    // The desired trajectory is the start posture, at rest.
    for (i, chunk) in rec.des_pos.chunks(7).enumerate() {
        for (d, q0) in chunk.iter().zip(&rec.init_pos) {
            assert!((d - q0).abs() < TOL, "desired point {i} moves");
        }
    }
    assert!(rec.des_vel.iter().all(|v| v.abs() < TOL));
    let init = &rec.init_pos;
    let worst = rec
        .steps
        .iter()
        .flat_map(|s| (0..7).map(move |k| (s.obs[k] - init[k]).abs()))
        .fold(0.0, f64::max);
    assert!(worst < HOLD_TOL, "arm moved by {worst} rad");

    let rc = ReacherConfig::default();
    let bb = BlackBox::<Reacher>::new("r", &rc, Reacher::default_black_box(&rc), 1).unwrap();
    let context = bb.sample_contexts(&[1]).unwrap().remove(0);
    let (out, rec) = bb
        .run_episode_recorded(&EpisodeJob {
            seed: 1,
            context,
            params: vec![0.0; 25],
        })
        .unwrap();
    assert_eq!(out.steps, 200);
    let worst = rec
        .steps
        .iter()
        .flat_map(|s| s.obs[..5].to_vec())
        .map(|c| (c - 1.0).abs())
        .fold(0.0, f64::max);
    assert!(
        worst < TOL,
        "reacher left its start pose: cos q off by {worst}"
    );
}

#[test]
fn control_step_i_tracks_the_point_at_i_plus_one_dt() {
    let cfg = BoxPushingConfig::default();
    let defaults = BoxPushing::default_black_box(&cfg);
    let bb = BlackBox::<BoxPushing>::new("bp", &cfg, defaults.clone(), 1).unwrap();
    let job = jobs(&bb, 1, 0.5, 7).remove(0);
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    let dt = 0.02;
    assert!((rec.times[0] - dt).abs() < TOL && (rec.times[99] - 2.0).abs() < TOL);
    // Forward differences, the last one repeated.
    for i in 0..99 {
        for k in 0..7 {
            let fd = (rec.des_pos[(i + 1) * 7 + k] - rec.des_pos[i * 7 + k]) / dt;
            assert!(
                (rec.des_vel[i * 7 + k] - fd).abs() < 1e-9,
                "step {i} joint {k}"
            );
        }
    }
    assert_eq!(&rec.des_vel[99 * 7..], &rec.des_vel[98 * 7..99 * 7]);
    // The first action: PD towards the first desired point from the reset state.
    for k in 0..7 {
        let a = BB_P_GAINS[k] * (rec.des_pos[k] - rec.init_pos[k])
            + BB_D_GAINS[k] * (rec.des_vel[k] - rec.init_vel[k]);
        assert!(
            (rec.steps[0].action[k] - a.clamp(-1.0, 1.0)).abs() < TOL,
            "joint {k}"
        );
    }
    // Step i acts on the state after step i − 1.
    for i in 1..100 {
        let prev = &rec.steps[i - 1].obs;
        let k = 2;
        let a = BB_P_GAINS[k] * (rec.des_pos[i * 7 + k] - prev[k])
            + BB_D_GAINS[k] * (rec.des_vel[i * 7 + k] - prev[7 + k]);
        assert!(
            (rec.steps[i].action[k] - a.clamp(-1.0, 1.0)).abs() < TOL,
            "step {i}"
        );
    }
    let sum: f64 = rec.steps.iter().map(|s| s.reward).sum();
    assert!(
        (out.ret - sum).abs() < 1e-9,
        "return {} vs sum {sum}",
        out.ret
    );
    // The recorded episode is the batch episode.
    assert_eq!(bb.run_episodes(std::slice::from_ref(&job)).unwrap()[0], out);

    // Options: the paper-era grid starts at 0; analytic velocities are the primitive's.
    let bb = BlackBox::<BoxPushing>::new(
        "bp",
        &cfg,
        BlackBoxConfig {
            time_grid: TimeGrid::Linspace,
            desired_velocity: DesiredVelocity::Analytic,
            ..defaults
        },
        1,
    )
    .unwrap();
    let (_, rec) = bb.run_episode_recorded(&job).unwrap();
    assert_eq!(rec.times[0], 0.0);
    assert!((rec.times[99] - 2.0).abs() < TOL);
    let traj = bb
        .mp()
        .trajectory(&job.params, 0.0, &rec.init_pos, &rec.init_vel)
        .unwrap();
    let mut want_vel = vec![0.0; 700];
    let mut want_pos = vec![0.0; 700];
    bb.mp()
        .trajectory_into(
            &job.params,
            0.0,
            &rec.init_pos,
            &rec.init_vel,
            &rec.times,
            &mut want_pos,
            &mut want_vel,
        )
        .unwrap();
    assert_eq!(rec.des_vel, want_vel);
    assert_ne!(
        traj.pos, rec.des_pos,
        "the linspace grid differs from dt..T·dt"
    );
}

#[test]
fn outcomes_do_not_depend_on_the_thread_count() {
    for name in [
        "box_pushing_temporal_spatial_sparse_bb",
        "reacher5d_sparse_bb",
    ] {
        let one = envs::make_episodic(name, 1).unwrap();
        let two = envs::make_episodic(name, 2).unwrap();
        let batch = jobs(&*one, 6, 1.0, 3);
        let a = one.run_episodes(&batch).unwrap();
        let b = two.run_episodes(&batch).unwrap();
        let c = two.run_episodes(&batch).unwrap();
        assert_eq!(a, b, "{name}: 1 vs 2 threads");
        assert_eq!(b, c, "{name}: repeated batch");
        // Reordering the jobs reorders the outcomes and changes nothing else.
        let rev: Vec<_> = batch.iter().rev().cloned().collect();
        let mut d = two.run_episodes(&rev).unwrap();
        d.reverse();
        assert_eq!(a, d, "{name}: job order");
        assert!(
            a.windows(2).all(|w| w[0].ret != w[1].ret),
            "{name}: episodes coincide"
        );
    }
}

// ---------------------------------------------------------------------------------
// A tiny task without MuJoCo: a 1-D point mass x'' = a, which rejects trajectories
// leaving [−LIMIT, LIMIT]. It shows that a task outside this crate plugs into the
// wrapper, and that a rejected trajectory is never simulated.

static SIMULATED_STEPS: AtomicUsize = AtomicUsize::new(0);
const LIMIT: f64 = 1.0;
const PENALTY_WEIGHT: f64 = 10.0;

#[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
struct PointConfig {}

#[derive(Clone, Debug, Default, serde::Serialize)]
struct PointInfo {
    dist: f64,
}

impl StepInfo for PointInfo {
    fn success(&self) -> bool {
        self.dist < 0.1
    }
    fn unstable(&self) -> bool {
        false
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("dist", self.dist));
    }
}

struct Point {
    spec: StepSpec,
    seeds: SeedStream,
    goal: [f64; 1],
    x: f64,
    v: f64,
    t: usize,
}

impl Env for Point {
    type Config = PointConfig;
    type Info = PointInfo;
    fn new(_: &PointConfig, seed: u64) -> Result<Self, EnvError> {
        Ok(Self {
            spec: StepSpec {
                name: "point".into(),
                obs_dim: 3,
                act_dim: 1,
                max_steps: 10,
                dt: 0.1,
            },
            seeds: SeedStream::new(seed),
            goal: [0.0],
            x: 0.0,
            v: 0.0,
            t: 0,
        })
    }
    fn spec(&self) -> &StepSpec {
        &self.spec
    }
    fn context_dim(&self) -> usize {
        1
    }
    fn seed_stream(&mut self) -> &mut SeedStream {
        &mut self.seeds
    }
    fn sample_context(&self, rng: &mut TaskRng, context: &mut [f64]) {
        context[0] = uniform(rng, -0.5, 0.5);
    }
    fn reset_with_context(&mut self, c: &[f64], _: u64, obs: &mut [f64]) -> Result<(), EnvError> {
        self.goal = [c[0]];
        (self.x, self.v, self.t) = (0.0, 0.0, 0);
        obs.copy_from_slice(&[self.x, self.v, self.goal[0]]);
        Ok(())
    }
    fn step(&mut self, a: &[f64], obs: &mut [f64]) -> Result<Step<PointInfo>, EnvError> {
        SIMULATED_STEPS.fetch_add(1, Ordering::SeqCst);
        self.v += self.spec.dt * 10.0 * a[0];
        self.x += self.spec.dt * self.v;
        self.t += 1;
        obs.copy_from_slice(&[self.x, self.v, self.goal[0]]);
        let dist = (self.x - self.goal[0]).abs();
        Ok(Step {
            reward: -dist,
            terminated: false,
            truncated: self.t == 10,
            info: PointInfo { dist },
        })
    }
    fn context(&self) -> &[f64] {
        &self.goal
    }
}

impl EpisodicTask for Point {
    fn default_black_box(_: &PointConfig) -> BlackBoxConfig {
        BlackBoxConfig {
            mp: MpConfig::Promp(ProMpConfig {
                common: MpCommon {
                    num_dof: 1,
                    duration: 1.0,
                    dt: 0.1,
                    ..MpCommon::promp()
                },
            }),
            gains: PdGains::uniform(1, 1.0, 0.1),
            time_grid: TimeGrid::FromDt,
            desired_velocity: DesiredVelocity::ForwardDifference,
        }
    }
    fn num_dof(&self) -> usize {
        1
    }
    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        (pos[0], vel[0]) = (self.x, self.v);
    }
    fn check_trajectory(&self, _raw: &[f64], pos: &[f64], _vel: &[f64]) -> TrajectoryCheck {
        let excess: f64 = pos.iter().map(|p| (p.abs() - LIMIT).max(0.0)).sum();
        if excess > 0.0 {
            TrajectoryCheck::Invalid {
                penalty: -PENALTY_WEIGHT * excess,
            }
        } else {
            TrajectoryCheck::Valid
        }
    }
}

#[test]
fn a_rejected_trajectory_is_not_simulated_and_returns_the_penalty() {
    let bb = BlackBox::<Point>::new(
        "point_bb",
        &PointConfig {},
        Point::default_black_box(&PointConfig {}),
        2,
    )
    .unwrap();
    assert_eq!(bb.num_params(), 5);
    let context = vec![0.2];
    let small = EpisodeJob {
        seed: 0,
        context: context.clone(),
        params: vec![0.1; 5],
    };
    let large = EpisodeJob {
        seed: 1,
        context,
        params: vec![5.0; 5],
    };
    let before = SIMULATED_STEPS.load(Ordering::SeqCst);
    let out = bb
        .run_episodes(std::slice::from_ref(&large))
        .unwrap()
        .remove(0);
    assert_eq!(
        SIMULATED_STEPS.load(Ordering::SeqCst),
        before,
        "a rejected episode was simulated"
    );
    assert!(out.invalid && out.steps == 0 && !out.success);
    // The penalty is the task's, computed on the desired trajectory.
    let (_, rec) = bb.run_episode_recorded(&large).unwrap();
    let excess: f64 = rec.des_pos.iter().map(|p| (p.abs() - LIMIT).max(0.0)).sum();
    assert!(excess > 0.0);
    assert!(
        (out.ret + PENALTY_WEIGHT * excess).abs() < TOL,
        "{} vs {}",
        out.ret,
        -PENALTY_WEIGHT * excess
    );
    assert!(rec.steps.is_empty());
    // A valid trajectory runs the whole episode.
    let out = bb.run_episodes(&[small]).unwrap().remove(0);
    assert!(!out.invalid && out.steps == 10);
    assert_eq!(out.metrics.len(), 1);
}

#[test]
fn bad_jobs_are_errors() {
    let env = envs::make_episodic("reacher5d_dense_bb", 1).unwrap();
    let mut job = jobs(&*env, 1, 0.1, 1).remove(0);
    job.params.pop();
    assert!(matches!(
        env.run_episodes(&[job.clone()]),
        Err(EnvError::Shape { .. })
    ));
    job.params.push(f64::NAN);
    assert!(matches!(
        env.run_episodes(&[job]),
        Err(EnvError::NonFinite { .. })
    ));
}

/// Traced episodes return the untraced outcomes, and replaying each trace with bare
/// `mj_step` on a fresh data ends in the executor's final `qpos`, bit for bit (beer pong:
/// an edited cup position and the ball pinned between substeps; Meta-World: mocap
/// poses; reacher and hopper: controls only).
#[test]
fn traced_episodes_replay_bit_for_bit() {
    for name in [
        "reacher5d_dense_bb",
        "beer_pong_bb",
        "hopper_jump_bb",
        "metaworld_reach_bb",
    ] {
        let env = envs::make_episodic(name, 2).unwrap();
        let mut rng = TaskRng::seed_from_u64(5);
        let jobs =
            EpisodeJob::batch(&*env, &[11, 12, 13], |_| uniform(&mut rng, -0.3, 0.3)).unwrap();
        let plain = env.run_episodes(&jobs).unwrap();
        let traced = env.run_episodes_traced(&jobs).unwrap();
        let mut simulated = 0;
        for (t, p) in traced.iter().zip(&plain) {
            assert_eq!(&t.outcome, p, "{name}: tracing changed an outcome");
            let Some(trace) = &t.trace else { continue };
            simulated += 1;
            assert!(
                trace.substeps() > 0,
                "{name}: a simulated episode has substeps"
            );
            let end = trace.replay().unwrap();
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(&end),
                bits(&trace.final_qpos),
                "{name}: the replay must end in the executor's state"
            );
        }
        assert!(simulated > 0, "{name}: some episode was simulated");
    }
}
