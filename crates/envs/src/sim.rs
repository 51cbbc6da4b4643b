//! A thin layer over one `MjData`: name lookups with typed errors, frame-skipped control
//! steps with instability detection.
//!
//! A control step is `frame_skip` calls of `mj_step` with the control held; nothing is
//! recomputed afterwards (as in gymnasium's MuJoCo environments): body and site poses,
//! contacts and `qfrc_bias` read after a control step are those MuJoCo computed at the
//! start of the last substep, while `qpos`/`qvel` are post-integration.
//!
//! Instability: when MuJoCo meets a bad position, velocity or acceleration it warns and
//! resets the data itself (time back to 0). A reset clears the warning counters and then
//! re-counts that one warning, so a counter comparison alone can miss a second
//! instability; the simulated time going backwards cannot.

use std::sync::Arc;

use mujoco_rs::prelude::{MjData, MjModel, MjtObjBase, MjtState, MjtWarning};

use crate::EnvError;
use crate::assets;

/// One simulation: a shared model and this episode's data.
#[derive(Debug)]
pub struct Sim {
    data: MjData<Arc<MjModel>>,
    /// A second copy of the model for tasks that edit it per episode (see
    /// [`Sim::set_body_pos`]); `None` until the first edit.
    spare: Option<Arc<MjModel>>,
    model_file: &'static str,
    frame_skip: usize,
    timestep: f64,
    /// The record of what this simulation was given since [`Sim::start_trace`]; `None`
    /// (the default) records nothing.
    trace: Option<Box<SimTrace>>,
}

/// One input to the physics of a traced episode, in the order the task applied them.
#[derive(Clone, Debug, PartialEq)]
pub enum SimEvent {
    /// One `mj_step` with these controls and mocap poses (empty without mocap bodies).
    Step {
        /// `ctrl` (length `nu`).
        ctrl: Vec<f64>,
        /// `mocap_pos`, flattened.
        mocap_pos: Vec<f64>,
        /// `mocap_quat`, flattened.
        mocap_quat: Vec<f64>,
    },
    /// A state write between substeps (beer pong's ball pinned to the hand).
    SetState {
        /// First `qpos` index written.
        qpos_at: usize,
        /// The values written there.
        qpos: Vec<f64>,
        /// First `qvel` index written.
        qvel_at: usize,
        /// The values written there.
        qvel: Vec<f64>,
    },
    /// `mj_resetData` (after an unstable step).
    Reset,
}

/// What a traced episode gave the physics: the model as simulated (a task may have
/// edited it for the episode), the full integration state when the trace started, and
/// every substep's inputs. [`SimTrace::replay`] runs the same physics with bare
/// `mj_step` calls; its final `qpos` is bit-identical to the traced episode's
/// (`final_qpos`) when every input of the physics went through [`Sim`].
#[derive(Clone, Debug)]
pub struct SimTrace {
    /// A copy of the model at the start of the trace.
    pub model: Arc<MjModel>,
    /// `mj_getState(mjSTATE_INTEGRATION)` at the start of the trace.
    pub initial_state: Vec<f64>,
    /// The inputs, in order.
    pub events: Vec<SimEvent>,
    /// `qpos` when the trace was taken.
    pub final_qpos: Vec<f64>,
}

impl SimTrace {
    /// Substeps (`mj_step` calls) in the trace.
    pub fn substeps(&self) -> usize {
        self.events
            .iter()
            .filter(|e| matches!(e, SimEvent::Step { .. }))
            .count()
    }

    /// A data for [`SimTrace::replay_on`] over this trace's model.
    pub fn new_data(&self) -> Result<MjData<Arc<MjModel>>, EnvError> {
        MjData::try_new(self.model.clone()).map_err(|e| EnvError::ModelLoad {
            path: "traced model".into(),
            message: e.to_string(),
        })
    }

