//! The peg tasks: inserting a peg sideways into a hole, pulling a plug out of its
//! socket: `metaworld_peg_insert_side`, `metaworld_peg_unplug_side`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Pegs`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::PegInsertSide`], [`MetaWorldTask::PegUnplugSide`].
#[derive(Clone, Copy, Debug)]
pub struct Pegs;

impl Family for Pegs {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::PegInsertSide, MetaWorldTask::PegUnplugSide]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            PegInsertSide => TaskSpec {
                name: "metaworld_peg_insert_side",
                model_file: model_files::METAWORLD_PEG_INSERT_SIDE,
                rand_low: &[0.0, 0.5, 0.02, -0.35, 0.4, -0.001],
                rand_high: &[0.2, 0.7, 0.02, -0.25, 0.7, 0.001],
                goal_low: [-0.32, 0.4, 0.129],
                goal_high: [-0.22, 0.7, 0.131],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("pegGrasp"),
                obj_quat: QuatSource::SiteMat("pegGrasp"),
                obj_joint: JointRef::OfBody("peg"),
                ..base
            },
            PegUnplugSide => TaskSpec {
                name: "metaworld_peg_unplug_side",
                model_file: model_files::METAWORLD_PEG_UNPLUG_SIDE,
                rand_low: &[-0.25, 0.6, -0.001],
                rand_high: &[-0.15, 0.8, 0.001],
                // The socket's box + (0.194, 0, 0.131).
                goal_low: [-0.056, 0.6, 0.13],
                goal_high: [0.044, 0.8, 0.132],
                obj_pos: PosSource::Site("pegEnd"),
                obj_quat: QuatSource::BodyQuat("plug1"),
                obj_joint: JointRef::OfBody("plug1"),
                ..base
            },
            other => unreachable!("{other:?} is not a pegs task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let sites = match task {
            MetaWorldTask::PegInsertSide => Some(PegSites {
                head: sim.site_id("pegHead")?,
                corners: [
                    sim.site_id("bottom_right_corner_collision_box_1")?,
                    sim.site_id("top_left_corner_collision_box_1")?,
                    sim.site_id("bottom_right_corner_collision_box_2")?,
                    sim.site_id("top_left_corner_collision_box_2")?,
                ],
            }),
            _ => None,
        };
        Ok(Box::new(PegModel {
            task,
            socket_box: sim.body_id("box")?,
            sites,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::PegInsertSide => peg_insert_side(s, e),
            MetaWorldTask::PegUnplugSide => peg_unplug_side(s, e),
            other => unreachable!("{other:?} is not a pegs task"),
        }
    }
}

/// Peg-insert-side's readings in [`MwState::extra`]: slots 0..3 the peg's head site,
/// 3..15 the corners of the two collision boxes round the hole (bottom right 1, top left
/// 1, bottom right 2, top left 2). Peg-unplug-side reads none.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PegReadings {
    /// The peg's head site (m).
    pub head: [f64; 3],
    /// The hole boxes' corners (m).
    pub hole_boxes: [[f64; 3]; 4],
}

impl PegReadings {
    /// The readings in a state.
    pub fn of(s: &MwState) -> Self {
        Self {
            head: slot3(&s.extra, 0),
            hole_boxes: [0, 1, 2, 3].map(|k| slot3(&s.extra, 3 + 3 * k)),
        }
    }

    /// The readings as a state's extra slots.
    pub fn into_extra(self) -> [f64; EXTRA_DIM] {
        let mut x = [0.0; EXTRA_DIM];
        put3(&mut x, 0, self.head);
        for (k, c) in self.hole_boxes.into_iter().enumerate() {
            put3(&mut x, 3 + 3 * k, c);
        }
        x
    }
}

/// Peg-insert-side's sites: the peg's head and the hole boxes' corners.
#[derive(Clone, Copy, Debug)]
struct PegSites {
    head: usize,
    corners: [usize; 4],
}

/// A peg task bound to its model: the box with the hole (or socket) is the fixture.
#[derive(Debug)]
struct PegModel {
    task: MetaWorldTask,
    socket_box: usize,
    sites: Option<PegSites>,
}

impl TaskModel for PegModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        let at = if self.task == MetaWorldTask::PegInsertSide {
            3
        } else {
            0
        };
        Some((self.socket_box, c3(context, at)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        if let Some(sites) = self.sites {
            e.obj_init = c3(context, 0);
            e.aux_init = sim.site_pos(sites.head);
            e.target = add3(c3(context, 3), [0.03, 0.0, 0.13]);
            base.place_free_object(sim, e.obj_init);
        } else {
            // The plug in its socket (box + (0.044, 0, 0.131)), upright, its linear
            // velocity zeroed (as the reference; the angular one is left).
            let plug = add3(c3(context, 0), [0.044, 0.0, 0.131]);
            e.target = add3(plug, [UNPLUG_DIST, 0.0, 0.0]);
            let (qa, va) = base.object_joint_adr();
            let d = sim.data_mut();
            d.qpos_mut()[qa..qa + 3].copy_from_slice(&plug);
            d.qpos_mut()[qa + 3..qa + 7].copy_from_slice(&[1.0, 0.0, 0.0, 0.0]);
            d.qvel_mut()[va..va + 3].fill(0.0);
        }
        Ok(())
    }

    fn placed(&self, sim: &Sim, base: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        if self.sites.is_none() {
            e.obj_init = base.obj_pos(sim);
        }
    }

    fn read(&self, sim: &Sim, _: &BaseIds) -> [f64; EXTRA_DIM] {
        match self.sites {
            Some(sites) => PegReadings {
                head: sim.site_pos(sites.head),
                hole_boxes: sites.corners.map(|c| sim.site_pos(c)),
            }
            .into_extra(),
            None => [0.0; EXTRA_DIM],
        }
    }
}

