//! Beer pong (Table 5): throw a ball into a cup on a big table with a 7-DoF Barrett WAM.
//!
//! - Model `beerpong/beerpong_wo_cup_big_table.xml`: timestep 0.005 Euler; each action is
//!   applied for 2 substeps → dt 0.01 s; 300 steps. Control per substep = `a +
//!   qfrc_bias[0..7] / gear` (gravity compensation recomputed every substep, gears [150,
//!   200, 50, 60, 5, 5, 2]); MuJoCo then clamps it to ±1.
//! - Reset: joints `[0, 1.35, 0, 1.18, 0, −0.786, −1.59]`, at rest, the ball at the hand
//!   site `init_ball_pos`; the cup (a static body) at `(x, y, 0.84)`, `x ∈ [−1.42, 1.42]`,
//!   `y ∈ [−4.05, −1.25]`, written into this instance's copy of the model. Context (2):
//!   the cup's xy.
//! - Release: while the step index `k < B/dt` the ball is pinned after every substep to
//!   `init_ball_pos` (position, and that site's linear velocity from the model's
//!   `init_ball_vel` sensor); it is free from step `⌈B/dt⌉`. The black-box form learns B
//!   (the primitive's τ, taken unclipped from the raw parameters); the step-based form
//!   releases at step 62.
//! - Contacts, checked after every substep ([`BallContacts`]): table (the table, the cup
//!   rim geoms or the wall), in cup (`cup_base_table_contact`, sticky), ground first (the
//!   floor before any of those).
//! - Reward ([`step_cost`], [`final_reward`], [`release_penalty`]): steps 1 … T−1 pay
//!   `−1e-2 Σ ã²` with ã the applied control of the step's last substep (before MuJoCo's
//!   clamp); the last step instead pays the final reward of its contact case plus the
//!   release penalty. A robot–table contact ends the episode early with the final reward
//!   (the paper-era rule; [`BeerPongConfig::end_on_robot_table_contact`]). A simulation
//!   failure pays −30 and ends the episode without a final reward.
//! - Success: the ball touched the cup base by the final step.
//! - Step-based form (for PPO, [`BeerPongForm::StepBased`]): steps 0 … 61 as above; step
//!   62 ignores its action, simulates the remaining 238 steps with zero action and returns
//!   the sum of their rewards, ending the episode (63 control steps; `terminated`). Observation (29): cos q (7), sin q
//!   (7), q̇ (7), ball − cup bottom (3), ball − cup top (3), cup xy (2).

use serde::{Deserialize, Serialize};

use movprim::{MpCommon, MpConfig, ProMpConfig};

use crate::api::StepSpec;
use crate::assets::model_files;
use crate::blackbox::{BlackBoxConfig, DesiredVelocity, TimeGrid};
use crate::env::{Env, EpisodicTask, PdGains, Step, StepInfo, check_finite, check_len};
use crate::math::dist3;
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};

/// Arm joints.
pub const NUM_DOF: usize = 7;
/// Control steps of the full episode (the black-box form).
pub const MAX_STEPS: usize = 300;
/// MuJoCo substeps per control step (each action is repeated this often).
pub const SUBSTEPS: usize = 2;
/// The model's timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.005;
/// Seconds per control step.
pub const DT: f64 = SUBSTEPS as f64 * TIMESTEP;
/// The step-based form's fixed release step (0.62 s).
pub const FIXED_RELEASE_STEP: usize = 62;
/// Control steps of the step-based form: the steps before the release and the one that
/// simulates the rest.
pub const STEP_BASED_STEPS: usize = FIXED_RELEASE_STEP + 1;
/// Observation length.
pub const OBS_DIM: usize = 29;
/// Context length: the cup's xy.
pub const CONTEXT_DIM: usize = 2;
/// Joint positions at reset (rad).
pub const START_POS: [f64; NUM_DOF] = [0.0, 1.35, 0.0, 1.18, 0.0, -0.786, -1.59];
/// Motor gears (N·m per unit control), checked against the model.
pub const GEARS: [f64; NUM_DOF] = [150.0, 200.0, 50.0, 60.0, 5.0, 5.0, 2.0];
/// Range of the cup's x (m).
pub const CUP_X_RANGE: (f64, f64) = (-1.42, 1.42);
/// Range of the cup's y (m).
pub const CUP_Y_RANGE: (f64, f64) = (-4.05, -1.25);
/// Height of the cup body (m).
pub const CUP_Z: f64 = 0.84;
/// Black-box proportional gains.
pub const BB_P_GAINS: [f64; NUM_DOF] = [1.5, 5.0, 2.55, 3.0, 2.0, 2.0, 1.25];
/// Black-box derivative gains.
pub const BB_D_GAINS: [f64; NUM_DOF] = [0.02333333, 0.1, 0.0625, 0.08, 0.03, 0.03, 0.0125];

