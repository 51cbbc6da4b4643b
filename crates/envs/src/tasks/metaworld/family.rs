//! What a family file provides for each of its tasks: [`Family`] (the constant
//! description, the reward, and the binding to a compiled model) and [`TaskModel`] (a
//! task bound to its model: its own element ids, its reset placement and its readings).

use super::ids::BaseIds;
use super::types::{EXTRA_DIM, MetaWorldTask, MwEpisode, MwEval, MwState, TaskSpec};
use crate::EnvError;
use crate::sim::Sim;

/// What a family of Meta-World tasks provides for each of its tasks.
pub trait Family: Sync {
    /// The family's tasks (the routing, [`MetaWorldTask::family`], reads this list).
    fn tasks(&self) -> &'static [MetaWorldTask];
    /// The constant description of one of the family's tasks.
    fn spec(&self, task: MetaWorldTask) -> TaskSpec;
    /// The reward and success of one of the family's tasks at state `s` of episode `e`.
    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval;
    /// One of the family's tasks bound to its compiled model: the family resolves the
    /// elements it reads and moves beyond the common ones in `base`.
    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        base: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError>;
}

/// A task bound to its model, built by [`Family::bind`]. The reset runs: `mj_resetData`,
/// [`Self::fixture`] (then `mj_forward`), the hand reset, [`Self::place`], `mj_forward`,
/// [`Self::placed`].
pub trait TaskModel: std::fmt::Debug + Send + Sync {
    /// The body placed before the hand reset (door, drawer, button box, ...) and its
    /// position for this context; `None` for tasks that move none.
    fn fixture(&self, _context: &[f64]) -> Option<(usize, [f64; 3])> {
        None
    }

    /// After the hand reset: places the task's objects from the context and sets the
    /// episode's goal and object start (`e` holds the hand-reset values).
    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError>;

    /// After the placement's forward pass: the episode values read off the placed model.
    fn placed(&self, _sim: &Sim, _base: &BaseIds, _context: &[f64], _e: &mut MwEpisode) {}

    /// The family's own readings at a step ([`MwState::extra`], the family documents the
    /// slots); zeros by default.
    fn read(&self, _sim: &Sim, _base: &BaseIds) -> [f64; EXTRA_DIM] {
        [0.0; EXTRA_DIM]
    }

    /// The object's joint as the environment reports it (hinge angle, slide travel); 0
    /// for tasks whose object is free or on two slides.
    fn object_joint(&self, _sim: &Sim, _base: &BaseIds) -> f64 {
        0.0
    }
}

/// A family's one-joint reading in [`MwState::extra`]: slot 0 the value of the joint its
/// reward reads. The doors: the object's hinge angle (rad; the door's for open and close,
/// the lock bar's for lock and unlock). Hammer: the nail's slide (m). Lever-pull: the
/// lever's hinge (rad).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointReading {
    /// The joint's value.
    pub joint: f64,
}

impl JointReading {
    /// The reading in a state.
    pub fn of(s: &MwState) -> Self {
        Self { joint: s.extra[0] }
    }

    /// The reading as a state's extra slots.
    pub fn into_extra(self) -> [f64; EXTRA_DIM] {
        let mut x = [0.0; EXTRA_DIM];
        x[0] = self.joint;
        x
    }
}
