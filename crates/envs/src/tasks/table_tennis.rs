//! Table tennis (Table 6): return an incoming ball to a goal on the opponent's side with a
//! 7-DoF Barrett WAM holding a bat.
//!
//! - Model `table_tennis/xml/table_tennis_env.xml`: motor gears [150, 125, 40, 60, 5, 5,
//!   2], control ±1 (MuJoCo clamps it; no gravity compensation), timestep 0.002, frame
//!   skip 4 → dt 0.008 s, at most 350 steps.
//! - Reset: arm `q = [0, 0, 0, 1.5, 0, 0, 1.5]` at rest; ball `qpos = (x, y, 1.75)` (the
//!   body sits 0.1 higher), velocity (2.5, 0, 0.5), x ∈ [−1, −0.2], y ∈ [−0.65, 0.65],
//!   redrawn until [`is_init_state_valid`]; then the goal, x ∈ [−1, −0.2], y ∈ [−0.65,
//!   0.65] (the appendix's [−1.2, −0.2] × [−0.6, 0.6] is [`GoalRange::Appendix`]).
//!   Context (4): ball start xy, goal xy. Observation (19): q (7), q̇ (7), ball `qpos` (3),
//!   goal (2).
//! - Contacts and distances after every substep ([`Rally`]): a hit is a ball contact with
//!   `bat` or `bat_back`; before a hit a floor contact ends the episode; after it the first
//!   floor or table contact is the landing (at the ball geom's position) and ends the
//!   episode.
//! - Reward at the terminal step only ([`terminal_reward`]): with `d = min ‖ball − bat‖`
//!   over all substeps, no hit `0.2 (1 − tanh d²)`; hit without landing `2 (1 − tanh d²) +
//!   (1 − tanh min_t ‖ball_xy − goal‖²)`; landed `2 (1 − tanh d²) + 4 (1 − tanh
//!   ‖landing_xy − goal‖²) + 1[landing x < 0]`. A simulation failure: −25, the episode
//!   ends.
//! - Success: after a hit the ball lands on the table at x < 0 within 0.2 m of the goal.
//! - Black-box: the desired trajectory is checked before simulating
//!   ([`trajectory_penalty`]): learned τ and delay outside their bounds or a desired joint
//!   position outside [`JOINT_LOW`, `JOINT_HIGH`] rejects it with the penalty
//!   `−[3 (τ excess) + 3 (delay excess) + mean (q_d − high)₊ + mean (low − q_d)₊]`.
//! - The policy gives τ and the delay in normalised units ([`TimeParams::Normalised`],
//!   the default): u = 0 is the middle of each range and |u| ≤ 2 the range, so the
//!   initial policy (mean 0, std 1) draws mostly valid times; in seconds
//!   ([`TimeParams::Seconds`], the reference's wrapper read literally) it draws ≈ 0.6 %.
//!   A rejected episode counts [`MAX_STEPS`] interactions against the budget and reports
//!   no hit and a landing error of 10 m. [`black_box`] builds the black-box form with
//!   both.

use serde::{Deserialize, Serialize};

use movprim::{MovementPrimitive, MpCommon, MpConfig, ProMpConfig};

use crate::api::StepSpec;
use crate::assets::model_files;
use crate::blackbox::{
    BlackBox, BlackBoxConfig, DesiredVelocity, ParamMap, RegisteredBlackBox, Rejection, TimeGrid,
};
use crate::env::{
    Env, EpisodicTask, PdGains, Step, StepInfo, TrajectoryCheck, check_finite, check_len,
};
use crate::math::dist3;
use crate::rng::{SeedStream, TaskRng, uniform};
use crate::sim::Sim;
use crate::{EnvError, Metric};

/// Arm joints.
pub const NUM_DOF: usize = 7;
/// Control steps at most.
pub const MAX_STEPS: usize = 350;
/// MuJoCo substeps per control step.
pub const FRAME_SKIP: usize = 4;
/// The model's timestep (s); checked against the loaded model.
pub const TIMESTEP: f64 = 0.002;
/// Observation length.
pub const OBS_DIM: usize = 19;
/// Context length: ball start xy, goal xy.
pub const CONTEXT_DIM: usize = 4;
/// Arm joint positions at reset (rad).
pub const START_POS: [f64; NUM_DOF] = [0.0, 0.0, 0.0, 1.5, 0.0, 0.0, 1.5];
/// Motor gears (N·m per unit control), checked against the model.
pub const GEARS: [f64; NUM_DOF] = [150.0, 125.0, 40.0, 60.0, 5.0, 5.0, 2.0];
/// The ball's start height (its `qpos` z, m).
pub const BALL_START_Z: f64 = 1.75;
/// The ball's start velocity (m/s).
pub const BALL_START_VEL: [f64; 3] = [2.5, 0.0, 0.5];
/// Range of the ball's start x (m).
pub const BALL_X_RANGE: (f64, f64) = (-1.0, -0.2);
/// Range of the ball's start y (m).
pub const BALL_Y_RANGE: (f64, f64) = (-0.65, 0.65);
/// Lower bounds of the desired joint positions (rad).
pub const JOINT_LOW: [f64; NUM_DOF] = [-2.6, -2.0, -2.8, -0.9, -4.8, -1.6, -2.2];
/// Upper bounds of the desired joint positions (rad).
pub const JOINT_HIGH: [f64; NUM_DOF] = [2.6, 2.0, 2.8, 3.1, 1.3, 1.6, 2.2];
/// Bounds of the learned duration τ (s).
pub const TAU_BOUNDS: (f64, f64) = (0.8, 1.5);
/// Bounds of the learned start delay (s).
pub const DELAY_BOUNDS: (f64, f64) = (0.05, 0.15);
/// Black-box proportional gains.
pub const BB_P_GAINS: [f64; NUM_DOF] = [0.5, 2.0, 1.0, 2.0, 0.5, 2.0, 0.5];
/// Black-box derivative gains.
pub const BB_D_GAINS: [f64; NUM_DOF] = [0.05, 0.2, 0.1, 0.2, 0.05, 0.2, 0.05];
/// The landing distance reported without a landing (m), as the reference.
pub const NO_LANDING_DIST: f64 = 10.0;

