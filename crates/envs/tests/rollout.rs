//! The JSON rollout and the step-based parallel executor agree with the batch paths.

use envs::tasks::reacher::{Reacher, ReacherConfig};
use envs::{
    Env, EnvError, EpisodeJob, RolloutRequest, StepEpisodeJob, rollout_json, run_step_episodes,
};

/// Sums of up to 200 rewards recomputed in another order.
const SUM_TOL: f64 = 1e-9;

fn wave(t: usize, k: usize) -> f64 {
    (0.1 * t as f64 + 0.7 * k as f64).sin()
}

#[test]
fn a_step_based_rollout_reports_every_step() {
    let actions: Vec<Vec<f64>> = (0..30)
        .map(|t| (0..7).map(|k| 0.5 * wave(t, k)).collect())
        .collect();
    let req = RolloutRequest {
        task: "box_pushing_dense".into(),
        seed: 4,
        actions: Some(actions.clone()),
        ..RolloutRequest::default()
    };
    let doc = rollout_json(&req).expect("rollout");
    assert_eq!(doc["kind"], "step_based");
    let steps = doc["steps"].as_array().unwrap();
    assert_eq!(steps.len(), 30);
    assert_eq!(doc["reset_obs"].as_array().unwrap().len(), 28);
    let sum: f64 = steps.iter().map(|s| s["reward"].as_f64().unwrap()).sum();
    let ret = doc["final"]["return"].as_f64().unwrap();
    assert!((sum - ret).abs() < SUM_TOL, "{sum} vs {ret}");
    assert!(steps[0]["metrics"]["box_goal_pos_dist"].as_f64().is_some());
    assert!(steps[0]["info"]["terms"]["rod"].as_f64().unwrap() < 0.0);
    // The context drawn from the seed is the one training uses; the rollout replays.
    let e = envs::tasks::box_pushing::BoxPushing::new(&Default::default(), 0).unwrap();
    let mut c = vec![0.0; 7];
    e.sample_context(&mut envs::rng::context_rng(4), &mut c);
    assert_eq!(doc["context"], serde_json::json!(c));
    assert_eq!(rollout_json(&req).unwrap(), doc);
    // An explicit context is used as given.
    let explicit = RolloutRequest {
        context: Some(vec![0.5, -0.3, -0.01, 0.0, 0.0, 0.0, 1.0]),
        ..req.clone()
    };
    let doc2 = rollout_json(&explicit).unwrap();
    assert_eq!(doc2["context"][1], -0.3);
    assert_eq!(
        doc2["steps"][0]["obs"][22], -0.3,
        "target y in the observation"
    );
}

#[test]
fn a_black_box_rollout_matches_the_batch_episode() {
    let env = envs::make_episodic("reacher5d_dense_bb", 1).unwrap();
    let params: Vec<f64> = (0..25).map(|i| 0.3 * wave(i, 1)).collect();
    let req = RolloutRequest {
        task: "reacher5d_dense_bb".into(),
        seed: 9,
        params: Some(params.clone()),
        ..RolloutRequest::default()
    };
    let doc = rollout_json(&req).expect("rollout");
    let context: Vec<f64> = serde_json::from_value(doc["context"].clone()).unwrap();
    assert_eq!(context, env.sample_contexts(&[9]).unwrap()[0]);
    let out = env
        .run_episodes(&[EpisodeJob {
            seed: 9,
            context,
            params,
        }])
        .unwrap()
        .remove(0);
    assert_eq!(doc["final"]["return"].as_f64().unwrap(), out.ret);
    assert_eq!(doc["steps"].as_array().unwrap().len(), 200);
    assert_eq!(doc["trajectory"]["pos"].as_array().unwrap().len(), 200 * 5);
    assert_eq!(doc["trajectory"]["times"][0], 0.02);
}

