//! Pushing a block or ball along the table: push-back, sweep, sweep-into, soccer:
//! `metaworld_push_back`, `metaworld_sweep`, `metaworld_sweep_into`,
//! `metaworld_soccer`.
//!
//! The family's spec data, model binding and reset, reward and success; [`SweepSoccer`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::PushBack`], [`MetaWorldTask::Sweep`],
/// [`MetaWorldTask::SweepInto`], [`MetaWorldTask::Soccer`].
#[derive(Clone, Copy, Debug)]
pub struct SweepSoccer;

impl Family for SweepSoccer {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::PushBack,
            MetaWorldTask::Sweep,
            MetaWorldTask::SweepInto,
            MetaWorldTask::Soccer,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("soccer_ball"),
                ..base
            },
            other => unreachable!("{other:?} is not a sweep-soccer task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let goal = match task {
            MetaWorldTask::Soccer => Some(sim.body_id("goal_whole")?),
            _ => None,
        };
        Ok(Box::new(SweepSoccerModel { task, goal }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::PushBack => push_back(s, e),
            MetaWorldTask::Sweep => sweep(s, e, SWEEP_CAGING),
            MetaWorldTask::SweepInto => sweep(s, e, SWEEP_INTO_CAGING),
            MetaWorldTask::Soccer => soccer(s, e),
            other => unreachable!("{other:?} is not a sweep-soccer task"),
        }
    }
}

/// A sweep, push-back or soccer task bound to its model: the block (or ball) is the free
/// object; soccer's goal is the fixture (at the context's goal).
#[derive(Debug)]
struct SweepSoccerModel {
    task: MetaWorldTask,
    goal: Option<usize>,
}

impl TaskModel for SweepSoccerModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        self.goal.map(|g| (g, c3(context, 3)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        let (x, y) = (context[0], context[1]);
        match self.task {
            MetaWorldTask::PushBack => {
                // As push: the block keeps the height it has settled at, the goal too.
                let z = base.obj_pos(sim)[2];
                e.obj_init = [x, y, z];
                e.target = [context[3], context[4], z];
            }
            MetaWorldTask::Sweep => {
                e.obj_init = [x, y, SWEEP_START_Z];
                e.target = [SWEEP_GOAL[0], y, SWEEP_GOAL[2]];
            }
            MetaWorldTask::SweepInto => {
                // The goal is the hole's fixed point; the random goal only enters the
                // resampling. The block keeps its settled height.
                e.obj_init = [x, y, base.obj_pos(sim)[2]];
                e.target = SWEEP_INTO_GOAL;
            }
            _ => {
                e.obj_init = [x, y, SOCCER_START_Z];
                e.target = c3(context, 3);
            }
        }
        base.place_free_object(sim, e.obj_init);
        Ok(())
    }
}

/// Sweep's block start height (m; the reference's initial z).
pub const SWEEP_START_Z: f64 = 0.02;

/// Sweep's goal at the table's edge; its y is the block's start y (m).
pub const SWEEP_GOAL: [f64; 3] = [0.5, 0.65, 0.01];

/// Sweep-into's goal: the hole (m).
pub const SWEEP_INTO_GOAL: [f64; 3] = [0.0, 0.84, 0.02];

/// Soccer's ball start height (m).
pub const SOCCER_START_Z: f64 = 0.03;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{episode, lt};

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
}