/// The cup's rim geoms (the reference's `CUP_COLLISION_OBJ`).
const CUP_RIM_GEOMS: [&str; 12] = [
    "cup_geom_table3",
    "cup_geom_table4",
    "cup_geom_table5",
    "cup_geom_table6",
    "cup_geom_table7",
    "cup_geom_table8",
    "cup_geom_table9",
    "cup_geom_table10",
    "cup_geom_table15",
    "cup_geom_table16",
    "cup_geom_table17",
    "cup_geom1_table8",
];

/// The robot's collision geoms (the reference's `ROBOT_COLLISION_OBJ` without the table).
const ROBOT_GEOMS: [&str; 14] = [
    "wrist_palm_link_convex_geom",
    "wrist_pitch_link_convex_decomposition_p1_geom",
    "wrist_pitch_link_convex_decomposition_p2_geom",
    "wrist_pitch_link_convex_decomposition_p3_geom",
    "wrist_yaw_link_convex_decomposition_p1_geom",
    "wrist_yaw_link_convex_decomposition_p2_geom",
    "forearm_link_convex_decomposition_p1_geom",
    "forearm_link_convex_decomposition_p2_geom",
    "upper_arm_link_convex_decomposition_p1_geom",
    "upper_arm_link_convex_decomposition_p2_geom",
    "shoulder_link_convex_decomposition_p1_geom",
    "shoulder_link_convex_decomposition_p2_geom",
    "shoulder_link_convex_decomposition_p3_geom",
    "base_link_convex_geom",
];

/// Which form of the task.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeerPongForm {
    /// 300 control steps; the release step is set from the black-box parameters.
    #[default]
    Episodic,
    /// Release fixed at step 62; step 62 simulates the rest with zero action (PPO).
    StepBased,
}

/// What the ball touched first (the final reward's case).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ContactCase {
    /// The floor before the table, the cup rim or the wall (takes precedence over in cup).
    GroundFirst,
    /// No contact with anything counted.
    NoContact,
    /// The table, the cup rim or the wall, but not the cup base.
    Table,
    /// The cup base.
    InCup,
}

/// The final-reward coefficients of one contact case:
/// `offset − min_top · min_t d_top² − final_bottom · d_bottom² − ground_top · d_ground²`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseCoeffs {
    /// Weight of the smallest squared ball–cup-top distance over the episode.
    pub min_top: f64,
    /// Weight of the final squared ball–cup-bottom distance.
    pub final_bottom: f64,
    /// Weight of the squared ball–cup distance at the first ground contact.
    pub ground: f64,
    /// Constant offset.
    pub offset: f64,
}

/// Which cup point the ground-contact distance is measured to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GroundDistanceTo {
    /// The cup's top (`cup_goal_table`; the code).
    #[default]
    CupTop,
    /// The cup's bottom (`cup_goal_final_table`; the appendix).
    CupBottom,
}

/// Coefficients of the beer-pong reward.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BeerPongCoeffs {
    /// Weight of the per-step action cost (steps 1 … T−1).
    pub step_ctrl: f64,
    /// Weight of the last step's action cost inside the final reward.
    pub final_ctrl: f64,
    /// Average the squared controls over the joints instead of summing them (the
    /// appendix's `1/K Σ`; the code sums).
    pub ctrl_mean_over_joints: bool,
    /// The final action cost uses the mean of the per-step costs over the rollout (the
    /// appendix) instead of the last step's (the code).
    pub final_ctrl_over_rollout: bool,
    /// Ground first.
    pub ground_first: CaseCoeffs,
    /// No contact.
    pub no_contact: CaseCoeffs,
    /// Table, cup rim or wall.
    pub table: CaseCoeffs,
    /// In cup.
    pub in_cup: CaseCoeffs,
    /// Which cup point the ground-contact distance is measured to.
    pub ground_distance_to: GroundDistanceTo,
    /// Earliest release without penalty (s).
    pub release_min: f64,
    /// Latest release without penalty (s).
    pub release_max: f64,
    /// Constant part of the release penalty (subtracted).
    pub release_offset: f64,
    /// Weight of the squared release-time excess (subtracted).
    pub release_weight: f64,
    /// The reward of a step whose simulation failed (the episode ends).
    pub crash_reward: f64,
}

