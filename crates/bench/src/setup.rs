//! Run setup: the one place where a method, a table's rows and a task name become what a
//! run trains (the algorithm's configuration, [`algo_config`]) and what it trains on (the
//! task, [`resolve_task`]).
//!
//! [`resolve_task`] gives a [`TaskSetup`]: the registered task, its configuration and,
//! for the black-box methods, the black-box settings with the table's movement-primitive
//! rows applied (`basis_functions`, `zero_basis`, `zero_goal_basis`, `weight_scale`). The
//! run saves it in `config.toml`; a resumed run compares the saved setup with the one
//! its experiment file resolves to now, so a row that changes the task cannot slip past
//! the checkpoint. NDP's `basis_functions` and `weight_scale` are its own network's
//! settings and live in its algorithm configuration.

use algos::policy::CovarianceKind;
use algos::{AlgoConfig, BbrlPpoConfig, EpisodicConfig, PpoConfig, Task};
use serde::{Deserialize, Serialize};

use crate::BenchError;
use crate::config::{Covariance, Hyper, Method};

/// The number of parallel environment copies for PPO: about `number_samples / horizon`,
/// adjusted down to a divisor of `number_samples`.
pub fn ppo_num_envs(number_samples: u64, horizon: usize) -> usize {
    let target = number_samples.div_ceil(horizon.max(1) as u64).max(1);
    (1..=target)
        .rev()
        .find(|n| number_samples.is_multiple_of(*n))
        .unwrap_or(1) as usize
}

fn need<T: Copy>(value: Option<T>, row: &str, method: Method) -> Result<T, BenchError> {
    value.ok_or_else(|| {
        BenchError::Unsupported(format!("{} needs the row `{row}`", method.display_name()))
    })
}

fn activation(a: crate::config::Activation) -> algos::nn::Activation {
    match a {
        crate::config::Activation::Tanh => algos::nn::Activation::Tanh,
        crate::config::Activation::Relu => algos::nn::Activation::Relu,
    }
}

/// Turns a table column into the algorithm's configuration.
pub fn algo_config(
    method: Method,
    h: &Hyper,
    task: &envs::TaskInfo,
    iterations: u64,
) -> Result<AlgoConfig, BenchError> {
    match method {
        Method::Ppo => Ok(AlgoConfig::Ppo(ppo_config(method, h, task, iterations)?)),
        Method::BbrlPpo => Ok(AlgoConfig::BbrlPpo(BbrlPpoConfig {
            episodic: episodic_config(h),
            ratio_clip: need(h.ratio_clip, "ratio_clip", method)?,
            critic_clip: h.critic_clip.unwrap_or(0.0),
        })),
        Method::BbrlTrpl => bbrl_trpl_config(h),
        Method::Ndp => Ok(AlgoConfig::Ndp(algos::NdpConfig {
            ppo: ppo_config(method, h, task, iterations)?,
            num_basis: need(h.basis_functions, "basis_functions", method)? as usize,
            weight_scale: need(h.weight_scale, "weight_scale", method)?,
            ..algos::NdpConfig::default()
        })),
    }
}

/// The PPO part of a step-based column (PPO, and NDP's PPO settings).
fn ppo_config(
    method: Method,
    h: &Hyper,
    task: &envs::TaskInfo,
    iterations: u64,
) -> Result<PpoConfig, BenchError> {
    let critic_layers = h.hidden_layers_critic.clone().unwrap_or_default();
    let clip = need(h.normalization_clip, "normalization_clip", method)?;
    Ok(PpoConfig {
        number_samples: h.number_samples as usize,
        num_envs: ppo_num_envs(h.number_samples, task.max_steps),
        epochs: h.epochs as usize,
        learning_rate: h.learning_rate,
        epochs_critic: need(h.epochs_critic, "epochs_critic", method)? as usize,
        lr_critic: need(h.lr_critic, "lr_critic", method)?,
        number_minibatches: need(h.number_minibatches, "number_minibatches", method)? as usize,
        hidden_layers_policy: h.hidden_layers_policy.clone(),
        hidden_layers_critic: critic_layers,
        hidden_activation: activation(h.hidden_activation),
        initial_std: h.initial_std,
        discount: need(h.discount, "discount", method)?,
        gae_lambda: need(h.gae_lambda, "gae_lambda", method)?,
        ratio_clip: need(h.ratio_clip, "ratio_clip", method)?,
        critic_clip: need(h.critic_clip, "critic_clip", method)?,
        entropy_loss_penalty: h.entropy_coefficient,
        normalize_observations: need(h.normalize_observations, "normalize_observations", method)?,
        normalize_rewards: need(h.normalize_rewards, "normalize_rewards", method)?,
        clip_observations: clip,
        clip_rewards: clip,
        // The learning rate decays linearly to zero over the run.
        lr_decay_iterations: iterations,
        ..PpoConfig::default()
    })
}

