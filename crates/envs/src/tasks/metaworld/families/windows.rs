//! The sliding window: open (along +x) and close (along −x): `metaworld_window_open`,
//! `metaworld_window_close`.
//!
//! The family's spec data, model binding and reset, reward and success; [`Windows`] is its [`Family`].

use super::prelude::*;

/// The family of [`MetaWorldTask::WindowOpen`], [`MetaWorldTask::WindowClose`].
#[derive(Clone, Copy, Debug)]
pub struct Windows;

impl Family for Windows {
    fn tasks(&self) -> &'static [MetaWorldTask] {
        &[MetaWorldTask::WindowOpen, MetaWorldTask::WindowClose]
    }

    fn spec(&self, task: MetaWorldTask) -> TaskSpec {
        use MetaWorldTask::*;
        let base = base_spec();
        match task {
            WindowOpen => TaskSpec {
                name: "metaworld_window_open",
                model_file: model_files::METAWORLD_WINDOW,
                hand_init: HAND_NEAR_F32,
                rand_low: &[-0.1, 0.7, 0.16],
                rand_high: &[0.1, 0.9, 0.16],
                obj_pos: PosSource::Site("handleOpenStart"),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::Named("window_slide"),
                ..base
            },
            WindowClose => TaskSpec {
                name: "metaworld_window_close",
                model_file: model_files::METAWORLD_WINDOW,
                hand_init: HAND_NEAR_F32,
                rand_low: &[0.0, 0.75, 0.2],
                rand_high: &[0.0, 0.9, 0.2],
                obj_pos: PosSource::Site("handleCloseStart"),
                obj_quat: QuatSource::Zero,
                obj_joint: JointRef::Named("window_slide"),
                ..base
            },
            other => unreachable!("{other:?} is not a windows task"),
        }
    }

    fn bind(
        &self,
        task: MetaWorldTask,
        sim: &Sim,
        _: &BaseIds,
    ) -> Result<Box<dyn TaskModel>, EnvError> {
        Ok(Box::new(WindowModel {
            task,
            window: sim.body_id("window")?,
        }))
    }

    fn evaluate(&self, task: MetaWorldTask, s: &MwState, e: &MwEpisode) -> MwEval {
        match task {
            MetaWorldTask::WindowOpen => window_open(s, e),
            MetaWorldTask::WindowClose => window_close(s, e),
            other => unreachable!("{other:?} is not a windows task"),
        }
    }
}

/// A window task bound to its model: the window's frame is the fixture, its slide the
/// object's joint.
#[derive(Debug)]
struct WindowModel {
    task: MetaWorldTask,
    window: usize,
}

impl TaskModel for WindowModel {
    fn fixture(&self, context: &[f64]) -> Option<(usize, [f64; 3])> {
        Some((self.window, c3(context, 0)))
    }

    fn place(
        &self,
        sim: &mut Sim,
        base: &BaseIds,
        context: &[f64],
        e: &mut MwEpisode,
    ) -> Result<(), EnvError> {
        e.obj_init = c3(context, 0);
        if self.task == MetaWorldTask::WindowOpen {
            e.target = add3(c3(context, 0), [0.2, 0.0, 0.0]);
            e.aux_init = base.obj_pos(sim);
            base.set_object_joint(sim, 0.0, false);
        } else {
            e.target = c3(context, 0);
            e.aux_init = add3(base.obj_pos(sim), [0.2, 0.0, 0.0]);
            // Open by 0.2 m.
            base.set_object_joint(sim, 0.2, false);
        }
        Ok(())
    }

    fn object_joint(&self, sim: &Sim, base: &BaseIds) -> f64 {
        base.object_joint(sim)
    }
}

/// Window-open: `10 · H(reach, in_place)` with the handle's x distance to the goal's for
/// in-place (margin |x₀ − x_goal| − 0.05 = 0.15) and the TCP–handle distance for reach;
/// success at an x distance ≤ 0.05.
pub fn window_open(s: &MwState, e: &MwEpisode) -> MwEval {
    window(s, e, e.obj_init, Sigmoid::LongTail)
}

/// The windows' `10 · H(reach, in_place)`: in place on the handle's x distance to the
/// goal's in (0, 0.05), margin from `handle_init`'s x beyond the radius; reach (with
/// `sigmoid`) on the TCP–handle distance in (0, 0.02), margin from the handle at reset
/// (`aux_init`) and the TCP then beyond the radius; success at an x distance ≤ 0.05.
fn window(s: &MwState, e: &MwEpisode, handle_init: [f64; 3], sigmoid: Sigmoid) -> MwEval {
    let target_to_obj = (s.obj[0] - e.target[0]).abs();
    let init = (handle_init[0] - e.target[0]).abs();
    let in_place = beyond_radius(target_to_obj, TARGET_RADIUS, init, Sigmoid::LongTail);
    const HANDLE_RADIUS: f64 = 0.02;
    let tcp_to_obj = dist3(s.obj, s.tcp);
    let tcp_to_obj_init = dist3(e.aux_init, e.init_tcp);
    let reach = beyond_radius(tcp_to_obj, HANDLE_RADIUS, tcp_to_obj_init, sigmoid);
    let reward = 10.0 * hamacher_product(reach, in_place);
    let success = target_to_obj <= TARGET_RADIUS;
    MwEval::scored(reward, success).parts(target_to_obj, tcp_to_obj, reach, in_place)
}

/// Window-close: `10 · H(reach, in_place)` as window-open, with the handle's position at
/// reset in both margins (`aux_init`) and a Gaussian reach; success at an x distance
/// ≤ 0.05.
pub fn window_close(s: &MwState, e: &MwEpisode) -> MwEval {
    window(s, e, e.aux_init, Sigmoid::Gaussian)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tasks::metaworld::families::test_util::{TOL, episode};

    #[test]
    fn window_open_uses_x_distances_only() {
        let e = MwEpisode {
            target: [0.2, 0.8, 0.16],
            obj_init: [0.0, 0.8, 0.16],
            aux_init: [-0.1, 0.7, 0.2],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let s = MwState {
            obj: [0.16, 0.9, 0.3],
            tcp: [0.16, 0.9, 0.3],
            ..MwState::default()
        };
        let r = window_open(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        let s = MwState {
            obj: [0.0, 0.8, 0.16],
            tcp: [0.0, 0.8, 0.16],
            ..MwState::default()
        };
        let r = window_open(&s, &e);
        // in place: d = (0.2 − 0.05)/0.15 = 1 → 0.1; reach 1 → H(1, 0.1) = 0.1.
        assert!((r.reward - 1.0).abs() < TOL, "{r:?}");
    }

    #[test]
    fn window_close_uses_the_initial_handle_for_its_margins() {
        let e = MwEpisode {
            target: [0.0, 0.8, 0.2],
            aux_init: [0.21, 0.7, 0.2],
            init_tcp: [0.0, 0.4, 0.2],
            ..episode()
        };
        let s = MwState {
            obj: [0.04, 0.7, 0.2],
            tcp: [0.04, 0.7, 0.2],
            ..MwState::default()
        };
        let r = window_close(&s, &e);
        assert!(r.success && (r.reward - 10.0).abs() < TOL, "{r:?}");
        // At the start: in place d = (0.21 − 0.05)/0.16 = 1 → 0.1; reach 1.
        let start = MwState {
            obj: [0.21, 0.7, 0.2],
            tcp: [0.21, 0.7, 0.2],
            ..MwState::default()
        };
        let r = window_close(&start, &e);
        assert!((r.reward - 1.0).abs() < 1e-9, "{r:?}");
        assert!(!r.success);
    }
}
