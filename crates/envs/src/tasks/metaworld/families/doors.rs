//! The door: opening and closing it by its handle, turning its lock bar down and up:
//! `metaworld_door_open`, `metaworld_door_close`, `metaworld_door_lock`,
//! `metaworld_door_unlock`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Doors`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::DoorOpen`], [`MetaWorldTask::DoorClose`],
/// [`MetaWorldTask::DoorLock`], [`MetaWorldTask::DoorUnlock`].
#[derive(Clone, Copy, Debug)]
pub struct Doors;

impl Family for Doors {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::DoorOpen,
            MetaWorldTask::DoorClose,
            MetaWorldTask::DoorLock,
            MetaWorldTask::DoorUnlock,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            DoorOpen => TaskSpec {
                name: "metaworld_door_open",
                model_file: model_files::METAWORLD_DOOR,
                rand_low: &[0.0, 0.85, 0.15],
                rand_high: &[0.1, 0.95, 0.15],
                goal_low: [-0.3, 0.4, 0.1499],
                goal_high: [-0.2, 0.5, 0.1501],
                obj_pos: PosSource::Geom("handle"),
                obj_quat: QuatSource::GeomMat("handle"),
                obj_joint: JointRef::Named("doorjoint"),
                ..base
            },
            DoorClose => TaskSpec {
                name: "metaworld_door_close",
                model_file: model_files::METAWORLD_DOOR,
                hand_init: [-0.5, 0.6_f32 as f64, 0.2_f32 as f64],
                rand_low: &[0.0, 0.85, 0.15],
                rand_high: &[0.1, 0.95, 0.15],
                goal_low: [0.2, 0.65, 0.1499],
                goal_high: [0.3, 0.75, 0.1501],
                obj_pos: PosSource::Geom("handle"),
                obj_quat: QuatSource::GeomMat("handle"),
                obj_joint: JointRef::Named("doorjoint"),
                ..base
            },
            DoorLock | DoorUnlock => TaskSpec {
                name: if task == DoorLock {
                    "metaworld_door_lock"
                } else {
                    "metaworld_door_unlock"
                },
                model_file: model_files::METAWORLD_DOOR_LOCK,
                hand_init: HAND_MID_F32,
                mocap_low: FAUCET_HAND_LOW,
                rand_low: &[-0.1, 0.8, 0.15],
                rand_high: &[0.1, 0.85, 0.15],
                goal_low: if task == DoorLock {
                    FAUCET_HAND_LOW
                } else {
                    [0.0, 0.64, 0.21]
                },
                goal_high: if task == DoorLock {
                    HAND_HIGH
                } else {
                    [0.2, 0.7, 0.2111]
                },
                obj_pos: PosSource::Site(if task == DoorLock {
                    "lockStartLock"
                } else {
                    "lockStartUnlock"
                }),
                obj_quat: QuatSource::BodyQuat("door_link"),
                obj_joint: JointRef::OfBody("lock_link"),
                ..base
            },
            other => unreachable!("{other:?} is not a doors task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let lock = match task {
            MetaWorldTask::DoorLock | MetaWorldTask::DoorUnlock => Some(sim.body_id("lock_link")?),
            _ => None,
        };
        Ok(Box::new(DoorModel {
            task,
            door: sim.body_id("door")?,
            lock,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::DoorOpen => door_open(s, e),
            MetaWorldTask::DoorClose => door_close(s, e),
            MetaWorldTask::DoorLock => door_lock(s, e),
            MetaWorldTask::DoorUnlock => door_unlock(s, e),
            other => unreachable!("{other:?} is not a doors task"),
        }
    }
}

/// Door-close's initial hinge angle (rad): open by 90°, the reference's rounded value.
#[allow(clippy::approx_constant)]
pub const DOOR_CLOSE_START_ANGLE: f64 = -1.5708;
/// Door-unlock's initial lock hinge angle (rad): the bar hanging down, the reference's
/// rounded quarter turn (the hinge's upper limit is 1.57).
#[allow(clippy::approx_constant)]
pub const UNLOCK_START_ANGLE: f64 = 1.5708;

/// A door task bound to its model: the door is the fixture (at the context), the lock
/// bar the object of lock and unlock.
#[derive(Debug)]
struct DoorModel {
    task: MetaWorldTask,
    door: usize,
    lock: Option<usize>,
}

impl TaskModel for DoorModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.door, c3(context, 0)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        use MetaWorldTask::*;
        let door = c3(context, 0);
        let lock = self.lock.map(|b| sim.body_pos(b));
        match (self.task, lock) {
            (DoorOpen, _) => {
                e.obj_init = door;
                e.target = add3(door, [-0.3, -0.45, 0.0]);
                base.set_object_joint(sim, 0.0, true);
            }
            (DoorClose, _) => {
                e.obj_init = door;
                e.target = add3(door, [0.2, -0.2, 0.0]);
                base.set_object_joint(sim, DOOR_CLOSE_START_ANGLE, true);
            }
            // The lock bar level (hinge at its reset value 0); the goal 0.1 m below and
            // 0.04 m in front of the bar's hinge.
            (DoorLock, Some(lock)) => {
                e.obj_init = lock;
                e.target = add3(lock, [0.0, -0.04, -0.1]);
            }
            // The lock bar hanging down (hinge at 1.5708, at rest).
            (DoorUnlock, Some(lock)) => {
                e.obj_init = lock;
                e.target = add3(lock, [0.1, -0.04, 0.0]);
                base.set_object_joint(sim, UNLOCK_START_ANGLE, true);
            }
            (other, _) => unreachable!("{other:?} is not a door task with its lock"),
        }
        Ok(())
    }

    fn read(&self, sim: &Sim, base: &BaseIds) -> [f64; EXTRA_DIM] {
        JointReading {
            joint: base.object_joint(sim),
        }
        .into_extra()
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
}