impl BeerPongCoeffs {
    /// The reference code's coefficients (the default).
    pub fn code() -> Self {
        Self {
            step_ctrl: 1e-2,
            final_ctrl: 1e-4,
            ctrl_mean_over_joints: false,
            final_ctrl_over_rollout: false,
            ground_first: CaseCoeffs {
                min_top: 1.0,
                final_bottom: 0.5,
                ground: 2.0,
                offset: -4.0,
            },
            no_contact: CaseCoeffs {
                min_top: 1.0,
                final_bottom: 0.5,
                ground: 0.0,
                offset: -4.0,
            },
            table: CaseCoeffs {
                min_top: 1.0,
                final_bottom: 0.5,
                ground: 0.0,
                offset: -2.0,
            },
            in_cup: CaseCoeffs {
                min_top: 0.0,
                final_bottom: 1.0,
                ground: 0.0,
                offset: 0.0,
            },
            ground_distance_to: GroundDistanceTo::CupTop,
            release_min: 0.1,
            release_max: 1.0,
            release_offset: 30.0,
            release_weight: 10.0,
            crash_reward: -30.0,
        }
    }

    /// The appendix as printed: action costs averaged over the joints, the final action
    /// cost over the whole rollout, the ground-contact distance to the cup bottom.
    pub fn appendix() -> Self {
        Self {
            ctrl_mean_over_joints: true,
            final_ctrl_over_rollout: true,
            ground_distance_to: GroundDistanceTo::CupBottom,
            ..Self::code()
        }
    }

    /// The coefficients of a contact case.
    pub fn case(&self, case: ContactCase) -> &CaseCoeffs {
        match case {
            ContactCase::GroundFirst => &self.ground_first,
            ContactCase::NoContact => &self.no_contact,
            ContactCase::Table => &self.table,
            ContactCase::InCup => &self.in_cup,
        }
    }
}

impl Default for BeerPongCoeffs {
    fn default() -> Self {
        Self::code()
    }
}

/// Which source the coefficients follow.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BeerPongPreset {
    /// The reference code.
    #[default]
    Code,
    /// The appendix as printed.
    Appendix,
}

/// Configuration of the beer-pong task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BeerPongConfig {
    /// Episodic (black-box) or step-based form.
    pub form: BeerPongForm,
    /// Reward coefficients.
    pub coeffs: BeerPongCoeffs,
    /// A contact between the robot and the table ends the episode with the final reward
    /// (the paper-era code; fancy_gym 0.3.0 dropped it).
    pub end_on_robot_table_contact: bool,
    /// Release step of the step-based form (and of an episodic episode whose release time
    /// was not given).
    pub fixed_release_step: usize,
}

impl BeerPongConfig {
    /// A form with the coefficients of a preset.
    pub fn new(form: BeerPongForm, preset: BeerPongPreset) -> Self {
        Self {
            form,
            coeffs: match preset {
                BeerPongPreset::Code => BeerPongCoeffs::code(),
                BeerPongPreset::Appendix => BeerPongCoeffs::appendix(),
            },
            end_on_robot_table_contact: true,
            fixed_release_step: FIXED_RELEASE_STEP,
        }
    }
}

impl Default for BeerPongConfig {
    fn default() -> Self {
        Self::new(BeerPongForm::Episodic, BeerPongPreset::Code)
    }
}

/// The contacts seen in one contact list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ContactsSeen {
    /// Ball–table (`table` or `table_contact_geom`).
    pub table: bool,
    /// Ball–cup rim.
    pub cup_rim: bool,
    /// Ball–wall.
    pub wall: bool,
    /// Ball–cup base (`cup_base_table_contact`).
    pub cup_base: bool,
    /// Ball–floor.
    pub ground: bool,
    /// Robot–table.
    pub robot_table: bool,
}

/// The ball's contact history of an episode (all flags sticky).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BallContacts {
    /// Touched the table.
    pub table: bool,
    /// Touched the cup rim.
    pub cup_rim: bool,
    /// Touched the wall.
    pub wall: bool,
    /// Touched the cup base.
    pub in_cup: bool,
    /// Touched the floor before any of the above.
    pub ground_first: bool,
}

impl BallContacts {
    /// Adds one contact list, in the reference's order: table, rim, wall and cup base
    /// first, then the floor only if none of them has been touched yet (this list
    /// included). Returns whether `ground_first` became true now.
    pub fn update(&mut self, seen: &ContactsSeen) -> bool {
        self.table |= seen.table;
        self.cup_rim |= seen.cup_rim;
        self.wall |= seen.wall;
        self.in_cup |= seen.cup_base;
        let touched_other = self.table || self.cup_rim || self.wall || self.in_cup;
        if !self.ground_first && !touched_other && seen.ground {
            self.ground_first = true;
            return true;
        }
        false
    }

    /// The final reward's case.
    pub fn case(&self) -> ContactCase {
        if self.ground_first {
            ContactCase::GroundFirst
        } else if self.in_cup {
            ContactCase::InCup
        } else if self.table || self.cup_rim || self.wall {
            ContactCase::Table
        } else {
            ContactCase::NoContact
        }
    }
}

