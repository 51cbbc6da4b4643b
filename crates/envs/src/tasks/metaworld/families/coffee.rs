//! The coffee machine: pressing its button, pushing a mug in and pulling it out:
//! `metaworld_coffee_button`, `metaworld_coffee_push`, `metaworld_coffee_pull`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Coffee`] is its [`Family`].

use super::buttons::button_press;
use super::prelude::*;

/// The family of [`MetaWorldTask::CoffeeButton`], [`MetaWorldTask::CoffeePush`],
/// [`MetaWorldTask::CoffeePull`].
#[derive(Clone, Copy, Debug)]
pub struct Coffee;

impl Family for Coffee {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::CoffeeButton,
            MetaWorldTask::CoffeePush,
            MetaWorldTask::CoffeePull,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("obj"),
                ..base
            },
            other => unreachable!("{other:?} is not a coffee task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(CoffeeModel {
            task,
            machine: sim.body_id("coffee_machine")?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            // The button-press reward with the button's full travel 0.03 as the press margin.
            MetaWorldTask::CoffeeButton => button_press(s, e),
            MetaWorldTask::CoffeePush | MetaWorldTask::CoffeePull => coffee_push_pull(s, e),
            other => unreachable!("{other:?} is not a coffee task"),
        }
    }
}

/// A coffee task bound to its model: the machine is the fixture, the mug's free joint
/// the object's (coffee-button's button slide stays at its reset value 0).
#[derive(Debug)]
struct CoffeeModel {
    task: MetaWorldTask,
    machine: usize,
}

impl TaskModel for CoffeeModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        let pos = match self.task {
            // The machine 0.22 m behind the mug's goal (push) or start (pull).
            MetaWorldTask::CoffeePush => add3(c3(context, 3), [0.0, 0.22, 0.0]),
            MetaWorldTask::CoffeePull => add3(c3(context, 0), [0.0, 0.22, 0.0]),
            _ => c3(context, 0),
        };
        Some((self.machine, pos))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        let mug = if self.task == MetaWorldTask::CoffeeButton {
            e.target = add3(c3(context, 0), [0.0, -0.22 + COFFEE_BUTTON_TRAVEL, 0.3]);
            e.button_travel = COFFEE_BUTTON_TRAVEL;
            // The mug in front of the machine.
            add3(c3(context, 0), [0.0, -0.22, 0.0])
        } else {
            e.target = c3(context, 3);
            c3(context, 0)
        };
        // Position only; the reference then zeroes velocity entries 9..15 (arm joints
        // 4–7 and the fingers), as here.
        let (qa, _) = base.object_joint_adr();
        let d = sim.data_mut();
        d.qpos_mut()[qa..qa + 3].copy_from_slice(&mug);
        d.qvel_mut()[9..15].fill(0.0);
        Ok(())
    }
}

/// The coffee button's travel from its start to the goal in y (m): the press margin.
pub const COFFEE_BUTTON_TRAVEL: f64 = 0.03;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{episode, lt};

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
}