/// The rows both black-box columns share.
fn episodic_config(h: &Hyper) -> EpisodicConfig {
    EpisodicConfig {
        number_samples: h.number_samples as usize,
        epochs: h.epochs as usize,
        learning_rate: h.learning_rate,
        use_critic: h.use_critic,
        epochs_critic: h.epochs_critic.unwrap_or(0) as usize,
        lr_critic: h.lr_critic.unwrap_or(h.learning_rate),
        hidden_layers_policy: h.hidden_layers_policy.clone(),
        hidden_layers_critic: h.hidden_layers_critic.clone().unwrap_or_default(),
        hidden_activation: activation(h.hidden_activation),
        initial_std: h.initial_std,
        covariance: match h.covariance {
            None | Some(Covariance::Diagonal) => CovarianceKind::Diagonal,
            Some(Covariance::Full) => CovarianceKind::Full,
        },
        entropy_loss_penalty: h.entropy_coefficient,
        ..EpisodicConfig::default()
    }
}

fn bbrl_trpl_config(h: &Hyper) -> Result<AlgoConfig, BenchError> {
    let method = Method::BbrlTrpl;
    Ok(AlgoConfig::BbrlTrpl(algos::BbrlTrplConfig {
        episodic: episodic_config(h),
        epsilon_mean: need(h.eps_mean, "eps_mean", method)?,
        epsilon_cov: need(h.eps_cov, "eps_cov", method)?,
        trust_region_loss_weight: need(
            h.trust_region_loss_weight,
            "trust_region_loss_weight",
            method,
        )?,
        ..algos::BbrlTrplConfig::default()
    }))
}

/// The task a run trains on, fully resolved.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TaskSetup {
    /// Registered task name.
    pub task: String,
    /// The task family's configuration.
    pub config: envs::TaskConfig,
    /// The black-box settings (black-box methods only): movement primitive, gains, grid.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub black_box: Option<envs::BlackBoxConfig>,
}

/// Resolves what `method` trains on for the registered task `task` under the table
/// column `h`.
///
/// For the black-box methods the movement-primitive rows configure the task's primitive:
/// a row that is absent keeps the task's default, a row that is present replaces it. The
/// result is validated by building the primitive, so a count the generator cannot take
/// is refused here with the row's name.
pub fn resolve_task(method: Method, h: &Hyper, task: &str) -> Result<TaskSetup, BenchError> {
    let config = envs::default_config(task)?;
    let black_box = if method.is_black_box() {
        let mut bb = envs::default_black_box(&config);
        let (basis, zero_start, zero_goal) = bb.mp.basis_counts();
        let rows = [
            ("basis_functions", h.basis_functions, basis),
            ("zero_basis", h.zero_basis, zero_start),
            ("zero_goal_basis", h.zero_goal_basis, zero_goal),
        ];
        let counts = rows.map(|(_, row, default)| row.map_or(default, |n| n as usize));
        bb.mp = bb.mp.with_basis_counts(counts[0], counts[1], counts[2]);
        if let Some(scale) = h.weight_scale {
            bb.mp = bb.mp.with_weight_scale(scale);
        }
        if let Some(tau) = h.primitive_tau {
            if bb.mp.common().learn_tau {
                return Err(BenchError::Unsupported(format!(
                    "primitive_tau: task `{task}` learns its primitive's duration, so a \
                     fixed one does not apply"
                )));
            }
            bb.mp = bb.mp.with_tau(Some(tau));
        }
        if let Err(e) = bb.mp.build() {
            let changed: Vec<String> = rows
                .iter()
                .zip(counts)
                .filter(|((_, row, default), _)| row.is_some_and(|n| n as usize != *default))
                .map(|((name, _, default), n)| format!("{name} = {n} (the task's is {default})"))
                .chain(h.primitive_tau.map(|tau| format!("primitive_tau = {tau}")))
                .collect();
            return Err(BenchError::Unsupported(format!(
                "the movement-primitive rows do not fit task `{task}`: {}: {e}",
                if changed.is_empty() {
                    "weight_scale".to_string()
                } else {
                    changed.join(", ")
                }
            )));
        }
        Some(bb)
    } else {
        None
    };
    Ok(TaskSetup {
        task: task.to_string(),
        config,
        black_box,
    })
}

