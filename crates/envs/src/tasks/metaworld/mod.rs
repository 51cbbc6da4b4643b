//! Meta-World ML1 (Table 3): a Sawyer arm moved by a mocap body, on the models of the
//! `metaworld==3.1.1` package, one family type ([`MetaWorld`]) parametrised by a task
//! description ([`MetaWorldTask`] → [`TaskSpec`], data) and pure reward functions
//! (one file per task family in [`families`], the
//! shared terms in [`shaping`] and [`reward`]).
//!
//! - Step: action `a ∈ [−1, 1]⁴` (clipped); mocap position `+= a[0..3] / 100`, clipped to
//!   the task's mocap bounds; mocap quaternion fixed at (1, 0, 1, 0); gripper controls
//!   `(a₃, −a₃)`; frame skip 5 at timestep 0.0025 → dt 0.0125 s; 500 steps (6.25 s),
//!   truncated, never terminated. After the substeps MuJoCo's kinematics are recomputed
//!   (`mj_kinematics`: the positions `mj_forward` would give, which the reference reads).
//! - Unstable simulation (MuJoCo reset itself, or a non-finite state): the step returns
//!   the last stable observation, reward 0, no success, and the episode ends (truncated).
//! - Model: the mocap weld's `eq_data` row has 12 entries in MuJoCo 3.17 (11 in the
//!   MuJoCo the package pins); the first 11 are set to anchor (0, 0, 0), relative
//!   position (0, 0, 0), relative quaternion (−1, 0, 0, 0), torque scale 5 — without it
//!   the hand does not follow the mocap. The model parameters are constant, so this is
//!   done once when the model is compiled (through MuJoCo's model-editing API), which
//!   equals writing them at every reset.
//! - Reset: `mj_resetData`; the task's fixtures placed (body positions of door, drawer,
//!   button box, window, hole box); 50 times the mocap set to the hand start and 5
//!   substeps with the gripper open (controls (−1, 1)); the initial TCP recorded (the
//!   midpoint of the sites `rightEndEffector` and `leftEndEffector`); then the task's
//!   objects placed from the context (the random vector, drawn from the episode's own
//!   generator, [`crate::rng::context_rng`]).
//! - Observation (39): the current frame (18), the previous frame (18, equal to the
//!   current at reset), the goal (3). A frame: the `hand` body's position, the gripper
//!   opening `‖rightclaw − leftclaw‖ / 0.1` clipped to [0, 1], then the object block (14):
//!   position (3) and quaternion (4, x y z w), zero-padded. Clipped to the hand bounds
//!   (hand), [−1, 1] (gripper) and the task's goal bounds (goal).
//! - Black-box: ProMP over (100 × mocap position, gripper), 5 + 1 zero-start basis
//!   functions, action = (x_d − x, g_d) ([`EpisodicTask::track`] overridden).

pub mod families;
pub mod family;
pub mod ids;
mod load;
pub mod reward;
pub mod shaping;
pub mod tasks;
pub mod types;

use serde::{Deserialize, Serialize};

use crate::api::StepSpec;
use crate::blackbox::BlackBoxConfig;
use crate::env::{Env, EpisodicTask, PdGains, Step, StepInfo, check_finite, check_len};
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};
use family::TaskModel;
use ids::{BaseIds, quat_of, resolve};

pub use ids::mat_to_quat_xyzw;
pub use load::{WELD_EQ_DATA, load_fixed_model};

pub use families::doors::{DOOR_CLOSE_START_ANGLE, UNLOCK_START_ANGLE};
pub use tasks::{
    EXTRA_DIM, JointRef, MetaWorldTask, MwEpisode, MwEval, MwState, PosSource, QuatSource, TaskSpec,
};

