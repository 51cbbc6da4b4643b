//! The data of the Meta-World tasks: the task list ([`MetaWorldTask`]), the types a task
//! description and a reward read ([`TaskSpec`], [`MwState`], [`MwEpisode`], [`MwEval`]),
//! and the shared defaults of the descriptions. Data only: this file imports none of the
//! files that use it.

use serde::{Deserialize, Serialize};

/// Declares the task list: the enum [`MetaWorldTask`] and [`MetaWorldTask::ALL`], from
/// one entry per task (its documentation and its name), in registry order.
macro_rules! task_list {
    ($($(#[$attr:meta])* $task:ident,)+) => {
        /// The Meta-World tasks implemented here.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
        #[serde(rename_all = "snake_case")]
        pub enum MetaWorldTask {
            $($(#[$attr])* $task,)+
        }

        impl MetaWorldTask {
            /// Every task, in registry order.
            pub const ALL: [MetaWorldTask; [$(MetaWorldTask::$task),+].len()] =
                [$(MetaWorldTask::$task),+];
        }
    };
}

// The task list: adding a task is one entry here and its family's file (which lists the
// task in `Family::tasks` and gives its spec, model, reset and reward).
task_list! {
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
    /// The object's joint (free joint, hinge or slide): what the reset places and the
    /// object-joint read reports.
    pub obj_joint: JointRef,
    /// The second object's position in the observation (11..14), if the task has one.
    pub obj2_pos: Option<PosSource>,
    /// The second object's orientation in the observation (14..18), if reported.
    pub obj2_quat: Option<QuatSource>,
}

/// How a task names a joint of its model.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointRef {
    /// The joint of this name.
    Named(&'static str),
    /// The first joint of this body.
    OfBody(&'static str),
}

/// The reference's hand bounds of every task here (also the mocap bounds).
pub(crate) const HAND_LOW: [f64; 3] = [-0.5, 0.4, 0.05];
/// Upper hand bound.
pub(crate) const HAND_HIGH: [f64; 3] = [0.5, 1.0, 0.5];
/// The lower hand (and mocap) bound of the faucets and hand-insert: 0.15 m below the
/// table.
pub(crate) const FAUCET_HAND_LOW: [f64; 3] = [-0.5, 0.4, -0.15];
/// The hand start of most tasks.
pub(crate) const HAND_MID: [f64; 3] = [0.0, 0.6, 0.2];
/// The reference stores some hand starts as float32; the mocap receives those values.
pub(crate) const HAND_MID_F32: [f64; 3] = [0.0, 0.6_f32 as f64, 0.2_f32 as f64];
/// The hand start of the button and window tasks (float32 in the reference).
pub(crate) const HAND_NEAR_F32: [f64; 3] = [0.0, 0.4_f32 as f64, 0.2_f32 as f64];

/// Puck and goal of reach and pick-place.
pub(crate) const PUCK_GOAL_AIR_LOW: [f64; 6] = [-0.1, 0.6, 0.02, -0.1, 0.8, 0.05];
pub(crate) const PUCK_GOAL_AIR_HIGH: [f64; 6] = [0.1, 0.7, 0.02, 0.1, 0.9, 0.3];
/// Puck and goal of reach-wall and pick-place-wall.
pub(crate) const WALL_PUCK_GOAL_AIR_LOW: [f64; 6] = [-0.05, 0.6, 0.015, -0.05, 0.85, 0.05];
pub(crate) const WALL_PUCK_GOAL_AIR_HIGH: [f64; 6] = [0.05, 0.65, 0.015, 0.05, 0.9, 0.3];

/// Length of [`MwState::extra`], the slots a family defines the meaning of.
pub const EXTRA_DIM: usize = 15;

/// What the rewards read at one step (post-step positions, m): the readings every task
/// shares, and the slots its family fills with its own.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MwState {
    /// Hand position as observed (clipped to the hand bounds).
    pub hand: [f64; 3],
    /// Gripper opening as observed, in [0, 1].
    pub gripper_opening: f64,
    /// Object position as observed (observation 4..7).
    pub obj: [f64; 3],
    /// The object's quaternion as observed (observation 7..11, in the order its
    /// [`QuatSource`] gives).
    pub obj_quat: [f64; 4],
    /// The second object's position as observed (observation 11..14), zeros for tasks
    /// without one.
    pub obj2: [f64; 3],
    /// Tool centre point: midpoint of the two end-effector sites.
    pub tcp: [f64; 3],
    /// Position of the left pad body.
    pub left_pad: [f64; 3],
    /// Position of the right pad body.
    pub right_pad: [f64; 3],
    /// The gripper command `a₃`, clipped to [−1, 1].
    pub grip: f64,
    /// The family's own readings: each family file documents its slots and gives a typed
    /// view that writes and reads them; zeros for families that read nothing more.
    pub extra: [f64; EXTRA_DIM],
}

/// Slots `at..at + 3` of a family's readings.
pub fn slot3(extra: &[f64; EXTRA_DIM], at: usize) -> [f64; 3] {
    [extra[at], extra[at + 1], extra[at + 2]]
}

/// Writes `v` into slots `at..at + 3` of a family's readings.
pub fn put3(extra: &mut [f64; EXTRA_DIM], at: usize, v: [f64; 3]) {
    extra[at..at + 3].copy_from_slice(&v);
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

/// The shared defaults of a task description: the hand start and bounds of most tasks,
/// reach's and pick-place's reset box, the puck as the observed object.
pub(crate) fn base_spec() -> TaskSpec {
    let puck = (
        PosSource::Body("obj", [0.0; 3]),
        QuatSource::GeomMat("objGeom"),
    );
    TaskSpec {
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
        obj_joint: JointRef::Named("objjoint"),
        obj2_pos: None,
        obj2_quat: None,
    }
}

impl MwEval {
    /// A step's reward and success, its parts 0 until [`Self::parts`] sets them.
    pub(crate) fn scored(reward: f64, success: bool) -> Self {
        Self {
            reward,
            success,
            ..Self::default()
        }
    }

    /// The same evaluation with its parts: the object–goal and TCP–object distances (m),
    /// the grasp (or reach) term and the in-place term.
    pub(crate) fn parts(
        self,
        obj_to_target: f64,
        tcp_to_obj: f64,
        grasp_reward: f64,
        in_place: f64,
    ) -> Self {
        Self {
            obj_to_target,
            tcp_to_obj,
            grasp_reward,
            in_place,
            ..self
        }
    }
}