impl TaskSetup {
    /// Movement-primitive parameters per episode (0 for step-based setups).
    pub fn num_params(&self) -> Result<usize, BenchError> {
        match &self.black_box {
            None => Ok(0),
            Some(bb) => Ok(bb
                .mp
                .build()
                .map_err(|e| BenchError::Unsupported(e.to_string()))?
                .num_params()),
        }
    }

    /// The task object `algorithm` trains on, with `threads` workers for episodes.
    pub fn build(&self, algorithm: &AlgoConfig, threads: usize) -> Result<Task, BenchError> {
        Ok(match (algorithm, &self.black_box) {
            (AlgoConfig::Ppo(c), None) => Task::Step(envs::make_vec_env_with(
                &self.task,
                &self.config,
                c.num_envs,
            )?),
            (AlgoConfig::Ndp(c), None) => Task::Step(envs::make_vec_env_with(
                &self.task,
                &self.config,
                c.ppo.num_envs,
            )?),
            (AlgoConfig::BbrlPpo(_) | AlgoConfig::BbrlTrpl(_), Some(bb)) => Task::Episodic(
                envs::make_episodic_with(&self.task, &self.config, bb.clone(), threads)?,
            ),
            _ => {
                return Err(BenchError::Unsupported(format!(
                    "the task setup of `{}` does not match the algorithm (a step-based \
                     method needs no black-box settings, a black-box method needs them)",
                    self.task
                )));
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::ExperimentConfig;
    use std::path::Path;

    fn column(table: u8, method: &str) -> ExperimentConfig {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
        ExperimentConfig::load(&root.join(format!("table{table}/{method}.toml"))).unwrap()
    }

    /// The shipped black-box columns give the task's own primitive: their basis rows are
    /// the task's counts, so resolving changes nothing but the weight scale and (Table 4)
    /// the duration.
    #[test]
    fn shipped_black_box_columns_keep_the_task_primitive() {
        for table in 1..=6u8 {
            for method in ["bbrl_trpl", "bbrl_ppo"] {
                let exp = column(table, method);
                for variant in &exp.tasks {
                    let task = variant.task_for(exp.method);
                    let setup = resolve_task(exp.method, &exp.hyper, &task).unwrap();
                    let bb = setup.black_box.as_ref().expect("black-box settings");
                    let default = envs::default_black_box(&envs::default_config(&task).unwrap());
                    let scale = exp.hyper.weight_scale.unwrap_or(default.mp.weight_scale());
                    let tau = exp.hyper.primitive_tau.or(default.mp.tau());
                    assert_eq!(
                        bb.mp,
                        default.mp.clone().with_weight_scale(scale).with_tau(tau),
                        "table {table} {method} {task}"
                    );
                    assert_eq!(
                        setup.num_params().unwrap(),
                        envs::task_info(&task).unwrap().num_params,
                        "table {table} {method} {task}"
                    );
                }
            }
        }
    }

    /// A basis row that differs from the task's configures the primitive: more basis
    /// functions, more parameters per episode, and an episode runs with them.
    #[test]
    fn basis_rows_configure_the_primitive() {
        let mut exp = column(1, "bbrl_trpl");
        let task = exp.tasks[0].task_for(exp.method);
        let base = resolve_task(exp.method, &exp.hyper, &task).unwrap();
        let (basis, zero, _) = base.black_box.as_ref().unwrap().mp.basis_counts();
        exp.hyper.basis_functions = Some(basis as u32 + 2);
        let more = resolve_task(exp.method, &exp.hyper, &task).unwrap();
        let dof = base.black_box.as_ref().unwrap().mp.num_dof();
        assert_eq!(
            more.num_params().unwrap(),
            base.num_params().unwrap() + 2 * dof
        );
        assert_eq!(
            more.black_box.as_ref().unwrap().mp.basis_counts(),
            (basis + 2, zero, 0)
        );
        let algorithm =
            algo_config(exp.method, &exp.hyper, &envs::task_info(&task).unwrap(), 1).unwrap();
        let Task::Episodic(env) = more.build(&algorithm, 1).unwrap() else {
            panic!("a black-box task")
        };
        assert_eq!(env.num_params(), more.num_params().unwrap());
        let context = env.sample_contexts(&[3]).unwrap().remove(0);
        let out = env
            .run_episodes(&[envs::EpisodeJob {
                seed: 3,
                context,
                params: vec![0.1; env.num_params()],
            }])
            .unwrap();
        assert!(out[0].ret.is_finite());
    }

    /// Table 6's black-box columns train on table tennis' documented black-box form:
    /// the policy's τ and delay in normalised units (zero parameters: both at the middle
    /// of their ranges, a valid trajectory; in seconds τ = 0 is rejected) and a rejected
    /// episode counting the horizon against the budget.
    #[test]
    fn table_tennis_trains_on_its_normalised_black_box_form() {
        for method in ["bbrl_trpl", "bbrl_ppo"] {
            let exp = column(6, method);
            let task = exp.tasks[0].task_for(exp.method);
            let setup = resolve_task(exp.method, &exp.hyper, &task).unwrap();
            let algorithm =
                algo_config(exp.method, &exp.hyper, &envs::task_info(&task).unwrap(), 1).unwrap();
            let Task::Episodic(env) = setup.build(&algorithm, 1).unwrap() else {
                panic!("a black-box task")
            };
            let context = env.sample_contexts(&[3]).unwrap().remove(0);
            let zero = envs::EpisodeJob {
                seed: 3,
                context,
                params: vec![0.0; env.num_params()],
            };
            // u_τ = 5: beyond the normalised range |u| ≤ 2.
            let mut far = zero.clone();
            far.params[0] = 5.0;
            let out = env.run_episodes(&[zero, far]).unwrap();
            assert!(
                !out[0].invalid && out[0].steps > 0,
                "{method}: {:?}",
                out[0]
            );
            assert!(out[1].invalid, "{method}: {:?}", out[1]);
            assert_eq!(out[1].steps, env.episode_steps(), "{method}");
        }
    }

    /// A count the generator cannot take is refused with the row's name.
    #[test]
    fn a_basis_count_the_primitive_cannot_take_is_refused_by_name() {
        let mut exp = column(3, "bbrl_trpl");
        let task = exp.tasks[0].task_for(exp.method);
        exp.hyper.basis_functions = Some(0);
        exp.hyper.zero_basis = Some(0);
        let err = resolve_task(exp.method, &exp.hyper, &task)
            .unwrap_err()
            .to_string();
        assert!(err.contains("basis_functions = 0"), "{err}");
    }

    /// Step-based methods train on the step-based task without black-box settings, and
    /// a setup that does not match the algorithm is an error, not a wrong task.
    #[test]
    fn step_based_setups_have_no_black_box_settings() {
        let exp = column(2, "ppo");
        let task = exp.tasks[0].task_for(exp.method);
        let setup = resolve_task(exp.method, &exp.hyper, &task).unwrap();
        assert!(setup.black_box.is_none());
        let bb = column(2, "bbrl_trpl");
        let bb_task = bb.tasks[0].task_for(bb.method);
        let algorithm =
            algo_config(bb.method, &bb.hyper, &envs::task_info(&bb_task).unwrap(), 1).unwrap();
        assert!(setup.build(&algorithm, 1).is_err());
    }

    /// The `primitive_tau` row: absent keeps the task's primitive, which runs over the
    /// whole episode; 0.8 s on hopper jump's 2 s episode makes the same weights play the
    /// movement in the first 0.8 s and hold its end point afterwards; a step-based
    /// column with the row, or a non-positive τ, is refused by name.
    #[test]
    fn the_primitive_tau_row_sets_how_long_the_primitive_runs() {
        let mut exp = column(4, "bbrl_trpl");
        let task = exp.tasks[0].task_for(exp.method);
        let mp = |exp: &ExperimentConfig| {
            let setup = resolve_task(exp.method, &exp.hyper, &task).unwrap();
            setup.black_box.unwrap().mp.build().unwrap()
        };
        // Table 4's default is 0.8 s (a documented deviation); without the row the
        // primitive is the task's own.
        assert_eq!(exp.hyper.primitive_tau, Some(0.8));
        exp.hyper.primitive_tau = None;
        let whole = mp(&exp);
        assert_eq!(whole.config().tau(), None);
        exp.hyper.primitive_tau = Some(0.8);
        let short = mp(&exp);
        assert_eq!(short.config().tau(), Some(0.8));
        assert_eq!(short.num_params(), whole.num_params());
        assert_eq!(short.num_times(), whole.num_times());
        let params: Vec<f64> = (0..whole.num_params())
            .map(|i| ((i * 7 % 11) as f64 - 5.0) / 2.0)
            .collect();
        let dof = whole.num_dof();
        let start = vec![0.1; dof];
        let zero = vec![0.0; dof];
        let a = whole.trajectory(&params, 0.0, &start, &zero).unwrap();
        let b = short.trajectory(&params, 0.0, &start, &zero).unwrap();
        let at = |t: &movprim::Trajectory, time: f64| {
            let i = t
                .times
                .iter()
                .position(|&x| (x - time).abs() < 1e-9)
                .unwrap();
            t.pos_at(i).to_vec()
        };
        // The phase reaches 1 at τ: the short primitive is at the whole one's end point
        // at 0.8 s and stays there to the end of the episode.
        let end = at(&a, a.times[a.num_times() - 1]);
        for time in [0.8, 1.2, a.times[a.num_times() - 1]] {
            for (x, y) in at(&b, time).iter().zip(&end) {
                assert!((x - y).abs() < 1e-9, "t = {time}: {x} vs {y}");
            }
        }
        // Halfway through its 0.8 s it is where the whole primitive is at 1 s.
        for (x, y) in at(&b, 0.4).iter().zip(&at(&a, 1.0)) {
            assert!((x - y).abs() < 1e-9, "{x} vs {y}");
        }
        assert_ne!(at(&b, 0.4), at(&a, 0.4));

        let text = |file: &str, row: &str| {
            std::fs::read_to_string(
                Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../../configs/{file}")),
            )
            .unwrap()
            .replace("[hyper]\n", &format!("[hyper]\n{row}\n"))
        };
        let err =
            ExperimentConfig::parse(&text("table4/ppo.toml", "primitive_tau = 0.8")).unwrap_err();
        assert!(
            err.contains("hyper.primitive_tau does nothing for PPO"),
            "{err}"
        );
        let err = ExperimentConfig::parse(&text("table5/bbrl_trpl.toml", "primitive_tau = 0.0"))
            .unwrap_err();
        assert!(
            err.contains("hyper.primitive_tau must be finite and > 0"),
            "{err}"
        );
    }

    /// The `covariance` row: absent is the diagonal of every shipped column, `full`
    /// gives both black-box methods a Cholesky-factored covariance, and a step-based
    /// column with the row is refused by name.
    #[test]
    fn the_covariance_row_selects_the_black_box_covariance() {
        let kind = |exp: &ExperimentConfig| {
            let task = exp.tasks[0].task_for(exp.method);
            let info = envs::task_info(&task).unwrap();
            match algo_config(exp.method, &exp.hyper, &info, 1).unwrap() {
                AlgoConfig::BbrlTrpl(c) => c.episodic.covariance,
                AlgoConfig::BbrlPpo(c) => c.episodic.covariance,
                other => panic!("not black-box: {other:?}"),
            }
        };
        for method in ["bbrl_trpl", "bbrl_ppo"] {
            let mut exp = column(5, method);
            assert_eq!(exp.hyper.covariance, None);
            assert_eq!(kind(&exp), CovarianceKind::Diagonal);
            exp.hyper.covariance = Some(Covariance::Full);
            assert_eq!(kind(&exp), CovarianceKind::Full);
            exp.hyper.covariance = Some(Covariance::Diagonal);
            assert_eq!(kind(&exp), CovarianceKind::Diagonal);
        }
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/table5/ppo.toml"),
        )
        .unwrap()
        .replace("[hyper]\n", "[hyper]\ncovariance = \"full\"\n");
        let err = ExperimentConfig::parse(&text).unwrap_err();
        assert!(
            err.contains("hyper.covariance does nothing for PPO"),
            "{err}"
        );
        let bad = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/table5/bbrl_trpl.toml"),
        )
        .unwrap()
        .replace("[hyper]\n", "[hyper]\ncovariance = \"dense\"\n");
        assert!(ExperimentConfig::parse(&bad).is_err());
    }
}
