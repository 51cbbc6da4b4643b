//! Turning about a vertical axis: the faucet's handle (open, close) and the dial:
//! `metaworld_faucet_open`, `metaworld_faucet_close`, `metaworld_dial_turn`.
//!
//! The family's spec data, model binding and reset, reward and success; [`FaucetsDials`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::FaucetOpen`], [`MetaWorldTask::FaucetClose`],
/// [`MetaWorldTask::DialTurn`].
#[derive(Clone, Copy, Debug)]
pub struct FaucetsDials;

impl Family for FaucetsDials {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[
            MetaWorldTask::FaucetOpen,
            MetaWorldTask::FaucetClose,
            MetaWorldTask::DialTurn,
        ]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            FaucetOpen | FaucetClose => TaskSpec {
                name: if task == FaucetOpen {
                    "metaworld_faucet_open"
                } else {
                    "metaworld_faucet_close"
                },
                model_file: model_files::METAWORLD_FAUCET,
                hand_init: [0.0, 0.4, 0.2],
                mocap_low: FAUCET_HAND_LOW,
                goal_low: FAUCET_HAND_LOW,
                rand_low: if task == FaucetOpen {
                    &[-0.05, 0.8, 0.0]
                } else {
                    &[-0.1, 0.8, 0.0]
                },
                rand_high: if task == FaucetOpen {
                    &[0.05, 0.85, 0.0]
                } else {
                    &[0.1, 0.85, 0.0]
                },
                obj_pos: PosSource::SiteOffset(
                    if task == FaucetOpen {
                        "handleStartOpen"
                    } else {
                        "handleStartClose"
                    },
                    [0.0, 0.0, -0.01],
                ),
                obj_quat: QuatSource::BodyQuat("faucetBase"),
                obj_joint: JointRef::Named("knob_Joint_1"),
                ..base
            },
            DialTurn => TaskSpec {
                name: "metaworld_dial_turn",
                model_file: model_files::METAWORLD_DIAL,
                hand_init: HAND_MID_F32,
                rand_low: &[-0.1, 0.7, 0.0],
                rand_high: &[0.1, 0.8, 0.0],
                goal_low: [-0.1, 0.73, 0.0299],
                goal_high: [0.1, 0.83, 0.0301],
                obj_pos: PosSource::BodyRim("dial", DIAL_RADIUS),
                obj_quat: QuatSource::BodyQuat("dial"),
                obj_joint: JointRef::Named("knob_Joint_1"),
                ..base
            },
            other => unreachable!("{other:?} is not a faucets-dials task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        let base_body = if task == MetaWorldTask::DialTurn {
            "dial"
        } else {
            "faucetBase"
        };
        Ok(Box::new(KnobModel {
            task,
            fixture: sim.body_id(base_body)?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::FaucetOpen => faucet(s, e, [-0.04, 0.0, 0.03]),
            MetaWorldTask::FaucetClose => faucet(s, e, [0.0; 3]),
            MetaWorldTask::DialTurn => dial_turn(s, e),
            other => unreachable!("{other:?} is not a faucets-dials task"),
        }
    }
}

/// A faucet or dial task bound to its model: the faucet's base (or the dial) is the
/// fixture, the knob's hinge the object's joint (left at its reset value 0).
#[derive(Debug)]
struct KnobModel {
    task: MetaWorldTask,
    fixture: usize,
}

impl TaskModel for KnobModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.fixture, c3(context, 0)))
    }

    fn place(
        &self,
        _: &mut Sim,
        _: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        e.target = match self.task {
            MetaWorldTask::DialTurn => add3(c3(context, 0), [0.0, 0.03, 0.03]),
            // The handle points along −y at the reset; the goal on its turning side.
            task => {
                let side = if task == MetaWorldTask::FaucetOpen {
                    1.0
                } else {
                    -1.0
                };
                add3(c3(context, 0), [side * FAUCET_HANDLE_LENGTH, 0.0, 0.125])
            }
        };
        Ok(())
    }

    fn placed(&self, sim: &Sim, base: &BaseIds, _: &[f64], e: &mut MwEpisode) {
        if self.task == MetaWorldTask::DialTurn {
            e.aux_init = add3(base.obj_pos(sim), DIAL_PUSH_OFFSET);
        }
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
}

/// The dial's radius (m): the observed rim point's distance from its axis.
pub const DIAL_RADIUS: f64 = 0.05;

/// Where the reward wants the TCP relative to the dial's rim point (m).
pub const DIAL_PUSH_OFFSET: [f64; 3] = [0.05, 0.02, 0.09];

/// Dial-turn's in-place and success radius (m).
pub const DIAL_RADIUS_SUCCESS: f64 = 0.07;

/// Dial-turn: `10 · H(H(reach, grip), in_place)`; in place on the rim point's distance to
/// the goal in (0, 0.07), margin |‖push point at reset (`aux_init`) − goal‖ − 0.07|;
/// reach a Gaussian tolerance of the TCP's distance to the push point (rim point +
/// (0.05, 0.02, 0.09)) in (0, 0.005), margin from the TCP at reset; grip = the gripper
/// command clipped to [0, 1]. Success at ≤ 0.07.
pub fn dial_turn(s: &MwState, e: &MwEpisode) -> MwEval {
    let obj_to_target = dist3(s.obj, e.target);
    let in_place = beyond_radius(
        obj_to_target,
        DIAL_RADIUS_SUCCESS,
        dist3(e.aux_init, e.target),
        Sigmoid::LongTail,
    );
    let push = add3(s.obj, DIAL_PUSH_OFFSET);
    let tcp_to_obj = dist3(push, s.tcp);
    let reach = gripped_reach(s, tcp_to_obj, dist3(e.aux_init, e.init_tcp));
    let reward = 10.0 * hamacher_product(reach, in_place);
    let success = obj_to_target <= DIAL_RADIUS_SUCCESS;
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, reach, in_place)
}

