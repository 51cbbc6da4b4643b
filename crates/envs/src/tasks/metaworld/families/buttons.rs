//! The button box: front buttons (in the open, behind a wall) and top-down ones:
//! `metaworld_button_press`, `metaworld_button_press_wall`,
//! `metaworld_button_press_topdown`, `metaworld_button_press_topdown_wall`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Buttons`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::ButtonPress`], [`MetaWorldTask::ButtonPressWall`],
/// [`MetaWorldTask::ButtonPressTopdown`], [`MetaWorldTask::ButtonPressTopdownWall`].
#[derive(Clone, Copy, Debug)]
pub struct Buttons;

impl Family for Buttons {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::ButtonPress,
            MetaWorldTask::ButtonPressWall,
            MetaWorldTask::ButtonPressTopdown,
            MetaWorldTask::ButtonPressTopdownWall,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            ButtonPress => TaskSpec {
                name: "metaworld_button_press",
                model_file: model_files::METAWORLD_BUTTON_PRESS,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.85, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, -0.193, 0.0]),
                obj_quat: QuatSource::BodyQuat("button"),
                obj_joint: JointRef::Named("btnbox_joint"),
                ..base
            },
            ButtonPressWall => TaskSpec {
                name: "metaworld_button_press_wall",
                model_file: model_files::METAWORLD_BUTTON_PRESS_WALL,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.05, 0.85, 0.1149],
                rand_high: &[0.05, 0.9, 0.1151],
                obj_pos: PosSource::Body("button", [0.0, -0.193, 0.0]),
                obj_quat: QuatSource::BodyQuat("button"),
                obj_joint: JointRef::Named("btnbox_joint"),
                ..base
            },
            ButtonPressTopdown => TaskSpec {
                name: "metaworld_button_press_topdown",
                model_file: model_files::METAWORLD_BUTTON_PRESS_TOPDOWN,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.8, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, 0.0, 0.193]),
                obj_quat: QuatSource::BodyQuat("button"),
                obj_joint: JointRef::Named("btnbox_joint"),
                ..base
            },
            ButtonPressTopdownWall => TaskSpec {
                name: "metaworld_button_press_topdown_wall",
                model_file: model_files::METAWORLD_BUTTON_PRESS_TOPDOWN_WALL,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.8, 0.115],
                rand_high: &[0.1, 0.9, 0.115],
                obj_pos: PosSource::Body("button", [0.0, 0.0, 0.193]),
                obj_quat: QuatSource::BodyQuat("button"),
                obj_joint: JointRef::Named("btnbox_joint"),
                ..base
            },
            other => unreachable!("{other:?} is not a buttons task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(ButtonModel {
            task,
            button_box: sim.body_id("box")?,
            hole: sim.site_id("hole")?,
            start: sim.site_id("buttonStart")?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::ButtonPress => button_press(s, e),
            MetaWorldTask::ButtonPressWall => button_press_wall(s, e),
            MetaWorldTask::ButtonPressTopdown => {
                button_press_topdown(s, e, 1.0 - s.gripper_opening)
            }
            MetaWorldTask::ButtonPressTopdownWall => {
                button_press_topdown(s, e, s.gripper_opening.max(0.0))
            }
            other => unreachable!("{other:?} is not a buttons task"),
        }
    }
}

/// A button task bound to its model: the button box is the fixture; the sites `hole`
/// (the goal) and `buttonStart` give the button's travel.
#[derive(Debug)]
struct ButtonModel {
    task: MetaWorldTask,
    button_box: usize,
    hole: usize,
    start: usize,
}

impl ButtonModel {
    fn topdown(&self) -> bool {
        matches!(
            self.task,
            MetaWorldTask::ButtonPressTopdown | MetaWorldTask::ButtonPressTopdownWall
        )
    }
}

impl TaskModel for ButtonModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.button_box, c3(context, 0)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        if !self.topdown() {
            base.set_object_joint(sim, 0.0, true);
        }
        Ok(())
    }

    fn placed(&self, sim: &Sim, _: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        // Front buttons travel along y, the top-down ones along z.
        let axis = if self.topdown() { 2 } else { 1 };
        e.target = sim.site_pos(self.hole);
        e.button_travel = (e.target[axis] - sim.site_pos(self.start)[axis]).abs();
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
}

/// Button-press succeeds when the button is within this of the goal in y (m).
pub const BUTTON_SUCCESS: f64 = 0.02;

/// Button-press: `2 · H(gripper opening, near button) + 8 · pressed` once the TCP is within
/// 0.05 of the button; success when the button is within 0.02 of the goal in y.
pub fn button_press(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let tcp_to_obj_init = dist3(s.obj, e.init_tcp);
    let obj_to_target = (e.target[1] - s.obj[1]).abs();
    let closed = s.gripper_opening.max(0.0);
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.05,
        tcp_to_obj_init,
        obj_to_target,
        e.button_travel,
    );
    let mut reward = 2.0 * hamacher_product(closed, near);
    if tcp_to_obj <= 0.05 {
        reward += 8.0 * pressed;
    }
    let success = obj_to_target <= BUTTON_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// Button-press-wall: away from the button (TCP > 0.07) `2 · H((1 − opening)/2, near)`;
