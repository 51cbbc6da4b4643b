//! The nut on the peg: lifting it off (disassemble) and putting it on (assembly):
//! `metaworld_disassemble`, `metaworld_assembly`.
//!
//! The family's spec data, model binding and reset, reward and success; [`NutAndPeg`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::Disassemble`], [`MetaWorldTask::Assembly`].
#[derive(Clone, Copy, Debug)]
pub struct NutAndPeg;

impl Family for NutAndPeg {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::Disassemble, MetaWorldTask::Assembly]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            Disassemble => TaskSpec {
                name: "metaworld_disassemble",
                model_file: model_files::METAWORLD_ASSEMBLY,
                hand_init: HAND_NEAR_F32,
                rand_low: &[0.0, 0.6, 0.025, -0.1, 0.6, 0.1699],
                rand_high: &[0.1, 0.75, 0.02501, 0.1, 0.75, 0.1701],
                goal_low: [-0.1, 0.6, 0.1749],
                goal_high: [0.1, 0.75, 0.1751],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("RoundNut-8"),
                obj_quat: QuatSource::BodyQuat("RoundNut"),
                obj_joint: JointRef::OfBody("RoundNut"),
                ..base
            },
            Assembly => TaskSpec {
                name: "metaworld_assembly",
                model_file: model_files::METAWORLD_ASSEMBLY,
                hand_init: HAND_MID_F32,
                rand_low: &[0.0, 0.6, 0.02, -0.1, 0.75, 0.1],
                rand_high: &[0.0, 0.6, 0.02, 0.1, 0.85, 0.1],
                goal_low: [-0.1, 0.75, 0.1],
                goal_high: [0.1, 0.85, 0.1],
                min_xy_separation: 0.1,
                obj_pos: PosSource::Site("RoundNut-8"),
                obj_quat: QuatSource::BodyQuat("RoundNut"),
                obj_joint: JointRef::OfBody("RoundNut"),
                ..base
            },
            other => unreachable!("{other:?} is not a assembly task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(NutModel {
            task,
            peg: sim.body_id("peg")?,
            centre: sim.site_id("RoundNut")?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::Disassemble => disassemble(s, e),
            MetaWorldTask::Assembly => assembly(s, e),
            other => unreachable!("{other:?} is not a assembly task"),
        }
    }
}

/// The nut tasks' readings in [`MwState::extra`]: slots 0..3 the nut's centre (site
/// `RoundNut`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct NutReadings {
    /// The nut's centre (m).
    pub centre: [f64; 3],
}

impl NutReadings {
    /// The readings in a state.
    pub fn of(s: &MwState) -> Self {
        Self {
            centre: slot3(&s.extra, 0),
        }
    }

    /// The readings as a state's extra slots.
    pub fn into_extra(self) -> [f64; EXTRA_DIM] {
        let mut x = [0.0; EXTRA_DIM];
        put3(&mut x, 0, self.centre);
        x
    }
}

/// A nut task bound to its model: the nut is the free object, the peg the fixture.
#[derive(Debug)]
struct NutModel {
    task: MetaWorldTask,
    peg: usize,
    centre: usize,
}

impl TaskModel for NutModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        // The peg under the nut (disassemble) or under the goal (assembly).
        let pos = if self.task == MetaWorldTask::Disassemble {
            add3(c3(context, 0), [0.0, 0.0, 0.03])
        } else {
            add3(c3(context, 3), [0.0, 0.0, -0.05])
        };
        Some((self.peg, pos))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        // The nut at the context (its orientation as it is); disassemble's goal 0.15 m
        // above the nut's start (the context's goal part only separates the two),
        // assembly's the peg's top.
        e.obj_init = c3(context, 0);
        e.target = if self.task == MetaWorldTask::Disassemble {
            add3(c3(context, 0), [0.0, 0.0, 0.15])
        } else {
            c3(context, 3)
        };
        base.place_free_object(sim, e.obj_init);
        Ok(())
    }

    fn read(&self, sim: &Sim, _: &BaseIds) -> [f64; EXTRA_DIM] {
        NutReadings {
            centre: sim.site_pos(self.centre),
        }
        .into_extra()
    }
}