/// Height of the table surface used by the validity check (m).
const TABLE_HEIGHT: f64 = 0.77;
/// Height of the net used by the validity check (m).
const NET_HEIGHT: f64 = 0.1;
/// The validity check's table end in x (m).
const TABLE_X_MAX: f64 = 1.1;
/// The validity check's table sides in y (m).
const TABLE_Y_RANGE: (f64, f64) = (-0.6, 0.6);
/// Gravity of the validity check (m/s²).
const G: f64 = 9.81;

/// The reference's check that a ball start state flies over the net and lands on the
/// robot's half of the table (a ballistic estimate; `state` = position (`qpos`) and
/// velocity).
pub fn is_init_state_valid(state: &[f64; 6]) -> bool {
    let [x, y, z0, vx, vy, vz] = *state;
    let z = z0 - TABLE_HEIGHT + 0.1;
    if x > -0.2 || vx < 0.0 {
        return false;
    }
    let net_disc = 4.0 * vz * vz / (G * G) - 8.0 * (NET_HEIGHT - z) / G;
    let t_net = (2.0 * vz / G + net_disc.sqrt()) / 2.0;
    // As in the reference, a NaN time (a start below the net's height) passes this test.
    if x + vx * t_net < 0.05 {
        return false;
    }
    let t_land = (2.0 * vz / G + (4.0 * vz * vz / (G * G) + 8.0 * z / G).sqrt()) / 2.0;
    if x + vx * t_land > TABLE_X_MAX {
        return false;
    }
    let y_land = y + vy * t_land;
    !(y_land > TABLE_Y_RANGE.1 || y_land < TABLE_Y_RANGE.0)
}

/// Where goals are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum GoalRange {
    /// x ∈ [−1, −0.2], y ∈ [−0.65, 0.65] (the code).
    #[default]
    Code,
    /// x ∈ [−1.2, −0.2], y ∈ [−0.6, 0.6] (the appendix).
    Appendix,
}

impl GoalRange {
    /// The x and y ranges (m).
    pub fn ranges(self) -> ((f64, f64), (f64, f64)) {
        match self {
            GoalRange::Code => ((-1.0, -0.2), (-0.65, 0.65)),
            GoalRange::Appendix => ((-1.2, -0.2), (-0.6, 0.6)),
        }
    }
}

/// Coefficients of the table-tennis reward and trajectory penalty.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TableTennisCoeffs {
    /// Weight of `1 − tanh d²` without a hit.
    pub no_hit: f64,
    /// Weight of `1 − tanh d²` after a hit.
    pub hit: f64,
    /// Weight of `1 − tanh min ‖ball_xy − goal‖²` (hit, not landed).
    pub near_goal: f64,
    /// Weight of `1 − tanh ‖landing_xy − goal‖²` (landed).
    pub landing: f64,
    /// Bonus for a landing at x < 0 (the ball crossed the net).
    pub net_bonus: f64,
    /// Reward of a step whose simulation failed (the episode ends).
    pub unstable_reward: f64,
    /// Success radius around the goal (m).
    pub success_radius: f64,
    /// Weight of the τ and delay excess in the trajectory penalty.
    pub time_excess: f64,
    /// Average the joint-bound excess over all entries (the code) instead of summing it
    /// (the appendix).
    pub joint_excess_mean: bool,
}

impl Default for TableTennisCoeffs {
    fn default() -> Self {
        Self {
            no_hit: 0.2,
            hit: 2.0,
            near_goal: 1.0,
            landing: 4.0,
            net_bonus: 1.0,
            unstable_reward: -25.0,
            success_radius: 0.2,
            time_excess: 3.0,
            joint_excess_mean: true,
        }
    }
}

