//! The lever handle on its vertical slide: pressing it down and pulling it up, from the
//! front and the side: `metaworld_handle_press`, `metaworld_handle_press_side`,
//! `metaworld_handle_pull`, `metaworld_handle_pull_side`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Handles`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::HandlePress`], [`MetaWorldTask::HandlePressSide`],
/// [`MetaWorldTask::HandlePull`], [`MetaWorldTask::HandlePullSide`].
#[derive(Clone, Copy, Debug)]
pub struct Handles;

impl Family for Handles {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::HandlePress,
            MetaWorldTask::HandlePressSide,
            MetaWorldTask::HandlePull,
            MetaWorldTask::HandlePullSide,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            HandlePress => TaskSpec {
                name: "metaworld_handle_press",
                model_file: model_files::METAWORLD_HANDLE_PRESS,
                rand_low: &[-0.1, 0.8, -0.001],
                rand_high: &[0.1, 0.9, 0.001],
                goal_low: [-0.1, 0.55, 0.04],
                goal_high: [0.1, 0.7, 0.08],
                obj_pos: PosSource::Site("handleStart"),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::OfBody("handle_link"),
                ..base
            },
            HandlePressSide => TaskSpec {
                name: "metaworld_handle_press_side",
                model_file: model_files::METAWORLD_HANDLE_PRESS_SIDE,
                rand_low: &[-0.35, 0.65, -0.001],
                rand_high: &[-0.25, 0.75, 0.001],
                obj_pos: PosSource::Site("handleStart"),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::OfBody("handle_link"),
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
                obj_joint: JointRef::OfBody("handle_link"),
                ..base
            },
            HandlePullSide => TaskSpec {
                name: "metaworld_handle_pull_side",
                model_file: model_files::METAWORLD_HANDLE_PRESS_SIDE,
                rand_low: &[-0.35, 0.65, 0.0],
                rand_high: &[-0.25, 0.75, 0.0],
                obj_pos: PosSource::Site("handleCenter"),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::OfBody("handle_link"),
                ..base
            },
            other => unreachable!("{other:?} is not a handles task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let goal = match task {
            MetaWorldTask::HandlePress | MetaWorldTask::HandlePressSide => "goalPress",
            _ => "goalPull",
        };
        Ok(Box::new(HandleModel {
            task,
            handle_box: sim.body_id("box")?,
            goal: sim.site_id(goal)?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::HandlePress | MetaWorldTask::HandlePressSide => handle_press(s, e),
            MetaWorldTask::HandlePull => handle_pull(s, e),
            MetaWorldTask::HandlePullSide => handle_pull_side(s, e),
            other => unreachable!("{other:?} is not a handles task"),
        }
    }
}

/// A handle task bound to its model: the handle's box is the fixture, the handle's
/// vertical slide the object's joint, the goal a site (`goalPress` or `goalPull`).
#[derive(Debug)]
struct HandleModel {
    task: MetaWorldTask,
    handle_box: usize,
    goal: usize,
}

impl TaskModel for HandleModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.handle_box, c3(context, 0)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        match self.task {
            MetaWorldTask::HandlePress | MetaWorldTask::HandlePressSide => {
                base.set_object_joint(sim, -0.001, true)
            }
            // Pressed down by 0.1 m (the handle's vertical slide at its lower limit).
            _ => base.set_object_joint(sim, -0.1, true),
        }
        Ok(())
    }

    fn placed(&self, sim: &Sim, base: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        e.target = sim.site_pos(self.goal);
        match self.task {
            MetaWorldTask::HandlePress | MetaWorldTask::HandlePressSide => {
                e.aux_init = base.obj_pos(sim)
            }
            // The reference's initial object here is the handle after placement.
            MetaWorldTask::HandlePullSide => e.obj_init = base.obj_pos(sim),
            _ => {}
        }
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{episode, lt};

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
}
