//! Hopper jump (Table 4): jump as high as possible and land on a goal.
//!
//! - Model `hopper_jump/hopper_jump.xml` (gymnasium's hopper with its own file): RK4,
//!   timestep 0.002, gears 200, control ±1 (MuJoCo clamps it), frame skip 4 → dt 0.008 s,
//!   250 steps.
//! - Reset: root z = 1.5 (the torso starts in the air), thigh `qpos[3]` ∈ [−0.5, 0], leg
//!   `qpos[4]` ∈ [−0.2, 0], foot `qpos[5]` ∈ [0, 0.785] uniformly, `q̇ = 0`; goal
//!   `(x, 0, 0)` with x ∈ [0.3, 1.35]. Context (4): the three joint angles and the goal x.
//! - Distances are 3-D from the site `foot_site` to the goal point. `h_max` is the maximum
//!   over the steps of the torso's post-step centre-of-mass height (starting from 0). The
//!   contact distance is the foot–goal distance at the first `foot_geom`–floor contact
//!   that follows a first contact and at least one step without contact (the landing
//!   after the first jump that follows the drop), 5 if that never happens ([`Landing`]).
//!   `healthy` = root z > 0.5 and every entry of `qpos[2..6]` and `q̇` strictly inside
//!   (−100, 100).
//! - Episodic (non-Markovian) reward, for the black-box form: every step
//!   `−1e-3 Σ a²`; at the last step in addition `−3 ‖foot − goal‖ + 10 h_max − 2 ·
//!   contact distance + 2 · healthy`.
//! - Step-based reward, for PPO: every step `−3 ‖foot − goal‖ + 3 h_t + healthy −
//!   1e-3 Σ a²`.
//! - Observation (16): `qpos` (6, with x), `clip(q̇, ±10)` (6), foot − goal (3), goal x (1).
//!   Never terminates; truncated at the horizon. There is no success criterion (the task
//!   reports its heights and distances as metrics: `height`, `max_height`, `jump_height`
//!   = the maximum torso height from the first foot–floor contact on, `goal_dist`,
//!   `contact_dist`, `healthy`).
//! - The hopper is dropped from 1.5 m, so `h_max` changes only for a jump above the
//!   start height; [`HeightFrom::FirstContact`] (not the reference's) makes the episodic
//!   height term pay `jump_height` instead, so that every hop height counts.
//! - The action cost uses the action as given (the reference does not clip it).
//! - The reference also moves the goal's marker body in the model; it carries only a
//!   visual site, so this implementation leaves the shared model untouched.

use serde::{Deserialize, Serialize};

use crate::api::StepSpec;
use crate::assets::model_files;
use crate::blackbox::BlackBoxConfig;
use crate::env::{Env, EpisodicTask, PdGains, Step, StepInfo, check_finite, check_len};
use crate::math::{dist3, sub3};
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};

/// Actuated joints (thigh, leg, foot).
pub const NUM_DOF: usize = 3;
/// Control steps per episode.
pub const MAX_STEPS: usize = 250;
/// MuJoCo substeps per control step.
pub const FRAME_SKIP: usize = 4;
/// The model's timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.002;
/// Observation length.
pub const OBS_DIM: usize = 16;
/// Context length: thigh, leg and foot angles, goal x.
pub const CONTEXT_DIM: usize = 4;
/// Root height at reset (m): the torso starts in the air.
pub const INIT_ROOT_Z: f64 = 1.5;
/// Reset ranges of the thigh, leg and foot angles (rad).
pub const JOINT_RANGES: [(f64, f64); NUM_DOF] = [(-0.5, 0.0), (-0.2, 0.0), (0.0, 0.785)];
/// Range of the goal's x (m).
pub const GOAL_X_RANGE: (f64, f64) = (0.3, 1.35);
/// The contact distance used when the hopper never lands after a jump (m).
pub const NO_CONTACT_DIST: f64 = 5.0;
/// The observed joint velocities are clipped to ± this (rad/s, m/s).
pub const OBS_VEL_CLIP: f64 = 10.0;
/// `healthy` needs the root above this height (m).
pub const HEALTHY_Z_MIN: f64 = 0.5;
/// `healthy` needs every entry of `qpos[2..6]` and `q̇` strictly inside ± this.
pub const HEALTHY_STATE_BOUND: f64 = 100.0;
/// Index of the first actuated joint in `qpos` / `qvel`.
const JOINT_ADR: usize = 3;

