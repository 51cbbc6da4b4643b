//! Meta-World family: the weld fix in the compiled models, the hand reset, the
//! observation layout, action scaling and mocap bounds, seeding, unstable simulations,
//! rewards cross-checked against the pure functions on the live state, and the
//! black-box side (controller, start state, episodes).

use envs::Env;
use envs::tasks::metaworld::{
    self, ACT_DIM, FRAME_DIM, MAX_STEPS, MetaWorld, MetaWorldConfig, MetaWorldTask, MwState,
    OBS_DIM, WELD_EQ_DATA, tasks,
};
use envs::{EnvError, EpisodeJob, EpisodicTask, PdGains, StepInfo};

/// Distance (m) within which the hand settles at its start after the 50-step reset.
const HAND_RESET_TOL: f64 = 0.01;
/// Tolerance on recomputed quantities.
const TOL: f64 = 1e-12;

fn env(task: MetaWorldTask) -> MetaWorld {
    MetaWorld::new(&MetaWorldConfig::new(task), 0).expect("task builds")
}

#[test]
fn compiled_models_carry_the_weld_fix() {
    for file in envs::assets::model_files::METAWORLD_ALL {
        let model = metaworld::load_fixed_model(file).expect(file);
        let welds: Vec<_> = model
            .eq_type()
            .iter()
            .zip(model.eq_data())
            .filter(|(t, _)| **t == mujoco_rs::prelude::MjtEq::mjEQ_WELD)
            .collect();
        assert_eq!(welds.len(), 1, "{file}");
        let data = welds[0].1;
        let err = data[..11]
            .iter()
            .zip(WELD_EQ_DATA)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(err < TOL, "{file}: eq_data {data:?}");
    }
}

#[test]
fn the_hand_settles_at_its_start_and_follows_the_mocap() {
    for task in MetaWorldTask::ALL {
        let mut e = env(task);
        let mut obs = vec![0.0; OBS_DIM];
        e.reset_with_seed(7, &mut obs).unwrap();
        let start = task.spec().hand_init;
        assert_eq!(e.mocap_pos(), start, "{task:?}");
        let d = envs::math::dist3([obs[0], obs[1], obs[2]], start);
        assert!(d < HAND_RESET_TOL, "{task:?}: hand {d} m from its start");
        // Ten full steps in +z: the mocap moves 1 cm per step, the hand follows.
        for _ in 0..10 {
            e.step(&[0.0, 0.0, 5.0, -1.0], &mut obs).unwrap();
        }
        let m = e.mocap_pos();
        assert!(
            (m[2] - start[2] - 0.1).abs() < 1e-9,
            "{task:?}: mocap {m:?}"
        );
        for _ in 0..20 {
            e.step(&[0.0; ACT_DIM], &mut obs).unwrap();
        }
        assert!(
            (obs[2] - m[2]).abs() < HAND_RESET_TOL,
            "{task:?}: hand z {} vs mocap {}",
            obs[2],
            m[2]
        );
    }
}

#[test]
fn the_mocap_stays_inside_its_bounds() {
    let mut e = env(MetaWorldTask::Reach);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(1, &mut obs).unwrap();
    let spec = MetaWorldTask::Reach.spec();
    for _ in 0..120 {
        e.step(&[-1.0, 1.0, 1.0, 0.0], &mut obs).unwrap();
    }
    let m = e.mocap_pos();
    assert_eq!(
        m,
        [spec.mocap_low[0], spec.mocap_high[1], spec.mocap_high[2]]
    );
}

#[test]
fn observations_stack_the_previous_frame_and_the_goal() {
    for task in MetaWorldTask::ALL {
        let mut e = env(task);
        let mut obs = vec![0.0; OBS_DIM];
        e.reset_with_seed(11, &mut obs).unwrap();
        assert_eq!(obs[..FRAME_DIM], obs[FRAME_DIM..2 * FRAME_DIM], "{task:?}");
        assert_eq!(obs[36..], e.goal(), "{task:?}");
        let mut prev = obs.clone();
        for k in 0..5 {
            e.step(&[0.3, -0.2, 0.1, (k as f64) - 2.0], &mut obs)
                .unwrap();
            assert_eq!(obs[FRAME_DIM..2 * FRAME_DIM], prev[..FRAME_DIM], "{task:?}");
            assert!(
                (0.0..=1.0).contains(&obs[3]),
                "{task:?}: gripper {}",
                obs[3]
            );
            prev.copy_from_slice(&obs);
        }
        // The goal lies inside the observation bounds, so clipping leaves it as it is.
        let s = task.spec();
        for k in 0..3 {
            assert!(s.goal_low[k] <= obs[36 + k] && obs[36 + k] <= s.goal_high[k]);
        }
    }
}

