//! Picking a puck or block up and carrying it: to a point in the air, over a wall, into
//! or out of a hole: `metaworld_pick_place`, `metaworld_pick_place_wall`,
//! `metaworld_hand_insert`, `metaworld_pick_out_of_hole`.
//!
//! The family's spec data, model binding and reset, reward and success; [`PickAndPlace`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::PickPlace`], [`MetaWorldTask::PickPlaceWall`],
/// [`MetaWorldTask::HandInsert`], [`MetaWorldTask::PickOutOfHole`].
#[derive(Clone, Copy, Debug)]
pub struct PickAndPlace;

impl Family for PickAndPlace {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::PickPlace,
            MetaWorldTask::PickPlaceWall,
            MetaWorldTask::HandInsert,
            MetaWorldTask::PickOutOfHole,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            PickPlace => TaskSpec {
                name: "metaworld_pick_place",
                model_file: model_files::METAWORLD_PICK_PLACE,
                goal_low: [-0.1, 0.8, 0.05],
                goal_high: [0.1, 0.9, 0.3],
                min_xy_separation: 0.15,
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
            other => unreachable!("{other:?} is not a pick-place task"),
        }
    }

    fn bind(&self, _: MetaWorldTask, _: &Sim, _: &BaseIds) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(PickPlaceModel))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::PickPlace => pick_place(s, e),
            MetaWorldTask::PickPlaceWall => pick_place_wall(s, e),
            MetaWorldTask::HandInsert => hand_insert(s, e),
            MetaWorldTask::PickOutOfHole => pick_out_of_hole(s, e),
            other => unreachable!("{other:?} is not a pick-place task"),
        }
    }
}

/// A pick-and-place task bound to its model: the object at the context's start, the goal
/// at its goal part, no fixture.
#[derive(Debug)]
struct PickPlaceModel;

impl TaskModel for PickPlaceModel {
    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        e.target = c3(context, 3);
        base.place_free_object(sim, e.obj_init);
        Ok(())
    }
}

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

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
}