/// The nut's handle length the caging threshold uses (m): within half of it in x the
/// handle point takes the hand's x.
pub const WRENCH_HANDLE_LENGTH: f64 = 0.02;

/// The nut's upright quaternion (w x y z): turned by 90° about z, as the model places it.
pub const NUT_UPRIGHT_QUAT: [f64; 4] = [0.707, 0.0, 0.0, 0.707];

/// The nut tasks' shared parts: the caging reward of the handle point (x snapped to the
/// hand's within half the handle length) and the upright factor max(1 − ‖q − (0.707, 0,
/// 0, 0.707)‖ / 0.4, 0).
fn nut_grab_and_upright(s: &MwState, e: &MwEpisode, density: CagingDensity) -> (f64, f64) {
    let (grab, _) = handle_caging(s, e, WRENCH_HANDLE_LENGTH, density);
    (grab, upright(s.obj_quat, NUT_UPRIGHT_QUAT, 0.4))
}

/// Disassemble: `(2 · caging + 6 · in_place) · upright` (caging high density, object
/// radius 0.015, pad threshold 0.02, xz threshold 0.01, of the handle's end); in place =
/// 0.1 once the nut's centre is above 0.02 plus 0.9 · long tail of its distance to the
/// goal + (0, 0, 0.1) in (0, 0.02), margin 0.2. Success (and 10) once the handle's end is
/// above the goal's height (0.15 above the nut's start).
pub fn disassemble(s: &MwState, e: &MwEpisode) -> MwEval {
    let (grab, upright) = nut_grab_and_upright(s, e, CagingDensity::High);
    let center = NutReadings::of(s).centre;
    let to_goal = dist3(add3(e.target, [0.0, 0.0, 0.1]), center);
    let in_place = lifted_in_place(center[2] > 0.02, to_goal, 0.2);
    let success = s.obj[2] > e.target[2];
    let reward = if success {
        10.0
    } else {
        (2.0 * grab + 6.0 * in_place) * upright
    };
    let obj_to_target = (e.target[2] - s.obj[2]).max(0.0);
    MwEval::scored(reward, success).parts(obj_to_target, dist3(s.tcp, s.obj), grab, in_place)
}