/// What the final reward reads.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FinalState {
    /// The smallest ball–cup-top distance over the steps so far, this one included (m).
    pub min_top_dist: f64,
    /// The ball–cup-bottom distance now (m).
    pub bottom_dist: f64,
    /// The ball–cup distance at the first ground contact, if the ball hit the ground first
    /// (m).
    pub ground_dist: Option<f64>,
    /// The contact history.
    pub contacts: BallContacts,
    /// The action-cost quantity of the final reward (Σ ã² of the last step, or the
    /// rollout mean; see [`BeerPongCoeffs`]).
    pub ctrl_sq: f64,
}

/// The beer-pong reward terms of one step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct BeerPongTerms {
    /// The action cost (`−step_ctrl Σã²` before the last step, `−final_ctrl …` at it).
    pub ctrl: f64,
    /// The final reward's task part (offset and distances), 0 before the last step.
    pub task: f64,
    /// The release penalty, 0 before the last step.
    pub release: f64,
    /// Sum of the terms.
    pub total: f64,
}

/// The reward of a step before the last: `−step_ctrl Σ ã²`.
pub fn step_cost(ctrl_sq: f64, c: &BeerPongCoeffs) -> BeerPongTerms {
    let ctrl = -c.step_ctrl * ctrl_sq;
    BeerPongTerms {
        ctrl,
        task: 0.0,
        release: 0.0,
        total: ctrl,
    }
}

/// The release penalty of a release time `b` (s): `−30 − 10 (b − 0.1)²` below 0.1 s,
/// `−30 − 10 (b − 1)²` above 1 s, else 0.
pub fn release_penalty(b: f64, c: &BeerPongCoeffs) -> f64 {
    if b < c.release_min {
        -c.release_offset - c.release_weight * (b - c.release_min).powi(2)
    } else if b > c.release_max {
        -c.release_offset - c.release_weight * (b - c.release_max).powi(2)
    } else {
        0.0
    }
}

/// The last step's reward: the final reward of the contact case plus the release penalty
/// for release time `release_time` (s).
pub fn final_reward(s: &FinalState, release_time: f64, c: &BeerPongCoeffs) -> BeerPongTerms {
    let k = c.case(s.contacts.case());
    let ground = s.ground_dist.unwrap_or(0.0);
    let task = k.offset
        - k.min_top * s.min_top_dist.powi(2)
        - k.final_bottom * s.bottom_dist.powi(2)
        - k.ground * ground.powi(2);
    let ctrl = -c.final_ctrl * s.ctrl_sq;
    let release = release_penalty(release_time, c);
    BeerPongTerms {
        ctrl,
        task,
        release,
        total: ctrl + task + release,
    }
}

/// What a beer-pong step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BeerPongInfo {
    /// The reward terms (of the last simulated step for the step-based form's final step).
    pub terms: BeerPongTerms,
    /// The contact history.
    pub contacts: BallContacts,
    /// Ball position (m).
    pub ball_pos: [f64; 3],
    /// Ball–cup-top distance (m).
    pub top_dist: f64,
    /// Ball–cup-bottom distance (m).
    pub bottom_dist: f64,
    /// The smallest ball–cup-top distance so far (m).
    pub min_top_dist: f64,
    /// The ball is still pinned to the hand.
    pub ball_held: bool,
    /// The release time of this episode (s).
    pub release_time: f64,
    /// The final reward was paid at this step.
    pub final_step: bool,
    /// The robot touched the table (the episode ends).
    pub robot_table_contact: bool,
    /// The ball is in the cup at the final step.
    pub success: bool,
    /// The simulation failed during this step.
    pub unstable: bool,
    /// Control steps of the 300-step grid simulated in this episode.
    pub num_steps: usize,
}

impl StepInfo for BeerPongInfo {
    fn success(&self) -> bool {
        self.success
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("ball_cup_top_dist", self.top_dist));
        out.push(("ball_cup_bottom_dist", self.bottom_dist));
        out.push(("min_ball_cup_top_dist", self.min_top_dist));
        out.push(("release_time", self.release_time));
        out.push(("ball_in_cup", f64::from(u8::from(self.contacts.in_cup))));
        out.push((
            "table_contact_first",
            f64::from(u8::from(!self.contacts.ground_first)),
        ));
    }
}

/// Geom classes for the contact pass.
const G_OTHER: u8 = 0;
const G_BALL: u8 = 1;
const G_TABLE: u8 = 2;
const G_RIM: u8 = 3;
const G_WALL: u8 = 4;
const G_CUP_BASE: u8 = 5;
const G_GROUND: u8 = 6;
const G_ROBOT: u8 = 7;