/// at it `2 + 2 (1 + opening) + 4 · pressed²`; near has bounds (0, 0.01); success when the
/// button is within 0.03 of the goal in y.
pub fn button_press_wall(s: &MwState, e: &MwEpisode) -> MwEval {
    let (tcp_to_obj, obj_to_target, near, pressed) = small_button_terms(s, e, 1);
    let reward = if tcp_to_obj > 0.07 {
        2.0 * hamacher_product((1.0 - s.gripper_opening) / 2.0, near)
    } else {
        2.0 + 2.0 * (1.0 + s.gripper_opening) + 4.0 * pressed * pressed
    };
    let success = obj_to_target <= 0.03;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// The small buttons' terms (button-press-wall, -topdown): the TCP–button distance, the
/// button's distance to the goal along `axis`, and [`press_terms`] with near bounds
/// (0, 0.01), margin the button's distance from the TCP at reset.
fn small_button_terms(s: &MwState, e: &MwEpisode, axis: usize) -> (f64, f64, f64, f64) {
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let obj_to_target = (e.target[axis] - s.obj[axis]).abs();
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.01,
        dist3(s.obj, e.init_tcp),
        obj_to_target,
        e.button_travel,
    );
    (tcp_to_obj, obj_to_target, near, pressed)
}

/// Button-press-topdown (and -wall, which differ in `closed`: `1 − opening` and
/// `max(opening, 0)`): `5 · H(closed, near) + 5 · pressed` once the TCP is within 0.03 of
/// the button; the press is measured in z; success within 0.024 of the goal.
pub fn button_press_topdown(s: &MwState, e: &MwEpisode, closed: f64) -> MwEval {
    let (tcp_to_obj, obj_to_target, near, pressed) = small_button_terms(s, e, 2);
    let mut reward = 5.0 * hamacher_product(closed, near);
    if tcp_to_obj <= 0.03 {
        reward += 5.0 * pressed;
    }
    let success = obj_to_target <= 0.024;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

    #[test]
    fn button_press_pays_the_press_only_near_the_button() {
        let e = MwEpisode {
            target: [0.0, 0.78, 0.12],
            button_travel: 0.1,
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let near = MwState {
            obj: [0.0, 0.795, 0.12],
            tcp: [0.0, 0.79, 0.12],
            gripper_opening: 1.0,
            ..MwState::default()
        };
        let r = button_press(&near, &e);
        // near = 1 (0.005 ≤ 0.05), H(1, 1) = 1 → 2; pressed: d = (0.015 − 0.005)/0.1.
        let want = 2.0 + 8.0 * lt(0.01 / 0.1);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(r.success, "0.015 from the goal counts");
        let far = MwState {
            tcp: [0.0, 0.6, 0.12],
            ..near
        };
        let r = button_press(&far, &e);
        assert!(r.reward < 2.0, "{r:?}");
    }

    #[test]
    fn button_press_wall_switches_at_seven_cm() {
        let e = MwEpisode {
            target: [0.0, 0.78, 0.115],
            button_travel: 0.09,
            init_tcp: [0.0, 0.4, 0.15],
            ..episode()
        };
        // At the button, opening 0.5, pressed fully: 2 + 2·1.5 + 4 = 9.
        let s = MwState {
            obj: [0.0, 0.78, 0.115],
            tcp: [0.0, 0.75, 0.115],
            gripper_opening: 0.5,
            ..MwState::default()
        };
        let r = button_press_wall(&s, &e);
        assert!((r.reward - 9.0).abs() < TOL && r.success, "{r:?}");
        // Far: 2 · H(0.25, near) with near a long tail of (0.2 − 0.01)/‖obj − init_tcp‖.
        let far = MwState {
            tcp: [0.0, 0.58, 0.115],
            ..s
        };
        let r = button_press_wall(&far, &e);
        let margin = dist3(s.obj, e.init_tcp);
        let near = lt(0.19 / margin);
        assert!(
            (r.reward - 2.0 * hamacher_product(0.25, near)).abs() < 1e-9,
            "{r:?}"
        );
    }

    #[test]
    fn topdown_buttons_differ_in_the_gripper_term_only() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.1],
            button_travel: 0.09,
            init_tcp: [0.0, 0.4, 0.15],
            ..episode()
        };
        // On the button, pressed to 0.02 above the goal: pressed = lt(0.015/0.09).
        let s = MwState {
            obj: [0.0, 0.8, 0.12],
            tcp: [0.0, 0.8, 0.125],
            gripper_opening: 0.2,
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::ButtonPressTopdown, &s, &e);
        let pressed = lt(0.015 / 0.09);
        assert!((r.reward - 5.0 * 0.8 - 5.0 * pressed).abs() < 1e-9, "{r:?}");
        assert!(r.success, "0.02 ≤ 0.024");
        let r = evaluate(MetaWorldTask::ButtonPressTopdownWall, &s, &e);
        assert!((r.reward - 5.0 * 0.2 - 5.0 * pressed).abs() < 1e-9, "{r:?}");
    }
}