/// Which hopper reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HopperReward {
    /// The non-Markovian episodic reward (`HopperJumpSparse-v0`), for black-box methods.
    #[default]
    Episodic,
    /// The step-based reward (`HopperJump-v0`), for PPO.
    StepBased,
}

/// Which source the coefficients follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HopperPreset {
    /// The reference code (fancy_gym): the distances enter with a minus sign and weights
    /// 3 (goal) and 2 (contact).
    #[default]
    Code,
    /// The appendix as printed: the distance terms enter with a plus sign and the episodic
    /// reward drops their weights (goal weight −1, contact weight −1; step-based goal
    /// weight −3). Offered to reproduce the printed formula only.
    AppendixAsPrinted,
}

/// Which maximum height the episodic reward's height term pays for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum HeightFrom {
    /// `h_max` over the whole episode, from the reset on (the reference): the hopper is
    /// dropped from 1.5 m, so only a jump above its start height changes the term.
    #[default]
    Reset,
    /// The maximum torso height from the first foot–floor contact on (the jump after the
    /// drop, `jump_height`): every hop height changes the term. Not the reference's.
    FirstContact,
}

/// Coefficients of the hopper rewards; every term is `weight × quantity`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HopperCoeffs {
    /// Weight of `Σ a²`, subtracted every step.
    pub ctrl_cost: f64,
    /// Reward for being healthy (episodic: last step; step-based: every step).
    pub healthy_reward: f64,
    /// Weight of the contact distance, subtracted.
    pub contact_weight: f64,
    /// Weight of the height (episodic: `h_max`; step-based: the current torso height).
    pub height_weight: f64,
    /// Weight of the foot–goal distance, subtracted.
    pub dist_weight: f64,
    /// Factor on the sum of the task terms (the reference's `forward_reward_weight`).
    pub task_weight: f64,
    /// Which maximum height the episodic height term uses (default: the reference's).
    #[serde(default)]
    pub height_from: HeightFrom,
}

impl HopperCoeffs {
    /// The coefficients of a reward variant and preset.
    pub fn new(reward: HopperReward, preset: HopperPreset) -> Self {
        let (healthy_reward, contact_weight, height_weight, dist_weight) = match (reward, preset) {
            (HopperReward::Episodic, HopperPreset::Code) => (2.0, 2.0, 10.0, 3.0),
            (HopperReward::Episodic, HopperPreset::AppendixAsPrinted) => (2.0, -1.0, 10.0, -1.0),
            (HopperReward::StepBased, HopperPreset::Code) => (1.0, 0.0, 3.0, 3.0),
            (HopperReward::StepBased, HopperPreset::AppendixAsPrinted) => (1.0, 0.0, 3.0, -3.0),
        };
        Self {
            ctrl_cost: 1e-3,
            healthy_reward,
            contact_weight,
            height_weight,
            dist_weight,
            task_weight: 1.0,
            height_from: HeightFrom::Reset,
        }
    }
}

impl Default for HopperCoeffs {
    fn default() -> Self {
        Self::new(HopperReward::Episodic, HopperPreset::Code)
    }
}

/// Configuration of the hopper-jump task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HopperJumpConfig {
    /// Which reward.
    pub reward: HopperReward,
    /// Reward coefficients (see [`HopperCoeffs::new`]).
    pub coeffs: HopperCoeffs,
    /// Range of the goal's x (m).
    pub goal_x_range: (f64, f64),
}

impl HopperJumpConfig {
    /// The configuration of a reward variant with the coefficients of a preset.
    pub fn new(reward: HopperReward, preset: HopperPreset) -> Self {
        Self {
            reward,
            coeffs: HopperCoeffs::new(reward, preset),
            goal_x_range: GOAL_X_RANGE,
        }
    }
}

impl Default for HopperJumpConfig {
    fn default() -> Self {
        Self::new(HopperReward::Episodic, HopperPreset::Code)
    }
}

/// The landing detector: the first foot–floor contact after a first contact and at least
/// one step without contact.
///
/// Fed once per control step with whether the foot touches the floor; once the landing
/// happened it stays true and later contacts are ignored.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Landing {
    /// The foot has touched the floor (the drop after reset).
    pub first_contact: bool,
    /// After that first contact there was a step without contact (a jump).
    pub left_floor: bool,
    /// The foot touched the floor again after leaving it.
    pub landed: bool,
}