/// The result of one control step of the 300-step grid.
struct Advance {
    reward: f64,
    terminated: bool,
    info: BeerPongInfo,
}

/// The beer-pong task (step-based and episodic side).
#[derive(Debug)]
pub struct BeerPong {
    config: BeerPongConfig,
    spec: StepSpec,
    sim: Sim,
    geom_class: Vec<u8>,
    cup_body: usize,
    cup_top_site: usize,
    cup_bottom_site: usize,
    hand_site: usize,
    seeds: SeedStream,
    context: [f64; CONTEXT_DIM],
    release_time: f64,
    /// The ball is held while the step index is below this (`B / dt`; exactly the fixed
    /// step for the step-based form).
    release_step: f64,
    contacts: BallContacts,
    min_top_dist: f64,
    ground_dist: Option<f64>,
    ctrl_sq_sum: f64,
    steps: usize,
    env_steps: usize,
    running: bool,
}

impl BeerPong {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The ball's position (m).
    pub fn ball_pos(&self) -> [f64; 3] {
        let q = self.sim.data().qpos();
        [q[7], q[8], q[9]]
    }

    /// The hand site the ball is held at (m).
    pub fn hand_pos(&self) -> [f64; 3] {
        self.sim.site_pos(self.hand_site)
    }

    /// The cup's top point (`cup_goal_table`, m).
    pub fn cup_top(&self) -> [f64; 3] {
        self.sim.site_pos(self.cup_top_site)
    }

    /// The cup's bottom point (`cup_goal_final_table`, m).
    pub fn cup_bottom(&self) -> [f64; 3] {
        self.sim.site_pos(self.cup_bottom_site)
    }

    /// The release time of the running episode (s).
    pub fn release_time(&self) -> f64 {
        self.release_time
    }

    /// Sets the release time of the running episode (s), as the black-box form does from
    /// its raw parameters.
    pub fn set_release_time(&mut self, b: f64) {
        self.release_time = b;
        self.release_step = b / DT;
    }

    fn set_fixed_release(&mut self) {
        let k = self.config.fixed_release_step;
        self.release_time = k as f64 * DT;
        self.release_step = k as f64;
    }

    /// The contacts in the current contact list.
    pub fn contacts_now(&self) -> ContactsSeen {
        let mut seen = ContactsSeen::default();
        for c in self.sim.data().contact() {
            let (a, b) = (
                self.geom_class[c.geom1 as usize],
                self.geom_class[c.geom2 as usize],
            );
            let other = if a == G_BALL {
                b
            } else if b == G_BALL {
                a
            } else {
                if (a == G_ROBOT && b == G_TABLE) || (a == G_TABLE && b == G_ROBOT) {
                    seen.robot_table = true;
                }
                continue;
            };
            match other {
                G_TABLE => seen.table = true,
                G_RIM => seen.cup_rim = true,
                G_WALL => seen.wall = true,
                G_CUP_BASE => seen.cup_base = true,
                G_GROUND => seen.ground = true,
                _ => {}
            }
        }
        seen
    }

    fn ball_held(&self) -> bool {
        (self.steps as f64) < self.release_step
    }

    /// Pins the ball to the hand site (position and the site's linear velocity).
    fn pin_ball(&mut self) {
        let pos = self.hand_pos();
        let mut vel = [0.0; 3];
        vel.copy_from_slice(&self.sim.data().sensordata()[..3]);
        self.sim.write_state(7, &pos, 7, &vel);
    }

    fn write_obs(&self, obs: &mut [f64]) {
        let d = self.sim.data();
        let q = &d.qpos()[..NUM_DOF];
        for i in 0..NUM_DOF {
            obs[i] = q[i].cos();
            obs[NUM_DOF + i] = q[i].sin();
        }
        obs[2 * NUM_DOF..3 * NUM_DOF].copy_from_slice(&d.qvel()[..NUM_DOF]);
        let ball = self.ball_pos();
        let (bottom, top) = (self.cup_bottom(), self.cup_top());
        for k in 0..3 {
            obs[21 + k] = ball[k] - bottom[k];
            obs[24 + k] = ball[k] - top[k];
        }
        obs[27..29].copy_from_slice(&self.context);
    }

    fn joint_ctrl_sq(&self, applied: &[f64; NUM_DOF]) -> f64 {
        let s: f64 = applied.iter().map(|a| a * a).sum();
        if self.config.coeffs.ctrl_mean_over_joints {
            s / NUM_DOF as f64
        } else {
            s
        }
    }

