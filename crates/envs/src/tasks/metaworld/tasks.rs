//! The per-task data (model, hand start, reset box, bounds, objects) and the per-task
//! reward and success functions, pure functions of a [`MwState`] and the episode's
//! [`MwEpisode`].

use serde::{Deserialize, Serialize};

use super::reward::{
    CagingDensity, CagingParams, CagingState, Sigmoid, gripper_caging_reward, hamacher_product,
    pick_place_caging_reward, push_caging_reward, rect_prism_tolerance, tolerance,
};
use crate::assets::model_files;
use crate::math::dist3;

/// The Meta-World tasks implemented here.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MetaWorldTask {
    /// `reach-v3`: move the TCP to a goal point.
    #[default]
    Reach,
    /// `push-v3`: push a puck to a goal on the table.
    Push,
    /// `pick-place-v3`: grasp a puck and carry it to a goal in the air.
    PickPlace,
    /// `door-open-v3`: pull a door open by its handle.
    DoorOpen,
    /// `drawer-close-v3`: push an open drawer shut.
    DrawerClose,
    /// `button-press-v3`: press a button facing the robot (along +y).
    ButtonPress,
    /// `window-open-v3`: slide a window open (along +x) by its handle.
    WindowOpen,
    /// `peg-insert-side-v3`: grasp a peg and insert it sideways into a hole.
    PegInsertSide,
    /// `reach-wall-v3`: reach a goal behind a low wall.
    ReachWall,
    /// `push-wall-v3`: push a puck round a wall to a goal.
    PushWall,
    /// `pick-place-wall-v3`: carry a puck over a wall to a goal.
    PickPlaceWall,
    /// `drawer-open-v3`: pull a closed drawer open by its handle.
    DrawerOpen,
    /// `window-close-v3`: slide an open window shut (along −x).
    WindowClose,
    /// `button-press-wall-v3`: press a front button behind a low wall.
    ButtonPressWall,
    /// `button-press-topdown-v3`: press a button facing up (along −z).
    ButtonPressTopdown,
    /// `button-press-topdown-wall-v3`: press a button facing up, next to a wall.
    ButtonPressTopdownWall,
    /// `door-close-v3`: push an open door shut.
    DoorClose,
    /// `plate-slide-v3`: slide a plate (a puck on x/y slides) into a goal slot.
    PlateSlide,
    /// `handle-press-v3`: press a lever handle down.
    HandlePress,
    /// `handle-press-side-v3`: press down a handle that points along +x.
    HandlePressSide,
    /// `plate-slide-side-v3`: slide the plate sideways (along −x) into a slot.
    PlateSlideSide,
    /// `plate-slide-back-v3`: slide the plate back (along −y, towards the robot).
    PlateSlideBack,
    /// `plate-slide-back-side-v3`: slide the plate from the side slot back along +x.
    PlateSlideBackSide,
    /// `handle-pull-v3`: pull a pressed-down lever handle up.
    HandlePull,
    /// `handle-pull-side-v3`: pull up a pressed-down handle that points along +x.
    HandlePullSide,
    /// `coffee-button-v3`: press the coffee machine's button (along +y).
    CoffeeButton,
    /// `faucet-open-v3`: turn the faucet's handle from −y round to +x.
    FaucetOpen,
    /// `faucet-close-v3`: turn the faucet's handle from −y round to −x.
    FaucetClose,
    /// `dial-turn-v3`: turn a dial (about z) until its marked rim point nears the goal.
    DialTurn,
    /// `hand-insert-v3`: carry a block into a hole in the table.
    HandInsert,
    /// `pick-out-of-hole-v3`: lift a block out of a hole to a goal in the air.
    PickOutOfHole,
    /// `push-back-v3`: push a block back towards the robot (along −y) to a goal.
    PushBack,
    /// `sweep-v3`: sweep a block along +x to the table's edge.
    Sweep,
    /// `sweep-into-v3`: sweep a block into a hole in the table.
    SweepInto,
    /// `soccer-v3`: push a ball into a goal.
    Soccer,
    /// `coffee-push-v3`: push a mug into the coffee machine (along +y).
    CoffeePush,
    /// `coffee-pull-v3`: pull a mug out of the coffee machine (along −y).
    CoffeePull,
    /// `stick-push-v3`: grasp a stick and push a thermos with it.
    StickPush,
    /// `stick-pull-v3`: grasp a stick, hook it into a thermos' handle and pull.
    StickPull,
    /// `basketball-v3`: grasp a ball and carry it above a hoop.
    Basketball,
    /// `bin-picking-v3`: carry a cube from one bin into another.
    BinPicking,
    /// `door-lock-v3`: turn the door's lock bar down (about y) by a quarter turn.
    DoorLock,
    /// `door-unlock-v3`: turn the door's lock bar from hanging down back up to level.
    DoorUnlock,
    /// `box-close-v3`: lift a lid by its handle and put it on a box.
    BoxClose,
    /// `peg-unplug-side-v3`: pull a plug sideways (along +x) out of its socket.
    PegUnplugSide,
    /// `shelf-place-v3`: carry a block onto a shelf.
    ShelfPlace,
    /// `hammer-v3`: drive a nail into a block with a hammer.
    Hammer,
    /// `lever-pull-v3`: pull a lever up to vertical (the v3 model limits its hinge to
    /// the downward quarter turn; the soft limit yields to the hand's push).
    LeverPull,
    /// `disassemble-v3`: lift a nut (a ring with a handle) off a peg.
    Disassemble,
    /// `assembly-v3`: put a nut (a ring with a handle) over a peg.
    Assembly,
}