impl Landing {
    /// Advances by one step with this step's foot–floor contact; returns whether the
    /// landing happened at this step.
    pub fn update(&mut self, contact: bool) -> bool {
        if self.landed {
            return false;
        }
        if !self.first_contact {
            self.first_contact = contact;
        }
        if self.first_contact && !self.left_floor {
            self.left_floor = !contact;
        }
        if self.left_floor && contact {
            self.landed = true;
            return true;
        }
        false
    }
}

/// What the hopper reward reads (the post-step state).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct HopperState {
    /// Position of `foot_site` (m).
    pub foot: [f64; 3],
    /// The goal point (m).
    pub goal: [f64; 3],
    /// The torso's centre-of-mass height now (m).
    pub height: f64,
    /// The maximum torso height so far, including this step (m).
    pub max_height: f64,
    /// The maximum torso height from the first foot–floor contact on, 0 before it (m).
    pub jump_height: f64,
    /// The foot–goal distance at the landing, if it happened (m).
    pub contact_dist: Option<f64>,
    /// The healthy criterion.
    pub healthy: bool,
    /// The action as given.
    pub action: [f64; NUM_DOF],
}

/// The hopper reward terms of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct HopperTerms {
    /// `−ctrl_cost Σ a²`.
    pub ctrl: f64,
    /// `−dist_weight ‖foot − goal‖`.
    pub dist: f64,
    /// `height_weight · h` (`h_max` episodic, current height step-based).
    pub height: f64,
    /// `−contact_weight · contact distance` (5 without a landing).
    pub contact: f64,
    /// `healthy_reward · healthy`.
    pub healthy: f64,
    /// The step's reward: `ctrl + task_weight (dist + height + contact + healthy)`.
    pub total: f64,
}

/// The hopper reward; `last_step` is step `T`.
pub fn reward(
    s: &HopperState,
    last_step: bool,
    variant: HopperReward,
    c: &HopperCoeffs,
) -> HopperTerms {
    let mut t = HopperTerms {
        ctrl: -c.ctrl_cost * s.action.iter().map(|a| a * a).sum::<f64>(),
        ..HopperTerms::default()
    };
    let episodic = variant == HopperReward::Episodic;
    if !episodic || last_step {
        t.dist = -c.dist_weight * dist3(s.foot, s.goal);
        let h = match (episodic, c.height_from) {
            (false, _) => s.height,
            (true, HeightFrom::Reset) => s.max_height,
            (true, HeightFrom::FirstContact) => s.jump_height,
        };
        t.height = c.height_weight * h;
        t.contact = -c.contact_weight * s.contact_dist.unwrap_or(NO_CONTACT_DIST);
        t.healthy = if s.healthy { c.healthy_reward } else { 0.0 };
    }
    t.total = t.ctrl + c.task_weight * (t.dist + t.height + t.contact + t.healthy);
    t
}

/// The healthy criterion on `qpos` (6) and `qvel` (6).
pub fn is_healthy(qpos: &[f64], qvel: &[f64]) -> bool {
    let inside = |x: &f64| -HEALTHY_STATE_BOUND < *x && *x < HEALTHY_STATE_BOUND;
    qpos[1] > HEALTHY_Z_MIN && qpos[2..6].iter().all(inside) && qvel.iter().all(inside)
}

/// What a hopper step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct HopperInfo {
    /// The reward terms.
    pub terms: HopperTerms,
    /// The torso height after the step (m).
    pub height: f64,
    /// The maximum torso height so far (m).
    pub max_height: f64,
    /// The maximum torso height from the first foot–floor contact on, 0 before it (m).
    pub jump_height: f64,
    /// Foot–goal distance after the step (m).
    pub goal_dist: f64,
    /// The contact distance the reward uses (5 without a landing) (m).
    pub contact_dist: f64,
    /// The landing happened.
    pub landed: bool,
    /// The healthy criterion after the step.
    pub healthy: bool,
    /// MuJoCo reset the simulation during this step.
    pub unstable: bool,
    /// Control steps taken in this episode.
    pub num_steps: usize,
}