impl TableTennisCoeffs {
    /// The appendix's trajectory penalty: the joint excess summed, no time terms (the
    /// appendix learns τ and the delay but prints no penalty for them).
    pub fn appendix() -> Self {
        Self {
            time_excess: 0.0,
            joint_excess_mean: false,
            ..Self::default()
        }
    }
}

/// Units in which the policy gives the learned duration τ and start delay (the first two
/// of the 23 parameters).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TimeParams {
    /// Normalised: `value = centre + half_width / TIME_SIGMAS · u` per time parameter,
    /// so u = 0 is the middle of the valid range and the range is |u| ≤ [`TIME_SIGMAS`]:
    /// a policy with mean 0 and standard deviation 1 (the initial one) draws a valid
    /// start time and duration with probability (2Φ(2) − 1)² ≈ 0.911. The weights are
    /// not mapped.
    #[default]
    Normalised,
    /// Seconds, as the reference's black-box wrapper reads them: the initial policy's
    /// mean 0 s lies below both ranges ([0.8, 1.5] s, [0.05, 0.15] s), and only
    /// ≈ 0.6 % of its draws have both inside.
    Seconds,
}

/// Half-widths of the valid range per unit of a normalised time parameter: the valid
/// range is ±2 standard deviations of the initial policy.
pub const TIME_SIGMAS: f64 = 2.0;

/// Configuration of the table-tennis task.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TableTennisConfig {
    /// Reward and penalty coefficients.
    pub coeffs: TableTennisCoeffs,
    /// Where goals are drawn.
    pub goal_range: GoalRange,
    /// Bounds of the learned duration τ (s), for the primitive and the validity check.
    pub tau_bounds: (f64, f64),
    /// Bounds of the learned start delay (s).
    pub delay_bounds: (f64, f64),
    /// Units of the learned τ and delay in the policy's parameter vector.
    pub time_params: TimeParams,
    /// Interactions a rejected (not simulated) episode counts against the budget.
    /// Default: the horizon, [`MAX_STEPS`], so that the budget bounds the number of
    /// episodes whatever the policy draws (the reference's wrapper reports a trajectory
    /// length of 1 for it; 0 would let a policy that only draws invalid trajectories
    /// run forever).
    pub rejected_episode_steps: usize,
}

impl Default for TableTennisConfig {
    fn default() -> Self {
        Self {
            coeffs: TableTennisCoeffs::default(),
            goal_range: GoalRange::Code,
            tau_bounds: TAU_BOUNDS,
            delay_bounds: DELAY_BOUNDS,
            time_params: TimeParams::Normalised,
            rejected_episode_steps: MAX_STEPS,
        }
    }
}

impl TableTennisConfig {
    /// The appendix as printed: its goal range and its trajectory penalty.
    pub fn appendix() -> Self {
        Self {
            coeffs: TableTennisCoeffs::appendix(),
            goal_range: GoalRange::Appendix,
            ..Self::default()
        }
    }

    /// The reference's black-box interface read literally: τ and delay in seconds, and a
    /// rejected episode counts no interactions (the specification's "costs no
    /// simulation"). It still reports the rejected episode's metrics
    /// ([`Self::rejection`]).
    pub fn literal() -> Self {
        Self {
            time_params: TimeParams::Seconds,
            rejected_episode_steps: 0,
            ..Self::default()
        }
    }

    /// The parameter map of the black-box form with primitive `mp`: for
    /// [`TimeParams::Normalised`] its learned τ (first) and delay (next) are mapped from
    /// normalised units onto this configuration's bounds, the weights are not; `None`
    /// for [`TimeParams::Seconds`] or a primitive that learns neither.
    pub fn param_map(&self, mp: &MovementPrimitive) -> Option<ParamMap> {
        if self.time_params == TimeParams::Seconds || !(mp.learns_tau() || mp.learns_delay()) {
            return None;
        }
        let mut map = ParamMap::identity(mp.num_params());
        let learned = [
            (mp.learns_tau(), self.tau_bounds),
            (mp.learns_delay(), self.delay_bounds),
        ];
        for (i, (_, (lo, hi))) in learned.into_iter().filter(|(l, _)| *l).enumerate() {
            map.offset[i] = 0.5 * (lo + hi);
            map.scale[i] = 0.5 * (hi - lo) / TIME_SIGMAS;
        }
        Some(map)
    }

    /// What a rejected episode reports: [`Self::rejected_episode_steps`] interactions,
    /// and the metrics the reference reports for it (no hit, not returned, landing
    /// error 10 m; `min_ball_bat_dist` is left out, so its mean is over simulated
    /// episodes).
    pub fn rejection(&self) -> Rejection {
        Rejection {
            steps: self.rejected_episode_steps,
            metrics: vec![
                ("hit_ball", 0.0),
                ("ball_returned", 0.0),
                ("land_dist_error", NO_LANDING_DIST),
            ],
        }
    }
}

