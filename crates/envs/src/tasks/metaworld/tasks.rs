//! The routing of the task list ([`MetaWorldTask`], declared with the other task types in
//! [`super::types`] and re-exported here). Each task's data, model binding, reset, reward
//! and success live in its family's file under [`super::families`];
//! [`MetaWorldTask::family`] finds it in [`FAMILIES`] by the family's own task list, and
//! [`MetaWorldTask::spec`] and [`evaluate`] ask it. The families' reward functions and
//! constants are re-exported here.

use super::families::*;
pub use super::family::{Family, TaskModel};
pub use super::types::*;

/// Every family (a new family adds its line here; a new task only its entry in the task
/// list and its family's file).
pub const FAMILIES: [&dyn Family; 16] = [
    &reach_push::ReachPush,
    &pick_place::PickAndPlace,
    &doors::Doors,
    &drawers::Drawers,
    &buttons::Buttons,
    &windows::Windows,
    &pegs::Pegs,
    &plates::Plates,
    &handles::Handles,
    &faucets_dials::FaucetsDials,
    &coffee::Coffee,
    &sticks::Sticks,
    &sweep_soccer::SweepSoccer,
    &bins_shelf::BinsShelf,
    &hammer_lever::HammerLever,
    &assembly::NutAndPeg,
];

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

    /// The task's constant description.
    pub fn spec(self) -> TaskSpec {
        self.family().spec(self)
    }

    /// The family that owns this task: the one whose [`Family::tasks`] lists it.
    pub fn family(self) -> &'static dyn Family {
        FAMILIES
            .iter()
            .copied()
            .find(|f| f.tasks().contains(&self))
            .unwrap_or_else(|| unreachable!("{self:?} is in no family's task list"))
    }

    /// The task of a step-based registry name (`metaworld_reach`, ...).
    pub fn from_name(name: &str) -> Option<Self> {
        let base = name.strip_suffix("_bb").unwrap_or(name);
        Self::ALL.into_iter().find(|t| t.spec().name == base)
    }
}

/// The reward and success of `task` at state `s` of episode `e` (its family's).
pub fn evaluate(task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
    task.family().evaluate(task, s, e)
}

pub use super::families::assembly::{
    NUT_UPRIGHT_QUAT, WRENCH_HANDLE_LENGTH, assembly, disassemble,
};
pub use super::families::bins_shelf::{
    BASKETBALL_RADIUS, BASKETBALL_START_Z, BASKETBALL_TARGET_Z, BOX_CLOSE_SUCCESS,
    LID_UPRIGHT_QUAT, basketball, bin_picking, box_close, shelf_place,
};
pub use super::families::buttons::{
    BUTTON_SUCCESS, button_press, button_press_topdown, button_press_wall,
};
pub use super::families::coffee::{COFFEE_BUTTON_TRAVEL, coffee_push_pull};
pub use super::families::doors::{
    DOOR_SUCCESS_X, LOCK_LENGTH, LOCK_SCALE, LOCK_SUCCESS, UNLOCK_SHOULDER_OFFSET, door_close,
    door_lock, door_open, door_unlock,
};
pub use super::families::drawers::{DRAWER_OPEN_DIST, DRAWER_RADIUS, drawer_close, drawer_open};
pub use super::families::faucets_dials::{
    DIAL_PUSH_OFFSET, DIAL_RADIUS, DIAL_RADIUS_SUCCESS, FAUCET_HANDLE_LENGTH, FAUCET_RADIUS,
    dial_turn, faucet,
};
pub use super::families::hammer_lever::{
    HAMMER_HANDLE_LENGTH, HAMMER_HEAD_OFFSET, LEVER_RADIUS, LEVER_SHOULDER_OFFSET, LEVER_SUCCESS,
    NAIL_SUCCESS, hammer, lever_pull,
};
pub use super::families::handles::{
    HANDLE_PULL_SIDE_SUCCESS, handle_press, handle_pull, handle_pull_side,
};
pub use super::families::pegs::{UNPLUG_DIST, peg_insert_side, peg_unplug_side};
pub use super::families::pick_place::{hand_insert, pick_out_of_hole, pick_place, pick_place_wall};
pub use super::families::plates::{plate_slide, plate_slide_other};
pub use super::families::reach_push::{push, push_wall, reach};
pub use super::families::sticks::{
    STICK_PUSH_OFFSET, STICK_RADIUS, STICK_START_Z, stick_is_inserted, stick_pull, stick_push,
};
pub use super::families::sweep_soccer::{
    PUSH_BACK_CAGING, PUSH_BACK_SUCCESS, SOCCER_CAGING, SOCCER_START_Z, SWEEP_CAGING, SWEEP_GOAL,
    SWEEP_INTO_CAGING, SWEEP_INTO_GOAL, SWEEP_START_Z, SweepParams, push_back, soccer, sweep,
};
pub use super::families::windows::{window_close, window_open};
pub use super::shaping::{HANDLE_RADIUS, PLACE_SUCCESS_RADIUS, TARGET_RADIUS};

#[cfg(test)]
mod tests {
    use super::*;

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
    fn every_task_is_in_exactly_one_family_list() {
        for task in MetaWorldTask::ALL {
            let owners = FAMILIES.iter().filter(|f| f.tasks().contains(&task));
            assert_eq!(owners.count(), 1, "{task:?}");
            assert!(task.family().tasks().contains(&task), "{task:?}");
            assert_eq!(task.family().spec(task), task.spec(), "{task:?}");
        }
        // No family lists a task twice.
        let listed: usize = FAMILIES.iter().map(|f| f.tasks().len()).sum();
        assert_eq!(listed, MetaWorldTask::ALL.len());
    }
}