    /// Replays the trace on `data` (whose model must have this trace's sizes; it is
    /// swapped for the trace's model when it is another one): the initial state, then
    /// the inputs with bare `mj_step`. Returns the final `qpos` through `data`.
    pub fn replay_on(&self, data: &mut MjData<Arc<MjModel>>) -> Result<(), EnvError> {
        let failed = |message: String| EnvError::ModelLoad {
            path: "traced model".into(),
            message,
        };
        if !std::ptr::eq(data.model(), &*self.model) {
            data.try_swap_model(self.model.clone())
                .map_err(|e| failed(e.to_string()))?;
        }
        data.set_state(&self.initial_state, MjtState::mjSTATE_INTEGRATION as u32)
            .map_err(|e| failed(e.to_string()))?;
        for event in &self.events {
            match event {
                SimEvent::Step {
                    ctrl,
                    mocap_pos,
                    mocap_quat,
                } => {
                    data.ctrl_mut().copy_from_slice(ctrl);
                    if !mocap_pos.is_empty() {
                        data.mocap_pos_mut()
                            .as_flattened_mut()
                            .copy_from_slice(mocap_pos);
                        data.mocap_quat_mut()
                            .as_flattened_mut()
                            .copy_from_slice(mocap_quat);
                    }
                    data.step();
                }
                SimEvent::SetState {
                    qpos_at,
                    qpos,
                    qvel_at,
                    qvel,
                } => {
                    data.qpos_mut()[*qpos_at..qpos_at + qpos.len()].copy_from_slice(qpos);
                    data.qvel_mut()[*qvel_at..qvel_at + qvel.len()].copy_from_slice(qvel);
                }
                SimEvent::Reset => data.reset(),
            }
        }
        Ok(())
    }

    /// [`SimTrace::replay_on`] on a fresh data; the final `qpos`.
    pub fn replay(&self) -> Result<Vec<f64>, EnvError> {
        let mut data = self.new_data()?;
        self.replay_on(&mut data)?;
        Ok(data.qpos().to_vec())
    }
}

/// Sum of the warning counters that mean "the simulation was reset".
fn instability_count(data: &MjData<Arc<MjModel>>) -> i64 {
    let w = data.warning();
    [
        MjtWarning::mjWARN_BADQPOS,
        MjtWarning::mjWARN_BADQVEL,
        MjtWarning::mjWARN_BADQACC,
    ]
    .iter()
    .map(|&k| i64::from(w[k as usize].number))
    .sum()
}

impl Sim {
    /// Loads (or takes from the cache) the model file and makes a fresh data for it.
    pub fn new(model_file: &'static str, frame_skip: usize) -> Result<Self, EnvError> {
        let model = assets::load_model(model_file)?;
        Self::from_model(model, model_file, frame_skip)
    }

    /// A fresh data over an already loaded model.
    pub fn from_model(
        model: Arc<MjModel>,
        model_file: &'static str,
        frame_skip: usize,
    ) -> Result<Self, EnvError> {
        if frame_skip == 0 {
            return Err(EnvError::InvalidConfig {
                what: "frame_skip must be at least 1".into(),
            });
        }
        let timestep = model.opt().timestep;
        let data = MjData::try_new(model).map_err(|e| EnvError::ModelLoad {
            path: model_file.into(),
            message: e.to_string(),
        })?;
        Ok(Self {
            data,
            spare: None,
            model_file,
            frame_skip,
            timestep,
            trace: None,
        })
    }

    /// Starts recording every input of the physics from the current state on (see
    /// [`SimTrace`]); a trace already running is dropped. For benches and checks only:
    /// it allocates every substep.
    pub fn start_trace(&mut self) {
        let model = Arc::new(self.data.model().clone());
        let initial_state = self
            .data
            .state(MjtState::mjSTATE_INTEGRATION as u32)
            .into_vec();
        self.trace = Some(Box::new(SimTrace {
            model,
            initial_state,
            events: Vec::new(),
            final_qpos: Vec::new(),
        }));
    }

    /// Stops recording and returns the trace (with the current `qpos` as its final one).
    pub fn take_trace(&mut self) -> Option<SimTrace> {
        self.trace.take().map(|mut t| {
            t.final_qpos = self.data.qpos().to_vec();
            *t
        })
    }

