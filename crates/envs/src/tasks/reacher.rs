//! The 5-link planar reacher ("modified reacher", Table 1).
//!
//! - Model `reacher/reacher_5links.xml`: links of 0.1 m, fingertip 0.11 m past the last
//!   joint, gears 200, control ±1 (MuJoCo clamps it), timestep 0.01 RK4, frame skip 2 →
//!   dt 0.02 s, 200 steps.
//! - Goal uniform in the upper half disk of radius 0.5 (`y ≥ 0`, the paper-era code), or
//!   the full disk (fancy_gym 0.3.0) as an option; drawn by rejection from the bounding
//!   box. The goal is the `qpos` of the target's two slide joints; the arm starts
//!   stretched out (all joints 0) at rest.
//! - Reward of step `t` (computed, as in the reference, from the state *before* the step's
//!   simulation): `−Σ a²` every step; dense `−‖tip − goal‖` every step; sparse at the last
//!   step `−200 ‖tip − goal‖ − 10 Σ q̇²`. The action cost uses the action as given (the
//!   reference does not clip it; MuJoCo clamps the control to ±1).
//! - Observation (20): cos q (5), sin q (5), goal xy (2), q̇ (5), tip − goal (3).
//!   Context (2): goal xy. Never terminates; truncated at the horizon.

use serde::{Deserialize, Serialize};

use crate::api::StepSpec;
use crate::assets::model_files;
use crate::blackbox::BlackBoxConfig;
use crate::env::{Env, EpisodicTask, PdGains, Step, StepInfo, check_finite, check_len};
use crate::math::{dist3, sub3};
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};

/// Number of links (and actuated joints).
pub const N_LINKS: usize = 5;
/// Control steps per episode.
pub const MAX_STEPS: usize = 200;
/// MuJoCo substeps per control step.
pub const FRAME_SKIP: usize = 2;
/// The model's timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.01;
/// Radius of the goal region (m): the arm's reach, links × 0.1.
pub const GOAL_RADIUS: f64 = 0.5;
/// Observation length.
pub const OBS_DIM: usize = 3 * N_LINKS + 5;
/// Context length: the goal's xy.
pub const CONTEXT_DIM: usize = 2;

/// Which reacher reward.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ReacherReward {
    /// Distance every step.
    Dense,
    /// Distance and joint speed at the last step only.
    #[default]
    Sparse,
}

/// Where goals are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalRegion {
    /// `‖g‖ < 0.5`, `y ≥ 0` (the paper-era code).
    #[default]
    UpperHalfDisk,
    /// `‖g‖ < 0.5` (fancy_gym 0.3.0).
    FullDisk,
}

/// Coefficients of the reacher rewards.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ReacherCoeffs {
    /// Weight of `Σ a²`, every step.
    pub ctrl_cost: f64,
    /// Dense: weight of the tip–goal distance, every step.
    pub dense_dist: f64,
    /// Sparse: weight of the tip–goal distance at the last step.
    pub sparse_dist: f64,
    /// Sparse: weight of `Σ q̇²` at the last step.
    pub sparse_vel: f64,
}

impl Default for ReacherCoeffs {
    fn default() -> Self {
        Self {
            ctrl_cost: 1.0,
            dense_dist: 1.0,
            sparse_dist: 200.0,
            sparse_vel: 10.0,
        }
    }
}

/// Configuration of the reacher task.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ReacherConfig {
    /// Which reward.
    pub reward: ReacherReward,
    /// Where goals are drawn.
    pub goal_region: GoalRegion,
    /// Reward coefficients.
    pub coeffs: ReacherCoeffs,
}

/// What the reacher reward reads (the state before the step's simulation).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReacherState {
    /// Fingertip position (m).
    pub tip: [f64; 3],
    /// Goal position (m).
    pub goal: [f64; 3],
    /// Joint velocities (rad/s).
    pub qvel: [f64; N_LINKS],
    /// The action as given.
    pub action: [f64; N_LINKS],
}

/// The reacher reward terms of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ReacherTerms {
    /// `−ctrl_cost Σ a²`.
    pub ctrl: f64,
    /// The distance term (dense: every step; sparse: last step).
    pub dist: f64,
    /// The joint-speed term (sparse, last step).
    pub vel: f64,
    /// Sum of the terms.
    pub total: f64,
}

