//! The stick tools: pushing the thermos with a stick, hooking and pulling it:
//! `metaworld_stick_push`, `metaworld_stick_pull`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Sticks`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::StickPush`], [`MetaWorldTask::StickPull`].
#[derive(Clone, Copy, Debug)]
pub struct Sticks;

impl Family for Sticks {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::StickPush, MetaWorldTask::StickPull]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            StickPush => TaskSpec {
                name: "metaworld_stick_push",
                model_file: model_files::METAWORLD_STICK,
                rand_low: &[-0.08, 0.58, 0.0, 0.399, 0.55, 0.1319],
                rand_high: &[-0.03, 0.62, 0.001, 0.401, 0.6, 0.1321],
                goal_low: [0.399, 0.55, 0.1319],
                goal_high: [0.401, 0.6, 0.1321],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Body("stick", [0.0; 3]),
                obj_quat: QuatSource::BodyMat("stick"),
                obj_joint: JointRef::OfBody("stick"),
                obj2_pos: Some(PosSource::SiteOffset("insertion", [0.0, 0.09, 0.0])),
                ..base
            },
            StickPull => TaskSpec {
                name: "metaworld_stick_pull",
                model_file: model_files::METAWORLD_STICK,
                mocap_low: [-0.5, 0.35, 0.05],
                rand_low: &[-0.1, 0.55, 0.0, 0.35, 0.45, 0.0199],
                rand_high: &[0.0, 0.65, 0.001, 0.45, 0.55, 0.0201],
                goal_low: [0.35, 0.45, 0.0199],
                goal_high: [0.45, 0.55, 0.0201],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Body("stick", [0.0; 3]),
                obj_quat: QuatSource::BodyMat("stick"),
                obj_joint: JointRef::OfBody("stick"),
                obj2_pos: Some(PosSource::Site("insertion")),
                ..base
            },
            other => unreachable!("{other:?} is not a sticks task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let model = self.spec(task).model_file;
        let (thermos_qpos, thermos_qvel) = slide_pair_adr(
            sim,
            model,
            ["obj_slidex", "obj_slidey"],
            "qpos address of obj_slidey",
        )?;
        Ok(Box::new(StickModel {
            task,
            thermos_qpos,
            thermos_qvel,
            thermos: sim.body_id("object")?,
            insertion: sim.site_id("insertion")?,
            end: sim.site_id("stick_end")?,
            contact: [
                sim.geom_id("objGeom")?,
                sim.geom_id("leftpad_geom")?,
                sim.geom_id("rightpad_geom")?,
            ],
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::StickPush => stick_push(s, e),
            MetaWorldTask::StickPull => stick_pull(s, e),
            other => unreachable!("{other:?} is not a sticks task"),
        }
    }
}

/// The stick tasks' readings in [`MwState::extra`]: slots 0..3 the stick's end site
/// (stick-pull reads it), slot 3 whether a pad touches the thermos' main geom, 1 or 0
/// (from the contacts of the last substep; stick-push reads it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StickReadings {
    /// The stick's end site (m).
    pub end: [f64; 3],
    /// A pad touches the main object.
    pub touching: bool,
}

impl StickReadings {
    /// The readings in a state.
    pub fn of(s: &MwState) -> Self {
        Self {
            end: slot3(&s.extra, 0),
            touching: s.extra[3] != 0.0,
        }
    }

    /// The readings as a state's extra slots.
    pub fn into_extra(self) -> [f64; EXTRA_DIM] {
        let mut x = [0.0; EXTRA_DIM];
        put3(&mut x, 0, self.end);
        x[3] = if self.touching { 1.0 } else { 0.0 };
        x
    }
}

/// A stick task bound to its model: the stick is the free object, the thermos on two
/// slides (x, then y) the second (observed at its insertion site).
#[derive(Debug)]
struct StickModel {
    task: MetaWorldTask,
    thermos_qpos: usize,
    thermos_qvel: usize,
    thermos: usize,
    insertion: usize,
    end: usize,
    /// The main geom and the two pads' geoms, whose contacts stick-push reads.
    contact: [usize; 3],
}