    /// One control step of the 300-step grid.
    fn advance(&mut self, action: &[f64]) -> Advance {
        let held = self.ball_held();
        let mut applied = [0.0; NUM_DOF];
        let mut unstable = false;
        let mut robot_table = false;
        for _ in 0..SUBSTEPS {
            {
                let d = self.sim.data_mut();
                let bias = &d.qfrc_bias()[..NUM_DOF];
                for i in 0..NUM_DOF {
                    applied[i] = action[i] + bias[i] / GEARS[i];
                }
                d.ctrl_mut().copy_from_slice(&applied);
            }
            unstable |= self.sim.step_frames();
            if held {
                self.pin_ball();
            }
            let seen = self.contacts_now();
            self.contacts.update(&seen);
            robot_table |= seen.robot_table;
        }
        if !self.sim.state_is_finite() {
            unstable = true;
        }
        self.steps += 1;
        let ball = self.ball_pos();
        let (top, bottom) = (self.cup_top(), self.cup_bottom());
        let top_dist = dist3(ball, top);
        let bottom_dist = dist3(ball, bottom);
        let mut info = BeerPongInfo {
            contacts: self.contacts,
            ball_pos: ball,
            top_dist,
            bottom_dist,
            ball_held: held,
            release_time: self.release_time,
            unstable,
            num_steps: self.steps,
            ..BeerPongInfo::default()
        };
        if unstable {
            // The reference's simulation failure: −30, the episode ends, no final reward.
            self.sim.reset_data();
            self.sim.forward();
            info.min_top_dist = self.min_top_dist;
            info.terms = BeerPongTerms {
                total: self.config.coeffs.crash_reward,
                ..BeerPongTerms::default()
            };
            return Advance {
                reward: self.config.coeffs.crash_reward,
                terminated: true,
                info,
            };
        }
        self.min_top_dist = self.min_top_dist.min(top_dist);
        if self.contacts.ground_first && self.ground_dist.is_none() {
            let to = match self.config.coeffs.ground_distance_to {
                GroundDistanceTo::CupTop => top_dist,
                GroundDistanceTo::CupBottom => bottom_dist,
            };
            self.ground_dist = Some(to);
        }
        let ctrl_sq = self.joint_ctrl_sq(&applied);
        self.ctrl_sq_sum += ctrl_sq;
        let robot_table = robot_table && self.config.end_on_robot_table_contact;
        let last = self.steps >= MAX_STEPS || robot_table;
        let c = &self.config.coeffs;
        let terms = if last {
            let final_ctrl = if c.final_ctrl_over_rollout {
                self.ctrl_sq_sum / self.steps as f64
            } else {
                ctrl_sq
            };
            final_reward(
                &FinalState {
                    min_top_dist: self.min_top_dist,
                    bottom_dist,
                    ground_dist: self.ground_dist,
                    contacts: self.contacts,
                    ctrl_sq: final_ctrl,
                },
                self.release_time,
                c,
            )
        } else {
            step_cost(ctrl_sq, c)
        };
        info.terms = terms;
        info.min_top_dist = self.min_top_dist;
        info.final_step = last;
        info.robot_table_contact = robot_table;
        info.success = last && self.contacts.in_cup;
        Advance {
            reward: if terms.total.is_finite() {
                terms.total
            } else {
                c.crash_reward
            },
            terminated: robot_table,
            info,
        }
    }
}

impl Env for BeerPong {
    type Config = BeerPongConfig;
    type Info = BeerPongInfo;

