//! Box pushing: a 7-DoF Franka Panda with a rod pushes a box to a target pose (the paper's
//! main task, Table 2).
//!
//! - Model `box_pushing/box_pushing.xml`, timestep 0.002, frame skip 10 → dt 0.02 s,
//!   100 steps (2 s).
//! - Action `a ∈ [−1, 1]⁷`; torque `clip(10 a + qfrc_bias[0..7], ±[90, 90, 90, 90, 12, 12,
//!   12])`, the gravity compensation read once per control step and held over its
//!   substeps (the model's actuators also limit joints 1–4 to ±87 N·m).
//! - Observation (28): joint positions 7, joint velocities 7, box position 3, box
//!   quaternion 4, target position 3, target quaternion 4. Context (7): target position
//!   and quaternion.
//! - Reset: arm `[0, 0, 0, −1.5, 0, 1.5, 0]`, box at (0.4, 0.3, −0.01) with quaternion
//!   (0, 0, 0, 1); inverse kinematics then places the `tcp` body 0.15 m above the box,
//!   pointing down. Target `x ∈ [0.3, 0.6]`, `y ∈ [−0.45, 0.45]`, `z = −0.01`, `θ ∈ [0,
//!   2π]`, resampled until it is at least 0.3 m from the box; quaternion `(sin θ/2, 0, 0,
//!   cos θ/2)`.
//! - Rewards: [`reward`]. An unstable step gets −50 and the episode goes on.
//! - The last step is `terminated` if it succeeds and `truncated` otherwise (as in the
//!   reference).
//!
//! The target bodies (`target_pos`, `replan_target_pos`) are children of the world that
//! carry only sites, so they take no part in the dynamics, and their world pose equals
//! their model pose. The reference writes the sampled pose into the model; this crate
//! keeps one shared model (26 MB with meshes) for all copies of the task and reports the
//! target pose directly, which is what MuJoCo's kinematics would compute for it (checked
//! by a test against a model with the target written in).

pub mod ik;
pub mod reward;

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

use movprim::{MpCommon, MpConfig, ProMpConfig};

use crate::api::StepSpec;
use crate::assets::model_files;
use crate::blackbox::{BlackBoxConfig, DesiredVelocity, TimeGrid};
use crate::env::{Env, EpisodicTask, PdGains, Step, StepInfo, check_finite, check_len};
use crate::math::{dist3, rotation_distance};
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};

pub use reward::{
    BoxPushingCoeffs, BoxPushingPreset, BoxPushingReward, BoxPushingState, BoxPushingTerms,
};

/// Control steps per episode.
pub const MAX_STEPS: usize = 100;
/// MuJoCo substeps per control step.
pub const FRAME_SKIP: usize = 10;
/// The model's timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.002;
/// Torque limits applied after adding gravity compensation (N·m).
pub const TORQUE_MAX: [f64; 7] = [90.0, 90.0, 90.0, 90.0, 12.0, 12.0, 12.0];
/// Scale from the normalised action to torque (N·m).
pub const ACTION_SCALE: f64 = 10.0;
/// Arm joints at reset, before inverse kinematics.
pub const INIT_ARM_QPOS: [f64; 7] = [0.0, 0.0, 0.0, -1.5, 0.0, 1.5, 0.0];
/// Box pose at reset: position and quaternion `[w, x, y, z]`.
pub const INIT_BOX_POSE: [f64; 7] = [0.4, 0.3, -0.01, 0.0, 0.0, 0.0, 1.0];
/// Height of the `tcp` body above the box centre after reset (m).
pub const TCP_HEIGHT: f64 = 0.15;
/// Orientation of the `tcp` body after reset: pointing down.
pub const TCP_QUAT: [f64; 4] = [0.0, 1.0, 0.0, 0.0];
/// Lower corner of the target-position box (x, y, z).
pub const TARGET_LOW: [f64; 3] = [0.3, -0.45, -0.01];
/// Upper corner of the target-position box (x, y, z).
pub const TARGET_HIGH: [f64; 3] = [0.6, 0.45, -0.01];
/// Minimum xy distance between the box start and the target (m).
pub const MIN_TARGET_DIST: f64 = 0.3;
/// Observation length.
pub const OBS_DIM: usize = 28;
/// Context length: target position and quaternion.
pub const CONTEXT_DIM: usize = 7;

/// Configuration of the box-pushing task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BoxPushingConfig {
    /// Which reward.
    pub reward: BoxPushingReward,
    /// The reward's coefficients (default: [`BoxPushingCoeffs::paper`]).
    pub coeffs: BoxPushingCoeffs,
}