/// The reacher reward; `last_step` is step `T`.
pub fn reward(
    state: &ReacherState,
    last_step: bool,
    variant: ReacherReward,
    c: &ReacherCoeffs,
) -> ReacherTerms {
    let mut t = ReacherTerms {
        ctrl: -c.ctrl_cost * state.action.iter().map(|a| a * a).sum::<f64>(),
        ..ReacherTerms::default()
    };
    let dist = dist3(state.tip, state.goal);
    match variant {
        ReacherReward::Dense => t.dist = -c.dense_dist * dist,
        ReacherReward::Sparse if last_step => {
            t.dist = -c.sparse_dist * dist;
            t.vel = -c.sparse_vel * state.qvel.iter().map(|v| v * v).sum::<f64>();
        }
        ReacherReward::Sparse => {}
    }
    t.total = t.ctrl + t.dist + t.vel;
    t
}

/// What a reacher step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct ReacherInfo {
    /// The reward terms.
    pub terms: ReacherTerms,
    /// Tip–goal distance after the step (m).
    pub tip_goal_dist: f64,
    /// MuJoCo reset the simulation during this step.
    pub unstable: bool,
    /// Control steps taken in this episode.
    pub num_steps: usize,
}

impl StepInfo for ReacherInfo {
    fn success(&self) -> bool {
        false
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("tip_goal_dist", self.tip_goal_dist));
    }
}

/// The 5-link reacher task (step-based and episodic side).
#[derive(Debug)]
pub struct Reacher {
    config: ReacherConfig,
    spec: StepSpec,
    sim: Sim,
    tip_body: usize,
    goal_body: usize,
    goal_qpos: usize,
    seeds: SeedStream,
    context: [f64; CONTEXT_DIM],
    steps: usize,
    running: bool,
}

impl Reacher {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The reward's view of the current state with an action.
    pub fn snapshot(&self, action: &[f64]) -> ReacherState {
        let mut qvel = [0.0; N_LINKS];
        qvel.copy_from_slice(&self.sim.data().qvel()[..N_LINKS]);
        let mut a = [0.0; N_LINKS];
        a.copy_from_slice(action);
        ReacherState {
            tip: self.sim.body_com(self.tip_body),
            goal: self.sim.body_com(self.goal_body),
            qvel,
            action: a,
        }
    }

    fn write_obs(&self, obs: &mut [f64]) {
        let d = self.sim.data();
        let q = &d.qpos()[..N_LINKS];
        for i in 0..N_LINKS {
            obs[i] = q[i].cos();
            obs[N_LINKS + i] = q[i].sin();
        }
        let goal = self.sim.body_com(self.goal_body);
        let tip = self.sim.body_com(self.tip_body);
        obs[2 * N_LINKS..2 * N_LINKS + 2].copy_from_slice(&goal[..2]);
        obs[2 * N_LINKS + 2..3 * N_LINKS + 2].copy_from_slice(&d.qvel()[..N_LINKS]);
        obs[3 * N_LINKS + 2..].copy_from_slice(&sub3(tip, goal));
    }
}

impl Env for Reacher {
    type Config = ReacherConfig;
    type Info = ReacherInfo;

