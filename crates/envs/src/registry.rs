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

use serde::{Deserialize, Serialize};

use crate::assets;
use crate::blackbox::{self, BlackBox, BlackBoxConfig};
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

struct Entry {
    name: &'static str,
    kind: TaskKind,
    model_file: &'static str,
    config: fn() -> TaskConfig,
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
            Entry { name: $name, kind: TaskKind::StepBased, model_file: $model, config: || $cfg },
            Entry {
                name: $bb,
                kind: TaskKind::BlackBox,
                model_file: $model,
                config: || bb_config!($cfg $(, $bb_cfg)?),
            },
        )* ]
    };
}

static ENTRIES: &[Entry] = entries! {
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
    "metaworld_reach", "metaworld_reach_bb", assets::model_files::METAWORLD_REACH,
        metaworld(MetaWorldTask::Reach);
    "metaworld_push", "metaworld_push_bb", assets::model_files::METAWORLD_PUSH,
        metaworld(MetaWorldTask::Push);
    "metaworld_pick_place", "metaworld_pick_place_bb", assets::model_files::METAWORLD_PICK_PLACE,
        metaworld(MetaWorldTask::PickPlace);
    "metaworld_door_open", "metaworld_door_open_bb", assets::model_files::METAWORLD_DOOR,
        metaworld(MetaWorldTask::DoorOpen);
    "metaworld_drawer_close", "metaworld_drawer_close_bb", assets::model_files::METAWORLD_DRAWER,
        metaworld(MetaWorldTask::DrawerClose);
    "metaworld_button_press", "metaworld_button_press_bb",
        assets::model_files::METAWORLD_BUTTON_PRESS, metaworld(MetaWorldTask::ButtonPress);
    "metaworld_window_open", "metaworld_window_open_bb", assets::model_files::METAWORLD_WINDOW,
        metaworld(MetaWorldTask::WindowOpen);
    "metaworld_peg_insert_side", "metaworld_peg_insert_side_bb",
        assets::model_files::METAWORLD_PEG_INSERT_SIDE, metaworld(MetaWorldTask::PegInsertSide);
    "metaworld_reach_wall", "metaworld_reach_wall_bb", assets::model_files::METAWORLD_REACH_WALL,
        metaworld(MetaWorldTask::ReachWall);
    "metaworld_push_wall", "metaworld_push_wall_bb", assets::model_files::METAWORLD_PUSH_WALL,
        metaworld(MetaWorldTask::PushWall);
    "metaworld_pick_place_wall", "metaworld_pick_place_wall_bb",
        assets::model_files::METAWORLD_PICK_PLACE_WALL, metaworld(MetaWorldTask::PickPlaceWall);
    "metaworld_drawer_open", "metaworld_drawer_open_bb", assets::model_files::METAWORLD_DRAWER,
        metaworld(MetaWorldTask::DrawerOpen);
    "metaworld_window_close", "metaworld_window_close_bb", assets::model_files::METAWORLD_WINDOW,
        metaworld(MetaWorldTask::WindowClose);
    "metaworld_button_press_wall", "metaworld_button_press_wall_bb",
        assets::model_files::METAWORLD_BUTTON_PRESS_WALL, metaworld(MetaWorldTask::ButtonPressWall);
    "metaworld_button_press_topdown", "metaworld_button_press_topdown_bb",
        assets::model_files::METAWORLD_BUTTON_PRESS_TOPDOWN,
        metaworld(MetaWorldTask::ButtonPressTopdown);
    "metaworld_button_press_topdown_wall", "metaworld_button_press_topdown_wall_bb",
        assets::model_files::METAWORLD_BUTTON_PRESS_TOPDOWN_WALL,
        metaworld(MetaWorldTask::ButtonPressTopdownWall);
    "metaworld_door_close", "metaworld_door_close_bb", assets::model_files::METAWORLD_DOOR,
        metaworld(MetaWorldTask::DoorClose);
    "metaworld_plate_slide", "metaworld_plate_slide_bb", assets::model_files::METAWORLD_PLATE_SLIDE,
        metaworld(MetaWorldTask::PlateSlide);
    "metaworld_handle_press", "metaworld_handle_press_bb",
        assets::model_files::METAWORLD_HANDLE_PRESS, metaworld(MetaWorldTask::HandlePress);
    "metaworld_handle_press_side", "metaworld_handle_press_side_bb",
        assets::model_files::METAWORLD_HANDLE_PRESS_SIDE,
        metaworld(MetaWorldTask::HandlePressSide);
    "metaworld_plate_slide_side", "metaworld_plate_slide_side_bb",
        assets::model_files::METAWORLD_PLATE_SLIDE_SIDE, metaworld(MetaWorldTask::PlateSlideSide);
    "metaworld_plate_slide_back", "metaworld_plate_slide_back_bb",
        assets::model_files::METAWORLD_PLATE_SLIDE, metaworld(MetaWorldTask::PlateSlideBack);
    "metaworld_plate_slide_back_side", "metaworld_plate_slide_back_side_bb",
        assets::model_files::METAWORLD_PLATE_SLIDE_SIDE,
        metaworld(MetaWorldTask::PlateSlideBackSide);
    "metaworld_handle_pull", "metaworld_handle_pull_bb", assets::model_files::METAWORLD_HANDLE_PRESS,
        metaworld(MetaWorldTask::HandlePull);
    "metaworld_handle_pull_side", "metaworld_handle_pull_side_bb",
        assets::model_files::METAWORLD_HANDLE_PRESS_SIDE, metaworld(MetaWorldTask::HandlePullSide);
    "metaworld_coffee_button", "metaworld_coffee_button_bb", assets::model_files::METAWORLD_COFFEE,
        metaworld(MetaWorldTask::CoffeeButton);
    "metaworld_faucet_open", "metaworld_faucet_open_bb", assets::model_files::METAWORLD_FAUCET,
        metaworld(MetaWorldTask::FaucetOpen);
    "metaworld_faucet_close", "metaworld_faucet_close_bb", assets::model_files::METAWORLD_FAUCET,
        metaworld(MetaWorldTask::FaucetClose);
    "metaworld_dial_turn", "metaworld_dial_turn_bb", assets::model_files::METAWORLD_DIAL,
        metaworld(MetaWorldTask::DialTurn);
    "metaworld_hand_insert", "metaworld_hand_insert_bb",
        assets::model_files::METAWORLD_TABLE_WITH_HOLE, metaworld(MetaWorldTask::HandInsert);
    "metaworld_pick_out_of_hole", "metaworld_pick_out_of_hole_bb",
        assets::model_files::METAWORLD_PICK_OUT_OF_HOLE, metaworld(MetaWorldTask::PickOutOfHole);
    "metaworld_push_back", "metaworld_push_back_bb", assets::model_files::METAWORLD_PUSH_BACK,
        metaworld(MetaWorldTask::PushBack);
    "metaworld_sweep", "metaworld_sweep_bb", assets::model_files::METAWORLD_SWEEP,
        metaworld(MetaWorldTask::Sweep);
    "metaworld_sweep_into", "metaworld_sweep_into_bb",
        assets::model_files::METAWORLD_TABLE_WITH_HOLE, metaworld(MetaWorldTask::SweepInto);
    "metaworld_soccer", "metaworld_soccer_bb", assets::model_files::METAWORLD_SOCCER,
        metaworld(MetaWorldTask::Soccer);
    "metaworld_coffee_push", "metaworld_coffee_push_bb", assets::model_files::METAWORLD_COFFEE,
        metaworld(MetaWorldTask::CoffeePush);
    "metaworld_coffee_pull", "metaworld_coffee_pull_bb", assets::model_files::METAWORLD_COFFEE,
        metaworld(MetaWorldTask::CoffeePull);
    "metaworld_stick_push", "metaworld_stick_push_bb", assets::model_files::METAWORLD_STICK,
        metaworld(MetaWorldTask::StickPush);
    "metaworld_stick_pull", "metaworld_stick_pull_bb", assets::model_files::METAWORLD_STICK,
        metaworld(MetaWorldTask::StickPull);
    "metaworld_basketball", "metaworld_basketball_bb", assets::model_files::METAWORLD_BASKETBALL,
        metaworld(MetaWorldTask::Basketball);
    "metaworld_bin_picking", "metaworld_bin_picking_bb",
        assets::model_files::METAWORLD_BIN_PICKING, metaworld(MetaWorldTask::BinPicking);
    "metaworld_door_lock", "metaworld_door_lock_bb", assets::model_files::METAWORLD_DOOR_LOCK,
        metaworld(MetaWorldTask::DoorLock);
    "metaworld_door_unlock", "metaworld_door_unlock_bb", assets::model_files::METAWORLD_DOOR_LOCK,
        metaworld(MetaWorldTask::DoorUnlock);
    "metaworld_box_close", "metaworld_box_close_bb", assets::model_files::METAWORLD_BOX,
        metaworld(MetaWorldTask::BoxClose);
    "metaworld_peg_unplug_side", "metaworld_peg_unplug_side_bb",
        assets::model_files::METAWORLD_PEG_UNPLUG_SIDE, metaworld(MetaWorldTask::PegUnplugSide);
    "metaworld_shelf_place", "metaworld_shelf_place_bb",
        assets::model_files::METAWORLD_SHELF_PLACE, metaworld(MetaWorldTask::ShelfPlace);
    "metaworld_hammer", "metaworld_hammer_bb", assets::model_files::METAWORLD_HAMMER,
        metaworld(MetaWorldTask::Hammer);
    "metaworld_lever_pull", "metaworld_lever_pull_bb", assets::model_files::METAWORLD_LEVER_PULL,
        metaworld(MetaWorldTask::LeverPull);
    "metaworld_disassemble", "metaworld_disassemble_bb", assets::model_files::METAWORLD_ASSEMBLY,
        metaworld(MetaWorldTask::Disassemble);
    "metaworld_assembly", "metaworld_assembly_bb", assets::model_files::METAWORLD_ASSEMBLY,
        metaworld(MetaWorldTask::Assembly);
};

