//! The task registry: stable names → step-based or black-box environments.
//!
//! Step-based names: `box_pushing_dense`, `box_pushing_temporal_sparse`,
//! `box_pushing_temporal_spatial_sparse`, `reacher5d_dense`, `reacher5d_sparse`,
//! `hopper_jump`, `beer_pong`, `table_tennis_4d`, the eight Meta-World ML1 tasks of
//! Table 3 `metaworld_{reach, push, pick_place, door_open, drawer_close, button_press,
//! window_open, peg_insert_side}` and forty-two more (`metaworld_{reach_wall, push_wall,
//! pick_place_wall, drawer_open, window_close, button_press_wall, button_press_topdown,
//! button_press_topdown_wall, door_close, plate_slide, handle_press, handle_press_side,
//! plate_slide_side, plate_slide_back, plate_slide_back_side, handle_pull,
//! handle_pull_side, coffee_button, faucet_open, faucet_close, dial_turn,
//! hand_insert, pick_out_of_hole, push_back, sweep, sweep_into, soccer, coffee_push,
//! coffee_pull, stick_push, stick_pull, basketball, bin_picking, door_lock, door_unlock,
//! box_close, peg_unplug_side, shelf_place, hammer, lever_pull, disassemble, assembly}`);
//! the black-box forms carry the suffix `_bb`. Most families
//! use the same configuration in both forms; hopper jump pays its step-based reward in
//! `hopper_jump` and its episodic (non-Markovian) reward in `hopper_jump_bb`, and beer
//! pong's step-based form releases the ball at a fixed step and simulates the rest of the
//! throw in one step. Each name maps to a task family and its
//! default configuration ([`TaskConfig`]); the `*_with` functions take an explicit
//! configuration (e.g. another reward preset), which a run records.

use std::path::PathBuf;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use crate::assets;
use crate::blackbox::{self, BlackBoxConfig, RegisteredBlackBox};
use crate::env::Env;
use crate::env::EpisodicTask;
use crate::tasks::beer_pong::{BeerPong, BeerPongConfig, BeerPongForm, BeerPongPreset};
use crate::tasks::box_pushing::{BoxPushing, BoxPushingConfig, BoxPushingPreset, BoxPushingReward};
use crate::tasks::hopper_jump::{HopperJump, HopperJumpConfig, HopperPreset, HopperReward};
use crate::tasks::metaworld::{MetaWorld, MetaWorldConfig, MetaWorldTask};
use crate::tasks::reacher::{Reacher, ReacherConfig, ReacherReward};
use crate::tasks::table_tennis::{TableTennis, TableTennisConfig};
use crate::vec_env::VecOf;
use crate::{EnvError, EpisodicBatchEnv, VecEnv};

/// Whether a registered task is stepped by the policy or run as whole episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TaskKind {
    /// Observation → action every control step ([`crate::VecEnv`]).
    StepBased,
    /// Context → parameters → one episode ([`crate::EpisodicBatchEnv`]).
    BlackBox,
}

impl TaskKind {
    fn describe(self) -> &'static str {
        match self {
            TaskKind::StepBased => "step-based",
            TaskKind::BlackBox => "black-box",
        }
    }
}

/// The configuration of any registered task family.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum TaskConfig {
    /// Box pushing.
    BoxPushing(BoxPushingConfig),
    /// The 5-link reacher.
    Reacher(ReacherConfig),
    /// Hopper jump.
    HopperJump(HopperJumpConfig),
    /// Beer pong.
    BeerPong(BeerPongConfig),
    /// Table tennis with the four-dimensional context.
    TableTennis(TableTennisConfig),
    /// A Meta-World ML1 task.
    MetaWorld(MetaWorldConfig),
}

/// Dimensions and facts about a registered task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TaskInfo {
    /// Registry name.
    pub name: String,
    /// Step-based or black-box.
    pub kind: TaskKind,
    /// Observation length (step-based view).
    pub obs_dim: usize,
    /// Action length (step-based view).
    pub act_dim: usize,
    /// Context length (black-box view).
    pub context_dim: usize,
    /// Movement-primitive parameters per episode (0 for step-based tasks).
    pub num_params: usize,
    /// Control steps of a full episode.
    pub max_steps: usize,
    /// Seconds per control step.
    pub dt: f64,
    /// Model file, relative to the asset folder.
    pub model_file: String,
}

#[derive(Clone, Copy)]
struct Entry {
    name: &'static str,
    kind: TaskKind,
    model_file: &'static str,
    config: EntryConfig,
}

/// Where an entry's default configuration comes from.
#[derive(Clone, Copy)]
enum EntryConfig {
    /// A fixed constructor.
    Fixed(fn() -> TaskConfig),
    /// A Meta-World task's default configuration.
    MetaWorld(MetaWorldTask),
}