/// Control steps per episode.
pub const MAX_STEPS: usize = 500;
/// MuJoCo substeps per control step.
pub const FRAME_SKIP: usize = 5;
/// The models' timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.0025;
/// Observation length: current frame, previous frame, goal.
pub const OBS_DIM: usize = 39;
/// Length of one observation frame.
pub const FRAME_DIM: usize = 18;
/// Action length: xyz displacement and gripper command.
pub const ACT_DIM: usize = 4;
/// Metres of mocap displacement per unit of action.
pub const ACTION_SCALE: f64 = 0.01;
/// The fixed mocap orientation (w x y z).
pub const MOCAP_QUAT: [f64; 4] = [1.0, 0.0, 1.0, 0.0];
/// Hand-reset iterations (each `FRAME_SKIP` substeps).
pub const HAND_RESET_STEPS: usize = 50;
/// Lower bound of the observed hand position (m).
pub const HAND_OBS_LOW: [f64; 3] = [-0.525, 0.348, -0.0525];
/// Upper bound of the observed hand position (m).
pub const HAND_OBS_HIGH: [f64; 3] = [0.525, 1.025, 0.7];
/// The gripper opening is the claw distance divided by this (m).
pub const GRIPPER_NORM: f64 = 0.1;
/// Longest random vector (context) of the tasks here.
pub const MAX_CONTEXT_DIM: usize = 6;

/// Configuration of a Meta-World task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetaWorldConfig {
    /// Which task. (The black-box form's weight scale is the primitive's own
    /// `weight_scale`, in the black-box settings; Table 3's rows set it.)
    pub task: MetaWorldTask,
}

impl Default for MetaWorldConfig {
    fn default() -> Self {
        Self::new(MetaWorldTask::default())
    }
}

impl MetaWorldConfig {
    /// The default configuration of a task.
    pub fn new(task: MetaWorldTask) -> Self {
        Self { task }
    }
}

/// What a Meta-World step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct MetaWorldInfo {
    /// The task's reward terms and success.
    pub eval: MwEval,
    /// MuJoCo reset the simulation (or the state became non-finite) during this step.
    pub unstable: bool,
    /// Control steps taken in this episode.
    pub num_steps: usize,
}

impl StepInfo for MetaWorldInfo {
    fn success(&self) -> bool {
        self.eval.success && !self.unstable
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("obj_to_target", self.eval.obj_to_target));
        out.push(("tcp_to_obj", self.eval.tcp_to_obj));
        out.push(("grasp_reward", self.eval.grasp_reward));
        out.push(("in_place", self.eval.in_place));
    }
}

/// A Meta-World task (step-based and episodic side).
#[derive(Debug)]
pub struct MetaWorld {
    config: MetaWorldConfig,
    task: MetaWorldTask,
    tspec: TaskSpec,
    spec: StepSpec,
    sim: Sim,
    ids: BaseIds,
    model: Box<dyn TaskModel>,
    seeds: SeedStream,
    context: Vec<f64>,
    episode: MwEpisode,
    prev_frame: [f64; FRAME_DIM],
    last_obs: [f64; OBS_DIM],
    steps: usize,
    running: bool,
}

impl MetaWorld {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The configuration.
    pub fn config(&self) -> &MetaWorldConfig {
        &self.config
    }

    /// The task.
    pub fn task(&self) -> MetaWorldTask {
        self.task
    }

    /// The quantities fixed at this episode's reset (goal, initial object and TCP).
    pub fn episode(&self) -> &MwEpisode {
        &self.episode
    }

    /// The goal of the running episode (m).
    pub fn goal(&self) -> [f64; 3] {
        self.episode.target
    }

    /// The mocap body's position now (m).
    pub fn mocap_pos(&self) -> [f64; 3] {
        self.sim.data().mocap_pos()[self.ids.mocap]
    }

    /// The tool centre point now (m).
    pub fn tcp(&self) -> [f64; 3] {
        self.ids.tcp(&self.sim)
    }

    /// The object's joint now (door hinge angle, drawer slide, button travel, window
    /// slide, handle travel, ...; the task's family says which); 0 for tasks whose object
    /// is free or on two slides.
    pub fn object_joint(&self) -> f64 {
        self.model.object_joint(&self.sim, &self.ids)
    }

