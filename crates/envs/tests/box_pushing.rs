//! Box pushing on the real model: reset pose, gravity compensation, success, target pose,
//! instability.

use envs::math::{dist3, rotation_distance};
use envs::tasks::box_pushing::{
    BoxPushing, BoxPushingConfig, BoxPushingPreset, BoxPushingReward, INIT_BOX_POSE, MAX_STEPS,
    OBS_DIM, TCP_HEIGHT, TCP_QUAT, reward,
};
use envs::{Env, EpisodicTask};
use mujoco_rs::prelude::MjData;

/// The tcp must sit within 1 mm of its target after reset.
const TCP_POS_TOL: f64 = 1e-3;
/// ... pointing down within this angle (rad).
const TCP_ROT_TOL: f64 = 1e-2;
/// Expected rod-tip height above the box centre (m) and its tolerance.
const ROD_TIP_HEIGHT: f64 = 0.055;
const ROD_TIP_TOL: f64 = 2e-3;
/// With zero action and gravity compensation, joints stay within this of the start (rad).
const HOLD_TOL: f64 = 0.05;

fn env(reward: BoxPushingReward) -> BoxPushing {
    BoxPushing::new(&BoxPushingConfig::new(reward, BoxPushingPreset::Paper), 0)
        .expect("box pushing")
}

#[test]
fn reset_puts_the_tcp_above_the_box_pointing_down() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(11, &mut obs).expect("reset");
    let want = [
        INIT_BOX_POSE[0],
        INIT_BOX_POSE[1],
        INIT_BOX_POSE[2] + TCP_HEIGHT,
    ];
    let pos_err = dist3(e.tcp_pos(), want);
    let rot_err = rotation_distance(e.tcp_quat(), TCP_QUAT);
    assert!(
        pos_err < TCP_POS_TOL,
        "tcp {:?} is {pos_err} m from {want:?}",
        e.tcp_pos()
    );
    assert!(rot_err < TCP_ROT_TOL, "tcp tilted by {rot_err} rad");
    let tip = e.rod_tip_pos();
    let above = tip[2] - INIT_BOX_POSE[2];
    assert!(
        (above - ROD_TIP_HEIGHT).abs() < ROD_TIP_TOL,
        "rod tip {above} m above the box"
    );
    let xy = ((tip[0] - INIT_BOX_POSE[0]).powi(2) + (tip[1] - INIT_BOX_POSE[1]).powi(2)).sqrt();
    assert!(xy < TCP_POS_TOL, "rod tip {xy} m off the box axis");
    // The observation starts with the arm joints at rest and the box at its start pose.
    assert!(obs[7..14].iter().all(|&v| v == 0.0), "{:?}", &obs[7..14]);
    for k in 0..7 {
        assert!(
            (obs[14 + k] - INIT_BOX_POSE[k]).abs() < 1e-12,
            "box obs {:?}",
            &obs[14..21]
        );
    }
    assert_eq!(&obs[21..28], e.context());
}

#[test]
fn zero_action_holds_the_start_pose() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(3, &mut obs).expect("reset");
    let start: Vec<f64> = obs[..7].to_vec();
    let mut worst: f64 = 0.0;
    for t in 0..MAX_STEPS {
        let step = e.step(&[0.0; 7], &mut obs).expect("step");
        assert!(!step.info.unstable, "unstable at step {t}");
        for k in 0..7 {
            worst = worst.max((obs[k] - start[k]).abs());
        }
    }
    assert!(worst < HOLD_TOL, "joints drifted by up to {worst} rad");
}

#[test]
fn the_episode_ends_at_the_horizon_and_success_is_checked_there() {
    let mut e = env(BoxPushingReward::TemporalSparse);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(5, &mut obs).expect("reset");
    for t in 1..=MAX_STEPS {
        let s = e.step(&[0.1; 7], &mut obs).expect("step");
        assert_eq!(s.terminated || s.truncated, t == MAX_STEPS, "step {t}");
        assert!(!s.info.success || t == MAX_STEPS);
        assert!(s.reward.is_finite());
    }
    assert!(matches!(
        e.step(&[0.0; 7], &mut obs),
        Err(envs::EnvError::NoEpisode)
    ));
}