/// Where a task reads its object's position (the observation's object block).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum PosSource {
    /// A body's frame origin (`xpos`, what the reference's `get_body_com` returns) plus a
    /// fixed offset (m).
    Body(&'static str, [f64; 3]),
    /// A geom's position.
    Geom(&'static str),
    /// A site's position.
    Site(&'static str),
    /// A site's position plus a fixed offset (m).
    SiteOffset(&'static str, [f64; 3]),
    /// The point at this radius (m) on a body's rim that its hinge (the task's object
    /// joint, angle θ) turns: body origin + r (sin θ, −cos θ, 0).
    BodyRim(&'static str, f64),
}

/// Where a task reads its object's orientation (x y z w in the observation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum QuatSource {
    /// From a geom's rotation matrix.
    GeomMat(&'static str),
    /// From a site's rotation matrix.
    SiteMat(&'static str),
    /// A body's `xquat` as MuJoCo stores it (w x y z), as the reference does for the
    /// button.
    BodyQuat(&'static str),
    /// Zeros (the reference reports none).
    Zero,
    /// A constant the reference reports (x y z w order in the observation).
    Fixed([f64; 4]),
    /// From a body's rotation matrix (`xmat`).
    BodyMat(&'static str),
}

/// The constant description of one task.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSpec {
    /// Registry name of the step-based form.
    pub name: &'static str,
    /// Model file, relative to the asset folder.
    pub model_file: &'static str,
    /// Hand (mocap) position the hand reset drives to (m).
    pub hand_init: [f64; 3],
    /// Lower mocap bound (m).
    pub mocap_low: [f64; 3],
    /// Upper mocap bound (m).
    pub mocap_high: [f64; 3],
    /// Lower corner of the reset box of the random vector (the context).
    pub rand_low: &'static [f64],
    /// Upper corner of the reset box.
    pub rand_high: &'static [f64],
    /// Lower bound of the goal in the observation (m).
    pub goal_low: [f64; 3],
    /// Upper bound of the goal in the observation (m).
    pub goal_high: [f64; 3],
    /// Resample the random vector while the xy distance of its two 3-vectors is below this
    /// (m); 0 for none.
    pub min_xy_separation: f64,
    /// The object's position in the observation.
    pub obj_pos: PosSource,
    /// The object's orientation in the observation.
    pub obj_quat: QuatSource,
}

/// The reference's hand bounds of every task here (also the mocap bounds).
const HAND_LOW: [f64; 3] = [-0.5, 0.4, 0.05];
/// Upper hand bound.
const HAND_HIGH: [f64; 3] = [0.5, 1.0, 0.5];
/// The lower hand (and mocap) bound of the faucets and hand-insert: 0.15 m below the
/// table.
const FAUCET_HAND_LOW: [f64; 3] = [-0.5, 0.4, -0.15];
/// The hand start of most tasks.
const HAND_MID: [f64; 3] = [0.0, 0.6, 0.2];
/// The reference stores some hand starts as float32; the mocap receives those values.
const HAND_MID_F32: [f64; 3] = [0.0, 0.6_f32 as f64, 0.2_f32 as f64];
/// The hand start of the button and window tasks (float32 in the reference).
const HAND_NEAR_F32: [f64; 3] = [0.0, 0.4_f32 as f64, 0.2_f32 as f64];

/// Puck and goal of reach and pick-place.
const PUCK_GOAL_AIR_LOW: [f64; 6] = [-0.1, 0.6, 0.02, -0.1, 0.8, 0.05];
const PUCK_GOAL_AIR_HIGH: [f64; 6] = [0.1, 0.7, 0.02, 0.1, 0.9, 0.3];
/// Puck and goal of reach-wall and pick-place-wall.
const WALL_PUCK_GOAL_AIR_LOW: [f64; 6] = [-0.05, 0.6, 0.015, -0.05, 0.85, 0.05];
const WALL_PUCK_GOAL_AIR_HIGH: [f64; 6] = [0.05, 0.65, 0.015, 0.05, 0.9, 0.3];

impl MetaWorldTask {
    /// The eight tasks of Table 3.
    pub const TABLE3: [MetaWorldTask; 8] = [
        MetaWorldTask::Reach,
        MetaWorldTask::Push,
        MetaWorldTask::PickPlace,
        MetaWorldTask::DoorOpen,
        MetaWorldTask::DrawerClose,
        MetaWorldTask::ButtonPress,
        MetaWorldTask::WindowOpen,
        MetaWorldTask::PegInsertSide,
    ];

    /// Every task, in registry order.
    pub const ALL: [MetaWorldTask; 50] = [
        MetaWorldTask::Reach,
        MetaWorldTask::Push,
        MetaWorldTask::PickPlace,
        MetaWorldTask::DoorOpen,
        MetaWorldTask::DrawerClose,
        MetaWorldTask::ButtonPress,
        MetaWorldTask::WindowOpen,
        MetaWorldTask::PegInsertSide,
        MetaWorldTask::ReachWall,
        MetaWorldTask::PushWall,
        MetaWorldTask::PickPlaceWall,
        MetaWorldTask::DrawerOpen,
        MetaWorldTask::WindowClose,
        MetaWorldTask::ButtonPressWall,
        MetaWorldTask::ButtonPressTopdown,
        MetaWorldTask::ButtonPressTopdownWall,
        MetaWorldTask::DoorClose,
        MetaWorldTask::PlateSlide,
        MetaWorldTask::HandlePress,
        MetaWorldTask::HandlePressSide,
        MetaWorldTask::PlateSlideSide,
        MetaWorldTask::PlateSlideBack,
        MetaWorldTask::PlateSlideBackSide,
        MetaWorldTask::HandlePull,
        MetaWorldTask::HandlePullSide,
        MetaWorldTask::CoffeeButton,
        MetaWorldTask::FaucetOpen,
        MetaWorldTask::FaucetClose,
        MetaWorldTask::DialTurn,
        MetaWorldTask::HandInsert,
        MetaWorldTask::PickOutOfHole,
        MetaWorldTask::PushBack,
        MetaWorldTask::Sweep,
        MetaWorldTask::SweepInto,
        MetaWorldTask::Soccer,
        MetaWorldTask::CoffeePush,
        MetaWorldTask::CoffeePull,
        MetaWorldTask::StickPush,
        MetaWorldTask::StickPull,
        MetaWorldTask::Basketball,
        MetaWorldTask::BinPicking,
        MetaWorldTask::DoorLock,
        MetaWorldTask::DoorUnlock,
        MetaWorldTask::BoxClose,
        MetaWorldTask::PegUnplugSide,
        MetaWorldTask::ShelfPlace,
        MetaWorldTask::Hammer,
        MetaWorldTask::LeverPull,
        MetaWorldTask::Disassemble,
        MetaWorldTask::Assembly,
    ];

    /// The task's constant description.
    pub fn spec(self) -> TaskSpec {
        use MetaWorldTask::*;
        let puck = (
            PosSource::Body("obj", [0.0; 3]),
            QuatSource::GeomMat("objGeom"),
        );
        let base = TaskSpec {
            name: "",
            model_file: "",
            hand_init: HAND_MID,
            mocap_low: HAND_LOW,
            mocap_high: HAND_HIGH,
            rand_low: &PUCK_GOAL_AIR_LOW,
            rand_high: &PUCK_GOAL_AIR_HIGH,
            goal_low: HAND_LOW,
            goal_high: HAND_HIGH,
            min_xy_separation: 0.0,
            obj_pos: puck.0,
            obj_quat: puck.1,
        };
        match self {
            Reach => TaskSpec {
                name: "metaworld_reach",
                model_file: model_files::METAWORLD_REACH,
                goal_low: [-0.1, 0.8, 0.05],
                goal_high: [0.1, 0.9, 0.3],
                min_xy_separation: 0.15,
                ..base
            },
            Push => TaskSpec {
                name: "metaworld_push",
                model_file: model_files::METAWORLD_PUSH,
                rand_low: &[-0.1, 0.6, 0.02, -0.1, 0.8, 0.01],
                rand_high: &[0.1, 0.7, 0.02, 0.1, 0.9, 0.02],
                goal_low: [-0.1, 0.8, 0.01],
                goal_high: [0.1, 0.9, 0.02],
                min_xy_separation: 0.15,
                ..base
            },
            PickPlace => TaskSpec {
                name: "metaworld_pick_place",
                model_file: model_files::METAWORLD_PICK_PLACE,
                goal_low: [-0.1, 0.8, 0.05],
                goal_high: [0.1, 0.9, 0.3],
                min_xy_separation: 0.15,
                ..base
            },
            DoorOpen => TaskSpec {
                name: "metaworld_door_open",
                model_file: model_files::METAWORLD_DOOR,
                rand_low: &[0.0, 0.85, 0.15],
                rand_high: &[0.1, 0.95, 0.15],
                goal_low: [-0.3, 0.4, 0.1499],
                goal_high: [-0.2, 0.5, 0.1501],
                obj_pos: PosSource::Geom("handle"),
                obj_quat: QuatSource::GeomMat("handle"),
                ..base
            },
            DrawerClose => TaskSpec {
                name: "metaworld_drawer_close",
                model_file: model_files::METAWORLD_DRAWER,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.9, 0.0],
                rand_high: &[0.1, 0.9, 0.0],
                obj_pos: PosSource::Body("drawer_link", [0.0, -0.16, 0.05]),
                obj_quat: QuatSource::Zero,
                ..base
            },
            ButtonPress => TaskSpec {
                name: "metaworld_button_press",
                model_file: model_files::METAWORLD_BUTTON_PRESS,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.85, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, -0.193, 0.0]),
                obj_quat: QuatSource::BodyQuat("button"),
                ..base
            },
            WindowOpen => TaskSpec {
                name: "metaworld_window_open",
                model_file: model_files::METAWORLD_WINDOW,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.7, 0.16],
                rand_high: &[0.1, 0.9, 0.16],
                obj_pos: PosSource::Site("handleOpenStart"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            PegInsertSide => TaskSpec {
                name: "metaworld_peg_insert_side",
                model_file: model_files::METAWORLD_PEG_INSERT_SIDE,
                rand_low: &[0.0, 0.5, 0.02, -0.35, 0.4, -0.001],
                rand_high: &[0.2, 0.7, 0.02, -0.25, 0.7, 0.001],
                goal_low: [-0.32, 0.4, 0.129],
                goal_high: [-0.22, 0.7, 0.131],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("pegGrasp"),
                obj_quat: QuatSource::SiteMat("pegGrasp"),
                ..base
            },
            ReachWall => TaskSpec {
                name: "metaworld_reach_wall",
                model_file: model_files::METAWORLD_REACH_WALL,
                rand_low: &WALL_PUCK_GOAL_AIR_LOW,
                rand_high: &WALL_PUCK_GOAL_AIR_HIGH,
                goal_low: [-0.05, 0.85, 0.05],
                goal_high: [0.05, 0.9, 0.3],
                min_xy_separation: 0.15,
                ..base
            },
            PushWall => TaskSpec {
                name: "metaworld_push_wall",
                model_file: model_files::METAWORLD_PUSH_WALL,
                rand_low: &[-0.05, 0.6, 0.015, -0.05, 0.85, 0.01],
                rand_high: &[0.05, 0.65, 0.015, 0.05, 0.9, 0.02],
                goal_low: [-0.05, 0.85, 0.01],
                goal_high: [0.05, 0.9, 0.02],
                min_xy_separation: 0.15,
                obj_pos: PosSource::Geom("objGeom"),
                ..base
            },
            PickPlaceWall => TaskSpec {
                name: "metaworld_pick_place_wall",
                model_file: model_files::METAWORLD_PICK_PLACE_WALL,
                rand_low: &WALL_PUCK_GOAL_AIR_LOW,
                rand_high: &WALL_PUCK_GOAL_AIR_HIGH,
                goal_low: [-0.05, 0.85, 0.05],
                goal_high: [0.05, 0.9, 0.3],
                min_xy_separation: 0.15,
                obj_pos: PosSource::Geom("objGeom"),
                ..base
            },
            DrawerOpen => TaskSpec {
                name: "metaworld_drawer_open",
                model_file: model_files::METAWORLD_DRAWER,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.9, 0.0],
                rand_high: &[0.1, 0.9, 0.0],
                obj_pos: PosSource::Body("drawer_link", [0.0, -0.16, 0.0]),
                obj_quat: QuatSource::BodyQuat("drawer_link"),
                ..base
            },
            WindowClose => TaskSpec {
                name: "metaworld_window_close",
                model_file: model_files::METAWORLD_WINDOW,
                hand_init: HAND_NEAR_F32,
                rand_low: &[0.0, 0.75, 0.2],
                rand_high: &[0.0, 0.9, 0.2],
                obj_pos: PosSource::Site("handleCloseStart"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            ButtonPressWall => TaskSpec {
                name: "metaworld_button_press_wall",
                model_file: model_files::METAWORLD_BUTTON_PRESS_WALL,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.05, 0.85, 0.1149],
                rand_high: &[0.05, 0.9, 0.1151],
                obj_pos: PosSource::Body("button", [0.0, -0.193, 0.0]),
                obj_quat: QuatSource::BodyQuat("button"),
                ..base
            },
            ButtonPressTopdown => TaskSpec {
                name: "metaworld_button_press_topdown",
                model_file: model_files::METAWORLD_BUTTON_PRESS_TOPDOWN,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.8, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, 0.0, 0.193]),
                obj_quat: QuatSource::BodyQuat("button"),
                ..base
            },
            ButtonPressTopdownWall => TaskSpec {
                name: "metaworld_button_press_topdown_wall",
                model_file: model_files::METAWORLD_BUTTON_PRESS_TOPDOWN_WALL,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.8, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, 0.0, 0.193]),
                obj_quat: QuatSource::BodyQuat("button"),
                ..base
            },
            DoorClose => TaskSpec {
                name: "metaworld_door_close",
                model_file: model_files::METAWORLD_DOOR,
                hand_init: [-0.5, 0.6_f32 as f64, 0.2_f32 as f64],
                rand_low: &[0.0, 0.85, 0.15],
                rand_high: &[0.1, 0.95, 0.15],
                goal_low: [0.2, 0.65, 0.1499],
                goal_high: [0.3, 0.75, 0.1501],
                obj_pos: PosSource::Geom("handle"),
                obj_quat: QuatSource::GeomMat("handle"),
                ..base
            },
            PlateSlide => TaskSpec {
                name: "metaworld_plate_slide",
                model_file: model_files::METAWORLD_PLATE_SLIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.0, -0.1, 0.85, 0.0],
                rand_high: &[0.0, 0.6, 0.0, 0.1, 0.9, 0.0],
                goal_low: [-0.1, 0.85, 0.0],
                goal_high: [0.1, 0.9, 0.0],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                ..base
            },
            HandlePress => TaskSpec {
                name: "metaworld_handle_press",
                model_file: model_files::METAWORLD_HANDLE_PRESS,
                rand_low: &[-0.1, 0.8, -0.001],
                rand_high: &[0.1, 0.9, 0.001],
                goal_low: [-0.1, 0.55, 0.04],
                goal_high: [0.1, 0.7, 0.08],
                obj_pos: PosSource::Site("handleStart"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            HandlePressSide => TaskSpec {
                name: "metaworld_handle_press_side",
                model_file: model_files::METAWORLD_HANDLE_PRESS_SIDE,
                rand_low: &[-0.35, 0.65, -0.001],
                rand_high: &[-0.25, 0.75, 0.001],
                obj_pos: PosSource::Site("handleStart"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            HandlePull => TaskSpec {
                name: "metaworld_handle_pull",
                model_file: model_files::METAWORLD_HANDLE_PRESS,
                rand_low: &[-0.1, 0.8, -0.001],
                rand_high: &[0.1, 0.9, 0.001],
                goal_low: [-0.1, 0.55, 0.04],
                goal_high: [0.1, 0.7, 0.18],
                obj_pos: PosSource::Site("handleRight"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            HandlePullSide => TaskSpec {
                name: "metaworld_handle_pull_side",
                model_file: model_files::METAWORLD_HANDLE_PRESS_SIDE,
                rand_low: &[-0.35, 0.65, 0.0],
                rand_high: &[-0.25, 0.75, 0.0],
                obj_pos: PosSource::Site("handleCenter"),
                obj_quat: QuatSource::Zero,
                ..base
            },
            CoffeeButton => TaskSpec {
                name: "metaworld_coffee_button",
                model_file: model_files::METAWORLD_COFFEE,
                hand_init: [0.0, 0.4, 0.2],
                rand_low: &[-0.1, 0.8, -0.001],
                rand_high: &[0.1, 0.9, 0.001],
                // The machine's box, moved to the button's goal: + (∓0.001, −0.19, 0.3 ∓ 0.001).
                goal_low: [-0.101, 0.61, 0.298],
                goal_high: [0.101, 0.71, 0.302],
                obj_pos: PosSource::Site("buttonStart"),
                obj_quat: QuatSource::Fixed([1.0, 0.0, 0.0, 0.0]),
                ..base
            },
            FaucetOpen | FaucetClose => TaskSpec {
                name: if self == FaucetOpen {
                    "metaworld_faucet_open"
                } else {
                    "metaworld_faucet_close"
                },
                model_file: model_files::METAWORLD_FAUCET,
                hand_init: [0.0, 0.4, 0.2],
                mocap_low: FAUCET_HAND_LOW,
                goal_low: FAUCET_HAND_LOW,
                rand_low: if self == FaucetOpen {
                    &[-0.05, 0.8, 0.0]
                } else {
                    &[-0.1, 0.8, 0.0]
                },
                rand_high: if self == FaucetOpen {
                    &[0.05, 0.85, 0.0]
                } else {
                    &[0.1, 0.85, 0.0]
                },
                obj_pos: PosSource::SiteOffset(
                    if self == FaucetOpen {
                        "handleStartOpen"
                    } else {
                        "handleStartClose"
                    },
                    [0.0, 0.0, -0.01],
                ),
                obj_quat: QuatSource::BodyQuat("faucetBase"),
                ..base
            },
            PickOutOfHole => TaskSpec {
                name: "metaworld_pick_out_of_hole",
                model_file: model_files::METAWORLD_PICK_OUT_OF_HOLE,
                mocap_low: [-0.5, 0.4, -0.05],
                rand_low: &[0.0, 0.75, 0.02, -0.1, 0.5, 0.15],
                rand_high: &[0.0, 0.75, 0.02, 0.1, 0.6, 0.3],
                goal_low: [-0.1, 0.5, 0.15],
                goal_high: [0.1, 0.6, 0.3],
                min_xy_separation: 0.15,
                obj_quat: QuatSource::BodyQuat("obj"),
                ..base
            },
            HandInsert => TaskSpec {
                name: "metaworld_hand_insert",
                model_file: model_files::METAWORLD_TABLE_WITH_HOLE,
                hand_init: HAND_MID_F32,
                mocap_low: FAUCET_HAND_LOW,
                rand_low: &[-0.1, 0.6, 0.05, -0.04, 0.8, -0.0201],
                rand_high: &[0.1, 0.7, 0.05, 0.04, 0.88, -0.0199],
                goal_low: [-0.04, 0.8, -0.0201],
                goal_high: [0.04, 0.88, -0.0199],
                min_xy_separation: 0.15,
                obj_quat: QuatSource::BodyQuat("obj"),
                ..base
            },
            DialTurn => TaskSpec {
                name: "metaworld_dial_turn",
                model_file: model_files::METAWORLD_DIAL,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.7, 0.0],
                rand_high: &[0.1, 0.8, 0.0],
                goal_low: [-0.1, 0.73, 0.0299],
                goal_high: [0.1, 0.83, 0.0301],
                obj_pos: PosSource::BodyRim("dial", DIAL_RADIUS),
                obj_quat: QuatSource::BodyQuat("dial"),
                ..base
            },
            PlateSlideSide => TaskSpec {
                name: "metaworld_plate_slide_side",
                model_file: model_files::METAWORLD_PLATE_SLIDE_SIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.0, -0.3, 0.54, 0.0],
                rand_high: &[0.0, 0.6, 0.0, -0.25, 0.66, 0.0],
                goal_low: [-0.3, 0.54, 0.0],
                goal_high: [-0.25, 0.66, 0.0],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                ..base
            },
            PlateSlideBack => TaskSpec {
                name: "metaworld_plate_slide_back",
                model_file: model_files::METAWORLD_PLATE_SLIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.85, 0.0, -0.1, 0.6, 0.015],
                rand_high: &[0.0, 0.85, 0.0, 0.1, 0.6, 0.015],
                goal_low: [-0.1, 0.6, 0.015],
                goal_high: [0.1, 0.6, 0.015],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                ..base
            },
            PlateSlideBackSide => TaskSpec {
                name: "metaworld_plate_slide_back_side",
                model_file: model_files::METAWORLD_PLATE_SLIDE_SIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.25, 0.6, 0.0, -0.05, 0.6, 0.015],
                rand_high: &[-0.25, 0.6, 0.0, 0.15, 0.6, 0.015],
                goal_low: [-0.05, 0.6, 0.015],
                goal_high: [0.15, 0.6, 0.015],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                ..base
            },
            PushBack => TaskSpec {
                name: "metaworld_push_back",
                model_file: model_files::METAWORLD_PUSH_BACK,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.8, 0.02, -0.1, 0.6, 0.0199],
                rand_high: &[0.1, 0.85, 0.02, 0.1, 0.7, 0.0201],
                goal_low: [-0.1, 0.6, 0.0199],
                goal_high: [0.1, 0.7, 0.0201],
                min_xy_separation: 0.15,
                obj_pos: PosSource::Geom("objGeom"),
                ..base
            },
            Sweep => TaskSpec {
                name: "metaworld_sweep",
                model_file: model_files::METAWORLD_SWEEP,
                rand_low: &[-0.1, 0.6, 0.02],
                rand_high: &[0.1, 0.7, 0.02],
                goal_low: [0.49, 0.6, 0.0],
                goal_high: [0.51, 0.7, 0.02],
                obj_quat: QuatSource::BodyQuat("obj"),
                ..base
            },
            SweepInto => TaskSpec {
                name: "metaworld_sweep_into",
                model_file: model_files::METAWORLD_TABLE_WITH_HOLE,
                rand_low: &[-0.1, 0.6, 0.02, -0.001, 0.8399, 0.0199],
                rand_high: &[0.1, 0.7, 0.02, 0.001, 0.8401, 0.0201],
                goal_low: [-0.001, 0.8399, 0.0199],
                goal_high: [0.001, 0.8401, 0.0201],
                min_xy_separation: 0.15,
                ..base
            },
            Soccer => TaskSpec {
                name: "metaworld_soccer",
                model_file: model_files::METAWORLD_SOCCER,
                rand_low: &[-0.1, 0.6, 0.03, -0.1, 0.8, 0.0],
                rand_high: &[0.1, 0.7, 0.03, 0.1, 0.9, 0.0],
                goal_low: [-0.1, 0.8, 0.0],
                goal_high: [0.1, 0.9, 0.0],
                min_xy_separation: 0.15,
                obj_pos: PosSource::Body("soccer_ball", [0.0; 3]),
                obj_quat: QuatSource::BodyMat("soccer_ball"),
                ..base
            },
            CoffeePush => TaskSpec {
                name: "metaworld_coffee_push",
                model_file: model_files::METAWORLD_COFFEE,
                hand_init: [0.0, 0.4, 0.2],
                rand_low: &[-0.1, 0.55, -0.001, -0.05, 0.7, -0.001],
                rand_high: &[0.1, 0.65, 0.001, 0.05, 0.75, 0.001],
                goal_low: [-0.05, 0.7, -0.001],
                goal_high: [0.05, 0.75, 0.001],
                min_xy_separation: 0.15,
                obj_quat: QuatSource::GeomMat("mug"),
                ..base
            },
            CoffeePull => TaskSpec {
                name: "metaworld_coffee_pull",
                model_file: model_files::METAWORLD_COFFEE,
                hand_init: [0.0, 0.4, 0.2],
                rand_low: &[-0.05, 0.7, -0.001, -0.1, 0.55, -0.001],
                rand_high: &[0.05, 0.75, 0.001, 0.1, 0.65, 0.001],
                goal_low: [-0.1, 0.55, -0.001],
                goal_high: [0.1, 0.65, 0.001],
                min_xy_separation: 0.15,
                obj_quat: QuatSource::GeomMat("mug"),
                ..base
            },
            StickPush => TaskSpec {
                name: "metaworld_stick_push",
                model_file: model_files::METAWORLD_STICK,
                rand_low: &[-0.08, 0.58, 0.0, 0.399, 0.55, 0.1319],
                rand_high: &[-0.03, 0.62, 0.001, 0.401, 0.6, 0.1321],
                goal_low: [0.399, 0.55, 0.1319],
                goal_high: [0.401, 0.6, 0.1321],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Body("stick", [0.0; 3]),
                obj_quat: QuatSource::BodyMat("stick"),
                ..base
            },
            StickPull => TaskSpec {
                name: "metaworld_stick_pull",
                model_file: model_files::METAWORLD_STICK,
                mocap_low: [-0.5, 0.35, 0.05],
                rand_low: &[-0.1, 0.55, 0.0, 0.35, 0.45, 0.0199],
                rand_high: &[0.0, 0.65, 0.001, 0.45, 0.55, 0.0201],
                goal_low: [0.35, 0.45, 0.0199],
                goal_high: [0.45, 0.55, 0.0201],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Body("stick", [0.0; 3]),
                obj_quat: QuatSource::BodyMat("stick"),
                ..base
            },
            Basketball => TaskSpec {
                name: "metaworld_basketball",
                model_file: model_files::METAWORLD_BASKETBALL,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.6, 0.0299, -0.1, 0.85, 0.0],
                rand_high: &[0.1, 0.7, 0.0301, 0.1, 0.9 + 1e-7, 0.0],
                // The hoop's goal site: the basket box + (0, −0.083, 0.25 ± 0.0001).
                goal_low: [-0.1, 0.85 - 0.083, 0.2499],
                goal_high: [0.1, 0.9 + 1e-7 - 0.083, 0.2501],
                min_xy_separation: 0.15,
                obj_pos: PosSource::Body("bsktball", [0.0; 3]),
                obj_quat: QuatSource::BodyQuat("bsktball"),
                ..base
            },
            BinPicking => TaskSpec {
                name: "metaworld_bin_picking",
                model_file: model_files::METAWORLD_BIN_PICKING,
                mocap_low: [-0.5, 0.4, 0.07],
                rand_low: &[-0.21, 0.65, 0.02, 0.1199, 0.699, -0.001],
                rand_high: &[-0.03, 0.75, 0.02, 0.1201, 0.701, 0.001],
                goal_low: [0.1199, 0.699, -0.001],
                goal_high: [0.1201, 0.701, 0.001],
                obj_quat: QuatSource::BodyQuat("obj"),
                ..base
            },
            DoorLock | DoorUnlock => TaskSpec {
                name: if self == DoorLock {
                    "metaworld_door_lock"
                } else {
                    "metaworld_door_unlock"
                },
                model_file: model_files::METAWORLD_DOOR_LOCK,
                hand_init: HAND_MID_F32,
                mocap_low: FAUCET_HAND_LOW,
                rand_low: &[-0.1, 0.8, 0.15],
                rand_high: &[0.1, 0.85, 0.15],
                goal_low: if self == DoorLock {
                    FAUCET_HAND_LOW
                } else {
                    [0.0, 0.64, 0.21]
                },
                goal_high: if self == DoorLock {
                    HAND_HIGH
                } else {
                    [0.2, 0.7, 0.2111]
                },
                obj_pos: PosSource::Site(if self == DoorLock {
                    "lockStartLock"
                } else {
                    "lockStartUnlock"
                }),
                obj_quat: QuatSource::BodyQuat("door_link"),
                ..base
            },
            BoxClose => TaskSpec {
                name: "metaworld_box_close",
                model_file: model_files::METAWORLD_BOX,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.05, 0.5, 0.02, -0.1, 0.7, 0.133],
                rand_high: &[0.05, 0.55, 0.02, 0.1, 0.8, 0.133],
                goal_low: [-0.1, 0.7, 0.133],
                goal_high: [0.1, 0.8, 0.133],
                min_xy_separation: 0.25,
                obj_pos: PosSource::Body("top_link", [0.0; 3]),
                obj_quat: QuatSource::BodyQuat("top_link"),
                ..base
            },
            PegUnplugSide => TaskSpec {
                name: "metaworld_peg_unplug_side",
                model_file: model_files::METAWORLD_PEG_UNPLUG_SIDE,
                rand_low: &[-0.25, 0.6, -0.001],
                rand_high: &[-0.15, 0.8, 0.001],
                // The socket's box + (0.194, 0, 0.131).
                goal_low: [-0.056, 0.6, 0.13],
                goal_high: [0.044, 0.8, 0.132],
                obj_pos: PosSource::Site("pegEnd"),
                obj_quat: QuatSource::BodyQuat("plug1"),
                ..base
            },
            ShelfPlace => TaskSpec {
                name: "metaworld_shelf_place",
                model_file: model_files::METAWORLD_SHELF_PLACE,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.5, 0.019, -0.1, 0.8, 0.299],
                rand_high: &[0.1, 0.6, 0.021, 0.1, 0.9, 0.301],
                goal_low: [-0.1, 0.8, 0.299],
                goal_high: [0.1, 0.9, 0.301],
                min_xy_separation: 0.1,
                ..base
            },
            Hammer => TaskSpec {
                name: "metaworld_hammer",
                model_file: model_files::METAWORLD_HAMMER,
                hand_init: [0.0, 0.4, 0.2],
                rand_low: &[-0.1, 0.4, 0.0],
                rand_high: &[0.1, 0.5, 0.0],
                goal_low: [0.2399, 0.7399, 0.109],
                goal_high: [0.2401, 0.7401, 0.111],
                obj_pos: PosSource::Body("hammer", [0.0; 3]),
                obj_quat: QuatSource::BodyQuat("hammer"),
                ..base
            },
            LeverPull => TaskSpec {
                name: "metaworld_lever_pull",
                model_file: model_files::METAWORLD_LEVER_PULL,
                hand_init: HAND_NEAR_F32,
                mocap_low: FAUCET_HAND_LOW,
                rand_low: &[-0.1, 0.7, 0.0],
                rand_high: &[0.1, 0.8, 0.0],
                goal_low: FAUCET_HAND_LOW,
                obj_pos: PosSource::Site("leverStart"),
                obj_quat: QuatSource::GeomMat("objGeom"),
                ..base
            },
            Disassemble => TaskSpec {
                name: "metaworld_disassemble",
                model_file: model_files::METAWORLD_ASSEMBLY,
                hand_init: HAND_NEAR_F32,
                rand_low: &[0.0, 0.6, 0.025, -0.1, 0.6, 0.1699],
                rand_high: &[0.1, 0.75, 0.02501, 0.1, 0.75, 0.1701],
                goal_low: [-0.1, 0.6, 0.1749],
                goal_high: [0.1, 0.75, 0.1751],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("RoundNut-8"),
                obj_quat: QuatSource::BodyQuat("RoundNut"),
                ..base
            },
            Assembly => TaskSpec {
                name: "metaworld_assembly",
                model_file: model_files::METAWORLD_ASSEMBLY,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.02, -0.1, 0.75, 0.1],
                rand_high: &[0.0, 0.6, 0.02, 0.1, 0.85, 0.1],
                goal_low: [-0.1, 0.75, 0.1],
                goal_high: [0.1, 0.85, 0.1],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("RoundNut-8"),
                obj_quat: QuatSource::BodyQuat("RoundNut"),
                ..base
            },
        }
    }

    /// The task of a step-based registry name (`metaworld_reach`, ...).
    pub fn from_name(name: &str) -> Option<Self> {
        let base = name.strip_suffix("_bb").unwrap_or(name);
        Self::ALL.into_iter().find(|t| t.spec().name == base)
    }
}

/// What the rewards read at one step (post-step positions, m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MwState {
    /// Hand position as observed (clipped to the hand bounds).
    pub hand: [f64; 3],
    /// Gripper opening as observed, in [0, 1].
    pub gripper_opening: f64,
    /// Object position as observed.
    pub obj: [f64; 3],
    /// Tool centre point: midpoint of the two end-effector sites.
    pub tcp: [f64; 3],
    /// Position of the left pad body.
    pub left_pad: [f64; 3],
    /// Position of the right pad body.
    pub right_pad: [f64; 3],
    /// The gripper command `a₃`, clipped to [−1, 1].
    pub grip: f64,
    /// Door hinge angle (rad; door-open only, else 0).
    pub door_angle: f64,
    /// The peg's head site (peg-insert-side only).
    pub peg_head: [f64; 3],
    /// Corners of the two collision boxes around the hole (peg-insert-side only): bottom
    /// right 1, top left 1, bottom right 2, top left 2.
    pub hole_boxes: [[f64; 3]; 4],
    /// The second object's position as observed (observation 11..14; the stick tasks'
    /// thermos point), else 0.
    pub obj2: [f64; 3],
    /// The stick's end site (stick-pull only).
    pub stick_end: [f64; 3],
    /// A pad touches the main object (from the contacts of the last substep; stick-push
    /// only).
    pub touching: bool,
    /// The object's quaternion as observed (box-close's lid, the hammer: w x y z as
    /// MuJoCo stores it).
    pub obj_quat: [f64; 4],
    /// A joint the reward reads (hammer: the nail's slide, m; lever-pull: the lever's
    /// hinge, rad; else 0).
    pub obj_joint: f64,
    /// A second point the reward reads (disassemble, assembly: the nut's centre, site
    /// `RoundNut`).
    pub aux: [f64; 3],
}

/// What the rewards read that is fixed at reset (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MwEpisode {
    /// The goal (the observation's last three entries).
    pub target: [f64; 3],
    /// The task's initial object position as the reference defines it per task.
    pub obj_init: [f64; 3],
    /// The TCP after the hand reset.
    pub init_tcp: [f64; 3],
    /// The hand start (the mocap target of the hand reset).
    pub hand_init: [f64; 3],
    /// Left pad position after the hand reset.
    pub init_left_pad: [f64; 3],
    /// Right pad position after the hand reset.
    pub init_right_pad: [f64; 3],
    /// Peg head before the peg is placed (peg-insert-side), or the window handle after the
    /// window is placed (window-open), or the thermos body's origin after placement (the
    /// stick tasks).
    pub aux_init: [f64; 3],
    /// Button travel from its start to the goal in y (button-press).
    pub button_travel: f64,
}

/// A task's reward and its parts at one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct MwEval {
    /// The dense reward in [0, 10].
    pub reward: f64,
    /// The task's success criterion.
    pub success: bool,
    /// The task's distance from object to goal (m, task-specific measure).
    pub obj_to_target: f64,
    /// TCP–object distance (m).
    pub tcp_to_obj: f64,
    /// The grasp (or reach) term in [0, 1].
    pub grasp_reward: f64,
    /// The in-place term in [0, 1].
    pub in_place: f64,
}