    fn new(config: &BeerPongConfig, seed: u64) -> Result<Self, EnvError> {
        let sim = Sim::new(model_files::BEER_PONG, 1)?;
        let m = sim.model();
        sim.expect_size("nu", NUM_DOF, m.nu() as usize)?;
        sim.expect_size("nq", NUM_DOF + 3, m.nq() as usize)?;
        sim.expect_size("nv", NUM_DOF + 3, m.nv() as usize)?;
        sim.expect_size("nsensordata", 3, m.nsensordata() as usize)?;
        sim.expect_size("ball x qpos address", NUM_DOF, sim.joint_qpos_adr("tar:x")?)?;
        if m.opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "beer pong model timestep {} is not {TIMESTEP}",
                    m.opt().timestep
                ),
            });
        }
        for (i, &g) in GEARS.iter().enumerate() {
            if m.actuator_gear()[i][0] != g {
                return Err(EnvError::InvalidConfig {
                    what: format!(
                        "beer pong actuator {i} has gear {}, expected {g}",
                        m.actuator_gear()[i][0]
                    ),
                });
            }
        }
        let mut geom_class = vec![G_OTHER; m.ngeom() as usize];
        geom_class[sim.geom_id("ball_geom")?] = G_BALL;
        geom_class[sim.geom_id("table")?] = G_TABLE;
        geom_class[sim.geom_id("table_contact_geom")?] = G_TABLE;
        geom_class[sim.geom_id("wall")?] = G_WALL;
        geom_class[sim.geom_id("cup_base_table_contact")?] = G_CUP_BASE;
        geom_class[sim.geom_id("ground")?] = G_GROUND;
        for name in CUP_RIM_GEOMS {
            geom_class[sim.geom_id(name)?] = G_RIM;
        }
        for name in ROBOT_GEOMS {
            geom_class[sim.geom_id(name)?] = G_ROBOT;
        }
        let max_steps = match config.form {
            BeerPongForm::Episodic => MAX_STEPS,
            BeerPongForm::StepBased => config.fixed_release_step + 1,
        };
        if config.fixed_release_step >= MAX_STEPS {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "beer pong release step {} is not below {MAX_STEPS}",
                    config.fixed_release_step
                ),
            });
        }
        let spec = StepSpec {
            name: "beer_pong".into(),
            obs_dim: OBS_DIM,
            act_dim: NUM_DOF,
            max_steps,
            dt: DT,
        };
        Ok(Self {
            config: config.clone(),
            spec,
            geom_class,
            cup_body: sim.body_id("cup_table")?,
            cup_top_site: sim.site_id("cup_goal_table")?,
            cup_bottom_site: sim.site_id("cup_goal_final_table")?,
            hand_site: sim.site_id("init_ball_pos")?,
            sim,
            seeds: SeedStream::new(seed),
            context: [0.0; CONTEXT_DIM],
            release_time: config.fixed_release_step as f64 * DT,
            release_step: config.fixed_release_step as f64,
            contacts: BallContacts::default(),
            min_top_dist: f64::INFINITY,
            ground_dist: None,
            ctrl_sq_sum: 0.0,
            steps: 0,
            env_steps: 0,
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
        context[0] = uniform(rng, CUP_X_RANGE.0, CUP_X_RANGE.1);
        context[1] = uniform(rng, CUP_Y_RANGE.0, CUP_Y_RANGE.1);
    }

    fn reset_with_context(
        &mut self,
        context: &[f64],
        _episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError> {
        check_len("beer pong context", CONTEXT_DIM, context.len())?;
        check_finite("beer pong context", context)?;
        check_len("beer pong observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        self.sim
            .set_body_pos(self.cup_body, [context[0], context[1], CUP_Z])?;
        self.sim.reset_data();
        self.sim.data_mut().qpos_mut()[..NUM_DOF].copy_from_slice(&START_POS);
        self.sim.forward();
        let hand = self.hand_pos();
        self.sim.data_mut().qpos_mut()[7..10].copy_from_slice(&hand);
        self.sim.forward();
        self.set_fixed_release();
        self.contacts = BallContacts::default();
        self.min_top_dist = f64::INFINITY;
        self.ground_dist = None;
        self.ctrl_sq_sum = 0.0;
        self.steps = 0;
        self.env_steps = 0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<BeerPongInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("beer pong action", NUM_DOF, action.len())?;
        check_finite("beer pong action", action)?;
        check_len("beer pong observation", OBS_DIM, obs.len())?;
        self.env_steps += 1;
        let collapse = self.config.form == BeerPongForm::StepBased
            && self.steps >= self.config.fixed_release_step;
        let zero = [0.0; NUM_DOF];
        // The step-based form simulates the rest of the episode with zero action in this
        // one step (the given action is ignored, as in the reference) and returns the sum
        // of the rewards.
        let mut adv = self.advance(if collapse { &zero } else { action });
        if collapse {
            let mut total = adv.reward;
            while !adv.terminated && !adv.info.final_step {
                adv = self.advance(&zero);
                total += adv.reward;
            }
            adv.reward = total;
        }
        let ended = adv.terminated || adv.info.final_step;
        self.write_obs(obs);
        if ended {
            self.running = false;
        }
        // The step-based form's final step is the end of the task, not a time limit.
        let terminated = adv.terminated || (collapse && ended);
        Ok(Step {
            reward: adv.reward,
            terminated,
            truncated: ended && !terminated,
            info: adv.info,
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

impl EpisodicTask for BeerPong {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP with 2 learned + 2 zero-start basis functions per joint, bandwidth 3, and the
    /// learned duration τ ∈ [2 dt, 3 s] first (1 + 14 = 15 parameters); τ is also the
    /// release time. PD gains [`BB_P_GAINS`], [`BB_D_GAINS`].
    fn default_black_box(_config: &BeerPongConfig) -> BlackBoxConfig {
        let duration = MAX_STEPS as f64 * DT;
        BlackBoxConfig {
            mp: MpConfig::Promp(ProMpConfig {
                common: MpCommon {
                    num_dof: NUM_DOF,
                    num_basis: 2,
                    num_basis_zero_start: 2,
                    num_basis_zero_goal: 0,
                    basis_bandwidth_factor: 3.0,
                    weight_scale: 1.0,
                    learn_tau: true,
                    tau_bounds: Some((2.0 * DT, duration)),
                    duration,
                    dt: DT,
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
        NUM_DOF
    }

    fn current_state(&self, pos: &mut [f64], vel: &mut [f64]) {
        let d = self.sim.data();
        pos.copy_from_slice(&d.qpos()[..NUM_DOF]);
        vel.copy_from_slice(&d.qvel()[..NUM_DOF]);
    }

    /// The release time is the raw (unclipped) τ, the first parameter.
    fn begin_episode(&mut self, raw_params: &[f64]) -> Result<(), EnvError> {
        match raw_params.first() {
            Some(&b) => {
                self.set_release_time(b);
                Ok(())
            }
            None => Err(EnvError::Shape {
                what: "beer pong parameters (release time first)",
                expected: 1,
                got: 0,
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    fn final_state(contacts: BallContacts) -> FinalState {
        FinalState {
            min_top_dist: 0.5,
            bottom_dist: 0.2,
            ground_dist: None,
            contacts,
            ctrl_sq: 3.0,
        }
    }

    #[test]
    fn every_contact_case_pays_its_coefficients() {
        let c = BeerPongCoeffs::code();
        // 0.5² = 0.25, 0.2² = 0.04, ground 0.3² = 0.09, ctrl 1e-4 · 3; release 0.5 s: free.
        let ctrl = -3e-4;
        let ground = BallContacts {
            ground_first: true,
            in_cup: true,
            ..BallContacts::default()
        };
        let s = FinalState {
            ground_dist: Some(0.3),
            ..final_state(ground)
        };
        assert_eq!(ground.case(), ContactCase::GroundFirst, "ground first wins");
        let t = final_reward(&s, 0.5, &c);
        let want = -4.0 - 0.25 - 0.5 * 0.04 - 2.0 * 0.09 + ctrl;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        let none = BallContacts::default();
        assert_eq!(none.case(), ContactCase::NoContact);
        let t = final_reward(&final_state(none), 0.5, &c);
        let want = -4.0 - 0.25 - 0.5 * 0.04 + ctrl;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        for table in [
            BallContacts {
                table: true,
                ..none
            },
            BallContacts {
                cup_rim: true,
                ..none
            },
            BallContacts { wall: true, ..none },
        ] {
            assert_eq!(table.case(), ContactCase::Table);
            let t = final_reward(&final_state(table), 0.5, &c);
            let want = -2.0 - 0.25 - 0.5 * 0.04 + ctrl;
            assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        }
        let cup = BallContacts {
            table: true,
            in_cup: true,
            ..none
        };
        assert_eq!(cup.case(), ContactCase::InCup);
        let t = final_reward(&final_state(cup), 0.5, &c);
        let want = -0.04 + ctrl;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
    }

    #[test]
    fn release_penalties_outside_the_window() {
        let c = BeerPongCoeffs::code();
        assert_eq!(release_penalty(0.1, &c), 0.0);
        assert_eq!(release_penalty(1.0, &c), 0.0);
        assert_eq!(release_penalty(0.62, &c), 0.0);
        // 0.02 s: −30 − 10 · 0.08²; 2.5 s: −30 − 10 · 1.5².
        assert!((release_penalty(0.02, &c) - (-30.0 - 10.0 * 0.0064)).abs() < TOL);
        assert!((release_penalty(2.5, &c) - (-30.0 - 22.5)).abs() < TOL);
        let t = final_reward(&final_state(BallContacts::default()), 2.5, &c);
        assert!((t.release - (-52.5)).abs() < TOL, "{t:?}");
        assert!((t.total - (-4.0 - 0.25 - 0.02 - 3e-4 - 52.5)).abs() < TOL);
    }

    #[test]
    fn step_cost_is_the_sum_of_squared_controls() {
        let c = BeerPongCoeffs::code();
        assert!((step_cost(2.5, &c).total + 0.025).abs() < TOL);
    }

    #[test]
    fn the_ground_counts_only_before_anything_else() {
        let mut b = BallContacts::default();
        // Table and ground in the same list: the table comes first.
        assert!(!b.update(&ContactsSeen {
            table: true,
            ground: true,
            ..ContactsSeen::default()
        }));
        assert!(!b.ground_first && b.table);
        let mut b = BallContacts::default();
        assert!(b.update(&ContactsSeen {
            ground: true,
            ..ContactsSeen::default()
        }));
        // A later cup-base contact is recorded but the case stays ground first.
        assert!(!b.update(&ContactsSeen {
            cup_base: true,
            ..ContactsSeen::default()
        }));
        assert!(b.in_cup && b.ground_first);
        assert_eq!(b.case(), ContactCase::GroundFirst);
    }
}