impl StepInfo for HopperInfo {
    fn success(&self) -> bool {
        false
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("height", self.height));
        out.push(("max_height", self.max_height));
        out.push(("jump_height", self.jump_height));
        out.push(("goal_dist", self.goal_dist));
        out.push(("contact_dist", self.contact_dist));
        out.push(("healthy", f64::from(u8::from(self.healthy))));
    }
}

/// The hopper-jump task (step-based and episodic side).
#[derive(Debug)]
pub struct HopperJump {
    config: HopperJumpConfig,
    spec: StepSpec,
    sim: Sim,
    torso_body: usize,
    foot_site: usize,
    foot_geom: usize,
    floor_geom: usize,
    seeds: SeedStream,
    context: [f64; CONTEXT_DIM],
    goal: [f64; 3],
    max_height: f64,
    jump_height: f64,
    landing: Landing,
    contact_dist: Option<f64>,
    steps: usize,
    running: bool,
}

impl HopperJump {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The goal point of the running episode (m).
    pub fn goal(&self) -> [f64; 3] {
        self.goal
    }

    /// Position of `foot_site` now (m).
    pub fn foot_pos(&self) -> [f64; 3] {
        self.sim.site_pos(self.foot_site)
    }

    /// The torso's centre-of-mass height now (m).
    pub fn torso_height(&self) -> f64 {
        self.sim.body_com(self.torso_body)[2]
    }

    /// Whether the foot touches the floor in the current contact list.
    pub fn foot_on_floor(&self) -> bool {
        self.sim.has_contact(self.foot_geom, self.floor_geom)
    }

    fn write_obs(&self, obs: &mut [f64]) {
        let d = self.sim.data();
        obs[..6].copy_from_slice(&d.qpos()[..6]);
        for (o, v) in obs[6..12].iter_mut().zip(&d.qvel()[..6]) {
            *o = v.clamp(-OBS_VEL_CLIP, OBS_VEL_CLIP);
        }
        obs[12..15].copy_from_slice(&sub3(self.foot_pos(), self.goal));
        obs[15] = self.goal[0];
    }
}

impl Env for HopperJump {
    type Config = HopperJumpConfig;
    type Info = HopperInfo;

