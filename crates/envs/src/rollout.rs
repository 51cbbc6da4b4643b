//! One debug rollout of any registered task, as JSON: the reset state, every step's
//! action, observation, reward and flags, and the final outcome (for black-box tasks also
//! the desired trajectory). This is how a task is compared with another implementation;
//! the `rollout` example and the `bbrl` command-line tool call [`rollout_json`].
//!
//! Request (JSON, see [`RolloutRequest`]):
//! ```json
//! {"task": "box_pushing_dense", "seed": 0, "actions": [[0.1, 0, 0, 0, 0, 0, 0]]}
//! {"task": "box_pushing_dense_bb", "seed": 0, "params": [0.0, ...]}
//! ```
//! An absent `context` is drawn from the seed, as in training. Step-based rollouts run
//! as many steps as there are actions (at most the horizon); without `actions`, a full
//! episode of zero actions. A black-box rollout without `params` uses zero parameters
//! (the robot holds its start posture).

use serde::{Deserialize, Serialize};
use serde_json::{Map, Value, json};

use crate::blackbox::{BlackBoxConfig, EpisodeRecord, RegisteredBlackBox};
use crate::env::{Env, StepInfo};
use crate::registry::{TaskConfig, TaskKind, default_black_box, default_config, task_info};
use crate::rng::context_rng;
use crate::tasks::beer_pong::BeerPong;
use crate::tasks::box_pushing::BoxPushing;
use crate::tasks::hopper_jump::HopperJump;
use crate::tasks::metaworld::MetaWorld;
use crate::tasks::reacher::Reacher;
use crate::tasks::table_tennis::TableTennis;
use crate::{EnvError, EpisodeJob, EpisodeOutcome, Metric};

/// What to roll out.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RolloutRequest {
    /// A registered task name (step-based or `_bb`).
    pub task: String,
    /// The episode seed.
    #[serde(default)]
    pub seed: u64,
    /// An explicit context; drawn from the seed if absent.
    #[serde(default)]
    pub context: Option<Vec<f64>>,
    /// Black-box: the parameters as the policy gives them to the registry's black-box
    /// form (default: zeros). These are the primitive's raw (unclipped) parameters,
    /// except for table tennis, whose τ and delay are in normalised units unless the
    /// configuration says seconds (`time_params`).
    #[serde(default)]
    pub params: Option<Vec<f64>>,
    /// Step-based: the actions, one per control step (default: a full episode of zeros).
    #[serde(default)]
    pub actions: Option<Vec<Vec<f64>>>,
    /// A task configuration other than the registered default.
    #[serde(default)]
    pub config: Option<TaskConfig>,
    /// Black-box settings other than the task's default.
    #[serde(default)]
    pub black_box: Option<BlackBoxConfig>,
}

fn metrics_json(metrics: &[Metric]) -> Value {
    Value::Object(
        metrics
            .iter()
            .map(|(k, v)| ((*k).to_string(), json!(v)))
            .collect::<Map<_, _>>(),
    )
}

fn bad(what: impl Into<String>) -> EnvError {
    EnvError::Rollout(what.into())
}

/// Rolls out one episode as described and returns the JSON document.
pub fn rollout_json(request: &RolloutRequest) -> Result<Value, EnvError> {
    let info = task_info(&request.task)?;
    let config = match &request.config {
        Some(c) => c.clone(),
        None => default_config(&request.task)?,
    };
    if std::mem::discriminant(&config) != std::mem::discriminant(&default_config(&request.task)?) {
        return Err(bad(format!(
            "the configuration is not of task `{}`'s family",
            request.task
        )));
    }
    let mut doc = match (info.kind, &config) {
        (TaskKind::StepBased, TaskConfig::BoxPushing(c)) => step_rollout::<BoxPushing>(request, c)?,
        (TaskKind::StepBased, TaskConfig::Reacher(c)) => step_rollout::<Reacher>(request, c)?,
        (TaskKind::StepBased, TaskConfig::HopperJump(c)) => step_rollout::<HopperJump>(request, c)?,
        (TaskKind::StepBased, TaskConfig::BeerPong(c)) => step_rollout::<BeerPong>(request, c)?,
        (TaskKind::StepBased, TaskConfig::TableTennis(c)) => {
            step_rollout::<TableTennis>(request, c)?
        }
        (TaskKind::StepBased, TaskConfig::MetaWorld(c)) => step_rollout::<MetaWorld>(request, c)?,
        (TaskKind::BlackBox, TaskConfig::BoxPushing(c)) => {
            bb_rollout::<BoxPushing>(request, &config, c)?
        }
        (TaskKind::BlackBox, TaskConfig::Reacher(c)) => bb_rollout::<Reacher>(request, &config, c)?,
        (TaskKind::BlackBox, TaskConfig::HopperJump(c)) => {
            bb_rollout::<HopperJump>(request, &config, c)?
        }
        (TaskKind::BlackBox, TaskConfig::BeerPong(c)) => {
            bb_rollout::<BeerPong>(request, &config, c)?
        }
        (TaskKind::BlackBox, TaskConfig::TableTennis(c)) => {
            bb_rollout::<TableTennis>(request, &config, c)?
        }
        (TaskKind::BlackBox, TaskConfig::MetaWorld(c)) => {
            bb_rollout::<MetaWorld>(request, &config, c)?
        }
    };
    doc["task"] = json!(request.task);
    doc["kind"] = json!(info.kind);
    doc["seed"] = json!(request.seed);
    doc["config"] = serde_json::to_value(&config).map_err(|e| bad(e.to_string()))?;
    Ok(doc)
}