/// The faucets' in-place and success radius (m).
pub const FAUCET_RADIUS: f64 = 0.07;

/// How far the faucet's goal lies beside the faucet's base (m): the handle's length.
pub const FAUCET_HANDLE_LENGTH: f64 = 0.175;

/// Faucet-open and -close: `2 · (2 · reach + 3 · in_place)`, 10 within 0.07 of the goal
/// (the success). The handle point is the observed one plus `offset` (open: (−0.04, 0,
/// 0.03), close: 0); in place has margin |‖base − goal‖ − 0.07|, reach is a Gaussian
/// tolerance of the TCP's distance in (0, 0.01), margin |‖base − init TCP‖ − 0.01|.
pub fn faucet(s: &MwState, e: &MwEpisode, offset: [f64; 3]) -> MwEval {
    let obj = add3(s.obj, offset);
    let obj_to_target = dist3(obj, e.target);
    let in_place = beyond_radius(
        obj_to_target,
        FAUCET_RADIUS,
        dist3(e.obj_init, e.target),
        Sigmoid::LongTail,
    );
    const REACH_RADIUS: f64 = 0.01;
    let tcp_to_obj = dist3(obj, s.tcp);
    let init = dist3(e.obj_init, e.init_tcp);
    let reach = beyond_radius(tcp_to_obj, REACH_RADIUS, init, Sigmoid::Gaussian);
    let success = obj_to_target <= FAUCET_RADIUS;
    let reward = if success {
        10.0
    } else {
        2.0 * (2.0 * reach + 3.0 * in_place)
    };
    MwEval::scored(reward, success).parts(obj_to_target, tcp_to_obj, reach, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::evaluate;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, gauss, lt};

    #[test]
    fn faucet_rewards_match_hand_values() {
        let open = MwEpisode {
            target: [0.175, 0.8, 0.125],
            obj_init: [0.0, 0.8, 0.0],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let m_in = (0.175f64.powi(2) + 0.125f64.powi(2)).sqrt() - 0.07;
        let m_reach = 0.2f64.sqrt() - 0.01;
        // Open: the handle point is the observed one + (−0.04, 0, 0.03); TCP on it.
        let s = MwState {
            obj: [0.1, 0.7, 0.114],
            tcp: [0.06, 0.7, 0.144],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::FaucetOpen, &s, &open);
        let d = (0.115f64.powi(2) + 0.1f64.powi(2) + 0.019f64.powi(2)).sqrt();
        let want = 2.0 * (2.0 + 3.0 * lt((d - 0.07) / m_in));
        assert!((r.obj_to_target - d).abs() < 1e-12, "{r:?}");
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
        let turned = MwState {
            obj: [0.2, 0.8, 0.1],
            ..s
        };
        let r = evaluate(MetaWorldTask::FaucetOpen, &turned, &open);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // Close: no offset; the TCP 0.02 from the handle: reach = gauss((0.02 − 0.01)/m).
        let close = MwEpisode {
            target: [-0.175, 0.8, 0.125],
            ..open
        };
        let s = MwState {
            obj: [-0.1, 0.75, 0.114],
            tcp: [-0.1, 0.73, 0.114],
            ..MwState::default()
        };
        let r = evaluate(MetaWorldTask::FaucetClose, &s, &close);
        let d = (0.075f64.powi(2) + 0.05f64.powi(2) + 0.011f64.powi(2)).sqrt();
        let want = 2.0 * (2.0 * gauss(0.01 / m_reach) + 3.0 * lt((d - 0.07) / m_in));
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }

    #[test]
    fn dial_turn_reward_matches_hand_values() {
        let e = MwEpisode {
            target: [0.0, 0.73, 0.03],
            aux_init: [0.05, 0.67, 0.09],
            init_tcp: [0.0, 0.6, 0.15],
            ..episode()
        };
        // Turned by 90°: the rim point ‖(0.05, −0.03, −0.03)‖ ≈ 0.0656 from the goal, TCP
        // at the push point, gripper closed: 10 · H(1, 1).
        let s = MwState {
            obj: [0.05, 0.7, 0.0],
            tcp: [0.1, 0.72, 0.09],
            grip: 1.0,
            ..MwState::default()
        };
        let r = dial_turn(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // At the start with half a grip: reach = H(1, 0.5) = 0.5, in place a long tail.
        let start = MwState {
            obj: [0.0, 0.65, 0.0],
            tcp: [0.05, 0.67, 0.09],
            grip: 0.5,
            ..MwState::default()
        };
        let r = dial_turn(&start, &e);
        let d = 0.0073f64.sqrt();
        let margin = 0.0097f64.sqrt() - 0.07;
        let in_place = lt((d - 0.07) / margin);
        let want = 10.0 * hamacher_product(0.5, in_place);
        assert!((r.grasp_reward - 0.5).abs() < TOL, "{r:?}");
        assert!((r.reward - want).abs() < 1e-9, "{r:?} vs {want}");
        assert!(!r.success);
    }
}