/// Assembly: `(2 · caging + 6 · in_place) · upright` (caging medium density, otherwise as
/// disassemble), 10 on success: the nut's centre within 0.02 of the peg's top (the goal)
/// in xy and below it. In place = 0.1 once lifted (centre above 0.02, or aligned) plus 0.9
/// · long tail of ‖(xy offset, height error) ⊙ (1, 1, 3)‖ in (0, 0.02), margin 0.4, where
/// the wanted height is a funnel round the peg: 0 within 0.01 (0.02 once aligned and
/// below the top) of the peg's axis, 0.02 ln(r − that) + 0.2 outside.
pub fn assembly(s: &MwState, e: &MwEpisode) -> MwEval {
    let (grab, upright) = nut_grab_and_upright(s, e, CagingDensity::Medium);
    let center = NutReadings::of(s).centre;
    let err = [
        e.target[0] - center[0],
        e.target[1] - center[1],
        e.target[2] - center[2],
    ];
    let radius = (err[0] * err[0] + err[1] * err[1]).sqrt();
    let success = radius < 0.02 && err[2] > 0.0;
    let threshold = if success { 0.02 } else { 0.01 };
    let height = if radius > threshold {
        0.02 * (radius - threshold).ln() + 0.2
    } else {
        0.0
    };
    let scaled = (err[0].powi(2) + err[1].powi(2) + (3.0 * (height - center[2])).powi(2)).sqrt();
    let lifted = center[2] > 0.02 || radius < threshold;
    let in_place = lifted_in_place(lifted, scaled, 0.4);
    let reward = if success {
        10.0
    } else {
        (2.0 * grab + 6.0 * in_place) * upright
    };
    MwEval::scored(reward, success).parts(radius, dist3(s.tcp, s.obj), grab, in_place)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode, lt};

    #[test]
    fn disassemble_succeeds_once_the_handle_is_above_the_goal() {
        let e = MwEpisode {
            target: [0.05, 0.7, 0.175],
            obj_init: [0.05, 0.7, 0.025],
            ..episode()
        };
        let upright = [0.707, 0.0, 0.0, 0.707];
        // The centre at goal + (0, 0, 0.1): in place 0.1 + 0.9; the handle's end just
        // below the goal's height: no success.
        let s = MwState {
            obj: [0.18, 0.7, 0.17],
            extra: NutReadings {
                centre: [0.05, 0.7, 0.275],
            }
            .into_extra(),
            obj_quat: upright,
            hand: [0.5, 0.7, 0.3],
            ..MwState::default()
        };
        let r = disassemble(&s, &e);
        assert!((r.in_place - 1.0).abs() < TOL, "{r:?}");
        assert!((r.reward - (2.0 * r.grasp_reward + 6.0)).abs() < TOL && !r.success);
        // Not turned as the model places it (identity): upright 0.
        let turned = MwState {
            obj_quat: [1.0, 0.0, 0.0, 0.0],
            ..s
        };
        assert_eq!(disassemble(&turned, &e).reward, 0.0);
        // On the table under the goal: 0.9 · long tail of (0.265 − 0.02)/0.2 only.
        let down = MwState {
            extra: NutReadings {
                centre: [0.05, 0.7, 0.01],
            }
            .into_extra(),
            ..s
        };
        let r = disassemble(&down, &e);
        assert!((r.in_place - 0.9 * lt(0.245 / 0.2)).abs() < 1e-9, "{r:?}");
        let off = MwState {
            obj: [0.18, 0.7, 0.18],
            ..s
        };
        let r = disassemble(&off, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
    }

    #[test]
    fn assembly_funnels_the_nut_onto_the_peg() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.1],
            obj_init: [0.0, 0.6, 0.02],
            ..episode()
        };
        let upright = [0.707, 0.0, 0.0, 0.707];
        // Centre 0.01 off the peg's axis, below its top: success.
        let on = MwState {
            extra: NutReadings {
                centre: [0.01, 0.8, 0.09],
            }
            .into_extra(),
            obj: [0.14, 0.8, 0.09],
            obj_quat: upright,
            hand: [0.5, 0.8, 0.3],
            ..MwState::default()
        };
        let r = assembly(&on, &e);
        assert!(r.success && r.reward == 10.0, "{r:?}");
        // 0.05 off the axis at 0.15: the funnel wants 0.02 ln(0.04) + 0.2.
        let side = MwState {
            extra: NutReadings {
                centre: [0.05, 0.8, 0.15],
            }
            .into_extra(),
            ..on
        };
        let r = assembly(&side, &e);
        let height = 0.02 * 0.04f64.ln() + 0.2;
        let scaled = (0.05f64.powi(2) + (3.0 * (height - 0.15)).powi(2)).sqrt();
        let in_place = 0.1 + 0.9 * lt((scaled - 0.02) / 0.4);
        assert!((r.in_place - in_place).abs() < 1e-9, "{r:?}");
        let want = 2.0 * r.grasp_reward + 6.0 * in_place;
        assert!((r.reward - want).abs() < 1e-9 && !r.success, "{r:?}");
        // Over the axis but above the top: no success, the funnel's floor 0.
        let above = MwState {
            extra: NutReadings {
                centre: [0.005, 0.8, 0.12],
            }
            .into_extra(),
            ..on
        };
        let r = assembly(&above, &e);
        let scaled = (0.005f64.powi(2) + 0.36f64.powi(2)).sqrt();
        assert!(!r.success, "{r:?}");
        assert!((r.in_place - 0.1 - 0.9 * lt((scaled - 0.02) / 0.4)).abs() < 1e-9);
    }
}
