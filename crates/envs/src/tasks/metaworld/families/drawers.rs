//! The drawer: pulling it open and pushing it shut: `metaworld_drawer_open`,
//! `metaworld_drawer_close`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Drawers`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::DrawerOpen`], [`MetaWorldTask::DrawerClose`].
#[derive(Clone, Copy, Debug)]
pub struct Drawers;

impl Family for Drawers {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::DrawerOpen, MetaWorldTask::DrawerClose]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            DrawerClose => TaskSpec {
                name: "metaworld_drawer_close",
                model_file: model_files::METAWORLD_DRAWER,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.9, 0.0],
                rand_high: &[0.1, 0.9, 0.0],
                obj_pos: PosSource::Body("drawer_link", [0.0, -0.16, 0.05]),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::Named("goal_slidey"),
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
                obj_joint: JointRef::Named("goal_slidey"),
                ..base
            },
            other => unreachable!("{other:?} is not a drawers task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(DrawerModel {
            task,
            drawer: sim.body_id("drawer")?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::DrawerClose => drawer_close(s, e),
            MetaWorldTask::DrawerOpen => drawer_open(s, e),
            other => unreachable!("{other:?} is not a drawers task"),
        }
    }
}

/// A drawer task bound to its model: the drawer's box is the fixture, its slide the
/// object's joint.
#[derive(Debug)]
struct DrawerModel {
    task: MetaWorldTask,
    drawer: usize,
}

impl TaskModel for DrawerModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.drawer, c3(context, 0)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        let pos = c3(context, 0);
        if self.task == MetaWorldTask::DrawerClose {
            e.target = add3(pos, [0.0, -0.16, 0.09]);
            // Open by 0.15 m (the reference leaves the velocity as it is).
            base.set_object_joint(sim, -0.15, false);
        } else {
            e.obj_init = pos;
            e.target = add3(pos, [0.0, -0.16 - DRAWER_OPEN_DIST, 0.09]);
        }
        Ok(())
    }

    fn placed(&self, sim: &Sim, base: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        if self.task == MetaWorldTask::DrawerClose {
            e.obj_init = base.obj_pos(sim);
        }
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
}

/// Drawer-close's in-place radius (m); success at this + 0.015.
pub const DRAWER_RADIUS: f64 = 0.04;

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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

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
}