fn add3(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// Success radius of reach and push, and the radius of their in-place terms (m).
pub const TARGET_RADIUS: f64 = 0.05;
/// Success radius of pick-place and peg-insert-side (m).
pub const PLACE_SUCCESS_RADIUS: f64 = 0.07;
/// Door-open succeeds when the handle's x is within this of the goal's (m).
pub const DOOR_SUCCESS_X: f64 = 0.08;
/// Drawer-close's in-place radius (m); success at this + 0.015.
pub const DRAWER_RADIUS: f64 = 0.04;
/// Button-press succeeds when the button is within this of the goal in y (m).
pub const BUTTON_SUCCESS: f64 = 0.02;
/// The coffee button's travel from its start to the goal in y (m): the press margin.
pub const COFFEE_BUTTON_TRAVEL: f64 = 0.03;

/// The reward and success of `task` at state `s` of episode `e`.
pub fn evaluate(task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
    match task {
        MetaWorldTask::Reach => reach(s, e),
        MetaWorldTask::Push => push(s, e),
        MetaWorldTask::PickPlace => pick_place(s, e),
        MetaWorldTask::DoorOpen => door_open(s, e),
        MetaWorldTask::DrawerClose => drawer_close(s, e),
        MetaWorldTask::ButtonPress => button_press(s, e),
        MetaWorldTask::WindowOpen => window_open(s, e),
        MetaWorldTask::PegInsertSide => peg_insert_side(s, e),
        MetaWorldTask::ReachWall => reach(s, e),
        MetaWorldTask::PushWall => push_wall(s, e),
        MetaWorldTask::PickPlaceWall => pick_place_wall(s, e),
        MetaWorldTask::DrawerOpen => drawer_open(s, e),
        MetaWorldTask::WindowClose => window_close(s, e),
        MetaWorldTask::ButtonPressWall => button_press_wall(s, e),
        MetaWorldTask::ButtonPressTopdown => button_press_topdown(s, e, 1.0 - s.gripper_opening),
        MetaWorldTask::ButtonPressTopdownWall => {
            button_press_topdown(s, e, s.gripper_opening.max(0.0))
        }
        MetaWorldTask::DoorClose => door_close(s, e),
        MetaWorldTask::PlateSlide => plate_slide(s, e),
        MetaWorldTask::HandlePress | MetaWorldTask::HandlePressSide => handle_press(s, e),
        MetaWorldTask::PlateSlideSide
        | MetaWorldTask::PlateSlideBack
        | MetaWorldTask::PlateSlideBackSide => plate_slide_other(s, e),
        MetaWorldTask::HandlePull => handle_pull(s, e),
        MetaWorldTask::HandlePullSide => handle_pull_side(s, e),
        // The button-press reward with the button's full travel 0.03 as the press margin.
        MetaWorldTask::CoffeeButton => button_press(s, e),
        MetaWorldTask::FaucetOpen => faucet(s, e, [-0.04, 0.0, 0.03]),
        MetaWorldTask::FaucetClose => faucet(s, e, [0.0; 3]),
        MetaWorldTask::DialTurn => dial_turn(s, e),
        MetaWorldTask::HandInsert => hand_insert(s, e),
        MetaWorldTask::PickOutOfHole => pick_out_of_hole(s, e),
        MetaWorldTask::PushBack => push_back(s, e),
        MetaWorldTask::Sweep => sweep(s, e, SWEEP_CAGING),
        MetaWorldTask::SweepInto => sweep(s, e, SWEEP_INTO_CAGING),
        MetaWorldTask::Soccer => soccer(s, e),
        MetaWorldTask::CoffeePush | MetaWorldTask::CoffeePull => coffee_push_pull(s, e),
        MetaWorldTask::StickPush => stick_push(s, e),
        MetaWorldTask::StickPull => stick_pull(s, e),
        MetaWorldTask::Basketball => basketball(s, e),
        MetaWorldTask::BinPicking => bin_picking(s, e),
        MetaWorldTask::DoorLock => door_lock(s, e),
        MetaWorldTask::DoorUnlock => door_unlock(s, e),
        MetaWorldTask::BoxClose => box_close(s, e),
        MetaWorldTask::PegUnplugSide => peg_unplug_side(s, e),
        MetaWorldTask::ShelfPlace => shelf_place(s, e),
        MetaWorldTask::Hammer => hammer(s, e),
        MetaWorldTask::LeverPull => lever_pull(s, e),
        MetaWorldTask::Disassemble => disassemble(s, e),
        MetaWorldTask::Assembly => assembly(s, e),
    }
}

/// Reach: `10 · tolerance(‖tcp − goal‖, (0, 0.05), ‖hand start − goal‖, long tail)`;
/// success at ‖tcp − goal‖ ≤ 0.05.
pub fn reach(s: &MwState, e: &MwEpisode) -> MwEval {
    let d = dist3(s.tcp, e.target);
    let margin = dist3(e.hand_init, e.target);
    let in_place = tolerance(d, (0.0, TARGET_RADIUS), margin, Sigmoid::LongTail);
    MwEval::scored(10.0 * in_place, d <= TARGET_RADIUS).parts(d, d, d, in_place)
}

/// Push: `2 · caging` (high density), plus `1 + reward + 5 · in_place` once the TCP is
/// within 0.02 of the puck with the gripper open, and 10 once the puck is within 0.05 of
/// the goal (also the success).
pub fn push(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let (target_to_obj, in_place) = obj_in_place(s, e);
    let grasped = caging(s, e, &PUCK_CAGING);
    let mut reward = 2.0 * grasped;
    if tcp_to_obj < 0.02 && s.gripper_opening > 0.0 {
        reward += 1.0 + reward + 5.0 * in_place;
    }
    if target_to_obj < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = target_to_obj <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(target_to_obj, tcp_to_obj, grasped, in_place)
}

fn caging_state(s: &MwState, e: &MwEpisode) -> CagingState {
    CagingState {
        obj: s.obj,
        obj_init: e.obj_init,
        tcp: s.tcp,
        init_tcp: e.init_tcp,
        left_pad: s.left_pad,
        right_pad: s.right_pad,
        grip: s.grip,
    }
}

impl MwEval {
    /// A step's reward and success, its parts 0 until [`Self::parts`] sets them.
    fn scored(reward: f64, success: bool) -> Self {
        Self {
            reward,
            success,
            ..Self::default()
        }
    }

    /// The same evaluation with its parts: the object–goal and TCP–object distances (m),
    /// the grasp (or reach) term and the in-place term.
    fn parts(self, obj_to_target: f64, tcp_to_obj: f64, grasp_reward: f64, in_place: f64) -> Self {
        Self {
            obj_to_target,
            tcp_to_obj,
            grasp_reward,
            in_place,
            ..self
        }
    }
}

/// A long-tail tolerance of `d` with bounds (0, `radius`) and margin `margin`: the in-place
/// and reach term most rewards use.
fn long_tail(d: f64, radius: f64, margin: f64) -> f64 {
    tolerance(d, (0.0, radius), margin, Sigmoid::LongTail)
}

/// A tolerance of `d` with bounds (0, `radius`) whose margin is how far the value at reset,
/// `init`, lies beyond the radius, `|init − radius|` (the handle, window, dial and faucet
/// tasks' reach and in-place terms).
fn beyond_radius(d: f64, radius: f64, init: f64, sigmoid: Sigmoid) -> f64 {
    tolerance(d, (0.0, radius), (init - radius).abs(), sigmoid)
}

/// The object's distance to the goal and the place tasks' in-place term: a long tail in
/// (0, 0.05) with the object's distance to the goal at reset as the margin.
fn obj_in_place(s: &MwState, e: &MwEpisode) -> (f64, f64) {
    let obj_to_target = dist3(s.obj, e.target);
    let margin = dist3(e.obj_init, e.target);
    (
        obj_to_target,
        long_tail(obj_to_target, TARGET_RADIUS, margin),
    )
}

/// The shared caging reward of the main object with the task's constants `p`.
fn caging(s: &MwState, e: &MwEpisode, p: &CagingParams) -> f64 {
    gripper_caging_reward(p, &caging_state(s, e))
}

/// Whether the object counts as held and lifted: the TCP within `near` of it
/// (`tcp_to_obj < near`), the gripper open (> 0) and the height `z` more than `lift` (m)
/// above the object's start height. `z` is the object's z unless a task reads another
/// point or coordinate.
fn held_lifted(s: &MwState, e: &MwEpisode, tcp_to_obj: f64, near: f64, z: f64, lift: f64) -> bool {
    tcp_to_obj < near && s.gripper_opening > 0.0 && z - lift > e.obj_init[2]
}

/// The pick-and-lift reward skeleton: `H(grasped, in_place)`, plus `1 + bonus` while the
/// task's bonus applies (`Some`), replaced by 10 once `done`.
fn lift_reward(grasped: f64, in_place: f64, bonus: Option<f64>, done: bool) -> f64 {
    let mut reward = hamacher_product(grasped, in_place);
    if let Some(bonus) = bonus {
        reward += 1.0 + bonus;
    }
    if done {
        reward = 10.0;
    }
    reward
}

/// The press tasks' two terms: `near`, a long tail of the TCP's (pad's, shoulder's)
/// distance `tcp_to_obj` in (0, `near_radius`) with margin `near_margin`, and `pressed`, a
/// long tail of the button's (lock's) distance to the goal in (0, 0.005) with its `travel`
/// as the margin.
fn press_terms(
    tcp_to_obj: f64,
    near_radius: f64,
    near_margin: f64,
    obj_to_target: f64,
    travel: f64,
) -> (f64, f64) {
    (
        long_tail(tcp_to_obj, near_radius, near_margin),
        long_tail(obj_to_target, 0.005, travel),
    )
}

/// The distance from the hand's "shoulder" (hand + `offset`) to the object, scaled by
/// `scale`, now and at reset (from the TCP at reset to the object's point then,
/// `obj_at_reset`).
fn shoulder_dist(
    s: &MwState,
    e: &MwEpisode,
    offset: [f64; 3],
    obj_at_reset: [f64; 3],
    scale: [f64; 3],
) -> (f64, f64) {
    (
        scaled_dist(add3(s.hand, offset), s.obj, scale),
        scaled_dist(add3(e.init_tcp, offset), obj_at_reset, scale),
    )
}

/// The height a funnel round `center` wants the point `p` at: 0 within `threshold` (m) of
/// the funnel's axis in xy, `slope · ln(r − threshold) + base` outside.
fn funnel_floor(p: [f64; 3], center: [f64; 3], threshold: f64, slope: f64, base: f64) -> f64 {
    let radius = ((p[0] - center[0]).powi(2) + (p[1] - center[1]).powi(2)).sqrt();
    if radius <= threshold {
        0.0
    } else {
        slope * (radius - threshold).ln() + base
    }
}

/// 1 at or above `floor`; below it a long tail of the depth in (0, 0.01) with margin
/// `floor / 2` (door-open's and box-close's funnels).
fn above_floor(z: f64, floor: f64) -> f64 {
    if z >= floor {
        1.0
    } else {
        long_tail(floor - z, 0.01, floor / 2.0)
    }
}

/// How upright an object is: `max(1 − ‖q − reference‖ / tol, 0)` of its quaternion `q`.
fn upright(q: [f64; 4], reference: [f64; 4], tol: f64) -> f64 {
    let q_err = (0..4)
        .map(|k| (q[k] - reference[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    (1.0 - q_err / tol).max(0.0)
}

/// The tool tasks' caging of a handle along x of length `handle_length` (m): the caging
/// reward (object radius 0.015, pad threshold 0.02, xz threshold 0.01, `density`) of the
/// object's point whose x snaps to the hand's while within half the length; returns the
/// reward and that point.
fn handle_caging(
    s: &MwState,
    e: &MwEpisode,
    handle_length: f64,
    density: CagingDensity,
) -> (f64, [f64; 3]) {
    let mut handle = s.obj;
    if (s.obj[0] - s.hand[0]).abs() < handle_length / 2.0 {
        handle[0] = s.hand[0];
    }
    let grab = gripper_caging_reward(
        &CagingParams::new(0.015, 0.02, 0.01, density),
        &CagingState {
            obj: handle,
            ..caging_state(s, e)
        },
    );
    (grab, handle)
}

/// The tool tasks' in-place term: 0.1 once `lifted`, plus 0.9 · a long tail of the
/// distance `d` in (0, 0.02) with `margin`.
fn lifted_in_place(lifted: bool, d: f64, margin: f64) -> f64 {
    0.1 * f64::from(u8::from(lifted)) + 0.9 * long_tail(d, 0.02, margin)
}

/// The gripped reach of drawer-close and dial-turn: `H(reach, grip)` with reach a Gaussian
/// tolerance of `tcp_to_obj` in (0, 0.005) with margin `|init − 0.005|` and grip the
/// gripper command clipped to [0, 1].
fn gripped_reach(s: &MwState, tcp_to_obj: f64, init: f64) -> f64 {
    const REACH_RADIUS: f64 = 0.005;
    let reach = beyond_radius(tcp_to_obj, REACH_RADIUS, init, Sigmoid::Gaussian);
    hamacher_product(reach, s.grip.clamp(0.0, 1.0))
}

/// Push's, push-wall's and hand-insert's caging constants (high density).
const PUCK_CAGING: CagingParams = CagingParams::new(0.015, 0.05, 0.005, CagingDensity::High);

/// Pick-place: `H(grasp, in_place)` with pick-place's own caging reward, plus `1 + 5 ·
/// in_place` while the puck is lifted (> 0.01 above its start) near the TCP (< 0.02)
/// with the gripper open, 10 once within 0.05 of the goal; success at ≤ 0.07.
pub fn pick_place(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place) = obj_in_place(s, e);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let grasped =
        pick_place_caging_reward(&caging_state(s, e), e.init_left_pad[1], e.init_right_pad[1]);
    let lifted = held_lifted(s, e, tcp_to_obj, 0.02, s.obj[2], 0.01);
    let bonus = lifted.then_some(5.0 * in_place);
    let reward = lift_reward(grasped, in_place, bonus, obj_to_target < TARGET_RADIUS);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Door-open: `2 · H(ready, grab effort) + 8 · opened`, 10 once the handle's x is within
/// 0.08 of the goal's (the success). `ready` combines staying above a floor that rises
/// with the hand's xy distance to the handle and being at the handle; `opened` pays 0.2
/// once the hinge passed −2° and 0.8 · tolerance of the angle towards 120°.
pub fn door_open(s: &MwState, e: &MwEpisode) -> MwEval {
    let grab = (s.grip.clamp(-1.0, 1.0) + 1.0) / 2.0;
    let hand = s.hand;
    let door = add3(s.obj, [-0.05, 0.0, 0.0]);
    const THRESHOLD: f64 = 0.12;
    let floor = funnel_floor(hand, door, THRESHOLD, 0.04, 0.4);
    let offset = [
        hand[0] - door[0] - 0.05,
        hand[1] - door[1] - 0.03,
        hand[2] - door[2] + 0.01,
    ];
    let at_handle = long_tail(
        (offset[0].powi(2) + offset[1].powi(2) + offset[2].powi(2)).sqrt(),
        THRESHOLD / 2.0,
        0.5,
    );
    let ready = hamacher_product(above_floor(hand[2], floor), at_handle);
    let theta = s.door_angle;
    let pi = std::f64::consts::PI;
    let opened = 0.2 * f64::from(u8::from(theta < -pi / 90.0))
        + 0.8 * long_tail(pi / 2.0 + pi / 6.0 + theta, 0.5, pi / 3.0);
    let x_err = (s.obj[0] - e.target[0]).abs();
    let mut reward = 2.0 * hamacher_product(ready, grab) + 8.0 * opened;
    if x_err <= DOOR_SUCCESS_X {
        reward = 10.0;
    }
    let success = x_err <= DOOR_SUCCESS_X;
    MwEval::scored(reward, success).parts(x_err, dist3(s.tcp, s.obj), grab, opened)
}

/// Drawer-close: `10 · H(H(reach, grip), in_place)`, 10 once the handle is within 0.055
/// of the goal (the success). `reach` is a Gaussian tolerance of the TCP–handle distance.
pub fn drawer_close(s: &MwState, e: &MwEpisode) -> MwEval {
    let target_to_obj = dist3(s.obj, e.target);
    let init = dist3(e.obj_init, e.target);
    let in_place = beyond_radius(target_to_obj, DRAWER_RADIUS, init, Sigmoid::LongTail);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let reach = gripped_reach(s, tcp_to_obj, dist3(e.obj_init, e.init_tcp));
    let success = target_to_obj <= DRAWER_RADIUS + 0.015;
    let reward = if success {
        10.0
    } else {
        10.0 * hamacher_product(reach, in_place)
    };
    MwEval::scored(reward, success).parts(target_to_obj, tcp_to_obj, reach, in_place)
}

/// Button-press: `2 · H(gripper opening, near button) + 8 · pressed` once the TCP is within
/// 0.05 of the button; success when the button is within 0.02 of the goal in y.
pub fn button_press(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let tcp_to_obj_init = dist3(s.obj, e.init_tcp);
    let obj_to_target = (e.target[1] - s.obj[1]).abs();
    let closed = s.gripper_opening.max(0.0);
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.05,
        tcp_to_obj_init,
        obj_to_target,
        e.button_travel,
    );
    let mut reward = 2.0 * hamacher_product(closed, near);
    if tcp_to_obj <= 0.05 {
        reward += 8.0 * pressed;
    }
    let success = obj_to_target <= BUTTON_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// Window-open: `10 · H(reach, in_place)` with the handle's x distance to the goal's for
/// in-place (margin |x₀ − x_goal| − 0.05 = 0.15) and the TCP–handle distance for reach;
/// success at an x distance ≤ 0.05.
pub fn window_open(s: &MwState, e: &MwEpisode) -> MwEval {
    window(s, e, e.obj_init, Sigmoid::LongTail)
}

/// The windows' `10 · H(reach, in_place)`: in place on the handle's x distance to the
/// goal's in (0, 0.05), margin from `handle_init`'s x beyond the radius; reach (with
/// `sigmoid`) on the TCP–handle distance in (0, 0.02), margin from the handle at reset
/// (`aux_init`) and the TCP then beyond the radius; success at an x distance ≤ 0.05.
fn window(s: &MwState, e: &MwEpisode, handle_init: [f64; 3], sigmoid: Sigmoid) -> MwEval {
    let target_to_obj = (s.obj[0] - e.target[0]).abs();
    let init = (handle_init[0] - e.target[0]).abs();
    let in_place = beyond_radius(target_to_obj, TARGET_RADIUS, init, Sigmoid::LongTail);
    const HANDLE_RADIUS: f64 = 0.02;
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let tcp_to_obj_init = dist3(e.aux_init, e.init_tcp);
    let reach = beyond_radius(tcp_to_obj, HANDLE_RADIUS, tcp_to_obj_init, sigmoid);
    let reward = 10.0 * hamacher_product(reach, in_place);
    let success = target_to_obj <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(target_to_obj, tcp_to_obj, reach, in_place)
}

/// Peg-insert-side: the peg head's distance to the goal scaled by (1, 2, 2), an in-place
/// term damped by the hole's two collision boxes, caging (high density, set to 1 while
/// the peg is lifted near the TCP with the gripper open), `H(grasp, in_place)` plus `1 +
/// 5 · in_place` while lifted, 10 at a scaled distance ≤ 0.07 (the success).
pub fn peg_insert_side(s: &MwState, e: &MwEpisode) -> MwEval {
    const SCALE: [f64; 3] = [1.0, 2.0, 2.0];
    const CAGING: CagingParams = CagingParams::new(0.0075, 0.03, 0.005, CagingDensity::High);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let obj_to_target = scaled_dist(s.peg_head, e.target, SCALE);
    let margin = scaled_dist(e.aux_init, e.target, SCALE);
    let in_place = long_tail(obj_to_target, PLACE_SUCCESS_RADIUS, margin);
    let [brc1, tlc1, brc2, tlc2] = s.hole_boxes;
    let box1 = rect_prism_tolerance(s.peg_head, brc1, tlc1);
    let box2 = rect_prism_tolerance(s.peg_head, brc2, tlc2);
    let in_place = hamacher_product(in_place, hamacher_product(box2, box1));
    let lifted = held_lifted(s, e, tcp_to_obj, 0.08, s.obj[2], 0.01);
    let grasped = if lifted { 1.0 } else { caging(s, e, &CAGING) };
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    let reward = lift_reward(grasped, in_place, lifted.then_some(5.0 * in_place), success);
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

fn scaled_dist(a: [f64; 3], b: [f64; 3], scale: [f64; 3]) -> f64 {
    (0..3)
        .map(|k| ((a[k] - b[k]) * scale[k]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// Push-wall: `2 · caging` (high density); near the puck with the gripper open `+1 + 4 ·
/// in_place(midpoint)` (the midpoint (−0.05, 0.77, z) beside the wall, x scaled by 3),
/// once the puck is past y = 0.75 `+1 + 4 + 3 · in_place(goal)`; 10 within 0.05 of the
/// goal; success at ≤ 0.07.
pub fn push_wall(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let midpoint = [-0.05, 0.77, s.obj[2]];
    let (part1, obj_to_target, part2) = wall_terms(s, e, midpoint, [3.0, 1.0, 1.0]);
    let grasped = caging(s, e, &PUCK_CAGING);
    let near = tcp_to_obj < 0.02 && s.gripper_opening > 0.0;
    let reward = wall_reward(2.0 * grasped, near, s, part1, part2, obj_to_target);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, part2)
}

/// The wall tasks' two in-place terms and the object's distance to the goal: `part1`
/// towards `midpoint` beside or above the wall (distances scaled by `scale`, margin from
/// the object's start), `part2` towards the goal (margin from the start), long tails in
/// (0, 0.05).
fn wall_terms(s: &MwState, e: &MwEpisode, midpoint: [f64; 3], scale: [f64; 3]) -> (f64, f64, f64) {
    let part1 = long_tail(
        scaled_dist(s.obj, midpoint, scale),
        TARGET_RADIUS,
        scaled_dist(e.obj_init, midpoint, scale),
    );
    let (obj_to_target, part2) = obj_in_place(s, e);
    (part1, obj_to_target, part2)
}

/// The wall tasks' staged reward: `base`; while `near`, `base + 1 + 4 · part1`, once the
/// object is past the wall (y > 0.75) `base + 1 + 4 + 3 · part2` instead; 10 within 0.05
/// of the goal.
fn wall_reward(
    base: f64,
    near: bool,
    s: &MwState,
    part1: f64,
    part2: f64,
    obj_to_target: f64,
) -> f64 {
    let mut reward = base;
    if near {
        reward = base + 1.0 + 4.0 * part1;
        if s.obj[1] > 0.75 {
            reward = base + 1.0 + 4.0 + 3.0 * part2;
        }
    }
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    reward
}

/// Pick-place-wall: `H(caging (plain), in_place(midpoint))` with the midpoint (x_goal,
/// 0.77, 0.25) above the wall (z scaled by 3); lifted (> 0.015 above the start) near the
/// TCP with the gripper open `+1 + 4 · in_place(midpoint)`, past y = 0.75 `+1 + 4 + 3 ·
/// in_place(goal)`; 10 within 0.05 of the goal; success at ≤ 0.07.
pub fn pick_place_wall(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.015, 0.05, 0.005, CagingDensity::Plain);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let midpoint = [e.target[0], 0.77, 0.25];
    let (part1, obj_to_target, part2) = wall_terms(s, e, midpoint, [1.0, 1.0, 3.0]);
    let grasped = caging(s, e, &CAGING);
    let both = hamacher_product(grasped, part1);
    let near = held_lifted(s, e, tcp_to_obj, 0.02, s.obj[2], 0.015);
    let reward = wall_reward(both, near, s, part1, part2, obj_to_target);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, part2)
}

/// How far drawer-open pulls the drawer (m).
pub const DRAWER_OPEN_DIST: f64 = 0.2;

/// Drawer-open: `5 · (caging + opening)`; opening = tolerance of the handle–goal distance
/// in (0, 0.02), margin 0.2; caging = tolerance of the hand–handle offset scaled by
/// (3, 3, 1) in (0, 0.01), margin its value for the closed drawer and the TCP at reset;
/// success at a handle–goal distance ≤ 0.03.
pub fn drawer_open(s: &MwState, e: &MwEpisode) -> MwEval {
    let handle_error = dist3(s.obj, e.target);
    let opening = long_tail(handle_error, 0.02, DRAWER_OPEN_DIST);
    let handle_init = add3(e.target, [0.0, DRAWER_OPEN_DIST, 0.0]);
    let scale = [3.0, 3.0, 1.0];
    let caging = long_tail(
        scaled_dist(s.obj, s.hand, scale),
        0.01,
        scaled_dist(handle_init, e.init_tcp, scale),
    );
    let reward = 5.0 * (caging + opening);
    let success = handle_error <= 0.03;
    MwEval::scored(reward, success).parts(handle_error, dist3(s.obj, s.hand), caging, opening)
}

/// Window-close: `10 · H(reach, in_place)` as window-open, with the handle's position at
/// reset in both margins (`aux_init`) and a Gaussian reach; success at an x distance
/// ≤ 0.05.
pub fn window_close(s: &MwState, e: &MwEpisode) -> MwEval {
    window(s, e, e.aux_init, Sigmoid::Gaussian)
}

/// Button-press-wall: away from the button (TCP > 0.07) `2 · H((1 − opening)/2, near)`;
/// at it `2 + 2 (1 + opening) + 4 · pressed²`; near has bounds (0, 0.01); success when the
/// button is within 0.03 of the goal in y.
pub fn button_press_wall(s: &MwState, e: &MwEpisode) -> MwEval {
    let (tcp_to_obj, obj_to_target, near, pressed) = small_button_terms(s, e, 1);
    let reward = if tcp_to_obj > 0.07 {
        2.0 * hamacher_product((1.0 - s.gripper_opening) / 2.0, near)
    } else {
        2.0 + 2.0 * (1.0 + s.gripper_opening) + 4.0 * pressed * pressed
    };
    let success = obj_to_target <= 0.03;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// The small buttons' terms (button-press-wall, -topdown): the TCP–button distance, the
/// button's distance to the goal along `axis`, and [`press_terms`] with near bounds
/// (0, 0.01), margin the button's distance from the TCP at reset.
fn small_button_terms(s: &MwState, e: &MwEpisode, axis: usize) -> (f64, f64, f64, f64) {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let obj_to_target = (e.target[axis] - s.obj[axis]).abs();
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.01,
        dist3(s.obj, e.init_tcp),
        obj_to_target,
        e.button_travel,
    );
    (tcp_to_obj, obj_to_target, near, pressed)
}

/// Button-press-topdown (and -wall, which differ in `closed`: `1 − opening` and
/// `max(opening, 0)`): `5 · H(closed, near) + 5 · pressed` once the TCP is within 0.03 of
/// the button; the press is measured in z; success within 0.024 of the goal.
pub fn button_press_topdown(s: &MwState, e: &MwEpisode, closed: f64) -> MwEval {
    let (tcp_to_obj, obj_to_target, near, pressed) = small_button_terms(s, e, 2);
    let mut reward = 5.0 * hamacher_product(closed, near);
    if tcp_to_obj <= 0.03 {
        reward += 5.0 * pressed;
    }
    let success = obj_to_target <= 0.024;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// Door-close: `3 · hand_in_place + 6 · in_place` (both Gaussian: the handle to the goal
/// with margin ‖door − goal‖, the TCP to the goal in (0, 0.0125) with margin ‖hand start −
/// handle‖ + 0.1), 10 within 0.05; success at a handle–goal distance ≤ 0.08.
pub fn door_close(s: &MwState, e: &MwEpisode) -> MwEval {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = tolerance(
        obj_to_target,
        (0.0, TARGET_RADIUS),
        dist3(e.obj_init, e.target),
        Sigmoid::Gaussian,
    );
    let hand_margin = dist3(e.hand_init, s.obj) + 0.1;
    let hand_in_place = tolerance(
        dist3(s.tcp, e.target),
        (0.0, 0.25 * TARGET_RADIUS),
        hand_margin,
        Sigmoid::Gaussian,
    );
    let mut reward = 3.0 * hand_in_place + 6.0 * in_place;
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= 0.08;
    let tcp_to_obj = dist3(s.obj, s.tcp);
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, hand_in_place, in_place)
}

/// Plate-slide: `8 · H(near, in_place)` (both long tails with bounds (0, 0.05): the TCP to
/// the plate, margin ‖init TCP − plate start‖; the plate to the goal, margin ‖plate start −
/// goal‖), 10 within 0.05; success at ≤ 0.07.
pub fn plate_slide(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place, tcp_to_obj, near) = plate_terms(s, e, 0.0);
    let mut reward = 8.0 * hamacher_product(near, in_place);
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, in_place)
}

/// The plate tasks' terms: the plate's distance to the goal and its in place, the TCP's
/// distance to the plate and its near term, long tails in (0, 0.05) with margins the
/// distances at reset (plate start to goal, TCP at reset to plate start) less `cut`.
fn plate_terms(s: &MwState, e: &MwEpisode, cut: f64) -> (f64, f64, f64, f64) {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = long_tail(
        obj_to_target,
        TARGET_RADIUS,
        dist3(e.obj_init, e.target) - cut,
    );
    let tcp_to_obj = dist3(s.tcp, s.obj);
    let near = long_tail(
        tcp_to_obj,
        TARGET_RADIUS,
        dist3(e.init_tcp, e.obj_init) - cut,
    );
    (obj_to_target, in_place, tcp_to_obj, near)
}

/// Plate-slide-side, -back and -back-side: the same two long tails as plate-slide but with
/// the target radius taken off both margins, `1.5 · near` away from the plate, `2 + 7 ·
/// in_place` once the TCP is low (z ≤ 0.03) and within 0.07 of the plate, 10 within 0.05
/// of the goal; success at ≤ 0.07.
pub fn plate_slide_other(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place, tcp_to_obj, near) = plate_terms(s, e, TARGET_RADIUS);
    let mut reward = 1.5 * near;
    if s.tcp[2] <= 0.03 && tcp_to_obj < 0.07 {
        reward = 2.0 + 7.0 * in_place;
    }
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, in_place)
}

/// Handle-pull: `H(caging, in_place)` (caging high density, object radius 0.022, pad
/// threshold 0.05, xz threshold 0.01; in place on the z distance to the goal, margin the
/// goal's height above the box), `+1 + 5 · in_place` with the TCP within 0.035 of the
/// handle, the gripper open and the handle's y − 0.01 above the box's z (the reference
/// compares these two coordinates), 10 within 0.05 of the goal in z (the success).
pub fn handle_pull(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.022, 0.05, 0.01, CagingDensity::High);
    let obj_to_target = (e.target[2] - s.obj[2]).abs();
    let in_place = long_tail(
        obj_to_target,
        TARGET_RADIUS,
        (e.target[2] - e.obj_init[2]).abs(),
    );
    let grasped = caging(s, e, &CAGING);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    // The reference compares the handle's y with the box's z.
    let lifted = held_lifted(s, e, tcp_to_obj, 0.035, s.obj[1], 0.01);
    let done = obj_to_target < TARGET_RADIUS;
    let reward = lift_reward(grasped, in_place, lifted.then_some(5.0 * in_place), done);
    let success = obj_to_target <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Handle-pull-side's success radius (m).
pub const HANDLE_PULL_SIDE_SUCCESS: f64 = 0.08;

/// Handle-pull-side: as handle-pull on the 3-d handle–goal distance (margin from the
/// handle at reset), caging with object radius 0.032 and pad threshold 0.06, the bonus
/// once the handle is 0.01 above its start; 10 within 0.05; success at ≤ 0.08.
pub fn handle_pull_side(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.032, 0.06, 0.01, CagingDensity::High);
    let (obj_to_target, in_place) = obj_in_place(s, e);
    let grasped = caging(s, e, &CAGING);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let lifted = held_lifted(s, e, tcp_to_obj, 0.035, s.obj[2], 0.01);
    let done = obj_to_target < TARGET_RADIUS;
    let reward = lift_reward(grasped, in_place, lifted.then_some(5.0 * in_place), done);
    let success = obj_to_target <= HANDLE_PULL_SIDE_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Hand-insert: `H(caging, in_place)` (caging high density, object radius 0.015), `+1 + 7
/// · in_place` with the TCP within 0.02 of the block and the gripper open, 10 within 0.05
/// of the goal (also the success).
pub fn hand_insert(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place) = obj_in_place(s, e);
    let grasped = caging(s, e, &PUCK_CAGING);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let near = tcp_to_obj < 0.02 && s.gripper_opening > 0.0;
    let done = obj_to_target < TARGET_RADIUS;
    let reward = lift_reward(grasped, in_place, near.then_some(7.0 * in_place), done);
    let success = obj_to_target <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Pick-out-of-hole: `H(caging, in_place)` (caging high density, object radius 0.015,
/// pad threshold 0.02, xz threshold 0.03, desired effort 0.1; in place in (0, 0.02)),
/// `+1 + 5 · H(in_place, above_floor)` once grasped (TCP within 0.04, lifted 0.02 above
/// the start, gripper opening ≥ 0.33), where `above_floor` keeps the TCP above a funnel
/// round the hole; 10 within 0.05 of the goal; success at ≤ 0.07.
pub fn pick_out_of_hole(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams =
        CagingParams::new(0.015, 0.02, 0.03, CagingDensity::High).with_effort(0.1);
    let obj_to_target = dist3(s.obj, e.target);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let floor = funnel_floor(s.tcp, e.obj_init, 0.03, 0.015, 0.15);
    let above_floor = if s.tcp[2] >= floor {
        1.0
    } else {
        long_tail((floor - s.tcp[2]).max(0.0), 0.01, 0.02)
    };
    let grasped = caging(s, e, &CAGING);
    let in_place = long_tail(obj_to_target, 0.02, dist3(e.obj_init, e.target));
    let grasp_success =
        tcp_to_obj < 0.04 && s.obj[2] - 0.02 > e.obj_init[2] && s.gripper_opening >= 0.33;
    let bonus = grasp_success.then_some(5.0 * hamacher_product(in_place, above_floor));
    let reward = lift_reward(grasped, in_place, bonus, obj_to_target < TARGET_RADIUS);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// The dial's radius (m): the observed rim point's distance from its axis.
pub const DIAL_RADIUS: f64 = 0.05;
/// Where the reward wants the TCP relative to the dial's rim point (m).
pub const DIAL_PUSH_OFFSET: [f64; 3] = [0.05, 0.02, 0.09];
/// Dial-turn's in-place and success radius (m).
pub const DIAL_RADIUS_SUCCESS: f64 = 0.07;

/// Dial-turn: `10 · H(H(reach, grip), in_place)`; in place on the rim point's distance to
/// the goal in (0, 0.07), margin |‖push point at reset (`aux_init`) − goal‖ − 0.07|;
/// reach a Gaussian tolerance of the TCP's distance to the push point (rim point +
/// (0.05, 0.02, 0.09)) in (0, 0.005), margin from the TCP at reset; grip = the gripper
/// command clipped to [0, 1]. Success at ≤ 0.07.
pub fn dial_turn(s: &MwState, e: &MwEpisode) -> MwEval {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = beyond_radius(
        obj_to_target,
        DIAL_RADIUS_SUCCESS,
        dist3(e.aux_init, e.target),
        Sigmoid::LongTail,
    );
    let push = add3(s.obj, DIAL_PUSH_OFFSET);
    let tcp_to_obj = dist3(push, s.tcp);
    let reach = gripped_reach(s, tcp_to_obj, dist3(e.aux_init, e.init_tcp));
    let reward = 10.0 * hamacher_product(reach, in_place);
    let success = obj_to_target <= DIAL_RADIUS_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, reach, in_place)
}

/// The faucets' in-place and success radius (m).
pub const FAUCET_RADIUS: f64 = 0.07;
/// How far the faucet's goal lies beside the faucet's base (m): the handle's length.
pub const FAUCET_HANDLE_LENGTH: f64 = 0.175;

/// Faucet-open and -close: `2 · (2 · reach + 3 · in_place)`, 10 within 0.07 of the goal
/// (the success). The handle point is the observed one plus `offset` (open: (−0.04, 0,
/// 0.03), close: 0); in place has margin |‖base − goal‖ − 0.07|, reach is a Gaussian
/// tolerance of the TCP's distance in (0, 0.01), margin |‖base − init TCP‖ − 0.01|.
pub fn faucet(s: &MwState, e: &MwEpisode, offset: [f64; 3]) -> MwEval {
    let obj = add3(s.obj, offset);
    let obj_to_target = dist3(obj, e.target);
    let in_place = beyond_radius(
        obj_to_target,
        FAUCET_RADIUS,
        dist3(e.obj_init, e.target),
        Sigmoid::LongTail,
    );
    const REACH_RADIUS: f64 = 0.01;
    let tcp_to_obj = dist3(obj, s.tcp);
    let init = dist3(e.obj_init, e.init_tcp);
    let reach = beyond_radius(tcp_to_obj, REACH_RADIUS, init, Sigmoid::Gaussian);
    let success = obj_to_target <= FAUCET_RADIUS;
    let reward = if success {
        10.0
    } else {
        2.0 * (2.0 * reach + 3.0 * in_place)
    };
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, reach, in_place)
}

/// Handle-press's success and in-place radius (m, in z).
pub const HANDLE_RADIUS: f64 = 0.02;

/// Handle-press: `10 · H(reach, in_place)`, 10 once the handle is within 0.02 of the goal
/// in z (the success); in-place on the z distance with margin from the handle at reset
/// (`aux_init`), reach on the TCP–handle distance.
pub fn handle_press(s: &MwState, e: &MwEpisode) -> MwEval {
    let target_to_obj = (s.obj[2] - e.target[2]).abs();
    let init = (e.aux_init[2] - e.target[2]).abs();
    let in_place = beyond_radius(target_to_obj, HANDLE_RADIUS, init, Sigmoid::LongTail);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let reach = beyond_radius(
        tcp_to_obj,
        HANDLE_RADIUS,
        dist3(e.aux_init, e.init_tcp),
        Sigmoid::LongTail,
    );
    let success = target_to_obj <= HANDLE_RADIUS;
    let reward = if success {
        10.0
    } else {
        10.0 * hamacher_product(reach, in_place)
    };
    MwEval::scored(reward, success).parts(target_to_obj, tcp_to_obj, reach, in_place)
}

/// Sweep's block start height (m; the reference's initial z).
pub const SWEEP_START_Z: f64 = 0.02;
/// Sweep's goal at the table's edge; its y is the block's start y (m).
pub const SWEEP_GOAL: [f64; 3] = [0.5, 0.65, 0.01];
/// Sweep-into's goal: the hole (m).
pub const SWEEP_INTO_GOAL: [f64; 3] = [0.0, 0.84, 0.02];
/// Soccer's ball start height (m).
pub const SOCCER_START_Z: f64 = 0.03;
/// Basketball's ball start height (m; float32 in the reference).
pub const BASKETBALL_START_Z: f64 = 0.03_f32 as f64;
/// The stick's start height (m).
pub const STICK_START_Z: f64 = 0.02;

/// The block-pushing caging reward's constants of one task (see
/// [`push_caging_reward`]): object radius, gripping bound and xz threshold (m), and
/// whether the goal takes the object's current height (sweep-into).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepParams {
    /// The object's radius: the lower bound of the pads' offsets (m).
    pub obj_radius: f64,
    /// The upper bound of the pads' offsets for the gripping term (m).
    pub grip_margin: f64,
    /// The xz threshold of the TCP–object term (m).
    pub xz_thresh: f64,
    /// The goal's z is replaced by the object's (sweep-into: only xy counts).
    pub flat_target: bool,
}