impl Entry {
    fn config(&self) -> TaskConfig {
        match self.config {
            EntryConfig::Fixed(config) => config(),
            EntryConfig::MetaWorld(task) => metaworld(task),
        }
    }
}

fn box_pushing(reward: BoxPushingReward) -> TaskConfig {
    TaskConfig::BoxPushing(BoxPushingConfig::new(reward, BoxPushingPreset::Paper))
}

fn beer_pong(form: BeerPongForm) -> TaskConfig {
    TaskConfig::BeerPong(BeerPongConfig::new(form, BeerPongPreset::Code))
}

fn hopper(reward: HopperReward) -> TaskConfig {
    TaskConfig::HopperJump(HopperJumpConfig::new(reward, HopperPreset::Code))
}

fn metaworld(task: MetaWorldTask) -> TaskConfig {
    TaskConfig::MetaWorld(MetaWorldConfig::new(task))
}

fn reacher(reward: ReacherReward) -> TaskConfig {
    TaskConfig::Reacher(ReacherConfig {
        reward,
        ..ReacherConfig::default()
    })
}

/// The black-box form's configuration: the step-based one unless a second one is given.
macro_rules! bb_config {
    ($cfg:expr) => {
        $cfg
    };
    ($cfg:expr, $bb_cfg:expr) => {
        $bb_cfg
    };
}

macro_rules! entries {
    ($( $name:literal, $bb:literal, $model:expr, $cfg:expr $(, $bb_cfg:expr)?; )*) => {
        &[ $(
            Entry {
                name: $name,
                kind: TaskKind::StepBased,
                model_file: $model,
                config: EntryConfig::Fixed(|| $cfg),
            },
            Entry {
                name: $bb,
                kind: TaskKind::BlackBox,
                model_file: $model,
                config: EntryConfig::Fixed(|| bb_config!($cfg $(, $bb_cfg)?)),
            },
        )* ]
    };
}

/// The rows of the families other than Meta-World.
static FIXED_ENTRIES: &[Entry] = entries! {
    "box_pushing_dense", "box_pushing_dense_bb", assets::model_files::BOX_PUSHING,
        box_pushing(BoxPushingReward::Dense);
    "box_pushing_temporal_sparse", "box_pushing_temporal_sparse_bb", assets::model_files::BOX_PUSHING,
        box_pushing(BoxPushingReward::TemporalSparse);
    "box_pushing_temporal_spatial_sparse", "box_pushing_temporal_spatial_sparse_bb",
        assets::model_files::BOX_PUSHING, box_pushing(BoxPushingReward::TemporalSpatialSparse);
    "reacher5d_dense", "reacher5d_dense_bb", assets::model_files::REACHER_5,
        reacher(ReacherReward::Dense);
    "reacher5d_sparse", "reacher5d_sparse_bb", assets::model_files::REACHER_5,
        reacher(ReacherReward::Sparse);
    "hopper_jump", "hopper_jump_bb", assets::model_files::HOPPER_JUMP,
        hopper(HopperReward::StepBased), hopper(HopperReward::Episodic);
    "beer_pong", "beer_pong_bb", assets::model_files::BEER_PONG,
        beer_pong(BeerPongForm::StepBased), beer_pong(BeerPongForm::Episodic);
    "table_tennis_4d", "table_tennis_4d_bb", assets::model_files::TABLE_TENNIS,
        TaskConfig::TableTennis(TableTennisConfig::default());
};

/// Every row: the fixed ones, then per Meta-World task (in [`MetaWorldTask::ALL`] order)
/// its step-based and black-box rows, named and modelled by the task's own description.
fn entries() -> &'static [Entry] {
    static ALL: OnceLock<Vec<Entry>> = OnceLock::new();
    ALL.get_or_init(|| {
        let mut all = FIXED_ENTRIES.to_vec();
        for task in MetaWorldTask::ALL {
            let spec = task.spec();
            // The black-box name lives as long as the registry (built once per process).
            let bb: &'static str = Box::leak(format!("{}_bb", spec.name).into_boxed_str());
            for (name, kind) in [(spec.name, TaskKind::StepBased), (bb, TaskKind::BlackBox)] {
                all.push(Entry {
                    name,
                    kind,
                    model_file: spec.model_file,
                    config: EntryConfig::MetaWorld(task),
                });
            }
        }
        all
    })
}

fn entry(name: &str) -> Result<&'static Entry, EnvError> {
    entries()
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| EnvError::UnknownTask(name.to_string()))
}

fn entry_of_kind(name: &str, kind: TaskKind) -> Result<&'static Entry, EnvError> {
    let e = entry(name)?;
    if e.kind == kind {
        Ok(e)
    } else {
        Err(EnvError::WrongTaskKind {
            name: name.to_string(),
            requested: kind.describe(),
            actual: e.kind.describe(),
        })
    }
}

