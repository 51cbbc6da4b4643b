//! Reaching a point and pushing a puck, in the open and round a wall:
//! `metaworld_reach`, `metaworld_reach_wall`, `metaworld_push`, `metaworld_push_wall`.
//!
//! The family's spec data, model binding and reset, reward and success; [`ReachPush`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::Reach`], [`MetaWorldTask::ReachWall`],
/// [`MetaWorldTask::Push`], [`MetaWorldTask::PushWall`].
#[derive(Clone, Copy, Debug)]
pub struct ReachPush;

impl Family for ReachPush {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::Reach,
            MetaWorldTask::ReachWall,
            MetaWorldTask::Push,
            MetaWorldTask::PushWall,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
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
            other => unreachable!("{other:?} is not a reach-push task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        _: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(ReachPushModel { task }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::Reach => reach(s, e),
            MetaWorldTask::Push => push(s, e),
            MetaWorldTask::ReachWall => reach(s, e),
            MetaWorldTask::PushWall => push_wall(s, e),
            other => unreachable!("{other:?} is not a reach-push task"),
        }
    }
}

/// A reach or push task bound to its model: the puck is the free object, no fixture.
#[derive(Debug)]
struct ReachPushModel {
    task: MetaWorldTask,
}

impl TaskModel for ReachPushModel {
    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        if matches!(self.task, MetaWorldTask::Push | MetaWorldTask::PushWall) {
            // The puck keeps the height it has settled at; the goal takes it too.
            let z = base.obj_pos(sim)[2];
            e.obj_init = [context[0], context[1], z];
            e.target = [context[3], context[4], z];
        } else {
            e.obj_init = c3(context, 0);
            e.target = c3(context, 3);
        }
        base.place_free_object(sim, e.obj_init);
        Ok(())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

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
}