#[test]
fn a_reset_depends_on_its_seed_only() {
    for task in MetaWorldTask::ALL {
        let mut a = env(task);
        let mut b = env(task);
        let (mut oa, mut ob) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        // b runs another episode first, with big actions, then both reset with seed 5.
        b.reset_with_seed(99, &mut ob).unwrap();
        for _ in 0..50 {
            b.step(&[1.0, 1.0, -1.0, 1.0], &mut ob).unwrap();
        }
        a.reset_with_seed(5, &mut oa).unwrap();
        b.reset_with_seed(5, &mut ob).unwrap();
        let same = |x: &[f64], y: &[f64]| x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        assert!(same(&oa, &ob), "{task:?}: reset obs differ");
        for i in 0..30 {
            let act = [0.5, -0.5, 0.2, if i % 2 == 0 { 1.0 } else { -1.0 }];
            let sa = a.step(&act, &mut oa).unwrap();
            let sb = b.step(&act, &mut ob).unwrap();
            assert!(
                same(&oa, &ob) && sa.reward.to_bits() == sb.reward.to_bits(),
                "{task:?}"
            );
        }
    }
}

#[test]
fn the_reward_is_the_pure_function_of_the_live_state() {
    // Reach: 10 · tolerance(‖tcp − goal‖, (0, 0.05), ‖hand start − goal‖) recomputed from
    // the environment's TCP after each step.
    let mut e = env(MetaWorldTask::Reach);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(3, &mut obs).unwrap();
    for _ in 0..40 {
        let step = e.step(&[0.2, 0.5, -0.1, 0.0], &mut obs).unwrap();
        let s = MwState {
            tcp: e.tcp(),
            ..MwState::default()
        };
        let want = tasks::reach(&s, e.episode()).reward;
        assert!(
            (step.reward - want).abs() < TOL,
            "{} vs {want}",
            step.reward
        );
        let d = envs::math::dist3(e.tcp(), e.goal());
        let margin = envs::math::dist3(MetaWorldTask::Reach.spec().hand_init, e.goal());
        let by_hand = if d <= 0.05 {
            10.0
        } else {
            10.0 / (9.0 * ((d - 0.05) / margin).powi(2) + 1.0)
        };
        assert!((step.reward - by_hand).abs() < TOL);
    }
}

#[test]
fn episodes_truncate_at_the_horizon_and_never_terminate() {
    let mut e = env(MetaWorldTask::Push);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(2, &mut obs).unwrap();
    for t in 1..=MAX_STEPS {
        let s = e.step(&[0.0, 0.0, 0.0, 0.0], &mut obs).unwrap();
        assert!(!s.terminated);
        assert_eq!(s.truncated, t == MAX_STEPS, "step {t}");
        assert!((0.0..=10.0).contains(&s.reward), "{}", s.reward);
    }
    assert!(matches!(
        e.step(&[0.0; ACT_DIM], &mut obs),
        Err(EnvError::NoEpisode)
    ));
}

#[test]
fn an_unstable_step_returns_the_last_stable_observation_and_ends_the_episode() {
    let mut e = env(MetaWorldTask::PickPlace);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(4, &mut obs).unwrap();
    e.step(&[0.1, 0.0, 0.0, 0.0], &mut obs).unwrap();
    let stable = obs.clone();
    // A non-finite velocity: MuJoCo resets the data during the next step.
    e.sim_mut().data_mut().qvel_mut()[0] = f64::NAN;
    let s = e.step(&[0.1, 0.0, 0.0, 0.0], &mut obs).unwrap();
    assert!(s.info.unstable() && !s.info.success());
    assert_eq!(s.reward, 0.0);
    assert!(s.truncated && !s.terminated);
    assert_eq!(obs, stable);
    assert!(matches!(
        e.step(&[0.0; ACT_DIM], &mut obs),
        Err(EnvError::NoEpisode)
    ));
}

