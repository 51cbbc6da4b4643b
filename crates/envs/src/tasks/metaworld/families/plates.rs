//! The plate on two slides: forward, sideways, back and back from the side:
//! `metaworld_plate_slide`, `metaworld_plate_slide_side`, `metaworld_plate_slide_back`,
//! `metaworld_plate_slide_back_side`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Plates`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::PlateSlide`], [`MetaWorldTask::PlateSlideSide`],
/// [`MetaWorldTask::PlateSlideBack`], [`MetaWorldTask::PlateSlideBackSide`].
#[derive(Clone, Copy, Debug)]
pub struct Plates;

impl Family for Plates {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::PlateSlide,
            MetaWorldTask::PlateSlideSide,
            MetaWorldTask::PlateSlideBack,
            MetaWorldTask::PlateSlideBackSide,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            PlateSlide => TaskSpec {
                name: "metaworld_plate_slide",
                model_file: model_files::METAWORLD_PLATE_SLIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.0, -0.1, 0.85, 0.0],
                rand_high: &[0.0, 0.6, 0.0, 0.1, 0.9, 0.0],
                goal_low: [-0.1, 0.85, 0.0],
                goal_high: [0.1, 0.9, 0.0],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                obj_joint: JointRef::Named("goal_slidex"),
                ..base
            },
            PlateSlideSide => TaskSpec {
                name: "metaworld_plate_slide_side",
                model_file: model_files::METAWORLD_PLATE_SLIDE_SIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.0, -0.3, 0.54, 0.0],
                rand_high: &[0.0, 0.6, 0.0, -0.25, 0.66, 0.0],
                goal_low: [-0.3, 0.54, 0.0],
                goal_high: [-0.25, 0.66, 0.0],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                obj_joint: JointRef::Named("goal_slidex"),
                ..base
            },
            PlateSlideBack => TaskSpec {
                name: "metaworld_plate_slide_back",
                model_file: model_files::METAWORLD_PLATE_SLIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.85, 0.0, -0.1, 0.6, 0.015],
                rand_high: &[0.0, 0.85, 0.0, 0.1, 0.6, 0.015],
                goal_low: [-0.1, 0.6, 0.015],
                goal_high: [0.1, 0.6, 0.015],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                obj_joint: JointRef::Named("goal_slidex"),
                ..base
            },
            PlateSlideBackSide => TaskSpec {
                name: "metaworld_plate_slide_back_side",
                model_file: model_files::METAWORLD_PLATE_SLIDE_SIDE,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.25, 0.6, 0.0, -0.05, 0.6, 0.015],
                rand_high: &[-0.25, 0.6, 0.0, 0.15, 0.6, 0.015],
                goal_low: [-0.05, 0.6, 0.015],
                goal_high: [0.15, 0.6, 0.015],
                obj_pos: PosSource::Geom("puck"),
                obj_quat: QuatSource::GeomMat("puck"),
                obj_joint: JointRef::Named("goal_slidex"),
                ..base
            },
            other => unreachable!("{other:?} is not a plates task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        base: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let model = self.spec(task).model_file;
        let slides = slide_pair_adr(
            sim,
            model,
            ["goal_slidex", "goal_slidey"],
            "qpos address of goal_slidey",
        )?;
        debug_assert_eq!(slides, base.object_joint_adr());
        // The goal slot moves with the goal (plate-slide) or the plate's start
        // (back-side); the other two leave it where the model has it (the reference
        // writes its computed position only, which the next kinematics overwrite).
        let slot = match task {
            MetaWorldTask::PlateSlide => Some((sim.body_id("puck_goal")?, 3)),
            MetaWorldTask::PlateSlideBackSide => Some((sim.body_id("puck_goal")?, 0)),
            _ => None,
        };
        Ok(Box::new(PlateModel { task, slot }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::PlateSlide => plate_slide(s, e),
            MetaWorldTask::PlateSlideSide
            | MetaWorldTask::PlateSlideBack
            | MetaWorldTask::PlateSlideBackSide => plate_slide_other(s, e),
            other => unreachable!("{other:?} is not a plates task"),
        }
    }
}

/// A plate task bound to its model: the plate on its two slides (the object's joint is
/// the x slide, the y slide next to it), the goal slot a fixture of two of the tasks (at
/// the context's 3-vector at the given index).
#[derive(Debug)]
struct PlateModel {
    task: MetaWorldTask,
    slot: Option<(usize, usize)>,
}

impl TaskModel for PlateModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        self.slot.map(|(body, at)| (body, c3(context, at)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        e.target = c3(context, 3);
        // The two slides (velocities as they are): at 0, or the plate moved back by
        // 0.15 m (back), or sideways by −0.15 m (back-side).
        let slides = match self.task {
            MetaWorldTask::PlateSlideBack => [0.0, 0.15],
            MetaWorldTask::PlateSlideBackSide => [-0.15, 0.0],
            _ => [0.0, 0.0],
        };
        let (qa, _) = base.object_joint_adr();
        sim.data_mut().qpos_mut()[qa..qa + 2].copy_from_slice(&slides);
        Ok(())
    }
}