/// The black-box form of the task with its parameter map and rejection accounting (see
/// [`TableTennisConfig::param_map`] and [`TableTennisConfig::rejection`]); `bb` is
/// usually [`EpisodicTask::default_black_box`], `threads` as in [`BlackBox::new`].
pub fn black_box(
    name: &str,
    config: &TableTennisConfig,
    bb: BlackBoxConfig,
    threads: usize,
) -> Result<BlackBox<TableTennis>, EnvError> {
    let b = BlackBox::<TableTennis>::new(name, config, bb, threads)?;
    let map = config.param_map(b.mp());
    let b = b.with_rejection(config.rejection());
    match map {
        Some(map) => b.with_param_map(map),
        None => Ok(b),
    }
}

impl RegisteredBlackBox for TableTennis {
    fn registered_black_box(
        name: &str,
        config: &TableTennisConfig,
        bb: BlackBoxConfig,
        threads: usize,
    ) -> Result<BlackBox<TableTennis>, EnvError> {
        black_box(name, config, bb, threads)
    }
}

/// The rally's state: hit, landing, and the distances the reward needs, updated after
/// every substep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Rally {
    /// The bat touched the ball.
    pub hit: bool,
    /// The ball touched the floor or the table after the hit.
    pub contact_after_hit: bool,
    /// Where (the ball geom, after a hit) or, before a hit, where the ball's body was when
    /// it touched the floor.
    pub landing: Option<[f64; 3]>,
    /// After the hit the ball landed on the table at x < 0.
    pub returned: bool,
    /// Smallest ball–bat distance over the substeps (m).
    pub min_ball_bat: f64,
    /// Smallest ball–goal distance in the plane over the substeps (m).
    pub min_ball_goal_xy: f64,
    /// The episode is over.
    pub terminated: bool,
}

impl Default for Rally {
    fn default() -> Self {
        Self {
            hit: false,
            contact_after_hit: false,
            landing: None,
            returned: false,
            min_ball_bat: f64::INFINITY,
            min_ball_goal_xy: f64::INFINITY,
            terminated: false,
        }
    }
}

/// The contacts of the ball in one contact list.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct BallContactsNow {
    /// With `bat` or `bat_back`.
    pub bat: bool,
    /// With the floor.
    pub floor: bool,
    /// With the table top.
    pub table: bool,
}

/// The positions one substep reports.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SubstepState {
    /// The ball body's position (m).
    pub ball_body: [f64; 3],
    /// The ball geom's position (m; the same point, kept apart as the reference reads
    /// both).
    pub ball_geom: [f64; 3],
    /// The `bat` geom's position (m).
    pub bat: [f64; 3],
}

impl Rally {
    /// Adds one substep, in the reference's order: the hit, a floor contact before it, the
    /// first floor (then table) contact after it, then the distances.
    pub fn update(&mut self, seen: &BallContactsNow, s: &SubstepState, goal: [f64; 2]) {
        if !self.hit {
            self.hit = seen.bat;
            if !self.hit && seen.floor {
                self.landing = Some(s.ball_body);
                self.terminated = true;
            }
        }
        if self.hit && !self.contact_after_hit {
            if seen.floor {
                self.contact_after_hit = true;
                self.landing = Some(s.ball_geom);
                self.terminated = true;
            } else if seen.table {
                self.contact_after_hit = true;
                self.landing = Some(s.ball_geom);
                self.returned = s.ball_geom[0] < 0.0;
                self.terminated = true;
            }
        }
        self.min_ball_bat = self.min_ball_bat.min(dist3(s.ball_body, s.bat));
        let (dx, dy) = (s.ball_body[0] - goal[0], s.ball_body[1] - goal[1]);
        self.min_ball_goal_xy = self.min_ball_goal_xy.min((dx * dx + dy * dy).sqrt());
    }

    /// The landing's distance to the goal in the plane, 10 without a landing.
    pub fn landing_dist(&self, goal: [f64; 2]) -> f64 {
        match self.landing {
            Some(p) => ((p[0] - goal[0]).powi(2) + (p[1] - goal[1]).powi(2)).sqrt(),
            None => NO_LANDING_DIST,
        }
    }

    /// Success: returned to the table at x < 0 within the radius of the goal.
    pub fn success(&self, goal: [f64; 2], c: &TableTennisCoeffs) -> bool {
        self.returned && self.landing_dist(goal) < c.success_radius
    }
}

/// Which branch of the terminal reward applies.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RewardBranch {
    /// The bat never touched the ball.
    NoHit,
    /// Hit, but the episode ended before the ball touched the floor or the table.
    HitNotLanded,
    /// Hit and landed on the floor or the table.
    Landed,
}

/// The terminal reward terms.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TableTennisTerms {
    /// The ball–bat term.
    pub bat: f64,
    /// The goal term (closest approach or landing).
    pub goal: f64,
    /// The net bonus.
    pub net: f64,
    /// Sum of the terms.
    pub total: f64,
}

/// The branch of a rally's terminal reward.
pub fn reward_branch(r: &Rally) -> RewardBranch {
    if !r.hit {
        RewardBranch::NoHit
    } else if r.landing.is_none() {
        RewardBranch::HitNotLanded
    } else {
        RewardBranch::Landed
    }
}