impl Default for BoxPushingConfig {
    fn default() -> Self {
        Self::new(BoxPushingReward::Dense, BoxPushingPreset::Paper)
    }
}

impl BoxPushingConfig {
    /// A reward variant with a named coefficient preset.
    pub fn new(reward: BoxPushingReward, preset: BoxPushingPreset) -> Self {
        Self {
            reward,
            coeffs: BoxPushingCoeffs::preset(preset, reward),
        }
    }
}

/// What a box-pushing step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BoxPushingInfo {
    /// The reward terms (all zero but the total on an unstable step).
    pub terms: BoxPushingTerms,
    /// Box–target distance after the step (m).
    pub box_goal_pos_dist: f64,
    /// Box–target rotation distance after the step (rad).
    pub box_goal_rot_dist: f64,
    /// Success, evaluated at the last step only (false before).
    pub success: bool,
    /// MuJoCo reset the simulation during this step.
    pub unstable: bool,
    /// `Σ τ²` over the episode so far (N²·m²).
    pub episode_energy: f64,
    /// Control steps taken in this episode.
    pub num_steps: usize,
}

impl StepInfo for BoxPushingInfo {
    fn success(&self) -> bool {
        self.success
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("box_goal_pos_dist", self.box_goal_pos_dist));
        out.push(("box_goal_rot_dist", self.box_goal_rot_dist));
        out.push(("episode_energy", self.episode_energy));
    }
}

#[derive(Clone, Copy, Debug)]
struct Ids {
    box_body: usize,
    rod_body: usize,
    tcp_body: usize,
    rod_tip_site: usize,
    box_qpos: usize,
}

/// The box-pushing task (step-based and episodic side).
#[derive(Debug)]
pub struct BoxPushing {
    config: BoxPushingConfig,
    spec: StepSpec,
    sim: Sim,
    ids: Ids,
    seeds: SeedStream,
    context: [f64; CONTEXT_DIM],
    /// Arm joints after inverse kinematics for the (fixed) box start.
    start_arm: Option<[f64; 7]>,
    steps: usize,
    running: bool,
    episode_energy: f64,
}

impl BoxPushing {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging (changing the
    /// state bypasses the task's reset).
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The configuration.
    pub fn config(&self) -> &BoxPushingConfig {
        &self.config
    }

    /// The state the reward reads, from the current data and a torque.
    pub fn snapshot(&self, torque: [f64; 7]) -> BoxPushingState {
        let d = self.sim.data();
        let mut qpos = [0.0; 7];
        let mut qvel = [0.0; 7];
        qpos.copy_from_slice(&d.qpos()[..7]);
        qvel.copy_from_slice(&d.qvel()[..7]);
        BoxPushingState {
            box_pos: self.sim.body_pos(self.ids.box_body),
            box_quat: self.sim.body_quat(self.ids.box_body),
            target_pos: self.target_pos(),
            target_quat: self.target_quat(),
            rod_tip_pos: self.sim.site_pos(self.ids.rod_tip_site),
            rod_quat: self.sim.body_quat(self.ids.rod_body),
            qpos,
            qvel,
            torque,
        }
    }

    /// Target position of the running episode.
    pub fn target_pos(&self) -> [f64; 3] {
        [self.context[0], self.context[1], self.context[2]]
    }

    /// Target orientation of the running episode.
    pub fn target_quat(&self) -> [f64; 4] {
        [
            self.context[3],
            self.context[4],
            self.context[5],
            self.context[6],
        ]
    }

    /// World position of the `tcp` body.
    pub fn tcp_pos(&self) -> [f64; 3] {
        self.sim.body_pos(self.ids.tcp_body)
    }

    /// World orientation of the `tcp` body.
    pub fn tcp_quat(&self) -> [f64; 4] {
        self.sim.body_quat(self.ids.tcp_body)
    }

    /// Position of the rod tip site.
    pub fn rod_tip_pos(&self) -> [f64; 3] {
        self.sim.site_pos(self.ids.rod_tip_site)
    }

    /// Body index of the box.
    pub fn box_body(&self) -> usize {
        self.ids.box_body
    }

    /// Overwrites the box pose (position, quaternion) and recomputes the derived
    /// quantities; for constructed test states and debugging.
    pub fn set_box_pose(&mut self, pose: [f64; 7]) {
        let a = self.ids.box_qpos;
        self.sim.data_mut().qpos_mut()[a..a + 7].copy_from_slice(&pose);
        self.sim.forward();
    }

    fn write_obs(&self, obs: &mut [f64]) {
        let d = self.sim.data();
        obs[..7].copy_from_slice(&d.qpos()[..7]);
        obs[7..14].copy_from_slice(&d.qvel()[..7]);
        obs[14..17].copy_from_slice(&self.sim.body_pos(self.ids.box_body));
        obs[17..21].copy_from_slice(&self.sim.body_quat(self.ids.box_body));
        obs[21..28].copy_from_slice(&self.context);
    }

    /// Arm joints that put the tcp above the box start (solved once, then reused: the
    /// box always starts at the same pose).
    fn start_arm(&mut self) -> Result<[f64; 7], EnvError> {
        if let Some(q) = self.start_arm {
            return Ok(q);
        }
        let desired = [
            INIT_BOX_POSE[0],
            INIT_BOX_POSE[1],
            INIT_BOX_POSE[2] + TCP_HEIGHT,
        ];
        let sol = ik::solve(
            &mut self.sim,
            self.ids.tcp_body,
            INIT_ARM_QPOS,
            desired,
            TCP_QUAT,
        )?;
        self.start_arm = Some(sol.q);
        Ok(sol.q)
    }
}

impl Env for BoxPushing {
    type Config = BoxPushingConfig;
    type Info = BoxPushingInfo;