/// Every family's debug rollout runs the form training runs: the same outcome as the
/// registry's environment for the same job, rejected episodes included (table tennis maps
/// normalised times and counts 350 interactions per rejection; the raw wrapper would not).
#[test]
fn the_rollout_runs_the_registered_black_box_form_of_every_family() {
    let tasks = [
        "box_pushing_dense_bb",
        "reacher5d_dense_bb",
        "hopper_jump_bb",
        "beer_pong_bb",
        "table_tennis_4d_bb",
        "metaworld_reach_bb",
    ];
    let (mut table_tennis_rejected, mut table_tennis_valid) = (0, 0);
    for task in tasks {
        let Ok(env) = envs::make_episodic(task, 1) else {
            panic!("`{task}` is not a registered black-box task");
        };
        for seed in 0..4u64 {
            // Small to large draws: the large ones leave table tennis' time bounds.
            let scale = [0.3, 1.0, 3.0, 5.0][seed as usize];
            let params: Vec<f64> = (0..env.num_params())
                .map(|i| scale * wave(i, seed as usize + 1))
                .collect();
            let req = RolloutRequest {
                task: task.into(),
                seed,
                params: Some(params.clone()),
                ..RolloutRequest::default()
            };
            let doc = rollout_json(&req).unwrap_or_else(|e| panic!("{task}: {e}"));
            let context = env.sample_contexts(&[seed]).unwrap().remove(0);
            let out = env
                .run_episodes(&[EpisodeJob {
                    seed,
                    context,
                    params,
                }])
                .unwrap()
                .remove(0);
            let fin = &doc["final"];
            assert_eq!(
                fin["return"].as_f64().unwrap(),
                out.ret,
                "{task} seed {seed}"
            );
            assert_eq!(
                fin["steps"].as_u64().unwrap(),
                out.steps as u64,
                "{task} seed {seed}"
            );
            assert_eq!(
                fin["invalid"].as_bool().unwrap(),
                out.invalid,
                "{task} seed {seed}"
            );
            assert_eq!(
                fin["success"].as_bool().unwrap(),
                out.success,
                "{task} seed {seed}"
            );
            if task.starts_with("table_tennis") {
                if out.invalid {
                    table_tennis_rejected += 1;
                    // A rejection counts the configured horizon, not zero interactions.
                    assert_eq!(out.steps, 350, "{task} seed {seed}");
                } else {
                    table_tennis_valid += 1;
                }
            }
        }
    }
    // The draws exercise both paths of table tennis.
    assert!(table_tennis_rejected > 0, "no rejected table-tennis draw");
    assert!(table_tennis_valid > 0, "no valid table-tennis draw");
}

#[test]
fn malformed_requests_are_errors() {
    let too_many = RolloutRequest {
        task: "reacher5d_dense".into(),
        actions: Some(vec![vec![0.0; 5]; 201]),
        ..RolloutRequest::default()
    };
    assert!(matches!(rollout_json(&too_many), Err(EnvError::Rollout(_))));
    let no_params = RolloutRequest {
        task: "reacher5d_dense_bb".into(),
        ..RolloutRequest::default()
    };
    // Defaults: zero parameters, a full episode of zero actions.
    let doc = rollout_json(&no_params).unwrap();
    assert_eq!(doc["params"], serde_json::json!(vec![0.0; 25]));
    let no_actions = RolloutRequest {
        task: "reacher5d_dense".into(),
        ..RolloutRequest::default()
    };
    assert_eq!(
        rollout_json(&no_actions).unwrap()["steps"]
            .as_array()
            .unwrap()
            .len(),
        200
    );
    let wrong = RolloutRequest {
        task: "reacher5d_dense".into(),
        params: Some(vec![0.0; 25]),
        ..RolloutRequest::default()
    };
    assert!(matches!(rollout_json(&wrong), Err(EnvError::Rollout(_))));
    let unknown = RolloutRequest {
        task: "nope".into(),
        ..RolloutRequest::default()
    };
    assert!(matches!(
        rollout_json(&unknown),
        Err(EnvError::UnknownTask(_))
    ));
    let short = RolloutRequest {
        task: "reacher5d_dense".into(),
        actions: Some(vec![vec![0.0; 4]]),
        ..RolloutRequest::default()
    };
    assert!(matches!(rollout_json(&short), Err(EnvError::Shape { .. })));
}

#[test]
fn step_episodes_run_in_parallel_and_replay() {
    let config = ReacherConfig::default();
    let jobs: Vec<StepEpisodeJob> = (0..5)
        .map(|i| StepEpisodeJob {
            seed: 100 + i,
            context: None,
        })
        .chain(std::iter::once(StepEpisodeJob {
            seed: 7,
            context: Some(vec![0.1, 0.2]),
        }))
        .collect();
    let policy = |job: usize, t: usize, obs: &[f64], action: &mut [f64]| {
        for (k, a) in action.iter_mut().enumerate() {
            *a = 0.5 * wave(t + job, k) - 0.1 * obs[17 + k % 3];
        }
    };
    let one = run_step_episodes::<Reacher, _>(&config, &jobs, &policy, 1).unwrap();
    let two = run_step_episodes::<Reacher, _>(&config, &jobs, &policy, 2).unwrap();
    assert_eq!(one, two, "1 vs 2 threads");
    assert!(one.iter().all(|o| o.steps == 200 && o.ret.is_finite()));
    // The same episode stepped by hand.
    let mut env = Reacher::new(&config, 0).unwrap();
    let mut obs = vec![0.0; 20];
    let mut action = vec![0.0; 5];
    env.reset_with_context(&[0.1, 0.2], 7, &mut obs).unwrap();
    let mut ret = 0.0;
    for t in 0..200 {
        policy(5, t, &obs, &mut action);
        ret += env.step(&action, &mut obs).unwrap().reward;
    }
    assert_eq!(one[5].ret, ret);
}