/// Peg-insert-side: the peg head's distance to the goal scaled by (1, 2, 2), an in-place
/// term damped by the hole's two collision boxes, caging (high density, set to 1 while
/// the peg is lifted near the TCP with the gripper open), `H(grasp, in_place)` plus `1 +
/// 5 · in_place` while lifted, 10 at a scaled distance ≤ 0.07 (the success).
pub fn peg_insert_side(s: &MwState, e: &MwEpisode) -> MwEval {
    const SCALE: [f64; 3] = [1.0, 2.0, 2.0];
    const CAGING: CagingParams = CagingParams::new(0.0075, 0.03, 0.005, CagingDensity::High);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let PegReadings { head, hole_boxes } = PegReadings::of(s);
    let obj_to_target = scaled_dist(head, e.target, SCALE);
    let margin = scaled_dist(e.aux_init, e.target, SCALE);
    let in_place = long_tail(obj_to_target, PLACE_SUCCESS_RADIUS, margin);
    let [brc1, tlc1, brc2, tlc2] = hole_boxes;
    let box1 = rect_prism_tolerance(head, brc1, tlc1);
    let box2 = rect_prism_tolerance(head, brc2, tlc2);
    let in_place = hamacher_product(in_place, hamacher_product(box2, box1));
    let lifted = held_lifted(s, e, tcp_to_obj, 0.08, s.obj[2], 0.01);
    let grasped = if lifted { 1.0 } else { caging(s, e, &CAGING) };
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    let reward = lift_reward(grasped, in_place, lifted.then_some(5.0 * in_place), success);
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

/// How far peg-unplug-side's goal lies beside the plug's start (m, along +x).
pub const UNPLUG_DIST: f64 = 0.15;

/// Peg-unplug-side: `2 · caging` (high density, object radius 0.025, pad threshold 0.05,
/// xz threshold 0.005, desired effort 0.8); once the gripper is open beyond 0.5, the plug
/// has moved 0.015 along +x and the TCP is within 0.035 of it `1 + 2 · caging + 5 ·
/// in_place` (in place in (0, 0.05), margin from the plug's end at reset); 10 within 0.05
/// of the goal; success at ≤ 0.07.
pub fn peg_unplug_side(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams =
        CagingParams::new(0.025, 0.05, 0.005, CagingDensity::High).with_effort(0.8);
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let grasped = caging(s, e, &CAGING);
    let (obj_to_target, in_place) = obj_in_place(s, e);
    let pulled = s.gripper_opening > 0.5 && s.obj[0] - e.obj_init[0] > 0.015;
    let mut reward = 2.0 * grasped;
    if pulled && tcp_to_obj < 0.035 {
        reward = 1.0 + 2.0 * grasped + 5.0 * in_place;
    }
    if obj_to_target <= TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, grasped, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

    #[test]
    fn peg_insert_side_scales_y_and_z_and_succeeds_within_seven_cm() {
        let e = MwEpisode {
            target: [-0.27, 0.6, 0.13],
            obj_init: [0.1, 0.6, 0.02],
            aux_init: [0.0, 0.6, 0.02],
            ..episode()
        };
        // Head 0.03 off in z: scaled distance 0.06 ≤ 0.07.
        let s = MwState {
            extra: PegReadings {
                head: [-0.27, 0.6, 0.16],
                ..PegReadings::default()
            }
            .into_extra(),
            ..MwState::default()
        };
        let r = peg_insert_side(&s, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        assert!((r.obj_to_target - 0.06).abs() < TOL);
        // 0.04 off in y: scaled 0.08 > 0.07.
        let s = MwState {
            extra: PegReadings {
                head: [-0.27, 0.64, 0.13],
                ..PegReadings::default()
            }
            .into_extra(),
            ..MwState::default()
        };
        let r = peg_insert_side(&s, &e);
        assert!(!r.success, "{r:?}");
        assert!((r.obj_to_target - 0.08).abs() < TOL);
    }

    #[test]
    fn peg_unplug_side_pays_the_pull_bonus_once_the_plug_moved() {
        let e = MwEpisode {
            target: [-0.05, 0.7, 0.131],
            obj_init: [-0.16, 0.7, 0.131],
            ..episode()
        };
        // Pulled 0.045 along +x, 0.065 from the goal, TCP on it, gripper open 0.6:
        // 1 + 2 · caging + 5 · in_place (margin 0.11), and a success (≤ 0.07).
        let pulled = MwState {
            obj: [-0.115, 0.7, 0.131],
            tcp: [-0.115, 0.7, 0.131],
            gripper_opening: 0.6,
            ..MwState::default()
        };
        let r = peg_unplug_side(&pulled, &e);
        let in_place = lt(0.015 / 0.11);
        assert!((r.in_place - in_place).abs() < 1e-9, "{r:?}");
        let want = 1.0 + 2.0 * r.grasp_reward + 5.0 * in_place;
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success);
        // Gripper at 0.4 (not beyond 0.5): only 2 · caging.
        let pinched = MwState {
            gripper_opening: 0.4,
            ..pulled
        };
        let r = peg_unplug_side(&pinched, &e);
        assert!((r.reward - 2.0 * r.grasp_reward).abs() < TOL, "{r:?}");
        let out = MwState {
            obj: [-0.06, 0.7, 0.131],
            ..pulled
        };
        let r = peg_unplug_side(&out, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }
}
