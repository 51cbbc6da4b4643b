//! Carrying an object into a container: a ball above the hoop, a cube into the other
//! bin, a block onto the shelf, the lid onto the box: `metaworld_basketball`,
//! `metaworld_bin_picking`, `metaworld_shelf_place`, `metaworld_box_close`.
//!
//! The family's spec data, model binding and reset, reward and success; [`BinsShelf`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::Basketball`], [`MetaWorldTask::BinPicking`],
/// [`MetaWorldTask::ShelfPlace`], [`MetaWorldTask::BoxClose`].
#[derive(Clone, Copy, Debug)]
pub struct BinsShelf;

impl Family for BinsShelf {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::Basketball,
            MetaWorldTask::BinPicking,
            MetaWorldTask::ShelfPlace,
            MetaWorldTask::BoxClose,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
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
                obj_joint: JointRef::OfBody("bsktball"),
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
                obj_joint: JointRef::OfBody("obj"),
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
                obj_joint: JointRef::OfBody("boxbodytop"),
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
            other => unreachable!("{other:?} is not a bins-shelf task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        use MetaWorldTask::*;
        let (fixture, goal) = match task {
            Basketball => (
                Some(sim.body_id("basket_goal")?),
                BinGoal::Site(sim.site_id("goal")?),
            ),
            BinPicking => (None, BinGoal::Body(sim.body_id("bin_goal")?)),
            ShelfPlace => (Some(sim.body_id("shelf")?), BinGoal::Context),
            _ => (Some(sim.body_id("boxbody")?), BinGoal::Context),
        };
        Ok(Box::new(BinsShelfModel {
            task,
            fixture,
            goal,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::Basketball => basketball(s, e),
            MetaWorldTask::BinPicking => bin_picking(s, e),
            MetaWorldTask::BoxClose => box_close(s, e),
            MetaWorldTask::ShelfPlace => shelf_place(s, e),
            other => unreachable!("{other:?} is not a bins-shelf task"),
        }
    }
}

/// Where a bins-and-shelf task's goal comes from.
#[derive(Clone, Copy, Debug)]
enum BinGoal {
    /// The context's goal part.
    Context,
    /// A site after placement (the hoop's).
    Site(usize),
    /// A body after placement (the goal bin's).
    Body(usize),
}

/// A bins-and-shelf task bound to its model: the ball, cube, block or lid is the free
/// object; the hoop, shelf or box the fixture (bin-picking has none).
#[derive(Debug)]
struct BinsShelfModel {
    task: MetaWorldTask,
    fixture: Option<usize>,
    goal: BinGoal,
}

impl TaskModel for BinsShelfModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        let pos = match self.task {
            // The shelf's board holds the goal 0.3 m above the shelf's origin.
            MetaWorldTask::ShelfPlace => add3(c3(context, 3), [0.0, 0.0, -0.3]),
            // The box under the goal, at its model height 0.
            MetaWorldTask::BoxClose => [context[3], context[4], 0.0],
            _ => c3(context, 3),
        };
        self.fixture.map(|body| (body, pos))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        let (x, y) = (context[0], context[1]);
        e.obj_init = match self.task {
            MetaWorldTask::Basketball => [x, y, BASKETBALL_START_Z],
            // The cube and the block at the height they settled at during the hand reset.
            MetaWorldTask::BinPicking | MetaWorldTask::ShelfPlace => [x, y, base.obj_pos(sim)[2]],
            // The lid at the context's xy on the table (orientation as in the model).
            _ => c3(context, 0),
        };
        if let BinGoal::Context = self.goal {
            // The shelf's board (shelf + (0, 0, 0.3)) or the box's top.
            e.target = c3(context, 3);
        }
        base.place_free_object(sim, e.obj_init);
        Ok(())
    }

    fn placed(&self, sim: &Sim, _: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        match self.goal {
            BinGoal::Context => {}
            // The hoop's goal site, after the basket is in place.
            BinGoal::Site(s) => e.target = sim.site_pos(s),
            BinGoal::Body(b) => e.target = sim.body_pos(b),
        }
    }
}

/// Basketball's ball start height (m; float32 in the reference).
pub const BASKETBALL_START_Z: f64 = 0.03_f32 as f64;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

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
}