    fn obj_quat(&self) -> [f64; 4] {
        quat_of(&self.sim, self.ids.obj_quat)
    }

    /// The current frame (18), clipped to the observation bounds.
    fn frame(&self) -> [f64; FRAME_DIM] {
        let mut f = [0.0; FRAME_DIM];
        let hand = self.sim.body_pos(self.ids.hand);
        for k in 0..3 {
            f[k] = hand[k].clamp(HAND_OBS_LOW[k], HAND_OBS_HIGH[k]);
        }
        let r = self.sim.body_pos(self.ids.right_claw);
        let l = self.sim.body_pos(self.ids.left_claw);
        f[3] = (crate::math::dist3(r, l) / GRIPPER_NORM).clamp(0.0, 1.0);
        f[4..7].copy_from_slice(&self.ids.obj_pos(&self.sim));
        f[7..11].copy_from_slice(&self.obj_quat());
        if let Some(second) = self.ids.obj2_pos {
            f[11..14].copy_from_slice(&self.ids.resolved_pos(&self.sim, second));
        }
        if let Some(q) = self.ids.obj2_quat {
            f[14..18].copy_from_slice(&quat_of(&self.sim, q));
        }
        f
    }

    fn write_obs(&mut self, frame: &[f64; FRAME_DIM], obs: &mut [f64]) {
        obs[..FRAME_DIM].copy_from_slice(frame);
        obs[FRAME_DIM..2 * FRAME_DIM].copy_from_slice(&self.prev_frame);
        for k in 0..3 {
            obs[2 * FRAME_DIM + k] =
                self.episode.target[k].clamp(self.tspec.goal_low[k], self.tspec.goal_high[k]);
        }
        self.prev_frame = *frame;
        self.last_obs.copy_from_slice(obs);
    }

    /// What the reward reads now, with the gripper command `grip`.
    fn state(&self, frame: &[f64; FRAME_DIM], grip: f64) -> MwState {
        let (left_pad, right_pad) = self.ids.pads(&self.sim);
        MwState {
            hand: [frame[0], frame[1], frame[2]],
            gripper_opening: frame[3],
            obj: [frame[4], frame[5], frame[6]],
            obj_quat: [frame[7], frame[8], frame[9], frame[10]],
            obj2: [frame[11], frame[12], frame[13]],
            tcp: self.tcp(),
            left_pad,
            right_pad,
            grip,
            extra: self.model.read(&self.sim, &self.ids),
        }
    }

    fn set_mocap(&mut self, pos: [f64; 3]) {
        let m = self.ids.mocap;
        let d = self.sim.data_mut();
        d.mocap_pos_mut()[m] = pos;
        d.mocap_quat_mut()[m] = MOCAP_QUAT;
    }

    /// The hand reset: 50 × (mocap to the hand start, 5 substeps with the gripper open).
    fn reset_hand(&mut self) -> Result<(), EnvError> {
        let hand_init = self.tspec.hand_init;
        for _ in 0..HAND_RESET_STEPS {
            self.set_mocap(hand_init);
            self.sim.data_mut().ctrl_mut().copy_from_slice(&[-1.0, 1.0]);
            if self.sim.step_frames() {
                return Err(EnvError::InvalidConfig {
                    what: format!("{}: the hand reset became unstable", self.tspec.name),
                });
            }
        }
        self.sim.data_mut().kinematics();
        Ok(())
    }
}

/// Draws a task's random vector uniformly in its reset box, resampling while the xy
/// distance of its two halves is below the task's separation.
pub fn sample_random_vector(tspec: &TaskSpec, rng: &mut TaskRng, out: &mut [f64]) {
    loop {
        for (k, o) in out.iter_mut().enumerate() {
            *o = uniform(rng, tspec.rand_low[k], tspec.rand_high[k]);
        }
        if tspec.min_xy_separation <= 0.0 || out.len() < 6 {
            return;
        }
        let d = ((out[0] - out[3]).powi(2) + (out[1] - out[4]).powi(2)).sqrt();
        if d >= tspec.min_xy_separation {
            return;
        }
    }
}