/// Every registered name, step-based and black-box.
pub fn task_names() -> Vec<&'static str> {
    entries().iter().map(|e| e.name).collect()
}

/// The registered names of one kind.
pub fn task_names_of(kind: TaskKind) -> Vec<&'static str> {
    entries()
        .iter()
        .filter(|e| e.kind == kind)
        .map(|e| e.name)
        .collect()
}

/// The default configuration of a registered task.
pub fn default_config(name: &str) -> Result<TaskConfig, EnvError> {
    Ok(entry(name)?.config())
}

/// A batch of `num_envs` copies of a step-based task with its default configuration.
pub fn make_vec_env(name: &str, num_envs: usize) -> Result<Box<dyn VecEnv>, EnvError> {
    let e = entry_of_kind(name, TaskKind::StepBased)?;
    make_vec_env_with(name, &e.config(), num_envs)
}

/// A batch of `num_envs` copies of a step-based task with an explicit configuration
/// (which must be of the task's family).
pub fn make_vec_env_with(
    name: &str,
    config: &TaskConfig,
    num_envs: usize,
) -> Result<Box<dyn VecEnv>, EnvError> {
    entry_of_kind(name, TaskKind::StepBased)?;
    check_family(name, config)?;
    Ok(match config {
        TaskConfig::BoxPushing(c) => Box::new(VecOf::<BoxPushing>::new(name, c, num_envs)?),
        TaskConfig::Reacher(c) => Box::new(VecOf::<Reacher>::new(name, c, num_envs)?),
        TaskConfig::HopperJump(c) => Box::new(VecOf::<HopperJump>::new(name, c, num_envs)?),
        TaskConfig::BeerPong(c) => Box::new(VecOf::<BeerPong>::new(name, c, num_envs)?),
        TaskConfig::TableTennis(c) => Box::new(VecOf::<TableTennis>::new(name, c, num_envs)?),
        TaskConfig::MetaWorld(c) => Box::new(VecOf::<MetaWorld>::new(name, c, num_envs)?),
    })
}

/// A black-box task with its default configuration; `threads` = 0 runs batches on the
/// caller's rayon pool (one thread per core by default), n > 0 on a pool of n threads.
pub fn make_episodic(name: &str, threads: usize) -> Result<Box<dyn EpisodicBatchEnv>, EnvError> {
    let e = entry_of_kind(name, TaskKind::BlackBox)?;
    let config = e.config();
    let bb = default_black_box(&config);
    make_episodic_with(name, &config, bb, threads)
}

/// A black-box task with explicit task and black-box configurations.
///
/// Each family's black-box form is [`BlackBox::new`](blackbox::BlackBox::new) of its
/// task, except table tennis:
/// [`table_tennis::black_box`](crate::tasks::table_tennis::black_box), which adds what
/// its [`TableTennisConfig`] says about the policy's units of τ and the delay
/// (`time_params`; by default normalised, a [`blackbox::ParamMap`]) and about rejected
/// episodes (`rejected_episode_steps` interactions and the reference's metrics).
/// [`TableTennisConfig::literal`] gives the reference's interface read literally:
/// seconds, 0 interactions per rejection. [`crate::rollout_json`] builds the same form.
pub fn make_episodic_with(
    name: &str,
    config: &TaskConfig,
    bb: BlackBoxConfig,
    threads: usize,
) -> Result<Box<dyn EpisodicBatchEnv>, EnvError> {
    entry_of_kind(name, TaskKind::BlackBox)?;
    check_family(name, config)?;
    Ok(match config {
        TaskConfig::BoxPushing(c) => {
            Box::new(BoxPushing::registered_black_box(name, c, bb, threads)?)
        }
        TaskConfig::Reacher(c) => Box::new(Reacher::registered_black_box(name, c, bb, threads)?),
        TaskConfig::HopperJump(c) => {
            Box::new(HopperJump::registered_black_box(name, c, bb, threads)?)
        }
        TaskConfig::BeerPong(c) => Box::new(BeerPong::registered_black_box(name, c, bb, threads)?),
        TaskConfig::TableTennis(c) => {
            Box::new(TableTennis::registered_black_box(name, c, bb, threads)?)
        }
        TaskConfig::MetaWorld(c) => {
            Box::new(MetaWorld::registered_black_box(name, c, bb, threads)?)
        }
    })
}

// Every family but table tennis (which overrides it in its module) is offered as
// `BlackBox::new` of its task.
impl RegisteredBlackBox for BoxPushing {}
impl RegisteredBlackBox for Reacher {}
impl RegisteredBlackBox for HopperJump {}
impl RegisteredBlackBox for BeerPong {}
impl RegisteredBlackBox for MetaWorld {}