impl TaskModel for StickModel {
    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = [context[0], context[1], STICK_START_Z];
        base.place_free_object(sim, e.obj_init);
        // The thermos' slides: at (0, 0) (push) or pulled out by 0.09 m (pull); as in
        // the reference only the y slide's velocity is zeroed (its slice 16..18 of the 17
        // velocities).
        let slides = if self.task == MetaWorldTask::StickPush {
            [0.0, 0.0]
        } else {
            [0.0, 0.09]
        };
        let (qa, va) = (self.thermos_qpos, self.thermos_qvel);
        let d = sim.data_mut();
        d.qpos_mut()[qa..qa + 2].copy_from_slice(&slides);
        d.qvel_mut()[va + 1] = 0.0;
        Ok(())
    }

    fn placed(&self, sim: &Sim, _: &BaseIds, context: &[f64], e: &mut MwEpisode) {
        // The thermos body's origin; the goal at the insertion point's height (push) or
        // the stick's (pull).
        e.aux_init = sim.body_pos(self.thermos);
        let z = if self.task == MetaWorldTask::StickPush {
            sim.site_pos(self.insertion)[2]
        } else {
            STICK_START_Z
        };
        e.target = [context[3], context[4], z];
    }

    fn read(&self, sim: &Sim, _: &BaseIds) -> [f64; EXTRA_DIM] {
        let [obj, left, right] = self.contact;
        StickReadings {
            end: sim.site_pos(self.end),
            touching: sim.has_contact(obj, left) || sim.has_contact(obj, right),
        }
        .into_extra()
    }
}

/// The stick's start height (m).
pub const STICK_START_Z: f64 = 0.02;

/// The stick tasks' radius round the goal (m): stick-push's in-place terms and both
/// tasks' success.
pub const STICK_RADIUS: f64 = 0.12;

/// Where stick-push's reward takes the stick's point (m, from the stick body's origin).
pub const STICK_PUSH_OFFSET: [f64; 3] = [0.015, 0.0, 0.0];

/// Stick-push: the stick point (the stick + (0.015, 0, 0)) caged (high density, object
/// radius 0.04, pads 0.05, xz 0.01, the stick's start as the object's), or, once it is
/// lifted (> 0.01 above its start) within 0.02 of the TCP with the gripper open, `2 + 5 ·
/// stick_in_place + 3 · container_in_place` (both in (0, 0.12), margins from the starts
/// − 0.12; the container is the thermos point, observation 11..14, its start in
/// `aux_init`), 10 once the container is within 0.12 of the goal. Success: container
/// within 0.12 and the stick grasped (a pad touches it, gripper open, lifted).
pub fn stick_push(s: &MwState, e: &MwEpisode) -> MwEval {
    const CAGING: CagingParams = CagingParams::new(0.04, 0.05, 0.01, CagingDensity::High);
    let stick = add3(s.obj, STICK_PUSH_OFFSET);
    let tcp_to_stick = dist3(stick, s.tcp);
    let stick_in_place = long_tail(
        dist3(stick, e.target),
        STICK_RADIUS,
        dist3(e.obj_init, e.target) - STICK_RADIUS,
    );
    let container_to_target = dist3(s.obj2, e.target);
    let container_in_place = long_tail(
        container_to_target,
        STICK_RADIUS,
        dist3(e.aux_init, e.target) - STICK_RADIUS,
    );
    let mut grasped = gripper_caging_reward(
        &CAGING,
        &CagingState {
            obj: stick,
            ..caging_state(s, e)
        },
    );
    let mut reward = grasped;
    if held_lifted(s, e, tcp_to_stick, 0.02, stick[2], 0.01) {
        grasped = 1.0;
        reward = 2.0 + 5.0 * stick_in_place + 3.0 * container_in_place;
        if container_to_target <= STICK_RADIUS {
            reward = 10.0;
        }
    }
    let held =
        StickReadings::of(s).touching && s.gripper_opening > 0.0 && s.obj[2] - 0.01 > e.obj_init[2];
    let success = held && container_to_target <= STICK_RADIUS;
    MwEval::scored(reward, success).parts(
        container_to_target,
        tcp_to_stick,
        grasped,
        stick_in_place,
    )
}