fn entry(name: &str) -> Result<&'static Entry, EnvError> {
    ENTRIES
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
    ENTRIES.iter().map(|e| e.name).collect()
}

/// The registered names of one kind.
pub fn task_names_of(kind: TaskKind) -> Vec<&'static str> {
    ENTRIES
        .iter()
        .filter(|e| e.kind == kind)
        .map(|e| e.name)
        .collect()
}

/// The default configuration of a registered task.
pub fn default_config(name: &str) -> Result<TaskConfig, EnvError> {
    Ok((entry(name)?.config)())
}

/// A batch of `num_envs` copies of a step-based task with its default configuration.
pub fn make_vec_env(name: &str, num_envs: usize) -> Result<Box<dyn VecEnv>, EnvError> {
    let e = entry_of_kind(name, TaskKind::StepBased)?;
    make_vec_env_with(name, &(e.config)(), num_envs)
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
    let config = (e.config)();
    let bb = default_black_box(&config);
    make_episodic_with(name, &config, bb, threads)
}

/// A black-box task with explicit task and black-box configurations.
pub fn make_episodic_with(
    name: &str,
    config: &TaskConfig,
    bb: BlackBoxConfig,
    threads: usize,
) -> Result<Box<dyn EpisodicBatchEnv>, EnvError> {
    entry_of_kind(name, TaskKind::BlackBox)?;
    check_family(name, config)?;
    Ok(match config {
        TaskConfig::BoxPushing(c) => Box::new(BlackBox::<BoxPushing>::new(name, c, bb, threads)?),
        TaskConfig::Reacher(c) => Box::new(BlackBox::<Reacher>::new(name, c, bb, threads)?),
        TaskConfig::HopperJump(c) => Box::new(BlackBox::<HopperJump>::new(name, c, bb, threads)?),
        TaskConfig::BeerPong(c) => Box::new(BlackBox::<BeerPong>::new(name, c, bb, threads)?),
        TaskConfig::TableTennis(c) => Box::new(BlackBox::<TableTennis>::new(name, c, bb, threads)?),
        TaskConfig::MetaWorld(c) => Box::new(BlackBox::<MetaWorld>::new(name, c, bb, threads)?),
    })
}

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
    let config = (e.config)();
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