/// The paper's black-box settings (primitive, PD gains, grid) of a task configuration.
pub fn default_black_box(config: &TaskConfig) -> BlackBoxConfig {
    match config {
        TaskConfig::BoxPushing(c) => BoxPushing::default_black_box(c),
        TaskConfig::Reacher(c) => Reacher::default_black_box(c),
        TaskConfig::HopperJump(c) => HopperJump::default_black_box(c),
        TaskConfig::BeerPong(c) => BeerPong::default_black_box(c),
        TaskConfig::TableTennis(c) => TableTennis::default_black_box(c),
        TaskConfig::MetaWorld(c) => MetaWorld::default_black_box(c),
    }
}

fn family_of(config: &TaskConfig) -> &'static str {
    match config {
        TaskConfig::BoxPushing(_) => "box_pushing",
        TaskConfig::Reacher(_) => "reacher",
        TaskConfig::HopperJump(_) => "hopper_jump",
        TaskConfig::BeerPong(_) => "beer_pong",
        TaskConfig::TableTennis(_) => "table_tennis",
        TaskConfig::MetaWorld(_) => "metaworld",
    }
}

fn check_family(name: &str, config: &TaskConfig) -> Result<(), EnvError> {
    let default = default_config(name)?;
    if family_of(&default) == family_of(config) {
        Ok(())
    } else {
        Err(EnvError::InvalidConfig {
            what: format!(
                "task `{name}` is of family `{}`, the configuration of `{}`",
                family_of(&default),
                family_of(config)
            ),
        })
    }
}

/// Dimensions, horizon, control period, kind and model file of a registered task.
///
/// Builds one copy of the task (the model is parsed once per process) so that the
/// numbers are those of the loaded model.
pub fn task_info(name: &str) -> Result<TaskInfo, EnvError> {
    let e = entry(name)?;
    let config = e.config();
    let (spec, context_dim) = match &config {
        TaskConfig::BoxPushing(c) => spec_of::<BoxPushing>(c)?,
        TaskConfig::Reacher(c) => spec_of::<Reacher>(c)?,
        TaskConfig::HopperJump(c) => spec_of::<HopperJump>(c)?,
        TaskConfig::BeerPong(c) => spec_of::<BeerPong>(c)?,
        TaskConfig::TableTennis(c) => spec_of::<TableTennis>(c)?,
        TaskConfig::MetaWorld(c) => spec_of::<MetaWorld>(c)?,
    };
    let num_params = match e.kind {
        TaskKind::StepBased => 0,
        TaskKind::BlackBox => blackbox::num_params(&default_black_box(&config))?,
    };
    Ok(TaskInfo {
        name: name.to_string(),
        kind: e.kind,
        obs_dim: spec.obs_dim,
        act_dim: spec.act_dim,
        context_dim,
        num_params,
        max_steps: spec.max_steps,
        dt: spec.dt,
        model_file: e.model_file.to_string(),
    })
}

fn spec_of<E: Env>(config: &E::Config) -> Result<(crate::StepSpec, usize), EnvError> {
    let env = E::new(config, 0)?;
    Ok((env.spec().clone(), env.context_dim()))
}

/// SHA-256 of every file the model of task `name` loads (model, includes, meshes), for
/// provenance.
pub fn model_files_sha256(name: &str) -> Result<Vec<(PathBuf, String)>, EnvError> {
    assets::model_file_digests(entry(name)?.model_file)
}

/// The model file of a registered task, relative to the asset folder.
pub fn model_file(name: &str) -> Result<&'static str, EnvError> {
    Ok(entry(name)?.model_file)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn metaworld_rows_come_from_the_task_list_in_its_order() {
        let names = task_names();
        assert_eq!(names[0], "box_pushing_dense");
        let first = names.iter().position(|n| n.starts_with("metaworld_"));
        assert_eq!(
            first,
            Some(FIXED_ENTRIES.len()),
            "the other families' rows first"
        );
        let mw = &names[FIXED_ENTRIES.len()..];
        assert_eq!(mw.len(), 2 * MetaWorldTask::ALL.len());
        for (k, task) in MetaWorldTask::ALL.into_iter().enumerate() {
            let spec = task.spec();
            let bb = format!("{}_bb", spec.name);
            assert_eq!(mw[2 * k], spec.name);
            assert_eq!(mw[2 * k + 1], bb);
            for (name, kind) in [(spec.name, TaskKind::StepBased), (&bb, TaskKind::BlackBox)] {
                let e = entry(name).unwrap();
                assert_eq!(e.kind, kind, "{name}");
                assert_eq!(model_file(name).unwrap(), spec.model_file, "{name}");
                let want = TaskConfig::MetaWorld(MetaWorldConfig::new(task));
                assert_eq!(default_config(name).unwrap(), want, "{name}");
            }
        }
    }
}