/// Push-back's caging constants: object radius 0.007, gripping bound r + 0.003, xz 0.01.
pub const PUSH_BACK_CAGING: SweepParams = SweepParams {
    obj_radius: 0.007,
    grip_margin: 0.01,
    xz_thresh: 0.01,
    flat_target: false,
};
/// Sweep's: object radius 0.02, gripping bound r + 0.01, xz 0.005.
pub const SWEEP_CAGING: SweepParams = SweepParams {
    obj_radius: 0.02,
    grip_margin: 0.03,
    xz_thresh: 0.005,
    flat_target: false,
};
/// Sweep-into's: object radius 0.02, gripping bound r + 0.005, xz 0.01, flat goal.
pub const SWEEP_INTO_CAGING: SweepParams = SweepParams {
    obj_radius: 0.02,
    grip_margin: 0.025,
    xz_thresh: 0.01,
    flat_target: true,
};
/// Soccer's: object radius 0.013, gripping bound r + 0.01, xz 0.005.
pub const SOCCER_CAGING: SweepParams = SweepParams {
    obj_radius: 0.013,
    grip_margin: 0.023,
    xz_thresh: 0.005,
    flat_target: false,
};

fn push_caging(s: &MwState, e: &MwEpisode, p: SweepParams) -> f64 {
    push_caging_reward(
        &caging_state(s, e),
        e.init_left_pad[1],
        e.init_right_pad[1],
        p.obj_radius,
        p.grip_margin,
        p.xz_thresh,
    )
}

/// Push-back's and soccer's success radius (m).
pub const PUSH_BACK_SUCCESS: f64 = 0.07;