    fn record_step(&mut self) {
        if let Some(t) = self.trace.as_mut() {
            let d = &self.data;
            t.events.push(SimEvent::Step {
                ctrl: d.ctrl().to_vec(),
                mocap_pos: d.mocap_pos().as_flattened().to_vec(),
                mocap_quat: d.mocap_quat().as_flattened().to_vec(),
            });
        }
    }

    /// Overwrites `qpos[qpos_at..]` and `qvel[qvel_at..]` between substeps (recorded
    /// when a trace runs).
    pub fn write_state(&mut self, qpos_at: usize, qpos: &[f64], qvel_at: usize, qvel: &[f64]) {
        self.data.qpos_mut()[qpos_at..qpos_at + qpos.len()].copy_from_slice(qpos);
        self.data.qvel_mut()[qvel_at..qvel_at + qvel.len()].copy_from_slice(qvel);
        if let Some(t) = self.trace.as_mut() {
            t.events.push(SimEvent::SetState {
                qpos_at,
                qpos: qpos.to_vec(),
                qvel_at,
                qvel: qvel.to_vec(),
            });
        }
    }

    /// The model.
    pub fn model(&self) -> &MjModel {
        self.data.model()
    }

    /// The data (read access).
    pub fn data(&self) -> &MjData<Arc<MjModel>> {
        &self.data
    }

    /// The data (write access: controls, state).
    pub fn data_mut(&mut self) -> &mut MjData<Arc<MjModel>> {
        &mut self.data
    }