/// The reward at the terminal step.
pub fn terminal_reward(r: &Rally, goal: [f64; 2], c: &TableTennisCoeffs) -> TableTennisTerms {
    let near = |d: f64| 1.0 - (d * d).tanh();
    let mut t = TableTennisTerms::default();
    match reward_branch(r) {
        RewardBranch::NoHit => t.bat = c.no_hit * near(r.min_ball_bat),
        RewardBranch::HitNotLanded => {
            t.bat = c.hit * near(r.min_ball_bat);
            t.goal = c.near_goal * near(r.min_ball_goal_xy);
        }
        RewardBranch::Landed => {
            let p = r.landing.unwrap_or_default();
            t.bat = c.hit * near(r.min_ball_bat);
            t.goal = c.landing * near(r.landing_dist(goal));
            if p[0] < 0.0 {
                t.net = c.net_bonus;
            }
        }
    }
    t.total = t.bat + t.goal + t.net;
    t
}

/// The invalid-trajectory check: `None` if the trajectory is valid, else its penalty.
///
/// `tau` and `delay` are the raw learned values; `pos` is the desired trajectory
/// `[T × 7]`, time-major.
pub fn trajectory_penalty(
    tau: f64,
    delay: f64,
    pos: &[f64],
    config: &TableTennisConfig,
) -> Option<f64> {
    let (tl, th) = config.tau_bounds;
    let (dl, dh) = config.delay_bounds;
    let time_invalid = tau > th || tau < tl || delay > dh || delay < dl;
    let mut any_out = false;
    let (mut above, mut below) = (0.0, 0.0);
    for row in pos.chunks_exact(NUM_DOF) {
        for j in 0..NUM_DOF {
            let (hi, lo) = (row[j] - JOINT_HIGH[j], JOINT_LOW[j] - row[j]);
            if hi > 0.0 {
                above += hi;
                any_out = true;
            }
            if lo > 0.0 {
                below += lo;
                any_out = true;
            }
        }
    }
    if !time_invalid && !any_out {
        return None;
    }
    let c = &config.coeffs;
    let time = c.time_excess
        * ((tau - th).max(0.0)
            + (tl - tau).max(0.0)
            + (delay - dh).max(0.0)
            + (dl - delay).max(0.0));
    let joints = if c.joint_excess_mean {
        (above + below) / pos.len().max(1) as f64
    } else {
        above + below
    };
    Some(-(time + joints))
}

/// What a table-tennis step reports.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct TableTennisInfo {
    /// The terminal reward terms (zero before the terminal step).
    pub terms: TableTennisTerms,
    /// The bat has hit the ball.
    pub hit: bool,
    /// The ball was returned to the opponent's half of the table.
    pub returned: bool,
    /// The landing's distance to the goal (10 without a landing, m).
    pub landing_dist: f64,
    /// Smallest ball–bat distance so far (m).
    pub min_ball_bat: f64,
    /// The task's success criterion.
    pub success: bool,
    /// The simulation failed during this step.
    pub unstable: bool,
    /// Control steps taken in this episode.
    pub num_steps: usize,
}

impl StepInfo for TableTennisInfo {
    fn success(&self) -> bool {
        self.success
    }
    fn unstable(&self) -> bool {
        self.unstable
    }
    fn write_metrics(&self, out: &mut Vec<Metric>) {
        out.push(("hit_ball", f64::from(u8::from(self.hit))));
        out.push(("ball_returned", f64::from(u8::from(self.returned))));
        out.push(("land_dist_error", self.landing_dist));
        out.push(("min_ball_bat_dist", self.min_ball_bat));
    }
}

/// The table-tennis task (step-based and episodic side).
#[derive(Debug)]
pub struct TableTennis {
    config: TableTennisConfig,
    spec: StepSpec,
    sim: Sim,
    ball_body: usize,
    ball_geom: usize,
    bat_geom: usize,
    bat_back_geom: usize,
    floor_geom: usize,
    table_geom: usize,
    ball_qpos: usize,
    seeds: SeedStream,
    context: [f64; CONTEXT_DIM],
    rally: Rally,
    substeps: u64,
    steps: usize,
    running: bool,
}

impl TableTennis {
    /// The simulation (for inspection and tests).
    pub fn sim(&self) -> &Sim {
        &self.sim
    }

    /// The simulation, writable: for constructed test states and debugging.
    pub fn sim_mut(&mut self) -> &mut Sim {
        &mut self.sim
    }

    /// The goal of the running episode (m).
    pub fn goal(&self) -> [f64; 2] {
        [self.context[2], self.context[3]]
    }

    /// The rally so far.
    pub fn rally(&self) -> &Rally {
        &self.rally
    }

    /// MuJoCo substeps simulated by this instance since it was built.
    pub fn substeps(&self) -> u64 {
        self.substeps
    }