impl Env for MetaWorld {
    type Config = MetaWorldConfig;
    type Info = MetaWorldInfo;

    fn new(config: &MetaWorldConfig, seed: u64) -> Result<Self, EnvError> {
        let task = config.task;
        let tspec = task.spec();
        let model = load_fixed_model(tspec.model_file)?;
        let sim = Sim::from_model(model, tspec.model_file, FRAME_SKIP)?;
        sim.expect_size("nu", 2, sim.model().nu() as usize)?;
        if sim.model().opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "{} timestep {} is not {TIMESTEP}",
                    tspec.model_file,
                    sim.model().opt().timestep
                ),
            });
        }
        let ids = resolve(&sim, &tspec)?;
        let model = task.family().bind(task, &sim, &ids)?;
        let spec = StepSpec {
            name: tspec.name.to_string(),
            obs_dim: OBS_DIM,
            act_dim: ACT_DIM,
            max_steps: MAX_STEPS,
            dt: sim.dt(),
        };
        Ok(Self {
            config: config.clone(),
            task,
            spec,
            sim,
            ids,
            model,
            seeds: SeedStream::new(seed),
            context: vec![0.0; tspec.rand_low.len()],
            tspec,
            episode: MwEpisode::default(),
            prev_frame: [0.0; FRAME_DIM],
            last_obs: [0.0; OBS_DIM],
            steps: 0,
            running: false,
        })
    }

    fn spec(&self) -> &StepSpec {
        &self.spec
    }

    fn context_dim(&self) -> usize {
        self.tspec.rand_low.len()
    }

    fn seed_stream(&mut self) -> &mut SeedStream {
        &mut self.seeds
    }

    fn sample_context(&self, rng: &mut TaskRng, context: &mut [f64]) {
        sample_random_vector(&self.tspec, rng, context);
    }

    fn reset_with_context(
        &mut self,
        context: &[f64],
        _episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError> {
        let n = self.context_dim();
        check_len("meta-world context", n, context.len())?;
        check_finite("meta-world context", context)?;
        check_len("meta-world observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        self.sim.reset_data();
        // Fixtures first, so the hand reset already sees them where they belong.
        if let Some((body, pos)) = self.model.fixture(context) {
            self.sim.set_body_pos(body, pos)?;
            self.sim.forward();
        }
        self.reset_hand()?;
        let (init_left_pad, init_right_pad) = self.ids.pads(&self.sim);
        let mut e = MwEpisode {
            init_tcp: self.tcp(),
            hand_init: self.tspec.hand_init,
            init_left_pad,
            init_right_pad,
            ..MwEpisode::default()
        };
        self.model
            .place(&mut self.sim, &self.ids, context, &mut e)?;
        self.sim.forward();
        self.model.placed(&self.sim, &self.ids, context, &mut e);
        self.episode = e;
        let frame = self.frame();
        self.prev_frame = frame;
        self.write_obs(&frame, obs);
        self.steps = 0;
        self.running = true;
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<MetaWorldInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("meta-world action", ACT_DIM, action.len())?;
        check_finite("meta-world action", action)?;
        check_len("meta-world observation", OBS_DIM, obs.len())?;
        let a = [0, 1, 2, 3].map(|k| action[k].clamp(-1.0, 1.0));
        let mut target = self.mocap_pos();
        for k in 0..3 {
            target[k] = (target[k] + a[k] * ACTION_SCALE)
                .clamp(self.tspec.mocap_low[k], self.tspec.mocap_high[k]);
        }
        self.set_mocap(target);
        self.sim
            .data_mut()
            .ctrl_mut()
            .copy_from_slice(&[a[3], -a[3]]);
        let unstable = self.sim.step_frames() || !self.sim.state_is_finite();
        self.steps += 1;
        let last = self.steps >= MAX_STEPS;
        if unstable {
            self.running = false;
            obs.copy_from_slice(&self.last_obs);
            return Ok(Step {
                reward: 0.0,
                terminated: false,
                truncated: true,
                info: MetaWorldInfo {
                    eval: MwEval::default(),
                    unstable: true,
                    num_steps: self.steps,
                },
            });
        }
        self.sim.data_mut().kinematics();
        let frame = self.frame();
        self.write_obs(&frame, obs);
        let eval = tasks::evaluate(self.task, &self.state(&frame, a[3]), &self.episode);
        if last {
            self.running = false;
        }
        Ok(Step {
            reward: if eval.reward.is_finite() {
                eval.reward
            } else {
                0.0
            },
            terminated: false,
            truncated: last,
            info: MetaWorldInfo {
                eval,
                unstable: false,
                num_steps: self.steps,
            },
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

impl EpisodicTask for MetaWorld {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP over the mocap position in centimetres and the gripper: 5 learned + 1
    /// zero-start basis functions per degree of freedom (20 parameters), bandwidth 3,
    /// linear phase, duration 6.25 s, weight scale 1 (Table 3's rows set 10). The PD
    /// gains are not used (the controller is the end-effector delta of [`track`]).
    ///
    /// [`track`]: EpisodicTask::track
    fn default_black_box(_config: &MetaWorldConfig) -> BlackBoxConfig {
        let dt = FRAME_SKIP as f64 * TIMESTEP;
        BlackBoxConfig::zero_start_promp(
            ACT_DIM,
            MAX_STEPS,
            dt,
            PdGains::uniform(ACT_DIM, 1.0, 0.0),
        )
    }

    /// The step-based form's controller (for NDP): the end-effector delta with gain 1 per
    /// centimetre on the three positions, and the gripper command passed through, as on
    /// the black-box side (`track`).
    fn step_controller(_config: &MetaWorldConfig) -> crate::api::Controller {
        crate::api::Controller::EndEffectorDelta {
            dof: ACT_DIM,
            gain: 1.0,
            pass_through: 1,
        }
    }

    fn num_dof(&self) -> usize {
        ACT_DIM
    }

    /// Position: 100 × the mocap position (the action's units) and the `r_close` finger
    /// joint; velocity: zeros (as the reference reports).
    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        let m = self.mocap_pos();
        for k in 0..3 {
            pos[k] = m[k] / ACTION_SCALE;
        }
        pos[3] = self.sim.data().qpos()[self.ids.r_close_qpos];
        vel.fill(0.0);
    }

    /// The end-effector delta controller: `(x_d − x, g_d)`; the step clips it to [−1, 1].
    fn track(
        &self,
        _gains: &PdGains,
        des_pos: &[f64],
        _des_vel: &[f64],
        pos: &[f64],
        _vel: &[f64],
        action: &mut [f64],
    ) {
        for k in 0..3 {
            action[k] = des_pos[k] - pos[k];
        }
        action[3] = des_pos[3];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn random_vectors_stay_in_the_box_and_keep_their_separation() {
        use rand::SeedableRng;
        let mut rng = TaskRng::seed_from_u64(4);
        for t in MetaWorldTask::ALL {
            let s = t.spec();
            let mut v = vec![0.0; s.rand_low.len()];
            for _ in 0..200 {
                sample_random_vector(&s, &mut rng, &mut v);
                for k in 0..v.len() {
                    assert!(
                        s.rand_low[k] <= v[k] && v[k] <= s.rand_high[k],
                        "{t:?} {v:?}"
                    );
                }
                if s.min_xy_separation > 0.0 {
                    let d = ((v[0] - v[3]).powi(2) + (v[1] - v[4]).powi(2)).sqrt();
                    assert!(d >= s.min_xy_separation, "{t:?}: {d}");
                }
            }
        }
    }
}