/// Door-open succeeds when the handle's x is within this of the goal's (m).
pub const DOOR_SUCCESS_X: f64 = 0.08;

/// Door-open: `2 · H(ready, grab effort) + 8 · opened`, 10 once the handle's x is within
/// 0.08 of the goal's (the success). `ready` combines staying above a floor that rises
/// with the hand's xy distance to the handle and being at the handle; `opened` pays 0.2
/// once the hinge passed −2° and 0.8 · tolerance of the angle towards 120°.
pub fn door_open(s: &MwState, e: &MwEpisode) -> MwEval {
    let grab = (s.grip.clamp(-1.0, 1.0) + 1.0) / 2.0;
    let hand = s.hand;
    let door = add3(s.obj, [-0.05, 0.0, 0.0]);
    const THRESHOLD: f64 = 0.12;
    let floor = funnel_floor(hand, door, THRESHOLD, 0.04, 0.4);
    let offset = [
        hand[0] - door[0] - 0.05,
        hand[1] - door[1] - 0.03,
        hand[2] - door[2] + 0.01,
    ];
    let at_handle = long_tail(
        (offset[0].powi(2) + offset[1].powi(2) + offset[2].powi(2)).sqrt(),
        THRESHOLD / 2.0,
        0.5,
    );
    let ready = hamacher_product(above_floor(hand[2], floor), at_handle);
    let theta = JointReading::of(s).joint;
    let pi = std::f64::consts::PI;
    let opened = 0.2 * f64::from(u8::from(theta < -pi / 90.0))
        + 0.8 * long_tail(pi / 2.0 + pi / 6.0 + theta, 0.5, pi / 3.0);
    let x_err = (s.obj[0] - e.target[0]).abs();
    let mut reward = 2.0 * hamacher_product(ready, grab) + 8.0 * opened;
    if x_err <= DOOR_SUCCESS_X {
        reward = 10.0;
    }
    let success = x_err <= DOOR_SUCCESS_X;
    MwEval::scored(reward, success).parts(x_err, dist3(s.tcp, s.obj), grab, opened)
}

/// Door-close: `3 · hand_in_place + 6 · in_place` (both Gaussian: the handle to the goal
/// with margin ‖door − goal‖, the TCP to the goal in (0, 0.0125) with margin ‖hand start −
/// handle‖ + 0.1), 10 within 0.05; success at a handle–goal distance ≤ 0.08.
pub fn door_close(s: &MwState, e: &MwEpisode) -> MwEval {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = tolerance(
        obj_to_target,
        (0.0, TARGET_RADIUS),
        dist3(e.obj_init, e.target),
        Sigmoid::Gaussian,
    );
    let hand_margin = dist3(e.hand_init, s.obj) + 0.1;
    let hand_in_place = tolerance(
        dist3(s.tcp, e.target),
        (0.0, 0.25 * TARGET_RADIUS),
        hand_margin,
        Sigmoid::Gaussian,
    );
    let mut reward = 3.0 * hand_in_place + 6.0 * in_place;
    if obj_to_target < TARGET_RADIUS {
        reward = 10.0;
    }
    let success = obj_to_target <= 0.08;
    let tcp_to_obj = dist3(s.obj, s.tcp);
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, hand_in_place, in_place)
}