    fn new(config: &ReacherConfig, seed: u64) -> Result<Self, EnvError> {
        let sim = Sim::new(model_files::REACHER_5, FRAME_SKIP)?;
        sim.expect_size("nu", N_LINKS, sim.model().nu() as usize)?;
        sim.expect_size("nq", N_LINKS + 2, sim.model().nq() as usize)?;
        for k in 0..N_LINKS {
            sim.expect_size(
                "arm joint qpos address",
                k,
                sim.joint_qpos_adr(&format!("joint{k}"))?,
            )?;
        }
        if sim.model().opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "reacher model timestep {} is not {TIMESTEP}",
                    sim.model().opt().timestep
                ),
            });
        }
        let goal_qpos = sim.joint_qpos_adr("target_x")?;
        sim.expect_size(
            "target_y qpos address",
            goal_qpos + 1,
            sim.joint_qpos_adr("target_y")?,
        )?;
        let spec = StepSpec {
            name: "reacher5d".into(),
            obs_dim: OBS_DIM,
            act_dim: N_LINKS,
            max_steps: MAX_STEPS,
            dt: sim.dt(),
        };
        Ok(Self {
            config: config.clone(),
            spec,
            tip_body: sim.body_id("fingertip")?,
            goal_body: sim.body_id("target")?,
            goal_qpos,
            sim,
            seeds: SeedStream::new(seed),
            context: [0.0; CONTEXT_DIM],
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
        let y_lo = match self.config.goal_region {
            GoalRegion::UpperHalfDisk => 0.0,
            GoalRegion::FullDisk => -GOAL_RADIUS,
        };
        loop {
            let x = uniform(rng, -GOAL_RADIUS, GOAL_RADIUS);
            let y = uniform(rng, y_lo, GOAL_RADIUS);
            if (x * x + y * y).sqrt() < GOAL_RADIUS {
                context.copy_from_slice(&[x, y]);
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
        check_len("reacher context", CONTEXT_DIM, context.len())?;
        check_finite("reacher context", context)?;
        check_len("reacher observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        self.sim.reset_data();
        let a = self.goal_qpos;
        self.sim.data_mut().qpos_mut()[a..a + 2].copy_from_slice(context);
        self.sim.forward();
        self.steps = 0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<ReacherInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("reacher action", N_LINKS, action.len())?;
        check_finite("reacher action", action)?;
        check_len("reacher observation", OBS_DIM, obs.len())?;
        self.steps += 1;
        let last = self.steps >= MAX_STEPS;
        // The reference computes the reward before simulating the step.
        let terms = reward(
            &self.snapshot(action),
            last,
            self.config.reward,
            &self.config.coeffs,
        );
        self.sim.data_mut().ctrl_mut().copy_from_slice(action);
        let mut unstable = self.sim.step_frames();
        if !self.sim.state_is_finite() {
            unstable = true;
            self.sim.reset_data();
            self.sim.forward();
        }
        self.write_obs(obs);
        if last {
            self.running = false;
        }
        let after = self.snapshot(action);
        Ok(Step {
            reward: terms.total,
            terminated: false,
            truncated: last,
            info: ReacherInfo {
                terms,
                tip_goal_dist: dist3(after.tip, after.goal),
                unstable,
                num_steps: self.steps,
            },
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

impl EpisodicTask for Reacher {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP with 5 learned + 1 zero-start basis functions per joint, bandwidth 3
    /// (25 parameters), PD gains P = 1, D = 0.1.
    fn default_black_box(_config: &ReacherConfig) -> BlackBoxConfig {
        BlackBoxConfig::zero_start_promp(
            N_LINKS,
            MAX_STEPS,
            FRAME_SKIP as f64 * TIMESTEP,
            PdGains::uniform(N_LINKS, 1.0, 0.1),
        )
    }

    fn num_dof(&self) -> usize {
        N_LINKS
    }

    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        let d = self.sim.data();
        pos.copy_from_slice(&d.qpos()[..N_LINKS]);
        vel.copy_from_slice(&d.qvel()[..N_LINKS]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    fn state() -> ReacherState {
        ReacherState {
            tip: [0.3, 0.4, 0.01],
            goal: [0.0, 0.0, 0.01],
            qvel: [1.0, -2.0, 0.0, 0.5, 0.0],
            action: [0.5, -1.0, 0.0, 2.0, 0.1],
        }
    }

    #[test]
    fn dense_reward_is_distance_plus_action_cost() {
        // dist = 0.5; Σa² = 0.25 + 1 + 0 + 4 + 0.01 = 5.26.
        let t = reward(
            &state(),
            false,
            ReacherReward::Dense,
            &ReacherCoeffs::default(),
        );
        assert!((t.total - (-0.5 - 5.26)).abs() < TOL, "{t:?}");
        let t_last = reward(
            &state(),
            true,
            ReacherReward::Dense,
            &ReacherCoeffs::default(),
        );
        assert_eq!(t, t_last, "dense reward does not depend on the step");
    }

    #[test]
    fn sparse_reward_pays_distance_and_speed_at_the_end_only() {
        let c = ReacherCoeffs::default();
        let t = reward(&state(), false, ReacherReward::Sparse, &c);
        assert!((t.total - (-5.26)).abs() < TOL, "{t:?}");
        // Σq̇² = 1 + 4 + 0.25 = 5.25 → −52.5; −200 · 0.5 = −100.
        let t = reward(&state(), true, ReacherReward::Sparse, &c);
        assert!((t.total - (-5.26 - 100.0 - 52.5)).abs() < 1e-10, "{t:?}");
    }
}