    /// The ball's contacts in the current contact list.
    pub fn ball_contacts_now(&self) -> BallContactsNow {
        let mut seen = BallContactsNow::default();
        let ball = self.ball_geom as i32;
        for c in self.sim.data().contact() {
            let other = if c.geom1 == ball {
                c.geom2
            } else if c.geom2 == ball {
                c.geom1
            } else {
                continue;
            } as usize;
            if other == self.bat_geom || other == self.bat_back_geom {
                seen.bat = true;
            } else if other == self.floor_geom {
                seen.floor = true;
            } else if other == self.table_geom {
                seen.table = true;
            }
        }
        seen
    }

    fn write_obs(&self, obs: &mut [f64]) {
        let d = self.sim.data();
        obs[..NUM_DOF].copy_from_slice(&d.qpos()[..NUM_DOF]);
        obs[NUM_DOF..2 * NUM_DOF].copy_from_slice(&d.qvel()[..NUM_DOF]);
        let b = self.ball_qpos;
        obs[14..17].copy_from_slice(&d.qpos()[b..b + 3]);
        obs[17..19].copy_from_slice(&self.context[2..4]);
    }
}

impl Env for TableTennis {
    type Config = TableTennisConfig;
    type Info = TableTennisInfo;

    fn new(config: &TableTennisConfig, seed: u64) -> Result<Self, EnvError> {
        let valid_bounds = |(lo, hi): (f64, f64)| lo.is_finite() && hi.is_finite() && lo < hi;
        if !valid_bounds(config.tau_bounds) || !valid_bounds(config.delay_bounds) {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "table tennis τ bounds {:?} / delay bounds {:?}",
                    config.tau_bounds, config.delay_bounds
                ),
            });
        }
        let sim = Sim::new(model_files::TABLE_TENNIS, FRAME_SKIP)?;
        let m = sim.model();
        sim.expect_size("nu", NUM_DOF, m.nu() as usize)?;
        sim.expect_size("nq", NUM_DOF + 3, m.nq() as usize)?;
        let ball_qpos = sim.joint_qpos_adr("tar_x")?;
        sim.expect_size("ball x qpos address", NUM_DOF, ball_qpos)?;
        if m.opt().timestep != TIMESTEP {
            return Err(EnvError::InvalidConfig {
                what: format!(
                    "table tennis model timestep {} is not {TIMESTEP}",
                    m.opt().timestep
                ),
            });
        }
        for (i, &g) in GEARS.iter().enumerate() {
            if m.actuator_gear()[i][0] != g {
                return Err(EnvError::InvalidConfig {
                    what: format!(
                        "table tennis actuator {i} has gear {}, expected {g}",
                        m.actuator_gear()[i][0]
                    ),
                });
            }
        }
        let spec = StepSpec {
            name: "table_tennis_4d".into(),
            obs_dim: OBS_DIM,
            act_dim: NUM_DOF,
            max_steps: MAX_STEPS,
            dt: sim.dt(),
        };
        Ok(Self {
            config: config.clone(),
            spec,
            ball_body: sim.body_id("target_ball")?,
            ball_geom: sim.geom_id("target_ball_contact")?,
            bat_geom: sim.geom_id("bat")?,
            bat_back_geom: sim.geom_id("bat_back")?,
            floor_geom: sim.geom_id("floor")?,
            table_geom: sim.geom_id("table_tennis_table")?,
            ball_qpos,
            sim,
            seeds: SeedStream::new(seed),
            context: [0.0; CONTEXT_DIM],
            rally: Rally::default(),
            substeps: 0,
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
        loop {
            let x = uniform(rng, BALL_X_RANGE.0, BALL_X_RANGE.1);
            let y = uniform(rng, BALL_Y_RANGE.0, BALL_Y_RANGE.1);
            let [vx, vy, vz] = BALL_START_VEL;
            if is_init_state_valid(&[x, y, BALL_START_Z, vx, vy, vz]) {
                context[0] = x;
                context[1] = y;
                break;
            }
        }
        let ((xl, xh), (yl, yh)) = self.config.goal_range.ranges();
        context[2] = uniform(rng, xl, xh);
        context[3] = uniform(rng, yl, yh);
    }

    fn reset_with_context(
        &mut self,
        context: &[f64],
        _episode_seed: u64,
        obs: &mut [f64],
    ) -> Result<(), EnvError> {
        check_len("table tennis context", CONTEXT_DIM, context.len())?;
        check_finite("table tennis context", context)?;
        check_len("table tennis observation", OBS_DIM, obs.len())?;
        self.context.copy_from_slice(context);
        self.sim.reset_data();
        {
            let b = self.ball_qpos;
            let d = self.sim.data_mut();
            let q = d.qpos_mut();
            q[..NUM_DOF].copy_from_slice(&START_POS);
            q[b..b + 3].copy_from_slice(&[context[0], context[1], BALL_START_Z]);
            d.qvel_mut()[b..b + 3].copy_from_slice(&BALL_START_VEL);
        }
        self.sim.forward();
        self.rally = Rally::default();
        self.steps = 0;
        self.running = true;
        self.write_obs(obs);
        Ok(())
    }

    fn step(&mut self, action: &[f64], obs: &mut [f64]) -> Result<Step<TableTennisInfo>, EnvError> {
        if !self.running {
            return Err(EnvError::NoEpisode);
        }
        check_len("table tennis action", NUM_DOF, action.len())?;
        check_finite("table tennis action", action)?;
        check_len("table tennis observation", OBS_DIM, obs.len())?;
        self.sim.data_mut().ctrl_mut().copy_from_slice(action);
        let goal = self.goal();
        let mut unstable = false;
        for _ in 0..FRAME_SKIP {
            // One substep at a time: the contacts and distances are read after each.
            let reset = self.sim.substep();
            self.substeps += 1;
            if reset || !self.sim.state_is_finite() {
                unstable = true;
                break;
            }
            let seen = self.ball_contacts_now();
            let s = SubstepState {
                ball_body: self.sim.body_pos(self.ball_body),
                ball_geom: self.sim.geom_pos(self.ball_geom),
                bat: self.sim.geom_pos(self.bat_geom),
            };
            self.rally.update(&seen, &s, goal);
        }
        self.steps += 1;
        let c = &self.config.coeffs;
        let (reward, terms, terminated, truncated) = if unstable {
            self.sim.reset_data();
            self.sim.forward();
            let t = TableTennisTerms {
                total: c.unstable_reward,
                ..TableTennisTerms::default()
            };
            (c.unstable_reward, t, true, false)
        } else {
            let horizon = self.steps >= MAX_STEPS;
            let ends = self.rally.terminated || horizon;
            let t = if ends {
                terminal_reward(&self.rally, goal, c)
            } else {
                TableTennisTerms::default()
            };
            (
                t.total,
                t,
                self.rally.terminated,
                horizon && !self.rally.terminated,
            )
        };
        self.write_obs(obs);
        if terminated || truncated {
            self.running = false;
        }
        let success = !unstable && (terminated || truncated) && self.rally.success(goal, c);
        Ok(Step {
            reward: if reward.is_finite() {
                reward
            } else {
                c.unstable_reward
            },
            terminated,
            truncated,
            info: TableTennisInfo {
                terms,
                hit: self.rally.hit,
                returned: self.rally.returned,
                landing_dist: self.rally.landing_dist(goal),
                min_ball_bat: if self.rally.min_ball_bat.is_finite() {
                    self.rally.min_ball_bat
                } else {
                    NO_LANDING_DIST
                },
                success,
                unstable,
                num_steps: self.steps,
            },
        })
    }

    fn context(&self) -> &[f64] {
        &self.context
    }
}