#[test]
fn the_black_box_controller_is_the_end_effector_delta() {
    let mut e = env(MetaWorldTask::Reach);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(8, &mut obs).unwrap();
    let (mut pos, mut vel) = ([0.0; 4], [1.0; 4]);
    e.current_state(&mut pos, &mut vel);
    let m = e.mocap_pos();
    for k in 0..3 {
        assert!((pos[k] - 100.0 * m[k]).abs() < 1e-12, "{pos:?} vs {m:?}");
    }
    assert_eq!(vel, [0.0; 4]);
    let mut action = [0.0; 4];
    let des = [pos[0] + 0.5, pos[1] - 2.0, pos[2], 0.7];
    e.track(
        &PdGains::uniform(4, 1.0, 0.0),
        &des,
        &[0.0; 4],
        &pos,
        &vel,
        &mut action,
    );
    for (a, b) in action.iter().zip([0.5, -2.0, 0.0, 0.7]) {
        assert!((a - b).abs() < 1e-12, "{action:?}");
    }
}

#[test]
fn black_box_episodes_with_zero_weights_hold_the_hand_and_replay() {
    let env = envs::make_episodic("metaworld_reach_bb", 2).unwrap();
    assert_eq!(env.num_params(), 20);
    assert_eq!(env.context_dim(), 6);
    assert_eq!(env.episode_steps(), MAX_STEPS);
    let seeds = [1, 2];
    let contexts = env.sample_contexts(&seeds).unwrap();
    let jobs: Vec<EpisodeJob> = seeds
        .iter()
        .zip(&contexts)
        .map(|(&seed, c)| EpisodeJob {
            seed,
            context: c.clone(),
            params: vec![0.0; 20],
        })
        .collect();
    let a = env.run_episodes(&jobs).unwrap();
    let b = env.run_episodes(&jobs).unwrap();
    assert_eq!(a, b);
    for o in &a {
        assert_eq!(o.steps, MAX_STEPS);
        assert!(!o.unstable);
    }
    // Zero weights keep the desired position at the start: the TCP stays where the hand
    // reset left it, so the episode's reward is 500 times the reset reward (up to the
    // settling of the hand).
    let mut e = MetaWorld::new(&MetaWorldConfig::default(), 0).unwrap();
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&contexts[0], 1, &mut obs).unwrap();
    let s = MwState {
        tcp: e.tcp(),
        ..MwState::default()
    };
    let r0 = tasks::reach(&s, e.episode()).reward;
    let per_step = a[0].ret / MAX_STEPS as f64;
    assert!(
        (per_step - r0).abs() < 0.05 * r0.max(1e-3),
        "{per_step} vs {r0}"
    );
}