    fn new(config: &HopperJumpConfig, seed: u64) -> Result<Self, EnvError> {
        let (lo, hi) = config.goal_x_range;
        if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
            return Err(EnvError::InvalidConfig {
                what: format!("hopper goal range [{lo}, {hi}]"),
            });
        }
        let sim = Sim::new(model_files::HOPPER_JUMP, FRAME_SKIP)?;
        sim.expect_size("nu", NUM_DOF, sim.model().nu() as usize)?;
        sim.expect_size("nq", 6, sim.model().nq() as usize)?;
        sim.expect_size("nv", 6, sim.model().nv() as usize)?;
        for (k, name) in ["thigh_joint", "leg_joint", "foot_joint"]
            .into_iter()
            .enumerate()
        {
            sim.expect_size(
                "hopper joint qpos address",
                JOINT_ADR + k,
                sim.joint_qpos_adr(name)?,
            )?;
        }
        sim.expect_size("rootz qpos address", 1, sim.joint_qpos_adr("rootz")?)?;
        if sim.model().opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "hopper model timestep {} is not {TIMESTEP}",
                    sim.model().opt().timestep
                ),
            });
        }
        let spec = StepSpec {
            name: "hopper_jump".into(),
            obs_dim: OBS_DIM,
            act_dim: NUM_DOF,
            max_steps: MAX_STEPS,
            dt: sim.dt(),
        };
        Ok(Self {
            config: config.clone(),
            spec,
            torso_body: sim.body_id("torso")?,
            foot_site: sim.site_id("foot_site")?,
            foot_geom: sim.geom_id("foot_geom")?,
            floor_geom: sim.geom_id("floor")?,
            sim,
            seeds: SeedStream::new(seed),
            context: [0.0; CONTEXT_DIM],
            goal: [0.0; 3],
            max_height: 0.0,
            jump_height: 0.0,
            landing: Landing::default(),
            contact_dist: None,
            steps: 0,
            running: false,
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
        for (c, &(lo, hi)) in context.iter_mut().zip(&JOINT_RANGES) {
            *c = uniform(rng, lo, hi);
        }
        let (lo, hi) = self.config.goal_x_range;
        context[NUM_DOF] = uniform(rng, lo, hi);
    }

    fn reset_with_context(
        &mut self,
        context: &[f64],
        _episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError> {
        check_len("hopper context", CONTEXT_DIM, context.len())?;
        check_finite("hopper context", context)?;
        check_len("hopper observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        self.goal = [context[NUM_DOF], 0.0, 0.0];
        self.sim.reset_data();
        {
            // qpos0 of the hinge joints is 0, so the noise is the joint angle.
            let d = self.sim.data_mut();
            let q = d.qpos_mut();
            q[1] = INIT_ROOT_Z;
            for k in 0..NUM_DOF {
                q[JOINT_ADR + k] += context[k];
            }
        }
        self.sim.forward();
        self.max_height = 0.0;
        self.jump_height = 0.0;
        self.landing = Landing::default();
        self.contact_dist = None;
        self.steps = 0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<HopperInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("hopper action", NUM_DOF, action.len())?;
        check_finite("hopper action", action)?;
        check_len("hopper observation", OBS_DIM, obs.len())?;
        self.sim.data_mut().ctrl_mut().copy_from_slice(action);
        let mut unstable = self.sim.step_frames();
        if !self.sim.state_is_finite() {
            unstable = true;
            self.sim.reset_data();
            self.sim.forward();
        }
        self.steps += 1;
        let last = self.steps >= MAX_STEPS;
        let height = self.torso_height();
        self.max_height = self.max_height.max(height);
        let foot = self.foot_pos();
        let goal_dist = dist3(foot, self.goal);
        // The reference stops looking at contacts once the landing happened.
        let contact = !self.landing.landed && self.foot_on_floor();
        if self.landing.update(contact) {
            self.contact_dist = Some(goal_dist);
        }
        if self.landing.first_contact {
            self.jump_height = self.jump_height.max(height);
        }
        let d = self.sim.data();
        let healthy = is_healthy(&d.qpos()[..6], &d.qvel()[..6]);
        let mut a = [0.0; NUM_DOF];
        a.copy_from_slice(action);
        let state = HopperState {
            foot,
            goal: self.goal,
            height,
            max_height: self.max_height,
            jump_height: self.jump_height,
            contact_dist: self.contact_dist,
            healthy,
            action: a,
        };
        let terms = reward(&state, last, self.config.reward, &self.config.coeffs);
        self.write_obs(obs);
        if last {
            self.running = false;
        }
        Ok(Step {
            reward: if terms.total.is_finite() {
                terms.total
            } else {
                0.0
            },
            terminated: false,
            truncated: last,
            info: HopperInfo {
                terms,
                height,
                max_height: self.max_height,
                jump_height: self.jump_height,
                goal_dist,
                contact_dist: self.contact_dist.unwrap_or(NO_CONTACT_DIST),
                landed: self.landing.landed,
                healthy,
                unstable,
                num_steps: self.steps,
            },
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

impl EpisodicTask for HopperJump {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP with 5 learned + 1 zero-start basis functions on thigh, leg and foot,
    /// bandwidth 3 (15 parameters), PD gains P = 1, D = 0.1.
    fn default_black_box(_config: &HopperJumpConfig) -> BlackBoxConfig {
        BlackBoxConfig::zero_start_promp(
            NUM_DOF,
            MAX_STEPS,
            FRAME_SKIP as f64 * TIMESTEP,
            PdGains::uniform(NUM_DOF, 1.0, 0.1),
        )
    }

    fn num_dof(&self) -> usize {
        NUM_DOF
    }

    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        let d = self.sim.data();
        pos.copy_from_slice(&d.qpos()[JOINT_ADR..JOINT_ADR + NUM_DOF]);
        vel.copy_from_slice(&d.qvel()[JOINT_ADR..JOINT_ADR + NUM_DOF]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    fn state() -> HopperState {
        HopperState {
            foot: [0.3, 0.0, 0.4],
            goal: [0.0, 0.0, 0.0],
            height: 1.2,
            max_height: 1.7,
            jump_height: 1.3,
            contact_dist: None,
            healthy: true,
            action: [0.5, -1.0, 2.0],
        }
    }

    #[test]
    fn episodic_reward_pays_the_task_terms_at_the_last_step_only() {
        let c = HopperCoeffs::new(HopperReward::Episodic, HopperPreset::Code);
        // Σa² = 0.25 + 1 + 4 = 5.25 → −5.25e-3.
        let t = reward(&state(), false, HopperReward::Episodic, &c);
        assert!((t.total + 5.25e-3).abs() < TOL, "{t:?}");
        // dist 0.5 → −1.5; 10 · 1.7 = 17; no landing → −2 · 5 = −10; healthy 2.
        let t = reward(&state(), true, HopperReward::Episodic, &c);
        let want = -5.25e-3 - 1.5 + 17.0 - 10.0 + 2.0;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        let landed = HopperState {
            contact_dist: Some(0.25),
            healthy: false,
            ..state()
        };
        let t = reward(&landed, true, HopperReward::Episodic, &c);
        let want = -5.25e-3 - 1.5 + 17.0 - 0.5;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
    }

    #[test]
    fn the_height_term_can_pay_for_the_jump_after_the_drop() {
        let mut c = HopperCoeffs::new(HopperReward::Episodic, HopperPreset::Code);
        let from_reset = reward(&state(), true, HopperReward::Episodic, &c);
        assert!((from_reset.height - 17.0).abs() < TOL, "{from_reset:?}");
        c.height_from = HeightFrom::FirstContact;
        let after_drop = reward(&state(), true, HopperReward::Episodic, &c);
        assert!((after_drop.height - 13.0).abs() < TOL, "{after_drop:?}");
        assert!((from_reset.total - after_drop.total - 4.0).abs() < TOL);
        // The step-based reward keeps the current height.
        let step = reward(&state(), false, HopperReward::StepBased, &c);
        assert!((step.height - 10.0 * 1.2).abs() < TOL, "{step:?}");
    }

    #[test]
    fn step_reward_uses_the_current_height_every_step() {
        let c = HopperCoeffs::new(HopperReward::StepBased, HopperPreset::Code);
        // −3 · 0.5 + 3 · 1.2 + 1 − 5.25e-3, the contact term has weight 0.
        let want = -1.5 + 3.6 + 1.0 - 5.25e-3;
        for last in [false, true] {
            let t = reward(&state(), last, HopperReward::StepBased, &c);
            assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        }
    }

    #[test]
    fn distances_are_penalties_in_the_code_and_bonuses_as_printed() {
        let far = HopperState {
            foot: [2.0, 0.0, 0.0],
            contact_dist: Some(2.0),
            ..state()
        };
        for reward_kind in [HopperReward::Episodic, HopperReward::StepBased] {
            let code = HopperCoeffs::new(reward_kind, HopperPreset::Code);
            let printed = HopperCoeffs::new(reward_kind, HopperPreset::AppendixAsPrinted);
            let near = reward(&state(), true, reward_kind, &code);
            let far_code = reward(&far, true, reward_kind, &code);
            assert!(
                far_code.dist < near.dist && far_code.dist < 0.0,
                "{far_code:?}"
            );
            let far_printed = reward(&far, true, reward_kind, &printed);
            assert!(far_printed.dist > 0.0, "{far_printed:?}");
        }
    }

    #[test]
    fn landing_needs_a_contact_a_flight_and_a_contact() {
        let mut l = Landing::default();
        // In the air after reset, the drop's contact, standing, a jump, the landing.
        let seq = [false, false, true, true, false, false, true, false, true];
        let hits: Vec<bool> = seq.iter().map(|&c| l.update(c)).collect();
        assert_eq!(
            hits,
            [false, false, false, false, false, false, true, false, false]
        );
        // Never leaving the floor after the drop: no landing.
        let mut l = Landing::default();
        assert!(!(0..10).any(|i| l.update(i > 2)));
        assert!(l.first_contact && !l.left_floor && !l.landed);
    }

    #[test]
    fn healthy_needs_height_and_bounded_state() {
        let q = [0.0, 1.0, 0.0, -0.1, -0.1, 0.2];
        let v = [0.0; 6];
        assert!(is_healthy(&q, &v));
        let mut low = q;
        low[1] = 0.5;
        assert!(!is_healthy(&low, &v), "z = 0.5 is not strictly above");
        let mut fast = v;
        fast[5] = -100.0;
        assert!(!is_healthy(&q, &fast));
        // The root x is not part of the check.
        let mut far = q;
        far[0] = 1e3;
        assert!(is_healthy(&far, &v));
    }
}
