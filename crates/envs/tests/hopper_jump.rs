//! Hopper jump on the real model: reset, holding still with zero weights, a scripted jump,
//! the landing distance, and the episodic return against its formula.

use envs::tasks::hopper_jump::{
    HopperJump, HopperJumpConfig, HopperPreset, HopperReward, INIT_ROOT_Z, MAX_STEPS,
    NO_CONTACT_DIST, OBS_DIM,
};
use envs::{BlackBox, Env, EpisodeJob, EpisodicBatchEnv, EpisodicTask, Metric};

/// Rounding tolerance for recomputed rewards.
const TOL: f64 = 1e-9;

fn metric(metrics: &[Metric], name: &str) -> f64 {
    metrics
        .iter()
        .find(|m| m.0 == name)
        .unwrap_or_else(|| panic!("metric {name} missing from {metrics:?}"))
        .1
}

fn env(reward: HopperReward) -> HopperJump {
    HopperJump::new(&HopperJumpConfig::new(reward, HopperPreset::Code), 0).expect("hopper")
}

/// Script of the jump: after the first foot–floor contact, full extension of thigh and
/// leg with the toe pushed down for this many steps (found by trying a few).
const PUSH_STEPS: usize = 20;
/// With zero weights the joints end within this of their start angles (rad) ...
const HOLD_TOL: f64 = 0.05;
/// ... and stay within this during the episode, when the landing and the fall over
/// push them around (rad).
const IMPACT_TOL: f64 = 0.25;

#[test]
fn reset_sets_the_context_and_drops_the_hopper_from_its_start_height() {
    let mut e = env(HopperReward::StepBased);
    let mut obs = vec![0.0; OBS_DIM];
    let context = [-0.25, -0.1, 0.4, 1.0];
    e.reset_with_context(&context, 0, &mut obs).unwrap();
    assert_eq!(obs[1], INIT_ROOT_Z);
    assert_eq!(&obs[3..6], &context[..3]);
    assert!(obs[6..12].iter().all(|&v| v == 0.0), "{:?}", &obs[6..12]);
    let foot = e.foot_pos();
    for k in 0..3 {
        assert_eq!(obs[12 + k], foot[k] - e.goal()[k]);
    }
    assert_eq!(obs[15], 1.0);
    assert_eq!(e.goal(), [1.0, 0.0, 0.0]);
    assert!((e.torso_height() - INIT_ROOT_Z).abs() < 1e-12);
    assert!(!e.foot_on_floor(), "the hopper starts in the air");
    // Sampled contexts stay in their ranges.
    let mut c = [0.0; 4];
    for seed in 0..500 {
        e.sample_context(&mut envs::rng::context_rng(seed), &mut c);
        assert!(
            (-0.5..=0.0).contains(&c[0]) && (-0.2..=0.0).contains(&c[1]),
            "{c:?}"
        );
        assert!(
            (0.0..=0.785).contains(&c[2]) && (0.3..=1.35).contains(&c[3]),
            "{c:?}"
        );
    }
}

#[test]
fn a_scripted_jump_rises_above_the_start_height_and_lands() {
    let mut e = env(HopperReward::StepBased);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&[-0.25, -0.1, 0.4, 1.0], 0, &mut obs)
        .unwrap();
    let start = e.torso_height();
    let mut first_contact = None;
    let mut max_after_push: f64 = 0.0;
    let mut landing = None;
    for t in 0..MAX_STEPS {
        let a = match first_contact {
            Some(tc) if t >= tc && t < tc + PUSH_STEPS => [1.0, 1.0, -1.0],
            _ => [0.0; 3],
        };
        let step = e.step(&a, &mut obs).unwrap();
        assert!(!step.info.unstable);
        // The step-based reward from its terms' inputs.
        let healthy = if step.info.healthy { 1.0 } else { 0.0 };
        let want = -3.0 * step.info.goal_dist + 3.0 * step.info.height + healthy
            - 1e-3 * a.iter().map(|x| x * x).sum::<f64>();
        assert!(
            (step.reward - want).abs() < TOL,
            "step {t}: {} vs {want}",
            step.reward
        );
        if first_contact.is_none() && e.foot_on_floor() {
            first_contact = Some(t);
        }
        if first_contact.is_some() {
            max_after_push = max_after_push.max(step.info.height);
        }
        if step.info.landed && landing.is_none() {
            landing = Some(t);
            assert!(e.foot_on_floor(), "the landing is a foot–floor contact");
            assert_eq!(step.info.contact_dist, step.info.goal_dist);
        }
        if let Some(l) = landing {
            assert_ne!(
                step.info.contact_dist, NO_CONTACT_DIST,
                "step {t} after {l}"
            );
        }
    }
    assert!(
        max_after_push > start,
        "jumped to {max_after_push} m, started at {start} m"
    );
    let (tc, tl) = (first_contact.unwrap(), landing.expect("the hopper lands"));
    assert!(tl > tc + PUSH_STEPS, "landing at {tl}, push from {tc}");
}