#[test]
fn a_box_placed_at_the_target_succeeds() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(9, &mut obs).expect("reset");
    let c = e.context().to_vec();
    let state = e.snapshot([0.0; 7]);
    assert!(
        !reward::is_success(&state),
        "start pose already at the target"
    );
    e.set_box_pose([c[0], c[1], c[2], c[3], c[4], c[5], c[6]]);
    let state = e.snapshot([0.0; 7]);
    assert!(dist3(state.box_pos, state.target_pos) < 1e-12);
    assert!(reward::is_success(&state), "{state:?}");
}

#[test]
fn contexts_follow_the_reset_distribution() {
    let e = env(BoxPushingReward::Dense);
    let mut c = [0.0; 7];
    for seed in 0..500 {
        e.sample_context(&mut envs::rng::context_rng(seed), &mut c);
        assert!(
            (0.3..0.6).contains(&c[0]) && (-0.45..0.45).contains(&c[1]),
            "{c:?}"
        );
        assert_eq!(c[2], -0.01);
        let d = ((c[0] - INIT_BOX_POSE[0]).powi(2) + (c[1] - INIT_BOX_POSE[1]).powi(2)).sqrt();
        assert!(d >= 0.3, "target {d} m from the box");
        let norm: f64 = c[3..].iter().map(|x| x * x).sum();
        assert!(
            (norm - 1.0).abs() < 1e-12 && c[4] == 0.0 && c[5] == 0.0,
            "{c:?}"
        );
    }
}

/// The task reports the target pose from its context instead of writing it into the
/// shared model; this is what MuJoCo computes for a model with the pose written in.
#[test]
fn target_pose_matches_a_model_with_the_target_written_in() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(21, &mut obs).expect("reset");
    let c = e.context().to_vec();
    let mut model = envs::assets::load_model_copy(envs::assets::model_files::BOX_PUSHING).unwrap();
    let id = e.sim().body_id("replan_target_pos").unwrap();
    model.body_pos_mut()[id] = [c[0], c[1], c[2]];
    model.body_quat_mut()[id] = [c[3], c[4], c[5], c[6]];
    let mut data = MjData::new(&*model);
    data.forward();
    assert_eq!(data.xpos()[id], [obs[21], obs[22], obs[23]]);
    let q = data.xquat()[id];
    let worst = (0..4)
        .map(|k| (q[k] - obs[24 + k]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-15, "quaternion differs by {worst}");
}

#[test]
fn an_unstable_step_costs_fifty_and_is_flagged() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(1, &mut obs).expect("reset");
    // A box speed beyond MuJoCo's limit makes it reset the simulation.
    e.sim_mut().data_mut().qvel_mut()[9] = 1e12;
    let s = e.step(&[0.0; 7], &mut obs).expect("step");
    assert!(s.info.unstable);
    assert_eq!(s.reward, -50.0);
    assert!(obs.iter().all(|x| x.is_finite()));
    // The episode goes on.
    let s = e.step(&[0.0; 7], &mut obs).expect("next step");
    assert!(!s.info.unstable && s.reward.is_finite() && s.reward != -50.0);
}

#[test]
fn episodic_side_reports_the_arm_state() {
    let mut e = env(BoxPushingReward::Dense);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_seed(2, &mut obs).expect("reset");
    let (mut p, mut v) = ([0.0; 7], [1.0; 7]);
    e.current_state(&mut p, &mut v);
    assert_eq!(&p[..], &obs[..7]);
    assert_eq!(v, [0.0; 7]);
    assert_eq!(e.num_dof(), 7);
}