/// Push-back: `H(caging, in_place)` with the block-pushing caging reward (radius 0.007),
/// `+1 + 5 · in_place` with the TCP within 0.01 of the block, the gripper opening in
/// (0, 0.55) and the block 0.01 closer to the goal than at reset; 10 within 0.05; success
/// at ≤ 0.07.
pub fn push_back(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let obj_to_target = dist3(s.obj, e.target);
    let init = dist3(e.obj_init, e.target);
    let in_place = long_tail(obj_to_target, TARGET_RADIUS, init);
    let grasped = push_caging(s, e, PUSH_BACK_CAGING);
    let pushing = tcp_to_obj < 0.01
        && 0.0 < s.gripper_opening
        && s.gripper_opening < 0.55
        && init - obj_to_target > 0.01;
    let done = obj_to_target < TARGET_RADIUS;
    let reward = lift_reward(grasped, in_place, pushing.then_some(5.0 * in_place), done);
    let success = obj_to_target <= PUSH_BACK_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Sweep and sweep-into: `2 · caging + 6 · H(caging, in_place)` with the block-pushing
/// caging reward, 10 within 0.05 of the goal (also the success). Sweep-into's goal takes
/// the block's current height (only the xy distance counts), also in the in-place margin.
pub fn sweep(s: &MwState, e: &MwEpisode, p: SweepParams) -> MwEval {
    let target = if p.flat_target {
        [e.target[0], e.target[1], s.obj[2]]
    } else {
        e.target
    };
    let obj_to_target = dist3(s.obj, target);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let in_place = long_tail(obj_to_target, TARGET_RADIUS, dist3(e.obj_init, target));
    let grasped = push_caging(s, e, p);
    let mut reward = 2.0 * grasped + 6.0 * hamacher_product(grasped, in_place);
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Soccer: `3 · caging + 6.5 · in_place`; in place on the ball–goal distance with x
/// scaled by 3 in (0, 0.07), margin the (scaled) distance the ball has moved from its
/// start (the reference's margin, 0 at reset), reduced by `2 (y − y_line) / (1 − y_line)`
/// once the ball is past the line 0.1 m in front of the goal more than 0.1 m beside it;
/// 10 at a scaled distance < 0.07; success at an unscaled distance ≤ 0.07.
pub fn soccer(s: &MwState, e: &MwEpisode) -> MwEval {
    const SCALE: [f64; 3] = [3.0, 1.0, 1.0];
    let scaled = scaled_dist(s.obj, e.target, SCALE);
    let moved = scaled_dist(s.obj, e.obj_init, SCALE);
    let mut in_place = long_tail(scaled, PUSH_BACK_SUCCESS, moved);
    let goal_line = e.target[1] - 0.1;
    if s.obj[1] > goal_line && (s.obj[0] - e.target[0]).abs() > 0.1 {
        in_place = (in_place - 2.0 * ((s.obj[1] - goal_line) / (1.0 - goal_line))).clamp(0.0, 1.0);
    }
    let grasped = push_caging(s, e, SOCCER_CAGING);
    let mut reward = 3.0 * grasped + 6.5 * in_place;
    if scaled < PUSH_BACK_SUCCESS {
        reward = 10.0;
    }
    let obj_to_target = dist3(s.obj, e.target);
    let success = obj_to_target <= PUSH_BACK_SUCCESS;
    let tcp_to_obj = dist3(s.obj, s.tcp);
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Coffee-push and -pull: `H(caging, in_place)` (caging medium density: object radius
/// 0.02, pads 0.05, reach 0.04, xz 0.05, effort 0.7; in place on the mug–goal distance
/// with x and y scaled by 2 in (0, 0.05)), `+1 + 5 · in_place` with the TCP within 0.04
/// of the mug and the gripper open, 10 at a scaled distance < 0.05; success at an
/// unscaled distance ≤ 0.07.
pub fn coffee_push_pull(s: &MwState, e: &MwEpisode) -> MwEval {
    const SCALE: [f64; 3] = [2.0, 2.0, 1.0];
    const CAGING: CagingParams = CagingParams::new(0.02, 0.05, 0.05, CagingDensity::Medium)
        .with_reach(0.04)
        .with_effort(0.7);
    let scaled = scaled_dist(s.obj, e.target, SCALE);
    let in_place = long_tail(
        scaled,
        TARGET_RADIUS,
        scaled_dist(e.obj_init, e.target, SCALE),
    );
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let grasped = caging(s, e, &CAGING);
    let near = tcp_to_obj < 0.04 && s.gripper_opening > 0.0;
    let done = scaled < TARGET_RADIUS;
    let reward = lift_reward(grasped, in_place, near.then_some(5.0 * in_place), done);
    let obj_to_target = dist3(s.obj, e.target);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// The stick tasks' radius round the goal (m): stick-push's in-place terms and both
/// tasks' success.
pub const STICK_RADIUS: f64 = 0.12;
/// Where stick-push's reward takes the stick's point (m, from the stick body's origin).
pub const STICK_PUSH_OFFSET: [f64; 3] = [0.015, 0.0, 0.0];

/// Stick-push: the stick point (the stick + (0.015, 0, 0)) caged (high density, object
/// radius 0.04, pads 0.05, xz 0.01, the stick's start as the object's), or, once it is
/// lifted (> 0.01 above its start) within 0.02 of the TCP with the gripper open, `2 + 5 ·
/// stick_in_place + 3 · container_in_place` (both in (0, 0.12), margins from the starts
/// − 0.12; the container is the thermos point, observation 11..14, its start in
/// `aux_init`), 10 once the container is within 0.12 of the goal. Success: container
/// within 0.12 and the stick grasped (a pad touches it, gripper open, lifted).
pub fn stick_push(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.04, 0.05, 0.01, CagingDensity::High);
    let stick = add3(s.obj, STICK_PUSH_OFFSET);
    let tcp_to_stick = dist3(stick, s.tcp);
    let stick_in_place = long_tail(
        dist3(stick, e.target),
        STICK_RADIUS,
        dist3(e.obj_init, e.target) - STICK_RADIUS,
    );
    let container_to_target = dist3(s.obj2, e.target);
    let container_in_place = long_tail(
        container_to_target,
        STICK_RADIUS,
        dist3(e.aux_init, e.target) - STICK_RADIUS,
    );
    let mut grasped = gripper_caging_reward(
        &CAGING,
        &CagingState {
            obj: stick,
            ..caging_state(s, e)
        },
    );
    let mut reward = grasped;
    if held_lifted(s, e, tcp_to_stick, 0.02, stick[2], 0.01) {
        grasped = 1.0;
        reward = 2.0 + 5.0 * stick_in_place + 3.0 * container_in_place;
        if container_to_target <= STICK_RADIUS {
            reward = 10.0;
        }
    }
    let held = s.touching && s.gripper_opening > 0.0 && s.obj[2] - 0.01 > e.obj_init[2];
    let success = held && container_to_target <= STICK_RADIUS;
    MwEval::scored(reward, success).parts(
        container_to_target,
        tcp_to_stick,
        grasped,
        stick_in_place,
    )
}

/// Whether the stick's end is in the handle: beyond it in x, within 0.04 in y and 0.06
/// in z.
pub fn stick_is_inserted(handle: [f64; 3], end: [f64; 3]) -> bool {
    end[0] >= handle[0] && (end[1] - handle[1]).abs() <= 0.04 && (end[2] - handle[2]).abs() <= 0.06
}

/// Stick-pull: the stick caged (high density, object radius 0.014, pads 0.05, xz 0.01,
/// the stick's start as the object's), set to 1 once lifted (> 0.01) within 0.02 of the
/// TCP with the gripper open; `H(grasp, stick_in_place)` (the stick to the container =
/// handle + (0.05, 0, 0), z scaled by 2, margin from the starts with the thermos body's
/// start `aux_init` + (0.05, 0, 0)), grasped `+1 + 5 · stick_in_place`, inserted
/// instead `+1 + 5 + 2 · in_place(stick, goal) + in_place(container, goal)` (margins
/// from the stick's and the thermos body's starts), 10 once the handle is within 0.12
/// of the goal. Success: handle within 0.12 of the goal with the stick inserted.
pub fn stick_pull(s: &MwState, e: &MwEpisode) -> MwEval {
    const R: f64 = 0.05;
    const SCALE: [f64; 3] = [1.0, 1.0, 2.0];
    const CAGING: CagingParams = CagingParams::new(0.014, 0.05, 0.01, CagingDensity::High);
    let shift = [0.05, 0.0, 0.0];
    let stick = s.obj;
    let handle = s.obj2;
    let container = add3(handle, shift);
    let container_init = add3(e.aux_init, shift);
    let tcp_to_stick = dist3(stick, s.tcp);
    let handle_to_target = dist3(handle, e.target);
    let stick_in_place = long_tail(
        scaled_dist(stick, container, SCALE),
        R,
        scaled_dist(e.obj_init, container_init, SCALE),
    );
    let stick_in_place_2 = long_tail(dist3(stick, e.target), R, dist3(e.obj_init, e.target));
    let container_in_place = long_tail(dist3(container, e.target), R, dist3(e.aux_init, e.target));
    let caged = caging(s, e, &CAGING);
    let grasp = held_lifted(s, e, tcp_to_stick, 0.02, stick[2], 0.01);
    let grasped = if grasp { 1.0 } else { caged };
    let both = hamacher_product(grasped, stick_in_place);
    let inserted = stick_is_inserted(handle, s.stick_end);
    let mut reward = both;
    if grasp {
        reward = 1.0 + both + 5.0 * stick_in_place;
        if inserted {
            reward = 1.0 + both + 5.0 + 2.0 * stick_in_place_2 + container_in_place;
            if handle_to_target <= STICK_RADIUS {
                reward = 10.0;
            }
        }
    }
    let success = handle_to_target <= STICK_RADIUS && inserted;
    MwEval::scored(reward, success).parts(handle_to_target, tcp_to_stick, grasped, stick_in_place)
}

/// Basketball's in-place and success radius (m).
pub const BASKETBALL_RADIUS: f64 = 0.08;
/// The height the ball is wanted at above the hoop (m).
pub const BASKETBALL_TARGET_Z: f64 = 0.3;

/// Basketball: the goal's height replaced by 0.3, the ball–goal distance with z scaled by
/// 2; `H(grasp, in_place)` (in (0, 0.08); caging high density, object radius 0.025, pads
/// 0.06, xz 0.005; the grasp 1 once the ball is lifted (> 0.01) within 0.035 of the TCP
/// with the gripper open, which also adds `1 + 5 · in_place`), 10 at a scaled distance
/// < 0.08 (success at ≤ 0.08).
pub fn basketball(s: &MwState, e: &MwEpisode) -> MwEval {
    const SCALE: [f64; 3] = [1.0, 1.0, 2.0];
    const CAGING: CagingParams = CagingParams::new(0.025, 0.06, 0.005, CagingDensity::High);
    let target = [e.target[0], e.target[1], BASKETBALL_TARGET_Z];
    let obj_to_target = scaled_dist(s.obj, target, SCALE);
    let in_place = long_tail(
        obj_to_target,
        BASKETBALL_RADIUS,
        scaled_dist(e.obj_init, target, SCALE),
    );
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let lifted = held_lifted(s, e, tcp_to_obj, 0.035, s.obj[2], 0.01);
    let grasped = if lifted { 1.0 } else { caging(s, e, &CAGING) };
    let done = obj_to_target < BASKETBALL_RADIUS;
    let reward = lift_reward(grasped, in_place, lifted.then_some(5.0 * in_place), done);
    let success = obj_to_target <= BASKETBALL_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Bin-picking: `H(caging, in_place)` (caging high density, object radius 0.015, pads
/// 0.05, xz 0.01, effort 0.7; in place in (0, 0.05), margin the cube's distance to the
/// goal at reset), `+1 + 5 · H(above_floor, in_place)` once grasped (hand within 0.04 of
/// the cube, the cube lifted > 0.02, gripper opening ≥ 0.43); `above_floor` keeps the
/// hand above two funnels round the cube's start and the goal bin; 10 within 0.05 (also
/// the success).
pub fn bin_picking(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams =
        CagingParams::new(0.015, 0.05, 0.01, CagingDensity::High).with_effort(0.7);
    let (obj_to_target, in_place) = obj_in_place(s, e);
    const THRESHOLD: f64 = 0.03;
    let funnel = |c: [f64; 3]| {
        let r = ((s.hand[0] - c[0]).powi(2) + (s.hand[1] - c[1]).powi(2)).sqrt();
        if r > THRESHOLD {
            0.02 * (r - THRESHOLD).ln() + 0.2
        } else {
            0.0
        }
    };
    let floor = funnel(e.obj_init).min(funnel(e.target));
    let above_floor = if s.hand[2] >= floor {
        1.0
    } else {
        long_tail((floor - s.hand[2]).max(0.0), 0.01, 0.05)
    };
    let grasped = caging(s, e, &CAGING);
    let near = dist3(s.obj, s.hand) < 0.04;
    let pinched = s.gripper_opening < 0.43;
    let lifted = s.obj[2] - 0.02 > e.obj_init[2];
    let bonus =
        (near && lifted && !pinched).then_some(5.0 * hamacher_product(above_floor, in_place));
    let reward = lift_reward(grasped, in_place, bonus, obj_to_target < TARGET_RADIUS);
    let success = obj_to_target <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, dist3(s.obj, s.tcp), grasped, in_place)
}

/// The lock bar's travel that the door-lock rewards use as their press margin (m).
pub const LOCK_LENGTH: f64 = 0.1;
/// Door-lock and -unlock succeed within this of the goal (m, in z resp. x).
pub const LOCK_SUCCESS: f64 = 0.02;
/// Door-unlock's "shoulder" point relative to the hand (m).
pub const UNLOCK_SHOULDER_OFFSET: [f64; 3] = [0.0, 0.055, 0.07];
/// Door-lock's and -unlock's distance scale (the lock bar is long in x).
pub const LOCK_SCALE: [f64; 3] = [0.25, 1.0, 0.5];

/// Door-lock: `2 · H(max(opening, 0), near) + 8 · pressed`; near is a long tail of the
/// left pad's distance to the lock's site scaled by (0.25, 1, 0.5) in (0, 0.01), margin
/// that of the pad after the hand reset; pressed a long tail of the site's z distance to
/// the goal in (0, 0.005), margin 0.1. Success at a z distance ≤ 0.02.
pub fn door_lock(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = scaled_dist(s.obj, s.left_pad, LOCK_SCALE);
    let tcp_to_obj_init = scaled_dist(s.obj, e.init_left_pad, LOCK_SCALE);
    let obj_to_target = (e.target[2] - s.obj[2]).abs();
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.01,
        tcp_to_obj_init,
        obj_to_target,
        LOCK_LENGTH,
    );
    let reward = 2.0 * hamacher_product(s.gripper_opening.max(0.0), near) + 8.0 * pressed;
    let success = obj_to_target <= LOCK_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// Door-unlock: `2 · ready + 8 · pushed`; ready is a long tail of the distance from the
/// hand's "shoulder" (hand + (0, 0.055, 0.07)) to the lock's site, scaled by (0.25, 1,
/// 0.5), in (0, 0.02), margin the same for the TCP and the lock at reset; pushed a long
/// tail of the site's x distance to the goal in (0, 0.005), margin 0.1. Success at an x
/// distance ≤ 0.02.
pub fn door_unlock(s: &MwState, e: &MwEpisode) -> MwEval {
    let (shoulder, shoulder_init) =
        shoulder_dist(s, e, UNLOCK_SHOULDER_OFFSET, e.obj_init, LOCK_SCALE);
    let obj_to_target = (e.target[0] - s.obj[0]).abs();
    let (ready, pushed) = press_terms(shoulder, 0.02, shoulder_init, obj_to_target, LOCK_LENGTH);
    let success = obj_to_target <= LOCK_SUCCESS;
    MwEval::scored(2.0 * ready + 8.0 * pushed, success).parts(
        obj_to_target,
        shoulder,
        ready,
        pushed,
    )
}

/// The lid's upright quaternion (w x y z) as box-close's reward states it.
pub const LID_UPRIGHT_QUAT: [f64; 4] = [0.707, 0.0, 0.0, 0.707];
/// Box-close succeeds when the lid is closer than this to the goal (m).
pub const BOX_CLOSE_SUCCESS: f64 = 0.08;

/// Box-close: `(2 · H(grab, ready) + 8 · lifted) · upright`, with 10 in place of the sum
/// once the lid is within 0.08 of the goal (the success). grab = (a₃ + 1) / 2; ready =
/// H(above the floor of a funnel round the lid's handle (lid + (0, 0, 0.02)), long tail of
/// ‖hand − handle‖ in (0, 0.02), margin 0.5); lifted = 0.2 once the handle is above
/// 0.04, plus 0.8 · long tail of ‖(goal − handle) ⊙ (1, 1, 3)‖ in (0, 0.05), margin 0.25;
/// upright = max(1 − ‖q − (0.707, 0, 0, 0.707)‖ / 0.2, 0) of the lid's quaternion q.
pub fn box_close(s: &MwState, e: &MwEpisode) -> MwEval {
    let grab = ((s.grip.clamp(-1.0, 1.0) + 1.0) / 2.0).clamp(0.0, 1.0);
    let upright = upright(s.obj_quat, LID_UPRIGHT_QUAT, 0.2);
    let hand = s.hand;
    let lid = add3(s.obj, [0.0, 0.0, 0.02]);
    let floor = funnel_floor(hand, lid, 0.02, 0.04, 0.4);
    let at_handle = long_tail(dist3(hand, lid), 0.02, 0.5);
    let ready = hamacher_product(above_floor(hand[2], floor), at_handle);
    let lifted = 0.2 * f64::from(u8::from(lid[2] > 0.04))
        + 0.8 * long_tail(scaled_dist(e.target, lid, [1.0, 1.0, 3.0]), 0.05, 0.25);
    let obj_to_target = dist3(s.obj, e.target);
    let success = obj_to_target < BOX_CLOSE_SUCCESS;
    let reward = if success {
        10.0
    } else {
        2.0 * hamacher_product(grab, ready) + 8.0 * lifted
    };
    let tcp_to_obj = dist3(hand, lid);
    MwEval::scored(reward * upright, success).parts(obj_to_target, tcp_to_obj, grab, lifted)
}

/// How far peg-unplug-side's goal lies beside the plug's start (m, along +x).
pub const UNPLUG_DIST: f64 = 0.15;

/// Peg-unplug-side: `2 · caging` (high density, object radius 0.025, pad threshold 0.05,
/// xz threshold 0.005, desired effort 0.8); once the gripper is open beyond 0.5, the plug
/// has moved 0.015 along +x and the TCP is within 0.035 of it `1 + 2 · caging + 5 ·
/// in_place` (in place in (0, 0.05), margin from the plug's end at reset); 10 within 0.05
/// of the goal; success at ≤ 0.07.
pub fn peg_unplug_side(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams =
        CagingParams::new(0.025, 0.05, 0.005, CagingDensity::High).with_effort(0.8);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let grasped = caging(s, e, &CAGING);
    let (obj_to_target, in_place) = obj_in_place(s, e);
    let pulled = s.gripper_opening > 0.5 && s.obj[0] - e.obj_init[0] > 0.015;
    let mut reward = 2.0 * grasped;
    if pulled && tcp_to_obj < 0.035 {
        reward = 1.0 + 2.0 * grasped + 5.0 * in_place;
    }
    if obj_to_target <= TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// Shelf-place: `H(caging, in_place)` (caging plain, object radius 0.02, pad threshold
/// 0.05, xz threshold 0.01; in place in (0, 0.05), margin from the block's start); below
/// the shelf's board (0 < z < 0.24) within 0.15 of the goal in x, in place is reduced by
/// H(y progress over the 0.15 in front of the goal, (0.24 − z) / 0.24) there and set to 0
/// behind the goal's y; lifted (> 0.01 above its start) next to the TCP (< 0.025) with the
/// gripper open `+1 + 5 · in_place`; 10 within 0.05 of the goal; success at ≤ 0.07.
pub fn shelf_place(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.02, 0.05, 0.01, CagingDensity::Plain);
    let obj = s.obj;
    let target = e.target;
    let (obj_to_target, placed) = obj_in_place(s, e);
    let tcp_to_obj = dist3(obj, s.tcp);
    let grasped = caging(s, e, &CAGING);
    let mut in_place = placed;
    let below_board = 0.0 < obj[2] && obj[2] < 0.24;
    let in_x = target[0] - 0.15 < obj[0] && obj[0] < target[0] + 0.15;
    let front = target[1] - 3.0 * TARGET_RADIUS;
    if below_board && in_x && front < obj[1] && obj[1] < target[1] {
        let z_scaling = (0.24 - obj[2]) / 0.24;
        let y_scaling = (obj[1] - front) / (3.0 * TARGET_RADIUS);
        in_place = (in_place - hamacher_product(y_scaling, z_scaling)).clamp(0.0, 1.0);
    }
    if below_board && in_x && obj[1] > target[1] {
        in_place = 0.0;
    }
    // The base term takes the in-place value before the shelf's reductions.
    let lifted = held_lifted(s, e, tcp_to_obj, 0.025, obj[2], 0.01);
    let done = obj_to_target < TARGET_RADIUS;
    let reward = lift_reward(grasped, placed, lifted.then_some(5.0 * in_place), done);
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// The hammer's handle length (m): within half of it in x the handle counts as caged.
pub const HAMMER_HANDLE_LENGTH: f64 = 0.14;
/// Hammer succeeds once the nail's slide passed this (m; its range is 0.1).
pub const NAIL_SUCCESS: f64 = 0.09;
/// The hammer head's striking point relative to the hammer's body (m).
pub const HAMMER_HEAD_OFFSET: [f64; 3] = [0.16, 0.06, 0.0];

/// Hammer: `(2 · caging + 6 · in_place) · level`, 10 in its place on success if it
/// exceeds 5. Caging (high density, object radius 0.015, pad threshold 0.02, xz threshold
/// 0.01) of the handle point whose x is the hand's while within half the handle's length
/// of the hammer's; in place = 0.1 once the head (hammer + (0.16, 0.06, 0)) is above 0.02
/// plus 0.9 · long tail of ‖goal − head‖ in (0, 0.02), margin 0.2; level = max(1 − ‖q −
/// (1, 0, 0, 0)‖ / 0.4, 0) of the hammer's quaternion. Success once the nail's slide
/// exceeds 0.09.
pub fn hammer(s: &MwState, e: &MwEpisode) -> MwEval {
    let head = add3(s.obj, HAMMER_HEAD_OFFSET);
    let level = upright(s.obj_quat, [1.0, 0.0, 0.0, 0.0], 0.4);
    let (grab, handle) = handle_caging(s, e, HAMMER_HANDLE_LENGTH, CagingDensity::High);
    let to_goal = dist3(e.target, head);
    let in_place = lifted_in_place(head[2] > 0.02, to_goal, 0.2);
    let mut reward = (2.0 * grab + 6.0 * in_place) * level;
    let success = s.obj_joint > NAIL_SUCCESS;
    if success && reward > 5.0 {
        reward = 10.0;
    }
    MwEval::scored(reward, success).parts(to_goal, dist3(s.tcp, handle), grab, in_place)
}

/// The lever's length from its hinge to the handle (m).
pub const LEVER_RADIUS: f64 = 0.2;
/// Lever-pull's "shoulder" point relative to the hand (m).
pub const LEVER_SHOULDER_OFFSET: [f64; 3] = [0.0, 0.055, 0.07];
/// Lever-pull succeeds when −θ is within this of π/2 (rad).
pub const LEVER_SUCCESS: f64 = std::f64::consts::PI / 24.0;

/// Lever-pull: `10 · H(ready, in_place)`; ready is a long tail of the distance from the
/// hand's "shoulder" (hand + (0, 0.055, 0.07)) to the lever's handle, scaled by (4, 1,
/// 4), in (0, 0.02), margin the same at reset (`aux_init`: the handle at reset, lever +
/// (0.12, −0.2, 0.25)); in place a long tail of the handle's distance to the goal (the
/// lever + (0.12, 0, 0.45), straight up) in (0, 0.04), margin from the handle at reset.
/// Success when −θ of the lever's hinge is within π/24 of π/2 (`obj_to_target` reports
/// that angle error).
pub fn lever_pull(s: &MwState, e: &MwEpisode) -> MwEval {
    let scale = [4.0, 1.0, 4.0];
    let (shoulder, shoulder_init) = shoulder_dist(s, e, LEVER_SHOULDER_OFFSET, e.aux_init, scale);
    let ready = long_tail(shoulder, 0.02, shoulder_init);
    let lever_error = (-s.obj_joint - std::f64::consts::FRAC_PI_2).abs();
    let in_place = long_tail(dist3(s.obj, e.target), 0.04, dist3(e.aux_init, e.target));
    let reward = 10.0 * hamacher_product(ready, in_place);
    let success = lever_error <= LEVER_SUCCESS;
    MwEval::scored(reward, success).parts(lever_error, shoulder, ready, in_place)
}

/// The nut's handle length the caging threshold uses (m): within half of it in x the
/// handle point takes the hand's x.
pub const WRENCH_HANDLE_LENGTH: f64 = 0.02;
/// The nut's upright quaternion (w x y z): turned by 90° about z, as the model places it.
pub const NUT_UPRIGHT_QUAT: [f64; 4] = [0.707, 0.0, 0.0, 0.707];

/// The nut tasks' shared parts: the caging reward of the handle point (x snapped to the
/// hand's within half the handle length) and the upright factor max(1 − ‖q − (0.707, 0,
/// 0, 0.707)‖ / 0.4, 0).
fn nut_grab_and_upright(s: &MwState, e: &MwEpisode, density: CagingDensity) -> (f64, f64) {
    let (grab, _) = handle_caging(s, e, WRENCH_HANDLE_LENGTH, density);
    (grab, upright(s.obj_quat, NUT_UPRIGHT_QUAT, 0.4))
}

/// Disassemble: `(2 · caging + 6 · in_place) · upright` (caging high density, object
/// radius 0.015, pad threshold 0.02, xz threshold 0.01, of the handle's end); in place =
/// 0.1 once the nut's centre is above 0.02 plus 0.9 · long tail of its distance to the
/// goal + (0, 0, 0.1) in (0, 0.02), margin 0.2. Success (and 10) once the handle's end is
/// above the goal's height (0.15 above the nut's start).
pub fn disassemble(s: &MwState, e: &MwEpisode) -> MwEval {
    let (grab, upright) = nut_grab_and_upright(s, e, CagingDensity::High);
    let center = s.aux;
    let to_goal = dist3(add3(e.target, [0.0, 0.0, 0.1]), center);
    let in_place = lifted_in_place(center[2] > 0.02, to_goal, 0.2);
    let success = s.obj[2] > e.target[2];
    let reward = if success {
        10.0
    } else {
        (2.0 * grab + 6.0 * in_place) * upright
    };
    let obj_to_target = (e.target[2] - s.obj[2]).max(0.0);
    MwEval::scored(reward, success).parts(obj_to_target, dist3(s.tcp, s.obj), grab, in_place)
}

/// Assembly: `(2 · caging + 6 · in_place) · upright` (caging medium density, otherwise as
/// disassemble), 10 on success: the nut's centre within 0.02 of the peg's top (the goal)
/// in xy and below it. In place = 0.1 once lifted (centre above 0.02, or aligned) plus 0.9
/// · long tail of ‖(xy offset, height error) ⊙ (1, 1, 3)‖ in (0, 0.02), margin 0.4, where
/// the wanted height is a funnel round the peg: 0 within 0.01 (0.02 once aligned and
/// below the top) of the peg's axis, 0.02 ln(r − that) + 0.2 outside.
pub fn assembly(s: &MwState, e: &MwEpisode) -> MwEval {
    let (grab, upright) = nut_grab_and_upright(s, e, CagingDensity::Medium);
    let center = s.aux;
    let err = [
        e.target[0] - center[0],
        e.target[1] - center[1],
        e.target[2] - center[2],
    ];
    let radius = (err[0] * err[0] + err[1] * err[1]).sqrt();
    let success = radius < 0.02 && err[2] > 0.0;
    let threshold = if success { 0.02 } else { 0.01 };
    let height = if radius > threshold {
        0.02 * (radius - threshold).ln() + 0.2
    } else {
        0.0
    };
    let scaled = (err[0].powi(2) + err[1].powi(2) + (3.0 * (height - center[2])).powi(2)).sqrt();
    let lifted = center[2] > 0.02 || radius < threshold;
    let in_place = lifted_in_place(lifted, scaled, 0.4);
    let reward = if success {
        10.0
    } else {
        (2.0 * grab + 6.0 * in_place) * upright
    };
    MwEval::scored(reward, success).parts(radius, dist3(s.tcp, s.obj), grab, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;
    /// long tail at normalised distance d.
    fn lt(d: f64) -> f64 {
        1.0 / (9.0 * d * d + 1.0)
    }

    fn episode() -> MwEpisode {
        MwEpisode {
            target: [0.0, 0.85, 0.2],
            obj_init: [0.0, 0.65, 0.02],
            init_tcp: [0.0, 0.6, 0.2],
            hand_init: [0.0, 0.6, 0.2],
            init_left_pad: [0.0, 0.62, 0.2],
            init_right_pad: [0.0, 0.58, 0.2],
            aux_init: [0.0, 0.0, 0.0],
            button_travel: 0.1,
        }
    }

    #[test]
    fn specs_have_consistent_boxes_and_names() {
        for t in MetaWorldTask::ALL {
            let s = t.spec();
            assert_eq!(s.rand_low.len(), s.rand_high.len(), "{t:?}");
            assert!(s.rand_low.iter().zip(s.rand_high).all(|(a, b)| a <= b));
            assert!((0..3).all(|k| s.mocap_low[k] < s.mocap_high[k]));
            assert!((0..3).all(|k| s.mocap_low[k] <= s.hand_init[k]));
            assert_eq!(MetaWorldTask::from_name(s.name), Some(t));
            let bb = format!("{}_bb", s.name);
            assert_eq!(MetaWorldTask::from_name(&bb), Some(t));
        }
        assert_eq!(MetaWorldTask::from_name("metaworld_nothing"), None);
    }

    #[test]
    fn reach_reward_is_ten_inside_and_long_tail_outside() {
        let e = episode();
        // ‖hand start − goal‖ = 0.25 is the margin.
        let inside = MwState {
            tcp: [0.03, 0.85, 0.2],
            ..MwState::default()
        };
        let r = reach(&inside, &e);
        assert_eq!(r.reward, 10.0);
        assert!(r.success);
        let far = MwState {
            tcp: [0.0, 0.85, 0.0],
            ..MwState::default()
        };
        // d = (0.2 − 0.05) / 0.25 = 0.6.
        let r = reach(&far, &e);
        assert!((r.reward - 10.0 * lt(0.6)).abs() < TOL, "{r:?}");
        assert!(!r.success);
    }

    #[test]
    fn push_pays_ten_at_the_goal_and_adds_the_in_place_bonus_when_close() {
        let e = MwEpisode {
            target: [0.0, 0.85, 0.02],
            ..episode()
        };
        let at_goal = MwState {
            obj: [0.04, 0.85, 0.02],
            tcp: [0.0, 0.6, 0.2],
            ..MwState::default()
        };
        let r = push(&at_goal, &e);
        assert_eq!(r.reward, 10.0);
        assert!(r.success);
        // TCP on the puck, gripper open, pads caging it, no grip command: caging 1,
        // grasp = (0 + 1)/2 = 0.5 → 2·0.5 = 1; then +1 + 1 + 5·in_place.
        let s = MwState {
            obj: [0.0, 0.65, 0.02],
            tcp: [0.0, 0.65, 0.02],
            left_pad: [0.0, 0.68, 0.02],
            right_pad: [0.0, 0.62, 0.02],
            gripper_opening: 0.5,
            grip: 0.0,
            ..MwState::default()
        };
        let r = push(&s, &e);
        // in_place: d = (0.2 − 0.05)/0.2 (margin = ‖obj_init − target‖ = 0.2).
        let in_place = lt(0.15 / 0.2);
        let want = 1.0 + 1.0 + 1.0 + 5.0 * in_place;
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }

    #[test]
    fn pick_place_needs_a_lift_for_the_bonus_and_succeeds_within_seven_cm() {
        let e = episode();
        let s = MwState {
            obj: [0.0, 0.85, 0.26],
            tcp: [0.0, 0.85, 0.26],
            ..MwState::default()
        };
        let r = pick_place(&s, &e);
        // 0.06 from the goal: not within 0.05 (no 10), but within 0.07 (success).
        assert!(r.success && r.reward < 10.0, "{r:?}");
        // Lifted next to the TCP with an open gripper: the bonus 1 + 5 in_place comes in.
        let lifted = MwState {
            gripper_opening: 0.3,
            ..s
        };
        let r2 = pick_place(&lifted, &e);
        let in_place = r.in_place;
        assert!(
            (r2.reward - r.reward - 1.0 - 5.0 * in_place).abs() < TOL,
            "{r2:?}"
        );
    }

    #[test]
    fn door_open_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [-0.25, 0.45, 0.15],
            ..episode()
        };
        // Hand exactly at the grasp point (handle + (0, 0.03, −0.01)) with the door shut.
        let obj = [0.05, 0.8, 0.15];
        let s = MwState {
            hand: [0.05, 0.83, 0.14],
            obj,
            grip: 1.0,
            door_angle: 0.0,
            ..MwState::default()
        };
        let r = door_open(&s, &e);
        // ready = H(1, 1) = 1, grab = 1 → 2; opened: the angle term at 2π/3 from
        // (0, 0.5): d = (2π/3 − 0.5)/(π/3).
        let pi = std::f64::consts::PI;
        let d = (2.0 * pi / 3.0 - 0.5) / (pi / 3.0);
        let want = 2.0 + 8.0 * 0.8 * lt(d);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(!r.success);
        // Opened to 2π/3 − 0.25: 0.2 + 0.8 · tolerance(0.25) (inside (0, 0.5)) = 1.
        let open = MwState {
            door_angle: -(2.0 * pi / 3.0 - 0.25),
            ..s
        };
        let r = door_open(&open, &e);
        assert!((r.in_place - 1.0).abs() < TOL, "{r:?}");
        let done = MwState {
            obj: [-0.2, 0.5, 0.15],
            ..open
        };
        let r = door_open(&done, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn drawer_close_succeeds_within_five_and_a_half_cm() {
        let e = MwEpisode {
            target: [0.0, 0.74, 0.09],
            obj_init: [0.0, 0.59, 0.09],
            ..episode()
        };
        let s = |y: f64| MwState {
            obj: [0.0, y, 0.09],
            tcp: [0.0, 0.5, 0.09],
            ..MwState::default()
        };
        let r = drawer_close(&s(0.74 - 0.054), &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        let r = drawer_close(&s(0.74 - 0.056), &e);
        assert!(!r.success, "{r:?}");
        // No grip command → reach term 0 → reward 0.
        assert_eq!(r.reward, 0.0);
        // in place: margin |0.15 − 0.04| = 0.11, d = (0.056 − 0.04)/0.11.
        assert!((r.in_place - lt(0.016 / 0.11)).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn button_press_pays_the_press_only_near_the_button() {
        let e = MwEpisode {
            target: [0.0, 0.78, 0.12],
            button_travel: 0.1,
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let near = MwState {
            obj: [0.0, 0.795, 0.12],
            tcp: [0.0, 0.79, 0.12],
            gripper_opening: 1.0,
            ..MwState::default()
        };
        let r = button_press(&near, &e);
        // near = 1 (0.005 ≤ 0.05), H(1, 1) = 1 → 2; pressed: d = (0.015 − 0.005)/0.1.
        let want = 2.0 + 8.0 * lt(0.01 / 0.1);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(r.success, "0.015 from the goal counts");
        let far = MwState {
            tcp: [0.0, 0.6, 0.12],
            ..near
        };
        let r = button_press(&far, &e);
        assert!(r.reward < 2.0, "{r:?}");
    }

    #[test]
    fn window_open_uses_x_distances_only() {
        let e = MwEpisode {
            target: [0.2, 0.8, 0.16],
            obj_init: [0.0, 0.8, 0.16],
            aux_init: [-0.1, 0.7, 0.2],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let s = MwState {
            obj: [0.16, 0.9, 0.3],
            tcp: [0.16, 0.9, 0.3],
            ..MwState::default()
        };
        let r = window_open(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        let s = MwState {
            obj: [0.0, 0.8, 0.16],
            tcp: [0.0, 0.8, 0.16],
            ..MwState::default()
        };
        let r = window_open(&s, &e);
        // in place: d = (0.2 − 0.05)/0.15 = 1 → 0.1; reach 1 → H(1, 0.1) = 0.1.
        assert!((r.reward - 1.0).abs() < TOL, "{r:?}");
    }

    #[test]
    fn peg_insert_side_scales_y_and_z_and_succeeds_within_seven_cm() {
        let e = MwEpisode {
            target: [-0.27, 0.6, 0.13],
            obj_init: [0.1, 0.6, 0.02],
            aux_init: [0.0, 0.6, 0.02],
            ..episode()
        };
        // Head 0.03 off in z: scaled distance 0.06 ≤ 0.07.
        let s = MwState {
            peg_head: [-0.27, 0.6, 0.16],
            ..MwState::default()
        };
        let r = peg_insert_side(&s, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        assert!((r.obj_to_target - 0.06).abs() < TOL);
        // 0.04 off in y: scaled 0.08 > 0.07.
        let s = MwState {
            peg_head: [-0.27, 0.64, 0.13],
            ..MwState::default()
        };
        let r = peg_insert_side(&s, &e);
        assert!(!r.success, "{r:?}");
        assert!((r.obj_to_target - 0.08).abs() < TOL);
    }

    #[test]
    fn push_wall_pays_the_midpoint_then_the_goal() {
        let e = MwEpisode {
            target: [0.0, 0.87, 0.015],
            obj_init: [0.0, 0.62, 0.015],
            ..episode()
        };
        // At the midpoint (−0.05, 0.77), grasped-near with an open gripper, y > 0.75:
        // the goal branch 2 g + 5 + 3 · in_place(goal).
        let s = MwState {
            obj: [-0.05, 0.77, 0.015],
            tcp: [-0.05, 0.77, 0.015],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = push_wall(&s, &e);
        let d_goal: f64 = (0.05f64.powi(2) + 0.1f64.powi(2)).sqrt();
        let part2 = lt((d_goal - 0.05) / 0.25);
        let want = 2.0 * r.grasp_reward + 5.0 + 3.0 * part2;
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        let done = MwState {
            obj: [0.0, 0.83, 0.015],
            ..s
        };
        let r = push_wall(&done, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn pick_place_wall_needs_a_lift_and_pays_the_midpoint() {
        let e = MwEpisode {
            target: [0.02, 0.87, 0.2],
            obj_init: [0.0, 0.62, 0.015],
            ..episode()
        };
        // At the midpoint above the wall, lifted, near, open: y = 0.77 > 0.75, so the
        // goal branch: H(g, 1) + 5 + 3 · in_place(goal).
        let s = MwState {
            obj: [0.02, 0.77, 0.25],
            tcp: [0.02, 0.77, 0.25],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = pick_place_wall(&s, &e);
        let init = dist3(e.obj_init, e.target);
        let d = dist3(s.obj, e.target);
        let want = hamacher_product(r.grasp_reward, 1.0) + 5.0 + 3.0 * lt((d - 0.05) / init);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        // Not lifted (at the start height): only the product term.
        let low = MwState {
            obj: [0.0, 0.62, 0.015],
            tcp: [0.0, 0.62, 0.015],
            ..s
        };
        let r = pick_place_wall(&low, &e);
        assert!(r.reward < 1.0, "{r:?}");
    }

    #[test]
    fn drawer_open_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.0, 0.54, 0.09],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // Handle fully out at the goal with the hand on it: 5 · (1 + 1).
        let s = MwState {
            obj: [0.0, 0.54, 0.09],
            hand: [0.0, 0.54, 0.09],
            ..MwState::default()
        };
        let r = drawer_open(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // Drawer closed (handle 0.2 from the goal), hand on the handle: opening at
        // d = (0.2 − 0.02)/0.2, caging 1.
        let closed = MwState {
            obj: [0.0, 0.74, 0.09],
            hand: [0.0, 0.74, 0.09],
            ..MwState::default()
        };
        let r = drawer_open(&closed, &e);
        let want = 5.0 * (1.0 + lt(0.18 / 0.2));
        assert!(
            !r.success && (r.reward - want).abs() < 1e-9,
            "{r:?} vs {want}"
        );
    }

    #[test]
    fn window_close_uses_the_initial_handle_for_its_margins() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.2],
            aux_init: [0.21, 0.7, 0.2],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let s = MwState {
            obj: [0.04, 0.7, 0.2],
            tcp: [0.04, 0.7, 0.2],
            ..MwState::default()
        };
        let r = window_close(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // At the start: in place d = (0.21 − 0.05)/0.16 = 1 → 0.1; reach 1.
        let start = MwState {
            obj: [0.21, 0.7, 0.2],
            tcp: [0.21, 0.7, 0.2],
            ..MwState::default()
        };
        let r = window_close(&start, &e);
        assert!((r.reward - 1.0).abs() < 1e-9, "{r:?}");
        assert!(!r.success);
    }

    /// Gaussian sigmoid at normalised distance d.
    fn gauss(d: f64) -> f64 {
        (-0.5 * d * d * (-2.0 * 0.1f64.ln())).exp()
    }

    #[test]
    fn button_press_wall_switches_at_seven_cm() {
        let e = MwEpisode {
            target: [0.0, 0.78, 0.115],
            button_travel: 0.09,
            init_tcp: [0.0, 0.4, 0.15],
            ..episode()
        };
        // At the button, opening 0.5, pressed fully: 2 + 2·1.5 + 4 = 9.
        let s = MwState {
            obj: [0.0, 0.78, 0.115],
            tcp: [0.0, 0.75, 0.115],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = button_press_wall(&s, &e);
        assert!((r.reward - 9.0).abs() < TOL && r.success, "{r:?}");
        // Far: 2 · H(0.25, near) with near a long tail of (0.2 − 0.01)/‖obj − init_tcp‖.
        let far = MwState {
            tcp: [0.0, 0.58, 0.115],
            ..s
        };
        let r = button_press_wall(&far, &e);
        let margin = dist3(s.obj, e.init_tcp);
        let near = lt(0.19 / margin);
        assert!(
            (r.reward - 2.0 * hamacher_product(0.25, near)).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn topdown_buttons_differ_in_the_gripper_term_only() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.1],
            button_travel: 0.09,
            init_tcp: [0.0, 0.4, 0.15],
            ..episode()
        };
        // On the button, pressed to 0.02 above the goal: pressed = lt(0.015/0.09).
        let s = MwState {
            obj: [0.0, 0.8, 0.12],
            tcp: [0.0, 0.8, 0.125],
            gripper_opening: 0.2,
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::ButtonPressTopdown, &s, &e);
        let pressed = lt(0.015 / 0.09);
        assert!((r.reward - 5.0 * 0.8 - 5.0 * pressed).abs() < 1e-9, "{r:?}");
        assert!(r.success, "0.02 ≤ 0.024");
        let r = evaluate(MetaWorldTask::ButtonPressTopdownWall, &s, &e);
        assert!((r.reward - 5.0 * 0.2 - 5.0 * pressed).abs() < 1e-9, "{r:?}");
    }

    #[test]
    fn door_close_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.25, 0.7, 0.15],
            obj_init: [0.05, 0.9, 0.15],
            hand_init: [-0.5, 0.6, 0.2],
            ..episode()
        };
        // Handle 0.07 from the goal, TCP on the goal: 3 · 1 + 6 · gauss((0.07 − 0.05)/m).
        let s = MwState {
            obj: [0.25, 0.77, 0.15],
            tcp: [0.25, 0.7, 0.15],
            ..MwState::default()
        };
        let r = door_close(&s, &e);
        let m = dist3(e.obj_init, e.target);
        let want = 3.0 + 6.0 * gauss(0.02 / m);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success, "0.07 ≤ 0.08");
        let shut = MwState {
            obj: [0.25, 0.72, 0.15],
            ..s
        };
        assert_eq!(door_close(&shut, &e).reward, 10.0);
    }

    #[test]
    fn plate_slide_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.05, 0.85, 0.0],
            obj_init: [0.0, 0.6, 0.0],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // TCP on the plate (near 1), plate 0.15 from the goal: 8 · in_place.
        let s = MwState {
            obj: [0.05, 0.7, 0.0],
            tcp: [0.05, 0.7, 0.0],
            ..MwState::default()
        };
        let r = plate_slide(&s, &e);
        let m = dist3(e.obj_init, e.target);
        let want = 8.0 * lt(0.1 / m);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        let s = MwState {
            obj: [0.05, 0.79, 0.0],
            ..s
        };
        let r = plate_slide(&s, &e);
        assert!(
            r.success && r.reward < 10.0,
            "0.06: success, not yet 10: {r:?}"
        );
    }

    #[test]
    fn handle_press_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.0, 0.66, 0.075],
            aux_init: [0.0, 0.66, 0.172],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // TCP on the handle, halfway down: in place d = (0.05 − 0.02)/(0.097 − 0.02).
        let s = MwState {
            obj: [0.0, 0.66, 0.125],
            tcp: [0.0, 0.66, 0.125],
            ..MwState::default()
        };
        let r = handle_press(&s, &e);
        let want = 10.0 * lt(0.03 / 0.077);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        let down = MwState {
            obj: [0.0, 0.66, 0.09],
            ..s
        };
        let r = handle_press(&down, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }
    #[test]
    fn plate_slide_variants_pay_the_low_push_and_take_the_radius_off_the_margins() {
        let e = MwEpisode {
            target: [-0.25, 0.6, 0.0],
            obj_init: [0.0, 0.6, 0.0],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // Margins: ‖obj_init − target‖ − 0.05 = 0.2, ‖init_tcp − obj_init‖ − 0.05 = 0.1.
        // TCP above the plate (z 0.1 > 0.03), 0.085 away: 1.5 · lt((0.085 − 0.05)/0.1).
        let high = MwState {
            obj: [0.0, 0.6, 0.015],
            tcp: [0.0, 0.6, 0.1],
            ..MwState::default()
        };
        for task in [
            MetaWorldTask::PlateSlideSide,
            MetaWorldTask::PlateSlideBack,
            MetaWorldTask::PlateSlideBackSide,
        ] {
            let r = evaluate(task, &high, &e);
            let want = 1.5 * lt(0.35);
            assert!((r.reward - want).abs() < 1e-9, "{task:?}: {r:?} vs {want}");
            assert!(!r.success);
        }
        // Low TCP (z 0.02) 0.0539 from the plate, plate 0.15 from the goal:
        // 2 + 7 · lt((0.15 − 0.05)/0.2).
        let low = MwState {
            obj: [-0.1, 0.6, 0.0],
            tcp: [-0.05, 0.6, 0.02],
            ..MwState::default()
        };
        let r = plate_slide_other(&low, &e);
        let want = 2.0 + 7.0 * lt(0.5);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        // 0.06 from the goal: success, not yet 10; 0.04: 10.
        let near = MwState {
            obj: [-0.19, 0.6, 0.0],
            tcp: [-0.14, 0.6, 0.02],
            ..low
        };
        let r = plate_slide_other(&near, &e);
        assert!(
            r.success && (r.reward - 2.0 - 7.0 * lt(0.05)).abs() < 1e-9,
            "{r:?}"
        );
        let at = MwState {
            obj: [-0.21, 0.6, 0.0],
            ..low
        };
        let r = plate_slide_other(&at, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn handle_press_side_uses_the_handle_press_reward() {
        let e = MwEpisode {
            target: [-0.084, 0.7, 0.075],
            aux_init: [-0.084, 0.7, 0.172],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // TCP 0.03 beside the handle, handle 0.05 above the goal:
        // H(lt((0.03 − 0.02)/(‖aux − init_tcp‖ − 0.02)), lt((0.05 − 0.02)/0.077)).
        let s = MwState {
            obj: [-0.084, 0.7, 0.125],
            tcp: [-0.054, 0.7, 0.125],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::HandlePressSide, &s, &e);
        let reach = lt(0.01 / (dist3(e.aux_init, e.init_tcp) - 0.02));
        let want = 10.0 * hamacher_product(reach, lt(0.03 / 0.077));
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }
    #[test]
    fn handle_pull_pays_the_lift_bonus_and_succeeds_within_five_cm_in_z() {
        let e = MwEpisode {
            target: [0.0, 0.6, 0.172],
            obj_init: [0.0, 0.85, 0.0],
            ..episode()
        };
        // Handle 0.07 below the goal, TCP on it: in place lt((0.07 − 0.05)/0.172); with
        // the gripper open the bonus 1 + 5 · in_place (y − 0.01 = 0.624 > the box's z 0).
        let closed = MwState {
            obj: [0.05, 0.634, 0.102],
            tcp: [0.05, 0.634, 0.102],
            ..MwState::default()
        };
        let open = MwState {
            gripper_opening: 0.5,
            ..closed
        };
        let r0 = handle_pull(&closed, &e);
        let r1 = handle_pull(&open, &e);
        let in_place = lt(0.02 / 0.172);
        assert!((r0.in_place - in_place).abs() < 1e-9, "{r0:?}");
        assert!(
            (r1.reward - r0.reward - 1.0 - 5.0 * in_place).abs() < 1e-9,
            "{r0:?} {r1:?}"
        );
        assert!(!r1.success);
        let up = MwState {
            obj: [0.05, 0.634, 0.14],
            ..open
        };
        let r = handle_pull(&up, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn handle_pull_side_measures_in_3d_and_succeeds_within_eight_cm() {
        let e = MwEpisode {
            target: [-0.084, 0.7, 0.172],
            obj_init: [-0.13, 0.7, 0.05],
            ..episode()
        };
        // d = ‖(0.046, 0, 0.052)‖ ≈ 0.0694: success (≤ 0.08), not yet 10.
        let closed = MwState {
            obj: [-0.13, 0.7, 0.12],
            tcp: [-0.13, 0.7, 0.12],
            ..MwState::default()
        };
        let open = MwState {
            gripper_opening: 0.5,
            ..closed
        };
        let d = (0.046f64.powi(2) + 0.052f64.powi(2)).sqrt();
        let margin = (0.046f64.powi(2) + 0.122f64.powi(2)).sqrt();
        let in_place = lt((d - 0.05) / margin);
        let r0 = handle_pull_side(&closed, &e);
        let r1 = handle_pull_side(&open, &e);
        assert!((r0.obj_to_target - d).abs() < 1e-12 && (r0.in_place - in_place).abs() < 1e-9);
        assert!(
            (r1.reward - r0.reward - 1.0 - 5.0 * in_place).abs() < 1e-9,
            "{r0:?} {r1:?}"
        );
        assert!(r1.success && r1.reward < 10.0, "{r1:?}");
        // Not lifted (z − 0.01 ≤ the start's z): no bonus.
        let low = MwState {
            obj: [-0.13, 0.7, 0.055],
            tcp: [-0.13, 0.7, 0.055],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = handle_pull_side(&low, &e);
        let in_low = lt((dist3(low.obj, e.target) - 0.05) / margin);
        assert!(
            r.reward < 1.0 && (r.in_place - in_low).abs() < 1e-9,
            "{r:?}"
        );
    }
    #[test]
    fn coffee_button_presses_against_its_three_cm_travel() {
        let e = MwEpisode {
            target: [0.0, 0.69, 0.3],
            button_travel: COFFEE_BUTTON_TRAVEL,
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        // TCP 0.015 behind the button (near = 1), gripper open 1: 2 + 8 · pressed with
        // pressed = lt((0.015 − 0.005)/0.03).
        let s = MwState {
            obj: [0.0, 0.675, 0.3],
            tcp: [0.0, 0.66, 0.3],
            gripper_opening: 1.0,
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::CoffeeButton, &s, &e);
        let want = 2.0 + 8.0 * lt(0.01 / 0.03);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success, "0.015 ≤ 0.02");
        let less = MwState {
            obj: [0.0, 0.665, 0.3],
            tcp: [0.0, 0.65, 0.3],
            ..s
        };
        let r = evaluate(MetaWorldTask::CoffeeButton, &less, &e);
        assert!(!r.success, "0.025 > 0.02: {r:?}");
        assert!(
            (r.reward - 2.0 - 8.0 * lt(0.02 / 0.03)).abs() < 1e-9,
            "{r:?}"
        );
    }
    #[test]
    fn faucet_rewards_match_hand_values() {
        let open = MwEpisode {
            target: [0.175, 0.8, 0.125],
            obj_init: [0.0, 0.8, 0.0],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let m_in = (0.175f64.powi(2) + 0.125f64.powi(2)).sqrt() - 0.07;
        let m_reach = 0.2f64.sqrt() - 0.01;
        // Open: the handle point is the observed one + (−0.04, 0, 0.03); TCP on it.
        let s = MwState {
            obj: [0.1, 0.7, 0.114],
            tcp: [0.06, 0.7, 0.144],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::FaucetOpen, &s, &open);
        let d = (0.115f64.powi(2) + 0.1f64.powi(2) + 0.019f64.powi(2)).sqrt();
        let want = 2.0 * (2.0 + 3.0 * lt((d - 0.07) / m_in));
        assert!((r.obj_to_target - d).abs() < 1e-12, "{r:?}");
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        let turned = MwState {
            obj: [0.2, 0.8, 0.1],
            ..s
        };
        let r = evaluate(MetaWorldTask::FaucetOpen, &turned, &open);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // Close: no offset; the TCP 0.02 from the handle: reach = gauss((0.02 − 0.01)/m).
        let close = MwEpisode {
            target: [-0.175, 0.8, 0.125],
            ..open
        };
        let s = MwState {
            obj: [-0.1, 0.75, 0.114],
            tcp: [-0.1, 0.73, 0.114],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::FaucetClose, &s, &close);
        let d = (0.075f64.powi(2) + 0.05f64.powi(2) + 0.011f64.powi(2)).sqrt();
        let want = 2.0 * (2.0 * gauss(0.01 / m_reach) + 3.0 * lt((d - 0.07) / m_in));
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }
    #[test]
    fn dial_turn_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.0, 0.73, 0.03],
            aux_init: [0.05, 0.67, 0.09],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // Turned by 90°: the rim point ‖(0.05, −0.03, −0.03)‖ ≈ 0.0656 from the goal, TCP
        // at the push point, gripper closed: 10 · H(1, 1).
        let s = MwState {
            obj: [0.05, 0.7, 0.0],
            tcp: [0.1, 0.72, 0.09],
            grip: 1.0,
            ..MwState::default()
        };
        let r = dial_turn(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // At the start with half a grip: reach = H(1, 0.5) = 0.5, in place a long tail.
        let start = MwState {
            obj: [0.0, 0.65, 0.0],
            tcp: [0.05, 0.67, 0.09],
            grip: 0.5,
            ..MwState::default()
        };
        let r = dial_turn(&start, &e);
        let d = 0.0073f64.sqrt();
        let margin = 0.0097f64.sqrt() - 0.07;
        let in_place = lt((d - 0.07) / margin);
        let want = 10.0 * hamacher_product(0.5, in_place);
        assert!((r.grasp_reward - 0.5).abs() < TOL, "{r:?}");
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }
    #[test]
    fn hand_insert_pays_seven_in_place_near_the_block_and_ten_in_the_hole() {
        let e = MwEpisode {
            target: [0.0, 0.84, -0.02],
            obj_init: [0.0, 0.65, 0.05],
            ..episode()
        };
        let closed = MwState {
            obj: [0.0, 0.75, 0.05],
            tcp: [0.0, 0.75, 0.05],
            ..MwState::default()
        };
        let open = MwState {
            gripper_opening: 0.5,
            ..closed
        };
        let in_place = lt((0.013f64.sqrt() - 0.05) / 0.041f64.sqrt());
        let r0 = hand_insert(&closed, &e);
        let r1 = hand_insert(&open, &e);
        assert!((r0.in_place - in_place).abs() < 1e-9, "{r0:?}");
        assert!(
            (r1.reward - r0.reward - 1.0 - 7.0 * in_place).abs() < 1e-9,
            "{r0:?} {r1:?}"
        );
        assert!(!r1.success);
        let inside = MwState {
            obj: [0.0, 0.84, 0.02],
            ..open
        };
        let r = hand_insert(&inside, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }
    #[test]
    fn pick_out_of_hole_pays_the_grasp_bonus_above_its_funnel() {
        let e = MwEpisode {
            target: [0.0, 0.55, 0.2],
            obj_init: [0.0, 0.75, 0.02],
            ..episode()
        };
        let in_place = lt((0.0325f64.sqrt() - 0.02) / 0.0724f64.sqrt());
        // Lifted, TCP on the block, gripper at 0.5 (≥ 0.33): bonus 1 + 5 · H(in_place, 1)
        // (the funnel's floor 0.015 ln(0.05 − 0.03) + 0.15 ≈ 0.091 is below the TCP);
        // pinched (0.2 < 0.33): none.
        let held = MwState {
            obj: [0.0, 0.7, 0.1],
            tcp: [0.0, 0.7, 0.1],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let pinched = MwState {
            gripper_opening: 0.2,
            ..held
        };
        let r1 = pick_out_of_hole(&held, &e);
        let r0 = pick_out_of_hole(&pinched, &e);
        assert!((r1.in_place - in_place).abs() < 1e-9, "{r1:?}");
        assert!(
            (r1.reward - r0.reward - 1.0 - 5.0 * in_place).abs() < 1e-9,
            "{r0:?} {r1:?}"
        );
        // TCP 0.019 below the block, under the funnel's floor: the bonus is damped by
        // above_floor = lt((floor − z − 0.01)/0.02).
        let low = MwState {
            tcp: [0.0, 0.7, 0.081],
            ..held
        };
        let floor = 0.015 * 0.02f64.ln() + 0.15;
        let above = lt((floor - 0.081 - 0.01) / 0.02);
        let r = pick_out_of_hole(&low, &e);
        let low_pinched = MwState {
            gripper_opening: 0.2,
            ..low
        };
        let r_p = pick_out_of_hole(&low_pinched, &e);
        let want = 1.0 + 5.0 * hamacher_product(in_place, above);
        assert!((r.reward - r_p.reward - want).abs() < 1e-9, "{r:?} {r_p:?}");
        assert!(!r.success);
        let done = MwState {
            obj: [0.0, 0.55, 0.26],
            ..held
        };
        let r = pick_out_of_hole(&done, &e);
        assert!(r.success && r.reward < 10.0, "0.06: success, not 10: {r:?}");
    }

    #[test]
    fn push_back_pays_the_bonus_only_with_a_half_open_gripper_and_progress() {
        let e = MwEpisode {
            target: [0.0, 0.65, 0.02],
            obj_init: [0.0, 0.85, 0.02],
            ..episode()
        };
        // 0.1 from the goal (margin 0.2): in place lt(0.05 / 0.2); TCP on the block.
        let s = |opening: f64, y: f64| MwState {
            obj: [0.0, y, 0.02],
            tcp: [0.0, y, 0.02],
            left_pad: [0.0, y + 0.03, 0.02],
            right_pad: [0.0, y - 0.03, 0.02],
            gripper_opening: opening,
            ..MwState::default()
        };
        let wide = push_back(&s(0.6, 0.75), &e);
        let half = push_back(&s(0.3, 0.75), &e);
        let in_place = lt(0.25);
        assert!((wide.in_place - in_place).abs() < 1e-12, "{wide:?}");
        assert!(
            (wide.reward - hamacher_product(wide.grasp_reward, in_place)).abs() < 1e-12,
            "{wide:?}"
        );
        assert!(
            (half.reward - wide.reward - 1.0 - 5.0 * in_place).abs() < 1e-12,
            "{half:?} {wide:?}"
        );
        // No progress yet (the block at its start): no bonus.
        let start = push_back(&s(0.3, 0.85), &e);
        assert!(start.reward < 1.0, "{start:?}");
        // 0.06 from the goal: success, not yet 10; 0.04: 10.
        let r = push_back(&s(0.6, 0.71), &e);
        assert!(r.success && r.reward < 10.0, "{r:?}");
        assert_eq!(push_back(&s(0.6, 0.69), &e).reward, 10.0);
    }

    #[test]
    fn sweep_rewards_match_hand_values_and_sweep_into_ignores_the_height() {
        let e = MwEpisode {
            target: [0.5, 0.65, 0.01],
            obj_init: [0.0, 0.65, 0.02],
            ..episode()
        };
        let s = MwState {
            obj: [0.3, 0.65, 0.02],
            tcp: [0.3, 0.65, 0.02],
            ..MwState::default()
        };
        let r = sweep(&s, &e, SWEEP_CAGING);
        let d = (0.2f64.powi(2) + 0.01f64.powi(2)).sqrt();
        let m = (0.5f64.powi(2) + 0.01f64.powi(2)).sqrt();
        let in_place = lt((d - 0.05) / m);
        let g = r.grasp_reward;
        assert!((r.in_place - in_place).abs() < 1e-12, "{r:?}");
        assert!(
            (r.reward - 2.0 * g - 6.0 * hamacher_product(g, in_place)).abs() < 1e-12,
            "{r:?}"
        );
        // 0.0412 from the goal: 10 and success.
        let near = MwState {
            obj: [0.46, 0.65, 0.02],
            ..s
        };
        let r = sweep(&near, &e, SWEEP_CAGING);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // Sweep-into: the goal takes the block's height; 0.04 away in y counts as 0.04.
        let into = MwEpisode {
            target: SWEEP_INTO_GOAL,
            obj_init: [0.0, 0.65, 0.07],
            ..episode()
        };
        let over = MwState {
            obj: [0.0, 0.8, 0.07],
            tcp: [0.0, 0.8, 0.07],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::SweepInto, &over, &into);
        assert!((r.obj_to_target - 0.04).abs() < 1e-12 && r.success, "{r:?}");
        let on = MwState {
            obj: [0.0, 0.74, 0.07],
            ..over
        };
        let r = evaluate(MetaWorldTask::SweepInto, &on, &into);
        assert!((r.in_place - lt(0.05 / 0.19)).abs() < 1e-12, "{r:?}");
        assert!(!r.success);
    }

    #[test]
    fn soccer_scales_x_and_damps_balls_beside_the_goal() {
        let e = MwEpisode {
            target: [0.0, 0.85, 0.0],
            obj_init: [0.0, 0.65, 0.03],
            ..episode()
        };
        let at = |x: f64, y: f64| MwState {
            obj: [x, y, 0.03],
            tcp: [0.0, 0.5, 0.2],
            ..MwState::default()
        };
        // In front of the goal line: margin the scaled distance moved.
        let r = soccer(&at(0.02, 0.75), &e);
        let scaled = (0.06f64.powi(2) + 0.1f64.powi(2) + 0.03f64.powi(2)).sqrt();
        let moved = (0.06f64.powi(2) + 0.1f64.powi(2)).sqrt();
        let in_place = lt((scaled - 0.07) / moved);
        assert!((r.in_place - in_place).abs() < 1e-12, "{r:?}");
        assert!(
            (r.reward - 3.0 * r.grasp_reward - 6.5 * in_place).abs() < 1e-12,
            "{r:?}"
        );
        // Past the line (y 0.76 > 0.75) and 0.11 beside the goal: minus 2 · 0.01 / 0.25.
        let r = soccer(&at(0.11, 0.76), &e);
        let scaled = (0.33f64.powi(2) + 0.09f64.powi(2) + 0.03f64.powi(2)).sqrt();
        let moved = (0.33f64.powi(2) + 0.11f64.powi(2)).sqrt();
        let want = lt((scaled - 0.07) / moved) - 0.08;
        assert!(
            want > 0.0 && (r.in_place - want).abs() < 1e-12,
            "{r:?} vs {want}"
        );
        // At its start the ball has not moved: margin 0, the in-place term is a step (0
        // outside the radius), as the reference's margin gives.
        assert_eq!(soccer(&at(0.0, 0.65), &e).in_place, 0.0);
        // Success on the unscaled distance; 10 on the scaled one.
        let r = soccer(&at(0.03, 0.83), &e);
        assert!(r.success && r.reward < 10.0, "{r:?}");
        let r = soccer(&at(0.0, 0.8), &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn coffee_push_and_pull_scale_x_and_y_by_two() {
        let e = MwEpisode {
            target: [0.0, 0.75, 0.0],
            obj_init: [0.0, 0.6, 0.0],
            ..episode()
        };
        let s = |opening: f64| MwState {
            obj: [0.03, 0.72, 0.0],
            tcp: [0.03, 0.72, 0.03],
            gripper_opening: opening,
            ..MwState::default()
        };
        // Scaled distance ‖(0.06, −0.06, 0)‖ (margin 0.3), unscaled 0.0424: success, not 10.
        let closed = coffee_push_pull(&s(0.0), &e);
        let open = coffee_push_pull(&s(0.5), &e);
        let in_place = lt((0.0072f64.sqrt() - 0.05) / 0.3);
        assert!((closed.in_place - in_place).abs() < 1e-12, "{closed:?}");
        assert!(closed.success && closed.reward < 10.0, "{closed:?}");
        assert!(
            (open.reward - closed.reward - 1.0 - 5.0 * in_place).abs() < 1e-12,
            "{open:?} {closed:?}"
        );
        for task in [MetaWorldTask::CoffeePush, MetaWorldTask::CoffeePull] {
            let near = MwState {
                obj: [0.01, 0.73, 0.0],
                ..s(0.0)
            };
            let r = evaluate(task, &near, &e);
            assert!(r.success && r.reward == 10.0, "{task:?}: {r:?}");
        }
    }

    #[test]
    fn stick_push_needs_the_lifted_stick_and_a_touch_for_success() {
        let e = MwEpisode {
            target: [0.4, 0.6, 0.132],
            obj_init: [-0.05, 0.6, 0.02],
            aux_init: [0.2, 0.6, 0.0],
            ..episode()
        };
        // Stick lifted to 0.06, the TCP on its point (+0.015 in x), gripper open.
        let held = |container_x: f64, touching: bool| MwState {
            obj: [0.1, 0.6, 0.06],
            tcp: [0.115, 0.6, 0.06],
            gripper_opening: 0.5,
            obj2: [container_x, 0.6, 0.132],
            touching,
            ..MwState::default()
        };
        let r = stick_push(&held(0.25, true), &e);
        let stick_d = (0.285f64.powi(2) + 0.072f64.powi(2)).sqrt();
        let stick_m = (0.45f64.powi(2) + 0.112f64.powi(2)).sqrt() - 0.12;
        let cont_m = (0.2f64.powi(2) + 0.132f64.powi(2)).sqrt() - 0.12;
        let want = 2.0 + 5.0 * lt((stick_d - 0.12) / stick_m) + 3.0 * lt(0.03 / cont_m);
        assert!((r.reward - want).abs() < 1e-12, "{r:?} vs {want}");
        assert!(!r.success && r.grasp_reward == 1.0, "{r:?}");
        // Container 0.1 from the goal: 10; success only with a pad touching the stick.
        let r = stick_push(&held(0.3, false), &e);
        assert!(r.reward == 10.0 && !r.success, "{r:?}");
        assert!(stick_push(&held(0.3, true), &e).success);
        // On the table (not lifted): the caging reward only, no success.
        let low = MwState {
            obj: [0.1, 0.6, 0.025],
            tcp: [0.115, 0.6, 0.025],
            ..held(0.3, true)
        };
        let r = stick_push(&low, &e);
        assert!(r.reward < 1.0 && !r.success, "{r:?}");
    }

    #[test]
    fn stick_pull_pays_for_the_insertion_and_succeeds_only_inserted() {
        let e = MwEpisode {
            target: [0.4, 0.5, 0.02],
            obj_init: [-0.05, 0.6, 0.02],
            aux_init: [0.2, 0.69, 0.0],
            ..episode()
        };
        // Grasped and lifted to the handle's height, the end short of the handle.
        let s = |end_x: f64| MwState {
            obj: [0.1, 0.6, 0.132],
            tcp: [0.1, 0.6, 0.132],
            gripper_opening: 0.5,
            obj2: [0.2, 0.6, 0.132],
            stick_end: [end_x, 0.6, 0.132],
            ..MwState::default()
        };
        let sip = lt((0.15 - 0.05) / 0.0997f64.sqrt());
        let r = stick_pull(&s(0.15), &e);
        assert!((r.in_place - sip).abs() < 1e-12, "{r:?}");
        assert!((r.reward - 1.0 - 6.0 * sip).abs() < 1e-12, "{r:?}");
        assert!(!r.success);
        // Inserted (end beyond the handle in x): 1 + H + 5 + 2 · sip₂ + container.
        let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let sip2 = lt((n([-0.3, 0.1, 0.112]) - 0.05) / n([-0.45, 0.1, 0.0]));
        let cip = lt((n([-0.15, 0.1, 0.112]) - 0.05) / n([-0.2, 0.19, -0.02]));
        let r = stick_pull(&s(0.23), &e);
        let want = 1.0 + sip + 5.0 + 2.0 * sip2 + cip;
        assert!((r.reward - want).abs() < 1e-12, "{r:?} vs {want}");
        // Handle 0.114 from the goal (0.112 of it in z): success and 10 with the stick in;
        // with its end short of the handle no success.
        let there = |end_x: f64| MwState {
            obj2: [0.4, 0.52, 0.132],
            stick_end: [end_x, 0.52, 0.132],
            ..s(0.0)
        };
        let r = stick_pull(&there(0.43), &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        assert!(!stick_pull(&there(0.39), &e).success);
        assert!(stick_is_inserted([0.2, 0.6, 0.132], [0.2, 0.639, 0.073]));
        assert!(!stick_is_inserted([0.2, 0.6, 0.132], [0.2, 0.641, 0.132]));
    }

    #[test]
    fn basketball_wants_the_ball_at_point_three_with_z_doubled() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.25],
            obj_init: [0.0, 0.65, 0.03],
            ..episode()
        };
        let held = |y: f64, z: f64| MwState {
            obj: [0.0, y, z],
            tcp: [0.0, y, z],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = basketball(&held(0.7, 0.2), &e);
        let ip = lt((0.05f64.sqrt() - 0.08) / 0.3141f64.sqrt());
        assert!((r.in_place - ip).abs() < 1e-12, "{r:?}");
        assert!((r.reward - 1.0 - 6.0 * ip).abs() < 1e-12 && r.grasp_reward == 1.0);
        let r = basketball(&held(0.78, 0.32), &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // 0.06 above the wanted height counts 0.12.
        let r = basketball(&held(0.8, 0.36), &e);
        assert!(
            !r.success && (r.obj_to_target - 0.12).abs() < 1e-12,
            "{r:?}"
        );
    }

    #[test]
    fn bin_picking_pays_the_grasp_bonus_above_its_two_funnels() {
        let e = MwEpisode {
            target: [0.12, 0.7, 0.0],
            obj_init: [-0.12, 0.7, 0.03],
            ..episode()
        };
        let s = |opening: f64| MwState {
            hand: [0.0, 0.7, 0.1],
            obj: [0.0, 0.7, 0.08],
            tcp: [0.0, 0.7, 0.08],
            gripper_opening: opening,
            ..MwState::default()
        };
        let held = bin_picking(&s(0.5), &e);
        let pinched = bin_picking(&s(0.3), &e);
        let margin = (0.24f64.powi(2) + 0.03f64.powi(2)).sqrt();
        let ip = lt(((0.12f64.powi(2) + 0.08f64.powi(2)).sqrt() - 0.05) / margin);
        // Both funnels 0.12 away: floor 0.02 ln(0.09) + 0.2 above the hand's 0.1.
        let floor = 0.02 * 0.09f64.ln() + 0.2;
        let above = lt((floor - 0.1 - 0.01) / 0.05);
        assert!((held.in_place - ip).abs() < 1e-12, "{held:?}");
        let want = 1.0 + 5.0 * hamacher_product(above, ip);
        assert!(
            (held.reward - pinched.reward - want).abs() < 1e-12,
            "{held:?} {pinched:?}"
        );
        let done = MwState {
            obj: [0.12, 0.7, 0.045],
            ..s(0.5)
        };
        let r = bin_picking(&done, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }
    #[test]
    fn door_lock_pays_the_press_in_z_and_succeeds_within_two_cm() {
        let e = MwEpisode {
            target: [0.1, 0.686, 0.111],
            ..episode()
        };
        // The bar level, the left pad on its site, the gripper open: near = 1, H(1, 1) =
        // 1; pressed at d = (0.11 − 0.005)/0.1.
        let level = MwState {
            obj: [0.185, 0.686, 0.221],
            left_pad: [0.185, 0.686, 0.221],
            gripper_opening: 1.0,
            ..MwState::default()
        };
        let r = door_lock(&level, &e);
        let want = 2.0 + 8.0 * lt(0.105 / 0.1);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(!r.success);
        // Turned down to 0.019 above the goal, gripper shut (no near term), the pad 0.4 m
        // off in x (scaled: 0.1; margin: the scaled offset from the pad at reset).
        let down = MwState {
            obj: [0.185, 0.686, 0.13],
            left_pad: [0.585, 0.686, 0.13],
            gripper_opening: 0.0,
            ..MwState::default()
        };
        let r = door_lock(&down, &e);
        assert!(r.success, "{r:?}");
        assert!((r.reward - 8.0 * lt(0.014 / 0.1)).abs() < TOL, "{r:?}");
        let margin =
            ((0.185f64 * 0.25).powi(2) + 0.066f64.powi(2) + (0.07f64 * 0.5).powi(2)).sqrt();
        assert!((r.tcp_to_obj - 0.1).abs() < TOL, "{r:?}");
        assert!(
            (r.grasp_reward - lt((0.1 - 0.01) / margin)).abs() < TOL,
            "{r:?}"
        );
        let miss = MwState {
            obj: [0.185, 0.686, 0.132],
            ..down
        };
        assert!(!door_lock(&miss, &e).success);
    }

    #[test]
    fn door_unlock_pays_the_shoulder_and_the_push_in_x() {
        let e = MwEpisode {
            target: [0.2, 0.686, 0.211],
            obj_init: [0.1, 0.726, 0.211],
            init_tcp: [0.0, 0.6, 0.2],
            ..episode()
        };
        // The shoulder (hand + (0, 0.055, 0.07)) on the lock's site: ready 1; the site
        // 0.1 from the goal in x.
        let obj = [0.1, 0.686, 0.121];
        let s = MwState {
            obj,
            hand: [0.1, 0.631, 0.051],
            ..MwState::default()
        };
        let r = door_unlock(&s, &e);
        let want = 2.0 + 8.0 * lt(0.095 / 0.1);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        // The hand 0.1 m lower: scaled distance 0.05, margin the scaled shoulder–lock
        // offset at reset (−0.1, −0.071, 0.059) ⊙ (0.25, 1, 0.5); the site 0.015 from the
        // goal: success.
        let s = MwState {
            obj: [0.185, 0.686, 0.2],
            hand: [0.185, 0.631, 0.03],
            ..MwState::default()
        };
        let r = door_unlock(&s, &e);
        let margin = (0.025f64.powi(2) + 0.071f64.powi(2) + 0.0295f64.powi(2)).sqrt();
        let want = 2.0 * lt((0.05 - 0.02) / margin) + 8.0 * lt(0.01 / 0.1);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success);
    }

    #[test]
    fn box_close_is_scaled_by_the_lid_being_upright() {
        let e = MwEpisode {
            target: [0.0, 0.75, 0.133],
            ..episode()
        };
        let upright = [0.707, 0.0, 0.0, 0.707];
        // On the box, 0.07 below the goal: success, 10 · upright (1).
        let closed = MwState {
            obj: [0.0, 0.75, 0.063],
            obj_quat: upright,
            ..MwState::default()
        };
        let r = box_close(&closed, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // Not turned by 90° about z (identity): error ‖(0.293, 0, 0, −0.707)‖ > 0.2 → 0.
        let flipped = MwState {
            obj_quat: [1.0, 0.0, 0.0, 0.0],
            ..closed
        };
        let r = box_close(&flipped, &e);
        assert!(r.success && r.reward == 0.0, "{r:?}");
        // Lifted 0.03 (handle point at 0.05 > 0.04), the hand on the handle point, grip
        // closed: 2 · H(1, H(1, 1)) + 8 · (0.2 + 0.8 · lt) with the (1, 1, 3)-scaled error
        // ‖(0, 0.25, 3 · 0.083)‖.
        let held = MwState {
            obj: [0.0, 0.5, 0.03],
            hand: [0.0, 0.5, 0.05],
            grip: 1.0,
            obj_quat: upright,
            ..MwState::default()
        };
        let r = box_close(&held, &e);
        let err = (0.25f64.powi(2) + 0.249f64.powi(2)).sqrt();
        let want = 2.0 + 8.0 * (0.2 + 0.8 * lt((err - 0.05) / 0.25));
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        // Tilted by 0.1 in the quaternion: upright 0.5 halves the reward.
        let tilted = MwState {
            obj_quat: [0.707, 0.0, 0.1, 0.707],
            ..held
        };
        let r2 = box_close(&tilted, &e);
        assert!((r2.reward - 0.5 * want).abs() < 1e-9, "{r2:?}");
    }

    #[test]
    fn peg_unplug_side_pays_the_pull_bonus_once_the_plug_moved() {
        let e = MwEpisode {
            target: [-0.05, 0.7, 0.131],
            obj_init: [-0.16, 0.7, 0.131],
            ..episode()
        };
        // Pulled 0.045 along +x, 0.065 from the goal, TCP on it, gripper open 0.6:
        // 1 + 2 · caging + 5 · in_place (margin 0.11), and a success (≤ 0.07).
        let pulled = MwState {
            obj: [-0.115, 0.7, 0.131],
            tcp: [-0.115, 0.7, 0.131],
            gripper_opening: 0.6,
            ..MwState::default()
        };
        let r = peg_unplug_side(&pulled, &e);
        let in_place = lt(0.015 / 0.11);
        assert!((r.in_place - in_place).abs() < 1e-9, "{r:?}");
        let want = 1.0 + 2.0 * r.grasp_reward + 5.0 * in_place;
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success);
        // Gripper at 0.4 (not beyond 0.5): only 2 · caging.
        let pinched = MwState {
            gripper_opening: 0.4,
            ..pulled
        };
        let r = peg_unplug_side(&pinched, &e);
        assert!((r.reward - 2.0 * r.grasp_reward).abs() < TOL, "{r:?}");
        let out = MwState {
            obj: [-0.06, 0.7, 0.131],
            ..pulled
        };
        let r = peg_unplug_side(&out, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn shelf_place_damps_in_place_under_the_board() {
        let e = MwEpisode {
            target: [0.0, 0.85, 0.3],
            obj_init: [0.0, 0.55, 0.02],
            ..episode()
        };
        let margin = 0.1684f64.sqrt();
        let d = 0.0424f64.sqrt();
        let in_place = lt((d - 0.05) / margin);
        // Lifted, in front of the shelf under its board (y 0.05 into the 0.15 before the
        // goal, z 0.12): in place − H(1/3, 1/2) = in place − 0.25 in the bonus; the product
        // term keeps the undamped value.
        let held = MwState {
            obj: [0.0, 0.75, 0.12],
            tcp: [0.0, 0.75, 0.12],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = shelf_place(&held, &e);
        let want = hamacher_product(r.grasp_reward, in_place) + 1.0 + 5.0 * (in_place - 0.25);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        // Behind the goal's y under the board: in place 0.
        let behind = MwState {
            obj: [0.0, 0.9, 0.12],
            tcp: [0.0, 0.9, 0.12],
            ..held
        };
        let r = shelf_place(&behind, &e);
        assert_eq!(r.in_place, 0.0, "{r:?}");
        let on_board = MwState {
            obj: [0.0, 0.85, 0.27],
            ..held
        };
        let r = shelf_place(&on_board, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn hammer_pays_the_head_at_the_goal_and_needs_the_nail_in() {
        let e = MwEpisode {
            target: [0.24, 0.74, 0.11],
            obj_init: [0.0, 0.45, 0.0],
            ..episode()
        };
        // Head (hammer + (0.16, 0.06, 0)) on the goal, level: in place 0.1 + 0.9; the hand
        // within 0.07 of the hammer in x, so the caged point takes the hand's x (the TCP
        // is on it).
        let s = MwState {
            obj: [0.08, 0.68, 0.11],
            obj_quat: [1.0, 0.0, 0.0, 0.0],
            hand: [0.1, 0.68, 0.16],
            tcp: [0.1, 0.68, 0.11],
            obj_joint: 0.08,
            ..MwState::default()
        };
        let r = hammer(&s, &e);
        assert!(
            (r.in_place - 1.0).abs() < TOL && r.tcp_to_obj < TOL,
            "{r:?}"
        );
        let want = 2.0 * r.grasp_reward + 6.0;
        assert!((r.reward - want).abs() < TOL && !r.success, "{r:?}");
        // The hand 0.12 off in x: the caged point stays at the hammer's x.
        let far = MwState {
            hand: [0.2, 0.68, 0.16],
            ..s
        };
        assert!((hammer(&far, &e).tcp_to_obj - 0.02).abs() < TOL);
        // Nail in beyond 0.09 with a reward above 5: 10.
        let nailed = MwState {
            obj_joint: 0.095,
            ..s
        };
        let r = hammer(&nailed, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // Tilted (‖q − (1, 0, 0, 0)‖ = 0.1 √2): the sum scaled by 1 − 0.1 √2 / 0.4, below
        // 5, so no 10 although the nail is in.
        let tilted = MwState {
            obj_quat: [0.9, 0.0, 0.1, 0.0],
            hand: [0.3, 0.68, 0.3],
            ..nailed
        };
        let r = hammer(&tilted, &e);
        let level = 1.0 - 0.02f64.sqrt() / 0.4;
        let want = (2.0 * r.grasp_reward + 6.0) * level;
        assert!(
            r.success && (r.reward - want).abs() < 1e-9 && want < 5.0,
            "{r:?}"
        );
    }

    #[test]
    fn lever_pull_wants_the_lever_up_and_pays_its_handle_at_the_goal() {
        use std::f64::consts::{FRAC_PI_2, PI};
        let e = MwEpisode {
            target: [0.12, 0.75, 0.45],
            aux_init: [0.12, 0.55, 0.25],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let shoulder_under = |obj: [f64; 3]| add3(obj, [0.0, -0.055, -0.07]);
        // Up (−θ = π/2), the handle at the goal, the shoulder on it: 10 · H(1, 1).
        let up = MwState {
            obj: e.target,
            hand: shoulder_under(e.target),
            obj_joint: -FRAC_PI_2,
            ..MwState::default()
        };
        let r = lever_pull(&up, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // Pressed down by π/2 (the way the hinge turns): no success, in place at the
        // handle's 0.4 from the goal, margin ‖(0, 0.2, 0.2)‖.
        let down_obj = [0.12, 0.75, 0.05];
        let down = MwState {
            obj: down_obj,
            hand: shoulder_under(down_obj),
            obj_joint: FRAC_PI_2,
            ..MwState::default()
        };
        let r = lever_pull(&down, &e);
        let in_place = lt((0.4 - 0.04) / 0.08f64.sqrt());
        assert!((r.reward - 10.0 * in_place).abs() < 1e-9, "{r:?}");
        assert!(!r.success && (r.obj_to_target - PI).abs() < TOL, "{r:?}");
        // Within π/24 of vertical counts.
        let nearly = MwState {
            obj_joint: -1.45,
            ..up
        };
        assert!(lever_pull(&nearly, &e).success);
        let short = MwState {
            obj_joint: -1.43,
            ..up
        };
        assert!(!lever_pull(&short, &e).success);
    }

    #[test]
    fn disassemble_succeeds_once_the_handle_is_above_the_goal() {
        let e = MwEpisode {
            target: [0.05, 0.7, 0.175],
            obj_init: [0.05, 0.7, 0.025],
            ..episode()
        };
        let upright = [0.707, 0.0, 0.0, 0.707];
        // The centre at goal + (0, 0, 0.1): in place 0.1 + 0.9; the handle's end just
        // below the goal's height: no success.
        let s = MwState {
            obj: [0.18, 0.7, 0.17],
            aux: [0.05, 0.7, 0.275],
            obj_quat: upright,
            hand: [0.5, 0.7, 0.3],
            ..MwState::default()
        };
        let r = disassemble(&s, &e);
        assert!((r.in_place - 1.0).abs() < TOL, "{r:?}");
        assert!((r.reward - (2.0 * r.grasp_reward + 6.0)).abs() < TOL && !r.success);
        // Not turned as the model places it (identity): upright 0.
        let turned = MwState {
            obj_quat: [1.0, 0.0, 0.0, 0.0],
            ..s
        };
        assert_eq!(disassemble(&turned, &e).reward, 0.0);
        // On the table under the goal: 0.9 · long tail of (0.265 − 0.02)/0.2 only.
        let down = MwState {
            aux: [0.05, 0.7, 0.01],
            ..s
        };
        let r = disassemble(&down, &e);
        assert!((r.in_place - 0.9 * lt(0.245 / 0.2)).abs() < 1e-9, "{r:?}");
        let off = MwState {
            obj: [0.18, 0.7, 0.18],
            ..s
        };
        let r = disassemble(&off, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn assembly_funnels_the_nut_onto_the_peg() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.1],
            obj_init: [0.0, 0.6, 0.02],
            ..episode()
        };
        let upright = [0.707, 0.0, 0.0, 0.707];
        // Centre 0.01 off the peg's axis, below its top: success.
        let on = MwState {
            aux: [0.01, 0.8, 0.09],
            obj: [0.14, 0.8, 0.09],
            obj_quat: upright,
            hand: [0.5, 0.8, 0.3],
            ..MwState::default()
        };
        let r = assembly(&on, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // 0.05 off the axis at 0.15: the funnel wants 0.02 ln(0.04) + 0.2.
        let side = MwState {
            aux: [0.05, 0.8, 0.15],
            ..on
        };
        let r = assembly(&side, &e);
        let height = 0.02 * 0.04f64.ln() + 0.2;
        let scaled = (0.05f64.powi(2) + (3.0 * (height - 0.15)).powi(2)).sqrt();
        let in_place = 0.1 + 0.9 * lt((scaled - 0.02) / 0.4);
        assert!((r.in_place - in_place).abs() < 1e-9, "{r:?}");
        let want = 2.0 * r.grasp_reward + 6.0 * in_place;
        assert!((r.reward - want).abs() < 1e-9 && !r.success, "{r:?}");
        // Over the axis but above the top: no success, the funnel's floor 0.
        let above = MwState {
            aux: [0.005, 0.8, 0.12],
            ..on
        };
        let r = assembly(&above, &e);
        let scaled = (0.005f64.powi(2) + 0.36f64.powi(2)).sqrt();
        assert!(!r.success, "{r:?}");
        assert!((r.in_place - 0.1 - 0.9 * lt((scaled - 0.02) / 0.4)).abs() < 1e-9);
    }
}