impl EpisodicTask for TableTennis {
    fn traced_sim(&mut self) -> Option<&mut Sim> {
        Some(&mut self.sim)
    }

    /// ProMP with 3 learned + 1 zero-start + 1 zero-goal basis functions per joint,
    /// bandwidth 3, learned τ ∈ [0.8, 1.5] s and start delay ∈ [0.05, 0.15] s first
    /// (2 + 21 = 23 parameters); PD gains [`BB_P_GAINS`], [`BB_D_GAINS`].
    fn default_black_box(config: &TableTennisConfig) -> BlackBoxConfig {
        let dt = FRAME_SKIP as f64 * TIMESTEP;
        BlackBoxConfig {
            mp: MpConfig::Promp(ProMpConfig {
                common: MpCommon {
                    num_dof: NUM_DOF,
                    num_basis: 3,
                    num_basis_zero_start: 1,
                    num_basis_zero_goal: 1,
                    basis_bandwidth_factor: 3.0,
                    weight_scale: 1.0,
                    learn_tau: true,
                    learn_delay: true,
                    tau_bounds: Some(config.tau_bounds),
                    delay_bounds: Some(config.delay_bounds),
                    duration: MAX_STEPS as f64 * dt,
                    dt,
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

    /// Rejects trajectories whose τ or delay (in seconds, after the parameter map of
    /// [`black_box`], before clipping) leave their bounds or whose desired joint
    /// positions leave [`JOINT_LOW`, `JOINT_HIGH`] (see [`trajectory_penalty`]).
    fn check_trajectory(&self, raw_params: &[f64], pos: &[f64], _vel: &[f64]) -> TrajectoryCheck {
        let (tau, delay) = match raw_params {
            [tau, delay, ..] => (*tau, *delay),
            _ => (f64::NAN, f64::NAN),
        };
        match trajectory_penalty(tau, delay, pos, &self.config) {
            None => TrajectoryCheck::Valid,
            Some(penalty) => TrajectoryCheck::Invalid { penalty },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TOL: f64 = 1e-12;

    fn near(d: f64) -> f64 {
        1.0 - (d * d).tanh()
    }

    fn rally() -> Rally {
        Rally {
            min_ball_bat: 0.3,
            min_ball_goal_xy: 0.4,
            ..Rally::default()
        }
    }

    #[test]
    fn every_reward_branch_by_hand() {
        let c = TableTennisCoeffs::default();
        let goal = [-0.6, 0.2];
        let r = rally();
        assert_eq!(reward_branch(&r), RewardBranch::NoHit);
        let t = terminal_reward(&r, goal, &c);
        assert!((t.total - 0.2 * near(0.3)).abs() < TOL, "{t:?}");
        let hit = Rally { hit: true, ..r };
        assert_eq!(reward_branch(&hit), RewardBranch::HitNotLanded);
        let t = terminal_reward(&hit, goal, &c);
        assert!(
            (t.total - (2.0 * near(0.3) + near(0.4))).abs() < TOL,
            "{t:?}"
        );
        // Landed 0.5 m from the goal on the opponent's side (x < 0): the net bonus.
        let landed = Rally {
            landing: Some([-0.3, 0.6, 0.78]),
            ..hit
        };
        assert_eq!(reward_branch(&landed), RewardBranch::Landed);
        let t = terminal_reward(&landed, goal, &c);
        let want = 2.0 * near(0.3) + 4.0 * near(0.5) + 1.0;
        assert!((t.total - want).abs() < TOL, "{t:?} vs {want}");
        assert_eq!(t.net, 1.0);
        // On the robot's side: no bonus.
        let short = Rally {
            landing: Some([0.3, 0.2, 0.78]),
            ..hit
        };
        let t = terminal_reward(&short, goal, &c);
        let want = 2.0 * near(0.3) + 4.0 * near(0.9);
        assert!(
            (t.total - want).abs() < TOL && t.net == 0.0,
            "{t:?} vs {want}"
        );
    }

    #[test]
    fn the_rally_follows_the_reference_order() {
        let goal = [-0.5, 0.0];
        let s = SubstepState {
            ball_body: [-0.4, 0.0, 0.8],
            ball_geom: [-0.4, 0.0, 0.8],
            bat: [-0.4, 0.0, 1.8],
        };
        let seen = |bat, floor, table| BallContactsNow { bat, floor, table };
        // Floor before a hit ends the rally without a landing after a hit.
        let mut r = Rally::default();
        r.update(&seen(false, true, false), &s, goal);
        assert!(r.terminated && !r.hit && !r.contact_after_hit && r.landing.is_some());
        assert_eq!(reward_branch(&r), RewardBranch::NoHit);
        // Hit, then the table at x < 0: returned, success 0.1 m from the goal.
        let mut r = Rally::default();
        r.update(&seen(true, false, false), &s, goal);
        assert!(r.hit && !r.terminated);
        assert!((r.min_ball_bat - 1.0).abs() < TOL);
        r.update(&seen(false, false, true), &s, goal);
        assert!(r.terminated && r.returned);
        assert!((r.landing_dist(goal) - 0.1).abs() < TOL);
        assert!(r.success(goal, &TableTennisCoeffs::default()));
        // Later contacts change nothing.
        let before = r;
        r.update(&seen(false, true, false), &s, goal);
        assert_eq!(r.landing, before.landing);
        assert!(r.returned);
        // Hit, then the floor: landed but not returned.
        let mut r = Rally::default();
        r.update(&seen(true, false, false), &s, goal);
        r.update(&seen(false, true, true), &s, goal);
        assert!(r.terminated && !r.returned && r.contact_after_hit);
        assert!(!r.success(goal, &TableTennisCoeffs::default()));
    }

    #[test]
    fn the_trajectory_penalty_is_the_specified_excess() {
        let c = TableTennisConfig::default();
        let inside: Vec<f64> = (0..10).flat_map(|_| START_POS).collect();
        assert_eq!(trajectory_penalty(1.0, 0.1, &inside, &c), None);
        // τ 0.3 above, delay 0.02 below: 3 · 0.32.
        let p = trajectory_penalty(1.8, 0.03, &inside, &c).unwrap();
        assert!((p + 3.0 * (0.3 + 0.02)).abs() < TOL, "{p}");
        // One entry 0.7 above joint 4's bound and one 0.35 below joint 0's, over 70 entries.
        let mut out = inside.clone();
        out[3] = JOINT_HIGH[3] + 0.7;
        out[14] = JOINT_LOW[0] - 0.35;
        let p = trajectory_penalty(1.0, 0.1, &out, &c).unwrap();
        assert!((p + (0.7 + 0.35) / 70.0).abs() < TOL, "{p}");
        let p = trajectory_penalty(1.0, 0.1, &out, &TableTennisConfig::appendix()).unwrap();
        assert!((p + 1.05).abs() < TOL, "{p}");
    }

    #[test]
    fn the_initial_state_check_narrows_the_range() {
        let v = BALL_START_VEL;
        assert!(is_init_state_valid(&[-0.5, 0.0, 1.75, v[0], v[1], v[2]]));
        assert!(!is_init_state_valid(&[-0.1, 0.0, 1.75, v[0], v[1], v[2]]));
        assert!(!is_init_state_valid(&[-0.5, 0.0, 1.75, -1.0, 0.0, 0.5]));
        assert!(!is_init_state_valid(&[-0.5, 0.62, 1.75, v[0], v[1], v[2]]));
        assert!(is_init_state_valid(&[-0.5, 0.59, 1.75, v[0], v[1], v[2]]));
    }
}