#[test]
fn zero_weights_keep_the_hopper_near_its_start_pose() {
    let config = HopperJumpConfig::new(HopperReward::Episodic, HopperPreset::Code);
    let bb = BlackBox::<HopperJump>::new(
        "hopper_jump_bb",
        &config,
        HopperJump::default_black_box(&config),
        1,
    )
    .unwrap();
    let mut context = vec![0.0; 4];
    let probe = HopperJump::new(&config, 0).unwrap();
    probe.sample_context(&mut envs::rng::context_rng(4), &mut context);
    let job = EpisodeJob {
        seed: 4,
        context: context.clone(),
        params: vec![0.0; 15],
    };
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    // The controlled joints hold their start angles; the body itself is not balanced by
    // anything and may tip over, so only the joints are checked.
    let start = &context[..3];
    let joint_err = rec
        .steps
        .iter()
        .flat_map(|s| (0..3).map(move |k| (s.obs[3 + k] - start[k]).abs()))
        .fold(0.0, f64::max);
    assert!(
        joint_err < IMPACT_TOL,
        "joints moved by up to {joint_err} rad"
    );
    let last = &rec.steps.last().unwrap().obs;
    let end_err = (0..3)
        .map(|k| (last[3 + k] - start[k]).abs())
        .fold(0.0, f64::max);
    assert!(
        end_err < HOLD_TOL,
        "joints end {end_err} rad from the start"
    );
    assert!(rec.steps.iter().all(|s| !s.unstable));
    // No jump: the torso never rises above its start height, and after the drop's
    // first contact it stays below its standing height.
    let h = metric(&out.metrics, "max_height");
    assert!(h < INIT_ROOT_Z, "max height {h}");
    let j = metric(&out.metrics, "jump_height");
    assert!(j > 0.5 && j < INIT_ROOT_Z - 0.1, "jump height {j}");
    // Before the first foot–floor contact the jump height is 0.
    assert_eq!(metric(&rec.steps[0].metrics, "jump_height"), 0.0);
}

#[test]
fn the_episodic_return_is_the_action_cost_plus_the_final_terms() {
    let bb = envs::make_episodic("hopper_jump_bb", 1).unwrap();
    let contexts = bb.sample_contexts(&[7, 8]).unwrap();
    let config = HopperJumpConfig::new(HopperReward::Episodic, HopperPreset::Code);
    let wrapped = BlackBox::<HopperJump>::new(
        "hopper_jump_bb",
        &config,
        HopperJump::default_black_box(&config),
        1,
    )
    .unwrap();
    for (k, (seed, context)) in [7u64, 8].into_iter().zip(contexts).enumerate() {
        let params: Vec<f64> = (0..15)
            .map(|i| ((i * 7 + k * 3) % 11) as f64 * 0.2 - 1.0)
            .collect();
        let job = EpisodeJob {
            seed,
            context,
            params,
        };
        let out = bb
            .run_episodes(std::slice::from_ref(&job))
            .unwrap()
            .remove(0);
        let (rec_out, rec) = wrapped.run_episode_recorded(&job).unwrap();
        assert_eq!(out, rec_out, "registry and direct wrapper agree");
        assert_eq!(rec.steps.len(), MAX_STEPS);
        let ctrl: f64 = rec
            .steps
            .iter()
            .map(|s| -1e-3 * s.action.iter().map(|a| a * a).sum::<f64>())
            .sum();
        let m = &out.metrics;
        let want = ctrl - 3.0 * metric(m, "goal_dist") + 10.0 * metric(m, "max_height")
            - 2.0 * metric(m, "contact_dist")
            + 2.0 * metric(m, "healthy");
        assert!((out.ret - want).abs() < TOL, "return {} vs {want}", out.ret);
        // Only the last step pays the task terms.
        for s in &rec.steps[..MAX_STEPS - 1] {
            assert!(s.reward <= 0.0, "{}", s.reward);
        }
    }
}

#[test]
fn an_unstable_step_is_flagged_and_the_episode_goes_on() {
    let mut e = env(HopperReward::Episodic);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset_with_context(&[-0.25, -0.1, 0.4, 1.0], 0, &mut obs)
        .unwrap();
    // A speed beyond MuJoCo's limit makes it reset the simulation.
    e.sim_mut().data_mut().qvel_mut()[0] = 1e12;
    let s = e.step(&[0.0; 3], &mut obs).unwrap();
    assert!(s.info.unstable && !s.terminated && s.reward.is_finite());
    assert!(obs.iter().all(|x| x.is_finite()));
    let s = e.step(&[0.0; 3], &mut obs).unwrap();
    assert!(!s.info.unstable && s.reward.is_finite());
}

/// A hand-made jump for the context below: crouch in the first 0.8 s (thigh and knee
/// flexed, toe up), then stretch the leg past its limits with the toe pushed down, so
/// the PD controller drives the joints at full torque. Laid out per joint (thigh, leg,
/// foot), five weights each.
const JUMP_PARAMS: [f64; 15] = [
    -2.0, -3.0, 3.0, 3.0, 3.0, -6.0, -6.0, 6.0, 6.0, 6.0, 3.0, 3.0, -6.0, -6.0, -6.0,
];
/// The context the jump is made for: thigh, leg, foot angles and the goal x.
const JUMP_CONTEXT: [f64; 4] = [-0.21, -0.064, 0.257, 0.485];