    /// Model file this simulation was loaded from (relative to the asset folder).
    pub fn model_file(&self) -> &'static str {
        self.model_file
    }

    /// Seconds per control step: `frame_skip × timestep`.
    pub fn dt(&self) -> f64 {
        self.frame_skip as f64 * self.timestep
    }

    /// Substeps per control step.
    pub fn frame_skip(&self) -> usize {
        self.frame_skip
    }

    fn id(&self, kind: MjtObjBase, kind_name: &'static str, name: &str) -> Result<usize, EnvError> {
        self.model()
            .name_to_id(kind, name)
            .ok_or_else(|| EnvError::MissingElement {
                model: self.model_file.to_string(),
                kind: kind_name,
                name: name.to_string(),
            })
    }

    /// Index of a body.
    pub fn body_id(&self, name: &str) -> Result<usize, EnvError> {
        self.id(MjtObjBase::mjOBJ_BODY, "body", name)
    }

    /// Index of a site.
    pub fn site_id(&self, name: &str) -> Result<usize, EnvError> {
        self.id(MjtObjBase::mjOBJ_SITE, "site", name)
    }

    /// Index of a geom.
    pub fn geom_id(&self, name: &str) -> Result<usize, EnvError> {
        self.id(MjtObjBase::mjOBJ_GEOM, "geom", name)
    }

    /// Address in `qpos` of a joint.
    pub fn joint_qpos_adr(&self, name: &str) -> Result<usize, EnvError> {
        let id = self.id(MjtObjBase::mjOBJ_JOINT, "joint", name)?;
        Ok(self.model().jnt_qposadr()[id] as usize)
    }

    /// Fails unless the model has the given size (nq, nv, nu, ...), so a task never indexes
    /// past a model it was not written for.
    pub fn expect_size(
        &self,
        what: &'static str,
        expected: usize,
        got: usize,
    ) -> Result<(), EnvError> {
        if expected == got {
            Ok(())
        } else {
            Err(EnvError::ModelMismatch {
                model: self.model_file.to_string(),
                what,
                expected,
                got,
            })
        }
    }

    /// `mj_resetData`: the model's default state, time 0, warnings cleared.
    pub fn reset_data(&mut self) {
        self.data.reset();
        if let Some(t) = self.trace.as_mut() {
            t.events.push(SimEvent::Reset);
        }
    }

    /// `mj_forward`: recompute everything derived from the current state.
    pub fn forward(&mut self) {
        self.data.forward();
    }

    /// One control step: `frame_skip` calls of `mj_step` with the current control.
    /// Returns whether MuJoCo had to reset the simulation during it.
    pub fn step_frames(&mut self) -> bool {
        let before = instability_count(&self.data);
        let mut reset = false;
        for _ in 0..self.frame_skip {
            let t0 = self.data.time();
            if self.trace.is_some() {
                self.record_step();
            }
            self.data.step();
            // A reset sets time to 0 before the integrator adds one timestep.
            reset |= self.data.time() < t0 + 0.5 * self.timestep;
        }
        reset || instability_count(&self.data) != before
    }

    /// Moves a body relative to its parent (`body_pos`), e.g. beer pong's static cup.
    ///
    /// The model is shared between simulations and read-only, so the first call gives this
    /// simulation two private copies: the edit goes into the spare copy, which is then
    /// swapped in (`mj` data stays valid: the copies have identical sizes). Call
    /// [`Sim::forward`] afterwards to update the derived positions.
    pub fn set_body_pos(&mut self, body: usize, pos: [f64; 3]) -> Result<(), EnvError> {
        let mut spare = match self.spare.take() {
            Some(m) => m,
            None => Arc::new(self.data.model().clone()),
        };
        if Arc::get_mut(&mut spare).is_none() {
            // Still shared (the cached model swapped out by the first call): copy it once.
            spare = Arc::new((*spare).clone());
        }
        if let Some(m) = Arc::get_mut(&mut spare) {
            m.body_pos_mut()[body] = pos;
        }
        let old = self
            .data
            .try_swap_model(spare)
            .map_err(|e| EnvError::ModelLoad {
                path: self.model_file.into(),
                message: format!("swapping in the edited model: {e}"),
            })?;
        self.spare = Some(old);
        Ok(())
    }

    /// The model's position of a body relative to its parent (`body_pos`).
    pub fn model_body_pos(&self, body: usize) -> [f64; 3] {
        self.model().body_pos()[body]
    }

    /// One `mj_step` (one substep, whatever `frame_skip` says), for tasks that read
    /// contacts after every substep. Returns whether MuJoCo had to reset the simulation.
    pub fn substep(&mut self) -> bool {
        let before = instability_count(&self.data);
        let t0 = self.data.time();
        if self.trace.is_some() {
            self.record_step();
        }
        self.data.step();
        self.data.time() < t0 + 0.5 * self.timestep || instability_count(&self.data) != before
    }

    /// Position of a body (`xpos`).
    #[inline]
    pub fn body_pos(&self, id: usize) -> [f64; 3] {
        self.data.xpos()[id]
    }

    /// Orientation of a body (`xquat`, `[w, x, y, z]`).
    #[inline]
    pub fn body_quat(&self, id: usize) -> [f64; 4] {
        self.data.xquat()[id]
    }

    /// Centre of mass of a body (`xipos`).
    #[inline]
    pub fn body_com(&self, id: usize) -> [f64; 3] {
        self.data.xipos()[id]
    }

    /// Position of a site (`site_xpos`).
    #[inline]
    pub fn site_pos(&self, id: usize) -> [f64; 3] {
        self.data.site_xpos()[id]
    }

    /// Position of a geom (`geom_xpos`).
    #[inline]
    pub fn geom_pos(&self, id: usize) -> [f64; 3] {
        self.data.geom_xpos()[id]
    }

    /// Whether the current contact list holds a contact between geoms `a` and `b` (in
    /// either order).
    pub fn has_contact(&self, a: usize, b: usize) -> bool {
        let (a, b) = (a as i32, b as i32);
        self.data
            .contact()
            .iter()
            .any(|c| (c.geom1 == a && c.geom2 == b) || (c.geom1 == b && c.geom2 == a))
    }

    /// Whether every entry of `qpos` and `qvel` is finite.
    pub fn state_is_finite(&self) -> bool {
        self.data.qpos().iter().all(|x| x.is_finite())
            && self.data.qvel().iter().all(|x| x.is_finite())
    }
}