/// The black-box form's primitive: the paper's ProMP with weight scale 1; the one knob
/// for another scale is the primitive's own `weight_scale` (a config file's old
/// `weights_scale` key of the task is refused by name).
#[test]
fn the_black_box_primitive_has_one_weight_scale_knob() {
    let c = MetaWorldConfig::new(MetaWorldTask::Push);
    match MetaWorld::default_black_box(&c).mp {
        movprim::MpConfig::Promp(p) => {
            assert_eq!(p.common.weight_scale, 1.0);
            assert_eq!((p.common.num_basis, p.common.num_basis_zero_start), (5, 1));
            assert!((p.common.duration - 6.25).abs() < 1e-12);
        }
        other => panic!("not a ProMP: {other:?}"),
    }
    let err = serde_json::from_str::<MetaWorldConfig>(r#"{"task": "push", "weights_scale": 10}"#)
        .unwrap_err()
        .to_string();
    assert!(err.contains("weights_scale"), "{err}");
}

#[test]
fn the_step_based_form_names_the_end_effector_controller() {
    let mut v = envs::make_vec_env("metaworld_push", 2).unwrap();
    assert_eq!(
        v.controller(),
        Some(envs::api::Controller::EndEffectorDelta {
            dof: 4,
            gain: 1.0,
            pass_through: 1
        })
    );
    let mut obs = vec![0.0; 2 * OBS_DIM];
    v.reset_all(3, &mut obs).unwrap();
    let (mut pos, mut vel) = (vec![0.0; 8], vec![1.0; 8]);
    v.controlled_state(&mut pos, &mut vel).unwrap();
    let start = MetaWorldTask::Push.spec().hand_init;
    for i in 0..2 {
        for k in 0..3 {
            assert!((pos[4 * i + k] - 100.0 * start[k]).abs() < 1e-9, "{pos:?}");
        }
    }
    assert!(vel.iter().all(|&x| x == 0.0));
}

/// Placement at reset of push-back … bin-picking, against the reference's layout.
#[test]
fn the_later_tasks_place_objects_and_goals_as_the_reference() {
    use envs::math::dist3;
    let mut obs = vec![0.0; OBS_DIM];
    for seed in 0..20 {
        // Sweep: the goal at the table's edge, at the block's start y.
        let mut e = env(MetaWorldTask::Sweep);
        e.reset_with_seed(seed, &mut obs).unwrap();
        let c = e.context().to_vec();
        assert_eq!(e.goal(), [0.5, c[1], 0.01]);
        // Sweep-into: the goal is the hole's fixed point; the random goal (within 0.001
        // of it) only enters the resampling, so the block starts at least 0.15 − √2 ·
        // 0.001 from it in xy.
        let mut e = env(MetaWorldTask::SweepInto);
        e.reset_with_seed(seed, &mut obs).unwrap();
        let g = e.goal();
        assert_eq!(g, tasks::SWEEP_INTO_GOAL);
        let start = e.episode().obj_init;
        let xy = ((start[0] - g[0]).powi(2) + (start[1] - g[1]).powi(2)).sqrt();
        assert!(xy >= 0.15 - 0.0015, "seed {seed}: {xy}");
        // Coffee: the machine 0.22 m behind the mug's goal (push) or start (pull).
        for (task, k) in [
            (MetaWorldTask::CoffeePush, 3),
            (MetaWorldTask::CoffeePull, 0),
        ] {
            let mut e = env(task);
            e.reset_with_seed(seed, &mut obs).unwrap();
            let c = e.context().to_vec();
            let machine = e.sim().body_pos(e.sim().body_id("coffee_machine").unwrap());
            let want = [c[k], c[k + 1] + 0.22, c[k + 2]];
            assert!(
                dist3(machine, want) < TOL,
                "{task:?}: {machine:?} vs {want:?}"
            );
            assert!(dist3([obs[4], obs[5], obs[6]], [c[0], c[1], c[2]]) < TOL);
        }
        // Basketball: the goal is the hoop's site, 0.083 m in front of the backboard and
        // 0.25 m up.
        let mut e = env(MetaWorldTask::Basketball);
        e.reset_with_seed(seed, &mut obs).unwrap();
        let c = e.context().to_vec();
        let want = [c[3], c[4] - 0.083, c[5] + 0.25];
        assert!(dist3(e.goal(), want) < 1e-9, "{:?} vs {want:?}", e.goal());
        // Bin-picking: the goal bin's origin.
        let mut e = env(MetaWorldTask::BinPicking);
        e.reset_with_seed(seed, &mut obs).unwrap();
        assert_eq!(e.goal(), [0.12, 0.7, 0.0]);
        // Stick tasks: the thermos point in observation 11..14; its quaternion slots zero.
        for task in [MetaWorldTask::StickPush, MetaWorldTask::StickPull] {
            let mut e = env(task);
            e.reset_with_seed(seed, &mut obs).unwrap();
            let thermos = [obs[11], obs[12], obs[13]];
            assert!(
                dist3(thermos, [0.2, 0.6, 0.132]) < 1e-9,
                "{task:?}: {thermos:?}"
            );
            assert!(obs[14..18].iter().all(|&q| q == 0.0));
            let c = e.context().to_vec();
            assert_eq!(e.episode().obj_init, [c[0], c[1], tasks::STICK_START_Z]);
        }
        // Hammer: the nail's position and orientation in observation 11..18.
        let mut e = env(MetaWorldTask::Hammer);
        e.reset_with_seed(seed, &mut obs).unwrap();
        let nail = e.sim().body_id("nail_link").unwrap();
        assert_eq!([obs[11], obs[12], obs[13]], e.sim().body_pos(nail));
        assert_eq!(&obs[14..18], &e.sim().data().xquat()[nail][..]);
        let q = &obs[14..18];
        assert!(
            (q.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-9,
            "{q:?}"
        );
    }
}