fn default_bb() -> BlackBox<HopperJump> {
    let config = HopperJumpConfig::new(HopperReward::Episodic, HopperPreset::Code);
    BlackBox::<HopperJump>::new(
        "hopper_jump_bb",
        &config,
        HopperJump::default_black_box(&config),
        1,
    )
    .unwrap()
}

#[test]
fn a_hand_made_jump_clears_the_start_height_and_max_height_is_the_highest_torso_height() {
    let bb = default_bb();
    let job = EpisodeJob {
        seed: 0,
        context: JUMP_CONTEXT.to_vec(),
        params: JUMP_PARAMS.to_vec(),
    };
    let (out, rec) = bb.run_episode_recorded(&job).unwrap();
    assert_eq!(rec.steps.len(), MAX_STEPS);
    let h_max = metric(&out.metrics, "max_height");
    // Well above the drop height: a real jump, not the start pose.
    assert!(h_max > INIT_ROOT_Z + 0.4, "max height {h_max}");
    // The metric is the maximum over the steps of the step's torso height ...
    let heights: Vec<f64> = rec
        .steps
        .iter()
        .map(|s| metric(&s.metrics, "height"))
        .collect();
    let highest = heights.iter().copied().fold(f64::MIN, f64::max);
    assert_eq!(h_max, highest);
    // ... it is updated during the episode, not only set at the start ...
    let at_step_10 = metric(&rec.steps[10].metrics, "max_height");
    assert!(at_step_10 < INIT_ROOT_Z && at_step_10 < h_max);
    // ... and the torso height is the root's z (qpos[1], observation 1): the rooty hinge
    // sits at the torso's centre, so the two differ only by the body positions' lag of
    // one substep behind qpos (|ż| · 0.002 s ≤ 1.2 cm at 6 m/s).
    for (s, h) in rec.steps.iter().zip(&heights) {
        assert!((s.obs[1] - h).abs() < 0.012, "z {} vs height {h}", s.obs[1]);
    }
    let highest_z = rec.steps.iter().map(|s| s.obs[1]).fold(f64::MIN, f64::max);
    assert!((highest_z - h_max).abs() < 0.012);
    // The jump after the drop is the highest point of the episode.
    assert_eq!(metric(&out.metrics, "jump_height"), h_max);
    // It lands after the jump and the return pays 10 · h_max for it.
    let contact = metric(&out.metrics, "contact_dist");
    assert!(contact < NO_CONTACT_DIST, "contact distance {contact}");
    assert!(out.ret > 10.0 * INIT_ROOT_Z, "return {}", out.ret);
}

/// Fraction of `n` episodes, parameters drawn from the initial policy N(0, I) at weight
/// scale `scale`, whose maximum torso height clears the start height by 1 cm.
fn initial_jump_fraction(scale: f64, n: usize) -> f64 {
    use rand::SeedableRng;
    use rand_distr::{Distribution, StandardNormal};
    let config = HopperJumpConfig::new(HopperReward::Episodic, HopperPreset::Code);
    let mut black_box = HopperJump::default_black_box(&config);
    black_box.mp = black_box.mp.with_weight_scale(scale);
    let bb = BlackBox::<HopperJump>::new("hopper_jump_bb", &config, black_box, 0).unwrap();
    let seeds: Vec<u64> = (0..n as u64).map(|k| 1000 + k).collect();
    let contexts = bb.sample_contexts(&seeds).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(5);
    let jobs: Vec<EpisodeJob> = seeds
        .iter()
        .zip(contexts)
        .map(|(&seed, context)| EpisodeJob {
            seed,
            context,
            params: (0..15).map(|_| StandardNormal.sample(&mut rng)).collect(),
        })
        .collect();
    let out = bb.run_episodes(&jobs).unwrap();
    let jumps = out
        .iter()
        .filter(|o| metric(&o.metrics, "max_height") > INIT_ROOT_Z + 0.01)
        .count();
    jumps as f64 / n as f64
}

/// The height term pays only for clearing the 1.5 m the hopper is dropped from. At
/// weight scale 1 (the reference's, and the literal reading of Table 4 with its initial
/// std 1) the initial policy never does, so the height reward is flat for it and a policy
/// can learn only the distances and standing from it; at weight scale 10 some of the
/// initial episodes jump (docs/envs.md, "Hopper jump: exploration and the weight scale").
#[test]
fn the_initial_policy_never_clears_the_start_height_at_scale_1_and_does_at_scale_10() {
    const N: usize = 48;
    assert_eq!(initial_jump_fraction(1.0, N), 0.0);
    let fraction = initial_jump_fraction(10.0, N);
    assert!(
        fraction >= 0.05,
        "{fraction} of the initial episodes jump at scale 10"
    );
}