fn step_rollout<E: Env>(request: &RolloutRequest, config: &E::Config) -> Result<Value, EnvError> {
    if request.params.is_some() || request.black_box.is_some() {
        return Err(bad(
            "a step-based task takes `actions`, not `params`/`black_box`",
        ));
    }
    let mut env = E::new(config, 0)?;
    let spec = env.spec().clone();
    let actions = request
        .actions
        .clone()
        .unwrap_or_else(|| vec![vec![0.0; spec.act_dim]; spec.max_steps]);
    if actions.len() > spec.max_steps {
        return Err(bad(format!(
            "{} actions for an episode of {} steps",
            actions.len(),
            spec.max_steps
        )));
    }
    let context = match &request.context {
        Some(c) => c.clone(),
        None => {
            let mut c = vec![0.0; env.context_dim()];
            env.sample_context(&mut context_rng(request.seed), &mut c);
            c
        }
    };
    let mut obs = vec![0.0; spec.obs_dim];
    env.reset_with_context(&context, request.seed, &mut obs)?;
    let reset_obs = obs.clone();
    let mut steps = Vec::with_capacity(actions.len());
    let (mut ret, mut success, mut unstable) = (0.0, false, false);
    let mut metrics = Vec::new();
    for (t, a) in actions.iter().enumerate() {
        let s = env.step(a, &mut obs)?;
        let info = serde_json::to_value(&s.info).map_err(|e| bad(e.to_string()))?;
        ret += s.reward;
        success = s.info.success();
        unstable |= s.info.unstable();
        metrics.clear();
        s.info.write_metrics(&mut metrics);
        steps.push(json!({
            "t": t + 1,
            "action": a,
            "obs": obs,
            "reward": s.reward,
            "terminated": s.terminated,
            "truncated": s.truncated,
            "success": s.info.success(),
            "unstable": s.info.unstable(),
            "metrics": metrics_json(&metrics),
            "info": info,
        }));
    }
    Ok(json!({
        "spec": {"obs_dim": spec.obs_dim, "act_dim": spec.act_dim, "max_steps": spec.max_steps, "dt": spec.dt},
        "context": context,
        "reset_obs": reset_obs,
        "steps": steps,
        "final": {
            "return": ret,
            "steps": actions.len(),
            "success": success,
            "unstable": unstable,
            "metrics": metrics_json(&metrics),
        },
    }))
}

/// One episode of the task's registered black-box form, the one training runs (see
/// [`crate::make_episodic_with`]), built from the request's black-box settings.
fn bb_rollout<E: RegisteredBlackBox>(
    request: &RolloutRequest,
    task_config: &TaskConfig,
    config: &E::Config,
) -> Result<Value, EnvError> {
    if request.actions.is_some() {
        return Err(bad("a black-box task takes `params`, not `actions`"));
    }
    let bb_config = match &request.black_box {
        Some(b) => b.clone(),
        None => default_black_box(task_config),
    };
    let bb = E::registered_black_box(&request.task, config, bb_config.clone(), 1)?;
    let params = request
        .params
        .clone()
        .unwrap_or_else(|| vec![0.0; crate::EpisodicBatchEnv::num_params(&bb)]);
    let context = match &request.context {
        Some(c) => c.clone(),
        None => crate::EpisodicBatchEnv::sample_contexts(&bb, &[request.seed])?.remove(0),
    };
    let job = EpisodeJob {
        seed: request.seed,
        context: context.clone(),
        params,
    };
    let (out, record): (EpisodeOutcome, EpisodeRecord) = bb.run_episode_recorded(&job)?;
    let steps: Vec<Value> = record
        .steps
        .iter()
        .enumerate()
        .map(|(t, s)| {
            json!({
                "t": t + 1,
                "action": s.action,
                "obs": s.obs,
                "reward": s.reward,
                "terminated": s.terminated,
                "truncated": s.truncated,
                "success": s.success,
                "unstable": s.unstable,
                "metrics": metrics_json(&s.metrics),
            })
        })
        .collect();
    Ok(json!({
        "black_box": serde_json::to_value(&bb_config).map_err(|e| bad(e.to_string()))?,
        "context": context,
        "params": job.params,
        "reset_obs": record.reset_obs,
        "trajectory": {
            "init_pos": record.init_pos,
            "init_vel": record.init_vel,
            "times": record.times,
            "pos": record.des_pos,
            "vel": record.des_vel,
        },
        "steps": steps,
        "final": {
            "return": out.ret,
            "steps": out.steps,
            "success": out.success,
            "invalid": out.invalid,
            "unstable": out.unstable,
            "metrics": metrics_json(&out.metrics),
        },
    }))
}