/// Whether the stick's end is in the handle: beyond it in x, within 0.04 in y and 0.06
/// in z.
pub fn stick_is_inserted(handle: [f64; 3], end: [f64; 3]) -> bool {
    end[0] >= handle[0] && (end[1] - handle[1]).abs() <= 0.04 && (end[2] - handle[2]).abs() <= 0.06
}

/// Stick-pull: the stick caged (high density, object radius 0.014, pads 0.05, xz 0.01,
/// the stick's start as the object's), set to 1 once lifted (> 0.01) within 0.02 of the
/// TCP with the gripper open; `H(grasp, stick_in_place)` (the stick to the container =
/// handle + (0.05, 0, 0), z scaled by 2, margin from the starts with the thermos body's
/// start `aux_init` + (0.05, 0, 0)), grasped `+1 + 5 · stick_in_place`, inserted
/// instead `+1 + 5 + 2 · in_place(stick, goal) + in_place(container, goal)` (margins
/// from the stick's and the thermos body's starts), 10 once the handle is within 0.12
/// of the goal. Success: handle within 0.12 of the goal with the stick inserted.
pub fn stick_pull(s: &MwState, e: &MwEpisode) -> MwEval {
    const R: f64 = 0.05;
    const SCALE: [f64; 3] = [1.0, 1.0, 2.0];
    const CAGING: CagingParams = CagingParams::new(0.014, 0.05, 0.01, CagingDensity::High);
    let shift = [0.05, 0.0, 0.0];
    let stick = s.obj;
    let handle = s.obj2;
    let container = add3(handle, shift);
    let container_init = add3(e.aux_init, shift);
    let tcp_to_stick = dist3(stick, s.tcp);
    let handle_to_target = dist3(handle, e.target);
    let stick_in_place = long_tail(
        scaled_dist(stick, container, SCALE),
        R,
        scaled_dist(e.obj_init, container_init, SCALE),
    );
    let stick_in_place_2 = long_tail(dist3(stick, e.target), R, dist3(e.obj_init, e.target));
    let container_in_place = long_tail(dist3(container, e.target), R, dist3(e.aux_init, e.target));
    let caged = caging(s, e, &CAGING);
    let grasp = held_lifted(s, e, tcp_to_stick, 0.02, stick[2], 0.01);
    let grasped = if grasp { 1.0 } else { caged };
    let both = hamacher_product(grasped, stick_in_place);
    let inserted = stick_is_inserted(handle, StickReadings::of(s).end);
    let mut reward = both;
    if grasp {
        reward = 1.0 + both + 5.0 * stick_in_place;
        if inserted {
            reward = 1.0 + both + 5.0 + 2.0 * stick_in_place_2 + container_in_place;
            if handle_to_target <= STICK_RADIUS {
                reward = 10.0;
            }
        }
    }
    let success = handle_to_target <= STICK_RADIUS && inserted;
    MwEval::scored(reward, success).parts(handle_to_target, tcp_to_stick, grasped, stick_in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{episode, lt};

    #[test]
    fn stick_push_needs_the_lifted_stick_and_a_touch_for_success() {
        let e = MwEpisode {
            target: [0.4, 0.6, 0.132],
            obj_init: [-0.05, 0.6, 0.02],
            aux_init: [0.2, 0.6, 0.0],
            ..episode()
        };
        // Stick lifted to 0.06, the TCP on its point (+0.015 in x), gripper open.
        let held = |container_x: f64, touching: bool| MwState {
            obj: [0.1, 0.6, 0.06],
            tcp: [0.115, 0.6, 0.06],
            gripper_opening: 0.5,
            obj2: [container_x, 0.6, 0.132],
            extra: StickReadings {
                touching,
                ..StickReadings::default()
            }
            .into_extra(),
            ..MwState::default()
        };
        let r = stick_push(&held(0.25, true), &e);
        let stick_d = (0.285f64.powi(2) + 0.072f64.powi(2)).sqrt();
        let stick_m = (0.45f64.powi(2) + 0.112f64.powi(2)).sqrt() - 0.12;
        let cont_m = (0.2f64.powi(2) + 0.132f64.powi(2)).sqrt() - 0.12;
        let want = 2.0 + 5.0 * lt((stick_d - 0.12) / stick_m) + 3.0 * lt(0.03 / cont_m);
        assert!((r.reward - want).abs() < 1e-12, "{r:?} vs {want}");
        assert!(!r.success && r.grasp_reward == 1.0, "{r:?}");
        // Container 0.1 from the goal: 10; success only with a pad touching the stick.
        let r = stick_push(&held(0.3, false), &e);
        assert!(r.reward == 10.0 && !r.success, "{r:?}");
        assert!(stick_push(&held(0.3, true), &e).success);
        // On the table (not lifted): the caging reward only, no success.
        let low = MwState {
            obj: [0.1, 0.6, 0.025],
            tcp: [0.115, 0.6, 0.025],
            ..held(0.3, true)
        };
        let r = stick_push(&low, &e);
        assert!(r.reward < 1.0 && !r.success, "{r:?}");
    }

    #[test]
    fn stick_pull_pays_for_the_insertion_and_succeeds_only_inserted() {
        let e = MwEpisode {
            target: [0.4, 0.5, 0.02],
            obj_init: [-0.05, 0.6, 0.02],
            aux_init: [0.2, 0.69, 0.0],
            ..episode()
        };
        // Grasped and lifted to the handle's height, the end short of the handle.
        let s = |end_x: f64| MwState {
            obj: [0.1, 0.6, 0.132],
            tcp: [0.1, 0.6, 0.132],
            gripper_opening: 0.5,
            obj2: [0.2, 0.6, 0.132],
            extra: StickReadings {
                end: [end_x, 0.6, 0.132],
                touching: false,
            }
            .into_extra(),
            ..MwState::default()
        };
        let sip = lt((0.15 - 0.05) / 0.0997f64.sqrt());
        let r = stick_pull(&s(0.15), &e);
        assert!((r.in_place - sip).abs() < 1e-12, "{r:?}");
        assert!((r.reward - 1.0 - 6.0 * sip).abs() < 1e-12, "{r:?}");
        assert!(!r.success);
        // Inserted (end beyond the handle in x): 1 + H + 5 + 2 · sip₂ + container.
        let n = |v: [f64; 3]| (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
        let sip2 = lt((n([-0.3, 0.1, 0.112]) - 0.05) / n([-0.45, 0.1, 0.0]));
        let cip = lt((n([-0.15, 0.1, 0.112]) - 0.05) / n([-0.2, 0.19, -0.02]));
        let r = stick_pull(&s(0.23), &e);
        let want = 1.0 + sip + 5.0 + 2.0 * sip2 + cip;
        assert!((r.reward - want).abs() < 1e-12, "{r:?} vs {want}");
        // Handle 0.114 from the goal (0.112 of it in z): success and 10 with the stick in;
        // with its end short of the handle no success.
        let there = |end_x: f64| MwState {
            obj2: [0.4, 0.52, 0.132],
            extra: StickReadings {
                end: [end_x, 0.52, 0.132],
                touching: false,
            }
            .into_extra(),
            ..s(0.0)
        };
        let r = stick_pull(&there(0.43), &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        assert!(!stick_pull(&there(0.39), &e).success);
        assert!(stick_is_inserted([0.2, 0.6, 0.132], [0.2, 0.639, 0.073]));
        assert!(!stick_is_inserted([0.2, 0.6, 0.132], [0.2, 0.641, 0.132]));
    }
}