/// Plate-slide: `8 · H(near, in_place)` (both long tails with bounds (0, 0.05): the TCP to
/// the plate, margin ‖init TCP − plate start‖; the plate to the goal, margin ‖plate start −
/// goal‖), 10 within 0.05; success at ≤ 0.07.
pub fn plate_slide(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place, tcp_to_obj, near) = plate_terms(s, e, 0.0);
    let mut reward = 8.0 * hamacher_product(near, in_place);
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, in_place)
}

/// The plate tasks' terms: the plate's distance to the goal and its in place, the TCP's
/// distance to the plate and its near term, long tails in (0, 0.05) with margins the
/// distances at reset (plate start to goal, TCP at reset to plate start) less `cut`.
fn plate_terms(s: &MwState, e: &MwEpisode, cut: f64) -> (f64, f64, f64, f64) {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = long_tail(
        obj_to_target,
        TARGET_RADIUS,
        dist3(e.obj_init, e.target) - cut,
    );
    let tcp_to_obj = dist3(s.tcp, s.obj);
    let near = long_tail(
        tcp_to_obj,
        TARGET_RADIUS,
        dist3(e.init_tcp, e.obj_init) - cut,
    );
    (obj_to_target, in_place, tcp_to_obj, near)
}

/// Plate-slide-side, -back and -back-side: the same two long tails as plate-slide but with
/// the target radius taken off both margins, `1.5 · near` away from the plate, `2 + 7 ·
/// in_place` once the TCP is low (z ≤ 0.03) and within 0.07 of the plate, 10 within 0.05
/// of the goal; success at ≤ 0.07.
pub fn plate_slide_other(s: &MwState, e: &MwEpisode) -> MwEval {
    let (obj_to_target, in_place, tcp_to_obj, near) = plate_terms(s, e, TARGET_RADIUS);
    let mut reward = 1.5 * near;
    if s.tcp[2] <= 0.03 && tcp_to_obj < 0.07 {
        reward = 2.0 + 7.0 * in_place;
    }
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= PLACE_SUCCESS_RADIUS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{episode, lt};

    #[test]
    fn plate_slide_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.05, 0.85, 0.0],
            obj_init: [0.0, 0.6, 0.0],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // TCP on the plate (near 1), plate 0.15 from the goal: 8 · in_place.
        let s = MwState {
            obj: [0.05, 0.7, 0.0],
            tcp: [0.05, 0.7, 0.0],
            ..MwState::default()
        };
        let r = plate_slide(&s, &e);
        let m = dist3(e.obj_init, e.target);
        let want = 8.0 * lt(0.1 / m);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        let s = MwState {
            obj: [0.05, 0.79, 0.0],
            ..s
        };
        let r = plate_slide(&s, &e);
        assert!(
            r.success && r.reward < 10.0,
            "0.06: success, not yet 10: {r:?}"
        );
    }

    #[test]
    fn plate_slide_variants_pay_the_low_push_and_take_the_radius_off_the_margins() {
        let e = MwEpisode {
            target: [-0.25, 0.6, 0.0],
            obj_init: [0.0, 0.6, 0.0],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // Margins: ‖obj_init − target‖ − 0.05 = 0.2, ‖init_tcp − obj_init‖ − 0.05 = 0.1.
        // TCP above the plate (z 0.1 > 0.03), 0.085 away: 1.5 · lt((0.085 − 0.05)/0.1).
        let high = MwState {
            obj: [0.0, 0.6, 0.015],
            tcp: [0.0, 0.6, 0.1],
            ..MwState::default()
        };
        for task in [
            MetaWorldTask::PlateSlideSide,
            MetaWorldTask::PlateSlideBack,
            MetaWorldTask::PlateSlideBackSide,
        ] {
            let r = evaluate(task, &high, &e);
            let want = 1.5 * lt(0.35);
            assert!((r.reward - want).abs() < 1e-9, "{task:?}: {r:?} vs {want}");
            assert!(!r.success);
        }
        // Low TCP (z 0.02) 0.0539 from the plate, plate 0.15 from the goal:
        // 2 + 7 · lt((0.15 − 0.05)/0.2).
        let low = MwState {
            obj: [-0.1, 0.6, 0.0],
            tcp: [-0.05, 0.6, 0.02],
            ..MwState::default()
        };
        let r = plate_slide_other(&low, &e);
        let want = 2.0 + 7.0 * lt(0.5);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        // 0.06 from the goal: success, not yet 10; 0.04: 10.
        let near = MwState {
            obj: [-0.19, 0.6, 0.0],
            tcp: [-0.14, 0.6, 0.02],
            ..low
        };
        let r = plate_slide_other(&near, &e);
        assert!(
            r.success && (r.reward - 2.0 - 7.0 * lt(0.05)).abs() < 1e-9,
            "{r:?}"
        );
        let at = MwState {
            obj: [-0.21, 0.6, 0.0],
            ..low
        };
        let r = plate_slide_other(&at, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }
}