/// The lock bar's travel that the door-lock rewards use as their press margin (m).
pub const LOCK_LENGTH: f64 = 0.1;

/// Door-lock and -unlock succeed within this of the goal (m, in z resp. x).
pub const LOCK_SUCCESS: f64 = 0.02;

/// Door-unlock's "shoulder" point relative to the hand (m).
pub const UNLOCK_SHOULDER_OFFSET: [f64; 3] = [0.0, 0.055, 0.07];

/// Door-lock's and -unlock's distance scale (the lock bar is long in x).
pub const LOCK_SCALE: [f64; 3] = [0.25, 1.0, 0.5];

/// Door-lock: `2 · H(max(opening, 0), near) + 8 · pressed`; near is a long tail of the
/// left pad's distance to the lock's site scaled by (0.25, 1, 0.5) in (0, 0.01), margin
/// that of the pad after the hand reset; pressed a long tail of the site's z distance to
/// the goal in (0, 0.005), margin 0.1. Success at a z distance ≤ 0.02.
pub fn door_lock(s: &MwState, e: &MwEpisode) -> MwEval {
    let tcp_to_obj = scaled_dist(s.obj, s.left_pad, LOCK_SCALE);
    let tcp_to_obj_init = scaled_dist(s.obj, e.init_left_pad, LOCK_SCALE);
    let obj_to_target = (e.target[2] - s.obj[2]).abs();
    let (near, pressed) = press_terms(
        tcp_to_obj,
        0.01,
        tcp_to_obj_init,
        obj_to_target,
        LOCK_LENGTH,
    );
    let reward = 2.0 * hamacher_product(s.gripper_opening.max(0.0), near) + 8.0 * pressed;
    let success = obj_to_target <= LOCK_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, near, pressed)
}

