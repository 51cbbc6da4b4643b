//! The hammer driving a nail in, and pulling a lever up: `metaworld_hammer`,
//! `metaworld_lever_pull`.
//!
//! The family's spec data, model binding and reset, reward and success; [`HammerLever`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::Hammer`], [`MetaWorldTask::LeverPull`].
#[derive(Clone, Copy, Debug)]
pub struct HammerLever;

impl Family for HammerLever {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::Hammer, MetaWorldTask::LeverPull]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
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
                obj_joint: JointRef::OfBody("hammerbody"),
                obj2_pos: Some(PosSource::Body("nail_link", [0.0; 3])),
                obj2_quat: Some(QuatSource::BodyQuat("nail_link")),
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
                obj_joint: JointRef::Named("LeverAxis"),
                ..base
            },
            other => unreachable!("{other:?} is not a hammer-lever task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(match task {
            MetaWorldTask::Hammer => HammerLeverModel::Hammer {
                goal: sim.site_id("goal")?,
                nail_qpos: sim.joint_qpos_adr("NailSlideJoint")?,
            },
            _ => HammerLeverModel::Lever {
                lever: sim.body_id("lever")?,
            },
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::Hammer => hammer(s, e),
            MetaWorldTask::LeverPull => lever_pull(s, e),
            other => unreachable!("{other:?} is not a hammer-lever task"),
        }
    }
}

/// The hammer or the lever bound to its model.
#[derive(Debug)]
enum HammerLeverModel {
    /// The hammer is the free object; the box and nail stay where the model has them
    /// (the nail is the observation's second object); the goal is a site.
    Hammer { goal: usize, nail_qpos: usize },
    /// The lever is the fixture, its hinge the object's joint.
    Lever { lever: usize },
}

impl TaskModel for HammerLeverModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        match *self {
            Self::Hammer { .. } => None,
            Self::Lever { lever } => Some((lever, c3(context, 0))),
        }
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        match *self {
            // The hammer at the context (z = 0, as the reference: it settles out of the
            // table).
            Self::Hammer { goal, .. } => {
                e.target = sim.site_pos(goal);
                base.place_free_object(sim, e.obj_init);
            }
            // The hinge at the reset value 0 (level, the handle towards the robot); the
            // goal straight above the hinge.
            Self::Lever { .. } => {
                e.aux_init = add3(c3(context, 0), [0.12, -LEVER_RADIUS, 0.25]);
                e.target = add3(c3(context, 0), [0.12, 0.0, 0.25 + LEVER_RADIUS]);
            }
        }
        Ok(())
    }

    fn read(&self, sim: &Sim, base: &BaseIds) -> [f64; EXTRA_DIM] {
        let joint = match *self {
            Self::Hammer { nail_qpos, .. } => sim.data().qpos()[nail_qpos],
            Self::Lever { .. } => base.object_joint(sim),
        };
        JointReading { joint }.into_extra()
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        match self {
            Self::Hammer { .. } => 0.0,
            Self::Lever { .. } => base.object_joint(sim),
        }
    }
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
    let success = JointReading::of(s).joint > NAIL_SUCCESS;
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
    let lever_error = (-JointReading::of(s).joint - std::f64::consts::FRAC_PI_2).abs();
    let in_place = long_tail(dist3(s.obj, e.target), 0.04, dist3(e.aux_init, e.target));
    let reward = 10.0 * hamacher_product(ready, in_place);
    let success = lever_error <= LEVER_SUCCESS;
    MwEval::scored(reward, success).parts(lever_error, shoulder, ready, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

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
            extra: JointReading { joint: 0.08 }.into_extra(),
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
            extra: JointReading { joint: 0.095 }.into_extra(),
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
            extra: JointReading { joint: -FRAC_PI_2 }.into_extra(),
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
            extra: JointReading { joint: FRAC_PI_2 }.into_extra(),
            ..MwState::default()
        };
        let r = lever_pull(&down, &e);
        let in_place = lt((0.4 - 0.04) / 0.08f64.sqrt());
        assert!((r.reward - 10.0 * in_place).abs() < 1e-9, "{r:?}");
        assert!(!r.success && (r.obj_to_target - PI).abs() < TOL, "{r:?}");
        // Within π/24 of vertical counts.
        let nearly = MwState {
            extra: JointReading { joint: -1.45 }.into_extra(),
            ..up
        };
        assert!(lever_pull(&nearly, &e).success);
        let short = MwState {
            extra: JointReading { joint: -1.43 }.into_extra(),
            ..up
        };
        assert!(!lever_pull(&short, &e).success);
    }
}
