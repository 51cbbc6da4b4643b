//! The Meta-World task families: one file per family owns its tasks' spec data (model,
//! hand start, reset box, bounds, observed object) and their reward and success, behind
//! [`Family`], and binds each task to its model ([`super::family::TaskModel`]: the
//! family's own element ids, reset placement and readings).
//! [`MetaWorldTask::family`](super::types::MetaWorldTask::family) picks a task's family
//! from the families' task lists.

pub mod assembly;
pub mod bins_shelf;
pub mod buttons;
pub mod coffee;
pub mod doors;
pub mod drawers;
pub mod faucets_dials;
pub mod hammer_lever;
pub mod handles;
pub mod pegs;
pub mod pick_place;
pub mod plates;
pub mod reach_push;
pub mod sticks;
pub mod sweep_soccer;
pub mod windows;

pub use super::family::Family;

/// What every family file reads: the shared shaping, the reward helpers, the task types,
/// the family traits and the base's ids and object helpers.
mod prelude {
    pub(super) use crate::EnvError;
    pub(super) use crate::assets::model_files;
    pub(super) use crate::math::dist3;
    pub(super) use crate::sim::Sim;
    pub(super) use crate::tasks::metaworld::family::{Family, JointReading, TaskModel};
    pub(super) use crate::tasks::metaworld::ids::{BaseIds, c3, slide_pair_adr};
    pub(super) use crate::tasks::metaworld::reward::*;
    pub(super) use crate::tasks::metaworld::shaping::*;
    pub(super) use crate::tasks::metaworld::types::{
        EXTRA_DIM, FAUCET_HAND_LOW, HAND_HIGH, HAND_MID_F32, HAND_NEAR_F32, JointRef,
        MetaWorldTask, MwEpisode, MwEval, MwState, PosSource, QuatSource, TaskSpec,
        WALL_PUCK_GOAL_AIR_HIGH, WALL_PUCK_GOAL_AIR_LOW, base_spec, put3, slot3,
    };
}

/// The reward tests' shared values.
#[cfg(test)]
pub(crate) mod test_util {
    use crate::tasks::metaworld::types::{MetaWorldTask, MwEpisode, MwEval, MwState};

    /// The task's reward and success through its family, as the environment asks.
    pub(crate) fn evaluate(task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        task.family().evaluate(task, s, e)
    }

    pub(crate) const TOL: f64 = 1e-12;

    /// long tail at normalised distance d.
    pub(crate) fn lt(d: f64) -> f64 {
        1.0 / (9.0 * d * d + 1.0)
    }

    pub(crate) fn episode() -> MwEpisode {
        MwEpisode {
            target: [0.0, 0.85, 0.2],
            obj_init: [0.0, 0.65, 0.02],
            init_tcp: [0.0, 0.6, 0.2],
            hand_init: [0.0, 0.6, 0.2],
            init_left_pad: [0.0, 0.62, 0.2],
            init_right_pad: [0.0, 0.58, 0.2],
            aux_init: [0.0, 0.0, 0.0],
            button_travel: 0.1,
        }
    }

    /// Gaussian sigmoid at normalised distance d.
    pub(crate) fn gauss(d: f64) -> f64 {
        (-0.5 * d * d * (-2.0 * 0.1f64.ln())).exp()
    }
}