    fn new(config: &BoxPushingConfig, seed: u64) -> Result<Self, EnvError> {
        let sim = Sim::new(model_files::BOX_PUSHING, FRAME_SKIP)?;
        let m = sim.model();
        sim.expect_size("nu", 7, m.nu() as usize)?;
        sim.expect_size("nq", 16, m.nq() as usize)?;
        sim.expect_size("nv", 15, m.nv() as usize)?;
        if m.opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "box pushing model timestep {} is not {TIMESTEP}",
                    m.opt().timestep
                ),
            });
        }
        for (k, name) in (1..=7).map(|k| (k, format!("panda_joint{k}"))) {
            sim.expect_size("arm joint qpos address", k - 1, sim.joint_qpos_adr(&name)?)?;
        }
        let ids = Ids {
            box_body: sim.body_id("box_0")?,
            rod_body: sim.body_id("push_rod")?,
            tcp_body: sim.body_id("tcp")?,
            rod_tip_site: sim.site_id("rod_tip")?,
            box_qpos: sim.joint_qpos_adr("box_joint")?,
        };
        // The target bodies must exist (the reference writes them), although their pose
        // is reported from the context (see the module docs).
        sim.body_id("target_pos")?;
        sim.body_id("replan_target_pos")?;
        let spec = StepSpec {
            name: "box_pushing".into(),
            obs_dim: OBS_DIM,
            act_dim: 7,
            max_steps: MAX_STEPS,
            dt: sim.dt(),
        };
        Ok(Self {
            config: config.clone(),
            spec,
            sim,
            ids,
            seeds: SeedStream::new(seed),
            context: [0.0; CONTEXT_DIM],
            start_arm: None,
            steps: 0,
            running: false,
            episode_energy: 0.0,
        })
    }

    fn spec(&self) -> &StepSpec {
        &self.spec
    }

    fn context_dim(&self) -> usize {
        CONTEXT_DIM
    }

    fn seed_stream(&mut self) -> &mut SeedStream {
        &mut self.seeds
    }

    fn sample_context(&self, rng: &mut TaskRng, context: &mut [f64]) {
        loop {
            let x = uniform(rng, TARGET_LOW[0], TARGET_HIGH[0]);
            let y = uniform(rng, TARGET_LOW[1], TARGET_HIGH[1]);
            let theta = uniform(rng, 0.0, 2.0 * PI);
            let (dx, dy) = (x - INIT_BOX_POSE[0], y - INIT_BOX_POSE[1]);
            if (dx * dx + dy * dy).sqrt() >= MIN_TARGET_DIST {
                context.copy_from_slice(&[
                    x,
                    y,
                    TARGET_LOW[2],
                    (theta / 2.0).sin(),
                    0.0,
                    0.0,
                    (theta / 2.0).cos(),
                ]);
                return;
            }
        }
    }

    fn reset_with_context(
        &mut self,
        context: &[f64],
        _episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError> {
        check_len("box pushing context", CONTEXT_DIM, context.len())?;
        check_finite("box pushing context", context)?;
        check_len("box pushing observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        let arm = self.start_arm()?;
        self.sim.reset_data();
        let a = self.ids.box_qpos;
        let d = self.sim.data_mut();
        d.qpos_mut()[..7].copy_from_slice(&arm);
        d.qpos_mut()[a..a + 7].copy_from_slice(&INIT_BOX_POSE);
        self.sim.forward();
        self.steps = 0;
        self.episode_energy = 0.0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<BoxPushingInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("box pushing action", 7, action.len())?;
        check_finite("box pushing action", action)?;
        check_len("box pushing observation", OBS_DIM, obs.len())?;
        let mut torque = [0.0; 7];
        {
            let d = self.sim.data_mut();
            let mut ctrl = [0.0; 7];
            let bias = &d.qfrc_bias()[..7];
            for i in 0..7 {
                torque[i] = ACTION_SCALE * action[i].clamp(-1.0, 1.0);
                ctrl[i] = (torque[i] + bias[i]).clamp(-TORQUE_MAX[i], TORQUE_MAX[i]);
            }
            d.ctrl_mut().copy_from_slice(&ctrl);
        }
        let mut unstable = self.sim.step_frames();
        if !self.sim.state_is_finite() {
            // MuJoCo resets bad states itself; this is a second line of defence so that
            // no NaN ever reaches an observation or a reward.
            unstable = true;
            self.sim.reset_data();
            self.sim.forward();
        }
        self.steps += 1;
        self.episode_energy += torque.iter().map(|x| x * x).sum::<f64>();
        let last = self.steps >= MAX_STEPS;
        let state = self.snapshot(torque);
        let terms = if unstable {
            BoxPushingTerms {
                total: self.config.coeffs.unstable_reward,
                ..BoxPushingTerms::default()
            }
        } else {
            reward::reward(&state, last, self.config.reward, &self.config.coeffs)
        };
        let success = last && reward::is_success(&state);
        self.write_obs(obs);
        if last {
            self.running = false;
        }
        let info = BoxPushingInfo {
            terms,
            box_goal_pos_dist: dist3(state.box_pos, state.target_pos),
            box_goal_rot_dist: rotation_distance(state.box_quat, state.target_quat),
            success,
            unstable,
            episode_energy: self.episode_energy,
            num_steps: self.steps,
        };
        let reward = if terms.total.is_finite() {
            terms.total
        } else {
            self.config.coeffs.unstable_reward
        };
        Ok(Step {
            reward,
            terminated: last && success,
            truncated: last && !success,
            info,
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

/// Proportional gains of the black-box PD controller (action units per rad).
pub const BB_P_GAINS: [f64; 7] = [1.2, 1.2, 1.2, 1.2, 0.5, 0.3, 0.1];
/// Derivative gains of the black-box PD controller (action units per rad/s).
pub const BB_D_GAINS: [f64; 7] = [0.1, 0.1, 0.1, 0.1, 0.06, 0.05, 0.03];

impl EpisodicTask for BoxPushing {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP with 5 learned + 1 zero-start basis functions per joint, bandwidth 2,
    /// weight scale 1, no learned τ or delay (35 parameters); PD gains
    /// `P = 0.01 · [120, 120, 120, 120, 50, 30, 10]`, `D = 0.01 · [10, 10, 10, 10, 6, 5, 3]`.
    fn default_black_box(_config: &BoxPushingConfig) -> BlackBoxConfig {
        BlackBoxConfig {
            mp: MpConfig::Promp(ProMpConfig {
                common: MpCommon {
                    num_dof: 7,
                    num_basis: 5,
                    num_basis_zero_start: 1,
                    num_basis_zero_goal: 0,
                    basis_bandwidth_factor: 2.0,
                    weight_scale: 1.0,
                    duration: MAX_STEPS as f64 * FRAME_SKIP as f64 * TIMESTEP,
                    dt: FRAME_SKIP as f64 * TIMESTEP,
                    ..MpCommon::promp()
                },
            }),
            gains: PdGains {
                p: BB_P_GAINS.to_vec(),
                d: BB_D_GAINS.to_vec(),
            },
            time_grid: TimeGrid::FromDt,
            desired_velocity: DesiredVelocity::ForwardDifference,
        }
    }

    fn num_dof(&self) -> usize {
        7
    }

    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        let d = self.sim.data();
        pos.copy_from_slice(&d.qpos()[..7]);
        vel.copy_from_slice(&d.qvel()[..7]);
    }
}