/// Door-unlock: `2 · ready + 8 · pushed`; ready is a long tail of the distance from the
/// hand's "shoulder" (hand + (0, 0.055, 0.07)) to the lock's site, scaled by (0.25, 1,
/// 0.5), in (0, 0.02), margin the same for the TCP and the lock at reset; pushed a long
/// tail of the site's x distance to the goal in (0, 0.005), margin 0.1. Success at an x
/// distance ≤ 0.02.
pub fn door_unlock(s: &MwState, e: &MwEpisode) -> MwEval {
    let (shoulder, shoulder_init) =
        shoulder_dist(s, e, UNLOCK_SHOULDER_OFFSET, e.obj_init, LOCK_SCALE);
    let obj_to_target = (e.target[0] - s.obj[0]).abs();
    let (ready, pushed) = press_terms(shoulder, 0.02, shoulder_init, obj_to_target, LOCK_LENGTH);
    let success = obj_to_target <= LOCK_SUCCESS;
    MwEval::scored(2.0 * ready + 8.0 * pushed, success).parts(
        obj_to_target,
        shoulder,
        ready,
        pushed,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, gauss, lt};

    #[test]
    fn door_open_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [-0.25, 0.45, 0.15],
            ..episode()
        };
        // Hand exactly at the grasp point (handle + (0, 0.03, −0.01)) with the door shut.
        let obj = [0.05, 0.8, 0.15];
        let s = MwState {
            hand: [0.05, 0.83, 0.14],
            obj,
            grip: 1.0,
            extra: JointReading { joint: 0.0 }.into_extra(),
            ..MwState::default()
        };
        let r = door_open(&s, &e);
        // ready = H(1, 1) = 1, grab = 1 → 2; opened: the angle term at 2π/3 from
        // (0, 0.5): d = (2π/3 − 0.5)/(π/3).
        let pi = std::f64::consts::PI;
        let d = (2.0 * pi / 3.0 - 0.5) / (pi / 3.0);
        let want = 2.0 + 8.0 * 0.8 * lt(d);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(!r.success);
        // Opened to 2π/3 − 0.25: 0.2 + 0.8 · tolerance(0.25) (inside (0, 0.5)) = 1.
        let open = MwState {
            extra: JointReading {
                joint: -(2.0 * pi / 3.0 - 0.25),
            }
            .into_extra(),
            ..s
        };
        let r = door_open(&open, &e);
        assert!((r.in_place - 1.0).abs() < TOL, "{r:?}");
        let done = MwState {
            obj: [-0.2, 0.5, 0.15],
            ..open
        };
        let r = door_open(&done, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn door_close_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.25, 0.7, 0.15],
            obj_init: [0.05, 0.9, 0.15],
            hand_init: [-0.5, 0.6, 0.2],
            ..episode()
        };
        // Handle 0.07 from the goal, TCP on the goal: 3 · 1 + 6 · gauss((0.07 − 0.05)/m).
        let s = MwState {
            obj: [0.25, 0.77, 0.15],
            tcp: [0.25, 0.7, 0.15],
            ..MwState::default()
        };
        let r = door_close(&s, &e);
        let m = dist3(e.obj_init, e.target);
        let want = 3.0 + 6.0 * gauss(0.02 / m);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success, "0.07 ≤ 0.08");
        let shut = MwState {
            obj: [0.25, 0.72, 0.15],
            ..s
        };
        assert_eq!(door_close(&shut, &e).reward, 10.0);
    }

    #[test]
    fn door_lock_pays_the_press_in_z_and_succeeds_within_two_cm() {
        let e = MwEpisode {
            target: [0.1, 0.686, 0.111],
            ..episode()
        };
        // The bar level, the left pad on its site, the gripper open: near = 1, H(1, 1) =
        // 1; pressed at d = (0.11 − 0.005)/0.1.
        let level = MwState {
            obj: [0.185, 0.686, 0.221],
            left_pad: [0.185, 0.686, 0.221],
            gripper_opening: 1.0,
            ..MwState::default()
        };
        let r = door_lock(&level, &e);
        let want = 2.0 + 8.0 * lt(0.105 / 0.1);
        assert!((r.reward - want).abs() < TOL, "{r:?} vs {want}");
        assert!(!r.success);
        // Turned down to 0.019 above the goal, gripper shut (no near term), the pad 0.4 m
        // off in x (scaled: 0.1; margin: the scaled offset from the pad at reset).
        let down = MwState {
            obj: [0.185, 0.686, 0.13],
            left_pad: [0.585, 0.686, 0.13],
            gripper_opening: 0.0,
            ..MwState::default()
        };
        let r = door_lock(&down, &e);
        assert!(r.success, "{r:?}");
        assert!((r.reward - 8.0 * lt(0.014 / 0.1)).abs() < TOL, "{r:?}");
        let margin =
            ((0.185f64 * 0.25).powi(2) + 0.066f64.powi(2) + (0.07f64 * 0.5).powi(2)).sqrt();
        assert!((r.tcp_to_obj - 0.1).abs() < TOL, "{r:?}");
        assert!(
            (r.grasp_reward - lt((0.1 - 0.01) / margin)).abs() < TOL,
            "{r:?}"
        );
        let miss = MwState {
            obj: [0.185, 0.686, 0.132],
            ..down
        };
        assert!(!door_lock(&miss, &e).success);
    }

    #[test]
    fn door_unlock_pays_the_shoulder_and_the_push_in_x() {
        let e = MwEpisode {
            target: [0.2, 0.686, 0.211],
            obj_init: [0.1, 0.726, 0.211],
            init_tcp: [0.0, 0.6, 0.2],
            ..episode()
        };
        // The shoulder (hand + (0, 0.055, 0.07)) on the lock's site: ready 1; the site
        // 0.1 from the goal in x.
        let obj = [0.1, 0.686, 0.121];
        let s = MwState {
            obj,
            hand: [0.1, 0.631, 0.051],
            ..MwState::default()
        };
        let r = door_unlock(&s, &e);
        let want = 2.0 + 8.0 * lt(0.095 / 0.1);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        // The hand 0.1 m lower: scaled distance 0.05, margin the scaled shoulder–lock
        // offset at reset (−0.1, −0.071, 0.059) ⊙ (0.25, 1, 0.5); the site 0.015 from the
        // goal: success.
        let s = MwState {
            obj: [0.185, 0.686, 0.2],
            hand: [0.185, 0.631, 0.03],
            ..MwState::default()
        };
        let r = door_unlock(&s, &e);
        let margin = (0.025f64.powi(2) + 0.071f64.powi(2) + 0.0295f64.powi(2)).sqrt();
        let want = 2.0 * lt((0.05 - 0.02) / margin) + 8.0 * lt(0.01 / 0.1);
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(r.success);
    }
}
